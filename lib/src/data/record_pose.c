/* The record→pose bridge (wingbeat/record.h): pose jets at rows, at any
 * time, and lagged for Wagner lookups, with derivatives from rate columns
 * or from the not-a-knot spline of wingbeat/signal.h. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "data/record_impl.h"
#include "numerics/cubic_spline.h"

enum { FIRST_LEFT = 3, FIRST_BODY = 6 };

/* ---- the channels' columns ------------------------------------------------------ */

static void cols_find(const wb_record *r, wb_record_cols *rc) {
  rc->t = wb_record_column_by_name(r, WB_COL_T);
  for (int c = 0; c < WB_RECORD_CHANNELS; c++)
    for (int k = 0; k < 3; k++) {
      const char *name = wb_record_channels[c].name[k];
      rc->col[c][k] = name ? wb_record_column_by_name(r, name) : NULL;
    }
}

/* The channel that feeds the angle slots of `side`: the left wing's own
 * columns when present, else the right wing's. */
static int angle_channel(const wb_record_cols *rc, wb_side side, int angle) {
  return side == WB_LEFT && rc->col[FIRST_LEFT + angle][0] ? FIRST_LEFT + angle : angle;
}

/* 1 when the left wing has a column of its own angles. */
static int own_left(const wb_record_cols *rc) {
  int own = 0;
  for (int a = 0; a < 3; a++) own |= angle_channel(rc, WB_LEFT, a) != a;
  return own;
}

/* ---- spline derivatives over blocks ------------------------------------------- */

enum { WINDOW = WB_RECORD_SPLINE_BLOCK + 2 * WB_RECORD_SPLINE_MARGIN };

/* Rows [*w0, *w1) of the window of the spline block that holds row r0: the
 * block's WB_RECORD_SPLINE_BLOCK rows plus WB_RECORD_SPLINE_MARGIN rows on
 * each side, cut at the record's n rows. */
static void spline_window(size_t n, size_t r0, size_t *w0, size_t *w1) {
  size_t b0 = r0 / WB_RECORD_SPLINE_BLOCK * WB_RECORD_SPLINE_BLOCK;
  size_t b1 = b0 + WB_RECORD_SPLINE_BLOCK < n ? b0 + WB_RECORD_SPLINE_BLOCK : n;
  *w0 = b0 > WB_RECORD_SPLINE_MARGIN ? b0 - WB_RECORD_SPLINE_MARGIN : 0;
  *w1 = b1 + WB_RECORD_SPLINE_MARGIN < n ? b1 + WB_RECORD_SPLINE_MARGIN : n;
}

/* The not-a-knot spline of a window's times, factored, without its sample
 * sensitivities (what wb_signal_create_table would also compute, in
 * O(window²)): the same factorization, solve and evaluation. The
 * factorization depends on the times alone, so the channels of one block
 * share it (jets_build, wb_record_derive_rates). */
typedef struct window_spline {
  wb_cubic_spline sp;
  double mem[7 * WINDOW];
} window_spline;

static void window_factor(window_spline *ws, const double *t, size_t w0, size_t w1) {
  ws->sp = wb_cubic_spline_init(WB_CUBIC_SPLINE_NOT_A_KNOT, (int)(w1 - w0), 0.0);
  wb_cubic_spline_attach(&ws->sp, ws->mem);
  memcpy(ws->sp.x, t + w0, (w1 - w0) * sizeof(double));
  wb_cubic_spline_factor_knots(&ws->sp);
}

/* The window of the block at row b factored into ws when the record has at
 * least 2 rows and the window's times are finite and increasing (1); 0
 * otherwise (block_spline, given no window, then reports why). */
static int block_factor(const double *t, size_t n, size_t b, window_spline *ws) {
  size_t w0, w1;
  spline_window(n, b, &w0, &w1);
  int ok = n >= 2 && w1 - w0 <= WINDOW;
  for (size_t i = w0; i < w1 && ok; i++) ok = isfinite(t[i]) && (i == w0 || t[i] > t[i - 1]);
  if (ok) window_factor(ws, t, w0, w1);
  return ok;
}

