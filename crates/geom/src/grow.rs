//! Configuration space: obstacles grown and the boundary dilated inward by the scaling width.

use crate::{BlockedEdge, FreeSpace, GeomError};
use geo::algorithm::buffer::{BufferStyle, LineJoin};
use geo::{Buffer, Coord, MultiPolygon, Polygon, Rect};
use std::f64::consts::PI;

/// Corners with an inner angle of at least this many radians keep one sharp (mitred) vertex
/// when grown; sharper corners are clipped square to their bisector at `rs / sin(MITER_LIMIT /
/// 2) = 2 rs` from the corner. Either way the grown polygon contains every point within `rs` of
/// the obstacle: the clip line lies farther than `rs` from the corner.
pub const MITER_LIMIT: f64 = PI / 3.0;

fn style(distance: f64) -> BufferStyle<f64> {
    BufferStyle::new(distance).line_join(LineJoin::Miter(MITER_LIMIT))
}

/// Grows one obstacle by the scaling width `rs` (the Minkowski sum with a disc of radius `rs`,
/// with mitred corners, see [`MITER_LIMIT`]). `rs == 0` returns the obstacle unchanged.
///
/// ```
/// use viaplan_geom::grow_obstacle;
/// use geo::{polygon, Area};
/// let sq = polygon![(x: 0., y: 0.), (x: 2., y: 0.), (x: 2., y: 2.), (x: 0., y: 2.)];
/// let g = grow_obstacle(&sq, 1.0);
/// assert_eq!(g.0.len(), 1);
/// assert_eq!(g.0[0].exterior().0.len(), 5); // still a square (4 corners + closing point)
/// assert!((g.unsigned_area() - 16.0).abs() < 1e-6);
/// ```
pub fn grow_obstacle(obstacle: &Polygon<f64>, rs: f64) -> MultiPolygon<f64> {
    if rs <= 0.0 {
        return MultiPolygon(vec![obstacle.clone()]);
    }
    obstacle.buffer_with_style(style(rs))
}

/// Dilates the work space inward: the boundary region shrunk by `rs`. May split into several
/// parts, or vanish when the work space is narrower than `2 rs` everywhere.
pub fn dilate_boundary(boundary: &Polygon<f64>, rs: f64) -> MultiPolygon<f64> {
    if rs <= 0.0 {
        return MultiPolygon(vec![boundary.clone()]);
    }
    boundary.buffer_with_style(style(-rs))
}

/// The configuration space of a map for a vehicle of scaling width `rs`: grown obstacles,
/// dilated boundary and the prepared [`FreeSpace`] of the point the vehicle has become.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ConfigSpace {
    /// The scaling width used.
    pub scaling_width: f64,
    /// Grown obstacles (one or more parts per original obstacle).
    #[serde(with = "viaplan_store::polygons")]
    pub grown: Vec<Polygon<f64>>,
    /// For each grown polygon, the index of the original obstacle.
    #[serde(with = "viaplan_store::flat")]
    pub grown_from: Vec<usize>,
    /// The dilated boundary (its parts), or `None` for the unbounded plane.
    #[serde(with = "optional_polygons")]
    pub boundary: Option<Vec<Polygon<f64>>>,
    /// The free space, prepared for exact queries.
    pub free: FreeSpace,
}

/// An optional list of polygons, stored flat.
mod optional_polygons {
    use geo::Polygon;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize)]
    struct Ref<'a>(#[serde(with = "viaplan_store::polygons")] &'a Vec<Polygon<f64>>);

    #[derive(Deserialize)]
    struct Owned(#[serde(with = "viaplan_store::polygons")] Vec<Polygon<f64>>);

    pub(super) fn serialize<S: Serializer>(v: &Option<Vec<Polygon<f64>>>, s: S) -> Result<S::Ok, S::Error> {
        v.as_ref().map(Ref).serialize(s)
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<Polygon<f64>>>, D::Error> {
        Ok(Option::<Owned>::deserialize(d)?.map(|o| o.0))
    }
}

impl ConfigSpace {
    /// Grows every obstacle, dilates the boundary and prepares the free space.
    ///
    /// # Errors
    /// [`GeomError::BoundaryCollapsed`] when nothing of the work space is left after dilation;
    /// [`GeomError::BadScalingWidth`] for a negative or non-finite `rs`.
    pub fn new(obstacles: &[Polygon<f64>], boundary: Option<&Polygon<f64>>, rs: f64) -> Result<Self, GeomError> {
        Self::new_alongside(obstacles, boundary, rs, |_, _, _| ()).map(|(c, ())| c)
    }

    /// [`ConfigSpace::new`], running `alongside` on the free space's vertices, edges and box
    /// while its cones are prepared ([`FreeSpace::new_alongside`]).
    ///
    /// # Errors
    /// As [`ConfigSpace::new`].
    pub fn new_alongside<T: Send>(
        obstacles: &[Polygon<f64>],
        boundary: Option<&Polygon<f64>>,
        rs: f64,
        alongside: impl FnOnce(&[Coord<f64>], &[BlockedEdge], Option<Rect<f64>>) -> T + Send,
    ) -> Result<(Self, T), GeomError> {
        if !rs.is_finite() || rs < 0.0 {
            return Err(GeomError::BadScalingWidth { scaling_width: rs });
        }
        let mut grown = Vec::with_capacity(obstacles.len());
        let mut grown_from = Vec::with_capacity(obstacles.len());
        for (i, o) in obstacles.iter().enumerate() {
            for p in grow_obstacle(o, rs) {
                grown.push(p);
                grown_from.push(i);
            }
        }
        let boundary = match boundary {
            None => None,
            Some(b) => {
                let parts = dilate_boundary(b, rs).0;
                if parts.is_empty() {
                    return Err(GeomError::BoundaryCollapsed { scaling_width: rs });
                }
                Some(parts)
            }
        };
        let (free, other) = FreeSpace::new_alongside(&grown, boundary.as_deref(), alongside);
        Ok((ConfigSpace { scaling_width: rs, grown, grown_from, boundary, free }, other))
    }
}
