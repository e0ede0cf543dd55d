"""Read an fdem coupling log (MCAP) with the `mcap` package and numpy, without fdem's code.

    python examples/python/read_log.py out/coupled_small/coupling.mcap

Every exchanged array is a protobuf message `fdem.v1.FieldArray` (docs/log.md):
    1 window (uint64)  2 iteration (uint32)  3 t0 (double)  4 t1 (double)
    5 size (uint64)    6 indices (packed uint32)  7 values (packed double)
Empty `indices` means dense (`values` has `size` entries); otherwise entry indices[i] holds
values[i] and every other entry is exactly 0. The decoder below needs no generated code.
"""

import struct
import sys

import numpy as np
from mcap.reader import make_reader


def _varint(buf, i):
    shift = result = 0
    while True:
        b = buf[i]
        i += 1
        result |= (b & 0x7F) << shift
        if b < 0x80:
            return result, i
        shift += 7


def decode_field_array(buf):
    """FieldArray bytes -> dict(window, iteration, t0, t1, values=dense numpy array)."""
    msg = {"window": 0, "iteration": 0, "t0": 0.0, "t1": 0.0, "size": 0}
    indices, values = np.zeros(0, np.uint32), np.zeros(0)
    names = {1: "window", 2: "iteration", 5: "size"}
    i = 0
    while i < len(buf):
        key, i = _varint(buf, i)
        field, wire = key >> 3, key & 7
        if wire == 0:
            v, i = _varint(buf, i)
            msg[names.get(field, field)] = v
        elif wire == 1:
            (v,) = struct.unpack_from("<d", buf, i)
            i += 8
            msg["t0" if field == 3 else "t1" if field == 4 else field] = v
        elif wire == 2:
            n, i = _varint(buf, i)
            chunk = bytes(buf[i : i + n])
            i += n
            if field == 7:
                values = np.frombuffer(chunk, "<f8")
            elif field == 6:
                out, j = [], 0
                while j < len(chunk):
                    v, j = _varint(chunk, j)
                    out.append(v)
                indices = np.array(out, np.uint32)
        else:
            raise ValueError(f"unexpected wire type {wire}")
    if len(indices):
        dense = np.zeros(msg["size"])
        dense[indices] = values
    else:
        dense = values if len(values) else np.zeros(msg["size"])
    msg["values"] = dense
    return msg


def read(path, topic):
    """All messages of one array topic, in log order."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        return [
            decode_field_array(m.data)
            for _, _, m in reader.iter_messages(topics=[topic])
        ]


if __name__ == "__main__":
    path = sys.argv[1]
    for m in read(path, "/fluid/pressure")[-3:]:
        p = m["values"]
        print(f"window {m['window']}: t = {m['t1']:.4e} s, max pressure {p.max():.4e} Pa")
    broken = read(path, "/solid/broken")[-1]["values"]
    print(f"broken edges at the end: {int(broken.sum())} of {broken.size}")
