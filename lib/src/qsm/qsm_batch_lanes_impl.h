/* Private: the body of the batch's lanes path (qsm_batch_lanes.c) for one
 * vector width, included once per instruction set with LW (lanes), LISA
 * (the target attribute), LNAME(x) (the instance's name of x) and LSQRT
 * (the square root intrinsic) defined.
 * Lane l is row l of a block; every lane takes the same steps and joints,
 * only the parameters differ. The formulas are those of the single path,
 * each cited where it is written: waveform.c (App. C), frames.c (Sec. II A,
 * the chain from a constant body's frame), wing_state_table_impl.h
 * (wst_point_values: v, a, α, Wagner scale, Re at the points). */

typedef double LNAME(vd) __attribute__((vector_size(8 * LW)));
typedef long long LNAME(vl) __attribute__((vector_size(8 * LW)));
#define vd LNAME(vd)
#define vl LNAME(vl)
#define LFN __attribute__((target(LISA))) static inline

/* One wing's state on the lanes (wb_wing_state without ω_b, which is 0). */
typedef struct LNAME(vstate) {
  vd R[9], w[3], psi[3], vb[3], ab[3];
} LNAME(vstate);
#define vstate LNAME(vstate)

/* A representative point's quantities on the lanes (qsm_pointval). */
typedef struct LNAME(vflow) {
  vd speed, alpha, cos_a, sin_a;
} LNAME(vflow);
typedef struct LNAME(vpoint) {
  vd v[3], a[3], k, ve[3], re[3];
  LNAME(vflow) f, fe;
} LNAME(vpoint);
#define vpoint LNAME(vpoint)

/* Lane l of a gathered scalar: x[l * stride]. */
LFN vd LNAME(gather)(const double *x, size_t stride) {
  vd v = (vd){0};
  for (int l = 0; l < LW; l++) v[l] = x[(size_t)l * stride];
  return v;
}

/* Lane l of v into x[l * stride] for the first n lanes. */
LFN void LNAME(scatter)(vd v, double *x, size_t stride, int n) {
  for (int l = 0; l < n; l++) x[(size_t)l * stride] = v[l];
}

LFN void LNAME(vsincos)(vd x, vd *sn, vd *cs, vl *bad) {
  const vd a = (vd)((vl)x & ~(vl)(-(vd){0}));
  *bad |= ~(vl)(a < SC_LIMIT); /* NaN or beyond: the row loop */
  vd s, c;
  SINCOS_KERNEL(vd, vl, x, s, c);
  *sn = s;
  *cs = c;
}

LFN vd LNAME(vatan)(vd x) {
  vd r;
  ATAN_KERNEL(vd, vl, x, r);
  return r;
}

LFN vd LNAME(vsqrt)(vd x) { return (vd)LSQRT(x); }

LFN vd LNAME(vabs)(vd x) { return (vd)((vl)x & ~(vl)(-(vd){0})); }

/* A waveform's first parameters and shape constants, and a body frame's
 * vectors, on the lanes (gathered once per block). */
typedef struct LNAME(vwave) {
  vd p[LANES_NP], c[3]; /* c[2] = 1 / c[0] */
} LNAME(vwave);
#define vwave LNAME(vwave)
typedef struct LNAME(vframe) {
  vd R[9], wbw[3], pbw[3], vg[3], ag[3];
} LNAME(vframe);
#define vframe LNAME(vframe)

/* The angle jet (θ, θ̇, θ̈) of angle a of wing `side` at phases s (sn, cs:
 * sin s, cos s) into P[3a .. 3a + 2], scale (1, ω, ω²). The paper families
 * on the lanes (waveform.c), any other family row by row. */
