#!/usr/bin/env bash
# Builds the libFuzzer harnesses of test/fuzz (clang, ASan + UBSan) and runs
# each for SECONDS on a copy of the seed corpus (test/fuzz/corpus, files real
# colmap 3.8 wrote, each behind the selector byte its harness reads). Prints
# the executions per second and the total executions of every harness; fails
# if any harness finds a crash, leak, timeout or out-of-memory (the input is
# kept as BUILD_DIR/fuzz/<harness>/crash-* etc.). Every test/fuzz/*_fuzzer.cc
# is run; one that was not built is an error.
# Usage: scripts/fuzz.sh SECONDS [BUILD_DIR]
#   BUILD_DIR defaults to build-fuzz/. An existing build folder is reused
#   (it must be a clang one); a new one is configured with clang++-14 and
#   ANCHORLOC_BUILD_TESTS=OFF. FUZZ_JOBS harnesses run at once (default:
#   the number of cores, at most 2).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [[ $# -lt 1 || ! "$1" =~ ^[0-9]+$ ]]; then
  sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
seconds="$1"
build_dir="${2:-$root/build-fuzz}"
jobs="${FUZZ_JOBS:-$(( $(nproc) < 2 ? $(nproc) : 2 ))}"

"$root/scripts/install_dependencies.sh"
if [[ -f "$build_dir/CMakeCache.txt" ]]; then
  cmake -S "$root" -B "$build_dir" -DANCHORLOC_FUZZ=ON > /dev/null
else
  CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build_dir" -G Ninja \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DANCHORLOC_FUZZ=ON -DANCHORLOC_BUILD_TESTS=OFF > /dev/null
fi
cmake --build "$build_dir" --target anchorloc_fuzzers --parallel "$(nproc)"

corpus="$root/test/fuzz/corpus"
work="$build_dir/fuzz"
rm -rf "$work"

# seed HARNESS SELECTOR FILE: the file behind one selector byte (octal).
seed() {
  mkdir -p "$work/$1/corpus"
  { printf "\\$2"; cat "$3"; } > "$work/$1/corpus/$(basename "$3")"
}
seed model_binary 000 "$corpus/model/cameras.bin"
seed model_binary 001 "$corpus/model/images.bin"
seed model_binary 002 "$corpus/model/points3D.bin"
seed model_text 000 "$corpus/model/cameras.txt"
seed model_text 001 "$corpus/model/images.txt"
seed model_text 002 "$corpus/model/points3D.txt"
seed tum_trajectory 000 "$corpus/lists/trajectory.txt"
seed tum_trajectory 001 "$corpus/lists/image_list.txt"
seed anchor_lists 000 "$corpus/lists/anchors.txt"
seed anchor_lists 001 "$corpus/lists/anchor_labels.txt"
seed anchor_lists 002 "$corpus/lists/scores.csv"
seed anchor_lists 003 "$corpus/lists/retrieval.txt"
seed anchor_lists 003 "$corpus/lists/pairs.txt"
# The state.txt of a checkpoint sequential_register wrote (no selector byte).
mkdir -p "$work/registration_state/corpus"
cp "$corpus/state/state.txt" "$work/registration_state/corpus/"
# Already in the harness's format (selector, rows, cols, ...; see its header).
mkdir -p "$work/database_blobs/corpus"
cp "$corpus"/database_blobs/* "$work/database_blobs/corpus/"

# Every harness built (test/fuzz/<name>_fuzzer.cc becomes fuzz_<name>); a
# harness source without its executable is an error, not a harness skipped.
harnesses=()
for source in "$root"/test/fuzz/*_fuzzer.cc; do
  name="$(basename "$source" _fuzzer.cc)"
  if [[ ! -x "$build_dir/test/fuzz/fuzz_$name" ]]; then
    echo "scripts/fuzz.sh: $source has no executable $build_dir/test/fuzz/fuzz_$name" \
         "(add it to test/fuzz/CMakeLists.txt with anchorloc_add_fuzzer)" >&2
    exit 1
  fi
  harnesses+=("$name")
  mkdir -p "$work/$name/corpus"  # a harness without seeds starts from nothing
done

run() {
  local name="$1" dir="$work/$1"
  # -timeout: one input may take 10 s at most; -rss_limit_mb: 2 GB.
  "$build_dir/test/fuzz/fuzz_$name" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$dir/" "$dir/corpus" > "$dir/log.txt" 2>&1
}

pids=()
failed=0
for name in "${harnesses[@]}"; do
  run "$name" &
  pids+=($!)
  if [[ ${#pids[@]} -ge $jobs ]]; then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}")
  fi
done
for pid in "${pids[@]}"; do wait "$pid" || failed=1; done

printf '%-16s %10s %14s %8s  %s\n' harness execs/s executions corpus result >&2
for name in "${harnesses[@]}"; do
  log="$work/$name/log.txt"
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  files=$(find "$work/$name/corpus" -type f | wc -l)
  result=ok
  if ls "$work/$name"/{crash,leak,timeout,oom}-* > /dev/null 2>&1 || [[ -z "$execs" ]]; then
    result="FAILED (see $log)"
    failed=1
  fi
  printf '%-16s %10s %14s %8s  %s\n' "$name" "${rate:-?}" "${execs:-?}" "$files" "$result" >&2
done
if [[ $failed -ne 0 ]]; then
  for name in "${harnesses[@]}"; do
    grep -q -E '^==[0-9]+==ERROR|^SUMMARY|deadly signal|Test unit written' "$work/$name/log.txt" &&
      { echo "---- $name:" >&2; tail -40 "$work/$name/log.txt" >&2; }
  done
  echo "scripts/fuzz.sh: FAILED" >&2
  exit 1
fi
echo "scripts/fuzz.sh: every harness ran ${seconds} s without a finding" >&2
