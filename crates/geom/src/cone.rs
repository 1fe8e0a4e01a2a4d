//! The free directions around one point: the local picture every exact test is built on.

use crate::predicates::orient;
use geo::Coord;
use std::cmp::Ordering;

/// The directions in which one can leave a point `apex` without entering an obstacle's interior
/// or leaving the work space, computed exactly from the edges that pass through `apex`.
///
/// The rays (edge directions at `apex`) cut the circle of directions into open sectors, each
/// blocked or free. Every ray borders a blocked sector, so the free directions are a set of
/// closed sectors; a ray between two blocked sectors (two obstacles sharing an edge, an obstacle
/// lying along the boundary) is a zero-width gap and is not free. A path may pass through
/// `apex` only within one free sector: crossing from one to another would squeeze through a
/// point where obstacles touch.
#[derive(Debug, Clone, PartialEq)]
pub struct Cone {
    apex: Coord<f64>,
    kind: ConeKind,
}

#[derive(Debug, Clone, PartialEq)]
enum ConeKind {
    /// No edge passes through the apex and it is in free space: every direction is free.
    Open,
    /// The apex lies strictly inside an obstacle or outside the work space.
    Blocked,
    /// Rays sorted counter-clockwise (by the far points that define them); `free[i]` is the open
    /// sector from ray `i` to ray `i + 1`.
    Sectors { rays: Vec<Coord<f64>>, free: Vec<bool> },
    /// [`ConeKind::Sectors`] of one or two rays (a plain corner, a point on an edge) kept inline:
    /// a map's cones are nearly all of these, and loading a prepared map allocates none.
    Few { n: u8, rays: [Coord<f64>; 2], free: [bool; 2] },
}

impl ConeKind {
    /// Sectors of these rays and flags, inline when there are at most two rays.
    fn sectors(rays: &[Coord<f64>], free: &[bool]) -> Self {
        if rays.len() > 2 {
            return ConeKind::Sectors { rays: rays.to_vec(), free: free.to_vec() };
        }
        let (mut r, mut f) = ([Coord { x: 0.0, y: 0.0 }; 2], [false; 2]);
        r[..rays.len()].copy_from_slice(rays);
        f[..free.len()].copy_from_slice(free);
        ConeKind::Few { n: rays.len() as u8, rays: r, free: f }
    }

    /// The rays and sector flags, `None` for an open or a blocked cone.
    fn rays(&self) -> Option<(&[Coord<f64>], &[bool])> {
        match self {
            ConeKind::Open | ConeKind::Blocked => None,
            ConeKind::Sectors { rays, free } => Some((rays, free)),
            ConeKind::Few { n, rays, free } => Some((&rays[..*n as usize], &free[..*n as usize])),
        }
    }
}

/// A blocked open wedge at the apex, from the ray towards `from` counter-clockwise to the ray
/// towards `to`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Wedge {
    pub(crate) from: Coord<f64>,
    pub(crate) to: Coord<f64>,
}

/// Which half of the circle of directions `t - apex` falls in: `0` for angles in [0, pi),
/// `1` for [pi, 2 pi). Exact.
#[inline]
fn half(apex: Coord<f64>, t: Coord<f64>) -> u8 {
    if t.y > apex.y || (t.y == apex.y && t.x > apex.x) { 0 } else { 1 }
}

/// Exact counter-clockwise angular order of the directions `a - apex` and `b - apex`, starting
/// at angle 0; equal directions compare equal.
#[inline]
pub(crate) fn angle_cmp(apex: Coord<f64>, a: Coord<f64>, b: Coord<f64>) -> Ordering {
    let (ha, hb) = (half(apex, a), half(apex, b));
    if ha != hb {
        return ha.cmp(&hb);
    }
    match orient(apex, a, b) {
        1 => Ordering::Less,
        -1 => Ordering::Greater,
        _ => Ordering::Equal,
    }
}

impl Cone {
    /// The cone of a point known to lie in the interior of free space (every direction free),
    /// for callers that know it without the exact test (`FreeSpace::cone_at` finds it).
    pub fn open(apex: Coord<f64>) -> Self {
        Cone { apex, kind: ConeKind::Open }
    }