LFN void LNAME(angle_jet)(const lanes_wave *wv, const vwave *vw, int a, vd s, vd sn, vd cs,
                          vd om, vd *P, vl *bad) {
  vd g0, g1, g2;
  const vd p0 = vw->p[0], p1 = vw->p[1];
  switch (wv->kind) {
  case LANES_WAVE_POSITIONAL: {
    /* App. C θ_pos = A R(s + π/2; K), R = asin(K sin x) / asin K, with
     * sin x = cos s, cos x = −sin s; asin u = atan(u / sqrt(1 − u²)) */
    const vd K = vw->p[2], iFK = vw->c[2]; /* 1 / F(K) */
    const vd sx = cs, cx = -sn, u = K * sx;
    const vd r = 1.0 / LNAME(vsqrt)((1.0 - u) * (1.0 + u));
    const vd F0 = LNAME(vatan)(u * r), F2 = u * r * r * r;
    const vd q1 = K * cx, q2 = -K * sx;
    g0 = p1 * (F0 * iFK) + p0;
    g1 = p1 * (r * q1 * iFK);
    g2 = p1 * ((F2 * q1 * q1 + r * q2) * iFK);
    break;
  }
  case LANES_WAVE_ELEVATION0: /* App. C θ_ele, m = 0: A sin s */
    g0 = p1 * sn + p0;
    g1 = p1 * cs;
    g2 = p1 * -sn;
    break;
  case LANES_WAVE_FEATHERING: {
    /* App. C θ_fea = A K(φ) (φ sin x + (1 − φ) sin 3x), x = s + δ */
    const vd phi = vw->p[2], K = vw->c[0];
    vd sx = sn, cx = cs;
    if (wv->phase) LNAME(vsincos)(s + vw->p[3], &sx, &cx, bad);
    const vd c3 = cx * (4.0 * cx * cx - 3.0), s3 = sx * (3.0 - 4.0 * sx * sx);
    const vd AK = p1 * K, q = 1.0 - phi;
    g0 = AK * (phi * sx + q * s3) + p0;
    g1 = AK * (phi * cx + q * (3.0 * c3));
    g2 = AK * (phi * -sx + q * (-9.0 * s3));
    break;
  }
  case LANES_WAVE_CONSTANT:
    g0 = p0;
    g1 = g2 = p0 * 0.0;
    break;
  default:
    for (int l = 0; l < LW; l++) {
      double g[4];
      wb_waveform_eval(wv->w[l], s[l], g, NULL);
      g0[l] = g[0];
      g1[l] = g[1];
      g2[l] = g[2];
    }
    break;
  }
  P[3 * a] = g0;
  P[3 * a + 1] = om * g1;
  P[3 * a + 2] = om * om * g2;
}

/* Wing joint k (positional about x, elevation about z, feathering about
 * y; frames.c CHAIN[4..6]): v ← Q_kᵀ v on the cyclic successors j, l. */
LFN void LNAME(turn)(vd c, vd s, int j, int l, vd *v) {
  const vd vj = v[j], vl_ = v[l];
  v[j] = c * vj + s * vl_;
  v[l] = c * vl_ - s * vj;
}

/* The state from side's body frame through the three wing joints of pose P
 * (frames.c framed_plain, a body at rest); rates_only: ω, v_b alone. c, s
 * receive the joints' cosines and sines, those of the joints in reuse
 * (bit k: joint k's angle is the same, the left wing's shared angles) are
 * given. */
LFN void LNAME(wing_state)(const vframe *f, const vd *P, int rates_only, vstate *st, vl *bad,
                           vd c[3], vd s[3], unsigned reuse) {
  static const int AXIS[3] = {0, 2, 1};
  vd w[3], p[3], vg[3], ag[3];
  for (int i = 0; i < 3; i++) {
    w[i] = f->wbw[i];
    p[i] = f->pbw[i];
    vg[i] = f->vg[i];
    ag[i] = f->ag[i];
  }
  /* unrolled: the joints' axes constant, the vectors in registers */
#pragma GCC unroll 3
  for (int k = 0; k < 3; k++) {
    const int a = AXIS[k], j = (a + 1) % 3, l = (a + 2) % 3;
    const vd rate = P[3 * k + 1], acc = P[3 * k + 2];
    if (!(reuse & (1u << k))) LNAME(vsincos)(P[3 * k], &s[k], &c[k], bad);
    /* Ω, Ψ carried over the joint (frames.c chain_rates_more) */
    LNAME(turn)(c[k], s[k], j, l, w);
    LNAME(turn)(c[k], s[k], j, l, p);
    p[j] += w[l] * rate;
    p[l] -= w[j] * rate;
    p[a] += acc;
    w[a] += rate;
    LNAME(turn)(c[k], s[k], j, l, vg);
    if (!rates_only) LNAME(turn)(c[k], s[k], j, l, ag);
  }
  for (int i = 0; i < 3; i++) {
    st->w[i] = w[i];
    st->vb[i] = vg[i];
    st->psi[i] = p[i];
    st->ab[i] = ag[i];
  }
  if (rates_only) return;
  for (int i = 0; i < 9; i++) st->R[i] = f->R[i];
#pragma GCC unroll 3
  for (int k = 0; k < 3; k++) { /* R ← R Q_k (frames.c rot_right_multiply) */
    const int a = AXIS[k], j = (a + 1) % 3, l = (a + 2) % 3;
    for (int r = 0; r < 3; r++) {
      const vd x = st->R[3 * r + j], y = st->R[3 * r + l];
      st->R[3 * r + j] = c[k] * x + s[k] * y;
      st->R[3 * r + l] = c[k] * y - s[k] * x;
    }
  }
}

