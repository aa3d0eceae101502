/* Fit cost: the data-driven model (35 β, 18 γ) on 120,000 samples -- 1,200
 * wingbeats × 100 steps of random App. C kinematics with slow body motion,
 * evaluated by the QSM with planted coefficients, plus 2 % Gaussian noise --
 * fitted from the literature start by variable projection and by plain LM
 * (QR and Cholesky solvers): convergence, iterations, evaluations, wall and
 * CPU time to convergence (or to the iteration cap) and per iteration,
 * final cost over VarPro's. The features are computed once
 * (wb_fit_problem_add_qsm); an iteration is linear algebra on them.
 *
 * The cost has several local minima in γ (fit.h: over one insect's narrow
 * Re range a group's γ1 and γ2 trade off), and from the literature start
 * each method reaches its own. So the figures also include the cost at the
 * planted coefficients, and VarPro started there ("warm": the basin around
 * the truth), with the iterations and time until its cost was first within
 * 1e-6 (relative) of its converged cost.
 *
 * Peer, in the same run: GSL's gsl_multifit_nlinear (trust-region "lm",
 * Moré scaling) on the same residual vector and analytic Jacobian
 * (wb_fit_residual_jacobian: the weighted data rows and the ridge rows
 * √λ x), GSL's CBLAS calls bound to the same OpenBLAS; a trial point where
 * a Reynolds factor overflows gets a huge residual, so that GSL rejects
 * it. With the Cholesky solver: (1) from the planted coefficients, until
 * its cost is within 1e-6 of our warm optimum's (the same optimum; time
 * and iterations to it beside ours, the agreement where it stops; at most
 * 3,000 iterations, 300 in quick mode); (2) from the literature start for
 * 100 iterations (FIGURE@gsl lines: time per iteration and the cost it
 * reaches); (3) from our VarPro optimum (agreement: the relative cost
 * difference where GSL stops). With GSL's QR solver only the time per
 * iteration over GSL_QR_ITERATIONS. Without GSL at configure time the peer
 * is reported as "skipped: FIGURE@gsl: REASON".
 *
 * VarPro runs coarse to fine (wb_fit_params.coarse, the library's default
 * stride 8; fit_varpro_coarse_iterations the coarse stage's iterations,
 * the iterations and evaluations those of the polish on all samples, the
 * times those of the whole run, so time per iteration is the whole time
 * over the polish's iterations; --coarse 0: without the coarse stage).
 *
 * Usage: bench_fit [repeats] [--wingbeats N] [--max-iterations K]
 *                  [--lm-max-iterations K] [--lambda X] [--coarse K]
 *                  [--block-rows N] [--memory [--method lm]]
 * (VarPro capped at 5,000 iterations and run min(repeats, 3) times, the
 * median reported; plain LM and GSL from the literature start, which crawl
 * along the β-γ valley at this size, capped at 100 iterations and run once:
 * their figures are the time per iteration and the cost reached;
 * benchmarks/run passes its repeats; WB_BENCH_QUICK: 200 wingbeats, VarPro
 * capped at 300, one run; λ default 0, the unregularized cost). A fit
 * that does not converge is reported with converged 0, not as a failure of
 * the program. OpenBLAS uses its default thread count (OPENBLAS_NUM_THREADS). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <sys/resource.h>

#include "bench_util.h"
#include "wingbeat/fit.h"
#include "wingbeat/wingbeat.h"
#ifdef WB_HAVE_GSL
#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit_nlinear.h>
#endif

#define STEPS 100
#define GSL_QR_ITERATIONS 3
#define BENCH_STARTS 2 /* of WB_FIT_GAMMA2_STARTS */
#define DEG (3.14159265358979323846 / 180.0)

/* The process's peak resident set so far (Linux: ru_maxrss in kB). */
static double bench_peak_rss_bytes(void) {
  struct rusage u;
  return getrusage(RUSAGE_SELF, &u) == 0 ? 1024.0 * (double)u.ru_maxrss : NAN;
}

static double urand(wb_context *r, double lo, double hi) {
  return lo + (hi - lo) * wb_rand_uniform(r);
}

static int set(wb_waveform *w, const char *name, double v) {
  return wb_waveform_set_param(w, wb_waveform_param_index(w, name), v, NULL) == WB_OK;
}

