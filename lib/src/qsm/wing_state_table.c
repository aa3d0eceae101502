/* The wing-state table (wing_state_table_impl.h, wingbeat/wing_state_table.h):
 * the pose source, the build of one evaluation's poses, wing states, pivot
 * positions and representative-point quantities, and the state tangents
 * along selected kinematic parameters (forward mode through the rotation
 * chain of frames.c):
 *
 *   pose jet and ∂pose/∂p (wb_kinematics_pose_columns)
 *     → wing-state tangents along all directions at once (the rotation chain
 *       on value + nd tangents, wb_qsm_state_tangents).
 *
 * Why not wb_wing_state_tangent along each direction: its dual-number path
 * (bench_kinematics kinematics.state_tangent_us_per_step, per direction and
 * step) times ten directions is several times the whole value evaluation
 * (bench_qsm qsm.*.value_us_per_step). The chain below runs the same recursion once on
 * values and carries nd tangents per quantity, skipping tangents that are
 * identically zero (a waveform parameter moves only its own angle's jet;
 * the body joints of a hovering insect move nothing). tests/test_qsm.c
 * checks the chain against wb_wing_state_tangent. */
#include <stdlib.h>
#include <string.h>

#include "base/compiler.h"
#include "data/record_impl.h"
#include "numerics/vmath.h"
#include "qsm/wing_state_table_impl.h"
#include "wingbeat/signal.h"

/* ---- wing-state tangents: the chain of frames.c on value + nd tangents ---- */

/* R_g,w = R3(yaw) R2(pitch) R1(roll) R2(π/2 − θ_SP) R1(θ_pos) R3(θ_ele)
 * R2(θ_fea) (frames.h); joint k turns about `axis` by offset + sign·θ. */
typedef struct chain_link {
  int slot, axis, j, l; /* j, l: the cyclic successors of axis */
  double offset, sign;
  int mirrored; /* the sign flips for the left wing (roll, yaw) */
} chain_link;

static const chain_link LINKS[7] = {
    {WB_POSE_YAW, 2, 0, 1, 0.0, 1.0, 1},          {WB_POSE_PITCH, 1, 2, 0, 0.0, 1.0, 0},
    {WB_POSE_ROLL, 0, 1, 2, 0.0, 1.0, 1},         {WB_POSE_SP, 1, 2, 0, 0.5 * WB_PI, -1.0, 0},
    {WB_POSE_POS, 0, 1, 2, 0.0, 1.0, 0},          {WB_POSE_ELE, 2, 0, 1, 0.0, 1.0, 0},
    {WB_POSE_FEA, 1, 2, 0, 0.0, 1.0, 0},
};
enum { BODY_JOINTS = 3, ALL_JOINTS = 7 };

/* One joint: cos, sin, rate, acceleration of its angle, and the tangent
 * rows of angle, rate, acceleration (NULL when zero in every direction),
 * to be multiplied by sign. */
typedef struct tjoint {
  int axis, j, l; /* the axis and its cyclic successors */
  double c, s, rate, acc, sign;
  const double *dphi, *drate, *dacc;
} tjoint;

/* A 3-vector with its tangents d[c * nd + j]; live = 0 while they are all 0. */
typedef struct tvec {
  double v[3];
  double *d;
  int live;
} tvec;

static void tv_init(tvec *x, double *mem, int nd, double v0, double v1, double v2) {
  x->v[0] = v0;
  x->v[1] = v1;
  x->v[2] = v2;
  x->d = mem;
  x->live = 0;
  memset(mem, 0, sizeof(double) * 3 * (size_t)nd);
}

/* Forced inline into the chain (GCC 12 kept calls to both): 4.46 → 4.34
 * million instructions per two-wing conventional wingbeat, 10 directions
 * (callgrind, hawkmoth, 100 steps). */
#define TV_INLINE WB_ALWAYS_INLINE

/* x ← Q_kᵀ x with d(Qᵀx) = Qᵀ dx + (Qᵀx) × e_a dφ. R_a(φ) maps e_j → c e_j
 * + s e_l, e_l → −s e_j + c e_l for the cyclic successors j, l of a. */
static inline void tv_joint(tvec *x, const tjoint *q, int nd) {
  const int j = q->j, l = q->l;
  const double c = q->c, s = q->s, xj = x->v[j], xl = x->v[l];
  const double yj = c * xj + s * xl, yl = c * xl - s * xj;
  x->v[j] = yj;
  x->v[l] = yl;
  double *restrict dj = x->d + (size_t)j * nd, *restrict dl = x->d + (size_t)l * nd;
  if (x->live && !(c == 1.0 && s == 0.0))
    for (int i = 0; i < nd; i++) {
      const double u = dj[i], w = dl[i];
      dj[i] = c * u + s * w;
      dl[i] = c * w - s * u;
    }
  if (q->dphi && (yj != 0.0 || yl != 0.0)) {
    const double *restrict dp = q->dphi;
    const double gj = q->sign * yl, gl = -q->sign * yj;
    for (int i = 0; i < nd; i++) {
      dj[i] += gj * dp[i];
      dl[i] += gl * dp[i];
    }
    x->live = 1;
  }
}

/* The Ψ part of tv_rates: Ψ ← QᵀΨ + (QᵀΩ) × φ̇ e_a + φ̈ e_a, with W already
 * turned (QᵀΩ) and not yet incremented. */
static TV_INLINE void tv_psi(tvec *P, const tvec *W, const tjoint *q, int nd) {
  const int a = q->axis, j = q->j, l = q->l;
  tv_joint(P, q, nd);
  const double r = q->rate, wj = W->v[j], wl = W->v[l];
  double *restrict pj = P->d + (size_t)j * nd, *restrict pl = P->d + (size_t)l * nd;
  double *restrict pa = P->d + (size_t)a * nd;
  if (r != 0.0 && W->live) {
    const double *restrict vj = W->d + (size_t)j * nd, *restrict vl = W->d + (size_t)l * nd;
    for (int i = 0; i < nd; i++) {
      pj[i] += r * vl[i];
      pl[i] -= r * vj[i];
    }
    P->live = 1;
  }
  if (q->drate && (wj != 0.0 || wl != 0.0)) {
    const double *restrict dr = q->drate;
    const double gj = q->sign * wl, gl = -q->sign * wj;
    for (int i = 0; i < nd; i++) {
      pj[i] += gj * dr[i];
      pl[i] += gl * dr[i];
    }
    P->live = 1;
  }
  if (q->dacc) {
    const double *restrict da = q->dacc;
    for (int i = 0; i < nd; i++) pa[i] += q->sign * da[i];
    P->live = 1;
  }
  P->v[j] += wl * r;
  P->v[l] -= wj * r;
  P->v[a] += q->acc;
}

/* One step of the angular velocity / acceleration recursion (frames.c):
 * Ω ← QᵀΩ + φ̇ e_a, Ψ ← QᵀΨ + (QᵀΩ) × φ̇ e_a + φ̈ e_a, with tangents; Ω
 * alone for P = NULL. */
