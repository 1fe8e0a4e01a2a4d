//! Curvature-feasible, footprint-checked driving along a via-point path: Dubins or Reeds-Shepp
//! manoeuvres between poses sampled along the path, chosen by the shared A*.

use crate::view::{EdgeSource, QueryView};
use crate::{Gear, Segment};
use geo::Coord;
use petgraph::visit::EdgeRef;
use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};
use viaplan_geom::{FootprintChecker, Maneuver, Piece, Pose, Steer, dubins, dubins_reverse, reeds_shepp};
use viaplan_graph::dist;
use viaplan_search::{EdgeFilter, astar_filtered};

/// Which gears a plan may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Gears {
    /// Forward only (Dubins).
    Forward,
    /// Reverse only.
    Reverse,
    /// Both, changing gear where it pays (Reeds-Shepp).
    Mixed,
}

/// How the drive search is set up.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DriveSetup {
    /// The turning radius.
    pub radius: f64,
    /// Allowed gears.
    pub gears: Gears,
    /// Extra cost of every change of gear (map units).
    pub cusp_cost: f64,
    /// Reverse driving costs its length times this (at least 1).
    pub reverse_factor: f64,
}

impl DriveSetup {
    /// What driving `m` costs: its length, reverse pieces weighted, plus its cusps.
    fn cost(&self, m: &Maneuver) -> f64 {
        let driven: f64 =
            m.pieces().iter().map(|p| if p.is_reverse() { self.reverse_factor * -p.length } else { p.length }).sum();
        driven + self.cusp_cost * m.cusps() as f64
    }
}

/// No drive: where the search got stuck.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stuck {
    /// The first guide point past the farthest pose reached.
    pub at: Coord<f64>,
    /// Nodes expanded.
    pub expanded: usize,
}

/// A drive found: the manoeuvres from pose to pose, their total cost and the search's effort.
#[derive(Debug, Clone)]
pub(crate) struct Drive {
    /// Each manoeuvre with the pose it starts from.
    pub legs: Vec<(Pose, Maneuver)>,
    /// Length (reverse weighted) plus cusp costs.
    pub cost: f64,
    /// Nodes expanded.
    pub expanded: usize,
}

struct Node {
    pose: Pose,
    /// Distance along the via-point path.
    s: f64,
}

/// Guide poses along `via`: on every leg every `spacing` (the turning radius), at every inner
/// corner facing the leg before, the bisector and the leg after, and pushed out of the corner.
/// Headings are the direction of travel, turned by pi for reverse. Mixed plans face along the
/// guide too (a manoeuvre may still drive a stretch backwards, and the poses out of the start
/// and into the goal come in both gears): facing both ways doubled the search for the same
/// plans on the parking fixture.
fn guide_poses(via: &[Coord<f64>], spacing: f64, gears: Gears) -> Vec<Node> {
    let mut out = Vec::new();
    let mut s0 = 0.0;
    let face = |motion: f64| if gears == Gears::Reverse { motion + PI } else { motion };
    let angle = |a: Coord<f64>, b: Coord<f64>| (b.y - a.y).atan2(b.x - a.x);
    for k in 0..via.len().saturating_sub(1) {
        let (a, b) = (via[k], via[k + 1]);
        let len = dist(a, b);
        let th = angle(a, b);
        if k > 0 {
            let before = angle(via[k - 1], a);
            let half = 0.5 * (th - before + PI).rem_euclid(TAU) - 0.5 * PI;
            for m in [before, before + half, th] {
                out.push(Node { pose: Pose::new(a.x, a.y, face(m)), s: s0 });
            }
            // A turning circle tangent to both legs cuts the corner by `dev` towards the obstacle
            // inside the turn: poses pushed out along the bisector let the drive swing wide.
            let dev = (spacing * (1.0 / half.cos().abs().max(1e-3) - 1.0)).min(2.0 * spacing);
            if dev > 1e-3 * spacing {
                let m = before + half;
                let out_dir = if half > 0.0 { (m.sin(), -m.cos()) } else { (-m.sin(), m.cos()) };
                for d in [0.5 * dev, dev, 2.0 * dev] {
                    let p = Pose::new(a.x + d * out_dir.0, a.y + d * out_dir.1, face(m));
                    out.push(Node { pose: p, s: s0 });
                }
            }
        }
        let steps = (len / spacing).floor() as usize;
        for i in 1..=steps {
            let t = i as f64 * spacing;
            if t > len - 0.25 * spacing {
                break;
            }
            let p = Coord { x: a.x + (b.x - a.x) * t / len, y: a.y + (b.y - a.y) * t / len };
            out.push(Node { pose: Pose::new(p.x, p.y, face(th)), s: s0 + t });
        }
        s0 += len;
    }
    out
}

