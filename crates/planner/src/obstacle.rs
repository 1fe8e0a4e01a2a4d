//! Rankin & Crane's obstacle-avoiding planner: A* over the reduced visibility graph of the
//! grown obstacles' convex corners and the dilated boundary's concave corners.

use crate::overlay::Overlay;
use crate::parts::{Part, join};
use crate::progress::{Progress, default_memory_limit};
use crate::search::OrdF64;
use crate::view::{EdgeSource, QueryView, ViewEdge};
use crate::{MatrixTargets, PlanError, PlanResult, Planner, Scene, Status};
use geo::{Coord, Polygon};
use rayon::prelude::*;
use std::time::Instant;
use viaplan_geom::{Cone, ConfigSpace, FreeSpace, PARALLEL_MIN_VERTICES};
use viaplan_graph::{
    BuildLimits, NodeTree, PathNode, StoredGraph, VisibilityGraph, dist, node_of_vertex, path_nodes, visible_candidates,
};
use viaplan_map::{Map, Query};
use viaplan_mesh::{FreeMesh, MeshError, Spot, Triangulation, ViewFrontier};
use viaplan_search::{
    EdgeFilter, HubLabels, Landmarks, NoFilter, astar_filtered, astar_filtered_switching, costs_from_seeds,
};
use viaplan_store::{FlatRef, FlatVec};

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
    /// The memory the precomputed visibility graph may take, in bytes (`None`: three quarters
    /// of the memory available, see [`default_memory_limit`]). Beyond it (or beyond
    /// [`AUTO_GRAPH_BYTES`]), [`Visibility::Auto`] finds visibility on demand and
    /// [`Visibility::Precomputed`] fails with the figure needed.
    pub memory_limit: Option<usize>,
    /// Progress of long preparations.
    pub progress: Progress,
    /// The landmark (ALT) heuristic is prepared for precomputed graphs of at least this many
    /// path nodes ([`LANDMARK_MIN_NODES`] by default; smaller searches expand a handful of
    /// nodes, where landmarks cost more than they save).
    pub landmark_min_nodes: usize,
    /// Landmarks are prepared (on a graph of [`ObstacleOptions::landmark_min_nodes`] or more)
    /// only when the Euclidean bound alone leaves searches long: when at least half of a seeded
    /// sample of searches between the graph's nodes close this many nodes with it
    /// ([`LANDMARK_MIN_EXPANDED`] by default; 0: whenever the graph is big enough). Landmarks
    /// cost eight Dijkstras to prepare and a view from the goal per query; they pay on maps of
    /// corridors and dead ends, not in open ground. With the index they are always prepared
    /// (its bounds use them).
    pub landmark_min_expanded: usize,
    /// Also build an index for the fastest exact queries: hub labels of the precomputed
    /// visibility graph, which a query enters from every node that sees the start and leaves
    /// to every node that sees the goal (off by default; needs a precomputed graph).
    pub index: bool,
    /// The most memory the index may take, in bytes (`None`: no limit beyond
    /// [`ObstacleOptions::memory_limit`]). A bigger index fails to prepare, saying so.
    pub index_memory: Option<usize>,
}

impl Default for ObstacleOptions {
    fn default() -> Self {
        ObstacleOptions {
            visibility: Visibility::Auto,
            precompute_limit: 2_000_000,
            scaling_width: None,
            critical_angle: None,
            leave_obstacles: false,
            memory_limit: None,
            progress: Progress::default(),
            landmark_min_nodes: LANDMARK_MIN_NODES,
            landmark_min_expanded: LANDMARK_MIN_EXPANDED,
            index: false,
            index_memory: None,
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
    /// The triangulation of the free space (visibility by triangular expansion); `None` when
    /// spade could not take the coordinates, and then the angular culling of `visible_candidates`
    /// is used instead.
    pub(crate) mesh: Option<FreeMesh>,
    /// Path node of each free-space vertex (`u32::MAX` if none).
    pub(crate) node_of: Vec<u32>,
    /// The ALT heuristic's landmarks (`None` with on-demand visibility).
    landmarks: Option<GraphLandmarks>,
    /// Hub labels of the precomputed graph, when an index was asked for.
    index: Option<HubLabels>,
    prepare_seconds: f64,
    /// Cosine of the critical angle, when that pruning is on.
    critical_cos: Option<f64>,
    leave_obstacles: bool,
    /// The open-ground rule's threshold ([`OPEN_DEGREE`]; a speed rule, not saved: the unit
    /// tests set it to take every start, or none, as in open ground).
    open_degree: usize,
}

/// The small parts of an obstacle planner, saved as one part (the arrays as byte strings).
type Rest = (
    FlatVec<PathNode>,
    FlatVec<Coord<f64>>,
    NodeTree,
    FlatVec<u32>,
    Option<GraphLandmarks>,
    Option<HubLabels>,
    f64,
    Option<f64>,
    bool,
);

/// Saved as four parts (the free space, the visibility graph, the triangulation, the rest)
/// that loading decodes in parallel.
impl serde::Serialize for ObstaclePlanner {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let rest = (
            FlatRef(&self.nodes),
            FlatRef(&self.node_pos),
            &self.node_tree,
            FlatRef(&self.node_of),
            &self.landmarks,
            &self.index,
            self.prepare_seconds,
            self.critical_cos,
            self.leave_obstacles,
        );
        let mut t = s.serialize_tuple(4)?;
        t.serialize_element(&Part::of::<_, S::Error>(&self.cspace)?)?;
        // The graph without its lengths: loading computes them again from the nodes.
        t.serialize_element(&Part::of::<_, S::Error>(&self.graph.as_ref().map(VisibilityGraph::to_stored))?)?;
        t.serialize_element(&Part::of::<_, S::Error>(&self.mesh)?)?;
        t.serialize_element(&Part::of::<_, S::Error>(&rest)?)?;
        t.end()
    }
}

impl<'de> serde::Deserialize<'de> for ObstaclePlanner {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let [cspace, graph, mesh, rest] = <[Part<'de>; 4]>::deserialize(d)?;
        // The free space, the biggest part, on one side; the rest, then the graph built on its
        // nodes, beside the triangulation on the other.
        let parts = [&cspace, &graph, &mesh, &rest];
        let with_graph = || {
            let rest: Rest = rest.decode()?;
            let graph = graph.decode::<Option<StoredGraph>>()?;
            let graph =
                graph.map(|g| VisibilityGraph::from_stored(g, &rest.1.0)).transpose().map_err(|e| e.to_string())?;
            Ok::<_, String>((rest, graph))
        };
        let (cspace, (mesh, rest)) = join(
            &parts,
            || cspace.decode::<ConfigSpace>(),
            || join(&parts, || mesh.decode::<Option<FreeMesh>>(), with_graph),
        );
        let (cspace, mesh) = (cspace.map_err(D::Error::custom)?, mesh.map_err(D::Error::custom)?);
        let (rest, graph) = rest.map_err(D::Error::custom)?;
        let (
            FlatVec(nodes),
            FlatVec(node_pos),
            node_tree,
            FlatVec(node_of),
            landmarks,
            index,
            prepare_seconds,
            critical_cos,
            leave_obstacles,
        ) = rest;
        if node_pos.len() != nodes.len() || node_of.len() != cspace.free.vertices().len() {
            return Err(D::Error::custom("the path nodes do not match the free space"));
        }
        Ok(ObstaclePlanner {
            cspace,
            nodes,
            node_pos,
            node_tree,
            graph,
            mesh,
            node_of,
            landmarks,
            index,
            prepare_seconds,
            critical_cos,
            leave_obstacles,
            open_degree: OPEN_DEGREE,
        })
    }
}

impl ObstaclePlanner {
    /// Grows the map's obstacles by the scaling width, selects the path nodes and, if chosen,
    /// precomputes the visibility graph.
    ///
    /// # Errors
    /// [`PlanError::Geometry`] when the work space vanishes after dilation.
    pub fn new(map: &Map, options: &ObstacleOptions) -> Result<Self, PlanError> {
        Self::new_with_legs_up_to(map, options, None)
    }

