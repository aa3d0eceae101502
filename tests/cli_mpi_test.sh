#!/usr/bin/env bash
# `wingbeat sweep`, `wingbeat optimize --starts`, `wingbeat discover` and
# `wingbeat dataset reference` under mpirun with 2 and 3 ranks
# (oversubscribed): the rows of the serial sweep (also with fewer points
# than open requests, and resumed), the serial multistart's result and
# spread, a point that fails on a rank reported in its row rather than
# hanging the run; the serial discovery's ranking, importances and errors
# (to rounding), the serial reference records byte for byte,
# and a bad record on a rank other than 0 reported by rank 0 (exit 1, no
# outputs) rather than hanging the run; `wingbeat fit --block-rows N` with
# the records spread over the ranks: the serial block run's iterations,
# cost, coefficients and standard errors, a bad record on a rank reported
# by rank 0 (exit 1, no coefficient file); splits by wingbeat index and by
# record with --json, both methods, against the serial block run's report;
# the serial-only options refused by name (exit 2). The sweep and the multistart
# need the optimize library: without it the discovery and fit parts run.
# Usage: cli_mpi_test.sh WINGBEAT MPIEXEC
set -u
wb=$1
mpiexec=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/cli_lib.sh"
cd "$tmp"
untimed() { sed 's/,[^,]*$//' "$1"; }
mpi() { # mpi N CMD...: CMD on N ranks, a minute at most (a hang fails)
  local n=$1; shift
  timeout 60 "$mpiexec" --oversubscribe -np "$n" "$@"
}

sweep_and_multistart() {
cat > s.ini <<'INI'
[sweep]
problem = robot-stroke
task = optimize
design = grid
[parameter.insect.body_mass]
values = 1.5e-3 -1 1.6e-3
[parameter.kinematics.frequency]
values = 20 25 30
INI
expect 0 "$wb" sweep s.ini --out serial.csv --summary serial.json
for n in 2 3; do
  expect 0 mpi "$n" "$wb" sweep s.ini --out r$n.csv --summary r$n.json
  grep -q "on $n ranks" "$tmp/out" || fail "$n ranks: not run on $n ranks"
  cmp <(untimed serial.csv) <(untimed r$n.csv) || fail "$n ranks: rows differ from the serial run"
done
json_check "failing points under MPI" <<'PY'
import csv, json
rows = list(csv.DictReader(l for l in open("r3.csv") if not l.startswith("#")))
status = [r["status"] for r in rows]
assert status == ["ok"] * 3 + ["error"] * 3 + ["ok"] * 3, status
assert all("insect.body_mass = -1" in r["message"] for r in rows[3:6])
s = json.load(open("r3.json"))
assert s["ranks"] == 3 and s["failed"] == 3 and s["succeeded"] == 6
PY

# fewer points than the ranks' open requests; a resumed sweep (some rows
# done, then all): the rows of the serial run, the done ones not run again
sed 's/^values = 20 25 30$/values = 20 25/; s/^values = 1.5e-3 -1 1.6e-3$/values = 1.5e-3/' s.ini >two.ini
expect 0 "$wb" sweep two.ini --out two1.csv --summary two1.json
expect 0 mpi 3 "$wb" sweep two.ini --out two3.csv --summary two3.json
cmp <(untimed two1.csv) <(untimed two3.csv) || fail "2 points on 3 ranks: rows differ"
for done in 4 9; do
  { grep '^#\|^point' serial.csv; grep -v '^#\|^point' serial.csv | head -"$done"; } >rs.csv.partial
  expect 0 mpi 3 "$wb" sweep s.ini --out rs.csv --summary rs.json
  grep -q "9 points ($done resumed)" "$tmp/out" || fail "3 ranks: $done rows not resumed"
  cmp <(untimed serial.csv) <(untimed rs.csv) || fail "3 ranks, $done resumed: rows differ"
  rm rs.csv
done

# the multistart: the serial run's best point and spread
expect 0 "$wb" optimize robot-stroke --starts 5 --seed 3 --summary ms.json
grep -v "wall time\|^wrote" "$tmp/out" > ms.txt
for n in 2 3; do
  expect 0 mpi "$n" "$wb" optimize robot-stroke --starts 5 --seed 3 --summary ms$n.json
  grep -v "wall time\|^wrote" "$tmp/out" > ms$n.txt
  diff ms.txt ms$n.txt >&2 || fail "$n ranks: multistart report differs from the serial one"
  cmp <(grep -v wall_time ms.json) <(grep -v wall_time ms$n.json) ||
    fail "$n ranks: multistart summary differs from the serial one"
done
grep -q "multistart    5 starts, 5 succeeded" ms.txt || fail "multistart report"
}
if "$wb" sweep --help >/dev/null 2>&1; then
  sweep_and_multistart
