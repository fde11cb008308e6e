#!/usr/bin/env bash
# What the one-step self-adaption error is made of (docs/growth-model.md, "What stands in the way"): against
# the reference of the ensemble study (the mean of the 26 quick NA-3 runs, seeds 103-128, in $ENS/dem, made
# by run_ensemble_study.sh), the model is run again with parts of its input replaced by the reference's own
# measurement, one at a time and together:
#   lawheight  the flank angles of circle k: the refitted laws at the reference's own packing height (the
#           mean over the 26 runs) instead of at the model's;
#   angles  the flank angles of circle k: the mean over the 26 runs of each run's measured phi_in and phi_out
#           after circle k (angles.prescribed_phi_*_deg) instead of the refitted laws at the model's height;
#   edges   the landing radii: the mean over the 26 runs of each run's 3 % walk edges (dem_edge_average =
#           "edges") instead of seed 103's;
#   volume  the volume stacked in circle k: the reference's own stock-line increment (its apparent volume;
#           charging.volume_factor) instead of m_k / rho.
# Each variant is grown (free run) and validated (one-step and free run, both readings of V, split floor);
# then a grid of angle pairs gives the best one-step Er any angles reach in the model's heap shape.
# Writes quick-NA-3-decomposition.csv (means) and quick-NA-3-decomposition-circles.csv next to this script.
# Usage: ENS=DIR OUT=DIR bash docs/data/validation/run_decomposition.sh [build/release/stockline]
set -euo pipefail
src="$(cd "$(dirname "$0")/../../.." && pwd)"
bin=$(realpath "${1:-$src/build/release/stockline}")
ens=${ENS:?ENS: the folder of run_ensemble_study.sh (its dem/ runs)}
out=${OUT:-/tmp/stockline-decomposition}
here="$src/docs/data/validation"
. "$here/common.sh"
mkdir -p "$out"
fit_seeds=(101 102)
pool=($(seq 103 128))
refit_laws "$ens/dem" "${fit_seeds[@]}"
ref=()
for s in "${pool[@]}"; do ref+=("$ens/dem/s$s.h5"); done
others=""
for s in "${pool[@]:1}"; do others+="${others:+, }\"$ens/dem/s$s.h5\""; done
growth_cfg "$ens/dem/s${pool[0]}.h5" > "$out/growth-base.toml"
growth_cfg "$ens/dem/s${pool[0]}.h5" "$others" edges > "$out/growth-edges.toml"
# The base model and its validation give the reference's apparent volume per circle.
"$bin" growth "$out/growth-base.toml" -q --out "$out/model-base.h5" > /dev/null
"$bin" validate "$out/model-base.h5" "${ref[@]}" --split-floor --out "$out/v-base.h5" --json \
  > "$out/v-base.json" 2> "$out/v-base.txt"
# The oracle inputs as --set values.
python3 - "$ens/dem" "$out" "$hmin" "${pool[@]}" <<'PY'
import json, math, subprocess, sys
d, out, hmin, seeds = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4:]
def mean(xs):
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return sum(xs) / len(xs) if xs else -1.0
runs = [json.load(open(f"{d}/s{s}.json"))["circles"] for s in seeds]
n = min(len(r) for r in runs)
phi_in = [mean([r[k]["phi_in_deg"] for r in runs]) for k in range(n)]
phi_out = [mean([r[k]["phi_out_deg"] for r in runs]) for k in range(n)]
def h5(path, name):
    t = subprocess.run(["h5dump", "-y", "-w", "0", "-d", name, path], capture_output=True, text=True).stdout
    body = t[t.index("DATA {") + 6:t.index("}", t.index("DATA {"))]
    return [float(x) for x in body.replace("\n", " ").split(",") if x.strip()]
apparent = h5(f"{out}/v-base.h5", "/apparent_volume")
mass = [h5(f"{out}/model-base.h5", f"/models/self-adaption/circles/{k + 1:03d}/mass_charged")[0] for k in range(n)]
rho = float(subprocess.run(["h5dump", "-a", "/bulk_density_kg_per_m3", f"{out}/model-base.h5"],
                           capture_output=True, text=True).stdout.split("(0):")[1].split()[0])
factor = [apparent[k] / (mass[k] / rho) for k in range(n)]
lst = lambda v: "[" + ",".join(f"{x:.6g}" for x in v) + "]"
open(f"{out}/oracle-angles.sets", "w").write(
    f"angles.prescribed_phi_in_deg={lst(phi_in)}\nangles.prescribed_phi_out_deg={lst(phi_out)}\n")
open(f"{out}/oracle-volume.sets", "w").write(f"charging.volume_factor={lst(factor)}\n")
# The refitted laws evaluated at the reference's own packing height (the mean over the runs, law scale 15 x,
# held below hmin, clamped at the vertex): the laws' fit without the model's height.
import tomllib
law = tomllib.load(open(f"{out}/laws.toml", "rb"))["cases"][0]
def angle(a, b, h):
    v = -b / (2 * a) if a < 0 < b else math.inf
    h = min(max(h, 0.0), v)
    return min(max(a * h * h + b * h, 0.0), 90.0)
