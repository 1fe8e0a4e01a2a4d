//! Which of a roads query's ways onto the network can matter. Every road's join gives a start
//! (or goal) seed: a road node and the cost of reaching it from the start through that join
//! (or of going on from it to the goal). A seed that another seed, its off-road leg clear,
//! reaches (or is reached from) as cheaply over the network can be dropped: any route through
//! it is matched by one through the other. A Dijkstra over the network from all seeds at once,
//! checking a seed's off-road leg only when the seed is the cheapest way yet to its node, finds
//! exactly the seeds no clear one beats, and checks no other leg.

use crate::search::OrdF64;
use std::cell::RefCell;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use viaplan_graph::RoadNetwork;
use viaplan_search::{ContractionHierarchy, Sweep};

/// The network's edges reversed (CSR): for each node, the nodes with an edge to it and the
/// edge's length. Rebuilt at preparation and at loading (not saved).
#[derive(Debug, Clone, Default)]
pub(crate) struct ReverseNetwork {
    offsets: Vec<u32>,
    tails: Vec<(u32, f64)>,
}

impl ReverseNetwork {
    pub(crate) fn new(net: &RoadNetwork) -> Self {
        let n = net.node_count();
        let mut offsets = vec![0u32; n + 1];
        for v in 0..n {
            for (w, _) in net.out_edges(v) {
                offsets[w as usize + 1] += 1;
            }
        }
        for v in 0..n {
            offsets[v + 1] += offsets[v];
        }
        let mut fill = offsets.clone();
        let mut tails = vec![(0u32, 0.0); offsets[n] as usize];
        for v in 0..n {
            for (w, len) in net.out_edges(v) {
                tails[fill[w as usize] as usize] = (v as u32, len);
                fill[w as usize] += 1;
            }
        }
        ReverseNetwork { offsets, tails }
    }

