//! `viaplan._viaplan`: the Rust side of the Python package. Maps are read with viaplan-map's
//! own reader (so bad maps get the command line's messages), planners are prepared once and
//! answer from any thread; `plan_many` plans in parallel with the GIL released.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rayon::prelude::*;
use viaplan_map::{Direction, Map as RustMap, Query};
use viaplan_planner::{Gear, PlanResult, Planner as RustPlanner, PlannerOptions, Prepared, Visibility};

pyo3::create_exception!(
    _viaplan,
    MapError,
    PyValueError,
    "A map that cannot be used; the message names every problem, as the command line does."
);

/// A validated map: obstacles, boundary, roads, vehicle, queries.
#[pyclass(name = "Map", module = "viaplan", frozen)]
struct PyMap {
    inner: RustMap,
}

#[pymethods]
impl PyMap {
    /// A map from Python objects (see the package docs): rings as sequences of `(x, y)`,
    /// numpy arrays of shape (N, 2), or anything with `__geo_interface__` (shapely).
    #[new]
    #[pyo3(signature = (boundary=None, obstacles=None, roads=None, vehicle=None, queries=None))]
    fn new(
        py: Python<'_>,
        boundary: Option<Bound<'_, PyAny>>,
        obstacles: Option<Bound<'_, PyAny>>,
        roads: Option<Bound<'_, PyAny>>,
        vehicle: Option<Bound<'_, PyAny>>,
        queries: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let doc: String = py
            .import("viaplan._convert")?
            .call_method1("document", (boundary, obstacles, roads, vehicle, queries))?
            .extract()?;
        Self::from_json(&doc)
    }

    /// Reads a map file (viaplan JSON or GeoJSON).
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<Self> {
        RustMap::from_path(&path).map(|inner| PyMap { inner }).map_err(|e| MapError::new_err(e.to_string()))
    }

    /// Reads a map from the text of a viaplan JSON or GeoJSON document.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        RustMap::from_json_str(text).map(|inner| PyMap { inner }).map_err(|e| MapError::new_err(e.to_string()))
    }

    /// The map as viaplan JSON text.
    fn to_json(&self) -> String {
        self.inner.to_json().to_string()
    }

    /// Number of obstacles.
    #[getter]
    fn obstacle_count(&self) -> usize {
        self.inner.obstacles.len()
    }

    /// Number of roads.
    #[getter]
    fn road_count(&self) -> usize {
        self.inner.roads.len()
    }

    /// The map's queries as `(start, goal)` pairs.
    #[getter]
    fn queries(&self) -> Vec<((f64, f64), (f64, f64))> {
        self.inner.queries.iter().map(|q| ((q.start.x, q.start.y), (q.goal.x, q.goal.y))).collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Map(obstacles={}, roads={}, boundary={}, vehicle={}, queries={})",
            self.inner.obstacles.len(),
            self.inner.roads.len(),
            self.inner.boundary.is_some(),
            self.inner.vehicle.is_some(),
            self.inner.queries.len()
        )
    }
}

/// One plan: status, length, weighted cost, via-points, legs; segments and poses for cars.
#[pyclass(name = "Result", module = "viaplan", frozen)]
struct PyResult_ {
    inner: PlanResult,
}

fn xy(c: geo::Coord<f64>) -> (f64, f64) {
    (c.x, c.y)
}

/// `[[x, y], ...]` as a numpy array of shape (N, 2) when numpy is installed, else a list.
fn points<'py>(py: Python<'py>, pts: &[geo::Coord<f64>]) -> PyResult<Bound<'py, PyAny>> {
    let list = PyList::new(
        py,
        pts.iter().map(|&c| PyTuple::new(py, [c.x, c.y]).map(Bound::into_any)).collect::<PyResult<Vec<_>>>()?,
    )?;
    match py.import("numpy") {
        Ok(np) => {
            let arr = np.call_method1("array", (list, "float64"))?;
            if pts.is_empty() { arr.call_method1("reshape", ((0, 2),)) } else { Ok(arr) }
        }
        Err(_) => Ok(list.into_any()),
    }
}

