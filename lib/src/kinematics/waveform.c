/* Periodic waveforms of the wing angles (wingbeat/waveform.h).
 *
 * Every family is evaluated analytically: g and its phase derivatives up to
 * the third, and the derivatives of g, g', g'' with respect to each
 * parameter. The object is one allocation (struct, parameters, parameter
 * names and, for splines, the spline's arrays), sized at creation, so copy is
 * a memcpy and eval never allocates.
 */
#include "base/compiler.h"
#include "wingbeat/waveform.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/wb_math.h"
#include "kinematics/kinematics_impl.h"
#include "numerics/cubic_spline.h"

#define NAME_LEN 16         /* "b1000000" fits */
#define MAX_FOURIER 100000  /* keeps the size arithmetic far from overflow */
#define MAX_SPLINE WB_CUBIC_SPLINE_MAX_KNOTS
#define SMALL_SHAPE 3e-3    /* below: series for ∂/∂K of the saturated sine */

/* ---- parameter descriptions -------------------------------------------- */

typedef struct param_spec {
  const char *name;
  double lower, upper;
  int lower_open, upper_open; /* 1 when the end point itself is invalid */
  int is_angle;
  double initial;
} param_spec;

static const param_spec P_OFFSET = {"offset", -HUGE_VAL, HUGE_VAL, 1, 1, 1, 0.0};
static const param_spec P_AMPLITUDE = {"amplitude", -HUGE_VAL, HUGE_VAL, 1, 1, 1, 0.0};
static const param_spec P_PHASE = {"phase", -HUGE_VAL, HUGE_VAL, 1, 1, 1, 0.0};
/* φ_pos (paper App. C) and K (Berman & Wang 2007): 0 and 1 make asin(K) or
 * 1/sqrt(1 − K²) degenerate. */
static const param_spec P_SHAPE_OPEN = {"shape", 0.0, 1.0, 1, 1, 0, 0.5};
/* φ_fea (paper App. C) is defined on the closed interval. */
static const param_spec P_SHAPE_FEA = {"shape", 0.0, 1.0, 0, 0, 0, 0.5};
/* C_η (Berman & Wang 2007): C → 0 is a sine only in the limit. */
static const param_spec P_SHAPE_C = {"shape", 0.0, HUGE_VAL, 1, 1, 0, 1.0};
/* Fourier coefficients and spline samples: unbounded angles, named per
 * waveform. */
static const param_spec P_FREE = {NULL, -HUGE_VAL, HUGE_VAL, 1, 1, 1, 0.0};

typedef struct family_info {
  const char *name;
  int fixed_count; /* parameter count, or -1 when it depends on `size` */
  const param_spec *params[4];
  unsigned flags; /* WB_WAVEFORM_HAS_MODE, _SIZED, _PHASE_HARMONIC (waveform.h) */
} family_info;

static const family_info FAMILIES[WB_WAVEFORM_FAMILY_COUNT] = {
    [WB_WAVEFORM_CONSTANT] = {"constant", 1, {&P_OFFSET}, 0},
    [WB_WAVEFORM_PAPER_POSITIONAL] = {"paper_positional", 3,
                                      {&P_OFFSET, &P_AMPLITUDE, &P_SHAPE_OPEN},
                                      WB_WAVEFORM_PHASE_HARMONIC},
    [WB_WAVEFORM_PAPER_ELEVATION] = {"paper_elevation", 2, {&P_OFFSET, &P_AMPLITUDE},
                                     WB_WAVEFORM_HAS_MODE | WB_WAVEFORM_PHASE_HARMONIC},
    [WB_WAVEFORM_PAPER_FEATHERING] = {"paper_feathering", 4,
                                      {&P_OFFSET, &P_AMPLITUDE, &P_SHAPE_FEA, &P_PHASE},
                                      WB_WAVEFORM_PHASE_HARMONIC},
    [WB_WAVEFORM_BW_STROKE] = {"bw_stroke", 4,
                               {&P_OFFSET, &P_AMPLITUDE, &P_SHAPE_OPEN, &P_PHASE}, 0},
    [WB_WAVEFORM_BW_ELEVATION] = {"bw_elevation", 3, {&P_OFFSET, &P_AMPLITUDE, &P_PHASE},
                                  WB_WAVEFORM_HAS_MODE},
    [WB_WAVEFORM_BW_PITCH] = {"bw_pitch", 4,
                              {&P_OFFSET, &P_AMPLITUDE, &P_SHAPE_C, &P_PHASE}, 0},
    [WB_WAVEFORM_FOURIER] = {"fourier", -1, {NULL}, WB_WAVEFORM_SIZED},
    [WB_WAVEFORM_SPLINE] = {"spline", -1, {&P_OFFSET}, WB_WAVEFORM_SIZED},
};

