//! A* against petgraph's Dijkstra on random graphs.

use petgraph::graph::{NodeIndex, UnGraph};
use petgraph::visit::{EdgeRef, IntoEdges};
use proptest::prelude::*;
use viaplan_search::{EdgeFilter, NoFilter, astar, astar_filtered, astar_filtered_switching, astar_filtered_within};

type Points = Vec<(f64, f64)>;
type Edges = Vec<(usize, usize, f64)>;

fn graph() -> impl Strategy<Value = (Points, Edges)> {
    (2usize..30).prop_flat_map(|n| {
        let pts = prop::collection::vec((0.0..100.0f64, 0.0..100.0f64), n);
        let edges = prop::collection::vec((0..n, 0..n, 1.0..3.0f64), 0..n * 4);
        (pts, edges)
    })
}

fn build(pts: &[(f64, f64)], edges: &[(usize, usize, f64)]) -> UnGraph<(f64, f64), f64> {
    let mut g = UnGraph::new_undirected();
    for p in pts {
        g.add_node(*p);
    }
    for &(a, b, f) in edges {
        if a != b {
            let (pa, pb) = (pts[a], pts[b]);
            // Weight >= Euclidean length, so the Euclidean heuristic is consistent.
            g.add_edge(NodeIndex::new(a), NodeIndex::new(b), f * (pa.0 - pb.0).hypot(pa.1 - pb.1));
        }
    }
    g
}

struct DropOdd;
impl<G: IntoEdges<EdgeId = petgraph::graph::EdgeIndex>> EdgeFilter<G> for DropOdd {
    fn is_lazy(&mut self, _: &G::EdgeRef) -> bool {
        true
    }
    fn verify(&mut self, e: &G::EdgeRef) -> bool {
        e.id().index() % 2 == 0
    }
}

/// The oracle of [`DropOdd`]: `g` without its odd edges.
fn even_edges(g: &UnGraph<(f64, f64), f64>) -> UnGraph<(f64, f64), f64> {
    let mut kept = UnGraph::new_undirected();
    for n in g.node_indices() {
        kept.add_node(g[n]);
    }
    for e in g.edge_references().filter(|e| e.id().index() % 2 == 0) {
        kept.add_edge(e.source(), e.target(), *e.weight());
    }
    kept
}

proptest! {
    #[test]
    fn astar_cost_equals_dijkstra((pts, edges) in graph(), goal_pick in 0usize..1000) {
        let g = build(&pts, &edges);
        let goal = NodeIndex::new(goal_pick % pts.len());
        let dist = petgraph::algo::dijkstra(&g, NodeIndex::new(0), Some(goal), |e| *e.weight());
        let h = |n: NodeIndex| { let (a, b) = (g[n], g[goal]); (a.0 - b.0).hypot(a.1 - b.1) };
        let out = astar(&g, NodeIndex::new(0), |n| n == goal, |e| *e.weight(), h);
        match (dist.get(&goal), out.path) {
            (Some(d), Some((c, path))) => {
                prop_assert!((d - c).abs() <= 1e-9 * d.max(1.0), "dijkstra {d} astar {c}");
                prop_assert_eq!(path[0], NodeIndex::new(0));
                prop_assert_eq!(path.last().copied(), Some(goal));
                let along: f64 = path.windows(2).map(|w| {
                    g.edges_connecting(w[0], w[1]).map(|e| *e.weight()).fold(f64::INFINITY, f64::min)
                }).sum();
                prop_assert!((along - c).abs() <= 1e-9 * c.max(1.0));
            }
            (None, None) => {}
            (d, p) => prop_assert!(false, "dijkstra {:?} vs astar {:?}", d, p),
        }
    }

    #[test]
    fn lazy_edges_that_fail_are_as_if_absent((pts, edges) in graph(), goal_pick in 0usize..1000) {
        let g = build(&pts, &edges);
        let goal = NodeIndex::new(goal_pick % pts.len());
        let kept = even_edges(&g);
        let dist = petgraph::algo::dijkstra(&kept, NodeIndex::new(0), Some(goal), |e| *e.weight());
        let h = |n: NodeIndex| { let (a, b) = (g[n], g[goal]); (a.0 - b.0).hypot(a.1 - b.1) };
        let out = astar_filtered(&g, NodeIndex::new(0), |n| n == goal, |e| *e.weight(), h, &mut DropOdd);
        match (dist.get(&goal), out.path) {
            (Some(d), Some((c, _))) => prop_assert!((d - c).abs() <= 1e-9 * d.max(1.0), "dijkstra {d} astar {c}"),
            (None, None) => {}
            (d, p) => prop_assert!(false, "dijkstra {:?} vs astar {:?}", d, p),
        }
    }
}

