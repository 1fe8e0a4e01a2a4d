//! `viaplan plan`.

use crate::svg;
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;
use viaplan_map::{Map, path_feature};
use viaplan_planner::{CarOptions, PlannerOptions, Visibility, planner_by_name};

#[derive(Args)]
pub(crate) struct PlanArgs {
    /// The map file (native JSON or GeoJSON).
    map: PathBuf,
    /// Write the results here instead of printing them.
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Draw the map and the plans as SVG.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Write the map and the planned paths as GeoJSON.
    #[arg(long)]
    geojson: Option<PathBuf>,
    /// Frame the SVG on the whole map, or on the queries and paths (for large maps).
    #[arg(long, value_enum, default_value_t = svg::Fit::Map)]
    fit: svg::Fit,
    /// Draw the visibility graph in the SVG.
    #[arg(long)]
    show_graph: bool,
    /// Which planner: obstacle, roads, merged or car (default: car for a steered vehicle with a
    /// minimum turning radius, merged when the map has roads, else obstacle).
    #[arg(long)]
    planner: Option<String>,
    /// Off-road legs cost their length times this factor (roads planner).
    #[arg(long, default_value_t = 2.0)]
    off_road_factor: f64,
    /// Merged planner: the longest off-road leg between road nodes and obstacle corners (legs
    /// from the start and to the goal are not limited). Default: no limit.
    #[arg(long, value_name = "METRES")]
    max_off_road_leg: Option<f64>,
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
    pose_step: f64,
    /// Car-like plans with `"direction": "mixed"`: what a change of gear costs, in turning radii.
    #[arg(long, default_value_t = viaplan_planner::CUSP_COST, value_name = "RADII")]
    cusp_cost: f64,
    /// Car-like plans: reverse driving costs its length times this (at least 1).
    #[arg(long, default_value_t = 1.0)]
    reverse_factor: f64,
    /// Plan only the first N queries.
    #[arg(long)]
    limit: Option<usize>,
    /// The map's queries are longitude and latitude (the map must record its projection, as
    /// imported OpenStreetMap maps do).
    #[arg(long)]
    lonlat: bool,
    /// The most memory the precomputed visibility graph may take (`512MiB`, `2GiB`, bytes
    /// without a unit; default three quarters of the memory available). Beyond it, `auto`
    /// finds visibility on demand and `precomputed` stops with the figure it needed.
    #[arg(long, value_parser = parse_bytes, value_name = "SIZE")]
    memory_limit: Option<usize>,
}

/// `512MiB`, `2GiB`, `64KiB`, `1.5GB` or plain bytes.
pub(crate) fn parse_bytes(s: &str) -> Result<usize, String> {
    let t = s.trim();
    let split = t.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let n: f64 = num.trim().parse().map_err(|_| format!("\"{s}\" is not a size such as 512MiB or 2GiB"))?;
    let scale = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" | "kib" => 1024.0,
        "m" | "mb" | "mib" => 1024.0 * 1024.0,
        "g" | "gb" | "gib" => 1024.0 * 1024.0 * 1024.0,
        "t" | "tb" | "tib" => 1024.0 * 1024.0 * 1024.0 * 1024.0,
        other => return Err(format!("unknown unit \"{other}\" in \"{s}\" (use KiB, MiB, GiB)")),
    };
    if !(n.is_finite() && n >= 0.0) {
        return Err(format!("\"{s}\" is not a size"));
    }
    Ok((n * scale) as usize)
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

