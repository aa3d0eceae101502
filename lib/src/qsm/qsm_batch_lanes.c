/* Batch evaluation across rows (qsm.h wb_qsm_batch_lanes): a block of 4
 * (AVX2 + FMA) or 8 (AVX-512F) rows builds its wing-state tables together,
 * one row per SIMD lane -- at each step the rows share t's place in the
 * wingbeat, the insect and the kinematics' structure, only the parameters
 * differ. The value pass of the rows other than the batch's last runs on
 * the lanes as well where lanes_vpass takes the model (their summaries
 * alone, no per-row table); the last row's, and every row's of another
 * model, on its own table (wb_qsm_eval_passes). The tables hold the numbers of the single path up
 * to the rounding of the vector sine, cosine and arctangent (Cephes,
 * ~2e-16 relative, numerics/vmath_kernels.h) and of asin u written as
 * atan(u / sqrt(1 − u²)). Covered: parametric kinematics whose body
 * channels are all constant and leave the body at rest (no roll, pitch or
 * yaw: the chain starts from one wb_body_frame per row and side); any
 * waveform family (the paper's positional, elevation of mode 0 and
 * feathering, and constants, on the lanes; the others row by row inside
 * the lanes' step). Anything else, and a block whose rows a lane cannot
 * take (a turning body, a failing parameter vector, rows that differ in
 * mirror symmetry, a non-finite pose), runs the row loop (qsm_batch.c). */
#include <stdlib.h>
#include <string.h>

#include "numerics/vmath.h"
#include "numerics/vmath_kernels.h"
#include "qsm/qsm_batch_lanes.h"

#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__))
#define LANES_X86 1
#else
#define LANES_X86 0
#endif

enum { LANES_MAX = 8, LANES_NP = 4 };
/* A body frame's values per lane: R, ω_b,w, ψ_b,w, v_g, a_g. */
enum {
  LANES_FR_R = 0,
  LANES_FR_WBW = 9,
  LANES_FR_PBW = 12,
  LANES_FR_VG = 15,
  LANES_FR_AG = 18,
  LANES_FRAME_N = 21
};

typedef enum lanes_wave_kind {
  LANES_WAVE_OTHER = 0, /* wb_waveform_eval row by row */
  LANES_WAVE_CONSTANT,
  LANES_WAVE_POSITIONAL,
  LANES_WAVE_ELEVATION0,
  LANES_WAVE_FEATHERING
} lanes_wave_kind;

/* One wing angle's waveform on the lanes: the first LANES_NP parameters
 * and the shape constants of each row (lane l at l * LANES_NP). */
typedef struct lanes_wave {
  lanes_wave_kind kind;
  int phase; /* feathering with a phase δ ≠ 0 in some row */
  double p[LANES_MAX * LANES_NP], c[LANES_MAX * LANES_NP];
  const wb_waveform *w[LANES_MAX];
} lanes_wave;

typedef struct lanes_frame {
  double d[LANES_MAX * LANES_FRAME_N];
} lanes_frame;

/* What the lanes of a block read (rows beyond n repeat the last row). */
typedef struct lanes_block {
  int n, nsides;
  int posed; /* the lane whose table keeps its poses (the batch's last row), or −1 */
  unsigned shared; /* angles the left wing takes from the right */
  double freq[LANES_MAX];
  lanes_wave wave[2][3];
  lanes_frame frame[2];
  const double *body[LANES_MAX]; /* the pose template of each row */
  double r_hinge[LANES_MAX][2][3];
} lanes_block;

/* The value pass on the lanes (lanes_vpass): what the step reads of the
 * evaluator, the left wing's per-step sums (value_pass adds them after the
 * right wing's) and the rows' sums. */
