//! The native JSON map format (see `docs/map-format.md`).

use crate::validate::{build_polygon, clean_ring};
use crate::{
    Direction, Junctions, Map, MapError, Obstacle, ObstacleKind, Problem, Projection, Query, Road, Shape,
    TurnRestriction, Vehicle, VehicleKind,
};
use geo::{Coord, Polygon};
use serde_json::{Map as JsonObject, Value, json};
use std::path::Path;

/// Default number of sides of a circle's polygon.
pub const DEFAULT_CIRCLE_SIDES: usize = 16;

impl Map {
    /// Reads a map file: native JSON, or GeoJSON when the document is a `FeatureCollection`.
    ///
    /// # Errors
    /// [`MapError::Io`] when the file cannot be read, [`MapError::Syntax`] for text that is not
    /// JSON, [`MapError::Invalid`] listing every problem (with the obstacle, vertex and
    /// coordinate) for a map that cannot be used.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Map, MapError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| MapError::Io { path: path.to_owned(), source })?;
        Map::from_json_str(&text).map_err(|e| e.in_file(path))
    }

    /// Parses a map from JSON text (native or GeoJSON).
    ///
    /// ```
    /// let map = viaplan_map::Map::from_json_str(r#"{
    ///     "boundary": [[0, 0], [10, 0], [10, 10], [0, 10]],
    ///     "obstacles": [[[4, 4], [6, 4], [6, 6], [4, 6]],
    ///                   {"circle": {"center": [2, 8], "radius": 1, "sides": 8}}],
    ///     "queries": [{"start": [1, 1], "goal": [9, 9]}]
    /// }"#).unwrap();
    /// assert_eq!(map.obstacles.len(), 2);
    ///
    /// let err = viaplan_map::Map::from_json_str(r#"{"obstacles": [[[0, 0], [1, 1], [1, 0], [0, 1]]]}"#)
    ///     .unwrap_err();
    /// assert!(err.to_string().contains("obstacle 0: is self-intersecting"));
    /// ```
    ///
    /// # Errors
    /// As [`Map::from_path`], without the file name.
    pub fn from_json_str(text: &str) -> Result<Map, MapError> {
        let doc: Value = serde_json::from_str(text).map_err(|e| MapError::Syntax {
            path: None,
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        if doc.get("type").and_then(Value::as_str) == Some("FeatureCollection") {
            return crate::geojson::from_geojson(&doc);
        }
        from_value(&doc)
    }

    /// The map as native JSON (what [`Map::from_json_str`] reads back to an equal map).
    pub fn to_json(&self) -> Value {
        let ring = |ls: &geo::LineString<f64>| -> Value {
            let n = ls.0.len().saturating_sub(1);
            Value::Array(ls.0[..n].iter().map(|c| json!([c.x, c.y])).collect())
        };
        let mut doc = JsonObject::new();
        doc.insert("format".into(), json!("viaplan-map/1"));
        if let Some(a) = &self.attribution {
            doc.insert("attribution".into(), json!(a));
        }
        if self.y_down {
            doc.insert("y_down".into(), json!(true));
        }
        if self.junctions == Junctions::SharedVertices {
            doc.insert("junctions".into(), json!("shared_vertices"));
        }
        if let Some(p) = &self.projection {
            doc.insert("projection".into(), json!({"kind": "equirectangular", "origin": p.origin, "radius": p.radius}));
        }
        if !self.restrictions.is_empty() {
            let list: Vec<Value> = self
                .restrictions
                .iter()
                .map(|r| json!({"from": r.from, "via": [r.via.x, r.via.y], "to": r.to, "kind": if r.only { "only" } else { "no" }}))
                .collect();
            doc.insert("restrictions".into(), Value::Array(list));
        }
        doc.insert("boundary".into(), self.boundary.as_ref().map_or(Value::Null, |b| ring(b.exterior())));
        let obstacles: Vec<Value> = self
            .obstacles
            .iter()
            .map(|o| match o.shape {
                Shape::Circle { center, radius, sides } => {
                    json!({"circle": {"center": [center.x, center.y], "radius": radius, "sides": sides}})
                }
                Shape::Polygon if o.polygon.interiors().is_empty() && o.kind == ObstacleKind::Generic => {
                    ring(o.polygon.exterior())
                }
                Shape::Polygon => {
                    let mut rings = vec![ring(o.polygon.exterior())];
                    rings.extend(o.polygon.interiors().iter().map(ring));
                    let mut v = json!({ "polygon": rings });
                    if let Some(k) = o.kind.name() {
                        v["kind"] = json!(k);
                    }
                    v
                }
            })
            .collect();
        doc.insert("obstacles".into(), Value::Array(obstacles));
        if !self.roads.is_empty() {
            let roads: Vec<Value> = self
                .roads
                .iter()
                .map(|r| {
                    let mut o = JsonObject::new();
                    o.insert("points".into(), r.points.iter().map(|c| json!([c.x, c.y])).collect());
                    if r.oneway {
                        o.insert("oneway".into(), json!(true));
                    }
                    if let Some(n) = &r.name {
                        o.insert("name".into(), json!(n));
                    }
                    if r.bridge {
                        o.insert("bridge".into(), json!(true));
                    }
                    if r.tunnel {
                        o.insert("tunnel".into(), json!(true));
                    }
                    Value::Object(o)
                })
                .collect();
            doc.insert("roads".into(), Value::Array(roads));
        }
        if let Some(v) = &self.vehicle {
            let kind = match v.kind {
                VehicleKind::Differential => "differential",
                VehicleKind::Omnidirectional => "omnidirectional",
                VehicleKind::Steered => "steered",
            };
            let mut o = json!({"kind": kind, "width": v.width, "length": v.length, "scaling_width": v.scaling_width});
            if let Some(r) = v.rear_overhang {
                o["rear_overhang"] = json!(r);
            }
            if let Some(r) = v.min_turning_radius {
                o["min_turning_radius"] = json!(r);
            }
            doc.insert("vehicle".into(), o);
        }
        let queries: Vec<Value> = self
            .queries
            .iter()
            .map(|q| {
                let mut o = json!({"start": [q.start.x, q.start.y], "goal": [q.goal.x, q.goal.y]});
                if let Some(h) = q.start_heading {
                    o["start_heading"] = json!(h);
                }
                if let Some(h) = q.goal_heading {
                    o["goal_heading"] = json!(h);
                }
                match q.direction {
                    Direction::Forward => {}
                    Direction::Reverse => o["direction"] = json!("reverse"),
                    Direction::Mixed => o["direction"] = json!("mixed"),
                }
                o
            })
            .collect();
        doc.insert("queries".into(), Value::Array(queries));
        Value::Object(doc)
    }

    /// Writes the map as native JSON.
    ///
    /// # Errors
    /// [`MapError::Io`] when the file cannot be written.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), MapError> {
        let path = path.as_ref();
        let text = serde_json::to_string(&self.to_json()).unwrap_or_default();
        std::fs::write(path, text + "\n").map_err(|source| MapError::Io { path: path.to_owned(), source })
    }
}

