#!/usr/bin/python3
"""Writes a small, awkward Enzo 2.x output with h5py and plain text, in Enzo's own layout
(WriteParameterFile, WriteDataHierarchy, Grid::Group_WriteGrid): OUT/DD0007/data0007 (the
parameter file), data0007.hierarchy and the grids' fields in data0007.cpu0000 and .cpu0001.

The domain is (-1, 0, 0.5) .. (1, 1, 1.5), 32 x 16 x 16 top-grid cells (cell 1/16), RefineBy 2.
Two top grids split the domain at x = 0; level 1 has two grids under the first top grid and one
under the second; level 2 has one grid under a level-1 grid of the first top grid and two under
the level-1 grid of the second. Grid ids follow Enzo's writer (depth first, the next grid of a
level before the first child), and so do the Pointer lines.

Cell values are analytic at cell centres (world coordinates):
  Density = 1 + x + 2 y + 3 z        TotalEnergy = x y + z
so a test computes what each cell must hold without this script. Ghost zones (3 a side, as Enzo
has them) are -999: a reader that keeps them is caught.

Usage: write_enzo.py OUT [--real float32|float64] [--ghosts] [--plain-names] [--break WHAT]
--ghosts writes every field over GridDimension (WriteGhostZones = 1); without it only the active
cells. --plain-names writes BaryonFileName as the bare file name rather than Enzo's
"./DD0007/data0007.cpu0000". WHAT makes one thing wrong, for the reader's errors:
no-refine-by, missing-pointer-target, cycle, no-left-edge, rank-2, off-lattice, no-cpu-file,
no-dataset, wrong-shape, int-data, truncate, absurd-dimension, bad-label."""
import argparse
import os
import sys

import numpy as np

try:
    import h5py
except ImportError as e:
    print("write_enzo.py: cannot import h5py (%s); install python3-h5py" % e, file=sys.stderr)
    sys.exit(2)

LEFT = (-1.0, 0.0, 0.5)
RIGHT = (1.0, 1.0, 1.5)
TOP = (32, 16, 16)
REFINE = 2
GHOSTS = 3
FIELDS = ["Density", "TotalEnergy"]

# The grid tree: (level, lo, hi) in the level's index space (inclusive), children.
TREE = [
    ((0, (0, 0, 0), (15, 15, 15)), [
        ((1, (8, 8, 8), (23, 15, 19)), [
            ((2, (20, 18, 20), (35, 29, 31)), []),
        ]),
        ((1, (4, 20, 4), (11, 27, 11)), []),
    ]),
    ((0, (16, 0, 0), (31, 15, 15)), [
        ((1, (36, 4, 12), (51, 19, 27)), [
            ((2, (80, 10, 30), (95, 25, 45)), []),
            ((2, (72, 30, 24), (79, 37, 31)), []),
        ]),
    ]),
]


def cell_size(level):
    return [(RIGHT[d] - LEFT[d]) / (TOP[d] * REFINE ** level) for d in range(3)]


def values(field, level, lo, hi, ghosts):
    """The field over the grid (grown by `ghosts`), as [z][y][x] (C order, x fastest)."""
    dx = cell_size(level)
    n = [hi[d] - lo[d] + 1 for d in range(3)]
    a = np.full((n[2] + 2 * ghosts, n[1] + 2 * ghosts, n[0] + 2 * ghosts), -999.0)
    c = [LEFT[d] + (np.arange(lo[d], hi[d] + 1) + 0.5) * dx[d] for d in range(3)]
    z, y, x = np.meshgrid(c[2], c[1], c[0], indexing="ij")
    v = 1 + x + 2 * y + 3 * z if field == "Density" else x * y + z
    a[ghosts:ghosts + n[2], ghosts:ghosts + n[1], ghosts:ghosts + n[0]] = v
    return a


def edge(level, i, d):
    return repr(LEFT[d] + i * cell_size(level)[d])