    /// [`ObstaclePlanner::new`] for a planner that uses this one's corners and graph with its
    /// own search, taking no corner-to-corner edge longer than `max_leg` (the merged planner
    /// with [`crate::RoadsOptions::max_off_road_leg`]): the precomputed graph keeps only such
    /// edges, each corner's view is walked only that far, and no landmarks are prepared (their
    /// costs would be over the shortened graph; such a planner brings its own). Its own
    /// queries are not for answering.
    pub(crate) fn new_with_legs_up_to(
        map: &Map,
        options: &ObstacleOptions,
        max_leg: Option<f64>,
    ) -> Result<Self, PlanError> {
        let t0 = Instant::now();
        let rs = options.scaling_width.unwrap_or_else(|| map.vehicle.map_or(0.0, |v| v.scaling_width));
        let obstacles: Vec<Polygon<f64>> = map.obstacles.iter().map(|o| o.polygon.clone()).collect();
        // The triangulation (spade's, on one thread) while the free space's cones are found.
        let (cspace, tri) = ConfigSpace::new_alongside(&obstacles, map.boundary.as_ref(), rs, Triangulation::new)?;
        Self::prepare(cspace, Some(tri), options, max_leg, t0)
    }

    /// Prepares a planner over an existing configuration space.
    ///
    /// # Errors
    /// [`PlanError::Graph`] when a precomputed visibility graph was asked for
    /// ([`Visibility::Precomputed`]) and would not fit in the memory limit.
    pub fn from_config_space(cspace: ConfigSpace, options: &ObstacleOptions, t0: Instant) -> Result<Self, PlanError> {
        Self::prepare(cspace, None, options, None, t0)
    }

