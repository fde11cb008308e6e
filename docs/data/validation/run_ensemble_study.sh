#!/usr/bin/env bash
# The ensemble-reference study of docs/growth-model.md ("An ensemble reference"): 28 quick NA-3 charging runs
# (configs/cases/quick/NA-3.toml with the calibrated phi0 table, seeds 101-128), the angle laws refitted out
# of sample on seeds 101 and 102 pooled, then for reference ensembles of N = 1, 2, 4, 8, 13 runs drawn from
# seeds 103-128 in order: `stockline validate` against the ensemble mean with the floor measured on the
# disjoint replica ensembles of N that the other pool seeds make (--replica) and estimated from the
# reference's own spread (--split-floor), each model in free run and one-step, both readings of V; and the
# whole pool (N = 26) with the split floor only (no disjoint replicas are left). Each N once more with the
# model's edges from the mean mass fraction of the reference's runs (trajectory.dem_edge_files), and once with
# the mean of the runs' edges (dem_edge_average = "edges").
# Writes the summaries (CSV) next to this script, everything else into $OUT.
# Usage: bash docs/data/validation/run_ensemble_study.sh [build/release/stockline]
#   DEM runs missing from $OUT/dem are made one at a time (nice 10, one thread): ~25 s CPU each.
set -euo pipefail
src="$(cd "$(dirname "$0")/../../.." && pwd)"
bin=$(realpath "${1:-$src/build/release/stockline}")
out=${OUT:-/tmp/stockline-ensemble-study}
here="$src/docs/data/validation"
fit_seeds=(101 102)
pool=($(seq 103 128))
sizes=(1 2 4 8 13 26)
. "$here/common.sh"
for s in "${fit_seeds[@]}" "${pool[@]}"; do dem_run "$src/configs/cases/quick/NA-3.toml" "$out/dem" "$s"; done
dem_costs "$out/dem" "${fit_seeds[@]}" "${pool[@]}" > "$here/quick-NA-3-ensemble-dem-runs.csv"
# Out-of-sample laws: one pooled case from the fit seeds.
refit_laws "$out/dem" "${fit_seeds[@]}"
# The model takes program, edges, density and initial line from the reference's first run (seed 103).
growth_cfg "$out/dem/s${pool[0]}.h5" > "$out/growth.toml"
"$bin" growth "$out/growth.toml" -q --out "$out/model.h5" > /dev/null
for n in "${sizes[@]}"; do
  ref=() reps=()
  for ((i = 0; i < n; i++)); do ref+=("$out/dem/s${pool[i]}.h5"); done
  groups=$(((${#pool[@]} - n) / n))
  for ((i = n; i < n + groups * n; i++)); do reps+=("$out/dem/s${pool[i]}.h5"); done
  split=()
  [ "$n" -ge 2 ] && split=(--split-floor)
  [ "${#reps[@]}" -gt 0 ] && reps=(--replica "${reps[@]}")
  "$bin" validate "$out/model.h5" "${ref[@]}" "${reps[@]}" "${split[@]}" \
    --out "$out/v-N$n.h5" --json > "$out/v-N$n.json" 2> "$out/v-N$n.txt"
  # The model with its edges from the reference's mean mass fraction (trajectory.dem_edge_files: the other
  # members), everything else as above.
  others=""
  for ((i = 1; i < n; i++)); do others+="${others:+, }\"$out/dem/s${pool[i]}.h5\""; done
  growth_cfg "$out/dem/s${pool[0]}.h5" "$others" > "$out/growth-edges-N$n.toml"
  "$bin" growth "$out/growth-edges-N$n.toml" -q --out "$out/model-edges-N$n.h5" > /dev/null
  "$bin" validate "$out/model-edges-N$n.h5" "${ref[@]}" --out "$out/v-edges-N$n.h5" --json \
    > "$out/v-edges-N$n.json" 2> "$out/v-edges-N$n.txt"
  # And with the mean of each run's edges (dem_edge_average = "edges").
  growth_cfg "$out/dem/s${pool[0]}.h5" "$others" edges > "$out/growth-moe-N$n.toml"
  "$bin" growth "$out/growth-moe-N$n.toml" -q --out "$out/model-moe-N$n.h5" > /dev/null
  "$bin" validate "$out/model-moe-N$n.h5" "${ref[@]}" --out "$out/v-moe-N$n.h5" --json \
    > "$out/v-moe-N$n.json" 2> "$out/v-moe-N$n.txt"
done
# Summaries: the floors and model means per N and reading; every circle for every N.
python3 - "$out" "$here" "${sizes[@]}" <<'PY'
import csv, json, sys
out, here, sizes = sys.argv[1], sys.argv[2], [int(x) for x in sys.argv[3:]]
runs = {int(r["seed"]): float(r["cpu_s"]) for r in csv.DictReader(open(f"{here}/quick-NA-3-ensemble-dem-runs.csv"))}
cpu_run = sum(runs.values()) / len(runs)
cols = ["floor", "floor-1step", "floor-split", "floor-split-1step", "do-nothing", "self-adaption free",
        "self-adaption 1step", "one-line free", "one-line 1step", "two-line free", "two-line 1step"]
name = lambda c: c.replace(" ", "_").replace("-", "_") + "_pct"
with open(f"{here}/quick-NA-3-ensemble-floors.csv", "w") as f:
    f.write("N,reading,replica_groups,reference_cpu_s,floor_cpu_s_replicas,floor_cpu_s_split,"
            + ",".join(name(c) for c in cols)
            + ",max_floor_pct,max_floor_split_pct,self_adaption_free_mean_edges_pct,self_adaption_1step_mean_edges_pct"
            + ",self_adaption_free_mean_of_edges_pct,self_adaption_1step_mean_of_edges_pct\n")
    for n in sizes:
        j = json.load(open(f"{out}/v-N{n}.json"))
        for reading in ("circle", "cumulative"):
            m, er = j["mean_er_" + reading], j["er_" + reading]
            mx = max(er["floor"]) if "floor" in er else float("nan")
            mxs = max(er["floor-split"]) if "floor-split" in er else float("nan")
            me = json.load(open(f"{out}/v-edges-N{n}.json"))["mean_er_" + reading]
            mo = json.load(open(f"{out}/v-moe-N{n}.json"))["mean_er_" + reading]
            f.write(f"{n},{reading},{j.get('floor_replicas', 0)},{n * cpu_run:.0f},{2 * n * cpu_run:.0f},"
                    f"{n * cpu_run if n >= 2 else float('nan'):.0f},"
                    + ",".join(f"{100 * m[c]:.1f}" if c in m and m[c] is not None else "nan" for c in cols)
                    + f",{100 * mx:.1f},{100 * mxs:.1f},{100 * me['self-adaption free']:.1f},"
                    f"{100 * me['self-adaption 1step']:.1f},{100 * mo['self-adaption free']:.1f},"
                    f"{100 * mo['self-adaption 1step']:.1f}\n")
with open(f"{here}/quick-NA-3-ensemble-circles.csv", "w") as f:
    f.write("N,reading,circle," + ",".join(name(c) for c in cols)
            + ",apparent_volume_ratio,flags_self_adaption_free,flags_self_adaption_1step"
            + ",self_adaption_free_mean_edges_pct,self_adaption_1step_mean_edges_pct"
            + ",self_adaption_free_mean_of_edges_pct,self_adaption_1step_mean_of_edges_pct\n")
    for n in sizes:
        j = json.load(open(f"{out}/v-N{n}.json"))
        je = json.load(open(f"{out}/v-edges-N{n}.json"))
        jo = json.load(open(f"{out}/v-moe-N{n}.json"))
        for reading in ("circle", "cumulative"):
            er = j["er_" + reading]
            ee = je["er_" + reading]
            eo = jo["er_" + reading]
            for k in range(j["circles"]):
                vals = [er[c][k] if c in er and er[c][k] is not None else float("nan") for c in cols]
                f.write(f"{n},{reading},{k + 1}," + ",".join(f"{100 * x:.1f}" for x in vals)
                        + f",{j['apparent_volume_ratio'][k]:.3f},{j['flags_free']['self-adaption'][k]},"
                        f"{j['flags_one_step']['self-adaption'][k]},{100 * ee['self-adaption free'][k]:.1f},"
                        f"{100 * ee['self-adaption 1step'][k]:.1f},{100 * eo['self-adaption free'][k]:.1f},"
                        f"{100 * eo['self-adaption 1step'][k]:.1f}\n")
PY
echo "study written to $out; summaries in $here"
