/* The residual and Jacobian of the QSM fit, shared by both methods (plain
 * LM in fit_solver.c, variable projection in fit_varpro.c). The model of
 * paper App. B/D, F_i = Σ_{j∉groups} β_j φ_ij + Σ_g f_g(Re_ig; γ_g)
 * Σ_{j∈g} β_j φ_ij, is linear in β and enters the residual
 *     r = [√(w_i/N) (F_i − y_i); √λ x_free]
 * of the cost (1/N) Σ w (F − y)² + λ (‖β‖² + ‖γ‖²). Its analytic Jacobian
 * comes from that structure: ∂F/∂β_j = φ_j f_g(j), ∂F/∂γ_g = G_g ∂f_g/∂γ
 * with G_g = Σ_{j∈g} β_j φ_j. The solvers see the exponents in engine
 * coordinates u = γ1 Re_ref^γ2 (fit_impl.h), with the γ bounds of fit.h in
 * both coordinates. Also the full formulation's callbacks (the plain LM on
 * every free coefficient) and the coefficient-form residual and Jacobian
 * of wingbeat/fit.h. */
#include <cblas.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit/fit_impl.h"

/* ---- over processes (fit_impl.h) ------------------------------------------------- */

int fit_reduce(const wb_fit *w, double *v, size_t n, int max, wb_context *ctx) {
  if (!w->par.reduce || w->par.reduce(v, n, max, w->par.reduce_user) == 0) return 0;
  return wb_fail(ctx, WB_ERR_NUMERIC, "fit: the reduction across processes failed");
}

/* The R's stacked rather than RᵀR summed: that would square the condition
 * number the rank tests read (R's). A failed local QR (info ≠ 0) enters
 * as NaN, so that every process fails alike. */
lapack_int fit_stack_r(const wb_fit *w, int p, const double *R, int ldr, lapack_int info,
                       double **out, int *ldo, wb_context *ctx) {
  const int P = w->par.ranks, ld = P * p;
  double *S = calloc((size_t)ld * p + (size_t)p, sizeof(double)), q = 0.0;
  if (!S) return wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  for (int c = 0; c < p; c++)
    for (int r = 0; r <= c; r++)
      S[(size_t)c * ld + (size_t)w->par.rank * p + r] = info == 0 ? R[(size_t)c * ldr + r] : NAN;
  if (fit_reduce(w, S, (size_t)ld * p, 0, ctx) != 0) {
    free(S);
    return wb_context_status(ctx);
  }
  info = LAPACKE_dgeqrf_work(LAPACK_COL_MAJOR, ld, p, S, ld, S + (size_t)ld * p, &q, -1);
  double *work = info == 0 ? malloc(sizeof(double) * (size_t)fmax(q, 1.0)) : NULL;
  if (work)
    info = LAPACKE_dgeqrf_work(LAPACK_COL_MAJOR, ld, p, S, ld, S + (size_t)ld * p, work,
                               (lapack_int)fmax(q, 1.0));
  else if (info == 0) info = -1;
  for (size_t k = 0; info == 0 && k < (size_t)p * p; k++)
    if (!isfinite(S[k % p + (k / p) * ld])) info = -1;
  free(work);
  *out = S;
  *ldo = ld;
  return info;
}

/* ---- the blocks' TSQR (fit_impl.h) ----------------------------------------------- */

wb_status fit_tsqr_alloc(fit_tsqr *t, int q, int B, wb_context *ctx) {
  const int ld = q + B;
  double lq = 0.0;
  t->q = q;
  t->ld = ld;
  t->S = malloc(sizeof(double) * ((size_t)ld * q + (size_t)q));
  t->lwork = 1;
  if (t->S && LAPACKE_dgeqrf_work(LAPACK_COL_MAJOR, ld, q, t->S, ld, t->S, &lq, -1) == 0)
    t->lwork = (lapack_int)fmax(lq, 1.0);
  t->work = malloc(sizeof(double) * (size_t)t->lwork);
  if (!t->S || !t->work)
    return wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory for blocks of %d rows", B);
  return WB_OK;
}

