#![doc = include_str!("../README.md")]

mod node;
mod tangent;
mod visibility;

pub use node::{PathNode, path_nodes};
pub use visibility::{VisibilityGraph, bitangent_visible, dist};
