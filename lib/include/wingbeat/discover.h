/* wingbeat/discover.h -- data-driven discovery of missing QSM mechanisms
 * (paper Sec. II B "Data-driven model discovery", App. C "Feature
 * elimination", Figs. 5 and 7c): the discovery data and the ridge
 * elimination over the candidate library of wingbeat/candidates.h (element
 * functions, candidates, App. C "Candidate functions", Table 4).
 *
 * Discovery point. The paper evaluates v_w, a_w and α "of the wing" without
 * naming the point. wingbeat uses the representative point of chordwise
 * translational lift, p̂_tc of wb_qsm_points (App. B): it is the point whose
 * one-point force best correlates with the integrated force, so candidates
 * built from it are the ones that can become one-point model terms. Any
 * other point can be given (wb_discover_data_create).
 *
 * ---- Elimination (App. C "Feature elimination") ----------------------------
 *
 * Θ holds the conventional QSM's features (wb_qsm_features, b0 left out:
 * the intercept is handled by centring) and the candidates; columns are
 * standardized with the training rows' means and standard deviations; the
 * ridge problem (1/N)‖Zβ − y_c‖² + λ‖β‖² is solved on a training half, λ is
 * chosen from n_lambda log-spaced values in [lambda_min, lambda_max] by the
 * error on the other half. The conventional features are never eliminated
 * (they are what the candidates are to complement); only candidates count
 * toward N_pred. Importance I_j = Σ_l |β_l,j| / ‖β_l‖₁ over n_ave random
 * halves (by default, `magnitude` = 1). The paper writes the signed sum
 * Σ_l β_l,j / ‖β_l‖₁ (`magnitude` = 0): it removes strongly negative
 * coefficients first, so a function's fate depends on its arbitrary sign
 * (f and −f are the same mechanism) -- on the synthetic check of README
 * "wingbeat discover" it loses the advance-ratio and rotational-Wagner
 * functions that the magnitude keeps; the N_elim
 * candidates with the lowest I_j are removed, N_elim = max(1, ⌊0.02 N⌋) for
 * N > 1000 and max(1, ⌊0.01 N⌋) otherwise (floor: the paper does not say;
 * floor never overshoots), never below `keep`. wb_discover_elim_count gives
 * the schedule.
 *
 * Scale. Θ is never stored. Rows are split into `groups` groups by whole
 * blocks (the block label of each row: a wingbeat), the block-to-group
 * assignment drawn with data_seed; with `split_rows`, row by row instead
 * (a row's group drawn from data_seed, its block label and its position
 * among its block's rows, so rows held in parts go where the serial run
 * puts them), which makes a half a random half of the rows as App. C
 * reads ("we randomly selected half of the training data"; README "Seed
 * stability" for what it changes). One pass over the rows evaluates Θ
 * block by block and accumulates, per group, the Gram matrix ΘᵀΘ (dsyrk), Θᵀy
 * (dgemv), column sums and y moments, of columns pre-scaled by global means
 * and standard deviations from a first pass (so that centring the Grams
 * loses no precision). A random half is a random half of the groups; its
 * Grams are sums of group Grams restricted to the surviving columns.
 * A half's Grams are gathered in one pass over the group Grams, column by
 * column, copying the runs of consecutive surviving columns, or, where
 * the runs are short (fewer than 16 columns on average), adding the
 * groups' whole columns and picking the surviving entries out of the sums
 * (the same sums to the bit; at full size the gathers above 800 columns
 * took 24.5 s against 27.7 s). Above
 * `eig_all_limit` columns the later halves of a step (below) gather their
 * training Grams only: a later half's validation Gram enters its
 * validation error only, as the step's total Gram (the first half's two
 * Grams added) minus its training Gram -- half the gathering, the error
 * to rounding.
 * λ selection: one tridiagonal reduction R = Q T Qᵀ (dsytrd) of the
 * training correlation matrix serves all λ: β(λ) = Q (T + λI)⁻¹ Qᵀ b is a
 * tridiagonal solve per λ and one application of Q to the whole grid's
 * solutions (dormtr on n_lambda columns, its block reflectors formed once:
 * 1.1 ms against 8.4 ms for ten single columns at 800 columns), the validation
 * error comes from the validation Grams in O(n²) per λ (a λ at which
 * T + λI is not positive definite -- R is semidefinite only up to
 * rounding -- is skipped). This costs about 0.4 of a full
 * eigendecomposition with eigenvectors (dsyevd), which it replaced. Above
 * `eig_all_limit` columns, only the first half of each elimination step
 * selects λ; the other halves take its λ and a Cholesky solve (λ moved up
 * the grid if the factorization fails) -- one reduction per step instead
 * of n_ave, the difference between hours and minutes at full size. Those
 * later halves first try preconditioned conjugate gradients on
 * (R + λI)β = b (`pcg_max_iterations`): the first half's reduction at its
 * λ, Q₁ (T₁ + λI)⁻¹ Q₁ᵀ = (R₁ + λI)⁻¹, is the preconditioner (two halves
 * share half their rows on average, so R ≈ R₁), its β the start; an
 * iteration costs three passes over n²/2 numbers (R + λI times a vector,
 * Q₁ᵀ and Q₁, whose Householder vectors are kept as floats in the unused
 * lower triangle of a working matrix, no further n² memory) against the
 * factorization's n³/3 flops. R + λI is applied from the half's raw
 * training Gram and μ, σ, so such a half's gather does not write R (a
 * half whose iterations fall back has R built from its Gram first). A solve is accepted at a normwise backward
 * error ‖b − (R + λI)β‖ / (‖R + λI‖ ‖β‖ + ‖b‖) below 1e-12, on the true
 * residual, and only at a λ at which the factorization cannot fail
 * (λ > 2 n(n + 1) u (1 + λ), u the unit round-off: Higham, "Accuracy and
 * Stability of Numerical Algorithms", Thm. 10.7), so the half solves the
 * Cholesky path's problem, to rounding: the same ranking, importances and
 * errors within 1e-10 relative in test_discover. Otherwise -- not
 * converged, or λ smaller -- the half is solved by Cholesky as before.
 * The iterations stop after 5 when their mean rate so far would need more
 * than pcg_max_iterations (few rows per column: 12,000 rows × 5,615
 * candidates, where the halves differ too much), so a fallback costs
 * about 5 iterations, at most pcg_max_iterations.
 * A half that falls back is next solved by conjugate gradients on its own
 * matrix's single-precision Cholesky factor (`own_pcg_iterations`, default
 * 20; 0 goes straight to the double-precision solve): R + λI converted to
 * floats in place and factored by spotrf (0.47-0.55 s against dpotrf's
 * 1.0 s at 5,000 columns on this 2-core machine), R + λI applied from the
 * raw training Gram, accepted at the same backward error. κ(R + λI) times
 * the single unit round-off is small at the λ taken above 800 columns
 * (2.8e-3 and 4.6e-5 at full size), so they converge in a few iterations:
 * 887 halves in 3,662 at full size on the hawkmoth training records, 801
 * in 1,580 in test_discover. A factorization that fails, or iterations
 * that do not converge, leave the half to the Cholesky solve (R rebuilt
 * from the Gram). Where the first half's preconditioner seldom converges
 * -- flight records, whose groups of wingbeats differ: 112 of 999 later
 * halves at full size on those records, against 777 of 999 on
 * bench_discover's independent rows -- a step stops trying it once more
 * than three times as many of its halves fell back as converged.
 * With lambda_every = k > 1, λ is selected (the reduction) only in every
 * k-th step above eig_all_limit; a step in between keeps the last
 * selected λ, solves its first half by Cholesky (n³/3 flops against the
 * reduction's 4n³/3, and as matrix-matrix products) and preconditions its
 * later halves with that factor: (R₁ + λI)⁻¹ as before, by two triangular
 * solves in single precision (λ tracking's factor serves the same way).
 * Those solves go in blocks of 256 columns, each block's part above it by
 * one sgemv, on one OpenBLAS thread (set for them when blas_threads is −1;
 * with OpenBLAS on more threads by the caller, column by column, as the
 * thread start-up per sgemv then costs more than the blocks save): at
 * 5,615 columns on this 2-core machine an iteration took 8.9 ms against
 * 15.8 ms column by column, which reads the factor in m short stretches.
 * The backward error's ‖R + λI‖ is the last
 * reduction's. Where the skipped selections would have kept λ, the run
 * solves the same problems as with k = 1, to rounding (test_discover);
 * where they would have moved it, the steps until the next selection use
 * the old λ, and the ranking changes: at full size (README "wingbeat
 * discover") k = 10 kept λ = 2.8e-3 where selection moved it to 4.6e-5
 * (1,621 candidates), and the survivors from rank 5 on differ. Hence
 * not the default.
 * λ tracking (lambda_track = 1, the default) makes a selecting step above
 * eig_all_limit cheaper without changing its choice where it can tell:
 * the first half is solved by Cholesky at the last selected λ = λ_k and
 * at its grid neighbours λ_k±1 (three factorizations of n³/3 flops as
 * matrix-matrix products, against the reduction's 4n³/3, half of them
 * matrix-vector products: 0.27 s against 4.4 s at 3,000 columns, 2
 * threads, on the shared 2-core machine with a build running). λ_k is
 * kept when its validation error is below both neighbours' by 1e-6
 * relative (the two paths' errors at one λ
 * agreed to 1.5e-13 at 30,000 rows × 1,500 candidates), every
 * factorization succeeds and λ_k−1 lies above the bound at which the
 * factorization could fail (below it the reduction may skip a λ that
 * Cholesky takes, or the reverse); the half's β, errors and the factor
 * for the later halves are then those of the lambda_every path at λ_k.
 * Otherwise -- λ has moved, or the check cannot tell -- the step selects
 * by the reduction as with lambda_track = 0. The check is local: it shows
 * that λ_k is still a local minimum of the validation error on the grid,
 * not that no farther λ is smaller. Measured on the reduction path, the
 * first half's errors over the grid had one local minimum in every step
 * above 800 columns (falling from the smallest λ to it, rising after):
 * 30,000 rows × 1,500 candidates (45 steps, λ = 2.8e-3 throughout, the
 * neighbours' mean squared errors at least 2.3e-3 relative above its)
 * and full size (111 steps; λ moved 13 times, always to the next grid
 * value, 2.8e-3 ↔ 4.6e-5, the neighbours at least 5.7e-5 above; README
 * "wingbeat discover" for the tracked run against it). test_discover runs a
 * problem where λ moves 37 times in 101 steps against lambda_track = 0:
 * the same λ in every step, the same survivors in the same order,
 * importances and errors to 1e-9 relative (9.4e-13 seen).
 * The neighbours' comparisons need not factor R + λ_k±1 I: each is first
 * decided by conjugate gradients (`track_pcg_iterations`, default 40; 0
 * factors both) on (R + λ_j I)β = b from β(λ_k), preconditioned by the
 * factor just computed at λ_k (in single precision, as for the later
 * halves). The preconditioned matrix's eigenvalues (a + λ_j)/(a + λ_k),
 * a those of R, lie between 1 and λ_j/λ_k (60 apart on the default grid),
 * so a comparison takes 15-30 iterations of two passes over n²/2 numbers
 * (R + λI applied from the raw training Gram, the factor's two triangles)
 * against a factorization's n³/3 flops. R + λ_k I commutes with
 * R + λ_j I, so the error d of an iterate x, with residual r, satisfies
 * dᵀ(R + λ_k I)d ≤ c² rᵀ(R + λ_k I)⁻¹r, c = max(1, λ_k/λ_j), and the
 * validation error at the solution lies within |∇e(x)ᵀd| + dᵀHd of e(x)
 * (H the validation rows' Gram, dᵀHd ≥ 0 bounded by tr H ‖d‖²): both
 * terms are evaluated with the double-precision factor on the true
 * residual, and the comparison is decided only when it holds over the
 * whole interval, widened by 1e-9 relative for the rounding that separates
 * the two solvers' errors; otherwise, or when the iterations are slow, the
 * neighbour is factored as before. Where it decides, the step is the
 * Cholesky comparison's to the bit: β, errors and kept factor are those at
 * λ_k in either case (test_discover runs the λ-moving problem above both
 * ways; README "wingbeat discover" for the full-size counts). The lower
 * end decides the common case, λ_k still below; the upper end's second
 * term is loose at many columns, so a neighbour whose error is below λ_k's
 * is often left to its factorization (then the step selects anyway).
 * Memory: groups × n (n + 1) / 2 doubles for the group Grams (their
 * upper triangles, packed), n² more during the Gram pass (a group's Gram
 * as dsyrk forms it), 3 n² for the working matrices.
 */