/* First and second derivatives (d1, d2; either NULL) at rows [r0, r1) of
 * the not-a-knot spline through (t, y), built on the window of the block
 * that holds them (spline_window). [r0, r1) must lie in one block. Results
 * go to d1[i − r0], d2[i − r0]. The blocks are fixed by the row index
 * alone, so a single-row call and a whole-record pass give identical
 * numbers. ws: NULL, or that window's spline already factored, its times
 * checked (finite, increasing). The rows are knots of the window:
 * wb_cubic_spline_eval_knot. */
static wb_status block_spline(const wb_record *r, const double *t, const double *y, size_t r0,
                              size_t r1, double *d1, double *d2, window_spline *ws,
                              wb_context *ctx) {
  size_t n = r->rows, w0, w1;
  if (n < 2)
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: spline derivatives need at least 2 rows",
                   wb_record_label(r));
  spline_window(n, r0, &w0, &w1);
  for (size_t i = w0; i < w1; i++) {
    if (!isfinite(y[i]) || (!ws && !isfinite(t[i])))
      return wb_fail(ctx, WB_ERR_NONFINITE, "%s: row %zu: %s not finite", wb_record_label(r),
                     i, isfinite(t[i]) ? "a value" : "the time");
    if (!ws && i > w0 && !(t[i] > t[i - 1]))
      return wb_fail(ctx, WB_ERR_DOMAIN, "%s: times not strictly increasing at row %zu",
                     wb_record_label(r), i);
  }
  window_spline own;
  if (!ws) {
    if (w1 - w0 > WINDOW)
      return wb_fail(ctx, WB_ERR_DOMAIN, "record spline: window of %zu rows", w1 - w0);
    window_factor(&own, t, w0, w1);
    ws = &own;
  }
  wb_cubic_spline_update(&ws->sp, y + w0);
  for (size_t i = r0; i < r1; i++) {
    double v[4];
    wb_cubic_spline_eval_knot(&ws->sp, y + w0, (int)(i - w0), v);
    if (d1) d1[i - r0] = v[1];
    if (d2) d2[i - r0] = v[2];
  }
  return WB_OK;
}

/* 1 when channel c has a value column and a derivative taken from a
 * spline (no rate column, or an acceleration from the rate's spline). */
static int needs_spline(const wb_record_cols *rc, int c) {
  const double *const *col = rc->col[c];
  return col[0] && (!col[1] || (wb_record_channels[c].orders == 2 && !col[2]));
}

/* Derivatives of orders 1..orders of channel c at rows [r0, r1) (one
 * spline block) into out[(i − r0) * 3 + k]; the value goes to k = 0. Rule
 * (record.h): a column when present; an acceleration without its column
 * from the rate column's spline when that exists; otherwise the value's
 * spline. ws as for block_spline. */
static wb_status channel_jets(const wb_record *r, const wb_record_cols *rc, int c, size_t r0,
                              size_t r1, double *out, window_spline *ws, wb_context *ctx) {
  const int orders = wb_record_channels[c].orders;
  const double *y = rc->col[c][0];
  size_t m = r1 - r0;
  if (!y) { /* optional channel, constantly zero */
    memset(out, 0, 3 * m * sizeof *out);
    return WB_OK;
  }
  const double *rate = rc->col[c][1];
  const double *acc = orders == 2 ? rc->col[c][2] : NULL;
  double d1[WB_RECORD_SPLINE_BLOCK], d2[WB_RECORD_SPLINE_BLOCK];
  wb_status st = WB_OK;
  if (!rate) st = block_spline(r, rc->t, y, r0, r1, d1, d2, ws, ctx);
  else if (orders == 2 && !acc) st = block_spline(r, rc->t, rate, r0, r1, d2, NULL, ws, ctx);
  if (st != WB_OK) return st;
  for (size_t i = 0; i < m; i++) {
    double *o = out + 3 * i;
    o[0] = y[r0 + i];
    o[1] = rate ? rate[r0 + i] : d1[i];
    o[2] = orders < 2 ? 0.0 : acc ? acc[r0 + i] : d2[i];
  }
  return WB_OK;
}

