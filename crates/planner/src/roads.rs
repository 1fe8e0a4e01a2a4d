//! Rankin & Crane's roads planner: the shortest route along a network of road centre-lines,
//! with off-road legs from the start and to the goal.

use crate::parts::{Part, join};
use crate::roads_index::{RoadIndex, StoredIndex};
use crate::roads_nodes::{NodeJoins, node_index};
use crate::roads_seeds::{ReverseNetwork, Seed, cheapest_road_at, costs_of, undominated};
use crate::search::{Search, free_ends};
use crate::view::{EdgeSource, QueryView, ViewEdge};
use crate::{Leg, LegKind, MatrixTargets, PlanError, PlanResult, Planner, Scene, Status};
use geo::{Coord, Polygon};
use std::collections::{BTreeMap, HashMap};
use std::time::Instant;
use viaplan_geom::{Cone, ConfigSpace};
use viaplan_graph::{RoadNetwork, dist};
use viaplan_map::{Map, Query};
use viaplan_search::{ContractionHierarchy, EdgeFilter, Landmarks, Sweep};

/// Settings of the roads planner.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadsOptions {
    /// Off-road legs cost their length times this factor (road legs cost their length).
    pub off_road_factor: f64,
    /// Overrides the map's scaling width for the collision checks of off-road legs.
    pub scaling_width: Option<f64>,
    /// Merged planner: the longest off-road leg between two prepared nodes (road nodes and
    /// obstacle corners); legs from the start and to the goal are not limited. `None`: no
    /// limit, the path is optimal for the cost over the whole graph; a limit keeps the search
    /// local on large cities, and the path is then optimal among paths whose inner off-road
    /// legs are no longer than it.
    pub max_off_road_leg: Option<f64>,
    /// Roads planner: answer on a contraction hierarchy of the road network built at
    /// preparation (the default), else by A* with landmarks over the network. Same costs.
    pub contraction_hierarchy: bool,
    /// Roads planner with the contraction hierarchy: find, at preparation, which joins can
    /// matter for a query between two road nodes, and keep the hierarchy's searches from them,
    /// so such a query is one merge of two sorted lists (Monaco: 14 us against 4 ms). Same
    /// costs; preparation takes longer (Monaco's 16,398 nodes: 1.8 s -> 11 s on 2 cores) and
    /// memory grows (about 8 KB a node in open ground), so it is asked for, as the obstacle
    /// planner's index is, and saved with `viaplan prepare`. Default off.
    pub node_joins: bool,
    /// The most memory the node joins may take, in bytes (`None`: three quarters of the memory
    /// available, see [`crate::default_memory_limit`]); beyond it preparation fails with the
    /// figure needed.
    pub memory_limit: Option<usize>,
}

impl RoadsOptions {
    /// The map has roads and the factor is a positive number, for planner `planner`.
    pub(crate) fn check(&self, map: &Map, planner: &'static str) -> Result<(), PlanError> {
        if map.roads.is_empty() {
            return Err(PlanError::Unsupported { planner, reason: "the map has no roads".into() });
        }
        if !(self.off_road_factor.is_finite() && self.off_road_factor > 0.0) {
            return Err(PlanError::Unsupported {
                planner,
                reason: format!("the off-road factor must be a positive number, not {}", self.off_road_factor),
            });
        }
        Ok(())
    }
}

impl Default for RoadsOptions {
    fn default() -> Self {
        RoadsOptions {
            off_road_factor: 2.0,
            scaling_width: None,
            max_off_road_leg: None,
            contraction_hierarchy: true,
            node_joins: false,
            memory_limit: None,
        }
    }
}

/// The roads planner, prepared for one map.
#[derive(Debug, Clone)]
pub struct RoadsPlanner {
    pub(crate) cspace: ConfigSpace,
    pub(crate) net: RoadNetwork,
    /// The triangulation of the free space, to tell join points in open ground quickly.
    pub(crate) mesh: Option<viaplan_mesh::FreeMesh>,
    /// Every road stretch and every road's box, to find the roads nearest a point first and
    /// those within a distance.
    index: RoadIndex,
    landmarks: Landmarks,
    /// The contraction hierarchy of the network, when queries use it.
    pub(crate) ch: Option<ContractionHierarchy>,
    /// The network's edges reversed, for the goal side's seeds and the matrix.
    pub(crate) reversed: ReverseNetwork,
    /// The hierarchy's one-to-all order, for the bounds on a query's seeds.
    pub(crate) sweep: Option<Sweep>,
    /// The joins of every road node that can matter, found at preparation.
    pub(crate) node_joins: Option<NodeJoins>,
    /// The road node at each position (not saved).
    pub(crate) node_at: HashMap<(u64, u64), u32>,
    pub(crate) factor: f64,
    prepare_seconds: f64,
}

/// Number of ALT landmarks on the road network.
const LANDMARKS: usize = 8;

/// The prepared road network alone, as a graph for the landmark Dijkstras.
struct RoadsOnly<'a>(&'a RoadNetwork);

impl EdgeSource for RoadsOnly<'_> {
    type Edge = ViewEdge;

    fn node_bound(&self) -> usize {
        self.0.node_count()
    }
    fn edges_from(&self, v: u32, out: &mut Vec<ViewEdge>) {
        out.extend(self.0.out_edges(v as usize).map(|(t, w)| ViewEdge { source: v, target: t, weight: w }));
    }
}

/// The road network with what is read off it, saved as one part: the spatial index (as its
/// trees' orders), the landmarks, the node joins, the factor and the preparation time.
type NetworkPart = (RoadNetwork, StoredIndex, Landmarks, Option<NodeJoins>, f64, f64);

/// The contraction hierarchy with its sweep order, saved as one part. The order is kept
/// (finding it is most of building the sweep, which was a fifth of Andorra's load); the rest of
/// the sweep is laid out from it.
type HierarchyPart = (Option<ContractionHierarchy>, Option<SweepOrder>);