#ifndef WINGBEAT_DISCOVER_H
#define WINGBEAT_DISCOVER_H

#include "wingbeat/export.h"

#include <stdint.h>
#include <stdio.h>

#include "wingbeat/candidates.h"
#include "wingbeat/frames.h"
#include "wingbeat/kinematics.h"
#include "wingbeat/qsm.h"
#include "wingbeat/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- data -------------------------------------------------------------------- */

/* Rows of discovery data: per row the 50 elements at the discovery point,
 * the conventional features and the target force y, with a block label. */
typedef struct wb_discover_data wb_discover_data;

/* For the conventional features of model m (its enabled terms' β columns
 * except b0) at discovery point p (NULL: p̂_tc of q's points when rows come
 * from wb_discover_data_add_qsm; zeros otherwise). */
WB_EXPORT wb_discover_data *wb_discover_data_create(const wb_model *m, const double p[3],
                                                    wb_context *ctx);
WB_EXPORT void wb_discover_data_destroy(wb_discover_data *d);
WB_EXPORT long wb_discover_data_rows(const wb_discover_data *d);
WB_EXPORT int wb_discover_data_conv_count(const wb_discover_data *d);
WB_EXPORT const char *wb_discover_data_conv_name(const wb_discover_data *d, int j);
WB_EXPORT const double *wb_discover_data_point(const wb_discover_data *d);
/* Row access: elements (50 values), conventional features, y. */
WB_EXPORT const double *wb_discover_data_elements(const wb_discover_data *d, long row);
/* The elements at t_eq = t − T/8 of a row (wb_elements_eval_lagged, 50
 * values, the lagged candidates' factors); NULL when some row was added
 * without them (wb_discover_data_add). */
