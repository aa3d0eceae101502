/* Private: the interface of an aerodynamic term (HACKING.md "A new
 * aerodynamic term"). A mechanism is one qsm_term_ops: what it reads from
 * a step (needs), its features at the representative points (features)
 * and their adjoint (adjoint), its area density over the blade elements
 * (be_density) and that density's gradient (be_gradient). qsm_terms.c
 * declares the shipped mechanisms, each block of the four functions
 * together, in one table (qsm_term_ops_of); the generic paths of
 * qsm_eval.c and qsm_deriv.c loop over a model's terms and call them.
 *
 * Gradients are with respect to the 18 state scalars of one step
 * (qsm_impl.h QSM_G_*); features are triples (φ, mx, my) with M_x = Σ β
 * mx, M_y = Σ β my, per β slot of the term. */
#ifndef WB_QSM_TERMS_H
#define WB_QSM_TERMS_H

#include <string.h>

#include "base/wb_math.h"
#include "qsm/qsm_impl.h"

/* ---- features ------------------------------------------------------------- */

/* Feature triple of a β slot: force φ and the moment features. */
typedef struct qsm_triple {
  double f, mx, my;
} qsm_triple;

/* Shape integrals (∬ d, ∬ x d, ∬ y d) scaled by c → a triple. */
static inline qsm_triple qsm_shape(double c, double I0, double Ix, double Iy) {
  return (qsm_triple){QSM_SHAPE_F(c, I0), QSM_SHAPE_MX(c, Iy), QSM_SHAPE_MY(c, Ix)};
}

/* Where a step's features go: φ, mx, my by β slot (struct of arrays, so
 * that the β sums of qsm_eval.c vectorize). */
typedef struct qsm_feat_out {
  double *f, *mx, *my;
} qsm_feat_out;

static inline void qsm_put(const qsm_feat_out *o, int j, qsm_triple x) {
  o->f[j] = x.f;
  o->mx[j] = x.mx;
  o->my[j] = x.my;
}

/* What the representative-mode functions of a term read: the moments, the
 * step's shared quantities (one-point values at the planned points, the
 * dynamic-pressure integrals, Reynolds factors), the states at t and t_eq,
 * ρ, the area centroid and the Wagner lengths (mean chord chordwise, wing
 * length spanwise). */
typedef struct qsm_rep_in {
  const qsm_moments *m;
  const qsm_stepvals *sv;
  const wb_wing_state *s, *se;
  double rho, xc, yc;
  double L[2];
  /* the translational terms' law (NULL: the paper's) and which part of
   * their force (0 normal, 1 in-plane: qsm_trans_shape) */
  const qsm_law *law;
  int inplane;
  int cop; /* model option cop: the chordwise tc, td normal parts act at x̂_cp(α) */
} qsm_rep_in;

/* The law of model md as the terms read it: NULL for the paper's. */
static inline const qsm_law *qsm_law_of(const wb_model *md) {
  return md->law.form == QSM_LAW_PAPER ? NULL : &md->law;
}

/* Whether a planned term has an in-plane part (model option inplane): the
 * chordwise translational lift and drag terms (tc, td and their bd, cp,
 * fl parts; the Wagner, spanwise and other terms stay normal). */
static inline int qsm_term_inplane(const qsm_term_desc *d) {
  return (d->mech == QSM_MECH_TC || d->mech == QSM_MECH_TD) && !d->spanwise;
}

/* ---- gradients over the 18 state scalars ----------------------------------- */

typedef double qsm_grad[QSM_G_N];

static inline void qsm_g_zero(double *g) { memset(g, 0, sizeof(qsm_grad)); }

static inline void qsm_g_axpy(double *y, double a, const double *x) {
  if (a == 0.0) return;
  for (int b = 0; b < QSM_G_N; b++) y[b] += a * x[b];
}

/* g += sc ∇h(v(p)) for ∂h/∂v = hv and v(p) = v_b + ω × p, p = (x, y, 0), of
 * the state whose ω, v_b sit at bw, bv. */
