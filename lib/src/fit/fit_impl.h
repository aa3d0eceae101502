/* Private header of the fit module. Its files, one job each:
 *   fit_problem.c   the problem and its samples;
 *   fit_residual.c  the residual and Jacobian shared by both methods, the
 *                   engine coordinates, the γ bounds, the reductions
 *                   over processes and the blocks' TSQR;
 *   fit_lm.c        the Levenberg–Marquardt engine (below) that both run;
 *   fit_varpro.c    variable projection: LM on γ of the reduced problem;
 *   fit_solver.c    the solver object (LM on (β, γ) or VarPro), multistart;
 *   fit_stats.c     covariance, standard errors and λ selection;
 *   fit_report.c    reports: vertical force, Reynolds range, sanity.
 * The calls run one way, without a cycle: stats → solver → varpro →
 * residual, solver → residual and lm. */
#ifndef WB_FIT_IMPL_H
#define WB_FIT_IMPL_H

#include <lapacke.h>

#include "wingbeat/fit.h"

/* ---- fit_lm.c: the Levenberg–Marquardt engine ------------------------------------- */

/* Residual callback: r = f(x) (m values). 0 on success, 1 when the
 * residual is not finite (the trial point is rejected), or a negative
 * wb_status (detail in ctx) that stops the fit. */
typedef int (*fit_lm_f)(const double *x, double *r, void *user, wb_context *ctx);
/* Jacobian callback: J column-major m × p (J[k * m + i] = ∂r_i/∂x_k) at x,
 * whose residual r was the last f call's. Same return convention. */
typedef int (*fit_lm_df)(const double *x, const double *r, double *J, void *user,
                         wb_context *ctx);
/* Box bounds at x: lo[k] ≤ x_k ≤ hi[k] (±HUGE_VAL: none). A bound may depend
 * on the other coordinates of x (the γ exponent bound on u depends on γ2):
 * the callback evaluates it at x with those coordinates clamped to their own
 * bounds first, so one clamp of every coordinate to [lo, hi] is the
 * projection. NULL when unbounded. */
typedef void (*fit_lm_bounds)(const double *x, double *lo, double *hi, void *user);

typedef struct fit_lm fit_lm;

/* m residuals, p parameters; solver WB_FIT_SOLVER_QR or _CHOLESKY; df NULL
 * means central differences with steps cbrt(ε) max(|x_k|, typ[k]) (typ
 * NULL: 1). Workspace (LAPACK queries included) sized here. */
fit_lm *fit_lm_alloc(int m, int p, wb_fit_solver solver, fit_lm_f f, fit_lm_df df,
                     fit_lm_bounds bounds, void *user, double mu0, int max_trials,
                     wb_context *ctx);
/* Normal-equations callback of the block path: JᵀJ (p × p, column-major,
 * upper triangle at least) and g = Jᵀr at x, whose residual r was the
 * last f call's, formed without J. Same return convention. */
typedef int (*fit_lm_nf)(const double *x, const double *r, double *JtJ, double *g,
                         void *user, wb_context *ctx);
/* The engine on the damped normal equations from nf (the Cholesky
 * solver's steps, with JᵀJ and Jᵀr from the callback instead of dsyrk and
 * dgemv over a stored J): no m × p matrix. */
fit_lm *fit_lm_alloc_normal(int m, int p, fit_lm_f f, fit_lm_nf nf, fit_lm_bounds bounds,
                            void *user, double mu0, int max_trials, wb_context *ctx);
/* R-factor callback of the plain LM's block path: R (p × p upper,
 * column-major, ld p) of J and the first p values of Qᵀr, J = QR, at x
 * whose residual r was the last f call's, formed without J (the QR of
 * [J r] over blocks of rows). Same return convention. */
typedef int (*fit_lm_rf)(const double *x, const double *r, double *R, double *qtr,
                         void *user, wb_context *ctx);
/* The engine with the QR solver's steps ([R; √μ D] δ ≈ [−Q₁ᵀr; 0]) on R
 * and Q₁ᵀr from rf: no m × p matrix. */
fit_lm *fit_lm_alloc_r(int m, int p, fit_lm_f f, fit_lm_rf rf, fit_lm_bounds bounds,
                       void *user, double mu0, int max_trials, wb_context *ctx);
void fit_lm_free(fit_lm *lm);
void fit_lm_set_typical(fit_lm *lm, const double *typ); /* p values, copied */
/* Largest move of each coordinate in one step (p values, ≤ 0: none). */
void fit_lm_set_max_step(fit_lm *lm, const double *smax);
/* A cost at or below `floor` counts as zero (rounding level). */
void fit_lm_set_floor(fit_lm *lm, double floor);
/* The cost ‖r‖² of a point summed over processes holding parts of r:
 * sum(v, user) replaces *v by the sum (0, else a negative status). A
 * residual that is not finite on one process makes it not finite for all. */
