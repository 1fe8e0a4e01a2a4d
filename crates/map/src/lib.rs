#![doc = include_str!("../README.md")]

mod error;
mod geojson;
mod model;
mod movingai;
mod native;
mod osm;
mod osm_read;
mod stored;
mod validate;

pub use error::{MapError, Problem};
pub use geojson::path_feature;
pub use model::{
    Direction, Junctions, Map, Obstacle, ObstacleKind, Projection, Query, Road, Shape, TurnRestriction, Vehicle,
    VehicleKind,
};
pub use movingai::{Grid, Scenario, import_movingai, parse_scenarios};
pub use native::DEFAULT_CIRCLE_SIDES;
pub use osm::{BARRIER_HALF_WIDTH, OSM_ATTRIBUTION, OsmOptions, OsmReport, Profile, import_osm};
