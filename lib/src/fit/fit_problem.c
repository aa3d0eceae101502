/* The fit problem (wingbeat/fit.h): samples of the QSM's features φ_j (each
 * term without its coefficient, paper App. B and D), the Reynolds numbers
 * of each group, the target F_z and a weight, labelled by record and
 * wingbeat; filled from evaluations or a dataset of records; subsets and
 * the seeded split by whole wingbeats (Fisher–Yates); the prediction
 * F = Σ_j β_j φ_j f_g(j)(Re; γ) with the Reynolds factors
 * exp(γ1 Re^γ2) or 1 + γ1 Re^γ2, and its error (the paper's normalized
 * RMSE). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit/fit_impl.h"

/* ---- problem ------------------------------------------------------------------ */

wb_fit_problem *wb_fit_problem_create(const wb_model *model, wb_context *ctx) {
  if (!model) {
    wb_fail(ctx, WB_ERR_NULL, "wb_fit_problem_create: model is NULL");
    return NULL;
  }
  wb_fit_problem *p = calloc(1, sizeof *p);
  if (!p) goto nomem;
  p->model = wb_model_copy(model);
  p->nb = wb_model_beta_count(model);
  p->ngr = wb_model_group_count(model);
  p->ng = wb_model_gamma_count(model);
  if (!p->model) goto nomem;
  if (p->ng != 2 * p->ngr) {
    wb_fail(ctx, WB_ERR_SIZE, "fit: %d gamma for %d Reynolds groups", p->ng, p->ngr);
    wb_fit_problem_destroy(p);
    return NULL;
  }
  p->beta_group = malloc(sizeof(int) * (size_t)(p->nb > 0 ? p->nb : 1));
  p->beta_enabled = malloc((size_t)(p->nb > 0 ? p->nb : 1));
  p->factor = malloc(sizeof(wb_reynolds_factor) * (size_t)(p->ngr > 0 ? p->ngr : 1));
  if (!p->beta_group || !p->beta_enabled || !p->factor) goto nomem;
  for (int j = 0; j < p->nb; j++) {
    p->beta_group[j] = wb_model_beta_group(model, j);
    p->beta_enabled[j] = (unsigned char)(wb_model_term_enabled(model, wb_model_beta_term(model, j)) != 0);
  }
  for (int g = 0; g < p->ngr; g++) p->factor[g] = wb_model_group_factor(model, g);
  return p;
nomem:
  wb_fit_problem_destroy(p);
  wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory for the problem");
  return NULL;
}

void wb_fit_problem_destroy(wb_fit_problem *p) {
  if (!p) return;
  wb_model_destroy(p->model);
  free(p->phi);
  free(p->re);
  free(p->y);
  free(p->w);
  free(p->rec);
  free(p->wb);
  free(p->beta_group);
  free(p->beta_enabled);
  free(p->factor);
  free(p);
}

const wb_model *wb_fit_problem_model(const wb_fit_problem *p) { return p ? p->model : NULL; }
int wb_fit_problem_sample_count(const wb_fit_problem *p) { return p ? p->n : 0; }
int wb_fit_problem_record_count(const wb_fit_problem *p) { return p ? p->nrec : 0; }
int wb_fit_problem_wingbeat_count(const wb_fit_problem *p) { return p ? p->nwb : 0; }
const double *wb_fit_problem_targets(const wb_fit_problem *p) { return p ? p->y : NULL; }
const int *wb_fit_problem_records(const wb_fit_problem *p) { return p ? p->rec : NULL; }
const int *wb_fit_problem_wingbeats(const wb_fit_problem *p) { return p ? p->wb : NULL; }