static inline void qsm_g_point(double *g, double sc, const double hv[3], double x, double y,
                               int bw, int bv) {
  g[bv] += sc * hv[0];
  g[bv + 1] += sc * hv[1];
  g[bv + 2] += sc * hv[2];
  g[bw] += sc * y * hv[2];
  g[bw + 1] -= sc * x * hv[2];
  g[bw + 2] += sc * (x * hv[1] - y * hv[0]);
}

/* The same for the rotational part ω × p alone. */
static inline void qsm_g_rot(double *g, double sc, const double hv[3], double x, double y) {
  g[QSM_G_W] += sc * y * hv[2];
  g[QSM_G_W + 1] -= sc * x * hv[2];
  g[QSM_G_W + 2] += sc * (x * hv[1] - y * hv[0]);
}

/* ∇ of the in-plane acceleration component a_i (i = 0 chordwise, 1
 * spanwise) at p: a = a_b + ψ × p + ω × (ω × p) (qsm_point_va). */
static inline void qsm_g_accel(double *g, double sc, const wb_wing_state *s, double x, double y,
                               int spanwise) {
  const double *w = s->omega;
  if (!spanwise) {
    g[QSM_G_AB] += sc;
    g[QSM_G_PSI + 2] -= sc * y;
    g[QSM_G_W] += sc * w[1] * y;
    g[QSM_G_W + 1] += sc * (w[0] * y - 2.0 * w[1] * x);
    g[QSM_G_W + 2] -= sc * 2.0 * w[2] * x;
  } else {
    g[QSM_G_AB + 1] += sc;
    g[QSM_G_PSI + 2] += sc * x;
    g[QSM_G_W] += sc * (w[1] * x - 2.0 * w[0] * y);
    g[QSM_G_W + 1] += sc * w[0] * x;
    g[QSM_G_W + 2] -= sc * 2.0 * w[2] * y;
  }
}

/* ∂speed/∂v and ∂α/∂v of qsm_flow_of (0 at zero speed; ∂|v_i|/∂v_i = +1 at
 * v_i = 0, frames.h). */
static inline void qsm_flow_partials(const double v[3], int spanwise, const qsm_flow *f,
                                     double ds[3], double da[3]) {
  ds[0] = ds[1] = ds[2] = da[0] = da[1] = da[2] = 0.0;
  if (!(f->speed > 0.0)) return;
  const int i = spanwise ? 1 : 0;
  const double su = v[i] < 0.0 ? -1.0 : 1.0, u = fabs(v[i]), s2 = f->speed * f->speed;
  ds[i] = v[i] / f->speed;
  ds[2] = v[2] / f->speed;
  da[i] = v[2] * su / s2;
  da[2] = -u / s2;
}

/* d/da of sign(a) sqrt(L|a|): sqrt(L/|a|)/2, taken as 0 at a = 0 (qsm.h). */
static inline double qsm_wagner_slope(double a, double L) {
  return a != 0.0 ? 0.5 * sqrt(L / fabs(a)) : 0.0;
}

/* C_L = β1 cl0 + β2 cl1 and dC_L/dα (qsm_cl_basis; C¹ at α = 0). */
static inline void qsm_cl_value(double alpha, double b1, double b2, double *cl, double *dcl) {
  double c[2];
  qsm_cl_basis(alpha, c);
  const double a = fabs(alpha);
  *cl = b1 * c[0] + b2 * c[1];
  *dcl = b1 * (2.0 * a - 0.5 * WB_PI) + b2 * (3.0 * a * a - WB_PI * a);
}

/* ---- representative mode: adjoints of the one-point quantities -------------
 *
 * A term's adjoint adds the sensitivities of the outputs (F_z, M_x, M_y, or
 * its own part of F_z: the first nout) to the one-point quantities it reads
 * (speed and α at its point at t and t_eq, the in-plane acceleration), to
 * the dynamic-pressure integrals, to its Reynolds factor and to the state
 * scalars it reads directly; qsm_deriv.c chains them to the 18 state
 * scalars once per step (adj_finish). */

enum { QSM_ADJ_OUT = 3 }; /* F_z, M_x, M_y */

