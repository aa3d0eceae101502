#!/usr/bin/env bash
# benchmarks/report_compare.py (what `benchmarks/run --compare` adds) on two
# hand-made reports (tests/data/bench_compare): a change inside the band,
# changes beyond it either way for times, throughputs, cost ratios,
# speedups and memory, a count that changed, figures on one side only, a
# scaling row (its R² column is not a spread), and two runs on different
# machines with a commit recorded in one only.
# usage: bench_compare_test.sh SOURCE_DIR PYTHON
set -u
src=$1 py=$2
cmp=$src/benchmarks/report_compare.py
data=$src/tests/data/bench_compare
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

PYTHONDONTWRITEBYTECODE=1 "$py" "$cmp" "$data/old.csv" "$data/new.csv" --csv "$work/c.csv" \
  > "$work/c.md" || fail "report_compare exited with $?"

# row: FIGURE DIRECTION CHANGE [RATIO]
row() {
  local line
  line=$(grep -F ",$1," "$work/c.csv" | head -1)
  [ -n "$line" ] || { fail "$1: no row"; return; }
  IFS=, read -r _ _ _ _ dir _ _ ratio _ change <<< "$line"
  [ "$dir" = "$2" ] || fail "$1: direction '$dir', expected '$2'"
  [ "$change" = "$3" ] || fail "$1: change '$change', expected '$3'"
  [ -z "${4-}" ] || [ "$ratio" = "$4" ] || fail "$1: ratio '$ratio', expected '$4'"
}
row eval.steady_us time "within band" 1.08    # +8 % inside a band of 0.10
row eval.slower_us time slower 1.1            # +10 % beyond a band of 0.05
row eval.faster_us time faster 0.9
row batch.faster_per_s throughput faster 1.1  # higher is better
row qsm.deriv_over_value "cost ratio" faster 0.75
row python.speedup_over_peer speedup slower 0.75
row python.batch_fraction_of_c speedup faster 1.2  # a throughput over C's
row "batch.k64.batch_over_single[steps=100]" speedup faster 3  # batch throughput over single calls
row fit_iterations none changed 0.9
row bench_x.peak_rss_mb memory smaller 0.9
row "eval.scaling_us[steps].exponent" none "within band" 1.01
row new_only_us time "only in new"
row old_only_us time "only in old"
grep -q '^figure,numpy,eval.steady_us,us,time,200,200,1,0.050,within band$' "$work/c.csv" ||
  fail "the peer's figure is compared under its own source"
grep -q ',status,\|bench_x.status' "$work/c.csv" && fail "status rows are not figures"

grep -q '^# same_machine=different (host: benchhost-a → benchhost-b)$' "$work/c.csv" ||
  fail "different machines not reported"
grep -q '^# same_compiler=same ' "$work/c.csv" || fail "the same compiler not reported"
grep -q '^# same_commit=unknown (not recorded: wingbeat_commit)$' "$work/c.csv" ||
  fail "a commit missing on one side not reported"
grep -q '^- machine: \*\*different\*\*' "$work/c.md" || fail "Markdown: machine"
grep -q '| \*\*slower\*\* |$' "$work/c.md" || fail "Markdown: a change beyond the band is marked"

# a report against itself: everything the same, every figure within the band
PYTHONDONTWRITEBYTECODE=1 "$py" "$cmp" "$data/old.csv" "$data/old.csv" --csv "$work/s.csv" \
  > /dev/null || fail "self-comparison exited with $?"
for what in machine compiler commit; do
  grep -q "^# same_$what=same " "$work/s.csv" || fail "self-comparison: $what not the same"
done
[ "$(grep -vc '^#\|^kind,\|,within band$' "$work/s.csv")" = 0 ] ||
  fail "self-comparison: a figure outside the band"

# benchmarks/run's side: the section appended to report.md and compare.csv
# beside it, the earlier report named as given (its copy is what is read)
mkdir -p "$work/out"
cp "$data/new.csv" "$work/out/report.csv"
echo "# report" > "$work/out/report.md"
cp "$data/old.csv" "$work/out/baseline.csv"
PYTHONDONTWRITEBYTECODE=1 "$py" - "$src/benchmarks/run" "$work/out" "$data/old.csv" <<'PY' 2> /dev/null ||
import importlib.machinery, importlib.util, sys
loader = importlib.machinery.SourceFileLoader("bench_run", sys.argv[1])
spec = importlib.util.spec_from_loader("bench_run", loader)
run = importlib.util.module_from_spec(spec)
loader.exec_module(run)
run.compare_with(sys.argv[2] + "/baseline.csv", sys.argv[3], sys.argv[2])
PY
  fail "benchmarks/run compare_with failed"
grep -q "^## Compared with an earlier run$" "$work/out/report.md" || fail "run: no section in report.md"
grep -qF "Earlier report: \`$data/old.csv\`" "$work/out/report.md" || fail "run: the earlier report not named"
grep -q '^figure,ours,eval.slower_us,us,time,10,11,1.1,0.050,slower$' "$work/out/compare.csv" ||
  fail "run: compare.csv"

# usage errors
"$py" "$cmp" "$data/old.csv" > /dev/null 2>&1
[ $? = 2 ] || fail "one report: exit status 2 expected"
"$py" "$cmp" "$data/old.csv" "$work/absent.csv" > /dev/null 2>&1
[ $? = 2 ] || fail "a missing report: exit status 2 expected"
"$py" "$src/benchmarks/run" --compare "$work/absent.csv" > /dev/null 2>&1
[ $? = 2 ] || fail "benchmarks/run --compare with a missing report: exit status 2 expected"

[ "$failures" = 0 ] && echo "bench_compare_test: ok"
exit $((failures > 0))