static TV_INLINE void tv_rates(tvec *W, tvec *P, const tjoint *q, int nd) {
  const int a = q->axis;
  tv_joint(W, q, nd);
  if (P) tv_psi(P, W, q, nd);
  W->v[a] += q->rate;
  if (q->drate) {
    double *restrict wa = W->d + (size_t)a * nd;
    const double *restrict dr = q->drate;
    for (int i = 0; i < nd; i++) wa[i] += q->sign * dr[i];
    W->live = 1;
  }
}

/* Joint q leaves Ω = Ψ = +0 without tangents as they are (tv_rates): no
 * rate or acceleration and no tangent rows of them (that of the angle
 * multiplies the zero vector), and c ≥ +0, so that c·(+0) ± s·(+0) is +0
 * whatever the sign of s. */
static int joint_at_rest(const tjoint *q) {
  return q->rate == 0.0 && q->acc == 0.0 && !q->drate && !q->dacc && !signbit(q->c);
}

/* out += A × B with tangents (A, B live flags decide what is touched). */
static void tv_cross_add(tvec *out, const tvec *A, const tvec *B, int nd) {
  for (int c = 0; c < 3; c++) {
    const int j = (c + 1) % 3, l = (c + 2) % 3;
    out->v[c] += A->v[j] * B->v[l] - A->v[l] * B->v[j];
    double *restrict o = out->d + (size_t)c * nd;
    if (A->live) {
      const double *restrict aj = A->d + (size_t)j * nd, *restrict al = A->d + (size_t)l * nd;
      const double bl = B->v[l], bj = B->v[j];
      for (int i = 0; i < nd; i++) o[i] += aj[i] * bl - al[i] * bj;
    }
    if (B->live) {
      const double *restrict bj = B->d + (size_t)j * nd, *restrict bl = B->d + (size_t)l * nd;
      const double aj = A->v[j], al = A->v[l];
      for (int i = 0; i < nd; i++) o[i] += aj * bl[i] - al * bj[i];
    }
  }
  out->live |= A->live || B->live;
}

/* wb_qsm_state_tangents with the ω and v_b rows at w_rows and v_rows; the
 * other rows (ψ, a_b, δ, h_w) into out, or not computed at all for out =
 * NULL (the state at t_eq, of which the QSM reads ω and v_b only). Returns
 * the live mask of the rows (QSM_TS_LIVE, ω and v_b as QSM_TS_W, _VB
 * wherever they were written). */
static unsigned state_tangents(const double pose[WB_POSE_N], const double *dpose,
                           const int live[WB_POSE_N], int nd, wb_side side,
                           const double hinge[3], double *scratch, double *w_rows,
                           double *v_rows, double *out, double hw[3], wb_joint_memo *memo) {
  const size_t n3 = 3 * (size_t)nd;
  /* The left wing lives in the world mirrored across x_g–z_g (frames.h):
   * roll, yaw and the lateral components of v_g, a_g change sign. */
  const double ms = side == WB_LEFT ? -1.0 : 1.0;
  tjoint q[ALL_JOINTS];
  for (int k = 0; k < ALL_JOINTS; k++) {
    const chain_link *L = &LINKS[k];
    const double sign = L->mirrored ? L->sign * ms : L->sign;
    const double phi = L->offset + sign * pose[L->slot];
    /* the state's own sines and cosines (the same φ to the bit) */
    double c, sn;
    if (memo)
      wb_joint_memo_sincos(memo, k, phi, &sn, &c);
    else
      wb_sincos(phi, &sn, &c);
    q[k] = (tjoint){L->axis,
                    L->j,
                    L->l,
                    c,
                    sn,
                    sign * pose[L->slot + 1],
                    sign * pose[L->slot + 2],
                    sign,
                    live[L->slot] ? dpose + (size_t)L->slot * nd : NULL,
                    live[L->slot + 1] ? dpose + (size_t)(L->slot + 1) * nd : NULL,
                    live[L->slot + 2] ? dpose + (size_t)(L->slot + 2) * nd : NULL};
  }

  /* ω_w and ψ_w over the whole chain from rest (frames.c's recursion); the
   * leading joints at rest (a body at rest) would leave them so, to the
   * bit: not visited */
  tvec W, P;
  tv_init(&W, w_rows, nd, 0, 0, 0);
  if (out) tv_init(&P, out + QSM_TS_PSI * (size_t)nd, nd, 0, 0, 0);
  int k0 = 0;
  while (k0 < ALL_JOINTS && joint_at_rest(&q[k0])) k0++;
  for (int k = k0; k < ALL_JOINTS; k++) tv_rates(&W, out ? &P : NULL, &q[k], nd);

  int dlive = 0;
  if (out) {
    /* δ with dR_g,w = R_g,w [δ]×: δ ← Q_kᵀ δ + dφ_k e_a */
    double *delta = out + QSM_TS_DELTA * (size_t)nd;
    memset(delta, 0, sizeof(double) * n3);
    for (int k = 0; k < ALL_JOINTS; k++) {
      const int a = q[k].axis, j = q[k].j, l = q[k].l;
      double *restrict dj = delta + (size_t)j * nd, *restrict dl = delta + (size_t)l * nd;
      if (dlive && !(q[k].c == 1.0 && q[k].s == 0.0))
        for (int i = 0; i < nd; i++) {
          const double u = dj[i], w = dl[i];
          dj[i] = q[k].c * u + q[k].s * w;
          dl[i] = q[k].c * w - q[k].s * u;
        }
      if (q[k].dphi) {
        double *restrict da = delta + (size_t)a * nd;
        for (int i = 0; i < nd; i++) da[i] += q[k].sign * q[k].dphi[i];
        dlive = 1;
      }
    }
  }

  /* v_g, a_g in wing components */
  tvec V, A;
  const double vs[3] = {1.0, ms, 1.0};
  tv_init(&V, v_rows, nd, pose[WB_POSE_VEL], ms * pose[WB_POSE_VEL + 1], pose[WB_POSE_VEL + 2]);
  if (out)
    tv_init(&A, out + QSM_TS_AB * (size_t)nd, nd, pose[WB_POSE_ACC],
            ms * pose[WB_POSE_ACC + 1], pose[WB_POSE_ACC + 2]);
  for (int c = 0; c < 3; c++) {
    if (live[WB_POSE_VEL + c]) {
      const double *src = dpose + (size_t)(WB_POSE_VEL + c) * nd;
      for (int i = 0; i < nd; i++) V.d[(size_t)c * nd + i] = vs[c] * src[i];
      V.live = 1;
    }
    if (out && live[WB_POSE_ACC + c]) {
      const double *src = dpose + (size_t)(WB_POSE_ACC + c) * nd;
      for (int i = 0; i < nd; i++) A.d[(size_t)c * nd + i] = vs[c] * src[i];
      A.live = 1;
    }
  }
  for (int k = 0; k < ALL_JOINTS; k++) {
    tv_joint(&V, &q[k], nd);
    if (out) tv_joint(&A, &q[k], nd);
  }

  /* Body rates (wing components): v_b = v_g + ω_b × h_w, a_b = a_g + ψ_b ×
   * h_w + ω_b × (ω_b × h_w) (frames.c), only when the body turns. */
  const double h0 = hinge ? hinge[0] : 0.0, h1 = hinge ? hinge[1] : 0.0,
               h2 = hinge ? hinge[2] : 0.0;
  int body = 0;
  for (int k = 0; k < BODY_JOINTS; k++)
    body |= q[k].rate != 0.0 || q[k].acc != 0.0 || q[k].drate || q[k].dacc;
  body = body && (h0 != 0.0 || h1 != 0.0 || h2 != 0.0);

  /* pivot h_w = R_b,wᵀ h (the left wing's hinge is the mirror image: the
   * same body-frame numbers in the mirrored world, as frames.c); not needed
   * for the rates alone of a body that does not turn */
  tvec H = {{h0, h1, h2}, NULL, 0};
  if (out || hw || body) {
    tv_init(&H, out ? out + QSM_TS_HW * (size_t)nd : scratch + 2 * n3, nd, h0, h1, h2);
    for (int k = BODY_JOINTS; k < ALL_JOINTS; k++) tv_joint(&H, &q[k], nd);
  }
  if (hw) {
    hw[0] = H.v[0];
    hw[1] = H.v[1];
    hw[2] = H.v[2];
  }

  if (body) {
    tvec Wb, Pb, X;
    tv_init(&Wb, scratch, nd, 0, 0, 0);
    if (out) {
      tv_init(&Pb, scratch + n3, nd, 0, 0, 0);
      tv_init(&X, scratch + 2 * n3, nd, 0, 0, 0);
    }
    for (int k = 0; k < BODY_JOINTS; k++) tv_rates(&Wb, out ? &Pb : NULL, &q[k], nd);
    for (int k = BODY_JOINTS; k < ALL_JOINTS; k++) {
      tv_joint(&Wb, &q[k], nd);
      if (out) tv_joint(&Pb, &q[k], nd);
    }
    if (out) tv_cross_add(&X, &Wb, &H, nd);
    tv_cross_add(&V, &Wb, &H, nd);
    if (out) {
      tv_cross_add(&A, &Pb, &H, nd);
      tv_cross_add(&A, &Wb, &X, nd);
    }
  }
  return (W.live ? QSM_TS_LIVE(QSM_TS_W) : 0u) | (V.live ? QSM_TS_LIVE(QSM_TS_VB) : 0u) |
         (out ? (P.live ? QSM_TS_LIVE(QSM_TS_PSI) : 0u) | (A.live ? QSM_TS_LIVE(QSM_TS_AB) : 0u) |
                    (dlive ? QSM_TS_LIVE(QSM_TS_DELTA) : 0u) |
                    (H.live ? QSM_TS_LIVE(QSM_TS_HW) : 0u)
              : 0u);
}

