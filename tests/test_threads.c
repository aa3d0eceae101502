/* Thread safety as status.h states it: evaluations, derivatives, a fit, a
 * discovery and optimizations (NLopt SLSQP and the stochastic ISRES, Ipopt)
 * run at once in several threads, each with its own context and objects,
 * give the serial results to the last bit; and the library leaves
 * OpenBLAS's process-wide thread count alone unless asked (fit.h,
 * discover.h blas_threads).
 *
 * The regular build checks the bits; the ThreadSanitizer build (.ci/tsan)
 * runs this same program to find data races. Its ctest environment sets
 * OPENBLAS_NUM_THREADS=1: OpenBLAS's results depend on its thread count
 * (fit.h), and its own thread pool synchronizes in uninstrumented code that
 * TSan reports as races, so the one test that needs two OpenBLAS threads is
 * skipped under TSan. */
#define _GNU_SOURCE /* dlsym(RTLD_NEXT): the OpenBLAS seam below */
#include <dlfcn.h>
#include <pthread.h>

#include "test_util.h"

#include "wingbeat/discover.h"
#include "wingbeat/fit.h"
#include "wingbeat/optimize.h"
#include "wingbeat/sweep.h"

#if defined(__SANITIZE_THREAD__)
#define WB_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define WB_TSAN 1
#endif
#endif

/* ---- OpenBLAS seam: counts the library's calls, then passes them on ---- */

int openblas_get_num_threads(void);
void openblas_set_num_threads(int n);

static int blas_set_calls;

void openblas_set_num_threads(int n) {
  void *sym = dlsym(RTLD_NEXT, "openblas_set_num_threads");
  if (!sym) abort();
  void (*real)(int);
  memcpy(&real, &sym, sizeof real);
  blas_set_calls++;
  real(n);
}

/* ---- one thread's work ---------------------------------------------------- */

enum { STEPS = 32, MAX_NP = 64, MAX_X = 128, MAX_VARS = 16, FIT_BEATS = 3, CANDIDATES = 60,
       KEEP = 20, THREADS = 3 };

#define PROBLEM WB_SOURCE_DIR "/problems/hawkmoth-hover-min-power.ini"

typedef struct opt_out {
  int status;
  long evaluations;
  double objective, x[MAX_VARS];
} opt_out;

typedef struct result {
  wb_status st;
  char msg[256];
  double area, r2_hat;                 /* the beta wing read from the insect file */
  double Fz[2][STEPS], Fg[2][3 * STEPS], P[2][STEPS];
  wb_qsm_summary sum;
  double dFz[2][STEPS * MAX_NP], dsum[WB_QSM_FIGURE_COUNT * MAX_NP];
  double fit_x[MAX_X], fit_cost;
  int fit_info;
  int survivor[KEEP];
  double importance[KEEP];
  opt_out opt[3];                      /* SLSQP, ISRES, Ipopt */
} result;

static wb_status fail_with(result *r, wb_status st, const char *what, wb_context *ctx) {
  if (st != WB_OK && r->st == WB_OK) {
    r->st = st;
    snprintf(r->msg, sizeof r->msg, "%s: %s", what, ctx ? wb_context_message(ctx) : "");
  }
  return st;
}

/* Fit data: the data-driven model's own F_z (synthetic-truth coefficients)
 * on FIT_BEATS variants of the start kinematics; the fit starts from the
 * literature coefficients. */
