//! Exact orientation and segment predicates on `f64` coordinates: Shewchuk's filter, exact
//! small-integer arithmetic, and geo's robust kernel where neither decides.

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
#[inline(always)]
pub fn orient(p: Coord<f64>, q: Coord<f64>, r: Coord<f64>) -> i8 {
    let sign = |d: f64| {
        if d > 0.0 {
            1
        } else if d < 0.0 {
            -1
        } else {
            0
        }
    };
    // Shewchuk's filter, as the robust kernel applies it first: products of opposite signs, or
    // a determinant this far from zero, have the sign of the rounded determinant.
    let detleft = (p.x - r.x) * (q.y - r.y);
    let detright = (p.y - r.y) * (q.x - r.x);
    let det = detleft - detright;
    let detsum = if detleft > 0.0 && detright > 0.0 {
        detleft + detright
    } else if detleft < 0.0 && detright < 0.0 {
        -detleft - detright
    } else {
        return sign(det);
    };
    if det.abs() >= CCW_ERRBOUND_A * detsum {
        return sign(det);
    }
    orient_near_zero(p, q, r, det)
}

/// [`orient`] where the filter cannot decide (points collinear or nearly): out of line, so
/// that the filter inlines.
#[cold]
#[inline(never)]
fn orient_near_zero(p: Coord<f64>, q: Coord<f64>, r: Coord<f64>, det: f64) -> i8 {
    let sign = |d: f64| {
        if d > 0.0 {
            1
        } else if d < 0.0 {
            -1
        } else {
            0
        }
    };
    // Integer coordinates up to 2^25 (grid maps): the differences (up to 2^26) and their
    // products (up to 2^52) are exact, so the rounded difference of the products has the
    // exact sign, collinear points included, where the adaptive predicate would be called.
    if [p.x, p.y, q.x, q.y, r.x, r.y].iter().all(|&v| small_integer(v)) {
        return sign(det);
    }
    match RobustKernel::orient2d(p, q, r) {
        Orientation::CounterClockwise => 1,
        Orientation::Clockwise => -1,
        Orientation::Collinear => 0,
    }
}

/// Shewchuk's error bound for the rounded 2-d orientation determinant (his `ccwerrboundA`,
/// with `EPSILON` half an ulp of one).
const CCW_ERRBOUND_A: f64 = (3.0 + 16.0 * (f64::EPSILON / 2.0)) * (f64::EPSILON / 2.0);

/// `v` is an integer of magnitude at most 2^25: differences of two such are exact, and so are
/// products of two such differences ([`orient`]'s shortcut; the mesh's shear of grid maps).
///
/// ```
/// use viaplan_geom::small_integer;
/// assert!(small_integer(-33_554_432.0) && small_integer(7.0));
/// assert!(!small_integer(0.5) && !small_integer(33_554_433.0) && !small_integer(f64::NAN));
/// ```
#[inline]
pub fn small_integer(v: f64) -> bool {
    v.abs() <= 33_554_432.0 && f64::from(v as i32) == v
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn robust(p: Coord<f64>, q: Coord<f64>, r: Coord<f64>) -> i8 {
        match RobustKernel::orient2d(p, q, r) {
            Orientation::CounterClockwise => 1,
            Orientation::Clockwise => -1,
            Orientation::Collinear => 0,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]
        /// On integer points, most of them collinear or nearly (a few lines through a lattice,
        /// up to the 2^25 where the exact shortcut ends and beyond it), `orient` is the
        /// adaptive predicate.
        #[test]
        fn orient_is_the_robust_predicate_on_lattices(
            (a, b, c) in (-3i64..4, -3i64..4, -3i64..4),
            (u, v) in (-5i64..6, -5i64..6),
            (ox, oy) in prop_oneof![-40_000_000i64..40_000_000, -(1i64 << 36)..(1 << 36)].prop_flat_map(|x| (Just(x), -40_000_000i64..40_000_000)),
            step in prop_oneof![Just(1i64), Just(999), Just(4_194_301), Just(8_388_607), Just(268_435_399)],
            nudge in -1i64..2,
        ) {
            let pt = |k: i64, e: i64| Coord { x: (ox + k * u * step) as f64, y: (oy + k * v * step + e) as f64 };
            let (p, q, r) = (pt(a, 0), pt(b, 0), pt(c, nudge));
            prop_assert_eq!(orient(p, q, r), robust(p, q, r));
            prop_assert_eq!(orient(q, r, p), robust(q, r, p));
        }

        /// Consecutive Fibonacci numbers make the determinant +-1 beside products up to 2^100,
        /// on both sides of the 2^25 where the exact shortcut ends.
        #[test]
        fn orient_is_the_robust_predicate_on_fibonacci_triangles(
            n in 2usize..50,
            (ox, oy) in (-1000i64..1000, -1000i64..1000),
            turn in 0usize..3,
        ) {
            let mut f = vec![0i64, 1];
            while f.len() <= n + 1 {
                f.push(f[f.len() - 1] + f[f.len() - 2]);
            }
            let pt = |x: i64, y: i64| Coord { x: (ox + x) as f64, y: (oy + y) as f64 };
            let mut t = [pt(0, 0), pt(f[n], f[n + 1]), pt(f[n - 1], f[n])];
            t.rotate_left(turn);
            prop_assert_eq!(orient(t[0], t[1], t[2]), robust(t[0], t[1], t[2]));
        }

        /// Off the lattice too: near-collinear points with fractional and large coordinates.
        #[test]
        fn orient_is_the_robust_predicate_on_floats(
            (px, py) in (-1e6..1e6f64, -1e6..1e6f64),
            (dx, dy) in (-1e3..1e3f64, -1e3..1e3f64),
            (s, t) in (-3.0..3.0f64, -3.0..3.0f64),
            e in prop_oneof![Just(0.0), Just(1e-12), Just(-1e-9), -1e-3..1e-3f64],
        ) {
            let p = Coord { x: px, y: py };
            let q = Coord { x: px + s * dx, y: py + s * dy };
            let r = Coord { x: px + t * dx + e, y: py + t * dy };
            prop_assert_eq!(orient(p, q, r), robust(p, q, r));
        }
    }
}