void wb_qsm_state_tangents(const double pose[WB_POSE_N], const double *dpose,
                           const int live[WB_POSE_N], int nd, wb_side side,
                           const double hinge[3], double *scratch, double *out,
                           double hw[3]) {
  (void)state_tangents(pose, dpose, live, nd, side, hinge, scratch,
                       out + QSM_TS_W * (size_t)nd, out + QSM_TS_VB * (size_t)nd, out, hw, NULL);
}

/* ---- the pose source ----------------------------------------------------------- */

int wst_source_valid(const wst_source *src) {
  return src && (src->kind == WST_SOURCE_KINEMATICS ? src->k != NULL : src->r != NULL);
}

double wst_source_frequency(const wst_source *src) {
  return src->kind == WST_SOURCE_KINEMATICS ? wb_kinematics_frequency(src->k)
                                            : wb_record_frequency(src->r);
}

const wb_kinematics *wst_source_kinematics_of(const wst_source *src) {
  return src->kind == WST_SOURCE_KINEMATICS ? src->k : NULL;
}

/* Pose of step i at time t (lagged: at t_eq = t − T/8, App. D) of one
 * wing (k: its place in the build, 0 or 1), with the selected parameter
 * derivatives into d's rows of that wing when d is not NULL (parametric
 * sources only). */
static wb_status source_pose(const wst_source *src, wb_side side, int k, int i, double t,
                             double T, int lagged, const double *body, double pose[WB_POSE_N],
                             wst_tangents *d, wb_context *ctx) {
  if (src->kind == WST_SOURCE_KINEMATICS) {
    const double tp = lagged ? t - 0.125 * T : t;
    if (!d && side == WB_RIGHT) {
      wb_kinematics_pose_pair(src->k, tp, 0u, body, pose, NULL);
    } else if (d) {
      wb_kinematics_pose_side(src->k, &d->plan, side, tp, pose, d->dpose[k], d->live[k],
                              d->jf >= 0 ? d->pt[k] : NULL, d->work);
    } else {
      wb_kinematics_pose(src->k, side, tp, pose, NULL);
    }
    return WB_OK;
  }
  size_t row = src->row0 + (size_t)i;
  return lagged ? wb_record_pose_lagged(src->r, side, row, 0.125 * T, pose, ctx)
                : wb_record_pose(src->r, side, row, pose, ctx);
}

/* The poses of step i of the nsides wings from side0 (source_pose), those
 * with skip[k] set left as they are. Both wings of parametric kinematics
 * come from one call (wb_kinematics_pose_pair, _pose_sides: what they
 * share, the body channels above all, computed once; shared as
 * wb_kinematics_shared_angles), each the numbers of its own. */
static wb_status source_poses(const wst_source *src, int nsides, wb_side side0, unsigned shared,
                              int i, double t, double T, int lagged, const double *body,
                              double *const pose[2], const int skip[2], wst_tangents *d,
                              wb_context *ctx) {
  if (src->kind == WST_SOURCE_KINEMATICS && nsides == 2) {
    const double tp = lagged ? t - 0.125 * T : t;
    if (d) {
      int *live[2] = {d->live[0], d->live[1]};
      double *pt[2] = {d->jf >= 0 ? d->pt[0] : NULL, d->jf >= 0 ? d->pt[1] : NULL};
      wb_kinematics_pose_sides(src->k, &d->plan, tp, shared, pose, d->dpose, live, pt, d->work);
    } else {
      wb_kinematics_pose_pair(src->k, tp, shared, body, pose[0], pose[1]);
    }
    return WB_OK;
  }
  for (int k = 0; k < nsides; k++) {
    if (skip[k]) continue;
    wb_status st =
        source_pose(src, (wb_side)(side0 + k), k, i, t, T, lagged, body, pose[k], d, ctx);
    if (st != WB_OK) return st;
  }
  return WB_OK;
}

/* Body attitude R_g,b = R3(yaw) R2(pitch) R1(roll) of a pose, in the
 * mirrored world for the left wing (roll and yaw negated, frames.h). */
