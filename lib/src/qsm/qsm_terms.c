/* The aerodynamic terms of the QSM (paper App. B Eq. conventional_QSM,
 * App. D Eq. new_QSM, with the exact dynamic-pressure integrals of qsm.h),
 * one block per mechanism: what it reads, its representative-mode
 * features and their adjoint, its blade-element density and gradient
 * (qsm_terms.h), registered in one table (qsm_term_ops_of). Then the fused
 * paths: the straight-line kernels of the two shipped term lists and
 * direct calls for the shipped mechanisms, checked against the table by
 * tests/test_qsm.c (bit-equal), and the blade-element loops. */
#include "base/compiler.h"
#include "qsm/qsm_terms.h"

/* The same part of the velocity squared at one point. */
static inline double quad_at(const double vb[3], const double v[3], int spanwise,
                             qsm_part part) {
  int i = spanwise ? 1 : 0;
  switch (part) {
  case QSM_PART_BD: return vb[i] * vb[i] + vb[2] * vb[2];
  case QSM_PART_CP: return 2.0 * (vb[i] * (v[i] - vb[i]) + vb[2] * (v[2] - vb[2]));
  case QSM_PART_FL: {
    double di = v[i] - vb[i], dz = v[2] - vb[2];
    return di * di + dz * dz;
  }
  case QSM_PART_ALL: break;
  }
  return v[i] * v[i] + v[2] * v[2];
}

/* quad_at and its gradient. */
static inline double quad_at_grad(const double vb[3], const double v[3], int sp, qsm_part part,
                                  double x, double y, double *g) {
  const int i = sp ? 1 : 0;
  const double di = v[i] - vb[i], dz = v[2] - vb[2];
  double hv[3] = {0, 0, 0};
  switch (part) {
  case QSM_PART_BD:
    g[QSM_G_VB + i] += 2.0 * vb[i];
    g[QSM_G_VB + 2] += 2.0 * vb[2];
    return vb[i] * vb[i] + vb[2] * vb[2];
  case QSM_PART_CP:
    g[QSM_G_VB + i] += 2.0 * di;
    g[QSM_G_VB + 2] += 2.0 * dz;
    hv[i] = 2.0 * vb[i];
    hv[2] = 2.0 * vb[2];
    qsm_g_rot(g, 1.0, hv, x, y);
    return 2.0 * (vb[i] * di + vb[2] * dz);
  case QSM_PART_FL:
    hv[i] = 2.0 * di;
    hv[2] = 2.0 * dz;
    qsm_g_rot(g, 1.0, hv, x, y);
    return di * di + dz * dz;
  case QSM_PART_ALL: break;
  }
  hv[i] = 2.0 * v[i];
  hv[2] = 2.0 * v[2];
  qsm_g_point(g, 1.0, hv, x, y, QSM_G_W, QSM_G_VB);
  return v[i] * v[i] + v[2] * v[2];
}

/* ==== b0: the constant, at the area centroid, the same in both modes ===== */

static inline qsm_triple feat_b0(const qsm_rep_in *c) { return (qsm_triple){1.0, c->yc, -c->xc}; }

static inline void b0_features(const qsm_rep_in *c, const qsm_term_desc *d,
                               const qsm_feat_out *o, int j) {
  (void)d;
  qsm_put(o, j, feat_b0(c));
}

/* ==== the shapes of tc and td beyond the paper's normal force ==============
 * With a law or for the in-plane part (qsm_rep_in), the force of a
 * translational term is ½ρ ∬v²dA Σ_j β_j g_j(α), g_j = b_j(α) D(α): b_j the
 * lift basis (App. B's C_L basis, or the law's C_L and 0) or the drag
 * shape (sin²α, or the law's C_D), D the direction factor. Lift acts along
 * e_L = (s sin α, cos α), drag along e_D = (−s cos α, sin α) (the air's
 * direction) in the (x_w, z_w) plane, s = sign(v_x) (+1 at v_x = 0, as
 * frames.h's ∂|v_x|/∂v_x): normal D = cos α (lift), sin α (drag); in-plane
 * D = s sin α, −s cos α, so that the chordwise force is
 * −s ½ρ v² S (C_D cos α − C_L sin α). Returns the slot count. */
static inline int qsm_trans_shape(const qsm_law *law, int inplane, int lift,
                                  const qsm_flow *f, double u, double g[2], double dg[2]) {
  const double a = fabs(f->alpha), s = u < 0.0 ? -1.0 : 1.0;
  double b[2] = {0.0, 0.0}, db[2] = {0.0, 0.0};
  if (law) {
    double cl, dcl, cd, dcd;
    qsm_law_eval(law, f->alpha, &cl, &dcl, &cd, &dcd);
    b[0] = lift ? cl : cd;
    db[0] = lift ? dcl : dcd;
  } else if (lift) {
    qsm_cl_basis(f->alpha, b);
    db[0] = 2.0 * a - 0.5 * WB_PI;
    db[1] = 3.0 * a * a - WB_PI * a;
  } else {
    b[0] = f->sin_a * f->sin_a;
    db[0] = 2.0 * f->sin_a * f->cos_a;
  }
  double D, dD;
  if (!inplane) {
    D = lift ? f->cos_a : f->sin_a;
    dD = lift ? -f->sin_a : f->cos_a;
  } else {
    D = lift ? s * f->sin_a : -s * f->cos_a;
    dD = lift ? s * f->cos_a : s * f->sin_a;
  }
  const int n = lift ? 2 : 1;
  for (int j = 0; j < n; j++) {
    g[j] = b[j] * D;
    dg[j] = db[j] * D + b[j] * dD;
  }
  return n;
}

/* Σ_j β_j g_j and its α-derivative. */
static inline void qsm_trans_value(const qsm_law *law, int inplane, int lift,
                                   const qsm_flow *f, double u, const double *beta, double *C,
                                   double *dC) {
  double g[2], dg[2];
  const int n = qsm_trans_shape(law, inplane, lift, f, u, g, dg);
  *C = *dC = 0.0;
  for (int j = 0; j < n; j++) {
    *C += beta[j] * g[j];
    *dC += beta[j] * dg[j];
  }
}

/* ½ρ Σ_j β_j g_j at a representative point and its α-derivative. */
static inline void trans_rep_value(const qsm_rep_in *c, int pt, int sp, int lift,
                                   const double *beta, double *C, double *dC) {
  const qsm_pointval *P = &c->sv->pt[pt];
  qsm_trans_value(c->law, c->inplane, lift, &P->f, P->v[sp ? 1 : 0], beta, C, dC);
  *C *= 0.5 * c->rho;
  *dC *= 0.5 * c->rho;
}

/* The centre of pressure option (qsm_rep_in.cop): a chordwise term's normal
 * force acts on each chordwise strip at x_LE + x̂_cp(α) c (qsm_cop_fraction),
 * so its M_y is −½ρ C arm with arm = ∬ (x_LE + x̂_cp c) q dA of its velocity
 * part, α at its point; darm receives ∂arm/∂α. */
static inline int uses_cop(const qsm_rep_in *c, int sp) { return c->cop && !sp && !c->inplane; }

static inline double cop_arm(const qsm_rep_in *c, int pt, qsm_part part, double *darm) {
  double dx;
  const double xh = qsm_cop_fraction(c->sv->pt[pt].f.alpha, &dx);
  const double *Q = c->sv->cop[part];
  *darm = dx * Q[1];
  return Q[0] + xh * Q[1];
}

/* The adjoint of the arm: its α part (M_y output) and the coefficients of
 * the dynamic-pressure chain (adj_finish); fC = f × C of the term. */
static inline void cop_adjoint(const qsm_rep_in *c, int pt, qsm_part part, double fC,
                               qsm_adj *A, int nout) {
  double dx;
  const double xh = qsm_cop_fraction(c->sv->pt[pt].f.alpha, &dx);
  A->cop[0][part] += fC;
  A->cop[1][part] += fC * xh;
  if (nout > 2) A->alpha[pt][2] -= fC * dx * c->sv->cop[part][1];
}

/* ==== tc: translational circulation ========================================
 * f_tc = ½ρ ∬v²dA C_L(α) cos α (two β: the C_L basis), α at p̂_tc. */

