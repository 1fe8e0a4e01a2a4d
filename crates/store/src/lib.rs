#![doc = include_str!("../README.md")]

mod flat_array;

pub use flat_array::{Flat, FlatRef, FlatVec, flat, nested, optional_text, polygons};
