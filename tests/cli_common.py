"""What the pytest files that drive the built safeqp share (test_figures.py,
test_files.py, test_cli_conventions.py): where the binary and the sources are
($SAFEQP_BINARY, $SAFEQP_SOURCE_DIR), one runner that checks the exit status, and
the tiny Sec. VI-B scene each of them starts from.
"""
import json
import os
import subprocess

import pytest

SRC = os.environ.get("SAFEQP_SOURCE_DIR", os.path.join(os.path.dirname(__file__), ".."))
BIN = os.environ.get("SAFEQP_BINARY", os.path.join(SRC, "build", "apps", "safeqp"))
TOOLS = os.path.join(SRC, "tools")
CRAZYFLIE = os.path.abspath(os.path.join(SRC, "scenarios/models/crazyflie.yaml"))


def safeqp(*args, ok=(0,)):
    """Runs the binary with `args`; its exit status must be in `ok`."""
    r = subprocess.run([BIN, *args], capture_output=True, text=True)
    assert r.returncode in ok, f"safeqp {' '.join(args)}: {r.returncode}\n{r.stderr}"
    return r


def require_binary():
    if not os.access(BIN, os.X_OK):
        pytest.fail(f"no safeqp binary at {BIN} (set SAFEQP_BINARY)")


def tiny_scenario(duration, model=True, second_agent=False, rprf=True, tail=""):
    """Sec. VI-B's two obstacles and agent q1 (with the identified Crazyflie model when
    `model`), optionally a second agent q2 (ideal), filter rp (and rprf, n_p = 11), run
    for `duration` s; `tail` is appended (e.g. a map block)."""
    q1 = "  - {name: q1, position: [-2.0, 2.0], command: {type: constant, velocity: [2.0, -2.0]}"
    q1 += (",\n     actuation: {type: linear, model: " + json.dumps(CRAZYFLIE) + "}}\n"
           if model else "}\n")
    q2 = ("  - {name: q2, position: [2.0, 2.0], command: {type: constant, velocity: [-1.0, -1.0]}}\n"
          if second_agent else "")
    rprf_line = "  - {name: rprf, type: rprf, basis: {type: polygon, n_p: 11}}\n" if rprf else ""
    return ("name: tiny\n"
            "safety: {D: 0.6, D_s: 0.65, alpha_V: 0.75}\n"
            "obstacles:\n"
            "  - {name: o1, position: [0.5, 0.5]}\n"
            "  - {name: o2, position: [-0.5, -0.5]}\n"
            "agents:\n" + q1 + q2 +
            "filters:\n"
            "  - {name: rp, type: rp}\n" + rprf_line +
            f"simulation: {{dt: 0.001, duration: {duration}}}\n" + tail)
