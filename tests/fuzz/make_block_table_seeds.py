#!/usr/bin/env python3
"""Writes the constructed block_table seeds in the byte layout fuzz_targets.cc reads:
dims, block cells (one byte an axis below dims), block count, gid flag, precision, scale, then
per block: level, below-one flag, node type, and (lo, len) bytes per axis (box lo/16 .. (lo +
len % 17)/16); then, with the gid flag, gidWidth bytes a block, each link + 30.
Usage: tests/fuzz/make_block_table_seeds.py OUT_DIR"""
import os
import sys

GID = 30  # link + 30 is the byte


def table(dims, cells, blocks, gid=None, f32=1, unit=1):
    b = [dims - 1] + [c - 1 for c in cells[:dims]]
    b += [len(blocks), 1 if gid else 0, f32, unit]
    for level, node, box in blocks:
        b += [level, 0, node]
        for lo, hi in box:
            b += [lo, hi - lo]
    if gid:
        for row in gid:
            b += [x + GID for x in row]
    return bytes(b)


def octants(dims):
    return [tuple((c >> a) & 1 for a in range(3)) for c in range(1 << dims)]


def children(dims, level=2):
    out = []
    for off in octants(dims):
        box = [(8 * off[a], 8 * off[a] + 8) if a < dims else (0, 16) for a in range(3)]
        out.append((level, 1, box))
    return out


def main(out):
    os.makedirs(out, exist_ok=True)
    whole = [(0, 16)] * 3
    seeds = {
        # Accepted: one root block.
        "one-root-3d.bin": table(3, [8, 8, 8], [(1, 1, whole)]),
        # Accepted: a root and its eight children, links derived from the geometry.
        "root-and-children.bin": table(3, [8, 8, 8], [(1, 2, whole)] + children(3)),
        # Rejected: odd block size.
        "odd-block-size.bin": table(3, [7, 8, 8], [(1, 1, whole)]),
        # Rejected: two roots in the same place.
        "overlapping-roots.bin": table(3, [8, 8, 8], [(1, 1, whole), (1, 1, whole)]),
    }
    # Accepted: a 2D quadtree with a correct gid table (faces -x +x -y +y, parent, 4 children;
    # -21 on the domain boundary, -1 none).
    gid = [[-21, -21, -21, -21, -1, 2, 3, 4, 5]]
    for c in range(4):
        x, y = c & 1, c >> 1
        gid.append([2 + c - 1 if x else -21, 2 + c + 1 if not x else -21,
                    2 + c - 2 if y else -21, 2 + c + 2 if not y else -21, 1, -1, -1, -1, -1])
    seeds["quadtree-2d-gid.bin"] = table(2, [8, 8], [(1, 2, whole)] + children(2), gid)
    # Rejected: the same quadtree whose gid names the wrong parent for its second child.
    bad = [row[:] for row in gid]
    bad[2][4] = 3
    seeds["quadtree-2d-wrong-parent.bin"] = table(2, [8, 8], [(1, 2, whole)] + children(2), bad)
    for name, data in seeds.items():
        with open(os.path.join(out, name), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main(sys.argv[1])
