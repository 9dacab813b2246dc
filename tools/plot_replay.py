#!/usr/bin/python3
"""Plot a `safeqp replay CONFIG -o OUT.h5` file.

usage: tools/plot_replay.py OUT.h5 [-o PREFIX] [--model NAME]

writes, per phase, PREFIX_<phase>_trajectories.png: measured against simulated
(closed-loop) x-y trajectories per agent for the chosen model (default: the
first; with a search grid also the closed loop with the best (D_s, alpha_V));
PREFIX_<phase>_vstar.png: the components of v* over time per agent,
logged against recomputed from the logged positions and commands (and the
closed loop's); PREFIX_<phase>_error.png: the closed-loop position error over
time per agent for every model (dashed: with the search's best parameters). Segments (the log cut at long steps) are drawn
separately. Needs python3-matplotlib and python3-h5py.
"""
import argparse

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def segments(g):
    s = g["segment_start"][()]
    return [slice(int(a), int(b)) for a, b in zip(s[:-1], s[1:])]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("file")
    ap.add_argument("-o", "--prefix", default=None, help="output prefix (default: the file without .h5)")
    ap.add_argument("--model", default=None, help="model for the trajectory and v* plots (default: first)")
    args = ap.parse_args()
    prefix = args.prefix or (args.file[:-3] if args.file.endswith(".h5") else args.file)
    with h5py.File(args.file, "r") as f:
        for name in [text(x) for x in f.attrs["phases"]]:
            g = f[name]
            t, p, vs = g["t"][()], g["p"][()], g["v_star"][()]
            vs_rec = g["filter_check/v_star"][()]
            models = [text(x) for x in g.attrs["models"]] if "models" in g.attrs else list(g["models"].keys())
            model = args.model or models[0]
            cl = g["models/" + model + "/closed_loop"]
            p_sim, vs_sim = cl["p"][()], cl["v_star"][()]
            matched = g.get("models/" + model + "/closed_loop_matched")
            if matched is not None:
                p_best, vs_best = matched["p"][()], matched["v_star"][()]
                best = "D_s = %g, alpha_V = %g" % (matched.attrs["D_s"], matched.attrs["alpha_V"])
            agents = p.shape[1]
            title = "%s (%s, D_s = %g, alpha_V = %g)" % (name, text(g.attrs["filter"]), g.attrs["D_s"],
                                                         g.attrs["alpha_V"])
            segs = segments(g)

            fig, axes = plt.subplots(1, agents, figsize=(4.2 * agents, 4.2), squeeze=False)
            for i in range(agents):
                ax = axes[0, i]
                for q, s in enumerate(segs):
                    ax.plot(p[s, i, 0], p[s, i, 1], "k-", lw=1.2, label="measured" if q == 0 else None)
                    ax.plot(p_sim[s, i, 0], p_sim[s, i, 1], "C0--", lw=1.2,
                            label="simulated (%s)" % model if q == 0 else None)
                    if matched is not None:
                        ax.plot(p_best[s, i, 0], p_best[s, i, 1], "C2:", lw=1.4,
                                label="simulated, %s" % best if q == 0 else None)
                    ax.plot(p[s.start, i, 0], p[s.start, i, 1], "ko", ms=4)
                ax.set_title("agent %d" % i)
                ax.set_xlabel("x (m)")
                ax.set_ylabel("y (m)")
                ax.set_aspect("equal", adjustable="datalim")
                ax.grid(alpha=0.3)
            axes[0, 0].legend(fontsize=8)
            fig.suptitle("measured vs closed-loop replay: " + title)
            fig.tight_layout()
            fig.savefig("%s_%s_trajectories.png" % (prefix, name), dpi=120)
            plt.close(fig)

            fig, axes = plt.subplots(agents, 2, figsize=(12, 2.4 * agents), sharex=True, squeeze=False)
            for i in range(agents):
                for a in range(2):
                    ax = axes[i, a]
                    for q, s in enumerate(segs):
                        first = q == 0
                        ax.plot(t[s], vs[s, i, a], "k-", lw=1.0, label="logged" if first else None)
                        ax.plot(t[s], vs_rec[s, i, a], "C3--", lw=1.0,
                                label="recomputed from the log" if first else None)
                        ax.plot(t[s], vs_sim[s, i, a], "C0:", lw=1.0,
                                label="closed loop (%s)" % model if first else None)
                        if matched is not None:
                            ax.plot(t[s], vs_best[s, i, a], "C2-", lw=0.8, alpha=0.7,
                                    label="closed loop, %s" % best if first else None)
                    ax.set_ylabel("agent %d v*_%s (m/s)" % (i, "xy"[a]))
                    ax.grid(alpha=0.3)
            axes[0, 0].legend(fontsize=7)
            for a in range(2):
                axes[-1, a].set_xlabel("t (s)")
            fig.suptitle("v*: " + title + "; filter check rms %.3g m/s" % g["filter_check"].attrs["rms"])
            fig.tight_layout()
            fig.savefig("%s_%s_vstar.png" % (prefix, name), dpi=120)
            plt.close(fig)

            fig, axes = plt.subplots(agents, 1, figsize=(9, 2.2 * agents), sharex=True, squeeze=False)
            for i in range(agents):
                ax = axes[i, 0]
                for k, m in enumerate(models):
                    e = g["models/" + m + "/closed_loop/error"][()]
                    best_e = g.get("models/" + m + "/closed_loop_matched/error")
                    for q, s in enumerate(segs):
                        ax.plot(t[s], e[s, i], color="C%d" % k, lw=1.0, label=m if q == 0 else None)
                        if best_e is not None:
                            ax.plot(t[s], best_e[s, i], color="C%d" % k, lw=1.0, ls="--",
                                    label=m + ", best (D_s, alpha_V)" if q == 0 else None)
                ax.set_ylabel("agent %d |p_sim - p| (m)" % i)
                ax.grid(alpha=0.3)
            axes[0, 0].legend(fontsize=8)
            axes[-1, 0].set_xlabel("t (s)")
            fig.suptitle("closed-loop position error: " + title)
            fig.tight_layout()
            fig.savefig("%s_%s_error.png" % (prefix, name), dpi=120)
            plt.close(fig)
            print("wrote %s_%s_{trajectories,vstar,error}.png" % (prefix, name))


if __name__ == "__main__":
    main()
