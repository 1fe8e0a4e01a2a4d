//! The vehicle's rectangular footprint and continuous collision checks of its sweep along
//! straight pieces and arcs against the original (not grown) obstacles and boundary.

use crate::{Maneuver, Piece, Pose};
use geo::{Coord, Polygon};
use rstar::primitives::{GeomWithData, Line};
use rstar::{AABB, RTree};
use std::f64::consts::{PI, TAU};

/// A rectangle `length` long and `width` wide, its long side along the heading, reaching `rear`
/// behind the reference point (the pose's position) and `length - rear` ahead of it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Footprint {
    /// Along the heading.
    pub length: f64,
    /// Across the heading.
    pub width: f64,
    /// Behind the reference point.
    pub rear: f64,
}

impl Footprint {
    /// A footprint centred on the reference point.
    pub fn centred(length: f64, width: f64) -> Self {
        Footprint { length, width, rear: 0.5 * length }
    }

    /// The corners at `pose`, counter-clockwise from the front left.
    pub fn corners(&self, pose: Pose) -> [Coord<f64>; 4] {
        let (s, c) = pose.heading.sin_cos();
        let (front, back, hw) = (self.length - self.rear, -self.rear, 0.5 * self.width);
        let at = |u: f64, w: f64| Coord { x: pose.x + u * c - w * s, y: pose.y + u * s + w * c };
        [at(front, hw), at(back, hw), at(back, -hw), at(front, -hw)]
    }
}

type Edge = GeomWithData<Line<[f64; 2]>, u32>;

/// The obstacle and boundary edges a footprint must never touch, indexed for sweeps.
///
/// The checks are continuous, not sampled: a straight piece sweeps one rectangle, and an arc is
/// clear when no footprint corner's circle crosses an edge and no edge end's circle (relative to
/// the turning vehicle) crosses a footprint side. Contacts count as collisions, with a margin of
/// `1e-9` of the map's scale, so a clear answer is never wrong.
///
/// ```
/// use geo::polygon;
/// use viaplan_geom::{Footprint, FootprintChecker, Maneuver, Piece, Pose, Steer};
/// let wall = polygon![(x: 5.0, y: -5.0), (x: 6.0, y: -5.0), (x: 6.0, y: 5.0), (x: 5.0, y: 5.0)];
/// let check = FootprintChecker::new(&[wall], None, Footprint::centred(2.0, 1.0));
/// let drive = |l: f64| Maneuver::new(1.0, &[Piece { steer: Steer::Straight, length: l }]);
/// assert!(check.maneuver_clear(Pose::new(0.0, 0.0, 0.0), &drive(3.9)));
/// assert!(!check.maneuver_clear(Pose::new(0.0, 0.0, 0.0), &drive(4.1)));
/// ```
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FootprintChecker {
    footprint: Footprint,
    tree: RTree<Edge>,
    eps: f64,
}

impl FootprintChecker {
    /// Indexes the edges of `obstacles` and of every ring of `boundary`.
    pub fn new(obstacles: &[Polygon<f64>], boundary: Option<&Polygon<f64>>, footprint: Footprint) -> Self {
        let mut edges = Vec::new();
        let mut scale: f64 = footprint.length.max(footprint.width);
        for (i, p) in obstacles.iter().chain(boundary).enumerate() {
            for ring in std::iter::once(p.exterior()).chain(p.interiors()) {
                for l in ring.lines() {
                    scale = scale.max(l.start.x.abs()).max(l.start.y.abs());
                    edges.push(Edge::new(Line::new([l.start.x, l.start.y], [l.end.x, l.end.y]), i as u32));
                }
            }
        }
        FootprintChecker { footprint, tree: RTree::bulk_load(edges), eps: 1e-9 * scale }
    }

    /// The footprint checked.
    pub fn footprint(&self) -> Footprint {
        self.footprint
    }

