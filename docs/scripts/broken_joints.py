"""Broken and dry broken joints at every output of a run, with the tip lengths.

usage: python3 broken_joints.py RUN_DIR [RUN_DIR ...]   (needs numpy)

From each output's joints_NNNNN.vtu: joints with the broken flag, and of those the dry ones
(zero pressure: broken with no fluid in them, the mark of dry fragmentation); the tip lengths
come from summary.json's outputs.
"""
import json
import sys

from path_profile import vtu_cell_fields


def main():
    for run in sys.argv[1:]:
        s = json.load(open(f"{run}/summary.json"))
        print(f"{run}: {s['steps']} steps, growth starts {s['fractures']['propagation_start']}")
        for k, o in enumerate(s["outputs"]):
            v = vtu_cell_fields(f"{run}/joints_{k:05d}.vtu", ["broken", "pressure"])
            broken = v["broken"] > 0
            dry = broken & (v["pressure"] == 0)
            lengths = " ".join(f"{x:.2f}" for x in o["tip_lengths"])
            print(f"  {o['t'] * 1e3:6.1f} ms  broken {broken.sum():5d}  dry {dry.sum():5d}  tips {lengths} m")


if __name__ == "__main__":
    main()
