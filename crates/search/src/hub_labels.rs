use crate::heap::Item;
use petgraph::visit::{EdgeRef, IntoEdges, NodeIndexable};
use rayon::prelude::*;
use std::collections::BinaryHeap;

/// No node.
const NONE: u32 = u32::MAX;

/// Bytes per label entry: hub, cost, parent.
const ENTRY_BYTES: usize = 16;

/// Hubs labelled at once grow by one for every this many hubs labelled before them.
const BATCH_PER_RANK: usize = 32;

/// The most hubs labelled at once.
const MAX_BATCH: usize = 256;

/// Seeds of each side that give [`HubLabels::query_bounded`] its first answer.
const FIRST_SEEDS: usize = 4;

/// Hub labels of an undirected graph (pruned landmark labeling, Akiba, Iwata and Yoshida 2013):
/// every node keeps a few hubs with its exact cost to each, such that every pair of nodes has a
/// hub on one of its shortest paths. The cost between two nodes is then the least sum over
/// their common hubs, found by walking two short sorted lists: no search at all. Each entry
/// also keeps the node's predecessor on its path from the hub, so paths come back too.
///
/// Many-to-many queries ([`HubLabels::query`]) take any number of sources and targets with
/// costs to reach them, as the ways from a point into a visibility graph are.
///
/// ```
/// use petgraph::graph::UnGraph;
/// use petgraph::visit::EdgeRef;
/// use viaplan_search::HubLabels;
/// // A square with a diagonal: 0-1-2-3-0, 0-2 of length 1.5.
/// let g = UnGraph::<(), f64>::from_edges([(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0), (3, 0, 1.0), (0, 2, 1.5)]);
/// let hl = HubLabels::build(&g, |e| *e.weight(), usize::MAX).unwrap();
/// assert_eq!(hl.query(&[(0, 0.0)], &[(2, 0.0)]), Some((1.5, vec![0, 2])));
/// // From 1 (reached at cost 0.25) to 3 (left at cost 1.0) or to 0 (left at cost 2.5):
/// // 0.25 + 2 + 1.0 by 3, against 0.25 + 1 + 2.5 by 0.
/// let (c, path) = hl.query(&[(1, 0.25)], &[(3, 1.0), (0, 2.5)]).unwrap();
/// assert_eq!(c, 3.25);
/// assert_eq!(path.len(), 3); // 1, then 0 or 2, then 3
/// ```
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct HubLabels {
    /// Per node, where its entries start (CSR).
    #[serde(with = "viaplan_store::flat")]
    off: Vec<u32>,
    /// Entries: the hub's rank (ascending within a node), the cost, the predecessor.
    #[serde(with = "viaplan_store::flat")]
    hub: Vec<u32>,
    #[serde(with = "viaplan_store::flat")]
    cost: Vec<f64>,
    #[serde(with = "viaplan_store::flat")]
    parent: Vec<u32>,
    /// The node of each rank.
    #[serde(with = "viaplan_store::flat")]
    node_of_rank: Vec<u32>,
}

impl HubLabels {
    /// Labels `graph` (undirected: every edge listed both ways, as petgraph's undirected graphs
    /// and viaplan's visibility graphs do) with edge costs `cost`, the most central nodes
    /// first (summed subtree sizes in sampled shortest-path trees). `None` as soon as the
    /// labels would take more than `max_bytes`.
    ///
    /// # Complexity
    /// One pruned Dijkstra per node; on graphs with small labels (road networks, visibility
    /// graphs of game maps), near-linear in the labels' total size times the degree.
    pub fn build<G, F>(graph: G, cost: F, max_bytes: usize) -> Option<Self>
    where
        G: IntoEdges + NodeIndexable,
        F: FnMut(G::EdgeRef) -> f64,
    {
        Self::build_with_progress(graph, cost, max_bytes, &|_, _| {})
    }

