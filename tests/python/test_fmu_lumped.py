"""lumped.fmu, the independent uniform-pressure fluid: fmpy validation and its closed form.
On validation 1's rigid fracture (scenes/flow1d.toml, aperture a = 3e-5 m over L = 1 m) with a
constant rate Q instead of the prescribed pressure, the fluid volume at zero pressure is
M = V0 + Q t with V0 = a L, so the uniform pressure is exactly p = K_w Q t / V0."""

import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import ROOT, rigid_fracture_inputs

A, KW, Q, L = 3e-5, 2.0e9, 1.0e-6, 1.0


def test_lumped_fmu_validates_and_follows_its_closed_form(fdem, tmp_path):
    text = (ROOT / "scenes" / "flow1d.toml").read_text()
    assert "pressure = 1.0e7" in text
    scene = tmp_path / "flow1d_rate.toml"
    scene.write_text(text.replace("pressure = 1.0e7", f"rate = {Q}"))
    fdem("fmu", scene, "--out", tmp_path)
    fmu = str(tmp_path / "lumped.fmu")
    assert validate_fmu(fmu) == []
    _, start = rigid_fracture_inputs(fdem, scene, tmp_path, A)
    lengths = start["edge_length"]
    r = simulate_fmu(fmu, stop_time=1e-3, output_interval=1e-4, start_values=start,
                     output=["pressure", "injection_pressure", "injected_volume", "wetted_length"])
    v0 = A * sum(lengths)
    assert abs(sum(lengths) - L) < 1e-12
    t = r["time"][1:]
    exact = KW * Q * t / v0
    assert np.allclose(r["injection_pressure"][1:], exact, rtol=1e-9, atol=0), \
        (r["injection_pressure"][1:], exact)
    assert np.allclose(r["injected_volume"][1:], Q * t, rtol=1e-12)
    # Uniform over the wetted network (every node of the one fracture), 1 m wetted.
    assert np.allclose(r["pressure"][-1], exact[-1], rtol=1e-9)
    assert abs(r["wetted_length"][-1] - L) < 1e-12
