#![doc = include_str!("../README.md")]

mod car;
mod drive;
mod error;
mod merged;
mod obstacle;
mod overlay;
mod parts;
mod planner;
mod prepared;
mod progress;
mod registry;
mod result;
mod roads;
mod roads_index;
mod roads_matrix;
mod roads_nodes;
mod roads_seeds;
mod scene;
mod search;
mod view;

pub use car::{CUSP_COST, CarOptions, CarPlanner, POSE_STEP};
pub use error::PlanError;
pub use merged::MergedPlanner;
pub use obstacle::{
    AUTO_GRAPH_BYTES, LANDMARK_MIN_EXPANDED, LANDMARK_MIN_NODES, ObstacleOptions, ObstaclePlanner, Visibility,
};
pub use planner::{MatrixTargets, Planner};
pub use prepared::{PREPARED_MAGIC, PREPARED_VERSION, Prepared, PreparedPlanner};
pub use progress::{Progress, default_memory_limit};
pub use registry::{PLANNERS, PlannerOptions, planner_by_name};
pub use result::{Gear, Leg, LegKind, PlanResult, Segment, Status, polyline_length};
pub use roads::{RoadsOptions, RoadsPlanner};
pub use scene::Scene;
