#!/usr/bin/env bash
# Writes the seed corpora of the fuzz targets (fuzz/corpus/NAME) with the
# project's own writers: `trnsim run` (config.resolved.yaml, trajectory.csv),
# `trnsim gravity --out` (a points file: its header and columns are the input
# format), `trnsim lidar` (PCD and PLY clouds), `trnsim terrain generate`
# (a GeoTIFF DEM), `trnsim trn map` (map.json, ortho.png), `trnsim render`
# (a camera frame's sidecar and image), plus the shipped YAML files. GMAT .cof and SHADR .tab have
# no writer in trnsim: their seeds are the unit tests' fixtures, and the PDS3
# seed is a label written here around a few posts.
#   bash fuzz/make_corpus.sh [path/to/trnsim]   (default build/release/apps/trnsim)
set -euo pipefail
cd "$(dirname "$0")/.."
cli=${1:-build/release/apps/trnsim}
c=fuzz/corpus
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p $c/config $c/gravity_cof $c/gravity_tab $c/pcd $c/ply $c/points_csv $c/trajectory_csv $c/dem \
  $c/trn_map $c/trn_frame $c/hda_frame $c/image

# YAML: the shipped scenario, vehicle, sensor and terrain files and a resolved config.
for f in data/scenarios/nominal_lsam.yaml data/scenarios/mc_lsam.yaml data/scenarios/divert_lsam.yaml \
  data/scenarios/nominal_lsam_sensors.yaml data/vehicles/lsam.yaml data/sensors/*.yaml \
  data/terrain/procedural_site.yaml; do
  cp "$f" "$c/config/$(basename "$(dirname "$f")")_$(basename "$f")"
done
"$cli" --log-level warn run data/scenarios/nominal_lsam.yaml --out "$tmp/run" --no-plots >/dev/null
sed "s|$(pwd)/data/vehicles/|../vehicles/|g; s|$(pwd)/data/|../|g" "$tmp/run/config.resolved.yaml" \
  >$c/config/config.resolved.yaml
head -n 12 "$tmp/run/trajectory.csv" >$c/trajectory_csv/trajectory.csv

# Gravity points: the --out file of one point, and of the points file itself.
"$cli" gravity --model builtin --lat 10 --lon 20 --alt 15000 --out "$tmp/p.csv" >/dev/null
cp "$tmp/p.csv" $c/points_csv/point.csv
"$cli" gravity --model builtin --points "$tmp/p.csv" --out $c/points_csv/points_out.csv

# Point clouds: one small flash-LIDAR frame of a small generated DEM.
cat >"$tmp/dem.yaml" <<'YAML'
site_lat_deg: 0.0
site_lon_deg: 0.0
size_m: [64.0, 64.0]
resolution_m: 8.0
seed: 7
YAML
"$cli" --log-level warn terrain generate "$tmp/dem.yaml" --out $c/dem/procedural.tif
sed 's/^resolution: .*/resolution: [3, 2]/; s/^subrays: .*/subrays: 1/' data/sensors/flash_lidar.yaml \
  >"$tmp/lidar.yaml"
"$cli" --log-level warn lidar --dem $c/dem/procedural.tif --pose "0 0 30 0 0 0" \
  --sensor "$tmp/lidar.yaml" --out "$tmp/frame" >/dev/null
for f in cloud_S.pcd cloud_M.pcd; do cp "$tmp/frame/$f" $c/pcd/$f; done
for f in cloud_S.ply cloud_M.ply; do cp "$tmp/frame/$f" $c/ply/$f; done
cp "$tmp/frame/frame.json" $c/hda_frame/lidar_frame.json

# TRN: a 16 x 16 map at 12 m about (0, 0) deg (the grid fuzz_trn_map's rasters
# share), and a 32 x 24 camera frame of the same terrain.
sed 's/^size_m: .*/size_m: [320.0, 320.0]/' "$tmp/dem.yaml" >"$tmp/dem2.yaml"
"$cli" --log-level warn terrain generate "$tmp/dem2.yaml" --out "$tmp/dem2.tif"
"$cli" --log-level warn trn map --terrain "$tmp/dem2.tif" --center 0,0 --size-m 192,192 \
  --gsd-m 12 --out "$tmp/map" >/dev/null