/// A kept [`Sweep::order`], stored as one byte string.
#[derive(serde::Serialize, serde::Deserialize)]
struct SweepOrder(#[serde(with = "viaplan_store::flat")] Vec<u32>);

/// The network part decoded, with what is built from it on loading.
struct LoadedNetwork {
    net: RoadNetwork,
    index: RoadIndex,
    reversed: ReverseNetwork,
    landmarks: Landmarks,
    node_joins: Option<NodeJoins>,
    factor: f64,
    prepare_seconds: f64,
}

fn network_part(part: &Part<'_>) -> Result<LoadedNetwork, String> {
    let (net, stored, landmarks, node_joins, factor, prepare_seconds): NetworkPart = part.decode()?;
    let index = RoadIndex::from_stored(&net, stored)?;
    let reversed = ReverseNetwork::new(&net);
    Ok(LoadedNetwork { net, index, reversed, landmarks, node_joins, factor, prepare_seconds })
}

/// The hierarchy part decoded, with its sweep laid out.
fn hierarchy_part(part: &Part<'_>) -> Result<(Option<ContractionHierarchy>, Option<Sweep>), String> {
    let (ch, order): HierarchyPart = part.decode()?;
    let sweep = match (&ch, order) {
        (None, None) => None,
        (Some(ch), Some(SweepOrder(order))) => {
            Some(Sweep::with_order(ch, order).ok_or("the kept sweep order does not fit the contraction hierarchy")?)
        }
        _ => return Err("a contraction hierarchy and its sweep order come together".into()),
    };
    Ok((ch, sweep))
}

/// Saved as four parts (the free space, the triangulation, the network, the hierarchy) that
/// loading decodes, and builds on, in parallel.
impl serde::Serialize for RoadsPlanner {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let network =
            (&self.net, self.index.stored(), &self.landmarks, &self.node_joins, self.factor, self.prepare_seconds);
        let hierarchy = (&self.ch, self.sweep.as_ref().map(|w| SweepOrder(w.order().to_vec())));
        let mut t = s.serialize_tuple(4)?;
        t.serialize_element(&Part::of::<_, S::Error>(&self.cspace)?)?;
        t.serialize_element(&Part::of::<_, S::Error>(&self.mesh)?)?;
        t.serialize_element(&Part::of::<_, S::Error>(&network)?)?;
        t.serialize_element(&Part::of::<_, S::Error>(&hierarchy)?)?;
        t.end()
    }
}

impl<'de> serde::Deserialize<'de> for RoadsPlanner {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let [cspace, mesh, network, hierarchy] = <[Part<'de>; 4]>::deserialize(d)?;
        let parts = [&cspace, &mesh, &network, &hierarchy];
        let ((cspace, mesh), (network, hierarchy)) = join(
            &parts,
            || join(&parts, || cspace.decode::<ConfigSpace>(), || mesh.decode::<Option<viaplan_mesh::FreeMesh>>()),
            || join(&parts, || network_part(&network), || hierarchy_part(&hierarchy)),
        );
        let (cspace, mesh) = (cspace.map_err(D::Error::custom)?, mesh.map_err(D::Error::custom)?);
        let LoadedNetwork { net, index, reversed, landmarks, node_joins, factor, prepare_seconds } =
            network.map_err(D::Error::custom)?;
        let (ch, sweep) = hierarchy.map_err(D::Error::custom)?;
        if let Some(ch) = &ch {
            if ch.node_count() != net.node_count() {
                return Err(D::Error::custom("the contraction hierarchy does not fit the road network"));
            }
        }
        let mut p = RoadsPlanner {
            cspace,
            net,
            mesh,
            index,
            landmarks,
            ch,
            reversed,
            sweep,
            node_joins,
            node_at: HashMap::new(),
            factor,
            prepare_seconds,
        };
        if let Some(joins) = &p.node_joins {
            if !joins.fits(&p) {
                return Err(D::Error::custom("the prepared joins of the road nodes do not fit the road network"));
            }
            p.node_at = node_index(&p);
        }
        Ok(p)
    }
}

impl RoadsPlanner {
    /// Builds the road network (intersections found automatically) and the configuration
    /// space in which off-road legs are checked.
    ///
    /// # Errors
    /// [`PlanError::Unsupported`] for a map without roads or a factor that is not a positive
    /// number; [`PlanError::Geometry`] when the work space vanishes after dilation.
    pub fn new(map: &Map, options: &RoadsOptions) -> Result<Self, PlanError> {
        let t0 = Instant::now();
        options.check(map, "roads")?;
        let rs = options.scaling_width.unwrap_or_else(|| map.vehicle.map_or(0.0, |v| v.scaling_width));
        let obstacles: Vec<Polygon<f64>> = map.obstacles.iter().map(|o| o.polygon.clone()).collect();
        let cspace = ConfigSpace::new(&obstacles, map.boundary.as_ref(), rs)?;
        let net = crate::search::road_network(map);
        let landmarks = Landmarks::farthest(QueryView { source: &RoadsOnly(&net) }, LANDMARKS, |e: ViewEdge| e.weight);
        let index = RoadIndex::new(&net);
        let mesh = viaplan_mesh::FreeMesh::new(&cspace.free).ok();
        let ch = options
            .contraction_hierarchy
            .then(|| ContractionHierarchy::build(QueryView { source: &RoadsOnly(&net) }, |e: ViewEdge| e.weight));
        let mut p = RoadsPlanner {
            cspace,
            reversed: ReverseNetwork::new(&net),
            sweep: ch.as_ref().map(Sweep::new),
            net,
            mesh,
            index,
            landmarks,
            ch,
            node_joins: None,
            node_at: HashMap::new(),
            factor: options.off_road_factor,
            prepare_seconds: 0.0,
        };
        if options.node_joins && p.ch.is_some() {
            let max_bytes = options.memory_limit.or_else(crate::default_memory_limit).unwrap_or(usize::MAX);
            p.node_joins = Some(NodeJoins::build(&p, max_bytes)?);
            p.node_at = node_index(&p);
        }
        p.prepare_seconds = t0.elapsed().as_secs_f64();
        Ok(p)
    }

