//! The entry of the Dijkstra heaps (landmarks, contraction hierarchies).

use std::cmp::Ordering;

/// A cost and a node, ordered for a min-heap: smallest cost first, ties to the smaller node.
#[derive(PartialEq)]
pub(crate) struct Item(pub(crate) f64, pub(crate) u32);

impl Eq for Item {}

impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}
