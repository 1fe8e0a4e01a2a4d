//! Prepared files: every planner saved and loaded answers as the fresh one does, bit for bit;
//! damaged, truncated, foreign and other-version files are refused with a message naming the
//! problem, never a panic.

use proptest::prelude::*;
use viaplan_map::{Map, OsmOptions, Query, import_osm};
use viaplan_planner::{PREPARED_VERSION, PlanError, Planner, PlannerOptions, Prepared};

fn fixture(path: &str) -> String {
    format!("{}/../../fixtures/{path}", env!("CARGO_MANIFEST_DIR"))
}

/// Results compared through `Debug`, which prints every float's shortest exact form (and
/// tells -0 from 0): equal strings are equal bits. Only the time taken may differ.
fn answers(p: &dyn Planner, queries: &[Query]) -> Vec<String> {
    p.plan_all(queries)
        .into_iter()
        .map(|mut r| {
            r.seconds = 0.0;
            format!("{r:?}")
        })
        .collect()
}

fn round_trip(map: Map, name: &str, options: &PlannerOptions, queries: &[Query]) -> usize {
    let fresh = Prepared::new(map, name, options).expect("prepare");
    let bytes = fresh.to_bytes().expect("encode");
    let loaded = Prepared::from_bytes(&bytes).expect("decode");
    assert_eq!(loaded.planner.name(), name);
    assert_eq!(loaded.map, fresh.map);
    let (a, b) = (answers(&fresh.planner, queries), answers(&loaded.planner, queries));
    assert_eq!(a, b, "{name}: loaded answers differ");
    let targets: Vec<_> = queries.iter().map(|q| q.goal).collect();
    let sources: Vec<_> = queries.iter().take(3).map(|q| q.start).collect();
    assert_eq!(
        format!("{:?}", fresh.planner.matrix(&sources, &targets)),
        format!("{:?}", loaded.planner.matrix(&sources, &targets))
    );
    // Saving the loaded planner gives the same file: nothing is lost or reordered.
    assert_eq!(loaded.to_bytes().expect("encode again"), bytes, "{name}: the file is not stable");
    // A file written (streamed, its header last) holds these very bytes, and reads back.
    let path = std::env::temp_dir().join(format!("viaplan-round-trip-{name}-{}.vpp", std::process::id()));
    fresh.write(&path).expect("write");
    let written = std::fs::read(&path).expect("read back");
    assert!(written == bytes, "{name}: the written file differs from to_bytes");
    assert_eq!(answers(&Prepared::read(&path).expect("read").planner, queries), a);
    std::fs::remove_file(&path).ok();
    bytes.len()
}

fn arena() -> (Map, Vec<Query>) {
    let map = Map::from_path(fixture("default.json")).expect("arena");
    let mut queries = map.queries.clone();
    for i in 0..20 {
        let f = f64::from(i);
        queries.push(Query::new([2.5 + f * 2.1, 4.5 + f * 0.9], [46.5 - f * 1.7, 45.5 - f * 2.0]));
    }
    (map, queries)
}

#[test]
fn obstacle_planner_round_trips_in_every_mode() {
    let (map, queries) = arena();
    let mut options = PlannerOptions::default();
    round_trip(map.clone(), "obstacle", &options, &queries);
    // With the landmarks prepared (by default only large maps whose searches run long get
    // them).
    options.obstacle.landmark_min_nodes = 0;
    options.obstacle.landmark_min_expanded = 0;
    round_trip(map.clone(), "obstacle", &options, &queries);
    options.obstacle.visibility = viaplan_planner::Visibility::OnDemand;
    round_trip(map, "obstacle", &options, &queries);
}

fn town() -> (Map, Vec<Query>) {
    let (mut map, _) = import_osm(fixture("osm/town.osm"), &OsmOptions::default()).expect("town");
    let pts: Vec<geo::Coord<f64>> = map.roads.iter().flat_map(|r| r.points.iter().copied()).collect();
    let b = geo::BoundingRect::bounding_rect(&geo::MultiPoint::from(pts)).expect("bounds");
    let mut queries = Vec::new();
    for i in 0..12 {
        let f = f64::from(i) / 12.0;
        let (w, h) = (b.width(), b.height());
        queries.push(Query::new(
            [b.min().x + w * (0.05 + 0.8 * f), b.min().y + h * (0.1 + 0.07 * f)],
            [b.max().x - w * (0.1 + 0.3 * f), b.max().y - h * (0.05 + 0.8 * f)],
        ));
    }
    map.queries = queries.clone();
    (map, queries)
}

