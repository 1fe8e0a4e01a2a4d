use crate::{CarOptions, ObstacleOptions, PlanError, Planner, PreparedPlanner, RoadsOptions};
use viaplan_map::Map;

/// The planners this build knows, by the names the command line uses.
pub const PLANNERS: &[&str] = &["obstacle", "roads", "merged", "car"];

/// Settings for any planner, by planner.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlannerOptions {
    /// Settings of the obstacle planner.
    pub obstacle: ObstacleOptions,
    /// Settings of the roads planner.
    pub roads: RoadsOptions,
    /// Settings of the car-like planner.
    pub car: CarOptions,
}

/// Prepares the planner called `name` for `map`.
///
/// # Errors
/// [`PlanError::UnknownPlanner`] for a name not in [`PLANNERS`]; whatever preparing that
/// planner can fail with.
///
/// ```
/// let map = viaplan_map::Map::from_json_str(r#"{"obstacles": []}"#).unwrap();
/// let p = viaplan_planner::planner_by_name("obstacle", &map, &Default::default()).unwrap();
/// assert_eq!(p.name(), "obstacle");
/// assert!(viaplan_planner::planner_by_name("teleport", &map, &Default::default()).is_err());
/// ```
pub fn planner_by_name(name: &str, map: &Map, options: &PlannerOptions) -> Result<Box<dyn Planner>, PlanError> {
    Ok(Box::new(PreparedPlanner::new(name, map, options)?))
}
