/* Zeroed large arrays on huge pages where granted (large_alloc.h). */
#define _DEFAULT_SOURCE /* madvise, MADV_HUGEPAGE (glibc) */
#include "base/large_alloc.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

enum { HUGE_PAGE = 1 << 21 };

/* bytes on huge pages where granted, or NULL where the array is small or
 * the advice does not exist (*failed: out of memory). */
static void *huge_alloc(size_t bytes, int *failed) {
  *failed = 0;
#ifdef MADV_HUGEPAGE
  if (bytes >= HUGE_PAGE) {
    void *p = NULL;
    if (posix_memalign(&p, HUGE_PAGE, bytes) != 0) {
      *failed = 1;
      return NULL;
    }
    madvise(p, bytes, MADV_HUGEPAGE); /* advice: refused, the pages stay small */
    return p;
  }
#endif
  (void)bytes;
  return NULL;
}

void *wb_large_calloc(size_t count, size_t size) {
  if (size && count > SIZE_MAX / size) return NULL;
  const size_t bytes = count * size;
  int failed;
  void *p = huge_alloc(bytes, &failed);
  if (p) return memset(p, 0, bytes);
  return failed ? NULL : calloc(count ? count : 1, size ? size : 1);
}

void *wb_large_malloc(size_t count, size_t size) {
  if (size && count > SIZE_MAX / size) return NULL;
  const size_t bytes = count * size;
  int failed;
  void *p = huge_alloc(bytes, &failed);
  return p || failed ? p : malloc(bytes ? bytes : 1);
}
