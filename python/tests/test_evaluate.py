"""wingbeat.evaluate against the C API, bit for bit, and its inputs."""
import json
import os
import tempfile
import unittest

import numpy as np

import wingbeat as wb
from wb_test_util import c_reference, cli


class SameAsC(unittest.TestCase):
    def check(self, insect, model, steps, mode="representative", params=()):
        moth = wb.Insect(insect)
        kin = moth.kinematics()
        r = wb.evaluate(moth, kin, model=model, steps=steps, mode=mode, terms=True,
                        derivatives=list(params) or None)
        mpath = wb.model_path(model)
        full = [n if n in kin.keys() else "right." + n for n in params]
        rows, summary, d_summary = c_reference(moth.path, moth.kinematics_path, mpath,
                                               wb.coefficients_path(None, mpath), steps,
                                               {"representative": 0, "blade_element": 1}[mode],
                                               full)
        for w in range(2):
            np.testing.assert_array_equal(r.t, rows["t"][w])
            np.testing.assert_array_equal(r.Fz[w], rows["Fz"][w])
            np.testing.assert_array_equal(r.force_global[w].ravel(), rows["F_global"][w])
            np.testing.assert_array_equal(r.moment_hinge[w].ravel(), rows["M_hinge"][w])
            np.testing.assert_array_equal(r.power[w], rows["power"][w])
            np.testing.assert_array_equal(r.inertial_power[w], rows["inertial_power"][w])
            term = rows["term"][w].reshape(steps, -1)
            self.assertGreater(len(r.terms), 5)
            for name, t in zip(r._term_names, r._term_index):
                np.testing.assert_array_equal(r.terms[name][w], term[:, t])
        self.assertEqual(r.summary, summary)
        if params:
            for f, v in d_summary.items():
                np.testing.assert_array_equal(r.d_summary[f], v)
        self.assertGreater(r.summary["lift"], 0.0)
        return r

    def test_conventional_hawkmoth(self):
        self.check("hawkmoth", "conventional", 64)

    def test_data_driven_fruitfly_derivatives(self):
        r = self.check("fruitfly", "data_driven", 100,
                       params=("positional.amplitude", "right.feathering.amplitude", "frequency"))
        self.assertEqual(r.d_summary["lift"].shape, (3,))
        self.assertTrue(np.all(np.isfinite(r.d_summary["power"])))

    def test_blade_element_bumblebee(self):
        self.check("bumblebee", "conventional", 24, mode="blade_element")

    def test_summary_agrees_with_cli(self):
        # the CLI's JSON (cJSON) prints 15 digits where it judges them enough
        res = cli("eval", "--insect", "hawkmoth", "--steps", "64", "--summary", "-")
        self.assertEqual(res.returncode, 0, res.stderr)
        js = json.loads(res.stdout)
        r = wb.evaluate(wb.Insect("hawkmoth"), steps=64)
        for ours, theirs in (("lift", "lift_N"), ("power", "power_W"), ("thrust", "thrust_N")):
            self.assertAlmostEqual(r.summary[ours], js[theirs], delta=1e-14 * abs(js[theirs]))


class Terms(unittest.TestCase):
    def test_terms_sum_to_fz_and_data_driven_refines_conventional(self):
        moth = wb.Insect("hawkmoth")
        d = wb.evaluate(moth, model="data_driven", terms=True, steps=64)
        c = wb.evaluate(moth, model="conventional", terms=True, steps=64)
        for r in (c, d):
            parts = sum(r.terms[n] for n in r._term_names)
            np.testing.assert_allclose(parts, r.Fz, rtol=0, atol=1e-12 * np.abs(r.Fz).max())
        # the literature data-driven set is the conventional one split into
        # parts (bd = cp = fl, spanwise terms zero): the sums are its terms
        for name in ("tc", "tc_Wg", "td", "td_Wg", "rc", "rd", "am"):
            np.testing.assert_array_equal(d.terms[name], c.terms[name])
        np.testing.assert_array_equal(d.terms["rd"], d.terms["rd_ch"] + d.terms["rd_sp"])