    /// As [`HubLabels::build`], calling `progress(hubs done, hubs in all)` every 256 hubs.
    pub fn build_with_progress<G, F>(
        graph: G,
        mut cost: F,
        max_bytes: usize,
        progress: &dyn Fn(usize, usize),
    ) -> Option<Self>
    where
        G: IntoEdges + NodeIndexable,
        F: FnMut(G::EdgeRef) -> f64,
    {
        let n = graph.node_bound();
        let mut adj: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        for (v, list) in adj.iter_mut().enumerate() {
            for e in graph.edges(graph.from_index(v)) {
                list.push((graph.to_index(e.target()) as u32, cost(e)));
            }
        }
        let order = hub_order(&adj);
        // Each node's label as it grows: hubs with their costs (what the pruning test reads,
        // kept apart from the predecessors it never needs).
        let mut labels: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        let mut parents: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut total = 0usize;
        let max_entries = max_bytes.saturating_sub(4 * (2 * n + 1)) / ENTRY_BYTES;
        let pool = std::sync::Mutex::new(Vec::new());
        let (mut r0, mut reported) = (0usize, 0usize);
        while r0 < n {
            if r0 >= reported {
                progress(r0, n);
                reported = r0 + 256;
            }
            // Hubs of one batch grow their trees at once, each pruned by the labels of the
            // batches before (not by each other's: a few entries more than one hub after
            // another would make, and as exact). The first hubs, whose trees span most of the
            // graph, go one at a time; batches grow with the rank. The batches depend on the
            // rank alone, so the labels are the same on any number of threads.
            let r1 = (r0 + (r0 / BATCH_PER_RANK).clamp(1, MAX_BATCH)).min(n);
            let trees: Vec<Vec<(u32, f64, u32)>> = (r0..r1)
                .into_par_iter()
                .map(|rank| {
                    let mut sc = pool.lock().ok().and_then(|mut p| p.pop()).unwrap_or_else(|| Scratch::new(n));
                    let tree = sc.pruned_tree(&adj, &labels, order[rank]);
                    if let Ok(mut p) = pool.lock() {
                        p.push(sc);
                    }
                    tree
                })
                .collect();
            for (rank, tree) in (r0..r1).zip(trees) {
                total += tree.len();
                if total > max_entries {
                    return None;
                }
                for (v, d, p) in tree {
                    labels[v as usize].push((rank as u32, d));
                    parents[v as usize].push(p);
                }
            }
            r0 = r1;
        }
        progress(n, n);
        let mut out = HubLabels {
            off: Vec::with_capacity(n + 1),
            hub: Vec::with_capacity(total),
            cost: Vec::with_capacity(total),
            parent: Vec::with_capacity(total),
            node_of_rank: order,
        };
        out.off.push(0);
        for (list, parents) in labels.into_iter().zip(parents) {
            for ((h, c), p) in list.into_iter().zip(parents) {
                out.hub.push(h);
                out.cost.push(c);
                out.parent.push(p);
            }
            out.off.push(out.hub.len() as u32);
        }
        Some(out)
    }

    /// The memory the labels take, in bytes.
    pub fn memory_bytes(&self) -> usize {
        self.hub.len() * ENTRY_BYTES + 4 * (self.off.len() + self.node_of_rank.len())
    }

    /// Label entries in all.
    pub fn entry_count(&self) -> usize {
        self.hub.len()
    }

    fn range(&self, v: u32) -> std::ops::Range<usize> {
        self.off[v as usize] as usize..self.off[v as usize + 1] as usize
    }

    /// The cheapest path from any of `sources` (node, cost to reach it) to any of `targets`
    /// (node, cost from it on): its total cost and its nodes. `None` when no pair is connected.
    /// Ties go to the smaller hub, then to the earlier source and target, so the answer is the
    /// same on every run.
    ///
    /// # Complexity
    /// O((|sources| + |targets|) x label size), with one scratch array per thread.
    pub fn query(&self, sources: &[(u32, f64)], targets: &[(u32, f64)]) -> Option<(f64, Vec<u32>)> {
        let found = self.join(sources, targets, 0..sources.len(), 0..targets.len())?;
        Some(self.path_of(sources, targets, found))
    }

    /// [`HubLabels::query`], given a lower bound on the cost of every path through each source
    /// (`source_floor[k]`, e.g. its cost plus the straight line on to the goal) and each target:
    /// the few seeds with the lowest floors give a first answer, and every seed whose floor is
    /// above its cost is left out of the full join. The same answer as [`HubLabels::query`]
    /// when the floors are lower bounds; much less work when most seeds lead away.
    ///
    /// ```
    /// use petgraph::graph::UnGraph;
    /// use petgraph::visit::EdgeRef;
    /// use viaplan_search::HubLabels;
    /// let g = UnGraph::<(), f64>::from_edges([(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0)]);
    /// let hl = HubLabels::build(&g, |e| *e.weight(), usize::MAX).unwrap();
    /// let (s, t) = ([(0, 0.0), (3, 5.0)], [(2, 0.5)]);
    /// assert_eq!(hl.query_bounded(&s, &t, &[0.0, 5.0], &[0.5]), hl.query(&s, &t));
    /// ```
    pub fn query_bounded(
        &self,
        sources: &[(u32, f64)],
        targets: &[(u32, f64)],
        source_floor: &[f64],
        target_floor: &[f64],
    ) -> Option<(f64, Vec<u32>)> {
        if sources.len() + targets.len() <= 4 * FIRST_SEEDS
            || source_floor.len() != sources.len()
            || target_floor.len() != targets.len()
        {
            return self.query(sources, targets);
        }
        let lowest = |floor: &[f64]| {
            let mut order: Vec<usize> = (0..floor.len()).collect();
            order.sort_by(|&a, &b| floor[a].total_cmp(&floor[b]).then(a.cmp(&b)));
            order.truncate(FIRST_SEEDS);
            order.sort_unstable();
            order
        };
        let first = self.join(sources, targets, lowest(source_floor).into_iter(), lowest(target_floor).into_iter());
        let Some((bound, ..)) = first else { return self.query(sources, targets) };
        // Generous by far more than rounding: a seed on a cheapest path has its floor at most
        // that path's cost, which is at most `bound`.
        let limit = bound * (1.0 + 1e-9) + 1e-9;
        let keep = |floor: &[f64]| (0..floor.len()).filter(|&k| floor[k] <= limit).collect::<Vec<usize>>();
        let found = self.join(sources, targets, keep(source_floor).into_iter(), keep(target_floor).into_iter())?;
        Some(self.path_of(sources, targets, found))
    }

