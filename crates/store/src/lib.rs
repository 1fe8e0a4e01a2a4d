#![doc = include_str!("../README.md")]

mod flat_array;

pub use flat_array::{Flat, flat, nested, optional_text, polygons};
