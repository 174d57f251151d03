#!/usr/bin/python3
"""Loads a data set with yt and prints what yt sees as JSON, for test_yt_roundtrip.cpp and
test_chombo.cpp:
{"yt_version": ..., "field": NAME, "domain_dimensions": [...], "grids": [{"level": yt level,
"left_edge": [...], "right_edge": [...], "active_dimensions": [...], "sum": sum of NAME over the
grid's cells (ghost-free, including cells covered by finer grids)}, ...]}.
Usage: yt_check.py PATH FIELD [FRONTEND]: FRONTEND amrex (the default, an AMReX plotfile),
chombo (a Chombo HDF5 file) or flash (a FLASH HDF5 file). Exits 2 with a message on stderr if yt cannot be imported."""
import json
import sys


def main():
    if len(sys.argv) not in (3, 4):
        print("usage: yt_check.py PATH FIELD [amrex|chombo|flash]", file=sys.stderr)
        return 2
    frontend = sys.argv[3] if len(sys.argv) == 4 else "amrex"
    try:
        import yt
        try:  # yt >= 4.2 renamed the frontend
            from yt.frontends.amrex.api import AMReXDataset
        except ImportError:
            from yt.frontends.boxlib.api import AMReXDataset
        from yt.frontends.chombo.api import ChomboDataset
        from yt.frontends.flash.api import FLASHDataset
    except Exception as e:  # noqa: BLE001 - any import failure means "no usable yt"
        print("yt_check.py: cannot import yt (%s); install python3-yt" % e, file=sys.stderr)
        return 2
    yt.set_log_level(50)
    path, field = sys.argv[1], sys.argv[2]
    if frontend == "chombo":
        ds, ftype = ChomboDataset(path), "chombo"
    elif frontend == "flash":
        ds, ftype = FLASHDataset(path), "flash"
    else:
        ds, ftype = AMReXDataset(path), "boxlib"
    grids = []
    for g in ds.index.grids:
        values = g[(ftype, field)]
        grids.append({
            "level": int(g.Level),
            "left_edge": [float(v) for v in g.LeftEdge.d],
            "right_edge": [float(v) for v in g.RightEdge.d],
            "active_dimensions": [int(v) for v in g.ActiveDimensions],
            "sum": float(values.d.sum()),
        })
    print(json.dumps({
        "yt_version": yt.__version__,
        "field": field,
        "domain_dimensions": [int(v) for v in ds.domain_dimensions],
        "grids": grids,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
