//! The culled visibility graph against the brute-force one.

use geo::{Coord, LineString, Polygon};
use proptest::prelude::*;
use viaplan_geom::FreeSpace;
use viaplan_graph::{BuildLimits, NodeTree, VisibilityGraph, dist, path_nodes};
use viaplan_mesh::FreeMesh;

fn edges(g: &VisibilityGraph) -> Vec<(usize, u32)> {
    (0..g.node_count()).flat_map(|i| g.neighbours(i).map(move |(j, _)| (i, j))).collect()
}

/// Dijkstra from `s` (dense: the scenes are small).
fn distances(g: &VisibilityGraph, s: usize) -> Vec<f64> {
    let n = g.node_count();
    let (mut d, mut done) = (vec![f64::INFINITY; n], vec![false; n]);
    d[s] = 0.0;
    while let Some(u) = (0..n).filter(|&u| !done[u] && d[u].is_finite()).min_by(|&a, &b| d[a].total_cmp(&d[b])) {
        done[u] = true;
        for (v, w) in g.neighbours(u) {
            d[v as usize] = d[v as usize].min(d[u] + w);
        }
    }
    d
}

/// The mesh's graph (rays relayed through nodes on them) against the brute-force one: a
/// subgraph with the same edge lengths, and an edge left out only where a node lies on it,
/// so every distance between nodes is the same.
fn relayed_matches(
    relayed: &VisibilityGraph,
    full: &VisibilityGraph,
    nodes: &[viaplan_graph::PathNode],
) -> Result<(), TestCaseError> {
    let all = edges(full);
    let kept = edges(relayed);
    for e in &kept {
        prop_assert!(all.binary_search(e).is_ok(), "edge {:?} not in the brute-force graph", e);
    }
    for &(i, j) in &all {
        if kept.binary_search(&(i, j)).is_err() {
            let (a, b) = (nodes[i].pos, nodes[j as usize].pos);
            let on = nodes.iter().any(|n| {
                let p = n.pos;
                p != a
                    && p != b
                    && viaplan_geom::orient(a, b, p) == 0
                    && (p.x - a.x) * (p.x - b.x) <= 0.0
                    && (p.y - a.y) * (p.y - b.y) <= 0.0
            });
            prop_assert!(on, "edge {:?} left out with no node on it", (i, j));
        }
    }
    for s in 0..full.node_count() {
        for (x, y) in distances(relayed, s).iter().zip(distances(full, s)) {
            prop_assert!(x == &y || (x - y).abs() <= 1e-9 * y.max(1.0), "from {}: {} != {}", s, x, y);
        }
    }
    Ok(())
}

/// Random rectangles and triangles on a coarse lattice: many collinear and touching cases, and
/// vertices along straight sides (a line along the side passes them, but they are no nodes).
fn scene() -> impl Strategy<Value = Vec<Polygon<f64>>> {
    prop::collection::vec((0i32..20, 0i32..20, 1i32..5, 1i32..5, any::<bool>(), any::<bool>()), 1..25).prop_map(|v| {
        v.into_iter()
            .map(|(x, y, w, h, tri, split)| {
                let (x, y, w, h) = (x as f64, y as f64, w as f64, h as f64);
                let mut pts: Vec<Coord<f64>> = if tri {
                    vec![Coord { x, y }, Coord { x: x + w, y }, Coord { x, y: y + h }]
                } else {
                    vec![Coord { x, y }, Coord { x: x + w, y }, Coord { x: x + w, y: y + h }, Coord { x, y: y + h }]
                };
                if split && w >= 2.0 {
                    pts.insert(1, Coord { x: x + 1.0, y });
                }
                Polygon::new(LineString::from(pts), vec![])
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    #[test]
    fn culled_build_equals_brute_force(obstacles in scene(), bounded in any::<bool>()) {
        let b = Polygon::new(LineString::from(vec![(-1.0, -1.0), (25.0, -1.0), (25.0, 25.0), (-1.0, 25.0)]), vec![]);
        let boundary = [b];
        let fs = FreeSpace::new(&obstacles, if bounded { Some(&boundary[..]) } else { None });
        let nodes = path_nodes(&fs);
        let fast = VisibilityGraph::build(&fs, &nodes, &NodeTree::new(&nodes));
        let slow = VisibilityGraph::build_brute_force(&fs, &nodes);
        prop_assert_eq!(edges(&fast), edges(&slow));
        let mesh = FreeMesh::new(&fs).expect("mesh");
        relayed_matches(&VisibilityGraph::build_on_mesh(&fs, &nodes, &mesh), &slow, &nodes)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// A build that walks each view only so far keeps exactly the edges of the full build that
    /// are no longer than that, reaches on the lattice's own distances included.
    #[test]
    fn bounded_build_keeps_the_short_edges(obstacles in scene(), reach in prop_oneof![1u32..40, Just(5), Just(10)]) {
        let b = Polygon::new(LineString::from(vec![(-1.0, -1.0), (25.0, -1.0), (25.0, 25.0), (-1.0, 25.0)]), vec![]);
        let fs = FreeSpace::new(&obstacles, Some(std::slice::from_ref(&b)));
        let nodes = path_nodes(&fs);
        let mesh = FreeMesh::new(&fs).expect("mesh");
        let reach = f64::from(reach) / 2.0;
        let full = VisibilityGraph::build_on_mesh_limited(&fs, &nodes, &mesh, &BuildLimits::default()).expect("full");
        let limits = BuildLimits { max_length: Some(reach), ..BuildLimits::default() };
        let short = VisibilityGraph::build_on_mesh_limited(&fs, &nodes, &mesh, &limits).expect("bounded");
        let within = |i: usize, j: u32| dist(nodes[i].pos, nodes[j as usize].pos) <= reach;
        let want: Vec<(usize, u32)> = edges(&full).into_iter().filter(|&(i, j)| within(i, j)).collect();
        prop_assert_eq!(edges(&short), want);
    }
}

#[test]
fn culled_build_equals_brute_force_on_arena() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/movingai");
    let m = viaplan_map::import_movingai(format!("{root}/arena.map"), None).expect("arena");
    let obstacles: Vec<Polygon<f64>> = m.obstacles.iter().map(|o| o.polygon.clone()).collect();
    let b = m.boundary.expect("boundary");
    let fs = FreeSpace::new(&obstacles, Some(std::slice::from_ref(&b)));
    let nodes = path_nodes(&fs);
    let fast = VisibilityGraph::build(&fs, &nodes, &NodeTree::new(&nodes));
    assert_eq!(edges(&fast), edges(&VisibilityGraph::build_brute_force(&fs, &nodes)));
    let mesh = FreeMesh::new(&fs).expect("mesh");
    relayed_matches(&VisibilityGraph::build_on_mesh(&fs, &nodes, &mesh), &fast, &nodes).expect("same distances");
    assert_eq!((nodes.len(), fast.edge_count()), (64, 478));
}