/* ---- the object ---------------------------------------------------------- */

struct wb_waveform {
  wb_waveform_family family;
  int mode;   /* paper elevation m ∈ {−1, 0, 1}; Berman & Wang N ∈ {1, 2} */
  int size;   /* Fourier order n, spline sample count N, else 0 */
  int np;     /* parameter count */
  size_t bytes; /* size of this allocation, for copy */
  double *p;  /* np parameters */
  char *names; /* np names of NAME_LEN bytes */
  /* Periodic spline of period 2π through the samples p[1..N], knots
   * spline.x; all zero (arrays NULL) for other families. */
  wb_cubic_spline spline;
  /* Functions of the parameters alone, refreshed whenever they change
   * (params_update) instead of per evaluation: F(K) and F'(K) of the
   * saturated sines (asin or tanh), K(φ) and K'(φ) of paper_feathering. */
  double shape_c[2];
};

static size_t spline_doubles(const wb_waveform *w) {
  return w->family == WB_WAVEFORM_SPLINE ? wb_cubic_spline_doubles(w->size) : 0;
}

/* Points the array members into the block that follows the struct. */
static void attach(wb_waveform *w) {
  double *d = (double *)(w + 1);
  w->p = d;
  d += w->np;
  if (w->family == WB_WAVEFORM_SPLINE) d = wb_cubic_spline_attach(&w->spline, d);
  w->names = (char *)d;
}

static const param_spec *spec_of(const wb_waveform *w, int j) {
  const family_info *f = &FAMILIES[w->family];
  if (f->fixed_count > 0) return f->params[j];
  if (w->family == WB_WAVEFORM_SPLINE && j == 0) return &P_OFFSET;
  return &P_FREE;
}

static void fill_names(wb_waveform *w) {
  for (int j = 0; j < w->np; j++) {
    char *dst = w->names + (size_t)j * NAME_LEN;
    const param_spec *sp = spec_of(w, j);
    if (sp->name)
      snprintf(dst, NAME_LEN, "%s", sp->name);
    else if (w->family == WB_WAVEFORM_FOURIER) /* a0, a1, b1, a2, b2, ... */
      snprintf(dst, NAME_LEN, "%c%d", j % 2 || j == 0 ? 'a' : 'b', (j + 1) / 2);
    else /* spline samples */
      snprintf(dst, NAME_LEN, "y%d", j - 1);
  }
}

/* Recomputes m for the current samples p[1..N]. */
static void params_update(wb_waveform *w);

/* ---- create / copy / destroy -------------------------------------------- */

static int param_count_for(wb_waveform_family family, int size) {
  if (family == WB_WAVEFORM_FOURIER) return 2 * size + 1;
  if (family == WB_WAVEFORM_SPLINE) return size + 1;
  return FAMILIES[family].fixed_count;
}

unsigned wb_waveform_family_flags(wb_waveform_family family) {
  if ((int)family < 0 || family >= WB_WAVEFORM_FAMILY_COUNT) return 0;
  return FAMILIES[family].flags;
}

static int has_mode(wb_waveform_family family) {
  return (wb_waveform_family_flags(family) & WB_WAVEFORM_HAS_MODE) != 0;
}

wb_waveform *wb_waveform_create(wb_waveform_family family, int size, wb_context *ctx) {
  if ((int)family < 0 || family >= WB_WAVEFORM_FAMILY_COUNT) {
    wb_fail(ctx, WB_ERR_DOMAIN, "waveform: unknown family %d", (int)family);
    return NULL;
  }
  if (family == WB_WAVEFORM_FOURIER && (size < 0 || size > MAX_FOURIER)) {
    wb_fail(ctx, WB_ERR_DOMAIN, "fourier: order %d outside [0, %d]", size, MAX_FOURIER);
    return NULL;
  }
  if (family == WB_WAVEFORM_SPLINE && (size < 4 || size > MAX_SPLINE)) {
    wb_fail(ctx, WB_ERR_DOMAIN, "spline: sample count %d outside [4, %d]", size,
            MAX_SPLINE);
    return NULL;
  }
  wb_waveform shape = {.family = family};
  shape.size = (family == WB_WAVEFORM_FOURIER || family == WB_WAVEFORM_SPLINE) ? size : 0;
  shape.np = param_count_for(family, shape.size);
  if (family == WB_WAVEFORM_SPLINE)
    shape.spline = wb_cubic_spline_init(WB_CUBIC_SPLINE_PERIODIC, size, WB_TWO_PI);
  size_t ndouble = (size_t)shape.np + spline_doubles(&shape);
  shape.bytes = sizeof(wb_waveform) + ndouble * sizeof(double) + (size_t)shape.np * NAME_LEN;
  wb_waveform *w = malloc(shape.bytes);
  if (!w) {
    wb_fail(ctx, WB_ERR_NOMEM, "waveform: out of memory (%zu bytes)", shape.bytes);
    return NULL;
  }
  *w = shape;
  w->mode = family == WB_WAVEFORM_BW_ELEVATION ? 1 : 0;
  attach(w);
  for (int j = 0; j < w->np; j++) w->p[j] = spec_of(w, j)->initial;
  fill_names(w);
  if (family == WB_WAVEFORM_SPLINE) {
    for (int i = 0; i < size; i++) w->spline.x[i] = wb_spline_default_knot(i, size);
    wb_cubic_spline_factor(&w->spline);
  }
  params_update(w);
  return w;
}

