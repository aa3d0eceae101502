/* QSM derivatives with respect to the kinematic parameters (qsm.h), forward
 * mode along the selected parameters ("directions"), the derivative pass
 * over the wing-state table:
 *
 *   pose jet and ∂pose/∂p (wb_kinematics_pose)
 *     → wing-state tangents along all directions at once (the rotation chain
 *       of frames.c on value + nd tangents: the table's, wing_state_table.c)
 *     → per step, the local gradients of F_z and of the hinge moment with
 *       respect to the 18 state scalars the QSM reads (scalar arithmetic,
 *       independent of nd; in the representative mode by adjoints of the
 *       one-point quantities the terms share: the terms' adjoints,
 *       qsm_terms.c, then adj_finish)
 *     → contraction: d(output) = Σ_b gradient_b · d(state scalar b), over
 *       the tangent rows that are not zero in every direction.
 * The per-term rows dterm are the same per term, formed only when asked for
 * (term_rows).
 *
 * Why the local gradient instead of forward mode through the terms: F_z, M_x, M_y are
 * sums over up to 26 terms, each a function of a handful of the 18 state
 * scalars; the gradients cost the same for any nd, and only the three sums
 * need a contraction with the tangents.
 * tests/test_qsm.c checks the gradients against finite differences of wb_qsm_step, and everything
 * against central differences of wb_qsm_eval. */
#include <stdlib.h>
#include <string.h>

#include "qsm/qsm_terms.h"

/* ---- representative mode: the chain from the terms' adjoints ---------------
 *
 * Every term of the representative mode reads a few one-point quantities
 * (speed and α of the flow at its point p̂ at t and t_eq, the in-plane
 * acceleration a_i(p̂)), the dynamic-pressure integrals, its Reynolds factor
 * and some state scalars directly. The sensitivities of the outputs (F_z,
 * M_x, M_y, or one term's part of F_z) to those quantities are summed over
 * the terms with scalar arithmetic (their adjoints, qsm_terms.c) and turned
 * into gradients with respect to the 18 state scalars once (adj_finish):
 * the chain v(p̂) = v_b + ω × p̂ per point instead of per term and output. */

/* g += ∇(Σ_e ψ_e k_e) for the coefficients k_e of the quadratic form q =
 * k0 + k1 x + k2 y + k3 x² + k4 xy + k5 y² of the in-plane dynamic pressure
 * (qsm_eval.c quad_form): through the components a + b x + c y of the
 * in-plane (0) and normal (1) velocity, a0 = v_bx or v_by, b0 = 0 or ω_z,
 * c0 = −ω_z or 0, a1 = v_bz, b1 = −ω_y, c1 = ω_x. */
static void quad_form_adjoint(const wb_wing_state *s, int sp, const double psi[6], double *g) {
  const double *w = s->omega, *vb = s->v_b;
  double a0, b0, c0;
  if (sp)
    a0 = vb[1], b0 = w[2], c0 = 0.0;
  else
    a0 = vb[0], b0 = 0.0, c0 = -w[2];
  const double a1 = vb[2], b1 = -w[1], c1 = w[0];
  /* k0 = a0² + a1², k1 = 2(a0 b0 + a1 b1), k2 = 2(a0 c0 + a1 c1),
   * k3 = b0² + b1², k4 = 2(b0 c0 + b1 c1), k5 = c0² + c1² */
  const double pa = 2.0 * (psi[0] * a0 + psi[1] * b0 + psi[2] * c0);
  const double pb = 2.0 * (psi[1] * a0 + psi[3] * b0 + psi[4] * c0);
  const double pc = 2.0 * (psi[2] * a0 + psi[4] * b0 + psi[5] * c0);
  const double qa = 2.0 * (psi[0] * a1 + psi[1] * b1 + psi[2] * c1);
  const double qb = 2.0 * (psi[1] * a1 + psi[3] * b1 + psi[4] * c1);
  const double qc = 2.0 * (psi[2] * a1 + psi[4] * b1 + psi[5] * c1);
  if (sp) {
    g[QSM_G_VB + 1] += pa;
    g[QSM_G_W + 2] += pb;
  } else {
    g[QSM_G_VB] += pa;
    g[QSM_G_W + 2] -= pc;
  }
  g[QSM_G_VB + 2] += qa;
  g[QSM_G_W + 1] -= qb;
  g[QSM_G_W] += qc;
}

/* ∂f_Re,g/∂v(p̂_g) for every group with a varying factor. */
static void gstep_reynolds(const wb_qsm *q, const qsm_stepvals *sv, qsm_gstep *G) {
  const wb_model *md = q->model;
  const double kre = q->mean_chord / q->nu;
  for (int g = 0; g < md->group_count; g++) {
    G->re_live[g] = 0;
    const qsm_group_desc *gd = &md->groups[g];
    const double *v = sv->pt[gd->point].v;
    const double g1 = md->gamma[2 * g], g2 = md->gamma[2 * g + 1];
    const double re = sv->pt[gd->point].re[gd->re];
    if (g1 == 0.0 || !(re > 0.0)) continue;
    /* df/dRe = f g1 g2 Re^γ2 / Re (exp) or g1 g2 Re^γ2 / Re (linear) */
    const double u = pow(re, g2), dudre = g2 * u / re;
    const double dfdre = gd->factor == QSM_FACTOR_EXP ? sv->fg[g] * g1 * dudre : g1 * dudre;
    double hv[3] = {v[0], v[1], v[2]};
    if (gd->re == QSM_RE_X) hv[1] = 0.0;
    if (gd->re == QSM_RE_Y) hv[0] = 0.0;
    const double nrm = sqrt(hv[0] * hv[0] + hv[1] * hv[1] + hv[2] * hv[2]);
    if (!(nrm > 0.0)) continue;
    for (int c = 0; c < 3; c++) G->dre[g][c] = dfdre * kre * hv[c] / nrm;
    G->re_live[g] = 1;
  }
}

static void gstep_init(const wb_qsm *q, const qsm_plan *pl, const qsm_stepvals *sv,
                       qsm_gstep *G) {
  for (int pt = 0; pt < QSM_PT_COUNT; pt++) {
    const unsigned need = pl->point[pt];
    const qsm_pointval *P = &sv->pt[pt];
    const int sp = pt >= QSM_PT_TC_SP;
    if (need & QSM_NEED_FLOW) qsm_flow_partials(P->v, sp, &P->f, G->ds[pt], G->da[pt]);
    if (need & QSM_NEED_EQ) qsm_flow_partials(P->ve, sp, &P->fe, G->dse[pt], G->dae[pt]);
  }
  gstep_reynolds(q, sv, G);
}

/* The state-scalar gradients of the first nout outputs from the adjoints:
 * out[n] = A->g[n] + the chain through v(p̂), v(p̂) at t_eq, a_i(p̂) and
 * the integrals. */
