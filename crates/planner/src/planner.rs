use crate::{PlanResult, Scene};
use rayon::prelude::*;
use viaplan_map::Query;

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
}