    /// Prepares over `cspace`, with its triangulation if it was made alongside.
    fn prepare(
        cspace: ConfigSpace,
        tri: Option<Result<Triangulation, MeshError>>,
        options: &ObstacleOptions,
        max_leg: Option<f64>,
        t0: Instant,
    ) -> Result<Self, PlanError> {
        // The mesh (or the triangulation too, spade's, on one thread) while the path nodes are
        // found (on this thread alone for a small map, where the pool's hand-off costs more).
        let mesh_of = || match tri {
            Some(tri) => tri.and_then(|tri| FreeMesh::from_triangulation(tri, &cspace.free)).ok(),
            None => FreeMesh::new(&cspace.free).ok(),
        };
        let nodes_of = || {
            let nodes = path_nodes(&cspace.free);
            let node_tree = NodeTree::new(&nodes);
            let node_of = node_of_vertex(&cspace.free, &nodes);
            (nodes, node_tree, node_of)
        };
        let (mesh, (nodes, node_tree, node_of)) = if cspace.free.vertices().len() < PARALLEL_MIN_VERTICES {
            (mesh_of(), nodes_of())
        } else {
            rayon::join(mesh_of, nodes_of)
        };
        let precompute = match options.visibility {
            Visibility::Precomputed => true,
            Visibility::OnDemand => false,
            Visibility::Auto => nodes.len() <= options.precompute_limit,
        };
        let node_pos: Vec<Coord<f64>> = nodes.iter().map(|n| n.pos).collect();
        let progress = |done: usize, total: usize| options.progress.report("visibility", done as u64, total as u64);
        // Auto keeps the graph to at most AUTO_GRAPH_BYTES (beyond, visibility on demand is
        // the better trade: the graph would take minutes to build); Precomputed takes what the
        // memory limit allows.
        // A graph of n nodes holds at most n (n - 1) list entries (28 bytes each at most, see
        // `BuildLimits`): when even that is small no limit is needed, and `/proc/meminfo` is not
        // read (on arena, 64 nodes, its read was 3.6% of the preparation).
        let worst = (nodes.len() as f64).powi(2) * 28.0 + 40.0 * nodes.len() as f64;
        let limit =
            options.memory_limit.or_else(|| if worst <= SMALL_GRAPH_BYTES { None } else { default_memory_limit() });
        let max_bytes = match options.visibility {
            Visibility::Auto => Some(limit.map_or(AUTO_GRAPH_BYTES, |l| l.min(AUTO_GRAPH_BYTES))),
            _ => limit,
        };
        let limits = BuildLimits { max_bytes, progress: Some(&progress), max_length: max_leg };
        let (graph, landmarks) = match (&mesh, precompute) {
            (_, false) => (None, None),
            (Some(mesh), true) => {
                match VisibilityGraph::build_on_mesh_limited(&cspace.free, &nodes, mesh, &limits) {
                    Ok(graph) => {
                        let see = |p: Coord<f64>, out: &mut Vec<u32>| {
                            let at = mesh.spot(p);
                            visible_nodes(&cspace.free, Some((mesh, &at)), &node_of, &node_pos, &node_tree, p, out)
                        };
                        // On small maps, and where the straight-line bound guides searches
                        // well, a search expands a few nodes: landmarks would cost more to
                        // prepare (and a view from the goal per query) than they save.
                        let lm = (max_leg.is_none() && nodes.len() >= options.landmark_min_nodes)
                            .then(|| linked_nodes(&graph))
                            .filter(|linked| {
                                options.index
                                    || euclid_searches_long(&graph, &node_pos, linked, options.landmark_min_expanded)
                            })
                            .map(|linked| {
                                options.progress.report("landmarks", 0, LANDMARKS as u64);
                                GraphLandmarks::new(&graph, &nodes, &linked, see)
                            });
                        (Some(graph), lm)
                    }
                    // Too big to keep: on demand, unless the graph was asked for.
                    Err(e) if options.visibility == Visibility::Precomputed => return Err(e.into()),
                    Err(_) => (None, None),
                }
            }
            (None, true) => (Some(VisibilityGraph::build(&cspace.free, &nodes, &node_tree)), None),
        };
        let index = match (&graph, options.index) {
            (_, false) => None,
            (None, true) => {
                return Err(PlanError::Unsupported {
                    planner: "obstacle",
                    reason: "the index needs a precomputed visibility graph (--visibility precomputed, and the \
                             memory for it)"
                        .into(),
                });
            }
            (Some(g), true) => {
                let budget = options.index_memory.or(limit).unwrap_or(usize::MAX);
                let report = |done: usize, total: usize| options.progress.report("index", done as u64, total as u64);
                let view = QueryView { source: &GraphOnly(g) };
                match HubLabels::build_with_progress(view, |e: ViewEdge| e.weight, budget, &report) {
                    Some(ch) => Some(ch),
                    None => {
                        return Err(PlanError::Unsupported {
                            planner: "obstacle",
                            reason: format!(
                                "the index would take more than its memory budget of {} (raise --index-memory)",
                                viaplan_graph::human_bytes(budget)
                            ),
                        });
                    }
                }
            }
        };
        Ok(ObstaclePlanner {
            cspace,
            nodes,
            node_pos,
            node_tree,
            graph,
            mesh,
            node_of,
            landmarks,
            index,
            prepare_seconds: t0.elapsed().as_secs_f64(),
            critical_cos: options.critical_angle.map(|deg| deg.clamp(0.0, 180.0).to_radians().cos()),
            leave_obstacles: options.leave_obstacles,
            open_degree: OPEN_DEGREE,
        })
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

    fn matrix_targets(&self, targets: &[Coord<f64>]) -> MatrixTargets {
        let mut seen: Vec<Vec<(u32, f64)>> = vec![Vec::new(); self.nodes.len()];
        if self.graph.is_some() {
            let lists: Vec<Vec<u32>> = targets
                .par_iter()
                .map(|&t| if self.free().point_free(t) { self.seen_from(t, self.spot(t).as_ref()) } else { Vec::new() })
                .collect();
            for (k, list) in lists.iter().enumerate() {
                for &u in list {
                    if self.nodes[u as usize].tangent(targets[k]) {
                        seen[u as usize].push((k as u32, dist(self.node_pos[u as usize], targets[k])));
                    }
                }
            }
        }
        MatrixTargets { points: targets.to_vec(), seen, ..Default::default() }
    }

    /// One search from `source` serves every target: Dijkstra over the precomputed graph from
    /// the nodes the source sees, each target reached through the nodes that see it along a
    /// tangent (the query graph of a single plan, so the same lengths), or straight when the
    /// segment is free and shorter. Without a precomputed graph (or with laid-over options
    /// that change single plans: critical angle, leaving obstacles), plans each pair.
    fn matrix_row(&self, source: Coord<f64>, targets: &MatrixTargets) -> Vec<Option<(f64, f64)>> {
        let m = targets.points.len();
        let Some(graph) = self.graph.as_ref().filter(|_| self.critical_cos.is_none() && !self.leave_obstacles) else {
            return crate::planner::plan_pairs(self, source, &targets.points);
        };
        let fs = self.free();
        let cs = fs.cone_at(source);
        if !cs.is_free() {
            return vec![None; m];
        }
        let mut best = vec![f64::INFINITY; m];
        let seeds = self.seen_from(source, self.spot(source).as_ref());
        let n = self.nodes.len();
        let mut d = vec![f64::INFINITY; n];
        let mut heap = std::collections::BinaryHeap::new();
        for &u in &seeds {
            if self.nodes[u as usize].tangent(source) {
                let c = dist(source, self.node_pos[u as usize]);
                if c < d[u as usize] {
                    d[u as usize] = c;
                    heap.push(std::cmp::Reverse((OrdF64(c), u)));
                }
            }
        }
        while let Some(std::cmp::Reverse((OrdF64(du), u))) = heap.pop() {
            if du > d[u as usize] {
                continue;
            }
            for &(t, leg) in &targets.seen[u as usize] {
                best[t as usize] = best[t as usize].min(du + leg);
            }
            for (v, w) in graph.neighbours(u as usize) {
                let nd = du + w;
                if nd < d[v as usize] {
                    d[v as usize] = nd;
                    heap.push(std::cmp::Reverse((OrdF64(nd), v)));
                }
            }
        }
        targets
            .points
            .iter()
            .zip(best)
            .map(|(&t, b)| {
                if t == source {
                    return Some((0.0, 0.0));
                }
                let straight = dist(source, t);
                // The straight segment, when it beats the graph (the test is only worth it then).
                if straight < b {
                    let ct = fs.cone_at(t);
                    if ct.is_free()
                        && cs.free_sector(t).is_some()
                        && ct.free_sector(source).is_some()
                        && self.clear(source, t)
                    {
                        return Some((straight, straight));
                    }
                }
                (b.is_finite() && fs.point_free(t)).then_some((b, b))
            })
            .collect()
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
    /// The closed segment `a b` is clear (`FreeSpace::segment_clear`, with the cones at its
    /// ends already checked by the caller): the straight walk through the mesh's faces from `a`
    /// (which should not be a mesh vertex: a walk starts strictly inside a face) decides most
    /// segments, one that runs into a wall after a few faces, and the exact test the rest.
    fn clear(&self, a: Coord<f64>, b: Coord<f64>) -> bool {
        self.clear_from(a, None, b)
    }

    /// [`ObstaclePlanner::clear`], with `a` located in the mesh already when `at` is given.
    fn clear_from(&self, a: Coord<f64>, at: Option<&Spot>, b: Coord<f64>) -> bool {
        let fs = self.free();
        let walked = self.mesh.as_ref().and_then(|mesh| match at {
            Some(at) => mesh.walk_segment_through(fs, at, b),
            None => mesh.walk_segment_through(fs, &mesh.spot(a), b),
        });
        walked.unwrap_or_else(|| fs.segment_clear(a, b))
    }

    /// Plans `query` with the query-local convex obstacles of `overlay` added: their corners
    /// become path nodes for this query, and every edge into their inside is dropped; the
    /// prepared planner is only read.
    pub(crate) fn plan_with(&self, query: &Query, overlay: &Overlay) -> PlanResult {
        let t0 = Instant::now();
        let (mut s, g) = (query.start, query.goal);
        let fs = self.free();
        // A point strictly inside a free face of the triangulation is open in every direction
        // (no edge passes through it); else the exact cone decides. The start and the goal are
        // located in the mesh once, for their cones, walks and views.
        let cone_at = |x: Coord<f64>, at: Option<&Spot>| {
            if !overlay.is_empty() {
                fs.cone_with(x, overlay.rings())
            } else {
                match (self.mesh.as_ref(), at) {
                    (Some(m), Some(at)) => m.cone_at_spot(fs, at),
                    _ => fs.cone_at(x),
                }
            }
        };
        // (An overlay's cone needs no location.)
        let cone = |x: Coord<f64>| cone_at(x, if overlay.is_empty() { self.spot(x) } else { None }.as_ref());
        let mut s_at = self.spot(s);
        let mut cs = cone_at(s, s_at.as_ref());
        let mut lead_in = None;
        if !cs.is_free() {
            match self.leave_obstacles.then(|| self.exit_point(s)).flatten() {
                Some(exit) => {
                    lead_in = Some(s);
                    s = exit;
                    s_at = self.spot(s);
                    cs = cone_at(s, s_at.as_ref());
                }
                None => return PlanResult::failed(Status::StartNotFree, 0, t0.elapsed().as_secs_f64()),
            }
        }
        let g_at = self.spot(g);
        let cg = if g == s { cs.clone() } else { cone_at(g, g_at.as_ref()) };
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
        // In plain sight: the straight segment is the shortest path (the search would find it
        // too, after expanding the start's whole view).
        if overlay.is_empty()
            && lead_in.is_none()
            && cs.free_sector(g).is_some()
            && cg.free_sector(s).is_some()
            && self.clear_from(s, s_at.as_ref(), g)
        {
            let mut r = PlanResult::found(vec![s, g], dist(s, g), vec![], 1, t0.elapsed().as_secs_f64());
            r.note = self.critical_cos.map(|_| "critical-angle pruning was on: the length is not guaranteed optimal");
            return r;
        }
        if let Some(hl) = self.index.as_ref().filter(|_| overlay.is_empty() && lead_in.is_none()) {
            let single = (cs.free_sector_count() == 1, cg.free_sector_count() == 1);
            let seen = (self.seen_from(s, s_at.as_ref()), self.seen_from(g, g_at.as_ref()));
            return self.plan_on_index(hl, (s, g), seen, single, t0);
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
            let Some((lo, hi)) = crate::search::bounding_box(ring.iter().copied()) else { continue };
            for id in fs.edge_tree().intersecting([lo.x, lo.y, hi.x, hi.y]) {
                let e = &fs.edges()[id as usize];
                for v in [e.a, e.b] {
                    if overlay.on_boundary(v) && !pinch.iter().any(|p| p.0 == v) {
                        pinch.push((v, cone(v)));
                    }
                }
            }
        }
        // Past a handful of corners, the start's view is walked towards the goal as the search
        // needs it (on the prepared map, from a point inside the mesh's frame).
        let frontier = match (&self.mesh, &s_at) {
            (Some(mesh), Some(at)) if overlay.is_empty() && self.nodes.len() > SMALL_VIEW => {
                mesh.view_towards(fs, at, g)
            }
            _ => None,
        };
        let mut q = ObstacleQuery {
            p: self,
            s,
            g,
            s_at,
            g_at,
            cs,
            cg,
            overlay,
            extra,
            pinch,
            start_edges: Default::default(),
            frontier: std::cell::RefCell::new(frontier),
            bounds: Default::default(),
            certain: Default::default(),
        };
        let alt = self.landmarks.as_ref().filter(|_| overlay.is_empty() && q.cg.free_sector_count() == 1);
        let open = q.settle_start(alt.is_some());
        let n = self.nodes.len() as u32;
        let view = QueryView { source: &q };
        let mut filter = ObstacleFilter { q: &q, turn: (u32::MAX, u32::MAX, 0) };
        // The ALT heuristic needs the goal's costs from the landmarks; laid-over obstacles
        // would break its consistency, so it is used on the prepared map only. A goal where
        // obstacles touch gets no landmark bound, as when the bound rested on free-space
        // distances, whose triangle inequality fails there; the graph's bounds below do not rest
        // on it, but the rule is kept until tests take such goals. Finding those costs takes a visibility
        // expansion from the goal, which is dear in open ground with long sight lines (Monaco's
        // streets and sea: 0.6 ms median, against 57 us on aurora); there, seen from a start
        // that sees many corners, a query is first tried with the Euclidean bound alone (as
        // exact), and the landmarks are used only when it does not finish soon.
        let with_landmarks = |goal_costs: Option<GoalCosts>| {
            let q = &q;
            move |v: u32| {
                let e = q.euclid(v);
                match (&goal_costs, &self.landmarks) {
                    (Some(t), Some(lm)) if v < n => e.max(t.bound(lm, v as usize)),
                    _ => e,
                }
            }
        };
        let goal_costs = || alt.and_then(|lm| self.goal_costs(lm, g, &self.seen_from(g, q.g_at.as_ref())));
        let out = if alt.is_some() && open {
            // The Euclidean bound first; past EUCLID_FIRST closed nodes the search goes on with
            // the landmarks (what it closed so far stays closed, its costs exact).
            let euclid = |v: u32| q.euclid(v);
            let then = || with_landmarks(goal_costs());
            astar_filtered_switching(
                view,
                n,
                |v| v == n + 1,
                |e: ViewEdge| e.weight,
                euclid,
                EUCLID_FIRST,
                then,
                &mut filter,
            )
        } else {
            astar_filtered(view, n, |v| v == n + 1, |e: ViewEdge| e.weight, with_landmarks(goal_costs()), &mut filter)
        };
        self.finish(out, &q, lead_in, t0)
    }

    /// A search's outcome as a plan (the lead-in from a start inside an obstacle first).
    fn finish(
        &self,
        out: viaplan_search::SearchOutcome<u32, f64>,
        q: &ObstacleQuery<'_>,
        lead_in: Option<Coord<f64>>,
        t0: Instant,
    ) -> PlanResult {
        let seconds = t0.elapsed().as_secs_f64();
        match out.path {
            None => PlanResult::failed(Status::NoPath, out.expanded, seconds),
            Some((_, ids)) => {
                // (The start's stand-ins are the start.)
                let ids = ids.iter().filter(|&&v| v < q.first_rest());
                let via: Vec<Coord<f64>> = lead_in.into_iter().chain(ids.map(|&v| q.pos(v))).collect();
                let length = crate::polyline_length(&via);
                let mut r = PlanResult::found(via, length, vec![], out.expanded, seconds);
                r.note =
                    self.critical_cos.map(|_| "critical-angle pruning was on: the length is not guaranteed optimal");
                r
            }
        }
    }
}

/// The largest visibility graph [`Visibility::Auto`] precomputes, in bytes (1 GiB: about 35
/// million edges, a minute or more to build on 2 cores; the 1,126,866-vertex random grid needs
/// about 0.5 GiB).
pub const AUTO_GRAPH_BYTES: usize = 1 << 30;

/// A visibility graph that cannot take more than this (every pair of nodes an edge) is built
/// without looking up the memory available.
const SMALL_GRAPH_BYTES: f64 = 64.0 * 1024.0 * 1024.0;

/// Maps with fewer path nodes plan with the Euclidean heuristic alone, by default.
pub const LANDMARK_MIN_NODES: usize = 2_000;

/// Graphs whose sampled Euclidean searches close fewer nodes than this (median) get no
/// landmarks, by default ([`ObstacleOptions::landmark_min_expanded`]).
pub const LANDMARK_MIN_EXPANDED: usize = 600;

/// Searches in the sample of [`euclid_searches_long`].
const LANDMARK_SAMPLE: usize = 16;

/// The nodes with at least one edge: where landmarks and sample searches are placed.
fn linked_nodes(graph: &VisibilityGraph) -> Vec<u32> {
    (0..graph.node_count() as u32).filter(|&i| graph.degree(i as usize) > 0).collect()
}

/// At least half of [`LANDMARK_SAMPLE`] searches between seeded pairs of `linked`
/// ([`linked_nodes`]), with the Euclidean bound, close `limit` nodes (each stops there: the
/// sample costs at most `16 limit` expansions). `limit` 0: true.
fn euclid_searches_long(graph: &VisibilityGraph, pos: &[Coord<f64>], linked: &[u32], limit: usize) -> bool {
    if limit == 0 {
        return true;
    }
    if linked.len() < 2 {
        return false;
    }
    let view = QueryView { source: &GraphOnly(graph) };
    // SplitMix64 from a fixed seed: the same pairs, and the same choice, on every run.
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = |n: usize| {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) % n as u64) as usize
    };
    let long = (0..LANDMARK_SAMPLE)
        .filter(|_| {
            let (s, g) = (linked[next(linked.len())], linked[next(linked.len())]);
            let goal = pos[g as usize];
            let h = |v: u32| dist(pos[v as usize], goal);
            viaplan_search::astar_filtered_within(view, s, |v| v == g, |e: ViewEdge| e.weight, h, &mut NoFilter, limit)
                .is_err()
        })
        .count();
    2 * long >= LANDMARK_SAMPLE
}

/// How many nodes a query with landmarks first expands with the Euclidean heuristic alone
/// before it finds the goal's landmark costs and goes on with them, when its start sees
/// at least `EUCLID_FIRST_SEEN` nodes (a speed rule only: both searches are exact).
const EUCLID_FIRST: usize = 256;
const EUCLID_FIRST_SEEN: usize = 256;

/// A start in a face with a corner of this many edges or more is in open ground (see
/// `ObstacleQuery::settle_start`).
const OPEN_DEGREE: usize = 160;

/// Up to how many path nodes a query's start takes an edge to every node tangent from it,
/// each tested when the search takes it, instead of walking its view.
const SMALL_VIEW: usize = 128;

/// How many stand-ins a query's start may have (the part of its view the last holds is
/// walked whole).
const MAX_RESTS: usize = 256;

/// How far past the least bound left one part of the start's view reaches, as a share of
/// that bound.
const REST_STEP: f64 = 0.02;

/// How many landmarks the ALT heuristic of the precomputed graph uses.
const LANDMARKS: usize = 8;

/// The ALT heuristic over the precomputed graph: a few landmark nodes, each with its cost to
/// every node over paths that may bend at the node (`d(L, v)`: arriving along a tangent, by the
/// graph's edges or a first leg from the landmark tangent at the node). These are the shortest
/// paths of the graph with the landmark as a point, so `d(L, .)` changes along an edge by at most
/// its length, even at points where obstacles touch (the graph lets a path turn there any way,
/// the search does not: its costs are only higher). They are not free-space distances (a
/// shortest path may arrive at a node off a tangent, and the goal is such a way in), so the
/// goal's cost is not one number but two bounds ([`ObstaclePlanner::goal_costs`]): every way to
/// the goal from `v` ends with a leg from a node `w` that sees the goal along a tangent at `w`,
/// so it costs at least `min_w (d(L, w) + |w g|) - d(L, v)` and at least
/// `d(L, v) - max_w (d(L, w) - |w g|)` (the triangle inequality of the graph through `w`).
/// Goals where obstacles touch get none (a rule kept from free-space distances, see
/// [`ObstaclePlanner::plan_with`]).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct GraphLandmarks {
    bend_costs: Landmarks,
}

