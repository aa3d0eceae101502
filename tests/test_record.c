/* Flight records (wingbeat/record.h): CSV round trip, every malformed file
 * rejected with its FILE:LINE:COLUMN message, the record→pose bridge
 * against analytic derivatives and the full-record spline, Hermite
 * interpolation and lagged lookups, datasets split by whole wingbeats, and
 * the paper's error metric in closed form. */
#include "test_util.h"

#include <time.h>

#include "wingbeat/frames.h"
#include "wingbeat/io.h"
#include "wingbeat/record.h"
#include "wingbeat/signal.h"

#define TWO_PI 6.28318530717958647692

/* A record of n rows, t_i = i h, with the required columns filled by
 * smooth analytic functions (rates absent) and an unknown column. */
static wb_record *make_record(size_t n, double h, double f) {
  wb_record *r = wb_record_create(n, NULL);
  const char *names[] = {WB_COL_T, WB_COL_RIGHT_POS, WB_COL_RIGHT_ELE, WB_COL_RIGHT_FEA,
                         WB_COL_V_FWD, WB_COL_V_LAT, WB_COL_V_VERT, WB_COL_SP, "my_extra_unit"};
  for (int j = 0; j < 9; j++) assert_int_equal(wb_record_add_column(r, names[j], NULL, NULL, NULL), WB_OK);
  for (size_t i = 0; i < n; i++) {
    double t = (double)i * h;
    double v[9] = {t, 1.1 * sin(TWO_PI * f * t), 0.2 * cos(2 * TWO_PI * f * t),
                   0.9 * sin(TWO_PI * f * t + 0.3), 2.0 + 0.5 * sin(t), 0.3 * cos(0.7 * t),
                   -0.1 * t, 0.4 + 0.1 * sin(0.5 * t), 42.0 + t};
    for (int j = 0; j < 9; j++) wb_record_column_data(r, j)[i] = v[j];
  }
  char buf[32];
  snprintf(buf, sizeof buf, "%.17g", f);
  assert_int_equal(wb_record_set_meta(r, WB_META_FREQUENCY, buf, NULL), WB_OK);
  return r;
}

static void test_round_trip(void **state) {
  (void)state;
  wb_record *r = make_record(257, 1.0 / 97.0, 2.5);
  assert_int_equal(wb_record_set_meta(r, WB_META_SOURCE, "unit test, with = signs", NULL), WB_OK);
  assert_int_equal(wb_record_set_meta(r, WB_META_RHO, "1.225", NULL), WB_OK);
  /* values, keys and column names longer than any fixed buffer */
  char long_value[10001], long_key[301], long_column[301];
  for (int i = 0; i < 10000; i++) long_value[i] = "/dir/file.csv, a=b #c"[i % 21];
  long_value[10000] = '\0';
  for (int i = 0; i < 300; i++) long_key[i] = long_column[i] = "note_x.1"[i % 8];
  long_key[300] = long_column[300] = '\0';
  long_column[0] = 'c';
  assert_int_equal(wb_record_set_meta(r, long_key, long_value, NULL), WB_OK);
  assert_int_equal(wb_record_add_column(r, long_column, NULL, NULL, NULL), WB_OK);
  /* column names the header would not give back are refused */
  const char *unreadable[] = {"", "a,b", "a\rb", "x\n", " pad", "pad\t", "del\x7f"};
  wb_context *refusal = wb_context_create(1);
  for (size_t k = 0; k < sizeof unreadable / sizeof *unreadable; k++) {
    assert_int_equal(wb_record_add_column(r, unreadable[k], NULL, NULL, refusal), WB_ERR_DOMAIN);
    assert_non_null(strstr(wb_context_message(refusal), "column name"));
  }
  assert_int_equal(wb_record_add_column(r, "#not_first", NULL, NULL, NULL), WB_OK);
  wb_record *empty = wb_record_create(3, NULL);
  assert_int_equal(wb_record_add_column(empty, "#t", NULL, NULL, refusal), WB_ERR_DOMAIN);
  assert_non_null(strstr(wb_context_message(refusal), "'#'"));
  wb_record_destroy(empty);
  wb_context_destroy(refusal);
  /* a blank at an end would not come back */
  assert_int_equal(wb_record_set_meta(r, "note", " x", NULL), WB_ERR_DOMAIN);
  assert_int_equal(wb_record_set_meta(r, "note", "x\t", NULL), WB_ERR_DOMAIN);
  /* awkward values survive 17 digits */
  wb_record_column_data(r, 1)[3] = 1.0 / 3.0;
  wb_record_column_data(r, 2)[4] = -1e-300;
  wb_record_column_data(r, 3)[5] = 6.02214076e23;
  char *path = wb_write_temp("", ".csv");
  wb_context *ctx = wb_context_create(1);
  assert_int_equal(wb_record_write(r, path, 0, ctx), WB_OK);
  wb_record *back = NULL;
  assert_int_equal(wb_record_read(path, &back, ctx), WB_OK);
  assert_int_equal(wb_record_rows(back), 257);
  assert_int_equal(wb_record_column_count(back), wb_record_column_count(r));
  for (int j = 0; j < wb_record_column_count(r); j++) {
    assert_string_equal(wb_record_column_name(back, j), wb_record_column_name(r, j));
    for (size_t i = 0; i < 257; i++) /* exact; −0 is written as 0 */
      assert_true(wb_record_column(back, j)[i] == wb_record_column(r, j)[i]);
  }
  assert_string_equal(wb_record_meta(back, WB_META_SOURCE), "unit test, with = signs");
  assert_string_equal(wb_record_meta(back, WB_META_RHO), "1.225");
  assert_string_equal(wb_record_meta(back, long_key), long_value);
  assert_non_null(wb_record_column_by_name(back, long_column));
  assert_non_null(wb_record_column_by_name(back, "my_extra_unit"));
  assert_non_null(wb_record_column_by_name(back, "#not_first"));
  assert_true(wb_record_frequency(back) == 2.5);
  wb_record_destroy(back);
  wb_record_destroy(r);
  wb_context_destroy(ctx);
  remove(path);
  free(path);
}

