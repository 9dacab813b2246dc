#!/usr/bin/python3
"""Plot a `safeqp sweep` results table.

usage: tools/plot_sweep.py RESULTS.h5 [-o PREFIX] [--x K] [--y K] [--metric NAME]
  With two (or more) numeric parameters: one heatmap per filter over parameters
  --x and --y (indices into parameter_paths, default 0 and 1) of the collision flag
  and of --metric (default min_distance), PREFIX_heatmap.png.
  Always: histograms of min_distance and max_vstar_rate per filter, PREFIX_hist.png.
Needs python3-matplotlib and python3-h5py.
"""
import argparse
import os

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def strs(a):
    return [x.decode() if isinstance(x, bytes) else str(x) for x in a]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results")
    ap.add_argument("-o", "--prefix")
    ap.add_argument("--x", type=int, default=0)
    ap.add_argument("--y", type=int, default=1)
    ap.add_argument("--metric", default="min_distance")
    args = ap.parse_args()
    prefix = args.prefix or os.path.splitext(args.results)[0]
    with h5py.File(args.results, "r") as f:
        g = f["results"]
        filters = strs(g.attrs["filter_names"])
        paths = strs(g.attrs["parameter_paths"])
        fidx = g["filter"][...]
        status = strs(g["status"][...])
        ok = np.array([s == "completed" for s in status])
        params = [g["param"][str(k)][...] for k in range(len(paths))]
        numeric = [p.dtype.kind == "f" for p in params]
        metric = g[args.metric][...]
        collision = g["collision"][...]
        rate = g["max_vstar_rate"][...]
        if len(paths) >= 2 and numeric[args.x] and numeric[args.y]:
            xs, ys = np.unique(params[args.x]), np.unique(params[args.y])
            fig, axes = plt.subplots(2, len(filters), figsize=(4.6 * len(filters), 8), squeeze=False)
            for c, name in enumerate(filters):
                sel = (fidx == c) & ok
                for row, (values, label, cmap) in enumerate(
                        [(collision, "collision", "Reds"), (metric, args.metric, "viridis")]):
                    grid = np.full((len(ys), len(xs)), np.nan)
                    for v, px, py in zip(values[sel], params[args.x][sel], params[args.y][sel]):
                        grid[np.searchsorted(ys, py), np.searchsorted(xs, px)] = v
                    ax = axes[row, c]
                    kw = {"vmin": 0, "vmax": 1} if label == "collision" else {}
                    m = ax.pcolormesh(xs, ys, grid, shading="nearest", cmap=cmap, **kw)
                    fig.colorbar(m, ax=ax, label=label)
                    ax.set_xlabel(paths[args.x])
                    ax.set_ylabel(paths[args.y])
                    rate_txt = ""
                    if label == "collision":
                        rate_txt = f": {100 * np.nanmean(grid):.0f} % collide"
                    ax.set_title(f"{name} {label}{rate_txt}", fontsize=9)
            fig.tight_layout()
            fig.savefig(prefix + "_heatmap.png", dpi=120)
            plt.close(fig)
            print(prefix + "_heatmap.png")
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
        for c, name in enumerate(filters):
            sel = (fidx == c) & ok
            axes[0].hist(g["min_distance"][...][sel], bins=30, alpha=0.6, label=name)
            axes[1].hist(rate[sel], bins=30, alpha=0.6, label=name)
        axes[0].set_xlabel("min distance (m)")
        axes[1].set_xlabel("max |dv*|/dt (m/s^2)")
        for ax in axes:
            ax.set_ylabel("runs")
            ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(prefix + "_hist.png", dpi=120)
        plt.close(fig)
        print(prefix + "_hist.png")


if __name__ == "__main__":
    main()