static void adj_finish(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                       const qsm_gstep *G, const qsm_adj *A, int nout, double *const *out) {
  const wb_model *md = q->model;
  for (int n = 0; n < nout; n++) memcpy(out[n], A->g[n], sizeof(qsm_grad));
  /* ∂out/∂v(p̂) through the Reynolds factors */
  double hre[QSM_PT_COUNT][QSM_ADJ_OUT][3];
  int any_re = 0;
  for (int gr = 0; gr < md->group_count; gr++) any_re |= G->re_live[gr];
  if (any_re) {
    memset(hre, 0, sizeof hre);
    for (int gr = 0; gr < md->group_count; gr++)
      if (G->re_live[gr])
        for (int n = 0; n < nout; n++)
          for (int c = 0; c < 3; c++)
            hre[pl->group_point[gr]][n][c] += A->re[gr][n] * G->dre[gr][c];
  }
  for (int pt = 0; pt < QSM_PT_COUNT; pt++) {
    const unsigned need = pl->point[pt];
    if (!need) continue;
    const double *p = wb_qsm_point_of(&q->points, (qsm_point)pt);
    const int sp = pt >= QSM_PT_TC_SP;
    for (int n = 0; n < nout; n++) {
      /* nothing to chain (one term's adjoints, terms with β = 0) */
      if (!any_re && A->speed[pt][n] == 0.0 && A->alpha[pt][n] == 0.0 &&
          A->speed_e[pt][n] == 0.0 && A->alpha_e[pt][n] == 0.0 && A->acc[pt][n] == 0.0)
        continue;
      double *g = out[n];
      double hv[3] = {0.0, 0.0, 0.0};
      if (any_re)
        for (int c = 0; c < 3; c++) hv[c] = hre[pt][n][c];
      if (need & QSM_NEED_FLOW)
        for (int c = 0; c < 3; c++)
          hv[c] += A->speed[pt][n] * G->ds[pt][c] + A->alpha[pt][n] * G->da[pt][c];
      qsm_g_point(g, 1.0, hv, p[0], p[1], QSM_G_W, QSM_G_VB);
      if (need & QSM_NEED_EQ) {
        double he[3];
        for (int c = 0; c < 3; c++)
          he[c] = A->speed_e[pt][n] * G->dse[pt][c] + A->alpha_e[pt][n] * G->dae[pt][c];
        qsm_g_point(g, 1.0, he, p[0], p[1], QSM_G_WE, QSM_G_VBE);
      }
      if (need & QSM_NEED_ACC) qsm_g_accel(g, A->acc[pt][n], s, p[0], p[1], sp);
    }
  }
  /* T_n = C (I0, Iy, −Ix)_n, I_n = Σ_e k_e W[n][e] over the part's k_e:
   * bd k0, cp k1, k2, fl k3..k5 */
  static const int imap[QSM_ADJ_OUT] = {0, 2, 1};
  static const double isg[QSM_ADJ_OUT] = {1.0, 1.0, -1.0};
  double W[3][6];
  qsm_quad_weights(&q->mom, W);
  for (int sp = 0; sp < 2; sp++) {
    const double *c = A->quad[sp], all = c[QSM_PART_ALL];
    if (!pl->quad[sp] ||
        (all == 0.0 && c[QSM_PART_BD] == 0.0 && c[QSM_PART_CP] == 0.0 && c[QSM_PART_FL] == 0.0))
      continue;
    const double kap[6] = {all + c[QSM_PART_BD], all + c[QSM_PART_CP], all + c[QSM_PART_CP],
                           all + c[QSM_PART_FL], all + c[QSM_PART_FL], all + c[QSM_PART_FL]};
    for (int n = 0; n < nout; n++) {
      double psi[6];
      for (int e = 0; e < 6; e++) psi[e] = isg[n] * kap[e] * W[imap[n]][e];
      quad_form_adjoint(s, sp, psi, out[n]);
    }
  }
  /* the centre of pressure option: the moved terms' M_y arm is ∬ (x_LE +
   * x̂_cp c) q dA, not the ∬ x q dA chained above (qsm_terms.c cop_adjoint) */
  if (nout > 2 && md->cop) {
    const double *c0 = A->cop[0], *c1 = A->cop[1];
    const double k0[6] = {c0[0] + c0[1], c0[0] + c0[2], c0[0] + c0[2],
                          c0[0] + c0[3], c0[0] + c0[3], c0[0] + c0[3]};
    const double k1[6] = {c1[0] + c1[1], c1[0] + c1[2], c1[0] + c1[2],
                          c1[0] + c1[3], c1[0] + c1[3], c1[0] + c1[3]};
    double psi[6];
    for (int e = 0; e < 6; e++)
      psi[e] = k0[e] * (W[1][e] - q->mom.cop_le[e]) - k1[e] * q->mom.cop_c[e];
    quad_form_adjoint(s, 0, psi, out[2]);
  }
}

/* The local gradients of the in-plane force F_x (gFx) and of its moment
 * M_z = −∬ y dF_x (gMz) (model option inplane): the in-plane parts of the
 * terms with one (qsm_term_inplane), through the same adjoints (their
 * outputs ∬ dF_x and ∬ y dF_x) or blade-element gradients as F_z. */
static void inplane_gradient(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                             const wb_wing_state *s_eq, const qsm_stepvals *sv,
                             const qsm_gstep *G, double *gFx, double *gMz) {
  const wb_model *md = q->model;
  qsm_grad gY;
  if (q->mode == WB_QSM_REPRESENTATIVE) {
    const qsm_rep_in c = {&q->mom, sv,    s, s_eq, q->rho, pl->xc, pl->yc,
                          {q->mean_chord, q->length}, qsm_law_of(md), 1, md->cop};
    qsm_adj A;
    memset(&A, 0, sizeof A);
    for (int k = 0; k < pl->nterm; k++) {
      const qsm_term_plan *tp = &pl->term[k];
      if (qsm_term_inplane(tp->d)) tp->ops->adjoint(&c, tp, md->beta + tp->j0, G, &A, 2);
    }
    double *const out[2] = {gFx, gY};
    adj_finish(q, pl, s, G, &A, 2, out);
  } else {
    qsm_g_zero(gFx);
    qsm_g_zero(gY);
    qsm_gtri T[QSM_MAX_TERMS];
    qsm_be_gradients_inplane(q, pl, s, s_eq, T);
    for (int k = 0; k < pl->nterm; k++) {
      const qsm_term_plan *tp = &pl->term[k];
      if (!qsm_term_inplane(tp->d)) continue;
      const qsm_gtri *Tt = &T[tp->t];
      const double f = sv->fg[tp->fg];
      qsm_g_axpy(gFx, f, Tt->g[0]);
      qsm_g_axpy(gY, f, Tt->g[1]);
      if (tp->group >= 0 && G->re_live[tp->group]) {
        const double *p = wb_qsm_point_of(&q->points, md->groups[tp->group].point);
        qsm_grad gfg;
        qsm_g_zero(gfg);
        qsm_g_point(gfg, 1.0, G->dre[tp->group], p[0], p[1], QSM_G_W, QSM_G_VB);
        qsm_g_axpy(gFx, Tt->val[0], gfg);
        qsm_g_axpy(gY, Tt->val[1], gfg);
      }
    }
  }
  for (int b = 0; b < QSM_G_N; b++) gMz[b] = -gY[b];
}

/* The potential-flow added mass's in-plane part (model option am_pf,
 * qsm_am.c): gFx and gMz gain its F_x and M_z gradients, gFy receives its
 * F_y gradient. */
static void am_inplane_gradient(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                                const qsm_stepvals *sv, double *gFx, double *gFy,
                                double *gMz) {
  qsm_gstep G;
  gstep_reynolds(q, sv, &G);
  double g[3][QSM_G_N];
  qsm_am_inplane_gradient(q, pl, s, sv, &G, g);
  qsm_g_axpy(gFx, 1.0, g[0]);
  memcpy(gFy, g[1], sizeof(qsm_grad));
  qsm_g_axpy(gMz, 1.0, g[2]);
}

/* Local gradients of one step from its shared values (wb_qsm_step_values
 * with plan pl): of F_z (gF), M_x and M_y (gM), with the in-plane force
 * (gFx not NULL) of F_x and M_z (gFx, gMz), and, when per_term, of each
 * term's part of F_z (the rows of gterm, wb_qsm_step_gradient); otherwise
 * gterm (term_count rows) is scratch. */
