#![doc = include_str!("../README.md")]

mod astar;
mod filter;

pub use astar::{SearchOutcome, astar, astar_filtered};
pub use filter::{EdgeFilter, NoFilter};