typedef struct qsm_adj {
  double speed[QSM_PT_COUNT][QSM_ADJ_OUT], alpha[QSM_PT_COUNT][QSM_ADJ_OUT];     /* at t */
  double speed_e[QSM_PT_COUNT][QSM_ADJ_OUT], alpha_e[QSM_PT_COUNT][QSM_ADJ_OUT]; /* at t_eq */
  double acc[QSM_PT_COUNT][QSM_ADJ_OUT];  /* in-plane acceleration a_i(p̂) */
  double re[QSM_MAX_GROUPS][QSM_ADJ_OUT]; /* ∂out/∂f_Re,g: the group's terms without f */
  double quad[2][4];                      /* f C of the terms C (I0, Iy, −Ix) */
  /* centre of pressure option: f C and f C x̂_cp by part of the chordwise
   * terms whose M_y arm is ∬ (x_LE + x̂_cp c) q dA instead of ∬ x q dA */
  double cop[2][4];
  double g[QSM_ADJ_OUT][QSM_G_N];         /* state scalars read directly */
} qsm_adj;

/* A step's partial derivatives of the one-point quantities and Reynolds
 * factors, computed once for the planned points (wb_qsm_plan_init). */
typedef struct qsm_gstep {
  double ds[QSM_PT_COUNT][3], da[QSM_PT_COUNT][3];   /* ∂speed/∂v, ∂α/∂v at t */
  double dse[QSM_PT_COUNT][3], dae[QSM_PT_COUNT][3]; /* at t_eq */
  double dre[QSM_MAX_GROUPS][3]; /* ∂f_Re,g/∂v at the group's point */
  int re_live[QSM_MAX_GROUPS];   /* 0: f_Re,g does not vary (γ1 = 0, Re ≤ 0) */
} qsm_gstep;

/* slot[n] += W[n] dC for the nout outputs. */
static inline void qsm_adj_add(double *slot, const double W[QSM_ADJ_OUT], double dC, int nout) {
  for (int n = 0; n < nout; n++) slot[n] += W[n] * dC;
}

/* The term's Reynolds factor f, and whether it varies (*re). */
static inline double qsm_adj_factor(const qsm_rep_in *c, const qsm_term_plan *tp,
                                    const qsm_gstep *G, int *re) {
  *re = tp->group >= 0 && G->re_live[tp->group];
  return c->sv->fg[tp->fg];
}

/* The Reynolds-factor sensitivity of a term T_n = f C sh_n. */
static inline void qsm_adj_re(qsm_adj *A, const qsm_term_plan *tp, int re, double C,
                              const double sh[QSM_ADJ_OUT], int nout) {
  if (re)
    for (int n = 0; n < nout; n++) A->re[tp->group][n] += C * sh[n];
}

/* ---- blade-element mode ---------------------------------------------------- */

/* One blade element's quantities at a step, shared by the terms' densities:
 * velocity, acceleration, velocity at t_eq, the flows (chordwise 0,
 * spanwise 1) at t and t_eq, their C_L bases and the Wagner scales. */
typedef struct qsm_be_in {
  const qsm_bpoint *b;
  const wb_wing_state *s, *se;
  const qsm_law *law; /* as qsm_rep_in */
  int inplane;
  double rho;
  double v[3], a[3], ve[3];
  qsm_flow f[2], fe[2];
  double cl[2][2], cle[2][2];
  double k[2];
} qsm_be_in;

/* The same for the gradients: the gradients of speed and α at t (gs, ga)
 * and t_eq (gse, gae) and of the Wagner scale (gk), per direction. */
typedef struct qsm_be_gin {
  const qsm_bpoint *b;
  const wb_wing_state *s, *se;
  const qsm_law *law; /* as qsm_rep_in */
  int inplane;
  double rho;
  double v[3], a[3], ve[3];
  qsm_flow f[2], fe[2];
  qsm_grad gs[2], ga[2], gse[2], gae[2], gk[2];
  double k[2];
} qsm_be_gin;

/* A term's β-weighted (F_z, M_x, M_y) parts without the Reynolds factor and
 * their gradients (blade-element mode). */
typedef struct qsm_gtri {
  double val[3];
  qsm_grad g[3];
} qsm_gtri;

/* ---- the operations of one mechanism --------------------------------------- */

/* What a term reads of a step: its representative point (qsm_point, −1
 * none) with the quantities there (QSM_NEED_*), and the velocity parts
 * (bit 1 << qsm_part) of the dynamic-pressure integrals in its direction. */