/* Column-major storage with stride cap: growing moves every column. */
static wb_status reserve(wb_fit_problem *p, int need, wb_context *ctx) {
  if (need <= p->cap) return WB_OK;
  int cap = p->cap > 0 ? p->cap : 1024;
  while (cap < need) cap = cap > (1 << 29) ? need : 2 * cap;
  const size_t C = (size_t)cap;
  double *phi = malloc(sizeof(double) * C * (size_t)(p->nb > 0 ? p->nb : 1));
  double *re = malloc(sizeof(double) * C * (size_t)(p->ngr > 0 ? p->ngr : 1));
  double *y = realloc(p->y, sizeof(double) * C);
  if (y) p->y = y;
  double *w = realloc(p->w, sizeof(double) * C);
  if (w) p->w = w;
  int *rec = realloc(p->rec, sizeof(int) * C);
  if (rec) p->rec = rec;
  int *wb = realloc(p->wb, sizeof(int) * C);
  if (wb) p->wb = wb;
  if (!phi || !re || !y || !w || !rec || !wb) {
    free(phi);
    free(re);
    return wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory for %d samples", need);
  }
  for (int j = 0; j < p->nb; j++)
    if (p->n) memcpy(phi + (size_t)j * C, p->phi + (size_t)j * p->cap, sizeof(double) * (size_t)p->n);
  for (int g = 0; g < p->ngr; g++)
    if (p->n) memcpy(re + (size_t)g * C, p->re + (size_t)g * p->cap, sizeof(double) * (size_t)p->n);
  free(p->phi);
  free(p->re);
  p->phi = phi;
  p->re = re;
  p->cap = cap;
  return WB_OK;
}

wb_status wb_fit_problem_add(wb_fit_problem *p, int n, const double *phi,
                             const double *reynolds, const double *y, const double *weight,
                             double scale, int record, int wingbeat, wb_context *ctx) {
  if (!p || (n > 0 && (!phi || !y || (p->ngr > 0 && !reynolds))))
    return wb_fail(ctx, WB_ERR_NULL, "wb_fit_problem_add: NULL argument");
  if (n < 0 || record < 0 || wingbeat < 0 || !(scale >= 0.0) || !isfinite(scale))
    return wb_fail(ctx, WB_ERR_DOMAIN,
                   "wb_fit_problem_add: n %d, record %d, wingbeat %d, weight %g", n, record,
                   wingbeat, scale);
  for (size_t i = 0; i < (size_t)n; i++) {
    if (!isfinite(y[i])) return wb_fail(ctx, WB_ERR_NONFINITE, "fit: target %zu not finite", i);
    if (weight && !(weight[i] >= 0.0 && isfinite(weight[i])))
      return wb_fail(ctx, WB_ERR_DOMAIN, "fit: weight %zu is %g", i, weight[i]);
    for (int j = 0; j < p->nb; j++)
      if (!isfinite(phi[i * (size_t)p->nb + j]))
        return wb_fail(ctx, WB_ERR_NONFINITE, "fit: feature %s of sample %zu not finite",
                       wb_model_beta_name(p->model, j), i);
    for (int g = 0; g < p->ngr; g++)
      if (!isfinite(reynolds[i * (size_t)p->ngr + g]))
        return wb_fail(ctx, WB_ERR_NONFINITE, "fit: Re of sample %zu not finite", i);
  }
  if ((long)p->n + n > (1L << 30)) return wb_fail(ctx, WB_ERR_SIZE, "fit: too many samples");
  wb_status st = reserve(p, p->n + n, ctx);
  if (st != WB_OK) return st;
  const size_t C = (size_t)p->cap, n0 = (size_t)p->n;
  for (size_t i = 0; i < (size_t)n; i++) {
    for (int j = 0; j < p->nb; j++) p->phi[(size_t)j * C + n0 + i] = phi[i * (size_t)p->nb + j];
    for (int g = 0; g < p->ngr; g++)
      p->re[(size_t)g * C + n0 + i] = reynolds[i * (size_t)p->ngr + g];
    p->y[n0 + i] = y[i];
    p->w[n0 + i] = scale * (weight ? weight[i] : 1.0);
    p->rec[n0 + i] = record;
    p->wb[n0 + i] = wingbeat;
  }
  p->n += n;
  if (n > 0) {
    if (record + 1 > p->nrec) p->nrec = record + 1;
    if (wingbeat + 1 > p->nwb) p->nwb = wingbeat + 1;
  }
  return WB_OK;
}

