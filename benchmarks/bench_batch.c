/* The C side of the Python package's cost figures (peers/python_package.py
 * measures the same figures from Python):
 *   eval.conventional.single_us[steps=100]    one wb_qsm_eval of the shipped
 *       hawkmoth hover, both wings, conventional model, an evaluator made
 *       once (what wingbeat.evaluate costs from C)
 *   batch.conventional.wingbeats_per_s[steps=100]   a sweep of the stroke
 *       amplitude over ROWS rows (one wb_qsm_eval_batch, summary figures
 *       kept), as wingbeat.evaluate_batch runs it
 *   batch.MODEL[.two_wings].k64.single_wingbeats_per_s[steps=100]   64 rows
 *       of a sweep of the stroke amplitude and the frequency one call at a
 *       time (wb_kinematics_set_params + wb_qsm_eval), conventional and
 *       data-driven model, the hover (mirrored) and the same flight as
 *       asymmetric kinematics (both wings computed)
 *   batch.MODEL[.two_wings].k64.batch_wingbeats_per_s[steps=100]   the same
 *       rows in one wb_qsm_eval_batch (at wb_qsm_batch_simd's level,
 *       printed as a comment)
 *   batch.MODEL[.two_wings].k64.batch_over_single[steps=100]   throughput
 *       ratio, the median over repeats of the pair single, batch run back
 *       to back
 *     bench_batch [repeats]       environment WB_BENCH_QUICK=1: fewer rows */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_util.h"
#include "wingbeat/wingbeat.h"

enum { STEPS = 100, ROWS = 2000, ROWS_QUICK = 200, MAX_REPEATS = 99 };

enum { K64 = 64 };

/* The K64 rows of the sweep into P (K64 × np): amplitude and frequency. */
static int k64_rows(const wb_kinematics *k, double *P) {
  const int np = wb_kinematics_param_count(k);
  const int amp = wb_kinematics_param_index(k, "right.positional.amplitude");
  const int fr = wb_kinematics_param_index(k, "frequency");
  if (amp < 0 || fr < 0) return 0;
  for (int r = 0; r < K64; r++) {
    double *p = P + (size_t)r * (size_t)np;
    wb_kinematics_get_params(k, p);
    p[amp] = (50.0 + 20.0 * r / (K64 - 1)) * M_PI / 180.0;
    p[fr] *= 0.9 + 0.2 * r / (K64 - 1);
  }
  return 1;
}

/* The k64 figures of one evaluator and kinematics; 0 on failure. */
static int bench_k64(wb_qsm *q, const wb_kinematics *k, const double *hinge, const char *name,
                     int repeats, wb_context *ctx) {
  const int np = wb_kinematics_param_count(k);
  double *P = malloc(sizeof(double) * (size_t)np * K64);
  wb_kinematics *w = wb_kinematics_copy(k);
  wb_qsm_summary s[K64];
  double ts[MAX_REPEATS], tb[MAX_REPEATS], ratio[MAX_REPEATS], sink = 0.0;
  int ok = P && w && k64_rows(k, P);
  for (int r = 0; r < repeats && ok; r++) {
    double t0 = bench_now();
    for (int i = 0; i < K64 && ok; i++)
      ok = wb_kinematics_set_params(w, P + (size_t)i * np, ctx) == WB_OK &&
           wb_qsm_eval(q, w, hinge, 0.0, STEPS, &s[i], ctx) == WB_OK;
    double t1 = bench_now();
    ok = ok && wb_qsm_eval_batch(q, k, P, K64, hinge, 0.0, STEPS, s, ctx) == WB_OK;
    double t2 = bench_now();
    ts[r] = K64 / (t1 - t0);
    tb[r] = K64 / (t2 - t1);
    ratio[r] = tb[r] / ts[r];
    sink += s[K64 - 1].lift;
  }
  if (ok) {
    char fig[128];
    double med, spread;
    bench_stats(ts, repeats, &med, &spread);
    snprintf(fig, sizeof fig, "batch.%s.k64.single_wingbeats_per_s[steps=100]", name);
    bench_report(fig, med, "1/s", repeats, spread);
    bench_stats(tb, repeats, &med, &spread);
    snprintf(fig, sizeof fig, "batch.%s.k64.batch_wingbeats_per_s[steps=100]", name);
    bench_report(fig, med, "1/s", repeats, spread);
    bench_stats(ratio, repeats, &med, &spread);
    snprintf(fig, sizeof fig, "batch.%s.k64.batch_over_single[steps=100]", name);
    bench_report(fig, med, "ratio", repeats, spread);
  }
  if (sink == 12345.678) printf("#\n");
  wb_kinematics_destroy(w);
  free(P);
  return ok;
}