    /// The cone of a point strictly inside the edge from `a` to `b`, blocked on its left (the
    /// convention of [`crate::BlockedEdge`]), when no other edge passes through the point and
    /// it lies in no obstacle's interior: free exactly on the right half-plane. For callers that
    /// know this without the exact test (a triangulation's wall between a free and a blocked
    /// face); equal in every direction to `FreeSpace::cone_at` there.
    ///
    /// ```
    /// use geo::coord;
    /// use viaplan_geom::Cone;
    /// let c = Cone::on_edge(coord! { x: 1.0, y: 0.0 }, coord! { x: 0.0, y: 0.0 }, coord! { x: 2.0, y: 0.0 });
    /// assert!(c.free_sector(coord! { x: 1.0, y: -1.0 }).is_some());
    /// assert!(c.free_sector(coord! { x: 1.0, y: 1.0 }).is_none());
    /// ```
    pub fn on_edge(apex: Coord<f64>, a: Coord<f64>, b: Coord<f64>) -> Self {
        Cone::from_wedges(apex, &[Wedge { from: b, to: a }])
    }

    pub(crate) fn blocked(apex: Coord<f64>) -> Self {
        Cone { apex, kind: ConeKind::Blocked }
    }

    /// Builds the cone from the blocked wedges of every polygon whose boundary passes through
    /// `apex` (the apex itself is known not to be strictly inside any other polygon).
    pub(crate) fn from_wedges(apex: Coord<f64>, wedges: &[Wedge]) -> Self {
        match wedges {
            [] => return Cone::open(apex),
            // One wedge (a plain corner): its two rays in order, the sector between them from
            // `from` blocked, or one ray (a zero-angle spike) and all blocked, as below.
            [w] => {
                let kind = match angle_cmp(apex, w.from, w.to) {
                    Ordering::Equal => return Cone::blocked(apex),
                    Ordering::Less => ConeKind::Few { n: 2, rays: [w.from, w.to], free: [false, true] },
                    Ordering::Greater => ConeKind::Few { n: 2, rays: [w.to, w.from], free: [true, false] },
                };
                return Cone { apex, kind };
            }
            _ => {}
        }
        let mut rays: Vec<Coord<f64>> = wedges.iter().flat_map(|w| [w.from, w.to]).collect();
        rays.sort_by(|a, b| angle_cmp(apex, *a, *b));
        rays.dedup_by(|a, b| angle_cmp(apex, *a, *b) == Ordering::Equal);
        let n = rays.len();
        let idx = |t: Coord<f64>| rays.binary_search_by(|r| angle_cmp(apex, *r, t)).unwrap_or(0);
        let mut free = vec![true; n];
        for w in wedges {
            let (i, j) = (idx(w.from), idx(w.to));
            if i == j {
                // A wedge whose two rays coincide would be a zero-angle spike; treat as all blocked.
                free.iter_mut().for_each(|f| *f = false);
                continue;
            }
            let mut k = i;
            while k != j {
                free[k] = false;
                k = (k + 1) % n;
            }
        }
        if free.iter().all(|f| !f) {
            return Cone::blocked(apex);
        }
        Cone { apex, kind: ConeKind::sectors(&rays, &free) }
    }

    /// The point this cone describes.
    pub fn apex(&self) -> Coord<f64> {
        self.apex
    }

    /// Some free direction leaves the apex: the apex is a point of the free space through which
    /// a path can run (a point strictly inside an obstacle, on an edge shared by two obstacles,
    /// or in a closed zero-width gap is not).
    pub fn is_free(&self) -> bool {
        !matches!(self.kind, ConeKind::Blocked)
    }

    /// The index of the closed free sector that contains the direction from the apex towards
    /// `t` (`t != apex`), or `None` when that direction is blocked. An open cone has the one
    /// sector `usize::MAX`.
    pub fn free_sector(&self, t: Coord<f64>) -> Option<usize> {
        self.free_sector_by(|r| angle_cmp(self.apex, r, t))
    }

