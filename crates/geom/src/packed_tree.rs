//! A static R-tree packed along a Hilbert curve: built by one sort, stored as its item order.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Children per node.
const NODE: usize = 16;

/// An axis-aligned box: `[min x, min y, max x, max y]`. A box with its minimum above its
/// maximum is empty and meets nothing.
pub type Box2 = [f64; 4];

/// A node of a [`PackedTree`], for traversals of one's own ([`PackedTree::root`],
/// [`PackedTree::children`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TreeNode {
    level: u8,
    index: u32,
}

/// What a node holds: further nodes, or items (by the id they were given).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TreeChild {
    /// A node below.
    Node(TreeNode),
    /// An item, by its index in the boxes the tree was built from.
    Item(u32),
}

/// A static R-tree over boxes, packed 16 to a node in the order of a Hilbert curve through
/// their centres (the packed Hilbert R-tree of Kamel and Faloutsos, as flatbush builds it).
///
/// Building is one sort, about ten times faster than an R*-tree's bulk load; the tree is fully
/// described by its item order ([`PackedTree::order`]), so a saved tree is rebuilt from the
/// boxes and that order in linear time ([`PackedTree::from_order`]), with nothing to trust but
/// a permutation. Items are reported in a fixed order: every query gives the same answer on
/// every run.
///
/// ```
/// use viaplan_geom::PackedTree;
/// let boxes = [[0.0, 0.0, 1.0, 1.0], [2.0, 2.0, 3.0, 3.0], [0.5, 0.5, 2.5, 0.6]];
/// let tree = PackedTree::new(&boxes);
/// let mut hit: Vec<u32> = tree.intersecting([0.9, 0.0, 2.1, 0.55]).collect();
/// hit.sort();
/// assert_eq!(hit, vec![0, 2]);
/// // Nearest first, with the squared distance the caller measures per item (here its box's).
/// let d2 = |i: u32| PackedTree::box_distance_2(&boxes[i as usize], [3.5, 3.0]);
/// let order: Vec<u32> = tree.nearest([3.5, 3.0], d2).map(|(i, _)| i).collect();
/// assert_eq!(order, vec![1, 2, 0]);
/// // Saved as its order, rebuilt the same.
/// assert_eq!(PackedTree::from_order(&boxes, tree.order().to_vec()).unwrap(), tree);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PackedTree {
    /// Every box: the items in packed order, then each level of nodes up to the root.
    boxes: Vec<Box2>,
    /// Where each level starts in `boxes` (level 0: the items), then the end.
    levels: Vec<usize>,
    /// The item at each packed position.
    ids: Vec<u32>,
}

impl PackedTree {
    /// Packs `boxes` (item `i` is `boxes[i]`).
    ///
    /// # Complexity
    /// O(n log n): one sort of the Hilbert keys, then O(n) to build the levels.
    pub fn new(boxes: &[Box2]) -> Self {
        // Empty boxes have no centre (NaN): they go to the curve's start.
        let centres: Vec<[f64; 2]> = boxes.iter().map(|b| [(b[0] + b[2]) * 0.5, (b[1] + b[3]) * 0.5]).collect();
        let finite: Vec<bool> = boxes.iter().map(|b| b[0] <= b[2] && b[1] <= b[3]).collect();
        Self::packed(boxes, order_along_curve(&centres, &finite))
    }

    /// Rebuilds the tree [`PackedTree::new`] built over `boxes`, from its [`PackedTree::order`]
    /// (as a saved tree is loaded).
    ///
    /// # Errors
    /// A message when `order` is not a permutation of the boxes' indices.
    ///
    /// # Complexity
    /// O(n).
    pub fn from_order(boxes: &[Box2], order: Vec<u32>) -> Result<Self, String> {
        if order.len() != boxes.len() {
            return Err(format!("a packed tree of {} items holds {}", boxes.len(), order.len()));
        }
        let mut seen = vec![false; boxes.len()];
        for &i in &order {
            match seen.get_mut(i as usize) {
                Some(s) if !*s => *s = true,
                _ => return Err(format!("a packed tree lists item {i} twice or out of range")),
            }
        }
        Ok(Self::packed(boxes, order))
    }

