//! The compact layout of a map's obstacles and roads in binary files (prepared maps): flat byte
//! strings instead of a serde sequence per coordinate, so that a city's 25,000 buildings decode
//! in a few allocations' time.

use crate::model::{Obstacle, ObstacleKind, Road, Shape};
use geo::{Coord, Polygon};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// `#[serde(with = "crate::stored::obstacles")]` on a map's obstacles: their polygons
/// ([`viaplan_store::polygons`]), the circles among them, and per obstacle its kind.
pub(crate) mod obstacles {
    use super::*;

    /// A circle as stored: `(obstacle, sides)` and `[centre x, centre y, radius]`, in the order
    /// of the obstacles.
    type StoredCircle = ((u32, u64), [f64; 3]);

    #[derive(Serialize)]
    struct Out<'a> {
        #[serde(with = "viaplan_store::polygons")]
        polygons: &'a [Polygon<f64>],
        circles: viaplan_store::FlatRef<'a, StoredCircle>,
        kinds: viaplan_store::FlatRef<'a, u8>,
    }

    #[derive(Deserialize)]
    struct In {
        #[serde(with = "viaplan_store::polygons")]
        polygons: Vec<Polygon<f64>>,
        circles: viaplan_store::FlatVec<StoredCircle>,
        kinds: viaplan_store::FlatVec<u8>,
    }

    fn kind_code(k: ObstacleKind) -> u8 {
        match k {
            ObstacleKind::Generic => 0,
            ObstacleKind::Building => 1,
            ObstacleKind::Water => 2,
            ObstacleKind::Barrier => 3,
        }
    }

    /// Writes the obstacles.
    ///
    /// # Errors
    /// The serializer's.
    pub(crate) fn serialize<S: Serializer>(obstacles: &[Obstacle], s: S) -> Result<S::Ok, S::Error> {
        let polygons: Vec<Polygon<f64>> = obstacles.iter().map(|o| o.polygon.clone()).collect();
        let circles: Vec<StoredCircle> = (0u32..)
            .zip(obstacles)
            .filter_map(|(i, o)| match o.shape {
                Shape::Polygon => None,
                Shape::Circle { center, radius, sides } => Some(((i, sides as u64), [center.x, center.y, radius])),
            })
            .collect();
        let kinds: Vec<u8> = obstacles.iter().map(|o| kind_code(o.kind)).collect();
        Out { polygons: &polygons, circles: viaplan_store::FlatRef(&circles), kinds: viaplan_store::FlatRef(&kinds) }
            .serialize(s)
    }

    /// Reads what [`serialize`] wrote.
    ///
    /// # Errors
    /// Counts that differ, circles out of order or range, an unknown kind, or the
    /// deserializer's.
    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Obstacle>, D::Error> {
        let In { polygons, circles, kinds } = In::deserialize(d)?;
        if kinds.0.len() != polygons.len() {
            return Err(D::Error::custom(format!("{} obstacle polygons with {} kinds", polygons.len(), kinds.0.len())));
        }
        let mut circles = circles.0.into_iter().peekable();
        let obstacles = polygons
            .into_iter()
            .zip(kinds.0)
            .enumerate()
            .map(|(i, (polygon, kind))| {
                let shape = match circles.next_if(|c| c.0.0 as usize == i) {
                    Some(((_, sides), [x, y, radius])) => {
                        let sides = usize::try_from(sides)
                            .map_err(|_| D::Error::custom(format!("obstacle {i}: a circle of {sides} sides")))?;
                        Shape::Circle { center: Coord { x, y }, radius, sides }
                    }
                    None => Shape::Polygon,
                };
                let kind = match kind {
                    0 => ObstacleKind::Generic,
                    1 => ObstacleKind::Building,
                    2 => ObstacleKind::Water,
                    3 => ObstacleKind::Barrier,
                    k => return Err(D::Error::custom(format!("obstacle {i}: unknown kind {k}"))),
                };
                Ok(Obstacle { polygon, shape, kind })
            })
            .collect::<Result<Vec<_>, D::Error>>()?;
        match circles.next() {
            Some(((i, _), _)) => Err(D::Error::custom(format!("a circle for obstacle {i}, out of order or range"))),
            None => Ok(obstacles),
        }
    }
}

/// `#[serde(with = "crate::stored::roads")]` on a map's roads: every road's points
/// ([`viaplan_store::nested`]), one byte of flags per road, and the names as one text with
/// their lengths.
pub(crate) mod roads {
    use super::*;

    /// A road without a name, in the lengths of the names.
    const NO_NAME: u32 = u32::MAX;

