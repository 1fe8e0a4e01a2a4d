use crate::heap::RadixHeap;
use petgraph::visit::{EdgeRef, IntoEdges, NodeIndexable};

/// Landmark distances for the ALT heuristic (A*, landmarks, triangle inequality): for a few
/// landmarks `L`, the cost from `L` to every node. For any target `t`, `d(L, t) - d(L, v)` is a
/// lower bound of the cost from `v` to `t` on a directed graph, and the maximum over landmarks is a
/// consistent heuristic.
///
/// ```
/// use petgraph::graph::DiGraph;
/// use petgraph::visit::EdgeRef;
/// use viaplan_search::Landmarks;
/// let g = DiGraph::<(), f64>::from_edges([(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0)]);
/// let lm = Landmarks::farthest(&g, 2, |e| *e.weight());
/// // From node 1 to node 3 costs 2; the bound from the landmarks cannot exceed that.
/// let to3: Vec<f64> = (0..lm.count()).map(|l| lm.from(l, 3)).collect();
/// assert!(lm.lower_bound(1, &to3) <= 2.0);
/// ```
///
/// The costs are kept node by node (a node's costs from all landmarks side by side), so a bound
/// reads one run of memory per node.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "Stored")]
pub struct Landmarks {
    #[serde(with = "viaplan_store::flat")]
    ids: Vec<usize>,
    /// `costs[v * ids.len() + l]`: the cost from landmark `l` to node `v`.
    #[serde(with = "viaplan_store::flat")]
    costs: Vec<f64>,
}

/// [`Landmarks`] as read, checked before use.
#[derive(serde::Deserialize)]
struct Stored {
    #[serde(with = "viaplan_store::flat")]
    ids: Vec<usize>,
    #[serde(with = "viaplan_store::flat")]
    costs: Vec<f64>,
}

impl TryFrom<Stored> for Landmarks {
    type Error = String;
    fn try_from(s: Stored) -> Result<Self, String> {
        let k = s.ids.len();
        if k == 0 && !s.costs.is_empty() || k > 0 && s.costs.len() % k != 0 {
            return Err(format!("{} landmark costs for {k} landmarks", s.costs.len()));
        }
        Ok(Landmarks { ids: s.ids, costs: s.costs })
    }
}

/// Costs from node index `source` to every node (`f64::INFINITY` where unreachable): Dijkstra's
/// algorithm, as the landmarks use it, for callers that choose their landmarks themselves (and
/// run these in parallel) before [`Landmarks::new`].
///
/// ```
/// use petgraph::graph::UnGraph;
/// use petgraph::visit::EdgeRef;
/// let g = UnGraph::<(), f64>::from_edges([(0, 1, 1.0), (1, 2, 2.0)]);
/// assert_eq!(viaplan_search::costs_from(&g, 0, |e| *e.weight()), vec![0.0, 1.0, 3.0]);
/// ```
pub fn costs_from<G, F>(graph: G, source: usize, mut cost: F) -> Vec<f64>
where
    G: IntoEdges + NodeIndexable,
    F: FnMut(G::EdgeRef) -> f64,
{
    dijkstra(graph, source, &mut cost)
}

/// Costs from `source` to every node (`f64::INFINITY` where unreachable).
fn dijkstra<G, F>(graph: G, source: usize, cost: &mut F) -> Vec<f64>
where
    G: IntoEdges + NodeIndexable,
    F: FnMut(G::EdgeRef) -> f64,
{
    costs_from_seeds(graph.node_bound(), &[(source as u32, 0.0)], |u, relax| {
        for e in graph.edges(graph.from_index(u as usize)) {
            relax.edge(graph.to_index(e.target()) as u32, cost(e));
        }
    })
}

