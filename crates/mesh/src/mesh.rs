//! The triangulation itself: spade's constrained Delaunay triangulation of every vertex of a
//! free space, with the obstacle and boundary edges as constraints (of integer coordinates
//! sheared, see [`Triangulation::new`]), flattened into arrays the visibility expansion and point
//! location walk (spade's own structure is dropped once built).

use crate::MeshError;
use geo::Coord;
use geo::Rect;
use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, HasPosition, Point2, Triangulation as _};
use viaplan_geom::{BlockedEdge, FreeSpace, PARALLEL_MIN_VERTICES, orient, small_integer};

/// No face (the outside of the convex hull), no vertex.
pub(crate) const NONE: u32 = u32::MAX;

/// A vertex of the triangulation: a free-space vertex (`id` its index) or a frame corner.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MeshVertex {
    pos: Point2<f64>,
}

impl HasPosition for MeshVertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.pos
    }
}

/// What the inside of a face is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(crate) enum FaceKind {
    /// Entirely free: the face and every face reachable from it without crossing an obstacle
    /// edge hold no obstacle boundary.
    Free,
    /// Entirely blocked (inside an obstacle or outside the boundary).
    Blocked,
    /// Crossed by an obstacle edge that could not be a constraint (obstacles that overlap, so
    /// their edges cross): may be partly free. Visibility through it is tested exactly.
    Mixed,
}

impl viaplan_store::Flat for FaceKind {
    const SIZE: usize = 1;
    fn put(&self, out: &mut Vec<u8>) {
        out.push(*self as u8);
    }
    fn get(b: &[u8]) -> Self {
        match b[0] {
            0 => FaceKind::Free,
            1 => FaceKind::Blocked,
            _ => FaceKind::Mixed,
        }
    }
}

/// A face of a [`FreeMesh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Face {
    /// Its vertices counter-clockwise.
    pub(crate) tri: [u32; 3],
    /// The face across the edge opposite vertex `k` (`NONE` outside the hull).
    pub(crate) nbr: [u32; 3],
    /// Bit `k`: the edge opposite vertex `k` is a constraint (blocks sight).
    pub(crate) walls: u8,
    pub(crate) kind: FaceKind,
}

impl Face {
    /// The edge opposite vertex `k` is a wall.
    #[inline]
    pub(crate) fn wall(&self, k: usize) -> bool {
        self.walls & (1 << k) != 0
    }
}

/// The centroid of a triangle.
fn centroid([a, b, c]: [Coord<f64>; 3]) -> Coord<f64> {
    Coord { x: (a.x + b.x + c.x) / 3.0, y: (a.y + b.y + c.y) / 3.0 }
}

impl viaplan_store::Flat for Face {
    const SIZE: usize = 26;
    fn put(&self, out: &mut Vec<u8>) {
        for x in self.tri.iter().chain(&self.nbr) {
            x.put(out);
        }
        out.push(self.walls);
        self.kind.put(out);
    }
    fn get(b: &[u8]) -> Self {
        let at = |i: usize| u32::get(&b[4 * i..4 * i + 4]);
        Face { tri: [at(0), at(1), at(2)], nbr: [at(3), at(4), at(5)], walls: b[24], kind: FaceKind::get(&b[25..26]) }
    }
}

/// A constrained Delaunay triangulation of a [`FreeSpace`]: every vertex of its obstacles and
/// boundary, every edge a constraint (where edges of overlapping obstacles cross, one of the
/// pair is left out and the faces it crosses are marked for exact tests), inside a frame of four
/// corners well outside the map, so that every point of the frame lies in a face.
///
/// Faces are classified once: free, blocked, or mixed. The triangulation answers point location
/// and visibility by triangular expansion ([`FreeMesh::visible_from_vertex`],
/// [`FreeMesh::visible_from_point`]), whose cost follows what is visible, not the map's size.
///
/// ```
/// use geo::{coord, polygon};
/// use viaplan_geom::FreeSpace;
/// use viaplan_mesh::FreeMesh;
/// let sq = polygon![(x: 0., y: 0.), (x: 2., y: 0.), (x: 2., y: 2.), (x: 0., y: 2.)];
/// let fs = FreeSpace::new(&[sq], None);
/// let mesh = FreeMesh::new(&fs).unwrap();
/// // From (-1, 3), three corners of the square are in view; (2, 0) hides behind it. Vertices
/// // reported as not certainly clear need the exact segment test.
/// let p = coord! { x: -1., y: 3. };
/// let mut seen = vec![];
/// assert!(mesh.visible_from_point(&fs, p, |v, certain| {
///     let q = fs.vertices()[v as usize];
///     if certain || fs.segment_clear(p, q) {
///         seen.push(q);
///     }
/// }));
/// seen.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
/// seen.dedup();
/// assert_eq!(seen, vec![coord! { x: 0., y: 0. }, coord! { x: 0., y: 2. }, coord! { x: 2., y: 2. }]);
/// ```
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FreeMesh {
    /// Mesh vertex positions (free-space vertices first, in their order, then the frame).
    #[serde(with = "viaplan_store::flat")]
    pub(crate) pos: Vec<Coord<f64>>,
    /// Number of free-space vertices (mesh vertices at or above it are frame corners).
    pub(crate) n_free: u32,
    /// The faces, each in one record (an expansion reads all of a face at once).
    #[serde(with = "viaplan_store::flat")]
    pub(crate) faces: Vec<Face>,
    /// Faces around each mesh vertex (CSR).
    #[serde(with = "viaplan_store::flat")]
    fan_off: Vec<u32>,
    #[serde(with = "viaplan_store::flat")]
    fan: Vec<u32>,
    skipped: usize,
    /// Where point location starts its walk.
    hints: Hints,
}

