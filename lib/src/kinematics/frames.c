/* Frames, rotations and the wing state (paper Sec. II A).
 *
 * The orientation is a chain of seven elementary rotations,
 *   R_g,w = R3(yaw) R2(pitch) R1(roll) · R2(π/2 − θ_SP) R1(θ_pos) R3(θ_ele) R2(θ_fea)
 *           `------- R_g,b -------'     `-------------- R_b,w = M --------------'
 * and every kinematic quantity follows from one recursion over such a chain.
 * For R_k = R_{k−1} Q_k with Q_k = R_a(φ_k), the angular velocity and its
 * time derivative in frame-k components are
 *   Ω_k = Q_kᵀ Ω_{k−1} + φ̇_k e_a,
 *   Ψ_k = Q_kᵀ Ψ_{k−1} + (Q_kᵀ Ω_{k−1}) × φ̇_k e_a + φ̈_k e_a.
 * Run over the four wing joints from zero, Ω is the paper's explicit formula
 * for ω_b,w written in nested (Horner) form.
 *
 * Two implementations of that one sequence of steps, sharing the chain table
 * and the input handling:
 *   - wb_wing_state_tangent runs it on dual numbers (value, directional
 *     derivative along dpose);
 *   - wb_wing_state_compute runs it on plain doubles, with each joint's axis
 *     fixed at compile time so only the four non-trivial entries of R_a(φ)
 *     are touched, and with the body joints and hinge terms dropped when the
 *     body neither is tilted nor turns (hover, the paper's training set).
 * Every operation of the plain path is the value part of a dual operation, in
 * the same order; the operations it leaves out multiply by an exact 0 or 1 or
 * add an exact 0. The two paths therefore give the same state to the last bit
 * (up to the sign of zero results), which tests/test_frames.c checks. C has
 * no generics, so the small kernels exist once per number type.
 * The plain path runs in two halves, the chain through the stroke-plane
 * joint and then the wing joints, so that a body whose slots stay the same
 * over a wingbeat (wb_body_frame) has the first half computed once: the
 * same operations in the same order, so the same bits (tests/test_frames.c);
 * the QSM's table of the hawkmoth hover spends ~5% fewer instructions.
 * Cost per state: bench_kinematics kinematics.state_tangent_us_per_step
 * (the dual path), kinematics.state_only_hover_us_per_step (the plain path
 * for the hawkmoth hover: body at rest, four sin/cos pairs make up about two
 * thirds of it) and kinematics.state_only_moving_body_us_per_step (a
 * tilted, turning body); the dual path costs several plain ones.
 */
#include "base/compiler.h"
#include "wingbeat/frames.h"

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "base/wb_math.h"
#include "kinematics/kinematics_impl.h"

void wb_rot1(double theta, double R[9]) {
  double c = cos(theta), s = sin(theta);
  double m[9] = {1, 0, 0, 0, c, -s, 0, s, c};
  for (int i = 0; i < 9; i++) R[i] = m[i];
}

void wb_rot2(double theta, double R[9]) {
  double c = cos(theta), s = sin(theta);
  double m[9] = {c, 0, s, 0, 1, 0, -s, 0, c};
  for (int i = 0; i < 9; i++) R[i] = m[i];
}