    fn packed(boxes: &[Box2], ids: Vec<u32>) -> Self {
        let mut all: Vec<Box2> = Vec::with_capacity(boxes.len() + boxes.len() / (NODE - 1) + 2);
        all.extend(ids.iter().map(|&i| boxes[i as usize]));
        // Each level's parents, NODE children to a parent, until one box is left.
        let (mut levels, mut start) = (vec![0], 0);
        loop {
            let end = all.len();
            if end - start <= 1 {
                levels.push(end);
                break;
            }
            for first in (start..end).step_by(NODE) {
                let b = all[first..end.min(first + NODE)].iter().fold(EMPTY, union);
                all.push(b);
            }
            levels.push(end);
            start = end;
        }
        PackedTree { boxes: all, levels, ids }
    }

    /// The item order, which with the boxes describes the tree ([`PackedTree::from_order`]).
    pub fn order(&self) -> &[u32] {
        &self.ids
    }

    /// Every item with its box, in packed order.
    ///
    /// ```
    /// use viaplan_geom::PackedTree;
    /// let boxes = [[0.0, 0.0, 1.0, 1.0], [5.0, 5.0, 6.0, 6.0]];
    /// let tree = PackedTree::new(&boxes);
    /// let mut items: Vec<(u32, [f64; 4])> = tree.items().map(|(i, b)| (i, *b)).collect();
    /// items.sort_by_key(|x| x.0);
    /// assert_eq!(items, vec![(0, boxes[0]), (1, boxes[1])]);
    /// ```
    pub fn items(&self) -> impl Iterator<Item = (u32, &Box2)> + '_ {
        self.ids.iter().copied().zip(&self.boxes)
    }

    /// The number of items.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// The tree holds no item.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The root, `None` for an empty tree.
    pub fn root(&self) -> Option<TreeNode> {
        (!self.ids.is_empty()).then(|| TreeNode { level: (self.levels.len() - 2) as u8, index: 0 })
    }

    /// A node's box (every box below lies inside it).
    pub fn node_box(&self, n: TreeNode) -> &Box2 {
        self.child_box(n.level, n.index as usize)
    }

    /// The box at a position of a level.
    fn child_box(&self, level: u8, index: usize) -> &Box2 {
        &self.boxes[self.levels[level as usize] + index]
    }

    /// What a node holds, with the box of each.
    pub fn children(&self, n: TreeNode) -> impl Iterator<Item = (TreeChild, &Box2)> + '_ {
        let (range, below) = self.child_range(n);
        range.map(move |i| {
            let child = if below == 0 {
                TreeChild::Item(self.ids[i])
            } else {
                TreeChild::Node(TreeNode { level: below, index: i as u32 })
            };
            (child, self.child_box(below, i))
        })
    }

    /// The positions of a node's children in the level below, and that level. The root of a
    /// one-item tree is the item itself, seen as a node holding it.
    fn child_range(&self, n: TreeNode) -> (std::ops::Range<usize>, u8) {
        if n.level == 0 {
            return (n.index as usize..n.index as usize + 1, 0);
        }
        let below = n.level - 1;
        let count = self.levels[below as usize + 1] - self.levels[below as usize];
        let first = n.index as usize * NODE;
        (first..count.min(first + NODE), below)
    }

    /// The items whose boxes pass `test`, which every node on the way to them passes too (a
    /// test that holds for a box holds for every box around it: "meets a segment", "meets a
    /// box").
    pub fn search<F: FnMut(&Box2) -> bool>(&self, test: F) -> Search<'_, F> {
        let mut open = [(0u32, 0u32); MAX_LEVELS];
        let level = match self.root() {
            Some(r) => {
                open[r.level as usize] = (0, 1);
                r.level as usize + 1
            }
            None => 0,
        };
        Search { tree: self, open, level, items: 0..0, test }
    }

    /// The items whose boxes meet the closed box `b`.
    pub fn intersecting(&self, b: Box2) -> Search<'_, impl FnMut(&Box2) -> bool> {
        self.search(move |x| x[0] <= b[2] && b[0] <= x[2] && x[1] <= b[3] && b[1] <= x[3])
    }

    /// Every item, nearest to `p` first, with its squared distance as `item_distance_2`
    /// measures it (which must be at least the squared distance to the item's box). Ties go to
    /// the earlier packed position.
    pub fn nearest<F: FnMut(u32) -> f64>(&self, p: [f64; 2], item_distance_2: F) -> Nearest<'_, F> {
        let mut heap = BinaryHeap::new();
        if let Some(r) = self.root() {
            heap.push(Candidate {
                d2: Self::box_distance_2(self.node_box(r), p),
                node: true,
                level: r.level,
                index: 0,
            });
        }
        Nearest { tree: self, p, heap, measure: item_distance_2 }
    }

    /// The squared distance from `p` to the box `b` (0 inside).
    pub fn box_distance_2(b: &Box2, p: [f64; 2]) -> f64 {
        let dx = (b[0] - p[0]).max(p[0] - b[2]).max(0.0);
        let dy = (b[1] - p[1]).max(p[1] - b[3]).max(0.0);
        dx * dx + dy * dy
    }
}

