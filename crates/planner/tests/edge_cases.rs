//! The peers' degenerate cases (`../shared/peers/edge_cases.py`, copied to `fixtures/edge`),
//! with the answers under viaplan's convention: closed free space, zero-width gaps closed.
//! Values without a closed form were checked against the peers' brute-force reference.

use viaplan_map::Map;
use viaplan_planner::{ObstacleOptions, ObstaclePlanner, Planner, Status, Visibility};

const S2: f64 = std::f64::consts::SQRT_2;

fn plan(case: &str, visibility: Visibility) -> Vec<(Status, Option<f64>)> {
    let path = format!("{}/../../fixtures/edge/{case}.json", env!("CARGO_MANIFEST_DIR"));
    let map = Map::from_path(&path).expect("fixture");
    let p = ObstaclePlanner::new(&map, &ObstacleOptions { visibility, ..Default::default() }).expect("prepare");
    p.plan_all(&map.queries).into_iter().map(|r| (r.status, r.length)).collect()
}

fn check(case: &str, want: &[(Status, Option<f64>)]) {
    for vis in [Visibility::Precomputed, Visibility::OnDemand] {
        let got = plan(case, vis);
        assert_eq!(got.len(), want.len(), "{case}");
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert_eq!(g.0, w.0, "{case} query {i} ({vis:?})");
            match (g.1, w.1) {
                (Some(a), Some(b)) => {
                    assert!((a - b).abs() <= 1e-9 * b.max(1.0), "{case} query {i} ({vis:?}): {a} != {b}")
                }
                (a, b) => assert_eq!(a, b, "{case} query {i}"),
            }
        }
    }
}

const OK: Status = Status::Ok;

#[test]
fn touch_vertex_does_not_squeeze_through_the_shared_corner() {
    check("touch_vertex", &[(OK, Some(4.0 + 2.0 * S2))]);
}

#[test]
fn share_edge_never_runs_along_the_shared_edge() {
    let l = 4.0 + 2.0 * 5f64.sqrt();
    check("share_edge", &[(OK, Some(l)), (OK, Some(l))]);
}

#[test]
fn overlap_goes_around_the_union() {
    check("overlap", &[(OK, Some(12.165525060596439)), (OK, Some(8.246211251235321))]);
}

#[test]
fn collinear_grazing() {
    check("collinear", &[(OK, Some(18.0)), (OK, Some(18.0)), (OK, Some(18.10293407795794))]);
}

#[test]
fn concave_boundary_bends_at_its_reflex_corners() {
    let l = (2f64 * 2.0 + 7.0 * 7.0).sqrt() * 2.0 + 2.0;
    check("concave_boundary", &[(OK, Some(l))]);
}

#[test]
fn enclosed_goals_have_no_path() {
    let none = [(Status::NoPath, None), (Status::NoPath, None)];
    check("unreachable", &none);
    check("unreachable_overlap", &none);
}

#[test]
fn start_or_goal_inside_an_obstacle() {
    check("start_inside_obstacle", &[(Status::StartNotFree, None), (Status::GoalNotFree, None)]);
}

#[test]
fn points_on_vertices_and_edges() {
    let q2 = 2.0 * 10f64.sqrt() + 2.0;
    check("on_vertex_and_edge", &[(OK, Some(4.0)), (OK, Some(4.0)), (OK, Some(q2))]);
}

#[test]
fn start_equal_to_goal() {
    check("start_eq_goal", &[(OK, Some(0.0))]);
}

#[test]
fn unbounded_plane() {
    check("no_boundary", &[(OK, Some(2.0 * S2 + 2.0)), (OK, Some(4.754135216376082))]);
}

#[test]
fn huge_and_shifted_coordinates() {
    let q2 = 2.0 * 10f64.sqrt() + 2.0;
    check("scaled_1e4", &[(OK, Some(1e4 * q2))]);
    check("shifted_1e6", &[(OK, Some(q2))]);
}
