//! Contraction hierarchies (Geisberger, Sanders, Schultes, Delling 2008): nodes are contracted
//! one by one in order of importance, adding a shortcut wherever a shortest path ran through the
//! node; a query then searches only upward from both ends and meets in the middle. Exact:
//! every distance equals Dijkstra's on the original graph.

use crate::heap::Item;
use petgraph::visit::{EdgeRef, IntoEdgeReferences, NodeIndexable};
use std::collections::BinaryHeap;

const NONE: u32 = u32::MAX;

/// Bytes per arc: the arc and its place in the upward or downward list.
const ARC_BYTES: usize = std::mem::size_of::<Arc>() + 4;

/// An edge of the hierarchy: an original edge or a shortcut over `mid` made of two edges.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Arc {
    pub(crate) from: u32,
    pub(crate) to: u32,
    pub(crate) weight: f64,
    /// The two edges a shortcut stands for (`NONE` for an original edge).
    first: u32,
    second: u32,
}

/// Stored in 24 bytes, so the hierarchy's arcs are one byte string.
impl viaplan_store::Flat for Arc {
    const SIZE: usize = 24;
    #[inline]
    fn put(&self, out: &mut Vec<u8>) {
        (self.from, self.to).put(out);
        self.weight.put(out);
        (self.first, self.second).put(out);
    }
    #[inline]
    fn get(b: &[u8]) -> Self {
        let (from, to) = <(u32, u32)>::get(&b[..8]);
        let (first, second) = <(u32, u32)>::get(&b[16..]);
        Arc { from, to, weight: f64::get(&b[8..16]), first, second }
    }
}

/// A contraction hierarchy over a directed graph with non-negative costs.
///
/// ```
/// use petgraph::graph::DiGraph;
/// use petgraph::visit::EdgeRef;
/// use viaplan_search::ContractionHierarchy;
/// let g = DiGraph::<(), f64>::from_edges([(0, 1, 1.0), (1, 2, 1.0), (0, 2, 3.0), (2, 3, 1.0)]);
/// let ch = ContractionHierarchy::build(&g, |e| *e.weight());
/// let (cost, path) = ch.query(&[(0, 0.0)], &[(3, 0.0)]).unwrap();
/// assert_eq!(cost, 3.0);
/// assert_eq!(path, [0, 1, 2, 3]);
/// assert!(ch.query(&[(3, 0.0)], &[(0, 0.0)]).is_none()); // one way
/// ```
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct ContractionHierarchy {
    #[serde(with = "viaplan_store::flat")]
    pub(crate) arcs: Vec<Arc>,
    /// Per node, the arcs leaving it upward (to a node contracted later).
    #[serde(with = "viaplan_store::flat")]
    pub(crate) up_off: Vec<u32>,
    #[serde(with = "viaplan_store::flat")]
    pub(crate) up: Vec<u32>,
    /// Per node, the arcs entering it from a node contracted later (for the backward search).
    #[serde(with = "viaplan_store::flat")]
    pub(crate) down_off: Vec<u32>,
    #[serde(with = "viaplan_store::flat")]
    pub(crate) down: Vec<u32>,
    shortcuts: usize,
}

/// The graph during contraction: per node, arcs out and in among the nodes not yet contracted.
struct Work {
    out: Vec<Vec<u32>>,
    inn: Vec<Vec<u32>>,
    done: Vec<bool>,
}

/// How many nodes a witness search may settle before it gives up (and the shortcut is added,
/// which is never wrong, only larger).
const WITNESS_LIMIT: usize = 64;

impl ContractionHierarchy {
    /// Builds the hierarchy of `graph` with edge costs `cost` (parallel edges keep the
    /// cheapest). Deterministic.
    ///
    /// # Complexity
    /// Roughly O(n log n) contractions with bounded witness searches on road networks.
    pub fn build<G, F>(graph: G, cost: F) -> Self
    where
        G: IntoEdgeReferences + NodeIndexable,
        F: FnMut(G::EdgeRef) -> f64,
    {
        Self::build_within(graph, cost, usize::MAX).unwrap_or_default()
    }

