//! Reading OpenStreetMap files as they are: nodes, ways and relations with the tags the import
//! uses, from PBF (`.osm.pbf`) or XML (`.osm`, what JOSM and the Overpass API write). Which one
//! a file is, is decided from its first bytes, not its name.

use crate::{MapError, Problem};
use osmpbf::{Element, ElementReader, RelMemberType};
use quick_xml::events::{BytesStart, Event};
use std::collections::HashMap;
use std::path::Path;

/// Tag keys the import looks at; others are not kept.
const KEYS: &[&str] = &[
    "highway",
    "building",
    "oneway",
    "oneway:foot",
    "junction",
    "area",
    "name",
    "bridge",
    "tunnel",
    "layer",
    "natural",
    "waterway",
    "water",
    "landuse",
    "barrier",
    "railway",
    "type",
    "restriction",
    "foot",
    "access",
];

/// Tags as `(key, value)` pairs.
pub(crate) type Tags = Vec<(String, String)>;

/// The value of `key`, if tagged.
pub(crate) fn tag<'t>(tags: &'t Tags, key: &str) -> Option<&'t str> {
    tags.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

fn keep(k: &str) -> bool {
    KEYS.contains(&k)
}

/// A way: its node references and tags.
pub(crate) struct RawWay {
    pub(crate) id: i64,
    pub(crate) refs: Vec<i64>,
    pub(crate) tags: Tags,
}

/// What a relation member is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum MemberKind {
    Node,
    Way,
    Relation,
}

/// A relation member.
pub(crate) struct Member {
    pub(crate) kind: MemberKind,
    pub(crate) id: i64,
    pub(crate) role: String,
}

/// A relation: its members and tags.
pub(crate) struct RawRelation {
    pub(crate) id: i64,
    pub(crate) members: Vec<Member>,
    pub(crate) tags: Tags,
}

/// Everything read from a file.
#[derive(Default)]
pub(crate) struct OsmData {
    /// Node id -> (lon, lat).
    pub(crate) nodes: HashMap<i64, (f64, f64)>,
    pub(crate) ways: Vec<RawWay>,
    pub(crate) relations: Vec<RawRelation>,
    /// The extract's bounds (`[min_lon, min_lat, max_lon, max_lat]`), where the file says.
    pub(crate) bounds: Option<[f64; 4]>,
}

/// Reads an OSM file, PBF or XML.
pub(crate) fn read(path: &Path) -> Result<OsmData, MapError> {
    let head = {
        use std::io::Read;
        let mut f = std::fs::File::open(path).map_err(|source| MapError::Io { path: path.to_owned(), source })?;
        let mut buf = [0u8; 64];
        let n = f.read(&mut buf).map_err(|source| MapError::Io { path: path.to_owned(), source })?;
        buf[..n].to_vec()
    };
    let first = head.iter().find(|b| !b.is_ascii_whitespace()).copied();
    if first == Some(b'<') { read_xml(path) } else { read_pbf(path, &head) }
}

fn invalid(path: &Path, what: String) -> MapError {
    MapError::Invalid { path: Some(path.to_owned()), problems: vec![Problem::new("", what)] }
}

fn read_pbf(path: &Path, head: &[u8]) -> Result<OsmData, MapError> {
    // A PBF file starts with a 4-byte header length and a BlobHeader naming "OSMHeader".
    if head.len() < 16 || !head.windows(9).any(|w| w == b"OSMHeader") {
        return Err(invalid(path, "neither OSM XML (.osm) nor OSM PBF (.osm.pbf): no OSM header at the start".into()));
    }
    let reader = ElementReader::from_path(path).map_err(|e| invalid(path, format!("cannot open as OSM PBF: {e}")))?;
    let mut data = OsmData::default();
    let tags_of = |it: &mut dyn Iterator<Item = (&str, &str)>| -> Tags {
        it.filter(|(k, _)| keep(k)).map(|(k, v)| (k.to_owned(), v.to_owned())).collect()
    };
    reader
        .for_each(|el| match el {
            Element::Node(n) => {
                data.nodes.insert(n.id(), (n.lon(), n.lat()));
            }
            Element::DenseNode(n) => {
                data.nodes.insert(n.id(), (n.lon(), n.lat()));
            }
            Element::Way(w) => {
                // Untagged ways too: they are the rings of multipolygons.
                let tags = tags_of(&mut w.tags());
                data.ways.push(RawWay { id: w.id(), refs: w.refs().collect(), tags });
            }
            Element::Relation(r) => {
                let tags = tags_of(&mut r.tags());
                let members = r
                    .members()
                    .map(|m| Member {
                        kind: match m.member_type {
                            RelMemberType::Node => MemberKind::Node,
                            RelMemberType::Way => MemberKind::Way,
                            RelMemberType::Relation => MemberKind::Relation,
                        },
                        id: m.member_id,
                        role: m.role().unwrap_or("").to_owned(),
                    })
                    .collect();
                data.relations.push(RawRelation { id: r.id(), members, tags });
            }
        })
        .map_err(|e| invalid(path, format!("not a valid OSM PBF file (truncated or another format?): {e}")))?;
    Ok(data)
}

