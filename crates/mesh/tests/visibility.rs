//! Triangular expansion against the exact segment test of every pair, and the faces against
//! the exact point test.

use geo::{Coord, LineString, Polygon};
use proptest::prelude::*;
use viaplan_geom::FreeSpace;
use viaplan_mesh::{FreeMesh, NodeView};

/// Random rectangles and triangles on a coarse lattice (touching, overlapping, sharing edges,
/// collinear), some turned by 30 degrees.
fn scene() -> impl Strategy<Value = Vec<Polygon<f64>>> {
    prop::collection::vec((0i32..16, 0i32..16, 1i32..5, 1i32..5, 0u8..4, any::<bool>()), 1..18).prop_map(|v| {
        v.into_iter()
            .map(|(x, y, w, h, shape, turn)| {
                let (x, y, w, h) = (x as f64, y as f64, w as f64, h as f64);
                let mut pts: Vec<Coord<f64>> = if shape == 0 {
                    vec![Coord { x: 0.0, y: 0.0 }, Coord { x: w, y: 0.0 }, Coord { x: 0.0, y: h }]
                } else if shape == 3 {
                    // Two boxes touching at a corner, traced as one ring that comes into the
                    // corner from below and leaves to the right (as a grid map's tracer may).
                    [(0.0, 0.0), (w, 0.0), (w, h), (2.0 * w, h), (2.0 * w, 2.0 * h), (w, 2.0 * h), (w, h), (0.0, h)]
                        .map(|(x, y)| Coord { x, y })
                        .to_vec()
                } else {
                    vec![Coord { x: 0.0, y: 0.0 }, Coord { x: w, y: 0.0 }, Coord { x: w, y: h }, Coord { x: 0.0, y: h }]
                };
                let (s, c) = if turn && shape == 2 { 30f64.to_radians().sin_cos() } else { (0.0, 1.0) };
                for p in &mut pts {
                    *p = Coord { x: x + p.x * c - p.y * s, y: y + p.x * s + p.y * c };
                }
                Polygon::new(LineString::from(pts), vec![])
            })
            .collect()
    })
}

/// Points on the quarter lattice (where the triangulation's edges and vertices lie), then every
/// corner and side midpoint of `obstacles`.
fn lattice_corners_midpoints(points: &[(i32, i32)], obstacles: &[Polygon<f64>]) -> Vec<Coord<f64>> {
    let mut out: Vec<Coord<f64>> =
        points.iter().map(|&(x, y)| Coord { x: f64::from(x) * 0.25, y: f64::from(y) * 0.25 }).collect();
    for o in obstacles {
        for w in o.exterior().0.windows(2) {
            out.push(w[0]);
            out.push(Coord { x: 0.5 * (w[0].x + w[1].x), y: 0.5 * (w[0].y + w[1].y) });
        }
    }
    out
}

fn free_space(obstacles: &[Polygon<f64>], bounded: bool) -> FreeSpace {
    let b = Polygon::new(LineString::from(vec![(-1.0, -1.0), (21.0, -1.0), (21.0, 21.0), (-1.0, 21.0)]), vec![]);
    FreeSpace::new(obstacles, if bounded { Some(std::slice::from_ref(&b)) } else { None })
}

/// Checks the expansion from `p` (a vertex when `v` is given) against every vertex.
fn check(fs: &FreeSpace, mesh: &FreeMesh, p: Coord<f64>, v: Option<u32>) -> Result<(), TestCaseError> {
    let mut seen: Vec<(u32, bool)> = Vec::new();
    match v {
        Some(v) => mesh.visible_from_vertex(fs, v, None, |w, c| seen.push((w, c))),
        None => {
            if !mesh.visible_from_point(fs, p, |w, c| seen.push((w, c))) {
                // Outside the frame (seven times the map's box): the caller's fallback.
                let b = fs.bbox().expect("a map");
                prop_assert!(p.x < b.min().x || p.y < b.min().y || p.x > b.max().x || p.y > b.max().y);
                return Ok(());
            }
        }
    }
    check_reports(fs, p, &seen, "the expansion")
}

