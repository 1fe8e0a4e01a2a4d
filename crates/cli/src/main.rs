//! `viaplan`: plan paths on map files, import Moving AI grids, draw plans as SVG.

mod plan;
mod svg;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Off-line path planning for mobile robots and vehicles (Rankin & Crane's A* planners).
#[derive(Parser)]
#[command(name = "viaplan", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan every query of a map; print (or write) the results as JSON.
    Plan(plan::PlanArgs),
    /// Convert other map formats to viaplan's map format.
    Import {
        #[command(subcommand)]
        what: Import,
    },
}

#[derive(Subcommand)]
enum Import {
    /// A Moving AI benchmark grid (`.map`), with its scenarios (`.scen`) as queries.
    Movingai {
        /// The `.map` file.
        map: PathBuf,
        /// The `.scen` file whose start/goal pairs become the queries.
        #[arg(long)]
        scen: Option<PathBuf>,
        /// Where to write the map (native JSON, or GeoJSON with --format geojson).
        #[arg(long, short)]
        out: PathBuf,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Native)]
        format: Format,
    },
}

/// A map file format.
#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Format {
    /// viaplan's JSON map.
    Native,
    /// A GeoJSON FeatureCollection.
    Geojson,
}

fn main() {
    if let Err(e) = run(Cli::parse()) {
        eprintln!("viaplan: error: {e:#}");
        std::process::exit(2);
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Plan(args) => plan::run(&args),
        Command::Import { what: Import::Movingai { map, scen, out, format } } => {
            let m = viaplan_map::import_movingai(&map, scen.as_deref())?;
            match format {
                Format::Native => m.write(&out)?,
                Format::Geojson => {
                    let text = serde_json::to_string(&m.to_geojson(vec![]))?;
                    std::fs::write(&out, text + "\n").with_context(|| format!("writing {}", out.display()))?;
                }
            }
            eprintln!(
                "wrote {}: {} obstacles, {} vertices, {} queries",
                out.display(),
                m.obstacles.len(),
                m.obstacles
                    .iter()
                    .map(|o| o.polygon.exterior().0.len() - 1
                        + o.polygon.interiors().iter().map(|h| h.0.len() - 1).sum::<usize>())
                    .sum::<usize>(),
                m.queries.len()
            );
            Ok(())
        }
    }
}
