"""The Rust coupler with FMU participants: `fdem run --solid-fmu/--fluid-fmu` must give the
in-process run's coupling log byte for byte, for every coupling scheme (implicit coupling
re-runs windows through fmi3GetFMUState/fmi3SetFMUState), and `fdem replay --fmu` replays an
in-process log bit-identically."""

import json
import re

import pytest

from conftest import ROOT

SCENE = ROOT / "scenes" / "coupled_small.toml"


def scene_with_scheme(tmp_path, scheme):
    text = SCENE.read_text()
    text, n = re.subn(r'(?m)^(\[coupling\]\s*\nscheme = )"[a-z-]+"', rf'\1"{scheme}"', text)
    assert n == 1, "coupled_small.toml's [coupling] scheme line moved"
    path = tmp_path / f"coupled_small_{scheme}.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("scheme,steps", [("gauss-seidel", 600), ("jacobi", 600), ("implicit", 1500)])
@pytest.mark.parametrize("sides", ["solid", "fluid", "both"])
def test_fmu_participants_give_the_in_process_log(fdem, small_fmus, tmp_path, scheme, steps, sides):
    scene = scene_with_scheme(tmp_path, scheme)
    common = [scene, "--max-steps", steps, "--quiet", "--no-timing"]
    fdem("run", *common, "--out", tmp_path / "lib")
    fmu_args = []
    if sides in ("solid", "both"):
        fmu_args += ["--solid-fmu", small_fmus / "solid.fmu"]
    if sides in ("fluid", "both"):
        fmu_args += ["--fluid-fmu", small_fmus / "fluid.fmu"]
    fdem("run", *common, "--out", tmp_path / "fmu", *fmu_args)
    a = (tmp_path / "lib" / "coupling.mcap").read_bytes()
    b = (tmp_path / "fmu" / "coupling.mcap").read_bytes()
    assert a == b, f"{scheme}, FMU {sides}: the logs differ"
    sa = json.loads((tmp_path / "lib" / "summary.json").read_text())
    sb = json.loads((tmp_path / "fmu" / "summary.json").read_text())
    for k in ("windows", "steps", "time", "broken_joints", "injection_pressure",
              "injected_volume", "kinetic_energy", "fracture_tips", "coupling_iterations"):
        assert sa[k] == sb[k], k
    assert "FMU" in json.dumps(sb["settings"])
    assert sa["injection_pressure"] > 0  # the notch is pressurised: the comparison has content
    if scheme == "implicit":
        assert sa["iterations_per_window"] > 1.5  # windows were re-run from saved FMU states


@pytest.mark.parametrize("scheme", ["gauss-seidel", "implicit"])
def test_adaptive_windows_with_fmus_give_the_in_process_log(fdem, small_fmus, tmp_path, scheme):
    """Adaptive windows reject windows and run them again shorter through fmi3SetFMUState (an
    implicit re-run's first pass restoring every joint): the FMUs give the in-process log."""
    scene = scene_with_scheme(tmp_path, scheme)
    scene.write_text(scene.read_text().replace("[coupling]\n", "[coupling]\nwindow_change = 0.01\n", 1))
    common = [scene, "--max-steps", 1500, "--sync-steps", 50, "--quiet", "--no-timing"]
    fdem("run", *common, "--out", tmp_path / "lib")
    fdem("run", *common, "--out", tmp_path / "fmu",
         "--solid-fmu", small_fmus / "solid.fmu", "--fluid-fmu", small_fmus / "fluid.fmu")
    a = (tmp_path / "lib" / "coupling.mcap").read_bytes()
    b = (tmp_path / "fmu" / "coupling.mcap").read_bytes()
    assert a == b, f"{scheme}: the adaptive logs differ"
    control = json.loads((tmp_path / "lib" / "summary.json").read_text())["window_control"]
    assert control["rejected"] > 0 and control["longest"] > 1, control  # windows were re-run shorter


@pytest.mark.parametrize("role", ["solid", "fluid"])
def test_replay_with_an_fmu_is_bit_identical(fdem, small_fmus, tmp_path, role):
    scene = scene_with_scheme(tmp_path, "implicit")
    fdem("run", scene, "--out", tmp_path / "run", "--max-steps", 800, "--quiet", "--no-timing")
    proc = fdem("replay", tmp_path / "run" / "coupling.mcap", "--participant", role,
                "--fmu", small_fmus / f"{role}.fmu")
    report = json.loads(proc.stdout)
    assert report["ok"] and report["first_mismatch"] is None, report
    assert report["windows"] == 160


def test_wrong_fmus_are_refused_with_one_clear_error(fdem, small_fmus, tmp_path):
    cases = {
        ("--solid-fmu", small_fmus / "fluid.fmu"): 'variable "aperture_start" is a Float64 input, expected a Float64 output',
        ("--fluid-fmu", SCENE): "not an FMU archive",
        ("--fluid-fmu", tmp_path / "missing.fmu"): "missing.fmu",
    }
    for (flag, path), message in cases.items():
        proc = fdem("run", SCENE, "--out", tmp_path / "x", "--quiet", flag, path, check=False)
        assert proc.returncode == 2, proc.stderr
        lines = [l for l in proc.stderr.splitlines() if l.startswith("error:")]
        assert len(lines) == 1 and message in lines[0], proc.stderr
    # An FMU built for another scene: its network sizes do not match.
    other = tmp_path / "flow1d"
    fdem("fmu", ROOT / "scenes" / "flow1d.toml", "--out", other)
    proc = fdem("run", SCENE, "--out", tmp_path / "y", "--quiet", "--fluid-fmu", other / "fluid.fmu", check=False)
    assert proc.returncode == 2 and "n_edges" in proc.stderr, proc.stderr


def test_an_fmu_without_state_runs_explicit_coupling_unchecked(fdem, small_fmus, tmp_path):
    """The explicit window check re-runs windows from a saved state; with an FMU whose
    modelDescription says canGetAndSetFMUState="false" the run goes on without checks (one
    warning, no `window_check` in the summary) and gives the checked in-process run's log."""
    import zipfile

    src = small_fmus / "fluid.fmu"
    stateless = tmp_path / "fluid_stateless.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(stateless, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                assert 'canGetAndSetFMUState="true"' in text
                data = text.replace('canGetAndSetFMUState="true"', 'canGetAndSetFMUState="false"').encode()
            zout.writestr(item, data)
    scene = scene_with_scheme(tmp_path, "gauss-seidel")
    common = [scene, "--max-steps", 600, "--no-timing"]
    fdem("run", *common, "--quiet", "--out", tmp_path / "lib")
    proc = fdem("run", *common, "--out", tmp_path / "fmu", "--fluid-fmu", stateless)
    assert "no explicit window checks" in proc.stderr, proc.stderr
    sa = json.loads((tmp_path / "lib" / "summary.json").read_text())
    sb = json.loads((tmp_path / "fmu" / "summary.json").read_text())
    assert sa["window_check"]["count"] > 0 and sb["window_check"] is None
    for k in ("windows", "steps", "time", "broken_joints", "injection_pressure", "injected_volume"):
        assert sa[k] == sb[k], k
    assert sa["injected_volume"] == sb["injected_volume"] and sa["broken_joints"] == sb["broken_joints"]
