/* Levenberg–Marquardt engine (Moré 1978, "The Levenberg-Marquardt algorithm:
 * implementation and theory"; μ update of Nielsen 1999 as in GSL's
 * multifit_nlinear "lm" method). Solves min ‖r(x)‖² over x ∈ R^p, with the
 * damped step min ‖J δ + r‖² + μ‖D δ‖², D Moré's column scaling.
 *
 * QR solver: J = QR once per accepted point (tall_qr.h: TSQR; Qᵀr), then
 * each trial μ solves the 2p × p least-squares problem [R; √μ D] δ ≈
 * [−Qᵀr; 0] (dgels) -- Moré's formulation, which never squares the
 * condition number. Cholesky solver: JᵀJ by dsyrk once per point, then
 * (JᵀJ + μD²) δ = −Jᵀr by dposv per trial. The block paths hold no J:
 * the Cholesky steps on JᵀJ and Jᵀr from a callback (fit_lm_alloc_normal,
 * VarPro's), the QR steps on R and Q₁ᵀr from one (fit_lm_alloc_r, plain
 * LM's), each summed or stacked over blocks of rows by the caller.
 *
 * Bounds: projected LM with an active set (the bound-constrained variant of
 * Moré's method as in MINPACK-style codes, e.g. Kanzow, Yamashita &
 * Fukushima 2004). A coordinate at a bound whose gradient component points
 * outward is held for the step (its column dropped from the damped
 * system: for QR the columns F of R, since J_F = Q R_F); the trial point
 * is clamped to the bounds; the gradient cosine -- and with it gtol, xtol
 * and the stall test -- is taken over the coordinates not held, so a
 * minimum on a bound (the KKT point) converges instead of crawling along
 * the bound with a gradient that never vanishes. */
#include <cblas.h>
#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit/fit_impl.h"
#include "numerics/tall_qr.h"

/* μ beyond this (relative to D²) means the step is below rounding. */
#define MU_MAX 1e30
/* accepted costs remembered for fit_lm_recent_decrease */
#define FIT_LM_HIST 1024

struct fit_lm {
  int m, p;
  wb_fit_solver solver;
  fit_lm_f f;
  fit_lm_df df;
  fit_lm_nf nf; /* block path: JᵀJ and Jᵀr without J (J and qtr not held) */
  fit_lm_rf rf; /* block path: R and Q₁ᵀr without J (J holds R, qtr p values) */
  int ldj;      /* leading dimension of R in J: m, or p with rf */
  fit_lm_bounds bounds;
  fit_lm_sum sum; /* the cost over processes (NULL: one) */
  void *user;
  double mu0;
  int max_trials;
  double *x, *r, *J, *D, *g, *dx, *xt, *rt, *qtr, *S, *rhs, *A, *M, *v, *typ,
      *colnorm, *work, *lo, *hi, *blo, *bhi, *hist, *smax;
  unsigned char *act;
  int *fidx;
  lapack_int lwork;
  tall_qr *qr; /* QR solver only */
  double cost, mu, nu, gcos, act_rel, pred_rel, floor;
  int niter, nfev, njev, stalled, have_step;
};

double fit_norm2(int n, const double *v) {
  double a[4] = {0.0, 0.0, 0.0, 0.0}; /* four sums: independent adds */
  int i = 0;
  for (; i + 4 <= n; i += 4)
    for (int k = 0; k < 4; k++) a[k] += v[i + k] * v[i + k];
  for (; i < n; i++) a[0] += v[i] * v[i];
  const double s = (a[0] + a[1]) + (a[2] + a[3]);
  if (s > 1e-280 && s < 1e280) return sqrt(s);
  return s == 0.0 ? 0.0 : cblas_dnrm2(n, v, 1);
}

static double sumsq(int n, const double *v) {
  double s = fit_norm2(n, v);
  return s * s;
}

