//! Car-like robots (Rankin & Crane, "Pseudo-Obstacles"): headings at the start and the goal are
//! enforced by query-local pseudo-obstacles; the via-point path they give is then driven with
//! turns of the minimum radius, forward, in reverse or changing gear, with the footprint checked.

use crate::drive::{DriveSetup, Gears, cusps, drive, poses, segments};
use crate::overlay::Overlay;
use crate::{Gear, ObstacleOptions, ObstaclePlanner, PlanError, PlanResult, Planner, Scene, Status};
use geo::{Coord, Polygon};
use std::f64::consts::PI;
use std::time::Instant;
use viaplan_geom::{Footprint, FootprintChecker, FreeSpace, Pose};
use viaplan_map::{Direction, Map, Query, VehicleKind};

/// The car-like planner, in two steps that both run on the shared A*.
///
/// **Guide** (the paper's method). At the start A, moving along direction u (the heading, or its
/// opposite in reverse), a solid rectangle EFGH lies behind A: its side EH (4 omroc long) passes
/// through A square to u and it reaches 2 omroc back. The search starts from D just ahead of A,
/// so the path leaves along the heading and can only turn back around E or H, as a car on its
/// turning circle would. At the goal B the same "one-car garage", rotated 180 degrees, lies
/// ahead of B; the search ends at C just before B, so the last leg arrives along the goal
/// heading. A reverse query rotates both by 180 degrees. The garages are laid over the prepared
/// obstacle planner for that query only; nothing is rebuilt. Mixed-gear queries use no garages.
///
/// **Drive.** Poses along the guide (every omroc on its legs; at its corners facing the leg
/// before, the bisector and the leg after, and pushed out of the corner; on the straight lines
/// out of the start and into the goal along their headings) are joined by Dubins curves of one
/// gear, or by Reeds-Shepp curves when the gear may change. The A* picks the
/// cheapest chain; each curve is a lazy edge whose footprint sweep is checked, continuously and
/// against the original obstacles and boundary, only when the search would use it. Its
/// heuristic is the obstacle-free Dubins or Reeds-Shepp distance. A change of gear costs
/// [`CarOptions::cusp_cost`] turning radii and reverse driving may cost more per metre. The plan is deterministic; its length is the shortest over the
/// poses tried, not over all curves.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct CarPlanner {
    base: ObstaclePlanner,
    omroc: f64,
    options: CarOptions,
    checker: FootprintChecker,
}

/// The default cost of one change of gear, in turning radii of driving.
pub const CUSP_COST: f64 = 1.0;

/// Settings of the car-like planner.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CarOptions {
    /// Sample poses every this many map units ([`POSE_STEP`]).
    pub pose_step: f64,
    /// What a change of gear costs, in turning radii of driving ([`CUSP_COST`]).
    pub cusp_cost: f64,
    /// Reverse driving costs its length times this (at least 1; default 1).
    pub reverse_factor: f64,
}

impl Default for CarOptions {
    fn default() -> Self {
        CarOptions { pose_step: POSE_STEP, cusp_cost: CUSP_COST, reverse_factor: 1.0 }
    }
}

impl CarPlanner {
    /// Prepares the obstacle planner for the map's steered vehicle.
    ///
    /// # Errors
    /// [`PlanError::Unsupported`] without a steered vehicle with `min_turning_radius`.
    pub fn new(map: &Map, options: &ObstacleOptions) -> Result<Self, PlanError> {
        Self::with_options(map, options, CarOptions::default())
    }

