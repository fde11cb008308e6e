#!/usr/bin/env bash
# golden.sh CASE STOCKLINE GOLDEN_ENGINE H5_SAME [--regenerate]
# Makes the outputs of one golden case in a scratch folder and compares each, bit for bit, with the file of
# the same name in tests/golden/data/ (h5_same for HDF5; text files with their provenance comment lines
# removed). --regenerate copies the new outputs over the stored ones instead (tests/golden/README.md says
# when that is allowed).
set -euo pipefail
case_name=$1 stockline=$2 engine=$3 same=$4 mode=${5:-compare}
src="$(cd "$(dirname "$0")/../.." && pwd)"
data="$src/tests/golden/data"
work=$(mktemp -d "${TMPDIR:-/tmp}/stockline_golden_${case_name}.XXXXXX")
trap 'rm -rf "$work"' EXIT
# Inputs are copied into the scratch folder and named relative to it, so that no path of this checkout or
# of the scratch folder reaches an output (config texts and file attributes record the paths they were given).
mkdir -p "$work/configs"
cp -r "$src/configs/growth" "$src/configs/published" "$work/configs/"
cp "$src/tests/dem_scenes/data/tiny-charging.toml" "$src/tests/fit/data/wu2024_16cases.csv" "$work/"
cp "$data/charging-periodic.h5" "$work/dem.h5" 2>/dev/null || true
# The binary is called through a link in the scratch folder: refit records its command line, argv[0] too.
ln -s "$stockline" "$work/stockline"
stockline=./stockline
cd "$work"
outputs=()
case "$case_name" in
  engine-pour-1t) OMP_NUM_THREADS=1 "$engine" pour "$case_name.h5"; outputs=("$case_name.h5") ;;
  engine-pour-2t) OMP_NUM_THREADS=2 "$engine" pour "$case_name.h5"; outputs=("$case_name.h5") ;;
  engine-settled-2t) OMP_NUM_THREADS=2 "$engine" settled "$case_name.h5"; outputs=("$case_name.h5") ;;
  engine-dense-1t) OMP_NUM_THREADS=1 "$engine" dense "$case_name.h5"; outputs=("$case_name.h5") ;;
  engine-dense-2t) OMP_NUM_THREADS=2 "$engine" dense "$case_name.h5"; outputs=("$case_name.h5") ;;
  engine-active-1t) OMP_NUM_THREADS=1 "$engine" active "$case_name.h5"; outputs=("$case_name.h5") ;;
  engine-active-2t) OMP_NUM_THREADS=2 "$engine" active "$case_name.h5"; outputs=("$case_name.h5") ;;
  charging-periodic)
    "$stockline" simulate tiny-charging.toml --threads 2 -q --set run.snapshots=1 --out charging-periodic.h5
    outputs=("charging-periodic.h5")
    for f in charging-periodic_particles*.h5; do outputs+=("$(basename "$f")"); done ;;
  growth)
    "$stockline" growth configs/growth/wu2024-scaled-furnace.toml -q --out growth.h5
    outputs=("growth.h5") ;;
  validate)
    "$stockline" growth configs/growth/wu2024-scaled-furnace.toml -q --out model.h5
    "$stockline" validate model.h5 dem.h5 -q --out validate.h5
    outputs=("validate.h5") ;;
  refit)
    "$stockline" refit wu2024_16cases.csv -q --out refit.toml --report refit.h5
    outputs=("refit.toml" "refit.h5") ;;
  *) echo "golden.sh: unknown case $case_name" >&2; exit 2 ;;
esac
status=0
for f in "${outputs[@]}"; do
  if [ "$mode" = "--regenerate" ]; then
    cp "$work/$f" "$data/$f"
    echo "golden: stored $f"
    continue
  fi
  if [ ! -f "$data/$f" ]; then
    echo "golden: no stored $f (tests/golden/data)" >&2
    status=1
    continue
  fi
  case "$f" in
    *.h5) "$same" "$data/$f" "$work/$f" || status=1 ;;
    *)
      if ! diff <(grep -v -E '^# *(written|generated|stockline|git|created|command)' "$data/$f") \
                <(grep -v -E '^# *(written|generated|stockline|git|created|command)' "$work/$f") >&2; then
        echo "golden: $f differs" >&2
        status=1
      else
        echo "golden: $f identical"
      fi ;;
  esac
done
exit $status
