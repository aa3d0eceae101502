/* Near-collinear "twins" among discovery columns (wingbeat/discover.h
 * "Twins"): their correlation over all rows of the Gram pass, from the
 * group Grams alone, and the greedy screen of a ranked list. In the App. C
 * library many candidates differ only in |ω_w,y| against |ω_w| or in
 * sin α against sin³ α; where ω_w is mostly ω_w,y such a pair carries
 * nearly one column. */
#include <math.h>
#include <stdlib.h>

#include "wingbeat/discover.h"

/* Element (i, j) of a packed upper triangle (discover.h, group Gram). */
static double packed(const double *G, int i, int j) {
  return i <= j ? G[(size_t)j * (size_t)(j + 1) / 2 + (size_t)i]
                : G[(size_t)i * (size_t)(i + 1) / 2 + (size_t)j];
}

wb_status wb_discover_correlation(const wb_discover *w, int n, const int *cols, double *r,
                                  wb_context *ctx) {
  if (!w || (n > 0 && (!cols || !r)))
    return wb_fail(ctx, WB_ERR_NULL, "discover correlation: NULL argument");
  const int N = wb_discover_columns(w);
  for (int a = 0; a < n; a++)
    if (cols[a] < 0 || cols[a] >= N)
      return wb_fail(ctx, WB_ERR_DOMAIN, "discover correlation: column %d outside 0..%d",
                     cols[a], N - 1);
  double *sum = calloc((size_t)n + 1, sizeof *sum);
  if (!sum) return wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  for (size_t k = 0; k < (size_t)n * (size_t)n; k++) r[k] = 0.0;
  /* Σ_g G_g and Σ_g colsum_g over the groups: the Gram of all rows */
  long rows = 0;
  for (int g = 0;; g++) {
    const double *cs;
    long rg;
    const double *G = wb_discover_group_gram(w, g, &cs, NULL, &rg);
    if (!G) break;
    rows += rg;
    for (int a = 0; a < n; a++) {
      sum[a] += cs[cols[a]];
      for (int b = 0; b <= a; b++) r[(size_t)a * n + b] += packed(G, cols[a], cols[b]);
    }
  }
  /* covariance G/N − s sᵀ/N² of the pre-scaled columns (their centring by
   * the global means keeps this difference accurate), then the correlation;
   * a constant column correlates with nothing */
  const double inv = rows > 0 ? 1.0 / (double)rows : 0.0;
  for (int a = 0; a < n; a++)
    for (int b = 0; b <= a; b++)
      r[(size_t)a * n + b] = r[(size_t)a * n + b] * inv - sum[a] * inv * (sum[b] * inv);
  for (int a = 0; a < n; a++) sum[a] = r[(size_t)a * n + a]; /* the variances */
  for (int a = 0; a < n; a++) {
    for (int b = 0; b < a; b++) {
      const double d = sqrt(sum[a] * sum[b]);
      const double c = d > 0.0 ? r[(size_t)a * n + b] / d : 0.0;
      r[(size_t)a * n + b] = r[(size_t)b * n + a] = c;
    }
    r[(size_t)a * n + a] = 1.0;
  }
  free(sum);
  return WB_OK;
}

wb_status wb_discover_screen(const wb_discover *w, int n, const int *cols, double max_abs_r,
                             int *kept_by, double *r_by, int *kept, wb_context *ctx) {
  if (!w || (n > 0 && (!cols || !kept_by)))
    return wb_fail(ctx, WB_ERR_NULL, "discover screen: NULL argument");
  if (!(max_abs_r > 0.0 && max_abs_r <= 1.0))
    return wb_fail(ctx, WB_ERR_DOMAIN,
                   "discover screen: maximum correlation %g outside (0, 1]", max_abs_r);
  double *r = n > 0 ? malloc(sizeof *r * (size_t)n * (size_t)n) : NULL;
  if (n > 0 && !r) return wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  wb_status st = max_abs_r < 1.0 ? wb_discover_correlation(w, n, cols, r, ctx) : WB_OK;
  int nk = 0;
  for (int a = 0; st == WB_OK && a < n; a++) {
    /* the kept column it is most correlated with, if at or above the bound */
    int by = -1;
    double best = 0.0;
    for (int b = 0; max_abs_r < 1.0 && b < a; b++) {
      const double c = r[(size_t)a * n + b];
      if (kept_by[b] < 0 && fabs(c) >= max_abs_r && fabs(c) > fabs(best)) {
        by = b;
        best = c;
      }
    }
    kept_by[a] = by;
    if (r_by) r_by[a] = by < 0 ? 0.0 : best;
    nk += by < 0;
  }
  free(r);
  if (kept) *kept = st == WB_OK ? nk : 0;
  return st;
}
