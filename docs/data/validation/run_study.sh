#!/usr/bin/env bash
# The quick NA-3 validation study of docs/growth-model.md ("Validation that can tell"): DEM charging runs of
# configs/cases/quick/NA-3.toml with several seeds, angle laws refitted out of sample (on seeds the reference
# does not use), the growth model on the reference's program, edges and density, then `stockline validate`
# against one run (floor from the other seeds) and against an ensemble mean (floor from a second ensemble).
# Writes the summaries next to this script (per-circle CSV) and everything else into $OUT.
# Usage: bash docs/data/validation/run_study.sh [build/release/stockline]   (2 runs at a time, nice 10)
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
mkdir -p "$out/dem"
run_seed() {
  local s=$1
  [ -f "$out/dem/s$s.h5" ] && return 0
  /usr/bin/time -f "%U %S %e" -o "$out/dem/s$s.time" nice -n 10 "$bin" simulate \
    "$src/configs/cases/quick/NA-3.toml" --threads 1 --seed "$s" -q --json --out "$out/dem/s$s.h5" \
    > "$out/dem/s$s.json"
}
all=(101 102 103 104 105 106)
for ((i = 0; i < ${#all[@]}; i += 2)); do
  run_seed "${all[i]}" &
  [ $((i + 1)) -lt ${#all[@]} ] && run_seed "${all[i + 1]}" &
  wait
done
# CPU cost per run (user + system seconds) and wall time.
{
  echo "seed,cpu_s,wall_s,bulk_density_kg_per_m3"
  for s in "${all[@]}"; do
    read -r u sy e < "$out/dem/s$s.time"
    python3 - "$out/dem/s$s.json" "$s" "$u" "$sy" "$e" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
print(f"{sys.argv[2]},{float(sys.argv[3]) + float(sys.argv[4]):.1f},{float(sys.argv[5]):.1f},{j['bulk_density_kg_per_m3']:.1f}")
PY
  done
} > "$here/quick-NA-3-dem-runs.csv"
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
growth_cfg() {  # $1: the DEM run that gives program, edges, density and initial line
  cat <<TOML
kind = "growth"
name = "study-NA-3"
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
for v in single ensemble; do
  python3 - "$out/v-$v.json" <<'PY' > "$here/quick-NA-3-validation-$v.csv"
import json, sys
j = json.load(open(sys.argv[1]))
cols = ["floor", "floor-1step", "do-nothing", "self-adaption free", "self-adaption 1step", "one-line free",
        "one-line 1step", "two-line free", "two-line 1step"]
print("reading,circle," + ",".join(c.replace(" ", "_") + "_pct" for c in cols) + ",apparent_volume_ratio,flags_self_adaption_free,flags_self_adaption_1step")
for reading in ("circle", "cumulative"):
    er = j["er_" + reading]
    n = j["circles"]
    for k in range(n):
        vals = [er[c][k] if c in er and er[c][k] is not None else float("nan") for c in cols]
        print(f"{reading},{k + 1}," + ",".join(f"{100 * x:.1f}" for x in vals) +
              f",{j['apparent_volume_ratio'][k]:.3f},{j['flags_free']['self-adaption'][k]},{j['flags_one_step']['self-adaption'][k]}")
    mean = j["mean_er_" + reading]
    print(f"{reading},mean," + ",".join(f"{100 * mean[c]:.1f}" if c in mean and mean[c] is not None else "nan" for c in cols) + ",,,")
PY
done
echo "study written to $out; summaries in $here"
