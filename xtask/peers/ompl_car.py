"""OMPL peer for car-like queries: Reeds-Shepp RRTConnect on a viaplan map (native JSON).

Runs every query of the map `--seeds` times (one seeded random stream) and prints one JSON object: the
median and p95 solve time, the path lengths (min, median, max), and how many paths clip an
obstacle between OMPL's own validity checks (found by re-checking the path every centimetre).
The footprint and the work space are the map's: a width x length rectangle reaching
`rear_overhang` (default half the length) behind the reference point, inside the boundary and
off every obstacle, checked with shapely. Direction `forward`/`reverse` cannot be imposed on a
Reeds-Shepp space, so every query is planned with both gears (as viaplan's `mixed`).

    python ompl_car.py MAP.json [--seeds 20] [--time 1.0]
"""

import argparse
import json
import math
import statistics
import sys
import time

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from shapely.geometry import Polygon
from shapely.prepared import prep


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("map")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--time", type=float, default=1.0)
    a = ap.parse_args()
    m = json.load(open(a.map))
    v = m["vehicle"]
    length, width, r = v["length"], v.get("width", 0.0), v["min_turning_radius"]
    rear = v.get("rear_overhang", length / 2)
    boundary = prep(Polygon(m["boundary"]))
    obstacles = [prep(Polygon(o)) for o in m["obstacles"]]

    def footprint(x, y, h):
        c, s = math.cos(h), math.sin(h)
        pts = [(u, w) for u, w in [(length - rear, width / 2), (-rear, width / 2), (-rear, -width / 2), (length - rear, -width / 2)]]
        return Polygon([(x + u * c - w * s, y + u * s + w * c) for u, w in pts])

    def free(x, y, h):
        f = footprint(x, y, h)
        return boundary.contains(f) and not any(o.intersects(f) for o in obstacles)

    xs = [p[0] for p in m["boundary"]]
    ys = [p[1] for p in m["boundary"]]
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(1)
    times, lengths, clipped, solved, runs = [], [], 0, 0, 0
    per_query = []
    for q in m["queries"]:
        q_times, q_lengths, q_clipped = [], [], 0
        for _ in range(a.seeds):
            space = ob.ReedsSheppStateSpace(r)
            b = ob.RealVectorBounds(2)
            b.setLow(0, min(xs)); b.setHigh(0, max(xs)); b.setLow(1, min(ys)); b.setHigh(1, max(ys))
            space.setBounds(b)
            ss = og.SimpleSetup(space)
            ss.setStateValidityChecker(lambda s: free(s.getX(), s.getY(), s.getYaw()))
            ss.getSpaceInformation().setStateValidityCheckingResolution(0.01)
            start, goal = space.allocState(), space.allocState()
            start.setX(q["start"][0]); start.setY(q["start"][1]); start.setYaw(math.radians(q.get("start_heading", 0)))
            goal.setX(q["goal"][0]); goal.setY(q["goal"][1]); goal.setYaw(math.radians(q.get("goal_heading", 0)))
            ss.setStartAndGoalStates(start, goal)
            ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
            runs += 1
            t = time.perf_counter()
            ss.solve(a.time)
            dt = time.perf_counter() - t
            if not ss.haveExactSolutionPath():
                continue
            solved += 1
            path = ss.getSolutionPath()
            q_times.append(dt)
            q_lengths.append(path.length())
            path.interpolate(max(2, int(path.length() / 0.01)))
            if not all(free(s.getX(), s.getY(), s.getYaw()) for s in path.getStates()):
                q_clipped += 1
        per_query.append({
            "solved": len(q_times),
            "median_s": statistics.median(q_times) if q_times else None,
            "length_min": min(q_lengths) if q_lengths else None,
            "length_max": max(q_lengths) if q_lengths else None,
            "clipped": q_clipped,
        })
        times += q_times
        lengths += q_lengths
        clipped += q_clipped
    times.sort()
    out = {
        "peer": "ompl " + getattr(__import__("ompl"), "__version__", "2"),
        "planner": "RRTConnect, ReedsSheppStateSpace",
        "runs": runs,
        "solved": solved,
        "query_median_s": statistics.median(times) if times else None,
        "query_p95_s": times[min(len(times) - 1, int(0.95 * len(times)))] if times else None,
        "length_min": min(lengths) if lengths else None,
        "length_median": statistics.median(lengths) if lengths else None,
        "length_max": max(lengths) if lengths else None,
        "clipped": clipped,
        "per_query": per_query,
    }
    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    main()
