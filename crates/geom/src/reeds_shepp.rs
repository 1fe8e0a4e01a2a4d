//! Reeds-Shepp curves: the shortest paths with forward and reverse pieces and a minimum turning
//! radius between two poses (Reeds & Shepp, Pacific J. Math. 145(2), 1990; formula numbers are
//! the paper's section 8, with the known correction of 8.3/8.4 and 8.11).
//!
//! Every candidate word is returned, not only the shortest, so that a planner can take the
//! shortest one that is collision-free.

use crate::{Maneuver, Piece, Pose, Steer};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

use Steer::{Left as L, Right as R, Straight as S};

/// Tolerance on the sign conditions of the formulas (normalised units).
const ZERO: f64 = 1e-9;

/// The angle in (-pi, pi].
fn wrap(a: f64) -> f64 {
    // floor, not fmod: this runs a few hundred times per pair of poses.
    let v = a - TAU * (a / TAU).floor();
    if v > PI { v - TAU } else { v }
}

fn polar(x: f64, y: f64) -> (f64, f64) {
    // sqrt, not hypot: the arguments are a few turning radii, and hypot was a fifth of the time.
    ((x * x + y * y).sqrt(), y.atan2(x))
}

/// Up to five signed piece lengths (normalised units).
#[derive(Clone, Copy)]
struct Lens {
    v: [f64; 5],
    n: usize,
}

impl Lens {
    fn of(x: &[f64]) -> Self {
        let mut v = [0.0; 5];
        v[..x.len()].copy_from_slice(x);
        Lens { v, n: x.len() }
    }
}

/// The turn angles of the CCCC formulas' outer arcs.
fn tau_omega(u: f64, v: f64, xi: f64, eta: f64, phi: f64) -> (f64, f64) {
    let delta = wrap(u - v);
    let a = u.sin() - delta.sin();
    let b = u.cos() - delta.cos() - 1.0;
    let t1 = (eta * a - xi * b).atan2(xi * a + eta * b);
    let t2 = 2.0 * (delta.cos() - v.cos() - u.cos()) + 3.0;
    let tau = if t2 < 0.0 { wrap(t1 + PI) } else { wrap(t1) };
    (tau, wrap(tau - u + v - phi))
}

/// 8.1: L+ S+ L+.
fn lsl(x: f64, y: f64, phi: f64, sp: f64, cp: f64) -> Option<Lens> {
    let (u, t) = polar(x - sp, y - 1.0 + cp);
    let v = wrap(phi - t);
    (t >= -ZERO && v >= -ZERO).then(|| Lens::of(&[t, u, v]))
}

/// 8.2: L+ S+ R+.
fn lsr(x: f64, y: f64, phi: f64, sp: f64, cp: f64) -> Option<Lens> {
    let (d, t1) = polar(x + sp, y - 1.0 - cp);
    if d * d < 4.0 {
        return None;
    }
    let u = (d * d - 4.0).sqrt();
    let t = wrap(t1 + 2.0f64.atan2(u));
    let v = wrap(t - phi);
    (t >= -ZERO && v >= -ZERO).then(|| Lens::of(&[t, u, v]))
}

/// 8.3/8.4: L+ R- L.
fn lrl(x: f64, y: f64, phi: f64, sp: f64, cp: f64) -> Option<Lens> {
    let (d, theta) = polar(x - sp, y - 1.0 + cp);
    if d > 4.0 {
        return None;
    }
    let u = -2.0 * (0.25 * d).asin();
    let t = wrap(theta + 0.5 * u + PI);
    let v = wrap(phi - t + u);
    (t >= -ZERO && u <= ZERO).then(|| Lens::of(&[t, u, v]))
}

/// 8.7: L+ R+ L- R-.
fn lrlr_inner(x: f64, y: f64, phi: f64, sp: f64, cp: f64) -> Option<Lens> {
    let (xi, eta) = (x + sp, y - 1.0 - cp);
    let rho = 0.25 * (2.0 + (xi * xi + eta * eta).sqrt());
    if rho > 1.0 {
        return None;
    }
    let u = rho.acos();
    let (t, v) = tau_omega(u, -u, xi, eta, phi);
    (t >= -ZERO && v <= ZERO).then(|| Lens::of(&[t, u, -u, v]))
}

