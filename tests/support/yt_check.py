#!/usr/bin/python3
"""Loads a data set with yt and prints what yt sees as JSON, for test_yt_roundtrip.cpp and
test_chombo.cpp:
{"yt_version": ..., "field": NAME, "domain_dimensions": [...], "grids": [{"level": yt level,
"left_edge": [...], "right_edge": [...], "active_dimensions": [...], "sum": sum of NAME over the
grid's cells (ghost-free, including cells covered by finer grids)}, ...]}, and with --proj
"projection": yt's ds.proj of FIELD along AXIS over the whole domain, pixelized to NX x NY (rows
[NY][NX], row 0 at the low end of the image's vertical axis).
Usage: yt_check.py PATH FIELD [FRONTEND] [--proj AXIS NX NY]: FRONTEND amrex (the default, an
AMReX plotfile), chombo (a Chombo HDF5 file), enzo (an Enzo parameter file) or flash (a FLASH HDF5
file). Exits 2 with a
message on stderr if yt cannot be imported."""
import json
import sys


def main():
    args = sys.argv[1:]
    proj = None
    if "--proj" in args:
        at = args.index("--proj")
        proj = [int(v) for v in args[at + 1:at + 4]]
        args = args[:at] + args[at + 4:]
    if len(args) not in (2, 3) or (proj is not None and len(proj) != 3):
        print("usage: yt_check.py PATH FIELD [amrex|chombo|enzo|flash] [--proj AXIS NX NY]",
              file=sys.stderr)
        return 2
    frontend = args[2] if len(args) == 3 else "amrex"
    try:
        import yt
        try:  # yt >= 4.2 renamed the frontend
            from yt.frontends.amrex.api import AMReXDataset
        except ImportError:
            from yt.frontends.boxlib.api import AMReXDataset
        from yt.frontends.chombo.api import ChomboDataset
        from yt.frontends.enzo.api import EnzoDataset
        from yt.frontends.flash.api import FLASHDataset
    except Exception as e:  # noqa: BLE001 - any import failure means "no usable yt"
        print("yt_check.py: cannot import yt (%s); install python3-yt" % e, file=sys.stderr)
        return 2
    yt.set_log_level(50)
    path, field = args[0], args[1]
    if frontend == "chombo":
        ds, ftype = ChomboDataset(path), "chombo"
    elif frontend == "enzo":
        ds, ftype = EnzoDataset(path), "enzo"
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
    out = {
        "yt_version": yt.__version__,
        "field": field,
        "domain_dimensions": [int(v) for v in ds.domain_dimensions],
        "grids": grids,
    }
    if proj is not None:
        axis, nx, ny = proj
        width = ds.domain_width.d
        xa, ya = ds.coordinates.x_axis[axis], ds.coordinates.y_axis[axis]
        frb = ds.proj((ftype, field), axis).to_frb(
            (float(width[xa]), "code_length"), (nx, ny), center=ds.domain_center,
            height=(float(width[ya]), "code_length"))
        out["projection"] = [[float(v) for v in row] for row in frb[(ftype, field)].d]
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
