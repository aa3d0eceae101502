/* wingbeat/fit.h -- fitting the QSM coefficients β, γ to reference forces.
 *
 * Cost (paper App. B, with sample weights):
 *     C(β, γ) = (1/N) Σ_i w_i (F_i(β, γ) − y_i)² + λ (‖β‖² + ‖γ‖²),
 * or with a prior x_p (wb_fit_params.prior) λ ‖(β, γ) − x_p‖² as penalty,
 * the weights normalized to mean 1 over the samples of the fit
 * (w_i ← N w_i / Σ w), so that with all weights equal C is exactly the
 * paper's (1/N)‖F − y‖² + λ(‖β‖² + ‖γ‖²). The penalty runs over the
 * coefficients being fitted; held (fixed) and excluded coefficients are
 * constants of the problem and are not penalized.
 *
 * The fit works on a "fit problem": samples i (a time step of one wing),
 * each with the model's linear features φ_ij (wb_qsm_features), the Reynolds
 * number of every group Re_ig, a target y_i (N) and a weight w_i ≥ 0, and
 *     F_i = Σ_j β_j φ_ij f_g(j)(Re_i,g(j); γ_g(j))       (f ≡ 1 for b0),
 * f_g = exp(γ1 Re^γ2) or 1 + γ1 Re^γ2 (wb_model_group_factor), Re^γ2 = 0
 * for Re ≤ 0 as in qsm.h. The features do not depend on the coefficients,
 * so the QSM is evaluated once per sample and the fit is numerics on arrays.
 *
 * Methods (wb_fit_method):
 *  - WB_FIT_LM: Levenberg–Marquardt on all free (β, γ) (Moré 1978): the
 *    residual vector r = [√(w_i/N)(F_i − y_i); √λ β; √λ γ], so C = ‖r‖²;
 *    analytic Jacobian from the feature structure, ∂F/∂β_j = φ_ij f_g,
 *    ∂F/∂γ_g = Σ_{j∈g} β_j φ_ij ∂f_g/∂γ_g; damped step
 *    min ‖J δ + r‖² + μ ‖D δ‖² with Moré's scaling D_jj = max over the
 *    iterations of ‖J_:j‖ (1 for a zero column); μ updated by Nielsen's
 *    rule from the gain ratio. Linear algebra by LAPACKE (_work variants,
 *    workspace queried once at allocation): QR of J once per iteration
 *    (dgeqrf, dormqr), then each trial μ solves the small stacked system
 *    [R; √μ D] (dgels) -- or, with WB_FIT_SOLVER_CHOLESKY, the damped
 *    normal equations (JᵀJ + μD²) δ = −Jᵀr (dsyrk, dposv): faster, with
 *    the squared condition number.
 *  - WB_FIT_VARPRO: variable projection (Golub & Pereyra 1973, Kaufman's
 *    Jacobian 1975). For fixed γ the cost is a ridge regression in β,
 *    solved exactly by QR of [√(w/N) A(γ); √λ I] (A_ij = φ_ij f_g(j));
 *    LM then runs on γ alone with the reduced residual r(β*(γ), γ) and the
 *    Jacobian (I − P_A) ∂r/∂γ (the gradient is exact). Same tests, same
 *    optimum; far fewer iterations. Plain LM on (β, γ) suffers from the
 *    near-degeneracy of γ1 with the scale of the group's β (at γ2 = 0,
 *    exp(γ1) is a constant factor): from a start with γ = 0 it crawls
 *    along a curved valley (measured: thousands of iterations); VarPro
 *    removes β and with it that valley. VarPro is the recommended method.
 *
 * Engine coordinates (both methods): the LM engine does not step γ1 but
 *     u = γ1 Re_ref^γ2,    Re_ref the geometric mean of the group's Re
 * (over the samples with Re > 0 and positive weight), the exponent of the
 * factor at the group's typical Reynolds number: f = exp(u (Re/Re_ref)^γ2)
 * or 1 + u (Re/Re_ref)^γ2. The columns ∂r/∂γ1 and ∂r/∂γ2 are nearly
 * parallel (ln Re varies little about its mean); those of u and γ2 are
 * not, and u is of order one. The Jacobian is transformed by the chain
 * rule; the cost, the penalty λ‖γ‖², the reported coefficients, the
 * uncertainty and the coefficient file stay in γ1. With fd_jacobian the
 * differences are taken in these coordinates (steps cbrt(ε) max(|x|, 1));
 * for VarPro they are differences of the reduced residual r(β*(γ), γ), so
 * the exact (Golub–Pereyra) Jacobian, not Kaufman's; both reach the same
 * optimum (tested).
 *
 * Step limits: each step is shortened, direction kept, so that no
 * |Δγ2| exceeds 0.5 and no |Δu| exceeds 2 (a factor e² at Re_ref): the
 * linear model of an exponential factor is not to be trusted further. β
 * are not limited. After a shortened step the damping μ is kept (Nielsen's
 * update only follows whole steps): lowering it after shortened steps let
 * the Gauss–Newton step swing into the β·f → ∞ valley.
 *
 * Bounds on γ (overflow): for every group with free γ,
 *     γ2 ∈ [gamma2_min, gamma2_max]     (default [−3, 3]) and
 *     |u| max_i (Re_i/Re_ref)^γ2 = |γ1| max_i Re_i^γ2 ≤ exponent_max
 *     (default 100, over the samples with Re > 0).
 * Every trial point is clamped to these bounds (the u bound at the clamped
 * γ2) before its cost is evaluated, and accepted only if it lowers the
 * cost. A coordinate that sits on its bound with the descent direction −g
 * pointing outward is held out of the next step (an active set, decided
 * at every accepted point), and the gradient test below runs over the
 * other coordinates only: a fit whose optimum lies on a bound converges
 * there instead of crawling against it. An initial point outside the
 * bounds is clamped. So |γ1 Re^γ2| ≤ 100 on the data: exp factors stay
 * within e^±100 and the squared residuals finite (700, the limit of exp
 * itself, would overflow the squares).
 *
 * Start: γ = (0, 0) -- the literature values -- is a stationary point of
 * the cost (e^γ1 is absorbed by the group's β; γ2 does nothing at γ1 = 0),
 * so a group with both γ free starting at (0, 0) starts instead at
 * γ2 = 0.5, γ1 = 0.05 / Re_typ^0.5, Re_typ the geometric mean of its Re.
 *
 * Excluded coefficients: the β of terms switched off in the model (their
 * features are 0), the γ of groups with no enabled term, and β whose
 * feature is 0 on every sample of positive weight (no data: e.g. the body
 * velocity parts in hover) keep their initial values and are reported as
 * not fitted. Fixed coefficients (params.fixed) likewise.
 *
 * Convergence (wb_fit_test, MINPACK/GSL style), with δ the last step:
 *   xtol: |δ_j| ≤ xtol (|x_j| + xtol) for every free j, counted only when
 *         the gradient cosine below is ≤ 1e-4 (a step made tiny by heavy
 *         damping is not convergence);
 *   gtol: max_j |(Jᵀr)_j| / (‖J_:j‖ ‖r‖) ≤ gtol (the cosine of the angle
 *         between r and each column: invariant to the scale of forces and
 *         coefficients, unlike GSL's absolute test);
 *   ftol: the actual and the predicted relative reduction of the cost in
 *         the last step are both ≤ ftol;
 *   a zero cost (at most (1000 ε)² times the weighted mean square of the
 *         targets: an exact fit to rounding);
 *   a stall (WB_FIT_CONVERGED_STALL, returned as success): no trial step
 *         (max_trials of them, μ multiplied by ν = 2, 4, 8, ... each time,
 *         up to 1e30) lowers the cost, and either the gradient cosine is
 *         ≤ 1e-6 or even the least damped trial promised a reduction of
 *         at most 1e-10 of the cost (below what the rounding of the cost
 *         lets one verify): a minimum to working precision.
 *
 * Failure statuses (the message in the context says which case):
 *   WB_ERR_NOT_CONVERGED: max_iter reached; the best point so far stays
 *     available. The message names the kind: "diverging: coefficients
 *     grow without bound" (the largest free |β| or |u| over 10⁶ times its
 *     start value: a product β·f approaching a limit no finite factor
 *     reaches), "stalled at this cost" (relative decrease below 1e-9 over
 *     the last min(max_iter/5, 100) iterations while the gradient does not
 *     vanish), or "slow progress"; and lists the γ held at a bound.
 *   WB_ERR_NUMERIC: no trial lowers the cost although the gradient is not
 *     small (an inconsistent Jacobian), or VarPro's ridge subproblem is
 *     singular (reciprocal condition ≤ 1e-14, e.g. λ = 0 with duplicated
 *     features) at the start point or at an accepted point. A (near)
 *     singular subproblem at a trial point is not a failure: the trial is
 *     rejected and the damping raised, as for a non-finite residual.
 *   WB_ERR_NONFINITE: non-finite cost at the initial point (overflow), or
 *     a non-finite Jacobian.
 * A fit never returns a silent result: the driver's status is the fit's
 * status.
 *
 * Layouts: coefficient vectors x are β_0 .. β_{nb−1} then γ_0 .. γ_{ng−1}
 * (nb = wb_model_beta_count, ng = wb_model_gamma_count) as in qsm.h.
 * Arrays passed in are copied; nothing keeps a pointer to them.
 * Thread safety: objects are independent; one object per thread, each with
 * its own context, and wb_fit_params.blas_threads 0 (the default; see
 * there).
 */