static wb_status fit_part(result *r, wb_qsm *q, wb_model *m, const wb_problem_spec *s,
                          const wb_fit_params *par, wb_context *ctx) {
  wb_fit_problem *p = wb_fit_problem_create(m, ctx);
  wb_kinematics *k = wb_kinematics_copy(s->start);
  wb_model *lit = NULL;
  wb_fit *w = NULL;
  wb_status st = p && k ? WB_OK : WB_ERR_NOMEM;
  double prm[MAX_NP];
  if (st == WB_OK && wb_kinematics_param_count(k) > MAX_NP) st = WB_ERR_SIZE;
  if (st == WB_OK) wb_kinematics_get_params(k, prm);
  const int ja = wb_kinematics_param_index(k, "right.feathering.amplitude");
  for (int b = 0; st == WB_OK && b < FIT_BEATS; b++) {
    if (ja >= 0) prm[ja] += 0.05 * b;
    st = wb_kinematics_set_params(k, prm, ctx);
    if (st == WB_OK) st = wb_qsm_eval(q, k, s->insect->hinge, 0.0, STEPS, NULL, ctx);
    for (int side = 0; st == WB_OK && side < 2; side++)
      st = wb_fit_problem_add_qsm(p, q, (wb_side)side, wb_qsm_output(q, (wb_side)side)->Fz,
                                  1.0, 0, b, ctx);
  }
  if (st == WB_OK)
    st = wb_model_read(WB_SOURCE_DIR "/data/models/data_driven.ini", &lit, ctx);
  if (st == WB_OK)
    st = wb_model_read_coefficients(
        lit, WB_SOURCE_DIR "/data/coefficients/data-driven-literature.ini", ctx);
  if (st == WB_OK && !(w = wb_fit_alloc(p, par, ctx))) st = WB_ERR_NOMEM;
  double x0[MAX_X];
  const int nb = wb_model_beta_count(lit), ng = wb_model_gamma_count(lit);
  if (st == WB_OK) {
    memcpy(x0, wb_model_beta(lit), sizeof(double) * (size_t)nb);
    memcpy(x0 + nb, wb_model_gamma(lit), sizeof(double) * (size_t)ng);
    wb_status fs = wb_fit_run(w, x0, 15, 0, 0, 0, NULL, NULL, &r->fit_info, ctx);
    if (fs != WB_OK && fs != WB_ERR_NOT_CONVERGED) st = fs;
  }
  if (st == WB_OK) {
    memcpy(r->fit_x, wb_fit_x(w), sizeof(double) * (size_t)(nb + ng));
    r->fit_cost = wb_fit_cost(w);
  }
  wb_fit_free(w);
  wb_model_destroy(lit);
  wb_kinematics_destroy(k);
  wb_fit_problem_destroy(p);
  return fail_with(r, st, "fit", ctx);
}

/* Discovery on the QSM's own F_z of the start kinematics: a spread subset
 * of the candidate library, KEEP survivors. */
static wb_status discover_part(result *r, wb_qsm *q, wb_model *m, const wb_problem_spec *s,
                               int blas_threads, wb_context *ctx) {
  wb_candidates *all = wb_candidates_create(WB_CAND_DEFAULT, ctx);
  wb_candidates *c = all ? wb_candidates_spread(all, CANDIDATES, ctx) : NULL;
  wb_discover_data *d = wb_discover_data_create(m, wb_qsm_points(q)->tc, ctx);
  wb_discover *w = NULL;
  wb_discover_result res;
  memset(&res, 0, sizeof res);
  wb_status st = c && d ? WB_OK : WB_ERR_NOMEM;
  for (int side = 0; st == WB_OK && side < 2; side++)
    st = wb_discover_data_add_qsm(d, q, s->start, s->insect->hinge, (wb_side)side, 0.0, STEPS,
                                  NULL, side, ctx);
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.keep = KEEP;
  o.groups = 2;
  o.blas_threads = blas_threads;
  if (st == WB_OK && !(w = wb_discover_create(c, d, &o, ctx))) st = WB_ERR_NOMEM;
  if (st == WB_OK) st = wb_discover_run(w, 1, &res, ctx);
  for (int i = 0; st == WB_OK && i < res.count && i < KEEP; i++) {
    r->survivor[i] = res.survivor[i];
    r->importance[i] = res.importance[i];
  }
  wb_discover_result_free(&res);
  wb_discover_destroy(w);
  wb_discover_data_destroy(d);
  wb_candidates_destroy(c);
  wb_candidates_destroy(all);
  return fail_with(r, st, "discover", ctx);
}

