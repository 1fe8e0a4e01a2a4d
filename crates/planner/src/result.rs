use geo::Coord;
use serde::Serialize;

/// How a query ended (the statuses of Rankin & Crane's planner).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// A path was found.
    Ok,
    /// The start is not in free space (inside a grown obstacle, outside the dilated boundary,
    /// or in a zero-width gap).
    StartNotFree,
    /// The goal is not in free space.
    GoalNotFree,
    /// Start and goal are free but not connected.
    NoPath,
    /// Car-like: the start heading runs into an obstacle or the boundary (the first leg along
    /// it is blocked).
    StartHeadingBlocked,
    /// Car-like: the goal cannot be reached along its heading (the last leg is blocked, or the
    /// goal's pseudo-obstacle cuts it off).
    GoalHeadingUnreachable,
    /// Car-like: a via-point path exists, but no chain of turns of the minimum radius along it
    /// keeps the vehicle's footprint clear of the obstacles.
    CurveBlocked,
}

impl Status {
    /// The status as written in results (`ok`, `start_not_free`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::StartNotFree => "start_not_free",
            Status::GoalNotFree => "goal_not_free",
            Status::NoPath => "no_path",
            Status::StartHeadingBlocked => "start_heading_blocked",
            Status::GoalHeadingUnreachable => "goal_heading_unreachable",
            Status::CurveBlocked => "curve_blocked",
        }
    }
}

/// Whether a leg runs on a road or across open ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LegKind {
    /// Along a road centre-line.
    Road,
    /// Across open ground (collision-checked against the grown obstacles).
    OffRoad,
}

/// A maximal run of the path of one kind.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Leg {
    /// Road or off-road.
    pub kind: LegKind,
    /// Euclidean length of the leg.
    pub length: f64,
    /// The leg's via-points, first and last included.
    #[serde(serialize_with = "ser_points")]
    pub via_points: Vec<Coord<f64>>,
}

/// The answer to one query.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanResult {
    /// How the query ended.
    pub status: Status,
    /// Euclidean length of the path (`None` without a path).
    pub length: Option<f64>,
    /// The cost the search minimised (equal to the length for the obstacle planner; off-road
    /// legs weigh more in the road planners).
    pub cost: Option<f64>,
    /// The path from start to goal (empty without a path).
    #[serde(serialize_with = "ser_points")]
    pub via_points: Vec<Coord<f64>>,
    /// The path in legs of one kind each.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub legs: Vec<Leg>,
    /// Nodes expanded by the search.
    pub expanded: usize,
    /// Wall-clock seconds for this query.
    pub seconds: f64,
    /// Set when a pruning that does not guarantee the optimum was on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<&'static str>,
    /// Car-like plans: the path as straight segments, each with its gear.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<Segment>,
    /// Car-like plans: poses `[x, y, heading_deg, gear]` sampled along the segments.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub poses: Vec<(f64, f64, f64, Gear)>,
    /// Car-like plans: where the gear changes.
    #[serde(skip_serializing_if = "Vec::is_empty", serialize_with = "ser_points")]
    pub cusps: Vec<Coord<f64>>,
    /// Car-like, `curve_blocked`: the first via-point past the farthest the drive got, the
    /// corner (or goal) that no turn of the minimum radius could get round with the footprint
    /// clear.
    #[serde(skip_serializing_if = "Option::is_none", serialize_with = "ser_opt_point")]
    pub blocked_at: Option<Coord<f64>>,
    /// Car-like plans: the pseudo-obstacles placed at the start and the goal.
    #[serde(skip_serializing_if = "Vec::is_empty", serialize_with = "ser_rings")]
    pub pseudo_obstacles: Vec<Vec<Coord<f64>>>,
}

/// The gear a segment is driven in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Gear {
    /// Forward.
    Forward,
    /// Reverse.
    Reverse,
}

/// One piece of a car-like path.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Segment {
    /// `line` or `arc`.
    pub kind: &'static str,
    /// The gear.
    pub gear: Gear,
    /// Where it starts.
    #[serde(serialize_with = "ser_point")]
    pub start: Coord<f64>,
    /// Where it ends.
    #[serde(serialize_with = "ser_point")]
    pub end: Coord<f64>,
    /// Its length.
    pub length: f64,
    /// Arcs: the centre.
    #[serde(skip_serializing_if = "Option::is_none", serialize_with = "ser_opt_point")]
    pub center: Option<Coord<f64>>,
    /// Arcs: the radius.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Arcs: `left` (counter-clockwise) or `right`; a half-circle is ambiguous without it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turn: Option<&'static str>,
}

fn ser_opt_point<S: serde::Serializer>(p: &Option<Coord<f64>>, s: S) -> Result<S::Ok, S::Error> {
    use serde::Serialize;
    p.map(|p| [p.x, p.y]).serialize(s)
}

fn ser_point<S: serde::Serializer>(p: &Coord<f64>, s: S) -> Result<S::Ok, S::Error> {
    use serde::Serialize;
    [p.x, p.y].serialize(s)
}

fn ser_rings<S: serde::Serializer>(rings: &[Vec<Coord<f64>>], s: S) -> Result<S::Ok, S::Error> {
    use serde::Serialize;
    let v: Vec<Vec<[f64; 2]>> = rings.iter().map(|r| r.iter().map(|p| [p.x, p.y]).collect()).collect();
    v.serialize(s)
}

impl PlanResult {
    /// A found path: its via-points, the cost searched and its legs (empty for one kind).
    pub fn found(via_points: Vec<Coord<f64>>, cost: f64, legs: Vec<Leg>, expanded: usize, seconds: f64) -> Self {
        let length = polyline_length(&via_points);
        PlanResult {
            status: Status::Ok,
            length: Some(length),
            cost: Some(cost),
            via_points,
            legs,
            ..Self::failed(Status::Ok, expanded, seconds)
        }
    }

    /// A result without a path.
    pub fn failed(status: Status, expanded: usize, seconds: f64) -> Self {
        PlanResult {
            status,
            length: None,
            cost: None,
            via_points: vec![],
            legs: vec![],
            expanded,
            seconds,
            note: None,
            segments: vec![],
            poses: vec![],
            cusps: vec![],
            blocked_at: None,
            pseudo_obstacles: vec![],
        }
    }
}

fn ser_points<S: serde::Serializer>(pts: &[Coord<f64>], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(pts.len()))?;
    for p in pts {
        seq.serialize_element(&[p.x, p.y])?;
    }
    seq.end()
}

/// Length of a polyline.
pub fn polyline_length(pts: &[Coord<f64>]) -> f64 {
    pts.windows(2).map(|w| viaplan_graph::dist(w[0], w[1])).sum()
}
