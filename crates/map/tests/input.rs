//! Reading maps: every kind of bad input gets a located error, never a panic.

use viaplan_map::{Grid, Map, MapError, Shape};

fn err(text: &str) -> String {
    Map::from_json_str(text).expect_err("must be rejected").to_string()
}

#[test]
fn not_json_names_line_and_column() {
    match Map::from_json_str("{\n  \"obstacles\": [,]\n}") {
        Err(MapError::Syntax { line, column, .. }) => assert_eq!((line, column), (2, 17)),
        other => panic!("expected a syntax error, got {other:?}"),
    }
}

#[test]
fn non_finite_and_non_numeric_coordinates() {
    // JSON has no NaN or infinity; an overflowing literal is refused where it stands.
    let e = err(r#"{"obstacles": [[[0, 0], [1, 0], [1, 1e999]]]}"#);
    assert!(e.contains("line 1, column 41: number out of range"), "{e}");
    let e = err(r#"{"obstacles": [[[0, 0], [1, "NaN"], [1, 1]]]}"#);
    assert!(e.contains("obstacle 0, vertex 1: coordinate y is \"NaN\", not a number"), "{e}");
    let e = err(r#"{"queries": [{"start": [0, 0]}]}"#);
    assert!(e.contains("query 0, goal: expected a coordinate"), "{e}");
}

#[test]
fn rings_need_three_distinct_vertices_and_area() {
    let e = err(r#"{"obstacles": [[[0, 0], [1, 1], [0, 0], [1, 1]]]}"#);
    assert!(e.contains("obstacle 0: has 2 distinct vertices, needs at least 3"), "{e}");
    let e = err(r#"{"obstacles": [[[0, 0], [1, 1], [2, 2]]]}"#);
    assert!(e.contains("obstacle 0: encloses no area"), "{e}");
    let e = err(r#"{"boundary": [[0, 0], [1, 0], [2, 0]], "obstacles": []}"#);
    assert!(e.contains("boundary: encloses no area"), "{e}");
}

#[test]
fn self_intersecting_rings_are_rejected_with_the_place() {
    let e = err(r#"{"obstacles": [[[0, 0], [4, 0], [4, 4]], [[0, 0], [2, 2], [2, 0], [0, 2]]]}"#);
    assert!(e.contains("obstacle 1: is self-intersecting: edge 0 and edge 2"), "{e}");
    // The bow-tie's edges cross at (2, 2), not at a vertex.
    let e =
        Map::from_json_str(r#"{"obstacles": [[[0, 0], [4, 4], [4, 0], [0, 4]]]}"#).expect_err("bow-tie").to_string();
    assert!(e.contains("obstacle 0: is self-intersecting: edge 0 and edge 2 meet near (2, 2)"), "{e}");
    // A ring that touches itself at a vertex is not simple either.
    let e = err(r#"{"obstacles": [[[0, 0], [2, 0], [1, 1], [2, 2], [0, 2], [1, 1]]]}"#);
    assert!(e.contains("obstacle 0: is self-intersecting"), "{e}");
}

#[test]
fn every_problem_is_listed_at_once() {
    let e = Map::from_json_str(
        r#"{"obstacles": [[[0, 0], [1, 0]], {"circle": {"center": [0, 0], "radius": -1}}],
            "roads": [[[0, 0]]], "queries": [{"start": [0, 0], "goal": [1, 1], "direction": "sideways"}]}"#,
    )
    .expect_err("invalid");
    let p = e.problems();
    assert_eq!(p.len(), 4, "{e}");
    assert_eq!(p[0].at, "obstacle 0");
    assert_eq!(p[1].at, "obstacle 1");
    assert!(p[1].what.contains("radius must be a positive number"));
    assert_eq!(p[2].at, "road 0");
    assert!(p[3].what.contains("direction \"sideways\""));
}

#[test]
fn file_errors_name_the_file() {
    let e = Map::from_path("/nonexistent/map.json").expect_err("missing").to_string();
    assert!(e.starts_with("/nonexistent/map.json: "), "{e}");
    let dir = std::env::temp_dir().join(format!("viaplan-map-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let f = dir.join("bad.json");
    std::fs::write(&f, r#"{"obstacles": [[[0, 0], [1, 0], [0, 0]]]}"#).expect("write");
    let e = Map::from_path(&f).expect_err("invalid").to_string();
    assert!(e.starts_with(&format!("{}: 1 problem in the map", f.display())), "{e}");
}

#[test]
fn peers_environment_format_is_accepted_unchanged() {
    let text = include_str!("../../../fixtures/edge/touch_vertex.json");
    let m = Map::from_json_str(text).expect("peers-env/1");
    assert_eq!(m.obstacles.len(), 2);
    assert_eq!(m.queries.len(), 1);
    assert!(m.boundary.is_some());
}

#[test]
fn closing_repeats_duplicates_and_straight_vertices_are_cleaned() {
    let m = Map::from_json_str(r#"{"obstacles": [[[0, 0], [1, 0], [2, 0], [2, 0], [2, 2], [0, 2], [0, 0]]]}"#)
        .expect("valid");
    // (1, 0) lies on the straight line between its neighbours; the closing repeat is dropped.
    assert_eq!(m.obstacles[0].polygon.exterior().0.len() - 1, 4);
}

#[test]
fn circles_become_containing_polygons() {
    let m = Map::from_json_str(r#"{"obstacles": [{"circle": {"center": [5, 5], "radius": 2, "sides": 6}}]}"#)
        .expect("valid");
    let o = &m.obstacles[0];
    assert!(matches!(o.shape, Shape::Circle { sides: 6, .. }));
    assert_eq!(o.polygon.exterior().0.len() - 1, 6);
    for c in &o.polygon.exterior().0 {
        assert!(((c.x - 5.0).hypot(c.y - 5.0) - 2.0 / (std::f64::consts::PI / 6.0).cos()).abs() < 1e-12);
    }
}

#[test]
fn vehicle_scaling_width_from_margin() {
    let m =
        Map::from_json_str(r#"{"vehicle": {"kind": "differential", "width": 3, "length": 4, "safety_margin": 0.5}}"#)
            .expect("valid");
    assert_eq!(m.vehicle.expect("vehicle").scaling_width, 3.0);
    let e = err(r#"{"vehicle": {"kind": "hovercraft"}}"#);
    assert!(e.contains("kind \"hovercraft\""), "{e}");
}

#[test]
fn native_and_geojson_round_trips() {
    let text = r#"{"boundary": [[0,0],[10,0],[10,10],[0,10]],
        "obstacles": [[[1,1],[3,1],[3,3],[1,3]], {"polygon": [[[5,5],[9,5],[9,9],[5,9]], [[6,6],[6,8],[8,8],[8,6]]]},
                      {"circle": {"center": [2, 8], "radius": 1, "sides": 8}}],
        "roads": [{"points": [[0,5],[10,5]], "oneway": true, "name": "main"}],
        "vehicle": {"kind": "steered", "width": 2, "length": 4, "min_turning_radius": 5, "scaling_width": 1.5},
        "queries": [{"start": [0.5, 0.5], "goal": [9.5, 0.5], "start_heading": 90, "direction": "reverse"}],
        "attribution": "test data"}"#;
    let m = Map::from_json_str(text).expect("valid");
    let again = Map::from_json_str(&m.to_json().to_string()).expect("round trip");
    assert_eq!(m, again);
    let g = Map::from_json_str(&m.to_geojson(vec![]).to_string()).expect("geojson");
    assert_eq!(g.obstacles.len(), 3);
    assert_eq!(g.obstacles[1].polygon.interiors().len(), 1);
    assert_eq!(g.roads, m.roads);
    assert_eq!(g.queries[0].start, m.queries[0].start);
    assert_eq!(g.boundary, m.boundary);
}

#[test]
fn geojson_bad_roles_are_named() {
    let e = err(r#"{"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"role": "lake"}, "geometry": {"type": "Point", "coordinates": [0, 0]}}]}"#);
    assert!(e.contains("feature 0: role \"lake\""), "{e}");
}

#[test]
fn grid_cells_touching_at_a_corner_stay_apart() {
    // Two blocked cells touching diagonally: two polygons that share one vertex.
    let g = Grid::parse("type octile\nheight 2\nwidth 2\nmap\n@.\n.@\n").expect("grid");
    let polys = g.obstacle_polygons();
    assert_eq!(polys.len(), 2);
    for p in &polys {
        assert_eq!(p.exterior().0.len() - 1, 4);
    }
}

#[test]
fn grid_pocket_touching_its_own_component_is_a_hole() {
    // A ring of blocked cells around a free pocket, closed only at a corner.
    let text = "type octile\nheight 4\nwidth 4\nmap\n.@@.\n@..@\n@..@\n.@@@\n";
    let _ = Grid::parse(text).expect("grid");
    let text = "type octile\nheight 3\nwidth 3\nmap\n@@.\n@.@\n.@@\n";
    let g = Grid::parse(text).expect("grid");
    let m = g.to_map();
    // The map must survive the strict reader: no ring touches itself.
    let again = Map::from_json_str(&m.to_json().to_string()).expect("valid after a round trip");
    assert_eq!(again.obstacles.len(), m.obstacles.len());
}

#[test]
fn grid_errors_name_line_and_column() {
    let e = Grid::parse("type octile\nheight 2\nwidth 2\nmap\n.x\n..\n").expect_err("bad cell").to_string();
    assert!(e.contains("line 5, column 2: unknown cell 'x'"), "{e}");
    let e = Grid::parse("type octile\nheight 3\nwidth 2\nmap\n..\n..\n").expect_err("short").to_string();
    assert!(e.contains("has 2 rows, the header says 3"), "{e}");
    let e = Grid::parse("type octile\nwidth 2\nmap\n..\n").expect_err("no height").to_string();
    assert!(e.contains("needs \"height H\""), "{e}");
}

#[test]
fn movingai_fixtures_import_and_validate() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/movingai");
    let m = viaplan_map::import_movingai(
        format!("{root}/arena.map"),
        Some(std::path::Path::new(&format!("{root}/arena.scen"))),
    )
    .expect("arena");
    assert_eq!(m.queries.len(), 160);
    let again = Map::from_json_str(&m.to_json().to_string()).expect("strictly valid");
    assert_eq!(again.obstacles.len(), m.obstacles.len());
}
