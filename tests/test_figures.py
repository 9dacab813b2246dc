"""Figure tools against files the CLI writes (run from ctest: `figures`).

Each tool runs on traces and sweep tables made here by the built safeqp (binary from
$SAFEQP_BINARY, sources from $SAFEQP_SOURCE_DIR), and the numbers it reports drawing
(--json) are compared with numbers computed here independently: sweep cells from the
table itself, v* jumps and distances from `safeqp run --json` and the trace datasets.
"""
import json
import os
import shutil
import subprocess
import sys
from collections import defaultdict

import h5py
import numpy as np
import pytest

from cli_common import SRC, TOOLS, require_binary, safeqp, tiny_scenario

PY = sys.executable


def tool(script, *args, code=0):
    r = subprocess.run([PY, os.path.join(TOOLS, script), *args], capture_output=True, text=True)
    assert r.returncode == code, f"{script} {' '.join(args)}: exit {r.returncode}\n{r.stderr}"
    return r


def tool_json(script, *args, stderr=False):
    r = tool(script, *args, "--json")
    return (json.loads(r.stdout), r.stderr) if stderr else json.loads(r.stdout)


def is_png(path):
    with open(path, "rb") as fh:
        return fh.read(8) == b"\x89PNG\r\n\x1a\n" and os.path.getsize(path) > 1000


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    require_binary()
    return tmp_path_factory.mktemp("figures")


# --- files made by the CLI ---------------------------------------------------------------

# Sec. VI-B's scene with the identified Crazyflie model, shortened to 5 s (RP collides at 4.3 s).
TINY = tiny_scenario("5.0")

# Three axes, one of them vector-valued: 3 x 2 x 2 points x 2 filters = 24 runs.
SWEEP3 = """base: tiny.yaml
seed: 3
axes:
  - {path: "agents[0].position", values: [[-2, 2], [-2, 1.2], [-1.2, 2]]}
  - {path: "safety.D_s", values: [0.65, 0.9]}
  - {path: "filters[1].c_P", values: [1.0, 2.8]}
"""

SCENE3D = """name: scene3d
dimension: 3
safety: {D: 0.2, D_s: 0.3, alpha_V: 0.3}
obstacles:
  - {name: o1, position: [0, 0.05, 0.0]}
agents:
  - {name: a1, position: [-1.5, 0, 0], command: {type: goto_goal, goal: [1.5, 0, 0], vmax: 1}}
  - {name: a2, position: [1.5, 0.1, 0.1], command: {type: goto_goal, goal: [-1.5, 0.1, 0.1], vmax: 1}}
  - {name: a3, position: [0, -1.5, 0.5], command: {type: goto_goal, goal: [0, 1.5, 0.5], vmax: 1}}
filters:
  - {name: rp, type: rp}
  - {name: rprf, type: rprf, basis: {type: fibonacci, n_p: 21}}
simulation: {dt: 0.01, duration: 4.0}
"""


@pytest.fixture(scope="session")
def sec6b(work):
    out = str(work / "sec6b.h5")
    r = safeqp("run", os.path.join(SRC, "scenarios/paper/sec6b.yaml"), "-o", out, "--json",
               "--set", "simulation.duration=5")
    return out, json.loads(r.stdout)


@pytest.fixture(scope="session")
def sec6c(work):
    out = str(work / "sec6c.h5")
    r = safeqp("run", os.path.join(SRC, "scenarios/paper/sec6c.yaml"), "-o", out, "--json",
               "--set", "simulation.duration=6")
    return out, json.loads(r.stdout)


@pytest.fixture(scope="session")
def scene3d(work):
    (work / "scene3d.yaml").write_text(SCENE3D)
    out = str(work / "scene3d.h5")
    r = safeqp("run", str(work / "scene3d.yaml"), "-o", out, "--json")
    return out, json.loads(r.stdout)


@pytest.fixture(scope="session")
def sweep3(work):
    (work / "tiny.yaml").write_text(TINY)
    (work / "sweep3.yaml").write_text(SWEEP3)
    out = str(work / "sweep3.h5")
    safeqp("sweep", str(work / "sweep3.yaml"), "-o", out, "-j", "2")
    return out


