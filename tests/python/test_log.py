"""The coupling log read from Python with `mcap` + numpy only (the recipe of
examples/python/read_log.py), checked against fdem's own outputs of the same run."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
FDEM = os.environ.get("FDEM_BIN", str(ROOT / "target" / "release" / "fdem"))
sys.path.insert(0, str(ROOT / "examples" / "python"))
import read_log  # noqa: E402


def test_python_reads_every_window_of_a_run(tmp_path):
    out = tmp_path / "run"
    subprocess.run(
        [FDEM, "run", str(ROOT / "scenes" / "coupled_small.toml"), "--out", str(out),
         "--max-steps", "1500", "--quiet"],
        check=True,
    )
    summary = json.loads((out / "summary.json").read_text())
    log = out / "coupling.mcap"
    pressure = read_log.read(log, "/fluid/pressure")
    broken = read_log.read(log, "/solid/broken")
    net = json.loads((out / "network.json").read_text())
    # One message per window, window 0 (the initial state) included, in order.
    windows = [m["window"] for m in pressure]
    assert windows == list(range(summary["windows"] + 1))
    assert all(m["values"].size == net["n_nodes"] for m in pressure)
    assert all(m["values"].size == net["n_edges"] for m in broken)
    # The last window ends at the run's final time and holds the final broken count.
    assert pressure[-1]["t1"] == summary["time"]
    assert int(broken[-1]["values"].sum()) == summary["broken_joints"]
    # Pressures are gauge, finite, and bounded by the prescribed 3 MPa at the injection node.
    p = pressure[-1]["values"]
    assert np.isfinite(p).all() and (p >= 0).all()
    assert p.max() >= 3.0e6
