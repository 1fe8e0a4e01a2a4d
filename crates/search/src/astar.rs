use crate::EdgeFilter;
use fixedbitset::FixedBitSet;
use petgraph::algo::Measure;
use petgraph::visit::{EdgeRef, IntoEdges, NodeIndexable};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// What a search found, and how much work it took.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchOutcome<N, K> {
    /// The cheapest path from the start to a goal and its cost, if one exists.
    pub path: Option<(K, Vec<N>)>,
    /// Nodes closed (expanded) by the search.
    pub expanded: usize,
    /// Lazy edges checked with [`EdgeFilter::verify`].
    pub verified: usize,
}

/// A queued node. Small (the heap moves entries on every push and pop): a lazy entry's edge,
/// needed only to verify it when it is popped, waits in a side list at index `lazy`.
struct Entry<K> {
    f: K,
    g: K,
    node: u32,
    parent: u32,
    lazy: u32,
}

/// `Entry::parent` of the start.
const NO_PARENT: u32 = u32::MAX;

/// `Entry::lazy` of an entry whose edge needs no check.
const NOT_LAZY: u32 = u32::MAX;

impl<K: PartialOrd> PartialEq for Entry<K> {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl<K: PartialOrd> Eq for Entry<K> {}
impl<K: PartialOrd> PartialOrd for Entry<K> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl<K: PartialOrd> Ord for Entry<K> {
    /// Reversed for a min-heap: smallest f first, ties broken by the smaller node index, then
    /// by the larger g, then by the parent index: a total, deterministic order.
    fn cmp(&self, other: &Self) -> Ordering {
        let by_f = other.f.partial_cmp(&self.f).unwrap_or(Ordering::Equal);
        by_f.then_with(|| other.node.cmp(&self.node))
            .then_with(|| self.g.partial_cmp(&other.g).unwrap_or(Ordering::Equal))
            .then_with(|| other.parent.cmp(&self.parent))
    }
}

/// A* search from `start` to the first node for which `is_goal` holds.
///
/// # Arguments
/// * `graph`: any petgraph graph (or view) with [`IntoEdges`] and [`NodeIndexable`].
/// * `is_goal`: the goal test.
/// * `edge_cost`: the non-negative cost of an edge.
/// * `heuristic`: a lower bound of the cost from a node to the goal; consistent
///   (`h(u) <= cost(u, v) + h(v)`) for the result to be optimal. With weighted edges scale it by
///   the smallest cost per unit of whatever it measures.
///
/// # Returns
/// A [`SearchOutcome`]: the path (start first) and its cost, or `None` when no goal is
/// reachable, and the number of expanded nodes. Ties are broken by node index, so the result is
/// the same on every run.
///
/// # Complexity
/// O((V + E) log V) time and O(V) memory on top of the graph, for V nodes and E edges reached.
///
/// # Panics
/// On a graph of 2^32 - 1 nodes or more (node indices are queued in 32 bits).
///
/// # Example
/// ```
/// use petgraph::graph::UnGraph;
/// use petgraph::visit::EdgeRef;
/// use viaplan_search::astar;
///
/// let g = UnGraph::<(), f64>::from_edges([(0, 1, 1.0), (1, 2, 1.0), (0, 2, 3.0)]);
/// let out = astar(&g, 0.into(), |n| n.index() == 2, |e| *e.weight(), |_| 0.0);
/// let (cost, path) = out.path.unwrap();
/// assert_eq!(cost, 2.0);
/// assert_eq!(path.iter().map(|n| n.index()).collect::<Vec<_>>(), [0, 1, 2]);
/// ```
pub fn astar<G, K, FG, FC, FH>(
    graph: G,
    start: G::NodeId,
    is_goal: FG,
    edge_cost: FC,
    heuristic: FH,
) -> SearchOutcome<G::NodeId, K>
where
    G: IntoEdges + NodeIndexable,
    K: Measure + Copy + 'static,
    FG: FnMut(G::NodeId) -> bool,
    FC: FnMut(G::EdgeRef) -> K,
    FH: FnMut(G::NodeId) -> K,
{
    astar_filtered(graph, start, is_goal, edge_cost, heuristic, &mut crate::NoFilter)
}

/// [`astar`] with an [`EdgeFilter`]: path-dependent pruning ([`EdgeFilter::admit`]) and lazy
/// edges that are only checked when they would close their target ([`EdgeFilter::verify`]).
///
/// A lazy edge is queued at its cost without being checked; when it reaches the top of the
/// queue it is verified, and if it fails the target stays open for other edges. With a
/// consistent heuristic the result is the optimum over the edges that verify, exactly as if the
/// failing edges had never been in the graph.
pub fn astar_filtered<G, K, FG, FC, FH, F>(
    graph: G,
    start: G::NodeId,
    is_goal: FG,
    edge_cost: FC,
    heuristic: FH,
    filter: &mut F,
) -> SearchOutcome<G::NodeId, K>
where
    G: IntoEdges + NodeIndexable,
    K: Measure + Copy + 'static,
    FG: FnMut(G::NodeId) -> bool,
    FC: FnMut(G::EdgeRef) -> K,
    FH: FnMut(G::NodeId) -> K,
    F: EdgeFilter<G>,
{
    run(graph, start, is_goal, edge_cost, heuristic, None::<(usize, NoSwitch<G::NodeId, K>)>, filter, usize::MAX)
        .unwrap_or_else(|expanded| SearchOutcome { path: None, expanded, verified: 0 })
}

/// [`astar_filtered`] that gives up after closing `max_expanded` nodes: `Err` with the number
/// closed when it did, else the same outcome. A caller with a cheap heuristic and a costly one
/// tries the cheap one first on short queries.
#[allow(clippy::result_large_err)]
pub fn astar_filtered_within<G, K, FG, FC, FH, F>(
    graph: G,
    start: G::NodeId,
    is_goal: FG,
    edge_cost: FC,
    heuristic: FH,
    filter: &mut F,
    max_expanded: usize,
) -> Result<SearchOutcome<G::NodeId, K>, usize>
where
    G: IntoEdges + NodeIndexable,
    K: Measure + Copy + 'static,
    FG: FnMut(G::NodeId) -> bool,
    FC: FnMut(G::EdgeRef) -> K,
    FH: FnMut(G::NodeId) -> K,
    F: EdgeFilter<G>,
{
    run(graph, start, is_goal, edge_cost, heuristic, None::<(usize, NoSwitch<G::NodeId, K>)>, filter, max_expanded)
}

/// The `then` of a search that never switches heuristics.
type NoSwitch<N, K> = fn() -> fn(N) -> K;

/// [`astar_filtered`] that starts with a cheap heuristic, `first`, and when `switch_after`
/// nodes are closed without reaching a goal goes on with the one `then` builds (a dearer, tighter
/// bound: one a caller would rather not pay for on short queries), instead of starting again:
/// the nodes closed so far keep their costs, which are exact, and every queued node gets its
/// priority again from the new heuristic. With both heuristics consistent the result is the
/// optimum, as with either alone; `expanded` counts both phases.
///
/// ```
/// use petgraph::graph::UnGraph;
/// use petgraph::visit::EdgeRef;
/// use viaplan_search::{NoFilter, astar_filtered_switching};
/// // A path 0-1-2-3-4 of unit edges; the exact distance to 4 is the tighter heuristic.
/// let g = UnGraph::<(), f64>::from_edges([(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0), (3, 4, 1.0)]);
/// let exact = || |n: petgraph::graph::NodeIndex| 4.0 - n.index() as f64;
/// let out = astar_filtered_switching(&g, 0.into(), |n| n.index() == 4, |e| *e.weight(), |_| 0.0, 2, exact, &mut NoFilter);
/// assert_eq!(out.path.unwrap().0, 4.0);
/// ```
#[allow(clippy::too_many_arguments)]
pub fn astar_filtered_switching<G, K, FG, FC, FH, MT, FT, F>(
    graph: G,
    start: G::NodeId,
    is_goal: FG,
    edge_cost: FC,
    first: FH,
    switch_after: usize,
    then: MT,
    filter: &mut F,
) -> SearchOutcome<G::NodeId, K>
where
    G: IntoEdges + NodeIndexable,
    K: Measure + Copy + 'static,
    FG: FnMut(G::NodeId) -> bool,
    FC: FnMut(G::EdgeRef) -> K,
    FH: FnMut(G::NodeId) -> K,
    MT: FnOnce() -> FT,
    FT: FnMut(G::NodeId) -> K,
    F: EdgeFilter<G>,
{
    run(graph, start, is_goal, edge_cost, first, Some((switch_after, then)), filter, usize::MAX)
        .unwrap_or_else(|expanded| SearchOutcome { path: None, expanded, verified: 0 })
}

/// The search: with `switch = Some((k, then))`, the heuristic becomes `then()` once `k` nodes
/// are closed (see [`astar_filtered_switching`]).
#[allow(clippy::too_many_arguments)]
fn run<G, K, FG, FC, FH, MT, FT, F>(
    graph: G,
    start: G::NodeId,
    mut is_goal: FG,
    mut edge_cost: FC,
    mut heuristic: FH,
    switch: Option<(usize, MT)>,
    filter: &mut F,
    max_expanded: usize,
) -> Result<SearchOutcome<G::NodeId, K>, usize>
where
    G: IntoEdges + NodeIndexable,
    K: Measure + Copy + 'static,
    FG: FnMut(G::NodeId) -> bool,
    FC: FnMut(G::EdgeRef) -> K,
    FH: FnMut(G::NodeId) -> K,
    MT: FnOnce() -> FT,
    FT: FnMut(G::NodeId) -> K,
    F: EdgeFilter<G>,
{
    let (switch_at, mut then) = match switch {
        Some((k, then)) => (k, Some(then)),
        None => (usize::MAX, None),
    };
    let mut second: Option<FT> = None;
    let n = graph.node_bound();
    // Node indices are queued in 32 bits (a smaller heap entry: a fifth of a large search's time is
    // the heap's); a graph of 2^32 nodes would need over 100 GB of scratch arrays anyway.
    assert!(n < NO_PARENT as usize, "a search over 2^32 - 1 nodes or more");
    // The per-node state lives in a thread's scratch arrays, reused and reset over the nodes
    // touched only: a query that expands a few nodes of a large graph does not pay for
    // allocating and clearing arrays of the graph's size. (A nested search takes a fresh set.)
    let mut st = Scratch::<K>::take(n);
    let s = graph.to_index(start);
    // Room for a short search's queue from the start (most queries of a small map expand a few
    // nodes, and growing by doubling was a tenth of their time).
    let mut heap = BinaryHeap::with_capacity(64);
    // The edges of lazy entries (more than `u32::MAX` of them are queued as checked at once).
    let mut lazy_edges: Vec<G::EdgeRef> = Vec::with_capacity(64);
    st.touch(s);
    st.best_g[s] = Some(K::default());
    heap.push(Entry { f: heuristic(start), g: K::default(), node: s as u32, parent: NO_PARENT, lazy: NOT_LAZY });
    let (mut expanded, mut verified) = (0usize, 0usize);
    let mut found = None;
    loop {
        if expanded == switch_at {
            if let Some(then) = then.take() {
                // The second heuristic from here on: forget the first's values and queue every
                // entry again at its cost plus the new bound (closed nodes stay closed: their
                // costs are exact whatever the order that closed them).
                let mut h2 = then();
                for &v in &st.touched {
                    st.h[v] = None;
                }
                let mut entries = std::mem::take(&mut heap).into_vec();
                // Entries of closed nodes are stale: they would be skipped when popped.
                entries.retain(|e| !st.closed.contains(e.node as usize));
                for e in &mut entries {
                    let v = e.node as usize;
                    e.f = e.g + st.heuristic(v, || h2(graph.from_index(v)));
                }
                heap = BinaryHeap::from(entries);
                second = Some(h2);
            }
        }
        let Some(Entry { g, node, parent: par, lazy, .. }) = heap.pop() else { break };
        let node = node as usize;
        if st.closed.contains(node) {
            continue;
        }
        if lazy != NOT_LAZY {
            verified += 1;
            if !filter.verify(&lazy_edges[lazy as usize]) {
                continue;
            }
        }
        if expanded == max_expanded {
            st.give_back();
            return Err(expanded);
        }
        st.touch(node);
        st.closed.insert(node);
        st.parent[node] = par;
        expanded += 1;
        let id = graph.from_index(node);
        if is_goal(id) {
            let mut path = vec![id];
            let mut cur = node;
            while st.parent[cur] != NO_PARENT {
                cur = st.parent[cur] as usize;
                path.push(graph.from_index(cur));
            }
            path.reverse();
            found = Some((g, path));
            break;
        }
        let pred = (par != NO_PARENT).then(|| graph.from_index(par as usize));
        for e in graph.edges(id) {
            let t = graph.to_index(e.target());
            if st.closed.contains(t) {
                continue;
            }
            let ng = g + edge_cost(e);
            // An edge that cannot lower its target's queued cost is dropped before the filter
            // is asked (its path-dependent test is the dearer one).
            if st.best_g[t].is_some_and(|b| ng >= b) || !filter.admit(pred, &e) {
                continue;
            }
            let lazy = filter.is_lazy(&e);
            if !lazy {
                st.touch(t);
                st.best_g[t] = Some(ng);
            }
            // Each node's heuristic is computed once per search (a node is queued again each
            // time a cheaper way to it turns up).
            let f = ng
                + st.heuristic(t, || match &mut second {
                    Some(h2) => h2(e.target()),
                    None => heuristic(e.target()),
                });
            let lazy = match lazy.then(|| u32::try_from(lazy_edges.len())) {
                Some(Ok(k)) if k != NOT_LAZY => {
                    lazy_edges.push(e);
                    k
                }
                Some(_) => {
                    // Beyond the side list's reach: checked now instead of when popped.
                    verified += 1;
                    if !filter.verify(&e) {
                        continue;
                    }
                    NOT_LAZY
                }
                None => NOT_LAZY,
            };
            heap.push(Entry { f, g: ng, node: t as u32, parent: node as u32, lazy });
        }
    }
    st.give_back();
    Ok(SearchOutcome { path: found, expanded, verified })
}

/// A search's per-node state: the best queued cost (non-lazy entries), the heuristic, the
/// parent of each closed node, the closed set, and the nodes touched (to reset).
struct Scratch<K> {
    best_g: Vec<Option<K>>,
    h: Vec<Option<K>>,
    parent: Vec<u32>,
    closed: FixedBitSet,
    touched: Vec<usize>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Option<Box<dyn std::any::Any>>> = const { std::cell::RefCell::new(None) };
}

impl<K: Copy + 'static> Scratch<K> {
    /// This thread's scratch for cost type `K`, for graphs of `n` nodes (fresh when there is
    /// none or another search holds it).
    fn take(n: usize) -> Self {
        let kept = SCRATCH.with(|cell| cell.try_borrow_mut().ok().and_then(|mut c| c.take()));
        let mut st = match kept.and_then(|b| b.downcast::<Scratch<K>>().ok()) {
            Some(b) => *b,
            None => Scratch {
                best_g: Vec::new(),
                h: Vec::new(),
                parent: Vec::new(),
                closed: FixedBitSet::new(),
                touched: Vec::new(),
            },
        };
        if st.best_g.len() < n {
            st.best_g.resize(n, None);
            st.h.resize(n, None);
            st.parent.resize(n, NO_PARENT);
            st.closed.grow(n);
        }
        st
    }

    /// Node `v`'s heuristic, computed by `compute` the first time it is asked for in this
    /// search (or since the heuristic changed).
    #[inline]
    fn heuristic(&mut self, v: usize, compute: impl FnOnce() -> K) -> K {
        match self.h[v] {
            Some(h) => h,
            None => {
                let h = compute();
                self.touch(v);
                self.h[v] = Some(h);
                h
            }
        }
    }

    #[inline]
    fn touch(&mut self, v: usize) {
        if self.best_g[v].is_none() && self.h[v].is_none() && !self.closed.contains(v) {
            self.touched.push(v);
        }
    }

    /// Resets what this search touched and keeps the arrays for the next.
    fn give_back(mut self) {
        for &v in &self.touched {
            self.best_g[v] = None;
            self.h[v] = None;
            self.parent[v] = NO_PARENT;
            self.closed.set(v, false);
        }
        self.touched.clear();
        SCRATCH.with(|cell| {
            if let Ok(mut c) = cell.try_borrow_mut() {
                *c = Some(Box::new(self));
            }
        });
    }
}