/* wb_wing_state of lane l for the first n lanes (ω_b = 0); ω_b,w and ω_b,
 * which the value pass does not read, in lane `posed` alone (the table that
 * stays the evaluator's). */
LFN void LNAME(store_state)(const vstate *st, int rates_only, wb_wing_state *const *dst, int n,
                            int posed) {
  if (posed >= 0)
    for (int i = 0; i < 3; i++) {
      dst[posed]->omega_bw[i] = st->w[i][posed];
      dst[posed]->omega_b[i] = 0.0;
    }
  for (int l = 0; l < n; l++) {
    wb_wing_state *o = dst[l];
    if (!o) continue; /* a lane without a table (lanes_vpass) */
    for (int i = 0; i < 3; i++) {
      o->omega[i] = st->w[i][l];
      o->v_b[i] = st->vb[i][l];
      if (rates_only) continue;
      o->psi[i] = st->psi[i][l];
      o->a_b[i] = st->ab[i][l];
    }
    if (!rates_only)
      for (int i = 0; i < 9; i++) o->R[i] = st->R[i][l];
  }
}

/* v = v_b + ω × p at p = (x, y, 0) (qsm_point_va). */
LFN void LNAME(point_v)(const vstate *s, double x, double y, vd v[3]) {
  v[0] = s->vb[0] + -s->w[2] * y;
  v[1] = s->vb[1] + s->w[2] * x;
  v[2] = s->vb[2] + (s->w[0] * y - s->w[1] * x);
}

/* qsm_flow_ex on the lanes: speed, α (with_alpha; u = 0: atan2's ±π/2 or
 * the signed zero), cos α, sin α. */
LFN void LNAME(flow)(const vd v[3], int sp, int with_alpha, vd out[4]) {
  const vd u = LNAME(vabs)(v[sp]), zero = (vd){0};
  const vd speed = LNAME(vsqrt)(u * u + v[2] * v[2]);
  out[0] = speed;
  if (with_alpha) {
    const vl pos = (vl)(u > 0.0), vz0 = (vl)(v[2] == 0.0);
    const vd at = LNAME(vatan)(SEL(vd, vl, pos, -v[2] / u, zero));
    const vd half = (vd)(((vl)(zero + ATAN_PIO2)) | ((vl)(-v[2]) & (vl)(-zero)));
    out[1] = SEL(vd, vl, pos, at, SEL(vd, vl, vz0, -v[2], half));
  } else {
    out[1] = zero;
  }
  /* u / speed and −v_z / speed as products with one reciprocal (within an
   * ulp of the quotients) */
  const vl moving = (vl)(speed > 0.0);
  const vd inv = 1.0 / speed;
  out[2] = SEL(vd, vl, moving, u * inv, zero + 1.0);
  out[3] = SEL(vd, vl, moving, -v[2] * inv, zero);
}

/* The point quantities need[pt] of one step (wst_point_values) into vp[pt]
 * and pv[l] of the first n lanes (NULL: none). */