/* ---- the record's poses, built once ---------------------------------------------- */

/* The pose of a row of `side` from the jets of its channels, jet[c][k]
 * (the channels that feed the side: angle_channel and the body's). */
static void pose_assemble(const wb_record_cols *rc, wb_side side,
                          const double *const jet[WB_RECORD_CHANNELS], double pose[WB_POSE_N]) {
  for (int i = 0; i < WB_POSE_N; i++) pose[i] = 0.0;
  for (int c = 0; c < WB_RECORD_CHANNELS; c++) {
    if (c >= FIRST_LEFT && c < FIRST_BODY) continue;
    const int src = c < FIRST_LEFT ? angle_channel(rc, side, c) : c;
    const wb_record_channel *ch = &wb_record_channels[src];
    const double *j = jet[src];
    if (ch->orders == 2) {
      for (int k = 0; k < 3; k++) pose[ch->slot + k] = ch->sign * j[k];
    } else {
      pose[ch->slot] = ch->sign * j[0];
      pose[ch->slot - WB_POSE_VEL + WB_POSE_ACC] = ch->sign * j[1];
    }
  }
}

/* The pose of every row of each side, pose[side][WB_POSE_N * row], computed
 * block by block (the window's factorization shared by the block's
 * channels) exactly as a single row's call computes them (row_pose: the
 * blocks depend on the row index alone), so the numbers are the same bit
 * for bit, and a pose costs a copy. pose[1] == pose[0] without left-wing
 * angle columns (the same channels feed every slot, angle_channel). Both
 * NULL when a row failed or memory was short: each row's call then
 * assembles its pose and reports any failure. */
struct wb_record_jets {
  double *pose[2];
};

static void jets_free(wb_record_jets *J) {
  if (!J) return;
  if (J->pose[1] != J->pose[0]) free(J->pose[1]);
  free(J->pose[0]);
  free(J);
}

void wb_record_jets_drop(wb_record *r) {
  jets_free(atomic_exchange_explicit(&r->jets, NULL, memory_order_acq_rel));
}

/* 1 when channel c feeds the pose of a side with out[side] != NULL. */
static int channel_wanted(const wb_record_cols *rc, int c, double *const out[2]) {
  if (c >= FIRST_BODY) return 1;
  const int left = out[WB_LEFT] && angle_channel(rc, WB_LEFT, c % FIRST_LEFT) == c;
  return c < FIRST_LEFT ? out[WB_RIGHT] || left : left;
}

/* The poses of rows [r0, r1) (one spline block) of each side with
 * out[side] != NULL into out[side][WB_POSE_N * (i − r0)], the window's
 * factorization shared by the channels, exactly as a single row's call
 * computes them (row_pose: the blocks depend on the row index alone); 0
 * when a row failed (its own call reports why). */
static int block_poses(const wb_record *r, const wb_record_cols *rc, size_t r0, size_t r1,
                       double *const out[2]) {
  double jets[WB_RECORD_CHANNELS][3 * WB_RECORD_SPLINE_BLOCK];
  window_spline ws;
  int factored = -1; /* not yet; 0: the window's times are bad */
  for (int c = 0; c < WB_RECORD_CHANNELS; c++) {
    if (!channel_wanted(rc, c, out)) continue;
    const int spline = needs_spline(rc, c);
    if (spline && factored < 0) factored = block_factor(rc->t, r->rows, r0, &ws);
    /* failures are not the caller's yet: the row's own call reports them */
    if ((spline && !factored) ||
        channel_jets(r, rc, c, r0, r1, jets[c], spline ? &ws : NULL, NULL) != WB_OK)
      return 0;
  }
  /* without left-wing columns the sides' poses are the same */
  const int copy = out[WB_RIGHT] && out[WB_LEFT] && !own_left(rc);
  for (size_t i = r0; i < r1; i++) {
    const double *jet[WB_RECORD_CHANNELS];
    for (int c = 0; c < WB_RECORD_CHANNELS; c++) jet[c] = jets[c] + 3 * (i - r0);
    const size_t o = (size_t)WB_POSE_N * (i - r0);
    for (int s = 0; s < 2; s++)
      if (s == WB_LEFT && copy)
        memcpy(out[s] + o, out[WB_RIGHT] + o, sizeof(double) * WB_POSE_N);
      else if (out[s])
        pose_assemble(rc, (wb_side)s, jet, out[s] + o);
  }
  return 1;
}