static void step_gradient_planned(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                                  const wb_wing_state *s_eq, const qsm_stepvals *sv,
                                  int per_term, double *gterm, double *gF, double *gM,
                                  double *gFx, double *gMz) {
  const wb_model *md = q->model;
  memset(gF, 0, sizeof(qsm_grad));
  memset(gM, 0, 2 * sizeof(qsm_grad));
  if (per_term) memset(gterm, 0, sizeof(qsm_grad) * (size_t)md->term_count);
  qsm_gstep G;
  if (q->mode == WB_QSM_REPRESENTATIVE) {
    const qsm_rep_in c = {&q->mom, sv,    s, s_eq, q->rho, pl->xc, pl->yc,
                          {q->mean_chord, q->length}, qsm_law_of(md), 0, md->cop};
    gstep_init(q, pl, sv, &G);
    qsm_adj A;
    memset(&A, 0, sizeof A);
    qsm_terms_adjoint(pl, &c, md->beta, &G, &A);
    double *const out[QSM_ADJ_OUT] = {gF, gM, gM + QSM_G_N};
    adj_finish(q, pl, s, &G, &A, QSM_ADJ_OUT, out);
    for (int k = 0; per_term && k < pl->nterm; k++) {
      memset(&A, 0, sizeof A);
      qsm_term_adjoint(pl, &c, &pl->term[k], md->beta + pl->term[k].j0, &G, &A, 1);
      double *const row = gterm + (size_t)pl->term[k].t * QSM_G_N;
      adj_finish(q, pl, s, &G, &A, 1, &row);
    }
  } else {
    /* blade elements: every term's (F_z, M_x, M_y) gradient, then the sums */
    gstep_reynolds(q, sv, &G);
    qsm_grad gfg[QSM_MAX_GROUPS];
    for (int g = 0; g < md->group_count; g++)
      if (G.re_live[g]) {
        const double *p = wb_qsm_point_of(&q->points, md->groups[g].point);
        qsm_g_zero(gfg[g]);
        qsm_g_point(gfg[g], 1.0, G.dre[g], p[0], p[1], QSM_G_W, QSM_G_VB);
      }
    qsm_gtri T[QSM_MAX_TERMS];
    qsm_be_gradients(q, pl, s, s_eq, T);
    for (int k = 0; k < pl->nterm; k++) {
      const qsm_term_plan *tp = &pl->term[k];
      if (!tp->ops->be_gradient) continue; /* one-point constant (b0) */
      const qsm_gtri *Tt = &T[tp->t];
      const double f = sv->fg[tp->fg];
      qsm_grad gt;
      for (int b = 0; b < QSM_G_N; b++) {
        gt[b] = f * Tt->g[0][b];
        gM[b] += f * Tt->g[1][b];
        gM[QSM_G_N + b] += f * Tt->g[2][b];
      }
      if (tp->group >= 0 && G.re_live[tp->group]) {
        qsm_g_axpy(gt, Tt->val[0], gfg[tp->group]);
        qsm_g_axpy(gM, Tt->val[1], gfg[tp->group]);
        qsm_g_axpy(gM + QSM_G_N, Tt->val[2], gfg[tp->group]);
      }
      for (int b = 0; b < QSM_G_N; b++) gF[b] += gt[b];
      if (per_term) memcpy(gterm + (size_t)tp->t * QSM_G_N, gt, sizeof gt);
    }
  }
  if (md->am_pf) qsm_am_munk_gradient(q, pl, s, sv, &G, gM);
  if (gFx && md->inplane) {
    inplane_gradient(q, pl, s, s_eq, sv, &G, gFx, gMz);
  } else if (gFx) {
    qsm_g_zero(gFx);
    qsm_g_zero(gMz);
  }
  if (md->extra_count) {
    wb_qsm_extra_gradient(q, s, s_eq, gterm, gM);
    for (int k = 0; k < md->extra_count; k++) {
      const int t = md->extra_first + k;
      if (md->enabled[t]) qsm_g_axpy(gF, 1.0, gterm + (size_t)t * QSM_G_N);
    }
  }
}

void wb_qsm_step_gradient(const wb_qsm *q, const wb_wing_state *s,
                          const wb_wing_state *s_eq, double *gterm, double *gM) {
  qsm_plan pl;
  qsm_stepvals sv;
  qsm_grad gF;
  wb_qsm_plan_init(q, &pl);
  wb_qsm_step_values(q, &pl, s, s_eq, &sv);
  step_gradient_planned(q, &pl, s, s_eq, &sv, 1, gterm, gF, gM, NULL, NULL);
}

void wb_qsm_step_gradient_inplane(const wb_qsm *q, const wb_wing_state *s,
                                  const wb_wing_state *s_eq, double *gFx, double *gMz) {
  qsm_plan pl;
  qsm_stepvals sv;
  qsm_grad gF;
  double gM[2 * QSM_G_N], gterm[QSM_MAX_TERMS * QSM_G_N];
  wb_qsm_plan_init(q, &pl);
  wb_qsm_step_values(q, &pl, s, s_eq, &sv);
  qsm_g_zero(gFx);
  qsm_g_zero(gMz);
  if (q->model->inplane || q->model->am_pf)
    step_gradient_planned(q, &pl, s, s_eq, &sv, 0, gterm, gF, gM, gFx, gMz);
  if (q->model->am_pf) {
    qsm_grad gFy;
    am_inplane_gradient(q, &pl, s, &sv, gFx, gFy, gMz);
  }
}

/* ---- contraction with the state tangents, per step ---------------------------- */

/* y = Σ_b g_b x_b over the rows x_b (nd values each; NULL: zero) where
 * g_b ≠ 0. */
static void contract(double *restrict y, const double *g, const double *const *rows, int nd) {
  memset(y, 0, sizeof(double) * (size_t)nd);
  for (int b = 0; b < QSM_G_N; b++) {
    const double gb = g[b];
    if (gb == 0.0 || !rows[b]) continue;
    const double *restrict x = rows[b];
    for (int j = 0; j < nd; j++) y[j] += gb * x[j];
  }
}

/* contract for F_z, M_x and M_y at once (each row read once). */
static void contract3(double *restrict yF, double *restrict yX, double *restrict yY,
                      const double *gF, const double *gX, const double *gY,
                      const double *const *rows, int nd) {
  memset(yF, 0, sizeof(double) * (size_t)nd);
  memset(yX, 0, sizeof(double) * (size_t)nd);
  memset(yY, 0, sizeof(double) * (size_t)nd);
  for (int b = 0; b < QSM_G_N; b++) {
    const double f = gF[b], x = gX[b], y = gY[b];
    if ((f == 0.0 && x == 0.0 && y == 0.0) || !rows[b]) continue;
    const double *restrict r = rows[b];
    for (int j = 0; j < nd; j++) {
      yF[j] += f * r[j];
      yX[j] += x * r[j];
      yY[j] += y * r[j];
    }
  }
}

/* The 18 tangent rows of step i's local-gradient scalars (QSM_G_*), NULL
 * where zero in every direction; the t_eq rows are step ieq's ω and v_b
 * when the table is shifted. */
static void step_rows(const struct wb_wing_state_table *b, int i, int ieq, size_t n,
                      const double *rows[QSM_G_N]) {
  const size_t st = (size_t)QSM_TS_N * n;
  const double *ts = b->dstate + st * (size_t)i;
  const double *te = b->shift ? b->dstate + st * (size_t)ieq : ts;
  const unsigned lt = b->tlive[i], le = b->shift ? b->tlive[ieq] : lt;
  const int ew = b->shift ? QSM_TS_W : QSM_TS_WE, ev = b->shift ? QSM_TS_VB : QSM_TS_VBE;
  static const int slot[4] = {QSM_TS_W, QSM_TS_PSI, QSM_TS_VB, QSM_TS_AB};
  for (int k = 0; k < 4; k++)
    for (int c = 0; c < 3; c++)
      rows[3 * k + c] = lt & QSM_TS_LIVE(slot[k]) ? ts + (size_t)(slot[k] + c) * n : NULL;
  for (int c = 0; c < 3; c++) {
    rows[QSM_G_WE + c] = le & QSM_TS_LIVE(ew) ? te + (size_t)(ew + c) * n : NULL;
    rows[QSM_G_VBE + c] = le & QSM_TS_LIVE(ev) ? te + (size_t)(ev + c) * n : NULL;
  }
}

