#!/usr/bin/env bash
# The paper's NA-3 as the seed models it (configs/cases/paper/NA-3.toml: full size distribution, periodic
# quarter, 15 circles; the stock line from 64 radial x 15 circumferential monitors over the 90 deg), run with
# the active set elsewhere (docs/growth-model.md says how), validated seed against seed: each seed in turn the
# reference, the laws refitted on the other seeds (out of sample), the growth model on the reference's
# program, edges, density and initial line, the floor from the other seeds; per circle and as means, both
# readings of V, free run and one-step, self-adaption, one-line, two-line, do-nothing (common.sh).
# RUN: SEED:RESULT.h5[:TIME], TIME being the run's log ending in `/usr/bin/time -v` output or a "%U %S %e"
# file (for the CPU column; without it the CPU is nan). At least two runs.
# Writes $CSV_DIR/$TAG-{dem-runs,circles,means}.csv (default: next to this script, TAG paper-NA-3-quarter),
# everything else into $OUT.
# Usage: OUT=DIR bash docs/data/validation/run_paper_quarter.sh RUN RUN [RUN...]   (BIN: the stockline binary)
set -euo pipefail
src="$(cd "$(dirname "$0")/../../.." && pwd)"
bin=$(realpath "${BIN:-$src/build/release/stockline}")
out=${OUT:-/tmp/stockline-paper-quarter}
here="$src/docs/data/validation"
csv=${CSV_DIR:-$here}
tag=${TAG:-paper-NA-3-quarter}
. "$here/common.sh"
[ $# -ge 2 ] || { echo "usage: OUT=DIR $0 SEED:RESULT.h5[:TIME] SEED:RESULT.h5[:TIME] ..." >&2; exit 2; }
seeds=()
for run in "$@"; do
  IFS=: read -r s h5 tf <<< "$run"
  [ -f "$h5" ] || { echo "$0: $run: no DEM result $h5 (expected SEED:RESULT.h5[:TIME])" >&2; exit 2; }
  dem_stage "$out/dem" "$s" "$h5" "$tf"
  seeds+=("$s")
done
dem_costs "$out/dem" "${seeds[@]}" > "$csv/$tag-dem-runs.csv"
cross_validate "$out/dem" "$out" "${seeds[@]}" > "$csv/$tag-circles.csv"
mapfile -t cpu < <(tail -n +2 "$csv/$tag-dem-runs.csv" | cut -d, -f2)
args=()
for i in "${!seeds[@]}"; do args+=("${seeds[i]}:${cpu[i]}:$out/ref${seeds[i]}/v.json"); done
means_csv reference_seed "${args[@]}" > "$csv/$tag-means.csv"
echo "study written to $out; summaries $csv/$tag-*.csv"