static inline qsm_term_need tc_needs(const qsm_term_desc *d) {
  return (qsm_term_need){d->spanwise ? QSM_PT_TC_SP : QSM_PT_TC,
                         QSM_NEED_V | QSM_NEED_FLOW | QSM_NEED_ALPHA, 1u << d->part};
}

/* k receives ½ρ C_L-basis cos α, shared by the velocity parts. */
static inline void tc_coef(const qsm_rep_in *c, int sp, double k[2]) {
  const qsm_pointval *P = &c->sv->pt[sp ? QSM_PT_TC_SP : QSM_PT_TC];
  const qsm_flow f = P->f;
  if (c->law || c->inplane) {
    double g[2], dg[2];
    qsm_trans_shape(c->law, c->inplane, 1, &f, P->v[sp ? 1 : 0], g, dg);
    k[0] = 0.5 * c->rho * g[0];
    k[1] = 0.5 * c->rho * g[1];
    return;
  }
  double cl[2];
  qsm_cl_basis(f.alpha, cl);
  k[0] = QSM_TC_K(c->rho, cl[0], f.cos_a);
  k[1] = QSM_TC_K(c->rho, cl[1], f.cos_a);
}

static inline void feat_tc(const qsm_rep_in *c, int sp, qsm_part part, const double k[2],
                           const qsm_feat_out *o, int j) {
  const double *I = c->sv->quad[sp][part];
  qsm_put(o, j, qsm_shape(k[0], I[0], I[1], I[2]));
  qsm_put(o, j + 1, qsm_shape(k[1], I[0], I[1], I[2]));
}

static inline void tc_features(const qsm_rep_in *c, const qsm_term_desc *d,
                               const qsm_feat_out *o, int j) {
  double k[2];
  tc_coef(c, d->spanwise, k);
  feat_tc(c, d->spanwise, d->part, k, o, j);
  if (uses_cop(c, d->spanwise)) {
    double da;
    const double arm = cop_arm(c, QSM_PT_TC, d->part, &da);
    o->my[j] = -k[0] * arm;
    o->my[j + 1] = -k[1] * arm;
  }
}

static inline void tc_adjoint(const qsm_rep_in *c, const qsm_term_plan *tp, const double *beta,
                              const qsm_gstep *G, qsm_adj *A, int nout) {
  const int sp = tp->d->spanwise, pt = tp->pt;
  int re;
  const double f = qsm_adj_factor(c, tp, G, &re);
  const double *I = c->sv->quad[sp][tp->d->part];
  const qsm_flow *fl = &c->sv->pt[pt].f;
  const int cop = uses_cop(c, sp);
  double darm;
  const double sh[QSM_ADJ_OUT] = {I[0], I[2], cop ? -cop_arm(c, pt, tp->d->part, &darm) : -I[1]};
  double W[QSM_ADJ_OUT], cl, dcl;
  for (int n = 0; n < nout; n++) W[n] = f * sh[n];
  double C, dCda;
  if (c->law || c->inplane) {
    trans_rep_value(c, pt, sp, 1, beta, &C, &dCda);
  } else {
    qsm_cl_value(fl->alpha, beta[0], beta[1], &cl, &dcl);
    C = 0.5 * c->rho * cl * fl->cos_a;
    dCda = 0.5 * c->rho * (dcl * fl->cos_a - cl * fl->sin_a);
  }
  qsm_adj_add(A->alpha[pt], W, dCda, nout);
  A->quad[sp][tp->d->part] += f * C;
  if (cop) cop_adjoint(c, pt, tp->d->part, f * C, A, nout);
  qsm_adj_re(A, tp, re, C, sh, nout);
}

static inline int tc_be_density(const qsm_be_in *e, const qsm_term_desc *d, double dens[2]) {
  const int sp = d->spanwise;
  if (e->law || e->inplane) {
    double g[2], dg[2];
    qsm_trans_shape(e->law, e->inplane, 1, &e->f[sp], e->v[sp ? 1 : 0], g, dg);
    const double qd = 0.5 * e->rho * quad_at(e->s->v_b, e->v, sp, d->part);
    dens[0] = qd * g[0];
    dens[1] = qd * g[1];
    return 2;
  }
  const double qd = 0.5 * e->rho * quad_at(e->s->v_b, e->v, sp, d->part) * e->f[sp].cos_a;
  dens[0] = qd * e->cl[sp][0];
  dens[1] = qd * e->cl[sp][1];
  return 2;
}

/* The blade-element gradient of a law's or in-plane density
 * ½ρ v²(p) Σ β_j g_j(α(p)). */
static inline double trans_be_gradient(const qsm_be_gin *e, const qsm_term_desc *d,
                                       const double *bt, int lift, double *g) {
  const int sp = d->spanwise;
  double C, dC;
  qsm_trans_value(e->law, e->inplane, lift, &e->f[sp], e->v[sp ? 1 : 0], bt, &C, &dC);
  qsm_grad gq;
  qsm_g_zero(gq);
  const double Q = quad_at_grad(e->s->v_b, e->v, sp, d->part, e->b->x, e->b->y, gq);
  qsm_g_axpy(g, 0.5 * e->rho * C, gq);
  qsm_g_axpy(g, 0.5 * e->rho * Q * dC, e->ga[sp]);
  return 0.5 * e->rho * Q * C;
}

static inline double tc_be_gradient(const qsm_be_gin *e, const qsm_term_desc *d,
                                    const double *bt, double *g) {
  const int sp = d->spanwise;
  const qsm_flow *f = &e->f[sp];
  const double rho = e->rho;
  if (e->law || e->inplane) return trans_be_gradient(e, d, bt, 1, g);
  double cl, dcl;
  qsm_cl_value(f->alpha, bt[0], bt[1], &cl, &dcl);
  qsm_grad gq;
  qsm_g_zero(gq);
  const double Q = quad_at_grad(e->s->v_b, e->v, sp, d->part, e->b->x, e->b->y, gq);
  qsm_g_axpy(g, 0.5 * rho * f->cos_a * cl, gq);
  qsm_g_axpy(g, 0.5 * rho * Q * (dcl * f->cos_a - cl * f->sin_a), e->ga[sp]);
  return 0.5 * rho * Q * f->cos_a * cl;
}

/* ==== td: translational drag ===============================================
 * f_td = ½ρ ∬v²dA sin²α sin α, α at p̂_td. */

static inline qsm_term_need td_needs(const qsm_term_desc *d) {
  return (qsm_term_need){d->spanwise ? QSM_PT_TD_SP : QSM_PT_TD, QSM_NEED_V | QSM_NEED_FLOW,
                         1u << d->part};
}

/* ½ρ sin³α */
static inline double td_coef(const qsm_rep_in *c, int sp) {
  const qsm_pointval *P = &c->sv->pt[sp ? QSM_PT_TD_SP : QSM_PT_TD];
  const qsm_flow f = P->f;
  if (c->law || c->inplane) {
    double g[2], dg[2];
    qsm_trans_shape(c->law, c->inplane, 0, &f, P->v[sp ? 1 : 0], g, dg);
    return 0.5 * c->rho * g[0];
  }
  return QSM_TD_K(c->rho, f.sin_a);
}

static inline qsm_triple feat_td(const qsm_rep_in *c, int sp, qsm_part part, double k) {
  const double *I = c->sv->quad[sp][part];
  return qsm_shape(k, I[0], I[1], I[2]);
}

static inline void td_features(const qsm_rep_in *c, const qsm_term_desc *d,
                               const qsm_feat_out *o, int j) {
  const double k = td_coef(c, d->spanwise);
  qsm_put(o, j, feat_td(c, d->spanwise, d->part, k));
  if (uses_cop(c, d->spanwise)) {
    double da;
    o->my[j] = -k * cop_arm(c, QSM_PT_TD, d->part, &da);
  }
}

