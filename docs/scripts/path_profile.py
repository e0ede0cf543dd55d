"""Pressure, opening and far-field normal stress along each tip's path, at the run's outputs.

usage: python3 path_profile.py RUN_DIR SCENE.toml [--at K ...] [--plot OUT.png]   (numpy; the plot
       needs matplotlib)

The paths are those of the run's final summary.json (`fractures.tips[k].points`: network nodes);
each segment is a network edge (network.json), whose joint gives the cell of joints_NNNNN.vtu
(cells in joint order). Per segment: s (arc length at its middle, m), β (its angle to the preset
direction, degrees), σ_n∞ (the scene's in-situ stress resolved on the segment's normal,
compression positive, MPa), and at each output K: the joint's mean pressure p (MPa) and opening
(mm; the joint law's opening, negative when pressed shut). `--at K` prints the table for output
K (several allowed); `--plot` draws p and opening against s for every output, per tip, with
σ_n∞ dashed. Last, per tip: the joints of the path that are shut to the residual aperture
(opening below the scene's `fluid.initial_aperture` δ₀, so the fluid sees δ₀ alone) with fluid
beyond them at the last output: chokes, with the pressure drop across each (from the joint
before to the joint after), and the narrowest wet joint of the path more than 1 m behind
the wetted front (nearer the front every path narrows to its tip), and the largest of those
drops per tip, counting the tips it chokes (a drop over `--choke` MPa, 1.5 by default: the
count of docs/paper-cases.md §6.1). With `[joints]
dilation_angle` ψ in the scene the fluid's aperture is max(opening, 0) + min(tan ψ |slip|,
dilation_limit) (slip: the joint's mean), which is what is compared with δ₀ and plotted; with
`dilation_mode = "mechanical"` the faces themselves move apart and the fluid sees the opening.
"""
import argparse
import json
import re
import tomllib

import numpy as np


def vtu_cell_fields(path, names):
    text = open(path).read()
    out = {}
    for name in names:
        m = re.search(rf'Name="{name}"[^>]*>(.*?)</DataArray>', text, re.S)
        out[name] = np.array(m.group(1).split(), dtype=float)
    return out


def segments(run, sig):
    """Per tip: its path's joints, segment mid arc lengths s, angles β to the preset direction
    and the in-situ stress `sig` (Pa, tension positive) resolved on each segment's normal."""
    net = json.load(open(f"{run}/network.json"))
    xy = np.array([[n["x"], n["y"]] for n in net["nodes"]])
    key = {tuple(np.round(p, 9)): i for i, p in enumerate(xy)}
    by_nodes = {}
    for e in net["edges"]:
        if e["kind"] == "joint":
            a, b = e["nodes"]
            by_nodes[(min(a, b), max(a, b))] = e["joint"]
    tips = json.load(open(f"{run}/summary.json"))["fractures"]["tips"]
    out = []
    for t in tips:
        p = np.array(t["points"]).reshape(-1, 2)
        s = np.array(t["s"])
        nodes = [key[tuple(np.round(q, 9))] for q in p]
        joints = [by_nodes[(min(a, b), max(a, b))] for a, b in zip(nodes, nodes[1:])]
        d = np.diff(p, axis=0)
        u = np.array(t["direction"]) if "direction" in t else d[0] / np.linalg.norm(d[0])
        cosang = np.abs(d @ u) / np.linalg.norm(d, axis=1)
        beta = np.degrees(np.arccos(np.clip(cosang, 0.0, 1.0)))
        normal = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1)[:, None]
        sn = -np.einsum("ki,ij,kj->k", normal, sig, normal) / 1e6
        out.append(dict(tip=t["tip"], joints=np.array(joints, dtype=int),
                        s=0.5 * (s[1:] + s[:-1]), beta=beta, sn=sn))
    return out