/// The empty box: meets nothing, and is no part of any union.
pub(crate) const EMPTY: Box2 = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];

fn union(a: Box2, b: &Box2) -> Box2 {
    [a[0].min(b[0]), a[1].min(b[1]), a[2].max(b[2]), a[3].max(b[3])]
}

/// The indices of `points`, sorted along a Hilbert curve through their bounding box (ties by
/// index): nearby points end up near each other, for packing trees and laying out meshes.
/// Deterministic.
///
/// ```
/// let pts = [[0.0, 0.0], [10.0, 10.0], [0.5, 0.0], [10.0, 9.0]];
/// let order = viaplan_geom::hilbert_order(&pts);
/// // The two pairs of neighbours stay together.
/// let at = |i: u32| order.iter().position(|&j| j == i).unwrap();
/// assert_eq!(at(0).abs_diff(at(2)), 1);
/// assert_eq!(at(1).abs_diff(at(3)), 1);
/// ```
pub fn hilbert_order(points: &[[f64; 2]]) -> Vec<u32> {
    order_along_curve(points, &vec![true; points.len()])
}

/// [`hilbert_order`], the box spanned by the points where `counts` holds only.
fn order_along_curve(points: &[[f64; 2]], counts: &[bool]) -> Vec<u32> {
    let (lo, hi) = points
        .iter()
        .zip(counts)
        .filter(|&(_, &c)| c)
        .fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), (p, _)| {
            ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
        });
    // A curve of `levels` levels (4^levels cells, about 64 per point and at most 2^32): the
    // order of its cells is the finest curve's order of them, so a small set takes fewer
    // steps per key for the same order up to ties, which go by index.
    let levels = (points.len().max(1).ilog2() / 2 + 3).min(16);
    let top = f64::from((1u32 << levels) - 1);
    let scale = |v: f64, k: usize| {
        let w = hi[k] - lo[k];
        if w > 0.0 { ((v - lo[k]) / w * top).clamp(0.0, top) as u32 } else { 0 }
    };
    let mut keys: Vec<u64> = points
        .iter()
        .enumerate()
        .map(|(i, p)| u64::from(hilbert(scale(p[0], 0), scale(p[1], 1), levels)) << 32 | i as u64)
        .collect();
    keys.sort_unstable();
    keys.into_iter().map(|k| k as u32).collect()
}