static void body_rotation(const double pose[WB_POSE_N], wb_side side, double R[9]) {
  if (pose[WB_POSE_YAW] == 0.0 && pose[WB_POSE_PITCH] == 0.0 && pose[WB_POSE_ROLL] == 0.0) {
    /* a level body (hover): the identity, without three sin/cos pairs
     * (the product below gives it too, up to the sign of zeros) */
    static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    memcpy(R, I, sizeof I);
    return;
  }
  double sg = side == WB_LEFT ? -1.0 : 1.0, A[9], B[9], C[9], AB[9];
  wb_rot3(sg * pose[WB_POSE_YAW], A);
  wb_rot2(pose[WB_POSE_PITCH], B);
  wb_rot1(sg * pose[WB_POSE_ROLL], C);
  wb_matmul3(A, B, AB);
  wb_matmul3(AB, C, R);
}

/* Wing angles are 2π-periodic in phase; the state at t − T/8 is a shift of
 * the table when the body signals are constant and steps % 8 == 0. */
static int body_constant(const wb_kinematics *k) {
  for (int c = 0; c < WB_BODY_CHANNEL_COUNT; c++) {
    const wb_signal *s = wb_kinematics_body(k, (wb_body_channel)c);
    if (s && wb_signal_kind_of(s) != WB_SIGNAL_CONSTANT) return 0;
  }
  return 1;
}

/* The body slots of the poses when every body channel is constant (the
 * same at every t), into pose; NULL otherwise. */
static const double *body_template(const wst_source *src, double pose[WB_POSE_N]) {
  if (src->kind != WST_SOURCE_KINEMATICS || !body_constant(src->k)) return NULL;
  wb_kinematics_pose(src->k, WB_RIGHT, 0.0, pose, NULL);
  return pose;
}

/* The t_eq states are an index shift into the same table only for one
 * periodic wingbeat of parametric kinematics. */
static int source_shift(const wst_source *src, int steps) {
  return src->kind == WST_SOURCE_KINEMATICS && !src->times && body_constant(src->k) &&
         steps % 8 == 0;
}

/* A left wing that mirrors the right one (and stays so along the tangent
 * directions) is the right wing's copy. */
static int source_mirror(const wst_source *src, const wst_tangents *d) {
  return src->kind == WST_SOURCE_KINEMATICS &&
         wb_kinematics_mirror_symmetric(src->k, d ? d->params : NULL, d ? d->nd : 0);
}

/* ---- state tangents of one step ----------------------------------------------- */

/* The state tangents of step i's pose at t (whose selected pose columns
 * are d's rows of the build's wing k) into the wing's rows (QSM_TS_*
 * layout, stride nd), hw and tlive; eq = 1: the pose at t_eq, of which
 * only ω and v_b are written (QSM_TS_WE, _VBE). memo: the joint memo the
 * state at that time was computed with. */
static void step_tangents(struct wb_wing_state_table *w, wst_tangents *d, int k, wb_side side,
                          int i, double t, const double pose[WB_POSE_N], int eq,
                          wb_joint_memo *memo) {
  const int nd = d->nd;
  const int *par = d->params;
  double *D = d->dpose[k];
  int *live = d->live[k];
  /* The sample times move with f (qsm.h): add ∂pose/∂t · dt/df (those of
   * a constant body channel are 0, no row to add). */
  if (d->jf >= 0) {
    const double *pt = d->pt[k];
    const double dtdf = -(t - d->t0) / d->f;
    /* the frequency is the plan's block 0 */
    for (int j = d->plan.jlo[0]; j <= d->plan.jhi[0]; j++) {
      if (par[j] != d->jf) continue;
      for (int r = 0; r < d->pt_rows; r++) {
        const double v = pt[r] * dtdf;
        if (v != 0.0) {
          D[(size_t)r * nd + j] += v;
          live[r] = 1;
        }
      }
    }
  }
  double *rows = w->dstate + (size_t)QSM_TS_N * (size_t)nd * (size_t)i;
  if (!eq) {
    w->tlive[i] = state_tangents(pose, D, live, nd, side, d->hinge, d->scratch,
                                 rows + QSM_TS_W * (size_t)nd, rows + QSM_TS_VB * (size_t)nd,
                                 rows, &w->hw[3 * i], memo);
  } else {
    const unsigned f = state_tangents(pose, D, live, nd, side, d->hinge, d->scratch,
                                      rows + (size_t)QSM_TS_WE * nd,
                                      rows + (size_t)QSM_TS_VBE * nd, NULL, NULL, memo);
    w->tlive[i] |= (f & QSM_TS_LIVE(QSM_TS_W) ? QSM_TS_LIVE(QSM_TS_WE) : 0u) |
                   (f & QSM_TS_LIVE(QSM_TS_VB) ? QSM_TS_LIVE(QSM_TS_VBE) : 0u);
  }
}

/* ---- storage --------------------------------------------------------------------- */

/* The per-step arrays of w are those of a (its own, or the right wing's). */
static void wing_use(struct wb_wing_state_table *w, const wst_arrays *a) {
  w->t = a->t;
  w->pose = a->pose;
  w->r_hinge = a->r_hinge;
  w->state = a->state;
  w->state_eq = a->state_eq;
  w->dstate = a->dstate;
  w->hw = a->hw;
  w->tlive = a->tlive;
}

void wst_use_arrays(struct wb_wing_state_table *w, const wst_arrays *a) { wing_use(w, a); }

/* One wing's arrays for n steps; the representative-point quantities only
 * with points (a table of its own has none). */
static int wing_alloc(struct wb_wing_state_table *w, size_t n, int points) {
  wst_arrays *a = &w->own;
  a->t = calloc(n * (1 + WB_POSE_N + 3), sizeof(double));
  a->state = calloc(2 * n, sizeof(wb_wing_state));
  w->pv = points ? calloc(n * QSM_PT_COUNT, sizeof(qsm_pointval)) : NULL;
  if (!a->t || !a->state || (points && !w->pv)) return 0;
  a->pose = a->t + n;
  a->r_hinge = a->pose + WB_POSE_N * n;
  a->state_eq = a->state + n;
  wing_use(w, a);
  return 1;
}

static void wing_free(struct wb_wing_state_table *w) {
  free(w->own.t);
  free(w->own.state);
  free(w->pv);
  free(w->own.dstate);
  free(w->own.tlive);
}

int wst_alloc(wst_table *tb, int max_steps) {
  memset(tb, 0, sizeof *tb);
  tb->max_steps = max_steps;
  for (int k = 0; k < 2; k++)
    if (!wing_alloc(&tb->wing[k], (size_t)max_steps, 1)) return 0;
  return 1;
}