#ifndef WINGBEAT_FIT_H
#define WINGBEAT_FIT_H

#include "wingbeat/export.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "wingbeat/qsm.h"
#include "wingbeat/record.h"
#include "wingbeat/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- fit problem: samples --------------------------------------------------- */

typedef struct wb_fit_problem wb_fit_problem;

/* An empty problem for the model's structure (term switches, groups, factor
 * kinds, names; copied). The coefficients of `model` are not used. */
WB_EXPORT wb_fit_problem *wb_fit_problem_create(const wb_model *model, wb_context *ctx);
WB_EXPORT void wb_fit_problem_destroy(wb_fit_problem *p);
/* The model given at creation (its copy; coefficients as given then). */
WB_EXPORT const wb_model *wb_fit_problem_model(const wb_fit_problem *p);

/* Appends n samples: phi[i * nb + j], reynolds[i * ngroups + g] (the
 * layouts of wb_qsm_features), y[i] (N), weight[i] ≥ 0 (NULL: all 1) times
 * the block's weight `scale` ≥ 0. `record` ≥ 0 labels the samples for the
 * per-record reports, `wingbeat` ≥ 0 for splits by whole wingbeats (give
 * every wingbeat of the problem its own label; samples of both wings of
 * one wingbeat share it). All values must be finite (WB_ERR_NONFINITE). */