/// The position of `(x, y)` (each below 2^levels) along a Hilbert curve through the
/// 2^levels x 2^levels grid.
fn hilbert(mut x: u32, mut y: u32, levels: u32) -> u32 {
    let n = 1u32 << levels;
    let mut d = 0u32;
    let mut s = n / 2;
    while s > 0 {
        let rx = u32::from(x & s > 0);
        let ry = u32::from(y & s > 0);
        d = d.wrapping_add(s.wrapping_mul(s).wrapping_mul((3 * rx) ^ ry));
        if ry == 0 {
            if rx == 1 {
                x = n - 1 - x;
                y = n - 1 - y;
            }
            std::mem::swap(&mut x, &mut y);
        }
        s /= 2;
    }
    d
}

/// Levels a tree can have: 16 children per node and at most 2^32 items give 9.
const MAX_LEVELS: usize = 12;

/// The iterator of [`PackedTree::search`]: depth first, children in order, with one range of
/// positions still to visit per level (no allocation: a level's nodes are its parents'
/// children in a row).
pub struct Search<'a, F> {
    tree: &'a PackedTree,
    /// Per level, the positions `[first, end)` not yet visited under the current path.
    open: [(u32, u32); MAX_LEVELS],
    /// One above the deepest level with positions open (0: none).
    level: usize,
    /// Item positions of the leaf node being read.
    items: std::ops::Range<usize>,
    test: F,
}

impl<F: FnMut(&Box2) -> bool> Iterator for Search<'_, F> {
    type Item = u32;

    fn next(&mut self) -> Option<u32> {
        loop {
            for i in self.items.by_ref() {
                if (self.test)(&self.tree.boxes[i]) {
                    return Some(self.tree.ids[i]);
                }
            }
            // The next open position at the deepest level that has one.
            let l = loop {
                if self.level == 0 {
                    return None;
                }
                let (first, end) = self.open[self.level - 1];
                if first < end {
                    break self.level - 1;
                }
                self.level += 1;
                if self.level > MAX_LEVELS || self.level > self.tree.levels.len() - 1 {
                    self.level = 0;
                }
            };
            let n = TreeNode { level: l as u8, index: self.open[l].0 };
            self.open[l].0 += 1;
            if !(self.test)(self.tree.node_box(n)) {
                continue;
            }
            let (range, below) = self.tree.child_range(n);
            if l == 0 || below == 0 {
                self.items = range;
            } else {
                self.open[below as usize] = (range.start as u32, range.end as u32);
                self.level = below as usize + 1;
            }
        }
    }
}

/// A node or item waiting in [`PackedTree::nearest`]'s queue.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    d2: f64,
    node: bool,
    level: u8,
    index: u32,
}

impl PartialEq for Candidate {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Candidate {
    /// Reversed (the heap pops its greatest): nearest first; at one distance items before
    /// nodes (an item at distance d is nearer than anything a node at d still holds), then the
    /// lower level and position.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .d2
            .total_cmp(&self.d2)
            .then(other.node.cmp(&self.node))
            .then(other.level.cmp(&self.level))
            .then(other.index.cmp(&self.index))
    }
}

/// The iterator of [`PackedTree::nearest`].
pub struct Nearest<'a, F> {
    tree: &'a PackedTree,
    p: [f64; 2],
    heap: BinaryHeap<Candidate>,
    measure: F,
}

impl<F: FnMut(u32) -> f64> Iterator for Nearest<'_, F> {
    type Item = (u32, f64);

    fn next(&mut self) -> Option<(u32, f64)> {
        while let Some(c) = self.heap.pop() {
            if !c.node {
                return Some((self.tree.ids[c.index as usize], c.d2));
            }
            let (range, below) = self.tree.child_range(TreeNode { level: c.level, index: c.index });
            for i in range {
                let (node, d2) = if below == 0 {
                    (false, (self.measure)(self.tree.ids[i]))
                } else {
                    (true, PackedTree::box_distance_2(self.tree.child_box(below, i), self.p))
                };
                self.heap.push(Candidate { d2, node, level: below, index: i as u32 });
            }
        }
        None
    }
}