void fit_tsqr_free(fit_tsqr *t) {
  free(t->S);
  free(t->work);
  t->S = t->work = NULL;
}

void fit_tsqr_clear(fit_tsqr *t) {
  for (size_t k = 0; k < (size_t)t->ld * t->q; k++) t->S[k] = 0.0;
}

lapack_int fit_tsqr_step(fit_tsqr *t, int n) {
  const int q = t->q, ld = t->ld;
  double *S = t->S;
  for (int c = 0; c < q; c++)
    for (int r = c + 1; r < q; r++) S[(size_t)c * ld + r] = 0.0; /* below R's diagonal */
  return LAPACKE_dgeqrf_work(LAPACK_COL_MAJOR, q + n, q, S, ld, S + (size_t)ld * q, t->work,
                             t->lwork);
}

/* ---- factors, forces, residual, Jacobian (fit_impl.h) ---------------------------- */

void fit_factors_rows(wb_fit *w, int i0, int n) {
  const int nb = w->nb, ld = w->ldf;
  w->fresh = 0;
  for (int g = 0; g < w->ngr; g++) {
    const double g1 = w->xw[nb + 2 * g], g2 = w->xw[nb + 2 * g + 1];
    const double *L = w->lnre ? w->lnre + (size_t)g * w->N + i0 : w->Lb;
    if (!w->lnre) { /* block path: ln Re of these rows anew */
      const double *re = w->p->re + (size_t)g * w->p->cap + i0;
      for (int i = 0; i < n; i++) w->Lb[i] = re[i] > 0.0 ? log(re[i]) : -HUGE_VAL;
    }
    double *f = w->f + (size_t)g * ld, *d1 = w->d1 + (size_t)g * ld, *d2 = w->d2 + (size_t)g * ld;
    if (w->p->factor[g] == WB_REYNOLDS_LINEAR) {
      for (int i = 0; i < n; i++) {
        if (L[i] == -HUGE_VAL) {
          f[i] = 1.0;
          d1[i] = d2[i] = 0.0;
          continue;
        }
        const double u = exp(g2 * L[i]), e = g1 * u;
        f[i] = 1.0 + e;
        d1[i] = u;
        d2[i] = e * L[i];
      }
    } else {
      for (int i = 0; i < n; i++) {
        if (L[i] == -HUGE_VAL) {
          f[i] = 1.0;
          d1[i] = d2[i] = 0.0;
          continue;
        }
        const double u = exp(g2 * L[i]), e = g1 * u, fe = exp(e);
        f[i] = fe;
        d1[i] = u * fe;
        d2[i] = e * L[i] * fe;
      }
    }
  }
}

void fit_forces_rows(wb_fit *w, int i0, int n) {
  const int ld = w->ldf;
  const wb_fit_problem *p = w->p;
  const size_t C = (size_t)p->cap;
  w->fresh = 0;
  for (int i = 0; i < n; i++) w->F[i] = 0.0;
  for (int g = 0; g < w->ngr; g++)
    for (int i = 0; i < n; i++) w->G[(size_t)g * ld + i] = 0.0;
  for (int j = 0; j < w->nb; j++) {
    const double b = w->xw[j];
    if (b == 0.0 || !p->beta_enabled[j]) continue;
    const int g = p->beta_group[j];
    double *dst = g < 0 ? w->F : w->G + (size_t)g * ld;
    cblas_daxpy(n, b, p->phi + (size_t)j * C + i0, 1, dst, 1);
  }
  for (int g = 0; g < w->ngr; g++) {
    const double *f = w->f + (size_t)g * ld, *G = w->G + (size_t)g * ld;
    double *F = w->F;
    for (int i = 0; i < n; i++) F[i] += f[i] * G[i];
  }
}

