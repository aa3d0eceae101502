/* QSM evaluator: the value pass over the wing-state table
 * (wing_state_table.c) -- features φ_j, F_z, hinge moments, power and the
 * wingbeat summary (paper App. B Eq. conventional_QSM, App. D
 * Eq. new_QSM), in the representative-point and blade-element modes. */
#include <stdlib.h>
#include <string.h>

#include "base/compiler.h"
#include "qsm/qsm_terms.h"

/* ---- geometry ------------------------------------------------------------------ */

double wb_qsm_span_extent(int n, const double *y, const double *x_le,
                          const double *x_te, double x, double *y_mid) {
  double len = 0.0, first = 0.0;
  for (int i = 0; i + 1 < n; i++) {
    if (x_te[i] - x_le[i] <= 0.0 && x_te[i + 1] - x_le[i + 1] <= 0.0) continue;
    /* inside where x − x_le ≥ 0 and x_te − x ≥ 0, both linear in u ∈ [0, 1] */
    double lo = 0.0, hi = 1.0;
    double f[2][2] = {{x - x_le[i], x - x_le[i + 1]}, {x_te[i] - x, x_te[i + 1] - x}};
    for (int k = 0; k < 2 && lo < hi; k++) {
      double f0 = f[k][0], f1 = f[k][1];
      if (f0 >= 0.0 && f1 >= 0.0) continue;
      if (f0 < 0.0 && f1 < 0.0) {
        hi = lo;
        break;
      }
      double u = f0 / (f0 - f1);
      if (f0 >= 0.0) {
        if (u < hi) hi = u;
      } else if (u > lo) {
        lo = u;
      }
    }
    if (hi <= lo) continue;
    double dy = y[i + 1] - y[i], l = (hi - lo) * dy;
    first += l * (y[i] + 0.5 * (lo + hi) * dy);
    len += l;
  }
  if (y_mid) *y_mid = len > 0.0 ? first / len : 0.0;
  return len;
}

/* Resolution of the creation-time tables. The outline is tabulated at
 * OUTLINE_N span stations for s(x). Span-strip integrals use MOMENT_SPAN
 * stations of wb_wing_quadrature (one point per strip, cosine-mapped Gauss:
 * below 1e-6 relative for the shipped planforms) with the chordwise
 * integrals done in closed form, |x| split at x = 0. Chord-station integrals
 * use MOMENT_CHORD stations x = x_min + (x_max − x_min)(1 − cos φ)/2 at
 * midpoints in φ, which resolves the sqrt-like ends of s(x). */
enum { OUTLINE_N = 801, MOMENT_SPAN = 240, MOMENT_CHORD = 400 };

/* ∫ x^k |x| dx antiderivatives: x²|x|/3 (k = 1), x³|x|/4 (k = 2). */
static double int_xabsx(double x) { return x * x * fabs(x) / 3.0; }
static double int_xxabsx(double x) { return x * x * x * fabs(x) / 4.0; }

wb_status wb_qsm_geometry_init(wb_qsm *q, wb_context *ctx) {
  const wb_wing_integrals *I = wb_wing_integrals_of(q->wing);
  qsm_moments *m = &q->mom;
  memset(m, 0, sizeof *m);
  m->M00 = I->S_w;
  m->M10 = I->S_x;
  m->M01 = I->S_y;
  m->M20 = I->S_xx;
  m->M11 = I->S_xy;
  m->M02 = I->S_yy;
  m->S_c = I->S_c;
  m->S_cy = I->S_cy;
  m->S_xmc = I->S_xmc;
  m->S_xabsx = I->S_xabsx;
  m->S_s = I->S_s;
  m->S_sx = I->S_sx;
  m->S_yms = I->S_yms;
  m->S_yabsy = I->S_yabsy;

  const int nm = MOMENT_SPAN, nb = QSM_BE_SPAN * QSM_BE_CHORD;
  double *tab = malloc(sizeof *tab * (size_t)(3 * OUTLINE_N + 3 * nm + 3 * nb));
  if (!tab) return wb_fail(ctx, WB_ERR_NOMEM, "wb_qsm_create: out of memory");
  double *ty = tab, *tle = ty + OUTLINE_N, *tte = tle + OUTLINE_N;
  double *px = tte + OUTLINE_N, *py = px + nm, *pw = py + nm;
  double *bx = pw + nm, *by = bx + nb, *bw = by + nb;
  for (int i = 0; i < OUTLINE_N; i++) {
    ty[i] = I->y_root + (I->y_tip - I->y_root) * i / (OUTLINE_N - 1);
    wb_wing_chord(q->wing, ty[i], &tle[i], &tte[i]);
  }
  wb_status st = wb_wing_quadrature(q->wing, MOMENT_SPAN, 1, px, py, pw, ctx);
  if (st == WB_OK)
    st = wb_wing_quadrature(q->wing, QSM_BE_SPAN, QSM_BE_CHORD, bx, by, bw, ctx);
  if (st != WB_OK) {
    free(tab);
    return st;
  }
  /* span strips: weight per unit chord w / c */
  for (int i = 0; i < nm; i++) {
    double y = py[i], le, te;
    double c = wb_wing_chord(q->wing, y, &le, &te);
    if (!(c > 0.0)) continue;
    double ws = pw[i] / c, xm = 0.5 * (le + te);
    double e2 = te * te - le * le, e3 = te * te * te - le * le * le;
    double e4 = te * te * te * te - le * le * le * le;
    m->M30 += ws * e4 / 4.0;
    m->M21 += ws * y * e3 / 3.0;
    m->M12 += ws * y * y * e2 / 2.0;
    m->M03 += ws * y * y * y * c;
    m->S_cyy += ws * c * c * y * y;
    m->S_xmcy += ws * c * c * xm * y;
    m->S_xmxmc += ws * c * c * xm * xm;
    m->S_xxabsx += ws * (int_xxabsx(te) - int_xxabsx(le));
    m->S_yxabsx += ws * y * (int_xabsx(te) - int_xabsx(le));
    m->S_yyabsy += ws * y * y * fabs(y) * c;
    m->S_xyabsy += ws * y * fabs(y) * e2 / 2.0;
    /* ∫ x^p dx over the chord for p = 0, 1, 2, then the monomials */
    const double ix[3] = {c, e2 / 2.0, e3 / 3.0};
    const double mono[6] = {ix[0], ix[1], y * ix[0], ix[2], y * ix[1], y * y * ix[0]};
    for (int e = 0; e < 6; e++) {
      m->cop_le[e] += ws * le * mono[e];
      m->cop_c[e] += ws * c * mono[e];
    }
  }
  /* chord stations: ∫ s² x² dx, ∫ s² y_m x dx */
  const double x0 = I->x_min, dx = I->x_max - I->x_min;
  for (int i = 0; i < MOMENT_CHORD; i++) {
    double phi = WB_PI * (i + 0.5) / MOMENT_CHORD;
    double x = x0 + 0.5 * dx * (1.0 - cos(phi));
    double wx = 0.5 * dx * sin(phi) * WB_PI / MOMENT_CHORD, ym;
    double sx = wb_qsm_span_extent(OUTLINE_N, ty, tle, tte, x, &ym);
    m->S_sxx += wx * sx * sx * x * x;
    m->S_ymsx += wx * sx * sx * ym * x;
  }
  for (int i = 0; i < nb; i++) {
    qsm_bpoint *b = &q->bpoints[i];
    double le, te;
    b->x = bx[i];
    b->y = by[i];
    b->w = bw[i];
    b->c = wb_wing_chord(q->wing, b->y, &le, &te);
    b->xm = 0.5 * (le + te);
    b->s = wb_qsm_span_extent(OUTLINE_N, ty, tle, tte, b->x, &b->ym);
  }
  /* s(x) has sqrt-like ends that the chordwise Gauss points resolve to only
   * ~5e-4; scale it so that the points integrate ∬ s dA = S_s exactly (as
   * wb_wing_quadrature does for the area). */
  double ss = 0.0;
  for (int i = 0; i < nb; i++) ss += q->bpoints[i].w * q->bpoints[i].s;
  if (ss > 0.0)
    for (int i = 0; i < nb; i++) q->bpoints[i].s *= I->S_s / ss;
  q->n_bpoints = nb;
  free(tab);
  return WB_OK;
}

