"""wingbeat.discover: candidate terms ranked on flight records, and the
discovered model printed as an equation."""
from . import _wingbeat
from ._fit import _number, _records
from ._names import model_path, coefficients_path, insect_path


class Discovery:
    """Candidate terms ranked by recursive elimination: ranked (list of
    {rank, id, name, importance, stability}, stability = the fraction of
    seeds keeping the candidate), model [(name, coefficient, conventional,
    standardized coefficient)] the ridge model of the conventional terms and
    the top survivors without twins (discover's max_correlation), F_z ~ intercept + sum coefficient * term in physical
    units (N per unit of the term: the conventional features in their
    units, the candidate functions in SI), intercept (N), training_nrmse,
    validation_nrmse (on the held-out half of the row groups), lambda,
    point (the discovery point p_tc, wing frame, m). print() shows the
    equation and the ranking."""

    def __init__(self, d):
        self.__dict__.update(d)

    def equation(self):
        parts = ["%s %s [%s]" % ("-" if c < 0 else "+", _number(abs(c)), name)
                 for name, c, _, _ in self.model if c != 0.0]
        text = "Fz ~ %s N\n   " % _number(self.intercept) + "\n   ".join(parts)
        return text + "\n(physical units: N per unit of each term; ridge lambda %.3g)" % self.lam

    @property
    def lam(self):
        return self.__dict__["lambda"]

    def print(self, file=None, top=10):
        print(self.equation(), file=file)
        print("training nRMSE %.4g, validation nRMSE %.4g; %d rows, %d candidates, %d seeds"
              % (self.training_nrmse, self.validation_nrmse, self.rows, self.candidates,
                 self.seeds), file=file)
        for r in self.ranked[:top]:
            print("  %3d  %-40s importance %.4g  stability %.2f"
                  % (r["rank"], r["name"], r["importance"], r["stability"]), file=file)

    def __str__(self):
        return self.equation()

    def __repr__(self):
        return "<wingbeat.Discovery %d survivors, validation nRMSE %.4g>" % (
            len(self.ranked), self.validation_nrmse)


def discover(records, keep=100, seeds=10, model="conventional", coefficients=None, insect=None,
             max_candidates=0, max_correlation=0.95):
    """Ranks the candidate library's terms on flight records (Record objects
    or paths), as `wingbeat discover` does: the elimination keeps `keep`
    survivors, runs with seeds 1..`seeds`; the wing from `insect` or the
    first record's metadata; max_candidates > 0 an evenly spread subset of
    the library (faster). The model takes the top 24 survivors without
    twins: a survivor correlated at |r| >= max_correlation (0 < r <= 1; 1:
    none left out) with a better-ranked one in the model is left out, as
    `wingbeat discover --export-max-correlation`. Returns a Discovery."""
    mpath = model_path(model)
    return Discovery(_wingbeat._discover(
        _records(records), mpath, coefficients_path(coefficients, mpath),
        None if insect is None else insect_path(insect), int(keep), int(seeds),
        int(max_candidates), float(max_correlation)))
