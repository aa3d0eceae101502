#!/usr/bin/env bash
# benchmarks/e2e_table in its smallest mode (--size smoke): the table is
# printed with a row for each insect's training set and every test
# kinematics, every error is finite, and on the training data each fitted
# model is not worse than the conventional model with literature
# coefficients.
# Usage: e2e_table_test.sh WINGBEAT SOURCE_DIR
set -u
wb=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/cli_lib.sh"
[ -x /usr/bin/python3 ] || command -v python3 >/dev/null || { echo "skipped: no python3"; exit 0; }

bash "$src/benchmarks/e2e_table" --size smoke --wingbeat "$wb" --work "$tmp/run" --quiet \
  > "$tmp/table.md" 2> "$tmp/stderr" || { cat "$tmp/stderr"; fail "e2e_table failed"; }
head -n 1 "$tmp/table.md" | grep -q '^| insect | kinematics | conventional, literature | conventional, fitted | App. D data-driven, fitted | discovered, fitted |$' ||
  fail "no table header"
for row in '| hawkmoth | training set (fitted on) |' '| hawkmoth | hover |' \
           '| hawkmoth | forward 1.0 m/s |' '| hawkmoth | forward 4.0 m/s |' \
           '| fruitfly | training set (fitted on) |' '| fruitfly | hover |' \
           '| fruitfly | maneuver: roll |' '| fruitfly | maneuver: yaw |'; do
  grep -qF "$row" "$tmp/table.md" || fail "no row $row"
done
grep -q '^size smoke: hawkmoth 5,000 rows' "$tmp/table.md" || fail "no size line"
[ -s "$tmp/run/hawkmoth/discovered.ini" ] || fail "no exported model"
grep -q '^\[extra_terms\]' "$tmp/run/fruitfly/discovered.ini" || fail "export without extra terms"
json_check "table.tsv" <<PY
import math
rows = [l.rstrip("\n").split("\t") for l in open("$tmp/run/table.tsv")]
assert len(rows) == 11, rows
for r in rows:
    v = [float(x) for x in r[2:]]
    assert len(v) == 4 and all(math.isfinite(x) and 0 < x < 10 for x in v), r
    if r[1].startswith("training"):
        lit = v[0]
        for x in v[1:]:
            assert x <= lit, r
PY
# --insects: one insect alone, its rows only, no fruit-fly maneuvers optimized
bash "$src/benchmarks/e2e_table" --size smoke --insects hawkmoth --wingbeat "$wb" \
  --work "$tmp/one" --quiet > "$tmp/one.md" 2> "$tmp/stderr" ||
  { cat "$tmp/stderr"; fail "e2e_table --insects hawkmoth failed"; }
grep -qF '| hawkmoth | forward 4.0 m/s |' "$tmp/one.md" || fail "--insects hawkmoth: no hawkmoth rows"
! grep -q 'fruitfly' "$tmp/one.md" || fail "--insects hawkmoth: fruit-fly rows"
[ "$(wc -l < "$tmp/one/table.tsv")" = 6 ] || fail "--insects hawkmoth: not 6 table rows"
[ ! -e "$tmp/one/kin/fruitfly-maneuver-roll.ini" ] || fail "--insects hawkmoth: maneuvers optimized"
expect 2 bash "$src/benchmarks/e2e_table" --insects bee --wingbeat "$wb"
expect 2 bash "$src/benchmarks/e2e_table" --insects " " --wingbeat "$wb"
expect 2 bash "$src/benchmarks/e2e_table" --size huge --wingbeat "$wb"
expect 2 bash "$src/benchmarks/e2e_table" --wingbeat "$tmp/none"
echo "e2e_table_test: ok"
