//! One-to-all costs on a contraction hierarchy (PHAST, Delling, Goldberg, Nowatzyk, Werneck
//! 2011): an upward search from the sources, then one pass over every node from the last
//! contracted to the first, each taking the best of its arcs from above. Linear in the
//! hierarchy's size, with no priority queue; the pass reads its arcs in sweep order from one
//! array and its costs by place in the order, so it streams through memory instead of jumping
//! between nodes.

use crate::ContractionHierarchy;

/// Up to this many seeds, the upward half of a sweep is a Dijkstra from them; above, a pass over
/// every node.
const FEW_SEEDS: usize = 64;

/// The order of a [`ContractionHierarchy`]'s nodes for one-to-all sweeps: every node after all
/// nodes above it (those joined to it by an arc and contracted later). Built from the arcs
/// alone ([`Sweep::new`]), or from an order kept from that ([`Sweep::with_order`]).
///
/// ```
/// use petgraph::graph::DiGraph;
/// use petgraph::visit::EdgeRef;
/// use viaplan_search::{ContractionHierarchy, Sweep};
/// let g = DiGraph::<(), f64>::from_edges([(0, 1, 1.0), (1, 2, 1.0), (0, 2, 3.0), (2, 3, 1.0)]);
/// let ch = ContractionHierarchy::build(&g, |e| *e.weight());
/// let sweep = Sweep::new(&ch);
/// assert_eq!(sweep.costs_from(&ch, &[(0, 0.0)]), vec![0.0, 1.0, 2.0, 3.0]);
/// assert_eq!(sweep.costs_to(&ch, &[(2, 0.5)]), vec![2.5, 1.5, 0.5, f64::INFINITY]);
/// ```
#[derive(Debug, Clone, Default)]
pub struct Sweep {
    order: Vec<u32>,
    /// Per node, its place in `order`.
    place: Vec<u32>,
    /// Per place, the arcs into it from the nodes above: (place of the tail, weight).
    from_above_off: Vec<u32>,
    from_above: Vec<(u32, f64)>,
    /// Per place, the arcs from it to the nodes above: (place of the head, weight).
    to_above_off: Vec<u32>,
    to_above: Vec<(u32, f64)>,
}

impl Sweep {
    /// The sweep order of `ch` (Kahn's algorithm on the arcs, highest nodes first).
    pub fn new(ch: &ContractionHierarchy) -> Self {
        let n = ch.node_count();
        // For each node: how many nodes above it are not placed yet, and the nodes below it.
        let mut above = vec![0u32; n];
        let mut below_off = vec![0u32; n + 1];
        let arcs = |v: usize| {
            let up = ch.up[ch.up_off[v] as usize..ch.up_off[v + 1] as usize].iter().map(|&a| ch.arcs[a as usize].to);
            let down =
                ch.down[ch.down_off[v] as usize..ch.down_off[v + 1] as usize].iter().map(|&a| ch.arcs[a as usize].from);
            up.chain(down)
        };
        for (v, count) in above.iter_mut().enumerate() {
            for h in arcs(v) {
                *count += 1;
                below_off[h as usize + 1] += 1;
            }
        }
        for v in 0..n {
            below_off[v + 1] += below_off[v];
        }
        let mut fill = below_off.clone();
        let mut below = vec![0u32; below_off[n] as usize];
        for v in 0..n {
            for h in arcs(v) {
                below[fill[h as usize] as usize] = v as u32;
                fill[h as usize] += 1;
            }
        }
        let mut order: Vec<u32> = (0..n as u32).filter(|&v| above[v as usize] == 0).collect();
        let mut i = 0;
        while i < order.len() {
            let h = order[i] as usize;
            for &v in &below[below_off[h] as usize..below_off[h + 1] as usize] {
                above[v as usize] -= 1;
                if above[v as usize] == 0 {
                    order.push(v);
                }
            }
            i += 1;
        }
        // A hierarchy's arcs all run to nodes contracted later: no cycle, so Kahn's order holds
        // every node, each after those above it.
        Self::laid_out(ch, order).expect("Kahn's order of a hierarchy is a sweep order")
    }