WB_EXPORT wb_status wb_fit_problem_add(wb_fit_problem *p, int n, const double *phi,
                                       const double *reynolds, const double *y,
                                       const double *weight, double scale, int record,
                                       int wingbeat, wb_context *ctx) WB_MUST_CHECK;
/* Appends the last evaluation of one wing of q (wb_qsm_features) with
 * targets y (wb_qsm_steps(q) values) and weight `scale` per sample. The
 * model of q must have the problem's kind and term count. */
WB_EXPORT wb_status wb_fit_problem_add_qsm(wb_fit_problem *p, const wb_qsm *q, wb_side side,
                                           const double *y, double scale, int record,
                                           int wingbeat, wb_context *ctx) WB_MUST_CHECK;
/* Appends every wingbeat of a dataset (record.h; those before a record's
 * transient are left out): each record's wingbeat is evaluated with the
 * evaluator of that record, qsm[record] (poses from the record, Wagner
 * states at t − T/8 interpolated; wb_qsm_eval_record), max_steps at least
 * the longest wingbeat; targets the columns right_Fz_N and, when present,
 * left_Fz_N; weights the dataset's record weights; record label = record
 * index, wingbeat label = dataset wingbeat index (so wb_dataset_split
 * flags apply to wb_fit_problem_subset directly). A record without
 * right_Fz_N is WB_ERR_MISSING_KEY. The Wagner terms of a record's first T/8 see a
 * frozen history (qsm.h): give such records a transient_s ≥ T/8, or let
 * the dataset leave the first wingbeat out. */
WB_EXPORT wb_status wb_fit_problem_add_dataset(wb_fit_problem *p, wb_qsm *const *qsm,
                                               const wb_dataset *d,
                                               wb_context *ctx) WB_MUST_CHECK;

/* What the samples of wb_fit_problem_add_dataset_target are fitted to. */
typedef enum wb_fit_target {
  WB_FIT_TARGET_FZ = 0,    /* F_z normal to the wing (right_Fz_N, left_Fz_N): as
                              wb_fit_problem_add_dataset */
  WB_FIT_TARGET_GLOBAL = 1 /* the global force vector of each wing: three samples
                              per step and wing, its x, y, z components against
                              <side>_F{x,y,z}_g_N, so that the in-plane force of
                              a lift_drag model (qsm.h) is fitted too */
} wb_fit_target;
/* wb_fit_problem_add_dataset with a target. For WB_FIT_TARGET_GLOBAL a
 * wing whose three global reference columns are absent is left out, a
 * record with neither wing's is WB_ERR_MISSING_KEY; the features are the
 * β-columns of the global force's coefficient Jacobian (wb_qsm_jacobian_of)
 * at γ = 0, linear in β as F_z's, with the same Reynolds numbers. */
WB_EXPORT wb_status wb_fit_problem_add_dataset_target(wb_fit_problem *p, wb_qsm *const *qsm,
                                                      const wb_dataset *d, wb_fit_target target,
                                                      wb_context *ctx) WB_MUST_CHECK;

WB_EXPORT int wb_fit_problem_sample_count(const wb_fit_problem *p);
/* 1 + the largest record / wingbeat label (0 when empty). */
WB_EXPORT int wb_fit_problem_record_count(const wb_fit_problem *p);
WB_EXPORT int wb_fit_problem_wingbeat_count(const wb_fit_problem *p);
/* Views of n = sample_count values (owned by p, valid until the next add). */
WB_EXPORT const double *wb_fit_problem_targets(const wb_fit_problem *p);
WB_EXPORT const int *wb_fit_problem_records(const wb_fit_problem *p);
WB_EXPORT const int *wb_fit_problem_wingbeats(const wb_fit_problem *p);

/* Reweights the records so that each counts alike whatever its size and
 * force scale (records in their own units, nondimensional CFD beside SI,
 * long beside short): every sample of record label r has its weight
 * divided by Σ_{i∈r} w_i y_i², so that each record's share of the data
 * cost is its relative (normalized) squared error. A record whose targets
 * are all zero keeps its weights. Call before wb_fit_problem_subset (the
 * subsets copy the weights). */
WB_EXPORT wb_status wb_fit_problem_balance_records(wb_fit_problem *p,
                                                   wb_context *ctx) WB_MUST_CHECK;

/* A new problem with the samples whose wingbeat label k has
 * flag[k] == keep (nflags ≥ wingbeat_count). */
WB_EXPORT wb_fit_problem *wb_fit_problem_subset(const wb_fit_problem *p,
                                                const unsigned char *flag, int nflags,
                                                unsigned char keep, wb_context *ctx);
/* Flags round(fraction · W) of the W wingbeat labels as validation (1)
 * and the rest training (0): Fisher–Yates with a generator seeded by
 * `seed`, as wb_dataset_split. flag holds wingbeat_count values. */
WB_EXPORT wb_status wb_fit_problem_split(const wb_fit_problem *p, double fraction,
                                         uint64_t seed, unsigned char *flag,
                                         wb_context *ctx) WB_MUST_CHECK;

/* F_i at coefficients x (nb + ng) for every sample (sample_count values). */
WB_EXPORT wb_status wb_fit_problem_predict(const wb_fit_problem *p, const double *x,
                                           double *F, wb_context *ctx) WB_MUST_CHECK;