/// Poses on the straight lines out of the start and into the goal along their headings (the
/// paper's garages as poses): up to 4 turning radii, every half radius, in each gear allowed.
fn straight_poses(start: Pose, goal: Pose, r: f64, gears: Gears, total: f64) -> Vec<Node> {
    let signs: &[f64] = match gears {
        Gears::Forward => &[1.0],
        Gears::Reverse => &[-1.0],
        Gears::Mixed => &[1.0, -1.0],
    };
    let mut out = Vec::new();
    for k in 1..=8 {
        let d = 0.5 * r * k as f64;
        for &g in signs {
            let (u, v) = (start.dir(), goal.dir());
            out.push(Node { pose: Pose::new(start.x + g * d * u.x, start.y + g * d * u.y, start.heading), s: d });
            let s = (total - d).max(0.0);
            out.push(Node { pose: Pose::new(goal.x - g * d * v.x, goal.y - g * d * v.y, goal.heading), s });
        }
    }
    out
}

/// The candidate manoeuvres between two poses under `gears`, cheapest first, with their costs.
fn candidates(a: Pose, b: Pose, setup: &DriveSetup) -> Vec<(f64, Maneuver)> {
    let r = setup.radius;
    let all = match setup.gears {
        Gears::Forward => dubins(a, b, r),
        Gears::Reverse => dubins_reverse(a, b, r),
        Gears::Mixed => reeds_shepp(a, b, r),
    };
    let mut out: Vec<(f64, Maneuver)> = all.into_iter().map(|m| (setup.cost(&m), m)).collect();
    out.sort_by(|x, y| x.0.total_cmp(&y.0));
    // The same curve found by two formulas (not two curves of equal length: mirror images are
    // exactly the alternatives a blocked side needs).
    let same = |a: &Maneuver, b: &Maneuver| {
        a.pieces().len() == b.pieces().len()
            && a.pieces()
                .iter()
                .zip(b.pieces())
                .all(|(p, q)| p.steer == q.steer && (p.length - q.length).abs() <= 1e-9 * r)
    };
    out.dedup_by(|x, y| same(&x.1, &y.1));
    out.truncate(CANDIDATES);
    out
}

/// The candidates from one pose to another: `(from, to, [(cost, manoeuvre)])`.
type PairOptions = (usize, usize, Vec<(f64, Maneuver)>);

/// How many of the cheapest candidates between two poses the search may try.
const CANDIDATES: usize = 8;

/// How far along the via-point path one manoeuvre may reach, in turning radii.
const REACH: f64 = 6.0;

/// A search state: a pose and the gear it was reached in (`None` at the start, and for plans of
/// one gear, where it never changes).
#[derive(Clone, Copy)]
struct State {
    pose: usize,
    reversing: Option<bool>,
}

/// The extra cost of starting `m` after arriving in gear `reversing`.
fn junction(reversing: Option<bool>, m: &Maneuver, cusp_cost: f64) -> f64 {
    match (reversing, m.pieces().first()) {
        (Some(g), Some(p)) if g != p.is_reverse() => cusp_cost,
        _ => 0.0,
    }
}

