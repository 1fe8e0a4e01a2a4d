//! The `viaplan` binary end to end.

use std::path::PathBuf;
use std::process::Command;

fn viaplan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_viaplan"))
}

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("viaplan-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d.join(name)
}

#[test]
fn plan_prints_results_and_writes_svg_and_geojson() {
    let (svg, gj) = (tmp("plan.svg"), tmp("plan.geojson"));
    let out = viaplan()
        .arg("plan")
        .arg(root().join("fixtures/default.json"))
        .arg("--svg")
        .arg(&svg)
        .arg("--geojson")
        .arg(&gj)
        .arg("--show-graph")
        .output()
        .expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert!(doc["preprocess_seconds"].as_f64().is_some());
    let results = doc["results"].as_array().expect("results");
    assert_eq!(results.len(), 3);
    for r in results {
        assert_eq!(r["status"], "ok");
        assert!(r["length"].as_f64().expect("length") > 0.0);
        assert!(r["expanded"].as_u64().is_some() && r["seconds"].as_f64().is_some());
        assert!(r["via_points"].as_array().expect("points").len() >= 2);
    }
    let picture = std::fs::read_to_string(&svg).expect("svg");
    assert!(picture.starts_with("<svg") && picture.contains("<polyline") && picture.contains("Moving AI"));
    let g: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&gj).expect("geojson")).expect("json");
    let paths: Vec<_> =
        g["features"].as_array().expect("features").iter().filter(|f| f["properties"]["role"] == "path").collect();
    assert_eq!(paths.len(), 3);
    assert_eq!(paths[0]["geometry"]["type"], "LineString");
    assert_eq!(paths[0]["properties"]["status"], "ok");
}

#[test]
fn statuses_do_not_change_the_exit_code() {
    let out = viaplan().arg("plan").arg(root().join("fixtures/edge/start_inside_obstacle.json")).output().expect("run");
    assert!(out.status.success());
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(doc["results"][0]["status"], "start_not_free");
    assert_eq!(doc["results"][1]["status"], "goal_not_free");
    assert!(doc["results"][0]["length"].is_null());
}

#[test]
fn unusable_maps_exit_non_zero_naming_file_and_problem() {
    let cases = [
        ("bad.json", "{\"obstacles\": [", "not valid JSON at line 1"),
        ("short.json", r#"{"obstacles": [[[0, 0], [1, 0]]]}"#, "obstacle 0: has 2 distinct vertices"),
        ("cross.json", r#"{"obstacles": [[[0, 0], [2, 2], [2, 0], [0, 2]]]}"#, "obstacle 0: is self-intersecting"),
        ("flat.json", r#"{"boundary": [[0, 0], [1, 1], [2, 2]]}"#, "boundary: encloses no area"),
        (
            "nan.json",
            r#"{"queries": [{"start": ["NaN", 0], "goal": [1, 1]}]}"#,
            "query 0, start: coordinate x is \"NaN\", not a number",
        ),
    ];
    for (name, text, want) in cases {
        let f = tmp(name);
        std::fs::write(&f, text).expect("write");
        let out = viaplan().arg("plan").arg(&f).output().expect("run");
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&f.display().to_string()), "{name}: {err}");
        assert!(err.contains(want), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    let out = viaplan().args(["plan", "/no/such/map.json"]).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/map.json"));
}

#[test]
fn import_movingai_writes_a_plannable_map() {
    let out_map = tmp("arena.json");
    let m = root().join("fixtures/movingai");
    let st = viaplan()
        .args(["import", "movingai"])
        .arg(m.join("arena.map"))
        .arg("--scen")
        .arg(m.join("arena.scen"))
        .arg("--out")
        .arg(&out_map)
        .status()
        .expect("run");
    assert!(st.success());
    let out = viaplan().arg("plan").arg(&out_map).args(["--limit", "5"]).output().expect("run");
    assert!(out.status.success());
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(doc["results"].as_array().expect("results").len(), 5);
    let bad = tmp("bad.map");
    std::fs::write(&bad, "type octile\nheight 1\nwidth 2\nmap\n.?\n").expect("write");
    let out = viaplan().args(["import", "movingai"]).arg(&bad).arg("--out").arg(tmp("x.json")).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 5, column 2: unknown cell '?'"));
}

#[test]
fn import_osm_and_plan_merged() {
    let out_map = tmp("dead_end.json");
    let st = viaplan()
        .args(["import", "osm"])
        .arg(root().join("fixtures/osm/one_way_dead_end.osm.pbf"))
        .arg("--out")
        .arg(&out_map)
        .status()
        .expect("run");
    assert!(st.success());
    let mut map: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_map).expect("map")).expect("json");
    assert_eq!(map["attribution"], "Map data (c) OpenStreetMap contributors, ODbL");
    let p = map["roads"][0]["points"][0].clone();
    let q = map["roads"][5]["points"][0].clone();
    map["queries"] = serde_json::json!([{"start": [p[0].as_f64().expect("x") + 5.0, p[1]], "goal": [q[0].as_f64().expect("x") + 5.0, q[1]]}]);
    std::fs::write(&out_map, map.to_string()).expect("write");
    let svg = tmp("dead_end.svg");
    let out = viaplan().arg("plan").arg(&out_map).arg("--svg").arg(&svg).output().expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(doc["planner"], "merged");
    let r = &doc["results"][0];
    assert_eq!(r["status"], "ok");
    assert!(r["cost"].as_f64().expect("cost") >= r["length"].as_f64().expect("length"));
    assert!(r["legs"].as_array().expect("legs").iter().any(|l| l["kind"] == "road"));
    assert!(std::fs::read_to_string(&svg).expect("svg").contains("OpenStreetMap contributors"));
    // A truncated file: exit 2 with the file named.
    let cut = tmp("cut.osm.pbf");
    let bytes = std::fs::read(root().join("fixtures/osm/one_way_dead_end.osm.pbf")).expect("read");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).expect("write");
    let out = viaplan().args(["import", "osm"]).arg(&cut).arg("--out").arg(tmp("x.json")).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cut.osm.pbf") && err.contains("not a valid OSM PBF file"), "{err}");
}

