#!/usr/bin/python3
"""Writes a small, awkward Chombo AMR HDF5 file with h5py, following Chombo's own layout
(WriteAMRHierarchyHDF5): three levels with ratios 2 then 4, several boxes per level, two
components, ghost cells around every box filled with -999 (a reader that keeps them is caught),
fixed-length component names as Chombo writes them.

Cell values are analytic at cell centres (world coordinates, origin 0, level 0 cell 1/16):
  density = 1 + x + 2 y + 3 z        energy = x y + z
so a test computes what each cell must hold without this script.

Usage: write_chombo.py OUT.hdf5 [--real float32|float64] [--ghost N] [--no-offsets]
                                [--break WHAT]
WHAT makes one thing wrong, for the reader's errors: no-num-levels, space-dim-2, short-offsets,
box-outside, data-short, truncate, data-ints, bad-ratio, bad-name."""
import argparse
import sys

import numpy as np

try:
    import h5py
except ImportError as e:
    print("write_chombo.py: cannot import h5py (%s); install python3-h5py" % e, file=sys.stderr)
    sys.exit(2)

BOX = np.dtype([("lo_i", "<i4"), ("lo_j", "<i4"), ("lo_k", "<i4"),
                ("hi_i", "<i4"), ("hi_j", "<i4"), ("hi_k", "<i4")])
INTVECT = np.dtype([("intvecti", "<i4"), ("intvectj", "<i4"), ("intvectk", "<i4")])

# Per level: the domain, dx, the ratio to the next level and the boxes (inclusive lo, hi).
LEVELS = [
    {"domain": ((0, 0, 0), (15, 15, 15)), "dx": 1.0 / 16, "ratio": 2,
     "boxes": [((0, 0, 0), (7, 15, 15)), ((8, 0, 0), (15, 15, 7)), ((8, 0, 8), (15, 15, 15))]},
    {"domain": ((0, 0, 0), (31, 31, 31)), "dx": 1.0 / 32, "ratio": 4,
     "boxes": [((8, 8, 8), (15, 15, 15)), ((16, 8, 8), (23, 15, 23))]},
    {"domain": ((0, 0, 0), (127, 127, 127)), "dx": 1.0 / 128, "ratio": 1,
     "boxes": [((40, 40, 40), (55, 55, 55)), ((64, 32, 36), (71, 47, 51))]},
]
COMPONENTS = ["density", "energy"]


def values(component, lo, hi, dx, ghost):
    """The component over the box grown by `ghost`, as [z][y][x] (x fastest when flattened)."""
    n = [hi[d] - lo[d] + 1 + 2 * ghost for d in range(3)]
    a = np.full((n[2], n[1], n[0]), -999.0)
    i = np.arange(lo[0], hi[0] + 1)
    j = np.arange(lo[1], hi[1] + 1)
    k = np.arange(lo[2], hi[2] + 1)
    z, y, x = np.meshgrid((k + 0.5) * dx, (j + 0.5) * dx, (i + 0.5) * dx, indexing="ij")
    v = 1 + x + 2 * y + 3 * z if component == "density" else x * y + z
    a[ghost:ghost + len(k), ghost:ghost + len(j), ghost:ghost + len(i)] = v
    return a


def box(lo, hi):
    return np.array([tuple(lo) + tuple(hi)], dtype=BOX)[0]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("out")
    p.add_argument("--real", default="float64", choices=["float32", "float64"])
    p.add_argument("--ghost", type=int, default=1)
    p.add_argument("--no-offsets", action="store_true")
    p.add_argument("--break", dest="broken", default="")
    a = p.parse_args()
    real = np.float32 if a.real == "float32" else np.float64
    with h5py.File(a.out, "w") as f:
        if a.broken != "no-num-levels":
            f.attrs["num_levels"] = np.int32(len(LEVELS))
        f.attrs["num_components"] = np.int32(len(COMPONENTS))
        for c, name in enumerate(COMPONENTS):
            if a.broken == "bad-name" and c == 1:
                name = "ener\x01gy"
            f.attrs["component_%d" % c] = np.string_(name)
        f.attrs["time"] = np.float64(0.25)
        f.attrs["iteration"] = np.int32(7)
        g = f.create_group("Chombo_global")
        g.attrs["SpaceDim"] = np.int32(2 if a.broken == "space-dim-2" else 3)
        for n, lev in enumerate(LEVELS):
            lg = f.create_group("level_%d" % n)
            lg.attrs["dx"] = np.float64(lev["dx"])
            lg.attrs["dt"] = np.float64(0.01)
            lg.attrs["time"] = np.float64(0.25)
            ratio = lev["ratio"]
            if a.broken == "bad-ratio" and n == 0:
                ratio = 3
            lg.attrs["ref_ratio"] = np.int32(ratio)
            lg.attrs["prob_domain"] = box(*lev["domain"])
            boxes = list(lev["boxes"])
            if a.broken == "box-outside" and n == 1:
                boxes[1] = ((16, 8, 8), (23, 15, 40))
            lg.create_dataset("boxes", data=np.array([tuple(lo) + tuple(hi) for lo, hi in boxes],
                                                     dtype=BOX))
            da = lg.create_group("data_attributes")
            da.attrs["outputGhost"] = np.array([(a.ghost,) * 3], dtype=INTVECT)[0]
            da.attrs["comps"] = np.int32(len(COMPONENTS))
            chunks, offsets = [], [0]
            for lo, hi in boxes:
                for c in COMPONENTS:
                    chunks.append(values(c, lo, hi, lev["dx"], a.ghost).ravel())
                offsets.append(offsets[-1] + sum(len(x) for x in chunks[-len(COMPONENTS):]))
            data = np.concatenate(chunks).astype(real)
            if a.broken == "data-short" and n == 2:
                data = data[:-10]
            if a.broken == "data-ints" and n == 0:
                data = data.astype(np.int32)
            lg.create_dataset("data:datatype=0", data=data)
            if not a.no_offsets:
                if a.broken == "short-offsets" and n == 1:
                    offsets = offsets[:-1]
                lg.create_dataset("data:offsets=0", data=np.array(offsets, dtype=np.int64))
    if a.broken == "truncate":
        with open(a.out, "r+b") as fh:
            fh.seek(0, 2)
            fh.truncate(fh.tell() // 2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
