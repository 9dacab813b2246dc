#!/usr/bin/python3
"""Identification benchmark: CPU time and fit of `safeqp identify` on fixed cases.

usage: bench/ident/ident_bench.py [--safeqp build/apps/safeqp] [--baseline OLD_SAFEQP]
           [--repetitions 3] [--only NAME]... [--out RESULT.json]

Cases (configs in bench/ident/, logs made by tools/make_synthetic_log.py into a
temporary directory, the shipped ones from identification/data/):

  irregular   1 agent, 800 estimation + 400 validation samples, lognormal steps
              (sigma 0.6 around 50 ms, clipped to 16-600 ms, sample clock 0.2 ms,
              timestamps written with 7 decimals: about 500 distinct steps),
              positions with 1 mm noise, order range [2, 10] by BIC
  irregular_1start  the irregular case with model.starts: 1 (one initial point per
              order, the fit of the code before the multi-start; the baseline
              binary runs it without the key)
  regular     the same log generator and seed with constant 50 ms steps (one
              distinct step), same config: what irregular sampling costs
  real        identification/data/crazyflie_real.yaml (the paper's log, [2, 10])
  real_diag   identification/data/crazyflie_real_diagonal.yaml
  synth_clean identification/data/synthetic_clean.yaml (order 8)
  synth_noisy identification/data/synthetic_noisy.yaml (order 8)
  synth_irregular identification/data/synthetic_irregular.yaml (order 8, 1e-7 s timestamps)

Each repetition runs `safeqp identify CONFIG -o MODEL --json` as a child process;
its CPU time (user + system, getrusage of the children) and wall time are
recorded, and the fit figures are read from the JSON report. With --baseline
the same cases run with a second binary, repetitions alternating with the
first, so both see the same machine load; the summary gives the median CPU
time of each and their ratio. The load average is printed with the results.
"""
import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HERE = os.path.join(ROOT, "bench", "ident")
DATA = os.path.join(ROOT, "identification", "data")
GEN = os.path.join(ROOT, "tools", "make_synthetic_log.py")

LOG_ARGS = ["--agents", "1", "--est", "800", "--val", "400", "--pos-noise", "0.001", "--seed", "5"]
IRREGULAR = ["--log-jitter", "0.6", "--step-min", "0.016", "--step-max", "0.6", "--tick", "2e-4", "--decimals", "7"]
REGULAR = ["--jitter", "0", "--decimals", "7"]


def cases(tmp):
    """name -> (config for the current binary, config for the baseline binary)."""
    out = {}
    for name, log, extra, starts in (("irregular", "irregular", IRREGULAR, None),
                                     ("irregular_1start", "irregular", IRREGULAR, 1),
                                     ("regular", "regular", REGULAR, None)):
        path = os.path.join(tmp, log + ".txt")
        if not os.path.exists(path):
            subprocess.run([sys.executable, GEN, "-o", path] + LOG_ARGS + extra, check=True)
        with open(os.path.join(HERE, "irregular.yaml")) as f:
            text = f.read().replace("file: irregular.txt", "file: " + log + ".txt")
        text = text.replace("SPEC_MODEL", os.path.join(ROOT, "scenarios", "models", "crazyflie.yaml"))
        base = os.path.join(tmp, name + "_baseline.yaml")
        with open(base, "w") as f:
            f.write(text)
        cur = base
        if starts is not None:
            cur = os.path.join(tmp, name + ".yaml")
            with open(cur, "w") as f:
                f.write(text.replace("selection: bic}", f"selection: bic, starts: {starts}}}"))
        out[name] = (cur, base)
    for name, cfg in (("real", "crazyflie_real.yaml"), ("real_diag", "crazyflie_real_diagonal.yaml"),
                      ("synth_clean", "synthetic_clean.yaml"), ("synth_noisy", "synthetic_noisy.yaml"),
                      ("synth_irregular", "synthetic_irregular.yaml")):
        path = os.path.join(DATA, cfg)
        out[name] = (path, path)
    return out