impl GraphLandmarks {
    /// Landmarks at the nodes nearest to the corners and side midpoints of the nodes' bounding
    /// box (the classic planar choice: far apart and on the rim), their costs found in
    /// parallel, among `linked` ([`linked_nodes`]). `see` lists every node a point sees
    /// (checked exactly).
    fn new(
        graph: &VisibilityGraph,
        nodes: &[PathNode],
        linked: &[u32],
        see: impl Fn(Coord<f64>, &mut Vec<u32>) + Sync,
    ) -> Self {
        let empty = GraphLandmarks { bend_costs: Landmarks::default() };
        if nodes.is_empty() {
            return empty;
        }
        let Some(bbox) = crate::search::bounding_box(nodes.iter().map(|n| n.pos)) else { return empty };
        let ids = crate::search::rim_sites(bbox, LANDMARKS, linked, |i| nodes[i as usize].pos);
        let bend: Vec<Vec<f64>> = ids
            .par_iter()
            .map(|&l| {
                let at = nodes[l].pos;
                let mut seen = Vec::new();
                see(at, &mut seen);
                // First legs: to every node the landmark sees, tangent there (it may bend there),
                // in place of the landmark's own edges.
                let first: Vec<(u32, f64)> = std::iter::once((l as u32, 0.0))
                    .chain(
                        seen.iter()
                            .filter(|&&v| v as usize != l && nodes[v as usize].tangent(at))
                            .map(|&v| (v, dist(at, nodes[v as usize].pos))),
                    )
                    .collect();
                costs_from_seeds(nodes.len(), &first, |v, relax| {
                    if v as usize != l {
                        graph.neighbours(v as usize).for_each(|(t, w)| relax.edge(t, w));
                    }
                })
            })
            .collect();
        GraphLandmarks { bend_costs: Landmarks::new(ids, bend) }
    }
}

