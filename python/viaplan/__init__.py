"""viaplan: exact shortest paths among polygonal obstacles, along roads, and for car-like robots.

    >>> import viaplan
    >>> m = viaplan.Map(obstacles=[[(2, 2), (4, 2), (4, 4), (2, 4)]])
    >>> p = viaplan.Planner(m, planner="obstacle")
    >>> r = p.plan((0, 3), (6, 3))
    >>> r.status, round(r.length, 4)
    ('ok', 6.4721)

`Map(boundary=None, obstacles=[...], roads=None, vehicle=None)` takes rings as sequences of
`(x, y)`, numpy arrays of shape (N, 2), dicts of the map format (`{"circle": ...}`,
`{"polygon": [exterior, hole, ...]}`) or shapely geometries; `Map.from_file(path)` reads viaplan
JSON or GeoJSON. Bad maps raise `MapError` with the command line's messages.
`Planner(map, planner=..., **options)` prepares once; `plan(start, goal)` returns a `Result`
(never raises for a path that does not exist: see `status`); `plan_many(starts, goals)` plans in
parallel with the GIL released.
"""

from ._viaplan import Map, MapError, Planner, Result

STATUSES = (
    "ok",
    "start_not_free",
    "goal_not_free",
    "no_path",
    "start_heading_blocked",
    "goal_heading_unreachable",
    "curve_blocked",
)

__all__ = ["Map", "MapError", "Planner", "Result", "STATUSES"]
