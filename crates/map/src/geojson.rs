//! GeoJSON: a `FeatureCollection` whose features say their `role` in `properties`.
//!
//! Roles: `boundary` (Polygon), `obstacle` (Polygon or MultiPolygon), `road` (LineString or
//! MultiLineString, properties `oneway`, `name`), `query` (LineString or MultiPoint of two
//! points: start, goal). Foreign members `attribution` and `vehicle` of the collection are read
//! like the native keys. Plans are written back as `path` LineStrings with their length and status.

use crate::native::{coords, polygon_from_rings};
use crate::{Junctions, Map, MapError, Obstacle, ObstacleKind, Problem, Projection, Query, Road, Shape};
use geo::{Coord, LineString, Polygon};
use serde_json::{Value, json};

pub(crate) fn from_geojson(doc: &Value) -> Result<Map, MapError> {
    let mut problems = Vec::new();
    let mut map =
        Map { attribution: doc.get("attribution").and_then(Value::as_str).map(str::to_owned), ..Map::default() };
    let mut features = doc.get("features").and_then(Value::as_array).cloned().unwrap_or_default();
    // A map that records its projection is written in longitude and latitude (RFC 7946): read
    // it back into the map's metres.
    if let Some(p) = doc.get("projection") {
        let native = json!({"projection": p});
        match Map::from_json_str(&native.to_string()) {
            Ok(m) => map.projection = m.projection,
            Err(e) => problems.extend(e.problems().iter().cloned()),
        }
    }
    if let Some(p) = map.projection {
        for f in &mut features {
            if let Some(c) = f.pointer_mut("/geometry/coordinates") {
                map_positions(c, &|x, y| {
                    let m = p.to_map([x, y]);
                    [m.x, m.y]
                });
            }
        }
    }
    if doc.get("junctions").and_then(Value::as_str) == Some("shared_vertices") {
        map.junctions = Junctions::SharedVertices;
    }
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
                    map.obstacles.push(Obstacle { polygon: p, shape: Shape::Polygon, kind: kind_of(f) });
                }
            }
            ("obstacle", "MultiPolygon") => {
                for (k, poly) in c.as_array().cloned().unwrap_or_default().iter().enumerate() {
                    let rings = poly.as_array().cloned().unwrap_or_default();
                    if let Some(p) = polygon_from_rings(&rings, &format!("{at} (obstacle), part {k}"), &mut problems) {
                        map.obstacles.push(Obstacle { polygon: p, shape: Shape::Polygon, kind: kind_of(f) });
                    }
                }
            }
            ("road", "LineString") | ("road", "MultiLineString") => {
                let lines =
                    if kind == "LineString" { vec![c.clone()] } else { c.as_array().cloned().unwrap_or_default() };
                let flag = |k: &str| f.pointer(&format!("/properties/{k}")).and_then(Value::as_bool).unwrap_or(false);
                let (oneway, bridge, tunnel) = (flag("oneway"), flag("bridge"), flag("tunnel"));
                let name = f.pointer("/properties/name").and_then(Value::as_str).map(str::to_owned);
                for l in &lines {
                    if let Some(mut points) = coords(l, &format!("{at} (road)"), &mut problems) {
                        points.dedup();
                        if points.len() < 2 {
                            problems.push(Problem::new(format!("{at} (road)"), "has fewer than 2 distinct points"));
                        } else {
                            map.roads.push(Road { points, oneway, name: name.clone(), bridge, tunnel });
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
    if let Some(list) = doc.get("restrictions").and_then(Value::as_array) {
        for (i, r) in list.iter().enumerate() {
            let mut r = r.clone();
            if let (Some(p), Some(via)) = (map.projection, r.get_mut("via")) {
                map_positions(via, &|x, y| {
                    let m = p.to_map([x, y]);
                    [m.x, m.y]
                });
            }
            let at = format!("restriction {i}");
            if let Some(t) = crate::native::restriction(&r, &at, map.roads.len(), &mut problems) {
                map.restrictions.push(t);
            }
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

/// The obstacle kind in a feature's `properties.kind`.
fn kind_of(f: &Value) -> ObstacleKind {
    match f.pointer("/properties/kind").and_then(Value::as_str) {
        Some("building") => ObstacleKind::Building,
        Some("water") => ObstacleKind::Water,
        Some("barrier") => ObstacleKind::Barrier,
        _ => ObstacleKind::Generic,
    }
}

/// Applies `f` to every position of a GeoJSON `coordinates` value (any nesting).
fn map_positions(c: &mut Value, f: &dyn Fn(f64, f64) -> [f64; 2]) {
    let Some(list) = c.as_array_mut() else { return };
    if let (Some(x), Some(y)) = (list.first().and_then(Value::as_f64), list.get(1).and_then(Value::as_f64)) {
        let p = f(x, y);
        *c = json!(p);
        return;
    }
    for v in list {
        map_positions(v, f);
    }
}

/// A position as GeoJSON writes it: `[lon, lat]` for a map with a projection, else `[x, y]`.
fn position(p: Option<&Projection>, c: Coord<f64>) -> Value {
    match p {
        Some(p) => json!(p.to_lonlat(c)),
        None => json!([c.x, c.y]),
    }
}

fn ring_coords(p: Option<&Projection>, ls: &LineString<f64>) -> Value {
    Value::Array(ls.0.iter().map(|&c| position(p, c)).collect())
}

fn polygon_coords(pr: Option<&Projection>, p: &Polygon<f64>) -> Value {
    let mut rings = vec![ring_coords(pr, p.exterior())];
    rings.extend(p.interiors().iter().map(|r| ring_coords(pr, r)));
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
/// // A map without a projection writes its own coordinates; with one, longitude and latitude.
/// let f = viaplan_map::path_feature(None, &[coord! {x: 0., y: 0.}, coord! {x: 3., y: 4.}], Some(5.0), "ok");
/// assert_eq!(f["properties"]["length"], 5.0);
/// ```
pub fn path_feature(
    projection: Option<&Projection>,
    via_points: &[Coord<f64>],
    length: Option<f64>,
    status: &str,
) -> Value {
    let line = json!({"type": "LineString", "coordinates": via_points.iter().map(|&c| position(projection, c)).collect::<Vec<_>>()});
    feature("path", line, json!({"length": length, "status": status}))
}

impl Map {
    /// The map as a GeoJSON `FeatureCollection` (boundary, obstacles, roads, queries), followed
    /// by the given extra features (for example [`path_feature`]s).
    pub fn to_geojson(&self, extra: Vec<Value>) -> Value {
        let mut features = Vec::new();
        let pr = self.projection.as_ref();
        if let Some(b) = &self.boundary {
            features.push(feature(
                "boundary",
                json!({"type": "Polygon", "coordinates": polygon_coords(pr, b)}),
                json!({}),
            ));
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            let mut props = json!({"index": i});
            if let Some(k) = o.kind.name() {
                props["kind"] = json!(k);
            }
            features.push(feature(
                "obstacle",
                json!({"type": "Polygon", "coordinates": polygon_coords(pr, &o.polygon)}),
                props,
            ));
        }
        for r in &self.roads {
            let line = json!({"type": "LineString", "coordinates": r.points.iter().map(|&c| position(pr, c)).collect::<Vec<_>>()});
            let mut props = json!({"oneway": r.oneway, "name": r.name});
            if r.bridge {
                props["bridge"] = json!(true);
            }
            if r.tunnel {
                props["tunnel"] = json!(true);
            }
            features.push(feature("road", line, props));
        }
        for q in &self.queries {
            let line = json!({"type": "LineString", "coordinates": [position(pr, q.start), position(pr, q.goal)]});
            features.push(feature("query", line, json!({})));
        }
        features.extend(extra);
        let mut doc = json!({"type": "FeatureCollection", "features": features});
        if let Some(a) = &self.attribution {
            doc["attribution"] = json!(a);
        }
        if let Some(p) = pr {
            doc["projection"] = json!({"kind": "equirectangular", "origin": p.origin, "radius": p.radius});
        }
        if self.junctions == Junctions::SharedVertices {
            doc["junctions"] = json!("shared_vertices");
        }
        if !self.restrictions.is_empty() {
            let list: Vec<Value> = self
                .restrictions
                .iter()
                .map(|r| json!({"from": r.from, "via": position(pr, r.via), "to": r.to, "kind": if r.only { "only" } else { "no" }}))
                .collect();
            doc["restrictions"] = Value::Array(list);
        }
        doc
    }
}
