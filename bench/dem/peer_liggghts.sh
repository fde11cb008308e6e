#!/usr/bin/env bash
# Heap benchmark against LIGGGHTS (docs/benchmarks-dem.md): the interface of bench/dem/peer_liggghts.py,
# which does the work (both codes interleaved in one invocation, wall and CPU time, a ratio per run).
#   bench/dem/peer_liggghts.sh [BUILD_DIR] [PARTICLES] [STEPS]
# Environment: OUT_DIR (default /tmp/stockline-peer), CORES (default "1 2"), RUNS (default 3), RESTART=FILE
# (a checkpoint from `bench_dem_heap --checkpoint-out FILE`: time the settled heap), NICE (default 10),
# LIG_ROLLING (default epsd; epsd,cdt adds LIGGGHTS' whitelisted cdt rolling model to every pair).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
if ! command -v liggghts >/dev/null; then
  apt-get install -y --no-install-recommends liggghts
fi
CORES=${CORES:-1 2}
args=(--build "${1:-build/release}" --particles "${2:-20000}" --steps "${3:-60000}" --runs "${RUNS:-3}"
  --cores "${CORES// /,}" --out "${OUT_DIR:-/tmp/stockline-peer}" --nice "${NICE:-10}"
  --lig-rolling "${LIG_ROLLING:-epsd}")
if [ -n "${RESTART:-}" ]; then args+=(--restart "$RESTART"); fi
exec /usr/bin/python3 "$HERE/peer_liggghts.py" "${args[@]}"