def runs_of(summary):
    return {r["name"]: r for r in summary["runs"]}


# --- independent aggregation of a sweep table --------------------------------------------

def table(path):
    with h5py.File(path, "r") as f:
        g = f["results"]
        paths = [p.decode() if isinstance(p, bytes) else p for p in g.attrs["parameter_paths"]]
        params = []
        for k in range(len(paths)):
            raw = g["param"][str(k)][...]
            if raw.dtype.kind in "fiub":
                params.append([float(v) for v in raw])
            else:  # vector text "[a, b]"
                params.append([json.loads(v.decode()) for v in raw])
        filters = [x.decode() if isinstance(x, bytes) else x for x in g.attrs["filter_names"]]
        return {"paths": paths, "params": params,
                "filters": filters,
                "filter": [filters.index(x.decode()) for x in g["filter"][...]],
                "status": [s.decode() for s in g["status"][...]],
                "collision": g["collision"][...].tolist(),
                "min_distance": g["min_distance"][...].tolist(),
                "units": {p: g["param"][str(k)].attrs["units"] for k, p in enumerate(paths)}}


def expected_cells(t, xkey, ykey):
    """{filter: {(x, y): (count, collision %, mean min_distance)}} from the rows."""
    cells = defaultdict(lambda: defaultdict(list))
    for r in range(len(t["status"])):
        if t["status"][r] != "completed":
            continue
        cells[t["filters"][t["filter"][r]]][(xkey(r), ykey(r))].append(r)
    out = {}
    for name, by in cells.items():
        out[name] = {k: (len(rows), 100.0 * np.mean([t["collision"][r] for r in rows]),
                         float(np.mean([t["min_distance"][r] for r in rows])))
                     for k, rows in by.items()}
    return out


def drawn_cells(summary, name):
    ax = {a["name"]: a for a in summary["axes"]}
    xs, ys = ax[summary["x"]]["levels"], ax[summary["y"]]["levels"]
    c = summary["per_filter"][name]["cells"]
    out = {}
    for iy, y in enumerate(ys):
        for ix, x in enumerate(xs):
            if c["count"][iy][ix]:
                out[(round(x, 12), round(y, 12))] = (c["count"][iy][ix], c["collision_rate_pct"][iy][ix],
                                                     c["metric"][iy][ix])
    return out


def compare(expected, drawn):
    exp = {(round(k[0], 12), round(k[1], 12)): v for k, v in expected.items()}
    assert set(exp) == set(drawn)
    for k, (n, rate, md) in exp.items():
        dn, drate, dmd = drawn[k]
        assert dn == n, k
        assert drate == pytest.approx(rate, abs=1e-9), k
        assert dmd == pytest.approx(md, rel=1e-12), k


