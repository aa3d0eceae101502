/* The QSM evaluated on a flight record (wb_qsm_eval_record) against the same
 * kinematics evaluated parametrically (wb_qsm_eval). */
#include "test_util.h"
#include "test_fixtures.h"

#include "wingbeat/wingbeat.h"

/* Samples `beats` wingbeats of k at `per_beat` rows each into a record with
 * every angle's rate and acceleration column. */
static wb_record *sample_record(const wb_kinematics *k, int beats, int per_beat,
                                wb_context *ctx) {
  const double f = wb_kinematics_frequency(k);
  const size_t rows = (size_t)beats * (size_t)per_beat;
  wb_record *r = wb_record_create(rows, ctx);
  assert_non_null(r);
  char fbuf[32];
  snprintf(fbuf, sizeof fbuf, "%.17g", f);
  assert_int_equal(wb_record_set_meta(r, WB_META_FREQUENCY, fbuf, ctx), WB_OK);
  /* time, right-wing angles (3 orders), body channels */
  wb_test_add_pose_columns(r, k, rows, per_beat, ctx);
  assert_int_equal(wb_record_check(r, ctx), WB_OK);
  return r;
}

/* The data-driven model's Wagner terms switched on, so that the t − T/8
 * history matters. */
static void wagner_on(wb_model *m, wb_context *ctx) {
  double beta[64];
  const int nb = wb_model_beta_count(m);
  assert_true(nb <= 64);
  memcpy(beta, wb_model_beta(m), sizeof(double) * (size_t)nb);
  const char *wagner[] = {"tc_ch_Wg1", "tc_ch_Wg2", "td_ch_Wg", "rc_ch_Wg"};
  for (int i = 0; i < 4; i++) {
    const int j = wb_model_beta_index(m, wagner[i]);
    assert_true(j >= 0);
    beta[j] = 0.3 + 0.1 * i;
  }
  assert_int_equal(wb_model_set_beta(m, beta, ctx), WB_OK);
}

static void test_record_matches_parametric(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(3);
  wb_insect *insect = NULL;
  wb_kinematics *k = NULL;
  wb_model *m = NULL;
  assert_int_equal(wb_insect_read("embedded:hawkmoth/insect.ini", &insect, ctx), WB_OK);
  assert_int_equal(wb_kinematics_read(insect->kinematics, &k, ctx), WB_OK);
  assert_int_equal(wb_model_read("embedded:models/data_driven.ini", &m, ctx), WB_OK);
  assert_int_equal(wb_model_read_coefficients(
                       m, "embedded:coefficients/data-driven-literature.ini", ctx),
                   WB_OK);
  wagner_on(m, ctx);

  const int per_beat = 200;
  wb_record *r = sample_record(k, 2, per_beat, ctx);
  wb_qsm *a = wb_qsm_create(m, insect->wing, insect->density, insect->viscosity, per_beat, ctx);
  wb_qsm *b = wb_qsm_create(m, insect->wing, insect->density, insect->viscosity, per_beat, ctx);
  assert_non_null(a);
  assert_non_null(b);
  const double T = 1.0 / wb_kinematics_frequency(k);
  wb_qsm_summary sa, sb;
  /* the second wingbeat: its t − T/8 history lies inside the record */
  assert_int_equal(wb_qsm_eval(a, k, NULL, T, per_beat, &sa, ctx), WB_OK);
  assert_int_equal(wb_qsm_eval_record(b, r, (size_t)per_beat, per_beat, NULL, &sb, ctx), WB_OK);
  double scale = 0.0;
  const wb_qsm_wing_output *oa = wb_qsm_output(a, WB_RIGHT), *ob = wb_qsm_output(b, WB_RIGHT);
  for (int i = 0; i < per_beat; i++) scale = fmax(scale, fabs(oa->Fz[i]));
  double worst = 0.0;
  for (int side = 0; side < 2; side++) {
    oa = wb_qsm_output(a, (wb_side)side);
    ob = wb_qsm_output(b, (wb_side)side);
    for (int i = 0; i < per_beat; i++) {
      assert_close(ob->t[i], oa->t[i], 1e-15, 1e-12);
      worst = fmax(worst, fabs(ob->Fz[i] - oa->Fz[i]) / scale);
      assert_close(ob->power[i], oa->power[i], 1e-12 * scale, 1e-9);
    }
  }
  print_message("record vs parametric F_z: worst |diff| / max|F_z| = %.3g\n", worst);
  assert_true(worst < 1e-9);
  assert_close(sb.lift, sa.lift, 0, 1e-9);
  assert_close(sb.power, sa.power, 0, 1e-9);

  /* rows outside the record are refused with the record named */
  assert_int_equal(wb_qsm_eval_record(b, r, (size_t)(2 * per_beat - 10), per_beat, NULL, &sb, ctx),
                   WB_ERR_SIZE);
  assert_non_null(strstr(wb_context_message(ctx), "outside the record"));
  assert_int_equal(wb_qsm_eval_record(b, NULL, 0, 1, NULL, &sb, ctx), WB_ERR_NULL);

  wb_qsm_destroy(a);
  wb_qsm_destroy(b);
  wb_record_destroy(r);
  wb_model_destroy(m);
  wb_kinematics_destroy(k);
  wb_insect_destroy(insect);
  wb_context_destroy(ctx);
}

