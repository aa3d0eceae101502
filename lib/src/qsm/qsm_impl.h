/* Private: the QSM's term tables, model and evaluator internals, shared by
 * qsm_model.c (terms, coefficients, files), qsm_points.c (representative
 * points) and qsm_eval.c (evaluation). Tests include it for state-level
 * checks. */
#ifndef WB_QSM_IMPL_H
#define WB_QSM_IMPL_H

#include <math.h>

#include "wingbeat/qsm.h"
#include "wingbeat/record.h"
#include "qsm/wing_state_table_impl.h"
#include "qsm/qsm_formulas.h"

/* ---- term descriptors ----------------------------------------------------- */

/* Coefficient kinds (qsm.h): how many linear coefficients a term has and how
 * they enter. */
typedef enum qsm_coef {
  QSM_COEF_CONST,  /* b0: one β, φ = 1 */
  QSM_COEF_CL,     /* C_L(α; β1, β2), two β */
  QSM_COEF_CD,     /* C_D(α; β) = β sin²α, one β */
  QSM_COEF_LINEAR, /* one β times the kinematic function */
  QSM_COEF_AM      /* am_trans, am_rot: two β */
} qsm_coef;

/* Mechanisms (paper App. B, App. D). */
typedef enum qsm_mech {
  QSM_MECH_B0,
  QSM_MECH_TC,    /* translational circulation (lift) */
  QSM_MECH_TD,    /* translational drag */
  QSM_MECH_TC_WG, /* Wagner effect of tc */
  QSM_MECH_TD_WG, /* Wagner effect of td */
  QSM_MECH_RC,    /* rotational circulation */
  QSM_MECH_RC_WG, /* rotational Wagner effect */
  QSM_MECH_RD,    /* rotational drag */
  QSM_MECH_AM,    /* added mass */
  QSM_MECH_EXTRA, /* a discovered candidate β g(state) at its point (qsm_extra.c) */
  QSM_MECH_CUSTOM /* a term of its own operations (wb_model_add_term) */
} qsm_mech;

/* Lift and drag laws of the translational terms tc, td (qsm.h "Lift and
 * drag laws"): the paper's App. B forms (C_L polynomial in β, C_D = β
 * sin²α), or a law read from a coefficient file's [law] section whose
 * C_L(α) and C_D(α) the terms' first β scale. p holds the file's values in
 * the order of qsm_law_keys. */
typedef enum qsm_law_form {
  QSM_LAW_PAPER = 0,       /* App. B */
  QSM_LAW_HARMONIC = 1,    /* C_L = a + b sin(kα − φ), C_D = c − d cos(lα − ψ) */
  QSM_LAW_BERMAN_WANG = 2, /* C_L = C_T sin 2α, C_D = C_D(0) cos²α + C_D(π/2) sin²α */
  QSM_LAW_FORM_COUNT
} qsm_law_form;

enum { QSM_LAW_MAX_PARAMS = 8 };

typedef struct qsm_law {
  qsm_law_form form;
  double p[QSM_LAW_MAX_PARAMS];
} qsm_law;

/* The form's name in files ("paper", "harmonic", "berman_wang") and its
 * parameter keys (NULL-terminated); NULL for a bad form. */
const char *qsm_law_form_name(qsm_law_form form);
const char *const *qsm_law_keys(qsm_law_form form);

/* C_L(α) and C_D(α) of a law other than the paper's with their
 * α-derivatives, odd (C_L) and even (C_D) in α about 0 (qsm_law.c). */
void qsm_law_eval(const qsm_law *law, double alpha, double *cl, double *dcl, double *cd,
                  double *dcd);

/* The operations of a mechanism (qsm_terms.h); the shipped ones are the
 * table of qsm_terms.c. */
typedef struct qsm_term_ops qsm_term_ops;

/* The shipped mechanism's operations (QSM_MECH_EXTRA: none, the extra
 * terms are qsm_extra.c's; QSM_MECH_CUSTOM: NULL). */
const qsm_term_ops *qsm_term_ops_of(qsm_mech mech);

/* Velocity part of tc, td, rc (App. D bd / cp / fl decomposition). */
typedef enum qsm_part {
  QSM_PART_ALL, /* the whole velocity (conventional model) */
  QSM_PART_BD,  /* body (pivot) velocity alone */
  QSM_PART_CP,  /* coupling 2 v_b · (ω × p) */
  QSM_PART_FL   /* flapping velocity ω × p alone */
} qsm_part;

