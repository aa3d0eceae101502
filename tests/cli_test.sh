#!/usr/bin/env bash
# Command-line behaviour of `wingbeat`: help, version, the default
# `wingbeat kinematics` and `wingbeat eval` runs and their outputs (CSV,
# JSON, plot, derivative check), exit codes 1 (failure) and 2 (usage),
# atomic output files, discover -> fit -> eval with extra terms.
# Usage: tests/cli_test.sh PATH/TO/wingbeat
set -u
bin=${1:?usage: cli_test.sh PATH/TO/wingbeat}
[ -x "$bin" ] || { echo "cli_test: $bin is not an executable" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# expect CODE CMD...: runs CMD with stdout/stderr in $tmp/out, $tmp/err.
expect() {
  local want=$1
  shift
  "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  [ "$got" -eq "$want" ] || fail "'$*' exited $got, expected $want; stderr: $(cat "$tmp/err")"
}

contains() { # FILE TEXT WHAT
  grep -qF -- "$2" "$1" || fail "$3: '$2' not in $(basename "$1"): $(head -c 400 "$1")"
}

expect 0 "$bin" --help
contains "$tmp/out" "kinematics" "wingbeat --help lists subcommands"
expect 0 "$bin" --version
contains "$tmp/out" "wingbeat " "--version"
expect 2 "$bin"
expect 2 "$bin" no-such-subcommand
contains "$tmp/err" "unknown subcommand" "unknown subcommand message"

expect 0 "$bin" kinematics --help
contains "$tmp/out" "--steps" "kinematics --help lists options"

# The default: one wingbeat of the embedded hovering hawkmoth, CSV on stdout.
expect 0 "$bin" kinematics
contains "$tmp/out" "# insect=hawkmoth" "default header"
contains "$tmp/out" "# frequency_hz=25" "default header"
contains "$tmp/out" "t_s,pos_rad,ele_rad,fea_rad" "column names"
rows=$(grep -vc '^#' "$tmp/out")
[ "$rows" -eq 101 ] || fail "default run: $rows lines (header + 100 rows expected)"

expect 0 "$bin" kinematics --insect fruitfly --steps 8 --side both --point 0,0.002
contains "$tmp/out" "right_pos_rad" "--side both prefixes"
contains "$tmp/out" "left_Re_y" "--side both prefixes"

# Usage errors: exit 2.
expect 2 "$bin" kinematics --steps 0
contains "$tmp/err" "--steps" "bad --steps message"
expect 2 "$bin" kinematics --steps
expect 2 "$bin" kinematics --side middle
expect 2 "$bin" kinematics --point 1
expect 2 "$bin" kinematics --bogus
expect 2 "$bin" kinematics stray-argument

# Failures: exit 1 with a message naming the file.
expect 1 "$bin" kinematics --kinematics /nonexistent/hover.ini
contains "$tmp/err" "wingbeat kinematics: " "failure prefix"
contains "$tmp/err" "/nonexistent/hover.ini" "failure names the file"
expect 1 "$bin" kinematics --insect no_such_insect
contains "$tmp/err" "hawkmoth" "unknown insect lists the shipped ones"
printf '[kinematics]\nfrequency = 25\nbogus = 1\n' >"$tmp/bad.ini"
expect 1 "$bin" kinematics --kinematics "$tmp/bad.ini"
contains "$tmp/err" "$tmp/bad.ini:" "parse error names the file"

# --out writes the file atomically and prints a summary.
expect 0 "$bin" kinematics --out "$tmp/k.csv"
[ -s "$tmp/k.csv" ] || fail "--out did not write $tmp/k.csv"
contains "$tmp/out" "stroke amplitude" "summary on stdout"
contains "$tmp/k.csv" "t_s," "--out file has the columns"

# A failing run leaves no file (and no temporary) behind.
expect 1 "$bin" kinematics --kinematics /nonexistent/hover.ini --out "$tmp/none.csv"
[ ! -e "$tmp/none.csv" ] || fail "failed run left $tmp/none.csv"
expect 1 "$bin" kinematics --out "$tmp/no-such-dir/k.csv"
leftovers=$(find "$tmp" -name '*.tmp.*' | wc -l)
[ "$leftovers" -eq 0 ] || fail "temporary files left behind"

# ---- wingbeat eval ----------------------------------------------------------

expect 0 "$bin" --help
contains "$tmp/out" "eval" "wingbeat --help lists eval"
expect 0 "$bin" eval --help
contains "$tmp/out" "--check-derivatives" "eval --help lists options"

# The default: the hovering hawkmoth, conventional model, summary on stdout.
expect 0 "$bin" eval
contains "$tmp/out" "lift (+z_g)" "eval prints the lift"
contains "$tmp/out" "body weight" "eval prints lift / weight"
contains "$tmp/out" "hawkmoth" "eval names the insect"
contains "$tmp/out" "specific power" "eval prints the specific power"
contains "$tmp/out" "mechanism shares" "eval prints the mechanism shares"
grep -q "of the mean lift (more than" "$tmp/err" && fail "eval warns of shares below a quarter"

# A quarter of the lift or more from added mass (am_trans = am_rot = 4): a warning on
# stderr, exit 0; the shares in the JSON summary, added_mass with both parts
# under potential flow.
printf '[coefficients]\nmodel = conventional\n[beta]\ntc1 = -2.70\ntc2 = -0.183\ntd = 3.4\nrc = 1.57\nrd = 3.4\nam_trans = 4\nam_rot = 4\n' >"$tmp/am4.ini"
expect 0 "$bin" eval --coefficients "$tmp/am4.ini" --summary "$tmp/am4.json"
contains "$tmp/err" "the added mass supplies" "eval warns of added mass above a quarter of the lift"
contains "$tmp/am4.json" '"mechanism_shares"' "eval --summary has the mechanism shares"
contains "$tmp/am4.json" '"added_mass":' "eval --summary has the added-mass share"
expect 0 "$bin" eval --model potential_am --coefficients "$tmp/am4.ini"
contains "$tmp/out" "added_mass_inplane" "eval prints the potential-flow added mass's in-plane share"
contains "$tmp/out" "added mass potential_flow" "eval prints the added-mass option"
grep -q "the added mass supplies" "$tmp/err" && fail "potential-flow added mass warned (its mean lift is zero)"

# --out: the CSV's header has the expected columns; --terms adds the parts.
expect 0 "$bin" eval --steps 40 --out "$tmp/f.csv" --terms
contains "$tmp/out" "wrote $tmp/f.csv" "eval --out reports the file"
contains "$tmp/f.csv" "# insect=hawkmoth" "eval CSV metadata"
contains "$tmp/f.csv" "# model_kind=conventional" "eval CSV metadata"
contains "$tmp/f.csv" "# coefficients=embedded:coefficients/conventional-literature.ini" \
  "eval CSV metadata"
contains "$tmp/f.csv" "# provenance.source=" "eval CSV provenance"
contains "$tmp/f.csv" "# steps=40" "eval CSV metadata"
contains "$tmp/f.csv" "# mode=representative" "eval CSV metadata"
header=$(grep -v '^#' "$tmp/f.csv" | head -n 1)
for col in t_s right_Fz_N right_F_g_x_N right_F_g_y_N right_F_g_z_N right_M_hinge_x_Nm \
  right_M_hinge_y_Nm right_M_hinge_z_Nm right_power_W left_Fz_N left_F_g_z_N \
  left_M_hinge_z_Nm left_power_W right_Fz_tc_N right_Fz_am_N left_Fz_rd_N; do
  case ",$header," in
  *",$col,"*) ;;
  *) fail "eval CSV header lacks $col: $header" ;;
  esac
