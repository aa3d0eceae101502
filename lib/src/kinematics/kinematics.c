/* Wing and body kinematics of one flight: waveforms and body signals to pose
 * jets with parameter derivatives (paper Sec. II A, App. C).
 *
 * The flat parameter vector is a sequence of blocks: the frequency, then one
 * block per wing-angle waveform (right, then left when asymmetric), then one
 * per body signal. Every operation on parameters walks that block list, so
 * the layout is written once (block_at).
 */
#include "base/compiler.h"
#include "wingbeat/kinematics.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/wb_math.h"
#include "kinematics/kinematics_impl.h"

enum { N_ANGLES = 3, N_SIDES = 2 };

struct wb_kinematics {
  double frequency;
  int symmetric;
  wb_waveform *angle[N_SIDES][N_ANGLES]; /* angle[WB_LEFT] NULL when symmetric */
  wb_signal *body[WB_BODY_CHANNEL_COUNT];
  double *saved; /* set_params' undo buffer, param_count values */
  int saved_cap;
  char insect[WB_KINEMATICS_INSECT_MAX]; /* what it was made for, "" / 0 */
  int steps;
  /* bit w: one of wing w's angles is of a family that takes the shared
   * sin s, cos s (WB_WAVEFORM_PHASE_HARMONIC); set by harmonic_update
   * whenever the angles change: asked for every pose, it cost ~80
   * instructions a pose (~160 per step of the QSM's hawkmoth hover) */
  unsigned harmonic;
};

static void harmonic_update(wb_kinematics *k) {
  k->harmonic = 0u;
  for (int w = 0; w < N_SIDES; w++)
    for (int a = 0; a < N_ANGLES; a++) {
      const wb_waveform_family fam = wb_waveform_family_of(k->angle[w][a]);
      if (wb_waveform_family_flags(fam) & WB_WAVEFORM_PHASE_HARMONIC) k->harmonic |= 1u << w;
    }
}

/* ---- names ----------------------------------------------------------------- */

const char *wb_wing_angle_name(wb_wing_angle angle) {
  static const char *const names[N_ANGLES] = {"positional", "elevation", "feathering"};
  return (int)angle >= 0 && (int)angle < N_ANGLES ? names[angle] : NULL;
}

const char *wb_body_channel_name(wb_body_channel channel) {
  static const char *const names[WB_BODY_CHANNEL_COUNT] = {
      "forward", "lateral", "vertical", "stroke_plane", "roll", "pitch", "yaw"};
  return (int)channel >= 0 && channel < WB_BODY_CHANNEL_COUNT ? names[channel] : NULL;
}

const char *wb_side_name(wb_side side) {
  return side == WB_RIGHT ? "right" : side == WB_LEFT ? "left" : NULL;
}

/* ---- parameter blocks ------------------------------------------------------ */

typedef enum block_kind { BLOCK_FREQUENCY, BLOCK_WAVEFORM, BLOCK_SIGNAL } block_kind;

typedef struct block {
  block_kind kind;
  int side, which; /* waveform: side and angle; signal: channel */
  wb_waveform *w;
  wb_signal *s;
  int count;
} block;

static int block_count(const wb_kinematics *k) {
  return 1 + N_ANGLES * (k->symmetric ? 1 : 2) + WB_BODY_CHANNEL_COUNT;
}

static block block_at(const wb_kinematics *k, int b) {
  block r = {BLOCK_FREQUENCY, 0, 0, NULL, NULL, 1};
  int n_wave = N_ANGLES * (k->symmetric ? 1 : 2);
  if (b == 0) return r;
  b -= 1;
  if (b < n_wave) {
    r.kind = BLOCK_WAVEFORM;
    r.side = b / N_ANGLES;
    r.which = b % N_ANGLES;
    r.w = k->angle[r.side][r.which];
    r.count = wb_waveform_param_count(r.w);
    return r;
  }
  r.kind = BLOCK_SIGNAL;
  r.which = b - n_wave;
  r.s = k->body[r.which];
  r.count = wb_signal_param_count(r.s);
  return r;
}

enum { MAX_BLOCKS = 1 + N_ANGLES * N_SIDES + WB_BODY_CHANNEL_COUNT };

/* All blocks, with the index of each block's first parameter in first[];
 * returns the parameter count. */
static int block_list(const wb_kinematics *k, block blocks[MAX_BLOCKS],
                      int first[MAX_BLOCKS]) {
  int n = 0, nb = block_count(k);
  for (int b = 0; b < nb; b++) {
    blocks[b] = block_at(k, b);
    first[b] = n;
    n += blocks[b].count;
  }
  return n;
}

/* "right.positional." or "body.forward." */
static int block_prefix(const block *bl, char *buf, size_t n) {
  if (bl->kind == BLOCK_WAVEFORM)
    return snprintf(buf, n, "%s.%s.", wb_side_name((wb_side)bl->side),
                    wb_wing_angle_name((wb_wing_angle)bl->which));
  return snprintf(buf, n, "body.%s.", wb_body_channel_name((wb_body_channel)bl->which));
}

static const double *block_params(const wb_kinematics *k, const block *bl) {
  switch (bl->kind) {
  case BLOCK_FREQUENCY:
    return &k->frequency;
  case BLOCK_WAVEFORM:
    return wb_waveform_params(bl->w);
  default:
    return wb_signal_params(bl->s);
  }
}

