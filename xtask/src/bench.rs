//! `cargo xtask bench`: viaplan on the benchmark fixtures and aurora, and, where the peer
//! harness of `../shared/peers` is installed (`$PEERS_HOME`, default `~/.cache/peers`), the
//! peers on the same files, in one table. Times are medians on this machine; nothing asserts a
//! time.

use crate::run;
use anyhow::{Context, Result};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

struct Row {
    who: String,
    env: String,
    vertices: String,
    prep: String,
    median: String,
    p95: String,
    rss: String,
    note: String,
}

fn secs(v: Option<f64>) -> String {
    match v {
        None => "-".into(),
        Some(s) if s < 1e-3 => format!("{:.1} us", s * 1e6),
        Some(s) if s < 1.0 => format!("{:.2} ms", s * 1e3),
        Some(s) => format!("{s:.2} s"),
    }
}

fn json_of(out: &[u8]) -> Result<Value> {
    Ok(serde_json::from_str(std::str::from_utf8(out)?.trim().lines().last().unwrap_or("{}"))?)
}

fn num(v: &Value, k: &str) -> Option<f64> {
    v.get(k).and_then(Value::as_f64)
}

/// Runs one `viaplan-bench` process; its JSON, or `None` (with its error printed) if it failed.
fn viaplan_bench(mut cmd: Command) -> Result<Option<Value>> {
    eprintln!("$ {cmd:?}");
    let out = cmd.output().context("viaplan-bench")?;
    if !out.status.success() {
        eprintln!("{}", String::from_utf8_lossy(&out.stderr));
        return Ok(None);
    }
    json_of(&out.stdout).map(Some)
}

/// A table row from a `viaplan-bench` result.
fn row(who: &str, env: &str, vertices: String, v: &Value, note: String) -> Row {
    Row {
        who: who.into(),
        env: env.into(),
        vertices,
        prep: secs(num(v, "preprocess_s")),
        median: secs(num(v, "query_median_s")),
        p95: secs(num(v, "query_p95_s")),
        rss: num(v, "peak_rss_mb").map_or("-".into(), |x| format!("{x:.0} MB")),
        note,
    }
}

