#!/usr/bin/env python3
"""Compares two benchmark reports (benchmarks/run's report.csv): each figure's
ratio new / old, a noise band from both runs' spreads, and a verdict per
figure; and whether the two runs share machine, compiler and commit.

    benchmarks/report_compare.py OLD/report.csv NEW/report.csv [--csv OUT]

prints the comparison as Markdown (what `benchmarks/run --compare OLD` adds
to its report.md; --csv also writes one row per figure). Python 3 standard
library only. Exit status: 0 done, 2 bad usage or an unreadable report.

The band. A report's spread is (max − min)/median of a figure's repeats, so
a median is uncertain by about half its spread either way. The ratio of two
medians is taken as noise while it lies within 1 ± band, with

    band = max(MIN_BAND, (spread_old + spread_new) / 2)

(MIN_BAND: figures measured once carry no spread, and timing on a shared
machine is never exact). A ratio above 1 + band or below 1 / (1 + band) is a
change.

The direction. Whether a change is "faster" or "slower" depends on what a
figure measures; each figure gets one of the directions of DIRECTIONS, by
the first rule of RULES that its unit and name match, and the comparison
shows it per figure:

  time        (units s, ms, us, ns): lower is better
  throughput  (units 1/s, GFLOP/s, ...; "/s" in the unit): higher is better
  speedup     (unit ratio or x, "speedup", "fraction_of", "capacity" or
               "batch_over_single" in the name: how many times faster than
               a peer or one job, a throughput over another's): higher is
               better
  cost ratio  (unit ratio otherwise: one path's time over another's, as
               derivatives / value; unit %, "overhead" in the name): lower
               is better
  memory      (unit MB, peak RSS): lower is better, reported as
               smaller / larger
  none        (counts, costs, agreements, booleans, exponents: results,
               not speed): a change beyond the band is "changed"
"""
import csv
import math
import os
import re
import sys

MIN_BAND = 0.03
KINDS = ("figure", "agreement", "program", "scaling")

# direction name: (sign, word when the ratio new/old is above the band, below)
# sign +1: a higher value is better; -1: lower is better; 0: no direction
DIRECTIONS = {
    "time": (-1, "slower", "faster"),
    "throughput": (+1, "faster", "slower"),
    "speedup": (+1, "faster", "slower"),
    "cost ratio": (-1, "slower", "faster"),
    "memory": (-1, "larger", "smaller"),
    "none": (0, "changed", "changed"),
}

# (unit pattern, name pattern, direction): the first match decides
RULES = [
    (r"^(s|ms|us|µs|ns)$", r"", "time"),
    (r"/s$", r"", "throughput"),
    (r"^(ratio|x)$", r"speedup|fraction_of|capacity|batch_over_single", "speedup"),
    (r"^ratio$", r"", "cost ratio"),
    (r"^%$", r"overhead", "cost ratio"),
    (r"^(MB|MiB|GB|KB|kB)$", r"", "memory"),
]

# metadata lines of a report that identify what was run where
SHARED = [
    ("machine", ("host", "cpu", "cores", "memory_gib")),
    ("compiler", ("compiler", "flags", "build_type")),
    ("commit", ("wingbeat_commit",)),
]


def direction_of(unit, figure):
    for unit_re, name_re, d in RULES:
        if re.search(unit_re, unit or "") and re.search(name_re, figure):
            return d
    return "none"


def read_report(path):
    """({key: value} of the '# key=value' lines, {(kind, source, figure): row})."""
    meta, rows = {}, {}
    with open(path, newline="") as f:
        lines = f.read().splitlines()
    body = []
    for line in lines:
        if line.startswith("#"):
            if "=" in line:
                k, v = line[1:].split("=", 1)
                meta[k.strip()] = v.strip()
        elif line.strip():
            body.append(line)
    for row in csv.DictReader(body):
        if row.get("kind") not in KINDS:
            continue
        try:
            value = float(row["value"])
            # a scaling row's spread column holds the fit's R², not a spread
            spread = 0.0 if row["kind"] == "scaling" else float(row["spread"] or 0)
        except (KeyError, ValueError):
            continue
        rows[(row["kind"], row["source"], row["figure"])] = {
            "value": value, "spread": spread, "unit": row.get("unit", "")}
    return meta, rows


def verdict(old, new, direction):
    """(ratio new/old, band, verdict): verdict "within band", a word of
    DIRECTIONS, or "not comparable" (a zero or non-finite value)."""
    band = max(MIN_BAND, 0.5 * (old["spread"] + new["spread"]))
    a, b = old["value"], new["value"]
    if not (math.isfinite(a) and math.isfinite(b)) or a == 0:
        same = a == b or (math.isnan(a) and math.isnan(b))
        return None, band, "within band" if same else "not comparable"
    ratio = b / a
    if ratio <= 0:
        return ratio, band, "not comparable"
    _, up, down = DIRECTIONS[direction]
    if ratio > 1 + band:
        return ratio, band, up
    if ratio < 1 / (1 + band):
        return ratio, band, down
    return ratio, band, "within band"


