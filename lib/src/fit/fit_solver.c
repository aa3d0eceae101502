/* The solver of the QSM fit (paper App. B), after GSL's multifit_nlinear:
 * the object (alloc / init / iterate / test / run) that runs the
 * Levenberg–Marquardt engine (fit_lm.c) either on every free coefficient
 * (β, γ) with the analytic Jacobian of fit_residual.c, or by variable
 * projection on γ alone (fit_varpro.c); the start at γ = (0, 0), the
 * diagnosis of a fit that does not converge, several starting exponents
 * γ2 with the lowest cost kept (multistart), the fit's parameters and
 * results. See wingbeat/fit.h. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/blas_threads.h"
#include "base/wb_math.h"
#include "fit/fit_impl.h"

/* Step bounds of the Reynolds exponents in one LM step (engine
 * coordinates): γ2 by 0.5, u = γ1 Re_ref^γ2 by 2 (a factor e^2 at Re_ref).
 * Beyond that the linear model of exp(u (Re/Re_ref)^γ2) is not to be
 * trusted; measured on the planted tests: conventional LM 113 → 14
 * iterations, data-driven LM 160 → 25, VarPro 39 → 11 and 19. */
#define STEP_G2 0.5
#define STEP_U 2.0

/* ---- parameters ------------------------------------------------------------------ */

void wb_fit_params_default(wb_fit_params *params) {
  if (!params) return;
  memset(params, 0, sizeof *params);
  params->method = WB_FIT_LM;
  params->solver = WB_FIT_SOLVER_QR;
  params->lambda = 0.0;
  params->gamma2_min = -3.0;
  params->gamma2_max = 3.0;
  params->exponent_max = 100.0;
  params->gamma2_start = 0.5;
  params->mu0 = 1e-3;
  params->max_trials = 40;
  params->blas_threads = 0; /* OpenBLAS's setting is the caller's (fit.h) */
  params->coarse = 8;
}

const char *wb_fit_method_name(wb_fit_method method) {
  return method == WB_FIT_VARPRO ? "varpro" : method == WB_FIT_LM ? "lm" : NULL;
}

wb_status wb_fit_method_from_name(const char *name, wb_fit_method *method) {
  if (!name || !method) return WB_ERR_NULL;
  if (strcmp(name, "lm") == 0) *method = WB_FIT_LM;
  else if (strcmp(name, "varpro") == 0) *method = WB_FIT_VARPRO;
  else return WB_ERR_NOT_FOUND;
  return WB_OK;
}

const char *wb_fit_info_name(int info) {
  switch (info) {
  case WB_FIT_CONTINUE: return "continue";
  case WB_FIT_CONVERGED_X: return "xtol (step small)";
  case WB_FIT_CONVERGED_G: return "gtol (gradient orthogonal to the residual)";
  case WB_FIT_CONVERGED_F: return "ftol (cost reduction small)";
  case WB_FIT_CONVERGED_ZERO: return "zero cost";
  case WB_FIT_CONVERGED_STALL: return "stall (minimum to working precision)";
  default: return "unknown";
  }
}

/* ---- the solver object -------------------------------------------------------------- */

/* fit_lm_sum of the solver: the cost over the processes. */
static int cost_sum(double *v, void *user, wb_context *ctx) {
  return fit_reduce(user, v, 1, 0, ctx);
}

void wb_fit_free(wb_fit *w) {
  if (!w) return;
  fit_lm_free(w->lm);
  fit_varpro_free(w);
  free(w->state);
  free(w->free_idx);
  free(w->s);
  free(w->lnre);
  free(w->Lb);
  free(w->re_lo);
  free(w->re_hi);
  free(w->lnref);
  free(w->x);
  free(w->xc);
  free(w->prior);
  free(w->xw);
  free(w->f);
  free(w->d1);
  free(w->d2);
  free(w->G);
  free(w->F);
  free(w->Jbuf);
  free(w->rbuf);
  free(w->typ);
  free(w->xf_last);
  free(w);
}

