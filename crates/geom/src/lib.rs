#![doc = include_str!("../README.md")]

mod circle;
mod classify;
mod clearance;
mod cone;
mod error;
mod free_space;
mod grow;
mod measure;
mod predicates;

pub use circle::circle_polygon;
pub use classify::{Convexity, vertex_convexity};
pub use clearance::{SteeringWarning, corner_clearance, scaling_width_for_clearance, steering_warnings};
pub use cone::Cone;
pub use error::GeomError;
pub use free_space::{BlockedEdge, EdgeItem, FreeSpace};
pub use grow::{ConfigSpace, MITER_LIMIT, dilate_boundary, grow_obstacle};
pub use measure::{closest_on_segment, signed_area2};
pub use predicates::{SegmentContact, on_open_segment, orient, segment_contact};