static wb_status check_frequency(double f, wb_context *ctx) {
  if (!isfinite(f)) return wb_fail(ctx, WB_ERR_NONFINITE, "frequency is %g", f);
  if (!(f > 0.0))
    return wb_fail(ctx, WB_ERR_DOMAIN, "frequency %g Hz must be > 0", f);
  return WB_OK;
}

static wb_status block_set(wb_kinematics *k, const block *bl, const double *p,
                           wb_context *ctx) {
  wb_status st;
  switch (bl->kind) {
  case BLOCK_FREQUENCY:
    st = check_frequency(p[0], ctx);
    if (st == WB_OK) k->frequency = p[0];
    return st;
  case BLOCK_WAVEFORM:
    return wb_waveform_set_params(bl->w, p, ctx);
  default:
    return wb_signal_set_params(bl->s, p, ctx);
  }
}

/* ---- lifetime -------------------------------------------------------------- */

/* Grows the undo buffer to the current parameter count. */
static wb_status reserve_saved(wb_kinematics *k, int n, wb_context *ctx) {
  if (n <= k->saved_cap) return WB_OK;
  double *p = realloc(k->saved, (size_t)n * sizeof *p);
  if (!p) return wb_fail(ctx, WB_ERR_NOMEM, "kinematics: out of memory");
  k->saved = p;
  k->saved_cap = n;
  return WB_OK;
}

void wb_kinematics_destroy(wb_kinematics *k) {
  if (!k) return;
  for (int s = 0; s < N_SIDES; s++)
    for (int a = 0; a < N_ANGLES; a++) wb_waveform_destroy(k->angle[s][a]);
  for (int c = 0; c < WB_BODY_CHANNEL_COUNT; c++) wb_signal_destroy(k->body[c]);
  free(k->saved);
  free(k);
}

wb_kinematics *wb_kinematics_create(double frequency, wb_context *ctx) {
  if (check_frequency(frequency, ctx) != WB_OK) return NULL;
  wb_kinematics *k = calloc(1, sizeof *k);
  if (!k) {
    wb_fail(ctx, WB_ERR_NOMEM, "kinematics: out of memory");
    return NULL;
  }
  k->frequency = frequency;
  k->symmetric = 1;
  int ok = 1;
  for (int a = 0; a < N_ANGLES; a++)
    ok &= (k->angle[WB_RIGHT][a] = wb_waveform_create(WB_WAVEFORM_CONSTANT, 0, ctx)) != NULL;
  for (int c = 0; c < WB_BODY_CHANNEL_COUNT; c++)
    ok &= (k->body[c] = wb_signal_create_constant(0.0, ctx)) != NULL;
  if (!ok || reserve_saved(k, wb_kinematics_param_count(k), ctx) != WB_OK) {
    wb_kinematics_destroy(k);
    return NULL;
  }
  harmonic_update(k);
  return k;
}

wb_kinematics *wb_kinematics_copy(const wb_kinematics *k) {
  if (!k) return NULL;
  wb_kinematics *c = calloc(1, sizeof *c);
  if (!c) return NULL;
  c->frequency = k->frequency;
  c->symmetric = k->symmetric;
  memcpy(c->insect, k->insect, sizeof c->insect);
  c->steps = k->steps;
  int ok = 1;
  for (int s = 0; s < N_SIDES; s++)
    for (int a = 0; a < N_ANGLES; a++)
      if (k->angle[s][a]) ok &= (c->angle[s][a] = wb_waveform_copy(k->angle[s][a])) != NULL;
  for (int ch = 0; ch < WB_BODY_CHANNEL_COUNT; ch++)
    ok &= (c->body[ch] = wb_signal_copy(k->body[ch])) != NULL;
  if (!ok || reserve_saved(c, wb_kinematics_param_count(c), NULL) != WB_OK) {
    wb_kinematics_destroy(c);
    return NULL;
  }
  harmonic_update(c);
  return c;
}

/* ---- structure ------------------------------------------------------------- */

double wb_kinematics_frequency(const wb_kinematics *k) { return k->frequency; }

const char *wb_kinematics_insect(const wb_kinematics *k) { return k ? k->insect : ""; }

int wb_kinematics_steps(const wb_kinematics *k) { return k ? k->steps : 0; }

wb_status wb_kinematics_set_origin(wb_kinematics *k, const char *insect, int steps,
                                   wb_context *ctx) {
  if (!k) return wb_fail(ctx, WB_ERR_NULL, "wb_kinematics_set_origin: NULL kinematics");
  if (insect && strlen(insect) >= sizeof k->insect)
    return wb_fail(ctx, WB_ERR_DOMAIN, "kinematics insect path too long (%zu bytes)",
                   strlen(insect));
  if (steps < 0) return wb_fail(ctx, WB_ERR_DOMAIN, "kinematics steps %d < 0", steps);
  snprintf(k->insect, sizeof k->insect, "%s", insect ? insect : "");
  k->steps = steps;
  return WB_OK;
}

wb_status wb_kinematics_set_frequency(wb_kinematics *k, double frequency,
                                      wb_context *ctx) {
  if (!k) return wb_fail(ctx, WB_ERR_NULL, "kinematics is NULL");
  wb_status st = check_frequency(frequency, ctx);
  if (st == WB_OK) k->frequency = frequency;
  return st;
}

int wb_kinematics_symmetric(const wb_kinematics *k) { return k->symmetric; }