wb_status wb_fit_problem_add_qsm(wb_fit_problem *p, const wb_qsm *q, wb_side side,
                                 const double *y, double scale, int record, int wingbeat,
                                 wb_context *ctx) {
  if (!p || !q || !y) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_problem_add_qsm: NULL argument");
  const wb_model *m = wb_qsm_model_const(q);
  if (wb_model_kind_of(m) != wb_model_kind_of(p->model) || wb_model_beta_count(m) != p->nb ||
      wb_model_group_count(m) != p->ngr)
    return wb_fail(ctx, WB_ERR_SIZE, "fit: the evaluator's model (%s) is not the problem's (%s)",
                   wb_model_kind_name(wb_model_kind_of(m)),
                   wb_model_kind_name(wb_model_kind_of(p->model)));
  const double *phi = NULL, *re = NULL;
  int steps = 0;
  wb_status st = wb_qsm_features(q, side, &phi, &re, &steps);
  if (st != WB_OK) return wb_fail(ctx, st, "fit: no evaluation to take features from");
  return wb_fit_problem_add(p, steps, phi, re, y, NULL, scale, record, wingbeat, ctx);
}

/* The record path: the QSM evaluated on rows [row0, row0 + steps) of a
 * record (poses from the record, Wagner states at t − T/8 interpolated).
 * This is the only place that needs wb_qsm_eval_record (qsm.h). */
static wb_status eval_record_rows(wb_qsm *q, const wb_record *r, size_t row0, size_t steps,
                                  wb_context *ctx) {
  if (steps > (size_t)wb_qsm_max_steps(q))
    return wb_fail(ctx, WB_ERR_SIZE, "%s: %zu rows for an evaluator of %d steps",
                   wb_record_label(r), steps, wb_qsm_max_steps(q));
  return wb_qsm_eval_record(q, r, row0, (int)steps, NULL, NULL, ctx); /* hinge: hinge_m */
}

/* The three global components of one wing of the last evaluation of q as
 * samples: features the β-columns of each component's coefficient Jacobian
 * at γ = 0 (where every Reynolds factor is 1), Reynolds numbers those of
 * the F_z features, targets the wing's global reference columns y[c]. */
static wb_status add_global_rows(wb_fit_problem *p, wb_qsm *q, wb_side side,
                                 const double *const y[3], size_t row0, double scale, int record,
                                 int wingbeat, wb_context *ctx) {
  static const wb_qsm_quantity comp[3] = {WB_QSM_Q_F_GLOBAL_X, WB_QSM_Q_F_GLOBAL_Y,
                                          WB_QSM_Q_F_GLOBAL_Z};
  wb_model *m = wb_qsm_model(q);
  const int nb = wb_model_beta_count(m), ng = wb_model_gamma_count(m), nx = nb + ng;
  const double *phi = NULL, *re = NULL;
  int steps = 0;
  wb_status st = wb_qsm_features(q, side, &phi, &re, &steps);
  if (st != WB_OK) return wb_fail(ctx, st, "fit: no evaluation to take features from");
  double *gamma = malloc(sizeof(double) * (size_t)(ng > 0 ? ng : 1));
  double *zero = calloc((size_t)(ng > 0 ? ng : 1), sizeof(double));
  double *J = malloc(sizeof(double) * (size_t)steps * (size_t)nx);
  double *feat = malloc(sizeof(double) * (size_t)steps * (size_t)nb);
  if (!gamma || !zero || !J || !feat) st = wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  if (st == WB_OK) {
    memcpy(gamma, wb_model_gamma(m), sizeof(double) * (size_t)ng);
    st = wb_model_set_gamma(m, zero, ctx);
  }
  for (int c = 0; c < 3 && st == WB_OK; c++) {
    st = wb_qsm_jacobian_of(q, side, comp[c], J, ctx);
    for (int i = 0; st == WB_OK && i < steps; i++)
      memcpy(feat + (size_t)i * nb, J + (size_t)i * nx, sizeof(double) * (size_t)nb);
    if (st == WB_OK)
      st = wb_fit_problem_add(p, steps, feat, re, y[c] + row0, NULL, scale, record, wingbeat, ctx);
  }
  if (gamma && zero) {
    wb_status rs = wb_model_set_gamma(m, gamma, ctx);
    if (st == WB_OK) st = rs;
  }
  free(gamma);
  free(zero);
  free(J);
  free(feat);
  return st;
}

