//! OpenStreetMap extracts (`.osm.pbf`): car roads and building footprints, projected to metres.

use crate::validate::{build_polygon, clean_ring};
use crate::{Map, MapError, Obstacle, Problem, Road, Shape};
use geo::Coord;
use osmpbf::{Element, ElementReader};
use std::collections::HashMap;
use std::path::Path;

/// The attribution every map, picture and document made from OSM data carries.
pub const OSM_ATTRIBUTION: &str = "Map data (c) OpenStreetMap contributors, ODbL";

/// `highway=*` values that cars drive on.
const CAR_HIGHWAYS: &[&str] = &[
    "motorway",
    "trunk",
    "primary",
    "secondary",
    "tertiary",
    "unclassified",
    "residential",
    "motorway_link",
    "trunk_link",
    "primary_link",
    "secondary_link",
    "tertiary_link",
    "living_street",
    "service",
    "road",
];

/// Settings of the OSM import.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OsmOptions {
    /// Keep only roads and buildings with a node inside `[min_lon, min_lat, max_lon, max_lat]`.
    pub bbox: Option<[f64; 4]>,
}

/// What an OSM import kept and dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OsmReport {
    /// Car roads kept (after splitting none: one road per way).
    pub roads: usize,
    /// Of which one-way.
    pub oneway: usize,
    /// Building footprints kept.
    pub buildings: usize,
    /// Building outlines dropped as invalid (self-intersecting, fewer than 3 vertices) or with
    /// nodes missing from the extract.
    pub dropped_buildings: usize,
    /// Ways dropped because nodes were missing from the extract.
    pub dropped_roads: usize,
}

struct Way {
    refs: Vec<i64>,
    kind: WayKind,
    oneway: i8,
    name: Option<String>,
}

#[derive(Clone, Copy, PartialEq)]
enum WayKind {
    Road,
    Building,
}

/// Imports an OpenStreetMap extract: ways tagged with a car `highway` become roads (with
/// `oneway=yes|true|1`, `oneway=-1`, roundabouts and motorways one-way), closed ways tagged
/// `building` become obstacles; coordinates are projected to metres with an equirectangular
/// projection about the centre of the extract (x east, y north). The attribution
/// [`OSM_ATTRIBUTION`] is set on the map.
///
/// # Errors
/// [`MapError::Io`] for an unreadable file, [`MapError::Invalid`] for a file that is not a
/// valid (or is a truncated) PBF, or an extract with no car roads.
pub fn import_osm(path: impl AsRef<Path>, options: &OsmOptions) -> Result<(Map, OsmReport), MapError> {
    let path = path.as_ref();
    std::fs::metadata(path).map_err(|source| MapError::Io { path: path.to_owned(), source })?;
    let invalid =
        |what: String| MapError::Invalid { path: Some(path.to_owned()), problems: vec![Problem::new("", what)] };
    let reader = ElementReader::from_path(path).map_err(|e| invalid(format!("cannot open as OSM PBF: {e}")))?;
    let mut nodes: HashMap<i64, (f64, f64)> = HashMap::new();
    let mut ways: Vec<Way> = Vec::new();
    reader
        .for_each(|el| match el {
            Element::Node(n) => {
                nodes.insert(n.id(), (n.lon(), n.lat()));
            }
            Element::DenseNode(n) => {
                nodes.insert(n.id(), (n.lon(), n.lat()));
            }
            Element::Way(w) => {
                let mut highway = None;
                let (mut building, mut oneway, mut name, mut area, mut roundabout) = (false, 0i8, None, false, false);
                for (k, v) in w.tags() {
                    match k {
                        "highway" => highway = Some(v.to_owned()),
                        "building" => building = v != "no",
                        "oneway" => {
                            oneway = match v {
                                "yes" | "true" | "1" => 1,
                                "-1" | "reverse" => -1,
                                _ => 0,
                            }
                        }
                        "junction" => roundabout = v == "roundabout" || v == "circular",
                        "area" => area = v == "yes",
                        "name" => name = Some(v.to_owned()),
                        _ => {}
                    }
                }
                let refs: Vec<i64> = w.refs().collect();
                if let Some(h) = highway.filter(|h| CAR_HIGHWAYS.contains(&h.as_str()) && !area) {
                    if oneway == 0 && (roundabout || h == "motorway") {
                        oneway = 1;
                    }
                    ways.push(Way { refs, kind: WayKind::Road, oneway, name });
                } else if building && refs.len() >= 4 && refs.first() == refs.last() {
                    ways.push(Way { refs, kind: WayKind::Building, oneway: 0, name: None });
                }
            }
            _ => {}
        })
        .map_err(|e| invalid(format!("not a valid OSM PBF file (truncated or another format?): {e}")))?;
    let inside = |&(lon, lat): &(f64, f64)| {
        options.bbox.is_none_or(|b| lon >= b[0] && lat >= b[1] && lon <= b[2] && lat <= b[3])
    };
    let kept: Vec<&Way> = ways.iter().filter(|w| w.refs.iter().filter_map(|r| nodes.get(r)).any(inside)).collect();
    // Projection centre: the middle of the kept geometry's bounding box.
    let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
    for w in &kept {
        for &(lon, lat) in w.refs.iter().filter_map(|r| nodes.get(r)) {
            lo = (lo.0.min(lon), lo.1.min(lat));
            hi = (hi.0.max(lon), hi.1.max(lat));
        }
    }
    let (lon0, lat0) = ((lo.0 + hi.0) / 2.0, (lo.1 + hi.1) / 2.0);
    const R: f64 = 6_371_008.8;
    let kx = R * lat0.to_radians().cos() * std::f64::consts::PI / 180.0;
    let ky = R * std::f64::consts::PI / 180.0;
    let project = |&(lon, lat): &(f64, f64)| Coord { x: (lon - lon0) * kx, y: (lat - lat0) * ky };
    let mut map = Map { attribution: Some(OSM_ATTRIBUTION.to_owned()), ..Map::default() };
    let mut report = OsmReport::default();
    for w in kept {
        let pts: Option<Vec<Coord<f64>>> = w.refs.iter().map(|r| nodes.get(r).map(project)).collect();
        match (w.kind, pts) {
            (WayKind::Road, Some(mut points)) => {
                points.dedup();
                if points.len() < 2 {
                    report.dropped_roads += 1;
                    continue;
                }
                if w.oneway < 0 {
                    points.reverse();
                }
                report.roads += 1;
                report.oneway += usize::from(w.oneway != 0);
                map.roads.push(Road { points, oneway: w.oneway != 0, name: w.name.clone() });
            }
            (WayKind::Building, Some(points)) => {
                let mut problems = Vec::new();
                let at = format!("building way {}", w.refs[0]);
                let polygon =
                    clean_ring(&points, &at, &mut problems).and_then(|r| build_polygon(vec![r], &at, &mut problems));
                match polygon {
                    Some(polygon) => {
                        report.buildings += 1;
                        map.obstacles.push(Obstacle { polygon, shape: Shape::Polygon });
                    }
                    None => report.dropped_buildings += 1,
                }
            }
            (WayKind::Road, None) => report.dropped_roads += 1,
            (WayKind::Building, None) => report.dropped_buildings += 1,
        }
    }
    if map.roads.is_empty() {
        return Err(invalid("the extract has no car roads (highway=motorway ... service) to plan on".into()));
    }
    Ok((map, report))
}
