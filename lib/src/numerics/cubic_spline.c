/* Interpolating cubic splines with periodic or not-a-knot ends
 * (cubic_spline.h).
 *
 * The knot second derivatives m_i solve, for the interior rows (all rows,
 * indices mod n, when periodic),
 *   h_{i−1} m_{i−1} + 2 (h_{i−1} + h_i) m_i + h_i m_{i+1}
 *       = 6 [(y_{i+1} − y_i)/h_i − (y_i − y_{i−1})/h_{i−1}].
 * The matrix depends on the knots only: it is factored once per knot set,
 * and each sample set costs one O(n) solve. Since m is linear in y, ∂m/∂y is
 * the solve of each unit sample vector, also computed once per knot set.
 */
#include "numerics/cubic_spline.h"

#include <math.h>

size_t wb_cubic_spline_value_doubles(int n) { return 7 * (size_t)n; }

size_t wb_cubic_spline_doubles(int n) {
  return wb_cubic_spline_value_doubles(n) + (size_t)n * (size_t)n;
}

wb_cubic_spline wb_cubic_spline_init(wb_cubic_spline_end end, int n, double period) {
  wb_cubic_spline sp = {.end = end, .n = n, .period = period};
  return sp;
}

double *wb_cubic_spline_attach(wb_cubic_spline *sp, double *block) {
  int n = sp->n;
  sp->x = block;
  sp->h = block + n;
  sp->piv = block + 2 * n;
  sp->cp = block + 3 * n;
  sp->z = block + 4 * n;
  sp->m = block + 5 * n;
  sp->scratch = block + 6 * n;
  sp->w = block + 7 * n;
  return block + wb_cubic_spline_doubles(n);
}

/* ---- periodic ends -----------------------------------------------------------
 * The cyclic tridiagonal system is solved by the Sherman–Morrison reduction
 * to a tridiagonal matrix (Numerical Recipes §2.7, "cyclic"): γ = −b_0,
 * corners α = β = h_{n−1}. The matrix is strictly diagonally dominant, so no
 * pivoting is needed. */

static double sub_diag(const wb_cubic_spline *sp, int i) { return sp->h[(i + sp->n - 1) % sp->n]; }

static double main_diag(const wb_cubic_spline *sp, int i) {
  return 2.0 * (sub_diag(sp, i) + sp->h[i]);
}

/* Solves A' x = x in place with the stored factorization of the
 * Sherman–Morrison-modified tridiagonal A'. */
static void tridiag_solve(const wb_cubic_spline *sp, double *x) {
  int n = sp->n;
  x[0] /= sp->piv[0];
  for (int i = 1; i < n; i++) x[i] = (x[i] - sub_diag(sp, i) * x[i - 1]) / sp->piv[i];
  for (int i = n - 2; i >= 0; i--) x[i] -= sp->cp[i] * x[i + 1];
}

static void periodic_solve(const wb_cubic_spline *sp, const double *y, double *m) {
  int n = sp->n;
  for (int i = 0; i < n; i++) {
    int ip = (i + 1) % n, im = (i + n - 1) % n;
    m[i] = 6.0 * ((y[ip] - y[i]) / sp->h[i] - (y[i] - y[im]) / sp->h[im]);
  }
  tridiag_solve(sp, m);
  double t = (m[0] + sp->sm_ratio * m[n - 1]) / sp->sm_denom;
  for (int i = 0; i < n; i++) m[i] -= t * sp->z[i];
}

static void periodic_factor(wb_cubic_spline *sp) {
  int n = sp->n;
  double gamma = -main_diag(sp, 0);
  double beta = sp->h[n - 1]; /* top-right corner A[0][n−1] = bottom-left */
  sp->sm_ratio = beta / gamma;
  for (int i = 0; i < n; i++) {
    double b = main_diag(sp, i);
    if (i == 0) b -= gamma;
    if (i == n - 1) b -= beta * beta / gamma;
    sp->piv[i] = i == 0 ? b : b - sub_diag(sp, i) * sp->cp[i - 1];
    sp->cp[i] = i + 1 < n ? sp->h[i] / sp->piv[i] : 0.0;
  }
  for (int i = 0; i < n; i++) sp->z[i] = 0.0;
  sp->z[0] = gamma;
  sp->z[n - 1] = beta;
  tridiag_solve(sp, sp->z);
  sp->sm_denom = 1.0 + sp->z[0] + sp->sm_ratio * sp->z[n - 1];
}

