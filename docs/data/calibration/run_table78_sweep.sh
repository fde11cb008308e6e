#!/usr/bin/env bash
# The quick Table 7-8 sweep of docs/calibration.md ("The seed's Section 3 from our own DEM"): the 17 cases of
# configs/cases/all-quick.toml (the seed's Tables 7-8 at quick fidelity, contact parameters from the
# calibrated phi0 table), one DEM run each (the case config's own seed; one thread, nice 10, one at a time),
# then `stockline refit` of all 17 results: per-case laws (Eq. 9), the coefficient surfaces in the form of
# Eq. 10-13 and with linear trends in phi0, theta_ch and the stock-line depth, beside the seed's Table 9 and
# Eq. 10-13 (configs/published/wu2024.toml), and the packing-height trends.
# Writes the CSV summaries next to this script, everything else into $OUT.
# Usage: bash docs/data/calibration/run_table78_sweep.sh [build/release/stockline]
#   NA3_RUN=FILE: take case NA-3 from an existing run of configs/cases/quick/NA-3.toml at its own seed (103)
#   instead of running it again (the ensemble study's seed-103 run is that run).
#   ENS_DIR=DIR: also refit every NA-3 run in DIR (s*.h5: the ensemble study's seeds) on its own, for the
#   seed-to-seed scatter of one case's laws and packing height (table78-quick-NA-3-seed-scatter.csv).
set -euo pipefail
src="$(cd "$(dirname "$0")/../../.." && pwd)"
bin=$(realpath "${1:-$src/build/release/stockline}")
out=${OUT:-/tmp/stockline-table78-sweep}
here="$src/docs/data/calibration"
sweep="$src/configs/cases/all-quick.toml"
mkdir -p "$out/sweep"
n=$(grep -c '^  "quick/' "$sweep")
for ((i = 0; i < n; i++)); do
  name=$(grep '^  "quick/' "$sweep" | sed -n "$((i + 1))p" | sed 's/.*quick\/\(.*\)\.toml.*/\1/')
  if [ "$name" = "NA-3" ] && [ -n "${NA3_RUN:-}" ] && [ ! -f "$out/sweep/NA-3.h5" ]; then
    cp "$NA3_RUN" "$out/sweep/NA-3.h5"
    cp "${NA3_RUN%.h5}.time" "$out/sweep/case$i.time"
    continue
  fi
  [ -f "$out/sweep/$name.h5" ] && continue
  /usr/bin/time -f "%U %S %e" -o "$out/sweep/case$i.time" nice -n 10 "$bin" study sweep "$sweep" \
    --case-index "$i" --threads 1 -q --json --out "$out/sweep" > "$out/sweep/case$i.json"
