//! A segment walked straight through the triangulation: from the face of one end, across the
//! edges the segment crosses, to the face of the other. Crossing an obstacle or boundary edge
//! properly (through its inside, from one side to the other) proves the segment blocked; running
//! through free faces only, crossing every edge strictly (or, with the free space's cones,
//! passing a vertex on the segment where a straight line can), proves it clear. Anything in
//! between (an end at a vertex or on an edge with no free face on the segment's side, a vertex
//! on the segment without the cones, a run along an edge, a face of overlapping obstacles) is
//! left to the exact segment test. Every decision is an exact orientation test.

use crate::mesh::{FaceKind, FreeMesh, Located, NONE, RayBeyond, Spot};
use geo::Coord;
use viaplan_geom::{FreeSpace, orient};

impl FreeMesh {
    /// Whether the segment from `a` to `b` lies in the closed free space, when the walk through
    /// the faces decides it: `Some(false)` when it properly crosses an obstacle or boundary edge
    /// (or an end lies inside a blocked face), `Some(true)` when `a` lies strictly inside a free
    /// face (or inside an edge, the segment entering a free face across it: an edge between
    /// two free faces, or a wall, as where a Moving AI query starts on an obstacle's side),
    /// `b` strictly inside one, at a corner of one (a path node, say) or, past the first face,
    /// on the far side of one (an obstacle's side, as where a Moving AI query ends: the segment
    /// reaches it through the open face), and every face between is free and entered across the
    /// inside of an edge, `None` otherwise (ask
    /// `FreeSpace::segment_free`). Its cost follows the faces crossed: a segment that runs into
    /// a nearby wall is refused after a few.
    ///
    /// ```
    /// use geo::{coord, polygon};
    /// use viaplan_geom::FreeSpace;
    /// use viaplan_mesh::FreeMesh;
    /// let sq = polygon![(x: 0., y: 0.), (x: 2., y: 0.), (x: 2., y: 2.), (x: 0., y: 2.)];
    /// let fs = FreeSpace::new(&[sq], None);
    /// let mesh = FreeMesh::new(&fs).unwrap();
    /// assert_eq!(mesh.walk_segment(coord! { x: -1., y: 1. }, coord! { x: 3., y: 1.3 }), Some(false));
    /// assert_eq!(mesh.walk_segment(coord! { x: -1., y: -1.5 }, coord! { x: 3., y: -0.5 }), Some(true));
    /// ```
    pub fn walk_segment(&self, a: Coord<f64>, b: Coord<f64>) -> Option<bool> {
        self.walk_segment_from(&self.spot(a), b)
    }

    /// [`FreeMesh::walk_segment`] from a point already located.
    pub fn walk_segment_from(&self, from: &Spot, b: Coord<f64>) -> Option<bool> {
        self.walk(None, from, b)
    }

    /// [`FreeMesh::walk_segment_from`] that also walks on through a vertex the segment passes
    /// exactly (the collinear corners of a grid map), with `fs`, the free space this mesh
    /// triangulates: the segment is blocked there when the vertex's cone does not let a
    /// straight line through ([`viaplan_geom::Cone::passes_straight`]), and goes on into the
    /// face beyond when it does (along an edge beyond it, the exact test decides).
    ///
    /// ```
    /// use geo::{coord, polygon};
    /// use viaplan_geom::FreeSpace;
    /// use viaplan_mesh::FreeMesh;
    /// let a = polygon![(x: 0., y: 0.), (x: 1., y: 0.), (x: 1., y: 1.), (x: 0., y: 1.)];
    /// let b = polygon![(x: 3., y: 3.), (x: 4., y: 3.), (x: 4., y: 4.), (x: 3., y: 4.)];
    /// let fs = FreeSpace::new(&[a, b], None);
    /// let mesh = FreeMesh::new(&fs).unwrap();
    /// // Grazing the corner (1, 1), which a straight line passes.
    /// let (p, q) = (coord! { x: -1.5, y: 3.5 }, coord! { x: 3.5, y: -1.5 });
    /// assert_eq!(mesh.walk_segment(p, q), None);
    /// assert_eq!(mesh.walk_segment_through(&fs, &mesh.spot(p), q), Some(true));
    /// ```
    pub fn walk_segment_through(&self, fs: &FreeSpace, from: &Spot, b: Coord<f64>) -> Option<bool> {
        self.walk(Some(fs), from, b)
    }

