#!/usr/bin/python3
"""Writes the Markdown summary of tools/reproduce.sh from the JSON files in DIR."""
import glob
import json
import os
import re
import sys


def main():
    out = sys.argv[1]
    lines = ["# safeqp: the paper's Examples 1-3", ""]
    ex1 = json.load(open(os.path.join(out, "example1.json")))
    lines += ["## Example 1: conventional QP with D_s = 1 at p1 = 0", ""]
    for f in ex1["filters"]:
        for a in f["agents"]:
            conflict = ", ".join(a["conflict"]) or "none"
            lines.append(f"- {f['name']}: status **{a['status']}**; conflicting constraints: {conflict}")
    lines += ["", "## Examples 2 and 3: map Lipschitz figure max |dv*|/|dp| (1/s)", "",
              "A discontinuity makes the figure grow like 1/spacing; a Lipschitz map does not.", "",
              "| scenario | filter | spacing (m) | max dv*/dp | where |", "|---|---|---|---|---|"]
    rows = []
    for path in glob.glob(os.path.join(out, "example[23]_grid*.json")):
        m = re.search(r"(example\d)_grid(\d+)\.json$", path)
        data = json.load(open(path))
        for f in data["filters"]:
            rows.append((m.group(1), f["name"], f["spacing"], f["lipschitz"], f["lipschitz_p"]))
    for ex, name, h, lip, p in sorted(rows, key=lambda r: (r[0], r[1], -r[2])):
        lines.append(f"| {ex} | {name} | {h:.4g} | {lip:.4g} | [{p[0]:.3g}, {p[1]:.3g}] |")
    lines += ["", "Figures: example2_rp.png, example3_rprf.png, example3_rp.png, "
              "example3_feasible_sets.png.", ""]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
