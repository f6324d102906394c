#!/usr/bin/env bash
# The board's install (firmware/boards/linux/CMakeLists.txt), into a temporary directory.
# CMAKE (default cmake) is the cmake that installs.
#   install_check.sh prefix BUILD CONF_DEST: `cmake --install BUILD --prefix TMP` puts the
#     programs, the unit and the configuration (CONF_DEST, relative to the prefix) where expected.
#   install_check.sh staged BUILD: `DESTDIR=TMP cmake --install BUILD` holds every path the
#     installed unit names (program, environment file, task and weights directory), and the
#     environment file sets every variable the unit uses.
set -euo pipefail
mode=$1
build=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
expect() {  # expect TEST PATH: test -TEST PATH, reported
  if test "-$1" "$2"; then echo "install_check: ok $2"; else echo "install_check: MISSING ($1) $2"; failures=$((failures + 1)); fi
}

case $mode in
  prefix)
    conf=$3
    "${CMAKE:-cmake}" --install "$build" --prefix "$tmp" >/dev/null
    expect x "$tmp/bin/vforce-fw"
    expect x "$tmp/bin/vforce-busload"
    expect f "$tmp/lib/systemd/system/vforce-fw.service"
    expect f "$tmp/$conf/vforce-fw.env"
    expect d "$tmp/$conf"
    ;;
  staged)
    DESTDIR=$tmp "${CMAKE:-cmake}" --install "$build" >/dev/null
    shopt -s globstar nullglob
    units=("$tmp"/**/lib/systemd/system/vforce-fw.service)
    ((${#units[@]} == 1)) || { echo "install_check: not one vforce-fw.service in the stage: ${units[*]}"; exit 1; }
    unit=${units[0]}
    echo "install_check: ok $unit"
    exe=$(sed -n 's/^ExecStart=[-@:+!]*\([^ ]*\).*/\1/p' "$unit")
    env_file=$(sed -n 's/^EnvironmentFile=-\{0,1\}//p' "$unit")
    task=$(grep -o -- '--task [^ ]*' "$unit" | cut -d' ' -f2)
    weights=$(grep -o -- '--weights [^ ]*' "$unit" | cut -d' ' -f2)
    for named in "$exe" "$env_file" "$task" "$weights"; do
      [[ $named == /* ]] || { echo "install_check: the unit names '$named', not an absolute path"; exit 1; }
    done
    expect x "$tmp$exe"
    expect x "$tmp$(dirname "$exe")/vforce-busload"
    expect f "$tmp$env_file"
    while read -r dir; do expect d "$tmp$dir"; done < <(dirname "$task" "$weights" | sort -u)
    for variable in $(grep -o '\$[{]\{0,1\}VFORCE_[A-Z_]*' "$unit" | tr -d '${' | sort -u); do
      if grep -q "^$variable=" "$tmp$env_file"; then
        echo "install_check: ok $variable set"
      else
        echo "install_check: MISSING $variable in $env_file"; failures=$((failures + 1))
      fi
    done
    ;;
  *) echo "usage: $0 prefix BUILD CONF_DEST | staged BUILD" >&2; exit 2 ;;
esac
((failures == 0)) || { echo "install_check: $failures missing"; exit 1; }
echo "install_check: $mode install complete"
