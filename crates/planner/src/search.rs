//! The one search every road planner ends in: A* over a query view, then the node path turned
//! into a result with legs.

use crate::roads::legs_of;
use crate::view::{EdgeSource, QueryView, ViewEdge};
use crate::{LegKind, PlanResult, Status};
use geo::Coord;
use std::time::Instant;
use viaplan_geom::{Cone, FreeSpace};
use viaplan_mesh::FreeMesh;
use viaplan_search::{EdgeFilter, astar_filtered};

/// The items (road nodes, roads) filed under any of `faces` in `pairs` ((face, item), sorted by
/// face), and those filed as outside the triangulation's frame (`outside`): sorted, each once.
/// With the faces an expansion walks, what a point may see.
pub(crate) fn filed_under(pairs: &[[u32; 2]], outside: &[u32], faces: &[u32]) -> Vec<u32> {
    let mut items = outside.to_vec();
    for &f in faces {
        let first = pairs.partition_point(|e| e[0] < f);
        items.extend(pairs[first..].iter().take_while(|e| e[0] == f).map(|e| e[1]));
    }
    items.sort_unstable();
    items.dedup();
    items
}

/// The cones at the start and the goal (open where the triangulation shows the point inside a
/// free face, else exact), or the status saying which of them is not free.
pub(crate) fn free_ends(
    fs: &FreeSpace,
    mesh: Option<&FreeMesh>,
    s: Coord<f64>,
    g: Coord<f64>,
) -> Result<(Cone, Cone), Status> {
    let cone = |x: Coord<f64>| mesh.map_or_else(|| fs.cone_at(x), |m| m.cone_at(fs, x));
    let cs = cone(s);
    if !cs.is_free() {
        return Err(Status::StartNotFree);
    }
    let cg = cone(g);
    if !cg.is_free() {
        return Err(Status::GoalNotFree);
    }
    Ok((cs, cg))
}

/// What a planner tells the shared search about its query view.
pub(crate) struct Search<'q, P, K, H> {
    /// Start and goal node.
    pub(crate) start: u32,
    pub(crate) goal: u32,
    /// A consistent lower bound of the cost from a node to the goal (for a Euclidean one, scale
    /// the distance by the smallest cost per unit length).
    pub(crate) heuristic: H,
    /// Node positions.
    pub(crate) pos: &'q P,
    /// The kind of the edge between two nodes on the path.
    pub(crate) kind: K,
}

impl<P: Fn(u32) -> Coord<f64>, K: Fn(u32, u32) -> LegKind, H: Fn(u32) -> f64> Search<'_, P, K, H> {
    /// Runs A* and builds the result (or the no-path result).
    pub(crate) fn run<'s, S: EdgeSource<Edge = ViewEdge>, F: EdgeFilter<QueryView<'s, S>>>(
        &self,
        source: &'s S,
        filter: &mut F,
        t0: Instant,
    ) -> PlanResult {
        let view = QueryView { source };
        let goal = self.goal;
        let out = astar_filtered(view, self.start, |v| v == goal, |e: ViewEdge| e.weight, &self.heuristic, filter);
        let seconds = t0.elapsed().as_secs_f64();
        let Some((cost, ids)) = out.path else {
            return PlanResult::failed(Status::NoPath, out.expanded, seconds);
        };
        let pts: Vec<Coord<f64>> = ids.iter().map(|&v| (self.pos)(v)).collect();
        let kinds: Vec<LegKind> = ids.windows(2).map(|w| (self.kind)(w[0], w[1])).collect();
        let (via, legs) = legs_of(&pts, &kinds);
        PlanResult::found(via, cost, legs, out.expanded, seconds)
    }
}

/// The road network of `map`: junctions as the map says (OpenStreetMap imports: shared
/// vertices), turn restrictions obeyed.
pub(crate) fn road_network(map: &viaplan_map::Map) -> viaplan_graph::RoadNetwork {
    let rule = match map.junctions {
        viaplan_map::Junctions::Crossings => viaplan_graph::JunctionRule::Crossings,
        viaplan_map::Junctions::SharedVertices => viaplan_graph::JunctionRule::SharedVertices,
    };
    let lines: Vec<viaplan_graph::RoadLine> =
        map.roads.iter().map(|r| viaplan_graph::RoadLine { points: r.points.clone(), oneway: r.oneway }).collect();
    let rules: Vec<viaplan_graph::TurnRule> = map
        .restrictions
        .iter()
        .map(|t| viaplan_graph::TurnRule { from: t.from, via: t.via, to: t.to, only: t.only })
        .collect();
    viaplan_graph::RoadNetwork::build_restricted(&lines, rule, &rules)
}

/// Landmark sites for an ALT heuristic: for `k` points evenly round the rim of the box
/// `(lo, hi)` (from its lower left corner, counter-clockwise; 8 give the corners and the side
/// midpoints), the candidate nearest each (ties to the smaller index), each once. Far apart and
/// on the rim: the classic planar choice.
pub(crate) fn rim_sites(
    (lo, hi): (Coord<f64>, Coord<f64>),
    k: usize,
    candidates: &[u32],
    pos: impl Fn(u32) -> Coord<f64>,
) -> Vec<usize> {
    let (w, h) = (hi.x - lo.x, hi.y - lo.y);
    let mut ids: Vec<usize> = Vec::new();
    for i in 0..k {
        let t = 4.0 * i as f64 / k as f64;
        let f = t.fract();
        let p = match t as u32 {
            0 => Coord { x: lo.x + f * w, y: lo.y },
            1 => Coord { x: hi.x, y: lo.y + f * h },
            2 => Coord { x: hi.x - f * w, y: hi.y },
            _ => Coord { x: lo.x, y: hi.y - f * h },
        };
        let d = |v: u32| viaplan_graph::dist(pos(v), p);
        let best = candidates.iter().copied().min_by(|&a, &b| d(a).total_cmp(&d(b)).then(a.cmp(&b)));
        if let Some(b) = best.map(|b| b as usize)
            && !ids.contains(&b)
        {
            ids.push(b);
        }
    }
    ids
}

/// The box of `points` (`None` when there are none).
pub(crate) fn bounding_box(points: impl IntoIterator<Item = Coord<f64>>) -> Option<(Coord<f64>, Coord<f64>)> {
    points.into_iter().fold(None, |b, p| {
        let (lo, hi) = b.unwrap_or((p, p));
        Some((Coord { x: lo.x.min(p.x), y: lo.y.min(p.y) }, Coord { x: hi.x.max(p.x), y: hi.y.max(p.y) }))
    })
}

/// A total order on non-negative costs for the matrix heap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OrdF64(pub(crate) f64);

impl Eq for OrdF64 {}

impl PartialOrd for OrdF64 {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for OrdF64 {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}