/* Weighted mean squared error (1/Σw) Σ w_i (F_i − y_i)² at x, and the
 * paper's normalized RMSE of F_z (record.h wb_metric_nrmse: RMSE over half
 * the amplitude of the reference) of the samples of one record label, or
 * of all samples (record < 0). Either output may be NULL. */
WB_EXPORT wb_status wb_fit_problem_error(const wb_fit_problem *p, const double *x, int record,
                                         double *mse, double *nrmse,
                                         wb_context *ctx) WB_MUST_CHECK;
/* The sums behind wb_fit_problem_error's normalized RMSE of all samples
 * (record < 0) or of one record label, for pooling over processes that
 * hold other samples: s[0] = Σ w (F − y)², s[1] = Σ w, s[2] = max y and
 * s[3] = −min y over the samples of positive weight (0, 0, −HUGE_VAL,
 * −HUGE_VAL when there are none). With s[0], s[1] summed and s[2], s[3]
 * maximized over the processes, √(s[0] / s[1]) / ((s[2] + s[3]) / 2) is
 * the normalized RMSE of all their samples together. */
WB_EXPORT wb_status wb_fit_problem_error_sums(const wb_fit_problem *p, const double *x,
                                              int record, double s[4],
                                              wb_context *ctx) WB_MUST_CHECK;
/* The same normalized RMSE of F_z for every wingbeat label k on its own:
 * nrmse[k] for k < wingbeat_count, NaN for a label without samples of
 * positive weight or with a constant reference. */
WB_EXPORT wb_status wb_fit_problem_wingbeat_errors(const wb_fit_problem *p, const double *x,
                                                   double *nrmse,
                                                   wb_context *ctx) WB_MUST_CHECK;

/* ---- solver ------------------------------------------------------------------ */

typedef enum wb_fit_method {
  WB_FIT_LM = 0,     /* Levenberg–Marquardt on (β, γ) */
  WB_FIT_VARPRO = 1  /* variable projection: β solved exactly, LM on γ */
} wb_fit_method;

typedef enum wb_fit_solver {
  WB_FIT_SOLVER_QR = 0,      /* QR of J, then [R; √μ D] per trial (default) */
  WB_FIT_SOLVER_CHOLESKY = 1 /* damped normal equations (plain LM; VarPro's
                                outer LM on γ always uses them) */
} wb_fit_solver;

