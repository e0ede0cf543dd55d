"""solid.fmu and fluid.fmu (FMI 3.0 co-simulation, built by `fdem fmu SCENE`) driven by fmpy:
validation, a Gauss-Seidel master loop that reproduces `fdem run` bit for bit, FMU-state
rollback and serialisation, and misuse that must return fmi3Error without crashing."""

import ctypes
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

ROOT = Path(__file__).resolve().parents[2]
FDEM = os.environ.get("FDEM_BIN", str(ROOT / "target" / "release" / "fdem"))
SCENE = ROOT / "scenes" / "coupled_small.toml"
sys.path.insert(0, str(ROOT / "examples" / "python"))
import read_log  # noqa: E402

SYNC = 5  # coupled_small's [coupling] sync_steps
STEPS = 300


class Fmu:
    """One FMU instance with numpy-buffer access to its variables by name."""

    def __init__(self, path, name, unzipdir=None):
        self.md = read_model_description(str(path))
        self.unzipdir = unzipdir or extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.n = {}
        self.messages = []

        def log(env, status, category, message):
            self.messages.append((status, message.decode()))

        self.slave = FMU3Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.slave.instantiate(logMessage=log)
        self.slave.enterInitializationMode(startTime=0.0)
        self.slave.exitInitializationMode()
        ne, nn = self.slave.getUInt64([self.vr["n_edges"], self.vr["n_nodes"]])
        self.ne, self.nn = int(ne), int(nn)
        for v in self.md.modelVariables:
            self.n[v.name] = (
                1 if not v.dimensions else (self.ne if v.dimensions[0].valueReference == self.vr["n_edges"] else self.nn)
            )

    def _vr(self, name):
        return (ctypes.c_uint32 * 1)(self.vr[name])

    def get(self, name):
        n = self.n[name]
        a = np.zeros(n)
        self.slave.fmi3GetFloat64(self.slave.component, self._vr(name), 1,
                                  a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), n)
        return a

    def get_bool(self, name):
        n = self.n[name]
        a = np.zeros(n, dtype=np.bool_)
        self.slave.fmi3GetBoolean(self.slave.component, self._vr(name), 1,
                                  a.ctypes.data_as(ctypes.POINTER(ctypes.c_bool)), n)
        return a

    def set(self, name, a):
        a = np.ascontiguousarray(a, dtype=np.float64)
        self.slave.fmi3SetFloat64(self.slave.component, self._vr(name), 1,
                                  a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), a.size)

    def set_bool(self, name, a):
        a = np.ascontiguousarray(a, dtype=np.bool_)
        self.slave.fmi3SetBoolean(self.slave.component, self._vr(name), 1,
                                  a.ctypes.data_as(ctypes.POINTER(ctypes.c_bool)), a.size)

    def free(self):
        self.slave.terminate()
        self.slave.freeInstance()


def step_size(t0, t1):
    """h with t0 + h == t1 exactly (the FMUs end a step at t0 + h; the coupler accumulates t1)."""
    h = t1 - t0
    while t0 + h < t1:
        h = math.nextafter(h, math.inf)
    while t0 + h > t1:
        h = math.nextafter(h, -math.inf)
    assert t0 + h == t1
    return h


class Master:
    """Gauss-Seidel over windows of SYNC solid steps (the coupler's scheme)."""

    def __init__(self, solid, fluid):
        self.solid, self.fluid = solid, fluid
        self.t = 0.0
        self.steps = 0
        self.p = fluid.get("pressure")

    def window(self, k=SYNC):
        s, f = self.solid, self.fluid
        s.set("pressure", self.p)
        dt = s.get("dt")[0]
        t1 = self.t
        for _ in range(k):
            t1 += dt
        h = step_size(self.t, t1)
        s.slave.doStep(self.t, h)
        out = {n: s.get(n) for n in ("aperture_start", "aperture_end", "edge_length")}
        out["broken"] = s.get_bool("broken")
        for n in ("aperture_start", "aperture_end", "edge_length"):
            f.set(n, out[n])
        f.set_bool("broken", out["broken"])
        f.slave.doStep(self.t, h)
        self.p = f.get("pressure")
        out["pressure"] = self.p
        out["t1"] = t1
        self.t = t1
        self.steps += k
        return out


def test_validate_both_fmus(small_fmus):
    for name in ("solid", "fluid"):
        problems = validate_fmu(str(small_fmus / f"{name}.fmu"))
        assert problems == [], f"{name}.fmu: {problems}"