int wst_reserve_tangents(wst_table *tb, int nd) {
  if (nd <= tb->max_nd) return 1;
  const size_t n = (size_t)tb->max_steps * (size_t)nd;
  double *buf[2];
  unsigned *tl[2];
  for (int k = 0; k < 2; k++) {
    buf[k] = malloc(sizeof(double) * (n * QSM_TS_N + 3 * (size_t)tb->max_steps));
    tl[k] = malloc(sizeof(unsigned) * (size_t)tb->max_steps);
  }
  if (!buf[0] || !buf[1] || !tl[0] || !tl[1]) {
    for (int k = 0; k < 2; k++) {
      free(buf[k]);
      free(tl[k]);
    }
    return 0;
  }
  for (int k = 0; k < 2; k++) {
    wst_arrays *a = &tb->wing[k].own;
    free(a->dstate);
    free(a->tlive);
    a->dstate = buf[k];
    a->tlive = tl[k];
    a->hw = a->dstate + (size_t)QSM_TS_N * n;
  }
  for (int k = 0; k < 2; k++) { /* a mirrored left wing's are the right's */
    struct wb_wing_state_table *w = &tb->wing[k];
    const wst_arrays *a = k == WB_LEFT && w->mirrored ? &tb->wing[WB_RIGHT].own : &w->own;
    w->dstate = a->dstate;
    w->tlive = a->tlive;
    w->hw = a->hw;
  }
  tb->max_nd = nd;
  return 1;
}

void wst_free(wst_table *tb) {
  for (int k = 0; k < 2; k++) wing_free(&tb->wing[k]);
  memset(tb, 0, sizeof *tb);
}

/* ---- the build ----------------------------------------------------------------------- */


/* One wing's poses, states, t_eq states, pivot positions and (with g)
 * representative-point quantities of steps steps of src. */
static wb_status nonfinite(wb_side side, double t, wb_context *ctx) {
  return wb_fail(ctx, WB_ERR_NONFINITE, "wb_qsm_eval: non-finite %s wing pose at t = %g s",
                 side ? "left" : "right", t);
}

/* What a constant body fixes for a whole build, per side: the chain
 * through the stroke plane (wb_body_frame) and the pivot r_hinge. */
typedef struct body_fix {
  wb_body_frame frame[2];
  double r_hinge[2][3];
} body_fix;

/* bf for the nsides wings from side0 of poses whose body slots are body's
 * (body_template); 0 when there is none or a slot is not finite (each
 * state then finds that itself). */
static int body_fix_init(body_fix *bf, const double *body, wb_side side0, int nsides,
                         const double h[3]) {
  if (!body) return 0;
  for (int side = (int)side0; side < (int)side0 + nsides; side++) {
    double Rb[9];
    if (wb_body_frame_init(body, (wb_side)side, h, &bf->frame[side]) != WB_OK) return 0;
    body_rotation(body, (wb_side)side, Rb);
    wb_matvec3(Rb, h, bf->r_hinge[side]);
  }
  return 1;
}

/* Step i's state at t from its pose and the pivot r_hinge; bf (NULL: none)
 * when the pose's body slots are those it was made from. Forced inline, as
 * state_eq_at: one shared copy for both builds cost the pair build ~24
 * instructions per data-driven hover step. */
static TV_INLINE wb_status state_at(struct wb_wing_state_table *w, wb_side side, int i,
                                    double t, const double h[3], const double pose[WB_POSE_N],
                                    wb_joint_memo *memo, const body_fix *bf, wb_context *ctx) {
  double *r = &w->r_hinge[3 * i];
  if (bf) {
    if (wb_wing_state_framed(pose, &bf->frame[side], 0, memo, &w->state[i]) != WB_OK)
      return nonfinite(side, t, ctx);
    for (int c = 0; c < 3; c++) r[c] = bf->r_hinge[side][c];
    return WB_OK;
  }
  double Rb[9];
  if (wb_wing_state_memo(pose, side, h, 0, memo, &w->state[i]) != WB_OK)
    return nonfinite(side, t, ctx);
  body_rotation(pose, side, Rb);
  wb_matvec3(Rb, h, r);
  return WB_OK;
}

/* Step i's rates at t_eq = t − T/8 from the pose there (bf as state_at). */
static TV_INLINE wb_status state_eq_at(struct wb_wing_state_table *w, wb_side side, int i,
                                       double t_eq, const double h[3],
                                       const double pe[WB_POSE_N], wb_joint_memo *memo,
                                       const body_fix *bf, wb_context *ctx) {
  wb_status st = bf ? wb_wing_state_framed(pe, &bf->frame[side], 1, memo, &w->state_eq[i])
                    : wb_wing_state_memo(pe, side, h, 1, memo, &w->state_eq[i]);
  return st == WB_OK ? WB_OK : nonfinite(side, t_eq, ctx);
}

/* Steps taken together by the array arctangent (vector_points). */
enum { ALPHA_CHUNK = 16, ALPHA_MAX = 2 * QSM_PT_COUNT * ALPHA_CHUNK };

/* Queues α = atan(−v_z / u) of flow f for the array arctangent, as
 * qsm_flow_ex computes it (u = 0: atan2 at once). */
static void queue_alpha(qsm_flow *f, const double v[3], int spanwise, double *ratio,
                        double **dst, int *n) {
  const double u = fabs(v[spanwise ? 1 : 0]);
  if (u > 0.0) {
    ratio[*n] = -v[2] / u;
    dst[(*n)++] = &f->alpha;
  } else {
    f->alpha = atan2(-v[2], u);
  }
}

/* wing_points with g->vector_alpha: the point values without α, then the
 * α of ALPHA_CHUNK steps at a time through wb_vatan. */
static void vector_points(struct wb_wing_state_table *w, int steps,
                          const unsigned need[QSM_PT_COUNT], const wst_geometry *g) {
  const unsigned with_alpha = QSM_NEED_ALPHA | QSM_NEED_ALPHA_EQ;
  double ratio[ALPHA_MAX], *dst[ALPHA_MAX];
  for (int i0 = 0; i0 < steps; i0 += ALPHA_CHUNK) {
    int n = 0;
    for (int i = i0; i < steps && i < i0 + ALPHA_CHUNK; i++) {
      const wb_wing_state *s = &w->state[i], *se = wst_state_eq(w, i, qsm_eq_step(i, steps));
      qsm_pointval *pv = w->pv + (size_t)QSM_PT_COUNT * (size_t)i;
      for (int pt = 0; pt < QSM_PT_COUNT; pt++) {
        if (!need[pt]) continue;
        const int sp = pt >= QSM_PT_TC_SP;
        wst_point_values(g, need[pt] & ~with_alpha, pt, s, se, &pv[pt]);
        if ((need[pt] & QSM_NEED_FLOW) && (need[pt] & QSM_NEED_ALPHA))
          queue_alpha(&pv[pt].f, pv[pt].v, sp, ratio, dst, &n);
        if ((need[pt] & QSM_NEED_EQ) && (need[pt] & QSM_NEED_ALPHA_EQ))
          queue_alpha(&pv[pt].fe, pv[pt].ve, sp, ratio, dst, &n);
      }
    }
    wb_vatan(n, ratio, ratio);
    for (int j = 0; j < n; j++) *dst[j] = ratio[j];
  }
}

