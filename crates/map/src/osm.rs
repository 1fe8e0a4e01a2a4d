//! OpenStreetMap extracts (`.osm.pbf` or `.osm` XML) as maps: the road network of a profile
//! (junctions where ways share nodes, turn restrictions), buildings (multipolygons with
//! courtyards), water, the sea behind the coastline, and walls, fences and railway lines, in
//! metres about the extract's centre with the projection recorded.

use crate::osm_read::{self, MemberKind, OsmData, RawRelation, RawWay, Tags, tag};
use crate::validate::{build_polygon, clean_ring};
use crate::{Junctions, Map, MapError, Obstacle, ObstacleKind, Problem, Projection, Road, Shape, TurnRestriction};
use geo::{Buffer, Contains, Coord, LineString, Polygon};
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

/// `highway=*` values a walker uses (OSRM's foot profile, without motorways and trunks).
const FOOT_HIGHWAYS: &[&str] = &[
    "footway",
    "path",
    "pedestrian",
    "steps",
    "living_street",
    "residential",
    "service",
    "unclassified",
    "track",
    "cycleway",
    "bridleway",
    "tertiary",
    "tertiary_link",
    "secondary",
    "secondary_link",
    "primary",
    "primary_link",
    "road",
];

/// Half the width of the strip a wall, fence or railway line becomes, metres.
pub const BARRIER_HALF_WIDTH: f64 = 0.25;

/// Which road network an import keeps, as OSRM's profiles choose it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Profile {
    /// Car roads, one-way rules obeyed.
    #[default]
    Car,
    /// Footways, paths, pedestrian streets, steps and the streets a walker uses, both ways.
    Foot,
}

/// Settings of the OSM import.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OsmOptions {
    /// Keep only what has a node inside `[min_lon, min_lat, max_lon, max_lat]`.
    pub bbox: Option<[f64; 4]>,
    /// The road network to keep.
    pub profile: Profile,
    /// Water areas (`natural=water`, `waterway=riverbank`, water multipolygons) are obstacles.
    pub water: bool,
    /// The sea (the side of `natural=coastline` away from land, closed along the extract's
    /// box) is an obstacle.
    pub coastline: bool,
    /// Walls, fences and railway lines (not on bridges or in tunnels) are thin obstacles.
    pub barriers: bool,
}

impl Default for OsmOptions {
    fn default() -> Self {
        OsmOptions { bbox: None, profile: Profile::Car, water: true, coastline: true, barriers: true }
    }
}

/// What an OSM import kept and dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OsmReport {
    /// Roads kept (one per way).
    pub roads: usize,
    /// Of which one-way.
    pub oneway: usize,
    /// Of which on bridges.
    pub bridges: usize,
    /// Of which in tunnels.
    pub tunnels: usize,
    /// Building footprints kept (multipolygons counted once, with their courtyards).
    pub buildings: usize,
    /// Building outlines dropped as invalid (self-intersecting, fewer than 3 vertices) or with
    /// nodes missing from the extract.
    pub dropped_buildings: usize,
    /// Ways dropped because nodes were missing from the extract.
    pub dropped_roads: usize,
    /// Water areas kept.
    pub water: usize,
    /// Sea polygons made from the coastline.
    pub sea: usize,
    /// Walls, fences and railway lines kept.
    pub barriers: usize,
    /// Turn restrictions kept.
    pub restrictions: usize,
    /// Turn restrictions dropped (via a way, or roads not in the network).
    pub dropped_restrictions: usize,
}