#[test]
fn vehicle_clearance_and_steering_warnings() {
    let out = viaplan()
        .args(["vehicle", "clearance", "--width", "4", "--min-turning-radius", "12.5", "--scaling-width", "6"])
        .output()
        .expect("run");
    assert!(out.status.success());
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(doc["lane_width"], 12.0);
    assert!((doc["corner_clearance"].as_f64().expect("cc") - 1.31).abs() < 0.005);
    let out = viaplan()
        .args(["vehicle", "clearance", "--width", "4", "--min-turning-radius", "12.5", "--clearance", "2.72"])
        .output()
        .expect("run");
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!((doc["scaling_width"].as_f64().expect("rs") - 7.0).abs() < 0.005);
    // A steered vehicle on a map with a 60-degree corner: planned, with a warning naming it.
    let f = tmp("steered.json");
    std::fs::write(
        &f,
        r#"{"obstacles": [[[0,0],[10,0],[5,8.66]]], "vehicle": {"kind": "steered", "width": 1, "length": 2,
            "min_turning_radius": 2, "scaling_width": 0.5}, "queries": [{"start": [-5, -5], "goal": [15, 5]}]}"#,
    )
    .expect("write");
    let out = viaplan().arg("plan").arg(&f).output().expect("run");
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("warning: obstacle 0, vertex 0: convex corner of 60.0 degrees"), "{err}");
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(!doc["warnings"].as_array().expect("warnings").is_empty());
}

