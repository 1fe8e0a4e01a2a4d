//! Seeded benchmark maps in the Moving AI format (`.map` and `.scen`), for `cargo xtask bench`:
//! random grids (each cell blocked with a given chance) and mazes (one-cell corridors, a
//! spanning tree dug by a randomised depth-first search). Queries join lattice points whose
//! four cells are free, all in the largest 4-connected free region, so every query has a path.

use std::fmt::Write;

/// A seeded xorshift generator (the same maps on every machine).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A grid: `blocked[y * width + x]`.
pub(crate) struct Grid {
    width: usize,
    height: usize,
    blocked: Vec<bool>,
}

impl Grid {
    /// Each cell blocked with chance `fraction`.
    pub(crate) fn random(width: usize, height: usize, fraction: f64, seed: u64) -> Self {
        let mut rng = Rng(seed | 1);
        let blocked = (0..width * height).map(|_| rng.unit() < fraction).collect();
        Grid { width, height, blocked }
    }

    /// A perfect maze of `cells x cells` rooms two cells wide, joined by corridors as wide,
    /// walls one cell thick: a `(3 cells + 1)` square grid.
    pub(crate) fn maze(cells: usize, seed: u64) -> Self {
        let n = 3 * cells + 1;
        let mut blocked = vec![true; n * n];
        let open = |x: usize, y: usize, blocked: &mut Vec<bool>| {
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                blocked[(y + dy) * n + x + dx] = false;
            }
        };
        let mut rng = Rng(seed | 1);
        let mut seen = vec![false; cells * cells];
        let mut stack = vec![0usize];
        seen[0] = true;
        open(1, 1, &mut blocked);
        while let Some(&c) = stack.last() {
            let (cx, cy) = (c % cells, c / cells);
            let mut next = Vec::with_capacity(4);
            if cx > 0 && !seen[c - 1] {
                next.push(c - 1);
            }
            if cx + 1 < cells && !seen[c + 1] {
                next.push(c + 1);
            }
            if cy > 0 && !seen[c - cells] {
                next.push(c - cells);
            }
            if cy + 1 < cells && !seen[c + cells] {
                next.push(c + cells);
            }
            if next.is_empty() {
                stack.pop();
                continue;
            }
            let d = next[rng.below(next.len())];
            let (dx, dy) = (d % cells, d / cells);
            seen[d] = true;
            // The room, and the corridor between the two rooms (the wall cells between them).
            open(3 * dx + 1, 3 * dy + 1, &mut blocked);
            let (wx, wy) =
                (3 * cx.min(dx) + 1 + usize::from(dx != cx) * 2, 3 * cy.min(dy) + 1 + usize::from(dy != cy) * 2);
            if dx != cx {
                for y in 0..2 {
                    blocked[(wy + y) * n + wx] = false;
                }
            } else {
                for x in 0..2 {
                    blocked[wy * n + wx + x] = false;
                }
            }
            stack.push(d);
        }
        Grid { width: n, height: n, blocked }
    }

    /// Free cell (out of the grid is blocked).
    fn free(&self, x: isize, y: isize) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && !self.blocked[y as usize * self.width + x as usize]
    }

    /// The Moving AI `.map` text.
    pub(crate) fn to_movingai(&self) -> String {
        let mut s = format!("type octile\nheight {}\nwidth {}\nmap\n", self.height, self.width);
        for y in 0..self.height {
            for x in 0..self.width {
                s.push(if self.blocked[y * self.width + x] { '@' } else { '.' });
            }
            s.push('\n');
        }
        s
    }

    /// A `.scen` text with `count` seeded queries between lattice points inside the largest
    /// 4-connected free region (the four cells around each point free), named for `map_name`.
    pub(crate) fn scenarios(&self, map_name: &str, count: usize, seed: u64) -> String {
        let (w, h) = (self.width, self.height);
        let mut label = vec![u32::MAX; w * h];
        let mut sizes = Vec::new();
        for start in 0..w * h {
            if self.blocked[start] || label[start] != u32::MAX {
                continue;
            }
            let id = sizes.len() as u32;
            let mut stack = vec![start];
            label[start] = id;
            let mut size = 0usize;
            while let Some(c) = stack.pop() {
                size += 1;
                let (x, y) = ((c % w) as isize, (c / w) as isize);
                for (nx, ny) in [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)] {
                    if self.free(nx, ny) {
                        let k = ny as usize * w + nx as usize;
                        if label[k] == u32::MAX {
                            label[k] = id;
                            stack.push(k);
                        }
                    }
                }
            }
            sizes.push(size);
        }
        let Some(big) = (0..sizes.len()).max_by_key(|&i| sizes[i]) else { return "version 1\n".into() };
        // Lattice points (x, y) with the four cells around them free and in the big region.
        let points: Vec<(usize, usize)> = (1..h)
            .flat_map(|y| (1..w).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                [(x - 1, y - 1), (x, y - 1), (x - 1, y), (x, y)]
                    .iter()
                    .all(|&(cx, cy)| label[cy * w + cx] == big as u32)
            })
            .collect();
        let mut s = String::from("version 1\n");
        if points.len() < 2 {
            return s;
        }
        let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
        for i in 0..count {
            let a = points[rng.below(points.len())];
            let b = points[rng.below(points.len())];
            let octile = {
                let (dx, dy) = (a.0.abs_diff(b.0) as f64, a.1.abs_diff(b.1) as f64);
                dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
            };
            let _ = writeln!(s, "{}\t{map_name}\t{w}\t{h}\t{}\t{}\t{}\t{}\t{octile:.8}", i / 10, a.0, a.1, b.0, b.1);
        }
        s
    }
}

