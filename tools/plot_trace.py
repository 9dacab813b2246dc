#!/usr/bin/python3
"""Plot a `safeqp run` HDF5 trace in the style of the paper's Sec. VI figures.

usage: tools/plot_trace.py TRACE.h5 [-o PREFIX] [--agent NAME] [--json [FILE]]

PREFIX_trajectories.png  one panel per run: with obstacles, a zoom on them showing
    each obstacle's D-disc (grey: the agent's centre must stay outside) and D_s
    circle (dashed), the paths inside the zoom, start (o) and goal (*) markers, the
    closest approach (min distance, a line to the partner) and the first collision
    (red x and line to the partner), every colliding pair (red line at its first
    frame closer than D), deadlocked (red square) and braked (black X) agents at
    their final position, goals reached in the title; an inset shows the whole paths when they leave
    the zoom. Without obstacles the panel spans the paths and agents are drawn as
    D/2-discs (two discs touching = distance D) at the closest approach. 3-D scenes
    are drawn in 3-D (mplot3d) with obstacles at their (x, y, z) and their D-spheres.
PREFIX_vstar.png  per run: the components of v* of --agent (default: the first
    recorded agent, "agent 1" of the paper) with v^c dashed, and |v*| of every
    recorded agent (up to 6); the largest jump of --agent's v*, max |dv*|/dt from the
    run's metrics (agent_max_vstar_rate, vstar_rate_peak_time), is marked and quoted.
PREFIX_min_distance.png  the smallest pair distance over time per run, with D and
    D_s drawn and the y-axis limited to 3 D_s (the minimum of each run is marked
    and quoted; a note says when the curve leaves the range).
A trace recorded with output.fields may lack p, v_star or min_distance: a figure or
panel whose data is absent is skipped with a note on stderr; with output.agents
only the recorded agents are drawn. --json writes the numbers drawn (per run:
min distance and when, collision time, pair and point, the marked v* jump and the
one the trace's own frames give) to FILE, or stdout (- or no FILE; figure names
then go to stderr). Needs python3-matplotlib, python3-h5py (python3-yaml for goals).
"""
import argparse
import json
import math
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import trace_common as tc  # noqa: E402

COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]
MAX_TRAILS = 200   # agents whose paths are drawn (evenly chosen beyond)
MAX_POINTS = 4000  # points per drawn line
MAX_COLLISION_PAIRS = 100  # colliding pairs drawn


def clean(x):
    if x is None:
        return None
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        v = float(a)
        return v if math.isfinite(v) else None
    return [clean(v) for v in a]


def present(f, names, field):
    have = [n for n in names if field in f[n]]
    for n in names:
        if field not in f[n]:
            print(f"note: run {n} did not record '{field}' (output.fields); skipped",
                  file=sys.stderr)
    return have


