#![doc = include_str!("../README.md")]

mod astar;
mod ch;
mod filter;
mod heap;
mod hub_labels;
mod landmarks;
mod sweep;

pub use astar::{SearchOutcome, astar, astar_filtered, astar_filtered_switching, astar_filtered_within};
pub use ch::{ContractionHierarchy, LabelEntry, UpwardSearch};
pub use filter::{EdgeFilter, NoFilter};
pub use hub_labels::HubLabels;
pub use landmarks::{Landmarks, Relax, costs_from, costs_from_seeds};
pub use sweep::Sweep;
