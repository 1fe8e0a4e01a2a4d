//! Visibility by triangular expansion (Bungiu, Hemmer, Hershberger, Huang and Kröller 2014):
//! from the faces around a point, walk into each neighbouring face across every edge that is not
//! a wall, keeping the window of directions through which the point can still see, and report
//! every vertex that falls inside a window. Every decision is an exact orientation test on input
//! coordinates, so the walk never loses a vertex to rounding.

use crate::mesh::{FaceKind, FreeMesh, Located, NONE};
use geo::Coord;
use viaplan_geom::orient;

/// A face entered across its edge `(a, b)`, `a` on the right and `b` on the left as seen from
/// the viewpoint, with the window of directions from ray `r` (right) to ray `l` (left).
#[derive(Debug, Clone, Copy)]
struct Step {
    face: u32,
    a: u32,
    b: u32,
    r: u32,
    l: u32,
    /// [`Tangent::side`] of the rays `r` and `l` (0 without a tangent filter).
    side_r: i8,
    side_l: i8,
    certain: bool,
}

/// The directions a path node needs: the tangent filter keeps only edges along a line that
/// grazes the corner, so a window strictly inside the blocked wedge `(last, first)` or its mirror
/// image can be dropped.
#[derive(Debug, Clone, Copy)]
struct Tangent {
    last: Coord<f64>,
    first: Coord<f64>,
}

impl Tangent {
    /// Direction towards `t` strictly inside the blocked wedge (+1), its mirror image (-1), or
    /// neither (0).
    #[inline]
    fn side(&self, p: Coord<f64>, t: Coord<f64>) -> i8 {
        let (o1, o2) = (orient(p, self.last, t), orient(p, t, self.first));
        if o1 > 0 && o2 > 0 {
            1
        } else if o1 < 0 && o2 < 0 {
            -1
        } else {
            0
        }
    }
}

struct Expansion<'m, F> {
    mesh: &'m FreeMesh,
    p: Coord<f64>,
    tangent: Option<Tangent>,
    stack: Vec<Step>,
    /// Vertices on the edge of a window: the ray from the viewpoint through them is walked on
    /// beyond them (a segment may pass exactly through a vertex, sliding along obstacle sides).
    rays: Vec<u32>,
    walked: std::collections::HashSet<u32>,
    emit: F,
}