static inline void td_adjoint(const qsm_rep_in *c, const qsm_term_plan *tp, const double *beta,
                              const qsm_gstep *G, qsm_adj *A, int nout) {
  const int sp = tp->d->spanwise, pt = tp->pt;
  int re;
  const double f = qsm_adj_factor(c, tp, G, &re);
  const double *I = c->sv->quad[sp][tp->d->part];
  const qsm_flow *fl = &c->sv->pt[pt].f;
  const int cop = uses_cop(c, sp);
  double darm;
  const double sh[QSM_ADJ_OUT] = {I[0], I[2], cop ? -cop_arm(c, pt, tp->d->part, &darm) : -I[1]};
  double W[QSM_ADJ_OUT];
  for (int n = 0; n < nout; n++) W[n] = f * sh[n];
  const double sn = fl->sin_a;
  double C, dCda;
  if (c->law || c->inplane) {
    trans_rep_value(c, pt, sp, 0, beta, &C, &dCda);
  } else {
    C = 0.5 * c->rho * beta[0] * sn * sn * sn;
    dCda = 1.5 * c->rho * beta[0] * sn * sn * fl->cos_a;
  }
  qsm_adj_add(A->alpha[pt], W, dCda, nout);
  A->quad[sp][tp->d->part] += f * C;
  if (cop) cop_adjoint(c, pt, tp->d->part, f * C, A, nout);
  qsm_adj_re(A, tp, re, C, sh, nout);
}

static inline int td_be_density(const qsm_be_in *e, const qsm_term_desc *d, double dens[2]) {
  const qsm_flow *f = &e->f[d->spanwise];
  if (e->law || e->inplane) {
    double g[2], dg[2];
    qsm_trans_shape(e->law, e->inplane, 0, f, e->v[d->spanwise ? 1 : 0], g, dg);
    dens[0] = 0.5 * e->rho * quad_at(e->s->v_b, e->v, d->spanwise, d->part) * g[0];
    return 1;
  }
  dens[0] = 0.5 * e->rho * quad_at(e->s->v_b, e->v, d->spanwise, d->part) * f->sin_a *
            f->sin_a * f->sin_a;
  return 1;
}

static inline double td_be_gradient(const qsm_be_gin *e, const qsm_term_desc *d,
                                    const double *bt, double *g) {
  if (e->law || e->inplane) return trans_be_gradient(e, d, bt, 0, g);
  const int sp = d->spanwise;
  const qsm_flow *f = &e->f[sp];
  const double rho = e->rho;
  qsm_grad gq;
  qsm_g_zero(gq);
  const double Q = quad_at_grad(e->s->v_b, e->v, sp, d->part, e->b->x, e->b->y, gq),
               sn = f->sin_a;
  qsm_g_axpy(g, 0.5 * rho * bt[0] * sn * sn * sn, gq);
  qsm_g_axpy(g, 1.5 * rho * bt[0] * Q * sn * sn * f->cos_a, e->ga[sp]);
  return 0.5 * rho * bt[0] * Q * sn * sn * sn;
}

/* ==== Wagner effects of tc and td (App. D), at p̂_wg ======================== */

static inline qsm_term_need tc_wg_needs(const qsm_term_desc *d) {
  return (qsm_term_need){d->spanwise ? QSM_PT_WG_SP : QSM_PT_WG,
                         QSM_NEED_V | QSM_NEED_FLOW | QSM_NEED_ACC | QSM_NEED_EQ |
                             QSM_NEED_ALPHA | QSM_NEED_ALPHA_EQ,
                         0u};
}

static inline qsm_term_need td_wg_needs(const qsm_term_desc *d) {
  return (qsm_term_need){d->spanwise ? QSM_PT_WG_SP : QSM_PT_WG,
                         QSM_NEED_V | QSM_NEED_FLOW | QSM_NEED_ACC | QSM_NEED_EQ, 0u};
}

/* f_tc,Wg = ½ρ (v(t_eq) C(α(t_eq)) − v C(α)) sign(a) sqrt(L|a|) cos α S_w */
static inline void feat_tc_wg(const qsm_rep_in *c, int sp, const qsm_feat_out *o, int j0) {
  const qsm_pointval *P = &c->sv->pt[sp ? QSM_PT_WG_SP : QSM_PT_WG];
  const qsm_flow f = P->f, fe = P->fe;
  double S = QSM_WG_S(c->rho, P->k, c->m->M00), cl[2], cle[2];
  qsm_cl_basis(f.alpha, cl);
  qsm_cl_basis(fe.alpha, cle);
  for (int j = 0; j < 2; j++)
    qsm_put(o, j0 + j, qsm_shape(QSM_TC_WG_K(S, f, fe, cl[j], cle[j]), 1.0, c->xc, c->yc));
}

static inline void tc_wg_features(const qsm_rep_in *c, const qsm_term_desc *d,
                                  const qsm_feat_out *o, int j) {
  feat_tc_wg(c, d->spanwise, o, j);
}

/* f_td,Wg: the same with C_D's sin²α and the factor sin α */
static inline qsm_triple feat_td_wg(const qsm_rep_in *c, int sp) {
  const qsm_pointval *P = &c->sv->pt[sp ? QSM_PT_WG_SP : QSM_PT_WG];
  const qsm_flow f = P->f, fe = P->fe;
  double S = QSM_WG_S(c->rho, P->k, c->m->M00);
  return qsm_shape(QSM_TD_WG_K(S, f, fe), 1.0, c->xc, c->yc);
}

static inline void td_wg_features(const qsm_rep_in *c, const qsm_term_desc *d,
                                  const qsm_feat_out *o, int j) {
  qsm_put(o, j, feat_td_wg(c, d->spanwise));
}

/* ∂C = X cos ∂S + S cos ∂X − S X sin ∂α (C_L) or the sin³ analogue */
static inline void wg_adjoint(const qsm_rep_in *c, const qsm_term_plan *tp, const double *beta,
                              const qsm_gstep *G, qsm_adj *A, int nout, int lift) {
  const int sp = tp->d->spanwise, pt = tp->pt;
  int re;
  const double f = qsm_adj_factor(c, tp, G, &re), rho = c->rho;
  const double sh[QSM_ADJ_OUT] = {1.0, c->yc, -c->xc};
  const double L = c->L[sp];
  const qsm_pointval *P = &c->sv->pt[pt];
  const double ai = P->a[sp ? 1 : 0];
  const double S = 0.5 * rho * P->k * c->m->M00,
               dSda = 0.5 * rho * c->m->M00 * qsm_wagner_slope(ai, L);
  const qsm_flow *fl = &P->f, *fe = &P->fe;
  double W[QSM_ADJ_OUT], C;
  for (int n = 0; n < nout; n++) W[n] = f * sh[n];
  if (lift) {
    double cl, dcl, cle, dcle;
    qsm_cl_value(fl->alpha, beta[0], beta[1], &cl, &dcl);
    qsm_cl_value(fe->alpha, beta[0], beta[1], &cle, &dcle);
    const double X = fe->speed * cle - fl->speed * cl, sc = S * fl->cos_a;
    C = S * X * fl->cos_a;
    qsm_adj_add(A->acc[pt], W, X * fl->cos_a * dSda, nout);
    qsm_adj_add(A->speed_e[pt], W, sc * cle, nout);
    qsm_adj_add(A->alpha_e[pt], W, sc * fe->speed * dcle, nout);
    qsm_adj_add(A->speed[pt], W, -sc * cl, nout);
    qsm_adj_add(A->alpha[pt], W, -sc * fl->speed * dcl - S * X * fl->sin_a, nout);
  } else {
    const double b = beta[0], sn = fl->sin_a, sne = fe->sin_a;
    const double Y = fe->speed * sne * sne - fl->speed * sn * sn, sc = b * S * sn;
    C = b * S * Y * sn;
    qsm_adj_add(A->acc[pt], W, b * Y * sn * dSda, nout);
    qsm_adj_add(A->speed_e[pt], W, sc * sne * sne, nout);
    qsm_adj_add(A->alpha_e[pt], W, sc * fe->speed * 2.0 * sne * fe->cos_a, nout);
    qsm_adj_add(A->speed[pt], W, -sc * sn * sn, nout);
    qsm_adj_add(A->alpha[pt], W, -sc * fl->speed * 2.0 * sn * fl->cos_a + b * S * Y * fl->cos_a,
                nout);
  }
  qsm_adj_re(A, tp, re, C, sh, nout);
}

static inline void tc_wg_adjoint(const qsm_rep_in *c, const qsm_term_plan *tp,
                                 const double *beta, const qsm_gstep *G, qsm_adj *A, int nout) {
  wg_adjoint(c, tp, beta, G, A, nout, 1);
}

static inline void td_wg_adjoint(const qsm_rep_in *c, const qsm_term_plan *tp,
                                 const double *beta, const qsm_gstep *G, qsm_adj *A, int nout) {
  wg_adjoint(c, tp, beta, G, A, nout, 0);
}

