/* Compiler attributes shared by the library's sources. */
#ifndef WB_BASE_COMPILER_H
#define WB_BASE_COMPILER_H

/* Forced inline, for helpers whose constant arguments make each caller's
 * copy straight-line code (each use says what it measured). */
#if defined(__GNUC__)
#define WB_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define WB_ALWAYS_INLINE inline
#endif

#endif