done
rows=$(grep -vc '^#' "$tmp/f.csv")
[ "$rows" -eq 41 ] || fail "eval --steps 40: $rows lines (header + 40 rows expected)"
expect 0 "$bin" eval --steps 8 --out "$tmp/f8.csv"
grep -v '^#' "$tmp/f8.csv" | head -n 1 | grep -q '_Fz_tc_N' &&
  fail "eval without --terms wrote term columns"

# --summary writes valid JSON.
expect 0 "$bin" eval --model data_driven --steps 40 --summary "$tmp/s.json"
if command -v python3 >/dev/null 2>&1; then
  python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d["lift_N"] > 0 and d["model_kind"] == "data_driven"' \
    "$tmp/s.json" || fail "eval --summary: not valid JSON with lift_N > 0: $(head -c 400 "$tmp/s.json")"
else
  contains "$tmp/s.json" '"lift_N":' "eval JSON summary"
  contains "$tmp/s.json" '"lift_to_weight":' "eval JSON summary"
fi
# --summary - puts the JSON on stdout.
expect 0 "$bin" eval --steps 8 --summary -
contains "$tmp/out" '"power_positive_W":' "eval --summary - on stdout"

# --check-derivatives passes on the shipped models.
expect 0 "$bin" eval --steps 16 --check-derivatives
contains "$tmp/out" "worst relative error" "eval --check-derivatives report"
contains "$tmp/out" "passed" "eval --check-derivatives passes"
expect 0 "$bin" eval --steps 16 --model data-driven --check-derivatives
contains "$tmp/out" "passed" "eval --check-derivatives passes (data-driven)"
contains "$tmp/out" "Fz / kinematics" "eval --check-derivatives checks the kinematic derivatives"
contains "$tmp/out" "Fz / coefficients" "eval --check-derivatives checks the coefficient derivatives"
# at zero body speed with Wagner terms on, on hovering kinematics whose
# stroke reversals make the tc Wagner terms kink along the body speeds
# (tests/data/hover-reversal.ini): the kink samples are flagged as one-sided,
# the rest compared (the thrust along body.vertical.mean was 2 % off)
kinks="$(dirname "$0")/data/hover-reversal.ini"
for mode in representative blade-element; do
  expect 0 "$bin" eval --kinematics "$kinks" --model data_driven \
    --coefficients embedded:coefficients/synthetic-truth.ini --mode "$mode" --check-derivatives
  contains "$tmp/out" "passed" "eval --check-derivatives passes at zero body speed ($mode)"
  contains "$tmp/out" "at a kink of a tc Wagner term" \
    "eval --check-derivatives flags the kink at zero body speed ($mode)"
  contains "$tmp/out" "one-sided by nature" "eval --check-derivatives says why ($mode)"
done

# --plot: rendered with gnuplot when it is on PATH; otherwise a note, exit 0.
expect 0 "$bin" eval --steps 16 --plot "$tmp/p.svg"
[ -s "$tmp/p.gp" ] && [ -s "$tmp/p.dat" ] || fail "eval --plot wrote no script or data"
# its data: the global force of both wings and the vertical force and the
# thrust by term (global frame), whose parts sum to the vertical force and to
# the thrust, also with a lift_drag model's in-plane force
sums_ok() { # DAT: columns 8.. are n vertical parts, then n thrust parts
  awk '!/^#/ { n = (NF - 7) / 2; v = 0; h = 0
               for (c = 8; c < 8 + n; c++) v += $c
               for (c = 8 + n; c <= NF; c++) h += $c
               a = ($3 < 0 ? -$3 : $3) + ($4 < 0 ? -$4 : $4) + 1e-12
               if ((v - $3) ^ 2 > (1e-8 * a) ^ 2 || (h - $4) ^ 2 > (1e-8 * a) ^ 2) bad++ }
       END { exit bad > 0 }' "$1"
}
grep -q '^# t_s t_over_T vertical_N thrust_N side_N right_Fz_N left_Fz_N vertical_tc_N' "$tmp/p.dat" ||
  fail "eval --plot: data columns"
