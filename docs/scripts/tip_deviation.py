"""Deviation of the §6.1 tips from their straight paths, from each run's summary.json.

usage: python3 tip_deviation.py RUN_DIR [RUN_DIR ...]          (needs numpy)
       python3 tip_deviation.py --pool RUN_DIR [RUN_DIR ...]   (the runs' tips as one sample)
       python3 tip_deviation.py --paired ISO_DIR,ANISO_DIR [...] (one pair per mesh)

Per run: the mean outward deviation (x − x_tip) · sign(x_tip), positive away from the other
fracture, and the mean |x − x_tip|, at fixed arc lengths s over the tips that reach s (count in
brackets); the mean over the tips of |end_deviation| / length and of |chord_angle_deg|; the
slope (outward at 6 m − at 3 m) / 3 m of each tip that reaches 6 m; the mean reach along y,
|y_end − y_tip| (how far the fracture has grown along the preset direction). With --pool (runs of one
case on different meshes): the same over the tips of all the runs, each mean ± its standard
error (the standard deviation of the tips / √count). With --paired (an isotropic and an
anisotropic run on each of several meshes): per mesh the anisotropic run's mean minus the
isotropic run's, of the outward deviation at s, the |chord angle| and the reach along y; then
the mean ± standard error of those differences over the meshes, and how many are negative.
"""
import json
import sys
import warnings

import numpy as np

S = [2.0, 3.0, 3.75, 4.5, 5.0, 6.0]


def at(s, v, x):
    return np.interp(x, s, v) if len(s) and s[-1] >= x else np.nan


def outward(t):
    """Arc length s, offset dx = x − x_tip and outward = dx · sign(x_tip) of a tip's path."""
    p, s = np.array(t["points"]).reshape(-1, 2), np.array(t["s"])
    dx = p[:, 0] - t["tip"][0]
    return s, dx, dx * np.sign(t["tip"][0])


def mean(col, pool):
    n = int(np.sum(~np.isnan(col)))
    if not n:
        return "-"
    if not pool:
        return f"{np.nanmean(col):.2f}({n})"
    err = np.nanstd(col, ddof=1) / np.sqrt(n) if n > 1 else np.nan
    return f"{np.nanmean(col):.2f}±{err:.2f}({n})"


def metrics(tips):
    """Per tip: outward deviation and |deviation| at S, |end dev|/length, |chord|, reach, slope."""
    out, mag, ratio, chord, slope, reach = [], [], [], [], [], []
    for t in tips:
        s, dx, o = outward(t)
        out.append([at(s, o, x) for x in S])
        mag.append([at(s, np.abs(dx), x) for x in S])
        ratio.append(abs(t["end_deviation"]) / t["length"] if t["length"] > 0 else np.nan)
        chord.append(abs(t["chord_angle_deg"]))
        p = np.array(t["points"]).reshape(-1, 2)
        reach.append(abs(p[-1, 1] - t["tip"][1]))
        if not np.isnan(at(s, o, 6.0)):
            slope.append((at(s, o, 6.0) - at(s, o, 3.0)) / 3.0)
    return np.array(out), np.array(mag), np.array(ratio), np.array(chord), slope, np.array(reach)


def tips_of(run):
    return json.load(open(f"{run}/summary.json"))["fractures"]["tips"]


def paired(pairs):
    """Per mesh, anisotropic minus isotropic of the run means; then mean ± standard error."""
    rows = []
    for pair in pairs:
        iso, aniso = pair.split(",")
        (out_i, _, _, chord_i, _, reach_i), (out_a, _, _, chord_a, _, reach_a) = (
            metrics(tips_of(r)) for r in (iso, aniso)
        )
        with warnings.catch_warnings():  # a mean over no tip is NaN, shown as "-"
            warnings.simplefilter("ignore")
            row = list(np.nanmean(out_a, axis=0) - np.nanmean(out_i, axis=0))
            row += [np.nanmean(chord_a) - np.nanmean(chord_i), np.nanmean(reach_a) - np.nanmean(reach_i)]
        rows.append(row)
        print(f"{aniso} - {iso}")
        print("  outward at s, m   ", " ".join(f"{v:>+8.2f}" for v in row[: len(S)]))
        print(f"  |chord| {row[-2]:+.2f} deg   reach along y {row[-1]:+.2f} m")
    rows = np.array(rows)

    def over_meshes(i):
        return f"{mean(rows[:, i], True)}[{int(np.sum(rows[:, i] < 0))}]"

    print(f"over {len(rows)} meshes: mean ± standard error (meshes with the difference < 0)")
    print("  s, m              ", " ".join(f"{x:>16}" for x in S))
    print("  outward, m        ", " ".join(f"{over_meshes(i):>16}" for i in range(len(S))))
    print(f"  |chord|, deg       {over_meshes(-2)}")
    print(f"  reach along y, m   {over_meshes(-1)}")


def main():
    if sys.argv[1:2] == ["--paired"]:
        return paired(sys.argv[2:])
    pool = sys.argv[1:2] == ["--pool"]
    dirs = sys.argv[2:] if pool else sys.argv[1:]
    groups = [dirs] if pool else [[d] for d in dirs]
    for group in groups:
        d = " + ".join(group)
        tips = [t for r in group for t in tips_of(r)]
        out, mag, ratio, chord, slope, reach = metrics(tips)
        print(d)
        w = 16 if pool else 8
        print("  s, m              ", " ".join(f"{x:>{w}}" for x in S))
        print("  mean outward, m   ", " ".join(f"{mean(out[:, i], pool):>{w}}" for i in range(len(S))))
        print("  mean |dev|, m     ", " ".join(f"{mean(mag[:, i], pool):>{w}}" for i in range(len(S))))
        lengths = " / ".join(f"{t['length']:.2f}" for t in tips)
        print(f"  tip lengths, m     {lengths}")
        print(f"  |end dev|/length   {mean(ratio, pool)}   |chord| {mean(chord, pool)} deg")
        print(f"  reach along y, m   {mean(reach, pool)}")
        print(f"  slope 3 -> 6 m     {' '.join(f'{v:.2f}' for v in slope) or '-'}")


if __name__ == "__main__":
    main()
