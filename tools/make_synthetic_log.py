#!/usr/bin/python3
"""Synthetic flight logs from the identified Crazyflie model of SPEC section 4.

usage: tools/make_synthetic_log.py -o LOG.txt [--agents 3] [--est 600] [--val 300]
           [--rate 20] [--jitter 0.1] [--drop 0.0] [--pos-noise 0] [--vel-noise 0]
           [--log-jitter 0] [--step-min 0] [--step-max inf] [--tick 1e-4] [--decimals 4]
           [--seed 1] [--model scenarios/models/crazyflie.yaml]

Writes a whitespace-delimited log shaped like the real one
(../shared/data/crazyflie-3-agents): one header row, one row per agent per
sample, agents interleaved; columns

    state No t ux uy px py vx vy

state is 55 for the first --est samples of every agent (estimation) and 56
for the next --val samples (validation); u is the velocity reference v*
(piecewise constant, random levels in [-0.6, 0.6] m/s held 0.2 to 1.5 s, so the
input excites every mode); p and v the position and velocity of the model
z' = A z + B u, v = C z, p' = v, simulated *exactly* with u held over each
step (zero-order hold, matrix exponential of the augmented system per step).
Sample times are uneven: t_k+1 - t_k = (1 + jitter * U(-1, 1)) / rate, rounded
to 1e-4 s like a logger's timestamps, and with --drop a fraction of the samples
is missing (the step doubles). With --log-jitter SIGMA the steps are instead
lognormal, t_k+1 - t_k = exp(SIGMA N(0, 1)) / rate clipped to [--step-min,
--step-max] (jitter over orders of magnitude, like a radio-linked logger: e.g.
--log-jitter 0.6 --step-min 0.016 --step-max 0.6), the sample times are
quantised to --tick seconds and written with --decimals decimals (e.g. --tick
1e-7 --decimals 7: timestamps to 1e-7 s, almost every step distinct; --tick
1e-3: about 500 distinct steps in 1200 samples). Gaussian
noise of standard deviation --pos-noise (m) and --vel-noise (m/s) is added to
the written p and v (never to u). Needs python3-numpy and python3-scipy.
"""
import argparse
import os

import numpy as np
from scipy.linalg import expm


def read_model(path):
    """A, B, C of a safeqp model file (the matrices are YAML flow rows)."""
    try:
        import yaml as y
        with open(path) as f:
            doc = y.safe_load(f)
        return (np.array(doc["A"], float), np.array(doc["B"], float), np.array(doc["C"], float))
    except ImportError:
        raise SystemExit("reading a model file needs python3-yaml; omit --model for the SPEC model")