typedef struct wb_fit_params {
  wb_fit_method method;
  wb_fit_solver solver;
  double lambda;        /* ridge weight λ ≥ 0 (default 0) */
  int fd_jacobian;      /* 1: central differences of the residual instead
                           of the analytic Jacobian (tests; default 0) */
  double gamma2_min, gamma2_max; /* default −3, 3 */
  double exponent_max;  /* bound on |γ1| max Re^γ2 (default 100) */
  double gamma2_start;  /* γ2 given to a group that starts at γ = (0, 0) with
                           both γ free (default 0.5; wb_fit_init) */
  double mu0;           /* initial damping relative to D² (default 1e-3) */
  int max_trials;       /* rejected trial steps before a stall (default 40) */
  /* nb + ng flags, nonzero = held at the initial value; NULL: none.
   * Copied by wb_fit_alloc. */
  const unsigned char *fixed;
  /* nb + ng values x_p: the ridge pulls toward them, λ ‖x − x_p‖² over the
   * fitted coefficients, instead of toward zero (a fit of few wingbeats
   * anchored to the literature set); NULL: x_p = 0, the paper's penalty.
   * Copied by wb_fit_alloc; non-finite values are WB_ERR_DOMAIN. */
  const double *prior;
  /* OpenBLAS threads inside wb_fit_init and wb_fit_iterate (and the
   * drivers built on them): 0 (default) leaves OpenBLAS's setting alone;
   * k > 0 sets k threads for each call and restores the earlier count
   * after it; −1 automatic, the measured best: one thread (the fit's tall
   * matrices have a few dozen columns, where OpenBLAS's second thread
   * mostly spins; 2-core machine: bench_fit's 120,000 × 53 fit 10.5 s with
   * one thread, 12.9 s with two). The setting is process-wide
   * (openblas_set_num_threads), so k ≠ 0 is not thread-safe: give it only
   * when no other thread uses OpenBLAS meanwhile (`wingbeat fit` gives −1).
   * Other values: WB_ERR_DOMAIN from wb_fit_alloc. OpenBLAS splits its
   * reductions by thread count, so results agree to rounding, not to the
   * bit, across counts (test_threads: 1e-8 relative in a fit's
   * coefficients): for reproducible bits fix the count (the CLI does). */
  int blas_threads;
  /* Rows per block of the block path (0, the default: the dense path).
   * With k > 0 the solver never holds a matrix with a row per sample.
   * VarPro: the linear subproblem's Gram AᵀA and Aᵀb, the products
   * Aᵀ∂r/∂γ of Kaufman's Jacobian and the reduced problem's JᵀJ and Jᵀr
   * are summed block by block of k rows; a Gram too ill-conditioned for
   * the normal equations turns, as on the dense path, to QR: of [A b],
   * block by block. Plain LM: the R factor and Q₁ᵀr of its QR solver come
   * from the QR of [J r] block by block (each block stacked under the R so
   * far; the solver setting is not read), so the condition number is not
   * squared. Both: the R factor of the covariance's Jacobian likewise; the
   * iterates equal the dense path's to rounding (test_fit: the sums' order
   * differs). The Reynolds factors, their derivatives and the forces are
   * formed a block at a time too: per sample the solver keeps the weights
   * and the residual (32 bytes) beside the problem's features and targets.
   * The finite-difference Jacobian or k < 0: WB_ERR_DOMAIN from
   * wb_fit_alloc. */
  int block_rows;
  /* Coarse to fine in wb_fit_run (VarPro only): with k ≥ 2 (default 8)
   * and at least k · WB_FIT_COARSE_MIN_WINGBEATS wingbeat labels, the fit
   * first runs on every k-th wingbeat label that has samples (in label
   * order, deterministic; same parameters and tolerances, at most
   * WB_FIT_COARSE_MAX_ITERATIONS iterations: it only has to reach the
   * basin), then from that point on all samples, the γ1 of a group with both γ
   * free carried there as v = γ1 Re_ref^γ2 γ2 (the slope of the exponent
   * in ln Re): along the valley where γ1 γ2 stays nearly constant the
   * polish then takes a few iterations where the fit in u = γ1 Re_ref^γ2
   * crawls for hundreds (bench_fit, 120,000 samples of 1,200 wingbeats,
   * from the literature start: 100 coarse + 22 polish iterations, 1.8 s
   * CPU, to a cost 8e-7 below where the fit without the coarse stage ends
   * from the planted coefficients after 214 iterations; without it from
   * the literature start 101 iterations, 5.2 s, 8.8e-4 above that;
   * medians of 5 paired runs). wb_fit_iterations
   * counts the polish, wb_fit_coarse_iterations the coarse stage; the
   * callback sees the polish only. A coarse stage that fails leaves the
   * run as without it. 0 or 1: off (the fit as before), and off with a
   * reduction (reduce below: each process holds other labels). wb_fit_init and
   * wb_fit_iterate alone never run it. k < 0: WB_ERR_DOMAIN. */
  int coarse;
  /* The block path over samples spread across processes (each its own
   * wb_fit_problem, the same parameters otherwise): every sum and extreme
   * over the samples that the solver forms -- the weights' total, the
   * Reynolds range, the Gram and Jacobian sums, the cost, the standard
   * errors' R factors (and plain LM's R factors of [J r], stacked as those)
   * -- is passed to reduce, which replaces v[0 .. n)
   * by its elementwise sum (max nonzero: maximum) over the processes and
   * returns 0 (nonzero: WB_ERR_NUMERIC). Each process then takes the same
   * steps: wb_fit_alloc, wb_fit_init, wb_fit_iterate, wb_fit_run,
   * wb_fit_run_multistart, wb_fit_uncertainty and wb_fit_mse are
   * collective, called on every process in the
   * same order; the process of rank 0 (of ranks) carries the ridge's
   * penalty rows. The combined R is the QR of the processes' R factors
   * stacked in rank order. NULL (default): one process. reduce needs
   * block_rows > 0 and 0 ≤ rank < ranks (else WB_ERR_DOMAIN); a process
   * without samples is WB_ERR_DOMAIN on its own (give each some). */
  int (*reduce)(double *v, size_t n, int max, void *user);
  void *reduce_user;
  int rank, ranks;
} wb_fit_params;
/* Fewest wingbeats of a coarse stage (wb_fit_params.coarse), and its
 * iteration cap (or max_iter when smaller). bench_fit: the polish from the
 * coarse stage stopped at 50, at 100 and converged (154 iterations from
 * γ2 start 0.5, 1,899 from 0.25) ends at the same cost in the same number
 * of iterations -- those points differ along the valley only. */
#define WB_FIT_COARSE_MIN_WINGBEATS 100
#define WB_FIT_COARSE_MAX_ITERATIONS 100

WB_EXPORT void wb_fit_params_default(wb_fit_params *params);
WB_EXPORT const char *wb_fit_method_name(wb_fit_method method); /* "lm", "varpro" */
WB_EXPORT wb_status wb_fit_method_from_name(const char *name, wb_fit_method *method);

typedef struct wb_fit wb_fit;

/* A solver for the problem (which must outlive it and not change), all
 * workspace sized here (LAPACK workspace queries once). NULL on bad input
 * (an empty problem, nothing to fit) or no memory, detail in ctx. */
WB_EXPORT wb_fit *wb_fit_alloc(const wb_fit_problem *p, const wb_fit_params *params,
                               wb_context *ctx);
WB_EXPORT void wb_fit_free(wb_fit *w);
/* The bytes that wb_fit_alloc would allocate for p and params (NULL: the
 * defaults), counting every coefficient as free (an upper bound): on the
 * dense path they grow with the samples times the columns (the Jacobian;
 * for VarPro the matrix A beside it), on the block path (block_rows > 0)
 * with block_rows times the columns, beside a few values per sample (the
 * weights and residuals). Not counted: the problem itself and LAPACK's
 * workspace. 0 for NULL p. For choosing the block path (`wingbeat fit
 * --memory-limit`). */
WB_EXPORT double wb_fit_memory_bytes(const wb_fit_problem *p, const wb_fit_params *params);
/* Starts at x0 (nb + ng; NULL: the problem model's coefficients): held and
 * excluded coefficients keep these values; γ are clamped into the
 * bounds; VarPro solves β at once. WB_ERR_NONFINITE if the cost at x0 is
 * not finite; WB_ERR_NUMERIC if VarPro's ridge subproblem is singular at
 * x0. */
