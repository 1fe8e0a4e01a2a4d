use crate::GraphError;
use crate::{NodeTree, PathNode, visible_candidates};
use geo::Coord;
use petgraph::graph::{NodeIndex, UnGraph};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicUsize, Ordering};
use viaplan_geom::{FreeSpace, PARALLEL_MIN_VERTICES, dist};
use viaplan_mesh::{FreeMesh, NodeView};

/// Whether two path nodes see each other along a common tangent (the reduced visibility graph
/// keeps only such bitangent edges; they are all a shortest path ever uses).
#[inline]
pub fn bitangent_visible(fs: &FreeSpace, a: &PathNode, b: &PathNode) -> bool {
    a.tangent(b.pos) && b.tangent(a.pos) && fs.segment_clear(a.pos, b.pos)
}

/// The precomputed reduced visibility graph of a static map: for every pair of path nodes that
/// see each other along a common tangent, an edge weighted by its length. Stored as compressed
/// adjacency (CSR); neighbour lists are sorted, so the graph is the same on every run whatever
/// the number of threads.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct VisibilityGraph {
    #[serde(with = "viaplan_store::flat")]
    offsets: Vec<u32>,
    #[serde(with = "viaplan_store::flat")]
    targets: Vec<u32>,
    #[serde(with = "viaplan_store::flat")]
    lengths: Vec<f64>,
}

/// A [`VisibilityGraph`] without its edge lengths ([`VisibilityGraph::to_stored`]).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct StoredGraph {
    #[serde(with = "viaplan_store::flat")]
    offsets: Vec<u32>,
    #[serde(with = "viaplan_store::flat")]
    targets: Vec<u32>,
}

/// Graphs with fewer edge ends than this are assembled, and get their lengths when loaded, on
/// one thread.
const PARALLEL_LENGTHS: usize = 1 << 16;

impl VisibilityGraph {
    /// Builds the graph in parallel (rayon): each node sweeps the nodes around it nearest first
    /// ([`visible_candidates`]: angular shadows of nearer edges cull hidden nodes), and tests the
    /// survivors that pass the tangent filter at both ends with the exact segment test.
    ///
    /// # Complexity
    /// Per node, proportional to the nodes and edges up to the distance at which its view is
    /// closed (times log n), instead of all N nodes; O(N^2 log N) in the worst case.
    pub fn build(fs: &FreeSpace, nodes: &[PathNode], index: &NodeTree) -> Self {
        let pos: Vec<Coord<f64>> = nodes.iter().map(|n| n.pos).collect();
        let lists: Vec<Vec<u32>> = (0..nodes.len())
            .into_par_iter()
            .map(|i| {
                let a = &nodes[i];
                let mut out = Vec::new();
                visible_candidates(fs, &pos, index, a.pos, &[(a.last, a.first)], Some(i as u32), |j| {
                    if j as usize > i && bitangent_visible(fs, a, &nodes[j as usize]) {
                        out.push(j);
                    }
                });
                out.sort_unstable();
                out
            })
            .collect();
        Self::from_pairs(nodes, &lists)
    }

    /// Builds the graph in parallel (rayon) by triangular expansion over `mesh` (the
    /// triangulation of `fs`): each node walks the faces it sees, only in directions a tangent
    /// could take, and the nodes found that pass the tangent filter at both ends are kept;
    /// those the walk could not prove clear (seen exactly through a vertex, or across faces of
    /// overlapping obstacles) get the exact segment test. Same graph as [`VisibilityGraph::build`].
    ///
    /// # Complexity
    /// Per node, proportional to the faces in its view (within its tangent wedges), not to the
    /// map's size.
    pub fn build_on_mesh(fs: &FreeSpace, nodes: &[PathNode], mesh: &FreeMesh) -> Self {
        match Self::build_on_mesh_limited(fs, nodes, mesh, &BuildLimits::default()) {
            Ok(graph) => graph,
            Err(_) => unreachable!("no memory budget was set"),
        }
    }

