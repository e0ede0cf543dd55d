"""Calls every fmi3* function of one FMU (the list comes from the vendored fmi3FunctionTypes.h,
checked against the library's dynamic symbols) in every lifecycle state, with NULL for each
pointer argument, and with out-of-range values. Run by test_fmu_robust.py in a subprocess:

    python fmu_robust_driver.py FMU HEADER

Before each call it prints `BEGIN <case>` (flushed), after it `CASE <case> <status>
<expected>`: if the host process dies, the last BEGIN names the call that killed it. Ends with
`DONE <cases>`. Expected is `error` (fmi3Error or fmi3Discard), `ok` (fmi3OK or fmi3Warning) or
`any` (only: no crash and a valid status).
"""

import ctypes
import os
import re
import subprocess
import sys

from fmpy import extract, read_model_description

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
FMU_PATH, HEADER = sys.argv[1], sys.argv[2]
md = read_model_description(FMU_PATH)
MID = md.coSimulation.modelIdentifier
UNZIP = extract(FMU_PATH, unzipdir=os.path.join(os.getcwd(), f"{MID}_unzipped"))  # in the test's tmp folder
SO = f"{UNZIP}/binaries/x86_64-linux/{MID}.so"
lib = ctypes.CDLL(SO)
RESOURCES = f"{UNZIP}/resources/".encode()
VARS = {v.name: v for v in md.modelVariables}
VR = {v.name: v.valueReference for v in md.modelVariables}
SCENE = VARS["scene"].start.encode()  # the packaged scene, relative to the resources
OUTPUTS = [v.name for v in md.modelVariables if v.causality == "output"]
INPUTS = [v.name for v in md.modelVariables if v.causality == "input"]

# --- The function list: every typedef of fmi3FunctionTypes.h, and the library's exports. ---
text = re.sub(r"/\*.*?\*/", "", open(HEADER).read(), flags=re.S)
text = re.sub(r"//[^\n]*", "", text)
FUNCS = {}
for ret, name, params in re.findall(r"typedef\s+([\w\s\*]+?)\s*\b(fmi3\w+)TYPE\s*\((.*?)\)\s*;", text, re.S):
    ps = []
    for p in params.split(","):
        p = " ".join(p.split())
        if p in ("", "void"):
            continue
        words = re.findall(r"\w+", p)
        pname = words[-1]
        ptype = [w for w in words[:-1] if w != "const"][0]
        pointer = "*" in p or "[" in p
        ps.append((pname, ptype, pointer))
    FUNCS[name] = (" ".join(ret.split()), ps)
nm = subprocess.run(["nm", "-D", "--defined-only", SO], capture_output=True, text=True, check=True)
EXPORTED = {line.split()[-1] for line in nm.stdout.splitlines() if line.split()[-1].startswith("fmi3")}
print(f"HEADER_FUNCTIONS {len(FUNCS)}")
print(f"EXPORTED_FUNCTIONS {len(EXPORTED)}")
print("MISSING " + " ".join(sorted(set(FUNCS) - EXPORTED)))
print("EXTRA " + " ".join(sorted(EXPORTED - set(FUNCS))))

SCALAR = {
    "fmi3Float64": ctypes.c_double, "fmi3Float32": ctypes.c_float, "fmi3Boolean": ctypes.c_bool,
    "size_t": ctypes.c_size_t, "fmi3ValueReference": ctypes.c_uint32, "fmi3Int32": ctypes.c_int32,
    "fmi3UInt64": ctypes.c_uint64, "fmi3Clock": ctypes.c_bool,
}
CB = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
messages = []
log_cb = CB(lambda env, status, cat, msg: messages.append(msg.decode(errors="replace")))
for name, (ret, ps) in FUNCS.items():
    if name not in EXPORTED:
        continue
    f = getattr(lib, name)
    f.argtypes = [ctypes.c_void_p if ptr or t not in SCALAR else SCALAR[t] for _, t, ptr in ps]
    f.restype = {"fmi3Status": ctypes.c_int, "void": None, "const char*": ctypes.c_char_p}.get(ret, ctypes.c_void_p)

