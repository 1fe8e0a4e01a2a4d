//! Small measurements on rings and segments (floating point: for orientation of whole rings,
//! projections and distances, not for exact decisions).

use geo::Coord;

/// Twice the signed area of a ring (no closing repeat), positive when counter-clockwise.
///
/// ```
/// use viaplan_geom::signed_area2;
/// use geo::coord;
/// let sq = [coord! {x: 0., y: 0.}, coord! {x: 1., y: 0.}, coord! {x: 1., y: 1.}, coord! {x: 0., y: 1.}];
/// assert_eq!(signed_area2(&sq), 2.0);
/// ```
#[inline]
pub fn signed_area2(ring: &[Coord<f64>]) -> f64 {
    let n = ring.len();
    (0..n).map(|i| ring[i].x * ring[(i + 1) % n].y - ring[(i + 1) % n].x * ring[i].y).sum()
}

/// The point of segment `a b` closest to `p`, and its parameter in [0, 1] from `a`.
///
/// ```
/// use viaplan_geom::closest_on_segment;
/// use geo::coord;
/// let (t, c) = closest_on_segment(coord! {x: 0., y: 0.}, coord! {x: 10., y: 0.}, coord! {x: 3., y: 4.});
/// assert_eq!((t, c), (0.3, coord! {x: 3., y: 0.}));
/// ```
#[inline]
pub fn closest_on_segment(a: Coord<f64>, b: Coord<f64>, p: Coord<f64>) -> (f64, Coord<f64>) {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((p.x - a.x) * dx + (p.y - a.y) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (t, Coord { x: a.x + t * dx, y: a.y + t * dy })
}

/// Euclidean distance: the square root of the sum of squares (within an ulp of `hypot` and
/// several times faster), `hypot` only where the squares overflow or underflow.
///
/// ```
/// use viaplan_geom::dist;
/// use geo::coord;
/// assert_eq!(dist(coord! {x: 0., y: 0.}, coord! {x: 3., y: 4.}), 5.0);
/// // No overflow where the squares would: hypot takes over.
/// assert!((dist(coord! {x: 0., y: 0.}, coord! {x: 3e200, y: 4e200}) / 5e200 - 1.0).abs() < 1e-15);
/// ```
#[inline]
pub fn dist(a: Coord<f64>, b: Coord<f64>) -> f64 {
    let (dx, dy) = (a.x - b.x, a.y - b.y);
    let s = dx * dx + dy * dy;
    if s.is_normal() { s.sqrt() } else { dx.hypot(dy) }
}
