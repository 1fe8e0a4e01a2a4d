//! Rankin & Crane's obstacle-avoiding planner: A* over the reduced visibility graph of the
//! grown obstacles' convex corners and the dilated boundary's concave corners.

use crate::overlay::Overlay;
use crate::view::{EdgeSource, QueryView, ViewEdge};
use crate::{PlanError, PlanResult, Planner, Scene, Status};
use geo::{Coord, Polygon};
use std::time::Instant;
use viaplan_geom::{Cone, ConfigSpace, FreeSpace};
use viaplan_graph::{NodeTree, PathNode, VisibilityGraph, dist, path_nodes, visible_candidates};
use viaplan_map::{Map, Query};
use viaplan_search::{EdgeFilter, astar_filtered};

/// How the obstacle planner finds which nodes see each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Visibility {
    /// Precompute the visibility graph when the map has at most
    /// [`ObstacleOptions::precompute_limit`] path nodes, else find visibility on demand.
    #[default]
    Auto,
    /// Precompute the whole visibility graph (static maps, many queries).
    Precomputed,
    /// Test visibility during the search, only for the edges the search reaches (no N^2 memory).
    OnDemand,
}

/// Settings of the obstacle planner.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleOptions {
    /// Precomputed or on-demand visibility.
    pub visibility: Visibility,
    /// With [`Visibility::Auto`], precompute up to this many path nodes.
    pub precompute_limit: usize,
    /// Overrides the map's scaling width (the vehicle's `scaling_width`; 0 without a vehicle).
    pub scaling_width: Option<f64>,
    /// The paper's critical-angle pruning, off by default: never move in a direction more than
    /// this many degrees away from the direction to the goal. Faster on open maps, but the
    /// length is no longer guaranteed optimal (a detour that must first head away from the goal
    /// is longer or not found); results then carry a note saying so.
    pub critical_angle: Option<f64>,
    /// A start inside a grown obstacle (or outside the dilated boundary) leaves it by the
    /// shortest way out, to the nearest free point, and plans on from there. Paths never enter
    /// an obstacle; a goal that is not free stays `goal_not_free`. Off by default.
    pub leave_obstacles: bool,
}

impl Default for ObstacleOptions {
    fn default() -> Self {
        ObstacleOptions {
            visibility: Visibility::Auto,
            precompute_limit: 50_000,
            scaling_width: None,
            critical_angle: None,
            leave_obstacles: false,
        }
    }
}

/// The obstacle-avoiding planner, prepared for one map.
#[derive(Debug, Clone)]
pub struct ObstaclePlanner {
    pub(crate) cspace: ConfigSpace,
    pub(crate) nodes: Vec<PathNode>,
    pub(crate) node_pos: Vec<Coord<f64>>,
    pub(crate) node_tree: NodeTree,
    pub(crate) graph: Option<VisibilityGraph>,
    prepare_seconds: f64,
    /// Cosine of the critical angle, when that pruning is on.
    critical_cos: Option<f64>,
    leave_obstacles: bool,
}

impl ObstaclePlanner {
    /// Grows the map's obstacles by the scaling width, selects the path nodes and, if chosen,
    /// precomputes the visibility graph.
    ///
    /// # Errors
    /// [`PlanError::Geometry`] when the work space vanishes after dilation.
    pub fn new(map: &Map, options: &ObstacleOptions) -> Result<Self, PlanError> {
        let t0 = Instant::now();
        let rs = options.scaling_width.unwrap_or_else(|| map.vehicle.map_or(0.0, |v| v.scaling_width));
        let obstacles: Vec<Polygon<f64>> = map.obstacles.iter().map(|o| o.polygon.clone()).collect();
        let cspace = ConfigSpace::new(&obstacles, map.boundary.as_ref(), rs)?;
        Ok(Self::from_config_space(cspace, options, t0))
    }