wb_status wb_fit_problem_add_dataset(wb_fit_problem *p, wb_qsm *const *qsm,
                                     const wb_dataset *d, wb_context *ctx) {
  return wb_fit_problem_add_dataset_target(p, qsm, d, WB_FIT_TARGET_FZ, ctx);
}

wb_status wb_fit_problem_add_dataset_target(wb_fit_problem *p, wb_qsm *const *qsm,
                                            const wb_dataset *d, wb_fit_target target,
                                            wb_context *ctx) {
  if (!p || !qsm || !d) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_problem_add_dataset: NULL argument");
  if (target != WB_FIT_TARGET_FZ && target != WB_FIT_TARGET_GLOBAL)
    return wb_fail(ctx, WB_ERR_DOMAIN, "wb_fit_problem_add_dataset: unknown target %d", (int)target);
  static const char *const global[2][3] = {
      {WB_COL_RIGHT_FX_G, WB_COL_RIGHT_FY_G, WB_COL_RIGHT_FZ_G},
      {WB_COL_LEFT_FX_G, WB_COL_LEFT_FY_G, WB_COL_LEFT_FZ_G}};
  const int nwb = wb_dataset_wingbeat_count(d);
  for (int k = 0; k < nwb; k++) {
    int rec = 0;
    size_t begin = 0, end = 0;
    wb_status st = wb_dataset_wingbeat(d, k, &rec, &begin, &end, ctx);
    if (st != WB_OK) return st;
    const wb_record *r = wb_dataset_record(d, rec);
    const double *yr = wb_record_column_by_name(r, WB_COL_RIGHT_FZ);
    const double *yl = wb_record_column_by_name(r, WB_COL_LEFT_FZ);
    const double *yg[2][3];
    int wings = 0;
    for (int side = 0; side < 2; side++) {
      int all = 1;
      for (int c = 0; c < 3; c++) all &= (yg[side][c] = wb_record_column_by_name(r, global[side][c])) != NULL;
      if (!all) yg[side][0] = NULL;
      wings += all;
    }
    if (target == WB_FIT_TARGET_FZ && !yr)
      return wb_fail(ctx, WB_ERR_MISSING_KEY, "%s: no reference force column %s",
                     wb_record_label(r), WB_COL_RIGHT_FZ);
    if (target == WB_FIT_TARGET_GLOBAL && wings == 0)
      return wb_fail(ctx, WB_ERR_MISSING_KEY,
                     "%s: no global reference force columns (%s, %s, %s or the left wing's)",
                     wb_record_label(r), global[0][0], global[0][1], global[0][2]);
    if (!qsm[rec]) return wb_fail(ctx, WB_ERR_NULL, "fit: no evaluator for record %d", rec);
    if (end - begin > (size_t)wb_qsm_max_steps(qsm[rec]))
      return wb_fail(ctx, WB_ERR_SIZE, "%s: wingbeat %d has %zu rows, the evaluator %d",
                     wb_record_label(r), k, end - begin, wb_qsm_max_steps(qsm[rec]));
    st = eval_record_rows(qsm[rec], r, begin, end - begin, ctx);
    const double wr = wb_dataset_weight(d, rec);
    if (target == WB_FIT_TARGET_GLOBAL) {
      for (int side = 0; side < 2 && st == WB_OK; side++)
        if (yg[side][0])
          st = add_global_rows(p, qsm[rec], (wb_side)side, yg[side], begin, wr, rec, k, ctx);
      if (st != WB_OK) return st;
      continue;
    }
    if (st == WB_OK) st = wb_fit_problem_add_qsm(p, qsm[rec], WB_RIGHT, yr + begin, wr, rec, k, ctx);
    if (st == WB_OK && yl)
      st = wb_fit_problem_add_qsm(p, qsm[rec], WB_LEFT, yl + begin, wr, rec, k, ctx);
    if (st != WB_OK) return st;
  }
  return WB_OK;
}

