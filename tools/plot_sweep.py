#!/usr/bin/python3
"""Plot a `safeqp sweep` results table.

usage: tools/plot_sweep.py RESULTS.h5 [-o PREFIX] [--x AXIS] [--y AXIS] [--metric NAME]
                           [--stat mean|median|min|max] [--vector component|norm]
                           [--json [FILE]]

Axes. Every parameter of the table becomes one or more plot axes: a number is one
axis; a vector value ("[-2, 2]", e.g. an axis over agents[0].position) is one axis
per component ("agents[0].position[1]", --vector component, the default) or one
axis of its Euclidean norm ("|agents[0].position|", --vector norm); any other text
(a model file, a name) is a categorical axis. An axis with more than 40 distinct
values (a random parameter) is binned into 20 bins (logarithmic when its values
span more than a factor of 20), and says so. --x and --y pick two axes by index or
name; by default the first two axes that vary.

Aggregation. A cell of the heatmap holds every completed run of that filter whose
plotted axes fall in it, whatever the values of the axes not plotted: the
collision flag (and any 0/1 metric) is drawn as the rate in % of those runs,
--metric (default min_distance) as their --stat (default mean). The title names
the axes aggregated over and the runs per cell; cells are annotated with their
count when it varies or exceeds 1. Runs that did not complete (status other than
completed) are left out and counted in the title.

Figures. PREFIX_heatmap_<filter>.png per filter (collision rate and metric),
PREFIX_heatmap_<a>_minus_<b>.png (rp minus rprf when the table has both, else the
first two filters), or the same as line plots PREFIX_line.png when only one axis
varies; always PREFIX_hist.png (min_distance and max_vstar_rate per filter). Axis
labels carry the parameter paths and the units stored in the file (attribute unit
of each /results/param/<k> and metric).

--json writes the numbers drawn (cell values, counts, overall rates) to FILE, or
to stdout when FILE is - or omitted (the figure names then go to stderr).
Needs python3-matplotlib and python3-h5py.
"""
import argparse
import json
import math
import os
import re
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

MAX_CATEGORIES = 40  # more distinct values than this: binned
BINS = 20
ANNOTATE_CELLS = 225  # annotate counts on grids up to 15 x 15


def strs(a):
    return [x.decode() if isinstance(x, bytes) else str(x) for x in np.atleast_1d(a)]


def attr(obj, name, default=""):
    if name not in obj.attrs:
        return default
    v = obj.attrs[name]
    return v.decode() if isinstance(v, bytes) else (str(v) if isinstance(v, str) else v)


def unit_of(ds, default=""):
    """A column's unit for a label: its `units` attribute ("unit" in older files), "" when
    dimensionless ("1")."""
    u = attr(ds, "units", attr(ds, "unit", default))
    return "" if u == "1" else u


def parse_vector(text):
    """[a, b, ...] (YAML flow text of numbers) -> list of floats, else None."""
    m = re.fullmatch(r"\s*\[(.*)\]\s*", text)
    if not m:
        return None
    parts = [p.strip() for p in m.group(1).split(",")] if m.group(1).strip() else []
    try:
        return [float(p) for p in parts]
    except ValueError:
        return None


def with_unit(name, unit):
    return f"{name} ({unit})" if unit else name


class Axis:
    """One plot axis: a value per run, its distinct levels and a label."""

    def __init__(self, name, unit, values, kind, labels=None):
        self.name, self.unit, self.kind = name, unit, kind
        self.values = np.asarray(values, dtype=float)  # per run (category index for text)
        self.labels = labels  # category names (kind == "category")
        finite = self.values[np.isfinite(self.values)]
        levels = np.unique(finite)
        self.binned = False
        if kind != "category" and len(levels) > MAX_CATEGORIES:
            lo, hi = levels[0], levels[-1]
            self.log = lo > 0 and hi / lo > 20
            edges = (np.geomspace(lo, hi, BINS + 1) if self.log
                     else np.linspace(lo, hi, BINS + 1))
            self.edges = edges
            idx = np.clip(np.searchsorted(edges, self.values, side="right") - 1, 0, BINS - 1)
            idx = np.where(np.isfinite(self.values), idx, -1)
            self.index = idx
            centers = np.sqrt(edges[:-1] * edges[1:]) if self.log else 0.5 * (edges[:-1] + edges[1:])
            self.levels = centers
            self.binned = True
        else:
            self.levels = levels
            self.index = np.where(np.isfinite(self.values),
                                  np.searchsorted(levels, self.values), -1)

    @property
    def label(self):
        base = with_unit(self.name, self.unit)
        if self.binned:
            base += f", {BINS} {'log ' if self.log else ''}bins"
        return base

    def varies(self):
        return len(self.levels) > 1

    def value_text(self):
        """The single value of an axis that does not vary."""
        if self.labels is not None:
            return self.labels[int(self.levels[0])] if len(self.levels) else "-"
        return f"{self.levels[0]:.4g}" if len(self.levels) else "-"

    def describe(self):
        d = {"name": self.name, "unit": self.unit, "kind": self.kind,
             "binned": self.binned, "levels": clean(self.levels)}
        if self.labels is not None:
            d["labels"] = self.labels
        if self.binned:
            d["edges"] = clean(self.edges)
        return d