def test_sweep_components_aggregate_over_the_axes_not_plotted(sweep3, work):
    t = table(sweep3)
    assert t["units"]["agents[0].position"] == "m" and t["units"]["safety.D_s"] == "m"
    assert t["units"]["filters[1].c_P"] == "1"
    with h5py.File(sweep3, "r") as f:
        g = f["results"]
        assert g["min_distance"].attrs["units"] == "m"
        assert g["max_vstar_rate"].attrs["units"] == "m/s^2"
        assert int(g["collision"].attrs["boolean"]) == 1 and "boolean" not in g["min_distance"].attrs
    s = tool_json("plot_sweep.py", sweep3, "-o", str(work / "s3"))
    assert s["metric_unit"] == "m" and not s["metric_boolean"]
    assert s["x"] == "agents[0].position[0]" and s["y"] == "agents[0].position[1]"
    assert s["aggregated_over"] == ["safety.D_s", "filters[1].c_P"]
    exp = expected_cells(t, lambda r: t["params"][0][r][0], lambda r: t["params"][0][r][1])
    for name in ("rp", "rprf"):
        compare(exp[name], drawn_cells(s, name))
        # 2 D_s x 2 c_P runs fall in every cell.
        assert {v[0] for v in exp[name].values()} == {4}
    # Some cells hold both outcomes, so the rates drawn are real averages.
    assert any(0 < v[1] < 100 for v in exp["rp"].values())
    # Overall rates are over runs, as the table gives them.
    for name in ("rp", "rprf"):
        rows = [r for r in range(len(t["status"])) if t["filters"][t["filter"][r]] == name]
        assert s["per_filter"][name]["collision_rate_pct"] == pytest.approx(
            100.0 * np.mean([t["collision"][r] for r in rows]))
    # The difference figure is rp minus rprf, cell by cell.
    d = s["difference"]
    assert (d["minuend"], d["subtrahend"]) == ("rp", "rprf")
    a, b = s["per_filter"]["rp"]["cells"], s["per_filter"]["rprf"]["cells"]
    for iy, row in enumerate(d["collision_rate_pct"]):
        for ix, v in enumerate(row):
            if a["count"][iy][ix] and b["count"][iy][ix]:
                assert v == pytest.approx(a["collision_rate_pct"][iy][ix] - b["collision_rate_pct"][iy][ix])
            else:
                assert v is None
    axes = {x["name"]: x for x in s["axes"]}
    assert axes["agents[0].position[0]"]["unit"] == "m" and axes["agents[0].position[0]"]["kind"] == "component"
    assert axes["filters[1].c_P"]["unit"] == ""
    for png in s["figures"]:
        assert is_png(png), png
    assert sorted(os.path.basename(p) for p in s["figures"]) == [
        "s3_heatmap_rp.png", "s3_heatmap_rp_minus_rprf.png", "s3_heatmap_rprf.png", "s3_hist.png"]


def test_sweep_vector_norm_and_chosen_axes(sweep3, work):
    t = table(sweep3)
    s = tool_json("plot_sweep.py", sweep3, "-o", str(work / "s3n"), "--vector", "norm")
    assert s["x"] == "|agents[0].position|" and s["y"] == "safety.D_s"
    assert s["aggregated_over"] == ["filters[1].c_P"]
    exp = expected_cells(t, lambda r: float(np.linalg.norm(t["params"][0][r])), lambda r: t["params"][1][r])
    for name in ("rp", "rprf"):
        compare(exp[name], drawn_cells(s, name))
    s = tool_json("plot_sweep.py", sweep3, "-o", str(work / "s3c"), "--x", "safety.D_s",
                  "--y", "filters[1].c_P")
    assert s["aggregated_over"] == ["agents[0].position[0]", "agents[0].position[1]"]
    exp = expected_cells(t, lambda r: t["params"][1][r], lambda r: t["params"][2][r])
    for name in ("rp", "rprf"):
        compare(exp[name], drawn_cells(s, name))
        assert {v[0] for v in exp[name].values()} == {3}


def test_sweep_leaves_out_runs_that_did_not_complete(sweep3, work):
    # n_p = 4 is refused by the scenario: those points are bad_input runs of both filters.
    (work / "badpt.yaml").write_text(
        'base: tiny.yaml\naxes:\n  - {path: "agents[0].position[0]", values: [-2.0, -1.5]}\n'
        '  - {path: "filters[1].basis.n_p", values: [5, 4]}\n')
    out = str(work / "badpt.h5")
    safeqp("sweep", str(work / "badpt.yaml"), "-o", out, ok=(1,))
    t = table(out)
    s = tool_json("plot_sweep.py", out, "-o", str(work / "badpt"))
    exp = expected_cells(t, lambda r: t["params"][0][r], lambda r: t["params"][1][r])
    for name in ("rp", "rprf"):
        assert s["per_filter"][name]["not_completed"] == 2 and s["per_filter"][name]["completed"] == 2
        compare(exp[name], drawn_cells(s, name))
        assert all(k[1] == 5 for k in exp[name])


