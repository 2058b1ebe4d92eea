#!/bin/sh
# `incline world` as a user runs it: exit 0 and a PNG for the café, exit 2 with the file, the
# line and the key for a bad world, exit 2 for a missing file, exit 1 for an unwritable PNG.
# Usage: cli_world_test.sh INCLINE_BINARY SOURCE_DIR OUT_DIR
set -u
bin=$1
src=$2
out=$3
fail=0
check() {  # expected-code description command...
  want=$1
  what=$2
  shift 2
  "$@" > "$out/cli_world.stdout" 2> "$out/cli_world.stderr"
  got=$?
  if [ "$got" -ne "$want" ]; then
    echo "FAIL: $what: exit $got, want $want"; cat "$out/cli_world.stderr"; fail=1
  fi
}
mkdir -p "$out"
rm -f "$out/cafe_top.png"
check 0 "valid café" "$bin" world "$src/config/worlds/cafe.yaml" --png "$out/cafe_top.png" --json
grep -q '"valid":true' "$out/cli_world.stdout" || { echo "FAIL: no JSON summary"; fail=1; }
[ -s "$out/cafe_top.png" ] || { echo "FAIL: no PNG written"; fail=1; }
head -c 8 "$out/cafe_top.png" | od -An -c | grep -q 'P   N   G' || { echo "FAIL: not a PNG"; fail=1; }
check 2 "bad world" "$bin" world "$src/tests/sim/data/bad_steep_ramp.yaml"
grep -q 'bad_steep_ramp.yaml:5: primitives\[0\].ramp: steeper than 45 degrees' "$out/cli_world.stderr" ||
  { echo "FAIL: reason not named"; cat "$out/cli_world.stderr"; fail=1; }
check 2 "missing file" "$bin" world "$out/no_such_world.yaml"
check 1 "unwritable PNG" "$bin" world "$src/config/worlds/cafe.yaml" --png "$out/no_such_dir/x.png"
check 2 "bad scale" "$bin" world "$src/config/worlds/cafe.yaml" --px-per-m 0
check 0 "help" "$bin" world --help
[ $fail -eq 0 ] && echo "cli_world_test: ok"
exit $fail
