/* Discovery (wingbeat/discover.h): candidate library counts, dimensions and
 * names; candidate state derivatives against central differences; group
 * Gram accumulation against the dense product; ridge against a direct
 * LAPACKE solve; the elimination schedule; planted terms survive for 10 of
 * 10 seeds; seeds reproducible; the later halves by Cholesky against the
 * λ selection, and by conjugate gradients against Cholesky; rows from the
 * parametric and the record paths; extra-term export round trip; the
 * Gram pass in parts against the serial one; the columns' correlation
 * against the rows and the screen of a constructed twin. The direct solve links
 * LAPACKE itself (tests/CMakeLists.txt). */
#include <lapacke.h>

#include "test_util.h"
#include "test_fixtures.h"
#include "wingbeat/discover.h"
#include "wingbeat/wingbeat.h"

enum { NS = WB_DISCOVER_STATE_N, NE = WB_ELEMENT_COUNT };

static void test_counts(void **state) {
  (void)state;
  static const struct {
    unsigned rules;
    int count;
  } readings[] = {
      /* the readings' table of README "Library size" */
      {0u, 7812},
      {WB_CAND_ABS_SQUARE, 7695},
      {WB_CAND_NORM_SQUARE, 7773},
      {WB_CAND_SQRT_SQUARE, 7773},
      {WB_CAND_ONE_ANGLE_FUNCTION, 5810},
      {WB_CAND_ALPHA_VELOCITY, 7738},
      {WB_CAND_ABS_SQUARE | WB_CAND_NORM_SQUARE | WB_CAND_SQRT_SQUARE, 7617},
      {WB_CAND_ONE_ANGLE_FUNCTION | WB_CAND_ALPHA_VELOCITY, 5748},
      {WB_CAND_ABS_SQUARE | WB_CAND_NORM_SQUARE | WB_CAND_SQRT_SQUARE | WB_CAND_ALPHA_VELOCITY,
       7545},
      {WB_CAND_DEFAULT, 5615},
      {WB_CAND_DEFAULT | WB_CAND_ALPHA_VELOCITY, 5555},
      {WB_CAND_DEFAULT | WB_CAND_LAGGED, 5837},
  };
  for (size_t r = 0; r < sizeof readings / sizeof readings[0]; r++) {
    wb_candidates *c = wb_candidates_create(readings[r].rules, NULL);
    assert_non_null(c);
    assert_int_equal(wb_candidates_count(c), readings[r].count);
    long prev = 0;
    for (int j = 0; j < wb_candidates_count(c); j++) {
      int t = wb_candidates_time_dim(c, j);
      assert_true(t == 0 || t == -1 || t == -2);
      long id = wb_candidates_id(c, j);
      assert_true(id > prev); /* ids ascend with the index */
      prev = id;
      assert_int_equal(wb_candidates_find_id(c, id), j);
    }
    wb_candidates_destroy(c);
  }
  assert_null(wb_candidates_create(1u << 10, NULL));
}

static void test_names_and_rules(void **state) {
  (void)state;
  wb_candidates *c = wb_candidates_create(WB_CAND_DEFAULT, NULL);
  /* Table 4's functions, in the paper's factor order */
  static const char *const table4[] = {
      "sin(alpha_y)*v_b,z*v_b,z",        "omega_w,x*v_w,y",
      "sin(alpha_y)*omega_w,y*v_w,z",    "sin(alpha_x)*omega_w,z*v_b,x",
      "omega_w,y*sign(a_w,x)sqrt(|a_w,x|)", "omega_w,x*v_b,y",
      "sin(alpha_x)*omega_w,x*v_w,z",    "sin^3(alpha_y)*omega_w,y*v_b,z",
      "sin(alpha_x)*v_b,z*v_w,z"};
  for (size_t i = 0; i < sizeof table4 / sizeof table4[0]; i++) {
    int j = wb_candidates_find(c, table4[i]);
    if (j < 0) fail_msg("Table 4 function %s not in the library", table4[i]);
    assert_string_equal(wb_candidates_name(c, j), table4[i]);
  }
  int j = wb_candidates_find(c, "sin(alpha_y)*v_b,z*v_b,z");
  assert_int_equal(wb_candidates_time_dim(c, j), -2);
  assert_int_equal(wb_candidates_length_dim2(c, j), 4);
  j = wb_candidates_find(c, "omega_w,y*sign(a_w,x)sqrt(|a_w,x|)");
  assert_int_equal(wb_candidates_time_dim(c, j), -2);
  assert_int_equal(wb_candidates_length_dim2(c, j), 1);
  /* equivalences removed */
  assert_int_equal(wb_candidates_find(c, "|v_w,x|*|v_w,x|"), -1);
  assert_int_equal(wb_candidates_find(c, "|v_b|*|v_b|"), -1);
  assert_int_equal(wb_candidates_find(c, "sign(a_w,z)sqrt(|a_w,z|)*sign(a_w,z)sqrt(|a_w,z|)"), -1);
  assert_int_equal(wb_candidates_find(c, "sin(alpha_x)*cos(alpha_x)"), -1);
  assert_true(wb_candidates_find(c, "sin(alpha_x)*cos(alpha_y)") >= 0);
  assert_true(wb_candidates_find(c, "v_w,x*|v_w,x|") >= 0);
  /* time dimension: s⁻³ excluded */
  assert_int_equal(wb_candidates_find(c, "omega_w,x*psi_w,y"), -1);
  assert_int_equal(wb_candidates_find(c, "omega_w,x*omega_w,y*omega_w,z"), -1);
  wb_candidates *raw = wb_candidates_create(0, NULL);
  assert_true(wb_candidates_find(raw, "|v_w,x|*|v_w,x|") >= 0);
  assert_true(wb_candidates_find(raw, "sin(alpha_x)*cos(alpha_x)") >= 0);
  wb_candidates_destroy(raw);
  wb_candidates *av = wb_candidates_create(WB_CAND_DEFAULT | WB_CAND_ALPHA_VELOCITY, NULL);
  assert_int_equal(wb_candidates_find(av, "sin(alpha_x)*|v_w,x|"), -1);
  assert_true(wb_candidates_find(av, "cos(alpha_x)*v_w,z") >= 0);
  wb_candidates_destroy(av);
  for (int e = 0; e < NE; e++) assert_non_null(wb_element_name(e));
  assert_null(wb_element_name(NE));
  assert_string_equal(wb_element_name(46), "|a_w|");
  wb_candidates_destroy(c);
}

/* The evenly spread subset: candidate i of it is ⌊i count / n⌋ of the
 * library; n outside 1..count is refused. */
