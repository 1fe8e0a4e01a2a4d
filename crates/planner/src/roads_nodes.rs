//! The joins of every road node, found once at preparation (`RoadsOptions::node_joins`). A
//! query that starts or ends exactly at a road node (an address snapped to the network, a depot
//! at a junction, the pairs a contraction hierarchy of the roads alone answers) still joins
//! every road, by the paper's rule; but which of those joins can matter depends on the node
//! alone, not on the other end. So for each node:
//!
//! - only the roads that meet a face of the triangulation seen from the node (one triangular
//!   expansion) can have a clear leg: a clear leg's join is seen, so it lies in such a face,
//!   which its stretch meets ([`viaplan_mesh::FreeMesh::faces_crossed`], per stretch, once);
//!   their legs are checked, one segment for both ends;
//! - the start seeds (a road node reached through a clear join, at the factor times the leg
//!   plus the way along the stretch) that no other clear seed beats over the network, by
//!   [`crate::roads_seeds::undominated_within`] within a budget of nodes settled (the seeds not
//!   reached within it are kept: a superset); the same for the goal seeds, against the edges;
//! - the joins whose straight way along their own stretch, to a goal's join on the same stretch,
//!   no way over the network can match (the node's own roads reach the stretch's first node,
//!   then go along it, as cheaply): the only routes that meet no road node.
//!
//! A query between two road nodes is then one search of the hierarchy from the start's seeds to
//! the goal's, and the way along a stretch from the few joins left: the same costs as joining
//! every road at query time.

use crate::roads::{Join, RoadsPlanner, along, joined_legs};
use crate::roads_seeds::{Seed, cheapest_road_at, costs_of, undominated_within};

/// The most nodes one node's searches over the network settle at preparation: beyond, the
/// seeds left are kept (a superset, so the same costs) rather than searched for.
const SEARCH_BUDGET: usize = 1024;
use crate::{PlanResult, Status};
use geo::Coord;
use rayon::prelude::*;
use std::collections::HashMap;
use std::time::Instant;
use viaplan_geom::Cone;
use viaplan_graph::dist;
use viaplan_mesh::FreeMesh;

/// A start join whose way along its own stretch might be the best: road, chain edge,
/// parameter, point, and its off-road cost (the factor times the leg).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct AlongJoin {
    pub(crate) road: u32,
    pub(crate) k: u32,
    pub(crate) t: f64,
    pub(crate) p: [f64; 2],
    pub(crate) cost: f64,
}

impl AlongJoin {
    pub(crate) fn join(&self) -> Join {
        Join { k: self.k as usize, t: self.t, p: Coord { x: self.p[0], y: self.p[1] } }
    }
}

/// Lists per node, in one array with offsets.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct Lists<T> {
    offsets: Vec<u32>,
    items: Vec<T>,
}

impl<T> Default for Lists<T> {
    fn default() -> Self {
        Lists { offsets: Vec::new(), items: Vec::new() }
    }
}

impl<T> Lists<T> {
    fn from_parts(parts: Vec<Vec<T>>) -> Self {
        let mut offsets = Vec::with_capacity(parts.len() + 1);
        offsets.push(0u32);
        let mut items = Vec::with_capacity(parts.iter().map(Vec::len).sum());
        for p in parts {
            items.extend(p);
            offsets.push(items.len() as u32);
        }
        Lists { offsets, items }
    }

    fn get(&self, v: usize) -> &[T] {
        &self.items[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }

    fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
}

/// The prepared joins of every road node that is no copy (see the module's documentation).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct NodeJoins {
    /// (road node, cost from the start node, road) per node.
    starts: Lists<(u32, f64, u32)>,
    /// (road node, cost on to the goal node, road) per node.
    goals: Lists<(u32, f64, u32)>,
    along: Lists<AlongJoin>,
    /// Per node: its joins were kept (false where they were more than [`NODE_LIMIT`]: such a
    /// node's queries join every road at query time, as without node joins).
    kept: Vec<bool>,
}

/// The most seeds and joins kept for one node. In open ground a node sees most roads, and
/// seeds beyond the search budget are kept unsearched; past this many, a prepared query would
/// cost about as much as joining at query time, and memory would grow with the roads times the
/// nodes (Andorra: 1.2 GB), so the node is left to the query-time joins.
const NODE_LIMIT: usize = 512;

