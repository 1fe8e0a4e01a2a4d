//! Car-like planning: headings, one-gear and mixed-gear plans, statuses, and the drive checked
//! against oracles that share none of the planner's code (dense footprints with geo).

use geo::{Contains, Coord, Intersects, LineString, Polygon};
use viaplan_map::{Direction, Map, Query};
use viaplan_planner::{CarPlanner, Gear, PlanResult, Planner, Segment, Status};

/// A street 50 m long with the kerb at y = 0 and two parked cars (4.5 x 1.8) with a 9 m gap
/// between them (x = 4.5 to 13.5); our car is 4.0 x 1.8 with omroc 2.0 at the rear axle, 0.8
/// ahead of its rear, and scaling width 1.0.
const STREET: &str = r#"{"boundary": [[-20, 0], [30, 0], [30, 12], [-20, 12]],
    "obstacles": [[[0, 0], [4.5, 0], [4.5, 1.8], [0, 1.8]], [[13.5, 0], [18, 0], [18, 1.8], [13.5, 1.8]]],
    "vehicle": {"kind": "steered", "width": 1.8, "length": 4.0, "min_turning_radius": 2.0,
                "scaling_width": 1.0, "rear_overhang": 0.8}}"#;

/// The parked position in the gap: the car centred in it, 0.2 from the kerb, facing east.
const PARKED: [f64; 2] = [7.8, 1.1];

/// Perpendicular bays: two parked cars (1.8 x 4.5) nose to the kerb with a 2.6 m bay between.
const BAYS: &str = r#"{"boundary": [[-20, 0], [30, 0], [30, 14], [-20, 14]],
    "obstacles": [[[0, 0], [1.8, 0], [1.8, 4.5], [0, 4.5]], [[4.4, 0], [6.2, 0], [6.2, 4.5], [4.4, 4.5]]],
    "vehicle": {"kind": "steered", "width": 1.8, "length": 4.0, "min_turning_radius": 2.0,
                "scaling_width": 1.0, "rear_overhang": 0.8}}"#;

fn map(json: &str) -> Map {
    Map::from_json_str(json).expect("map")
}

fn planner(json: &str) -> CarPlanner {
    CarPlanner::new(&map(json), &Default::default()).expect("prepare")
}

fn q(start: [f64; 2], sh: f64, goal: [f64; 2], gh: f64, dir: Direction) -> Query {
    let mut q = Query::new(start, goal);
    q.start_heading = Some(sh);
    q.goal_heading = Some(gh);
    q.direction = dir;
    q
}

/// The footprint at `(x, y)` facing `deg`, from the map's vehicle (written out again here).
fn footprint(map: &Map, x: f64, y: f64, deg: f64) -> Polygon<f64> {
    let v = map.vehicle.expect("vehicle");
    let rear = v.rear_overhang.unwrap_or(v.length / 2.0);
    let (s, c) = deg.to_radians().sin_cos();
    let at = |u: f64, w: f64| Coord { x: x + u * c - w * s, y: y + u * s + w * c };
    let (f, b, h) = (v.length - rear, -rear, v.width / 2.0);
    Polygon::new(LineString::from(vec![at(f, h), at(b, h), at(b, -h), at(f, -h)]), vec![])
}

/// Position and vehicle heading (degrees) `t` along a segment, from its own fields.
fn along(s: &Segment, t: f64) -> (f64, f64, f64) {
    let flip = if s.gear == Gear::Reverse { 180.0 } else { 0.0 };
    match (s.center, s.radius) {
        (Some(c), Some(r)) => {
            let a0 = (s.start.y - c.y).atan2(s.start.x - c.x);
            let ccw = s.turn == Some("left");
            let a = if ccw { a0 + t / r } else { a0 - t / r };
            let motion = if ccw { a + std::f64::consts::FRAC_PI_2 } else { a - std::f64::consts::FRAC_PI_2 };
            (c.x + r * a.cos(), c.y + r * a.sin(), motion.to_degrees() + flip)
        }
        _ => {
            let (dx, dy) = (s.end.x - s.start.x, s.end.y - s.start.y);
            let n = dx.hypot(dy);
            (s.start.x + t * dx / n, s.start.y + t * dy / n, dy.atan2(dx).to_degrees() + flip)
        }
    }
}

