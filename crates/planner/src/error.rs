/// What can go wrong when preparing a planner.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The configuration space could not be built.
    #[error(transparent)]
    Geometry(#[from] viaplan_geom::GeomError),
    /// The visibility graph would not fit in memory (the error says how much it needed).
    #[error(transparent)]
    Graph(#[from] viaplan_graph::GraphError),
    /// No planner has that name.
    #[error("unknown planner \"{name}\"; available: {available}")]
    UnknownPlanner {
        /// The name asked for.
        name: String,
        /// The names that exist.
        available: String,
    },
    /// The planner cannot work on this map.
    #[error("the {planner} planner cannot plan on this map: {reason}")]
    Unsupported {
        /// Which planner.
        planner: &'static str,
        /// Why not.
        reason: String,
    },
}
