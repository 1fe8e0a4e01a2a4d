//! The merged roads + obstacles planner.

use geo::{Coord, LineString, Polygon};
use proptest::prelude::*;
use viaplan_map::{Map, Obstacle, Query, Road};
use viaplan_planner::{LegKind, MergedPlanner, ObstaclePlanner, Planner, RoadsOptions, RoadsPlanner, Status};

fn opts(factor: f64) -> RoadsOptions {
    RoadsOptions { off_road_factor: factor, ..Default::default() }
}

/// A road at y = 30 with nodes every 10 m, a wall below it between start and goal.
fn wall_and_road() -> Map {
    Map::from_json_str(
        r#"{"boundary": [[0,0],[100,0],[100,60],[0,60]],
            "obstacles": [[[49,0],[51,0],[51,25],[49,25]]],
            "roads": [[[0,30],[10,30],[20,30],[30,30],[40,30],[50,30],[60,30],[70,30],[80,30],[90,30],[100,30]]]}"#,
    )
    .expect("map")
}

#[test]
fn merged_is_cheaper_than_either_planner_alone() {
    let map = wall_and_road();
    let q = Query::new([5.0, 5.0], [95.0, 5.0]);
    let merged = MergedPlanner::new(&map, &Default::default(), &opts(2.0)).expect("prepare").plan(&q);
    let roads = RoadsPlanner::new(&map, &opts(2.0)).expect("prepare").plan(&q);
    let obstacle = ObstaclePlanner::new(&map, &Default::default()).expect("prepare").plan(&q);
    let (m, r, o) =
        (merged.cost.expect("merged"), roads.cost.expect("roads"), 2.0 * obstacle.length.expect("obstacle"));
    // Off-road to the road node (20, 30), along the road to (80, 30), off-road to the goal.
    let want = 4.0 * (15f64 * 15.0 + 25.0 * 25.0).sqrt() + 60.0;
    assert!((m - want).abs() < 1e-9, "{m} {want}");
    assert!(m < r && m < o, "merged {m}, roads {r}, obstacles {o}");
    assert_eq!(r, 190.0);
    let kinds: Vec<LegKind> = merged.legs.iter().map(|l| l.kind).collect();
    assert_eq!(kinds, [LegKind::OffRoad, LegKind::Road, LegKind::OffRoad]);
}

#[test]
fn without_a_wall_in_the_way_open_ground_wins() {
    // Factor 1.1 and a road far away: straight across.
    let map = Map::from_json_str(r#"{"roads": [[[0,100],[100,100]]]}"#).expect("map");
    let r = MergedPlanner::new(&map, &Default::default(), &opts(1.1))
        .expect("prepare")
        .plan(&Query::new([0.0, 0.0], [50.0, 0.0]));
    assert_eq!(r.status, Status::Ok);
    assert!((r.cost.expect("cost") - 55.0).abs() < 1e-9);
    assert_eq!(r.legs.len(), 1);
}

fn scene() -> impl Strategy<Value = (Map, Query, f64)> {
    let rects = prop::collection::vec((0i32..16, 0i32..16, 1i32..4, 1i32..4), 0..6);
    let roads = prop::collection::vec((prop::collection::vec((0i32..20, 0i32..20), 2..4), any::<bool>()), 1..4);
    (rects, roads, (0i32..20, 0i32..20, 0i32..20, 0i32..20), 1.0..3.0f64).prop_map(|(rects, roads, (a, b, c, d), f)| {
        let obstacles = rects
            .into_iter()
            .map(|(x, y, w, h)| {
                let (x, y, w, h) = (x as f64, y as f64, w as f64, h as f64);
                let ring =
                    vec![Coord { x, y }, Coord { x: x + w, y }, Coord { x: x + w, y: y + h }, Coord { x, y: y + h }];
                Obstacle::polygon(Polygon::new(LineString::from(ring), vec![]))
            })
            .collect();
        let roads = roads
            .into_iter()
            .filter_map(|(pts, oneway)| {
                let mut points: Vec<Coord<f64>> =
                    pts.into_iter().map(|(x, y)| Coord { x: x as f64 + 0.5, y: y as f64 + 0.5 }).collect();
                points.dedup();
                (points.len() >= 2).then_some(Road { points, oneway, ..Road::default() })
            })
            .collect();
        let map = Map { obstacles, roads, ..Map::default() };
        (map, Query::new([a as f64 + 0.25, b as f64 + 0.25], [c as f64 + 0.25, d as f64 + 0.25]), f)
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]
    #[test]
    fn merged_is_never_worse_than_either_planner((map, q, f) in scene()) {
        prop_assume!(!map.roads.is_empty());
        let merged = MergedPlanner::new(&map, &Default::default(), &opts(f)).expect("prepare").plan(&q);
        let roads = RoadsPlanner::new(&map, &opts(f)).expect("prepare").plan(&q);
        let obstacle = ObstaclePlanner::new(&map, &Default::default()).expect("prepare").plan(&q);
        prop_assert_eq!(merged.status == Status::Ok, obstacle.status == Status::Ok || roads.status == Status::Ok);
        if let Some(m) = merged.cost {
            if let Some(r) = roads.cost {
                prop_assert!(m <= r * (1.0 + 1e-9), "merged {m} > roads {r}");
            }
            if let Some(o) = obstacle.length {
                prop_assert!(m <= f * o * (1.0 + 1e-9), "merged {m} > obstacles {}", f * o);
            }
            // Its cost is what its legs say.
            let legs: f64 = merged.legs.iter().map(|l| if l.kind == LegKind::Road { l.length } else { f * l.length }).sum();
            prop_assert!((legs - m).abs() <= 1e-9 * m.max(1.0), "legs {legs} vs cost {m}");
        }
    }
}