WB_EXPORT const double *wb_discover_data_elements_lagged(const wb_discover_data *d, long row);
WB_EXPORT const double *wb_discover_data_conv(const wb_discover_data *d, long row);
WB_EXPORT double wb_discover_data_y(const wb_discover_data *d, long row);
WB_EXPORT int wb_discover_data_block(const wb_discover_data *d, long row);

/* Appends rows given directly: elements[r*50 + k], phi[r*beta_count + j]
 * in wb_qsm_features' layout (all β of the model; b0 and disabled terms
 * ignored), y[r]. */
WB_EXPORT wb_status wb_discover_data_add(wb_discover_data *d, int rows,
                                         const double *elements, const double *phi,
                                         const double *y, int block,
                                         wb_context *ctx) WB_MUST_CHECK;
/* The same with each row's elements at t_eq (elements_eq, same layout;
 * NULL as wb_discover_data_add). A library with lagged candidates
 * (WB_CAND_LAGGED) needs them for every row: wb_discover_create fails with
 * WB_ERR_UNSUPPORTED otherwise. The kinematics and record paths below
 * give them: the wing-state table's states at t_eq (the record's poses at
 * t − T/8, wb_record_pose_lagged, for a record). */
WB_EXPORT wb_status wb_discover_data_add_lagged(wb_discover_data *d, int rows,
                                                const double *elements,
                                                const double *elements_eq, const double *phi,
                                                const double *y, int block,
                                                wb_context *ctx) WB_MUST_CHECK;
