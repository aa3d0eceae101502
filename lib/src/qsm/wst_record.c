/* A record's wing states kept with the record (wst_record_fill,
 * wing_state_table_impl.h). A record does not change while it is evaluated,
 * and a fit evaluates the same rows many times, so each row's wing state,
 * pivot and rates at t_eq = t − T/8 (the Wagner terms, App. B and D: a
 * lagged pose interpolated from the record, wb_record_pose_lagged) are
 * kept, by wst_build_states over WST_RECORD_BLOCK rows, and later
 * evaluations copy them: what parametric kinematics cost per step is then
 * left, the point quantities and the forces. A block is kept by the second
 * evaluation that reads it: the first builds its rows in the evaluator's
 * own table and writes nothing here but a mark: fresh memory costs a page
 * fault per 4 KiB (10–20 µs on the virtual machine measured, more than the
 * arithmetic of the rows it holds), which a record read once (discovery
 * streams through its records) would pay for nothing.
 *
 * Memory, per row of the blocks evaluated twice and per hinge (at most
 * WST_RECORD_HINGES): for each wing the state (27 doubles), the pivot (3)
 * and the t_eq rates (12), 336 B, so 672 B per row; the poses are the
 * record's own memo (wb_record_poses), built by the same evaluation. */
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "data/record_impl.h"
#include "qsm/wing_state_table_impl.h"

/* The fields of the state at t_eq that wb_wing_state_rates sets: ω_b,w,
 * ω_b, ω_w (adjacent in wb_wing_state) and v_b. */
enum { EQ_OMEGAS = 9, EQ_N = EQ_OMEGAS + 3 };

typedef struct rec_block {
  double *pivot[2], *eq[2];
  wb_wing_state *state[2];
} rec_block;

/* The block of rows that failed (a pose or a state, or out of memory on the
 * way): their evaluations take wst_build_states, which reports the error. */
static rec_block FAILED;
/* A block of rows one evaluation has read (the next one builds it). */
static rec_block SEEN;

typedef struct rec_memo {
  wb_record_memo base; /* first: the record's list holds &base */
  double hinge[3];
  size_t blocks;
  _Atomic(rec_block *) block[]; /* NULL until read, &SEEN until built */
} rec_memo;

static void memo_destroy(wb_record_memo *base) {
  rec_memo *m = (rec_memo *)base;
  for (size_t b = 0; b < m->blocks; b++) {
    rec_block *blk = atomic_load_explicit(&m->block[b], memory_order_relaxed);
    if (blk != &FAILED && blk != &SEEN) free(blk);
  }
  free(m);
}

/* The record's memo of hinge h, pushed when absent and fewer than
 * WST_RECORD_HINGES other hinges have one; NULL otherwise. */
static rec_memo *memo_of(const wb_record *r, const double h[3]) {
  for (;;) {
    const wb_record_memo *head = wb_record_memos(r);
    int hinges = 0;
    for (const wb_record_memo *m = head; m; m = m->next) {
      if (m->destroy != memo_destroy) continue;
      rec_memo *rm = (rec_memo *)m;
      if (memcmp(rm->hinge, h, sizeof rm->hinge) == 0) return rm;
      hinges++;
    }
    if (hinges >= WST_RECORD_HINGES) return NULL;
    const size_t blocks = (r->rows + WST_RECORD_BLOCK - 1) / WST_RECORD_BLOCK;
    rec_memo *rm = malloc(sizeof *rm + blocks * sizeof rm->block[0]);
    if (!rm) return NULL;
    rm->base.destroy = memo_destroy;
    memcpy(rm->hinge, h, sizeof rm->hinge);
    rm->blocks = blocks;
    for (size_t b = 0; b < blocks; b++) atomic_init(&rm->block[b], NULL);
    if (wb_record_memo_push(r, head, &rm->base)) return rm;
    free(rm); /* another thread pushed a memo first: look again */
  }
}

/* Block b of the rows: wst_build_states of both wings into tmp (tables of
 * their own of WST_RECORD_BLOCK steps), copied out; &FAILED when a row
 * fails. */
static rec_block *block_build(const wb_record *r, const double h[3], size_t b,
                              wb_wing_state_table *const tmp[2], wb_context *local) {
  const size_t b0 = b * WST_RECORD_BLOCK;
  const size_t n = r->rows - b0 < WST_RECORD_BLOCK ? r->rows - b0 : WST_RECORD_BLOCK;
  const size_t doubles = 3 + EQ_N;
  rec_block *blk = malloc(sizeof *blk + 2 * n * (doubles * sizeof(double) + sizeof(wb_wing_state)));
  if (!blk) return &FAILED;
  if (wst_build_states(tmp, r, b0, h, (int)n, local) != WB_OK) {
    free(blk);
    return &FAILED;
  }
  double *d = (double *)(blk + 1);
  wb_wing_state *s = (wb_wing_state *)(d + 2 * n * doubles);
  for (int side = 0; side < 2; side++) {
    const wb_wing_state_table *w = tmp[side];
    blk->pivot[side] = d;
    blk->eq[side] = d + 3 * n;
    blk->state[side] = s;
    d += doubles * n;
    s += n;
    memcpy(blk->pivot[side], w->r_hinge, sizeof(double) * 3 * n);
    memcpy(blk->state[side], w->state, sizeof(wb_wing_state) * n);
    for (size_t i = 0; i < n; i++) {
      memcpy(blk->eq[side] + EQ_N * i, w->state_eq[i].omega_bw, sizeof(double) * EQ_OMEGAS);
      memcpy(blk->eq[side] + EQ_N * i + EQ_OMEGAS, w->state_eq[i].v_b, sizeof(double) * 3);
    }
  }
  return blk;
}

