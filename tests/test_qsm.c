/* QSM: term tables, closed-form cases, symmetries, coefficient derivatives,
 * representative points against blade elements, shipped data, files. */
#include "test_util.h"
#include "test_fixtures.h"

#include <time.h>

#include "io/ini_file.h"
#include "qsm/qsm_impl.h"
#include "qsm/qsm_terms.h"
#include "base/wb_math.h"
#include "wingbeat/discover.h"
#include "wingbeat/io.h"
#include "wingbeat/qsm.h"

#define RHO 1.225
#define NU 1.5e-5

/* ---- helpers ----------------------------------------------------------------------- */

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* Hawkmoth-like elliptic wing, axis at the quarter chord, pivot 4 mm out. */
static const double WING_R = 0.05, WING_C = 0.018, WING_AXIS = 0.25, WING_Y0 = 0.004;

static wb_wing *test_wing(void) {
  wb_wing *w = wb_wing_create_elliptic(WING_R, WING_C, WING_AXIS, WING_Y0, NULL);
  assert_non_null(w);
  return w;
}

static wb_model *literature_model(wb_model_kind kind) {
  wb_model *m = wb_test_literature_model(kind);
  assert_int_equal(wb_model_kind_of(m), kind);
  return m;
}

static double beta_of(const wb_model *m, const char *name) {
  int j = wb_model_beta_index(m, name);
  assert_true(j >= 0);
  return wb_model_beta(m)[j];
}

static void set_beta(wb_model *m, const char *name, double v) {
  int j = wb_model_beta_index(m, name);
  assert_true(j >= 0);
  double b[QSM_MAX_BETA];
  memcpy(b, wb_model_beta(m), sizeof(double) * (size_t)wb_model_beta_count(m));
  b[j] = v;
  assert_int_equal(wb_model_set_beta(m, b, NULL), WB_OK);
}

static void set_term(wb_model *m, const char *name, int on) {
  int t = wb_model_term_index(m, name);
  assert_true(t >= 0);
  assert_int_equal(wb_model_set_term_enabled(m, t, on, NULL), WB_OK);
}

static void set_constant_angle(wb_kinematics *k, wb_wing_angle a, double value) {
  wb_waveform *w = wb_waveform_create(WB_WAVEFORM_CONSTANT, 0, NULL);
  assert_non_null(w);
  assert_int_equal(wb_waveform_set_param(w, 0, value, NULL), WB_OK);
  assert_int_equal(wb_kinematics_set_angle(k, WB_RIGHT, a, w, NULL), WB_OK);
  wb_waveform_destroy(w);
}

static void set_body_signal(wb_kinematics *k, wb_body_channel c, wb_signal *s) {
  assert_non_null(s);
  assert_int_equal(wb_kinematics_set_body(k, c, s, NULL), WB_OK);
  wb_signal_destroy(s);
}

static void set_body_constant(wb_kinematics *k, wb_body_channel c, double v) {
  set_body_signal(k, c, wb_signal_create_constant(v, NULL));
}

/* y = slope · t on t ∈ [−2, 2] s, a spline through collinear samples. */
static void set_body_ramp(wb_kinematics *k, wb_body_channel c, double slope) {
  double t[5] = {-2, -1, 0, 1, 2}, y[5];
  for (int i = 0; i < 5; i++) y[i] = slope * t[i];
  set_body_signal(k, c, wb_signal_create_table(5, t, y, NULL));
}

/* Kinematics with constant angles; θ_SP = π/2 makes the wing frame the body
 * frame at zero wing angles (R_b,w = R2(0)). */
static wb_kinematics *still_kinematics(double f, double fea) {
  wb_kinematics *k = wb_kinematics_create(f, NULL);
  assert_non_null(k);
  set_constant_angle(k, WB_ANGLE_FEATHERING, fea);
  set_body_constant(k, WB_BODY_STROKE_PLANE, 0.5 * WB_PI);
  return k;
}

/* Random flapping kinematics of the paper's families (App. C, Table 3
 * ranges) with random body motion. body: 0 hover, 1 constant forward /
 * lateral / vertical speed, 2 slow sinusoids and body pitch. */
static wb_kinematics *random_kinematics(wb_context *r, double f, int body) {
  wb_kinematics *k = wb_kinematics_create(f, NULL);
  assert_non_null(k);
  wb_test_random_wing_angles(k, r, 0.0, 1.0, 30);
  set_body_constant(k, WB_BODY_STROKE_PLANE, wb_uniform(r, 0, 50) * WB_DEG);
  if (body == 1) {
    set_body_constant(k, WB_BODY_FORWARD, wb_uniform(r, 0, 5));
    set_body_constant(k, WB_BODY_LATERAL, wb_uniform(r, -1, 1));
    set_body_constant(k, WB_BODY_VERTICAL, wb_uniform(r, -0.5, 0.5));
  } else if (body == 2) {
    /* mean, amplitude, phase of each channel, one draw per element */
    static const wb_body_channel ch[3] = {WB_BODY_FORWARD, WB_BODY_LATERAL, WB_BODY_PITCH};
    static const double lo[3][3] = {{0, 0, 0}, {-1, 0, 0}, {-0.2, 0, 0}};
    static const double hi[3][3] = {{5, 1, WB_TWO_PI}, {1, 1, WB_TWO_PI}, {0.2, 0.2, WB_TWO_PI}};
    static const double beats[3] = {9, 13, 16}; /* period in wingbeats */
    for (int c = 0; c < 3; c++) {
      double x[3];
      wb_uniform_fill(r, 3, lo[c], hi[c], x);
      set_body_signal(k, ch[c], wb_signal_create_sinusoid(x[0], x[1], f / beats[c], x[2], NULL));
    }
  }
  return k;
}

/* A random pivot position (m, body frame), x, y, z in that order. */
static void random_hinge(wb_context *r, double hinge[3]) {
  static const double lo[3] = {-0.003, 0.001, -0.002}, hi[3] = {0.003, 0.005, 0.002};
  wb_uniform_fill(r, 3, lo, hi, hinge);
}

static wb_qsm *make_qsm(const wb_model *m, const wb_wing *w, int max_steps) {
  wb_context *ctx = wb_context_create(0);
  wb_qsm *q = wb_qsm_create(m, w, RHO, NU, max_steps, ctx);
  if (!q) fail_msg("wb_qsm_create: %s", wb_context_message(ctx));
  wb_context_destroy(ctx);
  return q;
}

static void eval_ok(wb_qsm *q, const wb_kinematics *k, const double *hinge, double t0,
                    int steps, wb_qsm_summary *s) {
  wb_context *ctx = wb_context_create(0);
  if (wb_qsm_eval(q, k, hinge, t0, steps, s, ctx) != WB_OK)
    fail_msg("wb_qsm_eval: %s", wb_context_message(ctx));
  wb_context_destroy(ctx);
}

static double term_part(const wb_qsm *q, wb_side side, int i, const char *name) {
  const wb_model *m = wb_qsm_model_const(q);
  int t = wb_model_term_index(m, name);
  assert_true(t >= 0);
  return wb_qsm_output(q, side)->term[i * wb_model_term_count(m) + t];
}

static double cl_of(const wb_model *m, const char *t, double alpha) {
  char n1[32], n2[32];
  snprintf(n1, sizeof n1, "%s1", t);
  snprintf(n2, sizeof n2, "%s2", t);
  double b[2];
  qsm_cl_basis(alpha, b);
  return beta_of(m, n1) * b[0] + beta_of(m, n2) * b[1];
}

/* ---- term tables ------------------------------------------------------------------ */

static void test_term_tables(void **state) {
  (void)state;
  wb_model *c = wb_model_create(WB_MODEL_CONVENTIONAL, NULL);
  wb_model *d = wb_model_create(WB_MODEL_DATA_DRIVEN, NULL);
  assert_int_equal(wb_model_term_count(c), 8);
  assert_int_equal(wb_model_term_count(d), 26);
  /* b0 1 + tc 2 + tc_Wg 2 + td 1 + td_Wg 1 + rc 1 + rd 1 + am 2 */
  assert_int_equal(wb_model_beta_count(c), 11);
  assert_int_equal(wb_model_gamma_count(c), 10);
  assert_int_equal(wb_model_beta_count(d), 35);
  assert_int_equal(wb_model_gamma_count(d), 18);
  assert_int_equal(wb_model_beta_index(c, "tc2"), 2);
  assert_int_equal(wb_model_beta_index(c, "am_rot"), 10);
  assert_int_equal(wb_model_beta_term(c, 10), wb_model_term_index(c, "am"));
  assert_int_equal(wb_model_gamma_index(d, "rd_sp2"), 17);
  assert_string_equal(wb_model_group_name(d, wb_model_beta_group(d, wb_model_beta_index(d, "tc_sp_Wg1"))),
                      "tc_sp");
  assert_int_equal(wb_model_beta_group(c, 0), -1);
  assert_int_equal(wb_model_group_factor(c, wb_model_term_group(c, wb_model_term_index(c, "am"))),
                   WB_REYNOLDS_LINEAR);
  assert_int_equal(wb_model_term_index(d, "tc"), -1);
  assert_null(wb_model_term_name(d, 26));
  for (int j = 0; j < wb_model_beta_count(d); j++) assert_close(wb_model_beta(d)[j], 0, 0, 0);
  /* the terms by mechanism */
  static const char *const c_class[8] = {"constant",   "translational", "wagner",
                                         "translational", "wagner",     "rotational",
                                         "rotational", "added_mass"};
  for (int t = 0; t < 8; t++)
    assert_string_equal(wb_term_class_name(wb_model_term_class(c, t)), c_class[t]);
  assert_int_equal(wb_model_term_class(d, wb_model_term_index(d, "rc_sp_Wg")), WB_TERM_WAGNER);
  assert_int_equal(wb_model_term_class(d, wb_model_term_index(d, "td_sp_fl")),
                   WB_TERM_TRANSLATIONAL);
  assert_int_equal(wb_model_term_class(d, wb_model_term_index(d, "rd_ch")), WB_TERM_ROTATIONAL);
  assert_int_equal(wb_model_term_class(d, 26), WB_TERM_CLASS_COUNT);
  assert_null(wb_term_class_name(WB_TERM_CLASS_COUNT));
  wb_model_destroy(c);
  wb_model_destroy(d);
  wb_model_destroy(NULL);
  wb_qsm_destroy(NULL);
}

/* ---- closed forms ----------------------------------------------------------------- */

/* Steady translation at fixed α: F_z = ½ρv²S_w(C_L cos α + C_D sin α). */
static void test_steady_translation(void **state) {
  (void)state;
  wb_wing *w = test_wing();
  wb_model *m = literature_model(WB_MODEL_CONVENTIONAL);
  const wb_wing_integrals *I = wb_wing_integrals_of(w);
  wb_qsm *q = make_qsm(m, w, 64);
  const double V = 3.2, angles[] = {0.61, -0.43, 1.2, 0.05};
  for (int mode = 0; mode < 2; mode++) {
    assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
    for (size_t a = 0; a < sizeof angles / sizeof *angles; a++) {
      double al = angles[a];
      wb_kinematics *k = still_kinematics(10.0, al);
      set_body_constant(k, WB_BODY_FORWARD, V);
      wb_qsm_summary s;
      eval_ok(q, k, NULL, 0.0, 16, &s);
      /* R_g,w = R2(θ_fea): v_w = (−V cos θ, 0, −V sin θ), α_x = θ */
      double expect = 0.5 * RHO * V * V * I->S_w *
                      (cl_of(m, "tc", al) * cos(al) + beta_of(m, "td") * pow(sin(al), 3));
      for (int side = 0; side < 2; side++)
        for (int i = 0; i < 16; i++)
          assert_close(wb_qsm_output(q, (wb_side)side)->Fz[i], expect, 0, 1e-12);
      /* global: z_w = R2(θ) e_z = (sin θ, 0, cos θ) */
      assert_close(s.lift, 2 * expect * cos(al), 1e-15, 1e-12);
      assert_close(s.thrust, -2 * expect * sin(al), 1e-15, 1e-12);
      assert_close(s.side, 0, 1e-15, 0);
      /* power on the air: −F·v_b = −F_z v_z */
      assert_close(wb_qsm_output(q, WB_RIGHT)->power[3], expect * V * sin(al), 1e-15, 1e-12);
      /* uniform pressure: centre of pressure at the centroid, M = F_z (ȳ, −x̄, 0);
       * about the centre of mass with the pivot at h, the wings' x and z
       * moments cancel and M_y = 2 (h_z F_x − h_x F_z,g − F_z x̄) */
      const double h[3] = {0.003, 0.006, -0.002};
      eval_ok(q, k, h, 0.0, 16, &s);
      const wb_qsm_wing_output *o = wb_qsm_output(q, WB_RIGHT);
      double xc = I->S_x / I->S_w, yc = I->S_y / I->S_w;
      assert_close(o->M_hinge[0], expect * yc, 1e-18, 1e-11);
      assert_close(o->M_hinge[1], -expect * xc, 1e-18, 1e-11);
      assert_close(s.moment[0], 0, 1e-18, 0);
      assert_close(s.moment[2], 0, 1e-18, 0);
      assert_close(s.moment[1], 2 * (h[2] * expect * sin(al) - h[0] * expect * cos(al) - expect * xc),
                   1e-18, 1e-11);
      wb_kinematics_destroy(k);
    }
  }
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
}

/* Pure feathering-axis rotation at constant ω_y (body pitching at a constant
 * rate, wing frame = body frame): rotational drag, and the translational
 * drag of the rotation-induced normal velocity; no lift, rc or added mass. */
static void test_pure_rotation(void **state) {
  (void)state;
  wb_wing *w = test_wing();
  wb_model *m = literature_model(WB_MODEL_CONVENTIONAL);
  const wb_wing_integrals *I = wb_wing_integrals_of(w);
  const double qrate = -37.0; /* rad/s */
  wb_kinematics *k = still_kinematics(20.0, 0.0);
  set_body_ramp(k, WB_BODY_PITCH, qrate);
  wb_qsm *q = make_qsm(m, w, 64);
  const wb_representative_points *P = wb_qsm_points(q);
  wb_qsm_summary s;
  eval_ok(q, k, NULL, 0.0, 24, &s);
  double rd = 0.5 * RHO * beta_of(m, "rd") * qrate * fabs(qrate) * I->S_xabsx;
  double td = 0.5 * RHO * beta_of(m, "td") * qrate * qrate * I->S_xx *
              ((qrate * P->td[0] > 0) - (qrate * P->td[0] < 0));
  for (int i = 0; i < 24; i++) {
    assert_close(term_part(q, WB_RIGHT, i, "rd"), rd, 0, 1e-12);
    assert_close(term_part(q, WB_RIGHT, i, "td"), td, 0, 1e-12);
    assert_close(term_part(q, WB_RIGHT, i, "tc"), 0, 1e-18, 0);
    assert_close(term_part(q, WB_RIGHT, i, "rc"), 0, 1e-18, 0);
    assert_close(term_part(q, WB_RIGHT, i, "am"), 0, 1e-18, 0);
    assert_close(wb_qsm_output(q, WB_RIGHT)->Fz[i], rd + td, 0, 1e-12);
  }
  /* Rotational drag alone: moments from its integrand x|x| (elliptic chord
   * c(r) = (4c̄/π)sqrt(1 − r²/R²), x ∈ [−x̂0 c, (1 − x̂0) c], y = y0 + r). */
  set_term(wb_qsm_model(q), "td", 0);
  eval_ok(q, k, NULL, 0.0, 24, &s);
  double a = WING_AXIS, b = 1 - WING_AXIS, k4 = pow(4 * WING_C / WB_PI, 4);
  double k3 = pow(4 * WING_C / WB_PI, 3);
  double Sxxabsx = (pow(a, 4) + pow(b, 4)) / 4 * k4 * 8 * WING_R / 15;
  double Syxabsx = (pow(b, 3) - pow(a, 3)) / 3 * k3 *
                   (WING_Y0 * 3 * WB_PI * WING_R / 16 + WING_R * WING_R / 5);
  double c = 0.5 * RHO * beta_of(m, "rd") * qrate * fabs(qrate);
  const wb_qsm_wing_output *o = wb_qsm_output(q, WB_RIGHT);
  assert_close(o->Fz[5], rd, 0, 1e-12);
  assert_close(o->M_hinge[3 * 5 + 0], c * Syxabsx, 0, 1e-6);
  assert_close(o->M_hinge[3 * 5 + 1], -c * Sxxabsx, 0, 1e-6);
  assert_close(o->power[5], c * Sxxabsx * qrate, 0, 1e-6);
  /* the same in blade-element mode (Gauss points on the kink of x|x|) */
  assert_int_equal(wb_qsm_set_mode(q, WB_QSM_BLADE_ELEMENT, NULL), WB_OK);
  eval_ok(q, k, NULL, 0.0, 24, &s);
  assert_close(o->Fz[5], rd, 0, 2e-3);
  assert_close(o->M_hinge[3 * 5 + 1], -c * Sxxabsx, 0, 2e-3);
  wb_qsm_destroy(q);
  wb_kinematics_destroy(k);
  wb_model_destroy(m);
  wb_wing_destroy(w);
}

static void test_zero_motion(void **state) {
  (void)state;
  wb_wing *w = test_wing();
  wb_model *m = literature_model(WB_MODEL_DATA_DRIVEN);
  wb_kinematics *k = wb_kinematics_create(25.0, NULL);
  wb_qsm *q = make_qsm(m, w, 32);
  const double hinge[3] = {0.001, 0.003, -0.002};
  for (int mode = 0; mode < 2; mode++) {
    assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
    wb_qsm_summary s;
    eval_ok(q, k, hinge, 0.3, 32, &s);
    for (int side = 0; side < 2; side++) {
      const wb_qsm_wing_output *o = wb_qsm_output(q, (wb_side)side);
      for (int i = 0; i < 32; i++) {
        assert_close(o->Fz[i], 0, 0, 0);
        assert_close(o->power[i], 0, 0, 0);
        for (int c = 0; c < 3; c++) assert_close(o->M_hinge[3 * i + c], 0, 0, 0);
      }
    }
    assert_close(s.lift, 0, 0, 0);
    assert_close(s.power_positive, 0, 0, 0);
  }
  wb_qsm_destroy(q);
  wb_kinematics_destroy(k);
  wb_model_destroy(m);
  wb_wing_destroy(w);
}

/* Constant vertical body acceleration: added mass −β π/4 ρ S_c a_z, plus the
 * translational drag of the growing vertical speed. */
static void test_constant_acceleration(void **state) {
  (void)state;
  wb_wing *w = test_wing();
  wb_model *m = literature_model(WB_MODEL_CONVENTIONAL);
  set_beta(m, "am_trans", 0.93);
  const wb_wing_integrals *I = wb_wing_integrals_of(w);
  const double acc = 4.5;
  wb_kinematics *k = still_kinematics(25.0, 0.0);
  set_body_ramp(k, WB_BODY_VERTICAL, acc);
  wb_qsm *q = make_qsm(m, w, 16);
  for (int mode = 0; mode < 2; mode++) {
    assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
    eval_ok(q, k, NULL, -0.02, 16, NULL);
    const wb_qsm_wing_output *o = wb_qsm_output(q, WB_RIGHT);
    double am = -0.93 * 0.25 * WB_PI * RHO * I->S_c * acc;
    for (int i = 0; i < 16; i++) {
      double vz = acc * o->t[i];
      double td = -0.5 * RHO * beta_of(m, "td") * I->S_w * vz * fabs(vz);
      assert_close(term_part(q, WB_RIGHT, i, "am"), am, 0, mode ? 1e-9 : 1e-12);
      assert_close(term_part(q, WB_RIGHT, i, "td"), td, 1e-15, mode ? 1e-9 : 1e-12);
      assert_close(o->Fz[i], am + td, 1e-15, mode ? 1e-9 : 1e-12);
    }
  }
  wb_qsm_destroy(q);
  wb_kinematics_destroy(k);
  wb_model_destroy(m);
  wb_wing_destroy(w);
}

static void random_state(wb_context *r, wb_wing_state *s) {
  memset(s, 0, sizeof *s);
  for (int i = 0; i < 3; i++) {
    s->omega[i] = wb_uniform(r, -300, 300);
    s->psi[i] = wb_uniform(r, -1e5, 1e5);
    s->v_b[i] = wb_uniform(r, -5, 5);
    s->a_b[i] = wb_uniform(r, -300, 300);
  }
}

/* The exact dynamic-pressure integrals of qsm.h and their first moments:
 * each bd / cp / fl term alone (β1 = 1, β2 = 0) gives ½ρ C1(α̂) cos α̂ ∬ q dA
 * and moments (∬ y q, −∬ x q), checked against an independent quadrature. */
