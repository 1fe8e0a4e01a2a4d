//! Output-sensitive visibility: candidates in order of distance, culled by angular shadows.

use crate::PathNode;
use geo::Coord;
use rstar::RTree;
use rstar::primitives::GeomWithData;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::TAU;
use viaplan_geom::{FreeSpace, orient};

/// Angular margin (radians) by which a direction must lie inside a shadow to be culled; far
/// above the error of `atan2`, so culling never hides a visible node.
const EPS: f64 = 1e-9;
const NONE: u32 = u32::MAX;

/// An R-tree over path-node positions.
#[derive(Debug, Clone)]
pub struct NodeTree {
    tree: RTree<GeomWithData<[f64; 2], u32>>,
}

impl NodeTree {
    /// Indexes the nodes by position.
    pub fn new(nodes: &[PathNode]) -> Self {
        let items = nodes
            .iter()
            .enumerate()
            .map(|(i, n)| GeomWithData::new([n.pos.x, n.pos.y], i as u32))
            .collect();
        NodeTree {
            tree: RTree::bulk_load(items),
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Shadow {
    lo: f64,
    hi: f64,
    lo_v: u32,
    hi_v: u32,
}

/// Disjoint, sorted angular intervals of [0, 2 pi] in which everything beyond a known distance
/// is hidden.
#[derive(Debug, Default)]
struct Shadows {
    iv: Vec<Shadow>,
}

impl Shadows {
    fn mergeable(a: &Shadow, b: &Shadow) -> bool {
        // b starts inside a (a clear overlap), or exactly where a ends at the same vertex: two
        // edges meeting at a vertex on opposite sides of the ray through it, which no path can
        // pass (the vertex's cone separates the two directions).
        b.lo < a.hi - EPS || (b.lo == a.hi && a.hi_v == b.lo_v && a.hi_v != NONE)
    }

    fn insert_linear(&mut self, s: Shadow) {
        if s.hi - s.lo <= 2.0 * EPS {
            return;
        }
        let mut i = self.iv.partition_point(|t| t.lo < s.lo);
        self.iv.insert(i, s);
        if i > 0 && Self::mergeable(&self.iv[i - 1], &self.iv[i]) {
            i -= 1;
            let b = self.iv.remove(i + 1);
            let a = &mut self.iv[i];
            if b.hi > a.hi {
                a.hi = b.hi;
                a.hi_v = b.hi_v;
            }
        }
        while i + 1 < self.iv.len() && Self::mergeable(&self.iv[i], &self.iv[i + 1]) {
            let b = self.iv.remove(i + 1);
            let a = &mut self.iv[i];
            if b.hi > a.hi {
                a.hi = b.hi;
                a.hi_v = b.hi_v;
            }
        }
    }

    /// Adds the counter-clockwise range from `lo` to `hi` (wrapping past 2 pi if `hi < lo`).
    fn insert(&mut self, lo: f64, hi: f64, lo_v: u32, hi_v: u32) {
        if lo <= hi {
            self.insert_linear(Shadow { lo, hi, lo_v, hi_v });
        } else {
            self.insert_linear(Shadow {
                lo,
                hi: TAU,
                lo_v,
                hi_v: NONE,
            });
            self.insert_linear(Shadow {
                lo: 0.0,
                hi,
                lo_v: NONE,
                hi_v,
            });
        }
    }

    fn hides(&self, a: f64) -> bool {
        let i = self.iv.partition_point(|t| t.lo <= a);
        i > 0 && {
            let s = &self.iv[i - 1];
            a > s.lo + EPS && a < s.hi - EPS
        }
    }

    fn full(&self) -> bool {
        self.iv.len() == 1 && self.iv[0].lo <= EPS && self.iv[0].hi >= TAU - EPS
    }
}

#[inline]
fn angle(x: Coord<f64>, t: Coord<f64>) -> f64 {
    let a = (t.y - x.y).atan2(t.x - x.x);
    if a < 0.0 { a + TAU } else { a }
}

#[derive(PartialEq)]
struct Pending(f64, u32);
impl Eq for Pending {}
impl PartialOrd for Pending {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Pending {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// Calls `visit` with every path node that may be visible from `x`, nearest first.
///
/// Nodes and edges are taken in order of distance; an edge whose far end is nearer than a node
/// casts an angular shadow, and a node strictly inside a shadow is skipped: the segment to it
/// would properly cross that edge. The sweep ends when the shadows close the whole circle.
/// Culling is conservative: the nodes passed to `visit` still need the exact segment test, and
/// no visible node is ever skipped. `blocked` lists counter-clockwise angle ranges `(from, to)`
/// known to be blocked at `x` (the corner of the node at `x`); `skip` is a node never visited.
pub fn visible_candidates(
    fs: &FreeSpace,
    nodes: &[PathNode],
    index: &NodeTree,
    x: Coord<f64>,
    blocked: &[(Coord<f64>, Coord<f64>)],
    skip: Option<u32>,
    mut visit: impl FnMut(u32),
) {
    let mut sh = Shadows::default();
    for &(from, to) in blocked {
        sh.insert(angle(x, from), angle(x, to), NONE, NONE);
    }
    let edges = fs.edges();
    let mut near = fs.edges_by_distance(x).peekable();
    let mut pending: BinaryHeap<Pending> = BinaryHeap::new();
    for item in index
        .tree
        .nearest_neighbor_iter_with_distance_2(&[x.x, x.y])
    {
        let (node, d2) = (item.0.data, item.1);
        if Some(node) == skip {
            continue;
        }
        while let Some(&(id, ed2)) = near.peek() {
            if ed2 > d2 {
                break;
            }
            near.next();
            let e = &edges[id as usize];
            if e.a == x || e.b == x {
                continue;
            }
            let da = (e.a.x - x.x).powi(2) + (e.a.y - x.y).powi(2);
            let db = (e.b.x - x.x).powi(2) + (e.b.y - x.y).powi(2);
            pending.push(Pending(da.max(db), id));
        }
        while let Some(top) = pending.peek() {
            if top.0 * (1.0 + 1e-9) >= d2 {
                break;
            }
            let e = &edges[pending.pop().map_or(0, |p| p.1) as usize];
            match orient(x, e.a, e.b) {
                1 => sh.insert(angle(x, e.a), angle(x, e.b), e.a_id, e.b_id),
                -1 => sh.insert(angle(x, e.b), angle(x, e.a), e.b_id, e.a_id),
                _ => {}
            }
            if sh.full() {
                return;
            }
        }
        let p = nodes[node as usize].pos;
        if p != x && !sh.hides(angle(x, p)) {
            visit(node);
        }
    }
}
