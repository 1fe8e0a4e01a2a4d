//! The roads planner's distance matrices: one search over the road network per source serves
//! every target, with the paper's rule kept exactly (every road joined at its closest point,
//! off-road legs weighted by the factor and collision-checked, only when they could matter).

use crate::roads::{Join, Joins, RoadsPlanner, along};
use crate::search::OrdF64;
use geo::Coord;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::atomic::{AtomicU8, Ordering};
use viaplan_geom::Cone;
use viaplan_graph::dist;

/// A leg not checked yet, found clear, found blocked.
const UNKNOWN: u8 = 0;
const CLEAR: u8 = 1;
const BLOCKED: u8 = 2;

/// One target of a roads matrix: its joins to every road, nearest first, with the ways off
/// the network onto each, and what is known of each off-road leg (shared by all rows, checked
/// at most once).
#[derive(Debug)]
pub(crate) struct RoadTarget {
    point: Coord<f64>,
    /// `None` when the point is not free (no route ends there).
    cone: Option<Cone>,
    /// (road, join, leg length), by leg length.
    joins: Vec<(usize, Join, f64)>,
    /// The ways off the network a route may end by: (road node, cost from it to the target,
    /// length from it, join); an exit from which another join's way on to the target is cheaper
    /// (for any source) is left out.
    kept: Vec<(u32, f64, f64, u32)>,
    legs: Vec<AtomicU8>,
}

/// How many of a target's nearest clear joins rule out the exits they beat.
const DOMINATORS: usize = 8;

impl RoadsPlanner {
    /// Every target's joins and the exits that may end a route (see [`RoadTarget`]).
    pub(crate) fn road_targets(&self, targets: &[Coord<f64>]) -> Vec<RoadTarget> {
        use rayon::prelude::*;
        targets.par_iter().map(|&t| self.road_target(t)).collect()
    }