/// Checks the vertices reported from `p` (with their `certain` flags; `by` names what reported
/// them) against the exact segment test of every vertex: each one `p` sees is reported, and each
/// reported certainly clear is.
fn check_reports(fs: &FreeSpace, p: Coord<f64>, seen: &[(u32, bool)], by: &str) -> Result<(), TestCaseError> {
    let cp = fs.cone_at(p);
    for (w, &q) in fs.vertices().iter().enumerate() {
        if q == p {
            continue;
        }
        let free = fs.segment_free(p, &cp, q, &fs.cone_at(q));
        let reported: Vec<bool> = seen.iter().filter(|s| s.0 == w as u32).map(|s| s.1).collect();
        if free {
            prop_assert!(!reported.is_empty(), "{:?} sees {:?} but {} missed it", p, q, by);
        }
        if reported.iter().any(|&c| c) {
            prop_assert!(free, "{:?} to {:?} reported certainly clear but it is not", p, q);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    #[test]
    fn expansion_finds_every_visible_vertex(
        obstacles in scene(),
        bounded in any::<bool>(),
        points in prop::collection::vec((-2i32..44, -2i32..44), 1..6),
    ) {
        let fs = free_space(&obstacles, bounded);
        let mesh = FreeMesh::new(&fs).expect("mesh");
        for v in 0..fs.vertices().len() {
            let p = fs.vertices()[v];
            if fs.vertex_cone(v).is_free() {
                check(&fs, &mesh, p, Some(v as u32))?;
            }
        }
        for (x, y) in points {
            let p = Coord { x: x as f64 * 0.5, y: y as f64 * 0.5 };
            if fs.point_free(p) {
                check(&fs, &mesh, p, None)?;
            }
        }
    }
}

/// Checks the upward view of vertex `v` (no tangent filter, relay or reach): it reports every
/// vertex above `v`, or level with it and to its right, that the exact segment test sees, and
/// nothing else.
fn check_upward(fs: &FreeSpace, mesh: &FreeMesh, v: u32) -> Result<(), TestCaseError> {
    let p = fs.vertices()[v as usize];
    let up = |q: Coord<f64>| q.y > p.y || (q.y == p.y && q.x > p.x);
    // A wedge of no width blocks no direction.
    let view = NodeView { tangent: (p, p), relay: &|_| false, reach: f64::INFINITY, upward: true };
    let mut seen: Vec<(u32, bool)> = Vec::new();
    mesh.visible_from_node(fs, v, &view, |w, c| seen.push((w, c)));
    let cp = fs.cone_at(p);
    let free = |q: Coord<f64>| fs.segment_free(p, &cp, q, &fs.cone_at(q));
    for &(w, certain) in &seen {
        let q = fs.vertices()[w as usize];
        prop_assert!(up(q), "{:?} reported {:?}, which is not upward", p, q);
        prop_assert!(!certain || free(q), "{:?} to {:?} reported certainly clear but it is not", p, q);
    }
    for (w, &q) in fs.vertices().iter().enumerate() {
        if q != p && up(q) && free(q) {
            prop_assert!(seen.iter().any(|s| s.0 == w as u32), "{:?} sees {:?} upward but missed it", p, q);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// A node's upward view (half of its view, for a visibility graph) against the exact
    /// segment test: every upward vertex seen, none other, every certain report clear.
    #[test]
    fn the_upward_view_is_the_upward_half_of_the_view(obstacles in scene(), bounded in any::<bool>()) {
        let fs = free_space(&obstacles, bounded);
        let mesh = FreeMesh::new(&fs).expect("mesh");
        for v in 0..fs.vertices().len() {
            if fs.vertex_cone(v).is_free() {
                check_upward(&fs, &mesh, v as u32)?;
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// The view walked towards a goal in small steps: every vertex handed out after the
    /// frontier's bound was `b` is at least `b` from the point and the goal together, and
    /// walked to the end it is the whole view (every visible vertex, certain ones clear).
    #[test]
    fn a_view_walked_towards_a_goal_keeps_its_bound_and_sees_everything(
        obstacles in scene(),
        bounded in any::<bool>(),
        points in prop::collection::vec(((-2i32..44, -2i32..44), (-2i32..44, -2i32..44)), 1..6),
        step in 0.0f64..3.0,
    ) {
        let fs = free_space(&obstacles, bounded);
        let mesh = FreeMesh::new(&fs).expect("mesh");
        for ((x, y), (gx, gy)) in points {
            let p = Coord { x: x as f64 * 0.5, y: y as f64 * 0.5 };
            let g = Coord { x: gx as f64 * 0.5, y: gy as f64 * 0.5 };
            if !fs.point_free(p) {
                continue;
            }
            let Some(mut view) = mesh.view_towards(&fs, &mesh.spot(p), g) else { continue };
            let d = |a: Coord<f64>, b: Coord<f64>| (a.x - b.x).hypot(a.y - b.y);
            let mut seen: Vec<(u32, bool)> = Vec::new();
            // The corners of the faces around the point come out first, whatever their bound.
            view.advance(f64::NEG_INFINITY, |w, c| seen.push((w, c)));
            while let Some(b) = view.bound() {
                let mut batch = Vec::new();
                view.advance(b + step, |w, c| batch.push((w, c)));
                for &(w, _) in &batch {
                    let q = fs.vertices()[w as usize];
                    prop_assert!(d(p, q) + d(q, g) >= b * (1.0 - 1e-9), "{:?} -> {:?} -> {:?} below {}", p, q, g, b);
                }
                seen.extend(batch);
            }
            check_reports(&fs, p, &seen, &format!("the walk towards {g:?}"))?;
        }
    }
}

#[test]
fn overlapping_obstacles_leave_edges_out_and_mark_their_faces() {
    let sq = |x: f64, y: f64| {
        Polygon::new(LineString::from(vec![(x, y), (x + 2.0, y), (x + 2.0, y + 2.0), (x, y + 2.0)]), vec![])
    };
    let fs = FreeSpace::new(&[sq(0.0, 0.0), sq(1.0, 1.0)], None);
    let mesh = FreeMesh::new(&fs).expect("mesh");
    assert!(mesh.skipped_edges() > 0);
    assert!(mesh.mixed_faces() > 0);
    let apart = FreeSpace::new(&[sq(0.0, 0.0), sq(3.0, 0.0)], None);
    let mesh = FreeMesh::new(&apart).expect("mesh");
    assert_eq!((mesh.skipped_edges(), mesh.mixed_faces()), (0, 0));
}

#[test]
fn huge_coordinates_are_refused_with_the_vertex() {
    let big = Polygon::new(LineString::from(vec![(0.0, 0.0), (1e61, 0.0), (0.0, 1.0)]), vec![]);
    let fs = FreeSpace::new(&[big], None);
    let i = fs.vertices().iter().position(|v| v.x == 1e61).expect("the vertex");
    let err = FreeMesh::new(&fs).expect_err("too big");
    assert!(err.to_string().contains(&format!("vertex {i} at (")), "{err}");
}

/// Overlapping rectangles whose edges cross (one edge left out of the triangulation), a turned
/// square and a boundary: every vertex and a point at the crossing, against the exact test.
#[test]
fn crossing_edges_and_a_start_on_the_crossing() {
    let r = |x: f64, y: f64, w: f64, h: f64| {
        Polygon::new(LineString::from(vec![(x, y), (x + w, y), (x + w, y + h), (x, y + h)]), vec![])
    };
    let (s, c) = 30f64.to_radians().sin_cos();
    let t: Vec<Coord<f64>> = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
        .iter()
        .map(|&(x, y)| Coord { x: 2.0 + x * c - y * s, y: 5.0 + x * s + y * c })
        .collect();
    let b = r(0.0, 0.0, 20.0, 20.0);
    let obstacles = [
        r(8.0, 0.0, 3.0, 4.0),
        r(0.0, 0.0, 2.0, 3.0),
        Polygon::new(LineString::from(t), vec![]),
        r(0.0, 2.0, 1.0, 3.0),
    ];
    let fs = FreeSpace::new(&obstacles, Some(std::slice::from_ref(&b)));
    let mesh = FreeMesh::new(&fs).expect("mesh");
    assert_eq!(mesh.skipped_edges(), 1);
    for v in 0..fs.vertices().len() {
        if fs.vertex_cone(v).is_free() {
            check(&fs, &mesh, fs.vertices()[v], Some(v as u32)).expect("vertex");
        }
    }
    for p in [Coord { x: 2.5, y: 0.5 }, Coord { x: 1.0, y: 3.0 }] {
        check(&fs, &mesh, p, None).expect("point");
    }
}

/// A triangle overlapping a rectangle: the ray from (3, 13) slides along the triangle's
/// hypotenuse, which runs through the rectangle (its crossing edge left out of the mesh). Found
/// by the graph's property test.
#[test]
fn sliding_along_an_edge_through_an_overlap_is_not_certain() {
    let poly = |p: &[(f64, f64)]| Polygon::new(LineString::from(p.to_vec()), vec![]);
    let obstacles = [
        poly(&[(0.0, 11.0), (3.0, 11.0), (3.0, 13.0), (0.0, 13.0)]),
        poly(&[(4.0, 7.0), (5.0, 7.0), (4.0, 10.0)]),
        poly(&[(1.0, 8.0), (5.0, 8.0), (5.0, 9.0), (1.0, 9.0)]),
    ];
    let fs = free_space(&obstacles, true);
    let mesh = FreeMesh::new(&fs).expect("mesh");
    assert!(mesh.skipped_edges() > 0);
    for v in 0..fs.vertices().len() {
        if fs.vertex_cone(v).is_free() {
            check(&fs, &mesh, fs.vertices()[v], Some(v as u32)).expect("vertex");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    /// The faces cover exactly the free space: a point strictly inside a face marked free is
    /// free, one inside a face marked blocked is not (faces of overlapping obstacles say
    /// neither), and every point of the map lies in some face.
    #[test]
    fn faces_cover_exactly_the_free_space(
        obstacles in scene(),
        bounded in any::<bool>(),
        points in prop::collection::vec((-4i32..88, -4i32..88), 1..40),
    ) {
        let fs = free_space(&obstacles, bounded);
        let mesh = FreeMesh::new(&fs).expect("mesh");
        for (x, y) in points {
            let p = Coord { x: f64::from(x) * 0.25 + 0.01, y: f64::from(y) * 0.25 + 0.003 };
            match mesh.free_at(p) {
                Some(free) => prop_assert_eq!(free, fs.point_free(p), "{:?}", p),
                None => prop_assert!(mesh.mixed_faces() > 0 || !mesh.covers(p), "{:?} in no decided face", p),
            }
            // On the lattice itself, where the triangulation's edges and vertices lie: a point
            // said free is free and open in every direction, as the exact cone has it.
            let p = Coord { x: f64::from(x) * 0.25, y: f64::from(y) * 0.25 };
            if let Some(free) = mesh.free_at(p) {
                prop_assert_eq!(free, fs.point_free(p), "{:?}", p);
                let exact = fs.cone_at(p);
                for k in 0..16 {
                    let a = f64::from(k) * std::f64::consts::TAU / 16.0 + 0.1;
                    let q = Coord { x: p.x + a.cos(), y: p.y + a.sin() };
                    prop_assert_eq!(exact.free_sector(q).is_some(), free, "{:?} towards {:?}", p, q);
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    /// The mesh's cone (open in free faces, a half-plane on a wall, the stored cone at a
    /// vertex) is the exact cone: free in the same directions, with the same directions in one
    /// sector, at lattice points (on edges and vertices of the triangulation), obstacle
    /// corners and side midpoints; directions in 16 turns and towards every corner (along
    /// the sides through the point).
    #[test]
    fn mesh_cone_is_the_exact_cone(
        obstacles in scene(),
        bounded in any::<bool>(),
        points in prop::collection::vec((-4i32..88, -4i32..88), 1..30),
    ) {
        let fs = free_space(&obstacles, bounded);
        let mesh = FreeMesh::new(&fs).expect("mesh");
        let at = lattice_corners_midpoints(&points, &obstacles);
        let mut towards: Vec<Coord<f64>> = fs.vertices().to_vec();
        for p in at {
            let (exact, cone) = (fs.cone_at(p), mesh.cone_at(&fs, p));
            prop_assert_eq!(exact.is_free(), cone.is_free(), "{:?}", p);
            towards.truncate(fs.vertices().len());
            for k in 0..16 {
                let a = f64::from(k) * std::f64::consts::TAU / 16.0 + 0.1;
                towards.push(Coord { x: p.x + a.cos(), y: p.y + a.sin() });
            }
            let sectors: Vec<_> = towards.iter().filter(|&&q| q != p).map(|&q| (exact.free_sector(q), cone.free_sector(q), q)).collect();
            for (i, &(e, c, q)) in sectors.iter().enumerate() {
                prop_assert_eq!(e.is_some(), c.is_some(), "{:?} towards {:?}", p, q);
                for &(e2, c2, q2) in &sectors[..i] {
                    prop_assert_eq!(e.is_some() && e == e2, c.is_some() && c == c2, "{:?} towards {:?} and {:?}", p, q, q2);
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// Every point seen from a free point (inside the mesh's frame) lies in a face the expansion
    /// walks: lattice points,
    /// obstacle corners, and points along obstacle sides and on the segments between corners.
    #[test]
    fn every_point_seen_lies_in_a_face_walked(
        obstacles in scene(),
        bounded in any::<bool>(),
        from in prop::collection::vec((-2i32..44, -2i32..44), 1..4),
        to in prop::collection::vec((-4i32..88, -4i32..88), 1..40),
    ) {
        let fs = free_space(&obstacles, bounded);
        let mesh = FreeMesh::new(&fs).expect("mesh");
        let targets = lattice_corners_midpoints(&to, &obstacles);
        for (x, y) in from {
            let p = Coord { x: x as f64 * 0.5, y: y as f64 * 0.5 };
            if !fs.point_free(p) {
                continue;
            }
            // Points on the lines from p through every corner, beyond it: seen along an edge.
            let mut all = targets.clone();
            for v in fs.vertices() {
                all.push(Coord { x: 2.0 * v.x - p.x, y: 2.0 * v.y - p.y });
            }
            let Some(walked) = mesh.faces_seen_from_point(&fs, p, |_, _| {}) else { continue };
            let cp = fs.cone_at(p);
            for &q in &all {
                let cq = fs.cone_at(q);
                if q != p && cq.is_free() && fs.segment_free(p, &cp, q, &cq) {
                    let faces = mesh.faces_at(q);
                    if faces.is_empty() {
                        continue; // outside the frame: not the mesh's to cull
                    }
                    prop_assert!(
                        faces.iter().any(|f| walked.binary_search(f).is_ok()),
                        "{:?} sees {:?}, in faces {:?}, none walked", p, q, faces
                    );
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// The straight walk through the faces agrees with the exact segment test whenever it
    /// decides: between lattice points, corners and side midpoints.
    #[test]
    fn the_straight_walk_agrees_with_the_segment_test(
        obstacles in scene(),
        bounded in any::<bool>(),
        points in prop::collection::vec((-4i32..88, -4i32..88), 2..30),
    ) {
        let fs = free_space(&obstacles, bounded);
        let mesh = FreeMesh::new(&fs).expect("mesh");
        let mut pts = lattice_corners_midpoints(&points, &obstacles[..obstacles.len().min(3)]);
        // Two points just left of the map's box (inside the mesh's frame), at coordinates no
        // vertex or edge of the lattice scene passes through: strictly inside the frame's
        // faces (free, or blocked outside a boundary), so the walk between them decides and
        // the test is never vacuous.
        let bb = fs.bbox().expect("a map");
        let w = bb.width().max(bb.height());
        pts.push(Coord { x: bb.min().x - 0.137 * w, y: bb.min().y - 0.129 * w });
        pts.push(Coord { x: bb.min().x - 0.137 * w, y: bb.max().y + 0.171 * w });
        let mut decided = 0;
        for (i, &a) in pts.iter().enumerate() {
            for &b in &pts[i + 1..] {
                let (ca, cb) = (fs.cone_at(a), fs.cone_at(b));
                let exact = ca.is_free() && cb.is_free() && fs.segment_free(a, &ca, b, &cb);
                // Walked on through the vertices on the segment too: decides at least as
                // often, and agrees.
                let walk = mesh.walk_segment(a, b);
                let through = mesh.walk_segment_through(&fs, &mesh.spot(a), b);
                if let Some(through) = through {
                    prop_assert_eq!(through, exact, "through, {:?} to {:?}", a, b);
                }
                let Some(walk) = walk else { continue };
                prop_assert_eq!(Some(walk), through, "{:?} to {:?}", a, b);
                decided += 1;
                prop_assert_eq!(walk, exact, "{:?} to {:?}", a, b);
            }
        }
        prop_assert!(decided > 0, "no walk decided");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// The faces a segment crosses hold every point of it (sampled at sixteenths, which the
    /// quarter lattice makes exact points of the segment; a sample that rounding put beside a
    /// segment between other corners is skipped), between lattice points and corners; sorted,
    /// each once; `None` only with an end outside the frame.
    #[test]
    fn the_faces_a_segment_crosses_hold_all_of_it(
        obstacles in scene(),
        bounded in any::<bool>(),
        points in prop::collection::vec((-4i32..88, -4i32..88), 2..12),
    ) {
        let fs = free_space(&obstacles, bounded);
        let mesh = FreeMesh::new(&fs).expect("mesh");
        let mut pts: Vec<Coord<f64>> = points.iter().map(|&(x, y)| Coord { x: x as f64 * 0.25, y: y as f64 * 0.25 }).collect();
        if let Some(o) = obstacles.first() {
            pts.extend(o.exterior().0.iter().take(3).copied());
        }
        for (i, &a) in pts.iter().enumerate() {
            for &b in &pts[i + 1..] {
                let Some(crossed) = mesh.faces_crossed(a, b) else {
                    prop_assert!(!mesh.covers(a) || !mesh.covers(b));
                    continue;
                };
                prop_assert!(crossed.windows(2).all(|w| w[0] < w[1]));
                // Points along the segment, at sixteenths (exact where the lattice allows).
                for k in 0..=16 {
                    let t = f64::from(k) / 16.0;
                    let p = Coord { x: a.x + t * (b.x - a.x), y: a.y + t * (b.y - a.y) };
                    let within = |u: f64, v: f64, w: f64| u.min(v) <= w && w <= u.max(v);
                    if viaplan_geom::orient(a, b, p) != 0 || !within(a.x, b.x, p.x) || !within(a.y, b.y, p.y) {
                        continue;
                    }
                    let holds = mesh.faces_at(p);
                    prop_assert!(
                        holds.is_empty() || holds.iter().any(|f| crossed.binary_search(f).is_ok()),
                        "{:?} on {:?}-{:?} lies in no face crossed", p, a, b
                    );
                }
            }
        }
    }
}