/// 8.8: L+ R- L- R+.
fn lrlr_outer(x: f64, y: f64, phi: f64, sp: f64, cp: f64) -> Option<Lens> {
    let (xi, eta) = (x + sp, y - 1.0 - cp);
    let rho = (20.0 - xi * xi - eta * eta) / 16.0;
    if !(0.0..=1.0).contains(&rho) {
        return None;
    }
    let u = -rho.acos();
    if u < -FRAC_PI_2 {
        return None;
    }
    let (t, v) = tau_omega(u, u, xi, eta, phi);
    (t >= -ZERO && v >= -ZERO).then(|| Lens::of(&[t, u, u, v]))
}

/// 8.9: L+ R-(pi/2) S- L-.
fn lrsl(x: f64, y: f64, phi: f64, sp: f64, cp: f64) -> Option<Lens> {
    let (rho, theta) = polar(x - sp, y - 1.0 + cp);
    if rho < 2.0 {
        return None;
    }
    let r = (rho * rho - 4.0).sqrt();
    let u = 2.0 - r;
    let t = wrap(theta + r.atan2(-2.0));
    let v = wrap(phi - FRAC_PI_2 - t);
    (t >= -ZERO && u <= ZERO && v <= ZERO).then(|| Lens::of(&[t, -FRAC_PI_2, u, v]))
}

/// 8.10: L+ R-(pi/2) S- R-.
fn lrsr(x: f64, y: f64, phi: f64, sp: f64, cp: f64) -> Option<Lens> {
    let (xi, eta) = (x + sp, y - 1.0 - cp);
    let (rho, theta) = polar(-eta, xi);
    if rho < 2.0 {
        return None;
    }
    let (t, u) = (theta, 2.0 - rho);
    let v = wrap(t + FRAC_PI_2 - phi);
    (t >= -ZERO && u <= ZERO && v <= ZERO).then(|| Lens::of(&[t, -FRAC_PI_2, u, v]))
}

/// 8.11: L+ R-(pi/2) S- L-(pi/2) R+.
fn lrslr(x: f64, y: f64, phi: f64, sp: f64, cp: f64) -> Option<Lens> {
    let (xi, eta) = (x + sp, y - 1.0 - cp);
    let (rho, _) = polar(xi, eta);
    if rho < 2.0 {
        return None;
    }
    let u = 4.0 - (rho * rho - 4.0).sqrt();
    if u > ZERO {
        return None;
    }
    let t = wrap(((4.0 - u) * xi - 2.0 * eta).atan2(-2.0 * xi + (u - 4.0) * eta));
    let v = wrap(t - phi);
    (t >= -ZERO && v >= -ZERO).then(|| Lens::of(&[t, -FRAC_PI_2, u, -FRAC_PI_2, v]))
}

/// A formula: `(x, y, phi, sin phi, cos phi)` to the piece lengths, if the word fits.
type Formula = fn(f64, f64, f64, f64, f64) -> Option<Lens>;

/// Each formula with its word; `true` where the "backwards" variant (the path read from the
/// goal) is a different word family.
const FAMILIES: [(Formula, &[Steer], bool); 8] = [
    (lsl, &[L, S, L], false),
    (lsr, &[L, S, R], false),
    (lrl, &[L, R, L], true),
    (lrlr_inner, &[L, R, L, R], false),
    (lrlr_outer, &[L, R, L, R], false),
    (lrsl, &[L, R, S, L], true),
    (lrsr, &[L, R, S, R], true),
    (lrslr, &[L, R, S, L, R], false),
];

