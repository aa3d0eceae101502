#!/usr/bin/env bash
# `wingbeat sweep` end to end: a grid of optimizations, the same rows on 2
# threads, a run killed mid-way and resumed (the same file as an
# uninterrupted run but for the time column), a failing point reported in
# its row, an insect-and-kinematics eval sweep, Latin hypercube and Sobol
# points, and bad sweep files (exit 1, naming file:line and key, nothing
# written).
# Usage: cli_sweep_test.sh WINGBEAT
set -u
wb=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/cli_lib.sh"
cd "$tmp"

# rows without the last column (time_s), for comparisons
untimed() { sed 's/,[^,]*$//' "$1"; }
rows() { grep -vc '^#\|^point' "$1"; }

cat > grid.ini <<'INI'
[sweep]
problem = hawkmoth-hover-min-power
task = optimize
[parameter.insect.body_mass]
from = 1.2e-3
to = 2.0e-3
count = 5
[parameter.kinematics.frequency]
values = 24 26
INI
expect 0 "$wb" sweep grid.ini
[ -s grid.csv ] && [ -s grid.json ] && [ ! -e grid.csv.partial ] || fail "grid outputs"
[ "$(rows grid.csv)" -eq 10 ] || fail "10 rows expected"
json_check "grid rows" <<'PY'
import csv, json
rows = list(csv.DictReader(l for l in open("grid.csv") if not l.startswith("#")))
assert [int(r["point"]) for r in rows] == list(range(10))
# the first parameter varies slowest
assert [float(r["insect.body_mass"]) for r in rows[:4]] == [1.2e-3, 1.2e-3, 1.4e-3, 1.4e-3], rows[:4]
assert [float(r["kinematics.frequency"]) for r in rows[:2]] == [24, 26]
for r in rows:
    assert r["status"] == "ok", r
    weight = float(r["insect.body_mass"]) * 9.81
    assert abs(float(r["c_weight_support"]) - weight) < 1e-6 * weight, r
    assert abs(float(r["lift_N"]) - weight) < 1e-6 * weight, r
    assert float(r["objective_power"]) == float(r["power_W"])
# heavier is dearer at either frequency
for f in ("24", "26"):
    p = [float(r["objective_power"]) for r in rows if r["kinematics.frequency"] == f]
    assert all(a < b for a, b in zip(p, p[1:])), p
s = json.load(open("grid.json"))
assert s["points"] == 10 and s["succeeded"] == 10 and s["failed"] == 0
best = min(rows, key=lambda r: float(r["objective_power"]))
assert s["best"]["point"] == int(best["point"])
assert s["best"]["objective"] == float(best["objective_power"])
PY

# a point that is the shipped problem itself: what `wingbeat optimize` finds,
# to the bit (its second point reuses the first's evaluator; the command
# builds its own)
expect 0 "$wb" optimize hawkmoth-hover-min-power --summary opt.json
printf '[sweep]\nproblem = hawkmoth-hover-min-power\n[parameter.insect.body_mass]\nvalues = 1.4e-3 1.6e-3\n' > same.ini
expect 0 "$wb" sweep same.ini
json_check "the shipped problem as a point" <<'PY'
import csv, json
row = list(csv.DictReader(l for l in open("same.csv") if not l.startswith("#")))[1]
opt = json.load(open("opt.json"))
assert float(row["objective_power"]) == opt["objective"]["value"], (row, opt["objective"])
for v in opt["variables"]:
    x = float(row["x_" + v["name"]])
    assert x == v["value"], (v, x) # radians in both
PY

# two threads: the same rows in the same order
expect 0 "$wb" sweep grid.ini --jobs 2 --out j2.csv --summary j2.json
cmp <(untimed grid.csv) <(untimed j2.csv) || fail "--jobs 2 rows differ from the serial ones"

# killed mid-run and resumed: the rows of an uninterrupted run
cat > long.ini <<'INI'
[sweep]
problem = robot-stroke
task = optimize
design = lhs
points = 40
seed = 7
[parameter.insect.body_mass]
lower = 1.0e-3
upper = 2.0e-3
INI
expect 0 "$wb" sweep long.ini --out full.csv --summary full.json
"$wb" sweep long.ini --out cut.csv --summary cut.json >/dev/null 2>&1 &
pid=$!
for _ in $(seq 3000); do # up to 30 s (a sanitizer build is slow)
  [ -e cut.csv.partial ] && [ "$(rows cut.csv.partial)" -ge 5 ] && break
  sleep 0.01