wb_fit *wb_fit_alloc(const wb_fit_problem *p, const wb_fit_params *params, wb_context *ctx) {
  if (!p) {
    wb_fail(ctx, WB_ERR_NULL, "wb_fit_alloc: problem is NULL");
    return NULL;
  }
  wb_fit_params def;
  if (!params) {
    wb_fit_params_default(&def);
    params = &def;
  }
  if (!(params->lambda >= 0.0) || !isfinite(params->lambda) ||
      !(params->gamma2_min <= params->gamma2_max) || !(params->exponent_max > 0.0) ||
      !isfinite(params->gamma2_start) ||
      (params->method != WB_FIT_LM && params->method != WB_FIT_VARPRO) ||
      (params->solver != WB_FIT_SOLVER_QR && params->solver != WB_FIT_SOLVER_CHOLESKY) ||
      params->blas_threads < -1 || params->block_rows < 0 || params->coarse < 0 ||
      (params->block_rows > 0 && params->fd_jacobian) ||
      (params->reduce && (params->block_rows < 1 || params->rank < 0 ||
                          params->rank >= params->ranks))) {
    wb_fail(ctx, WB_ERR_DOMAIN, "wb_fit_alloc: bad parameters (lambda %g, gamma2 [%g, %g], "
                                "exponent_max %g, blas_threads %d, block_rows %d, rank %d of "
                                "%d: the block path takes the analytic Jacobian, a reduction "
                                "needs it)",
            params->lambda, params->gamma2_min, params->gamma2_max, params->exponent_max,
            params->blas_threads, params->block_rows, params->rank, params->ranks);
    return NULL;
  }
  if (p->n < 1) {
    wb_fail(ctx, WB_ERR_DOMAIN, "fit: the problem has no samples");
    return NULL;
  }
  wb_fit *w = calloc(1, sizeof *w);
  if (!w) {
    wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
    return NULL;
  }
  w->p = p;
  w->par = *params;
  w->par.fixed = NULL;
  w->par.prior = NULL;
  w->N = p->n;
  w->nb = p->nb;
  w->ngr = p->ngr;
  w->ng = p->ng;
  w->nx = p->nb + p->ng;
  w->sl = sqrt(params->lambda);
  w->B = params->block_rows;
  /* the block path holds the factors and forces of one block only */
  w->ldf = w->B > 0 ? w->B : p->n;
  const size_t N = (size_t)p->n, ngr1 = (size_t)(p->ngr > 0 ? p->ngr : 1), C = (size_t)p->cap;
  const size_t NG = (size_t)w->ldf * ngr1;
  w->state = calloc((size_t)w->nx, 1);
  w->free_idx = malloc(sizeof(int) * (size_t)w->nx);
  w->s = malloc(sizeof(double) * N);
  if (w->B == 0) w->lnre = malloc(sizeof(double) * N * ngr1);
  else w->Lb = malloc(sizeof(double) * (size_t)w->B);
  w->re_lo = malloc(sizeof(double) * (size_t)(p->ngr + 1));
  w->re_hi = malloc(sizeof(double) * (size_t)(p->ngr + 1));
  w->lnref = malloc(sizeof(double) * (size_t)(p->ngr + 1));
  w->x = calloc((size_t)w->nx, sizeof(double));
  w->xc = calloc((size_t)w->nx, sizeof(double));
  w->prior = calloc((size_t)w->nx, sizeof(double));
  w->xw = calloc((size_t)w->nx, sizeof(double));
  w->f = malloc(sizeof(double) * NG);
  w->d1 = malloc(sizeof(double) * NG);
  w->d2 = malloc(sizeof(double) * NG);
  w->G = malloc(sizeof(double) * NG);
  w->F = malloc(sizeof(double) * (size_t)w->ldf);
  if (!w->state || !w->free_idx || !w->s || !(w->lnre || w->Lb) || !w->re_lo || !w->re_hi || !w->lnref || !w->x || !w->xc ||
      !w->prior || !w->xw || !w->f || !w->d1 || !w->d2 || !w->G || !w->F)
    goto nomem;
  if (params->prior) {
    if (!wb_all_finite(params->prior, w->nx)) {
      wb_fail(ctx, WB_ERR_DOMAIN, "wb_fit_alloc: prior coefficient not finite");
      wb_fit_free(w);
      return NULL;
    }
    memcpy(w->prior, params->prior, sizeof(double) * (size_t)w->nx);
  }
  /* weights normalized to mean 1: s_i = √(w_i / N) with Σ w = N (the sums
   * over every process) */
  double tot[2] = {0.0, (double)N};
  for (size_t i = 0; i < N; i++) tot[0] += p->w[i];
  if (fit_reduce(w, tot, 2, 0, ctx) != 0) goto fail;
  const double sw = tot[0];
  w->Ntot = tot[1];
  if (!(sw > 0.0)) {
    wb_fail(ctx, WB_ERR_DOMAIN, "fit: every sample has weight 0");
    wb_fit_free(w);
    return NULL;
  }
  for (size_t i = 0; i < N; i++) w->s[i] = sqrt(p->w[i] / sw);
  /* per group: −(smallest Re), largest Re (maxima), Σ ln Re and the count
   * (sums); then per β whether a sample informs it (maxima) */
  const size_t nr = 4 * (size_t)p->ngr + (size_t)p->nb;
  double *red = malloc(sizeof(double) * (nr > 0 ? nr : 1));
  if (!red) goto nomem;
  double *ext = red, *sums = red + 2 * p->ngr, *has = red + 4 * p->ngr;
  for (int g = 0; g < p->ngr; g++) {
    double lo = HUGE_VAL, hi = 0.0, sl = 0.0;
    size_t cnt = 0;
    for (size_t i = 0; i < N; i++) {
      const double re = p->re[(size_t)g * C + i];
      if (w->lnre) w->lnre[(size_t)g * N + i] = re > 0.0 ? log(re) : -HUGE_VAL;
      if (re > 0.0 && w->s[i] > 0.0) {
        lo = fmin(lo, re);
        hi = fmax(hi, re);
        sl += log(re);
        cnt++;
      }
    }
    ext[2 * g] = -lo;
    ext[2 * g + 1] = hi;
    sums[2 * g] = sl;
    sums[2 * g + 1] = (double)cnt;
  }
  for (int j = 0; j < p->nb; j++) {
    int data = 0;
    const double *phi = p->phi + (size_t)j * C;
    for (size_t i = 0; i < N && !data; i++) data = phi[i] != 0.0 && w->s[i] > 0.0;
    has[j] = data;
  }
  int rrc = fit_reduce(w, ext, 2 * (size_t)p->ngr, 1, ctx);
  if (rrc == 0) rrc = fit_reduce(w, sums, 2 * (size_t)p->ngr + (size_t)p->nb, 0, ctx);
  if (rrc != 0) {
    free(red);
    goto fail;
  }
  for (int g = 0; g < p->ngr; g++) {
    const double hi = ext[2 * g + 1], cnt = sums[2 * g + 1];
    w->re_lo[g] = hi > 0.0 ? -ext[2 * g] : 0.0;
    w->re_hi[g] = hi;
    w->lnref[g] = cnt > 0.0 ? sums[2 * g] / cnt : 0.0; /* Re_ref: the geometric mean */
  }
  /* which coefficients are fitted */
  int group_has[64] = {0};
  int *gh = p->ngr <= 64 ? group_has : calloc((size_t)p->ngr, sizeof(int));
  if (!gh) {
    free(red);
    goto nomem;
  }
  for (int j = 0; j < p->nb; j++) {
    if (!p->beta_enabled[j] || !(has[j] > 0.0)) w->state[j] = FIT_EXCLUDED;
    else w->state[j] = params->fixed && params->fixed[j] ? FIT_FIXED : FIT_FREE;
    if (w->state[j] != FIT_EXCLUDED && p->beta_group[j] >= 0) gh[p->beta_group[j]] = 1;
  }
  for (int g = 0; g < p->ngr; g++)
    for (int c = 0; c < 2; c++) {
      const int k = p->nb + 2 * g + c;
      w->state[k] = !gh[g] ? FIT_EXCLUDED
                           : params->fixed && params->fixed[k] ? FIT_FIXED : FIT_FREE;
    }
  if (gh != group_has) free(gh);
  free(red);
  for (int k = 0; k < w->nx; k++)
    if (w->state[k] == FIT_FREE) {
      w->free_idx[w->nfree++] = k;
      if (k < p->nb) w->nbf++;
      else w->ngf++;
    }
  if (w->nfree == 0) {
    wb_fail(ctx, WB_ERR_DOMAIN, "fit: no coefficient to fit (all fixed, off or without data)");
    wb_fit_free(w);
    return NULL;
  }
  /* the ridge's penalty rows: rank 0's */
  w->m = w->N + (w->par.rank == 0 ? w->nfree : 0);
  /* the block path holds no m × nfree Jacobian: Jbuf is scratch of nfree */
  w->Jbuf = malloc(sizeof(double) * (w->B > 0 ? 1 : (size_t)w->m) * (size_t)w->nfree);
  w->rbuf = malloc(sizeof(double) * (size_t)w->m);
  w->typ = malloc(sizeof(double) * (size_t)w->nfree);
  w->xf_last = malloc(sizeof(double) * (size_t)w->nfree);
  if (!w->Jbuf || !w->rbuf || !w->typ || !w->xf_last) goto nomem;
  if (params->method == WB_FIT_LM && w->B > 0) {
    /* a block of J and the QR of [J r] over the blocks (fit_full_rf) */
    w->Jb = malloc(sizeof(double) * (size_t)w->B * (size_t)w->nfree);
    if (!w->Jb) goto nomem;
    if (fit_tsqr_alloc(&w->tsqr, w->nfree + 1, w->B, ctx) != WB_OK) goto fail;
    w->lm = fit_lm_alloc_r(w->m, w->nfree, fit_full_f, fit_full_rf, fit_full_bounds, w,
                           params->mu0, params->max_trials, ctx);
    if (!w->lm) goto fail;
  } else if (params->method == WB_FIT_LM) {
    w->lm = fit_lm_alloc(w->m, w->nfree, params->solver, fit_full_f,
                         params->fd_jacobian ? NULL : fit_full_df, fit_full_bounds, w, params->mu0,
                         params->max_trials, ctx);
    if (!w->lm) {
      wb_fit_free(w);
      return NULL;
    }
  } else {
    if (fit_varpro_alloc(w, ctx) != WB_OK) {
      wb_fit_free(w);
      return NULL;
    }
    if (w->ngf > 0) {
      /* the reduced problem's damped normal equations (fit_varpro.c) */
      w->lm = w->B > 0 ? fit_lm_alloc_normal(w->m, w->ngf, fit_varpro_f, fit_varpro_nf,
                                             fit_varpro_bounds, w, params->mu0,
                                             params->max_trials, ctx)
                       : fit_lm_alloc(w->m, w->ngf, WB_FIT_SOLVER_CHOLESKY, fit_varpro_f,
                                      params->fd_jacobian ? NULL : fit_varpro_df,
                                      fit_varpro_bounds, w, params->mu0, params->max_trials,
                                      ctx);
      if (!w->lm) {
        wb_fit_free(w);
        return NULL;
      }
    }
  }
  if (w->lm && w->par.reduce) fit_lm_set_sum(w->lm, cost_sum);
  return w;
nomem:
  wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory for %d samples", p->n);
fail:
  wb_fit_free(w);
  return NULL;
}