    /// As [`ContractionHierarchy::build`], giving up (`None`) as soon as the hierarchy would
    /// take more than `max_bytes` (see [`ContractionHierarchy::memory_bytes`]).
    pub fn build_within<G, F>(graph: G, mut cost: F, max_bytes: usize) -> Option<Self>
    where
        G: IntoEdgeReferences + NodeIndexable,
        F: FnMut(G::EdgeRef) -> f64,
    {
        let n = graph.node_bound();
        let mut arcs: Vec<Arc> = Vec::new();
        for e in graph.edge_references() {
            let (u, v) = (graph.to_index(e.source()) as u32, graph.to_index(e.target()) as u32);
            if u != v {
                arcs.push(Arc { from: u, to: v, weight: cost(e), first: NONE, second: NONE });
            }
        }
        // Cheapest of parallel edges.
        arcs.sort_by(|a, b| (a.from, a.to).cmp(&(b.from, b.to)).then(a.weight.total_cmp(&b.weight)));
        arcs.dedup_by(|a, b| a.from == b.from && a.to == b.to);
        let max_arcs = max_bytes.saturating_sub(8 * (n + 1)) / ARC_BYTES;
        if arcs.len() > max_arcs {
            return None;
        }
        let mut w = Work { out: vec![Vec::new(); n], inn: vec![Vec::new(); n], done: vec![false; n] };
        for (i, a) in arcs.iter().enumerate() {
            w.out[a.from as usize].push(i as u32);
            w.inn[a.to as usize].push(i as u32);
        }
        let mut rank = vec![0u32; n];
        let mut level = vec![0u32; n];
        let mut heap: BinaryHeap<(std::cmp::Reverse<i64>, std::cmp::Reverse<u32>)> = BinaryHeap::new();
        let mut scratch = Scratch::new(n);
        for v in 0..n as u32 {
            let p = priority(&arcs, &w, &level, v, &mut scratch);
            heap.push((std::cmp::Reverse(p), std::cmp::Reverse(v)));
        }
        let mut next_rank = 0u32;
        let mut shortcuts = 0usize;
        while let Some((std::cmp::Reverse(p), std::cmp::Reverse(v))) = heap.pop() {
            if w.done[v as usize] {
                continue;
            }
            // Lazy update: contract only if still the least important.
            let now = priority(&arcs, &w, &level, v, &mut scratch);
            if now > p && heap.peek().is_some_and(|top| now > top.0.0) {
                heap.push((std::cmp::Reverse(now), std::cmp::Reverse(v)));
                continue;
            }
            for (u, x, weight, first, second) in needed_shortcuts(&arcs, &w, v, &mut scratch) {
                let i = arcs.len() as u32;
                arcs.push(Arc { from: u, to: x, weight, first, second });
                w.out[u as usize].push(i);
                w.inn[x as usize].push(i);
                shortcuts += 1;
            }
            if arcs.len() > max_arcs {
                return None;
            }
            w.done[v as usize] = true;
            rank[v as usize] = next_rank;
            next_rank += 1;
            for &a in w.out[v as usize].iter().chain(&w.inn[v as usize]) {
                let (f, t) = (arcs[a as usize].from as usize, arcs[a as usize].to as usize);
                for y in [f, t] {
                    if !w.done[y] {
                        level[y] = level[y].max(level[v as usize] + 1);
                    }
                }
            }
            // Drop arcs to contracted nodes from the neighbours' lists.
            let (outs, ins) = (w.out[v as usize].clone(), w.inn[v as usize].clone());
            for a in outs {
                let t = arcs[a as usize].to as usize;
                w.inn[t].retain(|&b| b != a);
            }
            for a in ins {
                let f = arcs[a as usize].from as usize;
                w.out[f].retain(|&b| b != a);
            }
        }
        // Upward arcs by tail, downward arcs by head.
        let mut up_lists: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut down_lists: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (i, a) in arcs.iter().enumerate() {
            if rank[a.to as usize] > rank[a.from as usize] {
                up_lists[a.from as usize].push(i as u32);
            } else {
                down_lists[a.to as usize].push(i as u32);
            }
        }
        let csr = |lists: Vec<Vec<u32>>| {
            let mut off = vec![0u32; n + 1];
            for (i, l) in lists.iter().enumerate() {
                off[i + 1] = off[i] + l.len() as u32;
            }
            (off, lists.into_iter().flatten().collect::<Vec<u32>>())
        };
        let (up_off, up) = csr(up_lists);
        let (down_off, down) = csr(down_lists);
        Some(ContractionHierarchy { arcs, up_off, up, down_off, down, shortcuts })
    }