# --- Instances in each lifecycle state. ---
def instantiate(resources=RESOURCES, token=md.guid.encode(), logger=log_cb):
    return lib.fmi3InstantiateCoSimulation(b"robust", token, resources, False, True, False, False,
                                           None, 0, None, logger, None)

def sizes(inst):
    buf = (ctypes.c_uint64 * 2)()
    lib.fmi3GetUInt64(inst, ctypes.cast((ctypes.c_uint32 * 2)(VR["n_edges"], VR["n_nodes"]), ctypes.c_void_p), 2, ctypes.cast(buf, ctypes.c_void_p), 2)
    return int(buf[0]), int(buf[1])

def count(name, ne, nn):
    v = VARS[name]
    if not v.dimensions:
        return 1
    return ne if v.dimensions[0].valueReference == VR["n_edges"] else nn

def step_h(inst):
    """A valid communication step: one solid step (its dt output), or 1 µs for the fluid."""
    if "dt" in VR:
        d = (ctypes.c_double * 1)()
        lib.fmi3GetFloat64(inst, ctypes.cast((ctypes.c_uint32 * 1)(VR["dt"]), ctypes.c_void_p), 1, ctypes.cast(d, ctypes.c_void_p), 1)
        return d[0]
    return 1e-6

def fail_step(inst):
    """Drives a Step-mode instance into the failed state through a step the model refuses."""
    if "dt" in VR:  # the solid: not a whole number of solid steps
        return lib.fmi3DoStep(inst, 0.0, 1.5 * step_h(inst), False, None, None, None, None)
    # The fluid: a negative well length reaches the solver only in doStep.
    ne, nn = sizes(inst)
    a = (ctypes.c_double * ne)(*([-1.0] * ne))
    vrs = (ctypes.c_uint32 * 1)(VR["edge_length"])
    lib.fmi3SetFloat64(inst, ctypes.cast(vrs, ctypes.c_void_p), 1, ctypes.cast(a, ctypes.c_void_p), ne)
    return lib.fmi3DoStep(inst, 0.0, 1e-6, False, None, None, None, None)

def valid_inputs(inst):
    """Inputs a doStep accepts (the start values, zeros, are not: the fluid needs lengths > 0
    on its wells, the lumped fluid a wetted volume)."""
    ne, nn = sizes(inst)
    for name in INPUTS:
        v = VARS[name]
        if v.type == "Boolean":  # every edge open: the lumped fluid needs a wetted volume
            k = count(name, ne, nn)
            b = (ctypes.c_bool * k)(*([True] * k))
            vrs = (ctypes.c_uint32 * 1)(v.valueReference)
            assert lib.fmi3SetBoolean(inst, ctypes.cast(vrs, ctypes.c_void_p), 1, ctypes.cast(b, ctypes.c_void_p), k) == OK, messages[-1:]
        if v.type != "Float64":
            continue
        k = count(name, ne, nn)
        x = {"edge_length": 0.1, "aperture_start": 1e-5, "aperture_end": 1e-5}.get(name, 0.0)
        a = (ctypes.c_double * k)(*([x] * k))
        vrs = (ctypes.c_uint32 * 1)(v.valueReference)
        assert lib.fmi3SetFloat64(inst, ctypes.cast(vrs, ctypes.c_void_p), 1, ctypes.cast(a, ctypes.c_void_p), k) == OK, messages[-1:]

def state_of(inst):
    """The lifecycle state as the FMU names it (fmi3ExitConfigurationMode is refused in every
    state but Configuration and names the state)."""
    n = len(messages)
    s = lib.fmi3ExitConfigurationMode(inst)
    if s == OK:
        lib.fmi3EnterConfigurationMode(inst)
        return "Configuration"
    m = re.search(r"in state (\w+)", " ".join(messages[n:]))
    return m.group(1) if m else "?"

STATES = ["Instantiated", "Configuration", "Initialization", "Step", "Terminated", "Failed"]

