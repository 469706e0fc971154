#!/usr/bin/env python3
"""Pixel-scale contrast of camera frames: the RMS of the 0.2-0.45 cycles/px
band of the image spectrum over the mean, on the centre 80 % of the frame
(the black level subtracted, from each frame's sidecar JSON).

  /usr/bin/python3 scripts/frame_contrast.py RUN_DIR/images [--csv OUT.csv]

Prints one line per frame (time, range along the boresight from the centre
of the depth image, contrast) and the minimum. Needs numpy and GDAL's Python bindings (Debian's
python3-numpy, python3-gdal)."""
import argparse
import json
import pathlib
import sys

import numpy as np
from osgeo import gdal


def contrast(img):
    h, w = img.shape
    y0, x0 = int(round(0.1 * h)), int(round(0.1 * w))
    c = img[y0:h - y0, x0:w - x0].astype(np.float64)
    mean = c.mean()
    f = np.fft.fft2(c - mean)
    fy = np.fft.fftfreq(c.shape[0])[:, None]
    fx = np.fft.fftfreq(c.shape[1])[None, :]
    r = np.hypot(fx, fy)
    band = (r >= 0.2) & (r <= 0.45)
    rms = np.sqrt((np.abs(f[band]) ** 2).sum()) / c.size
    return rms / mean


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("images", type=pathlib.Path)
    ap.add_argument("--csv", type=pathlib.Path)
    a = ap.parse_args()
    rows = []
    for js in sorted(a.images.glob("*.json")):
        d = json.loads(js.read_text())
        stem = js.with_suffix("")
        img_path = next((p for p in (stem.with_suffix(".tif"), stem.with_suffix(".png"))
                         if p.exists()), None)
        if img_path is None or not d.get("valid", False):
            continue
        ds = gdal.Open(str(img_path))
        img = ds.GetRasterBand(1).ReadAsArray().astype(np.float64)
        img -= float(d.get("exposure", {}).get("black_level_dn", 0.0))
        rng = float("nan")
        depth = stem.parent / (stem.name + "_depth.tif")
        if depth.exists():
            dds = gdal.Open(str(depth))  # kept while its band is read
            z = dds.GetRasterBand(1).ReadAsArray()
            rng = float(z[z.shape[0] // 2, z.shape[1] // 2])
        rows.append((d["t_s"], rng, contrast(img), img_path.name))
    if not rows:
        sys.exit(f"frame_contrast: no valid frames in {a.images}")
    for t, h, c, name in rows:
        print(f"{t:10.1f} s  {h:8.1f} m  {c:.4f}  {name}")
    print(f"minimum {min(r[2] for r in rows):.4f} over {len(rows)} frames")
    if a.csv:
        a.csv.write_text("t_s,range_m,contrast,image\n" + "".join(
            f"{t},{h},{c},{n}\n" for t, h, c, n in rows))


if __name__ == "__main__":
    main()
