//! Car-like planning: headings through pseudo-obstacles, forward and reverse, statuses.

use geo::Coord;
use viaplan_map::{Direction, Map, Query};
use viaplan_planner::{CarPlanner, Gear, Planner, Status};

/// A street 40 m long with the kerb at y = 0, two parked cars (4.5 x 1.8) with a 6 m gap
/// between them, and our car of 4.0 x 1.8, omroc 2.0, scaling width 1.0 (half its width plus
/// 0.1).
const STREET: &str = r#"{"boundary": [[-20, 0], [30, 0], [30, 12], [-20, 12]],
    "obstacles": [[[0, 0], [4.5, 0], [4.5, 1.8], [0, 1.8]], [[10.5, 0], [15, 0], [15, 1.8], [10.5, 1.8]]],
    "vehicle": {"kind": "steered", "width": 1.8, "length": 4.0, "min_turning_radius": 2.0, "scaling_width": 1.0}}"#;

fn planner() -> CarPlanner {
    CarPlanner::new(&Map::from_json_str(STREET).expect("map"), &Default::default()).expect("prepare")
}

fn q(start: [f64; 2], sh: f64, goal: [f64; 2], gh: f64, dir: Direction) -> Query {
    let mut q = Query::new(start, goal);
    q.start_heading = Some(sh);
    q.goal_heading = Some(gh);
    q.direction = dir;
    q
}

fn along(a: Coord<f64>, b: Coord<f64>, deg: f64) -> bool {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let h = deg.to_radians();
    let (c, s) = (h.cos(), h.sin());
    (dx * s - dy * c).abs() < 1e-9 * dx.hypot(dy).max(1.0) && dx * c + dy * s > 0.0
}

#[test]
fn parks_forward_into_the_kerbside_gap() {
    let r = planner().plan(&q([-12.0, 6.0], 0.0, [7.5, 1.1], 0.0, Direction::Forward));
    assert_eq!(r.status, Status::Ok, "{r:?}");
    let v = &r.via_points;
    assert!(along(v[0], v[1], 0.0), "leaves along the start heading: {v:?}");
    assert!(along(v[v.len() - 2], v[v.len() - 1], 0.0), "arrives along the goal heading: {v:?}");
    assert!(r.segments.iter().all(|s| s.gear == Gear::Forward));
    assert!(r.segments.iter().any(|s| s.kind == "arc"));
    assert_eq!(r.pseudo_obstacles.len(), 2);
}

#[test]
fn parks_in_reverse() {
    // Facing east on the road, backing into the gap so the car ends facing east.
    let r = planner().plan(&q([20.0, 6.0], 0.0, [7.5, 1.1], 0.0, Direction::Reverse));
    assert_eq!(r.status, Status::Ok, "{r:?}");
    let v = &r.via_points;
    // Reverse: the motion runs against the heading at both ends.
    assert!(along(v[0], v[1], 180.0), "{v:?}");
    assert!(along(v[v.len() - 2], v[v.len() - 1], 180.0), "{v:?}");
    assert!(r.segments.iter().all(|s| s.gear == Gear::Reverse));
}

#[test]
fn headings_cost_length() {
    // The same start and goal: a goal heading that faces back needs a detour.
    let p = planner();
    let easy = p.plan(&q([-12.0, 6.0], 0.0, [20.0, 6.0], 0.0, Direction::Forward));
    let back = p.plan(&q([-12.0, 6.0], 0.0, [20.0, 6.0], 180.0, Direction::Forward));
    assert_eq!(easy.status, Status::Ok);
    assert_eq!(back.status, Status::Ok, "{back:?}");
    assert!(back.length > easy.length);
    assert!((easy.length.expect("length") - 32.0).abs() < 1e-9);
}