    fn edges_near(&self, lo: Coord<f64>, hi: Coord<f64>) -> impl Iterator<Item = (Coord<f64>, Coord<f64>)> + '_ {
        let e = self.eps;
        self.tree.locate_in_envelope_intersecting(&AABB::from_corners([lo.x - e, lo.y - e], [hi.x + e, hi.y + e])).map(
            |g| {
                let l = g.geom();
                (Coord { x: l.from[0], y: l.from[1] }, Coord { x: l.to[0], y: l.to[1] })
            },
        )
    }

    /// No edge touches the rectangle from `back` to `front` (metres along `pose`'s heading from
    /// its reference point), of the footprint's width.
    fn strip_clear(&self, pose: Pose, back: f64, front: f64) -> bool {
        let (s, c) = pose.heading.sin_cos();
        let hw = 0.5 * self.footprint.width + self.eps;
        let (back, front) = (back - self.eps, front + self.eps);
        let at = |u: f64, w: f64| Coord { x: pose.x + u * c - w * s, y: pose.y + u * s + w * c };
        let pts = [at(front, hw), at(back, hw), at(back, -hw), at(front, -hw)];
        let lo = Coord {
            x: pts.iter().map(|p| p.x).fold(f64::INFINITY, f64::min),
            y: pts.iter().map(|p| p.y).fold(f64::INFINITY, f64::min),
        };
        let hi = Coord {
            x: pts.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max),
            y: pts.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max),
        };
        // In the strip's frame the rectangle is [back, front] x [-hw, hw]: clip each edge.
        let local = |p: Coord<f64>| {
            let (dx, dy) = (p.x - pose.x, p.y - pose.y);
            (dx * c + dy * s, -dx * s + dy * c)
        };
        self.edges_near(lo, hi).all(|(a, b)| !segment_meets_box(local(a), local(b), (back, front), (-hw, hw)))
    }

    /// The footprint at `pose` touches nothing.
    pub fn pose_clear(&self, pose: Pose) -> bool {
        let f = self.footprint;
        self.strip_clear(pose, -f.rear, f.length - f.rear)
    }

    /// Driving `piece` from `from` (radius `r` for arcs) sweeps nothing; `from` must be clear.
    pub fn piece_clear(&self, from: Pose, piece: &Piece, r: f64) -> bool {
        let (back, front) = (-self.footprint.rear, self.footprint.length - self.footprint.rear);
        let Some(c) = piece.center(from, r) else {
            let (back, front) =
                if piece.length >= 0.0 { (back, front + piece.length) } else { (back + piece.length, front) };
            return self.strip_clear(from, back, front);
        };
        let dtheta = piece.turn(r);
        let corners = self.footprint.corners(from);
        let reach = corners.iter().map(|p| norm(p.x - c.x, p.y - c.y)).fold(0.0, f64::max) + self.eps;
        let (lo, hi) = (Coord { x: c.x - reach, y: c.y - reach }, Coord { x: c.x + reach, y: c.y + reach });
        let (sd, cd) = dtheta.sin_cos();
        // The arc a point `p` sweeps about `c` while turning by `d` (sine and cosine given).
        let arc = |p: Coord<f64>, d: f64, (s, co): (f64, f64)| {
            let (dx, dy) = (p.x - c.x, p.y - c.y);
            let rho = norm(dx, dy);
            let u = if rho > 0.0 { (dx / rho, dy / rho) } else { (1.0, 0.0) };
            let v = (u.0 * co - u.1 * s, u.0 * s + u.1 * co);
            let (start, end) = if d >= 0.0 { (u, v) } else { (v, u) };
            Arc { c, rho, start, end, len: d.abs() }
        };
        for (a, b) in self.edges_near(lo, hi) {
            // A corner of the footprint runs into the edge ...
            if corners.iter().any(|&p| arc(p, dtheta, (sd, cd)).meets(a, b, self.eps)) {
                return false;
            }
            // ... or an end of the edge runs into a side of the footprint (seen from the vehicle,
            // the end turns the other way).
            for q in [a, b] {
                let arc = arc(q, -dtheta, (-sd, cd));
                if (0..4).any(|k| arc.meets(corners[k], corners[(k + 1) % 4], self.eps)) {
                    return false;
                }
            }
        }
        true
    }

    /// The whole manoeuvre from `from`, its start pose included, touches nothing.
    pub fn maneuver_clear(&self, from: Pose, m: &Maneuver) -> bool {
        if !self.pose_clear(from) {
            return false;
        }
        let mut p = from;
        for piece in m.pieces() {
            if !self.piece_clear(p, piece, m.radius()) {
                return false;
            }
            p = piece.advance(p, m.radius(), piece.length);
        }
        true
    }
}