/* ---- per-step quantities shared by the terms (computed once per step) ---- */

const double *wb_qsm_point_of(const wb_representative_points *P, qsm_point pt) {
  switch (pt) {
  case QSM_PT_TC: return P->tc;
  case QSM_PT_TD: return P->td;
  case QSM_PT_WG: return P->wg;
  case QSM_PT_TC_SP: return P->tc_sp;
  case QSM_PT_TD_SP: return P->td_sp;
  case QSM_PT_WG_SP: return P->wg_sp;
  case QSM_PT_COUNT: break;
  }
  return P->tc;
}

void wb_qsm_plan_init(const wb_qsm *q, qsm_plan *pl) {
  const wb_model *md = q->model;
  memset(pl, 0, sizeof *pl);
  pl->xc = q->mom.M10 / q->mom.M00;
  pl->yc = q->mom.M01 / q->mom.M00;
  pl->fused = !q->generic;
  for (int g = 0; g < md->group_count; g++) {
    const qsm_group_desc *gd = &md->groups[g];
    pl->group_point[g] = gd->point;
    pl->group_re[g] = gd->re;
    pl->group_re_at[g] = sizeof(qsm_pointval) * (size_t)gd->point +
                         offsetof(qsm_pointval, re) + sizeof(double) * (size_t)gd->re;
    pl->point[gd->point] |= QSM_NEED_V | (QSM_NEED_RE << gd->re);
    if (md->gamma[2 * g] != 0.0 || md->gamma[2 * g + 1] != 0.0) pl->fg_live[pl->nfg_live++] = g;
  }
  /* the enabled terms in model order, each with its operations and what
   * it reads (qsm_terms.h) */
  for (int t = 0; t < md->term_count; t++) {
    if (!md->enabled[t]) {
      pl->any_disabled = 1;
      continue;
    }
    const qsm_term_desc *d = &md->terms[t];
    if (d->mech == QSM_MECH_EXTRA) continue; /* wb_qsm_extra_step */
    const qsm_term_ops *ops = md->term_ops[t] ? md->term_ops[t] : qsm_term_ops_of(d->mech);
    qsm_term_need need = ops->needs ? ops->needs(d) : (qsm_term_need){-1, 0u, 0u};
    /* a law's C_D and the centre of pressure read α itself (the paper's
     * sin²α only its sine) */
    if (d->mech == QSM_MECH_TD && (md->law.form != QSM_LAW_PAPER || md->cop))
      need.flags |= QSM_NEED_ALPHA;
    if (need.point >= 0) pl->point[need.point] |= need.flags;
    if (d->mech == QSM_MECH_CUSTOM) pl->any_custom = 1;
    pl->quad[d->spanwise] |= need.quad;
    pl->term[pl->nterm++] = (qsm_term_plan){d,        ops,      t, md->term_beta[t],
                                            md->term_nbeta[t], d->group, need.point,
                                            d->group >= 0 ? d->group : QSM_FG_ONE};
  }
  /* a term whose β are all 0 adds f (0 + 0 φ) = ±0 to F_z, M_x, M_y (φ
   * finite), which leaves them as they are: they start at +0, and a sum is
   * −0 only of two −0s; its part is f × 0, +0 for a constant factor */
  int fg_live[QSM_FG_ONE + 1] = {0};
  for (int k = 0; k < pl->nfg_live; k++) fg_live[pl->fg_live[k]] = 1;
  for (int k = 0; k < pl->nterm; k++) {
    const qsm_term_plan *tp = &pl->term[k];
    int live = 0;
    for (int j = tp->j0; j < tp->j0 + tp->n; j++) live |= md->beta[j] != 0.0;
    const qsm_term_sum ts = {tp->t, tp->j0, tp->n, tp->fg};
    if (live)
      pl->live[pl->nlive++] = ts;
    else if (fg_live[tp->fg])
      pl->dead[pl->ndead++] = ts;
  }
  pl->kernel = pl->fused ? qsm_kernel_of(md) : QSM_KERNEL_NONE;
}

