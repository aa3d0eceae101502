/* Wing planforms and their area integrals (paper App. B and App. D).
 *
 * Every planform is held as its outline: a closed chain of pieces (polygon
 * edges, arcs x = side · c(r̂) of an elliptic or beta chord, arcs of a WABBIT
 * Fourier outline), each monotone in both x and y because the chain is cut
 * wherever the tangent is parallel to an axis. A line y = v therefore crosses
 * a piece at most once, and the crossing is found by interpolation (edges),
 * directly (chord arcs in y) or by Brent's method (the rest). A piece counts
 * as crossed when lo ≤ v < hi, the even-odd rule that counts a shared end
 * point once, a turning point zero or two times.
 *
 * Strip sums without sorting. With σ_k = ±1 the direction in which piece k
 * passes the line, Green's theorem on one strip gives the covered length and
 * the inner integrals over all covered intervals [a_j, b_j] at once:
 *   c(y) = Σ_j (b_j − a_j) = o Σ_k σ_k x_k,
 *   Σ_j (b_j² − a_j²)/2 = o Σ_k σ_k x_k²/2,  Σ_j (b_j³ − a_j³)/3 likewise,
 * o = ±1 the orientation of the chain (fixed once from a mid-span strip).
 * x_LE and x_TE are the smallest and largest crossing. Between two
 * consecutive break points no piece ends, so a sweep lists the crossed
 * pieces once per slab: a strip costs O(crossings), not O(pieces).
 *
 * Outer integrals. Each area integral becomes a one-dimensional integral in
 * y (strips along the chord) or in x (strips along the span):
 *   y: S_w = ∫c, S_c = ∫c², S_xmc = ∫½(x_TE + x_LE)c², S_x = ∫Σ(b² − a²)/2,
 *      S_y = ∫cy, S_cy = ∫c²y, S_xx = ∫Σ(b³ − a³)/3, S_yy = ∫cy²,
 *      S_xy = ∫yΣ(b² − a²)/2, S_y|y| = ∫c y|y|, and ∫cy³ for r̂₃;
 *   x: S_s = ∫s², S_sx = ∫s²x, S_yms = ∫½(y_WT + y_WR)s², S_x|x| = ∫x|x|s,
 *      and ∫s (the area again, a check).
 * They are split at every piece end point and at 0 (the kink of x|x|, y|y|).
 * Between break points the integrand is a polynomial of degree ≤ 4 for a
 * polygon (3-point Gauss-Legendre is exact); otherwise it is smooth inside
 * with algebraic end singularities (square roots where the outline turns,
 * r̂^(p−1) at a beta root), which tanh-sinh quadrature integrates with
 * double-exponential convergence; it is refined until successive levels
 * agree to 1e-12 of ∫|f| (of a cancellation-free bound of |f|).
 */
/* lgamma_r (glibc declares it under _DEFAULT_SOURCE, which the build's
 * _XOPEN_SOURCE=700 alone does not give): lgamma writes libm's global
 * signgam, a data race between threads creating beta wings (status.h). */
#define _DEFAULT_SOURCE

#include "wingbeat/morphology.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/wb_math.h"

enum { PIECE_SEGMENT, PIECE_CHORD, PIECE_FOURIER };

typedef struct piece {
  int type;
  double t0, t1;       /* parameter: SEGMENT 0..1, CHORD r̂, FOURIER θ */
  double p0[2], p1[2]; /* (x, y) at t0 and t1, shared bit-exactly with the
                          neighbouring pieces */
  double side;         /* CHORD: x = side · c(r̂), −x̂₀ (LE) or 1 − x̂₀ (TE) */
} piece;

struct wb_wing {
  wb_planform_kind kind;
  /* elliptic, beta: c(r̂), r̂ = (y − hinge_offset)/length */
  double length, hinge_offset, axis_fraction;
  double beta_p, beta_q, chord_scale;
  /* fourier, in WABBIT units (scale m per unit) */
  int n_fourier;
  double a0, x0, y0, scale;
  double *fourier; /* a[0..n−1], then b[0..n−1] */
  int n_samples;   /* outline points and slopes (x, y, dx/dθ, dy/dθ) at */
  double *samples; /* θ_j = 2πj/n_samples (the cut's sampling), for crossings */
  int n_pieces;
  piece *pieces;
  double orientation; /* o of the header comment */
  wb_wing_integrals integrals;
  wb_wing_mass mass;
};

/* ---------------------------------------------------------------- outline */

static double chord_at(const wb_wing *w, double r) {
  double rc = 1.0 - r;
  if (r < 0.0) r = 0.0;
  if (rc < 0.0) rc = 0.0;
  if (w->kind == WB_PLANFORM_ELLIPTIC) /* (4c̄/π) sqrt((1 − r̂)(1 + r̂)) */
    return w->chord_scale * sqrt(rc * (1.0 + r));
  return w->chord_scale * pow(r, w->beta_p - 1.0) * pow(rc, w->beta_q - 1.0);
}

/* WABBIT outline radius ρ(θ) and dρ/dθ. WABBIT (and QSM-insects) evaluate
 * the series at the normalized angle (θ + π)/(2π), θ = atan2 about (x0, y0):
 * ρ = a0/2 + Σ a_i cos(i(θ + π)) + b_i sin(i(θ + π)), hence the (−1)^i. */
static void fourier_radius(const wb_wing *w, double th, double *rho, double *drho) {
  const double *a = w->fourier, *b = w->fourier + w->n_fourier;
  double c1 = cos(th), s1 = sin(th), ci = 1.0, si = 0.0, sign = 1.0;
  double r = 0.5 * w->a0, dr = 0.0;
  for (int i = 1; i <= w->n_fourier; i++) {
    double cn = ci * c1 - si * s1;
    si = si * c1 + ci * s1;
    ci = cn;
    sign = -sign;
    r += sign * (a[i - 1] * ci + b[i - 1] * si);
    dr += sign * i * (b[i - 1] * ci - a[i - 1] * si);
  }
  *rho = r;
  if (drho) *drho = dr;
}

/* Point (and d/dθ) of the Fourier outline in this library's frame: WABBIT's
 * x points to the leading edge, ours to the trailing edge (x → −x). */
static void fourier_point(const wb_wing *w, double th, double xy[2], double dxy[2]) {
  double rho, drho, c = cos(th), s = sin(th);
  fourier_radius(w, th, &rho, &drho);
  xy[0] = -w->scale * (w->x0 + rho * c);
  xy[1] = w->scale * (w->y0 + rho * s);
  if (dxy) {
    dxy[0] = -w->scale * (drho * c - rho * s);
    dxy[1] = w->scale * (drho * s + rho * c);
  }
}

static void chord_point(const wb_wing *w, double side, double r, double xy[2]) {
  xy[0] = side * chord_at(w, r);
  xy[1] = w->hinge_offset + w->length * r;
}

static void piece_point(const wb_wing *w, const piece *pc, double t, double xy[2]) {
  switch (pc->type) {
  case PIECE_SEGMENT:
    xy[0] = pc->p0[0] + t * (pc->p1[0] - pc->p0[0]);
    xy[1] = pc->p0[1] + t * (pc->p1[1] - pc->p0[1]);
    break;
  case PIECE_CHORD:
    chord_point(w, pc->side, t, xy);
    break;
  default:
    fourier_point(w, t, xy, NULL);
    break;
  }
}