def make(state):
    inst = instantiate()
    assert inst, messages
    if state == "Configuration":
        assert lib.fmi3EnterConfigurationMode(inst) == OK, messages
    if state in ("Initialization", "Step", "Terminated", "Failed"):
        assert lib.fmi3EnterInitializationMode(inst, False, 0.0, 0.0, False, 0.0) == OK, messages
        valid_inputs(inst)
    if state in ("Step", "Terminated", "Failed"):
        assert lib.fmi3ExitInitializationMode(inst) == OK, messages
    if state == "Terminated":
        assert lib.fmi3Terminate(inst) == OK, messages
    if state == "Failed":
        assert fail_step(inst) == ERROR, messages[-3:]
    got = state_of(inst)
    assert got == state, (state, got, messages[-3:])
    return inst

def failed_reachable():
    """Whether fail_step reaches the Failed state (the lumped fluid accepts every finite input:
    no doStep of it fails)."""
    inst = make("Step")
    r = fail_step(inst)
    lib.fmi3FreeInstance(inst)
    return r == ERROR

if not failed_reachable():
    STATES.remove("Failed")
    print("FAILED_STATE unreachable (no input makes this model's doStep fail)")

# --- Default ("valid") arguments of each function. ---
TYPE_OF = {"Float64": "Float64", "UInt64": "UInt64", "Boolean": "Boolean", "String": "String"}

def var_for(fname):
    """The variable a get/set call addresses by default: an output for getters, an input (or a
    structural parameter) for setters, of the function's type."""
    m = re.match(r"fmi3(Get|Set)(Float64|UInt64|Boolean|String)$", fname)
    if not m:
        return None
    kind, t = m.groups()
    want = {"Float64": "Float64", "UInt64": "UInt64", "Boolean": "Boolean", "String": "String"}[t]
    pool = (OUTPUTS if kind == "Get" else INPUTS) + [v.name for v in md.modelVariables]
    for n in pool:
        if VARS[n].type == want and (kind == "Get" or VARS[n].causality in ("input", "structuralParameter", "parameter")):
            return n
    return None

keep = []  # buffers alive until the next case

def buffer(nbytes):
    b = ctypes.create_string_buffer(max(nbytes, 64))
    keep.append(b)
    return ctypes.cast(b, ctypes.c_void_p)

def default_args(fname, inst, ne, nn):
    """Arguments a correct caller would pass (sizes from the structural parameters)."""
    ret, ps = FUNCS[fname]
    var = var_for(fname)
    n = count(var, ne, nn) if var else 1
    args = []
    for pname, ptype, ptr in ps:
        if ptype == "fmi3Instance":
            args.append(inst)
        elif pname == "valueReferences":
            a = (ctypes.c_uint32 * 1)(VR[var] if var else 0)
            keep.append(a)
            args.append(ctypes.cast(a, ctypes.c_void_p))
        elif pname == "nValueReferences":
            args.append(1)
        elif pname == "nValues":
            args.append(n)
        elif fname == "fmi3SetString" and pname == "values":
            s = (ctypes.c_char_p * 1)(SCENE)
            keep.append(s)
            args.append(ctypes.cast(s, ctypes.c_void_p))
        elif ptype == "fmi3FMUState" and ptr:  # fmi3FMUState* (out): a NULL state to fill
            p = ctypes.c_void_p(None)
            keep.append(p)
            args.append(ctypes.cast(ctypes.pointer(p), ctypes.c_void_p))
        elif ptype == "fmi3FMUState":  # a state of this instance
            p = ctypes.c_void_p(None)
            lib.fmi3GetFMUState(inst, ctypes.byref(p))
            keep.append(p)
            args.append(p.value)
        elif ptr or ptype not in SCALAR:
            args.append(buffer(8 * (max(ne, nn) + 64)))
        elif pname == "communicationStepSize":
            args.append(step_h(inst))
        elif ptype == "fmi3Boolean" or ptype == "fmi3Clock":
            args.append(False)
        else:
            args.append(0)
    return args

cases = 0

def call(case, fname, args, expected):
    global cases
    cases += 1
    print(f"BEGIN {case}", flush=True)
    f = getattr(lib, fname)
    r = f(*args)
    keep.clear()
    if f.restype is ctypes.c_int:
        status = r
    elif f.restype is None:
        status = "void"
    else:
        status = "ptr" if r else "null"
    print(f"CASE {case} {status} {expected}", flush=True)
    return r

