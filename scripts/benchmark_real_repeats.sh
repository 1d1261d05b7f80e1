#!/usr/bin/env bash
# scripts/benchmark_real.sh run several times from scratch, and how far its
# cells move from one run to the next. colmap's verified matches do not come
# out the same twice (the same keypoints of fountain-P11 gave 121,801 and
# 121,961 verified matches), and on a few query frames that alone moves a
# median by as much as the methods differ (docs/benchmark.md section 4,
# session 34). Each run makes its own features, matches and reference.
#
# OUTPUT/run_K/ is run K's benchmark_real.sh output (K = 1..N). For every
# sequence and sampling (all query frames; 1 in 2 and 1 in 3, every phase),
# OUTPUT/repeats.md has ours' median position error over the runs (least /
# median / greatest), the best baseline's (the lowest median of the other
# methods in each run), in how many runs ours' median is at most the best
# baseline's, on how many frames (over the runs) ours is closer to the truth
# than that run's best baseline, in how many runs ours registers at least as
# many frames as every baseline, and the chance of the cell over the runs
# (least / median / greatest): in each run's report, the share of bootstrap
# resamples of the frames in which ours' median is at most every baseline's
# (evaluate_trajectory's paired comparison). The table is printed too.
#
# Resumable: a run that completed (OUTPUT/run_K/complete) is kept; one that
# was interrupted goes on with benchmark_real.sh --reuse 1 (the steps it
# completed, its own matches among them, are kept). OUTPUT/options.txt
# records the benchmark options; OUTPUT with runs made with others is refused.
#
# Usage: scripts/benchmark_real_repeats.sh DATA_DIR [--repeats N]
#          [--output_path DIR] [benchmark_real.sh options but --reuse]
# Defaults: 3 runs, --output_path ./benchmark_real_repeats. Exit status: 0
# done, 1 a run failed (its log's end is printed), 2 bad arguments (the
# benchmark's too).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
fail() { echo "benchmark_real_repeats.sh: $*" >&2; exit 2; }
if [[ $# -lt 1 || "$1" == "-h" || "$1" == "--help" ]]; then usage; exit 0; fi
[[ -d "$1" ]] || fail "DATA_DIR '$1' is not a folder (see -h)"
data_dir="$(cd "$1" && pwd)"
shift
repeats=3
output="$PWD/benchmark_real_repeats"
passed=()
while [[ $# -gt 0 ]]; do
  [[ $# -ge 2 ]] || fail "$1 needs a value (see -h)"
  case "$1" in
    --repeats) repeats="$2"; shift 2 ;;
    --output_path) output="$2"; shift 2 ;;
    --reuse) fail "--reuse is not for repeats: each run makes its own matches" ;;
    --*) passed+=("$1" "$2"); shift 2 ;;
    *) fail "unexpected argument '$1' (see -h)" ;;
  esac
done
[[ "$repeats" =~ ^[1-9][0-9]*$ ]] || fail "--repeats '$repeats' is not a positive whole number"
mkdir -p "$output"
output="$(cd "$output" && pwd)"
options="data: $data_dir; options: ${passed[*]:-}"
if compgen -G "$output/run_*/" > /dev/null && [[ -f "$output/options.txt" ]] &&
   [[ "$(cat "$output/options.txt")" != "$options" ]]; then
  fail "$output holds runs made with other options ($(cat "$output/options.txt")); remove it or choose another --output_path"
fi
echo "$options" > "$output/options.txt"

for ((k = 1; k <= repeats; ++k)); do
  run="$output/run_$k"
  if [[ -f "$run/complete" ]]; then
    echo "benchmark_real_repeats.sh: run $k of $repeats completed before; kept"
    continue
  fi
  echo "benchmark_real_repeats.sh: run $k of $repeats ..."
  status=0
  "$root/scripts/benchmark_real.sh" "$data_dir" --output_path "$run" --reuse 1 \
    "${passed[@]}" > "$output/run_$k.log" 2>&1 || status=$?
  if [[ $status -ne 0 ]]; then
    echo "benchmark_real_repeats.sh: run $k failed; end of $output/run_$k.log:" >&2
    tail -n 20 "$output/run_$k.log" >&2
    # Bad benchmark options (status 2) leave nothing to resume.
    [[ $status -eq 2 ]] && rm -rf "$run"
    exit $((status == 2 ? 2 : 1))
  fi
  touch "$run/complete"
done

# "label|registered|median" a line for the rows of report.md $1's results
# table (the median '-' where a method registered nothing).
results_of() {
  awk -F'|' '
    /^## / { in_results = ($0 == "## Results"); next }
    in_results && /^\| / && $2 !~ /Method/ && $2 !~ /^ *-+ *$/ {
      label = $2; gsub(/^ +| +$/, "", label)
      registered = $3; sub(/^ */, "", registered); sub(/ .*/, "", registered)
      median = $5; gsub(/ /, "", median)
      print label "|" registered "|" median
    }' "$1"
}

# "closer compared" for errors.csv $1: the frames that ours and the method
# labelled $2 registered (with truth), and how many of them ours has closer
# to the truth. A label may hold commas: it is every field before the seven
# that follow it (as benchmark_real.sh's common_medians reads the file).
closer_of() {
  awk -F, -v best="$2" 'NR > 1 {
      label = $1
      for (i = 2; i <= NF - 7; ++i) label = label "," $i
      gsub(/^"|"$/, "", label)
      # image_name, has_truth, registered, position_error_mm
      if ($(NF - 4) != 1 || $(NF - 3) != 1) next
      if (label ~ /^Ours/) ours[$(NF - 5)] = $(NF - 1)
      else if (label == best) other[$(NF - 5)] = $(NF - 1)
    }
    END {
      for (name in ours) if (name in other) { ++compared; if (ours[name] + 0 < other[name] + 0) ++closer }
      printf "%d %d\n", closer, compared
    }' "$1"
}

