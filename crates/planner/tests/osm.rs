//! Routes on OpenStreetMap data: junctions only at shared nodes, turn restrictions, bridges and
//! tunnels, what open ground is; against a turn-aware Dijkstra written here from the map alone.

use geo::{Contains, Coord};
use petgraph::graph::DiGraph;
use std::collections::HashMap;
use viaplan_map::{Junctions, Map, ObstacleKind, OsmOptions, Profile, Query, import_osm};
use viaplan_planner::{LegKind, Planner, PlannerOptions, RoadsOptions, Status, planner_by_name};

fn fixture(name: &str) -> String {
    format!("{}/../../fixtures/osm/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn key(c: Coord<f64>) -> (u64, u64) {
    ((c.x + 0.0).to_bits(), (c.y + 0.0).to_bits())
}

/// A directed road piece: tail vertex, head vertex, road, length.
type Arc = ((u64, u64), (u64, u64), usize, f64);

/// The shortest road-only route from vertex `s` to vertex `g` on the network of shared
/// vertices, obeying the map's turn restrictions: Dijkstra (petgraph) over arcs, an arc's
/// successors being the arcs that leave its head by a road the restrictions allow.
fn oracle(map: &Map, s: Coord<f64>, g: Coord<f64>) -> Option<f64> {
    if s == g {
        return Some(0.0);
    }
    // Arcs: (tail, head, road, length).
    let mut arcs: Vec<Arc> = Vec::new();
    for (r, road) in map.roads.iter().enumerate() {
        for w in road.points.windows(2) {
            let len = (w[1].x - w[0].x).hypot(w[1].y - w[0].y);
            arcs.push((key(w[0]), key(w[1]), r, len));
            if !road.oneway {
                arcs.push((key(w[1]), key(w[0]), r, len));
            }
        }
    }
    let forbidden = |from: usize, at: (u64, u64), to: usize| {
        map.restrictions
            .iter()
            .any(|t| key(t.via) == at && t.from == from && if t.only { to != t.to } else { to == t.to })
    };
    let mut by_tail: HashMap<(u64, u64), Vec<usize>> = HashMap::new();
    for (i, a) in arcs.iter().enumerate() {
        by_tail.entry(a.0).or_default().push(i);
    }
    // Node i is "arrived along arc i"; the last node is the start.
    let mut graph = DiGraph::<(), f64>::with_capacity(arcs.len() + 1, arcs.len() * 3);
    for _ in 0..=arcs.len() {
        graph.add_node(());
    }
    let start = petgraph::graph::NodeIndex::new(arcs.len());
    for &f in by_tail.get(&key(s)).map_or(&[][..], Vec::as_slice) {
        graph.add_edge(start, petgraph::graph::NodeIndex::new(f), arcs[f].3);
    }
    for (e, a) in arcs.iter().enumerate() {
        for &f in by_tail.get(&a.1).map_or(&[][..], Vec::as_slice) {
            if !forbidden(a.2, a.1, arcs[f].2) {
                graph.add_edge(petgraph::graph::NodeIndex::new(e), petgraph::graph::NodeIndex::new(f), arcs[f].3);
            }
        }
    }
    let d = petgraph::algo::dijkstra(&graph, start, None, |e| *e.weight());
    arcs.iter()
        .enumerate()
        .filter(|(_, a)| a.1 == key(g))
        .filter_map(|(i, _)| d.get(&petgraph::graph::NodeIndex::new(i)).copied())
        .min_by(f64::total_cmp)
}

/// The roads planner with off-road legs priced out (a million times their length).
fn roads_planner(map: &Map) -> Box<dyn Planner> {
    let options =
        PlannerOptions { roads: RoadsOptions { off_road_factor: 1e6, ..Default::default() }, ..Default::default() };
    planner_by_name("roads", map, &options).expect("roads planner")
}

/// Plans `s` to `g` (road vertices) and checks it against the oracle: a road-only route costs
/// exactly the oracle's; one with off-road legs (cheaper than any road route) no more. `None`
/// when an end is not in open ground (a road vertex on a bridge over water, in a barrier).
fn try_route(planner: &dyn Planner, map: &Map, s: Coord<f64>, g: Coord<f64>) -> Option<f64> {
    let r = planner.plan(&Query::new([s.x, s.y], [g.x, g.y]));
    if matches!(r.status, Status::StartNotFree | Status::GoalNotFree) {
        return None;
    }
    if r.status == Status::NoPath {
        // Walled in off the road network, and no road route either.
        assert_eq!(oracle(map, s, g), None, "{s:?} -> {g:?}: no path found, but the network has a route");
        return None;
    }
    assert_eq!(r.status, Status::Ok, "{s:?} -> {g:?}");
    let cost = r.cost.expect("cost");
    let off: f64 = r.legs.iter().filter(|l| l.kind == LegKind::OffRoad).map(|l| l.length).sum();
    match oracle(map, s, g) {
        Some(o) if off < 1e-9 => {
            assert!((cost - o).abs() <= 1e-9 * o.max(1.0), "{s:?} -> {g:?}: planner {cost}, network {o}")
        }
        Some(o) => assert!(cost <= o + 1e-6, "{s:?} -> {g:?}: planner {cost} (off-road {off}), network {o}"),
        None => assert!(off > 0.0, "{s:?} -> {g:?}: a road-only route where the network has none"),
    }
    Some(cost)
}

/// [`try_route`] where both ends are in open ground.
fn check_route(planner: &dyn Planner, map: &Map, s: Coord<f64>, g: Coord<f64>) -> f64 {
    try_route(planner, map, s, g).unwrap_or_else(|| panic!("{s:?} -> {g:?}: an end is not free"))
}

fn town(profile: Profile) -> Map {
    import_osm(fixture("town.osm"), &OsmOptions { profile, ..Default::default() }).expect("town").0
}

/// A point of the town grid (0.001 degree steps from 7.420 E, 43.730 N) in the map's metres.
fn at(map: &Map, i: f64, j: f64) -> Coord<f64> {
    map.projection.expect("projection").to_map([7.420 + 0.001 * i, 43.730 + 0.001 * j])
}

/// The map's own vertex nearest to `p` (projection rounding aside, the same point).
fn vertex(map: &Map, p: Coord<f64>) -> Coord<f64> {
    map.roads
        .iter()
        .flat_map(|r| r.points.iter().copied())
        .min_by(|a, b| (a.x - p.x).hypot(a.y - p.y).total_cmp(&(b.x - p.x).hypot(b.y - p.y)))
        .expect("roads")
}

#[test]
fn a_bridge_is_no_junction_and_a_shared_node_is_one() {
    let map = town(Profile::Car);
    let planner = roads_planner(&map);
    // From the bridge's south end to the west end of Main west: over the bridge, no turn at
    // the crossing below it.
    let (s, g) = (vertex(&map, at(&map, 1.5, 0.0)), vertex(&map, at(&map, 0.0, 2.0)));
    let on_osm = check_route(planner.as_ref(), &map, s, g);
    let mut drawn = map.clone();
    drawn.junctions = Junctions::Crossings;
    let by_hand = roads_planner(&drawn).plan(&Query::new([s.x, s.y], [g.x, g.y])).cost.expect("cost");
    // Hand-drawn rule: turn at the crossing (2 lat + 1.5 lon steps, 343 m).
    assert!((by_hand - 343.3).abs() < 1.0, "{by_hand}");
    assert!(on_osm > by_hand + 200.0, "{on_osm} vs {by_hand}");
}

#[test]
fn a_tunnel_under_a_roundabout_meets_nothing() {
    let map = town(Profile::Car);
    let tunnel = map.roads.iter().find(|r| r.tunnel).expect("tunnel");
    let ring = map.roads.iter().find(|r| r.name.as_deref() == Some("Roundabout")).expect("roundabout");
    assert!(tunnel.points.iter().all(|p| !ring.points.contains(p)));
    // From one end of the tunnel to the other, and from the tunnel to the roundabout: only by
    // the tunnel itself, and not at all on roads.
    let planner = roads_planner(&map);
    let (a, b) = (tunnel.points[0], tunnel.points[1]);
    let through = check_route(planner.as_ref(), &map, a, b);
    assert!((through - (b.y - a.y).abs()).abs() < 1e-6);
    assert!(oracle(&map, a, ring.points[0]).is_none());
}

#[test]
fn no_left_turn_and_only_straight_on_are_obeyed() {
    let map = town(Profile::Car);
    let planner = roads_planner(&map);
    let j = vertex(&map, at(&map, 2.0, 2.0));
    // Cross south to Main west is a forbidden left turn: the route goes round.
    let (s, g) = (vertex(&map, at(&map, 2.0, 0.0)), vertex(&map, at(&map, 0.0, 2.0)));
    let direct = (s.y - j.y).abs() + (g.x - j.x).abs();
    let cost = check_route(planner.as_ref(), &map, s, g);
    assert!(cost > direct + 100.0, "{cost} vs {direct}");
    // Main east may only go straight on at the junction: not north.
    let (s, g) = (vertex(&map, at(&map, 4.0, 2.0)), vertex(&map, at(&map, 2.0, 4.0)));
    let direct = (s.x - j.x).abs() + (g.y - j.y).abs();
    let cost = check_route(planner.as_ref(), &map, s, g);
    assert!(cost > direct + 100.0, "{cost} vs {direct}");
    // Turns the restrictions do not name stay open: Cross north to Main west.
    let (s, g) = (vertex(&map, at(&map, 2.0, 4.0)), vertex(&map, at(&map, 0.0, 2.0)));
    let direct = (s.y - j.y).abs() + (g.x - j.x).abs();
    assert!((check_route(planner.as_ref(), &map, s, g) - direct).abs() < 1e-6);
}

#[test]
fn the_foot_profile_takes_the_footway() {
    let (s, g) = ((0.0, 2.0), (2.0, 0.0));
    let foot = town(Profile::Foot);
    let car = town(Profile::Car);
    let walk = check_route(
        roads_planner(&foot).as_ref(),
        &foot,
        vertex(&foot, at(&foot, s.0, s.1)),
        vertex(&foot, at(&foot, g.0, g.1)),
    );
    let drive = check_route(
        roads_planner(&car).as_ref(),
        &car,
        vertex(&car, at(&car, s.0, s.1)),
        vertex(&car, at(&car, g.0, g.1)),
    );
    let footway = foot.roads.iter().find(|r| r.name.as_deref() == Some("Footpath")).expect("footway");
    let len: f64 = footway.points.windows(2).map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y)).sum();
    assert!((walk - len).abs() < 1e-6 && drive > walk + 50.0, "{walk} {drive} {len}");
}