static wb_kinematics *random_kinematics(wb_context *r, double f) {
  wb_kinematics *k = wb_kinematics_create(f, NULL);
  wb_waveform *pos = wb_waveform_create(WB_WAVEFORM_PAPER_POSITIONAL, 0, NULL);
  wb_waveform *ele = wb_waveform_create(WB_WAVEFORM_PAPER_ELEVATION, 0, NULL);
  wb_waveform *fea = wb_waveform_create(WB_WAVEFORM_PAPER_FEATHERING, 0, NULL);
  int ok = k && pos && ele && fea;
  ok = ok && set(pos, "offset", urand(r, -10, 10) * DEG) &&
       set(pos, "amplitude", urand(r, 40, 80) * DEG) && set(pos, "shape", urand(r, 0.05, 0.95));
  ok = ok && wb_waveform_set_mode(ele, (int)(wb_rand_u64(r) % 3) - 1, NULL) == WB_OK &&
       set(ele, "amplitude", urand(r, 5, 20) * DEG);
  ok = ok && set(fea, "offset", urand(r, -10, 10) * DEG) &&
       set(fea, "amplitude", urand(r, 50, 90) * DEG) && set(fea, "shape", urand(r, 0.55, 0.95)) &&
       set(fea, "phase", urand(r, -20, 20) * DEG);
  ok = ok && wb_kinematics_set_angle(k, WB_RIGHT, WB_ANGLE_POSITIONAL, pos, NULL) == WB_OK &&
       wb_kinematics_set_angle(k, WB_RIGHT, WB_ANGLE_ELEVATION, ele, NULL) == WB_OK &&
       wb_kinematics_set_angle(k, WB_RIGHT, WB_ANGLE_FEATHERING, fea, NULL) == WB_OK;
  wb_waveform_destroy(pos);
  wb_waveform_destroy(ele);
  wb_waveform_destroy(fea);
  const double ph = urand(r, 0, 6.283185307179586), vm = urand(r, 0, 5);
  /* one draw per declarator: the elements of an initializer list are
   * evaluated in an unspecified order */
  const double vz = urand(r, -0.5, 0.5), chi = urand(r, 0, 40) * DEG;
  wb_signal *s[4] = {wb_signal_create_sinusoid(vm, 1.0, f / 9, ph, NULL),
                     wb_signal_create_sinusoid(0.0, 0.5 * vm + 0.3, f / 13, ph, NULL),
                     wb_signal_create_constant(vz, NULL),
                     wb_signal_create_sinusoid(chi, 25 * DEG, f / 16, ph, NULL)};
  const wb_body_channel ch[4] = {WB_BODY_FORWARD, WB_BODY_LATERAL, WB_BODY_VERTICAL,
                                 WB_BODY_STROKE_PLANE};
  for (int i = 0; i < 4; i++) {
    ok = ok && s[i] && wb_kinematics_set_body(k, ch[i], s[i], NULL) == WB_OK;
    wb_signal_destroy(s[i]);
  }
  if (!ok) {
    wb_kinematics_destroy(k);
    return NULL;
  }
  return k;
}

/* One fit's outcome. */
typedef struct {
  int ok, iterations, fevals, jevals, coarse_iterations;
  double seconds, cpu, cost;
  double x[128]; /* the final coefficients (nb + ng ≤ 128) */
} fit_result;

/* Cost and elapsed time after each iteration of the last run_ours call. */
#define HISTORY_MAX 8192
static struct {
  int n;
  double t0, cost[HISTORY_MAX], seconds[HISTORY_MAX];
} history;

static int record_iteration(const wb_fit *w, void *user) {
  (void)user;
  if (history.n < HISTORY_MAX) {
    history.cost[history.n] = wb_fit_cost(w);
    history.seconds[history.n++] = bench_now() - history.t0;
  }
  return 0;
}

/* Iterations and seconds until the last run_ours call's cost was first
 * within 1e-6 (relative) of target; -1 when it never was. */
static int history_reach(double target, double *seconds) {
  for (int k = 0; k < history.n; k++)
    if (history.cost[k] <= target * (1.0 + 1e-6)) {
      *seconds = history.seconds[k];
      return k;
    }
  *seconds = NAN;
  return -1;
}