SUPPORTED = {
    "fmi3GetVersion", "fmi3SetDebugLogging", "fmi3InstantiateCoSimulation", "fmi3FreeInstance",
    "fmi3EnterInitializationMode", "fmi3ExitInitializationMode", "fmi3Terminate", "fmi3Reset",
    "fmi3GetFloat64", "fmi3GetUInt64", "fmi3GetBoolean", "fmi3GetString", "fmi3SetFloat64",
    "fmi3SetUInt64", "fmi3SetBoolean", "fmi3SetString", "fmi3GetFMUState", "fmi3SetFMUState",
    "fmi3FreeFMUState", "fmi3SerializedFMUStateSize", "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState", "fmi3EnterConfigurationMode", "fmi3ExitConfigurationMode",
    "fmi3DoStep",
}
# Calls that change the lifecycle state or the model (the instance is made again after them).
MUTATING = {"fmi3EnterInitializationMode", "fmi3ExitInitializationMode", "fmi3Terminate",
            "fmi3Reset", "fmi3EnterConfigurationMode", "fmi3ExitConfigurationMode", "fmi3DoStep",
            "fmi3SetFMUState", "fmi3SetUInt64", "fmi3SetString", "fmi3SetFloat64", "fmi3SetBoolean"}

def allowed(fname, state):
    """FMI 3.0 co-simulation state machine for this FMU (no event mode, no reconfiguration in
    Step mode): True = must succeed with correct arguments, False = must be refused, None =
    either (the standard leaves it to the FMU)."""
    if fname not in SUPPORTED:
        return False
    var = var_for(fname)
    early = state in ("Instantiated", "Configuration")
    table = {
        "fmi3EnterInitializationMode": state == "Instantiated",
        "fmi3ExitInitializationMode": state == "Initialization",
        "fmi3EnterConfigurationMode": state == "Instantiated",
        "fmi3ExitConfigurationMode": state == "Configuration",
        "fmi3DoStep": state == "Step",
        "fmi3Terminate": None if state in ("Initialization", "Failed") else state == "Step",
        "fmi3SetString": state in ("Instantiated", "Configuration", "Initialization"),
    }
    if fname in table:
        return table[fname]
    if fname.startswith("fmi3Set") and var:
        c = VARS[var].causality
        if c == "structuralParameter":
            return early
        if c == "input":
            # Start values may be set before initialisation (FMI 3.0 §3.2.4).
            return state in ("Instantiated", "Initialization", "Step")
        return False
    if fname.startswith("fmi3Get") and var:
        if VARS[var].causality == "output":
            return not early
        return True
    if fname in ("fmi3GetVersion", "fmi3SetDebugLogging", "fmi3Reset", "fmi3GetFMUState",
                 "fmi3SetFMUState", "fmi3FreeFMUState", "fmi3SerializedFMUStateSize"):
        return True
    return None

def expect(a):
    return {True: "ok", False: "error", None: "any"}[a]

# 1. Every function in every state with correct arguments.
for state in STATES:
    inst = make(state)
    ne, nn = sizes(inst)
    for fname in sorted(FUNCS):
        if fname not in EXPORTED or fname.startswith("fmi3Instantiate") or fname == "fmi3FreeInstance":
            continue
        if fname == "fmi3GetVersion":
            call("GetVersion", fname, [], "ptr")
            continue
        call(f"state {state}: {fname}", fname, default_args(fname, inst, ne, nn), expect(allowed(fname, state)))
        if fname in MUTATING:
            lib.fmi3FreeInstance(inst)
            inst = make(state)
    lib.fmi3FreeInstance(inst)