LFN void LNAME(points)(const wst_geometry *g, const unsigned *need, const vstate *s,
                       const vstate *se, qsm_pointval *const *pv, int n, vpoint *vp) {
  for (int pt = 0; pt < QSM_PT_COUNT; pt++) {
    const unsigned nd = need[pt];
    if (!nd) continue;
    const double x = g->p[pt][0], y = g->p[pt][1];
    const int sp = pt >= QSM_PT_TC_SP;
    vd v[3], a[3], f[4], fe[4], ve[3], k = (vd){0}, re[3] = {(vd){0}, (vd){0}, (vd){0}};
    LNAME(point_v)(s, x, y, v);
    if (nd & QSM_NEED_ACC) {
      /* a_b + ψ × p + ω × (ω × p) (Sec. II A) */
      const vd *w = s->w, *ps = s->psi;
      const vd wx = -w[2] * y, wy = w[2] * x, wz = w[0] * y - w[1] * x;
      a[0] = s->ab[0] - ps[2] * y + (w[1] * wz - w[2] * wy);
      a[1] = s->ab[1] + ps[2] * x + (w[2] * wx - w[0] * wz);
      a[2] = s->ab[2] + ps[0] * y - ps[1] * x + (w[0] * wy - w[1] * wx);
      /* Wagner scale sign(a) sqrt(L |a|) (App. D) */
      const vd ai = a[sp], L = (vd){0} + (sp ? g->length : g->mean_chord);
      const vd sg = SEL(vd, vl, (vl)(ai > 0.0), (vd){0} + 1.0, (vd){0}) -
                    SEL(vd, vl, (vl)(ai < 0.0), (vd){0} + 1.0, (vd){0});
      k = sg * LNAME(vsqrt)(L * LNAME(vabs)(ai));
    }
    if (nd & QSM_NEED_FLOW) LNAME(flow)(v, sp, (nd & QSM_NEED_ALPHA) != 0, f);
    if (nd & QSM_NEED_EQ) {
      LNAME(point_v)(se, x, y, ve);
      LNAME(flow)(ve, sp, (nd & QSM_NEED_ALPHA_EQ) != 0, fe);
    }
    /* Re, Re_x, Re_y (wst_reynolds_of); the point's in-plane one is its
     * flow's speed (|v_i|² = v_i², the same bits) */
    for (int r = 0; r < 3; r++) {
      if (!(nd & (QSM_NEED_RE << r))) continue;
      if ((nd & QSM_NEED_FLOW) && r == (sp ? QSM_RE_Y : QSM_RE_X))
        re[r] = f[0] * g->kre;
      else if (r == QSM_RE_TOTAL)
        re[r] = LNAME(vsqrt)(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) * g->kre;
      else
        re[r] = LNAME(vsqrt)(v[r == QSM_RE_X ? 0 : 1] * v[r == QSM_RE_X ? 0 : 1] + v[2] * v[2]) *
                g->kre;
    }
    vpoint *V = &vp[pt];
    for (int c = 0; c < 3; c++) {
      V->v[c] = v[c];
      V->a[c] = (nd & QSM_NEED_ACC) ? a[c] : (vd){0};
      V->ve[c] = (nd & QSM_NEED_EQ) ? ve[c] : (vd){0};
      V->re[c] = re[c];
    }
    V->k = k;
    if (nd & QSM_NEED_FLOW) V->f = (LNAME(vflow)){f[0], f[1], f[2], f[3]};
    if (nd & QSM_NEED_EQ) V->fe = (LNAME(vflow)){fe[0], fe[1], fe[2], fe[3]};
    for (int l = 0; l < n; l++) {
      if (!pv[l]) continue;
      qsm_pointval *o = &pv[l][pt];
      for (int c = 0; c < 3; c++) o->v[c] = v[c][l];
      if (nd & QSM_NEED_ACC) {
        for (int c = 0; c < 3; c++) o->a[c] = a[c][l];
        o->k = k[l];
      }
      if (nd & QSM_NEED_FLOW) o->f = (qsm_flow){f[0][l], f[1][l], f[2][l], f[3][l]};
      if (nd & QSM_NEED_EQ) {
        for (int c = 0; c < 3; c++) o->ve[c] = ve[c][l];
        o->fe = (qsm_flow){fe[0][l], fe[1][l], fe[2][l], fe[3][l]};
      }
      for (int r = 0; r < 3; r++)
        if (nd & (QSM_NEED_RE << r)) o->re[r] = re[r][l];
    }
  }
}

/* ---- the value pass on the lanes (lanes_vpass): the fused kernels of
 * qsm_terms.c (kernel_conventional, kernel_data_driven) and the step sums of
 * qsm_eval.c (step_outputs, value_pass), their arithmetic shared through
 * qsm/qsm_formulas.h ---- */

/* The C_L basis at α (qsm_cl_basis). */
LFN void LNAME(cl_basis)(vd alpha, vd cl[2]) {
  const vd a = LNAME(vabs)(alpha), zero = (vd){0};
  const vd sg = SEL(vd, vl, (vl)(alpha < 0.0), zero - 1.0, zero + 1.0);
  cl[0] = QSM_CL0(a, sg);
  cl[1] = QSM_CL1(a, sg);
}

/* Slot j of the features: the triple of shape (I0, Ix, Iy) scaled by k
 * (qsm_shape). */
LFN void LNAME(put_shape)(vd *F, int j, vd k, vd I0, vd Ix, vd Iy) {
  F[j] = QSM_SHAPE_F(k, I0);
  F[QSM_MAX_BETA + j] = QSM_SHAPE_MX(k, Iy);
  F[2 * QSM_MAX_BETA + j] = QSM_SHAPE_MY(k, Ix);
}

LFN void LNAME(put3)(vd *F, int j, vd f, vd mx, vd my) {
  F[j] = f;
  F[QSM_MAX_BETA + j] = mx;
  F[2 * QSM_MAX_BETA + j] = my;
}