static void test_spread(void **state) {
  (void)state;
  wb_candidates *c = wb_candidates_create(WB_CAND_DEFAULT, NULL);
  const int total = wb_candidates_count(c);
  for (int n = 1; n <= total; n += total / 3) {
    wb_candidates *s = wb_candidates_spread(c, n, NULL);
    assert_non_null(s);
    assert_int_equal(wb_candidates_count(s), n);
    for (int i = 0; i < n; i++)
      assert_int_equal(wb_candidates_id(s, i), wb_candidates_id(c, (int)((long)i * total / n)));
    wb_candidates_destroy(s);
  }
  wb_context *ctx = wb_context_create(1);
  assert_null(wb_candidates_spread(c, 0, ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_DOMAIN);
  assert_null(wb_candidates_spread(c, total + 1, ctx));
  assert_null(wb_candidates_spread(NULL, 1, ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_NULL);
  wb_context_destroy(ctx);
  wb_candidates_destroy(c);
}

static void random_state(wb_context *ctx, wb_wing_state *s) {
  memset(s, 0, sizeof *s);
  for (int i = 0; i < 3; i++) {
    s->omega[i] = wb_uniform(ctx, -40.0, 40.0);
    s->psi[i] = wb_uniform(ctx, -4000.0, 4000.0);
    s->v_b[i] = wb_uniform(ctx, -2.0, 2.0);
    s->a_b[i] = wb_uniform(ctx, -20.0, 20.0);
  }
}

static double *state_slot(wb_wing_state *s, int m) {
  return m < 3 ? &s->omega[m] : m < 6 ? &s->psi[m - 3] : m < 9 ? &s->v_b[m - 6] : &s->a_b[m - 9];
}

/* Every candidate's state gradient (product rule over element derivatives)
 * against central differences at random states. */
static void test_derivatives(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(2385);
  wb_candidates *c = wb_candidates_create(WB_CAND_DEFAULT, ctx);
  const double p[3] = {0.0042, 0.0361, 0.0};
  double e[NE], de[NE * NS], ep[NS][NE], em[NS][NE], g[NS], h[NS];
  double worst = 0.0;
  for (int trial = 0; trial < 6; trial++) {
    wb_wing_state s;
    random_state(ctx, &s);
    wb_elements_eval(&s, p, e, de);
    for (int m = 0; m < NS; m++) {
      wb_wing_state sp = s, sm = s;
      h[m] = 1e-6 * fmax(1.0, fabs(*state_slot(&s, m)));
      *state_slot(&sp, m) += h[m];
      *state_slot(&sm, m) -= h[m];
      wb_elements_eval(&sp, p, ep[m], NULL);
      wb_elements_eval(&sm, p, em[m], NULL);
    }
    for (int j = 0; j < wb_candidates_count(c); j++) {
      wb_candidates_value(c, j, e, de, g);
      /* scale: the largest |∂f/∂s_m| h_m-normalized over the 12 directions */
      double gmax = 0.0;
      for (int m = 0; m < NS; m++) gmax = fmax(gmax, fabs(g[m]) * h[m]);
      for (int m = 0; m < NS; m++) {
        double fd = (wb_candidates_value(c, j, ep[m], NULL, NULL) -
                     wb_candidates_value(c, j, em[m], NULL, NULL)) /
                    (2.0 * h[m]);
        double err = wb_rel_err(g[m], fd, 1e-4 * gmax / h[m]);
        if (err > worst) worst = err;
        if (err > 1e-5)
          fail_msg("d %s / d s%d: analytic %.10g, central %.10g", wb_candidates_name(c, j), m,
                   g[m], fd);
      }
    }
  }
  print_message("worst relative derivative error %.3g\n", worst);
  wb_candidates_destroy(c);
  wb_context_destroy(ctx);
}

/* ---- small synthetic data sets ----------------------------------------------- */

enum { MAX_PARTS = 4 };

typedef struct small {
  wb_model *model;
  wb_candidates *all, *cand;
  wb_discover_data *data;
  int nb;
  int parts;                        /* the rows again, block b in part[b % parts] */
  wb_discover_data *part[MAX_PARTS];
} small;

/* rows in `blocks` blocks; y = Σ coef[k] × standardized planted candidate
 * + noise (planted given as indices into cand); with `parts` > 0, the
 * blocks are also dealt to that many part data sets (the Gram pass in
 * parts). */
static void small_make_parts(small *s, int ncand, int blocks, int rows_per_block, int nplant,
                             const int *plant_pos, const double *coef, double noise,
                             uint64_t seed, int parts) {
  wb_context *ctx = wb_context_create(seed);
  s->model = wb_model_create(WB_MODEL_CONVENTIONAL, ctx);
  s->nb = wb_model_beta_count(s->model);
  s->all = wb_candidates_create(WB_CAND_DEFAULT, ctx);
  s->cand = wb_candidates_spread(s->all, ncand, ctx);
  assert_non_null(s->cand);
  const double p[3] = {0.004, 0.03, 0.0};
  s->data = wb_discover_data_create(s->model, p, ctx);
  s->parts = parts;
  for (int k = 0; k < parts; k++) s->part[k] = wb_discover_data_create(s->model, p, ctx);
  const int n = blocks * rows_per_block;
  double *E = malloc(sizeof *E * (size_t)n * NE), *phi = malloc(sizeof *phi * (size_t)n * (size_t)s->nb);
  double *y = calloc((size_t)n, sizeof *y);
  for (int i = 0; i < n; i++) {
    wb_wing_state ws;
    random_state(ctx, &ws);
    wb_elements_eval(&ws, p, E + (size_t)i * NE, NULL);
    for (int j = 0; j < s->nb; j++) phi[(size_t)i * s->nb + j] = wb_rand_normal(ctx);
  }
  /* standardize planted columns over all rows so coef is per unit std */
  for (int k = 0; k < nplant; k++) {
    double m1 = 0.0, m2 = 0.0;
    for (int i = 0; i < n; i++) {
      double v = wb_candidates_value(s->cand, plant_pos[k], E + (size_t)i * NE, NULL, NULL);
      m1 += v;
      m2 += v * v;
    }
    m1 /= n;
    double sd = sqrt(fmax(m2 / n - m1 * m1, 1e-300));
    for (int i = 0; i < n; i++)
      y[i] += coef[k] *
              (wb_candidates_value(s->cand, plant_pos[k], E + (size_t)i * NE, NULL, NULL) - m1) /
              sd;
  }
  for (int i = 0; i < n; i++) y[i] += noise * wb_rand_normal(ctx) + 0.3 * phi[(size_t)i * s->nb + 1];
  for (int b = 0; b < blocks; b++)
    for (int k = -1; k < (parts ? 1 : 0); k++) /* all rows, then the part of block b */
      assert_int_equal(wb_discover_data_add(k < 0 ? s->data : s->part[b % parts], rows_per_block,
                                            E + (size_t)b * rows_per_block * NE,
                                            phi + (size_t)b * rows_per_block * s->nb,
                                            y + (size_t)b * rows_per_block, b, ctx),
                       WB_OK);
  free(E);
  free(phi);
  free(y);
  wb_context_destroy(ctx);
}

static void small_make(small *s, int ncand, int blocks, int rows_per_block, int nplant,
                       const int *plant_pos, const double *coef, double noise,
                       uint64_t seed) {
  small_make_parts(s, ncand, blocks, rows_per_block, nplant, plant_pos, coef, noise, seed, 0);
}

static void small_free(small *s) {
  for (int k = 0; k < s->parts; k++) wb_discover_data_destroy(s->part[k]);
  wb_discover_data_destroy(s->data);
  wb_candidates_destroy(s->cand);
  wb_candidates_destroy(s->all);
  wb_model_destroy(s->model);
}

/* Pre-scaled dense Θ (rows × n, column-major) of the rows of group g, found
 * by matching the group's row count ordering is not needed: the Gram over
 * all groups equals the dense product over all rows. */
/* Θ's column j (conventional columns first, then the candidates) at row i,
 * raw value. */
static double theta(const small *s, int j, long i) {
  const int nc = wb_discover_data_conv_count(s->data);
  return j < nc ? wb_discover_data_conv(s->data, i)[j]
                : wb_candidates_value(s->cand, j - nc, wb_discover_data_elements(s->data, i),
                                      NULL, NULL);
}

static void test_gram(void **state) {
  (void)state;
  small s;
  int plant[1] = {3};
  double coef[1] = {1.0};
  small_make(&s, 60, 12, 37, 1, plant, coef, 0.1, 11);
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.groups = 4;
  o.block_rows = 50; /* several blocks per group, a partial last one */
  wb_discover *w = wb_discover_create(s.cand, s.data, &o, NULL);
  assert_non_null(w);
  const int n = wb_discover_columns(w), nc = wb_discover_data_conv_count(s.data);
  assert_int_equal(n, nc + 60);
  const double *mean, *scale;
  wb_discover_prescale(w, &mean, &scale);
  const long N = wb_discover_data_rows(s.data);
  double *X = malloc(sizeof *X * (size_t)N * n), *D = calloc((size_t)n * n, sizeof *D);
  for (long i = 0; i < N; i++)
    for (int j = 0; j < n; j++) X[(size_t)j * N + i] = (theta(&s, j, i) - mean[j]) / scale[j];
  for (int j = 0; j < n; j++)
    for (int i = 0; i <= j; i++) {
      double a = 0.0;
      for (long r = 0; r < N; r++) a += X[(size_t)i * N + r] * X[(size_t)j * N + r];
      D[(size_t)j * n + i] = a;
    }
  double *S = calloc((size_t)n * n, sizeof *S);
  long rows = 0;
  for (int g = 0; g < 4; g++) {
    long rg;
    const double *Gg = wb_discover_group_gram(w, g, NULL, NULL, &rg);
    assert_true(rg > 0);
    rows += rg;
    for (int j = 0; j < n; j++)
      for (int i = 0; i <= j; i++) S[(size_t)j * n + i] += Gg[(size_t)j * (j + 1) / 2 + i];
  }
  assert_int_equal(rows, N);
  for (int j = 0; j < n; j++)
    for (int i = 0; i <= j; i++)
      assert_close(S[(size_t)j * n + i], D[(size_t)j * n + i], 1e-9 * N, 1e-11);
  free(X);
  free(D);
  free(S);
  wb_discover_destroy(w);
  small_free(&s);
}

/* Ridge from the Grams (standardized with the training half's statistics)
 * against the dense normal equations (ZᵀZ/m + λI)β = Zᵀ(y − ȳ)/m. */
static void test_ridge_direct(void **state) {
  (void)state;
  small s;
  int plant[2] = {5, 17};
  double coef[2] = {1.0, -0.5};
  small_make(&s, 40, 16, 25, 2, plant, coef, 0.2, 5);
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.groups = 4;
  wb_discover *w = wb_discover_create(s.cand, s.data, &o, NULL);
  assert_non_null(w);
  const int n = wb_discover_columns(w), nc = wb_discover_data_conv_count(s.data);
  /* a column subset: conventional + every third candidate */
  int cols[64], m = 0;
  for (int j = 0; j < n; j++)
    if (j < nc || (j - nc) % 3 == 0) cols[m++] = j;
  unsigned char train[4] = {1, 0, 1, 0};
  /* training rows = rows of groups 0 and 2: recover them through the Grams'
   * row membership is internal, so rebuild the dense system from all rows
   * of those groups via the group statistics: compare instead with a
   * train mask covering groups {0, 2} and the dense solve over the rows
   * whose group is 0 or 2, found by matching each group's column sums */
  const double *mean, *scale;
  wb_discover_prescale(w, &mean, &scale);
  const long N = wb_discover_data_rows(s.data);
  /* group of each block: the Gram of each group is a sum over its blocks;
   * find it by trying each block's contribution to column 0's sum */
  int nblocks = 16;
  double blocksum[16] = {0};
  for (long i = 0; i < N; i++) {
    double v = (wb_discover_data_conv(s.data, i)[0] - mean[0]) / scale[0];
    blocksum[wb_discover_data_block(s.data, i)] += v;
  }
  /* assign blocks to groups by subset sums: brute force over 4^16 is too
   * much; use the exposed grouping rule instead (round-robin of the
   * shuffled labels) by matching group sums greedily with row counts */
  int group_of_block[16];
  {
    const double *cs[4];
    long rg[4];
    for (int g = 0; g < 4; g++) wb_discover_group_gram(w, g, &cs[g], NULL, &rg[g]);
    /* each group has 4 blocks of 25 rows; search combinations per group */
    int used[16] = {0};
    for (int g = 0; g < 4; g++) {
      int found = 0;
      for (int a = 0; a < nblocks && !found; a++)
        for (int b = a + 1; b < nblocks && !found; b++)
          for (int c = b + 1; c < nblocks && !found; c++)
            for (int d = c + 1; d < nblocks && !found; d++) {
              if (used[a] || used[b] || used[c] || used[d]) continue;
              double sum = blocksum[a] + blocksum[b] + blocksum[c] + blocksum[d];
              if (fabs(sum - cs[g][0]) < 1e-9) {
                used[a] = used[b] = used[c] = used[d] = 1;
                group_of_block[a] = group_of_block[b] = group_of_block[c] = group_of_block[d] = g;
                found = 1;
              }
            }
      assert_true(found);
    }
  }
  long mt = 0;
  for (long i = 0; i < N; i++) mt += train[group_of_block[wb_discover_data_block(s.data, i)]];
  double *Z = malloc(sizeof *Z * (size_t)mt * m), *yc = malloc(sizeof *yc * (size_t)mt);
  long r = 0;
  for (long i = 0; i < N; i++) {
    if (!train[group_of_block[wb_discover_data_block(s.data, i)]]) continue;
    for (int k = 0; k < m; k++) Z[(size_t)k * mt + r] = theta(&s, cols[k], i);
    yc[r++] = wb_discover_data_y(s.data, i);
  }
  double ym = 0.0;
  for (long i = 0; i < mt; i++) ym += yc[i];
  ym /= mt;
  for (long i = 0; i < mt; i++) yc[i] -= ym;
  for (int k = 0; k < m; k++) {
    double *z = Z + (size_t)k * mt, mu = 0.0, var = 0.0;
    for (long i = 0; i < mt; i++) mu += z[i];
    mu /= mt;
    for (long i = 0; i < mt; i++) var += (z[i] - mu) * (z[i] - mu);
    double sd = sqrt(var / mt);
    for (long i = 0; i < mt; i++) z[i] = (z[i] - mu) / sd;
  }
  const double lambdas[3] = {1e-6, 1e-3, 0.1};
  for (int t = 0; t < 3; t++) {
    double *A = malloc(sizeof *A * (size_t)m * m), b[64], beta[64];
    lapack_int piv[64];
    for (int i = 0; i < m; i++) {
      for (int j = 0; j < m; j++) {
        double a = 0.0;
        for (long q = 0; q < mt; q++) a += Z[(size_t)i * mt + q] * Z[(size_t)j * mt + q];
        A[(size_t)j * m + i] = a / mt + (i == j ? lambdas[t] : 0.0);
      }
      double a = 0.0;
      for (long q = 0; q < mt; q++) a += Z[(size_t)i * mt + q] * yc[q];
      b[i] = a / mt;
    }
    assert_int_equal(LAPACKE_dgesv(LAPACK_COL_MAJOR, m, 1, A, m, piv, b, m), 0);
    assert_int_equal(wb_discover_ridge_fixed(w, m, cols, train, lambdas[t], beta, NULL), WB_OK);
    for (int i = 0; i < m; i++) assert_close(beta[i], b[i], 1e-10, 1e-10);
    free(A);
  }
  /* λ selection (one tridiagonal reduction for the grid) against the
   * direct computation: for every grid λ the fixed-λ solution and its
   * validation error on the dense validation rows (training μ, σ and
   * mean of y); the chosen λ has the lowest, its β is the fixed solve at
   * that λ, and both errors match the dense residuals */
  double beta[64], lam, et, ev;
  assert_int_equal(wb_discover_ridge(w, m, cols, train, beta, &lam, &et, &ev, NULL), WB_OK);
  double mu[64], sd[64], ymin = HUGE_VAL, ymax = -HUGE_VAL;
  for (int k = 0; k < m; k++) { /* training statistics, raw units */
    double a = 0.0, q = 0.0;
    for (long i = 0; i < N; i++) {
      if (!train[group_of_block[wb_discover_data_block(s.data, i)]]) continue;
      const double v = theta(&s, cols[k], i);
      a += v;
      q += v * v;
    }
    mu[k] = a / mt;
    sd[k] = sqrt(q / mt - mu[k] * mu[k]);
  }
  for (long i = 0; i < N; i++) {
    ymin = fmin(ymin, wb_discover_data_y(s.data, i));
    ymax = fmax(ymax, wb_discover_data_y(s.data, i));
  }
  const double halfrange = 0.5 * (ymax - ymin);
  double best = HUGE_VAL, best_lam = 0.0;
  for (int l = 0; l < 10; l++) {
    const double lg = exp(log(1e-15) + (log(10.0) - log(1e-15)) * l / 9.0);
    double bl[64], sse = 0.0;
    assert_int_equal(wb_discover_ridge_fixed(w, m, cols, train, lg, bl, NULL), WB_OK);
    long nv = 0;
    for (long i = 0; i < N; i++) {
      if (train[group_of_block[wb_discover_data_block(s.data, i)]]) continue;
      double f = ym;
      for (int k = 0; k < m; k++) f += bl[k] * (theta(&s, cols[k], i) - mu[k]) / sd[k];
      double res = f - wb_discover_data_y(s.data, i);
      sse += res * res;
      nv++;
    }
    double err = sqrt(sse / nv) / halfrange;
    if (err < best) {
      best = err;
      best_lam = lg;
    }
    if (fabs(lg - lam) <= 1e-12 * lam) {
      for (int k = 0; k < m; k++) assert_close(beta[k], bl[k], 1e-8, 1e-8);
      assert_close(ev, err, 1e-7, 1e-12);
      double tse = 0.0; /* training residuals of the dense system */
      for (long q = 0; q < mt; q++) {
        double f = 0.0;
        for (int k = 0; k < m; k++) f += Z[(size_t)k * mt + q] * bl[k];
        tse += (f - yc[q]) * (f - yc[q]);
      }
      assert_close(et, sqrt(tse / mt) / halfrange, 1e-7, 1e-12);
    }
  }
  assert_close(lam, best_lam, 1e-12, 0.0);
  assert_close(ev, best, 1e-7, 1e-12);
  free(Z);
  free(yc);
  wb_discover_destroy(w);
  small_free(&s);
}

static void test_schedule(void **state) {
  (void)state;
  assert_int_equal(wb_discover_elim_count(5615), 112);
  assert_int_equal(wb_discover_elim_count(1001), 20);
  assert_int_equal(wb_discover_elim_count(1000), 10);
  assert_int_equal(wb_discover_elim_count(250), 2);
  assert_int_equal(wb_discover_elim_count(199), 1);
  assert_int_equal(wb_discover_elim_count(1), 1);
  int n = 5615, steps = 0;
  while (n > 100) {
    int k = wb_discover_elim_count(n);
    if (k > n - 100) k = n - 100;
    n -= k;
    steps++;
  }
  assert_int_equal(n, 100);
  print_message("5615 -> 100 in %d elimination steps\n", steps);
}

/* Planted candidates among 120 survive 10 of 10 seeds (signed importance,
 * positive coefficients; and with magnitude, mixed signs). */
static void test_planted(void **state) {
  (void)state;
  int plant[5] = {12, 47, 70, 101, 113};
  double coef[5] = {1.0, 0.8, 0.6, 0.9, 0.7};
  for (int mag = 0; mag < 2; mag++) {
    small s;
    if (mag) {
      coef[1] = -0.8;
      coef[3] = -0.9;
    }
    small_make(&s, 120, 40, 50, 5, plant, coef, 0.3, 99 + (uint64_t)mag);
    wb_discover_options o;
    wb_discover_options_default(&o);
    o.keep = 20;
    o.magnitude = mag;
    wb_discover *w = wb_discover_create(s.cand, s.data, &o, NULL);
    assert_non_null(w);
    for (uint64_t seed = 1; seed <= 10; seed++) {
      wb_discover_result r;
      assert_int_equal(wb_discover_run(w, seed, &r, NULL), WB_OK);
      assert_int_equal(r.count, 20);
      for (int k = 0; k < 5; k++) {
        int hit = 0;
        for (int i = 0; i < r.count; i++) hit |= r.survivor[i] == plant[k];
        if (!hit)
          fail_msg("seed %d (magnitude %d): planted %s eliminated at %ld", (int)seed, mag,
                   wb_candidates_name(s.cand, plant[k]), r.eliminated_at[plant[k]]);
        assert_int_equal(r.eliminated_at[plant[k]], 0);
      }
      /* history: remaining decreases by the schedule, ends at keep */
      assert_int_equal(r.history[0].remaining, 120);
      for (int i = 1; i < r.steps; i++) {
        int prev = r.history[i - 1].remaining, k = wb_discover_elim_count(prev);
        if (k > prev - 20) k = prev - 20;
        assert_int_equal(r.history[i].remaining, prev - k);
      }
      assert_int_equal(r.history[r.steps - 1].remaining, 20);
      /* the planted five carry the top ranks */
      for (int i = 0; i < 5; i++) {
        int planted = 0;
        for (int k = 0; k < 5; k++) planted |= r.survivor[i] == plant[k];
        assert_true(planted);
      }
      wb_discover_result_free(&r);
    }
    wb_discover_destroy(w);
    small_free(&s);
  }
}

static void test_reproducible(void **state) {
  (void)state;
  small s;
  int plant[2] = {10, 50};
  double coef[2] = {1.0, 0.5};
  small_make(&s, 60, 20, 30, 2, plant, coef, 0.5, 3);
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.keep = 10;
  wb_discover *w = wb_discover_create(s.cand, s.data, &o, NULL);
  wb_discover_result a, b, c;
  assert_int_equal(wb_discover_run(w, 7, &a, NULL), WB_OK);
  assert_int_equal(wb_discover_run(w, 7, &b, NULL), WB_OK);
  assert_int_equal(wb_discover_run(w, 8, &c, NULL), WB_OK);
  assert_int_equal(a.count, b.count);
  for (int i = 0; i < a.count; i++) {
    assert_int_equal(a.survivor[i], b.survivor[i]);
    assert_true(a.importance[i] == b.importance[i]);
  }
  int differs = 0;
  for (int i = 0; i < a.count; i++) differs |= a.importance[i] != c.importance[i];
  assert_true(differs);
  wb_discover_result_free(&a);
  wb_discover_result_free(&b);
  wb_discover_result_free(&c);
  wb_discover_destroy(w);
  small_free(&s);
}

/* Above eig_all_limit columns the halves after the first of a step solve by
 * Cholesky at the first half's λ (discover.h "Scale"). With a one-value λ
 * grid both paths solve the same ridge problems, so a run that takes the
 * Cholesky path for every later half (eig_all_limit 0) must give the
 * ranking, importances, errors and λ of the run that selects λ by the
 * tridiagonal reduction in every half. */
static void test_cholesky_halves(void **state) {
  (void)state;
  small s;
  int plant[2] = {10, 50};
  double coef[2] = {1.0, 0.5};
  small_make(&s, 60, 20, 30, 2, plant, coef, 0.5, 3);
  wb_discover_result r[2];
  for (int k = 0; k < 2; k++) {
    wb_discover_options o;
    wb_discover_options_default(&o);
    o.keep = 10;
    o.n_lambda = 1;
    o.lambda_min = o.lambda_max = 1e-3;
    o.eig_all_limit = k ? 0 : 1000;
    wb_discover *w = wb_discover_create(s.cand, s.data, &o, NULL);
    assert_non_null(w);
    assert_int_equal(wb_discover_run(w, 5, &r[k], NULL), WB_OK);
    wb_discover_destroy(w);
  }
  assert_int_equal(r[1].count, r[0].count);
  for (int i = 0; i < r[0].count; i++) {
    assert_int_equal(r[1].survivor[i], r[0].survivor[i]);
    assert_close(r[1].importance[i], r[0].importance[i], 1e-10, 1e-8);
  }
  assert_int_equal(r[1].steps, r[0].steps);
  for (int i = 0; i < r[0].steps; i++) {
    assert_int_equal(r[1].history[i].remaining, r[0].history[i].remaining);
    assert_close(r[1].history[i].lambda, r[0].history[i].lambda, 0.0, 0.0);
    assert_close(r[1].history[i].train_error, r[0].history[i].train_error, 1e-10, 1e-8);
    assert_close(r[1].history[i].validation_error, r[0].history[i].validation_error, 1e-10,
                 1e-8);
  }
  wb_discover_result_free(&r[0]);
  wb_discover_result_free(&r[1]);
  small_free(&s);
}

static double rel_diff(double a, double b) {
  return a == b ? 0.0 : fabs(a - b) / fmax(fabs(a), fabs(b));
}

/* Sum over r's steps of the later halves' conjugate-gradient counts:
 * solves (what 0), fallbacks (1), iterations (2); of λ tracking's
 * neighbour comparisons by conjugate gradients: decided (3), left to the
 * Cholesky solve (4), iterations (5); of the fallen-back halves' own
 * single-precision factor: solves (6), fallbacks (7), iterations (8). */
static int step_sum(const wb_discover_result *r, int what) {
  int t = 0;
  for (int i = 0; i < r->steps; i++) {
    const wb_discover_step *h = &r->history[i];
    const int v[9] = {h->pcg_solves,      h->pcg_fallbacks,   h->pcg_iterations,
                      h->track_decisions, h->track_fallbacks, h->track_iterations,
                      h->own_solves,      h->own_fallbacks,   h->own_iterations};
    t += v[what];
  }
  return t;
}

/* Returns the largest relative difference of the importances and errors. */
static double assert_same_run(const wb_discover_result *a, const wb_discover_result *b) {
  double worst = 0.0;
  assert_int_equal(a->count, b->count);
  for (int i = 0; i < a->count; i++) {
    assert_int_equal(a->survivor[i], b->survivor[i]);
    assert_close(a->importance[i], b->importance[i], 1e-12, 1e-9);
    worst = fmax(worst, rel_diff(a->importance[i], b->importance[i]));
  }
  assert_int_equal(a->steps, b->steps);
  for (int i = 0; i < a->steps; i++) {
    const wb_discover_step *x = &a->history[i], *y = &b->history[i];
    assert_int_equal(x->remaining, y->remaining);
    assert_close(x->lambda, y->lambda, 0.0, 0.0);
    assert_close(x->train_error, y->train_error, 1e-12, 1e-9);
    assert_close(x->validation_error, y->validation_error, 1e-12, 1e-9);
    worst = fmax(worst, fmax(rel_diff(x->train_error, y->train_error),
                             rel_diff(x->validation_error, y->validation_error)));
  }
  return worst;
}

/* The planted problem of the solver comparisons below: 120 candidates,
 * five of them planted, and their options: 20 kept, every step above
 * eig_all_limit. */
static void small_above_limit(small *s) {
  int plant[5] = {12, 47, 70, 101, 113};
  double coef[5] = {1.0, -0.8, 0.6, 0.9, 0.7};
  small_make(s, 120, 40, 50, 5, plant, coef, 0.3, 17);
}

static void above_limit_options(wb_discover_options *o) {
  wb_discover_options_default(o);
  o->keep = 20;
  o->eig_all_limit = 0;
}

/* One run of 4 seeds on s with o into r. */
static void run_above_limit(const small *s, const wb_discover_options *o, wb_discover_result *r) {
  wb_discover *w = wb_discover_create(s->cand, s->data, o, NULL);
  assert_non_null(w);
  assert_int_equal(wb_discover_run(w, 4, r, NULL), WB_OK);
  wb_discover_destroy(w);
}

/* The two runs of a comparison: the problem's options (above_limit_options)
 * changed by vary for run k = 0, 1 in case `grid`. */
typedef void (*option_variant)(wb_discover_options *o, int k, int grid);
static void run_variants(const small *s, option_variant vary, int grid, wb_discover_result r[2]) {
  for (int k = 0; k < 2; k++) {
    wb_discover_options o;
    above_limit_options(&o);
    vary(&o, k, grid);
    run_above_limit(s, &o, &r[k]);
  }
}

/* test_lambda_every's runs: selection in every step, then in every 4th;
 * grid 0: the one λ 1e-3. */
static void every_variant(wb_discover_options *o, int k, int grid) {
  o->lambda_every = k ? 4 : 1;
  if (!grid) {
    o->n_lambda = 1;
    o->lambda_min = o->lambda_max = 1e-3;
  }
}

/* test_lambda_track's runs: without tracking, then with; grid 1: the grid
 * {1e-13, 1e-3}. */
static void track_variant(wb_discover_options *o, int k, int grid) {
  o->lambda_track = k;
  if (grid) {
    o->n_lambda = 2;
    o->lambda_min = 1e-13;
    o->lambda_max = 1e-3;
  }
}

/* The later halves' conjugate gradients (discover.h "Scale") against the
 * Cholesky path (pcg_max_iterations 0), every step above eig_all_limit:
 * the same survivors, ranks, eliminations and λ per step, importances and
 * errors to rounding (1e-9 relative; the largest differences seen are
 * printed). With a short iteration limit some halves do not converge and
 * fall back: without own_pcg_iterations to Cholesky; with it (the
 * default, 20) to conjugate gradients on their own single-precision
 * factor, which converge in every one of them, and with one such
 * iteration the factor's failures go to Cholesky on R rebuilt. With the
 * own factor, a step stops trying the first half's preconditioner once
 * more than three times as many of its halves fell back as converged:
 * never at the limit 40, where all converge. At a λ below the
 * factorization's safe bound none is tried. */
enum { PCG_RUNS = 6 };
static void test_pcg_halves(void **state) {
  (void)state;
  small s;
  small_above_limit(&s);
  /* Cholesky, default, short (each without the own factor), short with
   * the own factor, short with one own iteration, default with it */
  const int limits[PCG_RUNS] = {0, 40, 3, 3, 3, 40}, own[PCG_RUNS] = {0, 0, 0, 20, 1, 20};
  for (int tiny = 0; tiny < 2; tiny++) {
    wb_discover_result r[PCG_RUNS];
    for (int k = 0; k < PCG_RUNS; k++) {
      wb_discover_options o;
      above_limit_options(&o);
      o.pcg_max_iterations = limits[k];
      o.own_pcg_iterations = own[k];
      if (tiny) { /* one λ, below 2 m(m + 1) u (1 + λ) at m ≥ 21 columns */
        o.n_lambda = 1;
        o.lambda_min = o.lambda_max = 1e-13;
      }
      run_above_limit(&s, &o, &r[k]);
    }
    const int halves = (10 - 1) * r[0].steps; /* n_ave 10 */
    print_message("pcg (%s): %d later halves; limit 40: %d solved in %d iterations, %d fell "
                  "back; limit 3: %d solved, %d fell back; by their own factor %d solved in "
                  "%d iterations, %d fell back (with one iteration %d solved, %d fell back)\n",
                  tiny ? "λ 1e-13" : "grid", halves, step_sum(&r[1], 0), step_sum(&r[1], 2),
                  step_sum(&r[1], 1), step_sum(&r[2], 0), step_sum(&r[2], 1),
                  step_sum(&r[3], 6), step_sum(&r[3], 8), step_sum(&r[3], 7),
                  step_sum(&r[4], 6), step_sum(&r[4], 7));
    for (int w = 0; w < 9; w++) assert_int_equal(step_sum(&r[0], w), 0);
    for (int k = 0; k < 3; k++)
      for (int w = 6; w < 9; w++) assert_int_equal(step_sum(&r[k], w), 0);
    if (tiny) {
      for (int k = 1; k < PCG_RUNS; k++) {
        assert_int_equal(step_sum(&r[k], 0) + step_sum(&r[k], 1), 0);
        assert_int_equal(step_sum(&r[k], 6) + step_sum(&r[k], 7), 0);
      }
    } else {
      /* tried at the same halves (the steps' λ are the same), converged in
       * at most 25 iterations on average with the limit 40 */
      const int tried = step_sum(&r[1], 0);
      assert_true(tried > 0 && tried <= halves);
      assert_int_equal(step_sum(&r[1], 1), 0);
      assert_true(step_sum(&r[1], 2) <= 25 * tried);
      assert_true(step_sum(&r[2], 0) > 0 && step_sum(&r[2], 1) > 0);
      assert_int_equal(step_sum(&r[2], 0) + step_sum(&r[2], 1), tried);
      /* every half that fell back or was not tried on the first half's
       * preconditioner goes to its own factor and converges there, in at
       * most 6 iterations on average; one iteration is not enough for
       * some; where every half converges, the first half's
       * preconditioner is tried in every half */
      for (int k = 3; k < 5; k++) {
        assert_true(step_sum(&r[k], 0) + step_sum(&r[k], 1) < tried);
        assert_int_equal(step_sum(&r[k], 0) + step_sum(&r[k], 6) + step_sum(&r[k], 7), tried);
      }
      assert_int_equal(step_sum(&r[3], 7), 0);
      assert_true(step_sum(&r[3], 8) <= 6 * step_sum(&r[3], 6));
      assert_true(step_sum(&r[4], 7) > 0);
      for (int w = 0; w < 9; w++) assert_int_equal(step_sum(&r[5], w), step_sum(&r[1], w));
    }
    for (int k = 1; k < PCG_RUNS; k++)
      print_message("pcg (%s), limit %d, own %d against Cholesky: largest relative difference "
                    "%.1e\n",
                    tiny ? "λ 1e-13" : "grid", limits[k], own[k], assert_same_run(&r[0], &r[k]));
    for (int k = 0; k < PCG_RUNS; k++) wb_discover_result_free(&r[k]);
  }
  small_free(&s);
}

/* λ selected in every 4th step only (lambda_every; discover.h "Scale"),
 * every step above eig_all_limit. With one λ the steps between solve
 * their first half by Cholesky and precondition the later halves with its
 * factor, and the run must agree with selecting in every step: the same
 * survivors, ranks, eliminations and λ, importances and errors to rounding
 * (1e-9 relative; the largest difference is printed), the later halves
 * converging by conjugate gradients as often. With the grid, the steps
 * between keep the λ of the last selection. */
static void test_lambda_every(void **state) {
  (void)state;
  small s;
  small_above_limit(&s);
  for (int grid = 0; grid < 2; grid++) {
    wb_discover_result r[2];
    run_variants(&s, every_variant, grid, r);
    if (grid) {
      for (int i = 0; i < r[1].steps; i++)
        assert_close(r[1].history[i].lambda, r[1].history[i - i % 4].lambda, 0.0, 0.0);
    } else {
      print_message("lambda_every 4 (one λ): %d of %d later halves by conjugate gradients (%d "
                    "every step); largest relative difference %.1e\n",
                    step_sum(&r[1], 0), 9 * r[1].steps, step_sum(&r[0], 0),
                    assert_same_run(&r[0], &r[1]));
      assert_true(step_sum(&r[1], 0) > 0);
      assert_int_equal(step_sum(&r[1], 0), step_sum(&r[0], 0));
      assert_int_equal(step_sum(&r[1], 1), step_sum(&r[0], 1));
    }
    for (int k = 0; k < 2; k++) wb_discover_result_free(&r[k]);
  }
  small_free(&s);
}

/* Steps of r whose λ tracking kept (what 1), fell back from (−1). */
static int tracked_steps(const wb_discover_result *r, int what) {
  int t = 0;
  for (int i = 0; i < r->steps; i++) t += r->history[i].lambda_tracked == what;
  return t;
}

/* λ tracking (lambda_track, discover.h "Scale") against the reduction in
 * every step (lambda_track 0), every step above eig_all_limit. On the
 * default grid, where λ moves during the run, tracking keeps it in most
 * steps and falls back to the reduction where it moves: the same
 * survivors, ranks, eliminations and λ per step, importances and errors to
 * rounding (assert_same_run: 1e-9 relative; the largest difference is
 * printed). On the grid {1e-13, 1e-3} the neighbour below 1e-3 is under
 * the bound at which the factorization could fail (m ≥ 21 columns), so
 * the guard falls back in every step and the run is the reduction's to
 * the bit. */
static void test_lambda_track(void **state) {
  (void)state;
  small s;
  small_above_limit(&s);
  for (int grid = 0; grid < 2; grid++) {
    wb_discover_result r[2];
    run_variants(&s, track_variant, grid, r);
    int moves = 0;
    for (int i = 1; i < r[0].steps; i++) moves += r[0].history[i].lambda != r[0].history[i - 1].lambda;
    assert_int_equal(tracked_steps(&r[0], 1) + tracked_steps(&r[0], -1), 0);
    const double worst = assert_same_run(&r[0], &r[1]);
    print_message("lambda_track (%s): %d steps, λ moved %d times; kept by tracking in %d, "
                  "fell back in %d; largest relative difference %.1e\n",
                  grid ? "{1e-13, 1e-3}" : "grid", r[1].steps, moves, tracked_steps(&r[1], 1),
                  tracked_steps(&r[1], -1), worst);
    if (grid) {
      assert_int_equal(tracked_steps(&r[1], -1), r[1].steps);
      assert_true(worst == 0.0);
    } else {
      assert_true(moves > 0);
      assert_true(tracked_steps(&r[1], 1) > r[1].steps / 2);
      assert_true(tracked_steps(&r[1], -1) >= moves);
      assert_int_equal(tracked_steps(&r[1], 1) + tracked_steps(&r[1], -1), r[1].steps);
    }
    for (int k = 0; k < 2; k++) wb_discover_result_free(&r[k]);
  }
  small_free(&s);
}

/* test_track_pcg's runs: the neighbours of a tracked λ by Cholesky, then
 * by conjugate gradients where they can tell. */
static void track_pcg_variant(wb_discover_options *o, int k, int grid) {
  (void)grid;
  o->track_pcg_iterations = k ? 40 : 0;
}

/* λ tracking's neighbour comparisons by conjugate gradients
 * (track_pcg_iterations, discover.h "Scale") against their Cholesky
 * solves, every step above eig_all_limit, on the default grid where λ
 * moves: each step tracks or falls back as with Cholesky, and the run is
 * the Cholesky run to the bit (the same λ per step, survivors, order,
 * importances and errors), with most comparisons decided by the
 * iterations. */
static void test_track_pcg(void **state) {
  (void)state;
  small s;
  small_above_limit(&s);
  wb_discover_result r[2];
  run_variants(&s, track_pcg_variant, 0, r);
  int moves = 0;
  for (int i = 1; i < r[0].steps; i++) moves += r[0].history[i].lambda != r[0].history[i - 1].lambda;
  const double worst = assert_same_run(&r[0], &r[1]);
  print_message("track_pcg: %d steps, λ moved %d times, kept by tracking in %d; neighbours by "
                "conjugate gradients %d (%d iterations), left to Cholesky %d; largest relative "
                "difference %.1e\n",
                r[1].steps, moves, tracked_steps(&r[1], 1), step_sum(&r[1], 3),
                step_sum(&r[1], 5), step_sum(&r[1], 4), worst);
  assert_true(moves > 0);
  assert_int_equal(step_sum(&r[0], 3) + step_sum(&r[0], 4) + step_sum(&r[0], 5), 0);
  assert_true(step_sum(&r[1], 3) > step_sum(&r[1], 4));
  for (int i = 0; i < r[0].steps; i++)
    assert_int_equal(r[1].history[i].lambda_tracked, r[0].history[i].lambda_tracked);
  assert_true(worst == 0.0);
  for (int k = 0; k < 2; k++) wb_discover_result_free(&r[k]);
  small_free(&s);
}

/* test_threads_and_store's runs: one thread and the pass's group Grams
 * throughout (threads 1, compact_columns 0), then two threads and the
 * Grams copied at 100 columns and fewer; grid 0: every step at or below
 * eig_all_limit (the halves on threads), 1: every step above. OpenBLAS on
 * one thread (blas_threads 1), where the halves run on threads. */
static void threads_store_variant(wb_discover_options *o, int k, int grid) {
  o->blas_threads = 1;
  o->threads = k ? 2 : 1;
  o->compact_columns = k ? 100 : 0;
  if (!grid) o->eig_all_limit = 800;
}

/* The halves on threads (options.threads) and the gathers from the group
 * Grams copied to the surviving columns (compact_columns) against one
 * thread and the pass's Grams: the same run to the bit (λ per step,
 * survivors, order, importances and errors), with the Grams copied twice
 * (130 columns: at 65 and at 32 left) and, at or below eig_all_limit, every
 * step's halves on two threads. */
static void test_threads_and_store(void **state) {
  (void)state;
  small s;
  small_above_limit(&s);
  for (int grid = 0; grid < 2; grid++) {
    wb_discover_result r[2];
    run_variants(&s, threads_store_variant, grid, r);
    assert_true(assert_same_run(&r[0], &r[1]) == 0.0);
    int copies = 0, on_threads = 0;
    for (int i = 0; i < r[1].steps; i++) {
      const wb_discover_step *a = &r[0].history[i], *b = &r[1].history[i];
      assert_int_equal(a->store_columns, 130);
      assert_int_equal(a->threads, 1);
      copies += i > 0 && b->store_columns != r[1].history[i - 1].store_columns;
      assert_true(b->store_columns >= b->remaining + 10);
      on_threads += b->threads == 2;
    }
    print_message("threads and store (%s): %d steps, Grams copied %d times, halves on two "
                  "threads in %d steps\n",
                  grid ? "above eig_all_limit" : "at or below", r[1].steps, copies, on_threads);
    assert_int_equal(copies, 2);
    assert_int_equal(on_threads, grid ? 0 : r[1].steps);
    for (int k = 0; k < 2; k++) wb_discover_result_free(&r[k]);
  }
  /* after a run that shrank the work matrices (to 65² at 65 columns), a
   * ridge on all 130 columns is the one before the run */
  wb_discover_options o;
  above_limit_options(&o);
  threads_store_variant(&o, 1, 0);
  wb_discover *w = wb_discover_create(s.cand, s.data, &o, NULL);
  assert_non_null(w);
  int cols[130];
  unsigned char train[8] = {1, 0, 1, 0, 0, 1, 1, 0};
  double beta[2][130], lam[2];
  for (int j = 0; j < 130; j++) cols[j] = j;
  assert_int_equal(wb_discover_ridge(w, 130, cols, train, beta[0], &lam[0], NULL, NULL, NULL),
                   WB_OK);
  wb_discover_result res;
  assert_int_equal(wb_discover_run(w, 4, &res, NULL), WB_OK);
  assert_int_equal(wb_discover_ridge(w, 130, cols, train, beta[1], &lam[1], NULL, NULL, NULL),
                   WB_OK);
  assert_true(lam[0] == lam[1]);
  for (int j = 0; j < 130; j++) assert_true(beta[0][j] == beta[1][j]);
  wb_discover_result_free(&res);
  wb_discover_destroy(w);
  small_free(&s);
}

/* Rows from the parametric QSM path. */
static void test_qsm_rows(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(1);
  wb_insect *ins = NULL;
  wb_kinematics *k = NULL;
  wb_model *m = NULL;
  assert_int_equal(wb_insect_read("embedded:hawkmoth/insect.ini", &ins, ctx), WB_OK);
  assert_int_equal(wb_kinematics_read("embedded:hawkmoth/hover.ini", &k, ctx), WB_OK);
  assert_int_equal(wb_model_read("embedded:models/conventional.ini", &m, ctx), WB_OK);
  wb_qsm *q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, 64, ctx);
  assert_non_null(q);
  wb_discover_data *d = wb_discover_data_create(m, NULL, ctx);
  assert_int_equal(wb_discover_data_add_qsm(d, q, k, ins->hinge, WB_RIGHT, 0.0, 40, NULL, 0, ctx),
                   WB_OK);
  assert_int_equal(wb_discover_data_rows(d), 40);
  const double *p = wb_discover_data_point(d), *tc = wb_qsm_points(q)->tc;
  for (int i = 0; i < 3; i++) assert_true(p[i] == tc[i]);
  /* row 7's elements are those of the wing state at t_7 */
  double pose[WB_POSE_N], e[NE];
  wb_wing_state ws;
  wb_kinematics_pose(k, WB_RIGHT, 7.0 / (40 * wb_kinematics_frequency(k)), pose, NULL);
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, ins->hinge, &ws), WB_OK);
  wb_elements_eval(&ws, p, e, NULL);
  for (int j = 0; j < NE; j++) assert_close(wb_discover_data_elements(d, 7)[j], e[j], 0.0, 0.0);
  /* and its lagged elements those of the state at t_7 − T/8 */
  const double f = wb_kinematics_frequency(k);
  wb_kinematics_pose(k, WB_RIGHT, 7.0 / (40 * f) - 0.125 / f, pose, NULL);
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, ins->hinge, &ws), WB_OK);
  wb_elements_eval_lagged(&ws, p, e, NULL);
  for (int l = 0; l < WB_LAGGED_ELEMENT_COUNT; l++) {
    const int j = wb_lagged_element(l);
    assert_close(wb_discover_data_elements_lagged(d, 7)[j], e[j], 1e-12, 1e-9);
  }
  assert_true(wb_discover_data_conv_count(d) > 0);
  wb_discover_data_destroy(d);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_kinematics_destroy(k);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
}