void fit_factors(wb_fit *w) { fit_factors_rows(w, 0, w->N); }
void fit_forces(wb_fit *w) { fit_forces_rows(w, 0, w->N); }

int fit_block_data_rows(const wb_fit *w, int i0, int n) {
  const int left = w->N - i0;
  return left <= 0 ? 0 : left < n ? left : n;
}

/* The penalty rows √λ (x − x_p) of the free coefficients, where held. */
static void penalty_rows(const wb_fit *w, double *r) {
  for (int k = 0; k < w->m - w->N; k++) {
    const int j = w->free_idx[k];
    r[w->N + k] = w->sl * (w->xw[j] - w->prior[j]);
  }
}

int fit_block_prepare(wb_fit *w, int i0, int n) {
  const int nd = fit_block_data_rows(w, i0, n);
  fit_factors_rows(w, i0, nd);
  fit_forces_rows(w, i0, nd);
  return nd;
}

/* Σ (s (F − y))² over the data rows at w->xw, block by block (B rows, or
 * all at once), the factors and forces formed anew; r (NULL allowed)
 * receives the data rows' residuals. */
static double data_residuals(wb_fit *w, double *r) {
  const int B = w->B > 0 ? w->B : w->N;
  const double *y = w->p->y, *s = w->s, *F = w->F;
  double c = 0.0;
  for (int i0 = 0; i0 < w->N; i0 += B) {
    const int n = fit_block_prepare(w, i0, B);
    for (int i = 0; i < n; i++) {
      const double e = s[i0 + i] * (F[i] - y[i0 + i]);
      if (r) r[i0 + i] = e;
      c += e * e;
    }
  }
  return c;
}

int fit_residual(wb_fit *w, double *r) {
  if (w->B == 0) return fit_residual_from_forces(w, r);
  const double sum = data_residuals(w, r);
  penalty_rows(w, r);
  return isfinite(sum) ? 0 : 1;
}

double fit_sse(wb_fit *w) { return data_residuals(w, NULL); }

int fit_residual_from_forces(wb_fit *w, double *r) {
  const int N = w->N;
  const double *y = w->p->y, *s = w->s, *F = w->F;
  double sum = 0.0;
  for (int i = 0; i < N; i++) {
    r[i] = s[i] * (F[i] - y[i]);
    sum += r[i] * r[i];
  }
  penalty_rows(w, r);
  return isfinite(sum) ? 0 : 1;
}

void fit_jacobian_rows(const wb_fit *w, const int *cols, int ncols, int i0, int n, double *J) {
  const int N = w->N, nb = w->nb, ld = w->ldf;
  const wb_fit_problem *p = w->p;
  const size_t C = (size_t)p->cap;
  const double *s = w->s;
  const int e = i0 + n, ed = e < N ? e : N; /* data rows [i0, ed) */
  for (int c = 0; c < ncols; c++) {
    const int k = cols[c], idx = w->free_idx[k];
    double *col = J + (size_t)c * n; /* col[i - i0] is row i */
    if (idx < nb) {
      const double *phi = p->phi + (size_t)idx * C;
      const int g = p->beta_group[idx];
      if (g < 0)
        for (int i = i0; i < ed; i++) col[i - i0] = s[i] * phi[i];
      else {
        const double *f = w->f + (size_t)g * ld;
        for (int i = i0; i < ed; i++) col[i - i0] = s[i] * phi[i] * f[i - i0];
      }
    } else {
      const int g = (idx - nb) / 2;
      const double *d = ((idx - nb) % 2 ? w->d2 : w->d1) + (size_t)g * ld;
      const double *G = w->G + (size_t)g * ld;
      for (int i = i0; i < ed; i++) col[i - i0] = s[i] * d[i - i0] * G[i - i0];
    }
    for (int i = i0 > N ? i0 : N; i < e; i++) col[i - i0] = i == N + k ? w->sl : 0.0;
  }
}

