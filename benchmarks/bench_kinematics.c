/* Kinematics cost per time step: pose (waveforms, chain rule) and wing state
 * (rotations, ω, ψ, pivot velocity and acceleration), with and without
 * parameter derivatives, for the shipped hawkmoth hover. One core.
 * The state_only figures time wb_wing_state_compute alone on poses computed
 * beforehand: the hover itself (body at rest) and the same wing motion on a
 * tilted, turning body (the full seven-joint chain and a hinge offset).
 * The record_pose figures time the record→pose bridge (wingbeat/record.h)
 * on a flight record of the same wing motion on a moving body (the
 * parametric kinematics below, sampled) without rate columns (2000 rows,
 * ten channels whose derivatives come from splines): a pose per row, a
 * lagged pose per row (Wagner's T/8, two poses and an interpolation), and
 * the first pose of a fresh copy (which builds the record's splines).
 * The qsm_ figures time the QSM on that record against the QSM on the
 * parametric kinematics it was sampled from, per step of one wingbeat
 * (1000 steps, both wings computed on both sides: the conventional model
 * with literature coefficients and the hawkmoth's wing). The two sides do
 * the same work: the parametric side is the hover's wing motion as
 * asymmetric kinematics (which the evaluator does not mirror, as it does
 * not mirror a record) on the record's moving body (roll, pitch, forward
 * and vertical speed as sinusoids), so that, as for a record, the states
 * at t − T/8 are computed and not a shift of the table (the level hover
 * would have them as a shift: half the states). qsm_record_us_per_step
 * (wb_qsm_eval_record of the record's second wingbeat, on a fresh copy
 * each repeat, so that it includes building the splines of its rows),
 * qsm_kinematics_us_per_step (wb_qsm_eval), their ratio
 * qsm_record_over_kinematics, qsm_record_again_us_per_step (the same rows
 * evaluated a second time, which keeps the record's poses, splines of
 * every row, and the wing states of the rows evaluated) and its ratio
 * qsm_record_again_over_kinematics, and qsm_record_memo_us_per_step (a
 * third time: the kept wing states copied) and its ratio
 * qsm_record_memo_over_kinematics. qsm_record_whole_us_per_step is the
 * first evaluation of every row of a fresh copy (both wingbeats, one
 * wb_qsm_eval_record each, as discovery and `dataset reference` evaluate a
 * record) per row, and qsm_record_whole_over_kinematics its ratio to
 * qsm_kinematics_us_per_step. A first evaluation keeps nothing with the
 * record; the second writes fresh memory (the record's poses, 216 B per
 * row, and the wing-state memo, 672 B per row evaluated): on a machine
 * where a page fault is slow, the first touch of those pages can cost more
 * than the arithmetic.
 * Usage: bench_kinematics [repeats] */
#include <math.h>
#include <stdlib.h>

#include "bench_util.h"
#include "wingbeat/wingbeat.h"

#define TWO_PI 6.28318530717958647692

/* The qsm_ figures (above) on the record r of one wingbeat per `per_beat`
 * rows, sampled from ka. */
