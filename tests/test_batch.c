/* Batch evaluation (wb_qsm_eval_batch, wb_qsm_eval_batch_derivatives): each
 * row equals wb_qsm_eval / wb_qsm_eval_derivatives of the same parameters,
 * bit for bit on the portable path and to 1e-14 relative on the SIMD paths
 * (every level this processor offers), for both models, mirrored and
 * two-wing flight; the environment variable WB_SIMD picks the first level
 * (ctest runs this test twice, once with WB_SIMD=off); errors. */
#include "test_fixtures.h"
#include "test_util.h"

#include <string.h>

#include "wingbeat/wingbeat.h"

enum { ROWS = 5, MAX_ROWS = 67, STEPS = 100, ND = 3 };

static const char *const LEVELS[3] = {"portable", "avx2", "avx512"};

/* Row r of the sweep: amplitude, feathering amplitude and frequency moved. */
static void sweep_rows(const wb_kinematics *k, double *P) {
  const int np = wb_kinematics_param_count(k);
  const int ia = wb_kinematics_param_index(k, "right.positional.amplitude");
  const int ifa = wb_kinematics_param_index(k, "right.feathering.amplitude");
  const int iff = wb_kinematics_param_index(k, "frequency");
  assert_true(ia >= 0 && ifa >= 0 && iff >= 0);
  for (int r = 0; r < ROWS; r++) {
    double *p = P + (size_t)r * (size_t)np;
    wb_kinematics_get_params(k, p);
    p[ia] *= 0.8 + 0.1 * r;
    p[ifa] *= 1.1 - 0.05 * r;
    p[iff] *= 1.0 + 0.02 * r;
  }
}

/* A uniform number in [0, 1) from the state x (a 64-bit LCG). */
static double uniform(unsigned long long *x) {
  *x = *x * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*x >> 11) / 9007199254740992.0;
}

/* K random rows: every parameter of k's own value scaled by 1 ± 20%
 * (shapes kept inside (0, 1)), phases set to ±0.3 rad at random. */
static void random_rows(const wb_kinematics *k, int K, unsigned long long seed, double *P) {
  const int np = wb_kinematics_param_count(k);
  for (int r = 0; r < K; r++) {
    double *p = P + (size_t)r * (size_t)np;
    wb_kinematics_get_params(k, p);
    for (int j = 0; j < np; j++) {
      char name[128];
      assert_non_null(wb_kinematics_param_name(k, j, name, sizeof name));
      const double u = uniform(&seed);
      if (strstr(name, "phase"))
        p[j] = 0.6 * u - 0.3;
      else if (strstr(name, "shape"))
        p[j] = 0.6 + 0.39 * u;
      else
        p[j] *= 0.8 + 0.4 * u;
    }
  }
}

/* |a − b| within tol of the figure's scale: the largest |value| over the
 * rows of the single path among the figures of its kind (the forces, the
 * moments or the powers: the thirds of a row, figure-major), at least 1e-3
 * of the largest of all (a figure that is the rounding noise of a
 * cancellation, the thrust or pitch moment of a hover, is measured against
 * what it cancels) and 1e-300; tol 0: the same bits. */
static void check_figures(const double *a, const double *b, int n, int stride, double tol) {
  double all = 1e-300;
  for (int i = 0; i < n * stride; i++) all = fmax(all, fabs(b[i]));
  for (int f = 0; f < stride; f++) {
    const int g0 = f * 3 / stride * stride / 3, g1 = (f * 3 / stride + 1) * stride / 3;
    double scale = 1e-3 * all;
    for (int r = 0; r < n; r++)
      for (int h = g0; h < g1; h++) scale = fmax(scale, fabs(b[r * stride + h]));
    for (int r = 0; r < n; r++) {
      const double x = a[r * stride + f], y = b[r * stride + f];
      if (tol == 0.0)
        assert_memory_equal(&x, &y, sizeof x);
      else
        assert_close(x, y, tol * scale, 0.0);
    }
  }
}

static void summary_figures(const wb_qsm_summary *s, double *out) {
  for (int f = 0; f < WB_QSM_FIGURE_COUNT; f++)
    out[f] = wb_qsm_summary_figure(s, (wb_qsm_figure)f);
}