    /// The road network.
    pub fn network(&self) -> &RoadNetwork {
        &self.net
    }
}

/// Where a query point joins one road: the chain edge `k`, the parameter along it, the point.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Join {
    pub(crate) k: usize,
    pub(crate) t: f64,
    pub(crate) p: Coord<f64>,
}

impl Join {
    /// Where `p` joins road `r`: its closest point.
    pub(crate) fn closest(net: &RoadNetwork, r: usize, p: Coord<f64>) -> Option<Join> {
        net.closest_on_road(r, p).map(|(k, t, p)| Join { k, t, p })
    }
}

/// The way along one stretch from join `j` of road `r` straight to join `gj` of road `r2`
/// (the same road, or one that runs along the same stretch), when some road along it may be
/// driven that way: its length.
pub(crate) fn along(net: &RoadNetwork, (r, j): (usize, Join), (r2, gj): (usize, Join)) -> Option<f64> {
    let (a, b) = net.stretch(r, j.k);
    let tg = match net.stretch(r2, gj.k) {
        x if x == (a, b) => gj.t,
        x if x == (b, a) => 1.0 - gj.t,
        _ => return None,
    };
    // Two joins at the same point, projected from different places, may get parameters that
    // differ by rounding either way: a step of 1e-12 of the stretch is none.
    // Forwards in `r`'s order `r` itself may be driven.
    (gj.p == j.p || tg >= j.t - 1e-12 || (tg <= j.t + 1e-12 && backwards_along(net, r, j.k))).then(|| dist(j.p, gj.p))
}

/// Whether some road along road `r`'s stretch `k` may be driven backwards, against `r`'s order
/// (forwards `r` itself may).
pub(crate) fn backwards_along(net: &RoadNetwork, r: usize, k: usize) -> bool {
    let (a, b) = net.stretch(r, k);
    if net.roads_sharing(a, b).is_empty() { !net.is_oneway(r) } else { net.along_to(b, a).next().is_some() }
}

/// Whether a route at road node `v` may head along its stretch towards node `towards` (`NONE`:
/// it stays at `v`, always).
fn may_head(net: &RoadNetwork, v: u32, towards: u32) -> bool {
    towards == NONE || net.original(v) == v || net.along_to(v, towards).next().is_some()
}

/// The roads running along the stretch of road `r`'s chain edge `k`: `r` alone, or every
/// road that shares it.
pub(crate) fn on_stretch(net: &RoadNetwork, r: usize, k: usize) -> impl Iterator<Item = usize> + '_ {
    let (a, b) = net.stretch(r, k);
    let shared = net.roads_sharing(a, b);
    std::iter::once(r).filter(move |_| shared.is_empty()).chain(shared.iter().map(|&x| x as usize))
}

/// One query's joins to every road: start connector `first + r` and goal connector
/// `first + roads + r` for road `r`, and which road nodes lead on to which goal connector.
pub(crate) struct Joins {
    first: u32,
    roads: u32,
    pub(crate) starts: Vec<Option<Join>>,
    pub(crate) goals: Vec<Option<Join>>,
    /// Road node -> (goal connector, cost along the road, the node the way heads for along
    /// its stretch or `NONE` for a join at the node itself), in node order (so the seeds built
    /// from it come in the same order on every run).
    to_goal: BTreeMap<u32, Vec<(u32, f64, u32)>>,
}

impl Joins {
    /// The closest point of every road to `s` and to `g`; connectors are numbered from `first`.
    pub(crate) fn new(net: &RoadNetwork, s: Coord<f64>, g: Coord<f64>, first: u32) -> Self {
        Self::some(net, s, g, first, None)
    }

    /// As [`Joins::new`], joining only the roads listed (`(for the start, for the goal)`,
    /// sorted) when `only` is given.
    pub(crate) fn some(
        net: &RoadNetwork,
        s: Coord<f64>,
        g: Coord<f64>,
        first: u32,
        only: Option<(&[usize], &[usize])>,
    ) -> Self {
        let join = |p: Coord<f64>, list: Option<&[usize]>| -> Vec<Option<Join>> {
            let mut out: Vec<Option<Join>> = vec![None; net.road_count()];
            let mut one = |r: usize| out[r] = Join::closest(net, r, p);
            match list {
                Some(list) => list.iter().for_each(|&r| one(r)),
                None => (0..net.road_count()).for_each(&mut one),
            }
            out
        };
        let starts = join(s, only.map(|o| o.0));
        // The same point with the same roads (a road node's own joins) is joined once.
        let goals =
            if s == g && only.is_none_or(|(a, b)| a == b) { starts.clone() } else { join(g, only.map(|o| o.1)) };
        Self::with(net, first, starts, goals)
    }

    /// The joins given as (road, join), none to the other roads.
    pub(crate) fn of(net: &RoadNetwork, first: u32, starts: &[(usize, Join)], goals: &[(usize, Join)]) -> Self {
        let spread = |list: &[(usize, Join)]| {
            let mut out: Vec<Option<Join>> = vec![None; net.road_count()];
            list.iter().for_each(|&(r, j)| out[r] = Some(j));
            out
        };
        Self::with(net, first, spread(starts), spread(goals))
    }

    fn with(net: &RoadNetwork, first: u32, starts: Vec<Option<Join>>, goals: Vec<Option<Join>>) -> Self {
        let roads = net.road_count() as u32;
        let mut to_goal: BTreeMap<u32, Vec<(u32, f64, u32)>> = BTreeMap::new();
        for (r, j) in goals.iter().enumerate() {
            let Some(j) = j else { continue };
            let (a, b) = net.stretch(r, j.k);
            let target = first + roads + r as u32;
            // From either end along the stretch where some road running along it may be
            // driven that way (the join's road forwards always), or from the node the join is.
            for (from, to, way) in [(a, b, true), (b, a, backwards_along(net, r, j.k))] {
                let here = j.p == net.nodes()[from as usize];
                if here || way {
                    let towards = if here { NONE } else { to };
                    to_goal.entry(from).or_default().push((target, dist(net.nodes()[from as usize], j.p), towards));
                }
            }
        }
        Joins { first, roads, starts, goals, to_goal }
    }

