#!/usr/bin/env python3
"""Writes handmade_v3/: a tiny plotfile in forms amrvr's writer does not produce (CartGrid-V2.0
version line, refinement ratio as an IntVect, Cell_H version 3 without FAB headers, big-endian
float64, ghost cells on level 0, two FABs of one level in one file at a non-zero offset).
Level 0: domain (0..1)^3, one grid, ngrow 1, valid cells hold 0..7 (x fastest), ghosts -99.
Level 1: domain (0..3)^3, one grid (2..3)^3, ngrow (0,0,0), cells hold 0.5..7.5."""
import os
import struct
import sys

out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "handmade_v3")
os.makedirs(os.path.join(out, "Level_0"), exist_ok=True)
os.makedirs(os.path.join(out, "Level_1"), exist_ok=True)
rd = "((8, (64 11 52 0 1 12 0 1023)),(8, (1 2 3 4 5 6 7 8)))"

with open(os.path.join(out, "Header"), "w") as f:
    f.write("CartGrid-V2.0\n1\nrho\n3\n0.5\n1\n0 0 0\n1 1 1\n(2,2,2)\n"
            "((0,0,0) (1,1,1) (0,0,0)) ((0,0,0) (3,3,3) (0,0,0))\n3 6\n"
            "0.5 0.5 0.5\n0.25 0.25 0.25\n0\n0\n"
            "0 1 0.5\n3\n0 1\n0 1\n0 1\nLevel_0/Cell\n"
            "1 1 0.5\n6\n0.5 1\n0.5 1\n0.5 1\nLevel_1/Cell\n")

# Level 0: 4^3 FAB including one ghost layer, preceded by 16 bytes of padding.
vals = []
for k in range(-1, 3):
    for j in range(-1, 3):
        for i in range(-1, 3):
            inside = 0 <= i <= 1 and 0 <= j <= 1 and 0 <= k <= 1
            vals.append(float(i + 2 * j + 4 * k) if inside else -99.0)
with open(os.path.join(out, "Level_0", "Cell_D_00007"), "wb") as f:
    f.write(b"\0" * 16 + struct.pack(">64d", *vals))
with open(os.path.join(out, "Level_0", "Cell_H"), "w") as f:
    f.write("3\n0\n1\n1\n(1 0\n((0,0,0) (1,1,1) (0,0,0))\n)\n1\nFabOnDisk: Cell_D_00007 16\n\n"
            "1,1\n0.0000000000000000e+00,\n\n1,1\n7.0000000000000000e+00,\n\n" + rd + "\n")

vals = [i + 0.5 for i in range(8)]
with open(os.path.join(out, "Level_1", "Cell_D_00000"), "wb") as f:
    f.write(struct.pack(">8d", *vals))
with open(os.path.join(out, "Level_1", "Cell_H"), "w") as f:
    f.write("3\n0\n1\n(0,0,0)\n(1 0\n((2,2,2) (3,3,3) (0,0,0))\n)\n1\nFabOnDisk: Cell_D_00000 0\n\n"
            "1,1\n5.0000000000000000e-01,\n\n1,1\n7.5000000000000000e+00,\n\n" + rd + "\n")
sys.exit(0)