def test_structural_parameters_start_at_the_scene_sizes(small_fmus, tmp_path):
    net = tmp_path / "net.json"
    subprocess.run([FDEM, "network", str(SCENE), "--out", str(net)], check=True)
    import json

    n = json.loads(net.read_text())
    for name in ("solid", "fluid"):
        md = read_model_description(str(small_fmus / f"{name}.fmu"))
        start = {v.name: v.start for v in md.modelVariables}
        assert int(start["n_edges"]) == n["n_edges"]
        assert int(start["n_nodes"]) == n["n_nodes"]
        assert start["scene"] == "coupled_small.toml"


def test_python_master_matches_fdem_run_bit_for_bit(small_fmus, tmp_path):
    out = tmp_path / "run"
    subprocess.run([FDEM, "run", str(SCENE), "--out", str(out), "--max-steps", str(STEPS),
                    "--quiet", "--no-timing"], check=True)
    log = out / "coupling.mcap"
    logged = {t: read_log.read(log, f"/{'fluid' if t == 'pressure' else 'solid'}/{t}")
              for t in ("aperture_start", "aperture_end", "edge_length", "broken", "pressure")}
    solid, fluid = Fmu(small_fmus / "solid.fmu", "solid"), Fmu(small_fmus / "fluid.fmu", "fluid")
    m = Master(solid, fluid)
    # Window 0: the initial outputs.
    assert np.array_equal(m.p, logged["pressure"][0]["values"])
    assert np.array_equal(solid.get("aperture_start"), logged["aperture_start"][0]["values"])
    windows = 0
    while m.steps < STEPS:
        o = m.window(min(SYNC, STEPS - m.steps))
        windows += 1
        for name, msgs in logged.items():
            want = msgs[windows]
            assert want["window"] == windows
            got = o[name].astype(np.float64)
            assert np.array_equal(got, want["values"]), f"window {windows}: {name} differs"
            assert o["t1"] == want["t1"], f"window {windows}: t1 {o['t1']!r} != {want['t1']!r}"
    assert windows == len(logged["pressure"]) - 1
    # Something happened: the notch is pressurised.
    assert m.p.max() > 0
    solid.free()
    fluid.free()


def test_fmu_state_rollback_reproduces_a_window(small_fmus):
    solid, fluid = Fmu(small_fmus / "solid.fmu", "solid"), Fmu(small_fmus / "fluid.fmu", "fluid")
    m = Master(solid, fluid)
    for _ in range(20):
        m.window()
    ss, fs = solid.slave.getFMUState(), fluid.slave.getFMUState()
    t, p = m.t, m.p.copy()
    first = m.window()
    m.window()  # go further, then roll back
    solid.slave.setFMUState(ss)
    fluid.slave.setFMUState(fs)
    m.t, m.p = t, p
    again = m.window()
    for k in first:
        assert np.array_equal(np.asarray(first[k]), np.asarray(again[k])), k
    solid.slave.freeFMUState(ss)
    fluid.slave.freeFMUState(fs)
    solid.free()
    fluid.free()


def test_serialised_state_continues_identically_in_a_new_instance(small_fmus):
    solid, fluid = Fmu(small_fmus / "solid.fmu", "solid"), Fmu(small_fmus / "fluid.fmu", "fluid")
    m = Master(solid, fluid)
    for _ in range(30):
        m.window()
    blobs = []
    for x in (solid, fluid):
        st = x.slave.getFMUState()
        blobs.append(x.slave.serializeFMUState(st))
        x.slave.freeFMUState(st)
    assert all(bytes(b[:8]) == b"FDEMFMUS" for b in blobs)
    t, p = m.t, m.p.copy()
    reference = [m.window() for _ in range(10)]

    solid2 = Fmu(small_fmus / "solid.fmu", "solid2", unzipdir=solid.unzipdir)
    fluid2 = Fmu(small_fmus / "fluid.fmu", "fluid2", unzipdir=fluid.unzipdir)
    for x, b in ((solid2, blobs[0]), (fluid2, blobs[1])):
        st = x.slave.deserializeFMUState(b)
        x.slave.setFMUState(st)
        x.slave.freeFMUState(st)
    m2 = Master(solid2, fluid2)
    m2.t, m2.p = t, p
    # The restored fluid recomputes its node pressures from the restored fill and the inputs
    # saved with it: equal to the last bits or nearly (the next windows are bit-identical).
    assert np.allclose(fluid2.get("pressure"), p, rtol=1e-12, atol=0)
    for want in reference:
        got = m2.window()
        for k in want:
            assert np.array_equal(np.asarray(got[k]), np.asarray(want[k])), k
    for x in (solid, fluid, solid2, fluid2):
        x.free()