/* A record of `rows` rows of k, wingbeat `per_beat` rows, with a moving
 * body and no rate columns (every derivative from the record's splines). */
static wb_record *moving_record(const wb_kinematics *k, size_t rows, int per_beat, int periodic,
                                wb_context *ctx) {
  static const char *const cols[] = {WB_COL_T,     WB_COL_RIGHT_POS, WB_COL_RIGHT_ELE,
                                     WB_COL_RIGHT_FEA, WB_COL_SP,   WB_COL_ROLL,
                                     WB_COL_PITCH, WB_COL_YAW,       WB_COL_V_FWD,
                                     WB_COL_V_LAT, WB_COL_V_VERT};
  const double f = wb_kinematics_frequency(k), w = 2.0 * M_PI * f;
  wb_record *r = wb_record_create(rows, ctx);
  assert_non_null(r);
  char fbuf[32];
  snprintf(fbuf, sizeof fbuf, "%.17g", f);
  assert_int_equal(wb_record_set_meta(r, WB_META_FREQUENCY, fbuf, ctx), WB_OK);
  if (periodic) assert_int_equal(wb_record_set_meta(r, WB_META_PERIODIC, "1", ctx), WB_OK);
  for (int j = 0; j < 11; j++)
    assert_int_equal(wb_record_add_column(r, cols[j], NULL, NULL, ctx), WB_OK);
  for (size_t i = 0; i < rows; i++) {
    double t = (double)i / (per_beat * f), p[WB_POSE_N];
    wb_kinematics_pose(k, WB_RIGHT, t, p, NULL);
    const double v[11] = {t, p[WB_POSE_POS], p[WB_POSE_ELE], p[WB_POSE_FEA], p[WB_POSE_SP],
                          0.03 * sin(w * t / 3), 0.3 + 0.02 * cos(w * t), -0.01 * t,
                          1.0 + 0.1 * t, 0.2 * sin(w * t / 5), 0.05 * sin(2 * w * t)};
    for (int j = 0; j < 11; j++) wb_record_column_data(r, j)[i] = v[j];
  }
  return r;
}

/* Everything an evaluation leaves, per wing: the outputs, the features and
 * the wing-state table. */
typedef struct eval_copy {
  double *v;
  size_t n;
} eval_copy;

static void push(eval_copy *c, const void *src, size_t bytes) {
  c->v = realloc(c->v, c->n + bytes);
  assert_non_null(c->v);
  memcpy((char *)c->v + c->n, src, bytes);
  c->n += bytes;
}

