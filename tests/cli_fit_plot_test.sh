#!/usr/bin/env bash
# `wingbeat fit --plot`'s global force plot (IMAGE-global.png, .gp, .dat):
# its layout (one panel row per record up to four records of 20,000 rows in
# all, else a parity plot; none without a global reference), its data (the
# terms' parts by mechanism sum to the QSM's global force to 1e-12 of its
# scale, the reference column is the record's reference force of the wings
# it holds) and the rendering when gnuplot is on PATH; on synthetic records,
# then on the WABBIT bumblebee (--target global) and housefly (one wing,
# default target) runs of ../shared/data, skipped when they are absent.
# Usage: cli_fit_plot_test.sh WINGBEAT
set -u
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/cli_lib.sh"
have_gnuplot=0
if command -v gnuplot >/dev/null 2>&1; then have_gnuplot=1; fi

# check_data DAT RECORD.csv...: the parts sum to the QSM force, the
# reference is the record's right (+ left) global force at that row
check_data() {
  json_check "$1: parts and reference" <<PY
import sys
dat, csvs = "$1", "${*:2}".split()
def table(path):
    names, rows = None, []
    for line in open(path):
        if line.startswith("#"):
            if line.startswith("# record "): names = line[2:].split()
            continue
        if line.strip(): rows.append(line.strip().split())
    return names, rows
def record(path):
    lines = [l for l in open(path) if not l.startswith("#")]
    names = lines[0].strip().split(",")
    return names, [[float(v) for v in l.split(",")] for l in lines[1:]]
names, rows = table(dat)
recs = [record(p) for p in csvs]
col = {n: i for i, n in enumerate(names)}
parts = {c: [i for i, n in enumerate(names) if n.endswith("_%s_N" % c) and not
             n.startswith(("reference", "qsm"))] for c in "xz"}
assert parts["x"] and len(parts["x"]) == len(parts["z"]), names
worst, checked = 0.0, 0
for c in "xz":
    scale = max(abs(float(r[col["qsm_%s_N" % c]])) for r in rows)
    assert scale > 0
    for r in rows:
        total = float(r[col["qsm_%s_N" % c]])
        s = sum(float(r[i]) for i in parts[c])
        worst = max(worst, abs(s - total) / scale)
        rn, rv = recs[int(r[col["record"]])]
        row = rv[int(r[col["row"]])]
        ref = sum(row[rn.index("%s_F%s_g_N" % (side, c))] for side in ("right", "left")
                  if "%s_F%s_g_N" % (side, c) in rn)
        assert float(r[col["reference_%s_N" % c]]) == ref, (r, ref)
        checked += 1
assert worst <= 1e-12, worst
print("%s: %d values, parts - QSM worst %.2e of the scale; reference = the record's" %
      (dat, checked, worst))
PY
}

# check_image PNG: rendered when gnuplot is on PATH, else absent
check_image() {
  if [ "$have_gnuplot" -eq 1 ]; then
    [ -s "$1" ] || fail "gnuplot on PATH but no $1"
  else
    [ ! -e "$1" ] || fail "$1 without gnuplot"
  fi
}
# reported TEXT WHAT: the run's report of the global plot: TEXT on stdout
# when gnuplot rendered it, else the note on stderr naming -global's script
reported() {
  if [ "$have_gnuplot" -eq 1 ]; then
    contains "$tmp/out" "$1" "$2"
  else
    contains "$tmp/err" "the same for -phase and -global" "$2 (without gnuplot, the note)"
  fi
}

# ---- synthetic records: layouts ----------------------------------------------
expect 0 "$bin" dataset reference --insect fruitfly --steps 16 --wingbeats 3 --out "$tmp/r.csv"
for i in 1 2 3 4 5; do cp "$tmp/r.csv" "$tmp/r$i.csv"; done
score() { # score NAME RECORD...: fit --score with the literature set, --plot NAME.png
  local name=$1; shift
  expect 0 "$bin" fit --score conventional-literature --data "$@" --validate 0.34 \
    --plot "$tmp/$name.png"
}
score one "$tmp/r1.csv"
contains "$tmp/one-global.gp" "set multiplot layout 1,2" "one record: one panel row"
reported "one-global.png: the global vertical and horizontal force" "the report"
contains "$tmp/one-global.dat" "# panels:" "one record: panels"
contains "$tmp/one-global.gp" "set object rect" "the validation wingbeat shaded"
check_data "$tmp/one-global.dat" "$tmp/r1.csv"
check_image "$tmp/one-global.png"
score four "$tmp/r1.csv" "$tmp/r2.csv" "$tmp/r3.csv" "$tmp/r4.csv"
contains "$tmp/four-global.gp" "set multiplot layout 4,2" "four records: four panel rows"
[ "$(grep -c '^plot data index 3 ' "$tmp/four-global.gp")" -eq 2 ] ||
  fail "four records: two panels of the fourth"