/* The k64 figures of both models, mirrored and two-wing. */
static int bench_k64_all(const wb_insect *ins, const wb_kinematics *k, int repeats,
                         wb_context *ctx) {
  static const char *const model_file[2] = {"embedded:models/conventional.ini",
                                            "embedded:models/data_driven.ini"};
  static const char *const coef_file[2] = {"embedded:coefficients/conventional-literature.ini",
                                           "embedded:coefficients/data-driven-literature.ini"};
  static const char *const short_name[2] = {"conventional", "data_driven"};
  wb_kinematics *ka = wb_kinematics_copy(k);
  int ok = ka && wb_kinematics_set_symmetric(ka, 0, ctx) == WB_OK;
  printf("# batch SIMD level %s\n", wb_qsm_batch_simd());
  for (int mk = 0; mk < 2 && ok; mk++) {
    wb_model *m = NULL;
    wb_qsm *q = NULL;
    ok = wb_model_read(model_file[mk], &m, ctx) == WB_OK &&
         wb_model_read_coefficients(m, coef_file[mk], ctx) == WB_OK &&
         (q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, STEPS, ctx)) != NULL;
    char name[64];
    snprintf(name, sizeof name, "%s.two_wings", short_name[mk]);
    ok = ok && bench_k64(q, k, ins->hinge, short_name[mk], repeats, ctx) &&
         bench_k64(q, ka, ins->hinge, name, repeats, ctx);
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_kinematics_destroy(ka);
  return ok;
}

int main(int argc, char **argv) {
  int repeats = argc > 1 ? atoi(argv[1]) : 9;
  if (repeats < 1 || repeats > MAX_REPEATS) repeats = 9;
  const char *qe = getenv("WB_BENCH_QUICK");
  const int rows = qe && *qe && strcmp(qe, "0") ? ROWS_QUICK : ROWS;
  wb_context *ctx = wb_context_create(1);
  wb_insect *ins = NULL;
  wb_kinematics *k = NULL;
  wb_model *m = NULL;
  wb_qsm *q = NULL;
  wb_status st = wb_insect_read("embedded:hawkmoth/insect.ini", &ins, ctx);
  if (st == WB_OK) st = wb_kinematics_read(ins->kinematics, &k, ctx);
  if (st == WB_OK) st = wb_model_read("embedded:models/conventional.ini", &m, ctx);
  if (st == WB_OK)
    st = wb_model_read_coefficients(m, "embedded:coefficients/conventional-literature.ini", ctx);
  if (st == WB_OK && !(q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, STEPS, ctx)))
    st = WB_ERR_NOMEM;
  const int np = k ? wb_kinematics_param_count(k) : 0;
  const int amp = k ? wb_kinematics_param_index(k, "right.positional.amplitude") : -1;
  double *p = malloc(sizeof(double) * (size_t)(np > 0 ? np : 1));
  double *out = malloc(sizeof(double) * (size_t)rows * WB_QSM_FIGURE_COUNT);
  double *P = malloc(sizeof(double) * (size_t)rows * (size_t)(np > 0 ? np : 1));
  wb_qsm_summary *S = malloc(sizeof *S * (size_t)rows);
  if (st != WB_OK || !p || !out || !P || !S || amp < 0) {
    fprintf(stderr, "bench_batch: set-up failed: %s\n", wb_context_message(ctx));
    return 1;
  }
  wb_kinematics_get_params(k, p);
  double t[MAX_REPEATS];
  wb_qsm_summary s;
  /* single evaluations: the median over repeats of the mean over a loop */
  const int calls = 2000;
  for (int r = 0; r < repeats; r++) {
    double t0 = bench_now();
    for (int c = 0; c < calls && st == WB_OK; c++)
      st = wb_qsm_eval(q, k, ins->hinge, 0.0, STEPS, &s, ctx);
    t[r] = (bench_now() - t0) / calls;
  }
  if (st == WB_OK) bench_report_us("eval.conventional.single_us[steps=100]", t, repeats);
  for (int i = 0; i < rows; i++) {
    memcpy(P + (size_t)i * np, p, sizeof(double) * (size_t)np);
    P[(size_t)i * np + amp] = (50.0 + 20.0 * i / (rows - 1)) * M_PI / 180.0;
  }
  /* one call first: the evaluator's lane tables are allocated once */
  if (st == WB_OK) st = wb_qsm_eval_batch(q, k, P, rows, ins->hinge, 0.0, STEPS, S, ctx);
  for (int r = 0; r < repeats && st == WB_OK; r++) {
    double t0 = bench_now();
    st = wb_qsm_eval_batch(q, k, P, rows, ins->hinge, 0.0, STEPS, S, ctx);
    for (int i = 0; i < rows && st == WB_OK; i++)
      for (int f = 0; f < WB_QSM_FIGURE_COUNT; f++)
        out[i * WB_QSM_FIGURE_COUNT + f] = wb_qsm_summary_figure(&S[i], (wb_qsm_figure)f);
    t[r] = rows / (bench_now() - t0);
  }
  double median, spread;
  if (st == WB_OK) {
    bench_stats(t, repeats, &median, &spread);
    bench_report("batch.conventional.wingbeats_per_s[steps=100]", median, "1/s", repeats, spread);
    /* the sweep's last lift, for a check against the Python batch */
    printf("# last row lift %.17g N\n", out[(rows - 1) * WB_QSM_FIGURE_COUNT + WB_QSM_FIG_LIFT]);
  }
  if (st == WB_OK && !bench_k64_all(ins, k, repeats, ctx)) st = WB_ERR_DOMAIN;
  if (st != WB_OK) fprintf(stderr, "bench_batch: %s\n", wb_context_message(ctx));
  free(p);
  free(out);
  free(P);
  free(S);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_kinematics_destroy(k);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
  return st == WB_OK ? 0 : 1;
}