static wb_status optimize_part(opt_out *out, const wb_problem_spec *s, wb_backend b,
                               long max_evaluations, result *r, wb_context *ctx) {
  wb_problem *p = wb_problem_from_spec_qsm(s, NULL, ctx);
  if (!p) return fail_with(r, WB_ERR_NOMEM, "problem", ctx);
  wb_optimize_options o;
  wb_optimize_options_default(&o);
  o.backend = b;
  o.max_evaluations = max_evaluations;
  o.seed = 5;
  wb_optimize_result res;
  wb_status st = wb_optimize(p, &o, out->x, &res, ctx);
  /* an evaluation budget that ends the solve is an outcome to compare */
  if (st == WB_ERR_NOT_CONVERGED) st = WB_OK;
  out->status = res.status;
  out->evaluations = res.evaluations;
  out->objective = res.objective;
  wb_problem_destroy(p);
  return fail_with(r, st, wb_backend_name(b), ctx);
}

static void work(result *r) {
  memset(r, 0, sizeof *r);
  wb_context *ctx = wb_context_create(7);
  wb_problem_spec *s = NULL;
  wb_model *m = NULL;
  wb_qsm *q = NULL;
  /* the insect file's beta wing (wb_wing_create_beta) */
  wb_status st = wb_problem_spec_read(PROBLEM, &s, ctx);
  if (st == WB_OK) {
    s->steps = STEPS;
    const wb_wing_integrals *I = wb_wing_integrals_of(s->insect->wing);
    r->area = I->S_w;
    r->r2_hat = I->r2_hat;
    st = wb_model_read(WB_SOURCE_DIR "/data/models/data_driven.ini", &m, ctx);
  }
  if (st == WB_OK)
    st = wb_model_read_coefficients(m, WB_SOURCE_DIR "/data/coefficients/synthetic-truth.ini",
                                    ctx);
  if (st == WB_OK) {
    q = wb_qsm_create(m, s->insect->wing, s->insect->density, s->insect->viscosity, STEPS, ctx);
    if (!q) st = WB_ERR_NOMEM;
  }
  /* values, then every kinematic derivative (Wagner terms on) */
  if (st == WB_OK) st = wb_qsm_eval(q, s->start, s->insect->hinge, 0.0, STEPS, &r->sum, ctx);
  for (int side = 0; st == WB_OK && side < 2; side++) {
    const wb_qsm_wing_output *o = wb_qsm_output(q, (wb_side)side);
    memcpy(r->Fz[side], o->Fz, sizeof r->Fz[side]);
    memcpy(r->Fg[side], o->F_global, sizeof r->Fg[side]);
    memcpy(r->P[side], o->power, sizeof r->P[side]);
  }
  const int np = s ? wb_kinematics_param_count(s->start) : 0;
  if (st == WB_OK && np > MAX_NP) st = WB_ERR_SIZE;
  if (st == WB_OK)
    st = wb_qsm_eval_derivatives(q, s->start, s->insect->hinge, 0.0, STEPS, NULL, 0, NULL,
                                 r->dsum, ctx);
  for (int side = 0; st == WB_OK && side < 2; side++)
    memcpy(r->dFz[side], wb_qsm_output_derivatives(q, (wb_side)side)->dFz,
           sizeof(double) * STEPS * (size_t)np);
  fail_with(r, st, "evaluation", ctx);
  wb_fit_params par;
  wb_fit_params_default(&par);
  par.method = WB_FIT_VARPRO;
  if (r->st == WB_OK) fit_part(r, q, m, s, &par, ctx);
  if (r->st == WB_OK) discover_part(r, q, m, s, 0, ctx);
  if (r->st == WB_OK && s->variable_count > MAX_VARS) fail_with(r, WB_ERR_SIZE, "variables", ctx);
  /* NLopt's generator (ISRES) is thread-local in Debian's NLopt and seeded
   * before every solve; Ipopt solves take turns (optimize.h) */
  if (r->st == WB_OK) optimize_part(&r->opt[0], s, WB_BACKEND_SLSQP, 25, r, ctx);
  if (r->st == WB_OK) optimize_part(&r->opt[1], s, WB_BACKEND_ISRES, 60, r, ctx);
  if (r->st == WB_OK) optimize_part(&r->opt[2], s, WB_BACKEND_IPOPT, 8, r, ctx);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_problem_spec_destroy(s);
  wb_context_destroy(ctx);
}

static void *work_thread(void *arg) {
  work(arg);
  return NULL;
}

static void assert_worked(const result *r) {
  if (r->st != WB_OK) fail_msg("%s (%s)", r->msg, wb_strerror(r->st));
}