/// The arc of the circle about `c` with radius `rho` from the unit direction `start`
/// counter-clockwise over `len` radians to `end`.
struct Arc {
    c: Coord<f64>,
    rho: f64,
    start: (f64, f64),
    end: (f64, f64),
    len: f64,
}

impl Arc {
    /// Whether the direction `(px, py)` (not unit) from the centre lies on the arc, widened by
    /// the angle `tol`.
    fn covers(&self, px: f64, py: f64, tol: f64) -> bool {
        if self.len >= TAU - tol {
            return true;
        }
        let n = norm(px, py);
        if n == 0.0 {
            return true;
        }
        let (s, e) = (self.start, self.end);
        let cs = (s.0 * py - s.1 * px) / n;
        let ce = (px * e.1 - py * e.0) / n;
        if self.len <= PI {
            // Inside the convex wedge from start to end (and not at its antipode).
            let (bx, by) = (s.0 + e.0, s.1 + e.1);
            let bn = norm(bx, by);
            let front = if bn > 1e-12 { (px * bx + py * by) / (n * bn) } else { (-s.1 * px + s.0 * py) / n };
            cs >= -tol && ce >= -tol && front >= -tol
        } else {
            // Outside the open wedge from end to start, which is convex.
            !(ce < -tol && cs < -tol)
        }
    }

    /// Whether the arc meets the segment `a`-`b`, within `eps`.
    fn meets(&self, a: Coord<f64>, b: Coord<f64>, eps: f64) -> bool {
        let (c, rho) = (self.c, self.rho);
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        let (fx, fy) = (a.x - c.x, a.y - c.y);
        let qa = dx * dx + dy * dy;
        if qa == 0.0 {
            return false;
        }
        let tol = eps / rho.max(eps);
        // |f + t d| = rho, widened by eps on both sides: the band rho - eps .. rho + eps.
        let qb = 2.0 * (fx * dx + fy * dy);
        for r in [rho - eps, rho + eps] {
            let qc = fx * fx + fy * fy - r * r;
            let disc = qb * qb - 4.0 * qa * qc;
            if disc < 0.0 {
                continue;
            }
            let sq = disc.sqrt();
            for t in [(-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa)] {
                if (0.0..=1.0).contains(&t) && self.covers(fx + t * dx, fy + t * dy, tol) {
                    return true;
                }
            }
        }
        // The segment's ends inside the band (a segment wholly within eps of the circle).
        let near = |px: f64, py: f64| (norm(px, py) - rho).abs() <= eps;
        (near(fx, fy) && self.covers(fx, fy, tol)) || (near(fx + dx, fy + dy) && self.covers(fx + dx, fy + dy, tol))
    }
}

/// The length of `(x, y)` (map-sized values: no overflow for hypot to guard against).
#[inline]
fn norm(x: f64, y: f64) -> f64 {
    (x * x + y * y).sqrt()
}

