//! Car-like robots (Rankin & Crane, "Pseudo-Obstacles"): headings at the start and the goal are
//! enforced by query-local pseudo-obstacles; forward or reverse.

use crate::{Gear, ObstacleOptions, ObstaclePlanner, PlanError, PlanResult, Planner, Scene, Status, Visibility};
use geo::{Coord, LineString, Polygon};
use std::time::Instant;
use viaplan_geom::{ConfigSpace, FreeSpace};
use viaplan_map::{Direction, Map, Query, VehicleKind};

/// The car-like planner: the obstacle planner, with a pseudo-obstacle at the start and one at
/// the goal for queries that give headings.
///
/// At the start A, moving along direction u (the heading, or its opposite in reverse), a solid
/// rectangle EFGH lies behind A: its side EH (4 omroc long) passes through A square to u and it
/// reaches 2 omroc back. The search starts from D just ahead of A, so the path leaves along the
/// heading and can only turn back around E or H, as a car on its turning circle would. At the
/// goal B the same "one-car garage", rotated 180 degrees, lies ahead of B; the search ends at C
/// just before B, so the last leg arrives along the goal heading. A reverse query rotates both
/// by 180 degrees. The pseudo-obstacles exist for that query only.
#[derive(Debug, Clone)]
pub struct CarPlanner {
    base: ObstaclePlanner,
    omroc: f64,
    pose_step: f64,
}

impl CarPlanner {
    /// Prepares the obstacle planner for the map's steered vehicle.
    ///
    /// # Errors
    /// [`PlanError::Unsupported`] without a steered vehicle with `min_turning_radius`.
    pub fn new(map: &Map, options: &ObstacleOptions) -> Result<Self, PlanError> {
        Self::with_pose_step(map, options, POSE_STEP)
    }

    /// As [`CarPlanner::new`], sampling poses every `pose_step` map units.
    ///
    /// # Errors
    /// As [`CarPlanner::new`], and [`PlanError::Unsupported`] for a step that is not positive.
    pub fn with_pose_step(map: &Map, options: &ObstacleOptions, pose_step: f64) -> Result<Self, PlanError> {
        if !(pose_step.is_finite() && pose_step > 0.0) {
            return Err(PlanError::Unsupported {
                planner: "car",
                reason: format!("the pose step must be positive, not {pose_step}"),
            });
        }
        let omroc = match map.vehicle {
            Some(v) if v.kind == VehicleKind::Steered => v.min_turning_radius,
            _ => None,
        }
        .ok_or_else(|| PlanError::Unsupported {
            planner: "car",
            reason: "the map needs a vehicle of kind \"steered\" with min_turning_radius".into(),
        })?;
        Ok(CarPlanner { base: ObstaclePlanner::new(map, options)?, omroc, pose_step })
    }
}

fn heading(deg: f64) -> Coord<f64> {
    let r = deg.to_radians();
    Coord { x: r.cos(), y: r.sin() }
}

/// The rectangle with one side of length `4 omroc` centred on `at` square to `dir`, reaching
/// `2 omroc` along `dir`.
fn garage(at: Coord<f64>, dir: Coord<f64>, omroc: f64) -> Vec<Coord<f64>> {
    let n = Coord { x: -dir.y, y: dir.x };
    let (w, d) = (2.0 * omroc, 2.0 * omroc);
    let e = Coord { x: at.x + w * n.x, y: at.y + w * n.y };
    let h = Coord { x: at.x - w * n.x, y: at.y - w * n.y };
    vec![e, Coord { x: e.x + d * dir.x, y: e.y + d * dir.y }, Coord { x: h.x + d * dir.x, y: h.y + d * dir.y }, h]
}

fn ring(pts: &[Coord<f64>]) -> Polygon<f64> {
    Polygon::new(LineString::from(pts.to_vec()), vec![])
}