/* The representative-point quantities (g NULL: none), once every state (and
 * so every shifted t_eq state) is there. */
static void wing_points(struct wb_wing_state_table *w, int steps,
                        const unsigned need[QSM_PT_COUNT], const wst_geometry *g) {
  w->has_geometry = g != NULL;
  if (!g) return;
  w->geometry = *g;
  if (g->vector_alpha) {
    vector_points(w, steps, need, g);
    return;
  }
  for (int i = 0; i < steps; i++) {
    const wb_wing_state *s = &w->state[i], *se = wst_state_eq(w, i, qsm_eq_step(i, steps));
    qsm_pointval *pv = w->pv + (size_t)QSM_PT_COUNT * (size_t)i;
    /* unrolled, each point's direction and place are constants: data-driven
     * two-wing hover, 100 steps (callgrind), 42 fewer instructions per wing step */
#pragma GCC unroll 6
    for (int pt = 0; pt < QSM_PT_COUNT; pt++)
      if (need[pt]) wst_point_values(g, need[pt], pt, s, se, &pv[pt]);
  }
}

/* Steps whose lagged record poses build_wing reads in one go. */
enum { LAG_CHUNK = 32 };

/* The poses of steps [i, i + m) of a record source's side (m ≤ LAG_CHUNK)
 * at t_eq into pe (wb_record_poses_lagged, the numbers of each step's own
 * call); 0 when that failed: the steps' own calls then report why. */
static int record_lagged(const wst_source *src, wb_side side, int i, int m, double T,
                         wb_record_pose_cache *c, double *pe) {
  return wb_record_poses_lagged(src->r, side, src->row0 + (size_t)i, (size_t)m, 0.125 * T, c,
                                pe, NULL) == WB_OK;
}

/* The tables of nsides wings (w[k] of side side0 + k) step by step: at
 * each time the right wing, then the left, through one joint memo at t and
 * one at t_eq, so that a joint angle the wings share (the stroke plane, a
 * body at rest, equal waveforms) has its sine and cosine computed once;
 * the numbers are each wing's own (the same angle to the bit). Both wings'
 * poses of parametric kinematics at a time come from one call
 * (source_poses). A record's poses at t are built for every step at once
 * (wb_record_poses_rows, no memo kept), and those at t_eq read LAG_CHUNK
 * steps at a time. */
static wb_status build_wing(struct wb_wing_state_table *const *w, int nsides, wb_side side0,
                            const wst_source *src, const double h[3], int steps, int shift,
                            const unsigned need[QSM_PT_COUNT], const wst_geometry *g,
                            wst_tangents *d, wb_context *ctx) {
  const int kin = src->kind == WST_SOURCE_KINEMATICS;
  const double t0 = kin ? src->t0 : 0.0;
  const double T = 1.0 / wst_source_frequency(src);
  const double *rec_t = kin ? src->times : wb_record_column_by_name(src->r, WB_COL_T) + src->row0;
  double *at_t[2] = {NULL, NULL};
  for (int k = 0; k < nsides; k++) at_t[side0 + k] = w[k]->pose;
  wb_record_pose_cache cache; /* the poses at t_eq read beyond them */
  const int posed = !kin && wb_record_poses_rows(src->r, src->row0, (size_t)steps, at_t, &cache);
  double lagged[2][LAG_CHUNK * WB_POSE_N];
  int lag_ok[2] = {0, 0};
  wb_joint_memo memo[2]; /* at t and at t_eq */
  wb_joint_memo_init(&memo[0]);
  wb_joint_memo_init(&memo[1]);
  double bp[WB_POSE_N];
  const double *body = body_template(src, bp);
  const unsigned shared = kin ? wb_kinematics_shared_angles(src->k) : 0u;
  /* the poses' body slots are the template's unless made by another path
   * (the pose columns): each is compared, to the bit */
  body_fix bfix;
  const body_fix *fix = body_fix_init(&bfix, body, side0, nsides, h) ? &bfix : NULL;
  for (int k = 0; k < nsides; k++) w[k]->shift = shift;
  for (int i = 0; i < steps; i++) {
    double t = rec_t ? rec_t[i] : t0 + i * T / steps;
    if (!kin && !shift && i % LAG_CHUNK == 0) {
      const int m = steps - i < LAG_CHUNK ? steps - i : LAG_CHUNK;
      for (int k = 0; k < nsides; k++)
        lag_ok[k] = record_lagged(src, (wb_side)(side0 + k), i, m, T, &cache, lagged[k]);
    }
    /* e = 0: the states at t; e = 1: at t_eq (Wagner terms, App. D) */
    for (int e = 0; e <= !shift; e++) {
      const double te = e ? t - 0.125 * T : t;
      double own[2][WB_POSE_N], *pose[2] = {own[0], own[1]};
      int skip[2] = {1, 1}, todo = 0;
      for (int k = 0; k < nsides; k++) {
        if (!e) {
          w[k]->t[i] = t;
          pose[k] = w[k]->pose + (size_t)WB_POSE_N * (size_t)i;
        } else if (lag_ok[k]) {
          pose[k] = lagged[k] + (size_t)WB_POSE_N * (size_t)(i % LAG_CHUNK);
        }
        skip[k] = e ? lag_ok[k] : posed;
        todo |= !skip[k];
      }
      wb_status st = WB_OK;
      if (todo) st = source_poses(src, nsides, side0, shared, i, t, T, e, body, pose, skip, d, ctx);
      for (int k = 0; k < nsides && st == WB_OK; k++) {
        const wb_side side = (wb_side)(side0 + k);
        const body_fix *fk = fix && !memcmp(pose[k] + WB_POSE_SP, body + WB_POSE_SP,
                                            sizeof(double) * (WB_POSE_N - WB_POSE_SP))
                                 ? fix
                                 : NULL;
        st = e ? state_eq_at(w[k], side, i, te, h, pose[k], &memo[1], fk, ctx)
               : state_at(w[k], side, i, te, h, pose[k], &memo[0], fk, ctx);
        if (st == WB_OK && d) step_tangents(w[k], d, k, side, i, te, pose[k], e, &memo[e]);
      }
      if (st != WB_OK) return st;
    }
  }
  for (int k = 0; k < nsides; k++) wing_points(w[k], steps, need, g);
  return WB_OK;
}

wb_status wst_build_states(struct wb_wing_state_table *const w[2], const wb_record *r,
                           size_t row0, const double h[3], int steps, wb_context *ctx) {
  const wst_source src = wst_source_record(r, row0);
  const unsigned none[QSM_PT_COUNT] = {0};
  return build_wing(w, 2, WB_RIGHT, &src, h, steps, 0, none, NULL, NULL, ctx);
}

/* Steps per chunk of build_wings. */
enum { POSE_CHUNK = 8 };

