//! Visibility by triangular expansion (Bungiu, Hemmer, Hershberger, Huang and Kröller 2014):
//! from the faces around a point, walk into each neighbouring face across every edge that is not
//! a wall, keeping the window of directions through which the point can still see, and report
//! every vertex that falls inside a window. Every decision is an exact orientation test on input
//! coordinates, so the walk never loses a vertex to rounding.
//!
//! A vertex seen exactly along the edge of a window lies behind the vertex that bounds the
//! window (the segment to it passes through that vertex), and the ray through both is walked on
//! beyond it, since the segment may slide along obstacle sides on either hand. Such a segment is
//! clear when every vertex it passes lets a straight line through within one free sector
//! (`Cone::passes_straight`), which is checked as the walk goes: a vertex that does not ends the
//! ray, and the others come out with a proof of visibility and need no segment test.

use crate::mesh::{FaceKind, FreeMesh, Located, NONE, RayBeyond, Spot};
use geo::Coord;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::hash::{BuildHasherDefault, Hasher};
use viaplan_geom::{FreeSpace, closest_on_segment, dist, orient};

/// A face entered across its edge `(a, b)`, `a` on the right and `b` on the left as seen from
/// the viewpoint, with the window of directions from ray `r` (right) to ray `l` (left).
#[derive(Debug, Clone, Copy)]
struct Step {
    face: u32,
    a: u32,
    b: u32,
    r: u32,
    l: u32,
    /// [`Expansion::side`] of the rays `r` and `l` (0 without a filter).
    side_r: u8,
    side_l: u8,
    /// Every face walked so far is free (no face of overlapping obstacles).
    free: bool,
    /// The segments from the viewpoint to `r` and to `l` are certainly clear.
    clear_r: bool,
    clear_l: bool,
}

/// The directions a path node needs: the tangent filter keeps only edges along a line that
/// grazes the corner, so a window strictly inside the blocked wedge `(last, first)` or its mirror
/// image can be dropped.
#[derive(Debug, Clone, Copy)]
struct Tangent {
    last: Coord<f64>,
    first: Coord<f64>,
}

/// Bits of [`Expansion::side`]: a direction strictly inside the blocked wedge, strictly inside
/// its mirror image, or strictly below the viewpoint. Each set is convex and a window spans less
/// than a half-turn, so a window whose two rays share a bit lies wholly inside that set.
const WEDGE: u8 = 1;
const MIRROR: u8 = 2;
const BELOW: u8 = 4;

impl Tangent {
    /// Direction towards `t` strictly inside the blocked wedge ([`WEDGE`]), its mirror image
    /// ([`MIRROR`]), or neither (0).
    #[inline]
    fn side(&self, p: Coord<f64>, t: Coord<f64>) -> u8 {
        let (o1, o2) = (orient(p, self.last, t), orient(p, t, self.first));
        if o1 > 0 && o2 > 0 {
            WEDGE
        } else if o1 < 0 && o2 < 0 {
            MIRROR
        } else {
            0
        }
    }
}

/// The direction from `p` to `t` is *upward*: `t` lies above `p`, or level with it and to its
/// right. Of two distinct points, exactly one is upward from the other.
#[inline]
fn upward(p: Coord<f64>, t: Coord<f64>) -> bool {
    t.y > p.y || (t.y == p.y && t.x > p.x)
}

/// Hashes a vertex index by one multiplication (Fibonacci hashing): the walked rays' keys are
/// small integers of the expansion's own, no input an adversary chooses.
#[derive(Default)]
struct VertexHasher(u64);

