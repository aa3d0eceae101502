/* Statistics of a fit (wingbeat/fit.h): the Gauss–Newton covariance
 * s² (JᵀJ)⁻¹ of the free coefficients at the optimum and their standard
 * errors (s² = SSE / (N − p); J the data rows of the analytic Jacobian,
 * columns scaled to unit norm, through Householder QR, refused when R's
 * reciprocal condition is below 1e-14), and the ridge weight λ of the
 * paper's cost (App. B) chosen on a validation split: a descending grid of
 * λ, each fit warm-started from the previous one, the lowest validation
 * mean square kept. */
#include <cblas.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit/fit_impl.h"

/* ---- uncertainty ---------------------------------------------------------------------- */

static wb_status finish(const wb_fit *w, const double *R, int ldr, lapack_int info,
                        double rcond, wb_status st, double s2, const double *scale,
                        double *Cmat, double *sigma, double *cov, wb_context *ctx);

/* The block path's R: the column norms of the data rows summed over
 * blocks, then R of the scaled J_w by QR of [R; next block] (a TSQR over
 * the blocks), each block's Jacobian rows formed anew. */
static wb_status block_r(wb_fit *w, double *scale, double *Cmat, double *work3, lapack_int *iw,
                         double s2, double *sigma, double *cov, wb_context *ctx) {
  const int N = w->N, p = w->nfree, B = w->B;
  int *cols = malloc(sizeof(int) * (size_t)p);
  fit_tsqr t = {0};
  lapack_int info = 0;
  wb_status st = WB_OK;
  if (!cols) st = wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  if (st == WB_OK) st = fit_tsqr_alloc(&t, p, B, ctx);
  double *Jb = w->Jb, *S = t.S;
  const int ld = t.ld;
  if (st == WB_OK) {
    for (int c = 0; c < p; c++) cols[c] = c;
    for (int c = 0; c < p; c++) scale[c] = 0.0;
    for (int i0 = 0; i0 < N; i0 += B) {
      const int n = N - i0 < B ? N - i0 : B;
      fit_block_prepare(w, i0, n);
      fit_jacobian_rows(w, cols, p, i0, n, Jb);
      for (int c = 0; c < p; c++) {
        const double v = fit_norm2(n, Jb + (size_t)c * n);
        scale[c] += v * v;
      }
    }
    if (fit_reduce(w, scale, (size_t)p, 0, ctx) != 0) st = wb_context_status(ctx);
    for (int c = 0; c < p; c++) scale[c] = scale[c] > 0.0 ? sqrt(scale[c]) : 1.0;
    fit_tsqr_clear(&t);
    for (int i0 = 0; i0 < N && info == 0; i0 += B) {
      const int n = N - i0 < B ? N - i0 : B;
      fit_block_prepare(w, i0, n);
      fit_jacobian_rows(w, cols, p, i0, n, Jb);
      for (int c = 0; c < p; c++)
        for (int i = 0; i < n; i++) S[(size_t)c * ld + p + i] = Jb[(size_t)c * n + i] / scale[c];
      info = fit_tsqr_step(&t, n);
    }
  }
  double rcond = 0.0, *R = S, *St = NULL;
  int ldr = ld;
  if (st == WB_OK && w->par.reduce) {
    info = fit_stack_r(w, p, S, ld, info, &St, &ldr, ctx);
    if (!St) st = wb_context_status(ctx);
    R = St;
  }
  if (st == WB_OK && info == 0)
    info = LAPACKE_dtrcon_work(LAPACK_COL_MAJOR, '1', 'U', 'N', p, R, ldr, &rcond, work3, iw);
  if (st == WB_OK) st = finish(w, R, ldr, info, rcond, st, s2, scale, Cmat, sigma, cov, ctx);
  free(St);
  fit_tsqr_free(&t);
  free(cols);
  return st;
}