/* Samples `beats` wingbeats of k at `per_beat` rows each into a record with
 * every right-wing angle's rate and acceleration and the body channels
 * (wb_test_add_pose_columns), and a right_Fz_N column: the parametric QSM's
 * F_z of q, wingbeat by wingbeat. */
static wb_record *sample_record(const wb_kinematics *k, wb_qsm *q, const double hinge[3],
                                int beats, int per_beat, wb_context *ctx) {
  const double f = wb_kinematics_frequency(k);
  const size_t rows = (size_t)beats * (size_t)per_beat;
  wb_record *r = wb_record_create(rows, ctx);
  assert_non_null(r);
  char fbuf[96];
  snprintf(fbuf, sizeof fbuf, "%.17g", f);
  assert_int_equal(wb_record_set_meta(r, WB_META_FREQUENCY, fbuf, ctx), WB_OK);
  snprintf(fbuf, sizeof fbuf, "%.17g,%.17g,%.17g", hinge[0], hinge[1], hinge[2]);
  assert_int_equal(wb_record_set_meta(r, WB_META_HINGE, fbuf, ctx), WB_OK);
  wb_test_add_pose_columns(r, k, rows, per_beat, ctx);
  double *col = malloc(sizeof *col * rows);
  for (int b = 0; b < beats; b++) {
    assert_int_equal(wb_qsm_eval(q, k, hinge, b / f, per_beat, NULL, ctx), WB_OK);
    memcpy(col + (size_t)b * per_beat, wb_qsm_output(q, WB_RIGHT)->Fz,
           sizeof *col * (size_t)per_beat);
  }
  assert_int_equal(wb_record_add_column(r, WB_COL_RIGHT_FZ, col, NULL, ctx), WB_OK);
  free(col);
  assert_int_equal(wb_record_check(r, ctx), WB_OK);
  return r;
}