/* Brent's method on a bracket [a, b] with f(a) f(b) ≤ 0 (Brent 1973,
 * "Algorithms for minimization without derivatives", ch. 4). */
typedef double (*scalar_fn)(double t, const void *data);

static double zeroin(scalar_fn f, const void *data, double a, double b, double fa,
                     double fb) {
  const double tol = 1e-17;
  double c = b, fc = fb, d = b - a, e = d;
  for (int it = 0; it < 300; it++) {
    if ((fb > 0.0 && fc > 0.0) || (fb < 0.0 && fc < 0.0)) {
      c = a;
      fc = fa;
      d = e = b - a;
    }
    if (fabs(fc) < fabs(fb)) {
      a = b;
      b = c;
      c = a;
      fa = fb;
      fb = fc;
      fc = fa;
    }
    double tol1 = 2.0 * DBL_EPSILON * fabs(b) + 0.5 * tol;
    double xm = 0.5 * (c - b);
    if (fabs(xm) <= tol1 || fb == 0.0) return b;
    if (fabs(e) >= tol1 && fabs(fa) > fabs(fb)) {
      double s = fb / fa, p, q;
      if (a == c) {
        p = 2.0 * xm * s;
        q = 1.0 - s;
      } else {
        double qq = fa / fc, r = fb / fc;
        p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
        q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
      }
      if (p > 0.0) q = -q;
      else p = -p;
      if (2.0 * p < fmin(3.0 * xm * q - fabs(tol1 * q), fabs(e * q))) {
        e = d;
        d = p / q;
      } else {
        d = e = xm;
      }
    } else {
      d = e = xm;
    }
    a = b;
    fa = fb;
    b += fabs(d) > tol1 ? d : copysign(tol1, xm);
    fb = f(b, data);
  }
  return b;
}

typedef struct crossing_problem {
  const wb_wing *w;
  const piece *pc;
  int axis;
  double v;
} crossing_problem;

static double crossing_residual(double t, const void *data) {
  const crossing_problem *cp = data;
  double xy[2];
  piece_point(cp->w, cp->pc, t, xy);
  return xy[cp->axis] - cp->v;
}

/* piece_cross on a Fourier piece. Each evaluation of the outline costs
 * O(harmonics), and a wing takes ~10^5 crossings, so the crossing is found
 * from the samples of the cut instead of by Brent's method on the whole
 * piece (~10 evaluations): bisection over the samples (monotone along the
 * piece) brackets it to 2π/n_samples; their cubic Hermite interpolant
 * (values and slopes) places it to ~1e-12 rad without an evaluation; then
 * Newton's method, kept inside the bracket by bisection, stops when its
 * step is below 1e-9 rad, that step applied to the other coordinate through
 * its derivative (an error ~ step² ≈ 1e-18). Near a piece's end, where the
 * outline turns, the bracket ends at the piece's end point and Newton
 * starts from the chord. */
static double fourier_cross(const wb_wing *w, const piece *pc, int axis, double v, double f0,
                            double f1) {
  const int other = 1 - axis, ns = w->n_samples;
  const double step = WB_TWO_PI / ns;
  /* sample indices strictly inside (t0, t1); t1 may pass 2π (the last piece) */
  long lo = (long)floor(pc->t0 / step) + 1, hi = (long)ceil(pc->t1 / step) - 1;
  double ta = pc->t0, tb = pc->t1, fa = f0, fb = f1;
  long ja = -1, jb = -1; /* samples at ta, tb (−1: a piece end) */
  while (lo <= hi) {
    long mid = lo + (hi - lo) / 2;
    const double *sm = w->samples + 4 * (mid % ns);
    double fm = sm[axis] - v;
    if (fm == 0.0) return sm[other];
    if ((fm > 0.0) == (fa > 0.0)) {
      ta = WB_TWO_PI * (double)mid / ns;
      fa = fm;
      ja = mid;
      lo = mid + 1;
    } else {
      tb = WB_TWO_PI * (double)mid / ns;
      fb = fm;
      jb = mid;
      hi = mid - 1;
    }
  }
  if ((fa > 0.0) == (fb > 0.0)) { /* samples not monotone (rounding): whole piece */
    ta = pc->t0;
    tb = pc->t1;
    fa = f0;
    fb = f1;
    ja = jb = -1;
  }
  double u = fa / (fa - fb);
  if (ja >= 0 && jb >= 0) {
    /* Newton on the Hermite cubic p(u), u ∈ [0, 1] */
    const double h = tb - ta;
    const double da = h * w->samples[4 * (ja % ns) + 2 + axis];
    const double db = h * w->samples[4 * (jb % ns) + 2 + axis];
    for (int it = 0; it < 4; it++) {
      double u2 = u * u, u3 = u2 * u;
      double p = (2 * u3 - 3 * u2 + 1) * fa + (u3 - 2 * u2 + u) * da +
                 (-2 * u3 + 3 * u2) * fb + (u3 - u2) * db;
      double dp = (6 * u2 - 6 * u) * (fa - fb) + (3 * u2 - 4 * u + 1) * da + (3 * u2 - 2 * u) * db;
      double next = dp != 0.0 ? u - p / dp : -1.0;
      if (!(next > 0.0 && next < 1.0)) break;
      u = next;
    }
  }
  double t = ta + u * (tb - ta), xy[2], dxy[2];
  for (int it = 0; it < 100; it++) {
    fourier_point(w, t, xy, dxy);
    double r = xy[axis] - v;
    if (r == 0.0) return xy[other];
    if ((r > 0.0) == (fa > 0.0)) ta = t;
    else tb = t;
    double d = -r / dxy[axis];
    if (fabs(d) <= 1e-9) return xy[other] + dxy[other] * d;
    double next = t + d;
    if (!(next > fmin(ta, tb) && next < fmax(ta, tb))) next = 0.5 * (ta + tb);
    if (next == t) break;
    t = next;
  }
  return xy[other];
}

/* The other coordinate where piece pc meets the line (axis coordinate) = v;
 * v lies between the piece's end values. */
static double piece_cross(const wb_wing *w, const piece *pc, int axis, double v) {
  int other = 1 - axis;
  double f0 = pc->p0[axis] - v, f1 = pc->p1[axis] - v;
  if (f0 == 0.0) return pc->p0[other];
  if (f1 == 0.0) return pc->p1[other];
  if (pc->type == PIECE_SEGMENT) {
    double s = f0 / (f0 - f1);
    return pc->p0[other] + s * (pc->p1[other] - pc->p0[other]);
  }
  if (pc->type == PIECE_CHORD && axis == 1)
    return pc->side * chord_at(w, (v - w->hinge_offset) / w->length);
  if (pc->type == PIECE_FOURIER && w->samples) return fourier_cross(w, pc, axis, v, f0, f1);
  crossing_problem cp = {w, pc, axis, v};
  double xy[2];
  piece_point(w, pc, zeroin(crossing_residual, &cp, pc->t0, pc->t1, f0, f1), xy);
  return xy[other];
}

/* Sums over one strip (see the comment at the top). */
typedef struct strip {
  double len;    /* covered length c(y) or s(x) */
  double m2, m3; /* Σ (b² − a²)/2, Σ (b³ − a³)/3 over covered intervals */
  double lo, hi; /* first and last crossing (x_LE, x_TE or y_WR, y_WT) */
  int count;
} strip;