    /// [`VisibilityGraph::build_on_mesh`] within `limits`: each edge is found once, from the
    /// end that sees the other upward ([`viaplan_mesh::NodeView`]), so every node walks about
    /// half its view.
    ///
    /// # Errors
    /// [`GraphError::TooBig`] as soon as the edges found so far, projected over all nodes, need
    /// more than `limits.max_bytes`.
    pub fn build_on_mesh_limited(
        fs: &FreeSpace,
        nodes: &[PathNode],
        mesh: &FreeMesh,
        limits: &BuildLimits<'_>,
    ) -> Result<Self, GraphError> {
        let node_of = node_of_vertex(fs, nodes);
        let (done, entries, over) = (AtomicUsize::new(0), AtomicUsize::new(0), AtomicBool::new(false));
        let n = nodes.len();
        let reach = limits.max_length.unwrap_or(f64::INFINITY);
        // Nodes taken in order, which `path_nodes` makes an order along a Hilbert curve: views
        // walked one after the other overlap and share faces in the cache (maps list their
        // obstacles in any order; v50000's visibility 20% faster than in vertex order).
        let view_of = |found: &mut Vec<(u32, bool)>, i: usize| {
            if over.load(Ordering::Relaxed) {
                return Vec::new();
            }
            let a = &nodes[i];
            found.clear();
            // Rays through another node end there: it sees on along them itself.
            let relay = |w: u32| w != a.vertex && node_of[w as usize] != u32::MAX;
            let view = NodeView { tangent: (a.last, a.first), relay: &relay, reach, upward: true };
            // Nodes along a common tangent only, kept out of the list to sort otherwise (the
            // walk reports every vertex it sees upward, some more than once: on Monaco's
            // buildings 6.0 million reports for 2.5 million edges).
            mesh.visible_from_node(fs, a.vertex, &view, |w, certain| {
                let j = node_of[w as usize];
                if j != u32::MAX && j as usize != i {
                    let b = &nodes[j as usize];
                    if a.tangent(b.pos) && b.tangent(a.pos) && dist(a.pos, b.pos) <= reach {
                        found.push((j, !certain));
                    }
                }
            });
            // Each node once; certain if any walk found it clear.
            found.sort_unstable();
            found.dedup_by_key(|c| c.0);
            let list: Vec<u32> = found
                .iter()
                .filter(|&&(j, test)| !test || fs.segment_clear(a.pos, nodes[j as usize].pos))
                .map(|c| c.0)
                .collect();
            let (k, e) = (done.fetch_add(1, Ordering::Relaxed) + 1, entries.fetch_add(list.len(), Ordering::Relaxed));
            if let Some(max) = limits.max_bytes
                && k >= 64.min(n)
                && projected_bytes(e + list.len(), k, n) > max
            {
                over.store(true, Ordering::Relaxed);
            }
            if let Some(progress) = limits.progress
                && (k % 1024 == 0 || k == n)
            {
                progress(k, n);
            }
            list
        };
        // The graph of a small free space is built on this thread (`PARALLEL_MIN_VERTICES`).
        let upper: Vec<Vec<u32>> = if fs.vertices().len() < PARALLEL_MIN_VERTICES {
            let mut found = Vec::new();
            (0..n).map(|i| view_of(&mut found, i)).collect()
        } else {
            (0..n).into_par_iter().map_init(Vec::new, view_of).collect()
        };
        if over.load(Ordering::Relaxed) {
            let k = done.load(Ordering::Relaxed).max(1);
            return Err(GraphError::TooBig {
                needed_bytes: projected_bytes(entries.load(Ordering::Relaxed), k, n),
                max_bytes: limits.max_bytes.unwrap_or(0),
                nodes: n,
            });
        }
        Ok(Self::from_pairs(nodes, &upper))
    }

    /// Builds the graph by testing every pair of nodes (no culling): the oracle the culled
    /// [`VisibilityGraph::build`] is checked against.
    pub fn build_brute_force(fs: &FreeSpace, nodes: &[PathNode]) -> Self {
        let lists: Vec<Vec<u32>> = (0..nodes.len())
            .into_par_iter()
            .map(|i| {
                let a = &nodes[i];
                (i + 1..nodes.len()).filter(|&j| bitangent_visible(fs, a, &nodes[j])).map(|j| j as u32).collect()
            })
            .collect();
        Self::from_pairs(nodes, &lists)
    }

    /// The graph of `upper`, each pair once (`upper[i]` the nodes `i` found, sorted), stored
    /// both ways; a big graph assembled in parallel ([`assemble_parallel`]).
    fn from_pairs(nodes: &[PathNode], upper: &[Vec<u32>]) -> Self {
        let pos: Vec<Coord<f64>> = nodes.iter().map(|a| a.pos).collect();
        if 2 * upper.iter().map(Vec::len).sum::<usize>() < PARALLEL_LENGTHS {
            assemble(&pos, upper)
        } else {
            assemble_parallel(&pos, upper)
        }
    }

