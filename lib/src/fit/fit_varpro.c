/* Variable projection for the QSM fit (Golub & Pereyra 1973; Jacobian of
 * Kaufman 1975). F is linear in β for fixed γ (paper App. B/D), so
 *     β*(γ) = argmin_β ‖√(w/N)(A(γ)β − y_fix)‖² + λ‖β‖²,
 * A_ij = φ_ij f_g(j)(Re_i; γ), y_fix the target minus the held β's part,
 * is a least-squares solve on the stacked [√(w/N) A; √λ I] (columns
 * scaled to unit norm, so that features of different magnitude do not
 * spoil the condition estimate). It goes through the Gram matrix (dsyrk,
 * Cholesky) when that is well conditioned, and through Householder QR
 * otherwise (tall_qr.h): the normal equations square the condition number,
 * and at reciprocal condition ≥ GRAM_RCOND_MIN of the Gram the relative
 * error of β* stays below about 1e-8, while at 120,035 × 35 the Gram and
 * its Cholesky factor took 9-14 ms against 26 ms for dgeqr, and the
 * projection of 18 columns by dgemm 8-14 ms against 26 ms for dgemqr (one
 * OpenBLAS thread). The outer LM runs on the free γ with the residual
 * r(β*(γ), γ) -- the same vector as the plain formulation's, so the cost is
 * the same -- and Kaufman's Jacobian (I − Q₁Q₁ᵀ) ∂r/∂γ on the first N + nβ
 * rows (the γ penalty rows untouched). Its gradient Jᵀr equals the exact
 * gradient of the reduced cost, because Q₁ᵀ r = 0 at β*. The outer LM
 * solves its damped normal equations (fit_lm.c, Cholesky solver): the
 * reduced Jacobian has only the free γ as columns, its Gram by dsyrk costs
 * half of its QR, and on bench_fit (120,000 × 18) and the planted tests
 * both solvers took the same iterations to the same cost (printed to 10
 * digits), 96 against 114 ms an iteration in one noisy run.
 *
 * Block path (wb_fit_params.block_rows = B > 0): A, bA and the Jacobian are
 * never held whole, nor the Reynolds factors and forces: each block's are
 * formed with it (fit_factors_rows; bench_fit at 75,000 samples: 116 ms
 * an iteration against 72-76 ms dense, the fit's memory a block's). The Gram AᵀA and Aᵀb are summed over blocks of B rows
 * (solve_blocks), Kaufman's Jacobian in two passes (fit_varpro_nf): first
 * Aᵀ∂r/∂γ summed over the blocks, giving X = (AᵀA)⁻¹Aᵀ∂r/∂γ; then each
 * block's rows ∂r/∂γ − A X formed anew and summed into the outer LM's JᵀJ
 * and Jᵀr (fit_lm_alloc_normal). The same quantities as the dense Gram
 * path's, in another order of summation; an ill-conditioned Gram turns to
 * the QR of [A b] block by block (solve_blocks_qr), whose R then stands in
 * for the Gram's Cholesky factor in the projection. Over
 * processes (wb_fit_params.reduce) each sum, and the flag of a factor
 * that is not finite, is reduced before it is used, so that every process
 * takes the same decisions and steps. */
#include <cblas.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit/fit_impl.h"
#include "numerics/tall_qr.h"

/* Smallest reciprocal condition (1-norm estimate) of the scaled Gram AᵀA
 * for the normal equations; below it the solve is by QR. */
#define GRAM_RCOND_MIN 1e-8

