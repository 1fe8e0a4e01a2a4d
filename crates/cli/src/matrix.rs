//! `viaplan matrix`: distances from every source to every target, a search per source serving
//! all targets, rows in parallel, written as they are done.

use crate::prepare::{self, PlannerArgs};
use anyhow::{Context, Result, bail};
use clap::Args;
use geo::Coord;
use std::io::Write;
use std::path::{Path, PathBuf};
use viaplan_planner::Planner;

#[derive(Args)]
pub(crate) struct MatrixArgs {
    /// The map file (native JSON or GeoJSON) or a prepared file (`viaplan prepare`).
    map: PathBuf,
    /// A JSON list of source points `[[x, y], ...]`.
    #[arg(long)]
    sources: PathBuf,
    /// A JSON list of target points `[[x, y], ...]`.
    #[arg(long)]
    targets: PathBuf,
    /// Where to write: `.csv` for one row per pair (`source,target,length,cost`, empty where there
    /// is no path), anything else
    /// for JSON `{"sources", "targets", "lengths", "costs"}`; stdout (JSON) without it.
    #[arg(long, short)]
    out: Option<PathBuf>,
    #[command(flatten)]
    planner: PlannerArgs,
}

fn points(path: &Path) -> Result<Vec<Coord<f64>>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let v: Vec<Vec<f64>> = serde_json::from_str(&text)
        .with_context(|| format!("{}: expected a JSON list of points [[x, y], ...]", path.display()))?;
    v.iter()
        .enumerate()
        .map(|(i, p)| match p.as_slice() {
            [x, y] if x.is_finite() && y.is_finite() => Ok(Coord { x: *x, y: *y }),
            _ => bail!("{}: point {i} is not [x, y] with finite numbers", path.display()),
        })
        .collect()
}

fn num(v: Option<f64>) -> String {
    v.map_or("null".into(), |x| format!("{x}"))
}

pub(crate) fn run(args: &MatrixArgs) -> Result<()> {
    let (sources, targets) = (points(&args.sources)?, points(&args.targets)?);
    let planner = prepare::ready(&args.map, &args.planner)?.prepared.planner;
    let csv = args.out.as_ref().is_some_and(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")));
    let mut w: Box<dyn Write> = match &args.out {
        Some(p) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("writing {}", p.display()))?,
        )),
        None => Box::new(std::io::BufWriter::new(std::io::stdout())),
    };
    let bar = indicatif::ProgressBar::new(sources.len() as u64).with_message("matrix rows");
    let t = planner.matrix_targets(&targets);
    let pts = |ps: &[Coord<f64>]| ps.iter().map(|p| format!("[{},{}]", p.x, p.y)).collect::<Vec<_>>().join(",");
    if csv {
        writeln!(w, "source,target,length,cost")?;
    } else {
        write!(w, "{{\"sources\":[{}],\"targets\":[{}],\"lengths\":[", pts(&sources), pts(&targets))?;
    }
    // Rows in parallel, a chunk at a time, written in order: memory is one chunk of rows.
    let mut costs_json: Vec<String> = Vec::new();
    for (c, chunk) in sources.chunks(64).enumerate() {
        use rayon::prelude::*;
        let rows: Vec<Vec<Option<(f64, f64)>>> = chunk.par_iter().map(|&s| planner.matrix_row(s, &t)).collect();
        for (k, row) in rows.iter().enumerate() {
            let i = c * 64 + k;
            if csv {
                for (j, e) in row.iter().enumerate() {
                    let cell = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
                    writeln!(w, "{i},{j},{},{}", cell(e.map(|x| x.0)), cell(e.map(|x| x.1)))?;
                }
            } else {
                let lengths: Vec<String> = row.iter().map(|e| num(e.map(|x| x.0))).collect();
                write!(w, "{}[{}]", if i == 0 { "" } else { "," }, lengths.join(","))?;
                costs_json.push(format!("[{}]", row.iter().map(|e| num(e.map(|x| x.1))).collect::<Vec<_>>().join(",")));
            }
        }
        bar.inc(chunk.len() as u64);
    }
    if !csv {
        // "lengths" first as written; the costs (equal for unweighted planners) follow.
        write!(w, "],\"costs\":[{}]}}", costs_json.join(","))?;
        writeln!(w)?;
    }
    w.flush()?;
    bar.finish_and_clear();
    Ok(())
}