/// No point of the segments strictly inside any of the polygons (200 samples a segment).
fn crosses(points: &[Coord<f64>], polygons: &[&geo::Polygon<f64>]) -> bool {
    points.windows(2).any(|w| {
        (1..200).any(|k| {
            let t = f64::from(k) / 200.0;
            let p = geo::Point::new(w[0].x + t * (w[1].x - w[0].x), w[0].y + t * (w[1].y - w[0].y));
            polygons.iter().any(|poly| poly.contains(&p))
        })
    })
}

#[test]
fn off_road_legs_go_round_the_lake_and_the_bay() {
    let map = town(Profile::Car);
    let water: Vec<&geo::Polygon<f64>> =
        map.obstacles.iter().filter(|o| o.kind == ObstacleKind::Water).map(|o| &o.polygon).collect();
    assert_eq!(water.len(), 2);
    for planner in ["obstacle", "merged"] {
        let p = planner_by_name(planner, &map, &PlannerOptions::default()).expect(planner);
        // Across the bay of the sea, and across the lake.
        for (a, b) in [((1.0, -0.3), (3.0, -0.3)), ((2.9, 1.0), (4.1, 1.0))] {
            let (s, g) = (at(&map, a.0, a.1), at(&map, b.0, b.1));
            assert!(crosses(&[s, g], &water), "the straight line crosses water");
            let r = p.plan(&Query::new([s.x, s.y], [g.x, g.y]));
            assert_eq!(r.status, Status::Ok, "{planner} {a:?} {b:?}");
            assert!(!crosses(&r.via_points, &water), "{planner}: {:?}", r.via_points);
        }
    }
}

