#!/usr/bin/env bash
# Builds (Release) and runs the core Google Benchmarks and prints each median
# time next to its target.
#
# Benchmarks (executables under BUILD_DIR/test/<layer>/, never run by ctest):
#   estimators_p3p_benchmark            BM_P3P: one Lambda Twist solve
#   estimators_absolute_pose_benchmark  BM_LoRansacPose1000: LO-RANSAC pose on
#                                       1000 correspondences, 50% outliers
#                                       (plus EstimateAbsolutePose end to end
#                                       and the Ceres refinement, untargeted)
# Targets are checked on the median CPU time, which the load of a shared
# machine inflates less than the wall time; both are printed.
#
# Usage: scripts/benchmark_core.sh [--build_dir DIR] [--repetitions N]
#          [--filter REGEX] [--no_build]
# Exit status: 0 if every targeted benchmark meets its target, 1 otherwise.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="$root/build"
repetitions=5
filter="."
build=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build_dir) build_dir="$2"; shift 2 ;;
    --repetitions) repetitions="$2"; shift 2 ;;
    --filter) filter="$2"; shift 2 ;;
    --no_build) build=0; shift ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "benchmark_core.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done

# layer/executable of each benchmark binary.
benchmarks=(
  estimators/estimators_p3p_benchmark
  estimators/estimators_absolute_pose_benchmark
)
# benchmark name, target, unit (the unit the benchmark reports in).
targets=(
  "BM_P3P 2 us"
  "BM_LoRansacPose1000 5 ms"
)

if [[ "$build" == 1 ]]; then
  cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null
  build_targets=()
  for benchmark in "${benchmarks[@]}"; do build_targets+=("${benchmark#*/}"); done
  cmake --build "$build_dir" --parallel "$(nproc)" --target "${build_targets[@]}"
fi

results="$(mktemp)"
trap 'rm -f "$results"' EXIT
for benchmark in "${benchmarks[@]}"; do
  executable="$build_dir/test/$benchmark"
  if [[ ! -x "$executable" ]]; then
    echo "benchmark_core.sh: $executable missing (is Google Benchmark installed?)" >&2
    exit 1
  fi
  echo "== ${benchmark#*/}"
  "$executable" --benchmark_repetitions="$repetitions" \
    --benchmark_report_aggregates_only=true --benchmark_filter="$filter" \
    | tee -a "$results"
done

echo
echo "== Summary (median over $repetitions repetitions; $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))"
printf '%-32s %12s %12s %10s  %s\n' benchmark wall cpu target result
status=0
for entry in "${targets[@]}"; do
  read -r name target unit <<< "$entry"
  line="$(grep -E "^${name}_median " "$results" || true)"
  if [[ -z "$line" ]]; then
    printf '%-32s %12s %12s %10s  %s\n' "$name" - - "$target $unit" "not run"
    continue
  fi
  read -r _ wall wall_unit cpu cpu_unit _ <<< "$line"
  if [[ "$cpu_unit" != "$unit" ]]; then
    echo "benchmark_core.sh: $name reports $cpu_unit, expected $unit" >&2
    exit 1
  fi
  if awk -v cpu="$cpu" -v target="$target" 'BEGIN { exit !(cpu < target) }'; then
    result=PASS
  else
    result=FAIL
    status=1
  fi
  printf '%-32s %12s %12s %10s  %s\n' "$name" "$wall $wall_unit" "$cpu $cpu_unit" \
    "< $target $unit" "$result"
done
exit "$status"