wb_waveform *wb_waveform_copy(const wb_waveform *w) {
  if (!w) return NULL;
  wb_waveform *c = malloc(w->bytes);
  if (!c) return NULL;
  memcpy(c, w, w->bytes);
  attach(c);
  return c;
}

void wb_waveform_destroy(wb_waveform *w) { free(w); }

/* ---- names and parameter queries ---------------------------------------- */

wb_waveform_family wb_waveform_family_of(const wb_waveform *w) {
  return w ? w->family : WB_WAVEFORM_FAMILY_COUNT;
}

const char *wb_waveform_family_name(wb_waveform_family family) {
  if ((int)family < 0 || family >= WB_WAVEFORM_FAMILY_COUNT) return NULL;
  return FAMILIES[family].name;
}

wb_status wb_waveform_family_from_name(const char *name, wb_waveform_family *family) {
  if (!name || !family) return WB_ERR_NULL;
  for (int f = 0; f < WB_WAVEFORM_FAMILY_COUNT; f++) {
    if (strcmp(name, FAMILIES[f].name) == 0) {
      *family = (wb_waveform_family)f;
      return WB_OK;
    }
  }
  return WB_ERR_NOT_FOUND;
}

int wb_waveform_param_count(const wb_waveform *w) { return w ? w->np : 0; }

const char *wb_waveform_param_name(const wb_waveform *w, int j) {
  if (!w || j < 0 || j >= w->np) return NULL;
  return w->names + (size_t)j * NAME_LEN;
}

int wb_waveform_param_index(const wb_waveform *w, const char *name) {
  if (!w || !name) return -1;
  for (int j = 0; j < w->np; j++)
    if (strcmp(name, wb_waveform_param_name(w, j)) == 0) return j;
  return -1;
}

int wb_waveform_param_is_angle(const wb_waveform *w, int j) {
  if (!w || j < 0 || j >= w->np) return 0;
  return spec_of(w, j)->is_angle;
}

void wb_waveform_param_bounds(const wb_waveform *w, int j, double *lower, double *upper) {
  int ok = w && j >= 0 && j < w->np;
  const param_spec *sp = ok ? spec_of(w, j) : NULL;
  if (lower) *lower = ok ? sp->lower : NAN;
  if (upper) *upper = ok ? sp->upper : NAN;
}

const double *wb_waveform_params(const wb_waveform *w) { return w ? w->p : NULL; }

/* ---- setters -------------------------------------------------------------- */

static wb_status check_value(const wb_waveform *w, int j, double v, wb_context *ctx) {
  const param_spec *sp = spec_of(w, j);
  const char *fam = FAMILIES[w->family].name, *name = wb_waveform_param_name(w, j);
  if (!isfinite(v)) return wb_fail(ctx, WB_ERR_NONFINITE, "%s: %s is %g", fam, name, v);
  int below = sp->lower_open ? !(v > sp->lower) : !(v >= sp->lower);
  int above = sp->upper_open ? !(v < sp->upper) : !(v <= sp->upper);
  if (below || above)
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: %s = %.17g outside %c%g, %g%c", fam, name, v,
                   sp->lower_open ? '(' : '[', sp->lower, sp->upper,
                   sp->upper_open ? ')' : ']');
  return WB_OK;
}