#[test]
fn roads_and_merged_planners_round_trip_with_their_hierarchy_and_restrictions() {
    let (map, queries) = town();
    assert!(!map.restrictions.is_empty());
    let mut options = PlannerOptions::default();
    round_trip(map.clone(), "roads", &options, &queries);
    round_trip(map.clone(), "merged", &options, &queries);
    // With a longest inner leg: the merged planner's table of legs to and from road nodes.
    options.roads.max_off_road_leg = Some(60.0);
    round_trip(map.clone(), "merged", &options, &queries);
    options.roads.max_off_road_leg = None;
    // With the joins of every road node prepared: queries between road vertices use them.
    options.roads.node_joins = true;
    let vertices: Vec<geo::Coord<f64>> = map.roads.iter().flat_map(|r| r.points.iter().copied()).collect();
    let mut at_nodes = queries.clone();
    for i in 0..12 {
        let (a, b) = (vertices[(i * 37) % vertices.len()], vertices[(i * 91 + 5) % vertices.len()]);
        at_nodes.push(Query::new([a.x, a.y], [b.x, b.y]));
    }
    round_trip(map.clone(), "roads", &options, &at_nodes);
    options.roads.node_joins = false;
    options.roads.contraction_hierarchy = false;
    round_trip(map, "roads", &options, &queries);
}

#[test]
fn car_planner_round_trips() {
    let map = Map::from_path(fixture("parking.json")).expect("parking");
    let queries = map.queries.clone();
    assert!(!queries.is_empty());
    round_trip(map, "car", &PlannerOptions::default(), &queries);
}

fn small() -> Vec<u8> {
    let map = Map::from_json_str(
        r#"{"boundary": [[0,0],[10,0],[10,10],[0,10]], "attribution": "a test map",
            "obstacles": [[[4,4],[6,4],[6,6],[4,6]], [[1,7],[3,7],[2,9]]],
            "roads": [[[0,1],[10,1]]]}"#,
    )
    .expect("map");
    Prepared::new(map, "merged", &PlannerOptions::default()).expect("prepare").to_bytes().expect("encode")
}

fn problem(bytes: &[u8]) -> String {
    match Prepared::from_bytes(bytes) {
        Err(e @ PlanError::PreparedFile { .. }) => e.to_string(),
        Err(e) => panic!("another error: {e}"),
        Ok(_) => panic!("a damaged file was accepted"),
    }
}

#[test]
fn other_versions_and_foreign_files_say_what_they_are() {
    let mut bytes = small();
    bytes[8..12].copy_from_slice(&(PREPARED_VERSION + 1).to_le_bytes());
    let msg = problem(&bytes);
    assert!(msg.contains(&format!("version {}", PREPARED_VERSION + 1)), "{msg}");
    assert!(
        msg.contains(&format!("reads version {PREPARED_VERSION}")) && msg.contains("prepare the map again"),
        "{msg}"
    );
    let json = std::fs::read(fixture("default.json")).expect("map file");
    let msg = problem(&json);
    assert!(msg.contains("not a viaplan prepared file") && msg.contains("7b 22"), "{msg}");
    assert!(problem(&[]).contains("not a viaplan prepared file"));
    let full = small();
    let msg = problem(&full[..full.len() - 10]);
    assert!(msg.contains("truncated") && msg.contains(&format!("byte offset {}", full.len() - 10)), "{msg}");
    assert!(problem(&full[..30]).contains("truncated"));
    let mut longer = full.clone();
    longer.push(0);
    assert!(problem(&longer).contains(&format!("past the end of the contents at byte offset {}", full.len())));
    // With a path, the message names the file.
    let dir = std::env::temp_dir().join(format!("viaplan-prepared-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("cut.vpp");
    std::fs::write(&path, &full[..100]).expect("write");
    let msg = Prepared::read(&path).expect_err("cut").to_string();
    assert!(msg.starts_with(&path.display().to_string()) && msg.contains("truncated"), "{msg}");
    let msg = Prepared::read(dir.join("missing.vpp")).expect_err("missing").to_string();
    assert!(msg.contains("missing.vpp: cannot read"), "{msg}");
    std::fs::remove_dir_all(&dir).ok();
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    /// Any changed byte, anywhere, and any cut is refused with a message, never a panic.
    #[test]
    fn damaged_files_are_refused(at in any::<prop::sample::Index>(), flip in 1u8..=255, cut in any::<prop::sample::Index>()) {
        let bytes = small();
        let mut changed = bytes.clone();
        let i = at.index(bytes.len());
        changed[i] ^= flip;
        let msg = problem(&changed);
        prop_assert!(
            ["damaged", "truncated", "not a viaplan prepared file", "version"].iter().any(|w| msg.contains(w)),
            "{}", msg
        );
        let n = cut.index(bytes.len());
        let msg = problem(&bytes[..n]);
        prop_assert!(msg.contains("truncated") || msg.contains("not a viaplan"), "{}", msg);
    }

    /// Contents changed behind a recomputed checksum (a file made to fool the check) still
    /// decode to an error or to a planner, never a panic or an abort while loading.
    #[test]
    fn forged_contents_do_not_panic(at in any::<prop::sample::Index>(), value in any::<u8>(), len in 1usize..9) {
        let mut bytes = small();
        let i = 60 + at.index(bytes.len() - 60 - len);
        for b in &mut bytes[i..i + len] {
            *b = value;
        }
        let mut h = crc32fast::Hasher::new();
        h.update(&bytes[..52]);
        h.update(&bytes[60..]);
        let crc = h.finalize();
        bytes[52..56].copy_from_slice(&crc.to_le_bytes());
        let _ = Prepared::from_bytes(&bytes);
    }
}