static inline int tc_wg_be_density(const qsm_be_in *e, const qsm_term_desc *d, double dens[2]) {
  const int sp = d->spanwise;
  const qsm_flow *f = &e->f[sp], *fe = &e->fe[sp];
  const double *cl = e->cl[sp], *cle = e->cle[sp];
  double k = 0.5 * e->rho * e->k[sp] * f->cos_a;
  dens[0] = k * (fe->speed * cle[0] - f->speed * cl[0]);
  dens[1] = k * (fe->speed * cle[1] - f->speed * cl[1]);
  return 2;
}

static inline int td_wg_be_density(const qsm_be_in *e, const qsm_term_desc *d, double dens[2]) {
  const int sp = d->spanwise;
  const qsm_flow *f = &e->f[sp], *fe = &e->fe[sp];
  dens[0] = 0.5 * e->rho * e->k[sp] * f->sin_a *
            (fe->speed * fe->sin_a * fe->sin_a - f->speed * f->sin_a * f->sin_a);
  return 1;
}

static inline double tc_wg_be_gradient(const qsm_be_gin *e, const qsm_term_desc *d,
                                       const double *bt, double *g) {
  const int sp = d->spanwise;
  const qsm_flow *f = &e->f[sp], *fe = &e->fe[sp];
  const double rho = e->rho;
  double cl, dcl, cle, dcle;
  qsm_cl_value(f->alpha, bt[0], bt[1], &cl, &dcl);
  qsm_cl_value(fe->alpha, bt[0], bt[1], &cle, &dcle);
  const double S = 0.5 * rho * e->k[sp], X = fe->speed * cle - f->speed * cl;
  qsm_g_axpy(g, 0.5 * rho * X * f->cos_a, e->gk[sp]);
  const double sc = S * f->cos_a;
  qsm_g_axpy(g, sc * cle, e->gse[sp]);
  qsm_g_axpy(g, sc * fe->speed * dcle, e->gae[sp]);
  qsm_g_axpy(g, -sc * cl, e->gs[sp]);
  qsm_g_axpy(g, -sc * f->speed * dcl - S * X * f->sin_a, e->ga[sp]);
  return S * f->cos_a * X;
}

static inline double td_wg_be_gradient(const qsm_be_gin *e, const qsm_term_desc *d,
                                       const double *bt, double *g) {
  const int sp = d->spanwise;
  const qsm_flow *f = &e->f[sp], *fe = &e->fe[sp];
  const double rho = e->rho;
  const double S = 0.5 * rho * e->k[sp], sn = f->sin_a, sne = fe->sin_a, b = bt[0];
  const double Y = fe->speed * sne * sne - f->speed * sn * sn;
  qsm_g_axpy(g, b * 0.5 * rho * sn * Y, e->gk[sp]);
  const double sc = b * S * sn;
  qsm_g_axpy(g, sc * sne * sne, e->gse[sp]);
  qsm_g_axpy(g, sc * fe->speed * 2.0 * sne * fe->cos_a, e->gae[sp]);
  qsm_g_axpy(g, -sc * sn * sn, e->gs[sp]);
  qsm_g_axpy(g, -sc * f->speed * 2.0 * sn * f->cos_a + b * S * Y * f->cos_a, e->ga[sp]);
  return b * S * sn * Y;
}

/* ==== rc: rotational circulation ===========================================
 * f_rc = −ρ ω_y ∫ c² v_x dy, v_x = v_bx − ω_z y (App. B; bd, fl of App. D);
 * f_rc,sp = ρ ω_x ∫ s² v_y dx, v_y = v_by + ω_z x (App. D). */

static inline qsm_triple feat_rc(const qsm_rep_in *c, int sp, qsm_part part) {
  const qsm_moments *m = c->m;
  const double rho = c->rho, *w = c->s->omega, *vb = c->s->v_b;
  if (!sp) {
    double cb = part == QSM_PART_FL ? 0.0 : -rho * w[1] * vb[0];
    double cf = part == QSM_PART_BD ? 0.0 : rho * w[1] * w[2];
    return (qsm_triple){QSM_RC_F(cb, cf, m->S_c, m->S_cy), QSM_RC_M(cb, cf, m->S_cy, m->S_cyy),
                        QSM_RC_MY(cb, cf, m->S_xmc, m->S_xmcy)};
  }
  double cb = part == QSM_PART_FL ? 0.0 : rho * w[0] * vb[1];
  double cf = part == QSM_PART_BD ? 0.0 : rho * w[0] * w[2];
  return (qsm_triple){QSM_RC_F(cb, cf, m->S_s, m->S_sx), QSM_RC_M(cb, cf, m->S_yms, m->S_ymsx),
                      QSM_RC_MY(cb, cf, m->S_sx, m->S_sxx)};
}

static inline void rc_features(const qsm_rep_in *c, const qsm_term_desc *d,
                               const qsm_feat_out *o, int j) {
  qsm_put(o, j, feat_rc(c, d->spanwise, d->part));
}

/* T_n = β (c_b sb_n + c_f sf_n): c_b = ∓ρ ω v_b (bd), c_f = ±ρ ω ω_z (fl) */
static inline void rc_adjoint(const qsm_rep_in *c, const qsm_term_plan *tp, const double *beta,
                              const qsm_gstep *G, qsm_adj *A, int nout) {
  const qsm_term_desc *d = tp->d;
  const qsm_moments *m = c->m;
  const double rho = c->rho, *w = c->s->omega, *vb = c->s->v_b;
  const int sp = d->spanwise;
  int re;
  const double f = qsm_adj_factor(c, tp, G, &re);
  const double b = beta[0];
  const int bd = d->part != QSM_PART_FL, fl = d->part != QSM_PART_BD;
  const int k = sp ? 0 : 1, cv = sp ? 1 : 0; /* ω_x, v_by spanwise; ω_y, v_bx chordwise */
  const double sg = sp ? rho : -rho;
  const double cb = bd ? sg * w[k] * vb[cv] : 0.0, cf = fl ? rho * w[k] * w[2] : 0.0;
  const double sb[3] = {sp ? m->S_s : m->S_c, sp ? m->S_yms : m->S_cy,
                        sp ? -m->S_sx : -m->S_xmc};
  const double sf[3] = {sp ? m->S_sx : m->S_cy, sp ? m->S_ymsx : m->S_cyy,
                        sp ? -m->S_sxx : -m->S_xmcy};
  for (int n = 0; n < nout; n++) {
    double *g = A->g[n];
    const double eb = f * b * sb[n], ef = f * b * sf[n];
    if (bd) {
      g[QSM_G_W + k] += eb * sg * vb[cv];
      g[QSM_G_VB + cv] += eb * sg * w[k];
    }
    if (fl) {
      g[QSM_G_W + k] += ef * rho * w[2];
      g[QSM_G_W + 2] += ef * rho * w[k];
    }
  }
  if (re)
    for (int n = 0; n < nout; n++) A->re[tp->group][n] += b * (cb * sb[n] + cf * sf[n]);
}

static inline int rc_be_density(const qsm_be_in *e, const qsm_term_desc *d, double dens[2]) {
  const double rho = e->rho, *w = e->s->omega, *vb = e->s->v_b, *v = e->v;
  if (!d->spanwise) {
    double vx = d->part == QSM_PART_BD ? vb[0] : d->part == QSM_PART_FL ? v[0] - vb[0] : v[0];
    dens[0] = -rho * w[1] * vx * e->b->c;
  } else {
    double vy = d->part == QSM_PART_BD ? vb[1] : d->part == QSM_PART_FL ? v[1] - vb[1] : v[1];
    dens[0] = rho * w[0] * vy * e->b->s;
  }
  return 1;
}

static inline double rc_be_gradient(const qsm_be_gin *e, const qsm_term_desc *d,
                                    const double *bt, double *g) {
  const double rho = e->rho, *w = e->s->omega, *vb = e->s->v_b, *v = e->v;
  const double b = bt[0];
  if (!d->spanwise) {
    /* −ρβ ω_y v_x c */
    const double vx = d->part == QSM_PART_BD ? vb[0]
                      : d->part == QSM_PART_FL ? v[0] - vb[0] : v[0];
    const double sc = -rho * b * e->b->c;
    g[QSM_G_W + 1] += sc * vx;
    if (d->part != QSM_PART_FL) g[QSM_G_VB] += sc * w[1];
    if (d->part != QSM_PART_BD) g[QSM_G_W + 2] -= sc * w[1] * e->b->y;
    return sc * w[1] * vx;
  }
  const double vy = d->part == QSM_PART_BD ? vb[1]
                    : d->part == QSM_PART_FL ? v[1] - vb[1] : v[1];
  const double sc = rho * b * e->b->s;
  g[QSM_G_W] += sc * vy;
  if (d->part != QSM_PART_FL) g[QSM_G_VB + 1] += sc * w[0];
  if (d->part != QSM_PART_BD) g[QSM_G_W + 2] += sc * w[0] * e->b->x;
  return sc * w[0] * vy;
}