wb_status wb_waveform_set_params(wb_waveform *w, const double *p, wb_context *ctx) {
  if (!w || !p) return wb_fail(ctx, WB_ERR_NULL, "waveform_set_params: NULL %s", w ? "p" : "w");
  for (int j = 0; j < w->np; j++) {
    wb_status st = check_value(w, j, p[j], ctx);
    if (st != WB_OK) return st;
  }
  memmove(w->p, p, (size_t)w->np * sizeof(double));
  params_update(w);
  return WB_OK;
}

wb_status wb_waveform_set_param(wb_waveform *w, int j, double value, wb_context *ctx) {
  if (!w) return wb_fail(ctx, WB_ERR_NULL, "waveform_set_param: NULL waveform");
  if (j < 0 || j >= w->np)
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: parameter index %d outside [0, %d)",
                   FAMILIES[w->family].name, j, w->np);
  wb_status st = check_value(w, j, value, ctx);
  if (st != WB_OK) return st;
  w->p[j] = value;
  params_update(w);
  return WB_OK;
}

int wb_waveform_mode(const wb_waveform *w) { return w ? w->mode : 0; }

wb_status wb_waveform_set_mode(wb_waveform *w, int mode, wb_context *ctx) {
  if (!w) return wb_fail(ctx, WB_ERR_NULL, "waveform_set_mode: NULL waveform");
  if (!has_mode(w->family))
    return wb_fail(ctx, WB_ERR_UNSUPPORTED, "%s: has no discrete mode",
                   FAMILIES[w->family].name);
  if (w->family == WB_WAVEFORM_PAPER_ELEVATION && (mode < -1 || mode > 1))
    return wb_fail(ctx, WB_ERR_DOMAIN, "paper_elevation: mode %d not in {-1, 0, 1}", mode);
  if (w->family == WB_WAVEFORM_BW_ELEVATION && mode != 1 && mode != 2)
    return wb_fail(ctx, WB_ERR_DOMAIN, "bw_elevation: N = %d not in {1, 2}", mode);
  w->mode = mode;
  return WB_OK;
}

wb_status wb_waveform_set_knots(wb_waveform *w, const double *s, wb_context *ctx) {
  if (!w || !s) return wb_fail(ctx, WB_ERR_NULL, "waveform_set_knots: NULL %s", w ? "s" : "w");
  if (w->family != WB_WAVEFORM_SPLINE)
    return wb_fail(ctx, WB_ERR_UNSUPPORTED, "%s: has no knots", FAMILIES[w->family].name);
  for (int i = 0; i < w->size; i++) {
    if (!isfinite(s[i])) return wb_fail(ctx, WB_ERR_NONFINITE, "spline: knot %d is %g", i, s[i]);
    if (!(s[i] >= 0.0 && s[i] < WB_TWO_PI))
      return wb_fail(ctx, WB_ERR_DOMAIN, "spline: knot %d = %.17g outside [0, 2pi)", i, s[i]);
    if (i > 0 && !(s[i] > s[i - 1]))
      return wb_fail(ctx, WB_ERR_DOMAIN, "spline: knots not strictly increasing at %d", i);
  }
  memmove(w->spline.x, s, (size_t)w->size * sizeof(double));
  wb_cubic_spline_factor(&w->spline);
  params_update(w);
  return WB_OK;
}

const double *wb_waveform_knots(const wb_waveform *w) { return w ? w->spline.x : NULL; }

/* ---- evaluation helpers ---------------------------------------------------- */

/* Forced inline (SC_INLINE) where the value path (wb_waveform_eval_sc)
 * needs it to drop what it does not use. */
#define SC_INLINE WB_ALWAYS_INLINE

/* Phase derivatives d^k/ds^k of a cos(x) + b sin(x) with x = n s + const,
 * for k = 0 .. nk−1, given c = cos x and sn = sin x. Each derivative rotates
 * (a, b) to (n b, −n a). */
static void harmonic_jet(double n, double c, double sn, double a, double b, int nk,
                         double *out) {
  for (int k = 0; k < nk; k++) {
    out[k] = a * c + b * sn;
    double an = n * b;
    b = -n * a;
    a = an;
  }
}

static void set_dg(double *dg, int np, int j, const double d[3]) {
  for (int k = 0; k < 3; k++) dg[k * np + j] = d[k];
}

/* The offset is parameter 0 of every family and enters g only. */
static void add_offset(const wb_waveform *w, double g[4], double *dg) {
  g[0] += w->p[0];
  if (dg) set_dg(dg, w->np, 0, (const double[3]){1.0, 0.0, 0.0});
}

/* Outer function of a saturated sine: F(u), F'(u), F''(u), F'''(u), and the
 * series coefficients of F(u) = u + c3 u³ + c5 u⁵ + O(u⁷). */
