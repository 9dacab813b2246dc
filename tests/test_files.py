"""Files that describe themselves (run from ctest: `self_describing_files`).

Traces (`run`), maps (`map`), sweep tables (`sweep`) and, with the identification
module, identification and replay reports (`identify --report`, `replay`) written by the built safeqp
(binary from $SAFEQP_BINARY, sources from $SAFEQP_SOURCE_DIR): every dataset carries a
`units` attribute, the scenario, sweep and journal texts are variable-length UTF-8 strings
equal to the files they come from (h5dump prints them as text), and crowds whose scenario
text exceeds 64 KiB run and map.
"""
import os
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest

from cli_common import SRC, TOOLS, require_binary, safeqp, tiny_scenario

# Sec. VI-B's scene with the identified Crazyflie model (so the trace has z), 0.2 s, and a map.
TINY = tiny_scenario("0.2", second_agent=True, tail="""map:
  agent: 0
  x: [-1.5, 1.5, 11]
  y: [-1.5, 1.5, 9]
  feasible_sets_at: [-0.4, 0.4]
""")

# Typed parameter values: a float, an int, a bool, a string and a vector.
SWEEP = """base: tiny.yaml
seed: 5
axes:
  - {path: "safety.D_s", values: [0.65, 0.9]}
  - {path: "agents[0].position", values: [[-2, 2], [-2, 1.5]]}
"""


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    require_binary()
    d = tmp_path_factory.mktemp("files")
    (d / "tiny.yaml").write_text(TINY)
    (d / "sweep.yaml").write_text(SWEEP)
    return d


@pytest.fixture(scope="session")
def files(work):
    """{kind: path} of a trace, a map and a sweep table of the tiny scene and, with the
    identification module, the reports of identify and replay on shipped data."""
    out = {"trace": work / "trace.h5", "map": work / "map.h5", "sweep": work / "sweep.h5"}
    safeqp("run", str(work / "tiny.yaml"), "-o", str(out["trace"]))
    safeqp("map", str(work / "tiny.yaml"), "-o", str(out["map"]))
    safeqp("sweep", str(work / "sweep.yaml"), "-o", str(out["sweep"]))
    if "identify" in safeqp("--help").stdout:
        out["identify"], out["replay"] = work / "identify.h5", work / "replay.h5"
        safeqp("identify", os.path.join(SRC, "identification/data/synthetic_clean.yaml"),
               "-o", str(work / "model.yaml"), "--report", str(out["identify"]))
        safeqp("replay", os.path.join(SRC, "scenarios/replay/sec6c_flight.yaml"),
               "-o", str(out["replay"]))
    return out


def datasets(path):
    found = {}

    def visit(name, obj):  # Returns None: visititems stops at the first other value.
        if isinstance(obj, h5py.Dataset):
            found[name] = (obj.dtype, dict(obj.attrs))

    with h5py.File(path, "r") as f:
        f.visititems(visit)
    return found


def is_text(dtype):
    return h5py.check_string_dtype(dtype) is not None


@pytest.mark.parametrize("kind", ["trace", "map", "sweep", "identify", "replay"])
def test_every_dataset_carries_units(files, kind):
    if kind not in files:
        pytest.skip("built without the identification module")
    sets = datasets(files[kind])
    assert len(sets) >= 5
    for name, (dtype, attrs) in sets.items():
        assert "units" in attrs, f"{kind}: /{name} has no units attribute"
        units = attrs["units"]
        if isinstance(units, np.ndarray):  # Per column (feasible_set/lines).
            assert all(u.decode() for u in units), (kind, name, units)
            continue
        assert isinstance(units, str), (kind, name, type(units))
        if is_text(dtype) and name.startswith("results/param/"):
            continue  # Vector values as text ("[-2, 2]") keep their field's unit.
        if is_text(dtype):
            assert units == "", f"{kind}: /{name} is text but has units {units!r}"
        else:
            assert units != "", f"{kind}: /{name} is numeric and has empty units (use '1')"