/* Rows of a flight record (wb_qsm_eval_record) against the parametric
 * path: the first T/8 left out, blocks by wingbeat, elements, features and
 * targets of the same instants. */
static void test_record_rows(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(1);
  wb_insect *ins = NULL;
  wb_kinematics *k = NULL;
  wb_model *m = NULL;
  assert_int_equal(wb_insect_read("embedded:hawkmoth/insect.ini", &ins, ctx), WB_OK);
  assert_int_equal(wb_kinematics_read("embedded:hawkmoth/hover.ini", &k, ctx), WB_OK);
  assert_int_equal(wb_model_read("embedded:models/conventional.ini", &m, ctx), WB_OK);
  assert_int_equal(
      wb_model_read_coefficients(m, "embedded:coefficients/conventional-literature.ini", ctx),
      WB_OK);
  const int per_beat = 40;
  wb_qsm *q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, 64, ctx);
  wb_qsm *qp = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, 64, ctx);
  assert_non_null(q);
  assert_non_null(qp);
  wb_record *r = sample_record(k, qp, ins->hinge, 2, per_beat, ctx);
  wb_discover_data *d = wb_discover_data_create(m, NULL, ctx);
  assert_int_equal(wb_discover_data_add_record(d, q, r, WB_RIGHT, 7, ctx), WB_OK);
  /* 2 × 40 rows less the first T/8 (5 rows: frozen Wagner history) */
  assert_int_equal(wb_discover_data_rows(d), 2 * per_beat - per_beat / 8);
  assert_int_equal(wb_discover_data_block(d, 0), 7);
  assert_int_equal(wb_discover_data_block(d, wb_discover_data_rows(d) - 1), 8);
  const double *p = wb_discover_data_point(d);
  for (int i = 0; i < 3; i++) assert_true(p[i] == wb_qsm_points(q)->tc[i]);
  /* record row per_beat + 3 (second wingbeat, step 3) against wb_qsm_eval */
  const int step = 3;
  const long row = per_beat + step - per_beat / 8;
  const double f = wb_kinematics_frequency(k);
  assert_int_equal(wb_qsm_eval(qp, k, ins->hinge, 1.0 / f, per_beat, NULL, ctx), WB_OK);
  const double *phi = NULL;
  int n = 0;
  assert_int_equal(wb_qsm_features(qp, WB_RIGHT, &phi, NULL, &n), WB_OK);
  const int nb = wb_model_beta_count(m), nc = wb_discover_data_conv_count(d);
  const double *conv = wb_discover_data_conv(d, row);
  for (int j = 0, c = 0; j < nb; j++) {
    if (strcmp(wb_model_beta_name(m, j), "b0") == 0) continue;
    assert_true(c < nc);
    assert_close(conv[c], phi[(size_t)step * nb + j], 1e-12, 1e-9);
    c++;
  }
  assert_close(wb_discover_data_y(d, row), wb_qsm_output(qp, WB_RIGHT)->Fz[step], 0.0, 0.0);
  double pose[WB_POSE_N], e[NE];
  wb_wing_state ws;
  wb_kinematics_pose(k, WB_RIGHT, (per_beat + step) / (per_beat * f), pose, NULL);
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, ins->hinge, &ws), WB_OK);
  wb_elements_eval(&ws, p, e, NULL);
  for (int j = 0; j < NE; j++) assert_close(wb_discover_data_elements(d, row)[j], e[j], 1e-12, 1e-9);
  /* its lagged elements: the record's pose at t − T/8 (wb_record_pose_lagged,
   * interpolated between samples) against the parametric state there */
  wb_kinematics_pose(k, WB_RIGHT, (per_beat + step) / (per_beat * f) - 0.125 / f, pose, NULL);
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, ins->hinge, &ws), WB_OK);
  wb_elements_eval_lagged(&ws, p, e, NULL);
  double lag_err = 0.0, lag_scale = 0.0;
  for (int l = 0; l < WB_LAGGED_ELEMENT_COUNT; l++) {
    const int j = wb_lagged_element(l);
    lag_err = fmax(lag_err, fabs(wb_discover_data_elements_lagged(d, row)[j] - e[j]));
    lag_scale = fmax(lag_scale, fabs(e[j]));
  }
  print_message("record rows: lagged elements vs the parametric state at t - T/8: %.3g of %.3g\n",
                lag_err, lag_scale);
  assert_true(lag_err <= 1e-3 * lag_scale);
  /* a record without the force column */
  wb_record *bare = wb_record_create(4, ctx);
  assert_int_equal(wb_discover_data_add_record(d, q, bare, WB_RIGHT, 0, ctx),
                   WB_ERR_MISSING_KEY);
  wb_record_destroy(bare);
  wb_record_destroy(r);
  wb_discover_data_destroy(d);
  wb_qsm_destroy(qp);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_kinematics_destroy(k);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
}

