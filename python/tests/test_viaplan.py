"""The Python package against the Rust planner: statuses, inputs, errors, parallel plans."""

import doctest
import glob
import json
import math
import os
import subprocess
import time

import numpy as np
import pytest

import viaplan

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
FIXTURES = os.path.join(ROOT, "fixtures")

STREET = {
    "boundary": [[-20, 0], [30, 0], [30, 12], [-20, 12]],
    "obstacles": [[[0, 0], [4.5, 0], [4.5, 1.8], [0, 1.8]], [[13.5, 0], [18, 0], [18, 1.8], [13.5, 1.8]]],
    "vehicle": {"kind": "steered", "width": 1.8, "length": 4.0, "min_turning_radius": 2.0,
                "scaling_width": 1.0, "rear_overhang": 0.8},
}


def test_the_package_docstring_example():
    failures, tried = doctest.testmod(viaplan, verbose=False)
    assert tried > 0 and failures == 0


def test_the_readme_example():
    m = viaplan.Map(obstacles=[[(2, 2), (4, 2), (4, 4), (2, 4)]])
    p = viaplan.Planner(m, planner="obstacle")
    r = p.plan((0, 3), (6, 3))
    assert r.status == "ok" and r.ok
    assert math.isclose(r.length, 2 * math.hypot(2, 1) + 2, rel_tol=1e-12)
    assert r.via_points.shape == (4, 2)
    assert repr(r).startswith("Result(status='ok', length=6.47")
    assert "Planner('obstacle'" in repr(p) and "Map(obstacles=1" in repr(m)


def test_every_plain_status():
    walled = viaplan.Map(
        boundary=[(0, 0), (10, 0), (10, 10), (0, 10)],
        obstacles=[[(2, 2), (4, 2), (4, 4), (2, 4)], [(6, 0), (7, 0), (7, 10), (6, 10)]],
    )
    p = viaplan.Planner(walled)
    assert p.name == "obstacle"
    assert p.plan((1, 1), (5, 5)).status == "ok"
    assert p.plan((3, 3), (5, 5)).status == "start_not_free"
    assert p.plan((1, 1), (3, 3)).status == "goal_not_free"
    r = p.plan((1, 1), (9, 5))
    assert r.status == "no_path" and r.length is None and len(r.via_points) == 0
    assert set(viaplan.STATUSES) >= {"ok", "start_not_free", "goal_not_free", "no_path"}


def test_every_car_status():
    p = viaplan.Planner(viaplan.Map.from_json(json.dumps(STREET)))
    assert p.name == "car"
    r = p.plan((-5, 2), (20, 6), start_heading=0, goal_heading=0)
    assert r.status == "ok" and r.segments and r.poses and r.poses[0][3] == "forward"
    assert p.plan((-1, 1), (20, 6), start_heading=0, goal_heading=0).status == "start_heading_blocked"
    assert p.plan((-12, 6), (2, 2.8001), start_heading=0, goal_heading=90).status == "goal_heading_unreachable"
    r = p.plan((-12, 6), (7.8, 1.1), start_heading=0, goal_heading=0)
    assert r.status == "curve_blocked"
    parked = p.plan((-12, 6), (7.8, 1.1), start_heading=0, goal_heading=0, direction="mixed")
    assert parked.status == "ok" and parked.cusps


def cli():
    for build in ("release", "debug"):
        exe = os.path.join(ROOT, "target", build, "viaplan")
        if os.path.exists(exe):
            return exe
    pytest.skip("the viaplan command line is not built")


@pytest.mark.parametrize("path", sorted(glob.glob(os.path.join(FIXTURES, "edge", "*.json"))))
def test_the_edge_cases_answer_as_the_command_line(path):
    out = subprocess.run([cli(), "plan", path], capture_output=True, text=True, check=True)
    want = json.loads(out.stdout)["results"]
    m = viaplan.Map.from_file(path)
    p = viaplan.Planner(m, planner="obstacle")
    for (s, g), w in zip(m.queries, want):
        r = p.plan(s, g)
        assert r.status == w["status"], path
        if w["length"] is None:
            assert r.length is None
        else:
            assert math.isclose(r.length, w["length"], rel_tol=1e-12), path
            assert np.allclose(r.via_points, np.array(w["via_points"]))


def test_numpy_list_tuple_dict_and_geo_interface_inputs_make_the_same_map():
    ring = [(2.0, 2.0), (4.0, 2.0), (4.0, 4.0), (2.0, 4.0)]

    class Shape:  # what shapely offers: __geo_interface__
        __geo_interface__ = {"type": "Polygon", "coordinates": [ring + [ring[0]]]}

    maps = [
        viaplan.Map(obstacles=[ring]),
        viaplan.Map(obstacles=[np.array(ring)]),
        viaplan.Map(obstacles=[[list(p) for p in ring]]),
        viaplan.Map(obstacles=[{"polygon": [ring]}]),
        viaplan.Map(obstacles=[Shape()]),
    ]
    lengths = {round(viaplan.Planner(m).plan(np.array([0.0, 3.0]), [6, 3]).length, 12) for m in maps}
    assert len(lengths) == 1
    assert viaplan.Map(obstacles=[{"circle": {"center": [3, 3], "radius": 1}}]).obstacle_count == 1