enum { LANES_ACC_N = 9 }; /* F[3], M[3], P, P⁺, P_in⁺ */
typedef struct lanes_vp {
  const qsm_moments *m;
  const wb_model *md;
  const qsm_plan *pl;
  double rho, xc, yc, W[3][6];
  const double *inertia; /* NULL: no wing mass */
  double *acc;           /* steps × LANES_ACC_N × lanes */
  qsm_value_sums S[LANES_MAX];
} lanes_vp;

#if LANES_X86
#include <immintrin.h>

#define LW 8
#define LSQRT(x) _mm512_sqrt_pd((__m512d)(x))
#define LISA "avx512f"
#define LNAME(x) x##_avx512
#include "qsm/qsm_batch_lanes_impl.h"
#undef LW
#undef LISA
#undef LNAME
#undef LSQRT
#define LW 4
#define LSQRT(x) _mm256_sqrt_pd((__m256d)(x))
#define LISA "avx2,fma"
#define LNAME(x) x##_avx2
#include "qsm/qsm_batch_lanes_impl.h"
#undef LW
#undef LISA
#undef LNAME
#undef LSQRT
#endif

/* The row tables of a block, kept by the evaluator from one batch to the
 * next (allocating and zeroing them was ~8% of a batch of 64). */
struct qsm_lanes_tables {
  wst_table tb[LANES_MAX];
  double *acc; /* lanes_vp.acc */
};

void qsm_batch_lanes_free(struct qsm_lanes_tables *t) {
  if (!t) return;
  for (int l = 0; l < LANES_MAX; l++) wst_free(&t->tb[l]);
  free(t->acc);
  free(t);
}

/* q->lanes, made on first use; NULL when out of memory. */
static struct qsm_lanes_tables *lanes_tables(wb_qsm *q) {
  if (q->lanes) return q->lanes;
  struct qsm_lanes_tables *t = calloc(1, sizeof *t);
  if (!t) return NULL;
  t->acc = malloc(sizeof(double) * (size_t)q->max_steps * LANES_ACC_N * LANES_MAX);
  if (!t->acc) {
    free(t);
    return NULL;
  }
  for (int l = 0; l < LANES_MAX; l++)
    if (!wst_alloc(&t->tb[l], q->max_steps)) {
      qsm_batch_lanes_free(t);
      return NULL;
    }
  q->lanes = t;
  return t;
}

/* The lanes of the active SIMD level, 0: none (the row loop). */
static int lane_count(void) {
#if LANES_X86
  switch (wb_simd_active()) {
  case WB_SIMD_AVX512: return 8;
  case WB_SIMD_AVX2: return 4;
  case WB_SIMD_PORTABLE: break;
  }
#endif
  return 0;
}

int qsm_batch_lanes_cover(const wb_qsm *q, const wb_kinematics *k) {
  if (!q || !k || lane_count() == 0) return 0;
  for (int c = 0; c < WB_BODY_CHANNEL_COUNT; c++) {
    const wb_signal *s = wb_kinematics_body(k, (wb_body_channel)c);
    if (s && wb_signal_kind_of(s) != WB_SIGNAL_CONSTANT) return 0;
  }
  return 1;
}

static lanes_wave_kind wave_kind(const wb_waveform *w) {
  switch (wb_waveform_family_of(w)) {
  case WB_WAVEFORM_CONSTANT: return LANES_WAVE_CONSTANT;
  case WB_WAVEFORM_PAPER_POSITIONAL: return LANES_WAVE_POSITIONAL;
  case WB_WAVEFORM_PAPER_ELEVATION:
    return wb_waveform_mode(w) == 0 ? LANES_WAVE_ELEVATION0 : LANES_WAVE_OTHER;
  case WB_WAVEFORM_PAPER_FEATHERING: return LANES_WAVE_FEATHERING;
  default: return LANES_WAVE_OTHER;
  }
}

/* Lane l of the block from row kinematics kl (pose template bp); 0 when
 * the row's body turns (the frame is not at rest) or a slot is not finite. */
