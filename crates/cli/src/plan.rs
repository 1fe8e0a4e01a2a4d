//! `viaplan plan`.

use crate::prepare::{self, PlannerArgs};
use crate::svg;
use anyhow::{Context, Result};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use viaplan_map::{Map, path_feature};
use viaplan_planner::Planner;

#[derive(Args)]
pub(crate) struct PlanArgs {
    /// The map file (native JSON or GeoJSON) or a prepared file (`viaplan prepare`).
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
    #[command(flatten)]
    planner: PlannerArgs,
    /// Plan these queries (a JSON list of queries as in the map format's `queries`, or a map
    /// file whose queries to take) instead of the map's own.
    #[arg(long, value_name = "Q.json")]
    queries: Option<PathBuf>,
    /// Plan only the first N queries.
    #[arg(long)]
    limit: Option<usize>,
    /// The map's queries are longitude and latitude (the map must record its projection, as
    /// imported OpenStreetMap maps do).
    #[arg(long)]
    lonlat: bool,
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

/// Queries from a file: a JSON list of queries in the map format, or a map whose queries to take.
fn queries(path: &std::path::Path) -> Result<Vec<viaplan_map::Query>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let list = text.trim_start().starts_with('[');
    let doc = if list { format!("{{\"queries\": {text}}}") } else { text };
    let map = Map::from_json_str(&doc).with_context(|| format!("{}: queries", path.display()))?;
    Ok(map.queries)
}

pub(crate) fn run(args: &PlanArgs) -> Result<()> {
    let ready = prepare::ready(&args.map, &args.planner)?;
    let preprocess = ready.seconds;
    let (mut map, planner) = (ready.prepared.map, ready.prepared.planner);
    if let Some(q) = &args.queries {
        map.queries = queries(q)?;
    }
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
    let bar = indicatif::ProgressBar::new_spinner();
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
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
        "loaded_prepared_file": ready.loaded,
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
                f["properties"]["sampled_every"] = serde_json::json!(match &planner {
                    viaplan_planner::PreparedPlanner::Car(c) => c.options().pose_step,
                    _ => args.planner.pose_step,
                });
                f["properties"]["cusps"] = serde_json::json!(r.cusps.len());
                f
            })
            .collect();
        let text = serde_json::to_string(&map.to_geojson(paths))?;
        std::fs::write(p, text + "\n").with_context(|| format!("writing {}", p.display()))?;
    }
    let ok = results.iter().filter(|r| r.status == viaplan_planner::Status::Ok).count();
    eprintln!(
        "{} planner: {} queries ({} ok) on {} in {:.3} s {}; {} path nodes{}",
        planner.name(),
        results.len(),
        ok,
        args.map.display(),
        preprocess,
        if ready.loaded { "loading" } else { "preprocessing" },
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
