//! The obstacle planner's optional behaviours.

use viaplan_map::{Map, Query};
use viaplan_planner::{ObstacleOptions, ObstaclePlanner, Planner, Status};

fn map(text: &str) -> Map {
    Map::from_json_str(text).expect("valid map")
}

const SQUARE: &str = r#"{"boundary": [[0,0],[10,0],[10,10],[0,10]], "obstacles": [[[4,4],[6,4],[6,6],[4,6]]]}"#;

#[test]
fn a_start_inside_an_obstacle_leaves_by_the_shortest_way() {
    let m = map(SQUARE);
    let p =
        ObstaclePlanner::new(&m, &ObstacleOptions { leave_obstacles: true, ..Default::default() }).expect("prepare");
    let r = p.plan(&Query::new([5.5, 5.2], [9.0, 9.0]));
    assert_eq!(r.status, Status::Ok);
    assert_eq!(r.via_points[0].x, 5.5);
    assert_eq!(r.via_points[1], geo::coord! {x: 6.0, y: 5.2});
    assert!((r.length.expect("length") - (0.5 + (9.0f64 + 3.8 * 3.8).sqrt())).abs() < 1e-12);
    // Never into one.
    assert_eq!(p.plan(&Query::new([1.0, 1.0], [5.0, 5.0])).status, Status::GoalNotFree);
    // Off by default.
    let strict = ObstaclePlanner::new(&m, &Default::default()).expect("prepare");
    assert_eq!(strict.plan(&Query::new([5.5, 5.2], [9.0, 9.0])).status, Status::StartNotFree);
}

#[test]
fn critical_angle_pruning_is_faster_but_not_optimal_and_says_so() {
    // A U open to the left; the start is inside it, the goal to its right: the only way out
    // first heads away from the goal.
    let m = map(r#"{"boundary": [[0,0],[20,0],[20,20],[0,20]],
            "obstacles": [[[8,4],[12,4],[12,16],[8,16],[8,14],[11,14],[11,6],[8,6]]]}"#);
    let q = Query::new([10.0, 10.0], [18.0, 10.0]);
    let exact = ObstaclePlanner::new(&m, &Default::default()).expect("prepare").plan(&q);
    assert_eq!(exact.status, Status::Ok);
    assert!(exact.note.is_none());
    let pruned = ObstaclePlanner::new(&m, &ObstacleOptions { critical_angle: Some(60.0), ..Default::default() })
        .expect("prepare")
        .plan(&q);
    assert!(pruned.status == Status::NoPath || pruned.length >= exact.length, "{pruned:?}");
    // On an open map it finds the same path, with the note.
    let open = map(SQUARE);
    let q = Query::new([1.0, 5.0], [9.0, 5.0]);
    let a = ObstaclePlanner::new(&open, &Default::default()).expect("prepare").plan(&q);
    let b = ObstaclePlanner::new(&open, &ObstacleOptions { critical_angle: Some(90.0), ..Default::default() })
        .expect("prepare")
        .plan(&q);
    assert_eq!(a.length, b.length);
    assert!(b.note.is_some_and(|n| n.contains("not guaranteed optimal")));
}

#[test]
fn a_vehicle_grows_the_obstacles() {
    let m = map(&SQUARE.replace("}", r#", "vehicle": {"kind": "omnidirectional", "scaling_width": 1.0}}"#));
    let p = ObstaclePlanner::new(&m, &Default::default()).expect("prepare");
    // (3.5, 5) is free for a point but within 1 of the square.
    assert_eq!(p.plan(&Query::new([3.5, 5.0], [9.0, 5.0])).status, Status::StartNotFree);
    let r = p.plan(&Query::new([1.5, 5.0], [8.5, 5.0]));
    assert_eq!(r.status, Status::Ok);
    // Around the grown square [3, 7]^2, which the dilated boundary [1, 9]^2 leaves room for.
    let want = 2.0 * (1.5f64 * 1.5 + 2.0 * 2.0).sqrt() + 4.0;
    assert!((r.length.expect("length") - want).abs() < 1e-6, "{r:?}");
}

/// A start that sees many corners tries the Euclidean bound first when the planner has
/// landmarks (and starts again with them when that search runs long): the lengths are the same
/// as without landmarks, whichever search answered.
#[test]
fn landmarks_and_the_euclidean_first_try_give_the_same_lengths() {
    // A ring of 640 small squares around an open middle (2,560 corners, most of the inner ones
    // seen from the middle).
    let mut obstacles = Vec::new();
    for k in 0..640 {
        let a = k as f64 * std::f64::consts::TAU / 640.0;
        let (x, y) = (100.0 * a.cos(), 100.0 * a.sin());
        obstacles.push(format!("[[{},{}],[{},{}],[{},{}],[{},{}]]", x, y, x + 0.4, y, x + 0.4, y + 0.4, x, y + 0.4));
    }
    // A cup opening away from the middle, with a field of small squares before it: a goal in
    // the cup is reached around it, after many corners closer in a straight line.
    obstacles.push("[[150,-30],[151,-30],[151,30],[150,30]]".to_string());
    obstacles.push("[[150,30],[190,30],[190,31],[150,31]]".to_string());
    obstacles.push("[[150,-31],[190,-31],[190,-30],[150,-30]]".to_string());
    for i in 0..18 {
        for j in 0..30 {
            let (x, y) = (112.0 + 2.0 * i as f64, -29.0 + 2.0 * j as f64);
            obstacles.push(format!("[[{x},{y}],[{},{y}],[{},{}],[{x},{}]]", x + 0.3, x + 0.3, y + 0.3, y + 0.3));
        }
    }
    let m = map(&format!(r#"{{"obstacles": [{}]}}"#, obstacles.join(",")));
    let with = ObstaclePlanner::new(
        &m,
        &ObstacleOptions { landmark_min_nodes: 0, landmark_min_expanded: 0, ..Default::default() },
    )
    .expect("prepare");
    let without = ObstaclePlanner::new(&m, &ObstacleOptions { landmark_min_nodes: usize::MAX, ..Default::default() })
        .expect("prepare");
    let queries = [
        ([0.3, 0.1], [160.0, 3.0]),
        ([0.3, 0.1], [-150.0, -40.0]),
        ([1.0, -2.0], [60.0, 70.0]),
        ([0.3, 0.1], [140.0, -125.0]),
        ([-5.0, 7.0], [165.0, -10.0]),
        ([0.3, 0.1], [110.0, 0.2]),
        ([0.3, 0.1], [-110.0, 0.25]),
    ];
    let (mut long, mut short) = (0, 0);
    for (s, g) in queries {
        let (a, b) = (with.plan(&Query::new(s, g)), without.plan(&Query::new(s, g)));
        assert_eq!(a.status, Status::Ok, "{s:?} -> {g:?}");
        let (la, lb) = (a.length.expect("length"), b.length.expect("length"));
        assert!((la - lb).abs() <= 1e-9 * lb, "{s:?} -> {g:?}: with landmarks {la}, without {lb}");
        long += usize::from(a.expanded > 256);
        short += usize::from(a.expanded > 1 && a.expanded <= 256);
    }
    // Both ways were taken: some searches ended within the first try, some went on.
    assert!(long > 0 && short > 0, "{long} long, {short} short");
}