done
kill -9 "$pid" 2>/dev/null; disown "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
[ -e cut.csv ] && fail "the sweep finished before it was killed (make it longer)"
done_rows=$(rows cut.csv.partial)
[ "$done_rows" -ge 5 ] && [ "$done_rows" -lt 40 ] || fail "killed with $done_rows rows"
printf '%s' "$done_rows,0.0012" >> cut.csv.partial # a row cut by the kill
expect 0 "$wb" sweep long.ini --out cut.csv --summary cut.json
grep -q "($done_rows resumed)" "$tmp/out" || fail "resume did not keep the $done_rows rows"
cmp <(untimed full.csv) <(untimed cut.csv) || fail "resumed rows differ from an uninterrupted run"
[ ! -e cut.csv.partial ] || fail "partial file left after the resumed run"
json_check "resumed summary" <<'PY'
import json
a, b = json.load(open("full.json")), json.load(open("cut.json"))
assert b["resumed"] > 0 and a["resumed"] == 0
for k in ("points", "succeeded", "failed", "best", "evaluations"):
    assert a[k] == b[k], (k, a[k], b[k])
PY
# run again when finished: nothing to run, the same file
cp cut.csv cut-before.csv
expect 0 "$wb" sweep long.ini --out cut.csv --summary cut.json
grep -q "40 points (40 resumed)" "$tmp/out" || fail "a finished sweep ran again"
cmp cut.csv cut-before.csv || fail "a finished sweep's file changed"
# a partial file of another sweep is refused, and kept
head -8 full.csv > other.csv.partial
sed 's/seed = 7/seed = 8/' long.ini > other.ini
expect 1 "$wb" sweep other.ini
grep -q "other.csv.partial: written by another sweep" "$tmp/err" || fail "other sweep's partial file"

# Latin hypercube: one point in each of the 40 strata
json_check "latin hypercube strata" <<'PY'
import csv
rows = [r for r in csv.DictReader(l for l in open("full.csv") if not l.startswith("#"))]
strata = sorted(int((float(r["insect.body_mass"]) - 1e-3) / 1e-3 * 40) for r in rows)
assert strata == list(range(40)), strata
PY

# a bad value fails its point only, with the reason in its row
cat > bad.ini <<'INI'
[sweep]
problem = robot-stroke
[parameter.insect.body_mass]
values = 1.5e-3 -1 1.6e-3
INI
expect 0 "$wb" sweep bad.ini
json_check "failing point" <<'PY'
import csv, json
rows = list(csv.DictReader(l for l in open("bad.csv") if not l.startswith("#")))
assert [r["status"] for r in rows] == ["ok", "error", "ok"], [r["status"] for r in rows]
assert "insect.body_mass = -1" in rows[1]["message"] and "> 0" in rows[1]["message"], rows[1]
objective = next(k for k in rows[1] if k.startswith("objective_"))
assert rows[1][objective] == "nan"
s = json.load(open("bad.json"))
assert s["succeeded"] == 2 and s["failed"] == 1
PY

# a swept kinematics parameter that is a variable starts the variable there;
# a start outside its bounds fails that point
printf '[sweep]\nproblem = hawkmoth-hover-min-power\n[parameter.kinematics.positional.amplitude_deg]\nvalues = 60 80\n' > kb.ini
expect 0 "$wb" sweep kb.ini
grep -q '^1,80,error,.*variable positional.amplitude: start 1.39626340159546.* outside its bounds' kb.csv ||
  fail "a variable's start outside its bounds"
grep -q '^0,60,ok,' kb.csv || fail "a variable's start inside its bounds"

# an insect with kinematics, evaluated: forces grow as the frequency squared
cat > eval.ini <<'INI'
[sweep]
insect = hawkmoth
design = list
[parameter.kinematics.frequency]
values = 20 40
[parameter.kinematics.positional.amplitude_deg]
values = 60 60
INI
expect 0 "$wb" sweep eval.ini
json_check "eval sweep" <<'PY'
import csv, math
rows = list(csv.DictReader(l for l in open("eval.csv") if not l.startswith("#")))
assert [r["status"] for r in rows] == ["ok", "ok"]
assert float(rows[0]["x_frequency"]) == 20 and float(rows[1]["x_frequency"]) == 40
ratio = float(rows[1]["lift_N"]) / float(rows[0]["lift_N"])
assert 3.5 < ratio < 4.5, ratio
assert rows[0]["evaluations"] == "1"
PY

# Sobol points in the unit square: the first of the sequence, unshifted
cat > sobol.ini <<'INI'
[sweep]
insect = hawkmoth
design = sobol
points = 4
[parameter.insect.body_mass]
lower = 0
upper = 1
[parameter.insect.density]
lower = 0
upper = 1
INI
expect 0 "$wb" sweep sobol.ini
json_check "sobol points" <<'PY'
import csv
rows = list(csv.DictReader(l for l in open("sobol.csv") if not l.startswith("#")))
pts = [(float(r["insect.body_mass"]), float(r["insect.density"])) for r in rows]
assert pts == [(0.5, 0.5), (0.25, 0.75), (0.75, 0.25), (0.125, 0.625)], pts
PY