else
  echo "note: wingbeat built without the optimize library: sweep and multistart skipped"
fi

# reference forces for five records of eight wingbeats (record i on rank
# i mod ranks, rank 0 writes): the serial run's files, byte for byte
expect 0 "$wb" dataset generate --insect fruitfly --out gen
for i in 1 2 3 4 5; do head -818 gen/fruitfly_v0_d$i.csv >kin$i.csv; done
kin=(kin1.csv kin2.csv kin3.csv kin4.csv kin5.csv)
expect 0 "$wb" dataset reference --data "${kin[@]}" --noise 0.02 --seed 3 --out ref
for n in 2 3; do
  expect 0 mpi "$n" "$wb" dataset reference --data "${kin[@]}" --noise 0.02 --seed 3 --out ref$n
  diff -r ref ref$n >&2 || fail "$n ranks: reference records differ from the serial ones"
done

# discovery on them: the serial ranking, stability (by survivor and by twin
# class), every seed's export and errors
disc=(--max-candidates 120 --keep 10 --seeds 3 --baseline 2 --quiet)
expect 0 "$wb" discover --data ref/*.csv "${disc[@]}" --out d1
for n in 2 3; do
  expect 0 mpi "$n" "$wb" discover --data ref/*.csv "${disc[@]}" --out d$n
  grep -q "^discover: 4000 rows, .*, on $n ranks" "$tmp/out" || fail "$n ranks: summary line"
done
json_check "discovery on 2 and 3 ranks against the serial run" <<'PY'
import csv, json
def rel(a, b):
    return 0.0 if a == b else abs(a - b) / max(abs(a), abs(b))
s = json.load(open("d1/run.json"))
dat1 = [l.split() for l in open("d1/error-vs-count.dat") if not l.startswith("#")]
for n in (2, 3):
    m = json.load(open(f"d{n}/run.json"))
    assert m["ranks"] == n and s["ranks"] == 1 and m["rows"] == s["rows"] == 4000
    a, b = s["survivors"], m["survivors"]
    assert [x["id"] for x in a] == [x["id"] for x in b], (n, "ranking")
    assert [x["stability"] for x in a] == [x["stability"] for x in b], (n, "stability")
    assert max(rel(x["importance"], y["importance"]) for x, y in zip(a, b)) < 1e-9, n
    dat = [l.split() for l in open(f"d{n}/error-vs-count.dat") if not l.startswith("#")]
    assert [r[0] for r in dat] == [r[0] for r in dat1], (n, "schedule")
    assert max(rel(float(x[k]), float(y[k])) for x, y in zip(dat1, dat) for k in (1, 2)) < 1e-7, n
    for x, y in zip(s["random_models"], m["random_models"]):
        assert rel(x["validation_nrmse"], y["validation_nrmse"]) < 1e-9, (n, x, y)
    ea, eb = s["equation"], m["equation"]
    assert [t["name"] for t in ea["terms"]] == [t["name"] for t in eb["terms"]]
    assert max(rel(x["coefficient"], y["coefficient"]) for x, y in zip(ea["terms"], eb["terms"])) < 1e-7
    # the twin screen and the stability by class: the seeds spread over the ranks
    assert m["export"] == s["export"] or (
        m["export"]["ids"] == s["export"]["ids"] and
        [x["id"] for x in m["export"]["screened_out"]] == [x["id"] for x in s["export"]["screened_out"]])
    for k in ("survivor_classes", "survivor_classes_kept_by_every_seed"):
        assert m[k] == s[k], (n, k, m[k], s[k])
    # every seed's export, its survivors sent to rank 0 by the rank that ran it
    assert [e["seed"] for e in m["seed_exports"]] == [1, 2, 3], (n, m["seed_exports"])
    assert m["seed_exports"] == s["seed_exports"], (n, m["seed_exports"], s["seed_exports"])
PY
cmp d1/ranked.csv d2/ranked.csv || fail "2 ranks: ranked.csv differs (9 digits)"

# synthetic wingbeats (every rank draws them all and keeps its share)
syn=(--synthetic 16 --max-candidates 80 --keep 10 --seeds 2 --baseline 0 --quiet)
expect 0 "$wb" discover "${syn[@]}" --out s1
expect 0 mpi 2 "$wb" discover "${syn[@]}" --out s2
cmp <(cut -d, -f1-3,5 s1/ranked.csv) <(cut -d, -f1-3,5 s2/ranked.csv) ||
  fail "synthetic: 2 ranks ranked differently"

# a bad record on rank 1 (of 2) and on rank 2 (of 3): rank 0 reports it
awk -F, -v OFS=, 'NR == 40 { $22 = "abc" } 1' ref/kin2.csv >bad.csv
for n in 2 3; do
  bad=(ref/kin1.csv bad.csv ref/kin3.csv)
  [ "$n" -eq 3 ] && bad=(ref/kin1.csv ref/kin3.csv bad.csv)
  expect 1 mpi "$n" "$wb" discover --data "${bad[@]}" "${disc[@]}" --out bad
  grep -q "rank $((n - 1)): bad.csv:40:right_Fz_N: not a number 'abc'" "$tmp/err" ||
    { cat "$tmp/err" >&2; fail "$n ranks: discover's bad record not reported"; }
  [ ! -e bad ] || fail "$n ranks: discover wrote outputs"
  awk -F, -v OFS=, 'NR == 41 { $1 = "0" } 1' kin2.csv >badt.csv
  badk=(kin1.csv badt.csv kin3.csv)
  [ "$n" -eq 3 ] && badk=(kin1.csv kin3.csv badt.csv)
  expect 1 mpi "$n" "$wb" dataset reference --data "${badk[@]}" --out badref
  grep -q "rank $((n - 1)): badt.csv:41:t_s: time 0 is not greater" "$tmp/err" ||
    { cat "$tmp/err" >&2; fail "$n ranks: reference's bad record not reported"; }
  [ ! -e badref ] || fail "$n ranks: reference wrote outputs"
done
# the fit by blocks, record i on rank i mod ranks, the block sums reduced:
# the serial block run's iterations and cost (10 digits), coefficients (to
# rounding) and standard errors (the file's 6 digits; the nonlinear fit's
# Jacobian is ill-conditioned, its errors agree to 2e-5)
fitn=(--block-rows 500 --prior literature --lambda 1e-8)
fitl=(--block-rows 500 --freeze gamma)
expect 0 "$wb" fit --data ref/*.csv "${fitn[@]}" --out n1.ini
expect 0 "$wb" fit --data ref/*.csv "${fitl[@]}" --out l1.ini
for n in 2 3; do
  expect 0 mpi "$n" "$wb" fit --data ref/*.csv "${fitn[@]}" --out n$n.ini
  grep -q "^fit: .*, on $n ranks$" "$tmp/out" || fail "$n ranks: fit summary line"
  grep -q "^  ref/kin5.csv  " "$tmp/out" || fail "$n ranks: fit errors of the last record"
  expect 0 mpi "$n" "$wb" fit --data ref/*.csv "${fitl[@]}" --out l$n.ini
done
json_check "the fit on 2 and 3 ranks against the serial block run" <<'PY'
import configparser
def ini(f):
    c = configparser.ConfigParser()
    c.optionxform = str
    c.read(f)
    return c
def rel(a, b):
    return 0.0 if a == b else abs(a - b) / max(abs(a), abs(b))
for kind, tol in (("n", 2e-5), ("l", 1e-5)):
    s = ini(f"{kind}1.ini")
    for n in (2, 3):
        m = ini(f"{kind}{n}.ini")
        for key in ("cost", "rmse", "fitted"):
            assert s["coefficients"][key] == m["coefficients"][key], (kind, n, key)
        nrmse = [float(c["coefficients"]["nrmse"].split()[0]) for c in (s, m)]
        assert rel(*nrmse) <= 1e-5, (kind, n, "pooled training error", nrmse)
        for sec, t in (("beta", 1e-12), ("gamma", 1e-12), ("beta_sigma", tol), ("gamma_sigma", tol)):
            if sec in s:
                worst = max(rel(float(s[sec][k]), float(m[sec][k])) for k in s[sec])
                assert worst <= t, (kind, n, sec, worst)
PY
for n in 2 3; do
  bad=(ref/kin1.csv bad.csv ref/kin3.csv)
  [ "$n" -eq 3 ] && bad=(ref/kin1.csv ref/kin3.csv bad.csv)
  expect 1 mpi "$n" "$wb" fit --data "${bad[@]}" "${fitn[@]}" --out badfit.ini
  grep -q "rank $((n - 1)): bad.csv:40:right_Fz_N: not a number 'abc'" "$tmp/err" ||
    { cat "$tmp/err" >&2; fail "$n ranks: fit's bad record not reported"; }
  [ ! -e badfit.ini ] || fail "$n ranks: fit wrote its coefficients"
done
expect 2 mpi 2 "$wb" fit --data ref/*.csv --out dense.ini
grep -q "under mpirun give --block-rows N" "$tmp/err" || fail "fit under mpirun without blocks"
# splits by wingbeat index and by record under mpirun, plain LM and
# VarPro, with --json: rank 0 writes the serial block run's report: its
# cost (1e-9) and every record's training and validation errors (1e-7);
# the iterations within one (the last step's cost decrease, at rounding
# level, decides ftol) and so the coefficients within 1e-5 (plain LM's
# extra step moved a γ whose standard error is 3e7 times it by 7e-7) and
# the standard errors within 2e-5; of the pooled errors F_z's (1e-7), the
# others and the phase errors not known there (null)
fits=(--block-rows 500 --prior literature --lambda 1e-8)
splits=("--train-wingbeats 0-4 --validate-wingbeats 5-7" "--validate-records 3")
for k in 0 1; do
  for method in varpro lm; do
    # shellcheck disable=SC2086
    expect 0 "$wb" fit --data ref/*.csv "${fits[@]}" --method $method ${splits[$k]} \
      --json s$k$method.json --out s$k$method.ini
    for n in 2 3; do
      # shellcheck disable=SC2086
      expect 0 mpi "$n" "$wb" fit --data ref/*.csv "${fits[@]}" --method $method ${splits[$k]} \
        --json m$k$method$n.json --out m$k$method$n.ini
      [ "$k" -eq 0 ] || grep -q "^records: 1 validation (3), 4 training$" "$tmp/out" ||
        fail "$n ranks: record split line"
      [ "$k" -eq 1 ] || grep -q "^wingbeats: 25 training (0-4), 15 validation (5-7), 0 left out$" \
        "$tmp/out" || fail "$n ranks: wingbeat split line"
    done
  done
done
json_check "the split fits on 2 and 3 ranks against the serial block runs" <<'PY'
import json
def rel(a, b):
    return 0.0 if a == b else abs(a - b) / max(abs(a), abs(b))
for k in (0, 1):
    for method in ("varpro", "lm"):
        s = json.load(open(f"s{k}{method}.json"))
        assert any(r["fz_validation"] is not None for r in s["records"]), "validation errors"
        for n in (2, 3):
            m = json.load(open(f"m{k}{method}{n}.json"))
            at = (k, method, n)
            assert set(m) == set(s), (at, set(m) ^ set(s))
            assert abs(m["iterations"] - s["iterations"]) <= 1, at
            assert rel(m["cost"], s["cost"]) <= 1e-9, (at, m["cost"], s["cost"])
            assert rel(m["training_rmse_N"], s["training_rmse_N"]) <= 1e-9, at
            assert m["phase_error"] is None and s["phase_error"] is not None, at
            for key, v in m["pooled"].items():
                if key.startswith("fz_"):
                    assert rel(v, s["pooled"][key]) <= 1e-7, (at, key, v, s["pooled"][key])
                else:
                    assert v is None, (at, key)
            assert [r["record"] for r in m["records"]] == [r["record"] for r in s["records"]], at
            for rs, rm in zip(s["records"], m["records"]):
                for key, v in rs.items():
                    if key != "record":
                        assert (v is None) == (rm[key] is None), (at, key)
                        assert v is None or rel(v, rm[key]) <= 1e-7, (at, key, v, rm[key])
            for cs, cm in zip(s["coefficients"], m["coefficients"]):
                assert cs["name"] == cm["name"] and cs["status"] == cm["status"], at
                assert rel(cs["value"], cm["value"]) <= 1e-5, (at, cs["name"])
                if cs["sigma"] is not None:
                    assert rel(cs["sigma"], cm["sigma"]) <= 2e-5, (at, cs["name"])
PY
# a rank whose records all validate: an error, not a hang (exit 1, nothing written)
expect 1 mpi 2 "$wb" fit --data ref/*.csv "${fits[@]}" --validate-records 1,3 --out split.ini
grep -q "rank 1: the split leaves no training sample in this rank's records" "$tmp/err" ||
  { cat "$tmp/err" >&2; fail "a rank without training samples"; }
[ ! -e split.ini ] || fail "a rank without training samples: coefficients written"
# what stays serial: a usage error naming it (exit 2, nothing written)
for opt in "--validate 0.25" "--leave-one-out" "--lambda auto --validate-records 1" \
           "--plot" "--score literature"; do
  # shellcheck disable=SC2086
  expect 2 mpi 2 "$wb" fit --data ref/*.csv --block-rows 500 $opt --json split.json --out split.ini
  first=${opt%% *}
  [ "$first" = "--lambda" ] && first="--lambda auto"
  grep -q "under mpirun the fit takes no $first (serial only" "$tmp/err" ||
    { cat "$tmp/err" >&2; fail "fit under mpirun with $opt"; }
  [ ! -e split.ini ] && [ ! -e split.json ] && [ ! -e fit-Fz.png ] ||
    fail "fit under mpirun with $opt wrote outputs"
done
echo "cli_mpi_test: ok"