/* One direction's translational and rotational terms: tc (parts), tc_Wg,
 * td (parts), td_Wg, rc (parts), rc_Wg, rd from slot j on; parts: the
 * velocity parts of tc, td (QSM_PART_ALL alone or bd, cp, fl), rc_wg: the
 * data-driven list (rc bd, fl and rc_Wg) or the conventional (rc, rd after
 * td_Wg). Slot order as kernel_conventional / kernel_dd_side. */
LFN void LNAME(trans_rot)(const lanes_vp *c, int sp, const vstate *s, const vstate *se,
                          const vpoint *pt, vd quad[2][4][3], vd *F, int j, int dd) {
  const qsm_moments *m = c->m;
  const double rho = c->rho;
  const vd one = (vd){0} + 1.0, xc = (vd){0} + c->xc, yc = (vd){0} + c->yc;
  const vpoint *Pc = &pt[sp ? QSM_PT_TC_SP : QSM_PT_TC], *Pd = &pt[sp ? QSM_PT_TD_SP : QSM_PT_TD];
  const vpoint *Pw = &pt[sp ? QSM_PT_WG_SP : QSM_PT_WG];
  vd cl[2], cle[2], clw[2];
  LNAME(cl_basis)(Pc->f.alpha, cl);
  const vd k0 = QSM_TC_K(rho, cl[0], Pc->f.cos_a), k1 = QSM_TC_K(rho, cl[1], Pc->f.cos_a);
  const vd kd = QSM_TD_K(rho, Pd->f.sin_a);
  static const int PARTS_DD[3] = {QSM_PART_BD, QSM_PART_CP, QSM_PART_FL};
  const int np = dd ? 3 : 1;
  /* tc by part (App. B, App. D) */
  for (int p = 0; p < np; p++) {
    const vd *I = quad[sp][dd ? PARTS_DD[p] : QSM_PART_ALL];
    LNAME(put_shape)(F, j + 2 * p, k0, I[0], I[1], I[2]);
    LNAME(put_shape)(F, j + 2 * p + 1, k1, I[0], I[1], I[2]);
  }
  j += 2 * np;
  /* tc_Wg */
  const vd S = QSM_WG_S(rho, Pw->k, m->M00);
  LNAME(cl_basis)(Pw->f.alpha, clw);
  LNAME(cl_basis)(Pw->fe.alpha, cle);
  for (int q = 0; q < 2; q++)
    LNAME(put_shape)(F, j + q, QSM_TC_WG_K(S, Pw->f, Pw->fe, clw[q], cle[q]), one, xc, yc);
  j += 2;
  /* td by part, td_Wg */
  for (int p = 0; p < np; p++) {
    const vd *I = quad[sp][dd ? PARTS_DD[p] : QSM_PART_ALL];
    LNAME(put_shape)(F, j + p, kd, I[0], I[1], I[2]);
  }
  j += np;
  LNAME(put_shape)(F, j++, QSM_TD_WG_K(S, Pw->f, Pw->fe), one, xc, yc);
  /* rc (feat_rc): c_b = ∓ρ ω v_b, c_f = ±ρ ω ω_z; bd and fl apart in the
   * data-driven list */
  const vd *w = s->w, *vb = s->vb, zero = (vd){0};
  const vd cb = sp ? rho * w[0] * vb[1] : -rho * w[1] * vb[0];
  const vd cf = sp ? rho * w[0] * w[2] : rho * w[1] * w[2];
  const int nrc = dd ? 2 : 1;
  for (int p = 0; p < nrc; p++) {
    const vd b_ = dd && p == 1 ? zero : cb, f_ = dd && p == 0 ? zero : cf;
    if (!sp)
      LNAME(put3)(F, j + p, QSM_RC_F(b_, f_, m->S_c, m->S_cy), QSM_RC_M(b_, f_, m->S_cy, m->S_cyy),
                  QSM_RC_MY(b_, f_, m->S_xmc, m->S_xmcy));
    else
      LNAME(put3)(F, j + p, QSM_RC_F(b_, f_, m->S_s, m->S_sx), QSM_RC_M(b_, f_, m->S_yms, m->S_ymsx),
                  QSM_RC_MY(b_, f_, m->S_sx, m->S_sxx));
  }
  j += nrc;
  if (dd) { /* rc_Wg (App. D) */
    const vd *we = se->w;
    if (!sp)
      LNAME(put_shape)(F, j++, QSM_RC_WG_K(rho, we[1], w[1], Pw->k), zero + m->S_c,
                       zero + m->S_xmc, zero + m->S_cy);
    else
      LNAME(put_shape)(F, j++, QSM_RC_WG_K(rho, we[0], w[0], Pw->k), zero + m->S_s,
                       zero + m->S_sx, zero + m->S_yms);
  }
  /* rd */
  if (!sp)
    LNAME(put_shape)(F, j, QSM_RD_K(rho, w[1], LNAME(vabs)(w[1])), zero + m->S_xabsx,
                     zero + m->S_xxabsx, zero + m->S_yxabsx);
  else
    LNAME(put_shape)(F, j, QSM_RD_K(rho, w[0], LNAME(vabs)(w[0])), zero + m->S_yabsy,
                     zero + m->S_xyabsy, zero + m->S_yyabsy);
}