typedef struct qsm_term_need {
  int point;
  unsigned flags;
  unsigned quad;
} qsm_term_need;

struct qsm_term_ops {
  const char *name;
  /* what it reads (NULL: nothing but the state) */
  qsm_term_need (*needs)(const qsm_term_desc *d);
  /* representative mode: the features of its β slots j .. j + nbeta − 1
   * (required) */
  void (*features)(const qsm_rep_in *c, const qsm_term_desc *d, const qsm_feat_out *o, int j);
  /* their adjoint, β-weighted (beta: the term's first β), Reynolds factor
   * included (NULL: a constant) */
  void (*adjoint)(const qsm_rep_in *c, const qsm_term_plan *tp, const double *beta,
                  const qsm_gstep *G, qsm_adj *A, int nout);
  /* blade-element mode: the area density of each β slot at element e,
   * returning the slot count; NULL: a one-point term, whose representative
   * features serve both modes (b0; then adjoint is NULL too) */
  int (*be_density)(const qsm_be_in *e, const qsm_term_desc *d, double dens[2]);
  /* the β-weighted density (returned) and its gradient, added to g */
  double (*be_gradient)(const qsm_be_gin *e, const qsm_term_desc *d, const double *beta,
                        double *g);
};

/* ---- qsm_terms.c: the table and the loops over the terms ----------------- */

/* The fused representative-mode kernel for model md (QSM_KERNEL_NONE
 * unless its term list, before any extra terms, is one of the shipped
 * lists with every term on) and its features (every β slot in order). */
int qsm_kernel_of(const wb_model *md);
void qsm_kernel_features(int kernel, const qsm_rep_in *c, const qsm_feat_out *o);

/* A term's adjoint: with pl->fused through direct calls for the shipped
 * mechanisms (the same functions as the table's), otherwise through
 * tp->ops. */
void qsm_term_adjoint(const qsm_plan *pl, const qsm_rep_in *c, const qsm_term_plan *tp,
                      const double *beta, const qsm_gstep *G, qsm_adj *A, int nout);

/* Every planned term's adjoint for F_z, M_x, M_y (beta: the model's). */
void qsm_terms_adjoint(const qsm_plan *pl, const qsm_rep_in *c, const double *beta,
                       const qsm_gstep *G, qsm_adj *A);

/* Blade-element mode: the features of every planned term with a density
 * (every β slot zeroed first), and every planned term's qsm_gtri (T by
 * model term index; all term_count zeroed first). */
void qsm_be_features(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                     const wb_wing_state *se, const qsm_feat_out *o);
void qsm_be_gradients(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                      const wb_wing_state *se, qsm_gtri *T);
/* The same for the in-plane parts of the terms with one (qsm_term_inplane;
 * every other slot or term 0): the triples (∬ dF_x, ∬ y dF_x, −∬ x dF_x). */
void qsm_be_features_inplane(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                             const wb_wing_state *se, const qsm_feat_out *o);
void qsm_be_gradients_inplane(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                              const wb_wing_state *se, qsm_gtri *T);

/* The potential-flow added mass (qsm_am.c; model option am_pf): the planned
 * am term under the option (NULL: none), and its in-plane part of one step,
 * out = (F_x, F_y, M_z) in wing components about the pivot, Reynolds factor
 * included, with the features of its two β slots (feat[slot] = (F_x, F_y,
 * M_z) per unit β; NULL allowed), and their gradients over the 18 state
 * scalars (g[0..2]: F_x, F_y, M_z; 0 without the option). */
const qsm_term_plan *qsm_am_potential_term(const qsm_plan *pl);
void qsm_am_inplane(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                    const qsm_stepvals *sv, double out[3], double (*feat)[3]);
void qsm_am_inplane_gradient(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                             const qsm_stepvals *sv, const qsm_gstep *G, double (*g)[QSM_G_N]);
/* Its Munk moments: added to the am slots' moment features o->mx, o->my
 * (per unit β), and their gradient (Reynolds factor included) added to gM
 * (rows M_x, M_y of QSM_G_N each). */
void qsm_am_munk_features(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                          const qsm_feat_out *o);
void qsm_am_munk_gradient(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                          const qsm_stepvals *sv, const qsm_gstep *G, double *gM);

#endif