fn last_gear(m: &Maneuver) -> Option<bool> {
    m.pieces().last().map(|p| p.is_reverse())
}

/// The drive search's graph, generated as the search goes: the candidates between two poses
/// are computed the first time a state of the first pose is expanded, then kept.
struct DriveGraph<'a> {
    poses: &'a [Node],
    states: &'a [State],
    by_pose: &'a [Vec<usize>],
    reach: &'a [Vec<usize>],
    setup: &'a DriveSetup,
    /// Candidates per pose pair, and where each pair's list is.
    options: RefCell<Vec<PairOptions>>,
    slot: RefCell<HashMap<(usize, usize), usize>>,
    /// How far along the guide the expanded states reach.
    farthest: Cell<f64>,
}

/// An edge of the drive graph: one candidate manoeuvre between two states.
#[derive(Debug, Clone, Copy)]
struct DriveEdge {
    source: u32,
    target: u32,
    cost: f64,
    pair: u32,
    k: u32,
}

impl EdgeRef for DriveEdge {
    type NodeId = u32;
    type EdgeId = (u32, u32, u32);
    type Weight = f64;
    fn source(&self) -> u32 {
        self.source
    }
    fn target(&self) -> u32 {
        self.target
    }
    fn weight(&self) -> &f64 {
        &self.cost
    }
    fn id(&self) -> (u32, u32, u32) {
        (self.source, self.target, self.pair * CANDIDATES as u32 + self.k)
    }
}

impl EdgeSource for DriveGraph<'_> {
    type Edge = DriveEdge;

    fn node_bound(&self) -> usize {
        self.states.len()
    }

    fn edges_from(&self, a: u32, out: &mut Vec<DriveEdge>) {
        let u = a as usize;
        let i = self.states[u].pose;
        self.farthest.set(self.farthest.get().max(self.poses[i].s));
        self.fill(i);
        for &j in &self.reach[i] {
            let pair = self.slot.borrow()[&(i, j)];
            let options = self.options.borrow();
            for (k, (cost, m)) in options[pair].2.iter().enumerate() {
                for &v in &self.by_pose[j] {
                    if self.states[v].reversing.is_some() && self.states[v].reversing != last_gear(m) {
                        continue;
                    }
                    let extra = junction(self.states[u].reversing, m, self.setup.cusp_cost);
                    out.push(DriveEdge {
                        source: a,
                        target: v as u32,
                        cost: cost + extra,
                        pair: pair as u32,
                        k: k as u32,
                    });
                }
            }
        }
    }
}

impl DriveGraph<'_> {
    /// Computes the candidates from pose `i` to every pose in its reach that has none yet (in
    /// sequence: a parallel loop over a few dozen pairs costs more in wake-ups than it saves).
    fn fill(&self, i: usize) {
        let todo: Vec<usize> = {
            let slot = self.slot.borrow();
            self.reach[i].iter().copied().filter(|j| !slot.contains_key(&(i, *j))).collect()
        };
        let from = self.poses[i].pose;
        let new: Vec<PairOptions> =
            todo.iter().map(|&j| (i, j, candidates(from, self.poses[j].pose, self.setup))).collect();
        let (mut options, mut slot) = (self.options.borrow_mut(), self.slot.borrow_mut());
        for o in new {
            slot.insert((o.0, o.1), options.len());
            options.push(o);
        }
    }

    /// The candidate an edge stands for, with the pose it starts from.
    fn maneuver(&self, pair: usize, k: usize) -> (Pose, Maneuver) {
        let options = self.options.borrow();
        let (i, _, c) = &options[pair];
        (self.poses[*i].pose, c[k].1)
    }
}

/// Checks a lazy edge's manoeuvre against the footprint when the search pops it.
struct Sweep<'a, 'g> {
    graph: &'g DriveGraph<'a>,
    checker: &'a FootprintChecker,
    /// Verdicts so far, by `(pair, k)`: a candidate is swept once however many gear states use it.
    verdicts: HashMap<(u32, u32), bool>,
}