/// A grid over the free-space vertices' box, each cell naming a face near it: point location
/// walks from the face of the point's cell.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
struct Hints {
    origin: Coord<f64>,
    cell: f64,
    cols: u32,
    rows: u32,
    #[serde(with = "viaplan_store::flat")]
    face: Vec<u32>,
}

impl Hints {
    /// About two vertices per cell; each cell takes a face of a vertex in it, empty cells the
    /// nearest filled cell's along their row, then along their column.
    fn new(pos: &[Coord<f64>], n_free: usize, fan: impl Fn(usize) -> Option<u32>) -> Self {
        let free = &pos[..n_free];
        let Some(first) = free.first() else {
            return Hints { origin: Coord { x: 0.0, y: 0.0 }, cell: 1.0, cols: 1, rows: 1, face: vec![0] };
        };
        let (mut lo, mut hi) = (*first, *first);
        for p in free {
            lo = Coord { x: lo.x.min(p.x), y: lo.y.min(p.y) };
            hi = Coord { x: hi.x.max(p.x), y: hi.y.max(p.y) };
        }
        let (w, h) = ((hi.x - lo.x).max(f64::MIN_POSITIVE), (hi.y - lo.y).max(f64::MIN_POSITIVE));
        let cells = (n_free as f64 / 2.0).clamp(1.0, 4_000_000.0);
        let mut cell = (w * h / cells).sqrt();
        if !(cell.is_finite() && cell > 0.0) {
            cell = w.max(h);
        }
        let cols = ((w / cell).ceil() as u32).clamp(1, 4096);
        let rows = ((h / cell).ceil() as u32).clamp(1, 4096);
        let cell = (w / f64::from(cols)).max(h / f64::from(rows));
        let mut hints = Hints { origin: lo, cell, cols, rows, face: vec![NONE; (cols * rows) as usize] };
        for (v, p) in free.iter().enumerate() {
            let c = hints.cell_of(*p);
            if hints.face[c] == NONE
                && let Some(f) = fan(v)
            {
                hints.face[c] = f;
            }
        }
        let (cols, rows) = (cols as usize, rows as usize);
        for r in 0..rows {
            let row = &mut hints.face[r * cols..(r + 1) * cols];
            for c in 1..cols {
                if row[c] == NONE {
                    row[c] = row[c - 1];
                }
            }
            for c in (0..cols - 1).rev() {
                if row[c] == NONE {
                    row[c] = row[c + 1];
                }
            }
        }
        for r in 1..rows {
            for c in 0..cols {
                if hints.face[r * cols + c] == NONE {
                    hints.face[r * cols + c] = hints.face[(r - 1) * cols + c];
                }
            }
        }
        for r in (0..rows - 1).rev() {
            for c in 0..cols {
                if hints.face[r * cols + c] == NONE {
                    hints.face[r * cols + c] = hints.face[(r + 1) * cols + c];
                }
            }
        }
        hints
    }

    fn cell_of(&self, p: Coord<f64>) -> usize {
        let clamp = |t: f64, n: u32| if t.is_nan() { 0 } else { (t.max(0.0) as u64).min(u64::from(n) - 1) as usize };
        let c = clamp((p.x - self.origin.x) / self.cell, self.cols);
        let r = clamp((p.y - self.origin.y) / self.cell, self.rows);
        r * self.cols as usize + c
    }
}

/// The constrained Delaunay triangulation of a free space's vertices and edges (spade's bulk
/// load, on one thread; of the sheared points where the coordinates are integers), before its faces are classified: [`FreeMesh::from_triangulation`]
/// makes the mesh of it. Apart so that it can be built while the free space's cones are.
pub struct Triangulation {
    pos: Vec<Coord<f64>>,
    n_free: u32,
    cdt: ConstrainedDelaunayTriangulation<MeshVertex>,
    /// Edges of overlapping obstacles left out (they cross others).
    conflicts: Vec<[usize; 2]>,
}

