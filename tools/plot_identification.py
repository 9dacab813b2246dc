#!/usr/bin/python3
"""Plot a `safeqp identify --report REPORT.h5` file.

usage: tools/plot_identification.py REPORT.h5 [-o PREFIX] [--segments N]

writes PREFIX_signals.png: per segment (first N, estimation and validation) and
output, the measured signal against the identified model and every compared
model, as velocity (for position data the step-mean velocity (p_k+1 - p_k)/h_k,
the signal the fit minimises) with the input v* dashed; and PREFIX_orders.png:
estimation and validation fit % over the orders tried. Needs python3-matplotlib
and python3-h5py.
"""
import argparse
import json

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def strings(v):
    return [text(x) for x in v]


def velocity(t, y, position):
    if not position:
        return t, y
    h = np.diff(t)[:, None]
    return t[:-1], np.diff(y, axis=0) / h


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("report")
    ap.add_argument("-o", "--prefix", default=None)
    ap.add_argument("--segments", type=int, default=6)
    a = ap.parse_args()
    prefix = a.prefix or a.report.rsplit(".", 1)[0]
    with h5py.File(a.report, "r") as f:
        position = bool(f.attrs["position"])
        inputs = strings(f.attrs["inputs"])
        outputs = strings(f.attrs["outputs"])
        models = strings(f.attrs["models"])
        report = json.loads(text(f.attrs["report_json"]))
        segs = sorted(f["segments"].keys(), key=int)
        # Estimation segments first, then validation, at most N.
        segs = sorted(segs, key=lambda k: (text(f["segments"][k].attrs["set"]) != "estimation", int(k)))
        segs = segs[:a.segments]
        p = len(outputs)
        fig, axes = plt.subplots(len(segs), p, figsize=(6 * p, 2.4 * len(segs)), squeeze=False)
        for row, k in enumerate(segs):
            g = f["segments"][k]
            t = g["t"][()]
            u = g["u"][()]
            y = g["y"][()]
            tv, yv = velocity(t, y, position)
            sims = [("identified", g["y_hat"][()])]
            for name in models[1:]:
                if "y_" + name in g:
                    sims.append((name, g["y_" + name][()]))
            for c in range(p):
                ax = axes[row][c]
                ax.plot(tv, yv[:, c], color="black", lw=1.2, label="measured")
                for i, (name, ys) in enumerate(sims):
                    _, sv = velocity(t, ys, position)
                    ax.plot(tv, sv[:, c], lw=1.0, label=name, color=["tab:blue", "tab:red", "tab:green"][i % 3])
                ax.step(t, u[:, c], where="post", color="gray", ls="--", lw=0.8, label=inputs[c] + " (v*)")
                ax.set_title(f"{text(g.attrs['set'])} segment {k}, {text(g.attrs['record'])}: {outputs[c]}",
                             fontsize=9)
                ax.set_ylabel("m/s")
                if row == 0 and c == 0:
                    ax.legend(fontsize=7, loc="upper right")
        axes[-1][0].set_xlabel("t (s)")
        fig.tight_layout()
        fig.savefig(prefix + "_signals.png", dpi=110)
        plt.close(fig)

        orders = [o for o in report["orders"] if o["ok"]]
        if orders:
            fig, ax = plt.subplots(figsize=(6, 3.5))
            axes_ids = sorted({o["axis"] for o in orders})
            for axis in axes_ids:
                sel = [o for o in orders if o["axis"] == axis]
                label = "" if axis < 0 else f" ({outputs[axis]})"
                ax.plot([o["order"] for o in sel], [o["estimation_fit"] for o in sel], "o-", label="estimation" + label)
                ax.plot([o["order"] for o in sel], [o["validation_fit"] for o in sel], "s--", label="validation" + label)
            ax.set_xlabel("order (states" + (" per axis)" if axes_ids[0] >= 0 else ")"))
            ax.set_ylabel("fit %")
            ax.set_title(f"selected order {report['selected_order']} by {report['selection']}")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            fig.tight_layout()
            fig.savefig(prefix + "_orders.png", dpi=110)
            plt.close(fig)
    print("wrote", prefix + "_signals.png", prefix + "_orders.png")


if __name__ == "__main__":
    main()