static eval_copy snapshot(const wb_qsm *q, int steps) {
  eval_copy c = {NULL, 0};
  const int nt = wb_model_term_count(wb_qsm_model_const(q));
  const int nb = wb_model_beta_count(wb_qsm_model_const(q));
  const int ng = wb_model_group_count(wb_qsm_model_const(q));
  const size_t n = (size_t)steps, d = sizeof(double);
  for (int side = 0; side < 2; side++) {
    const wb_qsm_wing_output *o = wb_qsm_output(q, (wb_side)side);
    push(&c, o->t, n * d);
    push(&c, o->Fz, n * d);
    push(&c, o->F_global, 3 * n * d);
    push(&c, o->M_hinge, 3 * n * d);
    push(&c, o->power, n * d);
    push(&c, o->term, (size_t)nt * n * d);
    push(&c, o->inertial_power, n * d);
    const double *phi = NULL, *re = NULL;
    int ns = 0;
    assert_int_equal(wb_qsm_features(q, (wb_side)side, &phi, &re, &ns), WB_OK);
    assert_int_equal(ns, steps);
    push(&c, phi, (size_t)nb * n * d);
    push(&c, re, (size_t)ng * n * d);
    const wb_wing_state_table *T = wb_qsm_state_table(q, (wb_side)side);
    for (int i = 0; i < steps; i++) {
      push(&c, wb_wing_state_table_pose(T, i), WB_POSE_N * d);
      push(&c, wb_wing_state_table_state(T, i), sizeof(wb_wing_state));
      push(&c, wb_wing_state_table_state_eq(T, i), sizeof(wb_wing_state));
      push(&c, wb_wing_state_table_pivot(T, i), 3 * d);
    }
  }
  return c;
}

/* The wing states a record keeps (qsm/wst_record.c) give every output of
 * the path without them to the last bit: each model, with the Wagner terms
 * on, periodic or not, over rows that start and end inside the memo's
 * blocks, evaluated a first time (nothing kept), a second (the states
 * kept) and a third (copied); the path without is the one a record takes
 * for a hinge beyond the ones it keeps (WST_RECORD_HINGES = 2). */
