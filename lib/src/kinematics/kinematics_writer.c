/* Kinematics file writer (wb_kinematics_write, wb_kinematics_print): the
 * inverse of kinematics_file.c, so that an optimizer's result is a
 * file `wingbeat eval --kinematics` reads directly. Values are written with
 * %.17g in radians (keys without _deg, so reading them back gives the same
 * doubles), angles followed by a comment with their value in degrees;
 * lists go four values per line on indented continuation lines, for
 * people reading the file. Signals that are the constant 0
 * (what a missing body section means) are left out. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "base/wb_math.h"
#include "kinematics/kinematics_impl.h"
#include "wingbeat/io.h"
#include "wingbeat/kinematics.h"
#include "wingbeat/waveform.h"

static void comment_lines(FILE *f, const char *comment) {
  if (!comment) return;
  const char *s = comment;
  while (*s) {
    const char *nl = strchr(s, '\n');
    size_t n = nl ? (size_t)(nl - s) : strlen(s);
    fprintf(f, ";%s%.*s\n", n ? " " : "", (int)n, s);
    if (!nl) break;
    s = nl + 1;
  }
}

static void value_line(FILE *f, const char *key, double v, int angle) {
  if (angle)
    fprintf(f, "%s = %.17g ; %.6g deg\n", key, v, v / WB_DEG);
  else
    fprintf(f, "%s = %.17g\n", key, v);
}

/* v[0..n-1], each through `map` (NULL: as it is), four a line. */
static void list_lines(FILE *f, const char *key, const double *v, int n,
                       double (*map)(double)) {
  fprintf(f, "%s =", key);
  for (int i = 0; i < n; i++) {
    if (i > 0 && i % 4 == 0) fprintf(f, "\n   ");
    fprintf(f, " %.17g", map ? map(v[i]) : v[i]);
  }
  fputc('\n', f);
}

/* The knot's fraction of the cycle that the reader turns back into the
 * same phase (it multiplies by 2π): phase / 2π rounded, or the nearest
 * neighbour that is exact (about 2 % of phases need one). Every phase the
 * reader made is such a product; one set otherwise (wb_waveform_set_knots)
 * may not be -- measured, 15 % of random phases in [0.25, 4), none in
 * [4, 2π) -- and then reads back one ulp off. */
static double knot_fraction(double phase) {
  const double two_pi = WB_TWO_PI;
  const double f = phase / two_pi;
  double up = f, down = f;
  for (int k = 0; k < 4; k++) {
    if (up * two_pi == phase) return up;
    if (down * two_pi == phase) return down;
    up = nextafter(up, HUGE_VAL);
    down = nextafter(down, -HUGE_VAL);
  }
  return f;
}

/* 1 when a spline's knots are those the reader makes when none are given. */
static int default_knots(const double *knots, int n) {
  for (int i = 0; i < n; i++)
    if (knots[i] != wb_spline_default_knot(i, n)) return 0;
  return 1;
}

static void waveform_section(FILE *f, const char *section, const wb_waveform *w) {
  wb_waveform_family fam = wb_waveform_family_of(w);
  const double *p = wb_waveform_params(w);
  const int np = wb_waveform_param_count(w);
  fprintf(f, "\n[%s]\nfamily = %s\n", section, wb_waveform_family_name(fam));
  switch (fam) {
  case WB_WAVEFORM_FOURIER: { /* order ≤ 256, checked by the caller */
    const int n = (np - 1) / 2;
    double a[256], b[256];
    fprintf(f, "order = %d\n", n);
    value_line(f, "a0", p[0], 1);
    for (int m = 0; m < n; m++) {
      a[m] = p[1 + 2 * m];
      b[m] = p[2 + 2 * m];
    }
    if (n > 0) {
      list_lines(f, "a", a, n, NULL);
      list_lines(f, "b", b, n, NULL);
    }
    break;
  }
  case WB_WAVEFORM_SPLINE: {
    const int n = np - 1;
    value_line(f, "offset", p[0], 1);
    fprintf(f, "samples = %d\n", n);
    list_lines(f, "y", p + 1, n, NULL);
    const double *knots = wb_waveform_knots(w);
    if (knots && !default_knots(knots, n)) list_lines(f, "knots", knots, n, knot_fraction);
    break;
  }
  default:
    for (int j = 0; j < np; j++)
      value_line(f, wb_waveform_param_name(w, j), p[j], wb_waveform_param_is_angle(w, j));
    if (wb_waveform_family_flags(fam) & WB_WAVEFORM_HAS_MODE)
      fprintf(f, "mode = %d\n", wb_waveform_mode(w));
    break;
  }
}

