//! The free space of a configuration space: an R-tree of every boundary edge, the exact cone
//! at every vertex, and the point and segment tests built on them.

use crate::cone::{Cone, StoredCones, Wedge, angle_cmp};
use crate::measure::{closest_on_segment, signed_area2};
use crate::packed_tree::{Box2, EMPTY, PackedTree, hilbert_order};
use crate::predicates::{in_box, on_open_segment, orient};
use geo::{Coord, LineString, Polygon, Rect};
use rayon::prelude::*;
use std::cmp::Ordering;
use std::collections::HashMap;
use std::hash::BuildHasherDefault;

/// An edge of an obstacle or of the work-space boundary, directed so that the blocked side is on
/// its left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockedEdge {
    /// Start vertex.
    pub a: Coord<f64>,
    /// End vertex.
    pub b: Coord<f64>,
    /// Index of the start vertex in [`FreeSpace::vertices`].
    pub a_id: u32,
    /// Index of the end vertex in [`FreeSpace::vertices`].
    pub b_id: u32,
    /// The region (obstacle `i` is region `i`; boundary parts follow the obstacles).
    pub region: u32,
}

/// Selects the tree nodes whose boxes meet a segment (a slab test padded by a relative margin,
/// so it never misses; the exact test follows).
struct SegmentSelection {
    p: [f64; 2],
    inv: [f64; 2],
    bbox: Box2,
    pad: f64,
}

impl SegmentSelection {
    fn new(p: Coord<f64>, q: Coord<f64>) -> Self {
        let d = [q.x - p.x, q.y - p.y];
        let scale = p.x.abs().max(p.y.abs()).max(q.x.abs()).max(q.y.abs()).max(1.0);
        SegmentSelection {
            p: [p.x, p.y],
            inv: [1.0 / d[0], 1.0 / d[1]],
            bbox: [p.x.min(q.x), p.y.min(q.y), p.x.max(q.x), p.y.max(q.y)],
            pad: scale * 1e-12,
        }
    }

    fn meets(&self, env: &Box2) -> bool {
        let (lo, hi) = ([env[0], env[1]], [env[2], env[3]]);
        let (blo, bhi) = ([self.bbox[0], self.bbox[1]], [self.bbox[2], self.bbox[3]]);
        if lo[0] > bhi[0] + self.pad
            || hi[0] < blo[0] - self.pad
            || lo[1] > bhi[1] + self.pad
            || hi[1] < blo[1] - self.pad
        {
            return false;
        }
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for k in 0..2 {
            if !self.inv[k].is_finite() {
                continue; // parallel to this axis: the box test above decided
            }
            let a = (lo[k] - self.pad - self.p[k]) * self.inv[k];
            let b = (hi[k] + self.pad - self.p[k]) * self.inv[k];
            let (a, b) = if a < b { (a, b) } else { (b, a) };
            t0 = t0.max(a);
            t1 = t1.min(b);
        }
        t0 <= t1 + 1e-9
    }
}

/// The closed free space of a configuration space, ready for exact queries.
///
/// The free space is the closure of the work-space interior (the whole plane when there is no
/// boundary) minus the interiors of the obstacles; obstacles may touch or overlap. Paths may run
/// along edges, but never through a zero-width gap: a point where two obstacles touch, an edge
/// two obstacles share, an obstacle lying along the boundary.
///
/// ```
/// use viaplan_geom::FreeSpace;
/// use geo::{coord, polygon};
/// let a = polygon![(x: 2., y: 2.), (x: 4., y: 2.), (x: 4., y: 4.), (x: 2., y: 4.)];
/// let b = polygon![(x: 4., y: 4.), (x: 6., y: 4.), (x: 6., y: 6.), (x: 4., y: 6.)];
/// let fs = FreeSpace::new(&[a, b], None);
/// let (p, q) = (coord! {x: 3., y: 5.}, coord! {x: 5., y: 3.});
/// // The straight line would slip through the corner where the squares touch: closed.
/// assert!(!fs.segment_free(p, &fs.cone_at(p), q, &fs.cone_at(q)));
/// ```
#[derive(Debug, Clone)]
pub struct FreeSpace {
    vertices: Vec<Coord<f64>>,
    cones: Vec<Cone>,
    edges: Vec<BlockedEdge>,
    /// Every edge's box (packed, saved as its order).
    tree: PackedTree,
    n_obstacles: u32,
    has_boundary: bool,
    bbox: Option<Rect<f64>>,
    /// Per vertex: the wedges of the rings with a corner there, and their regions.
    corner_wedges: Corners,
    /// Regions (obstacles, then boundary regions).
    regions: u32,
    /// Each region's bounding box, for the inside tests (a region without edges has an empty
    /// box).
    region_boxes: PackedTree,
    /// The box of each region.
    region_box: Vec<Box2>,
    /// Where each region's edges start in `edges` (they come region by region), then the end.
    region_edges: Vec<u32>,
    /// The regions with more than [`SMALL_REGION`] edges but at most half of all, by region,
    /// each with a tree of its own edges (item `i`: edge `region_edges[r] + i`): an inside
    /// test's ray walks only that region's edges, not every edge along it (Monaco's buildings:
    /// a harbour of 1,500 edges whose box holds much of the town). Not saved: rebuilt on
    /// loading from the edges.
    region_trees: Vec<(u32, PackedTree)>,
}