grep -q ' thrust_tc_N' "$tmp/p.dat" || fail "eval --plot: thrust columns"
sums_ok "$tmp/p.dat" || fail "eval --plot: term parts do not sum to the vertical force and thrust"
expect 0 "$bin" eval --steps 16 --model lift_drag --coefficients dickinson-1999 --plot "$tmp/ld.svg"
sums_ok "$tmp/ld.dat" || fail "eval --plot lift_drag: term parts (with the in-plane force) do not sum"
if command -v gnuplot >/dev/null 2>&1; then
  [ -s "$tmp/p.svg" ] || fail "eval --plot: gnuplot on PATH but no $tmp/p.svg"
fi
rm -f "$tmp/p.svg" "$tmp/p.gp" "$tmp/p.dat"
expect 0 env PATH=/nonexistent "$bin" eval --steps 16 --plot "$tmp/p.png"
contains "$tmp/err" "gnuplot is not on PATH" "eval --plot without gnuplot notes it"
[ -s "$tmp/p.gp" ] || fail "eval --plot without gnuplot wrote no script"
[ ! -e "$tmp/p.png" ] || fail "eval --plot without gnuplot left an image"
expect 2 "$bin" eval --plot "$tmp/p.jpg"

# Usage errors: exit 2.
expect 2 "$bin" eval --steps 0
contains "$tmp/err" "--steps" "eval bad --steps message"
expect 2 "$bin" eval --mode sideways
expect 2 "$bin" eval --terms
expect 2 "$bin" eval --bogus
expect 2 "$bin" eval --steps

# Failures: exit 1 naming the file; no output file left behind.
printf '[model]\nkind = conventional\n[terms]\nno_such_term = on\n' >"$tmp/badmodel.ini"
expect 1 "$bin" eval --model "$tmp/badmodel.ini" --out "$tmp/bad.csv" --summary "$tmp/bad.json"
contains "$tmp/err" "wingbeat eval: " "eval failure prefix"
contains "$tmp/err" "$tmp/badmodel.ini:" "eval bad model names the file"
[ ! -e "$tmp/bad.csv" ] || fail "failed eval left $tmp/bad.csv"
[ ! -e "$tmp/bad.json" ] || fail "failed eval left $tmp/bad.json"
expect 1 "$bin" eval --model /nonexistent/model.ini
contains "$tmp/err" "/nonexistent/model.ini" "eval missing model names the file"
expect 1 "$bin" eval --model no_such_model
contains "$tmp/err" "data_driven" "eval unknown model lists the shipped ones"
expect 1 "$bin" eval --model data_driven --coefficients conventional-literature
contains "$tmp/err" "conventional-literature.ini" "eval wrong coefficient kind names the file"
expect 1 "$bin" eval --out "$tmp/no-such-dir/f.csv"
leftovers=$(find "$tmp" -name '*.tmp.*' | wc -l)
[ "$leftovers" -eq 0 ] || fail "eval left temporary files behind"

# Every shipped insect with both models, in both modes.
for insect in hawkmoth fruitfly bumblebee; do
  for model in conventional data_driven; do
    expect 0 "$bin" eval --insect "$insect" --model "$model" --steps 40 --out "$tmp/$insect-$model.csv"
    contains "$tmp/out" "lift (+z_g)" "eval $insect $model"
  done
  expect 0 "$bin" eval --insect "$insect" --steps 16 --mode blade-element
done

# wingbeat dataset reference: synthetic reference forces (not CFD).
expect 0 "$bin" dataset --help
contains "$tmp/out" "reference" "dataset --help lists reference"
expect 0 "$bin" dataset reference --help
contains "$tmp/out" "NOT CFD" "reference --help says the files are not CFD"
expect 0 "$bin" dataset reference --insect fruitfly --steps 16 --wingbeats 2 --out "$tmp/ref.csv"
contains "$tmp/ref.csv" "# synthetic=1" "reference output is marked synthetic"
contains "$tmp/ref.csv" "# truth_coefficients=embedded:coefficients/synthetic-truth.ini" "default truth"
contains "$tmp/ref.csv" "right_Fz_N" "reference F_z column"
contains "$tmp/ref.csv" "left_Mz_g_Nm" "reference moment column"
rows=$(grep -v '^#' "$tmp/ref.csv" | wc -l)
[ "$rows" -eq 33 ] || fail "reference --steps 16 --wingbeats 2: $rows lines (header + 32 rows expected)"
expect 0 "$bin" dataset reference --data "$tmp/ref.csv" --stall 0.3 --noise 0.01 --seed 3 --out "$tmp/ref2.csv"
contains "$tmp/ref2.csv" "# stall=A=0.3,alpha0_deg=45,width_deg=20" "reference --stall metadata"
contains "$tmp/ref2.csv" "# noise_seed=3" "reference --seed metadata"
mkdir -p "$tmp/refdir"
expect 0 "$bin" dataset reference --data "$tmp/ref.csv" "$tmp/ref2.csv" --noise 0.01 --seed 3 --out "$tmp/refdir"
contains "$tmp/refdir/ref2.csv" "# noise_seed=4" "the second record gets seed S + 1"
expect 0 "$bin" dataset info "$tmp/refdir/ref.csv"
contains "$tmp/out" "synthetic" "dataset info shows synthetic"
grep -v '^# insect=' "$tmp/ref.csv" > "$tmp/ref-noinsect.csv"
expect 1 "$bin" dataset reference --data "$tmp/ref-noinsect.csv" --out "$tmp/x.csv"
contains "$tmp/err" "give --insect" "record without insect metadata"
expect 0 "$bin" dataset reference --data "$tmp/ref-noinsect.csv" --insect fruitfly --out "$tmp/x.csv"
expect 2 "$bin" dataset reference --insect fruitfly
contains "$tmp/err" "--out" "reference without --out"
expect 2 "$bin" dataset reference --kinematics k.ini --data "$tmp/ref.csv" --out "$tmp/x.csv"
expect 2 "$bin" dataset reference --stall 1.5 --out "$tmp/x.csv"
expect 2 "$bin" dataset reference --stall 0.3,45 --out "$tmp/x.csv"
expect 2 "$bin" dataset reference --noise -1 --out "$tmp/x.csv"
expect 2 "$bin" dataset reference --steps 0 --out "$tmp/x.csv"
expect 2 "$bin" dataset reference --data "$tmp/ref.csv" --wingbeats 2 --out "$tmp/x.csv"
expect 2 "$bin" dataset reference "$tmp/ref.csv" --out "$tmp/x.csv"
expect 2 "$bin" dataset reference --out "$tmp/refdir"
expect 1 "$bin" dataset reference --data "$tmp/no-such.csv" --out "$tmp/x.csv"
contains "$tmp/err" "no-such.csv" "missing record named"
expect 1 "$bin" dataset reference --coefficients conventional-literature --out "$tmp/x.csv"
contains "$tmp/err" "conventional-literature.ini" "wrong coefficient kind names the file"
expect 1 "$bin" dataset reference --insect fruitfly --steps 8 --out "$tmp/no-such-dir/f.csv"
leftovers=$(find "$tmp" -name '*.tmp.*' | wc -l)
[ "$leftovers" -eq 0 ] || fail "dataset reference left temporary files behind"