def test_units_name_the_si_unit_of_each_quantity(files):
    with h5py.File(files["trace"], "r") as f:
        units = {k: f["rp"][k].attrs["units"] for k in f["rp"]}
        assert f["obstacles"].attrs["units"] == "m"
    assert units["t"] == "s" and units["p"] == "m" and units["min_distance"] == "m"
    assert units["v"] == units["v_star"] == units["v_c"] == "m/s"
    assert units["d"] == units["status"] == units["active"] == "1"
    with h5py.File(files["map"], "r") as f:
        assert f["rp/x"].attrs["units"] == "m" and f["rp/speed"].attrs["units"] == "m/s"
        assert f["neighbors"].attrs["units"] == "m"
    with h5py.File(files["sweep"], "r") as f:
        g = f["results"]
        assert g["min_distance"].attrs["units"] == "m"
        assert g["max_vstar_rate"].attrs["units"] == "m/s^2"
        assert g["status"].attrs["units"] == ""
    if "identify" not in files:
        return
    # synthetic_clean: inputs v* (m/s), position outputs (m), v = C z (m/s), time in s.
    with h5py.File(files["identify"], "r") as f:
        assert f["model/A"].attrs["units"] == "1/s" and f["model/C"].attrs["units"] == "m/s"
        assert f["model/B"].attrs["units"] == "1/(s m/s)"
        seg = f["segments/0"]
        assert seg["t"].attrs["units"] == "s" and seg["u"].attrs["units"] == "m/s"
        assert seg["y"].attrs["units"] == seg["y_hat"].attrs["units"] == "m"
        assert f["orders/estimation_fit"].attrs["units"] == "%"
    with h5py.File(files["replay"], "r") as f:
        rp = f["rp"]
        assert rp["t"].attrs["units"] == "s" and rp["p"].attrs["units"] == "m"
        assert rp["v_star"].attrs["units"] == rp["filter_check/v_star"].attrs["units"] == "m/s"
        assert rp["filter_check/status"].attrs["units"] == "1"


def vlen_utf8(obj_attrs, name):
    dt = obj_attrs.get_id(name).dtype
    info = h5py.check_string_dtype(dt)
    return info is not None and info.length is None and info.encoding == "utf-8"


def test_texts_are_variable_length_utf8_equal_to_their_files(files, work):
    tiny = (work / "tiny.yaml").read_text()
    for kind in ("trace", "map"):
        with h5py.File(files[kind], "r") as f:
            assert vlen_utf8(f.attrs, "scenario"), kind
            assert f.attrs["scenario"] == tiny, kind
    with h5py.File(files["sweep"], "r") as f:
        g = f["results"]
        assert vlen_utf8(g.attrs, "sweep") and g.attrs["sweep"] == SWEEP
        assert vlen_utf8(g.attrs, "base_scenario") and g.attrs["base_scenario"] == tiny
        j = f["journal"]
        info = h5py.check_string_dtype(j.dtype)
        assert j.shape == () and info.length is None and info.encoding == "utf-8"
        lines = j.asstr()[()].splitlines()
        assert lines[0].startswith('{"safeqp_sweep":1') and len(lines) == 1 + 4 * 2