/* Strip along the other axis at (axis coordinate) = v. When `cross` is not
 * NULL it receives the crossings (room for n_pieces). */
/* A slab between two consecutive break points lo < hi of `axis`: no piece
 * ends inside it, so the pieces crossed anywhere in lo ≤ v < hi are the
 * same, listed once in `list`; `at_hi` lists those crossed at v = hi (where
 * a quadrature node of a slab one rounding wide can land). Both are in
 * piece order, so that the sums below are formed in the same order as over
 * all pieces. */
typedef struct slab {
  double lo, hi;
  const int *list, *at_hi;
  int count, count_hi;
} slab;

/* strip_at over the pieces of `list` (n of them; all pieces when NULL). */
static strip strip_list(const wb_wing *w, int axis, double v, const int *list, int n,
                        double *cross) {
  /* o for strips at constant y; a strip at constant x sees the chain turn
   * the other way (x and y swap roles). */
  double o = axis == 1 ? w->orientation : -w->orientation;
  strip s = {0.0, 0.0, 0.0, INFINITY, -INFINITY, 0};
  for (int i = 0; i < n; i++) {
    const int k = list ? list[i] : i;
    const piece *pc = &w->pieces[k];
    double e0 = pc->p0[axis], e1 = pc->p1[axis];
    if (e0 == e1 || v < fmin(e0, e1) || v >= fmax(e0, e1)) continue;
    double u = piece_cross(w, pc, axis, v);
    double sigma = e1 > e0 ? o : -o;
    s.len += sigma * u;
    s.m2 += sigma * 0.5 * u * u;
    s.m3 += sigma * u * u * u / 3.0;
    s.lo = fmin(s.lo, u);
    s.hi = fmax(s.hi, u);
    if (cross) cross[s.count] = u;
    s.count++;
  }
  if (s.count == 0) s.lo = s.hi = 0.0;
  return s;
}

static strip strip_at(const wb_wing *w, int axis, double v, double *cross) {
  return strip_list(w, axis, v, NULL, w->n_pieces, cross);
}

/* strip_at inside a slab: from its lists when v lies in [lo, hi]. */
static strip strip_in(const wb_wing *w, int axis, double v, const slab *sl) {
  if (sl && v >= sl->lo && v < sl->hi) return strip_list(w, axis, v, sl->list, sl->count, NULL);
  if (sl && v == sl->hi) return strip_list(w, axis, v, sl->at_hi, sl->count_hi, NULL);
  return strip_at(w, axis, v, NULL);
}

/* ------------------------------------------------------------- integrals */

enum { NY = 11, NX = 5, NF_MAX = 11 };

/* Integrands of the header comment: y strips (axis 1), x strips (axis 0).
 * g receives a bound of |f| free of cancellation (with X the largest |x| of
 * the strip): the tolerance of the quadrature is relative to ∫g, so that an
 * integral that vanishes by symmetry (S_x, S_xmc of a centred wing) does
 * not chase rounding noise. */
static void strip_integrands(const wb_wing *w, const slab *sl, int axis, double v,
                             double *f, double *g) {
  strip s = strip_in(w, axis, v, sl);
  double L = s.len, L2 = L * L, X = fmax(fabs(s.lo), fabs(s.hi)), av = fabs(v);
  if (axis == 1) {
    f[0] = L;                           /* S_w */
    f[1] = L2;                          /* S_c */
    f[2] = 0.5 * (s.lo + s.hi) * L2;    /* S_xmc */
    f[3] = s.m2;                        /* S_x */
    f[4] = L * v;                       /* S_y */
    f[5] = L2 * v;                      /* S_cy */
    f[6] = s.m3;                        /* S_xx */
    f[7] = L * v * v;                   /* S_yy */
    f[8] = s.m2 * v;                    /* S_xy */
    f[9] = L * v * av;                  /* S_y|y| */
    f[10] = L * v * v * v;              /* ∫ c y³ (r̂₃) */
    double gy[NY] = {L, L2, X * L2, X * L, L * av, L2 * av, X * X * L, L * av * av,
                     X * L * av, L * av * av, L * av * av * av};
    memcpy(g, gy, sizeof gy);
  } else {
    f[0] = L2;                          /* S_s */
    f[1] = L2 * v;                      /* S_sx */
    f[2] = 0.5 * (s.lo + s.hi) * L2;    /* S_yms */
    f[3] = v * av * L;                  /* S_x|x| */
    f[4] = L;                           /* area, check */
    double gx[NX] = {L2, L2 * av, X * L2, av * av * L, L};
    memcpy(g, gx, sizeof gx);
  }
}