#[pymethods]
impl PyResult_ {
    /// `ok`, `start_not_free`, `goal_not_free`, `no_path`, and for cars
    /// `start_heading_blocked`, `goal_heading_unreachable`, `curve_blocked`.
    #[getter]
    fn status(&self) -> &'static str {
        self.inner.status.as_str()
    }

    /// A path was found.
    #[getter]
    fn ok(&self) -> bool {
        self.inner.status.as_str() == "ok"
    }

    /// Length of the path (for cars: the distance driven), or `None`.
    #[getter]
    fn length(&self) -> Option<f64> {
        self.inner.length
    }

    /// The cost searched (off-road legs weighted, reverse and cusps costed), or `None`.
    #[getter]
    fn cost(&self) -> Option<f64> {
        self.inner.cost
    }

    /// The via-points, start first, as an (N, 2) numpy array (a list without numpy).
    #[getter]
    fn via_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        points(py, &self.inner.via_points)
    }

    /// Road and off-road runs of road plans: dicts with `kind`, `length`, `via_points`.
    #[getter]
    fn legs<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .legs
            .iter()
            .map(|l| {
                let d = PyDict::new(py);
                d.set_item("kind", if l.kind == viaplan_planner::LegKind::Road { "road" } else { "off_road" })?;
                d.set_item("length", l.length)?;
                d.set_item("via_points", l.via_points.iter().map(|&c| xy(c)).collect::<Vec<_>>())?;
                Ok(d)
            })
            .collect()
    }

    /// Car plans: the driven pieces, dicts with `kind` (`line` or `arc`), `gear`, `start`,
    /// `end`, `length`, and for arcs `center`, `radius`, `turn`.
    #[getter]
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .segments
            .iter()
            .map(|s| {
                let d = PyDict::new(py);
                d.set_item("kind", s.kind)?;
                d.set_item("gear", gear(s.gear))?;
                d.set_item("start", xy(s.start))?;
                d.set_item("end", xy(s.end))?;
                d.set_item("length", s.length)?;
                d.set_item("center", s.center.map(xy))?;
                d.set_item("radius", s.radius)?;
                d.set_item("turn", s.turn)?;
                Ok(d)
            })
            .collect()
    }

    /// Car plans: `(x, y, heading_deg, gear)` every pose step.
    #[getter]
    fn poses(&self) -> Vec<(f64, f64, f64, &'static str)> {
        self.inner.poses.iter().map(|&(x, y, h, g)| (x, y, h, gear(g))).collect()
    }

    /// Car plans: where the gear changes.
    #[getter]
    fn cusps(&self) -> Vec<(f64, f64)> {
        self.inner.cusps.iter().map(|&c| xy(c)).collect()
    }

    /// Nodes the search expanded.
    #[getter]
    fn expanded(&self) -> usize {
        self.inner.expanded
    }

    /// Seconds the plan took.
    #[getter]
    fn seconds(&self) -> f64 {
        self.inner.seconds
    }

    /// A note on the result (for example when pruning made it not guaranteed optimal).
    #[getter]
    fn note(&self) -> Option<&'static str> {
        self.inner.note
    }

    fn __repr__(&self) -> String {
        match self.inner.length {
            Some(l) => format!(
                "Result(status='{}', length={l:.6}, cost={:.6}, via_points={})",
                self.inner.status.as_str(),
                self.inner.cost.unwrap_or(l),
                self.inner.via_points.len()
            ),
            None => format!("Result(status='{}')", self.inner.status.as_str()),
        }
    }
}

fn gear(g: Gear) -> &'static str {
    match g {
        Gear::Forward => "forward",
        Gear::Reverse => "reverse",
    }
}

/// A planner prepared once for a map; plans from any thread.
#[pyclass(name = "Planner", module = "viaplan", frozen)]
struct PyPlanner {
    inner: Prepared,
}

