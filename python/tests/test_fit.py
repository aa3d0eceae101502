"""wingbeat.read_record and wingbeat.fit against `wingbeat fit` on a
synthetic record (`wingbeat dataset reference`)."""
import configparser
import os
import shutil
import tempfile
import unittest

import numpy as np

import wingbeat as wb
from wb_test_util import cli


class FitRecords(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp()
        cls.csv = os.path.join(cls.dir, "rec.csv")
        run = cli("dataset", "reference", "--kinematics", "embedded:fruitfly/hover.ini",
                  "--insect", "fruitfly", "--wingbeats", "6", "--steps", "64", "--out", cls.csv)
        assert run.returncode == 0, run.stderr

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir)

    def test_record_columns_and_meta(self):
        rec = wb.read_record(self.csv)
        self.assertEqual(rec.rows, 384)
        self.assertEqual(rec.wingbeats, 6)
        self.assertEqual(rec.frequency, 188.0)
        self.assertEqual(rec.meta["insect"], "embedded:fruitfly/insect.ini")
        t = rec.columns["t_s"]
        self.assertEqual(t.shape, (384,))
        self.assertAlmostEqual(t[1] - t[0], 1 / (188.0 * 64), delta=1e-15)
        self.assertFalse(t.flags.writeable)
        self.assertIn("right_Fz_N", rec.columns)

    def test_fit_equals_cli(self):
        f = wb.fit([self.csv], model="conventional", validate=0.3)
        out = os.path.join(self.dir, "c.ini")
        run = cli("fit", "--data", self.csv, "--validate", "0.3", "--out", out)
        self.assertEqual(run.returncode, 0, run.stderr)
        ini = configparser.ConfigParser()
        ini.read(out)
        for name in ("tc1", "tc2", "rc", "am_trans"):
            theirs = float(ini["beta"][name])
            self.assertAlmostEqual(f.beta[name], theirs, delta=1e-6 * abs(theirs))
        self.assertLess(f.training_nrmse, 0.02)
        self.assertLess(f.validation_nrmse, 0.02)
        self.assertEqual(f.wingbeats, 6)
        text = f.equation()
        self.assertTrue(text.startswith("Fz = "))
        self.assertIn("phi_tc1", text)
        self.assertIn("%.6g" % abs(f.beta["tc1"]), text)

    def test_fitted_coefficients_evaluate(self):
        f = wb.fit([wb.read_record(self.csv)])
        path = f.write(os.path.join(self.dir, "fitted.ini"))
        fly = wb.Insect("fruitfly")
        r = wb.evaluate(fly, steps=64, coefficients=path)
        rec = wb.read_record(self.csv)
        ref = rec.columns["right_Fz_N"][64:128]
        err = np.sqrt(np.mean((r.Fz[0] - ref) ** 2)) / (0.5 * (ref.max() - ref.min()))
        self.assertLess(err, 0.05)

    def test_discover_ranks_as_cli(self):
        d = wb.discover([self.csv], keep=10, seeds=2, max_candidates=80)
        out = os.path.join(self.dir, "disc")
        run = cli("discover", "--data", self.csv, "--keep", "10", "--seeds", "2",
                  "--max-candidates", "80", "--out", out, "--quiet")
        self.assertEqual(run.returncode, 0, run.stderr)
        import csv
        with open(os.path.join(out, "ranked.csv")) as f:
            theirs = list(csv.DictReader(f))
        self.assertEqual([r["name"] for r in d.ranked], [r["name"] for r in theirs])
        for ours, row in zip(d.ranked, theirs):
            self.assertAlmostEqual(ours["importance"], float(row["importance"]),
                                   delta=1e-6 * float(row["importance"]))
            self.assertAlmostEqual(ours["stability"], float(row["stability"]), places=3)
        # conventional + survivors, less the twins the default screen leaves out
        self.assertLessEqual(len(d.model), 10 + len(d.ranked))
        self.assertEqual(len(wb.discover([self.csv], keep=10, seeds=1, max_candidates=80,
                                         max_correlation=1).model), 10 + len(d.ranked))
        self.assertIn(d.ranked[0]["name"], d.equation())
        # the equation in physical units, the command's run.json equation
        import json
        with open(os.path.join(out, "run.json")) as f:
            eq = json.load(f)["equation"]
        self.assertAlmostEqual(d.intercept, eq["intercept_N"], delta=1e-9 * abs(eq["intercept_N"]))
        cli_coef = sorted(t["coefficient"] for t in eq["terms"])
        ours = sorted(c for _, c, _, _ in d.model)
        self.assertEqual(len(ours), len(cli_coef))
        for a, b in zip(ours, cli_coef):
            self.assertAlmostEqual(a, b, delta=1e-9 * max(abs(b), 1e-300))
        self.assertLess(d.validation_nrmse, 0.1)
        with self.assertRaises(wb.DomainError):
            wb.discover([self.csv], seeds=0)
        for bad in (0, 1.5):
            with self.assertRaises(wb.DomainError):
                wb.discover([self.csv], keep=10, seeds=1, max_candidates=80, max_correlation=bad)

    def test_bad_records(self):
        with self.assertRaises(wb.IoError):
            wb.read_record(os.path.join(self.dir, "absent.csv"))
        bad = os.path.join(self.dir, "bad.csv")
        with open(self.csv) as f:
            lines = f.read().splitlines()
        row = next(i for i, l in enumerate(lines) if l[:1].isdigit()) + 3
        fields = lines[row].split(",")
        fields[2] = "nan"
        lines[row] = ",".join(fields)
        with open(bad, "w") as f:
            f.write("\n".join(lines) + "\n")
        with self.assertRaises(wb.Error) as e:
            wb.read_record(bad)
        self.assertIn("%s:%d" % (bad, row + 1), str(e.exception))
        with self.assertRaises(wb.DomainError):
            wb.fit([self.csv], validate=1.5)
        with self.assertRaises(TypeError):
            wb.fit([["not a record or a path"]])


if __name__ == "__main__":
    unittest.main()