static fit_result run_ours(const wb_fit_problem *p, wb_fit_params par, const double *x0,
                           int max_iter, wb_context *ctx) {
  fit_result res = {0};
  wb_fit *w = wb_fit_alloc(p, &par, ctx);
  int info = 0;
  const double t0 = bench_now(), c0 = bench_cpu_now();
  history.n = 0;
  history.t0 = t0;
  wb_status st = w ? wb_fit_run(w, x0, max_iter, 0, 0, 1e-12, record_iteration, NULL, &info, ctx)
                   : WB_ERR_NOMEM;
  res.seconds = bench_now() - t0;
  res.cpu = bench_cpu_now() - c0;
  if (st != WB_OK)
    fprintf(stderr, "bench_fit: %s: %s\n", wb_fit_method_name(par.method), wb_context_message(ctx));
  res.ok = st == WB_OK;
  res.iterations = wb_fit_iterations(w);
  res.coarse_iterations = wb_fit_coarse_iterations(w);
  res.fevals = wb_fit_evaluations(w, &res.jevals);
  res.cost = wb_fit_cost(w);
  if (w) memcpy(res.x, wb_fit_x(w), sizeof(double) * (size_t)(wb_model_beta_count(wb_fit_problem_model(p)) + wb_model_gamma_count(wb_fit_problem_model(p))));
  wb_fit_free(w);
  wb_context_clear(ctx);
  return res;
}

/* Median over repeats of time and the last run's counts (deterministic). */
static fit_result repeat_fit(fit_result (*fn)(const wb_fit_problem *, wb_fit_params,
                                               const double *, int, wb_context *),
                             const wb_fit_problem *p, wb_fit_params par, const double *x0,
                             int max_iter, int repeats, double *spread, wb_context *ctx) {
  double t[3] = {0.0}, c[3] = {0.0}, cs = 0.0;
  fit_result r = {0};
  for (int k = 0; k < repeats; k++) {
    r = fn(p, par, x0, max_iter, ctx);
    t[k] = r.seconds;
    c[k] = r.cpu;
  }
  bench_stats(t, repeats, &r.seconds, spread);
  bench_stats(c, repeats, &r.cpu, &cs);
  return r;
}

static void report(const char *prefix, const char *peer, fit_result r, int repeats,
                   double spread, double cost_ref) {
  char name[128];
  const char *at = peer ? "@" : "", *who = peer ? peer : "";
  snprintf(name, sizeof name, "%s_converged%s%s", prefix, at, who);
  bench_report(name, r.ok, "bool", 1, 0.0);
  snprintf(name, sizeof name, "%s_iterations%s%s", prefix, at, who);
  bench_report(name, r.iterations, "iterations", 1, 0.0);
  if (!peer) {
    snprintf(name, sizeof name, "%s_coarse_iterations", prefix);
    bench_report(name, r.coarse_iterations, "iterations", 1, 0.0);
  }
  snprintf(name, sizeof name, "%s_residual_evaluations%s%s", prefix, at, who);
  bench_report(name, r.fevals, "evaluations", 1, 0.0);
  snprintf(name, sizeof name, "%s_jacobian_evaluations%s%s", prefix, at, who);
  bench_report(name, r.jevals, "evaluations", 1, 0.0);
  snprintf(name, sizeof name, "%s_time_to_convergence_s%s%s", prefix, at, who);
  bench_report(name, r.seconds, "s", repeats, spread);
  snprintf(name, sizeof name, "%s_time_per_iteration_ms%s%s", prefix, at, who);
  bench_report(name, 1e3 * r.seconds / (r.iterations > 0 ? r.iterations : 1), "ms", repeats, spread);
  snprintf(name, sizeof name, "%s_cpu_to_convergence_s%s%s", prefix, at, who);
  bench_report(name, r.cpu, "s", repeats, 0.0);
  snprintf(name, sizeof name, "%s_cost_over_varpro%s%s", prefix, at, who);
  bench_report(name, r.cost / cost_ref, "1", 1, 0.0);
}

#ifdef WB_HAVE_GSL
/* GSL sees the free coefficients (coefficient form); the rest of x is
 * held at the start point's values. */
typedef struct {
  wb_fit *w;
  int nx, nf, m;
  int *idx;         /* free coefficient indices */
  double *x, *r, *J; /* nx point, m residual, m × nf column-major Jacobian */
  wb_context *ctx;
} gsl_user;

