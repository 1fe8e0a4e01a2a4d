//! Pictures of plans.

use geo::{Coord, Polygon};
use std::fmt::Write;
use viaplan_geom::{Footprint, Pose};
use viaplan_map::Map;
use viaplan_planner::{Gear, PlanResult, Scene, Status};

struct Frame {
    min: Coord<f64>,
    max: Coord<f64>,
    scale: f64,
    margin: f64,
    y_down: bool,
}

impl Frame {
    fn px(&self, c: Coord<f64>) -> (f64, f64) {
        let x = (c.x - self.min.x) * self.scale + self.margin;
        let y = if self.y_down { (c.y - self.min.y) * self.scale } else { (self.max.y - c.y) * self.scale }
            + self.margin
            + 30.0;
        (x, y)
    }

    fn path_d(&self, p: &Polygon<f64>) -> String {
        let mut d = String::new();
        for ring in std::iter::once(p.exterior()).chain(p.interiors()) {
            for (i, c) in ring.0.iter().enumerate() {
                let (x, y) = self.px(*c);
                let _ = write!(d, "{}{x:.2} {y:.2} ", if i == 0 { "M" } else { "L" });
            }
            d.push_str("Z ");
        }
        d
    }
}

fn extend(min: &mut Coord<f64>, max: &mut Coord<f64>, c: Coord<f64>) {
    min.x = min.x.min(c.x);
    min.y = min.y.min(c.y);
    max.x = max.x.max(c.x);
    max.y = max.y.max(c.y);
}

/// `x,y x,y ...` in pixels, for `points=` attributes.
fn points_attr(f: &Frame, pts: &[Coord<f64>]) -> String {
    let v: Vec<String> = pts
        .iter()
        .map(|p| {
            let (x, y) = f.px(*p);
            format!("{x:.2},{y:.2}")
        })
        .collect();
    v.join(" ")
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// What the picture is framed on.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Fit {
    /// The whole map.
    Map,
    /// The queries and the planned paths, with a margin.
    Paths,
}