    /// The memory the hierarchy takes, in bytes (its arcs and their two indexes).
    pub fn memory_bytes(&self) -> usize {
        self.arcs.len() * ARC_BYTES + 4 * (self.up_off.len() + self.down_off.len())
    }

    /// Shortcuts added by the contraction.
    pub fn shortcut_count(&self) -> usize {
        self.shortcuts
    }

    /// Nodes.
    pub fn node_count(&self) -> usize {
        self.up_off.len().saturating_sub(1)
    }

    /// The cheapest path from any of `sources` (node, cost to reach it) to any of `targets`
    /// (node, cost from it on): the total cost and the nodes along it, unpacked to original
    /// edges. `None` when no target is reachable. Deterministic: the same answer on every run.
    pub fn query(&self, sources: &[(u32, f64)], targets: &[(u32, f64)]) -> Option<(f64, Vec<u32>)> {
        self.query_counted(sources, targets).0
    }

    /// [`ContractionHierarchy::query`], with the number of nodes the two searches settled.
    ///
    /// The two upward searches take turns by the smaller key and stop as soon as neither can
    /// beat the best meeting found; a node reached more cheaply from above is not expanded
    /// (stall-on-demand). Only the nodes reached are touched.
    pub fn query_counted(&self, sources: &[(u32, f64)], targets: &[(u32, f64)]) -> (Option<(f64, Vec<u32>)>, usize) {
        thread_local! {
            /// The two searches' scratch arrays, reset over the nodes they touched.
            static BOTH: std::cell::RefCell<[Side; 2]> = const { std::cell::RefCell::new([Side::new(), Side::new()]) };
        }
        BOTH.with(|cell| {
            let mut guard = cell.borrow_mut();
            let [fwd, bwd] = &mut *guard;
            let n = self.node_count();
            fwd.start(n, sources);
            bwd.start(n, targets);
            let mut best: Option<(f64, u32)> = None;
            let mut settled = 0usize;
            loop {
                let key = |s: &Side| s.heap.peek().map_or(f64::INFINITY, |i| i.0);
                let (kf, kb) = (key(fwd), key(bwd));
                if kf.min(kb) >= best.map_or(f64::INFINITY, |b| b.0) {
                    break;
                }
                // Forward (up arcs by tail, stalled by down arcs into the node) or backward.
                let forward = kf <= kb;
                let (this, other) = if forward { (&mut *fwd, &*bwd) } else { (&mut *bwd, &*fwd) };
                let Some(Item(d, v)) = this.heap.pop() else { break };
                if d > this.dist[v as usize] {
                    continue;
                }
                settled += 1;
                let o = other.dist[v as usize];
                if o.is_finite() {
                    let c = d + o;
                    if best.is_none_or(|(b, bv)| c < b || (c == b && v < bv)) {
                        best = Some((c, v));
                    }
                }
                let (off, lists, stall_off, stall_lists) = if forward {
                    (&self.up_off, &self.up, &self.down_off, &self.down)
                } else {
                    (&self.down_off, &self.down, &self.up_off, &self.up)
                };
                let head = |a: &Arc, fw: bool| if fw { a.to } else { a.from };
                let tail = |a: &Arc, fw: bool| if fw { a.from } else { a.to };
                let range = |off: &[u32], v: u32| off[v as usize] as usize..off[v as usize + 1] as usize;
                let stalled = stall_lists[range(stall_off, v)].iter().any(|&a| {
                    let arc = &self.arcs[a as usize];
                    this.dist[tail(arc, forward) as usize] + arc.weight < d
                });
                if stalled {
                    continue;
                }
                for &a in &lists[range(off, v)] {
                    let arc = &self.arcs[a as usize];
                    this.relax(head(arc, forward), d + arc.weight, a);
                }
            }
            let found = best.map(|(cost, meet)| {
                (cost, self.path_through(meet, |v| fwd.parent[v as usize], |v| bwd.parent[v as usize]))
            });
            fwd.reset();
            bwd.reset();
            (found, settled)
        })
    }

    /// The upward search from `sources` (node, cost to reach it): one half of a query, to be
    /// met with a [`ContractionHierarchy::backward`] search by [`ContractionHierarchy::meet`].
    /// Searching the two halves apart lets a caller redo one side only when its seeds change.
    pub fn forward(&self, sources: &[(u32, f64)]) -> UpwardSearch {
        self.upward(sources, true, Space::Stalled)
    }