/* One wing's step on the lanes: the dynamic-pressure integrals, the
 * Reynolds factors, the features of the fused kernel, F_z, M_x, M_y, the
 * power and the global force and moment (qsm_eval.c value_pass; left: the
 * mirrored world). out: F[3], M[3], P, P⁺, P_in⁺ of the step. */
LFN void LNAME(vstep)(const lanes_vp *c, const vstate *s, const vstate *se, const vpoint *pt,
                      const vd rh[3], int left, vd out[LANES_ACC_N]) {
  const qsm_plan *pl = c->pl;
  const wb_model *md = c->md;
  const vd zero = (vd){0};
  vd quad[2][4][3];
  for (int sp = 0; sp < 2; sp++) {
    const unsigned parts = pl->quad[sp];
    if (!parts) continue;
    /* quad_form */
    const vd *w = s->w, *vb = s->vb;
    const vd a0 = sp ? vb[1] : vb[0], b0 = sp ? w[2] : zero, c0 = sp ? zero : -w[2];
    const vd a1 = vb[2], b1 = -w[1], c1 = w[0];
    vd k[6];
    QSM_QUAD_FORM(k, a0, b0, c0, a1, b1, c1);
    for (int n = 0; n < 3; n++) {
      const double *W = c->W[n];
      if (parts & (1u << QSM_PART_ALL)) quad[sp][QSM_PART_ALL][n] = QSM_QUAD_ALL(k, W);
      if (parts & (1u << QSM_PART_BD)) quad[sp][QSM_PART_BD][n] = QSM_QUAD_BD(k, W);
      if (parts & (1u << QSM_PART_CP)) quad[sp][QSM_PART_CP][n] = QSM_QUAD_CP(k, W);
      if (parts & (1u << QSM_PART_FL)) quad[sp][QSM_PART_FL][n] = QSM_QUAD_FL(k, W);
    }
  }
  /* Reynolds factors (App. B): lane by lane, as wb_qsm_step_shared */
  vd fg[QSM_FG_ONE + 1];
  for (int g = 0; g <= QSM_FG_ONE; g++) fg[g] = zero + 1.0;
  for (int k = 0; k < pl->nfg_live; k++) {
    const int g = pl->fg_live[k];
    for (int l = 0; l < LW; l++)
      fg[g][l] = qsm_factor_eval(md->groups[g].factor, md->gamma[2 * g], md->gamma[2 * g + 1],
                                 pt[pl->group_point[g]].re[pl->group_re[g]][l], NULL);
  }
  /* features (f, mx, my by slot) */
  vd F[3 * QSM_MAX_BETA];
  const vd xc = zero + c->xc, yc = zero + c->yc;
  LNAME(put3)(F, 0, zero + 1.0, yc, -xc); /* b0 */
  const int dd = pl->kernel == QSM_KERNEL_DATA_DRIVEN;
  LNAME(trans_rot)(c, 0, s, se, pt, quad, F, 1, dd);
  /* am: −π/4 ρ (a_bz S + (ψ_x + ω_y ω_z) S_y), π/4 ρ ψ_y (am_features) */
  const int ja = dd ? 17 : 9;
  const qsm_moments *m = c->m;
  const double ka = -0.25 * WB_PI * c->rho;
  const vd az = s->ab[2], kz = s->psi[0] + s->w[1] * s->w[2];
  LNAME(put3)(F, ja, QSM_AM_TRANS(ka, az, kz, m->S_c, m->S_cy),
              QSM_AM_TRANS(ka, az, kz, m->S_cy, m->S_cyy),
              QSM_AM_TRANS(-ka, az, kz, m->S_xmc, m->S_xmcy));
  LNAME(put_shape)(F, ja + 1, QSM_AM_ROT_K(c->rho, s->psi[1]), zero + m->S_xmc,
                   zero + m->S_xmxmc, zero + m->S_xmcy);
  if (dd) LNAME(trans_rot)(c, 1, s, se, pt, quad, F, 19, 1);
  /* F_z = β0 + Σ_g f_Re,g Σ β_j φ_j (Eq. conventional_QSM / new_QSM), the
   * live terms in model order (step_outputs) */
  vd Fz = zero, Mx = zero, My = zero;
  for (int k = 0; k < pl->nlive; k++) {
    const qsm_term_sum *ts = &pl->live[k];
    const double *b = md->beta + ts->j0;
    const vd *pf = F + ts->j0, *px = F + QSM_MAX_BETA + ts->j0, *py = F + 2 * QSM_MAX_BETA + ts->j0;
    vd sum, smx, smy;
    QSM_BETA_SUM(sum, smx, smy, ts->n, b, pf, px, py);
    Fz += fg[ts->fg] * sum;
    Mx += fg[ts->fg] * smx;
    My += fg[ts->fg] * smy;
  }
  const vd P = QSM_POWER(Fz, s->vb, s->w, Mx, My);
  /* global force R (0, 0, F_z), moment r_hinge × F + R M */
  const vd *R = s->R, M[3] = {Mx, My, zero};
  vd Fg[3] = {Fz * R[2], Fz * R[5], Fz * R[8]}, Mg[3], rxF[3];
  QSM_MATVEC3(R, M, Mg);
  QSM_CROSS3(rh, Fg, rxF);
  for (int i = 0; i < 3; i++) Mg[i] += rxF[i];
  if (left) { /* wb_mirror_vector, wb_mirror_pseudovector */
    Fg[1] = -Fg[1];
    Mg[0] = -Mg[0];
    Mg[2] = -Mg[2];
  }
  vd Pin = zero;
  if (c->inertia) { /* ω · (I ψ) about the pivot */
    vd Ipsi[3];
    QSM_MATVEC3(c->inertia, s->psi, Ipsi);
    Pin = QSM_DOT3(s->w, Ipsi);
  }
  for (int i = 0; i < 3; i++) {
    out[i] = Fg[i];
    out[3 + i] = Mg[i];
  }
  out[6] = P;
  out[7] = SEL(vd, vl, (vl)(P > 0.0), P, zero);
  out[8] = SEL(vd, vl, (vl)(Pin > 0.0), Pin, zero);
}