    /// The cheapest (cost, hub, source, target) over the sources and targets of the indexes
    /// given (in increasing order), with [`HubLabels::query`]'s order of ties.
    fn join(
        &self,
        sources: &[(u32, f64)],
        targets: &[(u32, f64)],
        source_ix: impl Iterator<Item = usize>,
        target_ix: impl Iterator<Item = usize>,
    ) -> Option<(f64, u32, u32, u32)> {
        thread_local! {
            static BEST: std::cell::RefCell<Vec<(f64, u32)>> = const { std::cell::RefCell::new(Vec::new()) };
        }
        let n = self.node_of_rank.len();
        BEST.with(|cell| {
            let mut best = cell.borrow_mut();
            if best.len() < n {
                best.resize(n, (f64::INFINITY, NONE));
            }
            let mut touched: Vec<u32> = Vec::new();
            for k in source_ix {
                let (u, cu) = sources[k];
                if u as usize >= n {
                    continue;
                }
                let r = self.range(u);
                for (&h, &hc) in self.hub[r.clone()].iter().zip(&self.cost[r]) {
                    let (h, c) = (h as usize, cu + hc);
                    if c < best[h].0 {
                        if best[h].0.is_infinite() {
                            touched.push(h as u32);
                        }
                        best[h] = (c, k as u32);
                    }
                }
            }
            // The cheapest (cost, hub, source, target), in that order of ties.
            let mut found: Option<(f64, u32, u32, u32)> = None;
            let mut bound = f64::INFINITY;
            for k in target_ix {
                let (v, cv) = targets[k];
                if v as usize >= n {
                    continue;
                }
                let r = self.range(v);
                for (&h, &hc) in self.hub[r.clone()].iter().zip(&self.cost[r]) {
                    let (b, src) = best[h as usize];
                    let c = b + hc + cv;
                    // Most entries lose on cost alone; ties are ordered exactly.
                    if c > bound || !c.is_finite() {
                        continue;
                    }
                    if found.is_none_or(|(fc, fh, fs, ft)| c < fc || (c == fc && (h, src, k as u32) < (fh, fs, ft))) {
                        found = Some((c, h, src, k as u32));
                        bound = c;
                    }
                }
            }
            for &h in &touched {
                best[h as usize] = (f64::INFINITY, NONE);
            }
            found
        })
    }

    /// The cost and nodes of what [`HubLabels::join`] found.
    fn path_of(
        &self,
        sources: &[(u32, f64)],
        targets: &[(u32, f64)],
        (c, h, src, tgt): (f64, u32, u32, u32),
    ) -> (f64, Vec<u32>) {
        let mut path = self.path_to_hub(sources[src as usize].0, h);
        let mut back = self.path_to_hub(targets[tgt as usize].0, h);
        back.pop(); // the hub, already at the end of `path`
        path.extend(back.into_iter().rev());
        (c, path)
    }

    /// The nodes from `v` to the node of hub `h`, following the predecessors the labels keep.
    fn path_to_hub(&self, v: u32, h: u32) -> Vec<u32> {
        let mut path = vec![v];
        let mut x = v;
        for _ in 0..self.node_of_rank.len() {
            let r = self.range(x);
            let Ok(i) = self.hub[r.clone()].binary_search(&h) else { break };
            let p = self.parent[r.start + i];
            if p == NONE {
                break;
            }
            path.push(p);
            x = p;
        }
        path
    }
}