    /// The upward search backward from `targets` (node, cost from it on).
    pub fn backward(&self, targets: &[(u32, f64)]) -> UpwardSearch {
        self.upward(targets, false, Space::Stalled)
    }

    /// The whole upward search space of `seeds` with exact costs on it (no stalling), as a
    /// one-to-all sweep needs: forward, or backward from targets.
    pub(crate) fn upward_space(&self, seeds: &[(u32, f64)], forward: bool) -> UpwardSearch {
        self.upward(seeds, forward, Space::Exact)
    }

    /// The upward search from `seeds` (forward, or backward from targets) kept to answer
    /// queries later, with no search: the nodes it settles, by node, each with its cost and the
    /// arc it was reached by, leaving out those a node above reaches more cheaply (stalled: no
    /// shortest up-down path meets there). Two labels meet in
    /// [`ContractionHierarchy::meet_labels`].
    ///
    /// ```
    /// use petgraph::graph::DiGraph;
    /// use petgraph::visit::EdgeRef;
    /// use viaplan_search::ContractionHierarchy;
    /// let g = DiGraph::<(), f64>::from_edges([(0, 1, 1.0), (1, 2, 1.0), (0, 2, 3.0), (2, 3, 1.0)]);
    /// let ch = ContractionHierarchy::build(&g, |e| *e.weight());
    /// let (from, to) = (ch.label(&[(0, 0.0)], true), ch.label(&[(3, 0.5)], false));
    /// assert_eq!(ch.meet_labels(&from, &to), Some((3.5, vec![0, 1, 2, 3])));
    /// let (back, home) = (ch.label(&[(3, 0.0)], true), ch.label(&[(0, 0.0)], false));
    /// assert_eq!(ch.meet_labels(&back, &home), None); // one way
    /// assert!(ch.is_label(&from, true) && ch.is_label(&to, false));
    /// ```
    pub fn label(&self, seeds: &[(u32, f64)], forward: bool) -> Vec<LabelEntry> {
        let mut entries: Vec<LabelEntry> = self
            .upward(seeds, forward, Space::Pruned)
            .reached
            .into_iter()
            .map(|(node, cost, arc)| LabelEntry { node, arc, cost })
            .collect();
        entries.sort_unstable_by_key(|e| e.node);
        entries
    }

    /// The cheapest path through a forward label and a backward one (see
    /// [`ContractionHierarchy::label`]): the cost and the nodes along it, unpacked, as
    /// [`ContractionHierarchy::query`] from the labels' seeds gives (ties to the smaller meeting
    /// node). One merge of the two sorted lists.
    pub fn meet_labels(&self, fwd: &[LabelEntry], bwd: &[LabelEntry]) -> Option<(f64, Vec<u32>)> {
        let (mut i, mut j) = (0, 0);
        let mut best: Option<(f64, u32)> = None;
        while i < fwd.len() && j < bwd.len() {
            let (a, b) = (&fwd[i], &bwd[j]);
            match a.node.cmp(&b.node) {
                std::cmp::Ordering::Less => i += 1,
                std::cmp::Ordering::Greater => j += 1,
                std::cmp::Ordering::Equal => {
                    let c = a.cost + b.cost;
                    if best.is_none_or(|(x, _)| c < x) {
                        best = Some((c, a.node));
                    }
                    i += 1;
                    j += 1;
                }
            }
        }
        let arc_in =
            |label: &[LabelEntry], v: u32| label.binary_search_by_key(&v, |e| e.node).map_or(NONE, |k| label[k].arc);
        best.map(|(cost, meet)| (cost, self.path_through(meet, |v| arc_in(fwd, v), |v| arc_in(bwd, v))))
    }