# fit --train-wingbeats / --validate-wingbeats: wingbeats named by index,
# in place of the random --validate split (both together is a usage error).
expect 0 "$bin" dataset reference --insect fruitfly --steps 16 --wingbeats 4 --out "$tmp/fit-ref.csv"
expect 0 "$bin" fit --model conventional --data "$tmp/fit-ref.csv" --train-wingbeats 0-2 \
  --validate-wingbeats 3 --lambda auto --out "$tmp/fit-coef.ini"
contains "$tmp/out" "3 training (0-2), 1 validation (3)" "fit --train-wingbeats split"
[ -s "$tmp/fit-coef.ini" ] || fail "fit --train-wingbeats wrote no coefficient file"
# the evaluator reads the fitted coefficient file
expect 0 "$bin" eval --insect fruitfly --model conventional --coefficients "$tmp/fit-coef.ini" \
  --steps 16 --out "$tmp/fit-eval.csv"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" --validate 0.25 --train-wingbeats 0 \
  --validate-wingbeats 1 --out "$tmp/x.ini"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" --train-wingbeats 0 --out "$tmp/x.ini"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" --train-wingbeats 0-x --validate-wingbeats 1 --out "$tmp/x.ini"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" --train-wingbeats 0-2 --validate-wingbeats 2 --out "$tmp/x.ini"
expect 1 "$bin" fit --data "$tmp/fit-ref.csv" --train-wingbeats 0 --validate-wingbeats 9 --out "$tmp/x.ini"
contains "$tmp/err" "matches none" "fit --validate-wingbeats with no such wingbeat"
# --memory-limit: a dense solver above it gives way to the block path, said
# in the output, the same fit as --block-rows 4096 (12,000 samples: the
# blocks need less); without the option (half the physical memory) the fit
# stays dense, and so it does above the limit where the blocks would need
# more (the 128 samples of fit-ref.csv); a bad limit is a usage error
expect 0 "$bin" dataset reference --insect fruitfly --steps 100 --wingbeats 60 --out "$tmp/fit-big.csv"
for m in lm varpro; do
  expect 0 "$bin" fit --data "$tmp/fit-big.csv" --method $m --lambda 1e-6 --memory-limit 1M \
    --out "$tmp/fit-auto-$m.ini"
  contains "$tmp/out" "the block path, --block-rows 4096" "fit --memory-limit picks the block path"
  contains "$tmp/out" "over the limit of 1.049 MB (--memory-limit)" "fit --memory-limit names the limit"
  expect 0 "$bin" fit --data "$tmp/fit-big.csv" --method $m --lambda 1e-6 --block-rows 4096 \
    --out "$tmp/fit-blocks-$m.ini"
  [ "$(grep '^cost' "$tmp/fit-auto-$m.ini")" = "$(grep '^cost' "$tmp/fit-blocks-$m.ini")" ] ||
    fail "fit --memory-limit $m: not the --block-rows 4096 fit"
  expect 0 "$bin" fit --data "$tmp/fit-big.csv" --method $m --lambda 1e-6 --out "$tmp/fit-dense-$m.ini"
  grep -q "^memory:" "$tmp/out" && fail "fit without --memory-limit left the dense solver"
  expect 0 "$bin" fit --data "$tmp/fit-ref.csv" --method $m --lambda 1e-6 --memory-limit 1K \
    --out "$tmp/fit-small-$m.ini"
  grep -q "^memory:" "$tmp/out" && fail "fit --memory-limit took blocks that need more"
done
for bad in 0 -5 12X K 1e400; do
  expect 2 "$bin" fit --data "$tmp/fit-ref.csv" --memory-limit "$bad" --out "$tmp/x.ini"
  contains "$tmp/err" "--memory-limit: '$bad' is not a positive number of bytes" "fit --memory-limit $bad"
done
[ ! -e "$tmp/x.ini" ] || fail "fit with a bad --memory-limit wrote coefficients"
# a fit of six records with long names writes a coefficient file that eval
# --coefficients and fit --init read back: the data provenance lists every
# data file with its hash, in order, on one line
long=record-with-a-long-descriptive-name-for-the-provenance-line
for i in 1 2 3 4 5 6; do cp "$tmp/fit-ref.csv" "$tmp/$long-$i.csv"; done
expect 0 "$bin" fit --model conventional --data "$tmp/$long"-[1-6].csv --lambda 1e-6 \
  --out "$tmp/fit-six.ini"
[ "$(grep -c '^data = ' "$tmp/fit-six.ini")" -eq 1 ] || fail "fit of six records: one data line"
h='(fnv1a64:[0-9a-f]\{16\})'
all="$long-1.csv $h, $long-2.csv $h, $long-3.csv $h, $long-4.csv $h, $long-5.csv $h"
grep -q "^data = $all, $long-6.csv $h$" "$tmp/fit-six.ini" ||
  { cat "$tmp/fit-six.ini" >&2; fail "fit of six records: data provenance"; }