/// Draws the map (original and grown obstacles, boundary, roads), optionally the visibility
/// graph, and every planned path with its start and goal.
pub(crate) fn render(map: &Map, scene: &Scene<'_>, results: &[PlanResult], show_graph: bool, fit: Fit) -> String {
    let (mut min, mut max) =
        (Coord { x: f64::INFINITY, y: f64::INFINITY }, Coord { x: f64::NEG_INFINITY, y: f64::NEG_INFINITY });
    if fit == Fit::Map {
        let polys = map.obstacles.iter().map(|o| &o.polygon).chain(scene.grown).chain(map.boundary.iter());
        for p in polys {
            for c in &p.exterior().0 {
                extend(&mut min, &mut max, *c);
            }
        }
    }
    for r in results {
        for c in &r.via_points {
            extend(&mut min, &mut max, *c);
        }
    }
    for q in &map.queries {
        extend(&mut min, &mut max, q.start);
        extend(&mut min, &mut max, q.goal);
    }
    if !min.x.is_finite() {
        min = Coord { x: 0.0, y: 0.0 };
        max = Coord { x: 1.0, y: 1.0 };
    }
    let span = (max.x - min.x).max(max.y - min.y).max(1e-9);
    let pad = if fit == Fit::Paths { 0.15 * span } else { 0.02 * span };
    min = Coord { x: min.x - pad, y: min.y - pad };
    max = Coord { x: max.x + pad, y: max.y + pad };
    let target = 1000.0;
    let scale = target / (max.x - min.x).max(max.y - min.y);
    let f = Frame { min, max, scale, margin: 10.0, y_down: map.y_down };
    let (w, h) = ((max.x - min.x) * scale + 20.0, (max.y - min.y) * scale + 80.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}" font-family="sans-serif">"#
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#ffffff"/>"##);
    let ok = results.iter().filter(|r| r.status == Status::Ok).count();
    let lengths: Vec<String> =
        results.iter().take(3).map(|r| r.length.map_or(r.status.as_str().to_string(), |l| format!("{l:.4}"))).collect();
    let _ = writeln!(
        s,
        r#"<text x="10" y="20" font-size="15">viaplan: {} queries, {ok} ok, scaling width {}; lengths {}{}</text>"#,
        results.len(),
        scene.scaling_width,
        lengths.join(", "),
        if results.len() > 3 { ", ..." } else { "" }
    );
    let _ = writeln!(
        s,
        r#"<clipPath id="frame"><rect x="10" y="40" width="{:.0}" height="{:.0}"/></clipPath><g clip-path="url(#frame)">"#,
        w - 20.0,
        h - 80.0
    );
    // Free work space and boundary.
    match &map.boundary {
        Some(b) => {
            let _ = writeln!(s, r##"<path d="{}" fill="#f4f1ea" stroke="#222" stroke-width="2"/>"##, f.path_d(b));
        }
        None => {
            let _ = writeln!(
                s,
                r##"<rect x="10" y="40" width="{:.0}" height="{:.0}" fill="#f4f1ea"/>"##,
                w - 20.0,
                h - 80.0
            );
        }
    }
    if scene.scaling_width > 0.0 {
        for b in scene.boundary.unwrap_or(&[]) {
            let _ = writeln!(
                s,
                r##"<path d="{}" fill="none" stroke="#888" stroke-dasharray="6 4" stroke-width="1"/>"##,
                f.path_d(b)
            );
        }
        for g in scene.grown {
            let _ = writeln!(
                s,
                r##"<path d="{}" fill="#e8a0a0" fill-opacity="0.55" stroke="#c05050" stroke-width="0.8" fill-rule="evenodd"/>"##,
                f.path_d(g)
            );
        }
    }
    for o in &map.obstacles {
        let (fill, stroke) = match o.kind {
            viaplan_map::ObstacleKind::Water => ("#a9cdf0", "#6f9fcf"),
            viaplan_map::ObstacleKind::Barrier => ("#8a7a6a", "#5a4a3a"),
            _ => ("#555", "#333"),
        };
        let _ = writeln!(
            s,
            r##"<path d="{}" fill="{fill}" stroke="{stroke}" stroke-width="0.5" fill-rule="evenodd"/>"##,
            f.path_d(&o.polygon)
        );
    }
    if show_graph {
        if let Some(g) = scene.graph {
            let mut d = String::new();
            for i in 0..g.node_count() {
                for (j, _) in g.neighbours(i) {
                    if j as usize > i {
                        let (a, b) = (f.px(scene.nodes[i]), f.px(scene.nodes[j as usize]));
                        let _ = write!(d, "M{:.1} {:.1}L{:.1} {:.1}", a.0, a.1, b.0, b.1);
                    }
                }
            }
            let _ = writeln!(
                s,
                r##"<path d="{d}" stroke="#4a90d9" stroke-opacity="0.25" stroke-width="0.5" fill="none"/>"##
            );
        }
        for n in scene.nodes {
            let (x, y) = f.px(*n);
            let _ = writeln!(s, r##"<circle cx="{x:.1}" cy="{y:.1}" r="1.6" fill="#4a90d9"/>"##);
        }
    }
    if !map.roads.is_empty() {
        // Bridges get a dark casing, tunnels are dashed; one-way roads are tan.
        let (mut d, mut d1, mut bridges, mut tunnels) = (String::new(), String::new(), String::new(), String::new());
        for r in &map.roads {
            let mut line = String::new();
            for (i, p) in r.points.iter().enumerate() {
                let (x, y) = f.px(*p);
                let _ = write!(line, "{}{x:.1} {y:.1}", if i == 0 { "M" } else { "L" });
            }
            if r.bridge {
                bridges += &line;
            }
            if r.tunnel {
                tunnels += &line;
            } else if r.oneway {
                d1 += &line;
            } else {
                d += &line;
            }
        }
        let _ =
            writeln!(s, r##"<path d="{bridges}" fill="none" stroke="#333" stroke-width="4" stroke-linecap="butt"/>"##);
        let _ =
            writeln!(s, r##"<path d="{d}" fill="none" stroke="#b8b8b8" stroke-width="2" stroke-linecap="round"/>"##);
        let _ =
            writeln!(s, r##"<path d="{d1}" fill="none" stroke="#c9b27c" stroke-width="2" stroke-linecap="round"/>"##);
        let _ = writeln!(
            s,
            r##"<path d="{tunnels}" fill="none" stroke="#9a9a9a" stroke-width="2" stroke-dasharray="4 3"/>"##
        );
    }
    // Road segments in tunnels and on bridges, by their ends, to mark the routes that use them.
    let mut structure: std::collections::HashMap<[u64; 4], (bool, bool)> = std::collections::HashMap::new();
    for r in map.roads.iter().filter(|r| r.bridge || r.tunnel) {
        for w in r.points.windows(2) {
            let key =
                |a: geo::Coord<f64>, b: geo::Coord<f64>| [a.x.to_bits(), a.y.to_bits(), b.x.to_bits(), b.y.to_bits()];
            structure.insert(key(w[0], w[1]), (r.bridge, r.tunnel));
            structure.insert(key(w[1], w[0]), (r.bridge, r.tunnel));
        }
    }
    let colors = ["#1f5fbf", "#d9480f", "#2b8a3e", "#862e9c", "#e67700", "#0b7285"];
    for (i, (r, q)) in results.iter().zip(&map.queries).enumerate() {
        let c = colors[i % colors.len()];
        if !r.legs.is_empty() {
            for leg in &r.legs {
                let pts = points_attr(&f, &leg.via_points);
                let dash =
                    if leg.kind == viaplan_planner::LegKind::OffRoad { r#" stroke-dasharray="7 5""# } else { "" };
                let _ = writeln!(
                    s,
                    r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="3"{dash} stroke-linejoin="round"/>"#,
                    pts
                );
                // The pieces of the route on bridges (dark edges) and in tunnels (white dashes).
                if leg.kind == viaplan_planner::LegKind::Road {
                    for w in leg.via_points.windows(2) {
                        let key = [w[0].x.to_bits(), w[0].y.to_bits(), w[1].x.to_bits(), w[1].y.to_bits()];
                        let Some(&(bridge, tunnel)) = structure.get(&key) else { continue };
                        let (a, b) = (f.px(w[0]), f.px(w[1]));
                        if bridge {
                            let _ = writeln!(
                                s,
                                r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#222" stroke-width="6" stroke-opacity="0.5"/>"##,
                                a.0, a.1, b.0, b.1
                            );
                        }
                        if tunnel {
                            let _ = writeln!(
                                s,
                                r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#fff" stroke-width="1.5" stroke-dasharray="5 4"/>"##,
                                a.0, a.1, b.0, b.1
                            );
                        }
                    }
                }
            }
        } else if r.via_points.len() >= 2 {
            let pts = points_attr(&f, &r.via_points);
            let _ = writeln!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="2.5" stroke-linejoin="round"/>"#,
                pts
            );
            for p in &r.via_points[1..r.via_points.len() - 1] {
                let (x, y) = f.px(*p);
                let _ = writeln!(s, r#"<circle cx="{x:.1}" cy="{y:.1}" r="2.5" fill="{c}"/>"#);
            }
        }
        // Car-like plans: the lines and arcs actually driven (reverse dashed), the cusps, and the
        // footprint every 2 m.
        if !r.segments.is_empty() {
            for run in r.segments.chunk_by(|a, b| a.gear == b.gear) {
                let mut d = String::new();
                for (k, seg) in run.iter().enumerate() {
                    let (x0, y0) = f.px(seg.start);
                    let (x1, y1) = f.px(seg.end);
                    if k == 0 {
                        let _ = write!(d, "M{x0:.2} {y0:.2}");
                    }
                    match seg.radius {
                        Some(rad) => {
                            let large = u8::from(seg.length > std::f64::consts::PI * rad);
                            // Pixels have y down unless the map is drawn y-down: the sweep flips.
                            let ccw = seg.turn == Some("left");
                            let sweep = u8::from(ccw == map.y_down);
                            let pr = rad * f.scale;
                            let _ = write!(d, " A{pr:.2} {pr:.2} 0 {large} {sweep} {x1:.2} {y1:.2}");
                        }
                        None => {
                            let _ = write!(d, " L{x1:.2} {y1:.2}");
                        }
                    }
                }
                let dash = if run[0].gear == Gear::Reverse { r#" stroke-dasharray="5 3""# } else { "" };
                let _ = writeln!(
                    s,
                    r#"<path d="{d}" fill="none" stroke="{c}" stroke-width="1.5" stroke-opacity="0.9"{dash}/>"#
                );
            }
            for p in &r.cusps {
                let (x, y) = f.px(*p);
                let _ = writeln!(
                    s,
                    r#"<rect x="{:.1}" y="{:.1}" width="7" height="7" transform="rotate(45 {x:.1} {y:.1})" fill="white" stroke="{c}" stroke-width="1.5"/>"#,
                    x - 3.5,
                    y - 3.5
                );
            }
            if let Some(v) = map.vehicle {
                // A footprint whenever the car has moved 2 map units since the last one.
                let fp = Footprint { length: v.length, width: v.width, rear: v.rear() };
                let mut last: Option<(f64, f64)> = None;
                for pose in &r.poses {
                    if last.is_some_and(|(x, y)| (pose.0 - x).hypot(pose.1 - y) < 2.0) {
                        continue;
                    }
                    last = Some((pose.0, pose.1));
                    let ring = fp.corners(Pose::new(pose.0, pose.1, pose.2.to_radians()));
                    let pts = points_attr(&f, &ring);
                    let _ = writeln!(
                        s,
                        r#"<polygon points="{pts}" fill="none" stroke="{c}" stroke-opacity="0.45" stroke-width="0.8"/>"#
                    );
                }
            }
        }
        if let Some(p) = r.blocked_at {
            // Where a car's drive got stuck: a red cross.
            let (x, y) = f.px(p);
            let _ = writeln!(
                s,
                r##"<path d="M{:.1} {:.1} L{:.1} {:.1} M{:.1} {:.1} L{:.1} {:.1}" stroke="#c0392b" stroke-width="2.5"/>"##,
                x - 6.0,
                y - 6.0,
                x + 6.0,
                y + 6.0,
                x - 6.0,
                y + 6.0,
                x + 6.0,
                y - 6.0
            );
        }
        for ring in &r.pseudo_obstacles {
            let pts = points_attr(&f, ring);
            let _ = writeln!(
                s,
                r#"<polygon points="{}" fill="{c}" fill-opacity="0.08" stroke="{c}" stroke-dasharray="3 3" stroke-width="1"/>"#,
                pts
            );
        }
        let (sx, sy) = f.px(q.start);
        let (gx, gy) = f.px(q.goal);
        let _ = writeln!(
            s,
            r##"<circle cx="{sx:.1}" cy="{sy:.1}" r="5" fill="#2f9e44" stroke="#fff"/><text x="{:.1}" y="{:.1}" font-size="11">S{i}</text>"##,
            sx + 6.0,
            sy - 6.0
        );
        let _ = writeln!(
            s,
            r##"<rect x="{:.1}" y="{:.1}" width="9" height="9" fill="#e03131" stroke="#fff"/><text x="{:.1}" y="{:.1}" font-size="11">G{i}</text>"##,
            gx - 4.5,
            gy - 4.5,
            gx + 6.0,
            gy - 6.0
        );
    }
    s.push_str("</g>\n");
    let legend = if map.roads.is_empty() {
        "dark: obstacles; pink: grown obstacles (configuration space); lines: planned paths; green dot: start; red square: goal"
    } else {
        "dark: buildings/obstacles; blue: water; grey: roads (tan: one-way; dark edge: bridge; dashed: tunnel); solid: on-road legs (white dashes: in a tunnel); dashed: off-road legs; green dot: start; red square: goal"
    };
    let _ = writeln!(s, r##"<text x="10" y="{:.0}" font-size="11" fill="#444">{legend}</text>"##, h - 22.0);
    if let Some(a) = &map.attribution {
        let _ = writeln!(s, r##"<text x="10" y="{:.0}" font-size="11" fill="#444">{}</text>"##, h - 8.0, escape(a));
    }
    s.push_str("</svg>\n");
    s
}