/* block_poses of rows [row0, row0 + n), block by block. */
static int rows_poses(const wb_record *r, const wb_record_cols *rc, size_t row0, size_t n,
                      double *const out[2]) {
  int ok = 1;
  for (size_t b = row0, end = row0 + n; ok && b < end;) {
    const size_t e0 = (b / WB_RECORD_SPLINE_BLOCK + 1) * WB_RECORD_SPLINE_BLOCK;
    const size_t e = e0 < end ? e0 : end;
    double *o[2];
    for (int s = 0; s < 2; s++) o[s] = out[s] ? out[s] + (size_t)WB_POSE_N * (b - row0) : NULL;
    ok = block_poses(r, rc, b, e, o);
    b = e;
  }
  return ok;
}

/* The poses of struct wb_record_jets into J->pose (left NULL on failure). */
static void poses_build(const wb_record *r, wb_record_jets *J) {
  wb_record_cols rc;
  cols_find(r, &rc);
  const int sides = own_left(&rc) ? 2 : 1;
  const size_t n = r->rows;
  double *P[2] = {NULL, NULL};
  for (int s = 0; s < sides; s++) P[s] = malloc(sizeof(double) * WB_POSE_N * (n ? n : 1));
  if (!P[0] || !P[sides - 1] || !rows_poses(r, &rc, 0, n, P)) {
    for (int s = 0; s < sides; s++) free(P[s]);
    return;
  }
  J->pose[0] = P[0];
  J->pose[1] = P[sides - 1];
}

/* The record's poses, built by the first caller; NULL only when out of
 * memory (poses then take the per-row path). The record is const to its
 * readers: the memo changes no result, and concurrent first calls each
 * build one and keep the one installed first. */
static const wb_record_jets *record_jets(const wb_record *r) {
  wb_record *memo = (wb_record *)r;
  wb_record_jets *J = atomic_load_explicit(&memo->jets, memory_order_acquire);
  if (J) return J;
  J = calloc(1, sizeof *J);
  if (!J) return NULL;
  poses_build(r, J);
  wb_record_jets *installed = NULL;
  if (!atomic_compare_exchange_strong_explicit(&memo->jets, &installed, J, memory_order_acq_rel,
                                               memory_order_acquire)) {
    jets_free(J);
    return installed;
  }
  return J;
}

/* The record's poses when a call has built them, else NULL (none built). */
static const wb_record_jets *jets_kept(const wb_record *r) {
  return atomic_load_explicit(&((wb_record *)r)->jets, memory_order_acquire);
}

/* ---- poses without the memo ------------------------------------------------------ */

int wb_record_poses_rows(const wb_record *r, size_t row0, size_t n, double *const out[2],
                         wb_record_pose_cache *c) {
  c->known[WB_RIGHT] = c->known[WB_LEFT] = NULL;
  c->row0 = row0;
  c->n = n;
  c->have_cols = 0;
  c->next = 0;
  for (int k = 0; k < WB_RECORD_CACHE_SLOTS; k++) c->block[k] = SIZE_MAX;
  if (row0 > r->rows || n > r->rows - row0) return 0;
  const wb_record_jets *J = jets_kept(r);
  int ok;
  if (J) { /* its poses, or NULL: a row failed */
    ok = J->pose[WB_RIGHT] != NULL;
    for (int s = 0; ok && s < 2; s++)
      if (out[s])
        memcpy(out[s], J->pose[s] + (size_t)WB_POSE_N * row0, sizeof(double) * WB_POSE_N * n);
  } else {
    cols_find(r, &c->cols);
    c->have_cols = 1;
    ok = c->cols.t && rows_poses(r, &c->cols, row0, n, out);
  }
  if (ok) {
    c->known[WB_RIGHT] = out[WB_RIGHT];
    c->known[WB_LEFT] = out[WB_LEFT];
  }
  return ok;
}

