#!/usr/bin/python3
"""Writes a small, awkward FLASH (PARAMESH) plotfile with h5py, in FLASH's own layout (FLASH's
io_writeData for HDF5, file format version 9, as yt's flash frontend reads it): two root blocks,
both refined, one of their children refined again: 26 blocks of 4×4×2 cells on three refine
levels, parents stored with their data (node type 2 or 3, leaves 1), blocks in PARAMESH's
depth-first order, gid with 1-based neighbours, parent and children (-1 for none).

The domain is x in [-1, 1], y in [0, 1], z in [0, 0.5] (root blocks 1 × 1 × 0.5), so the cells
of refine level 1 are 0.25 wide. Cell values are analytic at cell centres (world coordinates):
  dens = 1 + x + 2 y + 3 z        pres = x y + z        velx = 2 - x z
so a test computes what each cell must hold without this script.

Usage: write_flash.py OUT [--real float32|float64] [--break WHAT]
WHAT makes one thing wrong, for the reader's errors: no-refine-level, no-unknown-names,
no-gid, gid-shape, bbox-shape, child-out-of-range, bad-level, var-ints, var-shape, nxb-huge,
truncate, leaf-only, two-d, cylindrical, no-nxb."""
import argparse
import os
import sys

import numpy as np

try:
    import h5py
except ImportError as e:
    print("write_flash.py: cannot import h5py (%s); install python3-h5py" % e, file=sys.stderr)
    sys.exit(2)

NXB, NYB, NZB = 4, 4, 2
LO = np.array([-1.0, 0.0, 0.0])
ROOT = np.array([1.0, 1.0, 0.5])  # root block size
VARS = ["dens", "pres", "velx"]


def value(name, x, y, z):
    if name == "dens":
        return 1 + x + 2 * y + 3 * z
    if name == "pres":
        return x * y + z
    return 2 - x * z


def blocks():
    """Blocks in depth-first order: (level from 1, lower corner, children list filled later)."""
    out = []

    def add(level, lo, parent, refine):
        i = len(out)
        out.append({"level": level, "lo": lo, "parent": parent, "children": []})
        if refine(level, lo):
            size = ROOT / 2 ** (level - 1)
            for k in range(8):  # PARAMESH's child order: x fastest, then y, then z
                off = np.array([k & 1, (k >> 1) & 1, (k >> 2) & 1]) * size / 2
                out[i]["children"].append(add(level + 1, lo + off, i, refine))
        return i

    # Refine both roots; of root 0's children refine the one at x, y, z offset (1, 0, 1).
    def refine(level, lo):
        if level == 1:
            return True
        return level == 2 and np.allclose(lo, LO + np.array([0.5, 0.0, 0.25]))

    for r in range(2):
        add(1, LO + np.array([r * ROOT[0], 0, 0]), -1, refine)
    return out


