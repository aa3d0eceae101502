/* Private: the wing-state table (wing_state_table.c), the QSM's per-step
 * kinematics (DESIGN.md "Data flow"): built once per evaluation from a pose
 * source -- parametric kinematics or the rows of a flight record, behind
 * the one interface below -- it holds per time step the pose, the wing
 * state (and the state at t_eq = t − T/8 of the Wagner terms), the pivot's
 * global position, the one-point quantities at the representative points
 * (v_w, a_w, α, Re at p̂) and, on request, the state tangents along
 * selected kinematic parameters. The value pass (qsm_eval.c) and the
 * derivative pass (qsm_deriv.c) each loop over it. The public read-only
 * view is wingbeat/wing_state_table.h. The private prototypes of the
 * kinematics layer it is built with are kinematics/kinematics_impl.h. */
#ifndef WB_WING_STATE_TABLE_IMPL_H
#define WB_WING_STATE_TABLE_IMPL_H

#include <math.h>
#include <stddef.h>

#include "wingbeat/frames.h"
#include "wingbeat/kinematics.h"
#include "wingbeat/record.h"
#include "wingbeat/wing_state_table.h"
#include "base/wb_math.h"
#include "kinematics/kinematics_impl.h"

/* Reynolds-number kinds (App. B): Re, Re_x, Re_y. */
typedef enum qsm_re { QSM_RE_TOTAL = 0, QSM_RE_X = 1, QSM_RE_Y = 2 } qsm_re;

/* Representative points (order of wb_representative_points). */
typedef enum qsm_point {
  QSM_PT_TC = 0,
  QSM_PT_TD,
  QSM_PT_WG,
  QSM_PT_TC_SP,
  QSM_PT_TD_SP,
  QSM_PT_WG_SP,
  QSM_PT_COUNT
} qsm_point;

/* ---- kinematics at a wing point (the table, qsm_eval.c, qsm_points.c) ---- */

/* Velocity (and acceleration when a != NULL) of wing point p = (x, y, 0). */
static inline void qsm_point_va(const wb_wing_state *s, double x, double y, double v[3],
                            double a[3]) {
  const double *w = s->omega;
  /* ω × p */
  double wx = -w[2] * y, wy = w[2] * x, wz = w[0] * y - w[1] * x;
  v[0] = s->v_b[0] + wx;
  v[1] = s->v_b[1] + wy;
  v[2] = s->v_b[2] + wz;
  if (a) {
    const double *ps = s->psi;
    /* a_b + ψ × p + ω × (ω × p) (Sec. II A) */
    a[0] = s->a_b[0] - ps[2] * y + (w[1] * wz - w[2] * wy);
    a[1] = s->a_b[1] + ps[2] * x + (w[2] * wx - w[0] * wz);
    a[2] = s->a_b[2] + ps[0] * y - ps[1] * x + (w[0] * wy - w[1] * wx);
  }
}

/* In-plane speed, angle of attack and its cosine / sine for the chordwise
 * (i = 0, x–z plane) or spanwise (i = 1, y–z plane) direction (frames.h:
 * α = atan2(−v_z, |v_i|)). */
typedef struct qsm_flow {
  double speed, alpha, cos_a, sin_a;
} qsm_flow;

/* with_alpha = 0 leaves alpha 0: cos α and sin α come from v directly, so
 * the arctangent is only paid where the C_L polynomial needs α itself.
 * For u > 0, α = atan(−v_z / u): the same angle up to the rounding of the
 * quotient (~1e-16 relative) at ~60 instead of ~140 instructions
 * (glibc, callgrind); u = 0 keeps atan2's ±π/2 and signed zeros. */
static inline qsm_flow qsm_flow_ex(const double v[3], int spanwise, int with_alpha) {
  qsm_flow f;
  double u = fabs(v[spanwise ? 1 : 0]);
  f.speed = sqrt(u * u + v[2] * v[2]);
  f.alpha = !with_alpha ? 0.0 : u > 0.0 ? atan(-v[2] / u) : atan2(-v[2], u);
  if (f.speed > 0.0) {
    f.cos_a = u / f.speed;
    f.sin_a = -v[2] / f.speed;
  } else {
    f.cos_a = 1.0;
    f.sin_a = 0.0;
  }
  return f;
}

static inline qsm_flow qsm_flow_of(const double v[3], int spanwise) {
  return qsm_flow_ex(v, spanwise, 1);
}

static inline double qsm_sgn(double x) { return (x > 0.0) - (x < 0.0); }

/* Wagner scale sign(a) sqrt(L |a|) (App. D). */
static inline double qsm_wagner_scale(double a, double L) { return qsm_sgn(a) * sqrt(L * fabs(a)); }