pub(crate) fn bench(root: &Path, args: &[String]) -> Result<()> {
    let quick = args.iter().any(|a| a == "--quick");
    let full = args.iter().any(|a| a == "--full");
    let no_peers = args.iter().any(|a| a == "--no-peers");
    let mut cargo = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    run(cargo.current_dir(root).args(["build", "--quiet", "--release", "-p", "viaplan-bench", "-p", "viaplan-cli"]))?;
    let bin = root.join("target/release");
    let tmp = root.join("target/bench");
    std::fs::create_dir_all(&tmp)?;
    // Aurora as a map file (with its 2,990 queries; the bench uses a sample).
    let aurora = tmp.join("aurora.json");
    run(Command::new(bin.join("viaplan"))
        .args(["import", "movingai"])
        .arg(root.join("fixtures/movingai/aurora.map"))
        .arg("--scen")
        .arg(root.join("fixtures/movingai/aurora.scen"))
        .arg("--out")
        .arg(&aurora))?;
    for osm in ["monaco", "andorra"] {
        run(Command::new(bin.join("viaplan"))
            .args(["import", "osm"])
            .arg(root.join(format!("fixtures/osm/{osm}.osm.pbf")))
            .arg("--out")
            .arg(tmp.join(format!("{osm}.json"))))?;
    }
    let mut rows = Vec::new();
    // Roads and merged planners: Monaco, Andorra and the synthetic city (25,000 buildings).
    let city = tmp.join("city.json");
    std::fs::write(&city, crate::maps::city(50).to_string())?;
    if args.iter().any(|a| a == "--prepared") {
        // Only the prepared-files table (on the maps generated so far).
        let car_v1000 = tmp.join("car_v1000.json");
        car_map(&root.join("fixtures/bench/v1000.json"), &car_v1000)?;
        let table = prepared_table(root, &bin, &tmp, &aurora, &car_v1000, quick)?;
        println!("{table}");
        return Ok(());
    }
    let fastpaths = std::env::var("PEERS_HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from(std::env::var("HOME").unwrap_or_default()).join(".cache/peers"))
        .join("target/release/fastpaths_runner");
    let mut roads_table = String::from(
        "| planner | map | queries | prepare | median | p95 | peak RSS | CH (fast_paths) median | ratio | notes |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (name, map) in
        [("monaco", tmp.join("monaco.json")), ("andorra", tmp.join("andorra.json")), ("city", city.clone())]
    {
        // Road-vertex pairs (what the CH answers too), then points 3 m off the roads.
        let vq = tmp.join(format!("{name}.vertex-queries.json"));
        run(Command::new(bin.join("viaplan-bench"))
            .arg(&map)
            .args(["--road-vertex-queries", "100", "--write-map"])
            .arg(&vq))?;
        let mut cmd = Command::new(bin.join("viaplan-bench"));
        cmd.arg(&vq).args(["--planner", "roads", "--repeat", "3"]);
        // The same pairs with the joins of every road node prepared (`--node-joins`), saved so
        // that their queries can be timed again from the file.
        let joined_file = tmp.join(format!("{name}.node-joins.vpp"));
        let mut joined = Command::new(bin.join("viaplan-bench"));
        joined.arg(&vq).args(["--planner", "roads", "--repeat", "1", "--query-repeat", "3", "--node-joins", "--save"]);
        joined.arg(&joined_file);
        let fastpaths_run = || {
            if no_peers || !fastpaths.exists() {
                return None;
            }
            eprintln!("$ {} {}", fastpaths.display(), vq.display());
            Command::new(&fastpaths)
                .arg(&vq)
                .arg("5")
                .output()
                .ok()
                .filter(|o| o.status.success())
                .and_then(|o| json_of(&o.stdout).ok())
        };
        let fp = fastpaths_run();
        let median_of = |v: &Value| {
            v.get("query_s").and_then(Value::as_array).map(|q| {
                let mut q: Vec<f64> = q.iter().filter_map(Value::as_f64).collect();
                q.sort_by(f64::total_cmp);
                // As viaplan-bench and the peer harness take it: the mean of the two middle
                // values of an even count.
                let n = q.len();
                match n {
                    0 => f64::NAN,
                    n if n % 2 == 1 => q[n / 2],
                    n => (q[n / 2 - 1] + q[n / 2]) / 2.0,
                }
            })
        };
        let mut fp_median = fp.as_ref().and_then(median_of);
        let plain = viaplan_bench(cmd)?;
        let mut joined_row = viaplan_bench(joined)?;
        let mut rounds = Vec::new();
        if let Some(v) = joined_row.as_mut() {
            // This machine's speed drifts within minutes (the same fast_paths run gave 12.6 us
            // and 23 us a minute apart): three more rounds of fast_paths and of these queries
            // from the saved file, one after the other, and the fastest median of each.
            rounds.push(num(v, "query_median_s"));
            for _ in 0..3 {
                if let Some(m) = fastpaths_run().as_ref().and_then(median_of) {
                    fp_median = Some(fp_median.map_or(m, |b: f64| b.min(m)));
                }
                let mut again = Command::new(bin.join("viaplan-bench"));
                again.arg(&vq).arg("--load").arg(&joined_file).args(["--repeat", "1", "--query-repeat", "3"]);
                if let Some(w) = viaplan_bench(again)? {
                    rounds.push(num(&w, "query_median_s"));
                    if num(&w, "query_median_s") < num(v, "query_median_s") {
                        v["query_median_s"] = w["query_median_s"].clone();
                        v["query_p95_s"] = w["query_p95_s"].clone();
                    }
                }
            }
        }
        // A row timed against the CH on the same pairs.
        let ch_row = |label: &str, queries: &str, v: &Value, note: String| {
            let ratio = match (num(v, "query_median_s"), fp_median) {
                (Some(a), Some(b)) if b > 0.0 && a / b < 10.0 => format!("{:.1}x", a / b),
                (Some(a), Some(b)) if b > 0.0 => format!("{:.0}x", a / b),
                _ => "-".into(),
            };
            format!(
                "| {label} | {name} | {queries} | {} | {} | {} | {} | {} | {ratio} | {note} |\n",
                secs(num(v, "preprocess_s")),
                secs(num(v, "query_median_s")),
                secs(num(v, "query_p95_s")),
                num(v, "peak_rss_mb").map_or("-".into(), |x| format!("{x:.0} MB")),
                secs(fp_median),
            )
        };
        if let Some(v) = plain {
            let note = format!(
                "{} road nodes; CH prepare {}; fast_paths: the fastest of 4 runs",
                num(&v, "nodes").unwrap_or(0.0),
                secs(fp.as_ref().and_then(|v| num(v, "preprocess_s")))
            );
            roads_table += &ch_row("viaplan roads", "100 road-vertex pairs", &v, note);
        }
        if let Some(v) = joined_row {
            let rounds: Vec<String> = rounds.into_iter().map(secs).collect();
            let note = format!(
                "joins of every road node prepared; the fastest of 4 rounds alternating with fast_paths ({})",
                rounds.join(", ")
            );
            roads_table += &ch_row("viaplan roads, `--node-joins`", "the same 100 road-vertex pairs", &v, note);
        }
        let mut cmd = Command::new(bin.join("viaplan-bench"));
        cmd.arg(&map).args(["--planner", "roads", "--road-queries", "100", "--repeat", "3"]);
        if let Some(v) = viaplan_bench(cmd)? {
            roads_table += &format!(
                "| viaplan roads | {name} | 100 pairs 3 m off the roads | {} | {} | {} | {} | - | - | {} of 100 ok |\n",
                secs(num(&v, "preprocess_s")),
                secs(num(&v, "query_median_s")),
                secs(num(&v, "query_p95_s")),
                num(&v, "peak_rss_mb").map_or("-".into(), |x| format!("{x:.0} MB")),
                num(&v, "ok").unwrap_or(0.0),
            );
        }
        if !quick {
            // Merged routes between seeded points in open ground.
            let mq = tmp.join(format!("{name}.merged-queries.json"));
            run(Command::new(bin.join("viaplan-bench"))
                .arg(&map)
                .args(["--random-queries", "8", "--write-map"])
                .arg(&mq))?;
            let mut cmd = Command::new(bin.join("viaplan-bench"));
            cmd.arg(&mq).args(["--planner", "merged", "--repeat", "1", "--max-off-road-leg", "150"]);
            if let Some(v) = viaplan_bench(cmd)? {
                roads_table += &format!(
                    "| viaplan merged | {name} | 8 seeded open-ground pairs | {} | {} | {} | {} | - | - | {} of 8 ok, {} expanded (median); inner off-road legs up to 150 m |\n",
                    secs(num(&v, "preprocess_s")),
                    secs(num(&v, "query_median_s")),
                    secs(num(&v, "query_p95_s")),
                    num(&v, "peak_rss_mb").map_or("-".into(), |x| format!("{x:.0} MB")),
                    num(&v, "ok").unwrap_or(0.0),
                    num(&v, "expanded_median").unwrap_or(0.0),
                );
            }
        }
    }
    if args.iter().any(|a| a == "--roads") {
        // Only the roads and merged table.
        println!("{roads_table}");
        return Ok(());
    }
    // Car-like queries: the parking fixture (a reverse park into a 9 m kerbside gap, a mixed-gear
    // park from behind the gap, a forward nose-in bay), and the v1000 map with a 8 x 4 car of
    // omroc 10 between its 50 query points, headings and gears varied.
    let mut cmd = Command::new(bin.join("viaplan-bench"));
    cmd.arg(root.join("fixtures/parking.json")).args(["--planner", "car", "--repeat", "20"]);
    if let Some(v) = viaplan_bench(cmd)? {
        let lengths: Vec<String> = v
            .get("lengths")
            .and_then(Value::as_array)
            .map(|l| l.iter().map(|x| x.as_f64().map_or("-".into(), |x| format!("{x:.2}"))).collect())
            .unwrap_or_default();
        let note = format!(
            "{} of {} ok, lengths {} (deterministic, footprint swept exactly)",
            num(&v, "ok").unwrap_or(0.0),
            num(&v, "queries").unwrap_or(0.0),
            lengths.join(" / ")
        );
        rows.push(row(
            "viaplan car",
            "parking",
            num(&v, "vertices").map_or("-".into(), |x| format!("{x:.0}")),
            &v,
            note,
        ));
    }
    let car_v1000 = tmp.join("car_v1000.json");
    car_map(&root.join("fixtures/bench/v1000.json"), &car_v1000)?;
    let mut cmd = Command::new(bin.join("viaplan-bench"));
    cmd.arg(&car_v1000).args(["--planner", "car", "--repeat", "3"]);
    if let Some(v) = viaplan_bench(cmd)? {
        let note = format!(
            "{} of {} ok (the rest: start or goal footprint not free, or no drive), 8 x 4 car, omroc 10",
            num(&v, "ok").unwrap_or(0.0),
            num(&v, "queries").unwrap_or(0.0)
        );
        rows.push(row("viaplan car", "v1000", "1000".into(), &v, note));
    }
    let peers_home = std::env::var("PEERS_HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from(std::env::var("HOME").unwrap_or_default()).join(".cache/peers"));
    let py = peers_home.join("venv/bin/python");
    let harness = root.join("../shared/peers/run_peer.py");
    let peers = !no_peers && py.exists() && harness.exists();
    if !no_peers && !peers {
        eprintln!("peers not installed ({} missing): run ../shared/peers/setup.sh to compare", py.display());
    }
    let peer = |name: &str, env: &Path, out: &Path, repeat: &str| -> Result<Option<Value>> {
        let mut cmd = Command::new(&py);
        cmd.arg(&harness).arg(name).arg(env).arg("-o").arg(out).args(["--no-paths", "--repeat", repeat]);
        cmd.args(["--time-limit", "900"]).env("PEERS_HOME", &peers_home);
        eprintln!("$ {cmd:?}");
        if !cmd.status().map(|s| s.success()).unwrap_or(false) {
            return Ok(None);
        }
        Ok(Some(serde_json::from_str(&std::fs::read_to_string(out)?)?))
    };
    // extremitypathfinder, through Python, on the smallest map only (> 300 s at 10,000).
    if peers {
        let env = root.join("fixtures/bench/v1000.json");
        if let Some(v) = peer("extremitypathfinder", &env, &tmp.join("v1000.extremitypathfinder.json"), "3")? {
            rows.push(Row {
                who: "extremitypathfinder".into(),
                env: "v1000".into(),
                vertices: num(&v, "n_vertices").map_or("-".into(), |x| format!("{x:.0}")),
                prep: secs(num(&v, "preprocess_s")),
                median: secs(v.get("query_s").and_then(|q| num(q, "median"))),
                p95: secs(v.get("query_s").and_then(|q| num(q, "p95"))),
                rss: num(&v, "peak_rss_mb").map_or("-".into(), |x| format!("{x:.0} MB")),
                note: "not run above 1,000 vertices: > 300 s to preprocess at 10,000 (peers/README.md)".into(),
            });
        }
    }
    let obstacle = obstacle_table(root, &bin, &tmp, &aurora, quick, full, peers.then_some(&peer))?;
    // Distance matrices through `viaplan matrix` (wall time, preparation included): 1,000 x
    // 1,000 on aurora and between points 3 m off Monaco's roads (one search per source).
    let monaco_points = tmp.join("monaco.matrix-queries.json");
    run(Command::new(bin.join("viaplan-bench"))
        .arg(tmp.join("monaco.json"))
        .args(["--road-queries", "2000", "--write-map"])
        .arg(&monaco_points))?;
    for (name, map, planner, n) in
        [("aurora", aurora.clone(), "obstacle", 1000usize), ("monaco roads", monaco_points, "roads", 1000)]
    {
        let m: Value = serde_json::from_str(&std::fs::read_to_string(&map)?)?;
        let qs = m["queries"].as_array().cloned().unwrap_or_default();
        let pick = |k: usize, key: &str| -> Vec<Value> {
            qs.iter().skip(k).step_by(2).take(n).map(|q| q[key].clone()).collect()
        };
        let (s, t) = (tmp.join("matrix_sources.json"), tmp.join("matrix_targets.json"));
        let (sv, tv) = (pick(0, "start"), pick(1, "goal"));
        std::fs::write(&s, Value::Array(sv.clone()).to_string())?;
        std::fs::write(&t, Value::Array(tv.clone()).to_string())?;
        let t0 = std::time::Instant::now();
        let ok = Command::new(bin.join("viaplan"))
            .arg("matrix")
            .arg(&map)
            .args(["--planner", planner, "--sources"])
            .arg(&s)
            .arg("--targets")
            .arg(&t)
            .arg("--out")
            .arg(tmp.join("matrix.csv"))
            .status()
            .is_ok_and(|x| x.success());
        if ok {
            rows.push(Row {
                who: format!("viaplan matrix ({planner})"),
                env: name.into(),
                vertices: "-".into(),
                prep: "-".into(),
                median: secs(Some(t0.elapsed().as_secs_f64())),
                p95: "-".into(),
                rss: "-".into(),
                note: format!(
                    "{} x {} pairs, wall time with preparation, CSV written as rows finish",
                    sv.len(),
                    tv.len()
                ),
            });
        }
    }
    // The Python package: per-call overhead over the Rust planner and plan_many throughput on
    // v1000, with extremitypathfinder in the same Python (the peers' venv) when it is there.
    let bench_py = root.join("xtask/peers/python_bench.py");
    let python = if py.exists() { py.clone() } else { crate::python_venv()?.join("bin/python") };
    let installed = Command::new(&python)
        .args(["-m", "pip", "install", "--quiet", "./python[numpy]"])
        .current_dir(root)
        .status()
        .is_ok_and(|s| s.success());
    if installed {
        let out =
            Command::new(&python).arg(&bench_py).arg(root.join("fixtures/bench/v1000.json")).current_dir(&tmp).output();
        if let Ok(out) = out
            && out.status.success()
        {
            let v = json_of(&out.stdout)?;
            rows.push(Row {
                who: "viaplan (Python package)".into(),
                env: "v1000".into(),
                vertices: "1000".into(),
                prep: "-".into(),
                median: secs(num(&v, "plan_median_s")),
                p95: "-".into(),
                rss: "-".into(),
                note: format!(
                    "Python call overhead {} per query (median); plan_many {:.0} queries/s; extremitypathfinder in the same Python: {} to prepare, {} per query, {:.0} queries/s",
                    secs(num(&v, "python_call_overhead_median_s")),
                    num(&v, "plan_many_per_s").unwrap_or(0.0),
                    secs(num(&v, "extremitypathfinder_prepare_s")),
                    secs(num(&v, "extremitypathfinder_plan_median_s")),
                    num(&v, "extremitypathfinder_per_s").unwrap_or(0.0),
                ),
            });
        }
    }
    // OMPL's Reeds-Shepp RRTConnect on the parking fixture, 20 seeded runs per query.
    let has_ompl = py.exists()
        && Command::new(&py).args(["-c", "import ompl, shapely"]).output().is_ok_and(|o| o.status.success());
    if !no_peers && has_ompl {
        let mut cmd = Command::new(&py);
        cmd.arg(root.join("xtask/peers/ompl_car.py")).arg(root.join("fixtures/parking.json")).args(["--seeds", "20"]);
        eprintln!("$ {cmd:?}");
        if let Ok(out) = cmd.output()
            && out.status.success()
        {
            let v = json_of(&out.stdout)?;
            let per: Vec<String> = v
                .get("per_query")
                .and_then(Value::as_array)
                .map(|q| {
                    q.iter()
                        .map(|q| {
                            format!(
                                "{:.1}-{:.1}",
                                num(q, "length_min").unwrap_or(0.0),
                                num(q, "length_max").unwrap_or(0.0)
                            )
                        })
                        .collect()
                })
                .unwrap_or_default();
            rows.push(Row {
                who: "ompl RRTConnect (Reeds-Shepp, Python checker)".into(),
                env: "parking".into(),
                vertices: "16".into(),
                prep: "-".into(),
                median: secs(num(&v, "query_median_s")),
                p95: secs(num(&v, "query_p95_s")),
                rss: "-".into(),
                note: format!(
                    "{} of {} solved; lengths per query {}; {} clip an obstacle between checks",
                    num(&v, "solved").unwrap_or(0.0),
                    num(&v, "runs").unwrap_or(0.0),
                    per.join(" / "),
                    num(&v, "clipped").unwrap_or(0.0)
                ),
            });
        }
    } else if !no_peers && py.exists() {
        eprintln!("OMPL not in the peers' venv: {} -m pip install ompl shapely", py.display());
    }
    let mut table = String::from(
        "| planner | map | vertices | preprocess | query median | query p95 | peak RSS | notes |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in &rows {
        table += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.who, r.env, r.vertices, r.prep, r.median, r.p95, r.rss, r.note
        );
    }
    let prepared = prepared_table(root, &bin, &tmp, &aurora, &car_v1000, quick)?;
    let table = format!("{obstacle}\n{roads_table}\n{table}\n{prepared}");
    println!("{table}");
    std::fs::write(tmp.join("bench.md"), &table)?;
    eprintln!("table written to {}", tmp.join("bench.md").display());
    Ok(())
}

/// A car-like variant of an obstacle map: an 8 x 4 steered vehicle (omroc 10, rs 3, rear axle
/// 1.5 ahead of its rear), and the map's queries with headings and gears cycling.
fn car_map(from: &Path, to: &Path) -> Result<()> {
    let mut m: Value = serde_json::from_str(&std::fs::read_to_string(from)?)?;
    m["vehicle"] = serde_json::json!({"kind": "steered", "width": 4.0, "length": 8.0, "min_turning_radius": 10.0,
        "scaling_width": 3.0, "rear_overhang": 1.5});
    if let Some(qs) = m.get_mut("queries").and_then(Value::as_array_mut) {
        for (i, q) in qs.iter_mut().enumerate() {
            q["start_heading"] = ((i * 37) % 360).into();
            q["goal_heading"] = ((i * 71) % 360).into();
            q["direction"] = ["forward", "reverse", "mixed"][i % 3].into();
        }
    }
    std::fs::write(to, serde_json::to_string(&m)?)?;
    Ok(())
}

/// A generated benchmark map: its name and the Moving AI files written for it.
pub(crate) struct GeneratedMap {
    pub(crate) name: String,
    pub(crate) map: PathBuf,
    pub(crate) scen: PathBuf,
}

/// Writes the seeded benchmark grids into `dir`: random 512 x 512 grids at 10%, 20% and 40%
/// blocked, a 200 x 200-room maze (601 x 601 cells), and with `full` a 1448 x 1448 random grid
/// at 20% (about a million obstacle vertices). Each with 40 queries.
pub(crate) fn write_maps(dir: &Path, full: bool) -> Result<Vec<GeneratedMap>> {
    use crate::maps::Grid;
    std::fs::create_dir_all(dir)?;
    let mut specs: Vec<(String, Grid)> = vec![
        ("random512-10".into(), Grid::random(512, 512, 0.10, 10)),
        ("random512-20".into(), Grid::random(512, 512, 0.20, 20)),
        ("random512-40".into(), Grid::random(512, 512, 0.40, 40)),
        ("maze601".into(), Grid::maze(200, 7)),
    ];
    if full {
        specs.push(("random1448-20".into(), Grid::random(1448, 1448, 0.20, 1448)));
    }
    let mut out = Vec::new();
    for (name, grid) in specs {
        let map = dir.join(format!("{name}.map"));
        let scen = dir.join(format!("{name}.map.scen"));
        std::fs::write(&map, grid.to_movingai())?;
        std::fs::write(&scen, grid.scenarios(&format!("{name}.map"), 40, 1))?;
        eprintln!("wrote {} and {}", map.display(), scen.display());
        out.push(GeneratedMap { name, map, scen });
    }
    Ok(out)
}

/// Runs one peer on an environment file with a repeat count, its result JSON if it ran.
type PeerRun<'a> = dyn Fn(&str, &Path, &Path, &str) -> Result<Option<Value>> + 'a;

/// The obstacle planner against polyanya, map by map: both on the same file (polyanya's copy
/// has obstacles with holes cut into triangles) and the same 40 queries spread over the map's
/// list, in one run. The ratios are viaplan's time over polyanya's.
fn obstacle_table(
    root: &Path,
    bin: &Path,
    tmp: &Path,
    aurora: &Path,
    quick: bool,
    full: bool,
    peer: Option<&PeerRun<'_>>,
) -> Result<String> {
    let mut maps: Vec<(String, PathBuf)> = vec![
        ("v1000".into(), root.join("fixtures/bench/v1000.json")),
        ("v10000".into(), root.join("fixtures/bench/v10000.json")),
    ];
    if !quick {
        maps.push(("v50000".into(), root.join("fixtures/bench/v50000.json")));
        let arena = tmp.join("arena.json");
        run(Command::new(bin.join("viaplan"))
            .args(["import", "movingai"])
            .arg(root.join("fixtures/movingai/arena.map"))
            .arg("--scen")
            .arg(root.join("fixtures/movingai/arena.scen"))
            .arg("--out")
            .arg(&arena))?;
        maps.push(("arena".into(), arena));
        maps.push(("aurora".into(), aurora.to_path_buf()));
        for g in write_maps(tmp, full)? {
            let out = tmp.join(format!("{}.json", g.name));
            run(Command::new(bin.join("viaplan"))
                .args(["import", "movingai"])
                .arg(&g.map)
                .arg("--scen")
                .arg(&g.scen)
                .arg("--out")
                .arg(&out))?;
            maps.push((g.name, out));
        }
        // Monaco's buildings as obstacles (no roads), 40 seeded queries in open ground.
        let monaco = tmp.join("monaco-buildings.json");
        run(Command::new(bin.join("viaplan-bench"))
            .arg(tmp.join("monaco.json"))
            .args(["--drop-roads", "--random-queries", "40", "--write-map"])
            .arg(&monaco))?;
        maps.push(("monaco buildings".into(), monaco));
        if full {
            // Move the million-vertex map to the end.
            if let Some(i) = maps.iter().position(|m| m.0 == "random1448-20") {
                let m = maps.remove(i);
                maps.push(m);
            }
        }
    }
    let mut table = String::from(
        "| map | vertices | viaplan prepare | polyanya prepare | prepare ratio | viaplan median | viaplan p95 | polyanya median | polyanya p95 | query ratio | viaplan RSS | polyanya RSS | notes |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (name, path) in &maps {
        let big = name.starts_with("random") || name.starts_with("maze") || name.starts_with("monaco");
        // Queries of microseconds (the small maps) are timed over 30 rounds on both sides: with 3,
        // this machine's drift moved their medians by half.
        let small = ["v1000", "arena"].contains(&name.as_str());
        let rounds = if small { "30" } else { "3" };
        let env = tmp.join(format!("{}.peers.json", name.replace(' ', "-")));
        if peer.is_some() {
            run(Command::new(bin.join("viaplan-bench")).arg(path).args(["--spread", "40", "--peer-env"]).arg(&env))?;
        }
        // Every map but the million-vertex one alternates three runs of each side and keeps
        // each side's fastest preparation and its fastest run of queries (median and p95 from
        // that run): this machine's speed drifts by up to 2x within minutes, which moved
        // polyanya's arena median between 4.2 and 8.5 us, and one run each had put Monaco's
        // buildings at 3.85x to prepare where two alternating builds gave 2.4x.
        let (mut v, mut p): (Option<Value>, Option<Value>) = (None, None);
        let faster = |best: Option<Value>, new: Option<Value>, median: fn(&Value) -> Option<f64>| {
            let fastest_prep =
                [&best, &new].iter().filter_map(|x| x.as_ref().and_then(|x| num(x, "preprocess_s"))).reduce(f64::min);
            let mut kept = match (&best, &new) {
                (Some(b), Some(n)) if median(n) < median(b) => new,
                (None, _) => new,
                _ => best,
            };
            if let (Some(k), Some(t)) = (kept.as_mut(), fastest_prep) {
                k["preprocess_s"] = Value::from(t);
            }
            kept
        };
        let runs = if name == "random1448-20" { 1 } else { 3 };
        for _ in 0..runs {
            let mut cmd = Command::new(bin.join("viaplan-bench"));
            // As many preparations as polyanya's rounds (its median is over them all): the
            // first preparations of a process run cold (arena's first of 30 took twice the
            // median), so a median of 3 against polyanya's of 30 was not a like comparison.
            let preps = if big {
                "1"
            } else if small {
                rounds
            } else {
                "3"
            };
            cmd.arg(path).args(["--spread", "40", "--repeat", preps, "--query-repeat", rounds]);
            v = faster(v, viaplan_bench(cmd)?, |x| num(x, "query_median_s"));
            if let Some(peer) = peer {
                let out = tmp.join(format!("{}.polyanya.json", name.replace(' ', "-")));
                let got = peer("polyanya", &env, &out, if big { "1" } else { rounds })?;
                p = faster(p, got, |x| x.get("query_s").and_then(|q| num(q, "median")));
            }
        }
        let Some(v) = v else { continue };
        let pp = p.as_ref().and_then(|p| num(p, "preprocess_s"));
        let pm = p.as_ref().and_then(|p| p.get("query_s")).and_then(|q| num(q, "median"));
        let p95 = p.as_ref().and_then(|p| p.get("query_s")).and_then(|q| num(q, "p95"));
        let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) if b > 0.0 => format!("{:.2}x", a / b),
            _ => "-".into(),
        };
        let mb = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.0} MB"));
        // One row: viaplan's figures `x` beside polyanya's, then the notes.
        let row = |label: &str, x: &Value, note: String| {
            format!(
                "| {label} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {note} |\n",
                num(x, "vertices").map_or("-".into(), |x| format!("{x:.0}")),
                secs(num(x, "preprocess_s")),
                secs(pp),
                ratio(num(x, "preprocess_s"), pp),
                secs(num(x, "query_median_s")),
                secs(num(x, "query_p95_s")),
                secs(pm),
                secs(p95),
                ratio(num(x, "query_median_s"), pm),
                mb(num(x, "peak_rss_mb")),
                mb(p.as_ref().and_then(|p| num(p, "peak_rss_mb"))),
            )
        };
        table += &row(
            name,
            &v,
            format!(
                "{} nodes, {} edges, {} of {} ok, {} expanded (median){}",
                num(&v, "nodes").unwrap_or(0.0),
                num(&v, "edges").map_or("on demand".into(), |e| format!("{e:.0}")),
                num(&v, "ok").unwrap_or(0.0),
                num(&v, "queries").unwrap_or(0.0),
                num(&v, "expanded_median").unwrap_or(0.0),
                match (small, runs) {
                    (true, _) => "; each side the fastest of 3 alternating runs of 30 rounds",
                    (false, 3) => "; each side the fastest of 3 alternating runs",
                    _ => "; one run each",
                },
            ),
        );
        // The index (hub labels; v50000's takes minutes to build, its labels 0.6 GiB, and on the
        // grids' hundreds of thousands of corners they would take hours): built once and saved,
        // its queries timed there and in two fresh loads of the file, the fastest run kept (one
        // run had put aurora's median at 328 us where six more of the same build gave
        // 193-206 us).
        if ["v1000", "v10000", "v50000", "arena", "aurora"].contains(&name.as_str()) {
            let file = tmp.join(format!("{name}.index.vpp"));
            let mut cmd = Command::new(bin.join("viaplan-bench"));
            cmd.arg(path)
                .args(["--spread", "40", "--repeat", "1", "--query-repeat", "5", "--index", "--save"])
                .arg(&file);
            if let Some(mut x) = viaplan_bench(cmd)? {
                for _ in 0..2 {
                    let mut cmd = Command::new(bin.join("viaplan-bench"));
                    cmd.arg(path).args(["--spread", "40", "--repeat", "1", "--query-repeat", "5", "--load"]).arg(&file);
                    if let Some(l) = viaplan_bench(cmd)? {
                        let faster = matches!(
                            (num(&l, "query_median_s"), num(&x, "query_median_s")),
                            (Some(a), Some(b)) if a < b
                        );
                        if faster {
                            x["query_median_s"] = l["query_median_s"].clone();
                            x["query_p95_s"] = l["query_p95_s"].clone();
                        }
                    }
                }
                let _ = std::fs::remove_file(&file);
                let mib = num(&x, "index_bytes").unwrap_or(0.0) / (1024.0 * 1024.0);
                let note = format!(
                    "index {mib:.1} MiB (hub labels; its build is most of the preparation); queries: the fastest of the \
                     build's run and two loads of its saved file"
                );
                table += &row(&format!("{name} + index"), &x, note);
            }
        }
    }
    Ok(table)
}

