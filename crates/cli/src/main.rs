//! `viaplan`: plan paths on map files, import Moving AI grids, draw plans as SVG.

mod matrix;
mod plan;
mod prepare;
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
    /// Prepare a planner for a map once and save it (`MAP.vpp`), for `plan` and `matrix` to load.
    Prepare(prepare::PrepareArgs),
    /// Distances from every source to every target (one search per source), as JSON or CSV.
    Matrix(matrix::MatrixArgs),
    /// Convert other map formats to viaplan's map format.
    Import {
        #[command(subcommand)]
        what: Import,
    },
    /// Steered-vehicle helpers.
    Vehicle {
        #[command(subcommand)]
        what: VehicleCmd,
    },
}

#[derive(Subcommand)]
enum VehicleCmd {
    /// Rankin & Crane's worst-case corner clearance cc = omroc - (omroc - rs)/sin(theta) - width/2
    /// and the lane width 2 rs, as JSON; with --clearance instead of --scaling-width, the rs that
    /// gives that clearance.
    Clearance {
        /// Vehicle width.
        #[arg(long)]
        width: f64,
        /// Operational minimum radius of curvature (omroc).
        #[arg(long)]
        min_turning_radius: f64,
        /// The scaling width rs.
        #[arg(long, conflicts_with = "clearance", required_unless_present = "clearance")]
        scaling_width: Option<f64>,
        /// The wanted corner clearance (solve for rs).
        #[arg(long)]
        clearance: Option<f64>,
        /// The corner's inner angle in degrees (2 theta).
        #[arg(long, default_value_t = 90.0)]
        inner_angle: f64,
    },
}

#[derive(Subcommand)]
enum Import {
    /// An OpenStreetMap extract (`.osm.pbf` or `.osm` XML): the road network of a profile
    /// (junctions at shared nodes, one-way rules, turn restrictions, bridges and tunnels),
    /// buildings, water, the sea and barriers as obstacles, in metres about the extract's
    /// centre with the projection recorded.
    Osm {
        /// The `.osm.pbf` or `.osm` file.
        file: PathBuf,
        /// Where to write the map.
        #[arg(long, short)]
        out: PathBuf,
        /// Keep only what has a node inside MIN_LON,MIN_LAT,MAX_LON,MAX_LAT.
        #[arg(long, value_delimiter = ',', num_args = 4, value_name = "MIN_LON,MIN_LAT,MAX_LON,MAX_LAT")]
        bbox: Option<Vec<f64>>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Native)]
        format: Format,
        /// The road network: car roads, or what a walker uses (both ways).
        #[arg(long, value_enum, default_value_t = ProfileArg::Car)]
        profile: ProfileArg,
        /// Leave water areas out (they are obstacles by default).
        #[arg(long)]
        no_water: bool,
        /// Leave the sea behind the coastline out.
        #[arg(long)]
        no_coastline: bool,
        /// Leave walls, fences and railway lines out.
        #[arg(long)]
        no_barriers: bool,
    },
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

/// An import profile.
#[derive(Clone, Copy, ValueEnum)]
enum ProfileArg {
    /// Car roads.
    Car,
    /// Footways, paths, pedestrian streets, steps and residential streets, both ways.
    Foot,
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

fn write_map(m: &viaplan_map::Map, out: &std::path::Path, format: Format) -> Result<()> {
    match format {
        Format::Native => m.write(out)?,
        Format::Geojson => {
            let text = serde_json::to_string(&m.to_geojson(vec![]))?;
            std::fs::write(out, text + "\n").with_context(|| format!("writing {}", out.display()))?;
        }
    }
    Ok(())
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Vehicle {
            what: VehicleCmd::Clearance { width, min_turning_radius, scaling_width, clearance, inner_angle },
        } => {
            let ok = |v: f64| v.is_finite() && v >= 0.0;
            anyhow::ensure!(
                ok(width) && min_turning_radius.is_finite() && min_turning_radius > 0.0,
                "width must be >= 0 and the minimum turning radius > 0"
            );
            anyhow::ensure!(
                inner_angle > 0.0 && inner_angle < 180.0,
                "the inner angle must be between 0 and 180 degrees, not {inner_angle}"
            );
            let a = inner_angle.to_radians();
            let rs = match (scaling_width, clearance) {
                (Some(rs), _) => rs,
                (None, Some(cc)) => viaplan_geom::scaling_width_for_clearance(width, min_turning_radius, cc, a),
                (None, None) => anyhow::bail!("give --scaling-width or --clearance"),
            };
            anyhow::ensure!(ok(rs), "the scaling width must be a number >= 0, not {rs}");
            let cc = viaplan_geom::corner_clearance(width, min_turning_radius, rs, a);
            let doc = serde_json::json!({
                "width": width, "min_turning_radius": min_turning_radius, "inner_angle_deg": inner_angle,
                "scaling_width": rs, "lane_width": 2.0 * rs, "corner_clearance": cc,
                "fits": cc >= 0.0,
            });
            println!("{}", serde_json::to_string_pretty(&doc)?);
            Ok(())
        }
        Command::Plan(args) => plan::run(&args),
        Command::Matrix(args) => matrix::run(&args),
        Command::Prepare(args) => prepare::run(&args),
        Command::Import {
            what: Import::Osm { file, out, bbox, format, profile, no_water, no_coastline, no_barriers },
        } => {
            let bar = indicatif::ProgressBar::new_spinner().with_message(format!("reading {}", file.display()));
            bar.enable_steady_tick(std::time::Duration::from_millis(120));
            let options = viaplan_map::OsmOptions {
                bbox: bbox.map(|b| [b[0], b[1], b[2], b[3]]),
                profile: match profile {
                    ProfileArg::Car => viaplan_map::Profile::Car,
                    ProfileArg::Foot => viaplan_map::Profile::Foot,
                },
                water: !no_water,
                coastline: !no_coastline,
                barriers: !no_barriers,
            };
            let result = viaplan_map::import_osm(&file, &options);
            bar.finish_and_clear();
            let (m, report) = result?;
            write_map(&m, &out, format)?;
            eprintln!(
                "wrote {}: {} roads ({} one-way, {} bridges, {} tunnels), {} turn restrictions, {} buildings, {} water areas, {} sea polygons, {} barriers; dropped {} invalid buildings, {} incomplete roads, {} restrictions. {}",
                out.display(),
                report.roads,
                report.oneway,
                report.bridges,
                report.tunnels,
                report.restrictions,
                report.buildings,
                report.water,
                report.sea,
                report.barriers,
                report.dropped_buildings,
                report.dropped_roads,
                report.dropped_restrictions,
                viaplan_map::OSM_ATTRIBUTION
            );
            Ok(())
        }
        Command::Import { what: Import::Movingai { map, scen, out, format } } => {
            let m = viaplan_map::import_movingai(&map, scen.as_deref())?;
            write_map(&m, &out, format)?;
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