/// Costs from several seeds, each reached at its own cost, to every node (`f64::INFINITY`
/// where unreachable), over the adjacency `edges(v, relax)` (which calls [`Relax::edge`] for
/// every edge out of `v`, with its target and cost): Dijkstra's algorithm without a graph type,
/// for a compressed adjacency read in place (no edge is copied into a list first), or a graph
/// changed at a few nodes (a seed whose own edges are replaced by the seeds' costs lists none).
///
/// ```
/// // A path 0 - 1 - 2 - 3 with unit edges, entered at 1 (cost 5) and at 3 (cost 0.5).
/// let adj = [vec![1], vec![0, 2], vec![1, 3], vec![2]];
/// let d = viaplan_search::costs_from_seeds(4, &[(1, 5.0), (3, 0.5)], |v, relax| {
///     adj[v as usize].iter().for_each(|&w| relax.edge(w, 1.0))
/// });
/// assert_eq!(d, vec![3.5, 2.5, 1.5, 0.5]);
/// ```
pub fn costs_from_seeds(
    node_bound: usize,
    seeds: &[(u32, f64)],
    mut edges: impl FnMut(u32, &mut Relax<'_>),
) -> Vec<f64> {
    let mut d = vec![f64::INFINITY; node_bound];
    let mut heap = RadixHeap::new();
    for &(s, c) in seeds {
        if c < d[s as usize] {
            d[s as usize] = c;
            heap.push(c, s);
        }
    }
    while let Some((du, u)) = heap.pop() {
        if du > d[u as usize] {
            continue;
        }
        edges(u, &mut Relax { d: &mut d, heap: &mut heap, from: du });
    }
    d
}

/// The edges out of the node [`costs_from_seeds`] is settling, handed to it one at a time.
pub struct Relax<'a> {
    d: &'a mut [f64],
    heap: &'a mut RadixHeap,
    from: f64,
}

impl Relax<'_> {
    /// An edge to node `to` of cost `cost` (non-negative).
    #[inline]
    pub fn edge(&mut self, to: u32, cost: f64) {
        let nd = self.from + cost;
        if nd < self.d[to as usize] {
            self.d[to as usize] = nd;
            self.heap.push(nd, to);
        }
    }
}

impl Landmarks {
    /// Picks up to `k` landmarks farthest-first (the first is the node farthest from node 0,
    /// each next one the reachable node farthest from those chosen) and computes the costs from
    /// each. Deterministic.
    ///
    /// # Complexity
    /// `k + 1` runs of Dijkstra.
    pub fn farthest<G, F>(graph: G, k: usize, mut cost: F) -> Self
    where
        G: IntoEdges + NodeIndexable,
        F: FnMut(G::EdgeRef) -> f64,
    {
        let n = graph.node_bound();
        if n == 0 || k == 0 {
            return Landmarks::default();
        }
        let argmax = |d: &[f64]| {
            (0..d.len())
                .filter(|&i| d[i].is_finite())
                .max_by(|&a, &b| d[a].total_cmp(&d[b]).then(b.cmp(&a)))
                .unwrap_or(0)
        };
        let seed = dijkstra(graph, 0, &mut cost);
        let mut ids = vec![argmax(&seed)];
        let mut from = vec![dijkstra(graph, ids[0], &mut cost)];
        let mut nearest: Vec<f64> = from[0].clone();
        while ids.len() < k {
            let next = argmax(&nearest);
            if ids.contains(&next) || nearest[next] == 0.0 {
                break;
            }
            let d = dijkstra(graph, next, &mut cost);
            for (m, x) in nearest.iter_mut().zip(&d) {
                if x.is_finite() && (!m.is_finite() || x < m) {
                    *m = *x;
                }
            }
            ids.push(next);
            from.push(d);
        }
        Landmarks::new(ids, from)
    }

    /// Landmarks chosen by the caller: node indices `ids` and, for each, its costs to every node
    /// (from [`costs_from`]).
    ///
    /// # Panics
    /// If `from` does not hold one list per landmark, all of one length.
    pub fn new(ids: Vec<usize>, from: Vec<Vec<f64>>) -> Self {
        assert_eq!(ids.len(), from.len(), "one list of costs per landmark");
        let n = from.first().map_or(0, Vec::len);
        assert!(from.iter().all(|d| d.len() == n), "every landmark's costs reach every node");
        let costs = (0..n).flat_map(|v| from.iter().map(move |d| d[v])).collect();
        Landmarks { ids, costs }
    }

    /// The landmarks' node indices.
    pub fn ids(&self) -> &[usize] {
        &self.ids
    }

    /// Number of landmarks.
    pub fn count(&self) -> usize {
        self.ids.len()
    }

