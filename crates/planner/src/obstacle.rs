//! Rankin & Crane's obstacle-avoiding planner: A* over the reduced visibility graph of the
//! grown obstacles' convex corners and the dilated boundary's concave corners.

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
        let t0 = Instant::now();
        let (mut s, g) = (query.start, query.goal);
        let fs = self.free();
        let mut cs = fs.cone_at(s);
        let mut lead_in = None;
        if !cs.is_free() {
            match self.leave_obstacles.then(|| self.exit_point(s)).flatten() {
                Some(exit) => {
                    lead_in = Some(s);
                    s = exit;
                    cs = fs.cone_at(s);
                }
                None => return PlanResult::failed(Status::StartNotFree, 0, t0.elapsed().as_secs_f64()),
            }
        }
        let cg = if g == s { cs.clone() } else { fs.cone_at(g) };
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
        let q = ObstacleQuery { p: self, s, g, cs, cg };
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

/// One query's view: the prepared nodes `0..n`, the start `n` and the goal `n + 1`.
struct ObstacleQuery<'a> {
    p: &'a ObstaclePlanner,
    s: Coord<f64>,
    g: Coord<f64>,
    cs: Cone,
    cg: Cone,
}

impl ObstacleQuery<'_> {
    #[inline]
    fn pos(&self, v: u32) -> Coord<f64> {
        let n = self.p.nodes.len() as u32;
        if v < n {
            self.p.node_pos[v as usize]
        } else if v == n {
            self.s
        } else {
            self.g
        }
    }
}

impl EdgeSource for ObstacleQuery<'_> {
    fn node_bound(&self) -> usize {
        self.p.nodes.len() + 2
    }

    fn edges_from(&self, v: u32, out: &mut Vec<ViewEdge>) {
        let nodes = &self.p.nodes;
        let n = nodes.len() as u32;
        let edge =
            |source: u32, target: u32, a: Coord<f64>, b: Coord<f64>| ViewEdge { source, target, weight: dist(a, b) };
        let fs = self.p.free();
        if v == n {
            out.push(edge(v, n + 1, self.s, self.g));
            visible_candidates(fs, &self.p.node_pos, &self.p.node_tree, self.s, &[], None, |j| {
                let node = &nodes[j as usize];
                if node.tangent(self.s) {
                    out.push(edge(v, j, self.s, node.pos));
                }
            });
            return;
        }
        if v > n {
            return;
        }
        let a = &nodes[v as usize];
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
