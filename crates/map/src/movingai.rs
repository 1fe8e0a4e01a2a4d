//! Moving AI benchmark grids (`.map`) and scenarios (`.scen`).
//!
//! Conventions (those of the published any-angle answers): cell (x, y) is the closed square
//! [x, x+1] x [y, y+1] with y growing downward; `.` and `G` are free, `@ O T S W` blocked;
//! outside the map is blocked, so the map rectangle is the boundary; a scenario's point
//! (sx, sy) is the lattice point at the top-left corner of cell (sx, sy).

use crate::{Map, MapError, Obstacle, Problem, Query};
use geo::{Coord, LineString, Polygon};
use std::collections::HashMap;
use std::path::Path;
use viaplan_geom::signed_area2;

/// A parsed Moving AI grid.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Grid {
    /// Number of columns.
    pub width: usize,
    /// Number of rows.
    pub height: usize,
    /// Row-major: `blocked[y * width + x]`.
    pub blocked: Vec<bool>,
}

/// One scenario line: start, goal and the grid (octile) optimum printed in the file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// Start lattice point.
    pub start: [f64; 2],
    /// Goal lattice point.
    pub goal: [f64; 2],
    /// The 8-connected grid optimum (column 9); not the any-angle length.
    pub octile_length: f64,
}

fn invalid(problems: Vec<Problem>) -> MapError {
    MapError::Invalid { path: None, problems }
}

impl Grid {
    /// Parses `.map` text.
    ///
    /// ```
    /// let g = viaplan_map::Grid::parse("type octile\nheight 2\nwidth 3\nmap\n.@.\n...\n").unwrap();
    /// assert!(g.blocked[1] && !g.blocked[0]);
    /// ```
    ///
    /// # Errors
    /// [`MapError::Invalid`] naming the line (and column) of a bad header, a short row or an
    /// unknown cell character.
    pub fn parse(text: &str) -> Result<Grid, MapError> {
        let mut lines = text.lines().enumerate();
        let (mut width, mut height) = (None, None);
        for (i, line) in lines.by_ref() {
            let mut words = line.split_whitespace();
            match (words.next(), words.next()) {
                (Some("map"), None) => break,
                (Some("type"), Some(_)) => {}
                (Some(k @ ("height" | "width")), Some(v)) => {
                    let n: usize = v.parse().map_err(|_| {
                        invalid(vec![Problem::new(
                            format!("line {}", i + 1),
                            format!("{k} \"{v}\" is not a whole number"),
                        )])
                    })?;
                    if k == "height" { height = Some(n) } else { width = Some(n) }
                }
                (None, _) => {}
                _ => {
                    return Err(invalid(vec![Problem::new(
                        format!("line {}", i + 1),
                        format!("unexpected header line \"{line}\""),
                    )]));
                }
            }
        }
        let (Some(width), Some(height)) = (width, height) else {
            return Err(invalid(vec![Problem::new("header", "needs \"height H\", \"width W\" and \"map\" lines")]));
        };
        if width == 0 || height == 0 || width.saturating_mul(height) > 100_000_000 {
            return Err(invalid(vec![Problem::new("header", format!("a {width} x {height} grid is not usable"))]));
        }
        let mut blocked = Vec::with_capacity(width * height);
        let mut problems = Vec::new();
        let mut rows = 0;
        for (i, line) in lines {
            if rows == height {
                if !line.trim().is_empty() {
                    problems.push(Problem::new(format!("line {}", i + 1), format!("more than {height} rows")));
                }
                break;
            }
            let row: Vec<char> = line.trim_end_matches('\r').chars().collect();
            if row.len() < width {
                problems.push(Problem::new(
                    format!("line {}", i + 1),
                    format!("row has {} cells, expected {width}", row.len()),
                ));
            }
            for x in 0..width {
                let c = row.get(x).copied().unwrap_or('@');
                blocked.push(match c {
                    '.' | 'G' => false,
                    '@' | 'O' | 'T' | 'S' | 'W' => true,
                    other => {
                        if problems.len() < 20 {
                            problems.push(Problem::new(
                                format!("line {}, column {}", i + 1, x + 1),
                                format!("unknown cell '{other}'"),
                            ));
                        }
                        true
                    }
                });
            }
            rows += 1;
        }
        if rows < height {
            problems.push(Problem::new("map", format!("has {rows} rows, the header says {height}")));
        }
        if !problems.is_empty() {
            return Err(invalid(problems));
        }
        Ok(Grid { width, height, blocked })
    }

