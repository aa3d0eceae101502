/* Zeroed large arrays on huge pages where granted (large_alloc.h). */
#define _DEFAULT_SOURCE /* madvise, MADV_HUGEPAGE (glibc) */
#include "base/large_alloc.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

enum { HUGE_PAGE = 1 << 21 };

void *wb_large_calloc(size_t count, size_t size) {
  if (size && count > SIZE_MAX / size) return NULL;
  const size_t bytes = count * size;
#ifdef MADV_HUGEPAGE
  if (bytes >= HUGE_PAGE) {
    void *p = NULL;
    if (posix_memalign(&p, HUGE_PAGE, bytes) != 0) return NULL;
    madvise(p, bytes, MADV_HUGEPAGE); /* advice: refused, the pages stay small */
    return memset(p, 0, bytes);
  }
#endif
  return calloc(count ? count : 1, size ? size : 1);
}
