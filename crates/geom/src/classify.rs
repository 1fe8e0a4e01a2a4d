//! Convex and concave corners of a ring.

use crate::orient;
use geo::Coord;

/// The kind of corner a ring vertex is, seen from the inside of the ring.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Convexity {
    /// Inner angle below a half-turn: a path can bend around it from outside (an obstacle's
    /// path node) but never inside (a boundary's convex corner is never a node).
    Convex,
    /// Inner angle above a half-turn.
    Concave,
    /// A straight-through vertex.
    Straight,
}

/// Classifies every vertex of a ring (no closing repeat, any orientation), exactly.
///
/// ```
/// use viaplan_geom::{vertex_convexity, Convexity};
/// use geo::coord;
/// let l = [coord! {x: 0., y: 0.}, coord! {x: 2., y: 0.}, coord! {x: 2., y: 1.},
///          coord! {x: 1., y: 1.}, coord! {x: 1., y: 2.}, coord! {x: 0., y: 2.}];
/// let c = vertex_convexity(&l);
/// assert_eq!(c.iter().filter(|k| **k == Convexity::Concave).count(), 1);
/// assert_eq!(c[3], Convexity::Concave);
/// ```
pub fn vertex_convexity(ring: &[Coord<f64>]) -> Vec<Convexity> {
    let n = ring.len();
    let ccw: i8 = if crate::signed_area2(ring) >= 0.0 { 1 } else { -1 };
    (0..n)
        .map(|i| match orient(ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]) * ccw {
            1 => Convexity::Convex,
            -1 => Convexity::Concave,
            _ => Convexity::Straight,
        })
        .collect()
}