impl<F: FnMut(u32, bool)> Expansion<'_, F> {
    #[inline]
    fn report(&mut self, v: u32, certain: bool) {
        if v < self.mesh.n_free {
            (self.emit)(v, certain);
        }
    }

    /// Reports `v`, seen exactly along the edge of a window, and queues the walk beyond it.
    #[inline]
    fn report_on_ray(&mut self, v: u32) {
        self.report(v, false);
        self.rays.push(v);
    }

    /// Walks the ray from the viewpoint through vertex `o` on beyond `o`, reporting every vertex
    /// exactly on it, until it crosses a wall or enters a blocked face.
    fn walk_ray(&mut self, mut o: u32) {
        let m = self.mesh;
        let p = self.p;
        'vertex: loop {
            if !self.walked.insert(o) {
                return;
            }
            let po = m.pos[o as usize];
            // The face the ray enters beyond `o`, or the edge it runs along.
            for &f in m.fan(o) {
                let t = m.tri[f as usize];
                let j = t.iter().position(|&x| x == o).unwrap_or(0);
                let (a, b) = (t[(j + 1) % 3], t[(j + 2) % 3]);
                let (pa, pb) = (m.pos[a as usize], m.pos[b as usize]);
                let (sa, sb) = (orient(po, pa, p), orient(po, p, pb));
                if sa > 0 || sb > 0 {
                    continue;
                }
                if sa == 0 {
                    self.report(a, false);
                    o = a;
                    continue 'vertex;
                }
                if sb == 0 {
                    self.report(b, false);
                    o = b;
                    continue 'vertex;
                }
                if m.kind[f as usize] == FaceKind::Blocked {
                    return;
                }
                // Strictly inside the face: cross its far edge and walk on through faces.
                let (mut face, mut k, mut x, mut y) = (f, j, a, b);
                loop {
                    if m.walls[face as usize] & (1 << k) != 0 {
                        return;
                    }
                    let g = m.nbr[face as usize][k];
                    if g == NONE || m.kind[g as usize] == FaceKind::Blocked {
                        return;
                    }
                    let tg = m.tri[g as usize];
                    let (mut ix, mut iy, mut iw) = (0, 0, 0);
                    for (i, &v) in tg.iter().enumerate() {
                        if v == x {
                            ix = i;
                        } else if v == y {
                            iy = i;
                        } else {
                            iw = i;
                        }
                    }
                    let w = tg[iw];
                    let sw = orient(p, po, m.pos[w as usize]);
                    if sw == 0 {
                        self.report(w, false);
                        o = w;
                        continue 'vertex;
                    }
                    // The ray leaves through the edge joining `w` to the end on the other side.
                    if sw == orient(p, po, m.pos[x as usize]) {
                        (face, k, x) = (g, ix, w);
                    } else {
                        (face, k, y) = (g, iy, w);
                    }
                }
            }
            return;
        }
    }

    #[inline]
    fn side(&self, v: u32) -> i8 {
        self.tangent.map_or(0, |t| t.side(self.p, self.mesh.pos[v as usize]))
    }

    /// As [`Self::cross_sided`], with the tangent sides of the window's rays still to find.
    #[inline]
    fn cross(&mut self, face: u32, k: usize, a: u32, b: u32, (r, l): (u32, u32), certain: bool) {
        let (sr, sl) = (self.side(r), self.side(l));
        self.cross_sided(face, k, (a, b), (r, l), (sr, sl), certain);
    }

    /// Walks from `face` across its edge opposite vertex index `k` (endpoints `a` right and `b`
    /// left as seen from the viewpoint) with the window from ray `r` to ray `l`, whose tangent
    /// sides are `side_r` and `side_l`.
    #[inline]
    fn cross_sided(
        &mut self,
        face: u32,
        k: usize,
        (a, b): (u32, u32),
        (r, l): (u32, u32),
        (side_r, side_l): (i8, i8),
        certain: bool,
    ) {
        let m = self.mesh;
        if m.walls[face as usize] & (1 << k) != 0 {
            return;
        }
        let next = m.nbr[face as usize][k];
        if next == NONE {
            return;
        }
        let kind = m.kind[next as usize];
        if kind == FaceKind::Blocked {
            return;
        }
        if side_r != 0 && side_r == side_l {
            // The whole window lies strictly inside the blocked wedge or its mirror image.
            return;
        }
        self.stack.push(Step { face: next, a, b, r, l, side_r, side_l, certain: certain && kind == FaceKind::Free });
    }

    fn run(&mut self) {
        let m = self.mesh;
        loop {
            let Some(s) = self.stack.pop() else {
                match self.rays.pop() {
                    Some(v) => {
                        self.walk_ray(v);
                        continue;
                    }
                    None => return,
                }
            };
            let t = m.tri[s.face as usize];
            let (mut ia, mut ib, mut io) = (0, 0, 0);
            for (i, &v) in t.iter().enumerate() {
                if v == s.a {
                    ia = i;
                } else if v == s.b {
                    ib = i;
                } else {
                    io = i;
                }
            }
            let o = t[io];
            let po = m.pos[o as usize];
            let sr = orient(self.p, m.pos[s.r as usize], po);
            let sl = orient(self.p, m.pos[s.l as usize], po);
            if sr >= 0 && sl <= 0 {
                if sr > 0 && sl < 0 {
                    self.report(o, s.certain);
                } else {
                    self.report_on_ray(o);
                }
                let side_o = self.side(o);
                if sr > 0 {
                    // Right part: across (a, o), the edge opposite b.
                    self.cross_sided(s.face, ib, (s.a, o), (s.r, o), (s.side_r, side_o), s.certain);
                }
                if sl < 0 {
                    // Left part: across (o, b), the edge opposite a.
                    self.cross_sided(s.face, ia, (o, s.b), (o, s.l), (side_o, s.side_l), s.certain);
                }
            } else if sr < 0 {
                self.cross_sided(s.face, ia, (o, s.b), (s.r, s.l), (s.side_r, s.side_l), s.certain);
            } else {
                self.cross_sided(s.face, ib, (s.a, o), (s.r, s.l), (s.side_r, s.side_l), s.certain);
            }
        }
    }

    /// Starts from mesh vertex `v` (the viewpoint): every face around it that is not blocked.
    fn start_at_vertex(&mut self, v: u32) {
        let m = self.mesh;
        for &f in m.fan(v) {
            let kind = m.kind[f as usize];
            if kind == FaceKind::Blocked {
                continue;
            }
            let t = m.tri[f as usize];
            let j = t.iter().position(|&x| x == v).unwrap_or(0);
            let (a, b) = (t[(j + 1) % 3], t[(j + 2) % 3]);
            let certain = kind == FaceKind::Free;
            self.report(a, certain);
            self.report(b, certain);
            self.rays.extend([a, b]);
            self.cross(f, j, a, b, (a, b), certain);
        }
    }

    /// Starts from a point inside `f` or on one of its edges (that edge is left to the face on
    /// its other side).
    fn start_in_face(&mut self, f: u32) {
        let m = self.mesh;
        let kind = m.kind[f as usize];
        if kind == FaceKind::Blocked {
            return;
        }
        let certain = kind == FaceKind::Free;
        let t = m.tri[f as usize];
        for k in 0..3 {
            let (x, y) = (t[(k + 1) % 3], t[(k + 2) % 3]);
            self.report(t[k], certain);
            self.rays.push(t[k]);
            if orient(m.pos[x as usize], m.pos[y as usize], self.p) > 0 {
                self.cross(f, k, x, y, (x, y), certain);
            }
        }
    }
}