def test_sweep_shipped_start_grid(work):
    out = str(work / "start.h5")
    safeqp("sweep", os.path.join(SRC, "scenarios/sweeps/sec6b_start_small.yaml"), "-o", out, "-j", "2")
    t = table(out)
    s = tool_json("plot_sweep.py", out, "-o", str(work / "start"))
    exp = expected_cells(t, lambda r: t["params"][0][r], lambda r: t["params"][1][r])
    for name in ("rp", "rprf"):
        compare(exp[name], drawn_cells(s, name))
    bad = tool("plot_sweep.py", out, "--metric", "no_such_metric", code=2)
    assert "no scalar metric" in bad.stderr


def test_trace_sec6b_marks_the_collision_and_the_jump(sec6b, work):
    path, run = sec6b
    s = tool_json("plot_trace.py", path, "-o", str(work / "b"))
    ref = runs_of(run)
    with h5py.File(path, "r") as f:
        for name in ("rp", "rprf"):
            j = s["runs"][name]["vstar_jump"]
            assert j["agent"] == "q1" and j["agent_number"] == 1
            assert j["max_vstar_rate"] == pytest.approx(ref[name]["agent_max_vstar_rate"][0], rel=1e-12)
            assert j["time"] == pytest.approx(ref[name]["vstar_rate_peak_time"][0], abs=1e-12)
            # Recorded every step: the trace's own frames give the same jump.
            assert j["trace_max_vstar_rate"] == pytest.approx(j["max_vstar_rate"], rel=1e-9)
            assert j["trace_time"] == pytest.approx(j["time"], abs=1e-9)
            md = f[name]["min_distance"][...]
            assert s["runs"][name]["trace_min_distance"] == pytest.approx(float(md.min()), rel=1e-12)
            assert s["runs"][name]["min_distance"] == pytest.approx(ref[name]["min_distance"], rel=1e-12)
            lo, hi = s["runs"][name]["zoom"]
            assert lo[0] < -0.5 - 0.6 and hi[0] > 0.5 + 0.6 and hi[0] - lo[0] < 6
    rp = s["runs"]["rp"]
    assert ref["rp"]["collision"] and rp["collision"]
    a, b = np.array(rp["collision_point"]), np.array(rp["collision_partner"])
    assert np.linalg.norm(a - b) < 0.6  # the marked pair is inside D
    assert rp["collision_pair"] == ref["rp"]["collision_pair"]
    assert "collision_point" not in s["runs"]["rprf"]
    for png in s["figures"]:
        assert is_png(png)


def test_trace_sec6c_quotes_agent_one(sec6c, work):
    path, run = sec6c
    ref = runs_of(run)
    s = tool_json("plot_trace.py", path, "-o", str(work / "c"))
    for name in ("rp", "rprf"):
        j = s["runs"][name]["vstar_jump"]
        assert j["agent"] == "q1"
        assert j["max_vstar_rate"] == pytest.approx(ref[name]["agent_max_vstar_rate"][0], rel=1e-12)
        assert j["trace_max_vstar_rate"] == pytest.approx(j["max_vstar_rate"], rel=1e-9)
    assert s["references"] == ["q1", "q2", "q3"] and s["goals"] == {}
    s2 = tool_json("plot_trace.py", path, "-o", str(work / "c2"), "--agent", "q2")
    assert s2["runs"]["rp"]["vstar_jump"]["max_vstar_rate"] == pytest.approx(
        ref["rp"]["agent_max_vstar_rate"][1], rel=1e-12)


def test_trace_3d(scene3d, work):
    path, run = scene3d
    s = tool_json("plot_trace.py", path, "-o", str(work / "d3"))
    assert s["dimension"] == 3
    assert s["goals"]["a1"] == [1.5, 0.0, 0.0]
    for png in s["figures"]:
        assert is_png(png)
    ref = runs_of(run)
    for name in ("rp", "rprf"):
        assert s["runs"][name]["vstar_jump"]["max_vstar_rate"] == pytest.approx(
            ref[name]["agent_max_vstar_rate"][0], rel=1e-12)