    /// As [`CarPlanner::new`], with car settings.
    ///
    /// # Errors
    /// As [`CarPlanner::new`], and [`PlanError::Unsupported`] for a pose step that is not
    /// positive, a negative cusp cost or a reverse factor below 1 (which would make the search's
    /// heuristic overestimate).
    pub fn with_options(map: &Map, options: &ObstacleOptions, car: CarOptions) -> Result<Self, PlanError> {
        let bad = |reason: String| PlanError::Unsupported { planner: "car", reason };
        if !(car.pose_step.is_finite() && car.pose_step > 0.0) {
            return Err(bad(format!("the pose step must be positive, not {}", car.pose_step)));
        }
        if !(car.cusp_cost.is_finite() && car.cusp_cost >= 0.0) {
            return Err(bad(format!("the cusp cost must be 0 or more, not {}", car.cusp_cost)));
        }
        if !(car.reverse_factor.is_finite() && car.reverse_factor >= 1.0) {
            return Err(bad(format!("the reverse factor must be 1 or more, not {}", car.reverse_factor)));
        }
        let (vehicle, omroc) = match map.vehicle {
            Some(v) if v.kind == VehicleKind::Steered => v.min_turning_radius.map(|r| (v, r)),
            _ => None,
        }
        .ok_or_else(|| PlanError::Unsupported {
            planner: "car",
            reason: "the map needs a vehicle of kind \"steered\" with min_turning_radius".into(),
        })?;
        let originals: Vec<Polygon<f64>> = map.obstacles.iter().map(|o| o.polygon.clone()).collect();
        let footprint = Footprint { length: vehicle.length, width: vehicle.width, rear: vehicle.rear() };
        let checker = FootprintChecker::new(&originals, map.boundary.as_ref(), footprint);
        Ok(CarPlanner { base: ObstaclePlanner::new(map, options)?, omroc, options: car, checker })
    }

    /// The car settings it was prepared with.
    pub fn options(&self) -> CarOptions {
        self.options
    }
}

