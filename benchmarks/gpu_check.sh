#!/usr/bin/env bash
# GPU readiness check (issue 5): one prepared script for a lent accelerator machine.
#   benchmarks/gpu_check.sh            full sizes (10^4 and 10^5 foam-block steady states, a seat grid)
#   SMOKE=1 benchmarks/gpu_check.sh    tiny sizes, runs on a CPU-only machine
# Wheels carried along: put them in $WHEELS (default ./wheels), e.g. prepared on a connected
# machine with  pip download 'jax[cuda12]' diffrax equinox optax jaxtyping numpy matplotlib \
#   xarray netCDF4 tqdm tomli-w -d wheels ; without that folder it installs from the index.
# Writes $OUT/gpu_check.json (default OUT=results).
set -euo pipefail
cd "$(dirname "$0")/.."
WHEELS="${WHEELS:-wheels}"
OUT="${OUT:-results}"
VENV="${VENV:-.gpuenv}"
python3 -m venv "$VENV"
if [ -d "$WHEELS" ]; then
  "$VENV/bin/pip" install --quiet --no-index --find-links "$WHEELS" 'jax[cuda12]' || \
    "$VENV/bin/pip" install --quiet --no-index --find-links "$WHEELS" jax
  "$VENV/bin/pip" install --quiet --no-index --find-links "$WHEELS" --no-build-isolation -e .
else
  "$VENV/bin/pip" install --quiet -e .
fi
ARGS=(--out "$OUT/gpu_check.json")
if [ "${SMOKE:-0}" = "1" ]; then ARGS+=(--smoke); fi
"$VENV/bin/python" benchmarks/gpu_check.py "${ARGS[@]}"
