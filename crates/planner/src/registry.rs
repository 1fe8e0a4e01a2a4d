use crate::{
    CarOptions, CarPlanner, MergedPlanner, ObstacleOptions, ObstaclePlanner, PlanError, Planner, RoadsOptions,
    RoadsPlanner,
};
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
    match name {
        "obstacle" => Ok(Box::new(ObstaclePlanner::new(map, &options.obstacle)?)),
        "roads" => Ok(Box::new(RoadsPlanner::new(map, &options.roads)?)),
        "merged" => Ok(Box::new(MergedPlanner::new(map, &options.obstacle, &options.roads)?)),
        "car" => Ok(Box::new(CarPlanner::with_options(map, &options.obstacle, options.car)?)),
        _ => Err(PlanError::UnknownPlanner { name: name.to_owned(), available: PLANNERS.join(", ") }),
    }
}