wb_status wb_kinematics_set_symmetric(wb_kinematics *k, int symmetric,
                                      wb_context *ctx) {
  if (!k) return wb_fail(ctx, WB_ERR_NULL, "kinematics is NULL");
  symmetric = symmetric != 0;
  if (symmetric == k->symmetric) return WB_OK;
  if (symmetric) {
    for (int a = 0; a < N_ANGLES; a++) {
      wb_waveform_destroy(k->angle[WB_LEFT][a]);
      k->angle[WB_LEFT][a] = NULL;
    }
    k->symmetric = 1;
    harmonic_update(k);
    return WB_OK;
  }
  wb_waveform *left[N_ANGLES] = {NULL, NULL, NULL};
  int ok = 1, n = wb_kinematics_param_count(k);
  for (int a = 0; a < N_ANGLES; a++) {
    ok &= (left[a] = wb_waveform_copy(k->angle[WB_RIGHT][a])) != NULL;
    if (left[a]) n += wb_waveform_param_count(left[a]);
  }
  if (!ok || reserve_saved(k, n, ctx) != WB_OK) {
    for (int a = 0; a < N_ANGLES; a++) wb_waveform_destroy(left[a]);
    return wb_fail(ctx, WB_ERR_NOMEM, "kinematics: out of memory");
  }
  for (int a = 0; a < N_ANGLES; a++) k->angle[WB_LEFT][a] = left[a];
  k->symmetric = 0;
  harmonic_update(k);
  return WB_OK;
}

wb_status wb_kinematics_set_angle(wb_kinematics *k, wb_side side,
                                  wb_wing_angle angle, const wb_waveform *w,
                                  wb_context *ctx) {
  if (!k || !w) return wb_fail(ctx, WB_ERR_NULL, "kinematics or waveform is NULL");
  if (!wb_side_name(side) || !wb_wing_angle_name(angle))
    return wb_fail(ctx, WB_ERR_DOMAIN, "invalid wing side %d or angle %d", (int)side,
                   (int)angle);
  if (side == WB_LEFT && k->symmetric)
    return wb_fail(ctx, WB_ERR_UNSUPPORTED,
                   "left wing angle of symmetric kinematics cannot be set");
  wb_waveform *c = wb_waveform_copy(w);
  int n = wb_kinematics_param_count(k) - wb_waveform_param_count(k->angle[side][angle]);
  if (!c || reserve_saved(k, n + wb_waveform_param_count(c), ctx) != WB_OK) {
    wb_waveform_destroy(c);
    return wb_fail(ctx, WB_ERR_NOMEM, "kinematics: out of memory");
  }
  wb_waveform_destroy(k->angle[side][angle]);
  k->angle[side][angle] = c;
  harmonic_update(k);
  return WB_OK;
}

const wb_waveform *wb_kinematics_angle(const wb_kinematics *k, wb_side side,
                                       wb_wing_angle angle) {
  if (!k || !wb_side_name(side) || !wb_wing_angle_name(angle)) return NULL;
  return k->angle[k->symmetric ? WB_RIGHT : side][angle];
}

wb_status wb_kinematics_set_body(wb_kinematics *k, wb_body_channel channel,
                                 const wb_signal *s, wb_context *ctx) {
  if (!k || !s) return wb_fail(ctx, WB_ERR_NULL, "kinematics or signal is NULL");
  if (!wb_body_channel_name(channel))
    return wb_fail(ctx, WB_ERR_DOMAIN, "invalid body channel %d", (int)channel);
  wb_signal *c = wb_signal_copy(s);
  int n = wb_kinematics_param_count(k) - wb_signal_param_count(k->body[channel]);
  if (!c || reserve_saved(k, n + wb_signal_param_count(c), ctx) != WB_OK) {
    wb_signal_destroy(c);
    return wb_fail(ctx, WB_ERR_NOMEM, "kinematics: out of memory");
  }
  wb_signal_destroy(k->body[channel]);
  k->body[channel] = c;
  return WB_OK;
}

const wb_signal *wb_kinematics_body(const wb_kinematics *k,
                                    wb_body_channel channel) {
  if (!k || !wb_body_channel_name(channel)) return NULL;
  return k->body[channel];
}

/* ---- flat parameter vector ------------------------------------------------- */

int wb_kinematics_param_count(const wb_kinematics *k) {
  int n = 0, nb = block_count(k);
  for (int b = 0; b < nb; b++) n += block_at(k, b).count;
  return n;
}

/* Block holding parameter i; *j receives its index inside the block. */
static int find_block(const wb_kinematics *k, int i, block *bl, int *j) {
  if (i < 0) return 0;
  int nb = block_count(k);
  for (int b = 0; b < nb; b++) {
    *bl = block_at(k, b);
    if (i < bl->count) {
      *j = i;
      return 1;
    }
    i -= bl->count;
  }
  return 0;
}

/* The channels that turn the right wing's mirror image into something
 * else: lateral speed, roll, yaw. */
static int mirror_breaking(int channel) {
  return channel == WB_BODY_LATERAL || channel == WB_BODY_ROLL || channel == WB_BODY_YAW;
}

int wb_kinematics_mirror_symmetric(const wb_kinematics *k, const int *params, int nd) {
  if (!k || !k->symmetric) return 0;
  for (int c = 0; c < WB_BODY_CHANNEL_COUNT; c++) {
    const wb_signal *s = k->body[c];
    if (mirror_breaking(c) && s &&
        !(wb_signal_kind_of(s) == WB_SIGNAL_CONSTANT && wb_signal_params(s)[0] == 0.0))
      return 0;
  }
  for (int j = 0; j < nd; j++) {
    block bl;
    int in = 0;
    const int i = params ? params[j] : j;
    if (!find_block(k, i, &bl, &in)) return 0;
    if (bl.kind == BLOCK_SIGNAL && mirror_breaking(bl.which)) return 0;
  }
  return 1;
}

