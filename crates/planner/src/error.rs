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
    /// A prepared file (`.vpp`) could not be read or written: not one, another version,
    /// truncated or damaged; the message says which, and where.
    #[error("{}{problem}", path.as_ref().map(|p| format!("{p}: ")).unwrap_or_default())]
    PreparedFile {
        /// The file, when there is one.
        path: Option<String>,
        /// What is wrong.
        problem: String,
    },
}
