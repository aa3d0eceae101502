/* The wing-state table's public view (wingbeat/wing_state_table.h): after
 * an evaluation it holds exactly the poses, states and pivot positions that
 * wb_kinematics_pose / wb_record_pose and wb_wing_state_compute give at the
 * output times, for both wings, mirrored or not; bad arguments give NULL. */
#include "test_util.h"
#include "test_fixtures.h"

static void check_table(const wb_qsm *q, const wb_kinematics *k, const wb_record *r,
                        size_t row0, const double hinge[3], int steps) {
  for (int side = 0; side < 2; side++) {
    const wb_wing_state_table *T = wb_qsm_state_table(q, (wb_side)side);
    assert_non_null(T);
    assert_int_equal(wb_wing_state_table_steps(T), steps);
    const double *t = wb_wing_state_table_times(T);
    assert_ptr_equal(t, wb_qsm_output(q, (wb_side)side)->t);
    for (int i = 0; i < steps; i++) {
      double pose[WB_POSE_N];
      if (k)
        wb_kinematics_pose(k, (wb_side)side, t[i], pose, NULL);
      else
        assert_int_equal(wb_record_pose(r, (wb_side)side, row0 + (size_t)i, pose, NULL), WB_OK);
      const double *tp = wb_wing_state_table_pose(T, i);
      for (int c = 0; c < WB_POSE_N; c++) assert_close(tp[c], pose[c], 1e-300, 0);
      wb_wing_state s;
      assert_int_equal(wb_wing_state_compute(pose, (wb_side)side, hinge, &s), WB_OK);
      const wb_wing_state *ts = wb_wing_state_table_state(T, i);
      for (int c = 0; c < 3; c++) {
        assert_close(ts->omega[c], s.omega[c], 1e-300, 0);
        assert_close(ts->psi[c], s.psi[c], 1e-300, 0);
        assert_close(ts->v_b[c], s.v_b[c], 1e-300, 0);
        assert_close(ts->a_b[c], s.a_b[c], 1e-300, 0);
      }
      for (int c = 0; c < 9; c++) assert_close(ts->R[c], s.R[c], 1e-300, 0);
      const wb_wing_state *se = wb_wing_state_table_state_eq(T, i);
      assert_non_null(se);
      for (int c = 0; c < 3; c++) assert_true(isfinite(se->omega[c]) && isfinite(se->v_b[c]));
      const double *pv = wb_wing_state_table_pivot(T, i);
      assert_non_null(pv);
      for (int c = 0; c < 3; c++) assert_true(isfinite(pv[c]));
    }
    assert_null(wb_wing_state_table_pose(T, -1));
    assert_null(wb_wing_state_table_state(T, steps));
    assert_null(wb_wing_state_table_state_eq(T, steps));
    assert_null(wb_wing_state_table_pivot(T, steps));
  }
}