/// Whether the segment `a`-`b` meets the closed box `[u0, u1] x [w0, w1]` (Liang-Barsky).
fn segment_meets_box(a: (f64, f64), b: (f64, f64), (u0, u1): (f64, f64), (w0, w1): (f64, f64)) -> bool {
    let (du, dw) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-du, a.0 - u0), (du, u1 - a.0), (-dw, a.1 - w0), (dw, w1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Steer;
    use geo::polygon;
    use std::f64::consts::FRAC_PI_2;

    fn checker() -> FootprintChecker {
        // A post at (3, 3) to (3.2, 3.2).
        let post = polygon![(x: 3.0, y: 3.0), (x: 3.2, y: 3.0), (x: 3.2, y: 3.2), (x: 3.0, y: 3.2)];
        FootprintChecker::new(&[post], None, Footprint::centred(2.0, 1.0))
    }

    #[test]
    fn the_body_swinging_round_hits_a_post() {
        // Turning left about (0, 3) with radius 3 ends with the car on the post.
        let c = checker();
        let quarter = Piece { steer: Steer::Left, length: 3.0 * FRAC_PI_2 };
        assert!(!c.piece_clear(Pose::new(0.0, 0.0, 0.0), &quarter, 3.0));
        // Turning right instead goes away from it.
        let right = Piece { steer: Steer::Right, length: 3.0 * FRAC_PI_2 };
        assert!(c.piece_clear(Pose::new(0.0, 0.0, 0.0), &right, 3.0));
    }

    #[test]
    fn a_post_the_corners_miss_is_caught_by_the_side() {
        // Turning left about (0, 3) the top side sweeps radii 2.5 to 2.69 near its middle; a small
        // post at radius 2.55 is passed by no corner (their circles have radii 2.69 and 3.64).
        let (x, y) = (2.55 * (-70f64).to_radians().cos(), 3.0 + 2.55 * (-70f64).to_radians().sin());
        let e = 0.005;
        let post = polygon![(x: x - e, y: y - e), (x: x + e, y: y - e), (x: x + e, y: y + e), (x: x - e, y: y + e)];
        let c = FootprintChecker::new(&[post], None, Footprint::centred(2.0, 1.0));
        assert!(c.pose_clear(Pose::new(0.0, 0.0, 0.0)));
        let turn = Piece { steer: Steer::Left, length: 3.0 * 20f64.to_radians() };
        assert!(!c.piece_clear(Pose::new(0.0, 0.0, 0.0), &turn, 3.0));
        // Reversing (turning the other way round) keeps it outside.
        let back = Piece { steer: Steer::Left, length: -3.0 * 20f64.to_radians() };
        assert!(c.piece_clear(Pose::new(0.0, 0.0, 0.0), &back, 3.0));
    }

    #[test]
    fn straight_pieces_sweep_their_rectangle_both_ways() {
        let c = checker();
        let drive = |l| Piece { steer: Steer::Straight, length: l };
        assert!(c.piece_clear(Pose::new(0.0, 3.1, 0.0), &drive(1.9), 1.0));
        assert!(!c.piece_clear(Pose::new(0.0, 3.1, 0.0), &drive(2.1), 1.0));
        assert!(!c.piece_clear(Pose::new(6.0, 3.1, 0.0), &drive(-1.9), 1.0));
        assert!(c.piece_clear(Pose::new(6.0, 3.1, 0.0), &drive(-1.7), 1.0));
    }

    mod oracle {
        use super::*;
        use geo::{Intersects, LineString};
        use proptest::prelude::*;

        fn square(x: f64, y: f64, h: f64) -> Polygon<f64> {
            polygon![(x: x - h, y: y - h), (x: x + h, y: y - h), (x: x + h, y: y + h), (x: x - h, y: y + h)]
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(300))]
            /// Against dense sampling with geo's `Intersects`: a sampled collision is a real one,
            /// so the checker must see it; and a clear answer must agree with every sample.
            #[test]
            fn sweeps_agree_with_dense_sampling(
                posts in proptest::collection::vec((-6.0..6.0f64, -6.0..6.0f64, 0.05..0.8f64), 1..5),
                h in -3.2..3.2f64, steer in 0..3usize, len in -6.0..6.0f64, r in 0.5..3.0f64, rear in 0.0..2.0f64,
            ) {
                let obstacles: Vec<Polygon<f64>> = posts.iter().map(|&(x, y, s)| square(x, y, s)).collect();
                let fp = Footprint { length: 2.0, width: 1.0, rear };
                let c = FootprintChecker::new(&obstacles, None, fp);
                let from = Pose::new(0.0, 0.0, h);
                prop_assume!(c.pose_clear(from));
                let piece = Piece { steer: [Steer::Left, Steer::Straight, Steer::Right][steer], length: len };
                let clear = c.piece_clear(from, &piece, r);
                let n = 2000;
                let hit = (0..=n).any(|i| {
                    let p = piece.advance(from, r, len * i as f64 / n as f64);
                    let ring = Polygon::new(LineString::from(fp.corners(p).to_vec()), vec![]);
                    obstacles.iter().any(|o| o.intersects(&ring))
                });
                prop_assert!(!(clear && hit), "said clear, but a sampled pose collides");
            }
        }
    }
}
