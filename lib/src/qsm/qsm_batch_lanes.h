/* Private: the batch's lanes path (qsm_batch_lanes.c), rows evaluated
 * across SIMD lanes, for wb_qsm_eval_batch (qsm_batch.c). */
#ifndef WB_QSM_BATCH_LANES_H
#define WB_QSM_BATCH_LANES_H
#include "qsm/qsm_impl.h"

/* 1 when the lanes path takes batches of k on q (qsm.h
 * wb_qsm_batch_lanes): a SIMD level above portable, every body channel of
 * k constant. */
int qsm_batch_lanes_cover(const wb_qsm *q, const wb_kinematics *k);

/* Rows 0 .. *done − 1 of the batch evaluated on the lanes (summaries and,
 * when *done = K, the evaluator's outputs and table the last row's); the
 * caller's row loop does the rest. *done = 0 when the path does not cover
 * k (or the arguments are bad: the row loop reports them). Errors:
 * WB_ERR_NOMEM. */
wb_status qsm_batch_lanes(wb_qsm *q, const wb_kinematics *k, const double *params, int K,
                          const double hinge[3], double t0, int steps,
                          wb_qsm_summary *summaries, int *done, wb_context *ctx);
#endif