/* Evaluates q (its model must be d's) on one wingbeat of k (wb_qsm_eval,
 * t0, steps) and appends one wing's rows: elements from the wing state at
 * t0 + i/(steps f) (a wing-state table of its own; the evaluator's
 * t0 + i·T/steps can differ in the last bit), features from
 * wb_qsm_features, y the given targets
 * (steps values) or, when y is NULL, the QSM's own F_z. The output
 * (wb_qsm_output) stays available to the caller. */
WB_EXPORT wb_status wb_discover_data_add_qsm(wb_discover_data *d, wb_qsm *q,
                                             const wb_kinematics *k, const double hinge[3],
                                             wb_side side, double t0, int steps,
                                             const double *y, int block,
                                             wb_context *ctx) WB_MUST_CHECK;
/* Appends a flight record's rows (one wing; targets right_Fz_N / left_Fz_N;
 * block = first_block + the record's wingbeat index). Features from
 * wb_qsm_eval_record (q's model must be d's; hinge: the record's hinge_m),
 * elements from the same evaluation's wing-state table (the rows' poses,
 * wb_record_pose, and states) at d's point (NULL
 * at creation: p̂_tc of q). Left out, as qsm.h asks of fits: wingbeats
 * that begin before transient_s and, unless wingbeat_periodic=1, the rows
 * of the record's first T/8 (frozen Wagner history). WB_ERR_MISSING_KEY
 * without the force column or frequency_hz. */