    fn road_target(&self, t: Coord<f64>) -> RoadTarget {
        let (net, f) = (&self.net, self.factor);
        let cone = Some(self.cspace.free.cone_at(t)).filter(Cone::is_free);
        if cone.is_none() {
            return RoadTarget { point: t, cone, joins: Vec::new(), kept: Vec::new(), legs: Vec::new() };
        }
        let all: Vec<usize> = (0..net.road_count()).collect();
        let joins = Joins::some(net, t, t, net.node_count() as u32 + 2, Some((&[], &all)));
        let mut exits: Vec<Vec<(u32, f64)>> = vec![Vec::new(); net.road_count()];
        for (x, conn, w) in joins.goal_exits(net) {
            exits[joins.goal_road(conn)].push((x, w));
        }
        let mut list: Vec<(usize, Join, f64)> =
            joins.goals.iter().enumerate().filter_map(|(r, j)| j.map(|j| (r, j, dist(t, j.p)))).collect();
        list.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)));
        let exits: Vec<Vec<(u32, f64)>> = list.iter().map(|&(r, _, _)| std::mem::take(&mut exits[r])).collect();
        let mut target = RoadTarget {
            point: t,
            cone,
            joins: list,
            kept: Vec::new(),
            legs: (0..exits.len()).map(|_| AtomicU8::new(UNKNOWN)).collect(),
        };
        // The nearest joins with a clear leg: from every node, the cheapest way to the target
        // through one of them (a Dijkstra backward over the network) rules out any exit that
        // costs more from that node.
        let mut heap: BinaryHeap<Reverse<(OrdF64, u32)>> = BinaryHeap::new();
        let mut found = 0;
        for (i, &(_, _, l)) in target.joins.iter().enumerate().take(8 * DOMINATORS) {
            if found == DOMINATORS {
                break;
            }
            if self.target_leg_clear(&target, i) {
                found += 1;
                heap.extend(exits[i].iter().map(|&(x, w)| Reverse((OrdF64(w + f * l), x))));
            }
        }
        let mut to_target = vec![f64::INFINITY; net.node_count()];
        while let Some(Reverse((OrdF64(c), v))) = heap.pop() {
            if c >= to_target[v as usize] {
                continue;
            }
            to_target[v as usize] = c;
            for &(u, len) in self.reversed.in_edges(v as usize) {
                if c + len < to_target[u as usize] {
                    heap.push(Reverse((OrdF64(c + len), u)));
                }
            }
        }
        for (i, (&(_, _, l), ways)) in target.joins.iter().zip(&exits).enumerate() {
            for &(x, w) in ways {
                if w + f * l <= to_target[x as usize] {
                    target.kept.push((x, w + f * l, w + l, i as u32));
                }
            }
        }
        target
    }

    /// From `s` to every target: one Dijkstra over the road network from the start's joins
    /// (each off-road leg checked only when the search reaches its road node first through
    /// it), then per target its joins nearest first until no further one can be cheaper.
    pub(crate) fn road_matrix_row(&self, s: Coord<f64>, targets: &[RoadTarget]) -> Vec<Option<(f64, f64)>> {
        let (net, f, fs) = (&self.net, self.factor, &self.cspace.free);
        let cs = fs.cone_at(s);
        if !cs.is_free() {
            return vec![None; targets.len()];
        }
        let n = net.node_count();
        let all: Vec<usize> = (0..net.road_count()).collect();
        let first = n as u32 + 2;
        let joins = Joins::some(net, s, s, first, Some((&all, &[])));
        let mut start_leg = vec![UNKNOWN; net.road_count()];
        let mut leg_clear = |r: usize, j: Join| -> bool {
            if start_leg[r] == UNKNOWN {
                start_leg[r] = if self.leg_from_clear(s, &cs, j.p) { CLEAR } else { BLOCKED };
            }
            start_leg[r] == CLEAR
        };
        // Heap: (cost, node, length, the road whose start leg this seed takes, or none).
        let none = usize::MAX;
        let mut heap: BinaryHeap<Reverse<(OrdF64, u32, OrdF64, usize)>> = BinaryHeap::new();
        let mut out = Vec::new();
        for (r, j) in joins.starts.iter().enumerate() {
            let Some(j) = *j else { continue };
            let l = dist(s, j.p);
            out.clear();
            joins.connector_edges(net, first + r as u32, (u32::MAX, s), f, &mut out);
            for e in out.iter().filter(|e| (e.target as usize) < n) {
                heap.push(Reverse((OrdF64(f * l + e.weight), e.target, OrdF64(l + e.weight), r)));
            }
        }
        // Costs and lengths of settled nodes; tentative costs only from settled nodes, so a
        // seed found blocked never hides a real way.
        let (mut cost, mut len) = (vec![f64::INFINITY; n], vec![f64::INFINITY; n]);
        let mut tentative = vec![f64::INFINITY; n];
        let mut settled = vec![false; n];
        while let Some(Reverse((OrdF64(c), v, OrdF64(l), seed))) = heap.pop() {
            let vi = v as usize;
            if settled[vi] {
                continue;
            }
            if seed != none && !joins.starts[seed].is_some_and(|j| leg_clear(seed, j)) {
                continue;
            }
            settled[vi] = true;
            (cost[vi], len[vi]) = (c, l);
            for (w, wt) in net.out_edges(vi) {
                let nc = c + wt;
                if nc < tentative[w as usize] && !settled[w as usize] {
                    tentative[w as usize] = nc;
                    heap.push(Reverse((OrdF64(nc), w, OrdF64(l + wt), none)));
                }
            }
        }
        let m = f.min(1.0);
        // The stretch of each road the start joins (u32::MAX: none), for the along test.
        let stretch: Vec<u32> = joins.starts.iter().map(|j| j.map_or(u32::MAX, |j| j.k as u32)).collect();
        targets
            .iter()
            .map(|t| {
                t.cone.as_ref()?;
                // The cheapest exit that may end a route, its leg checked; the next if blocked.
                let mut best = None;
                let key = |c: &(f64, f64, u32)| (OrdF64(c.0), OrdF64(c.1), c.2);
                loop {
                    let pick = t
                        .kept
                        .iter()
                        .filter(|e| {
                            cost[e.0 as usize].is_finite() && t.legs[e.3 as usize].load(Ordering::Relaxed) != BLOCKED
                        })
                        .map(|&(x, c, l, i)| (cost[x as usize] + c, len[x as usize] + l, i))
                        .min_by_key(key);
                    let Some(c) = pick else { break };
                    if self.target_leg_clear(t, c.2 as usize) {
                        best = Some((c.0, c.1));
                        break;
                    }
                }
                // Along one stretch from the start's join to the target's: that costs at least
                // m (l_s + a + l_t) + (f - m)(l_s + l_t) >= m |s t| + (f - m) l_t, so the joins
                // are tried nearest first up to there.
                let base = m * dist(s, t.point);
                let bound = |b: &Option<(f64, f64)>| b.map_or(f64::INFINITY, |b| b.0);
                for (i, &(r, gj, lt)) in t.joins.iter().enumerate() {
                    if base + (f - m) * lt >= bound(&best) {
                        break;
                    }
                    // Only a join on the very stretch of the start's join can be reached along it.
                    if stretch[r] != gj.k as u32 {
                        continue;
                    }
                    let Some(j) = joins.starts[r] else { continue };
                    let Some(a) = along(net, r, j, gj) else { continue };
                    let ls = dist(s, j.p);
                    let c = f * ls + a + f * lt;
                    if c < bound(&best) && leg_clear(r, j) && self.target_leg_clear(t, i) {
                        best = Some((c, ls + a + lt));
                    }
                }
                best.map(|(c, l)| (l, c))
            })
            .collect()
    }

    /// Whether target `t`'s leg from its join `k` is clear; checked once for all rows.
    fn target_leg_clear(&self, t: &RoadTarget, k: usize) -> bool {
        let state = t.legs[k].load(Ordering::Relaxed);
        if state != UNKNOWN {
            return state == CLEAR;
        }
        let (Some(cg), (_, j, _)) = (t.cone.as_ref(), t.joins[k]) else { return false };
        let clear = self.leg_to_clear(j.p, t.point, cg);
        t.legs[k].store(if clear { CLEAR } else { BLOCKED }, Ordering::Relaxed);
        clear
    }
}