def main():
    p = argparse.ArgumentParser()
    p.add_argument("out")
    p.add_argument("--real", default="float64", choices=["float32", "float64"])
    p.add_argument("--ghosts", action="store_true")
    p.add_argument("--plain-names", action="store_true")
    p.add_argument("--break", dest="broken", default="")
    a = p.parse_args()
    real = np.float32 if a.real == "float32" else np.float64
    brk = a.broken
    ddir = os.path.join(a.out, "DD0007")
    os.makedirs(ddir, exist_ok=True)
    base = os.path.join(ddir, "data0007")

    lines = []
    grids = []  # (id, level, lo, hi, cpu)

    def write(siblings, index, counter):
        """Enzo's WriteDataHierarchy: a grid, the rest of its level's chain, then its children."""
        (level, lo, hi), children = siblings[index]
        gid = counter[0]
        cpu = 0 if gid % 2 == 1 else 1
        grids.append((gid, level, lo, hi, cpu))
        n = [hi[d] - lo[d] + 1 for d in range(3)]
        dims = [n[d] + 2 * GHOSTS for d in range(3)]
        name = "data0007.cpu%04d" % cpu
        if not a.plain_names:
            name = "./DD0007/" + name
        lines.append("")
        lines.append("Grid = %d" % gid)
        lines.append("Task              = %d" % cpu)
        lines.append("GridRank          = %d" % (2 if brk == "rank-2" and gid == 3 else 3))
        if brk == "absurd-dimension" and gid == 4:
            dims = [dims[0], 3000000, 3000000]
        lines.append("GridDimension     = %d %d %d" % tuple(dims))
        lines.append("GridStartIndex    = %d %d %d" % (GHOSTS, GHOSTS, GHOSTS))
        lines.append("GridEndIndex      = %d %d %d" % tuple(GHOSTS + n[d] - 1 for d in range(3)))
        if not (brk == "no-left-edge" and gid == 5):
            lines.append("GridLeftEdge      = %s %s %s" % tuple(edge(level, lo[d], d)
                                                             for d in range(3)))
        right = [edge(level, hi[d] + 1, d) for d in range(3)]
        if brk == "off-lattice" and gid == 6:
            right[1] = repr(float(right[1]) + 0.3 * cell_size(level)[1])
        lines.append("GridRightEdge     = %s %s %s" % tuple(right))
        lines.append("Time              = 0.25")
        lines.append("SubgridsAreStatic = 0")
        lines.append("NumberOfBaryonFields = %d" % len(FIELDS))
        lines.append("FieldType = 0 1")
        lines.append("BaryonFileName = %s" % name)
        lines.append("CourantSafetyNumber    = 0.300000")
        lines.append("NumberOfParticles   = 0")
        lines.append("GravityBoundaryType = 0")
        nxt = gid + 1 if index + 1 < len(siblings) else 0
        if brk == "missing-pointer-target" and gid == 2:
            nxt = 42
        lines.append("Pointer: Grid[%d]->NextGridThisLevel = %d" % (gid, nxt))
        if index + 1 < len(siblings):
            counter[0] += 1
            write(siblings, index + 1, counter)
        child = counter[0] + 1 if children else 0
        if brk == "cycle" and gid == 7:
            child = 2
        lines.append("Pointer: Grid[%d]->NextGridNextLevel = %d" % (gid, child))
        if children:
            counter[0] += 1
            write(children, 0, counter)

    write(TREE, 0, [1])
    with open(base + ".hierarchy", "w") as f:
        f.write("\n".join(lines) + "\n")

    params = [
        "InitialCycleNumber  = 7",
        "InitialTime         = 0.25",
        "InitialCPUTime      = 0",
        "CurrentTimeIdentifier = 0",
        "",
        "# The top grid",
        "TopGridRank         = 3",
        "TopGridDimensions   = %d %d %d" % TOP,
        "DomainLeftEdge      = %r %r %r" % LEFT,
        "DomainRightEdge     = %r %r %r" % RIGHT,
        "LeftFaceBoundaryCondition  = 3 3 3",
        "RightFaceBoundaryCondition = 3 3 3",
        "MaximumRefinementLevel = 2",
        "VersionNumber       = 2.0",
        "HydroMethod         = 0",
        "DualEnergyFormalism = 0",
        "MultiSpecies        = 0",
        "NumberOfParticles   = 0 (do not modify)",
        "Gamma               = 1.6667",
        "ComovingCoordinates = 0",
        "DensityUnits        = 1",
        "LengthUnits         = 1",
        "TimeUnits           = 1",
        "WriteGhostZones     = %d" % (1 if a.ghosts else 0),
        "NumberOfGhostZones  = %d" % GHOSTS,
        "CompilerPrecision   = %s" % ("r4" if a.real == "float32" else "r8"),
    ]
    if brk != "no-refine-by":
        params.append("RefineBy            = %d" % REFINE)
    for i, name in enumerate(FIELDS):
        if brk == "bad-label" and i == 1:
            name = "Total/Energy"
        params.append("DataLabel[%d]        = %s" % (i, name))
        params.append("DataUnits[%d]        = none" % i)
    with open(base, "w") as f:
        f.write("\n".join(params) + "\n")

    files = {}
    for cpu in (0, 1):
        if brk == "no-cpu-file" and cpu == 1:
            continue
        files[cpu] = h5py.File(base + ".cpu%04d" % cpu, "w")
    for gid, level, lo, hi, cpu in grids:
        if cpu not in files:
            continue
        g = files[cpu].create_group("Grid%08d" % gid)
        for field in FIELDS:
            if brk == "no-dataset" and gid == 4 and field == "TotalEnergy":
                continue
            v = values(field, level, lo, hi, GHOSTS if a.ghosts else 0)
            if brk == "wrong-shape" and gid == 3:
                v = v[:, :, :-1]
            v = v.astype(np.int32 if brk == "int-data" and gid == 1 else real)
            g.create_dataset(field, data=v)
    for f in files.values():
        f.close()
    if brk == "truncate":
        name = base + ".cpu0001"
        with open(name, "r+b") as fh:
            fh.seek(0, 2)
            fh.truncate(fh.tell() // 2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