    /// The graph as prepared files keep it: its adjacency without the edge lengths, which
    /// [`VisibilityGraph::from_stored`] computes again from the nodes' positions (the same
    /// arithmetic, so the same bits; a fifth to a third of a prepared obstacle map is lengths).
    pub fn to_stored(&self) -> StoredGraph {
        StoredGraph { offsets: self.offsets.clone(), targets: self.targets.clone() }
    }

    /// The graph of [`VisibilityGraph::to_stored`] over nodes at `pos`, its lengths computed
    /// again (in parallel).
    ///
    /// ```
    /// use geo::{coord, polygon};
    /// use viaplan_geom::FreeSpace;
    /// use viaplan_graph::{NodeTree, VisibilityGraph, path_nodes};
    /// let sq = polygon![(x: 0., y: 0.), (x: 1., y: 0.), (x: 1., y: 1.), (x: 0., y: 1.)];
    /// let fs = FreeSpace::new(&[sq], None);
    /// let nodes = path_nodes(&fs);
    /// let g = VisibilityGraph::build(&fs, &nodes, &NodeTree::new(&nodes));
    /// let pos: Vec<_> = nodes.iter().map(|n| n.pos).collect();
    /// let again = VisibilityGraph::from_stored(g.to_stored(), &pos).unwrap();
    /// assert!((0..pos.len()).all(|i| g.neighbours(i).eq(again.neighbours(i))));
    /// assert!(VisibilityGraph::from_stored(g.to_stored(), &pos[..2]).is_err());
    /// ```
    ///
    /// # Errors
    /// [`GraphError::Damaged`] when the adjacency does not fit `pos.len()` nodes.
    pub fn from_stored(stored: StoredGraph, pos: &[Coord<f64>]) -> Result<Self, GraphError> {
        let StoredGraph { offsets, targets } = stored;
        let n = pos.len();
        let damaged = |reason: String| Err(GraphError::Damaged { reason });
        if offsets.len() != n + 1 || offsets[0] != 0 || offsets[n] as usize != targets.len() {
            return damaged(format!("{} offsets and {} edge ends for {n} nodes", offsets.len(), targets.len()));
        }
        if let Some(i) = offsets.windows(2).position(|w| w[0] > w[1]) {
            return damaged(format!("node {i}'s edges end before they start"));
        }
        if let Some(t) = targets.iter().find(|&&t| t as usize >= n) {
            return damaged(format!("an edge to node {t} of {n}"));
        }
        let lengths = lengths_of(&offsets, &targets, pos);
        Ok(VisibilityGraph { offsets, targets, lengths })
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Number of undirected edges.
    pub fn edge_count(&self) -> usize {
        self.targets.len() / 2
    }

    /// Number of neighbours of node `i`.
    pub fn degree(&self, i: usize) -> usize {
        (self.offsets[i + 1] - self.offsets[i]) as usize
    }

    /// Neighbours of node `i` and the edge lengths, by increasing neighbour index.
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = (u32, f64)> + '_ {
        let r = self.offsets[i] as usize..self.offsets[i + 1] as usize;
        self.targets[r.clone()].iter().copied().zip(self.lengths[r].iter().copied())
    }

    /// The graph as a petgraph [`UnGraph`] with node positions as weights, for users who want
    /// petgraph's own algorithms.
    pub fn to_petgraph(&self, nodes: &[PathNode]) -> UnGraph<Coord<f64>, f64> {
        let mut g = UnGraph::with_capacity(nodes.len(), self.edge_count());
        for n in nodes {
            g.add_node(n.pos);
        }
        for i in 0..self.node_count() {
            for (j, w) in self.neighbours(i) {
                if (j as usize) > i {
                    g.add_edge(NodeIndex::new(i), NodeIndex::new(j as usize), w);
                }
            }
        }
        g
    }
}

/// Limits and reports for a long graph build.
#[derive(Default)]
pub struct BuildLimits<'a> {
    /// Give up (with [`GraphError::TooBig`]) when the graph would need more bytes than this.
    pub max_bytes: Option<usize>,
    /// Called now and then with the nodes done and the nodes in all, from any thread.
    pub progress: Option<&'a (dyn Fn(usize, usize) + Sync)>,
    /// Keep only the edges at most this long ([`dist`] of their ends), and walk each node's
    /// view only that far: the graph of a planner whose legs are bounded (`None`: every edge).
    pub max_length: Option<f64>,
}

