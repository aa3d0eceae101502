/* Private: the first half's factor that discover.c keeps for the later
 * halves' preconditioner (keep_factor, keep_reduction), as floats in the
 * unused strict lower triangle of an m × m column-major double matrix A:
 * kept column j (j floats: the factor's column j above its diagonal, or
 * Householder vector j) in column m − 1 − j's place, from row m − j on.
 * Kept columns j + 1 and j are 2 (m + 1) floats apart, so kept columns
 * j1 − 1, …, j0 form a matrix with that leading dimension. */
#ifndef WB_KEPT_FACTOR_H
#define WB_KEPT_FACTOR_H

#include <stddef.h>

static inline float *kept_column(double *A, int m, int j) {
  return (float *)(A + (size_t)(m - 1 - j) * (size_t)m + (size_t)(m - j));
}

/* x ← (UᵀU)⁻¹x, U upper triangular with the kept columns above its
 * diagonal d (m doubles). blocked ≠ 0: in blocks of KEPT_FACTOR_BLOCK
 * columns, each block's part above its rows by one sgemv, its triangle
 * column by column (the sgemv streams what the column-by-column solve
 * reads in m short stretches; best on one OpenBLAS thread, discover.c
 * precondition); 0: column by column. */
enum { KEPT_FACTOR_BLOCK = 256 };
void kept_factor_solve(const double *A, int m, const double *d, int blocked, float *x);

#endif
