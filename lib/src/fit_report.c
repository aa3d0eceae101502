/* Fit reports beyond F_z (wingbeat/fit.h): the global vertical force of
 * both wings against the reference's, as CFD reports it; the Reynolds
 * numbers a fit saw and the feathering-axis position, for the sanity
 * report. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit_impl.h"
#include "wingbeat/fit.h"

double wb_fit_reynolds(const wb_fit *w, int g, double *lo, double *hi) {
  const int ok = w && g >= 0 && g < w->p->ngr && w->re_hi[g] > 0.0;
  if (lo) *lo = ok ? w->re_lo[g] : 0.0;
  if (hi) *hi = ok ? w->re_hi[g] : 0.0;
  return ok ? exp(w->lnref[g]) : 0.0;
}

/* x̂0 = −∫ x_LE c y dy / ∫ c² y dy, i.e. the strip values −x_LE/c averaged
 * with the weight c² y of a rotational force ∝ c² U, U ∝ y (midpoint rule,
 * 2,000 strips). */
double wb_fit_axis_fraction(const wb_wing *wing) {
  if (!wing) return -1.0;
  const wb_wing_integrals *in = wb_wing_integrals_of(wing);
  const int n = 2000;
  double num = 0.0, den = 0.0;
  for (int i = 0; i < n; i++) {
    const double y = in->y_root + (i + 0.5) * (in->y_tip - in->y_root) / n;
    double le = 0.0, te = 0.0;
    const double c = wb_wing_chord(wing, y, &le, &te);
    num -= le * c * y;
    den += c * c * y;
  }
  return den > 0.0 ? num / den : -1.0;
}

/* Sets x (β then γ) as the coefficients of q's model. */
static wb_status set_coefficients(wb_qsm *q, const double *x, wb_context *ctx) {
  wb_model *m = wb_qsm_model(q);
  wb_status st = wb_model_set_beta(m, x, ctx);
  return st == WB_OK ? wb_model_set_gamma(m, x + wb_model_beta_count(m), ctx) : st;
}

static int selected(const wb_dataset *d, int k, const unsigned char *flag, unsigned char keep,
                    int record, int *rec, size_t *begin, size_t *end) {
  if (wb_dataset_wingbeat(d, k, rec, begin, end, NULL) != WB_OK) return 0;
  return (!flag || flag[k] == keep) && (record < 0 || *rec == record);
}

wb_status wb_fit_vertical_error(wb_qsm *const *qsm, const wb_dataset *d, const double *x,
                                const unsigned char *flag, unsigned char keep, int record,
                                double *nrmse, wb_context *ctx) {
  if (!qsm || !d || !x || !nrmse)
    return wb_fail(ctx, WB_ERR_NULL, "wb_fit_vertical_error: NULL argument");
  const int nwb = wb_dataset_wingbeat_count(d);
  size_t total = 0, begin, end;
  int rec;
  for (int k = 0; k < nwb; k++)
    if (selected(d, k, flag, keep, record, &rec, &begin, &end)) total += end - begin;
  if (total == 0) return wb_fail(ctx, WB_ERR_DOMAIN, "vertical force: no wingbeat selected");
  double *model = malloc(sizeof(double) * total * 2), *ref = model ? model + total : NULL;
  if (!model) return wb_fail(ctx, WB_ERR_NOMEM, "vertical force: out of memory");
  wb_status st = WB_OK;
  size_t n = 0;
  for (int k = 0; k < nwb && st == WB_OK; k++) {
    if (!selected(d, k, flag, keep, record, &rec, &begin, &end)) continue;
    const wb_record *r = wb_dataset_record(d, rec);
    const double *yr = wb_record_column_by_name(r, WB_COL_RIGHT_FZ_G);
    const double *yl = wb_record_column_by_name(r, WB_COL_LEFT_FZ_G);
    if (!yr || !yl) {
      st = wb_fail(ctx, WB_ERR_MISSING_KEY, "%s: no reference force column %s",
                   wb_record_label(r), yr ? WB_COL_LEFT_FZ_G : WB_COL_RIGHT_FZ_G);
      break;
    }
    if (!qsm[rec]) {
      st = wb_fail(ctx, WB_ERR_NULL, "vertical force: no evaluator for record %d", rec);
      break;
    }
    if (end - begin > (size_t)wb_qsm_max_steps(qsm[rec])) {
      st = wb_fail(ctx, WB_ERR_SIZE, "%s: wingbeat %d has %zu rows, the evaluator %d",
                   wb_record_label(r), k, end - begin, wb_qsm_max_steps(qsm[rec]));
      break;
    }
    st = set_coefficients(qsm[rec], x, ctx);
    if (st == WB_OK)
      st = wb_qsm_eval_record(qsm[rec], r, begin, (int)(end - begin), NULL, NULL, ctx);
    if (st != WB_OK) break;
    const double *gr = wb_qsm_output(qsm[rec], WB_RIGHT)->F_global;
    const double *gl = wb_qsm_output(qsm[rec], WB_LEFT)->F_global;
    for (size_t i = 0; i < end - begin; i++, n++) {
      model[n] = gr[3 * i + 2] + gl[3 * i + 2];
      ref[n] = yr[begin + i] + yl[begin + i];
    }
  }
  if (st == WB_OK) st = wb_metric_nrmse(n, model, ref, NULL, nrmse, ctx);
  free(model);
  return st;
}