/* The shipped hawkmoth and its hover kinematics. */
static wb_kinematics *read_hawkmoth(wb_insect **ins, wb_context *ctx) {
  wb_kinematics *k = NULL;
  assert_int_equal(wb_insect_read("embedded:hawkmoth/insect.ini", ins, ctx), WB_OK);
  assert_int_equal(wb_kinematics_read((*ins)->kinematics, &k, ctx), WB_OK);
  return k;
}

/* Batch against single calls at every SIMD level, values and derivatives. */
static void check_batch(wb_qsm *q, const wb_kinematics *k, const double hinge[3]) {
  wb_context *ctx = wb_context_create(0);
  const int np = wb_kinematics_param_count(k);
  double *P = malloc(sizeof(double) * (size_t)(ROWS * np));
  assert_non_null(P);
  sweep_rows(k, P);
  const int sel[ND] = {0, wb_kinematics_param_index(k, "right.positional.amplitude"),
                       wb_kinematics_param_index(k, "right.feathering.phase")};
  assert_true(sel[2] >= 0);
  enum { NF = WB_QSM_FIGURE_COUNT, ND_F = WB_QSM_FIGURE_COUNT * ND };
  double one[ROWS * NF], done[ROWS * ND_F], bat[ROWS * NF], dbat[ROWS * ND_F];
  /* the single path, row by row */
  wb_kinematics *w = wb_kinematics_copy(k);
  assert_non_null(w);
  for (int r = 0; r < ROWS; r++) {
    wb_qsm_summary s;
    assert_int_equal(wb_kinematics_set_params(w, P + (size_t)r * np, ctx), WB_OK);
    assert_int_equal(wb_qsm_eval(q, w, hinge, 0.0, STEPS, &s, ctx), WB_OK);
    summary_figures(&s, one + r * NF);
    assert_int_equal(
        wb_qsm_eval_derivatives(q, w, hinge, 0.0, STEPS, sel, ND, &s, done + r * ND_F, ctx),
        WB_OK);
  }
  for (int lv = 0; lv < 3; lv++) {
    const char *got = wb_qsm_set_batch_simd(LEVELS[lv]);
    if (strcmp(got, LEVELS[lv])) continue; /* not on this processor */
    assert_string_equal(wb_qsm_batch_simd(), LEVELS[lv]);
    const double tol = lv == 0 ? 0.0 : 1e-14;
    wb_qsm_summary s[ROWS];
    assert_int_equal(wb_qsm_eval_batch(q, k, P, ROWS, hinge, 0.0, STEPS, s, ctx), WB_OK);
    for (int r = 0; r < ROWS; r++) summary_figures(&s[r], bat + r * NF);
    check_figures(bat, one, ROWS, NF, tol);
    assert_int_equal(wb_qsm_eval_batch_derivatives(q, k, P, ROWS, hinge, 0.0, STEPS, sel, ND, s,
                                                   dbat, ctx),
                     WB_OK);
    for (int r = 0; r < ROWS; r++) summary_figures(&s[r], bat + r * NF);
    check_figures(bat, one, ROWS, NF, tol);
    check_figures(dbat, done, ROWS, ND_F, tol);
  }
  wb_qsm_set_batch_simd("auto");
  /* k is left as it was */
  double *p0 = malloc(sizeof(double) * (size_t)np), *p1 = malloc(sizeof(double) * (size_t)np);
  assert_non_null(p0);
  assert_non_null(p1);
  wb_kinematics_get_params(k, p0);
  wb_kinematics_get_params(w, p1);
  assert_false(memcmp(p0, p1, sizeof(double) * (size_t)np) == 0); /* w took the last row */
  free(p0);
  free(p1);
  wb_kinematics_destroy(w);
  free(P);
  wb_context_destroy(ctx);
}

static void test_batch_equals_single(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_insect *ins = NULL;
  wb_kinematics *k = read_hawkmoth(&ins, ctx);
  wb_kinematics *ka = wb_kinematics_copy(k); /* both wings computed */
  assert_non_null(ka);
  assert_int_equal(wb_kinematics_set_symmetric(ka, 0, ctx), WB_OK);
  wb_signal *lat = wb_signal_create_constant(0.3, ctx);
  assert_int_equal(wb_kinematics_set_body(ka, WB_BODY_LATERAL, lat, ctx), WB_OK);
  wb_signal_destroy(lat);
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m = wb_test_literature_model(kind ? WB_MODEL_DATA_DRIVEN : WB_MODEL_CONVENTIONAL);
    wb_qsm *q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, STEPS, ctx);
    assert_non_null(q);
    check_batch(q, k, ins->hinge);
    check_batch(q, ka, ins->hinge);
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_kinematics_destroy(ka);
  wb_kinematics_destroy(k);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
}