static void gsl_point(gsl_user *u, const gsl_vector *x) {
  for (int k = 0; k < u->nf; k++) u->x[u->idx[k]] = gsl_vector_get(x, (size_t)k);
}

static int gsl_f(const gsl_vector *x, void *params, gsl_vector *f) {
  gsl_user *u = params;
  gsl_point(u, x);
  if (wb_fit_residual_jacobian(u->w, u->x, u->r, NULL, 0, u->ctx) != WB_OK) {
    /* a trial point where a Reynolds factor overflows (GSL has no bounds):
     * a huge residual, so that GSL rejects the step as ours does, instead
     * of GSL_EDOM, which ends GSL's iteration */
    wb_context_clear(u->ctx);
    gsl_vector_set_all(f, 1e100);
    return GSL_SUCCESS;
  }
  for (int i = 0; i < u->m; i++) gsl_vector_set(f, (size_t)i, u->r[i]);
  return GSL_SUCCESS;
}

static int gsl_df(const gsl_vector *x, void *params, gsl_matrix *J) {
  gsl_user *u = params;
  gsl_point(u, x);
  if (wb_fit_residual_jacobian(u->w, u->x, u->r, u->J, 0, u->ctx) != WB_OK) {
    wb_context_clear(u->ctx);
    return GSL_EDOM;
  }
  /* column-major → GSL's row-major m × nf */
  for (int i = 0; i < u->m; i++) {
    double *row = J->data + (size_t)i * J->tda;
    for (int k = 0; k < u->nf; k++) row[k] = u->J[(size_t)k * u->m + i];
  }
  return GSL_SUCCESS;
}

/* ‖r‖² at GSL's current point. */
static double gsl_cost(gsl_multifit_nlinear_workspace *ws) {
  double c = 0.0;
  const gsl_vector *r = gsl_multifit_nlinear_residual(ws);
  gsl_blas_ddot(r, r, &c);
  return c;
}

/* GSL's LM from the start our LM begins at (wb_fit_init projects x0 onto
 * the γ bounds and moves γ = (0, 0) off the stationary point), tolerances
 * xtol 1e-10 (gtol and ftol off: GSL's gradient test is absolute for a
 * cost below 1, and ours is 1e-6). */
