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
    let mut envs: Vec<(String, PathBuf, &str)> = vec![
        ("v1000".into(), root.join("fixtures/bench/v1000.json"), "precomputed"),
        ("v10000".into(), root.join("fixtures/bench/v10000.json"), "precomputed"),
    ];
    if !quick {
        envs.push(("v50000".into(), root.join("fixtures/bench/v50000.json"), "precomputed"));
        envs.push(("aurora".into(), aurora.clone(), "precomputed"));
    }
    let mut rows = Vec::new();
    // The roads planner on real OpenStreetMap data: 100 seeded queries between road points.
    for osm in ["monaco", "andorra"] {
        let mut cmd = Command::new(bin.join("viaplan-bench"));
        cmd.arg(tmp.join(format!("{osm}.json"))).args(["--planner", "roads", "--road-queries", "100", "--repeat", "3"]);
        if let Some(v) = viaplan_bench(cmd)? {
            let note = format!(
                "{} road nodes, {} buildings, {} of 100 ok, {} expanded (median); preprocess includes growing the buildings",
                num(&v, "nodes").unwrap_or(0.0),
                num(&v, "obstacles").unwrap_or(0.0),
                num(&v, "ok").unwrap_or(0.0),
                num(&v, "expanded_median").unwrap_or(0.0)
            );
            rows.push(row("viaplan roads", osm, format!("{} roads", num(&v, "roads").unwrap_or(0.0)), &v, note));
        }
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
    for (name, path, vis) in &envs {
        let mut cmd = Command::new(bin.join("viaplan-bench"));
        cmd.arg(path).args([
            "--visibility",
            vis,
            "--repeat",
            if name == "v50000" || name == "aurora" { "1" } else { "5" },
        ]);
        if let Some(v) = viaplan_bench(cmd)? {
            let note = format!(
                "{} nodes, {} edges, {} queries",
                num(&v, "nodes").unwrap_or(0.0),
                num(&v, "edges").map_or("on demand".into(), |e| format!("{e:.0}")),
                num(&v, "queries").unwrap_or(0.0)
            );
            rows.push(row("viaplan", name, num(&v, "vertices").map_or("-".into(), |x| format!("{x:.0}")), &v, note));
        }
    }
    let peers_home = std::env::var("PEERS_HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from(std::env::var("HOME").unwrap_or_default()).join(".cache/peers"));
    let py = peers_home.join("venv/bin/python");
    let harness = root.join("../shared/peers/run_peer.py");
    if !no_peers && py.exists() && harness.exists() {
        for (name, path, _) in envs.iter().filter(|e| e.0 != "aurora") {
            for peer in ["extremitypathfinder", "polyanya"] {
                if peer == "extremitypathfinder" && name != "v1000" {
                    rows.push(Row {
                        who: peer.into(),
                        env: name.clone(),
                        vertices: "-".into(),
                        prep: "-".into(),
                        median: "-".into(),
                        p95: "-".into(),
                        rss: "-".into(),
                        note: "not run: > 300 s to preprocess at 10,000 vertices (peers/README.md)".into(),
                    });
                    continue;
                }
                let out_file = tmp.join(format!("{name}.{peer}.json"));
                let mut cmd = Command::new(&py);
                cmd.arg(&harness).arg(peer).arg(path).arg("-o").arg(&out_file).args([
                    "--no-paths",
                    "--repeat",
                    "3",
                    "--time-limit",
                    "600",
                ]);
                cmd.env("PEERS_HOME", &peers_home);
                eprintln!("$ {cmd:?}");
                if !cmd.status().map(|s| s.success()).unwrap_or(false) {
                    continue;
                }
                let v: Value = serde_json::from_str(&std::fs::read_to_string(&out_file)?)?;
                rows.push(Row {
                    who: peer.into(),
                    env: name.clone(),
                    vertices: num(&v, "n_vertices").map_or("-".into(), |x| format!("{x:.0}")),
                    prep: secs(num(&v, "preprocess_s")),
                    median: secs(v.get("query_s").and_then(|q| num(q, "median"))),
                    p95: secs(v.get("query_s").and_then(|q| num(q, "p95"))),
                    rss: num(&v, "peak_rss_mb").map_or("-".into(), |x| format!("{x:.0} MB")),
                    note: if v.get("timed_out").and_then(Value::as_bool) == Some(true) {
                        "timed out".into()
                    } else {
                        String::new()
                    },
                });
            }
        }
    } else if !no_peers {
        eprintln!("peers not installed ({} missing): run ../shared/peers/setup.sh to compare", py.display());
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