/* Rows P[0 .. K) of k by wb_qsm_eval one by one into one (K × figures). */
static void single_rows(wb_qsm *q, const wb_kinematics *k, const double *P, int K,
                        const double hinge[3], double *one) {
  wb_context *ctx = wb_context_create(0);
  wb_kinematics *w = wb_kinematics_copy(k);
  assert_non_null(w);
  const int np = wb_kinematics_param_count(k);
  for (int r = 0; r < K; r++) {
    wb_qsm_summary s;
    assert_int_equal(wb_kinematics_set_params(w, P + (size_t)r * np, ctx), WB_OK);
    assert_int_equal(wb_qsm_eval(q, w, hinge, 0.0, STEPS, &s, ctx), WB_OK);
    summary_figures(&s, one + r * WB_QSM_FIGURE_COUNT);
  }
  wb_kinematics_destroy(w);
  wb_context_destroy(ctx);
}

/* The times and the states at t and t_eq (what wb_wing_state_table_state_eq
 * sets) of q's state tables (both wings) into x, 1 + 2 * 27 values per step
 * and wing. */
enum { TABLE_N = 2 * STEPS * (1 + 2 * 27) };
static void table_values(const wb_qsm *q, double *x) {
  for (int side = 0; side < 2; side++) {
    const wb_wing_state_table *T = wb_qsm_state_table(q, (wb_side)side);
    assert_int_equal(wb_wing_state_table_steps(T), STEPS);
    for (int i = 0; i < STEPS; i++) {
      const wb_wing_state *st[2] = {wb_wing_state_table_state(T, i),
                                    wb_wing_state_table_state_eq(T, i)};
      *x++ = wb_wing_state_table_times(T)[i];
      for (int e = 0; e < 2; e++) {
        wb_wing_state c = *st[e];
        if (e) { /* what the state at t_eq leaves unset */
          memset(c.R, 0, sizeof c.R);
          memset(c.psi, 0, sizeof c.psi);
          memset(c.a_b, 0, sizeof c.a_b);
        }
        memcpy(x, &c, sizeof(double) * 27);
        x += 27;
      }
    }
  }
}

/* Tables a and b of table_values equal to 1e-13 of each group's largest
 * magnitude (the time, R, and each vector of a state): the lanes' states
 * differ by the rounding of the vector sine, cosine and arctangent. */
static void check_tables(const double *a, const double *b) {
  static const int GROUP[8] = {1, 9, 3, 3, 3, 3, 3, 3};
  for (size_t j = 0; j < TABLE_N;) {
    for (int g = 0; g < 1 + 2 * 7; g++) {
      const int n = GROUP[g == 0 ? 0 : 1 + (g - 1) % 7];
      double scale = 0.0;
      for (int c = 0; c < n; c++) scale = fmax(scale, fmax(fabs(a[j + c]), fabs(b[j + c])));
      for (int c = 0; c < n; c++) assert_close(a[j + c], b[j + c], 1e-13 * scale, 0.0);
      j += (size_t)n;
    }
  }
}

/* wb_qsm_eval_batch of the first K rows at every level this processor
 * offers against the single rows one: the bits on the portable path, 1e-14
 * relative on the others; lanes: what wb_qsm_batch_lanes must say above
 * portable. The per-step outputs and the state tables afterwards are the
 * last row's. */