def distinct_steps(cfg):
    """Distinct step lengths (to 1e-9 s) and samples of the log of a generated case."""
    with open(cfg) as f:
        line = next((l for l in f if l.strip().startswith("file:")), None)
    if line is None:
        return None
    log = os.path.join(os.path.dirname(cfg), line.split(":", 1)[1].split("#")[0].strip())
    if not os.path.exists(log) or not log.endswith(".txt"):
        return None
    ts = []
    with open(log) as f:
        next(f)
        for line in f:
            ts.append((line.split()[1], float(line.split()[2])))
    per = {}
    for rec, t in ts:
        per.setdefault(rec, []).append(t)
    steps = {round((b - a) * 1e9) for t in per.values() for a, b in zip(t, t[1:])}
    return len(steps), len(ts)


def run_once(binary, cfg, tmp):
    model = os.path.join(tmp, "model.yaml")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    p = subprocess.run([binary, "identify", cfg, "-o", model, "--json"], capture_output=True, text=True)
    wall = time.monotonic() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    rep = {}
    if p.stdout.strip():
        try:
            rep = json.loads(p.stdout)
        except json.JSONDecodeError:
            rep = {}
    if p.returncode == 2 or not rep:
        raise SystemExit(f"{binary} identify {cfg}: exit {p.returncode}\n{p.stderr}")
    fit = rep.get("fit", [{}])[0]
    est = fit.get("estimation", {}).get("all", {}).get("velocity", {}).get("fit_percent", [])
    val = fit.get("validation", {}).get("all", {}).get("velocity", {}).get("fit_percent", [])
    return {"cpu": cpu, "wall": wall, "rc": p.returncode, "order": rep.get("selected_order"),
            "est_fit": est, "val_fit": val, "converged": rep.get("ceres", {}).get("converged"),
            "final_cost": rep.get("ceres", {}).get("final_cost")}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--safeqp", default=os.path.join(ROOT, "build", "apps", "safeqp"))
    ap.add_argument("--baseline", help="a second safeqp binary measured in the same run")
    ap.add_argument("--repetitions", type=int, default=3)
    ap.add_argument("--only", action="append", help="run only these cases")
    ap.add_argument("--out", help="write the raw results as JSON")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="safeqp_ident_bench_")
    try:
        all_cases = cases(tmp)
        names = [n for n in all_cases if not a.only or n in a.only]
        binaries = [("current", a.safeqp)] + ([("baseline", a.baseline)] if a.baseline else [])
        results = {}
        for name in names:
            for label, _ in binaries:
                results[(name, label)] = []
            for rep in range(a.repetitions):
                for label, binary in binaries if rep % 2 == 0 else binaries[::-1]:
                    r = run_once(binary, all_cases[name][0 if label == "current" else 1], tmp)
                    results[(name, label)].append(r)
                    print(f"  {name:12s} {label:9s} rep {rep}: cpu {r['cpu']:7.2f} s wall {r['wall']:7.2f} s "
                          f"order {r['order']} rc {r['rc']}", file=sys.stderr, flush=True)
        load = os.getloadavg()
        print(f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}; {os.cpu_count()} cores; "
              f"median of {a.repetitions} runs")
        print("| case | binary | distinct steps / samples | median CPU s | median wall s | order | est fit % | "
              "val fit % | converged | final cost |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for name in names:
            ds = distinct_steps(all_cases[name][1])
            for label, _ in binaries:
                rs = results[(name, label)]
                r = rs[-1]
                fmt = lambda v: " / ".join(f"{x:.3f}" for x in v) if v else "-"
                print(f"| {name} | {label} | {'-' if ds is None else f'{ds[0]} / {ds[1]}'} | "
                      f"{statistics.median(x['cpu'] for x in rs):.2f} | {statistics.median(x['wall'] for x in rs):.2f} | "
                      f"{r['order']} | {fmt(r['est_fit'])} | {fmt(r['val_fit'])} | {r['converged']} | "
                      f"{r['final_cost']:.9g} |")
            if a.baseline:
                cur = statistics.median(x["cpu"] for x in results[(name, "current")])
                base = statistics.median(x["cpu"] for x in results[(name, "baseline")])
                print(f"|  | ratio baseline / current CPU | | {base / cur:.2f} | | | | | | |")
        if a.out:
            with open(a.out, "w") as f:
                json.dump({"load": load, "results": {f"{n}/{l}": v for (n, l), v in results.items()}}, f, indent=1)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
