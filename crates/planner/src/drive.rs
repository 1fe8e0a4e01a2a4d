//! Curvature-feasible, footprint-checked driving along a via-point path: Dubins or Reeds-Shepp
//! manoeuvres between poses sampled along the path, chosen by the shared A*.

use crate::{Gear, Segment};
use geo::Coord;
use petgraph::graph::{DiGraph, NodeIndex};
use petgraph::visit::EdgeRef;
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};
use viaplan_geom::{FootprintChecker, Maneuver, Pose, Steer, dubins, dubins_reverse, reeds_shepp};
use viaplan_graph::dist;
use viaplan_search::{EdgeFilter, astar_filtered};

/// Which gears a plan may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Gears {
    /// Forward only (Dubins).
    Forward,
    /// Reverse only.
    Reverse,
    /// Both, changing gear where it pays (Reeds-Shepp and both Dubins families).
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
}

/// A drive found: the manoeuvres from pose to pose, their total cost and the search's effort.
#[derive(Debug, Clone)]
pub(crate) struct Drive {
    /// Each manoeuvre with the pose it starts from.
    pub legs: Vec<(Pose, Maneuver)>,
    /// Length plus cusp costs.
    pub cost: f64,
    /// Nodes expanded.
    pub expanded: usize,
}

struct Node {
    pose: Pose,
    /// Distance along the via-point path.
    s: f64,
}