char *wb_kinematics_param_name(const wb_kinematics *k, int i, char *buf,
                               size_t n) {
  block bl;
  int j;
  if (!k || !buf || n == 0 || !find_block(k, i, &bl, &j)) return NULL;
  if (bl.kind == BLOCK_FREQUENCY) {
    snprintf(buf, n, "frequency");
    return buf;
  }
  int len = block_prefix(&bl, buf, n);
  if (len >= 0 && (size_t)len < n)
    snprintf(buf + len, n - (size_t)len, "%s",
             bl.kind == BLOCK_WAVEFORM ? wb_waveform_param_name(bl.w, j)
                                       : wb_signal_param_name(bl.s, j));
  return buf;
}

int wb_kinematics_param_index(const wb_kinematics *k, const char *name) {
  if (!k || !name) return -1;
  if (strcmp(name, "frequency") == 0) return 0;
  int nb = block_count(k), offset = 1;
  char prefix[64];
  for (int b = 1; b < nb; b++) {
    block bl = block_at(k, b);
    int len = block_prefix(&bl, prefix, sizeof prefix);
    if (strncmp(name, prefix, (size_t)len) == 0) {
      int j = bl.kind == BLOCK_WAVEFORM ? wb_waveform_param_index(bl.w, name + len)
                                        : wb_signal_param_index(bl.s, name + len);
      return j >= 0 ? offset + j : -1;
    }
    offset += bl.count;
  }
  return -1;
}

void wb_kinematics_get_params(const wb_kinematics *k, double *p) {
  int nb = block_count(k);
  for (int b = 0; b < nb; b++) {
    block bl = block_at(k, b);
    memcpy(p, block_params(k, &bl), (size_t)bl.count * sizeof *p);
    p += bl.count;
  }
}

wb_status wb_kinematics_set_params(wb_kinematics *k, const double *p,
                                   wb_context *ctx) {
  if (!k || !p) return wb_fail(ctx, WB_ERR_NULL, "kinematics or parameters NULL");
  /* Set block by block; on a failure put the blocks already set back (their
   * old values were valid, so restoring cannot fail). */
  wb_kinematics_get_params(k, k->saved);
  int nb = block_count(k), offset = 0;
  for (int b = 0; b < nb; b++) {
    block bl = block_at(k, b);
    wb_status st = block_set(k, &bl, p + offset, ctx);
    if (st != WB_OK) {
      for (int r = 0, off = 0; r < b; r++) {
        block old = block_at(k, r);
        wb_status undo = block_set(k, &old, k->saved + off, NULL);
        (void)undo;
        off += old.count;
      }
      return st;
    }
    offset += bl.count;
  }
  return WB_OK;
}

void wb_kinematics_param_bounds(const wb_kinematics *k, int i, double *lower,
                                double *upper) {
  block bl;
  int j;
  *lower = *upper = NAN;
  if (!find_block(k, i, &bl, &j)) return;
  switch (bl.kind) {
  case BLOCK_FREQUENCY: /* open: f > 0 */
    *lower = 0.0;
    *upper = HUGE_VAL;
    break;
  case BLOCK_WAVEFORM:
    wb_waveform_param_bounds(bl.w, j, lower, upper);
    break;
  default:
    wb_signal_param_bounds(bl.s, j, lower, upper);
  }
}

/* ---- pose jet -------------------------------------------------------------- */

/* Spreads a channel's parameter derivatives d[r * nc + j] (r < nr) into full
 * rows of the pose derivative: row r (at dst + r * stride, np columns) gets
 * scale[r] · d[r * nc + j] in columns off + j and zeros elsewhere. d may be
 * the start of dst itself (stride ≥ nc, off ≥ 0): rows are written last to
 * first and right to left, so every write lands at or after the source value
 * it overwrites, and past every source value not yet read. This lets the
 * waveform and signal evaluators use the output as their workspace. */
static void spread_rows(const double *d, int nc, int nr, const double *scale,
                        double *dst, int stride, int np, int off) {
  for (int r = nr - 1; r >= 0; r--) {
    double *row = dst + (size_t)r * (size_t)stride;
    for (int j = nc - 1; j >= 0; j--) row[off + j] = scale[r] * d[r * nc + j];
    for (int j = off + nc; j < np; j++) row[j] = 0.0;
    for (int j = 0; j < off; j++) row[j] = 0.0;
  }
}

/* Pose slot of each body channel with an angle jet. */
static int body_angle_slot(int channel) {
  switch (channel) {
  case WB_BODY_STROKE_PLANE:
    return WB_POSE_SP;
  case WB_BODY_ROLL:
    return WB_POSE_ROLL;
  case WB_BODY_PITCH:
    return WB_POSE_PITCH;
  case WB_BODY_YAW:
    return WB_POSE_YAW;
  default:
    return -1;
  }
}

/* v_g = (−v_fwd, v_lat, v_vert) in the global frame of frames.h */
static const double vel_sign[3] = {-1.0, 1.0, 1.0};

/* Velocity channel c (forward, lateral, vertical) into v_g, a_g; dy as for
 * wb_signal_eval. */
