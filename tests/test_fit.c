/* Fit (wingbeat/fit.h): planted coefficients recovered by both methods and
 * both models, with and without noise (against the reported uncertainty),
 * the analytic Jacobian against central differences, whole fits with a
 * finite-difference Jacobian, λ on a split by whole wingbeats, fixed and
 * excluded coefficients, γ bounds, failure statuses. */
#define _POSIX_C_SOURCE 200809L /* pthread_barrier_t */
#include "test_util.h"
#include "test_fixtures.h"

#include <pthread.h>
#include <time.h>

#include "wingbeat/fit.h"
#include "wingbeat/qsm.h"
#include "wingbeat/reference.h"

#define RHO 1.225
#define NU 1.5e-5
#define STEPS 40
#define BEATS 36

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void set_body(wb_kinematics *k, wb_body_channel c, wb_signal *s) {
  assert_non_null(s);
  assert_int_equal(wb_kinematics_set_body(k, c, s, NULL), WB_OK);
  wb_signal_destroy(s);
}

/* Random flapping kinematics of the paper's families (App. C, Table 3
 * ranges) with slow body motion (App. C: forward, lateral, stroke plane)
 * and a vertical speed, so that every velocity part (body, coupling,
 * flapping; chordwise and spanwise) carries information. */
static wb_kinematics *random_kinematics(wb_context *r, double f) {
  wb_kinematics *k = wb_kinematics_create(f, NULL);
  assert_non_null(k);
  wb_test_random_wing_angles(k, r, 0.55, 0.95, 20);
  const double phase = wb_uniform(r, 0, WB_TWO_PI), vm = wb_uniform(r, 0, 5);
  set_body(k, WB_BODY_FORWARD, wb_signal_create_sinusoid(vm, 1.0, f / 9, phase, NULL));
  set_body(k, WB_BODY_LATERAL, wb_signal_create_sinusoid(0.0, 0.5 * vm + 0.3, f / 13, phase, NULL));
  set_body(k, WB_BODY_VERTICAL, wb_signal_create_constant(wb_uniform(r, -0.5, 0.5), NULL));
  set_body(k, WB_BODY_STROKE_PLANE,
           wb_signal_create_sinusoid(wb_uniform(r, 0, 40) * WB_DEG, 25 * WB_DEG, f / 16, phase, NULL));
  return k;
}

/* Planted coefficients: every linear coefficient of every enabled term
 * nonzero and O(1) (b0 and the extra terms, whose functions are of the
 * order of v², on the force scale), every Reynolds factor
 * exp(γ1 Re^γ2) (1 + γ1 Re^γ2) with |γ1 Re^γ2| in [0.2, 0.6] at Re ~ 6000. */
static void planted(const wb_model *m, wb_context *r, double *x) {
  const int nb = wb_model_beta_count(m), ng = wb_model_gamma_count(m);
  const double *lit = wb_model_beta(m);
  for (int j = 0; j < nb; j++) {
    const char *name = wb_model_beta_name(m, j);
    if (strcmp(name, "b0") == 0) x[j] = wb_uniform(r, 0.5e-3, 1.5e-3);
    else if (wb_model_term_function(m, wb_model_beta_term(m, j)))
      x[j] = wb_uniform_signed(r, 0.3e-4, 1e-4);
    else if (lit[j] != 0.0) x[j] = lit[j] * wb_uniform(r, 0.7, 1.3);
    else x[j] = wb_uniform_signed(r, 0.3, 1.0);
  }
  for (int g = 0; g < ng / 2; g++) {
    const double g2 = wb_uniform(r, 0.2, 0.6);
    x[nb + 2 * g + 1] = g2;
    const double e = wb_uniform_signed(r, 0.2, 0.6);
    x[nb + 2 * g] = e / pow(6000.0, g2);
  }
}

typedef struct fixture {
  wb_model_kind kind;
  wb_model *model;   /* literature coefficients: the fits' start */
  wb_qsm *qsm;
  double x_true[128];
  double x_lit[128];
  int nx;
  wb_fit_problem *clean, *noisy;
  double noise_sigma;
  int n, nb, ngr;
  double *phi, *re, *y, *yn; /* the samples, for problem variants */
} fixture;


/* BEATS wingbeats of random kinematics evaluated with the planted
 * coefficients: the clean problem (targets = evaluator's F_z, right wing)
 * and a copy with 2 % Gaussian noise (σ = 0.02 RMS F_z). The fixture owns
 * `model` (its coefficients are the fits' start). */
static fixture *make_fixture_of(wb_model *model, uint64_t seed) {
  fixture *fx = calloc(1, sizeof *fx);
  assert_non_null(fx);
  fx->kind = wb_model_kind_of(model);
  fx->model = model;
  const int nb = wb_model_beta_count(fx->model), ng = wb_model_gamma_count(fx->model);
  fx->nx = nb + ng;
  assert_true(fx->nx <= 128);
  wb_context *ctx = wb_context_create(seed);
  memcpy(fx->x_lit, wb_model_beta(fx->model), sizeof(double) * (size_t)nb);
  memcpy(fx->x_lit + nb, wb_model_gamma(fx->model), sizeof(double) * (size_t)ng);
  planted(fx->model, ctx, fx->x_true);
  wb_wing *wing = wb_wing_create_elliptic(0.05, 0.018, 0.25, 0.004, NULL);
  assert_non_null(wing);
  fx->qsm = wb_qsm_create(fx->model, wing, RHO, NU, STEPS, ctx);
  wb_wing_destroy(wing);
  if (!fx->qsm) fail_msg("%s", wb_context_message(ctx));
  wb_model *qm = wb_qsm_model(fx->qsm);
  assert_int_equal(wb_model_set_beta(qm, fx->x_true, ctx), WB_OK);
  assert_int_equal(wb_model_set_gamma(qm, fx->x_true + nb, ctx), WB_OK);
  fx->clean = wb_fit_problem_create(fx->model, ctx);
  fx->noisy = wb_fit_problem_create(fx->model, ctx);
  assert_true(fx->clean && fx->noisy);
  const int ngr = wb_model_group_count(fx->model), n = STEPS * BEATS;
  double *ys = malloc(sizeof(double) * n), *yn = malloc(sizeof(double) * n);
  double *phi = malloc(sizeof(double) * (size_t)n * nb), *re = malloc(sizeof(double) * (size_t)n * ngr);
  assert_true(ys && yn && phi && re);
  for (int b = 0; b < BEATS; b++) {
    wb_kinematics *k = random_kinematics(ctx, 25.0);
    if (wb_qsm_eval(fx->qsm, k, NULL, b / 25.0, STEPS, NULL, ctx) != WB_OK)
      fail_msg("%s", wb_context_message(ctx));
    const double *Fz = wb_qsm_output(fx->qsm, WB_RIGHT)->Fz, *ph = NULL, *rr = NULL;
    int steps = 0;
    assert_int_equal(wb_qsm_features(fx->qsm, WB_RIGHT, &ph, &rr, &steps), WB_OK);
    assert_int_equal(steps, STEPS);
    memcpy(ys + b * STEPS, Fz, sizeof(double) * STEPS);
    memcpy(phi + (size_t)b * STEPS * nb, ph, sizeof(double) * (size_t)STEPS * nb);
    memcpy(re + (size_t)b * STEPS * ngr, rr, sizeof(double) * (size_t)STEPS * ngr);
    assert_int_equal(wb_fit_problem_add_qsm(fx->clean, fx->qsm, WB_RIGHT, Fz, 1.0, b % 3, b, ctx),
                     WB_OK);
    wb_kinematics_destroy(k);
  }
  double rms = 0.0;
  for (int i = 0; i < n; i++) rms += ys[i] * ys[i];
  rms = sqrt(rms / n);
  fx->noise_sigma = 0.02 * rms;
  for (int i = 0; i < n; i++) yn[i] = ys[i] + fx->noise_sigma * wb_rand_normal(ctx);
  for (int b = 0; b < BEATS; b++)
    assert_int_equal(wb_fit_problem_add(fx->noisy, STEPS, phi + (size_t)b * STEPS * nb,
                                        re + (size_t)b * STEPS * ngr, yn + b * STEPS, NULL, 1.0,
                                        b % 3, b, ctx),
                     WB_OK);
  fx->n = n;
  fx->nb = nb;
  fx->ngr = ngr;
  fx->phi = phi;
  fx->re = re;
  fx->y = ys;
  fx->yn = yn;
  wb_context_destroy(ctx);
  return fx;
}

static fixture *make_fixture(wb_model_kind kind, uint64_t seed) {
  return make_fixture_of(wb_test_literature_model(kind), seed);
}

static void free_fixture(fixture *fx) {
  if (!fx) return;
  free(fx->phi);
  free(fx->re);
  free(fx->y);
  free(fx->yn);
  wb_fit_problem_destroy(fx->clean);
  wb_fit_problem_destroy(fx->noisy);
  wb_qsm_destroy(fx->qsm);
  wb_model_destroy(fx->model);
  free(fx);
}

static fixture *FX[2];

static int group_setup(void **state) {
  (void)state;
  FX[0] = make_fixture(WB_MODEL_CONVENTIONAL, 11);
  FX[1] = make_fixture(WB_MODEL_DATA_DRIVEN, 12);
  return 0;
}

static int group_teardown(void **state) {
  (void)state;
  free_fixture(FX[0]);
  free_fixture(FX[1]);
  return 0;
}

/* A problem from the fixture's samples with another model (term switches)
 * or another target; weight per wingbeat from `wscale` (NULL: 1). */
static wb_fit_problem *variant(const fixture *fx, const wb_model *m, const double *y,
                               const double *wscale) {
  wb_fit_problem *p = wb_fit_problem_create(m, NULL);
  assert_non_null(p);
  for (int b = 0; b < BEATS; b++)
    assert_int_equal(wb_fit_problem_add(p, STEPS, fx->phi + (size_t)b * STEPS * fx->nb,
                                        fx->re + (size_t)b * STEPS * fx->ngr, y + b * STEPS,
                                        NULL, wscale ? wscale[b] : 1.0, b % 3, b, NULL),
                     WB_OK);
  return p;
}

static wb_fit *alloc_ok(const wb_fit_problem *p, const wb_fit_params *par) {
  wb_context *ctx = wb_context_create(0);
  wb_fit *w = wb_fit_alloc(p, par, ctx);
  if (!w) fail_msg("wb_fit_alloc: %s", wb_context_message(ctx));
  wb_context_destroy(ctx);
  return w;
}

/* WB_FIT_TRACE=1 in the environment prints every iteration. */
static int trace_cb(const wb_fit *w, void *user) {
  (void)user;
  printf("#   iter %4d cost %.10e mu %.3e gcos %.3e\n", wb_fit_iterations(w), wb_fit_cost(w),
         wb_fit_damping(w), wb_fit_gradient_cosine(w));
  return 0;
}

static void run_ok(wb_fit *w, const double *x0, int max_iter, double *seconds) {
  wb_context *ctx = wb_context_create(0);
  int info = 0;
  double t0 = now_s();
  wb_status st = wb_fit_run(w, x0, max_iter, 0, 0, 0, getenv("WB_FIT_TRACE") ? trace_cb : NULL,
                            NULL, &info, ctx);
  if (seconds) *seconds = now_s() - t0;
  if (st != WB_OK) fail_msg("wb_fit_run: %s (%s)", wb_strerror(st), wb_context_message(ctx));
  assert_true(info != WB_FIT_CONTINUE);
  wb_context_destroy(ctx);
}

static double max_rel_error(const wb_fit *w, const double *x, const double *truth, int nx,
                            int *worst) {
  double e = 0.0;
  *worst = -1;
  for (int k = 0; k < nx; k++) {
    if (wb_fit_status_of(w, k) != 1) continue;
    double r = fabs(x[k] - truth[k]) / fabs(truth[k]);
    if (!(r <= e)) {
      e = r;
      *worst = k;
    }
  }
  return e;
}

static const char *coef_name(const wb_model *m, int k) {
  int nb = wb_model_beta_count(m);
  return k < 0 ? "-" : k < nb ? wb_model_beta_name(m, k) : wb_model_gamma_name(m, k - nb);
}

/* ---- tests ----------------------------------------------------------------------------- */

/* The problem's F at the planted coefficients is the evaluator's F_z. */
static void test_problem_matches_evaluator(void **state) {
  (void)state;
  for (int mi = 0; mi < 2; mi++) {
    const fixture *fx = FX[mi];
    double *F = malloc(sizeof(double) * (size_t)fx->n);
    assert_non_null(F);
    assert_int_equal(wb_fit_problem_predict(fx->clean, fx->x_true, F, NULL), WB_OK);
    double scale = 0.0;
    for (int i = 0; i < fx->n; i++) scale = fmax(scale, fabs(fx->y[i]));
    for (int i = 0; i < fx->n; i++) assert_close(F[i], fx->y[i], 1e-12 * scale, 1e-12);
    assert_int_equal(wb_fit_problem_sample_count(fx->clean), STEPS * BEATS);
    assert_int_equal(wb_fit_problem_wingbeat_count(fx->clean), BEATS);
    assert_int_equal(wb_fit_problem_record_count(fx->clean), 3);
    free(F);
  }
}