/// One thread's arrays for growing a hub's pruned tree, reset after each.
struct Scratch {
    tent: Vec<f64>,
    parent: Vec<u32>,
    root_cost: Vec<f64>,
    touched: Vec<u32>,
    heap: BinaryHeap<Item>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Scratch {
            tent: vec![f64::INFINITY; n],
            parent: vec![NONE; n],
            root_cost: vec![f64::INFINITY; n],
            touched: Vec::new(),
            heap: BinaryHeap::new(),
        }
    }

    /// The entries `root` adds as a hub: (node, cost, predecessor) for every node it reaches
    /// by Dijkstra that `labels` do not already reach as cheaply through an earlier hub (the
    /// search goes on only from the nodes it labels).
    fn pruned_tree(&mut self, adj: &[Vec<(u32, f64)>], labels: &[Vec<(u32, f64)>], root: u32) -> Vec<(u32, f64, u32)> {
        let mut tree = Vec::new();
        for &(h, c) in &labels[root as usize] {
            self.root_cost[h as usize] = c;
        }
        self.tent[root as usize] = 0.0;
        self.touched.push(root);
        self.heap.push(Item(0.0, root));
        while let Some(Item(d, v)) = self.heap.pop() {
            if d > self.tent[v as usize] {
                continue;
            }
            // Pruned: the labels so far already give a path this cheap (the most central hubs
            // come first in a label and are the likeliest witnesses).
            if labels[v as usize].iter().any(|&(h, c)| self.root_cost[h as usize] + c <= d) {
                continue;
            }
            tree.push((v, d, self.parent[v as usize]));
            for &(w, c) in &adj[v as usize] {
                let nd = d + c;
                if nd < self.tent[w as usize] {
                    if self.tent[w as usize].is_infinite() {
                        self.touched.push(w);
                    }
                    self.tent[w as usize] = nd;
                    self.parent[w as usize] = v;
                    self.heap.push(Item(nd, w));
                }
            }
        }
        for &t in &self.touched {
            self.tent[t as usize] = f64::INFINITY;
            self.parent[t as usize] = NONE;
        }
        self.touched.clear();
        for &(h, _) in &labels[root as usize] {
            self.root_cost[h as usize] = f64::INFINITY;
        }
        tree
    }
}

/// Trees sampled for the hub order: as many as about `SAMPLE_EDGES` edge relaxations allow,
/// between `MIN_SAMPLES` and `MAX_SAMPLES`. On v10000 and v50000, 640 trees make labels 16%
/// and 13% smaller than 160 did (and the build no slower); on aurora, with 42 edges per node,
/// 1.6% smaller for a third more build time, so dense graphs sample fewer.
const MAX_SAMPLES: usize = 640;
const MIN_SAMPLES: usize = 160;
const SAMPLE_EDGES: usize = 320_000_000;

/// Nodes by how many shortest paths pass through them, estimated on the shortest-path trees of
/// a few evenly spread roots (each node scores the size of its subtree in each tree; ties go to
/// the higher degree, then the smaller index): central nodes first make small labels, a known
/// gain over ordering by degree alone. Deterministic.
fn hub_order(adj: &[Vec<(u32, f64)>]) -> Vec<u32> {
    let n = adj.len();
    let edges: usize = adj.iter().map(Vec::len).sum();
    let samples = (SAMPLE_EDGES / edges.max(1)).clamp(MIN_SAMPLES, MAX_SAMPLES).min(n);
    let roots: Vec<u32> = (0..samples).map(|i| (i * n / samples.max(1)) as u32).collect();
    let scores: Vec<Vec<u32>> = roots
        .par_iter()
        .map(|&root| {
            let (mut d, mut parent) = (vec![f64::INFINITY; n], vec![NONE; n]);
            let mut settled: Vec<u32> = Vec::new();
            let mut heap = BinaryHeap::new();
            d[root as usize] = 0.0;
            heap.push(Item(0.0, root));
            while let Some(Item(c, v)) = heap.pop() {
                if c > d[v as usize] {
                    continue;
                }
                settled.push(v);
                for &(w, wc) in &adj[v as usize] {
                    if c + wc < d[w as usize] {
                        d[w as usize] = c + wc;
                        parent[w as usize] = v;
                        heap.push(Item(c + wc, w));
                    }
                }
            }
            // Subtree sizes, leaves first (reverse settle order).
            let mut size = vec![0u32; n];
            for &v in settled.iter().rev() {
                size[v as usize] += 1;
                if parent[v as usize] != NONE {
                    size[parent[v as usize] as usize] += size[v as usize];
                }
            }
            size
        })
        .collect();
    let mut score = vec![0u64; n];
    for s in &scores {
        for (x, &y) in score.iter_mut().zip(s) {
            *x += u64::from(y);
        }
    }
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by(|&a, &b| {
        score[b as usize]
            .cmp(&score[a as usize])
            .then(adj[b as usize].len().cmp(&adj[a as usize].len()))
            .then(a.cmp(&b))
    });
    order
}