static void velocity_channel(const wb_signal *sig, int c, double t,
                             double pose[WB_POSE_N], double *dy) {
  double y[3];
  wb_signal_eval(sig, t, y, dy);
  pose[WB_POSE_VEL + c] = vel_sign[c] * y[0];
  pose[WB_POSE_ACC + c] = vel_sign[c] * y[1];
}

/* g, g', g'', g‴ of a waveform at phase s, dg as for wb_waveform_eval; sc:
 * sin s, cos s shared by a wing's angles (wing_phase_harmonic), or NULL. */
static void waveform_at(const wb_waveform *w, double s, const double *sc, double g[4],
                        double *dg) {
  if (sc)
    wb_waveform_eval_sc_d(w, s, sc[0], sc[1], g, dg);
  else
    wb_waveform_eval(w, s, g, dg);
}

/* Wing angle jet (θ, θ̇, θ̈) = (g, 2πf g', (2πf)² g'') at phase s = 2πf t into
 * jet[0..2]; g and dg as waveform_at. */
static void angle_channel(const wb_waveform *w, double omega, double s, const double *sc,
                          double jet[3], double g[4], double *dg) {
  const double scale[3] = {1.0, omega, omega * omega};
  waveform_at(w, s, sc, g, dg);
  for (int r = 0; r < 3; r++) jet[r] = scale[r] * g[r];
}

/* 1 when one of a wing's angles takes the shared sin s, cos s (the paper
 * families' harmonics of s): k->harmonic, kept with the angles. */
static int wing_phase_harmonic(const wb_kinematics *k, int wing) {
  return (k->harmonic >> wing) & 1u;
}

/* Angle a's jet (θ, θ̇, θ̈) of a wing at phase s into pose; sn, cs are sin s,
 * cos s when paper (wing_phase_harmonic). rates (a constant at each call:
 * forced inline): θ̈ is 0, and not computed on the paper path. */
static WB_ALWAYS_INLINE void angle_value(
    const wb_kinematics *k, int wing, int a, double s, const double scale[3], int paper,
    double sn, double cs, int rates, double pose[WB_POSE_N]) {
  double g[4];
  if (paper && rates)
    wb_waveform_rates_sc(k->angle[wing][a], s, sn, cs, g);
  else if (paper)
    wb_waveform_eval_sc(k->angle[wing][a], s, sn, cs, g);
  else
    wb_waveform_eval(k->angle[wing][a], s, g, NULL);
  for (int r = 0; r < 3; r++) pose[3 * a + r] = rates && r == 2 ? 0.0 : scale[r] * g[r];
}

/* The body channels' values at t into pose. */
static void body_values(const wb_kinematics *k, double t, double pose[WB_POSE_N]) {
  for (int c = 0; c < WB_BODY_CHANNEL_COUNT; c++) {
    if (c <= WB_BODY_VERTICAL)
      velocity_channel(k->body[c], c, t, pose, NULL);
    else
      wb_signal_eval(k->body[c], t, pose + body_angle_slot(c), NULL);
  }
}

/* The pose alone needs no parameter layout: walking the blocks twice cost
 * nearly as much as the three waveforms (bench_kinematics
 * kinematics.pose_us_per_step fell by about a third, and the instructions
 * per step as much, when this path was split off). */
static void pose_values(const wb_kinematics *k, int wing, double t,
                        double pose[WB_POSE_N]) {
  const double omega = WB_TWO_PI * k->frequency, s = omega * t;
  const double scale[3] = {1.0, omega, omega * omega};
  /* one sin s, cos s for the angles (the paper families' harmonics of s):
   * 4 sincos calls per pose → 2 for the hawkmoth hover */
  const int paper = wing_phase_harmonic(k, wing);
  const double sn = paper ? sin(s) : 0.0, cs = paper ? cos(s) : 0.0;
  for (int a = 0; a < N_ANGLES; a++) angle_value(k, wing, a, s, scale, paper, sn, cs, 0, pose);
  body_values(k, t, pose);
}

unsigned wb_kinematics_shared_angles(const wb_kinematics *k) {
  unsigned shared = 0u;
  for (int a = 0; a < N_ANGLES; a++)
    if (k->symmetric || wb_waveform_same(k->angle[WB_RIGHT][a], k->angle[WB_LEFT][a]))
      shared |= 1u << a;
  return shared;
}

/* pose_values of both wings: the left wing's body channels are the right
 * one's, its shared angles copies, and sin s, cos s are computed once;
 * rates as angle_value (a constant at each call). */
static WB_ALWAYS_INLINE void pose_pair(
    const wb_kinematics *k, double t, unsigned shared, const double *body, int rates,
    double right[WB_POSE_N], double left[WB_POSE_N]) {
  const int lw = k->symmetric ? WB_RIGHT : WB_LEFT;
  const double omega = WB_TWO_PI * k->frequency, s = omega * t;
  const double scale[3] = {1.0, omega, omega * omega};
  const int pr = wing_phase_harmonic(k, WB_RIGHT), pl = left && wing_phase_harmonic(k, lw);
  const double sn = pr || pl ? sin(s) : 0.0, cs = pr || pl ? cos(s) : 0.0;
  for (int a = 0; a < N_ANGLES; a++) {
    angle_value(k, WB_RIGHT, a, s, scale, pr, sn, cs, rates, right);
    if (!left) continue;
    if (shared & (1u << a))
      for (int r = 0; r < 3; r++) left[3 * a + r] = right[3 * a + r];
    else
      angle_value(k, lw, a, s, scale, pl, sn, cs, rates, left);
  }
  if (body)
    for (int i = 3 * N_ANGLES; i < WB_POSE_N; i++) right[i] = body[i];
  else
    body_values(k, t, right);
  for (int i = 3 * N_ANGLES; left && i < WB_POSE_N; i++) left[i] = right[i];
}