void wb_qsm_set_fused(wb_qsm *q, int on) { q->generic = !on; }

/* Quadratic form q(x, y) = A + Bx + Cy + Dx² + Exy + Fy² of the in-plane
 * dynamic-pressure velocity squared (v_x² + v_z² or v_y² + v_z²) with
 * v = v_b + ω × p. Its velocity parts (App. D): bd is A, cp is Bx + Cy, fl
 * is the quadratic rest. */
static void quad_form(const wb_wing_state *s, int spanwise, double k[6]) {
  const double *w = s->omega, *vb = s->v_b;
  /* components a + b x + c y of the in-plane and normal velocity */
  double a0, b0, c0;
  if (spanwise) {
    a0 = vb[1], b0 = w[2], c0 = 0.0;
  } else {
    a0 = vb[0], b0 = 0.0, c0 = -w[2];
  }
  double a1 = vb[2], b1 = -w[1], c1 = w[0];
  QSM_QUAD_FORM(k, a0, b0, c0, a1, b1, c1);
}

/* I0 = ∬ q dA, Ix = ∬ x q dA, Iy = ∬ y q dA of quad_form's q (qsm.h: the
 * exact area integral of the dynamic pressure, App. D's S_* integrals), of
 * the velocity parts in the bit set `parts` of one direction. A part sums
 * only its own coefficients: the others are exact zeros of the full sum. */
static void quad_integrals(const qsm_moments *m, const wb_wing_state *s, int sp,
                           unsigned parts, double I[4][3]) {
  double k[6], W[3][6];
  quad_form(s, sp, k);
  qsm_quad_weights(m, W);
  /* part by part: each tested once, not per integral */
  if (parts & (1u << QSM_PART_ALL))
    for (int n = 0; n < 3; n++) I[QSM_PART_ALL][n] = QSM_QUAD_ALL(k, W[n]);
  if (parts & (1u << QSM_PART_BD))
    for (int n = 0; n < 3; n++) I[QSM_PART_BD][n] = QSM_QUAD_BD(k, W[n]);
  if (parts & (1u << QSM_PART_CP))
    for (int n = 0; n < 3; n++) I[QSM_PART_CP][n] = QSM_QUAD_CP(k, W[n]);
  if (parts & (1u << QSM_PART_FL))
    for (int n = 0; n < 3; n++) I[QSM_PART_FL][n] = QSM_QUAD_FL(k, W[n]);
}

void wb_qsm_table_geometry(const wb_qsm *q, wst_geometry *g) {
  for (int pt = 0; pt < QSM_PT_COUNT; pt++) g->p[pt] = wb_qsm_point_of(&q->points, (qsm_point)pt);
  g->mean_chord = q->mean_chord;
  g->length = q->length;
  g->kre = q->mean_chord / q->nu;
  g->vector_alpha = q->batch;
}

/* The centre-of-pressure integrals ∬ x_LE q dA, ∬ c q dA of the chordwise
 * dynamic pressure, by velocity part (as quad_integrals). */
static void cop_integrals(const qsm_moments *m, const wb_wing_state *s, double Q[4][2]) {
  double k[6];
  quad_form(s, 0, k);
  const double *W[2] = {m->cop_le, m->cop_c};
  for (int n = 0; n < 2; n++) {
    const double *w = W[n];
    Q[QSM_PART_ALL][n] = QSM_QUAD_ALL(k, w);
    Q[QSM_PART_BD][n] = QSM_QUAD_BD(k, w);
    Q[QSM_PART_CP][n] = QSM_QUAD_CP(k, w);
    Q[QSM_PART_FL][n] = QSM_QUAD_FL(k, w);
  }
}

void wb_qsm_step_shared(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                        const qsm_pointval *pt, qsm_stepvals *sv) {
  sv->pt = pt;
  for (int sp = 0; sp < 2; sp++)
    if (pl->quad[sp]) quad_integrals(&q->mom, s, sp, pl->quad[sp], sv->quad[sp]);
  if (q->model->cop) cop_integrals(&q->mom, s, sv->cop);
  /* Reynolds factors at the groups' representative points (App. B) */
  const wb_model *md = q->model;
  for (int g = 0; g <= QSM_FG_ONE; g++) sv->fg[g] = 1.0;
  for (int k = 0; k < pl->nfg_live; k++) {
    const int g = pl->fg_live[k];
    sv->fg[g] = qsm_factor_eval(md->groups[g].factor, md->gamma[2 * g], md->gamma[2 * g + 1],
                                pt[pl->group_point[g]].re[pl->group_re[g]], NULL);
  }
}

void wb_qsm_step_values(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                        const wb_wing_state *se, qsm_stepvals *sv) {
  wst_geometry g;
  wb_qsm_table_geometry(q, &g);
  for (int pt = 0; pt < QSM_PT_COUNT; pt++)
    if (pl->point[pt]) wst_point_values(&g, pl->point[pt], pt, s, se, &sv->own[pt]);
  wb_qsm_step_shared(q, pl, s, sv->own, sv);
}

void wb_qsm_step(const wb_qsm *q, const wb_wing_state *s,
                 const wb_wing_state *s_eq, double *phi, double *re,
                 double *term, double *Fz, double M[3], double *power) {
  wb_qsm_step_ex(q, s, s_eq, phi, NULL, NULL, re, term, Fz, M, power);
}