/// Prepared files: preparation (the median of three in one process) against loading the saved
/// file (the median of five in one process, timed the same way), the first load alone (a fresh
/// process, its code and the file's pages cold), and the file's size, for every planner.
fn prepared_table(root: &Path, bin: &Path, tmp: &Path, aurora: &Path, car: &Path, quick: bool) -> Result<String> {
    let mut table = String::from(
        "| map | planner | prepare | save | file | load | prepare / load | first load (fresh process) |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    let fixture = |f: &str| root.join("fixtures/bench").join(f);
    let mut cases: Vec<(&str, PathBuf, &str, Vec<&str>)> = vec![
        ("v1000", fixture("v1000.json"), "obstacle", vec![]),
        ("v10000", fixture("v10000.json"), "obstacle", vec![]),
        ("v50000", fixture("v50000.json"), "obstacle", vec![]),
        ("arena", tmp.join("arena.json"), "obstacle", vec![]),
        ("aurora", aurora.to_path_buf(), "obstacle", vec![]),
        ("car_v1000", car.to_path_buf(), "car", vec![]),
        ("monaco", tmp.join("monaco.json"), "roads", vec![]),
        ("andorra", tmp.join("andorra.json"), "roads", vec![]),
        ("city", tmp.join("city.json"), "roads", vec![]),
        ("monaco", tmp.join("monaco.json"), "merged", vec!["--max-off-road-leg", "150"]),
    ];
    if !quick {
        cases.push(("random512-20", tmp.join("random512-20.json"), "obstacle", vec![]));
        cases.push(("maze601", tmp.join("maze601.json"), "obstacle", vec![]));
    }
    for (name, map, planner, extra) in cases {
        if !map.exists() {
            continue;
        }
        let file = tmp.join(format!("{name}.{planner}.vpp"));
        let mut cmd = Command::new(bin.join("viaplan-bench"));
        cmd.arg(&map).args(["--planner", planner, "--repeat", "3", "--max-queries", "1", "--save"]).arg(&file);
        cmd.args(&extra);
        let Some(v) = viaplan_bench(cmd)? else { continue };
        let mut cmd = Command::new(bin.join("viaplan-bench"));
        cmd.args(["-", "--repeat", "5", "--load"]).arg(&file);
        let loaded = viaplan_bench(cmd)?;
        let load = loaded.as_ref().and_then(|l| num(l, "load_s"));
        let first = loaded.as_ref().and_then(|l| num(l, "load_first_s"));
        let prep = num(&v, "preprocess_s");
        let saved = v.get("saved").cloned().unwrap_or(Value::Null);
        table += &format!(
            "| {name} | {planner} | {} | {} | {:.1} MiB | {} | {} | {} |\n",
            secs(prep),
            secs(num(&saved, "save_s")),
            num(&saved, "file_bytes").unwrap_or(0.0) / (1024.0 * 1024.0),
            secs(load),
            match (prep, load) {
                (Some(p), Some(l)) if l > 0.0 => format!("{:.1}x", p / l),
                _ => "-".into(),
            },
            secs(first),
        );
        std::fs::remove_file(&file).ok();
    }
    Ok(table)
}