/* The sums of the value pass on the lanes: S += x (qsm_eval.c value_pass). */
LFN void LNAME(vsum)(vd S[LANES_ACC_N], const vd *x) {
  for (int i = 0; i < LANES_ACC_N; i++) S[i] += x[i];
}

/* The tables tb[0 .. b->n) of the block's rows: per step the states at t
 * and t_eq = t − T/8 of each computed wing, the pivots and the point
 * quantities; the times, the poses' wing slots and ω_b,w, ω_b of the
 * states in lane b->posed alone (the other rows' value passes read none of
 * them, and their tables are the lanes' scratch). With vp (lanes_vpass)
 * the rows other than b->posed get no table: their value pass runs here,
 * step by step, into vp->S. Returns 0 when a lane met a non-finite pose or
 * a phase beyond the sincos range (the block then goes to the row loop,
 * which reports or handles it). */
__attribute__((target(LISA))) static int LNAME(build)(const lanes_block *b, wst_table *tb,
                                                      int steps, double t0,
                                                      const unsigned *need,
                                                      const wst_geometry *g, lanes_vp *vp) {
  const vd f = LNAME(gather)(&b->freq[0], 1);
  const vd T = 1.0 / f, om = WB_TWO_PI * f;
  vl bad = (vl){0};
  const int n = b->n;
  vwave vw[2][3];
  vframe vf[2];
  for (int side = 0; side < b->nsides; side++) {
    for (int a = 0; a < 3; a++) {
      const lanes_wave *wv = &b->wave[side][a];
      for (int j = 0; j < LANES_NP; j++) vw[side][a].p[j] = LNAME(gather)(wv->p + j, LANES_NP);
      for (int j = 0; j < 2; j++) vw[side][a].c[j] = LNAME(gather)(wv->c + j, LANES_NP);
      vw[side][a].c[2] = 1.0 / vw[side][a].c[0];
    }
    const double *d = b->frame[side].d;
    for (int i = 0; i < 9; i++) vf[side].R[i] = LNAME(gather)(d + LANES_FR_R + i, LANES_FRAME_N);
    for (int i = 0; i < 3; i++) {
      vf[side].wbw[i] = LNAME(gather)(d + LANES_FR_WBW + i, LANES_FRAME_N);
      vf[side].pbw[i] = LNAME(gather)(d + LANES_FR_PBW + i, LANES_FRAME_N);
      vf[side].vg[i] = LNAME(gather)(d + LANES_FR_VG + i, LANES_FRAME_N);
      vf[side].ag[i] = LNAME(gather)(d + LANES_FR_AG + i, LANES_FRAME_N);
    }
  }
  /* the value pass on the lanes: the sums, and the hinge positions */
  vd S[LANES_ACC_N], rh[2][3];
  for (int k = 0; k < LANES_ACC_N; k++) S[k] = (vd){0};
  for (int side = 0; side < b->nsides; side++)
    for (int c = 0; c < 3; c++)
      rh[side][c] = LNAME(gather)(&b->r_hinge[0][side][c], (size_t)(2 * 3));
  for (int i = 0; i < steps; i++) {
    const vd t = t0 + (double)i * T / (double)steps;
    vstate st[2][2]; /* [e][side] */
    for (int e = 0; e < 2; e++) {
      const vd te = e ? t - 0.125 * T : t, s = om * te;
      vd sn, cs, P[2][9], jc[2][3], js[2][3];
      LNAME(vsincos)(s, &sn, &cs, &bad);
      for (int side = 0; side < b->nsides; side++) {
        for (int a = 0; a < 3; a++) {
          if (side && (b->shared & (1u << a))) {
            for (int r = 0; r < 3; r++) P[1][3 * a + r] = P[0][3 * a + r];
            jc[1][a] = jc[0][a];
            js[1][a] = js[0][a];
          } else
            LNAME(angle_jet)(&b->wave[side][a], &vw[side][a], a, s, sn, cs, om, P[side], &bad);
        }
        for (int r = 0; r < 9; r++) {
          /* a finite double's exponent is not all ones */
          bad |= ((vl)P[side][r] & (vl)((vd){0} + __builtin_inf())) ==
                 (vl)((vd){0} + __builtin_inf());
        }
        LNAME(wing_state)(&vf[side], P[side], e, &st[e][side], &bad, jc[side], js[side],
                          side ? b->shared & 7u : 0u);
        wb_wing_state *dst[LW];
        for (int l = 0; l < n; l++) {
          struct wb_wing_state_table *w = &tb[l].wing[side];
          dst[l] = NULL;
          if (vp && l != b->posed) continue; /* no table: the lanes' value pass */
          dst[l] = e ? &w->state_eq[i] : &w->state[i];
          if (e) continue;
          for (int c = 0; c < 3; c++) w->r_hinge[3 * i + c] = b->r_hinge[l][side][c];
          if (l != b->posed) continue; /* the times and poses: the value pass reads neither */
          w->t[i] = t[l];
          double *pose = w->pose + (size_t)WB_POSE_N * (size_t)i;
          for (int r = 0; r < 9; r++) pose[r] = P[side][r][l];
          memcpy(pose + WB_POSE_SP, b->body[l] + WB_POSE_SP,
                 sizeof(double) * (WB_POSE_N - WB_POSE_SP));
        }
        LNAME(store_state)(&st[e][side], e, dst, n, b->posed);
      }
    }
    for (int side = 0; side < b->nsides; side++) {
      qsm_pointval *pv[LW];
      vpoint vpt[QSM_PT_COUNT];
      for (int l = 0; l < n; l++)
        pv[l] = vp && l != b->posed ? NULL
                                    : tb[l].wing[side].pv + (size_t)QSM_PT_COUNT * (size_t)i;
      LNAME(points)(g, need, &st[0][side], &st[1][side], pv, n, vpt);
      if (!vp) continue;
      /* the right wing's steps summed as they come, the left wing's after
       * them (value_pass's order) */
      vd x[LANES_ACC_N];
      LNAME(vstep)(vp, &st[0][side], &st[1][side], vpt, rh[side], side, x);
      if (side == 0)
        LNAME(vsum)(S, x);
      else
        memcpy(vp->acc + (size_t)i * LANES_ACC_N * LW, x, sizeof x);
    }
  }
  if (vp) {
    for (int i = 0; b->nsides == 2 && i < steps; i++) {
      vd x[LANES_ACC_N];
      memcpy(x, vp->acc + (size_t)i * LANES_ACC_N * LW, sizeof x);
      LNAME(vsum)(S, x);
    }
    for (int l = 0; l < n; l++) {
      qsm_value_sums *o = &vp->S[l];
      for (int c = 0; c < 3; c++) {
        o->F[c] = S[c][l];
        o->M[c] = S[3 + c][l];
      }
      o->P = S[6][l];
      o->Ppos = S[7][l];
      o->Pin = S[8][l];
    }
  }
  long long any = 0;
  for (int l = 0; l < n; l++) any |= bad[l];
  return !any;
}

#undef vstate
#undef vwave
#undef vframe
#undef vd
#undef vl
#undef LFN