    /// The start's seeds through the joins of `roads`: (road node, the factor times the leg from
    /// `s` plus the way along the stretch onto the node, road).
    pub(crate) fn start_seeds(
        &self,
        net: &RoadNetwork,
        s: Coord<f64>,
        factor: f64,
        roads: impl IntoIterator<Item = usize>,
    ) -> Vec<Seed> {
        let n = net.node_count() as u32;
        let (mut seeds, mut out) = (Vec::new(), Vec::new());
        for r in roads {
            let Some(j) = self.starts[r] else { continue };
            let c = factor * dist(s, j.p);
            out.clear();
            self.connector_edges(net, self.first + r as u32, (NONE, s), factor, &mut out);
            seeds.extend(out.iter().filter(|e| e.target < n).map(|e| (e.target, c + e.weight, r)));
        }
        seeds
    }

    /// The goal's seeds through the joins of the roads `keep` accepts: (road node, the way
    /// along the stretch onto the join plus the factor times the leg on to `g`, road).
    pub(crate) fn goal_seeds(
        &self,
        net: &RoadNetwork,
        g: Coord<f64>,
        factor: f64,
        keep: impl Fn(usize) -> bool,
    ) -> Vec<Seed> {
        let mut seeds = Vec::new();
        for (x, conn, w) in self.goal_exits(net) {
            let r = self.goal_road(conn);
            if keep(r)
                && let Some(j) = self.goals[r]
            {
                seeds.push((x, w + factor * dist(j.p, g), r));
            }
        }
        seeds
    }

    /// Number of connector nodes.
    pub(crate) fn count(&self) -> u32 {
        2 * self.roads
    }

    /// The position of connector `v` (`first <= v < first + count`).
    pub(crate) fn pos(&self, v: u32) -> Option<Coord<f64>> {
        let i = v.checked_sub(self.first)?;
        if i < self.roads {
            self.starts[i as usize].map(|j| j.p)
        } else if i < 2 * self.roads {
            self.goals[(i - self.roads) as usize].map(|j| j.p)
        } else {
            None
        }
    }

    /// The road of goal connector `v`.
    pub(crate) fn goal_road(&self, v: u32) -> usize {
        (v - self.first - self.roads) as usize
    }

    /// Whether `v` is a goal connector.
    pub(crate) fn is_goal_connector(&self, v: u32) -> bool {
        v >= self.first + self.roads && v < self.first + 2 * self.roads
    }

    /// Off-road edges from the start node `s_node` to every start connector.
    pub(crate) fn start_edges(&self, s_node: u32, s: Coord<f64>, factor: f64, out: &mut Vec<ViewEdge>) {
        for (i, j) in self.starts.iter().enumerate() {
            if let Some(j) = j {
                out.push(ViewEdge { source: s_node, target: self.first + i as u32, weight: factor * dist(s, j.p) });
            }
        }
    }

    /// The ways along one stretch from the start's join on road `r` straight to a goal's join
    /// on the same stretch (of `r`, or of a road that shares it), where some road along it may
    /// be driven that way: (the goal join's road, the way's length).
    pub(crate) fn along_stretch<'a>(
        &'a self,
        net: &'a RoadNetwork,
        r: usize,
    ) -> impl Iterator<Item = (usize, f64)> + 'a {
        let j = self.starts[r];
        j.into_iter().flat_map(move |j| {
            on_stretch(net, r, j.k).filter_map(move |r2| Some((r2, along(net, (r, j), (r2, self.goals[r2]?))?)))
        })
    }

    /// Every way onto a goal connector from the road network: (road node, goal connector, cost
    /// along the road), the copies of a node made for turn restrictions included where they may
    /// head along the join's stretch.
    pub(crate) fn goal_exits<'a>(&'a self, net: &'a RoadNetwork) -> impl Iterator<Item = (u32, u32, f64)> + 'a {
        self.to_goal.iter().flat_map(move |(&a, list)| {
            list.iter().flat_map(move |&(c, w, towards)| {
                std::iter::once(a)
                    .chain(net.copies(a).iter().copied().filter(move |&x| may_head(net, x, towards)))
                    .map(move |x| (x, c, w))
            })
        })
    }

    /// Road edges out of road node `v` onto goal connectors (from a copy made for turn
    /// restrictions: those of its original along the stretches it may head along).
    pub(crate) fn onto_goal(&self, net: &RoadNetwork, v: u32, out: &mut Vec<ViewEdge>) {
        if let Some(list) = self.to_goal.get(&net.original(v)) {
            out.extend(list.iter().filter(|&&(_, _, towards)| may_head(net, v, towards)).map(|&(t, w, _)| ViewEdge {
                source: v,
                target: t,
                weight: w,
            }));
        }
    }

    /// The edges out of connector `v`: on-road from a start connector (and straight to the goal
    /// connector on the same stretch), off-road from a goal connector to the goal node.
    pub(crate) fn connector_edges(
        &self,
        net: &RoadNetwork,
        v: u32,
        goal: (u32, Coord<f64>),
        factor: f64,
        out: &mut Vec<ViewEdge>,
    ) {
        let i = v - self.first;
        if i < self.roads {
            let road = i as usize;
            let Some(j) = self.starts[road] else { return };
            let (a, b) = net.stretch(road, j.k);
            let (na, nb) = (net.nodes()[a as usize], net.nodes()[b as usize]);
            if net.roads_sharing(a, b).is_empty() {
                // Along the road onto its nodes (where turns are restricted, the copy for
                // arrivals along this road); back to the stretch's first node along a two-way
                // road, or where the join is that node itself.
                out.push(ViewEdge { source: v, target: net.arrival(road, b), weight: dist(j.p, nb) });
                if !net.is_oneway(road) || j.p == na {
                    out.push(ViewEdge { source: v, target: net.arrival(road, a), weight: dist(j.p, na) });
                }
            } else {
                // Roads share the stretch: onto its nodes either way some of them may be driven
                // (the join's road forwards always; where turns are restricted, the copy for
                // arrivals along that road), and onto the node the join is.
                for (from, to, at) in [(a, b, nb), (b, a, na)] {
                    let (w, before) = (dist(j.p, at), out.len());
                    out.extend(net.along_to(from, to).map(|t| ViewEdge { source: v, target: t, weight: w }));
                    let arrival = net.arrival(road, to);
                    if j.p == at && !out[before..].iter().any(|e| e.target == arrival) {
                        out.push(ViewEdge { source: v, target: arrival, weight: 0.0 });
                    }
                }
            }
            for (r2, w) in self.along_stretch(net, road) {
                out.push(ViewEdge { source: v, target: self.first + self.roads + r2 as u32, weight: w });
            }
        } else if let Some(j) = self.goals[(i - self.roads) as usize] {
            out.push(ViewEdge { source: v, target: goal.0, weight: factor * dist(j.p, goal.1) });
        }
    }
}

