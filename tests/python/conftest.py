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
