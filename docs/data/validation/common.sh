# Shared pieces of the validation studies in this folder (sourced, not run): the DEM charging runs, the
# out-of-sample refit of the angle laws, the growth config of the studies and the per-circle summaries.
# The caller sets `bin` (the stockline binary), `src` (the repository) and `out` (the study folder).

# dem_run CONFIG DIR SEED [--set KEY=VALUE ...]: one DEM charging run into DIR/sSEED.h5 (its --json summary
# in DIR/sSEED.json, user / system / wall seconds in DIR/sSEED.time), one thread under nice 10. Skipped when
# the result is there; an interrupted run resumes from its last circle (RESULT.resume/, docs/scenes.md).
dem_run() {
  local cfg=$1 dir=$2 s=$3
  shift 3
  [ -s "$dir/s$s.json" ] && [ -f "$dir/s$s.h5" ] && return 0
  mkdir -p "$dir"
  /usr/bin/time -f "%U %S %e" -o "$dir/s$s.time" nice -n 10 "$bin" simulate "$cfg" "$@" --threads 1 \
    --seed "$s" -q --json --out "$dir/s$s.h5" > "$dir/s$s.json"
}

# dem_costs DIR SEED...: CSV on stdout, one row per run: seed, CPU (user + system) and wall seconds, the bulk
# density, particles at the end when the summary has them, and the coke-coke mu_r and eta_r the run used.
dem_costs() {
  local dir=$1
  shift
  echo "seed,cpu_s,wall_s,bulk_density_kg_per_m3,eta_r,mu_r"
  for s in "$@"; do
    local u sy e pp
    read -r u sy e < "$dir/s$s.time"
    pp=$(h5dump -d /contact/particle_particle "$dir/s$s.h5" | sed -n 's/^ *(0): //p' | head -1)
    python3 - "$dir/s$s.json" "$s" "$u" "$sy" "$e" "$pp" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
pp = [float(x) for x in sys.argv[6].split(",")]
print(f"{sys.argv[2]},{float(sys.argv[3]) + float(sys.argv[4]):.1f},{float(sys.argv[5]):.1f},"
      f"{j['bulk_density_kg_per_m3']:.1f},{pp[3]:g},{pp[2]:g}")
PY
  done
}

