//! Curvature-feasible output for car-like paths: the via-point path turned into straight lines
//! and circular arcs of radius `omroc`, tangent to each other and to the headings at both ends.

use crate::{Gear, Segment};
use geo::Coord;
use std::f64::consts::{PI, TAU};
use viaplan_graph::dist;

/// A corner of the path that could not be rounded as asked, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Unrounded {
    /// Where the corner is.
    #[serde(serialize_with = "ser_at")]
    pub at: Coord<f64>,
    /// Why: `legs too short for the turn`, `arc leaves the lane`, `goal inside the turning circle` ...
    pub reason: &'static str,
}

fn ser_at<S: serde::Serializer>(p: &Coord<f64>, s: S) -> Result<S::Ok, S::Error> {
    use serde::Serialize;
    [p.x, p.y].serialize(s)
}

fn sub(a: Coord<f64>, b: Coord<f64>) -> Coord<f64> {
    Coord { x: a.x - b.x, y: a.y - b.y }
}
fn unit(v: Coord<f64>) -> Coord<f64> {
    let n = v.x.hypot(v.y);
    Coord { x: v.x / n, y: v.y / n }
}
fn cross(a: Coord<f64>, b: Coord<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

fn line(a: Coord<f64>, b: Coord<f64>, gear: Gear) -> Segment {
    Segment { kind: "line", gear, start: a, end: b, length: dist(a, b), center: None, radius: None, turn: None }
}

/// The arc of radius `r` about `c` from `a` to `b`, counter-clockwise if `left`.
fn arc(c: Coord<f64>, r: f64, a: Coord<f64>, b: Coord<f64>, left: bool, gear: Gear) -> Segment {
    let (aa, ab) = ((a.y - c.y).atan2(a.x - c.x), (b.y - c.y).atan2(b.x - c.x));
    let mut sweep = if left { ab - aa } else { aa - ab };
    sweep = sweep.rem_euclid(TAU);
    let turn = Some(if left { "left" } else { "right" });
    Segment { kind: "arc", gear, start: a, end: b, length: r * sweep, center: Some(c), radius: Some(r), turn }
}

/// Leaving `a` in direction `u` on a circle of radius `r`, the arc to the point `t` from which the
/// straight line to `p` is tangent; `None` when `p` is inside the circle.
fn turn_towards(a: Coord<f64>, u: Coord<f64>, r: f64, p: Coord<f64>, gear: Gear) -> Option<(Segment, Coord<f64>)> {
    let side = cross(u, sub(p, a));
    if side.abs() <= 1e-12 * dist(a, p).max(1.0) && (p.x - a.x) * u.x + (p.y - a.y) * u.y >= 0.0 {
        return Some((line(a, a, gear), a)); // straight ahead: no turn
    }
    let left = side > 0.0;
    let n = if left { Coord { x: -u.y, y: u.x } } else { Coord { x: u.y, y: -u.x } };
    let c = Coord { x: a.x + r * n.x, y: a.y + r * n.y };
    let d = dist(p, c);
    if d < r {
        return None;
    }
    let alpha = (p.y - c.y).atan2(p.x - c.x);
    // atan2 instead of acos(r / d): stable when the target is close to the circle.
    let beta = (d * d - r * r).max(0.0).sqrt().atan2(r);
    let theta = if left { alpha - beta } else { alpha + beta };
    let t = Coord { x: c.x + r * theta.cos(), y: c.y + r * theta.sin() };
    Some((arc(c, r, a, t, left, gear), t))
}

/// Turns a via-point path into lines and arcs of radius `r`: circle-then-straight from the start
/// along `start_dir`, straight-then-circle into the goal along `goal_dir`, and a fillet at every
/// corner in between. `lane` is the half-width the arcs may deviate from the via-point path (the
/// scaling width); corners that cannot be rounded inside their legs or lane are reported and kept
/// sharp.
#[allow(clippy::too_many_arguments, reason = "the path, its two headings, the vehicle and the map's free test")]
pub(crate) fn round(
    via: &[Coord<f64>],
    start_dir: Option<Coord<f64>>,
    goal_dir: Option<Coord<f64>>,
    r: f64,
    lane: f64,
    gear: Gear,
    free: &dyn Fn(Coord<f64>) -> bool,
) -> (Vec<Segment>, Vec<Unrounded>) {
    let mut pts: Vec<Coord<f64>> = via.to_vec();
    pts.dedup();
    let n = pts.len();
    let mut bad = Vec::new();
    if n < 2 {
        return (vec![], bad);
    }
    // The goal end, computed backwards (leaving the goal against its heading) towards the
    // previous via-point; then the start turn towards the next via-point. With only start and
    // goal, the start turn aims at the goal turn's tangent point.
    let mut tail: Option<(Segment, Coord<f64>)> = None;
    if let Some(v) = goal_dir.map(unit) {
        let back = Coord { x: -v.x, y: -v.y };
        match turn_towards(pts[n - 1], back, r, pts[n - 2], gear) {
            Some((a, t)) if a.length > 0.0 => {
                let c = a.center.unwrap_or(t);
                let left = cross(sub(a.start, c), back) > 0.0;
                tail = Some((arc(c, r, t, pts[n - 1], !left, gear), t));
            }
            Some(_) => {}
            None => bad.push(Unrounded { at: pts[n - 1], reason: "previous point inside the goal's turning circle" }),
        }
    }
    let mut head: Option<(Segment, Coord<f64>)> = None;
    if let Some(u) = start_dir.map(unit) {
        let target = if n == 2 { tail.as_ref().map_or(pts[1], |t| t.1) } else { pts[1] };
        match turn_towards(pts[0], u, r, target, gear) {
            Some((a, t)) if a.length > 0.0 => head = Some((a, t)),
            Some(_) => {}
            None => bad.push(Unrounded { at: pts[0], reason: "next point inside the start's turning circle" }),
        }
        if let (2, Some(t)) = (n, &tail) {
            // One straight line cannot be tangent to both turning circles in general: the kink
            // is where the line meets the goal's turn.
            bad.push(Unrounded { at: t.1, reason: "needs a two-circle manoeuvre between start and goal" });
        }
    }
    // The polyline the fillets work on: from the end of the start turn to the start of the goal
    // turn.
    let mut w: Vec<Coord<f64>> = Vec::with_capacity(n);
    w.push(head.as_ref().map_or(pts[0], |h| h.1));
    w.extend_from_slice(&pts[1..n - 1]);
    w.push(tail.as_ref().map_or(pts[n - 1], |t| t.1));
    w.dedup();
    let m = w.len();
    let mut cut = vec![0.0f64; m];
    for i in 1..m.saturating_sub(1) {
        let (u, v) = (unit(sub(w[i], w[i - 1])), unit(sub(w[i + 1], w[i])));
        let phi = cross(u, v).atan2(u.x * v.x + u.y * v.y).abs();
        if phi < 1e-12 {
            continue;
        }
        let dev = r * (1.0 / (0.5 * phi).cos() - 1.0);
        if phi > PI - 1e-9 || dev > lane {
            bad.push(Unrounded { at: w[i], reason: "arc leaves the lane" });
            continue;
        }
        cut[i] = r * (0.5 * phi).tan();
    }
    for i in 0..m.saturating_sub(1) {
        let len = dist(w[i], w[i + 1]);
        if cut[i] + cut[i + 1] > len {
            for k in [i, i + 1] {
                if cut[k] > 0.0 {
                    cut[k] = 0.0;
                    bad.push(Unrounded { at: w[k], reason: "legs too short for the turn" });
                }
            }
        }
    }
    // The start and goal turns leave the via-point path: sample them against the free
    // configuration space (every 1/64 of the radius), the guarantee the path itself has.
    for (turn, at) in [(&head, pts[0]), (&tail, pts[n - 1])] {
        if let Some((a, _)) = turn {
            let k = ((a.length / (r / 64.0)).ceil() as usize).max(1);
            if (0..=k).any(|i| !free(pose_xy(a, a.length * i as f64 / k as f64))) {
                bad.push(Unrounded { at, reason: "the turn runs into an obstacle" });
            }
        }
    }
    let mut segs: Vec<Segment> = Vec::new();
    if let Some((a, _)) = head {
        segs.push(a);
    }
    let mut cur = w[0];
    for i in 1..m.saturating_sub(1) {
        if cut[i] == 0.0 {
            segs.push(line(cur, w[i], gear));
            cur = w[i];
            continue;
        }
        let (a, b) = (along(w[i], w[i - 1], cut[i]), along(w[i], w[i + 1], cut[i]));
        segs.push(line(cur, a, gear));
        let (u, v) = (unit(sub(w[i], w[i - 1])), unit(sub(w[i + 1], w[i])));
        let left = cross(u, v) > 0.0;
        let nrm = if left { Coord { x: -u.y, y: u.x } } else { Coord { x: u.y, y: -u.x } };
        let c = Coord { x: a.x + r * nrm.x, y: a.y + r * nrm.y };
        segs.push(arc(c, r, a, b, left, gear));
        cur = b;
    }
    segs.push(line(cur, w[m - 1], gear));
    if let Some((a, _)) = tail {
        segs.push(a);
    }
    segs.retain(|s| s.length > 0.0);
    // Every join that is not tangent is reported (a turn that ends where the next corner is
    // leaves no room to round that corner).
    for w in segs.windows(2) {
        let (a, b) = (direction_at(&w[0], true), direction_at(&w[1], false));
        let kink = (a.x - b.x).abs() > 1e-9 || (a.y - b.y).abs() > 1e-9;
        if kink && !bad.iter().any(|u| dist(u.at, w[0].end) < 1e-9 * dist(w[0].start, w[0].end).max(1.0)) {
            bad.push(Unrounded { at: w[0].end, reason: "no room to round the corner after a turn" });
        }
    }
    (segs, bad)
}

/// The unit direction of travel at the end (`end`) or the start of a segment.
fn direction_at(s: &Segment, end: bool) -> Coord<f64> {
    match s.center {
        Some(c) => {
            let p = if end { s.end } else { s.start };
            let r = sub(p, c);
            let d = if s.turn == Some("left") { Coord { x: -r.y, y: r.x } } else { Coord { x: r.y, y: -r.x } };
            unit(d)
        }
        None => unit(sub(s.end, s.start)),
    }
}

/// The point `d` from `from` towards `to`.
fn along(from: Coord<f64>, to: Coord<f64>, d: f64) -> Coord<f64> {
    let u = unit(sub(to, from));
    Coord { x: from.x + d * u.x, y: from.y + d * u.y }
}

/// Poses `[x, y, heading_deg, gear]` every `step` along the segments (and at the very end). The
/// heading is the vehicle's: opposite to the motion in reverse.
pub(crate) fn poses(segs: &[Segment], step: f64) -> Vec<(f64, f64, f64, Gear)> {
    let mut out = Vec::new();
    let mut carry = 0.0;
    for s in segs {
        let mut t = carry;
        while t < s.length {
            out.push(pose_at(s, t));
            t += step;
        }
        carry = t - s.length;
    }
    if let Some(s) = segs.last() {
        out.push(pose_at(s, s.length));
    }
    out
}

fn pose_xy(s: &Segment, t: f64) -> Coord<f64> {
    let p = pose_at(s, t);
    Coord { x: p.0, y: p.1 }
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