    /// Prepares a planner over an existing configuration space.
    pub fn from_config_space(cspace: ConfigSpace, options: &ObstacleOptions, t0: Instant) -> Self {
        let nodes = path_nodes(&cspace.free);
        let precompute = match options.visibility {
            Visibility::Precomputed => true,
            Visibility::OnDemand => false,
            Visibility::Auto => nodes.len() <= options.precompute_limit,
        };
        let node_tree = NodeTree::new(&nodes);
        let graph = precompute.then(|| VisibilityGraph::build(&cspace.free, &nodes, &node_tree));
        let node_pos = nodes.iter().map(|n| n.pos).collect();
        ObstaclePlanner {
            cspace,
            nodes,
            node_pos,
            node_tree,
            graph,
            prepare_seconds: t0.elapsed().as_secs_f64(),
            critical_cos: options.critical_angle.map(|deg| deg.clamp(0.0, 180.0).to_radians().cos()),
            leave_obstacles: options.leave_obstacles,
        }
    }

    /// The prepared configuration space.
    pub fn config_space(&self) -> &ConfigSpace {
        &self.cspace
    }

    /// The path nodes.
    pub fn nodes(&self) -> &[PathNode] {
        &self.nodes
    }

    /// The precomputed visibility graph, if visibility is not found on demand.
    pub fn graph(&self) -> Option<&VisibilityGraph> {
        self.graph.as_ref()
    }

    fn free(&self) -> &FreeSpace {
        &self.cspace.free
    }

    /// The nearest free point to `s` on the edges of the blocked region: where a start inside
    /// an obstacle leaves it by the shortest way. Edges are taken nearest first; the closest
    /// point of each (nudged off the edge by a few ulps to its free side, where rounding left
    /// it inside) and its ends are tried.
    fn exit_point(&self, s: Coord<f64>) -> Option<Coord<f64>> {
        let fs = self.free();
        fs.bbox()?;
        for (id, _) in fs.edges_by_distance(s).take(100_000) {
            let e = &fs.edges()[id as usize];
            let (dx, dy) = (e.b.x - e.a.x, e.b.y - e.a.y);
            let len2 = dx * dx + dy * dy;
            let (_, c) = viaplan_geom::closest_on_segment(e.a, e.b, s);
            // The free side of an edge is its right.
            let scale = c.x.abs().max(c.y.abs()).max(1.0) * f64::EPSILON / len2.sqrt();
            let nudged = (1..=4).map(|k| {
                let f = scale * (1u64 << (4 * k)) as f64;
                Coord { x: c.x + dy * f, y: c.y - dx * f }
            });
            if let Some(p) = std::iter::once(c).chain(nudged).chain([e.a, e.b]).find(|&p| fs.point_free(p)) {
                return Some(p);
            }
        }
        None
    }
}

impl Planner for ObstaclePlanner {
    fn name(&self) -> &'static str {
        "obstacle"
    }

    fn plan(&self, query: &Query) -> PlanResult {
        self.plan_with(query, &Overlay::default())
    }

    fn scene(&self) -> Scene<'_> {
        Scene {
            grown: &self.cspace.grown,
            boundary: self.cspace.boundary.as_deref(),
            nodes: &self.node_pos,
            graph: self.graph.as_ref(),
            prepare_seconds: self.prepare_seconds,
            scaling_width: self.cspace.scaling_width,
        }
    }
}