pub(crate) fn run(args: &PlanArgs) -> Result<()> {
    let mut map = Map::from_path(&args.map)?;
    if let Some(n) = args.limit {
        map.queries.truncate(n);
    }
    if args.lonlat {
        let Some(p) = map.projection else {
            anyhow::bail!(
                "{}: --lonlat needs a map that records its projection (see docs/map-format.md)",
                args.map.display()
            );
        };
        for q in &mut map.queries {
            q.start = p.to_map([q.start.x, q.start.y]);
            q.goal = p.to_map([q.goal.x, q.goal.y]);
        }
    }
    let mut options = PlannerOptions::default();
    options.obstacle.visibility = match args.visibility {
        VisibilityArg::Auto => Visibility::Auto,
        VisibilityArg::Precomputed => Visibility::Precomputed,
        VisibilityArg::OnDemand => Visibility::OnDemand,
    };
    options.obstacle.scaling_width = args.scaling_width;
    options.obstacle.critical_angle = args.critical_angle;
    options.obstacle.leave_obstacles = args.leave_obstacles;
    options.obstacle.memory_limit = args.memory_limit;
    options.roads.off_road_factor = args.off_road_factor;
    options.roads.scaling_width = args.scaling_width;
    options.roads.max_off_road_leg = args.max_off_road_leg;
    options.car =
        CarOptions { pose_step: args.pose_step, cusp_cost: args.cusp_cost, reverse_factor: args.reverse_factor };
    let steered =
        map.vehicle.is_some_and(|v| v.kind == viaplan_map::VehicleKind::Steered && v.min_turning_radius.is_some());
    let name = args.planner.clone().unwrap_or_else(|| {
        if steered {
            "car"
        } else if map.roads.is_empty() {
            "obstacle"
        } else {
            "merged"
        }
        .into()
    });
    let t0 = Instant::now();
    // Progress on a terminal only (indicatif draws nothing when stderr is not a terminal).
    let bar = indicatif::ProgressBar::new_spinner().with_message(format!("preparing the {name} planner"));
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    // Long preparations report how far they are: the spinner becomes a bar.
    let shown = bar.clone();
    options.obstacle.progress = viaplan_planner::Progress::new(move |stage, done, total| {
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
    let planner = match planner_by_name(&name, &map, &options) {
        Ok(p) => p,
        Err(e) => {
            bar.finish_and_clear();
            return Err(anyhow::Error::new(e).context(format!("{}", args.map.display())));
        }
    };
    let preprocess = t0.elapsed().as_secs_f64();
    bar.set_message(format!("planning {} queries", map.queries.len()));
    let results = planner.plan_all(&map.queries);
    bar.finish_and_clear();
    let scene = planner.scene();
    // Steered vehicles: the corner and side-length checks of Rankin & Crane, as warnings.
    let warnings: Vec<String> = match map.vehicle {
        Some(v) if v.kind == viaplan_map::VehicleKind::Steered => match v.min_turning_radius {
            Some(omroc) => {
                let originals: Vec<_> = map.obstacles.iter().map(|o| o.polygon.clone()).collect();
                viaplan_geom::steering_warnings(&originals, scene.grown, omroc, scene.scaling_width)
                    .iter()
                    .map(ToString::to_string)
                    .collect()
            }
            None => vec!["vehicle: a steered vehicle needs min_turning_radius for the steering checks".into()],
        },
        _ => vec![],
    };
    for w in warnings.iter().take(20) {
        eprintln!("warning: {w}");
    }
    if warnings.len() > 20 {
        eprintln!("warning: {} more steering warnings in the results file", warnings.len() - 20);
    }
    let doc = json!({
        "warnings": warnings,
        "map": args.map.display().to_string(),
        "planner": planner.name(),
        "scaling_width": scene.scaling_width,
        "nodes": scene.nodes.len(),
        "edges": scene.graph.map(|g| g.edge_count()),
        "visibility": if scene.graph.is_some() { "precomputed" } else { "on_demand" },
        "preprocess_seconds": preprocess,
        "results": results,
    });
    let mut doc = doc;
    // On a map that lies somewhere on Earth, every result also gives its via-points in
    // longitude and latitude.
    if let (Some(p), Some(list)) = (map.projection, doc["results"].as_array_mut()) {
        for (r, res) in list.iter_mut().zip(&results) {
            r["via_points_lonlat"] = json!(res.via_points.iter().map(|&c| p.to_lonlat(c)).collect::<Vec<_>>());
        }
    }
    let text = serde_json::to_string_pretty(&doc)?;
    match &args.out {
        Some(p) => std::fs::write(p, text + "\n").with_context(|| format!("writing {}", p.display()))?,
        None => println!("{text}"),
    }
    if let Some(p) = &args.svg {
        let picture = svg::render(&map, &scene, &results, args.show_graph, args.fit);
        std::fs::write(p, picture).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &args.geojson {
        // Car plans: the driven curve, through its sampled poses, not the guide.
        let paths = results
            .iter()
            .map(|r| {
                if r.poses.is_empty() {
                    return path_feature(map.projection.as_ref(), &r.via_points, r.length, r.status.as_str());
                }
                let pts: Vec<geo::Coord<f64>> = r.poses.iter().map(|p| geo::Coord { x: p.0, y: p.1 }).collect();
                let mut f = path_feature(map.projection.as_ref(), &pts, r.length, r.status.as_str());
                f["properties"]["sampled_every"] = serde_json::json!(args.pose_step);
                f["properties"]["cusps"] = serde_json::json!(r.cusps.len());
                f
            })
            .collect();
        let text = serde_json::to_string(&map.to_geojson(paths))?;
        std::fs::write(p, text + "\n").with_context(|| format!("writing {}", p.display()))?;
    }
    let ok = results.iter().filter(|r| r.status == viaplan_planner::Status::Ok).count();
    eprintln!(
        "{} planner: {} queries ({} ok) on {} in {:.3} s preprocessing; {} path nodes{}",
        planner.name(),
        results.len(),
        ok,
        args.map.display(),
        preprocess,
        scene.nodes.len(),
        scene
            .graph
            .map(|g| format!(", {} visibility edges", g.edge_count()))
            .unwrap_or_else(|| ", visibility on demand".into())
    );
    for (what, p) in [("results", &args.out), ("picture", &args.svg), ("GeoJSON", &args.geojson)] {
        if let Some(p) = p {
            eprintln!("wrote {what} to {}", p.display());
        }
    }
    Ok(())
}