done
"$bin" refit "$out"/sweep/*.h5 --skip-nonfinite -q --json --out "$out/laws-eq10-13.toml" \
  --report "$out/refit-eq10-13.h5" > "$out/refit-eq10-13.json"
lin=()
for s in a_in b_in a_out b_out; do lin+=(--terms "$s=phi0,theta_ch,depth,1"); done
"$bin" refit "$out"/sweep/*.h5 --skip-nonfinite -q --json "${lin[@]}" --out "$out/laws-linear.toml" \
  --report "$out/refit-linear.h5" > "$out/refit-linear.json"
# Per-case summaries from the results themselves (angles and packing heights per circle, contact used, cost).
for f in "$out"/sweep/*.h5; do
  c=$(basename "$f" .h5)
  {
    for a in phi0_deg theta_ch_deg stock_line_depth_m seed bulk_density_kg_per_m3 length_scale circles_done; do
      echo "$a $(h5dump -a /$a "$f" | sed -n 's/^ *(0): //p' | head -1)"
    done
    echo "status $(h5dump -a /status "$f" | sed -n 's/^ *(0): "\(.*\)"/\1/p' | head -1)"
    echo "contact $(h5dump -d /contact/particle_particle "$f" | sed -n 's/^ *(0): //p' | head -1 | tr -d ' ')"
    for g in $(h5ls "$f/circles" | awk '{print $1}'); do
      for d in packing_height phi_in phi_out; do
        echo "circle $g $d $(h5dump -d /circles/$g/$d "$f" | sed -n 's/^ *(0): //p' | head -1)"
      done
    done
  } > "$out/sweep/$c.attrs"
done
python3 - "$out" "$here" "$src/configs/published/wu2024.toml" "$sweep" <<'PY'
import csv, json, math, re, sys, tomllib
out, here, pub_file, sweep = sys.argv[1:5]
pub = tomllib.load(open(pub_file, "rb"))
table9 = {c["name"]: c for c in pub.get("cases", [])}
names = re.findall(r'"quick/(.*?)\.toml"', open(sweep).read())
cases = {}
for i, name in enumerate(names):
    a = {"circles": {}}
    for line in open(f"{out}/sweep/{name}.attrs"):
        p = line.split()
        if p[0] == "circle":
            a["circles"].setdefault(p[1], {})[p[2]] = float(p[3])
        elif p[0] == "status":
            a["status"] = p[1] if len(p) > 1 else ""
        elif p[0] == "contact":
            a["contact"] = [float(x) for x in p[1].split(",")]
        else:
            a[p[0]] = float(p[1])
    # /usr/bin/time's last line (a failed run has "Command exited with non-zero status N" above it)
    u, s, e = (float(x) for x in open(f"{out}/sweep/case{i}.time").read().strip().splitlines()[-1].split())
    a["cpu_s"], a["wall_s"] = u + s, e
    cases[name] = a
fit = {c["name"]: c for c in json.load(open(f"{out}/refit-eq10-13.json"))["cases"]}
fmt = lambda x: "" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.6g}"
# Eq. 9 evaluated at a law-scale height h, with the vertex clamp (phi(min(h, h*)), h* = -b / 2a for a < 0 < b).
def law(a, b, h):
    if a < 0 < b:
        h = min(h, -b / (2 * a))
    return a * h * h + b * h
def surf(s, phi0, theta):
    t = {"phi0^2": phi0 * phi0, "phi0": phi0, "theta_ch": theta, "1": 1.0}
    return sum(c * t[k] for k, c in zip(s["terms"], s["coefficients"]))
ps = pub.get("surfaces", {})
with open(f"{here}/table78-quick-cases.csv", "w") as f:
    cols = ["case", "phi0_deg", "theta_ch_deg", "depth_m", "seed", "status", "cpu_s", "wall_s", "mu_r", "eta_r",
            "bulk_density_kg_per_m3", "circles", "h_last_mm", "h_last_law_m", "phi_in_last_deg",
            "phi_out_last_deg", "phi_in_max_deg", "phi_out_max_deg", "circles_to_0.5m_law", "n_in", "a_in", "se_a_in", "b_in",
            "se_b_in", "r2_in", "n_out", "a_out", "se_a_out", "b_out", "se_b_out", "r2_out",
            "paper_source", "paper_a_in", "paper_b_in", "paper_a_out", "paper_b_out", "phi_in_at_0.5m_deg",
            "paper_phi_in_at_0.5m_deg", "phi_out_at_0.5m_deg", "paper_phi_out_at_0.5m_deg"]
    w = csv.writer(f)
    w.writerow(cols)
    for name in names:
        a, r = cases[name], fit.get(name, {})
        ls = a.get("length_scale", 15.0)
        circ = [a["circles"][k] for k in sorted(a["circles"])]
        fin = [c for c in circ if math.isfinite(c.get("phi_in", float("nan")))]
        t9 = table9.get(name)
        if t9 is None and ps:  # the seed's surfaces (Eq. 10-13) where Table 9 has no row
            t9 = {k: surf(ps[k], a["phi0_deg"], a["theta_ch_deg"]) for k in ("a_in", "b_in", "a_out", "b_out")}
            t9["from"] = "surfaces"
        row = [name, a["phi0_deg"], a["theta_ch_deg"], a["stock_line_depth_m"], int(a["seed"]), a["status"], a["cpu_s"],
               a["wall_s"], a["contact"][2], a["contact"][3], a["bulk_density_kg_per_m3"], int(a["circles_done"]),
               1000 * circ[-1]["packing_height"], ls * circ[-1]["packing_height"], circ[-1]["phi_in"],
               circ[-1]["phi_out"], max(c["phi_in"] for c in fin),
               max(c["phi_out"] for c in circ if math.isfinite(c["phi_out"])),
               next((k + 1 for k, c in enumerate(circ) if ls * c["packing_height"] >= 0.5), None),
               r.get("n_in"), r.get("a_in"), r.get("se_a_in"), r.get("b_in"), r.get("se_b_in"), r.get("r2_in"),
               r.get("n_out"), r.get("a_out"), r.get("se_a_out"), r.get("b_out"), r.get("se_b_out"),
               r.get("r2_out")]
        row += [("eq10-13" if t9.get("from") == "surfaces" else "table9") if t9 else ""]
        row += [t9[k] if t9 else None for k in ("a_in", "b_in", "a_out", "b_out")]
        row += [law(r["a_in"], r["b_in"], 0.5) if r else None, law(t9["a_in"], t9["b_in"], 0.5) if t9 else None,
                law(r["a_out"], r["b_out"], 0.5) if r else None,
                law(t9["a_out"], t9["b_out"], 0.5) if t9 else None]
        w.writerow([fmt(x) if not isinstance(x, str) else x for x in row])
with open(f"{here}/table78-quick-circles.csv", "w") as f:
    w = csv.writer(f)
    w.writerow(["case", "circle", "packing_height_mm", "phi_in_deg", "phi_out_deg"])
    for name in names:
        for k, c in sorted(cases[name]["circles"].items()):
            w.writerow([name, int(k), fmt(1000 * c["packing_height"]), fmt(c["phi_in"]), fmt(c["phi_out"])])
with open(f"{here}/table78-quick-surfaces.csv", "w") as f:
    w = csv.writer(f)
    w.writerow(["form", "surface", "term", "coefficient", "stderr", "r2", "paper_coefficient"])
    for form in ("eq10-13", "linear"):
        j = json.load(open(f"{out}/refit-{form}.json"))
        for s, v in j["surfaces"].items():
            for t, c, e in zip(v["terms"], v["coefficients"], v["stderr"]):
                pc = None
                if form == "eq10-13" and s in ps and t in ps[s]["terms"]:
                    pc = ps[s]["coefficients"][ps[s]["terms"].index(t)]
                w.writerow([form, s, t, fmt(c), fmt(e), fmt(v["r2"]), fmt(pc)])

# Trends: ordinary least squares of each response on [phi0, theta_ch, depth, 1] over the cases, coefficients
# with standard errors (sigma^2 (X'X)^-1, sigma^2 = SS_res / (n - 4)); beside them the seed's trend from
# Eq. 10-13 at phi0 = 34.5 deg, theta_ch = 35 deg (the derivative; Eq. 10-13 have no depth term).
def ols(rows):
    n, p = len(rows), 4
    X = [[r[0], r[1], r[2], 1.0] for r in rows]
    y = [r[3] for r in rows]
    A = [[sum(X[k][i] * X[k][j] for k in range(n)) for j in range(p)] for i in range(p)]
    inv = [[float(i == j) for j in range(p)] for i in range(p)]
    for c in range(p):  # Gauss-Jordan with partial pivoting
        piv = max(range(c, p), key=lambda r: abs(A[r][c]))
        A[c], A[piv], inv[c], inv[piv] = A[piv], A[c], inv[piv], inv[c]
        d = A[c][c]
        A[c] = [x / d for x in A[c]]
        inv[c] = [x / d for x in inv[c]]
        for r in range(p):
            if r != c:
                f = A[r][c]
                A[r] = [x - f * z for x, z in zip(A[r], A[c])]
                inv[r] = [x - f * z for x, z in zip(inv[r], inv[c])]
    Xty = [sum(X[k][i] * y[k] for k in range(n)) for i in range(p)]
    beta = [sum(inv[i][j] * Xty[j] for j in range(p)) for i in range(p)]
    res = [y[k] - sum(X[k][i] * beta[i] for i in range(p)) for k in range(n)]
    s2 = sum(r * r for r in res) / (n - p)
    return beta, [math.sqrt(s2 * inv[i][i]) for i in range(p)], n, math.sqrt(s2)
def paper_trend(resp, term):
    if not ps or term == "depth":
        return 0.0 if ps else None
    phi0, th, h = 34.5, 35.0, 0.5
    def val(phi0, th):
        c = {k: surf(ps[k], phi0, th) for k in ("a_in", "b_in", "a_out", "b_out")}
        if resp in c:
            return c[resp]
        side = "in" if resp.startswith("phi_in") else "out"
        return c["a_" + side] * h * h + c["b_" + side] * h  # at 0.5 m (below the vertex there)
    d = 1e-3
    if term == "phi0":
        return (val(phi0 + d, th) - val(phi0 - d, th)) / (2 * d)
    return (val(phi0, th + d) - val(phi0, th - d)) / (2 * d)
rows_of = {}
for name in names:
    a, r = cases[name], fit.get(name)
    circ = [a["circles"][k] for k in sorted(a["circles"])]
    x = (a["phi0_deg"], a["theta_ch_deg"], a["stock_line_depth_m"])
    rows_of.setdefault("h_circle8_mm", []).append((*x, 1000 * circ[7]["packing_height"]))
    if len(circ) >= 12:
        rows_of.setdefault("h_circle12_mm", []).append((*x, 1000 * circ[11]["packing_height"]))
    if r:
        rows_of.setdefault("a_in", []).append((*x, r["a_in"]))
        rows_of.setdefault("b_in", []).append((*x, r["b_in"]))
        rows_of.setdefault("phi_in_at_0.5m_deg", []).append((*x, law(r["a_in"], r["b_in"], 0.5)))
        if r["n_out"] >= 8:  # an outer law from fewer circles (the 45 deg chute) is left out
            rows_of.setdefault("a_out", []).append((*x, r["a_out"]))
            rows_of.setdefault("b_out", []).append((*x, r["b_out"]))
            rows_of.setdefault("phi_out_at_0.5m_deg", []).append((*x, law(r["a_out"], r["b_out"], 0.5)))
with open(f"{here}/table78-quick-trends.csv", "w") as f:
    w = csv.writer(f)
    w.writerow(["response", "term", "coefficient", "stderr", "cases", "residual_sd", "paper_trend"])
    for resp, rows in rows_of.items():
        beta, se, n, sd = ols(rows)
        for t, b, e in zip(("phi0", "theta_ch", "depth", "1"), beta, se):
            pt = paper_trend(resp, t) if t != "1" and not resp.startswith("h_") else None
            w.writerow([resp, t, fmt(b), fmt(e), n, fmt(sd), fmt(pt)])
PY
if [ -n "${ENS_DIR:-}" ]; then
  mkdir -p "$out/seed-refits"
  : > "$out/seed-refits/list.txt"
  for f in "$ENS_DIR"/s*.h5; do
    b=$(basename "$f" .h5)
    "$bin" refit "$f" --skip-nonfinite --surfaces off -q --json --out "$out/seed-refits/$b.toml" \
      --report "$out/seed-refits/$b.h5" > "$out/seed-refits/$b.json"
    h=$(h5dump -d /circles/012/packing_height "$f" | sed -n 's/^ *(0): //p' | head -1)
    echo "$b $h" >> "$out/seed-refits/list.txt"
  done
  python3 - "$out/seed-refits" "$here" <<'PY'
import json, math, sys
d, here = sys.argv[1:3]
def law(a, b, h):
    if a < 0 < b:
        h = min(h, -b / (2 * a))
    return a * h * h + b * h
rows = []
for line in open(f"{d}/list.txt"):
    name, h = line.split()
    c = json.load(open(f"{d}/{name}.json"))["cases"][0]
    rows.append({"seed": name[1:], "h_circle12_mm": 1000 * float(h), "a_in": c["a_in"], "b_in": c["b_in"],
                 "a_out": c["a_out"], "b_out": c["b_out"], "n_out": c["n_out"],
                 "phi_in_at_0.5m_deg": law(c["a_in"], c["b_in"], 0.5),
                 "phi_out_at_0.5m_deg": law(c["a_out"], c["b_out"], 0.5)})
keys = ["h_circle12_mm", "a_in", "b_in", "a_out", "b_out", "phi_in_at_0.5m_deg", "phi_out_at_0.5m_deg"]
with open(f"{here}/table78-quick-NA-3-seed-scatter.csv", "w") as f:
    f.write("seed," + ",".join(keys) + ",n_out\n")
    for r in rows:
        f.write(r["seed"] + "," + ",".join(f"{r[k]:.6g}" for k in keys) + f",{r['n_out']}\n")
    n = len(rows)
    for stat in ("mean", "sd"):
        vals = []
        for k in keys:
            m = sum(r[k] for r in rows) / n
            vals.append(m if stat == "mean" else math.sqrt(sum((r[k] - m) ** 2 for r in rows) / (n - 1)))
        f.write(stat + "," + ",".join(f"{v:.6g}" for v in vals) + ",\n")
PY
fi
echo "sweep written to $out; summaries in $here"