static int block_lane(lanes_block *b, int l, const wb_kinematics *kl, const double *bp,
                      const double h[3]) {
  b->freq[l] = wb_kinematics_frequency(kl);
  b->body[l] = bp;
  const int lw = wb_kinematics_symmetric(kl) ? WB_RIGHT : WB_LEFT;
  for (int side = 0; side < b->nsides; side++) {
    for (int a = 0; a < 3; a++) {
      lanes_wave *wv = &b->wave[side][a];
      const wb_waveform *w = wb_kinematics_angle(kl, side ? (wb_side)lw : WB_RIGHT,
                                                 (wb_wing_angle)a);
      const int np = wb_waveform_param_count(w);
      const double *p = wb_waveform_params(w), *c = wb_waveform_shape_consts(w);
      wv->w[l] = w;
      for (int j = 0; j < LANES_NP; j++) {
        wv->p[l * LANES_NP + j] = j < np ? p[j] : 0.0;
        wv->c[l * LANES_NP + j] = j < 2 ? c[j] : 0.0;
      }
      if (wv->kind == LANES_WAVE_FEATHERING && p[3] != 0.0) wv->phase = 1;
    }
    wb_body_frame fr;
    if (wb_body_frame_init(bp, (wb_side)side, h, &fr) != WB_OK || fr.moving) return 0;
    double *d = b->frame[side].d + (size_t)l * LANES_FRAME_N;
    memcpy(d + LANES_FR_R, fr.R, sizeof fr.R);
    memcpy(d + LANES_FR_WBW, fr.omega_bw, sizeof fr.omega_bw);
    memcpy(d + LANES_FR_PBW, fr.psi_bw, sizeof fr.psi_bw);
    memcpy(d + LANES_FR_VG, fr.vg, sizeof fr.vg);
    memcpy(d + LANES_FR_AG, fr.ag, sizeof fr.ag);
    /* the pivot R_g,b h of a level body (wing_state_table.c body_rotation) */
    for (int c = 0; c < 3; c++) b->r_hinge[l][side][c] = h[c];
  }
  return 1;
}

/* Lane l ≥ n repeats lane n − 1. */
static void block_pad(lanes_block *b, int lanes) {
  const int m = b->n - 1;
  for (int l = b->n; l < lanes; l++) {
    b->freq[l] = b->freq[m];
    b->body[l] = b->body[m];
    memcpy(b->r_hinge[l], b->r_hinge[m], sizeof b->r_hinge[l]);
    for (int side = 0; side < b->nsides; side++) {
      for (int a = 0; a < 3; a++) {
        lanes_wave *wv = &b->wave[side][a];
        wv->w[l] = wv->w[m];
        memcpy(wv->p + l * LANES_NP, wv->p + m * LANES_NP, sizeof(double) * LANES_NP);
        memcpy(wv->c + l * LANES_NP, wv->c + m * LANES_NP, sizeof(double) * LANES_NP);
      }
      memcpy(b->frame[side].d + (size_t)l * LANES_FRAME_N,
             b->frame[side].d + (size_t)m * LANES_FRAME_N, sizeof(double) * LANES_FRAME_N);
    }
  }
}

/* Table tb of one row after the lanes filled it, as wst_build leaves it. */
static void table_finish(wst_table *tb, int steps, int mirror, const wst_geometry *g) {
  struct wb_wing_state_table *r = &tb->wing[WB_RIGHT], *l = &tb->wing[WB_LEFT];
  wst_use_arrays(l, mirror ? &r->own : &l->own);
  for (int side = 0; side < 2; side++) {
    struct wb_wing_state_table *w = &tb->wing[side];
    w->steps = steps;
    w->shift = 0; /* the t_eq states are computed, never a shift */
    w->mirrored = mirror;
    w->has_geometry = 1;
    w->geometry = *g;
  }
}

/* The tangent storage of tables a and b trade places (it stays with the
 * evaluator when a row's table becomes the evaluator's). */