def shared(meta_old, meta_new):
    """[(what, "same" | "different" | "unknown", detail)] for machine,
    compiler and commit."""
    out = []
    for what, keys in SHARED:
        diff, missing = [], []
        for k in keys:
            a, b = meta_old.get(k), meta_new.get(k)
            if a is None or b is None:
                missing.append(k)
            elif a != b:
                diff.append("%s: %s → %s" % (k, a, b))
        if diff:
            out.append((what, "different", "; ".join(diff)))
        elif missing:
            out.append((what, "unknown", "not recorded: " + ", ".join(missing)))
        else:
            out.append((what, "same", ", ".join(meta_new[k] for k in keys)))
    return out


def compare(old_path, new_path, old_name=None):
    """The comparison: {"shared": ..., "rows": [...], "old": path, "new": path,
    "dates": (old, new)}; each row has kind, source, figure, unit, direction,
    old, new (values or None), ratio, band and verdict ("only in old", "only
    in new" for a figure on one side). old_name: how to name the earlier
    report (default old_path)."""
    meta_old, old = read_report(old_path)
    meta_new, new = read_report(new_path)
    rows = []
    for key in list(new) + [k for k in old if k not in new]:
        kind, source, figure = key
        o, n = old.get(key), new.get(key)
        unit = (n or o)["unit"]
        d = direction_of(unit, figure)
        row = {"kind": kind, "source": source, "figure": figure, "unit": unit, "direction": d,
               "old": o["value"] if o else None, "new": n["value"] if n else None,
               "ratio": None, "band": None}
        if o and n:
            row["ratio"], row["band"], row["verdict"] = verdict(o, n, d)
        else:
            row["verdict"] = "only in new" if n else "only in old"
        rows.append(row)
    return {"shared": shared(meta_old, meta_new), "rows": rows, "old": old_name or old_path,
            "new": new_path,
            "dates": (meta_old.get("date", "?"), meta_new.get("date", "?"))}


def num(v):
    if v is None:
        return "—"
    if v == 0 or not math.isfinite(v):
        return str(v)
    return "%.3g" % v if abs(v) >= 1e5 or abs(v) < 1e-3 else "%.4g" % v


def markdown(c):
    lines = ["## Compared with an earlier run", "",
             "Earlier report: `%s` (run of %s UTC); this run: %s UTC." % (
                 c["old"], c["dates"][0], c["dates"][1]), ""]
    for what, state, detail in c["shared"]:
        lines.append("- %s: **%s** (%s)" % (what, state, detail))
    counts = {}
    for r in c["rows"]:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    lines += ["- figures: " + ", ".join("%d %s" % (n, v) for v, n in sorted(counts.items())), "",
              "Ratio = this run / the earlier one; band = max(%g, mean of the two spreads); "
              "direction: which way is better for the figure (time, memory, cost ratio: lower; "
              "throughput, speedup: higher; none: a result, not a speed)." % MIN_BAND, "",
              "| kind | source | figure | unit | direction | earlier | now | ratio | band | change |",
              "|---|---|---|---|---|---:|---:|---:|---:|---|"]
    for r in c["rows"]:
        change = r["verdict"]
        if change not in ("within band", "only in old", "only in new", "not comparable"):
            change = "**%s**" % change
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r["kind"], r["source"], r["figure"], r["unit"], r["direction"], num(r["old"]),
            num(r["new"]), num(r["ratio"]), num(r["band"]), change))
    return "\n".join(lines) + "\n"


def write_csv(c, path):
    with open(path, "w", newline="") as f:
        f.write("# compared_with=%s\n" % c["old"])
        for what, state, detail in c["shared"]:
            f.write("# same_%s=%s (%s)\n" % (what, state, detail))
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["kind", "source", "figure", "unit", "direction", "old_value", "new_value",
                    "ratio_new_over_old", "band", "change"])
        for r in c["rows"]:
            w.writerow([r["kind"], r["source"], r["figure"], r["unit"], r["direction"],
                        "" if r["old"] is None else "%.6g" % r["old"],
                        "" if r["new"] is None else "%.6g" % r["new"],
                        "" if r["ratio"] is None else "%.4g" % r["ratio"],
                        "" if r["band"] is None else "%.3f" % r["band"], r["verdict"]])


def main(argv):
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__.strip())
        return 0
    out_csv = None
    if "--csv" in argv:
        i = argv.index("--csv")
        if i + 1 >= len(argv):
            sys.stderr.write("report_compare: --csv needs a file\n")
            return 2
        out_csv = argv[i + 1]
        argv = argv[:i] + argv[i + 2:]
    if len(argv) != 2:
        sys.stderr.write("usage: report_compare.py OLD/report.csv NEW/report.csv [--csv OUT]\n")
        return 2
    for p in argv:
        if not os.path.isfile(p):
            sys.stderr.write("report_compare: %s: no such file\n" % p)
            return 2
    c = compare(argv[0], argv[1])
    sys.stdout.write(markdown(c))
    if out_csv:
        write_csv(c, out_csv)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