class Run:
    """What the figures need of one run group."""

    def __init__(self, f, name, obstacles, obstacle_names):
        g = f[name]
        self.name, self.g = name, g
        self.t = g["t"][...]
        self.agents = [tc.attr_str(a) for a in np.atleast_1d(g.attrs["agent_names"])]
        self.indices = (np.atleast_1d(g.attrs["recorded_agents"]).astype(int)
                        if "recorded_agents" in g.attrs else np.arange(len(self.agents)))
        self.D, self.D_s = tc.number(g, "D"), tc.number(g, "D_s")
        self.status = tc.text(g, "status") or "completed"
        self.collision = bool(tc.number(g, "collision", 0))
        self.md = tc.number(g, "min_distance")
        self.md_time = tc.number(g, "min_distance_time")
        self.md_pair = tc.text(g, "min_distance_pair")
        self.coll_time = tc.number(g, "first_collision_time")
        self.coll_pair = tc.text(g, "collision_pair")
        self.dt_control = tc.number(g, "dt_control")
        self.record_every = int(tc.number(g, "record_every", 1))
        self.dt = tc.number(g, "dt")
        self.p = g["p"][...] if "p" in g else None
        # Liveness per recorded agent (run_metrics.h): deadlock start, braking time.
        self.deadlock = self.recorded(tc.per_agent(g, "deadlock_start"))
        self.braking = self.recorded(tc.per_agent(g, "braking_times"))
        self.reached = tc.number(g, "reached_goal")
        self.goal_agents = tc.number(g, "goal_agents")
        self.obstacles, self.obstacle_names = obstacles, obstacle_names

    def recorded(self, values):
        if values is None:
            return None
        return np.array([values[i] if i < len(values) else math.nan for i in self.indices])

    def collision_pairs(self, obstacles, most=MAX_COLLISION_PAIRS):
        """Every pair closer than D in the recorded frames, at its first such frame:
        [(i, j or None, obstacle k or None, frame)], agent-agent then agent-obstacle,
        at most `most` (frames decimated to MAX_POINTS)."""
        if self.p is None or not math.isfinite(self.D):
            return []
        out, seen = [], set()
        for k in tc.decimate(len(self.t), MAX_POINTS):
            x = self.p[k]
            d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
            ii, jj = np.nonzero(np.triu(d < self.D, 1))
            for i, j in zip(ii, jj):
                if (i, j) not in seen:
                    seen.add((i, j))
                    out.append((int(i), int(j), None, int(k)))
            if len(obstacles):
                do = np.linalg.norm(x[:, None, :] - obstacles[None, :, :x.shape[1]], axis=2)
                for i, o in zip(*np.nonzero(do < self.D)):
                    if (i, -1 - o) not in seen:
                        seen.add((i, -1 - o))
                        out.append((int(i), None, int(o), int(k)))
            if len(out) >= most:
                break
        return out[:most]

    def partner_position(self, kind, name, k):
        if kind == "obstacle":
            if name in self.obstacle_names:
                return self.obstacles[self.obstacle_names.index(name)]
            return None
        if self.p is not None and name in self.agents:
            return self.p[k, self.agents.index(name)]
        return None

    def event(self, pair, when):
        """(agent position, partner position) at time `when` for a pair name."""
        k = tc.frame_at(self.t, when)
        a, (kind, other) = tc.pair_parts(pair, self.agents) if pair else (None, (None, None))
        if k is None or a is None or self.p is None:
            return None
        return self.p[k, self.agents.index(a)], self.partner_position(kind, other, k)


def drawn_agents(n):
    return np.arange(n) if n <= MAX_TRAILS else np.unique(
        np.round(np.linspace(0, n - 1, MAX_TRAILS)).astype(int))


def zoom_box(run_list, obstacles, D_s):
    """Square box around the obstacles (and closest approaches), or None."""
    if len(obstacles) == 0:
        return None
    pts = [obstacles[:, :2]]
    for r in run_list:
        for pair, when in ((r.md_pair, r.md_time), (r.coll_pair, r.coll_time)):
            e = r.event(pair, when)
            if e is not None:
                pts.append(np.atleast_2d(e[0][:2]))
    pts = np.concatenate(pts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * np.max(hi - lo) + max(2.0 * D_s, 1.0)
    return centre - half, centre + half


def mark_events(ax, r, json_run, three_d=False):
    for pair, when, color, marker, label in (
            (r.md_pair, r.md_time, "k", "d", f"closest {r.md:.3f} m"),
            (r.coll_pair, r.coll_time, "red", "x", "first collision")):
        if pair == "" or not math.isfinite(when):
            continue
        e = r.event(pair, when)
        if e is None:
            continue
        a, b = e
        key = "closest_point" if marker == "d" else "collision_point"
        json_run[key] = clean(a)
        json_run[key.replace("point", "partner")] = clean(b)
        if three_d:
            ax.scatter(*a, color=color, marker=marker, s=40, label=f"{label} (t = {when:.3f} s)")
            if b is not None:
                ax.plot(*np.stack([a, b]).T, color=color, lw=1)
            continue
        ax.plot(a[0], a[1], marker=marker, color=color, ms=6, mew=1.5, ls="none",
                label=f"{label} (t = {when:.3f} s)")
        if b is not None:
            ax.plot([a[0], b[0]], [a[1], b[1]], color=color, lw=1)


def title_of(r):
    t = f"{r.name}: min distance {r.md:.3f} m (D = {r.D:g}, D_s = {r.D_s:g})"
    if r.collision:
        t += f"\nCOLLISION at t = {r.coll_time:.3f} s ({r.coll_pair})"
    if r.status != "completed":
        t += f" [{r.status}]"
    live = []
    if math.isfinite(r.goal_agents) and r.goal_agents > 0 and math.isfinite(r.reached):
        live.append(f"goals {int(r.reached)}/{int(r.goal_agents)}")
    if r.deadlock is not None:
        live.append(f"deadlocked {int(np.sum(np.isfinite(r.deadlock)))}")
    if r.braking is not None:
        live.append(f"braked {int(np.sum(np.isfinite(r.braking)))}")
    if live:
        t += "\n" + ", ".join(live) + f" of {len(r.agents)} recorded agents"
    return t


def mark_liveness(ax, r, obstacles, json_run, three_d=False):
    """Deadlocked (red square) and braked (black X) agents at their final position;
    every colliding pair joined by a red line at its first colliding frame."""
    if r.p is None:
        return
    last = r.p[-1]
    for values, marker, color, label, key in (
            (r.deadlock, "s", "red", "deadlocked", "deadlocked_agents"),
            (r.braking, "X", "k", "braked", "braked_agents")):
        if values is None:
            continue
        idx = np.nonzero(np.isfinite(values))[0]
        json_run[key] = [r.agents[i] for i in idx]
        if len(idx) == 0:
            continue
        pts = last[idx]
        if three_d:
            ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], marker=marker, s=30, facecolors="none",
                       edgecolors=color, label=f"{label} ({len(idx)}, final position)")
        else:
            ax.plot(pts[:, 0], pts[:, 1], marker, ms=7, mfc="none", mec=color, mew=1.2, ls="none",
                    label=f"{label} ({len(idx)}, final position)")
    pairs = r.collision_pairs(obstacles)
    json_run["collision_pairs"] = [
        [r.agents[i], r.agents[j] if j is not None else "obstacle " + (
            r.obstacle_names[o] if o < len(r.obstacle_names) else str(o)), clean(r.t[k])]
        for i, j, o, k in pairs]
    for n, (i, j, o, k) in enumerate(pairs):
        a = r.p[k, i]
        b = r.p[k, j] if j is not None else obstacles[o]
        seg = np.stack([a, b])
        lab = f"colliding pairs ({len(pairs)})" if n == 0 else None
        if three_d:
            ax.plot(*seg.T, color="red", lw=1.2, label=lab)
        else:
            ax.plot(seg[:, 0], seg[:, 1], color="red", lw=1.2, label=lab)


