"""Outward deviation of the §6.1 tips against arc length, as a figure, from each run's summary.json.

usage: python3 tip_deviation_plot.py [--min-tips N] OUT.png TITLE LABEL=RUN_DIR[+RUN_DIR...][:STYLE] ...
       (needs numpy and matplotlib; STYLE is a matplotlib line style, "-" unless given)

Outward = (x − x_tip) · sign(x_tip), positive away from the other fracture, as in
tip_deviation.py. Thin lines: each tip; thick: the mean over the tips of the label (runs joined
by "+" are pooled), drawn as far as every one of them reaches; with --min-tips N, the mean over
the tips that reach s, drawn wherever at least N do (for runs whose tips stall early).
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from tip_deviation import outward, tips_of

args = sys.argv[1:]
min_tips = None
if args[:1] == ["--min-tips"]:
    min_tips, args = int(args[1]), args[2:]
out, title, specs = args[0], args[1], args[2:]
cases = []
for spec in specs:
    label, rest = spec.split("=", 1)
    dirs, _, style = rest.partition(":")
    tips = [t for d in dirs.split("+") for t in tips_of(d)]
    cases.append((label, style or "-", [outward(t) for t in tips]))
longest = max(s[-1] for _, _, paths in cases for s, _, _ in paths)
grid = np.linspace(0.0, longest, 201)
fig, ax = plt.subplots(figsize=(8, 4.5))
for k, (label, style, paths) in enumerate(cases):
    colour = f"C{k}"
    curves = []
    for s, _, o in paths:
        ax.plot(s, o, style, color=colour, lw=0.6, alpha=0.5)
        curves.append(np.where(grid <= s[-1], np.interp(grid, s, o), np.nan))
    curves = np.array(curves)
    # the mean over the tips reaching s, where enough do (without --min-tips: every tip)
    n = np.sum(~np.isnan(curves), axis=0)
    need = len(curves) if min_tips is None else min_tips
    m = np.where(n >= need, np.nansum(curves, axis=0) / np.maximum(n, 1), np.nan)
    ax.plot(grid, m, style, color=colour, lw=2.2, label=f"{label} ({len(curves)} tips)")
ax.axhline(0.0, color="k", lw=0.6)
ax.set_xlabel("arc length from the preset tip s, m")
ax.set_ylabel("outward deviation, m (away from the other fracture)")
ax.set_title(title)
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(out, dpi=120)
print(out)
