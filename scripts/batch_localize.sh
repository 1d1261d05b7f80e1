#!/usr/bin/env bash
# Localizes many videos against one reference: each video of MANIFEST goes
# through scripts/localize_images.sh --reference_dir REF_DIR, on this machine
# (--jobs at a time) or as one task of a Slurm job array (--slurm 1), and
# OUTPUT_PATH/summary.csv and summary.html tell how each went.
#
# MANIFEST: tab-separated, a header line, then one video a line:
#   id      a name for the video (letters, digits, '.', '_', '-'; unique)
#   path    a video file (ffmpeg decodes it) or a folder of its frames;
#           relative to the manifest's folder
#   anchors optional: an anchor list (query/NAME a line, NAME the frame's
#           file, frame_%06d.png for a video); empty or '-': the frames
#           REF_DIR/anchor_model.pt scores highest (anchor_detect predict)
#   place   optional: the place images for this video's anchors; empty or
#           '-': REF_DIR/place_images.txt
# REF_DIR: what docs/batch.md describes (reference/, database.db,
# vocab_tree.bin, anchor_model.pt, place_images.txt,
# feature_extractor_options.txt); only read.
#
# In OUTPUT_PATH: videos/ID/ (localize_images.sh's output; it exists only
# once complete), logs/ID.log, status/ID.tsv (ok or failed, wall time, the
# error), summary.csv, summary.html; slurm/ (the job's logs) with --slurm 1.
# A video that fails does not stop the others. --resume 1 continues an
# OUTPUT_PATH: finished videos are skipped, the others run again. Exit
# status: 0 when every video was localized, 2 when the summary lists one
# that failed or did not run, 1 when the batch could not start.
#
# Each video gets --num_threads threads: by default the cores over --jobs
# locally, 2 (--cpus-per-task) on Slurm. --slurm 1 submits the array
# (sbatch --array, one task a video) and the summary as a job depending on
# it (--dependency=afterany), prints their ids and returns; --wait 1 waits
# for the summary. The script, REF_DIR and OUTPUT_PATH must be on a
# filesystem the nodes share (docs/batch.md).
#
# Usage: scripts/batch_localize.sh --manifest MANIFEST --reference_dir REF_DIR
#          --output_path OUT [--jobs 1] [--num_threads T] [--resume 1]
#          [--slurm 1 [--partition P] [--time T] [--wait 1]]
#          [--frame_step K] [--query_name query] [--overlap 10] [--num_retrieved 20]
#          [--SiftExtraction.<option> V ...] [--SiftMatching.<option> V ...]
#          [--AnchorDetector.<option> V ...]
# The options of the last two lines go to localize_images.sh for every video.
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
fail() { echo "batch_localize.sh: $*" >&2; exit 1; }
self="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/$(basename "${BASH_SOURCE[0]}")"
localize="$(dirname "$self")/localize_images.sh"

