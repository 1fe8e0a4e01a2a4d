"""Python objects to viaplan's JSON map document (what `viaplan.Map(...)` reads)."""

import json


def _points(obj):
    """A sequence of (x, y): lists, tuples, numpy arrays (N, 2), shapely rings and lines."""
    gi = getattr(obj, "__geo_interface__", None)
    if gi is not None:
        obj = gi["coordinates"]
    if hasattr(obj, "tolist"):
        obj = obj.tolist()
    return [[float(p[0]), float(p[1])] for p in obj]


def _obstacles(obj):
    """One obstacle as viaplan JSON values (a shapely MultiPolygon gives several)."""
    gi = getattr(obj, "__geo_interface__", None)
    if gi is not None:
        kind = gi.get("type")
        if kind == "Polygon":
            return [{"polygon": [_points(r) for r in gi["coordinates"]]}]
        if kind == "MultiPolygon":
            return [{"polygon": [_points(r) for r in poly]} for poly in gi["coordinates"]]
        if kind in ("LinearRing", "LineString"):
            return [_points(gi["coordinates"])]
        raise TypeError(f"an obstacle must be a polygon, got a {kind}")
    if isinstance(obj, dict):
        return [obj]
    return [_points(obj)]


def document(boundary=None, obstacles=None, roads=None, vehicle=None, queries=None):
    doc = {"format": "viaplan-map/1", "obstacles": []}
    if boundary is not None:
        gi = getattr(boundary, "__geo_interface__", None)
        if gi is not None and gi.get("type") == "Polygon":
            boundary = gi["coordinates"][0]
        doc["boundary"] = _points(boundary)
    for o in obstacles or []:
        doc["obstacles"].extend(_obstacles(o))
    if roads is not None:
        out = []
        for r in roads:
            if isinstance(r, dict):
                r = dict(r)
                r["points"] = _points(r["points"])
                out.append(r)
            else:
                out.append({"points": _points(r)})
        doc["roads"] = out
    if vehicle is not None:
        doc["vehicle"] = dict(vehicle)
    if queries is not None:
        doc["queries"] = [
            {"start": _points([s])[0], "goal": _points([g])[0]} for s, g in queries
        ]
    return json.dumps(doc)