static void gauss3(const wb_wing *w, const slab *sl, int axis, int nf, double a, double b,
                   double *sum, double *bound) {
  static const double node[3] = {-0.774596669241483377036, 0.0,
                                 0.774596669241483377036};
  static const double weight[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
  double mid = 0.5 * (a + b), half = 0.5 * (b - a), f[NF_MAX], g[NF_MAX];
  for (int k = 0; k < 3; k++) {
    strip_integrands(w, sl, axis, mid + half * node[k], f, g);
    for (int i = 0; i < nf; i++) {
      sum[i] += half * weight[k] * f[i];
      bound[i] += half * weight[k] * g[i];
    }
  }
}

/* Adds weight · f at the tanh-sinh abscissa t ≥ 0 (both mirror nodes).
 * The distance to the end points is formed directly, (b − a)/(1 + e^{2u}),
 * so nodes next to an end are placed to full precision. */
static void tanh_sinh_node(const wb_wing *w, const slab *sl, int axis, int nf, double a,
                           double b, double t, double *S, double *A) {
  double half = 0.5 * (b - a), f[NF_MAX], g[NF_MAX];
  if (t == 0.0) {
    strip_integrands(w, sl, axis, a + half, f, g);
    for (int i = 0; i < nf; i++) {
      S[i] += half * WB_PI / 2 * f[i];
      A[i] += half * WB_PI / 2 * g[i];
    }
    return;
  }
  double u = WB_PI / 2 * sinh(t), cu = cosh(u);
  double d = (b - a) / (1.0 + exp(2.0 * u));
  double wt = half * WB_PI / 2 * cosh(t) / (cu * cu);
  for (int side = 0; side < 2; side++) {
    /* A node that rounds onto an end point is dropped (its weight is below
     * 1e-30 of the total): the integrand may jump there, e.g. from 0 to the
     * root chord at y = y_root. */
    double v = side ? b - d : a + d;
    if (!(v > a && v < b)) continue;
    strip_integrands(w, sl, axis, v, f, g);
    for (int i = 0; i < nf; i++) {
      S[i] += wt * f[i];
      A[i] += wt * g[i];
    }
  }
}

/* Tanh-sinh (Takahasi & Mori 1974) on [a, b], halving the step until two
 * levels agree to `tol` of ∫g over [a, b] plus `floor` (a small fraction of
 * ∫g over the whole wing, so that slivers between two nearly equal break
 * points, where nodes fall on a few representable numbers, do not chase
 * noise). Returns 0 when not converged. */
static int tanh_sinh(const wb_wing *w, const slab *sl, int axis, int nf, double a,
                     double b, const double *floor, double *sum) {
  const double tmax = 4.0, tol = 1e-12;
  const int max_level = 7;
  double S[NF_MAX] = {0}, A[NF_MAX] = {0}, prev[NF_MAX];
  double h = 0.5;
  for (int k = 0; k * h <= tmax; k++) tanh_sinh_node(w, sl, axis, nf, a, b, k * h, S, A);
  for (int i = 0; i < nf; i++) prev[i] = h * S[i];
  for (int level = 1; level <= max_level; level++) {
    h *= 0.5;
    for (int k = 1; k * h <= tmax; k += 2)
      tanh_sinh_node(w, sl, axis, nf, a, b, k * h, S, A);
    int done = level >= 3;
    for (int i = 0; i < nf; i++) {
      double now = h * S[i];
      if (fabs(now - prev[i]) > tol * h * A[i] + floor[i]) done = 0;
      prev[i] = now;
    }
    if (done) {
      for (int i = 0; i < nf; i++) sum[i] += prev[i];
      return 1;
    }
  }
  return 0;
}

/* Tanh-sinh on [a, b], bisected where it does not converge: an outline
 * that is nearly parallel to the strips (a trailing-edge notch) puts a
 * near-singularity of the integrand next to the interval, and halving the
 * interval moves it relatively further away. A singularity costs about
 * two intervals per level; *budget bounds the intervals of one slab, so
 * that an integrand that converges nowhere fails in a fraction of a
 * second instead of bisecting 2^depth times (fuzz_wabbit: a wing placed
 * 45,015 root lengths out took 24 s). */
enum { ADAPTIVE_BUDGET = 512 };
static int integrate_adaptive(const wb_wing *w, const slab *sl, int axis, int nf, double a,
                              double b, const double *floor, double *sum, int depth,
                              int *budget) {
  if (--*budget < 0) return 0;
  if (tanh_sinh(w, sl, axis, nf, a, b, floor, sum)) return 1;
  double m = 0.5 * (a + b);
  if (depth == 0 || !(m > a && m < b)) return 0;
  return integrate_adaptive(w, sl, axis, nf, a, m, floor, sum, depth - 1, budget) &&
         integrate_adaptive(w, sl, axis, nf, m, b, floor, sum, depth - 1, budget);
}

static int compare_double(const void *pa, const void *pb) {
  double a = *(const double *)pa, b = *(const double *)pb;
  return (a > b) - (a < b);
}

static int compare_int(const void *pa, const void *pb) {
  int a = *(const int *)pa, b = *(const int *)pb;
  return (a > b) - (a < b);
}

/* Sweep state over the break points of one axis: pieces in order of their
 * lower end, and the ones crossed at the current position. */
typedef struct sweep {
  const wb_wing *w;
  int axis;
  int *by_lo, *active;
  int next, n_active;
} sweep;

static double piece_lo(const wb_wing *w, int k, int axis) {
  return fmin(w->pieces[k].p0[axis], w->pieces[k].p1[axis]);
}

static double piece_hi(const wb_wing *w, int k, int axis) {
  return fmax(w->pieces[k].p0[axis], w->pieces[k].p1[axis]);
}

typedef struct keyed {
  double key;
  int k;
} keyed;

static int compare_keyed(const void *pa, const void *pb) {
  const keyed *a = pa, *b = pb;
  if (a->key != b->key) return (a->key > b->key) - (a->key < b->key);
  return (a->k > b->k) - (a->k < b->k);
}

/* The pieces crossed at v = pos (lo ≤ pos < hi; those with lo == hi never
 * are), in piece order into out; returns their count. Positions increase
 * from call to call, so each piece enters and leaves once: a whole sweep
 * costs O(n log n + Σ crossings) instead of O(n) per strip. */
static int sweep_at(sweep *sw, double pos, int *out) {
  const wb_wing *w = sw->w;
  int n = 0;
  for (int i = 0; i < sw->n_active; i++)
    if (piece_hi(w, sw->active[i], sw->axis) > pos) sw->active[n++] = sw->active[i];
  while (sw->next < w->n_pieces && piece_lo(w, sw->by_lo[sw->next], sw->axis) <= pos) {
    int k = sw->by_lo[sw->next++];
    if (piece_hi(w, k, sw->axis) > pos) sw->active[n++] = k;
  }
  sw->n_active = n;
  memcpy(out, sw->active, sizeof *out * (size_t)n);
  qsort(out, (size_t)n, sizeof *out, compare_int);
  return n;
}

/* Calls gauss3 (pass 0) or integrate_adaptive (pass 1) on every slab. */
static int integrate_slabs(const wb_wing *w, sweep *sw, const double *bp, int nb, int pass,
                           int nf, const double *floor, double *sum, double *rough,
                           int *lists, double *fail_a, double *fail_b) {
  const int axis = sw->axis;
  int *cur = lists, *nxt = lists + w->n_pieces, ncur = -1;
  sw->next = sw->n_active = 0;
  for (int k = 0; k + 1 < nb; k++) {
    double a = bp[k], b = bp[k + 1];
    if (!(b > a)) continue;
    if (ncur < 0) ncur = sweep_at(sw, a, cur);
    int nnxt = sweep_at(sw, b, nxt);
    slab sl = {a, b, cur, nxt, ncur, nnxt};
    int budget = ADAPTIVE_BUDGET;
    if (pass == 0) {
      gauss3(w, &sl, axis, nf, a, b, sum, rough);
    } else if (!integrate_adaptive(w, &sl, axis, nf, a, b, floor, sum, 24, &budget)) {
      *fail_a = a;
      *fail_b = b;
      return 0;
    }
    int *t = cur;
    cur = nxt;
    nxt = t;
    ncur = nnxt;
  }
  return 1;
}

/* ∫ of the strip integrands along `axis`, split at every piece end and at 0. */
static wb_status integrate_axis(const wb_wing *w, int axis, int nf, double *sum,
                                wb_context *ctx) {
  int nb = 0;
  const size_t np = (size_t)w->n_pieces;
  double *bp = malloc(sizeof *bp * (2 * np + 1));
  keyed *order = malloc(sizeof *order * np);
  int *lists = malloc(sizeof *lists * 2 * np);
  sweep sw = {w, axis, malloc(sizeof(int) * np), malloc(sizeof(int) * np), 0, 0};
  wb_status st = WB_OK;
  if (!bp || !order || !lists || !sw.by_lo || !sw.active) {
    st = wb_fail(ctx, WB_ERR_NOMEM, "wing integrals: out of memory");
    goto done;
  }
  for (int k = 0; k < w->n_pieces; k++) {
    bp[nb++] = w->pieces[k].p0[axis];
    bp[nb++] = w->pieces[k].p1[axis];
    order[k] = (keyed){piece_lo(w, k, axis), k};
  }
  bp[nb++] = 0.0;
  qsort(bp, (size_t)nb, sizeof *bp, compare_double);
  qsort(order, np, sizeof *order, compare_keyed);
  for (size_t k = 0; k < np; k++) sw.by_lo[k] = order[k].k;
  /* 3-point Gauss-Legendre on every piece: exact for a polygon, a rough
   * scale of ∫g otherwise */
  double rough[NF_MAX] = {0}, floor[NF_MAX], fa = 0.0, fb = 0.0;
  for (int i = 0; i < nf; i++) sum[i] = 0.0;
  integrate_slabs(w, &sw, bp, nb, 0, nf, NULL, sum, rough, lists, &fa, &fb);
  if (w->kind != WB_PLANFORM_POLYGON) {
    for (int i = 0; i < nf; i++) {
      sum[i] = 0.0;
      floor[i] = 1e-14 * rough[i];
    }
    if (!integrate_slabs(w, &sw, bp, nb, 1, nf, floor, sum, NULL, lists, &fa, &fb))
      st = wb_fail(ctx, WB_ERR_NOT_CONVERGED,
                   "wing integrals: quadrature on [%g, %g] did not reach 1e-12", fa, fb);
  }
done:
  free(bp);
  free(order);
  free(lists);
  free(sw.by_lo);
  free(sw.active);
  return st;
}

/* Orientation, extents and every integral; frees w and returns NULL on
 * failure. */
static wb_wing *finish(wb_wing *w, const char *who, wb_context *ctx) {
  wb_wing_integrals *I = &w->integrals;
  double ext[4] = {INFINITY, -INFINITY, INFINITY, -INFINITY};
  for (int k = 0; k < w->n_pieces; k++) {
    const piece *pc = &w->pieces[k];
    for (int e = 0; e < 2; e++) {
      const double *p = e ? pc->p1 : pc->p0;
      ext[0] = fmin(ext[0], p[0]);
      ext[1] = fmax(ext[1], p[0]);
      ext[2] = fmin(ext[2], p[1]);
      ext[3] = fmax(ext[3], p[1]);
    }
  }
  w->orientation = 1.0;
  strip mid = strip_at(w, 1, 0.5 * (ext[2] + ext[3]), NULL);
  if (!(ext[3] > ext[2]) || !(ext[1] > ext[0]) || mid.len == 0.0) {
    wb_fail(ctx, WB_ERR_DOMAIN, "%s: degenerate planform (no area)", who);
    wb_wing_destroy(w);
    return NULL;
  }
  w->orientation = mid.len > 0.0 ? 1.0 : -1.0;

  double fy[NY], fx[NX];
  if (integrate_axis(w, 1, NY, fy, ctx) != WB_OK ||
      integrate_axis(w, 0, NX, fx, ctx) != WB_OK) {
    wb_wing_destroy(w);
    return NULL;
  }
  I->S_w = fy[0];
  I->S_c = fy[1];
  I->S_xmc = fy[2];
  I->S_x = fy[3];
  I->S_y = fy[4];
  I->S_cy = fy[5];
  I->S_xx = fy[6];
  I->S_yy = fy[7];
  I->S_xy = fy[8];
  I->S_yabsy = fy[9];
  I->S_s = fx[0];
  I->S_sx = fx[1];
  I->S_yms = fx[2];
  I->S_xabsx = fx[3];
  /* The two strip directions must agree on the area (a self-check of the
   * outline: a missed crossing or a self-intersection breaks it). */
  if (!(I->S_w > 0.0) || fabs(fx[4] - I->S_w) > 1e-10 * I->S_w) {
    wb_fail(ctx, WB_ERR_NUMERIC,
            "%s: inconsistent planform (area %.17g along the span, %.17g along "
            "the chord); is the outline self-intersecting?",
            who, I->S_w, fx[4]);
    wb_wing_destroy(w);
    return NULL;
  }
  I->x_min = ext[0];
  I->x_max = ext[1];
  I->y_root = ext[2];
  I->y_tip = ext[3];
  I->length = I->y_tip - I->y_root;
  I->mean_chord = I->S_w / I->length;
  I->aspect_ratio = I->length * I->length / I->S_w;
  /* r̂_k^k = ∫ c y^k dy / (S y_tip^k) (Ellington 1984) */
  double yt = I->y_tip;
  I->r1_hat = I->S_y / (I->S_w * yt);
  I->r2_hat = sqrt(I->S_yy / (I->S_w * yt * yt));
  I->r3_hat = cbrt(fy[10] / (I->S_w * yt * yt * yt));
  return w;
}

static wb_wing *wing_alloc(wb_planform_kind kind, int n_pieces, wb_context *ctx) {
  wb_wing *w = calloc(1, sizeof *w);
  if (w) w->pieces = calloc((size_t)n_pieces, sizeof *w->pieces);
  if (!w || !w->pieces) {
    free(w);
    wb_fail(ctx, WB_ERR_NOMEM, "wing: out of memory");
    return NULL;
  }
  w->kind = kind;
  return w;
}

/* -------------------------------------------------- elliptic and beta */

static int check_chord_args(const char *who, double length, double mean_chord,
                            double axis_fraction, double hinge_offset,
                            wb_context *ctx) {
  if (!(isfinite(length) && length > 0.0))
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: length = %g must be > 0", who, length), 0;
  if (!(isfinite(mean_chord) && mean_chord > 0.0))
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: mean_chord = %g must be > 0", who,
                   mean_chord), 0;
  if (!(axis_fraction >= 0.0 && axis_fraction <= 1.0))
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: axis_fraction = %g outside [0, 1]", who,
                   axis_fraction), 0;
  if (!(isfinite(hinge_offset) && hinge_offset >= 0.0))
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: hinge_offset = %g must be >= 0", who,
                   hinge_offset), 0;
  return 1;
}