wb_status wb_fit_uncertainty(wb_fit *w, double *sigma, double *cov, wb_context *ctx) {
  if (!w) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_uncertainty: NULL fit");
  const int N = w->N, m = w->m, p = w->nfree, nx = w->nx;
  if (w->Ntot <= p)
    return wb_fail(ctx, WB_ERR_DOMAIN, "fit: %.0f samples for %d coefficients", w->Ntot, p);
  double *J = w->Jbuf;
  memcpy(w->xw, w->x, sizeof(double) * (size_t)nx);
  double sse = fit_sse(w); /* Σ w e² with Σ w = N */
  if (fit_reduce(w, &sse, 1, 0, ctx) != 0) return wb_context_status(ctx);
  sse *= w->Ntot;
  const double s2 = sse / (w->Ntot - p);
  double *scale = malloc(sizeof(double) * ((size_t)p * 5 + (size_t)p * p));
  lapack_int *iw = malloc(sizeof(lapack_int) * (size_t)p);
  double *tau = scale ? scale + p : NULL, *work3 = scale ? tau + p : NULL; /* 3p */
  double *Cmat = scale ? scale + 5 * (size_t)p : NULL;                     /* p × p */
  if (!scale || !iw) {
    free(scale);
    free(iw);
    return wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  }
  if (w->B > 0) {
    wb_status bs = block_r(w, scale, Cmat, work3, iw, s2, sigma, cov, ctx);
    free(scale);
    free(iw);
    return bs;
  }
  /* J_w = √N × data rows of the LM-form Jacobian, columns scaled to unit norm */
  for (int c = 0; c < p; c++) fit_jacobian_columns(w, &c, 1, J + (size_t)c * m);
  for (int c = 0; c < p; c++) {
    double *col = J + (size_t)c * m;
    double nrm = cblas_dnrm2(N, col, 1);
    scale[c] = nrm > 0.0 ? nrm : 1.0;
    for (int i = 0; i < N; i++) col[i] /= scale[c];
  }
  double q = 0.0;
  wb_status st = WB_OK;
  lapack_int info = LAPACKE_dgeqrf_work(LAPACK_COL_MAJOR, N, p, J, m, tau, &q, -1);
  double *work = info == 0 ? malloc(sizeof(double) * (size_t)fmax(q, 1.0)) : NULL;
  double rcond = 0.0;
  if (!work) st = wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  if (st == WB_OK) {
    info = LAPACKE_dgeqrf_work(LAPACK_COL_MAJOR, N, p, J, m, tau, work, (lapack_int)fmax(q, 1.0));
    if (info == 0)
      info = LAPACKE_dtrcon_work(LAPACK_COL_MAJOR, '1', 'U', 'N', p, J, m, &rcond,
                                 work3, iw);
  }
  free(work);
  st = finish(w, J, m, info, rcond, st, s2, scale, Cmat, sigma, cov, ctx);
  free(scale);
  free(iw);
  return st;
}

/* From R (upper p × p, ld ldr) of the scaled J_w, info and reciprocal
 * condition of the QR: the covariance and standard errors. */
static wb_status finish(const wb_fit *w, const double *R, int ldr, lapack_int info,
                        double rcond, wb_status st, double s2, const double *scale,
                        double *Cmat, double *sigma, double *cov, wb_context *ctx) {
  const double N = w->Ntot;
  const int p = w->nfree, nx = w->nx;
  if (st == WB_OK && (info != 0 || !(rcond >= 1e-14))) {
    for (int k = 0; sigma && k < nx; k++)
      sigma[k] = w->state[k] == FIT_FREE ? NAN : 0.0;
    if (cov)
      for (size_t k = 0; k < (size_t)nx * nx; k++) cov[k] = NAN;
    st = wb_fail(ctx, WB_ERR_NUMERIC,
                 "fit: the Jacobian is rank deficient at the optimum (reciprocal condition "
                 "%.3g): coefficients not identifiable from these data",
                 rcond);
  }
  if (st == WB_OK) {
    for (int c = 0; c < p; c++)
      for (int r = 0; r < p; r++)
        Cmat[(size_t)c * p + r] = r <= c ? R[(size_t)c * ldr + r] : 0.0;
    info = LAPACKE_dpotri_work(LAPACK_COL_MAJOR, 'U', p, Cmat, p); /* (RᵀR)⁻¹ */
    if (info != 0) st = wb_fail(ctx, WB_ERR_NUMERIC, "fit: dpotri failed (info %d)", (int)info);
  }
  if (st == WB_OK) {
    /* J_w = √N J_s → (J_wᵀJ_w)⁻¹ = (J_sᵀJ_s)⁻¹ / N; unscale the columns */
    for (int k = 0; sigma && k < nx; k++) sigma[k] = 0.0;
    if (cov)
      for (size_t k = 0; k < (size_t)nx * nx; k++) cov[k] = 0.0;
    for (int a = 0; a < p; a++)
      for (int b = 0; b < p; b++) {
        const int lo = a < b ? a : b, hi = a < b ? b : a;
        const double v = s2 * Cmat[(size_t)hi * p + lo] / (N * scale[a] * scale[b]);
        if (cov) cov[(size_t)w->free_idx[a] * nx + w->free_idx[b]] = v;
        if (sigma && a == b) sigma[w->free_idx[a]] = sqrt(v);
      }
  }
  return st;
}

