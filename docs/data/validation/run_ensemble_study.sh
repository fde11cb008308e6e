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
mkdir -p "$out/dem"
for s in "${fit_seeds[@]}" "${pool[@]}"; do
  [ -f "$out/dem/s$s.h5" ] && continue
  /usr/bin/time -f "%U %S %e" -o "$out/dem/s$s.time" nice -n 10 "$bin" simulate \
    "$src/configs/cases/quick/NA-3.toml" --threads 1 --seed "$s" -q --json --out "$out/dem/s$s.h5" \
    > "$out/dem/s$s.json"
done
# CPU cost per run (user + system seconds), wall time, density.
{
  echo "seed,cpu_s,wall_s,bulk_density_kg_per_m3,eta_r,mu_r"
  for s in "${fit_seeds[@]}" "${pool[@]}"; do
    read -r u sy e < "$out/dem/s$s.time"
    # coke-coke e, mu_s, mu_r, eta_r used by the run
    pp=$(h5dump -d /contact/particle_particle "$out/dem/s$s.h5" | sed -n 's/^ *(0): //p' | head -1)
    python3 - "$out/dem/s$s.json" "$s" "$u" "$sy" "$e" "$pp" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
pp = [float(x) for x in sys.argv[6].split(",")]
print(f"{sys.argv[2]},{float(sys.argv[3]) + float(sys.argv[4]):.1f},{float(sys.argv[5]):.1f},"
      f"{j['bulk_density_kg_per_m3']:.1f},{pp[3]:g},{pp[2]:g}")
PY
  done
} > "$here/quick-NA-3-ensemble-dem-runs.csv"
# Out-of-sample laws: one pooled case from the fit seeds (heights at the law scale, 15 x model).
python3 - "$out" "${fit_seeds[@]}" <<'PY' > "$out/fit-points.csv"
import json, math, sys
out, seeds = sys.argv[1], sys.argv[2:]
print("case,phi0_deg,theta_ch_deg,depth_m,h_m,phi_in_deg,phi_out_deg,circle")
for s in seeds:
    j = json.load(open(f"{out}/dem/s{s}.json"))
    for k, c in enumerate(j["circles"]):
        f = lambda v: "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.9g}"
        print(f"NA-3,34.5,35,1.8,{15 * c['packing_height_m']:.9g},{f(c['phi_in_deg'])},{f(c['phi_out_deg'])},{k + 1}")
PY
"$bin" refit "$out/fit-points.csv" -q --out "$out/laws.toml" --report "$out/refit.h5" > /dev/null
hmin=$(python3 -c "
import csv; print(min(float(r['h_m']) for r in csv.DictReader(open('$out/fit-points.csv')) if r['phi_in_deg'] and r['phi_out_deg']))")
growth_cfg() {  # $1: the DEM run that gives program, edges, density and initial line; $2: further edge runs;
  # $3: how they are combined (fraction or edges)
  cat <<TOML
kind = "growth"
name = "ensemble-study-NA-3"
[furnace]
throat_radius_mm = 276.5
pivot_height_mm = 150.0
stock_line_depth_mm = 120.0
[material]
bulk_density_from_dem = true
phi0_deg = 34.5
[chute]
length_mm = 259.3
speed_rpm = 8.0
friction = 0.5
entry_speed_m_per_s = 1.0
normal_load = "floor"
[trajectory]
dem_file = "$1"
dem_edge_files = [${2:-}]
dem_edge_average = "${3:-fraction}"
[angles]
law_file = "$out/laws.toml"
coefficients = "case"
case = "NA-3"
min_law_height_m = $hmin
length_scale = 15.0
[stock_line]
nodes = 500
landing_outside = "clip"
[charging]
from_dem = true
TOML
}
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
