/* Private: the vector kernels of vmath.c as macros over the vector type, for
 * code that keeps its values in registers across several functions (the
 * batch's lanes, qsm_batch_lanes.c). vd: W doubles, vl: W 64-bit integers
 * (GCC/clang vector extensions); the caller compiles them under its target
 * attribute. Accuracy as vmath.h states: Cephes, ~2e-16 relative. */
#ifndef WB_VMATH_KERNELS_H
#define WB_VMATH_KERNELS_H

/* ---- atan: Cephes atan.c (S. L. Moshier), relative error ~2e-16 on IEEE
 * doubles. Reduction: |x| > tan 3π/8 → π/2 + atan(−1/|x|); |x| > 0.66 →
 * π/4 + atan((|x| − 1)/(|x| + 1)); then x + x z P(z)/Q(z), z = x². ---- */

#define ATAN_T3P8 2.41421356237309504880
#define ATAN_PIO2 1.57079632679489661923
#define ATAN_PIO4 0.78539816339744830962
#define ATAN_MOREBITS 6.123233995736765886130e-17
#define ATAN_P0 -8.750608600031904122785e-1
#define ATAN_P1 -1.615753718733365076637e1
#define ATAN_P2 -7.500855792314704667340e1
#define ATAN_P3 -1.228866684490136173410e2
#define ATAN_P4 -6.485021904942025371773e1
#define ATAN_Q0 2.485846490142306297962e1
#define ATAN_Q1 1.650270098316988542046e2
#define ATAN_Q2 4.328810604912902668951e2
#define ATAN_Q3 4.853903996359136964868e2
#define ATAN_Q4 1.945506571482613964425e2

/* The vector kernel for vd (W doubles) and vl (W 64-bit integers): SEL
 * picks a where the mask m is all ones, else b. */
#define SEL(vd, vl, m, a, b) ((vd)(((vl)(a) & (m)) | ((vl)(b) & ~(m))))
#define ATAN_KERNEL(vd, vl, x, out)                                                    \
  do {                                                                                 \
    const vl sign_ = (vl)(x) & (vl)(-(vd){0});                                    \
    const vd a_ = (vd)((vl)(x) & ~(vl)(-(vd){0}));                                \
    const vl big_ = (vl)(a_ > ATAN_T3P8), mid_ = (vl)(a_ > 0.66) & ~big_;              \
    const vd zero_ = (vd){0};                                                          \
    /* −1 / a, (a − 1) / (a + 1) or a / 1 (exact): one division */                    \
    const vd num_ = SEL(vd, vl, big_, zero_ - 1.0, SEL(vd, vl, mid_, a_ - 1.0, a_));    \
    const vd den_ = SEL(vd, vl, big_, a_, SEL(vd, vl, mid_, a_ + 1.0, zero_ + 1.0));   \
    const vd xr_ = num_ / den_;                                                        \
    const vd y0_ = SEL(vd, vl, big_, zero_ + ATAN_PIO2, SEL(vd, vl, mid_, zero_ + ATAN_PIO4, zero_)); \
    const vd more_ = SEL(vd, vl, big_, zero_ + ATAN_MOREBITS,                          \
                         SEL(vd, vl, mid_, zero_ + 0.5 * ATAN_MOREBITS, zero_));       \
    const vd z_ = xr_ * xr_;                                                           \
    const vd p_ = (((ATAN_P0 * z_ + ATAN_P1) * z_ + ATAN_P2) * z_ + ATAN_P3) * z_ + ATAN_P4; \
    const vd q_ = ((((z_ + ATAN_Q0) * z_ + ATAN_Q1) * z_ + ATAN_Q2) * z_ + ATAN_Q3) * z_ + ATAN_Q4; \
    const vd r_ = y0_ + ((xr_ * (z_ * p_ / q_) + xr_) + more_);                        \
    (out) = (vd)((vl)r_ | sign_);                                                      \
  } while (0)


/* ---- sin and cos together: Cephes sin.c (S. L. Moshier), relative error
 * ~2e-16 for |x| below ~1e9 (the reduction by π/4 in three parts DP1..3).
 * j = the octant (made even, with its y); both polynomials on the reduced
 * z, then swapped and signed by the octant. ---- */

#define SC_FOPI 1.27323954473516268615 /* 4/π */
#define SC_DP1 7.85398125648498535156e-1
#define SC_DP2 3.77489470793079817668e-8
#define SC_DP3 2.69515142907905952645e-15
#define SC_S0 1.58962301576546568060e-10
#define SC_S1 -2.50507477628578072866e-8
#define SC_S2 2.75573136213857245213e-6
#define SC_S3 -1.98412698295895385996e-4
#define SC_S4 8.33333333332211858878e-3
#define SC_S5 -1.66666666666666307295e-1
#define SC_C0 -1.13585365213876817300e-11
#define SC_C1 2.08757008419747316778e-9
#define SC_C2 -2.75573141792967388112e-7
#define SC_C3 2.48015872888517045348e-5
#define SC_C4 -1.38888888888730564116e-3
#define SC_C5 4.16666666666665929218e-2

/* Below this |x| the three-part reduction holds (and the octant fits a
 * long long); above, and for inf and NaN, libm. */
#define SC_LIMIT 1e9

/* cephes_sincos on W lanes (every |x| below SC_LIMIT). */
#define SINCOS_KERNEL(vd, vl, x, s_out, c_out)                                         \
  do {                                                                                 \
    const vl signbit_ = (vl)(-(vd){0});                                                \
    const vd a_ = (vd)((vl)(x) & ~signbit_);                                           \
    vl j_ = __builtin_convertvector(a_ * SC_FOPI, vl);                                 \
    j_ = (j_ + 1) & -2;                                                                \
    const vd y_ = __builtin_convertvector(j_, vd);                                     \
    j_ &= 7;                                                                           \
    const vd z_ = ((a_ - y_ * SC_DP1) - y_ * SC_DP2) - y_ * SC_DP3, zz_ = z_ * z_;     \
    const vd ps_ = z_ + z_ * zz_ * (((((SC_S0 * zz_ + SC_S1) * zz_ + SC_S2) * zz_ + SC_S3) * zz_ + SC_S4) * zz_ + SC_S5); \
    const vd pc_ = 1.0 - 0.5 * zz_ + zz_ * zz_ * (((((SC_C0 * zz_ + SC_C1) * zz_ + SC_C2) * zz_ + SC_C3) * zz_ + SC_C4) * zz_ + SC_C5); \
    const vl swap_ = (vl)((j_ & 3) == 2), hi_ = (vl)(j_ > 3);                          \
    const vd s_ = SEL(vd, vl, swap_, pc_, ps_), c_ = SEL(vd, vl, swap_, ps_, pc_);     \
    const vl ns_ = (hi_ ^ ((vl)(x) >> 63)) & signbit_;                                 \
    const vl nc_ = (hi_ ^ (vl)((j_ & 3) > 1)) & signbit_;                              \
    (s_out) = (vd)((vl)s_ ^ ns_);                                                      \
    (c_out) = (vd)((vl)c_ ^ nc_);                                                      \
  } while (0)

#endif
