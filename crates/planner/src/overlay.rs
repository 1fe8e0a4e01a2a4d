//! Query-local convex pseudo-obstacles laid over a prepared planner, so that one query can add
//! obstacles (the car planner's garages) without rebuilding the configuration space.

use geo::Coord;

/// Convex polygons that block only the query that made them. Touching them (running along a
/// side or through a corner) is allowed; entering them is not.
#[derive(Debug, Clone, Default)]
pub(crate) struct Overlay {
    /// Counter-clockwise rings, without the closing point.
    rings: Vec<Vec<Coord<f64>>>,
    /// Tolerance of the side tests, relative to the rings' scale.
    eps: f64,
}

fn cross(o: Coord<f64>, a: Coord<f64>, b: Coord<f64>) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

impl Overlay {
    /// The overlay of convex `rings` (either orientation).
    pub(crate) fn new(rings: &[Vec<Coord<f64>>]) -> Self {
        let mut scale: f64 = 1.0;
        let rings = rings
            .iter()
            .map(|r| {
                let mut r = r.clone();
                if r.len() > 1 && r.first() == r.last() {
                    r.pop();
                }
                let area: f64 = (0..r.len()).map(|i| cross(Coord { x: 0.0, y: 0.0 }, r[i], r[(i + 1) % r.len()])).sum();
                if area < 0.0 {
                    r.reverse();
                }
                for p in &r {
                    scale = scale.max(p.x.abs()).max(p.y.abs());
                }
                r
            })
            .collect();
        Overlay { rings, eps: 1e-12 * scale }
    }

    /// Whether there is nothing to overlay.
    pub(crate) fn is_empty(&self) -> bool {
        self.rings.is_empty()
    }

    /// The counter-clockwise rings.
    pub(crate) fn rings(&self) -> &[Vec<Coord<f64>>] {
        &self.rings
    }

    /// `p` is on the boundary of some ring (a corner or a side).
    pub(crate) fn on_boundary(&self, p: Coord<f64>) -> bool {
        self.rings
            .iter()
            .any(|r| (0..r.len()).any(|i| r[i] == p || viaplan_geom::on_open_segment(r[i], r[(i + 1) % r.len()], p)))
    }

    /// Every corner of every ring.
    pub(crate) fn corners(&self) -> impl Iterator<Item = Coord<f64>> + '_ {
        self.rings.iter().flatten().copied()
    }

    /// `p` is strictly inside some ring.
    pub(crate) fn inside(&self, p: Coord<f64>) -> bool {
        // Exact, as `FreeSpace::cone_with` decides the same question for the cones.
        self.rings.iter().any(|r| (0..r.len()).all(|i| viaplan_geom::orient(r[i], r[(i + 1) % r.len()], p) > 0))
    }

    /// The segment `a`-`b` passes through the inside of some ring.
    pub(crate) fn blocks(&self, a: Coord<f64>, b: Coord<f64>) -> bool {
        self.rings.iter().any(|r| crosses_inside(r, a, b, self.eps))
    }
}

/// Cyrus-Beck: the part of `a`-`b` strictly inside every side of the convex `ring` (by more than
/// `eps`) is not empty.
fn crosses_inside(ring: &[Coord<f64>], a: Coord<f64>, b: Coord<f64>, eps: f64) -> bool {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for i in 0..ring.len() {
        let (p, q) = (ring[i], ring[(i + 1) % ring.len()]);
        // Inside is the left of p->q: f(t) = cross(p, q, a + t (b - a)) > eps.
        let fa = cross(p, q, a) - eps;
        let fb = cross(p, q, b) - eps;
        if fa <= 0.0 && fb <= 0.0 {
            return false;
        }
        if fa <= 0.0 {
            t0 = t0.max(fa / (fa - fb));
        } else if fb <= 0.0 {
            t1 = t1.min(fa / (fa - fb));
        }
        if t0 >= t1 {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(x: f64, y: f64) -> Coord<f64> {
        Coord { x, y }
    }

    #[test]
    fn sides_and_corners_may_be_touched_the_inside_not() {
        // Clockwise on purpose.
        let o = Overlay::new(&[vec![c(0.0, 0.0), c(0.0, 2.0), c(2.0, 2.0), c(2.0, 0.0)]]);
        assert!(o.inside(c(1.0, 1.0)) && !o.inside(c(2.0, 1.0)) && !o.inside(c(3.0, 1.0)));
        assert!(o.blocks(c(-1.0, 1.0), c(3.0, 1.0)));
        assert!(o.blocks(c(1.0, 1.0), c(5.0, 5.0)), "from inside");
        assert!(!o.blocks(c(-1.0, 0.0), c(3.0, 0.0)), "along a side");
        assert!(!o.blocks(c(-1.0, 1.0), c(1.0, 3.0)), "through a corner");
        assert!(!o.blocks(c(3.0, 0.0), c(3.0, 2.0)));
        assert!(o.blocks(c(-1.0, 1.0), c(1.0, 2.5)), "cutting a corner");
    }
}
