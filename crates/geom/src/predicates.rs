//! Exact orientation and segment predicates on `f64` coordinates, through geo's robust kernel.

use geo::Coord;
use geo::kernels::{Kernel, Orientation, RobustKernel};

/// The exact sign of the turn `p -> q -> r`: `1` counter-clockwise (left), `-1` clockwise
/// (right), `0` collinear. Exact for every finite `f64` input (Shewchuk's adaptive predicate).
///
/// ```
/// use viaplan_geom::orient;
/// use geo::coord;
/// assert_eq!(orient(coord! {x: 0., y: 0.}, coord! {x: 1., y: 0.}, coord! {x: 0., y: 1.}), 1);
/// assert_eq!(orient(coord! {x: 0., y: 0.}, coord! {x: 1., y: 1.}, coord! {x: 1e300, y: 1e300}), 0);
/// ```
#[inline]
pub fn orient(p: Coord<f64>, q: Coord<f64>, r: Coord<f64>) -> i8 {
    match RobustKernel::orient2d(p, q, r) {
        Orientation::CounterClockwise => 1,
        Orientation::Clockwise => -1,
        Orientation::Collinear => 0,
    }
}

/// `x` lies on the closed box spanned by `a` and `b` (exact comparisons).
#[inline]
pub(crate) fn in_box(a: Coord<f64>, b: Coord<f64>, x: Coord<f64>) -> bool {
    a.x.min(b.x) <= x.x && x.x <= a.x.max(b.x) && a.y.min(b.y) <= x.y && x.y <= a.y.max(b.y)
}

/// `x` lies on the segment `a b` strictly between its endpoints (exact).
#[inline]
pub fn on_open_segment(a: Coord<f64>, b: Coord<f64>, x: Coord<f64>) -> bool {
    x != a && x != b && in_box(a, b, x) && orient(a, b, x) == 0
}

/// How two closed segments meet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentContact {
    /// No common point.
    Disjoint,
    /// They share exactly one point that is an endpoint of both.
    SharedEndpoint,
    /// Any other contact: a proper crossing, an endpoint touching the other's interior, or a
    /// collinear overlap.
    Other,
}

/// Classifies how segments `a b` and `c d` meet, exactly.
///
/// ```
/// use viaplan_geom::{segment_contact, SegmentContact};
/// use geo::coord;
/// let p = |x: f64, y: f64| coord! {x: x, y: y};
/// assert_eq!(segment_contact(p(0., 0.), p(2., 2.), p(0., 2.), p(2., 0.)), SegmentContact::Other);
/// assert_eq!(segment_contact(p(0., 0.), p(1., 0.), p(1., 0.), p(1., 1.)), SegmentContact::SharedEndpoint);
/// assert_eq!(segment_contact(p(0., 0.), p(1., 0.), p(2., 0.), p(3., 0.)), SegmentContact::Disjoint);
/// ```
pub fn segment_contact(a: Coord<f64>, b: Coord<f64>, c: Coord<f64>, d: Coord<f64>) -> SegmentContact {
    let o1 = orient(a, b, c);
    let o2 = orient(a, b, d);
    let o3 = orient(c, d, a);
    let o4 = orient(c, d, b);
    if o1 * o2 < 0 && o3 * o4 < 0 {
        return SegmentContact::Other;
    }
    let touches = (o1 == 0 && in_box(a, b, c))
        || (o2 == 0 && in_box(a, b, d))
        || (o3 == 0 && in_box(c, d, a))
        || (o4 == 0 && in_box(c, d, b));
    if !touches {
        return SegmentContact::Disjoint;
    }
    // They touch. Only a single shared endpoint is a "clean" contact.
    let shared = [(a, c), (a, d), (b, c), (b, d)].iter().filter(|(u, v)| u == v).count();
    if shared == 1 {
        // Collinear overlap beyond the shared point? The other endpoints must not lie on the
        // other segment.
        let (s, u1, u2) = if a == c {
            (a, b, d)
        } else if a == d {
            (a, b, c)
        } else if b == c {
            (b, a, d)
        } else {
            (b, a, c)
        };
        if orient(s, u1, u2) == 0 {
            // Collinear: overlapping iff both go the same way from the shared point.
            let same_way = (u1.x - s.x) * (u2.x - s.x) + (u1.y - s.y) * (u2.y - s.y) > 0.0;
            if same_way {
                return SegmentContact::Other;
            }
        }
        return SegmentContact::SharedEndpoint;
    }
    SegmentContact::Other
}
