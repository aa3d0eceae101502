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
  /* switch the Wagner terms on, so the t − T/8 history matters */
  double beta[64];
  int nb = wb_model_beta_count(m);
  assert_true(nb <= 64);
  memcpy(beta, wb_model_beta(m), sizeof(double) * (size_t)nb);
  const char *wagner[] = {"tc_ch_Wg1", "tc_ch_Wg2", "td_ch_Wg", "rc_ch_Wg"};
  for (int i = 0; i < 4; i++) {
    int j = wb_model_beta_index(m, wagner[i]);
    assert_true(j >= 0);
    beta[j] = 0.3 + 0.1 * i;
  }
  assert_int_equal(wb_model_set_beta(m, beta, ctx), WB_OK);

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

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_record_matches_parametric),
  };
  return cmocka_run_group_tests_name("qsm_record", tests, NULL, NULL);
}
