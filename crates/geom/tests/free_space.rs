//! `FreeSpace` point tests against geo: a point off every edge is free exactly when it is inside
//! the boundary and inside no obstacle.

use geo::{Contains, Coord, LineString, Polygon};
use proptest::prelude::*;
use viaplan_geom::FreeSpace;

fn ring(pts: &[(f64, f64)]) -> LineString<f64> {
    LineString::from(pts.iter().map(|&(x, y)| Coord { x, y }).collect::<Vec<_>>())
}

/// Boxes and triangles on a lattice (touching, overlapping, nested), some with a hole, some two
/// boxes touching at a corner traced as one ring, some staircases of many edges.
fn shapes() -> impl Strategy<Value = Vec<Polygon<f64>>> {
    prop::collection::vec((0i32..30, 0i32..30, 1i32..9, 1i32..9, 0u8..6), 0..25).prop_map(|v| {
        v.into_iter()
            .map(|(x, y, w, h, kind)| {
                let (x, y, w, h) = (f64::from(x), f64::from(y), f64::from(w), f64::from(h));
                match kind {
                    0 => Polygon::new(ring(&[(x, y), (x + w, y), (x + w, y + h), (x, y + h)]), vec![]),
                    1 => Polygon::new(ring(&[(x, y), (x + w, y), (x, y + h)]), vec![]),
                    2 => Polygon::new(ring(&[(x, y + h), (x + w, y + h), (x + w, y)]), vec![]),
                    // In at the shared corner from below, out to the right: the pairing that
                    // gives two wedges of three quarters.
                    4 => Polygon::new(
                        ring(&[
                            (x, y),
                            (x + w, y),
                            (x + w, y + h),
                            (x + 2.0 * w, y + h),
                            (x + 2.0 * w, y + 2.0 * h),
                            (x + w, y + 2.0 * h),
                            (x + w, y + h),
                            (x, y + h),
                        ]),
                        vec![],
                    ),
                    _ if w >= 3.0 && h >= 3.0 => Polygon::new(
                        ring(&[(x, y), (x + w, y), (x + w, y + h), (x, y + h)]),
                        vec![ring(&[
                            (x + 1.0, y + 1.0),
                            (x + w - 1.0, y + 1.0),
                            (x + w - 1.0, y + h - 1.0),
                            (x + 1.0, y + h - 1.0),
                        ])],
                    ),
                    // A staircase of 66 edges: regions this big are tested by a ray through the
                    // edge tree, smaller ones edge by edge.
                    5 => {
                        let (sx, sy) = (w / 32.0, h / 32.0);
                        let mut pts = vec![(x, y), (x + w, y)];
                        for i in 0..32 {
                            let (i, j) = (f64::from(i), f64::from(i + 1));
                            pts.push((x + w - i * sx, y + j * sy));
                            pts.push((x + w - j * sx, y + j * sy));
                        }
                        Polygon::new(ring(&pts), vec![])
                    }
                    _ => Polygon::new(ring(&[(x, y), (x + w, y), (x + w, y + h), (x, y + h)]), vec![]),
                }
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn point_free_agrees_with_geo(
        obstacles in shapes(),
        bounded in any::<bool>(),
        pts in prop::collection::vec((-3.0..40.0f64, -3.0..40.0f64), 40),
    ) {
        let boundary = Polygon::new(ring(&[(1.0, 1.0), (35.0, 1.0), (35.0, 35.0), (1.0, 35.0)]), vec![]);
        let b = [boundary.clone()];
        let fs = FreeSpace::new(&obstacles, bounded.then_some(&b[..]));
        for (x, y) in pts {
            // Off the lattice, so off every edge (edges lie on integer lines or lattice diagonals).
            let (x, y) = (x.floor() + 0.5 + 0.1234 * (x - x.floor() - 0.5), y.floor() + 0.37);
            let p = Coord { x, y };
            let want = obstacles.iter().all(|o| !o.contains(&p)) && (!bounded || boundary.contains(&p));
            prop_assert_eq!(fs.point_free(p), want, "at {:?}", p);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    /// The sector a line from `t` goes on into past a vertex is the sector of the reflected
    /// point `2 apex - t` (exact on a lattice), and `passes_straight` is `passes` to that point.
    #[test]
    fn the_way_on_past_a_vertex_is_the_reflected_direction(
        obstacles in shapes(),
        (tx, ty) in (-5i32..40, -5i32..40),
    ) {
        let fs = FreeSpace::new(&obstacles, None);
        let t = Coord { x: f64::from(tx), y: f64::from(ty) };
        for (i, &apex) in fs.vertices().iter().enumerate() {
            if apex == t {
                continue;
            }
            let cone = fs.vertex_cone(i);
            let beyond = Coord { x: 2.0 * apex.x - t.x, y: 2.0 * apex.y - t.y };
            prop_assert_eq!(cone.free_sector_away(t), cone.free_sector(beyond));
            prop_assert_eq!(cone.passes_straight(t), cone.passes(t, beyond));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    /// Every vertex's cone is free in a direction exactly when the points just off the vertex
    /// that way are free by geo (16 directions off every lattice line and diagonal; lattice
    /// shapes leave nothing else within 1e-3 of a vertex). Rings touching themselves at a
    /// corner included.
    #[test]
    fn vertex_cones_agree_with_geo(obstacles in shapes(), bounded in any::<bool>()) {
        let boundary = Polygon::new(ring(&[(1.0, 1.0), (35.0, 1.0), (35.0, 35.0), (1.0, 35.0)]), vec![]);
        let b = [boundary.clone()];
        let fs = FreeSpace::new(&obstacles, bounded.then_some(&b[..]));
        for (i, &v) in fs.vertices().iter().enumerate() {
            let cone = fs.vertex_cone(i);
            for k in 0..16 {
                let a = f64::from(k) * std::f64::consts::TAU / 16.0 + 0.1;
                let p = Coord { x: v.x + 1e-3 * a.cos(), y: v.y + 1e-3 * a.sin() };
                let want = obstacles.iter().all(|o| !o.contains(&p)) && (!bounded || boundary.contains(&p));
                prop_assert_eq!(cone.free_sector(p).is_some(), want, "at {:?} towards {:?}", v, p);
            }
        }
    }
}