/// Imports an OpenStreetMap extract (PBF or XML, told apart by content). Roads: ways of the
/// profile's `highway` values (car: `oneway=yes|true|1`, `oneway=-1`, roundabouts and motorways
/// one-way; foot: both ways), meeting only where they share nodes ([`Junctions::SharedVertices`]),
/// with `bridge` and `tunnel` kept. Obstacles: buildings (closed ways and multipolygon
/// relations, courtyards as holes), and as [`OsmOptions`] says, water, the sea and barriers.
/// Turn restrictions (`restriction=no_*|only_*` via a node) are kept. Coordinates are projected
/// with an equirectangular projection about the centre of what was kept (x east, y north, in
/// metres), recorded as the map's [`Projection`]; [`OSM_ATTRIBUTION`] is set.
///
/// # Errors
/// [`MapError::Io`] for an unreadable file, [`MapError::Invalid`] for a file that is neither
/// valid OSM XML nor valid (or is a truncated) PBF, or an extract with no roads of the profile.
pub fn import_osm(path: impl AsRef<Path>, options: &OsmOptions) -> Result<(Map, OsmReport), MapError> {
    let path = path.as_ref();
    let data = osm_read::read(path)?;
    let invalid =
        |what: String| MapError::Invalid { path: Some(path.to_owned()), problems: vec![Problem::new("", what)] };
    let mut import = Import::new(&data, options);
    import.run();
    if import.map.roads.is_empty() {
        let what = match options.profile {
            Profile::Car => "the extract has no car roads (highway=motorway ... service) to plan on",
            Profile::Foot => "the extract has no footways or streets (highway=footway, path, ...) to plan on",
        };
        return Err(invalid(what.into()));
    }
    Ok((import.map, import.report))
}

/// `yes`-like values of a tag (`bridge=viaduct` is a bridge too).
fn truthy(v: Option<&str>) -> bool {
    v.is_some_and(|v| v != "no" && v != "false" && v != "0")
}

struct Import<'a> {
    data: &'a OsmData,
    options: &'a OsmOptions,
    way_index: HashMap<i64, usize>,
    origin: (f64, f64),
    kx: f64,
    ky: f64,
    map: Map,
    report: OsmReport,
}

impl<'a> Import<'a> {
    fn new(data: &'a OsmData, options: &'a OsmOptions) -> Self {
        let way_index = data.ways.iter().enumerate().map(|(i, w)| (w.id, i)).collect();
        Import {
            data,
            options,
            way_index,
            origin: (0.0, 0.0),
            kx: 1.0,
            ky: 1.0,
            map: Map { attribution: Some(OSM_ATTRIBUTION.to_owned()), ..Map::default() },
            report: OsmReport::default(),
        }
    }

    fn inside(&self, &(lon, lat): &(f64, f64)) -> bool {
        self.options.bbox.is_none_or(|b| lon >= b[0] && lat >= b[1] && lon <= b[2] && lat <= b[3])
    }

    fn kept(&self, w: &RawWay) -> bool {
        w.refs.iter().filter_map(|r| self.data.nodes.get(r)).any(|n| self.inside(n))
    }

    fn project(&self, &(lon, lat): &(f64, f64)) -> Coord<f64> {
        Coord { x: (lon - self.origin.0) * self.kx, y: (lat - self.origin.1) * self.ky }
    }

    /// The projected points of a way, `None` when a node is missing from the extract.
    fn points(&self, refs: &[i64]) -> Option<Vec<Coord<f64>>> {
        refs.iter().map(|r| self.data.nodes.get(r).map(|n| self.project(n))).collect()
    }

    fn road_kind(&self, tags: &Tags) -> Option<i8> {
        let h = tag(tags, "highway")?;
        if tag(tags, "area") == Some("yes") {
            return None;
        }
        match self.options.profile {
            Profile::Car => {
                if !CAR_HIGHWAYS.contains(&h) {
                    return None;
                }
                let mut oneway = match tag(tags, "oneway") {
                    Some("yes" | "true" | "1") => 1,
                    Some("-1" | "reverse") => -1,
                    _ => 0,
                };
                let roundabout = matches!(tag(tags, "junction"), Some("roundabout" | "circular"));
                if oneway == 0 && (roundabout || h == "motorway") && tag(tags, "oneway") != Some("no") {
                    oneway = 1;
                }
                Some(oneway)
            }
            Profile::Foot => {
                let footway = FOOT_HIGHWAYS.contains(&h) || matches!(tag(tags, "foot"), Some("yes" | "designated"));
                if !footway || matches!(tag(tags, "foot"), Some("no" | "private")) {
                    return None;
                }
                Some(match tag(tags, "oneway:foot") {
                    Some("yes") => 1,
                    Some("-1") => -1,
                    _ => 0,
                })
            }
        }
    }