/// A `(x, y)` point from a tuple, list or array of two numbers.
fn point(v: &Bound<'_, PyAny>, what: &str) -> PyResult<geo::Coord<f64>> {
    if let Ok((x, y)) = v.extract::<(f64, f64)>() {
        return Ok(geo::Coord { x, y });
    }
    match v.extract::<Vec<f64>>() {
        Ok(c) if c.len() == 2 => Ok(geo::Coord { x: c[0], y: c[1] }),
        _ => Err(PyTypeError::new_err(format!("{what} must be a point (x, y), got {}", v.repr()?))),
    }
}

fn direction(d: &str) -> PyResult<Direction> {
    match d {
        "forward" => Ok(Direction::Forward),
        "reverse" => Ok(Direction::Reverse),
        "mixed" => Ok(Direction::Mixed),
        other => Err(PyValueError::new_err(format!("direction {other:?} is not forward, reverse or mixed"))),
    }
}

#[pymethods]
impl PyPlanner {
    /// Prepares `planner` (`obstacle`, `roads`, `merged` or `car`; `None`: car for a steered
    /// vehicle with a turning radius, merged for a map with roads, else obstacle) for `map`.
    #[new]
    #[pyo3(signature = (map, planner=None, **options))]
    fn new(
        py: Python<'_>,
        map: &PyMap,
        planner: Option<String>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut o = PlannerOptions::default();
        if let Some(opts) = options {
            for (k, v) in opts.iter() {
                let key: String = k.extract()?;
                let num = || v.extract::<f64>();
                match key.as_str() {
                    "off_road_factor" => o.roads.off_road_factor = num()?,
                    "scaling_width" => {
                        let rs: Option<f64> = v.extract()?;
                        o.obstacle.scaling_width = rs;
                        o.roads.scaling_width = rs;
                    }
                    "max_off_road_leg" => o.roads.max_off_road_leg = v.extract()?,
                    "node_joins" => o.roads.node_joins = v.extract()?,
                    "critical_angle" => o.obstacle.critical_angle = v.extract()?,
                    "leave_obstacles" => o.obstacle.leave_obstacles = v.extract()?,
                    "memory_limit" => o.obstacle.memory_limit = v.extract()?,
                    "index" => {
                        o.obstacle.index = v.extract()?;
                        if o.obstacle.index {
                            o.obstacle.visibility = Visibility::Precomputed;
                        }
                    }
                    "index_memory" => o.obstacle.index_memory = v.extract()?,
                    "visibility" => {
                        o.obstacle.visibility = match v.extract::<String>()?.as_str() {
                            "auto" => Visibility::Auto,
                            "precomputed" => Visibility::Precomputed,
                            "on_demand" | "on-demand" => Visibility::OnDemand,
                            other => {
                                return Err(PyValueError::new_err(format!(
                                    "visibility {other:?} is not auto, precomputed or on_demand"
                                )));
                            }
                        }
                    }
                    "pose_step" => o.car.pose_step = num()?,
                    "cusp_cost" => o.car.cusp_cost = num()?,
                    "reverse_factor" => o.car.reverse_factor = num()?,
                    other => return Err(PyTypeError::new_err(format!("unknown planner option {other:?}"))),
                }
            }
        }
        let m = &map.inner;
        let name = planner.unwrap_or_else(|| {
            let steered = m
                .vehicle
                .is_some_and(|v| v.kind == viaplan_map::VehicleKind::Steered && v.min_turning_radius.is_some());
            if steered {
                "car".into()
            } else if m.roads.is_empty() {
                "obstacle".into()
            } else {
                "merged".into()
            }
        });
        let inner = py.detach(|| Prepared::new(m.clone(), &name, &o)).map_err(|e| MapError::new_err(e.to_string()))?;
        Ok(PyPlanner { inner })
    }