#[test]
fn blocked_start_heading_and_unreachable_goal_heading() {
    let p = planner();
    // Standing on the grown outline of the parked car, facing it: blocked.
    let r = p.plan(&q([-1.0, 1.0], 0.0, [20.0, 6.0], 0.0, Direction::Forward));
    assert_eq!(r.status, Status::StartHeadingBlocked, "{r:?}");
    // Two metres before it, a car with omroc 2 veers off: not blocked.
    assert_eq!(p.plan(&q([-3.0, 2.0], 0.0, [20.0, 6.0], 0.0, Direction::Forward)).status, Status::Ok);
    // Facing the boundary wall.
    let r = p.plan(&q([-12.0, 10.9995], 90.0, [20.0, 6.0], 0.0, Direction::Forward));
    assert_eq!(r.status, Status::StartHeadingBlocked);
    // Arriving northwards at a goal on the grown outline of a parked car: the approach along
    // the heading comes out of the car.
    let r = p.plan(&q([-12.0, 6.0], 0.0, [2.0, 2.8001], 90.0, Direction::Forward));
    assert_eq!(r.status, Status::GoalHeadingUnreachable, "{r:?}");
    // And the plain statuses still hold.
    assert_eq!(p.plan(&q([2.0, 1.0], 0.0, [20.0, 6.0], 0.0, Direction::Forward)).status, Status::StartNotFree);
    assert_eq!(p.plan(&q([-12.0, 6.0], 0.0, [12.0, 1.0], 0.0, Direction::Forward)).status, Status::GoalNotFree);
}

#[test]
fn a_map_without_a_steered_vehicle_is_refused() {
    let map = Map::from_json_str(r#"{"obstacles": []}"#).expect("map");
    assert!(CarPlanner::new(&map, &Default::default()).is_err());
}

mod curvature {
    use super::*;
    use proptest::prelude::*;

    /// The unit direction of travel at the end (`end`) or the start of a segment.
    fn direction(s: &viaplan_planner::Segment, end: bool) -> (f64, f64) {
        let d = match s.center {
            Some(c) => {
                // Perpendicular to the radius, in the direction of travel.
                let p = if end { s.end } else { s.start };
                let r = (p.x - c.x, p.y - c.y);
                if s.turn == Some("left") { (-r.1, r.0) } else { (r.1, -r.0) }
            }
            None => (s.end.x - s.start.x, s.end.y - s.start.y),
        };
        let n = d.0.hypot(d.1);
        (d.0 / n, d.1 / n)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn arcs_have_the_turning_radius_and_segments_join_tangentially(
            sx in -15.0..-5.0f64, sy in 4.0..10.0f64, sh in 0.0..360.0f64,
            gx in 16.0..28.0f64, gy in 4.0..10.0f64, gh in 0.0..360.0f64, reverse in any::<bool>(),
        ) {
            let p = planner();
            let dir = if reverse { Direction::Reverse } else { Direction::Forward };
            let r = p.plan(&q([sx, sy], sh, [gx, gy], gh, dir));
            if r.status != Status::Ok {
                return Ok(());
            }
            for s in &r.segments {
                if let Some(rad) = s.radius {
                    prop_assert!((rad - 2.0).abs() < 1e-12, "arc radius {rad}");
                }
                prop_assert_eq!(s.gear, if reverse { Gear::Reverse } else { Gear::Forward });
            }
            // Tangent joins, except at corners reported as unrounded (kept sharp).
            let sharp: Vec<Coord<f64>> = r.unrounded.iter().map(|u| u.at).collect();
            for w in r.segments.windows(2) {
                let (a, b) = (direction(&w[0], true), direction(&w[1], false));
                let joined = (a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6;
                let at_sharp = sharp.iter().any(|c| (c.x - w[0].end.x).hypot(c.y - w[0].end.y) < 1e-6);
                prop_assert!(joined || at_sharp, "not tangent at {:?}: {:?} vs {:?}", w[0].end, a, b);
            }
            // The start heading is met unless the start turn was reported.
            if !r.unrounded.iter().any(|u| u.at == r.via_points[0]) {
                let first = r.poses.first().expect("poses");
                let d = (first.2 - sh).rem_euclid(360.0);
                prop_assert!(!(1e-6..=360.0 - 1e-6).contains(&d), "start pose heading {} vs {}", first.2, sh);
            }
            prop_assert_eq!(r.segments.first().map(|s| s.start), Some(r.via_points[0]));
            prop_assert_eq!(r.segments.last().map(|s| s.end), r.via_points.last().copied());
        }
    }
}

#[test]
fn a_turn_that_runs_into_an_obstacle_is_reported() {
    // Facing the top wall 0.5 from the dilated boundary: any turn of radius 2 leaves the work
    // space; the plan still exists (the via-point path is free) but says so.
    let r = planner().plan(&q([-12.0, 10.5], 90.0, [20.0, 6.0], 0.0, Direction::Forward));
    assert_eq!(r.status, Status::Ok, "{r:?}");
    assert!(r.unrounded.iter().any(|u| u.reason == "the turn runs into an obstacle"), "{:?}", r.unrounded);
}