    /// Whether `label` could be one of this hierarchy's labels (forward or backward): sorted by
    /// node, each node once and in range, each arc one of the hierarchy's arcs into the node
    /// (out of it, backward) from another node of the label. A label read from a file is
    /// checked before it is used, since a bad one could send a path round in circles.
    pub fn is_label(&self, label: &[LabelEntry], forward: bool) -> bool {
        let n = self.node_count() as u32;
        label.windows(2).all(|w| w[0].node < w[1].node)
            && label.iter().all(|e| {
                e.node < n
                    && !e.cost.is_nan()
                    && (e.arc == NONE
                        || self.arcs.get(e.arc as usize).is_some_and(|a| {
                            let (head, tail) = if forward { (a.to, a.from) } else { (a.from, a.to) };
                            // Up the hierarchy: listed among its tail's upward arcs (its head's
                            // downward ones, backward).
                            let (off, list) =
                                if forward { (&self.up_off, &self.up) } else { (&self.down_off, &self.down) };
                            let listed = off.get(tail as usize..tail as usize + 2).is_some_and(|r| {
                                list.get(r[0] as usize..r[1] as usize).is_some_and(|l| l.contains(&e.arc))
                            });
                            head == e.node && listed && label.binary_search_by_key(&tail, |x| x.node).is_ok()
                        }))
            })
    }

    /// The cheapest path through the two searches: cost and nodes, unpacked (ties to the
    /// smaller meeting node).
    pub fn meet(&self, fwd: &UpwardSearch, bwd: &UpwardSearch) -> Option<(f64, Vec<u32>)> {
        thread_local! {
            /// Per node: the arc the forward and the backward search reached it by, and the
            /// backward cost (`NONE` and infinite: not reached); reset after each call.
            static MEET: std::cell::RefCell<(Vec<u32>, Vec<u32>, Vec<f64>)> =
                const { std::cell::RefCell::new((Vec::new(), Vec::new(), Vec::new())) };
        }
        MEET.with(|cell| {
            let mut guard = cell.borrow_mut();
            let (front, back, back_cost) = &mut *guard;
            let n = self.node_count();
            if front.len() < n {
                front.resize(n, NONE);
                back.resize(n, NONE);
                back_cost.resize(n, f64::INFINITY);
            }
            for &(v, d, a) in &bwd.reached {
                back[v as usize] = a;
                back_cost[v as usize] = d;
            }
            for &(v, _, a) in &fwd.reached {
                front[v as usize] = a;
            }
            let mut best: Option<(f64, u32)> = None;
            for &(v, df, _) in &fwd.reached {
                let db = back_cost[v as usize];
                if db.is_finite() {
                    let c = df + db;
                    if best.is_none_or(|(b, bv)| c < b || (c == b && v < bv)) {
                        best = Some((c, v));
                    }
                }
            }
            let found =
                best.map(|(cost, meet)| (cost, self.path_through(meet, |v| front[v as usize], |v| back[v as usize])));
            for &(v, _, _) in &bwd.reached {
                back[v as usize] = NONE;
                back_cost[v as usize] = f64::INFINITY;
            }
            for &(v, _, _) in &fwd.reached {
                front[v as usize] = NONE;
            }
            found
        })
    }

    /// The path through `meet`, unpacked: the forward half's arcs from a seed up to it (`front`:
    /// per node, the arc the forward search reached it by), then the backward half's down to a
    /// target (`back`). A node either search reached has arcs leading back to one of its seeds.
    fn path_through(&self, meet: u32, front: impl Fn(u32) -> u32, back: impl Fn(u32) -> u32) -> Vec<u32> {
        let mut arcs_fwd = Vec::new();
        let mut v = meet;
        while front(v) != NONE {
            let a = front(v);
            arcs_fwd.push(a);
            v = self.arcs[a as usize].from;
        }
        arcs_fwd.reverse();
        let mut path = vec![v];
        for a in arcs_fwd {
            self.unpack(a, &mut path);
        }
        let mut v = meet;
        while back(v) != NONE {
            let a = back(v);
            self.unpack(a, &mut path);
            v = self.arcs[a as usize].to;
        }
        path
    }

    /// Appends the nodes after the tail of arc `a`, unpacked.
    fn unpack(&self, a: u32, path: &mut Vec<u32>) {
        let arc = self.arcs[a as usize];
        if arc.first == NONE {
            path.push(arc.to);
        } else {
            self.unpack(arc.first, path);
            self.unpack(arc.second, path);
        }
    }

