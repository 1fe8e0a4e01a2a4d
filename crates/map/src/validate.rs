//! Ring and polygon checks: finite, enough distinct vertices, area, simplicity.

use crate::Problem;
use geo::{Coord, LineString, Polygon};
use viaplan_geom::{SegmentContact, orient, segment_contact, signed_area2};

/// Cleans one ring read from a file: drops a closing repeat and consecutive duplicates, drops
/// vertices that lie exactly on the straight line between their neighbours, and checks that at
/// least 3 distinct vertices remain and that the ring encloses area. Problems go to `problems`
/// under the name `at`; returns `None` when the ring is unusable.
pub(crate) fn clean_ring(raw: &[Coord<f64>], at: &str, problems: &mut Vec<Problem>) -> Option<Vec<Coord<f64>>> {
    let mut pts: Vec<Coord<f64>> = Vec::with_capacity(raw.len());
    for &c in raw {
        if pts.last() != Some(&c) {
            pts.push(c);
        }
    }
    while pts.len() > 1 && pts.first() == pts.last() {
        pts.pop();
    }
    let mut distinct = pts.clone();
    distinct.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    distinct.dedup();
    if distinct.len() < 3 {
        problems.push(Problem::new(at, format!("has {} distinct vertices, needs at least 3", distinct.len())));
        return None;
    }
    // Drop straight-through vertices (exactly collinear and between their neighbours); a
    // vertex where the ring folds back on itself stays, and the simplicity check reports it.
    let mut changed = true;
    while changed && pts.len() > 3 {
        changed = false;
        let n = pts.len();
        let mut keep = Vec::with_capacity(n);
        for i in 0..n {
            let (a, b, c) = (pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n]);
            let straight = orient(a, b, c) == 0 && (b.x - a.x) * (c.x - b.x) + (b.y - a.y) * (c.y - b.y) > 0.0;
            keep.push(!straight);
        }
        if keep.iter().any(|k| !k) && keep.iter().filter(|k| **k).count() >= 3 {
            pts = pts.iter().zip(&keep).filter(|(_, k)| **k).map(|(p, _)| *p).collect();
            changed = true;
        }
    }
    if signed_area2(&pts) == 0.0 && pts.windows(3).all(|w| orient(w[0], w[1], w[2]) == 0) {
        problems.push(Problem::new(at, "encloses no area (all vertices are collinear)"));
        return None;
    }
    Some(pts)
}

/// Reports every place where the rings of one polygon cross, overlap, or a ring touches itself.
/// Different rings of the polygon may touch at a single shared vertex (as OGC allows).
/// `names[i]` names ring `i` in messages. Runs in O(n log n + k) with an x-sorted sweep.
pub(crate) fn check_simple(rings: &[Vec<Coord<f64>>], names: &[String], problems: &mut Vec<Problem>) -> bool {
    struct E {
        ring: usize,
        idx: usize,
        a: Coord<f64>,
        b: Coord<f64>,
        x0: f64,
        x1: f64,
    }
    let mut edges = Vec::new();
    for (r, ring) in rings.iter().enumerate() {
        let n = ring.len();
        for i in 0..n {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            edges.push(E { ring: r, idx: i, a, b, x0: a.x.min(b.x), x1: a.x.max(b.x) });
        }
    }
    edges.sort_by(|p, q| p.x0.total_cmp(&q.x0));
    let mut ok = true;
    let mut reported = 0usize;
    for i in 0..edges.len() {
        let e = &edges[i];
        let (ey0, ey1) = (e.a.y.min(e.b.y), e.a.y.max(e.b.y));
        for f in &edges[i + 1..] {
            if f.x0 > e.x1 {
                break;
            }
            if f.a.y.max(f.b.y) < ey0 || f.a.y.min(f.b.y) > ey1 {
                continue;
            }
            let contact = segment_contact(e.a, e.b, f.a, f.b);
            let bad = match contact {
                SegmentContact::Disjoint => false,
                SegmentContact::Other => true,
                SegmentContact::SharedEndpoint => {
                    if e.ring != f.ring {
                        false
                    } else {
                        let n = rings[e.ring].len();
                        let adjacent = (e.idx + 1) % n == f.idx || (f.idx + 1) % n == e.idx;
                        !adjacent
                    }
                }
            };
            if bad {
                ok = false;
                if reported < 5 {
                    let (ea, fa) = (e.idx.min(f.idx), e.idx.max(f.idx));
                    let m = meeting_point(e.a, e.b, f.a, f.b);
                    let what = if e.ring == f.ring {
                        format!("is self-intersecting: edge {ea} and edge {fa} meet near ({}, {})", m.x, m.y)
                    } else {
                        format!("{} and {} intersect near ({}, {})", names[e.ring], names[f.ring], m.x, m.y)
                    };
                    let at = if e.ring == f.ring { names[e.ring].clone() } else { String::new() };
                    problems.push(Problem::new(at, what));
                }
                reported += 1;
            }
        }
    }
    if reported > 5 {
        problems.push(Problem::new(names[0].clone(), format!("{} more intersections not listed", reported - 5)));
    }
    ok
}