fn same_angle(a: f64, b: f64, tol: f64) -> bool {
    let d = (a - b).rem_euclid(360.0);
    d < tol || d > 360.0 - tol
}

/// Every invariant a found car-like plan must keep, checked from the result alone.
fn check_drive(map: &Map, query: &Query, r: &PlanResult, omroc: f64) -> Result<(), String> {
    let segs = &r.segments;
    let first = segs.first().ok_or("no segments")?;
    let last = segs.last().ok_or("no segments")?;
    if first.start != query.start || last.end != query.goal {
        return Err(format!("drive runs {:?} to {:?}", first.start, last.end));
    }
    for s in segs {
        if let Some(rad) = s.radius
            && rad < omroc - 1e-12
        {
            return Err(format!("arc radius {rad} below omroc"));
        }
        if query.direction == Direction::Forward && s.gear != Gear::Forward
            || query.direction == Direction::Reverse && s.gear != Gear::Reverse
        {
            return Err(format!("a {:?} segment in a {:?} plan", s.gear, query.direction));
        }
    }
    // Joins: the position and the vehicle's heading are continuous everywhere; the gear changes
    // exactly at the declared cusps.
    let mut cusps = Vec::new();
    for w in segs.windows(2) {
        let (a, b) = (along(&w[0], w[0].length), along(&w[1], 0.0));
        if (a.0 - b.0).hypot(a.1 - b.1) > 1e-6 || !same_angle(a.2, b.2, 1e-6) {
            return Err(format!("not tangent at {:?}: heading {} then {}", w[0].end, a.2, b.2));
        }
        if w[0].gear != w[1].gear {
            cusps.push(w[0].end);
        }
    }
    if cusps != r.cusps {
        return Err(format!("cusps {:?} declared, {:?} driven", r.cusps, cusps));
    }
    // Headings met at both ends.
    let (h0, h1) = (along(first, 0.0).2, along(last, last.length).2);
    if let Some(h) = query.start_heading
        && !same_angle(h0, h, 1e-6)
    {
        return Err(format!("leaves at {h0}, not {h}"));
    }
    if let Some(h) = query.goal_heading
        && !same_angle(h1, h, 1e-6)
    {
        return Err(format!("arrives at {h1}, not {h}"));
    }
    // The footprint along the drive, every 2 cm and at every pose reported, stays inside the
    // work space and off every original obstacle.
    let boundary = map.boundary.as_ref().ok_or("boundary")?;
    let mut poses: Vec<(f64, f64, f64)> = r.poses.iter().map(|p| (p.0, p.1, p.2)).collect();
    for s in segs {
        let n = (s.length / 0.02).ceil() as usize;
        poses.extend((0..=n).map(|i| along(s, s.length * i as f64 / n as f64)));
    }
    for (x, y, h) in poses {
        let fp = footprint(map, x, y, h);
        if !boundary.contains(&fp) {
            return Err(format!("footprint at ({x}, {y}, {h}) leaves the work space"));
        }
        if let Some(i) = map.obstacles.iter().position(|o| o.polygon.intersects(&fp)) {
            return Err(format!("footprint at ({x}, {y}, {h}) overlaps obstacle {i}"));
        }
    }
    let driven: f64 = segs.iter().map(|s| s.length).sum();
    if (driven - r.length.unwrap_or(f64::NAN)).abs() > 1e-9 * driven.max(1.0) {
        return Err(format!("length {:?} but {driven} driven", r.length));
    }
    Ok(())
}

#[test]
fn reverses_into_the_kerbside_gap_in_one_gear() {
    // Facing east on the road past the gap, backing in so the car ends facing east.
    let m = map(STREET);
    let query = q([24.0, 6.0], 0.0, PARKED, 0.0, Direction::Reverse);
    let r = planner(STREET).plan(&query);
    assert_eq!(r.status, Status::Ok, "{r:?}");
    check_drive(&m, &query, &r, 2.0).expect("a feasible, clear drive");
    assert!(r.segments.iter().all(|s| s.gear == Gear::Reverse) && r.cusps.is_empty());
    assert!(r.segments.iter().any(|s| s.kind == "arc"));
    assert_eq!(r.pseudo_obstacles.len(), 2);
}

