#!/usr/bin/env bash
# Prints the anchor labels of every Nth reference frame: the lines of LABELS
# (the generator's anchor_labels.txt, "name 0|1") for db1/ and db2/ frames
# numbered 0, N, 2N, ... (the file stem is the frame index within its pass).
# N = 10 gives 10% of the reference, the paper's share of annotated frames.
# Usage: scripts/reference_labels.sh LABELS N
set -euo pipefail
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then
  sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//'; exit 0
fi
if [[ $# -ne 2 ]] || ! [[ "$2" =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: scripts/reference_labels.sh LABELS N (N a positive integer)" >&2; exit 2
fi
[[ -r "$1" ]] || { echo "reference_labels.sh: cannot read $1" >&2; exit 1; }
awk -v stride="$2" '
  /^#/ || NF < 2 { next }
  $1 ~ /^db[12]\// {
    stem = $1; sub(/^.*\//, "", stem); sub(/\.[^.]*$/, "", stem)
    if (stem ~ /^[0-9]+$/ && (stem + 0) % stride == 0) print $1, $2
  }' "$1"
