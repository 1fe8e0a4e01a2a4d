/// What can go wrong when triangulating a free space.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// A coordinate the triangulation cannot hold as it is.
    #[error(
        "vertex {vertex} at ({x}, {y}): coordinates beyond 3e60 or below 2e-43 in size cannot be triangulated exactly"
    )]
    Coordinates {
        /// The vertex (free-space vertex index, or a frame corner after them).
        vertex: usize,
        /// Its x.
        x: f64,
        /// Its y.
        y: f64,
    },
    /// The triangulation could not be built as asked.
    #[error("the triangulation failed: {reason}")]
    Triangulation {
        /// What happened.
        reason: String,
    },
}