def test_bad_input_raises_clear_errors():
    with pytest.raises(viaplan.MapError, match=r"obstacle 0: is self-intersecting: edge 0 and edge 2 meet near \(2, 2\)"):
        viaplan.Map(obstacles=[[(0, 0), (4, 4), (4, 0), (0, 4)]])
    with pytest.raises(viaplan.MapError, match="missing.json"):
        viaplan.Map.from_file("missing.json")
    m = viaplan.Map(obstacles=[])
    with pytest.raises(viaplan.MapError, match="unknown planner"):
        viaplan.Planner(m, planner="teleport")
    with pytest.raises(viaplan.MapError, match="no roads"):
        viaplan.Planner(m, planner="roads")
    with pytest.raises(TypeError, match="unknown planner option"):
        viaplan.Planner(m, speed=3)
    p = viaplan.Planner(m)
    with pytest.raises(TypeError, match="start must be a point"):
        p.plan((1, 2, 3), (0, 0))
    with pytest.raises(ValueError, match="direction"):
        p.plan((1, 2), (0, 0), direction="sideways")
    with pytest.raises(ValueError, match="starts but"):
        p.plan_many([[0, 0]], [[1, 1], [2, 2]])


def v1000():
    m = viaplan.Map.from_file(os.path.join(FIXTURES, "bench", "v1000.json"))
    return m, viaplan.Planner(m, planner="obstacle")


def test_plan_many_equals_single_plans():
    m, p = v1000()
    starts = np.array([s for s, _ in m.queries])
    goals = [list(g) for _, g in m.queries]
    many = p.plan_many(starts, goals)
    assert len(many) == len(m.queries)
    for (s, g), r in zip(m.queries, many):
        one = p.plan(s, g)
        assert (one.status, one.length) == (r.status, r.length)
        assert np.array_equal(one.via_points, r.via_points)


def test_a_thousand_plans_run_on_more_than_one_core():
    if (os.cpu_count() or 1) < 2:
        pytest.skip("one core")
    m = viaplan.Map.from_file(os.path.join(FIXTURES, "bench", "v10000.json"))
    p = viaplan.Planner(m, planner="obstacle", visibility="on_demand")
    rng = np.random.default_rng(7)
    pts = np.array([s for s, _ in m.queries] + [g for _, g in m.queries])
    starts = pts[rng.integers(0, len(pts), 1000)]
    goals = pts[rng.integers(0, len(pts), 1000)]
    wall0, cpu0 = time.perf_counter(), time.process_time()
    results = p.plan_many(starts, goals)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    assert len(results) == 1000 and sum(r.ok for r in results) > 900
    # CPU time across threads well above the wall time: more than one core was busy.
    assert cpu > 1.3 * wall, f"cpu {cpu:.3f} s, wall {wall:.3f} s"


def test_matrix_equals_single_plans():
    m, p = v1000()
    starts = np.array([s for s, _ in m.queries[:12]])
    goals = [list(g) for _, g in m.queries[:9]] + [[-1e9, 0.0]]
    lengths, costs = p.matrix(starts, goals)
    assert len(lengths) == 12 and all(len(row) == 10 for row in lengths)
    for i, s in enumerate(starts):
        for j, g in enumerate(goals):
            one = p.plan(s, g)
            if one.length is None:
                assert lengths[i][j] is None
            else:
                assert math.isclose(lengths[i][j], one.length, rel_tol=1e-9)
                assert math.isclose(costs[i][j], one.cost, rel_tol=1e-9)


def test_a_saved_planner_loads_and_answers_the_same(tmp_path):
    m, p = v1000()
    path = tmp_path / "v1000.vpp"
    p.save(str(path))
    q = viaplan.Planner.load(path)
    assert q.name == "obstacle" and len(q.map.queries) == len(m.queries)
    for s, g in m.queries[:20]:
        a, b = p.plan(s, g), q.plan(s, g)
        assert (a.status, a.length) == (b.status, b.length)
        assert np.array_equal(a.via_points, b.via_points)
    data = path.read_bytes()
    (tmp_path / "cut.vpp").write_bytes(data[: len(data) // 2])
    with pytest.raises(viaplan.MapError, match="truncated"):
        viaplan.Planner.load(tmp_path / "cut.vpp")
    bad = bytearray(data)
    bad[len(bad) // 2] ^= 0x40
    (tmp_path / "bad.vpp").write_bytes(bytes(bad))
    with pytest.raises(viaplan.MapError, match="damaged"):
        viaplan.Planner.load(tmp_path / "bad.vpp")
    with pytest.raises(viaplan.MapError, match="not a viaplan prepared file"):
        viaplan.Planner.load(os.path.join(FIXTURES, "bench", "v1000.json"))


def test_the_index_answers_as_the_search():
    m, p = v1000()
    q = viaplan.Planner(m, "obstacle", index=True)
    for s, g in m.queries[:30]:
        a, b = p.plan(s, g), q.plan(s, g)
        assert a.status == b.status
        if a.length is not None:
            assert math.isclose(a.length, b.length, rel_tol=1e-9)