void wb_qsm_step_ex(const wb_qsm *q, const wb_wing_state *s,
                    const wb_wing_state *s_eq, double *phi, double *phi_mx,
                    double *phi_my, double *re, double *term, double *Fz,
                    double M[3], double *power) {
  qsm_plan pl;
  qsm_stepvals sv;
  wb_qsm_plan_init(q, &pl);
  wb_qsm_step_planned(q, &pl, s, s_eq, &sv, phi, phi_mx, phi_my, re, term, Fz, M, power);
}

/* The in-plane force of the translational terms (model option inplane,
 * qsm_term_inplane): their in-plane features by β slot (phi_in: ∬ dF_x,
 * phi_in_mz: −∬ y dF_x; 0 for every other slot; either may be NULL), and
 * F_x, M_z = −∬ y dF_x (a force along x_w in the wing plane about the pivot). */
static void inplane_outputs(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                            const wb_wing_state *s_eq, const qsm_stepvals *sv, double *phi_in,
                            double *phi_in_mz, double *Fx, double *Mz) {
  const wb_model *md = q->model;
  double lf[QSM_MAX_BETA], lmx[QSM_MAX_BETA], lmy[QSM_MAX_BETA];
  const qsm_feat_out o = {lf, lmx, lmy};
  for (int j = 0; j < md->beta_count; j++) qsm_put(&o, j, (qsm_triple){0, 0, 0});
  const qsm_rep_in c = {&q->mom, sv,    s, s_eq, q->rho, pl->xc, pl->yc,
                        {q->mean_chord, q->length}, qsm_law_of(md), 1, md->cop};
  if (q->mode == WB_QSM_BLADE_ELEMENT)
    qsm_be_features_inplane(q, pl, s, s_eq, &o);
  else
    for (int k = 0; k < pl->nterm; k++)
      if (qsm_term_inplane(pl->term[k].d))
        pl->term[k].ops->features(&c, pl->term[k].d, &o, pl->term[k].j0);
  double F = 0.0, M = 0.0;
  for (int k = 0; k < pl->nterm; k++) {
    const qsm_term_plan *tp = &pl->term[k];
    if (!qsm_term_inplane(tp->d)) continue;
    double sum = 0.0, smx = 0.0;
    for (int j = tp->j0; j < tp->j0 + tp->n; j++) {
      sum += md->beta[j] * lf[j];
      smx += md->beta[j] * lmx[j];
    }
    F += sv->fg[tp->fg] * sum;
    M -= sv->fg[tp->fg] * smx;
  }
  for (int j = 0; phi_in && j < md->beta_count; j++) {
    phi_in[j] = lf[j];
    phi_in_mz[j] = -lmx[j];
  }
  *Fx = F;
  *Mz = M;
}

/* F_z, M_x, M_y (FM, from 0) and the terms' parts tt of the live terms'
 * β sums in model order, each scaled by its Reynolds factor. unit (a
 * constant at each call): every factor is the constant 1 (no group live),
 * and 1 × x is x to the bit, so the products are left out (data-driven
 * two-wing hover, 100 steps, callgrind: 45 fewer instructions per wing
 * step). */
static WB_ALWAYS_INLINE void live_sums(
    const qsm_plan *pl, const qsm_stepvals *sv, const double *beta, const double *of,
    const double *omx, const double *omy, int unit, double *tt, double FM[3]) {
  double F = FM[0], Mx = FM[1], My = FM[2];
  for (int k = 0; k < pl->nlive; k++) {
    const qsm_term_sum *ts = &pl->live[k];
    const double *b = beta + ts->j0, *pf = of + ts->j0, *px = omx + ts->j0, *py = omy + ts->j0;
    const double f = unit ? 1.0 : sv->fg[ts->fg];
    /* 0 + makes a −0 sum +0 for the term's part; M_x, M_y (never −0) do
     * not see the sign of a zero. A term has one or two β (qsm_coef). */
    double sum, smx, smy;
    QSM_BETA_SUM(sum, smx, smy, ts->n, b, pf, px, py);
    F += f * sum;
    Mx += f * smx;
    My += f * smy;
    tt[ts->t] = f * sum;
  }
  FM[0] = F;
  FM[1] = Mx;
  FM[2] = My;
}

/* The outputs of one step from its shared quantities sv (wb_qsm_step_shared
 * or wb_qsm_step_values). */