/// Per vertex, the corner wedges of the rings with a corner there and their regions, in one
/// list (CSR: a prepared map loads them without an allocation per vertex).
#[derive(Debug, Clone, Default)]
struct Corners {
    off: Vec<u32>,
    list: Vec<(Wedge, u32)>,
}

impl Corners {
    /// The corners `(vertex, wedge, region)` listed per vertex, vertex `v` becoming
    /// `new_of[v]`; each vertex's corners keep the order they came in.
    fn by_vertex(new_of: &[u32], corners: Vec<(u32, Wedge, u32)>) -> Self {
        let mut off = vec![0u32; new_of.len() + 1];
        for &(v, _, _) in &corners {
            off[new_of[v as usize] as usize + 1] += 1;
        }
        for i in 0..new_of.len() {
            off[i + 1] += off[i];
        }
        let mut fill = off.clone();
        let none = (Wedge { from: Coord::zero(), to: Coord::zero() }, 0);
        let mut list = vec![none; corners.len()];
        for (v, w, r) in corners {
            let slot = &mut fill[new_of[v as usize] as usize];
            list[*slot as usize] = (w, r);
            *slot += 1;
        }
        Corners { off, list }
    }

    fn of(&self, v: usize) -> &[(Wedge, u32)] {
        &self.list[self.off[v] as usize..self.off[v + 1] as usize]
    }

    fn of_mut(&mut self, v: usize) -> &mut [(Wedge, u32)] {
        &mut self.list[self.off[v] as usize..self.off[v + 1] as usize]
    }
}

/// An edge's box.
fn edge_box(e: &BlockedEdge) -> Box2 {
    [e.a.x.min(e.b.x), e.a.y.min(e.b.y), e.a.x.max(e.b.x), e.a.y.max(e.b.y)]
}

/// The box of every edge, and of every region (empty for a region without edges).
fn boxes(edges: &[BlockedEdge], regions: u32) -> (Vec<Box2>, Vec<Box2>) {
    let edge_boxes = edges.iter().map(edge_box);
    let mut region_boxes = vec![EMPTY; regions as usize];
    for e in edges {
        let Some(b) = region_boxes.get_mut(e.region as usize) else { continue };
        for p in [e.a, e.b] {
            *b = [b[0].min(p.x), b[1].min(p.y), b[2].max(p.x), b[3].max(p.y)];
        }
    }
    (edge_boxes.collect(), region_boxes)
}

/// How the edge `a -> b` crosses the ray from `x` toward +x: +1 upward with `x` on its left,
/// -1 downward with `x` on its right, else 0 (half-open in y, so a vertex on the ray counts
/// once).
fn crossing(a: Coord<f64>, b: Coord<f64>, x: Coord<f64>) -> i64 {
    if a.y <= x.y && x.y < b.y && orient(a, b, x) > 0 {
        1
    } else if b.y <= x.y && x.y < a.y && orient(a, b, x) < 0 {
        -1
    } else {
        0
    }
}

/// Where each region's edges start, then the end; `None` unless the edges come region by
/// region.
fn region_edges(edges: &[BlockedEdge], regions: u32) -> Option<Vec<u32>> {
    if !edges.windows(2).all(|w| w[0].region <= w[1].region) || edges.iter().any(|e| e.region >= regions) {
        return None;
    }
    Some((0..=regions).map(|r| edges.partition_point(|e| e.region < r) as u32).collect())
}

/// Below this many vertices a free space is built on the calling thread alone, and so are the
/// obstacle planner's mesh and visibility graph over it: handing work to rayon's pool and
/// waiting for it costs more than the second core saves there (arena's preparation, min of 16
/// alternating runs: 0.534 -> 0.448 ms). v1000 (1,000 vertices) gains from the second core
/// when it is free (3.3 ms in one bench run, 4.5-4.8 ms on one thread).
pub const PARALLEL_MIN_VERTICES: usize = 512;

/// Up to this many edges, a region's inside test counts its own edges' crossings directly
/// instead of walking the edge tree along a ray.
const SMALL_REGION: u32 = 64;

