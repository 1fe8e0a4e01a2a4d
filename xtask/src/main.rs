//! `cargo xtask`: the one entry point for the project's chores.
//!
//! - `cargo xtask plan [MAP | monaco] [viaplan plan options]`: plan a map (default: the embedded
//!   `fixtures/default.json`, Moving AI arena; `monaco`: a merged roads + open-ground route
//!   across OpenStreetMap Monaco) and write `plan.svg` and `plan.json`.
//! - `cargo xtask ci`: format check, clippy with `-D warnings`, docs with `-D warnings`, tests,
//!   and the Python package built in `target/python-venv` with its pytest suite: exactly what
//!   `.ci/run` runs.
//! - `cargo xtask test-all`: the tests including the long ignored ones (all 2,990 aurora pairs).
//! - `cargo xtask bench [--quick] [--full] [--no-peers]`: the benchmark table (see `bench.rs`).
//! - `cargo xtask maps [--full]`: only write the generated benchmark maps (`target/bench`).

mod bench;
mod maps;

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}

pub(crate) fn run(cmd: &mut Command) -> Result<()> {
    eprintln!("$ {}", format!("{cmd:?}").replace('"', ""));
    let status = cmd.status().with_context(|| format!("running {cmd:?}"))?;
    if !status.success() {
        bail!("{cmd:?} failed with {status}");
    }
    Ok(())
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(root());
    c
}

/// Two queries across Monaco (metres about the extract's centre), in open ground at both ends.
/// The second used to start at (1420, -260), which is in the harbour: since the import reads the
/// sea, it starts on the shore north of it instead.
const MONACO_QUERIES: &str = r#"[{"start": [-1890.0, -1120.0], "goal": [310.0, -1340.0]},
                                 {"start": [700.0, -300.0], "goal": [-320.0, -1460.0]}]"#;

/// Imports `fixtures/osm/monaco.osm.pbf` with two queries into `target/monaco.json`.
fn monaco_map() -> Result<PathBuf> {
    let out = root().join("target/monaco.json");
    std::fs::create_dir_all(root().join("target"))?;
    run(cargo()
        .args(["run", "--quiet", "--release", "-p", "viaplan-cli", "--", "import", "osm"])
        .arg(root().join("fixtures/osm/monaco.osm.pbf"))
        .arg("--out")
        .arg(&out))?;
    let mut map: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out)?)?;
    map["queries"] = serde_json::from_str(MONACO_QUERIES)?;
    std::fs::write(&out, map.to_string())?;
    Ok(out)
}

fn plan(args: &[String]) -> Result<()> {
    let monaco_args = [
        "--planner".to_string(),
        "merged".into(),
        "--max-off-road-leg".into(),
        "150".into(),
        "--fit".into(),
        "paths".into(),
    ];
    let (map, rest): (PathBuf, Vec<String>) = match args.first().map(String::as_str) {
        Some("monaco") => (monaco_map()?, monaco_args.iter().chain(&args[1..]).cloned().collect()),
        Some(a) if !a.starts_with('-') => (PathBuf::from(a), args[1..].to_vec()),
        _ => (root().join("fixtures/default.json"), args.to_vec()),
    };
    let here = std::env::current_dir()?;
    let (svg, json) = (here.join("plan.svg"), here.join("plan.json"));
    run(cargo()
        .args(["run", "--quiet", "--release", "-p", "viaplan-cli", "--", "plan"])
        .arg(&map)
        .arg("--svg")
        .arg(&svg)
        .arg("--out")
        .arg(&json)
        .args(&rest))?;
    eprintln!("open {} to see the plan; the results are in {}", svg.display(), json.display());
    Ok(())
}

fn ci() -> Result<()> {
    run(cargo().args(["fmt", "--all", "--", "--check"]))?;
    run(cargo().args(["fmt", "--manifest-path", "python/Cargo.toml", "--", "--check"]))?;
    run(cargo().args(["clippy", "--workspace", "--all-targets", "--quiet", "--", "-D", "warnings"]))?;
    run(cargo().args(["doc", "--workspace", "--no-deps", "--quiet"]).env("RUSTDOCFLAGS", "-D warnings"))?;
    run(cargo().args(["test", "--workspace", "--quiet"]))?;
    python_tests()
}

/// The Python package: built and installed into `target/python-venv` (made here if missing),
/// then its pytest suite. The tests' build is unoptimised (`--profile dev`): on 2 cores it
/// compiles in about half the time of a release build (2m15s against 4m10s) and the suite still
/// runs in seconds; `cargo xtask bench` and users' `pip install ./python` build the release.
fn python_tests() -> Result<()> {
    let venv = python_venv()?;
    run(Command::new(venv.join("bin/python"))
        .args(["-m", "pip", "install", "--quiet", "./python[test]"])
        .env("MATURIN_PEP517_ARGS", "--profile dev")
        .current_dir(root()))?;
    // From outside the source folder, so the installed package (with its extension) is the
    // one imported.
    run(Command::new(venv.join("bin/python"))
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root().join("python/tests"))
        .current_dir(root().join("target")))
}

/// `target/python-venv`, made with the machine's `python3` if it is not there yet.
pub(crate) fn python_venv() -> Result<PathBuf> {
    let venv = root().join("target/python-venv");
    if !venv.join("bin/python").exists() {
        std::fs::create_dir_all(root().join("target"))?;
        run(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
    }
    Ok(venv)
}

fn main() {
    if let Err(e) = dispatch() {
        eprintln!("xtask: error: {e:#}");
        std::process::exit(1);
    }
}

fn dispatch() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("plan") => plan(&args[1..]),
        Some("ci") => ci(),
        Some("test-all") => run(cargo().args(["test", "--workspace", "--release", "--", "--include-ignored"])),
        Some("bench") => bench::bench(&root(), &args[1..]),
        Some("maps") => bench::write_maps(&root().join("target/bench"), args.iter().any(|a| a == "--full")).map(|_| ()),
        _ => {
            eprintln!(
                "usage: cargo xtask plan [MAP] [OPTIONS] | ci | test-all | bench [--quick] [--full] [--roads] [--prepared] [--no-peers]"
            );
            std::process::exit(2)
        }
    }
}