/// Where segments `a b` and `c d` (known to meet) meet: their crossing point, or for segments
/// that overlap or touch, the first point of one on the other. Rounded to 6 significant
/// digits for the message, since it is computed in floating point.
fn meeting_point(a: Coord<f64>, b: Coord<f64>, c: Coord<f64>, d: Coord<f64>) -> Coord<f64> {
    use geo::line_intersection::{LineIntersection, line_intersection};
    let round = |v: f64| if v == 0.0 { 0.0 } else { format!("{v:.6e}").parse().unwrap_or(v) };
    let p = match line_intersection(geo::Line::new(a, b), geo::Line::new(c, d)) {
        Some(LineIntersection::SinglePoint { intersection, .. }) => intersection,
        Some(LineIntersection::Collinear { intersection }) => intersection.start,
        None => c,
    };
    Coord { x: round(p.x), y: round(p.y) }
}

/// Builds a validated polygon from cleaned rings (exterior first), oriented CCW with CW holes.
/// Holes must lie inside the exterior.
pub(crate) fn build_polygon(
    rings: Vec<Vec<Coord<f64>>>,
    at: &str,
    problems: &mut Vec<Problem>,
) -> Option<Polygon<f64>> {
    let names: Vec<String> =
        (0..rings.len()).map(|i| if i == 0 { at.to_string() } else { format!("{at}, hole {}", i - 1) }).collect();
    if !check_simple(&rings, &names, problems) {
        return None;
    }
    let mut it = rings.into_iter();
    let mut ext = it.next()?;
    if signed_area2(&ext) < 0.0 {
        ext.reverse();
    }
    let mut holes = Vec::new();
    for (h, mut hole) in it.enumerate() {
        // A hole must lie inside the exterior: with no crossings, one vertex not on the
        // exterior decides.
        let inside = hole.iter().find_map(|&p| point_in_ring(p, &ext));
        if inside == Some(false) {
            problems.push(Problem::new(format!("{at}, hole {h}"), "lies outside the polygon's exterior ring"));
            return None;
        }
        if signed_area2(&hole) > 0.0 {
            hole.reverse();
        }
        holes.push(LineString::from(hole));
    }
    Some(Polygon::new(LineString::from(ext), holes))
}

/// Exact even-odd test: `Some(true)` strictly inside, `Some(false)` strictly outside, `None` on
/// the ring.
pub(crate) fn point_in_ring(p: Coord<f64>, ring: &[Coord<f64>]) -> Option<bool> {
    let n = ring.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        if viaplan_geom::on_open_segment(a, b, p) || p == a {
            return None;
        }
        if (a.y > p.y) != (b.y > p.y) {
            // Does the edge cross the ray to +x? Exact via orientation.
            let o = orient(a, b, p);
            let crosses = if b.y > a.y { o > 0 } else { o < 0 };
            if crosses {
                inside = !inside;
            }
        }
    }
    Some(inside)
}