/* Outline of a chord distribution placed about the feathering axis:
 * leading edge x = −x̂₀ c(r̂) from root to tip, an edge at the tip if c(1) > 0,
 * trailing edge x = (1 − x̂₀) c(r̂) back to the root, an edge at the root if
 * c(0) > 0. Both edges are cut at the widest station r_max (0 < r_max < 1). */
static wb_wing *chord_wing(wb_wing *w, double r_max, const char *who,
                           wb_context *ctx) {
  double r[3] = {0.0, r_max, 1.0};
  int nr = (r_max > 0.0 && r_max < 1.0) ? 3 : 2;
  if (nr == 2) r[1] = 1.0;
  double le = -w->axis_fraction, te = 1.0 - w->axis_fraction;
  int n = 0;
  piece *p = w->pieces;
  for (int i = 0; i + 1 < nr; i++, n++) {
    p[n] = (piece){PIECE_CHORD, r[i], r[i + 1], {0}, {0}, le};
    chord_point(w, le, r[i], p[n].p0);
    chord_point(w, le, r[i + 1], p[n].p1);
  }
  if (chord_at(w, 1.0) > 0.0) {
    p[n] = (piece){PIECE_SEGMENT, 0.0, 1.0, {0}, {0}, 0.0};
    chord_point(w, le, 1.0, p[n].p0);
    chord_point(w, te, 1.0, p[n].p1);
    n++;
  }
  for (int i = nr - 1; i > 0; i--, n++) {
    p[n] = (piece){PIECE_CHORD, r[i], r[i - 1], {0}, {0}, te};
    chord_point(w, te, r[i], p[n].p0);
    chord_point(w, te, r[i - 1], p[n].p1);
  }
  if (chord_at(w, 0.0) > 0.0) {
    p[n] = (piece){PIECE_SEGMENT, 0.0, 1.0, {0}, {0}, 0.0};
    chord_point(w, te, 0.0, p[n].p0);
    chord_point(w, le, 0.0, p[n].p1);
    n++;
  }
  w->n_pieces = n;
  return finish(w, who, ctx);
}

wb_wing *wb_wing_create_elliptic(double length, double mean_chord,
                                 double axis_fraction, double hinge_offset,
                                 wb_context *ctx) {
  const char *who = "wb_wing_create_elliptic";
  if (!check_chord_args(who, length, mean_chord, axis_fraction, hinge_offset, ctx))
    return NULL;
  wb_wing *w = wing_alloc(WB_PLANFORM_ELLIPTIC, 6, ctx);
  if (!w) return NULL;
  w->length = length;
  w->hinge_offset = hinge_offset;
  w->axis_fraction = axis_fraction;
  w->chord_scale = 4.0 * mean_chord / WB_PI; /* ∫₀¹ c dr̂ = c̄ */
  return chord_wing(w, 0.0, who, ctx);
}

