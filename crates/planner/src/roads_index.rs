//! The roads' spatial index: every stretch of road (a segment of a road's chain) and every
//! road's bounding box, each in a packed Hilbert R-tree ([`PackedTree`]), to find the roads
//! nearest a point and the roads within a distance of it.
//!
//! Both trees are rebuilt from the network when a prepared file is loaded, from their saved
//! item orders: linear, with nothing to trust but two permutations (an R*-tree read node by
//! node was a fifth of Andorra's load).

use geo::Coord;
use viaplan_geom::{Box2, PackedTree, closest_on_segment};
use viaplan_graph::RoadNetwork;

/// The stretches and boxes of a road network, indexed.
#[derive(Debug, Clone, Default)]
pub(crate) struct RoadIndex {
    /// Every stretch: its two ends and its road.
    stretches: Vec<(Coord<f64>, Coord<f64>, u32)>,
    /// The stretches' boxes, packed.
    stretch_tree: PackedTree,
    /// Every road's box (empty for a road without points), packed; item `r` is road `r`.
    road_tree: PackedTree,
}

/// A [`RoadIndex`] as saved: its trees' item orders.
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct StoredIndex {
    #[serde(with = "viaplan_store::flat")]
    stretch_order: Vec<u32>,
    #[serde(with = "viaplan_store::flat")]
    road_order: Vec<u32>,
}

/// Every stretch of every road, road by road.
fn stretches_of(net: &RoadNetwork) -> Vec<(Coord<f64>, Coord<f64>, u32)> {
    let nodes = net.nodes();
    (0..net.road_count())
        .flat_map(|r| net.chain(r).windows(2).map(move |w| (nodes[w[0] as usize], nodes[w[1] as usize], r as u32)))
        .collect()
}

fn stretch_boxes(stretches: &[(Coord<f64>, Coord<f64>, u32)]) -> Vec<Box2> {
    stretches.iter().map(|&(a, b, _)| [a.x.min(b.x), a.y.min(b.y), a.x.max(b.x), a.y.max(b.y)]).collect()
}

/// Every road's bounding box; the empty box for a road without points.
fn road_boxes(net: &RoadNetwork) -> Vec<Box2> {
    let nodes = net.nodes();
    (0..net.road_count())
        .map(|r| {
            net.chain(r)
                .iter()
                .map(|&v| nodes[v as usize])
                .fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, p| {
                    [b[0].min(p.x), b[1].min(p.y), b[2].max(p.x), b[3].max(p.y)]
                })
        })
        .collect()
}

impl RoadIndex {
    /// Indexes the roads of `net`.
    pub(crate) fn new(net: &RoadNetwork) -> Self {
        let stretches = stretches_of(net);
        let stretch_tree = PackedTree::new(&stretch_boxes(&stretches));
        RoadIndex { stretches, stretch_tree, road_tree: PackedTree::new(&road_boxes(net)) }
    }

    /// What a prepared file keeps of it.
    pub(crate) fn stored(&self) -> StoredIndex {
        StoredIndex { stretch_order: self.stretch_tree.order().to_vec(), road_order: self.road_tree.order().to_vec() }
    }

    /// The index [`RoadIndex::new`] built for `net`, rebuilt from what was kept of it.
    ///
    /// # Errors
    /// A message when a road of `net` names a node it does not have, or an order is not a
    /// permutation of the stretches or roads of `net`.
    pub(crate) fn from_stored(net: &RoadNetwork, stored: StoredIndex) -> Result<Self, String> {
        let n = net.node_count();
        if let Some(r) = (0..net.road_count()).find(|&r| net.chain(r).iter().any(|&v| v as usize >= n)) {
            return Err(format!("road {r} of the network runs through a node it does not have"));
        }
        let stretches = stretches_of(net);
        let stretch_tree = PackedTree::from_order(&stretch_boxes(&stretches), stored.stretch_order)
            .map_err(|m| format!("the road stretches' index: {m}"))?;
        let road_tree = PackedTree::from_order(&road_boxes(net), stored.road_order)
            .map_err(|m| format!("the roads' index: {m}"))?;
        Ok(RoadIndex { stretches, stretch_tree, road_tree })
    }