    fn is_water(tags: &Tags) -> bool {
        tag(tags, "natural") == Some("water")
            || matches!(tag(tags, "waterway"), Some("riverbank" | "dock"))
            || matches!(tag(tags, "landuse"), Some("reservoir" | "basin"))
    }

    fn is_barrier(tags: &Tags) -> bool {
        let on_ground = !truthy(tag(tags, "bridge")) && !truthy(tag(tags, "tunnel"));
        let barrier = matches!(tag(tags, "barrier"), Some("wall" | "fence" | "city_wall" | "retaining_wall"));
        let rail = matches!(tag(tags, "railway"), Some("rail" | "light_rail" | "narrow_gauge" | "monorail"));
        on_ground && (barrier || rail)
    }

    fn run(&mut self) {
        let data = self.data;
        // The projection centre: the middle of the box of the kept roads and buildings (so a
        // map's metres do not move when more layers are read).
        let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
        let framing = |w: &RawWay| {
            self.road_kind(&w.tags).is_some()
                || (truthy(tag(&w.tags, "building")) && w.refs.len() >= 4 && w.refs.first() == w.refs.last())
        };
        for w in data.ways.iter().filter(|w| self.kept(w) && framing(w)) {
            for &(lon, lat) in w.refs.iter().filter_map(|r| data.nodes.get(r)) {
                lo = (lo.0.min(lon), lo.1.min(lat));
                hi = (hi.0.max(lon), hi.1.max(lat));
            }
        }
        if !lo.0.is_finite() {
            return;
        }
        self.origin = ((lo.0 + hi.0) / 2.0, (lo.1 + hi.1) / 2.0);
        let projection = Projection { origin: [self.origin.0, self.origin.1], radius: Projection::MEAN_RADIUS };
        let probe = projection.to_map([self.origin.0 + 1.0, self.origin.1 + 1.0]);
        (self.kx, self.ky) = (probe.x, probe.y);
        self.map.projection = Some(projection);
        self.map.junctions = Junctions::SharedVertices;
        // Ways that are members of multipolygons are read as rings of those; their own tags
        // still count where the relation has none.
        let mut road_of_way: HashMap<i64, usize> = HashMap::new();
        for w in &data.ways {
            if !self.kept(w) {
                continue;
            }
            let tags = &w.tags;
            if let Some(oneway) = self.road_kind(tags) {
                match self.points(&w.refs) {
                    Some(mut points) => {
                        points.dedup();
                        if points.len() < 2 {
                            self.report.dropped_roads += 1;
                            continue;
                        }
                        if oneway < 0 {
                            points.reverse();
                        }
                        let (bridge, tunnel) = (truthy(tag(tags, "bridge")), truthy(tag(tags, "tunnel")));
                        self.report.roads += 1;
                        self.report.oneway += usize::from(oneway != 0);
                        self.report.bridges += usize::from(bridge);
                        self.report.tunnels += usize::from(tunnel);
                        road_of_way.insert(w.id, self.map.roads.len());
                        self.map.roads.push(Road {
                            points,
                            oneway: oneway != 0,
                            name: tag(tags, "name").map(str::to_owned),
                            bridge,
                            tunnel,
                        });
                    }
                    None => self.report.dropped_roads += 1,
                }
            } else if w.refs.len() >= 4 && w.refs.first() == w.refs.last() {
                let kind = if truthy(tag(tags, "building")) {
                    Some(ObstacleKind::Building)
                } else if self.options.water && Self::is_water(tags) {
                    Some(ObstacleKind::Water)
                } else {
                    None
                };
                if let Some(kind) = kind {
                    let rings = self.points(&w.refs).map(|r| vec![r]);
                    self.area(rings, vec![], kind, &format!("way {}", w.id));
                }
            }
            if self.options.barriers && Self::is_barrier(tags) {
                if let Some(points) = self.points(&w.refs) {
                    self.barrier(points);
                }
            }
        }
        for r in &data.relations {
            match tag(&r.tags, "type") {
                Some("multipolygon") => self.multipolygon(r),
                Some("restriction") => self.restriction(r, &road_of_way),
                _ => {}
            }
        }
        if self.options.coastline {
            self.coastline();
        }
    }