static void test_export(void **state) {
  (void)state;
  wb_candidates *c = wb_candidates_create(WB_CAND_DEFAULT, NULL);
  int chosen[3] = {wb_candidates_find(c, "omega_w,x*v_w,y"),
                   wb_candidates_find(c, "sin(alpha_y)*v_b,z*v_b,z"), 5};
  double p[3] = {0.001, 0.0362, 0.0}, q[3];
  char *path = wb_write_temp("[model]\nkind = conventional\n", ".ini");
  FILE *f = fopen(path, "a");
  assert_int_equal(wb_extra_terms_write(f, c, 3, chosen, p, NULL), WB_OK);
  fclose(f);
  int got[8], n = 0;
  assert_int_equal(wb_extra_terms_read(path, c, 8, got, &n, q, NULL), WB_OK);
  assert_int_equal(n, 3);
  for (int i = 0; i < 3; i++) {
    assert_int_equal(got[i], chosen[i]);
    assert_true(p[i] == q[i]);
  }
  remove(path);
  free(path);
  char *bad = wb_write_temp("[extra_terms]\npoint = 0,0,0\ne1 = no_such_function\n", ".ini");
  wb_context *ctx = wb_context_create(1);
  assert_int_equal(wb_extra_terms_read(bad, c, 8, got, &n, q, ctx), WB_ERR_NOT_FOUND);
  assert_non_null(strstr(wb_context_message(ctx), ":3: [extra_terms] e1:"));
  remove(bad);
  free(bad);
  wb_context_destroy(ctx);
  wb_candidates_destroy(c);
}