static void check_levels(wb_qsm *q, const wb_kinematics *k, const double *P, int K,
                         const double hinge[3], const double *one, int lanes) {
  wb_context *ctx = wb_context_create(0);
  enum { NF = WB_QSM_FIGURE_COUNT };
  double *bat = malloc(sizeof(double) * (size_t)(K * NF));
  wb_qsm_summary *s = malloc(sizeof *s * (size_t)K);
  assert_non_null(bat);
  assert_non_null(s);
  for (int lv = 0; lv < 3; lv++) {
    if (strcmp(wb_qsm_set_batch_simd(LEVELS[lv]), LEVELS[lv])) continue;
    assert_int_equal(wb_qsm_batch_lanes(q, k), lv > 0 && lanes);
    assert_int_equal(wb_qsm_eval_batch(q, k, P, K, hinge, 0.0, STEPS, s, ctx), WB_OK);
    for (int r = 0; r < K; r++) summary_figures(&s[r], bat + r * NF);
    check_figures(bat, one, K, NF, lv == 0 ? 0.0 : 1e-14);
    static double tab[TABLE_N], tab1[TABLE_N];
    table_values(q, tab);
    const wb_qsm_wing_output *o = wb_qsm_output(q, WB_RIGHT);
    assert_int_equal(wb_qsm_steps(q), STEPS);
    double Fz = 0.0;
    for (int i = 0; i < STEPS; i++) Fz += o->Fz[i];
    wb_qsm_summary last;
    wb_kinematics *w = wb_kinematics_copy(k);
    assert_non_null(w);
    assert_int_equal(wb_kinematics_set_params(w, P + (size_t)(K - 1) * (size_t)wb_kinematics_param_count(k), ctx), WB_OK);
    assert_int_equal(wb_qsm_eval(q, w, hinge, 0.0, STEPS, &last, ctx), WB_OK);
    double Fz1 = 0.0, scale = 0.0;
    for (int i = 0; i < STEPS; i++) {
      Fz1 += o->Fz[i];
      scale += fabs(o->Fz[i]);
    }
    assert_close(Fz, Fz1, 1e-13 * scale, 0.0);
    table_values(q, tab1);
    check_tables(tab, tab1);
    wb_kinematics_destroy(w);
  }
  wb_qsm_set_batch_simd("auto");
  free(bat);
  free(s);
  wb_context_destroy(ctx);
}

/* random_rows of k (seed) against single_rows at every level for the first
 * Ks[c] rows, c < nk (Ks ascending). */
static void check_random_rows(wb_qsm *q, const wb_kinematics *k, unsigned long long seed,
                              const double hinge[3], const int *Ks, int nk) {
  const int np = wb_kinematics_param_count(k), K = Ks[nk - 1];
  double *P = malloc(sizeof(double) * (size_t)(K * np));
  double *one = malloc(sizeof(double) * (size_t)(K * WB_QSM_FIGURE_COUNT));
  assert_non_null(P);
  assert_non_null(one);
  random_rows(k, K, seed, P);
  single_rows(q, k, P, K, hinge, one);
  for (int c = 0; c < nk; c++) check_levels(q, k, P, Ks[c], hinge, one, 1);
  free(P);
  free(one);
}

/* The model of case c of test_lanes_random_rows, and its evaluator's mode
 * (*be: blade elements). */
static wb_model *lanes_case_model(int c, int *be, wb_context *ctx) {
  wb_model *m = wb_test_literature_model(c == 1 || c == 3 || c == 6 ? WB_MODEL_DATA_DRIVEN
                                                                    : WB_MODEL_CONVENTIONAL);
  *be = c == 5;
  if (c == 3 || c == 6) { /* every β ≠ 0: the terms the literature sets leave at 0 count */
    double b[128];
    const int nb = wb_model_beta_count(m);
    assert_true(nb > 0 && nb <= 128);
    for (int j = 0; j < nb; j++) b[j] = (j % 3 ? 0.5 : -0.3) * (1.0 + 0.05 * j);
    assert_int_equal(wb_model_set_beta(m, b, ctx), WB_OK);
  }
  if (c == 2 || c == 3) { /* γ1, γ2 of every group: f_Re = exp(γ1 Re^γ2) or 1 + γ1 Re^γ2 */
    double g[64];
    const int ng = wb_model_gamma_count(m);
    assert_true(ng > 0 && ng <= 64);
    for (int j = 0; j < ng; j++) g[j] = j % 2 ? 0.3 - 0.01 * j : 0.02 * (j + 1);
    assert_int_equal(wb_model_set_gamma(m, g, ctx), WB_OK);
  }
  if (c == 4)
    assert_int_equal(wb_model_set_term_enabled(m, wb_model_term_index(m, "rd"), 0, ctx), WB_OK);
  return m;
}