    /// A full upward Dijkstra from `seeds` (forward: up arcs by tail, to the head; backward:
    /// down arcs by head, to the tail). With `stall`, a node reached more cheaply from a node
    /// above it is settled but not expanded (its cost may be too high, never too low, and no
    /// shortest up-down path needs it). Only the nodes reached are touched (a thread's scratch
    /// arrays are reused), so a query costs what it settles, not the graph's size.
    fn upward(&self, seeds: &[(u32, f64)], forward: bool, space: Space) -> UpwardSearch {
        let stall = space != Space::Exact;
        let n = self.node_count();
        let (off, lists, stall_off, stall_lists) = if forward {
            (&self.up_off, &self.up, &self.down_off, &self.down)
        } else {
            (&self.down_off, &self.down, &self.up_off, &self.up)
        };
        thread_local! {
            /// Per node: cost, settled, the arc reached by; reset over the nodes touched.
            static SCRATCH: std::cell::RefCell<(Vec<f64>, Vec<bool>, Vec<u32>)> =
                const { std::cell::RefCell::new((Vec::new(), Vec::new(), Vec::new())) };
        }
        SCRATCH.with(|cell| {
            let mut guard = cell.borrow_mut();
            let (dist, done, parent) = &mut *guard;
            if dist.len() < n {
                dist.resize(n, f64::INFINITY);
                done.resize(n, false);
                parent.resize(n, NONE);
            }
            let mut reached: Vec<(u32, f64, u32)> = Vec::new(); // node, dist, parent arc
            let mut touched: Vec<u32> = Vec::new();
            let mut heap = BinaryHeap::new();
            for &(v, c) in seeds {
                if (v as usize) < n && c < dist[v as usize] {
                    if dist[v as usize].is_infinite() {
                        touched.push(v);
                    }
                    dist[v as usize] = c;
                    parent[v as usize] = NONE;
                    heap.push(Item(c, v));
                }
            }
            while let Some(Item(d, v)) = heap.pop() {
                if done[v as usize] || d > dist[v as usize] {
                    continue;
                }
                done[v as usize] = true;
                let stalled = stall
                    && stall_lists[stall_off[v as usize] as usize..stall_off[v as usize + 1] as usize].iter().any(
                        |&a| {
                            let arc = &self.arcs[a as usize];
                            dist[if forward { arc.from } else { arc.to } as usize] + arc.weight < d
                        },
                    );
                if !stalled || space == Space::Stalled {
                    reached.push((v, d, parent[v as usize]));
                }
                if stalled {
                    continue;
                }
                for &a in &lists[off[v as usize] as usize..off[v as usize + 1] as usize] {
                    let arc = &self.arcs[a as usize];
                    let t = if forward { arc.to } else { arc.from };
                    let nd = d + arc.weight;
                    if nd < dist[t as usize] {
                        if dist[t as usize].is_infinite() {
                            touched.push(t);
                        }
                        dist[t as usize] = nd;
                        parent[t as usize] = a;
                        heap.push(Item(nd, t));
                    }
                }
            }
            for &t in &touched {
                dist[t as usize] = f64::INFINITY;
                done[t as usize] = false;
                parent[t as usize] = NONE;
            }
            UpwardSearch { reached }
        })
    }
}

/// What an upward search keeps of the nodes it settles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Space {
    /// No stalling: every node at its exact cost (a one-to-all sweep's upward half).
    Exact,
    /// Stall-on-demand, the stalled nodes kept (their costs may be too high).
    Stalled,
    /// Stall-on-demand, the stalled nodes left out.
    Pruned,
}

/// One entry of a label ([`ContractionHierarchy::label`]): a node the upward search settled,
/// its cost and the arc it was reached by.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LabelEntry {
    /// The node.
    pub node: u32,
    /// The arc the search reached it by (none for a seed).
    arc: u32,
    /// Its cost from the seeds (to the targets, backward).
    pub cost: f64,
}

/// One half of a contraction hierarchy query: what its upward search settled (node, cost,
/// the arc it was reached by).
#[derive(Debug, Clone, Default)]
pub struct UpwardSearch {
    reached: Vec<(u32, f64, u32)>,
}

impl UpwardSearch {
    /// What the search settled: (node, cost, the arc it was reached by).
    pub(crate) fn reached(&self) -> &[(u32, f64, u32)] {
        &self.reached
    }

    /// Nodes settled.
    pub fn settled(&self) -> usize {
        self.reached.len()
    }
}

/// One side of a bidirectional query: cost and the arc reached by per node, the heap, and the
/// nodes touched (to reset).
struct Side {
    dist: Vec<f64>,
    parent: Vec<u32>,
    touched: Vec<u32>,
    heap: BinaryHeap<Item>,
}

impl Side {
    const fn new() -> Self {
        Side { dist: Vec::new(), parent: Vec::new(), touched: Vec::new(), heap: BinaryHeap::new() }
    }