static fit_result run_gsl_to(const wb_fit_problem *p, wb_fit_params par, const double *x0,
                             int max_iter, double target_cost, wb_context *ctx) {
  fit_result res = {0};
  par.method = WB_FIT_LM;
  gsl_user u = {0};
  u.ctx = ctx;
  u.w = wb_fit_alloc(p, &par, ctx);
  if (!u.w || wb_fit_init(u.w, x0, ctx) != WB_OK) {
    fprintf(stderr, "bench_fit: gsl: %s\n", wb_context_message(ctx));
    wb_fit_free(u.w);
    wb_context_clear(ctx);
    return res;
  }
  u.nx = wb_model_beta_count(wb_fit_problem_model(p)) + wb_model_gamma_count(wb_fit_problem_model(p));
  u.nf = wb_fit_free_count(u.w);
  u.m = wb_fit_residual_count(u.w);
  u.idx = malloc(sizeof(int) * (size_t)u.nf);
  u.x = malloc(sizeof(double) * (size_t)u.nx);
  u.r = malloc(sizeof(double) * (size_t)u.m);
  u.J = malloc(sizeof(double) * (size_t)u.m * (size_t)u.nf);
  gsl_vector *xs = gsl_vector_alloc((size_t)u.nf);
  memcpy(u.x, wb_fit_x(u.w), sizeof(double) * (size_t)u.nx);
  for (int k = 0, n = 0; k < u.nx; k++)
    if (wb_fit_status_of(u.w, k) == 1) u.idx[n++] = k;
  for (int k = 0; k < u.nf; k++) gsl_vector_set(xs, (size_t)k, u.x[u.idx[k]]);
  gsl_multifit_nlinear_parameters fp = gsl_multifit_nlinear_default_parameters();
  fp.trs = gsl_multifit_nlinear_trs_lm;
  fp.scale = gsl_multifit_nlinear_scale_more;
  fp.solver = par.solver == WB_FIT_SOLVER_CHOLESKY ? gsl_multifit_nlinear_solver_cholesky
                                                   : gsl_multifit_nlinear_solver_qr;
  gsl_multifit_nlinear_fdf fdf = {.f = gsl_f, .df = gsl_df, .fvv = NULL,
                                  .n = (size_t)u.m, .p = (size_t)u.nf, .params = &u};
  gsl_multifit_nlinear_workspace *ws =
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &fp, (size_t)u.m, (size_t)u.nf);
  gsl_set_error_handler_off();
  int info = 0;
  const double t0 = bench_now(), c0 = bench_cpu_now();
  int st = gsl_multifit_nlinear_init(xs, &fdf, ws);
  /* the driver's loop (iterate, then test with xtol 1e-10), stopping also
   * once the cost is within 1e-6 of target_cost when that is > 0 */
  int reached = 0;
  for (int it = 0; st == GSL_SUCCESS && it < max_iter; it++) {
    st = gsl_multifit_nlinear_iterate(ws);
    if (st == GSL_ENOPROG && it > 0) { /* no further progress: as the driver */
      st = GSL_SUCCESS;
      break;
    }
    if (st != GSL_SUCCESS) break;
    if (target_cost > 0.0) {
      if (gsl_cost(ws) <= target_cost * (1.0 + 1e-6)) {
        reached = 1;
        break;
      }
    }
    st = gsl_multifit_nlinear_test(1e-10, 0.0, 0.0, &info, ws);
    if (st == GSL_SUCCESS && info) break;
    if (st == GSL_CONTINUE) st = GSL_SUCCESS;
    if (it + 1 == max_iter) st = GSL_EMAXITER;
  }
  res.seconds = bench_now() - t0;
  res.cpu = bench_cpu_now() - c0;
  if (st != GSL_SUCCESS) fprintf(stderr, "bench_fit: gsl: %s\n", gsl_strerror(st));
  res.ok = st == GSL_SUCCESS && (info || reached);
  res.iterations = (int)gsl_multifit_nlinear_niter(ws);
  res.fevals = (int)fdf.nevalf;
  res.jevals = (int)fdf.nevaldf;
  res.cost = gsl_cost(ws);
  gsl_multifit_nlinear_free(ws);
  gsl_vector_free(xs);
  free(u.idx);
  free(u.x);
  free(u.r);
  free(u.J);
  wb_fit_free(u.w);
  return res;
}

static fit_result run_gsl(const wb_fit_problem *p, wb_fit_params par, const double *x0,
                          int max_iter, wb_context *ctx) {
  return run_gsl_to(p, par, x0, max_iter, 0.0, ctx);
}
#endif

/* The cost ‖r‖² of the plain formulation at x (nb + ng). */
static double plain_cost(const wb_fit_problem *p, wb_fit_params par, const double *x,
                         wb_context *ctx) {
  par.method = WB_FIT_LM;
  wb_fit *w = wb_fit_alloc(p, &par, ctx);
  const int m = w ? wb_fit_residual_count(w) : 0;
  double *r = malloc(sizeof(double) * (size_t)(m > 0 ? m : 1)), c = NAN;
  if (w && r && wb_fit_residual_jacobian(w, x, r, NULL, 0, ctx) == WB_OK) {
    c = 0.0;
    for (int i = 0; i < m; i++) c += r[i] * r[i];
  }
  wb_context_clear(ctx);
  free(r);
  wb_fit_free(w);
  return c;
}

/* Everything main sets up, freed. */
static void free_setup(wb_fit_problem *p, wb_qsm *q, wb_wing *wing, wb_model *m, double *x_true,
                       double *x_lit, wb_context *ctx) {
  wb_fit_problem_destroy(p);
  wb_qsm_destroy(q);
  wb_wing_destroy(wing);
  wb_model_destroy(m);
  free(x_true);
  free(x_lit);
  wb_context_destroy(ctx);
}

