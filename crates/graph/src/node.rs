use geo::Coord;
use viaplan_geom::FreeSpace;

/// A vertex where a shortest path may bend: a convex corner of a (grown) obstacle or a
/// concave corner of the work-space boundary, in free space. Concave obstacle corners, convex
/// boundary corners, vertices inside other obstacles and vertices in zero-width gaps are never
/// path nodes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PathNode {
    /// Where the node is.
    pub pos: Coord<f64>,
    /// The vertex of the free space it sits on.
    pub vertex: u32,
    /// Far point of the first ray (counter-clockwise) of the free sector wider than a half-turn.
    pub first: Coord<f64>,
    /// Far point of the last ray of that sector. The blocked directions lie strictly between
    /// `last` and `first` (counter-clockwise), a wedge narrower than a half-turn.
    pub last: Coord<f64>,
}

/// Stored in 52 bytes, so a prepared file keeps the nodes as one byte string.
impl viaplan_store::Flat for PathNode {
    const SIZE: usize = 52;
    fn put(&self, out: &mut Vec<u8>) {
        self.pos.put(out);
        self.vertex.put(out);
        self.first.put(out);
        self.last.put(out);
    }
    fn get(b: &[u8]) -> Self {
        PathNode {
            pos: Coord::get(&b[..16]),
            vertex: u32::get(&b[16..20]),
            first: Coord::get(&b[20..36]),
            last: Coord::get(&b[36..52]),
        }
    }
}

/// All path nodes of a free space, numbered along a Hilbert curve through their positions
/// (ties by vertex; deterministic): corners that see each other are mostly near each other,
/// so a search's per-node state, the graph's lists and the landmarks' costs of the nodes it
/// touches sit close together in memory.
///
/// ```
/// use viaplan_geom::FreeSpace;
/// use viaplan_graph::path_nodes;
/// use geo::polygon;
/// // An L-shaped obstacle: 5 convex corners and 1 concave one.
/// let l = polygon![(x: 0., y: 0.), (x: 2., y: 0.), (x: 2., y: 1.), (x: 1., y: 1.), (x: 1., y: 2.), (x: 0., y: 2.)];
/// assert_eq!(path_nodes(&FreeSpace::new(&[l], None)).len(), 5);
/// ```
pub fn path_nodes(fs: &FreeSpace) -> Vec<PathNode> {
    let nodes: Vec<PathNode> = (0..fs.vertices().len())
        .filter_map(|i| {
            let cone = fs.vertex_cone(i);
            cone.reflex_sector().map(|(_, first, last)| PathNode { pos: cone.apex(), vertex: i as u32, first, last })
        })
        .collect();
    let pts: Vec<[f64; 2]> = nodes.iter().map(|n| [n.pos.x, n.pos.y]).collect();
    viaplan_geom::hilbert_order(&pts).into_iter().map(|i| nodes[i as usize]).collect()
}