def build_axes(g, paths, vector_mode):
    axes = []
    for k, path in enumerate(paths):
        ds = g["param"][str(k)]
        unit = unit_of(ds)
        raw = ds[...]
        if raw.dtype.kind in "fiub":
            axes.append(Axis(path, unit, raw, "scalar"))
            continue
        text = strs(raw)
        vecs = [parse_vector(t) for t in text]
        if all(v is not None for v in vecs) and len({len(v) for v in vecs}) == 1 and vecs[0]:
            arr = np.array(vecs, dtype=float)
            if vector_mode == "norm":
                axes.append(Axis(f"|{path}|", unit, np.linalg.norm(arr, axis=1), "norm"))
            else:
                for c in range(arr.shape[1]):
                    axes.append(Axis(f"{path}[{c}]", unit, arr[:, c], "component"))
            continue
        cats = sorted(set(text))
        axes.append(Axis(path, unit, [cats.index(t) for t in text], "category",
                         labels=[os.path.basename(c) if "/" in c else c for c in cats]))
    return axes


def pick_axis(axes, spec, default):
    if spec is None:
        return default
    if re.fullmatch(r"\d+", spec):
        k = int(spec)
        if k >= len(axes):
            sys.exit(f"plot_sweep: axis index {k} out of range; axes: "
                     + ", ".join(f"{i}: {a.name}" for i, a in enumerate(axes)))
        return k
    for i, a in enumerate(axes):
        if a.name == spec:
            return i
    sys.exit(f"plot_sweep: no axis named {spec!r}; axes: "
             + ", ".join(f"{i}: {a.name}" for i, a in enumerate(axes)))


def clean(x):
    """numpy -> JSON-ready lists with NaN as null."""
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        v = float(a)
        return v if math.isfinite(v) else None
    return [clean(v) for v in a]


STATS = {"mean": np.mean, "median": np.median, "min": np.min, "max": np.max}


def aggregate(values, sel, ix, iy, shape, stat):
    """Per cell (iy, ix) of the selected runs: count and stat of the finite values."""
    count = np.zeros(shape, dtype=int)
    out = np.full(shape, np.nan)
    buckets = {}
    for r in np.nonzero(sel)[0]:
        if ix[r] < 0 or iy[r] < 0:
            continue
        key = (iy[r], ix[r])
        count[key] += 1
        if np.isfinite(values[r]):
            buckets.setdefault(key, []).append(values[r])
    for key, vs in buckets.items():
        out[key] = STATS[stat](vs)
    return count, out


def count_text(count, unit="cell"):
    nz = count[count > 0]
    if nz.size == 0:
        return "no runs"
    lo, hi = int(nz.min()), int(nz.max())
    return (f"{lo} run{'s' if lo != 1 else ''} per {unit}" if lo == hi
            else f"{lo}-{hi} runs per {unit}")