impl std::fmt::Debug for Triangulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Triangulation")
            .field("vertices", &self.pos.len())
            .field("left_out", &self.conflicts.len())
            .finish()
    }
}

/// The shear of a triangulation of integer coordinates ([`Triangulation::new`]): with
/// coordinates up to 2^25 ([`small_integer`]), `x + y * SHEAR` takes at most 46 bits, exact.
const SHEAR: f64 = 1.0 / 1_048_576.0;

impl Triangulation {
    /// Triangulates `verts` (a free space's vertices, in its order) with `edges` as
    /// constraints, inside a frame around `bbox` (the vertices' box).
    ///
    /// # Errors
    /// As [`FreeMesh::new`].
    pub fn new(verts: &[Coord<f64>], edges: &[BlockedEdge], bbox: Option<Rect<f64>>) -> Result<Self, MeshError> {
        let n_free = verts.len() as u32;
        let mut pos: Vec<Coord<f64>> = verts.to_vec();
        // The frame: a box seven times the map's size, so that query points well outside the
        // map still lie in a face.
        if let Some(b) = bbox {
            let (lo, hi) = (b.min(), b.max());
            let span = 3.0 * (hi.x - lo.x).max(hi.y - lo.y).max(1.0);
            let (x0, x1, y0, y1) = (lo.x - span, hi.x + span, lo.y - span, hi.y + span);
            pos.extend([
                Coord { x: x0, y: y0 },
                Coord { x: x1, y: y0 },
                Coord { x: x1, y: y1 },
                Coord { x: x0, y: y1 },
            ]);
        }
        for (i, p) in pos.iter().enumerate() {
            for c in [p.x, p.y] {
                if spade::validate_coordinate(c).is_err() || (c != 0.0 && c.abs() < spade::MIN_ALLOWED_VALUE) {
                    return Err(MeshError::Coordinates { vertex: i, x: p.x, y: p.y });
                }
            }
        }
        // Integer coordinates (grid maps) are triangulated sheared, `x + y / 2^20` for `x`:
        // exact there (at most 46 bits), and of determinant one, so every orientation, and so
        // every triangle, constraint and crossing, is the original's; only the Delaunay choice
        // between equal diagonals differs. A lattice is full of cocircular quadruples (every
        // rectangle), each an adaptive in-circle test in spade (arena: 31 of them a preparation,
        // 11% of its instructions); a sheared lattice has no rectangles.
        let shear = pos.iter().all(|p| small_integer(p.x) && small_integer(p.y));
        let spade_pos =
            |p: &Coord<f64>| if shear { Point2::new(p.x + p.y * SHEAR, p.y) } else { Point2::new(p.x, p.y) };
        let vertices: Vec<MeshVertex> = pos.iter().map(|p| MeshVertex { pos: spade_pos(p) }).collect();
        let mut edges: Vec<[usize; 2]> = edges
            .iter()
            .filter(|e| e.a_id != e.b_id)
            .map(|e| {
                let (a, b) = (e.a_id as usize, e.b_id as usize);
                if a < b { [a, b] } else { [b, a] }
            })
            .collect();
        edges.sort_unstable();
        edges.dedup();
        let mut conflicts: Vec<[usize; 2]> = Vec::new();
        let cdt =
            ConstrainedDelaunayTriangulation::<MeshVertex>::try_bulk_load_cdt(vertices, edges, |e| conflicts.push(e))
                .map_err(|e| MeshError::Triangulation { reason: e.to_string() })?;
        if cdt.num_vertices() != pos.len() {
            return Err(MeshError::Triangulation {
                reason: format!("{} of {} vertices in the triangulation", cdt.num_vertices(), pos.len()),
            });
        }
        for v in cdt.vertices() {
            if v.position() != spade_pos(&pos[v.fix().index()]) {
                return Err(MeshError::Triangulation { reason: format!("vertex {} moved", v.fix().index()) });
            }
        }
        Ok(Triangulation { pos, n_free, cdt, conflicts })
    }
}

impl FreeMesh {
    /// Triangulates `fs`.
    ///
    /// # Errors
    /// [`MeshError::Coordinates`] when spade cannot take a coordinate as it is (beyond about
    /// 3e60, or so small that spade would round it to zero); [`MeshError::Triangulation`] when the
    /// triangulation does not hold every vertex at its exact position.
    ///
    /// # Complexity
    /// O(n log n) for n vertices (spade's bulk load), plus one walk per edge of overlapping
    /// obstacles that had to be left out.
    pub fn new(fs: &FreeSpace) -> Result<Self, MeshError> {
        Self::from_triangulation(Triangulation::new(fs.vertices(), fs.edges(), fs.bbox())?, fs)
    }