    /// The `k` roads with the stretches nearest to `p` (each road once), by index.
    pub(crate) fn nearest_roads(&self, p: Coord<f64>, k: usize) -> Vec<usize> {
        let mut seen: Vec<usize> = Vec::new();
        let d2 = |i: u32| {
            let (a, b, _) = self.stretches[i as usize];
            let (_, c) = closest_on_segment(a, b, p);
            (c.x - p.x) * (c.x - p.x) + (c.y - p.y) * (c.y - p.y)
        };
        for (i, _) in self.stretch_tree.nearest([p.x, p.y], d2) {
            if seen.len() >= k {
                break;
            }
            let r = self.stretches[i as usize].2 as usize;
            if !seen.contains(&r) {
                seen.push(r);
            }
        }
        seen.sort_unstable();
        seen
    }

    /// The roads whose boxes come within `radius` of `p`, by index.
    pub(crate) fn roads_within(&self, p: Coord<f64>, radius: f64) -> Vec<usize> {
        let r2 = radius * radius;
        let mut near: Vec<usize> =
            self.road_tree.search(|b| PackedTree::box_distance_2(b, [p.x, p.y]) <= r2).map(|r| r as usize).collect();
        near.sort_unstable();
        near
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::coord;
    use proptest::prelude::*;
    use viaplan_graph::{RoadLine, RoadNetwork};

    fn network(roads: &[Vec<(f64, f64)>]) -> RoadNetwork {
        let lines: Vec<RoadLine> = roads
            .iter()
            .map(|r| RoadLine { points: r.iter().map(|&(x, y)| coord! { x: x, y: y }).collect(), oneway: false })
            .collect();
        RoadNetwork::build(&lines)
    }

    /// Squared distance from `p` to road `r` (its nearest stretch), by brute force.
    fn road_d2(net: &RoadNetwork, r: usize, p: Coord<f64>) -> f64 {
        let nodes = net.nodes();
        net.chain(r)
            .windows(2)
            .map(|w| {
                let (_, c) = closest_on_segment(nodes[w[0] as usize], nodes[w[1] as usize], p);
                (c.x - p.x).powi(2) + (c.y - p.y).powi(2)
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn finds_the_nearest_road_and_those_within_reach() {
        let net = network(&[
            vec![(0.0, 0.0), (10.0, 0.0)],
            vec![(0.0, 5.0), (10.0, 5.0)],
            vec![(0.0, 20.0), (10.0, 20.0), (10.0, 30.0)],
        ]);
        let index = RoadIndex::new(&net);
        assert_eq!(index.nearest_roads(coord! { x: 5.0, y: 1.0 }, 1), vec![0]);
        assert_eq!(index.nearest_roads(coord! { x: 5.0, y: 4.0 }, 2), vec![0, 1]);
        assert_eq!(index.roads_within(coord! { x: 5.0, y: 12.0 }, 7.5), vec![1]);
        assert_eq!(index.roads_within(coord! { x: 5.0, y: 12.0 }, 8.0), vec![1, 2]);
        // Rebuilt from its orders, the same; an order that is no permutation is refused.
        let back = RoadIndex::from_stored(&net, index.stored()).expect("its own orders");
        assert_eq!(back.stretch_tree, index.stretch_tree);
        assert_eq!(back.road_tree, index.road_tree);
        let mut bad = index.stored();
        bad.road_order[0] = bad.road_order[1];
        assert!(RoadIndex::from_stored(&net, bad).expect_err("no permutation").contains("roads' index"));
    }

    proptest! {
        /// The nearest roads are those a brute force finds nearest (up to ties), and the roads
        /// within a distance are exactly those whose boxes come that close.
        #[test]
        fn nearest_and_within_equal_brute_force(
            roads in prop::collection::vec(prop::collection::vec((0.0..100.0f64, 0.0..100.0f64), 2..6), 1..30),
            (px, py) in (-20.0..120.0f64, -20.0..120.0f64),
            k in 1usize..6,
            radius in 0.0..60.0f64,
        ) {
            let net = network(&roads);
            let index = RoadIndex::new(&net);
            let p = coord! { x: px, y: py };
            let found = index.nearest_roads(p, k);
            let mut all: Vec<(f64, usize)> = (0..net.road_count()).map(|r| (road_d2(&net, r, p), r)).collect();
            all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let with_stretches = all.iter().filter(|x| x.0.is_finite()).count();
            prop_assert_eq!(found.len(), k.min(with_stretches));
            // Every road found is at most as far as the k-th nearest road.
            let kth = all[found.len() - 1].0;
            for &r in &found {
                prop_assert!(road_d2(&net, r, p) <= kth);
            }
            let boxes = road_boxes(&net);
            let want: Vec<usize> = (0..net.road_count())
                .filter(|&r| PackedTree::box_distance_2(&boxes[r], [px, py]) <= radius * radius)
                .collect();
            prop_assert_eq!(index.roads_within(p, radius), want);
        }
    }
}