/* Beta planform (Ellington 1984, J. Exp. Biol. / Phil. Trans. B 305, part II):
 * with ĉ(r̂) = r̂^(p−1)(1 − r̂)^(q−1)/B(p, q) the chord distribution is the
 * density of a beta distribution, so the non-dimensional moments
 * r̂₁ = ∫ĉ r̂ dr̂ and r̂₂² = ∫ĉ r̂² dr̂ are its first two raw moments:
 *   r̂₁ = p/(p + q),  r̂₂² = p(p + 1)/((p + q)(p + q + 1)).
 * Solving for ν = p + q:  ν = r̂₁(1 − r̂₁)/(r̂₂² − r̂₁²) − 1,  p = r̂₁ν,
 * q = (1 − r̂₁)ν. A positive variance needs r̂₁ < r̂₂ < sqrt(r̂₁); a finite
 * chord at root and tip needs p ≥ 1 and q ≥ 1. Without r̂₁, Ellington's
 * empirical relation r̂₂ = 0.929 r̂₁^0.732 gives r̂₁ = (r̂₂/0.929)^(1/0.732).
 * The moments are about the wing root (r̂ = 0); with hinge_offset = 0 they are
 * the r̂_k of the integrals. */
wb_wing *wb_wing_create_beta(double length, double mean_chord, double r2_hat,
                             double r1_hat, double axis_fraction,
                             double hinge_offset, wb_context *ctx) {
  const char *who = "wb_wing_create_beta";
  if (!check_chord_args(who, length, mean_chord, axis_fraction, hinge_offset, ctx))
    return NULL;
  if (!(r2_hat > 0.0 && r2_hat < 1.0)) {
    wb_fail(ctx, WB_ERR_DOMAIN, "%s: r2_hat = %g outside (0, 1)", who, r2_hat);
    return NULL;
  }
  if (isnan(r1_hat) || r1_hat >= 1.0) {
    wb_fail(ctx, WB_ERR_DOMAIN, "%s: r1_hat = %g outside (0, 1)", who, r1_hat);
    return NULL;
  }
  double r1 = r1_hat > 0.0 ? r1_hat : pow(r2_hat / 0.929, 1.0 / 0.732);
  double var = r2_hat * r2_hat - r1 * r1;
  double nu = var > 0.0 ? r1 * (1.0 - r1) / var - 1.0 : -1.0;
  double p = r1 * nu, q = (1.0 - r1) * nu;
  /* tolerate rounding just below 1 */
  if (p > 1.0 - 1e-12 && p < 1.0) p = 1.0;
  if (q > 1.0 - 1e-12 && q < 1.0) q = 1.0;
  if (!(r1 < 1.0) || !(nu > 0.0) || !(p >= 1.0) || !(q >= 1.0)) {
    wb_fail(ctx, WB_ERR_DOMAIN,
            "%s: r2_hat = %g with r1_hat = %g is not a feasible beta planform "
            "(p = %g, q = %g); need r1_hat < r2_hat < sqrt(r1_hat) and p, q >= 1 "
            "(finite chord at root and tip)",
            who, r2_hat, r1, p, q);
    return NULL;
  }
  wb_wing *w = wing_alloc(WB_PLANFORM_BETA, 6, ctx);
  if (!w) return NULL;
  w->length = length;
  w->hinge_offset = hinge_offset;
  w->axis_fraction = axis_fraction;
  w->beta_p = p;
  w->beta_q = q;
  /* 1/B(p, q) through lgamma_r: the same values as lgamma (glibc computes
   * both with one routine) without its write to the global signgam */
  int sign;
  w->chord_scale = mean_chord * exp(lgamma_r(p + q, &sign) - lgamma_r(p, &sign) -
                                    lgamma_r(q, &sign));
  double r_max = (p > 1.0 && q > 1.0) ? (p - 1.0) / (p + q - 2.0) : 0.0;
  return chord_wing(w, r_max, who, ctx);
}

/* ------------------------------------------------------------- Fourier */

typedef struct slope_problem {
  const wb_wing *w;
  int axis;
} slope_problem;

static double fourier_slope(double th, const void *data) {
  const slope_problem *sp = data;
  double xy[2], dxy[2];
  fourier_point(sp->w, th, xy, dxy);
  return dxy[sp->axis];
}

/* Cuts the outline at every θ where dx/dθ or dy/dθ changes sign, found on a
 * fine sampling (64 samples per harmonic, at least 4096) and refined. */
static wb_wing *fourier_wing(wb_wing *w, const char *who, wb_context *ctx) {
  int ns = w->n_fourier < 63 ? 4096 : 64 * (w->n_fourier + 1);
  double *th = malloc(sizeof *th * (size_t)(2 * ns + 1));
  double *slope = malloc(sizeof *slope * (size_t)(2 * ns));
  w->samples = malloc(sizeof *w->samples * (size_t)(4 * ns));
  w->n_samples = ns;
  if (!th || !slope || !w->samples) {
    free(th);
    free(slope);
    wb_fail(ctx, WB_ERR_NOMEM, "%s: out of memory", who);
    wb_wing_destroy(w);
    return NULL;
  }
  for (int j = 0; j < ns; j++) {
    double rho, xy[2], dxy[2];
    fourier_radius(w, WB_TWO_PI * j / ns, &rho, NULL);
    if (!(rho > 0.0)) {
      wb_fail(ctx, WB_ERR_DOMAIN,
              "%s: outline radius %g <= 0 at theta = %g (not a star-shaped outline)",
              who, rho, WB_TWO_PI * j / ns);
      free(th);
      free(slope);
      wb_wing_destroy(w);
      return NULL;
    }
    fourier_point(w, WB_TWO_PI * j / ns, xy, dxy);
    w->samples[4 * j] = xy[0];
    w->samples[4 * j + 1] = xy[1];
    w->samples[4 * j + 2] = dxy[0];
    w->samples[4 * j + 3] = dxy[1];
    slope[2 * j] = dxy[0];
    slope[2 * j + 1] = dxy[1];
  }
  int m = 0;
  for (int axis = 0; axis < 2; axis++) {
    slope_problem sp = {w, axis};
    for (int j = 0; j < ns; j++) {
      double a = WB_TWO_PI * j / ns, b = WB_TWO_PI * (j + 1) / ns;
      double fa = slope[2 * j + axis], fb = slope[2 * ((j + 1) % ns) + axis];
      if (fa == 0.0) th[m++] = a;
      else if (fa * fb < 0.0) th[m++] = zeroin(fourier_slope, &sp, a, b, fa, fb);
    }
  }
  free(slope);
  qsort(th, (size_t)m, sizeof *th, compare_double);
  int u = 0;
  for (int j = 0; j < m; j++)
    if (u == 0 || th[j] - th[u - 1] > 1e-12) th[u++] = th[j];
  if (u > 1 && th[0] + WB_TWO_PI - th[u - 1] <= 1e-12) u--;
  if (u > WB_WING_MAX_FOURIER_PIECES) {
    free(th);
    wb_fail(ctx, WB_ERR_DOMAIN,
            "%s: the outline turns back %d times along x or y, more than %d (a wing "
            "outline turns a few dozen times at most: the WABBIT housefly's 26)",
            who, u, WB_WING_MAX_FOURIER_PIECES);
    wb_wing_destroy(w);
    return NULL;
  }
  piece *pc = u >= 2 ? calloc((size_t)u, sizeof *pc) : NULL;
  if (!pc) {
    free(th);
    wb_fail(ctx, u >= 2 ? WB_ERR_NOMEM : WB_ERR_NUMERIC, "%s: cannot cut the outline",
            who);
    wb_wing_destroy(w);
    return NULL;
  }
  free(w->pieces);
  w->pieces = pc;
  w->n_pieces = u;
  for (int j = 0; j < u; j++) {
    pc[j].type = PIECE_FOURIER;
    pc[j].t0 = th[j];
    pc[j].t1 = j + 1 < u ? th[j + 1] : th[0] + WB_TWO_PI;
    fourier_point(w, th[j], pc[j].p0, NULL);
  }
  for (int j = 0; j < u; j++) memcpy(pc[j].p1, pc[(j + 1) % u].p0, sizeof pc[j].p1);
  free(th);
  return finish(w, who, ctx);
}

