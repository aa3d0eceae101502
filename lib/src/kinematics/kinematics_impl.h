/* Private: what the kinematics layer (waveform.c, kinematics.c, frames.c)
 * offers the layers above it beyond the public headers: pose columns along
 * selected parameters, the mirror-symmetry test, the rate-only wing state
 * and the waveform evaluation on a shared sincos. The wing-state table
 * (qsm/wing_state_table.c) is built with them. */
#ifndef WB_KINEMATICS_IMPL_H
#define WB_KINEMATICS_IMPL_H

#include <stdint.h>
#include <string.h>

#include "base/wb_math.h"

#include "wingbeat/frames.h"
#include "wingbeat/kinematics.h"
#include "wingbeat/waveform.h"

/* Knot i of a spline of n samples whose knots were not set (waveform.c:
 * uniform). The writer leaves such knots out, so that the reader makes the
 * same ones (a fraction of the cycle times 2π need not give 2π i / n back). */
static inline double wb_spline_default_knot(int i, int n) { return WB_TWO_PI * i / n; }

/* wb_kinematics_pose (kinematics.c) with only the selected columns of
 * ∂pose/∂p: dpose[r * nd + j] = ∂pose_r/∂p_params[j] (unmirrored, as
 * wb_kinematics_pose), live[r] = 0 where row r is zero in every column, and
 * pt (NULL: not wanted) ∂pose/∂t at fixed parameters: each angle jet
 * (θ, θ̇, θ̈) → (θ̇, θ̈, θ⃛), v_g → a_g, a_g → its rate. Blocks without a
 * selected parameter are evaluated without derivatives. work: 3 × (largest
 * block's parameter count) doubles. */
void wb_kinematics_pose_columns(const wb_kinematics *k, wb_side side, double t,
                                const int *params, int nd, double pose[WB_POSE_N],
                                double *dpose, int live[WB_POSE_N], double pt[WB_POSE_N],
                                double *work);

/* The parameter layout of wb_kinematics_pose_columns for the directions
 * params[0..nd) (kept, not copied): each block's first parameter and
 * count, and the range of columns j whose params[j] fall in it
 * (kinematics.c: block 0 the frequency, then the wing waveforms, then the
 * body signals). Valid while k's waveform families and signal kinds, and
 * so its parameter layout, stay as they were. */
enum { WB_POSE_PLAN_BLOCKS = 14 };
typedef struct wb_pose_plan {
  const int *params;
  int nd, nb;
  int first[WB_POSE_PLAN_BLOCKS], count[WB_POSE_PLAN_BLOCKS];
  int jlo[WB_POSE_PLAN_BLOCKS], jhi[WB_POSE_PLAN_BLOCKS]; /* jlo > jhi: none selected */
} wb_pose_plan;

void wb_kinematics_pose_plan(const wb_kinematics *k, const int *params, int nd,
                             wb_pose_plan *plan);

/* wb_kinematics_pose_columns of the wings with pose[side] not NULL at t
 * (arrays indexed by side; pt[side] NULL: not wanted), each wing's numbers
 * those of its own call to the last bit, with what both share computed
 * once: sin s and cos s, the body channels (values, columns, ∂/∂t), and
 * the waveform values of the angles in `shared`
 * (wb_kinematics_shared_angles) whose left-wing parameters are not
 * selected; the layout from plan. work as there. */
void wb_kinematics_pose_sides(const wb_kinematics *k, const wb_pose_plan *plan, double t,
                              unsigned shared, double *const pose[2], double *const dpose[2],
                              int *const live[2], double *const pt[2], double *work);
/* wb_kinematics_pose_sides of one wing (pt NULL: not wanted). */
void wb_kinematics_pose_side(const wb_kinematics *k, const wb_pose_plan *plan, wb_side side,
                             double t, double pose[WB_POSE_N], double *dpose,
                             int live[WB_POSE_N], double pt[WB_POSE_N], double *work);

/* 1 when the left wing is the right wing's mirror image about the body's
 * x-z plane, and stays so along the parameter directions params[0..nd)
 * (NULL: the first nd parameters; nd = 0: none) (kinematics.c): symmetric
 * wing kinematics, lateral speed, roll and yaw absent or constant 0, and no
 * direction among those three channels' parameters. Then the left wing's
 * state in the mirrored world (frames.h) is the right wing's. */
int wb_kinematics_mirror_symmetric(const wb_kinematics *k, const int *params, int nd);

/* wb_wing_state_compute (frames.c) with only ω_b,w, ω_b, ω_w and v_b set,
 * the same to the last bit; ψ_w, a_b and R are left as they were. The
 * Wagner terms read only ω_w and v_b of the state at t_eq. */
wb_status wb_wing_state_rates(const double pose[WB_POSE_N], wb_side side,
                              const double hinge[3], wb_wing_state *state);

/* The sine and cosine of each joint angle of the last state computed with
 * this memo (frames.c): a joint whose angle is bit for bit the last one's
 * reuses them, so the results are those without a memo. The constant
 * stroke-plane joint of every step and the joints one wing shares with the
 * other are the hits. wb_joint_memo_init before the first use. */
typedef struct wb_joint_memo {
  uint64_t key[7]; /* the angles' bits */
  double c[7], s[7];
} wb_joint_memo;

void wb_joint_memo_init(wb_joint_memo *m);

/* sin φ, cos φ of joint k (0 yaw .. 6 feathering) through the memo; inline,
 * for the state tangents of wing_state_table.c read it once per joint too. */