void wb_kinematics_pose_pair(const wb_kinematics *k, double t, unsigned shared,
                             const double *body, double right[WB_POSE_N],
                             double left[WB_POSE_N]) {
  pose_pair(k, t, shared, body, 0, right, left);
}

void wb_kinematics_rates_pair(const wb_kinematics *k, double t, unsigned shared,
                              const double *body, double right[WB_POSE_N],
                              double left[WB_POSE_N]) {
  pose_pair(k, t, shared, body, 1, right, left);
}

void wb_kinematics_pose(const wb_kinematics *k, wb_side side, double t,
                        double pose[WB_POSE_N], double *dpose) {
  const int wing = k->symmetric || side != WB_LEFT ? WB_RIGHT : WB_LEFT;
  if (!dpose) {
    pose_values(k, wing, t, pose);
    return;
  }
  /* One walk over the parameter layout instead of three (param_count and
   * both loops): 5630 → 5380 instructions per hawkmoth step. */
  block blocks[MAX_BLOCKS];
  int first[MAX_BLOCKS];
  const int nb = block_count(k), np = block_list(k, blocks, first);
  const double omega = WB_TWO_PI * k->frequency, s = omega * t;
  /* one sin s, cos s for the wing's angles, as pose_values */
  const int paper = wing_phase_harmonic(k, wing);
  const double sc[2] = {paper ? sin(s) : 0.0, paper ? cos(s) : 0.0};

  /* Body velocity channels first: they use rows 0..2 of dpose as workspace,
   * which the angle channels then overwrite in place. */
  for (int b = 0; b < nb; b++) {
    const block *bl = &blocks[b];
    if (bl->kind != BLOCK_SIGNAL || bl->which > WB_BODY_VERTICAL) continue;
    const double scale[2] = {vel_sign[bl->which], vel_sign[bl->which]};
    velocity_channel(bl->s, bl->which, t, pose, dpose);
    spread_rows(dpose, bl->count, 2, scale, dpose + (size_t)(WB_POSE_VEL + bl->which) * np,
                3 * np, np, first[b]);
  }

  for (int b = 0; b < nb; b++) {
    const block *bl = &blocks[b];
    if (bl->kind == BLOCK_WAVEFORM && bl->side == wing) {
      const int slot = 3 * bl->which;
      double *rows = dpose + (size_t)slot * np, g[4];
      const double scale[3] = {1.0, omega, omega * omega};
      angle_channel(bl->w, omega, s, paper ? sc : NULL, pose + slot, g, rows);
      spread_rows(rows, bl->count, 3, scale, rows, np, np, first[b]);
      /* ∂/∂f through ω = 2πf and s = 2πf t */
      rows[0] = g[1] * WB_TWO_PI * t;
      rows[np] = WB_TWO_PI * (g[1] + g[2] * s);
      rows[2 * np] = WB_TWO_PI * omega * (2.0 * g[2] + g[3] * s);
    } else if (bl->kind == BLOCK_SIGNAL && body_angle_slot(bl->which) >= 0) {
      const int slot = body_angle_slot(bl->which);
      double *rows = dpose + (size_t)slot * np;
      const double one[3] = {1.0, 1.0, 1.0};
      wb_signal_eval(bl->s, t, pose + slot, rows);
      spread_rows(rows, bl->count, 3, one, rows, np, np, first[b]);
    }
  }
}

/* ---- selected parameter columns and the time derivative (QSM internal) ---- */

/* d³y/dt³ of a body signal (signal.h): 0 for constants, analytic for
 * sinusoids, the piecewise-constant third derivative of a table's spline
 * from y'' at the ends of the interval holding t (exact: y'' is linear
 * there); 0 outside the table, where the end value is held. */
static double signal_jerk(const wb_signal *sig, double t) {
  if (!sig) return 0.0;
  switch (wb_signal_kind_of(sig)) {
  case WB_SIGNAL_CONSTANT: return 0.0;
  case WB_SIGNAL_SINUSOID: {
    const double *p = wb_signal_params(sig);
    const double w = WB_TWO_PI * p[2];
    return -p[1] * w * w * w * cos(w * t + p[3]);
  }
  case WB_SIGNAL_TABLE: {
    const double *ts = wb_signal_times(sig);
    const int n = wb_signal_param_count(sig);
    if (!ts || n < 2 || !(t >= ts[0]) || !(t < ts[n - 1])) return 0.0;
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
      int mid = (lo + hi) / 2;
      if (ts[mid] <= t)
        lo = mid;
      else
        hi = mid;
    }
    double y0[3], y1[3];
    wb_signal_eval(sig, ts[lo], y0, NULL);
    wb_signal_eval(sig, ts[hi], y1, NULL);
    return (y1[2] - y0[2]) / (ts[hi] - ts[lo]);
  }
  }
  return 0.0;
}

_Static_assert((int)MAX_BLOCKS == (int)WB_POSE_PLAN_BLOCKS, "wb_pose_plan holds every block");

