//! Contraction hierarchy answers against petgraph's Dijkstra on random directed graphs, with
//! several sources and targets at once, and the unpacked paths checked edge by edge.

use petgraph::graph::{DiGraph, NodeIndex};
use proptest::prelude::*;
use viaplan_search::ContractionHierarchy;

type Edges = Vec<(usize, usize, u8)>;

fn graph() -> impl Strategy<Value = (usize, Edges)> {
    (2usize..40).prop_flat_map(|n| (Just(n), prop::collection::vec((0..n, 0..n, 1u8..9), 0..n * 4)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn ch_costs_equal_dijkstra_and_paths_are_real(
        (n, edges) in graph(),
        sources in prop::collection::vec((0usize..40, 0u8..5), 1..4),
        targets in prop::collection::vec((0usize..40, 0u8..5), 1..4),
    ) {
        let mut g = DiGraph::<(), f64>::new();
        for _ in 0..n {
            g.add_node(());
        }
        for &(a, b, w) in &edges {
            g.add_edge(NodeIndex::new(a), NodeIndex::new(b), f64::from(w));
        }
        let ch = ContractionHierarchy::build(&g, |e| *e.weight());
        let s: Vec<(u32, f64)> = sources.iter().map(|&(v, c)| ((v % n) as u32, f64::from(c))).collect();
        let t: Vec<(u32, f64)> = targets.iter().map(|&(v, c)| ((v % n) as u32, f64::from(c))).collect();
        // Oracle: Dijkstra from each source, the best over sources and targets.
        let mut want: Option<f64> = None;
        for &(a, ca) in &s {
            let d = petgraph::algo::dijkstra(&g, NodeIndex::new(a as usize), None, |e| *e.weight());
            for &(b, cb) in &t {
                if let Some(x) = d.get(&NodeIndex::new(b as usize)) {
                    let c = ca + x + cb;
                    want = Some(want.map_or(c, |w: f64| w.min(c)));
                }
            }
        }
        let got = ch.query(&s, &t);
        prop_assert_eq!(got.as_ref().map(|g| g.0), want);
        // The two halves searched apart (stalled) and met give the same cost.
        let met = ch.meet(&ch.forward(&s), &ch.backward(&t));
        prop_assert_eq!(met.map(|g| g.0), want);
        // So do the two labels, kept and met with no search, and their path is as real.
        let (from, to) = (ch.label(&s, true), ch.label(&t, false));
        prop_assert!(ch.is_label(&from, true) && ch.is_label(&to, false));
        let labelled = ch.meet_labels(&from, &to);
        prop_assert_eq!(labelled.as_ref().map(|g| g.0), want);
        if let Some((cost, path)) = &labelled {
            let first = s.iter().filter(|x| x.0 == path[0]).map(|x| x.1).reduce(f64::min);
            let last = t.iter().filter(|x| x.0 == *path.last().unwrap_or(&u32::MAX)).map(|x| x.1).reduce(f64::min);
            let mut total = first.unwrap_or(f64::NAN) + last.unwrap_or(f64::NAN);
            for w in path.windows(2) {
                total += g.edges_connecting(NodeIndex::new(w[0] as usize), NodeIndex::new(w[1] as usize)).map(|e| *e.weight()).fold(f64::INFINITY, f64::min);
            }
            prop_assert!((total - cost).abs() < 1e-9, "label path {:?} costs {} vs {}", path, total, cost);
        }
        if let Some((cost, path)) = got {
            // A real path: a source first, a target last, every step an edge; its cost adds up.
            let cheapest = |list: &[(u32, f64)], v: u32| list.iter().filter(|x| x.0 == v).map(|x| x.1).reduce(f64::min);
            let first = cheapest(&s, path[0]);
            let last = cheapest(&t, *path.last().unwrap_or(&u32::MAX));
            prop_assert!(first.is_some() && last.is_some(), "{:?}", path);
            let mut total = first.unwrap_or(0.0) + last.unwrap_or(0.0);
            for w in path.windows(2) {
                let e = g.edges_connecting(NodeIndex::new(w[0] as usize), NodeIndex::new(w[1] as usize)).map(|e| *e.weight()).fold(f64::INFINITY, f64::min);
                prop_assert!(e.is_finite(), "no edge {:?}", w);
                total += e;
            }
            prop_assert!((total - cost).abs() < 1e-9, "{} vs {}", total, cost);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    /// One-to-all sweeps (both ways, a few seeds or more than 64, the two ways the sweep
    /// searches upward) equal Dijkstra from every seed.
    #[test]
    fn sweep_costs_equal_dijkstra(
        (n, edges) in graph(),
        seeds in prop_oneof![
            prop::collection::vec((0usize..40, 0u8..5), 1..4),
            prop::collection::vec((0usize..40, 0u8..50), 65..90),
        ],
    ) {
        let mut g = DiGraph::<(), f64>::new();
        for _ in 0..n {
            g.add_node(());
        }
        for &(a, b, w) in &edges {
            g.add_edge(NodeIndex::new(a), NodeIndex::new(b), f64::from(w));
        }
        let ch = ContractionHierarchy::build(&g, |e| *e.weight());
        let sweep = viaplan_search::Sweep::new(&ch);
        let seeds: Vec<(u32, f64)> = seeds.iter().map(|&(v, c)| ((v % n) as u32, f64::from(c))).collect();
        let mut reversed = g.clone();
        reversed.reverse();
        for (graph, got) in [(&g, sweep.costs_from(&ch, &seeds)), (&reversed, sweep.costs_to(&ch, &seeds))] {
            let mut want = vec![f64::INFINITY; n];
            for &(a, ca) in &seeds {
                for (v, d) in petgraph::algo::dijkstra(graph, NodeIndex::new(a as usize), None, |e| *e.weight()) {
                    want[v.index()] = want[v.index()].min(ca + d);
                }
            }
            prop_assert_eq!(got, want);
        }
    }
}