impl Hasher for VertexHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u32(&mut self, x: u32) {
        self.0 = (self.0 ^ u64::from(x)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

/// Where an expansion reports the vertices it sees.
trait Emit {
    fn emit(&mut self, v: u32, certain: bool);
}

impl<F: FnMut(u32, bool)> Emit for F {
    #[inline]
    fn emit(&mut self, v: u32, certain: bool) {
        self(v, certain)
    }
}

/// The reports of a [`ViewFrontier`], kept until they are handed out.
#[derive(Debug, Default)]
struct Buffer(Vec<(u32, bool)>);

impl Emit for Buffer {
    #[inline]
    fn emit(&mut self, v: u32, certain: bool) {
        self.0.push((v, certain));
    }
}

/// What a goal-directed expansion has still to walk: a window, or a ray on beyond a vertex.
#[derive(Debug, Clone, Copy)]
enum Item {
    Window(Step),
    Ray(u32, bool),
}

/// An [`Item`] with its bound: every vertex it may yet report has a distance from the viewpoint
/// plus a distance to the goal of at least `key`. Ordered for a min-heap (ties by `seq`, the
/// order of queuing, so that the walk is deterministic).
#[derive(Debug, Clone, Copy)]
struct Keyed {
    key: f64,
    seq: u64,
    item: Item,
}

impl PartialEq for Keyed {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Keyed {}
impl PartialOrd for Keyed {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Keyed {
    fn cmp(&self, other: &Self) -> Ordering {
        other.key.total_cmp(&self.key).then(other.seq.cmp(&self.seq))
    }
}

/// A lower bound of `|p - x| + |x - g|` over the points `x` of the segment `a b`, a little
/// below it for rounding (the margin covers [`dist`]'s ulp): every point seen from `p` through the segment is at least this far
/// from `p` and the goal together (the straight line to it crosses the segment, and the
/// triangle inequality does the rest).
#[inline]
fn through_bound(p: Coord<f64>, g: Coord<f64>, a: Coord<f64>, b: Coord<f64>) -> f64 {
    let (_, cp) = closest_on_segment(a, b, p);
    let (_, cg) = closest_on_segment(a, b, g);
    dist(p, g).max(dist(p, cp) + dist(cg, g)) * (1.0 - 1e-12)
}

struct Expansion<'m, F> {
    mesh: &'m FreeMesh,
    fs: &'m FreeSpace,
    p: Coord<f64>,
    tangent: Option<Tangent>,
    /// Only upward vertices ([`upward`]) are reported, and only what may hold them walked.
    upward: bool,
    stack: Vec<Step>,
    /// Vertices on the edge of a window, with whether the segment to them is certainly clear:
    /// the ray from the viewpoint through them is walked on beyond them.
    rays: Vec<(u32, bool)>,
    /// Rays walked, and whether the walk knew its start was clear.
    walked: HashMap<u32, bool, BuildHasherDefault<VertexHasher>>,
    /// Every face walked, when asked for (with repeats).
    faces: Option<Vec<u32>>,
    /// Vertices a ray is not walked on beyond (see [`NodeView::relay`]).
    relay: Option<&'m dyn Fn(u32) -> bool>,
    /// Nothing farther from the viewpoint than this need be reported: an edge (or a ray's
    /// vertex) farther than it, with a margin for rounding, is not walked past.
    reach: f64,
    /// The goal of a goal-directed walk ([`ViewFrontier`]): windows and rays wait in `queue`,
    /// least bound first, instead of on `stack` and `rays`.
    goal: Option<Coord<f64>>,
    queue: BinaryHeap<Keyed>,
    seq: u64,
    emit: F,
}

impl<'m, F: Emit> Expansion<'m, F> {
    /// An expansion from `p`, nothing walked yet: no tangent filter, relay, reach or goal (the
    /// callers set those they need).
    fn new(mesh: &'m FreeMesh, fs: &'m FreeSpace, p: Coord<f64>, emit: F) -> Self {
        Expansion {
            mesh,
            fs,
            p,
            tangent: None,
            upward: false,
            stack: Vec::with_capacity(32),
            rays: Vec::with_capacity(32),
            walked: HashMap::default(),
            faces: None,
            relay: None,
            reach: f64::INFINITY,
            goal: None,
            queue: BinaryHeap::new(),
            seq: 0,
            emit,
        }
    }

    /// Starts from where the viewpoint lies: the faces around it that are not blocked.
    fn start(&mut self, at: &Located) {
        match at {
            Located::Face(f) => self.start_in_face(*f),
            Located::Edge(faces) => faces.iter().for_each(|&f| self.start_in_face(f)),
            Located::Vertex(v) => self.start_at_vertex(*v),
        }
    }

    /// Queues `item`: at once (depth first) without a goal, else by its bound.
    #[inline]
    fn queue_item(&mut self, item: Item, key: impl FnOnce(&Self, Coord<f64>) -> f64) {
        match (self.goal, item) {
            (None, Item::Window(step)) => self.stack.push(step),
            (None, Item::Ray(v, clear)) => self.rays.push((v, clear)),
            (Some(g), item) => {
                let key = key(self, g);
                self.seq += 1;
                self.queue.push(Keyed { key, seq: self.seq, item });
            }
        }
    }

    /// Face `f` is walked: some of it may be seen.
    #[inline]
    fn walk_face(&mut self, f: u32) {
        if let Some(faces) = &mut self.faces {
            faces.push(f);
        }
    }

    #[inline]
    fn report(&mut self, v: u32, certain: bool) {
        if v < self.mesh.n_free && (!self.upward || upward(self.p, self.mesh.pos[v as usize])) {
            self.emit.emit(v, certain);
        }
    }

    /// Every point of the mesh edge `(a, b)` lies beyond the reach (so does all that is seen
    /// across it).
    #[inline]
    fn out_of_reach(&self, a: u32, b: u32) -> bool {
        self.reach.is_finite() && {
            let m = self.mesh;
            let (_, c) = closest_on_segment(m.pos[a as usize], m.pos[b as usize], self.p);
            (c.x - self.p.x).hypot(c.y - self.p.y) > self.reach
        }
    }

    /// A ray through free-space vertex `v` ends there ([`NodeView::relay`]); the frame's
    /// corners relay nothing.
    #[inline]
    fn relays(&self, v: u32) -> bool {
        v < self.mesh.n_free && self.relay.is_some_and(|relay| relay(v))
    }

    /// A straight line from the viewpoint through vertex `v` goes on past it in free space.
    #[inline]
    fn passes(&self, v: u32) -> bool {
        v < self.mesh.n_free && self.fs.vertex_cone(v as usize).passes_straight(self.p)
    }

    /// Reports `v`, seen exactly along the edge of a window (or as a corner of a first face),
    /// and queues the walk on beyond it.
    #[inline]
    fn report_on_ray(&mut self, v: u32, certain: bool) {
        self.report(v, certain);
        if self.upward && !upward(self.p, self.mesh.pos[v as usize]) {
            // All beyond `v` along the ray lies the same way from the viewpoint.
            return;
        }
        if self.relays(v) {
            // `v` sees on along this ray itself (see `walk_ray`).
            return;
        }
        // Beyond `v` along the ray, every point is farther from the viewpoint and the goal
        // together than `v` is.
        self.queue_item(Item::Ray(v, certain), |e, g| {
            let pv = e.mesh.pos[v as usize];
            (dist(pv, e.p) + dist(pv, g)) * (1.0 - 1e-12)
        });
    }

    /// Walks the ray from the viewpoint through vertex `o` on beyond `o`, reporting every vertex
    /// exactly on it, until it crosses a wall or enters a blocked face. `clear`: the segment to
    /// `o` is certainly clear.
    fn walk_ray(&mut self, mut o: u32, clear: bool) {
        let m = self.mesh;
        let p = self.p;
        // Clear up to the vertex being left and every face on the way free.
        let mut clear = clear;
        'vertex: loop {
            if self.relays(o) {
                // `o` sees on along this ray itself; the caller goes through it.
                return;
            }
            match self.walked.get(&o) {
                Some(&known) if known || !clear => return,
                _ => {
                    self.walked.insert(o, clear);
                }
            }
            if !self.passes(o) {
                // A straight line cannot go on past `o` (it would enter an obstacle or squeeze
                // between two that touch there): nothing beyond is seen along this ray.
                return;
            }
            if self.out_of_reach(o, o) {
                // All beyond `o` along the ray is farther still.
                return;
            }
            let po = m.pos[o as usize];
            // The face the ray enters beyond `o`, or the edge it runs along.
            let Some(RayBeyond { face: f, j, a, b, along_a, along_b }) = m.ray_beyond(o, p) else { return };
            if along_a || along_b {
                // Along the edge to `a` (or `b`): no vertex lies between, and it is clear when
                // a free face borders it (else an edge left out may cross it).
                let (next, k) = if along_a { (a, (j + 2) % 3) } else { (b, (j + 1) % 3) };
                let here = &m.faces[f as usize];
                let other = here.nbr[k];
                let free_side =
                    here.kind == FaceKind::Free || (other != NONE && m.faces[other as usize].kind == FaceKind::Free);
                // The edge bounds `f`: every point along it is in that face's closure.
                self.walk_face(f);
                clear = clear && free_side;
                self.report(next, clear);
                o = next;
                continue 'vertex;
            }
            match m.faces[f as usize].kind {
                FaceKind::Blocked => return,
                FaceKind::Mixed => clear = false,
                FaceKind::Free => {}
            }
            self.walk_face(f);
            // Strictly inside the face: cross its far edge and walk on through faces.
            let (mut face, mut k, mut x, mut y) = (f, j, a, b);
            loop {
                let here = &m.faces[face as usize];
                if here.wall(k) || self.out_of_reach(x, y) {
                    return;
                }
                let g = here.nbr[k];
                if g == NONE {
                    return;
                }
                match m.faces[g as usize].kind {
                    FaceKind::Blocked => return,
                    FaceKind::Mixed => clear = false,
                    FaceKind::Free => {}
                }
                self.walk_face(g);
                let tg = m.faces[g as usize].tri;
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
                    self.report(w, clear);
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
    }

    /// Which of the sets of directions that need no walking the direction to vertex `v` lies
    /// strictly inside (bits [`WEDGE`], [`MIRROR`], [`BELOW`]; none without a tangent filter or
    /// an upward walk).
    #[inline]
    fn side(&self, v: u32) -> u8 {
        let t = self.mesh.pos[v as usize];
        let wedge = self.tangent.map_or(0, |tg| tg.side(self.p, t));
        if self.upward && t.y < self.p.y { wedge | BELOW } else { wedge }
    }

    /// Walks from `face` across its edge opposite vertex index `k` into the face beyond, with
    /// the window of `step` (its `face` is set here).
    #[inline]
    fn cross(&mut self, face: u32, k: usize, mut step: Step) {
        let m = self.mesh;
        let here = &m.faces[face as usize];
        if here.wall(k) || self.out_of_reach(here.tri[(k + 1) % 3], here.tri[(k + 2) % 3]) {
            return;
        }
        let next = here.nbr[k];
        if next == NONE {
            return;
        }
        let kind = m.faces[next as usize].kind;
        if kind == FaceKind::Blocked {
            return;
        }
        if step.side_r & step.side_l != 0 {
            // The whole window lies strictly inside the blocked wedge, its mirror image or
            // (walking upward) the half-plane below.
            return;
        }
        step.face = next;
        step.free = step.free && kind == FaceKind::Free;
        let (a, b) = (here.tri[(k + 1) % 3], here.tri[(k + 2) % 3]);
        self.queue_item(Item::Window(step), |e, g| {
            through_bound(e.p, g, e.mesh.pos[a as usize], e.mesh.pos[b as usize])
        });
    }

    /// A first window, from ray `r` to ray `l`, across edge `(r, l)` of `face` (opposite its
    /// vertex index `k`); `free`: the face is free.
    fn first_window(&mut self, face: u32, k: usize, (r, l): (u32, u32), free: bool) {
        let (side_r, side_l) = (self.side(r), self.side(l));
        let step = Step { face, a: r, b: l, r, l, side_r, side_l, free, clear_r: free, clear_l: free };
        self.cross(face, k, step);
    }

    fn run(&mut self) {
        loop {
            let Some(s) = self.stack.pop() else {
                match self.rays.pop() {
                    Some((v, clear)) => {
                        self.walk_ray(v, clear);
                        continue;
                    }
                    None => return,
                }
            };
            self.step(s);
        }
    }

    /// A goal-directed walk: every queued item whose bound is at most `limit`, least first.
    fn run_until(&mut self, limit: f64) {
        while self.queue.peek().is_some_and(|k| k.key <= limit) {
            let Some(k) = self.queue.pop() else { return };
            match k.item {
                Item::Window(s) => self.step(s),
                Item::Ray(v, clear) => self.walk_ray(v, clear),
            }
        }
    }

    /// Walks the window of `s` through its face: reports the face's far vertex if it is in
    /// the window, and queues the parts of the window beyond.
    #[inline]
    fn step(&mut self, s: Step) {
        let m = self.mesh;
        self.walk_face(s.face);
        let t = m.faces[s.face as usize].tri;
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
            // In the window. Strictly inside, the segment to `o` runs inside the walked
            // faces; on a bounding ray, it passes through the vertex that bounds it.
            let clear = if sr > 0 && sl < 0 {
                self.report(o, s.free);
                s.free
            } else {
                let (bound, clear) = if sr == 0 { (s.r, s.clear_r) } else { (s.l, s.clear_l) };
                if self.passes(bound) {
                    let clear = s.free && clear;
                    self.report_on_ray(o, clear);
                    clear
                } else {
                    // Hidden behind the vertex that bounds the window: a straight line
                    // cannot go on past it.
                    false
                }
            };
            let side_o = self.side(o);
            if sr > 0 {
                // Right part: across (a, o), the edge opposite b.
                let step = Step { b: o, l: o, side_l: side_o, clear_l: clear, ..s };
                self.cross(s.face, ib, step);
            }
            if sl < 0 {
                // Left part: across (o, b), the edge opposite a.
                let step = Step { a: o, r: o, side_r: side_o, clear_r: clear, ..s };
                self.cross(s.face, ia, step);
            }
        } else if sr < 0 {
            self.cross(s.face, ia, Step { a: o, ..s });
        } else {
            self.cross(s.face, ib, Step { b: o, ..s });
        }
    }

    /// Starts from mesh vertex `v` (the viewpoint): every face around it that is not blocked.
    fn start_at_vertex(&mut self, v: u32) {
        let m = self.mesh;
        for &f in m.fan(v) {
            let kind = m.faces[f as usize].kind;
            if kind == FaceKind::Blocked {
                continue;
            }
            self.walk_face(f);
            let t = m.faces[f as usize].tri;
            let j = t.iter().position(|&x| x == v).unwrap_or(0);
            let (a, b) = (t[(j + 1) % 3], t[(j + 2) % 3]);
            // The segments to `a` and `b` are edges of a free face.
            let free = kind == FaceKind::Free;
            self.report_on_ray(a, free);
            self.report_on_ray(b, free);
            self.first_window(f, j, (a, b), free);
        }
    }

    /// Starts from a point inside `f` or on one of its edges (that edge is left to the face on
    /// its other side).
    fn start_in_face(&mut self, f: u32) {
        let m = self.mesh;
        let kind = m.faces[f as usize].kind;
        if kind == FaceKind::Blocked {
            return;
        }
        self.walk_face(f);
        let free = kind == FaceKind::Free;
        let t = m.faces[f as usize].tri;
        for k in 0..3 {
            let (x, y) = (t[(k + 1) % 3], t[(k + 2) % 3]);
            self.report_on_ray(t[k], free);
            if orient(m.pos[x as usize], m.pos[y as usize], self.p) > 0 {
                self.first_window(f, k, (x, y), free);
            }
        }
    }
}

impl FreeMesh {
    /// Every vertex of `fs` (the free space this mesh triangulates) visible from its vertex
    /// `v`, each with whether the segment to it is certainly clear (it runs through free faces
    /// and passes every vertex on it straight): `false` means it may be clear and needs the
    /// exact segment test. Vertices may be reported more than once. With
    /// `tangent = Some((last, first))` (a path node's blocked wedge, as in
    /// `viaplan_graph::PathNode`), windows that only hold directions no tangent could take are
    /// not walked.
    ///
    /// The result is a superset of the vertices `v` sees in the closed free space, minus the
    /// segments that leave `v` into a blocked face.
    pub fn visible_from_vertex(
        &self,
        fs: &FreeSpace,
        v: u32,
        tangent: Option<(Coord<f64>, Coord<f64>)>,
        emit: impl FnMut(u32, bool),
    ) {
        self.expand_from_vertex(fs, v, tangent, None, (f64::INFINITY, false), emit);
    }

    /// The view of path node `v` a visibility graph needs ([`NodeView`]): as
    /// [`FreeMesh::visible_from_vertex`] with the node's tangent filter, except that a ray
    /// through a vertex for which `view.relay` holds is not walked on beyond it (what lies beyond
    /// along that line is left to that vertex's own view), vertices farther than `view.reach`
    /// may be left out, and with `view.upward` only upward vertices come out.
    pub fn visible_from_node(&self, fs: &FreeSpace, v: u32, view: &NodeView<'_>, emit: impl FnMut(u32, bool)) {
        // A margin for the rounding of the distances compared (a vertex exactly at the reach,
        // as the caller measures it, must still come out).
        let p = self.pos.get(v as usize).copied().unwrap_or_default();
        let reach = view.reach + 1e-9 * (view.reach + p.x.abs() + p.y.abs() + 1.0);
        self.expand_from_vertex(fs, v, Some(view.tangent), Some(view.relay), (reach, view.upward), emit);
    }

    fn expand_from_vertex(
        &self,
        fs: &FreeSpace,
        v: u32,
        tangent: Option<(Coord<f64>, Coord<f64>)>,
        relay: Option<&dyn Fn(u32) -> bool>,
        (reach, upward): (f64, bool),
        emit: impl FnMut(u32, bool),
    ) {
        if v >= self.n_free {
            return;
        }
        let mut e = Expansion::new(self, fs, self.pos[v as usize], emit);
        e.tangent = tangent.map(|(last, first)| Tangent { last, first });
        e.relay = relay;
        e.reach = reach;
        e.upward = upward;
        e.start_at_vertex(v);
        e.run();
    }

    /// Every vertex of `fs` visible from the point `p`, as in
    /// [`FreeMesh::visible_from_vertex`]. Returns `false` (and reports nothing) when `p` lies
    /// outside the mesh's frame, where the caller needs another way.
    pub fn visible_from_point(&self, fs: &FreeSpace, p: Coord<f64>, emit: impl FnMut(u32, bool)) -> bool {
        self.visible_from_spot(fs, &self.spot(p), emit)
    }

    /// [`FreeMesh::visible_from_point`] from a point already located.
    pub fn visible_from_spot(&self, fs: &FreeSpace, spot: &Spot, emit: impl FnMut(u32, bool)) -> bool {
        self.expand_from_spot(fs, spot, false, emit).is_some()
    }

    /// As [`FreeMesh::visible_from_point`], and every face the expansion walks, sorted, each
    /// once: every point of the closed free space inside the frame seen from `p` lies in the
    /// closure of one of them (see [`FreeMesh::faces_at`]; a point outside the frame has no
    /// face and is not culled), so points prepared with their faces (road nodes, say) are
    /// culled at the cost of the expansion, not of the map. `None` when `p` is outside.
    ///
    /// ```
    /// use geo::{coord, polygon};
    /// use viaplan_geom::FreeSpace;
    /// use viaplan_mesh::FreeMesh;
    /// let wall = polygon![(x: 2., y: -10.), (x: 3., y: -10.), (x: 3., y: 10.), (x: 2., y: 10.)];
    /// let bound = polygon![(x: -10., y: -10.), (x: 10., y: -10.), (x: 10., y: 10.), (x: -10., y: 10.)];
    /// let fs = FreeSpace::new(&[wall], Some(std::slice::from_ref(&bound)));
    /// let mesh = FreeMesh::new(&fs).unwrap();
    /// let walked = mesh.faces_seen_from_point(&fs, coord! { x: 0., y: 0. }, |_, _| {}).unwrap();
    /// let holds = |p| mesh.faces_at(p).iter().any(|f| walked.binary_search(f).is_ok());
    /// assert!(holds(coord! { x: -9., y: 9. })); // in the same room
    /// assert!(!holds(coord! { x: 6., y: 0. })); // behind the wall
    /// ```
    pub fn faces_seen_from_point(
        &self,
        fs: &FreeSpace,
        p: Coord<f64>,
        emit: impl FnMut(u32, bool),
    ) -> Option<Vec<u32>> {
        let mut faces = self.expand_from_spot(fs, &self.spot(p), true, emit)?.unwrap_or_default();
        faces.sort_unstable();
        faces.dedup();
        Some(faces)
    }

    /// The corners of the faces whose closure holds the located point (each once, sorted):
    /// free-space vertices below [`FreeSpace::vertices`]' length, frame corners above.
    ///
    /// ```
    /// use geo::{coord, polygon};
    /// use viaplan_geom::FreeSpace;
    /// use viaplan_mesh::FreeMesh;
    /// let sq = polygon![(x: 0., y: 0.), (x: 2., y: 0.), (x: 2., y: 2.), (x: 0., y: 2.)];
    /// let fs = FreeSpace::new(&[sq], None);
    /// let mesh = FreeMesh::new(&fs).unwrap();
    /// // Inside the square, off both diagonals: one face, three of the square's corners.
    /// let corners = mesh.corners_around(&mesh.spot(coord! { x: 0.5, y: 0.2 }));
    /// assert_eq!(corners.len(), 3);
    /// assert!(corners.iter().all(|&v| (v as usize) < fs.vertices().len()));
    /// ```
    pub fn corners_around(&self, spot: &Spot) -> Vec<u32> {
        let faces = self.faces_holding(spot.at.as_ref());
        let mut corners: Vec<u32> = faces.iter().flat_map(|&f| self.faces[f as usize].tri).collect();
        corners.sort_unstable();
        corners.dedup();
        corners
    }

    /// The faces whose closure holds `p`: one inside a face, two on an edge, the fan around a
    /// vertex; none outside the frame.
    pub fn faces_at(&self, p: Coord<f64>) -> Vec<u32> {
        self.faces_holding(self.locate(p).as_ref())
    }

    /// The faces whose closure holds a point located `at`.
    fn faces_holding(&self, at: Option<&Located>) -> Vec<u32> {
        match at {
            Some(Located::Face(f)) => vec![*f],
            Some(Located::Edge(faces)) => faces.to_vec(),
            Some(Located::Vertex(v)) => self.fan(*v).to_vec(),
            None => Vec::new(),
        }
    }

    /// The expansion from the point `p` (with the faces walked when `faces`); `None` outside
    /// the frame.
    fn expand_from_spot(
        &self,
        fs: &FreeSpace,
        spot: &Spot,
        faces: bool,
        emit: impl FnMut(u32, bool),
    ) -> Option<Option<Vec<u32>>> {
        let (p, at) = (spot.p, spot.at.as_ref()?);
        let mut e = Expansion::new(self, fs, p, emit);
        e.faces = faces.then(Vec::new);
        e.start(at);
        e.run();
        Some(e.faces)
    }
}

/// The view from a point walked towards a goal a little at a time, least bound first: the
/// windows and rays left to walk wait in a queue keyed by a lower bound of the distance from
/// the viewpoint to any vertex they may still report plus its distance to the goal. A search
/// from the viewpoint takes the vertices it needs first and leaves the far side of a wide
/// view unwalked (Monaco's open ground: a start sees up to a thousand corners, and its view
/// was most of a query). Advanced to the end, it reports what
/// [`FreeMesh::visible_from_spot`] reports.
///
/// ```
/// use geo::{coord, polygon};
/// use viaplan_geom::FreeSpace;
/// use viaplan_mesh::FreeMesh;
/// let sq = polygon![(x: 0., y: 0.), (x: 2., y: 0.), (x: 2., y: 2.), (x: 0., y: 2.)];
/// let fs = FreeSpace::new(&[sq], None);
/// let mesh = FreeMesh::new(&fs).unwrap();
/// let (p, goal) = (coord! { x: -1., y: 3. }, coord! { x: 3., y: -1. });
/// let mut view = mesh.view_towards(&fs, &mesh.spot(p), goal).unwrap();
/// let mut seen = vec![];
/// while let Some(bound) = view.bound() {
///     view.advance(bound, |v, _| seen.push(v));
/// }
/// view.advance(f64::INFINITY, |v, _| seen.push(v));
/// let mut all = vec![];
/// mesh.visible_from_point(&fs, p, |v, _| all.push(v));
/// seen.sort();
/// seen.dedup();
/// all.sort();
/// all.dedup();
/// assert_eq!(seen, all);
/// ```
pub struct ViewFrontier<'m> {
    e: Expansion<'m, Buffer>,
}

impl std::fmt::Debug for ViewFrontier<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ViewFrontier").field("p", &self.e.p).field("queued", &self.e.queue.len()).finish()
    }
}