def test_trace_compact_fields_agents_and_decimation(scene3d, work):
    (work / "tiny.yaml").write_text(TINY)
    out = str(work / "compact.h5")
    safeqp("run", str(work / "tiny.yaml"), "-o", out, "--record-every", "7",
           "--set", "output={fields: [p, min_distance]}")
    with h5py.File(out, "r") as f:
        assert int(f["rp"].attrs["record_every"]) == 7 and "v_star" not in f["rp"]
    s, err = tool_json("plot_trace.py", out, "-o", str(work / "compact"), stderr=True)
    assert [os.path.basename(p) for p in s["figures"]] == [
        "compact_trajectories.png", "compact_min_distance.png"]
    assert "did not record 'v_star'" in err
    a = tool_json("animate_trace.py", out, "-o", str(work / "compact.gif"), "--max-frames", "10",
                  "--dpi", "40")
    assert a["frames"] <= 11
    # One agent of three, no min_distance, in 3-D; v* frames 3 steps apart give no trace jump.
    out2 = str(work / "compact3d.h5")
    safeqp("run", str(work / "scene3d.yaml"), "-o", out2, "--record-every", "3",
           "--set", "output={fields: [p, v_star, status], agents: [a2]}")
    s = tool_json("plot_trace.py", out2, "-o", str(work / "compact3d"))
    assert [os.path.basename(p) for p in s["figures"]] == [
        "compact3d_trajectories.png", "compact3d_vstar.png"]
    j = s["runs"]["rp"]["vstar_jump"]
    assert j["agent"] == "a2" and j["agent_number"] == 2
    assert j["max_vstar_rate"] == pytest.approx(runs_of(scene3d[1])["rp"]["agent_max_vstar_rate"][1], rel=1e-12)
    assert j["trace_max_vstar_rate"] is None
    a = tool_json("animate_trace.py", out2, "-o", str(work / "compact3d.gif"), "--max-frames", "6",
                  "--dpi", "40")
    assert gif_frames(str(work / "compact3d.gif"))[0] == a["frames"]


def gif_frames(path):
    from PIL import Image  # noqa: PLC0415
    with Image.open(path) as im:
        assert im.format == "GIF"
        return im.n_frames, im.size


def test_animation_side_by_side_and_bounded(sec6b, work):
    path, _ = sec6b
    out = str(work / "b.gif")
    a = tool_json("animate_trace.py", path, "-o", out, "--max-frames", "12", "--fps", "10")
    assert a["runs"] == ["rp", "rprf"]
    n, (w, h) = gif_frames(out)
    assert n == a["frames"] <= 13 and w > 1.5 * h  # two panels side by side
    a = tool_json("animate_trace.py", path, "-o", out, "--every", "1000", "--dpi", "40")
    assert a["every"] == 1000 and gif_frames(out)[0] == a["frames"] == 6  # frames 0..5000 by 1000
    a = tool_json("animate_trace.py", path, "-o", out, "--every", "500", "--tmax", "2", "--dpi", "40")
    assert a["t_last"] == pytest.approx(2.0) and a["frames"] == 5
    bad = tool("animate_trace.py", path, "-o", str(work / "b.avi"), code=2)
    assert ".gif or .mp4" in bad.stderr
    if shutil.which("ffmpeg") is None:
        bad = tool("animate_trace.py", path, "-o", str(work / "b.mp4"), code=2)
        assert "ffmpeg" in bad.stderr
    bad = tool("animate_trace.py", path, "-o", out, "--runs", "nope", code=2)
    assert "no run nope" in bad.stderr


def test_animation_3d(scene3d, work):
    path, _ = scene3d
    out = str(work / "d3.gif")
    a = tool_json("animate_trace.py", path, "-o", out, "--max-frames", "8", "--dpi", "40")
    assert gif_frames(out)[0] == a["frames"] and a["dimension"] == 3


def test_bad_input_exits_2(work):
    (work / "junk.h5").write_text("not hdf5")
    for script in ("plot_sweep.py", "plot_trace.py"):
        r = tool(script, str(work / "junk.h5"), code=2)
        assert "cannot open" in r.stderr
    r = tool("animate_trace.py", str(work / "junk.h5"), "-o", str(work / "x.gif"), code=2)
    assert "cannot open" in r.stderr