# The manifest's videos: "id<TAB>path<TAB>anchors<TAB>place" lines, paths
# made absolute, '-' for an empty column. Refuses a malformed manifest.
read_manifest() {
  local manifest="$1" base
  base="$(cd "$(dirname "$manifest")" && pwd)"
  awk -F'\t' -v base="$base" -v file="$manifest" '
    function bad(why) { printf "%s:%d: %s\n", file, NR, why > "/dev/stderr"; failed = 1; exit 1 }
    function absolute(p) { return (p == "" || p == "-" || p ~ /^\//) ? (p == "" ? "-" : p) : base "/" p }
    NR == 1 { if ($1 != "id" || $2 != "path") bad("the header must start with id<TAB>path"); next }
    /^[ \t]*$/ || /^#/ { next }
    {
      if (NF < 2 || NF > 4) bad("expected 2 to 4 tab-separated columns, got " NF)
      if ($2 == "" || $2 == "-") bad("no path")
      if ($1 !~ /^[A-Za-z0-9._-]+$/) bad("id \"" $1 "\": letters, digits, . _ - only")
      if ($1 in seen) bad("id " $1 " is listed twice (first on line " seen[$1] ")")
      seen[$1] = NR
      printf "%s\t%s\t%s\t%s\n", $1, absolute($2), absolute($3), absolute($4)
      ++count
    }
    END { if (!failed && !count) { printf "%s: lists no video\n", file > "/dev/stderr"; exit 1 } }
  ' "$manifest"
}

# One video: localize_images.sh into videos/ID, its log in logs/ID.log, then
# status/ID.tsv ("status wall_s error" after a header).
run_video() {
  local out="$1" id="$2"
  local line path anchors place
  line="$(awk -F'\t' -v id="$id" '$1 == id' "$out/manifest.txt")"
  [[ -n "$line" ]] || fail "$id is not a video of $out/manifest.txt"
  IFS=$'\t' read -r id path anchors place <<< "$line"
  local options=() saved=() i
  mapfile -t saved < "$out/task_options.txt"
  # --AnchorDetector.* options are for the videos whose anchors are detected.
  for (( i = 0; i < ${#saved[@]}; i += 2 )); do
    [[ "$anchors" != "-" && "${saved[i]}" == --AnchorDetector.* ]] ||
      options+=("${saved[i]}" "${saved[i + 1]}")
  done
  if [[ -d "$path" ]]; then options+=(--query_image_path "$path"); else options+=(--video_path "$path"); fi
  if [[ "$anchors" != "-" ]]; then options+=(--anchor_list_path "$anchors"); else options+=(--anchors detected); fi
  [[ "$place" == "-" ]] || options+=(--place_image_list_path "$place")
  rm -rf "$out/videos/$id".tmp-* "$out/status/$id.tsv"
  local start status=ok error=""
  start=$(date +%s.%N)
  if ! bash "$localize" "${options[@]}" --output_path "$out/videos/$id" > "$out/logs/$id.log" 2>&1; then
    status=failed
    # The script's own message; for a failed step, the last line of its log too.
    error="$(awk '/^localize_images.sh: / && !/ done$/ && !/to run it again/ { print; exit }' "$out/logs/$id.log")"
    if [[ "$error" == *"failed; the end of"* ]]; then
      error="${error%%; the end of*}: $(grep -v '^localize_images.sh: to run it again' "$out/logs/$id.log" | tail -n 1)"
    fi
    [[ -n "$error" ]] || error="$(tail -n 1 "$out/logs/$id.log")"
    error="${error#localize_images.sh: }"
  fi
  printf 'status\twall_s\terror\n%s\t%.1f\t%s\n' "$status" \
    "$(echo "$(date +%s.%N) - $start" | bc)" "${error//$'\t'/ }" > "$out/status/$id.tsv.tmp"
  mv "$out/status/$id.tsv.tmp" "$out/status/$id.tsv"
  [[ "$status" == ok ]]
}

# summary.csv and summary.html from the manifest, the status files and each
# finished video's report and registration log: a row of each a video.
summarize() {
  local out="$1" id path anchors place
  local csv="$out/summary.csv.tmp" rows="$out/summary.rows.tmp"
  local num_videos=0 num_ok=0 num_failed=0
  echo "id,path,status,frames,registered,registered_share,anchors_listed,anchors_registered,anchors_checked,max_anchor_drift,wall_s,error" > "$csv"
  : > "$rows"
  while IFS=$'\t' read -r id path anchors place; do
    local status="not run" wall="" error="" frames="" registered="" share="" listed="" reg_anchors="" checked="" drift=""
    if [[ -f "$out/status/$id.tsv" ]]; then
      IFS=$'\t' read -r status wall error < <(sed -n 2p "$out/status/$id.tsv")
    fi
    local video="$out/videos/$id"
    if [[ -f "$video/registered/registration_log.csv" ]]; then
      frames=$(wc -l < "$video/query_images.txt")
      listed=$(wc -l < "$video/anchors.txt")
      reg_anchors=$(wc -l < "$video/augmented/anchors.txt")
      # Columns: name,registered,how,...; anchor_jump is the 12th, anchor_check the 14th.
      read -r registered checked drift < <(awk -F, 'NR > 1 { r += $2 }
        NR > 1 && $14 != "" { ++c; if ($12 != "" && $12 + 0 > d) d = $12 + 0 }
        END { printf "%d %d %s\n", r, c, c ? sprintf("%.3f", d) : "-" }' \
        "$video/registered/registration_log.csv")
      [[ "$drift" != "-" ]] || drift=""
      share=$(awk -v r="$registered" -v f="$frames" 'BEGIN { printf "%.3f", f ? r / f : 0 }')
    fi
    num_videos=$(( num_videos + 1 ))
    [[ "$status" != ok ]] || num_ok=$(( num_ok + 1 ))
    [[ "$status" != failed ]] || num_failed=$(( num_failed + 1 ))
    printf '%s,"%s",%s,%s,%s,%s,%s,%s,%s,%s,%s,"%s"\n' "$id" "${path//\"/\"\"}" "$status" \
      "$frames" "$registered" "$share" "$listed" "$reg_anchors" "$checked" "$drift" "$wall" \
      "${error//\"/\"\"}" >> "$csv"
    # The page's row: the video linked to its report (once finished) and log.
    local link
    link="$(html_escape "$id")"
    [[ ! -f "$video/report.txt" ]] || link="<a href=\"videos/$id/report.txt\">$link</a>"
    echo "<tr class=\"${status// /-}\"><td class=\"text\" title=\"$(html_escape "$path")\">$link (<a href=\"logs/$id.log\">log</a>)</td><td class=\"text\">$status</td><td>$frames</td><td>$registered</td><td>$share</td><td>$listed</td><td>$reg_anchors</td><td>$checked</td><td>$drift</td><td>$wall</td><td class=\"text\">$(html_escape "$error")</td></tr>" >> "$rows"
  done < "$out/manifest.txt"
  mv "$csv" "$out/summary.csv"
  write_html "$out" "$rows" > "$out/summary.html.tmp"
  rm -f "$rows"
  mv "$out/summary.html.tmp" "$out/summary.html"
  echo "batch_localize.sh: $num_videos videos: $num_ok localized, $num_failed failed, $(( num_videos - num_ok - num_failed )) not run" >&2
  (( num_ok == num_videos )) || return 2
}

# The summary page around its rows (file ROWS).
write_html() {
  local out="$1" rows="$2"
  cat <<'HEAD'
<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>anchorloc batch summary</title>
<style>
body { font-family: sans-serif; margin: 2em; }
table { border-collapse: collapse; }
th, td { border: 1px solid #bbb; padding: 0.3em 0.6em; text-align: right; }
td.text { text-align: left; }
tr.failed td { background: #fdd; }
tr.not-run td { background: #eee; }
</style></head><body>
<h1>Batch localization</h1>
HEAD
  echo "<p>Reference: $(html_escape "$(sed -n 2p "$out/task_options.txt")"). Written $(date -u '+%Y-%m-%d %H:%M UTC').</p>"
  echo "<table><tr><th>video</th><th>status</th><th>frames</th><th>registered</th><th>share</th><th>anchors listed</th><th>anchors registered</th><th>later anchors checked</th><th>max drift at an anchor (model units)</th><th>wall (s)</th><th>error</th></tr>"
  cat "$rows"
  echo "</table></body></html>"
}
html_escape() { sed 's/&/\&amp;/g; s/</\&lt;/g; s/>/\&gt;/g; s/"/\&quot;/g' <<< "$1"; }

# Internal entry points: one video (a Slurm task, by its index in
# slurm/tasks.txt), and the summary.
if [[ "${1:-}" == "--task_index" || "${1:-}" == "--summarize" ]]; then
  [[ $# -eq 4 && "$3" == "--output_path" ]] || fail "internal use: $1 K|1 --output_path OUT"
  if [[ "$1" == "--summarize" ]]; then summarize "$4"; exit; fi
  id="$(sed -n "$(( $2 + 1 ))p" "$4/slurm/tasks.txt")"
  [[ -n "$id" ]] || fail "task $2 is not in $4/slurm/tasks.txt"
  run_video "$4" "$id"
  exit
fi

manifest=""
reference_dir=""
output_path=""
jobs=1
num_threads=""
resume=0
slurm=0
partition=""
time_limit=""
wait_for_summary=0
passed=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --manifest) manifest="$2"; shift 2 ;;
    --reference_dir) reference_dir="$2"; shift 2 ;;
    --output_path) output_path="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --num_threads) num_threads="$2"; shift 2 ;;
    --resume) resume="$2"; shift 2 ;;
    --slurm) slurm="$2"; shift 2 ;;
    --partition) partition="$2"; shift 2 ;;
    --time) time_limit="$2"; shift 2 ;;
    --wait) wait_for_summary="$2"; shift 2 ;;
    --frame_step|--query_name|--overlap|--num_retrieved|--SiftExtraction.*|--SiftMatching.*|--AnchorDetector.*)
      passed+=("$1" "$2"); shift 2 ;;
    *) fail "unknown option $1 (see -h)" ;;
  esac
done
[[ -n "$manifest" ]] || fail "--manifest is required (see -h)"
[[ -f "$manifest" ]] || fail "--manifest $manifest is not a file"
[[ -n "$reference_dir" ]] || fail "--reference_dir is required (see -h)"
[[ -d "$reference_dir" ]] || fail "--reference_dir $reference_dir is not a folder"
[[ -n "$output_path" ]] || fail "--output_path is required (see -h)"
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || fail "--jobs '$jobs': a positive integer"
[[ -z "$num_threads" || "$num_threads" =~ ^[1-9][0-9]*$ ]] ||
  fail "--num_threads '$num_threads': a positive integer"
for flag in resume slurm wait_for_summary; do
  [[ "${!flag}" =~ ^[01]$ ]] || fail "--${flag/_for_summary/} '${!flag}': 0 or 1"
done
if [[ "$slurm" == 0 && -n "$partition$time_limit" ]]; then fail "--partition and --time need --slurm 1"; fi
if [[ "$slurm" == 1 ]]; then
  command -v sbatch > /dev/null || fail "--slurm 1 needs Slurm's sbatch (Debian's slurm-client)"
fi
videos="$(read_manifest "$manifest")" || exit 1
reference_dir="$(cd "$reference_dir" && pwd)"
for file in database.db vocab_tree.bin reference/images.bin; do
  [[ -f "$reference_dir/$file" ]] ||
    fail "--reference_dir $reference_dir has no $file (see docs/batch.md for what it holds)"
done
if awk -F'\t' '$3 == "-" { found = 1 } END { exit !found }' <<< "$videos" &&
   [[ ! -f "$reference_dir/anchor_model.pt" ]]; then
  fail "--reference_dir $reference_dir has no anchor_model.pt, which the videos without an anchor list need"
fi
[[ -d "$(dirname "$output_path")" ]] || fail "the folder of --output_path $output_path does not exist"
out="$(cd "$(dirname "$output_path")" && pwd)/$(basename "$output_path")"
if [[ -e "$out" && "$resume" != 1 ]]; then
  fail "output path $out exists; pass --resume 1 to continue it, or remove it"
fi
if [[ -z "$num_threads" ]]; then
  if [[ "$slurm" == 1 ]]; then num_threads=2; else
    num_threads=$(( $(nproc) / jobs )); (( num_threads >= 1 )) || num_threads=1
  fi
fi

mkdir -p "$out/videos" "$out/logs" "$out/status"
if [[ -f "$out/manifest.txt" ]] && ! cmp -s <(echo "$videos") "$out/manifest.txt"; then
  fail "$out was run with another manifest; give a new --output_path"
fi
echo "$videos" > "$out/manifest.txt"
printf '%s\n' --reference_dir "$reference_dir" --num_threads "$num_threads" "${passed[@]}" \
  > "$out/task_options.txt"
rm -f "$out/summary.csv" "$out/summary.html"

# Pending: every video whose output was not renamed into place.
pending=()
while IFS=$'\t' read -r id _; do
  [[ -d "$out/videos/$id" ]] || pending+=("$id")
done <<< "$videos"
num_videos=$(wc -l <<< "$videos")
echo "batch_localize.sh: $num_videos videos, $(( num_videos - ${#pending[@]} )) finished before, ${#pending[@]} to run, $num_threads threads each" >&2

if [[ "$slurm" == 1 ]]; then
  mkdir -p "$out/slurm"
  printf '%s\n' "${pending[@]}" > "$out/slurm/tasks.txt"
  slurm_options=(--parsable --job-name anchorloc-batch)
  [[ -z "$partition" ]] || slurm_options+=(--partition "$partition")
  [[ -z "$time_limit" ]] || slurm_options+=(--time "$time_limit")
  dependency=()
  if (( ${#pending[@]} > 0 )); then
    array_job=$(sbatch "${slurm_options[@]}" --array "0-$(( ${#pending[@]} - 1 ))" \
      --cpus-per-task "$num_threads" --output "$out/slurm/task_%a.log" \
      --wrap "bash $(printf '%q' "$self") --task_index \$SLURM_ARRAY_TASK_ID --output_path $(printf '%q' "$out")") ||
      fail "sbatch refused the array job"
    array_job="${array_job%%;*}"
    dependency=(--dependency "afterany:$array_job")
    echo "batch_localize.sh: job array $array_job: ${#pending[@]} tasks, logs in $out/slurm" >&2
  fi
  wait_options=()
  [[ "$wait_for_summary" == 0 ]] || wait_options=(--wait)
  # With --wait, sbatch exits with the summary's status (2: a video failed).
  status=0
  summary_job=$(sbatch "${slurm_options[@]}" "${dependency[@]}" "${wait_options[@]}" \
    --cpus-per-task 1 --output "$out/slurm/summary.log" \
    --wrap "bash $(printf '%q' "$self") --summarize 1 --output_path $(printf '%q' "$out")") ||
    status=$?
  summary_job="${summary_job%%;*}"
  if [[ "$wait_for_summary" == 0 ]]; then
    (( status == 0 )) || fail "sbatch refused the summary job"
    echo "batch_localize.sh: summary job $summary_job (after the array) writes $out/summary.csv" >&2
    exit 0
  fi
  [[ -f "$out/summary.csv" ]] ||
    fail "the summary job $summary_job wrote no summary (see $out/slurm/summary.log)"
  cat "$out/slurm/summary.log" >&2
  echo "batch_localize.sh: wrote $out/summary.csv and $out/summary.html" >&2
  exit "$status"
fi

# Locally: --jobs videos at a time; a line as each ends.
declare -A running=()
num_done=0
num_failed=0
finish_one() {
  local pid
  wait -n -p pid || true
  local id="${running[$pid]}"
  unset "running[$pid]"
  num_done=$(( num_done + 1 ))
  local status wall error
  IFS=$'\t' read -r status wall error < <(sed -n 2p "$out/status/$id.tsv" 2>/dev/null || echo "failed")
  [[ "$status" == ok ]] || num_failed=$(( num_failed + 1 ))
  echo "batch_localize.sh: [$num_done/${#pending[@]}, $num_failed failed] $id: $status in ${wall:-?} s${error:+: $error}" >&2
}
for id in "${pending[@]}"; do
  while (( ${#running[@]} >= jobs )); do finish_one; done
  run_video "$out" "$id" &
  running[$!]="$id"
done
while (( ${#running[@]} > 0 )); do finish_one; done
status=0
summarize "$out" || status=$?
echo "batch_localize.sh: wrote $out/summary.csv and $out/summary.html" >&2
exit "$status"