/* The cost of residual r from f's return rc (HUGE_VAL when rc > 0), over
 * every process; a negative status when the sum fails. */
static int point_cost(fit_lm *lm, int rc, const double *r, double *cost, wb_context *ctx) {
  *cost = rc == 0 ? sumsq(lm->m, r) : HUGE_VAL;
  return lm->sum ? lm->sum(cost, lm->user, ctx) : 0;
}

static fit_lm *lm_alloc(int m, int p, wb_fit_solver solver, fit_lm_f f, fit_lm_df df,
                        fit_lm_nf nf, fit_lm_rf rf, fit_lm_bounds bounds, void *user,
                        double mu0, int max_trials, wb_context *ctx);

fit_lm *fit_lm_alloc(int m, int p, wb_fit_solver solver, fit_lm_f f, fit_lm_df df,
                     fit_lm_bounds bounds, void *user, double mu0, int max_trials,
                     wb_context *ctx) {
  return lm_alloc(m, p, solver, f, df, NULL, NULL, bounds, user, mu0, max_trials, ctx);
}

fit_lm *fit_lm_alloc_normal(int m, int p, fit_lm_f f, fit_lm_nf nf, fit_lm_bounds bounds,
                            void *user, double mu0, int max_trials, wb_context *ctx) {
  if (!nf) {
    wb_fail(ctx, WB_ERR_DOMAIN, "LM: no normal-equations callback");
    return NULL;
  }
  return lm_alloc(m, p, WB_FIT_SOLVER_CHOLESKY, f, NULL, nf, NULL, bounds, user, mu0,
                  max_trials, ctx);
}

fit_lm *fit_lm_alloc_r(int m, int p, fit_lm_f f, fit_lm_rf rf, fit_lm_bounds bounds,
                       void *user, double mu0, int max_trials, wb_context *ctx) {
  if (!rf) {
    wb_fail(ctx, WB_ERR_DOMAIN, "LM: no R-factor callback");
    return NULL;
  }
  return lm_alloc(m, p, WB_FIT_SOLVER_QR, f, NULL, NULL, rf, bounds, user, mu0, max_trials,
                  ctx);
}

