#!/usr/bin/python3
"""Projects a field of a data set along an axis with yt (ds.proj, an exact line integral of
piecewise-constant cells, no weight) and prints the image pixelized at the given resolution over
the whole domain as JSON: {"axis": A, "x_axis": i, "y_axis": j, "left": [...], "right": [...],
"image": [[row 0 (lowest y_axis coordinate), x_axis ascending], ...]}. yt detects the format.
Usage: yt_projection.py PATH FIELD AXIS NX NY (AXIS 0, 1 or 2; FIELD with its type: flash,dens).
Exits 2 with a message on stderr if yt cannot be imported."""
import json
import sys


def main():
    if len(sys.argv) != 6:
        print("usage: yt_projection.py PATH FTYPE,FIELD AXIS NX NY", file=sys.stderr)
        return 2
    try:
        import yt
    except Exception as e:  # noqa: BLE001 - any import failure means "no usable yt"
        print("yt_projection.py: cannot import yt (%s); install python3-yt" % e, file=sys.stderr)
        return 2
    yt.set_log_level(50)
    path, field = sys.argv[1], tuple(sys.argv[2].split(","))
    axis, nx, ny = int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
    ds = yt.load(path)
    xa, ya = ds.coordinates.x_axis[axis], ds.coordinates.y_axis[axis]
    width = ds.domain_width
    proj = ds.proj(field, axis)
    frb = proj.to_frb(width[xa], (nx, ny), center=ds.domain_center, height=width[ya])
    image = frb[field].d
    print(json.dumps({
        "axis": axis, "x_axis": int(xa), "y_axis": int(ya),
        "left": [float(v) for v in ds.domain_left_edge.d],
        "right": [float(v) for v in ds.domain_right_edge.d],
        "image": [[float(v) for v in row] for row in image],
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
