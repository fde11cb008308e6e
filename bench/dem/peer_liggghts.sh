#!/usr/bin/env bash
# Heap benchmark against LIGGGHTS (docs/benchmarks-dem.md). Same particles (one data file written by our
# bench), same model (Hertz + Mindlin history + EPSD, limitForce on, formula damping), same dt and steps.
#   bench/dem/peer_liggghts.sh [BUILD_DIR] [PARTICLES] [STEPS]
# BUILD_DIR holds bench/dem/bench_dem_heap (default build/release). Results: a table on stdout and the
# raw logs under $OUT_DIR (default /tmp/stockline-peer). CORES (default "1 2") picks the core counts, e.g.
# CORES=2 for a long settled-heap run; the first count listed also writes the shared data file.
# RESTART=FILE (a checkpoint from `bench_dem_heap --checkpoint-out FILE`, e.g. after 120 000 steps) times the
# settled heap alone: both codes start from that state (LIGGGHTS from its positions and velocities, without
# the contact history) and run STEPS steps.
set -euo pipefail
BUILD=${1:-build/release}
N=${2:-20000}
STEPS=${3:-60000}
OUT_DIR=${OUT_DIR:-/tmp/stockline-peer}
HERE=$(cd "$(dirname "$0")" && pwd)
BENCH=$BUILD/bench/dem/bench_dem_heap
mkdir -p "$OUT_DIR"
if ! command -v liggghts >/dev/null; then
  apt-get install -y --no-install-recommends liggghts
fi
# Our runs first (the first one also writes the shared data file).
CORES=${CORES:-1 2}
FIRST=${CORES%% *}
declare -A RATE ANGLE
for T in $CORES; do
  extra=()
  if [ "$T" = "$FIRST" ]; then extra=(--write-data "$OUT_DIR/heap.data"); fi
  if [ -n "${RESTART:-}" ]; then extra+=(--restart "$RESTART"); fi
  line=$("$BENCH" --particles "$N" --steps "$STEPS" --threads "$T" --dump "$OUT_DIR/ours_$T.dump" "${extra[@]}")
  echo "ours T=$T: $line" | tee "$OUT_DIR/ours_$T.log"
  RATE[ours_$T]=$(sed -n 's/.*particle_steps_per_s=\([^ ]*\).*/\1/p' <<<"$line")
  DT=$(sed -n 's/.*dt_s=\([^ ]*\).*/\1/p' <<<"$line")
  ANGLE[ours_$T]=$(/usr/bin/python3 "$HERE/repose_angle.py" "$OUT_DIR/ours_$T.dump")
done
TOP=$(awk '/^Atoms/ {a=1} /^Velocities/ {a=0} a && NF==7 && $1+0>0 {if ($7>m) m=$7} END {print m+0.01}' "$OUT_DIR/heap.data")
sed -i "s/^-0.002 0.6 zlo zhi/-0.002 $TOP zlo zhi/; s/^-0.2 0.2 xlo xhi/-0.3 0.3 xlo xhi/; s/^-0.2 0.2 ylo yhi/-0.3 0.3 ylo yhi/" "$OUT_DIR/heap.data"
cat > "$OUT_DIR/in.heap" <<EOS
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
processors * 1 1
read_data heap.data
neighbor 0.0003 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 1.22e7 1.22e7
fix m2 all property/global poissonsRatio peratomtype 0.22 0.22
fix m3 all property/global coefficientRestitution peratomtypepair 2 0.18 0.17 0.17 0.17
fix m4 all property/global coefficientFriction peratomtypepair 2 0.57 0.50 0.50 0.50
fix m5 all property/global coefficientRollingFriction peratomtypepair 2 0.35 0.30 0.30 0.30
fix m6 all property/global coefficientRollingViscousDamping peratomtypepair 2 0.32 0.64 0.64 0.64
pair_style gran model hertz tangential history rolling_friction epsd limitForce on
pair_coeff * *
timestep $DT
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix floor all wall/gran model hertz tangential history rolling_friction epsd primitive type 2 zplane 0.0 limitForce on
fix integr all nve/sphere
thermo_modify lost ignore norm no
thermo 10000
run 1
run $((STEPS - 1))
write_dump all custom heap_liggghts_\${np}.dump id radius x y z modify sort id
EOS
for NP in $CORES; do
  (cd "$OUT_DIR" && mpirun --allow-run-as-root -np "$NP" liggghts -var np "$NP" -in in.heap > "liggghts_$NP.log" 2>&1)
  loop=$(grep "^Loop time" "$OUT_DIR/liggghts_$NP.log" | tail -1)
  secs=$(awk '{print $4}' <<<"$loop")
  RATE[lig_$NP]=$(/usr/bin/python3 -c "print($N * ($STEPS - 1) / $secs)")
  ANGLE[lig_$NP]=$(/usr/bin/python3 "$HERE/repose_angle.py" "$OUT_DIR/heap_liggghts_$NP.dump")
  echo "liggghts np=$NP: $loop"
done
echo
echo "| cores | LIGGGHTS 3.8 (particle-steps/s) | stockline (particle-steps/s) | ratio | repose LIGGGHTS | repose stockline |"
echo "|---|---|---|---|---|---|"
for C in $CORES; do
  ratio=$(/usr/bin/python3 -c "print(f'{${RATE[ours_$C]} / ${RATE[lig_$C]}:.2f}')")
  printf "| %s | %.3g | %.3g | %s | %s | %s |\n" "$C" "${RATE[lig_$C]}" "${RATE[ours_$C]}" "$ratio" \
    "$(sed 's/ foot.*//' <<<"${ANGLE[lig_$C]}")" "$(sed 's/ foot.*//' <<<"${ANGLE[ours_$C]}")"
done
echo "particles=$N steps=$STEPS dt=$DT"
