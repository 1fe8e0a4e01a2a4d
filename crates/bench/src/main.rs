//! `viaplan-bench MAP.json [--repeat R] [--query-repeat R] [--visibility auto|precomputed|on-demand]
//! [--max-queries N] [--spread N]
//! [--planner obstacle|roads|merged] [--road-queries N]`
//!
//! `--peer-env OUT.json` writes the map as a `peers-env/1` environment for the peer harness and
//! exits: obstacles with holes (which that format cannot hold) are cut into triangles that share
//! edges, which leaves the free space unchanged (zero-width gaps are closed).
//!
//! `--drop-roads` forgets the map's roads; `--random-queries N` replaces its queries by N seeded
//! pairs of points in free space (grown by the vehicle); `--write-map OUT.json` writes the map
//! so changed and exits.
//!
//! `--max-off-road-leg M`: the merged planner's longest inner off-road leg.
//!
//! `--node-joins`: the roads planner prepares the joins of every road node, for queries
//! between road nodes.
//!
//! `--index [--index-memory BYTES]`: the obstacle planner with its index (`"index_bytes"`).
//!
//! `--save OUT.vpp` also writes each preparation as a prepared file (`"saved"`: seconds, bytes);
//! `viaplan-bench - --load OUT.vpp` times loading it `--repeat` times in one process (the
//! median as `"load_s"`, timed as preparation is; the first load, in a fresh process, as
//! `"load_first_s"`) and exits; `viaplan-bench MAP.json --load OUT.vpp` also times the map's
//! queries on the loaded planner (`--max-queries` and `--spread` choose them as they do for a
//! preparation).
//!
//! `--road-vertex-queries N`: N seeded pairs exactly on road vertices instead.
//!
//! `--road-queries N` replaces the map's queries by N start/goal pairs drawn (with a fixed
//! seed) from the road points, each moved 3 units off its road.
//!
//! Prepares the obstacle planner `R` times (median), times every query `R` times (median per
//! query), and prints one JSON object: sizes, preprocessing seconds (the median, and every
//! run's as `"preprocess_s_all"`), median and p95 query seconds, peak resident memory and the
//! lengths. Run it in release, one map per process (the
//! peak memory is the process's). `cargo xtask bench` runs it on the fixtures.

use anyhow::{Context, Result, bail};
use serde_json::json;
use std::time::Instant;
use viaplan_map::Map;
use viaplan_map::Query;
use viaplan_planner::{Planner, PlannerOptions, Prepared, PreparedPlanner, Visibility};