/* Columns in another order, comments, blank lines, CRLF and spaces. */
static void test_any_order(void **state) {
  (void)state;
  const char *text =
      "# a comment without key\r\n# frequency_hz = 10\r\n\r\n"
      "sp_rad, v_vert_m_s ,right_fea_rad,t_s,right_ele_rad,v_lat_m_s,right_pos_rad,v_fwd_m_s\r\n"
      "0.1,0,0.3,0,0.2,0,0.5,1\r\n# mid comment\r\n\r\n0.1,0,0.3,0.05,0.2,0,0.4,1\r\n";
  wb_record *r = NULL;
  wb_context *ctx = wb_context_create(1);
  assert_int_equal(wb_record_read_string(text, "mem.csv", &r, ctx), WB_OK);
  assert_int_equal(wb_record_rows(r), 2);
  assert_true(wb_record_column_by_name(r, WB_COL_RIGHT_POS)[1] == 0.4);
  assert_true(wb_record_column_by_name(r, WB_COL_V_VERT)[0] == 0.0);
  assert_true(wb_record_frequency(r) == 10.0);
  wb_record_destroy(r);
  wb_context_destroy(ctx);
}

/* A UTF-8 byte-order mark (as some editors save) is skipped, as the INI
 * reader skips it: the first line stays a comment, not the header. */
