#!/usr/bin/env bash
# The quick NA-3 validation study of docs/growth-model.md ("Validation that can tell"): DEM charging runs of
# configs/cases/quick/NA-3.toml with several seeds, angle laws refitted out of sample (on seeds the reference
# does not use), the growth model on the reference's program, edges and density, then `stockline validate`
# against one run (floor from the other seeds) and against an ensemble mean (floor from a second ensemble).
# Writes the summaries next to this script (per-circle CSV) and everything else into $OUT.
# Usage: bash docs/data/validation/run_study.sh [build/release/stockline]   (one run at a time, nice 10)
set -euo pipefail
src="$(cd "$(dirname "$0")/../../.." && pwd)"
bin=$(realpath "${1:-$src/build/release/stockline}")
out=${OUT:-/tmp/stockline-validation-study}
here="$src/docs/data/validation"
ref_seeds=(101)
replica_seeds=(102 103 104)
ens_a=(101 102)
ens_b=(103 104)
fit_seeds=(105 106)
. "$here/common.sh"
all=(101 102 103 104 105 106)
for s in "${all[@]}"; do dem_run "$src/configs/cases/quick/NA-3.toml" "$out/dem" "$s"; done
dem_costs "$out/dem" "${all[@]}" > "$here/quick-NA-3-dem-runs.csv"
# Out-of-sample laws: one pooled case from the fit seeds.
refit_laws "$out/dem" "${fit_seeds[@]}"
growth_cfg "$out/dem/s${ref_seeds[0]}.h5" > "$out/growth.toml"
"$bin" growth "$out/growth.toml" -q --out "$out/model.h5" > /dev/null
reps=()
for s in "${replica_seeds[@]}"; do reps+=("$out/dem/s$s.h5"); done
"$bin" validate "$out/model.h5" "$out/dem/s${ref_seeds[0]}.h5" --replica "${reps[@]}" --out "$out/v-single.h5" \
  --json > "$out/v-single.json" 2> "$out/v-single.txt"
ea=() eb=()
for s in "${ens_a[@]}"; do ea+=("$out/dem/s$s.h5"); done
for s in "${ens_b[@]}"; do eb+=("$out/dem/s$s.h5"); done
"$bin" validate "$out/model.h5" "${ea[@]}" --replica "${eb[@]}" --out "$out/v-ensemble.h5" --json \
  > "$out/v-ensemble.json" 2> "$out/v-ensemble.txt"
# Per-circle summaries.
for v in single ensemble; do circles_csv "$out/v-$v.json" > "$here/quick-NA-3-validation-$v.csv"; done
echo "study written to $out; summaries in $here"