/* Reynolds factor forms (App. B; the Reynolds-number kinds qsm_re are the
 * table's). */
typedef enum qsm_factor { QSM_FACTOR_EXP = 0, QSM_FACTOR_LINEAR = 1 } qsm_factor;

enum {
  QSM_MAX_EXTRA = 32, /* [extra_terms] of a model file */
  QSM_MAX_TERMS = 26 + QSM_MAX_EXTRA,
  QSM_MAX_BETA = 40 + QSM_MAX_EXTRA,
  QSM_MAX_GROUPS = 12,
  QSM_MAX_GAMMA = 2 * QSM_MAX_GROUPS,
  QSM_NAME_LEN = 32,
  QSM_EXTRA_NAME_LEN = 96, /* candidate names (discover.h) */
  QSM_MAX_PROVENANCE = 16,
  QSM_PROV_KEY_LEN = 32
};

typedef struct qsm_group_desc {
  const char *name;  /* γ names are name "1" and name "2" */
  qsm_factor factor; /* exp(γ1 Re^γ2) or 1 + γ1 Re^γ2 */
  qsm_re re;         /* Re, Re_x or Re_y */
  qsm_point point;   /* where Re is taken */
} qsm_group_desc;

typedef struct qsm_term_desc {
  char name[QSM_NAME_LEN];
  int group; /* index into the model's group table; -1 for b0 */
  qsm_coef coef;
  qsm_mech mech;
  int spanwise; /* 0 chordwise (x–z plane), 1 spanwise (y–z plane) */
  qsm_part part;
  /* am only: 1 under the model option added_mass = potential_flow (the
   * normal part of the impulse derivative, qsm.h "Added mass") */
  int potential;
} qsm_term_desc;

/* A discovered candidate function as a model term (qsm.h "Extra terms"):
 * the product of elements f[0..order-1] (discover.h) at the model's
 * extra point. */
typedef struct qsm_extra {
  long id;
  int order, f[3];
  char function[QSM_EXTRA_NAME_LEN];
} qsm_extra;

struct wb_model {
  wb_model_kind kind;
  char name[64];
  qsm_term_desc terms[QSM_MAX_TERMS]; /* the kind's table, then the extra terms */
  /* a term's own operations (wb_model_add_term), NULL for the shipped
   * mechanisms (qsm_term_ops_of) */
  const qsm_term_ops *term_ops[QSM_MAX_TERMS];
  int term_count;
  int extra_first, extra_count; /* extra terms are terms extra_first .. + count − 1 */
  double extra_point[3];        /* wing frame, m */
  qsm_extra extra[QSM_MAX_EXTRA];
  const qsm_group_desc *groups;
  int group_count;
  /* the translational force (model file [model] force): 0 normal to the
   * wing only (the paper's), 1 in the lift and drag directions (an
   * in-plane part along the chord as well) */
  int inplane;
  /* the chordwise centre of pressure of the translational terms (model
   * file [model] centre_of_pressure): 0 their pressure distribution (the
   * paper's), 1 at x̂_cp(α) of the chord (qsm_cop_fraction) */
  int cop;
  /* the added-mass force (model file [model] added_mass): 0 App. B's
   * normal force (the paper's), 1 the inertial-frame time derivative of
   * the plate's added-mass impulse, with its in-plane part (qsm.h "Added
   * mass"); the am term's descriptor carries it too (potential) */
  int am_pf;
  qsm_law law; /* coefficient file [law]; QSM_LAW_PAPER without one */
  int enabled[QSM_MAX_TERMS];
  int term_beta[QSM_MAX_TERMS]; /* first β index of each term */
  int term_nbeta[QSM_MAX_TERMS];
  int beta_count;
  int beta_term[QSM_MAX_BETA];
  char beta_name[QSM_MAX_BETA][QSM_NAME_LEN];
  double beta[QSM_MAX_BETA];
  int gamma_count;
  char gamma_name[QSM_MAX_GAMMA][QSM_NAME_LEN];
  double gamma[QSM_MAX_GAMMA];
  /* standard errors of beta and gamma, NaN where not known (qsm.h) */
  double beta_sigma[QSM_MAX_BETA];
  double gamma_sigma[QSM_MAX_GAMMA];
  /* provenance: the values are heap strings the model owns (NULL past
   * provenance_count), so a copy of the model is deep (wb_model_copy) and
   * a replacement frees the old ones; everything else is plain data */
  int provenance_count;
  char prov_key[QSM_MAX_PROVENANCE][QSM_PROV_KEY_LEN];
  char *prov_value[QSM_MAX_PROVENANCE];
};