    /// An area obstacle from rings of projected points (outer rings, inner rings).
    fn area(
        &mut self,
        outers: Option<Vec<Vec<Coord<f64>>>>,
        inners: Vec<Vec<Coord<f64>>>,
        kind: ObstacleKind,
        at: &str,
    ) {
        let Some(outers) = outers else {
            self.dropped(kind);
            return;
        };
        let mut problems = Vec::new();
        let inner: Vec<Vec<Coord<f64>>> = inners.iter().filter_map(|r| clean_ring(r, at, &mut problems)).collect();
        for outer in outers {
            let Some(outer) = clean_ring(&outer, at, &mut problems) else {
                self.dropped(kind);
                continue;
            };
            let shell = Polygon::new(LineString::from(outer.clone()), vec![]);
            let mut rings = vec![outer];
            rings.extend(inner.iter().filter(|h| shell.contains(&h[0])).cloned());
            match build_polygon(rings, at, &mut problems) {
                Some(polygon) => {
                    match kind {
                        ObstacleKind::Building => self.report.buildings += 1,
                        ObstacleKind::Water => self.report.water += 1,
                        _ => {}
                    }
                    self.map.obstacles.push(Obstacle { polygon, shape: Shape::Polygon, kind });
                }
                None => self.dropped(kind),
            }
        }
    }

    fn dropped(&mut self, kind: ObstacleKind) {
        if kind == ObstacleKind::Building {
            self.report.dropped_buildings += 1;
        }
    }

    /// A wall, fence or railway line as a strip `2 BARRIER_HALF_WIDTH` wide.
    fn barrier(&mut self, points: Vec<Coord<f64>>) {
        let mut points = points;
        points.dedup();
        if points.len() < 2 {
            return;
        }
        let strip = LineString::from(points).buffer(BARRIER_HALF_WIDTH);
        let mut problems = Vec::new();
        for p in strip.0 {
            let mut rings = vec![p.exterior().0.clone()];
            rings.extend(p.interiors().iter().map(|h| h.0.clone()));
            let cleaned: Option<Vec<Vec<Coord<f64>>>> =
                rings.iter().map(|r| clean_ring(r, "barrier", &mut problems)).collect();
            if let Some(polygon) = cleaned.and_then(|r| build_polygon(r, "barrier", &mut problems)) {
                self.report.barriers += 1;
                self.map.obstacles.push(Obstacle { polygon, shape: Shape::Polygon, kind: ObstacleKind::Barrier });
            }
        }
    }