wb_status fit_varpro_alloc(wb_fit *w, wb_context *ctx) {
  const int nbf = w->nbf, ngf = w->ngf;
  w->mA = w->N + (w->m > w->N ? nbf : 0); /* the penalty rows with m's */
  const size_t mA = (size_t)w->mA, nb1 = (size_t)(nbf > 0 ? nbf : 1);
  const size_t ng1 = (size_t)(ngf > 0 ? ngf : 1);
  if (w->B > 0) { /* block path: a block of A, b and the Jacobian */
    const size_t B = (size_t)w->B, nc = (size_t)(w->nfree > ngf ? w->nfree : ngf);
    w->Ab = malloc(sizeof(double) * B * nb1);
    w->bb = malloc(sizeof(double) * B);
    w->Jb = malloc(sizeof(double) * B * (nc > 0 ? nc : 1));
    w->T = malloc(sizeof(double) * nb1 * ng1);
    w->A = malloc(sizeof(double)); /* not held */
    w->bA = malloc(sizeof(double) * nb1);
    if (!w->Ab || !w->bb || !w->Jb || !w->T)
      return wb_fail(ctx, WB_ERR_NOMEM, "varpro: out of memory for blocks of %d rows", w->B);
    /* the QR fallback's [R; block] of [A_s b] */
    wb_status st = fit_tsqr_alloc(&w->tsqr, nbf + 1, w->B, ctx);
    if (st != WB_OK) return st;
  } else {
    w->A = malloc(sizeof(double) * mA * nb1);
    w->bA = malloc(sizeof(double) * mA);
  }
  w->cs = malloc(sizeof(double) * nb1);
  w->trw = malloc(sizeof(double) * 3 * nb1);
  w->iw = malloc(sizeof(lapack_int) * nb1);
  w->H = calloc(nb1 * nb1, sizeof(double)); /* the lower triangle stays 0 (summed whole) */
  w->X = malloc(sizeof(double) * nb1 * ng1);
  w->cache_g = malloc(sizeof(double) * ng1);
  w->cache_x = malloc(sizeof(double) * (size_t)w->nx);
  if (!w->A || !w->cs || !w->bA || !w->trw || !w->iw || !w->H || !w->X || !w->cache_g ||
      !w->cache_x)
    return wb_fail(ctx, WB_ERR_NOMEM, "varpro: out of memory for %d x %d", w->mA, nbf);
  if (nbf > 0 && w->B == 0) {
    w->qrA = tall_qr_alloc(w->mA, nbf, (int)ng1);
    if (!w->qrA) return wb_fail(ctx, WB_ERR_NUMERIC, "varpro: LAPACK workspace query failed");
  }
  w->cache_valid = 0;
  return WB_OK;
}

void fit_varpro_free(wb_fit *w) {
  free(w->A);
  free(w->cs);
  free(w->bA);
  free(w->trw);
  free(w->iw);
  free(w->H);
  free(w->X);
  free(w->cache_g);
  free(w->cache_x);
  tall_qr_free(w->qrA);
  free(w->Ab);
  free(w->bb);
  free(w->Jb);
  free(w->T);
  fit_tsqr_free(&w->tsqr);
  w->Ab = w->bb = w->Jb = w->T = NULL;
  w->A = w->cs = w->bA = w->trw = w->H = w->X = w->cache_g = w->cache_x = NULL;
  w->qrA = NULL;
  w->iw = NULL;
}

/* The Gram AᵀA of the unscaled A, scaled to unit diagonal in place: the
 * column norms (w->cs) come from its diagonal, sparing a norm and a
 * scaling pass over A. 1 when a column is not finite. */
static int scale_gram(wb_fit *w);

static int scaled_gram(wb_fit *w) {
  const int nbf = w->nbf, mA = w->mA;
  cblas_dsyrk(CblasColMajor, CblasUpper, CblasTrans, nbf, mA, 1.0, w->A, mA, 0.0, w->H, nbf);
  return scale_gram(w);
}

/* w->H (AᵀA, upper) scaled to unit diagonal, w->cs its column norms. */
static int scale_gram(wb_fit *w) {
  const int nbf = w->nbf;
  double *H = w->H, *cs = w->cs;
  for (int k = 0; k < nbf; k++) {
    const double d = H[(size_t)k * nbf + k];
    if (!isfinite(d)) return 1;
    cs[k] = d > 0.0 ? sqrt(d) : 1.0;
  }
  for (int c = 0; c < nbf; c++)
    for (int r = 0; r <= c; r++) H[(size_t)c * nbf + r] /= cs[r] * cs[c];
  return 0;
}