int main(int argc, char **argv) {
  const int quick = getenv("WB_BENCH_QUICK") != NULL;
  int repeats = 1, beats = quick ? 200 : 1200, max_iter = quick ? 300 : 5000;
  int lm_iter = 100;
#ifdef WB_HAVE_GSL
  const int warm_iter = quick ? 300 : 3000; /* GSL's budget from the planted start */
#endif
  double lambda = 0.0;
  int block_rows = 0, memory = 0, coarse = -1, memory_lm = 0;
  for (int a = 1; a < argc; a++) {
    if (!strcmp(argv[a], "--wingbeats") && a + 1 < argc) beats = atoi(argv[++a]);
    else if (!strcmp(argv[a], "--block-rows") && a + 1 < argc) block_rows = atoi(argv[++a]);
    else if (!strcmp(argv[a], "--memory")) memory = 1;
    else if (!strcmp(argv[a], "--method") && a + 1 < argc) memory_lm = !strcmp(argv[++a], "lm");
    else if (!strcmp(argv[a], "--coarse") && a + 1 < argc) coarse = atoi(argv[++a]);
    else if (!strcmp(argv[a], "--max-iterations") && a + 1 < argc) max_iter = atoi(argv[++a]);
    else if (!strcmp(argv[a], "--lm-max-iterations") && a + 1 < argc) lm_iter = atoi(argv[++a]);
    else if (!strcmp(argv[a], "--lambda") && a + 1 < argc) lambda = atof(argv[++a]);
    else if (argv[a][0] != '-') repeats = atoi(argv[a]);
    else {
      fprintf(stderr, "usage: bench_fit [repeats] [--wingbeats N] [--max-iterations K] "
                      "[--lm-max-iterations K] [--lambda X] [--block-rows N] [--memory "
                      "[--method lm]] [--coarse K]\n");
      return 2;
    }
  }
  repeats = quick ? 1 : repeats < 1 ? 1 : repeats > 3 ? 3 : repeats;
  if (beats < 1 || max_iter < 1 || lm_iter < 1) {
    fprintf(stderr, "bench_fit: wingbeats and iterations must be positive\n");
    return 2;
  }
  wb_context *ctx = wb_context_create(1);
  wb_model *m = NULL;
  if (wb_model_read("embedded:models/data_driven.ini", &m, ctx) != WB_OK ||
      wb_model_read_coefficients(m, "embedded:coefficients/data-driven-literature.ini", ctx) !=
          WB_OK) {
    fprintf(stderr, "bench_fit: %s\n", wb_context_message(ctx));
    return 1;
  }
  const int nb = wb_model_beta_count(m), ng = wb_model_gamma_count(m), nx = nb + ng;
  double *x_true = malloc(sizeof(double) * (size_t)nx), *x_lit = malloc(sizeof(double) * (size_t)nx);
  memcpy(x_lit, wb_model_beta(m), sizeof(double) * (size_t)nb);
  memcpy(x_lit + nb, wb_model_gamma(m), sizeof(double) * (size_t)ng);
  for (int j = 0; j < nb; j++)
    x_true[j] = strcmp(wb_model_beta_name(m, j), "b0") == 0 ? 1e-3
                : x_lit[j] != 0.0                          ? x_lit[j] * urand(ctx, 0.7, 1.3)
                                                           : urand(ctx, -1.0, 1.0);
  for (int g = 0; g < ng / 2; g++) {
    double g2 = urand(ctx, 0.2, 0.6);
    x_true[nb + 2 * g + 1] = g2;
    x_true[nb + 2 * g] = urand(ctx, -0.6, 0.6) / pow(6000.0, g2);
  }
  wb_wing *wing = wb_wing_create_elliptic(0.05, 0.018, 0.25, 0.004, NULL);
  wb_qsm *q = wb_qsm_create(m, wing, 1.225, 1.5e-5, STEPS, ctx);
  if (!q || wb_model_set_beta(wb_qsm_model(q), x_true, ctx) != WB_OK ||
      wb_model_set_gamma(wb_qsm_model(q), x_true + nb, ctx) != WB_OK) {
    fprintf(stderr, "bench_fit: %s\n", wb_context_message(ctx));
    return 1;
  }
  wb_fit_problem *p = wb_fit_problem_create(m, ctx);
  double y[STEPS];
  double t0 = bench_now();
  for (int b = 0; b < beats; b++) {
    wb_kinematics *k = random_kinematics(ctx, 25.0);
    if (!k || wb_qsm_eval(q, k, NULL, b / 25.0, STEPS, NULL, ctx) != WB_OK) {
      fprintf(stderr, "bench_fit: %s\n", wb_context_message(ctx));
      return 1;
    }
    const double *Fz = wb_qsm_output(q, WB_RIGHT)->Fz;
    double rms = 0.0;
    for (int i = 0; i < STEPS; i++) rms += Fz[i] * Fz[i];
    rms = sqrt(rms / STEPS);
    for (int i = 0; i < STEPS; i++) y[i] = Fz[i] + 0.02 * rms * wb_rand_normal(ctx);
    if (wb_fit_problem_add_qsm(p, q, WB_RIGHT, y, 1.0, 0, b, ctx) != WB_OK) return 1;
    wb_kinematics_destroy(k);
  }
  bench_report("fit_setup_eval_s", bench_now() - t0, "s", 1, 0.0);
  bench_report("fit_samples", wb_fit_problem_sample_count(p), "samples", 1, 0.0);
  bench_report("fit_parameters", nx, "coefficients", 1, 0.0);

  /* variable projection; plain LM with both solvers, each beside GSL's LM
   * on the same residuals from the same start */
  wb_fit_params par;
  wb_fit_params_default(&par);
  par.method = WB_FIT_VARPRO;
  par.lambda = lambda;
  par.blas_threads = -1; /* as wingbeat fit */
  par.block_rows = block_rows;
  if (coarse >= 0) par.coarse = coarse;
  if (memory) {
    /* one VarPro fit only (--method lm: one plain LM fit, QR solver, of
     * --lm-max-iterations): the peak resident memory (the process's, read
     * by getrusage) after the setup and after the fit; bytes per sample
     * from two sizes' difference (README) */
    if (memory_lm) par.method = WB_FIT_LM;
    const char *name = memory_lm ? "fit_lm" : "fit_varpro";
    const double rss0 = bench_peak_rss_bytes();
    fit_result mv = run_ours(p, par, x_lit, memory_lm ? lm_iter : max_iter, ctx);
    const double rss1 = bench_peak_rss_bytes();
    const int n = wb_fit_problem_sample_count(p);
    report(name, NULL, mv, 1, 0.0, mv.cost);
    bench_report(memory_lm ? "fit_lm_cost" : "fit_varpro_cost", mv.cost, "N^2", 1, 0.0);
    bench_report("fit_block_rows", block_rows, "rows", 1, 0.0);
    bench_report("fit_peak_rss_setup_bytes", rss0, "bytes", 1, 0.0);
    bench_report("fit_peak_rss_bytes", rss1, "bytes", 1, 0.0);
    bench_report("fit_peak_rss_fit_bytes_per_sample", (rss1 - rss0) / n, "bytes", 1, 0.0);
    free_setup(p, q, wing, m, x_true, x_lit, ctx);
    return mv.ok ? 0 : 1;
  }
  double spread = 0.0;
  fit_result v = repeat_fit(run_ours, p, par, x_lit, max_iter, repeats, &spread, ctx);
  report("fit_varpro", NULL, v, repeats, spread, v.cost);
  bench_report("fit_varpro_cost", v.cost, "N^2", 1, 0.0);
  double reach_s = 0.0;
  int reach_it = history_reach(v.cost, &reach_s);
  bench_report("fit_varpro_iterations_to_1e-6", reach_it, "iterations", 1, 0.0);
  bench_report("fit_varpro_time_to_1e-6_s", reach_s, "s", 1, 0.0);
  /* the planted coefficients: their cost (noise makes it a little above
   * the optimum), and VarPro started there -- the fit's landscape in γ has
   * several local minima (fit.h), so the basin reached from the literature
   * start need not be the one around the truth */
  const double cost_truth = plain_cost(p, par, x_true, ctx);
  bench_report("fit_cost_at_truth_over_varpro", cost_truth / v.cost, "1", 1, 0.0);
  fit_result vt = run_ours(p, par, x_true, max_iter, ctx);
  report("fit_varpro_warm", NULL, vt, 1, 0.0, v.cost);
  reach_it = history_reach(vt.cost, &reach_s);
  bench_report("fit_varpro_warm_iterations_to_1e-6", reach_it, "iterations", 1, 0.0);
  bench_report("fit_varpro_warm_time_to_1e-6_s", reach_s, "s", 1, 0.0);
  /* from the literature start again, with BENCH_STARTS starts of γ2
   * (wb_fit_run_multistart): the lowest cost over the warm optimum's */
  {
    double costs[WB_FIT_MAX_STARTS];
    int best = -1, inf = 0;
    const double ts = bench_now();
    wb_fit *ms = wb_fit_run_multistart(p, &par, x_lit, BENCH_STARTS, max_iter, 0, 0, 1e-12,
                                       &inf, &best, costs, ctx);
    const double secs = bench_now() - ts;
    if (!ms) {
      fprintf(stderr, "bench_fit: multistart: %s\n", wb_context_message(ctx));
      wb_context_clear(ctx);
    }
    bench_report("fit_varpro_multistart_converged", ms != NULL, "bool", 1, 0.0);
    bench_report("fit_varpro_multistart_time_s", secs, "s", 1, 0.0);
    bench_report("fit_varpro_multistart_kept_start", best, "index", 1, 0.0);
    bench_report("fit_varpro_multistart_cost_over_warm", ms ? wb_fit_cost(ms) / vt.cost : NAN,
                 "1", 1, 0.0);
    for (int k = 0; k < BENCH_STARTS; k++) {
      char name[96];
      snprintf(name, sizeof name, "fit_varpro_start%d_cost_over_warm", k);
      bench_report(name, costs[k] / vt.cost, "1", 1, 0.0);
    }
    wb_fit_free(ms);
  }
  for (int solver = 0; solver < 2; solver++) {
    par.method = WB_FIT_LM;
    par.solver = solver ? WB_FIT_SOLVER_CHOLESKY : WB_FIT_SOLVER_QR;
    const char *prefix = solver ? "fit_lm_cholesky" : "fit_lm_qr";
    fit_result l = repeat_fit(run_ours, p, par, x_lit, lm_iter, 1, &spread, ctx);
    report(prefix, NULL, l, 1, spread, v.cost);
#ifdef WB_HAVE_GSL
    char name[128];
    if (!solver) {
      /* GSL's QR solver (QR with column pivoting in its own Householder
       * loops, no BLAS) takes seconds per iteration at this size: time per
       * iteration over GSL_QR_ITERATIONS only */
      fit_result g = run_gsl(p, par, x_lit, GSL_QR_ITERATIONS, ctx);
      snprintf(name, sizeof name, "%s_time_per_iteration_ms@gsl", prefix);
      bench_report(name, 1e3 * g.seconds / (g.iterations > 0 ? g.iterations : 1), "ms", 1, 0.0);
      continue;
    }
    fit_result g = repeat_fit(run_gsl, p, par, x_lit, lm_iter, 1, &spread, ctx);
    report(prefix, "gsl", g, 1, spread, v.cost);
    snprintf(name, sizeof name, "agreement.%s_gsl_cost_relative_difference", prefix);
    bench_report(name, (g.cost - l.cost) / l.cost, "1", 1, 0.0);
    /* the optimum itself: GSL started at our VarPro optimum (signed:
     * negative when GSL finds a lower cost there) */
    g = run_gsl(p, par, v.x, lm_iter, ctx);
    bench_report("agreement.fit_gsl_from_varpro_optimum_cost_relative_difference",
                 (g.cost - v.cost) / v.cost, "1", 1, 0.0);
    bench_report("fit_gsl_from_varpro_optimum_iterations", g.iterations, "iterations", 1, 0.0);
    /* both from the planted coefficients, to convergence: the same basin */
    g = run_gsl_to(p, par, x_true, warm_iter, vt.cost, ctx);
    if (g.ok) {
      bench_report("fit_varpro_warm_iterations_to_1e-6@gsl", g.iterations, "iterations", 1, 0.0);
      bench_report("fit_varpro_warm_time_to_1e-6_s@gsl", g.seconds, "s", 1, 0.0);
    } else {
      printf("skipped: fit_varpro_warm_time_to_1e-6_s@gsl: GSL's cost was not within 1e-6 of "
             "our warm optimum after %d iterations\n", g.iterations);
    }
    bench_report("fit_varpro_warm_time_per_iteration_ms@gsl",
                 1e3 * g.seconds / (g.iterations > 0 ? g.iterations : 1), "ms", 1, 0.0);
    bench_report("agreement.fit_varpro_warm_gsl_cost_relative_difference",
                 (g.cost - vt.cost) / vt.cost, "1", 1, 0.0);
#else
    printf("skipped: %s_*@gsl: GSL (libgsl-dev) was not found when the benchmarks were configured\n",
           prefix);
#endif
  }
  bench_report("fit_peak_rss_mb", bench_peak_rss_mb(), "MB", 1, 0.0);
  free_setup(p, q, wing, m, x_true, x_lit, ctx);
  return 0;
}