impl FreeMesh {
    /// The view from the located point `spot` towards `goal`, not walked yet (the faces around
    /// the point are: their corners come out with the first [`ViewFrontier::advance`]). `None`
    /// when the point is outside the frame.
    pub fn view_towards<'m>(&'m self, fs: &'m FreeSpace, spot: &Spot, goal: Coord<f64>) -> Option<ViewFrontier<'m>> {
        let (p, at) = (spot.p, spot.at.as_ref()?);
        let mut e = Expansion::new(self, fs, p, Buffer::default());
        e.goal = Some(goal);
        e.queue.reserve(64);
        e.start(at);
        Some(ViewFrontier { e })
    }
}

impl ViewFrontier<'_> {
    /// The least bound of what is left to walk, `None` once the view is complete: every
    /// vertex `v` not handed out yet has `|p - v| + |v - goal|` at least this.
    pub fn bound(&self) -> Option<f64> {
        self.e.queue.peek().map(|k| k.key)
    }

    /// Walks on through everything whose bound is at most `limit`, then hands out every vertex
    /// reported since the last call, each with whether the segment to it is certainly clear
    /// (as [`FreeMesh::visible_from_spot`] does; a vertex may come out more than once).
    pub fn advance(&mut self, limit: f64, mut emit: impl FnMut(u32, bool)) {
        self.e.run_until(limit);
        for (v, certain) in self.e.emit.0.drain(..) {
            emit(v, certain);
        }
    }
}