def plot_trajectories_2d(runs, obstacles, goal_map, refs, prefix, out_json, dim):
    D_s = max(r.D_s for r in runs)
    box = zoom_box(runs, obstacles, D_s)
    leaves = box is not None and any(
        np.any(r.p[:, :, :2].min(axis=(0, 1)) < box[0]) or np.any(r.p[:, :, :2].max(axis=(0, 1)) > box[1])
        for r in runs)
    fig = plt.figure(figsize=(5.4 * len(runs), 7.4 if leaves else 5.4))
    grid = fig.add_gridspec(2 if leaves else 1, len(runs), height_ratios=[3, 1.25] if leaves else [1])
    for col, r in enumerate(runs):
        ax = fig.add_subplot(grid[0, col])
        jr = out_json[r.name]
        n = len(r.agents)
        many = n > len(COLORS)
        idx = tc.decimate(len(r.t), MAX_POINTS)
        for i in drawn_agents(n):
            c = None if many else COLORS[i]
            lw = 0.5 if many else 1.4
            ref = refs.get(r.agents[i])
            if ref is not None and not many:
                ax.plot(ref[idx, 0], ref[idx, 1], lw=0.7, ls="--", color=c, alpha=0.6,
                        label="references p^r (dashed)" if i == 0 else None)
            ax.plot(r.p[idx, i, 0], r.p[idx, i, 1], lw=lw, color=c,
                    label=None if many else r.agents[i])
            ax.plot(r.p[0, i, 0], r.p[0, i, 1], "o", ms=2 if many else 4, color=c or "0.3")
            gl = goal_map.get(r.agents[i])
            if gl is not None:
                ax.plot(gl[0], gl[1], "*", ms=4 if many else 9, color=c or "0.3", mec="k", mew=0.4)
        for k, o in enumerate(obstacles):
            ax.add_patch(plt.Circle(o[:2], r.D, color="0.55", alpha=0.45,
                                    label="D-disc" if k == 0 else None))
            ax.add_patch(plt.Circle(o[:2], r.D_s, fill=False, ls="--", color="0.3", lw=0.8,
                                    label="D_s" if k == 0 else None))
            ax.plot(o[0], o[1], "k+")
        if len(obstacles) == 0 and not many and tc.frame_at(r.t, r.md_time) is not None:
            k = tc.frame_at(r.t, r.md_time)
            for i in range(n):
                ax.add_patch(plt.Circle(r.p[k, i, :2], r.D / 2, fill=False, ls=":",
                                        color=COLORS[i], lw=1,
                                        label=f"D/2-discs at t = {r.t[k]:.2f} s" if i == 0 else None))
        mark_events(ax, r, jr)
        mark_liveness(ax, r, obstacles, jr)
        ax.set_aspect("equal")
        if box is not None:
            ax.set_xlim(box[0][0], box[1][0])
            ax.set_ylim(box[0][1], box[1][1])
            jr["zoom"] = [clean(box[0]), clean(box[1])]
        ax.set_title(title_of(r) + (f"\n{len(drawn_agents(n))} of {n} agents drawn"
                                    if len(drawn_agents(n)) < n else "")
                     + ("" if dim == 2 else "\n(x-y projection)"), fontsize=8)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(fontsize=6, loc="best")
        if leaves:
            whole = fig.add_subplot(grid[1, col])
            for i in drawn_agents(n):
                whole.plot(r.p[idx, i, 0], r.p[idx, i, 1], lw=0.8, color=None if many else COLORS[i])
            whole.add_patch(plt.Rectangle(box[0], *(box[1] - box[0]), fill=False, color="k", lw=0.6,
                                          ls=":"))
            whole.plot(obstacles[:, 0], obstacles[:, 1], "k+", ms=4)
            whole.set_aspect("equal", adjustable="datalim")
            whole.tick_params(labelsize=6)
            whole.set_title(f"{r.name}: whole paths to t = {r.t[-1]:.3g} s (dotted: the zoom above)",
                            fontsize=7)
    fig.tight_layout()
    out = prefix + "_trajectories.png"
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def sphere(ax, c, radius, **kw):
    u, v = np.mgrid[0:2 * np.pi:16j, 0:np.pi:9j]
    ax.plot_wireframe(c[0] + radius * np.cos(u) * np.sin(v), c[1] + radius * np.sin(u) * np.sin(v),
                      c[2] + radius * np.cos(v), lw=0.3, **kw)


