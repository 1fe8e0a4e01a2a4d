//! Output-sensitive visibility: an angular depth buffer of the edges around a point culls the
//! nodes hidden behind them.

use crate::PathNode;
use geo::Coord;
use viaplan_geom::{Box2, FreeSpace, PackedTree, TreeChild, TreeNode, orient};

/// Number of angular bins of the depth buffer.
const BINS: usize = 512;
/// A full turn in pseudo-angle units.
const TURN: f64 = 4.0;
const BIN_W: f64 = TURN / BINS as f64;
/// Margin (pseudo-angle units) by which a bin must lie inside an edge's angular extent, far above
/// floating-point error, so culling never hides a visible node.
const EPS: f64 = 1e-9;
/// Relative margin on distances for the same reason.
const REL: f64 = 1e-9;

/// A packed R-tree over path-node positions (or any points): item `i` is point `i`. Saved as
/// the points and the tree's item order, and rebuilt from them in linear time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NodeTree {
    tree: PackedTree,
}

/// A [`NodeTree`] as saved.
#[derive(serde::Serialize, serde::Deserialize)]
struct StoredTree {
    #[serde(with = "viaplan_store::flat")]
    points: Vec<Coord<f64>>,
    #[serde(with = "viaplan_store::flat")]
    order: Vec<u32>,
}

fn point_boxes(points: &[Coord<f64>]) -> Vec<Box2> {
    points.iter().map(|p| [p.x, p.y, p.x, p.y]).collect()
}

impl serde::Serialize for NodeTree {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        // The points by item, from the tree's own boxes.
        let mut points = vec![Coord { x: 0.0, y: 0.0 }; self.tree.len()];
        for (i, b) in self.tree.items() {
            points[i as usize] = Coord { x: b[0], y: b[1] };
        }
        StoredTree { points, order: self.tree.order().to_vec() }.serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for NodeTree {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let st = StoredTree::deserialize(d)?;
        PackedTree::from_order(&point_boxes(&st.points), st.order)
            .map(|tree| NodeTree { tree })
            .map_err(|m| serde::de::Error::custom(format!("the node tree: {m}")))
    }
}

impl NodeTree {
    /// Indexes the nodes by position.
    pub fn new(nodes: &[PathNode]) -> Self {
        let pts: Vec<Coord<f64>> = nodes.iter().map(|n| n.pos).collect();
        Self::from_points(&pts)
    }

    /// The indexed point at exactly `p`, if there is one (the first in the tree's order if
    /// several are).
    ///
    /// ```
    /// use geo::coord;
    /// let t = viaplan_graph::NodeTree::from_points(&[coord! { x: 3.0, y: 4.0 }]);
    /// assert_eq!(t.at(coord! { x: 3.0, y: 4.0 }), Some(0));
    /// assert_eq!(t.at(coord! { x: 3.0, y: 4.5 }), None);
    /// ```
    pub fn at(&self, p: Coord<f64>) -> Option<u32> {
        self.tree.intersecting([p.x, p.y, p.x, p.y]).next()
    }

    /// Indexes any points (item `i` is point `i`).
    pub fn from_points(points: &[Coord<f64>]) -> Self {
        NodeTree { tree: PackedTree::new(&point_boxes(points)) }
    }
}

/// A pseudo-angle of the direction `(dx, dy)`: in [0, 4), strictly increasing with the true
/// counter-clockwise angle from +x; one division instead of an `atan2`.
#[inline]
fn pseudo(dx: f64, dy: f64) -> f64 {
    let p = dy / (dx.abs() + dy.abs());
    if dx < 0.0 {
        2.0 - p
    } else if dy < 0.0 {
        4.0 + p
    } else {
        p
    }
}

#[inline]
fn angle(x: Coord<f64>, t: Coord<f64>) -> f64 {
    pseudo(t.x - x.x, t.y - x.y)
}

/// The direction of pseudo-angle `v` (not normalised).
fn direction(v: f64) -> (f64, f64) {
    if v <= 1.0 {
        (1.0 - v, v)
    } else if v <= 2.0 {
        let p = 2.0 - v;
        (-(1.0 - p), p)
    } else if v <= 3.0 {
        let p = 2.0 - v;
        (-(1.0 + p), p)
    } else {
        let p = v - 4.0;
        (1.0 + p, p)
    }
}

/// Bin boundary directions and their squared lengths, computed once.
fn bin_dirs() -> &'static [(f64, f64, f64)] {
    use std::sync::OnceLock;
    static DIRS: OnceLock<Vec<(f64, f64, f64)>> = OnceLock::new();
    DIRS.get_or_init(|| {
        (0..=BINS)
            .map(|k| {
                let (dx, dy) = direction(k as f64 * BIN_W);
                (dx, dy, dx * dx + dy * dy)
            })
            .collect()
    })
}

/// For each angular bin, an upper bound of the squared distance beyond which everything in the
/// bin is hidden: some edge spans the whole bin closer than that.
struct DepthBuffer {
    x: Coord<f64>,
    depth: [f64; BINS],
}