static inline void step_outputs(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                                const wb_wing_state *s_eq, const qsm_stepvals *sv, double *phi,
                                double *phi_mx, double *phi_my, double *re, double *term,
                                double *Fz, double M[3], double *power, double *Fx,
                                double *phi_in, double *phi_in_mz, double *Fy,
                                double *phi_in_y) {
  const wb_model *md = q->model;
  const double *beta = md->beta;
  if (re) /* sv->pt[group_point].re[group_re] at the planned offset */
    for (int g = 0; g < md->group_count; g++)
      memcpy(&re[g], (const char *)sv->pt + pl->group_re_at[g], sizeof re[g]);
  /* features of every enabled term, by β slot, into the outputs (or here) */
  double lf[QSM_MAX_BETA], lmx[QSM_MAX_BETA], lmy[QSM_MAX_BETA];
  const qsm_feat_out o = {phi ? phi : lf, phi_mx ? phi_mx : lmx, phi_my ? phi_my : lmy};
  const qsm_rep_in c = {&q->mom, sv,    s, s_eq, q->rho, pl->xc, pl->yc,
                        {q->mean_chord, q->length}, qsm_law_of(md), 0, md->cop};
  if (q->mode == WB_QSM_BLADE_ELEMENT) {
    qsm_be_features(q, pl, s, s_eq, &o);
    /* one-point terms (no density: b0) are the same in both modes */
    for (int k = 0; k < pl->nterm; k++)
      if (!pl->term[k].ops->be_density) pl->term[k].ops->features(&c, pl->term[k].d, &o, pl->term[k].j0);
  } else if (pl->kernel != QSM_KERNEL_NONE) {
    qsm_kernel_features(pl->kernel, &c, &o);
  } else {
    for (int k = 0; k < pl->nterm; k++) pl->term[k].ops->features(&c, pl->term[k].d, &o, pl->term[k].j0);
  }
  if (md->am_pf) qsm_am_munk_features(q, pl, s, &o);
  if (pl->any_disabled)
    for (int t = 0; t < md->term_count; t++) {
      if (md->enabled[t]) continue;
      for (int j = 0; j < md->term_nbeta[t]; j++) qsm_put(&o, md->term_beta[t] + j, (qsm_triple){0, 0, 0});
      if (term) term[t] = 0.0;
    }
  /* F_z = β0 + Σ_g f_Re,g Σ β_j φ_j (Eq. conventional_QSM / new_QSM), the
   * enabled terms with a β ≠ 0 in model order (wb_qsm_plan_init), so that
   * F, M_x, M_y are the same to the bit as summed over all terms */
  double FM[3] = {0.0, 0.0, 0.0};
  double lterm[QSM_MAX_TERMS];
  double *const tt = term ? term : lterm;
  for (int t = 0; t < md->term_count; t++) tt[t] = 0.0;
  for (int k = 0; k < pl->ndead; k++) tt[pl->dead[k].t] = sv->fg[pl->dead[k].fg] * 0.0;
  if (pl->nfg_live)
    live_sums(pl, sv, beta, o.f, o.mx, o.my, 0, tt, FM);
  else
    live_sums(pl, sv, beta, o.f, o.mx, o.my, 1, tt, FM);
  double F = FM[0], Mx = FM[1], My = FM[2];
  if (md->extra_count) {
    const qsm_extra_sum e = wb_qsm_extra_step(q, s, s_eq, phi, phi_mx, phi_my, term);
    F += e.F;
    Mx += e.Mx;
    My += e.My;
  }
  *Fz = F;
  double Fi = 0.0, Mz = 0.0;
  if (md->inplane) inplane_outputs(q, pl, s, s_eq, sv, phi_in, phi_in_mz, &Fi, &Mz);
  double Fs = 0.0; /* the potential-flow added mass's in-plane part (qsm_am.c) */
  if (md->am_pf) {
    double am[3], feat[2][3];
    qsm_am_inplane(q, pl, s, sv, am, feat);
    Fi += am[0];
    Fs = am[1];
    Mz += am[2];
    const qsm_term_plan *tp = qsm_am_potential_term(pl);
    for (int k = 0; tp && phi_in && k < 2; k++) {
      phi_in[tp->j0 + k] = feat[k][0];
      phi_in_y[tp->j0 + k] = feat[k][1];
      phi_in_mz[tp->j0 + k] = feat[k][2];
    }
  }
  if (Fx) *Fx = Fi;
  if (Fy) *Fy = Fs;
  if (M) {
    M[0] = Mx;
    M[1] = My;
    M[2] = Mz;
  }
  /* rate of work on the air: −(F · v_b + M · ω), F = (0, 0, F_z), or
   * (F_x, 0, F_z) and M_z with the in-plane force */
  if (power) {
    if (md->am_pf)
      *power = -(F * s->v_b[2] + Fi * s->v_b[0] + Fs * s->v_b[1] + Mx * s->omega[0] +
                 My * s->omega[1] + Mz * s->omega[2]);
    else if (md->inplane)
      *power = -(F * s->v_b[2] + Fi * s->v_b[0] + Mx * s->omega[0] + My * s->omega[1] +
                 Mz * s->omega[2]);
    else
      *power = QSM_POWER(F, s->v_b, s->omega, Mx, My);
  }
}

void wb_qsm_step_planned(const wb_qsm *q, const qsm_plan *pl, const wb_wing_state *s,
                         const wb_wing_state *s_eq, qsm_stepvals *sv, double *phi,
                         double *phi_mx, double *phi_my, double *re, double *term,
                         double *Fz, double M[3], double *power) {
  wb_qsm_step_values(q, pl, s, s_eq, sv);
  step_outputs(q, pl, s, s_eq, sv, phi, phi_mx, phi_my, re, term, Fz, M, power, NULL, NULL,
               NULL, NULL, NULL);
}

void wb_qsm_step_inplane(const wb_qsm *q, const wb_wing_state *s, const wb_wing_state *s_eq,
                         double *Fx, double *Mz) {
  qsm_plan pl;
  qsm_stepvals sv;
  wb_qsm_plan_init(q, &pl);
  wb_qsm_step_values(q, &pl, s, s_eq, &sv);
  *Fx = *Mz = 0.0;
  if (q->model->inplane) inplane_outputs(q, &pl, s, s_eq, &sv, NULL, NULL, Fx, Mz);
  if (q->model->am_pf) {
    double am[3];
    qsm_am_inplane(q, &pl, s, &sv, am, NULL);
    *Fx += am[0];
    *Mz += am[2];
  }
}

/* ---- evaluator object ------------------------------------------------------------- */

static void free_buffers(wb_qsm *q) {
  for (int k = 0; k < 2; k++) {
    qsm_wing_buf *b = &q->wing_buf[k];
    free(b->mem);
    free(b->dFz);
    memset(b, 0, sizeof *b);
  }
  wst_free(&q->table);
  free(q->dwork);
  free(q->pose_work);
  free(q->dparams);
  q->dwork = q->pose_work = NULL;
  q->dparams = NULL;
  q->max_params = q->np_full_cap = q->nd = 0;
}

/* The output arrays of wing buffer b in the storage mem (q->max_steps
 * steps; b's own, or the right wing's for a mirrored left wing, whose F is
 * its own all the same: its y component is negated), with the states and
 * times of table W. */