impl CarPlanner {
    /// The paper's guide: from D to C with the garages laid over the prepared planner for this
    /// query only; its statuses say which heading failed. `None` when one end lies in the other
    /// end's garage (start and goal close together): the garages then say nothing about the
    /// headings.
    fn garage_guide(
        &self,
        query: &Query,
        pseudo: &[Vec<Coord<f64>>],
        d: Coord<f64>,
        c: Coord<f64>,
    ) -> Option<PlanResult> {
        let b = query.goal;
        let overlay = Overlay::new(pseudo);
        if overlay.inside(d) || overlay.inside(c) {
            return None;
        }
        let inner = self.base.plan_with(&Query::new([d.x, d.y], [c.x, c.y]), &overlay);
        let status = match inner.status {
            Status::Ok => Status::Ok,
            Status::StartNotFree => Status::StartHeadingBlocked,
            Status::GoalNotFree => Status::GoalHeadingUnreachable,
            // Reachable without the goal's garage: it is the heading that cannot be achieved.
            _ if query.goal_heading.is_some()
                && self
                    .base
                    .plan_with(&Query::new([d.x, d.y], [b.x, b.y]), &Overlay::new(&pseudo[..pseudo.len() - 1]))
                    .status
                    == Status::Ok =>
            {
                Status::GoalHeadingUnreachable
            }
            other => other,
        };
        Some(PlanResult { status, ..inner })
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

impl Planner for CarPlanner {
    fn name(&self) -> &'static str {
        "car"
    }

    fn plan(&self, query: &Query) -> PlanResult {
        let t0 = Instant::now();
        let gears = match query.direction {
            Direction::Forward => Gears::Forward,
            Direction::Reverse => Gears::Reverse,
            Direction::Mixed => Gears::Mixed,
        };
        let sign = if gears == Gears::Reverse { -1.0 } else { 1.0 };
        let failed = |status, expanded| PlanResult::failed(status, expanded, t0.elapsed().as_secs_f64());
        let cs = &self.base.cspace;
        let fs = &cs.free;
        let (a, b) = (query.start, query.goal);
        if !fs.point_free(a) {
            return failed(Status::StartNotFree, 0);
        }
        if !fs.point_free(b) {
            return failed(Status::GoalNotFree, 0);
        }
        // The guide: the shortest via-point path, through the garages for one-gear plans.
        let step = 1e-3 * self.omroc;
        let mut pseudo: Vec<Vec<Coord<f64>>> = Vec::new();
        let (mut d, mut c) = (a, b);
        if gears != Gears::Mixed {
            if let Some(h) = query.start_heading {
                let u = heading(h) * sign;
                d = a + u * step;
                if !free_leg(fs, a, d) {
                    return failed(Status::StartHeadingBlocked, 0);
                }
                pseudo.push(garage(a, u * -1.0, self.omroc));
            }
            if let Some(h) = query.goal_heading {
                let v = heading(h) * sign;
                c = b - v * step;
                if !free_leg(fs, c, b) {
                    return failed(Status::GoalHeadingUnreachable, 0);
                }
                pseudo.push(garage(b, v, self.omroc));
            }
        }
        // Already there, facing the right way: nothing to drive.
        let same_heading = match (query.start_heading, query.goal_heading) {
            (Some(h0), Some(h1)) => (h1 - h0).rem_euclid(360.0) == 0.0,
            _ => true,
        };
        if a == b && same_heading {
            let h = query.start_heading.or(query.goal_heading).unwrap_or(0.0).to_radians();
            if !self.checker.pose_clear(Pose::new(a.x, a.y, h)) {
                return failed(Status::StartNotFree, 0);
            }
            let mut r = PlanResult::found(vec![a, b], 0.0, vec![], 0, 0.0);
            r.length = Some(0.0);
            let gear = if gears == Gears::Reverse { Gear::Reverse } else { Gear::Forward };
            r.poses = vec![(a.x, a.y, h.to_degrees().rem_euclid(360.0), gear)];
            r.seconds = t0.elapsed().as_secs_f64();
            return r;
        }
        let setup = DriveSetup {
            radius: self.omroc,
            gears,
            cusp_cost: self.options.cusp_cost * self.omroc,
            reverse_factor: self.options.reverse_factor,
        };
        // The garage guide first; if it fails, or cannot be driven, the plain shortest path as a
        // guide (the drive meets the headings itself; garages that overlap each other or the other
        // end would otherwise refuse a start and goal a few metres apart). The first failure is
        // the one reported.
        let garaged = if pseudo.is_empty() { None } else { self.garage_guide(query, &pseudo, d, c) };
        let plain = std::iter::once_with(|| self.base.plan(&Query::new([a.x, a.y], [b.x, b.y])));
        let mut expanded = 0;
        let mut first_failure: Option<PlanResult> = None;
        let mut driven: Option<Vec<Coord<f64>>> = None;
        for inner in garaged.into_iter().chain(plain) {
            expanded += inner.expanded;
            if inner.status != Status::Ok {
                first_failure.get_or_insert_with(|| failed(inner.status, 0));
                continue;
            }
            // The guide from A to B; the tiny legs A-D and C-B only marked the headings.
            let mut via = vec![a];
            via.extend(inner.via_points.iter().copied().filter(|&p| p != a && p != d && p != c && p != b));
            via.push(b);
            if driven.as_ref() == Some(&via) {
                continue; // the same guide as the one that could not be driven
            }
            // Without a heading, the vehicle faces along the guide's first or last leg.
            let facing = |h: Option<f64>, p: Coord<f64>, q: Coord<f64>| {
                h.map_or_else(|| (q.y - p.y).atan2(q.x - p.x) + if sign < 0.0 { PI } else { 0.0 }, f64::to_radians)
            };
            let n = via.len();
            let start = Pose::new(a.x, a.y, facing(query.start_heading, via[0], via[1]));
            let goal = Pose::new(b.x, b.y, facing(query.goal_heading, via[n - 2], via[n - 1]));
            if !self.checker.pose_clear(start) {
                return failed(Status::StartNotFree, expanded);
            }
            if !self.checker.pose_clear(goal) {
                return failed(Status::GoalNotFree, expanded);
            }
            match drive(&via, start, goal, &setup, &self.checker) {
                Ok(found) => {
                    let segs = segments(&found.legs, goal);
                    let length = segs.iter().map(|s| s.length).sum();
                    let mut r = PlanResult::found(via, found.cost, vec![], expanded + found.expanded, 0.0);
                    r.length = Some(length);
                    r.poses = poses(&found.legs, goal, self.options.pose_step);
                    r.cusps = cusps(&segs);
                    r.segments = segs;
                    r.pseudo_obstacles = pseudo;
                    r.seconds = t0.elapsed().as_secs_f64();
                    return r;
                }
                Err(stuck) => {
                    expanded += stuck.expanded;
                    first_failure.get_or_insert_with(|| {
                        let mut r = failed(Status::CurveBlocked, 0);
                        r.via_points = via.clone();
                        r.blocked_at = Some(stuck.at);
                        r
                    });
                    driven = Some(via);
                }
            }
        }
        let mut r = first_failure.unwrap_or_else(|| failed(Status::NoPath, 0));
        r.expanded = expanded;
        r.pseudo_obstacles = pseudo;
        r.seconds = t0.elapsed().as_secs_f64();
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
