use geo::{Coord, Polygon};

/// A work space: boundary, obstacles, roads, the vehicle and the queries to plan.
///
/// Coordinates are plain `f64` in any consistent unit (metres for real maps).
/// A map that exists has been validated: every ring is simple, finite and encloses area.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Map {
    /// The outer ring of the work space, or `None` for an unbounded plane.
    pub boundary: Option<Polygon<f64>>,
    /// Obstacles; they may be convex or concave, and may touch or overlap each other.
    pub obstacles: Vec<Obstacle>,
    /// Road centre-lines (kept for the roads planner).
    pub roads: Vec<Road>,
    /// The vehicle; `None` is a point robot (scaling width 0).
    pub vehicle: Option<Vehicle>,
    /// Start/goal pairs to plan.
    pub queries: Vec<Query>,
    /// Where the data came from, printed on every picture of the map.
    pub attribution: Option<String>,
    /// Draw with y growing downward (grid maps); planning does not depend on it.
    pub y_down: bool,
}

/// One obstacle: a polygon (holes allowed) and the shape it was given as.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// The obstacle as a polygon; for a circle, the circumscribed N-gon.
    pub polygon: Polygon<f64>,
    /// How the file described it.
    pub shape: Shape,
}

/// How an obstacle was described in the file.
#[derive(Debug, Clone, Copy, PartialEq)]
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
#[derive(Debug, Clone, PartialEq)]
pub struct Road {
    /// At least two points.
    pub points: Vec<Coord<f64>>,
    /// Traversable only from the first point towards the last.
    pub oneway: bool,
    /// A name for pictures and legs, if the source had one.
    pub name: Option<String>,
}

/// The kind of vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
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
#[derive(Debug, Clone, Copy, PartialEq)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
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
#[derive(Debug, Clone, Copy, PartialEq)]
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