/* C_L basis (qsm.h, odd extension of App. B's polynomial):
 * C_L = β1 cl[0] + β2 cl[1]. */
static inline void qsm_cl_basis(double alpha, double cl[2]) {
  double a = fabs(alpha), s = alpha < 0.0 ? -1.0 : 1.0;
  cl[0] = QSM_CL0(a, s);
  cl[1] = QSM_CL1(a, s);
}

/* Re^γ2 with the convention Re ≤ 0 → 0 (and its γ2 derivative 0): the exact
 * limit for γ2 > 0; at Re = 0 every velocity feature vanishes anyway.
 * pow(x, 0) is exactly 1 (C11 F.10.4.4), so γ2 = 0 skips the call. */
static inline double qsm_re_power(double re, double g2, double *dg2) {
  if (!(re > 0.0)) {
    if (dg2) *dg2 = 0.0;
    return 0.0;
  }
  double u = g2 == 0.0 ? 1.0 : pow(re, g2);
  if (dg2) *dg2 = u * log(re);
  return u;
}

/* Factor f(Re; γ1, γ2) and ∂f/∂γ1, ∂f/∂γ2 (df may be NULL). exp(0 · u) is
 * exactly 1 for finite u: the Reynolds terms switched off (γ = 0, the
 * literature sets) cost no exp, pow or log in the value path. */
static inline double qsm_factor_eval(qsm_factor kind, double g1, double g2,
                                     double re, double df[2]) {
  double du2 = 0.0;
  double u = qsm_re_power(re, g2, df ? &du2 : NULL);
  if (kind == QSM_FACTOR_EXP) {
    double f = g1 == 0.0 && isfinite(u) ? 1.0 : exp(g1 * u);
    if (df) {
      df[0] = u * f;
      df[1] = g1 * du2 * f;
    }
    return f;
  }
  if (df) {
    df[0] = u;
    df[1] = g1 * du2;
  }
  return 1.0 + g1 * u;
}

/* ---- evaluator ------------------------------------------------------------ */

/* Area integrals beyond morphology.h, for centres of pressure (moments).
 * Mpq = ∬ x^p y^q dA; strip integrals ∫ c² g(y) dy = ∬ c(y) g(y) dA with
 * x_m(y) the mid-chord; chord-station integrals ∫ s² h(x) dx = ∬ s(x) h(x)
 * dA with y_m(x) the mid-span. */
typedef struct qsm_moments {
  double M00, M10, M01, M20, M11, M02; /* = S_w, S_x, S_y, S_xx, S_xy, S_yy */
  double M30, M21, M12, M03;
  double S_c, S_cy, S_cyy;         /* ∫ c², ∫ c² y, ∫ c² y² */
  double S_xmc, S_xmcy, S_xmxmc;   /* ∫ c² x_m, ∫ c² x_m y, ∫ c² x_m² */
  double S_xabsx, S_xxabsx, S_yxabsx; /* ∬ x|x|, x²|x|, y x|x| */
  double S_s, S_sx, S_sxx;         /* ∫ s², ∫ s² x, ∫ s² x² */
  double S_yms, S_ymsx;            /* ∫ s² y_m, ∫ s² y_m x */
  double S_yabsy, S_yyabsy, S_xyabsy; /* ∬ y|y|, y²|y|, x y|y| */
  /* ∬ x_LE(y) x^p y^q dA and ∬ c(y) x^p y^q dA for the monomials of
   * qsm_quad_weights (1, x, y, x², xy, y²): the moment arms of a strip's
   * force at x_LE + x̂ c (centre of pressure option) */
  double cop_le[6], cop_c[6];
} qsm_moments;

/* Dickinson et al. 1999's chordwise centre of pressure as a fraction of the
 * chord from the leading edge, x̂_cp = 0.82 |α|/π + 0.05 (0.05 at 0, 0.46 at
 * 90°; REFERENCES.md 5.7), and its α-derivative (+0.82/π at α = 0, the side
 * of α = +0). */