void wb_rot3(double theta, double R[9]) {
  double c = cos(theta), s = sin(theta);
  double m[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
  for (int i = 0; i < 9; i++) R[i] = m[i];
}

/* ---- the chain, shared by both paths ---------------------------------------- */

enum { AXIS_X = 0, AXIS_Y = 1, AXIS_Z = 2 };
enum { BODY_JOINTS = 3, WING_JOINTS = 4, ALL_JOINTS = 7 };
/* The first joint after the stroke plane's (wb_body_frame): positional. */
enum { WING_START = BODY_JOINTS + 1 };

/* Joint k turns about `axis` by φ = offset + sign·θ, θ from pose slot `slot`
 * (angle, rate, acceleration). The stroke-plane joint R2(π/2 − θ_SP) turns at
 * −θ̇_SP (the paper's ω_b,w writes +θ̇_SP; the sign here makes ω_w the axial
 * vector of R_g,wᵀ Ṙ_g,w). */
typedef struct chain_link {
  int slot, axis;
  double offset, sign;
} chain_link;

static const chain_link CHAIN[ALL_JOINTS] = {
    {WB_POSE_YAW, AXIS_Z, 0.0, 1.0},         {WB_POSE_PITCH, AXIS_Y, 0.0, 1.0},
    {WB_POSE_ROLL, AXIS_X, 0.0, 1.0},        {WB_POSE_SP, AXIS_Y, 0.5 * WB_PI, -1.0},
    {WB_POSE_POS, AXIS_X, 0.0, 1.0},         {WB_POSE_ELE, AXIS_Z, 0.0, 1.0},
    {WB_POSE_FEA, AXIS_Y, 0.0, 1.0},
};

/* The left wing is the right wing of the world mirrored across x_g–z_g:
 * there roll, yaw and the lateral components of v_g, a_g change sign. */
static void mirror_pose(double p[WB_POSE_N]) {
  for (int i = 0; i < 3; i++) {
    p[WB_POSE_ROLL + i] = -p[WB_POSE_ROLL + i];
    p[WB_POSE_YAW + i] = -p[WB_POSE_YAW + i];
  }
  p[WB_POSE_VEL + 1] = -p[WB_POSE_VEL + 1];
  p[WB_POSE_ACC + 1] = -p[WB_POSE_ACC + 1];
}

/* wb_all_finite without a branch per element: a double is inf or NaN iff
 * its exponent bits are all set, i.e. iff adding one to its exponent field
 * carries into the sign bit. AND, 64-bit add and OR vectorize with SSE2 (a
 * 64-bit compare does not): load_inputs ~140 instead of ~330 instructions
 * per state (callgrind, hawkmoth); the per-element isfinite loop cost ~200
 * more. */
static inline int all_finite(const double *x, int n) {
  const uint64_t E = UINT64_C(0x7ff0000000000000), ONE = UINT64_C(1) << 52;
  uint64_t carry = 0;
  for (int i = 0; i < n; i++) {
    uint64_t u;
    memcpy(&u, &x[i], sizeof u);
    carry |= (u & E) + ONE;
  }
  return (carry >> 63) == 0;
}

/* Checked copies of the inputs, mirrored for the left wing. dpose_in and
 * dpose are both NULL or both not; a NULL hinge is the centre of mass. */
static wb_status load_inputs(const double *pose_in, const double *dpose_in,
                             wb_side side, const double *hinge_in,
                             double pose[WB_POSE_N], double *dpose,
                             double hinge[3]) {
  if (side != WB_RIGHT && side != WB_LEFT) return WB_ERR_DOMAIN;
  for (int i = 0; i < WB_POSE_N; i++) pose[i] = pose_in[i];
  for (int i = 0; i < 3; i++) hinge[i] = hinge_in ? hinge_in[i] : 0.0;
  if (dpose)
    for (int i = 0; i < WB_POSE_N; i++) dpose[i] = dpose_in[i];
  if (!all_finite(pose, WB_POSE_N) || (dpose && !all_finite(dpose, WB_POSE_N)) ||
      !all_finite(hinge, 3))
    return WB_ERR_NONFINITE;
  if (side == WB_LEFT) {
    mirror_pose(pose);
    if (dpose) mirror_pose(dpose);
  }
  return WB_OK;
}

/* ---- plain-double path (wb_wing_state_compute) ------------------------------ */

/* Forced inline: with constant flags each caller's copy is straight-line code. */
#define PLAIN_INLINE WB_ALWAYS_INLINE

/* Joint k on doubles: Q = R_a(φ) as cos φ, sin φ, with φ̇ and φ̈. */
typedef struct rot {
  double c, s, rate, acc;
} rot;

static inline rot rot_from(const double P[WB_POSE_N], int k, wb_joint_memo *memo) {
  const double *x = P + CHAIN[k].slot;
  const double sign = CHAIN[k].sign, phi = CHAIN[k].offset + sign * x[0];
  /* the same angle bit for bit has the same sine and cosine */
  double c, sn;
  if (memo)
    wb_joint_memo_sincos(memo, k, phi, &sn, &c);
  else
    wb_sincos(phi, &sn, &c);
  return (rot){c, sn, sign * x[1], sign * x[2]};
}

void wb_wing_joint_angles(const double pose[WB_POSE_N], wb_side side, double phi[7]) {
  double P[WB_POSE_N];
  for (int i = 0; i < WB_POSE_N; i++) P[i] = pose[i];
  if (side == WB_LEFT) mirror_pose(P);
  for (int k = 0; k < ALL_JOINTS; k++) phi[k] = CHAIN[k].offset + CHAIN[k].sign * P[CHAIN[k].slot];
}

void wb_joint_memo_set(wb_joint_memo *m, const double phi[7], const double sn[7],
                       const double cs[7]) {
  for (int k = 0; k < ALL_JOINTS; k++) {
    memcpy(&m->key[k], &phi[k], sizeof m->key[k]);
    m->c[k] = cs[k];
    m->s[k] = sn[k];
  }
}

void wb_joint_memo_init(wb_joint_memo *m) {
  /* a NaN's bits: no checked (finite) angle has them */
  for (int k = 0; k < ALL_JOINTS; k++) m->key[k] = UINT64_C(0x7ff8000000000001);
}

/* v ← Q_kᵀ v. R_a(φ) maps e_j → c e_j + s e_l, e_l → −s e_j + c e_l for the
 * cyclic successors j, l of a; component a stays. */
static inline void rot_apply_t(const rot q[], int k, double v[3]) {
  const int j = (CHAIN[k].axis + 1) % 3, l = (CHAIN[k].axis + 2) % 3;
  const double vj = v[j], vl = v[l];
  v[j] = q[k].c * vj + q[k].s * vl;
  v[l] = q[k].c * vl - q[k].s * vj;
}

/* v ← (Q_k0 ⋯ Q_k1−1)ᵀ v: with k1 = ALL_JOINTS a global (k0 = 0) or body
 * (k0 = BODY_JOINTS) vector in wing components. */
static inline void chain_apply_t(const rot q[], int k0, int k1, double v[3]) {
  for (int k = k0; k < k1; k++) rot_apply_t(q, k, v);
}

/* Row (a_j, a_l) ← (c a_j + s a_l, c a_l − s a_j). */
static inline void rot_turn_row(const rot *q, double *aj, double *al) {
  const double x = *aj, y = *al;
  *aj = q->c * x + q->s * y;
  *al = q->c * y - q->s * x;
}

/* A ← A Q_k (row-major): only columns j, l turn. */
static inline void rot_right_multiply(const rot q[], int k, double A[9]) {
  const int j = (CHAIN[k].axis + 1) % 3, l = (CHAIN[k].axis + 2) % 3;
  rot_turn_row(&q[k], &A[j], &A[l]);
  rot_turn_row(&q[k], &A[3 + j], &A[3 + l]);
  rot_turn_row(&q[k], &A[6 + j], &A[6 + l]);
}

/* R ← R Q_k0 ⋯ Q_k1−1. Unrolled, the axes are constants (GCC leaves the
 * six-joint loop rolled: 1815 instead of 2143 instructions per moving-body
 * state). */
static inline void chain_matrix_more(const rot q[], int k0, int k1, double R[9]) {
#pragma GCC unroll 8
  for (int k = k0; k < k1; k++) rot_right_multiply(q, k, R);
}

/* R = Q_k0 ⋯ Q_k1−1: with k1 = ALL_JOINTS R_g,w (k0 = 0) or R_b,w = R_g,w
 * for a level body. */
static inline void chain_matrix(const rot q[], int k0, int k1, double R[9]) {
  const int a = CHAIN[k0].axis, j = (a + 1) % 3, l = (a + 2) % 3;
  for (int i = 0; i < 9; i++) R[i] = 0.0;
  R[4 * a] = 1.0;
  R[4 * j] = R[4 * l] = q[k0].c;
  R[3 * j + l] = -q[k0].s;
  R[3 * l + j] = q[k0].s;
  chain_matrix_more(q, k0 + 1, k1, R);
}

/* Ω, Ψ (w, p) carried on over joints k0..k1−1 (recursion at the top of the
 * file): each joint turns them and adds Ω' × φ̇ e_a (two non-zero
 * components) and its own φ̇ e_a, φ̈ e_a. */
static inline void chain_rates_more(const rot q[], int k0, int k1, double w[3],
                                    double p[3]) {
  for (int k = k0; k < k1; k++) {
    const int a = CHAIN[k].axis, j = (a + 1) % 3, l = (a + 2) % 3;
    rot_apply_t(q, k, w);
    rot_apply_t(q, k, p);
    p[j] += w[l] * q[k].rate;
    p[l] -= w[j] * q[k].rate;
    p[a] += q[k].acc;
    w[a] += q[k].rate;
  }
}

/* Ω, Ψ of joints k0..k1−1 from rest: the first joint gives φ̇ e_a, φ̈ e_a. */
static inline void chain_rates(const rot q[], int k0, int k1, double w[3],
                               double p[3]) {
  for (int i = 0; i < 3; i++) w[i] = p[i] = 0.0;
  w[CHAIN[k0].axis] = q[k0].rate;
  p[CHAIN[k0].axis] = q[k0].acc;
  chain_rates_more(q, k0 + 1, k1, w, p);
}

/* The vectors carried along the chain (CHAIN_VECS): the rate recursion's
 * ω_b,w, ψ_b,w, v_g, a_g, and for a moving body ω_b, ψ_b and the hinge. */
#define CHAIN_VECS double *omega_bw, double *psi_bw, double *vg, double *ag, double *omega_b, \
                   double *psi_b, double *h

/* The vectors of a (mirrored) pose carried from rest through joints k0..k1−1
 * (k0 = 0 or BODY_JOINTS as moving_body): k1 = ALL_JOINTS gives them in wing
 * components, k1 = WING_START those of a wb_body_frame. moving_body = 0
 * when the body attitude and its rates are all zero: then R_g,b = I and
 * ω_b = ψ_b = 0 exactly, so the body joints and the hinge terms are left
 * out. */
static PLAIN_INLINE void chain_from_rest(const rot q[], const double P[WB_POSE_N],
                                         const double hinge[3], int moving_body, int k1,
                                         CHAIN_VECS) {
  const int k0 = moving_body ? 0 : BODY_JOINTS;
  /* ω_b,w (paper Sec. II A) and its rate, wing components. */
  chain_rates(q, BODY_JOINTS, k1, omega_bw, psi_bw);
  /* Body velocity and acceleration, global → wing components. */
  for (int i = 0; i < 3; i++) {
    vg[i] = P[WB_POSE_VEL + i];
    ag[i] = P[WB_POSE_ACC + i];
  }
  chain_apply_t(q, k0, k1, vg);
  chain_apply_t(q, k0, k1, ag);
  if (moving_body) {
    /* body rates in wing components */
    chain_rates(q, 0, BODY_JOINTS, omega_b, psi_b);
    chain_apply_t(q, BODY_JOINTS, k1, omega_b);
    chain_apply_t(q, BODY_JOINTS, k1, psi_b);
    for (int i = 0; i < 3; i++) h[i] = hinge[i];
    chain_apply_t(q, BODY_JOINTS, k1, h);
  }
}

/* The same vectors carried on from a body frame through the wing joints. */
static PLAIN_INLINE void chain_from_frame(const rot q[], int moving_body, CHAIN_VECS) {
  chain_rates_more(q, WING_START, ALL_JOINTS, omega_bw, psi_bw);
  chain_apply_t(q, WING_START, ALL_JOINTS, vg);
  chain_apply_t(q, WING_START, ALL_JOINTS, ag);
  if (moving_body) {
    chain_apply_t(q, WING_START, ALL_JOINTS, omega_b);
    chain_apply_t(q, WING_START, ALL_JOINTS, psi_b);
    chain_apply_t(q, WING_START, ALL_JOINTS, h);
  }
}

/* The wing state from the vectors in wing components (st->omega_bw and,
 * moving, st->omega_b already set). rates_only leaves ψ_w, a_b and R unset
 * (the compiler drops what only they need). */
static PLAIN_INLINE void state_finish(int moving_body, int rates_only, const double psi_bw[3],
                                      const double vg[3], const double ag[3],
                                      const double psi_b[3], const double h[3],
                                      wb_wing_state *st) {
  if (moving_body) {
    /* Body rates in wing components (M = R_b,w). With Mᵀ Ṁ = [ω_b,w]×,
     * d(Mᵀ Ω_b)/dt = Mᵀ Ψ_b + ω_b × ω_b,w, so ψ_w = dω_w/dt. */
    const double *omega_b = st->omega_b;
    double wxw[3];
    wb_cross3(omega_b, st->omega_bw, wxw);
    /* Pivot: R v_b = v_g + ω_b,g × R_g,b h, and its time derivative
     * a_g + ω̇_b,g × r + ω_b,g × (ω_b,g × r), in wing components. */
    double wxh[3], pxh[3], wwh[3];
    wb_cross3(omega_b, h, wxh);
    wb_cross3(psi_b, h, pxh);
    wb_cross3(omega_b, wxh, wwh);
    for (int i = 0; i < 3; i++) {
      st->omega[i] = omega_b[i] + st->omega_bw[i];
      st->v_b[i] = vg[i] + wxh[i];
      if (rates_only) continue;
      st->psi[i] = (psi_b[i] + wxw[i]) + psi_bw[i];
      st->a_b[i] = (ag[i] + pxh[i]) + wwh[i];
    }
  } else {
    for (int i = 0; i < 3; i++) {
      st->omega_b[i] = 0.0;
      st->omega[i] = st->omega_bw[i];
      st->v_b[i] = vg[i];
      if (rates_only) continue;
      st->psi[i] = psi_bw[i];
      st->a_b[i] = ag[i];
    }
  }
}

/* The wing state of one (mirrored) pose, on doubles. Called with constant
 * flags, so each case compiles to straight-line code. */
static PLAIN_INLINE void wing_state_plain(const double P[WB_POSE_N], const double hinge[3],
                                          int moving_body, int rates_only, wb_joint_memo *memo,
                                          wb_wing_state *st) {
  const int k0 = moving_body ? 0 : BODY_JOINTS;
  rot q[ALL_JOINTS];
  for (int k = k0; k < ALL_JOINTS; k++) q[k] = rot_from(P, k, memo);
  double psi_bw[3], vg[3], ag[3], psi_b[3], h[3];
  chain_from_rest(q, P, hinge, moving_body, ALL_JOINTS, st->omega_bw, psi_bw, vg, ag,
                  st->omega_b, psi_b, h);
  state_finish(moving_body, rates_only, psi_bw, vg, ag, psi_b, h, st);
  if (!rates_only) chain_matrix(q, k0, ALL_JOINTS, st->R);
}

/* Attitude, rates and accelerations of roll, pitch and yaw all zero. */
static int body_at_rest(const double P[WB_POSE_N]) {
  int rest = 1;
  for (int i = WB_POSE_ROLL; i < WB_POSE_YAW + 3; i++) rest &= P[i] == 0.0;
  return rest;
}

/* ---- dual-number path (wb_wing_state_tangent): value and derivative along
 * dpose ------------------------------------------------------------------------ */

typedef struct dual {
  double v, d;
} dual;

typedef struct dvec3 {
  dual c[3];
} dvec3;

static inline dual d_add(dual a, dual b) { return (dual){a.v + b.v, a.d + b.d}; }
static inline dual d_sub(dual a, dual b) { return (dual){a.v - b.v, a.d - b.d}; }
static inline dual d_mul(dual a, dual b) {
  return (dual){a.v * b.v, a.d * b.v + a.v * b.d};
}

static dvec3 v_add(dvec3 a, dvec3 b) {
  dvec3 r;
  for (int i = 0; i < 3; i++) r.c[i] = d_add(a.c[i], b.c[i]);
  return r;
}

static dvec3 v_cross(dvec3 a, dvec3 b) {
  dvec3 r;
  for (int i = 0; i < 3; i++) {
    int j = (i + 1) % 3, k = (i + 2) % 3;
    r.c[i] = d_sub(d_mul(a.c[j], b.c[k]), d_mul(a.c[k], b.c[j]));
  }
  return r;
}

/* x e_axis */
static dvec3 v_axis(int axis, dual x) {
  dvec3 r = {{{0, 0}, {0, 0}, {0, 0}}};
  r.c[axis] = x;
  return r;
}

static dvec3 v_load(const double *x, const double *dx) {
  dvec3 r;
  for (int i = 0; i < 3; i++) r.c[i] = (dual){x[i], dx[i]};
  return r;
}

static void v_store(dvec3 a, double x[3], double dx[3]) {
  for (int i = 0; i < 3; i++) {
    x[i] = a.c[i].v;
    dx[i] = a.c[i].d;
  }
}

/* ---- one joint of the chain: Q = R_axis(φ) with φ̇, φ̈ ---------------------- */

typedef struct joint {
  int axis; /* 0, 1, 2 for R1, R2, R3 */
  dual c, s, rate, acc;
} joint;

/* Joint from a pose slot (angle, rate, acceleration): φ = offset + sign·θ. */
static joint joint_from(int axis, const double *x, const double *dx,
                        double offset, double sign) {
  double phi = offset + sign * x[0], dphi = sign * dx[0];
  double c = cos(phi), s = sin(phi);
  return (joint){axis, {c, -s * dphi}, {s, c * dphi}, {sign * x[1], sign * dx[1]},
                 {sign * x[2], sign * dx[2]}};
}

/* Qᵀ v. R_a(φ) maps e_j → c e_j + s e_k, e_k → −s e_j + c e_k for the cyclic
 * successors j, k of a. */
static dvec3 joint_apply_t(const joint *q, dvec3 v) {
  int j = (q->axis + 1) % 3, k = (q->axis + 2) % 3;
  dvec3 r = v;
  r.c[j] = d_add(d_mul(q->c, v.c[j]), d_mul(q->s, v.c[k]));
  r.c[k] = d_sub(d_mul(q->c, v.c[k]), d_mul(q->s, v.c[j]));
  return r;
}

/* A ← A Q (row-major): columns j, k of A turn. */
static void joint_right_multiply(dual A[9], const joint *q) {
  int j = (q->axis + 1) % 3, k = (q->axis + 2) % 3;
  for (int r = 0; r < 3; r++) {
    dual aj = A[3 * r + j], ak = A[3 * r + k];
    A[3 * r + j] = d_add(d_mul(q->c, aj), d_mul(q->s, ak));
    A[3 * r + k] = d_sub(d_mul(q->c, ak), d_mul(q->s, aj));
  }
}

/* One step of the angular velocity / acceleration recursion (top of file). */
static void joint_step(const joint *q, dvec3 *omega, dvec3 *psi) {
  dvec3 w = joint_apply_t(q, *omega);
  dvec3 rate = v_axis(q->axis, q->rate);
  *psi = v_add(v_add(joint_apply_t(q, *psi), v_cross(w, rate)),
               v_axis(q->axis, q->acc));
  *omega = v_add(w, rate);
}

/* vᵀ applied through joints q[0..n−1]: (Q_0 ⋯ Q_{n−1})ᵀ v. */
static dvec3 chain_apply_t_dual(const joint *q, int n, dvec3 v) {
  for (int i = 0; i < n; i++) v = joint_apply_t(&q[i], v);
  return v;
}

/* ---- the wing state from the dual path --------------------------------------- */

static void evaluate_dual(const double P[WB_POSE_N], const double D[WB_POSE_N],
                          const double hinge[3], wb_wing_state *state,
                          wb_wing_state *ds) {
  joint q[ALL_JOINTS];
  for (int k = 0; k < ALL_JOINTS; k++)
    q[k] = joint_from(CHAIN[k].axis, P + CHAIN[k].slot, D + CHAIN[k].slot,
                      CHAIN[k].offset, CHAIN[k].sign);
  const joint *wing = q + BODY_JOINTS;
  const dvec3 zero = {{{0, 0}, {0, 0}, {0, 0}}};

  /* Body angular velocity and acceleration, body components. */
  dvec3 omega_bb = zero, psi_bb = zero;
  for (int i = 0; i < BODY_JOINTS; i++) joint_step(&q[i], &omega_bb, &psi_bb);

  /* ω_b,w (paper Sec. II A) and its rate, wing components. */
  dvec3 omega_bw = zero, psi_bw = zero;
  for (int i = 0; i < WING_JOINTS; i++) joint_step(&wing[i], &omega_bw, &psi_bw);

  /* Body rates in wing components (M = R_b,w). With Mᵀ Ṁ = [ω_b,w]×,
   * d(Mᵀ Ω_b)/dt = Mᵀ Ψ_b + ω_b × ω_b,w, so ψ_w = dω_w/dt (the paper's
   * ψ_w = R_g,wᵀ d(R_g,w ω_w)/dt equals the rate of the wing components). */
  dvec3 omega_b = chain_apply_t_dual(wing, WING_JOINTS, omega_bb);
  dvec3 psi_b = chain_apply_t_dual(wing, WING_JOINTS, psi_bb);
  dvec3 omega = v_add(omega_b, omega_bw);
  dvec3 psi = v_add(v_add(psi_b, v_cross(omega_b, omega_bw)), psi_bw);

  /* Pivot: R v_b = v_g + ω_b,g × R_g,b h, and its time derivative
   * a_g + ω̇_b,g × r + ω_b,g × (ω_b,g × r), all taken to wing components. */
  const double zero3[3] = {0, 0, 0};
  dvec3 h = chain_apply_t_dual(wing, WING_JOINTS, v_load(hinge, zero3));
  dvec3 vg = chain_apply_t_dual(q, ALL_JOINTS, v_load(P + WB_POSE_VEL, D + WB_POSE_VEL));
  dvec3 ag = chain_apply_t_dual(q, ALL_JOINTS, v_load(P + WB_POSE_ACC, D + WB_POSE_ACC));
  dvec3 wxh = v_cross(omega_b, h);
  dvec3 v_b = v_add(vg, wxh);
  dvec3 a_b = v_add(v_add(ag, v_cross(psi_b, h)), v_cross(omega_b, wxh));

  dual R[9] = {{1, 0}, {0, 0}, {0, 0}, {0, 0}, {1, 0}, {0, 0}, {0, 0}, {0, 0}, {1, 0}};
  for (int i = 0; i < ALL_JOINTS; i++) joint_right_multiply(R, &q[i]);

  for (int i = 0; i < 9; i++) {
    state->R[i] = R[i].v;
    ds->R[i] = R[i].d;
  }
  v_store(omega_bw, state->omega_bw, ds->omega_bw);
  v_store(omega_b, state->omega_b, ds->omega_b);
  v_store(omega, state->omega, ds->omega);
  v_store(psi, state->psi, ds->psi);
  v_store(v_b, state->v_b, ds->v_b);
  v_store(a_b, state->a_b, ds->a_b);
}

/* ---- public entry points ------------------------------------------------------ */

/* The plain path from a checked pose, forced inline into both callers: with
 * a constant rates_only each wing_state_plain call has constant flags (GCC
 * 12 left a shared copy: 8,437 instead of 8,208 instructions per data-driven
 * QSM wing step). */
static PLAIN_INLINE wb_status plain_state(const double pose[WB_POSE_N], wb_side side,
                                    const double hinge[3], int rates_only,
                                    wb_joint_memo *memo, wb_wing_state *state) {
  if (!pose || !state) return WB_ERR_NULL;
  double P[WB_POSE_N], h[3];
  wb_status st = load_inputs(pose, NULL, side, hinge, P, NULL, h);
  if (st != WB_OK) return st;
  if (body_at_rest(P))
    wing_state_plain(P, h, 0, rates_only, memo, state);
  else
    wing_state_plain(P, h, 1, rates_only, memo, state);
  return WB_OK;
}

wb_status wb_wing_state_compute(const double pose[WB_POSE_N], wb_side side,
                                const double hinge[3], wb_wing_state *state) {
  return plain_state(pose, side, hinge, 0, NULL, state);
}

wb_status wb_wing_state_rates(const double pose[WB_POSE_N], wb_side side,
                              const double hinge[3], wb_wing_state *state) {
  return plain_state(pose, side, hinge, 1, NULL, state);
}

wb_status wb_wing_state_memo(const double pose[WB_POSE_N], wb_side side, const double hinge[3],
                             int rates_only, wb_joint_memo *memo, wb_wing_state *state) {
  return rates_only ? plain_state(pose, side, hinge, 1, memo, state)
                    : plain_state(pose, side, hinge, 0, memo, state);
}

wb_status wb_body_frame_init(const double pose[WB_POSE_N], wb_side side, const double hinge[3],
                             wb_body_frame *f) {
  if (!pose || !f) return WB_ERR_NULL;
  double P[WB_POSE_N], h[3];
  wb_status st = load_inputs(pose, NULL, side, hinge, P, NULL, h);
  if (st != WB_OK) return st;
  f->moving = !body_at_rest(P);
  const int k0 = f->moving ? 0 : BODY_JOINTS;
  rot q[WING_START];
  for (int k = k0; k < WING_START; k++) q[k] = rot_from(P, k, NULL);
  if (f->moving)
    chain_from_rest(q, P, h, 1, WING_START, f->omega_bw, f->psi_bw, f->vg, f->ag, f->omega_b,
                    f->psi_b, f->h);
  else
    chain_from_rest(q, P, h, 0, WING_START, f->omega_bw, f->psi_bw, f->vg, f->ag, f->omega_b,
                    f->psi_b, f->h);
  chain_matrix(q, k0, WING_START, f->R);
  return WB_OK;
}

/* The state from a frame, on doubles (wing_state_plain's steps from the
 * stroke plane on). The wing slots are not mirrored (mirror_pose), so pose
 * is read as it is. */
static PLAIN_INLINE void framed_plain(const double pose[WB_POSE_N], const wb_body_frame *f,
                                      int moving_body, int rates_only, wb_joint_memo *memo,
                                      wb_wing_state *st) {
  rot q[ALL_JOINTS];
  for (int k = WING_START; k < ALL_JOINTS; k++) q[k] = rot_from(pose, k, memo);
  double psi_bw[3], vg[3], ag[3], psi_b[3], h[3];
  for (int i = 0; i < 3; i++) {
    st->omega_bw[i] = f->omega_bw[i];
    psi_bw[i] = f->psi_bw[i];
    vg[i] = f->vg[i];
    ag[i] = f->ag[i];
    if (!moving_body) continue;
    st->omega_b[i] = f->omega_b[i];
    psi_b[i] = f->psi_b[i];
    h[i] = f->h[i];
  }
  chain_from_frame(q, moving_body, st->omega_bw, psi_bw, vg, ag, st->omega_b, psi_b, h);
  state_finish(moving_body, rates_only, psi_bw, vg, ag, psi_b, h, st);
  if (!rates_only) {
    for (int i = 0; i < 9; i++) st->R[i] = f->R[i];
    chain_matrix_more(q, WING_START, ALL_JOINTS, st->R);
  }
}

wb_status wb_wing_state_framed(const double pose[WB_POSE_N], const wb_body_frame *f,
                               int rates_only, wb_joint_memo *memo, wb_wing_state *state) {
  if (!all_finite(pose, WB_POSE_SP)) return WB_ERR_NONFINITE;
  if (f->moving) {
    if (rates_only)
      framed_plain(pose, f, 1, 1, memo, state);
    else
      framed_plain(pose, f, 1, 0, memo, state);
  } else if (rates_only) {
    framed_plain(pose, f, 0, 1, memo, state);
  } else {
    framed_plain(pose, f, 0, 0, memo, state);
  }
  return WB_OK;
}

wb_status wb_wing_state_tangent(const double pose[WB_POSE_N],
                                const double dpose[WB_POSE_N], wb_side side,
                                const double hinge[3], wb_wing_state *state,
                                wb_wing_state *dstate) {
  if (!pose || !dpose || !state || !dstate) return WB_ERR_NULL;
  double P[WB_POSE_N], D[WB_POSE_N], h[3];
  wb_status st = load_inputs(pose, dpose, side, hinge, P, D, h);
  if (st != WB_OK) return st;
  evaluate_dual(P, D, h, state, dstate);
  return WB_OK;
}

/* v_w = v_b + ω_w × p;  a_w = a_b + ψ_w × p + ω_w × (ω_w × p)  (Sec. II A). */
void wb_wing_state_point(const wb_wing_state *state, const double p[3],
                         double v[3], double a[3]) {
  double wxp[3];
  wb_cross3(state->omega, p, wxp);
  if (a) {
    double pxp[3], wwp[3];
    wb_cross3(state->psi, p, pxp);
    wb_cross3(state->omega, wxp, wwp);
    for (int i = 0; i < 3; i++) a[i] = state->a_b[i] + pxp[i] + wwp[i];
  }
  for (int i = 0; i < 3; i++) v[i] = state->v_b[i] + wxp[i];
}

/* Sec. II A, with |v_x| for −v_x (see frames.h). */
double wb_alpha_x(const double v[3]) { return atan2(-v[2], fabs(v[0])); }
double wb_alpha_y(const double v[3]) { return atan2(-v[2], fabs(v[1])); }

/* App. B. */
void wb_reynolds(const double v[3], double mean_chord, double nu,
                 double out[3]) {
  double k = mean_chord / nu;
  out[0] = wb_norm3(v) * k;
  out[1] = hypot(v[0], v[2]) * k;
  out[2] = hypot(v[1], v[2]) * k;
}

void wb_mirror_vector(double q[3]) { q[1] = -q[1]; }

void wb_mirror_pseudovector(double q[3]) {
  q[0] = -q[0];
  q[2] = -q[2];
}
