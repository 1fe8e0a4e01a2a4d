#![doc = include_str!("../README.md")]

mod error;
mod expand;
mod mesh;

pub use error::MeshError;
pub use mesh::FreeMesh;