/// Reads a coordinate pair `[x, y]`; records a problem and returns `None` otherwise.
pub(crate) fn coord(v: &Value, at: &str, problems: &mut Vec<Problem>) -> Option<Coord<f64>> {
    let arr = match v.as_array() {
        Some(a) if a.len() == 2 || a.len() == 3 => a,
        _ => {
            problems.push(Problem::new(at, format!("expected a coordinate [x, y], found {}", short(v))));
            return None;
        }
    };
    let mut xy = [0.0; 2];
    for (k, name) in ["x", "y"].iter().enumerate() {
        match arr[k].as_f64() {
            Some(f) if f.is_finite() => xy[k] = f,
            Some(f) => {
                problems.push(Problem::new(at, format!("coordinate {name} is {f}, not a finite number")));
                return None;
            }
            None => {
                problems.push(Problem::new(at, format!("coordinate {name} is {}, not a number", short(&arr[k]))));
                return None;
            }
        }
    }
    Some(Coord { x: xy[0], y: xy[1] })
}

/// Reads a list of coordinates (a ring or a polyline), naming each vertex in problems.
pub(crate) fn coords(v: &Value, at: &str, problems: &mut Vec<Problem>) -> Option<Vec<Coord<f64>>> {
    let Some(arr) = v.as_array() else {
        problems.push(Problem::new(at, format!("expected a list of [x, y] vertices, found {}", short(v))));
        return None;
    };
    let before = problems.len();
    let pts: Vec<Coord<f64>> =
        arr.iter().enumerate().filter_map(|(i, c)| coord(c, &format!("{at}, vertex {i}"), problems)).collect();
    (problems.len() == before).then_some(pts)
}

fn short(v: &Value) -> String {
    let s = v.to_string();
    if s.len() > 40 { format!("{}...", &s[..s.char_indices().nth(37).map_or(s.len(), |(i, _)| i)]) } else { s }
}

