#!/usr/bin/env python3
"""A lumped-pressure fluid model for fdem, speaking the external-process protocol
(`fdem_external` version 1, docs/external.md) on stdin/stdout. Use it as the template for
coupling your own fluid model, in Python or anything else.

Model (deliberately simple; state its limits honestly):
- The wet network is every open edge (a joint reported broken, a preset fracture, a well)
  connected to an injection node through open edges.
- Its volume is V = sum over wet edges of l * (max(a_start, d0) + max(a_end, d0)) / 2, with d0 =
  fluid.initial_aperture (before anything is open: the injection nodes' edges at d0, with
  their rest lengths from the network file, since the solid sends length 0 on intact joints).
- The fluid holds one uniform pressure over the wet network (infinitely permeable: no
  viscous pressure drop, no gravity). Its amount, as a volume at zero pressure, is
  M = s0 * V_first + sum(rate * (t - start)) with s0 = fluid.initial_saturation and V_first the
  wet volume of the first window; the fill m = M / V gives p = K_w * max(m - 1, 0) (unsaturated
  below m = 1). A prescribed-pressure injection in force holds p instead.
- Pressure is p on the wet nodes and 0 elsewhere. The model has no memory beyond M(t), so
  re-iterating a window (implicit coupling) needs no checkpoint.
It is a fair model when the pressure diffuses through the fracture much faster than a window
(L^2 / D << window, D = K_w a^2 / (12 mu)); it ignores the pressure drop along the fracture.

Usage: the coupler starts it (`python3 examples/external/lumped_fluid.py`) and talks to it; to
try it by hand see tests/python/test_external.py. Needs Python >= 3.11 (tomllib) and numpy.
"""

import json
import struct
import sys
import tomllib
from collections import deque

import numpy as np

PROTOCOL = "fdem_external"
VERSION = 1


# ---- framing: copy this part into your own model -------------------------------------------

def read_message(inp):
    """One message from a binary stream: (header dict, {name: float64 array}), or None at EOF.
    The header is one JSON line; its optional `arrays` list announces the payload that follows:
    each array's `len` little-endian float64 values, in list order."""
    line = inp.readline()
    if not line:
        return None
    if not line.endswith(b"\n"):
        raise EOFError("the stream ended inside a header line")
    header = json.loads(line)
    arrays = {}
    for spec in header.pop("arrays", None) or []:
        n = int(spec["len"])
        data = inp.read(8 * n)
        if len(data) != 8 * n:
            raise EOFError(f"payload of {spec['name']}: got {len(data)} of {8 * n} bytes")
        arrays[spec["name"]] = np.frombuffer(data, dtype="<f8").copy()
    return header, arrays


def write_message(out, header, arrays=()):
    """Writes a header (dict) and the (name, values) arrays as its payload, then flushes.
    JSON has no NaN or Infinity: send null for an unknown number."""
    header = dict(header)
    arrays = [(name, np.ascontiguousarray(values, dtype="<f8")) for name, values in arrays]
    if arrays:
        header["arrays"] = [{"name": name, "len": int(v.size)} for name, v in arrays]
    out.write(json.dumps(header, allow_nan=False).encode("utf-8") + b"\n")
    for _, v in arrays:
        out.write(v.tobytes())
    out.flush()


def header_float(header, key):
    """A float header field, exact: `key_bits` (16 hex digits of the IEEE-754 bits) if given,
    else the JSON number (Python's json parses it exactly anyway)."""
    bits = header.get(key + "_bits")
    if bits is not None:
        return struct.unpack(">d", bytes.fromhex(bits))[0]
    value = header.get(key)
    return None if value is None else float(value)


def log(*args):
    print("lumped_fluid:", *args, file=sys.stderr, flush=True)


# ---- the model -----------------------------------------------------------------------------

EDGE_ARRAYS = ("aperture_start", "aperture_end", "edge_length", "broken")