wb_status wb_fit_problem_balance_records(wb_fit_problem *p, wb_context *ctx) {
  if (!p) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_problem_balance_records: NULL problem");
  const int nrec = p->nrec;
  double *energy = calloc((size_t)(nrec > 0 ? nrec : 1), sizeof *energy);
  if (!energy) return wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  for (int i = 0; i < p->n; i++) energy[p->rec[i]] += p->w[i] * p->y[i] * p->y[i];
  for (int i = 0; i < p->n; i++)
    if (energy[p->rec[i]] > 0.0) p->w[i] /= energy[p->rec[i]];
  free(energy);
  return WB_OK;
}

wb_fit_problem *wb_fit_problem_subset(const wb_fit_problem *p, const unsigned char *flag,
                                      int nflags, unsigned char keep, wb_context *ctx) {
  if (!p || !flag) {
    wb_fail(ctx, WB_ERR_NULL, "wb_fit_problem_subset: NULL argument");
    return NULL;
  }
  if (nflags < p->nwb) {
    wb_fail(ctx, WB_ERR_SIZE, "fit: %d flags for %d wingbeats", nflags, p->nwb);
    return NULL;
  }
  wb_fit_problem *s = wb_fit_problem_create(p->model, ctx);
  if (!s) return NULL;
  int count = 0;
  for (int i = 0; i < p->n; i++) count += flag[p->wb[i]] == keep;
  if (reserve(s, count > 0 ? count : 1, ctx) != WB_OK) {
    wb_fit_problem_destroy(s);
    return NULL;
  }
  const size_t C = (size_t)s->cap, PC = (size_t)p->cap;
  int k = 0;
  for (int i = 0; i < p->n; i++) {
    if (flag[p->wb[i]] != keep) continue;
    for (int j = 0; j < p->nb; j++) s->phi[(size_t)j * C + k] = p->phi[(size_t)j * PC + i];
    for (int g = 0; g < p->ngr; g++) s->re[(size_t)g * C + k] = p->re[(size_t)g * PC + i];
    s->y[k] = p->y[i];
    s->w[k] = p->w[i];
    s->rec[k] = p->rec[i];
    s->wb[k] = p->wb[i];
    k++;
  }
  s->n = k;
  /* labels keep their meaning: counts as in the parent */
  s->nrec = p->nrec;
  s->nwb = p->nwb;
  return s;
}

wb_status wb_fit_problem_split(const wb_fit_problem *p, double fraction, uint64_t seed,
                               unsigned char *flag, wb_context *ctx) {
  if (!p || !flag) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_problem_split: NULL argument");
  if (!(fraction >= 0.0 && fraction <= 1.0))
    return wb_fail(ctx, WB_ERR_DOMAIN, "fit: validation fraction %g not in [0, 1]", fraction);
  const int W = p->nwb;
  int *order = malloc(sizeof(int) * (size_t)(W > 0 ? W : 1));
  wb_context *rng = wb_context_create(seed);
  if (!order || !rng) {
    free(order);
    wb_context_destroy(rng);
    return wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  }
  for (int k = 0; k < W; k++) order[k] = k;
  for (int k = W - 1; k > 0; k--) { /* Fisher–Yates */
    int j = (int)(wb_rand_u64(rng) % (uint64_t)(k + 1));
    int t = order[k];
    order[k] = order[j];
    order[j] = t;
  }
  const int nval = (int)lround(fraction * W);
  for (int k = 0; k < W; k++) flag[k] = 0;
  for (int k = 0; k < nval; k++) flag[order[k]] = 1;
  free(order);
  wb_context_destroy(rng);
  return WB_OK;
}