/* ---- lagged candidates (candidates.h "Lagged candidates") -------------------- */

enum { N_LAGGED = 222 }; /* 6 lagged elements × (1 + 36 partners) */

/* The library with WB_CAND_LAGGED: the rule set's candidates unchanged
 * (same names and ids, same order), then 222 lagged ones with ids in their
 * own ascending range, the time rule, and names lag first. */
static void test_lagged_library(void **state) {
  (void)state;
  static const unsigned rules[] = {0u, WB_CAND_DEFAULT, WB_CAND_DEFAULT | WB_CAND_ALPHA_VELOCITY};
  for (size_t r = 0; r < sizeof rules / sizeof rules[0]; r++) {
    wb_candidates *c = wb_candidates_create(rules[r], NULL);
    wb_candidates *l = wb_candidates_create(rules[r] | WB_CAND_LAGGED, NULL);
    assert_non_null(l);
    const int n = wb_candidates_count(c);
    assert_int_equal(wb_candidates_count(l), n + N_LAGGED);
    for (int j = 0; j < n; j++) {
      assert_string_equal(wb_candidates_name(l, j), wb_candidates_name(c, j));
      assert_int_equal(wb_candidates_id(l, j), wb_candidates_id(c, j));
      assert_false(wb_candidates_lagged(l, j));
    }
    long prev = wb_candidates_id(c, n - 1);
    assert_true(prev < WB_CAND_LAGGED_ID_BASE);
    for (int j = n; j < n + N_LAGGED; j++) {
      assert_true(wb_candidates_lagged(l, j));
      const long id = wb_candidates_id(l, j);
      assert_true(id > prev && id >= WB_CAND_LAGGED_ID_BASE);
      prev = id;
      assert_int_equal(wb_candidates_find_id(l, id), j);
      assert_int_equal(wb_candidates_find(l, wb_candidates_name(l, j)), j);
      const int t = wb_candidates_time_dim(l, j);
      assert_true(t == 0 || t == -1 || t == -2);
      int f[3];
      const int order = wb_candidates_factors(l, j, f);
      assert_true(order == 1 || order == 2);
      const int lag = f[order - 1] - NE;
      int in_set = 0;
      for (int k = 0; k < WB_LAGGED_ELEMENT_COUNT; k++) in_set |= wb_lagged_element(k) == lag;
      assert_true(in_set);
      char name[128];
      int len = snprintf(name, sizeof name, "%s(t-T/8)", wb_element_name(lag));
      if (order == 2) snprintf(name + len, sizeof name - (size_t)len, "*%s", wb_element_name(f[0]));
      assert_string_equal(wb_candidates_name(l, j), name);
      assert_int_equal(t, wb_element_time_dim(lag) + (order == 2 ? wb_element_time_dim(f[0]) : 0));
    }
    wb_candidates_destroy(l);
    wb_candidates_destroy(c);
  }
  wb_candidates *l = wb_candidates_create(WB_CAND_DEFAULT | WB_CAND_LAGGED, NULL);
  assert_int_equal(wb_candidates_count(l), 5615 + N_LAGGED);
  /* the rotational Wagner effect's lagged half: id 10^6 + 51·14 + 48 */
  const int j = wb_candidates_find(l, "omega_w,y(t-T/8)*sign(a_w,x)sqrt(|a_w,x|)");
  assert_true(j >= 0);
  assert_int_equal(wb_candidates_id(l, j), 1000762);
  assert_int_equal(wb_candidates_time_dim(l, j), -2);
  assert_int_equal(wb_candidates_length_dim2(l, j), 1);
  /* a lagged ψ or a_w is not in the set, nor a product over s⁻² */
  assert_int_equal(wb_candidates_find(l, "psi_w,y(t-T/8)"), -1);
  assert_int_equal(wb_candidates_find(l, "omega_w,y(t-T/8)*a_w,x"), -1);
  assert_int_equal(wb_lagged_element(WB_LAGGED_ELEMENT_COUNT), -1);
  wb_candidates_destroy(l);
}

/* Each lagged candidate's value is its lagged element at the state at
 * t_eq times its present element at the present state; the rotational
 * Wagner one by hand. wb_candidates_value has no lagged row: NAN. */
static void test_lagged_values(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(77);
  wb_candidates *l = wb_candidates_create(WB_CAND_DEFAULT | WB_CAND_LAGGED, ctx);
  const double p[3] = {0.0042, 0.0361, 0.0};
  const int jw = wb_candidates_find(l, "omega_w,y(t-T/8)*sign(a_w,x)sqrt(|a_w,x|)");
  for (int trial = 0; trial < 20; trial++) {
    wb_wing_state s, se;
    random_state(ctx, &s);
    random_state(ctx, &se);
    double e[NE], eq[NE], eq_full[NE];
    wb_elements_eval(&s, p, e, NULL);
    wb_elements_eval_lagged(&se, p, eq, NULL);
    wb_elements_eval(&se, p, eq_full, NULL);
    for (int k = 0; k < WB_LAGGED_ELEMENT_COUNT; k++) /* ω and v_b alone suffice */
      assert_true(eq[wb_lagged_element(k)] == eq_full[wb_lagged_element(k)]);
    for (int j = 5615; j < wb_candidates_count(l); j++) {
      int f[3];
      const int order = wb_candidates_factors(l, j, f);
      const double want = eq[f[order - 1] - NE] * (order == 2 ? e[f[0]] : 1.0);
      assert_true(wb_candidates_value_lagged(l, j, e, NULL, eq, NULL, NULL, NULL) == want);
      assert_true(isnan(wb_candidates_value(l, j, e, NULL, NULL)));
    }
    double v[3], a[3];
    wb_wing_state_point(&s, p, v, a);
    const double sq = a[0] >= 0 ? sqrt(a[0]) : -sqrt(-a[0]);
    assert_close(wb_candidates_value_lagged(l, jw, e, NULL, eq, NULL, NULL, NULL),
                 se.omega[1] * sq, 0.0, 1e-15);
    /* a present candidate ignores the lagged row */
    assert_true(wb_candidates_value_lagged(l, 100, e, NULL, NULL, NULL, NULL, NULL) ==
                wb_candidates_value(l, 100, e, NULL, NULL));
  }
  wb_candidates_destroy(l);
  wb_context_destroy(ctx);
}

/* The lagged candidates' gradients with respect to the present state's 12
 * scalars and the state at t_eq's 12 against central differences (the
 * t_eq gradient's ψ and a_b parts are 0: the lagged elements read ω and
 * v_b only). */
static void test_lagged_derivatives(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(4111);
  wb_candidates *l = wb_candidates_create(WB_CAND_DEFAULT | WB_CAND_LAGGED, ctx);
  const double p[3] = {0.0042, 0.0361, 0.0};
  double worst = 0.0;
  for (int trial = 0; trial < 6; trial++) {
    wb_wing_state s[2];
    random_state(ctx, &s[0]);
    random_state(ctx, &s[1]);
    double e[2][NE], de[2][NE * NS];
    wb_elements_eval(&s[0], p, e[0], de[0]);
    wb_elements_eval_lagged(&s[1], p, e[1], de[1]);
    for (int j = 5615; j < wb_candidates_count(l); j++) {
      double g[2][NS];
      wb_candidates_value_lagged(l, j, e[0], de[0], e[1], de[1], g[0], g[1]);
      for (int which = 0; which < 2; which++)
        for (int m = 0; m < NS; m++) {
          wb_wing_state sp[2] = {s[0], s[1]}, sm[2] = {s[0], s[1]};
          const double h = 1e-6 * fmax(1.0, fabs(*state_slot(&s[which], m)));
          *state_slot(&sp[which], m) += h;
          *state_slot(&sm[which], m) -= h;
          double ep[2][NE], em[2][NE];
          wb_elements_eval(&sp[0], p, ep[0], NULL);
          wb_elements_eval(&sm[0], p, em[0], NULL);
          wb_elements_eval_lagged(&sp[1], p, ep[1], NULL);
          wb_elements_eval_lagged(&sm[1], p, em[1], NULL);
          const double fd = (wb_candidates_value_lagged(l, j, ep[0], NULL, ep[1], NULL, NULL, NULL) -
                             wb_candidates_value_lagged(l, j, em[0], NULL, em[1], NULL, NULL, NULL)) /
                            (2.0 * h);
          /* floor as test_derivatives: 1e-4 of the largest h-normalized
           * |∂f/∂s_k| of this state */
          double gmax = 0.0;
          for (int k = 0; k < NS; k++)
            gmax = fmax(gmax, fabs(g[which][k]) * 1e-6 * fmax(1.0, fabs(*state_slot(&s[which], k))));
          const double err = wb_rel_err(g[which][m], fd, 1e-4 * gmax / h);
          worst = fmax(worst, err);
          if (err > 1e-5)
            fail_msg("d %s / d s%s%d: analytic %.10g, central %.10g", wb_candidates_name(l, j),
                     which ? "_eq" : "", m, g[which][m], fd);
          if (which == 1 && m >= 3 && m < 6) assert_true(g[1][m] == 0.0); /* ψ at t_eq */
          if (which == 1 && m >= 9) assert_true(g[1][m] == 0.0);          /* a_b at t_eq */
        }
    }
  }
  print_message("lagged candidates: worst relative derivative error %.3g\n", worst);
  assert_true(worst < 1e-5);
  wb_candidates_destroy(l);
  wb_context_destroy(ctx);
}

/* A planted lagged term, the rotational-Wagner-like product
 * ω_w,y(t_eq) sign(a_w,x) √|a_w,x|, beside two present ones, among 60
 * present candidates and 57 lagged ones: rows of random states and
 * states at t_eq, y = the planted columns standardized + conventional
 * feature + noise. The lagged term survives every seed near the top. */