/* ==== rc_Wg: rotational Wagner effect ======================================
 * f_rc,Wg = ρ (ω(t_eq) − ω) sign(a) sqrt(L|a|) S_c (App. D). */

static inline qsm_term_need rc_wg_needs(const qsm_term_desc *d) {
  return (qsm_term_need){d->spanwise ? QSM_PT_WG_SP : QSM_PT_WG, QSM_NEED_V | QSM_NEED_ACC, 0u};
}

static inline qsm_triple feat_rc_wg(const qsm_rep_in *c, int sp) {
  const qsm_moments *m = c->m;
  const double k = c->sv->pt[sp ? QSM_PT_WG_SP : QSM_PT_WG].k;
  if (!sp)
    return qsm_shape(QSM_RC_WG_K(c->rho, c->se->omega[1], c->s->omega[1], k), m->S_c, m->S_xmc,
                     m->S_cy);
  return qsm_shape(QSM_RC_WG_K(c->rho, c->se->omega[0], c->s->omega[0], k), m->S_s, m->S_sx,
                   m->S_yms);
}

static inline void rc_wg_features(const qsm_rep_in *c, const qsm_term_desc *d,
                                  const qsm_feat_out *o, int j) {
  qsm_put(o, j, feat_rc_wg(c, d->spanwise));
}

static inline void rc_wg_adjoint(const qsm_rep_in *c, const qsm_term_plan *tp,
                                 const double *beta, const qsm_gstep *G, qsm_adj *A, int nout) {
  const qsm_moments *m = c->m;
  const int sp = tp->d->spanwise, pt = tp->pt;
  int re;
  const double f = qsm_adj_factor(c, tp, G, &re), rho = c->rho, *w = c->s->omega;
  const double L = c->L[sp];
  const qsm_pointval *P = &c->sv->pt[pt];
  const double ai = P->a[sp ? 1 : 0];
  const int k = sp ? 0 : 1; /* ω_x spanwise, ω_y chordwise */
  const double dw = c->se->omega[k] - w[k], b = beta[0];
  const double C = rho * b * dw * P->k;
  double sh[QSM_ADJ_OUT], W[QSM_ADJ_OUT];
  if (!sp) {
    sh[0] = m->S_c, sh[1] = m->S_cy, sh[2] = -m->S_xmc;
  } else {
    sh[0] = m->S_s, sh[1] = m->S_yms, sh[2] = -m->S_sx;
  }
  for (int n = 0; n < nout; n++) {
    W[n] = f * sh[n];
    A->g[n][QSM_G_WE + k] += W[n] * rho * b * P->k;
    A->g[n][QSM_G_W + k] -= W[n] * rho * b * P->k;
  }
  qsm_adj_add(A->acc[pt], W, rho * b * dw * qsm_wagner_slope(ai, L), nout);
  qsm_adj_re(A, tp, re, C, sh, nout);
}

static inline int rc_wg_be_density(const qsm_be_in *e, const qsm_term_desc *d, double dens[2]) {
  const double rho = e->rho, *w = e->s->omega, *we = e->se->omega;
  dens[0] = d->spanwise ? rho * (we[0] - w[0]) * e->k[1] * e->b->s
                        : rho * (we[1] - w[1]) * e->k[0] * e->b->c;
  return 1;
}

static inline double rc_wg_be_gradient(const qsm_be_gin *e, const qsm_term_desc *d,
                                       const double *bt, double *g) {
  const int sp = d->spanwise, k = sp ? 0 : 1;
  const double sc = e->rho * bt[0] * (sp ? e->b->s : e->b->c),
               dw = e->se->omega[k] - e->s->omega[k];
  g[QSM_G_WE + k] += sc * e->k[sp];
  g[QSM_G_W + k] -= sc * e->k[sp];
  qsm_g_axpy(g, sc * dw, e->gk[sp]);
  return sc * dw * e->k[sp];
}

/* ==== rd: rotational drag ==================================================
 * f_rd = ½ρ ω_y|ω_y| S_x|x|, f_rd,sp = ½ρ ω_x|ω_x| S_y|y|. */

static inline qsm_triple feat_rd(const qsm_rep_in *c, int sp) {
  const qsm_moments *m = c->m;
  const double *w = c->s->omega;
  if (!sp)
    return qsm_shape(QSM_RD_K(c->rho, w[1], fabs(w[1])), m->S_xabsx, m->S_xxabsx, m->S_yxabsx);
  return qsm_shape(QSM_RD_K(c->rho, w[0], fabs(w[0])), m->S_yabsy, m->S_xyabsy, m->S_yyabsy);
}

static inline void rd_features(const qsm_rep_in *c, const qsm_term_desc *d,
                               const qsm_feat_out *o, int j) {
  qsm_put(o, j, feat_rd(c, d->spanwise));
}

static inline void rd_adjoint(const qsm_rep_in *c, const qsm_term_plan *tp, const double *beta,
                              const qsm_gstep *G, qsm_adj *A, int nout) {
  const qsm_moments *m = c->m;
  const int sp = tp->d->spanwise, k = sp ? 0 : 1;
  int re;
  const double f = qsm_adj_factor(c, tp, G, &re), rho = c->rho, *w = c->s->omega;
  const double C = 0.5 * rho * beta[0] * w[k] * fabs(w[k]);
  double sh[QSM_ADJ_OUT];
  if (!sp) {
    sh[0] = m->S_xabsx, sh[1] = m->S_yxabsx, sh[2] = -m->S_xxabsx;
  } else {
    sh[0] = m->S_yabsy, sh[1] = m->S_yyabsy, sh[2] = -m->S_xyabsy;
  }
  for (int n = 0; n < nout; n++) A->g[n][QSM_G_W + k] += f * sh[n] * rho * beta[0] * fabs(w[k]);
  qsm_adj_re(A, tp, re, C, sh, nout);
}

static inline int rd_be_density(const qsm_be_in *e, const qsm_term_desc *d, double dens[2]) {
  const double rho = e->rho, *w = e->s->omega, x = e->b->x, y = e->b->y;
  dens[0] = d->spanwise ? 0.5 * rho * w[0] * fabs(w[0]) * y * fabs(y)
                        : 0.5 * rho * w[1] * fabs(w[1]) * x * fabs(x);
  return 1;
}

static inline double rd_be_gradient(const qsm_be_gin *e, const qsm_term_desc *d,
                                    const double *bt, double *g) {
  const int sp = d->spanwise, k = sp ? 0 : 1;
  const double rho = e->rho, *w = e->s->omega, x = e->b->x, y = e->b->y;
  const double r = sp ? y * fabs(y) : x * fabs(x);
  g[QSM_G_W + k] += rho * bt[0] * fabs(w[k]) * r;
  return 0.5 * rho * bt[0] * w[k] * fabs(w[k]) * r;
}

/* ==== am: added mass =======================================================
 * f_am = π/4 ρ (−β_trans ∫c² a_z(0,y) dy + β_rot ψ_y S_xmc), with
 * a_z(0, y) = a_bz + (ψ_x + ω_y ω_z) y (qsm.h). Under added_mass =
 * potential_flow (d->potential) a_z(0, y) becomes the rate of the pivot
 * line's normal velocity, d(v_bz + ω_x y)/dt in wing components,
 * a_bz + ω_y v_bx − ω_x v_by + ψ_x y (qsm_am.c; its in-plane part is there):
 * am_rates gives the (a, k) of a + k y in either form. */

static inline void am_rates(const wb_wing_state *s, const qsm_term_desc *d, double *az,
                            double *kz) {
  const double *w = s->omega;
  if (d && d->potential) {
    *az = s->a_b[2] + w[1] * s->v_b[0] - w[0] * s->v_b[1];
    *kz = s->psi[0];
  } else {
    *az = s->a_b[2];
    *kz = s->psi[0] + w[1] * w[2];
  }
}

