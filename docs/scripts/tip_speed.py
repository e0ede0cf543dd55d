"""The fastest tip growth between outputs, as a fraction of the Rayleigh speed c_R, against time.

usage: python3 tip_speed.py OUT.png LABEL=RUN_DIR [LABEL=RUN_DIR ...]   (needs matplotlib)

From each run's summary.json outputs (tip_lengths at every output), for the rock of the §6.1
and §6.2 scenes (E = 30 GPa, ν = 0.35, ρ = 2600 kg/m³). summary.json tip_speed gives the
fastest growth at a finer resolution (from each path's growth record).
"""
import json, math, sys
import matplotlib; matplotlib.use("Agg")
import matplotlib.pyplot as plt
E, nu, rho = 30e9, 0.35, 2600
cR = math.sqrt(E / 2 / (1 + nu) / rho) * (0.862 + 1.14 * nu) / (1 + nu)
out, runs = sys.argv[1], sys.argv[2:]
fig, ax = plt.subplots(figsize=(8, 4.5))
for spec in runs:
    label, d = spec.split("=", 1)
    o = json.load(open(f"{d}/summary.json"))["outputs"]
    t, v = [], []
    for a, b in zip(o, o[1:]):
        dt = b["t"] - a["t"]
        t.append(1e3 * b["t"])
        v.append(max((y - x) / dt for x, y in zip(a["tip_lengths"], b["tip_lengths"])) / cR)
        print(label, f"{t[-1]:.0f} ms {v[-1]:.3f}")
    ax.plot(t, v, "o-", ms=3, label=label)
ax.axhline(0.2, color="k", lw=0.8, ls="--")
ax.text(0.5, 0.21, "fdem run warns above 0.2 c_R", fontsize=8)
ax.set_ylim(0, 0.6)
ax.set_xlabel("t, ms (the §6.1 and §6.2 scenes scale time by α = 5: the paper's time is 5 t)")
ax.set_ylabel("fastest tip growth between outputs / c_R")
ax.set_title(f"the fastest tip between outputs (c_R = {cR:.0f} m/s)")
ax.grid(alpha=0.3); ax.legend(fontsize=8)
fig.tight_layout(); fig.savefig(out, dpi=120)
