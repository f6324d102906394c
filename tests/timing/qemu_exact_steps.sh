#!/usr/bin/env bash
# The exact instructions per control step of a replay image: the image under QEMU with the
# counting plugin (qemu_insn_count.cpp), told the addresses of the image's vforce_step_begin/end
# markers. Passes when the image passes and every step after the first has the same count of the
# instructions HELD, the largest total within the budget.
# Usage: qemu_exact_steps.sh NM IMAGE PLUGIN BUDGET HELD QEMU [QEMU_OPTION...]
#   HELD: total (all of the step's instructions), or own (those outside the toolchain's libraries:
#   for a soft-float step, whose libgcc arithmetic takes operand-dependent paths; the library
#   range comes from the image's map file, IMAGE with .map for .elf).
#   QEMU and its options: the board's machine as its image tests run it
#   (firmware/boards/mps2/CMakeLists.txt), without -kernel.
set -euo pipefail
nm=$1 image=$2 plugin=$3 budget=$4 held=$5
shift 5
address() { "$nm" "$image" | awk -v s="$1" '$3 == s { print "0x" $1 }'; }
begin=$(address vforce_step_begin) end=$(address vforce_step_end)
[[ -n $begin && -n $end ]] || { echo "FAIL: no vforce_step_begin/end in $image"; exit 1; }
options="begin=$begin,end=$end,budget=$budget"
case $held in
  total) ;;
  own)
    # The input sections of .text in the map: GNU ld writes " .text.<name> <address> <size> <file>",
    # the fields on the next line when the name is long. The libraries' (archive members, "lib.a(
    # member.o)") come after the objects' (the link order); the range is theirs, and no object's
    # code may lie inside it.
    map=${image%.elf}.map
    [[ -f $map ]] || { echo "FAIL: no map file $map"; exit 1; }
    range=$(awk '
      function hex(text,   value, i) {  # "0x..." to a number (POSIX awk has no strtonum)
        value = 0
        for (i = 3; i <= length(text); ++i) value = value * 16 + index("0123456789abcdef", tolower(substr(text, i, 1))) - 1
        return value
      }
      /^\.text[ \t]/ { in_text = 1; next }
      in_text && /^\.[^ \t]/ { in_text = 0 }
      !in_text { next }
      /^ \.text/ {
        if (NF < 4) { getline; address = $1; size = $2; file = $3 } else { address = $2; size = $3; file = $4 }
        size = hex(size); address = hex(address)
        if (size == 0) next
        if (file ~ /\.a\(/) {
          if (lo == "" || address < lo) lo = address
          if (address + size > hi) hi = address + size
        } else {
          object_start[++objects] = address; object_end[objects] = address + size
        }
      }
      END {
        if (lo == "") { print "none"; exit }
        for (i = 1; i <= objects; ++i) if (object_end[i] > lo && object_start[i] < hi) { print "mixed"; exit }
        printf "0x%x 0x%x\n", lo, hi
      }' "$map")
    case $range in
      none) echo "FAIL: no library code in .text of $map"; exit 1 ;;
      mixed) echo "FAIL: an object's code lies among the libraries' in $map"; exit 1 ;;
    esac
    read -r library_begin library_end <<<"$range"
    options+=",library_begin=$library_begin,library_end=$library_end"
    ;;
  *) echo "FAIL: HELD is total or own, not '$held'"; exit 1 ;;
esac
log=$(mktemp)
trap 'rm -f "$log"' EXIT
"$@" -plugin "$plugin,$options" -d plugin -D "$log" -kernel "$image" >/dev/null 2>&1 || {
  echo "FAIL: the image failed (run its own test for why)"; cat "$log"; exit 1; }
cat "$log"
grep -q "constant, within budget" "$log"
