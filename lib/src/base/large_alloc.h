/* Private: zeroed arrays of many megabytes that a pass writes at once (the
 * discovery's group Grams and blocks). Each 4 KB page of fresh memory costs
 * a page fault on its first write; on Linux these arrays ask for
 * transparent huge pages (madvise MADV_HUGEPAGE: 2 MB, 512 times fewer
 * faults) where the system grants them on request. Measured on the
 * 2-core development VM (THP "madvise", load average 11, CPU times): in a
 * 60,000-row, 1,510-column Gram pass, copying the 8 packed group Grams
 * (72 MB) into a fresh array took 0.18 s with 4 KB pages, 0.008 s with
 * huge pages, and the whole pass 3.25 s instead of 3.49 s. Elsewhere the
 * advice is left out and this is calloc. Free with free(). */
#ifndef WB_LARGE_ALLOC_H
#define WB_LARGE_ALLOC_H

#include <stddef.h>

/* count × size bytes, 2 MB-aligned when large; NULL on overflow or no
 * memory. wb_large_malloc leaves them as they are, for arrays that are
 * written before they are read. */
void *wb_large_calloc(size_t count, size_t size);
void *wb_large_malloc(size_t count, size_t size);

#endif