typedef int (*fit_lm_sum)(double *v, void *user, wb_context *ctx);
void fit_lm_set_sum(fit_lm *lm, fit_lm_sum sum);
wb_status fit_lm_init(fit_lm *lm, const double *x0, wb_context *ctx);
wb_status fit_lm_iterate(fit_lm *lm, wb_context *ctx);
int fit_lm_test(const fit_lm *lm, double xtol, double gtol, double ftol);
/* ‖v‖₂ by a plain sum of squares (OpenBLAS's dnrm2 rescales per element,
 * 3 ns an element: 8 % of a VarPro fit when it normed A's columns),
 * through dnrm2 only when the sum over- or underflows. */
double fit_norm2(int n, const double *v);
/* Central-difference Jacobian of f at x (r = f(x) given), J m × p. */
int fit_lm_fd_jacobian(fit_lm *lm, const double *x, double *J, wb_context *ctx);

const double *fit_lm_x(const fit_lm *lm);
const double *fit_lm_r(const fit_lm *lm);
double fit_lm_cost(const fit_lm *lm);
double fit_lm_mu(const fit_lm *lm);
double fit_lm_gcos(const fit_lm *lm);
/* Coordinates held at a bound by the last active-set decision (k < p). */
int fit_lm_active(const fit_lm *lm, int k);
/* Relative cost decrease over the last `window` accepted iterations
 * (NaN when fewer were made). */
double fit_lm_recent_decrease(const fit_lm *lm, int window);
int fit_lm_iterations(const fit_lm *lm);
int fit_lm_fevals(const fit_lm *lm);
int fit_lm_jevals(const fit_lm *lm);

/* ---- the fit's objects (fit_problem.c, fit_solver.c; read by every fit file) ----- */

struct wb_fit_problem {
  wb_model *model;
  int nb, ngr, ng; /* β count, Reynolds groups, γ count (2 ngr) */
  int n, cap;      /* samples, capacity (column stride) */
  double *phi;     /* phi[j * cap + i] */
  double *re;      /* re[g * cap + i] */
  double *y, *w;
  int *rec, *wb;
  int nrec, nwb;
  int *beta_group;             /* nb: group of β_j, −1 for b0 */
  unsigned char *beta_enabled; /* nb: its term is on */
  wb_reynolds_factor *factor;  /* ngr */
};

enum { FIT_EXCLUDED = 0, FIT_FREE = 1, FIT_FIXED = 2 };

/* R of a tall matrix given by blocks of at most B rows (a TSQR over the
 * blocks): S ((q + B) × q, ld = q + B) holds the R so far in its first q
 * rows and the next block under it; τ follows S. */
typedef struct fit_tsqr {
  double *S, *work;
  lapack_int lwork;
  int q, ld;
} fit_tsqr;

struct wb_fit {
  const wb_fit_problem *p;
  wb_fit_params par;
  int N, nb, ngr, ng, nx;
  unsigned char *state;   /* nx: FIT_EXCLUDED / FIT_FREE / FIT_FIXED */
  int nfree, *free_idx;   /* free coefficients in increasing index order */
  int nbf, ngf;           /* free β (the first nbf of free_idx), free γ */
  int m;                  /* N + nfree: residual rows of both formulations (N alone
                             on a process of rank > 0: the penalty rows are rank 0's) */
  double Ntot;            /* samples over every process (N on one) */
  double sl;              /* √λ */
  double *prior;          /* nx: the ridge's centre x_p (zeros without a prior) */
  double *s;              /* √(w_i / N), weights normalized to mean 1 */
  double *lnre;           /* ln Re, −∞ for Re ≤ 0: [g * N + i]; NULL on the block path */
  double *Lb;             /* block path: ln Re of a block's rows (B) */
  double *re_lo, *re_hi;  /* per group: smallest and largest Re > 0 */
  double *lnref;          /* per group: ln Re_ref, the mean of ln Re (engine scaling) */
  double *x;              /* nx, current point */
  double *xc;             /* nx, the coarse stage's point (wb_fit_run) */
  double *xw;             /* nx, work point of the residual callbacks */
  double *f, *d1, *d2, *G;/* ldf × ngr: factor, ∂f/∂γ1, ∂f/∂γ2, Σ_{j∈g} β_j φ_j */
  double *F;              /* ldf */
  int ldf;                /* N; on the block path B: the rows of one block */
  double *Jbuf, *rbuf;    /* m × nfree and m: LM-form Jacobian and residual */
  double *typ;            /* nfree: typical magnitudes for differences */
  fit_lm *lm;
  double cost;            /* without lm (linear VarPro): the cost, from init */
  int info;
  int vco;                /* engine carries v = u γ2 (fit_engine_unpack) */
  int coarse_iter;        /* iterations of the last run's coarse stage */
  /* the factors f, d1, d2 and forces F, G are those of xw, computed by
   * the last residual call at the engine point xf_last (nfree; for VarPro
   * the point cache_g): the Jacobian call at that point reuses them.
   * Cleared by fit_factors, fit_forces and fit_engine_unpack. */
  int fresh;
  double *xf_last;
  /* variable projection (fit_varpro.c) */
  int mA;                 /* N + nbf (N on rank > 0, as m) */
  double *A, *cs, *bA, *trw, *cache_g, *cache_x; /* cs: A's column norms */
  double *H, *X;          /* nbf × nbf Gram (Cholesky factor), nbf × ngf */
  struct tall_qr *qrA;    /* Householder QR of A when the Gram is ill-conditioned */
  int gram;               /* the last solve went through the Gram (1) or the QR (0) */
  lapack_int *iw;
  int cache_valid;
  int singular;           /* the last β solve was (near) singular */
  double sing_rcond;      /* its reciprocal condition number */
  /* block path (wb_fit_params.block_rows > 0): B rows a block; A, the
   * Jacobian and bA are never held whole, only a block of each */
  int B;
  double *Ab, *bb, *Jb;   /* B × nbf, B, B × max(ngf, nfree) */
  double *T;              /* nbf × ngf: Aᵀ ∂r/∂γ summed over the blocks */
  fit_tsqr tsqr;          /* over the blocks: VarPro's [A_s b] (q = nbf + 1), plain LM's
                             [J r] (q = nfree + 1) */
};

