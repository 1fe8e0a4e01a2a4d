//! Road intersections found automatically.

use geo::{Coord, coord};
use viaplan_graph::{RoadLine, RoadNetwork};

fn c(x: f64, y: f64) -> Coord<f64> {
    coord! {x: x, y: y}
}

fn road(pts: &[(f64, f64)], oneway: bool) -> RoadLine {
    RoadLine { points: pts.iter().map(|&(x, y)| c(x, y)).collect(), oneway }
}

fn has_node(net: &RoadNetwork, p: Coord<f64>) -> bool {
    net.nodes().contains(&p)
}

#[test]
fn crossing_roads_share_the_crossing() {
    let net = RoadNetwork::build(&[road(&[(0., 0.), (4., 4.)], false), road(&[(0., 4.), (4., 0.)], false)]);
    assert!(has_node(&net, c(2., 2.)));
    assert_eq!(net.node_count(), 5);
    assert_eq!(net.chain(0).len(), 3);
    assert_eq!(net.chain(1).len(), 3);
    assert_eq!(net.chain(0)[1], net.chain(1)[1]);
}

#[test]
fn t_junction_splits_the_through_road() {
    let net = RoadNetwork::build(&[road(&[(0., 0.), (10., 0.)], false), road(&[(3., 5.), (3., 0.)], false)]);
    assert_eq!(net.chain(0).len(), 3, "the through road gains the junction node");
    let j = net.chain(1)[1];
    assert_eq!(net.nodes()[j as usize], c(3., 0.));
    assert_eq!(net.chain(0)[1], j);
}

#[test]
fn collinear_overlap_shares_both_ends() {
    let net = RoadNetwork::build(&[road(&[(0., 0.), (10., 0.)], false), road(&[(4., 0.), (14., 0.)], false)]);
    // Road 0 passes 4; road 1 passes 10.
    let nodes: Vec<Coord<f64>> = net.chain(0).iter().map(|&n| net.nodes()[n as usize]).collect();
    assert_eq!(nodes, vec![c(0., 0.), c(4., 0.), c(10., 0.)]);
    let nodes: Vec<Coord<f64>> = net.chain(1).iter().map(|&n| net.nodes()[n as usize]).collect();
    assert_eq!(nodes, vec![c(4., 0.), c(10., 0.), c(14., 0.)]);
    // The shared stretch 4..10 is one edge each way, not two: from 4 there are edges to 0 and 10.
    let from4 = net.chain(0)[1] as usize;
    assert_eq!(net.out_edges(from4).count(), 2);
}

#[test]
fn a_road_crossing_itself() {
    // A loop that crosses its own first segment.
    let net = RoadNetwork::build(&[road(&[(0., 0.), (10., 0.), (10., 5.), (5., 5.), (5., -5.)], false)]);
    assert!(has_node(&net, c(5., 0.)));
    let chain: Vec<Coord<f64>> = net.chain(0).iter().map(|&n| net.nodes()[n as usize]).collect();
    assert_eq!(chain.iter().filter(|&&p| p == c(5., 0.)).count(), 2, "visited twice along the road");
}

#[test]
fn one_way_roads_have_one_direction() {
    let net = RoadNetwork::build(&[road(&[(0., 0.), (5., 0.), (10., 0.)], true)]);
    let ch = net.chain(0);
    assert_eq!(net.out_edges(ch[0] as usize).map(|e| e.0).collect::<Vec<_>>(), vec![ch[1]]);
    assert_eq!(net.out_edges(ch[2] as usize).count(), 0);
    assert_eq!(net.edge_count(), 2);
}

#[test]
fn closest_point_on_a_road() {
    let net = RoadNetwork::build(&[road(&[(0., 0.), (10., 0.), (10., 10.)], false)]);
    let (k, t, p) = net.closest_on_road(0, c(12., 6.)).expect("road");
    assert_eq!((k, p), (1, c(10., 6.)));
    assert!((t - 0.6).abs() < 1e-12);
}

#[test]
fn a_road_touching_itself_at_a_vertex() {
    // A closed loop (back to its first point) and a lollipop (touching its own middle vertex).
    let net = RoadNetwork::build(&[road(&[(0., 0.), (4., 0.), (4., 4.), (0., 0.)], false)]);
    let ch = net.chain(0);
    assert_eq!(ch.first(), ch.last(), "the loop closes on one node");
    assert_eq!(net.node_count(), 3);
    let net = RoadNetwork::build(&[road(&[(0., 0.), (4., 0.), (6., 2.), (4., 4.), (4., 0.)], true)]);
    let at = |p: Coord<f64>| net.nodes().iter().position(|&q| q == p).expect("node");
    // (4, 0) is one node, left twice along the one-way road.
    assert_eq!(net.out_edges(at(c(4., 0.))).count(), 1);
    assert_eq!(net.chain(0).iter().filter(|&&n| n as usize == at(c(4., 0.))).count(), 2);
}