static void deriv_outputs(wb_qsm *q, qsm_dsel *d, wb_side side, int i, int ieq,
                          const wb_wing_state *s, const wb_wing_state *se,
                          const qsm_plan *pl, const qsm_stepvals *sv) {
  qsm_wing_buf *b = &q->wing_buf[side];
  const struct wb_wing_state_table *W = &q->table.wing[side];
  const int nd = d->tan.nd;
  const size_t n = (size_t)nd;
  const double *ts = W->dstate + (size_t)QSM_TS_N * n * (size_t)i, *hw = &W->hw[3 * i];
  double gM[2 * QSM_G_N], gF[QSM_G_N], gFx[QSM_G_N], gMz[QSM_G_N], gFy[QSM_G_N];
  const int am_pf = q->model->am_pf, inplane = q->model->inplane || am_pf;
  /* the summed gradients only: the per-term rows dterm are formed when
   * asked for (term_rows) */
  step_gradient_planned(q, pl, s, se, sv, 0, d->gterm, gF, gM, inplane ? gFx : NULL, gMz);
  if (am_pf) am_inplane_gradient(q, pl, s, sv, gFx, gFy, gMz);
  const double *rows[QSM_G_N];
  step_rows(W, i, ieq, n, rows);
  double *restrict dFz = b->dFz + (size_t)i * n;
  double *restrict dM = b->dM + 3 * (size_t)i * n;
  double *restrict dMx = dM, *restrict dMy = dM + n;
  contract3(dFz, dMx, dMy, gF, gM, gM + QSM_G_N, rows, nd);
  if (inplane) {
    double *restrict dFx = b->dFx + (size_t)i * n;
    contract(dFx, gFx, rows, nd);
    contract(dM + 2 * n, gMz, rows, nd);
    if (am_pf) contract(b->dFy + (size_t)i * n, gFy, rows, nd);
  } else {
    memset(dM + 2 * n, 0, sizeof(double) * n);
  }

  const double Fz = b->Fz[i], Mx = b->M[3 * i], My = b->M[3 * i + 1], P = b->P[i];
  const double *w = s->omega, *vb = s->v_b, *R = s->R;
  const double *restrict dvbz = ts + (QSM_TS_VB + 2) * n, *restrict dwx = ts + QSM_TS_W * n,
                         *restrict dwy = ts + (QSM_TS_W + 1) * n;
  double *restrict dP = b->dP + (size_t)i * n;
  /* P = −(F_z v_bz + M_x ω_x + M_y ω_y) */
  for (int j = 0; j < nd; j++)
    dP[j] = -(dFz[j] * vb[2] + Fz * dvbz[j] + dMx[j] * w[0] + Mx * dwx[j] + dMy[j] * w[1] +
              My * dwy[j]);
  /* the in-plane force: F_w = (F_x, 0, F_z), M_w = (M_x, M_y, M_z) */
  const double Fx = inplane ? b->Fx[i] : 0.0, Mz = b->M[3 * i + 2];
  const double *restrict dFx = inplane ? b->dFx + (size_t)i * n : NULL,
                         *restrict dMz = dM + 2 * n;
  if (inplane) {
    const double *restrict dvbx = ts + QSM_TS_VB * n, *restrict dwz = ts + (QSM_TS_W + 2) * n;
    for (int j = 0; j < nd; j++)
      dP[j] -= dFx[j] * vb[0] + Fx * dvbx[j] + dMz[j] * w[2] + Mz * dwz[j];
  }
  /* the added mass's spanwise in-plane force F_y (model option am_pf) */
  const double Fy = am_pf ? b->Fy[i] : 0.0;
  const double *restrict dFy = am_pf ? b->dFy + (size_t)i * n : NULL;
  if (am_pf) {
    const double *restrict dvby = ts + (QSM_TS_VB + 1) * n;
    for (int j = 0; j < nd; j++) dP[j] -= dFy[j] * vb[1] + Fy * dvby[j];
  }

  /* F_g = R (0, 0, F_z): dF_g = R (δ × F_w + dF_w) */
  const double *restrict d0 = ts + QSM_TS_DELTA * n, *restrict d1 = d0 + n, *restrict d2 = d1 + n;
  const double ms = side == WB_LEFT ? -1.0 : 1.0;
  double *restrict dF = b->dF + 3 * (size_t)i * n;
  for (int c = 0; c < 3; c++) {
    const double r0 = R[3 * c] * Fz, r1 = R[3 * c + 1] * Fz, r2 = R[3 * c + 2];
    const double sg = c == 1 ? ms : 1.0;
    double *restrict o = dF + (size_t)c * n;
    for (int j = 0; j < nd; j++) o[j] = sg * (r0 * d1[j] - r1 * d0[j] + r2 * dFz[j]);
    /* + R (δ × (F_x, 0, 0) + (dF_x, 0, 0)), δ × (F_x, 0, 0) = (0, δ_z F_x, −δ_y F_x) */
    for (int j = 0; inplane && j < nd; j++)
      o[j] += sg * (R[3 * c] * dFx[j] + (R[3 * c + 1] * d2[j] - R[3 * c + 2] * d1[j]) * Fx);
    /* + R (δ × (0, F_y, 0) + (0, dF_y, 0)), δ × (0, F_y, 0) = (−δ_z F_y, 0, δ_x F_y) */
    for (int j = 0; am_pf && j < nd; j++)
      o[j] += sg * (R[3 * c + 1] * dFy[j] + (R[3 * c + 2] * d0[j] - R[3 * c] * d2[j]) * Fy);
  }
  /* inertial power ω · I ψ */
  double *restrict dPin = b->dPin + (size_t)i * n;
  const wb_wing_mass *mass = wb_wing_mass_of(q->wing);
  double Pin = b->P_inertial[i];
  if (mass && mass->mass > 0.0) {
    double Ipsi[3], Itw[3];
    const double *I = mass->inertia;
    wb_matvec3(I, s->psi, Ipsi);
    for (int c = 0; c < 3; c++) Itw[c] = I[c] * w[0] + I[3 + c] * w[1] + I[6 + c] * w[2];
    const double g[QSM_G_N] = {Ipsi[0], Ipsi[1], Ipsi[2], Itw[0], Itw[1], Itw[2]};
    contract(dPin, g, rows, nd);
  } else {
    memset(dPin, 0, sizeof(double) * n);
  }

  /* summary sums (qsm.h wb_qsm_figure order) */
  double *acc = d->acc;
  double *restrict aL = acc + WB_QSM_FIG_LIFT * n, *restrict aT = acc + WB_QSM_FIG_THRUST * n,
                   *restrict aS = acc + WB_QSM_FIG_SIDE * n;
  for (int j = 0; j < nd; j++) {
    aL[j] += dF[2 * n + j];
    aT[j] -= dF[j];
    aS[j] += dF[n + j];
  }
  /* moment about the centre of mass: R (M_w + h_w × F_w), x = M_w + h_w ×
   * F_w = (M_x + h_y F_z, M_y − h_x F_z, 0), d(R x) = R (δ × x + dx) */
  const double x0 = Mx + hw[1] * Fz, x1 = My - hw[0] * Fz;
  const double *restrict dh0 = ts + QSM_TS_HW * n, *restrict dh1 = dh0 + n;
  double *restrict aM[3] = {acc + WB_QSM_FIG_MOMENT_X * n, acc + WB_QSM_FIG_MOMENT_Y * n,
                            acc + WB_QSM_FIG_MOMENT_Z * n};
  const double pm[3] = {ms, 1.0, ms}; /* mirror of a pseudovector for the left wing */
  for (int j = 0; j < nd; j++) {
    const double dx0 = dMx[j] + dh1[j] * Fz + hw[1] * dFz[j];
    const double dx1 = dMy[j] - dh0[j] * Fz - hw[0] * dFz[j];
    const double e0 = dx0 - d2[j] * x1, e1 = dx1 + d2[j] * x0, e2 = d0[j] * x1 - d1[j] * x0;
    for (int c = 0; c < 3; c++)
      aM[c][j] += pm[c] * (R[3 * c] * e0 + R[3 * c + 1] * e1 + R[3 * c + 2] * e2);
  }
  /* the in-plane force adds Δx = (0, h_z F_x, M_z − h_y F_x) to x */
  if (inplane) {
    const double *restrict dh2 = dh1 + n;
    const double y1 = hw[2] * Fx, y2 = Mz - hw[1] * Fx;
    for (int j = 0; j < nd; j++) {
      const double dy1 = dh2[j] * Fx + hw[2] * dFx[j];
      const double dy2 = dMz[j] - dh1[j] * Fx - hw[1] * dFx[j];
      const double e0 = d1[j] * y2 - d2[j] * y1, e1 = dy1 - d0[j] * y2, e2 = dy2 + d0[j] * y1;
      for (int c = 0; c < 3; c++)
        aM[c][j] += pm[c] * (R[3 * c] * e0 + R[3 * c + 1] * e1 + R[3 * c + 2] * e2);
    }
  }
  /* F_y adds Δx = h_w × (0, F_y, 0) = (−h_z F_y, 0, h_x F_y) */
  if (am_pf) {
    const double *restrict dh2 = dh1 + n;
    const double y0 = -hw[2] * Fy, y2 = hw[0] * Fy;
    for (int j = 0; j < nd; j++) {
      const double dy0 = -(dh2[j] * Fy + hw[2] * dFy[j]);
      const double dy2 = dh0[j] * Fy + hw[0] * dFy[j];
      const double e0 = dy0 + d1[j] * y2, e1 = d2[j] * y0 - d0[j] * y2, e2 = dy2 - d1[j] * y0;
      for (int c = 0; c < 3; c++)
        aM[c][j] += pm[c] * (R[3 * c] * e0 + R[3 * c + 1] * e1 + R[3 * c + 2] * e2);
    }
  }
  double *restrict aP = acc + WB_QSM_FIG_POWER * n, *restrict aPp = acc + WB_QSM_FIG_POWER_POSITIVE * n,
                   *restrict aPi = acc + WB_QSM_FIG_INERTIAL_POWER * n;
  for (int j = 0; j < nd; j++) aP[j] += dP[j];
  /* one-sided at zero crossings: the steps with P > 0 (qsm.h) */
  if (P > 0.0)
    for (int j = 0; j < nd; j++) aPp[j] += dP[j];
  if (Pin > 0.0)
    for (int j = 0; j < nd; j++) aPi[j] += dPin[j];
}