WB_EXPORT wb_status wb_fit_init(wb_fit *w, const double *x0, wb_context *ctx) WB_MUST_CHECK;
/* One iteration: trial steps with increasing damping (each shortened to
 * the step limits, then clamped to the bounds) until one lowers the cost
 * (accepted), then the Jacobian and the active set at the new point.
 * Rejected trials: a higher cost, a non-finite residual, a singular
 * VarPro subproblem. WB_OK also when a stall was recorded (see
 * wb_fit_test); errors as above. */
WB_EXPORT wb_status wb_fit_iterate(wb_fit *w, wb_context *ctx) WB_MUST_CHECK;
/* Convergence test (rules above); *info = 0 (continue) or a reason. */
enum {
  WB_FIT_CONTINUE = 0,
  WB_FIT_CONVERGED_X = 1,
  WB_FIT_CONVERGED_G = 2,
  WB_FIT_CONVERGED_F = 3,
  WB_FIT_CONVERGED_ZERO = 4,
  WB_FIT_CONVERGED_STALL = 5
};
WB_EXPORT wb_status wb_fit_test(const wb_fit *w, double xtol, double gtol, double ftol,
                                int *info) WB_MUST_CHECK;
WB_EXPORT const char *wb_fit_info_name(int info); /* "xtol", "gtol", ... */

/* Per-iteration callback of the driver (after each iteration, and once
 * after init with iter = 0). Nonzero stops the fit (WB_ERR_NOT_CONVERGED,
 * "stopped by the callback"). */
typedef int (*wb_fit_callback)(const wb_fit *w, void *user);

/* init + (iterate, test) until converged or max_iter iterations. Returns
 * WB_OK when a test passed (*info the reason, NULL allowed),
 * WB_ERR_NOT_CONVERGED after max_iter, or the failure of an iteration.
 * Tolerances ≤ 0 take the defaults xtol 1e-10, gtol 1e-10, ftol 1e-14. */
WB_EXPORT wb_status wb_fit_run(wb_fit *w, const double *x0, int max_iter, double xtol,
                               double gtol, double ftol, wb_fit_callback callback,
                               void *user, int *info, wb_context *ctx) WB_MUST_CHECK;

/* Multistart over the Reynolds exponents. The cost has several local
 * minima in γ (see wb_fit_uncertainty: over one insect's narrow Re range a
 * group's γ1 and γ2 trade off), and which one a fit reaches depends on
 * where it starts. Runs wb_fit_run `starts` times (1..WB_FIT_MAX_STARTS),
 * start k with params->gamma2_start = WB_FIT_GAMMA2_STARTS[k] (start 0 is
 * the default 0.5; the starts differ only for groups that start at
 * γ = (0, 0)), and returns the solver of the lowest cost among the fits
 * that converged (the caller frees it), *best its start index, costs[k]
 * (NULL allowed) each start's final cost, NaN where it failed. NULL with
 * the last failure when no start converged. */
#define WB_FIT_MAX_STARTS 4
/* The exported array is wb_fit_gamma2_starts (the library exports only wb_
 * names); WB_FIT_GAMMA2_STARTS names the same array. */
WB_EXPORT extern const double wb_fit_gamma2_starts[WB_FIT_MAX_STARTS];
#define WB_FIT_GAMMA2_STARTS wb_fit_gamma2_starts
WB_EXPORT wb_fit *wb_fit_run_multistart(const wb_fit_problem *p, const wb_fit_params *params,
                                        const double *x0, int starts, int max_iter, double xtol,
                                        double gtol, double ftol, int *info, int *best,
                                        double *costs, wb_context *ctx);

/* State: x (nb + ng, the current point; for VarPro β = β*(γ)), the cost
 * C = ‖r‖² (data part plus penalty) and its data part (weighted MSE),
 * iterations, evaluations of the residual and of the Jacobian. */
WB_EXPORT const double *wb_fit_x(const wb_fit *w);
WB_EXPORT double wb_fit_cost(const wb_fit *w);
WB_EXPORT double wb_fit_mse(const wb_fit *w);
WB_EXPORT int wb_fit_iterations(const wb_fit *w);
/* Iterations of the last wb_fit_run's coarse stage (0: none ran). */
WB_EXPORT int wb_fit_coarse_iterations(const wb_fit *w);
WB_EXPORT int wb_fit_evaluations(const wb_fit *w, int *jacobians);
WB_EXPORT double wb_fit_damping(const wb_fit *w);  /* current μ */
WB_EXPORT double wb_fit_gradient_cosine(const wb_fit *w);
/* Free coefficients: count, and whether coefficient k (of nb + ng) is
 * fitted (1), held by params.fixed (2), or excluded (0: disabled term,
 * group without enabled term, or no data). */
WB_EXPORT int wb_fit_free_count(const wb_fit *w);
WB_EXPORT int wb_fit_status_of(const wb_fit *w, int k);
/* Is coefficient k (of nb + ng) held at a bound (the γ bounds above) by the
 * active set of the last accepted point: on its bound with the descent
 * direction pointing outward? 1 or 0. Such a coefficient has no meaningful
 * symmetric standard error (wb_fit_uncertainty's is of the unconstrained
 * linearization); `wingbeat fit` reports it as at a bound instead. */
WB_EXPORT int wb_fit_at_bound(const wb_fit *w, int k);