impl Sweep<'_, '_> {
    fn clear(&mut self, e: &DriveEdge) -> bool {
        let (graph, checker) = (self.graph, self.checker);
        *self.verdicts.entry((e.pair, e.k)).or_insert_with(|| {
            let (from, m) = graph.maneuver(e.pair as usize, e.k as usize);
            checker.maneuver_clear(from, &m)
        })
    }
}

impl<'g, 'a> EdgeFilter<QueryView<'g, DriveGraph<'a>>> for Sweep<'a, 'g> {
    fn is_lazy(&mut self, _: &DriveEdge) -> bool {
        true
    }
    fn verify(&mut self, e: &DriveEdge) -> bool {
        self.clear(e)
    }
}

/// The shortest distance from `p` to `goal` of one gear or of Reeds-Shepp, ignoring obstacles:
/// a consistent heuristic for the drive search (a quasi-metric, and a lower bound on every
/// chain of manoeuvres).
fn lower_bound(p: Pose, goal: Pose, setup: &DriveSetup) -> f64 {
    let r = setup.radius;
    let c = match setup.gears {
        Gears::Forward => dubins(p, goal, r),
        Gears::Reverse => dubins_reverse(p, goal, r),
        Gears::Mixed => reeds_shepp(p, goal, r),
    };
    c.first().map_or(0.0, Maneuver::length)
}

/// Searches for the cheapest chain of collision-free manoeuvres from `start` to `goal` through
/// poses sampled along `via` (start and goal included as its ends). Every manoeuvre is a lazy
/// edge, checked against the footprint only when the search would close its target through it;
/// with mixed gears the search state includes the gear, so that a change of gear between two
/// manoeuvres costs a cusp as one inside a manoeuvre does. The heuristic is the obstacle-free
/// Dubins or Reeds-Shepp distance to the goal.
pub(crate) fn drive(
    via: &[Coord<f64>],
    start: Pose,
    goal: Pose,
    setup: &DriveSetup,
    checker: &FootprintChecker,
) -> Result<Drive, Stuck> {
    let r = setup.radius;
    let total: f64 = via.windows(2).map(|w| dist(w[0], w[1])).sum();
    let mut poses = vec![Node { pose: start, s: 0.0 }];
    poses.extend(guide_poses(via, r, setup.gears));
    poses.extend(straight_poses(start, goal, r, setup.gears, total));
    poses.push(Node { pose: goal, s: total });
    let goal_pose = poses.len() - 1;
    let gear_states: &[Option<bool>] = if setup.gears == Gears::Mixed { &[Some(false), Some(true)] } else { &[None] };
    let mut states = vec![State { pose: 0, reversing: None }];
    for p in 1..goal_pose {
        states.extend(gear_states.iter().map(|&reversing| State { pose: p, reversing }));
    }
    states.push(State { pose: goal_pose, reversing: None });
    let goal_state = states.len() - 1;
    let mut by_pose: Vec<Vec<usize>> = vec![Vec::new(); poses.len()];
    for (k, st) in states.iter().enumerate() {
        by_pose[st.pose].push(k);
    }
    // Which poses one manoeuvre may reach from each: ahead along the guide, within reach.
    let reach: Vec<Vec<usize>> = (0..poses.len())
        .map(|i| {
            (1..poses.len())
                .filter(|&j| {
                    let ds = poses[j].s - poses[i].s;
                    i != goal_pose && (ds > 0.0 || (j == goal_pose && ds >= 0.0)) && ds <= REACH * r
                })
                .collect()
        })
        .collect();
    let h: Vec<f64> = poses.iter().map(|p| lower_bound(p.pose, goal, setup)).collect();
    let graph = DriveGraph {
        poses: &poses,
        states: &states,
        by_pose: &by_pose,
        reach: &reach,
        setup,
        options: RefCell::new(Vec::new()),
        slot: RefCell::new(HashMap::new()),
        farthest: Cell::new(0.0),
    };
    let mut filter = Sweep { graph: &graph, checker, verdicts: HashMap::new() };
    let out = astar_filtered(
        QueryView { source: &graph },
        0,
        |n| n as usize == goal_state,
        |e| e.cost,
        |n| h[states[n as usize].pose],
        &mut filter,
    );
    let Some((_, path)) = out.path else {
        // The first guide point beyond the farthest pose reached: the corner that could not be
        // driven round (or the goal).
        let reached = graph.farthest.get();
        let mut s0 = 0.0;
        let at = via
            .windows(2)
            .find_map(|w| {
                s0 += dist(w[0], w[1]);
                (s0 > reached + 1e-9 * (1.0 + s0)).then_some(w[1])
            })
            .unwrap_or(goal.xy());
        return Err(Stuck { at, expanded: out.expanded });
    };
    let mut legs: Vec<(Pose, Maneuver)> = Vec::with_capacity(path.len());
    for w in path.windows(2) {
        // The cheapest edge between the two states that verifies: the one the search took.
        let mut edges: Vec<DriveEdge> = Vec::new();
        graph.edges_from(w[0], &mut edges);
        edges.retain(|e| e.target == w[1]);
        edges.sort_by(|x, y| x.cost.total_cmp(&y.cost).then(x.k.cmp(&y.k)));
        let e = edges.into_iter().find(|e| filter.clear(e));
        let e = e.ok_or(Stuck { at: goal.xy(), expanded: out.expanded })?;
        legs.push(graph.maneuver(e.pair as usize, e.k as usize));
    }
    shortcut(&mut legs, goal, setup, checker);
    let cost = chain_cost(&legs, setup);
    Ok(Drive { legs, cost, expanded: out.expanded })
}