def name_table(pairs, kind):
    dt = np.dtype([("name", "S80"), ("value", kind)])
    return np.array([(n.ljust(80).encode(), v) for n, v in pairs], dtype=dt)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("out")
    p.add_argument("--real", default="float64", choices=["float32", "float64"])
    p.add_argument("--break", dest="broken", default="")
    a = p.parse_args()
    real = np.float32 if a.real == "float32" else np.float64
    bs = blocks()
    if a.broken == "leaf-only":
        bs = [b for b in bs if not b["children"]]
        for b in bs:
            b["parent"], b["children"] = -1, []
    nb = len(bs)
    level = np.array([b["level"] for b in bs], dtype=np.int32)
    size = np.array([ROOT / 2 ** (b["level"] - 1) for b in bs])
    lo = np.array([b["lo"] for b in bs])
    bbox = np.stack([lo, lo + size], axis=2)  # [nb][3][2]
    gid = np.full((nb, 15), -1, dtype=np.int32)
    for i, b in enumerate(bs):
        gid[i, 6] = b["parent"] + 1 if b["parent"] >= 0 else -1
        for k, c in enumerate(b["children"]):
            gid[i, 7 + k] = c + 1
    # Neighbours (faces -x, +x, -y, +y, -z, +z) among blocks of the same level; -21 on the
    # domain boundary as PARAMESH marks it.
    for i in range(nb):
        for f in range(6):
            d, s = f // 2, 1 if f % 2 else -1
            gid[i, f] = -21
            want = lo[i].copy()
            want[d] += s * size[i][d]
            for j in range(nb):
                if level[j] == level[i] and np.allclose(lo[j], want):
                    gid[i, f] = j + 1
    node = np.array([1 if not b["children"] else
                     (2 if all(not bs[c]["children"] for c in b["children"]) else 3)
                     for b in bs], dtype=np.int32)
    if a.broken == "bad-level":
        level[3] = 3  # a level-2 block said to be on level 3 (its size disagrees)
    if a.broken == "child-out-of-range":
        gid[0, 9] = nb + 5
    if a.broken == "bbox-shape":
        bbox = bbox[:, :, :1]
    if a.broken == "gid-shape":
        gid = gid[:, :9]

    nxb = 1 << 30 if a.broken == "nxb-huge" else NXB
    nzb = 1 if a.broken == "two-d" else NZB
    iscal = [("nxb", nxb), ("nyb", NYB), ("nzb", nzb), ("globalnumblocks", nb),
             ("nstep", 12), ("dimensionality", 2 if a.broken == "two-d" else 3)]
    if a.broken == "no-nxb":
        iscal = iscal[1:]
    rscal = [("time", 0.75), ("dt", 0.01)]
    iparm = [("lrefine_min", 1), ("lrefine_max", 3), ("nblockx", 2), ("nblocky", 1),
             ("nblockz", 1)]
    rparm = [("xmin", -1.0), ("xmax", 1.0), ("ymin", 0.0), ("ymax", 1.0), ("zmin", 0.0),
             ("zmax", 0.5), ("gamma", 1.4)]
    sparm = [("geometry", "cylindrical" if a.broken == "cylindrical" else "cartesian"),
             ("xl_boundary_type", "periodic")]

    with h5py.File(a.out, "w") as f:
        f.create_dataset("file format version", data=np.array([9], dtype=np.int32))
        f.create_dataset("integer scalars", data=name_table(iscal, "<i4"))
        f.create_dataset("real scalars", data=name_table(rscal, "<f8"))
        f.create_dataset("integer runtime parameters", data=name_table(iparm, "<i4"))
        f.create_dataset("real runtime parameters", data=name_table(rparm, "<f8"))
        sdt = np.dtype([("name", "S80"), ("value", "S80")])
        f.create_dataset("string runtime parameters",
                         data=np.array([(n.ljust(80).encode(), v.ljust(80).encode())
                                        for n, v in sparm], dtype=sdt))
        f.create_dataset("logical scalars", data=name_table([("restart", 0)], "<i4"))
        if a.broken != "no-unknown-names":
            f.create_dataset("unknown names",
                             data=np.array([[v.encode()] for v in VARS], dtype="S4"))
        if a.broken != "no-refine-level":
            f.create_dataset("refine level", data=level)
        f.create_dataset("node type", data=node)
        if a.broken != "no-gid":
            f.create_dataset("gid", data=gid)
        f.create_dataset("bounding box", data=bbox)
        f.create_dataset("block size", data=size)
        f.create_dataset("coordinates", data=lo + size / 2)
        f.create_dataset("which child", data=np.zeros(nb, dtype=np.int32))
        for v in VARS:
            data = np.empty((nb, nzb, NYB, NXB))
            for i in range(nb):
                dx = size[i] / np.array([NXB, NYB, nzb])
                x = lo[i][0] + (np.arange(NXB) + 0.5) * dx[0]
                y = lo[i][1] + (np.arange(NYB) + 0.5) * dx[1]
                z = lo[i][2] + (np.arange(nzb) + 0.5) * dx[2]
                zz, yy, xx = np.meshgrid(z, y, x, indexing="ij")
                data[i] = value(v, xx, yy, zz)
            data = data.astype(real)
            if a.broken == "var-ints" and v == "pres":
                data = data.astype(np.int32)
            if a.broken == "var-shape" and v == "velx":
                data = data[:, :, :, :2]
            f.create_dataset(v, data=data)
    if a.broken == "truncate":
        os.truncate(a.out, os.path.getsize(a.out) // 2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
