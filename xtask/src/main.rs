//! `cargo xtask`: the one entry point for the project's chores.
//!
//! - `cargo xtask plan [MAP] [viaplan plan options]`: plan a map (default: the embedded
//!   `fixtures/default.json`, Moving AI arena) and write `plan.svg` and `plan.json`.
//! - `cargo xtask ci`: format check, clippy with `-D warnings`, docs with `-D warnings`, tests:
//!   exactly what `.ci/run` runs.
//! - `cargo xtask test-all`: the tests including the long ignored ones (all 2,990 aurora pairs).
//! - `cargo xtask bench [--quick] [--no-peers]`: the benchmark table (see `bench.rs`).

mod bench;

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

fn plan(args: &[String]) -> Result<()> {
    let (map, rest) = match args.first() {
        Some(a) if !a.starts_with('-') => (PathBuf::from(a), &args[1..]),
        _ => (root().join("fixtures/default.json"), args),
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
        .args(rest))?;
    eprintln!("open {} to see the plan; the results are in {}", svg.display(), json.display());
    Ok(())
}

fn ci() -> Result<()> {
    run(cargo().args(["fmt", "--all", "--", "--check"]))?;
    run(cargo().args(["clippy", "--workspace", "--all-targets", "--quiet", "--", "-D", "warnings"]))?;
    run(cargo().args(["doc", "--workspace", "--no-deps", "--quiet"]).env("RUSTDOCFLAGS", "-D warnings"))?;
    run(cargo().args(["test", "--workspace", "--quiet"]))?;
    Ok(())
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
        _ => {
            eprintln!("usage: cargo xtask plan [MAP] [OPTIONS] | ci | test-all | bench [--quick] [--no-peers]");
            std::process::exit(2)
        }
    }
}