struct wb_record;
WB_EXPORT wb_status wb_discover_data_add_record(wb_discover_data *d, wb_qsm *q,
                                                const struct wb_record *r, wb_side side,
                                                int first_block,
                                                wb_context *ctx) WB_MUST_CHECK;

/* ---- elimination --------------------------------------------------------------- */

typedef struct wb_discover_options {
  int keep;            /* survivors wanted (default 100) */
  int n_ave;           /* random halves per elimination step (10) */
  int groups;          /* row groups (8, even, ≥ 2) */
  int split_rows;      /* 0 (default): whole blocks go to groups; 1: single
                          rows, each to a group drawn with data_seed (see
                          top, "Scale") */
  int n_lambda;        /* λ grid size (10) */
  double lambda_min, lambda_max; /* 1e-15, 1e1 */
  int magnitude;       /* 1 (default): I_j from |β|; 0: signed (the paper's formula) */
  int eig_all_limit;   /* select λ in every half at or below this many
                          columns (800); above, in the first half of each
                          step only (see top) */
  int pcg_max_iterations; /* conjugate-gradient iterations of a later
                          half before it falls back to the Cholesky solve
                          (see top; default 40); 0 solves every later half
                          by Cholesky */
  int block_rows;      /* rows per Gram block (1024) */
  uint64_t data_seed;  /* group assignment (1) */
  FILE *progress;      /* a progress line per step, NULL for none */
  int blas_threads;    /* OpenBLAS threads inside wb_discover_create, _run
                          and _ridge*: 0 (default) never touch OpenBLAS's
                          setting; k > 0 use k; −1 automatic, the measured
                          best: 1 thread while Θ has at most 1,200 columns,
                          where thread start-up and spinning cost more than
                          they save (2-core machine: test_discover ran 39 s
                          with 2 threads, the 20,000 × 1,000 loop 4.7-4.8 s
                          with one, 4.9-5.4 s with two), otherwise the count
                          found at the call. The setting is process-wide
                          (openblas_set_num_threads): with k ≠ 0 it is set
                          for the call and restored after it, which is not
                          thread-safe -- give it only when no other thread
                          uses OpenBLAS meanwhile (`wingbeat discover`
                          gives −1). Results agree across thread counts
                          to rounding, not to the bit (fit.h) */
  int lambda_every;    /* above eig_all_limit columns, select λ in every
                          this many steps (1, default: every step); in the
                          steps between, the first half is solved at the
                          last selected λ by Cholesky and its factor
                          preconditions the later halves (see top) */
  int lambda_track;    /* 1 (default): above eig_all_limit, a step that
                          selects λ first tries the last selected λ and its
                          two grid neighbours by Cholesky and keeps it when
                          it is still the smallest of the three, else
                          selects by the reduction (see top); 0: the
                          reduction in every such step */
  int track_pcg_iterations; /* λ tracking: conjugate-gradient iterations
                          of a neighbour's comparison before it is left
                          to the Cholesky solve (see top; default 40); 0
                          solves both neighbours by Cholesky */
  int threads;         /* threads of the halves of a step at or below
                          eig_all_limit columns while OpenBLAS runs one
                          thread (blas_threads −1 sets one there): each half
                          on one thread with its own workspaces (3 m² + 15 m
                          doubles more per thread, m = eig_all_limit); the
                          results are the same to the bit for every count.
                          0 (default): OpenBLAS's thread count at
                          wb_discover_run; 1: one thread */
  int compact_columns; /* at most this many columns left (default: any
                          number), and at most half of those the gathers
                          read, the group Grams are copied restricted to
                          them for the rest of the run (G m² / 2 doubles
                          for m such columns; the gathers then read
                          contiguous stretches, not single elements spread
                          over the library's columns), and the three
                          work matrices of n² doubles shrink to m² for the
                          rest of the run, which frees more than the copy
                          takes; the same results to the bit. 0: never */
  int own_pcg_iterations; /* a later half whose conjugate gradients on the
                          first half's preconditioner did not converge:
                          iterations on its own single-precision Cholesky
                          factor before the double-precision solve (see
                          top; default 20); 0 goes straight to it */
} wb_discover_options;