double wb_fit_memory_bytes(const wb_fit_problem *p, const wb_fit_params *params) {
  if (!p) return 0.0;
  wb_fit_params def;
  if (!params) {
    wb_fit_params_default(&def);
    params = &def;
  }
  /* the sizes of wb_fit_alloc, fit_varpro_alloc and fit_lm_alloc with
   * every coefficient free: nf columns, nbf of them β, ngf γ */
  const double N = p->n, nf = p->nb + p->ng, nbf = p->nb, ngf = p->ng, ngr = p->ngr;
  const double B = params->block_rows, m = N + nf, ld = B > 0 ? B : N;
  const int lm = params->method == WB_FIT_LM;
  double v = N + (B > 0 ? B : N * ngr) + 5 * ld * ngr + m; /* s, ln Re, f d1 d2 G F, r */
  v += B > 0 ? nf : m * nf; /* Jbuf */
  const double p_lm = lm ? nf : ngf; /* the engine's parameters */
  v += 2 * m + (B > 0 ? 0.0 : m * p_lm + m); /* r, rt; J, qtr */
  if (B > 0) {
    const double q = (lm ? nf : nbf) + 1; /* the TSQR of [J r] or [A b] */
    v += B * nf + (q + B) * q + q;        /* Jb, the TSQR's S */
    if (!lm) v += B * nbf + B;            /* Ab, bb */
  } else if (!lm) {
    v += (N + nbf) * nbf + (N + nbf); /* A, bA */
  }
  return 8.0 * v;
}