#[test]
fn forward_into_the_kerbside_gap_is_blocked_and_mixed_gears_park() {
    // Forward only, the leading front corner would cross the kerb or a parked car on every
    // approach: a 9 m gap is far too short to descend at under 4 degrees. The planner says so.
    let m = map(STREET);
    let p = planner(STREET);
    let forward = q([-12.0, 6.0], 0.0, PARKED, 0.0, Direction::Forward);
    assert_eq!(p.plan(&forward).status, Status::CurveBlocked);
    // Allowed to change gear, the car drives past and backs in, or turns and reverses.
    let mixed = Query { direction: Direction::Mixed, ..forward };
    let r = p.plan(&mixed);
    assert_eq!(r.status, Status::Ok, "{r:?}");
    check_drive(&m, &mixed, &r, 2.0).expect("a feasible, clear drive");
    assert!(!r.cusps.is_empty(), "{r:?}");
    assert!(r.segments.iter().any(|s| s.gear == Gear::Forward) && r.segments.iter().any(|s| s.gear == Gear::Reverse));
    // A cusp costs one turning radius on top of the length.
    let cost = r.cost.expect("cost");
    assert!((cost - r.length.expect("length") - 2.0 * r.cusps.len() as f64).abs() < 1e-9);
}

#[test]
fn noses_into_and_backs_into_a_perpendicular_bay() {
    let m = map(BAYS);
    let p = planner(BAYS);
    // Nose in: the car's front stops 0.3 from the kerb, the axle 3.2 behind it.
    let nose = q([-12.0, 8.0], 0.0, [3.1, 3.5], -90.0, Direction::Forward);
    let r = p.plan(&nose);
    assert_eq!(r.status, Status::Ok, "{r:?}");
    check_drive(&m, &nose, &r, 2.0).expect("a feasible, clear drive");
    // Back in, facing the street at the end.
    let back = q([-12.0, 8.0], 180.0, [3.1, 1.3], 90.0, Direction::Reverse);
    let r = p.plan(&back);
    assert_eq!(r.status, Status::Ok, "{r:?}");
    check_drive(&m, &back, &r, 2.0).expect("a feasible, clear drive");
}

#[test]
fn a_goal_garage_facing_the_wrong_way_is_reached_by_reversing_then_driving_forward() {
    // The goal faces west but the car comes from the west facing east: one gear needs a loop,
    // mixed gears a three-point turn, and the plan says where the gear changes.
    let m = map(STREET);
    let p = planner(STREET);
    let one = p.plan(&q([-12.0, 6.0], 0.0, [-4.0, 6.0], 180.0, Direction::Forward));
    let query = q([-12.0, 6.0], 0.0, [-4.0, 6.0], 180.0, Direction::Mixed);
    let mixed = p.plan(&query);
    assert_eq!(one.status, Status::Ok, "{one:?}");
    assert_eq!(mixed.status, Status::Ok, "{mixed:?}");
    check_drive(&m, &query, &mixed, 2.0).expect("a feasible, clear drive");
    assert!(!mixed.cusps.is_empty());
    assert!(mixed.cost < one.cost, "{:?} vs {:?}", mixed.cost, one.cost);
}

#[test]
fn headings_cost_length() {
    // The same start and goal: a goal heading that faces back needs a detour.
    let p = planner(STREET);
    let easy = p.plan(&q([-12.0, 6.0], 0.0, [20.0, 6.0], 0.0, Direction::Forward));
    let back = p.plan(&q([-12.0, 6.0], 0.0, [20.0, 6.0], 180.0, Direction::Forward));
    assert_eq!(easy.status, Status::Ok);
    assert_eq!(back.status, Status::Ok, "{back:?}");
    assert!(back.length > easy.length);
    assert!((easy.length.expect("length") - 32.0).abs() < 1e-9);
}