# refit_laws DIR SEED...: the angle laws refitted on the given runs pooled (heights at the law scale, 15 x
# the model's) into $out/laws.toml; sets `hmin`, the smallest law-scale height where both flanks were fitted
# (the models hold the laws there below it).
refit_laws() {
  local dir=$1
  shift
  python3 - "$dir" "$@" <<'PY' > "$out/fit-points.csv"
import json, math, sys
d, seeds = sys.argv[1], sys.argv[2:]
print("case,phi0_deg,theta_ch_deg,depth_m,h_m,phi_in_deg,phi_out_deg,circle")
for s in seeds:
    j = json.load(open(f"{d}/s{s}.json"))
    for k, c in enumerate(j["circles"]):
        f = lambda v: "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.9g}"
        print(f"NA-3,34.5,35,1.8,{15 * c['packing_height_m']:.9g},{f(c['phi_in_deg'])},{f(c['phi_out_deg'])},{k + 1}")
PY
  "$bin" refit "$out/fit-points.csv" -q --out "$out/laws.toml" --report "$out/refit.h5" > /dev/null
  hmin=$(python3 -c "
import csv; print(min(float(r['h_m']) for r in csv.DictReader(open('$out/fit-points.csv')) if r['phi_in_deg'] and r['phi_out_deg']))")
}

# growth_cfg DEM [EDGE_FILES] [fraction|edges]: the studies' growth config on stdout: the demo's geometry,
# program, edges, density and initial line from the DEM run given, $out/laws.toml held below $hmin;
# EDGE_FILES (a TOML list body of quoted paths) are further runs whose edges are combined with DEM's.
growth_cfg() {
  cat <<TOML
kind = "growth"
name = "validation-study-NA-3"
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

# circles_csv VALIDATE.json [PREFIX]: every circle and the means of a `validate --json` answer, both readings
# of V, as CSV on stdout (header unless PREFIX is given; PREFIX: leading columns, e.g. "quarter,3,").
circles_csv() {
  python3 - "$1" "${2-}" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
prefix = sys.argv[2]
cols = ["floor", "floor-1step", "floor-split", "floor-split-1step", "do-nothing", "self-adaption free",
        "self-adaption 1step", "one-line free", "one-line 1step", "two-line free", "two-line 1step"]
name = lambda c: c.replace(" ", "_").replace("-", "_") + "_pct"
if not prefix:
    print("reading,circle," + ",".join(name(c) for c in cols)
          + ",apparent_volume_ratio,flags_self_adaption_free,flags_self_adaption_1step")
for reading in ("circle", "cumulative"):
    er = j["er_" + reading]
    for k in range(j["circles"]):
        vals = [er[c][k] if c in er and er[c][k] is not None else float("nan") for c in cols]
        print(f"{prefix}{reading},{k + 1}," + ",".join(f"{100 * x:.1f}" for x in vals)
              + f",{j['apparent_volume_ratio'][k]:.3f},{j['flags_free']['self-adaption'][k]},"
              f"{j['flags_one_step']['self-adaption'][k]}")
    m = j["mean_er_" + reading]
    print(f"{prefix}{reading},mean," + ",".join(f"{100 * m[c]:.1f}" if c in m and m[c] is not None else "nan"
                                                for c in cols) + ",,,")
PY
}

# dem_stage DIR SEED RESULT.h5 [TIME]: a DEM charging result made elsewhere (not by dem_run) staged as DIR/sSEED
# for the functions here: DIR/sSEED.h5 links to RESULT.h5; DIR/sSEED.json holds what they read of a `simulate
# --json` summary (the bulk density, each circle's packing height and angles), taken from the result's HDF5;
# DIR/sSEED.time the run's user / system / wall seconds from TIME: a log ending in `/usr/bin/time -v` output
# or a "%U %S %e" file as dem_run writes it (without TIME: "nan nan nan").
dem_stage() {
  local dir=$1 s=$2 h5 tf=${4:-}
  h5=$(realpath "$3")
  mkdir -p "$dir"
  ln -sfn "$h5" "$dir/s$s.h5"
  python3 - "$h5" "$s" <<'PY' > "$dir/s$s.json"
import json, subprocess, sys
h5, seed = sys.argv[1], int(sys.argv[2])
def value(obj, attr=False):
    txt = subprocess.run(["h5dump", "-m", "%.17g", "-y", "-w", "0", "-a" if attr else "-d", obj, h5],
                         check=True, capture_output=True, text=True).stdout
    return float(txt.split("DATA {", 1)[1].split("}", 1)[0].strip())
n = int(value("/circles_done", True))
circles = [{"packing_height_m": value(f"/circles/{k:03d}/packing_height"),
            "phi_in_deg": value(f"/circles/{k:03d}/phi_in"), "phi_out_deg": value(f"/circles/{k:03d}/phi_out")}
           for k in range(1, n + 1)]
print(json.dumps({"bulk_density_kg_per_m3": value("/bulk_density_kg_per_m3", True), "circles": circles,
                  "circles_done": n, "out": h5, "seed": seed}))
PY
  if [ -z "$tf" ]; then
    echo "nan nan nan" > "$dir/s$s.time"
  elif grep -q 'User time (seconds):' "$tf"; then
    awk -F': ' '/User time \(seconds\)/ {u = $2} /System time \(seconds\)/ {s = $2}
      /Elapsed \(wall clock\)/ {n = split($NF, p, ":"); e = 0; for (i = 1; i <= n; i++) e = 60 * e + p[i]}
      END {print u, s, e}' "$tf" > "$dir/s$s.time"
  else
    cp "$tf" "$dir/s$s.time"
  fi
}

# cross_validate DEMDIR OUTDIR SEED...: each seed in turn the reference, the laws refitted on the other seeds
# (out of sample), the model on the reference's program, edges, density and initial line, the floor from the
# other seeds (`validate --replica`); everything into OUTDIR/refSEED/ (v.json, v.h5, v.txt); on stdout every
# circle and the means of each reference as CSV (circles_csv with the reference seed first).
cross_validate() {
  local dem=$1 base=$2 s t first=1 out
  shift 2
  for s in "$@"; do
    local others=() reps=()
    for t in "$@"; do [ "$t" != "$s" ] && others+=("$t") && reps+=("$dem/s$t.h5"); done
    out=$base/ref$s
    mkdir -p "$out"
    refit_laws "$dem" "${others[@]}"
    growth_cfg "$dem/s$s.h5" > "$out/growth.toml"
    "$bin" growth "$out/growth.toml" -q --out "$out/model.h5" > /dev/null 2> "$out/growth.txt"
    "$bin" validate "$out/model.h5" "$dem/s$s.h5" --replica "${reps[@]}" --out "$out/v.h5" --json \
      > "$out/v.json" 2> "$out/v.txt"
    if [ $first = 1 ]; then
      circles_csv "$out/v.json" | sed "1s/^/reference_seed,/; 2,\$s/^/$s,/"
      first=0
    else
      circles_csv "$out/v.json" "$s,"
    fi
  done
}

# means_csv LABEL LABEL_VALUE:CPU_S:VALIDATE.json ...: the means of each `validate --json` answer, both readings
# of V, one row per answer and reading, as CSV on stdout: LABEL (the first column's name, e.g. N or
# reference_seed), the reading, the reference's CPU seconds, every mean Er and the largest floor and split floor.
means_csv() {
  python3 - "$@" <<'PY'
import json, sys
cols = ["floor", "floor-1step", "floor-split", "floor-split-1step", "do-nothing", "self-adaption free",
        "self-adaption 1step", "one-line free", "one-line 1step", "two-line free", "two-line 1step"]
name = lambda c: c.replace(" ", "_").replace("-", "_") + "_pct"
print(sys.argv[1] + ",reading,reference_cpu_s," + ",".join(name(c) for c in cols)
      + ",max_floor_pct,max_floor_split_pct")
for arg in sys.argv[2:]:
    label, cpu, path = arg.split(":", 2)
    j = json.load(open(path))
    for reading in ("circle", "cumulative"):
        m, er = j["mean_er_" + reading], j["er_" + reading]
        mx = lambda c: f"{100 * max(er[c]):.1f}" if c in er else "nan"
        print(f"{label},{reading},{float(cpu):.0f},"
              + ",".join(f"{100 * m[c]:.1f}" if c in m and m[c] is not None else "nan" for c in cols)
              + f",{mx('floor')},{mx('floor-split')}")
PY
}