static int qsm_figures(const wb_kinematics *ka, const wb_record *r, int per_beat, int repeats,
                       wb_context *ctx) {
  wb_insect *ins = NULL;
  wb_model *m = NULL;
  if (wb_insect_read("embedded:hawkmoth/insect.ini", &ins, ctx) != WB_OK ||
      wb_model_read("embedded:models/conventional.ini", &m, ctx) != WB_OK ||
      wb_model_read_coefficients(m, "embedded:coefficients/conventional-literature.ini", ctx) !=
          WB_OK)
    return 1;
  wb_qsm *q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, per_beat, ctx);
  if (!q) return 1;
  double *t_rec = malloc(sizeof(double) * (size_t)repeats);
  double *t_kin = malloc(sizeof(double) * (size_t)repeats);
  double *ratio = malloc(sizeof(double) * (size_t)repeats);
  double *t_memo = malloc(sizeof(double) * (size_t)repeats);
  double *ratio_memo = malloc(sizeof(double) * (size_t)repeats);
  double *t_kept = malloc(sizeof(double) * (size_t)repeats);
  double *ratio_kept = malloc(sizeof(double) * (size_t)repeats);
  double *t_whole = malloc(sizeof(double) * (size_t)repeats);
  double *ratio_whole = malloc(sizeof(double) * (size_t)repeats);
  const size_t rows = wb_record_rows(r);
  const double hinge[3] = {0.0, 0.0, 0.0};
  for (int rep = 0; rep < repeats; rep++) {
    wb_record *fresh = wb_record_copy(r, ctx);
    if (!fresh) return 1;
    double t0 = bench_now();
    if (wb_qsm_eval_record(q, fresh, (size_t)per_beat, per_beat, hinge, NULL, ctx) != WB_OK)
      return 1;
    double t1 = bench_now();
    if (wb_qsm_eval(q, ka, hinge, 1.0 / wb_kinematics_frequency(ka), per_beat, NULL, ctx) != WB_OK)
      return 1;
    double t2 = bench_now();
    if (wb_qsm_eval_record(q, fresh, (size_t)per_beat, per_beat, hinge, NULL, ctx) != WB_OK)
      return 1;
    double t3 = bench_now();
    if (wb_qsm_eval_record(q, fresh, (size_t)per_beat, per_beat, hinge, NULL, ctx) != WB_OK)
      return 1;
    double t3k = bench_now();
    wb_record_destroy(fresh);
    if (!(fresh = wb_record_copy(r, ctx))) return 1;
    double t4 = bench_now();
    for (size_t row0 = 0; row0 < rows; row0 += (size_t)per_beat) {
      const int n = rows - row0 < (size_t)per_beat ? (int)(rows - row0) : per_beat;
      if (wb_qsm_eval_record(q, fresh, row0, n, hinge, NULL, ctx) != WB_OK) return 1;
    }
    double t5 = bench_now();
    wb_record_destroy(fresh);
    t_rec[rep] = (t1 - t0) / per_beat;
    t_kin[rep] = (t2 - t1) / per_beat;
    t_memo[rep] = (t3 - t2) / per_beat;
    t_kept[rep] = (t3k - t3) / per_beat;
    t_whole[rep] = (t5 - t4) / (double)rows;
    ratio[rep] = t_rec[rep] / t_kin[rep];
    ratio_memo[rep] = t_memo[rep] / t_kin[rep];
    ratio_kept[rep] = t_kept[rep] / t_kin[rep];
    ratio_whole[rep] = t_whole[rep] / t_kin[rep];
  }
  bench_report_us("kinematics.qsm_record_us_per_step", t_rec, repeats);
  bench_report_us("kinematics.qsm_kinematics_us_per_step", t_kin, repeats);
  bench_report_us("kinematics.qsm_record_again_us_per_step", t_memo, repeats);
  bench_report_us("kinematics.qsm_record_memo_us_per_step", t_kept, repeats);
  double med, spread;
  bench_stats(ratio, repeats, &med, &spread);
  bench_report("kinematics.qsm_record_over_kinematics", med, "ratio", repeats, spread);
  bench_stats(ratio_memo, repeats, &med, &spread);
  bench_report("kinematics.qsm_record_again_over_kinematics", med, "ratio", repeats, spread);
  bench_stats(ratio_kept, repeats, &med, &spread);
  bench_report("kinematics.qsm_record_memo_over_kinematics", med, "ratio", repeats, spread);
  bench_report_us("kinematics.qsm_record_whole_us_per_step", t_whole, repeats);
  bench_stats(ratio_whole, repeats, &med, &spread);
  bench_report("kinematics.qsm_record_whole_over_kinematics", med, "ratio", repeats, spread);
  free(ratio_memo);
  free(t_kept);
  free(ratio_kept);
  free(t_whole);
  free(ratio_whole);
  free(t_rec);
  free(t_kin);
  free(ratio);
  free(t_memo);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_insect_destroy(ins);
  return 0;
}