/* ---- not-a-knot ends -----------------------------------------------------------
 * S''' continuous at x_1 and x_{n−2} gives
 *   m_0 = ((h_0 + h_1) m_1 − h_0 m_2) / h_1,
 *   m_{n−1} = ((h_{n−3} + h_{n−2}) m_{n−2} − h_{n−2} m_{n−3}) / h_{n−3},
 * which, substituted into the first and last interior rows, leaves a
 * tridiagonal system in m_1 .. m_{n−2} that is strictly diagonally dominant
 * (Thomas without pivoting). */

static void not_a_knot_factor(wb_cubic_spline *sp) {
  int n = sp->n;
  const double *h = sp->h;
  for (int i = 1; i <= n - 2; i++) {
    double diag = 2.0 * (h[i - 1] + h[i]), sup = h[i], sub = h[i - 1];
    if (i == 1) {
      diag += h[0] * (h[0] + h[1]) / h[1];
      sup -= h[0] * h[0] / h[1];
    }
    if (i == n - 2) {
      diag += h[n - 2] * (h[n - 3] + h[n - 2]) / h[n - 3];
      sub -= h[n - 2] * h[n - 2] / h[n - 3];
    }
    sp->sub[i] = sub;
    sp->piv[i] = i == 1 ? diag : diag - sub * sp->cp[i - 1];
    sp->cp[i] = sup / sp->piv[i];
  }
}

static void not_a_knot_solve(const wb_cubic_spline *sp, const double *y, double *m) {
  int n = sp->n;
  const double *h = sp->h;
  if (n == 2) {
    m[0] = m[1] = 0.0;
    return;
  }
  if (n == 3) {
    double c = 2.0 * ((y[2] - y[1]) / h[1] - (y[1] - y[0]) / h[0]) / (h[0] + h[1]);
    m[0] = m[1] = m[2] = c;
    return;
  }
  for (int i = 1; i <= n - 2; i++)
    m[i] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
  m[1] /= sp->piv[1];
  for (int i = 2; i <= n - 2; i++) m[i] = (m[i] - sp->sub[i] * m[i - 1]) / sp->piv[i];
  for (int i = n - 3; i >= 1; i--) m[i] -= sp->cp[i] * m[i + 1];
  m[0] = ((h[0] + h[1]) * m[1] - h[0] * m[2]) / h[1];
  m[n - 1] = ((h[n - 3] + h[n - 2]) * m[n - 2] - h[n - 2] * m[n - 3]) / h[n - 3];
}

/* ---- both ------------------------------------------------------------------------ */

static void solve(const wb_cubic_spline *sp, const double *y, double *m) {
  if (sp->end == WB_CUBIC_SPLINE_PERIODIC)
    periodic_solve(sp, y, m);
  else
    not_a_knot_solve(sp, y, m);
}

void wb_cubic_spline_factor_knots(wb_cubic_spline *sp) {
  int n = sp->n;
  const double *x = sp->x;
  if (sp->end == WB_CUBIC_SPLINE_PERIODIC) {
    for (int i = 0; i < n; i++) sp->h[i] = (i + 1 < n ? x[i + 1] : x[0] + sp->period) - x[i];
    periodic_factor(sp);
  } else {
    for (int i = 0; i + 1 < n; i++) sp->h[i] = x[i + 1] - x[i];
    sp->h[n - 1] = 0.0; /* unused */
    if (n >= 4) not_a_knot_factor(sp);
  }
}

void wb_cubic_spline_factor(wb_cubic_spline *sp) {
  const int n = sp->n;
  wb_cubic_spline_factor_knots(sp);
  for (int j = 0; j < n; j++) { /* ∂m/∂y column by column */
    for (int i = 0; i < n; i++) sp->scratch[i] = i == j;
    solve(sp, sp->scratch, sp->m);
    for (int i = 0; i < n; i++) sp->w[i * n + j] = sp->m[i];
  }
}

void wb_cubic_spline_update(wb_cubic_spline *sp, const double *y) { solve(sp, y, sp->m); }

/* Index i of the interval [x_i, x_{i+1}) holding x ≥ x_0, the last one
 * (periodic: interval n−1, which wraps; not-a-knot: n−2) open above. */