    /// The index of the closed free sector that contains the direction from the apex *away*
    /// from `t` (the way a straight line from `t` goes on past the apex), or `None` when it is
    /// blocked. Exact: no point beyond the apex is computed.
    pub fn free_sector_away(&self, t: Coord<f64>) -> Option<usize> {
        let apex = self.apex;
        // Half of the circle of `apex - t`, and the order of a ray against that direction.
        let h = if t.y < apex.y || (t.y == apex.y && t.x < apex.x) { 0 } else { 1 };
        self.free_sector_by(|r| {
            let hr = half(apex, r);
            if hr != h {
                return hr.cmp(&h);
            }
            match orient(apex, r, t) {
                1 => Ordering::Greater,
                -1 => Ordering::Less,
                _ => Ordering::Equal,
            }
        })
    }

    /// A straight line from `t` through the apex goes on past it within the free sector it came
    /// in by (what a path through the apex needs; the segment test checks this at every vertex
    /// a segment passes).
    pub fn passes_straight(&self, t: Coord<f64>) -> bool {
        if let ConeKind::Few { n: 2, rays, free } = &self.kind
            && free[0] != free[1]
        {
            // One blocked open sector, from ray `u` counter-clockwise to ray `w` (a plain
            // corner, or a point on an edge): the line passes when neither way along it lies
            // strictly inside that sector.
            let (u, w) = if free[0] { (rays[1], rays[0]) } else { (rays[0], rays[1]) };
            let apex = self.apex;
            let (a, b) = (orient(apex, u, t), orient(apex, t, w));
            return match orient(apex, u, w) {
                // Less than a half-turn: inside towards `t` when `a` and `b` are both positive,
                // away from it when both are negative.
                1 => a * b <= 0,
                // A half-turn (an edge's side): only along the edge's line.
                0 => a == 0,
                // More than a half-turn: the free sector is narrower than a line needs.
                _ => false,
            };
        }
        match (self.free_sector(t), self.free_sector_away(t)) {
            (Some(a), Some(b)) => a == b,
            _ => false,
        }
    }

    /// The free sector holding the direction whose order against each ray `cmp` gives.
    fn free_sector_by(&self, cmp: impl Fn(Coord<f64>) -> Ordering) -> Option<usize> {
        match (&self.kind, self.kind.rays()) {
            (ConeKind::Open, _) => Some(usize::MAX),
            (_, None) => None,
            (_, Some((rays, free))) => {
                let n = rays.len();
                // Index of the first ray strictly after t, counter-clockwise.
                let pos = rays.partition_point(|r| cmp(*r) != Ordering::Greater);
                let on_ray = pos > 0 && cmp(rays[pos - 1]) == Ordering::Equal;
                // The sector containing t (or starting at the ray t lies on).
                let s = (pos + n - 1) % n;
                if on_ray {
                    let before = (s + n - 1) % n;
                    if free[s] {
                        Some(s)
                    } else if free[before] {
                        Some(before)
                    } else {
                        None
                    }
                } else if free[s] {
                    Some(s)
                } else {
                    None
                }
            }
        }
    }

    /// How many separate free sectors leave the apex: 0 when it is blocked, 1 for an open cone
    /// or a plain corner, more at a point where obstacles touch (a path may end there coming
    /// from any of them, but never pass from one to another).
    pub fn free_sector_count(&self) -> usize {
        match (&self.kind, self.kind.rays()) {
            (ConeKind::Open, _) => 1,
            (_, None) => 0,
            (_, Some((_, free))) => free.iter().filter(|&&f| f).count(),
        }
    }

    /// A straight path from `p` through the apex to `q` (the apex strictly between them on the
    /// segment) stays in the free space near the apex.
    pub fn passes(&self, p: Coord<f64>, q: Coord<f64>) -> bool {
        match (self.free_sector(p), self.free_sector(q)) {
            (Some(a), Some(b)) => a == b,
            _ => false,
        }
    }