/* The left wing's derivative outputs as the right wing's mirror image, and
 * the summary sums of both wings from the right wing's (the table's state
 * tangents are mirrored by wst_build). */
static void deriv_mirror_left(wb_qsm *q, qsm_dsel *d, int steps) {
  const qsm_wing_buf *r = &q->wing_buf[WB_RIGHT];
  qsm_wing_buf *l = &q->wing_buf[WB_LEFT];
  const size_t n = (size_t)d->tan.nd, ns = (size_t)steps;
  memcpy(l->dFz, r->dFz, sizeof(double) * ns * n);
  /* dF: per step the rows x, y, z of nd values; y negated */
  for (size_t i = 0; i < ns; i++)
    for (size_t c = 0; c < 3; c++) {
      const double *src = r->dF + (3 * i + c) * n;
      double *dst = l->dF + (3 * i + c) * n;
      for (size_t j = 0; j < n; j++) dst[j] = c == 1 ? -src[j] : src[j];
    }
  memcpy(l->dM, r->dM, sizeof(double) * 3 * ns * n);
  memcpy(l->dP, r->dP, sizeof(double) * ns * n);
  memcpy(l->dPin, r->dPin, sizeof(double) * ns * n);
  /* summary sums (qsm.h wb_qsm_figure order): the left wing adds the
   * mirror image, F (x, −y, z) and M (−x, y, −z) */
  static const double both[WB_QSM_FIGURE_COUNT] = {
      [WB_QSM_FIG_LIFT] = 2,  [WB_QSM_FIG_THRUST] = 2,         [WB_QSM_FIG_SIDE] = 0,
      [WB_QSM_FIG_MOMENT_X] = 0, [WB_QSM_FIG_MOMENT_Y] = 2,    [WB_QSM_FIG_MOMENT_Z] = 0,
      [WB_QSM_FIG_POWER] = 2, [WB_QSM_FIG_POWER_POSITIVE] = 2, [WB_QSM_FIG_INERTIAL_POWER] = 2};
  for (int f = 0; f < WB_QSM_FIGURE_COUNT; f++)
    for (size_t j = 0; j < n; j++) d->acc[(size_t)f * n + j] *= both[f];
}

void wb_qsm_deriv_pass(wb_qsm *q, qsm_dsel *d, const qsm_plan *pl, int steps) {
  const int mirror = q->table.wing[WB_RIGHT].mirrored;
  for (int side = 0; side < (mirror ? 1 : 2); side++) {
    const struct wb_wing_state_table *W = &q->table.wing[side];
    for (int i = 0; i < steps; i++) {
      const int ieq = qsm_eq_step(i, steps);
      const wb_wing_state *s = &W->state[i], *se = wst_state_eq(W, i, ieq);
      qsm_stepvals sv;
      wb_qsm_step_shared(q, pl, s, W->pv + (size_t)QSM_PT_COUNT * (size_t)i, &sv);
      deriv_outputs(q, d, (wb_side)side, i, ieq, s, se, pl, &sv);
    }
  }
  if (mirror) deriv_mirror_left(q, d, steps);
}

/* ---- workspace, driver, access ---------------------------------------------- */

/* q->dwork: the selected pose directions of each wing (2 × WB_POSE_N
 * rows), the chain scratch and the summary sums, rows of nd ≤ max_params
 * values, then one step's gradients gterm (QSM_MAX_TERMS × QSM_G_N) after
 * max_params-long rows. */
enum { DWORK_ROWS = 2 * WB_POSE_N + QSM_CHAIN_SCRATCH + WB_QSM_FIGURE_COUNT };

static double *gterm_scratch(const wb_qsm *q) {
  return q->dwork + (size_t)DWORK_ROWS * (size_t)q->max_params;
}

static wb_status reserve(wb_qsm *q, int nd, int np_full, wb_context *ctx) {
  if (nd > q->max_params) {
    const size_t n = (size_t)q->max_steps * (size_t)nd;
    const size_t nt = (size_t)q->model->term_count;
    double *dw = malloc(sizeof(double) *
                        ((size_t)DWORK_ROWS * (size_t)nd + (size_t)QSM_MAX_TERMS * QSM_G_N));
    int *ip = malloc(sizeof(int) * (size_t)nd);
    double *buf[2];
    for (int k = 0; k < 2; k++) buf[k] = malloc(sizeof(double) * n * (11 + nt));
    if (!dw || !ip || !buf[0] || !buf[1] || !wst_reserve_tangents(&q->table, nd)) {
      free(dw);
      free(ip);
      for (int k = 0; k < 2; k++) free(buf[k]);
      return wb_fail(ctx, WB_ERR_NOMEM, "wb_qsm: out of memory for %d derivative directions",
                     nd);
    }
    free(q->dwork);
    free(q->dparams);
    q->dwork = dw;
    q->dparams = ip;
    for (int k = 0; k < 2; k++) {
      qsm_wing_buf *b = &q->wing_buf[k];
      free(b->dFz);
      b->dFz = buf[k];
      b->dF = b->dFz + n;
      b->dM = b->dF + 3 * n;
      b->dP = b->dM + 3 * n;
      b->dPin = b->dP + n;
      b->dterm = b->dPin + n;
      b->dFx = b->dterm + nt * n;
      b->dFy = b->dFx + n;
    }
    q->max_params = nd;
    q->nd = 0;
  }
  if (np_full > q->np_full_cap) {
    double *p = malloc(sizeof(double) * 3 * (size_t)np_full);
    if (!p) return wb_fail(ctx, WB_ERR_NOMEM, "wb_qsm: out of memory");
    free(q->pose_work);
    q->pose_work = p;
    q->np_full_cap = np_full;
  }
  return WB_OK;
}