/// The median as the peer harness takes it (Python's `statistics.median`: the mean of the two
/// middle values of an even count), so that both sides of a ratio are the same measure.
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// The 95th percentile as the peer harness takes it (`pctl` in `run_peer.py`: linear
/// interpolation between the two nearest ranks).
fn p95(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let k = (v.len() - 1) as f64 * 0.95;
    let f = k.floor() as usize;
    let c = (f + 1).min(v.len() - 1);
    v[f] + (v[c] - v[f]) * (k - f as f64)
}

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(-1.0, |kb| kb / 1024.0)
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        // The options are this file's module documentation.
        println!(
            "{}",
            include_str!("main.rs")
                .lines()
                .take_while(|l| l.starts_with("//!"))
                .map(|l| l.trim_start_matches("//!").strip_prefix(' ').unwrap_or(""))
                .collect::<Vec<_>>()
                .join("\n")
        );
        return Ok(());
    }
    let Some(path) = args.first() else {
        bail!("usage: viaplan-bench MAP.json [--repeat R] [--visibility V] [--max-queries N]")
    };
    let opt = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1));
    let repeat: usize = opt("--repeat").map_or(Ok(3), |s| s.parse()).context("--repeat")?;
    let query_repeat: usize = opt("--query-repeat").map_or(Ok(repeat), |s| s.parse()).context("--query-repeat")?;
    let visibility = match opt("--visibility").map(String::as_str) {
        None | Some("auto") => Visibility::Auto,
        Some("precomputed") => Visibility::Precomputed,
        Some("on-demand") => Visibility::OnDemand,
        Some(other) => bail!("unknown visibility {other}"),
    };
    if let Some(file) = opt("--load") {
        // Loading a prepared file `--repeat` times in this process, timed as preparation is
        // (the median), and the first load alone (a fresh process: cold code and file pages).
        let mut loads = Vec::new();
        let mut prepared = None;
        for _ in 0..repeat.max(1) {
            let t0 = Instant::now();
            let p = Prepared::read(file)?;
            loads.push(t0.elapsed().as_secs_f64());
            prepared = Some(p);
        }
        let prepared = prepared.context("no load")?;
        let first_s = loads[0];
        let mut out = json!({
            "load_s": median(&mut loads),
            "load_first_s": first_s,
            "planner": prepared.planner.name(),
            "peak_rss_mb": peak_rss_mb(),
        });
        // With a map instead of `-`: its queries on the loaded planner, timed as below.
        if path != "-" {
            let queries = chosen(Map::from_path(path)?.queries, opt("--max-queries"), opt("--spread"))?;
            let (mut per_query, lengths, _) = time_queries(&prepared.planner, &queries, query_repeat)?;
            out["query_median_s"] = json!(median(&mut per_query.clone()));
            out["query_p95_s"] = json!(p95(&mut per_query));
            out["lengths"] = json!(lengths);
        }
        println!("{out}");
        return Ok(());
    }
    let mut map = Map::from_path(path)?;
    map.queries = chosen(std::mem::take(&mut map.queries), opt("--max-queries"), opt("--spread"))?;
    if let Some(n) = opt("--road-vertex-queries") {
        // N seeded pairs of road vertices, exactly on them (what a contraction hierarchy of the
        // roads alone can answer too).
        let n: usize = n.parse().context("--road-vertex-queries")?;
        map.queries = road_pairs(&map, n, 0x9e37_79b9_7f4a_7c15, 0.0)?;
    }
    if let Some(n) = opt("--road-queries") {
        let n: usize = n.parse().context("--road-queries")?;
        map.queries = road_pairs(&map, n, 0x2545_f491_4f6c_dd1d, 3.0)?;
    }
    if args.iter().any(|a| a == "--drop-roads") {
        map.roads.clear();
        map.restrictions.clear();
    }
    if let Some(n) = opt("--random-queries") {
        map.queries = random_free_queries(&map, n.parse().context("--random-queries")?)?;
    }
    if let Some(out) = opt("--write-map") {
        map.write(out)?;
        return Ok(());
    }
    if let Some(out) = opt("--peer-env") {
        return write_peer_env(&map, out);
    }
    let name = opt("--planner").map_or("obstacle", String::as_str);
    let mut options = PlannerOptions::default();
    options.obstacle.visibility = visibility;
    options.obstacle.index = args.iter().any(|a| a == "--index");
    if let Some(m) = opt("--index-memory") {
        options.obstacle.index_memory = Some(m.parse().context("--index-memory (bytes)")?);
    }
    if args.iter().any(|a| a == "--node-joins") {
        options.roads.node_joins = true;
    }
    if let Some(m) = opt("--max-off-road-leg") {
        options.roads.max_off_road_leg = Some(m.parse().context("--max-off-road-leg")?);
    }
    let mut prep = Vec::new();
    let mut planner = None;
    let mut saved = serde_json::Value::Null;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        let p = match opt("--save") {
            // Prepared for saving: the same preparation, kept with its map.
            Some(out) => {
                let prepared = Prepared::new(map.clone(), name, &options)?;
                prep.push(t0.elapsed().as_secs_f64());
                let t1 = Instant::now();
                prepared.write(out)?;
                let bytes = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
                saved = json!({"save_s": t1.elapsed().as_secs_f64(), "file_bytes": bytes});
                prepared.planner
            }
            None => {
                let p = PreparedPlanner::new(name, &map, &options)?;
                prep.push(t0.elapsed().as_secs_f64());
                p
            }
        };
        planner = Some(p);
    }
    let planner = planner.context("no planner")?;
    let index_bytes = match &planner {
        PreparedPlanner::Obstacle(o) => o.index_bytes(),
        _ => None,
    };
    let (mut per_query, lengths, mut expanded) = time_queries(&planner, &map.queries, query_repeat)?;
    let vertices: usize = map
        .obstacles
        .iter()
        .map(|o| o.polygon.exterior().0.len() - 1 + o.polygon.interiors().iter().map(|h| h.0.len() - 1).sum::<usize>())
        .sum();
    let out = json!({
        "map": path,
        "vertices": vertices,
        "obstacles": map.obstacles.len(),
        "planner": planner.name(),
        "roads": map.roads.len(),
        "nodes": planner.scene().nodes.len(),
        "edges": planner.scene().graph.map(|g| g.edge_count()),
        "ok": lengths.iter().filter(|l| l.is_some()).count(),
        "queries": map.queries.len(),
        "preprocess_s_all": prep.clone(),
        "preprocess_s": median(&mut prep),
        "query_median_s": median(&mut per_query.clone()),
        "query_p95_s": p95(&mut per_query),
        "expanded_median": median(&mut expanded),
        "peak_rss_mb": peak_rss_mb(),
        "lengths": lengths,
        "saved": saved,
        "index_bytes": index_bytes,
    });
    println!("{out}");
    Ok(())
}

/// The queries `--max-queries N` (the first N) and `--spread N` (N evenly spaced over the list:
/// Moving AI scenarios grow longer down the file) keep, for a fresh preparation and a loaded
/// file alike.
fn chosen(mut queries: Vec<Query>, max: Option<&String>, spread: Option<&String>) -> Result<Vec<Query>> {
    if let Some(n) = max {
        queries.truncate(n.parse().context("--max-queries")?);
    }
    if let Some(n) = spread {
        let n: usize = n.parse().context("--spread")?;
        if !queries.is_empty() {
            let k = n.min(queries.len());
            queries = (0..k).map(|i| queries[i * queries.len() / k]).collect();
        }
    }
    Ok(queries)
}