# 2. NULL for every pointer argument (counts > 0), in Step mode and in the Failed state.
NULL_OK = {
    # Optional outputs of doStep: the FMU skips writing them.
    ("fmi3DoStep", "eventHandlingNeeded"), ("fmi3DoStep", "terminateSimulation"),
    ("fmi3DoStep", "earlyReturn"), ("fmi3DoStep", "lastSuccessfulTime"),
    # nCategories = 0: the list is not read.
    ("fmi3SetDebugLogging", "categories"),
    # FMI 3.0: freeing a NULL state does nothing.
    ("fmi3FreeFMUState", "FMUState"),
}
for state in [s for s in ("Step", "Failed", "Instantiated") if s in STATES]:
    inst = make(state)
    ne, nn = sizes(inst)
    for fname in sorted(FUNCS):
        if fname not in EXPORTED:
            continue
        ret, ps = FUNCS[fname]
        for i, (pname, ptype, ptr) in enumerate(ps):
            is_ptr = ptr or ptype not in SCALAR
            if not is_ptr or ptype in ("fmi3InstanceEnvironment",) or pname in ("intermediateUpdate", "requiredIntermediateVariables", "clockUpdate", "lockPreemption", "unlockPreemption"):
                continue
            if fname.startswith("fmi3Instantiate") and pname in ("instanceName", "resourcePath", "logMessage"):
                # NULL name, resources and logger are allowed (tested elsewhere for resources).
                continue
            if fname.startswith("fmi3Instantiate"):
                args = [b"robust", md.guid.encode(), RESOURCES, False, True, False, False, None, 0, None, log_cb, None][: len(ps)]
                if fname != "fmi3InstantiateCoSimulation":
                    args = [b"robust", md.guid.encode(), RESOURCES, False, True, None, log_cb] + [None] * (len(ps) - 7)
                args[i] = None
                r = call(f"NULL {fname}.{pname}", fname, args, "null")
                if r:
                    lib.fmi3FreeInstance(r)
                continue
            args = default_args(fname, inst, ne, nn)
            args[i] = None
            if fname == "fmi3FreeInstance":
                exp = "void"
            elif (fname, pname) in NULL_OK:
                exp = "any"
            else:
                exp = "error"
            call(f"{state}: NULL {fname}.{pname}", fname, args, exp)
            if fname in MUTATING or fname == "fmi3FreeInstance" and pname != "instance":
                lib.fmi3FreeInstance(inst)
                inst = make(state)
    lib.fmi3FreeInstance(inst)

# 3. Out-of-range values.
def arr(ctype, values):
    a = (ctype * len(values))(*values)
    keep.append(a)
    return ctypes.cast(a, ctypes.c_void_p)

inst = make("Step")
ne, nn = sizes(inst)
h = step_h(inst)
for t, hh, label in [(0.0, float("nan"), "h NaN"), (0.0, float("inf"), "h +inf"), (0.0, -float("inf"), "h -inf"),
                     (0.0, -h, "h negative"), (0.0, 0.0, "h zero"), (float("nan"), h, "t NaN"),
                     (float("inf"), h, "t inf"), (1.0, h, "t not the FMU's time"), (-1.0, h, "t negative"),
                     (0.0, 5e-324, "h denormal")]:
    # A denormal step is positive: refused by the solid (not whole solid steps), fine for the fluid.
    exp = "any" if label == "h denormal" else "error"
    call(f"doStep {label}", "fmi3DoStep", [inst, t, hh, False, None, None, None, None], exp)
    lib.fmi3FreeInstance(inst)
    inst = make("Step")
out = VARS[OUTPUTS[0]]
n_out = count(OUTPUTS[0], ne, nn)
big = buffer(8 * (n_out + 64))
for nv, label in [(0, "zero"), (n_out - 1, "short"), (n_out + 1, "long"), (2**62, "huge"), (2**64 - 1, "max")]:
    call(f"get nValues {label}", "fmi3GetFloat64", [inst, arr(ctypes.c_uint32, [out.valueReference]), 1, big, nv], "error")
inp = INPUTS[0]
n_in = count(inp, ne, nn)
for nv, label in [(0, "zero"), (n_in - 1, "short"), (2**62, "huge")]:
    call(f"set nValues {label}", "fmi3SetFloat64", [inst, arr(ctypes.c_uint32, [VR[inp]]), 1, buffer(8 * (n_in + 64)), nv], "error")
for vr in (9999, 2**31, 2**32 - 1):
    for fname in ("fmi3GetFloat64", "fmi3SetFloat64", "fmi3GetUInt64", "fmi3SetUInt64", "fmi3GetBoolean", "fmi3SetBoolean", "fmi3GetString", "fmi3SetString"):
        call(f"{fname} unknown vr {vr}", fname, [inst, arr(ctypes.c_uint32, [vr]), 1, buffer(64), 1], "error")
