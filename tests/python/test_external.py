"""The external-process protocol (docs/external.md) from Python: a small client written from
the documented framing drives (1) the Python example examples/external/lumped_fluid.py and
(2) our own `fdem-fluid --serve`, over pipes, with scripted init/set/advance/get/end."""

import json
import math
import os
import pathlib
import struct
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "external" / "lumped_fluid.py"


def fluid_bin():
    fdem = pathlib.Path(os.environ.get("FDEM_BIN", str(ROOT / "target" / "release" / "fdem")))
    return fdem.parent / "fdem-fluid"


class Child:
    """A protocol client over a child's stdin/stdout (framing written from docs/external.md)."""

    def __init__(self, argv):
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, cwd=ROOT)

    def send(self, header, arrays=()):
        header = dict(header)
        if arrays:
            header["arrays"] = [{"name": n, "len": len(v)} for n, v in arrays]
        data = json.dumps(header).encode() + b"\n"
        for _, v in arrays:
            data += struct.pack(f"<{len(v)}d", *map(float, v))
        self.proc.stdin.write(data)
        self.proc.stdin.flush()

    def receive(self):
        line = self.proc.stdout.readline()
        assert line.endswith(b"\n"), f"no answer (got {line!r}); exit code {self.proc.poll()}"
        header = json.loads(line)
        arrays = {}
        for spec in header.get("arrays", []):
            raw = self.proc.stdout.read(8 * spec["len"])
            assert len(raw) == 8 * spec["len"]
            arrays[spec["name"]] = np.array(struct.unpack(f"<{spec['len']}d", raw))
        return header, arrays

    def call(self, header, arrays=(), ok=True):
        self.send(header, arrays)
        answer, out = self.receive()
        assert answer.get("ok") is ok, answer
        return answer, out

    def end(self):
        self.call({"cmd": "end"})
        assert self.proc.wait(timeout=30) == 0

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def bits(x):
    return format(struct.unpack("<Q", struct.pack("<d", x))[0], "016x")


def init(child, scene, network, net):
    answer, _ = child.call({"fdem_external": 1, "cmd": "init", "role": "fluid",
                            "scene": str(scene), "network": str(network),
                            "n_nodes": net["n_nodes"], "n_edges": net["n_edges"]})
    return answer


def edge_arrays(net, aperture, broken):
    lengths = [e["length"] if b else 0.0 for e, b in zip(net["edges"], broken)]  # 0 on intact joints
    return [("aperture_start", [aperture if b else 0.0 for b in broken]),
            ("aperture_end", [aperture if b else 0.0 for b in broken]),
            ("edge_length", lengths),
            ("broken", [1.0 if b else 0.0 for b in broken])]


def advance(child, window, t0, t1, exact=True):
    h = {"cmd": "advance", "window": window, "iteration": 0, "t0": t0, "t1": t1, "steps": 1,
         "dt": t1 - t0}
    if exact:
        h.update(t0_bits=bits(t0), t1_bits=bits(t1))
    answer, _ = child.call(h)
    return answer


def pressure(child, net):
    _, out = child.call({"cmd": "get", "names": ["pressure"]})
    assert list(out) == ["pressure"] and len(out["pressure"]) == net["n_nodes"]
    return out["pressure"]


SCENE = """
title = "lumped example: one preset fracture, constant rate"
[domain]
width = 1.0
height = 0.2
[mesh]
size = 0.05
[[fractures]]
from = [0.2, 0.1]
to = [0.8, 0.1]
[fluid]
bulk_modulus = 2.0e9
viscosity = 1.0e-3
initial_aperture = 1.0e-5
[[injection]]
point = [0.5, 0.1]
rate = 1.0e-3
[time]
end = 0.1
"""


def network_of(fdem, scene, path):
    fdem("network", scene, "--out", path)
    return json.loads(path.read_text())