static void test_lagged_planted(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(515);
  wb_model *model = wb_model_create(WB_MODEL_CONVENTIONAL, ctx);
  const int nb = wb_model_beta_count(model);
  wb_candidates *all = wb_candidates_create(WB_CAND_DEFAULT | WB_CAND_LAGGED, ctx);
  /* 60 present candidates spread, every fourth lagged one and the planted
   * one (a reduced run: the elimination's cost grows as n⁴) */
  const int np = 5615, jw = wb_candidates_find(all, "omega_w,y(t-T/8)*sign(a_w,x)sqrt(|a_w,x|)");
  int idx[60 + N_LAGGED], n = 0;
  for (int i = 0; i < 60; i++) idx[n++] = (int)((long)i * np / 60);
  for (int i = 0; i < N_LAGGED; i++)
    if (i % 4 == 0 || np + i == jw) idx[n++] = np + i;
  wb_candidates *c = wb_candidates_subset(all, n, idx, ctx);
  const int planted[3] = {wb_candidates_find(c, "omega_w,y(t-T/8)*sign(a_w,x)sqrt(|a_w,x|)"),
                          12, 40};
  assert_true(planted[0] >= 60);
  const double coef[3] = {0.8, 1.0, 0.7};
  const double p[3] = {0.004, 0.03, 0.0};
  wb_discover_data *d = wb_discover_data_create(model, p, ctx);
  enum { BLOCKS = 40, PER = 50, ROWS = BLOCKS * PER };
  double *E = malloc(sizeof *E * ROWS * NE), *Eq = malloc(sizeof *Eq * ROWS * NE);
  double *phi = malloc(sizeof *phi * ROWS * (size_t)nb), *y = calloc(ROWS, sizeof *y);
  for (int i = 0; i < ROWS; i++) {
    wb_wing_state s, se;
    random_state(ctx, &s);
    random_state(ctx, &se);
    wb_elements_eval(&s, p, E + (size_t)i * NE, NULL);
    wb_elements_eval_lagged(&se, p, Eq + (size_t)i * NE, NULL);
    for (int j = 0; j < nb; j++) phi[(size_t)i * nb + j] = wb_rand_normal(ctx);
  }
  for (int k = 0; k < 3; k++) {
    double m1 = 0.0, m2 = 0.0, *g = malloc(sizeof *g * ROWS);
    for (int i = 0; i < ROWS; i++) {
      g[i] = wb_candidates_value_lagged(c, planted[k], E + (size_t)i * NE, NULL,
                                        Eq + (size_t)i * NE, NULL, NULL, NULL);
      m1 += g[i];
      m2 += g[i] * g[i];
    }
    m1 /= ROWS;
    const double sd = sqrt(m2 / ROWS - m1 * m1);
    for (int i = 0; i < ROWS; i++) y[i] += coef[k] * (g[i] - m1) / sd;
    free(g);
  }
  for (int i = 0; i < ROWS; i++) y[i] += 0.3 * wb_rand_normal(ctx) + 0.3 * phi[(size_t)i * nb + 1];
  /* without the rows at t_eq, a lagged library is refused */
  wb_discover_data *plain = wb_discover_data_create(model, p, ctx);
  assert_int_equal(wb_discover_data_add(plain, PER, E, phi, y, 0, ctx), WB_OK);
  assert_int_equal(wb_discover_data_add(plain, PER, E + PER * NE, phi + PER * nb, y + PER, 1, ctx),
                   WB_OK);
  assert_null(wb_discover_data_elements_lagged(plain, 0));
  assert_null(wb_discover_create(c, plain, NULL, ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_UNSUPPORTED);
  wb_context_clear(ctx);
  wb_discover_data_destroy(plain);
  for (int b = 0; b < BLOCKS; b++)
    assert_int_equal(wb_discover_data_add_lagged(d, PER, E + (size_t)b * PER * NE,
                                                 Eq + (size_t)b * PER * NE,
                                                 phi + (size_t)b * PER * nb, y + b * PER, b, ctx),
                     WB_OK);
  for (int j = 0; j < NE; j++) assert_true(wb_discover_data_elements_lagged(d, 77)[j] == Eq[77 * NE + j]);
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.keep = 10;
  wb_discover *w = wb_discover_create(c, d, &o, ctx);
  assert_non_null(w);
  int worst_rank = 0;
  for (uint64_t seed = 1; seed <= 5; seed++) {
    wb_discover_result r;
    assert_int_equal(wb_discover_run(w, seed, &r, ctx), WB_OK);
    int rank = -1;
    for (int i = 0; i < r.count; i++)
      if (r.survivor[i] == planted[0]) rank = i + 1;
    if (rank < 0)
      fail_msg("seed %d: the planted lagged term eliminated at %ld", (int)seed,
               r.eliminated_at[planted[0]]);
    if (rank > worst_rank) worst_rank = rank;
    wb_discover_result_free(&r);
  }
  print_message("planted lagged term: worst rank %d of 10 over 5 seeds (%d candidates)\n",
                worst_rank, n);
  assert_true(worst_rank <= 3); /* the three planted terms carry the top ranks */
  wb_discover_destroy(w);
  wb_discover_data_destroy(d);
  free(E);
  free(Eq);
  free(phi);
  free(y);
  wb_candidates_destroy(c);
  wb_candidates_destroy(all);
  wb_model_destroy(model);
  wb_context_destroy(ctx);
}

/* wb_discover_ridge_physical: on noise-free rows y = c0 + Σ c_k θ_k of
 * two candidates and one conventional feature, the coefficients come back
 * in physical units (the standardization undone), the others ~0. */
static void test_ridge_physical(void **state) {
  (void)state;
  small s;
  int plant[2] = {12, 70};
  double coef[2] = {1.0, 0.6};
  small_make(&s, 120, 20, 50, 2, plant, coef, 0.0, 7);
  /* small_make: y = Σ coef_k (g_k − m_k)/sd_k + 0.3 φ_1 */
  const long rows = wb_discover_data_rows(s.data);
  double m[2] = {0, 0}, sd[2] = {0, 0};
  for (int k = 0; k < 2; k++) {
    double m2 = 0.0;
    for (long i = 0; i < rows; i++) {
      const double v = wb_candidates_value(s.cand, plant[k], wb_discover_data_elements(s.data, i),
                                           NULL, NULL);
      m[k] += v;
      m2 += v * v;
    }
    m[k] /= (double)rows;
    sd[k] = sqrt(m2 / (double)rows - m[k] * m[k]);
  }
  wb_discover_options o;
  wb_discover_options_default(&o);
  wb_discover *w = wb_discover_create(s.cand, s.data, &o, NULL);
  const int nc = wb_discover_data_conv_count(s.data);
  int cols[64], ncol = 0;
  for (int j = 0; j < nc; j++) cols[ncol++] = j;
  cols[ncol++] = nc + plant[0];
  cols[ncol++] = nc + plant[1];
  unsigned char train[8];
  for (int g = 0; g < 8; g++) train[g] = g < 4;
  double c[64], c0, lam;
  assert_int_equal(wb_discover_ridge_physical(w, ncol, cols, train, c, &c0, &lam, NULL), WB_OK);
  /* β index 1 (tc2 of the conventional model) is conventional column 0 (b0 left out) */
  assert_string_equal(wb_discover_data_conv_name(s.data, 0), wb_model_beta_name(s.model, 1));
  assert_close(c[0], 0.3, 1e-6, 0);
  for (int j = 1; j < nc; j++) assert_close(c[j], 0.0, 1e-6, 0);
  assert_close(c[nc], coef[0] / sd[0], 0, 1e-6);
  assert_close(c[nc + 1], coef[1] / sd[1], 0, 1e-6);
  assert_close(c0, -coef[0] * m[0] / sd[0] - coef[1] * m[1] / sd[1], 1e-6, 0);
  assert_int_equal(wb_discover_ridge_physical(w, ncol, cols, train, NULL, &c0, &lam, NULL),
                   WB_ERR_NULL);
  wb_discover_destroy(w);
  small_free(&s);
}

/* ---- the Gram pass in parts ---------------------------------------------------- */

/* The parts' passes side by side, each phase's quantities combined as
 * MPI_Allreduce would (sum or maximum, the same result left in every
 * part). Returns the status of the phase that failed, WB_OK at the end. */
static wb_status pass_in_parts(wb_discover **w, int np) {
  double *v[MAX_PARTS + 1];
  size_t n[MAX_PARTS + 1];
  wb_discover_combine how[MAX_PARTS + 1];
  for (;;) {
    wb_status st[MAX_PARTS + 1];
    for (int k = 0; k < np; k++) st[k] = wb_discover_next(w[k], &v[k], &n[k], &how[k], NULL);
    for (int k = 1; k < np; k++) assert_int_equal(st[k], st[0]); /* together */
    if (st[0] != WB_OK) return st[0];
    for (int k = 1; k < np; k++) {
      assert_true(n[k] == n[0]);
      assert_int_equal(how[k], how[0]);
      assert_int_equal(v[k] == NULL, v[0] == NULL);
    }
    if (!v[0]) return WB_OK;
    for (size_t i = 0; i < n[0]; i++) {
      double c = v[0][i];
      for (int k = 1; k < np; k++) c = how[0] == WB_DISCOVER_SUM ? c + v[k][i] : fmax(c, v[k][i]);
      for (int k = 0; k < np; k++) v[k][i] = c;
    }
  }
}

/* Three parts of the rows by block and an empty fourth give every part
 * the serial object's group Grams and prescaling to rounding, and the
 * serial elimination: the same ranking, with importances and errors
 * within 1e-9 relative (the largest differences seen are printed). λ is
 * the serial one but where two grid values tie to rounding in the
 * validation error (seen: 1e-15 against 6e-14, their errors equal to
 * 1e-14), which the errors' check covers. */
static void test_parts(void **state) {
  (void)state;
  small s;
  int plant[5] = {12, 47, 70, 101, 113};
  double coef[5] = {1.0, 0.8, 0.6, 0.9, 0.7};
  small_make_parts(&s, 120, 40, 50, 5, plant, coef, 0.3, 99, 3);
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.keep = 20;
  o.block_rows = 64;
  wb_discover *serial = wb_discover_create(s.cand, s.data, &o, NULL);
  assert_non_null(serial);
  wb_discover_data *empty = wb_discover_data_create(s.model, wb_discover_data_point(s.data), NULL);
  wb_discover *w[4];
  for (int k = 0; k < 4; k++) {
    w[k] = wb_discover_begin(s.cand, k < 3 ? s.part[k] : empty, &o, NULL);
    assert_non_null(w[k]);
  }
  wb_discover_result r0;
  assert_int_equal(wb_discover_run(w[0], 1, &r0, NULL), WB_ERR_DOMAIN); /* pass not done */
  assert_int_equal(pass_in_parts(w, 4), WB_OK);
  double *v;
  size_t n;
  wb_discover_combine how;
  assert_int_equal(wb_discover_next(w[0], &v, &n, &how, NULL), WB_ERR_DOMAIN);
  const int nc = wb_discover_columns(serial);
  const double *m0, *s0, *m1, *s1;
  wb_discover_prescale(serial, &m0, &s0);
  double dgram = 0.0, dscale = 0.0, dimp = 0.0, derr = 0.0;
  int flips = 0, steps = 0;
  for (int k = 0; k < 4; k++) {
    wb_discover_prescale(w[k], &m1, &s1);
    for (int j = 0; j < nc; j++) {
      assert_close(m1[j], m0[j], 1e-12 * s0[j], 1e-12);
      assert_close(s1[j], s0[j], 0.0, 1e-12);
      dscale = fmax(dscale, rel_diff(s1[j], s0[j]));
    }
    for (int g = 0; g < o.groups; g++) {
      long ra, rb;
      const double *cs0, *cs1, *xy0, *xy1;
      const double *G0 = wb_discover_group_gram(serial, g, &cs0, &xy0, &ra);
      const double *G1 = wb_discover_group_gram(w[k], g, &cs1, &xy1, &rb);
      assert_int_equal(ra, rb);
      for (int j = 0; j < nc; j++) {
        assert_close(cs1[j], cs0[j], 1e-9 * (double)ra, 0.0);
        assert_close(xy1[j], xy0[j], 1e-9 * (double)ra, 1e-10);
        for (int i = 0; i <= j; i++) {
          const size_t at = (size_t)j * (j + 1) / 2 + i; /* packed (discover.h) */
          assert_close(G1[at], G0[at], 1e-10 * (double)ra, 1e-10);
          dgram = fmax(dgram, fabs(G1[at] - G0[at]) / (double)ra);
        }
      }
    }
  }
  for (uint64_t seed = 1; seed <= 3; seed++) {
    wb_discover_result a, b;
    assert_int_equal(wb_discover_run(serial, seed, &a, NULL), WB_OK);
    assert_int_equal(wb_discover_run(w[(int)seed], seed, &b, NULL), WB_OK);
    assert_int_equal(a.count, b.count);
    assert_int_equal(a.steps, b.steps);
    for (int i = 0; i < a.count; i++) {
      assert_int_equal(a.survivor[i], b.survivor[i]);
      assert_close(b.importance[i], a.importance[i], 0.0, 1e-9);
      dimp = fmax(dimp, rel_diff(a.importance[i], b.importance[i]));
    }
    for (int i = 0; i < a.steps; i++) {
      assert_int_equal(a.history[i].remaining, b.history[i].remaining);
      flips += a.history[i].lambda != b.history[i].lambda; /* near ties, errors below */
      steps++;
      assert_close(b.history[i].train_error, a.history[i].train_error, 0.0, 1e-9);
      assert_close(b.history[i].validation_error, a.history[i].validation_error, 0.0, 1e-9);
      derr = fmax(derr, fmax(rel_diff(a.history[i].train_error, b.history[i].train_error),
                             rel_diff(a.history[i].validation_error, b.history[i].validation_error)));
    }
    wb_discover_result_free(&a);
    wb_discover_result_free(&b);
  }
  fprintf(stderr, "parts vs serial: Gram %.1e per row, scale %.1e, importance %.1e, error %.1e "
                  "(largest relative differences); lambda chosen differently in %d of %d steps\n",
          dgram, dscale, dimp, derr, flips, steps);
  assert_true(flips * 20 < steps);
  for (int k = 0; k < 4; k++) wb_discover_destroy(w[k]);
  wb_discover_destroy(serial);
  wb_discover_data_destroy(empty);
  small_free(&s);
}

/* Rows dealt one by one to groups (fewer blocks than groups) need one
 * part: every part fails in the same phase, and a pass with no rows at
 * all fails as wb_discover_create does. */
static void test_parts_refused(void **state) {
  (void)state;
  small s;
  int plant[1] = {3};
  double coef[1] = {1.0};
  small_make_parts(&s, 30, 6, 20, 1, plant, coef, 0.1, 5, 2);
  wb_discover_options o;
  wb_discover_options_default(&o);
  wb_discover *w[2];
  for (int k = 0; k < 2; k++) w[k] = wb_discover_begin(s.cand, s.part[k], &o, NULL);
  assert_int_equal(pass_in_parts(w, 2), WB_ERR_DOMAIN);
  for (int k = 0; k < 2; k++) wb_discover_destroy(w[k]);
  wb_discover *one = wb_discover_create(s.cand, s.data, &o, NULL); /* one part: dealt */
  assert_non_null(one);
  wb_discover_destroy(one);
  wb_discover_data *empty = wb_discover_data_create(s.model, wb_discover_data_point(s.data), NULL);
  for (int k = 0; k < 2; k++) w[k] = wb_discover_begin(s.cand, empty, &o, NULL);
  assert_int_equal(pass_in_parts(w, 2), WB_ERR_DOMAIN);
  for (int k = 0; k < 2; k++) wb_discover_destroy(w[k]);
  assert_null(wb_discover_create(s.cand, empty, &o, NULL));
  wb_discover_data_destroy(empty);
  small_free(&s);
}

/* split_rows: the groups follow data_seed (6 blocks for 8 groups: whole
 * blocks would deal the rows one by one, the same for every data_seed),
 * none is empty, and rows held in parts -- which whole blocks refuse with
 * fewer blocks than groups -- land where the serial run puts them: the
 * same group row counts and Grams to rounding. The elimination finds the
 * two planted candidates. */
static void test_split_rows(void **state) {
  (void)state;
  small s;
  int plant[2] = {7, 23};
  double coef[2] = {1.0, 0.7};
  small_make_parts(&s, 40, 6, 40, 2, plant, coef, 0.2, 17, 2);
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.keep = 5;
  o.block_rows = 32;
  o.split_rows = 1;
  wb_discover *serial = wb_discover_create(s.cand, s.data, &o, NULL);
  o.data_seed = 2;
  wb_discover *other = wb_discover_create(s.cand, s.data, &o, NULL);
  o.data_seed = 1;
  assert_non_null(serial);
  assert_non_null(other);
  long total = 0;
  int same_as_other = 1;
  for (int g = 0; g < o.groups; g++) {
    long rs, ro;
    (void)wb_discover_group_gram(serial, g, NULL, NULL, &rs);
    (void)wb_discover_group_gram(other, g, NULL, NULL, &ro);
    assert_true(rs > 0);
    total += rs;
    same_as_other &= rs == ro;
  }
  assert_int_equal(total, 240);
  assert_false(same_as_other);
  wb_discover *w[2];
  for (int k = 0; k < 2; k++) {
    w[k] = wb_discover_begin(s.cand, s.part[k], &o, NULL);
    assert_non_null(w[k]);
  }
  assert_int_equal(pass_in_parts(w, 2), WB_OK);
  const int nc = wb_discover_columns(serial);
  for (int g = 0; g < o.groups; g++) {
    long ra, rb;
    const double *G0 = wb_discover_group_gram(serial, g, NULL, NULL, &ra);
    const double *G1 = wb_discover_group_gram(w[1], g, NULL, NULL, &rb);
    assert_int_equal(ra, rb);
    for (int j = 0; j < nc; j++)
      for (int i = 0; i <= j; i++) {
        const size_t at = (size_t)j * (j + 1) / 2 + i;
        assert_close(G1[at], G0[at], 1e-10 * (double)ra, 1e-10);
      }
  }
  wb_discover_result r;
  assert_int_equal(wb_discover_run(serial, 1, &r, NULL), WB_OK);
  assert_int_equal(r.count, 5);
  int found = 0;
  for (int i = 0; i < 2; i++) found += r.survivor[i] == 7 || r.survivor[i] == 23;
  assert_int_equal(found, 2);
  wb_discover_result_free(&r);
  for (int k = 0; k < 2; k++) wb_discover_destroy(w[k]);
  wb_discover_destroy(other);
  wb_discover_destroy(serial);
  small_free(&s);
}

/* ---- twins ----------------------------------------------------------------------- */

/* wb_discover_correlation against the correlation computed from the rows
 * (raw Θ, two-pass mean and variance): within 1e-10 absolute, the Grams'
 * rounding at 600 rows. */
static void test_correlation(void **state) {
  (void)state;
  small s;
  int plant[1] = {9};
  double coef[1] = {1.0};
  small_make(&s, 40, 12, 50, 1, plant, coef, 0.1, 13);
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.groups = 4;
  wb_discover *w = wb_discover_create(s.cand, s.data, &o, NULL);
  assert_non_null(w);
  const int nc = wb_discover_data_conv_count(s.data);
  const long N = wb_discover_data_rows(s.data);
  int cols[12], m = 0;
  for (int j = 0; j < nc + 40 && m < 12; j += 4) cols[m++] = j; /* conventional and candidates */
  double r[144], mean[12], sd[12];
  assert_int_equal(wb_discover_correlation(w, m, cols, r, NULL), WB_OK);
  for (int a = 0; a < m; a++) {
    mean[a] = sd[a] = 0.0;
    for (long i = 0; i < N; i++) mean[a] += theta(&s, cols[a], i) / (double)N;
    for (long i = 0; i < N; i++) sd[a] += pow(theta(&s, cols[a], i) - mean[a], 2);
    sd[a] = sqrt(sd[a]);
  }
  for (int a = 0; a < m; a++)
    for (int b = 0; b < m; b++) {
      double c = 0.0;
      for (long i = 0; i < N; i++)
        c += (theta(&s, cols[a], i) - mean[a]) * (theta(&s, cols[b], i) - mean[b]);
      assert_close(r[a * m + b], c / (sd[a] * sd[b]), 1e-10, 0);
    }
  cols[0] = nc + 40; /* outside Θ */
  assert_int_equal(wb_discover_correlation(w, m, cols, r, NULL), WB_ERR_DOMAIN);
  wb_discover_destroy(w);
  small_free(&s);
}

static int cmp_int(const void *a, const void *b) {
  return (*(const int *)a > *(const int *)b) - (*(const int *)a < *(const int *)b);
}

/* A constructed twin: with ω_w,x and ω_w,z a thousandth of ω_w,y,
 * omega_w,y*|omega_w| and omega_w,y*|omega_w,y| are one column to
 * |r| > 0.999; the screen keeps the first (ranked first) and an unrelated
 * candidate, screens the second by the first, and screens nothing at 1. */
static void test_screen_twins(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(3);
  wb_model *m = wb_model_create(WB_MODEL_CONVENTIONAL, ctx);
  wb_candidates *all = wb_candidates_create(WB_CAND_DEFAULT, ctx);
  const char *names[3] = {"omega_w,y*|omega_w|", "cos(alpha_x)*a_w,z", "omega_w,y*|omega_w,y|"};
  int idx[3];
  for (int k = 0; k < 3; k++) assert_true((idx[k] = wb_candidates_find(all, names[k])) >= 0);
  qsort(idx, 3, sizeof *idx, cmp_int);
  wb_candidates *c = wb_candidates_subset(all, 3, idx, ctx);
  const double p[3] = {0.004, 0.03, 0.0};
  wb_discover_data *d = wb_discover_data_create(m, p, ctx);
  const int nb = wb_model_beta_count(m);
  enum { PER = 50 };
  double E[PER * NE], phi[PER * 16], y[PER];
  assert_true(nb <= 16);
  for (int b = 0; b < 16; b++) {
    for (int i = 0; i < PER; i++) {
      wb_wing_state ws = {0};
      for (int k = 0; k < 3; k++) {
        ws.omega[k] = 40 * (2 * wb_rand_uniform(ctx) - 1) * (k == 1 ? 1.0 : 1e-3);
        ws.psi[k] = 4000 * (2 * wb_rand_uniform(ctx) - 1);
        ws.v_b[k] = 2 * (2 * wb_rand_uniform(ctx) - 1);
        ws.a_b[k] = 20 * (2 * wb_rand_uniform(ctx) - 1);
      }
      wb_elements_eval(&ws, p, E + i * NE, NULL);
      for (int j = 0; j < nb; j++) phi[i * nb + j] = wb_rand_normal(ctx);
      y[i] = wb_rand_normal(ctx);
    }
    assert_int_equal(wb_discover_data_add(d, PER, E, phi, y, b, ctx), WB_OK);
  }
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.keep = 2;
  wb_discover *w = wb_discover_create(c, d, &o, ctx);
  if (!w) fail_msg("%s", wb_context_message(ctx));
  const int nc = wb_discover_data_conv_count(d);
  int cols[3]; /* in the order of names[]: the ranking */
  for (int k = 0; k < 3; k++) cols[k] = nc + wb_candidates_find(c, names[k]);
  double r[9], r_by[3];
  int by[3], kept;
  assert_int_equal(wb_discover_correlation(w, 3, cols, r, ctx), WB_OK);
  assert_true(r[2] > 0.999);
  assert_true(fabs(r[1]) < 0.5 && fabs(r[5]) < 0.5);
  assert_int_equal(wb_discover_screen(w, 3, cols, 0.99, by, r_by, &kept, ctx), WB_OK);
  assert_int_equal(kept, 2);
  assert_int_equal(by[0], -1);
  assert_int_equal(by[1], -1);
  assert_int_equal(by[2], 0);
  assert_close(r_by[2], r[2], 0, 1e-15);
  assert_int_equal(wb_discover_screen(w, 3, cols, 1.0, by, NULL, &kept, ctx), WB_OK);
  assert_int_equal(kept, 3);
  for (int a = 0; a < 3; a++) assert_int_equal(by[a], -1);
  assert_int_equal(wb_discover_screen(w, 3, cols, 0.0, by, NULL, &kept, NULL), WB_ERR_DOMAIN);
  assert_int_equal(wb_discover_screen(w, 3, cols, 1.5, by, NULL, &kept, NULL), WB_ERR_DOMAIN);
  wb_discover_destroy(w);
  wb_discover_data_destroy(d);
  wb_candidates_destroy(c);
  wb_candidates_destroy(all);
  wb_model_destroy(m);
  wb_context_destroy(ctx);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_counts),       cmocka_unit_test(test_names_and_rules),
      cmocka_unit_test(test_derivatives),  cmocka_unit_test(test_gram),
      cmocka_unit_test(test_ridge_direct), cmocka_unit_test(test_schedule),
      cmocka_unit_test(test_planted),      cmocka_unit_test(test_reproducible),
      cmocka_unit_test(test_cholesky_halves), cmocka_unit_test(test_pcg_halves),
      cmocka_unit_test(test_lambda_every), cmocka_unit_test(test_lambda_track),
      cmocka_unit_test(test_track_pcg),
      cmocka_unit_test(test_threads_and_store),
      cmocka_unit_test(test_spread),
      cmocka_unit_test(test_qsm_rows),     cmocka_unit_test(test_record_rows),
      cmocka_unit_test(test_export),       cmocka_unit_test(test_lagged_library),
      cmocka_unit_test(test_lagged_values), cmocka_unit_test(test_lagged_derivatives),
      cmocka_unit_test(test_lagged_planted), cmocka_unit_test(test_ridge_physical),
      cmocka_unit_test(test_parts),        cmocka_unit_test(test_parts_refused),
      cmocka_unit_test(test_split_rows),
      cmocka_unit_test(test_correlation), cmocka_unit_test(test_screen_twins),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