/* The normal equations of the scaled A (D = diag(cs), A_s = A D⁻¹):
 * (A_sᵀA_s) z = D⁻¹ Aᵀ bA. 1 when the scaled Gram is too ill-conditioned
 * (or not positive definite), else 0 with z in bA[0..nbf) and the
 * Cholesky factor in w->H. */
static int solve_gram(wb_fit *w, const double *atb) {
  const int nbf = w->nbf, mA = w->mA;
  /* 1-norm of the symmetric H from its upper triangle */
  const double anorm = LAPACKE_dlansy_work(LAPACK_COL_MAJOR, '1', 'U', nbf, w->H, nbf, w->trw);
  double rcond = 0.0;
  lapack_int info = LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'U', nbf, w->H, nbf);
  if (info == 0)
    info = LAPACKE_dpocon_work(LAPACK_COL_MAJOR, 'U', nbf, w->H, nbf, anorm, &rcond, w->trw,
                               w->iw);
  if (info != 0 || !(rcond >= GRAM_RCOND_MIN)) return 1;
  double *z = w->trw; /* D⁻¹ Aᵀ bA, then the solution */
  if (atb) memcpy(z, atb, sizeof(double) * (size_t)nbf); /* block path: Aᵀb given */
  else cblas_dgemv(CblasColMajor, CblasTrans, mA, nbf, 1.0, w->A, mA, w->bA, 1, 0.0, z, 1);
  for (int k = 0; k < nbf; k++) z[k] /= w->cs[k];
  if (LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'U', nbf, 1, w->H, nbf, z, nbf) != 0) return 1;
  memcpy(w->bA, z, sizeof(double) * (size_t)nbf);
  return 0;
}

/* The same by QR of A_s (A scaled in place); 0, FIT_SINGULAR
 * (w->sing_rcond set) or a negative status. */
static int solve_qr(wb_fit *w, wb_context *ctx) {
  const int nbf = w->nbf, mA = w->mA;
  for (int k = 0; k < nbf; k++) cblas_dscal(mA, 1.0 / w->cs[k], w->A + (size_t)k * mA, 1);
  lapack_int info = tall_qr_factor(w->qrA, w->A);
  double rcond = 0.0;
  if (info == 0)
    info = LAPACKE_dtrcon_work(LAPACK_COL_MAJOR, '1', 'U', 'N', nbf, w->A, mA, &rcond, w->trw,
                               w->iw);
  if (info != 0 || !(rcond > 1e-14)) {
    /* near singular at this γ: not an error by itself -- at a trial
     * point the engine rejects it and raises the damping */
    w->singular = 1;
    w->sing_rcond = rcond;
    return FIT_SINGULAR;
  }
  info = tall_qr_apply(w->qrA, 'T', w->A, 1, w->bA, mA);
  if (info == 0)
    info = LAPACKE_dtrtrs_work(LAPACK_COL_MAJOR, 'U', 'N', 'N', nbf, 1, w->A, mA, w->bA, mA);
  if (info != 0) return wb_fail(ctx, WB_ERR_NUMERIC, "varpro: QR solve failed (info %d)", (int)info);
  return 0;
}

/* ---- the block path: rows [i0, i0 + n) of A, b and ∂r/∂γ ---------------------- */

/* Rows [i0, i0 + n) of A (mA rows: the free β's LM-form Jacobian columns,
 * zero below them) into Ab (ld n), at the factors of these rows. */
static void block_A(const wb_fit *w, int i0, int n, double *Ab) {
  for (int k = 0; k < w->nbf; k++) fit_jacobian_rows(w, &k, 1, i0, n, Ab + (size_t)k * n);
}

/* Rows [i0, i0 + n) of b (mA rows): s (y − F_held) (held: F holds the
 * held β's forces of these rows), then √λ x_p. */
static void block_b(const wb_fit *w, int i0, int n, int held, double *bb) {
  const int N = w->N, e = i0 + n, ed = e < N ? e : N;
  const double *y = w->p->y;
  for (int i = i0; i < ed; i++) bb[i - i0] = w->s[i] * (held ? y[i] - w->F[i - i0] : y[i]);
  for (int i = i0 > N ? i0 : N; i < e; i++)
    bb[i - i0] = i < w->mA ? w->sl * w->prior[w->free_idx[i - N]] : 0.0;
}

