/* Elementary functions over arrays with SIMD (vmath.h).
 *
 * One kernel per function is written once as a macro over the vector width
 * (GCC/clang vector extensions) and instantiated for AVX2 + FMA (4 lanes)
 * and AVX-512F (8 lanes) under target attributes, so the library needs no
 * special compiler flags and runs anywhere; the processor's support is
 * asked at run time (__builtin_cpu_supports). The lanes take every branch
 * of the scalar formula and select per lane. Other compilers get the
 * portable libm loop only. */
#include "numerics/vmath.h"
#include "numerics/vmath_kernels.h"

#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__))
#define WB_VMATH_X86 1
#else
#define WB_VMATH_X86 0
#endif

/* ---- atan (vmath_kernels.h) ---- */

#if WB_VMATH_X86
/* The same formula on one double (the tails of the vector loops). */
static double cephes_atan(double x) {
  double a = fabs(x), y0 = 0.0, more = 0.0;
  if (a > ATAN_T3P8) {
    y0 = ATAN_PIO2;
    more = ATAN_MOREBITS;
    a = -1.0 / a;
  } else if (a > 0.66) {
    y0 = ATAN_PIO4;
    more = 0.5 * ATAN_MOREBITS;
    a = (a - 1.0) / (a + 1.0);
  }
  const double z = a * a;
  const double p = (((ATAN_P0 * z + ATAN_P1) * z + ATAN_P2) * z + ATAN_P3) * z + ATAN_P4;
  const double q = ((((z + ATAN_Q0) * z + ATAN_Q1) * z + ATAN_Q2) * z + ATAN_Q3) * z + ATAN_Q4;
  const double r = y0 + ((a * (z * p / q) + a) + more);
  return copysign(r, x);
}

/* An array loop over W-lane vectors under a target attribute. */
#define DEFINE_ARRAY_LOOP(name, W, isa, KERNEL, scalar)                             \
  __attribute__((target(isa))) static void name(int n, const double *x, double *y) { \
    typedef double vd __attribute__((vector_size(8 * (W))));                           \
    typedef long long vl __attribute__((vector_size(8 * (W))));                        \
    int i = 0;                                                                         \
    for (; i + (W) <= n; i += (W)) {                                                   \
      vd v, r;                                                                         \
      memcpy(&v, x + i, sizeof v);                                                     \
      KERNEL(vd, vl, v, r);                                                            \
      memcpy(y + i, &r, sizeof r);                                                     \
    }                                                                                  \
    for (; i < n; i++) y[i] = scalar(x[i]);                                            \
  }

DEFINE_ARRAY_LOOP(atan_avx2, 4, "avx2,fma", ATAN_KERNEL, cephes_atan)
DEFINE_ARRAY_LOOP(atan_avx512, 8, "avx512f", ATAN_KERNEL, cephes_atan)
#endif

/* ---- sin and cos together (vmath_kernels.h) ---- */

#if WB_VMATH_X86
static void cephes_sincos(double x, double *sn, double *cs) {
  const double a = fabs(x);
  if (!(a < SC_LIMIT)) {
    *sn = sin(x);
    *cs = cos(x);
    return;
  }
  long long j = (long long)(a * SC_FOPI);
  j = (j + 1) & ~1LL;
  const double y = (double)j;
  j &= 7;
  const double z = ((a - y * SC_DP1) - y * SC_DP2) - y * SC_DP3, zz = z * z;
  const double ps = z + z * zz * (((((SC_S0 * zz + SC_S1) * zz + SC_S2) * zz + SC_S3) * zz + SC_S4) * zz + SC_S5);
  const double pc = 1.0 - 0.5 * zz + zz * zz * (((((SC_C0 * zz + SC_C1) * zz + SC_C2) * zz + SC_C3) * zz + SC_C4) * zz + SC_C5);
  const int swap = (j & 3) == 2; /* octants 2, 6: sin takes the cosine polynomial */
  const double s = swap ? pc : ps, c = swap ? ps : pc;
  *sn = (j > 3) != (x < 0.0) ? -s : s;
  *cs = (j > 3) != ((j & 3) > 1) ? -c : c;
}


/* The sincos array loop over W-lane vectors; a vector with a lane at or
 * above SC_LIMIT (or NaN) goes to the scalar function. */