check_data "$tmp/four-global.dat" "$tmp/r1.csv" "$tmp/r2.csv" "$tmp/r3.csv" "$tmp/r4.csv"
score five "$tmp/r1.csv" "$tmp/r2.csv" "$tmp/r3.csv" "$tmp/r4.csv" "$tmp/r5.csv"
contains "$tmp/five-global.dat" "# parity" "five records: a parity plot"
contains "$tmp/five-global.gp" "240 rows of 5 records" "five records: parity title"
reported "parity plot" "five records: the report says parity"
check_image "$tmp/five-global.png"
# one record of more than 20,000 rows: a parity plot
expect 0 "$bin" dataset reference --insect fruitfly --steps 4096 --wingbeats 6 --out "$tmp/big.csv"
score big "$tmp/big.csv"
contains "$tmp/big-global.dat" "# parity" "24,576 rows: a parity plot"
[ "$(grep -vc '^#' "$tmp/big-global.dat")" -eq 24576 ] || fail "parity: every row"
# without a global reference: no global plot, the others as before
json_check "drop the global columns" <<PY
lines = open("$tmp/r.csv").read().splitlines()
out, names, keep = [], None, None
for l in lines:
    if l.startswith("#"):
        out.append(l)
    elif names is None:
        names = l.split(",")
        keep = [i for i, n in enumerate(names) if not n.endswith(("_g_N", "_g_Nm"))]
        out.append(",".join(names[i] for i in keep))
    else:
        v = l.split(",")
        out.append(",".join(v[i] for i in keep))
open("$tmp/fz-only.csv", "w").write("\n".join(out) + "\n")
PY
if [ -s "$tmp/fz-only.csv" ]; then
  score fzonly "$tmp/fz-only.csv"
  [ ! -e "$tmp/fzonly-global.dat" ] && [ ! -e "$tmp/fzonly-global.gp" ] ||
    fail "no global reference: no global plot"
  [ -s "$tmp/fzonly.gp" ] && [ -s "$tmp/fzonly-phase.gp" ] || fail "no global reference: F_z plots"
  if grep -q "global.png" "$tmp/out"; then fail "no global reference: nothing reported"; fi
fi
# without gnuplot: scripts and data, a note, no images
expect 0 env PATH=/nonexistent "$bin" fit --score conventional-literature --data "$tmp/r1.csv" \
  --plot "$tmp/nognu.png"
[ -s "$tmp/nognu-global.gp" ] && [ -s "$tmp/nognu-global.dat" ] && [ ! -e "$tmp/nognu-global.png" ] ||
  fail "without gnuplot: the global plot's script and data, no image"
contains "$tmp/err" "the same for -phase and -global" "without gnuplot: the note"

# ---- the WABBIT runs ------------------------------------------------------------
shared="$(dirname "$0")/../../shared/data"
if [ ! -d "$shared/wabbit-bumblebee" ] || [ ! -d "$shared/wabbit-housefly" ]; then
  echo "cli_fit_plot_test: note: $shared/wabbit-* absent; skipping the CFD plots"
  echo "cli_fit_plot_test: ok"
  exit 0
fi
expect 0 "$bin" dataset import-wabbit "$shared/wabbit-bumblebee" --out "$tmp/bb.csv" \
  --wing-out "$tmp/bb-wing.ini"
expect 0 "$bin" fit --model embedded:models/lift_drag.ini --init dickinson-1999 --target global \
  --data "$tmp/bb.csv" --train-wingbeats 1 --validate-wingbeats 2 --lambda 1e-6 \
  --out "$tmp/bb-fit.ini" --plot "$tmp/bb.png"
contains "$tmp/bb-global.gp" "set multiplot layout 1,2" "bumblebee: one panel row"
contains "$tmp/bb-global.dat" "translational_x_N" "bumblebee: translational parts"
contains "$tmp/bb-global.dat" "added_mass_z_N" "bumblebee: added-mass parts"
contains "$tmp/bb-global.gp" "force, nondimensional" "bumblebee: its units"
check_data "$tmp/bb-global.dat" "$tmp/bb.csv"
check_image "$tmp/bb-global.png"
expect 0 "$bin" dataset import-wabbit "$shared/wabbit-housefly" --out "$tmp/hf.csv" \
  --wing "$shared/wabbit-housefly/WING_musca_noAlula_planform.ini" --wing-out "$tmp/hf-wing.ini"
expect 0 "$bin" fit --data "$tmp/hf.csv" --prior literature --lambda 0.1 --freeze gamma \
  --out "$tmp/hf-fit.ini" --plot "$tmp/hf.png"
contains "$tmp/hf-global.gp" "set multiplot layout 1,2" "housefly: one panel row"
# one wing: its reference and QSM force alone
check_data "$tmp/hf-global.dat" "$tmp/hf.csv"
check_image "$tmp/hf-global.png"
# both runs jointly: a panel row each
expect 0 "$bin" fit --score conventional-literature --data "$tmp/bb.csv" "$tmp/hf.csv" \
  --plot "$tmp/both.png"
contains "$tmp/both-global.gp" "set multiplot layout 2,2" "two runs: two panel rows"
check_data "$tmp/both-global.dat" "$tmp/bb.csv" "$tmp/hf.csv"
echo "cli_fit_plot_test: ok"