static inline void wb_joint_memo_sincos(wb_joint_memo *memo, int k, double phi, double *sn,
                                        double *cs) {
  uint64_t key;
  memcpy(&key, &phi, sizeof key);
  if (key != memo->key[k]) {
    double c, s;
    wb_sincos(phi, &s, &c);
    memo->key[k] = key;
    memo->c[k] = c;
    memo->s[k] = s;
  }
  *sn = memo->s[k];
  *cs = memo->c[k];
}

/* The seven joint angles φ_k of a pose's chain (yaw, pitch, roll, stroke
 * plane, positional, elevation, feathering; the left wing's in the mirrored
 * world), as the state computes them to the bit (frames.c). */
void wb_wing_joint_angles(const double pose[WB_POSE_N], wb_side side, double phi[7]);

/* Fills a memo with given sines and cosines of the angles phi (from
 * wb_wing_joint_angles): a state then reads them instead of its own. */
void wb_joint_memo_set(wb_joint_memo *m, const double phi[7], const double sn[7],
                       const double cs[7]);

/* wb_wing_state_compute (rates_only = 0) or wb_wing_state_rates (1) through
 * a joint memo (frames.c). */
wb_status wb_wing_state_memo(const double pose[WB_POSE_N], wb_side side, const double hinge[3],
                             int rates_only, wb_joint_memo *memo, wb_wing_state *state);

/* The part of the rotation chain (frames.c) that a pose's body slots
 * (WB_POSE_SP on) fix, for the wing joints to be carried on from: the
 * chain through the stroke-plane joint, R_g,b R2(π/2 − θ_SP), its angular
 * velocity and acceleration, v_g and a_g (and, for a body that moves, ω_b,
 * ψ_b and the hinge) in those components. A constant body fixes it for a
 * whole wingbeat. */
typedef struct wb_body_frame {
  int moving; /* 0: attitude, rates and accelerations of the body all zero */
  double R[9];
  double omega_bw[3], psi_bw[3], vg[3], ag[3];
  double omega_b[3], psi_b[3], h[3]; /* moving only */
} wb_body_frame;

/* The frame of pose's body slots for a wing (the left one's in the
 * mirrored world) with that hinge (NULL: the centre of mass). Errors:
 * WB_ERR_NULL, WB_ERR_DOMAIN (side), WB_ERR_NONFINITE (any slot of pose,
 * the hinge). */
wb_status wb_body_frame_init(const double pose[WB_POSE_N], wb_side side, const double hinge[3],
                             wb_body_frame *f);

/* wb_wing_state_memo of the pose whose wing slots (before WB_POSE_SP) are
 * pose's and whose body slots are those f was made from: the same state to
 * the last bit, the body part not computed again. memo NULL: none. Errors:
 * WB_ERR_NONFINITE (a wing slot). */
wb_status wb_wing_state_framed(const double pose[WB_POSE_N], const wb_body_frame *f,
                               int rates_only, wb_joint_memo *memo, wb_wing_state *state);

/* The functions of the parameters alone that a waveform keeps (waveform.c):
 * F(K), F'(K) of the saturated sines (paper_positional: asin K), K(φ),
 * K'(φ) of paper_feathering; 0 for other families. */
const double *wb_waveform_shape_consts(const wb_waveform *w);

/* wb_waveform_eval without parameter derivatives, given sin s and cos s,
 * its numbers bit for bit (waveform.c; kinematics.c shares one sincos among
 * a wing's angles): g[0..2], the value and two phase derivatives, which is
 * all a pose takes (the third one left out: ~34 instructions per wing step
 * of the data-driven two-wing hover, callgrind); _d all four, with the
 * parameter derivatives dg as there. */
void wb_waveform_eval_sc(const wb_waveform *w, double s, double sin_s, double cos_s,
                         double g[3]);
/* The same, the value and the first phase derivative alone (the poses of
 * wb_kinematics_rates_pair). */
void wb_waveform_rates_sc(const wb_waveform *w, double s, double sin_s, double cos_s,
                          double g[2]);
void wb_waveform_eval_sc_d(const wb_waveform *w, double s, double sin_s, double cos_s,
                           double g[4], double *dg);

/* 1 when a and b evaluate to the same numbers at every phase: one family,
 * mode and size, the same parameters bit for bit (and knots) (waveform.c). */
int wb_waveform_same(const wb_waveform *a, const wb_waveform *b);

/* Bit i set when the left wing's angle i (wb_wing_angle) has the right
 * wing's waveform (wb_waveform_same); all set for symmetric kinematics
 * (kinematics.c). */
unsigned wb_kinematics_shared_angles(const wb_kinematics *k);

/* Both wings' poses at t (left NULL: the right wing's alone), each as
 * wb_kinematics_pose(k, side, t, pose, NULL) gives it to the last bit, with
 * what they share computed once: the body channels, sin s and cos s, and the
 * angles in `shared` (wb_kinematics_shared_angles) (kinematics.c). body: NULL,
 * or a pose whose body slots (WB_POSE_SP on) are copied instead of evaluated,
 * for body channels that are all constant. */
void wb_kinematics_pose_pair(const wb_kinematics *k, double t, unsigned shared,
                             const double *body, double right[WB_POSE_N],
                             double left[WB_POSE_N]);
/* The same with every wing angle's acceleration slot 0, the other slots to
 * the last bit as there: the poses of states whose rates alone are wanted
 * (wb_wing_state_framed with rates_only: the states at t_eq), without the
 * second derivatives. */
void wb_kinematics_rates_pair(const wb_kinematics *k, double t, unsigned shared,
                              const double *body, double right[WB_POSE_N],
                              double left[WB_POSE_N]);

#endif
