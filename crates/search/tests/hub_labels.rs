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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    /// Graphs big enough for hubs to be labelled in batches (one at a time for the first 64,
    /// then more at once): every pair's cost from a few sources equals Dijkstra's, and the path
    /// comes back edge by edge at that cost.
    #[test]
    fn batched_labels_equal_dijkstra(n in 300usize..700, extra in prop::collection::vec((any::<u16>(), any::<u16>(), 1u8..50), 0..600), sources in prop::collection::vec(any::<u16>(), 3)) {
        // A ring (so most of the graph is connected) with random chords.
        let mut g = UnGraph::<(), f64>::new_undirected();
        for _ in 0..n {
            g.add_node(());
        }
        for v in 0..n {
            g.add_edge(NodeIndex::new(v), NodeIndex::new((v + 1) % n), f64::from((v % 7) as u8 + 1));
        }
        for &(a, b, w) in &extra {
            let (a, b) = (a as usize % n, b as usize % n);
            if a != b {
                g.add_edge(NodeIndex::new(a), NodeIndex::new(b), f64::from(w) * 0.75);
            }
        }
        let hl = HubLabels::build(&g, |e| *e.weight(), usize::MAX).expect("labels");
        for &src in &sources {
            let src = src as usize % n;
            let from = petgraph::algo::dijkstra(&g, NodeIndex::new(src), None, |e| *e.weight());
            for t in 0..n {
                let (c, path) = hl.query(&[(src as u32, 0.0)], &[(t as u32, 0.0)]).expect("connected");
                prop_assert_eq!(Some(c), from.get(&NodeIndex::new(t)).copied());
                prop_assert_eq!(path.first().copied(), Some(src as u32));
                prop_assert_eq!(path.last().copied(), Some(t as u32));
                let walked: f64 = path
                    .windows(2)
                    .map(|w| {
                        g.edges_connecting(NodeIndex::new(w[0] as usize), NodeIndex::new(w[1] as usize))
                            .map(|e| *e.weight())
                            .fold(f64::INFINITY, f64::min)
                    })
                    .sum();
                prop_assert!((walked - c).abs() <= 1e-9 * c.max(1.0), "path of cost {walked} for {c}");
            }
        }
    }
}