cp "$tmp/map/map.json" $c/trn_map/map.json
cp "$tmp/map/ortho.png" $c/image/ortho.png
sed 's/^width: .*/width: 32/; s/^height: .*/height: 24/; s/^bits: .*/bits: 8/' \
  data/sensors/nav_camera.yaml >"$tmp/cam.yaml"
"$cli" --log-level warn render --dem "$tmp/dem2.tif" --pose "0 0 60 0 0 0" --camera "$tmp/cam.yaml" \
  --renderer raycast --out "$tmp/render" >/dev/null
cp "$tmp/render/frame.json" $c/trn_frame/frame.json
cp "$tmp/render/image.png" $c/image/frame.png
sed 's/^bits: .*/bits: 16/' "$tmp/cam.yaml" >"$tmp/cam16.yaml"
"$cli" --log-level warn render --dem "$tmp/dem2.tif" --pose "0 0 60 0 0 0" \
  --camera "$tmp/cam16.yaml" --renderer raycast --out "$tmp/render16" >/dev/null
cp "$tmp/render16/image.tif" $c/image/frame16.tif
{ printf 'P5\n16 16\n255\n'; head -c 256 /dev/zero | tr '\0' '\200'; } >$c/image/gray.pgm

# A PDS3 product with an attached label: 4 x 3 signed 16-bit posts, LOLA-style keywords.
{
  printf 'PDS_VERSION_ID = PDS3\r\nRECORD_TYPE = FIXED_LENGTH\r\nRECORD_BYTES = 8\r\n'
  printf 'FILE_RECORDS = 131\r\nLABEL_RECORDS = 128\r\n^IMAGE = 129\r\n'
  printf 'OBJECT = IMAGE\r\n  LINES = 3\r\n  LINE_SAMPLES = 4\r\n  SAMPLE_TYPE = LSB_INTEGER\r\n'
  printf '  SAMPLE_BITS = 16\r\n  SCALING_FACTOR = 0.5\r\n  OFFSET = 1737400\r\n'
  printf 'END_OBJECT = IMAGE\r\nOBJECT = IMAGE_MAP_PROJECTION\r\n'
  printf '  MAP_PROJECTION_TYPE = "SIMPLE CYLINDRICAL"\r\n  A_AXIS_RADIUS = 1737.4 <KM>\r\n'
  printf '  B_AXIS_RADIUS = 1737.4 <KM>\r\n  C_AXIS_RADIUS = 1737.4 <KM>\r\n'
  printf '  CENTER_LATITUDE = 0.0 <DEG>\r\n  CENTER_LONGITUDE = 180.0 <DEG>\r\n'
  printf '  LINE_FIRST_PIXEL = 1\r\n  LINE_LAST_PIXEL = 3\r\n  SAMPLE_FIRST_PIXEL = 1\r\n'
  printf '  SAMPLE_LAST_PIXEL = 4\r\n  MAP_RESOLUTION = 4.0 <PIX/DEG>\r\n'
  printf '  MAP_SCALE = 7.58084 <KM/PIXEL>\r\n  MAXIMUM_LATITUDE = 0.75 <DEG>\r\n'
  printf '  MINIMUM_LATITUDE = 0.0 <DEG>\r\n  EASTERNMOST_LONGITUDE = 1.0 <DEG>\r\n'
  printf '  WESTERNMOST_LONGITUDE = 0.0 <DEG>\r\n  LINE_PROJECTION_OFFSET = 1.5 <PIXEL>\r\n'
  printf '  SAMPLE_PROJECTION_OFFSET = -0.5 <PIXEL>\r\nEND_OBJECT = IMAGE_MAP_PROJECTION\r\nEND\r\n'
} >"$tmp/label"
head -c 1024 /dev/zero | tr '\0' ' ' >"$tmp/pad"
cat "$tmp/label" "$tmp/pad" | head -c 1024 >$c/dem/pds3_attached.img
printf '\x10\x00\x20\x00\x30\x00\x40\x00\x50\x00\x60\x00\x70\x00\x80\x00\x90\x00\xa0\x00\xb0\x00\xc0\x00' \
  >>$c/dem/pds3_attached.img
echo "corpus written under $c"