static void test_record_memo_bits(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(5);
  wb_insect *insect = NULL;
  wb_kinematics *k = NULL;
  assert_int_equal(wb_insect_read("embedded:hawkmoth/insect.ini", &insect, ctx), WB_OK);
  assert_int_equal(wb_kinematics_read(insect->kinematics, &k, ctx), WB_OK);
  static const char *const models[2][2] = {
      {"embedded:models/conventional.ini", "embedded:coefficients/conventional-literature.ini"},
      {"embedded:models/data_driven.ini", "embedded:coefficients/data-driven-literature.ini"}};
  const int per_beat = 120, steps = 150;
  const size_t rows = 3 * (size_t)per_beat, row0 = 37;
  const double hinges[3][3] = {{0.0, 0.0, 0.0}, {-0.002, 0.004, 0.001}, {0.001, 0.003, -0.002}};
  for (int mk = 0; mk < 2; mk++)
    for (int periodic = 0; periodic < 2; periodic++) {
      wb_model *m = NULL;
      assert_int_equal(wb_model_read(models[mk][0], &m, ctx), WB_OK);
      assert_int_equal(wb_model_read_coefficients(m, models[mk][1], ctx), WB_OK);
      if (mk == 1) wagner_on(m, ctx);
      /* one evaluator per path, so that no path reads what another left */
      wb_qsm *q = wb_qsm_create(m, insect->wing, insect->density, insect->viscosity, steps, ctx);
      wb_qsm *qm = wb_qsm_create(m, insect->wing, insect->density, insect->viscosity, steps, ctx);
      assert_non_null(q);
      assert_non_null(qm);
      wb_record *r = moving_record(k, rows, per_beat, periodic, ctx);
      wb_qsm_summary s_row, s_memo, s_again, s_kept;
      /* the per-row path: two hinges kept, the third one not */
      for (int h = 0; h < 2; h++)
        assert_int_equal(wb_qsm_eval_record(q, r, row0, steps, hinges[h], NULL, ctx), WB_OK);
      assert_int_equal(wb_qsm_eval_record(q, r, row0, steps, hinges[2], &s_row, ctx), WB_OK);
      eval_copy a = snapshot(q, steps);
      /* the memo: built by the second evaluation of a copy, read by the next */
      wb_record *c = wb_record_copy(r, ctx);
      assert_non_null(c);
      assert_int_equal(wb_qsm_eval_record(qm, c, row0, steps, hinges[2], &s_memo, ctx), WB_OK);
      eval_copy b = snapshot(qm, steps);
      /* other rows in between (the table then holds other numbers) */
      assert_int_equal(wb_qsm_eval_record(qm, c, rows - steps, steps, hinges[2], NULL, ctx), WB_OK);
      assert_int_equal(wb_qsm_eval_record(qm, c, row0, steps, hinges[2], &s_again, ctx), WB_OK);
      eval_copy e = snapshot(qm, steps);
      assert_int_equal(wb_qsm_eval_record(qm, c, rows - steps, steps, hinges[2], NULL, ctx), WB_OK);
      assert_int_equal(wb_qsm_eval_record(qm, c, row0, steps, hinges[2], &s_kept, ctx), WB_OK);
      eval_copy f = snapshot(qm, steps);
      assert_int_equal(a.n, b.n);
      assert_int_equal(a.n, e.n);
      assert_int_equal(a.n, f.n);
      assert_memory_equal(a.v, b.v, a.n);
      assert_memory_equal(a.v, e.v, a.n);
      assert_memory_equal(a.v, f.v, a.n);
      assert_memory_equal(&s_row, &s_memo, sizeof s_row);
      assert_memory_equal(&s_row, &s_again, sizeof s_row);
      assert_memory_equal(&s_row, &s_kept, sizeof s_row);
      /* a changed column drops the memo: the next evaluation sees it */
      wb_record_column_data(c, 1)[row0 + 5] += 0.01;
      assert_int_equal(wb_qsm_eval_record(qm, c, row0, steps, hinges[2], &s_again, ctx), WB_OK);
      assert_true(s_again.lift != s_row.lift);
      free(a.v);
      free(b.v);
      free(e.v);
      free(f.v);
      wb_record_destroy(c);
      wb_record_destroy(r);
      wb_qsm_destroy(q);
      wb_qsm_destroy(qm);
      wb_model_destroy(m);
    }
  wb_kinematics_destroy(k);
  wb_insect_destroy(insect);
  wb_context_destroy(ctx);
}

/* Left-wing angle columns of their own: the right wing's, scaled and
 * shifted, so that the sides' poses differ. */
static void add_left_wing(wb_record *r, wb_context *ctx) {
  static const char *const right[3] = {WB_COL_RIGHT_POS, WB_COL_RIGHT_ELE, WB_COL_RIGHT_FEA};
  static const char *const left[3] = {WB_COL_LEFT_POS, WB_COL_LEFT_ELE, WB_COL_LEFT_FEA};
  const size_t rows = wb_record_rows(r);
  double *v = malloc(sizeof *v * rows);
  assert_non_null(v);
  for (int a = 0; a < 3; a++) {
    const double *x = wb_record_column_by_name(r, right[a]);
    for (size_t i = 0; i < rows; i++) v[i] = 0.9 * x[i] + 0.01 * (a + 1);
    assert_int_equal(wb_record_add_column(r, left[a], v, NULL, ctx), WB_OK);
  }
  free(v);
}

