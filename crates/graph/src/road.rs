//! The road network: road centre-lines split at every intersection into a directed graph.

use crate::dist;
use geo::Coord;
use rstar::{AABB, RTree, RTreeObject};
use std::collections::HashMap;
use viaplan_geom::orient;

/// A road as the network builder takes it.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadLine {
    /// At least two points.
    pub points: Vec<Coord<f64>>,
    /// Traversable only from the first point towards the last.
    pub oneway: bool,
}

/// Road centre-lines as a directed graph: road points and every intersection between roads
/// (crossings, T-junctions, collinear overlaps, a road crossing itself; found automatically, not
/// only at shared vertices) are nodes shared by the roads that meet there; consecutive nodes
/// along a road are edges, both ways unless the road is one-way. Deterministic.
///
/// ```
/// use viaplan_graph::{RoadLine, RoadNetwork};
/// use geo::coord;
/// let c = |x: f64, y: f64| coord! {x: x, y: y};
/// let net = RoadNetwork::build(&[
///     RoadLine { points: vec![c(0., 0.), c(10., 0.)], oneway: false },
///     RoadLine { points: vec![c(5., -5.), c(5., 5.)], oneway: true },
/// ]);
/// assert_eq!(net.node_count(), 5); // 4 ends and the crossing (5, 0)
/// assert_eq!(net.edge_count(), 6); // 2 x 2 both ways, 2 one way
/// ```
#[derive(Debug, Clone, Default)]
pub struct RoadNetwork {
    nodes: Vec<Coord<f64>>,
    offsets: Vec<u32>,
    targets: Vec<u32>,
    lengths: Vec<f64>,
    chains: Vec<Vec<u32>>,
    oneway: Vec<bool>,
}

struct Seg {
    id: usize,
    road: usize,
    index: usize,
    env: AABB<[f64; 2]>,
}

impl RTreeObject for Seg {
    type Envelope = AABB<[f64; 2]>;
    fn envelope(&self) -> Self::Envelope {
        self.env
    }
}

fn on_closed(a: Coord<f64>, b: Coord<f64>, x: Coord<f64>) -> bool {
    orient(a, b, x) == 0 && a.x.min(b.x) <= x.x && x.x <= a.x.max(b.x) && a.y.min(b.y) <= x.y && x.y <= a.y.max(b.y)
}

fn param(a: Coord<f64>, b: Coord<f64>, x: Coord<f64>) -> f64 {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    ((x.x - a.x) * dx + (x.y - a.y) * dy) / (dx * dx + dy * dy)
}

