#!/usr/bin/env bash
# systemd-analyze verify of a unit file, failing on anything it reports: verify exits 0 on a
# warning such as an unknown (typo'd) key, which would otherwise pass.
# Usage: verify_unit.sh UNIT [EXE]: with EXE, the unit's ExecStart= program is replaced by EXE
# (the build tree's vforce-fw) in a copy, as the installed path does not exist on this machine.
set -euo pipefail
unit=$1
exe=${2:-}
if ! command -v systemd-analyze >/dev/null; then
  echo "verify_unit: systemd-analyze not found: install the Debian package systemd (toolchain/deps.sh test)" >&2
  exit 1
fi

checked=$unit
if [[ -n $exe ]]; then
  installed=$(sed -n 's/^ExecStart=[-@:+!]*\([^ ]*\).*/\1/p' "$unit")
  [[ -n $installed ]] || { echo "verify_unit: $unit: no ExecStart= program" >&2; exit 1; }
  [[ -x $exe ]] || { echo "verify_unit: $exe: not built" >&2; exit 1; }
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  checked=$tmp/$(basename "$unit")  # verify takes the unit's name from the file's
  text=$(<"$unit")
  printf '%s\n' "${text//"ExecStart=$installed "/"ExecStart=$exe "}" >"$checked"
  echo "verify_unit: ExecStart= $installed checked as $exe"
fi

status=0
report=$(systemd-analyze verify "$checked" 2>&1) || status=$?
if ((status != 0)) || [[ -n $report ]]; then
  printf '%s\n' "$report"
  echo "verify_unit: $unit: rejected (systemd-analyze verify exit status $status)"
  exit 1
fi
echo "verify_unit: $unit: accepted"