fn number(v: &Value, at: &str, what: &str, positive: bool, problems: &mut Vec<Problem>) -> Option<f64> {
    match v.as_f64() {
        Some(f) if f.is_finite() && (!positive || f > 0.0) => Some(f),
        _ => {
            let need = if positive { "a positive number" } else { "a finite number" };
            problems.push(Problem::new(at, format!("{what} must be {need}, found {}", short(v))));
            None
        }
    }
}

/// Reads a polygon given as rings (exterior first).
pub(crate) fn polygon_from_rings(rings: &[Value], at: &str, problems: &mut Vec<Problem>) -> Option<Polygon<f64>> {
    let mut cleaned = Vec::new();
    for (r, ring) in rings.iter().enumerate() {
        let name = if r == 0 { at.to_string() } else { format!("{at}, hole {}", r - 1) };
        let pts = coords(ring, &name, problems)?;
        cleaned.push(clean_ring(&pts, &name, problems)?);
    }
    if cleaned.is_empty() {
        problems.push(Problem::new(at, "has no rings"));
        return None;
    }
    build_polygon(cleaned, at, problems)
}

/// The `"kind"` of an obstacle object (absent: generic).
fn obstacle_kind(v: &Value, at: &str, problems: &mut Vec<Problem>) -> Option<ObstacleKind> {
    match v.get("kind").and_then(Value::as_str) {
        None => Some(ObstacleKind::Generic),
        Some("building") => Some(ObstacleKind::Building),
        Some("water") => Some(ObstacleKind::Water),
        Some("barrier") => Some(ObstacleKind::Barrier),
        Some(other) => {
            problems.push(Problem::new(at, format!("kind \"{other}\" is not one of building, water, barrier")));
            None
        }
    }
}

fn obstacle(v: &Value, at: &str, problems: &mut Vec<Problem>) -> Option<Obstacle> {
    if let Some(c) = v.get("circle") {
        let center = coord(c.get("center").unwrap_or(&Value::Null), &format!("{at}, center"), problems);
        let radius = number(c.get("radius").unwrap_or(&Value::Null), at, "radius", true, problems);
        let sides = match c.get("sides") {
            None => Some(DEFAULT_CIRCLE_SIDES),
            Some(s) => match s.as_u64() {
                Some(n) if (3..=100_000).contains(&n) => Some(n as usize),
                _ => {
                    problems.push(Problem::new(at, format!("sides must be a whole number from 3, found {}", short(s))));
                    None
                }
            },
        };
        let (center, radius, sides) = (center?, radius?, sides?);
        let polygon = viaplan_geom::circle_polygon(center, radius, sides);
        return Some(Obstacle { polygon, shape: Shape::Circle { center, radius, sides }, kind: ObstacleKind::Generic });
    }
    if let Some(rings) = v.get("polygon") {
        let Some(rings) = rings.as_array() else {
            problems.push(Problem::new(at, "\"polygon\" must be a list of rings"));
            return None;
        };
        let kind = obstacle_kind(v, at, problems)?;
        return polygon_from_rings(rings, at, problems).map(|polygon| Obstacle {
            polygon,
            shape: Shape::Polygon,
            kind,
        });
    }
    if v.is_array() {
        return polygon_from_rings(std::slice::from_ref(v), at, problems).map(Obstacle::polygon);
    }
    problems.push(Problem::new(
        at,
        format!("expected a ring [[x, y], ...], {{\"circle\": ...}} or {{\"polygon\": ...}}, found {}", short(v)),
    ));
    None
}

fn road(v: &Value, at: &str, problems: &mut Vec<Problem>) -> Option<Road> {
    let flag = |k: &str| v.get(k).and_then(Value::as_bool).unwrap_or(false);
    let (bridge, tunnel) = (flag("bridge"), flag("tunnel"));
    let (pts_v, oneway, name) = match v {
        Value::Array(_) => (v, false, None),
        Value::Object(o) => (
            o.get("points").unwrap_or(&Value::Null),
            o.get("oneway").and_then(Value::as_bool).unwrap_or(false),
            o.get("name").and_then(Value::as_str).map(str::to_owned),
        ),
        _ => {
            problems.push(Problem::new(at, format!("expected a polyline or {{\"points\": ...}}, found {}", short(v))));
            return None;
        }
    };
    let mut points = coords(pts_v, at, problems)?;
    points.dedup();
    if points.len() < 2 {
        problems.push(Problem::new(at, format!("has {} distinct points, needs at least 2", points.len())));
        return None;
    }
    Some(Road { points, oneway, name, bridge, tunnel })
}