/// The precomputed visibility graph alone, as a graph for the index.
struct GraphOnly<'a>(&'a VisibilityGraph);

impl EdgeSource for GraphOnly<'_> {
    type Edge = ViewEdge;

    fn node_bound(&self) -> usize {
        self.0.node_count()
    }
    fn edges_from(&self, v: u32, out: &mut Vec<ViewEdge>) {
        out.extend(self.0.neighbours(v as usize).map(|(t, w)| ViewEdge { source: v, target: t, weight: w }));
    }
}

impl ObstaclePlanner {
    /// A query answered by the index: the hub labels' cheapest way from every node that sees
    /// the start (seeded with that leg) to every node that sees the goal. Any path of the graph is
    /// collision-free (its edges are clear and meet only in a node's one wide free sector), so
    /// the cheapest is the shortest path, as the A* finds it; only which of equally short
    /// paths may differ. `seen` lists every node the start and the goal see
    /// ([`ObstaclePlanner::seen_from`]).
    fn plan_on_index(
        &self,
        hl: &HubLabels,
        (s, g): (Coord<f64>, Coord<f64>),
        (seen_s, seen_g): (Vec<u32>, Vec<u32>),
        single: (bool, bool),
        t0: Instant,
    ) -> PlanResult {
        let seeds = |p: Coord<f64>, seen: &[u32]| {
            seen.iter()
                .filter(|&&j| self.nodes[j as usize].tangent(p))
                .map(|&j| (j, dist(p, self.node_pos[j as usize])))
                .collect::<Vec<_>>()
        };
        let (from, to) = (seeds(s, &seen_s), seeds(g, &seen_g));
        // Every path through a node costs at least the way to it plus the A*'s heuristic on
        // from there (the straight line, or the landmarks' bound where the far end has one free
        // sector, as the A* takes them): admissible, so a lower bound.
        let floor = |list: &[(u32, f64)], end: Coord<f64>, one_sector: bool, seen: &[u32]| -> Vec<f64> {
            let lm = self.landmarks.as_ref().filter(|_| one_sector);
            let costs = lm.and_then(|lm| self.goal_costs(lm, end, seen));
            list.iter()
                .map(|&(j, c)| {
                    let e = dist(self.node_pos[j as usize], end);
                    c + match (lm, &costs) {
                        (Some(lm), Some(t)) => e.max(t.bound(lm, j as usize)),
                        _ => e,
                    }
                })
                .collect()
        };
        let found =
            hl.query_bounded(&from, &to, &floor(&from, g, single.1, &seen_g), &floor(&to, s, single.0, &seen_s));
        let settled = from.len() + to.len();
        let seconds = t0.elapsed().as_secs_f64();
        let mut r = match found {
            None => PlanResult::failed(Status::NoPath, settled, seconds),
            Some((_, path)) => {
                let via: Vec<Coord<f64>> =
                    std::iter::once(s).chain(path.iter().map(|&v| self.node_pos[v as usize])).chain([g]).collect();
                let length = crate::polyline_length(&via);
                PlanResult::found(via, length, vec![], settled, seconds)
            }
        };
        r.note = self.critical_cos.map(|_| "critical-angle pruning is not used with the index: the length is optimal");
        r
    }

    /// The index's memory in bytes, if one was built.
    pub fn index_bytes(&self) -> Option<usize> {
        self.index.as_ref().map(HubLabels::memory_bytes)
    }
}

/// Every path node `p` sees, checked exactly (sorted, each once): by triangular expansion over
/// `mesh` from where `p` lies in it, or the angular culling where `p` is outside it.
fn visible_nodes(
    fs: &FreeSpace,
    mesh: Option<(&FreeMesh, &Spot)>,
    node_of: &[u32],
    node_pos: &[Coord<f64>],
    node_tree: &NodeTree,
    p: Coord<f64>,
    out: &mut Vec<u32>,
) {
    let mut found: Vec<u32> = Vec::new();
    let on_mesh = mesh.is_some_and(|(mesh, at)| {
        mesh.visible_from_spot(fs, at, |w, certain| {
            let j = node_of[w as usize];
            if j != u32::MAX {
                found.push(j << 1 | u32::from(!certain));
            }
        })
    });
    if !on_mesh {
        visible_candidates(fs, node_pos, node_tree, p, &[], None, |j| found.push(j << 1 | 1));
    }
    found.sort_unstable();
    // One entry per node, the certain one first (its low bit is 0).
    found.dedup_by_key(|x| *x >> 1);
    let cp = mesh.map_or_else(|| fs.cone_at(p), |(m, at)| m.cone_at_spot(fs, at));
    for x in found {
        let (j, test) = (x >> 1, x & 1 == 1);
        let u = node_pos[j as usize];
        if u != p && cp.free_sector(u).is_some() && (!test || fs.segment_clear(p, u)) {
            out.push(j);
        }
    }
}

