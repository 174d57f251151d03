#!/usr/bin/python3
"""Loads an Athena++ file with yt's athena_pp frontend and prints what yt sees as JSON, for
test_athena.cpp: {"yt_version", "domain_dimensions", "max_level", "grids": [{"level",
"left_edge", "right_edge", "active_dimensions", "sum": sum of FIELD over the grid's cells}, ...],
"proj": {"nx", "ny", "values": ds.proj(FIELD, axis 2) on an NX x NY buffer over the domain, row by
row from y low, x fastest}}. Usage: yt_athena.py PATH FIELD NX NY. Exits 2 with a message on
stderr if yt cannot be imported."""
import json
import sys


def main():
    if len(sys.argv) != 5:
        print("usage: yt_athena.py PATH FIELD NX NY", file=sys.stderr)
        return 2
    try:
        import yt
        from yt.frontends.athena_pp.api import AthenaPPDataset
    except Exception as e:  # noqa: BLE001 - any import failure means "no usable yt"
        print("yt_athena.py: cannot import yt (%s); install python3-yt" % e, file=sys.stderr)
        return 2
    yt.set_log_level(50)
    path, field, nx, ny = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    ds = AthenaPPDataset(path)
    key = ("athena_pp", field)
    grids = []
    for g in ds.index.grids:
        grids.append({
            "level": int(g.Level),
            "left_edge": [float(v) for v in g.LeftEdge.d],
            "right_edge": [float(v) for v in g.RightEdge.d],
            "active_dimensions": [int(v) for v in g.ActiveDimensions],
            "sum": float(g[key].d.sum()),
        })
    proj = ds.proj(key, 2)
    frb = proj.to_frb(width=ds.domain_width[0], height=ds.domain_width[1], resolution=(nx, ny),
                      center=ds.domain_center)
    image = frb[key].d  # [y][x], y from the low edge
    print(json.dumps({
        "yt_version": yt.__version__,
        "domain_dimensions": [int(v) for v in ds.domain_dimensions],
        "max_level": int(ds.index.max_level),
        "grids": grids,
        "proj": {"nx": nx, "ny": ny, "values": [float(v) for v in image.ravel()]},
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