    /// The walk, on through the vertices on the segment when `fs` is given.
    fn walk(&self, fs: Option<&FreeSpace>, from: &Spot, b: Coord<f64>) -> Option<bool> {
        let a = from.p;
        let mut f = match &from.at {
            Some(Located::Face(f)) => *f,
            Some(Located::Edge(faces)) => self.face_towards(faces, a, b)?,
            _ => return None,
        };
        let mut all_free = true;
        // The first face: `a` anywhere in it.
        match self.faces[f as usize].kind {
            FaceKind::Blocked => return Some(false),
            FaceKind::Mixed => all_free = false,
            FaceKind::Free => {}
        }
        let t = self.faces[f as usize].tri;
        let p = [self.pos[t[0] as usize], self.pos[t[1] as usize], self.pos[t[2] as usize]];
        // The edge opposite vertex k runs from p[k + 1] to p[k + 2]; the inside is on its
        // left. `b` beyond an edge's line: the segment leaves the face through that edge or
        // through a vertex.
        let beyond: [bool; 3] = std::array::from_fn(|k| orient(p[(k + 1) % 3], p[(k + 2) % 3], b) < 0);
        if !beyond.iter().any(|&x| x) {
            // `b` is in this closed face: clear strictly inside a free face, or at one of its
            // corners (the segment reaches it through the open face).
            let inside = (0..3).all(|k| orient(p[(k + 1) % 3], p[(k + 2) % 3], b) > 0);
            let corner = p.contains(&b);
            return ((inside || corner) && all_free && self.faces[f as usize].kind == FaceKind::Free).then_some(true);
        }
        // The side of the line a-b each vertex lies on.
        let side: [i8; 3] = std::array::from_fn(|k| orient(a, b, p[k]));
        // The exit: an edge with `b` beyond it whose ends lie strictly on either side of the
        // segment's line (right end to the right, left end to the left, seen from a).
        let Some(mut k) = (0..3).find(|&k| beyond[k] && side[(k + 1) % 3] < 0 && side[(k + 2) % 3] > 0) else {
            // Through a vertex (or along an edge): the exact test decides.
            return None;
        };
        // Then face by face, entered across the inside of the edge from `u` (right of the
        // line) to `v` (left), with `b` strictly beyond it: the far vertex `w` alone is new,
        // its side of the line names the edge the segment leaves by, and `b` is in the face
        // unless it lies beyond that edge.
        let (mut u, mut v) = (t[(k + 1) % 3], t[(k + 2) % 3]);
        for _ in 0..self.faces.len() + 1 {
            let here = &self.faces[f as usize];
            if here.wall(k) {
                // Across the inside of an obstacle or boundary edge, from this face's side to
                // the other: into an obstacle or out of the work space.
                return Some(false);
            }
            let g = here.nbr[k];
            if g == NONE {
                return None;
            }
            f = g;
            let face = &self.faces[f as usize];
            match face.kind {
                FaceKind::Blocked => return Some(false),
                FaceKind::Mixed => all_free = false,
                FaceKind::Free => {}
            }
            let tg = face.tri;
            let iw = (0..3).find(|&i| tg[i] != u && tg[i] != v).unwrap_or(0);
            let w = tg[iw];
            let (pu, pv, pw) = (self.pos[u as usize], self.pos[v as usize], self.pos[w as usize]);
            let done = |strictly_inside: bool, corner: bool| {
                ((strictly_inside || corner) && all_free && face.kind == FaceKind::Free).then_some(true)
            };
            // This face runs counter-clockwise v -> u -> w; `b` lies strictly inside its edge
            // from `v` to `u`.
            match orient(a, b, pw) {
                ..0 => {
                    // Out across w -> v (opposite u), unless `b` comes first (on that edge,
                    // it is reached through the open face); the line misses the edge u -> w
                    // (both ends to its right).
                    if orient(pw, pv, b) >= 0 {
                        return done(true, false);
                    }
                    k = (0..3).find(|&i| tg[i] == u).unwrap_or(0);
                    u = w;
                }
                1.. => {
                    // Out across u -> w (opposite v), likewise.
                    if orient(pu, pw, b) >= 0 {
                        return done(true, false);
                    }
                    k = (0..3).find(|&i| tg[i] == v).unwrap_or(0);
                    v = w;
                }
                0 => {
                    // The line runs through `w`: `b` before it, at it, or beyond it.
                    if b == pw {
                        return done(false, true);
                    }
                    if orient(pu, pw, b) > 0 && orient(pw, pv, b) > 0 {
                        return done(true, false);
                    }
                    let fs = fs?;
                    match self.beyond_vertex(fs, w, a, b) {
                        Beyond::Blocked => return Some(false),
                        Beyond::Undecided => return None,
                        Beyond::End(free) => return if free && all_free { Some(true) } else { None },
                        Beyond::Face { face: g, k: kg, u: ug, v: vg, free } => {
                            all_free &= free;
                            (f, k, u, v) = (g, kg, ug, vg);
                            continue;
                        }
                    }
                }
            }
        }
        None
    }

    /// Where the segment from `a` to `b`, through vertex `w` strictly between them, goes on
    /// past `w`.
    fn beyond_vertex(&self, fs: &FreeSpace, w: u32, a: Coord<f64>, b: Coord<f64>) -> Beyond {
        if w >= self.n_free {
            return Beyond::Undecided;
        }
        if !fs.vertex_cone(w as usize).passes_straight(a) {
            // Into an obstacle, or squeezing between two that touch at `w`.
            return Beyond::Blocked;
        }
        let Some(RayBeyond { face: g, j, a: x, b: y, along_a, along_b }) = self.ray_beyond(w, a) else {
            return Beyond::Undecided;
        };
        if along_a || along_b {
            // Along an edge from `w`.
            return Beyond::Undecided;
        }
        let free = match self.faces[g as usize].kind {
            FaceKind::Blocked => return Beyond::Blocked,
            FaceKind::Mixed => false,
            FaceKind::Free => true,
        };
        match orient(self.pos[x as usize], self.pos[y as usize], b) {
            0.. => Beyond::End(free),
            ..0 => Beyond::Face { face: g, k: j, u: x, v: y, free },
        }
    }
}

