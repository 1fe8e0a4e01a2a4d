//! Property tests of the obstacle planner against oracles that share none of its shortcuts.

use geo::{Contains, Coord, LineString, Polygon};
use petgraph::graph::{NodeIndex, UnGraph};
use proptest::prelude::*;
use viaplan_geom::{FreeSpace, orient};
use viaplan_map::{Map, Obstacle, Query};
use viaplan_planner::{ObstacleOptions, ObstaclePlanner, Planner, Status, Visibility};

fn rect(x: f64, y: f64, w: f64, h: f64) -> Vec<Coord<f64>> {
    vec![Coord { x, y }, Coord { x: x + w, y }, Coord { x: x + w, y: y + h }, Coord { x, y: y + h }]
}

/// Rectangles and right triangles on a coarse lattice (so obstacles touch, overlap, share edges
/// and line up), inside the box [0, 20]^2, with query points on the same lattice.
fn scene() -> impl Strategy<Value = (Map, Vec<Query>)> {
    lattice_scene(20, 0..14, 1..5, 1..5)
}

/// Many small obstacles (touching and overlapping ones among them) in the box [0, 40]^2: points
/// see dozens of corners, so the index's bounded join, with the landmarks' floors, does work.
fn crowded_scene() -> impl Strategy<Value = (Map, Vec<Query>)> {
    lattice_scene(40, 30..60, 1..4, 1..6)
}

/// `count` rectangles and right triangles of sides in `sizes` on the integer lattice inside the
/// box [0, side]^2 (its boundary), and `queries` queries on the half-integer lattice.
fn lattice_scene(
    side: i32,
    count: std::ops::Range<usize>,
    sizes: std::ops::Range<i32>,
    queries: std::ops::Range<usize>,
) -> impl Strategy<Value = (Map, Vec<Query>)> {
    let corner = 0..side - 2;
    let obstacles = prop::collection::vec((corner.clone(), corner, sizes.clone(), sizes, 0u8..3), count);
    let pts = prop::collection::vec((0..=2 * side, 0..=2 * side, 0..=2 * side, 0..=2 * side), queries);
    (obstacles, pts).prop_map(move |(obs, pts)| {
        let obstacles = obs
            .into_iter()
            .map(|(x, y, w, h, kind)| {
                let (x, y, w, h) = (x as f64, y as f64, w as f64, h as f64);
                let ring = match kind {
                    0 => rect(x, y, w, h),
                    1 => vec![Coord { x, y }, Coord { x: x + w, y }, Coord { x, y: y + h }],
                    _ => vec![Coord { x: x + w, y }, Coord { x: x + w, y: y + h }, Coord { x, y: y + h }],
                };
                Obstacle::polygon(Polygon::new(LineString::from(ring), vec![]))
            })
            .collect();
        let box_side = f64::from(side);
        let map = Map {
            boundary: Some(Polygon::new(LineString::from(rect(0.0, 0.0, box_side, box_side)), vec![])),
            obstacles,
            ..Map::default()
        };
        let queries = pts
            .into_iter()
            .map(|(a, b, c, d)| Query::new([a as f64 * 0.5, b as f64 * 0.5], [c as f64 * 0.5, d as f64 * 0.5]))
            .collect();
        (map, queries)
    })
}

/// Landmarks on even the smallest maps, so the ALT heuristic is tested here too.
fn planner(map: &Map, visibility: Visibility) -> ObstaclePlanner {
    ObstaclePlanner::new(
        map,
        &ObstacleOptions { visibility, landmark_min_nodes: 0, landmark_min_expanded: 0, ..Default::default() },
    )
    .expect("prepare")
}

/// Dijkstra on the full visibility graph: one node per free sector of every vertex (a path may
/// pass a vertex only within one free sector, else it squeezes through a zero-width gap), start
/// and goal (any sector), every pair joined when the segment is free. No node selection,
/// tangent filter, taut filter, culling or lazy edges.
fn brute_force(fs: &FreeSpace, s: Coord<f64>, g: Coord<f64>) -> Option<f64> {
    let mut pts: Vec<Coord<f64>> = vec![s, g];
    pts.extend(fs.vertices().iter().copied().filter(|&v| fs.point_free(v)));
    let cones: Vec<_> = pts.iter().map(|&p| fs.cone_at(p)).collect();
    if !cones[0].is_free() || !cones[1].is_free() {
        return None;
    }
    if s == g {
        return Some(0.0);
    }
    let mut graph = UnGraph::<(), f64>::new_undirected();
    let mut ids: std::collections::HashMap<(usize, usize), NodeIndex> = std::collections::HashMap::new();
    let start = graph.add_node(());
    let goal = graph.add_node(());
    let mut node = |graph: &mut UnGraph<(), f64>, i: usize, sector: usize| match i {
        0 => start,
        1 => goal,
        _ => *ids.entry((i, sector)).or_insert_with(|| graph.add_node(())),
    };
    for i in 0..pts.len() {
        for j in i + 1..pts.len() {
            let (Some(si), Some(sj)) = (cones[i].free_sector(pts[j]), cones[j].free_sector(pts[i])) else { continue };
            if fs.segment_free(pts[i], &cones[i], pts[j], &cones[j]) {
                let (a, b) = (node(&mut graph, i, si), node(&mut graph, j, sj));
                graph.add_edge(a, b, (pts[i].x - pts[j].x).hypot(pts[i].y - pts[j].y));
            }
        }
    }
    petgraph::algo::dijkstra(&graph, start, Some(goal), |e| *e.weight()).get(&goal).copied()
}

