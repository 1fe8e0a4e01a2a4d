//! The entry of the Dijkstra heaps (landmarks, contraction hierarchies).

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;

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

/// A monotone priority queue of non-negative costs (a radix heap, Ahuja, Mehlhorn, Orlin and
/// Tarjan 1990): every cost pushed must be at least the last one popped, as in Dijkstra's
/// algorithm. A cost's bits order like the cost itself, so an entry waits in the bucket of the
/// highest bit in which it differs from the last cost popped, and is moved down at most once a
/// bit: cheaper than a binary heap's sifting on the many pushes of a dense graph. Only the top
/// [`TOP_BITS`] bits (sign, exponent and 20 bits of mantissa) pick a bucket: the entries that
/// agree with the last cost in all of them wait in a binary heap, ordered by all their bits, so
/// an entry moves at most 32 times, not 64 (Dijkstra's costs crowd into a few binades, where
/// the low mantissa bits made most of the moves). Pops come in the exact order of the costs;
/// equal costs pop in a fixed order (by node), so runs repeat exactly.
pub(crate) struct RadixHeap {
    /// The top bits of the last cost popped.
    last: u64,
    buckets: [Vec<(u64, u32)>; TOP_BITS as usize + 1],
    /// The entries whose top bits are `last`'s.
    low: BinaryHeap<Reverse<(u64, u32)>>,
    len: usize,
}

/// How many of a cost's 64 bits pick its bucket in a [`RadixHeap`].
const TOP_BITS: u32 = 32;

impl RadixHeap {
    pub(crate) fn new() -> Self {
        RadixHeap { last: 0, buckets: std::array::from_fn(|_| Vec::new()), low: BinaryHeap::new(), len: 0 }
    }

    /// The bits of a non-negative cost, ordered as the cost (`-0.0` as `0.0`).
    fn key(cost: f64) -> u64 {
        debug_assert!(cost >= 0.0, "radix heap costs are non-negative, got {cost}");
        if cost == 0.0 { 0 } else { cost.to_bits() }
    }

    /// The bucket of an entry whose key has top bits `top` (0: the binary heap).
    fn bucket(&self, top: u64) -> usize {
        (64 - (top ^ self.last).leading_zeros()) as usize
    }

    /// Files an entry by its key: in the binary heap when its top bits are the last cost's, else
    /// in the bucket of the highest top bit where they differ.
    fn place(&mut self, key: u64, node: u32) {
        let top = (key >> (64 - TOP_BITS)).max(self.last);
        match self.bucket(top) {
            0 => self.low.push(Reverse((key, node))),
            b => self.buckets[b].push((key, node)),
        }
    }

    /// Queues `node` at `cost`, which is at least the last cost popped.
    pub(crate) fn push(&mut self, cost: f64, node: u32) {
        self.place(Self::key(cost), node);
        self.len += 1;
    }

    /// The cheapest entry, with its cost.
    pub(crate) fn pop(&mut self) -> Option<(f64, u32)> {
        if self.len == 0 {
            return None;
        }
        if self.low.is_empty() {
            let i = (1..self.buckets.len()).find(|&i| !self.buckets[i].is_empty()).unwrap_or(0);
            let mut moved = std::mem::take(&mut self.buckets[i]);
            self.last = moved.iter().map(|e| e.0 >> (64 - TOP_BITS)).min().unwrap_or(self.last);
            // Every entry moves to a lower bucket (it agrees with the new last cost above bit
            // `i`), so bucket `i` gets its memory back, empty, for its next fill.
            for &(key, node) in &moved {
                self.place(key, node);
            }
            moved.clear();
            self.buckets[i] = moved;
        }
        let Reverse((key, node)) = self.low.pop()?;
        self.len -= 1;
        Some((f64::from_bits(key), node))
    }
}

#[cfg(test)]
mod tests {
    use super::{Item, RadixHeap};
    use proptest::prelude::*;
    use std::collections::BinaryHeap;

    proptest! {
        /// Under Dijkstra's rule (each cost pushed at least the last popped), the radix heap
        /// pops the same costs as a binary heap, in the same order, and every entry once.
        #[test]
        fn pops_as_a_binary_heap(ops in proptest::collection::vec((any::<bool>(), 0.0f64..100.0, 0u32..50), 1..300)) {
            let (mut radix, mut binary) = (RadixHeap::new(), BinaryHeap::new());
            let (mut last, mut popped_r, mut popped_b) = (0.0f64, Vec::new(), Vec::new());
            for (i, &(pop, delta, node)) in ops.iter().enumerate() {
                // Whole steps now and then, so that equal costs occur, and steps far below the
                // bits that pick a bucket (costs that wait in the bucket heap together).
                let cost = last + match i % 4 {
                    0 => delta.floor(),
                    1 => delta * 1e-9,
                    _ => delta,
                };
                if pop {
                    let (r, b) = (radix.pop(), binary.pop().map(|Item(c, n)| (c, n)));
                    prop_assert_eq!(r.map(|e| e.0), b.map(|e| e.0));
                    if let (Some(r), Some(b)) = (r, b) {
                        last = r.0;
                        popped_r.push(r);
                        popped_b.push(b);
                    }
                } else {
                    radix.push(cost, node);
                    binary.push(Item(cost, node));
                }
            }
            while let Some(r) = radix.pop() {
                let b = binary.pop().map(|Item(c, n)| (c, n));
                prop_assert_eq!(Some(r.0), b.map(|e| e.0));
                popped_r.push(r);
                popped_b.extend(b);
            }
            prop_assert!(binary.pop().is_none());
            let key = |e: &(f64, u32)| (e.0.to_bits(), e.1);
            popped_r.sort_by_key(key);
            popped_b.sort_by_key(key);
            prop_assert_eq!(popped_r, popped_b);
        }
    }
}
