#![doc = include_str!("../README.md")]

mod circle;
mod classify;
mod clearance;
mod cone;
mod dubins;
mod error;
mod footprint;
mod free_space;
mod grow;
mod maneuver;
mod measure;
mod packed_tree;
mod predicates;
mod reeds_shepp;

pub use circle::circle_polygon;
pub use classify::{Convexity, vertex_convexity};
pub use clearance::{SteeringWarning, corner_clearance, scaling_width_for_clearance, steering_warnings};
pub use cone::{Cone, stored_cones};
pub use dubins::{dubins, dubins_reverse};
pub use error::GeomError;
pub use footprint::{Footprint, FootprintChecker};
pub use free_space::{BlockedEdge, FreeSpace, PARALLEL_MIN_VERTICES};
pub use grow::{ConfigSpace, MITER_LIMIT, dilate_boundary, grow_obstacle};
pub use maneuver::{MAX_PIECES, Maneuver, Piece, Pose, Steer};
pub use measure::{closest_on_segment, dist, signed_area2};
pub use packed_tree::{Box2, Nearest, PackedTree, Search, TreeChild, TreeNode, hilbert_order};
pub use predicates::{SegmentContact, on_open_segment, orient, segment_contact, small_integer};
pub use reeds_shepp::reeds_shepp;
