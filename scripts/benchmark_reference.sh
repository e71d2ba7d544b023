#!/usr/bin/env bash
# Real-time factor of the reference loop for the 500 s flight on one core, with the cost
# split (plant, guidance, observers, controllers). A benchmark, not a test.
# Usage: scripts/benchmark_reference.sh [--scenario S] [--gains G] [--duration S] [--cpu N]
#          [--json FILE]
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
# One core means one thread too: no BLAS thread pool behind numpy.
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
exec python -m rlv_bringup.benchmark_reference "$@"