    fn multipolygon(&mut self, r: &RawRelation) {
        let outer_tags = |role: &str| {
            r.members
                .iter()
                .filter(|m| m.kind == MemberKind::Way && (m.role == role || (role == "outer" && m.role.is_empty())))
                .filter_map(|m| self.way_index.get(&m.id).map(|&i| &self.data.ways[i]))
                .collect::<Vec<_>>()
        };
        let outers = outer_tags("outer");
        let inners = outer_tags("inner");
        // The relation's tags, or (old style) those of its outer way.
        let tagged = |f: &dyn Fn(&Tags) -> bool| f(&r.tags) || (r.tags.len() <= 1 && outers.iter().any(|w| f(&w.tags)));
        let kind = if tagged(&|t: &Tags| truthy(tag(t, "building"))) {
            ObstacleKind::Building
        } else if self.options.water && tagged(&|t: &Tags| Self::is_water(t)) {
            ObstacleKind::Water
        } else {
            return;
        };
        if !outers.iter().chain(&inners).any(|w| self.kept(w)) {
            return;
        }
        let rings = |ways: &[&RawWay]| -> Option<Vec<Vec<Coord<f64>>>> {
            let refs: Vec<&[i64]> = ways.iter().map(|w| w.refs.as_slice()).collect();
            assemble_rings(&refs)?.iter().map(|ids| self.points(ids)).collect()
        };
        let inner_rings = rings(&inners).unwrap_or_default();
        self.area(rings(&outers), inner_rings, kind, &format!("relation {}", r.id));
    }

    fn restriction(&mut self, r: &RawRelation, road_of_way: &HashMap<i64, usize>) {
        let Some(kind) = tag(&r.tags, "restriction") else { return };
        let only = kind.starts_with("only_");
        if !only && !kind.starts_with("no_") {
            return;
        }
        fn member<'r>(
            r: &'r RawRelation,
            role: &'static str,
            k: MemberKind,
        ) -> impl Iterator<Item = &'r crate::osm_read::Member> {
            r.members.iter().filter(move |m| m.role == role && m.kind == k)
        }
        let from: Vec<usize> =
            member(r, "from", MemberKind::Way).filter_map(|m| road_of_way.get(&m.id).copied()).collect();
        let to: Vec<usize> = member(r, "to", MemberKind::Way).filter_map(|m| road_of_way.get(&m.id).copied()).collect();
        let via: Vec<Coord<f64>> = member(r, "via", MemberKind::Node)
            .filter_map(|m| self.data.nodes.get(&m.id).map(|n| self.project(n)))
            .collect();
        match (from.as_slice(), via.as_slice(), to.as_slice()) {
            ([f], [v], [t]) if f != t || !only => {
                let on = |road: usize| self.map.roads[road].points.contains(v);
                if on(*f) && on(*t) {
                    self.map.restrictions.push(TurnRestriction { from: *f, via: *v, to: *t, only });
                    self.report.restrictions += 1;
                } else {
                    self.report.dropped_restrictions += 1;
                }
            }
            _ => self.report.dropped_restrictions += 1,
        }
    }

    /// The sea: coastline ways (land on their left) joined into chains; chains that end inside
    /// the extract are closed along its box, clockwise (the sea on the right); closed chains are
    /// islands (holes) or, drawn clockwise, seas of their own.
    fn coastline(&mut self) {
        let data = self.data;
        let coast: Vec<&RawWay> =
            data.ways.iter().filter(|w| tag(&w.tags, "natural") == Some("coastline") && self.kept(w)).collect();
        if coast.is_empty() {
            return;
        }
        // Chains of present nodes (a way cut by the extract's edge splits at the missing nodes).
        let mut pieces: Vec<Vec<i64>> = Vec::new();
        for w in &coast {
            let mut cur = Vec::new();
            for r in &w.refs {
                if data.nodes.contains_key(r) {
                    cur.push(*r);
                } else if !cur.is_empty() {
                    pieces.push(std::mem::take(&mut cur));
                }
            }
            if cur.len() >= 2 {
                pieces.push(cur);
            }
        }
        let chains = join_chains(pieces);
        // The box: the option's, the file's bounds, or the nodes'.
        let bounds = self.options.bbox.or(data.bounds).unwrap_or_else(|| {
            let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
            for &(lon, lat) in data.nodes.values() {
                b = [b[0].min(lon), b[1].min(lat), b[2].max(lon), b[3].max(lat)];
            }
            b
        });
        let lo = self.project(&(bounds[0], bounds[1]));
        let hi = self.project(&(bounds[2], bounds[3]));
        let mut islands: Vec<Vec<Coord<f64>>> = Vec::new();
        let mut seas: Vec<Vec<Coord<f64>>> = Vec::new();
        let mut open: Vec<Vec<Coord<f64>>> = Vec::new();
        for c in chains {
            let Some(mut pts) = self.points(&c) else { continue };
            pts.dedup();
            if pts.len() < 2 {
                continue;
            }
            if c.first() == c.last() {
                pts.pop();
                if viaplan_geom::signed_area2(&pts) > 0.0 { islands.push(pts) } else { seas.push(pts) }
            } else {
                open.push(pts);
            }
        }
        if !open.is_empty() {
            seas.extend(close_along_box(&open, lo, hi));
        } else if !islands.is_empty() && seas.is_empty() {
            // Only islands: the sea is the box around them.
            seas.push(vec![lo, Coord { x: hi.x, y: lo.y }, hi, Coord { x: lo.x, y: hi.y }]);
        }
        for sea in seas {
            let shell = Polygon::new(LineString::from(sea.clone()), vec![]);
            let holes: Vec<Vec<Coord<f64>>> = islands.iter().filter(|i| shell.contains(&i[0])).cloned().collect();
            let before = self.report.water;
            self.area(Some(vec![sea]), holes, ObstacleKind::Water, "coastline");
            self.report.sea += self.report.water - before;
            self.report.water = before;
        }
    }
}

