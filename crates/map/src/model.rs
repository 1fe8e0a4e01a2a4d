use geo::{Coord, Polygon};

/// A work space: boundary, obstacles, roads, the vehicle and the queries to plan.
///
/// Coordinates are plain `f64` in any consistent unit (metres for real maps).
/// A map that exists has been validated: every ring is simple, finite and encloses area.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Map {
    /// The outer ring of the work space, or `None` for an unbounded plane.
    pub boundary: Option<Polygon<f64>>,
    /// Obstacles; they may be convex or concave, and may touch or overlap each other.
    #[serde(with = "crate::stored::obstacles")]
    pub obstacles: Vec<Obstacle>,
    /// Road centre-lines (kept for the roads planner).
    #[serde(with = "crate::stored::roads")]
    pub roads: Vec<Road>,
    /// The vehicle; `None` is a point robot (scaling width 0).
    pub vehicle: Option<Vehicle>,
    /// Start/goal pairs to plan.
    pub queries: Vec<Query>,
    /// Where the data came from, printed on every picture of the map.
    #[serde(with = "viaplan_store::optional_text")]
    pub attribution: Option<String>,
    /// Draw with y growing downward (grid maps); planning does not depend on it.
    pub y_down: bool,
    /// Where roads meet (see [`Junctions`]).
    pub junctions: Junctions,
    /// How the map's coordinates lie on Earth, for maps imported from geographic data.
    pub projection: Option<Projection>,
    /// Turns the roads planner must not take (OpenStreetMap's turn restrictions).
    pub restrictions: Vec<TurnRestriction>,
}

/// Where roads meet and a route may turn from one onto another.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Junctions {
    /// Wherever centre-lines cross or touch (the paper's rule, for hand-drawn maps).
    #[default]
    Crossings,
    /// Only at vertices roads share (OpenStreetMap: ways connect at shared nodes; a bridge over
    /// a road or a tunnel under it is no junction).
    SharedVertices,
}

/// An equirectangular projection about `origin`: `x = (lon - lon0) R cos(lat0)`,
/// `y = (lat - lat0) R` in radians, metres east and north of the origin.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Projection {
    /// `[lon, lat]` of the map's (0, 0), in degrees.
    pub origin: [f64; 2],
    /// The Earth's radius used, metres (6,371,008.8, the mean radius, by default).
    pub radius: f64,
}

impl Projection {
    /// The mean Earth radius (IUGG), metres.
    pub const MEAN_RADIUS: f64 = 6_371_008.8;

    /// Metres east and north of the origin.
    ///
    /// ```
    /// use viaplan_map::Projection;
    /// let p = Projection { origin: [7.42, 43.73], radius: Projection::MEAN_RADIUS };
    /// let c = p.to_map([7.43, 43.74]);
    /// let back = p.to_lonlat(c);
    /// assert!((back[0] - 7.43).abs() < 1e-12 && (back[1] - 43.74).abs() < 1e-12);
    /// assert!((c.y - 1111.95).abs() < 0.01); // a hundredth of a degree of latitude
    /// ```
    pub fn to_map(&self, lonlat: [f64; 2]) -> Coord<f64> {
        let (kx, ky) = self.scale();
        Coord { x: (lonlat[0] - self.origin[0]) * kx, y: (lonlat[1] - self.origin[1]) * ky }
    }

    /// Longitude and latitude (degrees, WGS84 as the data was) of a map point.
    pub fn to_lonlat(&self, c: Coord<f64>) -> [f64; 2] {
        let (kx, ky) = self.scale();
        [self.origin[0] + c.x / kx, self.origin[1] + c.y / ky]
    }

    fn scale(&self) -> (f64, f64) {
        let ky = self.radius * std::f64::consts::PI / 180.0;
        (ky * self.origin[1].to_radians().cos(), ky)
    }
}

/// A turn restriction at a junction: from road `from` at the vertex `via` onto road `to`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TurnRestriction {
    /// The road arrived on (index into [`Map::roads`]).
    pub from: usize,
    /// Where the turn is: a vertex both roads have.
    pub via: Coord<f64>,
    /// The road left by (index into [`Map::roads`]).
    pub to: usize,
    /// `no_*` forbids this turn; `only_*` forbids every other turn off `from` at `via`.
    pub only: bool,
}

/// One obstacle: a polygon (holes allowed) and the shape it was given as.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Obstacle {
    /// The obstacle as a polygon; for a circle, the circumscribed N-gon.
    pub polygon: Polygon<f64>,
    /// How the file described it.
    pub shape: Shape,
    /// What it is (for pictures and import reports; planning treats all alike).
    pub kind: ObstacleKind,
}

impl Obstacle {
    /// A plain polygon obstacle.
    pub fn polygon(polygon: Polygon<f64>) -> Self {
        Obstacle { polygon, shape: Shape::Polygon, kind: ObstacleKind::Generic }
    }
}