static void buf_views(const wb_qsm *q, qsm_wing_buf *b, double *mem,
                      const struct wb_wing_state_table *W) {
  const size_t n = (size_t)q->max_steps, nt = (size_t)q->model->term_count,
               nb = (size_t)q->model->beta_count, ng = (size_t)q->model->group_count;
  b->Fz = mem;
  b->F = b->mem + n;
  b->M = mem + 4 * n;
  b->P = b->M + 3 * n;
  b->term = b->P + n;
  b->phi = b->term + nt * n;
  b->phi_mx = b->phi + nb * n;
  b->phi_my = b->phi_mx + nb * n;
  b->re = b->phi_my + nb * n;
  b->P_inertial = b->re + ng * n;
  b->Fx = b->P_inertial + n;
  b->phi_in = b->Fx + n;
  b->phi_in_mz = b->phi_in + nb * n;
  b->Fy = b->phi_in_mz + nb * n;
  b->phi_in_y = b->Fy + n;
  b->state = W->state;
  b->out = (wb_qsm_wing_output){W->t, b->Fz, b->F, b->M, b->P, b->term, b->P_inertial};
}

static int alloc_buffers(wb_qsm *q) {
  size_t n = (size_t)q->max_steps;
  size_t nt = (size_t)q->model->term_count, nb = (size_t)q->model->beta_count;
  size_t ng = (size_t)q->model->group_count;
  size_t per = 1 + 3 + 3 + 1 + nt + 3 * nb + ng + 1 + 1 + 2 * nb + 1 + nb;
  if (!wst_alloc(&q->table, q->max_steps)) return 0;
  for (int k = 0; k < 2; k++) {
    qsm_wing_buf *b = &q->wing_buf[k];
    b->mem = calloc(n * per, sizeof(double));
    if (!b->mem) return 0;
    buf_views(q, b, b->mem, &q->table.wing[k]);
  }
  return 1;
}

wb_qsm *wb_qsm_create(const wb_model *model, const wb_wing *wing,
                      double density, double viscosity, int max_steps,
                      wb_context *ctx) {
  if (!model || !wing) {
    wb_fail(ctx, WB_ERR_NULL, "wb_qsm_create: NULL model or wing");
    return NULL;
  }
  if (!(density > 0.0) || !isfinite(density) || !(viscosity > 0.0) || !isfinite(viscosity)) {
    wb_fail(ctx, WB_ERR_DOMAIN, "wb_qsm_create: density %g and viscosity %g must be > 0",
            density, viscosity);
    return NULL;
  }
  if (max_steps < 1) {
    wb_fail(ctx, WB_ERR_DOMAIN, "wb_qsm_create: max_steps %d < 1", max_steps);
    return NULL;
  }
  wb_qsm *q = calloc(1, sizeof *q);
  if (!q) {
    wb_fail(ctx, WB_ERR_NOMEM, "wb_qsm_create: out of memory");
    return NULL;
  }
  q->rho = density;
  q->nu = viscosity;
  q->max_steps = max_steps;
  q->mode = WB_QSM_REPRESENTATIVE;
  q->model = wb_model_copy(model);
  q->wing = wb_wing_copy(wing);
  q->bpoints = calloc(QSM_BE_SPAN * QSM_BE_CHORD, sizeof *q->bpoints);
  if (!q->model || !q->wing || !q->bpoints || !alloc_buffers(q)) {
    wb_qsm_destroy(q);
    wb_fail(ctx, WB_ERR_NOMEM, "wb_qsm_create: out of memory");
    return NULL;
  }
  const wb_wing_integrals *I = wb_wing_integrals_of(q->wing);
  q->mean_chord = I->mean_chord;
  q->length = I->length;
  if (!(I->S_w > 0.0)) {
    wb_qsm_destroy(q);
    wb_fail(ctx, WB_ERR_DOMAIN, "wb_qsm_create: wing area %g is not positive", I->S_w);
    return NULL;
  }
  if (wb_qsm_geometry_init(q, ctx) != WB_OK || wb_qsm_points_find(q, ctx) != WB_OK) {
    wb_qsm_destroy(q);
    return NULL;
  }
  return q;
}

void wb_qsm_destroy(wb_qsm *q) {
  if (!q) return;
  free_buffers(q);
  qsm_batch_lanes_free(q->lanes);
  free(q->bpoints);
  wb_model_destroy(q->model);
  wb_wing_destroy(q->wing);
  free(q);
}

const wb_representative_points *wb_qsm_points(const wb_qsm *q) { return &q->points; }
wb_model *wb_qsm_model(wb_qsm *q) { return q->model; }
const wb_model *wb_qsm_model_const(const wb_qsm *q) { return q->model; }
const wb_wing *wb_qsm_wing(const wb_qsm *q) { return q->wing; }
wb_qsm_mode wb_qsm_mode_of(const wb_qsm *q) { return q->mode; }
int wb_qsm_max_steps(const wb_qsm *q) { return q->max_steps; }

wb_status wb_qsm_set_mode(wb_qsm *q, wb_qsm_mode mode, wb_context *ctx) {
  if (!q) return wb_fail(ctx, WB_ERR_NULL, "wb_qsm_set_mode: NULL evaluator");
  if (mode != WB_QSM_REPRESENTATIVE && mode != WB_QSM_BLADE_ELEMENT)
    return wb_fail(ctx, WB_ERR_DOMAIN, "wb_qsm_set_mode: unknown mode %d", (int)mode);
  q->mode = mode;
  return WB_OK;
}

wb_status wb_qsm_eval(wb_qsm *q, const wb_kinematics *k, const double hinge[3],
                      double t0, int steps, wb_qsm_summary *summary,
                      wb_context *ctx) {
  if (!k) return wb_fail(ctx, WB_ERR_NULL, "wb_qsm_eval: NULL kinematics");
  const wst_source src = wst_source_kinematics(k, t0);
  return wb_qsm_eval_core(q, &src, hinge, steps, summary, NULL, NULL, ctx);
}