/* Re^γ2 convention of qsm.h: 0 for Re ≤ 0. */
static void group_factor(wb_reynolds_factor kind, double g1, double g2, double re, double *f,
                         double *d1, double *d2) {
  if (!(re > 0.0)) {
    *f = 1.0;
    *d1 = *d2 = 0.0;
    return;
  }
  const double L = log(re), u = exp(g2 * L), e = g1 * u;
  if (kind == WB_REYNOLDS_LINEAR) {
    *f = 1.0 + e;
    *d1 = u;
    *d2 = e * L;
  } else {
    *f = exp(e);
    *d1 = u * *f;
    *d2 = e * L * *f;
  }
}

wb_status wb_fit_problem_predict(const wb_fit_problem *p, const double *x, double *F,
                                 wb_context *ctx) {
  if (!p || !x || !F) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_problem_predict: NULL argument");
  const size_t C = (size_t)p->cap;
  for (int i = 0; i < p->n; i++) F[i] = 0.0;
  for (int g = -1; g < p->ngr; g++) {
    const double g1 = g >= 0 ? x[p->nb + 2 * g] : 0.0, g2 = g >= 0 ? x[p->nb + 2 * g + 1] : 0.0;
    for (int i = 0; i < p->n; i++) {
      double sum = 0.0;
      for (int j = 0; j < p->nb; j++)
        if (p->beta_group[j] == g && x[j] != 0.0) sum += x[j] * p->phi[(size_t)j * C + i];
      if (sum == 0.0) continue;
      double f = 1.0, d1, d2;
      if (g >= 0) group_factor(p->factor[g], g1, g2, p->re[(size_t)g * C + i], &f, &d1, &d2);
      F[i] += f * sum;
    }
  }
  for (int i = 0; i < p->n; i++)
    if (!isfinite(F[i])) return wb_fail(ctx, WB_ERR_NONFINITE, "fit: F_z of sample %d not finite", i);
  return WB_OK;
}

/* Gathers F, y and w of the samples with record label `record` (< 0: any)
 * and wingbeat label `wingbeat` (< 0: any) into Fs, ys, ws (n values) and
 * gives their weighted MSE and the paper's normalized RMSE (either NULL):
 * the one metric of wb_fit_problem_error and wb_fit_problem_wingbeat_errors. */
static wb_status selection_error(const wb_fit_problem *p, const double *F, int record,
                                 int wingbeat, double *Fs, double *ys, double *ws, double *mse,
                                 double *nrmse, wb_context *ctx) {
  size_t n = 0;
  double sw = 0.0, se = 0.0;
  for (int i = 0; i < p->n; i++) {
    if ((record >= 0 && p->rec[i] != record) || (wingbeat >= 0 && p->wb[i] != wingbeat)) continue;
    double e = F[i] - p->y[i];
    se += p->w[i] * e * e;
    sw += p->w[i];
    Fs[n] = F[i];
    ys[n] = p->y[i];
    ws[n] = p->w[i];
    n++;
  }
  if (n == 0 || !(sw > 0.0))
    return wb_fail(ctx, WB_ERR_DOMAIN, "fit: no samples of positive weight%s",
                   wingbeat >= 0 ? " in that wingbeat" : record >= 0 ? " in that record" : "");
  if (mse) *mse = se / sw;
  return nrmse ? wb_metric_nrmse(n, Fs, ys, ws, nrmse, ctx) : WB_OK;
}