    /// The free sector wider than a half-turn, if there is one, as the far points of its two
    /// bounding rays `(first, last)` in counter-clockwise order. Such a sector is where a taut
    /// path can bend around the apex: a convex obstacle corner or a concave boundary corner.
    /// There is at most one. An open cone has none.
    pub fn reflex_sector(&self) -> Option<(usize, Coord<f64>, Coord<f64>)> {
        let (rays, free) = self.kind.rays()?;
        let n = rays.len();
        (0..n).find_map(|i| {
            let (a, b) = (rays[i], rays[(i + 1) % n]);
            let reflex = if n == 1 { true } else { orient(self.apex, a, b) < 0 };
            (free[i] && reflex).then_some((i, a, b))
        })
    }
}

impl viaplan_store::Flat for Wedge {
    const SIZE: usize = 32;
    fn put(&self, out: &mut Vec<u8>) {
        self.from.put(out);
        self.to.put(out);
    }
    fn get(b: &[u8]) -> Self {
        Wedge { from: Coord::get(&b[..16]), to: Coord::get(&b[16..]) }
    }
}

/// Many cones in flat arrays, as prepared files store them: per cone its apex, its kind
/// (0 open, 1 blocked, 2 sectors) and its number of rays, then every ray and sector flag.
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct StoredCones {
    #[serde(with = "viaplan_store::flat")]
    apex: Vec<Coord<f64>>,
    #[serde(with = "viaplan_store::flat")]
    kind: Vec<u8>,
    #[serde(with = "viaplan_store::flat")]
    rays_len: Vec<u32>,
    #[serde(with = "viaplan_store::flat")]
    rays: Vec<Coord<f64>>,
    #[serde(with = "viaplan_store::flat")]
    free: Vec<bool>,
}

impl StoredCones {
    pub(crate) fn new(cones: &[Cone]) -> Self {
        let mut s = StoredCones {
            apex: Vec::new(),
            kind: Vec::new(),
            rays_len: Vec::new(),
            rays: Vec::new(),
            free: Vec::new(),
        };
        for c in cones {
            s.apex.push(c.apex);
            let (k, n) = match (&c.kind, c.kind.rays()) {
                (ConeKind::Open, _) => (0, 0),
                (_, None) => (1, 0),
                (_, Some((rays, free))) => {
                    s.rays.extend_from_slice(rays);
                    s.free.extend_from_slice(free);
                    (2, rays.len() as u32)
                }
            };
            s.kind.push(k);
            s.rays_len.push(n);
        }
        s
    }

    /// The cones, or what does not add up.
    pub(crate) fn cones(self) -> Result<Vec<Cone>, String> {
        let n = self.apex.len();
        let total: u64 = self.rays_len.iter().map(|&l| u64::from(l)).sum();
        if self.kind.len() != n
            || self.rays_len.len() != n
            || total != self.rays.len() as u64
            || self.free.len() != self.rays.len()
        {
            return Err(format!("{n} cones do not match their {} rays", self.rays.len()));
        }
        let mut at = 0usize;
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let kind = match self.kind[i] {
                0 => ConeKind::Open,
                1 => ConeKind::Blocked,
                2 => {
                    let m = self.rays_len[i] as usize;
                    let k = ConeKind::sectors(&self.rays[at..at + m], &self.free[at..at + m]);
                    at += m;
                    k
                }
                other => return Err(format!("cone {i} has kind {other}")),
            };
            out.push(Cone { apex: self.apex[i], kind });
        }
        Ok(out)
    }
}

/// `#[serde(with = "viaplan_geom::stored_cones")]` on a `Vec<Cone>`: the cones in flat
/// arrays, as prepared files store them.
pub mod stored_cones {
    use super::{Cone, StoredCones};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Writes the cones.
    ///
    /// # Errors
    /// The serializer's.
    pub fn serialize<S: Serializer>(cones: &[Cone], s: S) -> Result<S::Ok, S::Error> {
        StoredCones::new(cones).serialize(s)
    }

    /// Reads what [`serialize`] wrote.
    ///
    /// # Errors
    /// Arrays that do not add up, or the deserializer's.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Cone>, D::Error> {
        StoredCones::deserialize(d)?.cones().map_err(serde::de::Error::custom)
    }
}