#[test]
fn car_plans_carry_segments_poses_and_cusps_and_are_drawn() {
    let (svg, gj) = (tmp("parking.svg"), tmp("parking.geojson"));
    let out = viaplan()
        .arg("plan")
        .arg(root().join("fixtures/parking.json"))
        .arg("--svg")
        .arg(&svg)
        .arg("--geojson")
        .arg(&gj)
        .arg("--pose-step")
        .arg("0.25")
        .output()
        .expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert_eq!(doc["planner"], "car");
    let results = doc["results"].as_array().expect("results");
    assert!(results.iter().all(|r| r["status"] == "ok"), "{results:?}");
    // The reverse query: every segment in reverse, arcs with centre and radius.
    let segs = results[0]["segments"].as_array().expect("segments");
    assert!(segs.iter().all(|s| s["gear"] == "reverse"));
    let arc = segs.iter().find(|s| s["kind"] == "arc").expect("an arc");
    assert_eq!(arc["radius"], 2.0);
    assert_eq!(arc["center"].as_array().map(Vec::len), Some(2));
    // Poses are [x, y, heading_deg, gear], every 0.25 along the drive.
    let poses = results[0]["poses"].as_array().expect("poses");
    let length = results[0]["length"].as_f64().expect("length");
    assert!(poses.len() as f64 >= length / 0.25);
    assert_eq!(poses[0].as_array().map(Vec::len), Some(4));
    assert_eq!(poses[0][3], "reverse");
    // The mixed query states where its gear changes.
    assert!(!results[1]["cusps"].as_array().expect("cusps").is_empty());
    // The GeoJSON path of a car plan is the driven curve through its poses, not the guide.
    let g: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&gj).expect("geojson")).expect("json");
    let path =
        g["features"].as_array().expect("features").iter().find(|f| f["properties"]["role"] == "path").expect("a path");
    assert_eq!(path["geometry"]["coordinates"].as_array().map(Vec::len), Some(poses.len()));
    assert_eq!(path["properties"]["sampled_every"], 0.25);
    let picture = std::fs::read_to_string(&svg).expect("svg");
    assert!(picture.contains(" A") && picture.contains("stroke-dasharray=\"5 3\"") && picture.contains("rotate(45"));
}

#[test]
fn a_graph_over_the_memory_limit_is_refused_with_the_figure_or_found_on_demand() {
    let map = root().join("fixtures/bench/v1000.json");
    let out = viaplan()
        .arg("plan")
        .arg(&map)
        .args(["--visibility", "precomputed", "--memory-limit", "1KiB"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("v1000.json") && err.contains("811 path nodes would need about") && err.contains("KiB"),
        "{err}"
    );
    // Auto visibility falls back to on-demand visibility and still plans every query.
    let out = viaplan().arg("plan").arg(&map).args(["--memory-limit", "1KiB"]).output().expect("run");
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert!(v["edges"].is_null());
    assert!(v["results"].as_array().expect("results").iter().all(|r| r["status"] == "ok"));
    let bad = viaplan().arg("plan").arg(&map).args(["--memory-limit", "lots"]).output().expect("run");
    assert!(String::from_utf8_lossy(&bad.stderr).contains("not a size"));
}

#[test]
fn matrix_writes_json_and_csv_equal_to_single_plans() {
    let map = root().join("fixtures/edge/overlap.json");
    let plans: serde_json::Value =
        serde_json::from_slice(&viaplan().arg("plan").arg(&map).output().expect("plan").stdout).expect("json");
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&map).expect("map")).expect("map json");
    let starts: Vec<serde_json::Value> =
        m["queries"].as_array().expect("queries").iter().map(|q| q["start"].clone()).collect();
    let goals: Vec<serde_json::Value> =
        m["queries"].as_array().expect("queries").iter().map(|q| q["goal"].clone()).collect();
    let (s, t) = (tmp("matrix_s.json"), tmp("matrix_t.json"));
    std::fs::write(&s, serde_json::to_string(&starts).expect("s")).expect("write");
    std::fs::write(&t, serde_json::to_string(&goals).expect("t")).expect("write");
    let out =
        viaplan().arg("matrix").arg(&map).arg("--sources").arg(&s).arg("--targets").arg(&t).output().expect("matrix");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("matrix json");
    for (i, r) in plans["results"].as_array().expect("results").iter().enumerate() {
        let got = &v["lengths"][i][i];
        match r["length"].as_f64() {
            Some(l) => assert!((got.as_f64().expect("a length") - l).abs() < 1e-9, "{i}: {got} vs {l}"),
            None => assert!(got.is_null()),
        }
        assert_eq!(v["costs"][i][i], v["lengths"][i][i]);
    }
    let csv = tmp("matrix.csv");
    assert!(
        viaplan()
            .arg("matrix")
            .arg(&map)
            .arg("--sources")
            .arg(&s)
            .arg("--targets")
            .arg(&t)
            .arg("--out")
            .arg(&csv)
            .status()
            .expect("csv")
            .success()
    );
    let text = std::fs::read_to_string(&csv).expect("csv");
    assert_eq!(text.lines().next(), Some("source,target,length,cost"));
    assert_eq!(text.lines().count(), 1 + starts.len() * goals.len());
    let bad =
        viaplan().arg("matrix").arg(&map).arg("--sources").arg(&map).arg("--targets").arg(&t).output().expect("bad");
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("expected a JSON list of points"));
}