static void test_bom(void **state) {
  (void)state;
  const char *text = "\xEF\xBB\xBF# wingbeat record\n# frequency_hz=10\n"
                     "t_s,right_pos_rad,right_ele_rad,right_fea_rad,v_fwd_m_s,v_lat_m_s,"
                     "v_vert_m_s,sp_rad\n0,0.5,0,0,0,0,0,0\n0.05,0.4,0,0,0,0,0,0\n";
  wb_record *r = NULL;
  wb_context *ctx = wb_context_create(1);
  if (wb_record_read_string(text, "bom.csv", &r, ctx) != WB_OK)
    fail_msg("%s", wb_context_message(ctx));
  assert_int_equal(wb_record_rows(r), 2);
  assert_true(wb_record_frequency(r) == 10.0);
  assert_true(wb_record_column_by_name(r, WB_COL_RIGHT_POS)[1] == 0.4);
  wb_record_destroy(r);
  /* a wing outline CSV likewise */
  char *csv = wb_write_temp("\xEF\xBB\xBFx_m,y_m\n0,0\n0.01,0\n0.01,0.02\n0,0.02\n", ".csv");
  char ini[512];
  snprintf(ini, sizeof ini, "[wing]\nplanform = polygon\nfile = %s\n", csv);
  char *path = wb_write_temp(ini, ".ini");
  wb_wing *w = NULL;
  if (wb_wing_read(path, &w, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  assert_close(wb_wing_integrals_of(w)->S_w, 2e-4, 0, 1e-14);
  wb_wing_destroy(w);
  remove(path);
  remove(csv);
  free(path);
  free(csv);
  wb_context_destroy(ctx);
}

typedef struct bad_case {
  const char *text;
  wb_status status;
  const char *where; /* expected ":LINE:COLUMN:" after the file name */
  const char *what;  /* expected substring of the message */
} bad_case;

#define COLS "t_s,right_pos_rad,right_ele_rad,right_fea_rad,v_fwd_m_s,v_lat_m_s,v_vert_m_s,sp_rad\n"
#define HEAD "# frequency_hz=10\n" COLS

static void test_malformed(void **state) {
  (void)state;
  const bad_case cases[] = {
      {HEAD "0,0,0,0,0,0,0,0\n0.1,0,0,0,0,0,0,0\n0.1,0,0,0,0,0,0,0\n", WB_ERR_DOMAIN, ":5:t_s:",
       "not greater than"},
      {HEAD "0,0,0,0,0,0,0,0\n-1,0,0,0,0,0,0,0\n", WB_ERR_DOMAIN, ":4:t_s:", "not greater"},
      {"# frequency_hz=10\ntime,right_pos_rad,right_ele_rad,right_fea_rad,v_fwd_m_s,v_lat_m_s,"
       "v_vert_m_s,sp_rad\n0,0,0,0,0,0,0,0\n",
       WB_ERR_MISSING_KEY, ":2:t_s:", "missing required column"},
      {"# frequency_hz=10\nt_s,right_pos_rad,right_fea_rad,v_fwd_m_s,v_lat_m_s,v_vert_m_s,sp_rad\n"
       "0,0,0,0,0,0,0\n",
       WB_ERR_MISSING_KEY, ":2:right_ele_rad:", "missing required column"},
      {HEAD "0,0,0,0,0,0,0,0\n0.1,0,0,0,nan,0,0,0\n", WB_ERR_NONFINITE, ":4:v_fwd_m_s:", "NaN"},
      {HEAD "0,0,0,0,0,0,0,0\n0.1,0,0,inf,0,0,0,0\n", WB_ERR_NONFINITE, ":4:right_fea_rad:",
       "infinite"},
      {HEAD "0,0,0,0,0,0,0,0\n0.1,0,0,0,0\n", WB_ERR_PARSE, ":4:v_lat_m_s:", "row has 5 fields"},
      {HEAD "0,0,0,0,0,0,0,0,9\n", WB_ERR_PARSE, ":3:(extra field 9):", "more fields"},
      {HEAD "0,0,0,0,0,0,0,0\n0.1,0,1.2.3,0,0,0,0,0\n", WB_ERR_PARSE, ":4:right_ele_rad:",
       "not a number '1.2.3'"},
      {HEAD "0,0,0,,0,0,0,0\n", WB_ERR_PARSE, ":3:right_fea_rad:", "empty field"},
      {"# frequency_hz=10\nt_s,right_pos_rad,right_ele_rad,right_fea_rad,v_fwd_m_s,t_s,v_lat_m_s,"
       "v_vert_m_s,sp_rad\n",
       WB_ERR_PARSE, ":2:t_s:", "duplicate column (columns 1 and 6)"},
      {"# frequency_hz=10\nt_s,right_pos_rad,right_ele_rad,right_fea_rad,v_fwd_m_s,v_lat_m_s,"
       "v_vert_m_s,sp_rad,right\t=\r\tx\n",
       WB_ERR_PARSE, ":2:(column 9):", "control character 0x0d in column name"},
      {"t_s,right_pos_rad,right_ele_rad,right_fea_rad,v_fwd_m_s,v_lat_m_s,v_vert_m_s,sp_rad\n"
       "0,0,0,0,0,0,0,0\n",
       WB_ERR_MISSING_KEY, ":1:", "frequency_hz"},
      {"# frequency_hz=10\n# frequency_hz=11\n" HEAD, WB_ERR_PARSE, ":2: frequency_hz:", "repeated"},
      {"# frequency_hz=-3\n" COLS, WB_ERR_DOMAIN, ":1: frequency_hz:", "not positive"},
      {"# frames=flusi\n" HEAD, WB_ERR_UNSUPPORTED, ":1: frames:", "not 'wingbeat'"},
      {HEAD "0,0,0,0,0,0,0,0\n", WB_OK, NULL, NULL},
      {"# frequency_hz=10\nt_s,right_pos_rad,right_ele_rad,right_fea_rad,left_pos_rad,v_fwd_m_s,"
       "v_lat_m_s,v_vert_m_s,sp_rad\n0,0,0,0,0,0,0,0,0\n",
       WB_ERR_MISSING_KEY, ":2:left_ele_rad:", "all three angles"},
      {"# frequency_hz=10\n# wingbeat_periodic=1\n" COLS "0,0,0,0,0,0,0,0\n",
       WB_ERR_MISSING_KEY, ":3:right_pos_rate_rad_s:", "wingbeat_periodic=1"},
      {"# only comments\n", WB_ERR_PARSE, ":1:", "no header"},
  };
  wb_context *ctx = wb_context_create(1);
  for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
    char *path = wb_write_temp(cases[k].text, ".csv");
    wb_record *r = NULL;
    wb_status st = wb_record_read(path, &r, ctx);
    if (st != cases[k].status)
      fail_msg("case %zu: status %d, expected %d (%s)", k, st, cases[k].status,
               wb_context_message(ctx));
    if (cases[k].where) {
      char expect[512];
      snprintf(expect, sizeof expect, "%s%s", path, cases[k].where);
      if (!strstr(wb_context_message(ctx), expect) || !strstr(wb_context_message(ctx), cases[k].what))
        fail_msg("case %zu: message '%s' lacks '%s' or '%s'", k, wb_context_message(ctx), expect,
                 cases[k].what);
      assert_null(r);
    }
    wb_record_destroy(r);
    remove(path);
    free(path);
  }
  wb_record *r = NULL;
  assert_int_equal(wb_record_read("/nonexistent/x.csv", &r, ctx), WB_ERR_IO);
  wb_context_destroy(ctx);
}

/* The spline bridge against analytic derivatives, the full-record spline
 * (blocks agree with it), and derive_rates (identical to on-the-fly). */
static void test_pose_spline(void **state) {
  (void)state;
  const size_t n = 401;
  const double f = 3.0, h = 1.0 / (f * 100.0);
  wb_record *r = make_record(n, h, f);
  wb_context *ctx = wb_context_create(1);
  const double *t = wb_record_column_by_name(r, WB_COL_T);
  wb_signal *full = wb_signal_create_table((int)n, t, wb_record_column_by_name(r, WB_COL_RIGHT_POS), ctx);
  assert_non_null(full);
  double w = TWO_PI * f;
  for (size_t i = 0; i < n; i++) {
    double pose[WB_POSE_N], y[3];
    assert_int_equal(wb_record_pose(r, WB_RIGHT, i, pose, ctx), WB_OK);
    wb_signal_eval(full, t[i], y, NULL);
    assert_close(pose[WB_POSE_POS + 1], y[1], 1e-9, 1e-11);
    assert_close(pose[WB_POSE_POS + 2], y[2], 1e-6, 1e-10);
    if (i > 5 && i + 5 < n) { /* away from the not-a-knot ends */
      assert_close(pose[WB_POSE_POS + 1], 1.1 * w * cos(w * t[i]), 2e-4, 0);
      assert_close(pose[WB_POSE_POS + 2], -1.1 * w * w * sin(w * t[i]), 0.5, 0);
      assert_close(pose[WB_POSE_ELE + 1], -0.2 * 2 * w * sin(2 * w * t[i]), 2e-3, 0);
      assert_close(pose[WB_POSE_FEA + 2], -0.9 * w * w * sin(w * t[i] + 0.3), 0.5, 0);
      assert_close(pose[WB_POSE_SP + 1], 0.05 * cos(0.5 * t[i]), 1e-9, 0);
    }
    /* v_g = (−v_fwd, v_lat, v_vert) and its acceleration */
    assert_close(pose[WB_POSE_VEL], -(2.0 + 0.5 * sin(t[i])), 1e-15, 0);
    assert_close(pose[WB_POSE_ACC], -0.5 * cos(t[i]), 1e-8, 0);
    assert_close(pose[WB_POSE_ACC + 2], -0.1, 1e-12, 0);
    assert_true(pose[WB_POSE_ROLL] == 0.0 && pose[WB_POSE_YAW + 1] == 0.0);
  }
  wb_signal_destroy(full);
  /* derive_rates then gives the same pose bit for bit, now from columns */
  double before[WB_POSE_N], after[WB_POSE_N];
  assert_int_equal(wb_record_pose(r, WB_LEFT, 123, before, ctx), WB_OK);
  assert_int_equal(wb_record_derive_rates(r, ctx), WB_OK);
  assert_true(wb_record_find_column(r, WB_COL_RIGHT_FEA_ACC) >= 0);
  assert_true(wb_record_find_column(r, WB_COL_A_LAT) >= 0);
  assert_true(wb_record_find_column(r, WB_COL_LEFT_POS_RATE) < 0);
  assert_int_equal(wb_record_pose(r, WB_LEFT, 123, after, ctx), WB_OK);
  assert_memory_equal(before, after, sizeof before);
  /* a given rate column is used as is */
  wb_record_column_data(r, wb_record_find_column(r, WB_COL_RIGHT_POS_RATE))[7] = 12345.0;
  assert_int_equal(wb_record_pose(r, WB_RIGHT, 7, after, ctx), WB_OK);
  assert_true(after[WB_POSE_POS + 1] == 12345.0);
  wb_record_destroy(r);
  wb_context_destroy(ctx);
}

/* The record's poses equal, bit for bit, the table signal (wingbeat/signal.h)
 * through each block's window of rows: what the record's splines were
 * computed from before they skipped the signal's sample sensitivities; and
 * every row of both sides, from the record's pose table, equals the same
 * row of a copy whose rates were derived into columns (rows in reverse). */
static void test_pose_blocks(void **state) {
  (void)state;
  const size_t n = 157, B = WB_RECORD_SPLINE_BLOCK, M = WB_RECORD_SPLINE_MARGIN;
  wb_record *r = make_record(n, 0.007, 3.0);
  wb_context *ctx = wb_context_create(1);
  const double *t = wb_record_column_by_name(r, WB_COL_T);
  const double *y = wb_record_column_by_name(r, WB_COL_RIGHT_FEA);
  double p[WB_POSE_N], q[WB_POSE_N], v[3];
  for (size_t i = 0; i < n; i++) {
    const size_t b0 = i / B * B, b1 = b0 + B < n ? b0 + B : n;
    const size_t w0 = b0 > M ? b0 - M : 0, w1 = b1 + M < n ? b1 + M : n;
    wb_signal *s = wb_signal_create_table((int)(w1 - w0), t + w0, y + w0, ctx);
    assert_non_null(s);
    wb_signal_eval(s, t[i], v, NULL);
    assert_int_equal(wb_record_pose(r, WB_RIGHT, i, p, ctx), WB_OK);
    assert_true(p[WB_POSE_FEA + 1] == v[1] && p[WB_POSE_FEA + 2] == v[2]);
    wb_signal_destroy(s);
  }
  wb_record *c = wb_record_copy(r, ctx);
  assert_int_equal(wb_record_derive_rates(c, ctx), WB_OK);
  for (int side = 0; side < 2; side++)
    for (size_t i = n; i-- > 0;) {
      assert_int_equal(wb_record_pose(r, (wb_side)side, i, p, ctx), WB_OK);
      assert_int_equal(wb_record_pose(c, (wb_side)side, i, q, ctx), WB_OK);
      assert_memory_equal(p, q, sizeof p);
    }
  wb_record_destroy(c);
  wb_record_destroy(r);
  wb_context_destroy(ctx);
}

/* Without left-wing angle columns the left wing's poses are the right
 * wing's, bit for bit, on the memo's path and on the per-row one (a record
 * with a non-finite value far away has no memo of poses); a left column
 * makes the left poses the record's own again. */
static void test_pose_left_shared(void **state) {
  (void)state;
  const size_t n = 300;
  wb_record *r = make_record(n, 0.007, 3.0);
  wb_context *ctx = wb_context_create(1);
  wb_record *bad = wb_record_copy(r, ctx);
  assert_non_null(bad);
  wb_record_column_data(bad, wb_record_find_column(bad, WB_COL_V_LAT))[n - 1] = NAN;
  double p[WB_POSE_N], q[WB_POSE_N], b[WB_POSE_N];
  for (size_t i = 0; i < 100; i++) {
    assert_int_equal(wb_record_pose(r, WB_RIGHT, i, p, ctx), WB_OK);
    assert_int_equal(wb_record_pose(r, WB_LEFT, i, q, ctx), WB_OK);
    assert_int_equal(wb_record_pose(bad, WB_LEFT, i, b, ctx), WB_OK);
    assert_memory_equal(p, q, sizeof p);
    assert_memory_equal(q, b, sizeof q);
  }
  assert_int_not_equal(wb_record_pose(bad, WB_LEFT, n - 1, b, ctx), WB_OK);
  double *lp = malloc(sizeof *lp * n);
  assert_non_null(lp);
  for (size_t i = 0; i < n; i++) lp[i] = 0.5 * sin(0.01 * (double)i);
  assert_int_equal(wb_record_add_column(r, WB_COL_LEFT_POS, lp, NULL, ctx), WB_OK);
  assert_int_equal(wb_record_pose(r, WB_RIGHT, 50, p, ctx), WB_OK);
  assert_int_equal(wb_record_pose(r, WB_LEFT, 50, q, ctx), WB_OK);
  assert_true(q[WB_POSE_POS] == lp[50] && p[WB_POSE_POS] != q[WB_POSE_POS]);
  assert_memory_equal(p + WB_POSE_ELE, q + WB_POSE_ELE, sizeof(double) * (WB_POSE_N - WB_POSE_ELE));
  free(lp);
  wb_record_destroy(bad);
  wb_record_destroy(r);
  wb_context_destroy(ctx);
}

/* pose_at: rows reproduced, Hermite = the spline between rows, the first
 * state held before the start. */
static void test_pose_at(void **state) {
  (void)state;
  const size_t n = 120;
  wb_record *r = make_record(n, 0.01, 1.0);
  wb_context *ctx = wb_context_create(1);
  assert_int_equal(wb_record_derive_rates(r, ctx), WB_OK);
  const double *t = wb_record_column_by_name(r, WB_COL_T);
  wb_signal *full = wb_signal_create_table((int)n, t, wb_record_column_by_name(r, WB_COL_RIGHT_POS), ctx);
  double p[WB_POSE_N], q[WB_POSE_N], y[3];
  for (size_t i = 0; i < n; i += 7) {
    assert_int_equal(wb_record_pose(r, WB_RIGHT, i, p, ctx), WB_OK);
    assert_int_equal(wb_record_pose_at(r, WB_RIGHT, t[i], q, ctx), WB_OK);
    for (int k = 0; k < WB_POSE_N; k++) assert_close(q[k], p[k], 1e-13, 1e-13);
  }
  for (double x = 0.0137; x < 1.18; x += 0.0911) {
    assert_int_equal(wb_record_pose_at(r, WB_RIGHT, x, q, ctx), WB_OK);
    wb_signal_eval(full, x, y, NULL);
    assert_close(q[WB_POSE_POS], y[0], 1e-10, 1e-10);
    assert_close(q[WB_POSE_POS + 1], y[1], 1e-8, 1e-9);
    assert_close(q[WB_POSE_POS + 2], y[2], 1e-6, 1e-9);
  }
  assert_int_equal(wb_record_pose(r, WB_RIGHT, 0, p, ctx), WB_OK);
  assert_int_equal(wb_record_pose_at(r, WB_RIGHT, -5.0, q, ctx), WB_OK);
  assert_memory_equal(p, q, sizeof p);
  assert_int_equal(wb_record_pose(r, WB_RIGHT, n - 1, p, ctx), WB_OK);
  assert_int_equal(wb_record_pose_at(r, WB_RIGHT, 99.0, q, ctx), WB_OK);
  assert_memory_equal(p, q, sizeof p);
  assert_int_equal(wb_record_pose(r, WB_RIGHT, n, p, ctx), WB_ERR_DOMAIN);
  wb_signal_destroy(full);
  wb_record_destroy(r);
  wb_context_destroy(ctx);
}

/* Independent periodic wingbeats: a lagged lookup wraps within the row's
 * wingbeat for the wing angles and not for the body. */
static void test_pose_lagged(void **state) {
  (void)state;
  const int steps = 200, nwb = 3;
  const double f = 2.0, w = TWO_PI * f;
  size_t n = (size_t)steps * nwb;
  wb_record *r = wb_record_create(n, NULL);
  const char *names[] = {WB_COL_T, WB_COL_RIGHT_POS, WB_COL_RIGHT_POS_RATE, WB_COL_RIGHT_POS_ACC,
                         WB_COL_RIGHT_ELE, WB_COL_RIGHT_ELE_RATE, WB_COL_RIGHT_ELE_ACC,
                         WB_COL_RIGHT_FEA, WB_COL_RIGHT_FEA_RATE, WB_COL_RIGHT_FEA_ACC,
                         WB_COL_V_FWD, WB_COL_A_FWD, WB_COL_V_LAT, WB_COL_A_LAT, WB_COL_V_VERT,
                         WB_COL_A_VERT, WB_COL_SP, WB_COL_SP_RATE, WB_COL_SP_ACC};
  for (int j = 0; j < 19; j++) assert_int_equal(wb_record_add_column(r, names[j], NULL, NULL, NULL), WB_OK);
  for (size_t i = 0; i < n; i++) {
    double t = (double)i / (steps * f), A = 1.0 + (double)(i / steps); /* amplitude per wingbeat */
    double *c[19];
    for (int j = 0; j < 19; j++) c[j] = wb_record_column_data(r, j);
    c[0][i] = t;
    c[1][i] = A * cos(w * t);
    c[2][i] = -A * w * sin(w * t);
    c[3][i] = -A * w * w * cos(w * t);
    c[10][i] = 3.0 + t; /* body: continuous */
    c[11][i] = 1.0;
  }
  assert_int_equal(wb_record_set_meta(r, WB_META_FREQUENCY, "2", NULL), WB_OK);
  assert_int_equal(wb_record_set_meta(r, WB_META_PERIODIC, "1", NULL), WB_OK);
  wb_context *ctx = wb_context_create(1);
  assert_int_equal(wb_record_check(r, ctx), WB_OK);
  assert_int_equal(wb_record_wingbeat_count(r), nwb);
  const double lag = 1.0 / (8.0 * f); /* Wagner's T/8 */
  for (size_t row = steps; row < 2 * (size_t)steps; row += 13) {
    double p[WB_POSE_N];
    assert_int_equal(wb_record_pose_lagged(r, WB_RIGHT, row, lag, p, ctx), WB_OK);
    double t = wb_record_column_by_name(r, WB_COL_T)[row] - lag;
    assert_close(p[WB_POSE_POS], 2.0 * cos(w * t), 1e-6, 0); /* wingbeat 1's amplitude */
    assert_close(p[WB_POSE_POS + 1], -2.0 * w * sin(w * t), 1e-3, 0);
    assert_close(p[WB_POSE_VEL], -(3.0 + t), 1e-12, 0); /* body at t − lag */
  }
  wb_record_destroy(r);
  wb_context_destroy(ctx);
}

static void test_dataset_split(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(1);
  wb_dataset *d = wb_dataset_create(ctx);
  /* 10 and 6 wingbeats of 40 rows; the second's first 2 are a transient */
  wb_record *a = make_record(400, 1.0 / 200.0, 5.0);
  wb_record *b = make_record(240, 1.0 / 400.0, 10.0);
  assert_int_equal(wb_record_set_meta(b, WB_META_TRANSIENT, "0.2", NULL), WB_OK);
  assert_int_equal(wb_record_wingbeat_count(a), 10);
  assert_int_equal(wb_record_wingbeat_count(b), 6);
  assert_int_equal(wb_dataset_add(d, a, 1.0, ctx), WB_OK);
  assert_int_equal(wb_dataset_add(d, b, 0.5, ctx), WB_OK);
  assert_int_equal(wb_dataset_wingbeat_count(d), 14);
  assert_close(wb_dataset_weight(d, 1), 0.5, 0, 0);
  size_t prev_end = 0;
  for (int k = 0; k < 10; k++) { /* whole, contiguous wingbeats */
    int rec;
    size_t b0, e0;
    assert_int_equal(wb_dataset_wingbeat(d, k, &rec, &b0, &e0, ctx), WB_OK);
    assert_int_equal(rec, 0);
    assert_int_equal(b0, prev_end);
    assert_int_equal(e0 - b0, 40);
    prev_end = e0;
  }
  unsigned char s1[14], s2[14], s3[14];
  assert_int_equal(wb_dataset_split(d, 0.3, 7, s1, ctx), WB_OK);
  assert_int_equal(wb_dataset_split(d, 0.3, 7, s2, ctx), WB_OK);
  assert_memory_equal(s1, s2, sizeof s1);
  int nval = 0;
  for (int k = 0; k < 14; k++) nval += s1[k];
  assert_int_equal(nval, 4); /* round(0.3 · 14) */
  int differs = 0;
  for (uint64_t seed = 8; seed < 12 && !differs; seed++) {
    assert_int_equal(wb_dataset_split(d, 0.3, seed, s3, ctx), WB_OK);
    differs = memcmp(s1, s3, sizeof s1) != 0;
  }
  assert_true(differs);
  assert_int_equal(wb_dataset_split(d, 1.5, 7, s3, ctx), WB_ERR_DOMAIN);
  assert_int_equal(wb_dataset_add(d, make_record(10, 0.1, 1.0), -1.0, ctx), WB_ERR_DOMAIN);
  wb_dataset_destroy(d);
  wb_context_destroy(ctx);
}

static void test_metric(void **state) {
  (void)state;
  /* reference ±2 (amplitude 2), model offset by 0.3 everywhere: e = 0.3 / 2 */
  double ref[8], model[8], w[8];
  for (int i = 0; i < 8; i++) {
    ref[i] = i % 4 == 0 ? 2.0 : i % 4 == 2 ? -2.0 : 0.5;
    model[i] = ref[i] + 0.3;
    w[i] = 1.0;
  }
  double e;
  assert_int_equal(wb_metric_nrmse(8, model, ref, NULL, &e, NULL), WB_OK);
  assert_close(e, 0.15, 1e-15, 1e-14);
  /* errors ±1 on half the samples: RMSE = sqrt(1/2) */
  for (int i = 0; i < 8; i++) model[i] = ref[i] + (i < 4 ? (i % 2 ? 1.0 : -1.0) : 0.0);
  assert_int_equal(wb_metric_nrmse(8, model, ref, w, &e, NULL), WB_OK);
  assert_close(e, sqrt(0.5) / 2.0, 1e-15, 1e-14);
  /* zero weights drop samples (and their extremes) */
  for (int i = 4; i < 8; i++) w[i] = 0.0;
  assert_int_equal(wb_metric_nrmse(8, model, ref, w, &e, NULL), WB_OK);
  assert_close(e, 1.0 / 2.0, 1e-15, 1e-14);
  /* pooled: one RMSE over both series, one amplitude */
  const double r1[2] = {0.0, 1.0}, m1[2] = {0.5, 1.0}, r2[2] = {3.0, 2.0}, m2[2] = {3.0, 2.5};
  const double *ms[2] = {m1, m2}, *rs[2] = {r1, r2};
  const size_t ns[2] = {2, 2};
  assert_int_equal(wb_metric_nrmse_pooled(2, ns, ms, rs, &e, NULL), WB_OK);
  assert_close(e, sqrt(0.5 / 4.0) / 1.5, 1e-15, 1e-14);
  const double flat[2] = {1.0, 1.0};
  assert_int_equal(wb_metric_nrmse(2, m1, flat, NULL, &e, NULL), WB_ERR_NUMERIC);
}

/* The wing and air a record names (record.h, wb_record_meta_path,
 * wb_record_read_insect, wb_record_air): files beside the record, embedded
 * names kept, air from the metadata, else the insect, else standard air. */
static wb_record *meta_record(const char *meta, const char *name, wb_context *ctx) {
  char text[1024];
  snprintf(text, sizeof text,
           "# frequency_hz=10\n%st_s,right_pos_rad,right_ele_rad,right_fea_rad,v_fwd_m_s,"
           "v_lat_m_s,v_vert_m_s,sp_rad\n0,0,0,0,0,0,0,0\n0.05,0.1,0,0,0,0,0,0\n",
           meta);
  wb_record *r = NULL;
  assert_int_equal(wb_record_read_string(text, name, &r, ctx), WB_OK);
  return r;
}

static void test_record_insect(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(1);
  char path[256];
  wb_insect *insect = NULL;
  wb_wing *wing = NULL;
  double rho = 0, nu = 0;

  wb_record *r = meta_record("# wing=wing.ini\n", "runs/a.csv", ctx);
  assert_int_equal(wb_record_meta_path(r, WB_META_WING, path, sizeof path, ctx), WB_OK);
  assert_string_equal(path, "runs/wing.ini");
  assert_int_equal(wb_record_meta_path(r, WB_META_INSECT, path, sizeof path, ctx), WB_OK);
  assert_string_equal(path, "");
  assert_int_equal(wb_record_meta_path(r, WB_META_WING, path, 8, ctx), WB_ERR_DOMAIN);
  assert_int_equal(wb_record_read_insect(r, &insect, &wing, ctx), WB_ERR_IO);
  assert_null(insect);
  assert_null(wing);
  assert_int_equal(wb_record_air(r, NULL, &rho, &nu, ctx), WB_OK); /* standard air */
  assert_true(rho == WB_AIR_DENSITY && nu == WB_AIR_VISCOSITY);
  wb_record_destroy(r);

  r = meta_record("# insect=embedded:hawkmoth/insect.ini\n# rho_kg_m3=1.1\n", "runs/b.csv",
                  ctx);
  assert_int_equal(wb_record_meta_path(r, WB_META_INSECT, path, sizeof path, ctx), WB_OK);
  assert_string_equal(path, "embedded:hawkmoth/insect.ini");
  assert_int_equal(wb_record_read_insect(r, &insect, &wing, ctx), WB_OK);
  assert_non_null(insect);
  assert_null(wing);
  insect->viscosity = 2.5e-5;
  assert_int_equal(wb_record_air(r, insect, &rho, &nu, ctx), WB_OK);
  assert_true(rho == 1.1 && nu == 2.5e-5); /* the record's ρ, the insect's ν */
  wb_insect_destroy(insect);
  wb_record_destroy(r);

  r = meta_record("# wing=wing.ini\n", "embedded:hawkmoth/c.csv", ctx);
  assert_int_equal(wb_record_read_insect(r, &insect, &wing, ctx), WB_OK);
  assert_null(insect);
  assert_non_null(wing); /* embedded:hawkmoth/wing.ini */
  wb_wing_destroy(wing);
  /* the reader refuses ν ≤ 0 in a file; a record built in memory may hold it */
  assert_int_equal(wb_record_set_meta(r, WB_META_NU, "-1", ctx), WB_OK);
  rho = nu = 7.0;
  assert_int_equal(wb_record_air(r, NULL, &rho, &nu, ctx), WB_ERR_DOMAIN);
  assert_true(rho == 7.0 && nu == 7.0);
  wb_record_destroy(r);

  r = meta_record("", "d.csv", ctx);
  assert_int_equal(wb_record_read_insect(r, &insect, &wing, ctx), WB_ERR_MISSING_KEY);
  assert_string_equal(wb_context_message(ctx), "d.csv: no insect or wing metadata");
  assert_int_equal(wb_record_meta_path(NULL, WB_META_WING, path, sizeof path, ctx), WB_ERR_NULL);
  wb_record_destroy(r);
  wb_context_destroy(ctx);
}


/* Reading 1,200 wingbeats × 100 steps × 30 columns: well under a second. */
static void test_read_speed(void **state) {
  (void)state;
  const size_t n = 120000;
  wb_record *r = make_record(n, 1e-4, 25.0);
  for (int j = 0; j < 21; j++) {
    char name[32];
    snprintf(name, sizeof name, "extra_%d", j);
    assert_int_equal(wb_record_add_column(r, name, wb_record_column(r, 1), NULL, NULL), WB_OK);
  }
  char *path = wb_write_temp("", ".csv");
  wb_context *ctx = wb_context_create(1);
  struct timespec t0, t1, t2;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  assert_int_equal(wb_record_write(r, path, 0, ctx), WB_OK);
  clock_gettime(CLOCK_MONOTONIC, &t1);
  wb_record *back = NULL;
  assert_int_equal(wb_record_read(path, &back, ctx), WB_OK);
  clock_gettime(CLOCK_MONOTONIC, &t2);
  double tw = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
  double tr = (double)(t2.tv_sec - t1.tv_sec) + 1e-9 * (double)(t2.tv_nsec - t1.tv_nsec);
  printf("record of %zu rows x %d columns: write %.3f s, read %.3f s\n", n,
         wb_record_column_count(r), tw, tr);
  assert_int_equal(wb_record_rows(back), n);
  assert_int_equal(wb_record_column_count(back), 30);
  wb_record_destroy(back);
  wb_record_destroy(r);
  wb_context_destroy(ctx);
  remove(path);
  free(path);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_round_trip),   cmocka_unit_test(test_any_order),
      cmocka_unit_test(test_bom),
      cmocka_unit_test(test_malformed),    cmocka_unit_test(test_pose_spline),
      cmocka_unit_test(test_pose_at),      cmocka_unit_test(test_pose_lagged),
      cmocka_unit_test(test_pose_blocks),  cmocka_unit_test(test_pose_left_shared),
      cmocka_unit_test(test_dataset_split), cmocka_unit_test(test_metric),
      cmocka_unit_test(test_read_speed),   cmocka_unit_test(test_record_insect),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