/* Uncertainty at the current point (call after convergence): the
 * Gauss–Newton covariance of the free coefficients
 *     Cov = σ² (J_wᵀ J_w)⁻¹,  σ² = Σ w_i (F_i − y_i)² / (N − p),
 * J_w the data Jacobian with rows √w_i ∂F_i/∂x (weights normalized,
 * unpenalized: the usual asymptotic covariance of the least-squares
 * estimate; with λ > 0 it ignores the shrinkage), from a column-scaled QR
 * (dgeqrf, dpotri). sigma (nb + ng, NULL allowed): standard errors, 0 for
 * coefficients not fitted; cov (NULL allowed): (nb + ng)² values, row-major,
 * zero rows/columns for coefficients not fitted. WB_ERR_NUMERIC when J_w is
 * rank deficient (reciprocal condition < 1e-14): sigma is then NaN for the
 * fitted coefficients. Calibration (tests/test_fit.c, 2 % noise): exact
 * for β when γ is held (F linear in β); with γ free it is a linearization,
 * and when the data's Reynolds numbers span a narrow range γ1 and γ2 trade
 * off along a curved valley, so the γ (and, less, the β) errors have far
 * heavier tails than σ suggests -- read σ of γ as an order of magnitude. */
WB_EXPORT wb_status wb_fit_uncertainty(wb_fit *w, double *sigma, double *cov,
                                       wb_context *ctx) WB_MUST_CHECK;

/* Residual vector r (m values, m = N + free count) and Jacobian
 * (column-major m × free count, J[k * m + i] = ∂r_i/∂x_free_k, the free
 * coefficients in increasing index order) of the plain LM formulation at
 * x (nb + ng), analytic or by central differences; J NULL: the residual
 * only. For derivative checks and for driving another least-squares
 * solver on the same cost (benchmarks/bench_fit.c: GSL). The block path
 * (block_rows > 0) forms the residual a block at a time and no whole
 * Jacobian: J not NULL is WB_ERR_UNSUPPORTED there; over processes
 * (reduce) r is this process's rows (the penalty rows on rank 0). */
WB_EXPORT int wb_fit_residual_count(const wb_fit *w);
WB_EXPORT wb_status wb_fit_residual_jacobian(wb_fit *w, const double *x, double *r, double *J,
                                             int finite_differences,
                                             wb_context *ctx) WB_MUST_CHECK;

/* ---- λ on a validation split ---------------------------------------------------- */

/* Fits `train` for each λ of the grid (descending order, each warm-started
 * from the previous solution, the first from x0) and picks the λ with the
 * smallest weighted validation MSE on `valid`. grid NULL: the default grid,
 * ngrid = 10 values log-spaced from 1e-12 ȳ² to 1e1 ȳ², ȳ² the weighted
 * mean square of the training targets (so that the grid means the same in
 * µN and in mN; ȳ² = 1 for all-zero targets). A grid point that fails to
 * converge is skipped (its error NaN); all failing is an error. Outputs
 * (NULL allowed): *best λ, lambdas[ngrid] and errors[ngrid] (validation
 * MSE), x_best (nb + ng). */
WB_EXPORT wb_status wb_fit_select_lambda(const wb_fit_problem *train, const wb_fit_problem *valid,
                                         const wb_fit_params *params, const double *x0,
                                         const double *grid, int ngrid, int max_iter,
                                         double *best, double *lambdas, double *errors,
                                         double *x_best, wb_context *ctx) WB_MUST_CHECK;
#define WB_FIT_LAMBDA_GRID 10

/* ---- reports and output ------------------------------------------------------- */

/* Sanity figures of a coefficient set beside the literature
 * (REFERENCES.md): the translational lift C_L(α) of App. B (conventional
 * tc1, tc2; data-driven the flapping part tc_ch_fl1, tc_ch_fl2) -- its
 * peak over 0..90° and the angle of the peak; C_D(90°) = β_td (td_ch_fl);
 * the rotational coefficient β_rc (rc_ch_fl); each also times the group's
 * Reynolds factor at Re `re` (> 0; ≤ 0: factors left out). */
typedef struct wb_fit_sanity {
  double cl_peak, cl_peak_deg, cd90, c_rot; /* raw coefficients */
  double cl_peak_re, cd90_re, c_rot_re;     /* times f_Re at re */
  double re;
} wb_fit_sanity;
WB_EXPORT wb_status wb_fit_sanity_compute(const wb_model *m, double re, wb_fit_sanity *s,
                                          wb_context *ctx) WB_MUST_CHECK;
/* The figures with the literature values: Dickinson et al. 1999 (C_L
 * peak 1.81 at 45.6°, C_D(90°) 3.46), Whitney & Wood 2010 (C_L,max 1.8,
 * C_D,max 3.4, C_R 1.55), Sane & Dickinson 2002 (C_rot = π(0.75 − x̂0),
 * x̂0 = axis_fraction; < 0: not shown). */
WB_EXPORT void wb_fit_sanity_print(const wb_fit_sanity *s, double axis_fraction, FILE *out);

/* The paper's normalized RMSE (wb_metric_nrmse, unweighted) of the global
 * vertical force, both wings summed as CFD reports it: the model's
 * F_global,z of the right plus the left wing (the wing-normal F_z turned
 * into the global frame, qsm.h) against right_Fz_g_N + left_Fz_g_N, over
 * the rows of the dataset wingbeats k with flag[k] == keep (flag NULL:
 * all) of record `record` (< 0: all records, pooled). Each wingbeat is
 * evaluated by its record's evaluator qsm[record] as in
 * wb_fit_problem_add_dataset, with coefficients x (nb + ng), which are
 * left set in those evaluators' models. A record of a single-wing run
 * (the reference columns of one wing only) is compared over that wing
 * alone. WB_ERR_MISSING_KEY names a record with neither reference column;
 * WB_ERR_DOMAIN when nothing is selected. */