/* The hover's wing motion, both wings computed, on a moving body: what the
 * record of record_figures holds. NULL on failure (message in ctx). */
static wb_kinematics *moving_body(const wb_kinematics *k, wb_context *ctx) {
  const double f = wb_kinematics_frequency(k);
  /* channel, mean, amplitude, frequency, phase */
  const struct { wb_body_channel c; double mean, amp, freq, phase; } body[] = {
      {WB_BODY_ROLL, 0.0, 0.01, f, 0.0},
      {WB_BODY_PITCH, 0.3, 0.02, f, 0.25 * TWO_PI},
      {WB_BODY_FORWARD, 1.0, 0.1, f / 9.0, 0.0},
      {WB_BODY_VERTICAL, 0.0, 0.05, 2.0 * f, 0.0}};
  wb_kinematics *ka = wb_kinematics_copy(k);
  wb_status st = ka ? wb_kinematics_set_symmetric(ka, 0, ctx) : WB_ERR_NOMEM;
  for (size_t j = 0; st == WB_OK && j < sizeof body / sizeof body[0]; j++) {
    wb_signal *s = wb_signal_create_sinusoid(body[j].mean, body[j].amp, body[j].freq,
                                             body[j].phase, ctx);
    st = s ? wb_kinematics_set_body(ka, body[j].c, s, ctx) : WB_ERR_NOMEM;
    wb_signal_destroy(s);
  }
  if (st != WB_OK) {
    wb_kinematics_destroy(ka);
    return NULL;
  }
  return ka;
}

/* kinematics.record_pose_us, record_pose_lagged_us, record_pose_first_us
 * and the qsm_ figures. */