/* The serial results, then THREADS threads at once: the same bits. */
static void test_concurrent_equals_serial(void **state) {
  (void)state;
  result *ref = malloc(sizeof *ref), *r = malloc(THREADS * sizeof *r);
  assert_true(ref && r);
  work(ref);
  assert_worked(ref);
  /* the work did something */
  assert_true(ref->sum.lift > 0.0 && ref->area > 0.0);
  assert_true(ref->fit_cost >= 0.0 && ref->fit_x[0] != 0.0);
  assert_true(ref->importance[0] > 0.0);
  for (int i = 0; i < 3; i++) assert_true(ref->opt[i].evaluations > 0);
  pthread_t th[THREADS];
  for (int i = 0; i < THREADS; i++)
    assert_int_equal(pthread_create(&th[i], NULL, work_thread, &r[i]), 0);
  for (int i = 0; i < THREADS; i++) assert_int_equal(pthread_join(th[i], NULL), 0);
  for (int i = 0; i < THREADS; i++) {
    assert_worked(&r[i]);
    assert_memory_equal(&r[i], ref, sizeof *ref);
  }
  printf("# %d threads = serial: lift %.6g N, fit cost %.6g (%s), top candidate %d, "
         "SLSQP %.6g W (%ld evaluations), ISRES %.6g W, Ipopt %.6g W\n",
         THREADS, ref->sum.lift, ref->fit_cost, wb_fit_info_name(ref->fit_info),
         ref->survivor[0], ref->opt[0].objective, ref->opt[0].evaluations,
         ref->opt[1].objective, ref->opt[2].objective);
  free(ref);
  free(r);
}

/* ---- one record evaluated by several threads -------------------------------- */

enum { REC_ROWS = 600, REC_STEPS = 200, REC_EVALS = 6 };

typedef struct record_job {
  const wb_record *r;
  wb_status st;
  double Fz[REC_EVALS][2][REC_STEPS], lift[REC_EVALS];
} record_job;

/* Rows that begin and end inside the memo's blocks, three hinges (one more
 * than a record keeps memos for), each twice. */
static void record_work(record_job *j) {
  wb_context *ctx = wb_context_create(3);
  wb_insect *ins = NULL;
  wb_model *m = NULL;
  wb_qsm *q = NULL;
  j->st = wb_insect_read("embedded:hawkmoth/insect.ini", &ins, ctx);
  if (j->st == WB_OK) j->st = wb_model_read("embedded:models/data_driven.ini", &m, ctx);
  if (j->st == WB_OK)
    j->st = wb_model_read_coefficients(m, "embedded:coefficients/data-driven-literature.ini", ctx);
  if (j->st == WB_OK && !(q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity,
                                            REC_STEPS, ctx)))
    j->st = WB_ERR_NOMEM;
  const double hinge[3][3] = {{0, 0, 0}, {-0.002, 0.004, 0.001}, {0.001, 0.0, -0.002}};
  for (int e = 0; e < REC_EVALS && j->st == WB_OK; e++) {
    wb_qsm_summary sum;
    j->st = wb_qsm_eval_record(q, j->r, 50 + 70 * (size_t)(e % 3), REC_STEPS, hinge[e / 2],
                               &sum, ctx);
    for (int side = 0; j->st == WB_OK && side < 2; side++)
      memcpy(j->Fz[e][side], wb_qsm_output(q, (wb_side)side)->Fz, sizeof j->Fz[e][side]);
    j->lift[e] = sum.lift;
  }
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
}

static void *record_thread(void *arg) {
  record_work(arg);
  return NULL;
}

/* Threads evaluating one const record at once share the wing states it
 * keeps (qsm/wst_record.c: built by whichever thread needs a block first):
 * the serial results on a copy of it, to the last bit. */
