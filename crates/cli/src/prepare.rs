//! `viaplan prepare`: prepare a planner once and save it (`.vpp`); and the loading that `plan`
//! and `matrix` share, from a map or a prepared file.

use crate::plan::parse_bytes;
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::Instant;
use viaplan_map::{Map, VehicleKind};
use viaplan_planner::{CarOptions, PlannerOptions, Prepared, Progress, Visibility};

/// How a planner is prepared (ignored for a prepared file, which keeps the settings it was
/// prepared with).
#[derive(Args, Clone)]
pub(crate) struct PlannerArgs {
    /// Which planner: obstacle, roads, merged or car (default: car for a steered vehicle with a
    /// minimum turning radius, merged when the map has roads, else obstacle).
    #[arg(long)]
    pub(crate) planner: Option<String>,
    /// Off-road legs cost their length times this factor (roads planner).
    #[arg(long, default_value_t = 2.0)]
    pub(crate) off_road_factor: f64,
    /// Merged planner: the longest off-road leg between road nodes and obstacle corners (legs
    /// from the start and to the goal are not limited). Default: no limit.
    #[arg(long, value_name = "METRES")]
    max_off_road_leg: Option<f64>,
    /// Roads planner: prepare the joins of every road node, so a query between two road nodes
    /// is one search of the contraction hierarchy (Monaco: 0.1 ms instead of 5 ms; preparing
    /// takes about 6x as long).
    #[arg(long)]
    node_joins: bool,
    /// How visibility is found.
    #[arg(long, value_enum, default_value_t = VisibilityArg::Auto)]
    visibility: VisibilityArg,
    /// Override the vehicle's scaling width (grow obstacles by this much).
    #[arg(long)]
    scaling_width: Option<f64>,
    /// The paper's critical-angle pruning: never move more than DEG degrees away from the
    /// direction to the goal (faster; the length is then not guaranteed optimal).
    #[arg(long, value_name = "DEG")]
    critical_angle: Option<f64>,
    /// A start inside a grown obstacle leaves it by the shortest way out (never into one).
    #[arg(long)]
    leave_obstacles: bool,
    /// Car-like plans: sample poses every this many map units.
    #[arg(long, default_value_t = viaplan_planner::POSE_STEP)]
    pub(crate) pose_step: f64,
    /// Car-like plans with `"direction": "mixed"`: what a change of gear costs, in turning radii.
    #[arg(long, default_value_t = viaplan_planner::CUSP_COST, value_name = "RADII")]
    cusp_cost: f64,
    /// Car-like plans: reverse driving costs its length times this (at least 1).
    #[arg(long, default_value_t = 1.0)]
    reverse_factor: f64,
    /// The most memory the precomputed visibility graph may take (`512MiB`, `2GiB`, bytes
    /// without a unit; default three quarters of the memory available). Beyond it, `auto`
    /// finds visibility on demand and `precomputed` stops with the figure it needed; so do
    /// the roads planner's node joins.
    #[arg(long, value_parser = parse_bytes, value_name = "SIZE")]
    memory_limit: Option<usize>,
    /// Obstacle planner: also build the index for the fastest exact queries (hub labels of
    /// the precomputed visibility graph; seconds to build on game maps, saved with
    /// `viaplan prepare`).
    #[arg(long)]
    index: bool,
    /// The most memory the index may take (`2GiB`); a bigger one fails to prepare, saying so.
    #[arg(long, value_parser = parse_bytes, value_name = "SIZE", requires = "index")]
    index_memory: Option<usize>,
}

#[derive(Clone, Copy, ValueEnum)]
enum VisibilityArg {
    /// Precompute for small maps, on demand for large ones.
    Auto,
    /// Precompute the visibility graph.
    Precomputed,
    /// Find visibility during the search.
    OnDemand,
}

impl PlannerArgs {
    fn options(&self) -> PlannerOptions {
        let mut options = PlannerOptions::default();
        options.obstacle.visibility = match self.visibility {
            VisibilityArg::Auto => Visibility::Auto,
            VisibilityArg::Precomputed => Visibility::Precomputed,
            VisibilityArg::OnDemand => Visibility::OnDemand,
        };
        options.obstacle.scaling_width = self.scaling_width;
        options.obstacle.critical_angle = self.critical_angle;
        options.obstacle.leave_obstacles = self.leave_obstacles;
        options.obstacle.memory_limit = self.memory_limit;
        options.obstacle.index = self.index;
        options.obstacle.index_memory = self.index_memory;
        if self.index {
            options.obstacle.visibility = Visibility::Precomputed;
        }
        options.roads.off_road_factor = self.off_road_factor;
        options.roads.scaling_width = self.scaling_width;
        options.roads.max_off_road_leg = self.max_off_road_leg;
        options.roads.node_joins = self.node_joins;
        options.roads.memory_limit = self.memory_limit;
        options.car =
            CarOptions { pose_step: self.pose_step, cusp_cost: self.cusp_cost, reverse_factor: self.reverse_factor };
        options
    }