WB_EXPORT wb_status wb_fit_vertical_error(wb_qsm *const *qsm, const wb_dataset *d, const double *x,
                                          const unsigned char *flag, unsigned char keep, int record,
                                          double *nrmse, wb_context *ctx) WB_MUST_CHECK;
/* The same for each component of the global force (x, y, z: nrmse[0..2],
 * z equal to wb_fit_vertical_error's), each one NaN when a selected record
 * lacks both wings' reference columns (<side>_F{x,y,z}_g_N) or its
 * reference is constant; a record with none of them is not evaluated. */
WB_EXPORT wb_status wb_fit_global_error(wb_qsm *const *qsm, const wb_dataset *d, const double *x,
                                        const unsigned char *flag, unsigned char keep, int record,
                                        double nrmse[3], wb_context *ctx) WB_MUST_CHECK;

/* The global force of dataset wingbeat k row by row, as
 * wb_fit_global_error compares it, for plots: for component c (x, y, z)
 * and row i of the wingbeat's n rows (wb_dataset_wingbeat), model[c n + i]
 * the force of the wings whose reference column of c the record holds
 * (both wings when it holds neither) with coefficients x, ref[c n + i]
 * their reference (right plus left; NaN without either column) and, when
 * parts is not NULL, parts[(c term_count + t) n + i] the part of term t of
 * model (wb_qsm_term_global), which sum over t to model. The wingbeat is
 * evaluated by its record's evaluator, whose model keeps x. model and ref
 * hold 3 n values, parts 3 term_count n. */
WB_EXPORT wb_status wb_fit_global_series(wb_qsm *const *qsm, const wb_dataset *d, const double *x,
                                         int k, double *model, double *ref, double *parts,
                                         wb_context *ctx) WB_MUST_CHECK;

/* The error by wingbeat phase (paper Fig. 9 b): the residual of F_z normal
 * to the wing, model − reference (right_Fz_N, left_Fz_N), of every row of
 * the selected dataset wingbeats (flag and record as in
 * wb_fit_vertical_error; coefficients x left set in the evaluators), sorted
 * into `bins` equal bins of the phase (t − t_start)/T of its wingbeat, per
 * wing: mean[side * bins + b], std (population, 0 for one sample) and
 * count, each residual divided by half the reference amplitude of that
 * wing over the selection (the paper's normalization, so the mean square
 * over every bin is the squared normalized RMSE). A wing without its
 * reference column gets count 0 and NaN; an empty bin likewise.
 * WB_ERR_DOMAIN for bins < 1 or nothing selected. */
#define WB_FIT_PHASE_BINS_MAX 360
typedef struct wb_fit_phase_error {
  int bins;
  double mean[2 * WB_FIT_PHASE_BINS_MAX], std[2 * WB_FIT_PHASE_BINS_MAX];
  long count[2 * WB_FIT_PHASE_BINS_MAX];
  double half_amplitude[2]; /* the normalization per wing (N), NaN without data */
} wb_fit_phase_error;
WB_EXPORT wb_status wb_fit_phase_errors(wb_qsm *const *qsm, const wb_dataset *d, const double *x,
                                        const unsigned char *flag, unsigned char keep,
                                        int record, int bins, wb_fit_phase_error *out,
                                        wb_context *ctx) WB_MUST_CHECK;

/* QSM-insects' force quality K (its fit_to_CFD's metric) on the same rows
 * and wings as wb_fit_global_error: (‖ΔF_x‖ + ‖ΔF_z‖) / (‖F_x‖ + ‖F_z‖),
 * 2-norms over the rows of the global x and z force; NaN when a selected
 * record lacks those reference columns. */
WB_EXPORT wb_status wb_fit_global_l2_xz(wb_qsm *const *qsm, const wb_dataset *d, const double *x,
                                        const unsigned char *flag, unsigned char keep,
                                        int record, double *k, wb_context *ctx) WB_MUST_CHECK;

/* Reynolds numbers of group g that the fit saw (samples with Re > 0 and
 * positive weight): returns Re_ref, their geometric mean (the engine's
 * scaling above), and the range in *lo, *hi (NULL allowed); 0 for a group
 * without such samples or a bad g. The Reynolds factors of fitted γ are
 * only meaningful within that range: pass Re_ref to wb_fit_sanity_compute. */
WB_EXPORT double wb_fit_reynolds(const wb_fit *w, int g, double *lo, double *hi);
/* The feathering-axis position x̂0 of Sane & Dickinson's C_rot = π(0.75 −
 * x̂0), as a fraction of the chord from the leading edge, for a whole wing:
 * each strip's −x_LE(y)/c(y) weighted by c² y (a rotational force ∝ c² U
 * with U ∝ y). −1 for NULL. 0.25 for an elliptic wing made with axis
 * fraction 0.25. */
WB_EXPORT double wb_fit_axis_fraction(const wb_wing *wing);

/* The old name of wb_record_hash_file (wingbeat/record.h), kept for its
 * callers: the FNV-1a 64-bit hash of a file's bytes, with the same
 * statuses. */
WB_EXPORT wb_status wb_fit_hash_file(const char *path, uint64_t *hash,
                                     wb_context *ctx) WB_MUST_CHECK;

#ifdef __cplusplus
}
#endif
#endif /* WINGBEAT_FIT_H */