impl RoadNetwork {
    /// Builds the network. Roads with fewer than two distinct points are skipped (the map reader
    /// rejects them before).
    ///
    /// # Complexity
    /// O(s log s + k) for s road segments and k intersecting pairs (R-tree).
    pub fn build(roads: &[RoadLine]) -> Self {
        let mut segs = Vec::new();
        let mut ends: Vec<(Coord<f64>, Coord<f64>)> = Vec::new();
        for (r, road) in roads.iter().enumerate() {
            for (i, w) in road.points.windows(2).enumerate() {
                if w[0] != w[1] {
                    let id = ends.len();
                    ends.push((w[0], w[1]));
                    segs.push(Seg {
                        id,
                        road: r,
                        index: i,
                        env: AABB::from_corners([w[0].x, w[0].y], [w[1].x, w[1].y]),
                    });
                }
            }
        }
        // Split points of every segment as (parameter, point).
        let mut splits: Vec<Vec<(f64, Coord<f64>)>> = ends.iter().map(|&(a, b)| vec![(0.0, a), (1.0, b)]).collect();
        let tree = RTree::bulk_load(segs);
        for s in tree.iter() {
            let (a, b) = ends[s.id];
            for t in tree.locate_in_envelope_intersecting(&s.env) {
                if t.id <= s.id {
                    continue;
                }
                let (c, d) = ends[t.id];
                let adjacent = s.road == t.road && (s.index + 1 == t.index || t.index + 1 == s.index);
                let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
                if o1 * o2 < 0 && o3 * o4 < 0 {
                    // A proper crossing: one computed point, shared by both segments.
                    let (ex, ey) = (b.x - a.x, b.y - a.y);
                    let (fx, fy) = (d.x - c.x, d.y - c.y);
                    let u = ((c.x - a.x) * fy - (c.y - a.y) * fx) / (ex * fy - ey * fx);
                    let x = Coord { x: a.x + u * ex, y: a.y + u * ey };
                    splits[s.id].push((u, x));
                    splits[t.id].push((param(c, d, x), x));
                    continue;
                }
                // Touching: an end of one on the other (T-junctions, collinear overlaps).
                for (p, on, id) in [(c, (a, b), s.id), (d, (a, b), s.id), (a, (c, d), t.id), (b, (c, d), t.id)] {
                    if on_closed(on.0, on.1, p) && !(adjacent && (p == on.0 || p == on.1)) {
                        splits[id].push((param(on.0, on.1, p), p));
                    }
                }
            }
        }
        let mut ids: HashMap<(u64, u64), u32> = HashMap::new();
        let mut nodes = Vec::new();
        let mut node = |c: Coord<f64>, nodes: &mut Vec<Coord<f64>>| -> u32 {
            *ids.entry(((c.x + 0.0).to_bits(), (c.y + 0.0).to_bits())).or_insert_with(|| {
                nodes.push(c);
                (nodes.len() - 1) as u32
            })
        };
        let mut chains: Vec<Vec<u32>> = vec![Vec::new(); roads.len()];
        let mut seg_of_road = ends.iter().enumerate();
        let mut next_seg = seg_of_road.next();
        for (r, road) in roads.iter().enumerate() {
            let chain = &mut chains[r];
            for w in road.points.windows(2) {
                if w[0] == w[1] {
                    continue;
                }
                let Some((sid, _)) = next_seg else { break };
                next_seg = seg_of_road.next();
                let sp = &mut splits[sid];
                sp.sort_by(|p, q| p.0.total_cmp(&q.0));
                for &(_, c) in sp.iter() {
                    let n = node(c, &mut nodes);
                    if chain.last() != Some(&n) {
                        chain.push(n);
                    }
                }
            }
        }
        let mut arcs: Vec<(u32, u32)> = Vec::new();
        for (r, chain) in chains.iter().enumerate() {
            for w in chain.windows(2) {
                arcs.push((w[0], w[1]));
                if !roads[r].oneway {
                    arcs.push((w[1], w[0]));
                }
            }
        }
        arcs.sort_unstable();
        arcs.dedup();
        let n = nodes.len();
        let mut offsets = vec![0u32; n + 1];
        for &(u, _) in &arcs {
            offsets[u as usize + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let targets: Vec<u32> = arcs.iter().map(|a| a.1).collect();
        let lengths = arcs.iter().map(|&(u, v)| dist(nodes[u as usize], nodes[v as usize])).collect();
        RoadNetwork { nodes, offsets, targets, lengths, chains, oneway: roads.iter().map(|r| r.oneway).collect() }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of directed edges.
    pub fn edge_count(&self) -> usize {
        self.targets.len()
    }

    /// Node positions.
    pub fn nodes(&self) -> &[Coord<f64>] {
        &self.nodes
    }

    /// Directed edges out of node `i` with their lengths, by increasing target.
    pub fn out_edges(&self, i: usize) -> impl Iterator<Item = (u32, f64)> + '_ {
        let r = self.offsets[i] as usize..self.offsets[i + 1] as usize;
        self.targets[r.clone()].iter().copied().zip(self.lengths[r].iter().copied())
    }

    /// The nodes along road `r`, in the road's order.
    pub fn chain(&self, r: usize) -> &[u32] {
        &self.chains[r]
    }

    /// Number of roads.
    pub fn road_count(&self) -> usize {
        self.chains.len()
    }

    /// Road `r` is one-way.
    pub fn is_oneway(&self, r: usize) -> bool {
        self.oneway[r]
    }

    /// The point of road `r` closest to `p`: the chain edge index `k` (between `chain[k]` and
    /// `chain[k + 1]`), the parameter along it and the point. `None` for a road without edges.
    pub fn closest_on_road(&self, r: usize, p: Coord<f64>) -> Option<(usize, f64, Coord<f64>)> {
        let chain = &self.chains[r];
        let mut best: Option<(f64, usize, f64, Coord<f64>)> = None;
        for (k, w) in chain.windows(2).enumerate() {
            let (a, b) = (self.nodes[w[0] as usize], self.nodes[w[1] as usize]);
            let (t, c) = viaplan_geom::closest_on_segment(a, b, p);
            // Squared: the order is the same, and this runs for every road on every query.
            let d = (c.x - p.x) * (c.x - p.x) + (c.y - p.y) * (c.y - p.y);
            if best.is_none_or(|b| d < b.0) {
                best = Some((d, k, t, c));
            }
        }
        best.map(|(_, k, t, c)| (k, t, c))
    }
}