    /// The planner's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.inner.planner.name()
    }

    /// Seconds the preparation took.
    #[getter]
    fn prepare_seconds(&self) -> f64 {
        self.inner.planner.scene().prepare_seconds
    }

    /// Plans one query. Never raises for a path that does not exist: see `Result.status`.
    #[pyo3(signature = (start, goal, start_heading=None, goal_heading=None, direction="forward"))]
    fn plan(
        &self,
        start: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
        start_heading: Option<f64>,
        goal_heading: Option<f64>,
        direction: &str,
    ) -> PyResult<PyResult_> {
        let (s, g) = (point(start, "start")?, point(goal, "goal")?);
        let q = Query { start: s, goal: g, start_heading, goal_heading, direction: self::direction(direction)? };
        Ok(PyResult_ { inner: self.inner.planner.plan(&q) })
    }

    /// Plans every `starts[i]` to `goals[i]` in parallel (all cores, the GIL released), in order.
    #[pyo3(signature = (starts, goals, direction="forward"))]
    fn plan_many(
        &self,
        py: Python<'_>,
        starts: Vec<Vec<f64>>,
        goals: Vec<Vec<f64>>,
        direction: &str,
    ) -> PyResult<Vec<PyResult_>> {
        if starts.len() != goals.len() {
            return Err(PyValueError::new_err(format!("{} starts but {} goals", starts.len(), goals.len())));
        }
        let d = self::direction(direction)?;
        let mut queries = Vec::with_capacity(starts.len());
        for (i, (s, g)) in starts.iter().zip(&goals).enumerate() {
            if s.len() != 2 || g.len() != 2 {
                return Err(PyTypeError::new_err(format!("query {i}: starts and goals must be (N, 2)")));
            }
            let mut q = Query::new([s[0], s[1]], [g[0], g[1]]);
            q.direction = d;
            queries.push(q);
        }
        let planner = &self.inner.planner;
        let results: Vec<PlanResult> = py.detach(|| queries.par_iter().map(|q| planner.plan(q)).collect());
        Ok(results.into_iter().map(|inner| PyResult_ { inner }).collect())
    }

    /// Distances from every source to every target (one search per source serving all
    /// targets, rows in parallel with the GIL released): `(lengths, costs)`, each a list of
    /// rows with `None` where there is no path.
    fn matrix(
        &self,
        py: Python<'_>,
        sources: Vec<Vec<f64>>,
        targets: Vec<Vec<f64>>,
    ) -> PyResult<(Vec<Vec<Option<f64>>>, Vec<Vec<Option<f64>>>)> {
        let pts = |v: &[Vec<f64>], what: &str| -> PyResult<Vec<geo::Coord<f64>>> {
            v.iter()
                .enumerate()
                .map(|(i, p)| match p.as_slice() {
                    [x, y] => Ok(geo::Coord { x: *x, y: *y }),
                    _ => Err(PyTypeError::new_err(format!("{what} {i}: expected a point (x, y)"))),
                })
                .collect()
        };
        let (s, t) = (pts(&sources, "source")?, pts(&targets, "target")?);
        let planner = &self.inner.planner;
        let m = py.detach(|| planner.matrix(&s, &t));
        let lengths = m.iter().map(|r| r.iter().map(|e| e.map(|x| x.0)).collect()).collect();
        let costs = m.iter().map(|r| r.iter().map(|e| e.map(|x| x.1)).collect()).collect();
        Ok((lengths, costs))
    }

    /// Saves the prepared planner and its map to `path` (a `.vpp` file, versioned and
    /// checksummed), for `Planner.load`.
    fn save(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        py.detach(|| self.inner.write(&path)).map_err(|e| MapError::new_err(e.to_string()))
    }

    /// Loads a planner saved by `Planner.save` or `viaplan prepare`, without preparing again.
    /// A truncated, damaged, foreign or other-version file raises `MapError` saying which.
    #[staticmethod]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let inner = py.detach(|| Prepared::read(&path)).map_err(|e| MapError::new_err(e.to_string()))?;
        Ok(PyPlanner { inner })
    }

    /// The map the planner was prepared for.
    #[getter]
    fn map(&self) -> PyMap {
        PyMap { inner: self.inner.map.clone() }
    }

    fn __repr__(&self) -> String {
        format!(
            "Planner('{}', prepared in {:.3} s)",
            self.inner.planner.name(),
            self.inner.planner.scene().prepare_seconds
        )
    }
}

#[pymodule]
fn _viaplan(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyMap>()?;
    m.add_class::<PyPlanner>()?;
    m.add_class::<PyResult_>()?;
    m.add("MapError", m.py().get_type::<MapError>())?;
    Ok(())
}