/// The cost of a chain: every manoeuvre's, plus a cusp for every change of gear between them.
fn chain_cost(legs: &[(Pose, Maneuver)], setup: &DriveSetup) -> f64 {
    let mut cost = 0.0;
    let mut gear = None;
    for (_, m) in legs {
        cost += setup.cost(m) + junction(gear, m, setup.cusp_cost);
        gear = last_gear(m).or(gear);
    }
    cost
}

/// Skips chosen poses where one clear manoeuvre to a later pose makes the whole drive cheaper
/// (the guide's poses only suggest where the curve may pass).
fn shortcut(legs: &mut Vec<(Pose, Maneuver)>, goal: Pose, setup: &DriveSetup, checker: &FootprintChecker) {
    let mut i = 0;
    while i + 1 < legs.len() {
        let before = chain_cost(legs, setup);
        let mut done = false;
        for j in (i + 2..=legs.len()).rev() {
            let to = if j == legs.len() { goal } else { legs[j].0 };
            for (_, m) in candidates(legs[i].0, to, setup) {
                let mut trial: Vec<(Pose, Maneuver)> = legs[..i].to_vec();
                trial.push((legs[i].0, m));
                trial.extend_from_slice(&legs[j..]);
                if chain_cost(&trial, setup) >= before - 1e-9 * (1.0 + before) {
                    continue;
                }
                if checker.maneuver_clear(legs[i].0, &trial[i].1) {
                    *legs = trial;
                    done = true;
                    break;
                }
            }
            if done {
                break;
            }
        }
        i += 1;
    }
}