struct RoadsQuery<'a> {
    p: &'a RoadsPlanner,
    s: Coord<f64>,
    g: Coord<f64>,
    cs: Cone,
    cg: Cone,
    joins: Joins,
}

impl RoadsQuery<'_> {
    fn n(&self) -> u32 {
        self.p.net.node_count() as u32
    }
    fn pos(&self, v: u32) -> Coord<f64> {
        let n = self.n();
        if v < n {
            self.p.net.nodes()[v as usize]
        } else if v == n {
            self.s
        } else if v == n + 1 {
            self.g
        } else {
            self.joins.pos(v).unwrap_or(self.s)
        }
    }
    fn off_road(&self, e: &ViewEdge) -> bool {
        let n = self.n();
        e.source == n || e.target == n + 1
    }
}

impl EdgeSource for RoadsQuery<'_> {
    type Edge = ViewEdge;

    fn node_bound(&self) -> usize {
        self.p.net.node_count() + 2 + 2 * self.p.net.road_count()
    }

    fn edges_from(&self, v: u32, out: &mut Vec<ViewEdge>) {
        let n = self.n();
        let net = &self.p.net;
        if v < n {
            out.extend(net.out_edges(v as usize).map(|(t, w)| ViewEdge { source: v, target: t, weight: w }));
            self.joins.onto_goal(net, v, out);
        } else if v == n {
            self.joins.start_edges(v, self.s, self.p.factor, out);
        } else if v > n + 1 {
            self.joins.connector_edges(net, v, (n + 1, self.g), self.p.factor, out);
        }
    }
}

struct RoadsFilter<'a, 'b> {
    q: &'a RoadsQuery<'b>,
}

impl<'a, 'b> EdgeFilter<QueryView<'a, RoadsQuery<'b>>> for RoadsFilter<'a, 'b> {
    fn is_lazy(&mut self, e: &ViewEdge) -> bool {
        self.q.off_road(e)
    }

    fn verify(&mut self, e: &ViewEdge) -> bool {
        let q = self.q;
        let (a, b) = (q.pos(e.source), q.pos(e.target));
        if e.source == q.n() { q.p.leg_from_clear(a, &q.cs, b) } else { q.p.leg_to_clear(a, b, &q.cg) }
    }
}

/// No node (the goal node is not needed to list a start connector's ways on).
const NONE: u32 = u32::MAX;

/// How many of the nearest roads the first search joins.
const NEAR_ROADS: usize = 8;

/// The roads of both lists with their joins (a road has the same join in both), by index.
fn union(a: &[(usize, Join)], b: &[(usize, Join)]) -> Vec<(usize, Join)> {
    let mut u: Vec<(usize, Join)> = a.iter().chain(b).copied().collect();
    u.sort_by_key(|x| x.0);
    u.dedup_by_key(|x| x.0);
    u
}

impl RoadsPlanner {
    /// The `k` roads nearest to `p` (by their closest point) with their joins, by index.
    fn roads_near(&self, p: Coord<f64>, k: usize) -> Vec<(usize, Join)> {
        self.index.nearest_roads(p, k).into_iter().filter_map(|r| Some((r, Join::closest(&self.net, r, p)?))).collect()
    }

    /// The roads whose join to `p` could be on a route from `p` to `q` (or back) cheaper than
    /// `best`: a route through the join `j` of road `r` costs at least `factor |p j|` off road
    /// plus the cheapest cost per unit (`m = min(factor, 1)`) times `|j q|`. As `|j q|` is at
    /// least `|p q| - |p j|`, no road farther from `p` than `best / factor` or than
    /// `(best - m |p q|) / (factor - m)` can pass, so only the roads whose boxes come within
    /// that radius are looked at. With their joins, sorted by index.
    fn roads_that_may_help(&self, p: Coord<f64>, q: Coord<f64>, best: f64) -> Vec<(usize, Join)> {
        if !best.is_finite() {
            return (0..self.net.road_count()).filter_map(|r| Some((r, Join::closest(&self.net, r, p)?))).collect();
        }
        let (f, m) = (self.factor, self.factor.min(1.0));
        let pad = 1.0 + 1e-9;
        let may_help = |j: &Join| f * dist(p, j.p) + m * dist(j.p, q) < best * pad + 1e-9;
        let mut radius = best / f;
        if f > m {
            radius = radius.min((best - m * dist(p, q)).max(0.0) / (f - m));
        }
        // Generous: the radius only narrows the roads looked at (by their boxes); the test
        // below is exact.
        let radius = radius * (1.0 + 1e-6) + 1e-6;
        self.index
            .roads_within(p, radius)
            .into_iter()
            .filter_map(|r| Some((r, Join::closest(&self.net, r, p).filter(may_help)?)))
            .collect()
    }

