#![doc = include_str!("../README.md")]

mod error;
mod expand;
mod mesh;
mod walk;

pub use error::MeshError;
pub use expand::{NodeView, ViewFrontier};
pub use mesh::{FreeMesh, Spot, Triangulation};