/* The defaults above. */
WB_EXPORT void wb_discover_options_default(wb_discover_options *o);

/* N_elim for n remaining candidates (rule above), before clipping. */
WB_EXPORT int wb_discover_elim_count(int n);

typedef struct wb_discover wb_discover;

/* Accumulates the group Grams of all candidates of c and the conventional
 * features of d (the expensive pass: about rows × n² flops). c and d must
 * outlive the object. */
WB_EXPORT wb_discover *wb_discover_create(const wb_candidates *c, const wb_discover_data *d,
                                          const wb_discover_options *o, wb_context *ctx);
WB_EXPORT void wb_discover_destroy(wb_discover *w);

/* ---- The Gram pass in parts ----------------------------------------------------
 *
 * For rows spread over several processes (MPI ranks: `mpirun wingbeat
 * discover`), each holding a part of the rows in its own d. The library
 * does not communicate: it hands out, phase by phase, the quantities the
 * parts must combine, as plain arrays of doubles, and the caller combines
 * them across the parts (elementwise sum or maximum, e.g. MPI_Allreduce
 * with MPI_SUM or MPI_MAX, in place) before the next call:
 *
 *   w = wb_discover_begin(c, d, o, ctx);
 *   do {
 *     st = wb_discover_next(w, &v, &n, &how, ctx);
 *     (all parts: stop unless st == WB_OK on every part)
 *     if (v) combine v[0 .. n−1] across the parts (how)
 *   } while (v);
 *
 * Every part makes the same calls with the same n and how, and its
 * decisions read only combined quantities, so the parts fail or finish
 * together (a failure that one part alone sees -- out of memory -- is
 * the caller's to share, as above). Once *v is NULL, every part holds the
 * whole object: the combined group Grams, means and scales, on which
 * wb_discover_run and the ridges work as on wb_discover_create's (which is
 * this loop with one part and nothing to combine).
 *
 * A block's rows must all be in one part (c's candidates, d's model and
 * the options the same in every part); blocks go to groups as in one
 * part, so the groups and the elimination are the serial run's. What
 * differs is the order of the sums (a group's rows summed part by part,
 * the shift of the moment pass the mean of the parts' first rows): the
 * Grams, and the ranking, importances and errors computed from them,
 * agree with the serial run's to rounding (tested in test_discover; the
 * command's figures are in README "Running on a cluster"). Fewer blocks
 * than groups -- rows dealt to groups one by one -- need one part. Block
 * labels may span at most 2^24 values (a presence vector of that many
 * doubles is combined). The largest array is the last: the group Grams'
 * packed upper triangles with the column sums, Θᵀy and y moments, groups
 * × (n (n + 1) / 2 + 2 n + 2) doubles (n = wb_discover_columns), combined
 * in one call. */
typedef enum wb_discover_combine {
  WB_DISCOVER_SUM = 0, /* elementwise sum over the parts */
  WB_DISCOVER_MAX = 1  /* elementwise maximum */
} wb_discover_combine;
/* The object of this part, before its Gram pass. */
WB_EXPORT wb_discover *wb_discover_begin(const wb_candidates *c, const wb_discover_data *d,
                                         const wb_discover_options *o, wb_context *ctx);