    /// One search with the start joined to the roads `starts` and the goal to `goals`.
    #[allow(clippy::too_many_arguments)]
    fn plan_joined(
        &self,
        s: Coord<f64>,
        g: Coord<f64>,
        cs: Cone,
        cg: Cone,
        starts: &[(usize, Join)],
        goals: &[(usize, Join)],
        bound: f64,
        t0: Instant,
    ) -> PlanResult {
        let net = &self.net;
        let n = net.node_count() as u32;
        let joins = Joins::of(net, n + 2, starts, goals);
        if let Some(ch) = &self.ch {
            let (starts, goals): (Vec<usize>, Vec<usize>) =
                (starts.iter().map(|x| x.0).collect(), goals.iter().map(|x| x.0).collect());
            return self.plan_on_hierarchy(ch, s, g, &cs, &cg, &joins, (&starts, &goals), bound, t0);
        }
        let q = RoadsQuery { p: self, s, g, cs, cg, joins };
        let mut filter = RoadsFilter { q: &q };
        let kind = |a: u32, b: u32| if a == n || b == n + 1 { LegKind::OffRoad } else { LegKind::Road };
        let pos = |v: u32| q.pos(v);
        // ALT: the cost from each landmark to the goal, through the goal connectors.
        let f = self.factor;
        let lm = &self.landmarks;
        let target: Vec<f64> = (0..lm.count())
            .map(|l| {
                q.joins
                    .goal_exits(net)
                    .map(|(a, c, w)| lm.from(l, a as usize) + w + f * dist(q.pos(c), g))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let per_unit = f.min(1.0);
        // Road nodes: the larger of the Euclidean and the landmark bounds; a goal connector's
        // only way on is its off-road leg, so its exact cost keeps the heuristic consistent.
        let heuristic = |v: u32| {
            let p = q.pos(v);
            if v < n {
                (per_unit * dist(p, g)).max(lm.lower_bound(v as usize, &target))
            } else if q.joins.is_goal_connector(v) {
                f * dist(p, g)
            } else {
                per_unit * dist(p, g)
            }
        };
        let search = Search { start: n, goal: n + 1, heuristic, pos: &pos, kind };
        search.run(&q, &mut filter, t0)
    }
}

impl RoadsPlanner {
    /// The cone of a join point: open when the triangulation shows it inside a free face.
    pub(crate) fn join_cone(&self, x: Coord<f64>) -> Cone {
        let fs = &self.cspace.free;
        self.mesh.as_ref().map_or_else(|| fs.cone_at(x), |m| m.cone_at(fs, x))
    }

    /// Whether the off-road leg from `s` (of cone `cs`) to the join point `j` is clear: the
    /// straight walk through the triangulation where it decides, else the exact test.
    pub(crate) fn leg_from_clear(&self, s: Coord<f64>, cs: &Cone, j: Coord<f64>) -> bool {
        self.leg_from_clear_at(self.mesh.as_ref().map(|m| m.spot(s)).as_ref(), s, cs, j)
    }

    /// [`RoadsPlanner::leg_from_clear`] with `s` located in the mesh already (`at`: the
    /// walk starts there instead of locating `s` again; a matrix row checks many legs from
    /// one source).
    pub(crate) fn leg_from_clear_at(
        &self,
        at: Option<&viaplan_mesh::Spot>,
        s: Coord<f64>,
        cs: &Cone,
        j: Coord<f64>,
    ) -> bool {
        self.leg_walked_from(at, j, |cj| self.cspace.free.segment_free(s, cs, j, cj))
    }

    /// [`RoadsPlanner::leg_to_clear`] with `g` located in the mesh already (`at`): the walk
    /// runs from `g` back to the join, located once for all of a target's legs (the walk
    /// decides a segment whichever end it starts from, else the exact test does).
    pub(crate) fn leg_to_clear_at(
        &self,
        j: Coord<f64>,
        at: Option<&viaplan_mesh::Spot>,
        g: Coord<f64>,
        cg: &Cone,
    ) -> bool {
        self.leg_walked_from(at, j, |cj| self.cspace.free.segment_free(j, cj, g, cg))
    }

    /// Whether the off-road leg between a point located at `at` and the join point `j` is
    /// clear: the walk from the point through the triangulation where it decides, else `exact`
    /// given the join's cone (when the join is free).
    fn leg_walked_from(
        &self,
        at: Option<&viaplan_mesh::Spot>,
        j: Coord<f64>,
        exact: impl FnOnce(&Cone) -> bool,
    ) -> bool {
        let fs = &self.cspace.free;
        if let Some(clear) = self.mesh.as_ref().zip(at).and_then(|(m, at)| m.walk_segment_through(fs, at, j)) {
            return clear;
        }
        let cj = self.join_cone(j);
        cj.is_free() && exact(&cj)
    }

    /// Whether the off-road leg from the join point `j` to `g` (of cone `cg`) is clear.
    pub(crate) fn leg_to_clear(&self, j: Coord<f64>, g: Coord<f64>, cg: &Cone) -> bool {
        if let Some(clear) = self.mesh.as_ref().and_then(|m| m.walk_segment_through(&self.cspace.free, &m.spot(j), g)) {
            return clear;
        }
        let cj = self.join_cone(j);
        cj.is_free() && self.cspace.free.segment_free(j, &cj, g, cg)
    }

    /// One query on the contraction hierarchy: the start's joins seed the upward search
    /// forward (their off-road cost plus the way along the stretch to its nodes), the goal's
    /// joins seed it backward, and a join on the same stretch as the start's is tried
    /// directly. Before the searches, the seeds are thinned, exactly: with a `bound` (the cost
    /// of a route already found), one-to-all sweeps of the hierarchy give every node's cost
    /// from all start seeds and to all goal seeds, and a seed that cannot be on a route within
    /// the bound is dropped; then a seed another clear seed matches over the network is dropped
    /// too ([`undominated`]), which checks the off-road legs of the seeds kept and of no other.
    /// A join tried along one stretch is checked when it is the best, and the query repeated if
    /// its leg is blocked.
    #[allow(clippy::too_many_arguments)]
    fn plan_on_hierarchy(
        &self,
        ch: &ContractionHierarchy,
        s: Coord<f64>,
        g: Coord<f64>,
        cs: &Cone,
        cg: &Cone,
        joins: &Joins,
        (starts, goals): (&[usize], &[usize]),
        bound: f64,
        t0: Instant,
    ) -> PlanResult {
        let (net, f) = (&self.net, self.factor);
        let node = |v: u32| net.nodes()[v as usize];
        let mut start_ok: Vec<Option<bool>> = vec![None; net.road_count()];
        let mut goal_ok: Vec<Option<bool>> = vec![None; net.road_count()];
        let mut settled = 0usize;
        let (mut fwd, mut bwd): (Option<viaplan_search::UpwardSearch>, Option<viaplan_search::UpwardSearch>) =
            (None, None);
        // Seeds, with the connector (road) each came from; rebuilt for a side only when one of
        // its legs was found blocked.
        let mut sources: Vec<Seed> = Vec::new();
        let mut targets: Vec<Seed> = Vec::new();
        // A seed whose cost plus the least the rest could cost exceeds `bound` cannot help.
        let m = f.min(1.0);
        let limit = bound * (1.0 + 1e-9) + 1e-9;
        loop {
            if fwd.is_none() || bwd.is_none() {
                // The start connectors' ways onto the network, after their off-road legs, and
                // the ways off the network onto the goal connectors, then their off-road legs.
                let mut from =
                    joins.start_seeds(net, s, f, starts.iter().copied().filter(|&r| start_ok[r] != Some(false)));
                from.retain(|x| x.1 + m * dist(node(x.0), g) <= limit);
                let mut to = joins.goal_seeds(net, g, f, |r| goal_ok[r] != Some(false));
                to.retain(|x| x.1 + m * dist(s, node(x.0)) <= limit);
                // With a bound, the exact costs over the network to every node from all the
                // start's seeds and to all the goal's (legs not checked: lower bounds) rule out
                // every seed that cannot be on a route within it.
                if let Some(sweep) = self.sweep.as_ref().filter(|_| bound.is_finite()) {
                    let to_goal = sweep.costs_to(ch, &costs_of(&to));
                    from.retain(|x| x.1 + to_goal[x.0 as usize] <= limit);
                    let from_start = sweep.costs_from(ch, &costs_of(&from));
                    to.retain(|x| from_start[x.0 as usize] + x.1 <= limit);
                }
                if fwd.is_none() {
                    let clear = |r: usize| {
                        *start_ok[r]
                            .get_or_insert_with(|| joins.starts[r].is_some_and(|j| self.leg_from_clear(s, cs, j.p)))
                    };
                    sources = undominated(net, &self.reversed, &from, false, clear);
                }
                if bwd.is_none() {
                    let clear = |r: usize| {
                        *goal_ok[r].get_or_insert_with(|| joins.goals[r].is_some_and(|j| self.leg_to_clear(j.p, g, cg)))
                    };
                    targets = undominated(net, &self.reversed, &to, true, clear);
                }
            }
            // Along one stretch from the start's join to the goal's.
            let mut best: Option<(f64, Vec<u32>, usize, usize)> = None;
            for &r in starts.iter().filter(|&&r| start_ok[r] != Some(false)) {
                let Some(j) = joins.starts[r] else { continue };
                for (r2, w) in joins.along_stretch(net, r).filter(|x| goal_ok[x.0] != Some(false)) {
                    let Some(gj) = joins.goals[r2] else { continue };
                    let c = f * dist(s, j.p) + w + f * dist(gj.p, g);
                    if best.as_ref().is_none_or(|b| c < b.0) {
                        best = Some((c, Vec::new(), r, r2));
                    }
                }
            }
            // Only the side whose legs changed is searched again.
            let f_search = fwd.get_or_insert_with(|| {
                let x = ch.forward(&costs_of(&sources));
                settled += x.settled();
                x
            });
            let b_search = bwd.get_or_insert_with(|| {
                let x = ch.backward(&costs_of(&targets));
                settled += x.settled();
                x
            });
            let found = ch.meet(f_search, b_search);
            if let Some((c, path)) = found
                && best.as_ref().is_none_or(|b| c < b.0)
            {
                // The connectors: the cheapest seed at each end of the path.
                let (first, last) = (path[0], path[path.len() - 1]);
                if let (Some(rs), Some(rg)) =
                    (cheapest_road_at(sources.iter().copied(), first), cheapest_road_at(targets.iter().copied(), last))
                {
                    best = Some((c, path, rs, rg));
                }
            }
            let Some((cost, path, rs, rg)) = best else {
                return PlanResult::failed(Status::NoPath, settled, t0.elapsed().as_secs_f64());
            };
            let (js, jg) = (joins.starts[rs].map(|j| j.p), joins.goals[rg].map(|j| j.p));
            let (Some(js), Some(jg)) = (js, jg) else {
                return PlanResult::failed(Status::NoPath, settled, t0.elapsed().as_secs_f64());
            };
            if start_ok[rs].is_none() {
                start_ok[rs] = Some(self.leg_from_clear(s, cs, js));
            }
            if goal_ok[rg].is_none() {
                goal_ok[rg] = Some(self.leg_to_clear(jg, g, cg));
            }
            if start_ok[rs] != Some(true) || goal_ok[rg] != Some(true) {
                // Walled in: check the cheapest legs of that end up to the one that failed now,
                // not one query each.
                let check_next = |ok: &mut Vec<Option<bool>>, list: &[usize], start: bool, failed: usize| {
                    let mut open: Vec<(f64, usize)> = list
                        .iter()
                        .filter(|&&r| ok[r].is_none())
                        .filter_map(|&r| {
                            let j = if start { joins.starts[r] } else { joins.goals[r] }?;
                            Some((dist(if start { s } else { g }, j.p), r))
                        })
                        .collect();
                    open.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                    let reach = (if start { joins.starts[failed] } else { joins.goals[failed] })
                        .map_or(0.0, |j| dist(if start { s } else { g }, j.p));
                    let upto = open.iter().take_while(|x| x.0 <= reach).count().clamp(16, 256);
                    for &(_, r) in open.iter().take(upto) {
                        let j = if start { joins.starts[r] } else { joins.goals[r] }.map(|j| j.p);
                        let Some(j) = j else { continue };
                        ok[r] = Some(if start { self.leg_from_clear(s, cs, j) } else { self.leg_to_clear(j, g, cg) });
                    }
                };
                if start_ok[rs] != Some(true) {
                    check_next(&mut start_ok, starts, true, rs);
                    fwd = None;
                }
                if goal_ok[rg] != Some(true) {
                    check_next(&mut goal_ok, goals, false, rg);
                    bwd = None;
                }
                continue;
            }
            let mut pts = vec![s, js];
            pts.extend(path.iter().map(|&v| node(v)));
            pts.extend([jg, g]);
            let (via, legs) = joined_legs(&pts);
            return PlanResult::found(via, cost, legs, settled, t0.elapsed().as_secs_f64());
        }
    }
}

impl Planner for RoadsPlanner {
    fn name(&self) -> &'static str {
        "roads"
    }

    fn plan(&self, query: &Query) -> PlanResult {
        let t0 = Instant::now();
        let (s, g) = (query.start, query.goal);
        let fs = &self.cspace.free;
        let (cs, cg) = match free_ends(fs, self.mesh.as_ref(), s, g) {
            Ok(cones) => cones,
            Err(status) => return PlanResult::failed(status, 0, t0.elapsed().as_secs_f64()),
        };
        // Between two road nodes with their joins prepared: one hierarchy search.
        if let Some(result) = self.plan_between_nodes(s, g, &cg, t0) {
            return result;
        }
        // Bounded joins: a route that joins road r costs at least the factor times the distance
        // to r. Plan with the roads nearest the start and the goal first; every road whose join
        // could undercut that cost is then known (nearest first through the R-tree), and the
        // search is repeated with them only if there are any new ones. Exact: any other join
        // costs at least the cost already found.
        let (mut js, mut jg) = (self.roads_near(s, NEAR_ROADS), self.roads_near(g, NEAR_ROADS));
        let mut result = self.plan_joined(s, g, cs.clone(), cg.clone(), &js, &jg, f64::INFINITY, t0);
        let best = result.cost.unwrap_or(f64::INFINITY);
        let (ws, wg) = (self.roads_that_may_help(s, g, best), self.roads_that_may_help(g, s, best));
        let new = |have: &[(usize, Join)], may: &[(usize, Join)]| {
            may.iter().any(|x| have.binary_search_by_key(&x.0, |y| y.0).is_err())
        };
        if new(&js, &ws) || new(&jg, &wg) {
            js = union(&js, &ws);
            jg = union(&jg, &wg);
            let expanded = result.expanded;
            result = self.plan_joined(s, g, cs, cg, &js, &jg, best, t0);
            result.expanded += expanded;
        }
        result
    }

    fn matrix_targets(&self, targets: &[Coord<f64>]) -> MatrixTargets {
        let roads = std::sync::Arc::new(self.road_targets(targets));
        MatrixTargets { points: targets.to_vec(), roads, ..Default::default() }
    }

    /// One search over the network from the source serves every target (see
    /// [`Planner::matrix_row`]); the same costs as planning each pair.
    fn matrix_row(&self, source: Coord<f64>, targets: &MatrixTargets) -> Vec<Option<(f64, f64)>> {
        if targets.roads.len() != targets.points.len() {
            return crate::planner::plan_pairs(self, source, &targets.points);
        }
        self.road_matrix_row(source, &targets.roads)
    }

    fn scene(&self) -> Scene<'_> {
        Scene {
            grown: &self.cspace.grown,
            boundary: self.cspace.boundary.as_deref(),
            nodes: self.net.nodes(),
            graph: None,
            prepare_seconds: self.prepare_seconds,
            scaling_width: self.cspace.scaling_width,
        }
    }
}

