/* Private: the sums of the discovery gathers (discover.c gather_columns):
 * a half's Gram entries as the sum of its groups' entries, added in the
 * groups' ascending order, so that a run's sums do not depend on how the
 * gathers read the store (the same to the bit, test_stretch_sum). */
#ifndef WB_STRETCH_SUM_H
#define WB_STRETCH_SUM_H

#include <stddef.h>

/* d[i] = ((src[0][off + i] + src[1][off + i]) + src[2][off + i]) + … for
 * i < len, k ≥ 1 sources added in their order -- the sums of copying the
 * first and adding the others one by one, to the bit -- four sources a
 * pass, so that their streams are read together and d is written once
 * per four (at full size the gathers above 800 columns took 12.7 s against
 * 18.8 s one source at a time). d overlaps no source. */
void stretch_sum(double *d, const double *const *src, int k, size_t off, size_t len);

#endif