static int record_figures(const wb_kinematics *k, int repeats, wb_context *ctx) {
  static const char *const cols[] = {WB_COL_T,  WB_COL_RIGHT_POS, WB_COL_RIGHT_ELE, WB_COL_RIGHT_FEA,
                                     WB_COL_SP, WB_COL_ROLL,      WB_COL_PITCH,     WB_COL_YAW,
                                     WB_COL_V_FWD, WB_COL_V_LAT,  WB_COL_V_VERT};
  const int ncol = (int)(sizeof cols / sizeof cols[0]);
  const size_t rows = 2000, per_beat = 1000;
  const double f = wb_kinematics_frequency(k);
  wb_kinematics *ka = moving_body(k, ctx);
  if (!ka) return 1;
  wb_record *r = wb_record_create(rows, ctx);
  char freq[32];
  snprintf(freq, sizeof freq, "%.17g", f);
  if (!r || wb_record_set_meta(r, WB_META_FREQUENCY, freq, ctx) != WB_OK) return 1;
  for (int j = 0; j < ncol; j++)
    if (wb_record_add_column(r, cols[j], NULL, NULL, ctx) != WB_OK) return 1;
  double *c[11];
  for (int j = 0; j < ncol; j++) c[j] = wb_record_column_data(r, j);
  for (size_t i = 0; i < rows; i++) {
    double t = (double)i / ((double)per_beat * f), p[WB_POSE_N];
    wb_kinematics_pose(ka, WB_RIGHT, t, p, NULL);
    c[0][i] = t;
    c[1][i] = p[WB_POSE_POS];
    c[2][i] = p[WB_POSE_ELE];
    c[3][i] = p[WB_POSE_FEA];
    c[4][i] = p[WB_POSE_SP];
    c[5][i] = p[WB_POSE_ROLL];
    c[6][i] = p[WB_POSE_PITCH];
    c[7][i] = p[WB_POSE_YAW];
    c[8][i] = -p[WB_POSE_VEL]; /* v_g,x = −v_fwd */
    c[9][i] = p[WB_POSE_VEL + 1];
    c[10][i] = p[WB_POSE_VEL + 2];
  }
  double *t_row = malloc(sizeof(double) * (size_t)repeats);
  double *t_lag = malloc(sizeof(double) * (size_t)repeats);
  double *t_first = malloc(sizeof(double) * (size_t)repeats);
  double pose[WB_POSE_N], sink = 0.0;
  const double lag = 1.0 / (8.0 * f);
  for (int rep = 0; rep < repeats; rep++) {
    wb_record *fresh = wb_record_copy(r, ctx);
    if (!fresh) return 1;
    double t0 = bench_now();
    if (wb_record_pose(fresh, WB_RIGHT, rows / 2, pose, ctx) != WB_OK) return 1;
    double t1 = bench_now();
    sink += pose[0];
    wb_record_destroy(fresh);
    for (size_t i = 0; i < rows; i++) {
      if (wb_record_pose(r, WB_RIGHT, i, pose, ctx) != WB_OK) return 1;
      sink += pose[WB_POSE_POS + 2];
    }
    double t2 = bench_now();
    for (size_t i = 0; i < rows; i++) {
      if (wb_record_pose_lagged(r, WB_RIGHT, i, lag, pose, ctx) != WB_OK) return 1;
      sink += pose[WB_POSE_POS + 2];
    }
    double t3 = bench_now();
    t_first[rep] = t1 - t0;
    t_row[rep] = (t2 - t1) / (double)rows;
    t_lag[rep] = (t3 - t2) / (double)rows;
  }
  bench_report_us("kinematics.record_pose_us", t_row, repeats);
  bench_report_us("kinematics.record_pose_lagged_us", t_lag, repeats);
  bench_report_us("kinematics.record_pose_first_us", t_first, repeats);
  if (sink == 12345.678) puts("");
  if (qsm_figures(ka, r, (int)per_beat, repeats, ctx) != 0) return 1;
  wb_kinematics_destroy(ka);
  free(t_row);
  free(t_lag);
  free(t_first);
  wb_record_destroy(r);
  return 0;
}