/// What an obstacle is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum ObstacleKind {
    /// Any obstacle.
    #[default]
    Generic,
    /// A building footprint.
    Building,
    /// Water: a lake, a river's area, the sea.
    Water,
    /// A wall, fence or railway line, as a thin strip.
    Barrier,
}

impl ObstacleKind {
    /// The name in map files (`"building"`, `"water"`, `"barrier"`; `None` for generic).
    pub fn name(self) -> Option<&'static str> {
        match self {
            ObstacleKind::Generic => None,
            ObstacleKind::Building => Some("building"),
            ObstacleKind::Water => Some("water"),
            ObstacleKind::Barrier => Some("barrier"),
        }
    }
}

/// How an obstacle was described in the file.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Shape {
    /// A ring or polygon with holes.
    Polygon,
    /// A circle, turned into a regular N-gon that contains it.
    Circle {
        /// Centre of the circle.
        center: Coord<f64>,
        /// Radius of the circle.
        radius: f64,
        /// Number of sides of the containing polygon.
        sides: usize,
    },
}

/// A road centre-line.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Road {
    /// At least two points.
    pub points: Vec<Coord<f64>>,
    /// Traversable only from the first point towards the last.
    pub oneway: bool,
    /// A name for pictures and legs, if the source had one.
    #[serde(with = "viaplan_store::optional_text")]
    pub name: Option<String>,
    /// The road runs on a bridge.
    pub bridge: bool,
    /// The road runs in a tunnel.
    pub tunnel: bool,
}

/// The kind of vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum VehicleKind {
    /// Turns on the spot.
    #[default]
    Differential,
    /// Moves in any direction.
    Omnidirectional,
    /// Car-like: has a minimum turning radius.
    Steered,
}

/// The vehicle and how much the obstacles are grown for it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Vehicle {
    /// What kind of vehicle.
    pub kind: VehicleKind,
    /// Width (across the direction of travel).
    pub width: f64,
    /// Length (along the direction of travel).
    pub length: f64,
    /// Operational minimum radius of curvature (steered vehicles).
    pub min_turning_radius: Option<f64>,
    /// The scaling width rs: obstacles are grown and the boundary shrunk by it.
    pub scaling_width: f64,
    /// How far the footprint reaches behind the reference point that paths and turning radii
    /// are given for (for a car, the middle of the rear axle). `None`: half the length, the
    /// footprint's centre.
    pub rear_overhang: Option<f64>,
}

impl Vehicle {
    /// How far the footprint reaches behind the reference point: `rear_overhang`, or half the
    /// length.
    ///
    /// ```
    /// use viaplan_map::{Vehicle, VehicleKind};
    /// let v = Vehicle { kind: VehicleKind::Steered, width: 1.8, length: 4.0, min_turning_radius: Some(2.0),
    ///                   scaling_width: 1.0, rear_overhang: None };
    /// assert_eq!(v.rear(), 2.0);
    /// ```
    pub fn rear(&self) -> f64 {
        self.rear_overhang.unwrap_or(0.5 * self.length)
    }

    /// The rule of thumb for the scaling width: half the diameter of the smallest circle that
    /// encloses the `width` x `length` footprint, plus a safety margin.
    ///
    /// ```
    /// use viaplan_map::Vehicle;
    /// let rs = Vehicle::scaling_width_for(3.0, 4.0, 0.5);
    /// assert_eq!(rs, 3.0); // diagonal 5, half 2.5, plus 0.5
    /// ```
    pub fn scaling_width_for(width: f64, length: f64, margin: f64) -> f64 {
        0.5 * width.hypot(length) + margin
    }
}

/// Which way a car-like vehicle drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Direction {
    /// Forward gear.
    #[default]
    Forward,
    /// Reverse gear.
    Reverse,
    /// Either gear, changing gear (at a cusp) where that makes the plan shorter or possible.
    Mixed,
}

/// A start/goal pair.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Query {
    /// Where the path starts.
    pub start: Coord<f64>,
    /// Where the path ends.
    pub goal: Coord<f64>,
    /// Heading at the start, degrees counter-clockwise from +x (car-like planning).
    pub start_heading: Option<f64>,
    /// Heading at the goal, degrees counter-clockwise from +x (car-like planning).
    pub goal_heading: Option<f64>,
    /// Gear for car-like planning.
    pub direction: Direction,
}

impl Query {
    /// A plain start/goal query.
    ///
    /// ```
    /// let q = viaplan_map::Query::new([0.0, 0.0], [3.0, 4.0]);
    /// assert_eq!(q.goal.x, 3.0);
    /// ```
    pub fn new(start: [f64; 2], goal: [f64; 2]) -> Self {
        Query {
            start: Coord { x: start[0], y: start[1] },
            goal: Coord { x: goal[0], y: goal[1] },
            start_heading: None,
            goal_heading: None,
            direction: Direction::Forward,
        }
    }
}