void fit_jacobian_columns(wb_fit *w, const int *cols, int ncols, double *J) {
  fit_jacobian_rows(w, cols, ncols, 0, w->m, J);
}

/* ---- engine coordinates: u = γ1 Re_ref^γ2 (fit_impl.h) ---------------------------- */

/* γ1 carried as v = u γ2 (w->vco): the group's γ2 is free beside it. */
static int carries_v(const wb_fit *w, int idx) {
  return w->vco && w->state[idx + 1] == FIT_FREE;
}

/* γ2 with |γ2| ≥ FIT_V_G2_MIN (sign kept, + for 0): u = v / γ2 must exist. */
static double v_gamma2(double g2) {
  return fabs(g2) >= FIT_V_G2_MIN ? g2 : g2 < 0.0 ? -FIT_V_G2_MIN : FIT_V_G2_MIN;
}

void fit_engine_unpack(wb_fit *w, const double *xf, int first, int count) {
  w->fresh = 0;
  memcpy(w->xw, w->x, sizeof(double) * (size_t)w->nx);
  for (int k = 0; k < count; k++) w->xw[w->free_idx[first + k]] = xf[k];
  for (int k = 0; k < count; k++) {
    const int idx = w->free_idx[first + k];
    if (!fit_is_gamma1(w, idx)) continue;
    const int g = (idx - w->nb) / 2;
    double u = xf[k];
    if (carries_v(w, idx)) {
      w->xw[idx + 1] = v_gamma2(w->xw[idx + 1]);
      u /= w->xw[idx + 1];
    }
    w->xw[idx] = u * exp(-w->xw[idx + 1] * w->lnref[g]);
  }
}

void fit_engine_pack(const wb_fit *w, const double *x, int first, int count, double *xf) {
  for (int k = 0; k < count; k++) {
    const int idx = w->free_idx[first + k];
    xf[k] = x[idx];
    if (!fit_is_gamma1(w, idx)) continue;
    xf[k] *= exp(x[idx + 1] * w->lnref[(idx - w->nb) / 2]);
    if (carries_v(w, idx)) xf[k] *= v_gamma2(x[idx + 1]);
  }
}

void fit_engine_jacobian(const wb_fit *w, double *J, size_t ld, int first, int count) {
  /* γ1 = u e^{−γ2 L}: ∂r/∂u = e^{−γ2 L} ∂r/∂γ1, ∂r/∂γ2|_u = ∂r/∂γ2 − L γ1 ∂r/∂γ1;
   * with u = v / γ2: ∂r/∂v = ∂r/∂u / γ2, ∂r/∂γ2|_v = ∂r/∂γ2 − (L + 1/γ2) γ1 ∂r/∂γ1 */
  for (int c = 0; c < count; c++) {
    const int idx = w->free_idx[first + c];
    if (!fit_is_gamma1(w, idx)) continue;
    const int g = (idx - w->nb) / 2;
    const double L = w->lnref[g], g1 = w->xw[idx], g2 = w->xw[idx + 1];
    const double iv = carries_v(w, idx) ? 1.0 / g2 : 0.0;
    double *c1 = J + (size_t)c * ld;
    if (c + 1 < count && w->free_idx[first + c + 1] == idx + 1)
      cblas_daxpy((int)ld, -(L + iv) * g1, c1, 1, c1 + ld, 1);
    cblas_dscal((int)ld, exp(-g2 * L) * (iv != 0.0 ? iv : 1.0), c1, 1);
  }
}

/* ---- the full formulation on (β, γ): the plain LM's callbacks ---------------------- */

int fit_full_f(const double *x, double *r, void *user, wb_context *ctx) {
  (void)ctx;
  wb_fit *w = user;
  fit_engine_unpack(w, x, 0, w->nfree);
  if (w->B > 0) return fit_residual(w, r); /* the factors block by block */
  fit_factors(w);
  fit_forces(w);
  memcpy(w->xf_last, x, sizeof(double) * (size_t)w->nfree);
  w->fresh = 1;
  return fit_residual_from_forces(w, r);
}