wb_wing *wb_wing_create_fourier(double a0, int n, const double *a,
                                const double *b, double x0, double y0,
                                double scale, wb_context *ctx) {
  const char *who = "wb_wing_create_fourier";
  if (n < 0 || n > WB_WING_MAX_HARMONICS) {
    wb_fail(ctx, WB_ERR_DOMAIN, "%s: n = %d harmonics outside [0, %d]", who, n,
            WB_WING_MAX_HARMONICS);
    return NULL;
  }
  if (n > 0 && (!a || !b)) {
    wb_fail(ctx, WB_ERR_NULL, "%s: NULL coefficient array", who);
    return NULL;
  }
  if (!isfinite(a0) || !isfinite(x0) || !isfinite(y0) || (n > 0 && !wb_all_finite(a, n)) ||
      (n > 0 && !wb_all_finite(b, n))) {
    wb_fail(ctx, WB_ERR_NONFINITE, "%s: NaN or infinite coefficient", who);
    return NULL;
  }
  if (!(isfinite(scale) && scale > 0.0)) {
    wb_fail(ctx, WB_ERR_DOMAIN, "%s: scale = %g must be > 0", who, scale);
    return NULL;
  }
  wb_wing *w = wing_alloc(WB_PLANFORM_FOURIER, 1, ctx);
  if (!w) return NULL;
  w->fourier = malloc(sizeof *w->fourier * (size_t)(2 * n + 1));
  if (!w->fourier) {
    wb_fail(ctx, WB_ERR_NOMEM, "%s: out of memory", who);
    wb_wing_destroy(w);
    return NULL;
  }
  if (n > 0) {
    memcpy(w->fourier, a, sizeof *a * (size_t)n);
    memcpy(w->fourier + n, b, sizeof *b * (size_t)n);
  }
  w->n_fourier = n;
  w->a0 = a0;
  w->x0 = x0;
  w->y0 = y0;
  w->scale = scale;
  return fourier_wing(w, who, ctx);
}

/* ------------------------------------------------------------- polygon */

