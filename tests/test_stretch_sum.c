/* The gathers' sums (discover/stretch_sum.h): for 1 to 13 sources, at
 * several lengths and offsets, the same to the bit as copying the first
 * source and adding the others one by one in their order, on values whose
 * sums depend on that order (checked: the reverse order differs); the
 * entries around the stretch are not written. */
#include "test_util.h"

#include <string.h>

#include "discover/stretch_sum.h"

enum { MAX_SOURCES = 13, SOURCE_LEN = 200, PAD = 3 };

static void test_order(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(5);
  assert_non_null(ctx);
  static double store[MAX_SOURCES][SOURCE_LEN];
  for (int g = 0; g < MAX_SOURCES; g++)
    for (int i = 0; i < SOURCE_LEN; i++) /* magnitudes 1e-8 … 1e8: rounding depends on order */
      store[g][i] = wb_uniform(ctx, -1.0, 1.0) * pow(10.0, wb_uniform(ctx, -8.0, 8.0));
  const size_t lens[] = {0, 1, 3, 4, 5, 17, 150}, offs[] = {0, 1, 37};
  int order_matters = 0;
  for (int k = 1; k <= MAX_SOURCES; k++)
    for (size_t a = 0; a < sizeof lens / sizeof *lens; a++)
      for (size_t b = 0; b < sizeof offs / sizeof *offs; b++) {
        const size_t len = lens[a], off = offs[b];
        const double *src[MAX_SOURCES];
        for (int g = 0; g < k; g++) src[g] = store[(g * 5) % MAX_SOURCES]; /* not in memory order */
        double d[SOURCE_LEN + 2 * PAD], want[SOURCE_LEN], reverse[SOURCE_LEN];
        for (size_t i = 0; i < len + 2 * PAD; i++) d[i] = -7.0;
        stretch_sum(d + PAD, src, k, off, len);
        for (size_t i = 0; i < len; i++) {
          want[i] = src[0][off + i];
          for (int g = 1; g < k; g++) want[i] += src[g][off + i];
          reverse[i] = src[k - 1][off + i];
          for (int g = k - 2; g >= 0; g--) reverse[i] += src[g][off + i];
          order_matters += reverse[i] != want[i];
          assert_true(d[PAD + i] == want[i]);
        }
        for (size_t i = 0; i < PAD; i++) {
          assert_true(d[i] == -7.0);
          assert_true(d[PAD + len + i] == -7.0);
        }
      }
  print_message("entries whose sum the reverse order changes: %d\n", order_matters);
  assert_true(order_matters > 100);
  wb_context_destroy(ctx);
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_order)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