static inline double qsm_cop_fraction(double alpha, double *dalpha) {
  const double k = 0.82 / 3.14159265358979323846;
  if (dalpha) *dalpha = alpha < 0.0 ? -k : k;
  return k * fabs(alpha) + 0.05;
}

/* Weights of the quadratic-form integrals (qsm_eval.c quad_integrals):
 * I_n = Σ_e k_e W[n][e] for I0 = ∬ q dA, Ix = ∬ x q dA, Iy = ∬ y q dA of
 * q = k0 + k1 x + k2 y + k3 x² + k4 xy + k5 y². */
static inline void qsm_quad_weights(const qsm_moments *m, double W[3][6]) {
  const double w[3][6] = {{m->M00, m->M10, m->M01, m->M20, m->M11, m->M02},
                          {m->M10, m->M20, m->M11, m->M30, m->M21, m->M12},
                          {m->M01, m->M11, m->M02, m->M21, m->M12, m->M03}};
  for (int n = 0; n < 3; n++)
    for (int e = 0; e < 6; e++) W[n][e] = w[n][e];
}

/* Blade-element quadrature point with its local geometry. */
typedef struct qsm_bpoint {
  double x, y, w;  /* position (m), weight (m²) */
  double c, xm;    /* chord and mid-chord at y */
  double s, ym;    /* spanwise extent and mid-span at x */
} qsm_bpoint;

/* ---- one step's shared quantities (qsm_eval.c, qsm_deriv.c) -------------- */

/* An enabled term as the step loop reads it: its descriptor, model index,
 * first β slot and count, Reynolds group (−1 none) and representative point
 * (−1 none), resolved once per evaluation instead of per step. */
typedef struct qsm_term_plan {
  const qsm_term_desc *d;
  const qsm_term_ops *ops;
  int t, j0, n, group, pt;
  int fg; /* slot of its Reynolds factor in qsm_stepvals.fg (QSM_FG_ONE: none) */
} qsm_term_plan;

/* Straight-line feature kernels of the representative mode (qsm_terms.c):
 * the shipped term lists with every term on; QSM_KERNEL_NONE dispatches
 * per term. */
enum { QSM_KERNEL_NONE = -1, QSM_KERNEL_CONVENTIONAL = 0, QSM_KERNEL_DATA_DRIVEN = 1 };

/* A planned term as the step's β sums read it (qsm_plan live, dead). */
typedef struct qsm_term_sum {
  int t, j0, n, fg; /* as qsm_term_plan */
} qsm_term_sum;

typedef struct qsm_plan {
  unsigned point[QSM_PT_COUNT];
  unsigned quad[2];               /* bit 1 << qsm_part per direction */
  int group_point[QSM_MAX_GROUPS]; /* the group's point (qsm_point) */
  int group_re[QSM_MAX_GROUPS];    /* and Reynolds number (qsm_re) */
  /* byte offset of that number in a step's QSM_PT_COUNT point values */
  size_t group_re_at[QSM_MAX_GROUPS];
  /* the groups whose factor is not the constant 1 (γ1 = γ2 = 0 is exactly
   * 1 at any Re: qsm_factor_eval), from the model's γ at plan time */
  int nfg_live;
  int fg_live[QSM_MAX_GROUPS];
  int nterm;                      /* enabled terms, in model order */
  int any_disabled;
  int kernel;                     /* QSM_KERNEL_* */
  int fused;                      /* the fused paths (0: the term table only) */
  int any_custom;                 /* a term of its own operations (wb_model_add_term) */
  double xc, yc;                  /* area centroid M10/M00, M01/M00 */
  qsm_term_plan term[QSM_MAX_TERMS];
  /* the β sums of a step (qsm_eval.c step_outputs), from the model's β at
   * plan time: the planned terms with a β ≠ 0 (live, in model order) and
   * those of the others with a factor not constant (dead): finite features
   * of β = 0 add exact zeros */
  int nlive, ndead;
  qsm_term_sum live[QSM_MAX_TERMS], dead[QSM_MAX_TERMS];
} qsm_plan;

enum { QSM_FG_ONE = QSM_MAX_GROUPS };

