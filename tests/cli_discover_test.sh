#!/usr/bin/env bash
# `wingbeat discover` end to end on a small flight record: eight wingbeats
# of the App. C fruit-fly training kinematics (`dataset generate`) with
# reference forces (`dataset reference`, 2 % noise), 120 candidates down to
# 10 over 3 seeds. Checks the ranked CSV (columns rank, id, name,
# importance, stability), the JSON run record, the error-against-count table
# (the schedule of wingbeat/discover.h), --signed, --export-max-correlation
# (twins left out of the export, classes of the stability), every seed's
# export (--export-seeds), usage errors (exit 2)
# and bad data files (exit 1, FILE:LINE:FIELD, no outputs written, earlier
# outputs left alone). The CSV and JSON checks need python3; without it
# they are skipped (with a note, tests/cli_lib.sh).
# Usage: cli_discover_test.sh WINGBEAT
set -u
wb=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/cli_lib.sh"
cd "$tmp"

# data: the first 8 wingbeats (800 rows after the 18 header lines) of one
# training record, with forces
expect 0 "$wb" dataset generate --insect fruitfly --out gen
head -818 gen/fruitfly_v0_d1.csv >kin.csv
expect 0 "$wb" dataset reference --data kin.csv --noise 0.02 --seed 3 --out ref.csv

run=(--max-candidates 120 --keep 10 --seeds 3 --baseline 2 --groups 4 --quiet)
expect 0 "$wb" discover --data ref.csv "${run[@]}" --out res
for f in ranked.csv run.json error-vs-count.dat error-vs-count.gp; do
  [ -s "res/$f" ] || fail "missing res/$f"
done
grep -q "^discover: 800 rows, 120 candidates + 10 conventional columns, 10 survivors, 3 seeds" \
  "$tmp/out" || fail "summary line"