def crazyflie():
    """The model of SPEC section 4 typed in."""
    A = np.zeros((8, 8))
    for i, (a, b) in enumerate([(-1.58, 2.92), (-2.68, 7.18), (-2.56, 6.86), (-2.14, 3.71)]):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[a, b], [-b, a]]
    B = np.zeros((8, 2))
    B[0:4, 0] = [1.65, 0.65, 1.5, 0.92]
    B[4:8, 1] = [1.58, 0.84, 1.51, -2.29]
    C = np.zeros((2, 8))
    C[0, [0, 1, 4, 5]] = [0.78, -1.98, 2.13, 2.41]
    C[1, [2, 3, 6, 7]] = [-2.2, -2.82, -1.51, -0.99]
    return A, B, C


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--agents", type=int, default=3)
    ap.add_argument("--est", type=int, default=600, help="estimation samples per agent (state 55)")
    ap.add_argument("--val", type=int, default=300, help="validation samples per agent (state 56)")
    ap.add_argument("--rate", type=float, default=20.0, help="nominal sample rate, Hz")
    ap.add_argument("--jitter", type=float, default=0.1, help="relative step jitter")
    ap.add_argument("--drop", type=float, default=0.0, help="fraction of missing samples")
    ap.add_argument("--pos-noise", type=float, default=0.0, help="position noise std, m")
    ap.add_argument("--vel-noise", type=float, default=0.0, help="velocity noise std, m/s")
    ap.add_argument("--log-jitter", type=float, default=0.0,
                    help="lognormal step jitter sigma (replaces --jitter when > 0)")
    ap.add_argument("--step-min", type=float, default=0.0, help="shortest step with --log-jitter, s")
    ap.add_argument("--step-max", type=float, default=float("inf"), help="longest step with --log-jitter, s")
    ap.add_argument("--tick", type=float, default=1e-4, help="time quantum of the sample times, s")
    ap.add_argument("--decimals", type=int, default=4, help="decimals of the written timestamps")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--model", help="model file (default: the SPEC section 4 model)")
    a = ap.parse_args()

    A, B, C = read_model(a.model) if a.model else crazyflie()
    nz, m = B.shape
    n = C.shape[0]
    rng = np.random.default_rng(a.seed)
    # Augmented system x = [p; z; u]: x' = M x, exact over a step with u held.
    M = np.zeros((n + nz + m, n + nz + m))
    M[:n, n:n + nz] = C
    M[n:n + nz, n:n + nz] = A
    M[n:n + nz, n + nz:] = B
    cache = {}

    def step(h):
        key = round(h, 12)
        if key not in cache:
            cache[key] = expm(M * h)
        return cache[key]

    T = a.est + a.val
    rows = []
    for agent in range(a.agents):
        # Sample times: jittered steps, some samples dropped.
        if a.log_jitter > 0:
            h = np.clip(np.exp(a.log_jitter * rng.standard_normal(T - 1)) / a.rate, a.step_min, a.step_max)
        else:
            h = (1.0 + a.jitter * rng.uniform(-1, 1, T - 1)) / a.rate
        if a.drop > 0:
            h = h * np.where(rng.uniform(size=T - 1) < a.drop, 2.0, 1.0)
        # Timestamps with a logger's resolution (default 1e-4 s, as in the real log);
        # the simulation uses these quantised times, so the log stays exact.
        t = 1.0 + agent * 1e-3 + np.concatenate([[0.0], np.cumsum(h)])
        if a.tick == 1e-4:
            t = np.round(t, 4)
        else:
            t = np.round(np.round(t / a.tick) * a.tick, a.decimals)
        if np.any(np.diff(t) <= 0):
            raise SystemExit("--tick is too coarse for the shortest step")
        # Piecewise-constant input: random levels held for random durations.
        u = np.zeros((T, m))
        for j in range(m):
            k = 0
            while k < T:
                hold = rng.uniform(0.2, 1.5)
                level = rng.uniform(-0.6, 0.6)
                kk = np.searchsorted(t, t[k] + hold)
                u[k:max(kk, k + 1), j] = level
                k = max(kk, k + 1)
        x = np.zeros(n + nz + m)
        x[:n] = rng.uniform(-1, 1, n)
        p = np.zeros((T, n))
        v = np.zeros((T, n))
        for k in range(T):
            p[k] = x[:n]
            v[k] = C @ x[n:n + nz]
            if k + 1 < T:
                x[n + nz:] = u[k]
                x = step(t[k + 1] - t[k]) @ x
        p += a.pos_noise * rng.standard_normal(p.shape)
        v += a.vel_noise * rng.standard_normal(v.shape)
        for k in range(T):
            rows.append((t[k], agent, 55 if k < a.est else 56, u[k], p[k], v[k]))
    rows.sort(key=lambda r: (r[0], r[1]))  # interleave the agents by time
    tmp = a.output + ".tmp"
    with open(tmp, "w") as f:
        f.write("state No t " + " ".join(f"u{c}" for c in "xyz"[:m]) + " " +
                " ".join(f"p{c}" for c in "xyz"[:n]) + " " + " ".join(f"v{c}" for c in "xyz"[:n]) + "\n")
        for t, agent, state, u, p, v in rows:
            f.write(f"{state} {agent} {t:.{a.decimals}f} " + " ".join(f"{x:.12g}" for x in u) + " " +
                    " ".join(f"{x:.12g}" for x in p) + " " + " ".join(f"{x:.12g}" for x in v) + "\n")
    os.replace(tmp, a.output)


if __name__ == "__main__":
    main()