/* 1 when a and b are the same double to the bit. */
static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* One memo per state of a chunk (step, t or t_eq, side), filled with the
 * array sincos of the joint angles (g->vector_alpha: the batch's array
 * stages). pose[i][e][side]: the chunk's poses (e = 1 at t_eq). An angle
 * equal to the same joint's of the right wing at that time or of the step
 * before (the stroke plane, a body at rest, the angles the wings share)
 * takes that one's values: only the others go to the vector function. */
static void prefill_memos(int n, int nsides, int eqs, double *pose[][2][2],
                          wb_joint_memo memo[][2][2]) {
  enum { NJ = 7, MAXA = POSE_CHUNK * 2 * 2 * NJ };
  const int per_step = (eqs + 1) * nsides * NJ;
  double phi[MAXA], sn[MAXA], cs[MAXA], uphi[MAXA], usn[MAXA], ucs[MAXA];
  int src[MAXA], uidx[MAXA], m = 0, nu = 0;
  for (int i = 0; i < n; i++)
    for (int e = 0; e <= eqs; e++)
      for (int side = 0; side < nsides; side++, m += NJ)
        wb_wing_joint_angles(pose[i][e][side], (wb_side)side, phi + m);
  for (int st = 0, a = 0; st < m / NJ; st++)
    for (int k = 0; k < NJ; k++, a++) {
      const int b1 = st % nsides ? a - NJ : -1, b2 = a - per_step;
      if (b1 >= 0 && same_bits(phi[a], phi[b1])) {
        src[a] = src[b1];
      } else if (b2 >= 0 && same_bits(phi[a], phi[b2])) {
        src[a] = src[b2];
      } else {
        src[a] = a;
        uidx[nu] = a;
        uphi[nu++] = phi[a];
      }
    }
  wb_vsincos(nu, uphi, usn, ucs);
  for (int u = 0; u < nu; u++) {
    sn[uidx[u]] = usn[u];
    cs[uidx[u]] = ucs[u];
  }
  for (int a = 0; a < m; a++) {
    sn[a] = sn[src[a]];
    cs[a] = cs[src[a]];
  }
  m = 0;
  for (int i = 0; i < n; i++)
    for (int e = 0; e <= eqs; e++)
      for (int side = 0; side < nsides; side++, m += NJ)
        wb_joint_memo_set(&memo[i][e][side], phi + m, sn + m, cs + m);
}

/* The right wing (nsides 1: mirrored flight) or both wings of parametric
 * kinematics, without tangents, POSE_CHUNK steps at a time: the poses by
 * pairs (wb_kinematics_pose_pair), then the states through one joint memo
 * at t and one at t_eq, so that what the wings share (body channels, sin s,
 * equal angles, their joints' sines and cosines) is computed once; the
 * numbers are build_wing's for each wing. With g->vector_alpha every state
 * has its memo filled by the array sincos instead. */
static wb_status build_wings(wst_table *tb, const wst_source *src, int nsides, const double h[3],
                             int steps, int shift, const unsigned need[QSM_PT_COUNT],
                             const wst_geometry *g, wb_context *ctx) {
  const wb_kinematics *k = src->k;
  const double t0 = src->t0, T = 1.0 / wb_kinematics_frequency(k);
  const int vec = g && g->vector_alpha;
  double bp[WB_POSE_N];
  const double *body = body_template(src, bp);
  const unsigned shared = wb_kinematics_shared_angles(k);
  struct wb_wing_state_table *w[2] = {&tb->wing[WB_RIGHT], &tb->wing[WB_LEFT]};
  /* not with the array sincos, whose bits the frame's stroke plane would
   * not have */
  body_fix bfix;
  const body_fix *fix = !vec && body_fix_init(&bfix, body, WB_RIGHT, nsides, h) ? &bfix : NULL;
  wb_joint_memo memo[2], vm[POSE_CHUNK][2][2];
  wb_joint_memo_init(&memo[0]);
  wb_joint_memo_init(&memo[1]);
  for (int i0 = 0; i0 < steps; i0 += POSE_CHUNK) {
    const int n = steps - i0 < POSE_CHUNK ? steps - i0 : POSE_CHUNK;
    double pe[POSE_CHUNK][2][WB_POSE_N], *pose[POSE_CHUNK][2][2];
    for (int c = 0; c < n; c++) {
      const int i = i0 + c;
      const double t = t0 + i * T / steps;
      for (int side = 0; side < nsides; side++) {
        w[side]->t[i] = t;
        pose[c][0][side] = w[side]->pose + (size_t)WB_POSE_N * (size_t)i;
        pose[c][1][side] = pe[c][side];
      }
      wb_kinematics_pose_pair(k, t, shared, body, pose[c][0][WB_RIGHT],
                              nsides > 1 ? pose[c][0][WB_LEFT] : NULL);
      if (!shift) /* for the rates at t_eq alone */
        wb_kinematics_rates_pair(k, t - 0.125 * T, shared, body, pe[c][WB_RIGHT],
                                 nsides > 1 ? pe[c][WB_LEFT] : NULL);
    }
    if (vec) prefill_memos(n, nsides, !shift, pose, vm);
    for (int c = 0; c < n; c++) {
      const int i = i0 + c;
      const double t = t0 + i * T / steps;
      for (int e = 0; e <= !shift; e++)
        for (int side = 0; side < nsides; side++) {
          wb_joint_memo *mm = vec ? &vm[c][e][side] : &memo[e];
          wb_status st = e ? state_eq_at(w[side], (wb_side)side, i, t - 0.125 * T, h,
                                         pose[c][1][side], mm, fix, ctx)
                           : state_at(w[side], (wb_side)side, i, t, h, pose[c][0][side], mm, fix,
                                      ctx);
          if (st != WB_OK) return st;
        }
    }
  }
  for (int side = 0; side < nsides; side++) {
    w[side]->shift = shift;
    wing_points(w[side], steps, need, g);
  }
  return WB_OK;
}

