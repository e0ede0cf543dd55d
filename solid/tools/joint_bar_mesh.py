#!/usr/bin/env python3
"""Writes scenes/joint_bar.msh (Gmsh 4.1 ASCII) for the `tension` and `shear` verification cases.

A structured bar of NX x NY square cells of size H (x in [0, NX*H], y in [0, NY*H]), each cell split
by its diagonal from lower-left to upper-right. The joint row lies on y = Y_LINE (between cell rows
NY//2 - 1 and NY//2): the surface group "joints" holds exactly the triangles with an edge on that
line (the upper-left triangles of the row below, the lower-right triangles of the row above), so
joints sit on that line only. Curve groups: bottom, right, top, left.
Usage: python3 solid/tools/joint_bar_mesh.py [out.msh]
"""
import sys

NX, NY, H = 5, 10, 0.01
J = NY // 2


def main(out):
    nid = lambda i, j: j * (NX + 1) + i + 1
    nodes = [(i * H, j * H) for j in range(NY + 1) for i in range(NX + 1)]
    bulk, zone = [], []
    for j in range(NY):
        for i in range(NX):
            bl, br, tr, tl = nid(i, j), nid(i + 1, j), nid(i + 1, j + 1), nid(i, j + 1)
            lr, ul = (bl, br, tr), (bl, tr, tl)
            (zone if j == J else bulk).append(lr)
            (zone if j == J - 1 else bulk).append(ul)
    curves = {
        1: ("bottom", [(nid(i, 0), nid(i + 1, 0)) for i in range(NX)]),
        2: ("right", [(nid(NX, j), nid(NX, j + 1)) for j in range(NY)]),
        3: ("top", [(nid(i + 1, NY), nid(i, NY)) for i in range(NX)]),
        4: ("left", [(nid(0, j + 1), nid(0, j)) for j in range(NY)]),
    }
    w, h = NX * H, NY * H
    L = ["$MeshFormat", "4.1 0 8", "$EndMeshFormat", "$PhysicalNames", "6"]
    for t, (name, _) in curves.items():
        L.append(f'1 {t} "{name}"')
    L += ['2 5 "bulk"', '2 6 "joints"', "$EndPhysicalNames", "$Entities", "0 4 2 0"]
    for t in curves:
        L.append(f"{t} 0 0 0 {w} {h} 0 1 {t} 0")
    L += [f"1 0 0 0 {w} {h} 0 1 5 0", f"2 0 0 0 {w} {h} 0 1 6 0", "$EndEntities"]
    n = len(nodes)
    L += ["$Nodes", f"1 {n} 1 {n}", f"2 1 0 {n}"]
    L += [str(k + 1) for k in range(n)]
    L += [f"{x!r} {y!r} 0" for x, y in nodes]
    L.append("$EndNodes")
    blocks = [(1, t, 1, e) for t, (_, e) in curves.items()] + [(2, 1, 2, bulk), (2, 2, 2, zone)]
    total = sum(len(b[3]) for b in blocks)
    L += ["$Elements", f"{len(blocks)} {total} 1 {total}"]
    tag = 1
    for dim, ent, typ, elems in blocks:
        L.append(f"{dim} {ent} {typ} {len(elems)}")
        for e in elems:
            L.append(" ".join(map(str, (tag,) + tuple(e))))
            tag += 1
    L.append("$EndElements")
    open(out, "w").write("\n".join(L) + "\n")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "scenes/joint_bar.msh")
