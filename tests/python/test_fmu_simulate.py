"""fmpy's simulate_fmu on fluid.fmu alone: validation 1 (paper §5.1, scenes/flow1d.toml) — a
rigid fracture of aperture a = 3e-5 m filled with fluid at p = 0, p0 = 10 MPa held at x = 0,
no flow at x = L — against the series solution computed here independently:
    p/p0 = 1 − (4/π) Σ 1/(2n+1) exp(−(2n+1)² π² D t / (4 L²)) sin((2n+1) π x / (2L)),
    D = K_w a² / (12 μ).
Tolerance: ‖p − p_a‖₂ / ‖p_a‖₂ ≤ 1 % at h = 0.02 m, the bound of `fdem verify flow1d`."""

import math

import numpy as np
from fmpy import simulate_fmu

from conftest import ROOT, rigid_fracture_inputs

SCENE = ROOT / "scenes" / "flow1d.toml"
A, KW, MU, P0, L = 3e-5, 2.0e9, 1.0e-3, 1.0e7, 1.0
TIMES = (0.6e-3, 1.2e-3, 2.4e-3)


def series(x, t):
    d = KW * A * A / (12 * MU)
    tau = math.pi ** 2 * d * t / (4 * L * L)
    s = np.zeros_like(x)
    for n in range(2000):
        k = 2 * n + 1
        s += math.exp(-k * k * tau) / k * np.sin(k * math.pi * x / (2 * L))
    return 1 - 4 / math.pi * s


def test_simulate_fmu_reproduces_validation_1(fdem, tmp_path):
    fdem("fmu", SCENE, "--out", tmp_path)
    net, start = rigid_fracture_inputs(fdem, SCENE, tmp_path, A)
    result = simulate_fmu(str(tmp_path / "fluid.fmu"), stop_time=TIMES[-1], output_interval=0.6e-4,
                          start_values=start, output=["pressure", "injection_pressure"])
    x = np.array([n["x"] for n in net["nodes"]])
    for t in TIMES:
        row = np.argmin(np.abs(result["time"] - t))
        assert abs(result["time"][row] - t) < 1e-9
        p = result["pressure"][row]
        exact = P0 * series(x, t)
        l2 = np.linalg.norm(p - exact) / np.linalg.norm(exact)
        print(f"t = {t:.1e} s: l2_rel = {l2:.2e}")
        assert l2 <= 0.01, f"t = {t}: l2_rel {l2:.3e}"
        # The pressure diffuses: more of the fracture is pressurised as time goes on.
        assert 0.05 < p[x > 0.5].mean() / P0
    assert np.allclose(result["injection_pressure"][1:], P0)