/* One phase of the pass: *values (owned by w, *count doubles) to combine
 * with `*how` across the parts and leave in place before the next call;
 * *values NULL when the pass is complete. After a failure w can only be
 * destroyed. */
WB_EXPORT wb_status wb_discover_next(wb_discover *w, double **values, size_t *count,
                                     wb_discover_combine *how, wb_context *ctx) WB_MUST_CHECK;
/* Columns of Θ: conv_count conventional, then the candidates. */
WB_EXPORT int wb_discover_columns(const wb_discover *w);
/* Rows of the Gram pass (of all parts, see below). */
WB_EXPORT long wb_discover_rows(const wb_discover *w);
/* Group Gram (its upper triangle packed column by column, LAPACK's 'U'
 * packed form: element (i, j), i ≤ j, at j (j + 1) / 2 + i; in the
 * pre-scaled units: (θ_j − m_j)/s_j with m, s from wb_discover_prescale),
 * column sums, Θᵀy and row count of group g, for tests. */
WB_EXPORT const double *wb_discover_group_gram(const wb_discover *w, int g, const double **colsum,
                                               const double **xty, long *rows);
WB_EXPORT void wb_discover_prescale(const wb_discover *w, const double **mean,
                                    const double **scale);

/* Phases of an elimination step timed in wb_discover_step.seconds (wall
 * clock): the halves' Gram gathers with their correlation matrices (built
 * column by column while the gathered column is in cache), the
 * correlation matrices rebuilt after a factorization, λ tracking's
 * Cholesky solve at λ_k and its neighbour decisions (a neighbour's
 * Cholesky solve counted as CHOL), the later halves' conjugate gradients,
 * the Cholesky solves, the later halves' single-precision factorizations
 * with their conjugate gradients (OWN), the tridiagonal reductions and the grid's
 * back-substitutions, the step's total Gram (step_total). */
typedef enum wb_discover_phase {
  WB_DISCOVER_GATHER,
  WB_DISCOVER_CORRELATION,
  WB_DISCOVER_TRACK_CHOL,
  WB_DISCOVER_TRACK_NEIGHBOURS,
  WB_DISCOVER_PCG,
  WB_DISCOVER_CHOL,
  WB_DISCOVER_OWN,
  WB_DISCOVER_REDUCTION,
  WB_DISCOVER_GRID,
  WB_DISCOVER_TOTAL,
  WB_DISCOVER_PHASES
} wb_discover_phase;

/* One step of the history (Fig. 5). Errors are normalized RMSE: RMSE over
 * half the range of y (max − min over all rows), means over the halves. */
typedef struct wb_discover_step {
  int remaining;       /* candidates before this step's elimination */
  double train_error, validation_error;
  double lambda;       /* λ of the first half */
  int pcg_solves;      /* later halves solved by conjugate gradients (see top) */
  int pcg_fallbacks;   /* later halves whose iterations did not converge
                          (then solved by Cholesky) */
  int pcg_iterations;  /* iterations of both */
  int own_solves;      /* later halves that fell back solved by conjugate
                          gradients on their own single-precision factor
                          (own_pcg_iterations) */
  int own_fallbacks;   /* those tried there but solved by Cholesky */
  int own_iterations;  /* iterations of both */
  int lambda_tracked;  /* 1: λ kept by tracking (lambda_track), −1: tracking
                          could not keep it and the reduction selected, 0:
                          not tried */
  int track_decisions; /* neighbour comparisons of λ tracking decided by
                          conjugate gradients (track_pcg_iterations) */
  int track_fallbacks; /* those tried but left to the Cholesky solve */
  int track_iterations; /* iterations of both */
  double seconds[WB_DISCOVER_PHASES]; /* wall time by phase, summed over
                          the threads of the halves (threads) */
  int store_columns;   /* columns of the group Grams the gathers read
                          (compact_columns: fewer than Θ's once copied) */
  int threads;         /* threads the halves ran on (options.threads) */
} wb_discover_step;

