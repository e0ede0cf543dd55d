import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FDEM_BIN = os.environ.get("FDEM_BIN", str(ROOT / "target" / "release" / "fdem"))


@pytest.fixture(scope="session")
def fdem():
    """Runs the fdem binary (built by tests/run) and returns the CompletedProcess."""
    def run(*args, check=True):
        proc = subprocess.run([FDEM_BIN, *map(str, args)], cwd=ROOT, capture_output=True, text=True)
        if check and proc.returncode != 0:
            raise AssertionError(f"fdem {' '.join(map(str, args))} failed ({proc.returncode}):\n{proc.stderr}")
        return proc

    return run


@pytest.fixture(scope="session")
def small_fmus(tmp_path_factory, fdem):
    """solid.fmu and fluid.fmu of scenes/coupled_small.toml (`fdem fmu`), in a temp folder."""
    out = tmp_path_factory.mktemp("small_fmus")
    fdem("fmu", ROOT / "scenes" / "coupled_small.toml", "--out", out)
    return out


def rigid_fracture_inputs(fdem, scene, tmp_path, aperture):
    """The network of a scene with one preset fracture (`fdem network`) and the fluid FMU's
    inputs for that fracture held rigid: `aperture` on every edge, open to flow, at its length
    (no solid runs). Returns (network JSON, start values for simulate_fmu)."""
    fdem("network", scene, "--out", tmp_path / "network.json")
    net = json.loads((tmp_path / "network.json").read_text())
    assert all(e["kind"] == "joint" and e["preset"] for e in net["edges"])  # the one fracture
    ne = net["n_edges"]
    start = {
        "aperture_start": [aperture] * ne,
        "aperture_end": [aperture] * ne,
        "edge_length": [e["length"] for e in net["edges"]],
        "broken": [True] * ne,
    }
    return net, start