typedef struct outer_jet {
  double f[4];
  double c3, c5;
} outer_jet;

static outer_jet asin_jet(double u) {
  double r = 1.0 / sqrt((1.0 - u) * (1.0 + u)); /* (1 − u²)^(−1/2) */
  outer_jet o = {{asin(u), r, u * r * r * r, (1.0 + 2.0 * u * u) * r * r * r * r * r},
                 1.0 / 6.0, 3.0 / 40.0};
  return o;
}

static outer_jet tanh_jet(double u) {
  double t = tanh(u), c = cosh(u);
  double sech2 = 1.0 / (c * c); /* not 1 − t², which cancels for large |u| */
  outer_jet o = {{t, sech2, -2.0 * t * sech2, sech2 * (6.0 * t * t - 2.0)}, -1.0 / 3.0, 2.0 / 15.0};
  return o;
}

/* Saturated sine R(x; K) = F(K sin x) / F(K) with x = s + const, given
 * sx = sin x, cx = cos x, the outer jet at u = K sin x and F(K), F'(K).
 * r[0..3] = phase derivatives of R, dr[0..2] = ∂R^(k)/∂K (dr NULL: not
 * wanted). This is the shape of the paper's θ_pos (App. C, F = asin) and of
 * Berman & Wang's stroke (F = asin) and pitch (F = tanh).
 *
 * With q = K sin x, h = F(q): by Faà di Bruno
 *   h' = F' q',  h'' = F'' q'² + F' q'',  h''' = F''' q'³ + 3 F'' q' q'' + F' q'''
 * and, since ∂q^(k)/∂K = q^(k)/K = σ^(k) with σ = sin x,
 *   ∂h/∂K = F' σ,  ∂h'/∂K = F'' σ q' + F' σ',
 *   ∂h''/∂K = F''' σ q'² + 2 F'' q' σ' + F'' σ q'' + F' σ''.
 * ∂R/∂K = (∂h/∂K − R F'(K)) / F(K) cancels to O(K) for small K (relative
 * rounding error ~ 10 ε / K²), so below SMALL_SHAPE the series
 *   R = σ + c3 K² (σ³ − σ) + K⁴ [c5 (σ⁵ − σ) − c3² (σ³ − σ)] + O(K⁶)
 * is differentiated instead (relative truncation error ~ K⁴); both errors
 * are ~1e-10 at the switch. */
static SC_INLINE void saturated_sine(double sx, double cx, double K, const outer_jet *o,
                           double FK, double dFK, double r[4], double dr[3]) {
  const double *F = o->f;
  double q1 = K * cx, q2 = -K * sx, q3 = -K * cx;
  double s0 = sx, s1 = cx, s2 = -sx;
  r[0] = F[0] / FK;
  r[1] = F[1] * q1 / FK;
  r[2] = (F[2] * q1 * q1 + F[1] * q2) / FK;
  r[3] = (F[3] * q1 * q1 * q1 + 3.0 * F[2] * q1 * q2 + F[1] * q3) / FK;
  if (!dr) return; /* the value alone */
  if (K < SMALL_SHAPE) {
    /* p3 = σ³ − σ, p5 = σ⁵ − σ and their phase derivatives (σ' = cos x) */
    double sq = sx * sx, cu = sq * sx, qu = sq * sq, c2 = cx * cx;
    double p3[3] = {cu - sx, (3.0 * sq - 1.0) * cx, 6.0 * sx * c2 - 3.0 * cu + sx};
    double p5[3] = {qu * sx - sx, (5.0 * qu - 1.0) * cx,
                    20.0 * cu * c2 - 5.0 * qu * sx + sx};
    for (int k = 0; k < 3; k++)
      dr[k] = 2.0 * o->c3 * K * p3[k] +
              4.0 * K * K * K * (o->c5 * p5[k] - o->c3 * o->c3 * p3[k]);
    return;
  }
  double dh0 = F[1] * s0;
  double dh1 = F[2] * s0 * q1 + F[1] * s1;
  double dh2 = F[3] * s0 * q1 * q1 + 2.0 * F[2] * q1 * s1 + F[2] * s0 * q2 + F[1] * s2;
  dr[0] = (dh0 - r[0] * dFK) / FK;
  dr[1] = (dh1 - r[1] * dFK) / FK;
  dr[2] = (dh2 - r[2] * dFK) / FK;
}