static int is_angle_channel(wb_body_channel c) {
  return c == WB_BODY_STROKE_PLANE || c == WB_BODY_ROLL || c == WB_BODY_PITCH ||
         c == WB_BODY_YAW;
}

static void body_section(FILE *f, wb_body_channel c, const wb_signal *s) {
  const double *p = wb_signal_params(s);
  const int np = wb_signal_param_count(s);
  const int angle = is_angle_channel(c);
  wb_signal_kind kind = wb_signal_kind_of(s);
  if (kind == WB_SIGNAL_CONSTANT && p[0] == 0.0) return; /* the default */
  fprintf(f, "\n[body.%s]\n", wb_body_channel_name(c));
  switch (kind) {
  case WB_SIGNAL_CONSTANT:
    fprintf(f, "kind = constant\n");
    value_line(f, "mean", p[0], angle);
    break;
  case WB_SIGNAL_SINUSOID:
    fprintf(f, "kind = sinusoid\n");
    value_line(f, "mean", p[0], angle);
    value_line(f, "amplitude", p[1], angle);
    value_line(f, "frequency", p[2], 0);
    value_line(f, "phase", p[3], 1);
    break;
  case WB_SIGNAL_TABLE:
    fprintf(f, "kind = table\n");
    list_lines(f, "t", wb_signal_times(s), np, NULL);
    list_lines(f, "y", p, np, NULL);
    break;
  }
}

wb_status wb_kinematics_print(const wb_kinematics *k, FILE *f, const char *comment,
                              wb_context *ctx) {
  if (!k || !f) return wb_fail(ctx, WB_ERR_NULL, "wb_kinematics_print: NULL argument");
  for (int a = 0; a < 3; a++)
    for (int side = 0; side < 2; side++) {
      const wb_waveform *w = wb_kinematics_angle(k, (wb_side)side, (wb_wing_angle)a);
      if (w && wb_waveform_param_count(w) > 1 + 2 * 256 &&
          wb_waveform_family_of(w) == WB_WAVEFORM_FOURIER)
        return wb_fail(ctx, WB_ERR_UNSUPPORTED,
                       "wb_kinematics_print: Fourier order above 256");
    }
  comment_lines(f, comment);
  const int sym = wb_kinematics_symmetric(k);
  fprintf(f, "\n[kinematics]\n");
  value_line(f, "frequency", wb_kinematics_frequency(k), 0);
  fprintf(f, "symmetric = %d\n", sym);
  /* what they were made for: `wingbeat eval --kinematics` uses them */
  if (*wb_kinematics_insect(k)) fprintf(f, "insect = %s\n", wb_kinematics_insect(k));
  if (wb_kinematics_steps(k) > 0) fprintf(f, "steps = %d\n", wb_kinematics_steps(k));
  for (int side = 0; side < (sym ? 1 : 2); side++)
    for (int a = 0; a < 3; a++) {
      char section[64];
      const char *an = wb_wing_angle_name((wb_wing_angle)a);
      if (sym)
        snprintf(section, sizeof section, "%s", an);
      else
        snprintf(section, sizeof section, "%s.%s", wb_side_name((wb_side)side), an);
      waveform_section(f, section, wb_kinematics_angle(k, (wb_side)side, (wb_wing_angle)a));
    }
  for (int c = 0; c < WB_BODY_CHANNEL_COUNT; c++)
    body_section(f, (wb_body_channel)c, wb_kinematics_body(k, (wb_body_channel)c));
  return ferror(f) ? wb_fail(ctx, WB_ERR_IO, "wb_kinematics_print: write error") : WB_OK;
}

wb_status wb_kinematics_write(const wb_kinematics *k, const char *path, const char *comment,
                              wb_context *ctx) {
  if (!k || !path) return wb_fail(ctx, WB_ERR_NULL, "wb_kinematics_write: NULL argument");
  wb_output *out = wb_output_open(path, ctx);
  if (!out) return wb_context_status(ctx);
  wb_status st = wb_kinematics_print(k, wb_output_stream(out), comment, ctx);
  if (st != WB_OK) {
    wb_output_abort(out);
    return st;
  }
  return wb_output_commit(out, ctx);
}