int main(int argc, char **argv) {
  int repeats = argc > 1 ? atoi(argv[1]) : 15;
  if (repeats < 1) repeats = 1;
  wb_context *ctx = wb_context_create(1);
  wb_kinematics *k = NULL;
  if (wb_kinematics_read("embedded:hawkmoth/hover.ini", &k, ctx) != WB_OK) {
    fprintf(stderr, "bench_kinematics: %s\n", wb_context_message(ctx));
    return 1;
  }
  const int steps = 1000, beats = 20;
  const double f = wb_kinematics_frequency(k);
  const int np = wb_kinematics_param_count(k);
  double pose[WB_POSE_N], *dpose = malloc(sizeof *dpose * WB_POSE_N * (size_t)np);
  double *t_pose = malloc(sizeof(double) * (size_t)repeats);
  double *t_state = malloc(sizeof(double) * (size_t)repeats);
  double *t_dpose = malloc(sizeof(double) * (size_t)repeats);
  double *t_tangent = malloc(sizeof(double) * (size_t)repeats);
  double *t_rest = malloc(sizeof(double) * (size_t)repeats);
  double *t_moving = malloc(sizeof(double) * (size_t)repeats);
  double *poses = malloc(sizeof(double) * WB_POSE_N * 2 * (size_t)steps);
  double *moving = poses + (size_t)WB_POSE_N * (size_t)steps;
  const double hinge[3] = {-0.002, 0.004, 0.001};
  for (int i = 0; i < steps; i++) {
    double *p = poses + (size_t)WB_POSE_N * (size_t)i, *m = moving + (size_t)WB_POSE_N * (size_t)i;
    wb_kinematics_pose(k, WB_RIGHT, i / (steps * f), p, NULL);
    for (int j = 0; j < WB_POSE_N; j++) m[j] = p[j];
    m[WB_POSE_PITCH] = 0.35;
    m[WB_POSE_ROLL] = 0.05;
    m[WB_POSE_ROLL + 1] = 1.5;
    m[WB_POSE_YAW + 1] = -0.4;
    m[WB_POSE_VEL] = -1.2;
  }
  double sink = 0.0, dir[WB_POSE_N] = {0};
  dir[WB_POSE_FEA] = 1.0;
  wb_wing_state st, dst;
  const int n = steps * beats;
  for (int r = 0; r < repeats; r++) {
    double t0 = bench_now();
    for (int i = 0; i < n; i++) {
      wb_kinematics_pose(k, WB_RIGHT, i / (steps * f), pose, NULL);
      sink += pose[0];
    }
    double t1 = bench_now();
    for (int i = 0; i < n; i++) {
      wb_kinematics_pose(k, WB_RIGHT, i / (steps * f), pose, NULL);
      if (wb_wing_state_compute(pose, WB_RIGHT, NULL, &st) != WB_OK) return 1;
      sink += st.omega[1];
    }
    double t2 = bench_now();
    for (int i = 0; i < n; i++) {
      wb_kinematics_pose(k, WB_RIGHT, i / (steps * f), pose, dpose);
      sink += dpose[np];
    }
    double t3 = bench_now();
    for (int i = 0; i < n; i++) {
      wb_kinematics_pose(k, WB_RIGHT, i / (steps * f), pose, NULL);
      if (wb_wing_state_tangent(pose, dir, WB_RIGHT, NULL, &st, &dst) != WB_OK) return 1;
      sink += dst.omega[1];
    }
    double t4 = bench_now();
    for (int i = 0; i < n; i++) {
      if (wb_wing_state_compute(poses + (size_t)WB_POSE_N * (size_t)(i % steps), WB_RIGHT,
                                NULL, &st) != WB_OK)
        return 1;
      sink += st.omega[1];
    }
    double t5 = bench_now();
    for (int i = 0; i < n; i++) {
      if (wb_wing_state_compute(moving + (size_t)WB_POSE_N * (size_t)(i % steps), WB_RIGHT,
                                hinge, &st) != WB_OK)
        return 1;
      sink += st.omega[1];
    }
    double t6 = bench_now();
    t_pose[r] = (t1 - t0) / n;
    t_state[r] = (t2 - t1) / n - t_pose[r];
    t_dpose[r] = (t3 - t2) / n;
    t_tangent[r] = (t4 - t3) / n - t_pose[r];
    t_rest[r] = (t5 - t4) / n;
    t_moving[r] = (t6 - t5) / n;
  }
  bench_report_us("kinematics.pose_us_per_step", t_pose, repeats);
  bench_report_us("kinematics.state_us_per_step", t_state, repeats);
  bench_report_us("kinematics.pose_with_param_derivatives_us_per_step", t_dpose, repeats);
  bench_report_us("kinematics.state_tangent_us_per_step", t_tangent, repeats);
  bench_report_us("kinematics.state_only_hover_us_per_step", t_rest, repeats);
  bench_report_us("kinematics.state_only_moving_body_us_per_step", t_moving, repeats);
  if (record_figures(k, repeats, ctx) != 0) {
    fprintf(stderr, "bench_kinematics: record: %s\n", wb_context_message(ctx));
    return 1;
  }
  bench_report("kinematics.peak_rss_mb", bench_peak_rss_mb(), "MB", 1, 0.0);
  if (sink == 12345.678) puts("");
  free(dpose);
  free(t_pose);
  free(t_state);
  free(t_dpose);
  free(t_tangent);
  free(t_rest);
  free(t_moving);
  free(poses);
  wb_kinematics_destroy(k);
  wb_context_destroy(ctx);
  return 0;
}