class LumpedFluid:
    def __init__(self, scene_path, network_path, n_nodes, n_edges):
        with open(scene_path, "rb") as f:
            scene = tomllib.load(f)
        fluid = scene.get("fluid")
        if fluid is None:
            raise ValueError(f"{scene_path}: the scene has no [fluid] section")
        self.k_w = float(fluid["bulk_modulus"])
        self.d0 = float(fluid["initial_aperture"])
        self.s0 = float(fluid.get("initial_saturation", 0.0))
        with open(network_path) as f:
            net = json.load(f)
        if net.get("format") != "fdem.network.v1":
            raise ValueError(f"{network_path}: not an fdem.network.v1 file")
        if (net["n_nodes"], net["n_edges"]) != (n_nodes, n_edges):
            raise ValueError(f"{network_path}: sizes differ from init")
        self.n_nodes, self.n_edges = n_nodes, n_edges
        self.xy = np.array([[n["x"], n["y"]] for n in net["nodes"]]).reshape(-1, 2)
        self.ends = np.array([e["nodes"] for e in net["edges"]], dtype=np.int64).reshape(-1, 2)
        self.is_well = np.array([e["kind"] == "well" for e in net["edges"]], dtype=bool)
        self.always_open = self.is_well | np.array([bool(e.get("preset", False)) for e in net["edges"]])
        self.rest_length = np.array([e["length"] for e in net["edges"]], dtype=float)
        self.adjacent = [[] for _ in range(n_nodes)]
        for e, (a, b) in enumerate(self.ends):
            self.adjacent[a].append(e)
            self.adjacent[b].append(e)
        self.injections = [self._resolve(i, inj, net) for i, inj in enumerate(scene.get("injection", []))]
        self.sources = sorted({n for nodes, _, _, _ in self.injections for n in nodes})
        self.inputs = {
            "aperture_start": np.zeros(n_edges),
            "aperture_end": np.zeros(n_edges),
            "edge_length": self.rest_length.copy(),
            "broken": np.zeros(n_edges),
        }
        self.pressure = np.zeros(n_nodes)
        self.first_window = None
        self.fluid0 = 0.0

    def _resolve(self, i, inj, net):
        """(nodes, kind, value, start) of one [[injection]], targets as in docs/scene.md."""
        if "hole" in inj:
            nodes = [n["id"] for n in net["nodes"] if n["hole"] == inj["hole"]]
        else:
            candidates = range(self.n_nodes)
            if "well" in inj:
                candidates = sorted({int(n) for e, (a, b) in enumerate(self.ends)
                                     if self.is_well[e] and net["edges"][e]["well"] == inj["well"]
                                     for n in (a, b)})
            if "point" in inj:
                p = np.asarray(inj["point"], dtype=float)
                d = [np.hypot(*(self.xy[n] - p)) for n in candidates]
                candidates = [candidates[int(np.argmin(d))]]
            nodes = list(candidates)
        if not nodes:
            raise ValueError(f"injection[{i}]: no hydraulic node to inject into")
        kind = "rate" if "rate" in inj else "pressure"
        return nodes, kind, float(inj[kind]), float(inj.get("start", 0.0))

    def set(self, arrays):
        for name in arrays:
            if name not in EDGE_ARRAYS:
                raise ValueError(f"unknown array {name!r} for a fluid")
        for name in EDGE_ARRAYS:
            v = arrays.get(name)
            if v is None or v.size != self.n_edges:
                raise ValueError(f"{name}: need {self.n_edges} values")
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{name}: values must be finite")
        self.inputs = {name: arrays[name] for name in EDGE_ARRAYS}

    def wet_edges(self):
        """Open edges connected to an injection node through open edges (breadth-first)."""
        open_ = (self.inputs["broken"] != 0.0) | self.always_open
        wet = np.zeros(self.n_edges, dtype=bool)
        seen = np.zeros(self.n_nodes, dtype=bool)
        queue = deque(self.sources)
        seen[self.sources] = True
        while queue:
            n = queue.popleft()
            for e in self.adjacent[n]:
                if open_[e] and not wet[e]:
                    wet[e] = True
                    for m in self.ends[e]:
                        if not seen[m]:
                            seen[m] = True
                            queue.append(m)
        return wet

    def advance(self, window, iteration, t0, t1):
        a = np.maximum(self.inputs["aperture_start"], self.d0)
        b = np.maximum(self.inputs["aperture_end"], self.d0)
        length = self.inputs["edge_length"]
        wet = self.wet_edges()
        volume = float(np.sum(0.5 * (a + b)[wet] * length[wet]))
        if volume <= 0.0:
            # Nothing open yet: the fluid sits in the injection nodes' edges at d0.
            near = sorted({e for n in self.sources for e in self.adjacent[n]})
            volume = float(np.sum(self.d0 * self.rest_length[near])) / 2.0
        if self.first_window is None or window == self.first_window:
            self.first_window = window  # the initial fill refers to the first window's geometry
            self.fluid0 = self.s0 * volume
        injected = sum(v * max(0.0, t1 - start) for _, kind, v, start in self.injections if kind == "rate")
        held = [v for _, kind, v, start in self.injections if kind == "pressure" and start <= t1]
        if held:
            p = max(held)
            injected = volume * (1.0 + p / self.k_w) - self.fluid0
        else:
            fill = (self.fluid0 + injected) / volume if volume > 0.0 else 0.0
            p = self.k_w * max(fill - 1.0, 0.0)
        if p > self.k_w:
            raise ValueError(f"t = {t1:.6e} s: pressure {p:.3e} Pa exceeds K_w = {self.k_w:.3e} Pa "
                             "(the fluid is compressed by more than 100 %: the fractures hold far "
                             "less than was injected)")
        self.pressure = np.zeros(self.n_nodes)
        self.pressure[np.unique(self.ends[wet])] = p
        self.pressure[self.sources] = p
        return {
            "injection_pressure": p if self.injections else None,
            "injected_volume": injected,
            "wetted_length": float(np.sum(length[wet])),
        }


