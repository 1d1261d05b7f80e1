#!/usr/bin/env bash
# Prints the anchor labels of every Nth reference frame: the lines of LABELS
# (the generator's anchor_labels.txt, "name 0|1") for db1/ and db2/ frames
# numbered 0, N, 2N, ... (the file stem is the frame index within its pass).
# N = 10 gives 10% of the reference, the paper's share of annotated frames.
# With --fill 1, also the frames between two consecutive chosen frames of a
# pass that carry the same label, with that label (frames between a 0 and a 1
# are left out); the fill uses the chosen labels only, never the others.
# Usage: scripts/reference_labels.sh LABELS N [--fill 0|1]
set -euo pipefail
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then
  sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 0
fi
usage_error() {
  echo "usage: scripts/reference_labels.sh LABELS N [--fill 0|1] (N a positive integer)" >&2
  exit 2
}
fill=0
if [[ $# -eq 4 && "$3" == "--fill" && "$4" =~ ^[01]$ ]]; then
  fill="$4"
elif [[ $# -ne 2 ]]; then
  usage_error
fi
[[ "$2" =~ ^[1-9][0-9]*$ ]] || usage_error
[[ -r "$1" ]] || { echo "reference_labels.sh: cannot read $1" >&2; exit 1; }
awk -v stride="$2" -v fill="$fill" '
  /^#/ || NF < 2 { next }
  $1 ~ /^db[12]\// {
    stem = $1; sub(/^.*\//, "", stem); sub(/\.[^.]*$/, "", stem)
    if (stem !~ /^[0-9]+$/ || (stem + 0) % stride != 0) next
    print $1, $2
    if (fill != 1) next
    # The previous chosen frame of this pass, if it is the one just before.
    pass = $1; sub(/\/[^\/]*$/, "", pass)
    extension = $1; sub(/^.*\./, ".", extension)
    index_now = stem + 0
    if ((pass in last_index) && last_index[pass] == index_now - stride &&
        last_label[pass] == $2) {
      for (i = last_index[pass] + 1; i < index_now; ++i) {
        printf "%s/%0*d%s %s\n", pass, length(stem), i, extension, $2
      }
    }
    last_index[pass] = index_now
    last_label[pass] = $2
  }' "$1"