/* Rows [row0, row0 + steps) of r evaluated by q: what it leaves. */
static eval_copy eval_rows(wb_qsm *q, const wb_record *r, size_t row0, int steps,
                           const double hinge[3], wb_context *ctx) {
  wb_qsm_summary s;
  if (wb_qsm_eval_record(q, r, row0, steps, hinge, &s, ctx) != WB_OK)
    fail_msg("rows %zu + %d: %s", row0, steps, wb_context_message(ctx));
  eval_copy c = snapshot(q, steps);
  push(&c, &s, sizeof s);
  return c;
}

/* The table of q's last evaluation, rows [row0, row0 + steps) of a copy
 * of r, against the public per-row functions on r: poses, states and the
 * rates at t_eq. */
static void check_rows(const wb_qsm *q, const wb_record *r, size_t row0, int steps,
                       const double hinge[3], double lag, wb_context *ctx) {
  for (int side = 0; side < 2; side++) {
    const wb_wing_state_table *T = wb_qsm_state_table(q, (wb_side)side);
    for (int i = 0; i < steps; i++) {
      double p[WB_POSE_N], pe[WB_POSE_N];
      wb_wing_state st, se;
      assert_int_equal(wb_record_pose(r, (wb_side)side, row0 + (size_t)i, p, ctx), WB_OK);
      assert_int_equal(wb_record_pose_lagged(r, (wb_side)side, row0 + (size_t)i, lag, pe, ctx),
                       WB_OK);
      assert_int_equal(wb_wing_state_compute(p, (wb_side)side, hinge, &st), WB_OK);
      assert_int_equal(wb_wing_state_compute(pe, (wb_side)side, hinge, &se), WB_OK);
      const wb_wing_state *ts = wb_wing_state_table_state(T, i);
      const wb_wing_state *te = wb_wing_state_table_state_eq(T, i);
      assert_memory_equal(wb_wing_state_table_pose(T, i), p, sizeof p);
      assert_memory_equal(ts, &st, sizeof st);
      /* at t_eq the table keeps the rates: ω_b,w, ω_b, ω_w and v_b */
      assert_memory_equal(te->omega_bw, se.omega_bw, 9 * sizeof(double));
      assert_memory_equal(te->v_b, se.v_b, 3 * sizeof(double));
    }
  }
}

static void assert_same(eval_copy a, eval_copy b) {
  assert_int_equal(a.n, b.n);
  assert_memory_equal(a.v, b.v, a.n);
}

/* A record's evaluations against the per-row path, to the last bit: the
 * first (no memo: the poses built block by block into the evaluator's
 * table, those at t_eq read from it and from a few spline blocks built
 * beyond it), the second (which keeps the wing states and the record's
 * poses), the third (which copies them) and the first on a copy whose
 * poses a pose call has kept. The per-row path: a copy with a non-finite
 * value in a row far from the rows evaluated, posed once beforehand, keeps
 * a memo of poses that has none (the row's spline failed; with rate
 * columns the row fails no spline, and the copy's poses are kept), so that
 * its evaluation poses every row by its own call; and the first
 * evaluation's table equals what the public per-row functions give
 * (wb_record_pose, wb_record_pose_lagged, wb_wing_state_compute). Periodic or not, with
 * spline derivatives or rate columns, with left-wing columns or without,
 * over rows that start and end on and off the blocks (spline blocks of 40
 * rows, memo blocks of 32), whose t − T/8 reaches before them or (periodic)
 * wraps beyond them, and, with 2000 rows a wingbeat, lags beyond the
 * spline blocks an evaluation keeps. */