static double orient2(const double *a, const double *b, const double *c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

static int on_segment(const double *a, const double *b, const double *c) {
  return fmin(a[0], b[0]) <= c[0] && c[0] <= fmax(a[0], b[0]) &&
         fmin(a[1], b[1]) <= c[1] && c[1] <= fmax(a[1], b[1]);
}

/* Closed segments ab and cd share a point. */
static int segments_meet(const double *a, const double *b, const double *c,
                         const double *d) {
  double d1 = orient2(c, d, a), d2 = orient2(c, d, b);
  double d3 = orient2(a, b, c), d4 = orient2(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) &&
      ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return 1;
  return (d1 == 0 && on_segment(c, d, a)) || (d2 == 0 && on_segment(c, d, b)) ||
         (d3 == 0 && on_segment(a, b, c)) || (d4 == 0 && on_segment(a, b, d));
}

/* The first pair i < j (in that order) of non-adjacent edges that meet, or
 * −1. Sort and sweep along y: only edges whose y ranges overlap, and then
 * whose x ranges overlap, are tested, O(n log n + pairs) instead of the
 * n²/2 pairs (8,000 vertices: 1.7 s before). */
static wb_status first_crossing(const wb_wing *w, int *bad_i, int *bad_j) {
  const int n = w->n_pieces;
  keyed *order = malloc(sizeof *order * (size_t)n);
  int *active = malloc(sizeof *active * (size_t)n);
  if (!order || !active) {
    free(order);
    free(active);
    return WB_ERR_NOMEM;
  }
  for (int k = 0; k < n; k++) order[k] = (keyed){piece_lo(w, k, 1), k};
  qsort(order, (size_t)n, sizeof *order, compare_keyed);
  int na = 0;
  *bad_i = *bad_j = -1;
  for (int m = 0; m < n; m++) {
    const int j = order[m].k;
    int keep = 0;
    for (int q = 0; q < na; q++) {
      const int i = active[q];
      if (piece_hi(w, i, 1) < order[m].key) continue; /* ends below: drop */
      active[keep++] = i;
      const int lo = i < j ? i : j, hi = i < j ? j : i;
      if (hi - lo < 2 || (lo == 0 && hi == n - 1)) continue; /* adjacent */
      if (piece_hi(w, i, 0) < piece_lo(w, j, 0) || piece_hi(w, j, 0) < piece_lo(w, i, 0))
        continue;
      const piece *e = &w->pieces[lo], *g = &w->pieces[hi];
      if (segments_meet(e->p0, e->p1, g->p0, g->p1) &&
          (*bad_i < 0 || lo < *bad_i || (lo == *bad_i && hi < *bad_j))) {
        *bad_i = lo;
        *bad_j = hi;
      }
    }
    active[keep++] = j;
    na = keep;
  }
  free(order);
  free(active);
  return WB_OK;
}

wb_wing *wb_wing_create_polygon(int n, const double *x, const double *y,
                                wb_context *ctx) {
  const char *who = "wb_wing_create_polygon";
  if (!x || !y) {
    wb_fail(ctx, WB_ERR_NULL, "%s: NULL vertex array", who);
    return NULL;
  }
  if (n < 3) {
    wb_fail(ctx, WB_ERR_DOMAIN, "%s: %d vertices; a polygon needs at least 3", who, n);
    return NULL;
  }
  if (n > WB_WING_MAX_VERTICES) {
    wb_fail(ctx, WB_ERR_DOMAIN, "%s: %d vertices, more than %d", who, n, WB_WING_MAX_VERTICES);
    return NULL;
  }
  if (!wb_all_finite(x, n) || !wb_all_finite(y, n)) {
    wb_fail(ctx, WB_ERR_NONFINITE, "%s: NaN or infinite vertex", who);
    return NULL;
  }
  wb_wing *w = wing_alloc(WB_PLANFORM_POLYGON, n, ctx);
  if (!w) return NULL;
  w->n_pieces = n;
  for (int i = 0; i < n; i++) {
    int j = (i + 1) % n;
    w->pieces[i] = (piece){PIECE_SEGMENT, 0.0, 1.0, {x[i], y[i]}, {x[j], y[j]}, 0.0};
  }
  /* Simple outline: no two non-adjacent edges meet. */
  int bad_i = -1, bad_j = -1;
  if (first_crossing(w, &bad_i, &bad_j) != WB_OK) {
    wb_fail(ctx, WB_ERR_NOMEM, "%s: out of memory", who);
    wb_wing_destroy(w);
    return NULL;
  }
  if (bad_i >= 0) {
    wb_fail(ctx, WB_ERR_DOMAIN, "%s: edges %d and %d intersect (vertices from 0)", who,
            bad_i, bad_j);
    wb_wing_destroy(w);
    return NULL;
  }
  return finish(w, who, ctx);
}

/* ---------------------------------------------------- the rest of the API */

wb_wing *wb_wing_copy(const wb_wing *w) {
  if (!w) return NULL;
  wb_wing *c = malloc(sizeof *c);
  if (!c) return NULL;
  *c = *w;
  c->pieces = malloc(sizeof *c->pieces * (size_t)w->n_pieces);
  c->fourier = NULL;
  c->samples = NULL;
  if (w->fourier) c->fourier = malloc(sizeof *c->fourier * (size_t)(2 * w->n_fourier + 1));
  if (w->samples) c->samples = malloc(sizeof *c->samples * (size_t)(4 * w->n_samples));
  if (!c->pieces || (w->fourier && !c->fourier) || (w->samples && !c->samples)) {
    wb_wing_destroy(c);
    return NULL;
  }
  if (w->samples)
    memcpy(c->samples, w->samples, sizeof *c->samples * (size_t)(4 * w->n_samples));
  memcpy(c->pieces, w->pieces, sizeof *c->pieces * (size_t)w->n_pieces);
  if (w->fourier)
    memcpy(c->fourier, w->fourier, sizeof *c->fourier * (size_t)(2 * w->n_fourier));
  return c;
}

void wb_wing_destroy(wb_wing *w) {
  if (!w) return;
  free(w->pieces);
  free(w->fourier);
  free(w->samples);
  free(w);
}

wb_planform_kind wb_wing_kind(const wb_wing *w) { return w->kind; }

const wb_wing_integrals *wb_wing_integrals_of(const wb_wing *w) {
  return &w->integrals;
}

double wb_wing_chord(const wb_wing *w, double y, double *x_le, double *x_te) {
  /* The tip station itself is taken from just inside, so that a square tip
   * keeps its chord under the lo ≤ v < hi counting rule. */
  if (y == w->integrals.y_tip) y = nextafter(y, -INFINITY);
  strip s = strip_at(w, 1, y, NULL);
  if (x_le) *x_le = s.lo;
  if (x_te) *x_te = s.hi;
  return s.len;
}

wb_status wb_wing_set_mass(wb_wing *w, double mass, wb_context *ctx) {
  if (!w) return wb_fail(ctx, WB_ERR_NULL, "wb_wing_set_mass: NULL wing");
  if (!(isfinite(mass) && mass >= 0.0))
    return wb_fail(ctx, WB_ERR_DOMAIN, "wb_wing_set_mass: mass = %g must be >= 0", mass);
  const wb_wing_integrals *I = &w->integrals;
  double sigma = mass / I->S_w; /* areal density of the plate */
  wb_wing_mass *m = &w->mass;
  memset(m, 0, sizeof *m);
  m->mass = mass;
  m->centroid[0] = I->S_x / I->S_w;
  m->centroid[1] = I->S_y / I->S_w;
  /* I = σ ∬ (|r|² E − r rᵀ) dx dy with r = (x, y, 0) */
  m->inertia[0] = sigma * I->S_yy;
  m->inertia[4] = sigma * I->S_xx;
  m->inertia[8] = sigma * (I->S_xx + I->S_yy);
  m->inertia[1] = m->inertia[3] = -sigma * I->S_xy;
  return WB_OK;
}

const wb_wing_mass *wb_wing_mass_of(const wb_wing *w) { return &w->mass; }

/* i-th of n Gauss-Legendre nodes on [−1, 1] by Newton's method on P_n. */
static void gauss_legendre(int n, int i, double *x, double *wt) {
  double z = cos(WB_PI * (i + 0.75) / (n + 0.5)), dp = 1.0;
  for (int it = 0; it < 100; it++) {
    double p0 = 1.0, p1 = z;
    for (int k = 2; k <= n; k++) {
      double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
      p0 = p1;
      p1 = p2;
    }
    dp = n * (z * p1 - p0) / (z * z - 1.0);
    double dz = p1 / dp;
    z -= dz;
    if (fabs(dz) < 1e-16) break;
  }
  *x = z;
  *wt = 2.0 / ((1.0 - z * z) * dp * dp);
}

/* Span stations at y = y_root + R(1 − cos φ)/2 with φ on Gauss-Legendre nodes
 * of [0, π]: the map clusters stations at root and tip and turns the square
 * root of a rounded tip into a smooth integrand. Chord points are
 * Gauss-Legendre nodes along the covered length of each station. Finally all
 * weights are scaled by S_w/Σw (a correction of the order of the span
 * quadrature error) so that they sum to S_w exactly. */
wb_status wb_wing_quadrature(const wb_wing *w, int n_span, int n_chord, double *x,
                             double *y, double *weight, wb_context *ctx) {
  if (!w || !x || !y || !weight)
    return wb_fail(ctx, WB_ERR_NULL, "wb_wing_quadrature: NULL argument");
  if (n_span < 1 || n_chord < 1)
    return wb_fail(ctx, WB_ERR_DOMAIN,
                   "wb_wing_quadrature: n_span = %d, n_chord = %d must be >= 1", n_span,
                   n_chord);
  double *cross = malloc(sizeof *cross * (size_t)w->n_pieces);
  if (!cross) return wb_fail(ctx, WB_ERR_NOMEM, "wb_wing_quadrature: out of memory");
  const wb_wing_integrals *I = &w->integrals;
  double total = 0.0;
  for (int i = 0; i < n_span; i++) {
    double xi, wi;
    gauss_legendre(n_span, i, &xi, &wi);
    double phi = 0.5 * WB_PI * (1.0 + xi);
    double ys = I->y_root + 0.5 * I->length * (1.0 - cos(phi));
    double wspan = 0.5 * WB_PI * wi * 0.5 * I->length * sin(phi);
    strip s = strip_at(w, 1, ys, cross);
    qsort(cross, (size_t)s.count, sizeof *cross, compare_double);
    for (int j = 0; j < n_chord; j++) {
      double eta, wj;
      gauss_legendre(n_chord, j, &eta, &wj);
      /* position along the covered length, then into the intervals */
      double l = 0.5 * s.len * (1.0 + eta), xs = s.lo;
      for (int k = 0; k + 1 < s.count; k += 2) {
        double seg = cross[k + 1] - cross[k];
        xs = cross[k] + fmin(l, seg);
        if (l <= seg) break;
        l -= seg;
      }
      int idx = i * n_chord + j;
      x[idx] = xs;
      y[idx] = ys;
      weight[idx] = wspan * 0.5 * s.len * wj;
      total += weight[idx];
    }
  }
  free(cross);
  if (!(total > 0.0))
    return wb_fail(ctx, WB_ERR_NUMERIC, "wb_wing_quadrature: no station covers the wing");
  for (int k = 0; k < n_span * n_chord; k++) weight[k] *= I->S_w / total;
  return WB_OK;
}