/* ---- fit_residual.c -------------------------------------------------------------- */

/* v[0 .. n) summed (max: their maxima) over the processes of
 * wb_fit_params.reduce (nothing on one process): 0 or WB_ERR_NUMERIC. */
int fit_reduce(const wb_fit *w, double *v, size_t n, int max, wb_context *ctx);
/* The processes' R factors (upper p × p, ld ldr; info: their QR's) stacked
 * in rank order and factored again, a TSQR over the processes: the R of
 * all rows into *out (malloc'd, ld *ldo = ranks × p; NULL on no memory,
 * status in ctx). Returns the QR's info (nonzero when one process's
 * was). Collective. */
lapack_int fit_stack_r(const wb_fit *w, int p, const double *R, int ldr, lapack_int info,
                       double **out, int *ldo, wb_context *ctx);

/* The blocks' TSQR (fit_tsqr, above) for q columns and blocks of at most
 * B rows. fit_tsqr_step stacks the n rows that the caller wrote at rows
 * q .. q + n of S's columns under the R so far (the first q rows; all zero
 * before the first block) and factors them again: the R of every block so
 * far in S's upper triangle. Returns dgeqrf's info. */
wb_status fit_tsqr_alloc(fit_tsqr *t, int q, int B, wb_context *ctx);
lapack_int fit_tsqr_step(fit_tsqr *t, int n);
/* S zeroed before the first block. */
void fit_tsqr_clear(fit_tsqr *t);
void fit_tsqr_free(fit_tsqr *t);

/* γ1 of a group (γ2 is the next index). */
static inline int fit_is_gamma1(const wb_fit *w, int idx) {
  return idx >= w->nb && (idx - w->nb) % 2 == 0;
}

/* Factors f, d1, d2 at w->xw's γ; then F and G at w->xw's β: of every
 * row (the dense path only), or of the data rows [i0, i0 + n) at offsets
 * i − i0 (n ≤ ldf; the block path forms them a block at a time). */
void fit_factors(wb_fit *w);
void fit_forces(wb_fit *w);
void fit_factors_rows(wb_fit *w, int i0, int n);
void fit_forces_rows(wb_fit *w, int i0, int n);
/* How many of the rows [i0, i0 + n) are data rows (< N). */
int fit_block_data_rows(const wb_fit *w, int i0, int n);
/* The factors and forces of the data rows among [i0, i0 + n) at w->xw;
 * returns their count (fit_block_data_rows). */
int fit_block_prepare(wb_fit *w, int i0, int n);
/* Residual [s(F − y); √λ x_free] at w->xw (after fit_forces); 0 or 1
 * (not finite). */
int fit_residual_from_forces(wb_fit *w, double *r);
/* The same at w->xw on either path: from the forces (dense, after
 * fit_forces) or block by block, factors and forces formed anew. */
int fit_residual(wb_fit *w, double *r);
/* Σ (s (F − y))² over this process's rows at w->xw (the dense path leaves
 * the factors and forces of every row in w). */
double fit_sse(wb_fit *w);
/* Analytic LM-form Jacobian columns of the free coefficients listed in
 * cols[0..ncols) (indices into free_idx) at w->xw (after fit_forces),
 * m rows, into J (ld m): fit_jacobian_rows over all rows (dense path). */