/* Copies rows [lo, hi) of block blk (first row b0) and of the record's
 * times t and poses P into the tables' steps from lo − row0: what
 * build_wing writes for a record. */
static void block_copy(wst_table *tb, const rec_block *blk, const double *t,
                       const double *const P[2], size_t b0, size_t row0, size_t lo, size_t hi) {
  const size_t n = hi - lo, i0 = lo - row0, k0 = lo - b0;
  for (int side = 0; side < 2; side++) {
    struct wb_wing_state_table *w = &tb->wing[side];
    memcpy(w->t + i0, t + lo, sizeof(double) * n);
    memcpy(w->pose + WB_POSE_N * i0, P[side] + WB_POSE_N * lo, sizeof(double) * WB_POSE_N * n);
    memcpy(w->r_hinge + 3 * i0, blk->pivot[side] + 3 * k0, sizeof(double) * 3 * n);
    memcpy(w->state + i0, blk->state[side] + k0, sizeof(wb_wing_state) * n);
    for (size_t i = 0; i < n; i++) {
      const double *e = blk->eq[side] + EQ_N * (k0 + i);
      memcpy(w->state_eq[i0 + i].omega_bw, e, sizeof(double) * EQ_OMEGAS);
      memcpy(w->state_eq[i0 + i].v_b, e + EQ_OMEGAS, sizeof(double) * 3);
    }
  }
}

/* Marks the blocks of rows [row0, end) that no evaluation has read as
 * read; 1 when there was one. */
static int first_reading(rec_memo *m, size_t row0, size_t end) {
  int first = 0;
  for (size_t b = row0 / WST_RECORD_BLOCK; b * WST_RECORD_BLOCK < end; b++) {
    rec_block *none = NULL;
    first |= atomic_compare_exchange_strong_explicit(&m->block[b], &none, &SEEN,
                                                     memory_order_acq_rel, memory_order_acquire);
  }
  return first;
}

int wst_record_fill(wst_table *tb, const wb_record *r, size_t row0, const double h[3],
                    int steps) {
  const double *t = wb_record_column_by_name(r, WB_COL_T);
  if (!t || steps < 1 || row0 + (size_t)steps > r->rows) return 0;
  rec_memo *m = memo_of(r, h);
  const size_t end = row0 + (size_t)steps;
  if (!m || first_reading(m, row0, end)) return 0;
  const double *const P[2] = {wb_record_poses(r, WB_RIGHT), wb_record_poses(r, WB_LEFT)};
  if (!P[0] || !P[1]) return 0;
  wb_wing_state_table *tmp[2] = {NULL, NULL};
  wb_context *local = NULL; /* a block's failures are not the caller's */
  int ok = 1;
  for (size_t b = row0 / WST_RECORD_BLOCK; ok && b * WST_RECORD_BLOCK < end; b++) {
    rec_block *blk = atomic_load_explicit(&m->block[b], memory_order_acquire);
    if (blk == &SEEN) {
      if (!local) local = wb_context_create(0);
      for (int side = 0; side < 2; side++)
        if (!tmp[side]) tmp[side] = wb_wing_state_table_create(WST_RECORD_BLOCK, local);
      blk = tmp[0] && tmp[1] && local ? block_build(r, m->hinge, b, tmp, local) : &FAILED;
      rec_block *installed = &SEEN;
      if (!atomic_compare_exchange_strong_explicit(&m->block[b], &installed, blk,
                                                   memory_order_acq_rel, memory_order_acquire)) {
        if (blk != &FAILED) free(blk); /* another thread built it first */
        blk = installed;
      }
    }
    if (blk == &FAILED) {
      ok = 0;
      break;
    }
    const size_t b0 = b * WST_RECORD_BLOCK, b1 = b0 + WST_RECORD_BLOCK;
    block_copy(tb, blk, t, P, b0, row0, row0 > b0 ? row0 : b0, end < b1 ? end : b1);
  }
  wb_wing_state_table_destroy(tmp[0]);
  wb_wing_state_table_destroy(tmp[1]);
  wb_context_destroy(local);
  return ok;
}