void wb_kinematics_pose_plan(const wb_kinematics *k, const int *params, int nd,
                             wb_pose_plan *plan) {
  block blocks[MAX_BLOCKS];
  plan->params = params;
  plan->nd = nd;
  plan->nb = block_count(k);
  block_list(k, blocks, plan->first);
  for (int b = 0; b < plan->nb; b++) {
    plan->count[b] = blocks[b].count;
    plan->jlo[b] = nd;
    plan->jhi[b] = -1;
  }
  for (int j = 0; j < nd; j++)
    for (int b = 0; b < plan->nb; b++)
      if (params[j] >= plan->first[b] && params[j] < plan->first[b] + plan->count[b]) {
        plan->jlo[b] = j < plan->jlo[b] ? j : plan->jlo[b];
        plan->jhi[b] = j > plan->jhi[b] ? j : plan->jhi[b];
      }
}

/* Rows r < nr of block b in dpose (row r at dst + r · stride · nd, nd
 * columns, zero on entry): column j gets scale[r] · d[r * nc + params[j] −
 * first] when params[j] is one of the block's nc parameters; live[r ·
 * stride] |= whether any is non-zero. Every row of dpose belongs to one
 * block, so only the selected columns are written. */
static void block_rows(const double *d, const wb_pose_plan *p, int b, int nr,
                       const double *scale, double *dst, int stride, int *live) {
  const int nc = p->count[b], nd = p->nd;
  for (int j = p->jlo[b]; j <= p->jhi[b]; j++) {
    const int i = p->params[j] - p->first[b];
    if (i < 0 || i >= nc) continue;
    for (int r = 0; r < nr; r++) {
      const double v = scale[r] * d[r * nc + i];
      dst[(size_t)r * (size_t)stride * (size_t)nd + (size_t)j] = v;
      live[r * stride] |= v != 0.0;
    }
  }
}

static int plan_selected(const wb_pose_plan *p, int b) { return p->jlo[b] <= p->jhi[b]; }

/* One evaluation time: the plan, t, ω and s = ω t. */
typedef struct col_sel {
  const wb_pose_plan *p;
  double t, omega, s;
} col_sel;

/* One wing's output of wb_kinematics_pose_columns. */
typedef struct col_out {
  double *pose, *dpose, *pt;
  int *live;
} col_out;

/* Angle `which`'s rows (block b) from its waveform's g (g, g', g'', g‴ at
 * s) and, when the block is selected, its parameter derivatives dw
 * (wb_waveform_eval): the jet, the selected columns, ∂/∂f and ∂pose/∂t. */
static void angle_rows(const col_sel *c, int b, int which, const double g[4], const double *dw,
                       const col_out *o) {
  const wb_pose_plan *p = c->p;
  const int slot = 3 * which, nd = p->nd;
  const double omega = c->omega, s = c->s, t = c->t;
  const double scale[3] = {1.0, omega, omega * omega};
  for (int r = 0; r < 3; r++) o->pose[slot + r] = scale[r] * g[r];
  if (dw) block_rows(dw, p, b, 3, scale, o->dpose + slot * nd, 1, o->live + slot);
  if (plan_selected(p, 0)) { /* ∂/∂f through ω = 2πf and s = 2πf t (wb_kinematics_pose) */
    const double df[3] = {g[1] * WB_TWO_PI * t, WB_TWO_PI * (g[1] + g[2] * s),
                          WB_TWO_PI * omega * (2.0 * g[2] + g[3] * s)};
    for (int j = p->jlo[0]; j <= p->jhi[0]; j++)
      if (p->params[j] == 0)
        for (int r = 0; r < 3; r++) {
          o->dpose[(size_t)(slot + r) * nd + j] = df[r];
          o->live[slot + r] |= df[r] != 0.0;
        }
  }
  if (o->pt) {
    o->pt[slot] = o->pose[slot + 1];
    o->pt[slot + 1] = o->pose[slot + 2];
    o->pt[slot + 2] = omega * omega * omega * g[3];
  }
}

/* Body signal block b (velocity or angle channel `which`) into o. */
static void body_rows(const col_sel *c, int b, const wb_signal *sig, int which, double *work,
                      const col_out *o) {
  const wb_pose_plan *p = c->p;
  const int nd = p->nd;
  double *dw = plan_selected(p, b) ? work : NULL;
  if (which <= WB_BODY_VERTICAL) {
    const double scale[2] = {vel_sign[which], vel_sign[which]};
    velocity_channel(sig, which, c->t, o->pose, dw);
    if (dw)
      block_rows(dw, p, b, 2, scale, o->dpose + (WB_POSE_VEL + which) * nd, 3,
                 o->live + WB_POSE_VEL + which);
    if (o->pt) {
      double y[3] = {0, 0, 0};
      if (wb_signal_kind_of(sig) != WB_SIGNAL_CONSTANT) wb_signal_eval(sig, c->t, y, NULL);
      o->pt[WB_POSE_VEL + which] = o->pose[WB_POSE_ACC + which];
      o->pt[WB_POSE_ACC + which] = vel_sign[which] * y[2];
    }
    return;
  }
  const int slot = body_angle_slot(which);
  const double one[3] = {1.0, 1.0, 1.0};
  wb_signal_eval(sig, c->t, o->pose + slot, dw);
  if (dw) block_rows(dw, p, b, 3, one, o->dpose + slot * nd, 1, o->live + slot);
  if (o->pt) {
    o->pt[slot] = o->pose[slot + 1];
    o->pt[slot + 1] = o->pose[slot + 2];
    o->pt[slot + 2] = signal_jerk(sig, c->t);
  }
}