/* Everything the terms of one step read, computed once per step. */
typedef struct qsm_stepvals {
  const qsm_pointval *pt;     /* QSM_PT_COUNT: the table's, or own */
  qsm_pointval own[QSM_PT_COUNT]; /* of wb_qsm_step_values */
  double quad[2][4][3];       /* ∬ v² dA, ∬ x v² dA, ∬ y v² dA per direction
                                 (0 chordwise, 1 spanwise) and qsm_part */
  double fg[QSM_MAX_GROUPS + 1]; /* Reynolds factors; fg[QSM_FG_ONE] = 1 */
  double cop[4][2]; /* centre of pressure option: ∬ x_LE q dA, ∬ c q dA of
                       the chordwise dynamic pressure q, by qsm_part */
} qsm_stepvals;

const double *wb_qsm_point_of(const wb_representative_points *P, qsm_point pt);
void wb_qsm_plan_init(const wb_qsm *q, qsm_plan *pl);
/* The planned quantities of state s (and se at t_eq). */
void wb_qsm_step_values(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                        const wb_wing_state *se, qsm_stepvals *sv);
/* The same with the representative-point quantities pt (QSM_PT_COUNT, a
 * step of the wing-state table) already made: the dynamic-pressure
 * integrals and Reynolds factors. */
void wb_qsm_step_shared(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                        const qsm_pointval *pt, qsm_stepvals *sv);
/* The table geometry of q's representative points (wst_build). */
void wb_qsm_table_geometry(const wb_qsm *q, wst_geometry *g);

/* Per-wing output storage (the kinematics are the wing-state table's). */
typedef struct qsm_wing_buf {
  wb_qsm_wing_output out;
  double *Fz, *F, *M, *P, *term;
  double *phi; /* steps × beta_count */
  double *phi_mx, *phi_my; /* moment features, steps × beta_count */
  double *re;  /* steps × group_count */
  double *P_inertial;
  /* in-plane force (model option inplane): F_x per step, and per step and
   * β slot its feature and that of M_z = −∬ y dF_x (0 for every other slot) */
  double *Fx, *phi_in, *phi_in_mz;
  /* the spanwise in-plane force F_y per step, and per step and β slot its
   * feature (model option am_pf; 0 otherwise); under am_pf phi_in and
   * phi_in_mz hold the am slots' F_x and M_z features too */
  double *Fy, *phi_in_y;
  /* the table's states (q->table.wing[side].state), for the tests'
   * state-level checks */
  const wb_wing_state *state;
  int steps;
  /* the value outputs' storage, at the offsets of qsm_eval.c buf_views: the
   * pointers above are into it, or for a mirrored left wing (all but F,
   * its own) into the right wing's */
  double *mem;
  /* kinematic-parameter derivatives (qsm_deriv.c), sized by
   * wb_qsm_reserve_params: outputs (wb_qsm_wing_derivatives); the state
   * tangents are the table's */
  wb_qsm_wing_derivatives dout;
  double *dFz, *dF, *dM, *dP, *dterm, *dPin;
  double *dFx; /* in-plane force, steps × nd (model option inplane) */
  double *dFy; /* spanwise in-plane force, steps × nd (model option am_pf) */
  int dterm_ready;   /* dterm formed since the last derivative evaluation */
} qsm_wing_buf;

/* The 18 state scalars of one step's local gradients (qsm_deriv.c): ω, ψ,
 * v_b, a_b at t, then ω and v_b at t_eq. */
enum {
  QSM_G_W = 0,
  QSM_G_PSI = 3,
  QSM_G_VB = 6,
  QSM_G_AB = 9,
  QSM_G_WE = 12,
  QSM_G_VBE = 15,
  QSM_G_N = 18
};

struct wb_qsm {
  wb_model *model;
  wb_wing *wing;
  double rho, nu;
  double mean_chord, length;
  int max_steps;
  wb_qsm_mode mode;
  qsm_moments mom;
  wb_representative_points points;
  int n_bpoints;
  qsm_bpoint *bpoints;
  wst_table table;           /* the wing-state table of the last evaluation */
  qsm_wing_buf wing_buf[2];
  /* kinematic derivatives: capacity (directions), the last evaluation's
   * directions (0: none since the last value evaluation), workspace */
  int max_params, nd, np_full_cap;
  double *dwork;      /* selected pose directions, scratch, summary sums */
  double *pose_work;  /* 3 × np_full_cap (wb_kinematics_pose_columns) */
  int *dparams;       /* max_params indices (params = NULL) */
  /* the coefficients, switches and mode of the last derivative evaluation,
   * with which the per-term rows dterm are formed when asked for */
  double d_beta[QSM_MAX_BETA], d_gamma[QSM_MAX_GAMMA];
  int d_enabled[QSM_MAX_TERMS];
  wb_qsm_mode d_mode;
  int generic; /* wb_qsm_set_fused(q, 0): the term table only */
  int batch;   /* inside wb_qsm_eval_batch: the array stages (wst_geometry) */
  struct qsm_lanes_tables *lanes; /* the batch lanes' tables (qsm_batch_lanes.c), or NULL */
};