static void test_shared_record_equals_serial(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(3);
  wb_kinematics *k = NULL;
  assert_int_equal(wb_kinematics_read("embedded:hawkmoth/hover.ini", &k, ctx), WB_OK);
  wb_record *r = wb_record_create(REC_ROWS, ctx);
  assert_non_null(r);
  const double f = wb_kinematics_frequency(k);
  char fbuf[32];
  snprintf(fbuf, sizeof fbuf, "%.17g", f);
  assert_int_equal(wb_record_set_meta(r, WB_META_FREQUENCY, fbuf, ctx), WB_OK);
  static const char *const cols[] = {WB_COL_T, WB_COL_RIGHT_POS, WB_COL_RIGHT_ELE,
                                     WB_COL_RIGHT_FEA, WB_COL_PITCH};
  for (int c = 0; c < 5; c++) assert_int_equal(wb_record_add_column(r, cols[c], NULL, NULL, ctx), WB_OK);
  for (size_t i = 0; i < REC_ROWS; i++) {
    double t = (double)i / (200.0 * f), p[WB_POSE_N];
    wb_kinematics_pose(k, WB_RIGHT, t, p, NULL);
    const double v[5] = {t, p[WB_POSE_POS], p[WB_POSE_ELE], p[WB_POSE_FEA], 0.2 + 0.1 * t};
    for (int c = 0; c < 5; c++) wb_record_column_data(r, c)[i] = v[c];
  }
  wb_record *copy = wb_record_copy(r, ctx);
  assert_non_null(copy);
  record_job *ref = calloc(1, sizeof *ref), *jobs = calloc(THREADS, sizeof *jobs);
  assert_true(ref && jobs);
  ref->r = copy;
  record_work(ref);
  assert_int_equal(ref->st, WB_OK);
  assert_true(ref->lift[0] > 0.0);
  pthread_t th[THREADS];
  for (int i = 0; i < THREADS; i++) {
    jobs[i].r = r;
    assert_int_equal(pthread_create(&th[i], NULL, record_thread, &jobs[i]), 0);
  }
  for (int i = 0; i < THREADS; i++) assert_int_equal(pthread_join(th[i], NULL), 0);
  for (int i = 0; i < THREADS; i++) {
    assert_int_equal(jobs[i].st, WB_OK);
    assert_memory_equal(jobs[i].Fz, ref->Fz, sizeof ref->Fz);
    assert_memory_equal(jobs[i].lift, ref->lift, sizeof ref->lift);
  }
  free(ref);
  free(jobs);
  wb_record_destroy(copy);
  wb_record_destroy(r);
  wb_kinematics_destroy(k);
  wb_context_destroy(ctx);
}

/* wb_fit_* and wb_discover_* leave OpenBLAS's process-wide thread count
 * alone by default and change it only when asked. */