/* The engine's point → w->x (for VarPro β = β*(γ), re-solved unless the
 * last solve was at this γ). */
static wb_status sync_x(wb_fit *w, wb_context *ctx) {
  const double *xe = w->lm ? fit_lm_x(w->lm) : NULL;
  if (w->par.method == WB_FIT_LM) {
    fit_engine_unpack(w, xe, 0, w->nfree);
    memcpy(w->x, w->xw, sizeof(double) * (size_t)w->nx);
    return WB_OK;
  }
  if (fit_varpro_cached(w, xe)) {
    memcpy(w->x, w->cache_x, sizeof(double) * (size_t)w->nx);
    return WB_OK;
  }
  fit_engine_unpack(w, xe, w->nbf, w->ngf);
  int rc = fit_varpro_solve_beta(w, xe, ctx);
  if (rc == FIT_SINGULAR) return fit_varpro_singular(w, ctx);
  if (rc < 0) return (wb_status)rc;
  memcpy(w->x, w->xw, sizeof(double) * (size_t)w->nx);
  return WB_OK;
}

static wb_status fit_init(wb_fit *w, const double *x0, wb_context *ctx) {
  const double *src = x0;
  if (!src) {
    memcpy(w->x, wb_model_beta(w->p->model), sizeof(double) * (size_t)w->nb);
    memcpy(w->x + w->nb, wb_model_gamma(w->p->model), sizeof(double) * (size_t)w->ng);
  } else
    memcpy(w->x, src, sizeof(double) * (size_t)w->nx);
  for (int k = 0; k < w->nx; k++)
    if (!isfinite(w->x[k])) return wb_fail(ctx, WB_ERR_NONFINITE, "fit: initial coefficient %d not finite", k);
  /* γ = (0, 0) is a stationary point of the cost: there exp(γ1 Re^0) = e^γ1
   * is a constant factor that the group's β absorb, and γ2 has no effect
   * while γ1 = 0 -- every γ derivative of the reduced (VarPro) cost vanishes
   * and plain LM starts in a flat, curved valley. A group with both γ free
   * and at (0, 0) therefore starts at γ2 = gamma2_start (default 0.5),
   * γ1 = 0.05 / Re_typ^γ2 (a factor within e^±0.05 at the data's
   * geometric-mean Re), the same point for both methods. */
  for (int g = 0; g < w->ngr; g++) {
    const int i1 = w->nb + 2 * g, i2 = i1 + 1;
    if (w->state[i1] != FIT_FREE || w->state[i2] != FIT_FREE || w->x[i1] != 0.0 ||
        w->x[i2] != 0.0)
      continue;
    const double g2 = fmin(fmax(w->par.gamma2_start, w->par.gamma2_min), w->par.gamma2_max);
    w->x[i2] = g2;
    w->x[i1] = 0.05 / exp(g2 * w->lnref[g]); /* lnref 0 without data: 0.05 */
  }
  fit_project_full(w, w->x);
  w->info = WB_FIT_CONTINUE;
  /* typical magnitudes for finite differences: γ1 of a group on the scale
   * 1/max Re^γ2 at the initial γ2, everything else 1 */
  for (int k = 0; k < w->nfree; k++) {
    const int idx = w->free_idx[k];
    w->typ[k] = 1.0;
    if (idx >= w->nb && (idx - w->nb) % 2 == 0) {
      const int g = (idx - w->nb) / 2;
      const double g2 = w->x[idx + 1];
      if (w->re_hi[g] > 0.0)
        w->typ[k] = 1.0 / fmax(1.0, fmax(pow(w->re_hi[g], g2), pow(w->re_lo[g], g2)));
    }
  }
  double *xe = w->rbuf; /* scratch for the engine's start vector */
  /* step bounds of the exponents: γ2 by STEP_G2, u by STEP_U per step */
  double *smax = w->Jbuf; /* scratch */
  for (int k = 0; k < w->nfree; k++) {
    const int idx = w->free_idx[k];
    smax[k] = idx < w->nb ? 0.0 : fit_is_gamma1(w, idx) ? (STEP_U) : (STEP_G2);
  }
  if (w->par.method == WB_FIT_LM) {
    fit_engine_pack(w, w->x, 0, w->nfree, xe); /* engine typical scales: all 1 */
    fit_lm_set_max_step(w->lm, smax);
  } else {
    if (!w->lm) { /* nothing nonlinear: one ridge solve */
      memcpy(w->xw, w->x, sizeof(double) * (size_t)w->nx);
      int rc = fit_varpro_solve_beta(w, NULL, ctx);
      if (rc == FIT_SINGULAR) return fit_varpro_singular(w, ctx);
      if (rc < 0) return (wb_status)rc;
      if (rc > 0)
        return wb_fail(ctx, WB_ERR_NONFINITE, "varpro: a Reynolds factor is not finite");
      memcpy(w->x, w->xw, sizeof(double) * (size_t)w->nx);
      /* its cost, kept (wb_fit_cost): the dense path's forces are x's */
      fit_residual(w, w->rbuf);
      w->cost = 0.0;
      for (int i = 0; i < w->m; i++) w->cost += w->rbuf[i] * w->rbuf[i];
      if (fit_reduce(w, &w->cost, 1, 0, ctx) != 0) return wb_context_status(ctx);
      w->info = WB_FIT_CONVERGED_X;
      return WB_OK;
    }
    fit_engine_pack(w, w->x, w->nbf, w->ngf, xe);
    fit_lm_set_max_step(w->lm, smax + w->nbf);
  }
  /* rounding level: a relative residual of 1000 ε (cost relative to the
   * weighted mean square of the targets) counts as an exact fit */
  double y2 = 0.0;
  for (int i = 0; i < w->N; i++) y2 += w->s[i] * w->s[i] * w->p->y[i] * w->p->y[i];
  if (fit_reduce(w, &y2, 1, 0, ctx) != 0) return wb_context_status(ctx);
  fit_lm_set_floor(w->lm, 1e6 * DBL_EPSILON * DBL_EPSILON * y2);
  if (w->par.method == WB_FIT_VARPRO) w->singular = 0;
  wb_status st = fit_lm_init(w->lm, xe, ctx);
  /* a singular subproblem at the start point (or at the difference
   * points around it) is the user's problem, not a rejected trial */
  if (st == WB_ERR_NONFINITE && w->par.method == WB_FIT_VARPRO && w->singular)
    st = fit_varpro_singular(w, ctx);
  if (st == WB_OK) st = sync_x(w, ctx);
  return st;
}