json_check "ranked.csv, run.json, error-vs-count.dat" <<'PY'
import csv, json, math
rows = list(csv.reader(open("res/ranked.csv")))
assert rows[0] == ["rank", "id", "name", "importance", "stability"], rows[0]
body = rows[1:]
assert len(body) == 10, len(body)
assert [int(r[0]) for r in body] == list(range(1, 11))
imp = [float(r[3]) for r in body]
assert imp == sorted(imp, reverse=True), imp
for r in body:
    ident = int(r[1])
    # id = (e1+1) + 51 (e2+1) + 51^2 (e3+1): factor count = name's factors
    f = [ident % 51, ident // 51 % 51, ident // 2601]
    assert 1 <= f[0] and ident < 51 ** 3, r
    assert len(r[2].split("*")) == sum(1 for x in f if x), r
    s = float(r[4])
    assert s in (1 / 3, 2 / 3, 1.0) or abs(3 * s - round(3 * s)) < 2e-3, r
assert sum(float(r[4]) == 1.0 for r in body) >= 1
# the name column is quoted (names hold commas)
line2 = open("res/ranked.csv").read().splitlines()[1]
assert line2.split(",", 2)[2].startswith('"'), line2

j = json.load(open("res/run.json"))
for k, v in {"rows": 800, "candidates": 120, "conventional_columns": 10, "keep": 10,
             "seeds": 3, "importance": "magnitude"}.items():
    assert j[k] == v, (k, j[k])
assert [s["name"] for s in j["survivors"]] == [r[2] for r in body]
assert [s["id"] for s in j["survivors"]] == [int(r[1]) for r in body]
assert all(abs(s["importance"] - float(r[3])) <= 1e-8 * max(1, abs(s["importance"]))
           for s, r in zip(j["survivors"], body))
assert j["survivors_kept_by_every_seed"] == sum(float(r[4]) == 1.0 for r in body)
assert len(j["point_m"]) == 3 and all(math.isfinite(x) for x in j["point_m"])
# the discovered model: conventional features, then the exported survivors
# (all 10 here but the twins the default screen leaves out) in rank order,
# coefficients in physical units
eq = j["equation"]
assert j["lagged_candidates"] is False
gone = {o["rank"] for o in j["export"]["screened_out"]}
exported = [r for r in body if int(r[0]) not in gone]
assert j["export"]["ids"] == [int(r[1]) for r in exported]
kinds = [t["kind"] for t in eq["terms"]]
assert kinds == ["conventional"] * 10 + ["candidate"] * len(exported), kinds
assert [t["name"] for t in eq["terms"][10:]] == [r[2] for r in exported]
assert [t["id"] for t in eq["terms"][10:]] == [int(r[1]) for r in exported]
assert all(t["name"].startswith("phi[") for t in eq["terms"][:10])
assert all(math.isfinite(t["coefficient"]) for t in eq["terms"]), eq
assert math.isfinite(eq["intercept_N"]) and 1e-15 <= eq["lambda"] <= 10, eq
assert "physical" in eq["units"], eq
models = j["random_models"]
assert [m["model"] for m in models] == ["random", "random", "chosen"], models
for m in models:
    assert 0 <= m["train_nrmse"] < 1 and 0 <= m["validation_nrmse"] < 1, m
    assert 1e-15 <= m["lambda"] <= 10, m

# error against count: 120 -> 10 by max(1, floor(0.01 N)) per step
lines = [l for l in open("res/error-vs-count.dat") if not l.startswith("#")]
cols = [l.split() for l in lines]
remaining = [int(c[0]) for c in cols]
assert remaining == list(range(120, 9, -1)), remaining[:5]
for c in cols:
    et, ev, lam = float(c[1]), float(c[2]), float(c[3])
    assert 0 <= et < 1 and 0 <= ev < 1 and 1e-15 <= lam <= 10, c
PY

# --signed (the paper's formula): recorded, still a full ranking; the default is magnitude
expect 0 "$wb" discover --data ref.csv "${run[@]}" --signed --out signed
grep -q '"importance":[[:space:]]*"signed"' signed/run.json || fail "--signed not recorded"
[ "$(wc -l <signed/ranked.csv)" -eq 11 ] || fail "--signed ranking"

# --split-rows: groups of single rows, recorded; other halves, so other importances
expect 0 "$wb" discover --data ref.csv "${run[@]}" --split-rows --out split
grep -q '"groups_of":[[:space:]]*"rows"' split/run.json || fail "--split-rows not recorded"
grep -q '"groups_of":[[:space:]]*"blocks"' res/run.json || fail "groups_of: blocks by default"
[ "$(wc -l <split/ranked.csv)" -eq 11 ] || fail "--split-rows ranking"
! cmp -s <(cut -d, -f4- res/ranked.csv) <(cut -d, -f4- split/ranked.csv) ||
  fail "--split-rows: the same importances as whole wingbeats"

# --export-max-correlation: twins of a better-ranked exported survivor left
# out of the export and the equation, named in run.json and the text; the
# same rule merges the stability's classes; 1 screens nothing.
expect 0 "$wb" discover --data ref.csv "${run[@]}" --keep 30 --export-max-correlation 0.9 \
  --out screened --export screened.ini
contains "$tmp/out" "survivors left out (|r| >= 0.9 with a better-ranked exported one)" \
  "screened survivors in the text"
grep -q '^stability: [0-9]* of 30 survivors kept by every seed; [0-9]* of [0-9]* classes (|r| >= 0.9 merged)$' \
  "$tmp/out" || fail "stability line"
expect 0 "$wb" discover --data ref.csv "${run[@]}" --keep 30 --export-max-correlation 1 \
  --out unscreened
json_check "--export-max-correlation run.json" <<'PY'
import json, re
j = json.load(open("screened/run.json"))
ex = j["export"]
assert ex["max_correlation"] == 0.9, ex
out = ex["screened_out"]
assert out, "nothing screened out at 0.9"
surv = j["survivors"]
gone = {o["rank"] for o in out}
for o in out:
    assert abs(o["correlation"]) >= 0.9 and o["by_rank"] < o["rank"], o
    assert o["by_rank"] not in gone, o  # screened by a kept one
    assert surv[o["rank"] - 1]["id"] == o["id"] and surv[o["by_rank"] - 1]["id"] == o["by_id"], o
kept = [s["id"] for s in surv if s["rank"] not in gone]
assert ex["ids"] == kept[:24], (ex["ids"], kept)
assert [t["id"] for t in j["equation"]["terms"] if t["kind"] == "candidate"] == ex["ids"]
ini = [int(m.group(1)) for m in re.finditer(r"^e(\d+) = ", open("screened.ini").read(), re.M)]
assert ini == ex["ids"], ini
# seed 1's classes: its survivors less those screened out by one of them
assert j["survivor_classes"] == 30 - len(out), (j["survivor_classes"], len(out))
assert j["survivor_classes_kept_by_every_seed"] <= j["survivor_classes"]
assert j["survivor_classes_kept_by_every_seed"] >= j["survivors_kept_by_every_seed"] - len(out)
d = json.load(open("res/run.json"))
assert d["export"]["max_correlation"] == 0.95, d["export"]  # the default
d = json.load(open("unscreened/run.json"))
assert d["export"]["max_correlation"] == 1 and d["export"]["screened_out"] == [], d["export"]
assert d["export"]["ids"] == [s["id"] for s in d["survivors"]][:24]
assert d["survivor_classes"] == 30
assert d["survivor_classes_kept_by_every_seed"] == d["survivors_kept_by_every_seed"]
PY

# every seed's export: run.json's seed_exports (seed 1's is the export);
# --export-seeds writes seeds 2..N beside FILE, each the seed's own screen
expect 0 "$wb" discover --data ref.csv "${run[@]}" --keep 30 --export-max-correlation 0.9 \
  --out seeds --export seeds.model.ini --export-seeds
for k in 2 3; do [ -s "seeds.model.seed$k.ini" ] || fail "missing seeds.model.seed$k.ini"; done
[ ! -e seeds.model.seed1.ini ] && [ ! -e seeds.model.seed4.ini ] || fail "--export-seeds: seed files 1 or 4"
cmp -s seeds.model.ini screened.ini || fail "--export-seeds changed seed 1's export"
json_check "--export-seeds" <<'PY'
import json, re
j = json.load(open("seeds/run.json"))
se = j["seed_exports"]
assert [e["seed"] for e in se] == [1, 2, 3], se
assert se[0]["ids"] == j["export"]["ids"], (se[0], j["export"]["ids"])
for e in se:
    assert 0 < len(e["ids"]) <= 24 and len(set(e["ids"])) == len(e["ids"]), e
    path = "seeds.model.ini" if e["seed"] == 1 else "seeds.model.seed%d.ini" % e["seed"]
    ini = [int(m.group(1)) for m in re.finditer(r"^e(\d+) = ", open(path).read(), re.M)]
    assert ini == e["ids"], (path, ini, e["ids"])
assert se[1]["ids"] != se[0]["ids"] or se[2]["ids"] != se[0]["ids"], "the seeds agree exactly"
d = json.load(open("res/run.json"))
assert [e["seed"] for e in d["seed_exports"]] == [1, 2, 3]  # without --export-seeds too
PY
expect 2 "$wb" discover --synthetic 4 --export-seeds --out usage
grep -q -- "--export-seeds needs --export FILE" "$tmp/err" || fail "--export-seeds alone: message"
[ ! -e usage ] || fail "usage error wrote output: --export-seeds"

# usage errors: exit 2, nothing written
for bad in 0 1.5 -0.5 abc nan; do
  expect 2 "$wb" discover --synthetic 4 --export-max-correlation "$bad" --out usage
  grep -q -- "--export-max-correlation" "$tmp/err" || fail "--export-max-correlation $bad: message"
  [ ! -e usage ] || fail "usage error wrote output: --export-max-correlation $bad"
done
for args in "--keep 0" "--groups 3" "--seeds x" "--bogus" "--max-candidates -1" \
    "--data ref.csv"; do
  # shellcheck disable=SC2086
  expect 2 "$wb" discover $args --synthetic 4 --out usage
  [ ! -e usage ] || fail "usage error wrote output: $args"
done
expect 2 "$wb" discover --quiet --out usage
grep -q "give --data FILES or --synthetic N" "$tmp/err" || fail "no data: message"

# bad data: exit 1, FILE:LINE:FIELD (or FILE and the missing column), no
# outputs, and an earlier run's outputs left as they were
cp -r res keep
awk -F, -v OFS=, 'NR == 40 { $22 = "abc" } 1' ref.csv >bad-number.csv
awk -F, -v OFS=, 'NR == 41 { $1 = "0" } 1' ref.csv >bad-time.csv
check_bad() { # check_bad FILE MESSAGE-PATTERN
  expect 1 "$wb" discover --data "$1" "${run[@]}" --out bad
  grep -q -- "$2" "$tmp/err" || { cat "$tmp/err" >&2; fail "$1: message"; }
  [ ! -e bad ] || fail "$1: output written"
  expect 1 "$wb" discover --data "$1" "${run[@]}" --out res
  diff -r keep res >/dev/null || fail "$1: earlier outputs changed"
}
[ "$(sed -n 25p ref.csv | cut -d, -f22)" = right_Fz_N ] || fail "fixture: column 22"
check_bad bad-number.csv "bad-number.csv:40:right_Fz_N: not a number 'abc'"
check_bad bad-time.csv "bad-time.csv:41:t_s: time 0 is not greater"
check_bad kin.csv "kin.csv: no right_Fz_N column"
check_bad missing.csv "missing.csv: cannot open"
# a second, bad record after a good one: still nothing written
expect 1 "$wb" discover --data ref.csv bad-number.csv "${run[@]}" --out bad
[ ! -e bad ] || fail "good + bad record: output written"
# an output directory that cannot be created
: >plainfile
expect 1 "$wb" discover --data ref.csv "${run[@]}" --out plainfile/sub
[ -f plainfile ] && [ ! -s plainfile ] || fail "plain file changed"
echo "cli_discover_test: all checks passed"
