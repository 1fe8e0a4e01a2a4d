//! OpenStreetMap import on real extracts, and bad files.

use viaplan_map::{MapError, OSM_ATTRIBUTION, OsmOptions, import_osm};

fn fixture(name: &str) -> String {
    format!("{}/../../fixtures/osm/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn monaco_roads_buildings_and_attribution() {
    let (map, report) = import_osm(fixture("monaco.osm.pbf"), &OsmOptions::default()).expect("monaco");
    assert_eq!(map.attribution.as_deref(), Some(OSM_ATTRIBUTION));
    assert!(report.roads >= 1750 && report.roads <= 1764, "{report:?}");
    assert_eq!(report.oneway, 686);
    assert!(report.buildings > 23_000, "{report:?}");
    assert_eq!(map.roads.iter().filter(|r| r.oneway).count(), 686);
    // Metres about the centre: the extract is some kilometres across.
    let xs: Vec<f64> = map.roads.iter().flat_map(|r| r.points.iter().map(|p| p.x)).collect();
    let span = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - xs.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(span > 2_000.0 && span < 20_000.0, "{span}");
    // The written map reads back under the strict reader.
    let again = viaplan_map::Map::from_json_str(&map.to_json().to_string()).expect("valid");
    assert_eq!(again.roads.len(), map.roads.len());
}

#[test]
fn bbox_keeps_only_what_is_inside() {
    let all = import_osm(fixture("andorra.osm.pbf"), &OsmOptions::default()).expect("andorra").1;
    let part = import_osm(
        fixture("andorra.osm.pbf"),
        &OsmOptions { bbox: Some([1.50, 42.50, 1.55, 42.55]), ..Default::default() },
    )
    .expect("part")
    .1;
    assert!(part.roads > 0 && part.roads < all.roads, "{part:?} of {all:?}");
}

#[test]
fn truncated_and_foreign_files_are_clear_errors() {
    let dir = std::env::temp_dir().join(format!("viaplan-osm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let full = std::fs::read(fixture("one_way_dead_end.osm.pbf")).expect("read");
    let cut = dir.join("cut.osm.pbf");
    std::fs::write(&cut, &full[..full.len() / 2]).expect("write");
    let e = import_osm(&cut, &OsmOptions::default()).expect_err("truncated").to_string();
    assert!(e.contains("cut.osm.pbf") && e.contains("not a valid OSM PBF file"), "{e}");
    let text = dir.join("text.osm.pbf");
    std::fs::write(&text, "{\"obstacles\": []}").expect("write");
    let e = import_osm(&text, &OsmOptions::default()).expect_err("json").to_string();
    assert!(e.contains("text.osm.pbf") && e.contains("neither OSM XML") && e.contains("OSM PBF"), "{e}");
    // XML, told apart by content whatever the name: broken XML names the byte.
    let broken = dir.join("broken.osm");
    std::fs::write(&broken, "<osm version=\"0.6\">\n  <node id=\"1\" lat=\"43.7\" lon=\"7.4\"/>\n  <way id=\"2\"><nd ref=\"1\"/></node>\n</osm>").expect("write");
    let e = import_osm(&broken, &OsmOptions::default()).expect_err("broken").to_string();
    assert!(e.contains("broken.osm") && e.contains("byte"), "{e}");
    let not_osm = dir.join("page.osm");
    std::fs::write(&not_osm, "<html><body/></html>").expect("write");
    let e = import_osm(&not_osm, &OsmOptions::default()).expect_err("html").to_string();
    assert!(e.contains("no <osm> element"), "{e}");
    assert!(matches!(import_osm(dir.join("missing.pbf"), &OsmOptions::default()), Err(MapError::Io { .. })));
}

#[test]
fn an_extract_without_roads_is_an_error() {
    let e = import_osm(
        fixture("andorra.osm.pbf"),
        &OsmOptions { bbox: Some([0.0, 0.0, 0.001, 0.001]), ..Default::default() },
    )
    .expect_err("empty")
    .to_string();
    assert!(e.contains("no car roads"), "{e}");
}