proptest! {
    /// A search that switches heuristics part way (no bound, then the Euclidean one or the exact
    /// distance to the goal) finds the optimum, with and without lazy edges that fail.
    #[test]
    fn switching_heuristics_keeps_the_optimum(
        (pts, edges) in graph(),
        goal_pick in 0usize..1000,
        switch_after in 0usize..40,
        exact in any::<bool>(),
        lazy in any::<bool>(),
    ) {
        let g = build(&pts, &edges);
        let goal = NodeIndex::new(goal_pick % pts.len());
        let oracle = if lazy { even_edges(&g) } else { g.clone() };
        let dist = petgraph::algo::dijkstra(&oracle, NodeIndex::new(0), Some(goal), |e| *e.weight());
        let to_goal = petgraph::algo::dijkstra(&oracle, goal, None, |e| *e.weight());
        let then = || {
            let g = &g;
            move |n: NodeIndex| {
                if exact {
                    to_goal.get(&n).copied().unwrap_or(f64::INFINITY)
                } else {
                    let (a, b) = (g[n], g[goal]);
                    (a.0 - b.0).hypot(a.1 - b.1)
                }
            }
        };
        let (start, is_goal, cost) = (NodeIndex::new(0), |n| n == goal, |e: petgraph::graph::EdgeReference<'_, f64>| *e.weight());
        let out = if lazy {
            astar_filtered_switching(&g, start, is_goal, cost, |_| 0.0, switch_after, then, &mut DropOdd)
        } else {
            astar_filtered_switching(&g, start, is_goal, cost, |_| 0.0, switch_after, then, &mut NoFilter)
        };
        match (dist.get(&goal), out.path) {
            (Some(d), Some((c, path))) => {
                prop_assert!((d - c).abs() <= 1e-9 * d.max(1.0), "dijkstra {d} switching {c}");
                prop_assert_eq!(path[0], start);
                prop_assert_eq!(path.last().copied(), Some(goal));
            }
            (None, None) => {}
            (d, p) => prop_assert!(false, "dijkstra {:?} vs switching {:?}", d, p),
        }
    }
}

#[test]
fn ties_are_broken_the_same_way_every_time() {
    // A square: two equal paths 0-1-3 and 0-2-3.
    let g = UnGraph::<(), f64>::from_edges([(0, 1, 1.0), (1, 3, 1.0), (0, 2, 1.0), (2, 3, 1.0)]);
    let first = astar(&g, 0.into(), |n| n.index() == 3, |e| *e.weight(), |_| 0.0);
    for _ in 0..10 {
        assert_eq!(astar(&g, 0.into(), |n| n.index() == 3, |e| *e.weight(), |_| 0.0), first);
    }
    assert_eq!(first.path.expect("path").1.iter().map(|n| n.index()).collect::<Vec<_>>(), [0, 1, 3]);
}

proptest! {
    /// Within a budget of closed nodes: the same outcome as without one when the search needs
    /// no more, else it gives up having closed exactly that many; searches in a row (the
    /// scratch arrays reused) and searches after a give-up are unaffected.
    #[test]
    fn a_search_within_a_budget_is_the_search_or_gives_up(
        (pts, edges) in graph(),
        goal_pick in 0usize..1000,
        budget in 0usize..40,
    ) {
        let g = build(&pts, &edges);
        let goal = NodeIndex::new(goal_pick % pts.len());
        let h = |n: NodeIndex| { let (a, b) = (g[n], g[goal]); (a.0 - b.0).hypot(a.1 - b.1) };
        let full = astar_filtered(&g, NodeIndex::new(0), |n| n == goal, |e| *e.weight(), h, &mut DropOdd);
        match astar_filtered_within(&g, NodeIndex::new(0), |n| n == goal, |e| *e.weight(), h, &mut DropOdd, budget) {
            Ok(out) => {
                prop_assert!(out.expanded <= budget);
                prop_assert_eq!(&out, &full);
            }
            Err(k) => {
                prop_assert_eq!(k, budget);
                prop_assert!(full.expanded > budget);
            }
        }
        let again = astar_filtered(&g, NodeIndex::new(0), |n| n == goal, |e| *e.weight(), h, &mut DropOdd);
        prop_assert_eq!(again, full);
    }
}