/* Row i's pose of `side` from c: its known rows, else the slot of the
 * block that holds it (built when absent, over the slot refilled next);
 * NULL when the block's rows failed (the row's own call reports why). */
static const double *cache_pose(wb_record_pose_cache *c, const wb_record *r, wb_side side,
                                size_t i) {
  if (c->known[side] && i - c->row0 < c->n)
    return c->known[side] + (size_t)WB_POSE_N * (i - c->row0);
  if (!c->have_cols) {
    cols_find(r, &c->cols);
    c->have_cols = 1;
  }
  /* without left-wing columns both sides have the same poses (block_poses) */
  const int key = own_left(&c->cols) ? (int)side : WB_RIGHT;
  const size_t b = i / WB_RECORD_SPLINE_BLOCK * WB_RECORD_SPLINE_BLOCK;
  for (int k = 0; k < WB_RECORD_CACHE_SLOTS; k++)
    if (c->block[k] == b && c->side[k] == key) return c->pose[k] + (size_t)WB_POSE_N * (i - b);
  const int k = c->next;
  c->next = (k + 1) % WB_RECORD_CACHE_SLOTS;
  double *out[2] = {NULL, NULL};
  out[key] = c->pose[k];
  const size_t e = b + WB_RECORD_SPLINE_BLOCK < r->rows ? b + WB_RECORD_SPLINE_BLOCK : r->rows;
  c->block[k] = SIZE_MAX;
  if (!block_poses(r, &c->cols, b, e, out)) return NULL;
  c->block[k] = b;
  c->side[k] = key;
  return c->pose[k] + (size_t)WB_POSE_N * (i - b);
}

/* ---- pose at a row ------------------------------------------------------------------ */

static wb_status check_args(const wb_record *r, wb_side side, const double *pose,
                            wb_context *ctx) {
  if (!r || !pose) return wb_fail(ctx, WB_ERR_NULL, "record pose: NULL argument");
  if (side != WB_RIGHT && side != WB_LEFT)
    return wb_fail(ctx, WB_ERR_DOMAIN, "record pose: invalid side %d", (int)side);
  if (!wb_record_column_by_name(r, WB_COL_T) || r->rows == 0)
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: no rows or no %s column", wb_record_label(r),
                   WB_COL_T);
  return WB_OK;
}

/* The pose of one row from its blocks' splines and the columns, channel by
 * channel (the first failure is the one reported). */
static wb_status row_pose(const wb_record *r, wb_side side, size_t row, double pose[WB_POSE_N],
                          wb_context *ctx) {
  wb_record_cols rc;
  cols_find(r, &rc);
  double own[WB_RECORD_CHANNELS][3];
  const double *jet[WB_RECORD_CHANNELS];
  for (int c = 0; c < WB_RECORD_CHANNELS; c++) {
    jet[c] = own[c];
    if (c >= FIRST_LEFT && c < FIRST_BODY) continue;
    const int src = c < FIRST_LEFT ? angle_channel(&rc, side, c) : c;
    wb_status st = channel_jets(r, &rc, src, row, row + 1, own[src], NULL, ctx);
    if (st != WB_OK) return st;
  }
  pose_assemble(&rc, side, jet, pose);
  return WB_OK;
}

/* check_args and a row in range. */
static wb_status check_row(const wb_record *r, wb_side side, size_t row, const double *pose,
                           wb_context *ctx) {
  wb_status st = check_args(r, side, pose, ctx);
  if (st != WB_OK) return st;
  if (row >= r->rows)
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: row %zu out of range (%zu rows)",
                   wb_record_label(r), row, r->rows);
  return WB_OK;
}

