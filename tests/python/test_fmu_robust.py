"""Robustness of the FMUs' C ABI (solid, fluid and lumped; docs/reliability.md):

- every fmi3* function of fmi3FunctionTypes.h (checked against the library's exports) called in
  every lifecycle state, with NULL for each pointer argument and with out-of-range values, in a
  subprocess (fmu_robust_driver.py): each call returns fmi3Error/fmi3Discard where the standard
  forbids it, fmi3OK where it must work, and the host process never dies;
- a small C importer (fmu_valgrind_driver.c) under valgrind: no memory errors, no leaks.

Counts are printed (pytest -s) for the report in docs/reliability.md.
"""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
HEADERS = ROOT / "fmu" / "core" / "c"


def check(status, expected):
    return {
        "error": status in ("2", "3"),
        "ok": status in ("0", "1"),
        "any": status in ("0", "1", "2", "3"),
        "null": status == "null",
        "ptr": status == "ptr",
        "void": status == "void",
    }[expected]


@pytest.mark.parametrize("name", ["solid", "fluid", "lumped"])
def test_every_fmi3_function_survives_misuse(small_fmus, tmp_path, name):
    proc = subprocess.run(
        [sys.executable, str(HERE / "fmu_robust_driver.py"), str(small_fmus / f"{name}.fmu"),
         str(HEADERS / "fmi3FunctionTypes.h")],
        capture_output=True, text=True, timeout=300, cwd=tmp_path)
    lines = proc.stdout.splitlines()
    begun = [line[6:] for line in lines if line.startswith("BEGIN ")]
    assert proc.returncode == 0, (
        f"the host process died (status {proc.returncode}) in: {begun[-1] if begun else '?'}\n"
        + proc.stderr[-3000:])
    info = dict(line.split(" ", 1) for line in lines if line.split(" ", 1)[0].isupper()
                and line.split(" ", 1)[0] in ("HEADER_FUNCTIONS", "EXPORTED_FUNCTIONS", "MISSING", "EXTRA", "DONE", "FLIPS"))
    assert info["MISSING"].strip() == "", f"functions of the header not exported: {info['MISSING']}"
    assert info["EXTRA"].strip() == "", f"exports not in the header: {info['EXTRA']}"
    n_functions = int(info["HEADER_FUNCTIONS"])
    assert n_functions == int(info["EXPORTED_FUNCTIONS"]) >= 70
    cases = [re.match(r"CASE (.*) (\S+) (\S+)$", line).groups() for line in lines if line.startswith("CASE ")]
    assert len(cases) == int(info["DONE"]) == len(begun)
    wrong = [c for c in cases if not check(c[1], c[2])]
    assert not wrong, "\n".join(f"{case}: status {s}, expected {e}" for case, s, e in wrong[:40])
    # None forgotten: every function of the header was called in some case.
    text = open(HEADERS / "fmi3FunctionTypes.h").read()
    functions = set(re.findall(r"\b(fmi3\w+)TYPE\s*\(", text))
    called = set(re.findall(r"\b(fmi3\w+)", " ".join(c[0] for c in cases))) | {"fmi3GetVersion"}
    assert functions <= called, sorted(functions - called)
    by = {}
    for _, s, e in cases:
        by[e] = by.get(e, 0) + 1
    if "FAILED_STATE unreachable" in proc.stdout:
        # Only a model with no failing doStep may skip the failed state.
        assert name == "lumped", proc.stdout[-2000:]
    print(f"\n{name}: {n_functions} functions, {len(cases)} calls "
          f"({', '.join(f'{k} {v}' for k, v in sorted(by.items()))}), {info['FLIPS']} state bit flips, no crash")


def fmu_arguments(small_fmus, tmp_path, name):
    """The C driver's arguments for one FMU: library, resources, token, an output, the step,
    and inputs a doStep accepts."""
    path = small_fmus / f"{name}.fmu"
    md = read_model_description(str(path))
    d = Path(extract(str(path), unzipdir=str(tmp_path / name)))
    vr = {v.name: v for v in md.modelVariables}

    def dim(v):
        return "e" if v.dimensions[0].valueReference == vr["n_edges"].valueReference else "n"

    out = next(v for v in md.modelVariables if v.causality == "output" and v.type == "Float64" and v.dimensions)
    step = f"dt:{vr['dt'].valueReference}" if "dt" in vr else "1e-6"
    values = {"pressure": 0.0, "aperture_start": 1e-5, "aperture_end": 1e-5, "edge_length": 0.1}
    # Array inputs (scalar ones such as the solid's dt_in keep their start values); every edge
    # open, so the lumped fluid has a wetted volume.
    arrays = [v for v in md.modelVariables if v.causality == "input" and v.dimensions]
    inputs = [f"{v.valueReference}:{dim(v)}:{values[v.name]}" for v in arrays if v.type == "Float64"]
    inputs += [f"B{v.valueReference}:{dim(v)}" for v in arrays if v.type == "Boolean"]
    lib = d / "binaries" / "x86_64-linux" / f"{md.coSimulation.modelIdentifier}.so"
    return [str(lib), f"{d}/resources/", md.guid, f"{out.valueReference}:{dim(out)}", step, *inputs]


@pytest.mark.skipif(shutil.which("valgrind") is None or shutil.which("gcc") is None,
                    reason="needs valgrind and gcc")
@pytest.mark.parametrize("name", ["solid", "fluid", "lumped"])
def test_valgrind_finds_no_memory_errors_or_leaks(small_fmus, tmp_path, name):
    exe = tmp_path / "fmu_valgrind_driver"
    subprocess.run(["gcc", "-O1", "-g", "-Wall", "-Wextra", "-Werror", f"-I{HEADERS}", "-o", str(exe),
                    str(HERE / "fmu_valgrind_driver.c"), "-ldl"], check=True)
    args = fmu_arguments(small_fmus, tmp_path, name)
    proc = subprocess.run(
        ["valgrind", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect,possible",
         "--error-exitcode=99", str(exe), *args],
        capture_output=True, text=True, timeout=600)
    summary = [line for line in proc.stderr.splitlines()
               if "ERROR SUMMARY" in line or "lost:" in line or "reachable:" in line or "no leaks are possible" in line]
    assert proc.returncode == 0, proc.stdout + proc.stderr[-4000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr, proc.stderr[-4000:]
    print(f"\n{name}: {proc.stdout.strip()}; " + "; ".join(s.split("== ")[-1].strip() for s in summary))