/// Joins ways (node id lists) into closed rings by their end nodes, reversing ways as needed.
/// `None` when the ways do not close.
fn assemble_rings(ways: &[&[i64]]) -> Option<Vec<Vec<i64>>> {
    let mut left: Vec<Vec<i64>> = ways.iter().filter(|w| w.len() >= 2).map(|w| w.to_vec()).collect();
    let mut rings = Vec::new();
    while let Some(mut ring) = left.pop() {
        while ring.first() != ring.last() {
            let end = *ring.last()?;
            let i = left.iter().position(|w| w[0] == end || w[w.len() - 1] == end)?;
            let mut w = left.swap_remove(i);
            if w[0] != end {
                w.reverse();
            }
            ring.extend_from_slice(&w[1..]);
        }
        rings.push(ring);
    }
    Some(rings)
}

/// Joins directed pieces end to start (coastline ways keep their direction) into chains, closed
/// or open.
fn join_chains(mut pieces: Vec<Vec<i64>>) -> Vec<Vec<i64>> {
    let mut chains = Vec::new();
    while let Some(mut chain) = pieces.pop() {
        loop {
            if chain.first() == chain.last() && chain.len() > 2 {
                break;
            }
            let end = chain[chain.len() - 1];
            if let Some(i) = pieces.iter().position(|p| p[0] == end) {
                let p = pieces.swap_remove(i);
                chain.extend_from_slice(&p[1..]);
                continue;
            }
            let start = chain[0];
            if let Some(i) = pieces.iter().position(|p| p[p.len() - 1] == start) {
                let mut p = pieces.swap_remove(i);
                p.extend_from_slice(&chain[1..]);
                chain = p;
                continue;
            }
            break;
        }
        chains.push(chain);
    }
    chains
}

/// Where along the box's perimeter, clockwise from its top-left corner, the point of the box
/// nearest to `p` lies, and that point.
fn on_perimeter(p: Coord<f64>, lo: Coord<f64>, hi: Coord<f64>) -> (f64, Coord<f64>) {
    let (w, h) = (hi.x - lo.x, hi.y - lo.y);
    let q = Coord { x: p.x.clamp(lo.x, hi.x), y: p.y.clamp(lo.y, hi.y) };
    let d = [q.y - lo.y, hi.y - q.y, q.x - lo.x, hi.x - q.x]; // to bottom, top, left, right
    let side = (0..4).min_by(|&a, &b| d[a].total_cmp(&d[b])).unwrap_or(0);
    match side {
        1 => (q.x - lo.x, Coord { x: q.x, y: hi.y }),
        3 => (w + (hi.y - q.y), Coord { x: hi.x, y: q.y }),
        0 => (w + h + (hi.x - q.x), Coord { x: q.x, y: lo.y }),
        _ => (2.0 * w + h + (q.y - lo.y), Coord { x: lo.x, y: q.y }),
    }
}

