//! Query-local convex pseudo-obstacles laid over a prepared planner, so that one query can add
//! obstacles (the car planner's garages) without rebuilding the configuration space.

use geo::Coord;

/// Convex polygons that block only the query that made them. Touching them (running along a
/// side or through a corner) is allowed; entering them is not.
#[derive(Debug, Clone, Default)]
pub(crate) struct Overlay {
    /// Counter-clockwise rings, without the closing point.
    rings: Vec<Vec<Coord<f64>>>,
}

fn cross(o: Coord<f64>, a: Coord<f64>, b: Coord<f64>) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

impl Overlay {
    /// The overlay of convex `rings` (either orientation).
    pub(crate) fn new(rings: &[Vec<Coord<f64>>]) -> Self {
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
                r
            })
            .collect();
        Overlay { rings }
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

    /// The segment `a`-`b` passes through the inside of some ring. Exact, as the rebuilt
    /// configuration space would decide it (a ring that overlaps a segment's line by a
    /// rounding error still blocks it: a tolerance here had let a path slide along an obstacle's
    /// side through a ring whose corner poked into it by 4e-16).
    pub(crate) fn blocks(&self, a: Coord<f64>, b: Coord<f64>) -> bool {
        self.rings.iter().any(|r| crosses_inside(r, a, b))
    }
}

/// The closed segment `a`-`b` meets the inside of the convex counter-clockwise `ring`: no
/// line separates them, neither a side's (both ends on its closed outer side) nor the
/// segment's own (every corner on one closed side of it). These are the only lines that can
/// separate a segment from a convex polygon (the separating axis theorem); every test is an
/// exact orientation.
fn crosses_inside(ring: &[Coord<f64>], a: Coord<f64>, b: Coord<f64>) -> bool {
    use viaplan_geom::orient;
    let n = ring.len();
    if n < 3 {
        return false;
    }
    if a == b {
        return (0..n).all(|i| orient(ring[i], ring[(i + 1) % n], a) > 0);
    }
    if (0..n).any(|i| orient(ring[i], ring[(i + 1) % n], a) <= 0 && orient(ring[i], ring[(i + 1) % n], b) <= 0) {
        return false;
    }
    let (mut left, mut right) = (false, false);
    for &v in ring {
        match orient(a, b, v) {
            o if o > 0 => left = true,
            o if o < 0 => right = true,
            _ => {}
        }
    }
    left && right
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
        // A bar turned by 60 degrees whose corner pokes 4e-16 past the line x = 3: a segment
        // along that line crosses its inside (the overlay property test found it, where the
        // rebuilt configuration space blocked the segment and the overlay let it through).
        let bar = Overlay::new(&[vec![
            c(1.0, 1.0),
            c(3.0000000000000004, 4.464101615137754),
            c(2.1339745962155616, 4.964101615137754),
            c(0.1339745962155614, 1.5),
        ]]);
        assert!(bar.blocks(c(3.0, 6.0), c(3.0, 3.0)));
        assert!(!bar.blocks(c(3.0, 6.0), c(3.0, 4.5)));
    }
}