wb_status wb_fit_problem_error(const wb_fit_problem *p, const double *x, int record,
                               double *mse, double *nrmse, wb_context *ctx) {
  if (!p || !x) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_problem_error: NULL argument");
  double *F = malloc(sizeof(double) * (size_t)(4 * p->n + 1));
  if (!F) return wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  wb_status st = wb_fit_problem_predict(p, x, F, ctx);
  if (st == WB_OK)
    st = selection_error(p, F, record, -1, F + p->n, F + 2 * p->n, F + 3 * p->n, mse, nrmse,
                         ctx);
  free(F);
  return st;
}

wb_status wb_fit_problem_error_sums(const wb_fit_problem *p, const double *x, int record,
                                    double s[4], wb_context *ctx) {
  if (!p || !x || !s) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_problem_error_sums: NULL argument");
  double *F = malloc(sizeof(double) * (size_t)(p->n + 1));
  if (!F) return wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  wb_status st = wb_fit_problem_predict(p, x, F, ctx);
  s[0] = s[1] = 0.0;
  s[2] = s[3] = -HUGE_VAL;
  for (int i = 0; st == WB_OK && i < p->n; i++) {
    if ((record >= 0 && p->rec[i] != record) || !(p->w[i] > 0.0)) continue;
    const double e = F[i] - p->y[i];
    s[0] += p->w[i] * e * e;
    s[1] += p->w[i];
    s[2] = fmax(s[2], p->y[i]);
    s[3] = fmax(s[3], -p->y[i]);
  }
  free(F);
  return st;
}

wb_status wb_fit_problem_wingbeat_errors(const wb_fit_problem *p, const double *x,
                                         double *nrmse, wb_context *ctx) {
  if (!p || !x || !nrmse)
    return wb_fail(ctx, WB_ERR_NULL, "wb_fit_problem_wingbeat_errors: NULL argument");
  for (int k = 0; k < p->nwb; k++) nrmse[k] = NAN;
  /* F (n), then one wingbeat's F, y, w gathered (3m) and the selection's
   * work (3m), m ≤ n; the samples ordered by wingbeat label (counting sort) */
  double *F = malloc(sizeof(double) * (size_t)(7 * p->n + 1));
  int *first = calloc((size_t)p->nwb + 2, sizeof *first);
  int *order = malloc(sizeof(int) * (size_t)(p->n + 1));
  wb_context *quiet = wb_context_create(0);
  wb_status st = WB_OK;
  if (!F || !first || !order || !quiet) st = wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  if (st == WB_OK) st = wb_fit_problem_predict(p, x, F, ctx);
  if (st == WB_OK) {
    for (int i = 0; i < p->n; i++) first[p->wb[i] + 2]++;
    for (int k = 0; k < p->nwb; k++) first[k + 2] += first[k + 1];
    for (int i = 0; i < p->n; i++) order[first[p->wb[i] + 1]++] = i; /* first[k] now begins k */
  }
  for (int k = 0; st == WB_OK && k < p->nwb; k++) {
    const int m = first[k + 1] - first[k];
    if (m == 0) continue;
    double *Fk = F + p->n, *yk = Fk + m, *wk = yk + m, *work = wk + m;
    for (int j = 0; j < m; j++) {
      const int i = order[first[k] + j];
      Fk[j] = F[i];
      yk[j] = p->y[i];
      wk[j] = p->w[i];
    }
    wb_fit_problem view = *p; /* wingbeat k's samples alone */
    view.n = m;
    view.y = yk;
    view.w = wk;
    double e = NAN;
    if (selection_error(&view, Fk, -1, -1, work, work + m, work + 2 * m, NULL, &e, quiet) ==
        WB_OK)
      nrmse[k] = e;
  }
  free(F);
  free(first);
  free(order);
  wb_context_destroy(quiet);
  return st;
}