wb_status wb_qsm_eval_record(wb_qsm *q, const wb_record *r, size_t row0, int steps,
                             const double hinge[3], wb_qsm_summary *summary,
                             wb_context *ctx) {
  if (!r) return wb_fail(ctx, WB_ERR_NULL, "wb_qsm_eval_record: NULL record");
  if (steps < 1 || row0 + (size_t)steps > wb_record_rows(r))
    return wb_fail(ctx, WB_ERR_SIZE, "%s: rows %zu..%zu outside the record's %zu rows",
                   wb_record_label(r), row0, row0 + (size_t)(steps > 0 ? steps : 1) - 1,
                   wb_record_rows(r));
  double h[3];
  if (!hinge) wb_record_hinge(r, h);
  const wst_source src = wst_source_record(r, row0);
  return wb_qsm_eval_core(q, &src, hinge ? hinge : h, steps, summary, NULL, NULL, ctx);
}

/* The left wing's per-step outputs as the right wing's mirror image
 * (wb_kinematics_mirror_symmetric): every wing-frame quantity the same --
 * the right wing's arrays themselves, not copies (copying them was ~4% of
 * a mirrored data-driven evaluation at 100 steps) -- and the global force
 * with its y component negated. */
static void mirror_left(wb_qsm *q, int steps) {
  const qsm_wing_buf *r = &q->wing_buf[WB_RIGHT];
  qsm_wing_buf *l = &q->wing_buf[WB_LEFT];
  buf_views(q, l, r->mem, &q->table.wing[WB_LEFT]);
  for (size_t i = 0; i < 3 * (size_t)steps; i += 3) {
    l->F[i] = r->F[i];
    l->F[i + 1] = -r->F[i + 1];
    l->F[i + 2] = r->F[i + 2];
  }
  l->steps = r->steps;
}

/* The value pass over one wing's table: per-step outputs and the sums. */
static void value_pass(wb_qsm *q, const qsm_plan *plan, wb_side side, int steps,
                       qsm_value_sums *S) {
  qsm_wing_buf *b = &q->wing_buf[side];
  const struct wb_wing_state_table *W = &q->table.wing[side];
  const wb_model *md = q->model;
  const int nt = md->term_count, nb = md->beta_count, ng = md->group_count;
  const wb_wing_mass *mass = wb_wing_mass_of(q->wing);
  /* what the calls below could change as far as the compiler knows, read
   * once: the options, the arrays and the sums (the same additions in the
   * same order; ~20 fewer instructions per wing step, callgrind) */
  const int inplane = md->inplane || md->am_pf, am_pf = md->am_pf;
  const int inertial = mass && mass->mass > 0.0;
  double *const Fz_out = b->Fz, *const Fx_out = b->Fx, *const Fy_out = b->Fy, *const P_out = b->P,
               *const M_out = b->M, *const F_out = b->F, *const Pin_out = b->P_inertial;
  qsm_value_sums sum = *S;
  for (int i = 0; i < steps; i++) {
    const int ieq = qsm_eq_step(i, steps);
    const wb_wing_state *s = &W->state[i], *se = wst_state_eq(W, i, ieq);
    double Fz, M[3], P, Fx, Fy;
    qsm_stepvals sv;
    wb_qsm_step_shared(q, plan, s, W->pv + (size_t)QSM_PT_COUNT * (size_t)i, &sv);
    step_outputs(q, plan, s, se, &sv, &b->phi[(size_t)i * nb], &b->phi_mx[(size_t)i * nb],
                 &b->phi_my[(size_t)i * nb], &b->re[(size_t)i * ng], &b->term[(size_t)i * nt],
                 &Fz, M, &P, &Fx, &b->phi_in[(size_t)i * nb], &b->phi_in_mz[(size_t)i * nb],
                 &Fy, &b->phi_in_y[(size_t)i * nb]);
    Fz_out[i] = Fz;
    Fx_out[i] = Fx;
    Fy_out[i] = Fy;
    P_out[i] = P;
    for (int c = 0; c < 3; c++) M_out[3 * i + c] = M[c];
    /* global force R (0, 0, F_z); moment about the centre of mass
     * r_hinge × F + R M, both computed in the (mirrored) world */
    double Fg[3] = {Fz * s->R[2], Fz * s->R[5], Fz * s->R[8]}, Mg[3], rxF[3];
    if (inplane) /* R (F_x, 0, F_z) */
      for (int c = 0; c < 3; c++) Fg[c] += Fx * s->R[3 * c];
    if (am_pf) /* + R (0, F_y, 0) */
      for (int c = 0; c < 3; c++) Fg[c] += Fy * s->R[3 * c + 1];
    wb_matvec3(s->R, M, Mg);
    wb_cross3(&W->r_hinge[3 * i], Fg, rxF);
    for (int c = 0; c < 3; c++) Mg[c] += rxF[c];
    if (side == WB_LEFT) {
      wb_mirror_vector(Fg);
      wb_mirror_pseudovector(Mg);
    }
    for (int c = 0; c < 3; c++) {
      F_out[3 * i + c] = Fg[c];
      sum.F[c] += Fg[c];
      sum.M[c] += Mg[c];
    }
    sum.P += P;
    sum.Ppos += P > 0.0 ? P : 0.0;
    /* inertial power ω · (I ψ) about the pivot (qsm.h) */
    double Pin = 0.0;
    if (inertial) {
      double Ipsi[3];
      wb_matvec3(mass->inertia, s->psi, Ipsi);
      Pin = wb_dot3(s->omega, Ipsi);
    }
    Pin_out[i] = Pin;
    sum.Pin += Pin > 0.0 ? Pin : 0.0;
  }
  *S = sum;
  b->steps = steps;
}