    /// The planner asked for, or the map's natural one: car for a steered vehicle with a
    /// minimum turning radius, merged when the map has roads, else obstacle.
    fn name(&self, map: &Map) -> String {
        let steered = map.vehicle.is_some_and(|v| v.kind == VehicleKind::Steered && v.min_turning_radius.is_some());
        self.planner.clone().unwrap_or_else(|| {
            if steered {
                "car"
            } else if map.roads.is_empty() {
                "obstacle"
            } else {
                "merged"
            }
            .into()
        })
    }
}

/// A planner ready for queries, and where it came from.
pub(crate) struct Ready {
    pub(crate) prepared: Prepared,
    /// Seconds to prepare or to load.
    pub(crate) seconds: f64,
    /// Loaded from a prepared file rather than prepared now.
    pub(crate) loaded: bool,
}

/// Whether `path` is a prepared file (by its first bytes, not its name).
fn is_prepared(path: &Path) -> Result<bool> {
    let mut head = [0u8; 8];
    let mut f = std::fs::File::open(path).with_context(|| format!("reading {}", path.display()))?;
    let n = f.read(&mut head).with_context(|| format!("reading {}", path.display()))?;
    Ok(Prepared::is_prepared(&head[..n]))
}

/// Loads a prepared file, or prepares a map, with a progress display on a terminal.
pub(crate) fn ready(path: &Path, args: &PlannerArgs) -> Result<Ready> {
    let t0 = Instant::now();
    if is_prepared(path)? {
        let prepared = Prepared::read(path)?;
        if let Some(want) = &args.planner
            && want != viaplan_planner::Planner::name(&prepared.planner)
        {
            bail!(
                "{} was prepared for the {} planner, not {want} (prepare it again with --planner {want})",
                path.display(),
                viaplan_planner::Planner::name(&prepared.planner)
            );
        }
        return Ok(Ready { prepared, seconds: t0.elapsed().as_secs_f64(), loaded: true });
    }
    let map = Map::from_path(path)?;
    let name = args.name(&map);
    let mut options = args.options();
    // Progress on a terminal only (indicatif draws nothing when stderr is not a terminal).
    let bar = indicatif::ProgressBar::new_spinner().with_message(format!("preparing the {name} planner"));
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    // Long preparations report how far they are: the spinner becomes a bar.
    let shown = bar.clone();
    options.obstacle.progress = Progress::new(move |stage, done, total| {
        if shown.length() != Some(total) {
            shown.set_style(
                indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} ({eta} left)")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            shown.set_length(total);
            shown.set_message(format!("preparing: {stage}"));
        }
        shown.set_position(done);
    });
    let prepared = Prepared::new(map, &name, &options);
    bar.finish_and_clear();
    let prepared = prepared.with_context(|| format!("{}", path.display()))?;
    Ok(Ready { prepared, seconds: t0.elapsed().as_secs_f64(), loaded: false })
}

#[derive(Args)]
pub(crate) struct PrepareArgs {
    /// The map file (native JSON or GeoJSON).
    map: PathBuf,
    /// Where to write the prepared file (`MAP.vpp`).
    #[arg(long, short)]
    out: PathBuf,
    #[command(flatten)]
    planner: PlannerArgs,
}

pub(crate) fn run(args: &PrepareArgs) -> Result<()> {
    if is_prepared(&args.map)? {
        bail!("{} is already a prepared file", args.map.display());
    }
    let r = ready(&args.map, &args.planner)?;
    let t = Instant::now();
    r.prepared.write(&args.out)?;
    let size = std::fs::metadata(&args.out).map(|m| m.len()).unwrap_or(0);
    eprintln!(
        "{} planner prepared for {} in {:.3} s; wrote {} ({:.1} MiB) in {:.3} s",
        viaplan_planner::Planner::name(&r.prepared.planner),
        args.map.display(),
        r.seconds,
        args.out.display(),
        size as f64 / (1024.0 * 1024.0),
        t.elapsed().as_secs_f64()
    );
    Ok(())
}