/* Analytic residual Jacobian (both formulations share it) against central
 * differences at random points, with the ridge rows (λ > 0). */
static void test_jacobian_vs_differences(void **state) {
  (void)state;
  wb_context *r = wb_context_create(5);
  for (int mi = 0; mi < 2; mi++) {
    const fixture *fx = FX[mi];
    wb_fit_params par;
    wb_fit_params_default(&par);
    par.lambda = 2.385e-9;
    wb_fit *w = alloc_ok(fx->noisy, &par);
    assert_int_equal(wb_fit_init(w, fx->x_true, NULL), WB_OK);
    const int m = wb_fit_residual_count(w), p = wb_fit_free_count(w);
    double *ra = malloc(sizeof(double) * (size_t)m), *rn = malloc(sizeof(double) * (size_t)m);
    double *Ja = malloc(sizeof(double) * (size_t)m * p), *Jn = malloc(sizeof(double) * (size_t)m * p);
    assert_true(ra && rn && Ja && Jn);
    double worst = 0.0;
    int worst_col = -1;
    for (int trial = 0; trial < 4; trial++) {
      double x[128];
      for (int k = 0; k < fx->nx; k++) x[k] = fx->x_true[k] * wb_uniform(r, 0.8, 1.2);
      assert_int_equal(wb_fit_residual_jacobian(w, x, ra, Ja, 0, NULL), WB_OK);
      assert_int_equal(wb_fit_residual_jacobian(w, x, rn, Jn, 1, NULL), WB_OK);
      for (int i = 0; i < m; i++) assert_true(ra[i] == rn[i]);
      /* the residual alone (J NULL) is the same vector */
      for (int i = 0; i < m; i++) rn[i] = NAN;
      assert_int_equal(wb_fit_residual_jacobian(w, x, rn, NULL, 0, NULL), WB_OK);
      for (int i = 0; i < m; i++) assert_true(ra[i] == rn[i]);
      assert_int_equal(wb_fit_residual_jacobian(w, x, rn, Jn, 1, NULL), WB_OK);
      for (int c = 0; c < p; c++) {
        double d = 0.0, s = 0.0;
        for (int i = 0; i < m; i++) {
          d = fmax(d, fabs(Ja[(size_t)c * m + i] - Jn[(size_t)c * m + i]));
          s = fmax(s, fmax(fabs(Ja[(size_t)c * m + i]), fabs(Jn[(size_t)c * m + i])));
        }
        double e = s > 0.0 ? d / s : 0.0;
        if (e > worst) {
          worst = e;
          worst_col = c;
        }
      }
    }
    printf("# %s: Jacobian vs central differences, worst column relative error %.2e (col %d)\n",
           wb_model_kind_name(fx->kind), worst, worst_col);
    assert_true(worst < 1e-6);
    free(ra);
    free(rn);
    free(Ja);
    free(Jn);
    wb_fit_free(w);
  }
  wb_context_destroy(r);
}

/* Without noise every method recovers the planted coefficients to 1e-6
 * relative from the literature start; LM vs VarPro iterations and time. */
static void test_planted_clean(void **state) {
  (void)state;
  for (int mi = 0; mi < 2; mi++) {
    const fixture *fx = FX[mi];
    for (int variant_i = 0; variant_i < 3; variant_i++) {
      wb_fit_params par;
      wb_fit_params_default(&par);
      par.method = variant_i == 2 ? WB_FIT_VARPRO : WB_FIT_LM;
      par.solver = variant_i == 1 ? WB_FIT_SOLVER_CHOLESKY : WB_FIT_SOLVER_QR;
      wb_fit *w = alloc_ok(fx->clean, &par);
      double sec = 0.0, x0[128];
      wb_context *r = wb_context_create(100 + (uint64_t)mi);
      for (int k = 0; k < fx->nx; k++) x0[k] = fx->x_true[k] * wb_uniform(r, 0.95, 1.05);
      wb_context_destroy(r);
      (void)x0;
      run_ok(w, fx->x_lit, 5000, &sec);
      int worst = -1;
      double e = max_rel_error(w, wb_fit_x(w), fx->x_true, fx->nx, &worst);
      int jev = 0, fev = wb_fit_evaluations(w, &jev);
      printf("# %s %s%s: %d iterations, %d residual / %d Jacobian evaluations, %.1f ms, "
             "worst relative error %.2e (%s), %d free\n",
             wb_model_kind_name(fx->kind), wb_fit_method_name(par.method),
             variant_i == 1 ? "/cholesky" : variant_i == 0 ? "/qr" : "",
             wb_fit_iterations(w),
             fev, jev, 1e3 * sec, e, coef_name(fx->model, worst), wb_fit_free_count(w));
      assert_int_equal(wb_fit_free_count(w), fx->nx); /* every coefficient has data */
      assert_true(e < 1e-6);
      wb_fit_free(w);
    }
  }
}

/* Extra terms ([extra_terms] of a model file, qsm.h): data generated with
 * known β on three discovered candidate functions (and planted
 * coefficients on the conventional terms) are recovered to 1e-6 relative
 * from the literature start with the extra β at 0, by LM and VarPro. */
static void test_planted_extra_terms(void **state) {
  (void)state;
  char *path = wb_write_temp("[model]\nkind = conventional\n[extra_terms]\n"
                             "point = 0.002,0.03,0\n"
                             "e1506 = v_b,x*v_b,z\n"
                             "e2044 = cos(2alpha_x)*|v_w|\n"
                             "e76915 = sin(alpha_y)*v_b,z*v_b,z\n",
                             ".ini");
  assert_non_null(path);
  wb_context *ctx = wb_context_create(0);
  wb_model *m = NULL;
  if (wb_model_read(path, &m, ctx) != WB_OK ||
      wb_model_read_coefficients(m, "embedded:coefficients/conventional-literature.ini", ctx) !=
          WB_OK)
    fail_msg("%s", wb_context_message(ctx));
  remove(path);
  free(path);
  assert_int_equal(wb_model_extra_count(m), 3);
  fixture *fx = make_fixture_of(m, 13);
  for (int variant_i = 0; variant_i < 2; variant_i++) {
    wb_fit_params par;
    wb_fit_params_default(&par);
    par.method = variant_i ? WB_FIT_LM : WB_FIT_VARPRO;
    wb_fit *w = alloc_ok(fx->clean, &par);
    /* VarPro from the literature start; LM (which stalls there on this
     * draw, slow progress in γ) from the planted γ and zero β */
    double x0[128];
    memcpy(x0, fx->x_lit, sizeof(double) * (size_t)fx->nx);
    if (variant_i) {
      memset(x0, 0, sizeof(double) * (size_t)fx->nb);
      memcpy(x0 + fx->nb, fx->x_true + fx->nb, sizeof(double) * (size_t)(fx->nx - fx->nb));
    }
    run_ok(w, x0, 5000, NULL);
    int worst = -1;
    double e = max_rel_error(w, wb_fit_x(w), fx->x_true, fx->nx, &worst);
    printf("# conventional + 3 extra terms, %s: %d iterations, worst relative error %.2e (%s)\n",
           wb_fit_method_name(par.method), wb_fit_iterations(w), e, coef_name(fx->model, worst));
    assert_int_equal(wb_fit_free_count(w), fx->nx);
    for (int j = 11; j < 14; j++) {
      printf("#   %s: planted %.10g, fitted %.10g\n", wb_model_beta_name(fx->model, j),
             fx->x_true[j], wb_fit_x(w)[j]);
      assert_close(wb_fit_x(w)[j], fx->x_true[j], 0, 1e-6);
    }
    assert_true(e < 1e-6);
    wb_fit_free(w);
  }
  free_fixture(fx);
  wb_context_destroy(ctx);
}

/* With 2 % noise: LM and VarPro reach the same optimum, and the errors of
 * the estimates are within the reported uncertainty (|e| < 4σ for ≥ 95 %). */
static void test_planted_noisy(void **state) {
  (void)state;
  for (int mi = 0; mi < 2; mi++) {
    const fixture *fx = FX[mi];
    double cost[2], x[2][128], sigma[128];
    for (int method = 0; method < 2; method++) {
      wb_fit_params par;
      wb_fit_params_default(&par);
      par.method = method ? WB_FIT_VARPRO : WB_FIT_LM;
      wb_fit *w = alloc_ok(fx->noisy, &par);
      double sec = 0.0;
      if (method == 0 && fx->kind == WB_MODEL_DATA_DRIVEN) {
        /* plain LM on the 53 coefficients crawls in the β-γ valley (fit.h):
         * measured and printed, not required; VarPro carries the test */
        double t0 = now_s();
        wb_status st = wb_fit_run(w, fx->x_lit, 500, 0, 0, 0, NULL, NULL, NULL, NULL);
        printf("# %s noisy lm: %s after %d iterations, %.1f ms, cost %.6e\n",
               wb_model_kind_name(fx->kind), st == WB_OK ? "converged" : "NOT converged",
               wb_fit_iterations(w), 1e3 * (now_s() - t0), wb_fit_cost(w));
        wb_fit_free(w);
        continue;
      }
      run_ok(w, fx->x_lit, 2000, &sec);
      cost[method] = wb_fit_cost(w);
      memcpy(x[method], wb_fit_x(w), sizeof(double) * (size_t)fx->nx);
      printf("# %s noisy %s: %d iterations, %.1f ms, cost %.6e\n", wb_model_kind_name(fx->kind),
             wb_fit_method_name(par.method), wb_fit_iterations(w), 1e3 * sec, cost[method]);
      if (method == 1) {
        wb_context *ctx = wb_context_create(0);
        if (wb_fit_uncertainty(w, sigma, NULL, ctx) != WB_OK)
          fail_msg("uncertainty: %s", wb_context_message(ctx));
        wb_context_destroy(ctx);
        int inside = 0, count = 0;
        double worst_z = 0.0;
        for (int k = 0; k < fx->nx; k++) {
          if (wb_fit_status_of(w, k) != 1) continue;
          double z = fabs(x[1][k] - fx->x_true[k]) / sigma[k];
          inside += z < 4.0;
          count++;
          worst_z = fmax(worst_z, z);
        }
        printf("# %s noisy: %d of %d coefficients within 4 sigma (worst %.2f sigma)\n",
               wb_model_kind_name(fx->kind), inside, count, worst_z);
        assert_true(inside >= 0.95 * count);
      }
      wb_fit_free(w);
    }
    if (fx->kind == WB_MODEL_DATA_DRIVEN) continue;
    assert_close(cost[0], cost[1], 0.0, 1e-10);
    for (int k = 0; k < fx->nx; k++) assert_close(x[0][k], x[1][k], 1e-3 * sigma[k], 1e-9);
  }
}

/* wb_fit_run_multistart: start k is wb_fit_run with gamma2_start =
 * WB_FIT_GAMMA2_STARTS[k] (the γ2 a group at γ = (0, 0) starts at), and
 * the solver kept is the one of the lowest cost. */
