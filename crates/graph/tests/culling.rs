//! The culled visibility graph against the brute-force one.

use geo::{Coord, LineString, Polygon};
use proptest::prelude::*;
use viaplan_geom::FreeSpace;
use viaplan_graph::{NodeTree, VisibilityGraph, path_nodes};
use viaplan_mesh::FreeMesh;

fn edges(g: &VisibilityGraph) -> Vec<(usize, u32)> {
    (0..g.node_count()).flat_map(|i| g.neighbours(i).map(move |(j, _)| (i, j))).collect()
}

/// Random rectangles and triangles on a coarse lattice: many collinear and touching cases.
fn scene() -> impl Strategy<Value = Vec<Polygon<f64>>> {
    prop::collection::vec((0i32..20, 0i32..20, 1i32..5, 1i32..5, any::<bool>()), 1..25).prop_map(|v| {
        v.into_iter()
            .map(|(x, y, w, h, tri)| {
                let (x, y, w, h) = (x as f64, y as f64, w as f64, h as f64);
                let pts: Vec<Coord<f64>> = if tri {
                    vec![Coord { x, y }, Coord { x: x + w, y }, Coord { x, y: y + h }]
                } else {
                    vec![Coord { x, y }, Coord { x: x + w, y }, Coord { x: x + w, y: y + h }, Coord { x, y: y + h }]
                };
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
        prop_assert_eq!(edges(&VisibilityGraph::build_on_mesh(&fs, &nodes, &mesh)), edges(&slow));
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
    assert_eq!(edges(&VisibilityGraph::build_on_mesh(&fs, &nodes, &mesh)), edges(&fast));
    assert_eq!((nodes.len(), fast.edge_count()), (64, 478));
}
