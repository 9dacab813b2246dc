"""The Python module `safeqp` against the CLI (run from ctest: `python_module`).

Every number the module returns is compared with what the built safeqp executable
($SAFEQP_BINARY) prints or writes for the same input: `qp --json` for
Filter.evaluate, `run --json` and the HDF5 trace for simulate, `verify --json` for
verify, and the CLI's located error messages (stderr, exit code 2) for bad files.
The module is imported from $SAFEQP_PYTHON_DIR, the sources are $SAFEQP_SOURCE_DIR.
"""
import glob
import json
import math
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

SRC = os.environ.get("SAFEQP_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
BIN = os.environ.get("SAFEQP_BINARY", os.path.join(SRC, "build", "apps", "safeqp"))
sys.path.insert(0, os.environ.get("SAFEQP_PYTHON_DIR", os.path.join(SRC, "build", "lib", "python")))
import safeqp  # noqa: E402

SCENARIOS = os.path.join(SRC, "scenarios")
MODEL = os.path.join(SCENARIOS, "models", "crazyflie.yaml")
HAS_IDENT = hasattr(safeqp, "verify")

# Loader warnings are Python UserWarnings (test_warnings_are_the_cli_warnings checks them).
pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


def cli(*args, ok=(0,)):
    r = subprocess.run([BIN, *args], capture_output=True, text=True)
    assert r.returncode in ok, f"safeqp {' '.join(args)}: exit {r.returncode}\n{r.stderr}"
    return r


def cli_errors(stderr):
    """The error lines of the CLI's stderr (warnings are Python warnings in the module)."""
    return [l for l in stderr.splitlines() if l and ": warning: " not in l and not l.startswith("warning: ")]


def row_name(f, neighbour_names, row):
    """The CLI's name of QP row `row` (apps/common.cc RowName; numbering of core/safety_filter.h)."""
    m = len(neighbour_names)
    if f.type == "conventional":
        return neighbour_names[row] if row < m else f"row {row}"
    if f.type == "rp":
        return neighbour_names[row] if row < m else ("d_i >= 0" if row == m else "d_i <= delta")
    n_p = f.basis.shape[0]
    if row < n_p:
        return f"A^r row {row + 1}"
    return "d_i >= 0" if row == n_p else "d_i <= delta"


def neighbour_names(s, agent):
    names = ["agent " + a for k, a in enumerate(s.agents) if k != agent]
    return names + ["obstacle " + o for o in s.obstacle_names]


def same_number(a, b):
    """JSON number (None for non-finite) against a float, exactly."""
    if a is None:
        return math.isnan(b) or math.isinf(b)
    return float(a) == b


# --- Filter.evaluate against `safeqp qp --json` -------------------------------------------------

QP_SCENARIOS = ["paper/example1.yaml", "paper/example2.yaml", "paper/example3.yaml",
                "paper/sec6b.yaml", "paper/sec6c.yaml", "more/circle8.yaml",
                "more/swarm3d512.yaml"]


@pytest.mark.parametrize("name", QP_SCENARIOS)
def test_evaluate_matches_cli_qp(name):
    path = os.path.join(SCENARIOS, name)
    want = json.loads(cli("qp", path, "--json", ok=(0, 1)).stdout)
    s = safeqp.load_scenario(path)
    assert want["scenario"] == s.name
    assert [f["name"] for f in want["filters"]] == [f.name for f in s.filters]
    checked = 0
    for wf, f in zip(want["filters"], s.filters):
        assert wf["type"] == f.type
        assert len(wf["agents"]) == len(s.agents)
        for i, wa in enumerate(wf["agents"]):
            names = neighbour_names(s, i)
            r = f.evaluate(s.positions[i], s.neighbours(i), s.command(i, 0.0))
            where = f"{name}: {f.name}, agent {wa['agent']}"
            assert wa["agent"] == s.agents[i]
            assert r.status == wa["status"], where
            assert r.v_star.shape == (s.dimension,)
            assert [float(x) for x in wa["v_star"]] == list(r.v_star), where
            assert same_number(wa["d"], r.d), where
            assert r.iterations == wa["iterations"], where
            assert [row_name(f, names, k) for k in r.active] == wa["active"], where
            assert [row_name(f, names, k) for k in r.conflict] == wa["conflict"], where
            if "singular_with" in wa:
                assert names[r.singular_neighbor] == wa["singular_with"]
            else:
                assert r.singular_neighbor is None
            checked += 1
    assert checked >= 1


def test_evaluate_reports_the_paper_example1_infeasibility():
    # Example 1: the conventional QP between two obstacles is infeasible (SPEC, paper Example 1).
    s = safeqp.load_scenario(os.path.join(SCENARIOS, "paper", "example1.yaml"))
    f = s.filter("conventional")
    r = f.evaluate(s.positions[0], s.neighbours(0), s.command(0))
    assert r.status == "infeasible"
    assert sorted(r.conflict) == [0, 1]
    assert list(r.v_star) == [0.0, 0.0]


def test_neighbours_accept_an_empty_set_and_lists():
    s = safeqp.load_scenario(os.path.join(SCENARIOS, "paper", "sec6b.yaml"))
    for f in s.filters:
        alone = f.evaluate([0.0, 0.0], np.empty((0, 2)), [1.0, -0.5])
        # No neighbour: nothing constrains v*, so v* = v^c (d_i = delta for RP/RPRF).
        assert alone.status == "ok"
        assert list(alone.v_star) == [1.0, -0.5]
        assert f.evaluate([0, 0], [], [1, -0.5]).d == alone.d  # ints and lists convert
        assert alone.d == (0.0 if f.type == "conventional" else f.delta)


# --- simulate against `safeqp run --json` and its trace -----------------------------------------

def check_run_against_cli(tmp_path, name, sets, threads=1):
    path = os.path.join(SCENARIOS, name)
    out = str(tmp_path / "run.h5")
    args = ["run", path, "-o", out, "--json"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    want = json.loads(cli(*args).stdout)
    s = safeqp.load_scenario(path, set=sets)
    assert want["agents"] == s.agents
    assert len(want["runs"]) == len(s.filters)
    with h5py.File(out, "r") as h5:
        for wr, f in zip(want["runs"], s.filters):
            run = safeqp.simulate(s, f, threads=threads)
            assert run["name"] == wr["name"] == f.name
            m = run["metrics"]
            keys = set(wr) - {"name", "filter_type"}
            assert keys == set(m), f"metric names differ: {sorted(keys ^ set(m))}"
            for k in keys:
                w, got = wr[k], m[k]
                if isinstance(got, np.ndarray):
                    flat = got.reshape(-1)
                    assert len(w) == flat.size, k
                    assert all(same_number(a, b) for a, b in zip(w, flat)), (k, w, got)
                elif isinstance(got, float):
                    assert same_number(w, got), (k, w, got)
                else:
                    assert w == got, (k, w, got)
            assert m["final_position"].shape == (len(s.agents), s.dimension)
            g = h5[f.name]
            assert int(g.attrs["record_every"]) == run["record_every"]
            for field in ["t", "p", "v", "v_star", "v_c", "d", "status", "active", "min_distance"]:
                ds = g[field][()]
                assert ds.shape == run[field].shape, field
                assert np.array_equal(ds, run[field]), field
            if "z" in g:
                assert np.array_equal(g["z"][()], run["z"])
            assert run["p"].shape[0] == run["t"].shape[0] >= 2


def test_simulate_matches_cli_run_sec6b(tmp_path):
    check_run_against_cli(tmp_path, "paper/sec6b.yaml", {"simulation.duration": 2})


def test_simulate_matches_cli_run_circle8_threads(tmp_path):
    # Several threads in the module, the CLI's automatic choice: the same bits.
    check_run_against_cli(tmp_path, "more/circle8.yaml", {"simulation.duration": 1}, threads=3)


@pytest.mark.filterwarnings("error::UserWarning")
def test_warnings_are_the_cli_warnings():
    path = os.path.join(SCENARIOS, "paper", "sec6b.yaml")
    r = cli("qp", path)
    want = [l for l in r.stderr.splitlines() if ": warning: " in l]
    assert want, "sec6b.yaml is expected to carry a loader warning (c_K below 1/c_A)"
    with pytest.warns(UserWarning) as record:
        s = safeqp.load_scenario(path)
    assert [str(w.message) for w in record] == want == s.warnings


def test_set_accepts_python_values_and_cli_strings():
    path = os.path.join(SCENARIOS, "paper", "sec6b.yaml")
    a = safeqp.load_scenario(path, set={"agents[0].position": np.array([-1.25, 1.5]),
                                        "simulation.duration": 0.5})
    b = safeqp.load_scenario(path, set=["agents[0].position=[-1.25, 1.5]",
                                        "simulation.duration=0.5"])
    assert list(a.positions[0]) == [-1.25, 1.5] == list(b.positions[0])
    assert a.duration == 0.5 == b.duration
    assert a.text == b.text


# --- verify against `safeqp verify --json` ------------------------------------------------------

@pytest.mark.skipif(not HAS_IDENT, reason="built without the identification module")
@pytest.mark.parametrize("model,code", [(MODEL, 0),
                                        (os.path.join(SRC, "identification", "data", "bad",
                                                      "unstable_model.yaml"), 1)])
def test_verify_matches_cli(model, code):
    want = json.loads(cli("verify", model, "--json", ok=(code,)).stdout)
    got = safeqp.verify(model)
    assert got["passes"] == (code == 0)
    del got["passes"]
    assert got == want


# --- bad input ----------------------------------------------------------------------------------

BAD_SCENARIOS = sorted(glob.glob(os.path.join(SRC, "tests", "fixtures", "bad", "*.yaml")))


@pytest.mark.parametrize("path", BAD_SCENARIOS + [os.path.join(SCENARIOS, "no_such_file.yaml")],
                         ids=os.path.basename)
def test_bad_scenario_raises_the_cli_messages(path):
    r = cli("qp", path, ok=(2,))
    with pytest.raises(safeqp.InputError) as e:
        safeqp.load_scenario(path)
    assert isinstance(e.value, ValueError)
    lines = str(e.value).splitlines()
    assert lines and lines == cli_errors(r.stderr)


def test_bad_set_raises_the_cli_messages(tmp_path):
    path = os.path.join(SCENARIOS, "paper", "sec6b.yaml")
    for k, v in [("agents[0].position", "[1"), ("filters[1].delta", "-1"),
                 ("no_such_key", "3"), ("agents[9].position", "[0, 0]")]:
        r = cli("run", path, "-o", str(tmp_path / "x.h5"), "--set", f"{k}={v}", ok=(2,))
        with pytest.raises(safeqp.InputError) as e:
            safeqp.load_scenario(path, set={k: v})
        assert str(e.value).splitlines() == cli_errors(r.stderr), (k, v)
    with pytest.raises(TypeError, match=r"set\[simulation.dt\]: cannot write a object"):
        safeqp.load_scenario(path, set={"simulation.dt": object()})


@pytest.mark.skipif(not HAS_IDENT, reason="built without the identification module")
@pytest.mark.parametrize("name", ["non_numeric_model.yaml", "ragged_model.yaml",
                                  "shape_model.yaml", "no_such_model.yaml"])
def test_bad_model_raises_the_cli_messages(name):
    path = os.path.join(SRC, "identification", "data", "bad", name)
    r = cli("verify", path, ok=(2,))
    with pytest.raises(safeqp.InputError) as e:
        safeqp.verify(path)
    assert str(e.value).splitlines() == cli_errors(r.stderr)
    with pytest.raises(ValueError, match="dc_tolerance: must be >= 0"):
        safeqp.verify(MODEL, dc_tolerance=float("nan"))


@pytest.fixture(scope="module")
def sec6b():
    return safeqp.load_scenario(os.path.join(SCENARIOS, "paper", "sec6b.yaml"))


@pytest.mark.parametrize("p,nb,vc,error,message", [
    ([0.0, 0.0, 0.0], [[1.0, 0.0]], [1.0, 0.0], ValueError, r"p: expected shape \(2,\), got \(3,\)"),
    ([[0.0, 0.0]], [[1.0, 0.0]], [1.0, 0.0], ValueError, r"p: expected shape \(2,\), got \(1, 2\)"),
    ([0.0, 0.0], [[1.0, 0.0, 2.0]], [1.0, 0.0], ValueError,
     r"neighbours: expected shape \(m, 2\), got \(1, 3\)"),
    ([0.0, 0.0], [1.0, 0.0], [1.0, 0.0], ValueError, r"neighbours: expected shape \(m, 2\), got \(2,\)"),
    ([0.0, 0.0], [[1.0, 0.0]], [1.0], ValueError, r"v_c: expected shape \(2,\), got \(1,\)"),
    ([0.0, float("nan")], [[1.0, 0.0]], [1.0, 0.0], ValueError, r"p\[1\]: must be finite, got nan"),
    ([0.0, 0.0], [[1.0, 0.0], [2.0, float("inf")]], [1.0, 0.0], ValueError,
     r"neighbours\[1, 1\]: must be finite, got inf"),
    ([0.0, 0.0], [[1.0, 0.0]], [float("-inf"), 0.0], ValueError, r"v_c\[0\]: must be finite, got -inf"),
    (np.array([0, 0], dtype=complex), [[1.0, 0.0]], [1.0, 0.0], TypeError, r"p: .*dtype complex128"),
    ([0.0, 0.0], np.array([[True, False]]), [1.0, 0.0], TypeError, r"neighbours: .*dtype bool"),
    ([0.0, 0.0], [[1.0, 0.0]], ["a", "b"], TypeError, r"v_c: .*dtype <U1"),
    ([0.0, 0.0], [[1.0, 0.0]], [1.0, None], TypeError, r"v_c: .*dtype object"),
])
def test_bad_arrays_raise(sec6b, p, nb, vc, error, message):
    for f in sec6b.filters:
        with pytest.raises(error, match=message):
            f.evaluate(p, nb, vc)


def test_bad_simulate_arguments_raise(sec6b):
    with pytest.raises(TypeError, match="filter: expected a Filter or a filter name"):
        safeqp.simulate(sec6b, 3)
    with pytest.raises(KeyError, match="no filter named"):
        safeqp.simulate(sec6b, "nope")
    with pytest.raises(ValueError, match=r"threads: must be an integer in \[1, "):
        safeqp.simulate(sec6b, sec6b.filters[0], threads=0)
    with pytest.raises(ValueError, match="record_every: must be >= 1"):
        safeqp.simulate(sec6b, sec6b.filters[0], record_every=-2)
    with pytest.raises(IndexError, match=rf"agent: 7 is not in \[0, {len(sec6b.agents)}\)"):
        sec6b.neighbours(7)
    with pytest.raises(IndexError, match=r"agent: -1 is not in"):
        sec6b.command(-1)
    s3 = safeqp.load_scenario(os.path.join(SCENARIOS, "more", "swarm3d512.yaml"))
    with pytest.raises(ValueError, match="filter: built for dimension 3"):
        safeqp.simulate(sec6b, s3.filters[0])


def test_ctrl_c_stops_a_simulation(tmp_path):
    # A long run (about 10^7 agent-steps) interrupted by SIGINT: KeyboardInterrupt, no crash.
    script = tmp_path / "long_run.py"
    script.write_text(
        "import sys, warnings\n"
        f"sys.path.insert(0, {os.path.dirname(safeqp.__file__)!r})\n"
        "warnings.simplefilter('ignore')\n"
        "import safeqp\n"
        f"s = safeqp.load_scenario({os.path.join(SCENARIOS, 'more', 'circle32.yaml')!r},\n"
        "                        set={'simulation.duration': 600})\n"
        "print('running', flush=True)\n"
        "safeqp.simulate(s, s.filters[0], record_every=10000)\n"
        "print('completed', flush=True)\n")
    p = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "running"
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)  # The run takes minutes: it is still running.
    out, err = p.communicate(timeout=120)
    assert "completed" not in out
    # Python exits through SIGINT (-2) or with 1 after an uncaught KeyboardInterrupt.
    assert p.returncode in (1, -2), err
    assert err.rstrip().endswith("KeyboardInterrupt") and "safeqp.simulate" in err, err