/* OpenBLAS threads of one call (fit.h blas_threads: 0 leaves them alone;
 * automatic is one thread, blas_threads.h), restored after the call. */
static int fit_blas_threads(const wb_fit *w) {
  return w->par.blas_threads < 0 ? 1 : w->par.blas_threads;
}

static wb_status init_threads(wb_fit *w, const double *x0, wb_context *ctx) {
  const int prev = wb_blas_threads_enter(fit_blas_threads(w));
  wb_status st = fit_init(w, x0, ctx);
  wb_blas_threads_leave(prev);
  return st;
}

wb_status wb_fit_init(wb_fit *w, const double *x0, wb_context *ctx) {
  if (!w) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_init: NULL fit");
  w->vco = 0;
  w->coarse_iter = 0;
  return init_threads(w, x0, ctx);
}

wb_status wb_fit_iterate(wb_fit *w, wb_context *ctx) {
  if (!w) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_iterate: NULL fit");
  if (!w->lm) return WB_OK; /* linear VarPro: solved by init */
  const int prev = wb_blas_threads_enter(fit_blas_threads(w));
  wb_status st = fit_lm_iterate(w->lm, ctx);
  if (st == WB_OK) st = sync_x(w, ctx);
  wb_blas_threads_leave(prev);
  return st;
}