/* Random rows of the four configurations (both models, mirrored and
 * two-wing flight) for K = 1, 5, 64, 67: not a multiple of either lane
 * count, with blocks cut short. Cases 0, 1: the literature sets. The value
 * pass on the lanes (the rows other than the last summed on the lanes,
 * qsm_batch_lanes.c lanes_vpass) also under Reynolds factors that vary (2,
 * 3: γ ≠ 0 in every group) and every β ≠ 0 (3, 6: the data-driven terms
 * the literature leaves out); the models it leaves to each row's own value
 * pass on the lanes' tables: a term switched off (4), the blade-element
 * mode (5, K = 5 alone). */
static void test_lanes_random_rows(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_insect *ins = NULL;
  wb_kinematics *k = read_hawkmoth(&ins, ctx);
  wb_kinematics *ka = wb_kinematics_copy(k);
  assert_non_null(ka);
  assert_int_equal(wb_kinematics_set_symmetric(ka, 0, ctx), WB_OK);
  const wb_kinematics *kin[2] = {k, ka};
  static const int KS[4] = {1, 5, 64, MAX_ROWS}, KS_MORE[2] = {5, MAX_ROWS};
  for (int c = 0; c < 7; c++) {
    int be;
    wb_model *m = lanes_case_model(c, &be, ctx);
    wb_qsm *q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, STEPS, ctx);
    assert_non_null(q);
    if (be) assert_int_equal(wb_qsm_set_mode(q, WB_QSM_BLADE_ELEMENT, ctx), WB_OK);
    for (int two = 0; two < 2; two++)
      check_random_rows(q, kin[two], 17u + 2u * (unsigned)c + (unsigned)two, ins->hinge,
                        c < 2 ? KS : KS_MORE, c < 2 ? 4 : be ? 1 : 2);
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_kinematics_destroy(ka);
  wb_kinematics_destroy(k);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
}

/* What the lanes do not take goes to the row loop with the same numbers: a
 * body signal that is not constant (wb_qsm_batch_lanes 0), a body that
 * turns (constant roll: the blocks fall back at run time), waveforms the
 * lanes evaluate row by row (a Fourier elevation, a paper elevation of
 * mode 1), a bad row in the middle of a block (the rows before it done). */
static void test_lanes_fallback(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_insect *ins = NULL;
  wb_kinematics *base = read_hawkmoth(&ins, ctx);
  wb_model *m = wb_test_literature_model(WB_MODEL_DATA_DRIVEN);
  wb_qsm *q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, STEPS, ctx);
  assert_non_null(q);
  enum { K = 11 };
  for (int c = 0; c < 4; c++) {
    wb_kinematics *k = wb_kinematics_copy(base);
    assert_non_null(k);
    int lanes = 1;
    if (c == 0) {
      wb_signal *sg = wb_signal_create_sinusoid(0.05, 0.02, 25.0, 0.3, ctx);
      assert_int_equal(wb_kinematics_set_body(k, WB_BODY_PITCH, sg, ctx), WB_OK);
      wb_signal_destroy(sg);
      lanes = 0;
    } else if (c == 1) {
      wb_signal *sg = wb_signal_create_constant(0.1, ctx);
      assert_int_equal(wb_kinematics_set_body(k, WB_BODY_ROLL, sg, ctx), WB_OK);
      wb_signal_destroy(sg);
    } else if (c == 2) {
      wb_waveform *w = wb_waveform_create(WB_WAVEFORM_FOURIER, 2, ctx);
      assert_non_null(w);
      assert_int_equal(wb_waveform_set_params(w, (const double[]){0.02, 0.05, 0.03, 0.0, 0.01}, ctx), WB_OK);
      assert_int_equal(wb_kinematics_set_angle(k, WB_RIGHT, WB_ANGLE_ELEVATION, w, ctx), WB_OK);
      wb_waveform_destroy(w);
    } else {
      wb_waveform *w = wb_waveform_copy(wb_kinematics_angle(k, WB_RIGHT, WB_ANGLE_ELEVATION));
      assert_non_null(w);
      assert_int_equal(wb_waveform_set_mode(w, 1, ctx), WB_OK);
      assert_int_equal(wb_kinematics_set_angle(k, WB_RIGHT, WB_ANGLE_ELEVATION, w, ctx), WB_OK);
      wb_waveform_destroy(w);
    }
    const int np = wb_kinematics_param_count(k);
    double P[K * 64], one[K * WB_QSM_FIGURE_COUNT];
    assert_true(np <= 64);
    random_rows(k, K, 5u + (unsigned)c, P);
    single_rows(q, k, P, K, ins->hinge, one);
    check_levels(q, k, P, K, ins->hinge, one, lanes);
    if (c == 3) {
      /* row 3 bad: rows 0..2 evaluated, the error the row's */
      P[3 * np] = -1.0; /* frequency */
      wb_qsm_summary s[K];
      for (int r = 0; r < K; r++) s[r].lift = NAN;
      assert_int_not_equal(wb_qsm_eval_batch(q, k, P, K, ins->hinge, 0.0, STEPS, s, ctx), WB_OK);
      assert_non_null(strstr(wb_context_message(ctx), "row 3: "));
      assert_non_null(strstr(wb_context_message(ctx), "frequency"));
      for (int r = 0; r < 3; r++)
        assert_close(s[r].lift, one[r * WB_QSM_FIGURE_COUNT + WB_QSM_FIG_LIFT],
                     1e-14 * fabs(one[r * WB_QSM_FIGURE_COUNT + WB_QSM_FIG_LIFT]), 0.0);
      assert_true(isnan(s[3].lift));
    }
    wb_kinematics_destroy(k);
  }
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_kinematics_destroy(base);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
}