/// A seed as saved: (road node, cost, road).
type SavedSeed = (u32, f64, u32);

/// One node's start seeds, goal seeds and joins along their stretch.
type OneNode = (Vec<SavedSeed>, Vec<SavedSeed>, Vec<AlongJoin>);

/// A seed as saved.
fn saved(x: &Seed) -> SavedSeed {
    (x.0, x.1, x.2 as u32)
}

impl NodeJoins {
    /// Node `v`'s start seeds, goal seeds and joins along their stretch; `None` for a node
    /// without prepared joins.
    pub(crate) fn of(&self, v: u32) -> Option<(Vec<Seed>, Vec<Seed>, &[AlongJoin])> {
        let v = v as usize;
        if v >= self.starts.len() || !self.kept.get(v).copied().unwrap_or(false) {
            return None;
        }
        let seeds = |l: &[(u32, f64, u32)]| l.iter().map(|x| (x.0, x.1, x.2 as usize)).collect::<Vec<_>>();
        Some((seeds(self.starts.get(v)), seeds(self.goals.get(v)), self.along.get(v)))
    }

    /// The joins of every node of `p`'s network that is no copy, in parallel.
    pub(crate) fn build(p: &RoadsPlanner) -> Self {
        let net = &p.net;
        let faces = p.mesh.as_ref().map(|m| RoadFaces::new(p, m));
        // Every node up to the last that is no copy (copies come after the nodes they copy).
        let count = (0..net.node_count() as u32).filter(|&v| net.original(v) == v).max().map_or(0, |v| v + 1);
        // A node over the limit drops its lists as soon as they are found, so they never add
        // up in memory.
        let per: Vec<(OneNode, bool)> = (0..count)
            .into_par_iter()
            .map(|v| {
                let lists = if net.original(v) == v { one_node(p, faces.as_ref(), v) } else { Default::default() };
                if lists.0.len() + lists.1.len() + lists.2.len() <= NODE_LIMIT {
                    (lists, true)
                } else {
                    (Default::default(), false)
                }
            })
            .collect();
        let (mut starts, mut goals, mut along, mut kept) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for ((s, g, a), keep) in per {
            kept.push(keep);
            starts.push(s);
            goals.push(g);
            along.push(a);
        }
        NodeJoins {
            starts: Lists::from_parts(starts),
            goals: Lists::from_parts(goals),
            along: Lists::from_parts(along),
            kept,
        }
    }
}

/// The position of every node that is no copy, for finding a query point's node.
pub(crate) fn node_index(p: &RoadsPlanner) -> HashMap<(u64, u64), u32> {
    let net = &p.net;
    (0..net.node_count() as u32).filter(|&v| net.original(v) == v).map(|v| (key(net.nodes()[v as usize]), v)).collect()
}

/// A point as a key (0.0 and -0.0 alike).
pub(crate) fn key(p: Coord<f64>) -> (u64, u64) {
    ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits())
}

/// Which roads each face of the triangulation meets: (face, road) pairs sorted, and the roads
/// with a stretch outside the triangulation's frame (always looked at).
struct RoadFaces {
    pairs: Vec<[u32; 2]>,
    outside: Vec<u32>,
}