    /// The edges into node `v`: (tail, length).
    pub(crate) fn in_edges(&self, v: usize) -> &[(u32, f64)] {
        &self.tails[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }
}

/// A seed: (road node, cost, the road whose join it comes through).
pub(crate) type Seed = (u32, f64, usize);

/// The seeds as a search takes them: (road node, cost).
pub(crate) fn costs_of(seeds: &[Seed]) -> Vec<(u32, f64)> {
    seeds.iter().map(|x| (x.0, x.1)).collect()
}

/// The road of the cheapest seed at node `v` (ties to the smaller road), the connector a path
/// found from these seeds starts (or ends) by.
pub(crate) fn cheapest_road_at(seeds: impl IntoIterator<Item = Seed>, v: u32) -> Option<usize> {
    seeds.into_iter().filter(|x| x.0 == v).min_by(|p, q| p.1.total_cmp(&q.1).then(p.2.cmp(&q.2))).map(|x| x.2)
}

thread_local! {
    /// Per node: the cost settled (infinite: not settled); reset after each call.
    static SETTLED: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// The seeds of one end that no other clear seed beats, in the order they were settled.
/// `backward`: goal seeds (cost from the node on to the goal), searched against the edges.
/// `clear(r)` tells whether the off-road leg through road `r`'s join is clear; it is asked
/// only of seeds that are the cheapest way yet to their node (the caller caches it per road).
pub(crate) fn undominated(
    net: &RoadNetwork,
    rev: &ReverseNetwork,
    seeds: &[Seed],
    backward: bool,
    mut clear: impl FnMut(usize) -> bool,
) -> Vec<Seed> {
    if seeds.len() <= 1 {
        return seeds.iter().copied().filter(|s| clear(s.2)).collect();
    }
    SETTLED.with(|cell| {
        let mut settled = cell.borrow_mut();
        if settled.len() < net.node_count() {
            settled.resize(net.node_count(), f64::INFINITY);
        }
        let mut touched: Vec<u32> = Vec::new();
        // (cost, 0 for a way over the network or 1 for a seed, node, seed index): on a tie
        // the way over the network wins, so the seed it matches is dropped.
        let mut heap: BinaryHeap<Reverse<(OrdF64, u8, u32, u32)>> =
            seeds.iter().enumerate().map(|(i, s)| Reverse((OrdF64(s.1), 1, s.0, i as u32))).collect();
        let mut waiting = seeds.len();
        let mut kept = Vec::new();
        while let Some(Reverse((OrdF64(c), kind, v, i))) = heap.pop() {
            let vi = v as usize;
            if kind == 1 {
                waiting -= 1;
            }
            if settled[vi].is_finite() {
                if waiting == 0 {
                    break;
                }
                continue;
            }
            if kind == 1 {
                if !clear(seeds[i as usize].2) {
                    if waiting == 0 {
                        break;
                    }
                    continue;
                }
                kept.push(seeds[i as usize]);
            }
            settled[vi] = c;
            touched.push(v);
            if waiting == 0 {
                break;
            }
            let mut relax = |w: u32, len: f64| {
                if settled[w as usize].is_infinite() {
                    heap.push(Reverse((OrdF64(c + len), 0, w, 0)));
                }
            };
            if backward {
                rev.in_edges(vi).iter().for_each(|&(w, len)| relax(w, len));
            } else {
                net.out_edges(vi).for_each(|(w, len)| relax(w, len));
            }
        }
        for &v in &touched {
            settled[v as usize] = f64::INFINITY;
        }
        kept
    })
}

/// [`undominated`] for seeds whose legs are all clear, from the costs of one one-to-all sweep
/// of the hierarchy (no search settling the network node by node): a seed is kept when no way
/// over the network arrives at its node as cheaply (the cheapest neighbour's cost plus the
/// edge) and no other seed there is cheaper (or as cheap and listed first), which is the
/// Dijkstra's rule; kept in the order the Dijkstra settles them. Also returns every node's
/// cost from the seeds (to the goal through them when `backward`). The costs a sweep sums over
/// shortcuts may differ from the Dijkstra's in the last bits, so a seed that ties a way over
/// the network to rounding may go either way: either keeps the least cost, to rounding.
pub(crate) fn undominated_swept(
    net: &RoadNetwork,
    rev: &ReverseNetwork,
    (ch, sweep): (&ContractionHierarchy, &Sweep),
    seeds: &[Seed],
    backward: bool,
) -> (Vec<Seed>, Vec<f64>) {
    let seeded = costs_of(seeds);
    let d = if backward { sweep.costs_to(ch, &seeded) } else { sweep.costs_from(ch, &seeded) };
    // The cheapest way over the network onto `v` (forward) or on from it (backward).
    let arrival = |v: u32| -> f64 {
        if backward {
            net.out_edges(v as usize).map(|(w, len)| len + d[w as usize]).fold(f64::INFINITY, f64::min)
        } else {
            rev.in_edges(v as usize).iter().map(|&(w, len)| d[w as usize] + len).fold(f64::INFINITY, f64::min)
        }
    };
    // Seeds by (node, cost, place): the first of each node is the only one that may stay.
    let mut order: Vec<u32> = (0..seeds.len() as u32).collect();
    order.sort_unstable_by(|&a, &b| {
        let (x, y) = (&seeds[a as usize], &seeds[b as usize]);
        x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)).then(a.cmp(&b))
    });
    let mut kept: Vec<u32> = Vec::new();
    for (k, &i) in order.iter().enumerate() {
        let x = &seeds[i as usize];
        let first = k == 0 || seeds[order[k - 1] as usize].0 != x.0;
        if first && x.1 < arrival(x.0) {
            kept.push(i);
        }
    }
    kept.sort_unstable_by(|&a, &b| {
        let (x, y) = (&seeds[a as usize], &seeds[b as usize]);
        x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)).then(a.cmp(&b))
    });
    (kept.into_iter().map(|i| seeds[i as usize]).collect(), d)
}