for i in 1 2 3 4 5 6; do
  grep "^data = " "$tmp/fit-six.ini" | grep -qF "$long-$i.csv (fnv1a64:" ||
    fail "fit of six records: data file $i in the provenance"
done
! grep -q '\.\.\.' "$tmp/fit-six.ini" || fail "fit of six records: no '...' in the provenance"
expect 0 "$bin" eval --insect fruitfly --model conventional --coefficients "$tmp/fit-six.ini" \
  --steps 16 --out "$tmp/fit-six-eval.csv"
# eval read the data provenance back whole: its CSV header repeats it
[ "$(grep '^# provenance\.data=' "$tmp/fit-six-eval.csv")" = \
  "# provenance.data=$(sed -n 's/^data = //p' "$tmp/fit-six.ini")" ] ||
  fail "fit of six records: eval --coefficients reads the data provenance back"
expect 0 "$bin" fit --model conventional --init "$tmp/fit-six.ini" --data "$tmp/$long-1.csv" --lambda 1e-6 \
  --out "$tmp/fit-six-again.ini"
# fit --starts K: K starts of the Reynolds exponents, the lowest cost kept
expect 0 "$bin" fit --model conventional --data "$tmp/fit-ref.csv" --starts 3 \
  --out "$tmp/fit-ms.ini"
contains "$tmp/out" "start 2 (gamma2 2)" "fit --starts lists every start"
[ "$(grep -c '(kept)' "$tmp/out")" = 1 ] || fail "fit --starts keeps exactly one start"
[ -s "$tmp/fit-ms.ini" ] || fail "fit --starts wrote no coefficient file"
# fit --coarse K|off: these few wingbeats are below the coarse stage's
# minimum, so off fits the same; K < 2 is a usage error
expect 0 "$bin" fit --model conventional --data "$tmp/fit-ref.csv" --lambda 1e-6 --out "$tmp/fit-c8.ini"
grep '^converged after' "$tmp/out" >"$tmp/fit-c8.txt"
expect 0 "$bin" fit --model conventional --data "$tmp/fit-ref.csv" --lambda 1e-6 --coarse off \
  --out "$tmp/fit-c0.ini"
grep '^converged after' "$tmp/out" | cmp -s - "$tmp/fit-c8.txt" ||
  fail "fit --coarse off on a few wingbeats differs from the default"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" --coarse 1 --out "$tmp/x.ini"
contains "$tmp/err" "--coarse" "fit --coarse 1 names the option"
# fit --score: the fit's own report metrics for fixed coefficients, no fit.
# Scoring the coefficients a fit just wrote reproduces its per-record error
# exactly (the same code path), JSON numbers digit for digit.
expect 0 "$bin" fit --model conventional --data "$tmp/fit-ref.csv" --lambda 1e-6 \
  --out "$tmp/score-coef.ini" --json "$tmp/score-fit.json"
expect 0 "$bin" fit --model conventional --score "$tmp/score-coef.ini" --data "$tmp/fit-ref.csv" \
  --json "$tmp/score.json"
contains "$tmp/out" "per wingbeat:" "fit --score per-wingbeat table"
contains "$tmp/out" "wrote $tmp/score.json" "fit --score --json"
for key in fz_train vertical_train; do
  want=$(grep -m1 "\"$key\":" "$tmp/score-fit.json" | tr -d ' \t,')
  got=$(grep -m1 "\"$key\":" "$tmp/score.json" | tr -d ' \t,')
  [ -n "$want" ] && [ "$want" = "$got" ] || fail "fit --score reproduces the fit's $key: '$got' vs '$want'"
done
[ "$(grep -c '"split":' "$tmp/score.json")" -eq 4 ] || fail "fit --score: four wingbeats in the JSON"
# the error by wingbeat phase (Fig. 9 b): every row of both wings in one of
# the bins, empty bins null, a finite mean square
contains "$tmp/out" "error by wingbeat phase" "fit --score phase table"
if command -v python3 >/dev/null 2>&1; then
  python3 - "$tmp/score.json" <<'PY' || fail "fit --score: phase errors in the JSON"
import json, math, sys
d = json.load(open(sys.argv[1]))
p = d["phase_error"]
assert p["bins"] == 20 and len(p["phase_center"]) == 20
for side in ("right", "left"):
    w = p["train"][side]
    n = sum(w["count"])
    assert n == 4 * 16, (side, n)  # four wingbeats of 16 steps
    # 16 steps in 20 bins: the empty bins are null
    assert all((c == 0) == (m is None) for c, m in zip(w["count"], w["mean"]))
    ms = sum(c * (m * m + s * s) for c, m, s in zip(w["count"], w["mean"], w["std"]) if c) / n
    assert ms > 0 and math.isfinite(ms)
PY
fi
expect 0 "$bin" fit --model conventional --score "$tmp/score-coef.ini" --data "$tmp/fit-ref.csv" \
  --phase-bins 4 --plot "$tmp/score-plot.png"
[ -s "$tmp/score-plot-phase.dat" ] && [ -s "$tmp/score-plot-phase.gp" ] ||
  fail "fit --plot writes the phase plot's data and script"
[ "$(grep -vc '^#' "$tmp/score-plot-phase.dat")" -eq 4 ] || fail "fit --phase-bins 4: four bins"
expect 2 "$bin" fit --score conventional-literature --data "$tmp/fit-ref.csv" --phase-bins 0
expect 2 "$bin" fit --score conventional-literature --data "$tmp/fit-ref.csv" --phase-bins 361
# the literature coefficients give finite errors, in both evaluation modes
for mode in representative blade-element; do
  expect 0 "$bin" fit --score conventional-literature --mode "$mode" --data "$tmp/fit-ref.csv" \
    --json "$tmp/score-lit.json"
  v=$(grep -m1 '"fz_train":' "$tmp/score-lit.json" | tr -d ' \t,' | cut -d: -f2)
  awk -v v="$v" 'BEGIN { exit !(v + 0 == v && v > 0 && v < 1e3) }' ||
    fail "fit --score literature ($mode): F_z error '$v' not finite"