/// The drive as line and arc segments (consecutive pieces that continue each other merged),
/// every manoeuvre ending exactly where the next starts and the last exactly at `goal`.
pub(crate) fn segments(legs: &[(Pose, Maneuver)], goal: Pose) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::new();
    for (n, (from, m)) in legs.iter().enumerate() {
        let target = legs.get(n + 1).map_or(goal, |l| l.0);
        let mut p = *from;
        for (k, piece) in m.pieces().iter().enumerate() {
            let mut q = piece.advance(p, m.radius(), piece.length);
            if k + 1 == m.pieces().len() {
                q = target;
            }
            let gear = if piece.is_reverse() { Gear::Reverse } else { Gear::Forward };
            let (a, b) = (p.xy(), q.xy());
            let seg = match piece.center(p, m.radius()) {
                None => Segment {
                    kind: "line",
                    gear,
                    start: a,
                    end: b,
                    length: piece.length.abs(),
                    center: None,
                    radius: None,
                    turn: None,
                },
                Some(c) => {
                    // The sense of motion round the centre: steering left forward, or right in
                    // reverse, goes counter-clockwise.
                    let ccw = (piece.steer == Steer::Left) != piece.is_reverse();
                    Segment {
                        kind: "arc",
                        gear,
                        start: a,
                        end: b,
                        length: piece.length.abs(),
                        center: Some(c),
                        radius: Some(m.radius()),
                        turn: Some(if ccw { "left" } else { "right" }),
                    }
                }
            };
            match out.last_mut() {
                Some(last) if continues(last, &seg) => {
                    last.end = seg.end;
                    last.length += seg.length;
                }
                _ => out.push(seg),
            }
            p = q;
        }
    }
    out
}

fn continues(a: &Segment, b: &Segment) -> bool {
    let same_centre = match (a.center, b.center) {
        (Some(p), Some(q)) => dist(p, q) <= 1e-9 * (1.0 + a.radius.unwrap_or(1.0)),
        (None, None) => {
            let (u, v) = (unit(sub(a.end, a.start)), unit(sub(b.end, b.start)));
            (u.x * v.y - u.y * v.x).abs() < 1e-12 && u.x * v.x + u.y * v.y > 0.0
        }
        _ => false,
    };
    a.kind == b.kind && a.gear == b.gear && a.turn == b.turn && same_centre
}

/// Where the gear changes.
pub(crate) fn cusps(segs: &[Segment]) -> Vec<Coord<f64>> {
    segs.windows(2).filter(|w| w[0].gear != w[1].gear).map(|w| w[0].end).collect()
}

fn sub(a: Coord<f64>, b: Coord<f64>) -> Coord<f64> {
    Coord { x: a.x - b.x, y: a.y - b.y }
}
fn unit(v: Coord<f64>) -> Coord<f64> {
    let n = v.x.hypot(v.y);
    Coord { x: v.x / n, y: v.y / n }
}

/// Poses `[x, y, heading_deg, gear]` every `step` along the drive, at every cusp and exactly at
/// `goal` at the end, advanced along the manoeuvres' own pieces. The heading is the vehicle's:
/// opposite to the motion in reverse.
pub(crate) fn poses(legs: &[(Pose, Maneuver)], goal: Pose, step: f64) -> Vec<(f64, f64, f64, Gear)> {
    let sample = |p: Pose, gear| (p.x, p.y, p.heading.to_degrees().rem_euclid(360.0), gear);
    let gear_of = |reverse: bool| if reverse { Gear::Reverse } else { Gear::Forward };
    let pieces: Vec<(Pose, Piece, f64)> = legs
        .iter()
        .flat_map(|(from, m)| {
            let r = m.radius();
            m.pieces().iter().scan(*from, move |p, piece| {
                let start = *p;
                *p = piece.advance(start, r, piece.length);
                Some((start, *piece, r))
            })
        })
        .collect();
    let mut out = Vec::new();
    let mut carry = 0.0;
    for (i, (from, piece, r)) in pieces.iter().enumerate() {
        let (len, sign, gear) = (piece.length.abs(), piece.length.signum(), gear_of(piece.is_reverse()));
        let mut t = carry;
        while t < len {
            out.push(sample(piece.advance(*from, *r, sign * t), gear));
            t += step;
        }
        carry = t - len;
        if pieces.get(i + 1).is_some_and(|n| n.1.is_reverse() != piece.is_reverse()) {
            out.push(sample(piece.advance(*from, *r, piece.length), gear));
            carry = 0.0;
        }
    }
    if let Some((_, piece, _)) = pieces.last() {
        out.push(sample(goal, gear_of(piece.is_reverse())));
    }
    out
}
