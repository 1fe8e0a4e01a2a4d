//! Rankin & Crane's corner clearance (Table 1) and the steering checks.

use geo::{LineString, Polygon};
use std::f64::consts::FRAC_PI_2;
use viaplan_geom::{SteeringWarning, corner_clearance, grow_obstacle, scaling_width_for_clearance, steering_warnings};

fn r2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// The clearance measured on the geometry instead of the formula: a right-angle corner at the
/// origin (obstacle in the third quadrant), lanes of half-width rs along both edges, the
/// vehicle's centre on the arc of radius omroc tangent to both lane centre-lines; the smallest
/// distance from the corner to the arc, minus half the width, sampled finely.
fn measured(width: f64, omroc: f64, rs: f64) -> f64 {
    // Lane centre-lines y = rs (along the top edge, x < 0) and x = rs (along the right edge,
    // y < 0); the arc turning around the corner has its centre at (rs - omroc, rs - omroc).
    let c = (rs - omroc, rs - omroc);
    let mut best = f64::INFINITY;
    for i in 0..=100_000 {
        let a = FRAC_PI_2 * i as f64 / 100_000.0;
        let p = (c.0 + omroc * a.cos(), c.1 + omroc * a.sin());
        best = best.min(p.0.hypot(p.1));
    }
    best - 0.5 * width
}

#[test]
fn table_1_of_the_paper() {
    // Width 4.0, omroc 12.5, a right-angle corner: lane width 2 rs, clearance cc.
    let (w, r) = (4.0, 12.5);
    for (rs, lane, cc) in [(6.0, 12.0, 1.31), (7.0, 14.0, 2.72)] {
        assert_eq!(2.0 * rs, lane);
        assert_eq!(r2(corner_clearance(w, r, rs, FRAC_PI_2)), cc);
        assert!((measured(w, r, rs) - corner_clearance(w, r, rs, FRAC_PI_2)).abs() < 1e-6);
    }
    // The paper prints 2.93 for rs 7.7. The formula, and the geometry it comes from, give 3.71;
    // 2.93 would need rs = 7.15 (or an inner angle of 78.7 degrees). The printed value is a
    // misprint; the formula reproduces the other rows exactly.
    let cc = corner_clearance(w, r, 7.7, FRAC_PI_2);
    assert_eq!(r2(cc), 3.71);
    assert!((measured(w, r, 7.7) - cc).abs() < 1e-6);
    assert_eq!(r2(scaling_width_for_clearance(w, r, 2.93, FRAC_PI_2)), 7.15);
}

#[test]
fn solving_for_the_scaling_width_inverts_the_clearance() {
    for cc in [0.0, 0.5, 1.31, 2.72] {
        for deg in [90.0f64, 120.0, 150.0] {
            let a = deg.to_radians();
            let rs = scaling_width_for_clearance(4.0, 12.5, cc, a);
            assert!((corner_clearance(4.0, 12.5, rs, a) - cc).abs() < 1e-12);
        }
    }
}

#[test]
fn sharp_corners_and_short_sides_are_reported() {
    // A 60-degree spike and a square.
    let spike = Polygon::new(LineString::from(vec![(0.0, 0.0), (10.0, 0.0), (5.0, 8.66)]), vec![]);
    let square = Polygon::new(LineString::from(vec![(20.0, 0.0), (22.0, 0.0), (22.0, 2.0), (20.0, 2.0)]), vec![]);
    let obstacles = [spike, square];
    let grown: Vec<Polygon<f64>> = obstacles.iter().flat_map(|o| grow_obstacle(o, 1.0).0).collect();
    let w = steering_warnings(&obstacles, &grown, 2.0, 1.0);
    let sharp: Vec<_> = w.iter().filter(|x| matches!(x, SteeringWarning::SharpCorner { .. })).collect();
    assert_eq!(sharp.len(), 3, "{w:?}");
    assert!(sharp[0].to_string().starts_with("obstacle 0, vertex 0: convex corner of 60.0 degrees"));
    // The grown square is 4 x 4; minlen = (2 - 1)(csc 45 + csc 45) = 2.83: no short side. With
    // omroc 5, minlen = 4 x 2.83 = 11.3: all four sides are short.
    assert!(!w.iter().any(|x| matches!(x, SteeringWarning::ShortSide { obstacle: 1, .. })));
    let w = steering_warnings(&obstacles[1..], &grown[1..], 5.0, 1.0);
    assert_eq!(w.iter().filter(|x| matches!(x, SteeringWarning::ShortSide { .. })).count(), 4, "{w:?}");
    assert!(w[0].to_string().contains("grown obstacle 0, side 0: 4.000 long, the turns at its ends need 11.314"));
}