impl DepthBuffer {
    /// Bins that lie strictly inside the pseudo-angle range `lo..hi` (counter-clockwise,
    /// wrapping past a full turn when `hi < lo`), as up to two index ranges.
    fn inner_bins(lo: f64, hi: f64) -> [(usize, usize); 2] {
        let span = |lo: f64, hi: f64| -> (usize, usize) {
            let a = (((lo + EPS) / BIN_W).ceil().max(0.0) as usize).min(BINS);
            let b = (((hi - EPS) / BIN_W).floor().max(0.0) as usize).min(BINS);
            (a, b.max(a))
        };
        if lo <= hi { [span(lo, hi), (0, 0)] } else { [span(lo, TURN), span(0.0, hi)] }
    }

    /// Lets the edge `a b` (not through `x`) cast its shadow.
    fn add_edge(&mut self, a: Coord<f64>, b: Coord<f64>) {
        let x = self.x;
        let (a, b) = match orient(x, a, b) {
            1 => (a, b),
            -1 => (b, a),
            _ => return,
        };
        let (lo, hi) = (angle(x, a), angle(x, b));
        let dirs = bin_dirs();
        let (ex, ey) = (b.x - a.x, b.y - a.y);
        let num = (a.x - x.x) * ey - (a.y - x.y) * ex;
        for (s, e) in Self::inner_bins(lo, hi) {
            for k in s..e {
                // Squared distance along the bin's two boundary rays to the edge's line; the
                // larger bounds the whole bin (distance to a line is convex in the angle).
                let hit = |d: &(f64, f64, f64)| {
                    let den = d.0 * ey - d.1 * ex;
                    let t = num / den;
                    t * t * d.2
                };
                let r = hit(&dirs[k]).max(hit(&dirs[k + 1]));
                if r < self.depth[k] {
                    self.depth[k] = r;
                }
            }
        }
    }

    /// Marks the bins strictly inside the blocked wedge from `from` to `to` as hidden.
    fn block(&mut self, from: Coord<f64>, to: Coord<f64>) {
        for (s, e) in Self::inner_bins(angle(self.x, from), angle(self.x, to)) {
            for d in &mut self.depth[s..e] {
                *d = -1.0;
            }
        }
    }

    /// Everything at squared distance at least `d2` in the pseudo-angle range of `bins` is hidden.
    fn hidden(&self, bins: [(usize, usize); 2], d2: f64) -> bool {
        bins.iter().all(|&(s, e)| self.depth[s..e].iter().all(|&r| r * (1.0 + REL) < d2))
    }

    /// The bins a box covers as seen from `x` (outside it), or `None` when `x` is inside.
    fn box_bins(&self, b: &Box2) -> Option<[(usize, usize); 2]> {
        self.corner_bins([b[0], b[1]], [b[2], b[3]])
    }

    /// [`DepthBuffer::box_bins`] of the box from `lo` to `hi`.
    fn corner_bins(&self, lo: [f64; 2], hi: [f64; 2]) -> Option<[(usize, usize); 2]> {
        let x = self.x;
        if x.x >= lo[0] && x.x <= hi[0] && x.y >= lo[1] && x.y <= hi[1] {
            return None;
        }
        let c = angle(x, Coord { x: 0.5 * (lo[0] + hi[0]), y: 0.5 * (lo[1] + hi[1]) });
        let (mut rmin, mut rmax) = (0.0f64, 0.0f64);
        for (px, py) in [(lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])] {
            let mut r = pseudo(px - x.x, py - x.y) - c;
            if r > 2.0 {
                r -= TURN;
            } else if r < -2.0 {
                r += TURN;
            }
            rmin = rmin.min(r);
            rmax = rmax.max(r);
        }
        let (mut a, mut z) = (c + rmin, c + rmax);
        if a < 0.0 {
            a += TURN;
        }
        if z >= TURN {
            z -= TURN;
        }
        // Every bin the range touches (not only inner ones): all must be hidden.
        let bin = |v: f64| ((v / BIN_W).floor() as usize).min(BINS - 1);
        let (ba, bz) = (bin(a), bin(z));
        Some(if ba <= bz && a <= z { [(ba, bz + 1), (0, 0)] } else { [(ba, BINS), (0, bz + 1)] })
    }
}

/// Calls `visit` with every point of `points` (indexed by `index`) that may be visible from `x`.
///
/// First an angular depth buffer is filled from the edges around `x` (walking the edge R-tree
/// nearest child first and skipping subtrees already hidden); then the node R-tree is walked and
/// a node is skipped when an edge spans its direction's bin closer than the node, because the
/// segment to it would properly cross that edge. Culling is conservative: the nodes passed to
/// `visit` still need the exact segment test, and no visible node is ever skipped. `blocked`
/// lists counter-clockwise wedges `(from, to)` known to be blocked at `x` (the corner of the node
/// at `x`); `skip` is a node never visited. [`Shadows`] culls several point sets from one point.
pub fn visible_candidates(
    fs: &FreeSpace,
    points: &[Coord<f64>],
    index: &NodeTree,
    x: Coord<f64>,
    blocked: &[(Coord<f64>, Coord<f64>)],
    skip: Option<u32>,
    visit: impl FnMut(u32),
) {
    Shadows::around(fs, x, blocked, f64::INFINITY).candidates(points, index, skip, visit);
}