    /// The order [`Sweep::new`] found, to be kept (a prepared map saves it) and given back to
    /// [`Sweep::with_order`].
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// The sweep of `ch` in a kept `order`: `None` unless it is one (every node exactly once,
    /// after every node above it), so a damaged order cannot give wrong costs. Costs less than
    /// [`Sweep::new`] (which finds the order first, about half its time).
    ///
    /// ```
    /// use petgraph::graph::DiGraph;
    /// use petgraph::visit::EdgeRef;
    /// use viaplan_search::{ContractionHierarchy, Sweep};
    /// let g = DiGraph::<(), f64>::from_edges([(0, 1, 1.0), (1, 2, 1.0), (0, 2, 3.0), (2, 3, 1.0)]);
    /// let ch = ContractionHierarchy::build(&g, |e| *e.weight());
    /// let sweep = Sweep::new(&ch);
    /// let again = Sweep::with_order(&ch, sweep.order().to_vec()).unwrap();
    /// assert_eq!(again.costs_from(&ch, &[(0, 0.0)]), sweep.costs_from(&ch, &[(0, 0.0)]));
    /// let mut reversed = sweep.order().to_vec();
    /// reversed.reverse();
    /// assert!(Sweep::with_order(&ch, reversed).is_none());
    /// assert!(Sweep::with_order(&ch, vec![0, 0, 1, 2]).is_none());
    /// ```
    pub fn with_order(ch: &ContractionHierarchy, order: Vec<u32>) -> Option<Self> {
        let n = ch.node_count();
        if order.len() != n {
            return None;
        }
        let mut seen = vec![false; n];
        for &v in &order {
            if std::mem::replace(seen.get_mut(v as usize)?, true) {
                return None;
            }
        }
        Self::laid_out(ch, order)
    }

    /// The arcs laid out by place in `order` (a permutation of the nodes), or `None` if some
    /// node comes before a node above it.
    fn laid_out(ch: &ContractionHierarchy, order: Vec<u32>) -> Option<Self> {
        let n = order.len();
        let mut place = vec![0u32; n];
        for (i, &v) in order.iter().enumerate() {
            place[v as usize] = i as u32;
        }
        let by_place = |off: &[u32], list: &[u32], other: fn(&crate::ch::Arc) -> u32| {
            let mut offsets = Vec::with_capacity(n + 1);
            let mut arcs = Vec::with_capacity(list.len());
            offsets.push(0u32);
            for (i, &v) in order.iter().enumerate() {
                let v = v as usize;
                for &a in &list[off[v] as usize..off[v + 1] as usize] {
                    let arc = &ch.arcs[a as usize];
                    let p = place[other(arc) as usize];
                    if p as usize >= i {
                        return None;
                    }
                    arcs.push((p, arc.weight));
                }
                offsets.push(arcs.len() as u32);
            }
            Some((offsets, arcs))
        };
        let (from_above_off, from_above) = by_place(&ch.down_off, &ch.down, |a| a.from)?;
        let (to_above_off, to_above) = by_place(&ch.up_off, &ch.up, |a| a.to)?;
        Some(Sweep { order, place, from_above_off, from_above, to_above_off, to_above })
    }

    /// The costs from `seeds` by node, through the two passes. `up` holds each place's arcs
    /// to the nodes above in the direction of the upward search, `down` each place's arcs from
    /// the nodes above in the direction of the downward pass.
    ///
    /// The upward half is a Dijkstra over the seeds' upward search space when the seeds are few;
    /// with many, whose spaces overlap, a pass over every place from the lowest up, each pushing
    /// its cost along its arcs to the nodes above (exact: a node's arcs from below all come from
    /// places after it), costs less.
    fn costs(&self, ch: &ContractionHierarchy, seeds: &[(u32, f64)], forward: bool) -> Vec<f64> {
        let n = self.order.len();
        let mut d = vec![f64::INFINITY; n];
        let (up_off, up, down_off, down) = if forward {
            (&self.to_above_off, &self.to_above, &self.from_above_off, &self.from_above)
        } else {
            (&self.from_above_off, &self.from_above, &self.to_above_off, &self.to_above)
        };
        if seeds.len() <= FEW_SEEDS {
            for &(v, c, _) in ch.upward_space(seeds, forward).reached() {
                d[self.place[v as usize] as usize] = c;
            }
        } else {
            for &(v, c) in seeds.iter().filter(|s| (s.0 as usize) < n) {
                let i = self.place[v as usize] as usize;
                d[i] = d[i].min(c);
            }
            for i in (0..n).rev() {
                let c = d[i];
                if c.is_finite() {
                    for &(p, w) in &up[up_off[i] as usize..up_off[i + 1] as usize] {
                        let x = &mut d[p as usize];
                        *x = x.min(c + w);
                    }
                }
            }
        }
        for i in 0..n {
            let mut best = d[i];
            for &(p, w) in &down[down_off[i] as usize..down_off[i + 1] as usize] {
                best = best.min(d[p as usize] + w);
            }
            d[i] = best;
        }
        let mut by_node = vec![f64::INFINITY; n];
        for (&v, &c) in self.order.iter().zip(&d) {
            by_node[v as usize] = c;
        }
        by_node
    }

    /// The cheapest cost from any of `sources` (node, cost to reach it) to every node
    /// (infinite where none is reachable). Equals Dijkstra's on the original graph.
    pub fn costs_from(&self, ch: &ContractionHierarchy, sources: &[(u32, f64)]) -> Vec<f64> {
        self.costs(ch, sources, true)
    }

    /// The cheapest cost from every node to any of `targets` (node, cost from it on).
    pub fn costs_to(&self, ch: &ContractionHierarchy, targets: &[(u32, f64)]) -> Vec<f64> {
        self.costs(ch, targets, false)
    }
}
