//! Rankin & Crane's corner clearance for steered vehicles, and the checks it implies.

use crate::orient;
use geo::{Coord, Polygon};

/// The worst-case clearance between a steered vehicle and an obstacle corner.
///
/// The vehicle (width `width`) follows the lane of half-width `rs` (the scaling width) around an
/// obstacle corner of inner angle `2 theta`, turning on its operational minimum radius of
/// curvature `omroc`: the arc's centre lies on the corner's bisector at `(omroc - rs) / sin
/// theta` from the corner, so the vehicle's inner side passes the corner at
///
/// `cc = omroc - (omroc - rs) / sin(theta) - width / 2`.
///
/// `inner_angle` is the corner's inner angle in radians (`2 theta`; a right angle by default in
/// the paper's Table 1). Negative values mean the vehicle would hit the corner.
///
/// ```
/// use viaplan_geom::corner_clearance;
/// use std::f64::consts::FRAC_PI_2;
/// // Rankin & Crane, Table 1: width 4.0, omroc 12.5, rs 6.0 -> 1.31.
/// assert!((corner_clearance(4.0, 12.5, 6.0, FRAC_PI_2) - 1.31).abs() < 0.005);
/// ```
pub fn corner_clearance(width: f64, omroc: f64, rs: f64, inner_angle: f64) -> f64 {
    let theta = 0.5 * inner_angle;
    omroc - (omroc - rs) / theta.sin() - 0.5 * width
}

/// The scaling width that gives the corner clearance `cc`: the inverse of [`corner_clearance`],
/// `rs = omroc - (omroc - width / 2 - cc) sin theta`.
///
/// ```
/// use viaplan_geom::{corner_clearance, scaling_width_for_clearance};
/// let rs = scaling_width_for_clearance(4.0, 12.5, 2.0, std::f64::consts::FRAC_PI_2);
/// assert!((corner_clearance(4.0, 12.5, rs, std::f64::consts::FRAC_PI_2) - 2.0).abs() < 1e-12);
/// ```
pub fn scaling_width_for_clearance(width: f64, omroc: f64, cc: f64, inner_angle: f64) -> f64 {
    omroc - (omroc - 0.5 * width - cc) * (0.5 * inner_angle).sin()
}

/// A property of a map that a steered vehicle cannot live with.
#[derive(Debug, Clone, PartialEq)]
pub enum SteeringWarning {
    /// A convex obstacle corner sharper than a right angle: the lane around it cannot be
    /// followed on a bounded turning radius.
    SharpCorner {
        /// The (grown) obstacle.
        obstacle: usize,
        /// The vertex.
        vertex: usize,
        /// Its inner angle, degrees.
        inner_angle_deg: f64,
    },
    /// A side of a grown obstacle shorter than `minlen = (omroc - rs)(csc a1 + csc a2)`
    /// (`a1`, `a2` half the inner angles at its ends): the turns at its two ends overlap.
    ShortSide {
        /// The grown obstacle.
        obstacle: usize,
        /// The side, from vertex `side` to `side + 1`.
        side: usize,
        /// Its length.
        length: f64,
        /// The least length the turns need.
        min_length: f64,
    },
}

impl std::fmt::Display for SteeringWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SteeringWarning::SharpCorner { obstacle, vertex, inner_angle_deg } => write!(
                f,
                "obstacle {obstacle}, vertex {vertex}: convex corner of {inner_angle_deg:.1} degrees, a steered vehicle needs at least 90"
            ),
            SteeringWarning::ShortSide { obstacle, side, length, min_length } => write!(
                f,
                "grown obstacle {obstacle}, side {side}: {length:.3} long, the turns at its ends need {min_length:.3}"
            ),
        }
    }
}

fn inner_angles(ring: &[Coord<f64>]) -> Vec<(bool, f64)> {
    let n = ring.len();
    let ccw = if crate::signed_area2(ring) >= 0.0 { 1 } else { -1 };
    (0..n)
        .map(|i| {
            let (a, b, c) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
            let (u, v) = ((a.x - b.x, a.y - b.y), (c.x - b.x, c.y - b.y));
            let ang = (u.0 * v.1 - u.1 * v.0).abs().atan2(u.0 * v.0 + u.1 * v.1);
            let convex = orient(a, b, c) * ccw > 0;
            (convex, if convex { ang } else { 2.0 * std::f64::consts::PI - ang })
        })
        .collect()
}

/// Checks obstacles (original and grown) for a steered vehicle: convex corners of the original
/// obstacles must be at least 90 degrees, and every side of a grown obstacle between two convex
/// corners at least `minlen` long.
pub fn steering_warnings(
    obstacles: &[Polygon<f64>],
    grown: &[Polygon<f64>],
    omroc: f64,
    rs: f64,
) -> Vec<SteeringWarning> {
    let mut out = Vec::new();
    let ring = |p: &Polygon<f64>| {
        let mut v = p.exterior().0.clone();
        v.pop();
        v
    };
    for (k, o) in obstacles.iter().enumerate() {
        for (i, (convex, ang)) in inner_angles(&ring(o)).into_iter().enumerate() {
            if convex && ang.to_degrees() < 90.0 - 1e-9 {
                out.push(SteeringWarning::SharpCorner { obstacle: k, vertex: i, inner_angle_deg: ang.to_degrees() });
            }
        }
    }
    for (k, g) in grown.iter().enumerate() {
        let r = ring(g);
        let angles = inner_angles(&r);
        for i in 0..r.len() {
            let j = (i + 1) % r.len();
            let ((ci, ai), (cj, aj)) = (angles[i], angles[j]);
            if !(ci && cj) {
                continue;
            }
            let min_length = (omroc - rs) * (1.0 / (0.5 * ai).sin() + 1.0 / (0.5 * aj).sin());
            let length = (r[j].x - r[i].x).hypot(r[j].y - r[i].y);
            if length < min_length {
                out.push(SteeringWarning::ShortSide { obstacle: k, side: i, length, min_length });
            }
        }
    }
    out
}