static fit_lm *lm_alloc(int m, int p, wb_fit_solver solver, fit_lm_f f, fit_lm_df df,
                        fit_lm_nf nf, fit_lm_rf rf, fit_lm_bounds bounds, void *user,
                        double mu0, int max_trials, wb_context *ctx) {
  if (m < p || p < 1 || !f) {
    wb_fail(ctx, WB_ERR_DOMAIN, "LM: %d residuals for %d parameters", m, p);
    return NULL;
  }
  fit_lm *lm = calloc(1, sizeof *lm);
  if (!lm) {
    wb_fail(ctx, WB_ERR_NOMEM, "LM: out of memory");
    return NULL;
  }
  lm->m = m;
  lm->p = p;
  lm->solver = solver;
  lm->f = f;
  lm->df = df;
  lm->nf = nf;
  lm->rf = rf;
  lm->ldj = rf ? p : m;
  lm->bounds = bounds;
  lm->user = user;
  lm->mu0 = mu0 > 0.0 ? mu0 : 1e-3;
  lm->max_trials = max_trials > 0 ? max_trials : 40;
  const size_t M = (size_t)m, P = (size_t)p;
  lm->x = malloc(sizeof(double) * P);
  lm->r = malloc(sizeof(double) * M);
  /* the block paths hold no m × p Jacobian (the Cholesky steps read only
   * JᵀJ and g, the QR steps R and Q₁ᵀr) */
  lm->J = malloc(sizeof(double) * (nf ? 1 : rf ? P * P : M * P));
  lm->D = malloc(sizeof(double) * P);
  lm->g = malloc(sizeof(double) * P);
  lm->dx = malloc(sizeof(double) * P);
  lm->xt = malloc(sizeof(double) * P);
  lm->rt = malloc(sizeof(double) * M);
  lm->qtr = malloc(sizeof(double) * (nf ? 1 : rf ? P : M));
  lm->S = malloc(sizeof(double) * 2 * P * P);
  lm->rhs = malloc(sizeof(double) * 2 * P);
  lm->A = calloc(P * P, sizeof(double)); /* the lower triangle stays 0 (summed whole) */
  lm->M = malloc(sizeof(double) * P * P);
  lm->v = malloc(sizeof(double) * P);
  lm->typ = malloc(sizeof(double) * P);
  lm->colnorm = malloc(sizeof(double) * P);
  lm->lo = malloc(sizeof(double) * P);
  lm->hi = malloc(sizeof(double) * P);
  lm->blo = malloc(sizeof(double) * P);
  lm->bhi = malloc(sizeof(double) * P);
  lm->hist = malloc(sizeof(double) * FIT_LM_HIST);
  lm->act = calloc(P, 1);
  lm->fidx = malloc(sizeof(int) * P);
  lm->smax = malloc(sizeof(double) * P);
  if (!lm->lo || !lm->hi || !lm->blo || !lm->bhi || !lm->hist || !lm->act || !lm->fidx || !lm->smax ||
      !lm->x || !lm->r || !lm->J || !lm->D || !lm->g || !lm->dx || !lm->xt || !lm->rt ||
      !lm->qtr || !lm->S || !lm->rhs || !lm->A || !lm->M || !lm->v || !lm->typ ||
      !lm->colnorm) {
    fit_lm_free(lm);
    wb_fail(ctx, WB_ERR_NOMEM, "LM: out of memory for %d x %d", m, p);
    return NULL;
  }
  for (int k = 0; k < p; k++) lm->typ[k] = 1.0;
  for (int k = 0; k < p; k++) lm->smax[k] = HUGE_VAL;
  /* one-time workspace queries: the QR of J (m × p, Qᵀ on one column) and
   * dgels (2p × p, one right-hand side) */
  double q3 = 0.0;
  const int dense_qr = solver == WB_FIT_SOLVER_QR && !rf;
  if (dense_qr) lm->qr = tall_qr_alloc(m, p, 1);
  lapack_int i3 = LAPACKE_dgels_work(LAPACK_COL_MAJOR, 'N', 2 * p, p, 1, lm->S, 2 * p,
                                     lm->rhs, 2 * p, &q3, -1);
  if ((dense_qr && !lm->qr) || i3 != 0) {
    fit_lm_free(lm);
    wb_fail(ctx, WB_ERR_NUMERIC, "LM: LAPACK workspace query failed");
    return NULL;
  }
  double need = fmax(q3, 1.0);
  lm->lwork = (lapack_int)need;
  lm->work = malloc(sizeof(double) * (size_t)lm->lwork);
  if (!lm->work) {
    fit_lm_free(lm);
    wb_fail(ctx, WB_ERR_NOMEM, "LM: out of memory for the LAPACK workspace");
    return NULL;
  }
  return lm;
}

void fit_lm_free(fit_lm *lm) {
  if (!lm) return;
  free(lm->x);
  free(lm->r);
  free(lm->J);
  free(lm->D);
  free(lm->g);
  free(lm->dx);
  free(lm->xt);
  free(lm->rt);
  free(lm->qtr);
  free(lm->S);
  free(lm->rhs);
  free(lm->A);
  free(lm->M);
  free(lm->v);
  free(lm->typ);
  free(lm->colnorm);
  free(lm->lo);
  free(lm->hi);
  free(lm->blo);
  free(lm->bhi);
  free(lm->hist);
  free(lm->act);
  free(lm->fidx);
  free(lm->smax);
  free(lm->work);
  tall_qr_free(lm->qr);
  free(lm);
}

void fit_lm_set_floor(fit_lm *lm, double floor) { lm->floor = floor > 0.0 ? floor : 0.0; }