/// The trees of [`FreeSpace`]'s `region_trees`: every region with more than [`SMALL_REGION`]
/// edges and at most half of all (a bigger one is most of what the edge tree holds anyway).
fn region_trees(edges: &[BlockedEdge], region_edges: &[u32]) -> Vec<(u32, PackedTree)> {
    let half = edges.len() / 2;
    let big: Vec<u32> = (0..region_edges.len().saturating_sub(1) as u32)
        .filter(|&r| {
            let k = (region_edges[r as usize + 1] - region_edges[r as usize]) as usize;
            k > SMALL_REGION as usize && k <= half
        })
        .collect();
    let tree_of = |r: u32| {
        let own = &edges[region_edges[r as usize] as usize..region_edges[r as usize + 1] as usize];
        (r, PackedTree::new(&own.iter().map(edge_box).collect::<Vec<_>>()))
    };
    // On this thread for a small space, as every other step of its preparation: the parallel
    // iterator started rayon's pool on arena for no tree at all.
    if edges.len() < PARALLEL_MIN_VERTICES {
        big.into_iter().map(tree_of).collect()
    } else {
        big.into_par_iter().map(tree_of).collect()
    }
}

/// The shortest way out of the box `(lo, hi)` from `x` inside it: `+x`, `+y`, `-x` or `-y`
/// (0 to 3), with the ray's box. Each way is a rotation of the `+x` ray ([`turned`]).
fn way_out(x: Coord<f64>, (lo, hi): ([f64; 2], [f64; 2])) -> (u8, Box2) {
    let ways = [hi[0] - x.x, hi[1] - x.y, x.x - lo[0], x.y - lo[1]];
    let way = (0..4).min_by(|&i, &j| ways[i].total_cmp(&ways[j])).unwrap_or(0);
    let env = match way {
        0 => [x.x, x.y, hi[0], x.y],
        1 => [x.x, x.y, x.x, hi[1]],
        2 => [lo[0], x.y, x.x, x.y],
        _ => [x.x, lo[1], x.x, x.y],
    };
    (way as u8, env)
}

/// `p` turned so that way `way` of [`way_out`] becomes `+x` (rotations keep orientation, so
/// [`crossing`] counts the same).
#[inline]
fn turned(p: Coord<f64>, way: u8) -> Coord<f64> {
    match way {
        0 => p,
        1 => Coord { x: p.y, y: -p.x },
        2 => Coord { x: -p.x, y: -p.y },
        _ => Coord { x: -p.y, y: p.x },
    }
}

/// The packed trees of the edges and of the regions' boxes, and the regions' boxes (the same
/// edges always give the same trees).
fn trees(edges: &[BlockedEdge], regions: u32) -> (PackedTree, PackedTree, Vec<Box2>) {
    let (e, r) = boxes(edges, regions);
    (PackedTree::new(&e), PackedTree::new(&r), r)
}

impl viaplan_store::Flat for BlockedEdge {
    const SIZE: usize = 44;
    fn put(&self, out: &mut Vec<u8>) {
        self.a.put(out);
        self.b.put(out);
        for x in [self.a_id, self.b_id, self.region] {
            x.put(out);
        }
    }
    fn get(b: &[u8]) -> Self {
        BlockedEdge {
            a: Coord::get(&b[..16]),
            b: Coord::get(&b[16..32]),
            a_id: u32::get(&b[32..36]),
            b_id: u32::get(&b[36..40]),
            region: u32::get(&b[40..44]),
        }
    }
}

/// A free space as prepared files store it: flat arrays; the trees as their item orders.
#[derive(serde::Serialize, serde::Deserialize)]
struct Stored {
    #[serde(with = "viaplan_store::flat")]
    vertices: Vec<Coord<f64>>,
    cones: StoredCones,
    #[serde(with = "viaplan_store::flat")]
    edges: Vec<BlockedEdge>,
    n_obstacles: u32,
    has_boundary: bool,
    bbox: Option<Rect<f64>>,
    #[serde(with = "viaplan_store::flat")]
    corner_offsets: Vec<u32>,
    #[serde(with = "viaplan_store::flat")]
    corner_wedges: Vec<(Wedge, u32)>,
    regions: u32,
    #[serde(with = "viaplan_store::flat")]
    edge_order: Vec<u32>,
    #[serde(with = "viaplan_store::flat")]
    region_order: Vec<u32>,
}

