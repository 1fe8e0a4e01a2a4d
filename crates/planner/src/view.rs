//! A query-local view of a prepared graph: the prepared nodes plus this query's start and goal,
//! as a petgraph graph for the shared search. The prepared graph is only read.

use petgraph::visit::{
    Data, EdgeRef, GraphBase, GraphRef, IntoEdgeReferences, IntoEdges, IntoNeighbors, NodeIndexable,
};

/// An edge of a [`QueryView`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ViewEdge {
    pub(crate) source: u32,
    pub(crate) target: u32,
    pub(crate) weight: f64,
}

impl EdgeRef for ViewEdge {
    type NodeId = u32;
    type EdgeId = (u32, u32);
    type Weight = f64;
    fn source(&self) -> u32 {
        self.source
    }
    fn target(&self) -> u32 {
        self.target
    }
    fn weight(&self) -> &f64 {
        &self.weight
    }
    fn id(&self) -> (u32, u32) {
        (self.source, self.target)
    }
}

/// Where a view gets the edges out of a node.
pub(crate) trait EdgeSource {
    /// The edges it gives ([`ViewEdge`] unless an edge must say more than its ends and cost).
    type Edge: EdgeRef<NodeId = u32, Weight = f64, EdgeId: Copy + PartialEq> + Copy;
    /// Number of nodes, start and goal included.
    fn node_bound(&self) -> usize;
    /// Appends the edges out of `node` to `out`.
    fn edges_from(&self, node: u32, out: &mut Vec<Self::Edge>);
    /// The edges out of `node` when they are kept as a list already (the start's view, found
    /// once a query): the search reads them there instead of from a copy.
    fn kept_edges(&self, _node: u32) -> Option<&[Self::Edge]> {
        None
    }
}

/// The edges out of a node of a [`QueryView`]: a list made for them, or one kept.
pub(crate) enum ViewEdges<'a, E> {
    Made(std::vec::IntoIter<E>),
    Kept(std::iter::Copied<std::slice::Iter<'a, E>>),
}

impl<E: Copy> Iterator for ViewEdges<'_, E> {
    type Item = E;
    #[inline]
    fn next(&mut self) -> Option<E> {
        match self {
            ViewEdges::Made(it) => it.next(),
            ViewEdges::Kept(it) => it.next(),
        }
    }
}

/// A petgraph view over an [`EdgeSource`].
pub(crate) struct QueryView<'a, S: EdgeSource> {
    pub(crate) source: &'a S,
}

impl<S: EdgeSource> Clone for QueryView<'_, S> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<S: EdgeSource> Copy for QueryView<'_, S> {}

impl<S: EdgeSource> GraphBase for QueryView<'_, S> {
    type NodeId = u32;
    type EdgeId = <S::Edge as EdgeRef>::EdgeId;
}

impl<S: EdgeSource> GraphRef for QueryView<'_, S> {}

impl<S: EdgeSource> Data for QueryView<'_, S> {
    type NodeWeight = ();
    type EdgeWeight = f64;
}

impl<S: EdgeSource> NodeIndexable for QueryView<'_, S> {
    fn node_bound(&self) -> usize {
        self.source.node_bound()
    }
    fn to_index(&self, a: u32) -> usize {
        a as usize
    }
    fn from_index(&self, i: usize) -> u32 {
        i as u32
    }
}

impl<'a, S: EdgeSource> IntoEdges for QueryView<'a, S> {
    type Edges = ViewEdges<'a, S::Edge>;
    fn edges(self, a: u32) -> Self::Edges {
        if let Some(kept) = self.source.kept_edges(a) {
            return ViewEdges::Kept(kept.iter().copied());
        }
        // Room for a node's usual edges and a query's own after them, so that appending the
        // goal's edge to a node's graph edges does not grow the list again.
        let mut v = Vec::with_capacity(32);
        self.source.edges_from(a, &mut v);
        ViewEdges::Made(v.into_iter())
    }
}

impl<'a, S: EdgeSource> IntoNeighbors for QueryView<'a, S> {
    type Neighbors = std::iter::Map<ViewEdges<'a, S::Edge>, fn(S::Edge) -> u32>;
    fn neighbors(self, a: u32) -> Self::Neighbors {
        self.edges(a).map(|e| e.target())
    }
}

impl<S: EdgeSource> IntoEdgeReferences for QueryView<'_, S> {
    type EdgeRef = S::Edge;
    type EdgeReferences = std::vec::IntoIter<S::Edge>;
    fn edge_references(self) -> Self::EdgeReferences {
        let mut v = Vec::new();
        for n in 0..self.source.node_bound() as u32 {
            self.source.edges_from(n, &mut v);
        }
        v.into_iter()
    }
}