/// An independent check that a path stays in the closed free space: no segment properly
/// crosses an obstacle edge (all edges, no index), and no point sampled along it lies strictly
/// inside an obstacle (geo's `Contains`) or outside the boundary.
fn path_is_free(map: &Map, path: &[Coord<f64>]) -> Result<(), String> {
    for w in path.windows(2) {
        let (p, q) = (w[0], w[1]);
        for (k, o) in map.obstacles.iter().enumerate() {
            let ring = &o.polygon.exterior().0;
            for e in ring.windows(2) {
                let (a, b) = (e[0], e[1]);
                if orient(p, q, a) * orient(p, q, b) < 0 && orient(a, b, p) * orient(a, b, q) < 0 {
                    return Err(format!("segment {p:?}-{q:?} crosses obstacle {k}"));
                }
            }
            for i in 0..=32 {
                let t = i as f64 / 32.0;
                let x = geo::Point::new(p.x + t * (q.x - p.x), p.y + t * (q.y - p.y));
                if o.polygon.contains(&x) {
                    return Err(format!("segment {p:?}-{q:?} enters obstacle {k} at {x:?}"));
                }
                if let Some(b) = &map.boundary {
                    if !b.contains(&x) && !b.exterior().contains(&x) {
                        return Err(format!("segment {p:?}-{q:?} leaves the boundary at {x:?}"));
                    }
                }
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn optimal_valid_symmetric_and_mode_independent((map, queries) in scene()) {
        let pre = planner(&map, Visibility::Precomputed);
        let ond = planner(&map, Visibility::OnDemand);
        let fs = &pre.config_space().free;
        for q in &queries {
            let r = pre.plan(q);
            let oracle = brute_force(fs, q.start, q.goal);
            match (r.status, r.length, oracle) {
                (Status::Ok, Some(l), Some(o)) => prop_assert!((l - o).abs() <= 1e-9 * o.max(1.0), "{q:?}: planner {l}, oracle {o}"),
                (Status::NoPath, None, None) | (Status::StartNotFree, None, None) | (Status::GoalNotFree, None, None) => {}
                (st, l, o) => prop_assert!(false, "{:?}: planner {:?} {:?}, oracle {:?}", q, st, l, o),
            }
            if let Some(l) = r.length {
                let straight = (q.start.x - q.goal.x).hypot(q.start.y - q.goal.y);
                prop_assert!(l >= straight * (1.0 - 1e-12));
                prop_assert_eq!(r.via_points[0], q.start);
                prop_assert_eq!(*r.via_points.last().expect("non-empty"), q.goal);
                if let Err(e) = path_is_free(&map, &r.via_points) {
                    prop_assert!(false, "{}", e);
                }
            }
            let back = pre.plan(&Query::new([q.goal.x, q.goal.y], [q.start.x, q.start.y]));
            match (r.length, back.length) {
                (Some(a), Some(b)) => prop_assert!((a - b).abs() <= 1e-9 * a.max(1.0), "a->b {a}, b->a {b}"),
                (None, None) => {}
                (a, b) => prop_assert!(false, "a->b {:?}, b->a {:?}", a, b),
            }
            let other = ond.plan(q);
            prop_assert_eq!(other.status, r.status);
            match (r.length, other.length) {
                (Some(a), Some(b)) => prop_assert!((a - b).abs() <= 1e-9 * a.max(1.0), "precomputed {a}, on demand {b}"),
                (a, b) => prop_assert_eq!(a, b),
            }
        }
    }

    #[test]
    fn grown_paths_keep_their_clearance((map, queries) in scene(), rs in 0.1..0.6f64) {
        let p = ObstaclePlanner::new(&map, &ObstacleOptions { scaling_width: Some(rs), ..Default::default() }).expect("prepare");
        for q in &queries {
            let r = p.plan(q);
            if r.status != Status::Ok {
                continue;
            }
            // Every via-point and sampled point keeps the scaling width from every original
            // obstacle (up to the growing's snapping).
            for w in r.via_points.windows(2) {
                for i in 0..=16 {
                    let t = i as f64 / 16.0;
                    let x = geo::Point::new(w[0].x + t * (w[1].x - w[0].x), w[0].y + t * (w[1].y - w[0].y));
                    for o in &map.obstacles {
                        use geo::{Distance, Euclidean};
                        let d = if o.polygon.contains(&x) { 0.0 } else { Euclidean.distance(&x, o.polygon.exterior()) };
                        prop_assert!(d >= rs * (1.0 - 1e-6) - 1e-9, "point {:?} is {} from an obstacle, rs {}", x, d, rs);
                    }
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Maps of more than 128 path nodes and fewer than 2,000 (no landmarks by default): every
    /// query walks its start's view in parts as the search needs it. The answers are the
    /// brute-force oracle's, and their paths are free.
    #[test]
    fn the_start_view_walked_in_parts_is_optimal((map, queries) in lattice_scene(60, 80..140, 1..5, 6..12)) {
        let p = ObstaclePlanner::new(&map, &ObstacleOptions { visibility: Visibility::Precomputed, ..Default::default() })
            .expect("prepare");
        prop_assume!(p.nodes().len() > 128);
        let fs = &p.config_space().free;
        for q in &queries {
            let r = p.plan(q);
            match (r.length, brute_force(fs, q.start, q.goal)) {
                (Some(l), Some(o)) => prop_assert!((l - o).abs() <= 1e-9 * o.max(1.0), "{q:?}: planner {l}, oracle {o}"),
                (l, o) => prop_assert_eq!(l, o, "{:?}", q),
            }
            if let Err(e) = path_is_free(&map, &r.via_points) {
                prop_assert!(false, "{}", e);
            }
        }
    }
}

#[test]
fn results_are_identical_in_parallel_and_alone() {
    let map =
        Map::from_path(format!("{}/../../fixtures/edge/overlap.json", env!("CARGO_MANIFEST_DIR"))).expect("fixture");
    let p = planner(&map, Visibility::Precomputed);
    let many: Vec<Query> = map.queries.iter().cycle().take(64).copied().collect();
    let par = p.plan_all(&many);
    for (q, r) in many.iter().zip(&par) {
        let alone = p.plan(q);
        assert_eq!(alone.via_points, r.via_points);
        assert_eq!(alone.length, r.length);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Every entry of a distance matrix (one search per source) equals the single plan's
    /// length, on random maps, precomputed and on demand.
    #[test]
    fn matrix_entries_equal_single_plans((map, queries) in scene()) {
        let starts: Vec<geo::Coord<f64>> = queries.iter().map(|q| q.start).collect();
        let goals: Vec<geo::Coord<f64>> = queries.iter().map(|q| q.goal).collect();
        for v in [Visibility::Precomputed, Visibility::OnDemand] {
            let p = planner(&map, v);
            let m = p.matrix(&starts, &goals);
            for (i, s) in starts.iter().enumerate() {
                for (j, g) in goals.iter().enumerate() {
                    let one = p.plan(&Query::new([s.x, s.y], [g.x, g.y])).length;
                    match (m[i][j].map(|x| x.0), one) {
                        (Some(a), Some(b)) => prop_assert!((a - b).abs() <= 1e-9 * b.max(1.0), "{:?} -> {:?}: matrix {} plan {}", s, g, a, b),
                        (a, b) => prop_assert_eq!(a, b, "{:?} -> {:?}", s, g),
                    }
                }
            }
        }
    }
}

/// Every indexed answer as short as the search's, with a collision-free path from start to goal.
fn check_indexed(map: &Map, queries: &[Query], landmark_min_nodes: usize) -> Result<(), TestCaseError> {
    let plain = planner(map, Visibility::Precomputed);
    let indexed = ObstaclePlanner::new(
        map,
        &ObstacleOptions { visibility: Visibility::Precomputed, index: true, landmark_min_nodes, ..Default::default() },
    )
    .expect("prepare");
    for q in queries {
        let (a, b) = (plain.plan(q), indexed.plan(q));
        prop_assert_eq!(a.status, b.status, "{:?}", q);
        match (a.length, b.length) {
            (Some(x), Some(y)) => {
                prop_assert!((x - y).abs() <= 1e-9 * x.max(1.0), "{:?}: search {x}, index {y}", q);
                prop_assert_eq!(b.via_points[0], q.start);
                prop_assert_eq!(*b.via_points.last().expect("non-empty"), q.goal);
                if let Err(e) = path_is_free(map, &b.via_points) {
                    prop_assert!(false, "{}", e);
                }
            }
            (x, y) => prop_assert_eq!(x, y),
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The index on crowded maps, its join bounded by the landmarks' floors (landmarks on every
    /// map here): the same lengths as the search.
    #[test]
    fn indexed_answers_with_landmark_floors_equal_the_search((map, queries) in crowded_scene()) {
        check_indexed(&map, &queries, 0)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// With the index (hub labels of the visibility graph), every answer is as short as the
    /// search's and its path is collision-free, start to goal (of equally short paths, the
    /// index may pick another).
    #[test]
    fn indexed_answers_equal_the_search((map, queries) in scene()) {
        check_indexed(&map, &queries, ObstacleOptions::default().landmark_min_nodes)?;
    }
}
