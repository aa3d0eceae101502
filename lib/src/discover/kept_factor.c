/* The kept single-precision factor's solve (discover/kept_factor.h). */
#include "discover/kept_factor.h"

#include <cblas.h>

static const float *column(const double *A, int m, int j) {
  return kept_column((double *)A, m, j);
}

void kept_factor_solve(const double *A, int m, const double *d, int blocked, float *x) {
  const int ld = 2 * (m + 1), bs = blocked ? KEPT_FACTOR_BLOCK : m;
  float y[KEPT_FACTOR_BLOCK];
  /* Uᵀ: block j0 … j1 − 1 takes y[k] = (column j1 − 1 − k's first j0 entries) · x */
  for (int j0 = 0; j0 < m; j0 += bs) {
    const int j1 = m - j0 > bs ? j0 + bs : m;
    if (j0 > 0)
      cblas_sgemv(CblasColMajor, CblasTrans, j0, j1 - j0, 1.0f, column(A, m, j1 - 1), ld, x, 1,
                  0.0f, y, 1);
    for (int j = j0; j < j1; j++) {
      const float above = j0 > 0 ? y[j1 - 1 - j] : 0.0f;
      x[j] = (float)((x[j] - above - cblas_sdot(j - j0, column(A, m, j) + j0, 1, x + j0, 1)) /
                     d[j]);
    }
  }
  /* U: a block's triangle, then x[0, j0) −= its columns above it times its x */
  for (int j1 = m; j1 > 0;) {
    const int j0 = j1 > bs ? j1 - bs : 0;
    for (int j = j1 - 1; j >= j0; j--) {
      x[j] = (float)(x[j] / d[j]);
      cblas_saxpy(j - j0, -x[j], column(A, m, j) + j0, 1, x + j0, 1);
    }
    if (j0 > 0) {
      for (int k = 0; k < j1 - j0; k++) y[k] = x[j1 - 1 - k];
      cblas_sgemv(CblasColMajor, CblasNoTrans, j0, j1 - j0, -1.0f, column(A, m, j1 - 1), ld, y,
                  1, 1.0f, x, 1);
    }
    j1 = j0;
  }
}