/// The legs of a route that leaves the start off road, runs along roads and reaches the goal
/// off road (`pts`: start, join, road nodes, join, goal).
pub(crate) fn joined_legs(pts: &[Coord<f64>]) -> (Vec<Coord<f64>>, Vec<Leg>) {
    let mut kinds = vec![LegKind::OffRoad];
    kinds.extend(std::iter::repeat_n(LegKind::Road, pts.len() - 3));
    kinds.push(LegKind::OffRoad);
    legs_of(pts, &kinds)
}

/// Drops repeated points and groups the path's edges into legs of one kind.
pub(crate) fn legs_of(pts: &[Coord<f64>], kinds: &[LegKind]) -> (Vec<Coord<f64>>, Vec<Leg>) {
    let mut via = vec![pts[0]];
    let mut legs: Vec<Leg> = Vec::new();
    for (i, &kind) in kinds.iter().enumerate() {
        let (a, b) = (pts[i], pts[i + 1]);
        if a == b {
            continue;
        }
        via.push(b);
        match legs.last_mut() {
            Some(l) if l.kind == kind => {
                l.length += dist(a, b);
                l.via_points.push(b);
            }
            _ => legs.push(Leg { kind, length: dist(a, b), via_points: vec![a, b] }),
        }
    }
    if via.len() == 1 {
        via.push(pts[pts.len() - 1]);
    }
    (via, legs)
}