# bad sweep files: exit 1, file:line: [section] key, nothing written
bad_spec() { # bad_spec NAME EXPECTED-MESSAGE: sweeps NAME.ini (already written)
  expect 1 "$wb" sweep "$1.ini"
  grep -qF -- "$2" "$tmp/err" || { cat "$tmp/err" >&2; fail "$1: message '$2'"; }
  [ ! -e "$1.csv" ] && [ ! -e "$1.csv.partial" ] && [ ! -e "$1.json" ] || fail "$1: output written"
}
printf '[sweep]\nproblem = robot-stroke\nbogus = 1\n[parameter.insect.body_mass]\nvalues = 1\n' > b1.ini
bad_spec b1 "b1.ini:3: [sweep]: unknown key 'bogus'"
printf '[sweep]\nproblem = robot-stroke\n[parameter.insect.wingspan]\nvalues = 1\n' > b2.ini
bad_spec b2 "b2.ini:3: [parameter.insect.wingspan]: not an insect key"
printf '[sweep]\nproblem = robot-stroke\ndesign = random\n[parameter.insect.body_mass]\nvalues = 1\n' > b3.ini
bad_spec b3 "b3.ini:3: [sweep] design: must be one of: grid list lhs sobol"
printf '[sweep]\nproblem = robot-stroke\ninsect = hawkmoth\n[parameter.insect.body_mass]\nvalues = 1\n' > b4.ini
bad_spec b4 "give either \`problem\` or \`insect\`"
printf '[sweep]\nproblem = robot-stroke\ndesign = list\n[parameter.insect.body_mass]\nvalues = 1 2\n[parameter.insect.gravity]\nvalues = 1\n' > b5.ini
bad_spec b5 "b5.ini:7: [parameter.insect.gravity] values: design = list needs as many values"
printf '[sweep]\nproblem = no-such-problem\n[parameter.insect.body_mass]\nvalues = 1\n' > b6.ini
bad_spec b6 "b6.ini:2: [sweep] problem: no shipped problem"
printf '[sweep]\nproblem = robot-stroke\n[parameter.variable.nothing.lower]\nvalues = 1\n' > b7.ini
bad_spec b7 "b7.ini:3: [parameter.variable.nothing.lower]: no such [variable.NAME]"
printf '[sweep]\nproblem = robot-stroke\n[parameter.insect.body_mass]\nfrom = 1\nto = 2\n' > b8.ini
bad_spec b8 "b8.ini:3: [parameter.insect.body_mass]: missing key 'count'"
printf '[sweep]\nproblem = robot-stroke\n[parameter.insect.body_mass_deg]\nvalues = 1\n' > b9.ini
bad_spec b9 "not an angle"
printf '[sweep]\nproblem = robot-stroke\n' > b10.ini
bad_spec b10 "b10.ini: no [parameter.NAME] section"
printf '[sweep]\nproblem = robot-stroke\n[parameter.insect.body_mass]\nfrom = 1\nto = 2\ncount = 1000000000\n' > b14.ini
bad_spec b14 "b14.ini:6: [parameter.insect.body_mass] count: must be 2 ... 1e8"
# a seed out of range is refused before it is converted (UBSan found the
# conversion of -1e300 done first)
for s in -1e300 1e300 -1 2.5 nan; do
  printf '[sweep]\nproblem = robot-stroke\nseed = %s\n[parameter.insect.body_mass]\nvalues = 1\n' "$s" > b16.ini
  why="must be an integer >= 0"
  [ "$s" = nan ] && why="value is NaN or infinite"
  bad_spec b16 "b16.ini:3: [sweep] seed: $why"
done
# the table of points is bounded too: parameters of one value add columns,
# not points (this one would have taken 2.4 GB)
printf '[sweep]\nproblem = robot-stroke\n[parameter.insect.body_mass]\nfrom = 1\nto = 2\ncount = 10000\n[parameter.insect.density]\nfrom = 1\nto = 2\ncount = 10000\n[parameter.insect.gravity]\nvalues = 9.81\n' > b15.ini
bad_spec b15 "b15.ini: 100000000 points of 3 parameters: more than 1e8 values in the table of points"
# a sweep file is an input like any other (wingbeat/io.h): a regular file
# only, refused at once (a FIFO without a writer would block, /dev/zero never
# end), and a NUL byte names its line (the rest of the file was dropped: the
# unknown key after it went unnoticed)
printf '[sweep]\nproblem = robot-stroke\n[parameter.insect.body_mass]\nvalues = 1\0 junk\nbogus = 1\n' > b11.ini
bad_spec b11 "b11.ini:4: NUL byte"
mkdir b12.ini
bad_spec b12 "b12.ini: not a regular file (a directory)"
mkfifo b13.ini
bad_spec b13 "b13.ini: not a regular file (a FIFO)"
expect 1 "$wb" sweep /dev/zero --out dz.csv
grep -qF "/dev/zero: not a regular file (a device)" "$tmp/err" || fail "sweep /dev/zero: $(cat "$tmp/err")"
expect 1 "$wb" sweep no-such.ini
grep -qF "no-such.ini: cannot open: No such file or directory" "$tmp/err" ||
  fail "sweep no-such.ini: $(cat "$tmp/err")"
expect 2 "$wb" sweep
expect 2 "$wb" sweep grid.ini --jobs 0
echo "cli_sweep_test: ok"