void wb_kinematics_pose_sides(const wb_kinematics *k, const wb_pose_plan *plan, double t,
                              unsigned shared, double *const pose[2], double *const dpose[2],
                              int *const live[2], double *const pt[2], double *work) {
  const col_sel c = {plan, t, WB_TWO_PI * k->frequency, WB_TWO_PI * k->frequency * t};
  const int nd = plan->nd, lw = k->symmetric ? WB_RIGHT : WB_LEFT;
  col_out out[2];
  const col_out *o[2] = {NULL, NULL};
  for (int side = 0; side < 2; side++)
    if (pose[side]) {
      out[side] = (col_out){pose[side], dpose[side], pt[side], live[side]};
      o[side] = &out[side];
    }
  /* one sin s, cos s for the wings' angles, as pose_values */
  const int paper[2] = {o[WB_RIGHT] && wing_phase_harmonic(k, WB_RIGHT),
                        o[WB_LEFT] && wing_phase_harmonic(k, lw)};
  const int any = paper[0] || paper[1];
  const double sc[2] = {any ? sin(c.s) : 0.0, any ? cos(c.s) : 0.0};
  const int first_side = o[WB_RIGHT] ? WB_RIGHT : WB_LEFT;
  /* zero rows: the angles' and the body's apart (below the size at which
   * glibc's memset turns to rep stosb, which callgrind counts per byte) */
  for (int side = 0; side < 2; side++) {
    if (!o[side]) continue;
    memset(o[side]->dpose, 0, sizeof(double) * WB_POSE_SP * (size_t)nd);
    memset(o[side]->dpose + (size_t)WB_POSE_SP * nd, 0,
           sizeof(double) * (WB_POSE_N - WB_POSE_SP) * (size_t)nd);
    memset(o[side]->live, 0, sizeof(int) * WB_POSE_N);
  }

  /* the body channels (the last blocks) into the first wing's output,
   * copied to the other */
  int body_sel = 0;
  for (int ch = 0; ch < WB_BODY_CHANNEL_COUNT; ch++) {
    const int b = plan->nb - WB_BODY_CHANNEL_COUNT + ch;
    body_rows(&c, b, k->body[ch], ch, work, o[first_side]);
    body_sel |= plan_selected(plan, b);
  }
  if (o[WB_RIGHT] && o[WB_LEFT]) {
    const col_out *a = o[WB_RIGHT], *z = o[WB_LEFT];
    const size_t nb = WB_POSE_N - WB_POSE_SP;
    memcpy(z->pose + WB_POSE_SP, a->pose + WB_POSE_SP, sizeof(double) * nb);
    memcpy(z->live + WB_POSE_SP, a->live + WB_POSE_SP, sizeof(int) * nb);
    if (a->pt) memcpy(z->pt + WB_POSE_SP, a->pt + WB_POSE_SP, sizeof(double) * nb);
    if (body_sel)
      memcpy(z->dpose + (size_t)WB_POSE_SP * nd, a->dpose + (size_t)WB_POSE_SP * nd,
             sizeof(double) * nb * (size_t)nd);
  }

  /* the angles: block 1 + a of the right wing, 1 + 3 lw + a of the waveform
   * of the left */
  for (int a = 0; a < N_ANGLES; a++) {
    double g[4], *dw = NULL;
    int have = 0;
    for (int side = 0; side < 2; side++) {
      if (!o[side]) continue;
      const int wing = side == WB_LEFT ? lw : WB_RIGHT, b = 1 + N_ANGLES * wing + a;
      const int sel = plan_selected(plan, b);
      /* the right wing's numbers serve the left: the same block (symmetric),
       * or the same waveform with no left parameter selected */
      if (have && (wing == WB_RIGHT || ((shared >> a) & 1u && !sel))) {
        angle_rows(&c, b, a, g, wing == WB_RIGHT ? dw : NULL, o[side]);
        continue;
      }
      dw = sel ? work : NULL;
      waveform_at(k->angle[wing][a], c.s, paper[side] ? sc : NULL, g, dw);
      angle_rows(&c, b, a, g, dw, o[side]);
      have = 1;
    }
  }
}

void wb_kinematics_pose_side(const wb_kinematics *k, const wb_pose_plan *plan, wb_side side,
                             double t, double pose[WB_POSE_N], double *dpose,
                             int live[WB_POSE_N], double pt[WB_POSE_N], double *work) {
  const int s = side == WB_LEFT ? WB_LEFT : WB_RIGHT;
  double *ps[2] = {NULL, NULL}, *ds[2] = {NULL, NULL}, *ts[2] = {NULL, NULL};
  int *ls[2] = {NULL, NULL};
  ps[s] = pose;
  ds[s] = dpose;
  ts[s] = pt;
  ls[s] = live;
  wb_kinematics_pose_sides(k, plan, t, 0u, ps, ds, ls, ts, work);
}

void wb_kinematics_pose_columns(const wb_kinematics *k, wb_side side, double t,
                                const int *params, int nd, double pose[WB_POSE_N],
                                double *dpose, int live[WB_POSE_N], double pt[WB_POSE_N],
                                double *work) {
  wb_pose_plan plan;
  wb_kinematics_pose_plan(k, params, nd, &plan);
  wb_kinematics_pose_side(k, &plan, side, t, pose, dpose, live, pt, work);
}