/* ---- λ on a validation split ------------------------------------------------------------ */

wb_status wb_fit_select_lambda(const wb_fit_problem *train, const wb_fit_problem *valid,
                               const wb_fit_params *params, const double *x0,
                               const double *grid, int ngrid, int max_iter, double *best,
                               double *lambdas, double *errors, double *x_best,
                               wb_context *ctx) {
  if (!train || !valid) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_select_lambda: NULL problem");
  wb_fit_params par;
  if (params) par = *params;
  else wb_fit_params_default(&par);
  double defgrid[WB_FIT_LAMBDA_GRID];
  if (!grid) {
    double sw = 0.0, sy = 0.0;
    for (int i = 0; i < train->n; i++) {
      sw += train->w[i];
      sy += train->w[i] * train->y[i] * train->y[i];
    }
    const double y2 = sw > 0.0 && sy > 0.0 ? sy / sw : 1.0;
    ngrid = WB_FIT_LAMBDA_GRID;
    for (int k = 0; k < ngrid; k++) defgrid[k] = y2 * pow(10.0, -12.0 + 13.0 * k / (ngrid - 1));
    grid = defgrid;
  }
  if (ngrid < 1) return wb_fail(ctx, WB_ERR_DOMAIN, "fit: empty lambda grid");
  const int nx = train->nb + train->ng;
  int *order = malloc(sizeof(int) * (size_t)ngrid);
  double *start = malloc(sizeof(double) * (size_t)nx * 2), *xb = start ? start + nx : NULL;
  if (!order || !start) {
    free(order);
    free(start);
    return wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  }
  if (x0) memcpy(start, x0, sizeof(double) * (size_t)nx);
  else {
    memcpy(start, wb_model_beta(train->model), sizeof(double) * (size_t)train->nb);
    memcpy(start + train->nb, wb_model_gamma(train->model), sizeof(double) * (size_t)train->ng);
  }
  for (int k = 0; k < ngrid; k++) order[k] = k;
  for (int a = 1; a < ngrid; a++) /* descending λ: insertion sort of indices */
    for (int b = a; b > 0 && grid[order[b]] > grid[order[b - 1]]; b--) {
      int t = order[b];
      order[b] = order[b - 1];
      order[b - 1] = t;
    }
  double best_err = HUGE_VAL, best_lambda = NAN;
  wb_status st = WB_OK;
  for (int oi = 0; oi < ngrid && st == WB_OK; oi++) {
    const int k = order[oi];
    par.lambda = grid[k];
    if (lambdas) lambdas[k] = grid[k];
    if (errors) errors[k] = NAN;
    wb_fit *w = wb_fit_alloc(train, &par, ctx);
    if (!w) {
      st = wb_context_status(ctx) != WB_OK ? wb_context_status(ctx) : WB_ERR_NOMEM;
      break;
    }
    wb_status fs = wb_fit_run(w, start, max_iter, 0, 0, 0, NULL, NULL, NULL, ctx);
    if (fs == WB_OK) {
      double err = NAN;
      fs = wb_fit_problem_error(valid, wb_fit_x(w), -1, &err, NULL, ctx);
      if (fs == WB_OK) {
        if (errors) errors[k] = err;
        if (err < best_err) {
          best_err = err;
          best_lambda = grid[k];
          memcpy(xb, wb_fit_x(w), sizeof(double) * (size_t)nx);
        }
        memcpy(start, wb_fit_x(w), sizeof(double) * (size_t)nx); /* warm start */
      }
    }
    if (fs != WB_OK) wb_context_clear(ctx);
    wb_fit_free(w);
  }
  if (st == WB_OK && !(best_err < HUGE_VAL))
    st = wb_fail(ctx, WB_ERR_NOT_CONVERGED, "fit: no lambda of the grid gave a converged fit");
  if (st == WB_OK) {
    if (best) *best = best_lambda;
    if (x_best) memcpy(x_best, xb, sizeof(double) * (size_t)nx);
  }
  free(order);
  free(start);
  return st;
}