wb_status wb_qsm_reserve_params(wb_qsm *q, int max_params, wb_context *ctx) {
  if (!q) return wb_fail(ctx, WB_ERR_NULL, "wb_qsm_reserve_params: NULL evaluator");
  if (max_params < 0)
    return wb_fail(ctx, WB_ERR_DOMAIN, "wb_qsm_reserve_params: max_params %d < 0", max_params);
  return reserve(q, max_params, max_params, ctx);
}

#ifdef WB_QSM_TEST_HOOKS
/* The test hook of qsm_impl.h, in wingbeat_internal only. */
static const wb_qsm *fault_q;
static double fault_value;

void wb_qsm_test_set_fault(const wb_qsm *q, double fault) {
  fault_q = fault != 0.0 ? q : NULL;
  fault_value = fault;
}
#endif

wb_status wb_qsm_eval_derivatives(wb_qsm *q, const wb_kinematics *k,
                                  const double hinge[3], double t0, int steps,
                                  const int *params, int nparams,
                                  wb_qsm_summary *summary, double *dsummary,
                                  wb_context *ctx) {
  if (!q || !k)
    return wb_fail(ctx, WB_ERR_NULL, "wb_qsm_eval_derivatives: NULL evaluator or kinematics");
  const int np_full = wb_kinematics_param_count(k);
  const int nd = params ? nparams : np_full;
  if (nd < 1)
    return wb_fail(ctx, WB_ERR_DOMAIN, "wb_qsm_eval_derivatives: %d parameters", nd);
  if (params)
    for (int j = 0; j < nd; j++)
      if (params[j] < 0 || params[j] >= np_full)
        return wb_fail(ctx, WB_ERR_DOMAIN,
                       "wb_qsm_eval_derivatives: parameter index %d outside 0..%d", params[j],
                       np_full - 1);
  wb_status st = reserve(q, nd, np_full, ctx);
  if (st != WB_OK) return st;
  if (!params) {
    for (int j = 0; j < nd; j++) q->dparams[j] = j;
    params = q->dparams;
  }
  const size_t n = (size_t)nd;
  qsm_dsel d;
  wst_tangents *tn = &d.tan;
  tn->params = params;
  tn->nd = nd;
  tn->np_full = np_full;
  tn->jf = wb_kinematics_param_index(k, "frequency");
  tn->t0 = t0;
  tn->f = wb_kinematics_frequency(k);
  tn->hinge = hinge;
  tn->work = q->pose_work;
  tn->dpose[0] = q->dwork;
  tn->dpose[1] = tn->dpose[0] + WB_POSE_N * n;
  tn->scratch = tn->dpose[1] + WB_POSE_N * n;
  d.acc = tn->scratch + QSM_CHAIN_SCRATCH * n;
  d.gterm = gterm_scratch(q);
  memset(d.acc, 0, sizeof(double) * WB_QSM_FIGURE_COUNT * n);
  const wst_source src = wst_source_kinematics(k, t0);
  qsm_plan plan;
  st = wb_qsm_eval_core(q, &src, hinge, steps, summary, &d.tan, &plan, ctx);
  if (st != WB_OK) return st;
  wb_qsm_deriv_pass(q, &d, &plan, steps);
  q->nd = nd;
  const wb_model *md = q->model;
  memcpy(q->d_beta, md->beta, sizeof q->d_beta);
  memcpy(q->d_gamma, md->gamma, sizeof q->d_gamma);
  memcpy(q->d_enabled, md->enabled, sizeof q->d_enabled);
  q->d_mode = q->mode;
  for (int side = 0; side < 2; side++) {
    qsm_wing_buf *b = &q->wing_buf[side];
    b->dout = (wb_qsm_wing_derivatives){nd, b->dFz, b->dF, b->dM, b->dP, b->dterm, b->dPin};
    b->dterm_ready = 0;
  }
#ifdef WB_QSM_TEST_HOOKS
  if (q == fault_q) q->wing_buf[WB_RIGHT].dFz[0] += fault_value;
#endif
  if (dsummary)
    for (int f = 0; f < WB_QSM_FIGURE_COUNT; f++)
      for (int j = 0; j < nd; j++) dsummary[(size_t)f * n + j] = d.acc[(size_t)f * n + j] / steps;
  return WB_OK;
}

/* The per-term rows dterm of one wing (qsm.h): every step's local
 * gradients again, from the stored states and tangents, with the
 * coefficients, switches and mode of the evaluation (put back for the
 * duration if they were changed since), each term's contracted with the
 * tangents. */
static void term_rows(wb_qsm *q, wb_side side) {
  wb_model *md = q->model;
  qsm_wing_buf *b = &q->wing_buf[side];
  const struct wb_wing_state_table *W = &q->table.wing[side];
  const int nd = q->nd, nt = md->term_count, steps = b->steps;
  const size_t n = (size_t)nd;
  double beta[QSM_MAX_BETA], gamma[QSM_MAX_GAMMA];
  int enabled[QSM_MAX_TERMS];
  const wb_qsm_mode mode = q->mode;
  memcpy(beta, md->beta, sizeof beta);
  memcpy(gamma, md->gamma, sizeof gamma);
  memcpy(enabled, md->enabled, sizeof enabled);
  memcpy(md->beta, q->d_beta, sizeof beta);
  memcpy(md->gamma, q->d_gamma, sizeof gamma);
  memcpy(md->enabled, q->d_enabled, sizeof enabled);
  q->mode = q->d_mode;
  qsm_plan pl;
  wb_qsm_plan_init(q, &pl);
  double *gterm = gterm_scratch(q);
  double gF[QSM_G_N], gM[2 * QSM_G_N];
  for (int i = 0; i < steps; i++) {
    const int ieq = qsm_eq_step(i, steps);
    const wb_wing_state *s = &W->state[i], *se = wst_state_eq(W, i, ieq);
    qsm_stepvals sv;
    wb_qsm_step_values(q, &pl, s, se, &sv);
    step_gradient_planned(q, &pl, s, se, &sv, 1, gterm, gF, gM, NULL, NULL);
    const double *rows[QSM_G_N];
    step_rows(W, i, ieq, n, rows);
    for (int t = 0; t < nt; t++)
      contract(b->dterm + ((size_t)i * (size_t)nt + (size_t)t) * n,
               gterm + (size_t)t * QSM_G_N, rows, nd);
  }
  memcpy(md->beta, beta, sizeof beta);
  memcpy(md->gamma, gamma, sizeof gamma);
  memcpy(md->enabled, enabled, sizeof enabled);
  q->mode = mode;
  b->dterm_ready = 1;
}

const wb_qsm_wing_derivatives *wb_qsm_output_derivatives(wb_qsm *q, wb_side side) {
  if (!q || (side != WB_RIGHT && side != WB_LEFT) || q->nd < 1) return NULL;
  if (!q->wing_buf[side].dterm_ready) term_rows(q, side);
  return &q->wing_buf[side].dout;
}

/* ---- coefficient Jacobians of the other outputs ------------------------------- */

const char *wb_qsm_figure_name(wb_qsm_figure f) {
  static const char *const names[WB_QSM_FIGURE_COUNT] = {
      "lift", "thrust", "side", "moment_x", "moment_y", "moment_z",
      "power", "power_positive", "inertial_power"};
  return (int)f >= 0 && f < WB_QSM_FIGURE_COUNT ? names[f] : NULL;
}

void wb_qsm_check_lift(const wb_qsm_summary *s, double weight, const char *label,
                       wb_context *ctx) {
  if (!s || !(weight > 0.0) || !(s->lift > WB_QSM_LIFT_WEIGHT_MAX * weight)) return;
  wb_warn(ctx,
          "%s: mean lift %.4g N is %.4g times the body weight %.4g N (more than %g): an input "
          "in the wrong unit (an angle in degrees given as radians, a wing in millimetres)?",
          label ? label : "evaluation", s->lift, s->lift / weight, weight,
          WB_QSM_LIFT_WEIGHT_MAX);
}