/// How [`FreeMesh::visible_from_node`] walks a path node's view for a visibility graph.
///
/// A graph needs each node's *upward* view only: of a segment's two ends, exactly one sees the
/// other upward (above it, or level and to its right), so every edge is found once, from that
/// end, and about half of each view is left unwalked.
#[derive(Clone, Copy)]
pub struct NodeView<'a> {
    /// The node's blocked wedge `(last, first)` (as in `viaplan_graph::PathNode`): windows that
    /// only hold directions no tangent could take are not walked.
    pub tangent: (Coord<f64>, Coord<f64>),
    /// Vertices a ray is not walked on beyond. For a graph whose nodes are the relay vertices,
    /// an edge from `v` through node `o` straight on to `w` has the same length as `v`-`o`-`w`,
    /// and `o` sees `w` (the line passes `o` straight, within one free sector, and is tangent
    /// there), so shortest paths are unchanged while grid maps, full of collinear corners, lose
    /// many of their edges and of the walks along rows and columns.
    pub relay: &'a dyn Fn(u32) -> bool,
    /// Vertices farther than this may be left out (the walk does not cross an edge that lies
    /// wholly beyond it); all those within it come out (`f64::INFINITY`: no bound).
    pub reach: f64,
    /// Report only the vertices upward from the node, and walk only what may hold them.
    pub upward: bool,
}

impl std::fmt::Debug for NodeView<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeView")
            .field("tangent", &self.tangent)
            .field("reach", &self.reach)
            .field("upward", &self.upward)
            .finish_non_exhaustive()
    }
}
