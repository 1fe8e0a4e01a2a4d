use geo::{Coord, Polygon};

/// What a prepared planner holds, for pictures and statistics.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// Grown obstacles (configuration space).
    pub grown: &'a [Polygon<f64>],
    /// The dilated boundary parts, if the map has a boundary.
    pub boundary: Option<&'a [Polygon<f64>]>,
    /// Path-node positions.
    pub nodes: &'a [Coord<f64>],
    /// The precomputed visibility graph over `nodes` (`None` when visibility is found on demand).
    pub graph: Option<&'a viaplan_graph::VisibilityGraph>,
    /// Seconds spent preparing.
    pub prepare_seconds: f64,
    /// The scaling width used.
    pub scaling_width: f64,
}