    /// The mesh of `fs` from its triangulation ([`Triangulation::new`] over the same vertices,
    /// edges and box, which may run while the rest of `fs` is prepared): the faces classified
    /// against `fs` and laid out.
    ///
    /// # Errors
    /// [`MeshError::Triangulation`] when `tri` holds other vertices than `fs`.
    pub fn from_triangulation(tri: Triangulation, fs: &FreeSpace) -> Result<Self, MeshError> {
        let Triangulation { pos, n_free, cdt, conflicts } = tri;
        if n_free as usize != fs.vertices().len() || pos[..n_free as usize] != *fs.vertices() {
            return Err(MeshError::Triangulation {
                reason: "triangulated from other vertices than the free space's".into(),
            });
        }
        let nf = cdt.num_inner_faces();
        let mut faces = Vec::with_capacity(nf);
        for face in cdt.inner_faces() {
            debug_assert_eq!(face.fix().index(), faces.len() + 1);
            let vs = face.vertices().map(|v| v.fix().index() as u32);
            let mut nb = [NONE; 3];
            let mut w = 0u8;
            for e in face.adjacent_edges() {
                let [a, b] = e.vertices().map(|v| v.fix().index() as u32);
                let k = (0..3).find(|&k| vs[k] != a && vs[k] != b).unwrap_or(0);
                nb[k] = e.rev().face().as_inner().map_or(NONE, |f| (f.fix().index() - 1) as u32);
                if e.is_constraint_edge() {
                    w |= 1 << k;
                }
            }
            faces.push(Face { tri: vs, nbr: nb, walls: w, kind: FaceKind::Free });
        }
        let mut mesh = FreeMesh {
            pos,
            n_free,
            faces,
            fan_off: Vec::new(),
            fan: Vec::new(),
            skipped: conflicts.len(),
            hints: Hints::default(),
        };
        // The faces' kinds while their order along the curve is found (on this thread alone
        // for a small map, where the pool's hand-off costs more).
        let (kinds, order) = if mesh.pos.len() < PARALLEL_MIN_VERTICES {
            (mesh.classify(fs, &cdt, &conflicts), mesh.face_order())
        } else {
            rayon::join(|| mesh.classify(fs, &cdt, &conflicts), || mesh.face_order())
        };
        drop(cdt);
        for (face, kind) in mesh.faces.iter_mut().zip(kinds) {
            face.kind = kind;
        }
        mesh.lay_out_faces(&order);
        Ok(mesh)
    }

    /// The faces in order along a Hilbert curve through their centroids (the triangulation
    /// numbers them as it inserts them, scattered over the map).
    fn face_order(&self) -> Vec<u32> {
        let centroids: Vec<[f64; 2]> = self
            .faces
            .iter()
            .map(|f| {
                let m = centroid(f.tri.map(|v| self.pos[v as usize]));
                [m.x, m.y]
            })
            .collect();
        viaplan_geom::hilbert_order(&centroids)
    }

