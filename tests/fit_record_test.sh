#!/usr/bin/env bash
# benchmarks/fit_record (our side of the QSM-insects fit comparison,
# benchmarks/peers/qsm_insects.py) reaches the fit of `wingbeat fit` on the
# same record, and rejects bad usage and bad files.
# Usage: tests/fit_record_test.sh PATH/TO/wingbeat PATH/TO/fit_record
set -u
bin=${1:?usage: fit_record_test.sh PATH/TO/wingbeat PATH/TO/fit_record}
fr=${2:?usage: fit_record_test.sh PATH/TO/wingbeat PATH/TO/fit_record}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
# expect CODE CMD...: runs CMD (stdout, stderr to $tmp/out, $tmp/err), checks its status
expect() {
  local want=$1 got
  shift
  "$@" >"$tmp/out" 2>"$tmp/err"; got=$?
  [ "$got" -eq "$want" ] || fail "'$*' exited $got, not $want: $(head -c 300 "$tmp/err")"
}
contains() { grep -qF -- "$2" "$1" || fail "$3: '$2' not in $(head -c 300 "$1")"; }

# One wingbeat of the hovering fruit fly. It is mirror-symmetric, so both
# wings have the same samples: `wingbeat fit` (both wings) and fit_record
# (the right wing) minimize the same mean square and must reach the same
# optimum, in the same number of iterations.
expect 0 "$bin" dataset reference --insect fruitfly --steps 48 --wingbeats 1 --out "$tmp/ref.csv"
expect 0 "$bin" fit --model conventional --data "$tmp/ref.csv" --lambda 1e-12 --max-iter 5000 \
  --out "$tmp/fit.ini"
cli_rmse=$(sed -n 's/^converged after \([0-9]*\) .*training RMSE \([^ ]*\) N$/\2/p' "$tmp/out")
cli_iter=$(sed -n 's/^converged after \([0-9]*\) .*/\1/p' "$tmp/out")
[ -n "$cli_rmse" ] || fail "no training RMSE in the output of wingbeat fit: $(head -c 300 "$tmp/out")"
expect 0 "$fr" --record "$tmp/ref.csv" --insect embedded:fruitfly/insect.ini --lambda 1e-12 \
  --repeats 2
fig() { sed -n "s/^fit_record\.$1,\([^,]*\),.*/\1/p" "$tmp/out"; }
rmse=$(fig rmse_N)
iter=$(fig iterations)
[ "$(fig samples)" = 48 ] || fail "fit_record fitted $(fig samples) samples, expected 48"
[ "$iter" = "$cli_iter" ] || fail "fit_record: $iter iterations, wingbeat fit $cli_iter"
awk -v a="$rmse" -v b="$cli_rmse" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(b > 0 && d <= 1e-5 * b) }' ||
  fail "fit_record RMSE $rmse differs from wingbeat fit's $cli_rmse"
for k in wingbeat_s setup_s fz_nrmse; do
  [ -n "$(fig $k)" ] || fail "fit_record printed no fit_record.$k"
done

# usage (exit 2) and failures (exit 1, naming what failed)
expect 2 "$fr"
expect 2 "$fr" --record "$tmp/ref.csv" --lambda 0
expect 2 "$fr" --record "$tmp/ref.csv" --insect embedded:fruitfly/insect.ini --lambda x
contains "$tmp/err" "not a number" "a malformed --lambda"
expect 2 "$fr" --record "$tmp/ref.csv" --insect embedded:fruitfly/insect.ini --lambda 0 --bogus 1
contains "$tmp/err" "unknown option" "an unknown option"
expect 1 "$fr" --record "$tmp/missing.csv" --insect embedded:fruitfly/insect.ini --lambda 0
contains "$tmp/err" "missing.csv" "a missing record"
# a record without the right wing's reference force
awk -F, -v OFS=, '/^#/ { print; next } !h { for (i = 1; i <= NF; i++) if ($i == "right_Fz_N") c = i; h = 1 }
  { s = ""; for (i = 1; i <= NF; i++) if (i != c) s = s (s == "" ? "" : OFS) $i; print s }' \
  "$tmp/ref.csv" > "$tmp/noforce.csv"
expect 1 "$fr" --record "$tmp/noforce.csv" --insect embedded:fruitfly/insect.ini --lambda 0
contains "$tmp/err" "no column right_Fz_N" "a record without right_Fz_N"
echo "fit_record_test: ok (RMSE $rmse N, $iter iterations, as wingbeat fit)"