double wb_qsm_summary_figure(const wb_qsm_summary *s, wb_qsm_figure f) {
  if (!s) return NAN;
  switch (f) {
  case WB_QSM_FIG_LIFT: return s->lift;
  case WB_QSM_FIG_THRUST: return s->thrust;
  case WB_QSM_FIG_SIDE: return s->side;
  case WB_QSM_FIG_MOMENT_X: return s->moment[0];
  case WB_QSM_FIG_MOMENT_Y: return s->moment[1];
  case WB_QSM_FIG_MOMENT_Z: return s->moment[2];
  case WB_QSM_FIG_POWER: return s->power;
  case WB_QSM_FIG_POWER_POSITIVE: return s->power_positive;
  case WB_QSM_FIG_INERTIAL_POWER: return s->inertial_power;
  case WB_QSM_FIGURE_COUNT: break;
  }
  return NAN;
}

enum { COEF_ROW_MAX = 6 };

/* The rows coef_rows forms for q's model: F_z, M_x, M_y; with the in-plane
 * force F_x, M_z; with the potential-flow added mass F_y as well. */
static int coef_row_count(const wb_qsm *q) {
  return q->model->am_pf ? 6 : q->model->inplane ? 5 : 3;
}

/* Rows of F_z, M_x, M_y (and with the in-plane force F_x, M_z: nrow 5; and
 * F_y: nrow 6) of
 * step i with respect to (β, γ) (wb_qsm_jacobian). */
static void coef_rows(const wb_qsm *q, const qsm_wing_buf *b, int i, int nrow,
                      double *const *row) {
  const wb_model *md = q->model;
  const int nb = md->beta_count, ng = md->group_count;
  const size_t o0 = (size_t)i * nb;
  const double *phi[COEF_ROW_MAX] = {&b->phi[o0], &b->phi_mx[o0], &b->phi_my[o0],
                                     &b->phi_in[o0], &b->phi_in_mz[o0], &b->phi_in_y[o0]};
  const double *re = &b->re[(size_t)i * ng];
  double fg[QSM_MAX_GROUPS], dfg[QSM_MAX_GROUPS][2], S[COEF_ROW_MAX][QSM_MAX_GROUPS];
  for (int g = 0; g < ng; g++) {
    fg[g] = qsm_factor_eval(md->groups[g].factor, md->gamma[2 * g], md->gamma[2 * g + 1], re[g],
                            dfg[g]);
    for (int o = 0; o < COEF_ROW_MAX; o++) S[o][g] = 0.0;
  }
  for (int o = 0; o < nrow; o++) {
    for (int j = 0; j < nb; j++) {
      const int g = md->terms[md->beta_term[j]].group;
      if (g < 0) {
        row[o][j] = phi[o][j];
      } else {
        row[o][j] = fg[g] * phi[o][j];
        S[o][g] += md->beta[j] * phi[o][j];
      }
    }
    for (int g = 0; g < ng; g++) {
      row[o][nb + 2 * g] = dfg[g][0] * S[o][g];
      row[o][nb + 2 * g + 1] = dfg[g][1] * S[o][g];
    }
  }
}

static wb_status coef_check(const wb_qsm *q, wb_side side, const char *fn, wb_context *ctx) {
  if (side != WB_RIGHT && side != WB_LEFT)
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: bad side %d", fn, (int)side);
  if (q->wing_buf[side].steps < 1)
    return wb_fail(ctx, WB_ERR_UNSUPPORTED, "%s: no evaluation yet", fn);
  return WB_OK;
}

/* Component c (x, y, z) of a wing's global force from its wing-frame
 * parts, F_g,c = cF F_z + cI F_x + cS F_y (F = R_g,w (F_x, F_y, F_z); F_y
 * only with the potential-flow added mass), the left wing's (ms = −1)
 * mirrored back to the real world. */
static void global_projection(const wb_wing_state *s, double ms, int c, double *cF, double *cI,
                              double *cS) {
  const double m = c == 1 ? ms : 1.0;
  *cF = m * s->R[3 * c + 2];
  *cI = m * s->R[3 * c];
  *cS = m * s->R[3 * c + 1];
}

wb_status wb_qsm_jacobian_of(const wb_qsm *q, wb_side side, wb_qsm_quantity what, double *J,
                             wb_context *ctx) {
  if (!q || !J) return wb_fail(ctx, WB_ERR_NULL, "wb_qsm_jacobian_of: NULL argument");
  if ((int)what < 0 || what >= WB_QSM_QUANTITY_COUNT)
    return wb_fail(ctx, WB_ERR_DOMAIN, "wb_qsm_jacobian_of: bad quantity %d", (int)what);
  wb_status st = coef_check(q, side, "wb_qsm_jacobian_of", ctx);
  if (st != WB_OK) return st;
  const qsm_wing_buf *b = &q->wing_buf[side];
  const int nc = q->model->beta_count + q->model->gamma_count, nrow = coef_row_count(q);
  const int inplane = nrow > 3, am_pf = nrow > 5;
  double rF[QSM_MAX_BETA + QSM_MAX_GAMMA], rX[QSM_MAX_BETA + QSM_MAX_GAMMA],
      rY[QSM_MAX_BETA + QSM_MAX_GAMMA], rI[QSM_MAX_BETA + QSM_MAX_GAMMA],
      rZ[QSM_MAX_BETA + QSM_MAX_GAMMA], rS[QSM_MAX_BETA + QSM_MAX_GAMMA];
  double *const rows[COEF_ROW_MAX] = {rF, rX, rY, rI, rZ, rS};
  const double ms = side == WB_LEFT ? -1.0 : 1.0;
  for (int i = 0; i < b->steps; i++) {
    double *row = J + (size_t)i * (size_t)nc;
    const wb_wing_state *s = &b->state[i];
    coef_rows(q, b, i, nrow, rows);
    double cF = 0.0, cX = 0.0, cY = 0.0, cI = 0.0, cZ = 0.0, cS = 0.0;
    switch (what) {
    case WB_QSM_Q_FZ: cF = 1.0; break;
    case WB_QSM_Q_F_GLOBAL_X: global_projection(s, ms, 0, &cF, &cI, &cS); break;
    case WB_QSM_Q_F_GLOBAL_Y: global_projection(s, ms, 1, &cF, &cI, &cS); break;
    case WB_QSM_Q_F_GLOBAL_Z: global_projection(s, ms, 2, &cF, &cI, &cS); break;
    case WB_QSM_Q_M_HINGE_X: cX = 1.0; break;
    case WB_QSM_Q_M_HINGE_Y: cY = 1.0; break;
    case WB_QSM_Q_M_HINGE_Z: cZ = 1.0; break;
    case WB_QSM_Q_POWER:
      cF = -s->v_b[2];
      cX = -s->omega[0];
      cY = -s->omega[1];
      cI = -s->v_b[0];
      cZ = -s->omega[2];
      cS = -s->v_b[1];
      break;
    case WB_QSM_QUANTITY_COUNT: break;
    }
    for (int j = 0; j < nc; j++) row[j] = cF * rF[j] + cX * rX[j] + cY * rY[j];
    for (int j = 0; inplane && j < nc; j++) row[j] += cI * rI[j] + cZ * rZ[j];
    for (int j = 0; am_pf && j < nc; j++) row[j] += cS * rS[j];
  }
  return WB_OK;
}