    /// Renumbers the faces in `order` ([`FreeMesh::face_order`]), so that an expansion, which
    /// walks from a face to its neighbours, reads nearby memory; then builds the fans and the
    /// location hints on the new numbers.
    fn lay_out_faces(&mut self, order: &[u32]) {
        let mut new_of = vec![NONE; order.len()];
        for (i, &f) in order.iter().enumerate() {
            new_of[f as usize] = i as u32;
        }
        self.faces = order
            .iter()
            .map(|&f| {
                let face = self.faces[f as usize];
                Face { nbr: face.nbr.map(|n| if n == NONE { NONE } else { new_of[n as usize] }), ..face }
            })
            .collect();
        let n = self.pos.len();
        let mut fan_off = vec![0u32; n + 1];
        for face in &self.faces {
            for &v in &face.tri {
                fan_off[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            fan_off[i + 1] += fan_off[i];
        }
        let mut fill = fan_off.clone();
        let mut fan = vec![0u32; fan_off[n] as usize];
        for (f, face) in self.faces.iter().enumerate() {
            for &v in &face.tri {
                fan[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        self.hints = Hints::new(&self.pos, self.n_free as usize, |v| {
            let (a, b) = (fan_off[v] as usize, fan_off[v + 1] as usize);
            (a < b).then(|| fan[a])
        });
        (self.fan_off, self.fan) = (fan_off, fan);
    }

    /// Every face's kind, free, blocked or mixed: faces joined by non-constraint edges form a
    /// component; a component crossed by a left-out edge is mixed, any other is decided at a
    /// point strictly inside one of its faces: by the cone of one of the face's corners that is
    /// a free-space vertex with a free sector (the direction to the point lies inside the face,
    /// so no edge through the corner splits it), else by the exact point test (a ray cast, far
    /// dearer: on a 512 x 512 grid map with thousands of components it was 40% of the
    /// preparation).
    fn classify(
        &self,
        fs: &FreeSpace,
        cdt: &ConstrainedDelaunayTriangulation<MeshVertex>,
        conflicts: &[[usize; 2]],
    ) -> Vec<FaceKind> {
        let nf = self.faces.len();
        // Faces a left-out edge crosses (or runs along): mixed, and barriers to the fill.
        let mut crossed = vec![false; nf];
        for &[a, b] in conflicts {
            let (ha, hb) = (FixedVertexHandle::from_index(a), FixedVertexHandle::from_index(b));
            for x in spade::LineIntersectionIterator::new_from_handles(cdt, ha, hb) {
                let mut mark = |e: spade::handles::DirectedEdgeHandle<'_, MeshVertex, (), _, ()>| {
                    for f in [e.face(), e.rev().face()] {
                        if let Some(f) = f.as_inner() {
                            crossed[f.fix().index() - 1] = true;
                        }
                    }
                };
                match x {
                    spade::Intersection::EdgeIntersection(e) | spade::Intersection::EdgeOverlap(e) => mark(e),
                    // Passing through a vertex only touches the faces around it.
                    spade::Intersection::VertexIntersection(_) => {}
                }
            }
        }
        // The other faces, joined across edges that are not constraints, form regions that no
        // obstacle boundary enters: each is all free or all blocked.
        let mut comp = vec![NONE; nf];
        let mut n_comp = 0u32;
        let mut stack = Vec::new();
        for f0 in 0..nf {
            if comp[f0] != NONE || crossed[f0] {
                continue;
            }
            comp[f0] = n_comp;
            stack.push(f0 as u32);
            while let Some(f) = stack.pop() {
                for k in 0..3 {
                    let g = self.faces[f as usize].nbr[k];
                    if g != NONE && !self.faces[f as usize].wall(k) && comp[g as usize] == NONE && !crossed[g as usize]
                    {
                        comp[g as usize] = n_comp;
                        stack.push(g);
                    }
                }
            }
            n_comp += 1;
        }
        // One decided face per region.
        let mut state: Vec<Option<FaceKind>> = vec![None; n_comp as usize];
        for (t, &c) in self.faces.iter().map(|f| f.tri).zip(&comp) {
            if c == NONE || state[c as usize].is_some() {
                continue;
            }
            let [a, b, d] = t.map(|v| self.pos[v as usize]);
            let m = centroid([a, b, d]);
            if orient(a, b, m) > 0 && orient(b, d, m) > 0 && orient(d, a, m) > 0 {
                // A corner's cone decides only where it has a free sector: a cone blocked all
                // round may be a spike's (a corner of zero angle, closed whatever lies beside
                // it), which says nothing of the face.
                let free = match t
                    .iter()
                    .map(|&v| v as usize)
                    .find(|&v| v < self.n_free as usize && fs.vertex_cone(v).is_free())
                {
                    Some(v) => fs.vertex_cone(v).free_sector(m).is_some(),
                    None => fs.point_free(m),
                };
                state[c as usize] = Some(if free { FaceKind::Free } else { FaceKind::Blocked });
            }
        }
        comp.iter()
            .map(|&c| if c == NONE { FaceKind::Mixed } else { state[c as usize].unwrap_or(FaceKind::Mixed) })
            .collect()
    }

    /// Number of faces.
    pub fn face_count(&self) -> usize {
        self.faces.len()
    }

    /// Obstacle edges that crossed another and so are not constraints (their faces are tested
    /// exactly): 0 when no two obstacles overlap.
    pub fn skipped_edges(&self) -> usize {
        self.skipped
    }

    /// Faces whose inside is not known without an exact test (crossed by a left-out edge).
    pub fn mixed_faces(&self) -> usize {
        self.faces.iter().filter(|f| f.kind == FaceKind::Mixed).count()
    }

    /// Whether `p` is free, from the face it lies strictly inside, or the two faces of the edge
    /// it lies on when they are alike and the edge is no wall (no obstacle edge passes through
    /// `p` then): `None` at a vertex, on a wall, in a face of overlapping obstacles, or outside
    /// the frame (then ask `FreeSpace::point_free`).
    ///
    /// ```
    /// use geo::{coord, polygon};
    /// use viaplan_geom::FreeSpace;
    /// use viaplan_mesh::FreeMesh;
    /// let fs = FreeSpace::new(&[polygon![(x: 0., y: 0.), (x: 2., y: 0.), (x: 2., y: 2.), (x: 0., y: 2.)]], None);
    /// let mesh = FreeMesh::new(&fs).unwrap();
    /// assert_eq!(mesh.free_at(coord! { x: 0.5, y: 0.7 }), Some(false));
    /// assert_eq!(mesh.free_at(coord! { x: 3.1, y: 0.7 }), Some(true));
    /// ```
    pub fn free_at(&self, p: Coord<f64>) -> Option<bool> {
        let decided = |f: u32| match self.faces[f as usize].kind {
            FaceKind::Free => Some(true),
            FaceKind::Blocked => Some(false),
            FaceKind::Mixed => None,
        };
        match self.locate(p)? {
            Located::Face(f) => decided(f),
            Located::Edge(faces) => match &faces[..] {
                &[f, g] if self.faces[f as usize].kind == self.faces[g as usize].kind => {
                    let (_, wall) = self.shared_edge(f, g)?;
                    if wall { None } else { decided(f) }
                }
                _ => None,
            },
            Located::Vertex(_) => None,
        }
    }

    /// The cone at `x` in `fs` (the free space this mesh triangulates), equal in every
    /// direction to `FreeSpace::cone_at`'s exact answer: open when `x` lies strictly inside a
    /// free face or on an edge between two that is no wall (no obstacle edge passes through
    /// it), the free face's half-plane on a wall between a free and a blocked face, the stored
    /// cone at a free-space vertex, else `FreeSpace::cone_at` itself. Cheaper than the exact
    /// cone for points in open ground, on obstacle sides and at corners.
    pub fn cone_at(&self, fs: &FreeSpace, x: Coord<f64>) -> viaplan_geom::Cone {
        self.cone_at_spot(fs, &self.spot(x))
    }

    /// Where `x` lies in the mesh, found once for several questions about it
    /// ([`FreeMesh::cone_at_spot`], [`FreeMesh::walk_segment_from`],
    /// [`FreeMesh::visible_from_spot`]): a query asks them all of its start and its goal.
    ///
    /// ```
    /// use geo::{coord, polygon};
    /// use viaplan_geom::FreeSpace;
    /// use viaplan_mesh::FreeMesh;
    /// let sq = polygon![(x: 0., y: 0.), (x: 2., y: 0.), (x: 2., y: 2.), (x: 0., y: 2.)];
    /// let fs = FreeSpace::new(&[sq], None);
    /// let mesh = FreeMesh::new(&fs).unwrap();
    /// let (a, b) = (coord! { x: -1., y: -1.5 }, coord! { x: 3., y: -0.5 });
    /// let at = mesh.spot(a);
    /// assert_eq!(mesh.walk_segment_from(&at, b), mesh.walk_segment(a, b));
    /// assert_eq!(mesh.cone_at_spot(&fs, &at), mesh.cone_at(&fs, a));
    /// ```
    pub fn spot(&self, x: Coord<f64>) -> Spot {
        Spot { p: x, at: self.locate(x) }
    }

    /// [`FreeMesh::cone_at`] of a point already located.
    pub fn cone_at_spot(&self, fs: &FreeSpace, spot: &Spot) -> viaplan_geom::Cone {
        use viaplan_geom::Cone;
        let x = spot.p;
        let kind = |f: u32| self.faces[f as usize].kind;
        match &spot.at {
            Some(Located::Face(f)) if kind(*f) == FaceKind::Free => Cone::open(x),
            Some(Located::Edge(faces)) => match &faces[..] {
                &[f, g] => {
                    let Some((k, wall)) = self.shared_edge(f, g) else { return fs.cone_at(x) };
                    match (kind(f), kind(g)) {
                        (FaceKind::Free, FaceKind::Free) if !wall => Cone::open(x),
                        // A wall between a free and a blocked face: no other edge passes
                        // through `x` (one crossing the wall there would cross both faces,
                        // which would then be mixed) and `x` is in no obstacle's interior
                        // (the free face touches it), so the cone is the free face's
                        // half-plane. Edge `k` of `f` runs from its corner `k + 1` to `k + 2`,
                        // with `f` on its left.
                        (FaceKind::Free, FaceKind::Blocked) | (FaceKind::Blocked, FaceKind::Free) if wall => {
                            let t = self.faces[f as usize].tri;
                            let (a, b) = (self.pos[t[(k + 1) % 3] as usize], self.pos[t[(k + 2) % 3] as usize]);
                            if kind(f) == FaceKind::Free { Cone::on_edge(x, b, a) } else { Cone::on_edge(x, a, b) }
                        }
                        _ => fs.cone_at(x),
                    }
                }
                _ => fs.cone_at(x),
            },
            // A free-space vertex (mesh vertices come in the free space's order).
            Some(Located::Vertex(v)) if *v < self.n_free => fs.vertex_cone(*v as usize).clone(),
            _ => fs.cone_at(x),
        }
    }

    /// The index in face `f` of its edge shared with face `g`, and whether that edge is a wall.
    pub(crate) fn shared_edge(&self, f: u32, g: u32) -> Option<(usize, bool)> {
        let face = &self.faces[f as usize];
        let k = (0..3).find(|&k| face.nbr[k] == g)?;
        Some((k, face.wall(k)))
    }

    /// `p` lies in the frame (in a face, on an edge or at a vertex of the triangulation).
    pub fn covers(&self, p: Coord<f64>) -> bool {
        self.locate(p).is_some()
    }

    /// The faces around mesh vertex `v`.
    pub(crate) fn fan(&self, v: u32) -> &[u32] {
        &self.fan[self.fan_off[v as usize] as usize..self.fan_off[v as usize + 1] as usize]
    }

    /// Where the ray from `p` through mesh vertex `v` (`p != v`) goes on beyond `v`: the face
    /// of `v`'s fan it enters, or whose side it runs along (exact orientation tests; `None`
    /// when no face of the fan holds the direction, outside the frame).
    #[inline]
    pub(crate) fn ray_beyond(&self, v: u32, p: Coord<f64>) -> Option<RayBeyond> {
        let pv = self.pos[v as usize];
        self.fan(v).iter().find_map(|&face| {
            let t = self.faces[face as usize].tri;
            let j = t.iter().position(|&x| x == v).unwrap_or(0);
            let (a, b) = (t[(j + 1) % 3], t[(j + 2) % 3]);
            // The way on, away from `p`, between the face's sides at `v`: `a` then lies right
            // of the ray and `b` left of it.
            let (sa, sb) = (orient(pv, self.pos[a as usize], p), orient(pv, p, self.pos[b as usize]));
            (sa <= 0 && sb <= 0).then_some(RayBeyond { face, j, a, b, along_a: sa == 0, along_b: sb == 0 })
        })
    }

    /// Where `p` lies: the faces that hold it (one, two on an edge, a fan at a vertex) and the
    /// mesh vertex it is, if any. `None` outside the frame.
    pub(crate) fn locate(&self, p: Coord<f64>) -> Option<Located> {
        if spade::validate_coordinate(p.x).is_err() || spade::validate_coordinate(p.y).is_err() {
            return None;
        }
        if self.faces.is_empty() {
            return None;
        }
        // A visibility walk from the hint face: cross an edge that has `p` strictly on its
        // far side until none has. The edge tried first varies (a seeded sequence), which ends
        // the walk in constrained triangulations too, where a fixed order may circle.
        let mut f = self.hints.face[self.hints.cell_of(p)];
        if f as usize >= self.faces.len() {
            f = 0;
        }
        let mut seed = (p.x.to_bits() ^ p.y.to_bits().rotate_left(29)) | 1;
        let limit = 4 * self.faces.len() + 64;
        'walk: for _ in 0..limit {
            let t = self.faces[f as usize].tri;
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let first = (seed % 3) as usize;
            for j in 0..3 {
                let k = (first + j) % 3;
                let (a, b) = (self.pos[t[(k + 1) % 3] as usize], self.pos[t[(k + 2) % 3] as usize]);
                if orient(a, b, p) < 0 {
                    let g = self.faces[f as usize].nbr[k];
                    if g == NONE {
                        return None; // outside the frame
                    }
                    f = g;
                    continue 'walk;
                }
            }
            return Some(self.where_in(f, p));
        }
        // Not reached in practice; every face, to be sure.
        (0..self.faces.len() as u32)
            .find(|&f| {
                let t = self.faces[f as usize].tri;
                (0..3).all(|k| orient(self.pos[t[(k + 1) % 3] as usize], self.pos[t[(k + 2) % 3] as usize], p) >= 0)
            })
            .map(|f| self.where_in(f, p))
    }

    /// Where `p`, in the closed face `f`, lies: inside it, on an edge, or at a vertex.
    fn where_in(&self, f: u32, p: Coord<f64>) -> Located {
        let t = self.faces[f as usize].tri;
        let on: [bool; 3] = std::array::from_fn(|k| {
            orient(self.pos[t[(k + 1) % 3] as usize], self.pos[t[(k + 2) % 3] as usize], p) == 0
        });
        match on {
            [false, false, false] => Located::Face(f),
            // On two edges' lines: at the vertex they share.
            [true, true, _] => Located::Vertex(t[2]),
            [true, false, true] => Located::Vertex(t[1]),
            [false, true, true] => Located::Vertex(t[0]),
            _ => {
                let k = on.iter().position(|&o| o).unwrap_or(0);
                let g = self.faces[f as usize].nbr[k];
                Located::Edge(EdgeFaces { faces: [f, g], n: if g == NONE { 1 } else { 2 } })
            }
        }
    }
}

/// A point and where it lies in a [`FreeMesh`] ([`FreeMesh::spot`]), for the questions that
/// would each locate it again. Only for the mesh that made it.
#[derive(Debug, Clone, PartialEq)]
pub struct Spot {
    pub(crate) p: Coord<f64>,
    pub(crate) at: Option<Located>,
}

/// The face a ray enters beyond a vertex ([`FreeMesh::ray_beyond`]): `face`, with the vertex
/// at its corner `j` and its other corners `a` (right of the ray) and `b` (left); `along_a` or
/// `along_b` when the ray runs along the face's side from the vertex to that corner instead of
/// entering it.
pub(crate) struct RayBeyond {
    pub(crate) face: u32,
    pub(crate) j: usize,
    pub(crate) a: u32,
    pub(crate) b: u32,
    pub(crate) along_a: bool,
    pub(crate) along_b: bool,
}

/// Where a point lies in the mesh.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Located {
    Face(u32),
    Edge(EdgeFaces),
    Vertex(u32),
}

/// The one or two faces on either side of the edge a point lies inside, kept inline (a query
/// on a grid map starts on an edge as often as not).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct EdgeFaces {
    faces: [u32; 2],
    n: u8,
}

impl std::ops::Deref for EdgeFaces {
    type Target = [u32];
    fn deref(&self) -> &[u32] {
        &self.faces[..usize::from(self.n)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::{LineString, Polygon};
    use proptest::prelude::*;

    /// Every face whose closed triangle holds `p`, by brute force.
    fn holding(mesh: &FreeMesh, p: Coord<f64>) -> Vec<u32> {
        (0..mesh.faces.len() as u32)
            .filter(|&f| {
                let t = mesh.faces[f as usize].tri;
                (0..3).all(|k| orient(mesh.pos[t[(k + 1) % 3] as usize], mesh.pos[t[(k + 2) % 3] as usize], p) >= 0)
            })
            .collect()
    }

    /// A triangulation made alongside the free space gives the same mesh as one made from it;
    /// one of another free space is refused.
    #[test]
    fn a_triangulation_made_alongside_gives_the_same_mesh() {
        let sq = |x: f64| Polygon::new(LineString::from(vec![(x, 0.), (x + 2., 0.), (x + 2., 2.), (x, 2.)]), vec![]);
        let (fs, tri) = FreeSpace::new_alongside(&[sq(0.), sq(5.)], None, Triangulation::new);
        let mesh = FreeMesh::from_triangulation(tri.expect("triangulated"), &fs).expect("same vertices");
        let plain = FreeMesh::new(&fs).expect("mesh");
        assert_eq!((mesh.pos.clone(), mesh.faces.clone(), mesh.fan.clone()), (plain.pos, plain.faces, plain.fan));
        let other = FreeSpace::new(&[sq(0.), sq(6.)], None);
        let tri = Triangulation::new(other.vertices(), other.edges(), other.bbox()).expect("triangulated");
        let err = FreeMesh::from_triangulation(tri, &fs).expect_err("other vertices");
        assert!(err.to_string().contains("other vertices"), "{err}");
    }

    proptest! {
        /// The walk finds what a scan of every face finds: the one face holding the point, the
        /// two faces of the edge it is on, or the vertex it is.
        #[test]
        fn location_equals_a_scan_of_every_face(
            rects in prop::collection::vec((0i32..12, 0i32..12, 1i32..4, 1i32..4), 1..10),
            points in prop::collection::vec((-40i32..80, -40i32..80), 1..40),
        ) {
            let polys: Vec<Polygon<f64>> = rects
                .iter()
                .map(|&(x, y, w, h)| {
                    let (x, y, w, h) = (f64::from(x), f64::from(y), f64::from(w), f64::from(h));
                    Polygon::new(LineString::from(vec![(x, y), (x + w, y), (x + w, y + h), (x, y + h)]), vec![])
                })
                .collect();
            let fs = FreeSpace::new(&polys, None);
            let mesh = FreeMesh::new(&fs).expect("mesh");
            for &(x, y) in &points {
                // Halves: lattice points (vertices, edges) and points between.
                let p = Coord { x: f64::from(x) / 2.0, y: f64::from(y) / 2.0 };
                let mut want = holding(&mesh, p);
                match mesh.locate(p) {
                    None => prop_assert!(want.is_empty(), "{:?} not found, in {:?}", p, want),
                    Some(Located::Face(f)) => prop_assert_eq!(want, vec![f]),
                    Some(Located::Edge(faces)) => {
                        let mut faces = faces.to_vec();
                        faces.sort_unstable();
                        want.sort_unstable();
                        prop_assert_eq!(faces, want);
                    }
                    Some(Located::Vertex(v)) => {
                        prop_assert_eq!(mesh.pos[v as usize], p);
                        prop_assert_eq!(want.len(), mesh.fan(v).len());
                    }
                }
            }
        }
    }
}