/// Each query planned `repeat` times: the median time of each, its length and the nodes its
/// search expanded.
type Timed = (Vec<f64>, Vec<Option<f64>>, Vec<f64>);
fn time_queries(planner: &dyn Planner, queries: &[Query], repeat: usize) -> Result<Timed> {
    let (mut per_query, mut lengths, mut expanded) = (Vec::new(), Vec::new(), Vec::new());
    for q in queries {
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..repeat.max(1) {
            let t0 = Instant::now();
            let r = planner.plan(q);
            times.push(t0.elapsed().as_secs_f64());
            last = Some(r);
        }
        let r = last.context("no result")?;
        lengths.push(r.length);
        expanded.push(r.expanded as f64);
        per_query.push(median(&mut times));
    }
    Ok((per_query, lengths, expanded))
}

/// Writes `map` as a `peers-env/1` environment: rings without holes as they are, polygons with
/// holes as the triangles of their ear-cut triangulation (which share edges).
fn write_peer_env(map: &Map, out: &str) -> Result<()> {
    use geo::TriangulateEarcut;
    let ring = |ls: &geo::LineString<f64>| {
        let mut v: Vec<[f64; 2]> = ls.0.iter().map(|c| [c.x, c.y]).collect();
        if v.len() > 1 && v.first() == v.last() {
            v.pop();
        }
        v
    };
    let mut obstacles: Vec<Vec<[f64; 2]>> = Vec::new();
    for o in &map.obstacles {
        if o.polygon.interiors().is_empty() {
            obstacles.push(ring(o.polygon.exterior()));
        } else {
            for t in o.polygon.earcut_triangles() {
                obstacles.push(vec![[t.v1().x, t.v1().y], [t.v2().x, t.v2().y], [t.v3().x, t.v3().y]]);
            }
        }
    }
    let queries: Vec<_> =
        map.queries.iter().map(|q| json!({"start": [q.start.x, q.start.y], "goal": [q.goal.x, q.goal.y]})).collect();
    let env = json!({
        "format": "peers-env/1",
        "boundary": map.boundary.as_ref().map(|b| ring(b.exterior())),
        "obstacles": obstacles,
        "queries": queries,
    });
    std::fs::write(out, env.to_string()).with_context(|| format!("writing {out}"))?;
    Ok(())
}

/// `n` seeded queries between points drawn uniformly in the map's box that lie in free space
/// (obstacles grown by the vehicle's scaling width) and not within 1 unit of an obstacle edge.
fn random_free_queries(map: &Map, n: usize) -> Result<Vec<Query>> {
    let rs = map.vehicle.map_or(0.0, |v| v.scaling_width);
    let polys: Vec<_> = map.obstacles.iter().map(|o| o.polygon.clone()).collect();
    let cs = viaplan_geom::ConfigSpace::new(&polys, map.boundary.as_ref(), rs)?;
    let Some(bbox) = cs.free.bbox() else { bail!("--random-queries needs a map with obstacles") };
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut unit = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut points = Vec::new();
    let mut tries = 0usize;
    while points.len() < 2 * n && tries < 1000 * (n + 1) {
        tries += 1;
        let p = geo::Coord { x: bbox.min().x + unit() * bbox.width(), y: bbox.min().y + unit() * bbox.height() };
        let clear = cs.free.edges_by_distance(p).next().is_none_or(|(_, d2)| d2 > 1.0);
        if clear && cs.free.point_free(p) {
            points.push(p);
        }
    }
    if points.len() < 2 * n {
        bail!("found only {} free points for {n} queries", points.len());
    }
    Ok(points.chunks(2).map(|c| Query::new([c[0].x, c[0].y], [c[1].x, c[1].y])).collect())
}

/// `n` queries between seeded road points, moved `off` units east of them.
fn road_pairs(map: &Map, n: usize, mut seed: u64, off: f64) -> Result<Vec<Query>> {
    let pts: Vec<_> = map.roads.iter().flat_map(|r| r.points.iter().copied()).collect();
    if pts.is_empty() {
        bail!("road queries need a map with roads");
    }
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        pts[(seed % pts.len() as u64) as usize]
    };
    Ok((0..n)
        .map(|_| {
            let (a, b) = (next(), next());
            Query::new([a.x + off, a.y], [b.x + off, b.y])
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::{median, p95};

    /// The same figures as the peer harness's `statistics.median` and `pctl(xs, 0.95)`.
    #[test]
    fn median_and_p95_are_the_peer_harness_measures() {
        assert_eq!(median(&mut [3.0, 1.0, 4.0, 2.0]), 2.5);
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        let mut xs: Vec<f64> = (0..20).rev().map(f64::from).collect();
        assert!((p95(&mut xs) - 18.05).abs() < 1e-12);
        assert_eq!(p95(&mut [7.0]), 7.0);
        assert!(median(&mut []).is_nan());
    }
}
