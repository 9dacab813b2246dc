#!/usr/bin/python3
"""Animate a `safeqp run` HDF5 trace: every run of the file side by side.

usage: tools/animate_trace.py TRACE.h5 -o RUN.gif|RUN.mp4 [--fps 15] [--every K]
                              [--max-frames 120] [--tmax T] [--trail 2.0]
                              [--runs rp,rprf] [--dpi 60] [--json [FILE]]

Each panel shows one run (RP and RPRF from one file side by side): the agents as
discs of radius D/2 and the obstacles as discs of radius D/2 too (two discs touching
means distance D, the collision threshold), each obstacle's D_s circle (dashed), the
last --trail seconds of each path, arrows of v* (solid) and v^c (dashed) drawn as
the distance covered in 0.3 s, and on screen the time, the smallest pair distance so
far, the filter status (how many agents brake, are infeasible, or have stalled:
|v*| < 0.05 |v^c|) and COLLISION from the run's first collision on. 3-D scenes are
drawn with mplot3d (agents as points). Scenes of more than 60 agents drop the
arrows and draw agents as points; beyond 300 agents trails are dropped.

Frames: every --every-th recorded frame; by default the step is chosen so that at
most --max-frames frames are drawn (Sec. VI-B, two runs, 90 frames at 72 dpi: about
0.6 MB). --tmax stops at that time. GIFs are written with Pillow (python3-pil); MP4
needs ffmpeg: without it the tool says so and exits with code 2. --json writes
what was drawn (frames, times, step) to FILE or stdout.
Needs python3-matplotlib, python3-h5py, python3-pil.
"""
import argparse
import json
import math
import os
import shutil
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import trace_common as tc  # noqa: E402

COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]
ARROW_SECONDS = 0.3
MANY = 60        # more agents: points, no arrows
NO_TRAILS = 300  # more agents: no trails


def fail(msg):
    print(f"animate_trace: {msg}", file=sys.stderr)
    sys.exit(2)


class Run:
    def __init__(self, f, name):
        g = f[name]
        if "p" not in g:
            fail(f"{name}: the trace has no positions 'p' (output.fields); nothing to animate")
        self.name = name
        self.t = g["t"][...]
        self.p = g["p"][...]
        self.agents = [tc.attr_str(a) for a in np.atleast_1d(g.attrs["agent_names"])]
        self.vs = g["v_star"][...] if "v_star" in g else None
        self.vc = g["v_c"][...] if "v_c" in g else None
        self.status = g["status"][...] if "status" in g else None
        self.md = g["min_distance"][...] if "min_distance" in g else None
        self.D, self.D_s = tc.number(g, "D"), tc.number(g, "D_s")
        self.coll_time = tc.number(g, "first_collision_time")
        self.collision = bool(tc.number(g, "collision", 0))
        self.filter_type = tc.text(g, "filter_type")


def frames_for(t, every, max_frames, tmax):
    last = len(t) - 1 if tmax is None else int(np.searchsorted(t, tmax, side="right")) - 1
    last = max(last, 0)
    if every is None:
        every = max(1, math.ceil((last + 1) / max_frames))
    idx = np.arange(0, last + 1, every)
    if idx[-1] != last:
        idx = np.append(idx, last)
        if len(idx) > max_frames:
            idx = np.delete(idx, -2)  # keep the bound; the last frame is always shown
    return idx, every