impl serde::Serialize for FreeSpace {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Stored {
            vertices: self.vertices.clone(),
            cones: StoredCones::new(&self.cones),
            edges: self.edges.clone(),
            n_obstacles: self.n_obstacles,
            has_boundary: self.has_boundary,
            bbox: self.bbox,
            corner_offsets: self.corner_wedges.off.clone(),
            corner_wedges: self.corner_wedges.list.clone(),
            regions: self.regions,
            edge_order: self.tree.order().to_vec(),
            region_order: self.region_boxes.order().to_vec(),
        }
        .serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for FreeSpace {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let st = Stored::deserialize(d)?;
        let n = st.vertices.len();
        let ids_ok = st.edges.iter().all(|e| (e.a_id as usize) < n && (e.b_id as usize) < n && e.region < st.regions);
        // Every region has edges: a count beyond them is damage (and must not size a buffer);
        // coordinates are finite (the trees' boxes are built from them).
        let finite = |c: &Coord<f64>| c.x.is_finite() && c.y.is_finite();
        let coords_ok = st.vertices.iter().all(finite) && st.edges.iter().all(|e| finite(&e.a) && finite(&e.b));
        let corners_ok = st.corner_offsets.len() == n + 1
            && st.corner_offsets.first() == Some(&0)
            && st.corner_offsets.windows(2).all(|w| w[0] <= w[1])
            && st.corner_offsets.last().is_some_and(|&l| l as usize == st.corner_wedges.len());
        if !corners_ok || !ids_ok || !coords_ok || st.regions as usize > st.edges.len() + 1 {
            return Err(D::Error::custom("the free space's edges and corners do not match its vertices"));
        }
        let unpack = || {
            let (e, r) = boxes(&st.edges, st.regions);
            let tree = PackedTree::from_order(&e, st.edge_order).map_err(|m| format!("the free space's edges: {m}"))?;
            let regions =
                PackedTree::from_order(&r, st.region_order).map_err(|m| format!("the free space's regions: {m}"))?;
            Ok::<_, String>((tree, regions, r))
        };
        // At once when big (a small map loads faster without starting the thread pool).
        let (trees, cones) =
            if n >= 20_000 { rayon::join(unpack, || st.cones.cones()) } else { (unpack(), st.cones.cones()) };
        let cones = cones.map_err(D::Error::custom)?;
        if cones.len() != n {
            return Err(D::Error::custom("the free space has a cone per vertex"));
        }
        let (tree, region_boxes, region_box) = trees.map_err(D::Error::custom)?;
        let region_edges = region_edges(&st.edges, st.regions)
            .ok_or_else(|| D::Error::custom("the free space's edges do not come region by region"))?;
        let region_trees = region_trees(&st.edges, &region_edges);
        Ok(FreeSpace {
            vertices: st.vertices,
            cones,
            edges: st.edges,
            tree,
            n_obstacles: st.n_obstacles,
            has_boundary: st.has_boundary,
            bbox: st.bbox,
            corner_wedges: Corners { off: st.corner_offsets, list: st.corner_wedges },
            regions: st.regions,
            region_boxes,
            region_box,
            region_edges,
            region_trees,
        })
    }
}

/// Hashes a point's key (its two coordinates' bits) by a few multiplications: the free space
/// numbers its vertices through a map of them, a few hundred nanoseconds a vertex with the
/// standard hasher. The points come from the map, not from an adversary of the hash.
#[derive(Default)]
struct PointHasher(u64);