# "ours_median best_median best_label ours_at_most_best registers_as_many
# closer compared chance" for report.md $1 (ours: the row whose label starts
# with "Ours"; closer and compared: closer_of the best baseline; chance: the
# paired comparison's share of bootstrap resamples with ours' median at most
# every other method's, percent, or '-').
cell_of() {
  local cell
  cell=$(results_of "$1" | awk -F'|' '
    $1 ~ /^Ours/ { ours = $3; ours_registered = $2; next }
    {
      if ($2 + 0 > most_registered) most_registered = $2 + 0
      if ($3 != "-" && (best == "" || $3 + 0 < best + 0)) { best = $3; best_label = $1 }
    }
    END {
      if (ours == "") exit 1
      gsub(/ /, "~", best_label)
      at_most = (ours != "-" && (best == "" || ours + 0 <= best + 0)) ? 1 : 0
      printf "%s %s %s %d %d\n", ours, (best == "" ? "-" : best), (best_label == "" ? "-" : best_label),
             at_most, (ours_registered + 0 >= most_registered) ? 1 : 0
    }') || return 1
  local chance
  chance=$(awk -F'|' '$2 == " every other estimate " { v = $6; gsub(/[ %]/, "", v); print v; exit }' "$1")
  echo "$cell $(closer_of "$(dirname "$1")/errors.csv" "$(awk '{ print $3 }' <<< "$cell" | tr '~' ' ')") ${chance:--}"
}

# "least / median / greatest" of the numbers on stdin ('-' are left out),
# each written with the printf format $1 (default %.2f).
spread() {
  grep -v '^-$' | sort -g | awk -v f="${1:-%.2f}" '{ v[NR] = $1 }
    END {
      if (NR == 0) { print "-"; exit }
      m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2
      printf f " / " f " / " f "\n", v[1], m, v[NR]
    }'
}

summary="$output/repeats.md.tmp-$$"
{
  echo "# scripts/benchmark_real.sh, $repeats runs from scratch"
  echo
  if [[ ${#passed[@]} -gt 0 ]]; then
    echo "Data: \`$data_dir\`; benchmark options: \`${passed[*]}\`."
  else
    echo "Data: \`$data_dir\`; benchmark options: none (the defaults)."
  fi
  echo "Median position errors in mm over each run's evaluated frames: least / median / greatest over the runs."
  echo "Best baseline: in each run the lowest median of the other methods (the methods that gave it, and how often)."
  echo "Frames closer: over the runs, the frames both ours and that run's best baseline registered, and on how many ours' error is lower."
  echo "Chance of the cell: in each run's report (evaluate_trajectory's paired comparison), the share of bootstrap resamples of the frames in which ours' median is at most every baseline's; least / median / greatest over the runs."
  echo
  echo "| sequence | sampling | frames | ours | best baseline | ours at most the best baseline | frames ours has closer than the best baseline | ours registers at least as many | chance of the cell |"
  echo "|---|---|---:|---|---|---:|---:|---:|---:|"
  for sequence_dir in "$output"/run_1/*/; do
    sequence="$(basename "$sequence_dir")"
    [[ -f "$sequence_dir/report/report.md" ]] || continue
    for kind in report:all report_phases_2:"1 in 2, every phase" report_phases_3:"1 in 3, every phase"; do
      folder="${kind%%:*}"
      cells=""
      for ((k = 1; k <= repeats; ++k)); do
        report="$output/run_$k/$sequence/$folder/report.md"
        [[ -f "$report" ]] || continue
        if ! cell=$(cell_of "$report"); then
          echo "benchmark_real_repeats.sh: $report has no row for ours" >&2
          exit 1
        fi
        cells+="$cell"$'\n'
      done
      [[ -n "$cells" ]] || continue
      frames=$(sed -n 's/^- Evaluated frames: \([0-9]*\).*/\1/p' "$sequence_dir/$folder/report.md")
      num_runs=$(grep -c . <<< "$cells")
      ours=$(awk 'NF { print $1 }' <<< "$cells" | spread)
      best=$(awk 'NF { print $2 }' <<< "$cells" | spread)
      best_by=$(awk 'NF && $3 != "-" { n[$3]++ } END { for (l in n) printf "%s%s: %d", (s++ ? ", " : ""), l, n[l] }' <<< "$cells" | tr '~' ' ')
      at_most=$(awk 'NF { s += $4 } END { print s + 0 }' <<< "$cells")
      as_many=$(awk 'NF { s += $5 } END { print s + 0 }' <<< "$cells")
      closer=$(awk 'NF { c += $6; n += $7 } END { printf "%d of %d", c, n }' <<< "$cells")
      chance=$(awk 'NF { print $8 }' <<< "$cells" | spread "%.1f%%")
      echo "| $sequence | ${kind#*:} | ${frames:--} | $ours | $best ($best_by) | $at_most of $num_runs | $closer | $as_many of $num_runs | $chance |"
    done
  done
} > "$summary"
mv "$summary" "$output/repeats.md"
cat "$output/repeats.md"
