#!/usr/bin/env bash
# Discovered candidates as extra QSM terms, end to end: `wingbeat discover
# --export` writes a model file that `wingbeat fit --model` fits (one
# coefficient e<id> per extra term) and `wingbeat eval --model` evaluates
# (term columns, derivative check); a broken [extra_terms] section fails
# with FILE:LINE. Usage: tests/cli_extra_terms_test.sh PATH/TO/wingbeat
set -u
bin=${1:?usage: cli_extra_terms_test.sh PATH/TO/wingbeat}
[ -x "$bin" ] || { echo "cli_extra_terms_test: $bin is not an executable" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

expect() { # CODE CMD...: stdout/stderr in $tmp/out, $tmp/err
  local want=$1
  shift
  "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  [ "$got" -eq "$want" ] || fail "'$*' exited $got, expected $want; stderr: $(cat "$tmp/err")"
}

contains() { # FILE TEXT WHAT
  grep -qF -- "$2" "$1" || fail "$3: '$2' not in $(basename "$1"): $(head -c 400 "$1")"
}

# discover -> export
expect 0 "$bin" discover --insect fruitfly --synthetic 8 --steps 40 --max-candidates 150 --keep 5 \
  --seeds 1 --baseline 0 --quiet --out "$tmp/d" --export "$tmp/m.ini"
contains "$tmp/m.ini" "[extra_terms]" "export writes the section"
contains "$tmp/m.ini" "kind = conventional" "export keeps the model's sections"
ids=$(sed -n 's/^\(e[0-9][0-9]*\) = .*/\1/p' "$tmp/m.ini")
[ "$(echo "$ids" | wc -w)" -eq 5 ] || fail "export: expected 5 extra terms, got '$ids'"
first=$(echo "$ids" | head -1)

# fit --model on the export: every extra term gets a coefficient
expect 0 "$bin" dataset reference --insect fruitfly --steps 16 --wingbeats 4 --out "$tmp/ref.csv"
expect 0 "$bin" fit --model "$tmp/m.ini" --data "$tmp/ref.csv" --lambda 1e-6 --max-iter 2000 \
  --out "$tmp/c.ini"
for id in $ids; do
  grep -q "^$id = " "$tmp/c.ini" || fail "fit --model: no coefficient $id in c.ini"
  contains "$tmp/out" "beta   $id" "fit lists the extra coefficient $id"
done

# eval --model with the fitted coefficients: the extra terms' parts
expect 0 "$bin" eval --insect fruitfly --model "$tmp/m.ini" --coefficients "$tmp/c.ini" \
  --steps 16 --terms --out "$tmp/e.csv"
contains "$tmp/out" "$first" "eval lists the extra term in the lift by term"
contains "$tmp/e.csv" "right_Fz_${first}_N" "eval --terms writes the extra term's column"
# the derivative check with the fitted beta and gamma = 0 (the fitted
# Reynolds exponents of this tiny fit make difference quotients useless)
awk '/^\[gamma\]/ { g = 1; print; next } /^\[/ { g = 0 } g && /=/ { sub(/=.*/, "= 0") } { print }' \
  "$tmp/c.ini" >"$tmp/c0.ini"
expect 0 "$bin" eval --insect fruitfly --model "$tmp/m.ini" --coefficients "$tmp/c0.ini" \
  --steps 16 --check-derivatives
contains "$tmp/out" "passed" "eval --check-derivatives passes with extra terms"
# switched off in [terms] like the other terms
printf '[terms]\n%s = off\n' "$first" >>"$tmp/m.ini"
expect 0 "$bin" eval --insect fruitfly --model "$tmp/m.ini" --coefficients "$tmp/c.ini" \
  --steps 16 --terms --out "$tmp/e2.csv"
grep -q "right_Fz_${first}_N" "$tmp/e2.csv" && fail "eval --terms wrote the column of a term switched off"

# a broken section: FILE:LINE: [extra_terms] KEY, exit 1, no output
sed "s/^$first = .*/$first = omega_w,x*no_such_element/" "$tmp/m.ini" >"$tmp/bad.ini"
line=$(grep -n "^$first = " "$tmp/bad.ini" | cut -d: -f1)
expect 1 "$bin" eval --model "$tmp/bad.ini" --out "$tmp/bad.csv"
contains "$tmp/err" "$tmp/bad.ini:$line: [extra_terms] $first: unknown candidate" \
  "eval names the bad extra term"
[ ! -e "$tmp/bad.csv" ] || fail "failed eval left $tmp/bad.csv"
expect 1 "$bin" fit --model "$tmp/bad.ini" --data "$tmp/ref.csv" --out "$tmp/bad-c.ini"
contains "$tmp/err" "$tmp/bad.ini:$line:" "fit names the bad extra term"
[ ! -e "$tmp/bad-c.ini" ] || fail "failed fit left $tmp/bad-c.ini"
# an export from a model that already has extra terms would hold two sections
expect 1 "$bin" discover --insect fruitfly --model "$tmp/m.ini" --synthetic 2 --steps 16 \
  --max-candidates 20 --keep 2 --seeds 1 --baseline 0 --quiet --out "$tmp/d2" --export "$tmp/m2.ini"
contains "$tmp/err" "already has [extra_terms]" "discover --export refuses a model with extra terms"

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "cli_extra_terms_test: all checks passed"