static void trade_tangents(wst_table *a, wst_table *b) {
  for (int k = 0; k < 2; k++) {
    wst_arrays *x = &a->wing[k].own, *y = &b->wing[k].own;
    double *d = x->dstate, *hw = x->hw;
    unsigned *tl = x->tlive;
    x->dstate = y->dstate;
    x->hw = y->hw;
    x->tlive = y->tlive;
    y->dstate = d;
    y->hw = hw;
    y->tlive = tl;
  }
  const int nd = a->max_nd;
  a->max_nd = b->max_nd;
  b->max_nd = nd;
  wst_table *t[2] = {a, b};
  for (int i = 0; i < 2; i++)
    for (int k = 0; k < 2; k++) {
      struct wb_wing_state_table *w = &t[i]->wing[k];
      const wst_arrays *o = k == WB_LEFT && w->mirrored ? &t[i]->wing[WB_RIGHT].own : &w->own;
      w->dstate = o->dstate;
      w->tlive = o->tlive;
      w->hw = o->hw;
    }
}

/* The rows [r0, r0 + n) as a block on the lanes; 0 (nothing evaluated)
 * when a row cannot take a lane. last: the batch's last row is among them
 * (its table stays the evaluator's). */
static int run_block(wb_qsm *q, wb_kinematics *const *wl, const double *params, size_t np,
                     int r0, int n, int lanes, const double h[3], double t0, int steps,
                     const qsm_plan *plan, const wst_geometry *g, wst_table *tb,
                     double (*bp)[WB_POSE_N], int last, lanes_vp *vp,
                     wb_qsm_summary *summaries) {
  lanes_block blk, *b = &blk;
  for (int side = 0; side < 2; side++)
    for (int a = 0; a < 3; a++) b->wave[side][a].phase = 0;
  b->posed = last ? n - 1 : -1;
  int ok = 1, mirror = -1;
  for (int l = 0; l < n && ok; l++) {
    wb_kinematics *kl = wl[l];
    ok = wb_kinematics_set_params(kl, params + (size_t)(r0 + l) * np, NULL) == WB_OK;
    if (!ok) break;
    const int m = wb_kinematics_mirror_symmetric(kl, NULL, 0);
    if (mirror < 0) {
      mirror = m;
      b->nsides = m ? 1 : 2;
      b->shared = wb_kinematics_shared_angles(kl);
      for (int side = 0; side < b->nsides; side++)
        for (int a = 0; a < 3; a++)
          b->wave[side][a].kind = wave_kind(wb_kinematics_angle(
              kl, side && !wb_kinematics_symmetric(kl) ? WB_LEFT : WB_RIGHT, (wb_wing_angle)a));
    }
    /* the angles shared are the same in every row (the structure's) */
    ok = m == mirror && (b->nsides == 1 || wb_kinematics_shared_angles(kl) == b->shared);
    wb_kinematics_pose(kl, WB_RIGHT, 0.0, bp[l], NULL); /* body_template */
    ok = ok && block_lane(b, l, kl, bp[l], h);
  }
  if (ok) {
    b->n = n;
    block_pad(b, lanes);
    /* each wing writes its own arrays (a table last used mirrored has the
     * left wing on the right's) */
    for (int l = 0; l < n; l++)
      for (int side = 0; side < 2; side++)
        wst_use_arrays(&tb[l].wing[side], &tb[l].wing[side].own);
#if LANES_X86
    ok = lanes == 8 ? build_avx512(b, tb, steps, t0, plan->point, g, vp)
                    : build_avx2(b, tb, steps, t0, plan->point, g, vp);
#else
    ok = 0;
#endif
  }
  if (!ok) return 0;
  for (int l = 0; l < n; l++) {
    if (vp && l != b->posed) { /* summed on the lanes, no table */
      qsm_summary_of(&vp->S[l], mirror, steps, &summaries[r0 + l]);
      continue;
    }
    table_finish(&tb[l], steps, mirror, g);
    q->nd = 0;
    q->wing_buf[WB_RIGHT].steps = q->wing_buf[WB_LEFT].steps = 0;
    const wst_table own = q->table;
    q->table = tb[l];
    tb[l] = own;
    wb_qsm_eval_passes(q, plan, steps, &summaries[r0 + l]);
    if (last && l == n - 1) {
      trade_tangents(&q->table, &tb[l]);
    } else {
      tb[l] = q->table;
      q->table = own;
    }
  }
  return 1;
}

