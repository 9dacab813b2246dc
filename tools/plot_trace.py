#!/usr/bin/python3
"""Plot a `safeqp run` HDF5 trace in the paper's style.

usage: tools/plot_trace.py TRACE.h5 [-o PREFIX]
writes PREFIX_trajectories.png (paths with obstacles and D-circles),
PREFIX_vstar.png (|v*_i| over time per run), PREFIX_min_distance.png (minimum
pair distance over time with D marked). A trace recorded with output.fields
may lack p, v_star or min_distance: a figure or panel whose data is absent is
skipped with a note on stderr. With output.agents only the recorded agents
(attribute agent_names) are drawn. Needs python3-matplotlib and python3-h5py.
"""
import argparse
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]


def attr_str(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def runs(f):
    return [attr_str(r) for r in f.attrs["runs"]] if "runs" in f.attrs else [
        k for k in f.keys() if "t" in f[k]]


def present(f, names, field):
    """The runs of `names` that recorded dataset `field`; notes the others."""
    have = [n for n in names if field in f[n]]
    for n in names:
        if field not in f[n]:
            print(f"note: run {n} did not record '{field}' (output.fields); skipped",
                  file=sys.stderr)
    return have


def plot_trajectories(f, names, obstacles, D, prefix):
    fig, axes = plt.subplots(1, len(names), figsize=(5.2 * len(names), 5), squeeze=False,
                             sharex=True, sharey=True)
    for ax, name in zip(axes[0], names):
        g = f[name]
        p = g["p"][...]
        agents = [attr_str(a) for a in g.attrs["agent_names"]]
        for i, a in enumerate(agents):
            c = COLORS[i % len(COLORS)] if len(agents) <= len(COLORS) else None
            ax.plot(p[:, i, 0], p[:, i, 1], lw=1.2, color=c, label=a if len(agents) <= 6 else None)
            ax.plot(p[0, i, 0], p[0, i, 1], "o", ms=3, color=c)
            if len(agents) <= 6:
                ax.add_patch(plt.Circle(p[-1, i], D / 2, fill=False, ls=":", color=c))
        for o in obstacles:
            ax.add_patch(plt.Circle(o, D, color="0.6", alpha=0.5))
            ax.plot(*o, "k+")
        status = attr_str(g.attrs["status"])
        md = float(g.attrs["min_distance"])
        ax.set_title(f"{name}: min distance {md:.3f} m (D = {D})"
                     + (" COLLISION" if g.attrs["collision"] else "")
                     + ("" if status == "completed" else f" [{status}]"), fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        if len(agents) <= 6:
            ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(prefix + "_trajectories.png", dpi=130)
    plt.close(fig)
    print(prefix + "_trajectories.png")


def plot_vstar(f, names, prefix):
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.6 * len(names)), squeeze=False,
                             sharex=True)
    for ax, name in zip(axes[:, 0], names):
        g = f[name]
        t = g["t"][...]
        vs = np.linalg.norm(g["v_star"][...], axis=2)
        agents = [attr_str(a) for a in g.attrs["agent_names"]]
        for i, a in enumerate(agents[:6]):
            ax.plot(t, vs[:, i], lw=1, label=a)
        rate = float(g.attrs["max_vstar_rate"])
        ax.set_title(f"{name}: |v*| (max |dv*|/dt = {rate:.3g} m/s^2)", fontsize=9)
        ax.set_ylabel("|v*| (m/s)")
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(prefix + "_vstar.png", dpi=130)
    plt.close(fig)
    print(prefix + "_vstar.png")


def plot_min_distance(f, names, D, prefix):
    fig, ax = plt.subplots(figsize=(8, 3.2))
    for k, name in enumerate(names):
        g = f[name]
        ax.plot(g["t"][...], g["min_distance"][...], color=COLORS[k % len(COLORS)], label=name)
    ax.axhline(D, color="r", ls="--", lw=1, label=f"D = {D}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("min pair distance (m)")
    ax.legend(fontsize=8)
    ax.set_ylim(bottom=0)
    fig.tight_layout()
    fig.savefig(prefix + "_min_distance.png", dpi=130)
    plt.close(fig)
    print(prefix + "_min_distance.png")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trace")
    ap.add_argument("-o", "--prefix")
    args = ap.parse_args()
    prefix = args.prefix or os.path.splitext(args.trace)[0]
    with h5py.File(args.trace, "r") as f:
        names = runs(f)
        obstacles = f["obstacles"][...] if "obstacles" in f else np.zeros((0, 2))
        D = float(f[names[0]].attrs["D"])
        # Trajectories: one panel per run.
        with_p = present(f, names, "p")
        if with_p:
            plot_trajectories(f, with_p, obstacles, D, prefix)
        # |v*| over time.
        with_vs = present(f, names, "v_star")
        if with_vs:
            plot_vstar(f, with_vs, prefix)
        # Minimum distance over time.
        with_md = present(f, names, "min_distance")
        if with_md:
            plot_min_distance(f, with_md, D, prefix)


if __name__ == "__main__":
    main()