/* What a step has to compute at each representative point, and which
 * dynamic-pressure integrals, for the enabled terms and the Reynolds groups
 * (wb_qsm_plan_init). Flows are in the point's own plane: chordwise for
 * QSM_PT_TC .. QSM_PT_WG, spanwise for the _SP points. */
enum {
  QSM_NEED_V = 1,    /* velocity v(p̂) */
  QSM_NEED_FLOW = 2, /* speed and α of v(p̂) */
  QSM_NEED_ACC = 4,  /* acceleration and the Wagner scale sign(a) sqrt(L|a|) */
  QSM_NEED_EQ = 8,   /* v, speed and α at t_eq */
  QSM_NEED_RE = 16,  /* Re, Re_x, Re_y: bits QSM_NEED_RE << qsm_re */
  QSM_NEED_ALPHA = 128,   /* α itself (C_L polynomial), not only cos α, sin α */
  QSM_NEED_ALPHA_EQ = 256 /* α at t_eq */
};

/* One-point quantities of a representative point (App. B, App. D). */
typedef struct qsm_pointval {
  double v[3], a[3]; /* velocity; acceleration (QSM_NEED_ACC) */
  qsm_flow f;        /* of v in the point's plane */
  double k;          /* Wagner scale sign(a_i) sqrt(L|a_i|) (App. D) */
  double ve[3];      /* velocity at t_eq */
  qsm_flow fe;
  double re[3];      /* Re, Re_x, Re_y at p̂ (those planned) */
} qsm_pointval;

/* Where the representative points are and what scales their quantities
 * (qsm.h): p[pt] (x, y of the wing frame), the Wagner lengths c_m
 * (chordwise) and R (spanwise), and c_m / ν of the Reynolds numbers. */
typedef struct wst_geometry {
  const double *p[QSM_PT_COUNT];
  double mean_chord, length, kre;
  /* 1: the angles of attack of a wing's steps are taken together, through
   * the array arctangent (numerics/vmath.h: SIMD, ~2e-16 relative, or
   * libm's bits on the portable path); 0: one by one with libm */
  int vector_alpha;
} wst_geometry;

/* Component `kind` of wb_reynolds (frames.h) alone: the norm of the whole,
 * the x–z or the y–z velocity, times c_m / ν. */
static inline double wst_reynolds_of(const double v[3], qsm_re kind, double k) {
  switch (kind) {
  /* sqrt of the sum of squares rather than hypot (rounding differs by at
   * most an ulp; no overflow at wing speeds): 4 hypot calls were ~200
   * instructions per data-driven step */
  case QSM_RE_X: return sqrt(v[0] * v[0] + v[2] * v[2]) * k;
  case QSM_RE_Y: return sqrt(v[1] * v[1] + v[2] * v[2]) * k;
  case QSM_RE_TOTAL: break;
  }
  return wb_norm3(v) * k;
}

/* The quantities `need` (QSM_NEED_*) of representative point pt of state s
 * (and se at t_eq) into o; the fields not asked for are left as they were. */
static inline void wst_point_values(const wst_geometry *g, unsigned need, int pt,
                                    const wb_wing_state *s, const wb_wing_state *se,
                                    qsm_pointval *o) {
  const double *p = g->p[pt];
  const int sp = pt >= QSM_PT_TC_SP;
  qsm_point_va(s, p[0], p[1], o->v, need & QSM_NEED_ACC ? o->a : NULL);
  if (need & QSM_NEED_FLOW) o->f = qsm_flow_ex(o->v, sp, (need & QSM_NEED_ALPHA) != 0);
  if (need & QSM_NEED_ACC)
    o->k = sp ? qsm_wagner_scale(o->a[1], g->length) : qsm_wagner_scale(o->a[0], g->mean_chord);
  if (need & QSM_NEED_EQ) {
    qsm_point_va(se, p[0], p[1], o->ve, NULL);
    o->fe = qsm_flow_ex(o->ve, sp, (need & QSM_NEED_ALPHA_EQ) != 0);
  }
  /* the point's in-plane Re is its flow's speed times c_m / ν (|v_i|² = v_i²:
   * the same bits as wst_reynolds_of, without a second square root; the
   * batch's lanes do the same) */
  for (int r = 0; r < 3; r++)
    if (need & (QSM_NEED_RE << r))
      o->re[r] = (need & QSM_NEED_FLOW) && r == (sp ? QSM_RE_Y : QSM_RE_X)
                     ? o->f.speed * g->kre
                     : wst_reynolds_of(o->v, (qsm_re)r, g->kre);
}

/* Rows of a step's state tangent (each nd values, one per direction):
 * ω, ψ, v_b, a_b (the 12 state scalars the QSM reads), δ (R_g,w's tangent,
 * dR = R [δ]×), the pivot h_w = R_b,wᵀ h, then ω and v_b of the state at
 * t_eq when it is not a shift of the table. */