    fn at(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && self.blocked[y as usize * self.width + x as usize]
    }

    /// The blocked cells as polygons: one polygon (with holes for enclosed free pockets) per
    /// 4-connected component; cells that touch only at a corner stay in separate rings, so the
    /// corner is a zero-width gap. Straight runs of cell edges are merged into one edge.
    pub fn obstacle_polygons(&self) -> Vec<Polygon<f64>> {
        let (w, h) = (self.width as i64, self.height as i64);
        // Component labels (4-connected).
        let mut label = vec![u32::MAX; self.blocked.len()];
        let mut ncomp = 0u32;
        let mut stack = Vec::new();
        for start in 0..self.blocked.len() {
            if !self.blocked[start] || label[start] != u32::MAX {
                continue;
            }
            label[start] = ncomp;
            stack.push(start);
            while let Some(c) = stack.pop() {
                let (x, y) = ((c % self.width) as i64, (c / self.width) as i64);
                for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                    let (nx, ny) = (x + dx, y + dy);
                    if self.at(nx, ny) {
                        let n = ny as usize * self.width + nx as usize;
                        if label[n] == u32::MAX {
                            label[n] = ncomp;
                            stack.push(n);
                        }
                    }
                }
            }
            ncomp += 1;
        }
        // Directed unit edges with the blocked cell on the left (counter-clockwise around it).
        // Vertex (x, y) is keyed as y * (w + 1) + x.
        let key = |x: i64, y: i64| (y * (w + 1) + x) as usize;
        let mut out_edges: HashMap<usize, Vec<(usize, u32)>> = HashMap::new();
        let mut edges: Vec<(usize, usize, u32)> = Vec::new();
        for y in 0..h {
            for x in 0..w {
                if !self.at(x, y) {
                    continue;
                }
                let comp = label[y as usize * self.width + x as usize];
                let mut add = |a: usize, b: usize| {
                    out_edges.entry(a).or_default().push((edges.len(), comp));
                    edges.push((a, b, comp));
                };
                if !self.at(x, y - 1) {
                    add(key(x, y), key(x + 1, y));
                }
                if !self.at(x + 1, y) {
                    add(key(x + 1, y), key(x + 1, y + 1));
                }
                if !self.at(x, y + 1) {
                    add(key(x + 1, y + 1), key(x, y + 1));
                }
                if !self.at(x - 1, y) {
                    add(key(x, y + 1), key(x, y));
                }
            }
        }
        let pos = |k: usize| Coord { x: (k % (w as usize + 1)) as f64, y: (k / (w as usize + 1)) as f64 };
        let mut used = vec![false; edges.len()];
        let mut rings: Vec<Vec<Vec<Coord<f64>>>> = vec![Vec::new(); ncomp as usize];
        for e0 in 0..edges.len() {
            if used[e0] {
                continue;
            }
            let comp = edges[e0].2;
            let mut ring = Vec::new();
            let mut e = e0;
            loop {
                used[e] = true;
                let (a, b, _) = edges[e];
                ring.push(pos(a));
                // Next edge out of b. At a pinch (two blocked cells touching at a corner, two
                // choices): if the cells belong to different components, turn left and stay
                // with this cell, so the components stay apart; if to the same component, turn
                // right and stay with the free cell, so the ring bounds one free region (the
                // exterior and a hole then touch at the corner, but no ring touches itself).
                let choices = &out_edges[&b];
                let next = if choices.len() == 1 {
                    choices[0].0
                } else {
                    let (pa, pb) = (pos(a), pos(b));
                    let d = (pb.x - pa.x, pb.y - pa.y);
                    let same = choices.iter().all(|c| c.1 == comp);
                    let turn = if same { (d.1, -d.0) } else { (-d.1, d.0) };
                    choices
                        .iter()
                        .map(|c| c.0)
                        .find(|&c| {
                            let pc = pos(edges[c].1);
                            (pc.x - pb.x, pc.y - pb.y) == turn
                        })
                        .unwrap_or(choices[0].0)
                };
                if next == e0 || used[next] {
                    break;
                }
                e = next;
            }
            rings[comp as usize].push(merge_straight(ring));
        }
        rings
            .into_iter()
            .filter(|r| !r.is_empty())
            .map(|mut rs| {
                // The exterior is the one counter-clockwise ring; the rest bound free pockets.
                let ext_i = rs.iter().position(|r| signed_area2(r) > 0.0).unwrap_or(0);
                let ext = rs.swap_remove(ext_i);
                Polygon::new(LineString::from(ext), rs.into_iter().map(LineString::from).collect())
            })
            .collect()
    }

    /// The grid as a map: the rectangle [0, W] x [0, H] as boundary and one obstacle per
    /// component of blocked cells, with `y_down` set for pictures.
    pub fn to_map(&self) -> Map {
        let (w, h) = (self.width as f64, self.height as f64);
        let boundary = Polygon::new(LineString::from(vec![(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]), vec![]);
        Map {
            boundary: Some(boundary),
            obstacles: self.obstacle_polygons().into_iter().map(Obstacle::polygon).collect(),
            y_down: true,
            ..Map::default()
        }
    }
}