void fit_lm_set_sum(fit_lm *lm, fit_lm_sum sum) { lm->sum = sum; }

void fit_lm_set_max_step(fit_lm *lm, const double *smax) {
  for (int k = 0; k < lm->p; k++) lm->smax[k] = smax[k] > 0.0 ? smax[k] : HUGE_VAL;
}

void fit_lm_set_typical(fit_lm *lm, const double *typ) {
  for (int k = 0; k < lm->p; k++) lm->typ[k] = typ[k] > 0.0 ? typ[k] : 1.0;
}

int fit_lm_fd_jacobian(fit_lm *lm, const double *x, double *J, wb_context *ctx) {
  const int m = lm->m, p = lm->p;
  const double h0 = cbrt(DBL_EPSILON);
  memcpy(lm->xt, x, sizeof(double) * (size_t)p);
  for (int k = 0; k < p; k++) {
    const double h = h0 * fmax(fabs(x[k]), lm->typ[k]);
    double *col = J + (size_t)k * m;
    lm->xt[k] = x[k] + h;
    int rc = lm->f(lm->xt, col, lm->user, ctx);
    if (rc == 0) {
      lm->xt[k] = x[k] - h;
      rc = lm->f(lm->xt, lm->rt, lm->user, ctx);
    }
    lm->xt[k] = x[k];
    lm->nfev += 2;
    if (rc != 0) return rc;
    for (int i = 0; i < m; i++) col[i] = (col[i] - lm->rt[i]) / (2.0 * h);
  }
  return 0;
}

/* x clamped to the bounds evaluated at x (fit_lm_bounds). */
static void clamp(fit_lm *lm, double *x, double *lo, double *hi) {
  const int p = lm->p;
  if (!lm->bounds) {
    for (int k = 0; k < p; k++) {
      lo[k] = -HUGE_VAL;
      hi[k] = HUGE_VAL;
    }
    return;
  }
  lm->bounds(x, lo, hi, lm->user);
  for (int k = 0; k < p; k++) x[k] = fmin(fmax(x[k], lo[k]), hi[k]);
}

/* Jacobian at the accepted point, then gradient, scaling and factorization. */
static wb_status prepare(fit_lm *lm, wb_context *ctx);

/* From g and the column norms: Moré's scaling D_k = max over iterations
 * of ‖J_:k‖, the active set -- at a bound (to rounding; the clamp sets x
 * to it exactly) with the descent direction −g pointing outward -- and
 * the gradient cosine over the coordinates not held. */
static void scale_and_activate(fit_lm *lm) {
  const double rnorm = sqrt(lm->cost);
  lm->gcos = 0.0;
  for (int k = 0; k < lm->p; k++) {
    const double c = lm->colnorm[k];
    if (c > lm->D[k]) lm->D[k] = c;
    const double tl = 1e-12 * (1.0 + fabs(lm->lo[k])), th = 1e-12 * (1.0 + fabs(lm->hi[k]));
    lm->act[k] = (unsigned char)((lm->x[k] <= lm->lo[k] + tl && lm->g[k] > 0.0) ||
                                 (lm->x[k] >= lm->hi[k] - th && lm->g[k] < 0.0));
    if (!lm->act[k] && c > 0.0 && rnorm > 0.0)
      lm->gcos = fmax(lm->gcos, fabs(lm->g[k]) / (c * rnorm));
  }
}

/* 1 when g or the upper triangle of the p × p matrix T (ld p) is not finite. */
static int upper_not_finite(const fit_lm *lm, const double *T) {
  const int p = lm->p;
  for (int c = 0; c < p; c++) {
    if (!isfinite(lm->g[c])) return 1;
    for (int r = 0; r <= c; r++)
      if (!isfinite(T[(size_t)c * p + r])) return 1;
  }
  return 0;
}

/* prepare() of the normal-equations block path: JᵀJ and g from the
 * callback, the column norms from JᵀJ's diagonal. */