enum {
  QSM_TS_W = 0,
  QSM_TS_PSI = 3,
  QSM_TS_VB = 6,
  QSM_TS_AB = 9,
  QSM_TS_DELTA = 12,
  QSM_TS_HW = 15,
  QSM_TS_WE = 18,
  QSM_TS_VBE = 21,
  QSM_TS_N = 24
};
/* Bit of the rows r .. r + 2 (r a QSM_TS_* above) in a step's live mask:
 * clear when those rows are zero in every direction. */
#define QSM_TS_LIVE(r) (1u << ((r) / 3))

/* ---- the pose source ------------------------------------------------------ */

/* Where the table takes its poses from: parametric kinematics sampled at
 * t_i = t0 + i T/steps, or the rows row0 .. row0 + steps − 1 of a flight
 * record (t_i its time column). Only wing_state_table.c looks at the kind. */
typedef enum wst_source_kind { WST_SOURCE_KINEMATICS = 0, WST_SOURCE_RECORD = 1 } wst_source_kind;
typedef struct wst_source {
  wst_source_kind kind;
  const wb_kinematics *k; /* WST_SOURCE_KINEMATICS */
  double t0;
  const wb_record *r;     /* WST_SOURCE_RECORD */
  size_t row0;
  const double *times;    /* kinematics sampled at times[i] instead of
                             t0 + i T/steps (NULL: those); never a shift */
} wst_source;

static inline wst_source wst_source_kinematics(const wb_kinematics *k, double t0) {
  return (wst_source){WST_SOURCE_KINEMATICS, k, t0, NULL, 0, NULL};
}
static inline wst_source wst_source_record(const wb_record *r, size_t row0) {
  return (wst_source){WST_SOURCE_RECORD, NULL, 0.0, r, row0, NULL};
}
/* 1 when the source's object is set. */
int wst_source_valid(const wst_source *src);
/* Wingbeat frequency (Hz): the kinematics' or the record's frequency_hz. */
double wst_source_frequency(const wst_source *src);
/* The parametric kinematics behind the source, NULL for a record (the
 * derivative pass needs the parameter vector). */
const wb_kinematics *wst_source_kinematics_of(const wst_source *src);

/* ---- state tangents ------------------------------------------------------- */

/* The directions along which the table carries state tangents (a
 * parametric source only) and the workspace of one build. */
typedef struct wst_tangents {
  const int *params; /* nd indices into the flat parameter vector */
  int nd, np_full;
  int jf;            /* position of "frequency" among params, −1 if absent */
  double t0, f;
  const double *hinge;
  double *work;       /* 3 × np_full, wb_kinematics_pose_columns */
  wb_pose_plan plan;  /* of params, set by wst_build */
  /* per wing of the build (the right one first), as both wings' poses of
   * a step are formed together: */
  double *dpose[2];      /* WB_POSE_N × nd, the selected columns */
  int live[2][WB_POSE_N];
  double pt[2][WB_POSE_N]; /* ∂pose/∂t when jf ≥ 0 */
  int pt_rows;        /* rows of pt that may be nonzero: the wing angles'
                         alone for a constant body, set by wst_build */
  double *scratch;    /* QSM_CHAIN_SCRATCH × nd */
} wst_tangents;

/* Tangents of the wing state along nd pose directions at once (forward
 * mode through the rotation chain of frames.c): pose as for
 * wb_wing_state_compute, dpose[r * nd + j] the derivative of pose slot r
 * along direction j, live[r] = 0 when row r is zero in every direction.
 * Writes rows QSM_TS_W .. QSM_TS_HW + 2 of out (each nd values, stride nd)
 * and the pivot in wing components hw[3]. scratch: QSM_CHAIN_SCRATCH × nd. */
enum { QSM_CHAIN_SCRATCH = 9 };
void wb_qsm_state_tangents(const double pose[WB_POSE_N], const double *dpose,
                           const int live[WB_POSE_N], int nd, wb_side side,
                           const double hinge[3], double *scratch, double *out,
                           double hw[3]);

/* ---- the table ------------------------------------------------------------ */

/* The per-step arrays of a wing's table that a mirrored left wing shares
 * with the right one (all but the point quantities). */
typedef struct wst_arrays {
  double *t, *pose, *r_hinge;
  wb_wing_state *state, *state_eq;
  double *dstate, *hw;
  unsigned *tlive;
} wst_arrays;

/* One wing's table (the public opaque wb_wing_state_table). Arrays sized
 * for max_steps at creation; the tangent rows when reserved. */