def status_text(r, k):
    parts = []
    if r.status is not None:
        s = r.status[k]
        for code, label in ((2, "braking"), (1, "infeasible"), (3, "singular"), (4, "solver failure")):
            c = int(np.sum(s == code))
            if c:
                parts.append(f"{c} {label}")
    if r.vs is not None and r.vc is not None:
        nv, nc = np.linalg.norm(r.vs[k], axis=1), np.linalg.norm(r.vc[k], axis=1)
        stalled = int(np.sum((nc > 0) & (nv < 0.05 * nc)))
        if stalled:
            parts.append(f"{stalled} stalled")
    return ", ".join(parts) if parts else "all ok"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trace")
    ap.add_argument("-o", "--output", required=True, help="RUN.gif or RUN.mp4")
    ap.add_argument("--fps", type=float, default=15)
    ap.add_argument("--every", type=int, help="draw every K-th recorded frame")
    ap.add_argument("--max-frames", type=int, default=120)
    ap.add_argument("--tmax", type=float, help="stop at this time (s)")
    ap.add_argument("--trail", type=float, default=2.0, help="trail length (s)")
    ap.add_argument("--runs", help="comma-separated run names (default: every run)")
    ap.add_argument("--dpi", type=float, default=72)
    ap.add_argument("--json", nargs="?", const="-", metavar="FILE")
    args = ap.parse_args()
    ext = os.path.splitext(args.output)[1].lower()
    if ext not in (".gif", ".mp4"):
        fail(f"-o {args.output}: the output must end in .gif or .mp4")
    if args.fps <= 0 or (args.every is not None and args.every < 1) or args.max_frames < 1:
        fail("--fps must be > 0, --every and --max-frames >= 1")
    if ext == ".mp4" and (shutil.which("ffmpeg") is None or not animation.writers.is_available("ffmpeg")):
        fail("MP4 needs ffmpeg, which is not installed (apt-get install ffmpeg); "
             "write a GIF instead (-o RUN.gif)")
    if ext == ".gif":
        try:
            import PIL  # noqa: F401, PLC0415
        except ImportError:
            fail("GIF needs Pillow (apt-get install python3-pil)")
    try:
        f = h5py.File(args.trace, "r")
    except OSError as e:
        fail(f"{args.trace}: cannot open ({e})")
    with f:
        names = tc.run_names(f)
        if args.runs:
            wanted = args.runs.split(",")
            missing = [w for w in wanted if w not in names]
            if missing:
                fail(f"--runs: no run {', '.join(missing)} in {args.trace}; runs: {', '.join(names)}")
            names = wanted
        if not names:
            fail(f"{args.trace}: no run groups (not a safeqp run trace)")
        runs = [Run(f, n) for n in names]
        obstacles = f["obstacles"][...] if "obstacles" in f else np.zeros((0, runs[0].p.shape[2]))
        title = tc.attr_str(f.attrs.get("scenario_name", os.path.basename(args.trace)))
    dim = runs[0].p.shape[2]
    t = runs[0].t
    idx, every = frames_for(t, args.every, args.max_frames, args.tmax)
    # Shared view: every drawn position of every run, and the obstacles.
    last = idx[-1]
    pts = [r.p[: min(last, len(r.t) - 1) + 1].reshape(-1, dim) for r in runs]
    if len(obstacles):
        pts.append(obstacles)
    pts = np.concatenate(pts)
    pad = max(r.D_s for r in runs)
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    if dim == 2:
        c, half = 0.5 * (lo + hi), 0.5 * np.max(hi - lo)
        lo, hi = c - half, c + half
    n_agents = len(runs[0].agents)
    many = n_agents > MANY
    three_d = dim == 3
    fig = plt.figure(figsize=(4.3 * len(runs), 4.6))
    panels = []
    for k, r in enumerate(runs):
        ax = fig.add_subplot(1, len(runs), k + 1, projection="3d" if three_d else None)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_xlabel("x (m)", fontsize=7)
        ax.set_ylabel("y (m)", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.set_title(f"{r.name} ({r.filter_type})", fontsize=9)
        colors = [COLORS[i % len(COLORS)] for i in range(n_agents)] if not many else None
        art = {}
        if three_d:
            ax.set_zlim(lo[2], hi[2])
            ax.set_zlabel("z (m)", fontsize=7)
            if len(obstacles):
                ax.scatter(obstacles[:, 0], obstacles[:, 1], obstacles[:, 2], c="k", marker="+")
            art["agents"] = ax.scatter(r.p[0, :, 0], r.p[0, :, 1], r.p[0, :, 2], s=4 if many else 20,
                                       c=colors or "tab:blue", depthshade=False)
            art["trails"] = [] if n_agents > NO_TRAILS else [
                ax.plot([], [], [], lw=0.5, color=None if many else colors[i])[0] for i in range(n_agents)]
            art["text"] = ax.text2D(0.02, 0.97, "", transform=ax.transAxes, fontsize=7, va="top")
        else:
            ax.set_aspect("equal")
            for o in obstacles:
                ax.add_patch(plt.Circle(o[:2], r.D / 2, color="0.45"))
                ax.add_patch(plt.Circle(o[:2], r.D_s, fill=False, ls="--", lw=0.7, color="0.4"))
            if many:
                art["agents"] = ax.scatter(r.p[0, :, 0], r.p[0, :, 1], s=3, c="tab:blue")
            else:
                discs = [plt.Circle(r.p[0, i, :2], r.D / 2) for i in range(n_agents)]
                coll = PatchCollection(discs, facecolors=[(*matplotlib.colors.to_rgb(c), 0.35) for c in colors],
                                       edgecolors=colors, linewidths=1)
                ax.add_collection(coll)
                art["agents"] = coll
            art["trails"] = None
            if n_agents <= NO_TRAILS:
                art["trails"] = LineCollection([], linewidths=0.6 if many else 1.2,
                                               colors=None if many else colors)
                ax.add_collection(art["trails"])
            if not many and r.vs is not None:
                art["vs"] = ax.quiver(r.p[0, :, 0], r.p[0, :, 1], np.zeros(n_agents), np.zeros(n_agents),
                                      angles="xy", scale_units="xy", scale=1, color="k", width=0.006)
            if not many and r.vc is not None:
                art["vc"] = ax.quiver(r.p[0, :, 0], r.p[0, :, 1], np.zeros(n_agents), np.zeros(n_agents),
                                      angles="xy", scale_units="xy", scale=1, color="tab:red",
                                      width=0.004, alpha=0.7)
            art["text"] = ax.text(0.02, 0.98, "", transform=ax.transAxes, fontsize=7, va="top",
                                  family="monospace",
                                  bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})
        panels.append((ax, r, art))
    legend = (f"{title}: discs D/2 (touching = distance D), dashed D_s" if not three_d else title)
    if not three_d and not many:
        legend += f"; arrows: v* (black), v^c (red), {ARROW_SECONDS} s of travel"
    fig.suptitle(legend, fontsize=7)
    fig.subplots_adjust(left=0.08 if len(runs) == 1 else 0.06, right=0.98, bottom=0.1, top=0.88,
                        wspace=0.25)
    trail_frames = max(1, int(round(args.trail / max(np.median(np.diff(t)) if len(t) > 1 else 1.0, 1e-12))))

    def draw(k):
        changed = []
        for ax, r, art in panels:
            kk = min(k, len(r.t) - 1)
            p = r.p[kk]
            start = max(0, kk - trail_frames)
            if three_d:
                art["agents"]._offsets3d = (p[:, 0], p[:, 1], p[:, 2])
                for i, ln in enumerate(art["trails"]):
                    seg = r.p[start:kk + 1:max(1, every // 2), i]
                    ln.set_data(seg[:, 0], seg[:, 1])
                    ln.set_3d_properties(seg[:, 2])
            else:
                if many:
                    art["agents"].set_offsets(p[:, :2])
                else:
                    art["agents"].set_paths([plt.Circle(p[i, :2], r.D / 2) for i in range(n_agents)])
                if art["trails"] is not None:
                    step = max(1, every // 4)
                    art["trails"].set_segments([r.p[start:kk + 1:step, i, :2] for i in range(n_agents)])
                for key, v in (("vs", r.vs), ("vc", r.vc)):
                    if key in art:
                        art[key].set_offsets(p[:, :2])
                        art[key].set_UVC(ARROW_SECONDS * v[kk, :, 0], ARROW_SECONDS * v[kk, :, 1])
            so_far = np.nanmin(r.md[: kk + 1]) if r.md is not None else math.nan
            lines = [f"t = {r.t[kk]:6.2f} s", f"min dist {so_far:.3f} m" if math.isfinite(so_far) else "",
                     status_text(r, kk)]
            if r.collision and r.t[kk] >= r.coll_time:
                lines.append(f"COLLISION at {r.coll_time:.3f} s")
            art["text"].set_text("\n".join(x for x in lines if x))
            art["text"].set_color("red" if r.collision and r.t[kk] >= r.coll_time else "black")
            changed.append(art["text"])
        return changed

    anim = animation.FuncAnimation(fig, draw, frames=list(idx), blit=False)
    if ext == ".gif":
        writer = animation.PillowWriter(fps=args.fps)
    else:
        writer = animation.FFMpegWriter(fps=args.fps)
    tmp = args.output + ".tmp" + ext
    anim.save(tmp, writer=writer, dpi=args.dpi)
    os.replace(tmp, args.output)
    plt.close(fig)
    info = {"file": args.trace, "output": args.output, "runs": names, "frames": int(len(idx)),
            "every": int(every), "fps": args.fps, "t_first": float(t[idx[0]]),
            "t_last": float(t[idx[-1]]), "dimension": int(dim), "agents": n_agents,
            "bytes": os.path.getsize(args.output)}
    if args.json is not None:
        text = json.dumps(info, indent=1)
        if args.json == "-":
            print(text)
        else:
            with open(args.json, "w") as fh:
                fh.write(text + "\n")
    else:
        print(args.output)


if __name__ == "__main__":
    main()