impl ObstaclePlanner {
    /// Plans `query` with the query-local convex obstacles of `overlay` added: their corners
    /// become path nodes for this query, and every edge into their inside is dropped; the
    /// prepared planner is only read.
    pub(crate) fn plan_with(&self, query: &Query, overlay: &Overlay) -> PlanResult {
        let t0 = Instant::now();
        let (mut s, g) = (query.start, query.goal);
        let fs = self.free();
        let cone = |x: Coord<f64>| if overlay.is_empty() { fs.cone_at(x) } else { fs.cone_with(x, overlay.rings()) };
        let mut cs = cone(s);
        let mut lead_in = None;
        if !cs.is_free() {
            match self.leave_obstacles.then(|| self.exit_point(s)).flatten() {
                Some(exit) => {
                    lead_in = Some(s);
                    s = exit;
                    cs = cone(s);
                }
                None => return PlanResult::failed(Status::StartNotFree, 0, t0.elapsed().as_secs_f64()),
            }
        }
        let cg = if g == s { cs.clone() } else { cone(g) };
        if !cg.is_free() {
            return PlanResult::failed(Status::GoalNotFree, 0, t0.elapsed().as_secs_f64());
        }
        if s == g {
            let mut r = PlanResult::failed(Status::Ok, 0, 0.0);
            r.via_points = lead_in.into_iter().chain([s, g]).collect();
            r.length = Some(crate::polyline_length(&r.via_points));
            r.cost = r.length;
            r.seconds = t0.elapsed().as_secs_f64();
            return r;
        }
        // Where the overlay touches the prepared obstacles, a point may close (two obstacles
        // meeting there): the overlay's corners and the prepared vertices on its sides get
        // their combined cones, and paths through them are checked against those.
        let mut pinch: Vec<(Coord<f64>, Cone)> = Vec::new();
        let mut extra: Vec<Coord<f64>> = Vec::new();
        for x in overlay.corners() {
            let c = cone(x);
            if c.is_free() && !pinch.iter().any(|p| p.0 == x) {
                if self.node_tree.at(x).is_none() {
                    extra.push(x);
                }
                pinch.push((x, c));
            }
        }
        for ring in overlay.rings() {
            let (lo, hi) = ring.iter().fold((ring[0], ring[0]), |(lo, hi), p| {
                (Coord { x: lo.x.min(p.x), y: lo.y.min(p.y) }, Coord { x: hi.x.max(p.x), y: hi.y.max(p.y) })
            });
            let env = rstar::AABB::from_corners([lo.x, lo.y], [hi.x, hi.y]);
            for item in fs.edge_tree().locate_in_envelope_intersecting(&env) {
                let e = &fs.edges()[item.id() as usize];
                for v in [e.a, e.b] {
                    if overlay.on_boundary(v) && !pinch.iter().any(|p| p.0 == v) {
                        pinch.push((v, cone(v)));
                    }
                }
            }
        }
        let q = ObstacleQuery { p: self, s, g, cs, cg, overlay, extra, pinch };
        let n = self.nodes.len() as u32;
        let view = QueryView { source: &q };
        let mut filter = ObstacleFilter { q: &q };
        let out = astar_filtered(view, n, |v| v == n + 1, |e: ViewEdge| e.weight, |v| dist(q.pos(v), g), &mut filter);
        let seconds = t0.elapsed().as_secs_f64();
        match out.path {
            None => PlanResult::failed(Status::NoPath, out.expanded, seconds),
            Some((_, ids)) => {
                let via: Vec<Coord<f64>> = lead_in.into_iter().chain(ids.iter().map(|&v| q.pos(v))).collect();
                let length = crate::polyline_length(&via);
                let mut r = PlanResult::found(via, length, vec![], out.expanded, seconds);
                r.note =
                    self.critical_cos.map(|_| "critical-angle pruning was on: the length is not guaranteed optimal");
                r
            }
        }
    }
}

/// One query's view: the prepared nodes `0..n`, the start `n`, the goal `n + 1` and the free
/// corners of the overlay from `n + 2`.
struct ObstacleQuery<'a> {
    p: &'a ObstaclePlanner,
    s: Coord<f64>,
    g: Coord<f64>,
    cs: Cone,
    cg: Cone,
    overlay: &'a Overlay,
    extra: Vec<Coord<f64>>,
    /// Points where the overlay meets the prepared obstacles, with their combined cones.
    pinch: Vec<(Coord<f64>, Cone)>,
}

impl ObstacleQuery<'_> {
    #[inline]
    fn pos(&self, v: u32) -> Coord<f64> {
        let n = self.p.nodes.len() as u32;
        if v < n {
            self.p.node_pos[v as usize]
        } else if v == n {
            self.s
        } else if v == n + 1 {
            self.g
        } else {
            self.extra[(v - n - 2) as usize]
        }
    }
}