static void test_table_view(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_insect *ins = NULL;
  wb_kinematics *k = NULL;
  assert_int_equal(wb_insect_read("embedded:fruitfly/insect.ini", &ins, ctx), WB_OK);
  assert_int_equal(wb_kinematics_read("embedded:fruitfly/hover.ini", &k, ctx), WB_OK);
  wb_model *m = wb_test_literature_model(WB_MODEL_DATA_DRIVEN);
  wb_qsm *q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, 64, ctx);
  assert_non_null(q);
  const double hinge[3] = {0.0002, 0.0003, -0.0001};
  /* mirrored hover (the left wing's table is the right's copy) */
  assert_int_equal(wb_qsm_eval(q, k, hinge, 0.0013, 64, NULL, ctx), WB_OK);
  check_table(q, k, NULL, 0, hinge, 64);
  /* the t_eq state of a shifted table is the state T/8 earlier */
  const wb_wing_state_table *T = wb_qsm_state_table(q, WB_RIGHT);
  assert_ptr_equal(wb_wing_state_table_state_eq(T, 8), wb_wing_state_table_state(T, 0));
  /* asymmetric flight, 60 steps: both wings computed, t_eq states apart */
  wb_kinematics *ka = wb_kinematics_copy(k);
  wb_signal *lat = wb_signal_create_constant(0.2, ctx);
  assert_int_equal(wb_kinematics_set_body(ka, WB_BODY_LATERAL, lat, ctx), WB_OK);
  assert_int_equal(wb_qsm_eval(q, ka, hinge, 0.0, 60, NULL, ctx), WB_OK);
  check_table(q, ka, NULL, 0, hinge, 60);
  /* a tilted body at a constant attitude (its part of the chain kept for
   * the build), value and derivatives, and its pivot R_g,b h */
  wb_kinematics *kt = wb_kinematics_copy(ka);
  wb_signal *pitch = wb_signal_create_constant(0.3, ctx);
  wb_signal *roll = wb_signal_create_constant(-0.15, ctx);
  assert_int_equal(wb_kinematics_set_body(kt, WB_BODY_PITCH, pitch, ctx), WB_OK);
  assert_int_equal(wb_kinematics_set_body(kt, WB_BODY_ROLL, roll, ctx), WB_OK);
  assert_int_equal(wb_qsm_eval(q, kt, hinge, 0.0, 60, NULL, ctx), WB_OK);
  check_table(q, kt, NULL, 0, hinge, 60);
  const int params[2] = {0, 1};
  double ds[2 * WB_QSM_FIGURE_COUNT];
  wb_qsm_summary sum;
  assert_int_equal(wb_qsm_reserve_params(q, 2, ctx), WB_OK);
  assert_int_equal(wb_qsm_eval_derivatives(q, kt, hinge, 0.0, 60, params, 2, &sum, ds, ctx),
                   WB_OK);
  check_table(q, kt, NULL, 0, hinge, 60);
  /* R_g,b h, the left wing's in the mirrored world (roll negated) */
  for (int side = 0; side < 2; side++) {
    double Rp[9], Rr[9], Rpr[9], rh[3];
    wb_rot2(0.3, Rp);
    wb_rot1(side == WB_LEFT ? 0.15 : -0.15, Rr);
    for (int a = 0; a < 3; a++)
      for (int b = 0; b < 3; b++) {
        Rpr[3 * a + b] = 0.0;
        for (int c = 0; c < 3; c++) Rpr[3 * a + b] += Rp[3 * a + c] * Rr[3 * c + b];
      }
    for (int a = 0; a < 3; a++)
      rh[a] = Rpr[3 * a] * hinge[0] + Rpr[3 * a + 1] * hinge[1] + Rpr[3 * a + 2] * hinge[2];
    for (int i = 0; i < 60; i += 7)
      for (int c = 0; c < 3; c++)
        assert_close(wb_wing_state_table_pivot(wb_qsm_state_table(q, (wb_side)side), i)[c],
                     rh[c], 1e-18, 1e-14);
  }
  wb_signal_destroy(pitch);
  wb_signal_destroy(roll);
  wb_kinematics_destroy(kt);
  /* a record */
  wb_record *r = wb_record_create(80, ctx);
  wb_test_add_pose_columns(r, k, 80, 40, ctx);
  char f[32];
  snprintf(f, sizeof f, "%.17g", wb_kinematics_frequency(k));
  assert_int_equal(wb_record_set_meta(r, WB_META_FREQUENCY, f, ctx), WB_OK);
  assert_int_equal(wb_qsm_eval_record(q, r, 5, 40, hinge, NULL, ctx), WB_OK);
  check_table(q, NULL, r, 5, hinge, 40);
  /* a failed evaluation leaves the table empty */
  assert_int_not_equal(wb_qsm_eval(q, k, hinge, NAN, 64, NULL, ctx), WB_OK);
  assert_int_equal(wb_wing_state_table_steps(wb_qsm_state_table(q, WB_RIGHT)), 0);
  assert_null(wb_wing_state_table_times(wb_qsm_state_table(q, WB_RIGHT)));
  assert_null(wb_qsm_state_table(NULL, WB_RIGHT));
  assert_null(wb_qsm_state_table(q, (wb_side)2));
  assert_int_equal(wb_wing_state_table_steps(NULL), 0);
  wb_record_destroy(r);
  wb_signal_destroy(lat);
  wb_kinematics_destroy(ka);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_kinematics_destroy(k);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
}

/* The representative-point quantities against wb_wing_state_point, the
 * QSM's points, wb_reynolds and wb_alpha_x/_y (which may differ from the
 * evaluator's atan and sqrt forms in the last bits). */