static int find_interval(const wb_cubic_spline *sp, double x) {
  int lo = 0, hi = sp->end == WB_CUBIC_SPLINE_PERIODIC ? sp->n - 1 : sp->n - 2;
  while (lo < hi) {
    int mid = (lo + hi + 1) / 2;
    if (sp->x[mid] <= x)
      lo = mid;
    else
      hi = mid - 1;
  }
  return lo;
}

static void hold_end(const wb_cubic_spline *sp, const double *y, int e, double v[4], double *dv,
                     size_t stride) {
  v[0] = y[e];
  v[1] = v[2] = v[3] = 0.0;
  if (!dv) return;
  for (int k = 0; k < 3; k++)
    for (int j = 0; j < sp->n; j++) dv[k * stride + (size_t)j] = 0.0;
  dv[e] = 1.0;
}

/* Numerical Recipes §3.3: on [x_i, x_{i+1}] with a = (x_{i+1} − x)/h,
 * b = 1 − a,
 *   S   = a y_i + b y_{i+1} + ((a³ − a) m_i + (b³ − b) m_{i+1}) h²/6
 *   S'  = (y_{i+1} − y_i)/h + (−(3a² − 1) m_i + (3b² − 1) m_{i+1}) h/6
 *   S'' = a m_i + b m_{i+1},  S''' = (m_{i+1} − m_i)/h.
 * S is linear in y, so ∂S^(k)/∂y_j uses ∂m/∂y = w. Interval i at b. */
static void eval_in(const wb_cubic_spline *sp, const double *y, int i, double b, double v[4],
                    double *dv, size_t stride) {
  int n = sp->n, ip = i + 1 < n ? i + 1 : 0; /* no division in the hot path */
  double h = sp->h[i];
  double a = 1.0 - b;
  const double cy0[3] = {a, -1.0 / h, 0.0}, cy1[3] = {b, 1.0 / h, 0.0};
  const double cm0[3] = {(a * a * a - a) * h * h / 6.0, -(3.0 * a * a - 1.0) * h / 6.0, a};
  const double cm1[3] = {(b * b * b - b) * h * h / 6.0, (3.0 * b * b - 1.0) * h / 6.0, b};
  const double *m = sp->m;
  for (int k = 0; k < 3; k++)
    v[k] = cy0[k] * y[i] + cy1[k] * y[ip] + cm0[k] * m[i] + cm1[k] * m[ip];
  v[3] = (m[ip] - m[i]) / h;
  if (!dv) return;
  const double *wi = sp->w + (size_t)i * n, *wip = sp->w + (size_t)ip * n;
  for (int k = 0; k < 3; k++) {
    double *row = dv + k * stride;
    for (int j = 0; j < n; j++) row[j] = cm0[k] * wi[j] + cm1[k] * wip[j];
    row[i] += cy0[k];
    row[ip] += cy1[k];
  }
}

void wb_cubic_spline_eval(const wb_cubic_spline *sp, const double *y, double x, double v[4],
                          double *dv, size_t stride) {
  int n = sp->n;
  if (sp->end == WB_CUBIC_SPLINE_PERIODIC) {
    x = fmod(x, sp->period);
    if (x < 0.0) x += sp->period;
    if (x < sp->x[0]) x += sp->period;
  } else if (x < sp->x[0] || x > sp->x[n - 1]) {
    hold_end(sp, y, x < sp->x[0] ? 0 : n - 1, v, dv, stride);
    return;
  }
  int i = find_interval(sp, x);
  double b = (x - sp->x[i]) / sp->h[i];
  if (b > 1.0) b = 1.0; /* rounding at the periodic wrap-around */
  eval_in(sp, y, i, b, v, dv, stride);
}

/* At x = x_k, wb_cubic_spline_eval finds interval k with b = 0 / h = 0,
 * and at the last knot interval n − 2 with b = h / h = 1 (h is that very
 * difference): the same interval and b without the search. */
void wb_cubic_spline_eval_knot(const wb_cubic_spline *sp, const double *y, int k, double v[4]) {
  if (k + 1 < sp->n)
    eval_in(sp, y, k, 0.0, v, NULL, 0);
  else
    eval_in(sp, y, k - 1, 1.0, v, NULL, 0);
}