/* g = offset + A R(x; K), parameters (offset, A, K[, phase]) with x = s + Φ
 * when phase_index ≥ 0; ∂g^(k)/∂Φ = g^(k+1). */
static SC_INLINE void saturated_waveform(const wb_waveform *w, double sx, double cx, int is_tanh,
                               int phase_index, double g[4], double *dg) {
  double A = w->p[1], K = w->p[2], r[4], dr[3];
  outer_jet o = is_tanh ? tanh_jet(K * sx) : asin_jet(K * sx);
  /* F(K), F'(K): w->shape_c (params_update) */
  saturated_sine(sx, cx, K, &o, w->shape_c[0], w->shape_c[1], r, dg ? dr : NULL);
  for (int k = 0; k < 4; k++) g[k] = A * r[k];
  if (dg) {
    set_dg(dg, w->np, 1, r);
    set_dg(dg, w->np, 2, (const double[3]){A * dr[0], A * dr[1], A * dr[2]});
    if (phase_index >= 0) set_dg(dg, w->np, phase_index, g + 1);
  }
  add_offset(w, g, dg);
}

/* Paper App. C: θ_pos = A / asin(φ) · asin(φ sin(s + π/2)). */
static void eval_paper_positional(const wb_waveform *w, double s, double g[4], double *dg) {
  /* sin(s + π/2) = cos s and cos(s + π/2) = −sin s, without rounding π/2 */
  saturated_waveform(w, cos(s), -sin(s), 0, -1, g, dg);
}

/* Berman & Wang 2007 stroke: φ = A / asin(K) · asin(K sin(s + Φ)). */
static void eval_bw_stroke(const wb_waveform *w, double s, double g[4], double *dg) {
  double x = s + w->p[3];
  saturated_waveform(w, sin(x), cos(x), 0, 3, g, dg);
}

/* Berman & Wang 2007 pitch: η = A / tanh(C) · tanh(C sin(s + Φ)). */
static void eval_bw_pitch(const wb_waveform *w, double s, double g[4], double *dg) {
  double x = s + w->p[3];
  saturated_waveform(w, sin(x), cos(x), 1, 3, g, dg);
}

/* g = offset + A e(s) for a harmonic e with phase derivatives e[0..3]. */
static void amplitude_waveform(const wb_waveform *w, const double e[4], double g[4],
                               double *dg) {
  for (int k = 0; k < 4; k++) g[k] = w->p[1] * e[k];
  if (dg) set_dg(dg, w->np, 1, e);
  add_offset(w, g, dg);
}

/* Paper App. C θ_ele: m = −1: A (cos 2s − 1); m = 0: A sin s; m = 1: A sin 2s. */
static void eval_paper_elevation(const wb_waveform *w, double s, double g[4], double *dg) {
  double e[4];
  double n = w->mode == 0 ? 1.0 : 2.0;
  double a = w->mode == -1 ? 1.0 : 0.0;
  harmonic_jet(n, cos(n * s), sin(n * s), a, 1.0 - a, 4, e);
  e[0] -= a;
  amplitude_waveform(w, e, g, dg);
}

/* Berman & Wang 2007 elevation: θ = A cos(N s + Φ). */
static void eval_bw_elevation(const wb_waveform *w, double s, double g[4], double *dg) {
  double n = w->mode, x = n * s + w->p[2], c = cos(x), sn = sin(x), e[4];
  harmonic_jet(n, c, sn, 1.0, 0.0, 4, e);
  amplitude_waveform(w, e, g, dg);
  if (dg) {
    double d[3]; /* ∂/∂Φ of d^k/ds^k cos x: the jet of −sin x */
    harmonic_jet(n, c, sn, 0.0, -1.0, 3, d);
    for (int k = 0; k < 3; k++) d[k] *= w->p[1];
    set_dg(dg, w->np, 2, d);
  }
}

/* Paper App. C: K(φ) = −sqrt(27 (1 − φ) / (3 − 2φ)³) for φ ≤ 0.9 and
 * −1 / (2φ − 1) above. At φ = 0.9 both branches give K = −1.25 and
 * dK/dφ = 3.125, so K is continuously differentiable; d²K/dφ² jumps there
 * (the derivatives ∂g/∂φ are continuous, their φ-derivatives are not). */
static void feathering_gain(double phi, double *K, double *dK) {
  if (phi <= 0.9) {
    double b = 3.0 - 2.0 * phi;
    double u = 27.0 * (1.0 - phi) / (b * b * b);
    double du = 27.0 * (3.0 - 4.0 * phi) / (b * b * b * b);
    *K = -sqrt(u);
    *dK = -du / (2.0 * sqrt(u));
  } else {
    double b = 2.0 * phi - 1.0;
    *K = -1.0 / b;
    *dK = 2.0 / (b * b);
  }
}

