#!/usr/bin/python3
"""Loads an AMReX plotfile with yt and prints what yt sees as JSON, for test_yt_roundtrip.cpp:
{"yt_version": ..., "field": NAME, "domain_dimensions": [...], "grids": [{"level": yt level,
"left_edge": [...], "right_edge": [...], "active_dimensions": [...], "sum": sum of NAME over the
grid's cells (ghost-free, including cells covered by finer grids)}, ...]}.
Usage: yt_check.py PLOTFILE FIELD. Exits 2 with a message on stderr if yt cannot be imported."""
import json
import sys


def main():
    if len(sys.argv) != 3:
        print("usage: yt_check.py PLOTFILE FIELD", file=sys.stderr)
        return 2
    try:
        import yt
        try:  # yt >= 4.2 renamed the frontend
            from yt.frontends.amrex.api import AMReXDataset
        except ImportError:
            from yt.frontends.boxlib.api import AMReXDataset
    except Exception as e:  # noqa: BLE001 - any import failure means "no usable yt"
        print("yt_check.py: cannot import yt (%s); install python3-yt" % e, file=sys.stderr)
        return 2
    yt.set_log_level(50)
    path, field = sys.argv[1], sys.argv[2]
    ds = AMReXDataset(path)
    grids = []
    for g in ds.index.grids:
        values = g[("boxlib", field)]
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