impl std::fmt::Debug for BuildLimits<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BuildLimits")
            .field("max_bytes", &self.max_bytes)
            .field("max_length", &self.max_length)
            .finish_non_exhaustive()
    }
}

/// [`VisibilityGraph::from_pairs`] on this thread: `upper[i]` the nodes node `i` (at `pos[i]`)
/// found, each pair once.
fn assemble(pos: &[Coord<f64>], upper: &[Vec<u32>]) -> VisibilityGraph {
    let (n, ends) = (pos.len(), 2 * upper.iter().map(Vec::len).sum::<usize>());
    let mut deg = vec![0u32; n];
    for (i, l) in upper.iter().enumerate() {
        deg[i] += l.len() as u32;
        for &j in l {
            deg[j as usize] += 1;
        }
    }
    let offsets = prefix_sums(deg.into_iter());
    let mut fill = offsets.clone();
    let mut targets = vec![0u32; ends];
    for (i, l) in upper.iter().enumerate() {
        for &j in l {
            targets[fill[i] as usize] = j;
            fill[i] += 1;
            targets[fill[j as usize] as usize] = i as u32;
            fill[j as usize] += 1;
        }
    }
    for i in 0..n {
        targets[offsets[i] as usize..offsets[i + 1] as usize].sort_unstable();
    }
    let lengths = lengths_of(&offsets, &targets, pos);
    VisibilityGraph { offsets, targets, lengths }
}

/// [`assemble`] in parallel: the ends counted and placed with atomic counters (in any order),
/// then every list sorted and measured by blocks of nodes, so the graph is the same as
/// [`assemble`]'s on every run. Monaco's buildings (2.5 million edges): 65-86 ms against 103-130
/// ms on one thread.
fn assemble_parallel(pos: &[Coord<f64>], upper: &[Vec<u32>]) -> VisibilityGraph {
    let (n, ends) = (pos.len(), 2 * upper.iter().map(Vec::len).sum::<usize>());
    let deg: Vec<AtomicU32> = upper.iter().map(|l| AtomicU32::new(l.len() as u32)).collect();
    upper.par_iter().with_min_len(1024).for_each(|l| {
        for &j in l {
            deg[j as usize].fetch_add(1, Ordering::Relaxed);
        }
    });
    let offsets = prefix_sums(deg.into_iter().map(AtomicU32::into_inner));
    // Each list: the node's own finds, then the ends of those that found it.
    let fill: Vec<AtomicU32> = (0..n).map(|i| AtomicU32::new(offsets[i] + upper[i].len() as u32)).collect();
    let slots: Vec<AtomicU32> = (0..ends).map(|_| AtomicU32::new(0)).collect();
    upper.par_iter().enumerate().with_min_len(1024).for_each(|(i, l)| {
        let own = offsets[i] as usize;
        for (k, &j) in l.iter().enumerate() {
            slots[own + k].store(j, Ordering::Relaxed);
            let at = fill[j as usize].fetch_add(1, Ordering::Relaxed);
            slots[at as usize].store(i as u32, Ordering::Relaxed);
        }
    });
    let mut targets: Vec<u32> = slots.into_iter().map(AtomicU32::into_inner).collect();
    let mut lengths = vec![0.0; ends];
    node_blocks(&offsets, &mut targets).into_par_iter().zip(node_blocks(&offsets, &mut lengths)).for_each(
        |((nodes, targets), (_, lengths))| {
            let base = offsets[nodes.start];
            for i in nodes {
                let r = (offsets[i] - base) as usize..(offsets[i + 1] - base) as usize;
                targets[r.clone()].sort_unstable();
                for (t, l) in targets[r.clone()].iter().zip(&mut lengths[r]) {
                    *l = dist(pos[i], pos[*t as usize]);
                }
            }
        },
    );
    VisibilityGraph { offsets, targets, lengths }
}

/// The offsets of consecutive lists of the given lengths: 0, then each running total (the last
/// is their sum).
fn prefix_sums(lengths: impl Iterator<Item = u32>) -> Vec<u32> {
    let mut offsets = vec![0u32];
    offsets.extend(lengths.scan(0u32, |total, d| {
        *total += d;
        Some(*total)
    }));
    offsets
}