/* The fused paths (qsm_terms.c: the representative-mode kernels of the
 * shipped term lists, direct calls for the shipped mechanisms) on (the
 * default) or off: off, every term goes through its qsm_term_ops. The
 * results are the same to the bit (tests/test_qsm.c); off is for checking
 * exactly that, and for a new term's first steps. */
void wb_qsm_set_fused(wb_qsm *q, int on);

/* Appends a term of mechanism ops (qsm_terms.h; not copied: it must
 * outlive the model) to model m, before any extra terms: name, Reynolds
 * group (−1 none), coefficient kind (its β count and names), direction and
 * velocity part (passed to ops in the descriptor). Its β start at 0. A
 * private API (HACKING.md "A new aerodynamic term"): model and coefficient
 * files know only the shipped term lists. WB_ERR_DOMAIN for a bad argument,
 * WB_ERR_SIZE when the model is full, WB_ERR_UNSUPPORTED after extra
 * terms. */
wb_status wb_model_add_term(wb_model *m, const char *name, const qsm_term_ops *ops, int group,
                            qsm_coef coef, int spanwise, qsm_part part, wb_context *ctx);

/* The model option added_mass (qsm.h "Added mass"): on = 1 potential
 * flow, 0 App. B's; sets the am term's descriptor with it. */
void wb_model_set_potential_am(wb_model *m, int on);

#ifdef WB_QSM_TEST_HOOKS
/* Test hook, compiled only into wingbeat_internal (lib/CMakeLists.txt):
 * fault is added to the right wing's dF_z of step 0, direction 0, after
 * every derivative evaluation of q (one evaluator at a time; 0 clears),
 * to check that the derivative checker sees it. */
void wb_qsm_test_set_fault(const wb_qsm *q, double fault);
#endif

/* Blade-element resolution of WB_QSM_BLADE_ELEMENT. */
enum { QSM_BE_SPAN = 40, QSM_BE_CHORD = 8 };

/* Spanwise extent s(x) and its mid-point y_m(x) from a table of the outline
 * (n span stations y[i] with x_le[i], x_te[i]); linear between stations. */
double wb_qsm_span_extent(int n, const double *y, const double *x_le,
                          const double *x_te, double x, double *y_mid);

/* Geometry tables of the evaluator (moments, blade-element points): fills
 * q->mom and q->bpoints. */
wb_status wb_qsm_geometry_init(wb_qsm *q, wb_context *ctx);

/* Representative points (qsm_points.c): fills q->points. */
wb_status wb_qsm_points_find(wb_qsm *q, wb_context *ctx);

/* One step of the evaluator for one wing state (and the state at t_eq), in
 * the evaluator's current mode: phi (beta_count) and re (group_count)
 * features, term parts (term_count), F_z, the hinge moment (wing frame) and
 * the aerodynamic power. Any output pointer except Fz may be NULL. */
void wb_qsm_step(const wb_qsm *q, const wb_wing_state *s,
                 const wb_wing_state *s_eq, double *phi, double *re,
                 double *term, double *Fz, double M[3], double *power);
/* The same with the moment features (M_x = Σ β f mx, M_y = Σ β f my per β
 * slot; NULL allowed). */
void wb_qsm_step_ex(const wb_qsm *q, const wb_wing_state *s,
                    const wb_wing_state *s_eq, double *phi, double *phi_mx,
                    double *phi_my, double *re, double *term, double *Fz,
                    double M[3], double *power);

/* The in-plane force F_x (wing frame, along x_w) and its moment M_z about
 * the pivot of one step (0 unless the model's option inplane is on). */
void wb_qsm_step_inplane(const wb_qsm *q, const wb_wing_state *s, const wb_wing_state *s_eq,
                         double *Fx, double *Mz);

/* wb_qsm_step_ex with a plan made once per evaluation (wb_qsm_plan_init);
 * sv receives the step's shared quantities. */
void wb_qsm_step_planned(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                         const wb_wing_state *s_eq, qsm_stepvals *sv, double *phi,
                         double *phi_mx, double *phi_my, double *re, double *term,
                         double *Fz, double M[3], double *power);