h = [max(15 * mean([r[k]["packing_height_m"] for r in runs]), hmin) for k in range(n)]
open(f"{out}/oracle-lawheight.sets", "w").write(
    f"angles.prescribed_phi_in_deg={lst([angle(law['a_in'], law['b_in'], x) for x in h])}\n"
    f"angles.prescribed_phi_out_deg={lst([angle(law['a_out'], law['b_out'], x) for x in h])}\n")
PY
variants=(base lawheight angles edges volume angles+edges angles+volume edges+volume angles+edges+volume)
for v in "${variants[@]}"; do
  cfg="$out/growth-base.toml"
  [[ $v == *edges* ]] && cfg="$out/growth-edges.toml"
  sets=()
  for part in lawheight angles volume; do
    if [[ $v == *$part* ]]; then
      while read -r line; do sets+=(--set "$line"); done < "$out/oracle-$part.sets"
    fi
  done
  tag=${v//+/-}
  "$bin" growth "$cfg" "${sets[@]}" -q --out "$out/model-$tag.h5" > /dev/null
  "$bin" validate "$out/model-$tag.h5" "${ref[@]}" --split-floor --out "$out/v-$tag.h5" --json \
    > "$out/v-$tag.json" 2> "$out/v-$tag.txt"
done
python3 - "$out" "$here" "${variants[@]}" <<'PY'
import json, sys
out, here, variants = sys.argv[1], sys.argv[2], sys.argv[3:]
cols = ["self-adaption 1step", "self-adaption free"]
with open(f"{here}/quick-NA-3-decomposition.csv", "w") as f, \
        open(f"{here}/quick-NA-3-decomposition-circles.csv", "w") as g:
    f.write("oracle,reading,self_adaption_1step_pct,self_adaption_free_pct,max_1step_pct,floor_split_pct,"
            "do_nothing_pct\n")
    g.write("oracle,reading,circle,self_adaption_1step_pct,self_adaption_free_pct,flags_1step\n")
    for v in variants:
        j = json.load(open(f"{out}/v-{v.replace('+', '-')}.json"))
        for r in ("circle", "cumulative"):
            m, er = j["mean_er_" + r], j["er_" + r]
            f.write(f"{v},{r},{100 * m[cols[0]]:.1f},{100 * m[cols[1]]:.1f},{100 * max(er[cols[0]]):.1f},"
                    f"{100 * m['floor-split']:.1f},{100 * m['do-nothing']:.1f}\n")
            for k in range(j["circles"]):
                g.write(f"{v},{r},{k + 1},{100 * er[cols[0]][k]:.1f},{100 * er[cols[1]][k]:.1f},"
                        f"{j['flags_one_step']['self-adaption'][k]}\n")
PY
# The best any angles could do in this heap shape: the edges and volume oracles, and every circle's flank
# angles set to one pair of a grid (phi_in 0-60 deg, phi_out 0-50 deg, 5 deg steps; one-step validate only:
# circle k's one-step heap depends on circle k's angles alone), the smallest Er per circle over the grid.
rows=()
for ai in $(seq 0 5 60); do
  for ao in $(seq 0 5 50); do
    li=$(python3 -c "print('[' + ','.join(['$ai'] * 12) + ']')")
    lo=$(python3 -c "print('[' + ','.join(['$ao'] * 12) + ']')")
    "$bin" validate "$out/model-edges-volume.h5" "${ref[@]}" --mode one-step \
      --set "angles.prescribed_phi_in_deg=$li" --set "angles.prescribed_phi_out_deg=$lo" \
      --out "$out/grid.h5" --json 2> /dev/null > "$out/grid-$ai-$ao.json"
  done
done
python3 - "$out" "$here" <<'PY'
import glob, json, os, sys
out, here = sys.argv[1], sys.argv[2]
best = {}
for f in glob.glob(f"{out}/grid-*-*.json"):
    ai, ao = (int(x) for x in os.path.basename(f)[5:-5].split("-"))
    j = json.load(open(f))
    for r in ("circle", "cumulative"):
        for k, e in enumerate(j["er_" + r]["self-adaption 1step"]):
            if e is not None and (best.get((r, k)) is None or e < best[(r, k)][0]):
                best[(r, k)] = (e, ai, ao)
n = max(k for _, k in best) + 1
with open(f"{here}/quick-NA-3-decomposition.csv", "a") as f:
    for r in ("circle", "cumulative"):
        v = [best[(r, k)][0] for k in range(n)]
        f.write(f"best grid angles+edges+volume,{r},{100 * sum(v) / n:.1f},nan,{100 * max(v):.1f},nan,nan\n")
with open(f"{here}/quick-NA-3-decomposition-circles.csv", "a") as f:
    for r in ("circle", "cumulative"):
        for k in range(n):
            e, ai, ao = best[(r, k)]
            f.write(f"best grid angles+edges+volume (phi_in {ai} / phi_out {ao} deg),{r},{k + 1},{100 * e:.1f},nan,\n")
PY
cat "$here/quick-NA-3-decomposition.csv"
