//! Hub labels against petgraph's Dijkstra on random undirected graphs, and the bounded query
//! against the plain one when the floors it is given are lower bounds.

use petgraph::graph::{NodeIndex, UnGraph};
use proptest::prelude::*;
use viaplan_search::HubLabels;

type Edges = Vec<(usize, usize, u8)>;
type Seeds = Vec<(usize, u8, u8)>;

fn graph() -> impl Strategy<Value = (usize, Edges)> {
    (2usize..30).prop_flat_map(|n| (Just(n), prop::collection::vec((0..n, 0..n, 1u8..9), 0..n * 3)))
}

fn seeds() -> impl Strategy<Value = Seeds> {
    prop::collection::vec((0usize..30, 0u8..20, 0u8..=10), 1..40)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    /// Many-to-many costs equal Dijkstra's; with floors anywhere between each seed's own cost
    /// and the cheapest path through it, the bounded query gives the same cost and path.
    #[test]
    fn bounded_queries_equal_plain_ones((n, edges) in graph(), sources in seeds(), targets in seeds()) {
        let mut g = UnGraph::<(), f64>::new_undirected();
        for _ in 0..n {
            g.add_node(());
        }
        for &(a, b, w) in &edges {
            if a != b {
                g.add_edge(NodeIndex::new(a), NodeIndex::new(b), f64::from(w));
            }
        }
        let hl = HubLabels::build(&g, |e| *e.weight(), usize::MAX).expect("labels");
        let seed = |list: &Seeds| -> Vec<(u32, f64)> { list.iter().map(|&(v, c, _)| ((v % n) as u32, f64::from(c))).collect() };
        let (s, t) = (seed(&sources), seed(&targets));
        let dist: Vec<Vec<f64>> = (0..n)
            .map(|v| {
                let from = petgraph::algo::dijkstra(&g, NodeIndex::new(v), None, |e| *e.weight());
                (0..n).map(|w| from.get(&NodeIndex::new(w)).copied().unwrap_or(f64::INFINITY)).collect()
            })
            .collect();
        let d = |a: u32, b: u32| dist[a as usize][b as usize];
        // The cheapest path through each seed, and the best over all pairs.
        let through = |k: usize, from: bool| -> f64 {
            let (mine, other) = if from { (&s, &t) } else { (&t, &s) };
            other.iter().map(|&(v, c)| mine[k].1 + d(mine[k].0, v) + c).fold(f64::INFINITY, f64::min)
        };
        let want = (0..s.len()).map(|k| through(k, true)).fold(f64::INFINITY, f64::min);
        let plain = hl.query(&s, &t);
        prop_assert_eq!(plain.as_ref().map(|p| p.0), want.is_finite().then_some(want));
        let floor = |list: &Seeds, mine: &[(u32, f64)], from: bool| -> Vec<f64> {
            (0..mine.len())
                .map(|k| {
                    let best = through(k, from);
                    let frac = f64::from(list[k].2) / 10.0;
                    if best.is_finite() { mine[k].1 + frac * (best - mine[k].1) } else { mine[k].1 }
                })
                .collect()
        };
        let bounded = hl.query_bounded(&s, &t, &floor(&sources, &s, true), &floor(&targets, &t, false));
        prop_assert_eq!(bounded, plain);
    }
}