/// Guide poses along `via`: on every leg every `spacing`, and at every inner corner facing the
/// leg before, the bisector and the leg after. Headings are the direction of travel, turned by
/// pi for reverse; both for mixed gears.
fn guide_poses(via: &[Coord<f64>], spacing: f64, gears: Gears) -> Vec<Node> {
    let mut out = Vec::new();
    let mut s0 = 0.0;
    let faces = |motion: f64| -> Vec<f64> {
        match gears {
            Gears::Forward => vec![motion],
            Gears::Reverse => vec![motion + PI],
            Gears::Mixed => vec![motion, motion + PI],
        }
    };
    let angle = |a: Coord<f64>, b: Coord<f64>| (b.y - a.y).atan2(b.x - a.x);
    for k in 0..via.len().saturating_sub(1) {
        let (a, b) = (via[k], via[k + 1]);
        let len = dist(a, b);
        let th = angle(a, b);
        if k > 0 {
            let before = angle(via[k - 1], a);
            let half = 0.5 * (th - before + PI).rem_euclid(TAU) - 0.5 * PI;
            for m in [before, before + half, th] {
                for h in faces(m) {
                    out.push(Node { pose: Pose::new(a.x, a.y, h), s: s0 });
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
            for h in faces(th) {
                out.push(Node { pose: Pose::new(p.x, p.y, h), s: s0 + t });
            }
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
        Gears::Mixed => {
            let mut v = reeds_shepp(a, b, r);
            v.extend(dubins(a, b, r));
            v.extend(dubins_reverse(a, b, r));
            v
        }
    };
    let mut out: Vec<(f64, Maneuver)> =
        all.into_iter().map(|m| (m.length() + setup.cusp_cost * m.cusps() as f64, m)).collect();
    out.sort_by(|x, y| x.0.total_cmp(&y.0));
    out.dedup_by(|x, y| (x.0 - y.0).abs() <= 1e-12 * (1.0 + x.0) && x.1.pieces().len() == y.1.pieces().len());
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

/// Searches for the cheapest chain of collision-free manoeuvres from `start` to `goal` through
/// poses sampled along `via` (start and goal included as its ends). Every manoeuvre is a lazy
/// edge, checked against the footprint only when the search would close its target through it;
/// with mixed gears the search state includes the gear, so that a change of gear between two
/// manoeuvres costs a cusp as one inside a manoeuvre does.
pub(crate) fn drive(
    via: &[Coord<f64>],
    start: Pose,
    goal: Pose,
    setup: &DriveSetup,
    checker: &FootprintChecker,
) -> Option<Drive> {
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
    let mut g: DiGraph<(), (usize, usize, f64)> = DiGraph::with_capacity(states.len(), 0);
    for _ in &states {
        g.add_node(());
    }
    // The candidates of every pose pair in reach, in parallel; then their edges, in order.
    let options: Vec<PairOptions> = (0..goal_pose)
        .into_par_iter()
        .flat_map_iter(|i| {
            let poses = &poses;
            (1..poses.len()).filter_map(move |j| {
                let ds = poses[j].s - poses[i].s;
                let ahead = ds > 0.0 || (j == goal_pose && ds >= 0.0);
                (ahead && ds <= REACH * r).then(|| (i, j, candidates(poses[i].pose, poses[j].pose, setup)))
            })
        })
        .collect();
    for (pair, (i, j, c)) in options.iter().enumerate() {
        for &u in &by_pose[*i] {
            for &v in &by_pose[*j] {
                for (k, (cost, m)) in c.iter().enumerate() {
                    if states[v].reversing.is_some() && states[v].reversing != last_gear(m) {
                        continue;
                    }
                    let extra = junction(states[u].reversing, m, setup.cusp_cost);
                    g.add_edge(NodeIndex::new(u), NodeIndex::new(v), (pair, k, cost + extra));
                }
            }
        }
    }
    struct Sweep<'a> {
        poses: &'a [Node],
        options: &'a [PairOptions],
        checker: &'a FootprintChecker,
    }
    impl Sweep<'_> {
        fn clear(&self, pair: usize, k: usize) -> bool {
            let (from, _, c) = &self.options[pair];
            self.checker.maneuver_clear(self.poses[*from].pose, &c[k].1)
        }
    }
    impl<'a, G> EdgeFilter<G> for Sweep<'a>
    where
        G: petgraph::visit::IntoEdges<EdgeRef = petgraph::graph::EdgeReference<'a, (usize, usize, f64)>>,
    {
        fn is_lazy(&mut self, _: &G::EdgeRef) -> bool {
            true
        }
        fn verify(&mut self, e: &G::EdgeRef) -> bool {
            let (pair, k, _) = *e.weight();
            self.clear(pair, k)
        }
    }
    let gp = goal.xy();
    let mut filter = Sweep { poses: &poses, options: &options, checker };
    let out = astar_filtered(
        &g,
        NodeIndex::new(0),
        |n| n.index() == goal_state,
        |e| e.weight().2,
        |n| dist(poses[states[n.index()].pose].pose.xy(), gp),
        &mut filter,
    );
    let (_, path) = out.path?;
    let mut legs: Vec<(Pose, Maneuver)> = Vec::with_capacity(path.len());
    for w in path.windows(2) {
        // The cheapest edge between the two states that verifies: the one the search took.
        let mut edges: Vec<_> = g.edges_connecting(w[0], w[1]).map(|e| (*e.weight(), e.id())).collect();
        edges.sort_by(|x, y| x.0.2.total_cmp(&y.0.2).then(x.1.cmp(&y.1)));
        let ((pair, k, _), _) = edges.into_iter().find(|((pair, k, _), _)| filter.clear(*pair, *k))?;
        let (from, _, c) = &options[pair];
        legs.push((poses[*from].pose, c[k].1));
    }
    shortcut(&mut legs, goal, setup, checker);
    let cost = chain_cost(&legs, setup.cusp_cost);
    Some(Drive { legs, cost, expanded: out.expanded })
}

/// Length plus a cusp cost for every change of gear, inside manoeuvres and between them.
fn chain_cost(legs: &[(Pose, Maneuver)], cusp_cost: f64) -> f64 {
    let mut cost = 0.0;
    let mut gear = None;
    for (_, m) in legs {
        cost += m.length() + cusp_cost * m.cusps() as f64 + junction(gear, m, cusp_cost);
        gear = last_gear(m).or(gear);
    }
    cost
}

/// Skips chosen poses where one clear manoeuvre to a later pose makes the whole drive cheaper
/// (the guide's poses only suggest where the curve may pass).
fn shortcut(legs: &mut Vec<(Pose, Maneuver)>, goal: Pose, setup: &DriveSetup, checker: &FootprintChecker) {
    let mut i = 0;
    while i + 1 < legs.len() {
        let before = chain_cost(legs, setup.cusp_cost);
        let mut done = false;
        for j in (i + 2..=legs.len()).rev() {
            let to = if j == legs.len() { goal } else { legs[j].0 };
            for (_, m) in candidates(legs[i].0, to, setup) {
                let mut trial: Vec<(Pose, Maneuver)> = legs[..i].to_vec();
                trial.push((legs[i].0, m));
                trial.extend_from_slice(&legs[j..]);
                if chain_cost(&trial, setup.cusp_cost) >= before - 1e-9 * (1.0 + before) {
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

/// Poses `[x, y, heading_deg, gear]` every `step` along the segments, at every cusp and at the
/// very end. The heading is the vehicle's: opposite to the motion in reverse.
pub(crate) fn poses(segs: &[Segment], step: f64) -> Vec<(f64, f64, f64, Gear)> {
    let mut out = Vec::new();
    let mut carry = 0.0;
    for (i, s) in segs.iter().enumerate() {
        let mut t = carry;
        while t < s.length {
            out.push(pose_at(s, t));
            t += step;
        }
        carry = t - s.length;
        if segs.get(i + 1).is_some_and(|n| n.gear != s.gear) {
            out.push(pose_at(s, s.length));
            carry = 0.0;
        }
    }
    if let Some(s) = segs.last() {
        out.push(pose_at(s, s.length));
    }
    out
}

fn pose_at(s: &Segment, t: f64) -> (f64, f64, f64, Gear) {
    let flip = if s.gear == Gear::Reverse { 180.0 } else { 0.0 };
    match (s.center, s.radius) {
        (Some(c), Some(r)) => {
            let a0 = (s.start.y - c.y).atan2(s.start.x - c.x);
            let left = s.turn == Some("left");
            let a = if left { a0 + t / r } else { a0 - t / r };
            let (x, y) = (c.x + r * a.cos(), c.y + r * a.sin());
            let motion = if left { a + PI / 2.0 } else { a - PI / 2.0 };
            (x, y, (motion.to_degrees() + flip).rem_euclid(360.0), s.gear)
        }
        _ => {
            let u = unit(sub(s.end, s.start));
            let (x, y) = (s.start.x + t * u.x, s.start.y + t * u.y);
            (x, y, (u.y.atan2(u.x).to_degrees() + flip).rem_euclid(360.0), s.gear)
        }
    }
}
