/* Private: interpolating cubic splines with their sample sensitivities,
 * shared by the periodic spline waveform (waveform.c) and the not-a-knot
 * table signal (signal.c).
 *
 * A wb_cubic_spline is embedded in its owner, and its arrays live in the
 * owner's single allocation: the owner reserves wb_cubic_spline_doubles(n)
 * doubles, calls wb_cubic_spline_attach after allocating and after every
 * memcpy copy, writes the knots to x, then calls wb_cubic_spline_factor
 * (once per knot set) and wb_cubic_spline_update (once per sample set).
 * The samples y_0 .. y_{n−1} stay with the owner and are passed in. Nothing
 * here allocates. */
#ifndef WB_CUBIC_SPLINE_H
#define WB_CUBIC_SPLINE_H

#include <stddef.h>

/* ∂m/∂y is stored densely: n² doubles. */
#define WB_CUBIC_SPLINE_MAX_KNOTS 10000

typedef enum wb_cubic_spline_end {
  /* S, S', S'' continuous across x_{n−1} → x_0 + period; n ≥ 4 (what the
   * waveform allows and tests). */
  WB_CUBIC_SPLINE_PERIODIC,
  /* S''' continuous at x_1 and x_{n−2}; n = 3 gives the parabola through the
   * samples and n = 2 the straight line. */
  WB_CUBIC_SPLINE_NOT_A_KNOT
} wb_cubic_spline_end;

typedef struct wb_cubic_spline {
  wb_cubic_spline_end end;
  int n;         /* knot (and sample) count */
  double period; /* periodic: the knots lie in [x_0, x_0 + period) */
  /* Length n except w: knots x_i (strictly increasing), widths
   * h_i = x_{i+1} − x_i (periodic: h_{n−1} wraps to x_0 + period;
   * not-a-knot: h_{n−1} unused), Thomas pivots and scaled super-diagonal of
   * the reduced tridiagonal matrix, z (periodic: the Sherman–Morrison
   * correction vector) or sub (not-a-knot: the sub-diagonal), knot second
   * derivatives m for the current samples, scratch, and
   * w[i * n + j] = ∂m_i/∂y_j. */
  double *x, *h, *piv, *cp;
  union {
    double *z;
    double *sub;
  };
  double *m, *scratch, *w;
  double sm_ratio; /* periodic: β/γ of the Sherman–Morrison correction */
  double sm_denom; /* periodic: 1 + z_0 + (β/γ) z_{n−1} */
} wb_cubic_spline;

/* Doubles the arrays of an n-knot spline take. */
size_t wb_cubic_spline_doubles(int n);
/* The first of them, all that a spline without ∂m/∂y reads and writes
 * (wb_cubic_spline_factor_knots): every array but w. */
size_t wb_cubic_spline_value_doubles(int n);

/* A spline of n knots, arrays not attached yet; period is ignored for
 * not-a-knot. */
wb_cubic_spline wb_cubic_spline_init(wb_cubic_spline_end end, int n, double period);

/* Points the arrays into block (wb_cubic_spline_doubles(sp->n) doubles);
 * returns the first double after them. */
double *wb_cubic_spline_attach(wb_cubic_spline *sp, double *block);

/* Computes h, the factorization and ∂m/∂y from the knots x. Leaves m
 * clobbered: call wb_cubic_spline_update next. */
void wb_cubic_spline_factor(wb_cubic_spline *sp);
/* The same without ∂m/∂y (O(n) instead of O(n²)): w is neither written
 * nor read by update and by eval with dv NULL, so the arrays may end after
 * wb_cubic_spline_value_doubles(n). */
void wb_cubic_spline_factor_knots(wb_cubic_spline *sp);

/* m = knot second derivatives of the spline through samples y (n values). */
void wb_cubic_spline_update(wb_cubic_spline *sp, const double *y);

/* The spline through y (the samples last passed to update) at x:
 * v = S, S', S'', S'''. If dv is not NULL, dv[k * stride + j] = ∂S^(k)/∂y_j
 * for k = 0, 1, 2 and j < n; the rest of each row is left alone. Periodic: x
 * is reduced modulo the period. Not-a-knot: outside [x_0, x_{n−1}] the end
 * sample is held (S = y_e, derivatives 0, weights δ_je). x must be finite. */
void wb_cubic_spline_eval(const wb_cubic_spline *sp, const double *y, double x, double v[4],
                          double *dv, size_t stride);

/* wb_cubic_spline_eval at the knot x_k (0 ≤ k < n, n ≥ 2) without dv: the
 * same numbers to the bit, without the interval search. Not-a-knot only (a
 * periodic spline reduces x modulo the period first). */
void wb_cubic_spline_eval_knot(const wb_cubic_spline *sp, const double *y, int k, double v[4]);

#endif