static wb_status prepare_normal(fit_lm *lm, wb_context *ctx) {
  const int p = lm->p;
  int rc = lm->nf(lm->x, lm->r, lm->A, lm->g, lm->user, ctx);
  lm->njev++;
  if (rc < 0) return (wb_status)rc;
  if (rc > 0 || upper_not_finite(lm, lm->A))
    return wb_fail(ctx, WB_ERR_NONFINITE, "LM: Jacobian not finite");
  for (int k = 0; k < p; k++) {
    const double d = lm->A[(size_t)k * p + k];
    lm->colnorm[k] = d > 0.0 ? sqrt(d) : 0.0;
  }
  scale_and_activate(lm);
  return WB_OK;
}

/* prepare() of the QR block path: R (into J, ld p) and Q₁ᵀr from the
 * callback; g = Jᵀr = Rᵀ Q₁ᵀr and ‖J_:k‖ = ‖R_:k‖, as Q is orthogonal. */
static wb_status prepare_r(fit_lm *lm, wb_context *ctx) {
  const int p = lm->p;
  int rc = lm->rf(lm->x, lm->r, lm->J, lm->qtr, lm->user, ctx);
  lm->njev++;
  if (rc < 0) return (wb_status)rc;
  memcpy(lm->g, lm->qtr, sizeof(double) * (size_t)p);
  cblas_dtrmv(CblasColMajor, CblasUpper, CblasTrans, CblasNonUnit, p, lm->J, p, lm->g, 1);
  if (rc > 0 || upper_not_finite(lm, lm->J))
    return wb_fail(ctx, WB_ERR_NONFINITE, "LM: Jacobian not finite");
  for (int k = 0; k < p; k++) lm->colnorm[k] = fit_norm2(k + 1, lm->J + (size_t)k * p);
  scale_and_activate(lm);
  return WB_OK;
}

static wb_status prepare(fit_lm *lm, wb_context *ctx) {
  const int m = lm->m, p = lm->p;
  if (lm->nf) return prepare_normal(lm, ctx);
  if (lm->rf) return prepare_r(lm, ctx);
  int rc = lm->df ? lm->df(lm->x, lm->r, lm->J, lm->user, ctx)
                  : fit_lm_fd_jacobian(lm, lm->x, lm->J, ctx);
  lm->njev++;
  if (rc < 0) return (wb_status)rc;
  if (rc > 0) return wb_fail(ctx, WB_ERR_NONFINITE, "LM: Jacobian not finite");
  for (size_t i = 0; i < (size_t)m * p; i++)
    if (!isfinite(lm->J[i])) return wb_fail(ctx, WB_ERR_NONFINITE, "LM: Jacobian not finite");
  cblas_dgemv(CblasColMajor, CblasTrans, m, p, 1.0, lm->J, m, lm->r, 1, 0.0, lm->g, 1);
  for (int k = 0; k < p; k++) lm->colnorm[k] = fit_norm2(m, lm->J + (size_t)k * m);
  scale_and_activate(lm);
  if (lm->solver == WB_FIT_SOLVER_CHOLESKY) {
    cblas_dsyrk(CblasColMajor, CblasUpper, CblasTrans, p, m, 1.0, lm->J, m, 0.0, lm->A, p);
    return WB_OK;
  }
  lapack_int info = tall_qr_factor(lm->qr, lm->J);
  if (info != 0) return wb_fail(ctx, WB_ERR_NUMERIC, "LM: dgeqr failed (info %d)", (int)info);
  memcpy(lm->qtr, lm->r, sizeof(double) * (size_t)m);
  info = tall_qr_apply(lm->qr, 'T', lm->J, 1, lm->qtr, m);
  if (info != 0) return wb_fail(ctx, WB_ERR_NUMERIC, "LM: dgemqr failed (info %d)", (int)info);
  return WB_OK;
}