def drop(p, j):
    """Pressure drop across segment j of a path, from the joint before it to the joint after."""
    return p[max(j - 1, 0)] - p[min(j + 1, len(p) - 1)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("scene")
    ap.add_argument("--at", type=int, action="append", default=[])
    ap.add_argument("--plot")
    ap.add_argument("--choke", type=float, default=1.5,
                    help="a tip is choked when one joint takes more than this drop, MPa")
    a = ap.parse_args()
    scene = tomllib.load(open(a.scene, "rb"))
    ins = scene.get("insitu", {})
    delta0 = scene.get("fluid", {}).get("initial_aperture", 0.0) * 1e3
    jt = scene.get("joints", {})
    # mechanical dilation moves the faces themselves, so the fluid sees the opening alone
    mechanical = jt.get("dilation_mode", "hydraulic") == "mechanical"
    tan_psi = 0.0 if mechanical else np.tan(np.radians(jt.get("dilation_angle", 0.0)))
    dmax = jt.get("dilation_limit", np.inf) * 1e3

    def hydraulic(o, slip):
        """The fluid's aperture before its floor δ₀, mm, from the opening and slip (mm)."""
        return np.maximum(o, 0.0) + np.minimum(tan_psi * np.abs(slip), dmax) if tan_psi else o
    sig = np.array([[ins.get("sxx", 0.0), ins.get("sxy", 0.0)],
                    [ins.get("sxy", 0.0), ins.get("syy", 0.0)]])
    tips = segments(a.run, sig)
    pvd = open(f"{a.run}/solid.pvd").read()
    outs = [(float(t), f) for t, f in re.findall(r'timestep="([^"]+)"[^>]*file="(joints_\d+\.vtu)"', pvd)]
    for t in tips:
        t["p"], t["o"], t["slip"] = [], [], []
    for time, f in outs:
        v = vtu_cell_fields(f"{a.run}/{f}", ["pressure", "opening", "slip"])
        for t in tips:
            t["p"].append(v["pressure"][t["joints"]] / 1e6)
            t["o"].append(v["opening"][t["joints"]] * 1e3)
            t["slip"].append(v["slip"][t["joints"]] * 1e3)
    for k in a.at:
        print(f"output {k}: t = {outs[k][0]:.4f} s")
        for t in tips:
            print(f"  tip {t['tip']}: s m, beta deg, sn_inf MPa, p MPa, opening mm")
            for j in range(len(t["s"])):
                print(f"    {t['s'][j]:6.2f} {t['beta'][j]:5.1f} {t['sn'][j]:7.3f} "
                      f"{t['p'][k][j]:7.3f} {t['o'][k][j]:8.4f}")
    what = "hydraulic aperture" if tan_psi else "opening"
    print(f"joints shut to the residual aperture behind the wetted front at the last output "
          f"({what} < δ₀ = {delta0:g} mm, wet beyond):")
    largest = []
    for t in tips:
        p, o, sl = t["p"][-1], t["o"][-1], t["slip"][-1]
        w = hydraulic(o, sl)
        wet = np.nonzero(p > 0)[0]
        shut = [j for j in range(wet[-1] if len(wet) else 0) if w[j] < delta0]
        drops = [drop(p, j) for j in shut]
        print(f"  tip {t['tip']}: length {t['s'][-1] if len(t['s']) else 0:.2f} m; " + (", ".join(
            f"s {t['s'][j]:.2f} m (β {t['beta'][j]:.1f}°, σ_n∞ {t['sn'][j]:.2f} MPa, p {p[j]:.2f} MPa, "
            f"opening {o[j] * 1e3:+.1f} µm, "
            f"slip {sl[j]:+.2f} mm, drop {d:.2f} MPa)"
            for j, d in zip(shut, drops)) or "none"))
        behind = np.nonzero(t["s"] < t["s"][wet[-1]] - 1.0)[0] if len(wet) else []
        if len(behind):
            j = int(behind[np.argmin(w[behind])])
            drops.append(drop(p, j))
            print(f"    narrowest wet joint: s {t['s'][j]:.2f} m, {what} {w[j] * 1e3:.1f} µm "
                  f"(opening {o[j] * 1e3:+.1f} µm, slip {sl[j]:+.2f} mm), "
                  f"drop {drops[-1]:.2f} MPa")
        largest.append(max(drops, default=0.0))
    print("largest single-joint drop per tip: " + " / ".join(f"{d:.2f}" for d in largest)
          + f" MPa; choked (> {a.choke:g} MPa): {sum(d > a.choke for d in largest)} of {len(tips)}")
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, len(tips), figsize=(4 * len(tips), 6.5), sharex=True, squeeze=False)
        cmap = plt.get_cmap("viridis")
        for c, t in enumerate(tips):
            for k, (time, _) in enumerate(outs):
                col = cmap(k / max(len(outs) - 1, 1))
                ax[0, c].plot(t["s"], t["p"][k], color=col, lw=1, label=f"{time * 1e3:.0f} ms")
                ax[1, c].plot(t["s"], hydraulic(t["o"][k], t["slip"][k]), color=col, lw=1)
            ax[0, c].plot(t["s"], t["sn"], "k--", lw=1, label="σ_n∞")
            ax[0, c].set_title(f"tip ({t['tip'][0]:g}, {t['tip'][1]:g}) m")
            ax[1, c].set_xlabel("arc length s, m")
        ax[0, 0].set_ylabel("joint pressure, MPa")
        ax[1, 0].set_ylabel(f"joint {what}, mm")
        ax[0, -1].legend(fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(a.plot, dpi=110)


if __name__ == "__main__":
    main()