/// Every Reeds-Shepp candidate from `from` to `to` with turning radius `r`, shortest first (ties
/// keep the order of the families). Each candidate drives exactly from `from` to `to`.
///
/// ```
/// use viaplan_geom::{reeds_shepp, Pose};
/// // Straight back by 3 units: the shortest is a single reverse piece.
/// let c = reeds_shepp(Pose::new(0.0, 0.0, 0.0), Pose::new(-3.0, 0.0, 0.0), 1.0);
/// assert!((c[0].length() - 3.0).abs() < 1e-9 && c[0].is_reverse());
/// ```
pub fn reeds_shepp(from: Pose, to: Pose, r: f64) -> Vec<Maneuver> {
    let (dx, dy) = (to.x - from.x, to.y - from.y);
    let (s, c) = from.heading.sin_cos();
    let (x, y) = ((c * dx + s * dy) / r, (-s * dx + c * dy) / r);
    let phi = to.heading - from.heading;
    // sin and cos of phi once: every variant uses phi or -phi.
    let (sphi, cphi) = phi.sin_cos();
    let mut out = Vec::with_capacity(48);
    for (formula, word, backwards) in FAMILIES {
        for back in [false, true] {
            if back && !backwards {
                continue;
            }
            let (bx, by) = if back { (x * cphi + y * sphi, x * sphi - y * cphi) } else { (x, y) };
            for (flip, reflect) in [(false, false), (true, false), (false, true), (true, true)] {
                let (qx, qy, qphi) = match (flip, reflect) {
                    (false, false) => (bx, by, phi),
                    (true, false) => (-bx, by, -phi),
                    (false, true) => (bx, -by, -phi),
                    (true, true) => (-bx, -by, phi),
                };
                let (sp, cp) = (if flip != reflect { -sphi } else { sphi }, cphi);
                let Some(lens) = formula(qx, qy, wrap(qphi), sp, cp) else { continue };
                let mut pieces = [Piece { steer: S, length: 0.0 }; 5];
                for (k, (&w, &l)) in word.iter().zip(&lens.v[..lens.n]).enumerate() {
                    let steer = match (reflect, w) {
                        (true, L) => R,
                        (true, R) => L,
                        (_, w) => w,
                    };
                    let length = if flip { -l * r } else { l * r };
                    // Read backwards, the path runs from the goal's end.
                    let at = if back { lens.n - 1 - k } else { k };
                    pieces[at] = Piece { steer, length };
                }
                out.push(Maneuver::new(r, &pieces[..lens.n]));
            }
        }
    }
    out.sort_by(|a, b| a.length().total_cmp(&b.length()));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: Pose, b: Pose, tol: f64) -> bool {
        (a.x - b.x).abs() < tol && (a.y - b.y).abs() < tol && wrap(a.heading - b.heading).abs() < tol
    }

    #[test]
    fn a_parallel_shift_needs_a_manoeuvre() {
        // One metre sideways, same heading, radius 1: no straight line does it.
        let c = reeds_shepp(Pose::new(0.0, 0.0, 0.0), Pose::new(0.0, 1.0, 0.0), 1.0);
        assert!(c[0].length() > 1.0 && c[0].length() < 4.0, "{:?}", c[0]);
        assert!(c[0].cusps() >= 1);
    }

    proptest! {
        #[test]
        fn every_candidate_ends_at_the_goal_and_the_best_is_symmetric(
            x in -8.0..8.0f64, y in -8.0..8.0f64, h0 in -4.0..4.0f64, h1 in -4.0..4.0f64, r in 0.5..3.0f64,
        ) {
            let (a, b) = (Pose::new(0.3, -0.2, h0), Pose::new(x, y, h1));
            let c = reeds_shepp(a, b, r);
            prop_assert!(!c.is_empty());
            for m in &c {
                let e = m.end(a);
                prop_assert!(close(e, b, 1e-7 * (1.0 + r)), "{:?} ends at {:?}, not {:?}", m, e, b);
            }
            // Reeds-Shepp distance is symmetric: b to a is as long as a to b.
            let back = reeds_shepp(b, a, r);
            prop_assert!((back[0].length() - c[0].length()).abs() < 1e-7 * (1.0 + c[0].length()));
            // And never shorter than the straight line.
            prop_assert!(c[0].length() >= (x - 0.3).hypot(y + 0.2) - 1e-9);
        }
    }
}
