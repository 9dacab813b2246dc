#!/usr/bin/python3
"""Plot a `safeqp map` HDF5 file: |v*| over the agent position for every filter,
and the feasible sets in v*-space where the file has them.

usage: tools/plot_map.py MAP.h5 [-o PREFIX]
writes PREFIX_<filter>.png for each filter group and PREFIX_feasible_sets.png
(PREFIX defaults to MAP without .h5). Needs python3-matplotlib and python3-h5py.
"""
import argparse
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def attr_str(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def filter_groups(f):
    return [k for k in f.keys() if isinstance(f[k], h5py.Group) and "speed" in f[k]]


def plot_speed(f, name, neighbors, path):
    g = f[name]
    x, y = g["x"][...], g["y"][...]
    speed = np.ma.masked_where(g["outside"][...] == 0, g["speed"][...])
    D = float(g.attrs["D"])
    lip = float(g.attrs["lipschitz"])
    h = float(g.attrs["spacing"])
    fig = plt.figure(figsize=(11, 4.6))
    ax = fig.add_subplot(1, 2, 1)
    mesh = ax.pcolormesh(x, y, speed, shading="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=r"$|v^*_1|$ (m/s)")
    for p in neighbors:
        ax.add_patch(plt.Circle(p, D, fill=False, color="w", lw=1.2))
        ax.plot(*p, "wx")
    lp, lq = g.attrs["lipschitz_p"], g.attrs["lipschitz_q"]
    ax.plot([lp[0], lq[0]], [lp[1], lq[1]], "r.", ms=8, label="largest |dv*|/|dp|")
    ax.set_aspect("equal")
    ax.set_xlabel(r"$p_{1,x}$ (m)")
    ax.set_ylabel(r"$p_{1,y}$ (m)")
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title(f"{name} ({attr_str(g.attrs['type'])}): max |dv*|/|dp| = {lip:.3g} 1/s, h = {h:.3g} m",
                 fontsize=9)
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    X, Y = np.meshgrid(x, y)
    ax3.plot_surface(X, Y, speed.filled(np.nan), cmap="viridis", linewidth=0, antialiased=False,
                     rstride=1, cstride=1)
    ax3.set_xlabel(r"$p_{1,x}$")
    ax3.set_ylabel(r"$p_{1,y}$")
    ax3.set_zlabel(r"$|v^*_1|$")
    ax3.view_init(elev=35, azim=-60)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def plot_feasible(f, names, path):
    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    colors = {"rp": "tab:blue", "rprf": "tab:orange", "conventional": "tab:green"}
    point = None
    box = 3.0
    for name in names:
        g = f[name]
        if "feasible_set" not in g:
            continue
        fs = g["feasible_set"]
        point = fs["point"][...]
        verts = fs["vertices"][...]
        kind = attr_str(g.attrs["type"])
        c = colors.get(kind, "k")
        label = f"{name}: d = {float(fs.attrs['d']):.4g}"
        if len(verts):
            poly = np.vstack([verts, verts[:1]])
            ax.fill(poly[:, 0], poly[:, 1], color=c, alpha=0.25)
            ax.plot(poly[:, 0], poly[:, 1], color=c, lw=1.5, label=label)
            box = max(box, float(np.abs(verts).max()))
        vs = fs["v_star"][...]
        ax.plot(*vs, "o", color=c, ms=6)
        # Constraint lines g . v = c.
        for k, (gx, gy, cc) in enumerate(fs["lines"][...]):
            t = np.linspace(-4, 4, 2)
            if abs(gy) > abs(gx):
                xs = t
                ys = (cc - gx * t) / gy
            else:
                ys = t
                xs = (cc - gy * t) / gx
            ax.plot(xs, ys, color=c, lw=0.6, ls="--")
            tag = ("R" if kind == "rprf" else "S") + str(k + 1)
            mid = np.array([xs.mean(), ys.mean()])
            ax.annotate(tag, mid, color=c, fontsize=7)
    vc = f[names[0]].attrs["v_c"]
    ax.plot(*vc, "k*", ms=10, label=r"$v^c$")
    ax.axhline(0, color="0.7", lw=0.5)
    ax.axvline(0, color="0.7", lw=0.5)
    ax.set_xlim(-3, 3)
    ax.set_ylim(-3, 3)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$v^*_x$ (m/s)")
    ax.set_ylabel(r"$v^*_y$ (m/s)")
    if point is not None:
        ax.set_title(f"feasible sets at p1 = [{point[0]:g}, {point[1]:g}] (dots: v*)", fontsize=9)
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("map", help="HDF5 file written by `safeqp map`")
    ap.add_argument("-o", "--prefix", help="output prefix (default: MAP without .h5)")
    args = ap.parse_args()
    prefix = args.prefix or os.path.splitext(args.map)[0]
    with h5py.File(args.map, "r") as f:
        names = filter_groups(f)
        if not names:
            sys.exit(f"{args.map}: no filter maps in this file")
        neighbors = f["neighbors"][...]
        for name in names:
            out = f"{prefix}_{name}.png"
            plot_speed(f, name, neighbors, out)
            print(out)
        if any("feasible_set" in f[n] for n in names):
            out = f"{prefix}_feasible_sets.png"
            plot_feasible(f, names, out)
            print(out)


if __name__ == "__main__":
    main()
