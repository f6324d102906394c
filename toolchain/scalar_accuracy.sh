#!/usr/bin/env bash
# The controller in double, float and fixed point (Q23.40) on every shipped scenario, side by side:
# the image and force errors over the last 5 s (max and RMS) and the fixed-point saturation
# events, as a Markdown table (the README's). Builds vforce-sim first (preset release).
set -euo pipefail
cd "$(dirname "$0")/.."
bash toolchain/deps.sh main
cmake --preset release >/dev/null
cmake --build --preset release --target vforce-sim >/dev/null
sim=build/release/host_sim/vforce-sim
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "| scenario | scalar | image max [px] | image RMS [px] | force max [N] | force RMS [N] | saturations |"
echo "|---|---|---|---|---|---|---|"
for scenario in paper paper-robust exact laps laps-long hil-realtime; do
  for scalar in double float fixed; do
    "$sim" run --scenario "$scenario" --scalar "$scalar" --out "$out/$scenario-$scalar" --no-figures --quiet
    jq -r --arg scenario "$scenario" --arg scalar "$scalar" \
      '"| \($scenario) | \($scalar) | \(.dx_max_last5_px * 1e4 | round / 1e4) | \(.dx_rms_px * 1e4 | round / 1e4) | \(.dlambda_max_last5_n * 1e4 | round / 1e4) | \(.dlambda_rms_last5_n * 1e4 | round / 1e4) | \(.saturation_events) |"' \
      "$out/$scenario-$scalar/summary.json"
  done
done