/* g += c ∇(a + k y) of am_rates. */
static inline void am_rates_gradient(const wb_wing_state *s, const qsm_term_desc *d, double ca,
                                     double ck, double *g) {
  const double *w = s->omega;
  g[QSM_G_AB + 2] += ca;
  g[QSM_G_PSI] += ck;
  if (d && d->potential) {
    g[QSM_G_VB] += ca * w[1];
    g[QSM_G_W + 1] += ca * s->v_b[0];
    g[QSM_G_VB + 1] -= ca * w[0];
    g[QSM_G_W] -= ca * s->v_b[1];
  } else {
    g[QSM_G_W + 1] += ck * w[2];
    g[QSM_G_W + 2] += ck * w[1];
  }
}

static inline void am_features(const qsm_rep_in *c, const qsm_term_desc *d,
                               const qsm_feat_out *o, int j) {
  const qsm_moments *m = c->m;
  const wb_wing_state *s = c->s;
  double k = -0.25 * WB_PI * c->rho, az, kz;
  am_rates(s, d, &az, &kz);
  qsm_put(o, j,
          (qsm_triple){QSM_AM_TRANS(k, az, kz, m->S_c, m->S_cy),
                       QSM_AM_TRANS(k, az, kz, m->S_cy, m->S_cyy),
                       QSM_AM_TRANS(-k, az, kz, m->S_xmc, m->S_xmcy)});
  qsm_put(o, j + 1, qsm_shape(QSM_AM_ROT_K(c->rho, s->psi[1]), m->S_xmc, m->S_xmxmc, m->S_xmcy));
}

/* βt c (a_bz S + k_z S_y) + βr c2 ψ_y S */
static inline void am_adjoint(const qsm_rep_in *c, const qsm_term_plan *tp, const double *beta,
                              const qsm_gstep *G, qsm_adj *A, int nout) {
  const qsm_moments *m = c->m;
  const wb_wing_state *s = c->s;
  const qsm_term_desc *d = tp->d;
  int re;
  const double f = qsm_adj_factor(c, tp, G, &re);
  const double k = -0.25 * WB_PI * c->rho, k2 = 0.25 * WB_PI * c->rho;
  double az, kz;
  am_rates(s, d, &az, &kz);
  const double py = s->psi[1];
  const double bt = beta[0], br = beta[1];
  const double sa[3] = {m->S_c, m->S_cy, -m->S_xmc}, sk[3] = {m->S_cy, m->S_cyy, -m->S_xmcy};
  const double sr[3] = {m->S_xmc, m->S_xmcy, -m->S_xmxmc};
  for (int n = 0; n < nout; n++) {
    double *g = A->g[n];
    am_rates_gradient(s, d, f * bt * k * sa[n], f * bt * k * sk[n], g);
    g[QSM_G_PSI + 1] += f * br * k2 * sr[n];
  }
  if (re)
    for (int n = 0; n < nout; n++)
      A->re[tp->group][n] += bt * k * (az * sa[n] + kz * sk[n]) + br * k2 * py * sr[n];
}

/* strip force uniform over the chord: area density π/4 ρ c(y)(...) */
static inline int am_be_density(const qsm_be_in *e, const qsm_term_desc *d, double dens[2]) {
  const wb_wing_state *s = e->s;
  double az, kz;
  am_rates(s, d, &az, &kz);
  const double az0 = az + kz * e->b->y;
  dens[0] = -0.25 * WB_PI * e->rho * e->b->c * az0;
  dens[1] = 0.25 * WB_PI * e->rho * e->b->c * s->psi[1] * e->b->xm;
  return 2;
}

static inline double am_be_gradient(const qsm_be_gin *e, const qsm_term_desc *d,
                                    const double *bt, double *g) {
  const wb_wing_state *s = e->s;
  const double y = e->b->y;
  const double c1 = -0.25 * WB_PI * e->rho * e->b->c * bt[0];
  const double c2 = 0.25 * WB_PI * e->rho * e->b->c * bt[1] * e->b->xm;
  double az, kz;
  am_rates(s, d, &az, &kz);
  am_rates_gradient(s, d, c1, c1 * y, g);
  g[QSM_G_PSI + 1] += c2;
  return c1 * (az + kz * y) + c2 * s->psi[1];
}

/* ==== the table ============================================================ */

static const qsm_term_ops OPS[] = {
    [QSM_MECH_B0] = {"b0", NULL, b0_features, NULL, NULL, NULL},
    [QSM_MECH_TC] = {"tc", tc_needs, tc_features, tc_adjoint, tc_be_density, tc_be_gradient},
    [QSM_MECH_TD] = {"td", td_needs, td_features, td_adjoint, td_be_density, td_be_gradient},
    [QSM_MECH_TC_WG] = {"tc_Wg", tc_wg_needs, tc_wg_features, tc_wg_adjoint, tc_wg_be_density,
                        tc_wg_be_gradient},
    [QSM_MECH_TD_WG] = {"td_Wg", td_wg_needs, td_wg_features, td_wg_adjoint, td_wg_be_density,
                        td_wg_be_gradient},
    [QSM_MECH_RC] = {"rc", NULL, rc_features, rc_adjoint, rc_be_density, rc_be_gradient},
    [QSM_MECH_RC_WG] = {"rc_Wg", rc_wg_needs, rc_wg_features, rc_wg_adjoint, rc_wg_be_density,
                        rc_wg_be_gradient},
    [QSM_MECH_RD] = {"rd", NULL, rd_features, rd_adjoint, rd_be_density, rd_be_gradient},
    [QSM_MECH_AM] = {"am", NULL, am_features, am_adjoint, am_be_density, am_be_gradient},
    /* the extra terms are planned apart (wb_qsm_extra_step) */
    [QSM_MECH_EXTRA] = {"extra", NULL, NULL, NULL, NULL, NULL},
};

const qsm_term_ops *qsm_term_ops_of(qsm_mech mech) {
  return (int)mech >= 0 && mech < QSM_MECH_CUSTOM ? &OPS[mech] : NULL;
}


/* ==== fused paths ==========================================================
 *
 * The same functions as the table's, called directly: the compiler inlines
 * them, which the indirect calls of the table prevent (the blade-element
 * loops call them per element and term). Anything not shipped takes the
 * table (default). */

static WB_ALWAYS_INLINE void term_adjoint(const qsm_plan *pl, const qsm_rep_in *c,
                                          const qsm_term_plan *tp, const double *beta,
                                          const qsm_gstep *G, qsm_adj *A, int nout) {
  if (pl->fused) switch (tp->d->mech) {
    case QSM_MECH_B0:
    case QSM_MECH_EXTRA: return;
    case QSM_MECH_TC: tc_adjoint(c, tp, beta, G, A, nout); return;
    case QSM_MECH_TD: td_adjoint(c, tp, beta, G, A, nout); return;
    case QSM_MECH_TC_WG: tc_wg_adjoint(c, tp, beta, G, A, nout); return;
    case QSM_MECH_TD_WG: td_wg_adjoint(c, tp, beta, G, A, nout); return;
    case QSM_MECH_RC: rc_adjoint(c, tp, beta, G, A, nout); return;
    case QSM_MECH_RC_WG: rc_wg_adjoint(c, tp, beta, G, A, nout); return;
    case QSM_MECH_RD: rd_adjoint(c, tp, beta, G, A, nout); return;
    case QSM_MECH_AM: am_adjoint(c, tp, beta, G, A, nout); return;
    case QSM_MECH_CUSTOM: break;
    }
  if (tp->ops->adjoint) tp->ops->adjoint(c, tp, beta, G, A, nout);
}

void qsm_term_adjoint(const qsm_plan *pl, const qsm_rep_in *c, const qsm_term_plan *tp,
                      const double *beta, const qsm_gstep *G, qsm_adj *A, int nout) {
  term_adjoint(pl, c, tp, beta, G, A, nout);
}

void qsm_terms_adjoint(const qsm_plan *pl, const qsm_rep_in *c, const double *beta,
                       const qsm_gstep *G, qsm_adj *A) {
  for (int k = 0; k < pl->nterm; k++) {
    const qsm_term_plan *tp = &pl->term[k];
    term_adjoint(pl, c, tp, beta + tp->j0, G, A, QSM_ADJ_OUT);
  }
}