class Derivatives(unittest.TestCase):
    def test_against_central_differences(self):
        moth = wb.Insect("hawkmoth")
        kin = moth.kinematics()
        names = ["positional.amplitude", "feathering.phase"]
        g = wb.evaluate(moth, kin, steps=64, derivatives=names)
        for j, name in enumerate(names):
            h = 1e-6
            up, down = kin.copy(), kin.copy()
            up[name] = kin[name] + h
            down[name] = kin[name] - h
            fd = (wb.evaluate(moth, up, steps=64).summary["lift"]
                  - wb.evaluate(moth, down, steps=64).summary["lift"]) / (2 * h)
            self.assertAlmostEqual(g.d_summary["lift"][j], fd, delta=1e-6 * max(1.0, abs(fd)))


class KinematicsParameters(unittest.TestCase):
    def setUp(self):
        self.kin = wb.Insect("hawkmoth").kinematics()

    def test_short_and_full_names(self):
        self.kin["positional.amplitude"] = 1.0471975511965976
        self.assertEqual(self.kin["right.positional.amplitude"], 1.0471975511965976)
        self.assertIn("positional.amplitude", self.kin)
        self.assertNotIn("wing.nothing", self.kin)
        self.assertEqual(list(self.kin)[0], "frequency")
        self.assertEqual(self.kin.params[self.kin.keys().index("right.positional.amplitude")],
                         1.0471975511965976)

    def test_copy_is_independent(self):
        c = self.kin.copy()
        c["frequency"] = 30.0
        self.assertEqual(self.kin["frequency"], 25.0)
        self.assertEqual(c["frequency"], 30.0)

    def test_changes_the_result(self):
        moth = wb.Insect("hawkmoth")
        a = wb.evaluate(moth, self.kin).summary["lift"]
        self.kin["positional.amplitude"] *= 1.1
        self.assertGreater(wb.evaluate(moth, self.kin).summary["lift"], a * 1.1)

    def test_bad_values(self):
        with self.assertRaises(wb.NotFoundError) as e:
            self.kin["positional.amplitud"] = 1.0
        self.assertIn("positional.amplitud", str(e.exception))
        with self.assertRaises(wb.NonfiniteError):
            self.kin["positional.amplitude"] = float("nan")
        with self.assertRaises(wb.NotFoundError):
            self.kin["left.positional.amplitude"]
        with self.assertRaises(wb.SizeError):
            self.kin.params = np.zeros(3)
        self.assertEqual(self.kin["frequency"], 25.0)  # unchanged

    def test_file_error_names_file_and_line(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "k.ini")
            src = os.path.join(os.environ.get("WB_SOURCE_DIR", "../.."), "data", "hawkmoth",
                               "hover.ini")
            with open(src) as f:
                lines = f.read().splitlines()
            at = lines.index("[kinematics]") + 1
            lines.insert(at, "speed_of_light = 3")
            with open(path, "w") as f:
                f.write("\n".join(lines) + "\n")
            with self.assertRaises(wb.UnknownKeyError) as e:
                wb.Kinematics(path)
            self.assertIn("%s:%d" % (path, at + 1), str(e.exception))
            self.assertIn("speed_of_light", str(e.exception))
            self.assertEqual(e.exception.status, -7)
            self.assertIsInstance(e.exception, wb.Error)


class BadInput(unittest.TestCase):
    def test_insect_file_errors(self):
        with self.assertRaises(wb.NotFoundError) as e:
            wb.Insect("dragonfly")
        self.assertIn("hawkmoth", str(e.exception))
        with self.assertRaises(wb.IoError):
            wb.Insect("/nonexistent/insect.ini")
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "insect.ini")
            with open(path, "w") as f:
                f.write("[insect]\nname = x\nbody_mass = heavy\n")
            with self.assertRaises(wb.ParseError) as e:
                wb.Insect(path)
            self.assertIn(path + ":3", str(e.exception))

    def test_evaluate_arguments(self):
        moth = wb.Insect("hawkmoth")
        with self.assertRaises(wb.DomainError):
            wb.evaluate(moth, steps=0)
        with self.assertRaises(wb.NotFoundError):
            wb.evaluate(moth, model="quasi_unsteady")
        with self.assertRaises(wb.DomainError):
            wb.evaluate(moth, mode="exact")
        with self.assertRaises(wb.NotFoundError):
            wb.evaluate(moth, derivatives=["nothing"])
        with self.assertRaises(wb.UnsupportedError):
            wb.evaluate(moth).terms

    def test_outputs_are_read_only_views(self):
        r = wb.evaluate(wb.Insect("hawkmoth"), steps=16)
        with self.assertRaises(ValueError):
            r.Fz[0, 0] = 1.0
        self.assertIs(r.Fz.base.base if r.Fz.base.base is not None else r.Fz.base, r._block)