wb_status wb_fit_test(const wb_fit *w, double xtol, double gtol, double ftol, int *info) {
  if (!w || !info) return WB_ERR_NULL;
  *info = w->lm ? fit_lm_test(w->lm, xtol, gtol, ftol) : w->info;
  return WB_OK;
}

/* Largest |x_k| of the free coefficients (β and u: the engine scales). */
static double free_scale(const wb_fit *w) {
  double big = 0.0;
  for (int k = 0; k < w->nfree; k++) {
    const int idx = w->free_idx[k];
    double v = w->x[idx];
    if (fit_is_gamma1(w, idx)) v *= exp(w->x[idx + 1] * w->lnref[(idx - w->nb) / 2]);
    big = fmax(big, fabs(v));
  }
  return big;
}

/* The failure after max_iter, saying which kind it is: coefficients running
 * away (diverging: the cost still falls because a product of coefficients
 * approaches a limit the factors cannot reach), a crawl along a valley at
 * a cost that no longer changes (a stall: the point is usable, the
 * optimum is not certified), or plain slow progress; and which γ sit on a
 * bound. The best point so far stays in the solver. */
static wb_status not_converged(const wb_fit *w, int max_iter, double x_scale0, wb_context *ctx) {
  const int window = max_iter >= 20 ? (max_iter / 5 < 100 ? max_iter / 5 : 100) : max_iter;
  const double dec = fit_lm_recent_decrease(w->lm, window);
  const double xs = free_scale(w);
  char bounds[256] = "";
  size_t len = 0;
  const int first = w->par.method == WB_FIT_LM ? 0 : w->nbf;
  const int count = w->par.method == WB_FIT_LM ? w->nfree : w->ngf;
  for (int k = 0; k < count && len + 40 < sizeof bounds; k++)
    if (fit_lm_active(w->lm, k)) {
      const int idx = w->free_idx[first + k];
      int n = snprintf(bounds + len, sizeof bounds - len, "%s%s", len ? ", " : "; at a bound: ",
                       wb_model_gamma_name(w->p->model, idx - w->nb));
      if (n > 0) len += (size_t)n;
    }
  const char *kind = "slow progress";
  if (xs > 1e6 * fmax(x_scale0, 1.0)) kind = "diverging: coefficients grow without bound";
  else if (isfinite(dec) && dec < 1e-9) kind = "stalled at this cost: the last iterations "
                                               "no longer lower it, but the gradient does not vanish";
  return wb_fail(ctx, WB_ERR_NOT_CONVERGED,
                 "fit (%s): not converged after %d iterations, %s (cost %.6g, relative "
                 "decrease %.3g over the last %d iterations, gradient cosine %.3g, largest "
                 "coefficient %.3g from %.3g%s)",
                 wb_fit_method_name(w->par.method), max_iter, kind, wb_fit_cost(w), dec, window,
                 wb_fit_gradient_cosine(w), xs, x_scale0, bounds);
}

