#!/usr/bin/env bash
# Re-records the golden digests of tests/sim/golden/ (tests/sim/golden_test.cpp)
# from the given trnsim binary (Release build). Run from the repository root:
#   scripts/update-golden.sh build/release/apps/trnsim
set -euo pipefail
cli="$(realpath "${1:?usage: scripts/update-golden.sh path/to/trnsim}")"
root="$(cd "$(dirname "$0")/.." && pwd)"
tmp="$(mktemp -d)"
shared="$(cd "$root/.." && pwd)/shared/data"
trap 'rm -rf "$tmp"' EXIT
record() {  # name, scenario args
  local name="$1"; shift
  "$cli" run "$@" --out "$tmp/$name" --no-plots --progress-s 0 > "$tmp/$name.log" 2>&1
  # The shared data folder's absolute path, as the test writes it (golden_test.cpp).
  sed -i "s|$shared|<shared-data>|g" "$tmp/$name/summary.json"
  (cd "$tmp/$name" && sha256sum summary.json trajectory.csv events.json sensors/*.csv) \
    > "$root/tests/sim/golden/$name.sha256"
  echo "recorded $name"
}
record embedded
for s in nominal_lsam nominal_robotic nominal_lsam_sensors; do
  record "$s" "$root/data/scenarios/$s.yaml"
done
if [ -f "$root/../shared/data/moon/LDEM_4.LBL" ]; then
  record nominal_lsam_lola "$root/data/scenarios/nominal_lsam_lola.yaml"
fi