wb_status wb_qsm_term_global(const wb_qsm *q, wb_side side, double *parts, wb_context *ctx) {
  if (!q || !parts) return wb_fail(ctx, WB_ERR_NULL, "wb_qsm_term_global: NULL argument");
  wb_status st = coef_check(q, side, "wb_qsm_term_global", ctx);
  if (st != WB_OK) return st;
  const qsm_wing_buf *b = &q->wing_buf[side];
  const wb_model *md = q->model;
  const int nb = md->beta_count, nt = md->term_count, nrow = coef_row_count(q);
  const int inplane = nrow > 3, am_pf = nrow > 5;
  /* the rows of F_z (0), F_x (3) and F_y (5) are the ones read */
  double row[COEF_ROW_MAX][QSM_MAX_BETA + QSM_MAX_GAMMA];
  double *const rows[COEF_ROW_MAX] = {row[0], row[1], row[2], row[3], row[4], row[5]};
  const double *rF = row[0], *rI = row[3], *rS = row[5];
  const double ms = side == WB_LEFT ? -1.0 : 1.0;
  for (int i = 0; i < b->steps; i++) {
    const wb_wing_state *s = &b->state[i];
    double cF[3], cI[3], cS[3], *step = parts + (size_t)i * (size_t)nt * 3;
    coef_rows(q, b, i, inplane ? nrow : 1, rows);
    for (int c = 0; c < 3; c++) global_projection(s, ms, c, &cF[c], &cI[c], &cS[c]);
    memset(step, 0, sizeof(double) * (size_t)nt * 3);
    /* F is linear in β at fixed γ: β_j ∂F/∂β_j summed over a term's slots
     * is the term's part */
    for (int j = 0; j < nb; j++) {
      const double fz = md->beta[j] * rF[j], fx = inplane ? md->beta[j] * rI[j] : 0.0;
      const double fy = am_pf ? md->beta[j] * rS[j] : 0.0;
      double *t = step + 3 * md->beta_term[j];
      for (int c = 0; c < 3; c++) t[c] += cF[c] * fz + cI[c] * fx + cS[c] * fy;
    }
  }
  return WB_OK;
}

/* The in-plane force's part of the summary Jacobian rows of one step: F_g
 * gains F_x R e_x, M_g gains M_z R e_z + F_x r × R e_x, P gains
 * −(F_x v_bx + M_z ω_z) (rI, rZ: the step's rows of F_x and M_z). */
static void summary_rows_inplane(const double *R, const double *r, const wb_wing_state *s,
                                 double ms, int pos, const double *rI, const double *rZ, int nc,
                                 double *J) {
  const double ex[3] = {R[0], R[3], R[6]}, ez[3] = {R[2], R[5], R[8]};
  double rxe[3];
  wb_cross3(r, ex, rxe);
  const double cf[3] = {ex[0], ms * ex[1], ex[2]}, pm[3] = {ms, 1.0, ms};
  for (int j = 0; j < nc; j++) {
    J[WB_QSM_FIG_LIFT * nc + j] += cf[2] * rI[j];
    J[WB_QSM_FIG_THRUST * nc + j] -= cf[0] * rI[j];
    J[WB_QSM_FIG_SIDE * nc + j] += cf[1] * rI[j];
    for (int c = 0; c < 3; c++)
      J[(WB_QSM_FIG_MOMENT_X + c) * nc + j] += pm[c] * (ez[c] * rZ[j] + rxe[c] * rI[j]);
    const double dP = -s->v_b[0] * rI[j] - s->omega[2] * rZ[j];
    J[WB_QSM_FIG_POWER * nc + j] += dP;
    if (pos) J[WB_QSM_FIG_POWER_POSITIVE * nc + j] += dP;
  }
}

/* The spanwise in-plane force's part (model option am_pf): F_g gains
 * F_y R e_y, M_g gains F_y r × R e_y, P gains −F_y v_by (rS: the step's
 * row of F_y). */
static void summary_rows_spanwise(const double *R, const double *r, const wb_wing_state *s,
                                  double ms, int pos, const double *rS, int nc, double *J) {
  const double ey[3] = {R[1], R[4], R[7]};
  double rxe[3];
  wb_cross3(r, ey, rxe);
  const double cf[3] = {ey[0], ms * ey[1], ey[2]}, pm[3] = {ms, 1.0, ms};
  for (int j = 0; j < nc; j++) {
    J[WB_QSM_FIG_LIFT * nc + j] += cf[2] * rS[j];
    J[WB_QSM_FIG_THRUST * nc + j] -= cf[0] * rS[j];
    J[WB_QSM_FIG_SIDE * nc + j] += cf[1] * rS[j];
    for (int c = 0; c < 3; c++) J[(WB_QSM_FIG_MOMENT_X + c) * nc + j] += pm[c] * rxe[c] * rS[j];
    const double dP = -s->v_b[1] * rS[j];
    J[WB_QSM_FIG_POWER * nc + j] += dP;
    if (pos) J[WB_QSM_FIG_POWER_POSITIVE * nc + j] += dP;
  }
}

wb_status wb_qsm_summary_jacobian(const wb_qsm *q, double *J, wb_context *ctx) {
  if (!q || !J) return wb_fail(ctx, WB_ERR_NULL, "wb_qsm_summary_jacobian: NULL argument");
  wb_status st = coef_check(q, WB_RIGHT, "wb_qsm_summary_jacobian", ctx);
  if (st != WB_OK) return st;
  const int nc = q->model->beta_count + q->model->gamma_count, nrow = coef_row_count(q);
  const int inplane = nrow > 3, am_pf = nrow > 5;
  memset(J, 0, sizeof(double) * WB_QSM_FIGURE_COUNT * (size_t)nc);
  double rF[QSM_MAX_BETA + QSM_MAX_GAMMA], rX[QSM_MAX_BETA + QSM_MAX_GAMMA],
      rY[QSM_MAX_BETA + QSM_MAX_GAMMA], rI[QSM_MAX_BETA + QSM_MAX_GAMMA],
      rZ[QSM_MAX_BETA + QSM_MAX_GAMMA], rS[QSM_MAX_BETA + QSM_MAX_GAMMA];
  double *const rows[COEF_ROW_MAX] = {rF, rX, rY, rI, rZ, rS};
  const int steps = q->wing_buf[0].steps;
  for (int side = 0; side < 2; side++) {
    const qsm_wing_buf *b = &q->wing_buf[side];
    const double ms = side == WB_LEFT ? -1.0 : 1.0;
    for (int i = 0; i < b->steps; i++) {
      const wb_wing_state *s = &b->state[i];
      const double *R = s->R, *r = &q->table.wing[side].r_hinge[3 * i];
      coef_rows(q, b, i, nrow, rows);
      if (inplane) summary_rows_inplane(R, r, s, ms, b->P[i] > 0.0, rI, rZ, nc, J);
      if (am_pf) summary_rows_spanwise(R, r, s, ms, b->P[i] > 0.0, rS, nc, J);
      /* F_g = F_z R e_z; M_g = M_x R e_x + M_y R e_y + F_z r × R e_z */
      const double ez[3] = {R[2], R[5], R[8]};
      double rxe[3];
      wb_cross3(r, ez, rxe);
      const double cf[3] = {ez[0], ms * ez[1], ez[2]};
      const double pm[3] = {ms, 1.0, ms};
      double cm[3][3];
      for (int c = 0; c < 3; c++) {
        cm[c][0] = pm[c] * R[3 * c];
        cm[c][1] = pm[c] * R[3 * c + 1];
        cm[c][2] = pm[c] * rxe[c];
      }
      const double cP[3] = {-s->v_b[2], -s->omega[0], -s->omega[1]};
      const int pos = b->P[i] > 0.0;
      for (int j = 0; j < nc; j++) {
        J[WB_QSM_FIG_LIFT * nc + j] += cf[2] * rF[j];
        J[WB_QSM_FIG_THRUST * nc + j] -= cf[0] * rF[j];
        J[WB_QSM_FIG_SIDE * nc + j] += cf[1] * rF[j];
        for (int c = 0; c < 3; c++)
          J[(WB_QSM_FIG_MOMENT_X + c) * nc + j] +=
              cm[c][0] * rX[j] + cm[c][1] * rY[j] + cm[c][2] * rF[j];
        const double dP = cP[0] * rF[j] + cP[1] * rX[j] + cP[2] * rY[j];
        J[WB_QSM_FIG_POWER * nc + j] += dP;
        if (pos) J[WB_QSM_FIG_POWER_POSITIVE * nc + j] += dP;
      }
    }
  }
  for (int e = 0; e < WB_QSM_FIGURE_COUNT * nc; e++) J[e] /= steps;
  return WB_OK;
}