wb_status fit_lm_init(fit_lm *lm, const double *x0, wb_context *ctx) {
  const int p = lm->p;
  memcpy(lm->x, x0, sizeof(double) * (size_t)p);
  clamp(lm, lm->x, lm->lo, lm->hi);
  lm->niter = lm->nfev = lm->njev = lm->stalled = lm->have_step = 0;
  lm->act_rel = lm->pred_rel = 1.0;
  for (int k = 0; k < p; k++) lm->D[k] = 0.0;
  int rc = lm->f(lm->x, lm->r, lm->user, ctx);
  lm->nfev++;
  if (rc < 0) return (wb_status)rc;
  int sc = point_cost(lm, rc, lm->r, &lm->cost, ctx);
  if (sc < 0) return (wb_status)sc;
  if (!isfinite(lm->cost))
    return wb_fail(ctx, WB_ERR_NONFINITE,
                   "LM: the cost at the initial point is not finite (overflow)");
  wb_status st = prepare(lm, ctx);
  if (st != WB_OK) return st;
  for (int k = 0; k < p; k++)
    if (lm->D[k] == 0.0) lm->D[k] = 1.0; /* a zero column: any scale will do */
  lm->mu = lm->mu0;
  lm->nu = 2.0;
  lm->hist[0] = lm->cost;
  return WB_OK;
}

/* Damped step for the current μ into lm->dx; 0 or 1 (singular: raise μ). */
static int damped_step(fit_lm *lm) {
  const int m = lm->ldj, p = lm->p;
  const double smu = sqrt(lm->mu);
  int nf = 0;
  for (int k = 0; k < p; k++)
    if (!lm->act[k]) lm->fidx[nf++] = k;
  for (int k = 0; k < p; k++) lm->dx[k] = 0.0;
  if (nf == 0) return 0;
  if (lm->solver == WB_FIT_SOLVER_CHOLESKY) {
    /* held coordinates: their rows and columns replaced by the identity */
    for (int c = 0; c < p; c++) {
      for (int rr = 0; rr <= c; rr++)
        lm->M[(size_t)c * p + rr] =
            lm->act[c] || lm->act[rr] ? 0.0 : lm->A[(size_t)c * p + rr];
      lm->M[(size_t)c * p + c] = lm->act[c] ? 1.0 : lm->M[(size_t)c * p + c] +
                                                       lm->mu * lm->D[c] * lm->D[c];
      lm->dx[c] = lm->act[c] ? 0.0 : -lm->g[c];
    }
    lapack_int info = LAPACKE_dposv_work(LAPACK_COL_MAJOR, 'U', p, 1, lm->M, p, lm->dx, p);
    for (int c = 0; c < p; c++)
      if (lm->act[c]) lm->dx[c] = 0.0;
    return info != 0;
  }
  /* [R_F; √μ D_F] δ_F ≈ [−Q₁ᵀr; 0]: the free columns of R only */
  const int ld = p + nf;
  for (int c = 0; c < nf; c++) {
    const int k = lm->fidx[c];
    double *col = lm->S + (size_t)c * ld;
    for (int rr = 0; rr < ld; rr++) col[rr] = 0.0;
    for (int rr = 0; rr <= k; rr++) col[rr] = lm->J[(size_t)k * m + rr];
    col[p + c] = smu * lm->D[k];
  }
  for (int rr = 0; rr < p; rr++) lm->rhs[rr] = -lm->qtr[rr];
  for (int rr = p; rr < ld; rr++) lm->rhs[rr] = 0.0;
  lapack_int info = LAPACKE_dgels_work(LAPACK_COL_MAJOR, 'N', ld, nf, 1, lm->S, ld, lm->rhs,
                                       ld, lm->work, lm->lwork);
  if (info != 0) return 1;
  for (int c = 0; c < nf; c++) lm->dx[lm->fidx[c]] = lm->rhs[c];
  return 0;
}