void fit_jacobian_columns(wb_fit *w, const int *cols, int ncols, double *J);
/* The same columns' rows [i0, i0 + n) of the m rows, into J (ld n), from
 * the factors and forces of those rows (fit_factors_rows, _forces_rows). */
void fit_jacobian_rows(const wb_fit *w, const int *cols, int ncols, int i0, int n, double *J);

/* Engine coordinates: the γ1 of a group is carried as
 * u = γ1 Re_ref^γ2, the exponent at the group's typical Re. The columns
 * ∂r/∂γ1 and ∂r/∂γ2 are nearly parallel (ln Re varies little about its
 * mean), u decorrelates them and has a scale of one. With w->vco (the
 * polish after a coarse stage, fit_solver.c) a group with both γ free
 * carries v = u γ2 instead, the slope of the exponent in ln Re at Re_ref:
 * the valley u γ2 ≈ const, along which a fit in u crawls toward the
 * power-law limit γ2 → 0, |u| → ∞, is a straight line in (v, γ2); γ2 is
 * kept at |γ2| ≥ FIT_V_G2_MIN there (u = v / γ2). xf[0..count) are the
 * free coefficients free_idx[first ..] in engine form; into w->xw (from
 * w->x for the rest) in coefficient form. */
#define FIT_V_G2_MIN 1e-6
void fit_engine_unpack(wb_fit *w, const double *xf, int first, int count);
/* Coefficient form w->x (or xw) → engine form for free_idx[first ..]. */
void fit_engine_pack(const wb_fit *w, const double *x, int first, int count, double *xf);
/* Coefficient-form Jacobian columns (ld rows) of free_idx[first ..
 * first + count) → engine-form columns, at the coefficients in w->xw. */
void fit_engine_jacobian(const wb_fit *w, double *J, size_t ld, int first, int count);
/* The full formulation (plain LM on every free coefficient, engine
 * coordinates): residual, Jacobian and bounds callbacks of fit_lm.
 * user: the wb_fit. */
int fit_full_f(const double *x, double *r, void *user, wb_context *ctx);
int fit_full_df(const double *x, const double *r, double *J, void *user, wb_context *ctx);
/* The block path's R and Q₁ᵀr of the full formulation (fit_lm_rf): the
 * QR of [J r] a block of rows at a time, over processes the R's stacked
 * (fit_stack_r). */
int fit_full_rf(const double *x, const double *r, double *R, double *qtr, void *user,
                wb_context *ctx);
void fit_full_bounds(const double *x, double *lo, double *hi, void *user);
/* The γ bounds (fit.h) on a coefficient-form x (nx values), in place:
 * γ2 clamped, then |γ1| max_i Re_i^γ2 ≤ exponent_max. */
void fit_project_full(const wb_fit *w, double *x);
/* The same bounds in engine coordinates for free_idx[first .. first +
 * count) at the engine point xf (fit_lm_bounds). */
void fit_engine_bounds(const wb_fit *w, const double *xf, int first, int count, double *lo,
                       double *hi);

/* ---- fit_varpro.c ---------------------------------------------------------------- */

wb_status fit_varpro_alloc(wb_fit *w, wb_context *ctx);
void fit_varpro_free(wb_fit *w);
int fit_varpro_f(const double *x, double *r, void *user, wb_context *ctx);
int fit_varpro_df(const double *x, const double *r, double *J, void *user,
                  wb_context *ctx);
/* The block path's reduced JᵀJ and Jᵀr (fit_lm_nf): Kaufman's Jacobian
 * formed and summed a block of rows at a time. */
int fit_varpro_nf(const double *x, const double *r, double *JtJ, double *g, void *user,
                  wb_context *ctx);
/* Bounds of the reduced problem: the free γ's (fit_engine_bounds). */
void fit_varpro_bounds(const double *x, double *lo, double *hi, void *user);
/* β* for the γ in w->xw (rest of w->xw as given): solves and writes β*
 * into w->xw, then forces. 0 on success; 1 when a factor is not finite;
 * FIT_SINGULAR when the linear subproblem is near singular (w->singular
 * and w->sing_rcond set, no context message: fit_varpro_f rejects the
 * trial point, the callers at an accepted point call fit_varpro_singular);
 * negative status on a LAPACK failure. xe: the engine point of these γ,
 * the cache key (NULL: packed from w->xw). */
enum { FIT_SINGULAR = 2 };
int fit_varpro_solve_beta(wb_fit *w, const double *xe, wb_context *ctx);
/* WB_ERR_NUMERIC with the message of a singular linear subproblem. */
wb_status fit_varpro_singular(const wb_fit *w, wb_context *ctx);
/* 1 when the last solve was at these free γ (w->cache_x holds (β*, γ)). */
int fit_varpro_cached(const wb_fit *w, const double *x);
#endif