/* The value pass on the lanes for the rows other than the batch's last
 * (whose per-step outputs stay the evaluator's, qsm.h wb_qsm_eval_batch):
 * their summaries straight from the lanes' tables, no per-row table. It
 * takes the fused kernels of the two shipped term lists in representative
 * mode (qsm_kernel_of: the paper's laws, no option of the translational
 * terms, every term on) without extra terms; NULL otherwise (each row's
 * value pass on its own table, wb_qsm_eval_passes). */
static lanes_vp *lanes_vpass(const wb_qsm *q, const qsm_plan *pl,
                             const struct qsm_lanes_tables *lt, lanes_vp *vp) {
  const wb_model *md = q->model;
  if (!lt || q->mode != WB_QSM_REPRESENTATIVE || pl->kernel == QSM_KERNEL_NONE ||
      md->extra_count || pl->any_disabled)
    return NULL;
  const wb_wing_mass *mass = wb_wing_mass_of(q->wing);
  vp->m = &q->mom;
  vp->md = md;
  vp->pl = pl;
  vp->rho = q->rho;
  vp->xc = pl->xc;
  vp->yc = pl->yc;
  qsm_quad_weights(&q->mom, vp->W);
  vp->inertia = mass && mass->mass > 0.0 ? mass->inertia : NULL;
  vp->acc = lt->acc;
  return vp;
}

wb_status qsm_batch_lanes(wb_qsm *q, const wb_kinematics *k, const double *params, int K,
                          const double hinge[3], double t0, int steps,
                          wb_qsm_summary *summaries, int *done, wb_context *ctx) {
  *done = 0;
  const int lanes = lane_count();
  if (!qsm_batch_lanes_cover(q, k) || K < 1) return WB_OK;
  if (steps < 1 || steps > q->max_steps)
    return WB_OK; /* the row loop reports it */
  const double h0[3] = {0, 0, 0}, *h = hinge ? hinge : h0;
  if (!isfinite(t0) || !wb_all_finite(h, 3)) return WB_OK;
  const size_t np = (size_t)wb_kinematics_param_count(k);
  wb_kinematics *wl[LANES_MAX] = {NULL};
  struct qsm_lanes_tables *lt = lanes_tables(q);
  double bp[LANES_MAX][WB_POSE_N];
  int ok = lt != NULL;
  for (int l = 0; l < lanes && ok; l++) ok = (wl[l] = wb_kinematics_copy(k)) != NULL;
  qsm_plan plan;
  wst_geometry g;
  wb_qsm_plan_init(q, &plan);
  wb_qsm_table_geometry(q, &g);
  g.vector_alpha = 1;
  lanes_vp vpass, *vp = lanes_vpass(q, &plan, lt, &vpass);
  /* rows as blocks, while the lanes take them; the rest to the row loop */
  int r = 0;
  while (ok && r < K) {
    const int n = K - r < lanes ? K - r : lanes;
    if (!run_block(q, wl, params, np, r, n, lanes, h, t0, steps, &plan, &g, lt->tb, bp, r + n == K,
                   vp, summaries))
      break;
    r += n;
  }
  for (int l = 0; l < lanes; l++) wb_kinematics_destroy(wl[l]);
  if (!ok) return wb_fail(ctx, WB_ERR_NOMEM, "wb_qsm_eval_batch: out of memory");
  *done = r;
  return WB_OK;
}