/// The shadows the edges cast around a point, within a radius: built once, they cull any
/// number of point sets (the merged planner asks for obstacle corners and road nodes from the
/// same point).
///
/// ```
/// use geo::{coord, polygon};
/// use viaplan_geom::FreeSpace;
/// use viaplan_graph::{NodeTree, Shadows};
/// let fs = FreeSpace::new(&[polygon![(x: 1.0, y: -1.0), (x: 2.0, y: -1.0), (x: 2.0, y: 1.0), (x: 1.0, y: 1.0)]], None);
/// let pts = [coord! { x: 5.0, y: 0.3 }, coord! { x: 0.0, y: 5.0 }];
/// let tree = NodeTree::from_points(&pts);
/// let mut seen = Vec::new();
/// Shadows::around(&fs, coord! { x: 0.0, y: 0.0 }, &[], f64::INFINITY).candidates(&pts, &tree, None, |j| seen.push(j));
/// assert_eq!(seen, [1]); // the first point is behind the box
/// ```
pub struct Shadows {
    zb: DepthBuffer,
    r2: f64,
}

impl Shadows {
    /// Fills the depth buffer at `x` from the edges within `radius` (walking the edge R-tree
    /// nearest child first and skipping subtrees already hidden); `blocked` lists wedges known
    /// to be blocked at `x`.
    pub fn around(fs: &FreeSpace, x: Coord<f64>, blocked: &[(Coord<f64>, Coord<f64>)], radius: f64) -> Self {
        let r2 = radius * radius;
        let mut zb = DepthBuffer { x, depth: [f64::INFINITY; BINS] };
        for &(from, to) in blocked {
            zb.block(from, to);
        }
        let px = [x.x, x.y];
        let edges = fs.edges();
        let tree = fs.edge_tree();
        let mut stack: Vec<TreeNode> = tree.root().into_iter().collect();
        while let Some(p) = stack.pop() {
            let b = tree.node_box(p);
            let d2 = PackedTree::box_distance_2(b, px);
            if d2 > r2 {
                continue;
            }
            if let Some(bins) = zb.corner_bins([b[0], b[1]], [b[2], b[3]]) {
                if zb.hidden(bins, d2) {
                    continue;
                }
            }
            let mut parents: Vec<(f64, TreeNode)> = Vec::new();
            for (c, b) in tree.children(p) {
                match c {
                    TreeChild::Item(id) => {
                        let e = &edges[id as usize];
                        if e.a != x && e.b != x {
                            zb.add_edge(e.a, e.b);
                        }
                    }
                    TreeChild::Node(q) => parents.push((PackedTree::box_distance_2(b, px), q)),
                }
            }
            // Nearest last, so it is walked first.
            parents.sort_by(|a, b| b.0.total_cmp(&a.0));
            stack.extend(parents.into_iter().map(|(_, q)| q));
        }
        Shadows { zb, r2 }
    }

    /// Calls `visit` with every point of `points` (indexed by `index`) within the radius that
    /// no shadow hides; `skip` is never visited.
    pub fn candidates(&self, points: &[Coord<f64>], index: &NodeTree, skip: Option<u32>, mut visit: impl FnMut(u32)) {
        let (zb, r2, x) = (&self.zb, self.r2, self.zb.x);
        let px = [x.x, x.y];
        let tree = &index.tree;
        let mut nstack: Vec<TreeNode> = tree.root().into_iter().collect();
        while let Some(n) = nstack.pop() {
            let b = tree.node_box(n);
            let d2 = PackedTree::box_distance_2(b, px);
            if d2 > r2 {
                continue;
            }
            if let Some(bins) = zb.box_bins(b) {
                if zb.hidden(bins, d2) {
                    continue;
                }
            }
            for (c, _) in tree.children(n) {
                match c {
                    TreeChild::Item(node) => {
                        let pos = points[node as usize];
                        if Some(node) == skip || pos == x {
                            continue;
                        }
                        let k = ((angle(x, pos) / BIN_W).floor() as usize).min(BINS - 1);
                        let d2 = (pos.x - x.x) * (pos.x - x.x) + (pos.y - x.y) * (pos.y - x.y);
                        if d2 > r2 || zb.depth[k] * (1.0 + REL) < d2 {
                            continue;
                        }
                        visit(node);
                    }
                    TreeChild::Node(m) => nstack.push(m),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inner_bins_stay_in_range_at_a_full_turn() {
        for lo in [0.0, TURN - 1e-12, TURN - 1e-10, TURN - BIN_W * 0.5, 3.999_999_999_5] {
            for hi in [0.0, 1e-12, 1.0, TURN - 1e-12] {
                for (a, b) in DepthBuffer::inner_bins(lo, hi) {
                    assert!(a <= b && b <= BINS, "{lo} {hi}: {a}..{b}");
                }
            }
        }
    }
}