#define DEFINE_SINCOS_LOOP(name, W, isa)                                               \
  __attribute__((target(isa))) static void name(int n, const double *x, double *sn,    \
                                                double *cs) {                          \
    typedef double vd __attribute__((vector_size(8 * (W))));                           \
    typedef long long vl __attribute__((vector_size(8 * (W))));                        \
    int i = 0;                                                                         \
    for (; i + (W) <= n; i += (W)) {                                                   \
      vd v, s, c;                                                                      \
      memcpy(&v, x + i, sizeof v);                                                     \
      const vd a = (vd)((vl)v & ~(vl)(-(vd){0}));                                      \
      const vl ok = (vl)(a < SC_LIMIT);                                                \
      long long all = -1;                                                              \
      for (int l = 0; l < (W); l++) all &= ok[l];                                      \
      if (!all) {                                                                      \
        for (int l = 0; l < (W); l++) cephes_sincos(x[i + l], &sn[i + l], &cs[i + l]); \
        continue;                                                                      \
      }                                                                                \
      SINCOS_KERNEL(vd, vl, v, s, c);                                                  \
      memcpy(sn + i, &s, sizeof s);                                                    \
      memcpy(cs + i, &c, sizeof c);                                                    \
    }                                                                                  \
    for (; i < n; i++) cephes_sincos(x[i], &sn[i], &cs[i]);                            \
  }

DEFINE_SINCOS_LOOP(sincos_avx2, 4, "avx2,fma")
DEFINE_SINCOS_LOOP(sincos_avx512, 8, "avx512f")
#endif

static void sincos_portable(int n, const double *x, double *sn, double *cs) {
  for (int i = 0; i < n; i++) {
    sn[i] = sin(x[i]);
    cs[i] = cos(x[i]);
  }
}

static void atan_portable(int n, const double *x, double *y) {
  for (int i = 0; i < n; i++) y[i] = atan(x[i]);
}

/* ---- dispatch ----------------------------------------------------------------- */

static atomic_int active_level = -1; /* -1: not chosen yet */

wb_simd_level wb_simd_available(void) {
#if WB_VMATH_X86
  if (__builtin_cpu_supports("avx512f")) return WB_SIMD_AVX512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return WB_SIMD_AVX2;
#endif
  return WB_SIMD_PORTABLE;
}

wb_simd_level wb_simd_force(wb_simd_level level) {
  const wb_simd_level top = wb_simd_available();
  if ((int)level < 0) level = WB_SIMD_PORTABLE;
  if (level > top) level = top;
  atomic_store(&active_level, (int)level);
  return level;
}

wb_simd_level wb_simd_parse(const char *name) {
  if (name && (!strcmp(name, "off") || !strcmp(name, "portable") || !strcmp(name, "0")))
    return WB_SIMD_PORTABLE;
  if (name && !strcmp(name, "avx2")) return WB_SIMD_AVX2;
  return WB_SIMD_AVX512;
}

/* The environment's WB_SIMD, or the best available. */
static wb_simd_level chosen_level(void) {
  const wb_simd_level want = wb_simd_parse(getenv("WB_SIMD"));
  const wb_simd_level top = wb_simd_available();
  return want < top ? want : top;
}

wb_simd_level wb_simd_active(void) {
  int level = atomic_load(&active_level);
  if (level < 0) {
    level = (int)chosen_level();
    atomic_store(&active_level, level);
  }
  return (wb_simd_level)level;
}

const char *wb_simd_name(wb_simd_level level) {
  switch (level) {
  case WB_SIMD_AVX2: return "avx2";
  case WB_SIMD_AVX512: return "avx512";
  case WB_SIMD_PORTABLE: break;
  }
  return "portable";
}

void wb_vatan(int n, const double *x, double *y) {
  switch (wb_simd_active()) {
#if WB_VMATH_X86
  case WB_SIMD_AVX512: atan_avx512(n, x, y); return;
  case WB_SIMD_AVX2: atan_avx2(n, x, y); return;
#endif
  default: atan_portable(n, x, y); return;
  }
}

void wb_vsincos(int n, const double *x, double *sn, double *cs) {
  switch (wb_simd_active()) {
#if WB_VMATH_X86
  case WB_SIMD_AVX512: sincos_avx512(n, x, sn, cs); return;
  case WB_SIMD_AVX2: sincos_avx2(n, x, sn, cs); return;
#endif
  default: sincos_portable(n, x, sn, cs); return;
  }
}