int wb_fit_at_bound(const wb_fit *w, int k) {
  if (!w || !w->lm) return 0;
  /* the LM coordinates: every free coefficient (LM) or the free γ (VarPro) */
  const int first = w->par.method == WB_FIT_LM ? 0 : w->nbf;
  const int count = w->par.method == WB_FIT_LM ? w->nfree : w->ngf;
  for (int j = 0; j < count; j++)
    if (w->free_idx[first + j] == k) return fit_lm_active(w->lm, j);
  return 0;
}

/* The coarse stage of wb_fit_run (fit.h wb_fit_params.coarse): the same
 * fit on every coarse-th wingbeat label with samples of positive weight,
 * from x0, its point into w->xc. 1 when it ran (converged or stopped at
 * its cap); 0 when it does not apply or failed (the run goes on as
 * without it; the context cleared of the failure). */
static int coarse_stage(wb_fit *w, const double *x0, int max_iter, double xtol, double gtol,
                        double ftol, wb_context *ctx) {
  const wb_fit_problem *p = w->p;
  const int K = w->par.coarse, nwb = p->nwb;
  /* not under a reduction: each process would pick its own labels */
  if (K < 2 || w->par.reduce || w->par.method != WB_FIT_VARPRO || w->ngf == 0 ||
      nwb < K * WB_FIT_COARSE_MIN_WINGBEATS)
    return 0;
  unsigned char *flag = calloc((size_t)nwb + (size_t)w->nx, 1);
  if (!flag) return 0;
  unsigned char *fixed = flag + nwb;
  for (int i = 0; i < p->n; i++)
    if (p->w[i] > 0.0) flag[p->wb[i]] = 1;
  int present = 0, kept = 0;
  for (int k = 0; k < nwb; k++)
    if (flag[k]) {
      flag[k] = present++ % K == 0;
      kept += flag[k];
    }
  int ok = 0;
  if (kept >= WB_FIT_COARSE_MIN_WINGBEATS) {
    for (int k = 0; k < w->nx; k++) fixed[k] = w->state[k] == FIT_FIXED;
    wb_fit_params par = w->par;
    par.coarse = 0;
    par.fixed = fixed;
    par.prior = w->prior;
    wb_fit_problem *sp = wb_fit_problem_subset(p, flag, nwb, 1, ctx);
    wb_fit *c = sp ? wb_fit_alloc(sp, &par, ctx) : NULL;
    /* the stage only picks the basin: past it, it crawls along the
     * valley that the polish in v crosses in a few steps, so a coarse fit
     * stopped at its cap is a start all the same */
    const int cap = max_iter < WB_FIT_COARSE_MAX_ITERATIONS ? max_iter
                                                             : WB_FIT_COARSE_MAX_ITERATIONS;
    const wb_status st =
        c ? wb_fit_run(c, x0, cap, xtol, gtol, ftol, NULL, NULL, NULL, ctx) : WB_ERR_NOMEM;
    ok = st == WB_OK || st == WB_ERR_NOT_CONVERGED;
    wb_context_clear(ctx);
    if (ok) {
      memcpy(w->xc, c->x, sizeof(double) * (size_t)w->nx);
      w->coarse_iter = wb_fit_iterations(c);
    }
    wb_fit_free(c);
    wb_fit_problem_destroy(sp);
  }
  free(flag);
  return ok;
}

wb_status wb_fit_run(wb_fit *w, const double *x0, int max_iter, double xtol, double gtol,
                     double ftol, wb_fit_callback callback, void *user, int *info,
                     wb_context *ctx) {
  if (!w) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_run: NULL fit");
  if (xtol <= 0.0) xtol = 1e-10;
  if (gtol <= 0.0) gtol = 1e-10;
  if (ftol <= 0.0) ftol = 1e-14;
  int why = WB_FIT_CONTINUE;
  if (info) *info = why;
  w->vco = 0;
  w->coarse_iter = 0;
  /* coarse to fine: the polish from the coarse point carries v = u γ2 */
  if (coarse_stage(w, x0, max_iter, xtol, gtol, ftol, ctx)) {
    x0 = w->xc;
    w->vco = 1;
  }
  wb_status st = init_threads(w, x0, ctx);
  if (st != WB_OK) return st;
  const double x_scale0 = free_scale(w);
  if (callback && callback(w, user))
    return wb_fail(ctx, WB_ERR_NOT_CONVERGED, "fit: stopped by the callback");
  for (;;) {
    st = wb_fit_test(w, xtol, gtol, ftol, &why);
    if (st != WB_OK) return st;
    if (why != WB_FIT_CONTINUE) break;
    if (wb_fit_iterations(w) >= max_iter) return not_converged(w, max_iter, x_scale0, ctx);
    st = wb_fit_iterate(w, ctx);
    if (st != WB_OK) return st;
    if (callback && callback(w, user))
      return wb_fail(ctx, WB_ERR_NOT_CONVERGED, "fit: stopped by the callback");
  }
  if (info) *info = why;
  return WB_OK;
}