typedef struct wb_discover_result {
  int count;           /* survivors */
  int *survivor;       /* candidate indices by rank (importance descending) */
  double *importance;  /* their I_j at the last step */
  int steps;
  wb_discover_step *history;
  long *eliminated_at; /* per candidate: remaining count when it was dropped,
                          0 for survivors */
} wb_discover_result;
WB_EXPORT void wb_discover_result_free(wb_discover_result *r);

/* Runs the recursive elimination with subsample seed `seed`. */
WB_EXPORT wb_status wb_discover_run(wb_discover *w, uint64_t seed, wb_discover_result *out,
                                    wb_context *ctx) WB_MUST_CHECK;

/* Ridge on a column subset (indices into Θ's columns) of the training
 * groups (train[g] = 1), λ chosen on the others as in the elimination;
 * beta (ncols, standardized) and the chosen λ, normalized errors on the
 * training and validation groups. Any output may be NULL. */
WB_EXPORT wb_status wb_discover_ridge(const wb_discover *w, int ncols, const int *cols,
                                      const unsigned char *train, double *beta,
                                      double *lambda, double *train_error,
                                      double *validation_error,
                                      wb_context *ctx) WB_MUST_CHECK;
/* The same ridge in physical units: F_z ≈ intercept + Σ_k coef[k] θ_cols[k]
 * with θ the raw columns (the conventional features in their units, then
 * the candidate values g_j in SI), converted from the standardized β: the
 * elimination solves for columns pre-scaled by the global means and
 * standard deviations and then standardized by the training half's, so
 * coef[k] = β_k / (σ_k s_k) and the intercept absorbs the means
 * (a constant column gets 0). coef: ncols values. */
WB_EXPORT wb_status wb_discover_ridge_physical(const wb_discover *w, int ncols, const int *cols,
                                               const unsigned char *train, double *coef,
                                               double *intercept, double *lambda,
                                               wb_context *ctx) WB_MUST_CHECK;
/* Solve at a fixed λ (no selection). */
WB_EXPORT wb_status wb_discover_ridge_fixed(const wb_discover *w, int ncols, const int *cols,
                                            const unsigned char *train, double lambda,
                                            double *beta, wb_context *ctx) WB_MUST_CHECK;

/* ---- Twins -----------------------------------------------------------------
 *
 * Candidates of the App. C library that differ only in |ω_w,y| against |ω_w|
 * (or sin α_y against sin³ α_y) are nearly one column where ω_w is mostly
 * ω_w,y: the ranking may keep both, and a fit then gives the two
 * opposite-signed, nearly cancelling coefficients (README "The paper's
 * evaluation on the synthetic truth"). */

/* Correlation over all rows of the Gram pass (the sum of the group Grams,
 * centred and standardized) of the Θ columns cols[0..n−1] (indices as in
 * wb_discover_ridge: conventional, then candidates): r[a*n + b], n × n,
 * symmetric, 1 on the diagonal, 0 against a constant column. Needs only the
 * group Grams and column sums (wb_discover_group_gram): about groups × n²/2
 * additions. WB_ERR_DOMAIN for a column outside 0..wb_discover_columns − 1. */
WB_EXPORT wb_status wb_discover_correlation(const wb_discover *w, int n, const int *cols,
                                            double *r, wb_context *ctx) WB_MUST_CHECK;
/* Greedy screen of a ranked column list (best first): column a is kept
 * unless |r| ≥ max_abs_r (wb_discover_correlation) with a column kept
 * before it. kept_by[a] (n values) = −1 when kept, else the position b < a
 * of the kept column it correlates with most, r_by[a] (NULL if not wanted)
 * that signed correlation (0 when kept); *kept (NULL if not wanted) the
 * number kept. max_abs_r in (0, 1] (WB_ERR_DOMAIN otherwise); 1 screens
 * nothing, not even exact duplicates. The screen is not transitive: a
 * screened column is compared with kept ones only. Allocates n² doubles. */
WB_EXPORT wb_status wb_discover_screen(const wb_discover *w, int n, const int *cols,
                                       double max_abs_r, int *kept_by, double *r_by, int *kept,
                                       wb_context *ctx) WB_MUST_CHECK;

#ifdef __cplusplus
}
#endif
#endif /* WINGBEAT_DISCOVER_H */