/// The attributes of an element as `(name, value)`.
fn attributes(e: &BytesStart<'_>, path: &Path, at: u64) -> Result<Vec<(String, String)>, MapError> {
    let mut out = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| invalid(path, format!("byte {at}: malformed attribute: {err}")))?;
        let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
        let value = a
            .unescape_value()
            .map_err(|err| invalid(path, format!("byte {at}: malformed attribute value: {err}")))?
            .into_owned();
        out.push((key, value));
    }
    Ok(out)
}

fn attr<'a>(attrs: &'a [(String, String)], key: &str) -> Option<&'a str> {
    attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

fn read_xml(path: &Path) -> Result<OsmData, MapError> {
    let file = std::fs::File::open(path).map_err(|source| MapError::Io { path: path.to_owned(), source })?;
    let mut reader = quick_xml::Reader::from_reader(std::io::BufReader::new(file));
    let mut data = OsmData::default();
    let mut buf = Vec::new();
    // The element being read: a way or relation collects its refs, members and tags.
    enum Open {
        None,
        Way(RawWay),
        Relation(RawRelation),
    }
    let mut open = Open::None;
    let mut seen_osm = false;
    loop {
        let at = reader.buffer_position();
        let event = reader
            .read_event_into(&mut buf)
            .map_err(|e| invalid(path, format!("byte {at}: not well-formed OSM XML: {e}")))?;
        let (start, empty) = match &event {
            Event::Start(e) => (Some(e.clone()), false),
            Event::Empty(e) => (Some(e.clone()), true),
            Event::End(e) => {
                match e.name().as_ref() {
                    b"way" => {
                        if let Open::Way(w) = std::mem::replace(&mut open, Open::None) {
                            data.ways.push(w);
                        }
                    }
                    b"relation" => {
                        if let Open::Relation(r) = std::mem::replace(&mut open, Open::None) {
                            data.relations.push(r);
                        }
                    }
                    _ => {}
                }
                (None, false)
            }
            Event::Eof => break,
            _ => (None, false),
        };
        let Some(e) = start else {
            buf.clear();
            continue;
        };
        let name = e.name().as_ref().to_vec();
        let attrs = attributes(&e, path, at)?;
        let id = || -> Result<i64, MapError> {
            attr(&attrs, "id").and_then(|v| v.parse().ok()).ok_or_else(|| {
                invalid(path, format!("byte {at}: <{}> without a numeric id", String::from_utf8_lossy(&name)))
            })
        };
        match name.as_slice() {
            b"osm" => seen_osm = true,
            b"bounds" => {
                let f = |k: &str| attr(&attrs, k).and_then(|v| v.parse::<f64>().ok());
                if let (Some(a), Some(b), Some(c), Some(d)) = (f("minlon"), f("minlat"), f("maxlon"), f("maxlat")) {
                    data.bounds = Some([a, b, c, d]);
                }
            }
            b"node" => {
                let f = |k: &str| attr(&attrs, k).and_then(|v| v.parse::<f64>().ok());
                match (f("lon"), f("lat")) {
                    (Some(lon), Some(lat)) => {
                        data.nodes.insert(id()?, (lon, lat));
                    }
                    _ => return Err(invalid(path, format!("byte {at}: <node> without numeric lat and lon"))),
                }
            }
            b"way" => {
                let w = RawWay { id: id()?, refs: vec![], tags: vec![] };
                if empty {
                    // A way with no nodes and no tags: nothing to keep.
                } else {
                    open = Open::Way(w);
                }
            }
            b"relation" => {
                let r = RawRelation { id: id()?, members: vec![], tags: vec![] };
                if !empty {
                    open = Open::Relation(r);
                }
            }
            b"nd" => {
                if let Open::Way(w) = &mut open {
                    let r = attr(&attrs, "ref")
                        .and_then(|v| v.parse().ok())
                        .ok_or_else(|| invalid(path, format!("byte {at}: <nd> without a numeric ref")))?;
                    w.refs.push(r);
                }
            }
            b"member" => {
                if let Open::Relation(rel) = &mut open {
                    let kind = match attr(&attrs, "type") {
                        Some("node") => MemberKind::Node,
                        Some("way") => MemberKind::Way,
                        Some("relation") => MemberKind::Relation,
                        other => {
                            return Err(invalid(path, format!("byte {at}: <member> of unknown type {other:?}")));
                        }
                    };
                    let id = attr(&attrs, "ref")
                        .and_then(|v| v.parse().ok())
                        .ok_or_else(|| invalid(path, format!("byte {at}: <member> without a numeric ref")))?;
                    rel.members.push(Member { kind, id, role: attr(&attrs, "role").unwrap_or("").to_owned() });
                }
            }
            b"tag" => {
                if let (Some(k), Some(v)) = (attr(&attrs, "k"), attr(&attrs, "v"))
                    && keep(k)
                {
                    match &mut open {
                        Open::Way(w) => w.tags.push((k.to_owned(), v.to_owned())),
                        Open::Relation(r) => r.tags.push((k.to_owned(), v.to_owned())),
                        Open::None => {}
                    }
                }
            }
            _ => {}
        }
        buf.clear();
    }
    if !seen_osm {
        return Err(invalid(path, "XML but not OSM XML: no <osm> element".into()));
    }
    Ok(data)
}
