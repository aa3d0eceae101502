"""wingbeat.evaluate: one wingbeat through the quasi-steady model, and its
batch form over many parameter vectors."""
import re

import numpy as np

from . import _wingbeat
from ._names import model_path, coefficients_path

_MODES = {"representative": 0, "blade_element": 1}
FIGURES = _wingbeat.figure_names()
# a data-driven term (App. D) and the conventional term (App. B) it refines:
# chordwise and spanwise parts, body/coupling/flapping parts summed
_REFINES = re.compile(r"^(tc|td|rc|rd)_(ch|sp)(?:_(bd|cp|fl|Wg))?$")


def _conventional_sums(terms):
    """{conventional term: sum of its data-driven parts} for the names of a
    data-driven model ("tc" = tc_ch_bd + tc_ch_cp + ... + tc_sp_fl, "tc_Wg"
    = tc_ch_Wg + tc_sp_Wg, "rd" = rd_ch + rd_sp); none for other models."""
    sums = {}
    for name, part in terms.items():
        m = _REFINES.match(name)
        if m:
            key = m.group(1) + ("_Wg" if m.group(3) == "Wg" else "")
            sums[key] = sums[key] + part if key in sums else part.copy()
    return {k: v for k, v in sums.items() if k not in terms}


def _mode(mode):
    try:
        return _MODES[mode]
    except KeyError:
        raise _wingbeat.DomainError("mode '%s': one of %s" % (mode, ", ".join(_MODES))) from None


class Evaluation:
    """The outputs of one wingbeat, both wings (row 0 right, row 1 left):

    t (steps,) s; Fz (2, steps) N along z_w; force_global (2, steps, 3) N;
    moment_hinge (2, steps, 3) N m about the pivot, wing frame; power
    (2, steps) W; inertial_power (2, steps) W; terms {name: (2, steps)} each
    enabled term's part of Fz (with terms=True); summary {figure: value}
    the per-wingbeat figures (lift, thrust, side, moment_x/y/z, power,
    power_positive, inertial_power); with derivatives, d_summary
    {figure: array over the named parameters} and derivatives (the names).

    The arrays are read-only views of one block of memory that the library
    filled once."""

    __slots__ = ("_block", "steps", "summary", "d_summary", "derivatives", "_terms",
                 "_term_names", "_term_index", "_nterms")

    def __init__(self, out, derivatives):
        block, self.summary, dsum, self._term_names, self._term_index, self._nterms, \
            self.steps = out
        block.flags.writeable = False
        self._block = block
        self._terms = None
        self.derivatives = tuple(derivatives) if derivatives is not None else ()
        self.d_summary = dict(zip(FIGURES, dsum)) if dsum is not None else None

    def _part(self, start, count, shape):
        s = self.steps
        return self._block[s * start:s * (start + count)].reshape(shape)

    @property
    def t(self):
        return self._block[:self.steps]

    @property
    def Fz(self):
        return self._part(1, 2, (2, self.steps))

    @property
    def force_global(self):
        return self._part(3, 6, (2, self.steps, 3))

    @property
    def moment_hinge(self):
        return self._part(9, 6, (2, self.steps, 3))

    @property
    def power(self):
        return self._part(15, 2, (2, self.steps))

    @property
    def inertial_power(self):
        return self._part(17, 2, (2, self.steps))

    @property
    def terms(self):
        if self._term_names is None:
            raise _wingbeat.UnsupportedError("evaluate(..., terms=True) keeps the terms")
        if self._terms is None:
            all_terms = self._part(19, 2 * self._nterms, (2, self.steps, self._nterms))
            terms = {name: all_terms[:, :, t]
                     for name, t in zip(self._term_names, self._term_index)}
            terms.update(_conventional_sums(terms))
            self._terms = terms
        return self._terms

    def __repr__(self):
        return "<wingbeat.Evaluation %d steps, lift %.6g N, power %.6g W>" % (
            self.steps, self.summary["lift"], self.summary["power"])


def evaluate(insect, kinematics=None, model="conventional", coefficients=None, steps=100,
             mode="representative", terms=False, derivatives=None):
    """One wingbeat of `kinematics` (default: the insect's own) on `insect`.

    model: "conventional", "data_driven" or a model file; coefficients: a
    shipped set ("conventional-literature", ...) or a coefficient file,
    default the literature set of the model's kind; steps: uniform time
    steps over the wingbeat (a multiple of 8 evaluates the Wagner states
    exactly on the grid); mode: "representative" or "blade_element";
    terms: keep each term's part of Fz; derivatives: parameter names whose
    analytic derivatives of the summary go to d_summary. Returns an
    Evaluation."""
    if kinematics is None:
        kinematics = insect.kinematics()
    mpath = model_path(model)
    out = _wingbeat._evaluate(insect, kinematics, mpath, coefficients_path(coefficients, mpath),
                              steps, _mode(mode), terms, derivatives)
    return Evaluation(out, derivatives)


def evaluate_batch(insect, kinematics, names, values, model="conventional", coefficients=None,
                   steps=100, mode="representative"):
    """Many wingbeats at once: row i of `values` (2-D, rows × len(names))
    sets the named parameters of a copy of `kinematics`. Returns
    {figure: array of rows}, the stacked per-wingbeat summaries (views of
    one rows × figures array, also under the key "array"). The rows go
    through one wb_qsm_eval_batch call (SIMD lanes where the processor has
    them): equal to evaluate() row by row to ~1e-15 of each figure's scale."""
    if isinstance(names, str):
        names = [names]
    mpath = model_path(model)
    values = np.asarray(values, dtype=float)
    if values.ndim == 1 and len(names) == 1:
        values = values[:, None]
    table = _wingbeat._evaluate_batch(insect, kinematics, mpath,
                                      coefficients_path(coefficients, mpath), steps, _mode(mode),
                                      list(names), values)
    table.flags.writeable = False
    out = {f: table[:, j] for j, f in enumerate(FIGURES)}
    out["array"] = table
    return out
