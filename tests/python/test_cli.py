"""The fdem CLI as a user drives it: mesh, network export, check, verify plumbing.

These read the outputs with independent Python code (xml, json, numpy) rather than trusting
the Rust side's own readers."""
import json
import math
import xml.etree.ElementTree as ET

import numpy as np

from conftest import ROOT


def test_network_json_is_consistent(fdem, tmp_path):
    out = tmp_path / "net.json"
    fdem("network", ROOT / "scenes/flow1d.toml", "--out", out)
    net = json.loads(out.read_text())
    assert net["format"] == "fdem.network.v1"
    assert net["n_nodes"] == len(net["nodes"]) and net["n_edges"] == len(net["edges"])
    xy = np.array([[n["x"], n["y"]] for n in net["nodes"]])
    # flow1d: one horizontal fracture at y = 0.1 from x = 0 to 1.
    assert np.all(xy[:, 1] == 0.1)
    assert xy[:, 0].min() == 0.0 and xy[:, 0].max() == 1.0
    total = 0.0
    for e in net["edges"]:
        a, b = e["nodes"]
        length = math.dist(xy[a], xy[b])
        assert abs(length - e["length"]) < 1e-12
        assert e["kind"] == "joint" and e["preset"] is True
        total += length
    assert abs(total - 1.0) < 1e-12, "the fracture edges cover it once"
    # Node ids follow mesh-vertex order.
    vertices = [n["vertex"] for n in net["nodes"]]
    assert vertices == sorted(vertices)


def test_mesh_writes_vtu_and_quality(fdem, tmp_path):
    fdem("mesh", ROOT / "scenes/validation2_model1.toml", "--out", tmp_path)
    q = json.loads((tmp_path / "quality.json").read_text())
    n = q["quality"]["n_triangles"]
    assert abs(n - 11502) / 11502 < 0.05
    assert q["quality"]["min_angle_deg"] > 20.0
    piece = ET.parse(tmp_path / "mesh.vtu").getroot().find("UnstructuredGrid/Piece")
    assert int(piece.get("NumberOfCells")) == n
    assert int(piece.get("NumberOfPoints")) == q["quality"]["n_vertices"]
    conn = [a for a in piece.iter("DataArray") if a.get("Name") == "connectivity"][0]
    assert len(conn.text.split()) == 3 * n
    assert (tmp_path / "mesh.png").stat().st_size > 10_000


def test_mesh_is_reproducible_across_processes(fdem, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    fdem("mesh", ROOT / "scenes/simulfrac_two_wells.toml", "--out", a)
    fdem("mesh", ROOT / "scenes/simulfrac_two_wells.toml", "--out", b)
    qa = json.loads((a / "quality.json").read_text())["quality"]
    qb = json.loads((b / "quality.json").read_text())["quality"]
    assert qa["hash"] == qb["hash"]
    assert (a / "mesh.vtu").read_bytes() == (b / "mesh.vtu").read_bytes()


def test_check_rejects_a_bad_scene_clearly(fdem):
    bad = ROOT / "tests/bad/negative_young.toml"
    proc = fdem("check", bad, check=False)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "negative_young.toml" in lines[0] and "solid.young" in lines[0] and "line 7" in lines[0]
    ok = fdem("check", ROOT / "scenes/flow1d.toml")
    assert ok.returncode == 0 and "ok" in ok.stdout


def test_every_shipped_scene_checks(fdem):
    for scene in sorted((ROOT / "scenes").glob("*.toml")):
        fdem("check", scene)


def test_verify_unknown_case_is_an_error(fdem):
    proc = fdem("verify", "no-such-case", check=False)
    assert proc.returncode != 0 and "unknown case" in proc.stderr


def test_vtu_opens_in_an_independent_reader(fdem, tmp_path):
    """meshio (the reader many VTK tools share) opens our VTU files."""
    import meshio

    fdem("mesh", ROOT / "scenes/flow1d.toml", "--out", tmp_path)
    m = meshio.read(tmp_path / "mesh.vtu")
    tri = m.cells_dict["triangle"]
    q = json.loads((tmp_path / "quality.json").read_text())["quality"]
    assert tri.shape == (q["n_triangles"], 3)
    area = m.cell_data_dict["area"]["triangle"].ravel()
    p = m.points
    cross = (p[tri[:, 1], 0] - p[tri[:, 0], 0]) * (p[tri[:, 2], 1] - p[tri[:, 0], 1]) - (
        p[tri[:, 2], 0] - p[tri[:, 0], 0]
    ) * (p[tri[:, 1], 1] - p[tri[:, 0], 1])
    np.testing.assert_allclose(area, 0.5 * cross, rtol=1e-12)
    assert abs(area.sum() - 0.2) < 1e-12, "the 1 m x 0.2 m sample is covered exactly"
    lines = meshio.read(tmp_path / "features.vtu")
    kind = lines.cell_data_dict["kind"]["line"].ravel()
    fracture = lines.cells_dict["line"][kind == 2]
    length = np.linalg.norm(lines.points[fracture[:, 0]] - lines.points[fracture[:, 1]], axis=1).sum()
    assert abs(length - 1.0) < 1e-12, "fracture line cells cover the 1 m fracture"