#[test]
fn every_status() {
    let p = planner(STREET);
    // Standing on the grown outline of the parked car, facing it: blocked.
    let r = p.plan(&q([-1.0, 1.0], 0.0, [20.0, 6.0], 0.0, Direction::Forward));
    assert_eq!(r.status, Status::StartHeadingBlocked, "{r:?}");
    // Four metres before it, a car with omroc 2 veers off: not blocked.
    assert_eq!(p.plan(&q([-5.0, 2.0], 0.0, [20.0, 6.0], 0.0, Direction::Forward)).status, Status::Ok);
    // Facing the boundary wall.
    let r = p.plan(&q([-12.0, 10.9995], 90.0, [20.0, 6.0], 0.0, Direction::Forward));
    assert_eq!(r.status, Status::StartHeadingBlocked);
    // Arriving northwards at a goal on the grown outline of a parked car: the approach along
    // the heading comes out of the car.
    let r = p.plan(&q([-12.0, 6.0], 0.0, [2.0, 2.8001], 90.0, Direction::Forward));
    assert_eq!(r.status, Status::GoalHeadingUnreachable, "{r:?}");
    // The plain statuses: a start inside a grown car, a goal inside the other.
    assert_eq!(p.plan(&q([2.0, 1.0], 0.0, [20.0, 6.0], 0.0, Direction::Forward)).status, Status::StartNotFree);
    assert_eq!(p.plan(&q([-12.0, 6.0], 0.0, [15.0, 1.0], 0.0, Direction::Forward)).status, Status::GoalNotFree);
    // A free reference point whose footprint overlaps a parked car is not a free start: the
    // nose, 3.2 ahead of the axle at (-3, 2), is over the car at x = 0.
    assert_eq!(p.plan(&q([-3.0, 2.0], 0.0, [20.0, 6.0], 0.0, Direction::Forward)).status, Status::StartNotFree);
    // A free guide that no turn of radius 2 can follow with the footprint clear: the result
    // names the guide point the drive could not get past.
    let r = p.plan(&q([-12.0, 6.0], 0.0, PARKED, 0.0, Direction::Forward));
    assert_eq!(r.status, Status::CurveBlocked);
    let at = r.blocked_at.expect("blocked_at");
    assert!(r.via_points.contains(&at), "{at:?} not on the guide {:?}", r.via_points);
    // And no path at all: a wall across the street.
    let walled = STREET.replace(r#""obstacles": ["#, r#""obstacles": [[[-8, 0], [-7, 0], [-7, 12], [-8, 12]], "#);
    let r = planner(&walled).plan(&q([-12.0, 6.0], 0.0, [20.0, 6.0], 0.0, Direction::Mixed));
    assert_eq!(r.status, Status::NoPath, "{r:?}");
}

#[test]
fn plans_are_the_same_on_every_run_and_in_parallel() {
    let p = planner(STREET);
    let queries: Vec<Query> = [Direction::Forward, Direction::Reverse, Direction::Mixed]
        .into_iter()
        .flat_map(|d| {
            [
                q([-12.0, 6.0], 0.0, PARKED, 0.0, d),
                q([24.0, 6.0], 0.0, PARKED, 0.0, d),
                q([-12.0, 6.0], 90.0, [20.0, 8.0], 270.0, d),
            ]
        })
        .collect();
    let strip = |mut r: PlanResult| {
        r.seconds = 0.0;
        r
    };
    let once: Vec<PlanResult> = queries.iter().map(|q| strip(p.plan(q))).collect();
    let again: Vec<PlanResult> = queries.iter().map(|q| strip(p.plan(q))).collect();
    let parallel: Vec<PlanResult> = p.plan_all(&queries).into_iter().map(strip).collect();
    assert_eq!(once, again);
    assert_eq!(once, parallel);
    assert!(once.iter().filter(|r| r.status == Status::Ok).count() >= 6);
}

#[test]
fn a_map_without_a_steered_vehicle_is_refused() {
    let map = Map::from_json_str(r#"{"obstacles": []}"#).expect("map");
    assert!(CarPlanner::new(&map, &Default::default()).is_err());
}

#[test]
fn bad_vehicle_input_is_named() {
    let bad = STREET.replace(r#""rear_overhang": 0.8"#, r#""rear_overhang": 5.0"#);
    let e = Map::from_json_str(&bad).expect_err("overhang longer than the car").to_string();
    assert!(e.contains("rear_overhang 5 is not between 0 and the length 4"), "{e}");
    let bad = r#"{"obstacles": [], "queries": [{"start": [0, 0], "goal": [1, 1], "direction": "sideways"}]}"#;
    let e = Map::from_json_str(bad).expect_err("direction").to_string();
    assert!(e.contains("direction \"sideways\" is not forward, reverse or mixed"), "{e}");
}

mod drives {
    use super::*;
    use proptest::prelude::*;

    fn direction(k: u8) -> Direction {
        [Direction::Forward, Direction::Reverse, Direction::Mixed][k as usize % 3]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// Arcs of the turning radius, tangent joins with the gear changing only at declared
        /// cusps, headings met, and the footprint never on an obstacle or outside the work
        /// space: on the street, between random poses, in every gear mode.
        #[test]
        fn every_found_drive_is_feasible_and_clear(
            sx in -16.0..-4.0f64, sy in 3.5..9.5f64, sh in 0.0..360.0f64,
            gx in 19.0..26.0f64, gy in 3.5..9.5f64, gh in 0.0..360.0f64, k in 0u8..3,
        ) {
            let query = q([sx, sy], sh, [gx, gy], gh, direction(k));
            let r = planner(STREET).plan(&query);
            prop_assume!(r.status == Status::Ok);
            if let Err(e) = check_drive(&map(STREET), &query, &r, 2.0) {
                prop_assert!(false, "{}", e);
            }
        }
    }

    /// The same invariants on random maps of up to eight boxes, some touching or overlapping.
    fn boxes() -> impl Strategy<Value = String> {
        prop::collection::vec((0i32..36, 0i32..26, 1i32..7, 1i32..7), 0..8).prop_map(|b| {
            let obstacles: Vec<String> = b
                .iter()
                .map(|&(x, y, w, h)| {
                    format!("[[{x}, {y}], [{}, {y}], [{}, {}], [{x}, {}]]", x + w, x + w, y + h, y + h)
                })
                .collect();
            format!(
                r#"{{"boundary": [[0, 0], [40, 0], [40, 30], [0, 30]], "obstacles": [{}],
                "vehicle": {{"kind": "steered", "width": 1.8, "length": 4.0, "min_turning_radius": 2.0,
                             "scaling_width": 1.0, "rear_overhang": 0.8}}}}"#,
                obstacles.join(", ")
            )
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(40))]
        #[test]
        fn drives_on_random_maps_are_feasible_and_clear(
            json in boxes(),
            sx in 3.0..37.0f64, sy in 3.0..27.0f64, sh in 0.0..360.0f64,
            gx in 3.0..37.0f64, gy in 3.0..27.0f64, gh in 0.0..360.0f64, k in 0u8..3,
        ) {
            let m = map(&json);
            let query = q([sx, sy], sh, [gx, gy], gh, direction(k));
            let r = CarPlanner::new(&m, &Default::default()).expect("prepare").plan(&query);
            prop_assume!(r.status == Status::Ok);
            if let Err(e) = check_drive(&m, &query, &r, 2.0) {
                prop_assert!(false, "{}", e);
            }
        }
    }

    /// The same invariants on a fixed spread of 60 queries around the parked cars, where at
    /// least three quarters must be found (so the property above is not vacuous), and every
    /// mixed-gear one with a free goal. 52 are; the other eight start facing a wall or the kerb
    /// too closely to turn in their one gear, or put the goal's footprint on a parked car.
    #[test]
    fn most_queries_around_the_parked_cars_are_driven() {
        let (m, p) = (map(STREET), planner(STREET));
        let mut found = 0;
        let mut n = 0;
        for i in 0..60u32 {
            let f = |k: u32| ((i * 7919 + k * 104_729) % 1000) as f64 / 1000.0;
            let query = q(
                [-16.0 + 12.0 * f(1), 3.5 + 6.0 * f(2)],
                360.0 * f(3),
                [-2.0 + 28.0 * f(4), 3.5 + 6.0 * f(5)],
                360.0 * f(6),
                direction((i % 3) as u8),
            );
            let r = p.plan(&query);
            n += 1;
            if r.status == Status::Ok {
                found += 1;
                check_drive(&m, &query, &r, 2.0).unwrap_or_else(|e| panic!("query {i} {query:?}: {e}"));
            } else {
                // Free to change gear, the car can always shuffle out of a tight start.
                assert!(query.direction != Direction::Mixed || r.status == Status::GoalNotFree, "query {i}: {r:?}");
            }
        }
        assert!(4 * found >= 3 * n, "{found} of {n} found");
    }
}

#[test]
fn reverse_driving_and_cusps_can_cost_more() {
    use viaplan_planner::CarOptions;
    let m = map(STREET);
    let query = q([-12.0, 6.0], 0.0, PARKED, 0.0, Direction::Mixed);
    let reversed =
        |r: &PlanResult| -> f64 { r.segments.iter().filter(|s| s.gear == Gear::Reverse).map(|s| s.length).sum() };
    let plain = planner(STREET).plan(&query);
    let options = CarOptions { reverse_factor: 3.0, cusp_cost: 2.0, ..CarOptions::default() };
    let dear = CarPlanner::with_options(&m, &Default::default(), options).expect("prepare").plan(&query);
    assert_eq!(dear.status, Status::Ok, "{dear:?}");
    check_drive(&m, &query, &dear, 2.0).expect("a feasible, clear drive");
    // The cost is forward metres, three times the reverse ones, and 2 radii (4 m) per cusp.
    let forward: f64 = dear.segments.iter().filter(|s| s.gear == Gear::Forward).map(|s| s.length).sum();
    let want = forward + 3.0 * reversed(&dear) + 4.0 * dear.cusps.len() as f64;
    assert!((dear.cost.expect("cost") - want).abs() < 1e-9 * want, "{:?} vs {want}", dear.cost);
    assert!(reversed(&dear) <= reversed(&plain) + 1e-9);
    // Settings that would break the search are refused, by name.
    for bad in [
        CarOptions { reverse_factor: 0.5, ..CarOptions::default() },
        CarOptions { cusp_cost: -1.0, ..CarOptions::default() },
        CarOptions { pose_step: 0.0, ..CarOptions::default() },
    ] {
        let e = CarPlanner::with_options(&m, &Default::default(), bad).expect_err("refused").to_string();
        assert!(e.contains("must be"), "{e}");
    }
}

#[test]
fn start_and_goal_close_together() {
    let (m, p) = (map(STREET), planner(STREET));
    // Already there: nothing to drive, one pose.
    let r = p.plan(&q([-10.0, 6.0], 0.0, [-10.0, 6.0], 360.0, Direction::Forward));
    assert_eq!((r.status, r.length, r.poses.len()), (Status::Ok, Some(0.0), 1), "{r:?}");
    // Turning round on the spot: a loop in one gear, a three-point turn with mixed gears.
    for dir in [Direction::Forward, Direction::Mixed] {
        let query = q([-10.0, 6.0], 0.0, [-10.0, 6.0], 180.0, dir);
        let r = p.plan(&query);
        assert_eq!(r.status, Status::Ok, "{dir:?}: {r:?}");
        check_drive(&m, &query, &r, 2.0).expect("a feasible, clear drive");
        assert_eq!(r.cusps.is_empty(), dir == Direction::Forward);
    }
    // A goal 1 mm behind the reverse motion lies in the start's garage: the garages say nothing
    // then, and the answer comes from the drive (no reverse-only loop fits between the kerb and
    // the far side), not a blocked heading.
    let r = p.plan(&q([-10.0, 6.0], 0.0, [-9.999, 6.0], 0.0, Direction::Reverse));
    assert_eq!(r.status, Status::CurveBlocked, "{r:?}");
    // With mixed gears it is a short shuffle.
    let query = q([-10.0, 6.0], 0.0, [-9.999, 6.0], 0.0, Direction::Mixed);
    let r = p.plan(&query);
    assert_eq!(r.status, Status::Ok, "{r:?}");
    check_drive(&m, &query, &r, 2.0).expect("a feasible, clear drive");
}