static void check_points(const wb_qsm *q, double nu) {
  const wb_representative_points *rp = wb_qsm_points(q);
  const double *P[WB_TABLE_POINT_COUNT] = {rp->tc, rp->td, rp->wg, rp->tc_sp, rp->td_sp, rp->wg_sp};
  const double c = wb_wing_integrals_of(wb_qsm_wing(q))->mean_chord;
  for (int side = 0; side < 2; side++) {
    const wb_wing_state_table *T = wb_qsm_state_table(q, (wb_side)side);
    for (int i = 0; i < wb_wing_state_table_steps(T); i++)
      for (int pt = 0; pt < WB_TABLE_POINT_COUNT; pt++) {
        wb_point_state o;
        assert_int_equal(wb_wing_state_table_point(T, i, (wb_table_point)pt, &o), WB_OK);
        double v[3], a[3], re[3];
        wb_wing_state_point(wb_wing_state_table_state(T, i), P[pt], v, a);
        wb_reynolds(v, c, nu, re);
        for (int k = 0; k < 3; k++) {
          assert_close(o.v[k], v[k], 1e-300, 0);
          assert_close(o.a[k], a[k], 1e-12 * (1 + fabs(a[k])), 0);
        }
        assert_close(o.alpha_x, wb_alpha_x(v), 1e-15, 1e-14);
        assert_close(o.alpha_y, wb_alpha_y(v), 1e-15, 1e-14);
        assert_close(o.re, re[0], 0, 1e-15);
        assert_close(o.re_x, re[1], 0, 1e-15);
        assert_close(o.re_y, re[2], 0, 1e-15);
      }
  }
  const wb_wing_state_table *T = wb_qsm_state_table(q, WB_RIGHT);
  wb_point_state o;
  assert_int_equal(wb_wing_state_table_point(NULL, 0, WB_TABLE_POINT_TC, &o), WB_ERR_NULL);
  assert_int_equal(wb_wing_state_table_point(T, 0, WB_TABLE_POINT_TC, NULL), WB_ERR_NULL);
  assert_int_equal(wb_wing_state_table_point(T, -1, WB_TABLE_POINT_TC, &o), WB_ERR_DOMAIN);
  assert_int_equal(wb_wing_state_table_point(T, 0, WB_TABLE_POINT_COUNT, &o), WB_ERR_DOMAIN);
}

static void test_points(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_insect *ins = NULL;
  wb_kinematics *k = NULL;
  assert_int_equal(wb_insect_read("embedded:hawkmoth/insect.ini", &ins, ctx), WB_OK);
  assert_int_equal(wb_kinematics_read("embedded:hawkmoth/hover.ini", &k, ctx), WB_OK);
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m = wb_test_literature_model(kind ? WB_MODEL_DATA_DRIVEN : WB_MODEL_CONVENTIONAL);
    wb_qsm *q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, 48, ctx);
    assert_non_null(q);
    assert_int_equal(wb_qsm_eval(q, k, ins->hinge, 0.0, 48, NULL, ctx), WB_OK);
    check_points(q, ins->viscosity);
    wb_kinematics *ka = wb_kinematics_copy(k);
    wb_signal *lat = wb_signal_create_constant(0.4, ctx);
    assert_int_equal(wb_kinematics_set_body(ka, WB_BODY_LATERAL, lat, ctx), WB_OK);
    assert_int_equal(wb_qsm_eval(q, ka, ins->hinge, 0.0, 37, NULL, ctx), WB_OK);
    check_points(q, ins->viscosity);
    wb_signal_destroy(lat);
    wb_kinematics_destroy(ka);
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_kinematics_destroy(k);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
}

/* A table of its own equals the evaluator's at the evaluator's times, takes
 * explicit times, and rejects bad arguments. */