/* Rows [i0, i0 + n) of the γ columns in engine form (ld n). */
static void block_Jg(wb_fit *w, int i0, int n, double *Jb) {
  const int nbf = w->nbf, ngf = w->ngf;
  for (int c = 0; c < ngf; c++) {
    const int k = nbf + c;
    fit_jacobian_rows(w, &k, 1, i0, n, Jb + (size_t)c * n);
  }
  fit_engine_jacobian(w, Jb, (size_t)n, nbf, ngf);
}

/* β* when the Gram is too ill-conditioned for the normal equations: the
 * QR of [A_s b] over the blocks, each stacked under the R so far (over
 * processes the R's stacked again, fit_stack_r), then R z = (Qᵀb)[0..nbf)
 * into bA. R takes the Cholesky factor's place in w->H (RᵀR = A_sᵀA_s) for
 * the Jacobian's projection. 0, FIT_SINGULAR (as solve_qr) or a negative
 * status. */
static int solve_blocks_qr(wb_fit *w, int held, wb_context *ctx) {
  const int nbf = w->nbf, q = nbf + 1, mA = w->mA, B = w->B, ld = q + B;
  double *S = w->tsqr.S, *St = NULL, *R = S, rcond = 0.0;
  int ldr = ld;
  lapack_int info = 0;
  fit_tsqr_clear(&w->tsqr);
  for (int i0 = 0; i0 < mA && info == 0; i0 += B) {
    const int n = mA - i0 < B ? mA - i0 : B, nd = fit_block_data_rows(w, i0, n);
    fit_factors_rows(w, i0, nd);
    if (held) fit_forces_rows(w, i0, nd);
    block_A(w, i0, n, w->Ab);
    block_b(w, i0, n, held, w->bb);
    for (int c = 0; c < q; c++) {
      double *col = S + (size_t)c * ld;
      const double *src = c < nbf ? w->Ab + (size_t)c * n : w->bb;
      const double sc = c < nbf ? 1.0 / w->cs[c] : 1.0;
      for (int i = 0; i < n; i++) col[q + i] = src[i] * sc;
    }
    info = fit_tsqr_step(&w->tsqr, n);
  }
  if (w->par.reduce) {
    info = fit_stack_r(w, q, S, ld, info, &St, &ldr, ctx);
    if (!St) return wb_context_status(ctx);
    R = St;
  }
  if (info == 0)
    info = LAPACKE_dtrcon_work(LAPACK_COL_MAJOR, '1', 'U', 'N', nbf, R, ldr, &rcond, w->trw,
                               w->iw);
  if (info != 0 || !(rcond > 1e-14)) {
    free(St);
    w->singular = 1;
    w->sing_rcond = rcond;
    return FIT_SINGULAR;
  }
  for (int k = 0; k < nbf; k++) w->bA[k] = R[(size_t)nbf * ldr + k];
  info = LAPACKE_dtrtrs_work(LAPACK_COL_MAJOR, 'U', 'N', 'N', nbf, 1, R, ldr, w->bA, nbf);
  for (int c = 0; c < nbf; c++)
    for (int r = 0; r <= c; r++) w->H[(size_t)c * nbf + r] = R[(size_t)c * ldr + r];
  free(St);
  if (info != 0) return wb_fail(ctx, WB_ERR_NUMERIC, "varpro: QR solve failed (info %d)", (int)info);
  w->gram = 0;
  return 0;
}

/* β* by the Gram AᵀA and Aᵀb summed over blocks of rows: z = bA[0..nbf)
 * and the Cholesky factor in w->H, as solve_gram; each block's factors
 * (and with held β their forces) formed first; an ill-conditioned Gram
 * goes to solve_blocks_qr. 0, 1 (a factor or a sum not finite),
 * FIT_SINGULAR or a negative status. */