def test_full_contact_state_serialises_and_continues_identically(tmp_path):
    """Contact mode "full" (scenes/contact_impact.toml): the detector and friction state are in
    the serialised FMU state, so a new instance continues bit for bit."""
    subprocess.run([FDEM, "fmu", str(ROOT / "scenes" / "contact_impact.toml"), "--out", str(tmp_path)],
                   check=True, capture_output=True)
    a = Fmu(tmp_path / "solid.fmu", "a")

    def windows(s, t, n):
        out = []
        for _ in range(n):
            h = 5 * s.get("dt")[0]
            s.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t += h
            out.append((s.get("aperture_start"), s.get("kinetic_energy")))
        return t, out

    t, _ = windows(a, 0.0, 40)
    st = a.slave.getFMUState()
    blob = a.slave.serializeFMUState(st)
    a.slave.freeFMUState(st)
    _, want = windows(a, t, 20)
    assert want[-1][1][0] > 0.0  # the blocks are moving: the contact state matters
    b = Fmu(tmp_path / "solid.fmu", "b", unzipdir=a.unzipdir)
    st = b.slave.deserializeFMUState(blob)
    b.slave.setFMUState(st)
    b.slave.freeFMUState(st)
    _, got = windows(b, t, 20)
    for (x, e), (y, f) in zip(want, got):
        assert np.array_equal(x, y) and np.array_equal(e, f)
    a.free()
    b.free()


