#!/usr/bin/python3
"""Writes a small, awkward Athena++ output (.athdf) with h5py, following Athena++'s own layout
(athena_hdf5.cpp, as yt's athena_pp frontend reads it): only the leaves of the block tree, on
three levels, in an order mixing the levels; non-cubic 8x4x4 blocks; two data arrays (prim with
two variables, B with one), so variable k of VariableNames lives in the dataset NumVariables
assigns it to.

Root grid 16x8x8 cells over [-1, 1] x [0, 1] x [0.5, 1.5] (cells 1/8 on a side), 2x2x2 root
blocks. Root blocks (0,0,0) and (1,1,0) are refined; of the first one's children, the one at
(1,1,1) is refined again: 6 + 15 + 8 = 29 leaves.

Cell values are analytic at cell centres (world coordinates):
  rho = 1 + x + 2 y + 3 z        press = x y + z        Bcc1 = 2 - x z
so a test computes what each cell must hold without this script.

Usage: write_athena.py OUT.athdf [--real float32|float64] [--break WHAT]
WHAT makes one thing wrong, for the reader's errors: no-num-blocks, no-levels, prim-shape,
prim-ints, levels-float, truncate, absurd-blocks, absurd-size, location-range, overlap, gap,
log-spacing, spherical, two-d, bad-faces, bad-name."""
import argparse
import os
import sys

import numpy as np

try:
    import h5py
except ImportError as e:
    print("write_athena.py: cannot import h5py (%s); install python3-h5py" % e, file=sys.stderr)
    sys.exit(2)

ROOT = (16, 8, 8)       # cells, x1 x2 x3
BLOCK = (8, 4, 4)       # cells per block
LO = (-1.0, 0.0, 0.5)
HI = (1.0, 1.0, 1.5)
VARIABLES = [("prim", ["rho", "press"]), ("B", ["Bcc1"])]


def children(level, loc):
    return [(level + 1, (2 * loc[0] + (k & 1), 2 * loc[1] + ((k >> 1) & 1),
                         2 * loc[2] + ((k >> 2) & 1))) for k in range(8)]


def leaves():
    """(level, logical location) of every leaf, children in place of their parent (as Athena++
    walks its tree), so levels interleave in the file."""
    refined = {(0, (0, 0, 0)), (0, (1, 1, 0)), (1, (1, 1, 1))}

    def walk(node):
        if node in refined:
            out = []
            for c in children(*node):
                out += walk(c)
            return out
        return [node]

    out = []
    for k in range(8):
        out += walk((0, (k & 1, (k >> 1) & 1, (k >> 2) & 1)))
    return out


def value(name, x, y, z):
    if name == "rho":
        return 1 + x + 2 * y + 3 * z
    if name == "press":
        return x * y + z
    return 2 - x * z


def faces(level, loc, d):
    cells = ROOT[d] * 2 ** level
    dx = (HI[d] - LO[d]) / cells
    first = loc[d] * BLOCK[d]
    return LO[d] + dx * np.arange(first, first + BLOCK[d] + 1)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("out")
    p.add_argument("--real", default="float64", choices=["float32", "float64"])
    p.add_argument("--break", dest="broken", default="")
    a = p.parse_args()
    real = np.float32 if a.real == "float32" else np.float64
    b = a.broken
    blocks = leaves()
    if b == "gap":
        del blocks[3]
    if b == "overlap":
        blocks[0] = (1, (1, 0, 0))  # where blocks[1] is
    nb = len(blocks)
    root, block = list(ROOT), list(BLOCK)
    if b == "two-d":
        root[2], block[2] = 1, 1
    if b == "absurd-size":
        block[0] = 1 << 26
    with h5py.File(a.out, "w") as f:
        f.attrs["Header"] = np.string_("Athena++ version 21.0 (written by write_athena.py)")
        f.attrs["Time"] = real(0.75)
        f.attrs["NumCycles"] = np.int32(42)
        f.attrs["Coordinates"] = np.string_("spherical_polar" if b == "spherical" else "cartesian")
        for d in range(3):
            ratio = 1.05 if b == "log-spacing" and d == 1 else 1.0
            f.attrs["RootGridX%d" % (d + 1)] = np.array([LO[d], HI[d], ratio], dtype=real)
        f.attrs["RootGridSize"] = np.array(root, dtype=np.int32)
        if b != "no-num-blocks":
            f.attrs["NumMeshBlocks"] = np.int32(nb) if b != "absurd-blocks" else np.int64(1 << 40)
        f.attrs["MeshBlockSize"] = np.array(block, dtype=np.int32)
        f.attrs["MaxLevel"] = np.int32(2)
        f.attrs["NumVariables"] = np.array([len(v) for _, v in VARIABLES], dtype=np.int32)
        f.attrs["DatasetNames"] = np.array([n for n, _ in VARIABLES], dtype="S")
        names = [n for _, vs in VARIABLES for n in vs]
        if b == "bad-name":
            names[1] = "pr\x01ess"
        f.attrs["VariableNames"] = np.array(names, dtype="S")
        levels = np.array([lv for lv, _ in blocks], dtype=np.int32)
        locations = np.array([loc for _, loc in blocks], dtype=np.int64)
        if b == "location-range":
            locations[5, 1] = 99
        if b != "no-levels":
            f.create_dataset("Levels", data=levels.astype(np.float32) if b == "levels-float"
                             else levels)
        f.create_dataset("LogicalLocations", data=locations)
        coords = [np.array([faces(lv, loc, d) for lv, loc in blocks], dtype=real)
                  for d in range(3)]
        if b == "bad-faces":
            coords[1][7] += 0.01
        for d in range(3):
            f.create_dataset("x%df" % (d + 1), data=coords[d])
            f.create_dataset("x%dv" % (d + 1), data=0.5 * (coords[d][:, 1:] + coords[d][:, :-1]))
        for dname, vs in VARIABLES:
            data = np.zeros((len(vs), nb, BLOCK[2], BLOCK[1], BLOCK[0]), dtype=real)
            for i, (lv, loc) in enumerate(blocks):
                c = [0.5 * (faces(lv, loc, d)[1:] + faces(lv, loc, d)[:-1]) for d in range(3)]
                z, y, x = np.meshgrid(c[2], c[1], c[0], indexing="ij")
                for j, n in enumerate(vs):
                    data[j, i] = value(n, x, y, z)
            if b == "prim-shape" and dname == "prim":
                data = data[:, :-1]
            if b == "prim-ints" and dname == "prim":
                data = data.astype(np.int32)
            f.create_dataset(dname, data=data)
    if b == "truncate":
        os.truncate(a.out, os.path.getsize(a.out) // 2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