int fit_full_df(const double *x, const double *r, double *J, void *user, wb_context *ctx) {
  (void)r;
  (void)ctx;
  wb_fit *w = user;
  /* at an accepted point the last residual call was at x: its factors
   * and forces are still in w (one exp pass and one force sum fewer) */
  if (!w->fresh || memcmp(x, w->xf_last, sizeof(double) * (size_t)w->nfree) != 0) {
    fit_engine_unpack(w, x, 0, w->nfree);
    fit_factors(w);
    fit_forces(w);
  }
  for (int c = 0; c < w->nfree; c++) fit_jacobian_columns(w, &c, 1, J + (size_t)c * w->m);
  fit_engine_jacobian(w, J, (size_t)w->m, 0, w->nfree);
  return 0;
}

/* The block path solves by the QR of [J r] over the blocks (each stacked
 * under the R so far), not by the normal equations: the dense path's steps
 * come from the QR of J (fit_lm.c), whose R this is (up to the signs of
 * its rows, which no step sees), so the iterates equal the dense path's to
 * rounding; JᵀJ would square J's condition number, and the plain LM's J
 * is ill-conditioned where VarPro's reduced one is not (β beside the γ
 * they scale, nearly collinear features: test_block_qr). */
int fit_full_rf(const double *x, const double *r, double *R, double *qtr, void *user,
                wb_context *ctx) {
  wb_fit *w = user;
  const int p = w->nfree, q = p + 1, m = w->m, B = w->B, ld = q + B;
  double *S = w->tsqr.S, *Jb = w->Jb, *St = NULL, *Rq = S;
  int ldr = ld;
  lapack_int info = 0;
  fit_engine_unpack(w, x, 0, p);
  fit_tsqr_clear(&w->tsqr);
  for (int i0 = 0; i0 < m && info == 0; i0 += B) {
    const int n = m - i0 < B ? m - i0 : B;
    fit_block_prepare(w, i0, n);
    for (int c = 0; c < p; c++) fit_jacobian_rows(w, &c, 1, i0, n, Jb + (size_t)c * n);
    fit_engine_jacobian(w, Jb, (size_t)n, 0, p);
    for (int c = 0; c < q; c++)
      memcpy(S + (size_t)c * ld + q, c < p ? Jb + (size_t)c * n : r + i0,
             sizeof(double) * (size_t)n);
    info = fit_tsqr_step(&w->tsqr, n);
  }
  if (w->par.reduce) {
    info = fit_stack_r(w, q, S, ld, info, &St, &ldr, ctx);
    if (!St) return wb_context_status(ctx);
    Rq = St;
  }
  for (int c = 0; c < p; c++)
    for (int k = 0; k < p; k++) R[(size_t)c * p + k] = k <= c ? Rq[(size_t)c * ldr + k] : 0.0;
  for (int k = 0; k < p; k++) qtr[k] = Rq[(size_t)p * ldr + k];
  free(St);
  return info == 0 ? 0 : 1;
}

/* ---- the γ bounds (fit.h) ---------------------------------------------------------- */

/* Bounds on γ (fit.h): γ2 clamped, then |γ1| max_i Re_i^γ2 ≤ exponent_max. */
void fit_project_full(const wb_fit *w, double *x) {
  for (int g = 0; g < w->ngr; g++) {
    const int i1 = w->nb + 2 * g, i2 = i1 + 1;
    if (w->state[i2] == FIT_FREE) {
      if (x[i2] < w->par.gamma2_min) x[i2] = w->par.gamma2_min;
      if (x[i2] > w->par.gamma2_max) x[i2] = w->par.gamma2_max;
    }
    if (w->state[i1] == FIT_FREE && w->re_hi[g] > 0.0) {
      const double g2 = x[i2];
      const double M = fmax(pow(w->re_hi[g], g2), pow(w->re_lo[g], g2));
      const double lim = w->par.exponent_max / M;
      if (x[i1] > lim) x[i1] = lim;
      if (x[i1] < -lim) x[i1] = -lim;
    }
  }
}