impl ObstaclePlanner {
    /// Where `p` lies in the mesh, if there is one.
    fn spot(&self, p: Coord<f64>) -> Option<Spot> {
        self.mesh.as_ref().map(|m| m.spot(p))
    }

    /// Every path node `p` sees, checked exactly (sorted, each once), `at` being where `p` lies
    /// in the mesh ([`ObstaclePlanner::spot`]; `None` without a mesh).
    fn seen_from(&self, p: Coord<f64>, at: Option<&Spot>) -> Vec<u32> {
        let mut seen = Vec::new();
        let mesh = self.mesh.as_ref().zip(at);
        visible_nodes(self.free(), mesh, &self.node_of, &self.node_pos, &self.node_tree, p, &mut seen);
        seen
    }

    /// The goal's two bounds for each landmark ([`GraphLandmarks`]): `reach`, the cheapest way
    /// from the landmark to the goal (the least, over the nodes that see the goal along a line
    /// tangent at the node, of the node's cost plus that leg, or the straight leg when the
    /// landmark sees the goal: every shortest path arrives one of these ways), and `leave`, the
    /// most, over those nodes, of the node's cost less its leg. `None` when no landmark reaches
    /// the goal. `seen` lists every path node that sees the goal
    /// ([`ObstaclePlanner::seen_from`]).
    fn goal_costs(&self, lm: &GraphLandmarks, g: Coord<f64>, seen: &[u32]) -> Option<GoalCosts> {
        let k = lm.bend_costs.count();
        let (mut reach, mut leave) = (vec![f64::INFINITY; k], vec![f64::NEG_INFINITY; k]);
        for &j in seen {
            let (j, u) = (j as usize, self.node_pos[j as usize]);
            let leg = dist(u, g);
            let tangent = self.nodes[j].tangent(g);
            for l in 0..k {
                if tangent {
                    let d = lm.bend_costs.from(l, j);
                    reach[l] = reach[l].min(d + leg);
                    leave[l] = leave[l].max(d - leg);
                } else if lm.bend_costs.ids()[l] == j {
                    reach[l] = reach[l].min(leg);
                }
            }
        }
        // No way in from a node: nothing bounds the far side.
        for b in &mut leave {
            if *b == f64::NEG_INFINITY {
                *b = f64::INFINITY;
            }
        }
        reach.iter().any(|c| c.is_finite()).then_some(GoalCosts { reach, leave })
    }
}

/// A goal's costs from the landmarks, as two one-sided bounds ([`ObstaclePlanner::goal_costs`]).
struct GoalCosts {
    reach: Vec<f64>,
    leave: Vec<f64>,
}

impl GoalCosts {
    /// The landmarks' lower bound of the cost from node `v` to the goal.
    fn bound(&self, lm: &GraphLandmarks, v: usize) -> f64 {
        lm.bend_costs.lower_bound_between(v, &self.reach, &self.leave)
    }
}

/// One query's view: the prepared nodes `0..n`, the start `n`, the goal `n + 1` and the free
/// corners of the overlay from `n + 2`.
struct ObstacleQuery<'a> {
    p: &'a ObstaclePlanner,
    s: Coord<f64>,
    g: Coord<f64>,
    /// Where the start and the goal lie in the mesh (if there is one).
    s_at: Option<Spot>,
    g_at: Option<Spot>,
    cs: Cone,
    cg: Cone,
    overlay: &'a Overlay,
    extra: Vec<Coord<f64>>,
    /// Points where the overlay meets the prepared obstacles, with their combined cones.
    pinch: Vec<(Coord<f64>, Cone)>,
    /// The start's edges, found once (a query may search twice).
    start_edges: std::cell::OnceCell<Vec<ViewEdge>>,
    /// The start's view walked towards the goal a part at a time (`None`: walked whole, once).
    /// What is left of it hangs from a chain of stand-ins for the start (nodes from
    /// [`ObstacleQuery::first_rest`] on, at the start's position, joined to it and to each
    /// other by edges of no length), `bounds[k]` the least cost of a path through the part
    /// the `k`-th holds.
    frontier: std::cell::RefCell<Option<ViewFrontier<'a>>>,
    bounds: std::cell::RefCell<Vec<f64>>,
    /// The targets the start's view saw along segments inside free faces, walked whole or so
    /// far in parts (sorted; their edges need no segment test).
    certain: std::cell::RefCell<Vec<u32>>,
}