/// Sea polygons from open coastline chains (land on the left): from each chain's end, along the
/// box clockwise to the next chain's start, and on until back at the first.
fn close_along_box(open: &[Vec<Coord<f64>>], lo: Coord<f64>, hi: Coord<f64>) -> Vec<Vec<Coord<f64>>> {
    let perimeter = 2.0 * ((hi.x - lo.x) + (hi.y - lo.y));
    let corners = [
        (0.0, Coord { x: lo.x, y: hi.y }),
        (hi.x - lo.x, hi),
        (hi.x - lo.x + hi.y - lo.y, Coord { x: hi.x, y: lo.y }),
        (2.0 * (hi.x - lo.x) + hi.y - lo.y, lo),
    ];
    let starts: Vec<(f64, Coord<f64>)> = open.iter().map(|c| on_perimeter(c[0], lo, hi)).collect();
    let mut used = vec![false; open.len()];
    let mut seas = Vec::new();
    for first in 0..open.len() {
        if used[first] {
            continue;
        }
        let mut ring: Vec<Coord<f64>> = Vec::new();
        let mut cur = first;
        loop {
            used[cur] = true;
            ring.extend_from_slice(&open[cur]);
            let (t_end, end) = on_perimeter(open[cur][open[cur].len() - 1], lo, hi);
            ring.push(end);
            // The next chain start clockwise from here.
            let ahead = |t: f64| (t - t_end).rem_euclid(perimeter);
            let next = (0..open.len())
                .filter(|&i| !used[i] || i == first)
                .min_by(|&a, &b| ahead(starts[a].0).total_cmp(&ahead(starts[b].0)));
            let Some(next) = next else { break };
            let gap = ahead(starts[next].0);
            let mut cs: Vec<(f64, Coord<f64>)> =
                corners.iter().filter(|c| ahead(c.0) > 0.0 && ahead(c.0) < gap).map(|c| (ahead(c.0), c.1)).collect();
            cs.sort_by(|a, b| a.0.total_cmp(&b.0));
            ring.extend(cs.into_iter().map(|c| c.1));
            ring.push(starts[next].1);
            if next == first {
                break;
            }
            cur = next;
        }
        ring.dedup();
        if ring.len() >= 3 {
            seas.push(ring);
        }
    }
    seas
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rings_assemble_from_ways_in_any_direction() {
        let a: &[i64] = &[1, 2, 3];
        let b: &[i64] = &[5, 4, 3];
        let c: &[i64] = &[5, 6, 1];
        let rings = assemble_rings(&[a, b, c]).expect("closes");
        assert_eq!(rings.len(), 1);
        assert_eq!(rings[0].len(), 7);
        assert_eq!(rings[0].first(), rings[0].last());
        assert!(assemble_rings(&[a, b]).is_none());
    }

    #[test]
    fn an_open_coast_is_closed_clockwise_along_the_box() {
        // A coast running east across a 10 x 10 box, land to the north: the sea is the south.
        let coast = vec![Coord { x: 0.0, y: 5.0 }, Coord { x: 10.0, y: 5.0 }];
        let seas = close_along_box(&[coast], Coord { x: 0.0, y: 0.0 }, Coord { x: 10.0, y: 10.0 });
        assert_eq!(seas.len(), 1);
        let area = viaplan_geom::signed_area2(&seas[0]) / 2.0;
        assert!((area.abs() - 50.0).abs() < 1e-9, "{:?}", seas[0]);
        assert!(seas[0].iter().all(|p| p.y <= 5.0));
    }
}