def test_lumped_example_speaks_the_protocol_and_pressure_follows_the_injected_volume(fdem, tmp_path):
    scene = tmp_path / "lumped.toml"
    scene.write_text(SCENE)
    network = tmp_path / "network.json"
    net = network_of(fdem, scene, network)
    child = Child([sys.executable, str(EXAMPLE)])
    try:
        answer = init(child, scene, network, net)
        assert "lumped" in answer["name"]
        # Window 0: the coupler reads the pressure before sending anything.
        assert not pressure(child, net).any()
        broken = [e.get("preset", False) for e in net["edges"]]
        a, rate, k_w = 1e-4, 1e-3, 2e9
        length = sum(e["length"] for e, b in zip(net["edges"], broken) if b)
        assert abs(length - 0.6) < 1e-9
        volume = a * length
        child.call({"cmd": "set"}, edge_arrays(net, a, broken))
        wet_nodes = sorted({n for e, b in zip(net["edges"], broken) if b for n in e["nodes"]})
        dry = np.ones(net["n_nodes"], dtype=bool)
        dry[wet_nodes] = False
        last = 0.0
        history = []
        for k in range(1, 21):
            t0, t1 = 0.005 * (k - 1), 0.005 * k
            d = advance(child, k, t0, t1)["diagnostics"]
            p = pressure(child, net)
            assert math.isclose(d["injected_volume"], rate * t1, rel_tol=1e-12)
            want = k_w * max(rate * t1 / volume - 1.0, 0.0)
            assert np.all(p[wet_nodes] == p[wet_nodes[0]]), "one uniform pressure on the wet network"
            assert not p[dry].any()
            assert math.isclose(p[wet_nodes[0]], want, rel_tol=1e-9, abs_tol=1e-3), (k, p[wet_nodes[0]], want)
            assert math.isclose(d["injection_pressure"], want, rel_tol=1e-9, abs_tol=1e-3)
            assert p[wet_nodes[0]] >= last, "pressure must not fall under constant injection"
            last = p[wet_nodes[0]]
            history.append(last)
        assert history[5] == 0.0 and history[-1] > 1e8  # fills at t = 0.06 s, then compresses
        # The fracture opens to twice its aperture: the same fluid no longer fills it.
        child.call({"cmd": "set"}, edge_arrays(net, 2 * a, broken))
        advance(child, 21, 0.1, 0.1)
        assert not pressure(child, net).any()
        # Refusals keep the child serving.
        bad = edge_arrays(net, a, broken)
        bad[0] = ("aperture_start", bad[0][1][:-1])
        answer, _ = child.call({"cmd": "set"}, bad, ok=False)
        assert "aperture_start" in answer["error"]
        answer, _ = child.call({"cmd": "fly"}, ok=False)
        assert "unknown command" in answer["error"]
        child.end()
    finally:
        child.kill()


def flow1d_series(x, t, p0=1e7, a=3e-5, k_w=2e9, mu=1e-3, length=1.0):
    d = k_w * a * a / (12 * mu)
    s = sum(math.exp(-(2 * n + 1) ** 2 * math.pi ** 2 * d * t / (4 * length ** 2))
            * np.sin((2 * n + 1) * math.pi * x / (2 * length)) / (2 * n + 1) for n in range(200))
    return p0 * (1 - 4 / math.pi * s)


def test_fdem_fluid_serve_answers_a_python_client(fdem, tmp_path):
    exe = fluid_bin()
    if not exe.is_file():
        pytest.skip(f"{exe} is not built (tests/run builds it)")
    scene = ROOT / "scenes" / "flow1d.toml"
    network = tmp_path / "flow1d.json"
    net = network_of(fdem, scene, network)
    child = Child([str(exe), "--serve"])
    try:
        assert init(child, scene, network, net)["name"] == "fdem-fluid"
        assert not pressure(child, net).any()
        child.call({"cmd": "set"}, edge_arrays(net, 3e-5, [True] * net["n_edges"]))
        xy = np.array([[n["x"], n["y"]] for n in net["nodes"]])
        source = int(np.argmin(np.hypot(xy[:, 0], xy[:, 1] - 0.1)))
        previous = np.zeros(net["n_nodes"])
        for k in range(1, 25):
            # Plain JSON times every other window: the server must read both forms.
            advance(child, k, 1e-4 * (k - 1), 1e-4 * k, exact=k % 2 == 0)
            p = pressure(child, net)
            assert p[source] == 1e7
            assert np.all(p >= 0) and np.all(p <= 1e7 * (1 + 1e-12))
            assert np.all(p >= previous - 1e-6 * 1e7), "pressure must rise everywhere under a fixed inlet pressure"
            previous = p
        exact = flow1d_series(xy[:, 0], 24e-4)
        err = np.linalg.norm(p - exact) / np.linalg.norm(exact)
        assert err < 0.05, err
        answer, _ = child.call({"cmd": "get", "names": ["saturation"]}, ok=False)
        assert "saturation" in answer["error"]
        bad = edge_arrays(net, 3e-5, [True] * net["n_edges"])[:3]
        answer, _ = child.call({"cmd": "set"}, bad, ok=False)
        assert "broken" in answer["error"]
        child.end()
    finally:
        child.kill()


def test_fdem_fluid_serve_rejects_garbage(tmp_path):
    exe = fluid_bin()
    if not exe.is_file():
        pytest.skip(f"{exe} is not built (tests/run builds it)")
    proc = subprocess.run([str(exe), "--serve"], input=b"hello\n", capture_output=True, timeout=30)
    assert proc.returncode == 2
    answer = json.loads(proc.stdout.splitlines()[0])
    assert answer["ok"] is False and "not JSON" in answer["error"]
    assert b"not JSON" in proc.stderr
