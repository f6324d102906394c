#!/usr/bin/env bash
# The fixed-point range table in docs/ is the output of its command: runs `vforce-sim ranges`
# (which exits 1 when a value leaves the format's headroom) and compares its table with the
# committed one (regenerate: vforce-sim ranges --out docs/fixed-point-ranges.md).
# Usage: ranges_check.sh VFORCE_SIM DOCS_FILE
set -euo pipefail
sim=$1 committed=$2
table=$(mktemp)
trap 'rm -f "$table"' EXIT
"$sim" ranges --quiet --out "$table"
diff -u "$committed" "$table" || { echo "FAIL: $committed is not what vforce-sim ranges writes"; exit 1; }
echo "ranges: every signal within the format; $committed is current"