MISUSE = r"""
import ctypes, sys
from fmpy import extract, read_model_description
path = sys.argv[1]
md = read_model_description(path)
d = extract(path)
lib = ctypes.CDLL(f"{d}/binaries/x86_64-linux/{md.coSimulation.modelIdentifier}.so")
vr = {v.name: v.valueReference for v in md.modelVariables}
msgs = []
CB = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
cb = CB(lambda env, status, cat, msg: msgs.append(msg.decode()))
lib.fmi3InstantiateCoSimulation.restype = ctypes.c_void_p
lib.fmi3InstantiateCoSimulation.argtypes = [ctypes.c_char_p] * 3 + [ctypes.c_bool] * 4 + [
    ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p, CB, ctypes.c_void_p]
def inst(resources=f"{d}/resources/".encode()):
    return lib.fmi3InstantiateCoSimulation(b"x", md.guid.encode(), resources, False, True, False,
                                           False, None, 0, None, cb, None)
for f in ("fmi3EnterInitializationMode", "fmi3ExitInitializationMode", "fmi3DoStep",
          "fmi3GetFloat64", "fmi3SetFloat64", "fmi3SetString", "fmi3FreeInstance", "fmi3Terminate",
          "fmi3GetFMUState", "fmi3DeserializeFMUState", "fmi3GetFloat32"):
    getattr(lib, f).argtypes = None
lib.fmi3EnterInitializationMode.argtypes = [ctypes.c_void_p, ctypes.c_bool, ctypes.c_double,
                                            ctypes.c_double, ctypes.c_bool, ctypes.c_double]
lib.fmi3DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool,
                           ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
lib.fmi3FreeInstance.argtypes = [ctypes.c_void_p]
lib.fmi3FreeInstance.restype = None
for f in ("fmi3ExitInitializationMode", "fmi3Terminate"):
    getattr(lib, f).argtypes = [ctypes.c_void_p]
F64 = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint32), ctypes.c_size_t,
       ctypes.POINTER(ctypes.c_double), ctypes.c_size_t]
lib.fmi3GetFloat64.argtypes = F64
lib.fmi3SetFloat64.argtypes = F64
lib.fmi3GetFloat32.argtypes = F64
lib.fmi3SetString.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint32), ctypes.c_size_t,
                              ctypes.POINTER(ctypes.c_char_p), ctypes.c_size_t]
lib.fmi3DeserializeFMUState.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t,
                                        ctypes.POINTER(ctypes.c_void_p)]
ERROR = 3
def vrs(*names):
    return (ctypes.c_uint32 * len(names))(*[vr[n] for n in names])
out_name = "pressure" if "pressure" in vr and md.coSimulation.modelIdentifier == "fluid" else "aperture_start"
results = {}

# Wrong call order: doStep and exitInitializationMode before initialization.
i = inst()
results["doStep before init"] = lib.fmi3DoStep(i, 0.0, 1e-6, True, None, None, None, None)
results["exit before enter"] = lib.fmi3ExitInitializationMode(i)
buf = (ctypes.c_double * 100000)()
results["get output before init"] = lib.fmi3GetFloat64(i, vrs(out_name), 1, buf, 1)
results["unsupported type"] = lib.fmi3GetFloat32(i, vrs(out_name), 1, buf, 1)
assert lib.fmi3EnterInitializationMode(i, False, 0.0, 0.0, False, 0.0) == 0, msgs
assert lib.fmi3ExitInitializationMode(i) == 0, msgs
# Wrong nValues.
n = {"aperture_start": md.modelVariables}  # placeholder
results["nValues short"] = lib.fmi3GetFloat64(i, vrs(out_name), 1, buf, 3)
results["nValues zero"] = lib.fmi3GetFloat64(i, vrs(out_name), 1, buf, 0)
results["unknown vr"] = lib.fmi3GetFloat64(i, (ctypes.c_uint32 * 1)(9999), 1, buf, 1)
results["set an output"] = lib.fmi3SetFloat64(i, vrs(out_name), 1, buf, 1)
results["set scene in step mode"] = lib.fmi3SetString(i, vrs("scene"), 1, (ctypes.c_char_p * 1)(b"x.toml"), 1)
results["doStep wrong time"] = lib.fmi3DoStep(i, 1.0, 1e-6, True, None, None, None, None)
results["doStep negative h"] = lib.fmi3DoStep(i, 0.0, -1.0, True, None, None, None, None)
st = ctypes.c_void_p()
results["deserialize garbage"] = lib.fmi3DeserializeFMUState(i, b"garbage-bytes-here", 18, ctypes.byref(st))
lib.fmi3Terminate(i)
lib.fmi3FreeInstance(i)

# Bad scene path.
i = inst()
assert lib.fmi3SetString(i, vrs("scene"), 1, (ctypes.c_char_p * 1)(b"no/such/scene.toml"), 1) == 0
results["bad scene"] = lib.fmi3EnterInitializationMode(i, False, 0.0, 0.0, False, 0.0)
lib.fmi3FreeInstance(i)

# NULL resource path (the scene is relative to the resources).
i = inst(None)
assert i, "instantiation with resourcePath = NULL must still give an instance"
results["NULL resourcePath"] = lib.fmi3EnterInitializationMode(i, False, 0.0, 0.0, False, 0.0)
lib.fmi3FreeInstance(i)

# Resource path without a trailing slash works.
i = inst(f"{d}/resources".encode())
results["no trailing slash"] = lib.fmi3EnterInitializationMode(i, False, 0.0, 0.0, False, 0.0)
lib.fmi3FreeInstance(i)

# NULL instance.
results["NULL instance"] = lib.fmi3ExitInitializationMode(None)
# Wrong token.
results["wrong token (NULL instance)"] = int(bool(lib.fmi3InstantiateCoSimulation(
    b"x", b"{nope}", None, False, True, False, False, None, 0, None, cb, None)))
for k, v in results.items():
    print(f"{k}={v}")
print("MESSAGES=" + " | ".join(msgs))
"""


@pytest.mark.parametrize("name", ["solid", "fluid"])
def test_misuse_returns_fmi3error_and_never_crashes(small_fmus, tmp_path, name):
    script = tmp_path / "misuse.py"
    script.write_text(textwrap.dedent(MISUSE))
    proc = subprocess.run([sys.executable, str(script), str(small_fmus / f"{name}.fmu")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    res = dict(line.split("=", 1) for line in proc.stdout.splitlines() if "=" in line)
    messages = res.pop("MESSAGES")
    ok = {"no trailing slash": "0", "wrong token (NULL instance)": "0"}
    for k, v in res.items():
        assert v == ok.get(k, "3"), f"{k}: status {v} ({messages})"
    for needle in ("nValues", "not allowed in state", "not found", "no resource path",
                   "not supported", "no variable has value reference"):
        assert needle in messages, needle