/// The segment's way on past a vertex it runs through ([`FreeMesh::walk_segment_through`]).
enum Beyond {
    /// It enters an obstacle there.
    Blocked,
    /// Left to the exact test.
    Undecided,
    /// It ends in the face beyond (free or not), strictly inside it or on its far edge.
    End(bool),
    /// It leaves the face beyond, `face`, across the inside of its edge opposite corner `k`,
    /// from `u` (right of the line) to `v`; `free`: that face is free.
    Face { face: u32, k: usize, u: u32, v: u32, free: bool },
}

impl FreeMesh {
    /// For `a` inside the edge shared by the two faces `faces`: the face that holds `b`
    /// strictly on its side of that edge, where the segment enters, if it is free and the
    /// other face is free too or the edge is a wall (`a` then lies on an obstacle's side or
    /// the boundary, with free space on the segment's side). `None` for a segment along the
    /// edge, or into a face that is not free.
    fn face_towards(&self, faces: &[u32], a: Coord<f64>, b: Coord<f64>) -> Option<u32> {
        let &[f, g] = faces else { return None };
        let (k, wall) = self.shared_edge(f, g)?;
        let t = self.faces[f as usize].tri;
        let (p, q) = (self.pos[t[(k + 1) % 3] as usize], self.pos[t[(k + 2) % 3] as usize]);
        if orient(p, q, a) != 0 {
            return None;
        }
        // The inside of `f` is on the left of its edge from `p` to `q`.
        let (into, other) = match orient(p, q, b) {
            1.. => (f, g),
            ..0 => (g, f),
            0 => return None,
        };
        let free = |h: u32| self.faces[h as usize].kind == FaceKind::Free;
        (free(into) && (wall || free(other))).then_some(into)
    }

    /// Every face whose closed triangle meets the closed segment from `a` to `b`, sorted, each
    /// once: a search over neighbouring faces from those holding `a`, keeping the faces the
    /// segment meets (exact separating-line tests), which are connected across edges. So a
    /// point of the segment seen from somewhere lies in one of them. `None` when an end lies
    /// outside the frame.
    ///
    /// ```
    /// use geo::{coord, polygon};
    /// use viaplan_geom::FreeSpace;
    /// use viaplan_mesh::FreeMesh;
    /// let sq = polygon![(x: 0., y: 0.), (x: 2., y: 0.), (x: 2., y: 2.), (x: 0., y: 2.)];
    /// let fs = FreeSpace::new(&[sq], None);
    /// let mesh = FreeMesh::new(&fs).unwrap();
    /// let (a, b) = (coord! { x: -1., y: 1. }, coord! { x: 3., y: 1.3 });
    /// let crossed = mesh.faces_crossed(a, b).unwrap();
    /// for p in [a, b, coord! { x: 1., y: 1.15 }] {
    ///     assert!(mesh.faces_at(p).iter().any(|f| crossed.binary_search(f).is_ok()));
    /// }
    /// ```
    pub fn faces_crossed(&self, a: Coord<f64>, b: Coord<f64>) -> Option<Vec<u32>> {
        let start = self.faces_at(a);
        if start.is_empty() || !self.covers(b) {
            return None;
        }
        let meets = |f: u32| {
            let t = self.faces[f as usize].tri;
            let p = [self.pos[t[0] as usize], self.pos[t[1] as usize], self.pos[t[2] as usize]];
            // The segment's line leaves every corner strictly on one side: apart.
            let side: [i8; 3] = std::array::from_fn(|k| orient(a, b, p[k]));
            if side.iter().all(|&s| s > 0) || side.iter().all(|&s| s < 0) {
                return false;
            }
            // Both ends strictly outside one edge (the inside is on its left): apart.
            !(0..3)
                .any(|k| orient(p[(k + 1) % 3], p[(k + 2) % 3], a) < 0 && orient(p[(k + 1) % 3], p[(k + 2) % 3], b) < 0)
        };
        let mut seen = std::collections::HashSet::new();
        let mut stack: Vec<u32> = start.into_iter().filter(|&f| meets(f)).collect();
        seen.extend(stack.iter().copied());
        let mut out = Vec::new();
        while let Some(f) = stack.pop() {
            out.push(f);
            for &g in &self.faces[f as usize].nbr {
                if g != NONE && !seen.contains(&g) && meets(g) {
                    seen.insert(g);
                    stack.push(g);
                }
            }
        }
        out.sort_unstable();
        Some(out)
    }
}