def draw_grid(ax, fig, xa, ya, grid, count, cmap, label, vmin=None, vmax=None, annotate=True,
              binary=False):
    xs = np.arange(len(xa.levels)) if xa.kind == "category" or xa.binned else xa.levels
    ys = np.arange(len(ya.levels)) if ya.kind == "category" or ya.binned else ya.levels
    m = ax.pcolormesh(xs, ys, np.ma.masked_invalid(grid), shading="nearest", cmap=cmap,
                      vmin=vmin, vmax=vmax)
    cb = fig.colorbar(m, ax=ax, label=label)
    if binary:
        cb.set_ticks([25, 75])
        cb.set_ticklabels(["no", "yes"])
    for a, vals, setter, lim in ((xa, xs, ax.set_xticks, ax.set_xticklabels),
                                 (ya, ys, ax.set_yticks, ax.set_yticklabels)):
        if a.kind == "category":
            setter(vals)
            lim(a.labels, fontsize=7)
        elif a.binned:
            step = max(1, len(vals) // 5)
            setter(vals[::step])
            lim([f"{v:.3g}" for v in a.levels[::step]], fontsize=7)
        elif len(vals) <= 12:
            setter(vals)
            lim([f"{v:.4g}" for v in vals], fontsize=8)
    # Cells without a completed run stay hatched.
    ax.patch.set_hatch("xx")
    ax.patch.set_edgecolor("0.85")
    ax.set_xlabel(xa.label)
    ax.set_ylabel(ya.label)
    nz = count[count > 0]
    if annotate and grid.size <= ANNOTATE_CELLS and nz.size and (nz.max() > 1 or nz.min() != nz.max()):
        for (iy, ix), n in np.ndenumerate(count):
            if n > 0:
                ax.text(xs[ix], ys[iy], str(n), ha="center", va="center", fontsize=6, color="0.2")


def pick_pair(filters):
    if "rp" in filters and "rprf" in filters:
        return filters.index("rp"), filters.index("rprf")
    return (0, 1) if len(filters) >= 2 else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results")
    ap.add_argument("-o", "--prefix")
    ap.add_argument("--x", help="axis index or name (default: the first axis that varies)")
    ap.add_argument("--y", help="axis index or name (default: the second axis that varies)")
    ap.add_argument("--metric", default="min_distance")
    ap.add_argument("--stat", choices=sorted(STATS), default="mean")
    ap.add_argument("--vector", choices=["component", "norm"], default="component")
    ap.add_argument("--json", nargs="?", const="-", metavar="FILE")
    args = ap.parse_args()
    prefix = args.prefix or os.path.splitext(args.results)[0]
    say = (lambda s: print(s, file=sys.stderr)) if args.json == "-" else print
    try:
        f = h5py.File(args.results, "r")
    except OSError as e:
        print(f"plot_sweep: {args.results}: cannot open ({e})", file=sys.stderr)
        sys.exit(2)
    with f:
        if "results" not in f:
            print(f"plot_sweep: {args.results}: not a safeqp sweep results file (no /results)",
                  file=sys.stderr)
            sys.exit(2)
        g = f["results"]
        filters = strs(g.attrs["filter_names"])
        paths = strs(g.attrs["parameter_paths"]) if "parameter_paths" in g.attrs else []
        # Filter names per run (older tables: indices into filter_names).
        fcol = g["filter"][...]
        fidx = (np.array([filters.index(n) for n in strs(fcol)])
                if h5py.check_string_dtype(g["filter"].dtype) is not None else fcol)
        status = strs(g["status"][...])
        ok = np.array([s == "completed" for s in status])
        if args.metric not in g or g[args.metric].ndim != 1 or g[args.metric].dtype.kind not in "fiub":
            names = [k for k in g if isinstance(g[k], h5py.Dataset) and g[k].ndim == 1
                     and g[k].dtype.kind in "fiub"]
            print(f"plot_sweep: no scalar metric {args.metric!r} in {args.results}; "
                  f"metrics: {', '.join(sorted(names))}", file=sys.stderr)
            sys.exit(2)

        def metric(name):
            ds = g[name]
            boolean = int(attr(ds, "boolean", 0)) == 1 or (
                name == "collision" and "unit" not in ds.attrs and "units" not in ds.attrs)
            return ds[...].astype(float), unit_of(ds), boolean

        collision, _, _ = metric("collision")
        mvals, munit, mbool = metric(args.metric)
        axes = build_axes(g, paths, args.vector)
        varying = [i for i, a in enumerate(axes) if a.varies()]
        fixed = [a for a in axes if not a.varies()]
        fixed_txt = ("\nfixed: " + ", ".join(f"{a.name} = {a.value_text()}" for a in fixed[:3])
                     + (", ..." if len(fixed) > 3 else "")) if fixed else ""
        summary = {"fixed": {a.name: a.value_text() for a in fixed}, "file": args.results, "filters": filters, "runs": int(len(status)),
                   "vector_mode": args.vector, "stat": args.stat, "metric": args.metric,
                   "metric_unit": munit, "metric_boolean": mbool,
                   "axes": [a.describe() for a in axes], "per_filter": {}, "figures": []}
        for c, name in enumerate(filters):
            sel = fidx == c
            n_ok = int(np.sum(sel & ok))
            summary["per_filter"][name] = {
                "runs": int(np.sum(sel)), "completed": n_ok,
                "not_completed": int(np.sum(sel & ~ok)),
                "collisions": int(np.nansum(collision[sel & ok])),
                "collision_rate_pct": clean(100.0 * np.nanmean(collision[sel & ok]) if n_ok else np.nan),
            }
        mlabel = (f"{args.metric} rate (%)" if mbool
                  else f"{args.stat} {with_unit(args.metric, munit)}")

        def excluded_note(name):
            k = summary["per_filter"][name]["not_completed"]
            return f"; {k} runs not completed left out" if k else ""

        pair = pick_pair(filters)
        if len(varying) >= 2 or (args.x is not None and args.y is not None):
            xi = pick_axis(axes, args.x, varying[0] if varying else 0)
            yi = pick_axis(axes, args.y, next((v for v in varying if v != xi), None))
            if yi is None or xi == yi:
                sys.exit("plot_sweep: --x and --y must name two different axes")
            xa, ya = axes[xi], axes[yi]
            over = [axes[i].name for i in varying if i not in (xi, yi)]
            over_txt = (f"mean over {', '.join(over)}" if over else "no other axis varies")
            shape = (len(ya.levels), len(xa.levels))
            summary.update({"plot": "heatmap", "x": xa.name, "y": ya.name, "aggregated_over": over})
            grids = {}
            for c, name in enumerate(filters):
                sel = (fidx == c) & ok
                count, rate = aggregate(collision, sel, xa.index, ya.index, shape, "mean")
                rate = 100.0 * rate
                _, mgrid = aggregate(mvals, sel, xa.index, ya.index, shape,
                                     "mean" if mbool else args.stat)
                if mbool:
                    mgrid = 100.0 * mgrid
                grids[name] = (count, rate, mgrid)
                pf = summary["per_filter"][name]
                pf["cells"] = {"count": count.tolist(), "collision_rate_pct": clean(rate),
                               "metric": clean(mgrid)}
                fig, axs = plt.subplots(1, 2, figsize=(10.5, 4.3))
                binary = count.max() <= 1
                cmap = ListedColormap(["#dce9f5", "#c0392b"]) if binary else "Reds"
                draw_grid(axs[0], fig, xa, ya, rate, count, cmap, "collision" if binary
                          else "collision rate (%)", 0, 100, binary=binary)
                axs[0].set_title(f"{name}: collision rate {pf['collision_rate_pct']:.1f} % "
                                 f"({pf['collisions']} of {pf['completed']} runs)\n"
                                 f"{count_text(count)}, {over_txt}{excluded_note(name)}{fixed_txt}",
                                 fontsize=8)
                draw_grid(axs[1], fig, xa, ya, mgrid, count, "viridis", mlabel,
                          *((0, 100) if mbool else (None, None)))
                axs[1].set_title(f"{name}: {mlabel}\n{count_text(count)}, "
                                 f"{over_txt.replace('mean', args.stat if not mbool else 'mean')}",
                                 fontsize=8)
                fig.tight_layout()
                out = f"{prefix}_heatmap_{name}.png"
                fig.savefig(out, dpi=110)
                plt.close(fig)
                summary["figures"].append(out)
                say(out)
            if pair is not None:
                a, b = filters[pair[0]], filters[pair[1]]
                ca, ra, ma = grids[a]
                cb_, rb, mb = grids[b]
                both = (ca > 0) & (cb_ > 0)
                dr = np.where(both, ra - rb, np.nan)
                dm = np.where(both, ma - mb, np.nan)
                summary["difference"] = {"minuend": a, "subtrahend": b,
                                         "collision_rate_pct": clean(dr), "metric": clean(dm)}
                fig, axs = plt.subplots(1, 2, figsize=(10.5, 4.3))
                draw_grid(axs[0], fig, xa, ya, dr, np.minimum(ca, cb_), "RdBu_r",
                          f"collision rate {a} - {b} (points of %)", -100, 100, annotate=False)
                diff_rate = (summary["per_filter"][a]["collision_rate_pct"] or 0) - (
                    summary["per_filter"][b]["collision_rate_pct"] or 0)
                axs[0].set_title(f"collision rate, {a} minus {b}: {diff_rate:+.1f} points overall\n"
                                 f"{over_txt}", fontsize=8)
                lim = np.nanmax(np.abs(dm)) if np.isfinite(dm).any() else 1.0
                lim = lim if lim > 0 else 1.0
                draw_grid(axs[1], fig, xa, ya, dm, np.minimum(ca, cb_), "RdBu_r",
                          f"{mlabel}: {a} - {b}", -lim, lim, annotate=False)
                axs[1].set_title(f"{mlabel}, {a} minus {b}\n{over_txt}", fontsize=8)
                fig.tight_layout()
                out = f"{prefix}_heatmap_{a}_minus_{b}.png"
                fig.savefig(out, dpi=110)
                plt.close(fig)
                summary["figures"].append(out)
                say(out)
        elif len(varying) == 1 or args.x is not None:
            xi = pick_axis(axes, args.x, varying[0] if varying else 0)
            xa = axes[xi]
            zero = np.zeros(len(status), dtype=int)
            shape = (1, len(xa.levels))
            summary.update({"plot": "line", "x": xa.name, "y": None, "aggregated_over": []})
            fig, axs = plt.subplots(1, 2, figsize=(10.5, 3.8))
            xs = np.arange(len(xa.levels)) if xa.kind == "category" else xa.levels
            for c, name in enumerate(filters):
                sel = (fidx == c) & ok
                count, rate = aggregate(collision, sel, xa.index, zero, shape, "mean")
                _, mgrid = aggregate(mvals, sel, xa.index, zero, shape, "mean" if mbool else args.stat)
                rate, mgrid = 100.0 * rate[0], (100.0 * mgrid[0] if mbool else mgrid[0])
                summary["per_filter"][name]["cells"] = {
                    "count": count[0].tolist(), "collision_rate_pct": clean(rate), "metric": clean(mgrid)}
                pf = summary["per_filter"][name]
                axs[0].plot(xs, rate, "o-", ms=3,
                            label=f"{name}: {pf['collision_rate_pct']:.1f} % of {pf['completed']}")
                axs[1].plot(xs, mgrid, "o-", ms=3, label=name)
                n_txt = count_text(count, "bin" if xa.binned else "value")
            axs[0].set_ylabel("collision rate (%)")
            axs[0].set_ylim(-3, 103)
            axs[1].set_ylabel(mlabel)
            axs[0].set_title(f"collision rate per {'bin' if xa.binned else 'value'} ({n_txt})",
                             fontsize=9)
            axs[1].set_title(f"{mlabel} per {'bin' if xa.binned else 'value'}", fontsize=9)
            for ax in axs:
                ax.set_xlabel(xa.label)
                ax.legend(fontsize=7)
                if xa.kind == "category":
                    ax.set_xticks(xs)
                    ax.set_xticklabels(xa.labels, fontsize=7)
                elif xa.binned and xa.log:
                    ax.set_xscale("log")
            fig.tight_layout()
            out = prefix + "_line.png"
            fig.savefig(out, dpi=110)
            plt.close(fig)
            summary["figures"].append(out)
            say(out)
        else:
            summary.update({"plot": None, "x": None, "y": None, "aggregated_over": []})
        # Histograms over every completed run.
        fig, axs = plt.subplots(1, 2, figsize=(10, 3.8))
        md, rate = g["min_distance"][...], g["max_vstar_rate"][...]
        hist = {}
        for c, name in enumerate(filters):
            sel = (fidx == c) & ok & np.isfinite(md)
            axs[0].hist(md[sel], bins=30, alpha=0.6, label=f"{name} ({int(sel.sum())} runs)")
            sel_r = (fidx == c) & ok & np.isfinite(rate)
            axs[1].hist(rate[sel_r], bins=30, alpha=0.6, label=name)
            hist[name] = {"min_distance_min": clean(np.min(md[sel]) if sel.any() else np.nan),
                          "max_vstar_rate_median": clean(np.median(rate[sel_r]) if sel_r.any() else np.nan)}
        axs[0].set_xlabel(with_unit("min_distance", unit_of(g["min_distance"], "m")))
        axs[1].set_xlabel(with_unit("max_vstar_rate", unit_of(g["max_vstar_rate"], "m/s^2")))
        axs[0].set_title("smallest pair distance of each run", fontsize=9)
        axs[1].set_title("largest |dv*|/dt of each run", fontsize=9)
        for ax in axs:
            ax.set_ylabel("runs")
            ax.legend(fontsize=8)
        fig.tight_layout()
        out = prefix + "_hist.png"
        fig.savefig(out, dpi=110)
        plt.close(fig)
        summary["figures"].append(out)
        summary["histograms"] = hist
        say(out)
    if args.json is not None:
        text = json.dumps(summary, indent=1)
        if args.json == "-":
            print(text)
        else:
            with open(args.json, "w") as fh:
                fh.write(text + "\n")


if __name__ == "__main__":
    main()