def plot_trajectories_3d(runs, obstacles, goal_map, prefix, out_json):
    fig = plt.figure(figsize=(5.6 * len(runs), 5.4))
    for k, r in enumerate(runs):
        ax = fig.add_subplot(1, len(runs), k + 1, projection="3d")
        n = len(r.agents)
        many = n > len(COLORS)
        idx = tc.decimate(len(r.t), MAX_POINTS // 4 if many else MAX_POINTS)
        for i in drawn_agents(n):
            c = None if many else COLORS[i]
            ax.plot(r.p[idx, i, 0], r.p[idx, i, 1], r.p[idx, i, 2], lw=0.4 if many else 1.2,
                    color=c, alpha=0.7 if many else 1)
        ax.scatter(r.p[0, :, 0], r.p[0, :, 1], r.p[0, :, 2], s=2 if many else 12, c="0.3",
                   label="start")
        gs = np.array([goal_map[a] for a in r.agents if a in goal_map])
        if len(gs):
            ax.scatter(gs[:, 0], gs[:, 1], gs[:, 2], marker="*", s=4 if many else 40, c="gold",
                       edgecolors="k", linewidths=0.3, label="goal")
        for j, o in enumerate(obstacles):
            ax.scatter(*o[:3], marker="+", c="k", s=30, label="obstacle" if j == 0 else None)
            if len(obstacles) <= 20:
                sphere(ax, o, r.D, color="0.5")
        mark_events(ax, r, out_json[r.name], three_d=True)
        mark_liveness(ax, r, obstacles, out_json[r.name], three_d=True)
        ax.set_title(title_of(r) + (f"\n{len(drawn_agents(n))} of {n} agents drawn"
                                    if len(drawn_agents(n)) < n else ""), fontsize=8)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.legend(fontsize=6, loc="upper left")
        try:
            span = np.ptp(r.p.reshape(-1, 3), axis=0)
            ax.set_box_aspect(np.maximum(span, 0.25 * span.max()) + 1e-9)
        except AttributeError:
            pass
    fig.tight_layout()
    out = prefix + "_trajectories.png"
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def trace_jump(r, i):
    """max |dv*|/dt_control of recorded agent i from the trace's own frames, and
    its time (the frame holding the new v*); None unless every step is recorded
    (record_every = 1: v* is held between control updates, so a change between
    consecutive frames is one update's jump)."""
    if "v_star" not in r.g or len(r.t) < 2 or r.record_every != 1 or not math.isfinite(r.dt_control):
        return None, None
    vs = r.g["v_star"][:, i, :]
    rate = np.linalg.norm(np.diff(vs, axis=0), axis=1) / r.dt_control
    k = int(np.argmax(rate))
    return float(rate[k]), float(r.t[k + 1])


def plot_vstar(runs, agent, prefix, out_json, dim):
    fig, axes = plt.subplots(len(runs), 2, figsize=(12, 2.9 * len(runs)), squeeze=False,
                             sharex=True)
    comp = "xyz"
    for row, r in enumerate(runs):
        jr = out_json[r.name]
        ag = agent if agent in r.agents else r.agents[0]
        i = r.agents.index(ag)
        scen_i = int(r.indices[i])
        vs = r.g["v_star"][...]
        vc = r.g["v_c"][:, i, :] if "v_c" in r.g else None
        idx = tc.decimate(len(r.t), 20000)
        ax = axes[row, 0]
        for c in range(dim):
            ax.plot(r.t[idx], vs[idx, i, c], lw=1, color=COLORS[c], label=f"v*_{comp[c]}")
            if vc is not None:
                ax.plot(r.t[idx], vc[idx, c], lw=0.8, ls="--", color=COLORS[c],
                        label=f"v^c_{comp[c]}")
        rates, times = tc.per_agent(r.g, "agent_max_vstar_rate"), tc.per_agent(r.g, "vstar_rate_peak_time")
        jump = {"agent": ag, "agent_number": scen_i + 1}
        title = f"{r.name}: v* of {ag} (agent {scen_i + 1})"
        if rates is not None and scen_i < len(rates):
            val, when = float(rates[scen_i]), float(times[scen_i]) if times is not None else math.nan
            jump.update({"max_vstar_rate": clean(val), "time": clean(when)})
            title += f": max |dv*|/dt = {val:.3g} m/s^2 at t = {when:.3f} s"
            allmax = tc.number(r.g, "max_vstar_rate")
            if len(rates) > 1 and math.isfinite(allmax):
                title += f" (all agents: {allmax:.3g})"
            for a in axes[row]:
                if math.isfinite(when):
                    a.axvline(when, color="red", lw=0.8, ls=":")
            k = tc.frame_at(r.t, when)
            if k is not None:
                ax.annotate(f"{val:.3g} m/s$^2$", (r.t[k], vs[k, i, 0]), fontsize=7, color="red",
                            xytext=(8, 8), textcoords="offset points")
        tv, tt = trace_jump(r, i)
        jump.update({"trace_max_vstar_rate": clean(tv), "trace_time": clean(tt)})
        jr["vstar_jump"] = jump
        ax.set_title(title, fontsize=8)
        ax.set_ylabel("velocity (m/s)")
        ax.legend(fontsize=6, ncol=2, loc="best")
        ax = axes[row, 1]
        norms = np.linalg.norm(vs, axis=2)
        shown = range(min(len(r.agents), len(COLORS)))
        for j in shown:
            ax.plot(r.t[idx], norms[idx, j], lw=1, color=COLORS[j], label=r.agents[j])
        ax.set_title(f"{r.name}: |v*|" + (f" ({len(shown)} of {len(r.agents)} agents)"
                                          if len(r.agents) > len(COLORS) else ""), fontsize=8)
        ax.set_ylabel("|v*| (m/s)")
        ax.legend(fontsize=6, loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    fig.tight_layout()
    out = prefix + "_vstar.png"
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_min_distance(runs, prefix, out_json):
    fig, ax = plt.subplots(figsize=(8, 3.4))
    D, D_s = runs[0].D, runs[0].D_s
    top = 3.0 * D_s
    biggest = 0.0
    for k, r in enumerate(runs):
        md = r.g["min_distance"][...]
        finite = md[np.isfinite(md)]
        biggest = max(biggest, float(finite.max()) if finite.size else 0.0)
        ax.plot(r.t, md, color=COLORS[k % len(COLORS)], lw=1.2, label=r.name)
        j = int(np.nanargmin(md)) if finite.size else None
        out_json[r.name]["trace_min_distance"] = clean(md[j]) if j is not None else None
        out_json[r.name]["trace_min_distance_time"] = clean(r.t[j]) if j is not None else None
        if j is not None:
            ax.plot(r.t[j], md[j], "v", color=COLORS[k % len(COLORS)], ms=6)
            ax.annotate(f"{r.name}: {md[j]:.3f} m at {r.t[j]:.3f} s", (r.t[j], md[j]),
                        xytext=(6, -12 - 10 * k), textcoords="offset points", fontsize=7,
                        color=COLORS[k % len(COLORS)])
    ax.axhline(D, color="r", ls="--", lw=1, label=f"D = {D:g} m")
    ax.axhline(D_s, color="0.4", ls=":", lw=1, label=f"D_s = {D_s:g} m")
    top = min(top, 1.05 * biggest) if biggest > 0 else top
    top = max(top, 1.2 * D_s)
    ax.set_ylim(0, top)
    note = f" (axis cut at {top:.2f} m; largest value {biggest:.3g} m)" if biggest > top else ""
    ax.set_title("smallest pair distance over time" + note, fontsize=9)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("min pair distance (m)")
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    out = prefix + "_min_distance.png"
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trace")
    ap.add_argument("-o", "--prefix")
    ap.add_argument("--agent", help="agent whose v* is plotted (default: the first recorded)")
    ap.add_argument("--json", nargs="?", const="-", metavar="FILE")
    args = ap.parse_args()
    prefix = args.prefix or os.path.splitext(args.trace)[0]
    say = (lambda s: print(s, file=sys.stderr)) if args.json == "-" else print
    try:
        f = h5py.File(args.trace, "r")
    except OSError as e:
        print(f"plot_trace: {args.trace}: cannot open ({e})", file=sys.stderr)
        sys.exit(2)
    with f:
        names = tc.run_names(f)
        if not names:
            print(f"plot_trace: {args.trace}: no run groups (not a safeqp run trace)",
                  file=sys.stderr)
            sys.exit(2)
        obstacles = f["obstacles"][...] if "obstacles" in f else np.zeros((0, 2))
        obstacle_names = ([tc.attr_str(x) for x in np.atleast_1d(f["obstacles"].attrs["names"])]
                          if "obstacles" in f and "names" in f["obstacles"].attrs else [])
        runs = [Run(f, n, obstacles, obstacle_names) for n in names]
        dim = runs[0].p.shape[2] if runs[0].p is not None else (
            obstacles.shape[1] if obstacles.size else 2)
        if obstacles.size == 0:
            obstacles = np.zeros((0, dim))
        scen = tc.scenario(f)
        out = {"file": args.trace, "dimension": int(dim), "runs": {}, "figures": []}
        for r in runs:
            out["runs"][r.name] = {
                "filter_type": tc.text(r.g, "filter_type"), "status": r.status,
                "D": clean(r.D), "D_s": clean(r.D_s), "agents": r.agents,
                "record_every": r.record_every, "min_distance": clean(r.md),
                "min_distance_time": clean(r.md_time), "min_distance_pair": r.md_pair,
                "collision": r.collision, "first_collision_time": clean(r.coll_time),
                "collision_pair": r.coll_pair}
        with_p = [r for r in runs if r.name in present(f, names, "p")]
        if with_p:
            goal_map = tc.goals(scen, with_p[0].agents)
            refs = tc.references(scen, with_p[0].agents, with_p[0].t)
            out["goals"] = {k: clean(v) for k, v in goal_map.items()}
            out["references"] = sorted(refs)
            fig = (plot_trajectories_3d(with_p, obstacles, goal_map, prefix, out["runs"])
                   if dim == 3 else
                   plot_trajectories_2d(with_p, obstacles, goal_map, refs, prefix, out["runs"], dim))
            out["figures"].append(fig)
            say(fig)
        with_vs = [r for r in runs if r.name in present(f, names, "v_star")]
        if with_vs:
            fig = plot_vstar(with_vs, args.agent, prefix, out["runs"], dim)
            out["figures"].append(fig)
            say(fig)
        with_md = [r for r in runs if r.name in present(f, names, "min_distance")]
        if with_md:
            fig = plot_min_distance(with_md, prefix, out["runs"])
            out["figures"].append(fig)
            say(fig)
    if args.json is not None:
        text = json.dumps(out, indent=1)
        if args.json == "-":
            print(text)
        else:
            with open(args.json, "w") as fh:
                fh.write(text + "\n")


if __name__ == "__main__":
    main()
