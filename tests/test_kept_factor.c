/* The kept single-precision factor of discovery's preconditioner
 * (discover/kept_factor.h): (UᵀU)⁻¹b, column by column and in blocks,
 * against the solve's definition (UᵀU x = b, the residual in double) at
 * column counts around the block size, and the two against each other;
 * the solve reads only the kept floats (the matrix's upper triangle, where
 * discovery keeps the training Gram, stays as it was). */
#include "test_util.h"

#include <string.h>

#include "discover/kept_factor.h"

/* A random well-conditioned U (unit-order diagonal d, off-diagonal entries
 * of 0.3 / √m) kept in A's strict lower triangle; A's upper triangle set
 * to a marker. */
static void fill_factor(wb_context *ctx, int m, double *A, double *d) {
  for (size_t k = 0; k < (size_t)m * (size_t)m; k++) A[k] = 7.0;
  for (int j = 0; j < m; j++) {
    d[j] = wb_uniform(ctx, 1.0, 2.0);
    float *u = kept_column(A, m, j);
    for (int i = 0; i < j; i++) u[i] = (float)(wb_uniform(ctx, -0.3, 0.3) / sqrt((double)m));
  }
}

/* ‖UᵀU x − b‖ / ‖b‖, in double. */
static double relative_residual(const double *A, int m, const double *d, const float *x,
                                const double *b, double *t) {
  for (int j = 0; j < m; j++) { /* t = U x */
    t[j] = d[j] * x[j];
    for (int k = j + 1; k < m; k++) t[j] += (double)kept_column((double *)A, m, k)[j] * x[k];
  }
  double rr = 0.0, bb = 0.0;
  for (int j = 0; j < m; j++) { /* (Uᵀ t)_j − b_j */
    double s = d[j] * t[j];
    const float *u = kept_column((double *)A, m, j);
    for (int i = 0; i < j; i++) s += (double)u[i] * t[i];
    rr += (s - b[j]) * (s - b[j]);
    bb += b[j] * b[j];
  }
  return sqrt(rr / bb);
}

static void test_solve(void **state) {
  (void)state;
  const int sizes[] = {1, 2, KEPT_FACTOR_BLOCK - 1, KEPT_FACTOR_BLOCK, KEPT_FACTOR_BLOCK + 1,
                       3 * KEPT_FACTOR_BLOCK + 17, 1100};
  wb_context *ctx = wb_context_create(3);
  for (size_t s = 0; s < sizeof sizes / sizeof *sizes; s++) {
    const int m = sizes[s];
    double *A = malloc(sizeof(double) * ((size_t)m * (size_t)m + 3 * (size_t)m));
    float *x = malloc(sizeof(float) * 2 * (size_t)m);
    assert_non_null(A);
    assert_non_null(x);
    double *d = A + (size_t)m * (size_t)m, *b = d + m, *t = b + m;
    fill_factor(ctx, m, A, d);
    for (int j = 0; j < m; j++) b[j] = wb_uniform(ctx, -1.0, 1.0);
    double worst = 0.0;
    for (int blocked = 0; blocked < 2; blocked++) {
      float *xb = x + (size_t)blocked * (size_t)m;
      for (int j = 0; j < m; j++) xb[j] = (float)b[j];
      kept_factor_solve(A, m, d, blocked, xb);
      const double res = relative_residual(A, m, d, xb, b, t);
      assert_true(res < 2e-6); /* single precision: a few units of 6e-8 times √m */
      worst = fmax(worst, res);
    }
    for (int j = 0; j < m; j++) assert_close(x[m + j], x[j], 1e-6, 1e-5);
    for (int j = 0; j < m; j++)
      for (int i = 0; i <= j; i++) assert_true(A[(size_t)j * (size_t)m + (size_t)i] == 7.0);
    print_message("m = %4d: relative residual at most %.1e\n", m, worst);
    free(A);
    free(x);
  }
  wb_context_destroy(ctx);
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_solve)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