/* Start 0 is the default; then a steeper exponent, a still steeper one
 * and a flatter one (bench_fit from the literature start: at 300
 * wingbeats 0.5 and 0.25 reached basins above the one around the planted
 * coefficients, 1.0 and 1.5 reached that one; at 1,200, 0.5 and 1.0
 * likewise). */
const double WB_FIT_GAMMA2_STARTS[WB_FIT_MAX_STARTS] = {0.5, 1.0, 2.0, 0.25};

wb_fit *wb_fit_run_multistart(const wb_fit_problem *p, const wb_fit_params *params,
                              const double *x0, int starts, int max_iter, double xtol,
                              double gtol, double ftol, int *info, int *best,
                              double *costs, wb_context *ctx) {
  if (starts < 1 || starts > WB_FIT_MAX_STARTS) {
    wb_fail(ctx, WB_ERR_DOMAIN, "fit: %d starts (1..%d)", starts, WB_FIT_MAX_STARTS);
    return NULL;
  }
  wb_fit_params par;
  if (params) par = *params;
  else wb_fit_params_default(&par);
  wb_fit *kept = NULL;
  wb_status last = WB_OK;
  char why[512] = "";
  for (int k = 0; k < starts; k++) {
    if (costs) costs[k] = NAN;
    par.gamma2_start = WB_FIT_GAMMA2_STARTS[k];
    wb_fit *w = wb_fit_alloc(p, &par, ctx);
    if (!w) { /* the problem or the parameters: the same for every start */
      wb_fit_free(kept);
      return NULL;
    }
    int inf = 0;
    wb_status st = wb_fit_run(w, x0, max_iter, xtol, gtol, ftol, NULL, NULL, &inf, ctx);
    if (st != WB_OK) {
      last = st;
      snprintf(why, sizeof why, "%s", wb_context_message(ctx));
      wb_context_clear(ctx);
      wb_fit_free(w);
      continue;
    }
    const double c = wb_fit_cost(w);
    if (costs) costs[k] = c;
    if (!kept || c < wb_fit_cost(kept)) {
      wb_fit_free(kept);
      kept = w;
      if (info) *info = inf;
      if (best) *best = k;
    } else {
      wb_fit_free(w);
    }
  }
  if (!kept) wb_fail(ctx, last, "%s", why);
  return kept;
}

const double *wb_fit_x(const wb_fit *w) { return w ? w->x : NULL; }

double wb_fit_cost(const wb_fit *w) {
  if (!w) return NAN;
  return w->lm ? fit_lm_cost(w->lm) : w->cost; /* linear VarPro: init's */
}

double wb_fit_mse(const wb_fit *w) {
  if (!w) return NAN;
  wb_fit *mw = (wb_fit *)w;
  memcpy(mw->xw, w->x, sizeof(double) * (size_t)w->nx);
  double c = fit_sse(mw);
  return fit_reduce(w, &c, 1, 0, NULL) == 0 ? c : NAN;
}

int wb_fit_iterations(const wb_fit *w) { return w && w->lm ? fit_lm_iterations(w->lm) : 0; }
int wb_fit_coarse_iterations(const wb_fit *w) { return w ? w->coarse_iter : 0; }

int wb_fit_evaluations(const wb_fit *w, int *jacobians) {
  if (jacobians) *jacobians = w && w->lm ? fit_lm_jevals(w->lm) : 0;
  return w && w->lm ? fit_lm_fevals(w->lm) : 1;
}

double wb_fit_damping(const wb_fit *w) { return w && w->lm ? fit_lm_mu(w->lm) : 0.0; }
double wb_fit_gradient_cosine(const wb_fit *w) { return w && w->lm ? fit_lm_gcos(w->lm) : 0.0; }
int wb_fit_free_count(const wb_fit *w) { return w ? w->nfree : 0; }

int wb_fit_status_of(const wb_fit *w, int k) {
  return w && k >= 0 && k < w->nx ? (int)w->state[k] : 0;
}

int wb_fit_residual_count(const wb_fit *w) { return w ? w->m : 0; }