fn vehicle(v: &Value, problems: &mut Vec<Problem>) -> Option<Vehicle> {
    let at = "vehicle";
    let kind = match v.get("kind").and_then(Value::as_str) {
        None | Some("differential") => VehicleKind::Differential,
        Some("omnidirectional") => VehicleKind::Omnidirectional,
        Some("steered") => VehicleKind::Steered,
        Some(other) => {
            problems.push(Problem::new(
                at,
                format!("kind \"{other}\" is not one of differential, omnidirectional, steered"),
            ));
            return None;
        }
    };
    let get = |k: &str| v.get(k).filter(|x| !x.is_null());
    let width = get("width").map_or(Some(0.0), |w| number(w, at, "width", false, problems))?;
    let length = get("length").map_or(Some(width), |w| number(w, at, "length", false, problems))?;
    if width < 0.0 || length < 0.0 {
        problems.push(Problem::new(at, "width and length must not be negative"));
        return None;
    }
    let min_turning_radius = match get("min_turning_radius") {
        None => None,
        Some(r) => Some(number(r, at, "min_turning_radius", true, problems)?),
    };
    let scaling_width = match (get("scaling_width"), get("safety_margin")) {
        (Some(s), _) => number(s, at, "scaling_width", false, problems)?,
        (None, Some(m)) => Vehicle::scaling_width_for(width, length, number(m, at, "safety_margin", false, problems)?),
        (None, None) => Vehicle::scaling_width_for(width, length, 0.0),
    };
    if scaling_width < 0.0 {
        problems.push(Problem::new(at, format!("scaling_width must not be negative, found {scaling_width}")));
        return None;
    }
    let rear_overhang = match get("rear_overhang") {
        None => None,
        Some(r) => Some(number(r, at, "rear_overhang", false, problems)?),
    };
    if let Some(r) = rear_overhang.filter(|r| !(0.0..=length).contains(r)) {
        problems.push(Problem::new(at, format!("rear_overhang {r} is not between 0 and the length {length}")));
        return None;
    }
    Some(Vehicle { kind, width, length, min_turning_radius, scaling_width, rear_overhang })
}

fn query(v: &Value, at: &str, projection: Option<&Projection>, problems: &mut Vec<Problem>) -> Option<Query> {
    let mut start = coord(v.get("start").unwrap_or(&Value::Null), &format!("{at}, start"), problems);
    let mut goal = coord(v.get("goal").unwrap_or(&Value::Null), &format!("{at}, goal"), problems);
    // `"lonlat": true`: start and goal are longitude and latitude, projected with the map's
    // projection.
    if v.get("lonlat").and_then(Value::as_bool) == Some(true) {
        match projection {
            Some(p) => {
                start = start.map(|c| p.to_map([c.x, c.y]));
                goal = goal.map(|c| p.to_map([c.x, c.y]));
            }
            None => {
                problems.push(Problem::new(at, "is in longitude and latitude, but the map has no projection"));
                return None;
            }
        }
    }
    let heading = |k: &str, problems: &mut Vec<Problem>| -> Result<Option<f64>, ()> {
        match v.get(k).filter(|x| !x.is_null()) {
            None => Ok(None),
            Some(h) => number(h, at, k, false, problems).map(Some).ok_or(()),
        }
    };
    let sh = heading("start_heading", problems);
    let gh = heading("goal_heading", problems);
    let direction = match v.get("direction").and_then(Value::as_str) {
        None | Some("forward") => Some(Direction::Forward),
        Some("reverse") => Some(Direction::Reverse),
        Some("mixed") => Some(Direction::Mixed),
        Some(other) => {
            problems.push(Problem::new(at, format!("direction \"{other}\" is not forward, reverse or mixed")));
            None
        }
    };
    Some(Query { start: start?, goal: goal?, start_heading: sh.ok()?, goal_heading: gh.ok()?, direction: direction? })
}