impl ObstacleQuery<'_> {
    /// The start's or an overlay corner's edges (node `v`): straight to the goal, and to every
    /// node it may see along a tangent there, and to the overlay's corners. The nodes the mesh
    /// sees along segments inside free faces (certainly clear) go to `certain`, sorted.
    fn edges_seen_from(&self, v: u32, out: &mut Vec<ViewEdge>, certain: &mut Vec<u32>) {
        let nodes = &self.p.nodes;
        let n = nodes.len() as u32;
        let fs = self.p.free();
        let edge =
            |source: u32, target: u32, a: Coord<f64>, b: Coord<f64>| ViewEdge { source, target, weight: dist(a, b) };
        let from = self.pos(v);
        out.push(edge(v, n + 1, from, self.g));
        let start = out.len();
        if nodes.len() <= SMALL_VIEW {
            // A handful of corners: every one tangent from here is an edge, each tested only if
            // the search takes it (a search on such a map closes a few nodes; the view would
            // cost more than the tests it saves).
            for (j, node) in nodes.iter().enumerate() {
                if node.pos != from && node.tangent(from) {
                    out.push(edge(v, j as u32, from, node.pos));
                }
            }
            self.push_extra(v, from, out);
            return;
        }
        let at = self.located(v);
        let on_mesh = self.p.mesh.as_ref().is_some_and(|mesh| {
            let emit = |w: u32, sure: bool| {
                let j = self.p.node_of[w as usize];
                if j != u32::MAX && nodes[j as usize].tangent(from) {
                    out.push(edge(v, j, from, nodes[j as usize].pos));
                    if sure {
                        certain.push(j);
                    }
                }
            };
            match at {
                Some(at) => mesh.visible_from_spot(fs, at, emit),
                None => mesh.visible_from_point(fs, from, emit),
            }
        });
        if on_mesh {
            dedup_targets(out, start);
            certain.sort_unstable();
            certain.dedup();
        } else {
            visible_candidates(fs, &self.p.node_pos, &self.p.node_tree, from, &[], None, |j| {
                let node = &nodes[j as usize];
                if node.tangent(from) {
                    out.push(edge(v, j, from, node.pos));
                }
            });
        }
        self.push_extra(v, from, out);
    }

    /// Edges from node `v` at `from` to the overlay's corners.
    fn push_extra(&self, v: u32, from: Coord<f64>, out: &mut Vec<ViewEdge>) {
        let n = self.p.nodes.len() as u32;
        for (k, &x) in self.extra.iter().enumerate() {
            let t = n + 2 + k as u32;
            if t != v && x != from {
                out.push(ViewEdge { source: v, target: t, weight: dist(from, x) });
            }
        }
    }

    /// The start's edges: everything it may see, or the first part of it (found once per
    /// query); what it certainly sees goes to `certain`.
    fn start_edges(&self) -> &[ViewEdge] {
        let n = self.p.nodes.len() as u32;
        self.start_edges.get_or_init(|| {
            let mut out = Vec::with_capacity(64);
            if self.frontier.borrow().is_some() {
                out.push(ViewEdge { source: n, target: n + 1, weight: dist(self.s, self.g) });
                self.walk_on(n, &mut out);
            } else {
                let mut certain = Vec::with_capacity(64);
                self.edges_seen_from(n, &mut out, &mut certain);
                *self.certain.borrow_mut() = certain;
            }
            out
        })
    }

    /// The first of the start's stand-ins (see [`ObstacleQuery::frontier`]).
    #[inline]
    fn first_rest(&self) -> u32 {
        (self.p.nodes.len() + 2 + self.extra.len()) as u32
    }

    /// Walks the start's view on a part (up to a bound a little above the least one left), for
    /// node `from` (the start or a stand-in): an edge from it to every node seen tangent from
    /// the start, and one to the next stand-in if anything is left.
    fn walk_on(&self, from: u32, out: &mut Vec<ViewEdge>) {
        let mut frontier = self.frontier.borrow_mut();
        let Some(view) = frontier.as_mut() else { return };
        let (nodes, s) = (&self.p.nodes, self.s);
        let mut bounds = self.bounds.borrow_mut();
        let mut certain = self.certain.borrow_mut();
        let last = bounds.len() + 1 >= MAX_RESTS;
        let limit = match view.bound() {
            _ if last => f64::INFINITY,
            Some(b) => b + REST_STEP * b.max(dist(s, self.g)),
            None => f64::NEG_INFINITY,
        };
        let start = out.len();
        let had = certain.len();
        view.advance(limit, |w, sure| {
            let j = self.p.node_of[w as usize];
            if j != u32::MAX && nodes[j as usize].tangent(s) {
                out.push(ViewEdge { source: from, target: j, weight: dist(s, nodes[j as usize].pos) });
                if sure {
                    certain.push(j);
                }
            }
        });
        dedup_targets(out, start);
        if certain.len() > had {
            certain.sort_unstable();
            certain.dedup();
        }
        if let Some(b) = view.bound() {
            // Everything left is at least `b` away through the start, and at least the bound of
            // the part before (whatever it holds was left then too).
            let b = bounds.last().map_or(b, |&prev| prev.max(b));
            let next = self.first_rest() + bounds.len() as u32;
            bounds.push(b);
            out.push(ViewEdge { source: from, target: next, weight: 0.0 });
        }
    }

    /// Settles how the start's view is walked, and tells whether the start lies in open
    /// ground, where the goal's view (which the landmarks' bound needs) is dear and a search
    /// with the Euclidean bound alone often ends soon: a corner of the start's face has at
    /// least `OPEN_DEGREE` edges (without a graph to tell: the start sees at least
    /// `EUCLID_FIRST_SEEN` nodes). On Monaco's buildings the corners' rule picks the starts
    /// that see 260 or more (the other 18 of 40 see at most 188, their corners have at most
    /// 146 edges); aurora's corners have at most 134 edges, v50000's 47.
    ///
    /// A search that takes the landmarks from the start reaches as far as its path is long by
    /// a bound much tighter than the parts' Euclidean one: every part would be walked, which
    /// is dearer than walking the view whole at once, so it gets the whole view.
    fn settle_start(&mut self, landmarks: bool) -> bool {
        if !landmarks {
            // The rule only chooses between heuristics.
            return false;
        }
        let node_of = &self.p.node_of;
        let open = match (&self.p.graph, &self.p.mesh, &self.s_at) {
            (Some(graph), Some(mesh), Some(at)) => mesh.corners_around(at).iter().any(|&v| {
                let j = node_of.get(v as usize).copied().unwrap_or(u32::MAX);
                j != u32::MAX && graph.degree(j as usize) >= self.p.open_degree
            }),
            _ => self.start_edges().len() >= EUCLID_FIRST_SEEN,
        };
        if !open {
            *self.frontier.get_mut() = None;
        }
        open
    }

    /// The Euclidean bound from node `v` to the goal (from a stand-in for the start: the least
    /// cost of a path through its part of the view, if more).
    #[inline]
    fn euclid(&self, v: u32) -> f64 {
        dist(self.pos(v), self.g).max(self.rest_bound(v))
    }

    /// The least cost of a path through the start's stand-in `v` (0 for any other node).
    #[inline]
    fn rest_bound(&self, v: u32) -> f64 {
        match v.checked_sub(self.first_rest()) {
            Some(k) => self.bounds.borrow().get(k as usize).copied().unwrap_or(0.0),
            None => 0.0,
        }
    }

    /// `v` is the start or one of its stand-ins.
    #[inline]
    fn is_start(&self, v: u32) -> bool {
        v == self.p.nodes.len() as u32 || v >= self.first_rest()
    }

    /// Where node `v` lies in the mesh, if it is the start or the goal (located once a query).
    fn located(&self, v: u32) -> Option<&Spot> {
        let n = self.p.nodes.len() as u32;
        if self.is_start(v) {
            self.s_at.as_ref()
        } else if v == n + 1 {
            self.g_at.as_ref()
        } else {
            None
        }
    }

    #[inline]
    fn pos(&self, v: u32) -> Coord<f64> {
        let n = self.p.nodes.len() as u32;
        if v < n {
            self.p.node_pos[v as usize]
        } else if v == n {
            self.s
        } else if v == n + 1 {
            self.g
        } else if v >= self.first_rest() {
            self.s
        } else {
            self.extra[(v - n - 2) as usize]
        }
    }
}

