/* Private: the arithmetic of the representative-mode features and of a
 * step's outputs written once over the element type, for the scalar terms
 * (qsm_terms.c, qsm_eval.c: double) and the batch's lanes
 * (qsm_batch_lanes_impl.h: GCC/clang vectors of doubles, with which a
 * double mixes in every operator). Each macro is the expression of the
 * scalar path as it stood, operand for operand, so the scalar bits do not
 * move (golden_hash). Arguments are evaluated as often as they appear:
 * pass plain values. */
#ifndef WB_QSM_FORMULAS_H
#define WB_QSM_FORMULAS_H

/* The C_L basis (App. B, C¹ at α = 0): a = |α|, s = sign α (±1). */
#define QSM_CL0(a, s) ((s) * (a) * ((a) - 1.57079632679489661923))
#define QSM_CL1(a, s) ((s) * (a) * (a) * ((a) - 1.57079632679489661923))

/* A shape (∬ d, ∬ x d, ∬ y d) scaled by c as the triple (φ, m_x, m_y). */
#define QSM_SHAPE_F(c, I0) ((c) * (I0))
#define QSM_SHAPE_MX(c, Iy) ((c) * (Iy))
#define QSM_SHAPE_MY(c, Ix) (-(c) * (Ix))

/* tc (App. B): ½ρ C_L-basis cos α; td: ½ρ sin³α. */
#define QSM_TC_K(rho, cl, cos_a) (0.5 * (rho) * (cl) * (cos_a))
#define QSM_TD_K(rho, sn) (0.5 * (rho) * (sn) * (sn) * (sn))

/* The Wagner terms (App. D): S = ½ρ sign(a) sqrt(L|a|) S_w, and the
 * coefficients of f_tc,Wg (cl, cle: a C_L basis element at t and t_eq)
 * and f_td,Wg (flows f, fe with fields speed, sin_a, cos_a). */
#define QSM_WG_S(rho, k, M00) (0.5 * (rho) * (k) * (M00))
#define QSM_TC_WG_K(S, f, fe, cl, cle) ((S) * ((fe).speed * (cle) - (f).speed * (cl)) * (f).cos_a)
#define QSM_TD_WG_K(S, f, fe)                                                                  \
  ((S) * ((fe).speed * (fe).sin_a * (fe).sin_a - (f).speed * (f).sin_a * (f).sin_a) * (f).sin_a)

/* rc (App. B, App. D): the triple of c_b S_b + c_f S_f, moments (S0, S1,
 * S2) of the v_b part and (T0, T1, T2) of the ω_z part. */
#define QSM_RC_F(cb, cf, S0, T0) ((cb) * (S0) + (cf) * (T0))
#define QSM_RC_M(cb, cf, S1, T1) ((cb) * (S1) + (cf) * (T1))
#define QSM_RC_MY(cb, cf, S2, T2) (-((cb) * (S2) + (cf) * (T2)))

/* rd: ½ρ ω|ω|; rc_Wg: ρ (ω(t_eq) − ω) sign(a) sqrt(L|a|) (App. D). */
#define QSM_RD_K(rho, w, aw) (0.5 * (rho) * (w) * (aw))
#define QSM_RC_WG_K(rho, we, w, k) ((rho) * ((we) - (w)) * (k))

/* am (qsm_terms.c am_features): k = −π/4 ρ times the moments of
 * a + k_z y, and π/4 ρ ψ_y. */
#define QSM_AM_TRANS(k, az, kz, S0, S1) ((k) * ((az) * (S0) + (kz) * (S1)))
#define QSM_AM_ROT_K(rho, psi_y) (0.25 * WB_PI * (rho) * (psi_y))

/* quad_form (qsm_eval.c): the coefficients of q(x, y) = A + Bx + Cy + Dx²
 * + Exy + Fy² from the in-plane (a0 + b0 x + c0 y) and normal (a1 + b1 x
 * + c1 y) velocity components. */
#define QSM_QUAD_FORM(k, a0, b0, c0, a1, b1, c1)                                                \
  do {                                                                                         \
    (k)[0] = (a0) * (a0) + (a1) * (a1);                                                        \
    (k)[1] = 2 * ((a0) * (b0) + (a1) * (b1));                                                  \
    (k)[2] = 2 * ((a0) * (c0) + (a1) * (c1));                                                  \
    (k)[3] = (b0) * (b0) + (b1) * (b1);                                                        \
    (k)[4] = 2 * ((b0) * (c0) + (b1) * (c1));                                                  \
    (k)[5] = (c0) * (c0) + (c1) * (c1);                                                        \
  } while (0)
/* Σ_e k_e w_e by velocity part: all six, bd (A), cp (Bx + Cy), fl (the rest). */
#define QSM_QUAD_ALL(k, w)                                                                     \
  ((k)[0] * (w)[0] + (k)[1] * (w)[1] + (k)[2] * (w)[2] + (k)[3] * (w)[3] + (k)[4] * (w)[4] +   \
   (k)[5] * (w)[5])
#define QSM_QUAD_BD(k, w) ((k)[0] * (w)[0])
#define QSM_QUAD_CP(k, w) ((k)[1] * (w)[1] + (k)[2] * (w)[2])
#define QSM_QUAD_FL(k, w) ((k)[3] * (w)[3] + (k)[4] * (w)[4] + (k)[5] * (w)[5])

/* A step's β sum of one term (qsm_eval.c step_outputs): 0 + makes a −0
 * sum +0; a term has one or two β. */
#define QSM_BETA_SUM(sum, smx, smy, n, b, pf, px, py)                                          \
  do {                                                                                         \
    (sum) = 0.0 + (b)[0] * (pf)[0], (smx) = (b)[0] * (px)[0], (smy) = (b)[0] * (py)[0];        \
    if ((n) == 2) {                                                                            \
      (sum) += (b)[1] * (pf)[1];                                                               \
      (smx) += (b)[1] * (px)[1];                                                               \
      (smy) += (b)[1] * (py)[1];                                                               \
    }                                                                                          \
  } while (0)

/* Rate of work on the air −(F · v_b + M · ω) with F = (0, 0, F_z), M_z = 0. */
#define QSM_POWER(F, vb, w, Mx, My) (-((F) * (vb)[2] + (Mx) * (w)[0] + (My) * (w)[1]))

/* 3-vectors (base/wb_math.h): y = A x, c = a × b, a · b, written for any
 * element type. */
#define QSM_MATVEC3(A, x, y)                                                                   \
  do {                                                                                         \
    (y)[0] = (A)[0] * (x)[0] + (A)[1] * (x)[1] + (A)[2] * (x)[2];                              \
    (y)[1] = (A)[3] * (x)[0] + (A)[4] * (x)[1] + (A)[5] * (x)[2];                              \
    (y)[2] = (A)[6] * (x)[0] + (A)[7] * (x)[1] + (A)[8] * (x)[2];                              \
  } while (0)
#define QSM_CROSS3(a, b, c)                                                                    \
  do {                                                                                         \
    (c)[0] = (a)[1] * (b)[2] - (a)[2] * (b)[1];                                                \
    (c)[1] = (a)[2] * (b)[0] - (a)[0] * (b)[2];                                                \
    (c)[2] = (a)[0] * (b)[1] - (a)[1] * (b)[0];                                                \
  } while (0)
#define QSM_DOT3(a, b) ((a)[0] * (b)[0] + (a)[1] * (b)[1] + (a)[2] * (b)[2])

#endif