impl EdgeSource for ObstacleQuery<'_> {
    type Edge = ViewEdge;

    fn node_bound(&self) -> usize {
        self.p.nodes.len() + 2 + self.extra.len()
    }

    fn edges_from(&self, v: u32, out: &mut Vec<ViewEdge>) {
        let nodes = &self.p.nodes;
        let n = nodes.len() as u32;
        let edge =
            |source: u32, target: u32, a: Coord<f64>, b: Coord<f64>| ViewEdge { source, target, weight: dist(a, b) };
        let fs = self.p.free();
        let to_extra = |out: &mut Vec<ViewEdge>, from: Coord<f64>| {
            for (k, &x) in self.extra.iter().enumerate() {
                let t = n + 2 + k as u32;
                if t != v && x != from {
                    out.push(edge(v, t, from, x));
                }
            }
        };
        if v == n || v > n + 1 {
            // The start, or a corner of the overlay: everything it may see.
            let from = self.pos(v);
            out.push(edge(v, n + 1, from, self.g));
            visible_candidates(fs, &self.p.node_pos, &self.p.node_tree, from, &[], None, |j| {
                let node = &nodes[j as usize];
                if node.tangent(from) {
                    out.push(edge(v, j, from, node.pos));
                }
            });
            to_extra(out, from);
            return;
        }
        if v == n + 1 {
            return;
        }
        let a = &nodes[v as usize];
        to_extra(out, a.pos);
        match &self.p.graph {
            Some(graph) => {
                out.extend(graph.neighbours(v as usize).map(|(t, w)| ViewEdge { source: v, target: t, weight: w }))
            }
            None => {
                visible_candidates(
                    fs,
                    &self.p.node_pos,
                    &self.p.node_tree,
                    a.pos,
                    &[(a.last, a.first)],
                    Some(v),
                    |j| {
                        let b = &nodes[j as usize];
                        if a.tangent(b.pos) && b.tangent(a.pos) {
                            out.push(edge(v, j, a.pos, b.pos));
                        }
                    },
                );
            }
        }
        if a.tangent(self.g) {
            out.push(edge(v, n + 1, a.pos, self.g));
        }
    }
}

struct ObstacleFilter<'a, 'b> {
    q: &'a ObstacleQuery<'b>,
}

impl<'a, 'b> EdgeFilter<QueryView<'a, ObstacleQuery<'b>>> for ObstacleFilter<'a, 'b> {
    fn admit(&mut self, pred: Option<u32>, e: &ViewEdge) -> bool {
        let n = self.q.p.nodes.len() as u32;
        if !self.q.overlay.is_empty() {
            let (a, b) = (self.q.pos(e.source), self.q.pos(e.target));
            if self.q.overlay.inside(b) || self.q.overlay.blocks(a, b) {
                return false;
            }
            for (x, cone) in &self.q.pinch {
                let ok = if *x == a {
                    // Leaving a meeting point: into a free sector, the one the path came in by.
                    match (cone.free_sector(b), pred.map(|p| self.q.pos(p))) {
                        (None, _) => false,
                        (Some(k), Some(p)) => cone.free_sector(p) == Some(k),
                        (Some(_), None) => true,
                    }
                } else if *x == b {
                    cone.free_sector(a).is_some()
                } else {
                    !viaplan_geom::on_open_segment(a, b, *x) || cone.passes(a, b)
                };
                if !ok {
                    return false;
                }
            }
        }
        if let Some(cos) = self.q.p.critical_cos {
            let (a, b, g) = (self.q.pos(e.source), self.q.pos(e.target), self.q.g);
            let (u, w) = ((b.x - a.x, b.y - a.y), (g.x - a.x, g.y - a.y));
            let norm = u.0.hypot(u.1) * w.0.hypot(w.1);
            if e.target != n + 1 && norm > 0.0 && (u.0 * w.0 + u.1 * w.1) < cos * norm {
                return false;
            }
        }
        match pred {
            Some(p) if e.source < n => self.q.p.nodes[e.source as usize].taut(self.q.pos(p), self.q.pos(e.target)),
            _ => true,
        }
    }

    fn is_lazy(&mut self, e: &ViewEdge) -> bool {
        let n = self.q.p.nodes.len() as u32;
        e.source >= n || e.target >= n || self.q.p.graph.is_none()
    }