static void test_dynamic_pressure_integrals(void **state) {
  (void)state;
  wb_context *r = wb_context_create(43);
  wb_wing *w = test_wing();
  enum { NS = 60, NC = 6 };
  double qx[NS * NC], qy[NS * NC], qw[NS * NC];
  assert_int_equal(wb_wing_quadrature(w, NS, NC, qx, qy, qw, NULL), WB_OK);
  static const char *const names[] = {"tc_ch_bd", "tc_ch_cp", "tc_ch_fl",
                                      "tc_sp_bd", "tc_sp_cp", "tc_sp_fl"};
  for (int n = 0; n < 6; n++) {
    wb_model *m = wb_model_create(WB_MODEL_DATA_DRIVEN, NULL);
    for (int t = 0; t < wb_model_term_count(m); t++) set_term(m, wb_model_term_name(m, t), 0);
    set_term(m, names[n], 1);
    char b1[32];
    snprintf(b1, sizeof b1, "%s1", names[n]);
    set_beta(m, b1, 1.0);
    wb_qsm *q = make_qsm(m, w, 4);
    const wb_representative_points *P = wb_qsm_points(q);
    const int sp = n >= 3, part = n % 3;
    for (int trial = 0; trial < 50; trial++) {
      wb_wing_state s;
      random_state(r, &s);
      double F, M[3];
      wb_qsm_step(q, &s, &s, NULL, NULL, NULL, &F, M, NULL);
      double v[3];
      const double *p = sp ? P->tc_sp : P->tc;
      wb_wing_state_point(&s, (double[3]){p[0], p[1], 0}, v, NULL);
      double al = sp ? wb_alpha_y(v) : wb_alpha_x(v), cl[2];
      qsm_cl_basis(al, cl);
      double c = 0.5 * RHO * cl[0] * cos(al), I0 = 0, Ix = 0, Iy = 0, mag = 0;
      for (int i = 0; i < NS * NC; i++) {
        double vp[3], pt[3] = {qx[i], qy[i], 0};
        wb_wing_state_point(&s, pt, vp, NULL);
        int k = sp ? 1 : 0;
        double d0 = s.v_b[k], dz = s.v_b[2], e0 = vp[k] - d0, ez = vp[2] - dz;
        double qq = part == 0 ? d0 * d0 + dz * dz
                    : part == 1 ? 2 * (d0 * e0 + dz * ez) : e0 * e0 + ez * ez;
        I0 += qw[i] * qq;
        Ix += qw[i] * qx[i] * qq;
        Iy += qw[i] * qy[i] * qq;
        mag += qw[i] * (vp[k] * vp[k] + vp[2] * vp[2]);
      }
      assert_close(F, c * I0, 1e-7 * fabs(c) * mag, 0);
      assert_close(M[0], c * Iy, 1e-7 * fabs(c) * mag * WING_R, 0);
      assert_close(M[1], -c * Ix, 1e-7 * fabs(c) * mag * WING_R, 0);
      assert_close(M[2], 0, 0, 0);
    }
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

static wb_model *random_full_model(wb_context *r, wb_model_kind kind, int with_gamma) {
  wb_model *m = wb_model_create(kind, NULL);
  double b[QSM_MAX_BETA], g[QSM_MAX_GAMMA];
  for (int j = 0; j < wb_model_beta_count(m); j++) b[j] = wb_uniform(r, -3, 3);
  b[0] = wb_uniform(r, -1e-3, 1e-3);
  for (int j = 0; j < wb_model_gamma_count(m); j++)
    g[j] = with_gamma ? (j % 2 ? wb_uniform(r, -0.4, 0.3) : wb_uniform(r, -0.05, 0.05)) : 0.0;
  assert_int_equal(wb_model_set_beta(m, b, NULL), WB_OK);
  assert_int_equal(wb_model_set_gamma(m, g, NULL), WB_OK);
  return m;
}

/* Wagner terms in closed form: a body accelerating uniformly (ω = 0) gives
 * the same v, α and a at every wing point, so both modes are exact.
 * Chordwise: steady feathering θ, forward speed V = A t. Spanwise: level
 * wing, lateral speed L t and constant vertical speed W (α_y varies). */
static void test_wagner_closed_form(void **state) {
  (void)state;
  wb_context *r = wb_context_create(47);
  wb_wing *w = test_wing();
  const wb_wing_integrals *I = wb_wing_integrals_of(w);
  wb_model *m = random_full_model(r, WB_MODEL_DATA_DRIVEN, 0);
  wb_qsm *q = make_qsm(m, w, 16);
  const double f = 20.0, T = 1 / f, th = 0.52, A = 30.0, Lr = -12.0, Wr = 2.0;
  const double t0 = 0.3; /* > T/8: speeds keep their sign at t_eq */
  for (int mode = 0; mode < 2; mode++) {
    assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
    wb_kinematics *k = still_kinematics(f, th);
    set_body_ramp(k, WB_BODY_FORWARD, A);
    eval_ok(q, k, NULL, t0, 16, NULL);
    const wb_qsm_wing_output *o = wb_qsm_output(q, WB_RIGHT);
    for (int i = 0; i < 16; i++) {
      /* v_w = −V (cos θ, 0, sin θ), a_w = −A (cos θ, 0, sin θ): α_x = θ */
      double V = A * o->t[i], Ve = A * (o->t[i] - T / 8);
      double ka = -sqrt(I->mean_chord * A * cos(th));
      double tcw = 0.5 * RHO * (Ve - V) * cl_of(m, "tc_ch_Wg", th) * ka * cos(th) * I->S_w;
      double tdw = 0.5 * RHO * beta_of(m, "td_ch_Wg") * (Ve - V) * pow(sin(th), 2) * ka *
                   sin(th) * I->S_w;
      assert_close(term_part(q, WB_RIGHT, i, "tc_ch_Wg"), tcw, 0, 1e-11);
      assert_close(term_part(q, WB_RIGHT, i, "td_ch_Wg"), tdw, 0, 1e-11);
      assert_close(term_part(q, WB_RIGHT, i, "rc_ch_Wg"), 0, 0, 0);
    }
    wb_kinematics_destroy(k);
    k = still_kinematics(f, 0.0);
    set_body_ramp(k, WB_BODY_LATERAL, Lr);
    set_body_constant(k, WB_BODY_VERTICAL, Wr);
    eval_ok(q, k, NULL, t0, 16, NULL);
    for (int i = 0; i < 16; i++) {
      /* wing frame = global: v_w = (0, L t, W), a_w = (0, L, 0); α_y(t) varies */
      double tt = o->t[i], te = tt - T / 8;
      double al = atan2(-Wr, fabs(Lr * tt)), ale = atan2(-Wr, fabs(Lr * te));
      double V = hypot(Lr * tt, Wr), Ve = hypot(Lr * te, Wr);
      double ka = (Lr > 0 ? 1 : -1) * sqrt(I->length * fabs(Lr));
      double tcw = 0.5 * RHO * (Ve * cl_of(m, "tc_sp_Wg", ale) - V * cl_of(m, "tc_sp_Wg", al)) *
                   ka * cos(al) * I->S_w;
      double tdw = 0.5 * RHO * beta_of(m, "td_sp_Wg") *
                   (Ve * pow(sin(ale), 2) - V * pow(sin(al), 2)) * ka * sin(al) * I->S_w;
      assert_close(term_part(q, WB_RIGHT, i, "tc_sp_Wg"), tcw, 0, 1e-11);
      assert_close(term_part(q, WB_RIGHT, i, "td_sp_Wg"), tdw, 0, 1e-11);
      assert_close(term_part(q, WB_RIGHT, i, "tc_ch_Wg"), 0, 1e-20, 0);
      assert_close(term_part(q, WB_RIGHT, i, "td_ch_Wg"), 0, 1e-20, 0);
    }
    wb_kinematics_destroy(k);
  }
  /* Rotational Wagner (representative mode): pitch ½Bt² or roll ½Bt² about
   * the pivot. ω = B t about y (x); a_x(p) = −x ω_y² (a_y(p) = −y ω_x²). */
  assert_int_equal(wb_qsm_set_mode(q, WB_QSM_REPRESENTATIVE, NULL), WB_OK);
  const wb_representative_points *P = wb_qsm_points(q);
  const double B = 300.0;
  double tt[7] = {-3, -2, -1, 0, 1, 2, 3}, yy[7];
  for (int i = 0; i < 7; i++) yy[i] = 0.5 * B * tt[i] * tt[i];
  for (int sp = 0; sp < 2; sp++) {
    wb_kinematics *k = still_kinematics(f, 0.0);
    set_body_signal(k, sp ? WB_BODY_ROLL : WB_BODY_PITCH, wb_signal_create_table(7, tt, yy, NULL));
    eval_ok(q, k, NULL, t0, 16, NULL);
    const wb_qsm_wing_output *o = wb_qsm_output(q, WB_RIGHT);
    for (int i = 0; i < 16; i++) {
      double om = B * o->t[i], dom = -B * T / 8;
      double pc = sp ? P->wg_sp[1] : P->wg[0], a = -pc * om * om;
      double ka = (a > 0 ? 1 : -1) * sqrt((sp ? I->length : I->mean_chord) * fabs(a));
      double expect = RHO * beta_of(m, sp ? "rc_sp_Wg" : "rc_ch_Wg") * dom * ka *
                      (sp ? I->S_s : I->S_c);
      assert_close(term_part(q, WB_RIGHT, i, sp ? "rc_sp_Wg" : "rc_ch_Wg"), expect, 0, 1e-9);
    }
    wb_kinematics_destroy(k);
  }
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* Pure roll about x_w at a constant rate: spanwise rotational drag and its
 * moments in closed form for the elliptic wing (y = y0 + r, chord
 * c = (4c̄/π) sqrt(1 − r²/R²) about the axis at x̂0). */
static void test_pure_roll_spanwise_drag(void **state) {
  (void)state;
  wb_wing *w = test_wing();
  const wb_wing_integrals *I = wb_wing_integrals_of(w);
  wb_model *m = wb_model_create(WB_MODEL_DATA_DRIVEN, NULL);
  for (int t = 0; t < wb_model_term_count(m); t++)
    set_term(m, wb_model_term_name(m, t), strcmp(wb_model_term_name(m, t), "rd_sp") == 0);
  set_beta(m, "rd_sp", -2.9);
  wb_qsm *q = make_qsm(m, w, 8);
  const double p = 23.0, R = WING_R, y0 = WING_Y0, k = 4 * WING_C / WB_PI;
  double Syyy = k * (pow(y0, 3) * WB_PI * R / 4 + y0 * y0 * R * R + 3 * y0 * WB_PI * pow(R, 3) / 16 +
                     2 * pow(R, 4) / 15);
  double Sxyy = (0.5 - WING_AXIS) * k * k *
                (y0 * y0 * 2 * R / 3 + 2 * y0 * R * R / 4 + 2 * pow(R, 3) / 15);
  wb_kinematics *kin = still_kinematics(10.0, 0.0);
  set_body_ramp(kin, WB_BODY_ROLL, p);
  for (int mode = 0; mode < 2; mode++) {
    assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
    eval_ok(q, kin, NULL, 0.0, 8, NULL);
    const wb_qsm_wing_output *o = wb_qsm_output(q, WB_RIGHT);
    double c = 0.5 * RHO * -2.9 * p * fabs(p);
    double tol = mode ? 1e-6 : 1e-9;
    assert_close(o->Fz[3], c * I->S_yabsy, 0, tol);
    assert_close(o->M_hinge[9], c * Syyy, 0, tol);
    assert_close(o->M_hinge[10], -c * Sxyy, 0, tol);
    assert_close(o->power[3], -c * Syyy * p, 0, tol);
  }
  wb_kinematics_destroy(kin);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
}

/* ---- model equivalences and symmetries --------------------------------------------- */

/* Random coefficients for the conventional model (Wagner and Re on), and the
 * data-driven model with the same values (bd = cp = fl), spanwise off. */
static void matched_models(wb_context *r, wb_model **conv, wb_model **dd) {
  wb_model *c = literature_model(WB_MODEL_CONVENTIONAL);
  wb_model *d = literature_model(WB_MODEL_DATA_DRIVEN);
  set_beta(c, "b0", wb_uniform(r, -1e-3, 1e-3));
  set_beta(c, "tc_Wg1", wb_uniform(r, -1, 1));
  set_beta(c, "tc_Wg2", wb_uniform(r, -1, 1));
  set_beta(c, "td_Wg", wb_uniform(r, -1, 1));
  set_beta(c, "am_rot", wb_uniform(r, -1, 1));
  double g[QSM_MAX_GAMMA];
  for (int j = 0; j < wb_model_gamma_count(c); j++)
    g[j] = j % 2 ? wb_uniform(r, -0.3, 0.2) : wb_uniform(r, -0.05, 0.05);
  assert_int_equal(wb_model_set_gamma(c, g, NULL), WB_OK);
  static const char *const map[][2] = {
      {"b0", "b0"}, {"tc1", "tc_ch_bd1"}, {"tc2", "tc_ch_bd2"}, {"tc1", "tc_ch_cp1"},
      {"tc2", "tc_ch_cp2"}, {"tc1", "tc_ch_fl1"}, {"tc2", "tc_ch_fl2"},
      {"tc_Wg1", "tc_ch_Wg1"}, {"tc_Wg2", "tc_ch_Wg2"}, {"td", "td_ch_bd"},
      {"td", "td_ch_cp"}, {"td", "td_ch_fl"}, {"td_Wg", "td_ch_Wg"}, {"rc", "rc_ch_bd"},
      {"rc", "rc_ch_fl"}, {"rd", "rd_ch"}, {"am_trans", "am_trans"}, {"am_rot", "am_rot"}};
  for (size_t i = 0; i < sizeof map / sizeof *map; i++)
    set_beta(d, map[i][1], beta_of(c, map[i][0]));
  set_beta(d, "rc_ch_Wg", 0.0);
  static const char *const gmap[][2] = {{"tc", "tc_ch"}, {"td", "td_ch"}, {"rc", "rc_ch"},
                                        {"rd", "rd_ch"}, {"am", "am"}};
  double gd[QSM_MAX_GAMMA] = {0};
  for (size_t i = 0; i < 5; i++)
    for (int s = 1; s <= 2; s++) {
      char a[32], b[32];
      snprintf(a, sizeof a, "%s%d", gmap[i][0], s);
      snprintf(b, sizeof b, "%s%d", gmap[i][1], s);
      gd[wb_model_gamma_index(d, b)] = g[wb_model_gamma_index(c, a)];
    }
  assert_int_equal(wb_model_set_gamma(d, gd, NULL), WB_OK);
  for (int t = 0; t < wb_model_term_count(d); t++)
    if (strstr(wb_model_term_name(d, t), "_sp")) set_term(d, wb_model_term_name(d, t), 0);
  *conv = c;
  *dd = d;
}

static void test_data_driven_reduces_to_conventional(void **state) {
  (void)state;
  wb_context *r = wb_context_create(11);
  wb_wing *w = test_wing();
  wb_model *c, *d;
  matched_models(r, &c, &d);
  wb_qsm *qc = make_qsm(c, w, 64), *qd = make_qsm(d, w, 64);
  double worst = 0;
  for (int trial = 0; trial < 40; trial++) {
    wb_kinematics *k = random_kinematics(r, 25.0, trial % 3);
    int mode = trial % 4 == 3;
    assert_int_equal(wb_qsm_set_mode(qc, (wb_qsm_mode)mode, NULL), WB_OK);
    assert_int_equal(wb_qsm_set_mode(qd, (wb_qsm_mode)mode, NULL), WB_OK);
    int steps = trial % 2 ? 48 : 40;
    eval_ok(qc, k, NULL, 0.01, steps, NULL);
    eval_ok(qd, k, NULL, 0.01, steps, NULL);
    for (int side = 0; side < 2; side++) {
      const wb_qsm_wing_output *a = wb_qsm_output(qc, (wb_side)side);
      const wb_qsm_wing_output *b = wb_qsm_output(qd, (wb_side)side);
      double scale = 0;
      for (int i = 0; i < steps; i++) scale = fmax(scale, fabs(a->Fz[i]));
      assert_true(scale > 0);
      for (int i = 0; i < steps; i++) {
        worst = fmax(worst, fabs(a->Fz[i] - b->Fz[i]) / scale);
        assert_close(b->Fz[i], a->Fz[i], 1e-12 * scale, 0);
        assert_close(b->M_hinge[3 * i], a->M_hinge[3 * i], 1e-12 * scale * WING_R, 0);
        assert_close(b->M_hinge[3 * i + 1], a->M_hinge[3 * i + 1], 1e-12 * scale * WING_R, 0);
      }
    }
    wb_kinematics_destroy(k);
  }
  print_message("data-driven vs conventional: worst |ΔF_z| / max|F_z| = %.3g\n", worst);
  wb_qsm_destroy(qc);
  wb_qsm_destroy(qd);
  wb_model_destroy(c);
  wb_model_destroy(d);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* z_w reflection: v_z → −v_z at every point (v_bz, a_bz, ω_x, ω_y, ψ_x, ψ_y
 * change sign). */
static void reflect_z(wb_wing_state *s) {
  s->v_b[2] = -s->v_b[2];
  s->a_b[2] = -s->a_b[2];
  s->omega[0] = -s->omega[0];
  s->omega[1] = -s->omega[1];
  s->psi[0] = -s->psi[0];
  s->psi[1] = -s->psi[1];
}

/* A flat plate: reversing the wing-normal velocity everywhere reverses F_z
 * and the moment, keeps the power (every term, both modes). */
static void test_flip_normal_velocity(void **state) {
  (void)state;
  wb_context *r = wb_context_create(5);
  wb_wing *w = test_wing();
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m = random_full_model(r, (wb_model_kind)kind, 1);
    set_beta(m, "b0", 0.0);
    wb_qsm *q = make_qsm(m, w, 8);
    for (int mode = 0; mode < 2; mode++) {
      assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
      for (int n = 0; n < 300; n++) {
        wb_wing_state s, se;
        random_state(r, &s);
        random_state(r, &se);
        double F, M[3], P, F2, M2[3], P2;
        wb_qsm_step(q, &s, &se, NULL, NULL, NULL, &F, M, &P);
        reflect_z(&s);
        reflect_z(&se);
        wb_qsm_step(q, &s, &se, NULL, NULL, NULL, &F2, M2, &P2);
        assert_close(F2, -F, 1e-14 * fabs(F), 1e-13);
        assert_close(M2[0], -M[0], 1e-14 * fabs(F) * WING_R, 1e-13);
        assert_close(M2[1], -M[1], 1e-14 * fabs(F) * WING_R, 1e-13);
        assert_close(P2, P, 1e-13 * fabs(P) + 1e-300, 1e-12);
      }
    }
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  /* and through kinematics: θ_fea → −θ_fea in steady translation */
  wb_model *m = literature_model(WB_MODEL_CONVENTIONAL);
  wb_qsm *q = make_qsm(m, w, 8);
  double F[2];
  for (int sgn = 0; sgn < 2; sgn++) {
    wb_kinematics *k = still_kinematics(10.0, sgn ? -0.5 : 0.5);
    set_body_constant(k, WB_BODY_FORWARD, 2.0);
    eval_ok(q, k, NULL, 0, 8, NULL);
    F[sgn] = wb_qsm_output(q, WB_RIGHT)->Fz[0];
    wb_kinematics_destroy(k);
  }
  assert_true(F[0] > 0);
  assert_close(F[1], -F[0], 0, 1e-15);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* Symmetric kinematics, no lateral motion: both wings give the same F_z;
 * global forces and moments are mirror images. */
static void test_mirror_symmetry(void **state) {
  (void)state;
  wb_context *r = wb_context_create(17);
  wb_wing *w = test_wing();
  wb_model *m = random_full_model(r, WB_MODEL_DATA_DRIVEN, 1);
  wb_qsm *q = make_qsm(m, w, 64);
  const double hinge[3] = {0.002, 0.004, 0.001};
  for (int trial = 0; trial < 6; trial++) {
    wb_kinematics *k = random_kinematics(r, 25.0, 0);
    set_body_constant(k, WB_BODY_FORWARD, wb_uniform(r, 0, 4));
    set_body_constant(k, WB_BODY_PITCH, wb_uniform(r, -0.3, 0.3));
    assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)(trial % 2), NULL), WB_OK);
    wb_qsm_summary s;
    eval_ok(q, k, hinge, 0.0, 64, &s);
    const wb_qsm_wing_output *R = wb_qsm_output(q, WB_RIGHT), *L = wb_qsm_output(q, WB_LEFT);
    double scale = 0;
    for (int i = 0; i < 64; i++) scale = fmax(scale, fabs(R->Fz[i]));
    for (int i = 0; i < 64; i++) {
      assert_close(L->Fz[i], R->Fz[i], 1e-13 * scale, 0);
      assert_close(L->F_global[3 * i], R->F_global[3 * i], 1e-13 * scale, 0);
      assert_close(L->F_global[3 * i + 1], -R->F_global[3 * i + 1], 1e-13 * scale, 0);
      assert_close(L->F_global[3 * i + 2], R->F_global[3 * i + 2], 1e-13 * scale, 0);
      assert_close(L->power[i], R->power[i], 1e-13 * fabs(R->power[i]) + 1e-300, 1e-12);
    }
    assert_close(s.side, 0, 1e-13 * scale, 0);
    assert_close(s.moment[0], 0, 1e-13 * scale * WING_R, 0);
    assert_close(s.moment[2], 0, 1e-13 * scale * WING_R, 0);
    assert_true(fabs(s.moment[1]) > 1e-6 * scale * WING_R);
    wb_kinematics_destroy(k);
  }
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* Turning the whole flight (body yaw and velocity) about z_g changes no
 * wing-frame quantity and rotates the global forces and moments. */
static void test_yaw_invariance(void **state) {
  (void)state;
  wb_context *r = wb_context_create(23);
  wb_wing *w = test_wing();
  wb_model *m = random_full_model(r, WB_MODEL_DATA_DRIVEN, 0);
  wb_qsm *q = make_qsm(m, w, 32);
  const double hinge[3] = {-0.003, 0.005, 0.002};
  for (int trial = 0; trial < 4; trial++) {
    wb_kinematics *k = random_kinematics(r, 25.0, 0);
    double V = wb_uniform(r, 0, 4), Lat = wb_uniform(r, -1, 1), W = wb_uniform(r, -0.5, 0.5);
    double yaw = wb_uniform(r, -3, 3), cy = cos(yaw), sy = sin(yaw);
    set_body_constant(k, WB_BODY_FORWARD, V);
    set_body_constant(k, WB_BODY_LATERAL, Lat);
    set_body_constant(k, WB_BODY_VERTICAL, W);
    wb_qsm_summary s0, s1;
    eval_ok(q, k, hinge, 0.0, 32, &s0);
    double Fz[2][32];
    for (int side = 0; side < 2; side++)
      memcpy(Fz[side], wb_qsm_output(q, (wb_side)side)->Fz, sizeof Fz[side]);
    /* v_g = (−V, Lat, W) turned by R3(yaw) */
    set_body_constant(k, WB_BODY_YAW, yaw);
    set_body_constant(k, WB_BODY_FORWARD, V * cy + Lat * sy);
    set_body_constant(k, WB_BODY_LATERAL, -V * sy + Lat * cy);
    eval_ok(q, k, hinge, 0.0, 32, &s1);
    double scale = 0;
    for (int i = 0; i < 32; i++) scale = fmax(scale, fabs(Fz[0][i]));
    for (int side = 0; side < 2; side++)
      for (int i = 0; i < 32; i++)
        assert_close(wb_qsm_output(q, (wb_side)side)->Fz[i], Fz[side][i], 1e-12 * scale, 0);
    assert_close(s1.lift, s0.lift, 1e-12 * scale, 0);
    /* (F_x, F_y) = (−thrust, side) rotates by yaw */
    assert_close(-s1.thrust, cy * -s0.thrust - sy * s0.side, 1e-12 * scale, 0);
    assert_close(s1.side, sy * -s0.thrust + cy * s0.side, 1e-12 * scale, 0);
    assert_close(s1.moment[0], cy * s0.moment[0] - sy * s0.moment[1], 1e-12 * scale * WING_R, 0);
    assert_close(s1.moment[1], sy * s0.moment[0] + cy * s0.moment[1], 1e-12 * scale * WING_R, 0);
    assert_close(s1.moment[2], s0.moment[2], 1e-12 * scale * WING_R, 0);
    assert_close(s1.power, s0.power, 1e-12 * fabs(s0.power), 0);
    wb_kinematics_destroy(k);
  }
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* The Wagner state at t − T/8: an index shift (constant body, steps % 8 == 0)
 * equals evaluating the pose there (forced by a zero-amplitude sinusoid). */
static void test_wagner_shift_matches_explicit(void **state) {
  (void)state;
  wb_context *r = wb_context_create(41);
  wb_wing *w = test_wing();
  wb_model *m = random_full_model(r, WB_MODEL_DATA_DRIVEN, 1);
  wb_qsm *q = make_qsm(m, w, 64);
  for (int trial = 0; trial < 4; trial++) {
    wb_kinematics *k = random_kinematics(r, 25.0, 1);
    double V = wb_uniform(r, 0, 4);
    set_body_constant(k, WB_BODY_FORWARD, V);
    assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)(trial % 2), NULL), WB_OK);
    eval_ok(q, k, NULL, 0.013, 64, NULL);
    double F[2][64];
    for (int side = 0; side < 2; side++)
      memcpy(F[side], wb_qsm_output(q, (wb_side)side)->Fz, sizeof F[side]);
    set_body_signal(k, WB_BODY_FORWARD, wb_signal_create_sinusoid(V, 0.0, 3.0, 0.0, NULL));
    eval_ok(q, k, NULL, 0.013, 64, NULL);
    double scale = 0;
    for (int i = 0; i < 64; i++) scale = fmax(scale, fabs(F[0][i]));
    for (int side = 0; side < 2; side++)
      for (int i = 0; i < 64; i++)
        assert_close(wb_qsm_output(q, (wb_side)side)->Fz[i], F[side][i], 1e-12 * scale, 0);
    wb_kinematics_destroy(k);
  }
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* ---- coefficient derivatives -------------------------------------------------------- */

static void test_coefficient_jacobian(void **state) {
  (void)state;
  wb_context *r = wb_context_create(29);
  wb_wing *w = test_wing();
  const int steps = 32, trials = 8;
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m0 = random_full_model(r, (wb_model_kind)kind, 1);
    wb_qsm *q = make_qsm(m0, w, steps);
    wb_model *m = wb_qsm_model(q);
    const int nb = wb_model_beta_count(m), ng = wb_model_gamma_count(m), nc = nb + ng;
    double *J = malloc(sizeof *J * (size_t)(steps * nc * trials));
    double *FD = malloc(sizeof *FD * (size_t)(steps * nc * trials));
    for (int trial = 0; trial < trials; trial++) {
      wb_kinematics *k = random_kinematics(r, 25.0, 1 + trial % 2);
      eval_ok(q, k, NULL, 0.0, steps, NULL);
      assert_int_equal(wb_qsm_jacobian(q, WB_RIGHT, J + trial * steps * nc, NULL), WB_OK);
      /* Σ_j J_ij β_j = F_z (F_z is linear in β) */
      const double *Fz = wb_qsm_output(q, WB_RIGHT)->Fz;
      for (int i = 0; i < steps; i++) {
        double sum = 0, mag = 0;
        for (int j = 0; j < nb; j++) {
          sum += J[(trial * steps + i) * nc + j] * wb_model_beta(m)[j];
          mag += fabs(J[(trial * steps + i) * nc + j] * wb_model_beta(m)[j]);
        }
        assert_close(sum, Fz[i], 1e-13 * mag, 0);
      }
      for (int j = 0; j < nc; j++) {
        double c[QSM_MAX_BETA + QSM_MAX_GAMMA];
        memcpy(c, wb_model_beta(m), sizeof(double) * (size_t)nb);
        memcpy(c + nb, wb_model_gamma(m), sizeof(double) * (size_t)ng);
        /* fourth-order central difference (Richardson) */
        const double h = 1e-3, c0 = c[j], off[4] = {h, -h, 2 * h, -2 * h};
        double Fs[4][64];
        for (int e = 0; e < 4; e++) {
          c[j] = c0 + off[e];
          assert_int_equal(wb_model_set_beta(m, c, NULL), WB_OK);
          assert_int_equal(wb_model_set_gamma(m, c + nb, NULL), WB_OK);
          eval_ok(q, k, NULL, 0.0, steps, NULL);
          memcpy(Fs[e], wb_qsm_output(q, WB_RIGHT)->Fz, sizeof(double) * steps);
        }
        c[j] = c0;
        assert_int_equal(wb_model_set_beta(m, c, NULL), WB_OK);
        assert_int_equal(wb_model_set_gamma(m, c + nb, NULL), WB_OK);
        for (int i = 0; i < steps; i++)
          FD[(trial * steps + i) * nc + j] =
              (8 * (Fs[0][i] - Fs[1][i]) - (Fs[2][i] - Fs[3][i])) / (12 * h);
      }
      wb_kinematics_destroy(k);
    }
    /* relative error, floored at 1e-4 of the column's largest entry (below that the
     * finite differences are round-off: eps · |F_z| / h ~ 1e-14 N) */
    double worst = 0, worst_gamma = 0;
    int nonzero_cols = 0;
    for (int j = 0; j < nc; j++) {
      double colscale = 0;
      for (int i = 0; i < steps * trials; i++) colscale = fmax(colscale, fabs(J[i * nc + j]));
      if (colscale > 0) nonzero_cols++;
      for (int i = 0; i < steps * trials; i++) {
        double e = wb_rel_err(J[i * nc + j], FD[i * nc + j], 1e-4 * colscale + 1e-300);
        if (colscale == 0) e = fabs(FD[i * nc + j]) > 1e-12 ? 1.0 : 0.0;
        if (e > worst && getenv("WB_TEST_VERBOSE"))
          print_message("  col %d (%s) row %d: J %.10g FD %.10g colscale %.3g\n", j,
                        j < nb ? wb_model_beta_name(m, j) : wb_model_gamma_name(m, j - nb), i,
                        J[i * nc + j], FD[i * nc + j], colscale);
        worst = fmax(worst, e);
        if (j >= nb) worst_gamma = fmax(worst_gamma, e);
      }
    }
    print_message("%s Jacobian: %d states, %d columns (%d nonzero): worst rel. error %.3g "
                  "(gamma columns %.3g)\n",
                  wb_model_kind_name((wb_model_kind)kind), steps * trials, nc, nonzero_cols,
                  worst, worst_gamma);
    assert_true(nonzero_cols == nc);
    assert_true(worst <= 1e-6);
    free(J);
    free(FD);
    wb_qsm_destroy(q);
    wb_model_destroy(m0);
  }
  /* Re = 0: ∂/∂γ2 is the limit 0, the factor's Re term vanishes */
  wb_model *m = wb_model_create(WB_MODEL_CONVENTIONAL, NULL);
  double g[10] = {0.3, -0.2, 0, 0, 0, 0, 0, 0, 0.5, 0.4}, df[2];
  assert_int_equal(wb_model_set_gamma(m, g, NULL), WB_OK);
  assert_close(wb_model_reynolds_factor(m, 0, 0.0, df), 1.0, 0, 0);
  assert_close(df[0], 0, 0, 0);
  assert_close(df[1], 0, 0, 0);
  assert_close(wb_model_reynolds_factor(m, 4, 100.0, df), 1 + 0.5 * pow(100, 0.4), 0, 1e-15);
  assert_close(df[1], 0.5 * pow(100, 0.4) * log(100), 0, 1e-15);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* ---- representative points against blade elements ------------------------------------ */

static double pearson(const double *a, const double *b, int n) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  for (int i = 0; i < n; i++) {
    sa += a[i];
    sb += b[i];
    saa += a[i] * a[i];
    sbb += b[i] * b[i];
    sab += a[i] * b[i];
  }
  double ca = saa - sa * sa / n, cb = sbb - sb * sb / n;
  return (sab - sa * sb / n) / sqrt(ca * cb);
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static void test_representative_vs_blade_element(void **state) {
  (void)state;
  wb_context *r = wb_context_create(31);
  wb_wing *w = test_wing();
  wb_model *m = literature_model(WB_MODEL_CONVENTIONAL);
  double t0 = now_s();
  wb_qsm *qr = make_qsm(m, w, 16);
  double t_create = now_s() - t0;
  wb_qsm *qb = make_qsm(m, w, 16);
  assert_int_equal(wb_qsm_set_mode(qb, WB_QSM_BLADE_ELEMENT, NULL), WB_OK);
  const wb_representative_points *P = wb_qsm_points(qr);
  print_message("points (x, y) mm / correlation: tc (%.2f, %.2f) %.4f, td (%.2f, %.2f) %.4f, "
                "wg (%.2f, %.2f) %.4f, tc_sp (%.2f, %.2f) %.4f, td_sp (%.2f, %.2f) %.4f, "
                "wg_sp (%.2f, %.2f) %.4f; creation %.1f ms\n",
                1e3 * P->tc[0], 1e3 * P->tc[1], P->correlation[0], 1e3 * P->td[0],
                1e3 * P->td[1], P->correlation[1], 1e3 * P->wg[0], 1e3 * P->wg[1],
                P->correlation[2], 1e3 * P->tc_sp[0], 1e3 * P->tc_sp[1], P->correlation[3],
                1e3 * P->td_sp[0], 1e3 * P->td_sp[1], P->correlation[4], 1e3 * P->wg_sp[0],
                1e3 * P->wg_sp[1], P->correlation[5], 1e3 * t_create);
  for (int k = 0; k < 6; k++) assert_true(P->correlation[k] > 0.9);
  enum { N = 1000, S = 16 };
  double *fr = malloc(sizeof(double) * N * S), *fb = malloc(sizeof(double) * N * S);
  double *mr = malloc(sizeof(double) * N * S), *mb = malloc(sizeof(double) * N * S);
  double *pr = malloc(sizeof(double) * N * S), *pb = malloc(sizeof(double) * N * S);
  double nrmse_wb[N];
  double se = 0;
  for (int n = 0; n < N; n++) {
    wb_kinematics *k = random_kinematics(r, 25.0, n % 3);
    eval_ok(qr, k, NULL, 0.0, S, NULL);
    eval_ok(qb, k, NULL, 0.0, S, NULL);
    const wb_qsm_wing_output *a = wb_qsm_output(qr, WB_RIGHT), *b = wb_qsm_output(qb, WB_RIGHT);
    double lo = HUGE_VAL, hi = -HUGE_VAL, e2 = 0;
    for (int i = 0; i < S; i++) {
      fr[n * S + i] = a->Fz[i];
      fb[n * S + i] = b->Fz[i];
      mr[n * S + i] = a->M_hinge[3 * i];
      mb[n * S + i] = b->M_hinge[3 * i];
      pr[n * S + i] = a->power[i];
      pb[n * S + i] = b->power[i];
      lo = fmin(lo, b->Fz[i]);
      hi = fmax(hi, b->Fz[i]);
      e2 += (a->Fz[i] - b->Fz[i]) * (a->Fz[i] - b->Fz[i]);
    }
    se += e2;
    nrmse_wb[n] = sqrt(e2 / S) / (0.5 * (hi - lo));
    wb_kinematics_destroy(k);
  }
  double corr = pearson(fr, fb, N * S), mean = 0, var = 0;
  for (int i = 0; i < N * S; i++) mean += fb[i] / (N * S);
  for (int i = 0; i < N * S; i++) var += (fb[i] - mean) * (fb[i] - mean) / (N * S);
  double nrmse = sqrt(se / (N * S)) / sqrt(var);
  qsort(nrmse_wb, N, sizeof(double), cmp_double);
  print_message("representative vs blade element, %d random wingbeats x %d steps: F_z "
                "correlation %.5f, RMSE/std %.4f, per-wingbeat RMSE/(half amplitude) median "
                "%.4f, 90th percentile %.4f; M_x correlation %.5f, power correlation %.5f\n",
                N, S, corr, nrmse, nrmse_wb[N / 2], nrmse_wb[9 * N / 10], pearson(mr, mb, N * S),
                pearson(pr, pb, N * S));
  assert_true(corr >= 0.99);
  free(fr);
  free(fb);
  free(mr);
  free(mb);
  free(pr);
  free(pb);
  wb_qsm_destroy(qr);
  wb_qsm_destroy(qb);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* The mechanisms whose integrals are exact agree between the two modes. */
static void test_exact_mechanisms_agree(void **state) {
  (void)state;
  wb_context *r = wb_context_create(37);
  wb_wing *w = test_wing();
  wb_model *m = random_full_model(r, WB_MODEL_DATA_DRIVEN, 1);
  static const char *const keep[] = {"rc_ch_bd", "rc_ch_fl", "rc_ch_Wg", "am", "rc_sp_bd",
                                     "rc_sp_fl", "rc_sp_Wg", "b0"};
  for (int t = 0; t < wb_model_term_count(m); t++) {
    int on = 0;
    for (size_t i = 0; i < sizeof keep / sizeof *keep; i++)
      if (strcmp(keep[i], wb_model_term_name(m, t)) == 0) on = 1;
    set_term(m, wb_model_term_name(m, t), on);
  }
  /* Wagner terms take a_x at the point: keep them exact by zero β */
  set_beta(m, "rc_ch_Wg", 0);
  set_beta(m, "rc_sp_Wg", 0);
  wb_qsm *qr = make_qsm(m, w, 32), *qb = make_qsm(m, w, 32);
  assert_int_equal(wb_qsm_set_mode(qb, WB_QSM_BLADE_ELEMENT, NULL), WB_OK);
  for (int trial = 0; trial < 5; trial++) {
    wb_kinematics *k = random_kinematics(r, 25.0, 1);
    eval_ok(qr, k, NULL, 0.0, 32, NULL);
    eval_ok(qb, k, NULL, 0.0, 32, NULL);
    const wb_qsm_wing_output *a = wb_qsm_output(qr, WB_RIGHT), *b = wb_qsm_output(qb, WB_RIGHT);
    double sF = 0, sM = 0;
    for (int i = 0; i < 32; i++) {
      sF = fmax(sF, fabs(a->Fz[i]));
      sM = fmax(sM, fmax(fabs(a->M_hinge[3 * i]), fabs(a->M_hinge[3 * i + 1])));
    }
    for (int i = 0; i < 32; i++) {
      assert_close(b->Fz[i], a->Fz[i], 2e-4 * sF, 0);
      assert_close(b->M_hinge[3 * i], a->M_hinge[3 * i], 2e-4 * sM, 0);
      assert_close(b->M_hinge[3 * i + 1], a->M_hinge[3 * i + 1], 2e-4 * sM, 0);
    }
    wb_kinematics_destroy(k);
  }
  wb_qsm_destroy(qr);
  wb_qsm_destroy(qb);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}


/* ---- shipped data ------------------------------------------------------------------- */

static void test_hawkmoth_hover_lift(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_insect *ins = NULL;
  if (wb_insect_read("embedded:hawkmoth/insect.ini", &ins, ctx) != WB_OK)
    fail_msg("%s", wb_context_message(ctx));
  wb_kinematics *k = NULL;
  if (wb_kinematics_read(ins->kinematics, &k, ctx) != WB_OK)
    fail_msg("%s", wb_context_message(ctx));
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m = literature_model((wb_model_kind)kind);
    double t0 = now_s();
    wb_qsm *q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, 256, ctx);
    double tc = now_s() - t0;
    assert_non_null(q);
    wb_qsm_summary s[2];
    for (int mode = 0; mode < 2; mode++) {
      assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
      assert_int_equal(wb_qsm_eval(q, k, ins->hinge, 0.0, 256, &s[mode], ctx), WB_OK);
    }
    double weight = ins->body_mass * ins->gravity;
    print_message("hawkmoth hover, %s literature: lift/weight %.3f (blade element %.3f), "
                  "thrust %.3g N, mean power %.4g W (positive %.4g W), inertial %.4g W; "
                  "creation %.1f ms\n",
                  wb_model_kind_name((wb_model_kind)kind), s[0].lift / weight,
                  s[1].lift / weight, s[0].thrust, s[0].power, s[0].power_positive,
                  s[0].inertial_power, 1e3 * tc);
    assert_true(s[0].lift > 0.3 * weight && s[0].lift < 3 * weight);
    assert_true(s[0].power > 0);
    assert_true(s[0].inertial_power > 0);
    assert_close(s[0].side, 0, 1e-12 * weight, 0);
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_kinematics_destroy(k);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
}

/* ---- files -------------------------------------------------------------------------- */

static void expect_model_error(const char *text, wb_status status, int line,
                               const char *needle) {
  wb_context *ctx = wb_context_create(0);
  char *path = wb_write_temp(text, ".ini");
  assert_non_null(path);
  wb_model *m = NULL;
  assert_int_equal(wb_model_read(path, &m, ctx), status);
  assert_null(m);
  char where[300];
  snprintf(where, sizeof where, "%s:%d:", path, line);
  if (!strstr(wb_context_message(ctx), where) || !strstr(wb_context_message(ctx), needle))
    fail_msg("message '%s' lacks '%s' or '%s'", wb_context_message(ctx), where, needle);
  remove(path);
  free(path);
  wb_context_destroy(ctx);
}

static void expect_coef_error(wb_model_kind kind, const char *text, wb_status status, int line,
                              const char *needle) {
  wb_context *ctx = wb_context_create(0);
  char *path = wb_write_temp(text, ".ini");
  assert_non_null(path);
  wb_model *m = wb_model_create(kind, NULL);
  set_beta(m, kind == WB_MODEL_CONVENTIONAL ? "td" : "td_ch_bd", 2.5);
  assert_int_equal(wb_model_set_provenance(m, "note", "before", NULL), WB_OK);
  assert_int_equal(wb_model_read_coefficients(m, path, ctx), status);
  /* unchanged on failure, its provenance strings too */
  assert_close(beta_of(m, kind == WB_MODEL_CONVENTIONAL ? "td" : "td_ch_bd"), 2.5, 0, 0);
  assert_int_equal(wb_model_provenance_count(m), 1);
  assert_string_equal(wb_model_provenance(m, "note"), "before");
  char where[300];
  snprintf(where, sizeof where, "%s:%d:", path, line);
  if (!strstr(wb_context_message(ctx), where) || !strstr(wb_context_message(ctx), needle))
    fail_msg("message '%s' lacks '%s' or '%s'", wb_context_message(ctx), where, needle);
  remove(path);
  free(path);
  wb_model_destroy(m);
  wb_context_destroy(ctx);
}

static void test_model_files(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  /* shipped files */
  wb_model *c = literature_model(WB_MODEL_CONVENTIONAL);
  assert_close(beta_of(c, "tc1"), -2.7020714180306986, 0, 0);
  assert_close(beta_of(c, "rc"), WB_PI / 2, 0, 1e-16);
  assert_non_null(wb_model_provenance(c, "source"));
  wb_model *d = literature_model(WB_MODEL_DATA_DRIVEN);
  assert_close(beta_of(d, "tc_ch_fl2"), beta_of(c, "tc2"), 0, 0);
  assert_close(beta_of(d, "rc_ch_fl"), beta_of(c, "rc"), 0, 0);
  assert_close(beta_of(d, "tc_sp_bd1"), 0, 0, 0);
  for (int t = 0; t < wb_model_term_count(d); t++) assert_true(wb_model_term_enabled(d, t));

  /* model file */
  char *path = wb_write_temp("# test\n[model]\nkind = data_driven\nname = trimmed\n[terms]\n"
                             "tc_sp_bd = off\nrd_sp = 0\nam = on\n",
                             ".ini");
  wb_model *m = NULL;
  assert_int_equal(wb_model_read(path, &m, ctx), WB_OK);
  assert_string_equal(wb_model_name(m), "trimmed");
  assert_false(wb_model_term_enabled(m, wb_model_term_index(m, "tc_sp_bd")));
  assert_false(wb_model_term_enabled(m, wb_model_term_index(m, "rd_sp")));
  assert_true(wb_model_term_enabled(m, wb_model_term_index(m, "am")));
  wb_model_destroy(m);
  remove(path);
  free(path);
  expect_model_error("[model]\nkind = conventional\n[terms]\ntc = on\ntc_ch_bd = off\n",
                     WB_ERR_UNKNOWN_KEY, 5, "tc_ch_bd");
  expect_model_error("[model]\nkind = conventional\n[terms]\ntc = maybe\n", WB_ERR_PARSE, 4,
                     "tc");
  expect_model_error("[model]\nkind = quasi\n", WB_ERR_PARSE, 2, "kind");
  expect_model_error("[model]\nkind = conventional\ncolour = red\n", WB_ERR_UNKNOWN_KEY, 3,
                     "colour");
  /* an unknown section at its header's line, also when it is empty */
  expect_model_error("[model]\nkind = conventional\n[extra]\nx = 1\n", WB_ERR_UNKNOWN_KEY, 3,
                     "unknown section [extra]");
  expect_model_error("[model]\nkind = conventional\n[extra]\n", WB_ERR_UNKNOWN_KEY, 3,
                     "unknown section [extra]");

  /* coefficient files */
  expect_coef_error(WB_MODEL_CONVENTIONAL,
                    "[coefficients]\nmodel = conventional\n[beta]\ntc1 = 1\ntc3 = 2\n",
                    WB_ERR_UNKNOWN_KEY, 5, "tc3");
  expect_coef_error(WB_MODEL_CONVENTIONAL,
                    "[coefficients]\nmodel = conventional\n[beta]\ntd = 1..5\n", WB_ERR_PARSE, 4,
                    "td");
  expect_coef_error(WB_MODEL_CONVENTIONAL,
                    "[coefficients]\nmodel = conventional\n[gamma]\ntc1 = 0\nam3 = 1\n",
                    WB_ERR_UNKNOWN_KEY, 5, "am3");
  expect_coef_error(WB_MODEL_CONVENTIONAL,
                    "[coefficients]\nsource = x\nmodel = data_driven\n[beta]\ntd = 1\n",
                    WB_ERR_DOMAIN, 3, "model");
  expect_coef_error(WB_MODEL_DATA_DRIVEN,
                    "[coefficients]\nmodel = data_driven\n[beta]\ntd_ch_bd = 1\ntd = 3\n",
                    WB_ERR_UNKNOWN_KEY, 5, "td");
  expect_coef_error(WB_MODEL_DATA_DRIVEN,
                    "[coefficients]\nmodel = data_driven\nauthor = me\n", WB_ERR_UNKNOWN_KEY, 3,
                    "author");
  expect_coef_error(WB_MODEL_DATA_DRIVEN,
                    "[coefficients]\nmodel = data_driven\n[beta]\nam_rot = nan\n",
                    WB_ERR_NONFINITE, 4, "am_rot");

  /* round trip */
  wb_context *r = wb_context_create(3);
  wb_model *a = random_full_model(r, WB_MODEL_DATA_DRIVEN, 1);
  assert_int_equal(wb_model_set_provenance(a, "fitted", "test round trip", ctx), WB_OK);
  assert_int_equal(wb_model_set_provenance(a, "colour", "red", ctx), WB_ERR_UNKNOWN_KEY);
  /* values with the characters INI files treat specially read back; values
   * that would not are refused */
  static const char *const keys[] = {"source", "data", "date", "lambda", "cost", "rmse",
                                     "nrmse", "method", "insect", "wing", "note"};
  char value[11][256];
  for (int i = 0; i < 11; i++) {
    for (int ch = 0; ch < 255; ch++) value[i][ch] = "a;b#c=d:e[f]g/h (i) "[(ch + i) % 20];
    value[i][0] = 'v';
    value[i][254] = 'w';
    value[i][255] = '\0';
    assert_int_equal(wb_model_set_provenance(a, keys[i], value[i], ctx), WB_OK);
  }
  /* values of any length one line holds: 10,000 characters of the data
   * provenance (many data files), and a note of the longest line the INI
   * reader reads, "note = " + value + "\n" of WB_INI_LINE_MAX characters */
  const size_t long_len = 10000, note_max = WB_INI_LINE_MAX - strlen("note = \n");
  char *long_value = malloc(long_len + 1), *note = malloc(note_max + 2);
  assert_non_null(long_value);
  assert_non_null(note);
  for (size_t ch = 0; ch < long_len; ch++) long_value[ch] = "rec-1.csv (fnv1a64:0f), "[ch % 24];
  long_value[0] = 'v';
  long_value[long_len - 1] = 'w';
  long_value[long_len] = '\0';
  assert_int_equal(wb_model_set_provenance(a, "data", long_value, ctx), WB_OK);
  for (size_t ch = 0; ch <= note_max; ch++) note[ch] = "a;b#c=d:e[f]g/h (i) "[ch % 20];
  note[0] = 'v';
  note[note_max] = 'x';
  note[note_max + 1] = '\0';
  /* one character more than the line holds: WB_ERR_SIZE naming the key */
  assert_int_equal(wb_model_set_provenance(a, "note", note, ctx), WB_ERR_SIZE);
  assert_non_null(strstr(wb_context_message(ctx), "'note'"));
  assert_string_equal(wb_model_provenance(a, "note"), value[10]);
  note[note_max - 1] = 'w';
  note[note_max] = '\0';
  assert_int_equal(wb_model_set_provenance(a, "note", note, ctx), WB_OK);
  assert_int_equal(wb_model_set_provenance(a, "note", "two\nlines", ctx), WB_ERR_DOMAIN);
  assert_string_equal(wb_model_provenance(a, "note"), note);
  /* all provenance together stays within a coefficient file
   * (WB_INI_FILE_MAX_BYTES, 4 MiB): with the note, two more lines of 1 MiB
   * fit, a third does not */
  {
    wb_model *big = wb_model_copy(a);
    const size_t mib = WB_INI_LINE_MAX - 16;
    char *line = malloc(mib + 1);
    assert_non_null(big);
    assert_non_null(line);
    memset(line, 'm', mib);
    line[mib] = '\0';
    assert_int_equal(wb_model_set_provenance(big, "source", line, ctx), WB_OK);
    assert_int_equal(wb_model_set_provenance(big, "method", line, ctx), WB_OK);
    assert_int_equal(wb_model_set_provenance(big, "insect", line, ctx), WB_ERR_SIZE);
    assert_non_null(strstr(wb_context_message(ctx), "'insect'"));
    assert_string_equal(wb_model_provenance(big, "insect"), value[8]);
    /* replacing a value counts the new one only */
    assert_int_equal(wb_model_set_provenance(big, "method", line, ctx), WB_OK);
    free(line);
    wb_model_destroy(big);
  }
  assert_int_equal(wb_model_set_provenance(a, "note", " lead", ctx), WB_ERR_DOMAIN);
  assert_int_equal(wb_model_set_provenance(a, "note", "trail ", ctx), WB_ERR_DOMAIN);
  assert_int_equal(wb_model_set_provenance(a, "note", "a ;comment", ctx), WB_ERR_DOMAIN);
  assert_string_equal(wb_model_provenance(a, "note"), note);
  /* a copy is deep: it outlives the original with its provenance */
  wb_model *copy = wb_model_copy(a);
  assert_non_null(copy);
  char *out = wb_write_temp("", ".ini");
  assert_int_equal(wb_model_write_coefficients(a, out, ctx), WB_OK);
  wb_model *b = wb_model_create(WB_MODEL_DATA_DRIVEN, NULL);
  if (wb_model_read_coefficients(b, out, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  for (int j = 0; j < wb_model_beta_count(a); j++)
    assert_close(wb_model_beta(b)[j], wb_model_beta(a)[j], 0, 0);
  for (int j = 0; j < wb_model_gamma_count(a); j++)
    assert_close(wb_model_gamma(b)[j], wb_model_gamma(a)[j], 0, 0);
  assert_string_equal(wb_model_provenance(b, "fitted"), "test round trip");
  for (int i = 0; i < 11; i++)
    assert_string_equal(wb_model_provenance(b, keys[i]),
                        i == 1 ? long_value : i == 10 ? note : value[i]);
  assert_int_equal(wb_model_provenance_count(b), wb_model_provenance_count(a));
  wb_model_destroy(a);
  assert_int_equal(wb_model_provenance_count(copy), wb_model_provenance_count(b));
  for (int i = 0; i < wb_model_provenance_count(copy); i++) {
    const char *key = wb_model_provenance_key(copy, i);
    assert_non_null(wb_model_provenance(b, key));
    assert_string_equal(wb_model_provenance(copy, key), wb_model_provenance(b, key));
  }
  /* the copy's entries are its own: changing them leaves b's */
  assert_int_equal(wb_model_set_provenance(copy, "data", "changed", ctx), WB_OK);
  assert_int_equal(wb_model_set_provenance(copy, "note", NULL, ctx), WB_OK);
  assert_string_equal(wb_model_provenance(b, "data"), long_value);
  assert_string_equal(wb_model_provenance(b, "note"), note);
  assert_null(wb_model_provenance(copy, "note"));
  /* reading into a model with provenance replaces it (the old strings freed) */
  assert_int_equal(wb_model_write_coefficients(copy, out, ctx), WB_OK);
  if (wb_model_read_coefficients(b, out, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  assert_string_equal(wb_model_provenance(b, "data"), "changed");
  assert_null(wb_model_provenance(b, "note"));
  assert_int_equal(wb_model_provenance_count(b), wb_model_provenance_count(copy));
  remove(out);
  free(out);
  free(long_value);
  free(note);
  wb_model_destroy(copy);
  wb_model_destroy(b);
  wb_context_destroy(r);
  assert_int_equal(wb_model_read("embedded:models/none.ini", &m, ctx) < 0, 1);
  wb_model_destroy(c);
  wb_model_destroy(d);
  wb_context_destroy(ctx);
}

/* Standard errors in coefficient files ([beta_sigma], [gamma_sigma]):
 * written for the known ones only, read back, forgotten when the values
 * change, rejected when negative, non-numeric or of an unknown name. */
static void test_coefficient_sigma(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_model *a = literature_model(WB_MODEL_CONVENTIONAL);
  const int nb = wb_model_beta_count(a), ng = wb_model_gamma_count(a);
  for (int j = 0; j < nb; j++) assert_true(isnan(wb_model_beta_sigma(a)[j]));
  double bs[64], gs[64];
  for (int j = 0; j < nb; j++) bs[j] = j == 0 ? NAN : 0.01 * j;
  for (int j = 0; j < ng; j++) gs[j] = j < 2 ? 1e-3 * (j + 1) : NAN;
  bs[1] = -1.0;
  assert_int_equal(wb_model_set_sigma(a, bs, gs, ctx), WB_ERR_DOMAIN);
  bs[1] = 0.01;
  assert_int_equal(wb_model_set_sigma(a, bs, gs, ctx), WB_OK);
  char *out = wb_write_temp("", ".ini");
  assert_non_null(out);
  assert_int_equal(wb_model_write_coefficients(a, out, ctx), WB_OK);
  wb_model *b = wb_model_create(WB_MODEL_CONVENTIONAL, NULL);
  if (wb_model_read_coefficients(b, out, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  for (int j = 0; j < nb; j++) {
    assert_close(wb_model_beta(b)[j], wb_model_beta(a)[j], 0, 0);
    if (j == 0) assert_true(isnan(wb_model_beta_sigma(b)[j])); /* not written */
    else assert_close(wb_model_beta_sigma(b)[j], bs[j], 0, 1e-6);
  }
  for (int j = 0; j < ng; j++)
    if (j < 2) assert_close(wb_model_gamma_sigma(b)[j], gs[j], 0, 1e-6);
    else assert_true(isnan(wb_model_gamma_sigma(b)[j]));
  /* the file names each value beside its standard error section */
  FILE *f = fopen(out, "r");
  char text[4096];
  size_t len = fread(text, 1, sizeof text - 1, f);
  fclose(f);
  text[len] = '\0';
  assert_non_null(strstr(text, "[beta_sigma]\ntc1 = 0.01\n"));
  assert_non_null(strstr(text, "[gamma_sigma]\ntc1 = 0.001\ntc2 = 0.002\n"));
  /* new values forget the old standard errors; no section is written */
  assert_int_equal(wb_model_set_beta(b, wb_model_beta(a), ctx), WB_OK);
  for (int j = 0; j < ng; j++) assert_true(isnan(wb_model_gamma_sigma(b)[j]));
  assert_int_equal(wb_model_write_coefficients(b, out, ctx), WB_OK);
  f = fopen(out, "r");
  len = fread(text, 1, sizeof text - 1, f);
  fclose(f);
  text[len] = '\0';
  assert_null(strstr(text, "sigma"));
  /* a file without sigma sections reads as "not known" */
  assert_int_equal(wb_model_set_sigma(b, bs, gs, ctx), WB_OK);
  assert_int_equal(wb_model_read_coefficients(b, out, ctx), WB_OK);
  assert_true(isnan(wb_model_beta_sigma(b)[1]));
  remove(out);
  free(out);
  wb_model_destroy(a);
  wb_model_destroy(b);
  expect_coef_error(WB_MODEL_CONVENTIONAL,
                    "[coefficients]\nmodel = conventional\n[beta]\ntd = 1\n[beta_sigma]\ntd = -0.1\n",
                    WB_ERR_DOMAIN, 6, "td");
  expect_coef_error(WB_MODEL_CONVENTIONAL,
                    "[coefficients]\nmodel = conventional\n[gamma_sigma]\ntd1 = 0.1\ntd9 = 1\n",
                    WB_ERR_UNKNOWN_KEY, 5, "td9");
  expect_coef_error(WB_MODEL_CONVENTIONAL,
                    "[coefficients]\nmodel = conventional\n[beta_sigma]\nrc = +-0.2\n",
                    WB_ERR_PARSE, 4, "rc");
  expect_coef_error(WB_MODEL_CONVENTIONAL,
                    "[coefficients]\nmodel = conventional\n[beta_sigma]\nrc = nan\n",
                    WB_ERR_NONFINITE, 4, "rc");
  wb_context_destroy(ctx);
}

static void test_eval_arguments(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_wing *w = test_wing();
  wb_model *m = wb_model_create(WB_MODEL_CONVENTIONAL, NULL);
  assert_null(wb_qsm_create(m, w, -1.0, NU, 8, ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_DOMAIN);
  assert_null(wb_qsm_create(m, w, RHO, NU, 0, ctx));
  assert_null(wb_qsm_create(NULL, w, RHO, NU, 8, ctx));
  wb_qsm *q = make_qsm(m, w, 8);
  assert_int_equal(wb_qsm_features(q, WB_RIGHT, NULL, NULL, NULL), WB_ERR_UNSUPPORTED);
  double J[8 * 21];
  assert_int_equal(wb_qsm_jacobian(q, WB_RIGHT, J, ctx), WB_ERR_UNSUPPORTED);
  wb_kinematics *k = wb_kinematics_create(10.0, NULL);
  assert_int_equal(wb_qsm_eval(q, k, NULL, 0.0, 9, NULL, ctx), WB_ERR_SIZE);
  assert_int_equal(wb_qsm_eval(q, NULL, NULL, 0.0, 8, NULL, ctx), WB_ERR_NULL);
  assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)7, ctx), WB_ERR_DOMAIN);
  assert_int_equal(wb_qsm_eval(q, k, NULL, 0.0, 5, NULL, ctx), WB_OK);
  const double *phi;
  int steps;
  assert_int_equal(wb_qsm_features(q, WB_LEFT, &phi, NULL, &steps), WB_OK);
  assert_int_equal(steps, 5);
  wb_kinematics_destroy(k);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(ctx);
}

/* ---- kinematic-parameter derivatives --------------------------------------------- */

/* A random waveform of family fam for angle a (ranges in rad). */
static wb_waveform *random_waveform(wb_context *r, wb_waveform_family fam, wb_wing_angle a) {
  const int size = fam == WB_WAVEFORM_FOURIER ? 2 : fam == WB_WAVEFORM_SPLINE ? 6 : 0;
  wb_waveform *w = wb_waveform_create(fam, size, NULL);
  assert_non_null(w);
  if (fam == WB_WAVEFORM_PAPER_ELEVATION)
    assert_int_equal(wb_waveform_set_mode(w, (int)(wb_rand_u64(r) % 3) - 1, NULL), WB_OK);
  if (fam == WB_WAVEFORM_BW_ELEVATION)
    assert_int_equal(wb_waveform_set_mode(w, 1 + (int)(wb_rand_u64(r) % 2), NULL), WB_OK);
  const double amp[3][2] = {{0.6, 1.2}, {0.05, 0.3}, {0.6, 1.3}};
  for (int j = 0; j < wb_waveform_param_count(w); j++) {
    const char *n = wb_waveform_param_name(w, j);
    double v;
    if (!strcmp(n, "offset"))
      v = wb_uniform(r, -0.2, 0.2);
    else if (!strcmp(n, "amplitude"))
      v = wb_uniform(r, amp[a][0], amp[a][1]);
    else if (!strcmp(n, "phase"))
      v = wb_uniform(r, -WB_PI, WB_PI);
    else if (!strcmp(n, "shape"))
      /* stay away from θ_fea's kink at φ = 0.9 (waveform.h) */
      v = fam == WB_WAVEFORM_BW_PITCH ? wb_uniform(r, 0.5, 3.0)
          : fam == WB_WAVEFORM_PAPER_FEATHERING ? (wb_rand_u64(r) % 2 ? wb_uniform(r, 0.1, 0.8)
                                                                      : wb_uniform(r, 0.93, 0.99))
                                                : wb_uniform(r, 0.1, 0.9);
    else if (n[0] == 'y')
      v = wb_uniform(r, -0.8, 0.8) * amp[a][1];
    else
      v = wb_uniform(r, -0.3, 0.3) * amp[a][1];
    if (wb_waveform_set_param(w, j, v, NULL) != WB_OK) fail_msg("waveform %s = %g", n, v);
  }
  return w;
}

/* A random body signal: constant, slow sinusoid or table on [−1, 1] s. */
static wb_signal *random_signal(wb_context *r, double mean, double spread, double f) {
  switch (wb_rand_u64(r) % 3) {
  case 0: return wb_signal_create_constant(mean + wb_uniform(r, -spread, spread), NULL);
  case 1: {
    const double lo[4] = {-spread, 0, 8, 0}, hi[4] = {spread, spread, 16, WB_TWO_PI};
    double x[4]; /* mean offset, amplitude, period in beats, phase */
    wb_uniform_fill(r, 4, lo, hi, x);
    return wb_signal_create_sinusoid(mean + x[0], x[1], f / x[2], x[3], NULL);
  }
  default: {
    double t[6], y[6];
    for (int i = 0; i < 6; i++) {
      t[i] = -1.0 + 0.4 * i + wb_uniform(r, -0.05, 0.05);
      y[i] = mean + wb_uniform(r, -spread, spread);
    }
    return wb_signal_create_table(6, t, y, NULL);
  }
  }
}

/* Random kinematics over every waveform family, optionally asymmetric, with
 * body motion (body = 0: hover, constant body, so the Wagner states are a
 * table shift; 1: forward, lateral and vertical speed, tilted and turning
 * body). */
static wb_kinematics *random_kinematics_all(wb_context *r, int asymmetric, int body) {
  const double f = wb_uniform(r, 20, 40);
  wb_kinematics *k = wb_kinematics_create(f, NULL);
  assert_non_null(k);
  if (asymmetric) assert_int_equal(wb_kinematics_set_symmetric(k, 0, NULL), WB_OK);
  static const wb_waveform_family fams[3][4] = {
      {WB_WAVEFORM_PAPER_POSITIONAL, WB_WAVEFORM_BW_STROKE, WB_WAVEFORM_FOURIER,
       WB_WAVEFORM_SPLINE},
      {WB_WAVEFORM_PAPER_ELEVATION, WB_WAVEFORM_BW_ELEVATION, WB_WAVEFORM_CONSTANT,
       WB_WAVEFORM_FOURIER},
      {WB_WAVEFORM_PAPER_FEATHERING, WB_WAVEFORM_BW_PITCH, WB_WAVEFORM_SPLINE,
       WB_WAVEFORM_FOURIER}};
  for (int side = 0; side < (asymmetric ? 2 : 1); side++)
    for (int a = 0; a < 3; a++) {
      wb_waveform *w = random_waveform(r, fams[a][wb_rand_u64(r) % 4], (wb_wing_angle)a);
      assert_int_equal(wb_kinematics_set_angle(k, (wb_side)side, (wb_wing_angle)a, w, NULL), WB_OK);
      wb_waveform_destroy(w);
    }
  if (!body) {
    set_body_constant(k, WB_BODY_STROKE_PLANE, wb_uniform(r, 0, 0.8));
    return k;
  }
  set_body_signal(k, WB_BODY_FORWARD, random_signal(r, 2.0, 1.5, f));
  set_body_signal(k, WB_BODY_LATERAL, random_signal(r, 0.0, 0.8, f));
  set_body_signal(k, WB_BODY_VERTICAL, random_signal(r, 0.0, 0.5, f));
  set_body_signal(k, WB_BODY_STROKE_PLANE, random_signal(r, 0.4, 0.3, f));
  set_body_signal(k, WB_BODY_ROLL, random_signal(r, 0.0, 0.2, f));
  set_body_signal(k, WB_BODY_PITCH, random_signal(r, 0.2, 0.2, f));
  set_body_signal(k, WB_BODY_YAW, random_signal(r, 0.0, 0.3, f));
  return k;
}

/* The left wing's angle a set to the right wing's waveform (equal wings). */
static void left_angle_as_right(wb_kinematics *k, wb_wing_angle a) {
  assert_int_equal(wb_kinematics_set_angle(k, WB_LEFT, a, wb_kinematics_angle(k, WB_RIGHT, a), NULL),
                   WB_OK);
}

/* Mirror-symmetric flight (symmetric wing kinematics, body motion in the
 * x-z plane) evaluates the right wing and copies it (qsm_eval.c): every
 * output, per step and per wingbeat, and every derivative along directions
 * that keep the symmetry, against the same flight given as asymmetric
 * kinematics with equal wings (both wings evaluated). The derivative with
 * respect to a shared waveform parameter is the sum of those with respect
 * to its right and left copies. Also against central differences. */
static int mirror_breaking_param(const wb_kinematics *k, int j) {
  char name[128];
  assert_non_null(wb_kinematics_param_name(k, j, name, sizeof name));
  return strncmp(name, "body.lateral.", 13) == 0 || strncmp(name, "body.roll.", 10) == 0 ||
         strncmp(name, "body.yaw.", 9) == 0;
}

/* Column of direction c's left copy among the asymmetric directions
 * (the right copies first, then the left ones in order), −1 if none. */
static int left_column(const int *selL, int ns, int c) {
  if (selL[c] < 0) return -1;
  int lc = ns;
  for (int c2 = 0; c2 < c; c2++) lc += selL[c2] >= 0;
  return lc;
}

/* A mirrored left wing reads the right wing's arrays (outputs, states),
 * its global force its own: equal to the bit there, and after it an
 * evaluation of both wings has each wing's own again (the right one's
 * unchanged by the left's), equal to a fresh evaluator's, and the next
 * mirrored one the right's once more. */
static void test_mirror_shares_right(void **state) {
  (void)state;
  wb_context *r = wb_context_create(31);
  wb_context *ctx = wb_context_create(0);
  wb_wing *w = test_wing();
  enum { STEPS = 24 };
  wb_model *m = random_full_model(r, WB_MODEL_DATA_DRIVEN, 1);
  wb_qsm *q = make_qsm(m, w, STEPS), *fresh = make_qsm(m, w, STEPS);
  const int nt = wb_model_term_count(m);
  wb_kinematics *k = random_kinematics(r, 30.0, 0);
  wb_kinematics *ka = wb_kinematics_copy(k);
  assert_non_null(ka);
  assert_int_equal(wb_kinematics_set_symmetric(ka, 0, NULL), WB_OK);
  set_body_signal(ka, WB_BODY_LATERAL, random_signal(r, 0.5, 0.3, 30.0));
  double hinge[3];
  random_hinge(r, hinge);
  for (int round = 0; round < 2; round++) {
    assert_int_equal(wb_qsm_eval(q, k, hinge, 0.0, STEPS, NULL, ctx), WB_OK);
    const wb_qsm_wing_output *R = wb_qsm_output(q, WB_RIGHT), *L = wb_qsm_output(q, WB_LEFT);
    const wb_wing_state_table *TR = wb_qsm_state_table(q, WB_RIGHT),
                              *TL = wb_qsm_state_table(q, WB_LEFT);
    assert_memory_equal(L->Fz, R->Fz, sizeof(double) * STEPS);
    assert_memory_equal(L->M_hinge, R->M_hinge, sizeof(double) * 3 * STEPS);
    assert_memory_equal(L->power, R->power, sizeof(double) * STEPS);
    assert_memory_equal(L->term, R->term, sizeof(double) * (size_t)nt * STEPS);
    for (int i = 0; i < 3 * STEPS; i++)
      assert_true(L->F_global[i] == (i % 3 == 1 ? -R->F_global[i] : R->F_global[i]));
    assert_int_equal(wb_wing_state_table_steps(TL), STEPS);
    for (int i = 0; i < STEPS; i++)
      assert_memory_equal(wb_wing_state_table_state(TL, i), wb_wing_state_table_state(TR, i),
                          sizeof(wb_wing_state));
    /* both wings: the same numbers as an evaluator that never mirrored */
    assert_int_equal(wb_qsm_eval(q, ka, hinge, 0.0, STEPS, NULL, ctx), WB_OK);
    assert_int_equal(wb_qsm_eval(fresh, ka, hinge, 0.0, STEPS, NULL, ctx), WB_OK);
    for (int side = 0; side < 2; side++) {
      const wb_qsm_wing_output *a = wb_qsm_output(q, (wb_side)side),
                               *b = wb_qsm_output(fresh, (wb_side)side);
      assert_memory_equal(a->Fz, b->Fz, sizeof(double) * STEPS);
      assert_memory_equal(a->F_global, b->F_global, sizeof(double) * 3 * STEPS);
      assert_memory_equal(a->M_hinge, b->M_hinge, sizeof(double) * 3 * STEPS);
      assert_memory_equal(a->term, b->term, sizeof(double) * (size_t)nt * STEPS);
      const wb_wing_state_table *ta = wb_qsm_state_table(q, (wb_side)side),
                                *tb = wb_qsm_state_table(fresh, (wb_side)side);
      for (int i = 0; i < STEPS; i++)
        assert_memory_equal(wb_wing_state_table_state(ta, i), wb_wing_state_table_state(tb, i),
                            sizeof(wb_wing_state));
    }
    /* the lateral speed makes the wings differ: each has its own arrays */
    assert_false(memcmp(wb_qsm_output(q, WB_LEFT)->Fz, wb_qsm_output(q, WB_RIGHT)->Fz,
                        sizeof(double) * STEPS) == 0);
  }
  wb_kinematics_destroy(ka);
  wb_kinematics_destroy(k);
  wb_qsm_destroy(fresh);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(ctx);
  wb_context_destroy(r);
}

static void test_mirror_copy(void **state) {
  (void)state;
  wb_context *r = wb_context_create(29);
  wb_context *ctx = wb_context_create(0);
  wb_wing *w = test_wing();
  enum { STEPS = 12, NF = WB_QSM_FIGURE_COUNT };
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m = random_full_model(r, (wb_model_kind)kind, 1);
    wb_qsm *q = make_qsm(m, w, STEPS);
    for (int trial = 0; trial < 4; trial++) {
      const double f = wb_uniform(r, 20, 40);
      wb_kinematics *k = random_kinematics(r, f, 0);
      set_body_signal(k, WB_BODY_FORWARD, random_signal(r, 2.0, 1.5, f));
      set_body_signal(k, WB_BODY_VERTICAL, random_signal(r, 0.0, 0.5, f));
      set_body_signal(k, WB_BODY_PITCH, random_signal(r, 0.2, 0.2, f));
      wb_kinematics *ka = wb_kinematics_copy(k);
      assert_non_null(ka);
      assert_int_equal(wb_kinematics_set_symmetric(ka, 0, NULL), WB_OK);
      double hinge[3];
      random_hinge(r, hinge);
      const double t0 = wb_uniform(r, 0, 0.05);
      /* directions: every parameter that keeps the symmetry; in ka its
       * right copy (same name) and, for a waveform, its left copy */
      int sel[64], selR[64], selL[64], ns = 0;
      char name[128];
      for (int j = 0; j < wb_kinematics_param_count(k) && ns < 64; j++) {
        if (mirror_breaking_param(k, j)) continue;
        assert_non_null(wb_kinematics_param_name(k, j, name, sizeof name));
        sel[ns] = j;
        selR[ns] = wb_kinematics_param_index(ka, name);
        assert_true(selR[ns] >= 0);
        selL[ns] = -1;
        if (strncmp(name, "right.", 6) == 0) {
          char left[136];
          snprintf(left, sizeof left, "left.%s", name + 6);
          selL[ns] = wb_kinematics_param_index(ka, left);
          assert_true(selL[ns] >= 0);
        }
        ns++;
      }
      int both[128], nb2 = 0;
      for (int c = 0; c < ns; c++) both[nb2++] = selR[c];
      for (int c = 0; c < ns; c++)
        if (selL[c] >= 0) both[nb2++] = selL[c];
      wb_qsm_summary s1, s2;
      double ds1[NF * 64], ds2[NF * 128];
      /* values: the copy against both wings evaluated */
      static double v1[2][STEPS * 4];
      assert_int_equal(wb_qsm_eval(q, k, hinge, t0, STEPS, &s1, ctx), WB_OK);
      for (int side = 0; side < 2; side++) {
        const wb_qsm_wing_output *o = wb_qsm_output(q, (wb_side)side);
        memcpy(v1[side], o->Fz, sizeof(double) * STEPS);
        memcpy(v1[side] + STEPS, o->F_global, sizeof(double) * 3 * STEPS);
      }
      assert_int_equal(wb_qsm_eval(q, ka, hinge, t0, STEPS, &s2, ctx), WB_OK);
      double scale = 0;
      for (int i = 0; i < STEPS; i++) scale = fmax(scale, fabs(v1[0][i]));
      for (int side = 0; side < 2; side++) {
        const wb_qsm_wing_output *o = wb_qsm_output(q, (wb_side)side);
        for (int i = 0; i < STEPS; i++) assert_close(v1[side][i], o->Fz[i], 1e-13 * scale, 0);
        for (int i = 0; i < 3 * STEPS; i++)
          assert_close(v1[side][STEPS + i], o->F_global[i], 1e-13 * scale, 0);
      }
      for (int fi = 0; fi < NF; fi++)
        assert_close(wb_qsm_summary_figure(&s1, (wb_qsm_figure)fi),
                     wb_qsm_summary_figure(&s2, (wb_qsm_figure)fi), 1e-13 * scale * 0.05, 1e-12);
      /* derivatives */
      assert_int_equal(wb_qsm_eval_derivatives(q, k, hinge, t0, STEPS, sel, ns, &s1, ds1, ctx),
                       WB_OK);
      static double d1[2][STEPS * 4 * 64];
      for (int side = 0; side < 2; side++) {
        const wb_qsm_wing_derivatives *D = wb_qsm_output_derivatives(q, (wb_side)side);
        assert_non_null(D);
        memcpy(d1[side], D->dFz, sizeof(double) * STEPS * (size_t)ns);
        memcpy(d1[side] + STEPS * ns, D->dF_global, sizeof(double) * 3 * STEPS * (size_t)ns);
      }
      assert_int_equal(
          wb_qsm_eval_derivatives(q, ka, hinge, t0, STEPS, both, nb2, &s2, ds2, ctx), WB_OK);
      double dscale = 0;
      for (int e = 0; e < 4 * STEPS * ns; e++) dscale = fmax(dscale, fabs(d1[0][e]));
      for (int side = 0; side < 2; side++) {
        const wb_qsm_wing_derivatives *D = wb_qsm_output_derivatives(q, (wb_side)side);
        for (int i = 0; i < 4 * STEPS; i++) /* F_z, then the 3 global components */
          for (int c = 0; c < ns; c++) {
            const double *a = i < STEPS ? D->dFz + (size_t)i * nb2
                                        : D->dF_global + (size_t)(i - STEPS) * nb2;
            const int lc = left_column(selL, ns, c);
            const double want = a[c] + (lc >= 0 ? a[lc] : 0.0);
            assert_close(d1[side][(size_t)i * ns + c], want, 1e-12 * dscale, 0);
          }
      }
      for (int fi = 0; fi < NF; fi++)
        for (int c = 0; c < ns; c++) {
          const int lc = left_column(selL, ns, c);
          const double want = ds2[fi * nb2 + c] + (lc >= 0 ? ds2[fi * nb2 + lc] : 0.0);
          assert_close(ds1[fi * ns + c], want, 1e-12 * dscale, 1e-10);
        }
      /* and against central differences, per-term rows included */
      wb_qsm_check_report rep;
      assert_int_equal(
          wb_qsm_check_derivatives(q, k, hinge, t0, STEPS, sel, ns, 1e-7, &rep, ctx), WB_OK);
      assert_true(rep.worst <= 1e-6);
      wb_kinematics_destroy(ka);
      wb_kinematics_destroy(k);
    }
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_wing_destroy(w);
  wb_context_destroy(ctx);
  wb_context_destroy(r);
}

/* Mirror-symmetric flight whose lateral speed, roll and yaw are given as
 * constant 0 signals (its values are the right wing's mirror copy): a
 * derivative along one of those signals' parameters moves the wings apart,
 * so the left wing is evaluated for it (wb_kinematics_mirror_symmetric);
 * those directions and the frequency against central differences. */
static void test_mirror_breaking_directions(void **state) {
  (void)state;
  wb_context *r = wb_context_create(31);
  wb_context *ctx = wb_context_create(0);
  wb_wing *w = test_wing();
  enum { STEPS = 12 };
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m = random_full_model(r, (wb_model_kind)kind, 1);
    wb_qsm *q = make_qsm(m, w, STEPS);
    const double f = wb_uniform(r, 20, 40);
    wb_kinematics *k = random_kinematics(r, f, 0);
    set_body_signal(k, WB_BODY_FORWARD, random_signal(r, 2.0, 1.5, f));
    set_body_constant(k, WB_BODY_LATERAL, 0.0);
    set_body_constant(k, WB_BODY_ROLL, 0.0);
    set_body_constant(k, WB_BODY_YAW, 0.0);
    int sel[4] = {wb_kinematics_param_index(k, "frequency")}, ns = 1;
    for (int j = 0; j < wb_kinematics_param_count(k); j++)
      if (mirror_breaking_param(k, j)) {
        assert_true(ns < 4);
        sel[ns++] = j;
      }
    assert_int_equal(ns, 4);
    assert_true(sel[0] >= 0);
    double hinge[3];
    random_hinge(r, hinge);
    const double t0 = wb_uniform(r, 0, 0.05);
    wb_qsm_check_report rep;
    assert_int_equal(wb_qsm_check_derivatives(q, k, hinge, t0, STEPS, sel, ns, 1e-7, &rep, ctx),
                     WB_OK);
    if (getenv("WB_TEST_VERBOSE")) wb_qsm_check_print(&rep, stdout);
    assert_true(rep.worst <= 1e-6);
    wb_kinematics_destroy(k);
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_wing_destroy(w);
  wb_context_destroy(ctx);
  wb_context_destroy(r);
}

/* The straight-line feature kernels (every term of a shipped list on)
 * against the per-term dispatch (one term off): each other term's part of
 * F_z and each other feature φ agree to the last bit, the term switched off
 * gives 0; a random tilted, turning, asymmetric flight with Reynolds
 * factors, 12 steps (Wagner states evaluated separately). */
static void test_kernel_matches_dispatch(void **state) {
  (void)state;
  enum { STEPS = 12 };
  wb_context *r = wb_context_create(61);
  wb_wing *w = test_wing();
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m = random_full_model(r, (wb_model_kind)kind, 1);
    wb_qsm *q = make_qsm(m, w, STEPS);
    wb_model *qm = wb_qsm_model(q);
    const int nt = wb_model_term_count(qm), nb = wb_model_beta_count(qm);
    qsm_plan pl;
    wb_qsm_plan_init(q, &pl);
    assert_int_equal(pl.kernel, kind ? QSM_KERNEL_DATA_DRIVEN : QSM_KERNEL_CONVENTIONAL);
    wb_kinematics *k = random_kinematics_all(r, 1, 1);
    const double hinge[3] = {0.0012, 0.0031, -0.0007};
    eval_ok(q, k, hinge, 0.013, STEPS, NULL);
    double *full = malloc(sizeof(double) * 2 * STEPS * (size_t)(nt + nb));
    assert_non_null(full);
    for (int side = 0; side < 2; side++) {
      const double *phi;
      assert_int_equal(wb_qsm_features(q, (wb_side)side, &phi, NULL, NULL), WB_OK);
      double *dst = full + (size_t)side * STEPS * (nt + nb);
      memcpy(dst, wb_qsm_output(q, (wb_side)side)->term, sizeof(double) * STEPS * nt);
      memcpy(dst + STEPS * nt, phi, sizeof(double) * STEPS * nb);
    }
    for (int off = 0; off < nt; off++) {
      assert_int_equal(wb_model_set_term_enabled(qm, off, 0, NULL), WB_OK);
      wb_qsm_plan_init(q, &pl);
      assert_int_equal(pl.kernel, QSM_KERNEL_NONE);
      eval_ok(q, k, hinge, 0.013, STEPS, NULL);
      for (int side = 0; side < 2; side++) {
        const double *phi, *ref = full + (size_t)side * STEPS * (nt + nb);
        const double *term = wb_qsm_output(q, (wb_side)side)->term;
        assert_int_equal(wb_qsm_features(q, (wb_side)side, &phi, NULL, NULL), WB_OK);
        for (int i = 0; i < STEPS; i++) {
          for (int t = 0; t < nt; t++) {
            const double want = t == off ? 0.0 : ref[i * nt + t];
            if (term[i * nt + t] != want)
              fail_msg("%s, %s off: step %d term %s %.17g != %.17g", wb_model_kind_name(kind),
                       wb_model_term_name(qm, off), i, wb_model_term_name(qm, t),
                       term[i * nt + t], want);
          }
          int n0, j0 = wb_model_term_beta(qm, off, &n0);
          for (int j = 0; j < nb; j++) {
            const double want = j >= j0 && j < j0 + n0 ? 0.0 : ref[STEPS * nt + i * nb + j];
            if (phi[i * nb + j] != want)
              fail_msg("%s, %s off: step %d feature %d %.17g != %.17g", wb_model_kind_name(kind),
                       wb_model_term_name(qm, off), i, j, phi[i * nb + j], want);
          }
        }
      }
      assert_int_equal(wb_model_set_term_enabled(qm, off, 1, NULL), WB_OK);
    }
    free(full);
    wb_kinematics_destroy(k);
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* F_z, M_x, M_y and the term parts of the β sums over the terms with a β ≠
 * 0 (the plan's live terms) against f_Re (0 + Σ β φ) summed over every term
 * in model order (Eq. new_QSM as written), bit for bit: random terms with
 * all their β 0 (or −0), random Reynolds factors (some groups with γ = 0,
 * which the plan leaves at 1), both models, mirrored and two-wing tables. */
static void test_zero_beta_sums(void **state) {
  (void)state;
  enum { STEPS = 14 };
  wb_context *r = wb_context_create(67);
  wb_wing *w = test_wing();
  for (int trial = 0; trial < 8; trial++) {
    wb_model *m = random_full_model(r, (wb_model_kind)(trial % 2), 1);
    const int nt = wb_model_term_count(m), nb = wb_model_beta_count(m);
    double b[QSM_MAX_BETA];
    int zero[QSM_MAX_TERMS], nz = 0;
    memcpy(b, wb_model_beta(m), sizeof(double) * (size_t)nb);
    for (int t = 0; t < nt; t++) {
      int n, j0 = wb_model_term_beta(m, t, &n);
      zero[t] = wb_uniform(r, 0, 1) < 0.6;
      for (int j = 0; zero[t] && j < n; j++) b[j0 + j] = j % 2 ? -0.0 : 0.0;
      nz += zero[t];
    }
    assert_int_equal(wb_model_set_beta(m, b, NULL), WB_OK);
    /* random groups with γ1 = γ2 = 0: the factor is 1 without evaluating it */
    double gam[QSM_MAX_GAMMA];
    int fixed[QSM_MAX_GROUPS], nfixed = 0;
    const int ngr = wb_model_gamma_count(m) / 2;
    memcpy(gam, wb_model_gamma(m), sizeof(double) * (size_t)(2 * ngr));
    for (int gr = 0; gr < ngr; gr++) {
      fixed[gr] = wb_uniform(r, 0, 1) < 0.5;
      if (fixed[gr]) gam[2 * gr] = gam[2 * gr + 1] = 0.0;
      nfixed += fixed[gr];
    }
    assert_int_equal(wb_model_set_gamma(m, gam, NULL), WB_OK);
    wb_qsm *q = make_qsm(m, w, STEPS);
    const wb_model *md = wb_qsm_model_const(q);
    qsm_plan pl;
    wb_qsm_plan_init(q, &pl);
    assert_int_equal(pl.nfg_live, ngr - nfixed);
    for (int k = 0; k < pl.nfg_live; k++) assert_false(fixed[pl.fg_live[k]]);
    int nzf = 0; /* of those, the terms with a varying factor */
    for (int t = 0; t < nt; t++)
      nzf += zero[t] && md->terms[t].group >= 0 && !fixed[md->terms[t].group];
    assert_int_equal(pl.nterm, nt);
    assert_int_equal(pl.ndead, nzf);
    assert_int_equal(pl.nlive, nt - nz);
    for (int k = 0; k < pl.ndead; k++) assert_true(zero[pl.dead[k].t]);
    for (int k = 0; k < pl.nlive; k++) {
      assert_false(zero[pl.live[k].t]);
      if (k) assert_true(pl.live[k].t > pl.live[k - 1].t);
    }
    wb_kinematics *k = random_kinematics_all(r, trial / 2 % 2, trial / 4);
    const double hinge[3] = {0.0011, 0.0029, -0.0004};
    eval_ok(q, k, hinge, 0.007, STEPS, NULL);
    assert_int_equal(q->table.wing[WB_RIGHT].mirrored, trial / 2 % 2 == 0 && trial / 4 == 0);
    const int ng = md->group_count;
    for (int side = 0; side < 2; side++) {
      const qsm_wing_buf *o = &q->wing_buf[side];
      for (int i = 0; i < STEPS; i++) {
        const double *phi[3] = {o->phi + i * nb, o->phi_mx + i * nb, o->phi_my + i * nb};
        const double *re = o->re + i * ng;
        double sum[3] = {0.0, 0.0, 0.0};
        for (int t = 0; t < nt; t++) {
          const int g = md->terms[t].group;
          const double f = g < 0 ? 1.0
                                 : qsm_factor_eval(md->groups[g].factor, md->gamma[2 * g],
                                                   md->gamma[2 * g + 1], re[g], NULL);
          int n, j0 = wb_model_term_beta(md, t, &n);
          for (int c = 0; c < 3; c++) {
            double st = 0.0;
            for (int j = j0; j < j0 + n; j++) st += md->beta[j] * phi[c][j];
            sum[c] += f * st;
            if (c == 0 && memcmp(&o->term[i * nt + t], &(double){f * st}, sizeof st))
              fail_msg("trial %d side %d step %d term %s: %.17g != %.17g", trial, side, i,
                       wb_model_term_name(md, t), o->term[i * nt + t], f * st);
          }
        }
        const double got[3] = {o->Fz[i], o->M[3 * i], o->M[3 * i + 1]};
        for (int c = 0; c < 3; c++)
          if (memcmp(&got[c], &sum[c], sizeof sum[c]))
            fail_msg("trial %d side %d step %d output %d: %.17g != %.17g", trial, side, i, c,
                     got[c], sum[c]);
      }
    }
    wb_kinematics_destroy(k);
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* The t_eq states' reduced wing state (ω, v_b only) against the full one,
 * bit for bit, for random poses of a body at rest and of a tilted, turning
 * body with an off-centre pivot, both wings; non-finite input fails. */
static void test_state_rates(void **state) {
  (void)state;
  wb_context *r = wb_context_create(83);
  for (int trial = 0; trial < 200; trial++) {
    double pose[WB_POSE_N], h[3];
    h[0] = wb_uniform(r, -0.003, 0.003);
    h[1] = wb_uniform(r, 0.001, 0.005);
    h[2] = 0.001;
    for (int i = 0; i < WB_POSE_N; i++) pose[i] = wb_uniform(r, -2.0, 2.0);
    if (trial % 2)
      for (int i = WB_POSE_ROLL; i < WB_POSE_YAW + 3; i++) pose[i] = 0.0;
    for (int side = 0; side < 2; side++) {
      wb_wing_state full, rates;
      assert_int_equal(wb_wing_state_compute(pose, (wb_side)side, h, &full), WB_OK);
      assert_int_equal(wb_wing_state_rates(pose, (wb_side)side, h, &rates), WB_OK);
      for (int c = 0; c < 3; c++) {
        assert_true(rates.omega[c] == full.omega[c]);
        assert_true(rates.omega_b[c] == full.omega_b[c]);
        assert_true(rates.omega_bw[c] == full.omega_bw[c]);
        assert_true(rates.v_b[c] == full.v_b[c]);
      }
    }
  }
  double pose[WB_POSE_N] = {0};
  pose[WB_POSE_VEL] = NAN;
  wb_wing_state st;
  assert_int_equal(wb_wing_state_rates(pose, WB_RIGHT, NULL, &st), WB_ERR_NONFINITE);
  wb_context_destroy(r);
}

/* A random pose, pivot and nd tangent directions of the pose for the
 * state-tangent tests; some rows zero in every direction (live 0), as for
 * a few selected parameters. */
static void random_pose_tangents(wb_context *r, int nd, double pose[WB_POSE_N], double hinge[3],
                                 double *D, int live[WB_POSE_N]) {
  for (int i = 0; i < WB_POSE_N; i++) pose[i] = wb_uniform(r, -1.5, 1.5) * (i % 3 ? 40 : 1);
  for (int c = 0; c < 3; c++) hinge[c] = wb_uniform(r, -0.004, 0.004);
  for (int i = 0; i < WB_POSE_N; i++) {
    live[i] = wb_rand_u64(r) % 3 != 0;
    for (int j = 0; j < nd; j++) D[i * nd + j] = live[i] ? wb_uniform(r, -1, 1) : 0.0;
  }
}

/* The multi-direction state tangents of qsm_deriv.c against frames.c's
 * dual-number wb_wing_state_tangent, one direction at a time, for random
 * poses of a tilted, turning body with an off-centre pivot, both wings. */
static void test_state_tangents(void **state) {
  (void)state;
  wb_context *r = wb_context_create(41);
  enum { ND = 5 };
  double worst = 0;
  for (int trial = 0; trial < 200; trial++) {
    double pose[WB_POSE_N], D[WB_POSE_N * ND], dir[WB_POSE_N], out[QSM_TS_N * ND];
    double scratch[QSM_CHAIN_SCRATCH * ND], hw[3], hinge[3];
    int live[WB_POSE_N];
    random_pose_tangents(r, ND, pose, hinge, D, live);
    if (trial % 4 == 0) /* a body at rest: the body joints and hinge terms drop out */
      for (int i = WB_POSE_ROLL; i < WB_POSE_YAW + 3; i++) {
        pose[i] = 0.0;
        live[i] = 0;
        for (int j = 0; j < ND; j++) D[i * ND + j] = 0.0;
      }
    const wb_side side = (wb_side)(trial % 2);
    wb_qsm_state_tangents(pose, D, live, ND, side, hinge, scratch, out, hw);
    for (int j = 0; j < ND; j++) {
      for (int i = 0; i < WB_POSE_N; i++) dir[i] = D[i * ND + j];
      wb_wing_state st, ds;
      assert_int_equal(wb_wing_state_tangent(pose, dir, side, hinge, &st, &ds), WB_OK);
      const double *ref[6] = {ds.omega, ds.psi, ds.v_b, ds.a_b, NULL, NULL};
      for (int f = 0; f < 4; f++)
        for (int c = 0; c < 3; c++) {
          double a = out[(3 * f + c) * ND + j], b = ref[f][c];
          double scale = f == 0 ? 50 : f == 1 ? 5000 : f == 2 ? 50 : 5000;
          worst = fmax(worst, fabs(a - b) / fmax(fabs(b), scale * 1e-3));
        }
      /* δ: dR = R [δ]×, so dR = R (δ × ·) column by column */
      for (int col = 0; col < 3; col++) {
        double e[3] = {0, 0, 0}, dxe[3], Rd[3];
        e[col] = 1;
        double dl[3] = {out[(QSM_TS_DELTA + 0) * ND + j], out[(QSM_TS_DELTA + 1) * ND + j],
                        out[(QSM_TS_DELTA + 2) * ND + j]};
        wb_cross3(dl, e, dxe);
        wb_matvec3(st.R, dxe, Rd);
        for (int row = 0; row < 3; row++)
          worst = fmax(worst, fabs(Rd[row] - ds.R[3 * row + col]) / 1e-1);
      }
      /* h_w = R_g,wᵀ R_g,b h and its tangent via v_b = v_g + ω_b × h_w */
    }
  }
  print_message("state tangents (5 directions) vs wb_wing_state_tangent: worst rel. error %.3g\n",
                worst);
  assert_true(worst < 1e-12);
  wb_context_destroy(r);
}

/* wb_kinematics_pose_columns (the derivative path's pose) against
 * wb_kinematics_pose: the same pose and, column by column, the same
 * selected parameter derivatives to the bit, live flags that mark exactly
 * the non-zero rows, and ∂pose/∂t against central differences in t, for
 * random kinematics (every waveform family, asymmetric, moving body) and
 * random parameter subsets. */
static void test_pose_columns(void **state) {
  (void)state;
  wb_context *r = wb_context_create(47);
  double worst = 0;
  for (int trial = 0; trial < 60; trial++) {
    wb_kinematics *k = random_kinematics_all(r, trial % 2, trial % 3 != 0);
    const int np = wb_kinematics_param_count(k);
    int params[64], nd = 1 + (int)(wb_rand_u64(r) % 12);
    for (int j = 0; j < nd; j++) params[j] = (int)(wb_rand_u64(r) % (uint64_t)np);
    if (trial % 4 == 0) params[0] = 0; /* the frequency */
    double *full = malloc(sizeof(double) * WB_POSE_N * (size_t)np);
    double *work = malloc(sizeof(double) * 3 * (size_t)np);
    assert_non_null(full);
    assert_non_null(work);
    for (int e = 0; e < 5; e++) {
      const double t = wb_uniform(r, -0.05, 0.05);
      const wb_side side = (wb_side)(wb_rand_u64(r) % 2);
      double pose[WB_POSE_N], ref[WB_POSE_N], pt[WB_POSE_N], dpose[WB_POSE_N * 12];
      int live[WB_POSE_N];
      wb_kinematics_pose(k, side, t, ref, full);
      wb_kinematics_pose_columns(k, side, t, params, nd, pose, dpose, live, pt, work);
      for (int i = 0; i < WB_POSE_N; i++) {
        assert_true(pose[i] == ref[i]);
        int nz = 0;
        for (int j = 0; j < nd; j++) {
          assert_true(dpose[i * nd + j] == full[i * np + params[j]]);
          nz |= dpose[i * nd + j] != 0.0;
        }
        assert_int_equal(live[i], nz);
      }
      /* ∂pose/∂t: floors at 1e-6 of each row's scale (the angle jets grow
       * with (2πf)^k) */
      const double h = 1e-6;
      double pp[WB_POSE_N], pm[WB_POSE_N];
      wb_kinematics_pose(k, side, t + h, pp, NULL);
      wb_kinematics_pose(k, side, t - h, pm, NULL);
      for (int i = 0; i < WB_POSE_N; i++) {
        const double fd = (pp[i] - pm[i]) / (2 * h);
        const double scale = fmax(fabs(pt[i]), fabs(pose[i]) * wb_kinematics_frequency(k));
        worst = fmax(worst, fabs(pt[i] - fd) / fmax(scale, 1e-3));
      }
    }
    free(work);
    free(full);
    wb_kinematics_destroy(k);
  }
  print_message("pose columns: pose and derivatives exact; d/dt vs central differences %.3g\n",
                worst);
  assert_true(worst < 1e-5);
  wb_context_destroy(r);
}

/* wb_kinematics_pose_sides of both wings against a call of
 * wb_kinematics_pose_columns per wing (test_pose_columns: against
 * wb_kinematics_pose): every wing's pose, selected columns,
 * live flags and ∂pose/∂t the same to the bit, for random kinematics
 * (symmetric, asymmetric with different wings, asymmetric with some left
 * angles equal to the right ones; body at rest or moving) and random
 * parameter subsets (some with the left wing's or the body's parameters),
 * with and without ∂pose/∂t. */
static void test_pose_sides(void **state) {
  (void)state;
  wb_context *r = wb_context_create(53);
  enum { MAXD = 16 };
  int compared = 0;
  for (int trial = 0; trial < 80; trial++) {
    wb_kinematics *k = random_kinematics_all(r, trial % 3 != 0, trial % 4 >= 2);
    if (trial % 3 == 2) /* some left angles equal to the right ones */
      for (int a = 0; a < 3; a++)
        if (a == (trial / 3) % 3 || wb_rand_u64(r) % 2 != 0)
          assert_int_equal(wb_kinematics_set_angle(k, WB_LEFT, (wb_wing_angle)a,
                                                   wb_kinematics_angle(k, WB_RIGHT,
                                                                       (wb_wing_angle)a),
                                                   NULL),
                           WB_OK);
    const unsigned shared = wb_kinematics_shared_angles(k);
    if (trial % 3 == 2) assert_true(shared != 0u);
    const int np = wb_kinematics_param_count(k);
    int params[MAXD], nd = 1 + (int)(wb_rand_u64(r) % MAXD);
    for (int j = 0; j < nd; j++) params[j] = (int)(wb_rand_u64(r) % (uint64_t)np);
    if (trial % 4 == 0) params[0] = 0; /* the frequency */
    double *work = malloc(sizeof(double) * 3 * (size_t)np);
    assert_non_null(work);
    wb_pose_plan plan;
    wb_kinematics_pose_plan(k, params, nd, &plan);
    for (int e = 0; e < 4; e++) {
      const double t = wb_uniform(r, -0.05, 0.05);
      const int with_pt = e % 2;
      double pose[2][WB_POSE_N], dpose[2][WB_POSE_N * MAXD], pt[2][WB_POSE_N];
      int live[2][WB_POSE_N];
      double *pp[2] = {pose[0], pose[1]}, *dp[2] = {dpose[0], dpose[1]};
      double *ptp[2] = {with_pt ? pt[0] : NULL, with_pt ? pt[1] : NULL};
      int *lp[2] = {live[0], live[1]};
      wb_kinematics_pose_sides(k, &plan, t, shared, pp, dp, lp, ptp, work);
      for (int side = 0; side < 2; side++) {
        double p1[WB_POSE_N], d1[WB_POSE_N * MAXD], t1[WB_POSE_N];
        int l1[WB_POSE_N];
        wb_kinematics_pose_columns(k, (wb_side)side, t, params, nd, p1, d1, l1,
                                   with_pt ? t1 : NULL, work);
        assert_memory_equal(pose[side], p1, sizeof p1);
        assert_memory_equal(dpose[side], d1, sizeof(double) * WB_POSE_N * (size_t)nd);
        assert_memory_equal(live[side], l1, sizeof l1);
        if (with_pt) assert_memory_equal(pt[side], t1, sizeof t1);
        compared++;
      }
    }
    free(work);
    wb_kinematics_destroy(k);
  }
  assert_int_equal(compared, 80 * 4 * 2);
  wb_context_destroy(r);
}

/* wb_kinematics_pose_pair against wb_kinematics_pose of each wing, and
 * wb_kinematics_rates_pair against pose_pair: every slot the same to the
 * bit but the wing angles' accelerations, which are 0; for random
 * kinematics (symmetric, asymmetric, some left angles the right ones; body
 * at rest or moving), with the body slots evaluated or copied from a
 * template. */
static void test_pose_pair_rates(void **state) {
  (void)state;
  wb_context *r = wb_context_create(59);
  int compared = 0;
  for (int trial = 0; trial < 60; trial++) {
    wb_kinematics *k = random_kinematics_all(r, trial % 3 != 0, trial % 4 >= 2);
    if (trial % 3 == 2)
      left_angle_as_right(k, (wb_wing_angle)(trial % 3));
    const unsigned shared = wb_kinematics_shared_angles(k);
    double body[WB_POSE_N];
    wb_kinematics_pose(k, WB_RIGHT, 0.0, body, NULL);
    for (int e = 0; e < 4; e++) {
      const double t = wb_uniform(r, -0.05, 0.05);
      /* a template only where the body is at rest (the same at every t) */
      const double *tb = e % 2 && trial % 4 < 2 ? body : NULL;
      double pp[2][WB_POSE_N], rp[2][WB_POSE_N], one[WB_POSE_N];
      wb_kinematics_pose_pair(k, t, shared, tb, pp[0], pp[1]);
      wb_kinematics_rates_pair(k, t, shared, tb, rp[0], rp[1]);
      for (int side = 0; side < 2; side++) {
        wb_kinematics_pose(k, (wb_side)side, t, one, NULL);
        assert_memory_equal(pp[side], one, sizeof one);
        for (int i = 0; i < WB_POSE_N; i++) {
          if (i < WB_POSE_SP && i % 3 == 2)
            assert_true(rp[side][i] == 0.0);
          else
            assert_memory_equal(&rp[side][i], &pp[side][i], sizeof pp[side][i]);
        }
        compared++;
      }
    }
    wb_kinematics_destroy(k);
  }
  assert_int_equal(compared, 60 * 4 * 2);
  wb_context_destroy(r);
}

/* The chain's leading joints at rest (no rate or acceleration nor their
 * tangent rows, cos ≥ +0: a body at rest, a fixed stroke plane) are
 * skipped for ω and ψ; against the full chain, which tangent rows of zeros
 * on the yaw rate and acceleration force: every row equal (those zeros may
 * turn the sign of a zero; the bits of the evaluator's derivatives are
 * golden_hash's). */
static void test_state_tangents_rest(void **state) {
  (void)state;
  wb_context *r = wb_context_create(43);
  enum { ND = 4 };
  for (int trial = 0; trial < 240; trial++) {
    double pose[WB_POSE_N], D[WB_POSE_N * ND], hinge[3];
    int live[WB_POSE_N];
    random_pose_tangents(r, ND, pose, hinge, D, live);
    /* the body at rest; the stroke plane moving (mode 0), fixed (its
     * cosine of either sign, 1), with no rate (2) or no acceleration (3),
     * fixed but with tangents of its rate (4) or acceleration (5); its
     * angle's tangents live or not */
    const int mode = trial % 6;
    for (int i = WB_POSE_SP; i < WB_POSE_YAW + 3; i++) {
      const int body = i >= WB_POSE_ROLL, slot = i % 3;
      if (body || (mode == 2 && slot == 1) || (mode == 3 && slot == 2) || (mode != 0 && mode != 2 && mode != 3 && slot))
        pose[i] = 0.0;
      if (!body && (mode == 0 || slot == 0 || (mode == 4 && slot == 1) || (mode == 5 && slot == 2)))
        continue;
      live[i] = 0;
      for (int j = 0; j < ND; j++) D[i * ND + j] = 0.0;
    }
    if (mode >= 4) live[WB_POSE_SP + mode - 3] = 1;
    if (trial / 6 % 2) pose[WB_POSE_VEL + 1] = 0.0; /* −0 on the left wing */
    const wb_side side = (wb_side)(trial / 12 % 2);
    double got[QSM_TS_N * ND], ref[QSM_TS_N * ND], hw[3], hw_ref[3];
    double scratch[QSM_CHAIN_SCRATCH * ND];
    wb_qsm_state_tangents(pose, D, live, ND, side, hinge, scratch, got, hw);
    live[WB_POSE_YAW + 1] = live[WB_POSE_YAW + 2] = 1; /* zeros: no joint at rest */
    wb_qsm_state_tangents(pose, D, live, ND, side, hinge, scratch, ref, hw_ref);
    for (int i = 0; i < (QSM_TS_HW + 3) * ND; i++) assert_true(got[i] == ref[i]);
    assert_memory_equal(hw, hw_ref, sizeof hw);
  }
  wb_context_destroy(r);
}

/* Both wings of asymmetric flight (different wings, some angles equal, body
 * at rest or moving; steps with and without the t_eq shift): the
 * evaluator's tables, value and derivative builds, against each wing
 * computed alone -- wb_kinematics_pose (value) or wb_kinematics_pose_columns
 * of that wing, the sample-time term of the frequency, wb_wing_state_compute
 * and wb_qsm_state_tangents -- to the bit: poses, states at t and t_eq, and
 * the state tangents with their live masks. */
static void test_two_wing_tables(void **state) {
  (void)state;
  wb_context *r = wb_context_create(59);
  wb_context *ctx = wb_context_create(0);
  wb_wing *w = test_wing();
  enum { MAXD = 12, MAXS = 24 };
  wb_model *m = random_full_model(r, WB_MODEL_DATA_DRIVEN, 1);
  wb_qsm *q = make_qsm(m, w, MAXS);
  int checked = 0;
  for (int trial = 0; trial < 12; trial++) {
    wb_kinematics *k = random_kinematics_all(r, 1, trial % 2);
    if (trial % 3 == 1)
      left_angle_as_right(k, (wb_wing_angle)(trial % 3));
    const int steps = trial % 4 < 2 ? 16 : 12, np = wb_kinematics_param_count(k);
    int params[MAXD], nd = 2 + (int)(wb_rand_u64(r) % (MAXD - 1));
    for (int j = 0; j < nd; j++) params[j] = (int)(wb_rand_u64(r) % (uint64_t)np);
    params[trial % nd] = 0; /* the frequency: the sample times move with it */
    double hinge[3];
    random_hinge(r, hinge);
    const double t0 = wb_uniform(r, 0, 0.02), f = wb_kinematics_frequency(k), T = 1.0 / f;
    double *work = malloc(sizeof(double) * 3 * (size_t)np);
    assert_non_null(work);
    for (int pass = 0; pass < 2; pass++) { /* each table over the last trial's */
      const int deriv = pass == 0;
      if (deriv)
        assert_int_equal(
            wb_qsm_eval_derivatives(q, k, hinge, t0, steps, params, nd, NULL, NULL, ctx), WB_OK);
      else
        assert_int_equal(wb_qsm_eval(q, k, hinge, t0, steps, NULL, ctx), WB_OK);
      for (int side = 0; side < 2; side++) {
        const struct wb_wing_state_table *W = &q->table.wing[side];
        assert_false(W->mirrored);
        for (int i = 0; i < steps; i++) {
          const double t = t0 + i * T / steps;
          for (int e = 0; e < 2; e++) {
            if (e && W->shift) continue;
            const double te = e ? t - 0.125 * T : t;
            double pose[WB_POSE_N], D[WB_POSE_N * MAXD], pt[WB_POSE_N];
            int live[WB_POSE_N];
            if (deriv) {
              wb_kinematics_pose_columns(k, (wb_side)side, te, params, nd, pose, D, live, pt,
                                         work);
            } else {
              wb_kinematics_pose(k, (wb_side)side, te, pose, NULL);
            }
            wb_wing_state st;
            assert_int_equal(wb_wing_state_compute(pose, (wb_side)side, hinge, &st), WB_OK);
            const wb_wing_state *got = e ? &W->state_eq[i] : &W->state[i];
            if (e) { /* the rates at t_eq */
              assert_memory_equal(got->omega, st.omega, sizeof st.omega);
              assert_memory_equal(got->v_b, st.v_b, sizeof st.v_b);
            } else {
              assert_memory_equal(W->pose + (size_t)WB_POSE_N * i, pose, sizeof pose);
              assert_memory_equal(got, &st, sizeof st);
            }
            if (!deriv) continue;
            /* the sample times move with f (qsm.h): ∂pose/∂t · dt/df */
            const double dtdf = -(te - t0) / f;
            for (int j = 0; j < nd; j++)
              for (int row = 0; params[j] == 0 && row < WB_POSE_N; row++)
                if (pt[row] * dtdf != 0.0) {
                  D[row * nd + j] += pt[row] * dtdf;
                  live[row] = 1;
                }
            double out[QSM_TS_N * MAXD], scratch[QSM_CHAIN_SCRATCH * MAXD], hw[3];
            wb_qsm_state_tangents(pose, D, live, nd, (wb_side)side, hinge, scratch, out, hw);
            const double *rows = W->dstate + (size_t)QSM_TS_N * nd * i;
            const unsigned lv = W->tlive[i];
            for (int b = 0; b < (e ? 2 : 6); b++) {
              /* ω and v_b at t_eq: rows QSM_TS_WE, _VBE of the table */
              const int src = e ? (b ? QSM_TS_VB : QSM_TS_W) : 3 * b;
              const int dst = e ? (b ? QSM_TS_VBE : QSM_TS_WE) : 3 * b;
              int zero = 1;
              for (int c = 0; c < 3 * nd; c++) zero &= out[src * nd + c] == 0.0;
              if (!(lv & QSM_TS_LIVE(dst))) {
                assert_true(zero);
                continue;
              }
              assert_memory_equal(rows + (size_t)dst * nd, out + (size_t)src * nd,
                                  sizeof(double) * 3 * (size_t)nd);
            }
            if (!e) assert_memory_equal(W->hw + 3 * i, hw, sizeof hw);
            checked++;
          }
        }
      }
    }
    free(work);
    wb_kinematics_destroy(k);
  }
  assert_true(checked > 12 * 2 * 12);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(ctx);
  wb_context_destroy(r);
}

/* The per-step Reynolds numbers of the groups (step_outputs reads them at
 * the plan's byte offsets) are, to the bit, those of the groups' points and
 * kinds through the public table view, for both models, mirrored and
 * two-wing flight, a body at rest and moving. */
static void test_group_reynolds(void **state) {
  (void)state;
  wb_context *r = wb_context_create(61);
  wb_context *ctx = wb_context_create(0);
  wb_wing *w = test_wing();
  enum { MAXS = 20 };
  int checked = 0;
  for (int trial = 0; trial < 8; trial++) {
    const wb_model_kind kind = trial % 2 ? WB_MODEL_DATA_DRIVEN : WB_MODEL_CONVENTIONAL;
    wb_model *m = random_full_model(r, kind, 1);
    wb_qsm *q = make_qsm(m, w, MAXS);
    const wb_model *md = wb_qsm_model_const(q);
    assert_true(md->group_count > 0);
    wb_kinematics *k = random_kinematics_all(r, trial / 2 % 2, trial / 4);
    double hinge[3];
    random_hinge(r, hinge);
    const int steps = 11 + trial;
    assert_int_equal(wb_qsm_eval(q, k, hinge, 0.0, steps, NULL, ctx), WB_OK);
    for (int side = 0; side < 2; side++) {
      const double *re = NULL;
      int n = 0;
      assert_int_equal(wb_qsm_features(q, (wb_side)side, NULL, &re, &n), WB_OK);
      assert_int_equal(n, steps);
      const wb_wing_state_table *T = wb_qsm_state_table(q, (wb_side)side);
      for (int i = 0; i < steps; i++)
        for (int g = 0; g < md->group_count; g++) {
          wb_point_state o;
          assert_int_equal(
              wb_wing_state_table_point(T, i, (wb_table_point)md->groups[g].point, &o), WB_OK);
          const double want = md->groups[g].re == QSM_RE_X   ? o.re_x
                              : md->groups[g].re == QSM_RE_Y ? o.re_y
                                                             : o.re;
          assert_memory_equal(&re[(size_t)i * md->group_count + g], &want, sizeof want);
          checked++;
        }
    }
    wb_kinematics_destroy(k);
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  assert_true(checked > 8 * 2 * 11);
  wb_wing_destroy(w);
  wb_context_destroy(ctx);
  wb_context_destroy(r);
}

/* The local gradients of one step (wb_qsm_step_gradient) against central
 * differences of wb_qsm_step in each of the 18 state scalars, at random
 * states, for both models in both modes. */
/* Worst relative error of wb_qsm_step_gradient (every term's part and the
 * moments, 18 state scalars) against central differences of wb_qsm_step
 * over `trials` random states, in q's current mode. */
/* The state scalar b (QSM_G_*) of s and its state at t_eq se. */
static double *state_scalar(wb_wing_state *s, wb_wing_state *se, int b) {
  if (b >= QSM_G_WE) return b < QSM_G_VBE ? &se->omega[b - QSM_G_WE] : &se->v_b[b - QSM_G_VBE];
  return b < 3 ? &s->omega[b] : b < 6 ? &s->psi[b - 3] : b < 9 ? &s->v_b[b - 6] : &s->a_b[b - 9];
}

static double step_gradient_worst(wb_qsm *q, wb_context *r, int trials) {
  const wb_model *m = wb_qsm_model_const(q);
  const int nt = wb_model_term_count(m), mode = wb_qsm_mode_of(q);
  double worst = 0;
  for (int trial = 0; trial < trials; trial++) {
    wb_wing_state s, se;
    random_state(r, &s);
    random_state(r, &se);
    double gterm[QSM_MAX_TERMS * QSM_G_N], gM[2 * QSM_G_N];
    wb_qsm_step_gradient(q, &s, &se, gterm, gM);
    for (int b = 0; b < QSM_G_N; b++) {
      double *x = state_scalar(&s, &se, b);
      const double x0 = *x, h = 1e-6 * fmax(1.0, fabs(x0));
      double tp[QSM_MAX_TERMS], tm[QSM_MAX_TERMS], Mp[3], Mm[3], F;
      *x = x0 + h;
      wb_qsm_step(q, &s, &se, NULL, NULL, tp, &F, Mp, NULL);
      *x = x0 - h;
      wb_qsm_step(q, &s, &se, NULL, NULL, tm, &F, Mm, NULL);
      *x = x0;
      /* floors: 1e-4 of the column, and 1e-8 |value| / h (below that a
       * difference quotient cannot resolve 1e-6), as the checker */
      double col = 0, t0v[QSM_MAX_TERMS], M0[3];
      wb_qsm_step(q, &s, &se, NULL, NULL, t0v, &F, M0, NULL);
      for (int t = 0; t < nt; t++) col = fmax(col, fabs(gterm[t * QSM_G_N + b]));
      for (int t = 0; t < nt; t++) {
        double fd = (tp[t] - tm[t]) / (2 * h);
        double e = wb_rel_err(gterm[t * QSM_G_N + b], fd,
                              1e-4 * col + 1e-8 * fabs(t0v[t]) / h + 1e-300);
        if (e > 1e-6 && getenv("WB_TEST_VERBOSE"))
          print_message("  mode %d term %s, scalar %d: %.10g vs %.10g\n", mode,
                        wb_model_term_name(m, t), b, gterm[t * QSM_G_N + b], fd);
        worst = fmax(worst, e);
      }
      const double mcol = fmax(fabs(gM[b]), fabs(gM[QSM_G_N + b]));
      const double mval = fmax(fabs(M0[0]), fabs(M0[1]));
      for (int c = 0; c < 2; c++) {
        double fd = (Mp[c] - Mm[c]) / (2 * h);
        worst = fmax(worst, wb_rel_err(gM[c * QSM_G_N + b], fd,
                                       1e-4 * mcol + 1e-8 * mval / h + 1e-300));
      }
    }
  }
  return worst;
}

static void test_step_gradient(void **state) {
  (void)state;
  wb_context *r = wb_context_create(43);
  wb_wing *w = test_wing();
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m = random_full_model(r, (wb_model_kind)kind, 1);
    wb_qsm *q = make_qsm(m, w, 8);
    double worst = 0;
    for (int mode = 0; mode < 2; mode++) {
      assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
      worst = fmax(worst, step_gradient_worst(q, r, mode ? 10 : 100));
    }
    print_message("%s step gradients (18 state scalars) vs central differences: worst %.3g\n",
                  wb_model_kind_name((wb_model_kind)kind), worst);
    assert_true(worst < 1e-6);
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* Smallest in-plane speed at the representative points over the steps of
 * the last evaluation (and the t_eq states for the Wagner points), relative
 * to the largest: |(v_x, v_z)| at tc, td, wg, |(v_y, v_z)| at their
 * spanwise twins. At zero in-plane speed α = atan(−v_z / |v_x|), sin α =
 * −v_z / |v| and Re^γ2 are singular; near it their curvature grows like
 * 1/|v|², and a difference quotient whose step is not small against the
 * distance to that point is dominated by its truncation error (the
 * quotient converges as h² to the analytic derivative there). */
static double flow_margin(const wb_qsm *q) {
  double lo = HUGE_VAL, hi = 0;
  for (int side = 0; side < 2; side++) {
    const qsm_wing_buf *b = &q->wing_buf[side];
    for (int i = 0; i < b->steps; i++)
      for (int pt = 0; pt < QSM_PT_COUNT; pt++) {
        const double *p = wb_qsm_point_of(&q->points, (qsm_point)pt);
        const int sp = pt >= QSM_PT_TC_SP, wg = pt == QSM_PT_WG || pt == QSM_PT_WG_SP;
        for (int eq = 0; eq <= wg; eq++) {
          const wb_wing_state *s =
              eq ? wst_state_eq(&q->table.wing[side], i, qsm_eq_step(i, b->steps)) : &b->state[i];
          double v[3];
          qsm_point_va(s, p[0], p[1], v, NULL);
          const double u = hypot(v[sp ? 1 : 0], v[2]);
          lo = fmin(lo, u);
          hi = fmax(hi, u);
        }
      }
  }
  return hi > 0 ? lo / hi : 1.0;
}

/* Worst error per derivative kind of a checker report. */
static void report_worst(const wb_qsm_check_report *rep, double worst[2], char *where0,
                         char *where1, size_t n) {
  for (int e = 0; e < rep->count; e++) {
    const wb_qsm_check_entry *x = &rep->entry[e];
    int kin = strstr(x->output, "/ kinematics") != NULL;
    if (x->worst > worst[kin ? 0 : 1]) {
      worst[kin ? 0 : 1] = x->worst;
      snprintf(kin ? where0 : where1, n, "%s: %s (a %.10g, n %.10g)", x->output, x->where,
               x->analytic, x->numeric);
    }
  }
}

/* Every analytic derivative (kinematic parameters and coefficients, every
 * per-step output and summary figure) against central differences of
 * wb_qsm_eval through the checker: random kinematics of all waveform
 * families, symmetric and asymmetric, hovering and with body motion (speed
 * along all three axes, tilted and turning body, off-centre pivot), random
 * β and γ, both models, Wagner terms on. Representative mode: 25
 * kinematics × 8 or 16 steps × both wings per model, every parameter;
 * blade-element mode: 4 kinematics, a quarter of the parameters. Sample
 * times are chosen away from zero in-plane speed at the representative
 * points (flow_margin); the checker skips the samples whose difference
 * stencil comes near a Wagner acceleration's zero (qsm.h), which must stay
 * few;
 * relative step 1e-7. */
/* The checker (relative step rel_step) on `trials` random kinematics in
 * mode `mode`, with every Wagner term on or (wagner 0) as the model has
 * them: worst errors, kinematic [0] and coefficient [1], printed with
 * `label`; both must be at most 1e-6, and the skipped samples at most a
 * twentieth of those compared. */
static void check_random_kinematics_ex(wb_qsm *q, wb_context *r, int mode, int trials,
                                       double rel_step, const char *label, int wagner) {
  double worst[2];
  wb_context *ctx = wb_context_create(0);
  assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
  /* every Wagner term on (the Wagner gradients are also checked at random
   * states in test_step_gradient) */
  wb_model *qm = wb_qsm_model(q);
  for (int t = 0; wagner && t < wb_model_term_count(qm); t++)
    if (strstr(wb_model_term_name(qm, t), "Wg"))
      assert_int_equal(wb_model_set_term_enabled(qm, t, 1, NULL), WB_OK);
  long compared = 0, skipped = 0;
  worst[0] = worst[1] = 0;
  char where[2][256] = {"-", "-"};
  int states = 0, columns = 0;
  double min_margin = HUGE_VAL;
  for (int trial = 0; trial < trials; trial++) {
    const int body = trial % 3 != 0, asym = trial % 2 == 1;
    wb_kinematics *k = random_kinematics_all(r, asym, body);
    const int np = wb_kinematics_param_count(k);
    double hinge[3];
    random_hinge(r, hinge);
    const int steps = body ? 8 : 16; /* hover at 16 steps: Wagner by table shift */
    int sel[64], ns = 0;
    for (int j = 0; j < np && ns < 64; j++)
      if (!mode || wb_rand_u64(r) % 4 == 0) sel[ns++] = j;
    if (ns == 0) sel[ns++] = 0;
    /* stay away from zero in-plane speed at the representative points: the
     * first of up to 50 random start times with a margin above 0.02, else
     * the one with the largest margin (some kinematics allow less at any
     * time; the last time drawn would be arbitrary) */
    double t0 = wb_uniform(r, 0, 0.05), best = -1, best_t0 = t0;
    for (int tries = 0; tries < 50; tries++) {
      eval_ok(q, k, hinge, t0, steps, NULL);
      const double margin = flow_margin(q);
      if (margin > best) {
        best = margin;
        best_t0 = t0;
      }
      if (margin > 0.02) break;
      t0 = wb_uniform(r, 0, 0.05);
    }
    t0 = best_t0;
    min_margin = fmin(min_margin, best);
    wb_qsm_check_report rep;
    if (wb_qsm_check_derivatives(q, k, hinge, t0, steps, sel, ns, rel_step, &rep, ctx) != WB_OK)
      fail_msg("checker: %s", wb_context_message(ctx));
    if (getenv("WB_TEST_VERBOSE")) wb_qsm_check_print(&rep, stdout);
    report_worst(&rep, worst, where[0], where[1], sizeof where[0]);
    for (int e = 0; e < rep.count; e++) compared += rep.entry[e].count;
    skipped += rep.skipped;
    states += 2 * steps;
    columns += ns;
    wb_kinematics_destroy(k);
  }
  print_message("%s %s: %d wing states, %d kinematic columns, smallest flow margin %.3g: "
                "worst rel. error kinematic %.3g [%s], coefficient %.3g [%s]; %ld compared, "
                "%ld skipped (Wagner a = 0, tc Wagner kinks)\n",
                label, mode ? "blade element" : "representative", states, columns, min_margin,
                worst[0], where[0], worst[1], where[1], compared, skipped);
  wb_context_destroy(ctx);
  assert_true(worst[0] <= 1e-6);
  assert_true(worst[1] <= 1e-6);
  assert_true(skipped <= compared / 20);
}

static void check_random_kinematics(wb_qsm *q, wb_context *r, int mode, int trials,
                                    double rel_step, const char *label) {
  check_random_kinematics_ex(q, r, mode, trials, rel_step, label, 1);
}

static void test_kinematic_derivatives(void **state) {
  (void)state;
  wb_context *r = wb_context_create(47);
  wb_wing *w = test_wing();
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m = random_full_model(r, (wb_model_kind)kind, 1);
    wb_qsm *q = make_qsm(m, w, 16);
    for (int mode = 0; mode < 2; mode++)
      check_random_kinematics(q, r, mode, mode ? 4 : 25, 1e-7,
                              wb_model_kind_name((wb_model_kind)kind));
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* Hovering paper kinematics with a figure-of-eight elevation (mode ±1):
 * at t = 0 and T/2 the positional and elevation rates vanish together and
 * the wing only feathers, so the chordwise velocity u = v_x at a point on
 * the wing is 0 (α_x = ±π/2). The tc Wagner terms read |u| (α = atan2(−v_z,
 * |u|), cos α = |u| / v_xz; App. B, App. D), and have a kink there: along
 * a body speed, which moves u, at exactly zero body speed the one-sided
 * slopes differ. (Positional offset, amplitude, shape; elevation amplitude;
 * feathering offset, amplitude, shape, phase, in degrees and fractions.) */
static wb_kinematics *reversal_kinematics(const double a[8], int mode) {
  wb_kinematics *k = wb_kinematics_create(25.0, NULL);
  assert_non_null(k);
  wb_waveform *pos = wb_waveform_create(WB_WAVEFORM_PAPER_POSITIONAL, 0, NULL);
  wb_waveform *ele = wb_waveform_create(WB_WAVEFORM_PAPER_ELEVATION, 0, NULL);
  wb_waveform *fea = wb_waveform_create(WB_WAVEFORM_PAPER_FEATHERING, 0, NULL);
  assert_true(pos && ele && fea);
  wb_test_set_param(pos, "offset", a[0] * WB_DEG);
  wb_test_set_param(pos, "amplitude", a[1] * WB_DEG);
  wb_test_set_param(pos, "shape", a[2]);
  assert_int_equal(wb_waveform_set_mode(ele, mode, NULL), WB_OK);
  wb_test_set_param(ele, "amplitude", a[3] * WB_DEG);
  wb_test_set_param(fea, "offset", a[4] * WB_DEG);
  wb_test_set_param(fea, "amplitude", a[5] * WB_DEG);
  wb_test_set_param(fea, "shape", a[6]);
  wb_test_set_param(fea, "phase", a[7] * WB_DEG);
  assert_int_equal(wb_kinematics_set_angle(k, WB_RIGHT, WB_ANGLE_POSITIONAL, pos, NULL), WB_OK);
  assert_int_equal(wb_kinematics_set_angle(k, WB_RIGHT, WB_ANGLE_ELEVATION, ele, NULL), WB_OK);
  assert_int_equal(wb_kinematics_set_angle(k, WB_RIGHT, WB_ANGLE_FEATHERING, fea, NULL), WB_OK);
  wb_waveform_destroy(pos);
  wb_waveform_destroy(ele);
  wb_waveform_destroy(fea);
  /* the body speeds as parameters, all exactly 0 */
  set_body_constant(k, WB_BODY_FORWARD, 0.0);
  set_body_constant(k, WB_BODY_LATERAL, 0.0);
  set_body_constant(k, WB_BODY_VERTICAL, 0.0);
  return k;
}

/* Every term's part of F_z of both wings, [side][step][term]. */
static void step_terms(wb_qsm *q, int steps, int nt, double *x) {
  for (int side = 0; side < 2; side++)
    memcpy(x + (size_t)side * steps * nt, wb_qsm_output(q, (wb_side)side)->term,
           sizeof(double) * (size_t)steps * nt);
}

/* Derivatives with respect to the body speeds (forward, lateral, vertical)
 * at exactly zero body speed, Wagner terms on, both models, both modes, 64
 * steps (t_eq a shift of the table) and 60 (t_eq states apart): every
 * term's per-step analytic derivative is one of the difference quotients,
 * central or one-sided (second order, x, x ± h, x ± 2h); where the stencil
 * crosses the kink (the one-sided quotients differ) it is one of the
 * one-sided ones, the derivative being one-sided by nature (blade
 * elements: between them, each point on its own side). (A term reads
 * one |u|; F_z sums chordwise and spanwise terms whose u a body speed may
 * move in opposite directions, and is then none of the quotients.) The
 * derivative checker flags those samples (skipped_kink) and passes on all
 * others, summary figures included (it failed here with 3 % on the thrust:
 * the figures sum kinks taken on either side). */
static void test_body_speed_kink(void **state) {
  (void)state;
  static const double A[2][8] = {{8.329158, 45.359279, 0.222090, 8.214218, -2.796774, 66.792119,
                                  0.654078, -18.338062},
                                 {6.803754, 55.775317, 0.754789, 18.674710, -6.048973, 63.408910,
                                  0.768230, -13.333517}};
  static const int MODE[2] = {-1, 1};
  static const int STEPS[2] = {64, 60};
  static const wb_body_channel CH[3] = {WB_BODY_FORWARD, WB_BODY_LATERAL, WB_BODY_VERTICAL};
  wb_context *r = wb_context_create(59), *ctx = wb_context_create(0);
  wb_wing *w = test_wing();
  const double hinge[3] = {0.0, 0.004, 0.0};
  long kinks = 0, flagged = 0;
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m = random_full_model(r, (wb_model_kind)kind, 1);
    for (int t = 0; t < wb_model_term_count(m); t++)
      if (strstr(wb_model_term_name(m, t), "Wg"))
        assert_int_equal(wb_model_set_term_enabled(m, t, 1, NULL), WB_OK);
    wb_qsm *q = make_qsm(m, w, 64);
    for (int mode = 0; mode < 2; mode++)
      for (int kc = 0; kc < 2; kc++) {
        assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
        wb_kinematics *k = reversal_kinematics(A[kc], MODE[kc]);
        const int steps = STEPS[kc], nt = wb_model_term_count(m), n = 2 * steps * nt;
        const int np = wb_kinematics_param_count(k);
        int sel[3];
        for (int c = 0; c < 3; c++) {
          char name[64];
          snprintf(name, sizeof name, "body.%s.mean", wb_body_channel_name(CH[c]));
          sel[c] = wb_kinematics_param_index(k, name);
          assert_true(sel[c] >= 0);
        }
        if (wb_qsm_eval_derivatives(q, k, hinge, 0.0, steps, sel, 3, NULL, NULL, ctx) != WB_OK)
          fail_msg("%s", wb_context_message(ctx));
        double *ana = malloc(sizeof(double) * (size_t)n * 3), *f = malloc(sizeof(double) * 5 * n);
        double *p = malloc(sizeof(double) * (size_t)np);
        assert_true(ana && f && p);
        for (int side = 0; side < 2; side++) {
          const wb_qsm_wing_derivatives *D = wb_qsm_output_derivatives(q, (wb_side)side);
          for (size_t e = 0; e < (size_t)steps * nt; e++)
            for (int c = 0; c < 3; c++)
              ana[(size_t)c * n + (size_t)side * steps * nt + e] = D->dterm[e * 3 + c];
        }
        wb_kinematics *kp = wb_kinematics_copy(k);
        wb_kinematics_get_params(k, p);
        const double h = 1e-6;
        for (int c = 0; c < 3; c++) {
          for (int e = 0; e < 5; e++) {
            p[sel[c]] = (e - 2) * h;
            assert_int_equal(wb_kinematics_set_params(kp, p, NULL), WB_OK);
            eval_ok(q, kp, hinge, 0.0, steps, NULL);
            step_terms(q, steps, nt, f + (size_t)e * n);
          }
          p[sel[c]] = 0.0;
          const double *a = ana + (size_t)c * n;
          /* a term whose derivative vanishes (the body parts v_b² at v_b = 0)
           * against the largest of all terms, as the checker */
          double all = 0.0;
          for (int ix = 0; ix < n; ix++) all = fmax(all, fabs(a[ix]));
          for (int o = 0; o < nt; o++) {
            /* floors: 1e-5 of the column's scale, and rounding 1e-9 |value| / h */
            double scale = 0.0, vmax = 0.0;
            for (int ix = o; ix < n; ix += nt) {
              scale = fmax(scale, fabs(a[ix]));
              vmax = fmax(vmax, fabs(f[2 * n + ix]));
            }
            for (int ix = o; ix < n; ix += nt) {
              const double cen = (f[3 * n + ix] - f[1 * n + ix]) / (2 * h);
              const double fwd = (-3 * f[2 * n + ix] + 4 * f[3 * n + ix] - f[4 * n + ix]) / (2 * h);
              const double bwd = (3 * f[2 * n + ix] - 4 * f[1 * n + ix] + f[0 * n + ix]) / (2 * h);
              const double tol = 1e-5 * scale + 1e-7 * all + 1e-9 * vmax / h;
              const double err = fmin(fabs(a[ix] - cen), fmin(fabs(a[ix] - fwd), fabs(a[ix] - bwd)));
              /* blade elements: u at the points is 0 up to rounding of either sign,
               * so that each point's term takes its own side; the sum lies
               * between the one-sided slopes */
              const int between = mode && fabs(fwd - bwd) > tol &&
                                  a[ix] >= fmin(fwd, bwd) - tol && a[ix] <= fmax(fwd, bwd) + tol;
              if (err > tol && !between)
                fail_msg("%s %s, %d steps, %s speed, term %s at %d: analytic %.10g, central "
                         "%.10g, forward %.10g, backward %.10g",
                         wb_model_kind_name((wb_model_kind)kind),
                         mode ? "blade element" : "representative", steps,
                         wb_body_channel_name(CH[c]), wb_model_term_name(m, o), ix / nt, a[ix],
                         cen, fwd, bwd);
              if (fabs(fwd - bwd) > 1e-3 * scale + 10 * tol) kinks++;
            }
          }
        }
        wb_qsm_check_report rep;
        if (wb_qsm_check_derivatives(q, k, hinge, 0.0, steps, sel, 3, 3e-7, &rep, ctx) != WB_OK)
          fail_msg("checker: %s", wb_context_message(ctx));
        if (rep.worst > 1e-6 || getenv("WB_TEST_VERBOSE")) wb_qsm_check_print(&rep, stdout);
        assert_true(rep.worst <= 1e-6);
        assert_true(rep.skipped_kink <= rep.skipped);
        flagged += rep.skipped_kink;
        wb_kinematics_destroy(kp);
        wb_kinematics_destroy(k);
        free(ana);
        free(f);
        free(p);
      }
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  print_message("body speeds at zero: %ld per-step values at a kink (one-sided slopes differ, "
                "the analytic derivative one of them); the checker flagged %ld\n",
                kinks, flagged);
  assert_true(kinks > 0);
  assert_true(flagged > 0);
  wb_wing_destroy(w);
  wb_context_destroy(ctx);
  wb_context_destroy(r);
}

/* wb_qsm_eval_derivatives leaves exactly wb_qsm_eval's values; the
 * derivative accessors follow the evaluations; the checker sees a
 * deliberately wrong derivative; argument errors. */
static void test_derivative_api(void **state) {
  (void)state;
  wb_context *r = wb_context_create(53);
  wb_context *ctx = wb_context_create(0);
  wb_wing *w = test_wing();
  wb_model *m = random_full_model(r, WB_MODEL_DATA_DRIVEN, 1);
  wb_qsm *q = make_qsm(m, w, 16);
  wb_kinematics *k = random_kinematics_all(r, 1, 1);
  const int np = wb_kinematics_param_count(k), nt = wb_model_term_count(m);
  const double hinge[3] = {0.001, 0.003, 0};
  wb_qsm_summary s1, s2;
  eval_ok(q, k, hinge, 0.01, 16, &s1);
  assert_null(wb_qsm_output_derivatives(q, WB_RIGHT));
  double *F1 = malloc(sizeof(double) * 16 * (size_t)(nt + 8));
  memcpy(F1, wb_qsm_output(q, WB_LEFT)->Fz, sizeof(double) * 16);
  memcpy(F1 + 16, wb_qsm_output(q, WB_LEFT)->term, sizeof(double) * 16 * (size_t)nt);
  double *ds = malloc(sizeof(double) * WB_QSM_FIGURE_COUNT * (size_t)np);
  assert_int_equal(wb_qsm_eval_derivatives(q, k, hinge, 0.01, 16, NULL, 0, &s2, ds, ctx), WB_OK);
  assert_memory_equal(&s1, &s2, sizeof s1);
  assert_memory_equal(F1, wb_qsm_output(q, WB_LEFT)->Fz, sizeof(double) * 16);
  assert_memory_equal(F1 + 16, wb_qsm_output(q, WB_LEFT)->term, sizeof(double) * 16 * (size_t)nt);
  const wb_qsm_wing_derivatives *D = wb_qsm_output_derivatives(q, WB_LEFT);
  assert_non_null(D);
  assert_int_equal(D->nparams, np);
  /* a selection gives the same columns as the full set */
  const double dFz3 = D->dFz[5 * np + 3], dlift3 = ds[WB_QSM_FIG_LIFT * np + 3];
  int sel[2] = {3, 3};
  double ds2[WB_QSM_FIGURE_COUNT * 2];
  assert_int_equal(wb_qsm_eval_derivatives(q, k, hinge, 0.01, 16, sel, 2, NULL, ds2, ctx), WB_OK);
  D = wb_qsm_output_derivatives(q, WB_LEFT);
  assert_close(D->dFz[5 * 2 + 1], dFz3, 0, 1e-14);
  assert_close(ds2[WB_QSM_FIG_LIFT * 2], dlift3, 0, 1e-14);
  eval_ok(q, k, hinge, 0.01, 16, NULL);
  assert_null(wb_qsm_output_derivatives(q, WB_LEFT));
  /* errors */
  int bad = np;
  assert_int_equal(wb_qsm_eval_derivatives(q, k, hinge, 0.01, 16, &bad, 1, NULL, NULL, ctx),
                   WB_ERR_DOMAIN);
  assert_int_equal(wb_qsm_eval_derivatives(q, k, hinge, 0.01, 17, NULL, 0, NULL, NULL, ctx),
                   WB_ERR_SIZE);
  assert_int_equal(wb_qsm_eval_derivatives(NULL, k, hinge, 0.01, 8, NULL, 0, NULL, NULL, ctx),
                   WB_ERR_NULL);
  assert_int_equal(wb_qsm_reserve_params(q, -1, ctx), WB_ERR_DOMAIN);
  assert_int_equal(wb_qsm_jacobian_of(q, WB_RIGHT, WB_QSM_QUANTITY_COUNT, F1, ctx), WB_ERR_DOMAIN);
  assert_null(wb_qsm_figure_name(WB_QSM_FIGURE_COUNT));
  assert_string_equal(wb_qsm_figure_name(WB_QSM_FIG_POWER_POSITIVE), "power_positive");
  assert_true(isnan(wb_qsm_summary_figure(&s1, WB_QSM_FIGURE_COUNT)));
  assert_close(wb_qsm_summary_figure(&s1, WB_QSM_FIG_MOMENT_Y), s1.moment[1], 0, 0);

  /* the checker catches a wrong derivative: F_z's first column off by 1e-3
   * of its scale at one step */
  int sel3[3] = {0, 2, 5};
  wb_qsm_check_report rep;
  assert_int_equal(wb_qsm_check_derivatives(q, k, hinge, 0.01, 8, sel3, 3, 1e-6, &rep, ctx), WB_OK);
  double clean = 0;
  for (int e = 0; e < rep.count; e++)
    if (!strcmp(rep.entry[e].output, "Fz / kinematics")) clean = rep.entry[e].worst;
  assert_true(clean < 1e-6);
  const double scale = fabs(wb_qsm_output_derivatives(q, WB_RIGHT)->dFz[0]) + 1e-3;
  wb_qsm_test_set_fault(q, 1e-3 * scale);
  assert_int_equal(wb_qsm_check_derivatives(q, k, hinge, 0.01, 8, sel3, 3, 1e-6, &rep, ctx), WB_OK);
  wb_qsm_test_set_fault(q, 0.0);
  double faulty = 0;
  const char *where = "";
  for (int e = 0; e < rep.count; e++)
    if (!strcmp(rep.entry[e].output, "Fz / kinematics")) {
      faulty = rep.entry[e].worst;
      where = rep.entry[e].where;
    }
  print_message("checker: F_z / kinematics %.3g clean, %.3g with a 1e-3 fault (%s)\n", clean,
                faulty, where);
  assert_true(faulty > 1e-5);
  assert_non_null(strstr(where, "right step 0, frequency"));
  FILE *devnull = fopen("/dev/null", "w");
  wb_qsm_check_print(&rep, devnull);
  fclose(devnull);

  free(ds);
  free(F1);
  wb_kinematics_destroy(k);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(ctx);
  wb_context_destroy(r);
}

/* wb_waveform_eval_sc and _sc_d (wb_kinematics_pose and the parameter
 * columns, which share one sin s, cos s among a wing's angles) give
 * wb_waveform_eval's values and parameter derivatives bit for bit, for every family and
 * shape, including a nonzero phase; _sc only the value and the first two
 * phase derivatives (a pose's), leaving g[3] as it was, _rates_sc the first
 * two alone. */
static void test_waveform_shared_sincos(void **state) {
  (void)state;
  wb_context *r = wb_context_create(17);
  for (int fam = 0; fam < WB_WAVEFORM_FAMILY_COUNT; fam++) {
    const int size = fam == WB_WAVEFORM_FOURIER ? 3 : fam == WB_WAVEFORM_SPLINE ? 8 : 0;
    wb_waveform *w = wb_waveform_create((wb_waveform_family)fam, size, NULL);
    assert_non_null(w);
    for (int trial = 0; trial < 40; trial++) {
      const int np = wb_waveform_param_count(w);
      for (int j = 0; j < np; j++) {
        double lo, hi;
        wb_waveform_param_bounds(w, j, &lo, &hi);
        lo = fmax(lo, -1.2);
        hi = fmin(hi, 1.2);
        /* the phase zero half of the time: the shortcut of paper_feathering */
        double x = trial % 2 == 0 && !strcmp(wb_waveform_param_name(w, j), "phase")
                       ? 0.0
                       : wb_uniform(r, lo, hi);
        assert_int_equal(wb_waveform_set_param(w, j, x, NULL), WB_OK);
      }
      if (fam == WB_WAVEFORM_PAPER_ELEVATION)
        assert_int_equal(wb_waveform_set_mode(w, trial % 3 - 1, NULL), WB_OK);
      const double s = wb_uniform(r, -10.0, 10.0);
      double g[4], gs[4], dg[3 * 16], dgs[3 * 16];
      assert_true(np <= 16);
      wb_waveform_eval(w, s, g, NULL);
      gs[3] = 12345.0;
      wb_waveform_eval_sc(w, s, sin(s), cos(s), gs);
      for (int k = 0; k < 3; k++) assert_true(memcmp(&g[k], &gs[k], sizeof g[k]) == 0);
      assert_true(gs[3] == 12345.0);
      gs[2] = 12345.0;
      wb_waveform_rates_sc(w, s, sin(s), cos(s), gs);
      for (int k = 0; k < 2; k++) assert_true(memcmp(&g[k], &gs[k], sizeof g[k]) == 0);
      assert_true(gs[2] == 12345.0);
      wb_waveform_eval(w, s, g, dg);
      wb_waveform_eval_sc_d(w, s, sin(s), cos(s), gs, dgs);
      for (int k = 0; k < 4; k++) assert_true(memcmp(&g[k], &gs[k], sizeof g[k]) == 0);
      for (int j = 0; j < 3 * np; j++) assert_true(memcmp(&dg[j], &dgs[j], sizeof dg[j]) == 0);
    }
    wb_waveform_destroy(w);
  }
  wb_context_destroy(r);
}

/* ---- extra terms (qsm.h "Extra terms") ------------------------------------------- */

/* Candidates of every element kind (discover.h): trigonometric functions
 * of α_x and α_y, components and magnitudes of ω_w, ψ_w, v_b, v_w, a_w,
 * absolute values; ids (e1+1) + 51 (e2+1) + 51² (e3+1) worked out by hand
 * (the reader checks them against the names). */
static const char EXTRA_TERMS[] =
    "[extra_terms]\n"
    "point = 0.002,0.03,0\n"
    "state = omega_w,psi_w,v_b,a_b\n"
    "e1798 = omega_w,x*v_w,y\n"
    "e76915 = sin(alpha_y)*v_b,z*v_b,z\n"
    "e2044 = cos(2alpha_x)*|v_w|\n"
    "e21 = psi_w,y\n"
    "e1395 = |omega_w,z|*v_b,x\n"
    "e43 = a_w,z\n"
    "e1506 = v_b,x*v_b,z\n";
enum { N_EXTRA = 7 };
static const double EXTRA_P[3] = {0.002, 0.03, 0.0};

/* The model of `kind` with EXTRA_TERMS appended (and `more` after it). */
static wb_model *extra_model(wb_model_kind kind, const char *more) {
  char text[2048];
  snprintf(text, sizeof text, "[model]\nkind = %s\n%s%s", wb_model_kind_name(kind), EXTRA_TERMS,
           more ? more : "");
  char *path = wb_write_temp(text, ".ini");
  assert_non_null(path);
  wb_context *ctx = wb_context_create(0);
  wb_model *m = NULL;
  if (wb_model_read(path, &m, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  wb_context_destroy(ctx);
  remove(path);
  free(path);
  return m;
}

/* random_full_model's coefficients on a model with the extra terms, the
 * extra β of the same order (the checker's steps are relative to
 * max(1, |β|)). */
static wb_model *randomize_extra_model(wb_context *r, wb_model *m) {
  wb_model *base = random_full_model(r, wb_model_kind_of(m), 1);
  double b[QSM_MAX_BETA];
  const int nb0 = wb_model_beta_count(base);
  memcpy(b, wb_model_beta(base), sizeof(double) * (size_t)nb0);
  for (int j = nb0; j < wb_model_beta_count(m); j++) b[j] = wb_uniform(r, -3, 3) * 1e-3;
  assert_int_equal(wb_model_set_beta(m, b, NULL), WB_OK);
  assert_int_equal(wb_model_set_gamma(m, wb_model_gamma(base), NULL), WB_OK);
  wb_model_destroy(base);
  return m;
}

static wb_model *random_extra_model(wb_context *r, wb_model_kind kind) {
  return randomize_extra_model(r, extra_model(kind, NULL));
}

static void test_extra_terms_file(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_model *m = extra_model(WB_MODEL_CONVENTIONAL, "[terms]\ne21 = off\nrd = off\n");
  assert_int_equal(wb_model_extra_count(m), N_EXTRA);
  assert_int_equal(wb_model_term_count(m), 8 + N_EXTRA);
  assert_int_equal(wb_model_beta_count(m), 11 + N_EXTRA);
  const int t = wb_model_term_index(m, "e1798");
  assert_int_equal(t, 8);
  assert_string_equal(wb_model_term_function(m, t), "omega_w,x*v_w,y");
  assert_null(wb_model_term_function(m, 1));
  assert_int_equal(wb_model_term_group(m, t), -1);
  assert_int_equal(wb_model_term_class(m, t), WB_TERM_EXTRA);
  int cnt = 0, j = wb_model_term_beta(m, t, &cnt);
  assert_int_equal(cnt, 1);
  assert_string_equal(wb_model_beta_name(m, j), "e1798");
  assert_int_equal(wb_model_beta_term(m, j), t);
  assert_false(wb_model_term_enabled(m, wb_model_term_index(m, "e21")));
  assert_false(wb_model_term_enabled(m, wb_model_term_index(m, "rd")));
  assert_true(wb_model_term_enabled(m, wb_model_term_index(m, "e1506")));
  for (int c = 0; c < 3; c++) assert_true(wb_model_extra_point(m)[c] == EXTRA_P[c]);
  /* coefficient files set and write the extra β */
  char *cf = wb_write_temp("[coefficients]\nmodel = conventional\n[beta]\ntc1 = 1\n"
                           "e76915 = -2.5\n",
                           ".ini");
  assert_int_equal(wb_model_read_coefficients(m, cf, ctx), WB_OK);
  assert_close(beta_of(m, "e76915"), -2.5, 0, 0);
  assert_int_equal(wb_model_write_coefficients(m, cf, ctx), WB_OK);
  wb_model *back = extra_model(WB_MODEL_CONVENTIONAL, NULL);
  if (wb_model_read_coefficients(back, cf, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  assert_close(beta_of(back, "e76915"), -2.5, 0, 0);
  assert_close(beta_of(back, "tc1"), 1, 0, 0);
  /* ... which a model without the extra terms rejects */
  wb_model *plain = wb_model_create(WB_MODEL_CONVENTIONAL, NULL);
  assert_int_equal(wb_model_read_coefficients(plain, cf, ctx), WB_ERR_UNKNOWN_KEY);
  remove(cf);
  free(cf);
  wb_model_destroy(plain);
  wb_model_destroy(back);
  wb_model_destroy(m);
  /* the export of wb_extra_terms_write is a model file */
  wb_candidates *c = wb_candidates_create(WB_CAND_DEFAULT, NULL);
  int chosen[2] = {wb_candidates_find(c, "sin(alpha_y)*v_b,z*v_b,z"),
                   wb_candidates_find(c, "omega_w,y*sign(a_w,x)sqrt(|a_w,x|)")};
  assert_true(chosen[0] >= 0 && chosen[1] >= 0);
  char *path = wb_write_temp("[model]\nkind = data_driven\n", ".ini");
  FILE *f = fopen(path, "a");
  assert_int_equal(wb_extra_terms_write(f, c, 2, chosen, EXTRA_P, NULL), WB_OK);
  fclose(f);
  if (wb_model_read(path, &m, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  assert_int_equal(wb_model_term_count(m), 26 + 2);
  assert_string_equal(wb_model_term_function(m, 27), "omega_w,y*sign(a_w,x)sqrt(|a_w,x|)");
  wb_model_destroy(m);
  remove(path);
  free(path);
  /* the most extra terms (32, the library's last, longest ids) through the
   * export, a coefficient file and back: the same terms and coefficients */
  int many[32];
  for (int k = 0; k < 32; k++) many[k] = wb_candidates_count(c) - 1 - 7 * k;
  path = wb_write_temp("[model]\nkind = data_driven\n", ".ini");
  f = fopen(path, "a");
  assert_int_equal(wb_extra_terms_write(f, c, 32, many, EXTRA_P, NULL), WB_OK);
  fclose(f);
  if (wb_model_read(path, &m, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  assert_int_equal(wb_model_term_count(m), 26 + 32);
  double beta[128];
  const int nb = wb_model_beta_count(m);
  assert_true(nb <= 128);
  for (int i = 0; i < nb; i++) beta[i] = 1.0 / (i + 3.0);
  assert_int_equal(wb_model_set_beta(m, beta, ctx), WB_OK);
  char *coef = wb_write_temp("", ".ini");
  assert_int_equal(wb_model_write_coefficients(m, coef, ctx), WB_OK);
  wb_model *again = NULL;
  if (wb_model_read(path, &again, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  if (wb_model_read_coefficients(again, coef, ctx) != WB_OK)
    fail_msg("%s", wb_context_message(ctx));
  for (int k = 0; k < 32; k++)
    assert_string_equal(wb_model_term_function(again, 26 + k), wb_candidates_name(c, many[k]));
  for (int i = 0; i < nb; i++) {
    assert_string_equal(wb_model_beta_name(again, i), wb_model_beta_name(m, i));
    assert_true(wb_model_beta(again)[i] == beta[i]);
  }
  wb_model_destroy(again);
  wb_model_destroy(m);
  remove(coef);
  free(coef);
  remove(path);
  free(path);
  wb_candidates_destroy(c);

  /* bad sections: FILE:LINE: [extra_terms] KEY, nothing returned */
  static const char head[] = "[model]\nkind = conventional\n[extra_terms]\n";
  static const struct {
    const char *body;
    wb_status st;
    int line;
    const char *needle;
  } bad[] = {
      {"point = 0,0.03,0\ne1798 = omega_w,x*v_w,q\n", WB_ERR_NOT_FOUND, 5,
       "[extra_terms] e1798: unknown candidate 'omega_w,x*v_w,q'"},
      /* s⁻⁴: in no library */
      {"point = 0,0.03,0\ne1091 = psi_w,x*psi_w,y\n", WB_ERR_NOT_FOUND, 5,
       "[extra_terms] e1091: unknown candidate 'psi_w,x*psi_w,y'"},
      {"point = 0,0.03,0\ne1799 = omega_w,x*v_w,y\n", WB_ERR_PARSE, 5,
       "[extra_terms] e1799: the key of 'omega_w,x*v_w,y' is e1798 (e and its id)"},
      /* the id once, in exactly one spelling (each would add the term e1798) */
      {"point = 0,0.03,0\ne1798 = omega_w,x*v_w,y\ne01798 = omega_w,x*v_w,y\n", WB_ERR_PARSE,
       6, "[extra_terms] e01798: the key of 'omega_w,x*v_w,y' is e1798"},
      {"point = 0,0.03,0\ne+1798 = omega_w,x*v_w,y\n", WB_ERR_PARSE, 5,
       "[extra_terms] e+1798: the key of 'omega_w,x*v_w,y' is e1798"},
      {"point = 0,0.03,0\ne 1798 = omega_w,x*v_w,y\n", WB_ERR_PARSE, 5,
       "[extra_terms] e 1798: the key of 'omega_w,x*v_w,y' is e1798"},
      {"point = 0,0.03,0\ne1798 = omega_w,x*v_w,y\ne1798 = omega_w,x*v_w,y\n", WB_ERR_PARSE, 6,
       "[extra_terms] e1798: given twice (first at line 5)"},
      {"point = 0,0.03\ne1798 = omega_w,x*v_w,y\n", WB_ERR_PARSE, 4, "[extra_terms] point:"},
      {"point = 0,zero,0\n", WB_ERR_PARSE, 4, "[extra_terms] point:"},
      {"point = 0,inf,0\n", WB_ERR_NONFINITE, 4, "[extra_terms] point:"},
      {"point = 0,0.03,0\nstate = v_b,omega_w\n", WB_ERR_PARSE, 5, "[extra_terms] state:"},
      {"point = 0,0.03,0\nex = omega_w,x\n", WB_ERR_UNKNOWN_KEY, 5, "[extra_terms] ex:"},
      {"point = 0,0.03,0\nweight = 2\n", WB_ERR_UNKNOWN_KEY, 5, "[extra_terms] weight:"},
      {"point = 0,0.03,0\ne13 = omega_w,x\n[terms]\ne14 = off\n", WB_ERR_UNKNOWN_KEY, 7, "e14"},
      /* a name the model cannot hold is not cut */
      {"point = 0,0.03,0\n[model]\nname = "
       "a-model-name-of-sixty-four-characters-which-the-model-cannot-hol\n",
       WB_ERR_DOMAIN, 6, "[model] name: longer than 63 characters"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    char text[512];
    snprintf(text, sizeof text, "%s%s", head, bad[i].body);
    expect_model_error(text, bad[i].st, bad[i].line, bad[i].needle);
  }
  /* a section without its point */
  char *np = wb_write_temp("[model]\nkind = conventional\n[extra_terms]\ne13 = omega_w,x\n", ".ini");
  assert_int_equal(wb_model_read(np, &m, ctx), WB_ERR_MISSING_KEY);
  assert_non_null(strstr(wb_context_message(ctx), "[extra_terms]: missing key 'point'"));
  assert_null(m);
  remove(np);
  free(np);
  /* more than 32 terms */
  char big[4096];
  int len = snprintf(big, sizeof big, "%spoint = 0,0.03,0\n", head);
  for (int e = 0; e < 33; e++)
    len += snprintf(big + len, sizeof big - (size_t)len, "e%d = %s\n", e + 1, wb_element_name(e));
  expect_model_error(big, WB_ERR_SIZE, 4 + 33, "more than 32 terms");
  wb_context_destroy(ctx);
}

/* Closed form: F_z, the moment about the pivot of a force at p and the
 * power of one step with only extra terms on, in both modes, and the term
 * parts and features. */
static void test_extra_terms_closed_form(void **state) {
  (void)state;
  wb_context *r = wb_context_create(61);
  wb_wing *w = test_wing();
  wb_model *m = extra_model(WB_MODEL_DATA_DRIVEN, NULL);
  for (int t = 0; t < wb_model_term_count(m); t++)
    if (!wb_model_term_function(m, t))
      assert_int_equal(wb_model_set_term_enabled(m, t, 0, NULL), WB_OK);
  const double b1798 = 2e-6, b1506 = -3e-4;
  set_beta(m, "e1798", b1798);
  set_beta(m, "e1506", b1506);
  set_beta(m, "tc_ch_bd1", 7.0); /* off: no part */
  wb_qsm *q = make_qsm(m, w, 8);
  const double *p = EXTRA_P;
  for (int trial = 0; trial < 20; trial++) {
    wb_wing_state s, se;
    random_state(r, &s);
    random_state(r, &se);
    /* v_w,y = v_b,y + (ω × p)_y = v_b,y + ω_z p_x − ω_x p_z */
    const double vwy = s.v_b[1] + s.omega[2] * p[0] - s.omega[0] * p[2];
    const double g1 = s.omega[0] * vwy, g2 = s.v_b[0] * s.v_b[2];
    const double F = b1798 * g1 + b1506 * g2;
    const double Mx = p[1] * F, My = -p[0] * F;
    const double P = -(F * s.v_b[2] + Mx * s.omega[0] + My * s.omega[1]);
    for (int mode = 0; mode < 2; mode++) {
      assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
      double phi[QSM_MAX_BETA], term[QSM_MAX_TERMS], Fz, M[3], pw;
      wb_qsm_step(q, &s, &se, phi, NULL, term, &Fz, M, &pw);
      assert_close(Fz, F, 1e-15 * fabs(b1506 * g2), 1e-13);
      assert_close(M[0], Mx, 1e-15 * fabs(b1506 * g2), 1e-13);
      assert_close(M[1], My, 1e-15 * fabs(b1506 * g2), 1e-13);
      assert_close(M[2], 0, 0, 0);
      assert_close(pw, P, 1e-12 * fabs(P), 1e-12);
      const wb_model *qm = wb_qsm_model_const(q);
      assert_close(phi[wb_model_beta_index(qm, "e1798")], g1, 0, 1e-14);
      assert_close(phi[wb_model_beta_index(qm, "e1506")], g2, 0, 1e-14);
      assert_close(term[wb_model_term_index(qm, "e1798")], b1798 * g1, 0, 1e-14);
      assert_close(term[wb_model_term_index(qm, "tc_ch_bd")], 0, 0, 0);
      assert_close(phi[wb_model_beta_index(qm, "tc_ch_bd1")], 0, 0, 0);
    }
    /* switched off like any term: no part, no feature */
    wb_model *qm = wb_qsm_model(q);
    const int t1506 = wb_model_term_index(qm, "e1506");
    assert_int_equal(wb_model_set_term_enabled(qm, t1506, 0, NULL), WB_OK);
    double phi[QSM_MAX_BETA], term[QSM_MAX_TERMS], Fz;
    wb_qsm_step(q, &s, &se, phi, NULL, term, &Fz, NULL, NULL);
    assert_close(Fz, b1798 * g1, 0, 1e-13);
    assert_close(term[t1506], 0, 0, 0);
    assert_close(phi[wb_model_beta_index(qm, "e1506")], 0, 0, 0);
    assert_int_equal(wb_model_set_term_enabled(qm, t1506, 1, NULL), WB_OK);
  }
  /* through a whole evaluation: the extra part of F_z is β g of the
   * evaluator's own wing states, and the force vector is F_z along z_w */
  assert_int_equal(wb_qsm_set_mode(q, WB_QSM_REPRESENTATIVE, NULL), WB_OK);
  wb_kinematics *k = random_kinematics_all(r, 0, 1);
  eval_ok(q, k, NULL, 0.0, 8, NULL);
  const qsm_wing_buf *b = &q->wing_buf[WB_RIGHT];
  for (int i = 0; i < 8; i++) {
    const wb_wing_state *s = &b->state[i];
    const double vwy = s->v_b[1] + s->omega[2] * p[0] - s->omega[0] * p[2];
    const double F = b1798 * s->omega[0] * vwy + b1506 * s->v_b[0] * s->v_b[2];
    const wb_qsm_wing_output *o = wb_qsm_output(q, WB_RIGHT);
    assert_close(o->Fz[i], F, 1e-15, 1e-13);
    double Fg = 0;
    for (int c = 0; c < 3; c++) Fg += o->F_global[3 * i + c] * o->F_global[3 * i + c];
    assert_close(sqrt(Fg), fabs(F), 1e-18, 1e-12);
  }
  wb_kinematics_destroy(k);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* Derivatives of models with extra terms: step gradients at random states
 * (both modes) and the checker on random kinematics for the coefficients
 * and every kinematic parameter, both models, to 1e-6. */
static void test_extra_terms_derivatives(void **state) {
  (void)state;
  wb_context *r = wb_context_create(67);
  wb_wing *w = test_wing();
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m = random_extra_model(r, (wb_model_kind)kind);
    wb_qsm *q = make_qsm(m, w, 16);
    double worst = 0;
    for (int mode = 0; mode < 2; mode++) {
      assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
      worst = fmax(worst, step_gradient_worst(q, r, mode ? 10 : 100));
    }
    print_message("%s + %d extra terms: step gradients vs central differences: worst %.3g\n",
                  wb_model_kind_name((wb_model_kind)kind), N_EXTRA, worst);
    assert_true(worst < 1e-6);
    char label[64];
    snprintf(label, sizeof label, "%s + %d extra terms", wb_model_kind_name((wb_model_kind)kind),
             N_EXTRA);
    /* Representative mode, every term, relative step 3e-8: at 1e-7 the
     * difference quotient of one draw's td_ch_bd (α of v_b alone, sharply
     * curved where v_b is small) had a truncation error of 1.1e-6 (1.0e-5
     * at 3e-7: it scales as h²). Blade elements: the extra terms and b0
     * only (the kind's own blade-element derivatives are
     * test_kinematic_derivatives'; their quadrature points near v = 0 made
     * difference quotients reach 1.4e-6 with the extra terms' draws). */
    check_random_kinematics(q, r, WB_QSM_REPRESENTATIVE, 10, 3e-8, label);
    wb_model *qm = wb_qsm_model(q);
    for (int t = 1; t < wb_model_term_count(qm); t++)
      if (!wb_model_term_function(qm, t))
        assert_int_equal(wb_model_set_term_enabled(qm, t, 0, NULL), WB_OK);
    check_random_kinematics(q, r, WB_QSM_BLADE_ELEMENT, 4, 1e-7, label);
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_wing_destroy(w);
  wb_context_destroy(r);
}


/* Lagged extra terms (candidates.h "Lagged candidates"): the rotational
 * Wagner effect's lagged half and two more read from a model file, the
 * export of the same candidates reads back to the same terms, each step's
 * part is β × (lagged element at the state at t_eq) × (present element),
 * both modes; step gradients (the t_eq slots QSM_G_WE, QSM_G_VBE) against
 * central differences and the kinematic derivatives by the checker. */
static const char LAGGED_TERMS[] =
    "[extra_terms]\n"
    "point = 0.002,0.03,0\n"
    "e1000762 = omega_w,y(t-T/8)*sign(a_w,x)sqrt(|a_w,x|)\n"
    "e1001812 = v_w,y(t-T/8)*v_b,x\n"
    "e1000663 = omega_w,x(t-T/8)\n";

static wb_model *lagged_model(wb_context *r) {
  char text[1024];
  snprintf(text, sizeof text, "[model]\nkind = conventional\n%s", LAGGED_TERMS);
  char *path = wb_write_temp(text, ".ini");
  wb_context *ctx = wb_context_create(0);
  wb_model *m = NULL;
  if (wb_model_read(path, &m, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  /* written back by the export: the same section */
  wb_candidates *c = wb_candidates_create(WB_CAND_DEFAULT | WB_CAND_LAGGED, ctx);
  int cand[3], back[3], n = 0;
  for (int k = 0; k < 3; k++) {
    cand[k] = wb_candidates_find(c, wb_model_term_function(m, 8 + k));
    assert_true(cand[k] >= 0);
  }
  FILE *f = fopen(path, "w");
  fprintf(f, "[model]\nkind = conventional\n");
  double p[3];
  assert_int_equal(wb_extra_terms_write(f, c, 3, cand, wb_model_extra_point(m), ctx), WB_OK);
  fclose(f);
  assert_int_equal(wb_extra_terms_read(path, c, 3, back, &n, p, ctx), WB_OK);
  assert_int_equal(n, 3);
  for (int k = 0; k < 3; k++) assert_int_equal(back[k], cand[k]);
  wb_model *again = NULL;
  if (wb_model_read(path, &again, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  for (int k = 0; k < 3; k++)
    assert_string_equal(wb_model_term_name(again, 8 + k), wb_model_term_name(m, 8 + k));
  wb_model_destroy(again);
  wb_candidates_destroy(c);
  remove(path);
  free(path);
  wb_context_destroy(ctx);
  return randomize_extra_model(r, m);
}

static void test_extra_terms_lagged(void **state) {
  (void)state;
  wb_context *r = wb_context_create(83);
  wb_wing *w = test_wing();
  wb_model *m = lagged_model(r);
  assert_int_equal(wb_model_extra_count(m), 3);
  assert_string_equal(wb_model_term_name(m, 8), "e1000762");
  assert_string_equal(wb_model_beta_name(m, wb_model_beta_count(m) - 3), "e1000762");
  wb_qsm *q = make_qsm(m, w, 16);
  const double *p = wb_model_extra_point(m);
  const int t0 = wb_model_term_index(m, "e1000762"), t1 = wb_model_term_index(m, "e1001812"),
            t2 = wb_model_term_index(m, "e1000663");
  const double b0 = beta_of(m, "e1000762"), b1 = beta_of(m, "e1001812"),
               b2 = beta_of(m, "e1000663");
  for (int trial = 0; trial < 20; trial++) {
    wb_wing_state s, se;
    random_state(r, &s);
    random_state(r, &se);
    double v[3], a[3], ve[3];
    wb_wing_state_point(&s, p, v, a);
    wb_wing_state_point(&se, p, ve, NULL);
    const double sq = a[0] >= 0 ? sqrt(a[0]) : -sqrt(-a[0]);
    const double want[3] = {b0 * se.omega[1] * sq, b1 * ve[1] * s.v_b[0], b2 * se.omega[0]};
    for (int mode = 0; mode < 2; mode++) {
      assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
      double term[QSM_MAX_TERMS], Fz;
      wb_qsm_step(q, &s, &se, NULL, NULL, term, &Fz, NULL, NULL);
      assert_close(term[t0], want[0], 1e-18, 1e-13);
      assert_close(term[t1], want[1], 1e-18, 1e-13);
      assert_close(term[t2], want[2], 1e-18, 1e-13);
    }
  }
  /* step gradients of the lagged terms alone (the kind's own are
   * test_step_gradient's) */
  wb_model *qm = wb_qsm_model(q);
  for (int t = 0; t < wb_model_term_count(qm); t++)
    assert_int_equal(wb_model_set_term_enabled(qm, t, wb_model_term_function(qm, t) != NULL, NULL),
                     WB_OK);
  double worst = 0;
  for (int mode = 0; mode < 2; mode++) {
    assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
    worst = fmax(worst, step_gradient_worst(q, r, mode ? 10 : 100));
  }
  print_message("3 lagged extra terms: step gradients vs central differences: worst %.3g\n",
                worst);
  assert_true(worst < 1e-6);
  for (int t = 0; t < wb_model_term_count(qm); t++)
    assert_int_equal(wb_model_set_term_enabled(qm, t, 1, NULL), WB_OK);
  check_random_kinematics(q, r, WB_QSM_REPRESENTATIVE, 10, 3e-8, "conventional + lagged terms");
  for (int t = 1; t < wb_model_term_count(qm); t++)
    if (!wb_model_term_function(qm, t))
      assert_int_equal(wb_model_set_term_enabled(qm, t, 0, NULL), WB_OK);
  check_random_kinematics(q, r, WB_QSM_BLADE_ELEMENT, 4, 1e-7, "lagged terms alone");
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* The per-term rows dterm, formed when first asked for: they sum to dFz,
 * follow each derivative evaluation (a new parameter selection, the
 * Wagner table shift or not), are those of the evaluation's coefficients,
 * switches and mode when the model is changed before they are read, and
 * leave the changed model as it was. */
static void test_term_rows_on_demand(void **state) {
  (void)state;
  wb_context *r = wb_context_create(71);
  wb_context *ctx = wb_context_create(0);
  wb_wing *w = test_wing();
  wb_kinematics *k = random_kinematics_all(r, 1, 0);
  for (int mk = 0; mk < 2; mk++) {
    wb_model *m = mk ? random_extra_model(r, WB_MODEL_CONVENTIONAL)
                     : random_full_model(r, WB_MODEL_DATA_DRIVEN, 1);
    wb_qsm *q = make_qsm(m, w, 16);
    const int np = wb_kinematics_param_count(k), nt = wb_model_term_count(m);
    const int nb = wb_model_beta_count(m);
    const double hinge[3] = {0.001, 0.003, 0};
    for (int steps = 12; steps <= 16; steps += 4) {
      const size_t nrow = (size_t)steps * (size_t)nt * (size_t)np;
      double *first = malloc(sizeof(double) * nrow);
      /* a smaller selection first: stale rows from it would not sum to dFz */
      int sel[2] = {1, 0};
      assert_int_equal(wb_qsm_eval_derivatives(q, k, hinge, 0.01, steps, sel, 2, NULL, NULL, ctx),
                       WB_OK);
      assert_non_null(wb_qsm_output_derivatives(q, WB_RIGHT)->dterm);
      for (int pass = 0; pass < 2; pass++) {
        assert_int_equal(
            wb_qsm_eval_derivatives(q, k, hinge, 0.01, steps, NULL, 0, NULL, NULL, ctx), WB_OK);
        wb_model *qm = wb_qsm_model(q);
        double beta[QSM_MAX_BETA];
        memcpy(beta, wb_model_beta(qm), sizeof(double) * (size_t)nb);
        if (pass == 1) {
          /* change everything the rows depend on, then read them */
          double b2[QSM_MAX_BETA];
          for (int j = 0; j < nb; j++) b2[j] = 2.0 * beta[j] + 0.1;
          assert_int_equal(wb_model_set_beta(qm, b2, ctx), WB_OK);
          assert_int_equal(wb_model_set_term_enabled(qm, 1, 0, ctx), WB_OK);
          assert_int_equal(wb_qsm_set_mode(q, WB_QSM_BLADE_ELEMENT, ctx), WB_OK);
        }
        for (int side = 0; side < 2; side++) {
          const wb_qsm_wing_derivatives *D = wb_qsm_output_derivatives(q, (wb_side)side);
          assert_int_equal(D->nparams, np);
          double scale = 0.0;
          for (size_t e = 0; e < (size_t)steps * (size_t)np; e++)
            scale = fmax(scale, fabs(D->dFz[e]));
          for (int i = 0; i < steps; i++)
            for (int j = 0; j < np; j++) {
              double sum = 0.0;
              for (int t = 0; t < nt; t++)
                sum += D->dterm[((size_t)i * (size_t)nt + (size_t)t) * (size_t)np + (size_t)j];
              assert_close(sum, D->dFz[(size_t)i * (size_t)np + (size_t)j], 1e-12 * scale, 0);
            }
          if (side == WB_LEFT && pass == 0) memcpy(first, D->dterm, sizeof(double) * nrow);
          if (side == WB_LEFT && pass == 1)
            assert_memory_equal(first, D->dterm, sizeof(double) * nrow);
        }
        if (pass == 1) {
          /* the changed model stays changed */
          assert_int_equal(wb_qsm_mode_of(q), WB_QSM_BLADE_ELEMENT);
          assert_false(wb_model_term_enabled(qm, 1));
          assert_close(wb_model_beta(qm)[nb - 1], 2.0 * beta[nb - 1] + 0.1, 0, 0);
          assert_int_equal(wb_qsm_set_mode(q, WB_QSM_REPRESENTATIVE, ctx), WB_OK);
          assert_int_equal(wb_model_set_term_enabled(qm, 1, 1, ctx), WB_OK);
          assert_int_equal(wb_model_set_beta(qm, beta, ctx), WB_OK);
        }
      }
      free(first);
    }
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  wb_kinematics_destroy(k);
  wb_wing_destroy(w);
  wb_context_destroy(ctx);
  wb_context_destroy(r);
}

/* ---- the term table (qsm_terms.h, HACKING.md "A new aerodynamic term") ---- */

/* A term of its own, declared as HACKING.md's recipe says and registered
 * with wb_model_add_term (not shipped): the normal-velocity term
 * f_nv = ρ ∬ v_z dA with v_z(x, y) = v_bz + ω_x y − ω_y x, one β, in the
 * model's first Reynolds group. Its integrals are exact in the
 * representative mode (the area moments) and Gauss sums in the
 * blade-element mode. */
static void nv_features(const qsm_rep_in *c, const qsm_term_desc *d, const qsm_feat_out *o,
                        int j) {
  (void)d;
  const qsm_moments *m = c->m;
  const double *w = c->s->omega, vz = c->s->v_b[2];
  const double I0 = vz * m->M00 + w[0] * m->M01 - w[1] * m->M10;
  const double Ix = vz * m->M10 + w[0] * m->M11 - w[1] * m->M20;
  const double Iy = vz * m->M01 + w[0] * m->M02 - w[1] * m->M11;
  qsm_put(o, j, qsm_shape(c->rho, I0, Ix, Iy));
}

/* T_n = f ρ β (I0, Iy, −Ix)_n, linear in v_bz, ω_x, ω_y */
static void nv_adjoint(const qsm_rep_in *c, const qsm_term_plan *tp, const double *beta,
                       const qsm_gstep *G, qsm_adj *A, int nout) {
  const qsm_moments *m = c->m;
  int re;
  const double f = qsm_adj_factor(c, tp, G, &re), rb = c->rho * beta[0];
  const double *w = c->s->omega, vz = c->s->v_b[2];
  const double dvz[3] = {m->M00, m->M01, -m->M10}, dwx[3] = {m->M01, m->M02, -m->M11},
               dwy[3] = {-m->M10, -m->M11, m->M20};
  double sh[3];
  for (int n = 0; n < 3; n++) sh[n] = vz * dvz[n] + w[0] * dwx[n] + w[1] * dwy[n];
  for (int n = 0; n < nout; n++) {
    A->g[n][QSM_G_VB + 2] += f * rb * dvz[n];
    A->g[n][QSM_G_W] += f * rb * dwx[n];
    A->g[n][QSM_G_W + 1] += f * rb * dwy[n];
  }
  qsm_adj_re(A, tp, re, rb, sh, nout);
}

static int nv_be_density(const qsm_be_in *e, const qsm_term_desc *d, double dens[2]) {
  (void)d;
  dens[0] = e->rho * e->v[2];
  return 1;
}

static double nv_be_gradient(const qsm_be_gin *e, const qsm_term_desc *d, const double *beta,
                             double *g) {
  (void)d;
  const double sc = e->rho * beta[0], hv[3] = {0.0, 0.0, 1.0};
  qsm_g_point(g, sc, hv, e->b->x, e->b->y, QSM_G_W, QSM_G_VB);
  return sc * e->v[2];
}

static const qsm_term_ops NV_OPS = {"nv", NULL, nv_features, nv_adjoint, nv_be_density,
                                    nv_be_gradient};

/* m with the nv term appended, its β 2.385. */
static int add_nv(wb_model *m) {
  wb_context *ctx = wb_context_create(0);
  if (wb_model_add_term(m, "nv", &NV_OPS, 0, QSM_COEF_LINEAR, 0, QSM_PART_ALL, ctx) != WB_OK)
    fail_msg("wb_model_add_term: %s", wb_context_message(ctx));
  wb_context_destroy(ctx);
  const int t = wb_model_term_count(m) - 1;
  m->beta[m->term_beta[t]] = 2.385;
  return t;
}

/* Every output and derivative of the evaluators a and b, bit for bit. */
static int same_outputs(wb_qsm *a, wb_qsm *b, int steps, int nd) {
  const int nt = wb_model_term_count(wb_qsm_model_const(a)),
            nb = wb_model_beta_count(wb_qsm_model_const(a));
  const size_t n = (size_t)steps, d = (size_t)nd;
  int same = 1;
  for (int side = 0; side < 2; side++) {
    const wb_qsm_wing_output *A = wb_qsm_output(a, (wb_side)side), *B = wb_qsm_output(b, (wb_side)side);
    const double *pa[6] = {A->Fz, A->F_global, A->M_hinge, A->power, A->term, A->inertial_power};
    const double *pb[6] = {B->Fz, B->F_global, B->M_hinge, B->power, B->term, B->inertial_power};
    const size_t len[6] = {n, 3 * n, 3 * n, n, (size_t)nt * n, n};
    for (int e = 0; e < 6; e++) same &= !memcmp(pa[e], pb[e], sizeof(double) * len[e]);
    const double *fa, *fb;
    assert_int_equal(wb_qsm_features(a, (wb_side)side, &fa, NULL, NULL), WB_OK);
    assert_int_equal(wb_qsm_features(b, (wb_side)side, &fb, NULL, NULL), WB_OK);
    same &= !memcmp(fa, fb, sizeof(double) * (size_t)nb * n);
    const wb_qsm_wing_derivatives *DA = wb_qsm_output_derivatives(a, (wb_side)side),
                                  *DB = wb_qsm_output_derivatives(b, (wb_side)side);
    const double *da[6] = {DA->dFz, DA->dF_global, DA->dM_hinge, DA->dpower, DA->dterm,
                           DA->dinertial_power};
    const double *db[6] = {DB->dFz, DB->dF_global, DB->dM_hinge, DB->dpower, DB->dterm,
                           DB->dinertial_power};
    for (int e = 0; e < 6; e++) same &= !memcmp(da[e], db[e], sizeof(double) * len[e] * d);
  }
  return same;
}

/* The fused paths (the kernels of the shipped lists, direct calls for the
 * shipped mechanisms) against the term table alone (wb_qsm_set_fused(q,
 * 0)): every output and derivative bit-equal, for both models in both
 * modes, with every term on (the kernels), one term off, a term of its
 * own (the fallback: no kernel, the table for that term) and the options of
 * the translational terms (a law, the in-plane force, the centre of
 * pressure: no kernel, the direct calls of the blade-element loops). */
static void test_fused_paths(void **state) {
  (void)state;
  wb_context *r = wb_context_create(71), *ctx = wb_context_create(0);
  wb_wing *w = test_wing();
  enum { STEPS = 16 };
  for (int kind = 0; kind < 2; kind++)
    for (int variant = 0; variant < 4; variant++) {
      wb_model *m = random_full_model(r, (wb_model_kind)kind, 1);
      if (variant == 1) assert_int_equal(wb_model_set_term_enabled(m, 3, 0, NULL), WB_OK);
      if (variant == 2) add_nv(m);
      if (variant == 3) {
        m->inplane = m->cop = 1;
        m->law = (qsm_law){QSM_LAW_BERMAN_WANG, {1.5, 0.2, 3.1}};
      }
      wb_qsm *qf = make_qsm(m, w, STEPS), *qg = make_qsm(m, w, STEPS);
      wb_qsm_set_fused(qg, 0);
      qsm_plan pl;
      wb_qsm_plan_init(qf, &pl);
      const int want = variant ? QSM_KERNEL_NONE
                               : kind == WB_MODEL_CONVENTIONAL ? QSM_KERNEL_CONVENTIONAL
                                                               : QSM_KERNEL_DATA_DRIVEN;
      assert_int_equal(pl.kernel, want);
      assert_int_equal(pl.any_custom, variant == 2);
      wb_qsm_plan_init(qg, &pl);
      assert_int_equal(pl.kernel, QSM_KERNEL_NONE);
      for (int mode = 0; mode < 2; mode++) {
        assert_int_equal(wb_qsm_set_mode(qf, (wb_qsm_mode)mode, NULL), WB_OK);
        assert_int_equal(wb_qsm_set_mode(qg, (wb_qsm_mode)mode, NULL), WB_OK);
        wb_kinematics *k = random_kinematics(r, wb_uniform(r, 20, 30), 1);
        double hinge[3];
        random_hinge(r, hinge);
        const int nd = wb_kinematics_param_count(k);
        wb_qsm_summary sf, sg;
        double *dsf = malloc(sizeof(double) * WB_QSM_FIGURE_COUNT * (size_t)nd);
        double *dsg = malloc(sizeof(double) * WB_QSM_FIGURE_COUNT * (size_t)nd);
        assert_int_equal(
            wb_qsm_eval_derivatives(qf, k, hinge, 0.003, STEPS, NULL, 0, &sf, dsf, ctx), WB_OK);
        assert_int_equal(
            wb_qsm_eval_derivatives(qg, k, hinge, 0.003, STEPS, NULL, 0, &sg, dsg, ctx), WB_OK);
        assert_true(same_outputs(qf, qg, STEPS, nd));
        assert_memory_equal(&sf, &sg, sizeof sf);
        assert_memory_equal(dsf, dsg, sizeof(double) * WB_QSM_FIGURE_COUNT * (size_t)nd);
        free(dsf);
        free(dsg);
        wb_kinematics_destroy(k);
      }
      wb_qsm_destroy(qf);
      wb_qsm_destroy(qg);
      wb_model_destroy(m);
    }
  print_message("fused paths = term table, bit for bit: 2 models x 4 term lists or options x 2 modes\n");
  wb_wing_destroy(w);
  wb_context_destroy(ctx);
  wb_context_destroy(r);
}

/* The recipe's test term: its features against the closed form and the
 * blade elements, the other terms untouched by it, its state gradients
 * against central differences of wb_qsm_step and the kinematic derivatives
 * against the checker's central differences, in both modes. */
static void test_custom_term(void **state) {
  (void)state;
  wb_context *r = wb_context_create(73), *ctx = wb_context_create(0);
  wb_wing *w = test_wing();
  const wb_wing_integrals *I = wb_wing_integrals_of(w);
  assert_int_equal(wb_model_add_term(NULL, "x", &NV_OPS, 0, QSM_COEF_LINEAR, 0, QSM_PART_ALL, ctx),
                   WB_ERR_NULL);
  for (int kind = 0; kind < 2; kind++) {
    wb_model *m0 = random_full_model(r, (wb_model_kind)kind, 1), *m = wb_model_copy(m0);
    assert_int_equal(wb_model_add_term(m, "x", &NV_OPS, 99, QSM_COEF_LINEAR, 0, QSM_PART_ALL, ctx),
                     WB_ERR_DOMAIN);
    const int t = add_nv(m), j = m->term_beta[t], nt = wb_model_term_count(m);
    assert_string_equal(wb_model_term_name(m, t), "nv");
    wb_qsm *q0 = make_qsm(m0, w, 16), *q = make_qsm(m, w, 16);
    double worst_be = 0;
    for (int trial = 0; trial < 20; trial++) {
      wb_wing_state s, se;
      random_state(r, &s);
      random_state(r, &se);
      double phi[QSM_MAX_BETA], re[QSM_MAX_GROUPS], term[QSM_MAX_TERMS], term0[QSM_MAX_TERMS];
      double F, F0, M[3], M0[3], phib[QSM_MAX_BETA];
      assert_int_equal(wb_qsm_set_mode(q, WB_QSM_REPRESENTATIVE, NULL), WB_OK);
      assert_int_equal(wb_qsm_set_mode(q0, WB_QSM_REPRESENTATIVE, NULL), WB_OK);
      wb_qsm_step(q, &s, &se, phi, re, term, &F, M, NULL);
      wb_qsm_step(q0, &s, &se, NULL, NULL, term0, &F0, M0, NULL);
      const double vz = s.v_b[2], *om = s.omega;
      const double want = RHO * (vz * I->S_w + om[0] * I->S_y - om[1] * I->S_x);
      assert_close(phi[j], want, 1e-15 * fabs(want), 1e-13);
      const wb_model *mq = wb_qsm_model_const(q);
      const double fre = qsm_factor_eval(mq->groups[0].factor, mq->gamma[0], mq->gamma[1], re[0], NULL);
      assert_close(term[t], fre * 2.385 * want, 0, 1e-13);
      for (int u = 0; u < nt - 1; u++) assert_true(term[u] == term0[u]);
      assert_close(F, F0 + term[t], 1e-14 * fabs(F), 1e-12);
      assert_int_equal(wb_qsm_set_mode(q, WB_QSM_BLADE_ELEMENT, NULL), WB_OK);
      wb_qsm_step(q, &s, &se, phib, NULL, NULL, &F, M, NULL);
      worst_be = fmax(worst_be, wb_rel_err(phib[j], want, 1e-12));
    }
    print_message("%s + nv: blade elements vs closed form %.3g\n",
                  wb_model_kind_name((wb_model_kind)kind), worst_be);
    assert_true(worst_be < 1e-5);
    for (int mode = 0; mode < 2; mode++) {
      assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
      const double wg = step_gradient_worst(q, r, mode ? 5 : 50);
      wb_kinematics *k = random_kinematics(r, wb_uniform(r, 20, 30), 1);
      double hinge[3];
      random_hinge(r, hinge);
      wb_qsm_check_report rep;
      assert_int_equal(wb_qsm_check_derivatives(q, k, hinge, 0.002, 16, NULL, 0, 1e-7, &rep, ctx),
                       WB_OK);
      print_message("  mode %d: step gradients %.3g, kinematic and coefficient derivatives %.3g\n",
                    mode, wg, rep.worst);
      assert_true(wg < 1e-6);
      assert_true(rep.worst < 1e-6);
      wb_kinematics_destroy(k);
    }
    wb_qsm_destroy(q0);
    wb_qsm_destroy(q);
    wb_model_destroy(m0);
    wb_model_destroy(m);
  }
  wb_wing_destroy(w);
  wb_context_destroy(ctx);
  wb_context_destroy(r);
}

/* ---- lift and drag laws, the in-plane force ---------------------------------------- */

/* A shipped model with a shipped coefficient set. */
static wb_model *shipped_model(const char *model, const char *coefficients) {
  wb_context *ctx = wb_context_create(0);
  char path[128];
  wb_model *m = NULL;
  snprintf(path, sizeof path, "embedded:models/%s.ini", model);
  if (wb_model_read(path, &m, ctx) != WB_OK) fail_msg("%s: %s", path, wb_context_message(ctx));
  snprintf(path, sizeof path, "embedded:coefficients/%s.ini", coefficients);
  if (wb_model_read_coefficients(m, path, ctx) != WB_OK)
    fail_msg("%s: %s", path, wb_context_message(ctx));
  wb_context_destroy(ctx);
  return m;
}

/* The published laws, written out independently of qsm_law.c (α ≥ 0 in
 * degrees): Dickinson et al. 1999, Wang et al. 2004, Berman & Wang 2007
 * Table 2 (REFERENCES.md 5.7). */
typedef struct published_law {
  const char *set;
  int harmonic;
  double p[8];
} published_law;

static const published_law PUBLISHED[] = {
    {"dickinson-1999", 1, {0.225, 1.58, 2.13, 7.2, 1.92, 1.55, 2.04, 9.82}},
    {"wang-2004", 1, {0, 1.2, 2, 0, 1.4, 1, 2, 0}},
    {"berman-wang-2007-fruitfly", 0, {1.833, 0.21, 3.35}},
    {"berman-wang-2007-bumblebee", 0, {1.341, 0, 2.93}},
    {"berman-wang-2007-hawkmoth", 0, {1.678, 0.07, 3.06}},
};

static void published_cl_cd(const published_law *L, double deg, double *cl, double *cd) {
  const double *p = L->p, r = WB_PI / 180.0;
  if (L->harmonic) {
    *cl = p[0] + p[1] * sin((p[2] * deg - p[3]) * r);
    *cd = p[4] - p[5] * cos((p[6] * deg - p[7]) * r);
  } else {
    *cl = p[0] * sin(2 * deg * r);
    *cd = p[1] * pow(cos(deg * r), 2) + p[2] * pow(sin(deg * r), 2);
  }
}

/* A plate translating at constant α (ω = ψ = a = 0, the same state at t_eq):
 * the force projected on the lift and drag directions e_L = (s sin α, cos α),
 * e_D = (−s cos α, sin α) (s = sign v_x), over ½ρV²S with S the area the mode
 * integrates over (∬ dA, or the blade-element weights' sum). */
static void plate_coefficients(const wb_qsm *q, double alpha, double sx, double *cl,
                               double *cd) {
  const double V = 2.7;
  wb_wing_state s;
  memset(&s, 0, sizeof s);
  s.v_b[0] = sx * V * cos(alpha);
  s.v_b[2] = -V * sin(alpha);
  double Fz, Fx, Mz, M[3], P;
  wb_qsm_step(q, &s, &s, NULL, NULL, NULL, &Fz, M, &P);
  wb_qsm_step_inplane(q, &s, &s, &Fx, &Mz);
  double S = q->mom.M00;
  if (wb_qsm_mode_of(q) == WB_QSM_BLADE_ELEMENT) {
    S = 0.0;
    for (int i = 0; i < q->n_bpoints; i++) S += q->bpoints[i].w;
  }
  const double qS = 0.5 * RHO * V * V * S;
  *cl = (Fx * sx * sin(alpha) + Fz * cos(alpha)) / qS;
  *cd = (-Fx * sx * cos(alpha) + Fz * sin(alpha)) / qS;
  /* power on the air −F · v_b: the drag times the speed */
  assert_close(P, *cd * qS * V, 1e-15, 1e-11);
}

/* Every shipped law through the lift_drag model: a translating plate's C_L
 * and C_D are the law's, 0-90 deg, both modes, both signs of v_x and
 * (odd C_L, even C_D) of α. With the normal-force model the same set gives
 * F_x = 0 and C_L / C_D = cot α. */
static void test_lift_drag_plate(void **state) {
  (void)state;
  wb_wing *w = test_wing();
  double worst = 0.0;
  for (size_t k = 0; k < sizeof PUBLISHED / sizeof *PUBLISHED; k++) {
    const published_law *L = &PUBLISHED[k];
    wb_model *m = shipped_model("lift_drag", L->set);
    assert_true(wb_model_lift_drag(m));
    assert_string_equal(wb_model_law_name(m), L->harmonic ? "harmonic" : "berman_wang");
    wb_qsm *q = make_qsm(m, w, 8);
    for (int mode = 0; mode < 2; mode++) {
      assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
      for (int deg = 0; deg <= 90; deg++)
        for (int sx = -1; sx <= 1; sx += 2)
          for (int sa = deg ? -1 : 1; sa <= 1; sa += 2) { /* α = 0 counts as positive */
            double cl, cd, el, ed;
            plate_coefficients(q, sa * deg * WB_PI / 180.0, sx, &cl, &cd);
            published_cl_cd(L, deg, &el, &ed);
            worst = fmax(worst, fmax(fabs(cl - sa * el), fabs(cd - ed)));
          }
    }
    wb_qsm_destroy(q);
    wb_model_destroy(m);
    /* the normal-force form: only C_N = C_L cos α + C_D sin α, so L/D = cot α */
    m = shipped_model("conventional", L->set);
    q = make_qsm(m, w, 8);
    for (int deg = 5; deg <= 85; deg += 20) {
      const double a = deg * WB_PI / 180.0;
      double cl, cd, el, ed;
      plate_coefficients(q, a, 1.0, &cl, &cd);
      published_cl_cd(L, deg, &el, &ed);
      assert_close(cl / cd, 1.0 / tan(a), 0, 1e-12);
      assert_close(cl * cos(a) + cd * sin(a), el * cos(a) + ed * sin(a), 1e-12, 0);
    }
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  print_message("translating plate, 5 laws, 0-90 deg, both modes: worst |C_L, C_D error| %.3g\n",
                worst);
  assert_true(worst <= 1e-12);
  wb_wing_destroy(w);
}

/* The centre of pressure of a translating plate (ω = 0, uniform dynamic
 * pressure): with centre_of_pressure = dickinson each chordwise strip's
 * force acts at x_LE + x̂_cp(α) c, so M_y = −(F_z/S)(∬ x_LE dA + x̂_cp ∬ c
 * dA) = −(F_z/S) S_c (x̂_cp − x̂₀) for a straight axis at x̂₀ = 0.25 of the
 * chord (x_LE = −x̂₀ c); M_x and F_z as with the area's pressure. Both
 * modes; the in-plane force's M_z is not moved. */
static void test_centre_of_pressure_plate(void **state) {
  (void)state;
  wb_wing *w = test_wing();
  const wb_wing_integrals *I = wb_wing_integrals_of(w);
  wb_model *m = shipped_model("lift_drag", "dickinson-1999");
  wb_model *area = wb_model_copy(m);
  m->cop = 1;
  assert_string_equal(wb_model_centre_of_pressure(m), "dickinson");
  assert_string_equal(wb_model_centre_of_pressure(area), "area");
  wb_qsm *q = make_qsm(m, w, 8), *qa = make_qsm(area, w, 8);
  double worst = 0.0;
  for (int mode = 0; mode < 2; mode++) {
    assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
    assert_int_equal(wb_qsm_set_mode(qa, (wb_qsm_mode)mode, NULL), WB_OK);
    for (int deg = 0; deg <= 90; deg += 5) {
      const double a = deg * WB_PI / 180.0, V = 2.7;
      wb_wing_state s;
      memset(&s, 0, sizeof s);
      s.v_b[0] = V * cos(a);
      s.v_b[2] = -V * sin(a);
      double Fz, M[3], Fza, Ma[3];
      wb_qsm_step(q, &s, &s, NULL, NULL, NULL, &Fz, M, NULL);
      wb_qsm_step(qa, &s, &s, NULL, NULL, NULL, &Fza, Ma, NULL);
      const double xh = 0.82 * a / WB_PI + 0.05;
      assert_close(Fz, Fza, 0, 1e-14);
      assert_close(M[0], Ma[0], 0, 1e-14);
      assert_close(M[2], Ma[2], 1e-18, 1e-14);
      /* the tc and td parts move; the other terms give nothing here */
      const double expect = -(Fz / I->S_w) * I->S_c * (xh - WING_AXIS);
      worst = fmax(worst, fabs(M[1] - expect) / fabs(Fz * I->S_c / I->S_w));
      if (mode == WB_QSM_REPRESENTATIVE)
        assert_close(M[1], -(Fz / q->mom.M00) * (q->mom.cop_le[0] + xh * q->mom.cop_c[0]), 1e-18,
                     1e-12);
    }
  }
  print_message("centre of pressure of a translating plate: worst |M_y error| %.3g of F_z S_c/S\n",
                worst);
  assert_true(worst < 1e-6);
  wb_qsm_destroy(q);
  wb_qsm_destroy(qa);
  wb_model_destroy(m);
  wb_model_destroy(area);
  wb_wing_destroy(w);
}

/* A random model with the in-plane force and a law whose C_L vanishes at
 * 0 and 90 deg (so that the force is smooth where v_x or v_z changes sign):
 * Berman & Wang's form, Wang et al.'s harmonic one, or the paper's. The
 * Wagner terms, which neither the law nor the options touch (and whose
 * sqrt(|a|) test_step_gradient checks), are off. */
static wb_model *random_lift_drag_model(wb_context *r, wb_model_kind kind, int law, int inplane,
                                        int cop) {
  wb_model *m = random_full_model(r, kind, 1);
  for (int t = 0; t < wb_model_term_count(m); t++)
    if (strstr(wb_model_term_name(m, t), "Wg"))
      assert_int_equal(wb_model_set_term_enabled(m, t, 0, NULL), WB_OK);
  m->inplane = inplane;
  m->cop = cop;
  if (law == 1)
    m->law = (qsm_law){QSM_LAW_BERMAN_WANG,
                       {wb_uniform(r, 1, 2), wb_uniform(r, 0, 0.5), wb_uniform(r, 2, 4)}};
  else if (law == 2)
    m->law = (qsm_law){QSM_LAW_HARMONIC, {0, 1.2, 2, 0, 1.4, 1, 2, 0}};
  return m;
}

/* ∇F_x and ∇M_z over the 18 state scalars against central differences of
 * wb_qsm_step_inplane at random states; the worst relative error. */
static double inplane_gradient_worst(wb_qsm *q, wb_context *r, int trials) {
  double worst = 0;
  for (int trial = 0; trial < trials; trial++) {
    wb_wing_state s, se;
    random_state(r, &s);
    random_state(r, &se);
    double gF[QSM_G_N], gM[QSM_G_N], F0, M0;
    wb_qsm_step_gradient_inplane(q, &s, &se, gF, gM);
    wb_qsm_step_inplane(q, &s, &se, &F0, &M0);
    double colF = 0, colM = 0;
    for (int b = 0; b < QSM_G_N; b++) colF = fmax(colF, fabs(gF[b]));
    for (int b = 0; b < QSM_G_N; b++) colM = fmax(colM, fabs(gM[b]));
    for (int b = 0; b < QSM_G_N; b++) {
      double *x = state_scalar(&s, &se, b);
      const double x0 = *x, h = 1e-6 * fmax(1.0, fabs(x0));
      double Fp, Mp, Fm, Mm;
      *x = x0 + h;
      wb_qsm_step_inplane(q, &s, &se, &Fp, &Mp);
      *x = x0 - h;
      wb_qsm_step_inplane(q, &s, &se, &Fm, &Mm);
      *x = x0;
      worst = fmax(worst, wb_rel_err(gF[b], (Fp - Fm) / (2 * h),
                                     1e-4 * colF + 1e-8 * fabs(F0) / h + 1e-300));
      worst = fmax(worst, wb_rel_err(gM[b], (Mp - Mm) / (2 * h),
                                     1e-4 * colM + 1e-8 * fabs(M0) / h + 1e-300));
    }
  }
  return worst;
}

/* The in-plane force's local gradients (and F_z's, M_x's, M_y's under a
 * law and with the moving centre of pressure) against central differences
 * at random states; then every output and figure against central
 * differences of wb_qsm_eval (the checker): F_global, M_hinge with its z
 * part, power, the summary, and the coefficient Jacobians, both models and
 * modes; laws paper, berman_wang, harmonic, with and without the in-plane
 * force and the centre of pressure. */
static void test_lift_drag_derivatives(void **state) {
  (void)state;
  wb_context *r = wb_context_create(61);
  wb_wing *w = test_wing();
  static const int config[][3] = {{0, 1, 0}, {1, 1, 1}, {2, 1, 0}, {0, 0, 1}}; /* law, force, cop */
  for (int kind = 0; kind < 2; kind++)
    for (int cf = 0; cf < 4; cf++) {
      const int law = config[cf][0];
      wb_model *m = random_lift_drag_model(r, (wb_model_kind)kind, law, config[cf][1], config[cf][2]);
      wb_qsm *q = make_qsm(m, w, 16);
      double worst_in = 0, worst_n = 0;
      for (int mode = 0; mode < 2; mode++) {
        assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
        worst_in = fmax(worst_in, inplane_gradient_worst(q, r, mode ? 5 : 50));
        worst_n = fmax(worst_n, step_gradient_worst(q, r, mode ? 5 : 50));
      }
      print_message("%s, law %s, force %s, centre of pressure %s: step gradients of F_x, M_z "
                    "worst %.3g, of the terms and M_x, M_y %.3g\n",
                    wb_model_kind_name((wb_model_kind)kind), wb_model_law_name(m),
                    m->inplane ? "lift_drag" : "normal", wb_model_centre_of_pressure(m), worst_in,
                    worst_n);
      assert_true(worst_in < 1e-6);
      assert_true(worst_n < 1e-6);
      char label[96];
      snprintf(label, sizeof label, "%s %s %s cop %s", wb_model_kind_name((wb_model_kind)kind),
               m->inplane ? "lift_drag" : "normal", wb_model_law_name(m),
               wb_model_centre_of_pressure(m));
      for (int mode = 0; mode < 2; mode++)
        check_random_kinematics_ex(q, r, mode, mode ? 1 : 4, 1e-7, label, 0);
      wb_qsm_destroy(q);
      wb_model_destroy(m);
    }
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* wb_qsm_term_global: each term's part of the global force sums to
 * F_global, both wings (the left one mirrored back), both models, normal
 * and lift_drag force, both modes, asymmetric kinematics; with the normal
 * force a term's part is its F_z part along z_w (R e_z). */
static void test_term_global(void **state) {
  (void)state;
  wb_context *r = wb_context_create(67);
  wb_wing *w = test_wing();
  const int steps = 24;
  for (int kind = 0; kind < 2; kind++)
    for (int inplane = 0; inplane < 3; inplane++) /* 2: potential-flow added mass */
      for (int mode = 0; mode < 2; mode++) {
        /* the Wagner terms with the normal force (lift_drag models leave them out) */
        wb_model *m = inplane ? random_lift_drag_model(r, (wb_model_kind)kind, 1, 1, 0)
                              : random_full_model(r, (wb_model_kind)kind, 1);
        if (inplane == 2) wb_model_set_potential_am(m, 1);
        wb_qsm *q = make_qsm(m, w, steps);
        assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
        wb_kinematics *k = random_kinematics_all(r, 1, 1);
        assert_int_equal(wb_qsm_eval(q, k, NULL, 0.0, steps, NULL, NULL), WB_OK);
        const int nt = wb_model_term_count(m);
        double *parts = malloc(sizeof(double) * (size_t)(steps * nt * 3));
        assert_non_null(parts);
        for (int side = 0; side < 2; side++) {
          assert_int_equal(wb_qsm_term_global(q, (wb_side)side, parts, NULL), WB_OK);
          const wb_qsm_wing_output *o = wb_qsm_output(q, (wb_side)side);
          const wb_wing_state_table *T = wb_qsm_state_table(q, (wb_side)side);
          double scale = 0.0;
          for (int i = 0; i < 3 * steps; i++) scale = fmax(scale, fabs(o->F_global[i]));
          assert_true(scale > 0.0);
          for (int i = 0; i < steps; i++) {
            const double *R = wb_wing_state_table_state(T, i)->R;
            for (int c = 0; c < 3; c++) {
              double sum = 0.0;
              for (int t = 0; t < nt; t++) {
                const double p = parts[((size_t)i * nt + t) * 3 + c];
                sum += p;
                if (!inplane) /* y mirrored back for the left wing */
                  assert_true(fabs(p - (c == 1 && side ? -1.0 : 1.0) * R[3 * c + 2] *
                                           o->term[(size_t)i * nt + t]) <= 1e-12 * scale);
              }
              assert_true(fabs(sum - o->F_global[3 * i + c]) <= 1e-12 * scale);
            }
          }
        }
        free(parts);
        wb_kinematics_destroy(k);
        wb_qsm_destroy(q);
        wb_model_destroy(m);
      }
  wb_context *ctx = wb_context_create(0);
  wb_model *m = wb_model_create(WB_MODEL_CONVENTIONAL, NULL);
  wb_qsm *q = make_qsm(m, w, steps);
  double part[3];
  assert_int_equal(wb_qsm_term_global(q, WB_RIGHT, part, ctx), WB_ERR_UNSUPPORTED);
  assert_int_equal(wb_qsm_term_global(q, (wb_side)2, part, ctx), WB_ERR_DOMAIN);
  assert_int_equal(wb_qsm_term_global(NULL, WB_RIGHT, part, ctx), WB_ERR_NULL);
  wb_qsm_destroy(q);
  wb_model_destroy(m);
  wb_context_destroy(ctx);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* [model] force and the coefficient file's [law]: round trip through the
 * writer, and every bad input naming file, line and key. */
static void test_lift_drag_files(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  for (size_t k = 0; k < sizeof PUBLISHED / sizeof *PUBLISHED; k++) {
    wb_model *m = shipped_model("lift_drag", PUBLISHED[k].set);
    char *path = wb_write_temp("", ".ini");
    assert_non_null(path);
    assert_int_equal(wb_model_write_coefficients(m, path, ctx), WB_OK);
    wb_model *back = wb_model_create(WB_MODEL_CONVENTIONAL, NULL);
    if (wb_model_read_coefficients(back, path, ctx) != WB_OK)
      fail_msg("%s", wb_context_message(ctx));
    assert_int_equal(back->law.form, m->law.form);
    for (int i = 0; i < QSM_LAW_MAX_PARAMS; i++) assert_true(back->law.p[i] == m->law.p[i]);
    for (int j = 0; j < wb_model_beta_count(m); j++)
      assert_true(wb_model_beta(back)[j] == wb_model_beta(m)[j]);
    /* a set without [law] returns to the paper's forms */
    assert_int_equal(
        wb_model_read_coefficients(back, "embedded:coefficients/conventional-literature.ini", ctx),
        WB_OK);
    assert_string_equal(wb_model_law_name(back), "paper");
    remove(path);
    free(path);
    wb_model_destroy(back);
    wb_model_destroy(m);
  }
  wb_model *plain = literature_model(WB_MODEL_CONVENTIONAL);
  assert_false(wb_model_lift_drag(plain));
  assert_string_equal(wb_model_law_name(plain), "paper");
  wb_model_destroy(plain);
  expect_model_error("[model]\nkind = conventional\nforce = sideways\n", WB_ERR_PARSE, 3,
                     "[model] force: expected normal or lift_drag");
  expect_model_error("[model]\nkind = conventional\ncentre_of_pressure = middle\n",
                     WB_ERR_PARSE, 3, "[model] centre_of_pressure: expected area or dickinson");
  const char *head = "[coefficients]\nmodel = conventional\n";
  char text[512];
  snprintf(text, sizeof text, "%s[law]\nform = polynomial\n", head);
  expect_coef_error(WB_MODEL_CONVENTIONAL, text, WB_ERR_PARSE, 4, "[law] form");
  snprintf(text, sizeof text, "%s[law]\nct = 1\n", head);
  expect_coef_error(WB_MODEL_CONVENTIONAL, text, WB_ERR_MISSING_KEY, 3, "form");
  snprintf(text, sizeof text, "%s[law]\nform = berman_wang\nct = 1\ncd_0 = 0.1\n", head);
  expect_coef_error(WB_MODEL_CONVENTIONAL, text, WB_ERR_MISSING_KEY, 3, "cd_90");
  snprintf(text, sizeof text, "%s[law]\nform = berman_wang\nct = 1\ncd_0 = 0.1\ncd_90 = 3\n"
                              "cl_offset = 0.2\n", head);
  expect_coef_error(WB_MODEL_CONVENTIONAL, text, WB_ERR_UNKNOWN_KEY, 8,
                    "[law]: unknown key 'cl_offset'");
  snprintf(text, sizeof text, "%s[law]\nform = berman_wang\nct = nan\ncd_0 = 0.1\ncd_90 = 3\n",
           head);
  expect_coef_error(WB_MODEL_CONVENTIONAL, text, WB_ERR_NONFINITE, 5, "[law] ct");
  snprintf(text, sizeof text, "%s[law]\nform = harmonic\ncl_offset = x\n", head);
  expect_coef_error(WB_MODEL_CONVENTIONAL, text, WB_ERR_PARSE, 5, "[law] cl_offset");
  wb_context_destroy(ctx);
}

/* ---- the potential-flow added mass (model option added_mass) ------------- */

/* A model with only the added mass on (β_trans, β_rot random around 1,
 * equal when `equal`, γ 0), potential flow or App. B. */
static wb_model *am_only_model(wb_context *r, int potential, int equal) {
  wb_model *m = wb_model_create(WB_MODEL_CONVENTIONAL, NULL);
  for (int t = 0; t < wb_model_term_count(m); t++)
    if (strcmp(wb_model_term_name(m, t), "am") != 0)
      assert_int_equal(wb_model_set_term_enabled(m, t, 0, NULL), WB_OK);
  double b[QSM_MAX_BETA] = {0};
  b[wb_model_beta_index(m, "am_trans")] = wb_uniform(r, 0.5, 1.5);
  b[wb_model_beta_index(m, "am_rot")] = equal ? b[wb_model_beta_index(m, "am_trans")]
                                               : wb_uniform(r, 0.5, 1.5);
  assert_int_equal(wb_model_set_beta(m, b, NULL), WB_OK);
  wb_model_set_potential_am(m, potential);
  return m;
}

/* Closed forms at single states. With ω = 0 the impulse's frame does not
 * turn: the potential-flow force is App. B's (F_z equal, no in-plane
 * part), its moments App. B's plus the Munk moment −V × I, (−v_by,
 * v_bx) π/4 ρ β_t v_bz S_c. A wing revolving steadily (ψ = 0, v_b = a_b = 0) keeps a
 * constant impulse in its frame, so F_z = 0 (App. B: −β_t π/4 ρ ω_y ω_z
 * S_cy) and F = −ω × I: F_x = −π/4 ρ ω_y (β_t ω_x S_cy − β_r ω_y S_xmc). */
static void test_potential_am_closed_form(void **state) {
  (void)state;
  wb_context *r = wb_context_create(71);
  wb_wing *w = test_wing();
  wb_model *pf = am_only_model(r, 1, 0), *ab = wb_model_copy(pf);
  wb_model_set_potential_am(ab, 0);
  wb_qsm *qp = make_qsm(pf, w, 16), *qa = make_qsm(ab, w, 16);
  const qsm_moments *mo = &qp->mom;
  const double bt = pf->beta[wb_model_beta_index(pf, "am_trans")];
  const double br = pf->beta[wb_model_beta_index(pf, "am_rot")], k = 0.25 * WB_PI * RHO;
  double worst = 0;
  for (int trial = 0; trial < 20; trial++) {
    wb_wing_state s;
    random_state(r, &s);
    s.omega[0] = s.omega[1] = s.omega[2] = 0.0;
    double Fp, Fa, Mp[3], Ma[3], Fx, Mz;
    wb_qsm_step(qp, &s, &s, NULL, NULL, NULL, &Fp, Mp, NULL);
    wb_qsm_step(qa, &s, &s, NULL, NULL, NULL, &Fa, Ma, NULL);
    wb_qsm_step_inplane(qp, &s, &s, &Fx, &Mz);
    worst = fmax(worst, fabs(Fp - Fa) / fabs(Fa));
    const double munk = bt * k * s.v_b[2] * mo->S_c;
    worst = fmax(worst, fabs(Mp[0] - Ma[0] + munk * s.v_b[1]) / fabs(Ma[0]) +
                            fabs(Mp[1] - Ma[1] - munk * s.v_b[0]) / fabs(Ma[1]));
    assert_true(Fx == 0.0 && Mz == 0.0);
    random_state(r, &s);
    s.psi[0] = s.psi[1] = s.psi[2] = 0.0;
    for (int c = 0; c < 3; c++) s.v_b[c] = s.a_b[c] = 0.0;
    wb_qsm_step(qp, &s, &s, NULL, NULL, NULL, &Fp, Mp, NULL);
    wb_qsm_step(qa, &s, &s, NULL, NULL, NULL, &Fa, Ma, NULL);
    wb_qsm_step_inplane(qp, &s, &s, &Fx, &Mz);
    const double *o = s.omega;
    const double Fx0 = -k * o[1] * (bt * o[0] * mo->S_cy - br * o[1] * mo->S_xmc);
    const double Fa0 = -bt * k * o[1] * o[2] * mo->S_cy;
    worst = fmax(worst, fabs(Fp) / fabs(Fa) + fabs(Fx - Fx0) / fabs(Fx0));
    worst = fmax(worst, fabs(Fa - Fa0) / fabs(Fa0));
  }
  print_message("potential-flow added mass, closed forms: worst relative error %.3g\n", worst);
  assert_true(worst < 1e-12);
  wb_qsm_destroy(qp);
  wb_qsm_destroy(qa);
  wb_model_destroy(pf);
  wb_model_destroy(ab);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* Periodic kinematics whose angles are analytic in time (Fourier series
 * and Berman & Wang's forms, random), a random stroke plane, hover or a
 * constant body velocity, mirror-symmetric or not. */
static wb_kinematics *random_analytic_kinematics(wb_context *r, int trial) {
  wb_kinematics *k = wb_kinematics_create(wb_uniform(r, 20, 40), NULL);
  assert_non_null(k);
  const int asym = trial % 2;
  if (asym) assert_int_equal(wb_kinematics_set_symmetric(k, 0, NULL), WB_OK);
  static const wb_waveform_family fams[3][2] = {
      {WB_WAVEFORM_FOURIER, WB_WAVEFORM_BW_STROKE},
      {WB_WAVEFORM_FOURIER, WB_WAVEFORM_BW_ELEVATION},
      {WB_WAVEFORM_FOURIER, WB_WAVEFORM_BW_PITCH}};
  for (int side = 0; side < (asym ? 2 : 1); side++)
    for (int a = 0; a < 3; a++) {
      wb_waveform *w = random_waveform(r, fams[a][wb_rand_u64(r) % 2], (wb_wing_angle)a);
      assert_int_equal(wb_kinematics_set_angle(k, (wb_side)side, (wb_wing_angle)a, w, NULL), WB_OK);
      wb_waveform_destroy(w);
    }
  set_body_constant(k, WB_BODY_STROKE_PLANE, wb_uniform(r, 0, 0.8));
  if (trial % 3 == 2) {
    set_body_constant(k, WB_BODY_FORWARD, wb_uniform(r, 0, 3));
    set_body_constant(k, WB_BODY_VERTICAL, wb_uniform(r, -0.5, 0.5));
    if (asym) set_body_constant(k, WB_BODY_LATERAL, wb_uniform(r, -1, 1));
  }
  return k;
}

/* The mean global force of both wings over the wingbeat and its RMS, and
 * the same of the power (*pmean, *prms). */
static void global_force_mean_rms(const wb_qsm *q, int steps, double mean[3], double *rms,
                                  double *pmean, double *prms) {
  double ss = 0, ps = 0;
  for (int c = 0; c < 3; c++) mean[c] = 0;
  *pmean = 0;
  for (int i = 0; i < steps; i++) {
    for (int c = 0; c < 3; c++) {
      double F = 0;
      for (int side = 0; side < 2; side++) F += wb_qsm_output(q, (wb_side)side)->F_global[3 * i + c];
      mean[c] += F / steps;
      ss += F * F / steps;
    }
    const double P = wb_qsm_output(q, WB_RIGHT)->power[i] + wb_qsm_output(q, WB_LEFT)->power[i];
    *pmean += P / steps;
    ps += P * P / steps;
  }
  *rms = sqrt(ss);
  *prms = sqrt(ps);
}

/* Over any periodic wingbeat the potential-flow added-mass force is the
 * derivative of a periodic impulse, its mean zero: here to 1e-10 of its
 * RMS, from the kinematics' exact derivatives at 128 steps (the mean of an
 * analytic periodic function's exact derivative over equal steps is zero
 * up to aliasing, far below that), both modes; App. B's is not. With
 * β_trans = β_rot (one impulse, not two scaled parts) so is its power, the
 * rate of the fluid's kinetic energy (with the Munk moment). */
static void test_potential_am_mean_zero(void **state) {
  (void)state;
  wb_context *r = wb_context_create(73);
  wb_wing *w = test_wing();
  enum { STEPS = 128 };
  double worst = 0, worst_ab = HUGE_VAL, worst_p = 0;
  for (int trial = 0; trial < 12; trial++) {
    wb_model *pf = am_only_model(r, 1, trial % 4 < 2), *ab = wb_model_copy(pf);
    wb_model_set_potential_am(ab, 0);
    wb_qsm *qp = make_qsm(pf, w, STEPS), *qa = make_qsm(ab, w, STEPS);
    wb_kinematics *k = random_analytic_kinematics(r, trial);
    double hinge[3];
    random_hinge(r, hinge);
    const int mode = trial % 4 == 3;
    assert_int_equal(wb_qsm_set_mode(qp, (wb_qsm_mode)mode, NULL), WB_OK);
    assert_int_equal(wb_qsm_set_mode(qa, (wb_qsm_mode)mode, NULL), WB_OK);
    const double t0 = wb_uniform(r, 0, 0.05);
    eval_ok(qp, k, hinge, t0, STEPS, NULL);
    eval_ok(qa, k, hinge, t0, STEPS, NULL);
    double mean[3], rms, pm, prms;
    global_force_mean_rms(qp, STEPS, mean, &rms, &pm, &prms);
    const double rel = sqrt(mean[0] * mean[0] + mean[1] * mean[1] + mean[2] * mean[2]) / rms;
    if (trial % 4 < 2) worst_p = fmax(worst_p, fabs(pm) / prms);
    global_force_mean_rms(qa, STEPS, mean, &rms, &pm, &prms);
    const double rel_ab = sqrt(mean[0] * mean[0] + mean[1] * mean[1] + mean[2] * mean[2]) / rms;
    worst = fmax(worst, rel);
    worst_ab = fmin(worst_ab, rel_ab);
    wb_kinematics_destroy(k);
    wb_qsm_destroy(qp);
    wb_qsm_destroy(qa);
    wb_model_destroy(pf);
    wb_model_destroy(ab);
  }
  print_message("added mass, |mean global force| / RMS over 12 random periodic wingbeats: "
                "potential flow worst %.3g, App. B smallest %.3g; |mean power| / RMS worst %.3g\n",
                worst, worst_ab, worst_p);
  assert_true(worst < 1e-10);
  assert_true(worst_p < 1e-10);
  assert_true(worst_ab > 1e-3);
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* The option's local gradients (F_z, M_x, M_y through the am term; F_x, M_z
 * through wb_qsm_step_inplane) against central differences at random
 * states, then every output, figure and coefficient Jacobian against
 * central differences of wb_qsm_eval (the checker: F_global with the
 * spanwise in-plane force, M_hinge, power), both models and modes, alone
 * and with the lift-and-drag force. */
static void test_potential_am_derivatives(void **state) {
  (void)state;
  wb_context *r = wb_context_create(79);
  wb_wing *w = test_wing();
  for (int kind = 0; kind < 2; kind++)
    for (int inplane = 0; inplane < 2; inplane++) {
      wb_model *m = random_lift_drag_model(r, (wb_model_kind)kind, 0, inplane, 0);
      wb_model_set_potential_am(m, 1);
      wb_qsm *q = make_qsm(m, w, 16);
      double worst_in = 0, worst_n = 0;
      for (int mode = 0; mode < 2; mode++) {
        assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)mode, NULL), WB_OK);
        worst_in = fmax(worst_in, inplane_gradient_worst(q, r, mode ? 5 : 50));
        worst_n = fmax(worst_n, step_gradient_worst(q, r, mode ? 5 : 50));
      }
      print_message("%s, force %s, added mass potential flow: step gradients of F_x, M_z worst "
                    "%.3g, of the terms and M_x, M_y %.3g\n",
                    wb_model_kind_name((wb_model_kind)kind), inplane ? "lift_drag" : "normal",
                    worst_in, worst_n);
      assert_true(worst_in < 1e-6);
      assert_true(worst_n < 1e-6);
      char label[96];
      snprintf(label, sizeof label, "%s %s added_mass potential_flow",
               wb_model_kind_name((wb_model_kind)kind), inplane ? "lift_drag" : "normal");
      for (int mode = 0; mode < 2; mode++)
        check_random_kinematics_ex(q, r, mode, mode ? 1 : 4, 1e-7, label, 0);
      wb_qsm_destroy(q);
      wb_model_destroy(m);
    }
  wb_wing_destroy(w);
  wb_context_destroy(r);
}

/* [model] added_mass: the value read, the default, a bad value naming file,
 * line and key. */
static void test_potential_am_file(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  char *path = wb_write_temp("[model]\nkind = data_driven\nadded_mass = potential_flow\n", ".ini");
  assert_non_null(path);
  wb_model *m = NULL;
  if (wb_model_read(path, &m, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  assert_string_equal(wb_model_added_mass(m), "potential_flow");
  const int t = wb_model_term_index(m, "am");
  assert_true(t >= 0 && m->terms[t].potential == 1);
  wb_model *c = wb_model_copy(m);
  assert_string_equal(wb_model_added_mass(c), "potential_flow");
  wb_model_destroy(c);
  wb_model_destroy(m);
  remove(path);
  free(path);
  wb_model *plain = wb_model_create(WB_MODEL_CONVENTIONAL, NULL);
  assert_string_equal(wb_model_added_mass(plain), "app_b");
  wb_model_destroy(plain);
  expect_model_error("[model]\nkind = conventional\nadded_mass = ideal\n", WB_ERR_PARSE, 3,
                     "[model] added_mass: expected app_b or potential_flow");
  wb_context_destroy(ctx);
}

/* Mechanism shares: their sums are the summary's lift and power, for the
 * options that add parts (lift_drag's in-plane force, the potential-flow
 * added mass, extra terms off), both models and modes; the two parts of the
 * potential-flow added mass cancel in the mean lift; and the warning above
 * a quarter of the lift. */
static void test_mechanism_shares(void **state) {
  (void)state;
  wb_context *r = wb_context_create(83);
  wb_context *ctx = wb_context_create(0);
  wb_wing *w = test_wing();
  enum { STEPS = 64 };
  double worst = 0, worst_am = 0;
  for (int trial = 0; trial < 8; trial++) {
    wb_model *m = random_lift_drag_model(r, (wb_model_kind)(trial % 2), 0, trial / 2 % 2, 0);
    wb_model_set_potential_am(m, trial / 4);
    /* a constant Reynolds factor of am (a varying one breaks the zero mean) */
    m->gamma[wb_model_gamma_index(m, "am1")] = 0.0;
    wb_qsm *q = make_qsm(m, w, STEPS);
    assert_int_equal(wb_qsm_set_mode(q, (wb_qsm_mode)(trial % 3 == 2), NULL), WB_OK);
    wb_kinematics *k = random_analytic_kinematics(r, trial);
    double hinge[3];
    random_hinge(r, hinge);
    wb_qsm_summary sum;
    wb_qsm_shares sh;
    assert_int_equal(wb_qsm_mechanism_shares(q, &sh, NULL), WB_ERR_UNSUPPORTED);
    eval_ok(q, k, hinge, 0.0, STEPS, &sum);
    if (wb_qsm_mechanism_shares(q, &sh, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
    double scale_l = 0, scale_p = 0;
    for (int c = 0; c < WB_QSM_MECHANISM_COUNT; c++) {
      scale_l = fmax(scale_l, fabs(sh.lift[c]));
      scale_p = fmax(scale_p, fabs(sh.power[c]));
    }
    worst = fmax(worst, fabs(sh.lift_total - sum.lift) / scale_l);
    worst = fmax(worst, fabs(sh.power_total - sum.power) / scale_p);
    if (trial / 4)
      worst_am = fmax(worst_am, fabs(sh.lift[WB_QSM_MECHANISM_ADDED_MASS] +
                                     sh.lift[WB_QSM_MECHANISM_ADDED_MASS_INPLANE]) /
                                    scale_l);
    else
      assert_true(sh.lift[WB_QSM_MECHANISM_ADDED_MASS_INPLANE] == 0.0);
    if (!(trial / 2 % 2)) assert_true(sh.lift[WB_QSM_MECHANISM_INPLANE] == 0.0);
    wb_kinematics_destroy(k);
    wb_qsm_destroy(q);
    wb_model_destroy(m);
  }
  print_message("mechanism shares: worst |sum - summary| %.3g of the largest part; "
                "potential-flow added mass's mean lift %.3g of it\n",
                worst, worst_am);
  assert_true(worst < 1e-12);
  assert_true(worst_am < 1e-10);
  /* the warning: added mass 30 %, rotational 20 %: one; both 30 %: two */
  wb_qsm_shares sh = {{0}, {0}, 1.0, 1.0};
  sh.lift[WB_QSM_MECHANISM_ADDED_MASS] = 0.2;
  sh.lift[WB_QSM_MECHANISM_ADDED_MASS_INPLANE] = 0.1;
  sh.lift[WB_QSM_MECHANISM_ROTATIONAL] = 0.2;
  wb_context_clear_warnings(ctx);
  assert_int_equal(wb_qsm_check_shares(&sh, "robot", ctx), 1);
  assert_int_equal(wb_context_warning_count(ctx), 1);
  if (!strstr(wb_context_warning(ctx, 0), "robot: the added mass supplies 30 % of the mean lift"))
    fail_msg("warning '%s'", wb_context_warning(ctx, 0));
  sh.lift[WB_QSM_MECHANISM_ROTATIONAL] = 0.3;
  wb_context_clear_warnings(ctx);
  assert_int_equal(wb_qsm_check_shares(&sh, "robot", ctx), 2);
  if (!strstr(wb_context_warning(ctx, 1), "the rotational terms supply 30 %"))
    fail_msg("warning '%s'", wb_context_warning(ctx, 1));
  sh.lift[WB_QSM_MECHANISM_ROTATIONAL] = 0.25; /* not more than a quarter */
  sh.lift[WB_QSM_MECHANISM_ADDED_MASS] = 0.1;
  assert_int_equal(wb_qsm_check_shares(&sh, "robot", ctx), 0);
  sh.lift_total = -1.0; /* no positive lift: nothing to share */
  assert_int_equal(wb_qsm_check_shares(&sh, "robot", ctx), 0);
  wb_wing_destroy(w);
  wb_context_destroy(ctx);
  wb_context_destroy(r);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_fused_paths),
      cmocka_unit_test(test_term_global),
      cmocka_unit_test(test_custom_term),
      cmocka_unit_test(test_term_tables),
      cmocka_unit_test(test_steady_translation),
      cmocka_unit_test(test_pure_rotation),
      cmocka_unit_test(test_zero_motion),
      cmocka_unit_test(test_constant_acceleration),
      cmocka_unit_test(test_dynamic_pressure_integrals),
      cmocka_unit_test(test_wagner_closed_form),
      cmocka_unit_test(test_pure_roll_spanwise_drag),
      cmocka_unit_test(test_data_driven_reduces_to_conventional),
      cmocka_unit_test(test_flip_normal_velocity),
      cmocka_unit_test(test_mirror_symmetry),
      cmocka_unit_test(test_mirror_copy),
      cmocka_unit_test(test_mirror_shares_right),
      cmocka_unit_test(test_mirror_breaking_directions),
      cmocka_unit_test(test_yaw_invariance),
      cmocka_unit_test(test_wagner_shift_matches_explicit),
      cmocka_unit_test(test_coefficient_jacobian),
      cmocka_unit_test(test_representative_vs_blade_element),
      cmocka_unit_test(test_exact_mechanisms_agree),
      cmocka_unit_test(test_kernel_matches_dispatch),
      cmocka_unit_test(test_zero_beta_sums),
      cmocka_unit_test(test_hawkmoth_hover_lift),
      cmocka_unit_test(test_model_files),
      cmocka_unit_test(test_coefficient_sigma),
      cmocka_unit_test(test_eval_arguments),
      cmocka_unit_test(test_state_rates),
      cmocka_unit_test(test_state_tangents),
      cmocka_unit_test(test_state_tangents_rest),
      cmocka_unit_test(test_pose_columns),
      cmocka_unit_test(test_pose_sides),
      cmocka_unit_test(test_pose_pair_rates),
      cmocka_unit_test(test_two_wing_tables),
      cmocka_unit_test(test_group_reynolds),
      cmocka_unit_test(test_step_gradient),
      cmocka_unit_test(test_kinematic_derivatives),
      cmocka_unit_test(test_body_speed_kink),
      cmocka_unit_test(test_derivative_api),
      cmocka_unit_test(test_waveform_shared_sincos),
      cmocka_unit_test(test_extra_terms_file),
      cmocka_unit_test(test_extra_terms_closed_form),
      cmocka_unit_test(test_extra_terms_derivatives),
      cmocka_unit_test(test_extra_terms_lagged),
      cmocka_unit_test(test_term_rows_on_demand),
      cmocka_unit_test(test_lift_drag_plate),
      cmocka_unit_test(test_lift_drag_derivatives),
      cmocka_unit_test(test_centre_of_pressure_plate),
      cmocka_unit_test(test_lift_drag_files),
      cmocka_unit_test(test_potential_am_closed_form),
      cmocka_unit_test(test_potential_am_mean_zero),
      cmocka_unit_test(test_potential_am_derivatives),
      cmocka_unit_test(test_potential_am_file),
      cmocka_unit_test(test_mechanism_shares),
  };
  /* WB_TEST_FILTER=pattern runs the matching tests only (cmocka's filter) */
  if (getenv("WB_TEST_FILTER")) cmocka_set_test_filter(getenv("WB_TEST_FILTER"));
  return cmocka_run_group_tests_name("qsm", tests, NULL, NULL);
}