/* Extra terms (qsm_extra.c, qsm.h "Extra terms"), the same in both modes:
 * writes the enabled extra terms' features (phi, phi_mx, phi_my at their β
 * slots) and parts (term) of state s (any may be NULL) and returns their
 * sum of (F_z, M_x, M_y); and writes their rows of gterm (QSM_G_N each, as
 * wb_qsm_step_gradient) and adds their moment gradients to gM. */
typedef struct qsm_extra_sum {
  double F, Mx, My;
} qsm_extra_sum;
qsm_extra_sum wb_qsm_extra_step(const wb_qsm *q, const wb_wing_state *s,
                                const wb_wing_state *s_eq, double *phi, double *phi_mx,
                                double *phi_my, double *term);
void wb_qsm_extra_gradient(const wb_qsm *q, const wb_wing_state *s, const wb_wing_state *s_eq,
                           double *gterm, double *gM);

/* Local gradients of one step (qsm_deriv.c): with respect to the 18 state
 * scalars (QSM_G_*), gterm[t * QSM_G_N + b] of each term's part of F_z
 * (Reynolds factor included), gM[0..17] and gM[18..35] of M_x and M_y, in
 * the evaluator's mode. Used by the kinematic derivatives and tested
 * against finite differences of wb_qsm_step. */
void wb_qsm_step_gradient(const wb_qsm *q, const wb_wing_state *s,
                          const wb_wing_state *s_eq, double *gterm, double *gM);

/* The same for the in-plane force: gFx and gMz (QSM_G_N each) receive the
 * gradients of F_x and M_z (wb_qsm_step_inplane; 0 with the option off). */
void wb_qsm_step_gradient_inplane(const wb_qsm *q, const wb_wing_state *s,
                                  const wb_wing_state *s_eq, double *gFx, double *gMz);

/* One derivative evaluation (qsm_deriv.c): the directions and workspace of
 * the table's state tangents, and the pass's own workspace. */
typedef struct qsm_dsel {
  wst_tangents tan;
  double *acc;        /* WB_QSM_FIGURE_COUNT × nd summary sums */
  double *gterm;      /* QSM_MAX_TERMS × QSM_G_N */
} qsm_dsel;

/* Evaluation core shared by wb_qsm_eval, wb_qsm_eval_record and
 * wb_qsm_eval_derivatives (qsm_eval.c): builds the wing-state table from
 * src (with the state tangents along tan's directions; NULL for values
 * only, and required NULL for a record) and runs the value pass over it.
 * plan_out (may be NULL) receives the plan, with which
 * wb_qsm_eval_derivatives then runs the derivative pass. */
wb_status wb_qsm_eval_core(wb_qsm *q, const wst_source *src, const double hinge[3],
                           int steps, wb_qsm_summary *summary, wst_tangents *tan,
                           qsm_plan *plan_out, wb_context *ctx);
/* The value pass of wb_qsm_eval_core over the table q->table as built for
 * `steps` steps with plan's points: per-step outputs and the summary
 * (NULL: none). The batch's lanes path (qsm_batch_lanes.c) builds the
 * table itself and runs this. */
void wb_qsm_eval_passes(wb_qsm *q, const qsm_plan *plan, int steps, wb_qsm_summary *summary);
/* Sums over the steps of the value pass (both wings computed, or the right
 * wing's alone of a mirrored pair) and the summary they give (NULL: none). */
typedef struct qsm_value_sums {
  double F[3], M[3], P, Ppos, Pin;
} qsm_value_sums;
void qsm_summary_of(const qsm_value_sums *S, int mirror, int steps, wb_qsm_summary *summary);
/* Frees q->lanes (qsm_batch_lanes.c; NULL: nothing). */
void qsm_batch_lanes_free(struct qsm_lanes_tables *t);
/* The derivative pass (qsm_deriv.c), after the value pass of the same
 * plan: per step of the table, the derivatives of the outputs from the
 * stored state tangents and the step's shared values (wb_qsm_step_shared
 * again); accumulates the summary sums into d->acc; then, for a mirrored
 * table, the left wing's derivative outputs as the right wing's mirror
 * image and the summary sums of both wings from the right wing's. */
void wb_qsm_deriv_pass(wb_qsm *q, qsm_dsel *d, const qsm_plan *pl, int steps);

#endif