struct wb_wing_state_table {
  int steps;   /* of the last build (0: none, or it failed) */
  int shift;   /* the t_eq states are the table shifted by steps/8 */
  int mirrored; /* the left wing is the right one's image (mirror symmetry):
                   its per-step arrays are the right wing's (wst_arrays) */
  double *t;                      /* steps */
  double *pose;                   /* WB_POSE_N per step */
  double *r_hinge;                /* pivot rel. centre of mass, global, 3/step */
  wb_wing_state *state, *state_eq; /* state_eq unused when shift */
  qsm_pointval *pv;               /* QSM_PT_COUNT per step; the left wing's
                                     are not filled when mirrored (the passes
                                     read the right wing's) */
  double *dstate;    /* steps × QSM_TS_N × nd */
  unsigned *tlive;   /* live mask of each step's rows (QSM_TS_LIVE) */
  double *hw;        /* pivot in wing components, 3 per step */
  /* The arrays this table owns: the pointers above are these, or, for a
   * left wing that mirrors the right one (mirrored), the right wing's. */
  wst_arrays own;
  /* The representative points and their scales (wb_wing_state_table_point;
   * has_geometry 0 for a table of its own, wb_wing_state_table_create). */
  wst_geometry geometry;
  int has_geometry;
  int max_steps; /* a table of its own: its capacity (0 inside a wst_table) */
};

typedef struct wst_table {
  struct wb_wing_state_table wing[2];
  int max_steps, max_nd;
} wst_table;

/* Allocation (returns 0 on out of memory; wst_free then frees what was
 * made) and the tangent rows for up to nd directions (1 on success; the
 * table is unchanged on failure). */
int wst_alloc(wst_table *tb, int max_steps);
/* The per-step arrays of w are those of a (its own, or for a mirrored
 * left wing the right wing's): for a table built outside wst_build. */
void wst_use_arrays(struct wb_wing_state_table *w, const wst_arrays *a);
int wst_reserve_tangents(wst_table *tb, int nd);
void wst_free(wst_table *tb);

/* Step i's state at t_eq = t − T/8 (App. D): with the table shifted, the
 * state of step ieq = qsm_eq_step(i, steps); otherwise state_eq[i]. */
static inline int qsm_eq_step(int i, int steps) { return (i + steps - steps / 8) % steps; }
static inline const wb_wing_state *wst_state_eq(const struct wb_wing_state_table *w, int i,
                                                int ieq) {
  return w->shift ? &w->state[ieq] : &w->state_eq[i];
}

/* Builds both wings' tables for `steps` (1 ≤ steps ≤ max_steps) steps of
 * src: poses, states (the t_eq states apart unless the table is a periodic
 * shift), pivot positions, the representative-point quantities need[pt]
 * (QSM_NEED_*, 0: none) at geometry g and, with d (parametric sources
 * only), the state tangents along d's directions. hinge: right pivot, body
 * frame (not NULL). A left wing that mirrors the right one (and stays so
 * along d's directions) is the right one's image: its arrays are the right
 * wing's until the next build (wing[*].mirrored).
 * Errors: WB_ERR_NONFINITE (t0, hinge, a pose), a record's pose errors. */
wb_status wst_build(wst_table *tb, const wst_source *src, const double hinge[3], int steps,
                    const unsigned need[QSM_PT_COUNT], const wst_geometry *g,
                    wst_tangents *d, wb_context *ctx);

/* The poses, states, t_eq states and pivots of rows row0 .. row0 + steps − 1
 * of record r into w[WB_RIGHT] and w[WB_LEFT] (tables of their own), as
 * wst_build computes them for a record (no point quantities): what the
 * record's memo keeps. */
wb_status wst_build_states(struct wb_wing_state_table *const w[2], const wb_record *r,
                           size_t row0, const double h[3], int steps, wb_context *ctx);

/* ---- a record's wing states, kept with the record (wst_record.c) ---------- */

/* Rows per block of the memo, and the hinges a record keeps memos for. */
enum { WST_RECORD_BLOCK = 32, WST_RECORD_HINGES = 2 };

/* Both wings' poses, states, t_eq states and pivots of rows row0 ..
 * row0 + steps − 1 of r with hinge h into tb's wings (steps ≤ their
 * capacity), the same to the last bit as wst_build_states gives them, from
 * the record's memo (wingbeat/record.h is const to its readers: the memo
 * is built block by block by the second evaluation that reads a block, and
 * installed with a compare-and-swap, so that threads evaluating one record
 * share it). 0 when it does not: the first evaluation of a block (which
 * only marks it), a block's rows failed, the record has no memo of poses,
 * out of memory, or it already keeps WST_RECORD_HINGES other hinges; then
 * wst_build builds the rows itself and reports any error. */
int wst_record_fill(wst_table *tb, const wb_record *r, size_t row0, const double h[3],
                    int steps);

#endif