done
# bad input: a missing coefficient file fails naming it; --score with --init
# or --out is a usage error
expect 1 "$bin" fit --score "$tmp/no-such.ini" --data "$tmp/fit-ref.csv"
contains "$tmp/err" "no-such.ini" "fit --score with a missing coefficient file"
expect 2 "$bin" fit --score conventional-literature --init conventional-literature \
  --data "$tmp/fit-ref.csv"
contains "$tmp/err" "--init does not go with --score" "fit --score --init"
expect 2 "$bin" fit --score conventional-literature --out "$tmp/x.ini" --data "$tmp/fit-ref.csv"
expect 2 "$bin" fit --score "" --data "$tmp/fit-ref.csv"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" --starts 5 --out "$tmp/x.ini"

contains "$tmp/err" "--starts" "fit --starts out of range names the option"

# Several records: validation by whole records, leave one record out, a
# ridge toward a prior, frozen coefficients, balanced record weights. Two
# insects (one of them in mN-scale forces, the other in uN) fitted jointly.
expect 0 "$bin" dataset reference --insect hawkmoth --steps 16 --wingbeats 3 --out "$tmp/fit-moth.csv"
expect 0 "$bin" fit --model conventional --data "$tmp/fit-ref.csv" "$tmp/fit-moth.csv" \
  --validate-records 1 --balance-records --prior literature --lambda auto --freeze gamma \
  --out "$tmp/fit-rec.ini" --json "$tmp/fit-rec.json"
contains "$tmp/out" "records: 1 validation (1), 1 training" "fit --validate-records split"
contains "$tmp/out" "records balanced" "fit --balance-records"
contains "$tmp/out" "prior: embedded:coefficients/conventional-literature.ini" "fit --prior literature"
[ "$(grep -c '(held)' "$tmp/out")" -eq 10 ] || fail "fit --freeze gamma holds the 10 gamma"
grep -q '^prior = literature' "$tmp/fit-rec.ini" || fail "fit --prior in the provenance"
grep -q '^frozen = gamma' "$tmp/fit-rec.ini" || fail "fit --freeze in the provenance"
grep -q '^weights = records balanced' "$tmp/fit-rec.ini" || fail "fit --balance-records in the provenance"
expect 0 "$bin" eval --coefficients "$tmp/fit-rec.ini" --insect fruitfly --steps 16
# leave one out: one held-out row per record, each fit's error no worse
# than the start's on its held-out record (the synthetic truth is close to
# the literature set, so the fit must at least keep it)
expect 0 "$bin" fit --model conventional --data "$tmp/fit-ref.csv" "$tmp/fit-moth.csv" \
  --leave-one-out --balance-records --prior literature --lambda 1e-3 --freeze gamma,b0 \
  --out "$tmp/fit-loo.ini" --json "$tmp/fit-loo.json"
contains "$tmp/out" "leave one record out" "fit --leave-one-out table"
[ "$(grep -c '"held_out":' "$tmp/fit-loo.json")" -eq 2 ] || fail "fit --leave-one-out: two folds in the JSON"
if command -v python3 >/dev/null 2>&1; then
  python3 - "$tmp/fit-loo.json" <<'PY' || fail "fit --leave-one-out: held-out errors in the JSON"
import json, math, sys
d = json.load(open(sys.argv[1]))
for f in d["leave_one_out"]:
    assert math.isfinite(f["fz"]) and math.isfinite(f["fz_start"]), f
    assert 0 < f["fz"] < 1, f
assert d["prior"] == "literature" and d["frozen"] == "gamma,b0" and d["records_balanced"]
PY
fi
# the global force vector as the target: with the lift_drag model the
# in-plane force is fitted too; K (QSM-insects' metric) is reported
expect 0 "$bin" fit --model embedded:models/lift_drag.ini --init wang-2004 --target global \
  --data "$tmp/fit-ref.csv" --lambda 1e-15 --max-iter 2000 --out "$tmp/fit-global.ini" \
  --json "$tmp/fit-global.json"
contains "$tmp/out" "target: the global force vector (384 samples" "fit --target global samples"
contains "$tmp/out" "global force quality K" "fit --target global reports K"
grep -q '^target = global force vector' "$tmp/fit-global.ini" || fail "fit --target in the provenance"
grep -q '"target":[[:space:]]*"global"' "$tmp/fit-global.json" || fail "fit --target in the JSON"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" --target vector --out "$tmp/x.ini"
contains "$tmp/err" "is not fz or global" "fit --target with a bad value"
expect 2 "$bin" fit --score conventional-literature --target global --data "$tmp/fit-ref.csv"
# bad input
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" --leave-one-out --out "$tmp/x.ini"
contains "$tmp/err" "two records or more" "fit --leave-one-out with one record"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" "$tmp/fit-moth.csv" --validate-records 2 --out "$tmp/x.ini"
contains "$tmp/err" "record 2 of 2" "fit --validate-records out of range"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" "$tmp/fit-moth.csv" --validate-records 0,1 --out "$tmp/x.ini"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" "$tmp/fit-moth.csv" --validate-records 1 \
  --validate 0.5 --out "$tmp/x.ini"
contains "$tmp/err" "different splits" "fit: two splits at once"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" --freeze gamma,nosuch --out "$tmp/x.ini"
contains "$tmp/err" "'nosuch' is no coefficient" "fit --freeze with an unknown name"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" --freeze "" --out "$tmp/x.ini"
expect 1 "$bin" fit --data "$tmp/fit-ref.csv" --prior "$tmp/no-such.ini" --lambda 1 --out "$tmp/x.ini"
contains "$tmp/err" "no-such.ini" "fit --prior with a missing file"
expect 2 "$bin" fit --score conventional-literature --prior literature --data "$tmp/fit-ref.csv"
[ ! -e "$tmp/x.ini" ] || fail "a failed fit wrote its coefficient file"
expect 2 "$bin" fit --data "$tmp/fit-ref.csv" --starts x --out "$tmp/x.ini"

