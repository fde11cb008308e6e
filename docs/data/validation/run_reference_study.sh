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
out=$out0/full
first=1
for s in "${fseeds[@]}"; do
  others=()
  for t in "${fseeds[@]}"; do [ "$t" != "$s" ] && others+=("$t"); done
  mkdir -p "$out/ref$s"
  out=$out0/full/ref$s
  refit_laws "$out0/full/dem" "${others[@]}"
  growth_cfg "$out0/full/dem/s$s.h5" > "$out/growth.toml"
  "$bin" growth "$out/growth.toml" -q --out "$out/model.h5" > /dev/null
  reps=()
  for t in "${others[@]}"; do reps+=("$out0/full/dem/s$t.h5"); done
  "$bin" validate "$out/model.h5" "$out0/full/dem/s$s.h5" --replica "${reps[@]}" --out "$out/v.h5" --json \
    > "$out/v.json" 2> "$out/v.txt"
  if [ $first = 1 ]; then
    circles_csv "$out/v.json" | sed "1s/^/reference_seed,/; 2,\$s/^/$s,/"
    first=0
  else
    circles_csv "$out/v.json" "$s,"
  fi
  out=$out0/full
done > "$here/full-NA-3-sector-circles.csv"
# Means per reference size (quarter) and per reference seed (full), both readings, with the CPU cost.
python3 - "$out0" "$here" "${#q[@]}" "${fseeds[@]}" <<'PY'
import csv, json, sys
out, here, nq, fseeds = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4:]
cols = ["floor", "floor-1step", "floor-split", "floor-split-1step", "do-nothing", "self-adaption free",
        "self-adaption 1step", "one-line free", "one-line 1step", "two-line free", "two-line 1step"]
name = lambda c: c.replace(" ", "_").replace("-", "_") + "_pct"
def row(j, reading):
    m, er = j["mean_er_" + reading], j["er_" + reading]
    mx = lambda c: f"{100 * max(er[c]):.1f}" if c in er else "nan"
    return (",".join(f"{100 * m[c]:.1f}" if c in m and m[c] is not None else "nan" for c in cols)
            + f",{mx('floor')},{mx('floor-split')}")
cpu = lambda f: [float(r["cpu_s"]) for r in csv.DictReader(open(f))]
qc = cpu(f"{here}/quick-NA-3-quarter-dem-runs.csv")
with open(f"{here}/quick-NA-3-quarter-floors.csv", "w") as f:
    f.write("N,reading,reference_cpu_s," + ",".join(name(c) for c in cols) + ",max_floor_pct,max_floor_split_pct\n")
    for n in range(1, nq + 1):
        j = json.load(open(f"{out}/quarter/v-N{n}.json"))
        for r in ("circle", "cumulative"):
            f.write(f"{n},{r},{sum(qc[:n]):.0f}," + row(j, r) + "\n")
fc = dict(zip(fseeds, cpu(f"{here}/full-NA-3-sector-dem-runs.csv")))
with open(f"{here}/full-NA-3-sector-means.csv", "w") as f:
    f.write("reference_seed,reading,reference_cpu_s," + ",".join(name(c) for c in cols) + ",max_floor_pct,max_floor_split_pct\n")
    for s in fseeds:
        j = json.load(open(f"{out}/full/ref{s}/v.json"))
        for r in ("circle", "cumulative"):
            f.write(f"{s},{r},{fc[s]:.0f}," + row(j, r) + "\n")
PY
echo "study written to $out0; summaries in $here"