impl RoadFaces {
    fn new(p: &RoadsPlanner, mesh: &FreeMesh) -> Self {
        let net = &p.net;
        let per: Vec<(Vec<[u32; 2]>, bool)> = (0..net.road_count())
            .into_par_iter()
            .map(|r| {
                let mut pairs = Vec::new();
                for w in net.chain(r).windows(2) {
                    let (a, b) = (net.nodes()[w[0] as usize], net.nodes()[w[1] as usize]);
                    match mesh.faces_crossed(a, b) {
                        Some(faces) => pairs.extend(faces.into_iter().map(|f| [f, r as u32])),
                        None => return (Vec::new(), true),
                    }
                }
                (pairs, false)
            })
            .collect();
        let mut pairs: Vec<[u32; 2]> = Vec::new();
        let mut outside = Vec::new();
        for (r, (list, out)) in per.into_iter().enumerate() {
            if out {
                outside.push(r as u32);
            } else {
                pairs.extend(list);
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        RoadFaces { pairs, outside }
    }

    /// The roads that meet one of `faces`, and those outside the frame: sorted, each once.
    fn roads_meeting(&self, faces: &[u32]) -> Vec<usize> {
        crate::search::filed_under(&self.pairs, &self.outside, faces).into_iter().map(|r| r as usize).collect()
    }
}

/// The network's costs from `seeds` to the nodes cheaper than `bound` (a Dijkstra that stops
/// there, or after settling `budget` nodes).
fn costs_within(
    net: &viaplan_graph::RoadNetwork,
    seeds: &[(u32, f64)],
    bound: f64,
    budget: usize,
) -> HashMap<u32, f64> {
    use crate::search::OrdF64;
    use std::cmp::Reverse;
    thread_local! {
        /// Per node: the best cost pushed yet (infinite: none); reset after each call.
        static BEST: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
    }
    BEST.with(|cell| {
        let mut best = cell.borrow_mut();
        if best.len() < net.node_count() {
            best.resize(net.node_count(), f64::INFINITY);
        }
        let mut touched = Vec::new();
        let mut settled: HashMap<u32, f64> = HashMap::new();
        let mut heap: std::collections::BinaryHeap<Reverse<(OrdF64, u32)>> = std::collections::BinaryHeap::new();
        for &(v, c) in seeds {
            if c < best[v as usize] {
                touched.push(v);
                best[v as usize] = c;
                heap.push(Reverse((OrdF64(c), v)));
            }
        }
        while let Some(Reverse((OrdF64(c), v))) = heap.pop() {
            if c > bound {
                break;
            }
            if c > best[v as usize] || settled.contains_key(&v) {
                continue;
            }
            settled.insert(v, c);
            if settled.len() >= budget {
                break;
            }
            for (w, len) in net.out_edges(v as usize) {
                let nc = c + len;
                if nc < best[w as usize] && nc <= bound {
                    touched.push(w);
                    best[w as usize] = nc;
                    heap.push(Reverse((OrdF64(nc), w)));
                }
            }
        }
        for v in touched {
            best[v as usize] = f64::INFINITY;
        }
        settled
    })
}

fn one_node(p: &RoadsPlanner, faces: Option<&RoadFaces>, v: u32) -> OneNode {
    let (net, f) = (&p.net, p.factor);
    let n = net.node_count() as u32;
    let s = net.nodes()[v as usize];
    let cone = p.join_cone(s);
    if !cone.is_free() {
        // A query from here stops at its start (or goal) before it looks at joins.
        return Default::default();
    }
    // Only the roads that meet a face seen from here can have a clear leg: its join is seen,
    // so it lies in a face the expansion walks, which the join's stretch meets.
    let roads: Vec<usize> = faces
        .zip(p.mesh.as_ref())
        .and_then(|(rf, mesh)| {
            let walked = mesh.faces_seen_from_point(&p.cspace.free, s, |_, _| {})?;
            Some(rf.roads_meeting(&walked))
        })
        .unwrap_or_else(|| (0..net.road_count()).collect());
    // Those roads' joins, as at query time with the start and the goal both here.
    let joins = crate::roads::Joins::some(net, s, s, n + 2, Some((&roads, &roads)));
    // The leg to a join is one segment for both ends: the roads whose leg is clear, each
    // checked once (checking them all first keeps the blocked seeds out of the searches below).
    let mut ok = vec![false; net.road_count()];
    for &r in &roads {
        ok[r] = joins.starts[r].is_some_and(|j| p.leg_from_clear(s, &cone, j.p));
    }
    let roads: Vec<usize> = roads.iter().copied().filter(|&r| ok[r]).collect();
    let from = joins.start_seeds(net, s, f, roads.iter().copied());
    let to = joins.goal_seeds(net, s, f, |r| ok[r]);
    let starts = undominated_within(net, &p.reversed, &from, false, |_| true, SEARCH_BUDGET);
    let goals = undominated_within(net, &p.reversed, &to, true, |_| true, SEARCH_BUDGET);
    // Joins whose way along their stretch (to a goal's join beyond them) the own roads (joins
    // at this node) do not match by reaching the stretch's first node (or, on a two-way road,
    // its last) and going along: where that node has copies for turn restrictions it may not
    // be left along the road, so the join stays.
    let own: Vec<(u32, f64)> =
        from.iter().filter(|x| joins.starts[x.2].is_some_and(|j| j.p == s)).map(|x| (x.0, x.1)).collect();
    let bound = roads.iter().filter_map(|&r| joins.starts[r]).map(|j| f * dist(s, j.p)).fold(0.0, f64::max);
    let reach = costs_within(net, &own, bound, SEARCH_BUDGET);
    let mut along_joins = Vec::new();
    for &r in &roads {
        let Some(j) = joins.starts[r] else { continue };
        let cost = f * dist(s, j.p);
        let chain = net.chain(r);
        let (a, b) = (chain[j.k], chain[j.k + 1]);
        let matched = |x: u32| {
            net.copies(x).is_empty() && reach.get(&x).is_some_and(|&c| c + dist(net.nodes()[x as usize], j.p) <= cost)
        };
        if matched(a) && (net.is_oneway(r) || matched(b)) {
            continue;
        }
        along_joins.push(AlongJoin { road: r as u32, k: j.k as u32, t: j.t, p: [j.p.x, j.p.y], cost });
    }
    (starts.iter().map(saved).collect(), goals.iter().map(saved).collect(), along_joins)
}

impl RoadsPlanner {
    /// A query from one road node to another on the prepared joins: one search of the
    /// hierarchy from the start's seeds to the goal's, and the ways along one stretch from the
    /// start's joins left for that (the goal's leg checked only for the cheapest that could
    /// win). `None` when either end is no road node or nothing was prepared.
    pub(crate) fn plan_between_nodes(
        &self,
        s: Coord<f64>,
        g: Coord<f64>,
        cg: &Cone,
        t0: Instant,
    ) -> Option<PlanResult> {
        let (prepared, ch) = (self.node_joins.as_ref()?, self.ch.as_ref()?);
        let (&vs, &vg) = (self.node_at.get(&key(s))?, self.node_at.get(&key(g))?);
        let ((sources, _, alongs), (_, targets, _)) = (prepared.of(vs)?, prepared.of(vg)?);
        let (net, f) = (&self.net, self.factor);
        let (found, settled) = ch.query_counted(&costs_of(&sources), &costs_of(&targets));
        let secs = || t0.elapsed().as_secs_f64();
        let found = found.and_then(|(c, path)| {
            // The connectors: the cheapest seed at each end of the path.
            Some((c, cheapest_road_at(&sources, path[0])?, cheapest_road_at(&targets, path[path.len() - 1])?, path))
        });
        // Along one stretch: the cheapest way whose goal leg is clear, while it can beat the
        // search (on a tie the way along wins, as when every road is joined at query time).
        // A way along costs at least the cheaper of road and off-road per metre times the
        // straight line from its start join to the goal: most are ruled out before their goal
        // join is found.
        let limit = found.as_ref().map_or(f64::INFINITY, |x| x.0);
        let per_metre = f.min(1.0);
        let mut ways: Vec<(f64, usize, Join, Join)> = alongs
            .iter()
            .filter(|a| (a.cost + per_metre * dist(a.join().p, g)) * (1.0 - 1e-12) <= limit)
            .filter_map(|a| {
                let r = a.road as usize;
                let gj = Join::closest(net, r, g)?;
                let w = along(net, r, a.join(), gj)?;
                Some((a.cost + w + f * dist(gj.p, g), r, a.join(), gj))
            })
            .collect();
        ways.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let way = ways.into_iter().take_while(|w| w.0 <= limit).find(|w| self.leg_to_clear(w.3.p, g, cg));
        let (cost, pts) = match (way, found) {
            (Some((c, _, js, jg)), _) => (c, vec![s, js.p, jg.p, g]),
            (None, Some((c, rs, rg, path))) => {
                let js = net.closest_on_road(rs, s)?.2;
                let jg = net.closest_on_road(rg, g)?.2;
                let mut pts = vec![s, js];
                pts.extend(path.iter().map(|&v| net.nodes()[v as usize]));
                pts.extend([jg, g]);
                (c, pts)
            }
            (None, None) => return Some(PlanResult::failed(Status::NoPath, settled, secs())),
        };
        let (via, legs) = joined_legs(&pts);
        Some(PlanResult::found(via, cost, legs, settled, secs()))
    }
}