/// The length of every edge end of the adjacency `(offsets, targets)` over nodes at `pos`, the
/// same arithmetic for a built and a loaded graph; a big graph's by blocks of nodes in parallel,
/// written in place. A small graph is measured on this thread: handing the work to the pool cost
/// more than the lengths (arena's load: a third of it).
fn lengths_of(offsets: &[u32], targets: &[u32], pos: &[Coord<f64>]) -> Vec<f64> {
    let of = |i: usize| {
        let r = offsets[i] as usize..offsets[i + 1] as usize;
        targets[r].iter().map(move |&t| dist(pos[i], pos[t as usize]))
    };
    if targets.len() < PARALLEL_LENGTHS {
        let mut lengths = Vec::with_capacity(targets.len());
        lengths.extend((0..offsets.len() - 1).flat_map(of));
        return lengths;
    }
    let mut lengths = vec![0.0; targets.len()];
    node_blocks(offsets, &mut lengths).into_par_iter().for_each(|(nodes, part)| {
        for (l, x) in part.iter_mut().zip(nodes.flat_map(of)) {
            *l = x;
        }
    });
    lengths
}

/// `data`, laid out as lists by `offsets`, cut into the lists of consecutive blocks of nodes:
/// each block's nodes and its part of `data`, for filling in parallel without a collect.
fn node_blocks<'a, T>(offsets: &[u32], mut data: &'a mut [T]) -> Vec<(std::ops::Range<usize>, &'a mut [T])> {
    const BLOCK: usize = 1024;
    let n = offsets.len() - 1;
    let mut blocks = Vec::with_capacity(n.div_ceil(BLOCK));
    for start in (0..n).step_by(BLOCK) {
        let end = (start + BLOCK).min(n);
        let (part, rest) = std::mem::take(&mut data).split_at_mut((offsets[end] - offsets[start]) as usize);
        blocks.push((start..end, part));
        data = rest;
    }
    blocks
}

/// Bytes the graph will hold when `entries` edges were found from `done` of `n` nodes: each
/// edge is kept in its finder's list (4 bytes) and as two directed edges of the graph (target
/// and length, 12 bytes each), plus per node the list and offset headers.
fn projected_bytes(entries: usize, done: usize, n: usize) -> usize {
    let per_node = (entries as f64 / done.max(1) as f64) * 28.0 + 40.0;
    (per_node * n as f64) as usize
}

/// For every free-space vertex, the index of its path node (`u32::MAX` for vertices that are
/// not path nodes).
pub fn node_of_vertex(fs: &FreeSpace, nodes: &[PathNode]) -> Vec<u32> {
    let mut node_of = vec![u32::MAX; fs.vertices().len()];
    for (i, n) in nodes.iter().enumerate() {
        node_of[n.vertex as usize] = i as u32;
    }
    node_of
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The parallel assembly is the one-thread assembly, list for list and bit for bit.
        #[test]
        fn the_parallel_assembly_is_the_serial_one(
            // Up to three blocks of nodes, and more than one piece of work for the pool.
            pts in prop::collection::vec((-1e3f64..1e3, -1e3f64..1e3), 2..2600),
            pairs in prop::collection::vec((any::<prop::sample::Index>(), any::<prop::sample::Index>()), 0..20_000),
        ) {
            let pos: Vec<Coord<f64>> = pts.iter().map(|&(x, y)| Coord { x, y }).collect();
            let n = pos.len();
            let mut upper = vec![Vec::new(); n];
            for (a, b) in &pairs {
                let (i, j) = (a.index(n), b.index(n));
                if i != j {
                    // Either end may be the finder.
                    let finder = if (i + j) % 2 == 0 { i.min(j) } else { i.max(j) };
                    upper[finder].push((i + j - finder) as u32);
                }
            }
            // Each pair once, each list sorted (as the builds hand them over).
            let mut seen = std::collections::HashSet::new();
            for (i, l) in upper.iter_mut().enumerate() {
                l.sort_unstable();
                l.dedup();
                l.retain(|&j| seen.insert((i.min(j as usize), i.max(j as usize))));
            }
            let (one, par) = (assemble(&pos, &upper), assemble_parallel(&pos, &upper));
            prop_assert_eq!(&one.offsets, &par.offsets);
            prop_assert_eq!(&one.targets, &par.targets);
            prop_assert!(one.lengths.iter().zip(&par.lengths).all(|(a, b)| a.to_bits() == b.to_bits()));
            prop_assert_eq!(one.edge_count(), seen.len());
            for i in 0..n {
                prop_assert!(one.neighbours(i).all(|(j, _)| seen.contains(&(i.min(j as usize), i.max(j as usize)))));
            }
        }
    }
}