/// Seeded pairs of road vertices of `file`, planned with off-road legs priced out, against the
/// oracle; and seeded off-road legs near water, which must not cross it.
fn real_city(file: &str, pairs: usize) {
    let (map, _) = import_osm(fixture(file), &OsmOptions::default()).expect(file);
    let planner = roads_planner(&map);
    let vertices: Vec<Coord<f64>> = map.roads.iter().flat_map(|r| r.points.iter().copied()).collect();
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = |n: usize| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % n as u64) as usize
    };
    let mut planned = 0;
    for _ in 0..pairs {
        let (s, g) = (vertices[next(vertices.len())], vertices[next(vertices.len())]);
        planned += usize::from(try_route(planner.as_ref(), &map, s, g).is_some());
    }
    assert!(planned * 10 >= pairs * 8, "{file}: only {planned} of {pairs} pairs had free ends");
    // Off-road legs from land points near water (the roads planner, factor 2).
    let water: Vec<&geo::Polygon<f64>> =
        map.obstacles.iter().filter(|o| o.kind == ObstacleKind::Water).map(|o| &o.polygon).collect();
    let roads = planner_by_name("roads", &map, &PlannerOptions::default()).expect("roads");
    let mut checked = 0;
    for w in &water {
        for c in w.exterior().0.iter().step_by(7).take(8) {
            let s = Coord { x: c.x + 25.0, y: c.y + 25.0 };
            if water.iter().any(|p| p.contains(&geo::Point::from(s))) {
                continue;
            }
            let g = vertices[next(vertices.len())];
            let r = roads.plan(&Query::new([s.x, s.y], [g.x + 3.0, g.y]));
            for leg in r.legs.iter().filter(|l| l.kind == LegKind::OffRoad) {
                assert!(!crosses(&leg.via_points, &water), "{file}: off-road leg {:?} crosses water", leg.via_points);
            }
            checked += 1;
        }
    }
    assert!(checked >= 5, "{file}: only {checked} legs near water");
}

