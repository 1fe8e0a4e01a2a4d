use crate::PathNode;
use geo::Coord;
use viaplan_geom::orient;

impl PathNode {
    /// The tangent filter: the line through this node and `t` does not cut into the obstacle
    /// corner at the node (both directions along it stay in the node's free sector), so a
    /// shortest path can arrive from `t` and bend here, or bend here and leave towards `t`.
    /// Exact.
    ///
    /// ```
    /// use viaplan_geom::FreeSpace;
    /// use viaplan_graph::path_nodes;
    /// use geo::{coord, polygon};
    /// let sq = polygon![(x: 0., y: 0.), (x: 1., y: 0.), (x: 1., y: 1.), (x: 0., y: 1.)];
    /// let nodes = path_nodes(&FreeSpace::new(&[sq], None));
    /// let corner = nodes.iter().find(|n| n.pos == coord! {x: 1., y: 1.}).unwrap();
    /// assert!(corner.tangent(coord! {x: 3., y: 0.}));   // grazes the corner
    /// assert!(!corner.tangent(coord! {x: 3., y: 3.}));  // the line would cut the square
    /// ```
    #[inline(always)]
    pub fn tangent(&self, t: Coord<f64>) -> bool {
        if t == self.pos {
            return false;
        }
        let o1 = orient(self.pos, self.last, t);
        let o2 = orient(self.pos, t, self.first);
        o1 * o2 <= 0
    }

    /// The direction towards `t` leaves the node within its free sector.
    #[inline]
    pub fn faces(&self, t: Coord<f64>) -> bool {
        !(orient(self.pos, self.last, t) > 0 && orient(self.pos, t, self.first) > 0)
    }

    /// The taut-path filter: a path that arrives here from `pred` (along a tangent) may only go
    /// on to `next` by bending around the corner (or straight on), never away from it: such a
    /// path could be shortened and is never optimal.
    #[inline]
    pub fn taut(&self, pred: Coord<f64>, next: Coord<f64>) -> bool {
        self.taut_turning(self.turn_from(pred), pred, next)
    }

    /// The side a taut path from `pred` turns to at this node (the orientation of `pred`, the
    /// node and the blocked wedge), for [`PathNode::taut_turning`]: the same for every `next`,
    /// so a search computes it once per expansion.
    #[inline]
    pub fn turn_from(&self, pred: Coord<f64>) -> i8 {
        let side = orient(pred, self.pos, self.first);
        if side == 0 { orient(pred, self.pos, self.last) } else { side }
    }

    /// [`PathNode::taut`] given `turn = self.turn_from(pred)`.
    ///
    /// ```
    /// use viaplan_geom::FreeSpace;
    /// use viaplan_graph::path_nodes;
    /// use geo::{coord, polygon};
    /// let sq = polygon![(x: 0., y: 0.), (x: 1., y: 0.), (x: 1., y: 1.), (x: 0., y: 1.)];
    /// let nodes = path_nodes(&FreeSpace::new(&[sq], None));
    /// let corner = nodes.iter().find(|n| n.pos == coord! {x: 1., y: 1.}).unwrap();
    /// let pred = coord! {x: -2., y: 1.}; // along the top side, towards the corner
    /// let turn = corner.turn_from(pred);
    /// for next in [coord! {x: 3., y: 0.}, coord! {x: 3., y: 2.}] {
    ///     assert_eq!(corner.taut_turning(turn, pred, next), corner.taut(pred, next));
    /// }
    /// assert!(corner.taut(pred, coord! {x: 3., y: 0.})); // bends around the corner
    /// assert!(!corner.taut(pred, coord! {x: 3., y: 2.})); // bends away from it
    /// ```
    #[inline]
    pub fn taut_turning(&self, turn: i8, pred: Coord<f64>, next: Coord<f64>) -> bool {
        orient(pred, self.pos, next) * turn >= 0
    }
}