wb_status wst_build(wst_table *tb, const wst_source *src, const double hinge[3], int steps,
                    const unsigned need[QSM_PT_COUNT], const wst_geometry *g,
                    wst_tangents *d, wb_context *ctx) {
  tb->wing[WB_RIGHT].steps = tb->wing[WB_LEFT].steps = 0;
  tb->wing[WB_LEFT].mirrored = 0;
  wing_use(&tb->wing[WB_LEFT], &tb->wing[WB_LEFT].own); /* not the right's now */
  const int kin = src->kind == WST_SOURCE_KINEMATICS;
  const double t0 = kin ? src->t0 : 0.0;
  if (!isfinite(t0)) return wb_fail(ctx, WB_ERR_NONFINITE, "wb_qsm_eval: t0 not finite");
  const double *h = hinge;
  if (!wb_all_finite(h, 3)) return wb_fail(ctx, WB_ERR_NONFINITE, "wb_qsm_eval: hinge not finite");
  const int shift = source_shift(src, steps);
  const int mirror = source_mirror(src, d);
  if (d) {
    wb_kinematics_pose_plan(src->k, d->params, d->nd, &d->plan);
    d->pt_rows = body_constant(src->k) ? WB_POSE_SP : WB_POSE_N;
  }
  if (kin && !d && !src->times) {
    wb_status st = build_wings(tb, src, mirror ? 1 : 2, h, steps, shift, need, g, ctx);
    if (st != WB_OK) return st;
  } else if (!kin && wst_record_fill(tb, src->r, src->row0, h, steps)) {
    for (int side = 0; side < 2; side++) wing_points(&tb->wing[side], steps, need, g);
  } else {
    struct wb_wing_state_table *const w[2] = {&tb->wing[WB_RIGHT], &tb->wing[WB_LEFT]};
    wb_status st = build_wing(w, mirror ? 1 : 2, WB_RIGHT, src, h, steps, shift, need, g, d, ctx);
    if (st != WB_OK) return st;
  }
  if (mirror) {
    /* the left wing's table is the right wing's, unchanged: the left
     * wing's state in the mirrored world is the right one's (frames.h);
     * copying it was ~5% of a mirrored data-driven evaluation at 100 steps */
    wing_use(&tb->wing[WB_LEFT], &tb->wing[WB_RIGHT].own);
    tb->wing[WB_LEFT].geometry = tb->wing[WB_RIGHT].geometry;
    tb->wing[WB_LEFT].has_geometry = tb->wing[WB_RIGHT].has_geometry;
  }
  for (int side = 0; side < 2; side++) {
    tb->wing[side].shift = shift;
    tb->wing[side].mirrored = mirror;
    tb->wing[side].steps = steps;
  }
  return WB_OK;
}

/* ---- the public view ------------------------------------------------------------------- */

static int in_range(const wb_wing_state_table *t, int i) { return t && i >= 0 && i < t->steps; }

int wb_wing_state_table_steps(const wb_wing_state_table *t) { return t ? t->steps : 0; }

const double *wb_wing_state_table_times(const wb_wing_state_table *t) {
  return t && t->steps > 0 ? t->t : NULL;
}

const double *wb_wing_state_table_pose(const wb_wing_state_table *t, int i) {
  return in_range(t, i) ? t->pose + (size_t)WB_POSE_N * (size_t)i : NULL;
}

const wb_wing_state *wb_wing_state_table_state(const wb_wing_state_table *t, int i) {
  return in_range(t, i) ? &t->state[i] : NULL;
}

const wb_wing_state *wb_wing_state_table_state_eq(const wb_wing_state_table *t, int i) {
  return in_range(t, i) ? wst_state_eq(t, i, qsm_eq_step(i, t->steps)) : NULL;
}

const double *wb_wing_state_table_pivot(const wb_wing_state_table *t, int i) {
  return in_range(t, i) ? &t->r_hinge[3 * i] : NULL;
}

/* The evaluator's one-point formulas (wst_point_values, qsm_flow_ex,
 * wst_reynolds_of), so the numbers are bit for bit those its terms read. */
wb_status wb_wing_state_table_point(const wb_wing_state_table *t, int i, wb_table_point pt,
                                    wb_point_state *out) {
  if (!t || !out) return WB_ERR_NULL;
  if (!in_range(t, i) || (int)pt < 0 || pt >= WB_TABLE_POINT_COUNT) return WB_ERR_DOMAIN;
  if (!t->has_geometry) return WB_ERR_UNSUPPORTED;
  const wb_wing_state *s = &t->state[i];
  const double *p = t->geometry.p[pt];
  qsm_point_va(s, p[0], p[1], out->v, out->a);
  out->alpha_x = qsm_flow_ex(out->v, 0, 1).alpha;
  out->alpha_y = qsm_flow_ex(out->v, 1, 1).alpha;
  out->re = wst_reynolds_of(out->v, QSM_RE_TOTAL, t->geometry.kre);
  out->re_x = wst_reynolds_of(out->v, QSM_RE_X, t->geometry.kre);
  out->re_y = wst_reynolds_of(out->v, QSM_RE_Y, t->geometry.kre);
  return WB_OK;
}

/* ---- a table of its own ---------------------------------------------------------------- */

wb_wing_state_table *wb_wing_state_table_create(int max_steps, wb_context *ctx) {
  if (max_steps < 1) {
    (void)wb_fail(ctx, WB_ERR_DOMAIN, "wb_wing_state_table_create: max_steps %d < 1", max_steps);
    return NULL;
  }
  struct wb_wing_state_table *w = calloc(1, sizeof *w);
  if (!w || !wing_alloc(w, (size_t)max_steps, 0)) {
    wb_wing_state_table_destroy(w);
    (void)wb_fail(ctx, WB_ERR_NOMEM, "wb_wing_state_table_create: out of memory");
    return NULL;
  }
  w->max_steps = max_steps;
  return w;
}

void wb_wing_state_table_destroy(wb_wing_state_table *t) {
  if (!t) return;
  wing_free(t);
  free(t);
}

wb_status wb_wing_state_table_build(wb_wing_state_table *t, const wb_kinematics *k,
                                    wb_side side, const double hinge[3], double t0, int steps,
                                    const double *times, wb_context *ctx) {
  if (!t || !k) return wb_fail(ctx, WB_ERR_NULL, "wb_wing_state_table_build: NULL argument");
  if (t->max_steps < 1)
    return wb_fail(ctx, WB_ERR_UNSUPPORTED,
                   "wb_wing_state_table_build: an evaluator's table (wb_qsm_state_table)");
  t->steps = 0;
  if (side != WB_RIGHT && side != WB_LEFT)
    return wb_fail(ctx, WB_ERR_DOMAIN, "wb_wing_state_table_build: side %d", (int)side);
  if (steps < 1 || steps > t->max_steps)
    return wb_fail(ctx, WB_ERR_SIZE, "wb_wing_state_table_build: steps %d outside 1..%d", steps,
                   t->max_steps);
  const double h0[3] = {0, 0, 0}, *h = hinge ? hinge : h0;
  if (!times && !isfinite(t0))
    return wb_fail(ctx, WB_ERR_NONFINITE, "wb_wing_state_table_build: t0 not finite");
  if (times && !wb_all_finite(times, steps))
    return wb_fail(ctx, WB_ERR_NONFINITE, "wb_wing_state_table_build: a time not finite");
  if (!wb_all_finite(h, 3))
    return wb_fail(ctx, WB_ERR_NONFINITE, "wb_wing_state_table_build: hinge not finite");
  wst_source src = wst_source_kinematics(k, t0);
  src.times = times;
  const unsigned none[QSM_PT_COUNT] = {0};
  struct wb_wing_state_table *const w[1] = {t};
  wb_status st = build_wing(w, 1, side, &src, h, steps, source_shift(&src, steps), none, NULL,
                            NULL, ctx);
  if (st != WB_OK) return st;
  t->mirrored = 0;
  t->steps = steps;
  return WB_OK;
}
