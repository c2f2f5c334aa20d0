#!/usr/bin/env bash
# Steps per second of `progd train` at 1 and 2 ranks (1 thread each) and at 1 rank x 2 threads, for the small and
# interaction presets, on the built-in synthetic data; then the time of one allreduce of each preset's gradient
# size (bench_mpi_allreduce). Prints one line per run; the numbers in docs/performance.md come from it.
#   bench/mpi/scaling.sh [BUILD_DIR]     (after ./dev build; Open MPI's mpirun on PATH)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
build=${1:-build}
progd=$build/progd_reference/progd
work=$build/mpi_scaling
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1  # Open MPI refuses root without them
mpirun=(mpirun --oversubscribe --bind-to none)
rm -rf "$work"
"$progd" generate --out "$work/data" --cases 200 --seed 1 --force >/dev/null

# run NAME PRESET STEPS RANKS THREADS: trains STEPS steps of batch 8 and prints the training rate of the last step
# (samples per second since the run started, validation excluded) and the parameter count.
run() {
  local name=$1 preset=$2 steps=$3 ranks=$4 threads=$5 out="$work/$1"
  "${mpirun[@]}" -np "$ranks" "$progd" train --data "$work/data/train" --val "$work/data/val" --config "$preset" \
    --out "$out" --epochs 0 --max-steps "$steps" --batch 8 --threads "$threads" --cache none \
    >"$out.stdout" 2>"$out.stderr"
  local rate params
  rate=$(grep '"type":"step"' "$out/log.jsonl" | tail -n 1 | sed -E 's/.*"samples_per_second":([0-9.e+-]+).*/\1/')
  params=$(sed -nE 's/^ProgD \([a-z]+, ([0-9]+) parameters\).*/\1/p' "$out.stderr")
  awk -v n="$name" -v p="$preset" -v r="$ranks" -v t="$threads" -v s="$rate" -v q="$params" 'BEGIN {
    printf "%-22s preset %-11s ranks %d threads %d  %7.2f samples/s  %6.3f steps/s  (%d parameters)\n", n, p, r, t, s, s / 8, q }'
  echo "$params" >"$work/$preset.params"
}

for preset in small interaction; do
  steps=12
  [ "$preset" = interaction ] && steps=4
  run "$preset-1x1" "$preset" "$steps" 1 1
  run "$preset-2x1" "$preset" "$steps" 2 1
  run "$preset-1x2" "$preset" "$steps" 1 2
done
"${mpirun[@]}" -np 2 "$build/bench/mpi/bench_mpi_allreduce" "$(cat "$work/small.params")" "$(cat "$work/interaction.params")"