static void test_blas_threads_left_alone(void **state) {
  (void)state;
#ifdef WB_TSAN
  skip(); /* two OpenBLAS threads: reports from its pool (top) */
#endif
  const int orig = openblas_get_num_threads();
  openblas_set_num_threads(2);
  wb_context *ctx = wb_context_create(7);
  wb_problem_spec *s = NULL;
  wb_model *m = NULL;
  assert_int_equal(wb_problem_spec_read(PROBLEM, &s, ctx), WB_OK);
  assert_int_equal(wb_model_read(WB_SOURCE_DIR "/data/models/data_driven.ini", &m, ctx), WB_OK);
  assert_int_equal(wb_model_read_coefficients(
                       m, WB_SOURCE_DIR "/data/coefficients/synthetic-truth.ini", ctx),
                   WB_OK);
  wb_qsm *q =
      wb_qsm_create(m, s->insect->wing, s->insect->density, s->insect->viscosity, STEPS, ctx);
  assert_non_null(q);
  result *r = calloc(4, sizeof *r);
  assert_non_null(r);
  const int want[4] = {0, 1, 0, -1}; /* fit, fit, discovery, discovery */
  for (int c = 0; c < 4; c++) {
    blas_set_calls = 0;
    if (c < 2) {
      wb_fit_params par;
      wb_fit_params_default(&par);
      assert_int_equal(par.blas_threads, 0);
      par.method = WB_FIT_VARPRO;
      par.blas_threads = want[c];
      if (fit_part(&r[c], q, m, s, &par, ctx) != WB_OK) fail_msg("%s", r[c].msg);
    } else {
      if (discover_part(&r[c], q, m, s, want[c], ctx) != WB_OK) fail_msg("%s", r[c].msg);
    }
    if (want[c] == 0)
      assert_int_equal(blas_set_calls, 0);
    else
      assert_true(blas_set_calls > 0); /* set, and restored */
    assert_int_equal(openblas_get_num_threads(), 2);
  }
  wb_discover_options o;
  wb_discover_options_default(&o);
  assert_int_equal(o.blas_threads, 0);
  /* OpenBLAS splits its reductions by thread count: the same fit to
   * rounding, not to the bit (fit.h) */
  double dx = 0.0;
  for (int i = 0; i < MAX_X; i++)
    dx = fmax(dx, fabs(r[0].fit_x[i] - r[1].fit_x[i]) / fmax(fabs(r[1].fit_x[i]), 1e-300));
  printf("# OpenBLAS 2 threads vs 1: fit coefficients differ by %.3g relative, cost %.17g vs "
         "%.17g\n", dx, r[0].fit_cost, r[1].fit_cost);
  assert_true(dx < 1e-6);
  /* bad values */
  wb_fit_params par;
  wb_fit_params_default(&par);
  par.blas_threads = -2;
  wb_fit_problem *p = wb_fit_problem_create(m, ctx);
  assert_int_equal(wb_qsm_eval(q, s->start, s->insect->hinge, 0.0, STEPS, NULL, ctx), WB_OK);
  assert_int_equal(wb_fit_problem_add_qsm(p, q, WB_RIGHT, wb_qsm_output(q, WB_RIGHT)->Fz, 1.0,
                                          0, 0, ctx),
                   WB_OK);
  assert_null(wb_fit_alloc(p, &par, ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_DOMAIN);
  wb_fit_problem_destroy(p);
  free(r);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_problem_spec_destroy(s);
  wb_context_destroy(ctx);
  openblas_set_num_threads(orig);
}

/* ---- a sweep on threads -------------------------------------------------------- */

/* The CSV of `spec` run on `jobs` threads, without the last column
 * (time_s) of each row; malloc'd. */
static char *sweep_rows(const char *spec, int jobs) {
  wb_context *ctx = wb_context_create(0);
  wb_sweep *s = NULL;
  wb_sweep_writer *w = NULL;
  char csv[64];
  snprintf(csv, sizeof csv, "%s-%d.csv", spec, jobs);
  if (wb_sweep_read(spec, &s, ctx) != WB_OK || wb_sweep_writer_open(s, csv, &w, ctx) != WB_OK ||
      wb_sweep_run(s, w, jobs, NULL, NULL, ctx) != WB_OK || wb_sweep_writer_finish(w, ctx) != WB_OK)
    fail_msg("sweep on %d threads: %s", jobs, wb_context_message(ctx));
  wb_sweep_writer_destroy(w);
  wb_sweep_destroy(s);
  wb_context_destroy(ctx);
  FILE *f = fopen(csv, "r");
  assert_non_null(f);
  char *rows = calloc(1, 1 << 16), line[4096];
  size_t n = 0;
  while (fgets(line, sizeof line, f)) {
    char *last = strrchr(line, ',');
    if (line[0] != '#' && last) *last = '\0';
    n += (size_t)snprintf(rows + n, (1 << 16) - n, "%s\n", line);
  }
  fclose(f);
  remove(csv);
  return rows;
}

/* Points on three threads at once, each keeping its evaluator from point to
 * point, give the serial rows in the serial order (sweep.h). */
static void test_sweep_threads_equal_serial(void **state) {
  (void)state;
  char *spec = wb_write_temp("[sweep]\nproblem = robot-stroke\n"
                             "[parameter.kinematics.frequency]\nvalues = 16 20 24 28 30\n",
                             ".ini");
  assert_non_null(spec);
  char *serial = sweep_rows(spec, 1), *threads = sweep_rows(spec, 3);
  assert_string_equal(serial, threads);
  assert_non_null(strstr(serial, "\n4,30,ok,"));
  free(serial);
  free(threads);
  remove(spec);
  free(spec);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_concurrent_equals_serial),
      cmocka_unit_test(test_shared_record_equals_serial),
      cmocka_unit_test(test_sweep_threads_equal_serial),
      cmocka_unit_test(test_blas_threads_left_alone),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