#[test]
fn monaco_routes_follow_the_network_of_shared_nodes_and_avoid_water() {
    real_city("monaco.osm.pbf", 120);
}

#[test]
fn andorra_routes_follow_the_network_of_shared_nodes_and_avoid_water() {
    real_city("andorra.osm.pbf", 80);
}

#[test]
fn the_contraction_hierarchy_answers_as_the_landmark_a_star() {
    let (map, _) = import_osm(fixture("monaco.osm.pbf"), &OsmOptions::default()).expect("monaco");
    let with = |ch: bool| {
        let options = PlannerOptions {
            roads: RoadsOptions { contraction_hierarchy: ch, ..Default::default() },
            ..Default::default()
        };
        planner_by_name("roads", &map, &options).expect("roads")
    };
    let (a, b) = (with(true), with(false));
    let pts: Vec<Coord<f64>> = map.roads.iter().flat_map(|r| r.points.iter().copied()).collect();
    for i in 0..40usize {
        let (s, g) = (pts[(i * 7919) % pts.len()], pts[(i * 104_729 + 13) % pts.len()]);
        let q = Query::new([s.x + 3.0, s.y], [g.x, g.y - 3.0]);
        let (x, y) = (a.plan(&q), b.plan(&q));
        assert_eq!(x.status, y.status, "{q:?}");
        if let (Some(c1), Some(c2)) = (x.cost, y.cost) {
            assert!((c1 - c2).abs() <= 1e-9 * c1.max(1.0), "{q:?}: hierarchy {c1}, A* {c2}");
        }
    }
}
