//! Circles as polygons.

use geo::{Coord, LineString, Polygon};
use std::f64::consts::PI;

/// The regular `sides`-gon that circumscribes the circle (`center`, `radius`), so that it
/// contains the whole circle: its edges are tangent to the circle and its vertices lie at
/// `radius / cos(pi / sides)`. Counter-clockwise, first vertex at angle 0.
///
/// ```
/// use viaplan_geom::circle_polygon;
/// use geo::{coord, Area};
/// let sq = circle_polygon(coord! {x: 0., y: 0.}, 1.0, 4);
/// assert!((sq.unsigned_area() - 4.0).abs() < 1e-12); // the square around the unit circle
/// ```
pub fn circle_polygon(center: Coord<f64>, radius: f64, sides: usize) -> Polygon<f64> {
    let sides = sides.max(3);
    let r = radius / (PI / sides as f64).cos();
    let pts: Vec<Coord<f64>> = (0..sides)
        .map(|i| {
            let a = 2.0 * PI * i as f64 / sides as f64;
            Coord { x: center.x + r * a.cos(), y: center.y + r * a.sin() }
        })
        .collect();
    Polygon::new(LineString::from(pts), vec![])
}
