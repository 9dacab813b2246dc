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
    outside = []  # tags of rows whose line misses the view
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
        # Constraint lines g . v = c, clipped to the view; a row none of whose
        # line carries an edge of the set is redundant (dotted, said in its tag).
        for k, (gx, gy, cc) in enumerate(fs["lines"][...]):
            seg = clip_line(gx, gy, cc, 3.0)
            tag = ("R" if kind == "rprf" else "S") + str(k + 1)
            on = np.abs(verts @ np.array([gx, gy]) - cc) <= 1e-6 * max(1.0, abs(cc)) if len(verts) else []
            redundant = len(verts) > 0 and int(np.sum(on)) < 2
            if seg is None:
                outside.append(tag + (" (redundant)" if redundant else ""))
                continue
            ax.plot(seg[:, 0], seg[:, 1], color=c, lw=0.6, ls=":" if redundant else "--")
            # The tag sits at the end of the visible segment with the larger y
            # (then x), staggered along the line so tags of lines through one
            # corner of the set do not overlap.
            end = seg[np.lexsort((seg[:, 0], seg[:, 1]))[-1]]
            other = seg[0] if np.allclose(end, seg[1]) else seg[1]
            pos = end + (0.06 + 0.07 * (k % 3)) * (other - end)
            ax.annotate(tag + (" (redundant)" if redundant else ""), pos, color=c, fontsize=7,
                        ha="center", va="center",
                        bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 0.5})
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
    if outside:
        ax.text(0.98, 0.02, "outside the view: " + ", ".join(outside), transform=ax.transAxes,
                ha="right", va="bottom", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def clip_line(gx, gy, c, half):
    """The segment of {g . v = c} inside the square [-half, half]^2, or None."""
    pts = []
    for fixed in (-half, half):
        if abs(gy) > 1e-12:  # v_x = fixed
            y = (c - gx * fixed) / gy
            if -half <= y <= half:
                pts.append((fixed, y))
        if abs(gx) > 1e-12:  # v_y = fixed
            x = (c - gy * fixed) / gx
            if -half <= x <= half:
                pts.append((x, fixed))
    pts = np.unique(np.round(np.array(pts), 12), axis=0) if pts else np.zeros((0, 2))
    if len(pts) < 2:
        return None
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    i, j = np.unravel_index(np.argmax(d), d.shape)
    return pts[[i, j]]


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
