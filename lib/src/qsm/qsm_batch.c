/* Batch evaluation: K parameter vectors of one kinematics on one evaluator
 * (qsm.h wb_qsm_eval_batch). The values of what the lanes path covers go
 * across SIMD lanes (qsm_batch_lanes.c); every other row, and the
 * derivatives, run the single-wingbeat path with the evaluator's array
 * stages switched on (wst_geometry.vector_alpha: the angles of attack
 * through numerics/vmath.h). */
#include <stdlib.h>
#include <string.h>

#include "numerics/vmath.h"
#include "qsm/qsm_batch_lanes.h"

/* One row's evaluation: value (dsummary NULL and nsel < 0) or derivatives. */
static wb_status batch_row(wb_qsm *q, const wb_kinematics *k, const double hinge[3], double t0,
                           int steps, const int *sel, int nsel, wb_qsm_summary *summary,
                           double *dsummary, wb_context *ctx) {
  if (nsel < 0) return wb_qsm_eval(q, k, hinge, t0, steps, summary, ctx);
  return wb_qsm_eval_derivatives(q, k, hinge, t0, steps, sel, nsel, summary, dsummary, ctx);
}

/* Puts "row R: " before the failing row's message. */
static wb_status name_row(wb_status st, int row, wb_context *ctx) {
  const char *msg = wb_context_message(ctx);
  char *copy = malloc(strlen(msg) + 1);
  if (!copy) return st; /* the row's own message stays */
  strcpy(copy, msg);
  st = wb_fail(ctx, st, "row %d: %s", row, *copy ? copy : wb_strerror(st));
  free(copy);
  return st;
}

/* The rows of both entry points: a working copy of k takes each row's
 * parameters in turn. nsel < 0: values only. */
static wb_status batch_rows(wb_qsm *q, const wb_kinematics *k, const double *params, int K,
                            const double hinge[3], double t0, int steps, const int *sel,
                            int nsel, wb_qsm_summary *summaries, double *dsummaries,
                            wb_context *ctx) {
  if (!q || !k || !params || !summaries)
    return wb_fail(ctx, WB_ERR_NULL, "wb_qsm_eval_batch: NULL argument");
  if (K < 0) return wb_fail(ctx, WB_ERR_SIZE, "wb_qsm_eval_batch: K = %d < 0", K);
  int r0 = 0;
  if (nsel < 0) {
    wb_status st = qsm_batch_lanes(q, k, params, K, hinge, t0, steps, summaries, &r0, ctx);
    if (st != WB_OK) return st;
    if (r0 == K) return WB_OK;
  }
  wb_kinematics *w = wb_kinematics_copy(k);
  if (!w) return wb_fail(ctx, WB_ERR_NOMEM, "wb_qsm_eval_batch: out of memory");
  const size_t np = (size_t)wb_kinematics_param_count(k);
  const size_t nd = nsel < 0 ? 0 : (size_t)(sel ? nsel : (int)np);
  const size_t per = (size_t)WB_QSM_FIGURE_COUNT * nd;
  wb_status st = WB_OK;
  q->batch = 1;
  int r = r0;
  for (; r < K && st == WB_OK; r++) {
    st = wb_kinematics_set_params(w, params + (size_t)r * np, ctx);
    if (st == WB_OK)
      st = batch_row(q, w, hinge, t0, steps, sel, nsel, &summaries[r],
                     dsummaries ? dsummaries + (size_t)r * per : NULL, ctx);
  }
  q->batch = 0;
  wb_kinematics_destroy(w);
  return st == WB_OK ? WB_OK : name_row(st, r - 1, ctx);
}

wb_status wb_qsm_eval_batch(wb_qsm *q, const wb_kinematics *k, const double *params, int K,
                            const double hinge[3], double t0, int steps,
                            wb_qsm_summary *summaries, wb_context *ctx) {
  return batch_rows(q, k, params, K, hinge, t0, steps, NULL, -1, summaries, NULL, ctx);
}

wb_status wb_qsm_eval_batch_derivatives(wb_qsm *q, const wb_kinematics *k, const double *params,
                                        int K, const double hinge[3], double t0, int steps,
                                        const int *sel, int nsel, wb_qsm_summary *summaries,
                                        double *dsummaries, wb_context *ctx) {
  if (sel && nsel < 0)
    return wb_fail(ctx, WB_ERR_SIZE, "wb_qsm_eval_batch_derivatives: nparams %d < 0", nsel);
  return batch_rows(q, k, params, K, hinge, t0, steps, sel, sel ? nsel : 0, summaries,
                    dsummaries, ctx);
}

int wb_qsm_batch_lanes(const wb_qsm *q, const wb_kinematics *k) {
  return qsm_batch_lanes_cover(q, k);
}

const char *wb_qsm_batch_simd(void) { return wb_simd_name(wb_simd_active()); }

const char *wb_qsm_set_batch_simd(const char *level) {
  return wb_simd_name(wb_simd_force(wb_simd_parse(level)));
}
