//! OpenStreetMap import on real extracts, and bad files.

use viaplan_map::{Junctions, MapError, OSM_ATTRIBUTION, ObstacleKind, OsmOptions, Profile, import_osm};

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

/// `fixtures/osm/town.osm`, hand-made: a junction at a shared node, a bridge over a road, a
/// roundabout with a tunnel under it, two turn restrictions, a building with a courtyard, a
/// lake, a coast with a bay, a wall and a footway.
fn town(profile: Profile) -> viaplan_map::Map {
    import_osm(fixture("town.osm"), &OsmOptions { profile, ..Default::default() }).expect("town").0
}

fn road<'m>(map: &'m viaplan_map::Map, name: &str) -> &'m viaplan_map::Road {
    map.roads.iter().find(|r| r.name.as_deref() == Some(name)).expect(name)
}

#[test]
fn town_layers_structures_restrictions_and_projection() {
    let (map, report) = import_osm(fixture("town.osm"), &OsmOptions::default()).expect("town");
    assert_eq!(map.junctions, Junctions::SharedVertices);
    assert_eq!((report.roads, report.bridges, report.tunnels), (10, 1, 1));
    assert!(road(&map, "Bridge").bridge && road(&map, "Tunnel").tunnel && !road(&map, "Main west").bridge);
    assert!(road(&map, "Roundabout").oneway);
    assert!(map.roads.iter().all(|r| r.name.as_deref() != Some("Footpath")), "no footways for cars");
    assert_eq!((report.restrictions, report.dropped_restrictions), (2, 0));
    let only: Vec<bool> = map.restrictions.iter().map(|r| r.only).collect();
    assert_eq!(only, [false, true]);
    // The courtyard building, the plain building, the lake, the sea and the wall.
    assert_eq!((report.buildings, report.water, report.sea, report.barriers), (2, 1, 1, 1));
    let with_courtyard =
        map.obstacles.iter().filter(|o| o.kind == ObstacleKind::Building && o.polygon.interiors().len() == 1);
    assert_eq!(with_courtyard.count(), 1);
    // Metres about the centre, and back to longitude and latitude.
    let p = map.projection.expect("projection");
    let j = road(&map, "Main west").points[2];
    let ll = p.to_lonlat(j);
    assert!((ll[0] - 7.422).abs() < 1e-9 && (ll[1] - 43.732).abs() < 1e-9, "{ll:?}");
    // The written map keeps all of it.
    let again = viaplan_map::Map::from_json_str(&map.to_json().to_string()).expect("valid");
    assert_eq!(again, map);
}

#[test]
fn layers_can_be_left_out_and_the_foot_profile_walks_footways_both_ways() {
    let options = OsmOptions { water: false, coastline: false, barriers: false, ..Default::default() };
    let (map, report) = import_osm(fixture("town.osm"), &options).expect("town");
    assert_eq!((report.water, report.sea, report.barriers), (0, 0, 0));
    assert!(map.obstacles.iter().all(|o| o.kind == ObstacleKind::Building));
    let foot = town(Profile::Foot);
    assert!(road(&foot, "Footpath").points.len() == 3);
    assert!(foot.roads.iter().all(|r| !r.oneway), "walkers go both ways, roundabouts too");
}

#[test]
fn geojson_is_longitude_and_latitude_and_reads_back_to_the_same_map() {
    let map = town(Profile::Car);
    let doc = map.to_geojson(vec![]);
    let first = &doc["features"]
        .as_array()
        .expect("features")
        .iter()
        .find(|f| f["properties"]["role"] == "road")
        .expect("a road")["geometry"]["coordinates"][0];
    let (lon, lat) = (first[0].as_f64().expect("lon"), first[1].as_f64().expect("lat"));
    assert!((7.41..7.44).contains(&lon) && (43.72..43.74).contains(&lat), "{first}");
    let back = viaplan_map::Map::from_json_str(&doc.to_string()).expect("geojson");
    assert_eq!(back.projection, map.projection);
    assert_eq!(back.junctions, map.junctions);
    assert_eq!(back.restrictions.len(), 2);
    for (a, b) in back.roads.iter().zip(&map.roads) {
        assert_eq!((a.bridge, a.tunnel, a.oneway), (b.bridge, b.tunnel, b.oneway));
        for (p, q) in a.points.iter().zip(&b.points) {
            assert!((p.x - q.x).abs() < 1e-6 && (p.y - q.y).abs() < 1e-6, "{p:?} {q:?}");
        }
    }
    assert_eq!(back.obstacles.len(), map.obstacles.len());
    assert!(back.obstacles.iter().zip(&map.obstacles).all(|(a, b)| a.kind == b.kind));
}

#[test]
fn monaco_reads_restrictions_water_sea_and_structures() {
    let (map, report) = import_osm(fixture("monaco.osm.pbf"), &OsmOptions::default()).expect("monaco");
    assert_eq!(map.junctions, Junctions::SharedVertices);
    assert_eq!(report.restrictions + report.dropped_restrictions, 27, "{report:?}");
    assert!(report.restrictions >= 20, "{report:?}");
    assert!(report.bridges > 20 && report.tunnels > 50, "{report:?}");
    assert!(report.water >= 5 && report.sea >= 1 && report.barriers > 20, "{report:?}");
    assert!(map.projection.is_some());
}
