#!/usr/bin/python3
"""Loads a `safeqp sweep` results table (OUT.h5) into a pandas DataFrame.

    df = __import__("sweep_table").load("out.h5")   # with tools/ (or share/safeqp/tools) on sys.path
    python3 tools/sweep_table.py out.h5             # prints the columns, their dtypes and units

One row per run, in run order (layout: lib/safeqp/io/results_table.h). Columns:
run, point (int32), filter (the filter's name, str), seed (uint64); one column per sweep
parameter, named by its field path, typed as the sweep's values are (bool, int64, float64,
or str: names and vectors, e.g. "[-2, 2]"); status, message (str); every scalar metric
(float64, int64 or bool; float64 with NaN when some run has no value, e.g. a bad_input run);
text metrics (str); per-agent metrics one column per agent, "<metric>[<agent name>]"
(final_position: "final_position[<agent name>,<k>]"). df.attrs["units"] maps each column
to its unit (SI; "1" dimensionless; "" text).
"""
import sys

import h5py
import numpy as np


def _text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def _column(ds):
    values = ds[...]
    if h5py.check_string_dtype(ds.dtype) is not None:
        return np.array([_text(v) for v in np.atleast_1d(values)], dtype=object)
    return values


def load(path):
    """The results table of `path` as a pandas DataFrame (see the module's docstring)."""
    import pandas as pd

    with h5py.File(path, "r") as f:
        if "results" not in f:
            raise ValueError(f"{path}: not a safeqp sweep results file (no /results)")
        g = f["results"]
        columns, units = {}, {}

        def add(name, ds, values=None):
            columns[name] = _column(ds) if values is None else values
            units[name] = _text(ds.attrs.get("units", ""))

        for name in ("run", "point", "filter", "seed"):
            add(name, g[name])
        paths = [_text(p) for p in np.atleast_1d(g.attrs.get("parameter_paths", []))]
        for k, p in enumerate(paths):
            add(p, g["param"][str(k)])
        for name in ("status", "message"):
            add(name, g[name])
        for name in g:
            ds = g[name]
            if name in columns or not isinstance(ds, h5py.Dataset):
                continue
            if ds.ndim == 1:
                add(name, ds)
            elif ds.ndim == 2:
                labels = [_text(c) for c in np.atleast_1d(ds.attrs.get("columns", []))]
                if len(labels) != ds.shape[1]:
                    labels = [str(k) for k in range(ds.shape[1])]
                values = ds[...]
                for k, label in enumerate(labels):
                    add(f"{name}[{label}]", ds, values[:, k])
    df = pd.DataFrame(columns)
    df.attrs["units"] = units
    return df


def main():
    if len(sys.argv) != 2:
        print("usage: sweep_table.py RESULTS.h5", file=sys.stderr)
        sys.exit(2)
    try:
        df = load(sys.argv[1])
    except (OSError, ValueError) as e:
        print(f"sweep_table: {e}", file=sys.stderr)
        sys.exit(2)
    for c in df.columns:
        print(f"{c}\t{df[c].dtype}\t{df.attrs['units'][c]}")


if __name__ == "__main__":
    main()
