use crate::{PlanResult, Scene};
use geo::Coord;
use rayon::prelude::*;
use viaplan_map::Query;

/// The targets of a distance matrix, prepared once (see [`Planner::matrix_targets`]).
#[derive(Debug, Clone, Default)]
pub struct MatrixTargets {
    /// The target points.
    pub points: Vec<Coord<f64>>,
    /// Per path node, the targets it sees along a tangent and the leg to each (obstacle
    /// planner; empty otherwise).
    pub seen: Vec<Vec<(u32, f64)>>,
    /// Per target, its joins to the roads (roads planner; empty otherwise).
    pub(crate) roads: std::sync::Arc<Vec<crate::roads_matrix::RoadTarget>>,
}

/// A path planner prepared for one map: build it once, then answer any number of queries from
/// `&self`, in parallel if you like. Object safe: pick one at run time as `Box<dyn Planner>`
/// (see [`crate::planner_by_name`]).
///
/// Every planner answers through the same search (`viaplan-search`'s A* over a query-local
/// view of its prepared graph): the start and goal become temporary nodes of that query only,
/// and the prepared graph is never changed.
///
/// # Examples
/// ```
/// use viaplan_map::{Map, Query};
/// use viaplan_planner::{ObstaclePlanner, Planner, Status};
///
/// let map = Map::from_json_str(r#"{"boundary": [[0,0],[10,0],[10,10],[0,10]],
///                                  "obstacles": [[[4,4],[6,4],[6,6],[4,6]]]}"#).unwrap();
/// let planner: Box<dyn Planner> = Box::new(ObstaclePlanner::new(&map, &Default::default()).unwrap());
/// let r = planner.plan(&Query::new([1.0, 5.0], [9.0, 5.0]));
/// assert_eq!(r.status, Status::Ok);
/// assert!((r.length.unwrap() - (2.0 * 10f64.sqrt() + 2.0)).abs() < 1e-12);
/// let all = planner.plan_all(&[Query::new([1.0, 1.0], [9.0, 9.0]), Query::new([5.0, 5.0], [1.0, 1.0])]);
/// assert_eq!(all[1].status, Status::StartNotFree);
/// ```
pub trait Planner: Send + Sync {
    /// The planner's name as the command line spells it (`obstacle`, ...).
    fn name(&self) -> &'static str;

    /// Plans one query.
    fn plan(&self, query: &Query) -> PlanResult;

    /// Plans many queries in parallel; results in query order, identical to planning each alone.
    fn plan_all(&self, queries: &[Query]) -> Vec<PlanResult> {
        queries.par_iter().map(|q| self.plan(q)).collect()
    }

    /// What the planner prepared, for pictures and statistics.
    fn scene(&self) -> Scene<'_>;

    /// One row of a distance matrix: from `source` to every target, `(length, cost)` of the
    /// plan, `None` where there is none. The default plans each pair; planners that can serve
    /// all targets from one search (the obstacle planner) do so, with the same answers.
    fn matrix_row(&self, source: Coord<f64>, targets: &MatrixTargets) -> Vec<Option<(f64, f64)>> {
        plan_pairs(self, source, &targets.points)
    }

    /// What [`Planner::matrix_row`] needs of the targets, found once for all rows (the obstacle
    /// planner: which path nodes each target sees).
    fn matrix_targets(&self, targets: &[Coord<f64>]) -> MatrixTargets {
        MatrixTargets { points: targets.to_vec(), ..Default::default() }
    }

    /// The whole matrix, rows in parallel (rayon); each row from one search where the planner
    /// can. Row `i` is `sources[i]`.
    ///
    /// ```
    /// use viaplan_map::Map;
    /// use viaplan_planner::planner_by_name;
    /// use geo::coord;
    /// let map = Map::from_json_str(r#"{"obstacles": [[[2, 2], [4, 2], [4, 4], [2, 4]]]}"#).unwrap();
    /// let p = planner_by_name("obstacle", &map, &Default::default()).unwrap();
    /// let m = p.matrix(&[coord! {x: 0., y: 3.}], &[coord! {x: 6., y: 3.}, coord! {x: 3., y: 3.}]);
    /// assert!((m[0][0].unwrap().0 - 6.472135955).abs() < 1e-9);
    /// assert_eq!(m[0][1], None); // inside the obstacle
    /// ```
    fn matrix(&self, sources: &[Coord<f64>], targets: &[Coord<f64>]) -> Vec<Vec<Option<(f64, f64)>>> {
        let t = self.matrix_targets(targets);
        sources.par_iter().map(|&s| self.matrix_row(s, &t)).collect()
    }
}

/// A matrix row by planning each pair: `(length, cost)` from `source` to every target.
pub(crate) fn plan_pairs<P: Planner + ?Sized>(
    planner: &P,
    source: Coord<f64>,
    targets: &[Coord<f64>],
) -> Vec<Option<(f64, f64)>> {
    targets
        .iter()
        .map(|&t| {
            let r = planner.plan(&Query::new([source.x, source.y], [t.x, t.y]));
            r.length.map(|l| (l, r.cost.unwrap_or(l)))
        })
        .collect()
}