# Discovered candidates as extra QSM terms: discover --export writes a model
# file that fit --model fits (one coefficient e<id> per extra term) and eval
# --model evaluates (term columns, derivative check); a broken
# [extra_terms] section fails with FILE:LINE.

expect 0 "$bin" discover --insect fruitfly --synthetic 8 --steps 40 --max-candidates 150 --keep 5 \
  --seeds 1 --baseline 0 --quiet --out "$tmp/d" --export "$tmp/m.ini"
contains "$tmp/m.ini" "[extra_terms]" "export writes the section"
contains "$tmp/m.ini" "kind = conventional" "export keeps the model's sections"
ids=$(sed -n 's/^\(e[0-9][0-9]*\) = .*/\1/p' "$tmp/m.ini")
# the 5 survivors less the twins of better-ranked ones (--export-max-correlation)
nids=$(echo "$ids" | wc -w)
[ "$nids" -ge 1 ] && [ "$nids" -le 5 ] || fail "export: expected 1-5 extra terms, got '$ids'"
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
contains "$tmp/e.csv" "# extra_term.$first=" "eval CSV names the extra term's function"
contains "$tmp/out" "extra terms   $nids at" "eval summary lists the extra terms"
# the derivative check with the fitted beta and gamma = 0 (the fitted
# Reynolds exponents of this tiny fit make difference quotients useless), on
# 17 steps: an even count samples the stroke reversals, where extra terms
# with |omega_w,x| or |v_w,z| have a kink (one-sided analytic derivative,
# central differences average both sides)
awk '/^\[gamma\]/ { g = 1; print; next } /^\[/ { g = 0 } g && /=/ { sub(/=.*/, "= 0") } { print }' \
  "$tmp/c.ini" >"$tmp/c0.ini"
expect 0 "$bin" eval --insect fruitfly --model "$tmp/m.ini" --coefficients "$tmp/c0.ini" \
  --steps 17 --check-derivatives
contains "$tmp/out" "passed" "eval --check-derivatives passes with extra terms"
# switched off in [terms] like the other terms
printf '[terms]\n%s = off\n' "$first" >>"$tmp/m.ini"
expect 0 "$bin" eval --insect fruitfly --model "$tmp/m.ini" --coefficients "$tmp/c.ini" \
  --steps 16 --terms --out "$tmp/e2.csv"
grep -q "right_Fz_${first}_N" "$tmp/e2.csv" && fail "eval --terms wrote the column of a term switched off"

# lagged candidates (state at t - T/8): --lagged --plant-lagged ranks the
# planted rotational-Wagner-like term first; its export fits and evaluates,
# and its derivatives (through the evaluator's t_eq states) pass the check
expect 0 "$bin" discover --insect fruitfly --synthetic 8 --steps 40 --max-candidates 150 --keep 5 \
  --lagged --plant-lagged --seeds 1 --baseline 0 --quiet --out "$tmp/dl" --export "$tmp/ml.ini"
contains "$tmp/out" "  1  omega_w,y(t-T/8)*sign(a_w,x)sqrt(|a_w,x|)" "discover ranks the planted lagged term first"
contains "$tmp/out" "F_z = " "discover prints the discovered equation"
contains "$tmp/ml.ini" "e1000762 = omega_w,y(t-T/8)*sign(a_w,x)sqrt(|a_w,x|)" "export writes the lagged term"
expect 0 "$bin" fit --model "$tmp/ml.ini" --data "$tmp/ref.csv" --lambda 1e-6 --max-iter 2000 \
  --out "$tmp/cl.ini"
grep -q "^e1000762 = " "$tmp/cl.ini" || fail "fit --model: no coefficient e1000762"
expect 0 "$bin" eval --insect fruitfly --model "$tmp/ml.ini" --coefficients "$tmp/cl.ini" \
  --steps 16 --terms --out "$tmp/el.csv"
contains "$tmp/el.csv" "right_Fz_e1000762_N" "eval --terms writes the lagged term's column"
awk '/^\[gamma\]/ { g = 1; print; next } /^\[/ { g = 0 } g && /=/ { sub(/=.*/, "= 0") } { print }' \
  "$tmp/cl.ini" >"$tmp/cl0.ini"
expect 0 "$bin" eval --insect fruitfly --model "$tmp/ml.ini" --coefficients "$tmp/cl0.ini" \
  --steps 17 --check-derivatives
contains "$tmp/out" "passed" "eval --check-derivatives passes with lagged extra terms"
expect 2 "$bin" discover --insect fruitfly --synthetic 2 --plant-lagged --quiet --out "$tmp/dx"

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

# in_range FILE PATTERN FIELD LO HI WHAT: field FIELD (a percentage like
# "2.04%") of the first line of FILE containing PATTERN lies in [LO, HI].
in_range() {
  local v
  v=$(grep -F -- "$2" "$1" | grep -F '%' | head -1 | awk -v f="$3" '{gsub("%", "", $f); print $f}')
  awk -v v="$v" -v lo="$4" -v hi="$5" 'BEGIN { exit !(v != "" && v + 0 >= lo && v + 0 <= hi) }' ||
    fail "$6: '$v' not in [$4, $5]"
}