const double *wb_record_poses(const wb_record *r, wb_side side) {
  const wb_record_jets *J = record_jets(r);
  return J ? J->pose[side] : NULL;
}

wb_status wb_record_pose(const wb_record *r, wb_side side, size_t row,
                         double pose[WB_POSE_N], wb_context *ctx) {
  wb_status st = check_row(r, side, row, pose, ctx);
  if (st != WB_OK) return st;
  const wb_record_jets *J = record_jets(r);
  if (J && J->pose[side]) {
    memcpy(pose, J->pose[side] + (size_t)WB_POSE_N * row, sizeof(double) * WB_POSE_N);
    return WB_OK;
  }
  return row_pose(r, side, row, pose, ctx);
}

wb_status wb_record_derive_rates(wb_record *r, wb_context *ctx) {
  if (!r) return wb_fail(ctx, WB_ERR_NULL, "wb_record_derive_rates: NULL record");
  if (!wb_record_column_by_name(r, WB_COL_T))
    return wb_fail(ctx, WB_ERR_MISSING_KEY, "%s: no %s column", wb_record_label(r), WB_COL_T);
  double *jets = malloc(3 * WB_RECORD_SPLINE_BLOCK * sizeof *jets);
  if (!jets) return wb_fail(ctx, WB_ERR_NOMEM, "record: out of memory");
  wb_status st = WB_OK;
  int added = 0;
  for (int c = 0; c < WB_RECORD_CHANNELS && st == WB_OK; c++) {
    const wb_record_channel *ch = &wb_record_channels[c];
    wb_record_cols rc; /* the columns as they are now */
    cols_find(r, &rc);
    if (!rc.col[c][0]) continue;
    int missing[3] = {0, 0, 0}, any = 0;
    for (int k = 1; k <= ch->orders; k++) any |= missing[k] = !rc.col[c][k];
    if (!any) continue;
    /* all jets first (they read the columns as they are now), then add */
    double *filled[3] = {NULL, NULL, NULL};
    for (int k = 1; k <= ch->orders && st == WB_OK; k++)
      if (missing[k] && !(filled[k] = malloc((r->rows ? r->rows : 1) * sizeof(double))))
        st = wb_fail(ctx, WB_ERR_NOMEM, "record: out of memory");
    for (size_t b = 0; b < r->rows && st == WB_OK; b += WB_RECORD_SPLINE_BLOCK) {
      size_t e = b + WB_RECORD_SPLINE_BLOCK < r->rows ? b + WB_RECORD_SPLINE_BLOCK : r->rows;
      st = channel_jets(r, &rc, c, b, e, jets, NULL, ctx);
      for (size_t i = b; i < e && st == WB_OK; i++)
        for (int k = 1; k <= ch->orders; k++)
          if (filled[k]) filled[k][i] = jets[3 * (i - b) + k];
    }
    for (int k = 1; k <= ch->orders && st == WB_OK; k++)
      if (filled[k]) {
        st = wb_record_add_column(r, ch->name[k], filled[k], NULL, ctx);
        added = 1;
      }
    for (int k = 1; k <= ch->orders; k++) free(filled[k]);
  }
  free(jets);
  if (st == WB_OK && added) st = wb_record_set_meta(r, "rates", "spline", ctx);
  return st;
}

/* ---- interpolation -------------------------------------------------------------- */

/* Cubic Hermite interpolant on an interval of width h at s ∈ [0, 1] from
 * values y and slopes d at both ends. */
static double hermite(double y0, double d0, double y1, double d1, double h, double s) {
  double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * d0 + (-2 * s3 + 3 * s2) * y1 +
         (s3 - s2) * h * d1;
}

/* Interpolates the pose between two rows' jets p0, p1 into out, for the
 * slots of the angles [a0, a1) (3 slots each) and, with `velocity`, the
 * body velocity and acceleration. */