static void test_record_first_eval_bits(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(5);
  wb_insect *insect = NULL;
  wb_kinematics *k = NULL;
  wb_model *m = NULL;
  assert_int_equal(wb_insect_read("embedded:hawkmoth/insect.ini", &insect, ctx), WB_OK);
  assert_int_equal(wb_kinematics_read(insect->kinematics, &k, ctx), WB_OK);
  assert_int_equal(wb_model_read("embedded:models/data_driven.ini", &m, ctx), WB_OK);
  assert_int_equal(
      wb_model_read_coefficients(m, "embedded:coefficients/data-driven-literature.ini", ctx),
      WB_OK);
  const double hinge[3] = {-0.002, 0.004, 0.001};
  const double lag = 0.125 / wb_kinematics_frequency(k);
  /* one evaluator per path, each kept for its path: what one leaves is
   * not another's */
  enum { PATHS = 5, MAX_STEPS = 280 };
  wb_qsm *q[PATHS];
  for (int i = 0; i < PATHS; i++) {
    q[i] = wb_qsm_create(m, insect->wing, insect->density, insect->viscosity, MAX_STEPS, ctx);
    assert_non_null(q[i]);
  }
  /* rows per wingbeat, first row, steps (3 wingbeats) */
  static const struct { int per_beat; size_t row0; int steps; } cases[] = {
      {120, 37, 150}, {120, 0, 150}, {120, 200, 160}, {120, 120, 60},
      {120, 160, 7},  {120, 64, 96}, {2000, 2100, 280}};
  const int ncases = (int)(sizeof cases / sizeof cases[0]);
  for (int periodic = 0; periodic < 2; periodic++)
    for (int rates = 0; rates < 2; rates++)
      for (int left = 0; left < 2; left++)
        for (int cs = 0; cs < ncases; cs++) {
          const int per_beat = cases[cs].per_beat, steps = cases[cs].steps;
          const size_t rows = 3 * (size_t)per_beat, row0 = cases[cs].row0;
          if (per_beat > 120 && (rates || left) && periodic) continue; /* enough cases of it */
          wb_record *r = moving_record(k, rows, per_beat, periodic, ctx);
          if (left) add_left_wing(r, ctx);
          if (rates) assert_int_equal(wb_record_derive_rates(r, ctx), WB_OK);
          /* the per-row path */
          wb_record *bad = wb_record_copy(r, ctx);
          assert_non_null(bad);
          const size_t far = row0 > rows - (row0 + (size_t)steps) ? 0 : rows - 1;
          wb_record_column_data(bad, wb_record_find_column(bad, WB_COL_V_LAT))[far] = NAN;
          double p[WB_POSE_N];
          /* with rate columns no spline reads the row: its pose is kept */
          assert_int_equal(wb_record_pose(bad, WB_RIGHT, far, p, ctx) == WB_OK, rates);
          eval_copy ref = eval_rows(q[0], bad, row0, steps, hinge, ctx);
          /* first, second and third evaluation of a copy */
          wb_record *c = wb_record_copy(r, ctx);
          assert_non_null(c);
          for (int n = 1; n <= 3; n++) {
            eval_copy e = eval_rows(q[n], c, row0, steps, hinge, ctx);
            assert_same(ref, e);
            free(e.v);
          }
          /* the first evaluation after a pose call kept the poses */
          wb_record *posed = wb_record_copy(r, ctx);
          assert_non_null(posed);
          assert_int_equal(wb_record_pose(posed, WB_LEFT, rows / 2, p, ctx), WB_OK);
          eval_copy e = eval_rows(q[4], posed, row0, steps, hinge, ctx);
          assert_same(ref, e);
          free(e.v);
          check_rows(q[1], bad, row0, steps, hinge, lag, ctx);
          free(ref.v);
          wb_record_destroy(posed);
          wb_record_destroy(c);
          wb_record_destroy(bad);
          wb_record_destroy(r);
        }
  for (int i = 0; i < PATHS; i++) wb_qsm_destroy(q[i]);
  wb_model_destroy(m);
  wb_kinematics_destroy(k);
  wb_insect_destroy(insect);
  wb_context_destroy(ctx);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_record_matches_parametric),
      cmocka_unit_test(test_record_memo_bits),
      cmocka_unit_test(test_record_first_eval_bits),
  };
  return cmocka_run_group_tests_name("qsm_record", tests, NULL, NULL);
}