/* The same bounds in engine coordinates: γ2 ∈ [gamma2_min, gamma2_max] and
 * |u| max_i (Re_i / Re_ref)^γ2 ≤ exponent_max (|v| ≤ that times |γ2|), at
 * γ2 clamped (fit_lm_bounds). */
void fit_engine_bounds(const wb_fit *w, const double *xf, int first, int count, double *lo,
                       double *hi) {
  for (int k = 0; k < count; k++) {
    const int idx = w->free_idx[first + k];
    lo[k] = -HUGE_VAL;
    hi[k] = HUGE_VAL;
    if (idx < w->nb) continue;
    const int g = (idx - w->nb) / 2;
    if (!fit_is_gamma1(w, idx)) {
      lo[k] = w->par.gamma2_min;
      hi[k] = w->par.gamma2_max;
      continue;
    }
    if (!(w->re_hi[g] > 0.0)) continue;
    double g2 = w->x[idx + 1];
    if (k + 1 < count && w->free_idx[first + k + 1] == idx + 1)
      g2 = fmin(fmax(xf[k + 1], w->par.gamma2_min), w->par.gamma2_max);
    const double L = w->lnref[g];
    const double e = fmax(g2 * (log(w->re_hi[g]) - L), g2 * (log(w->re_lo[g]) - L));
    hi[k] = w->par.exponent_max * exp(-e) * (carries_v(w, idx) ? fabs(v_gamma2(g2)) : 1.0);
    lo[k] = -hi[k];
  }
}

void fit_full_bounds(const double *x, double *lo, double *hi, void *user) {
  const wb_fit *w = user;
  fit_engine_bounds(w, x, 0, w->nfree, lo, hi);
}

/* ---- the coefficient-form residual and Jacobian (fit.h) ----------------------------- */

wb_status wb_fit_residual_jacobian(wb_fit *w, const double *x, double *r, double *J,
                                   int finite_differences, wb_context *ctx) {
  if (!w || !x || !r) return wb_fail(ctx, WB_ERR_NULL, "wb_fit_residual_jacobian: NULL");
  const int m = w->m, nf = w->nfree;
  if (w->B > 0 && J)
    return wb_fail(ctx, WB_ERR_UNSUPPORTED, "fit: the block path forms no whole Jacobian");
  memcpy(w->xw, x, sizeof(double) * (size_t)w->nx);
  if (w->B == 0) {
    fit_factors(w);
    fit_forces(w);
  }
  if (fit_residual(w, r) != 0)
    return wb_fail(ctx, WB_ERR_NONFINITE, "fit: residual not finite");
  if (!J) return WB_OK;
  if (!finite_differences) {
    for (int c = 0; c < nf; c++) fit_jacobian_columns(w, &c, 1, J + (size_t)c * m);
    return WB_OK;
  }
  const double h0 = cbrt(DBL_EPSILON);
  for (int c = 0; c < nf; c++) {
    const int idx = w->free_idx[c];
    const double h = h0 * fmax(fabs(x[idx]), w->typ[c] > 0.0 ? w->typ[c] : 1.0);
    double *col = J + (size_t)c * m;
    for (int sgn = 0; sgn < 2; sgn++) {
      memcpy(w->xw, x, sizeof(double) * (size_t)w->nx);
      w->xw[idx] = x[idx] + (sgn ? -h : h);
      fit_factors(w);
      fit_forces(w);
      fit_residual_from_forces(w, sgn ? w->rbuf : col);
    }
    for (int i = 0; i < m; i++) col[i] = (col[i] - w->rbuf[i]) / (2.0 * h);
  }
  return WB_OK;
}
