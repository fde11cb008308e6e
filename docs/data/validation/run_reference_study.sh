#!/usr/bin/env bash
# Two DEM references of docs/growth-model.md beside the 10 deg quick ensemble ("A periodic quarter" and "The
# full size distribution in a sector"):
#   quarter: quick NA-3 (configs/cases/quick/NA-3.toml) as a periodic quarter (furnace.sector_deg = 90; the
#            stock line from 64 radial x 15 circumferential monitors over the 90 deg) with the active set
#            (defaults; docs/benchmarks-dem.md: at the DEM's floor), seeds $QUARTER_SEEDS;
#            validated with the ensemble study's model (laws refitted on quick sector seeds 101 and 102,
#            program, edges, density and initial line of quick sector seed 103, from $ENS/dem);
#            floor: one quarter against the others (replicas) and the split floor of 2 and 3 quarters.
#   full:    the paper's size distribution (configs/cases/paper/NA-3.toml) in a 10 deg periodic sector, 12
#            circles, as bench/dem/bench_active_set.py --sector sets it up, with the active set (defaults;
#            docs/benchmarks-dem.md: at the DEM's floor), seeds $FULL_SEEDS; each seed in turn the
#            reference, the laws refitted on the other seeds (out of sample), the model on the reference's
#            program, edges, density and initial line, the floor from the other seeds.
# DEM runs: one at a time, one thread, nice 10, checkpointed per circle (an interrupted run resumes).
# Writes CSV summaries next to this script, everything else into $OUT.
# Usage: ENS=DIR OUT=DIR bash docs/data/validation/run_reference_study.sh [build/release/stockline]
set -euo pipefail
src="$(cd "$(dirname "$0")/../../.." && pwd)"
bin=$(realpath "${1:-$src/build/release/stockline}")
ens=${ENS:?ENS: the folder of run_ensemble_study.sh (its dem/ runs)}
out=${OUT:-/tmp/stockline-reference-study}
here="$src/docs/data/validation"
. "$here/common.sh"
read -r -a qseeds <<< "${QUARTER_SEEDS:-103 104 105}"
read -r -a fseeds <<< "${FULL_SEEDS:-103 104 105}"
quarter_sets=(--set furnace.sector_deg=90 --set run.active_set.enabled=true)
full_sets=(--set charge.circles=12 --set furnace.sector_deg=10 --set 'furnace.side="periodic"'
  --set furnace.inner_radius_mm=60 --set monitors.r_min_mm=60 --set run.active_set.enabled=true)
for s in "${qseeds[@]}"; do dem_run "$src/configs/cases/quick/NA-3.toml" "$out/quarter/dem" "$s" "${quarter_sets[@]}"; done
for s in "${fseeds[@]}"; do dem_run "$src/configs/cases/paper/NA-3.toml" "$out/full/dem" "$s" "${full_sets[@]}"; done
dem_costs "$out/quarter/dem" "${qseeds[@]}" > "$here/quick-NA-3-quarter-dem-runs.csv"
dem_costs "$out/full/dem" "${fseeds[@]}" > "$here/full-NA-3-sector-dem-runs.csv"

# ---- quarter: the ensemble study's model (its laws, seed 103's sector program and edges) ----
out0=$out
out=$out0/quarter
refit_laws "$ens/dem" 101 102
growth_cfg "$ens/dem/s103.h5" > "$out/growth.toml"
"$bin" growth "$out/growth.toml" -q --out "$out/model.h5" > /dev/null
q=()
for s in "${qseeds[@]}"; do q+=("$out/dem/s$s.h5"); done
"$bin" validate "$out/model.h5" "${q[0]}" --replica "${q[@]:1}" --out "$out/v-N1.h5" --json \
  > "$out/v-N1.json" 2> "$out/v-N1.txt"
for n in $(seq 2 ${#q[@]}); do
  "$bin" validate "$out/model.h5" "${q[@]:0:n}" --split-floor --out "$out/v-N$n.h5" --json \
    > "$out/v-N$n.json" 2> "$out/v-N$n.txt"
done
{
  circles_csv "$out/v-N1.json" | sed '1s/^/N,/; 2,$s/^/1,/'
  for n in $(seq 2 ${#q[@]}); do circles_csv "$out/v-N$n.json" "$n,"; done
} > "$here/quick-NA-3-quarter-circles.csv"

# ---- full size distribution, 10 deg sector: each seed the reference, laws from the others ----
cross_validate "$out0/full/dem" "$out0/full" "${fseeds[@]}" > "$here/full-NA-3-sector-circles.csv"
out=$out0
# Means per reference size (quarter; the CPU of the N quarters) and per reference seed (full), both readings.
mapfile -t qc < <(tail -n +2 "$here/quick-NA-3-quarter-dem-runs.csv" | cut -d, -f2)
args=()
cum=0
for n in $(seq 1 ${#q[@]}); do
  cum=$(python3 -c "print($cum + ${qc[n - 1]})")
  args+=("$n:$cum:$out/quarter/v-N$n.json")
done
means_csv N "${args[@]}" > "$here/quick-NA-3-quarter-floors.csv"
mapfile -t fc < <(tail -n +2 "$here/full-NA-3-sector-dem-runs.csv" | cut -d, -f2)
args=()
for i in "${!fseeds[@]}"; do args+=("${fseeds[i]}:${fc[i]}:$out/full/ref${fseeds[i]}/v.json"); done
means_csv reference_seed "${args[@]}" > "$here/full-NA-3-sector-means.csv"
echo "study written to $out; summaries in $here"