static void interpolate(const double *p0, const double *p1, double h, double s, int a0, int a1,
                        int velocity, double *out) {
  for (int a = a0; a < a1; a++) {
    int k = 3 * a;
    out[k] = hermite(p0[k], p0[k + 1], p1[k], p1[k + 1], h, s);
    out[k + 1] = hermite(p0[k + 1], p0[k + 2], p1[k + 1], p1[k + 2], h, s);
    out[k + 2] = (1 - s) * p0[k + 2] + s * p1[k + 2];
  }
  if (!velocity) return;
  for (int c = 0; c < 3; c++) {
    int v = WB_POSE_VEL + c, a = WB_POSE_ACC + c;
    out[v] = hermite(p0[v], p0[a], p1[v], p1[a], h, s);
    out[a] = (1 - s) * p0[a] + s * p1[a];
  }
}

/* Largest i in [lo, hi) with t[i] <= x (lo when x < t[lo]). */
static size_t find_interval(const double *t, size_t lo, size_t hi, double x) {
  while (hi - lo > 1) {
    size_t mid = lo + (hi - lo) / 2;
    if (t[mid] <= x)
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

/* What the interpolations of one side read, looked up once: the times,
 * the record's poses (P; else the cache when the record has no memo of
 * poses; else wb_record_pose per row), the periodic metadata and, in a
 * periodic record, the wingbeat [b, e) last found. */
typedef struct pose_source {
  const wb_record *r;
  wb_side side;
  const double *t;
  size_t n;
  const double *P;
  wb_record_pose_cache *cache;
  int periodic;
  double period;
  size_t b, e; /* e == 0: none yet */
} pose_source;

/* r and side checked (check_args). c NULL: the record's memo of poses,
 * built if need be; otherwise c unless the record has a memo. */
static void source_init(pose_source *s, const wb_record *r, wb_side side,
                        wb_record_pose_cache *c) {
  const wb_record_jets *J = c ? jets_kept(r) : record_jets(r);
  s->r = r;
  s->side = side;
  s->t = wb_record_column_by_name(r, WB_COL_T);
  s->n = r->rows;
  s->P = J ? J->pose[side] : NULL;
  s->cache = J ? NULL : c; /* a memo without poses: each row's own call */
  s->periodic = wb_record_periodic(r);
  s->period = s->periodic ? 1.0 / wb_record_frequency(r) : 0.0;
  s->b = s->e = 0;
}

/* wb_record_pose of row i. */
static wb_status source_pose(const pose_source *s, size_t i, double p[WB_POSE_N],
                             wb_context *ctx) {
  const double *q = s->P       ? s->P + (size_t)WB_POSE_N * i
                    : s->cache ? cache_pose(s->cache, s->r, s->side, i)
                               : NULL;
  if (!q) return wb_record_pose(s->r, s->side, i, p, ctx);
  memcpy(p, q, sizeof(double) * WB_POSE_N);
  return WB_OK;
}

/* Pose at time x restricted to the angle slots [a0, a1) and, optionally,
 * the velocity (other slots of out untouched); first / last state held. */
static wb_status pose_at_slots(const pose_source *src, double x, int a0, int a1, int velocity,
                               double *out, wb_context *ctx) {
  const double *t = src->t;
  size_t n = src->n;
  double p0[WB_POSE_N], p1[WB_POSE_N];
  wb_status st;
  if (!(x > t[0]) || !(x < t[n - 1])) {
    st = source_pose(src, x > t[0] ? n - 1 : 0, p0, ctx);
    if (st == WB_OK) interpolate(p0, p0, 1.0, 0.0, a0, a1, velocity, out);
    return st;
  }
  size_t i = find_interval(t, 0, n, x);
  st = source_pose(src, i, p0, ctx);
  if (st == WB_OK) st = source_pose(src, i + 1, p1, ctx);
  if (st == WB_OK) {
    double h = t[i + 1] - t[i];
    interpolate(p0, p1, h, (x - t[i]) / h, a0, a1, velocity, out);
  }
  return st;
}

/* wb_record_pose_at at t, checked finite. */
static wb_status pose_at(const pose_source *src, double t, double pose[WB_POSE_N],
                         wb_context *ctx) {
  if (!isfinite(t)) return wb_fail(ctx, WB_ERR_NONFINITE, "record pose: time %g", t);
  return pose_at_slots(src, t, 0, WB_POSE_VEL / 3, 1, pose, ctx);
}

wb_status wb_record_pose_at(const wb_record *r, wb_side side, double t,
                            double pose[WB_POSE_N], wb_context *ctx) {
  wb_status st = check_args(r, side, pose, ctx);
  if (st != WB_OK) return st;
  pose_source src;
  source_init(&src, r, side, NULL);
  return pose_at(&src, t, pose, ctx);
}

/* wb_record_pose_lagged of a row in range, lag finite. A periodic record's
 * wingbeat of the row is the one last found when it holds the row (the
 * wingbeats are runs of rows: wb_record_wingbeat_of_row finds the same). */
static wb_status pose_lagged(pose_source *src, size_t row, double lag, double pose[WB_POSE_N],
                             wb_context *ctx) {
  const double *t = src->t;
  double x = t[row] - lag;
  if (!src->periodic) return pose_at(src, x, pose, ctx);
  /* body channels (θ_SP, attitude: angles 3..6, and velocity) at t − lag */
  wb_status st = pose_at_slots(src, x, 3, WB_POSE_VEL / 3, 1, pose, ctx);
  if (st != WB_OK) return st;
  /* wing angles: the row's own periodic wingbeat at the wrapped time */
  if (!(src->b <= row && row < src->e)) wb_record_wingbeat_of_row(src->r, row, &src->b, &src->e);
  const size_t b = src->b, e = src->e;
  double period = src->period;
  double xw = t[b] + fmod(fmod(x - t[b], period) + period, period);
  double p0[WB_POSE_N], p1[WB_POSE_N], h, s;
  if (xw <= t[e - 1]) {
    size_t i = find_interval(t, b, e, xw);
    if (i + 1 >= e) i = e - 1 > b ? e - 2 : b; /* xw == t[e − 1] */
    st = source_pose(src, i, p0, ctx);
    if (st == WB_OK) st = source_pose(src, i + 1 < e ? i + 1 : i, p1, ctx);
    h = i + 1 < e ? t[i + 1] - t[i] : 1.0;
    s = i + 1 < e ? (xw - t[i]) / h : 0.0;
  } else { /* between the last row and the first row one period later */
    st = source_pose(src, e - 1, p0, ctx);
    if (st == WB_OK) st = source_pose(src, b, p1, ctx);
    h = t[b] + period - t[e - 1];
    s = (xw - t[e - 1]) / h;
  }
  if (st == WB_OK) interpolate(p0, p1, h, s, 0, 3, 0, pose);
  return st;
}

wb_status wb_record_pose_lagged(const wb_record *r, wb_side side, size_t row, double lag,
                                double pose[WB_POSE_N], wb_context *ctx) {
  return wb_record_poses_lagged(r, side, row, 1, lag, NULL, pose, ctx);
}

wb_status wb_record_poses_lagged(const wb_record *r, wb_side side, size_t row0, size_t n,
                                 double lag, wb_record_pose_cache *c, double *poses,
                                 wb_context *ctx) {
  if (n == 0) return WB_OK;
  wb_status st = check_row(r, side, row0 + n - 1, poses, ctx);
  if (st != WB_OK) return st;
  if (!isfinite(lag)) return wb_fail(ctx, WB_ERR_NONFINITE, "record pose: lag %g", lag);
  pose_source src;
  source_init(&src, r, side, c);
  for (size_t i = 0; i < n && st == WB_OK; i++)
    st = pose_lagged(&src, row0 + i, lag, poses + (size_t)WB_POSE_N * i, ctx);
  return st;
}
