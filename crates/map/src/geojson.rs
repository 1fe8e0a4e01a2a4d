//! GeoJSON: a `FeatureCollection` whose features say their `role` in `properties`.
//!
//! Roles: `boundary` (Polygon), `obstacle` (Polygon or MultiPolygon), `road` (LineString or
//! MultiLineString, properties `oneway`, `name`), `query` (LineString or MultiPoint of two
//! points: start, goal). Foreign members `attribution` and `vehicle` of the collection are read
//! like the native keys. Plans are written back as `path` LineStrings with their length and status.

use crate::native::{coords, polygon_from_rings};
use crate::{Map, MapError, Obstacle, Problem, Query, Road, Shape};
use geo::{Coord, LineString, Polygon};
use serde_json::{Value, json};

pub(crate) fn from_geojson(doc: &Value) -> Result<Map, MapError> {
    let mut problems = Vec::new();
    let mut map =
        Map { attribution: doc.get("attribution").and_then(Value::as_str).map(str::to_owned), ..Map::default() };
    let features = doc.get("features").and_then(Value::as_array).cloned().unwrap_or_default();
    for (i, f) in features.iter().enumerate() {
        let at = format!("feature {i}");
        let role = f.pointer("/properties/role").and_then(Value::as_str).unwrap_or("obstacle");
        let geom = f.get("geometry").unwrap_or(&Value::Null);
        let kind = geom.get("type").and_then(Value::as_str).unwrap_or("");
        let c = geom.get("coordinates").unwrap_or(&Value::Null);
        match (role, kind) {
            ("boundary", "Polygon") => {
                let rings = c.as_array().map(|r| &r[..1.min(r.len())]).unwrap_or(&[]);
                map.boundary = polygon_from_rings(rings, &format!("{at} (boundary)"), &mut problems);
            }
            ("obstacle", "Polygon") => {
                let rings = c.as_array().cloned().unwrap_or_default();
                if let Some(p) = polygon_from_rings(&rings, &format!("{at} (obstacle)"), &mut problems) {
                    map.obstacles.push(Obstacle { polygon: p, shape: Shape::Polygon });
                }
            }
            ("obstacle", "MultiPolygon") => {
                for (k, poly) in c.as_array().cloned().unwrap_or_default().iter().enumerate() {
                    let rings = poly.as_array().cloned().unwrap_or_default();
                    if let Some(p) = polygon_from_rings(&rings, &format!("{at} (obstacle), part {k}"), &mut problems) {
                        map.obstacles.push(Obstacle { polygon: p, shape: Shape::Polygon });
                    }
                }
            }
            ("road", "LineString") | ("road", "MultiLineString") => {
                let lines =
                    if kind == "LineString" { vec![c.clone()] } else { c.as_array().cloned().unwrap_or_default() };
                let oneway = f.pointer("/properties/oneway").and_then(Value::as_bool).unwrap_or(false);
                let name = f.pointer("/properties/name").and_then(Value::as_str).map(str::to_owned);
                for l in &lines {
                    if let Some(mut points) = coords(l, &format!("{at} (road)"), &mut problems) {
                        points.dedup();
                        if points.len() < 2 {
                            problems.push(Problem::new(format!("{at} (road)"), "has fewer than 2 distinct points"));
                        } else {
                            map.roads.push(Road { points, oneway, name: name.clone() });
                        }
                    }
                }
            }
            ("query", "LineString") | ("query", "MultiPoint") => {
                if let Some(pts) = coords(c, &format!("{at} (query)"), &mut problems) {
                    if pts.len() == 2 {
                        map.queries.push(Query::new([pts[0].x, pts[0].y], [pts[1].x, pts[1].y]));
                    } else {
                        problems.push(Problem::new(format!("{at} (query)"), "needs exactly 2 points: start, goal"));
                    }
                }
            }
            ("path", _) => {} // a plan written earlier: not part of the map
            _ => problems.push(Problem::new(at, format!("role \"{role}\" with geometry \"{kind}\" is not understood"))),
        }
    }
    if let Some(v) = doc.get("vehicle") {
        // Reuse the native reader for the vehicle block.
        let native = json!({"vehicle": v});
        match Map::from_json_str(&native.to_string()) {
            Ok(m) => map.vehicle = m.vehicle,
            Err(e) => problems.extend(e.problems().iter().cloned()),
        }
    }
    if problems.is_empty() { Ok(map) } else { Err(MapError::Invalid { path: None, problems }) }
}

fn ring_coords(ls: &LineString<f64>) -> Value {
    Value::Array(ls.0.iter().map(|c| json!([c.x, c.y])).collect())
}

fn polygon_coords(p: &Polygon<f64>) -> Value {
    let mut rings = vec![ring_coords(p.exterior())];
    rings.extend(p.interiors().iter().map(ring_coords));
    Value::Array(rings)
}

fn feature(role: &str, geometry: Value, mut props: Value) -> Value {
    props["role"] = json!(role);
    json!({"type": "Feature", "properties": props, "geometry": geometry})
}

/// A planned path as a GeoJSON `path` feature with its length and status.
///
/// ```
/// use geo::coord;
/// let f = viaplan_map::path_feature(&[coord! {x: 0., y: 0.}, coord! {x: 3., y: 4.}], Some(5.0), "ok");
/// assert_eq!(f["properties"]["length"], 5.0);
/// ```
pub fn path_feature(via_points: &[Coord<f64>], length: Option<f64>, status: &str) -> Value {
    let line =
        json!({"type": "LineString", "coordinates": via_points.iter().map(|c| json!([c.x, c.y])).collect::<Vec<_>>()});
    feature("path", line, json!({"length": length, "status": status}))
}

impl Map {
    /// The map as a GeoJSON `FeatureCollection` (boundary, obstacles, roads, queries), followed
    /// by the given extra features (for example [`path_feature`]s).
    pub fn to_geojson(&self, extra: Vec<Value>) -> Value {
        let mut features = Vec::new();
        if let Some(b) = &self.boundary {
            features.push(feature("boundary", json!({"type": "Polygon", "coordinates": polygon_coords(b)}), json!({})));
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            features.push(feature(
                "obstacle",
                json!({"type": "Polygon", "coordinates": polygon_coords(&o.polygon)}),
                json!({"index": i}),
            ));
        }
        for r in &self.roads {
            let line = json!({"type": "LineString", "coordinates": r.points.iter().map(|c| json!([c.x, c.y])).collect::<Vec<_>>()});
            features.push(feature("road", line, json!({"oneway": r.oneway, "name": r.name})));
        }
        for q in &self.queries {
            let line = json!({"type": "LineString", "coordinates": [[q.start.x, q.start.y], [q.goal.x, q.goal.y]]});
            features.push(feature("query", line, json!({})));
        }
        features.extend(extra);
        let mut doc = json!({"type": "FeatureCollection", "features": features});
        if let Some(a) = &self.attribution {
            doc["attribution"] = json!(a);
        }
        doc
    }
}