static int solve_blocks(wb_fit *w, int held, wb_context *ctx) {
  const int nbf = w->nbf, mA = w->mA, B = w->B;
  double *z = w->T; /* Aᵀb: T is free until the Jacobian call */
  double bad = 0.0; /* a factor not finite on any process */
  for (int i0 = 0; i0 < mA; i0 += B) {
    const int n = mA - i0 < B ? mA - i0 : B, nd = fit_block_data_rows(w, i0, n);
    const double beta = i0 == 0 ? 0.0 : 1.0;
    fit_factors_rows(w, i0, nd);
    for (size_t k = 0; k < (size_t)w->ngr && bad == 0.0; k++)
      for (int i = 0; i < nd; i++) bad += !isfinite(w->f[k * (size_t)B + (size_t)i]);
    if (held) fit_forces_rows(w, i0, nd);
    block_A(w, i0, n, w->Ab);
    block_b(w, i0, n, held, w->bb);
    cblas_dsyrk(CblasColMajor, CblasUpper, CblasTrans, nbf, n, 1.0, w->Ab, n, beta, w->H, nbf);
    cblas_dgemv(CblasColMajor, CblasTrans, n, nbf, 1.0, w->Ab, n, w->bb, 1, beta, z, 1);
  }
  int rc = fit_reduce(w, &bad, 1, 1, ctx);
  if (rc != 0) return rc;
  if (bad != 0.0) return 1;
  rc = fit_reduce(w, w->H, (size_t)nbf * nbf, 0, ctx);
  if (rc == 0) rc = fit_reduce(w, z, (size_t)nbf, 0, ctx);
  if (rc != 0) return rc;
  if (scale_gram(w) != 0) return 1;
  for (int k = 0; k < nbf; k++)
    if (!isfinite(z[k])) return 1;
  if (solve_gram(w, z) != 0) return solve_blocks_qr(w, held, ctx);
  w->gram = 1;
  return 0;
}

int fit_varpro_solve_beta(wb_fit *w, const double *xe, wb_context *ctx) {
  const int N = w->N, nbf = w->nbf, mA = w->mA;
  const wb_fit_problem *p = w->p;
  const size_t C = (size_t)p->cap;
  w->singular = 0;
  w->cache_valid = 0;
  int rc = 0;
  if (w->B > 0) { /* the factors block by block (solve_blocks, fit_residual) */
    w->fresh = 0;
  } else {
    fit_factors(w);
    for (size_t k = 0; k < (size_t)N * w->ngr; k++)
      if (!isfinite(w->f[k])) return 1;
  }
  if (nbf > 0 && w->B > 0) {
    int held = 0;
    for (int k = 0; k < nbf; k++) w->xw[w->free_idx[k]] = 0.0;
    for (int j = 0; j < w->nb; j++) held |= w->state[j] == FIT_FIXED && w->xw[j] != 0.0;
    rc = solve_blocks(w, held, ctx);
    if (rc != 0) return rc;
    for (int k = 0; k < nbf; k++) w->xw[w->free_idx[k]] = w->bA[k] / w->cs[k];
  } else if (nbf > 0) {
    /* the held coefficients' part of F: forces with the free β at 0 (none
     * without held β: excluded β have no term or no data) */
    int held = 0;
    for (int k = 0; k < nbf; k++) w->xw[w->free_idx[k]] = 0.0;
    for (int j = 0; j < w->nb; j++) held |= w->state[j] == FIT_FIXED && w->xw[j] != 0.0;
    if (held) {
      fit_forces(w);
      for (int i = 0; i < N; i++) w->bA[i] = w->s[i] * (p->y[i] - w->F[i]);
    } else
      for (int i = 0; i < N; i++) w->bA[i] = w->s[i] * p->y[i];
    for (int k = 0; k < nbf; k++) w->bA[N + k] = w->sl * w->prior[w->free_idx[k]];
    for (int k = 0; k < nbf; k++) {
      const int j = w->free_idx[k], g = p->beta_group[j];
      const double *phi = p->phi + (size_t)j * C;
      double *col = w->A + (size_t)k * mA;
      if (g < 0)
        for (int i = 0; i < N; i++) col[i] = w->s[i] * phi[i];
      else {
        const double *f = w->f + (size_t)g * N;
        for (int i = 0; i < N; i++) col[i] = w->s[i] * phi[i] * f[i];
      }
      for (int i = N; i < mA; i++) col[i] = 0.0;
      col[N + k] = w->sl;
    }
    if (scaled_gram(w) != 0) return 1;
    w->gram = solve_gram(w, NULL) == 0;
    if (!w->gram) {
      /* bA was only read by the Gram attempt */
      rc = solve_qr(w, ctx);
      if (rc != 0) return rc;
    }
    for (int k = 0; k < nbf; k++) w->xw[w->free_idx[k]] = w->bA[k] / w->cs[k];
  }
  if (w->B == 0) fit_forces(w);
  /* the cache key is the engine point the solve was asked for (xe), so
   * that the Jacobian call at the same point finds it bit for bit */
  if (xe) memcpy(w->cache_g, xe, sizeof(double) * (size_t)w->ngf);
  else fit_engine_pack(w, w->xw, nbf, w->ngf, w->cache_g);
  memcpy(w->cache_x, w->xw, sizeof(double) * (size_t)w->nx);
  w->cache_valid = 1;
  w->fresh = 1;
  return 0;
}