impl std::hash::Hasher for PointHasher {
    fn finish(&self) -> u64 {
        // MurmurHash3's finaliser: every bit of the state reaches the low bits a table uses
        // (integer coordinates have no low mantissa bits).
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^ (h >> 33)
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

fn key(c: Coord<f64>) -> (u64, u64) {
    // +0.0 and -0.0 are the same point.
    ((c.x + 0.0).to_bits(), (c.y + 0.0).to_bits())
}

fn ring_coords(ls: &LineString<f64>) -> Vec<Coord<f64>> {
    let mut v = ls.0.clone();
    if v.len() > 1 && v.first() == v.last() {
        v.pop();
    }
    v
}

impl FreeSpace {
    /// Prepares the free space of `obstacles` (blocked inside; holes are free) within the
    /// `boundary` regions (free inside; `None` for the unbounded plane).
    ///
    /// Rings may have any orientation. Cost: O(n log n) for n vertices, plus one ray cast per
    /// vertex that lies inside the bounding box of another obstacle.
    pub fn new(obstacles: &[Polygon<f64>], boundary: Option<&[Polygon<f64>]>) -> Self {
        Self::new_alongside(obstacles, boundary, |_, _, _| ()).0
    }

    /// [`FreeSpace::new`], running `alongside` on its vertices, edges and box (as
    /// [`FreeSpace::vertices`], [`FreeSpace::edges`] and [`FreeSpace::bbox`] give them) on
    /// another thread while the vertices' cones are prepared: work that needs only those, such
    /// as a triangulation, is done in the meantime.
    ///
    /// ```
    /// use geo::polygon;
    /// use viaplan_geom::FreeSpace;
    /// let sq = polygon![(x: 0., y: 0.), (x: 2., y: 0.), (x: 2., y: 2.), (x: 0., y: 2.)];
    /// let (fs, n) = FreeSpace::new_alongside(&[sq], None, |vertices, _, _| vertices.len());
    /// assert_eq!(n, fs.vertices().len());
    /// ```
    pub fn new_alongside<T: Send>(
        obstacles: &[Polygon<f64>],
        boundary: Option<&[Polygon<f64>]>,
        alongside: impl FnOnce(&[Coord<f64>], &[BlockedEdge], Option<Rect<f64>>) -> T + Send,
    ) -> (Self, T) {
        let mut vertices: Vec<Coord<f64>> = Vec::new();
        let mut ids: HashMap<(u64, u64), u32, BuildHasherDefault<PointHasher>> = HashMap::default();
        let mut edges: Vec<BlockedEdge> = Vec::new();
        // Every ring corner: its vertex, its ring's wedge there and its region (one list, no
        // list per vertex: they become `Corners` by a counting sort).
        let mut corner_wedges: Vec<(u32, Wedge, u32)> = Vec::new();
        let mut add_ring = |ring: Vec<Coord<f64>>,
                            region: u32,
                            vertices: &mut Vec<Coord<f64>>,
                            corner_wedges: &mut Vec<(u32, Wedge, u32)>| {
            let n = ring.len();
            if n < 3 {
                return;
            }
            let vid: Vec<u32> = ring
                .iter()
                .map(|&c| {
                    *ids.entry(key(c)).or_insert_with(|| {
                        vertices.push(c);
                        (vertices.len() - 1) as u32
                    })
                })
                .collect();
            for i in 0..n {
                let (prev, cur, next) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
                if cur == next {
                    continue;
                }
                corner_wedges.push((vid[i], Wedge { from: next, to: prev }, region));
                edges.push(BlockedEdge { a: cur, b: next, a_id: vid[i], b_id: vid[(i + 1) % n], region });
            }
        };
        let mut regions = 0u32;
        for poly in obstacles {
            // Blocked on the left: exterior counter-clockwise, holes clockwise.
            let mut ext = ring_coords(poly.exterior());
            if signed_area2(&ext) < 0.0 {
                ext.reverse();
            }
            add_ring(ext, regions, &mut vertices, &mut corner_wedges);
            for h in poly.interiors() {
                let mut hole = ring_coords(h);
                if signed_area2(&hole) > 0.0 {
                    hole.reverse();
                }
                add_ring(hole, regions, &mut vertices, &mut corner_wedges);
            }
            regions += 1;
        }
        let n_obstacles = regions;
        let has_boundary = boundary.is_some();
        for poly in boundary.unwrap_or(&[]) {
            // The outside is blocked: exterior clockwise.
            let mut ext = ring_coords(poly.exterior());
            if signed_area2(&ext) > 0.0 {
                ext.reverse();
            }
            add_ring(ext, regions, &mut vertices, &mut corner_wedges);
            for h in poly.interiors() {
                let mut hole = ring_coords(h);
                if signed_area2(&hole) < 0.0 {
                    hole.reverse();
                }
                add_ring(hole, regions, &mut vertices, &mut corner_wedges);
            }
            regions += 1;
        }
        // Vertices numbered along a Hilbert curve (the rings come in the map's order, often
        // scattered over it): whatever walks the space, a visibility expansion above all, reads
        // the vertices it meets from nearby memory.
        let order = hilbert_order(&vertices.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>());
        let mut new_of = vec![0u32; order.len()];
        for (i, &v) in order.iter().enumerate() {
            new_of[v as usize] = i as u32;
        }
        let vertices: Vec<Coord<f64>> = order.iter().map(|&v| vertices[v as usize]).collect();
        let mut corner_wedges = Corners::by_vertex(&new_of, corner_wedges);
        for e in &mut edges {
            (e.a_id, e.b_id) = (new_of[e.a_id as usize], new_of[e.b_id as usize]);
        }
        for (v, &p) in vertices.iter().enumerate() {
            repair_pinch(p, corner_wedges.of_mut(v));
        }
        let (tree, region_boxes, region_box) = trees(&edges, regions);
        let region_edges = region_edges(&edges, regions).expect("rings are added region by region");
        let region_trees = region_trees(&edges, &region_edges);
        let bbox = if vertices.is_empty() {
            None
        } else {
            let (mut lo, mut hi) = (vertices[0], vertices[0]);
            for v in &vertices {
                lo = Coord { x: lo.x.min(v.x), y: lo.y.min(v.y) };
                hi = Coord { x: hi.x.max(v.x), y: hi.y.max(v.y) };
            }
            Some(Rect::new(lo, hi))
        };
        let mut fs = FreeSpace {
            vertices,
            cones: Vec::new(),
            edges,
            tree,
            n_obstacles,
            has_boundary,
            bbox,
            corner_wedges,
            regions,
            region_boxes,
            region_box,
            region_edges,
            region_trees,
        };
        // In parallel: each cone may cast a ray (deterministic, `collect` keeps the order).
        // A small space is done on this thread ([`PARALLEL_MIN_VERTICES`]).
        let cone = |i: usize| fs.cone_with_corners(fs.vertices[i], fs.corner_wedges.of(i));
        let n = fs.vertices.len();
        let (cones, other) = if n < PARALLEL_MIN_VERTICES {
            ((0..n).map(cone).collect(), alongside(&fs.vertices, &fs.edges, fs.bbox))
        } else {
            rayon::join(
                || (0..n).into_par_iter().map(cone).collect::<Vec<Cone>>(),
                || alongside(&fs.vertices, &fs.edges, fs.bbox),
            )
        };
        fs.cones = cones;
        (fs, other)
    }

    /// The cone at `x` with query-local convex polygons `extra` (counter-clockwise rings without
    /// the closing point) blocked as well: what a path may do at `x` when those polygons are
    /// laid over this free space, without rebuilding it.
    ///
    /// ```
    /// use geo::{coord, polygon};
    /// use viaplan_geom::FreeSpace;
    /// let fs = FreeSpace::new(&[polygon![(x: 1.0, y: 1.0), (x: 2.0, y: 1.0), (x: 2.0, y: 2.0), (x: 1.0, y: 2.0)]], None);
    /// // A square touching the obstacle's corner (1, 1) from the south-west closes the point.
    /// let sq = vec![coord! { x: 0.0, y: 0.0 }, coord! { x: 1.0, y: 0.0 }, coord! { x: 1.0, y: 1.0 }, coord! { x: 0.0, y: 1.0 }];
    /// let c = fs.cone_with(coord! { x: 1.0, y: 1.0 }, &[sq]);
    /// assert!(c.is_free());
    /// assert!(!c.passes(coord! { x: 0.0, y: 2.0 }, coord! { x: 2.0, y: 0.0 }));
    /// assert!(fs.cone_at(coord! { x: 1.0, y: 1.0 }).passes(coord! { x: 0.0, y: 2.0 }, coord! { x: 2.0, y: 0.0 }));
    /// ```
    pub fn cone_with(&self, x: Coord<f64>, extra: &[Vec<Coord<f64>>]) -> Cone {
        let mut wedges: Vec<(Wedge, u32)> = Vec::new();
        let at = [x.x, x.y, x.x, x.y];
        if let Some(e) = self.tree.intersecting(at).map(|i| &self.edges[i as usize]).find(|e| e.a == x) {
            wedges.extend_from_slice(self.corner_wedges.of(e.a_id as usize));
        }
        for (k, ring) in extra.iter().enumerate() {
            let region = self.regions + k as u32;
            let n = ring.len();
            let mut inside = n >= 3;
            for i in 0..n {
                let (prev, cur, next) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
                if cur == x {
                    wedges.push((Wedge { from: next, to: prev }, region));
                } else if on_open_segment(cur, next, x) {
                    wedges.push((Wedge { from: next, to: cur }, region));
                }
                inside &= orient(cur, next, x) > 0;
            }
            if inside {
                return Cone::blocked(x);
            }
        }
        self.cone_with_corners(x, &wedges)
    }

    /// The cone at `x`, given the corner wedges of rings that have a vertex at `x`.
    fn cone_with_corners(&self, x: Coord<f64>, corners: &[(Wedge, u32)]) -> Cone {
        // Edges that pass through x in their interior block a half-plane each.
        let mut through: Vec<(Wedge, u32)> = Vec::new();
        for i in self.tree.intersecting([x.x, x.y, x.x, x.y]) {
            let e = &self.edges[i as usize];
            if on_open_segment(e.a, e.b, x) {
                through.push((Wedge { from: e.b, to: e.a }, e.region));
            }
        }
        if let ([(wedge, region)], []) = (corners, &through[..]) {
            // A plain corner of one ring (nearly every vertex): no list to build.
            return if self.strictly_blocked(x, &[*region]) {
                Cone::blocked(x)
            } else {
                Cone::from_wedges(x, &[*wedge])
            };
        }
        let wedges: Vec<(Wedge, u32)> = corners.iter().chain(&through).copied().collect();
        let mut touching: Vec<u32> = wedges.iter().map(|w| w.1).collect();
        touching.sort_unstable();
        touching.dedup();
        if self.strictly_blocked(x, &touching) {
            return Cone::blocked(x);
        }
        let w: Vec<Wedge> = wedges.into_iter().map(|w| w.0).collect();
        Cone::from_wedges(x, &w)
    }

    /// `x` lies strictly inside an obstacle, or strictly outside every boundary region, counting
    /// only regions not in `touching` (sorted; regions whose boundary passes through `x`).
    fn strictly_blocked(&self, x: Coord<f64>, touching: &[u32]) -> bool {
        let boundary_touched = touching.iter().any(|&r| r >= self.n_obstacles);
        if let Some(bb) = self.bbox {
            let outside_bbox = x.x < bb.min().x || x.x > bb.max().x || x.y < bb.min().y || x.y > bb.max().y;
            if outside_bbox {
                return self.has_boundary; // no obstacle reaches it; outside any boundary
            }
        } else {
            return false;
        }
        // Only the regions whose box holds x can hold x. A small region counts its own edges'
        // crossings of the +x ray; a big one with a tree of its own edges casts a ray through
        // that tree; the rest share one ray from x to the nearest side of their boxes, through
        // the edge tree. Each way the crossings give each region's winding number (x lies on no
        // candidate's boundary, so any ray gives the same), summed apart for obstacles and for
        // boundary regions.
        let mut winds = [0i64; 2];
        let kind = |r: u32| usize::from(r >= self.n_obstacles);
        let mut candidates: Vec<u32> = Vec::new();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for r in self.region_boxes.intersecting([x.x, x.y, x.x, x.y]) {
            if touching.binary_search(&r).is_ok() {
                continue;
            }
            let (first, end) = (self.region_edges[r as usize], self.region_edges[r as usize + 1]);
            if end - first <= SMALL_REGION {
                winds[kind(r)] +=
                    self.edges[first as usize..end as usize].iter().map(|e| crossing(e.a, e.b, x)).sum::<i64>();
                continue;
            }
            if let Ok(k) = self.region_trees.binary_search_by_key(&r, |t| t.0) {
                winds[kind(r)] += self.own_tree_winding(x, r, &self.region_trees[k].1);
                continue;
            }
            candidates.push(r);
            let env = self.region_box[r as usize];
            lo = [lo[0].min(env[0]), lo[1].min(env[1])];
            hi = [hi[0].max(env[2]), hi[1].max(env[3])];
        }
        if !candidates.is_empty() {
            self.ray_windings(x, &mut candidates, (lo, hi), |r, w| winds[kind(r)] += w);
        }
        // Obstacles wind +1 around their inside; boundary regions (clockwise) wind -1.
        winds[0] > 0 || (self.has_boundary && !boundary_touched && winds[1] == 0)
    }

    /// The winding number of region `r` around `x` (not on its boundary), by one ray from `x`
    /// out of the region's box through `tree`, the tree of its own edges (`region_trees`).
    fn own_tree_winding(&self, x: Coord<f64>, r: u32, tree: &PackedTree) -> i64 {
        let env = self.region_box[r as usize];
        let (way, ray) = way_out(x, ([env[0], env[1]], [env[2], env[3]]));
        let tx = turned(x, way);
        let own = &self.edges[self.region_edges[r as usize] as usize..self.region_edges[r as usize + 1] as usize];
        tree.intersecting(ray)
            .map(|i| {
                let e = &own[i as usize];
                crossing(turned(e.a, way), turned(e.b, way), tx)
            })
            .sum()
    }

    /// The crossings of the edges of `candidates` (regions) with one ray from `x` out of their
    /// boxes (`(lo, hi)`, their union), by the shortest way: `add(region, crossing)` for each.
    fn ray_windings(
        &self,
        x: Coord<f64>,
        candidates: &mut [u32],
        bounds: ([f64; 2], [f64; 2]),
        mut add: impl FnMut(u32, i64),
    ) {
        candidates.sort_unstable();
        let (way, env) = way_out(x, bounds);
        let tx = turned(x, way);
        for i in self.tree.intersecting(env) {
            let e = &self.edges[i as usize];
            if candidates.binary_search(&e.region).is_err() {
                continue;
            }
            add(e.region, crossing(turned(e.a, way), turned(e.b, way), tx));
        }
    }

    /// The cone of free directions at any point `x` (a vertex's cone is looked up, any other
    /// point's is computed from the edges through it).
    pub fn cone_at(&self, x: Coord<f64>) -> Cone {
        // A vertex? Look it up through the tree (its edges start there).
        for i in self.tree.intersecting([x.x, x.y, x.x, x.y]) {
            let e = &self.edges[i as usize];
            if e.a == x {
                return self.cones[e.a_id as usize].clone();
            }
        }
        self.cone_with_corners(x, &[])
    }

    /// `x` is in the closed free space and a path can start or end there.
    pub fn point_free(&self, x: Coord<f64>) -> bool {
        self.cone_at(x).is_free()
    }

    /// The distinct vertices of all obstacle and boundary rings.
    pub fn vertices(&self) -> &[Coord<f64>] {
        &self.vertices
    }

    /// The cone at vertex `i` of [`FreeSpace::vertices`].
    pub fn vertex_cone(&self, i: usize) -> &Cone {
        &self.cones[i]
    }

    /// All edges, directed with the blocked side on the left.
    pub fn edges(&self) -> &[BlockedEdge] {
        &self.edges
    }

    /// The bounding box of all vertices (`None` for an empty space).
    pub fn bbox(&self) -> Option<Rect<f64>> {
        self.bbox
    }

    /// The closed segment `p q` lies in the free space and passes through no zero-width gap.
    /// `cp` and `cq` are the cones at `p` and `q` ([`FreeSpace::cone_at`]).
    ///
    /// Exact: a segment is rejected when it properly crosses an edge, leaves `p` or `q` in a
    /// blocked direction, or passes through a vertex from one free sector into another. Only
    /// edges whose boxes meet the segment are examined (R-tree).
    pub fn segment_free(&self, p: Coord<f64>, cp: &Cone, q: Coord<f64>, cq: &Cone) -> bool {
        if p == q {
            return cp.is_free();
        }
        if cp.free_sector(q).is_none() || cq.free_sector(p).is_none() {
            return false;
        }
        self.segment_clear(p, q)
    }

    /// The open segment between `p` and `q` crosses no edge and passes every vertex on it
    /// within one free sector (the ends are the caller's to check with their cones).
    pub fn segment_clear(&self, p: Coord<f64>, q: Coord<f64>) -> bool {
        let sel = SegmentSelection::new(p, q);
        for i in self.tree.search(|b| sel.meets(b)) {
            let e = &self.edges[i as usize];
            let oa = orient(p, q, e.a);
            let ob = orient(p, q, e.b);
            if oa * ob < 0 {
                let op = orient(e.a, e.b, p);
                let oq = orient(e.a, e.b, q);
                if op * oq < 0 {
                    return false;
                }
            }
            if oa == 0 && e.a != p && e.a != q && in_box(p, q, e.a) && !self.cones[e.a_id as usize].passes(p, q) {
                return false;
            }
        }
        true
    }

    /// Indices into [`FreeSpace::edges`] in order of increasing distance from `x`, with the
    /// squared distance (floating point: for ordering and culling, not for decisions).
    pub fn edges_by_distance(&self, x: Coord<f64>) -> impl Iterator<Item = (u32, f64)> + '_ {
        self.tree.nearest([x.x, x.y], move |i| {
            let e = &self.edges[i as usize];
            let (_, q) = closest_on_segment(e.a, e.b, x);
            // Never below the box's (rounding), as the tree's order needs.
            ((q.x - x.x).powi(2) + (q.y - x.y).powi(2)).max(PackedTree::box_distance_2(&edge_box(e), [x.x, x.y]))
        })
    }

    /// The R-tree of all edges (for custom traversals such as visibility sweeps).
    pub fn edge_tree(&self) -> &PackedTree {
        &self.tree
    }

    /// Number of obstacle regions.
    pub fn obstacle_count(&self) -> usize {
        self.n_obstacles as usize
    }
}

/// Where a ring passes through vertex `v` more than once (a pinch: two cells of a grid map
/// touching at a corner, traced as one ring), its corner wedges depend on how the ring pairs
/// the edges at `v`: a ring that comes in from the south and leaves east, then comes in from
/// the north and leaves west, has two wedges of three quarters each, which block every
/// direction, while its edges (blocked on their left) block only the two quarters between them.
/// The blocked side of each edge decides, not the pairing: around `v`, the sector after a ray
/// out along an edge is blocked for the region and the sector after a ray in along one is free,
/// so each region's wedges run from each outgoing ray to the next ray, counter-clockwise. Kept
/// as they are when two of a region's rays share a direction (a spike) or the rays do not
/// alternate out and in (a region overlapping itself at `v`).
fn repair_pinch(v: Coord<f64>, wedges: &mut [(Wedge, u32)]) {
    if wedges.len() < 2 {
        return;
    }
    wedges.sort_by_key(|w| w.1);
    let mut i = 0;
    while i < wedges.len() {
        let region = wedges[i].1;
        let j = i + wedges[i..].iter().take_while(|w| w.1 == region).count();
        if j - i >= 2 {
            // (ray, outgoing): a wedge runs from the ray out along `from` to the ray in along `to`.
            let mut rays: Vec<(Coord<f64>, bool)> =
                wedges[i..j].iter().flat_map(|(w, _)| [(w.from, true), (w.to, false)]).collect();
            rays.sort_by(|a, b| angle_cmp(v, a.0, b.0));
            let n = rays.len();
            let distinct = (0..n).all(|k| angle_cmp(v, rays[k].0, rays[(k + 1) % n].0) != Ordering::Equal);
            let alternate = (0..n).all(|k| rays[k].1 != rays[(k + 1) % n].1);
            if distinct && alternate {
                let first = usize::from(!rays[0].1);
                for (slot, k) in (i..j).zip((first..n).step_by(2)) {
                    wedges[slot].0 = Wedge { from: rays[k].0, to: rays[(k + 1) % n].0 };
                }
            }
        }
        i = j;
    }
}