static void params_update(wb_waveform *w) {
  w->shape_c[0] = w->shape_c[1] = 0.0;
  switch (w->family) {
  case WB_WAVEFORM_SPLINE: wb_cubic_spline_update(&w->spline, w->p + 1); break;
  case WB_WAVEFORM_PAPER_POSITIONAL:
  case WB_WAVEFORM_BW_STROKE:
  case WB_WAVEFORM_BW_PITCH: {
    outer_jet ok = w->family == WB_WAVEFORM_BW_PITCH ? tanh_jet(w->p[2]) : asin_jet(w->p[2]);
    w->shape_c[0] = ok.f[0];
    w->shape_c[1] = ok.f[1];
    break;
  }
  case WB_WAVEFORM_PAPER_FEATHERING:
    feathering_gain(w->p[2], &w->shape_c[0], &w->shape_c[1]);
    break;
  default: break;
  }
}

/* Jets of sin x and sin 3x from sin x, cos x: the third harmonic by the
 * triple-angle formulas (absolute error a few 1e-16, as that of rounding
 * 3x itself) instead of a second sin/cos pair. */
static void feathering_harmonics(double sin_x, double cos_x, double s1[4], double s3[4]) {
  harmonic_jet(1.0, cos_x, sin_x, 0.0, 1.0, 4, s1);
  const double c3 = cos_x * (4.0 * cos_x * cos_x - 3.0), sn3 = sin_x * (3.0 - 4.0 * sin_x * sin_x);
  harmonic_jet(3.0, c3, sn3, 0.0, 1.0, 4, s3);
}

/* Paper App. C: θ_fea = A K(φ) (φ sin x + (1 − φ) sin 3x), x = s + δ, given
 * sin x and cos x. */
static void paper_feathering(const wb_waveform *w, double sin_x, double cos_x, double g[4],
                             double *dg) {
  double A = w->p[1], phi = w->p[2], s1[4], s3[4];
  const double K = w->shape_c[0], dK = w->shape_c[1]; /* feathering_gain(φ) */
  feathering_harmonics(sin_x, cos_x, s1, s3);
  double b[4];
  for (int k = 0; k < 4; k++) {
    b[k] = phi * s1[k] + (1.0 - phi) * s3[k];
    g[k] = A * K * b[k];
  }
  if (dg) {
    double dA[3], dphi[3];
    for (int k = 0; k < 3; k++) {
      dA[k] = K * b[k];
      dphi[k] = A * (dK * b[k] + K * (s1[k] - s3[k]));
    }
    set_dg(dg, w->np, 1, dA);
    set_dg(dg, w->np, 2, dphi);
    set_dg(dg, w->np, 3, g + 1);
  }
  add_offset(w, g, dg);
}

static void eval_paper_feathering(const wb_waveform *w, double s, double g[4], double *dg) {
  double x = s + w->p[3];
  paper_feathering(w, sin(x), cos(x), g, dg);
}

/* g = a0 + Σ_k a_k cos(k s) + b_k sin(k s); parameters a0, a1, b1, ... */
static void eval_fourier(const wb_waveform *w, double s, double g[4], double *dg) {
  for (int k = 0; k < 4; k++) g[k] = 0.0;
  for (int k = 1; k <= w->size; k++) {
    double c = cos(k * s), sn = sin(k * s), h[4];
    harmonic_jet(k, c, sn, w->p[2 * k - 1], w->p[2 * k], 4, h);
    for (int i = 0; i < 4; i++) g[i] += h[i];
    if (dg) {
      harmonic_jet(k, c, sn, 1.0, 0.0, 3, h);
      set_dg(dg, w->np, 2 * k - 1, h);
      harmonic_jet(k, c, sn, 0.0, 1.0, 3, h);
      set_dg(dg, w->np, 2 * k, h);
    }
  }
  add_offset(w, g, dg);
}

/* Periodic cubic spline of the samples p[1..N] (cubic_spline.h). */
static void eval_spline(const wb_waveform *w, double s, double g[4], double *dg) {
  wb_cubic_spline_eval(&w->spline, w->p + 1, s, g, dg ? dg + 1 : NULL, (size_t)w->np);
  add_offset(w, g, dg);
}

static void eval_constant(const wb_waveform *w, double s, double g[4], double *dg) {
  (void)s;
  g[0] = g[1] = g[2] = g[3] = 0.0;
  add_offset(w, g, dg);
}