wb_status fit_varpro_singular(const wb_fit *w, wb_context *ctx) {
  return wb_fail(ctx, WB_ERR_NUMERIC,
                 "varpro: the linear subproblem is singular (reciprocal condition %.3g); "
                 "give lambda > 0 or fix coefficients without information",
                 w->sing_rcond);
}

int fit_varpro_cached(const wb_fit *w, const double *x) {
  int same = w->cache_valid;
  for (int k = 0; k < w->ngf && same; k++) same = w->cache_g[k] == x[k];
  return same;
}

static void varpro_unpack(wb_fit *w, const double *x) {
  fit_engine_unpack(w, x, w->nbf, w->ngf);
}

/* The reduced problem's bounds: those of the free γ (fit_engine_bounds). */
void fit_varpro_bounds(const double *x, double *lo, double *hi, void *user) {
  const wb_fit *w = user;
  fit_engine_bounds(w, x, w->nbf, w->ngf, lo, hi);
}

int fit_varpro_f(const double *x, double *r, void *user, wb_context *ctx) {
  wb_fit *w = user;
  varpro_unpack(w, x);
  int rc = fit_varpro_solve_beta(w, x, ctx);
  if (rc == FIT_SINGULAR) return 1; /* reject the trial point */
  if (rc != 0) return rc;
  return fit_residual(w, r);
}

int fit_varpro_df(const double *x, const double *r, double *J, void *user, wb_context *ctx) {
  (void)r;
  wb_fit *w = user;
  const int nbf = w->nbf, ngf = w->ngf, m = w->m, mA = w->mA;
  if (!fit_varpro_cached(w, x)) {
    int rc = fit_varpro_f(x, w->rbuf, user, ctx);
    if (rc != 0) return rc;
  } else if (!w->fresh) { /* restore (β*, γ) and the forces of the cached solve */
    memcpy(w->xw, w->cache_x, sizeof(double) * (size_t)w->nx);
    fit_factors(w);
    fit_forces(w);
    w->fresh = 1;
  }
  /* xw holds (β*, γ) and F, G at it */
  for (int c = 0; c < ngf; c++) {
    int k = nbf + c;
    fit_jacobian_columns(w, &k, 1, J + (size_t)c * m);
  }
  fit_engine_jacobian(w, J, (size_t)m, nbf, ngf);
  if (nbf == 0) return 0;
  /* Kaufman: J ← (I − Q₁Q₁ᵀ) J on the first mA rows */
  if (w->gram) { /* Q₁Q₁ᵀ = A D⁻¹ (A_sᵀA_s)⁻¹ D⁻¹ Aᵀ, A unscaled */
    cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, nbf, ngf, mA, 1.0, w->A, mA, J, m,
                0.0, w->X, nbf);
    for (int c = 0; c < ngf; c++)
      for (int k = 0; k < nbf; k++) w->X[(size_t)c * nbf + k] /= w->cs[k];
    lapack_int info = LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'U', nbf, ngf, w->H, nbf, w->X, nbf);
    if (info != 0) return wb_fail(ctx, WB_ERR_NUMERIC, "varpro: dpotrs failed (info %d)", (int)info);
    for (int c = 0; c < ngf; c++)
      for (int k = 0; k < nbf; k++) w->X[(size_t)c * nbf + k] /= w->cs[k];
    cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, mA, ngf, nbf, -1.0, w->A, mA, w->X,
                nbf, 1.0, J, m);
    return 0;
  }
  lapack_int info = tall_qr_apply(w->qrA, 'T', w->A, ngf, J, m);
  if (info != 0) return wb_fail(ctx, WB_ERR_NUMERIC, "varpro: dgemqr failed (info %d)", (int)info);
  for (int c = 0; c < ngf; c++)
    for (int k = 0; k < nbf; k++) J[(size_t)c * m + k] = 0.0;
  info = tall_qr_apply(w->qrA, 'N', w->A, ngf, J, m);
  if (info != 0) return wb_fail(ctx, WB_ERR_NUMERIC, "varpro: dgemqr failed (info %d)", (int)info);
  return 0;
}

