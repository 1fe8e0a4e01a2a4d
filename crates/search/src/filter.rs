use petgraph::visit::IntoEdges;

/// Hooks that let a planner prune and check edges during the search without the search knowing
/// any geometry. Every method has a default that accepts everything.
///
/// ```
/// use petgraph::visit::IntoEdges;
/// use viaplan_search::EdgeFilter;
///
/// /// Checks every edge only when its target is about to be closed through it.
/// struct CheckLate<F>(F);
/// impl<G: IntoEdges, F: FnMut(&G::EdgeRef) -> bool> EdgeFilter<G> for CheckLate<F> {
///     fn is_lazy(&mut self, _edge: &G::EdgeRef) -> bool { true }
///     fn verify(&mut self, edge: &G::EdgeRef) -> bool { (self.0)(edge) }
/// }
/// ```
pub trait EdgeFilter<G: IntoEdges> {
    /// Called when `edge` is generated out of a closed node and would lower its target's
    /// queued cost; `pred` is the node before the edge's source on the best path found (none at
    /// the start). Returning `false` drops the edge for this path. Must only drop edges that no
    /// optimal path needs after `pred`, and must not depend on being asked.
    fn admit(&mut self, pred: Option<G::NodeId>, edge: &G::EdgeRef) -> bool {
        let _ = (pred, edge);
        true
    }

    /// The edge is not known to exist yet: it is queued at its optimistic cost and checked with
    /// [`EdgeFilter::verify`] only when its target is about to be closed through it.
    fn is_lazy(&mut self, edge: &G::EdgeRef) -> bool {
        let _ = edge;
        false
    }

    /// Checks a lazy edge; `false` discards it.
    fn verify(&mut self, edge: &G::EdgeRef) -> bool {
        let _ = edge;
        true
    }
}

/// The filter that accepts every edge as it is.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoFilter;

impl<G: IntoEdges> EdgeFilter<G> for NoFilter {}