def test_h5dump_prints_texts_as_text(files):
    if shutil.which("h5dump") is None:
        pytest.skip("h5dump not found (Debian package hdf5-tools)")
    r = subprocess.run(["h5dump", "-a", "/scenario", str(files["trace"])], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    assert "H5T_STR_NULLTERM" in r.stdout and "H5T_CSET_UTF8" in r.stdout
    assert "name: tiny" in r.stdout  # The text itself, not a list of byte values.
    r = subprocess.run(["h5dump", "-d", "/journal", str(files["sweep"])], capture_output=True,
                       text=True)
    assert r.returncode == 0 and "safeqp_sweep" in r.stdout


@pytest.mark.parametrize("n", [300, 3000])
def test_a_crowd_runs_and_maps_whatever_its_text_size(work, n):
    text = subprocess.run([sys.executable, os.path.join(TOOLS, "make_circle_scenario.py"), str(n),
                           "--spacing", "0.5", "--flow", "--duration", "0.002"],
                          capture_output=True, text=True, check=True).stdout
    model = os.path.abspath(os.path.join(SRC, "scenarios/models/crazyflie.yaml"))
    text = text.replace("../models/crazyflie.yaml", model)
    # The mapped agent needs a constant command (v^c held fixed over the grid).
    text = re.sub(r"command: \{type: goto_goal[^}]*\}", "command: {type: constant, velocity: [1, 0]}",
                  text, count=1)
    text += "map:\n  agent: 0\n  x: [-1, 1, 3]\n  y: [-1, 1, 3]\n"
    assert len(text.encode()) > (8 if n == 3000 else 1) * 65536
    scenario = work / f"circle{n}.yaml"
    scenario.write_text(text)
    trace, mapped = work / f"circle{n}.h5", work / f"circle{n}_map.h5"
    safeqp("run", str(scenario), "-o", str(trace))
    safeqp("map", str(scenario), "-o", str(mapped))
    for path in (trace, mapped):
        with h5py.File(path, "r") as f:
            assert f.attrs["scenario"] == text
    with h5py.File(trace, "r") as f:
        assert f["rprf/p"].shape == (3, n, 2)


# Every kind of parameter value: float, int, bool, name (string) and vector (string).
TYPED = """base: tiny.yaml
seed: 9
axes:
  - {path: "safety.D_s", values: [0.65, 0.9]}
  - {path: "filters[1].basis.n_p", values: [5, 11]}
  - {path: "agents[0].actuation.allow_unverified", values: [false, true]}
  - {path: "safety.mu", values: [inverse, exponential]}
  - {path: "agents[1].position", values: [[2, 2], [2, 1.5]]}
"""


@pytest.fixture(scope="session")
def typed_table(work):
    (work / "typed.yaml").write_text(TYPED)
    out = work / "typed.h5"
    safeqp("sweep", str(work / "typed.yaml"), "-o", str(out), "-q", ok=(0, 1))
    return out


def test_sweep_table_columns_are_typed_as_the_sweep_defines_them(typed_table):
    with h5py.File(typed_table, "r") as f:
        g = f["results"]
        kinds = {str(g["param"][k].attrs["path"]): g["param"][k].dtype for k in g["param"]}
        assert kinds["safety.D_s"] == np.float64
        assert kinds["filters[1].basis.n_p"] == np.int64
        assert kinds["agents[0].actuation.allow_unverified"] == np.bool_
        assert h5py.check_string_dtype(kinds["safety.mu"]) is not None
        assert h5py.check_string_dtype(kinds["agents[1].position"]) is not None
        assert g["seed"].dtype == np.uint64 and g["run"].dtype.kind == "i"
        assert [x.decode() for x in g["filter"][...]] == ["rp", "rprf"] * 32
        assert g["collision"].dtype == np.bool_ and g["steps"].dtype == np.int64
        assert g["min_distance"].dtype == np.float64
        assert [x.decode() for x in g["stall_time"].attrs["columns"]] == ["q1", "q2"]
        assert [x.decode() for x in g["final_position"].attrs["columns"]] == [
            "q1,0", "q1,1", "q2,0", "q2,1"]


def test_sweep_table_loads_into_pandas_in_one_line(typed_table):
    pd = pytest.importorskip("pandas", reason="pandas missing (Debian package python3-pandas)")
    sys.path.insert(0, TOOLS)
    df = __import__("sweep_table").load(str(typed_table))
    assert len(df) == 64
    assert df["safety.D_s"].dtype == np.float64
    assert df["filters[1].basis.n_p"].dtype == np.int64
    assert df["agents[0].actuation.allow_unverified"].dtype == np.bool_
    assert df["safety.mu"].dtype == object and set(df["safety.mu"]) == {"inverse", "exponential"}
    assert set(df["agents[1].position"]) == {"[2, 2]", "[2, 1.5]"}
    assert df["filter"].tolist() == ["rp", "rprf"] * 32
    assert df["seed"].dtype == np.uint64 and df["collision"].dtype == np.bool_
    assert df["steps"].dtype == np.int64 and df["min_distance"].dtype == np.float64
    assert df.attrs["units"]["min_distance"] == "m" and df.attrs["units"]["safety.mu"] == ""
    # Values against the sweep's definition: the last axis varies fastest, 2 filters per point.
    point = df["point"].to_numpy()
    assert (df["safety.D_s"].to_numpy() == np.where(point // 16 == 0, 0.65, 0.9)).all()
    assert (df["filters[1].basis.n_p"].to_numpy() == np.where(point // 8 % 2 == 0, 5, 11)).all()
    assert (df["agents[0].actuation.allow_unverified"].to_numpy() == (point // 4 % 2 == 1)).all()
    # Per-agent columns by agent name equal the table's (R, L) datasets.
    with h5py.File(typed_table, "r") as f:
        fp = f["results/final_position"][...]
        stall = f["results/stall_time"][...]
    assert np.array_equal(df["final_position[q2,1]"].to_numpy(), fp[:, 3], equal_nan=True)
    assert np.array_equal(df["stall_time[q1]"].to_numpy(), stall[:, 0], equal_nan=True)