int fit_varpro_nf(const double *x, const double *r, double *JtJ, double *g, void *user,
                  wb_context *ctx) {
  wb_fit *w = user;
  const int nbf = w->nbf, ngf = w->ngf, m = w->m, mA = w->mA, B = w->B;
  if (!fit_varpro_cached(w, x)) {
    int rc = fit_varpro_f(x, w->rbuf, user, ctx);
    if (rc != 0) return rc;
  } else { /* (β*, γ) of the cached solve: the blocks' factors are formed anew */
    memcpy(w->xw, w->cache_x, sizeof(double) * (size_t)w->nx);
  }
  double *X = w->X, *Jb = w->Jb, *Ab = w->Ab;
  if (nbf > 0) { /* X = D⁻¹ (A_sᵀA_s)⁻¹ D⁻¹ Aᵀ ∂r/∂γ, Aᵀ ∂r/∂γ summed over blocks */
    for (int i0 = 0; i0 < mA; i0 += B) {
      const int n = mA - i0 < B ? mA - i0 : B;
      fit_block_prepare(w, i0, n);
      block_A(w, i0, n, Ab);
      block_Jg(w, i0, n, Jb);
      cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, nbf, ngf, n, 1.0, Ab, n, Jb, n,
                  i0 == 0 ? 0.0 : 1.0, X, nbf);
    }
    int rc = fit_reduce(w, X, (size_t)nbf * ngf, 0, ctx);
    if (rc != 0) return rc;
    for (int c = 0; c < ngf; c++)
      for (int k = 0; k < nbf; k++) X[(size_t)c * nbf + k] /= w->cs[k];
    lapack_int info = LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'U', nbf, ngf, w->H, nbf, X, nbf);
    if (info != 0) return wb_fail(ctx, WB_ERR_NUMERIC, "varpro: dpotrs failed (info %d)", (int)info);
    for (int c = 0; c < ngf; c++)
      for (int k = 0; k < nbf; k++) X[(size_t)c * nbf + k] /= w->cs[k];
  }
  /* Kaufman's rows (I − Q₁Q₁ᵀ) ∂r/∂γ a block at a time, summed into JᵀJ, Jᵀr */
  for (int i0 = 0; i0 < m; i0 += B) {
    const int n = m - i0 < B ? m - i0 : B;
    const double beta = i0 == 0 ? 0.0 : 1.0;
    fit_block_prepare(w, i0, n);
    block_Jg(w, i0, n, Jb);
    if (nbf > 0 && i0 < mA) {
      block_A(w, i0, n, Ab);
      cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, ngf, nbf, -1.0, Ab, n, X, nbf,
                  1.0, Jb, n);
    }
    cblas_dsyrk(CblasColMajor, CblasUpper, CblasTrans, ngf, n, 1.0, Jb, n, beta, JtJ, ngf);
    cblas_dgemv(CblasColMajor, CblasTrans, n, ngf, 1.0, Jb, n, r + i0, 1, beta, g, 1);
  }
  int rc = fit_reduce(w, JtJ, (size_t)ngf * ngf, 0, ctx);
  return rc == 0 ? fit_reduce(w, g, (size_t)ngf, 0, ctx) : rc;
}
