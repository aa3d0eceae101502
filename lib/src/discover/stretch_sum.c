/* Sums of group Gram stretches in the groups' order (stretch_sum.h). */
#include "discover/stretch_sum.h"

#include <string.h>

void stretch_sum(double *restrict d, const double *const *src, int k, size_t off,
                 size_t len) {
  int g;
  if (k >= 4) {
    const double *restrict s0 = src[0] + off, *restrict s1 = src[1] + off,
                           *restrict s2 = src[2] + off, *restrict s3 = src[3] + off;
    for (size_t i = 0; i < len; i++) d[i] = ((s0[i] + s1[i]) + s2[i]) + s3[i];
    g = 4;
  } else {
    memcpy(d, src[0] + off, sizeof *d * len);
    g = 1;
  }
  for (; g + 4 <= k; g += 4) {
    const double *restrict s0 = src[g] + off, *restrict s1 = src[g + 1] + off,
                           *restrict s2 = src[g + 2] + off, *restrict s3 = src[g + 3] + off;
    for (size_t i = 0; i < len; i++) d[i] = (((d[i] + s0[i]) + s1[i]) + s2[i]) + s3[i];
  }
  for (; g < k; g++) {
    const double *restrict s0 = src[g] + off;
    for (size_t i = 0; i < len; i++) d[i] += s0[i];
  }
}