static inline int be_density(int fused, const qsm_term_plan *tp, const qsm_be_in *e,
                             double dens[2]) {
  const qsm_term_desc *d = tp->d;
  if (fused) switch (d->mech) {
    case QSM_MECH_B0:
    case QSM_MECH_EXTRA: return 0;
    case QSM_MECH_TC: return tc_be_density(e, d, dens);
    case QSM_MECH_TD: return td_be_density(e, d, dens);
    case QSM_MECH_TC_WG: return tc_wg_be_density(e, d, dens);
    case QSM_MECH_TD_WG: return td_wg_be_density(e, d, dens);
    case QSM_MECH_RC: return rc_be_density(e, d, dens);
    case QSM_MECH_RC_WG: return rc_wg_be_density(e, d, dens);
    case QSM_MECH_RD: return rd_be_density(e, d, dens);
    case QSM_MECH_AM: return am_be_density(e, d, dens);
    case QSM_MECH_CUSTOM: break; /* not fused: qsm_be_features */
    }
  if (fused) return 0;
  return tp->ops->be_density ? tp->ops->be_density(e, d, dens) : 0;
}

/* 1 and the β-weighted density with its gradient in g, or 0 for a term
 * without a density. */
static inline int be_gradient(int fused, const qsm_term_plan *tp, const qsm_be_gin *e,
                              const double *bt, double *dens, double *g) {
  const qsm_term_desc *d = tp->d;
  if (fused) switch (d->mech) {
    case QSM_MECH_B0:
    case QSM_MECH_EXTRA: return 0;
    case QSM_MECH_TC: *dens = tc_be_gradient(e, d, bt, g); return 1;
    case QSM_MECH_TD: *dens = td_be_gradient(e, d, bt, g); return 1;
    case QSM_MECH_TC_WG: *dens = tc_wg_be_gradient(e, d, bt, g); return 1;
    case QSM_MECH_TD_WG: *dens = td_wg_be_gradient(e, d, bt, g); return 1;
    case QSM_MECH_RC: *dens = rc_be_gradient(e, d, bt, g); return 1;
    case QSM_MECH_RC_WG: *dens = rc_wg_be_gradient(e, d, bt, g); return 1;
    case QSM_MECH_RD: *dens = rd_be_gradient(e, d, bt, g); return 1;
    case QSM_MECH_AM: *dens = am_be_gradient(e, d, bt, g); return 1;
    case QSM_MECH_CUSTOM: break; /* not fused: qsm_be_gradients */
    }
  if (fused || !tp->ops->be_gradient) return 0;
  *dens = tp->ops->be_gradient(e, d, bt, g);
  return 1;
}

/* ---- fused representative-mode kernels of the two shipped term lists -----
 * (qsm_model.c order), used when a model has exactly that list with every
 * term on: o receives every β slot in order. */

typedef struct kernel_term {
  qsm_mech mech;
  int spanwise;
  qsm_part part;
} kernel_term;

static const kernel_term KERNEL_CONVENTIONAL[] = {
    {QSM_MECH_B0, 0, QSM_PART_ALL},    {QSM_MECH_TC, 0, QSM_PART_ALL},
    {QSM_MECH_TC_WG, 0, QSM_PART_ALL}, {QSM_MECH_TD, 0, QSM_PART_ALL},
    {QSM_MECH_TD_WG, 0, QSM_PART_ALL}, {QSM_MECH_RC, 0, QSM_PART_ALL},
    {QSM_MECH_RD, 0, QSM_PART_ALL},    {QSM_MECH_AM, 0, QSM_PART_ALL},
};

static void kernel_conventional(const qsm_rep_in *c, const qsm_feat_out *o) {
  double k[2];
  tc_coef(c, 0, k);
  qsm_put(o, 0, feat_b0(c));
  feat_tc(c, 0, QSM_PART_ALL, k, o, 1);
  feat_tc_wg(c, 0, o, 3);
  qsm_put(o, 5, feat_td(c, 0, QSM_PART_ALL, td_coef(c, 0)));
  qsm_put(o, 6, feat_td_wg(c, 0));
  qsm_put(o, 7, feat_rc(c, 0, QSM_PART_ALL));
  qsm_put(o, 8, feat_rd(c, 0));
  am_features(c, NULL, o, 9);
}

/* One direction's terms of the data-driven list: tc bd, cp, fl, tc_Wg, td
 * bd, cp, fl, td_Wg, rc bd, fl, rc_Wg, rd (16 β slots). */
#define DD_SIDE(sp)                                                                        \
  {QSM_MECH_TC, sp, QSM_PART_BD}, {QSM_MECH_TC, sp, QSM_PART_CP},          \
      {QSM_MECH_TC, sp, QSM_PART_FL}, {QSM_MECH_TC_WG, sp, QSM_PART_ALL},  \
      {QSM_MECH_TD, sp, QSM_PART_BD}, {QSM_MECH_TD, sp, QSM_PART_CP},      \
      {QSM_MECH_TD, sp, QSM_PART_FL}, {QSM_MECH_TD_WG, sp, QSM_PART_ALL},  \
      {QSM_MECH_RC, sp, QSM_PART_BD}, {QSM_MECH_RC, sp, QSM_PART_FL},      \
      {QSM_MECH_RC_WG, sp, QSM_PART_ALL}, {QSM_MECH_RD, sp, QSM_PART_ALL}
static const kernel_term KERNEL_DATA_DRIVEN[] = {
    {QSM_MECH_B0, 0, QSM_PART_ALL}, DD_SIDE(0),
    {QSM_MECH_AM, 0, QSM_PART_ALL}, DD_SIDE(1)};
#undef DD_SIDE

/* inlined with sp a constant: the points and moments of either direction
 * are then fixed offsets (data-driven hover, 100 steps, callgrind: 180
 * fewer instructions per wing step) */
static WB_ALWAYS_INLINE void kernel_dd_side(const qsm_rep_in *c, int sp, const qsm_feat_out *o,
                                            int j) {
  double k[2];
  tc_coef(c, sp, k);
  const double kd = td_coef(c, sp);
  feat_tc(c, sp, QSM_PART_BD, k, o, j);
  feat_tc(c, sp, QSM_PART_CP, k, o, j + 2);
  feat_tc(c, sp, QSM_PART_FL, k, o, j + 4);
  feat_tc_wg(c, sp, o, j + 6);
  qsm_put(o, j + 8, feat_td(c, sp, QSM_PART_BD, kd));
  qsm_put(o, j + 9, feat_td(c, sp, QSM_PART_CP, kd));
  qsm_put(o, j + 10, feat_td(c, sp, QSM_PART_FL, kd));
  qsm_put(o, j + 11, feat_td_wg(c, sp));
  qsm_put(o, j + 12, feat_rc(c, sp, QSM_PART_BD));
  qsm_put(o, j + 13, feat_rc(c, sp, QSM_PART_FL));
  qsm_put(o, j + 14, feat_rc_wg(c, sp));
  qsm_put(o, j + 15, feat_rd(c, sp));
}

static void kernel_data_driven(const qsm_rep_in *c, const qsm_feat_out *o) {
  qsm_put(o, 0, feat_b0(c));
  kernel_dd_side(c, 0, o, 1);
  am_features(c, NULL, o, 17);
  kernel_dd_side(c, 1, o, 19);
}

/* A list with other terms (a term of its own, wb_model_add_term) or terms
 * switched off takes the table; extra terms are added by
 * wb_qsm_extra_step. Data-driven hawkmoth hover, 100 steps (callgrind):
 * the step's term work 3,684 -> 2,844 instructions per wing step. */
int qsm_kernel_of(const wb_model *md) {
  if (md->inplane || md->cop || md->am_pf || md->law.form != QSM_LAW_PAPER)
    return QSM_KERNEL_NONE;
  static const struct {
    const kernel_term *terms;
    int n;
  } K[] = {{KERNEL_CONVENTIONAL, (int)(sizeof KERNEL_CONVENTIONAL / sizeof *KERNEL_CONVENTIONAL)},
           {KERNEL_DATA_DRIVEN, (int)(sizeof KERNEL_DATA_DRIVEN / sizeof *KERNEL_DATA_DRIVEN)}};
  for (int k = 0; k < 2; k++) {
    if (md->term_count - md->extra_count != K[k].n) continue;
    int same = 1;
    for (int t = 0; t < K[k].n && same; t++) {
      const qsm_term_desc *a = &md->terms[t];
      const kernel_term *b = &K[k].terms[t];
      same = md->enabled[t] && !md->term_ops[t] && a->mech == b->mech &&
             a->spanwise == b->spanwise && a->part == b->part;
    }
    if (same) return k == 0 ? QSM_KERNEL_CONVENTIONAL : QSM_KERNEL_DATA_DRIVEN;
  }
  return QSM_KERNEL_NONE;
}