impl FreeMesh {
    /// Every free-space vertex visible from free-space vertex `v`, each with whether the
    /// segment to it is certainly clear (it runs through the inside of free faces): `false`
    /// means it may be clear and needs the exact segment test. Vertices may be reported more
    /// than once. With `tangent = Some((last, first))` (a path node's blocked wedge, as in
    /// `viaplan_graph::PathNode`), windows that only hold directions no tangent could take are
    /// not walked.
    ///
    /// The result is a superset of the vertices `v` sees in the closed free space, minus the
    /// segments that leave `v` into a blocked face.
    pub fn visible_from_vertex(&self, v: u32, tangent: Option<(Coord<f64>, Coord<f64>)>, emit: impl FnMut(u32, bool)) {
        if v >= self.n_free {
            return;
        }
        let mut e = Expansion {
            mesh: self,
            p: self.pos[v as usize],
            tangent: tangent.map(|(last, first)| Tangent { last, first }),
            stack: Vec::new(),
            rays: Vec::new(),
            walked: Default::default(),
            emit,
        };
        e.start_at_vertex(v);
        e.run();
    }

    /// Every free-space vertex visible from the point `p`, as in
    /// [`FreeMesh::visible_from_vertex`]. Returns `false` (and reports nothing) when `p` lies
    /// outside the mesh's frame, where the caller needs another way.
    pub fn visible_from_point(&self, p: Coord<f64>, emit: impl FnMut(u32, bool)) -> bool {
        let Some(at) = self.locate(p) else { return false };
        let mut e = Expansion {
            mesh: self,
            p,
            tangent: None,
            stack: Vec::new(),
            rays: Vec::new(),
            walked: Default::default(),
            emit,
        };
        match at {
            Located::Face(f) => e.start_in_face(f),
            Located::Edge(faces) => faces.iter().for_each(|&f| e.start_in_face(f)),
            Located::Vertex(v) => e.start_at_vertex(v),
        }
        e.run();
        true
    }
}
