"""Per-call overhead of the Python package over the Rust planner, and plan_many throughput,
side by side with extremitypathfinder in the same Python on the same file (when installed).
Prints one JSON object. Run by `cargo xtask bench`."""

import json
import statistics
import sys
import time

import viaplan


def main(path):
    m = viaplan.Map.from_file(path)
    p = viaplan.Planner(m, planner="obstacle")
    queries = m.queries
    overhead, per_query = [], []
    for _ in range(20):
        for s, g in queries:
            t0 = time.perf_counter()
            r = p.plan(s, g)
            t = time.perf_counter() - t0
            overhead.append(t - r.seconds)
            per_query.append(t)
    starts = [s for s, _ in queries] * 20
    goals = [g for _, g in queries] * 20
    t0 = time.perf_counter()
    p.plan_many(starts, goals)
    many = time.perf_counter() - t0
    out = {
        "queries": len(queries),
        "python_call_overhead_median_s": statistics.median(overhead),
        "plan_median_s": statistics.median(per_query),
        "plan_many_per_s": len(starts) / many,
    }
    try:
        from extremitypathfinder import PolygonEnvironment

        env = json.load(open(path))
        boundary = env["boundary"]
        holes = env["obstacles"]

        def ccw(r):
            a = sum(r[i][0] * r[(i + 1) % len(r)][1] - r[(i + 1) % len(r)][0] * r[i][1] for i in range(len(r)))
            return r if a > 0 else r[::-1]

        pe = PolygonEnvironment()
        t0 = time.perf_counter()
        pe.store(ccw(boundary), [ccw(h)[::-1] for h in holes], validate=False)
        pe.prepare()
        out["extremitypathfinder_prepare_s"] = time.perf_counter() - t0
        times = []
        for s, g in queries:
            t0 = time.perf_counter()
            pe.find_shortest_path(s, g)
            times.append(time.perf_counter() - t0)
        out["extremitypathfinder_plan_median_s"] = statistics.median(times)
        out["extremitypathfinder_per_s"] = len(times) / sum(times)
    except ImportError:
        pass
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1])