void qsm_kernel_features(int kernel, const qsm_rep_in *c, const qsm_feat_out *o) {
  if (kernel == QSM_KERNEL_DATA_DRIVEN)
    kernel_data_driven(c, o);
  else
    kernel_conventional(c, o);
}

/* ---- blade-element loops ---------------------------------------------------- */

/* Every term's area density integrated with the Gauss points of the wing
 * (qsm.h, "blade-element mode"). */
/* The loops below exist twice, fused (a constant 1: every density inlined,
 * no call that could clobber the element's quantities) and through the
 * table; a list with a term of its own takes the table throughout. */

static WB_ALWAYS_INLINE void be_features_loop(const wb_qsm *q, const qsm_plan *pl,
                                              const wb_wing_state *s, const wb_wing_state *se,
                                              const qsm_feat_out *o, const int fused,
                                              const int inplane) {
  const wb_model *md = q->model;
  const double cm = q->mean_chord, R = q->length;
  for (int j = 0; j < md->beta_count; j++) qsm_put(o, j, (qsm_triple){0, 0, 0});
  for (int i = 0; i < q->n_bpoints; i++) {
    qsm_be_in e;
    const qsm_bpoint *b = e.b = &q->bpoints[i];
    e.s = s;
    e.se = se;
    e.law = qsm_law_of(md);
    e.inplane = inplane;
    e.rho = q->rho;
    qsm_point_va(s, b->x, b->y, e.v, e.a);
    qsm_point_va(se, b->x, b->y, e.ve, NULL);
    for (int sp = 0; sp < 2; sp++) {
      e.f[sp] = qsm_flow_of(e.v, sp);
      e.fe[sp] = qsm_flow_of(e.ve, sp);
      qsm_cl_basis(e.f[sp].alpha, e.cl[sp]);
      qsm_cl_basis(e.fe[sp].alpha, e.cle[sp]);
    }
    e.k[0] = qsm_wagner_scale(e.a[0], cm);
    e.k[1] = qsm_wagner_scale(e.a[1], R);
    double wx = b->w * b->y, wy = -b->w * b->x; /* density → (φ, mx, my) weights */
    /* the centre of pressure option: −w (x_LE + x̂_cp(α) c) for the terms it moves */
    const int cop = md->cop && !inplane;
    const double wy_cop =
        cop ? -b->w * (b->xm - 0.5 * b->c + qsm_cop_fraction(e.f[0].alpha, NULL) * b->c) : 0.0;
    for (int k = 0; k < pl->nterm; k++) {
      const qsm_term_plan *tp = &pl->term[k];
      if (inplane && !qsm_term_inplane(tp->d)) continue;
      double dens[2] = {0.0, 0.0};
      const int n = be_density(fused, tp, &e, dens);
      const int j0 = tp->j0;
      const double wyk = cop && qsm_term_inplane(tp->d) ? wy_cop : wy;
      for (int j = 0; j < n; j++) {
        o->f[j0 + j] += b->w * dens[j];
        o->mx[j0 + j] += wx * dens[j];
        o->my[j0 + j] += wyk * dens[j];
      }
    }
  }
}

static WB_ALWAYS_INLINE void be_gradients_loop(const wb_qsm *q, const qsm_plan *pl,
                                               const wb_wing_state *s, const wb_wing_state *se,
                                               qsm_gtri *T, const int fused,
                                               const int inplane) {
  const wb_model *md = q->model;
  const double *beta = md->beta;
  const double cm = q->mean_chord, R = q->length;
  for (int t = 0; t < md->term_count; t++)
    for (int n = 0; n < 3; n++) {
      T[t].val[n] = 0.0;
      qsm_g_zero(T[t].g[n]);
    }
  for (int ip = 0; ip < q->n_bpoints; ip++) {
    qsm_be_gin e;
    const qsm_bpoint *bp = e.b = &q->bpoints[ip];
    const double x = bp->x, y = bp->y;
    e.s = s;
    e.se = se;
    e.law = qsm_law_of(md);
    e.inplane = inplane;
    e.rho = q->rho;
    qsm_point_va(s, x, y, e.v, e.a);
    qsm_point_va(se, x, y, e.ve, NULL);
    for (int sp = 0; sp < 2; sp++) {
      e.f[sp] = qsm_flow_of(e.v, sp);
      e.fe[sp] = qsm_flow_of(e.ve, sp);
    }
    for (int sp = 0; sp < 2; sp++) {
      double ds[3], da[3];
      qsm_flow_partials(e.v, sp, &e.f[sp], ds, da);
      qsm_g_zero(e.gs[sp]);
      qsm_g_zero(e.ga[sp]);
      qsm_g_point(e.gs[sp], 1.0, ds, x, y, QSM_G_W, QSM_G_VB);
      qsm_g_point(e.ga[sp], 1.0, da, x, y, QSM_G_W, QSM_G_VB);
      qsm_flow_partials(e.ve, sp, &e.fe[sp], ds, da);
      qsm_g_zero(e.gse[sp]);
      qsm_g_zero(e.gae[sp]);
      qsm_g_point(e.gse[sp], 1.0, ds, x, y, QSM_G_WE, QSM_G_VBE);
      qsm_g_point(e.gae[sp], 1.0, da, x, y, QSM_G_WE, QSM_G_VBE);
      const double L = sp ? R : cm;
      e.k[sp] = qsm_wagner_scale(e.a[sp], L);
      qsm_g_zero(e.gk[sp]);
      qsm_g_accel(e.gk[sp], qsm_wagner_slope(e.a[sp], L), s, x, y, sp);
    }
    const double wts[3] = {bp->w, bp->w * y, -bp->w * x};
    /* the centre of pressure option (be_features_loop) and ∂x̂_cp/∂α */
    const int cop = md->cop && !inplane;
    double dxh = 0.0;
    const double xh = cop ? qsm_cop_fraction(e.f[0].alpha, &dxh) : 0.0;
    const double w_cop = -bp->w * (bp->xm - 0.5 * bp->c + xh * bp->c);
    for (int k = 0; k < pl->nterm; k++) {
      const qsm_term_plan *tp = &pl->term[k];
      if (inplane && !qsm_term_inplane(tp->d)) continue;
      qsm_grad g;
      qsm_g_zero(g);
      double dens;
      if (!be_gradient(fused, tp, &e, beta + tp->j0, &dens, g)) continue;
      qsm_gtri *Tt = &T[tp->t];
      const int moved = cop && qsm_term_inplane(tp->d);
      for (int n = 0; n < 3; n++) {
        const double wn = n == 2 && moved ? w_cop : wts[n];
        Tt->val[n] += wn * dens;
        qsm_g_axpy(Tt->g[n], wn, g);
      }
      if (moved) qsm_g_axpy(Tt->g[2], -bp->w * dens * dxh * bp->c, e.ga[0]);
    }
  }
}

void qsm_be_features(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                     const wb_wing_state *se, const qsm_feat_out *o) {
  if (pl->fused && !pl->any_custom)
    be_features_loop(q, pl, s, se, o, 1, 0);
  else
    be_features_loop(q, pl, s, se, o, 0, 0);
}

/* The in-plane parts take the table: an option, not a shipped list. */
void qsm_be_features_inplane(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                             const wb_wing_state *se, const qsm_feat_out *o) {
  be_features_loop(q, pl, s, se, o, 0, 1);
}

void qsm_be_gradients_inplane(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                              const wb_wing_state *se, qsm_gtri *T) {
  be_gradients_loop(q, pl, s, se, T, 0, 1);
}

void qsm_be_gradients(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                      const wb_wing_state *se, qsm_gtri *T) {
  if (pl->fused && !pl->any_custom)
    be_gradients_loop(q, pl, s, se, T, 1, 0);
  else
    be_gradients_loop(q, pl, s, se, T, 0, 0);
}