    fn verify(&mut self, e: &ViewEdge) -> bool {
        let q = self.q;
        let n = q.p.nodes.len() as u32;
        let (a, b) = (q.pos(e.source), q.pos(e.target));
        if e.source == n && q.cs.free_sector(b).is_none() {
            return false;
        }
        if e.target == n + 1 && q.cg.free_sector(a).is_none() {
            return false;
        }
        q.p.free().segment_clear(a, b)
    }
}

#[cfg(test)]
mod overlay_tests {
    use super::*;
    use geo::LineString;
    use proptest::prelude::*;
    use viaplan_map::Obstacle;

    fn rect(x: f64, y: f64, w: f64, h: f64) -> Vec<Coord<f64>> {
        vec![Coord { x, y }, Coord { x: x + w, y }, Coord { x: x + w, y: y + h }, Coord { x, y: y + h }]
    }

    fn poly(r: &[Coord<f64>]) -> Polygon<f64> {
        Polygon::new(LineString::from(r.to_vec()), vec![])
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        /// Laying query-local rectangles over the prepared planner gives the same answers as
        /// rebuilding the configuration space with them (the car planner's old way), on lattice
        /// maps where obstacles and rectangles touch, overlap and line up.
        #[test]
        fn an_overlay_plans_as_a_rebuilt_configuration_space(
            obs in prop::collection::vec((0i32..18, 0i32..18, 1i32..5, 1i32..5), 0..10),
            extra in prop::collection::vec((0i32..18, 0i32..18, 1i32..5, 1i32..5, 0i32..4), 1..3),
            (sx, sy, gx, gy) in (0i32..=40, 0i32..=40, 0i32..=40, 0i32..=40),
        ) {
            let map = Map {
                boundary: Some(poly(&rect(0.0, 0.0, 20.0, 20.0))),
                obstacles: obs
                    .iter()
                    .map(|&(x, y, w, h)| Obstacle {
                        polygon: poly(&rect(x as f64, y as f64, w as f64, h as f64)),
                        shape: viaplan_map::Shape::Polygon,
                    })
                    .collect(),
                ..Map::default()
            };
            // Rectangles, some turned by 30 degrees about their first corner.
            let rings: Vec<Vec<Coord<f64>>> = extra
                .iter()
                .map(|&(x, y, w, h, turn)| {
                    let (s, c) = (f64::from(turn) * 30f64.to_radians()).sin_cos();
                    let o = Coord { x: x as f64, y: y as f64 };
                    rect(0.0, 0.0, w as f64, h as f64)
                        .into_iter()
                        .map(|p| Coord { x: o.x + p.x * c - p.y * s, y: o.y + p.x * s + p.y * c })
                        .collect()
                })
                .collect();
            let query = Query::new([sx as f64 * 0.5, sy as f64 * 0.5], [gx as f64 * 0.5, gy as f64 * 0.5]);
            for visibility in [Visibility::Precomputed, Visibility::OnDemand] {
                let options = ObstacleOptions { visibility, ..Default::default() };
                let prepared = ObstaclePlanner::new(&map, &options).expect("prepare");
                let got = prepared.plan_with(&query, &Overlay::new(&rings));
                let cs = &prepared.cspace;
                let mut grown = cs.grown.clone();
                grown.extend(rings.iter().map(|r| poly(r)));
                let free = FreeSpace::new(&grown, cs.boundary.as_deref());
                let local = ConfigSpace { scaling_width: 0.0, grown_from: vec![], grown, boundary: cs.boundary.clone(), free };
                let want = ObstaclePlanner::from_config_space(local, &options, Instant::now()).plan(&query);
                prop_assert_eq!(got.status, want.status, "{:?} vs {:?}", got.via_points, want.via_points);
                if let (Some(a), Some(b)) = (got.length, want.length) {
                    prop_assert!((a - b).abs() < 1e-9 * (1.0 + b), "length {} vs {}: {:?} vs {:?}", a, b, got.via_points, want.via_points);
                }
            }
        }
    }
}
