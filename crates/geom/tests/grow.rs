//! Growing and dilation invariants, on polygons built valid by construction.

use geo::{Coord, Distance, Euclidean, LineString, Polygon, Relate};
use proptest::prelude::*;
use viaplan_geom::{ConfigSpace, FreeSpace, GeomError, dilate_boundary, grow_obstacle};

/// A star-shaped polygon (simple by construction): sorted angles with every gap below 0.9 pi
/// (a wider gap lets an edge pass the centre and cross others, as `gen_env.py` knows), radii in
/// [0.3, 1] x r.
fn star() -> impl Strategy<Value = Polygon<f64>> {
    (3usize..12, 1.0..5.0f64, -20.0..20.0f64, -20.0..20.0f64).prop_flat_map(|(k, r, cx, cy)| {
        let gaps_ok = |v: &Vec<(f64, f64)>| {
            let total: f64 = v.iter().map(|p| p.0).sum();
            v.iter().all(|p| p.0 / total * std::f64::consts::TAU < 0.9 * std::f64::consts::PI)
        };
        prop::collection::vec((0.05..1.0f64, 0.3..1.0f64), k)
            .prop_filter("angular gaps below 0.9 pi", gaps_ok)
            .prop_map(move |v| {
                let total: f64 = v.iter().map(|p| p.0).sum();
                let mut a = 0.0;
                let pts: Vec<Coord<f64>> = v
                    .iter()
                    .map(|&(w, rr)| {
                        a += w / total * std::f64::consts::TAU;
                        Coord { x: cx + r * rr * a.cos(), y: cy + r * rr * a.sin() }
                    })
                    .collect();
                Polygon::new(LineString::from(pts), vec![])
            })
    })
}

proptest! {
    #[test]
    fn grown_polygon_contains_the_original_and_keeps_its_distance(p in star(), rs in 0.05..2.0f64) {
        let grown = grow_obstacle(&p, rs);
        prop_assert!(!grown.0.is_empty());
        prop_assert!(grown.relate(&p).is_covers(), "grown does not cover the original");
        // Every original vertex is at least rs (minus snapping) from the grown boundary.
        for g in &grown.0 {
            for c in &p.exterior().0 {
                let d = Euclidean.distance(&geo::Point::from(*c), g.exterior());
                prop_assert!(d >= rs * (1.0 - 1e-6) - 1e-9, "vertex {:?} only {} from the grown boundary", c, d);
            }
        }
    }

    #[test]
    fn dilated_boundary_lies_inside_and_keeps_its_distance(rs in 0.05..2.0f64) {
        let b = Polygon::new(LineString::from(vec![(0.0, 0.0), (10.0, 0.0), (10.0, 6.0), (4.0, 6.0), (4.0, 10.0), (0.0, 10.0)]), vec![]);
        let d = dilate_boundary(&b, rs);
        prop_assert!(b.relate(&d).is_covers());
        for part in &d.0 {
            for c in &part.exterior().0 {
                let dist = Euclidean.distance(&geo::Point::from(*c), b.exterior());
                prop_assert!(dist >= rs * (1.0 - 1e-6) - 1e-9);
            }
        }
    }
}

#[test]
fn square_grows_into_a_square() {
    let sq = Polygon::new(LineString::from(vec![(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]), vec![]);
    let g = grow_obstacle(&sq, 0.5);
    assert_eq!(g.0.len(), 1);
    let mut xs: Vec<(f64, f64)> = g.0[0].exterior().0.iter().map(|c| (c.x, c.y)).collect();
    xs.pop();
    xs.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    assert_eq!(xs, vec![(-0.5, -0.5), (-0.5, 2.5), (2.5, -0.5), (2.5, 2.5)]);
}

#[test]
fn acute_corners_are_clipped_beyond_rs() {
    // A 11.3 degree spike: clipped at 2 rs from the corner, two vertices instead of one.
    let tri = Polygon::new(LineString::from(vec![(0.0, 0.0), (10.0, 0.0), (10.0, 2.0)]), vec![]);
    let g = grow_obstacle(&tri, 1.0);
    assert_eq!(g.0[0].exterior().0.len() - 1, 5);
    let leftmost = g.0[0].exterior().0.iter().map(|c| c.x).fold(f64::INFINITY, f64::min);
    assert!(leftmost < -1.8 && leftmost > -2.1, "{leftmost}");
    let corner = geo::Point::new(0.0, 0.0);
    let d = Euclidean.distance(&corner, g.0[0].exterior());
    assert!(d >= 1.0 - 1e-6, "{d}");
}

#[test]
fn a_work_space_narrower_than_the_vehicle_is_an_error() {
    let b = Polygon::new(LineString::from(vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]), vec![]);
    assert_eq!(ConfigSpace::new(&[], Some(&b), 0.6).err(), Some(GeomError::BoundaryCollapsed { scaling_width: 0.6 }));
    assert!(matches!(ConfigSpace::new(&[], Some(&b), f64::NAN), Err(GeomError::BadScalingWidth { .. })));
}

#[test]
fn cones_see_zero_width_gaps() {
    let sq = |x0: f64, y0: f64, x1: f64, y1: f64| {
        Polygon::new(LineString::from(vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)]), vec![])
    };
    let c = |x: f64, y: f64| Coord { x, y };
    // Two squares sharing the edge x = 4: a point on it is not free; the edge is no passage.
    let fs = FreeSpace::new(&[sq(2.0, 2.0, 4.0, 6.0), sq(4.0, 2.0, 6.0, 6.0)], None);
    assert!(!fs.point_free(c(4.0, 4.0)));
    assert!(fs.point_free(c(4.0, 6.0)));
    assert!(!fs.segment_free(c(4.0, 1.0), &fs.cone_at(c(4.0, 1.0)), c(4.0, 7.0), &fs.cone_at(c(4.0, 7.0))));
    // An obstacle lying along the boundary closes the border behind it.
    let b = sq(0.0, 0.0, 10.0, 10.0);
    let fs = FreeSpace::new(&[sq(3.0, 0.0, 5.0, 2.0)], Some(std::slice::from_ref(&b)));
    let (p, q) = (c(1.0, 0.0), c(7.0, 0.0));
    assert!(!fs.segment_free(p, &fs.cone_at(p), q, &fs.cone_at(q)));
    let (p, q) = (c(1.0, 2.0), c(7.0, 2.0));
    assert!(fs.segment_free(p, &fs.cone_at(p), q, &fs.cone_at(q)), "sliding along the top edge is free");
    assert!(!fs.point_free(c(11.0, 5.0)), "outside the boundary");
}
