#![doc = include_str!("../README.md")]

mod error;
mod node;
mod road;
mod sweep;
mod tangent;
mod visibility;

pub use error::{GraphError, human_bytes};
pub use node::{PathNode, path_nodes};
pub use road::{JunctionRule, RoadLine, RoadNetwork, TurnRule};
pub use sweep::{NodeTree, Shadows, visible_candidates};
pub use viaplan_geom::dist;
pub use visibility::{BuildLimits, StoredGraph, VisibilityGraph, bitangent_visible, node_of_vertex};