static void test_own_table(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_insect *ins = NULL;
  wb_kinematics *k = NULL;
  assert_int_equal(wb_insect_read("embedded:fruitfly/insect.ini", &ins, ctx), WB_OK);
  assert_int_equal(wb_kinematics_read("embedded:fruitfly/hover.ini", &k, ctx), WB_OK);
  wb_kinematics *ka = wb_kinematics_copy(k);
  wb_signal *roll = wb_signal_create_sinusoid(0.1, 0.2, 3.0, 0.4, ctx);
  assert_int_equal(wb_kinematics_set_body(ka, WB_BODY_ROLL, roll, ctx), WB_OK);
  /* asymmetric, the wings alike but in feathering (the evaluator computes
   * what they share once) */
  wb_kinematics *kb = wb_kinematics_copy(ka);
  assert_int_equal(wb_kinematics_set_symmetric(kb, 0, ctx), WB_OK);
  double *pb = malloc(sizeof(double) * (size_t)wb_kinematics_param_count(kb));
  assert_non_null(pb);
  wb_kinematics_get_params(kb, pb);
  const int jf = wb_kinematics_param_index(kb, "left.feathering.amplitude");
  assert_true(jf >= 0);
  pb[jf] *= 0.9;
  assert_int_equal(wb_kinematics_set_params(kb, pb, ctx), WB_OK);
  free(pb);
  wb_model *m = wb_test_literature_model(WB_MODEL_CONVENTIONAL);
  wb_qsm *q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, 64, ctx);
  wb_wing_state_table *own = wb_wing_state_table_create(64, ctx);
  assert_non_null(q);
  assert_non_null(own);
  const double t0 = 0.0021;
  for (int kk = 0; kk < 3; kk++) {
    const wb_kinematics *kin = kk == 2 ? kb : kk ? ka : k;
    for (int steps = 63; steps <= 64; steps++) {
      assert_int_equal(wb_qsm_eval(q, kin, ins->hinge, t0, steps, NULL, ctx), WB_OK);
      for (int side = 0; side < 2; side++) {
        const wb_wing_state_table *T = wb_qsm_state_table(q, (wb_side)side);
        assert_int_equal(wb_wing_state_table_build(own, kin, (wb_side)side, ins->hinge, t0,
                                                   steps, NULL, ctx), WB_OK);
        assert_int_equal(wb_wing_state_table_steps(own), steps);
        for (int i = 0; i < steps; i++) {
          assert_close(wb_wing_state_table_times(own)[i], wb_wing_state_table_times(T)[i],
                       1e-300, 0);
          for (int c = 0; c < WB_POSE_N; c++)
            assert_close(wb_wing_state_table_pose(own, i)[c], wb_wing_state_table_pose(T, i)[c],
                         1e-300, 0);
          const wb_wing_state *a = wb_wing_state_table_state(own, i),
                              *b = wb_wing_state_table_state(T, i);
          const wb_wing_state *ae = wb_wing_state_table_state_eq(own, i),
                              *be = wb_wing_state_table_state_eq(T, i);
          for (int c = 0; c < 3; c++) {
            assert_close(a->omega[c], b->omega[c], 1e-300, 0);
            assert_close(a->psi[c], b->psi[c], 1e-300, 0);
            assert_close(a->v_b[c], b->v_b[c], 1e-300, 0);
            assert_close(a->a_b[c], b->a_b[c], 1e-300, 0);
            assert_close(ae->omega[c], be->omega[c], 1e-300, 0);
            assert_close(ae->v_b[c], be->v_b[c], 1e-300, 0);
            assert_close(wb_wing_state_table_pivot(own, i)[c], wb_wing_state_table_pivot(T, i)[c],
                         1e-300, 0);
          }
        }
        wb_point_state o;
        assert_int_equal(wb_wing_state_table_point(own, 0, WB_TABLE_POINT_TC, &o),
                         WB_ERR_UNSUPPORTED);
      }
    }
  }
  /* explicit times: the pose and state there */
  const double times[3] = {0.0, 0.37 / 188.0, 1.9 / 188.0};
  assert_int_equal(wb_wing_state_table_build(own, ka, WB_LEFT, ins->hinge, NAN, 3, times, ctx),
                   WB_OK);
  for (int i = 0; i < 3; i++) {
    double pose[WB_POSE_N];
    wb_wing_state s;
    wb_kinematics_pose(ka, WB_LEFT, times[i], pose, NULL);
    assert_int_equal(wb_wing_state_compute(pose, WB_LEFT, ins->hinge, &s), WB_OK);
    assert_close(wb_wing_state_table_times(own)[i], times[i], 1e-300, 0);
    for (int c = 0; c < WB_POSE_N; c++)
      assert_close(wb_wing_state_table_pose(own, i)[c], pose[c], 1e-300, 0);
    for (int c = 0; c < 9; c++) assert_close(wb_wing_state_table_state(own, i)->R[c], s.R[c], 1e-300, 0);
    for (int c = 0; c < 3; c++)
      assert_close(wb_wing_state_table_state(own, i)->omega[c], s.omega[c], 1e-300, 0);
  }
  /* bad arguments leave it empty */
  assert_int_equal(wb_wing_state_table_build(own, ka, WB_LEFT, NULL, 0.0, 65, NULL, ctx),
                   WB_ERR_SIZE);
  assert_int_equal(wb_wing_state_table_steps(own), 0);
  assert_int_equal(wb_wing_state_table_build(own, ka, (wb_side)3, NULL, 0.0, 4, NULL, ctx),
                   WB_ERR_DOMAIN);
  assert_int_equal(wb_wing_state_table_build(own, NULL, WB_LEFT, NULL, 0.0, 4, NULL, ctx),
                   WB_ERR_NULL);
  const double bad[2] = {0.0, NAN};
  assert_int_equal(wb_wing_state_table_build(own, ka, WB_LEFT, NULL, 0.0, 2, bad, ctx),
                   WB_ERR_NONFINITE);
  assert_int_equal(wb_wing_state_table_build(own, ka, WB_LEFT, NULL, INFINITY, 2, NULL, ctx),
                   WB_ERR_NONFINITE);
  assert_int_equal(wb_wing_state_table_build((wb_wing_state_table *)wb_qsm_state_table(q, WB_RIGHT),
                                             k, WB_RIGHT, NULL, 0.0, 4, NULL, ctx),
                   WB_ERR_UNSUPPORTED);
  assert_null(wb_wing_state_table_create(0, ctx));
  wb_context_clear(ctx);
  wb_wing_state_table_destroy(NULL);
  wb_wing_state_table_destroy(own);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_signal_destroy(roll);
  wb_kinematics_destroy(ka);
  wb_kinematics_destroy(kb);
  wb_kinematics_destroy(k);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_table_view),
                                     cmocka_unit_test(test_points),
                                     cmocka_unit_test(test_own_table)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
