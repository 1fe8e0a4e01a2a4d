//! Dubins curves: paths of one gear with a minimum turning radius between two poses (Dubins,
//! Amer. J. Math. 79, 1957): the six words LSL, RSR, LSR, RSL, LRL and RLR, built here from the
//! tangents between the turning circles.

use crate::{Maneuver, Piece, Pose, Steer};
use std::f64::consts::{FRAC_PI_2, TAU};

use Steer::{Left as L, Right as R, Straight as S};

fn turn(a: f64) -> f64 {
    let v = a - TAU * (a / TAU).floor();
    if v >= TAU { 0.0 } else { v }
}

/// The forward words in the start's frame (start at the origin facing +x, radius 1), as
/// `(word, lengths)`; LRL gives both middle circles.
fn words(x: f64, y: f64, phi: f64) -> Vec<([Steer; 3], [f64; 3])> {
    let mut out = Vec::with_capacity(8);
    let (sp, cp) = phi.sin_cos();
    // Centres of the left and right circles at the goal (the start's are (0, 1) and (0, -1)).
    let (gl, gr) = ((x - sp, y + cp), (x + sp, y - cp));
    // LSL: outer tangent between the left circles.
    let (dx, dy) = (gl.0, gl.1 - 1.0);
    let t = turn(dy.atan2(dx));
    out.push(([L, S, L], [t, (dx * dx + dy * dy).sqrt(), turn(phi - t)]));
    // LSR: inner tangent from the start's left circle to the goal's right circle.
    let (dx, dy) = (gr.0, gr.1 - 1.0);
    let d2 = dx * dx + dy * dy;
    if d2 >= 4.0 {
        let u = (d2 - 4.0).sqrt();
        let t = turn(dy.atan2(dx) + 2.0f64.atan2(u));
        out.push(([L, S, R], [t, u, turn(t - phi)]));
    }
    // LRL: a right circle touching both left circles.
    let (dx, dy) = (gl.0, gl.1 - 1.0);
    let d = (dx * dx + dy * dy).sqrt();
    if d <= 4.0 {
        let (theta, gamma) = (dy.atan2(dx), (0.25 * d).acos());
        for alpha in [theta + gamma, theta - gamma] {
            // The middle centre m = (0, 1) + 2 (cos alpha, sin alpha); the first arc ends where
            // the heading points along alpha + pi/2.
            let t = turn(alpha + FRAC_PI_2);
            let m = (2.0 * alpha.cos(), 1.0 + 2.0 * alpha.sin());
            let beta = (gl.1 - m.1).atan2(gl.0 - m.0);
            let u = turn(t + FRAC_PI_2 - beta);
            out.push(([L, R, L], [t, u, turn(phi - t + u)]));
        }
    }
    out
}

/// Every forward Dubins candidate from `from` to `to` with turning radius `r`, shortest first.
///
/// ```
/// use viaplan_geom::{dubins, Pose};
/// // Half a turn to the left around a circle of radius 2.
/// let c = dubins(Pose::new(0.0, 0.0, 0.0), Pose::new(0.0, 4.0, std::f64::consts::PI), 2.0);
/// assert!((c[0].length() - 2.0 * std::f64::consts::PI).abs() < 1e-9 && c[0].is_forward());
/// ```
pub fn dubins(from: Pose, to: Pose, r: f64) -> Vec<Maneuver> {
    one_gear(from, to, r, false)
}

/// Every reverse-only Dubins candidate from `from` to `to` (the vehicle backs all the way),
/// shortest first.
pub fn dubins_reverse(from: Pose, to: Pose, r: f64) -> Vec<Maneuver> {
    one_gear(from, to, r, true)
}

fn one_gear(from: Pose, to: Pose, r: f64, reverse: bool) -> Vec<Maneuver> {
    let (dx, dy) = (to.x - from.x, to.y - from.y);
    let (s, c) = from.heading.sin_cos();
    let (x, y) = ((c * dx + s * dy) / r, (-s * dx + c * dy) / r);
    let phi = to.heading - from.heading;
    let mut out = Vec::new();
    // Reflection (y, phi -> -y, -phi) swaps left and right; in reverse, time flips
    // (x, phi -> -x, -phi) and every length changes sign.
    let fx = if reverse { -1.0 } else { 1.0 };
    for reflect in [false, true] {
        let fy = if reflect { -1.0 } else { 1.0 };
        for (word, lens) in words(fx * x, fy * y, fx * fy * phi) {
            let mut pieces = [Piece { steer: S, length: 0.0 }; 3];
            for (k, (&w, l)) in word.iter().zip(lens).enumerate() {
                let steer = match (reflect, w) {
                    (true, L) => R,
                    (true, R) => L,
                    (_, w) => w,
                };
                pieces[k] = Piece { steer, length: fx * l * r };
            }
            out.push(Maneuver::new(r, &pieces));
        }
    }
    out.sort_by(|a, b| a.length().total_cmp(&b.length()));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reeds_shepp;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn close(a: Pose, b: Pose, tol: f64) -> bool {
        let dh = (a.heading - b.heading).rem_euclid(TAU);
        (a.x - b.x).abs() < tol && (a.y - b.y).abs() < tol && (dh < tol || dh > TAU - tol)
    }

    #[test]
    fn turning_back_on_the_spot_is_an_lrl_or_rlr() {
        // Facing back one unit to the side, radius 1: the tangent words need more.
        let c = dubins(Pose::new(0.0, 0.0, 0.0), Pose::new(0.0, 0.5, PI), 1.0);
        assert!(c[0].pieces().len() == 3 && c[0].pieces().iter().all(|p| p.steer != Steer::Straight), "{:?}", c[0]);
    }

    proptest! {
        #[test]
        fn every_candidate_ends_at_the_goal_in_one_gear(
            x in -8.0..8.0f64, y in -8.0..8.0f64, h0 in -4.0..4.0f64, h1 in -4.0..4.0f64, r in 0.5..3.0f64,
            reverse in any::<bool>(),
        ) {
            let (a, b) = (Pose::new(-0.4, 0.7, h0), Pose::new(x, y, h1));
            let c = if reverse { dubins_reverse(a, b, r) } else { dubins(a, b, r) };
            prop_assert!(c.len() >= 2, "LSL and RSR always exist");
            for m in &c {
                let e = m.end(a);
                prop_assert!(close(e, b, 1e-7 * (1.0 + r)), "{:?} ends at {:?}, not {:?}", m, e, b);
                let one_gear = if reverse { m.is_reverse() } else { m.is_forward() };
                prop_assert!(one_gear, "{:?} changes gear", m);
            }
            // One gear is never shorter than Reeds-Shepp, which may also change gear.
            let rs = reeds_shepp(a, b, r);
            prop_assert!(c[0].length() >= rs[0].length() - 1e-7 * (1.0 + rs[0].length()));
        }
    }
}