# Synthetic protocol: the paper's training kinematics (dataset generate)
# with reference forces of the data module's generator (blade-element
# integration of the data-driven truth, dataset reference), one record of
# 50 wingbeats, 20 % of them held out. The data-driven model evaluated as
# the generator (--mode blade-element) contains its mechanisms and fits to
# rounding (measured 7.5e-05 % / 7.8e-05 % F_z, 5.5e-05 % / 8.1e-05 %
# vertical, training / held out) and recovers the truth's coefficients
# (C_D(90) 3.391, beta_rc 1.571 = pi/2); the conventional model (App. B,
# representative points) cannot: 4.59 % / 3.97 % F_z, 4.67 % / 5.52 %
# vertical (lambda 1e-15 N^2; without it the fit drifts to the gamma bounds).
expect 0 "$bin" dataset generate --insect fruitfly --out "$tmp/train-ff"
expect 0 "$bin" dataset reference --data "$tmp/train-ff/fruitfly_v1_d3.csv" --out "$tmp/syn.csv"
expect 0 "$bin" fit --model data_driven --mode blade-element --data "$tmp/syn.csv" --validate 0.2 \
  --max-iter 2000 --out "$tmp/syn-dd.ini" --json "$tmp/syn-dd.json"
echo "cli_test: synthetic data_driven normalized RMSE (F_z train, valid; vertical train, valid):" \
  "$(grep -F 'syn.csv' "$tmp/out" | grep -F '%' | head -1 | awk '{print $2, $3, $4, $5}')"
for f in 2 3 4 5; do in_range "$tmp/out" "syn.csv" "$f" 0 0.001 "synthetic data_driven error field $f"; done
awk '/^  C_D\(90 deg\)/ { exit !($3 > 3.38 && $3 < 3.42) }' "$tmp/out" ||
  fail "synthetic data_driven: C_D(90) not the truth's 3.4"
awk '/^  rotational \(beta_rc\)/ { exit !($3 > 1.56 && $3 < 1.58) }' "$tmp/out" ||
  fail "synthetic data_driven: beta_rc not the truth's pi/2"
contains "$tmp/syn-dd.ini" "[beta_sigma]" "fit writes standard errors"
contains "$tmp/syn-dd.ini" "[gamma_sigma]" "fit writes gamma standard errors"
contains "$tmp/syn-dd.json" '"sigma"' "fit --json reports standard errors"
expect 0 "$bin" eval --insect fruitfly --model data_driven --coefficients "$tmp/syn-dd.ini" \
  --steps 16 --out "$tmp/syn-eval.csv"
expect 0 "$bin" fit --model conventional --data "$tmp/syn.csv" --validate 0.2 --lambda 1e-15 \
  --max-iter 2000 --out "$tmp/syn-c.ini"
echo "cli_test: synthetic conventional normalized RMSE (F_z train, valid; vertical train, valid):" \
  "$(grep -F 'syn.csv' "$tmp/out" | grep -F '%' | head -1 | awk '{print $2, $3, $4, $5}')"
in_range "$tmp/out" "syn.csv" 2 3.5 5.5 "synthetic conventional F_z training"
in_range "$tmp/out" "syn.csv" 3 3.0 5.0 "synthetic conventional F_z held out"
in_range "$tmp/out" "syn.csv" 5 4.5 6.5 "synthetic conventional vertical held out"
expect 2 "$bin" fit --model conventional --data "$tmp/syn.csv" --mode exact --out "$tmp/x.ini"

# The paper's bumblebee protocol on the WABBIT run (shared data beside the
# repository): train on wingbeat 1, predict wingbeat 2 (wingbeat 0 is the
# start-up transient). The normalized RMSE of F_z normal to the wing and of
# the global vertical force (both wings summed, as the CFD reports it),
# training / validation, measured: conventional F_z 2.04 / 2.18 %, vertical
# 5.73 / 5.99 %; data-driven F_z 0.25 / 1.20 %, vertical 5.34 / 5.76 % (the
# public Python QSM: 6.3-7.2 % on the vertical, in-sample). The bounds
# leave about 15 % of the value (the conventional VarPro fit needs ~850
# iterations, hence --max-iter).
bbdir="$(dirname "$0")/../../shared/data/wabbit-bumblebee"
if [ -d "$bbdir" ]; then
  expect 0 "$bin" dataset import-wabbit "$bbdir" --out "$tmp/bb.csv" --wing-out "$tmp/bb-wing.ini"
  for bb in "conventional conventional-literature 1.7 2.4 1.8 2.5 4.9 6.6 5.1 6.9" \
    "data_driven data-driven-literature 0.2 0.3 1.0 1.4 4.5 6.2 4.9 6.6"; do
    set -- $bb
    rm -f "$tmp/bb-coef.ini" "$tmp/bb-report.json"
    expect 0 "$bin" fit --model "$1" --init "$2" --data "$tmp/bb.csv" \
      --train-wingbeats 1 --validate-wingbeats 2 --lambda 1e-6 --max-iter 2000 \
      --out "$tmp/bb-coef.ini" --json "$tmp/bb-report.json"
    [ -s "$tmp/bb-coef.ini" ] || fail "fit on the bumblebee ($1) wrote no coefficient file"
    echo "cli_test: bumblebee $1 normalized RMSE (F_z train, valid; vertical train, valid):" \
      "$(grep -F 'bb.csv' "$tmp/out" | grep -F '%' | head -1 | awk '{print $2, $3, $4, $5}')"
    in_range "$tmp/out" "bb.csv" 2 "$3" "$4" "bumblebee $1 F_z training"
    in_range "$tmp/out" "bb.csv" 3 "$5" "$6" "bumblebee $1 F_z validation"
    in_range "$tmp/out" "bb.csv" 4 "$7" "$8" "bumblebee $1 vertical training"
    in_range "$tmp/out" "bb.csv" 5 "$9" "${10}" "bumblebee $1 vertical validation"
    contains "$tmp/bb-report.json" '"vertical_validation"' "fit --json reports the vertical force"
    contains "$tmp/bb-report.json" '"sigma"' "fit --json reports standard errors"
    contains "$tmp/out" "at Re" "sanity report at the data's Reynolds number"
  done
else
  echo "cli_test: note: $bbdir is absent; skipping the bumblebee fit"
fi

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "cli_test: all checks passed"
