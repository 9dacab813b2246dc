"""Reading `safeqp run` HDF5 traces (layout: lib/safeqp/io/trace_writer.h).

Shared by tools/plot_trace.py and tools/animate_trace.py. Every dataset but t may
be missing (output.fields), only some agents may be recorded (output.agents,
attribute agent_names) and frames may be every record_every-th step.
"""
import math
import sys

import numpy as np

STATUS_NAMES = {0: "ok", 1: "infeasible", 2: "braking", 3: "singular", 4: "solver_failure"}


def attr_str(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def run_names(f):
    if "runs" in f.attrs:
        return [attr_str(r) for r in np.atleast_1d(f.attrs["runs"])]
    return [k for k in f.keys() if hasattr(f[k], "keys") and "t" in f[k]]


def number(g, name, default=math.nan):
    if name not in g.attrs:
        return default
    v = np.asarray(g.attrs[name])
    return float(v) if v.size == 1 else default


def per_agent(g, name):
    """Per-agent metric over all num_agents agents (scenario order), or None."""
    if name not in g.attrs:
        return None
    return np.atleast_1d(np.asarray(g.attrs[name], dtype=float))


def text(g, name):
    return attr_str(g.attrs[name]) if name in g.attrs else ""


def scenario(f):
    """The scenario stored in the file as a dict (python3-yaml), or None."""
    if "scenario" not in f.attrs:
        return None
    try:
        import yaml  # noqa: PLC0415
    except ImportError:
        print("note: python3-yaml is not installed; goals and references are not drawn",
              file=sys.stderr)
        return None
    try:
        return yaml.safe_load(attr_str(f.attrs["scenario"]))
    except yaml.YAMLError:
        return None


def reference_at(cmd, t):
    """p^r(t) of a tracking command (scenarios/README.md), or None."""
    ref = (cmd or {}).get("reference") or {}
    kind = ref.get("type")
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if kind == "sinusoid":
        c = np.asarray(ref["center"], dtype=float)
        a = np.asarray(ref["amplitude"], dtype=float)
        ph = np.asarray(ref.get("phase", [0.0] * len(c)), dtype=float)
        w = 2 * math.pi / float(ref["period"])
        return c + a * np.cos(w * t[:, None] + ph)
    if kind == "circle":
        c = np.asarray(ref["center"], dtype=float)
        r, w = float(ref["radius"]), 2 * math.pi / float(ref["period"])
        ph = float(ref.get("phase", 0.0))
        out = np.repeat(c[None, :], len(t), axis=0)
        out[:, 0] += r * np.cos(w * t + ph)
        out[:, 1] += r * np.sin(w * t + ph)
        return out
    if kind == "waypoints":
        ts = np.array([float(p["t"]) for p in ref["points"]])
        ps = np.array([p["position"] for p in ref["points"]], dtype=float)
        return np.stack([np.interp(t, ts, ps[:, k]) for k in range(ps.shape[1])], axis=1)
    return None


def commands(scen, names):
    """The command mapping of each recorded agent (by name) from the scenario."""
    by_name = {}
    for k, a in enumerate((scen or {}).get("agents") or []):
        by_name[a.get("name", f"agent{k}")] = a.get("command") or {}
    return {n: by_name.get(n, {}) for n in names}


def goals(scen, names):
    """Goal of each recorded agent with a goto_goal command."""
    out = {}
    for n, cmd in commands(scen, names).items():
        if cmd.get("type") == "goto_goal" and "goal" in cmd:
            out[n] = np.asarray(cmd["goal"], dtype=float)
    return out


def references(scen, names, t):
    """p^r(t) over the times t of each recorded agent with a tracking command."""
    out = {}
    for n, cmd in commands(scen, names).items():
        if cmd.get("type") != "tracking":
            continue
        try:
            r = reference_at(cmd, t)
        except (KeyError, TypeError, ValueError):
            r = None
        if r is not None:
            out[n] = r
    return out


def pair_parts(pair, agent_names):
    """'q1-obstacle o2' / 'q1-q2' -> (agent, ('obstacle', name) | ('agent', name))."""
    for a in sorted(agent_names, key=len, reverse=True):
        if pair.startswith(a + "-"):
            rest = pair[len(a) + 1:]
            if rest.startswith("obstacle "):
                return a, ("obstacle", rest[len("obstacle "):])
            return a, ("agent", rest)
    return None, (None, None)


def frame_at(t, when):
    if not math.isfinite(when) or len(t) == 0:
        return None
    return int(np.argmin(np.abs(t - when)))


def decimate(n, most):
    """Indices of at most `most` evenly spread frames of n, first and last kept."""
    if n <= most:
        return np.arange(n)
    idx = np.unique(np.round(np.linspace(0, n - 1, most)).astype(int))
    return idx