/* Predicted reduction ‖r‖² − ‖J δ + r‖² of the linear model for lm->dx. */
static double predicted(fit_lm *lm) {
  const int m = lm->ldj, p = lm->p;
  if (lm->solver == WB_FIT_SOLVER_CHOLESKY) {
    cblas_dsymv(CblasColMajor, CblasUpper, p, 1.0, lm->A, p, lm->dx, 1, 0.0, lm->v, 1);
    return -2.0 * cblas_ddot(p, lm->g, 1, lm->dx, 1) - cblas_ddot(p, lm->dx, 1, lm->v, 1);
  }
  memcpy(lm->v, lm->dx, sizeof(double) * (size_t)p);
  cblas_dtrmv(CblasColMajor, CblasUpper, CblasNoTrans, CblasNonUnit, p, lm->J, m, lm->v, 1);
  double before = 0.0, after = 0.0;
  for (int k = 0; k < p; k++) {
    before += lm->qtr[k] * lm->qtr[k];
    double t = lm->v[k] + lm->qtr[k];
    after += t * t;
  }
  return before - after;
}

wb_status fit_lm_iterate(fit_lm *lm, wb_context *ctx) {
  const int p = lm->p;
  if (lm->cost <= lm->floor) {
    lm->stalled = 1;
    return WB_OK;
  }
  double first_pred = HUGE_VAL; /* predicted reduction of the least damped trial */
  for (int trial = 0; trial < lm->max_trials && lm->mu <= MU_MAX; trial++) {
    if (damped_step(lm) != 0) { /* singular even with damping: more damping */
      lm->mu *= lm->nu;
      lm->nu *= 2.0;
      continue;
    }
    /* step bound: the whole step shortened (direction kept) so that no
     * coordinate moves more than smax -- the linear model of an exponent
     * (γ2, u) is not to be trusted beyond that. (Raising μ instead, as a
     * trust region, was measured worse: conventional LM 14 → 39
     * iterations, and two planted tests failed.) */
    double shrink = 1.0;
    for (int k = 0; k < p; k++)
      if (fabs(lm->dx[k]) * shrink > lm->smax[k]) shrink = lm->smax[k] / fabs(lm->dx[k]);
    if (shrink < 1.0)
      for (int k = 0; k < p; k++) lm->dx[k] *= shrink;
    for (int k = 0; k < p; k++) lm->xt[k] = lm->x[k] + lm->dx[k];
    clamp(lm, lm->xt, lm->blo, lm->bhi);
    if (lm->bounds)
      for (int k = 0; k < p; k++) lm->dx[k] = lm->xt[k] - lm->x[k];
    const double pred = predicted(lm);
    if (first_pred == HUGE_VAL) first_pred = pred;
    int rc = lm->f(lm->xt, lm->rt, lm->user, ctx);
    lm->nfev++;
    if (rc < 0) return (wb_status)rc;
    double cost_t;
    rc = point_cost(lm, rc, lm->rt, &cost_t, ctx);
    if (rc < 0) return (wb_status)rc;
    if (isfinite(cost_t) && cost_t < lm->cost) {
      const double rho = pred > 0.0 ? (lm->cost - cost_t) / pred : 0.0;
      const double t = 2.0 * rho - 1.0;
      /* Nielsen's update only for a step the limit left whole. A step cut
       * to the limit says nothing about how much less damping the linear
       * model would bear: lowering μ after it anyway drove μ to 1e-300 on
       * the data-driven VarPro fit with the finite-difference Jacobian,
       * the Gauss-Newton step then pointed along the β·f(Re) → ∞ valley
       * (the step cut to ~1e-9 of itself, 2000 iterations crawling to
       * coefficients of 1e41). Holding μ: FD 85 iterations to the analytic
       * optimum; analytic VarPro 82 → 87 (noisy) and 19 → 13 (clean),
       * plain LM 14 → 17 and 25 → 45 (planted tests). A threshold on the
       * cut (hold μ only below 0.1) measured better but failed two tests
       * at 0.03: not robust. */
      if (shrink == 1.0) lm->mu *= fmax(1.0 / 3.0, 1.0 - t * t * t);
      if (lm->mu < 1e-300) lm->mu = 1e-300;
      lm->nu = 2.0;
      lm->act_rel = (lm->cost - cost_t) / lm->cost;
      lm->pred_rel = pred / lm->cost;
      memcpy(lm->x, lm->xt, sizeof(double) * (size_t)p);
      double *tmp = lm->r;
      lm->r = lm->rt;
      lm->rt = tmp;
      lm->cost = cost_t;
      lm->niter++;
      lm->hist[lm->niter % FIT_LM_HIST] = cost_t;
      memcpy(lm->lo, lm->blo, sizeof(double) * (size_t)p);
      memcpy(lm->hi, lm->bhi, sizeof(double) * (size_t)p);
      lm->have_step = 1;
      return prepare(lm, ctx);
    }
    lm->mu *= lm->nu;
    lm->nu = fmin(2.0 * lm->nu, 1e10);
  }
  /* no trial lowered the cost: a minimum to working precision when the
   * gradient is small or when even the least damped step promised less than
   * 1e-10 of the cost (below what the cost's rounding lets one verify) */
  if (lm->gcos <= 1e-6 || first_pred <= 1e-10 * lm->cost) {
    lm->stalled = 1;
    return WB_OK;
  }
  return wb_fail(ctx, WB_ERR_NUMERIC,
                 "LM: no step lowers the cost (damping %.3g) although the gradient is not "
                 "small (cosine %.3g): inconsistent Jacobian or rounding-level cost",
                 lm->mu, lm->gcos);
}