class Threads(unittest.TestCase):
    def test_parallel_evaluations_equal_serial(self):
        import threading
        names = ["hawkmoth", "fruitfly", "bumblebee"]
        serial = {n: wb.evaluate(wb.Insect(n), steps=96, model="data_driven",
                                 derivatives=["frequency"]) for n in names}
        results, errors = {}, []

        def work(name):
            try:
                insect = wb.Insect(name)
                for _ in range(50):
                    r = wb.evaluate(insect, steps=96, model="data_driven",
                                    derivatives=["frequency"])
                results[name] = r
            except Exception as e:  # noqa: BLE001 -- reported below
                errors.append(e)

        threads = [threading.Thread(target=work, args=(n,)) for n in names]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        self.assertEqual(errors, [])
        for n in names:
            np.testing.assert_array_equal(results[n].Fz, serial[n].Fz)
            np.testing.assert_array_equal(results[n].d_summary["lift"],
                                          serial[n].d_summary["lift"])


def _figure_kind(figure):
    return "force" if figure in ("lift", "thrust", "side") else figure.split("_")[0]


def _figure_scale(summary, figure):
    """The largest |value| among the summary's figures of the same kind
    (forces, moments, powers): a near-zero thrust at hover is compared on
    the scale of the lift."""
    kind = _figure_kind(figure)
    return max([abs(v) for g, v in summary.items() if _figure_kind(g) == kind] + [1e-300])


class Batch(unittest.TestCase):
    def test_rows_equal_single_evaluations(self):
        moth = wb.Insect("fruitfly")
        kin = moth.kinematics()
        amps = np.radians([55.0, 60.0, 65.0, 70.0])
        rows = np.column_stack([amps, np.full(4, 0.6)])
        b = wb.evaluate_batch(moth, kin, ["positional.amplitude", "feathering.amplitude"], rows,
                              steps=48, model="data_driven")
        self.assertEqual(b["array"].shape, (4, len(wb.figure_names())))
        for i, a in enumerate(amps):
            k = kin.copy()
            k["positional.amplitude"] = a
            k["feathering.amplitude"] = 0.6
            s = wb.evaluate(moth, k, steps=48, model="data_driven").summary
            for f in wb.figure_names():
                # equal to single calls (to 1e-14 of the figure's scale)
                self.assertLessEqual(abs(b[f][i] - s[f]), 1e-14 * _figure_scale(s, f), f)
        self.assertTrue(np.all(np.diff(b["lift"]) > 0))

    def test_batch_of_many_chunks_equals_single_calls(self):
        moth = wb.Insect("hawkmoth")
        kin = moth.kinematics()
        amps = np.radians(np.linspace(45.0, 65.0, 150))  # 64 + 64 + 22 rows
        b = wb.evaluate_batch(moth, kin, ["positional.amplitude"], amps, steps=40)
        for i in (0, 63, 64, 127, 128, 149):
            k = kin.copy()
            k["positional.amplitude"] = amps[i]
            s = wb.evaluate(moth, k, steps=40).summary
            for f in ("lift", "power", "thrust"):
                self.assertLessEqual(abs(b[f][i] - s[f]), 1e-14 * _figure_scale(s, f), (i, f))

    def test_bad_row_names_the_row(self):
        moth = wb.Insect("hawkmoth")
        with self.assertRaises(wb.NonfiniteError) as e:
            wb.evaluate_batch(moth, moth.kinematics(), ["positional.amplitude"],
                              [[1.0], [float("nan")]])
        self.assertIn("row 1", str(e.exception))
        rows = np.ones((100, 1))
        rows[70, 0] = float("nan")  # in the second chunk of rows
        with self.assertRaises(wb.NonfiniteError) as e:
            wb.evaluate_batch(moth, moth.kinematics(), ["positional.amplitude"], rows)
        self.assertIn("row 70", str(e.exception))
        with self.assertRaises(wb.SizeError):
            wb.evaluate_batch(moth, moth.kinematics(), ["positional.amplitude"], np.zeros((2, 2)))


if __name__ == "__main__":
    unittest.main()
