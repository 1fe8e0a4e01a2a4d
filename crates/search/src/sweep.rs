//! One-to-all costs on a contraction hierarchy (PHAST, Delling, Goldberg, Nowatzyk, Werneck
//! 2011): an upward search from the sources, then one pass over every node from the last
//! contracted to the first, each taking the best of its arcs from above. Linear in the
//! hierarchy's size, with no priority queue.

use crate::ContractionHierarchy;

/// The order of a [`ContractionHierarchy`]'s nodes for one-to-all sweeps: every node after all
/// nodes above it (those joined to it by an arc and contracted later). Built from the arcs
/// alone, so it needs nothing saved with the hierarchy.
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
        Sweep { order }
    }

    /// The cheapest cost from any of `sources` (node, cost to reach it) to every node
    /// (infinite where none is reachable). Equals Dijkstra's on the original graph.
    pub fn costs_from(&self, ch: &ContractionHierarchy, sources: &[(u32, f64)]) -> Vec<f64> {
        let mut d = vec![f64::INFINITY; ch.node_count()];
        for &(v, c, _) in ch.upward_space(sources, true).reached() {
            d[v as usize] = c;
        }
        for &v in &self.order {
            let v = v as usize;
            let mut best = d[v];
            for &a in &ch.down[ch.down_off[v] as usize..ch.down_off[v + 1] as usize] {
                let arc = &ch.arcs[a as usize];
                best = best.min(d[arc.from as usize] + arc.weight);
            }
            d[v] = best;
        }
        d
    }

    /// The cheapest cost from every node to any of `targets` (node, cost from it on).
    pub fn costs_to(&self, ch: &ContractionHierarchy, targets: &[(u32, f64)]) -> Vec<f64> {
        let mut d = vec![f64::INFINITY; ch.node_count()];
        for &(v, c, _) in ch.upward_space(targets, false).reached() {
            d[v as usize] = c;
        }
        for &v in &self.order {
            let v = v as usize;
            let mut best = d[v];
            for &a in &ch.up[ch.up_off[v] as usize..ch.up_off[v + 1] as usize] {
                let arc = &ch.arcs[a as usize];
                best = best.min(arc.weight + d[arc.to as usize]);
            }
            d[v] = best;
        }
        d
    }
}