    /// The cost from landmark `l` to node index `v`.
    pub fn from(&self, l: usize, v: usize) -> f64 {
        self.costs[v * self.ids.len() + l]
    }

    /// The costs from every landmark to node index `v`, in landmark order.
    fn at(&self, v: usize) -> &[f64] {
        let k = self.ids.len();
        &self.costs[v * k..v * k + k]
    }

    /// The ALT lower bound of the cost from node index `v` to a target whose costs from the
    /// landmarks are `target` (one per landmark): the largest finite `target[l] - d(l, v)`, or 0.
    pub fn lower_bound(&self, v: usize, target: &[f64]) -> f64 {
        Self::bound(self.at(v), target)
    }

    /// [`Landmarks::lower_bound`] for a node that is not one of the landmarks' (a query's own),
    /// given its costs from the landmarks `from`: the largest finite `target[l] - from[l]`, or 0.
    /// Consistent with the landmarks' nodes when `from` are true costs over the same graph.
    ///
    /// ```
    /// use viaplan_search::Landmarks;
    /// assert_eq!(Landmarks::bound(&[1.0, f64::INFINITY], &[4.0, 9.0]), 3.0);
    /// assert_eq!(Landmarks::bound(&[5.0], &[4.0]), 0.0);
    /// ```
    pub fn bound(from: &[f64], target: &[f64]) -> f64 {
        let mut best = 0.0f64;
        for (t, &dv) in target.iter().zip(from) {
            if t.is_finite() && dv.is_finite() {
                best = best.max(t - dv);
            }
        }
        best
    }

    /// The ALT lower bound on an undirected graph (costs the same both ways): the largest finite
    /// `|target[l] - d(l, v)|`, or 0. Consistent, like [`Landmarks::lower_bound`].
    ///
    /// ```
    /// use petgraph::graph::UnGraph;
    /// use petgraph::visit::EdgeRef;
    /// use viaplan_search::{Landmarks, costs_from};
    /// let g = UnGraph::<(), f64>::from_edges([(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0)]);
    /// let lm = Landmarks::new(vec![3], vec![costs_from(&g, 3, |e| *e.weight())]);
    /// // From node 0 to node 2: the landmark at 3 is 3 from node 0 and 1 from node 2.
    /// assert_eq!(lm.lower_bound_undirected(0, &[lm.from(0, 2)]), 2.0);
    /// ```
    pub fn lower_bound_undirected(&self, v: usize, target: &[f64]) -> f64 {
        self.lower_bound_between(v, target, target)
    }

    /// The ALT lower bound on an undirected graph when the target's costs from the landmarks
    /// are known only as two one-sided bounds: for landmark `l`, every way from a node `v` to
    /// the target costs at least `reach[l] - d(l, v)` (the target is `reach[l]` from `l` by
    /// the cheapest way in) and at least `d(l, v) - leave[l]` (every way in arrives from a place
    /// at most `leave[l]` less its last leg from `l`). The largest finite such bound, or 0; with
    /// `reach == leave` the bound of [`Landmarks::lower_bound_undirected`]. Consistent when the
    /// bounds hold for every `v`, since `d(l, .)` changes along an edge by at most its cost.
    ///
    /// ```
    /// use viaplan_search::Landmarks;
    /// // Costs 1 from landmark 0 and 6 from landmark 1 at node 0.
    /// let lm = Landmarks::new(vec![3, 4], vec![vec![1.0], vec![6.0]]);
    /// // Landmark 0 bounds from below (4 - 1), landmark 1 from above (6 - 2).
    /// assert_eq!(lm.lower_bound_between(0, &[4.0, 7.0], &[4.0, 2.0]), 4.0);
    /// ```
    pub fn lower_bound_between(&self, v: usize, reach: &[f64], leave: &[f64]) -> f64 {
        let mut best = 0.0f64;
        for ((r, b), &dv) in reach.iter().zip(leave).zip(self.at(v)) {
            if dv.is_finite() {
                if r.is_finite() {
                    best = best.max(r - dv);
                }
                if b.is_finite() {
                    best = best.max(dv - b);
                }
            }
        }
        best
    }
}