def handle(model, header, arrays):
    """Answers one request: (answer header, answer arrays). Raises on a refused request."""
    cmd = header.get("cmd")
    if cmd == "init":
        if header.get(PROTOCOL) != VERSION:
            raise ValueError(f"this model speaks {PROTOCOL} version {VERSION}")
        if header.get("role") != "fluid":
            raise ValueError(f"role {header.get('role')!r}: this model is a fluid")
        model[0] = LumpedFluid(header["scene"], header["network"], header["n_nodes"], header["n_edges"])
        return {"ok": True, "name": "lumped_fluid.py (uniform pressure)"}, []
    if cmd == "end":
        return {"ok": True}, []
    m = model[0]
    if m is None:
        raise ValueError(f"{cmd!r} before init")
    if cmd == "set":
        m.set(arrays)
        return {"ok": True}, []
    if cmd == "advance":
        d = m.advance(header["window"], header.get("iteration", 0),
                      header_float(header, "t0"), header_float(header, "t1"))
        return {"ok": True, "diagnostics": d}, []
    if cmd == "get":
        out = []
        for name in header["names"]:
            if name != "pressure":
                raise ValueError(f"a fluid has no output {name!r}")
            out.append(("pressure", m.pressure))
        return {"ok": True}, out
    raise ValueError(f"unknown command {cmd!r}")


def main():
    inp, out = sys.stdin.buffer, sys.stdout.buffer
    sys.stdout = sys.stderr  # a stray print() must not corrupt the protocol stream
    model = [None]
    while True:
        try:
            msg = read_message(inp)
        except (ValueError, EOFError, KeyError) as e:
            log(f"cannot read a message: {e}")
            write_message(out, {"ok": False, "error": f"cannot read the message: {e}"})
            return 2
        if msg is None:
            log("the coupler closed the connection without end")
            return 1
        header, arrays = msg
        try:
            answer, answer_arrays = handle(model, header, arrays)
        except Exception as e:  # every refusal goes back as ok: false
            answer, answer_arrays = {"ok": False, "error": f"{type(e).__name__}: {e}"}, []
        write_message(out, answer, answer_arrays)
        if header.get("cmd") == "end":
            return 0


if __name__ == "__main__":
    sys.exit(main())