fn from_value(doc: &Value) -> Result<Map, MapError> {
    let mut problems = Vec::new();
    let Some(obj) = doc.as_object() else {
        problems.push(Problem::new("", "the document must be a JSON object with \"obstacles\" and \"queries\""));
        return Err(MapError::Invalid { path: None, problems });
    };
    let boundary = match obj.get("boundary") {
        None | Some(Value::Null) => None,
        Some(b) => {
            let p = polygon_from_rings(std::slice::from_ref(b), "boundary", &mut problems);
            if p.is_none() && !problems.iter().any(|p| p.at.starts_with("boundary")) {
                problems.push(Problem::new("boundary", "does not enclose anything"));
            }
            p
        }
    };
    let list = |key: &str, problems: &mut Vec<Problem>| -> Vec<Value> {
        match obj.get(key) {
            None | Some(Value::Null) => vec![],
            Some(Value::Array(a)) => a.clone(),
            Some(other) => {
                problems.push(Problem::new(key, format!("must be a list, found {}", short(other))));
                vec![]
            }
        }
    };
    let obstacles: Vec<Obstacle> = list("obstacles", &mut problems)
        .iter()
        .enumerate()
        .filter_map(|(i, v)| obstacle(v, &format!("obstacle {i}"), &mut problems))
        .collect();
    let roads: Vec<Road> = list("roads", &mut problems)
        .iter()
        .enumerate()
        .filter_map(|(i, v)| road(v, &format!("road {i}"), &mut problems))
        .collect();
    let projection = match obj.get("projection") {
        None | Some(Value::Null) => None,
        Some(v) => projection(v, &mut problems),
    };
    let queries: Vec<Query> = list("queries", &mut problems)
        .iter()
        .enumerate()
        .filter_map(|(i, v)| query(v, &format!("query {i}"), projection.as_ref(), &mut problems))
        .collect();
    let vehicle = match obj.get("vehicle") {
        None | Some(Value::Null) => None,
        Some(v) => vehicle(v, &mut problems),
    };
    let junctions = match obj.get("junctions") {
        None | Some(Value::Null) => Junctions::Crossings,
        Some(v) => match v.as_str() {
            Some("crossings") => Junctions::Crossings,
            Some("shared_vertices") => Junctions::SharedVertices,
            _ => {
                problems.push(Problem::new(
                    "junctions",
                    format!("must be \"crossings\" or \"shared_vertices\", found {}", short(v)),
                ));
                Junctions::Crossings
            }
        },
    };
    let restrictions: Vec<TurnRestriction> = list("restrictions", &mut problems)
        .iter()
        .enumerate()
        .filter_map(|(i, v)| restriction(v, &format!("restriction {i}"), roads.len(), &mut problems))
        .collect();
    if !problems.is_empty() {
        return Err(MapError::Invalid { path: None, problems });
    }
    Ok(Map {
        boundary,
        obstacles,
        roads,
        vehicle,
        queries,
        attribution: obj.get("attribution").and_then(Value::as_str).map(str::to_owned),
        y_down: obj.get("y_down").and_then(Value::as_bool).unwrap_or(false),
        junctions,
        projection,
        restrictions,
    })
}

fn projection(v: &Value, problems: &mut Vec<Problem>) -> Option<Projection> {
    let at = "projection";
    if v.get("kind").and_then(Value::as_str) != Some("equirectangular") {
        problems.push(Problem::new(at, "kind must be \"equirectangular\" (the only projection supported)"));
        return None;
    }
    let origin = coord(v.get("origin").unwrap_or(&Value::Null), &format!("{at}, origin"), problems)?;
    let radius = match v.get("radius") {
        None => Projection::MEAN_RADIUS,
        Some(r) => number(r, at, "radius", true, problems)?,
    };
    if !(-180.0..=180.0).contains(&origin.x) || !(-90.0..=90.0).contains(&origin.y) {
        problems.push(Problem::new(at, format!("origin ({}, {}) is not a longitude and latitude", origin.x, origin.y)));
        return None;
    }
    Some(Projection { origin: [origin.x, origin.y], radius })
}

pub(crate) fn restriction(v: &Value, at: &str, roads: usize, problems: &mut Vec<Problem>) -> Option<TurnRestriction> {
    let index = |k: &str, problems: &mut Vec<Problem>| match v.get(k).and_then(Value::as_u64) {
        Some(i) if (i as usize) < roads => Some(i as usize),
        _ => {
            problems
                .push(Problem::new(at, format!("{k} must be the index of a road (0 to {})", roads.saturating_sub(1))));
            None
        }
    };
    let from = index("from", problems);
    let to = index("to", problems);
    let via = coord(v.get("via").unwrap_or(&Value::Null), &format!("{at}, via"), problems);
    let only = match v.get("kind").and_then(Value::as_str) {
        Some("no") => Some(false),
        Some("only") => Some(true),
        _ => {
            problems.push(Problem::new(at, "kind must be \"no\" or \"only\""));
            None
        }
    };
    Some(TurnRestriction { from: from?, via: via?, to: to?, only: only? })
}