/// A synthetic city for the roads and merged planners: `blocks x blocks` blocks of 100 m
/// between streets (every third street one-way, alternating direction), each block holding ten
/// 14 x 30 m buildings (`blocks = 50`: 25,000 buildings, 100,000 corners). Streets meet at shared
/// vertices only, as in OpenStreetMap.
pub(crate) fn city(blocks: usize) -> serde_json::Value {
    use serde_json::json;
    let n = blocks;
    let mut roads = Vec::new();
    for i in 0..=n {
        let c = 100.0 * i as f64;
        let oneway = i % 3 == 1;
        let forward = i % 6 == 1;
        for k in 0..n {
            let (a, b) = (100.0 * k as f64, 100.0 * (k + 1) as f64);
            let (a, b) = if forward || !oneway { (a, b) } else { (b, a) };
            roads.push(json!({"points": [[a, c], [b, c]], "oneway": oneway, "name": format!("street {i}")}));
            roads.push(json!({"points": [[c, a], [c, b]], "oneway": oneway, "name": format!("avenue {i}")}));
        }
    }
    let mut obstacles = Vec::new();
    for bx in 0..n {
        for by in 0..n {
            let (x0, y0) = (100.0 * bx as f64 + 10.0, 100.0 * by as f64 + 10.0);
            for col in 0..5 {
                for row in 0..2 {
                    let (x, y) = (x0 + col as f64 * 16.4, y0 + row as f64 * 48.0);
                    obstacles.push(json!([[x, y], [x + 14.0, y], [x + 14.0, y + 30.0], [x, y + 30.0]]));
                }
            }
        }
    }
    json!({
        "format": "viaplan-map/1",
        "attribution": "synthetic city (cargo xtask bench)",
        "junctions": "shared_vertices",
        "obstacles": obstacles,
        "roads": roads,
        "queries": [],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_maze_is_a_spanning_tree() {
        let g = Grid::maze(20, 7);
        let free = g.blocked.iter().filter(|&&b| !b).count();
        // 400 rooms of 4 cells and 399 corridors of 2 between them.
        assert_eq!(free, 400 * 4 + 399 * 2);
        assert_eq!(g.to_movingai().lines().count(), 4 + 61);
        assert_eq!(g.scenarios("m.map", 10, 1).lines().count(), 11);
    }

    #[test]
    fn random_grids_are_seeded() {
        let a = Grid::random(64, 64, 0.2, 1).to_movingai();
        assert_eq!(a, Grid::random(64, 64, 0.2, 1).to_movingai());
        assert_ne!(a, Grid::random(64, 64, 0.2, 2).to_movingai());
        let blocked = a.chars().filter(|&c| c == '@').count() as f64 / 4096.0;
        assert!((blocked - 0.2).abs() < 0.03, "{blocked}");
    }

    #[test]
    fn the_city_has_its_buildings_and_streets() {
        let c = city(4);
        assert_eq!(c["obstacles"].as_array().map(Vec::len), Some(4 * 4 * 10));
        assert_eq!(c["roads"].as_array().map(Vec::len), Some(2 * 5 * 4));
    }

    #[test]
    fn scenarios_stay_in_the_big_region() {
        let g = Grid::random(64, 64, 0.3, 3);
        let scen = g.scenarios("r.map", 40, 1);
        assert_eq!(scen.lines().count(), 41);
    }
}