typedef void (*eval_fn)(const wb_waveform *, double, double[4], double *);

static const eval_fn EVALUATORS[WB_WAVEFORM_FAMILY_COUNT] = {
    [WB_WAVEFORM_CONSTANT] = eval_constant,
    [WB_WAVEFORM_PAPER_POSITIONAL] = eval_paper_positional,
    [WB_WAVEFORM_PAPER_ELEVATION] = eval_paper_elevation,
    [WB_WAVEFORM_PAPER_FEATHERING] = eval_paper_feathering,
    [WB_WAVEFORM_BW_STROKE] = eval_bw_stroke,
    [WB_WAVEFORM_BW_ELEVATION] = eval_bw_elevation,
    [WB_WAVEFORM_BW_PITCH] = eval_bw_pitch,
    [WB_WAVEFORM_FOURIER] = eval_fourier,
    [WB_WAVEFORM_SPLINE] = eval_spline,
};

int wb_waveform_same(const wb_waveform *a, const wb_waveform *b) {
  if (!a || !b) return 0;
  if (a == b) return 1;
  if (a->family != b->family || a->mode != b->mode || a->size != b->size || a->np != b->np)
    return 0;
  if (memcmp(a->p, b->p, sizeof(double) * (size_t)a->np) != 0) return 0;
  return a->family != WB_WAVEFORM_SPLINE ||
         memcmp(a->spline.x, b->spline.x, sizeof(double) * (size_t)a->size) == 0;
}

/* The families whose harmonics are of s itself take the caller's sin s and
 * cos s, exactly what they would compute: cos(1.0 · s) = cos s, and
 * s + δ = s for δ = 0 (s ≠ 0; −0 + 0 = +0). */

/* Forced inline into the two entry points below, so that the value one
 * is compiled with dg = NULL as before the derivatives shared it. */
static SC_INLINE void eval_sc(const wb_waveform *w, double s, double sin_s, double cos_s,
                              double g[4], double *dg) {
  if (!w || !g || !isfinite(s)) {
    wb_waveform_eval(w, s, g, dg);
    return;
  }
  switch (w->family) {
  case WB_WAVEFORM_PAPER_POSITIONAL:
    saturated_waveform(w, cos_s, -sin_s, 0, -1, g, dg);
    return;
  case WB_WAVEFORM_PAPER_ELEVATION:
    if (w->mode == 0) {
      double e[4];
      harmonic_jet(1.0, cos_s, sin_s, 0.0, 1.0, 4, e);
      e[0] -= 0.0;
      amplitude_waveform(w, e, g, dg);
      return;
    }
    break;
  case WB_WAVEFORM_PAPER_FEATHERING:
    if (w->p[3] == 0.0 && s != 0.0) {
      paper_feathering(w, sin_s, cos_s, g, dg);
      return;
    }
    break;
  default: break;
  }
  EVALUATORS[w->family](w, s, g, dg);
}

const double *wb_waveform_shape_consts(const wb_waveform *w) { return w->shape_c; }

/* The first n phase derivatives of eval_sc into g (n a constant at each
 * call): the others are left in a local, whose arithmetic the compiler then
 * drops. */
static SC_INLINE void eval_sc_first(const wb_waveform *w, double s, double sin_s, double cos_s,
                                    int n, double *g) {
  double j[4];
  eval_sc(w, s, sin_s, cos_s, j, NULL);
  for (int k = 0; k < n; k++) g[k] = j[k];
}

void wb_waveform_eval_sc(const wb_waveform *w, double s, double sin_s, double cos_s,
                         double g[3]) {
  eval_sc_first(w, s, sin_s, cos_s, 3, g);
}

void wb_waveform_rates_sc(const wb_waveform *w, double s, double sin_s, double cos_s,
                          double g[2]) {
  eval_sc_first(w, s, sin_s, cos_s, 2, g);
}

void wb_waveform_eval_sc_d(const wb_waveform *w, double s, double sin_s, double cos_s,
                           double g[4], double *dg) {
  eval_sc(w, s, sin_s, cos_s, g, dg);
}

void wb_waveform_eval(const wb_waveform *w, double s, double g[4], double *dg) {
  if (!g) return;
  if (!w || !isfinite(s)) {
    /* no status to return: poison the outputs instead */
    for (int k = 0; k < 4; k++) g[k] = NAN;
    if (w && dg)
      for (int j = 0; j < 3 * w->np; j++) dg[j] = NAN;
    return;
  }
  EVALUATORS[w->family](w, s, g, dg);
}