fn merge_straight(ring: Vec<Coord<f64>>) -> Vec<Coord<f64>> {
    let n = ring.len();
    (0..n)
        .filter(|&i| {
            let (a, b, c) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
            (b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x) != 0.0
        })
        .map(|i| ring[i])
        .collect()
}

/// Parses `.scen` text (a `version` line, then bucket, map, width, height, sx, sy, gx, gy,
/// optimal length per line).
///
/// # Errors
/// [`MapError::Invalid`] naming the line of a malformed row.
pub fn parse_scenarios(text: &str) -> Result<Vec<Scenario>, MapError> {
    let mut out = Vec::new();
    let mut problems = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with("version") {
            continue;
        }
        let f: Vec<&str> = line.split('\t').flat_map(|s| s.split(' ')).filter(|s| !s.is_empty()).collect();
        let nums: Option<Vec<f64>> =
            if f.len() >= 9 { f[f.len() - 5..].iter().map(|s| s.parse().ok()).collect() } else { None };
        match nums {
            Some(n) => out.push(Scenario { start: [n[0], n[1]], goal: [n[2], n[3]], octile_length: n[4] }),
            None => problems.push(Problem::new(
                format!("line {}", i + 1),
                "expected 9 fields: bucket map width height sx sy gx gy length",
            )),
        }
    }
    if problems.is_empty() { Ok(out) } else { Err(invalid(problems)) }
}

/// Imports a Moving AI map (and, optionally, its scenarios as queries).
///
/// # Errors
/// [`MapError::Io`] for unreadable files, [`MapError::Invalid`] (with the file name) for
/// malformed ones.
pub fn import_movingai(map: impl AsRef<Path>, scen: Option<&Path>) -> Result<Map, MapError> {
    let read = |p: &Path| std::fs::read_to_string(p).map_err(|source| MapError::Io { path: p.to_owned(), source });
    let map_path = map.as_ref();
    let grid = Grid::parse(&read(map_path)?).map_err(|e| e.in_file(map_path))?;
    let mut m = grid.to_map();
    m.attribution = Some(format!(
        "Moving AI Lab benchmark map {} (N. Sturtevant, Benchmarks for Grid-Based Pathfinding, 2012)",
        map_path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default()
    ));
    if let Some(s) = scen {
        let scen = parse_scenarios(&read(s)?).map_err(|e| e.in_file(s))?;
        m.queries = scen.iter().map(|q| Query::new(q.start, q.goal)).collect();
    }
    Ok(m)
}