    fn start(&mut self, n: usize, seeds: &[(u32, f64)]) {
        if self.dist.len() < n {
            self.dist.resize(n, f64::INFINITY);
            self.parent.resize(n, NONE);
        }
        for &(v, c) in seeds.iter().filter(|s| (s.0 as usize) < n) {
            self.relax(v, c, NONE);
        }
    }

    fn relax(&mut self, v: u32, c: f64, arc: u32) {
        let d = &mut self.dist[v as usize];
        if c < *d {
            if d.is_infinite() {
                self.touched.push(v);
            }
            *d = c;
            self.parent[v as usize] = arc;
            self.heap.push(Item(c, v));
        }
    }

    fn reset(&mut self) {
        for &t in &self.touched {
            self.dist[t as usize] = f64::INFINITY;
            self.parent[t as usize] = NONE;
        }
        self.touched.clear();
        self.heap.clear();
    }
}

/// Reusable witness-search state.
struct Scratch {
    dist: Vec<f64>,
    touched: Vec<u32>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Scratch { dist: vec![f64::INFINITY; n], touched: Vec::new() }
    }

    fn reset(&mut self) {
        for &t in &self.touched {
            self.dist[t as usize] = f64::INFINITY;
        }
        self.touched.clear();
    }
}

/// The shortcuts contracting `v` needs: for each arc u -> v and v -> x, a shortcut u -> x unless
/// a witness path avoiding `v` is no longer.
fn needed_shortcuts(arcs: &[Arc], w: &Work, v: u32, s: &mut Scratch) -> Vec<(u32, u32, f64, u32, u32)> {
    let mut out = Vec::new();
    for &ia in &w.inn[v as usize] {
        let a = arcs[ia as usize];
        let u = a.from;
        if w.done[u as usize] {
            continue;
        }
        let targets: Vec<(u32, f64, u32)> = w.out[v as usize]
            .iter()
            .map(|&ib| (arcs[ib as usize].to, a.weight + arcs[ib as usize].weight, ib))
            .filter(|&(x, _, _)| x != u && !w.done[x as usize])
            .collect();
        if targets.is_empty() {
            continue;
        }
        let limit = targets.iter().map(|t| t.1).fold(0.0, f64::max);
        witness(arcs, w, u, v, limit, s);
        for (x, c, ib) in targets {
            if s.dist[x as usize] > c {
                out.push((u, x, c, ia, ib));
            }
        }
        s.reset();
    }
    // The cheapest shortcut per pair.
    out.sort_by(|p, q| (p.0, p.1).cmp(&(q.0, q.1)).then(p.2.total_cmp(&q.2)));
    out.dedup_by(|p, q| p.0 == q.0 && p.1 == q.1);
    out
}

/// Dijkstra from `u` avoiding `v`, up to cost `limit` and `WITNESS_LIMIT` settled nodes.
fn witness(arcs: &[Arc], w: &Work, u: u32, v: u32, limit: f64, s: &mut Scratch) {
    let mut heap = BinaryHeap::new();
    s.dist[u as usize] = 0.0;
    s.touched.push(u);
    heap.push(Item(0.0, u));
    let mut settled = 0usize;
    while let Some(Item(d, x)) = heap.pop() {
        if d > s.dist[x as usize] {
            continue;
        }
        settled += 1;
        if d > limit || settled > WITNESS_LIMIT {
            break;
        }
        for &ia in &w.out[x as usize] {
            let a = arcs[ia as usize];
            if a.to == v || w.done[a.to as usize] {
                continue;
            }
            let nd = d + a.weight;
            if nd < s.dist[a.to as usize] {
                if s.dist[a.to as usize].is_infinite() {
                    s.touched.push(a.to);
                }
                s.dist[a.to as usize] = nd;
                heap.push(Item(nd, a.to));
            }
        }
    }
}

/// Edge difference plus level: shortcuts contracting `v` would add, minus arcs removed, plus how
/// deep its contracted neighbours are (spreads the contraction evenly).
fn priority(arcs: &[Arc], w: &Work, level: &[u32], v: u32, s: &mut Scratch) -> i64 {
    let added = needed_shortcuts(arcs, w, v, s).len() as i64;
    let removed = (w.out[v as usize].len() + w.inn[v as usize].len()) as i64;
    2 * (added - removed) + i64::from(level[v as usize])
}