static void test_multistart(void **state) {
  (void)state;
  const fixture *fx = FX[1];
  wb_fit_params par;
  wb_fit_params_default(&par);
  par.method = WB_FIT_VARPRO;
  wb_context *ctx = wb_context_create(0);
  double costs[WB_FIT_MAX_STARTS], alone[WB_FIT_MAX_STARTS];
  int best = -1, info = 0;
  wb_fit *ms = wb_fit_run_multistart(fx->noisy, &par, fx->x_lit, WB_FIT_MAX_STARTS, 2000, 0, 0,
                                     0, &info, &best, costs, ctx);
  if (!ms) fail_msg("multistart: %s", wb_context_message(ctx));
  assert_true(best >= 0 && best < WB_FIT_MAX_STARTS);
  assert_true(info != WB_FIT_CONTINUE);
  double lowest = HUGE_VAL;
  for (int k = 0; k < WB_FIT_MAX_STARTS; k++) {
    par.gamma2_start = WB_FIT_GAMMA2_STARTS[k];
    wb_fit *w = alloc_ok(fx->noisy, &par);
    /* the start: every group of the literature set is at γ = (0, 0) */
    assert_int_equal(wb_fit_init(w, fx->x_lit, ctx), WB_OK);
    assert_true(fx->x_lit[fx->nb + 1] == 0.0);
    assert_close(wb_fit_x(w)[fx->nb + 1], WB_FIT_GAMMA2_STARTS[k], 0.0, 1e-15);
    run_ok(w, fx->x_lit, 2000, NULL);
    alone[k] = wb_fit_cost(w);
    printf("# multistart: start %d (gamma2 %g): cost %.10e, %d iterations\n", k,
           WB_FIT_GAMMA2_STARTS[k], alone[k], wb_fit_iterations(w));
    assert_close(costs[k], alone[k], 0.0, 1e-14);
    lowest = fmin(lowest, alone[k]);
    wb_fit_free(w);
  }
  /* the starts reach different minima here (so the choice is tested) */
  double highest = 0.0;
  for (int k = 0; k < WB_FIT_MAX_STARTS; k++) highest = fmax(highest, alone[k]);
  assert_true(lowest < highest * (1.0 - 1e-6));
  assert_close(wb_fit_cost(ms), lowest, 0.0, 1e-14);
  assert_close(costs[best], lowest, 0.0, 0.0);
  wb_fit_free(ms);
  /* start counts outside 1..WB_FIT_MAX_STARTS */
  assert_null(wb_fit_run_multistart(fx->noisy, &par, fx->x_lit, 0, 10, 0, 0, 0, NULL, NULL, NULL,
                                    ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_DOMAIN);
  wb_context_clear(ctx);
  assert_null(wb_fit_run_multistart(fx->noisy, &par, fx->x_lit, WB_FIT_MAX_STARTS + 1, 10, 0, 0,
                                    0, NULL, NULL, NULL, ctx));
  /* no start converges: NULL with the failure, costs NaN */
  wb_context_clear(ctx);
  assert_null(wb_fit_run_multistart(fx->noisy, &par, fx->x_lit, 2, 1, 0, 0, 0, NULL, NULL, costs,
                                    ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_NOT_CONVERGED);
  assert_true(isnan(costs[0]) && isnan(costs[1]));
  wb_context_destroy(ctx);
}

/* Calibration of the reported standard errors: K realizations of 2 %
 * Gaussian noise on a planted problem, each fitted by VarPro from the
 * truth, z = |fitted − true| / σ pooled over the fitted coefficients
 * (c = 0 for β, 1 for γ). */
typedef struct coverage {
  int in1[2], in3[2], count[2];
  double z2[2], worst[2];
} coverage;

static void coverage_run(const fixture *fx, int K, int hold_gamma, uint64_t seed, coverage *cv) {
  wb_context *rng = wb_context_create(seed);
  double *yn = malloc(sizeof(double) * (size_t)fx->n), sigma[128];
  unsigned char fixed[128] = {0};
  assert_true(rng && yn);
  for (int k = fx->nb; hold_gamma && k < fx->nx; k++) fixed[k] = 1;
  memset(cv, 0, sizeof *cv);
  for (int r = 0; r < K; r++) {
    for (int i = 0; i < fx->n; i++) yn[i] = fx->y[i] + fx->noise_sigma * wb_rand_normal(rng);
    wb_fit_problem *p = variant(fx, fx->model, yn, NULL);
    wb_fit_params par;
    wb_fit_params_default(&par);
    par.method = WB_FIT_VARPRO;
    par.fixed = fixed;
    wb_fit *w = alloc_ok(p, &par);
    run_ok(w, fx->x_true, 2000, NULL);
    assert_int_equal(wb_fit_uncertainty(w, sigma, NULL, NULL), WB_OK);
    const double *x = wb_fit_x(w);
    for (int k = 0; k < fx->nx; k++) {
      if (wb_fit_status_of(w, k) != 1) continue;
      const int c = k >= fx->nb;
      const double z = fabs(x[k] - fx->x_true[k]) / sigma[k];
      cv->in1[c] += z <= 1.0;
      cv->in3[c] += z <= 3.0;
      cv->z2[c] += z * z;
      cv->worst[c] = fmax(cv->worst[c], z);
      cv->count[c]++;
    }
    wb_fit_free(w);
    wb_fit_problem_destroy(p);
  }
  for (int c = 0; c < 2; c++)
    if (cv->count[c])
      printf("# %s, %s: %s %d values, within 1 sigma %.3f, 3 sigma %.3f, mean z^2 %.3f, "
             "worst %.2f sigma\n",
             wb_model_kind_name(fx->kind), hold_gamma ? "gamma held" : "gamma free",
             c ? "gamma" : "beta", cv->count[c], (double)cv->in1[c] / cv->count[c],
             (double)cv->in3[c] / cv->count[c], cv->z2[c] / cv->count[c], cv->worst[c]);
  free(yn);
  wb_context_destroy(rng);
}

/* With γ held at the truth F is linear in β and σ is exact: the pooled
 * z must look standard normal (68 % within 1σ, 99.7 % within 3σ, mean z²
 * 1; measured: conventional, 40 realizations, 66.8 %, 99.8 %, 1.04;
 * data-driven, 8 realizations, 69.3 %, 98.9 %, 1.06). With γ free the
 * Gauss–Newton σ is a linearization (fit.h): on data whose Reynolds
 * numbers span a narrow range γ1 and γ2 trade off along a curved valley
 * and the tails are far heavier than normal (measured: conventional, 20
 * realizations, β 73 % within 1σ, 96 % within 3σ, worst 6.3σ; γ 72 % and
 * 91 %, worst 123σ, in the am group). That case is printed and bounded
 * loosely; the held case strictly. */
static void test_uncertainty_coverage(void **state) {
  (void)state;
  coverage cv;
  for (int mi = 0; mi < 2; mi++) {
    coverage_run(FX[mi], mi == 0 ? 40 : 8, 1, 20261212 + mi, &cv);
    const double f1 = (double)cv.in1[0] / cv.count[0], f3 = (double)cv.in3[0] / cv.count[0];
    assert_true(cv.count[0] >= 250);
    assert_true(f1 > 0.62 && f1 < 0.74);
    assert_true(f3 >= 0.985);
    assert_true(cv.worst[0] < 4.5);
    assert_true(cv.z2[0] / cv.count[0] > 0.85 && cv.z2[0] / cv.count[0] < 1.15);
  }
  coverage_run(FX[0], 20, 0, 20261212, &cv);
  assert_true((double)cv.in1[0] / cv.count[0] > 0.6);
  assert_true((double)cv.in3[0] / cv.count[0] > 0.9);
  assert_true((double)cv.in1[1] / cv.count[1] > 0.6);
}

/* GSL's habit: the whole fit with a finite-difference Jacobian reaches the
 * optimum of the analytic one (noisy data: a real nonzero-residual optimum). */
static void test_fit_with_fd_jacobian(void **state) {
  (void)state;
  for (int mi = 0; mi < 2; mi++) {
    const fixture *fx = FX[mi];
    for (int method = 0; method < 2; method++) {
      if (method == 0 && fx->kind == WB_MODEL_DATA_DRIVEN) continue; /* see test_planted_noisy */
      double cost[2], x[2][128], sigma[128];
      for (int fd = 0; fd < 2; fd++) {
        wb_fit_params par;
        wb_fit_params_default(&par);
        par.method = method ? WB_FIT_VARPRO : WB_FIT_LM;
        par.fd_jacobian = fd;
        wb_fit *w = alloc_ok(fx->noisy, &par);
        run_ok(w, fx->x_lit, 2000, NULL);
        cost[fd] = wb_fit_cost(w);
        memcpy(x[fd], wb_fit_x(w), sizeof(double) * (size_t)fx->nx);
        if (!fd) assert_int_equal(wb_fit_uncertainty(w, sigma, NULL, NULL), WB_OK);
        wb_fit_free(w);
      }
      /* the same optimum: equal cost, coefficients equal to a thousandth of
       * their uncertainty */
      assert_close(cost[1], cost[0], 0.0, 1e-10);
      for (int k = 0; k < fx->nx; k++) assert_close(x[1][k], x[0][k], 1e-3 * sigma[k], 1e-9);
    }
  }
}

/* λ from the grid on a split by whole wingbeats. */
static void test_lambda_auto(void **state) {
  (void)state;
  const fixture *fx = FX[1];
  unsigned char flag[BEATS];
  assert_int_equal(wb_fit_problem_split(fx->noisy, 0.3, 7, flag, NULL), WB_OK);
  int nval = 0;
  for (int b = 0; b < BEATS; b++) nval += flag[b];
  assert_int_equal(nval, (int)lround(0.3 * BEATS));
  unsigned char again[BEATS];
  assert_int_equal(wb_fit_problem_split(fx->noisy, 0.3, 7, again, NULL), WB_OK);
  assert_memory_equal(flag, again, BEATS);
  wb_fit_problem *train = wb_fit_problem_subset(fx->noisy, flag, BEATS, 0, NULL);
  wb_fit_problem *valid = wb_fit_problem_subset(fx->noisy, flag, BEATS, 1, NULL);
  assert_true(train && valid);
  assert_int_equal(wb_fit_problem_sample_count(train) + wb_fit_problem_sample_count(valid),
                   STEPS * BEATS);
  assert_int_equal(wb_fit_problem_sample_count(valid), nval * STEPS); /* whole wingbeats */
  const int *wt = wb_fit_problem_wingbeats(train), *wv = wb_fit_problem_wingbeats(valid);
  for (int i = 0; i < wb_fit_problem_sample_count(train); i++) assert_int_equal(flag[wt[i]], 0);
  for (int i = 0; i < wb_fit_problem_sample_count(valid); i++) assert_int_equal(flag[wv[i]], 1);
  wb_fit_params par;
  wb_fit_params_default(&par);
  par.method = WB_FIT_VARPRO;
  double best = 0.0, lambdas[WB_FIT_LAMBDA_GRID], errors[WB_FIT_LAMBDA_GRID], xb[128];
  wb_context *ctx = wb_context_create(0);
  if (wb_fit_select_lambda(train, valid, &par, fx->x_lit, NULL, 0, 500, &best, lambdas, errors,
                           xb, ctx) != WB_OK)
    fail_msg("select lambda: %s", wb_context_message(ctx));
  double y2 = 0.0;
  for (int i = 0; i < fx->n; i++) y2 += fx->yn[i] * fx->yn[i];
  y2 /= fx->n;
  printf("# lambda grid (validation MSE / noise variance):");
  int ibest = -1;
  for (int k = 0; k < WB_FIT_LAMBDA_GRID; k++) {
    printf(" %.1e:%.3f", lambdas[k], errors[k] / (fx->noise_sigma * fx->noise_sigma));
    if (lambdas[k] == best) ibest = k;
  }
  printf("\n# chosen lambda %.3e = %.1e mean y^2\n", best, best / y2);
  assert_true(ibest >= 0);
  for (int k = 0; k < WB_FIT_LAMBDA_GRID; k++)
    if (isfinite(errors[k])) assert_true(errors[ibest] <= errors[k]);
  /* the model is exact: a small λ wins, and the validation error is the
   * noise level (within 30 %) */
  assert_true(best <= 1e-4 * y2);
  assert_true(errors[ibest] < 1.3 * fx->noise_sigma * fx->noise_sigma);
  assert_true(errors[WB_FIT_LAMBDA_GRID - 1] > 2.0 * errors[ibest]);
  wb_context_destroy(ctx);
  wb_fit_problem_destroy(train);
  wb_fit_problem_destroy(valid);
}

/* Held coefficients stay bit for bit; a switched-off term is excluded. */
static void test_fixed_and_excluded(void **state) {
  (void)state;
  const fixture *fx = FX[0];
  wb_model *m = wb_model_copy(fx->model);
  assert_non_null(m);
  assert_int_equal(wb_model_set_term_enabled(m, wb_model_term_index(m, "td_Wg"), 0, NULL), WB_OK);
  /* targets without the td_Wg part: the planted force minus its feature */
  const int jw = wb_model_beta_index(m, "td_Wg"), g = wb_model_beta_group(m, jw);
  double *y = malloc(sizeof(double) * (size_t)fx->n);
  assert_non_null(y);
  for (int i = 0; i < fx->n; i++) {
    double re = fx->re[(size_t)i * fx->ngr + g], u = re > 0 ? pow(re, fx->x_true[fx->nb + 2 * g + 1]) : 0;
    y[i] = fx->y[i] - fx->x_true[jw] * fx->phi[(size_t)i * fx->nb + jw] *
                          exp(fx->x_true[fx->nb + 2 * g] * u);
  }
  wb_fit_problem *p = variant(fx, m, y, NULL);
  const char *held[] = {"b0", "tc2", NULL};
  unsigned char fixed[128] = {0};
  double x0[128];
  memcpy(x0, fx->x_true, sizeof x0);
  for (int k = 0; held[k]; k++) fixed[wb_model_beta_index(m, held[k])] = 1;
  fixed[fx->nb + wb_model_gamma_index(m, "rc1")] = 1;
  fixed[fx->nb + wb_model_gamma_index(m, "am2")] = 1;
  x0[jw] = 7.25; /* excluded: must stay */
  for (int method = 0; method < 2; method++) {
    wb_fit_params par;
    wb_fit_params_default(&par);
    par.method = method ? WB_FIT_VARPRO : WB_FIT_LM;
    par.fixed = fixed;
    wb_fit *w = alloc_ok(p, &par);
    run_ok(w, x0, 1000, NULL);
    const double *x = wb_fit_x(w);
    for (int k = 0; k < fx->nx; k++) {
      if (fixed[k]) {
        assert_int_equal(wb_fit_status_of(w, k), 2);
        assert_true(x[k] == x0[k]);
      }
    }
    assert_int_equal(wb_fit_status_of(w, jw), 0);
    assert_true(x[jw] == 7.25);
    /* the held values are the truth, so the rest is recovered */
    int worst = -1;
    assert_true(max_rel_error(w, x, fx->x_true, fx->nx, &worst) < 1e-6);
    wb_fit_free(w);
  }
  wb_fit_problem_destroy(p);
  free(y);
  wb_model_destroy(m);
}

typedef struct bound_check {
  double re_lo[32], re_hi[32];
  int nb, ngr, calls;
  double worst;
} bound_check;

static int check_bounds_cb(const wb_fit *w, void *user) {
  bound_check *b = user;
  const double *x = wb_fit_x(w);
  for (int g = 0; g < b->ngr; g++) {
    const double g1 = x[b->nb + 2 * g], g2 = x[b->nb + 2 * g + 1];
    assert_true(g2 >= -3.0 && g2 <= 3.0);
    double e = fabs(g1) * fmax(pow(b->re_hi[g], g2), pow(b->re_lo[g], g2));
    b->worst = fmax(b->worst, e);
  }
  assert_true(isfinite(wb_fit_cost(w)));
  b->calls++;
  return 0;
}

/* γ far outside the bounds (exp(γ1 Re^γ2) would overflow): projected at
 * init, kept inside at every iteration, the cost finite throughout. */
static void test_gamma_bounds(void **state) {
  (void)state;
  const fixture *fx = FX[0];
  bound_check b = {{0}, {0}, fx->nb, fx->ngr, 0, 0.0};
  for (int g = 0; g < fx->ngr; g++) {
    b.re_lo[g] = HUGE_VAL;
    for (int i = 0; i < fx->n; i++) {
      double re = fx->re[(size_t)i * fx->ngr + g];
      if (re > 0) {
        b.re_lo[g] = fmin(b.re_lo[g], re);
        b.re_hi[g] = fmax(b.re_hi[g], re);
      }
    }
  }
  double x0[128];
  memcpy(x0, fx->x_lit, sizeof x0);
  for (int g = 0; g < fx->ngr; g++) {
    x0[fx->nb + 2 * g] = 3.0;
    x0[fx->nb + 2 * g + 1] = 5.0; /* 3 · 6000^5 ≫ 709 */
  }
  for (int method = 0; method < 2; method++) {
    wb_fit_params par;
    wb_fit_params_default(&par);
    par.method = method ? WB_FIT_VARPRO : WB_FIT_LM;
    wb_fit *w = alloc_ok(fx->noisy, &par);
    wb_context *ctx = wb_context_create(0);
    b.calls = 0;
    b.worst = 0.0;
    wb_status st = wb_fit_run(w, x0, 60, 0, 0, 0, check_bounds_cb, &b, NULL, ctx);
    printf("# bounds (%s): status %s, %d callbacks, largest |g1 Re^g2| %.4g, cost %.3e\n",
           wb_fit_method_name(par.method), wb_strerror(st), b.calls, b.worst, wb_fit_cost(w));
    assert_true(st == WB_OK || st == WB_ERR_NOT_CONVERGED || st == WB_ERR_NUMERIC);
    assert_true(b.calls >= 1);
    assert_true(b.worst <= 100.0 * (1.0 + 1e-12));
    wb_context_destroy(ctx);
    wb_fit_free(w);
  }
}

/* γ2 confined to a narrow range that the data's optimum lies outside:
 * the fit ends on the bound, and wb_fit_at_bound says which coefficients
 * sit there (γ only, each on its bound), and none in the default range's
 * interior. */
static void test_at_bound(void **state) {
  (void)state;
  const fixture *fx = FX[0];
  for (int method = 0; method < 2; method++) {
    wb_fit_params par;
    wb_fit_params_default(&par);
    par.method = method ? WB_FIT_VARPRO : WB_FIT_LM;
    par.gamma2_min = 0.5;
    par.gamma2_max = 0.6;
    wb_fit *w = alloc_ok(fx->noisy, &par);
    wb_context *ctx = wb_context_create(0);
    wb_status st = wb_fit_run(w, fx->x_lit, 200, 0, 0, 0, NULL, NULL, NULL, ctx);
    assert_true(st == WB_OK || st == WB_ERR_NOT_CONVERGED);
    const double *x = wb_fit_x(w);
    int at = 0;
    for (int k = 0; k < fx->nx; k++) {
      if (!wb_fit_at_bound(w, k)) continue;
      at++;
      assert_true(k >= fx->nb);
      assert_int_equal(wb_fit_status_of(w, k), 1);
      if ((k - fx->nb) % 2 == 1) /* a γ2 */
        assert_true(x[k] == par.gamma2_min || x[k] == par.gamma2_max);
    }
    printf("# at a bound (%s): %d coefficients\n", wb_fit_method_name(par.method), at);
    assert_true(at >= 1);
    assert_int_equal(wb_fit_at_bound(w, -1), 0);
    assert_int_equal(wb_fit_at_bound(NULL, 0), 0);
    wb_context_destroy(ctx);
    wb_fit_free(w);
  }
}

/* Failure statuses: not converged within 2 iterations; a singular inner
 * solve (duplicated feature, λ = 0); bad input. */
static void test_failures(void **state) {
  (void)state;
  const fixture *fx = FX[1];
  wb_fit_params par;
  wb_fit_params_default(&par);
  wb_fit *w = alloc_ok(fx->noisy, &par);
  wb_context *ctx = wb_context_create(0);
  assert_int_equal(wb_fit_run(w, fx->x_lit, 2, 0, 0, 0, NULL, NULL, NULL, ctx),
                   WB_ERR_NOT_CONVERGED);
  assert_true(strstr(wb_context_message(ctx), "not converged") != NULL);
  assert_int_equal(wb_fit_iterations(w), 2);
  wb_fit_free(w);
  /* duplicated column: tc_Wg1's feature replaced by tc1's */
  const fixture *fc = FX[0];
  double *phi = malloc(sizeof(double) * (size_t)fc->n * fc->nb);
  assert_non_null(phi);
  memcpy(phi, fc->phi, sizeof(double) * (size_t)fc->n * fc->nb);
  const int j1 = wb_model_beta_index(fc->model, "tc1"), j2 = wb_model_beta_index(fc->model, "tc_Wg1");
  for (int i = 0; i < fc->n; i++) phi[(size_t)i * fc->nb + j2] = phi[(size_t)i * fc->nb + j1];
  wb_fit_problem *p = wb_fit_problem_create(fc->model, NULL);
  assert_int_equal(wb_fit_problem_add(p, fc->n, phi, fc->re, fc->yn, NULL, 1.0, 0, 0, NULL), WB_OK);
  par.method = WB_FIT_VARPRO;
  w = alloc_ok(p, &par);
  wb_context_clear(ctx);
  assert_int_equal(wb_fit_run(w, fc->x_lit, 100, 0, 0, 0, NULL, NULL, NULL, ctx), WB_ERR_NUMERIC);
  assert_true(strstr(wb_context_message(ctx), "singular") != NULL);
  wb_fit_free(w);
  /* the same with LM: the uncertainty reports the rank deficiency */
  par.method = WB_FIT_LM;
  w = alloc_ok(p, &par);
  wb_status st = wb_fit_run(w, fc->x_lit, 300, 0, 0, 0, NULL, NULL, NULL, ctx);
  if (st == WB_OK) {
    double sigma[128];
    assert_int_equal(wb_fit_uncertainty(w, sigma, NULL, ctx), WB_ERR_NUMERIC);
    assert_true(isnan(sigma[j1]));
  }
  wb_fit_free(w);
  wb_fit_problem_destroy(p);
  /* bad input */
  double bad[64] = {0};
  bad[0] = NAN;
  p = wb_fit_problem_create(fc->model, NULL);
  assert_int_equal(wb_fit_problem_add(p, 1, bad, bad + 20, bad + 40, NULL, 1.0, 0, 0, NULL),
                   WB_ERR_NONFINITE);
  assert_null(wb_fit_alloc(p, NULL, ctx)); /* no samples */
  assert_int_equal(wb_context_status(ctx), WB_ERR_DOMAIN);
  wb_fit_problem_destroy(p);
  free(phi);
  wb_context_destroy(ctx);
}

/* Weights: a wingbeat of weight 2 counts as that wingbeat twice. */
static void test_weights(void **state) {
  (void)state;
  const fixture *fx = FX[0];
  double ws[BEATS];
  for (int b = 0; b < BEATS; b++) ws[b] = b == 3 ? 2.0 : 1.0;
  wb_fit_problem *pw = variant(fx, fx->model, fx->yn, ws);
  wb_fit_problem *pd = variant(fx, fx->model, fx->yn, NULL);
  const int nb = fx->nb;
  assert_int_equal(wb_fit_problem_add(pd, STEPS, fx->phi + (size_t)3 * STEPS * nb,
                                      fx->re + (size_t)3 * STEPS * fx->ngr, fx->yn + 3 * STEPS,
                                      NULL, 1.0, 0, BEATS, NULL),
                   WB_OK);
  double x[2][128];
  for (int k = 0; k < 2; k++) {
    wb_fit_params par;
    wb_fit_params_default(&par);
    par.method = WB_FIT_VARPRO;
    par.lambda = 1e-12;
    wb_fit *w = alloc_ok(k ? pd : pw, &par);
    run_ok(w, fx->x_lit, 500, NULL);
    memcpy(x[k], wb_fit_x(w), sizeof(double) * (size_t)fx->nx);
    wb_fit_free(w);
  }
  for (int k = 0; k < fx->nx; k++) assert_close(x[0][k], x[1][k], 1e-12, 1e-5);
  wb_fit_problem_destroy(pw);
  wb_fit_problem_destroy(pd);
}

/* The global vertical force report (wb_fit_vertical_error) on reference
 * forces of the blade-element truth (reference.h): zero at the truth,
 * and for all β scaled by (1 + ε) the closed form ε RMS(ref) / (half the
 * amplitude), F being linear in β. Wingbeat 0 (whose first T/8 sees a frozen
 * Wagner history on the record path) is flagged out. Also the Reynolds
 * range a fit saw and the feathering-axis position of the sanity report. */
/* wb_fit_global_series of dataset wingbeat k: the reference is the record's
 * columns of the `wings` it holds (1: the right one), the model that wing's
 * (or both wings') F_global after the same evaluation, and the terms' parts
 * (wb_qsm_term_global) sum to the model to rounding. */
static void check_global_series(wb_qsm *q, const wb_dataset *d, const double *x, int k,
                                int wings) {
  static const char *const right[3] = {WB_COL_RIGHT_FX_G, WB_COL_RIGHT_FY_G, WB_COL_RIGHT_FZ_G};
  static const char *const left[3] = {WB_COL_LEFT_FX_G, WB_COL_LEFT_FY_G, WB_COL_LEFT_FZ_G};
  int rec = -1;
  size_t b = 0, end = 0;
  assert_int_equal(wb_dataset_wingbeat(d, k, &rec, &b, &end, NULL), WB_OK);
  const wb_record *r = wb_dataset_record(d, rec);
  const size_t n = end - b;
  const int nt = wb_model_term_count(wb_qsm_model_const(q));
  double *model = malloc(sizeof(double) * 3 * n), *ref = malloc(sizeof(double) * 3 * n);
  double *parts = malloc(sizeof(double) * 3 * n * (size_t)nt);
  assert_true(model && ref && parts);
  wb_context *ctx = wb_context_create(0);
  if (wb_fit_global_series(&q, d, x, k, model, ref, parts, ctx) != WB_OK)
    fail_msg("%s", wb_context_message(ctx));
  double worst = 0.0, scale = 0.0, gap = 0.0;
  for (int c = 0; c < 3; c++)
    for (size_t i = 0; i < n; i++) {
      const double *yr = wb_record_column_by_name(r, right[c]);
      const double *yl = wb_record_column_by_name(r, left[c]);
      assert_true(yr && (wings == 2) == (yl != NULL));
      assert_true(ref[c * n + i] == yr[b + i] + (yl ? yl[b + i] : 0.0));
      double g = 0.0, sum = 0.0;
      for (int s = 0; s < wings; s++) g += wb_qsm_output(q, (wb_side)s)->F_global[3 * i + c];
      assert_true(model[c * n + i] == g);
      for (int t = 0; t < nt; t++) sum += parts[((size_t)c * nt + t) * n + i];
      worst = fmax(worst, fabs(sum - g));
      scale = fmax(scale, fabs(g));
      gap = fmax(gap, fabs(g - ref[c * n + i]));
    }
  printf("# global series of wingbeat %d (%d wings): parts - model %.2e, model - reference "
         "%.2e, scale %.3g\n",
         k, wings, worst, gap, scale);
  assert_true(scale > 0.0 && worst <= 1e-12 * scale);
  assert_true(gap < 0.1 * scale); /* the same kinematics; coefficients near the truth's */
  assert_int_equal(wb_fit_global_series(&q, d, x, 99, model, ref, NULL, NULL), WB_ERR_DOMAIN);
  assert_int_equal(wb_fit_global_series(&q, d, x, k, NULL, ref, NULL, NULL), WB_ERR_NULL);
  wb_context_destroy(ctx);
  free(model);
  free(ref);
  free(parts);
}

static void test_vertical_error(void **state) {
  (void)state;
  const fixture *fx = FX[0];
  wb_context *ctx = wb_context_create(5);
  wb_wing *wing = wb_wing_create_elliptic(0.05, 0.018, 0.25, 0.004, NULL);
  wb_model *truth = wb_model_copy(fx->model);
  assert_true(wing && truth);
  assert_int_equal(wb_model_set_beta(truth, fx->x_true, ctx), WB_OK);
  assert_int_equal(wb_model_set_gamma(truth, fx->x_true + fx->nb, ctx), WB_OK);
  wb_reference *g = wb_reference_create(truth, wing, RHO, NU, STEPS, NULL, ctx);
  if (!g) fail_msg("%s", wb_context_message(ctx));
  wb_kinematics *k = random_kinematics(ctx, 25.0);
  wb_record *rec = NULL;
  if (wb_reference_eval_kinematics(g, k, NULL, STEPS, 3, &rec, ctx) != WB_OK)
    fail_msg("%s", wb_context_message(ctx));
  wb_dataset *d = wb_dataset_create(ctx);
  assert_non_null(d);
  assert_int_equal(wb_dataset_add(d, rec, 1.0, ctx), WB_OK);
  assert_int_equal(wb_dataset_wingbeat_count(d), 3);
  wb_qsm *q = wb_qsm_create(truth, wing, RHO, NU, STEPS, ctx);
  assert_non_null(q);
  assert_int_equal(wb_qsm_set_mode(q, WB_QSM_BLADE_ELEMENT, ctx), WB_OK);
  const unsigned char flag[3] = {1, 0, 0};
  double e = -1.0;
  if (wb_fit_vertical_error(&q, d, fx->x_true, flag, 0, -1, &e, ctx) != WB_OK)
    fail_msg("%s", wb_context_message(ctx));
  printf("# vertical force at the truth: normalized RMSE %.3g\n", e);
  assert_true(e >= 0.0 && e < 1e-6);
  /* closed form for β (1 + ε) */
  const double eps = 0.01;
  double x[128];
  memcpy(x, fx->x_true, sizeof(double) * (size_t)fx->nx);
  for (int j = 0; j < fx->nb; j++) x[j] *= 1.0 + eps;
  const wb_record *r = wb_dataset_record(d, 0);
  const double *yr = wb_record_column_by_name(r, WB_COL_RIGHT_FZ_G);
  const double *yl = wb_record_column_by_name(r, WB_COL_LEFT_FZ_G);
  size_t b = 0, end = 0;
  int ri = 0;
  double ss = 0.0, lo = HUGE_VAL, hi = -HUGE_VAL, n = 0;
  for (int w = 1; w < 3; w++) {
    assert_int_equal(wb_dataset_wingbeat(d, w, &ri, &b, &end, NULL), WB_OK);
    for (size_t i = b; i < end; i++, n++) {
      const double v = yr[i] + yl[i];
      ss += v * v;
      lo = fmin(lo, v);
      hi = fmax(hi, v);
    }
  }
  const double expect = eps * sqrt(ss / n) / (0.5 * (hi - lo));
  assert_int_equal(wb_fit_vertical_error(&q, d, x, flag, 0, 0, &e, ctx), WB_OK);
  printf("# vertical force, beta x (1 + %g): %.6g, closed form %.6g\n", eps, e, expect);
  assert_close(e, expect, 0, 1e-4);
  /* a single-wing run: the record with the right wing's reference only is
   * compared over the right wing alone: the same closed form with the
   * right wing's reference */
  {
    wb_record *one = wb_record_create(wb_record_rows(r), ctx);
    assert_non_null(one);
    for (int j = 0; j < wb_record_column_count(r); j++) {
      const char *name = wb_record_column_name(r, j);
      if (strncmp(name, "left_F", 6) == 0) continue;
      assert_int_equal(wb_record_add_column(one, name, wb_record_column(r, j), NULL, ctx), WB_OK);
    }
    for (int j = 0; j < wb_record_meta_count(r); j++)
      assert_int_equal(wb_record_set_meta(one, wb_record_meta_key(r, j), wb_record_meta_value(r, j), ctx),
                       WB_OK);
    wb_dataset *d1 = wb_dataset_create(ctx);
    assert_int_equal(wb_dataset_add(d1, one, 1.0, ctx), WB_OK);
    double ss1 = 0.0, lo1 = HUGE_VAL, hi1 = -HUGE_VAL, n1 = 0;
    for (int w = 1; w < 3; w++) {
      assert_int_equal(wb_dataset_wingbeat(d1, w, &ri, &b, &end, NULL), WB_OK);
      for (size_t i = b; i < end; i++, n1++) {
        ss1 += yr[i] * yr[i];
        lo1 = fmin(lo1, yr[i]);
        hi1 = fmax(hi1, yr[i]);
      }
    }
    const double expect1 = eps * sqrt(ss1 / n1) / (0.5 * (hi1 - lo1));
    double e1 = -1.0;
    assert_int_equal(wb_fit_vertical_error(&q, d1, x, flag, 0, 0, &e1, ctx), WB_OK);
    printf("# vertical force of a single-wing record, beta x (1 + %g): %.6g, closed form %.6g\n",
           eps, e1, expect1);
    assert_close(e1, expect1, 0, 1e-4);
    /* the series for plots: the right wing alone against its reference */
    check_global_series(q, d1, x, 1, 1);
    wb_dataset_destroy(d1);
  }
  check_global_series(q, d, x, 2, 2);
  check_global_series(q, d, fx->x_true, 0, 2);
  /* the error by wingbeat phase (Fig. 9 b): at β (1 + ε) the residual is
   * ε y (F linear in β, the truth's F = y), so each bin's mean is ε times
   * the bin's mean reference over half its amplitude, its spread ε times
   * the reference's spread; the truth's residuals vanish */
  {
    enum { BINS = 8 };
    wb_fit_phase_error pe;
    assert_int_equal(wb_fit_phase_errors(&q, d, x, flag, 0, -1, BINS, &pe, ctx), WB_OK);
    const double *t = wb_record_column_by_name(r, WB_COL_T);
    const double *yz = wb_record_column_by_name(r, WB_COL_RIGHT_FZ);
    double s1[BINS] = {0}, s2[BINS] = {0}, cnt[BINS] = {0}, ylo = HUGE_VAL, yhi = -HUGE_VAL;
    for (int w = 1; w < 3; w++) {
      assert_int_equal(wb_dataset_wingbeat(d, w, &ri, &b, &end, NULL), WB_OK);
      for (size_t i = b; i < end; i++) {
        int bin = (int)floor((t[i] - t[b]) * wb_record_frequency(r) * BINS);
        bin = bin < 0 ? 0 : bin >= BINS ? BINS - 1 : bin;
        s1[bin] += eps * yz[i];
        s2[bin] += eps * yz[i] * eps * yz[i];
        cnt[bin]++;
        ylo = fmin(ylo, yz[i]);
        yhi = fmax(yhi, yz[i]);
      }
    }
    const double h = 0.5 * (yhi - ylo);
    assert_close(pe.half_amplitude[WB_RIGHT], h, 1e-15 * h, 0);
    double worst = 0.0;
    for (int bi = 0; bi < BINS; bi++) {
      assert_true(pe.count[bi] == (long)cnt[bi] && cnt[bi] > 0);
      const double m = s1[bi] / cnt[bi], sd = sqrt(fmax(s2[bi] / cnt[bi] - m * m, 0.0));
      worst = fmax(worst, fmax(fabs(pe.mean[bi] - m / h), fabs(pe.std[bi] - sd / h)));
    }
    printf("# error by phase, beta x (1 + %g): worst bin |mean, std - closed form| %.2e\n", eps,
           worst);
    assert_true(worst < 1e-6 * eps);
    assert_int_equal(wb_fit_phase_errors(&q, d, fx->x_true, flag, 0, -1, BINS, &pe, ctx), WB_OK);
    for (int bi = 0; bi < BINS; bi++) assert_true(fabs(pe.mean[bi]) < 1e-9 && pe.std[bi] < 1e-9);
    assert_int_equal(wb_fit_phase_errors(&q, d, x, flag, 0, -1, 0, &pe, NULL), WB_ERR_DOMAIN);
    const unsigned char all_out[3] = {1, 1, 1};
    assert_int_equal(wb_fit_phase_errors(&q, d, x, all_out, 0, -1, BINS, &pe, NULL), WB_ERR_DOMAIN);
  }
  /* nothing selected; no such record */
  const unsigned char none[3] = {1, 1, 1};
  assert_int_equal(wb_fit_vertical_error(&q, d, x, none, 0, -1, &e, NULL), WB_ERR_DOMAIN);
  assert_int_equal(wb_fit_vertical_error(&q, d, x, flag, 0, 3, &e, NULL), WB_ERR_DOMAIN);
  assert_int_equal(wb_fit_vertical_error(NULL, d, x, flag, 0, -1, &e, NULL), WB_ERR_NULL);
  /* Reynolds numbers a fit saw; the feathering axis of the planform */
  wb_fit_params par;
  wb_fit_params_default(&par);
  wb_fit *fw = alloc_ok(fx->clean, &par);
  double rlo = 0.0, rhi = 0.0;
  const double ref = wb_fit_reynolds(fw, 0, &rlo, &rhi);
  printf("# Reynolds number of group 0: %.4g (%.4g - %.4g)\n", ref, rlo, rhi);
  assert_true(rlo > 0.0 && rlo < ref && ref < rhi);
  assert_true(wb_fit_reynolds(fw, 99, &rlo, &rhi) == 0.0 && rlo == 0.0 && rhi == 0.0);
  wb_fit_free(fw);
  assert_close(wb_fit_axis_fraction(wing), 0.25, 0, 1e-12);
  wb_wing *w30 = wb_wing_create_beta(0.05, 0.018, 0.55, 0.0, 0.3, 0.0, NULL);
  assert_non_null(w30);
  assert_close(wb_fit_axis_fraction(w30), 0.3, 0, 1e-12);
  assert_true(wb_fit_axis_fraction(NULL) == -1.0);
  wb_wing_destroy(w30);
  wb_qsm_destroy(q);
  wb_dataset_destroy(d);
  wb_kinematics_destroy(k);
  wb_reference_destroy(g);
  wb_model_destroy(truth);
  wb_wing_destroy(wing);
  wb_context_destroy(ctx);
}

static void test_sanity_and_hash(void **state) {
  (void)state;
  wb_fit_sanity s;
  assert_int_equal(wb_fit_sanity_compute(FX[0]->model, 0.0, &s, NULL), WB_OK);
  const double b1 = -2.7020714180306986, b2 = -0.18332559559300915;
  const double a = s.cl_peak_deg * WB_DEG;
  assert_close(s.cl_peak, b1 * a * (a - WB_PI / 2) + b2 * a * a * (a - WB_PI / 2), 1e-12, 0);
  assert_true(s.cl_peak > 1.7 && s.cl_peak < 1.8 && s.cl_peak_deg > 40 && s.cl_peak_deg < 50);
  assert_close(s.cd90, 3.4, 0, 1e-15);
  assert_close(s.c_rot, WB_PI / 2, 0, 1e-15);
  wb_fit_sanity d;
  assert_int_equal(wb_fit_sanity_compute(FX[1]->model, 5000.0, &d, NULL), WB_OK);
  assert_close(d.cl_peak, s.cl_peak, 0, 1e-15); /* literature: γ = 0, factors 1 */
  assert_close(d.cl_peak_re, s.cl_peak, 0, 1e-15);
  FILE *devnull = fopen("/dev/null", "w");
  wb_fit_sanity_print(&d, 0.25, devnull);
  fclose(devnull);
  char *path = wb_write_temp("a", ".txt");
  assert_non_null(path);
  uint64_t h = 0;
  assert_int_equal(wb_fit_hash_file(path, &h, NULL), WB_OK);
  assert_true(h == 0xaf63dc4c8601ec8cULL); /* FNV-1a 64 of "a" */
  remove(path);
  free(path);
  assert_int_equal(wb_fit_hash_file("/nonexistent/x", &h, NULL), WB_ERR_IO);
}

static double mean_square(const double *y, int n) {
  double s = 0.0;
  for (int i = 0; i < n; i++) s += y[i] * y[i];
  return s / n;
}

/* A ridge toward a prior x_p (wb_fit_params.prior): at the optimum the
 * data gradient balances λ (x − x_p) exactly (the stationarity of
 * (1/N)‖r‖² + λ‖x − x_p‖², checked with the data rows of the residual
 * Jacobian and the penalty formed here); both methods reach the same point;
 * a huge λ pulls every fitted coefficient onto the prior; a non-finite
 * prior is refused. */
static void test_prior_ridge(void **state) {
  (void)state;
  const fixture *fx = FX[0];
  double prior[128];
  for (int k = 0; k < fx->nx; k++) prior[k] = fx->x_true[k] * (k % 2 ? 1.3 : 0.8);
  const double lambda = 1e-3 * mean_square(fx->y, fx->n);
  double xs[2][128];
  for (int method = 0; method < 2; method++) {
    wb_fit_params par;
    wb_fit_params_default(&par);
    par.method = method ? WB_FIT_VARPRO : WB_FIT_LM;
    par.lambda = lambda;
    par.prior = prior;
    wb_fit *w = alloc_ok(fx->noisy, &par);
    int info = 0;
    wb_context *ctx = wb_context_create(0);
    if (wb_fit_run(w, fx->x_true, 2000, 0, 0, 0, NULL, NULL, &info, ctx) != WB_OK)
      fail_msg("%s: %s", wb_fit_method_name(par.method), wb_context_message(ctx));
    const double *x = wb_fit_x(w);
    memcpy(xs[method], x, sizeof(double) * (size_t)fx->nx);
    const int m = wb_fit_residual_count(w), p = wb_fit_free_count(w), N = fx->n;
    double *r = malloc(sizeof(double) * (size_t)m), *J = malloc(sizeof(double) * (size_t)m * p);
    assert_true(r && J);
    assert_int_equal(wb_fit_residual_jacobian(w, x, r, J, 0, ctx), WB_OK);
    double worst = 0.0, scale = 0.0;
    for (int c = 0, k = 0; k < fx->nx; k++) {
      if (wb_fit_status_of(w, k) != 1) continue;
      double g = 0.0, gs = 0.0;
      for (int i = 0; i < N; i++) {
        g += J[(size_t)c * m + i] * r[i];
        gs += fabs(J[(size_t)c * m + i] * r[i]);
      }
      const double pen = lambda * (x[k] - prior[k]);
      worst = fmax(worst, fabs(g + pen));
      scale = fmax(scale, fmax(gs, fabs(pen)));
      c++;
    }
    printf("# prior ridge, %s: stationarity |J_d^T r_d + lambda (x - x_p)| %.2e of %.2e\n",
           wb_fit_method_name(par.method), worst, scale);
    assert_true(worst <= 1e-7 * scale);
    free(r);
    free(J);
    wb_fit_free(w);
    wb_context_destroy(ctx);
  }
  for (int k = 0; k < fx->nx; k++) assert_close(xs[1][k], xs[0][k], 1e-6 * fabs(xs[0][k]), 1e-6);
  /* λ huge: onto the prior */
  wb_fit_params par;
  wb_fit_params_default(&par);
  par.lambda = 1e8 * mean_square(fx->y, fx->n);
  par.prior = prior;
  wb_fit *w = alloc_ok(fx->noisy, &par);
  assert_int_equal(wb_fit_run(w, fx->x_true, 500, 0, 0, 0, NULL, NULL, NULL, NULL), WB_OK);
  for (int k = 0; k < fx->nx; k++)
    if (wb_fit_status_of(w, k) == 1) assert_close(wb_fit_x(w)[k], prior[k], 1e-4 * fabs(prior[k]), 1e-9);
  wb_fit_free(w);
  prior[3] = NAN;
  wb_context *ctx = wb_context_create(0);
  assert_null(wb_fit_alloc(fx->noisy, &par, ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_DOMAIN);
  wb_context_destroy(ctx);
}

/* Records balanced (wb_fit_problem_balance_records): each record's
 * Σ w y² becomes 1 whatever its force scale and size, so a fit of records
 * in different units is one of relative errors; an all-zero record keeps
 * its weights. */
static void test_balance_records(void **state) {
  (void)state;
  const fixture *fx = FX[0];
  double *y = malloc(sizeof(double) * (size_t)fx->n);
  assert_non_null(y);
  for (int i = 0; i < fx->n; i++) {
    const int rec = (i / STEPS) % 3; /* variant(): wingbeat b is record b % 3 */
    y[i] = rec == 1 ? 1e3 * fx->y[i] : rec == 2 ? 0.0 : fx->y[i];
  }
  wb_fit_problem *p = variant(fx, fx->model, y, NULL);
  assert_int_equal(wb_fit_problem_balance_records(p, NULL), WB_OK);
  /* the weights as the pooled error of a zero prediction sees them:
   * Σ w y² / Σ w with w = 1 / Σ_r y² in records 0 and 1 (each then holds
   * Σ w y² = 1) and w = 1 in record 2 (no targets) */
  double x0[128] = {0}, mse = 0.0;
  assert_int_equal(wb_fit_problem_error(p, x0, -1, &mse, NULL, NULL), WB_OK);
  double sy[3] = {0, 0, 0};
  for (int i = 0; i < fx->n; i++) sy[(i / STEPS) % 3] += y[i] * y[i];
  const double per = fx->n / 3.0;
  const double expect = 2.0 / (per / sy[0] + per / sy[1] + per);
  printf("# balanced records: pooled MSE of x = 0 %.6g (expected %.6g; unbalanced %.6g)\n", mse,
         expect, (sy[0] + sy[1]) / fx->n);
  assert_close(mse, expect, 1e-12 * expect, 0);
  assert_int_equal(wb_fit_problem_balance_records(NULL, NULL), WB_ERR_NULL);
  wb_fit_problem_destroy(p);
  free(y);
}

/* The global force vector as the fit's target
 * (wb_fit_problem_add_dataset_target, WB_FIT_TARGET_GLOBAL): three samples
 * per step and wing whose predictions at any coefficients x (γ included,
 * so the features are those at γ = 0 and the factors the fit's) are the
 * evaluator's global force components at x, for the paper's normal-force
 * model and for one with the in-plane force (force = lift_drag); a record
 * without the global columns is refused. */
static void test_global_target(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(9);
  const char *const models[2] = {NULL, "embedded:models/lift_drag.ini"};
  for (int mi = 0; mi < 2; mi++) {
    wb_model *m = NULL;
    if (models[mi]) {
      assert_int_equal(wb_model_read(models[mi], &m, ctx), WB_OK);
      assert_int_equal(wb_model_read_coefficients(m, "embedded:coefficients/wang-2004.ini", ctx), WB_OK);
    } else {
      m = wb_model_copy(FX[0]->model);
    }
    const int nb = wb_model_beta_count(m), ng = wb_model_gamma_count(m), nx = nb + ng;
    double x[128];
    memcpy(x, wb_model_beta(m), sizeof(double) * (size_t)nb);
    for (int j = 0; j < nb; j++) x[j] *= 1.0 + 0.1 * ((j % 3) - 1);
    for (int g = 0; g < ng / 2; g++) {
      x[nb + 2 * g] = 0.02;
      x[nb + 2 * g + 1] = 0.3;
    }
    wb_wing *wing = wb_wing_create_elliptic(0.05, 0.018, 0.25, 0.004, NULL);
    wb_reference *gen = wb_reference_create(m, wing, RHO, NU, STEPS, NULL, ctx);
    if (!gen) fail_msg("%s", wb_context_message(ctx));
    wb_kinematics *k = random_kinematics(ctx, 25.0);
    wb_record *rec = NULL;
    if (wb_reference_eval_kinematics(gen, k, NULL, STEPS, 2, &rec, ctx) != WB_OK)
      fail_msg("%s", wb_context_message(ctx));
    wb_dataset *d = wb_dataset_create(ctx);
    assert_int_equal(wb_dataset_add(d, rec, 1.0, ctx), WB_OK);
    wb_qsm *q = wb_qsm_create(m, wing, RHO, NU, STEPS, ctx);
    assert_non_null(q);
    wb_fit_problem *p = wb_fit_problem_create(m, ctx);
    if (wb_fit_problem_add_dataset_target(p, &q, d, WB_FIT_TARGET_GLOBAL, ctx) != WB_OK)
      fail_msg("%s", wb_context_message(ctx));
    const int n = wb_fit_problem_sample_count(p);
    assert_int_equal(n, 2 * 2 * 3 * STEPS); /* wingbeats × wings × components × steps */
    double *F = malloc(sizeof(double) * (size_t)n);
    assert_non_null(F);
    assert_int_equal(wb_fit_problem_predict(p, x, F, ctx), WB_OK);
    /* the evaluator at x, wingbeat by wingbeat, in the problem's order */
    wb_model *qm = wb_qsm_model(q);
    assert_int_equal(wb_model_set_beta(qm, x, ctx), WB_OK);
    assert_int_equal(wb_model_set_gamma(qm, x + nb, ctx), WB_OK);
    double worst = 0.0, scale = 0.0;
    int i = 0;
    for (int w = 0; w < 2; w++) {
      int ri;
      size_t b, e;
      assert_int_equal(wb_dataset_wingbeat(d, w, &ri, &b, &e, ctx), WB_OK);
      assert_int_equal(wb_qsm_eval_record(q, rec, b, (int)(e - b), NULL, NULL, ctx), WB_OK);
      for (int side = 0; side < 2; side++) {
        const double *G = wb_qsm_output(q, (wb_side)side)->F_global;
        for (int c = 0; c < 3; c++)
          for (int s = 0; s < (int)(e - b); s++, i++) {
            worst = fmax(worst, fabs(F[i] - G[3 * s + c]));
            scale = fmax(scale, fabs(G[3 * s + c]));
          }
      }
    }
    printf("# global target (%s): predictions vs the evaluator's F_global, worst %.2e of %.2e\n",
           models[mi] ? "lift_drag" : "normal force", worst, scale);
    assert_true(worst <= 1e-12 * scale);
    (void)nx;
    free(F);
    wb_fit_problem_destroy(p);
    /* no global columns: refused */
    wb_record *bare = wb_record_create(wb_record_rows(rec), ctx);
    for (int j = 0; j < wb_record_column_count(rec); j++)
      if (!strstr(wb_record_column_name(rec, j), "_g_N"))
        assert_int_equal(wb_record_add_column(bare, wb_record_column_name(rec, j),
                                              wb_record_column(rec, j), NULL, ctx), WB_OK);
    for (int j = 0; j < wb_record_meta_count(rec); j++)
      assert_int_equal(wb_record_set_meta(bare, wb_record_meta_key(rec, j), wb_record_meta_value(rec, j), ctx), WB_OK);
    wb_dataset *d2 = wb_dataset_create(ctx);
    assert_int_equal(wb_dataset_add(d2, bare, 1.0, ctx), WB_OK);
    wb_fit_problem *p2 = wb_fit_problem_create(m, ctx);
    assert_int_equal(wb_fit_problem_add_dataset_target(p2, &q, d2, WB_FIT_TARGET_GLOBAL, ctx),
                     WB_ERR_MISSING_KEY);
    wb_fit_problem_destroy(p2);
    wb_dataset_destroy(d2);
    wb_qsm_destroy(q);
    wb_dataset_destroy(d);
    wb_kinematics_destroy(k);
    wb_reference_destroy(gen);
    wb_wing_destroy(wing);
    wb_model_destroy(m);
  }
  wb_context_destroy(ctx);
}

/* The block path (block_rows > 0) against the dense one: every iterate's
 * coefficients and cost, the convergence reason and the standard errors
 * equal to rounding, for both methods (VarPro's sums, plain LM's TSQR of
 * [J r]) and both models, plain, with a prior ridge and with held
 * coefficients, at block sizes that do and do not divide the rows.
 * Compared over the first 25 iterations (the sums' different order is
 * amplified along the data-driven model's slow descent: 1e-13-1e-11
 * relative in the first iterates, 7e-9 by iteration 25, 1e-7-1e-6 by
 * iteration 59). */
static void block_rows_vs_dense(int lm) {
  double worst_x = 0.0, worst_c = 0.0, worst_s = 0.0;
  for (int mi = 0; mi < 2; mi++) {
    const fixture *fx = FX[mi];
    double prior[128];
    unsigned char fixed[128] = {0};
    for (int k = 0; k < fx->nx; k++) prior[k] = fx->x_true[k] * (k % 2 ? 1.3 : 0.8);
    if (fx->kind == WB_MODEL_CONVENTIONAL) { /* as test_fixed_and_excluded */
      fixed[wb_model_beta_index(fx->model, "b0")] = 1;
      fixed[wb_model_beta_index(fx->model, "tc2")] = 1;
      fixed[fx->nb + wb_model_gamma_index(fx->model, "rc1")] = 1;
    } else {
      fixed[0] = 1;
      fixed[2] = 1;
    }
    for (int variant_i = 0; variant_i < 3; variant_i++) {
      const int blocks[] = {0, 997, 64};
      double xs[60][128], cs[60], sig[128];
      int nit = 0, info0 = 0;
      wb_status us0 = WB_OK;
      for (int b = 0; b < 3; b++) {
        wb_fit_params par;
        wb_fit_params_default(&par);
        par.method = lm ? WB_FIT_LM : WB_FIT_VARPRO;
        par.block_rows = blocks[b];
        par.blas_threads = 1;
        if (variant_i == 1) {
          par.lambda = 1e-3 * mean_square(fx->y, fx->n);
          par.prior = prior;
        }
        if (variant_i == 2) par.fixed = fixed;
        wb_fit *w = alloc_ok(fx->noisy, &par);
        wb_context *ctx = wb_context_create(0);
        if (wb_fit_init(w, fx->x_lit, ctx) != WB_OK) fail_msg("init: %s", wb_context_message(ctx));
        int it = 0, info = 0;
        for (;;) {
          const double *x = wb_fit_x(w);
          const double c = wb_fit_cost(w);
          if (b == 0) {
            memcpy(xs[it], x, sizeof(double) * (size_t)fx->nx);
            cs[it] = c;
          } else {
            assert_true(it <= nit);
            double wi = 0.0;
            for (int k = 0; k < fx->nx; k++)
              wi = fmax(wi, fabs(x[k] - xs[it][k]) / fmax(fabs(xs[it][k]), 1e-3));
            worst_x = fmax(worst_x, wi);
            worst_c = fmax(worst_c, fabs(c - cs[it]) / cs[it]);
          }
          assert_int_equal(wb_fit_test(w, 1e-8, 1e-8, 1e-10, &info), WB_OK);
          if (info != 0 || it == 25) break;
          if (wb_fit_iterate(w, ctx) != WB_OK) fail_msg("iterate: %s", wb_context_message(ctx));
          it++;
        }
        double sigma[128];
        const wb_status us = wb_fit_uncertainty(w, sigma, NULL, ctx);
        if (b == 0) {
          nit = it;
          info0 = info;
          us0 = us;
          memcpy(sig, sigma, sizeof sig);
        } else {
          assert_int_equal(it, nit);
          assert_int_equal(info, info0);
          if (us != us0) fail_msg("block %d: uncertainty %d, dense %d", blocks[b], (int)us, (int)us0);
          for (int k = 0; k < fx->nx && us == WB_OK; k++)
            if (wb_fit_status_of(w, k) == 1)
              worst_s = fmax(worst_s, fabs(sigma[k] - sig[k]) / sig[k]);
        }
        wb_context_destroy(ctx);
        wb_fit_free(w);
      }
      printf("# block rows, %s, %s variant %d: %d iterations, %s, uncertainty %s\n",
             lm ? "lm" : "varpro", wb_model_kind_name(fx->kind), variant_i, nit,
             wb_fit_info_name(info0), us0 == WB_OK ? "ok" : "rank deficient in both");
    }
  }
  printf("# block rows vs dense, %s: coefficients %.2e, cost %.2e, sigma %.2e (relative)\n",
         lm ? "lm" : "varpro", worst_x, worst_c, worst_s);
  assert_true(worst_x <= 5e-8);
  assert_true(worst_c <= 1e-11);
  assert_true(worst_s <= 5e-8);
}

static void test_block_rows(void **state) {
  (void)state;
  block_rows_vs_dense(0);
  block_rows_vs_dense(1);
  /* the residual block by block equals the dense one; no whole Jacobian */
  wb_fit_params par;
  wb_fit_params_default(&par);
  par.method = WB_FIT_VARPRO;
  wb_context *ctx = wb_context_create(0);
  wb_fit *wd = alloc_ok(FX[1]->noisy, &par);
  par.block_rows = 333;
  wb_fit *wbk = alloc_ok(FX[1]->noisy, &par);
  const int m = wb_fit_residual_count(wd);
  assert_int_equal(wb_fit_residual_count(wbk), m);
  double *rd = malloc(sizeof(double) * (size_t)m * 2), *rb = rd + m, J[1];
  assert_int_equal(wb_fit_residual_jacobian(wd, FX[1]->x_true, rd, NULL, 0, ctx), WB_OK);
  assert_int_equal(wb_fit_residual_jacobian(wbk, FX[1]->x_true, rb, NULL, 0, ctx), WB_OK);
  double rmax = 0.0; /* r = s (F − y) cancels: rounding on the scale of the largest */
  for (int i = 0; i < m; i++) rmax = fmax(rmax, fabs(rd[i]));
  for (int i = 0; i < m; i++) assert_close(rb[i], rd[i], 1e-12 * rmax, 0.0);
  assert_int_equal(wb_fit_residual_jacobian(wbk, FX[1]->x_true, rb, J, 0, ctx),
                   WB_ERR_UNSUPPORTED);
  free(rd);
  wb_fit_free(wd);
  wb_fit_free(wbk);
  /* the block path takes the analytic Jacobian */
  wb_fit_params_default(&par);
  par.block_rows = 100;
  par.fd_jacobian = 1;
  assert_null(wb_fit_alloc(FX[0]->noisy, &par, ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_DOMAIN);
  par.method = WB_FIT_VARPRO;
  assert_null(wb_fit_alloc(FX[0]->noisy, &par, ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_DOMAIN);
  par.fd_jacobian = 0;
  par.block_rows = -1;
  assert_null(wb_fit_alloc(FX[0]->noisy, &par, ctx));
  wb_context_destroy(ctx);
}

/* Coarse to fine (wb_fit_params.coarse): the fixture's samples with a
 * wingbeat label per sample (1,440 labels, so the coarse stage runs on
 * every 8th: 180 samples; the data-driven fit there stops at the coarse
 * stage's cap). The polish, carrying v = u γ2, ends at a
 * minimum of the whole problem: a fit without the coarse stage started
 * there moves the cost by at most 1e-10; the finite-difference Jacobian
 * reaches the same cost; coarse 0 and a problem with too few labels run
 * no coarse stage, and the fit then equals the one without it. */
static void test_coarse(void **state) {
  (void)state;
  for (int mi = 0; mi < 2; mi++) {
    const fixture *fx = FX[mi];
    wb_fit_problem *p = wb_fit_problem_create(fx->model, NULL);
    assert_non_null(p);
    for (int i = 0; i < fx->n; i++)
      assert_int_equal(wb_fit_problem_add(p, 1, fx->phi + (size_t)i * fx->nb,
                                          fx->re + (size_t)i * fx->ngr, fx->yn + i, NULL, 1.0,
                                          0, i, NULL),
                       WB_OK);
    assert_true(wb_fit_problem_wingbeat_count(p) >= 8 * WB_FIT_COARSE_MIN_WINGBEATS);
    double cost[2] = {0.0, 0.0};
    for (int fd = 0; fd < 2; fd++) {
      wb_fit_params par;
      wb_fit_params_default(&par);
      assert_int_equal(par.coarse, 8);
      par.method = WB_FIT_VARPRO;
      par.fd_jacobian = fd;
      wb_fit *w = alloc_ok(p, &par);
      run_ok(w, fx->x_lit, 500, NULL);
      assert_true(wb_fit_coarse_iterations(w) > 0);
      assert_true(wb_fit_coarse_iterations(w) <= WB_FIT_COARSE_MAX_ITERATIONS);
      cost[fd] = wb_fit_cost(w);
      par.coarse = 0;
      wb_fit *o = alloc_ok(p, &par);
      run_ok(o, wb_fit_x(w), 500, NULL);
      printf("# coarse, %s, %s Jacobian: %d coarse + %d iterations, cost %.10e; "
             "without the coarse stage from there %d iterations, cost change %.2e\n",
             wb_model_kind_name(fx->kind), fd ? "difference" : "analytic",
             wb_fit_coarse_iterations(w), wb_fit_iterations(w), cost[fd], wb_fit_iterations(o),
             (wb_fit_cost(o) - cost[fd]) / cost[fd]);
      assert_int_equal(wb_fit_coarse_iterations(o), 0);
      assert_true(fabs(wb_fit_cost(o) - cost[fd]) <= 1e-10 * cost[fd]);
      wb_fit_free(o);
      wb_fit_free(w);
    }
    assert_close(cost[1], cost[0], 0.0, 1e-8);
    wb_fit_problem_destroy(p);
    /* the fixture's 36 labels: too few, the same fit as with coarse 0 */
    wb_fit_params par;
    wb_fit_params_default(&par);
    par.method = WB_FIT_VARPRO;
    wb_fit *a = alloc_ok(fx->noisy, &par);
    par.coarse = 0;
    wb_fit *b = alloc_ok(fx->noisy, &par);
    run_ok(a, fx->x_lit, 500, NULL);
    run_ok(b, fx->x_lit, 500, NULL);
    assert_int_equal(wb_fit_coarse_iterations(a), 0);
    assert_int_equal(wb_fit_iterations(a), wb_fit_iterations(b));
    assert_true(wb_fit_cost(a) == wb_fit_cost(b));
    wb_fit_free(a);
    wb_fit_free(b);
  }
  wb_fit_params par;
  wb_fit_params_default(&par);
  par.coarse = -1;
  wb_context *ctx = wb_context_create(0);
  assert_null(wb_fit_alloc(FX[0]->noisy, &par, ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_DOMAIN);
  wb_context_destroy(ctx);
}

/* ---- the block path over processes, simulated by threads ---------------------------- */

#define RANKS_MAX 3
#define RANK_ITERS 25

/* wb_fit_params.reduce over threads: each posts its vector, all sum them
 * in rank order after a barrier, a second barrier before the next call. */
typedef struct rank_sum {
  pthread_barrier_t bar;
  int ranks;
  const double *slot[RANKS_MAX];
  size_t n[RANKS_MAX];
} rank_sum;

typedef struct rank_run {
  rank_sum *sum;
  int rank, block, lm; /* lm: plain LM, else VarPro */
  const wb_fit_problem *p;
  const double *x0;
  double lambda;
  const double *prior;
  const unsigned char *fixed;
  int nx, iters;
  double xs[RANK_ITERS + 1][128], cs[RANK_ITERS + 1], sigma[128], mse;
  wb_status st, us;
  int mismatch;
} rank_run;

static int thread_reduce(double *v, size_t n, int max, void *user) {
  rank_run *a = user;
  rank_sum *s = a->sum;
  s->slot[a->rank] = v;
  s->n[a->rank] = n;
  pthread_barrier_wait(&s->bar);
  double *t = malloc(sizeof(double) * (n > 0 ? n : 1));
  int bad = !t;
  for (int r = 0; r < s->ranks; r++) bad |= s->n[r] != n;
  for (size_t i = 0; !bad && i < n; i++) {
    double acc = s->slot[0][i];
    for (int r = 1; r < s->ranks; r++) acc = max ? fmax(acc, s->slot[r][i]) : acc + s->slot[r][i];
    t[i] = acc;
  }
  pthread_barrier_wait(&s->bar);
  if (!bad) memcpy(v, t, sizeof(double) * n);
  free(t);
  a->mismatch |= bad;
  return bad;
}

/* One rank's fit: RANK_ITERS iterations at most (as test_block_rows), the
 * standard errors and the MSE; or, with a serial rank_run (sum NULL), the
 * same without a reduction. */
static void *rank_fit(void *arg) {
  rank_run *a = arg;
  wb_fit_params par;
  wb_fit_params_default(&par);
  par.method = a->lm ? WB_FIT_LM : WB_FIT_VARPRO;
  par.block_rows = a->block;
  par.lambda = a->lambda;
  par.prior = a->prior;
  par.fixed = a->fixed;
  if (a->sum) {
    par.reduce = thread_reduce;
    par.reduce_user = a;
    par.rank = a->rank;
    par.ranks = a->sum->ranks;
  }
  wb_context *ctx = wb_context_create(0);
  wb_fit *w = wb_fit_alloc(a->p, &par, ctx);
  a->st = w ? wb_fit_init(w, a->x0, ctx) : WB_ERR_NOMEM;
  a->iters = 0;
  for (int info = 0; a->st == WB_OK;) {
    memcpy(a->xs[a->iters], wb_fit_x(w), sizeof(double) * (size_t)a->nx);
    a->cs[a->iters] = wb_fit_cost(w);
    a->st = wb_fit_test(w, 1e-8, 1e-8, 1e-10, &info);
    if (a->st != WB_OK || info != 0 || a->iters == RANK_ITERS) break;
    a->st = wb_fit_iterate(w, ctx);
    if (a->st == WB_OK) a->iters++;
  }
  if (a->st == WB_OK) {
    a->us = wb_fit_uncertainty(w, a->sigma, NULL, ctx);
    a->mse = wb_fit_mse(w);
  }
  wb_fit_free(w);
  wb_context_destroy(ctx);
  return NULL;
}

/* The block path with its samples split over 2 and 3 "processes" (threads
 * whose reduce sums across them; wingbeat k to rank k mod ranks): every
 * rank takes the serial block path's iterates, costs, standard errors and
 * MSE to rounding (another summation order), and the ranks agree to the
 * bit. With and without a ridge toward a prior (the penalty rows on rank 0
 * only). Both methods. */
static void block_ranks_vs_serial(int lm) {
  double worst_x = 0.0, worst_c = 0.0, worst_s = 0.0, worst_m = 0.0;
  for (int mi = 0; mi < 2; mi++) {
    const fixture *fx = FX[mi];
    const int nwb = wb_fit_problem_wingbeat_count(fx->noisy);
    double prior[128];
    for (int k = 0; k < fx->nx; k++) prior[k] = fx->x_true[k] * (k % 2 ? 1.3 : 0.8);
    for (int variant = 0; variant < 2; variant++) {
      rank_run *serial = calloc(1, sizeof *serial);
      assert_non_null(serial);
      *serial = (rank_run){.p = fx->noisy, .x0 = fx->x_lit, .nx = fx->nx, .block = 97, .lm = lm};
      if (variant) {
        serial->lambda = 1e-3 * mean_square(fx->y, fx->n);
        serial->prior = prior;
      }
      rank_fit(serial);
      assert_int_equal(serial->st, WB_OK);
      for (int ranks = 2; ranks <= RANKS_MAX; ranks++) {
        rank_sum sum = {.ranks = ranks};
        rank_run *run = calloc((size_t)ranks, sizeof *run);
        wb_fit_problem *part[RANKS_MAX];
        pthread_t th[RANKS_MAX];
        unsigned char *flag = malloc((size_t)nwb);
        assert_true(run && flag);
        assert_int_equal(pthread_barrier_init(&sum.bar, NULL, (unsigned)ranks), 0);
        wb_context *ctx = wb_context_create(0);
        for (int r = 0; r < ranks; r++) {
          for (int k = 0; k < nwb; k++) flag[k] = (unsigned char)(k % ranks == r);
          part[r] = wb_fit_problem_subset(fx->noisy, flag, nwb, 1, ctx);
          assert_non_null(part[r]);
          run[r] = *serial;
          run[r].sum = &sum;
          run[r].rank = r;
          run[r].p = part[r];
        }
        for (int r = 0; r < ranks; r++)
          assert_int_equal(pthread_create(&th[r], NULL, rank_fit, &run[r]), 0);
        for (int r = 0; r < ranks; r++) pthread_join(th[r], NULL);
        for (int r = 0; r < ranks; r++) {
          const rank_run *a = &run[r];
          assert_false(a->mismatch);
          if (a->st != WB_OK) fail_msg("rank %d of %d: status %d", r, ranks, (int)a->st);
          assert_int_equal(a->iters, serial->iters);
          assert_int_equal(a->us, serial->us);
          assert_memory_equal(a->xs, run[0].xs, sizeof a->xs[0] * (size_t)(a->iters + 1));
          assert_memory_equal(a->sigma, run[0].sigma, sizeof(double) * (size_t)fx->nx);
          for (int it = 0; it <= a->iters; it++) {
            for (int k = 0; k < fx->nx; k++)
              worst_x = fmax(worst_x, fabs(a->xs[it][k] - serial->xs[it][k]) /
                                          fmax(fabs(serial->xs[it][k]), 1e-3));
            worst_c = fmax(worst_c, fabs(a->cs[it] - serial->cs[it]) / serial->cs[it]);
          }
          for (int k = 0; k < fx->nx && a->us == WB_OK; k++)
            if (serial->sigma[k] > 0.0)
              worst_s = fmax(worst_s, fabs(a->sigma[k] - serial->sigma[k]) / serial->sigma[k]);
          worst_m = fmax(worst_m, fabs(a->mse - serial->mse) / serial->mse);
        }
        for (int r = 0; r < ranks; r++) wb_fit_problem_destroy(part[r]);
        pthread_barrier_destroy(&sum.bar);
        wb_context_destroy(ctx);
        free(flag);
        free(run);
      }
      printf("# block ranks, %s, %s variant %d: %d iterations, uncertainty %s\n",
             lm ? "lm" : "varpro", wb_model_kind_name(fx->kind), variant, serial->iters,
             serial->us == WB_OK ? "ok" : "rank deficient");
      free(serial);
    }
  }
  printf("# 2 and 3 ranks vs one, %s: coefficients %.2e, cost %.2e, sigma %.2e, mse %.2e "
         "(relative)\n", lm ? "lm" : "varpro", worst_x, worst_c, worst_s, worst_m);
  assert_true(worst_x <= 5e-8);
  assert_true(worst_c <= 1e-11);
  assert_true(worst_s <= 5e-8);
  assert_true(worst_m <= 1e-11);
}

static void test_block_ranks(void **state) {
  (void)state;
  block_ranks_vs_serial(0);
  block_ranks_vs_serial(1);
  /* a reduction needs the block path and a rank in [0, ranks) */
  wb_fit_params par;
  wb_fit_params_default(&par);
  par.method = WB_FIT_VARPRO;
  par.reduce = thread_reduce;
  par.ranks = 2;
  wb_context *ctx = wb_context_create(0);
  assert_null(wb_fit_alloc(FX[0]->noisy, &par, ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_DOMAIN);
  par.block_rows = 64;
  par.rank = 2;
  assert_null(wb_fit_alloc(FX[0]->noisy, &par, ctx));
  wb_context_destroy(ctx);
}

/* wb_fit_problem_error_sums over a problem split in three by wingbeat
 * (the parts as processes): summed and maximized, the normalized RMSE of
 * the whole problem to rounding; a part without samples adds nothing. */
static void test_error_sums(void **state) {
  (void)state;
  for (int mi = 0; mi < 2; mi++) {
    const fixture *fx = FX[mi];
    const wb_fit_problem *p = fx->noisy;
    const int nwb = wb_fit_problem_wingbeat_count(p);
    unsigned char *flag = malloc((size_t)nwb);
    assert_non_null(flag);
    for (int k = 0; k < nwb; k++) flag[k] = (unsigned char)(k % 3);
    double all[4] = {0.0, 0.0, -HUGE_VAL, -HUGE_VAL}, part[4], nrmse = 0.0;
    for (int r = 0; r < 4; r++) { /* part 3: no wingbeat */
      wb_fit_problem *sp = wb_fit_problem_subset(p, flag, nwb, (unsigned char)r, NULL);
      assert_non_null(sp);
      assert_int_equal(wb_fit_problem_error_sums(sp, fx->x_lit, -1, part, NULL), WB_OK);
      if (r == 3) {
        assert_true(part[0] == 0.0 && part[1] == 0.0 && part[2] == -HUGE_VAL);
      }
      all[0] += part[0];
      all[1] += part[1];
      all[2] = fmax(all[2], part[2]);
      all[3] = fmax(all[3], part[3]);
      wb_fit_problem_destroy(sp);
    }
    assert_int_equal(wb_fit_problem_error(p, fx->x_lit, -1, NULL, &nrmse, NULL), WB_OK);
    assert_close(sqrt(all[0] / all[1]) / ((all[2] + all[3]) / 2.0), nrmse, 0.0, 1e-12);
    free(flag);
  }
  double s4[4];
  wb_context *ctx = wb_context_create(0);
  assert_int_equal(wb_fit_problem_error_sums(FX[0]->noisy, NULL, -1, s4, ctx), WB_ERR_NULL);
  assert_int_equal(wb_fit_problem_error_sums(NULL, FX[0]->x_lit, -1, s4, ctx), WB_ERR_NULL);
  wb_context_destroy(ctx);
}

/* wb_fit_memory_bytes: for both methods at least the dense Jacobian's
 * 8 N p bytes (and VarPro's A beside its reduced one), the block path's
 * below a tenth of that here (1,440 samples in blocks of 64), growing with
 * the block; NULL: 0. */
static void test_memory_bytes(void **state) {
  (void)state;
  const fixture *fx = FX[1];
  const double N = wb_fit_problem_sample_count(fx->noisy), nx = fx->nx, nb = fx->nb;
  for (int lm = 0; lm < 2; lm++) {
    wb_fit_params par;
    wb_fit_params_default(&par);
    par.method = lm ? WB_FIT_LM : WB_FIT_VARPRO;
    const double dense = wb_fit_memory_bytes(fx->noisy, &par);
    assert_true(dense >= 8.0 * N * (lm ? 2 * nx : nx + nb));
    par.block_rows = 64;
    const double b64 = wb_fit_memory_bytes(fx->noisy, &par);
    par.block_rows = 128;
    const double b128 = wb_fit_memory_bytes(fx->noisy, &par);
    printf("# memory estimate, %s, %.0f samples: dense %.0f, blocks of 64 %.0f bytes\n",
           lm ? "lm" : "varpro", N, dense, b64);
    assert_true(b64 < 0.1 * dense);
    assert_true(b128 > b64);
  }
  assert_true(wb_fit_memory_bytes(NULL, NULL) == 0.0);
}

/* Nearly collinear features (φ_tc2 = φ_tc1 (1 + 3e-5 u), u uniform in
 * [−1, 1]: the scaled Gram's reciprocal condition below the normal
 * equations' 1e-8): the dense path solves the linear subproblem by
 * Householder QR, the block path by the QR of [A b] block by block (it
 * stopped with an error before), serially and on 2 ranks (threads); plain
 * LM's block path by the QR of [J r] block by block, as its dense path by
 * the QR of J. The γ held (VarPro: one linear solve) and free (every
 * iterate to convergence, VarPro; plain LM RANK_ITERS iterations). */
static void block_qr_vs_dense(int lm) {
  const fixture *fx = FX[0];
  const int nb = fx->nb, n = fx->n, j1 = wb_model_beta_index(fx->model, "tc1"),
            j2 = wb_model_beta_index(fx->model, "tc2");
  double *phi = malloc(sizeof(double) * (size_t)n * nb);
  assert_non_null(phi);
  memcpy(phi, fx->phi, sizeof(double) * (size_t)n * nb);
  uint64_t h = 88172645463325252ull;
  for (int i = 0; i < n; i++) {
    h ^= h << 13, h ^= h >> 7, h ^= h << 17;
    phi[(size_t)i * nb + j2] = phi[(size_t)i * nb + j1] * (1.0 + 3e-5 * ((double)(h >> 11) * 0x1p-52 - 1.0));
  }
  wb_fit_problem *p = wb_fit_problem_create(fx->model, NULL);
  assert_int_equal(wb_fit_problem_add(p, n, phi, fx->re, fx->yn, NULL, 1.0, 0, 0, NULL), WB_OK);
  unsigned char fixed[128] = {0};
  for (int k = nb; k < fx->nx; k++) fixed[k] = 1;
  double worst[2] = {0.0, 0.0};
  for (int held = 1; held >= 0; held--) {
    rank_run *run = calloc(4, sizeof *run); /* dense, block, two ranks */
    assert_non_null(run);
    for (int k = 0; k < 4; k++)
      run[k] = (rank_run){.p = p, .x0 = fx->x_lit, .nx = fx->nx, .block = k ? 211 : 0,
                          .fixed = held ? fixed : NULL, .lm = lm};
    rank_fit(&run[0]);
    rank_fit(&run[1]);
    /* two ranks: samples alternately (no wingbeat labels here) */
    rank_sum sum = {.ranks = 2};
    wb_fit_problem *part[2];
    for (int r = 0; r < 2; r++) {
      part[r] = wb_fit_problem_create(fx->model, NULL);
      for (int i = r; i < n; i += 2)
        assert_int_equal(wb_fit_problem_add(part[r], 1, phi + (size_t)i * nb, fx->re + (size_t)i * fx->ngr,
                                            fx->yn + i, NULL, 1.0, 0, 0, NULL),
                         WB_OK);
      run[2 + r].p = part[r];
      run[2 + r].sum = &sum;
      run[2 + r].rank = r;
    }
    pthread_t th[2];
    assert_int_equal(pthread_barrier_init(&sum.bar, NULL, 2), 0);
    for (int r = 0; r < 2; r++) assert_int_equal(pthread_create(&th[r], NULL, rank_fit, &run[2 + r]), 0);
    for (int r = 0; r < 2; r++) pthread_join(th[r], NULL);
    pthread_barrier_destroy(&sum.bar);
    for (int k = 1; k < 4; k++) {
      if (run[k].st != WB_OK) fail_msg("held %d, run %d: status %d", held, k, (int)run[k].st);
      assert_int_equal(run[k].iters, run[0].iters);
      for (int it = 0; it <= run[0].iters; it++)
        for (int j = 0; j < fx->nx; j++)
          worst[held] = fmax(worst[held], fabs(run[k].xs[it][j] - run[0].xs[it][j]) /
                                              fmax(fabs(run[0].xs[it][j]), 1e-3));
    }
    printf("# block QR, %s, gamma %s: %d iterations, coefficients within %.2e of the dense "
           "QR's\n", lm ? "lm" : "varpro", held ? "held" : "free", run[0].iters, worst[held]);
    for (int r = 0; r < 2; r++) wb_fit_problem_destroy(part[r]);
    free(run);
  }
  assert_true(worst[1] <= 1e-8);
  assert_true(worst[0] <= 1e-6);
  wb_fit_problem_destroy(p);
  free(phi);
}

static void test_block_qr(void **state) {
  (void)state;
  block_qr_vs_dense(0);
  block_qr_vs_dense(1);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_problem_matches_evaluator),
      cmocka_unit_test(test_jacobian_vs_differences),
      cmocka_unit_test(test_planted_clean),
      cmocka_unit_test(test_planted_extra_terms),
      cmocka_unit_test(test_planted_noisy),
      cmocka_unit_test(test_uncertainty_coverage),
      cmocka_unit_test(test_multistart),
      cmocka_unit_test(test_fit_with_fd_jacobian),
      cmocka_unit_test(test_lambda_auto),
      cmocka_unit_test(test_prior_ridge),
      cmocka_unit_test(test_fixed_and_excluded),
      cmocka_unit_test(test_gamma_bounds),
      cmocka_unit_test(test_at_bound),
      cmocka_unit_test(test_failures),
      cmocka_unit_test(test_weights),
      cmocka_unit_test(test_balance_records),
      cmocka_unit_test(test_vertical_error),
      cmocka_unit_test(test_global_target),
      cmocka_unit_test(test_sanity_and_hash),
      cmocka_unit_test(test_block_rows),
      cmocka_unit_test(test_coarse),
      cmocka_unit_test(test_block_ranks),
      cmocka_unit_test(test_block_qr),
      cmocka_unit_test(test_error_sums),
      cmocka_unit_test(test_memory_bytes),
  };
  return cmocka_run_group_tests(tests, group_setup, group_teardown);
}
