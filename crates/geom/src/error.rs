/// What can go wrong when building a configuration space.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GeomError {
    /// The scaling width is negative or not finite.
    #[error("scaling width {scaling_width} must be a finite number >= 0")]
    BadScalingWidth {
        /// The value given.
        scaling_width: f64,
    },
    /// Dilating the boundary by the scaling width left no work space.
    #[error(
        "the work space is narrower than the vehicle: nothing is left after shrinking the boundary by the scaling width {scaling_width}"
    )]
    BoundaryCollapsed {
        /// The scaling width used.
        scaling_width: f64,
    },
}