wb_status wb_qsm_eval_core(wb_qsm *q, const wst_source *src, const double hinge[3],
                           int steps, wb_qsm_summary *summary, wst_tangents *tan,
                           qsm_plan *plan_out, wb_context *ctx) {
  if (!q || !wst_source_valid(src) || (!wst_source_kinematics_of(src) && tan))
    return wb_fail(ctx, WB_ERR_NULL, "wb_qsm_eval: NULL evaluator or pose source");
  q->nd = 0; /* derivatives of an earlier evaluation are stale from here on */
  q->wing_buf[WB_RIGHT].steps = q->wing_buf[WB_LEFT].steps = 0; /* none until this one's */
  if (steps < 1 || steps > q->max_steps)
    return wb_fail(ctx, WB_ERR_SIZE, "wb_qsm_eval: steps %d outside 1..%d", steps,
                   q->max_steps);
  const double h0[3] = {0, 0, 0};
  qsm_plan plan;
  wb_qsm_plan_init(q, &plan);
  wst_geometry geom;
  wb_qsm_table_geometry(q, &geom);
  wb_status st = wst_build(&q->table, src, hinge ? hinge : h0, steps, plan.point, &geom,
                           tan, ctx);
  if (st != WB_OK) return st;
  if (plan_out) *plan_out = plan;
  wb_qsm_eval_passes(q, &plan, steps, summary);
  return WB_OK;
}

void wb_qsm_eval_passes(wb_qsm *q, const qsm_plan *plan, int steps, wb_qsm_summary *summary) {
  const int mirror = q->table.wing[WB_RIGHT].mirrored;
  for (int side = 0; side < (mirror ? 1 : 2); side++)
    buf_views(q, &q->wing_buf[side], q->wing_buf[side].mem, &q->table.wing[side]);
  qsm_value_sums S = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0};
  for (int side = 0; side < (mirror ? 1 : 2); side++) value_pass(q, plan, (wb_side)side, steps, &S);
  if (mirror) mirror_left(q, steps);
  qsm_summary_of(&S, mirror, steps, summary);
}

void qsm_summary_of(const qsm_value_sums *S0, int mirror, int steps, wb_qsm_summary *summary) {
  qsm_value_sums S = *S0;
  if (mirror) {
    /* the left wing's sums are the right's mirrored: F (x, −y, z), the
     * moment a pseudovector (−x, y, −z) */
    S.F[0] *= 2.0;
    S.F[1] = 0.0;
    S.F[2] *= 2.0;
    S.M[0] = 0.0;
    S.M[1] *= 2.0;
    S.M[2] = 0.0;
    S.P *= 2.0;
    S.Ppos *= 2.0;
    S.Pin *= 2.0;
  }
  if (summary) {
    double inv = 1.0 / steps;
    summary->lift = S.F[2] * inv;
    summary->thrust = -S.F[0] * inv;
    summary->side = S.F[1] * inv;
    for (int c = 0; c < 3; c++) summary->moment[c] = S.M[c] * inv;
    summary->power = S.P * inv;
    summary->power_positive = S.Ppos * inv;
    summary->inertial_power = S.Pin * inv;
  }
}

const wb_wing_state_table *wb_qsm_state_table(const wb_qsm *q, wb_side side) {
  if (!q || (side != WB_RIGHT && side != WB_LEFT)) return NULL;
  return &q->table.wing[side];
}

const wb_qsm_wing_output *wb_qsm_output(const wb_qsm *q, wb_side side) {
  if (!q || (side != WB_RIGHT && side != WB_LEFT)) return NULL;
  return &q->wing_buf[side].out;
}

int wb_qsm_steps(const wb_qsm *q) { return q ? q->wing_buf[0].steps : 0; }

wb_status wb_qsm_features(const wb_qsm *q, wb_side side, const double **phi,
                          const double **reynolds, int *steps) {
  if (!q) return WB_ERR_NULL;
  if (side != WB_RIGHT && side != WB_LEFT) return WB_ERR_DOMAIN;
  const qsm_wing_buf *b = &q->wing_buf[side];
  if (phi) *phi = b->phi;
  if (reynolds) *reynolds = b->re;
  if (steps) *steps = b->steps;
  return b->steps > 0 ? WB_OK : WB_ERR_UNSUPPORTED;
}

wb_status wb_qsm_jacobian(const wb_qsm *q, wb_side side, double *J, wb_context *ctx) {
  if (!q || !J) return wb_fail(ctx, WB_ERR_NULL, "wb_qsm_jacobian: NULL argument");
  if (side != WB_RIGHT && side != WB_LEFT)
    return wb_fail(ctx, WB_ERR_DOMAIN, "wb_qsm_jacobian: bad side %d", (int)side);
  const qsm_wing_buf *b = &q->wing_buf[side];
  if (b->steps < 1)
    return wb_fail(ctx, WB_ERR_UNSUPPORTED, "wb_qsm_jacobian: no evaluation yet");
  const wb_model *md = q->model;
  const int nb = md->beta_count, ng = md->group_count, ncol = nb + md->gamma_count;
  for (int i = 0; i < b->steps; i++) {
    const double *phi = &b->phi[(size_t)i * nb], *re = &b->re[(size_t)i * ng];
    double *row = &J[(size_t)i * ncol];
    double fg[QSM_MAX_GROUPS], dfg[QSM_MAX_GROUPS][2], S[QSM_MAX_GROUPS];
    for (int g = 0; g < ng; g++) {
      fg[g] = qsm_factor_eval(md->groups[g].factor, md->gamma[2 * g], md->gamma[2 * g + 1],
                              re[g], dfg[g]);
      S[g] = 0.0;
    }
    for (int j = 0; j < nb; j++) {
      int g = md->terms[md->beta_term[j]].group;
      if (g < 0) {
        row[j] = phi[j];
      } else {
        row[j] = fg[g] * phi[j];
        S[g] += md->beta[j] * phi[j];
      }
    }
    for (int g = 0; g < ng; g++) {
      row[nb + 2 * g] = dfg[g][0] * S[g];
      row[nb + 2 * g + 1] = dfg[g][1] * S[g];
    }
  }
  return WB_OK;
}