impl EdgeSource for ObstacleQuery<'_> {
    type Edge = ViewEdge;

    fn node_bound(&self) -> usize {
        self.p.nodes.len() + 2 + self.extra.len() + if self.frontier.borrow().is_some() { MAX_RESTS } else { 0 }
    }

    fn kept_edges(&self, v: u32) -> Option<&[ViewEdge]> {
        (v == self.p.nodes.len() as u32).then(|| self.start_edges())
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
        if v == n {
            out.extend_from_slice(self.start_edges());
            return;
        }
        if v >= self.first_rest() {
            self.walk_on(v, out);
            return;
        }
        if v > n + 1 {
            self.edges_seen_from(v, out, &mut Vec::new());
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
            None if self.p.mesh.is_some() => {
                let mesh = self.p.mesh.as_ref().expect("checked");
                let start = out.len();
                mesh.visible_from_vertex(fs, a.vertex, Some((a.last, a.first)), |w, _| {
                    let j = self.p.node_of[w as usize];
                    if j != u32::MAX && j != v {
                        let b = &nodes[j as usize];
                        if a.tangent(b.pos) && b.tangent(a.pos) {
                            out.push(edge(v, j, a.pos, b.pos));
                        }
                    }
                });
                dedup_targets(out, start);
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

/// Keeps one edge per target among `out[start..]` (the mesh may see a node along two windows).
fn dedup_targets(out: &mut Vec<ViewEdge>, start: usize) {
    out[start..].sort_unstable_by_key(|e| e.target);
    let mut k = start;
    for i in start..out.len() {
        if k == start || out[i].target != out[k - 1].target {
            out[k] = out[i];
            k += 1;
        }
    }
    out.truncate(k);
}

struct ObstacleFilter<'a, 'b> {
    q: &'a ObstacleQuery<'b>,
    /// The taut filter's turn at the node being expanded: (node, predecessor, turn), found
    /// once for all its edges.
    turn: (u32, u32, i8),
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
            Some(p) if e.source < n => {
                let (node, pp) = (&self.q.p.nodes[e.source as usize], self.q.pos(p));
                if (self.turn.0, self.turn.1) != (e.source, p) {
                    self.turn = (e.source, p, node.turn_from(pp));
                }
                node.taut_turning(self.turn.2, pp, self.q.pos(e.target))
            }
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
        if e.target >= q.first_rest() {
            return true; // to a stand-in for the start: no segment
        }
        let (a, b) = (q.pos(e.source), q.pos(e.target));
        let from_start = q.is_start(e.source);
        if from_start && q.cs.free_sector(b).is_none() {
            return false;
        }
        if e.target == n + 1 && q.cg.free_sector(a).is_none() {
            return false;
        }
        if from_start && q.certain.borrow().binary_search(&e.target).is_ok() {
            return true; // seen along a segment inside free faces
        }
        // Walked from the end that is no path node (the start, the goal, an overlay corner),
        // located once if it is the start or the goal.
        if e.source < n { q.p.clear_from(b, q.located(e.target), a) } else { q.p.clear_from(a, q.located(e.source), b) }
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
                    .map(|&(x, y, w, h)| Obstacle::polygon(poly(&rect(x as f64, y as f64, w as f64, h as f64))))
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
                let options = ObstacleOptions { visibility, landmark_min_nodes: 0, landmark_min_expanded: 0, ..Default::default() };
                let prepared = ObstaclePlanner::new(&map, &options).expect("prepare");
                let got = prepared.plan_with(&query, &Overlay::new(&rings));
                let cs = &prepared.cspace;
                let mut grown = cs.grown.clone();
                grown.extend(rings.iter().map(|r| poly(r)));
                let free = FreeSpace::new(&grown, cs.boundary.as_deref());
                let local = ConfigSpace { scaling_width: 0.0, grown_from: vec![], grown, boundary: cs.boundary.clone(), free };
                let want = ObstaclePlanner::from_config_space(local, &options, Instant::now()).expect("prepare").plan(&query);
                prop_assert_eq!(got.status, want.status, "{:?} vs {:?}", got.via_points, want.via_points);
                if let (Some(a), Some(b)) = (got.length, want.length) {
                    prop_assert!((a - b).abs() < 1e-9 * (1.0 + b), "length {} vs {}: {:?} vs {:?}", a, b, got.via_points, want.via_points);
                }
            }
        }
    }
}

#[cfg(test)]
mod start_parts_tests {
    use super::*;
    use geo::LineString;
    use proptest::prelude::*;
    use viaplan_map::Obstacle;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        /// The start's view walked in parts (every start taken as in open ground: the Euclidean
        /// bound first, then the landmarks) gives the same answers as the view walked whole with
        /// the landmarks from the start (no start in open ground), on crowded lattice maps of
        /// 130 to 400 path nodes where obstacles touch, overlap and line up.
        #[test]
        fn parts_of_the_start_view_plan_as_the_whole_view(
            obs in prop::collection::vec((0i32..58, 0i32..58, 1i32..4, 1i32..4), 60..120),
            queries in prop::collection::vec((0i32..=120, 0i32..=120, 0i32..=120, 0i32..=120), 4..12),
        ) {
            let rect = |x: f64, y: f64, w: f64, h: f64| {
                Polygon::new(LineString::from(vec![(x, y), (x + w, y), (x + w, y + h), (x, y + h)]), vec![])
            };
            let map = Map {
                boundary: Some(rect(0.0, 0.0, 60.0, 60.0)),
                obstacles: obs.iter().map(|&(x, y, w, h)| Obstacle::polygon(rect(x.into(), y.into(), w.into(), h.into()))).collect(),
                ..Map::default()
            };
            let options = ObstacleOptions { visibility: Visibility::Precomputed, landmark_min_nodes: 0, landmark_min_expanded: 0, ..Default::default() };
            let mut open = ObstaclePlanner::new(&map, &options).expect("prepare");
            prop_assume!(open.nodes.len() > SMALL_VIEW);
            open.open_degree = 0;
            let mut closed = open.clone();
            closed.open_degree = usize::MAX;
            for &(a, b, c, d) in &queries {
                let q = Query::new([f64::from(a) * 0.5, f64::from(b) * 0.5], [f64::from(c) * 0.5, f64::from(d) * 0.5]);
                let (x, y) = (open.plan(&q), closed.plan(&q));
                prop_assert_eq!(x.status, y.status, "{:?}", q);
                match (x.length, y.length) {
                    (Some(l), Some(m)) => prop_assert!((l - m).abs() <= 1e-9 * m.max(1.0), "{:?}: parts {}, whole {}", q, l, m),
                    (l, m) => prop_assert_eq!(l, m),
                }
            }
        }
    }
}

#[cfg(test)]
mod landmark_rule_tests {
    use super::*;
    use geo::LineString;
    use viaplan_map::Obstacle;

    fn rect(x: f64, y: f64, w: f64, h: f64) -> Polygon<f64> {
        let r = vec![Coord { x, y }, Coord { x: x + w, y }, Coord { x: x + w, y: y + h }, Coord { x, y: y + h }];
        Polygon::new(LineString::from(r), vec![])
    }

    fn planner(boundary: Option<Polygon<f64>>, obstacles: Vec<Polygon<f64>>, min_expanded: usize) -> ObstaclePlanner {
        let map =
            Map { boundary, obstacles: obstacles.into_iter().map(Obstacle::polygon).collect(), ..Default::default() };
        let options = ObstacleOptions {
            visibility: Visibility::Precomputed,
            landmark_min_nodes: 0,
            landmark_min_expanded: min_expanded,
            ..Default::default()
        };
        ObstaclePlanner::new(&map, &options).expect("prepare")
    }

    /// Open ground (squares scattered apart): a Euclidean search between two corners closes a
    /// few nodes, and no landmarks are prepared. A comb (walls hanging alternately from the
    /// bottom and the top of the work space): a search winds through every gap between its ends
    /// and closes most nodes on the way, and they are. With 0 they are prepared in any case.
    #[test]
    fn landmarks_are_prepared_where_euclidean_searches_run_long() {
        let open: Vec<_> = (0..12)
            .flat_map(|i| (0..12).map(move |j| rect(3.0 * f64::from(i), 3.0 * f64::from(j), 1.0, 1.0)))
            .collect();
        assert!(planner(None, open.clone(), 50).landmarks.is_none());
        assert!(planner(None, open, 0).landmarks.is_some());
        let walls = 150;
        let comb: Vec<_> = (0..walls)
            .map(|i| {
                let (x, y) = (2.0 * f64::from(i) + 1.0, if i % 2 == 0 { -1.0 } else { 2.0 });
                rect(x, y, 0.5, 101.0)
            })
            .collect();
        let frame = rect(-1.0, -1.0, 2.0 * f64::from(walls) + 2.0, 104.0);
        let p = planner(Some(frame), comb, 50);
        assert!(p.landmarks.is_some());
        // The search still finds the way through every gap.
        let r = p.plan(&Query::new([0.0, 50.0], [2.0 * f64::from(walls) + 0.5, 50.0]));
        assert_eq!(r.status, Status::Ok);
        assert!(r.length.expect("length") > 95.0 * f64::from(walls));
    }
}
