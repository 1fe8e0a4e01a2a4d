//! The triangulation itself: spade's constrained Delaunay triangulation of every vertex of a
//! free space, with the obstacle and boundary edges as constraints, flattened into arrays the
//! visibility expansion walks.

use crate::MeshError;
use geo::Coord;
use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, HasPosition, Point2, PositionInTriangulation, Triangulation};
use viaplan_geom::{FreeSpace, orient};

/// No face (the outside of the convex hull), no vertex.
pub(crate) const NONE: u32 = u32::MAX;

/// A vertex of the triangulation: a free-space vertex (`id` its index) or a frame corner.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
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
    cdt: ConstrainedDelaunayTriangulation<MeshVertex>,
    /// Mesh vertex positions (free-space vertices first, in their order, then the frame).
    pub(crate) pos: Vec<Coord<f64>>,
    /// Number of free-space vertices (mesh vertices at or above it are frame corners).
    pub(crate) n_free: u32,
    /// Per face, its vertices counter-clockwise.
    pub(crate) tri: Vec<[u32; 3]>,
    /// Per face, the face across the edge opposite vertex `k` (`NONE` outside the hull).
    pub(crate) nbr: Vec<[u32; 3]>,
    /// Per face, bit `k`: the edge opposite vertex `k` is a constraint (blocks sight).
    pub(crate) walls: Vec<u8>,
    pub(crate) kind: Vec<FaceKind>,
    /// Faces around each mesh vertex (CSR).
    fan_off: Vec<u32>,
    fan: Vec<u32>,
    skipped: usize,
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
        let verts = fs.vertices();
        let n_free = verts.len() as u32;
        let mut pos: Vec<Coord<f64>> = verts.to_vec();
        // The frame: a box seven times the map's size, so that query points well outside the
        // map still lie in a face.
        if let Some(b) = fs.bbox() {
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
        let vertices: Vec<MeshVertex> = pos.iter().map(|p| MeshVertex { pos: Point2::new(p.x, p.y) }).collect();
        let mut edges: Vec<[usize; 2]> = fs
            .edges()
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
            let p = v.position();
            if pos[v.fix().index()] != (Coord { x: p.x, y: p.y }) {
                return Err(MeshError::Triangulation { reason: format!("vertex {} moved", v.fix().index()) });
            }
        }
        let nf = cdt.num_inner_faces();
        let mut tri = Vec::with_capacity(nf);
        let mut nbr = Vec::with_capacity(nf);
        let mut walls = Vec::with_capacity(nf);
        for face in cdt.inner_faces() {
            debug_assert_eq!(face.fix().index(), tri.len() + 1);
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
            tri.push(vs);
            nbr.push(nb);
            walls.push(w);
        }
        let mut fan_off = vec![0u32; pos.len() + 1];
        for t in &tri {
            for &v in t {
                fan_off[v as usize + 1] += 1;
            }
        }
        for i in 0..pos.len() {
            fan_off[i + 1] += fan_off[i];
        }
        let mut fill = fan_off.clone();
        let mut fan = vec![0u32; fan_off[pos.len()] as usize];
        for (f, t) in tri.iter().enumerate() {
            for &v in t {
                fan[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        let mut mesh = FreeMesh {
            cdt,
            pos,
            n_free,
            tri,
            nbr,
            walls,
            kind: vec![FaceKind::Free; nf],
            fan_off,
            fan,
            skipped: conflicts.len(),
        };
        mesh.classify(fs, &conflicts);
        Ok(mesh)
    }

    /// Marks every face free, blocked or mixed: faces joined by non-constraint edges form a
    /// component; a component crossed by a left-out edge is mixed, any other is decided by one
    /// exact point test at a point strictly inside one of its faces.
    fn classify(&mut self, fs: &FreeSpace, conflicts: &[[usize; 2]]) {
        let nf = self.tri.len();
        // Faces a left-out edge crosses (or runs along): mixed, and barriers to the fill.
        let mut crossed = vec![false; nf];
        for &[a, b] in conflicts {
            let (ha, hb) = (FixedVertexHandle::from_index(a), FixedVertexHandle::from_index(b));
            for x in spade::LineIntersectionIterator::new_from_handles(&self.cdt, ha, hb) {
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
                    let g = self.nbr[f as usize][k];
                    if g != NONE
                        && self.walls[f as usize] & (1 << k) == 0
                        && comp[g as usize] == NONE
                        && !crossed[g as usize]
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
        for (t, &c) in self.tri.iter().zip(&comp) {
            if c == NONE || state[c as usize].is_some() {
                continue;
            }
            let [a, b, d] = t.map(|v| self.pos[v as usize]);
            let m = Coord { x: (a.x + b.x + d.x) / 3.0, y: (a.y + b.y + d.y) / 3.0 };
            if orient(a, b, m) > 0 && orient(b, d, m) > 0 && orient(d, a, m) > 0 {
                state[c as usize] = Some(if fs.point_free(m) { FaceKind::Free } else { FaceKind::Blocked });
            }
        }
        for (kind, c) in self.kind.iter_mut().zip(&comp) {
            *kind = if *c == NONE { FaceKind::Mixed } else { state[*c as usize].unwrap_or(FaceKind::Mixed) };
        }
    }

    /// Number of faces.
    pub fn face_count(&self) -> usize {
        self.tri.len()
    }

    /// Obstacle edges that crossed another and so are not constraints (their faces are tested
    /// exactly): 0 when no two obstacles overlap.
    pub fn skipped_edges(&self) -> usize {
        self.skipped
    }

    /// Faces whose inside is not known without an exact test (crossed by a left-out edge).
    pub fn mixed_faces(&self) -> usize {
        self.kind.iter().filter(|&&k| k == FaceKind::Mixed).count()
    }

    /// Whether `p` is free, from the face it lies strictly inside: `None` when it lies on an
    /// edge or a vertex, in a face of overlapping obstacles, or outside the frame (then ask
    /// `FreeSpace::point_free`).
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
        match self.locate(p)? {
            Located::Face(f) => match self.kind[f as usize] {
                FaceKind::Free => Some(true),
                FaceKind::Blocked => Some(false),
                FaceKind::Mixed => None,
            },
            _ => None,
        }
    }

    /// The cone at `x` in `fs` (the free space this mesh triangulates): open in every direction
    /// when `x` lies strictly inside a free face (no edge passes through it), else
    /// `FreeSpace::cone_at`'s exact answer. Cheaper than the exact cone for points in open
    /// ground.
    pub fn cone_at(&self, fs: &FreeSpace, x: Coord<f64>) -> viaplan_geom::Cone {
        match self.free_at(x) {
            Some(true) => viaplan_geom::Cone::open(x),
            _ => fs.cone_at(x),
        }
    }

    /// `p` lies in the frame (in a face, on an edge or at a vertex of the triangulation).
    pub fn covers(&self, p: Coord<f64>) -> bool {
        self.locate(p).is_some()
    }

    /// The faces around mesh vertex `v`.
    pub(crate) fn fan(&self, v: u32) -> &[u32] {
        &self.fan[self.fan_off[v as usize] as usize..self.fan_off[v as usize + 1] as usize]
    }

    /// Where `p` lies: the faces that hold it (one, two on an edge, a fan at a vertex) and the
    /// mesh vertex it is, if any. `None` outside the frame.
    pub(crate) fn locate(&self, p: Coord<f64>) -> Option<Located> {
        if spade::validate_coordinate(p.x).is_err() || spade::validate_coordinate(p.y).is_err() {
            return None;
        }
        match self.cdt.locate(Point2::new(p.x, p.y)) {
            PositionInTriangulation::OnFace(f) => Some(Located::Face(f.index() as u32 - 1)),
            PositionInTriangulation::OnEdge(e) => {
                let e = self.cdt.directed_edge(e);
                let faces: Vec<u32> = [e.face(), e.rev().face()]
                    .iter()
                    .filter_map(|f| f.as_inner())
                    .map(|f| f.fix().index() as u32 - 1)
                    .collect();
                Some(Located::Edge(faces))
            }
            PositionInTriangulation::OnVertex(v) => Some(Located::Vertex(v.index() as u32)),
            _ => None,
        }
    }
}

/// Where a point lies in the mesh.
pub(crate) enum Located {
    Face(u32),
    Edge(Vec<u32>),
    Vertex(u32),
}