int fit_lm_test(const fit_lm *lm, double xtol, double gtol, double ftol) {
  if (lm->cost <= lm->floor) return WB_FIT_CONVERGED_ZERO;
  if (lm->stalled) return WB_FIT_CONVERGED_STALL;
  /* xtol only near stationarity (cosine ≤ 1e-4): a step made tiny by heavy
   * damping after rejected trials is not convergence */
  if (lm->have_step && lm->gcos <= 1e-4) {
    int small = 1;
    for (int k = 0; k < lm->p && small; k++)
      if (!(fabs(lm->dx[k]) <= xtol * (fabs(lm->x[k]) + xtol))) small = 0;
    if (small) return WB_FIT_CONVERGED_X;
  }
  if (lm->gcos <= gtol) return WB_FIT_CONVERGED_G;
  if (lm->have_step && lm->act_rel <= ftol && fabs(lm->pred_rel) <= ftol)
    return WB_FIT_CONVERGED_F;
  return WB_FIT_CONTINUE;
}

const double *fit_lm_x(const fit_lm *lm) { return lm->x; }
const double *fit_lm_r(const fit_lm *lm) { return lm->r; }
double fit_lm_cost(const fit_lm *lm) { return lm->cost; }
double fit_lm_mu(const fit_lm *lm) { return lm->mu; }
double fit_lm_gcos(const fit_lm *lm) { return lm->gcos; }
int fit_lm_iterations(const fit_lm *lm) { return lm->niter; }
int fit_lm_fevals(const fit_lm *lm) { return lm->nfev; }
int fit_lm_jevals(const fit_lm *lm) { return lm->njev; }
int fit_lm_active(const fit_lm *lm, int k) { return k >= 0 && k < lm->p && lm->act[k]; }

double fit_lm_recent_decrease(const fit_lm *lm, int window) {
  if (window < 1 || window >= FIT_LM_HIST || lm->niter < window) return NAN;
  const double c0 = lm->hist[(lm->niter - window) % FIT_LM_HIST];
  return c0 > 0.0 ? (c0 - lm->cost) / c0 : 0.0;
}