impl Planner for CarPlanner {
    fn name(&self) -> &'static str {
        "car"
    }

    fn plan(&self, query: &Query) -> PlanResult {
        let t0 = Instant::now();
        let gear = if query.direction == Direction::Reverse { Gear::Reverse } else { Gear::Forward };
        let sign = if gear == Gear::Reverse { -1.0 } else { 1.0 };
        if query.start_heading.is_none() && query.goal_heading.is_none() {
            let mut r = self.base.plan(query);
            if r.status == Status::Ok {
                self.curve(&mut r, None, None, gear);
            }
            return r;
        }
        let cs = &self.base.cspace;
        let fs = &cs.free;
        let (a, b) = (query.start, query.goal);
        if !fs.point_free(a) {
            return PlanResult::failed(Status::StartNotFree, 0, t0.elapsed().as_secs_f64());
        }
        if !fs.point_free(b) {
            return PlanResult::failed(Status::GoalNotFree, 0, t0.elapsed().as_secs_f64());
        }
        let step = 1e-3 * self.omroc;
        let mut pseudo: Vec<Vec<Coord<f64>>> = Vec::new();
        let mut d = a;
        if let Some(h) = query.start_heading {
            let u = heading(h) * sign;
            d = a + u * step;
            if !free_leg(fs, a, d) {
                return PlanResult::failed(Status::StartHeadingBlocked, 0, t0.elapsed().as_secs_f64());
            }
            pseudo.push(garage(a, u * -1.0, self.omroc));
        }
        let mut c = b;
        if let Some(h) = query.goal_heading {
            let v = heading(h) * sign;
            c = b - v * step;
            if !free_leg(fs, c, b) {
                return PlanResult::failed(Status::GoalHeadingUnreachable, 0, t0.elapsed().as_secs_f64());
            }
            pseudo.push(garage(b, v, self.omroc));
        }
        // The query's own configuration space: the map's plus the pseudo-obstacles.
        let with = |extra: &[Vec<Coord<f64>>]| -> ObstaclePlanner {
            let mut grown = cs.grown.clone();
            grown.extend(extra.iter().map(|p| ring(p)));
            let free = FreeSpace::new(&grown, cs.boundary.as_deref());
            let local = ConfigSpace {
                scaling_width: cs.scaling_width,
                grown_from: vec![],
                grown,
                boundary: cs.boundary.clone(),
                free,
            };
            ObstaclePlanner::from_config_space(
                local,
                &ObstacleOptions { visibility: Visibility::OnDemand, ..Default::default() },
                t0,
            )
        };
        let local = with(&pseudo);
        let inner = local.plan(&Query::new([d.x, d.y], [c.x, c.y]));
        let seconds = t0.elapsed().as_secs_f64();
        let status = match inner.status {
            Status::Ok => Status::Ok,
            Status::StartNotFree => Status::StartHeadingBlocked,
            Status::GoalNotFree => Status::GoalHeadingUnreachable,
            // Reachable without the goal's garage: it is the heading that cannot be achieved.
            _ if query.goal_heading.is_some()
                && with(&pseudo[..pseudo.len() - 1]).plan(&Query::new([d.x, d.y], [b.x, b.y])).status == Status::Ok =>
            {
                Status::GoalHeadingUnreachable
            }
            other => other,
        };
        if status != Status::Ok {
            let mut r = PlanResult::failed(status, inner.expanded, seconds);
            r.pseudo_obstacles = pseudo;
            return r;
        }
        let mut via = vec![a];
        via.extend(inner.via_points.iter().copied().filter(|&p| p != a));
        if via.last() != Some(&b) {
            via.push(b);
        }
        let length = crate::polyline_length(&via);
        let mut r = PlanResult::found(via, length, vec![], inner.expanded, seconds);
        let dir = |h: Option<f64>| h.map(|h| heading(h) * sign);
        self.curve(&mut r, dir(query.start_heading), dir(query.goal_heading), gear);
        r.pseudo_obstacles = pseudo;
        r
    }

    fn scene(&self) -> Scene<'_> {
        self.base.scene()
    }
}

/// The leg from `p` to `q` is free (both ends included).
fn free_leg(fs: &FreeSpace, p: Coord<f64>, q: Coord<f64>) -> bool {
    let (cp, cq) = (fs.cone_at(p), fs.cone_at(q));
    cp.is_free() && cq.is_free() && fs.segment_free(p, &cp, q, &cq)
}

/// Default pose spacing along car-like paths (map units).
pub const POSE_STEP: f64 = 0.5;

impl CarPlanner {
    /// Rounds the path's corners with arcs of the turning radius and samples poses.
    fn curve(&self, r: &mut PlanResult, start_dir: Option<Coord<f64>>, goal_dir: Option<Coord<f64>>, gear: Gear) {
        // The tiny legs A-D and C-B only mark the headings; the curve starts at A along the heading.
        let mut via = r.via_points.clone();
        if start_dir.is_some() && via.len() > 2 {
            via.remove(1);
        }
        if goal_dir.is_some() && via.len() > 2 {
            via.remove(via.len() - 2);
        }
        let fs = &self.base.cspace.free;
        let free = |p: Coord<f64>| fs.point_free(p);
        let (segs, bad) =
            crate::curve::round(&via, start_dir, goal_dir, self.omroc, self.base.cspace.scaling_width, gear, &free);
        r.poses = crate::curve::poses(&segs, self.pose_step);
        r.segments = segs;
        r.unrounded = bad;
    }
}
