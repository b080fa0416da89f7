#!/usr/bin/python3
"""Debian's pyopenvdb reads levels.vdb: readAllGridMetadata lists every grid, and every level's
float grid, read into numpy, holds the values the .q8 cache was quantized from (each vertex's
byte is the quantization of its float value).

Usage: pyopenvdb_reads_levels.py BIN_DIR  (writes and converts a 3D and a 2D file itself)
"""
import json
import os
import struct
import subprocess
import sys
import tempfile

import numpy as np
import pyopenvdb as vdb


def quantize(values, lo, hi, mapping, floor):
    if mapping == 1:
        values, lo, hi = np.log10(np.maximum(values, floor)), np.log10(lo), np.log10(hi)
    if not hi > lo:
        return np.zeros(values.shape, np.uint8)
    t = (values - lo) / (hi - lo)
    q = np.floor(255.0 * t + 0.5)
    q[~(t > 0)] = 0
    q[t >= 1] = 255
    return q.astype(np.uint8)


def check(ds):
    m = json.load(open(os.path.join(ds, "manifest.json")))
    path = os.path.join(ds, "levels.vdb")
    names = sorted(g.name for g in vdb.readAllGridMetadata(path))
    levels = range(1, m["levels"] + 1)
    want = sorted([f"{v['name']}.L{l}" for v in m["variables"] for l in levels] +
                  [f"blocks.L{l}" for l in levels])
    assert names == want, f"{path}: grids {names}, expected {want}"
    n = m["block_size"]
    checked = 0
    for var in m["variables"]:
        q8 = open(os.path.join(ds, var["name"] + ".q8"), "rb").read()
        count, = struct.unpack_from("<Q", q8, 136)
        lo, hi = struct.unpack_from("<dd", q8, 144)
        mapping, = struct.unpack_from("<I", q8, 160)
        floor, = struct.unpack_from("<d", q8, 168)
        bv = struct.unpack_from("<3q", q8, 192)
        grids = {l: vdb.read(path, f"{var['name']}.L{l}") for l in levels}
        for b in range(count):
            e = 256 + 40 * b
            level, = struct.unpack_from("<i", q8, e)
            coord = struct.unpack_from("<3q", q8, e + 8)
            offset, = struct.unpack_from("<Q", q8, e + 32)
            brick = np.frombuffer(q8, np.uint8, bv[0] * bv[1] * bv[2], offset)
            brick = brick.reshape(bv[2], bv[1], bv[0]).transpose(2, 1, 0)  # to [i][j][k]
            values = np.zeros(bv, np.float32)
            origin = tuple(int(coord[a] * n[a]) if bv[a] > 1 else 0 for a in range(3))
            grids[level + 1].copyToArray(values, ijk=origin)
            got = quantize(values.astype(np.float64), lo, hi, mapping, floor)
            bad = np.count_nonzero(np.abs(got.astype(int) - brick.astype(int)) > (1 if mapping else 0))
            assert bad == 0, f"{ds}: {var['name']} block {b + 1}: {bad} vertices disagree"
            checked += brick.size
    print(f"{ds}: {len(names)} grids listed, {checked} vertices read by pyopenvdb agree with the .q8")


def main():
    bin_dir = sys.argv[1]
    with tempfile.TemporaryDirectory() as work:
        for name, args in (("bow", ["bowshock"]),
                           ("sedov2d", ["sedov", "--dims", "2", "--levels", "4"])):
            f = os.path.join(work, name)
            subprocess.run([os.path.join(bin_dir, "amrcast-synth")] + args + ["-q", "-o", f], check=True)
            conv = [os.path.join(bin_dir, "amrcast-convert"), "-q", f, "-o", f + ".ds"]
            if name == "bow":
                conv += ["--vars", "dens,pres", "--quantize", "log"]
            subprocess.run(conv, check=True)
            check(f + ".ds")


if __name__ == "__main__":
    main()
