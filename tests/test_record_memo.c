/* What a flight record keeps when the QSM evaluates it (white box: the
 * record's memo of poses, data/record_impl.h, and of wing states,
 * qsm/wst_record.c): nothing the first time rows are evaluated, their wing
 * states and the record's poses the second time, read from then on. The
 * numbers of each path are test_qsm_record's. */
#include "test_util.h"
#include "test_fixtures.h"

#include "data/record_impl.h"
#include "qsm/wing_state_table_impl.h"

static int poses_kept(const wb_record *r) {
  return atomic_load(&((wb_record *)r)->jets) != NULL;
}

static void test_first_evaluation_keeps_nothing(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(5);
  wb_insect *insect = NULL;
  wb_kinematics *k = NULL;
  assert_int_equal(wb_insect_read("embedded:hawkmoth/insect.ini", &insect, ctx), WB_OK);
  assert_int_equal(wb_kinematics_read(insect->kinematics, &k, ctx), WB_OK);
  wb_model *m = wb_test_literature_model(WB_MODEL_CONVENTIONAL);
  const int per_beat = 120, steps = 150;
  const size_t rows = 3 * (size_t)per_beat, row0 = 37;
  wb_record *r = wb_record_create(rows, ctx);
  assert_non_null(r);
  char fbuf[32];
  snprintf(fbuf, sizeof fbuf, "%.17g", wb_kinematics_frequency(k));
  assert_int_equal(wb_record_set_meta(r, WB_META_FREQUENCY, fbuf, ctx), WB_OK);
  wb_test_add_pose_columns(r, k, rows, per_beat, ctx);
  wb_qsm *q = wb_qsm_create(m, insect->wing, insect->density, insect->viscosity, steps, ctx);
  assert_non_null(q);
  const double h[3] = {-0.002, 0.004, 0.001}, h2[3] = {0.001, 0.0, 0.0}, h3[3] = {0.0, 0.0, 0.0};
  wst_table tb;
  assert_true(wst_alloc(&tb, steps));

  /* the first evaluation: no poses kept, no wing states to copy */
  assert_int_equal(wb_qsm_eval_record(q, r, row0, steps, h, NULL, ctx), WB_OK);
  assert_false(poses_kept(r));
  /* the second reading of those rows keeps them, and the record's poses */
  assert_int_equal(wst_record_fill(&tb, r, row0, h, steps), 1);
  assert_true(poses_kept(r));
  assert_int_equal(wst_record_fill(&tb, r, row0, h, steps), 1);
  /* rows of a block no evaluation has read: not kept yet, then kept */
  assert_int_equal(wst_record_fill(&tb, r, 0, h, 40), 0);
  assert_int_equal(wst_record_fill(&tb, r, 0, h, 40), 1);
  /* another hinge has its own memo, a third none */
  assert_int_equal(wst_record_fill(&tb, r, row0, h2, steps), 0);
  assert_int_equal(wst_record_fill(&tb, r, row0, h2, steps), 1);
  assert_int_equal(wst_record_fill(&tb, r, row0, h3, steps), 0);
  assert_int_equal(wst_record_fill(&tb, r, row0, h3, steps), 0);
  /* a changed column drops both memos: read once again first */
  wb_record_column_data(r, 1)[row0] += 1e-3;
  assert_false(poses_kept(r));
  assert_int_equal(wst_record_fill(&tb, r, row0, h, steps), 0);
  assert_false(poses_kept(r));
  assert_int_equal(wb_qsm_eval_record(q, r, row0, steps, h, NULL, ctx), WB_OK);
  assert_true(poses_kept(r));

  wst_free(&tb);
  wb_qsm_destroy(q);
  wb_record_destroy(r);
  wb_model_destroy(m);
  wb_kinematics_destroy(k);
  wb_insect_destroy(insect);
  wb_context_destroy(ctx);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_first_evaluation_keeps_nothing),
  };
  return cmocka_run_group_tests_name("record_memo", tests, NULL, NULL);
}
