#![doc = include_str!("../README.md")]

mod error;
mod geojson;
mod model;
mod movingai;
mod native;
mod osm;
mod validate;

pub use error::{MapError, Problem};
pub use geojson::path_feature;
pub use model::{Direction, Map, Obstacle, Query, Road, Shape, Vehicle, VehicleKind};
pub use movingai::{Grid, Scenario, import_movingai, parse_scenarios};
pub use native::DEFAULT_CIRCLE_SIDES;
pub use osm::{OSM_ATTRIBUTION, OsmOptions, OsmReport, import_osm};