call("GetFloat64 of a UInt64 variable", "fmi3GetFloat64", [inst, arr(ctypes.c_uint32, [VR["n_edges"]]), 1, buffer(64), 1], "error")
call("GetUInt64 of a Float64 variable", "fmi3GetUInt64", [inst, arr(ctypes.c_uint32, [VR["time"]]), 1, buffer(64), 1], "error")
for x, label in [(float("nan"), "NaN"), (float("inf"), "inf"), (-float("inf"), "-inf")]:
    vals = [0.0] * n_in
    vals[n_in // 2] = x
    call(f"set input {label}", "fmi3SetFloat64", [inst, arr(ctypes.c_uint32, [VR[inp]]), 1, arr(ctypes.c_double, vals), n_in], "error")
call("set an output", "fmi3SetFloat64", [inst, arr(ctypes.c_uint32, [out.valueReference]), 1, buffer(8 * (n_out + 64)), n_out], "error")
call("set time", "fmi3SetFloat64", [inst, arr(ctypes.c_uint32, [VR["time"]]), 1, arr(ctypes.c_double, [1.0]), 1], "error")
lib.fmi3FreeInstance(inst)

for x, label in [(float("nan"), "NaN"), (float("inf"), "inf")]:
    inst = make("Instantiated")
    call(f"enterInitializationMode startTime {label}", "fmi3EnterInitializationMode", [inst, False, 0.0, x, False, 0.0], "error")
    lib.fmi3FreeInstance(inst)
for param in ("n_edges", "n_nodes"):
    for bad, label in [(0, "zero"), (1, "one"), (2**36, "2^36"), (2**40, "2^40"), (2**62, "2^62"), (2**64 - 1, "max")]:
        inst = make("Instantiated")
        r = call(f"set {param} {label}", "fmi3SetUInt64", [inst, arr(ctypes.c_uint32, [VR[param]]), 1, arr(ctypes.c_uint64, [bad]), 1], "any")
        # A refused size changes nothing (the packaged sizes stay and initialise); an accepted
        # wrong one must be refused against the scene.
        after = "ok" if r in (ERROR, DISCARD) else "error"
        call(f"enterInitializationMode after {param} {label}", "fmi3EnterInitializationMode", [inst, False, 0.0, 0.0, False, 0.0], after)
        call(f"get an input after {param} {label}", "fmi3GetFloat64", [inst, arr(ctypes.c_uint32, [VR[inp]]), 1, buffer(64), 1], "any")
        lib.fmi3FreeInstance(inst)
inst = make("Instantiated")
call("setString NULL element", "fmi3SetString", [inst, arr(ctypes.c_uint32, [VR["scene"]]), 1, arr(ctypes.c_char_p, [None]), 1], "error")
call("setString missing scene", "fmi3SetString", [inst, arr(ctypes.c_uint32, [VR["scene"]]), 1, arr(ctypes.c_char_p, [b"no/such.toml"]), 1], "any")
call("enterInitializationMode with a missing scene", "fmi3EnterInitializationMode", [inst, False, 0.0, 0.0, False, 0.0], "error")
lib.fmi3FreeInstance(inst)

# FMU states: wrong sizes, garbage, truncations and bit flips of a good one, another FMU's.
inst = make("Step")
st = ctypes.c_void_p(None)
assert lib.fmi3GetFMUState(inst, ctypes.byref(st)) == OK
size = ctypes.c_size_t(0)
assert lib.fmi3SerializedFMUStateSize(inst, st, ctypes.byref(size)) == OK
good = ctypes.create_string_buffer(size.value)
assert lib.fmi3SerializeFMUState(inst, st, good, size.value) == OK
good = good.raw
for sz, label in [(0, "zero"), (size.value - 1, "short"), (size.value + 1, "long")]:
    call(f"serialize size {label}", "fmi3SerializeFMUState", [inst, st, buffer(size.value + 64), sz], "error")
def deserialize(label, data, n=None, expected="error"):
    b = ctypes.create_string_buffer(bytes(data), len(data))
    keep.append(b)
    out = ctypes.c_void_p(None)
    r = call(f"deserialize {label}", "fmi3DeserializeFMUState", [inst, ctypes.cast(b, ctypes.c_void_p), len(data) if n is None else n, ctypes.cast(ctypes.pointer(out), ctypes.c_void_p)], expected)
    if out.value:
        # A state that deserialised must also set (or be refused) without a crash.
        call(f"set deserialized {label}", "fmi3SetFMUState", [inst, out.value], "any")
        lib.fmi3FreeFMUState(inst, ctypes.byref(out))
    return r
deserialize("good", good, expected="ok")
deserialize("empty", b"", expected="error")
deserialize("garbage", b"garbage-bytes-here" * 3)
for k in (4, 8, 11, 12, 13, len(good) // 2, len(good) - 1):
    deserialize(f"truncated at {k}", good[:k])
bad_version = good[:8] + (99).to_bytes(4, "little") + good[12:]
deserialize("version 99", bad_version)
flips = 0
for pos in range(12, len(good), max(1, len(good) // 97)):
    data = bytearray(good)
    data[pos] ^= 0x20
    deserialize(f"bit flip at {pos}", data, expected="any")
    flips += 1
other = "fluid" if MID == "solid" else "solid"
deserialize("another FMU's token", good.replace(md.guid.encode(), b"{00000000-0000-0000-0000-000000000000}"))
deserialize("another FMU's identifier", good.replace(f'"model_identifier":"{MID}"'.encode(), f'"model_identifier":"{other}"'.encode()))
lib.fmi3FreeFMUState(inst, ctypes.byref(st))
call("set a freed (NULL) state", "fmi3SetFMUState", [inst, st.value], "error")
call("free a NULL state", "fmi3FreeFMUState", [inst, ctypes.cast(ctypes.pointer(ctypes.c_void_p(None)), ctypes.c_void_p)], "ok")
lib.fmi3FreeInstance(inst)

# Instantiation: wrong token, NULL token, event mode, no logger (errors must not crash).
r = call("instantiate wrong token", "fmi3InstantiateCoSimulation", [b"x", b"{nope}", RESOURCES, False, True, False, False, None, 0, None, log_cb, None], "null")
r = call("instantiate eventModeUsed", "fmi3InstantiateCoSimulation", [b"x", md.guid.encode(), RESOURCES, False, True, True, False, None, 0, None, log_cb, None], "null")
r = call("instantiate without logger", "fmi3InstantiateCoSimulation", [b"x", md.guid.encode(), RESOURCES, False, True, False, False, None, 0, None, None, None], "ptr")
if r:
    call("error without logger", "fmi3DoStep", [r, 0.0, 1.0, False, None, None, None, None], "error")
    lib.fmi3FreeInstance(r)
r = call("instantiate bad resource path", "fmi3InstantiateCoSimulation", [b"x", md.guid.encode(), b"/no/such/dir/", False, True, False, False, None, 0, None, log_cb, None], "ptr")
if r:
    call("enterInitializationMode with bad resource path", "fmi3EnterInitializationMode", [r, False, 0.0, 0.0, False, 0.0], "error")
    lib.fmi3FreeInstance(r)

# After an error: reset brings a failed instance back to a working one.
inst = make("Failed" if "Failed" in STATES else "Step")
call("reset after an error", "fmi3Reset", [inst], "ok")
call("enterInitializationMode after reset", "fmi3EnterInitializationMode", [inst, False, 0.0, 0.0, False, 0.0], "ok")
call("exitInitializationMode after reset", "fmi3ExitInitializationMode", [inst], "ok")
valid_inputs(inst)
call("doStep after reset", "fmi3DoStep", [inst, 0.0, step_h(inst), False, None, None, None, None], "ok")
call("terminate", "fmi3Terminate", [inst], "ok")
call("terminate twice", "fmi3Terminate", [inst], "error")
call("doStep after terminate", "fmi3DoStep", [inst, 0.0, 1e-6, False, None, None, None, None], "error")
lib.fmi3FreeInstance(inst)

print(f"FLIPS {flips}")
print(f"DONE {cases}")