/* The first level is the environment's WB_SIMD (run first, before any
 * wb_qsm_set_batch_simd). */
static void test_environment_level(void **state) {
  (void)state;
  const char *e = getenv("WB_SIMD");
  if (e && !strcmp(e, "off")) assert_string_equal(wb_qsm_batch_simd(), "portable");
  else
    assert_true(strlen(wb_qsm_batch_simd()) > 0);
}

static void test_batch_errors(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_insect *ins = NULL;
  wb_kinematics *k = read_hawkmoth(&ins, ctx);
  wb_model *m = wb_test_literature_model(WB_MODEL_CONVENTIONAL);
  wb_qsm *q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, 16, ctx);
  assert_non_null(q);
  const int np = wb_kinematics_param_count(k);
  double *P = malloc(sizeof(double) * (size_t)(2 * np));
  assert_non_null(P);
  wb_kinematics_get_params(k, P);
  wb_kinematics_get_params(k, P + np);
  wb_qsm_summary s[2];
  assert_int_equal(wb_qsm_eval_batch(q, k, P, 0, NULL, 0.0, 16, s, ctx), WB_OK);
  assert_int_equal(wb_qsm_eval_batch(NULL, k, P, 1, NULL, 0.0, 16, s, ctx), WB_ERR_NULL);
  assert_int_equal(wb_qsm_eval_batch(q, k, NULL, 1, NULL, 0.0, 16, s, ctx), WB_ERR_NULL);
  assert_int_equal(wb_qsm_eval_batch(q, k, P, -1, NULL, 0.0, 16, s, ctx), WB_ERR_SIZE);
  assert_int_equal(wb_qsm_eval_batch(q, k, P, 1, NULL, 0.0, 17, s, ctx), WB_ERR_SIZE);
  assert_int_equal(wb_qsm_eval_batch_derivatives(q, k, P, 1, NULL, 0.0, 16, (const int[]){0}, -1,
                                                 s, NULL, ctx),
                   WB_ERR_SIZE);
  /* a bad second row: the first is evaluated, the error is the row's */
  P[np] = -1.0; /* frequency */
  s[0].lift = NAN;
  assert_int_not_equal(wb_qsm_eval_batch(q, k, P, 2, NULL, 0.0, 16, s, ctx), WB_OK);
  assert_true(isfinite(s[0].lift));
  free(P);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_kinematics_destroy(k);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_environment_level),
      cmocka_unit_test(test_batch_equals_single),
      cmocka_unit_test(test_batch_errors),
      cmocka_unit_test(test_lanes_random_rows),
      cmocka_unit_test(test_lanes_fallback),
  };
  return cmocka_run_group_tests_name("batch", tests, NULL, NULL);
}