    #[derive(Serialize)]
    struct Out<'a> {
        #[serde(with = "viaplan_store::nested")]
        points: &'a [Vec<Coord<f64>>],
        flags: viaplan_store::FlatRef<'a, u8>,
        name_lens: viaplan_store::FlatRef<'a, u32>,
        names: viaplan_store::FlatRef<'a, u8>,
    }

    #[derive(Deserialize)]
    struct In {
        #[serde(with = "viaplan_store::nested")]
        points: Vec<Vec<Coord<f64>>>,
        flags: viaplan_store::FlatVec<u8>,
        name_lens: viaplan_store::FlatVec<u32>,
        names: viaplan_store::FlatVec<u8>,
    }

    /// Writes the roads.
    ///
    /// # Errors
    /// The serializer's.
    pub(crate) fn serialize<S: Serializer>(roads: &[Road], s: S) -> Result<S::Ok, S::Error> {
        let points: Vec<Vec<Coord<f64>>> = roads.iter().map(|r| r.points.clone()).collect();
        let flags: Vec<u8> =
            roads.iter().map(|r| u8::from(r.oneway) | u8::from(r.bridge) << 1 | u8::from(r.tunnel) << 2).collect();
        let name_lens: Vec<u32> = roads.iter().map(|r| r.name.as_ref().map_or(NO_NAME, |n| n.len() as u32)).collect();
        let names: Vec<u8> = roads.iter().filter_map(|r| r.name.as_deref()).flat_map(str::bytes).collect();
        Out {
            points: &points,
            flags: viaplan_store::FlatRef(&flags),
            name_lens: viaplan_store::FlatRef(&name_lens),
            names: viaplan_store::FlatRef(&names),
        }
        .serialize(s)
    }

    /// Reads what [`serialize`] wrote.
    ///
    /// # Errors
    /// Counts that differ, names that do not fit their text or are not UTF-8, unknown flags,
    /// or the deserializer's.
    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Road>, D::Error> {
        let In { points, flags, name_lens, names } = In::deserialize(d)?;
        if flags.0.len() != points.len() || name_lens.0.len() != points.len() {
            return Err(D::Error::custom(format!(
                "{} roads with {} flags and {} names",
                points.len(),
                flags.0.len(),
                name_lens.0.len()
            )));
        }
        let mut at = 0usize;
        let mut roads = Vec::with_capacity(points.len());
        for (i, ((points, flags), len)) in points.into_iter().zip(flags.0).zip(name_lens.0).enumerate() {
            if flags > 7 {
                return Err(D::Error::custom(format!("road {i}: unknown flags {flags}")));
            }
            let name = if len == NO_NAME {
                None
            } else {
                let end = at.checked_add(len as usize).filter(|&e| e <= names.0.len());
                let Some(end) = end else {
                    return Err(D::Error::custom(format!("road {i}: its name runs past the names' text")));
                };
                let text = std::str::from_utf8(&names.0[at..end])
                    .map_err(|_| D::Error::custom(format!("road {i}: a name that is not UTF-8")))?;
                at = end;
                Some(text.to_owned())
            };
            roads.push(Road { points, oneway: flags & 1 != 0, bridge: flags & 2 != 0, tunnel: flags & 4 != 0, name });
        }
        if at != names.0.len() {
            return Err(D::Error::custom("the roads' names do not fill their text"));
        }
        Ok(roads)
    }
}

#[cfg(test)]
mod tests {
    use crate::model::{Map, Obstacle, ObstacleKind, Road, Shape};
    use geo::{coord, polygon};

    #[test]
    fn obstacles_and_roads_round_trip() {
        let square = polygon![(x: 0., y: 0.), (x: 1., y: 0.), (x: 1., y: 1.), (x: 0., y: 1.)];
        let mut circle = Obstacle::polygon(square.clone());
        circle.shape = Shape::Circle { center: coord! { x: 0.5, y: 0.5 }, radius: 0.5, sides: 16 };
        circle.kind = ObstacleKind::Water;
        let map = Map {
            obstacles: vec![Obstacle::polygon(square), circle],
            roads: vec![
                Road {
                    points: vec![coord! { x: 0., y: 2. }, coord! { x: 3., y: 2. }],
                    oneway: true,
                    name: Some("Rue Grimaldi".into()),
                    bridge: false,
                    tunnel: true,
                },
                Road { points: vec![coord! { x: 3., y: 2. }, coord! { x: 3., y: 5. }], ..Default::default() },
                Road { name: Some("Boulevard Albert 1er".into()), ..Default::default() },
            ],
            ..Default::default()
        };
        let cfg = bincode::config::standard();
        let bytes = bincode::serde::encode_to_vec(&map, cfg).expect("encodes");
        let (back, used): (Map, usize) = bincode::serde::decode_from_slice(&bytes, cfg).expect("decodes");
        assert_eq!((back, used), (map, bytes.len()));
    }
}
