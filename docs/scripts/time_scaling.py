"""Runs of one scene at different time scalings α, compared at equal unscaled time, from each
run's summary.json.

usage: python3 time_scaling.py [--plot OUT.png] LABEL=RUN_DIR:ALPHA ...   (needs numpy; the
       plot needs matplotlib)

A run at α (Q × α, μ ÷ α) stands at its time t for the unscaled problem at α t. Per run, at
every field output (from summary.json `outputs`): the unscaled time, the mean tip length and
the mean outward end deviation, (x − x_tip) · sign(x_tip) as in tip_deviation.py (for
preset fractures along y), over the tips.
The plot: the mean tip length against unscaled time, per run, from each tip's `growth`.
"""
import json
import sys

import numpy as np


def load(spec):
    label, rest = spec.split("=", 1)
    d, alpha = rest.rsplit(":", 1)
    return label, json.load(open(f"{d}/summary.json")), float(alpha)


def main(argv):
    plot = None
    if argv[:1] == ["--plot"]:
        plot, argv = argv[1], argv[2:]
    runs = [load(a) for a in argv]
    for label, s, alpha in runs:
        tips = s["fractures"]["tips"]
        # Deviation is positive to the left of the growth direction d, i.e. along (−d_y, d_x):
        # its x-offset is −d_y · deviation, outward when of the sign of x_tip.
        sign = np.array([-t["direction"][1] * np.sign(t["tip"][0]) for t in tips])
        stop = " (interrupted)" if s.get("stopped_by_interrupt") else ""
        print(f"{label} (α = {alpha:g}): {s['steps']} steps to t = {s['time']:.4g} s ≡ {alpha * s['time']:.4g} s unscaled{stop}, "
              f"{s['broken_joints']} broken joints, injection pressure {s['injection_pressure'] / 1e6:.2f} MPa")
        print("  t unscaled, s | mean tip length, m | mean outward end deviation, m")
        for o in s["outputs"]:
            length = np.mean(o["tip_lengths"])
            dev = np.mean(np.array(o["tip_deviations"]) * sign)
            print(f"  {alpha * o['t']:.3f} | {length:.2f} | {dev:+.2f}")
    if plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4))
        for k, (label, s, alpha) in enumerate(runs):
            tips = s["fractures"]["tips"]
            end = alpha * s["time"]
            grid = np.linspace(0.0, end, 200)
            curves = []
            for t in tips:
                g = np.array(t["growth"]).reshape(-1, 2) if t["growth"] else np.zeros((0, 2))
                # Length 0 before the first growth, then stepwise as recorded.
                tt = np.concatenate([[0.0], alpha * g[:, 0]])
                ll = np.concatenate([[0.0], g[:, 1]])
                curves.append(ll[np.searchsorted(tt, grid, side="right") - 1])
            ax.plot(grid, np.mean(curves, axis=0), color=f"C{k // 2}", ls="-" if k % 2 == 0 else "--",
                    label=f"{label} ({len(tips)} tips)")
        ax.set_xlabel("unscaled time α t, s")
        ax.set_ylabel("mean tip path length, m")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(plot, dpi=120)
        print(plot)


if __name__ == "__main__":
    main(sys.argv[1:])
