/* Frames and wing state: rotations, ω_w, ψ_w, v_b, a_w against finite
 * differences along smooth time paths, tangents against finite differences,
 * angle-of-attack and frame sign conventions, left/right mirror symmetry,
 * the plain-double state against the dual-number one. */
#include "test_util.h"

#include "base/wb_math.h"
#include "kinematics/kinematics_impl.h"
#include "wingbeat/frames.h"

enum { N_PATHS = 150, N_TANGENT = 200, N_SINES = 2, N_PLAIN = 2000 };

static double uniform(wb_context *ctx, double lo, double hi) {
  return lo + (hi - lo) * wb_rand_uniform(ctx);
}

static void mat_identity_err(const double R[9], double *orth_err, double *det) {
  double e = 0.0;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double s = 0.0;
      for (int k = 0; k < 3; k++) s += R[3 * i + k] * R[3 * j + k];
      e = fmax(e, fabs(s - (i == j)));
    }
  *orth_err = e;
  *det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
         R[2] * (R[3] * R[7] - R[4] * R[6]);
}

static void mat_transpose(const double A[9], double T[9]) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) T[3 * j + i] = A[3 * i + j];
}

/* Axial vector of the (nearly) skew matrix W. */
static void axial(const double W[9], double w[3]) {
  w[0] = 0.5 * (W[7] - W[5]);
  w[1] = 0.5 * (W[2] - W[6]);
  w[2] = 0.5 * (W[3] - W[1]);
}

static double max_abs_diff3(const double a[3], const double b[3]) {
  double e = 0.0;
  for (int i = 0; i < 3; i++) e = fmax(e, fabs(a[i] - b[i]));
  return e;
}

/* Componentwise error relative to the vectors' size (at least 1). */
static double rel_err3(const double a[3], const double b[3]) {
  double scale = 1.0;
  for (int i = 0; i < 3; i++) scale = fmax(scale, fmax(fabs(a[i]), fabs(b[i])));
  return max_abs_diff3(a, b) / scale;
}

static void body_rotation(const double pose[WB_POSE_N], double Rgb[9]) {
  double A[9], B[9], C[9], T[9];
  wb_rot3(pose[WB_POSE_YAW], A);
  wb_rot2(pose[WB_POSE_PITCH], B);
  wb_rot1(pose[WB_POSE_ROLL], C);
  wb_matmul3(A, B, T);
  wb_matmul3(T, C, Rgb);
}

/* R_g,w straight from the header's formula. */
static void wing_rotation(const double pose[WB_POSE_N], double R[9]) {
  double Rgb[9], A[9], T[9], U[9];
  body_rotation(pose, Rgb);
  wb_rot2(0.5 * WB_PI - pose[WB_POSE_SP], A);
  wb_matmul3(Rgb, A, T);
  wb_rot1(pose[WB_POSE_POS], A);
  wb_matmul3(T, A, U);
  wb_rot3(pose[WB_POSE_ELE], A);
  wb_matmul3(U, A, T);
  wb_rot2(pose[WB_POSE_FEA], A);
  wb_matmul3(T, A, R);
}

/* ---- smooth time paths: each pose channel a sum of sines ----------------- */

typedef struct path {
  /* channels 0..6: the angles of the pose (slot 3c); 7..9: velocity */
  double mean[10], amp[10][N_SINES], freq[10][N_SINES], phase[10][N_SINES];
  double hinge[3];
} path;

static void path_random(wb_context *ctx, path *p) {
  for (int c = 0; c < 10; c++) {
    p->mean[c] = uniform(ctx, -1.0, 1.0);
    for (int m = 0; m < N_SINES; m++) {
      p->amp[c][m] = uniform(ctx, -0.8, 0.8);
      p->freq[c][m] = uniform(ctx, 0.5, 4.0);
      p->phase[c][m] = uniform(ctx, -WB_PI, WB_PI);
    }
  }
  for (int i = 0; i < 3; i++) p->hinge[i] = uniform(ctx, -0.5, 0.5);
}

/* f, f', f'' of channel c at t. */
static void path_channel(const path *p, int c, double t, double f[3]) {
  f[0] = p->mean[c];
  f[1] = f[2] = 0.0;
  for (int m = 0; m < N_SINES; m++) {
    double w = p->freq[c][m], x = w * t + p->phase[c][m], A = p->amp[c][m];
    f[0] += A * sin(x);
    f[1] += A * w * cos(x);
    f[2] -= A * w * w * sin(x);
  }
}

static void path_pose(const path *p, double t, double pose[WB_POSE_N]) {
  double f[3];
  for (int c = 0; c < 7; c++) {
    path_channel(p, c, t, f);
    for (int k = 0; k < 3; k++) pose[3 * c + k] = f[k];
  }
  for (int i = 0; i < 3; i++) {
    path_channel(p, 7 + i, t, f);
    pose[WB_POSE_VEL + i] = f[0];
    pose[WB_POSE_ACC + i] = f[1];
  }
}

static wb_wing_state path_state(const path *p, double t, wb_side side) {
  double pose[WB_POSE_N];
  path_pose(p, t, pose);
  wb_wing_state s;
  assert_int_equal(wb_wing_state_compute(pose, side, p->hinge, &s), WB_OK);
  return s;
}

static void test_rotations_orthonormal(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(11);
  void (*rot[3])(double, double[9]) = {wb_rot1, wb_rot2, wb_rot3};
  double worst = 0.0;
  for (int n = 0; n < 200; n++) {
    double R[9], e, det;
    rot[n % 3](uniform(ctx, -7.0, 7.0), R);
    mat_identity_err(R, &e, &det);
    worst = fmax(worst, fmax(e, fabs(det - 1.0)));
  }
  print_message("rotations: worst |R Rᵀ − I|, |det − 1| = %.3g\n", worst);
  assert_true(worst < 1e-14);
  /* active: R1(π/2) y = z, R2(π/2) z = x, R3(π/2) x = y */
  double R[9], q[3];
  const double ex[3] = {1, 0, 0}, ey[3] = {0, 1, 0}, ez[3] = {0, 0, 1};
  wb_rot1(0.5 * WB_PI, R);
  wb_matvec3(R, ey, q);
  assert_true(max_abs_diff3(q, ez) < 1e-15);
  wb_rot2(0.5 * WB_PI, R);
  wb_matvec3(R, ez, q);
  assert_true(max_abs_diff3(q, ex) < 1e-15);
  wb_rot3(0.5 * WB_PI, R);
  wb_matvec3(R, ex, q);
  assert_true(max_abs_diff3(q, ey) < 1e-15);
  wb_context_destroy(ctx);
}

/* ω_w, ω_b,w, ψ_w, v_b, a_w and R against the definitions (Sec. II A). */
static void test_state_against_time_differences(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(2385);
  const double h = 1e-5;
  double worst_R = 0, worst_orth = 0, worst_w = 0, worst_wbw = 0, worst_psi = 0,
         worst_vb = 0, worst_aw = 0, worst_ab = 0;
  for (int n = 0; n < N_PATHS; n++) {
    path p;
    path_random(ctx, &p);
    double t = uniform(ctx, -3.0, 3.0);
    double pose[WB_POSE_N];
    path_pose(&p, t, pose);
    wb_wing_state s = path_state(&p, t, WB_RIGHT);
    wb_wing_state sp = path_state(&p, t + h, WB_RIGHT);
    wb_wing_state sm = path_state(&p, t - h, WB_RIGHT);

    double Rf[9], e, det;
    wing_rotation(pose, Rf);
    for (int i = 0; i < 9; i++) worst_R = fmax(worst_R, fabs(Rf[i] - s.R[i]));
    mat_identity_err(s.R, &e, &det);
    worst_orth = fmax(worst_orth, fmax(e, fabs(det - 1.0)));

    /* ω_w = axial(Rᵀ Ṙ) */
    double Rdot[9], Rt[9], W[9], w[3];
    for (int i = 0; i < 9; i++) Rdot[i] = (sp.R[i] - sm.R[i]) / (2 * h);
    mat_transpose(s.R, Rt);
    wb_matmul3(Rt, Rdot, W);
    axial(W, w);
    worst_w = fmax(worst_w, rel_err3(w, s.omega));

    /* ω_b,w = axial(R_b,wᵀ Ṙ_b,w), R_b,w = R_g,bᵀ R_g,w */
    double posep[WB_POSE_N], posem[WB_POSE_N], Rgb[9], Rgbt[9], Mp[9], Mm[9], M[9];
    path_pose(&p, t + h, posep);
    path_pose(&p, t - h, posem);
    body_rotation(posep, Rgb);
    mat_transpose(Rgb, Rgbt);
    wb_matmul3(Rgbt, sp.R, Mp);
    body_rotation(posem, Rgb);
    mat_transpose(Rgb, Rgbt);
    wb_matmul3(Rgbt, sm.R, Mm);
    body_rotation(pose, Rgb);
    mat_transpose(Rgb, Rgbt);
    wb_matmul3(Rgbt, s.R, M);
    double Mdot[9], Mt[9];
    for (int i = 0; i < 9; i++) Mdot[i] = (Mp[i] - Mm[i]) / (2 * h);
    mat_transpose(M, Mt);
    wb_matmul3(Mt, Mdot, W);
    axial(W, w);
    worst_wbw = fmax(worst_wbw, rel_err3(w, s.omega_bw));
    for (int i = 0; i < 3; i++)
      worst_wbw = fmax(worst_wbw, fabs(s.omega[i] - s.omega_b[i] - s.omega_bw[i]));

    /* ψ_w = Rᵀ d(R ω_w)/dt */
    double gp[3], gm[3], d[3], q[3];
    wb_matvec3(sp.R, sp.omega, gp);
    wb_matvec3(sm.R, sm.omega, gm);
    for (int i = 0; i < 3; i++) d[i] = (gp[i] - gm[i]) / (2 * h);
    wb_mattvec3(s.R, d, q);
    worst_psi = fmax(worst_psi, rel_err3(q, s.psi));

    /* v_b: R v_b = v_g + d(R_g,b hinge)/dt */
    double hp[3], hm[3];
    body_rotation(posep, Rgb);
    wb_matvec3(Rgb, p.hinge, hp);
    body_rotation(posem, Rgb);
    wb_matvec3(Rgb, p.hinge, hm);
    for (int i = 0; i < 3; i++)
      d[i] = pose[WB_POSE_VEL + i] + (hp[i] - hm[i]) / (2 * h);
    wb_mattvec3(s.R, d, q);
    worst_vb = fmax(worst_vb, rel_err3(q, s.v_b));

    /* a_b = Rᵀ d(R v_b)/dt and a_w at a wing point: Rᵀ d(R v_w)/dt */
    wb_matvec3(sp.R, sp.v_b, gp);
    wb_matvec3(sm.R, sm.v_b, gm);
    for (int i = 0; i < 3; i++) d[i] = (gp[i] - gm[i]) / (2 * h);
    wb_mattvec3(s.R, d, q);
    worst_ab = fmax(worst_ab, rel_err3(q, s.a_b));

    double pt[3]; /* one draw per statement (initializer order is unspecified) */
    pt[0] = uniform(ctx, -0.3, 0.3);
    pt[1] = uniform(ctx, 0.0, 1.0);
    pt[2] = uniform(ctx, -0.05, 0.05);
    double v[3], a[3], vp[3], vm[3];
    wb_wing_state_point(&s, pt, v, a);
    wb_wing_state_point(&sp, pt, vp, NULL);
    wb_wing_state_point(&sm, pt, vm, NULL);
    wb_matvec3(sp.R, vp, gp);
    wb_matvec3(sm.R, vm, gm);
    for (int i = 0; i < 3; i++) d[i] = (gp[i] - gm[i]) / (2 * h);
    wb_mattvec3(s.R, d, q);
    worst_aw = fmax(worst_aw, rel_err3(q, a));
  }
  print_message("time differences over %d paths: |R − formula| %.3g, "
                "orthonormality %.3g; rel. errors ω_w %.3g, ω_b,w %.3g, ψ_w %.3g, v_b %.3g, "
                "a_b %.3g, a_w %.3g\n",
                N_PATHS, worst_R, worst_orth, worst_w, worst_wbw, worst_psi,
                worst_vb, worst_ab, worst_aw);
  assert_true(worst_R < 1e-14);
  assert_true(worst_orth < 1e-14);
  assert_true(worst_w < 1e-7);
  assert_true(worst_wbw < 1e-7);
  assert_true(worst_psi < 1e-7);
  assert_true(worst_vb < 1e-7);
  assert_true(worst_ab < 1e-7);
  assert_true(worst_aw < 1e-7);
  wb_context_destroy(ctx);
}

enum { STATE_N = 27 };

static void flatten(const wb_wing_state *s, double x[STATE_N]) {
  const double *parts[] = {s->omega_bw, s->omega_b, s->omega, s->psi, s->v_b, s->a_b};
  for (int i = 0; i < 9; i++) x[i] = s->R[i];
  for (int k = 0; k < 6; k++)
    for (int i = 0; i < 3; i++) x[9 + 3 * k + i] = parts[k][i];
}

static void random_pose(wb_context *ctx, double pose[WB_POSE_N]) {
  for (int i = 0; i < WB_POSE_N; i++) pose[i] = uniform(ctx, -2.0, 2.0);
}

static void test_tangent_against_differences(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(7);
  const double eps = 1e-6;
  double worst = 0.0, worst_value = 0.0;
  for (int n = 0; n < N_TANGENT; n++) {
    wb_side side = n % 2 ? WB_LEFT : WB_RIGHT;
    double pose[WB_POSE_N], dpose[WB_POSE_N], pp[WB_POSE_N], pm[WB_POSE_N];
    double hinge[3];
    random_pose(ctx, pose);
    random_pose(ctx, dpose);
    for (int i = 0; i < 3; i++) hinge[i] = uniform(ctx, -0.5, 0.5);
    for (int i = 0; i < WB_POSE_N; i++) {
      pp[i] = pose[i] + eps * dpose[i];
      pm[i] = pose[i] - eps * dpose[i];
    }
    wb_wing_state s, ds, s0, sp, sm;
    assert_int_equal(wb_wing_state_tangent(pose, dpose, side, hinge, &s, &ds), WB_OK);
    assert_int_equal(wb_wing_state_compute(pose, side, hinge, &s0), WB_OK);
    assert_int_equal(wb_wing_state_compute(pp, side, hinge, &sp), WB_OK);
    assert_int_equal(wb_wing_state_compute(pm, side, hinge, &sm), WB_OK);
    double x[STATE_N], x0[STATE_N], dx[STATE_N], xp[STATE_N], xm[STATE_N];
    flatten(&s, x);
    flatten(&s0, x0);
    flatten(&ds, dx);
    flatten(&sp, xp);
    flatten(&sm, xm);
    for (int i = 0; i < STATE_N; i++) {
      worst_value = fmax(worst_value, fabs(x[i] - x0[i]));
      worst = fmax(worst, wb_rel_err(dx[i], (xp[i] - xm[i]) / (2 * eps), 1.0));
    }
  }
  print_message("tangent over %d random poses and directions: worst rel. error "
                "%.3g (state from tangent vs compute: %.3g)\n",
                N_TANGENT, worst, worst_value);
  assert_true(worst <= 1e-7);
  assert_true(worst_value == 0.0);
  wb_context_destroy(ctx);
}

/* Case (n / 2) mod 4 of the body slots of a random pose: 0 left general, 1
 * at rest (attitude, rates and accelerations of roll, pitch and yaw 0), 2
 * the attitude only 0, 3 the rates and accelerations only 0. Returns 1 for
 * the body at rest. */
static int body_case(int n, double pose[WB_POSE_N]) {
  const int c = (n / 2) % 4;
  for (int a = WB_POSE_ROLL; a <= WB_POSE_YAW; a += 3)
    for (int d = 0; d < 3; d++)
      if (c == 1 || (c == 2 && d == 0) || (c == 3 && d > 0)) pose[a + d] = 0.0;
  return c == 1;
}

/* wb_wing_state_compute runs on plain doubles and drops the body joints when
 * the body is at rest; wb_wing_state_tangent runs the general chain on dual
 * numbers. Their states must agree (frames.c: to the last bit, up to the
 * sign of zeros) on a tilted turning body, a body at rest, and the cases in
 * between (angles zero but rates not, and the reverse), both sides, with and
 * without a hinge. */
static void test_plain_state_matches_dual(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(2718);
  double worst = 0.0;
  int at_rest = 0;
  for (int n = 0; n < N_PLAIN; n++) {
    wb_side side = n % 2 ? WB_LEFT : WB_RIGHT;
    double pose[WB_POSE_N], dpose[WB_POSE_N], hinge[3];
    random_pose(ctx, pose);
    random_pose(ctx, dpose);
    for (int i = 0; i < 3; i++) hinge[i] = uniform(ctx, -0.5, 0.5);
    at_rest += body_case(n, pose);
    const double *h = n % 3 ? hinge : NULL;
    wb_wing_state s, s_dual, ds;
    assert_int_equal(wb_wing_state_compute(pose, side, h, &s), WB_OK);
    assert_int_equal(wb_wing_state_tangent(pose, dpose, side, h, &s_dual, &ds), WB_OK);
    double x[STATE_N], y[STATE_N];
    flatten(&s, x);
    flatten(&s_dual, y);
    for (int i = 0; i < STATE_N; i++) {
      double scale = fmax(fabs(x[i]), fabs(y[i]));
      if (x[i] != y[i]) worst = fmax(worst, fabs(x[i] - y[i]) / scale);
    }
  }
  print_message("plain vs dual state over %d random poses (%d with the body at "
                "rest): worst rel. difference %.3g\n",
                N_PLAIN, at_rest, worst);
  assert_true(at_rest >= 250);
  assert_true(worst <= 1e-14);
  wb_context_destroy(ctx);
}

/* A body frame made from one pose carries on to the wing joints of any
 * other pose with the same body slots: wb_wing_state_framed must give
 * wb_wing_state_compute's (and, rates only, wb_wing_state_rates') state
 * bit for bit, signs of zeros included, with and without a joint memo, for
 * moving and resting bodies, both sides, with and without a hinge; a
 * non-finite wing slot fails, and a non-finite body slot fails the frame. */
static void test_framed_state_matches_compute(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(1414);
  int mismatches = 0, at_rest = 0;
  for (int n = 0; n < N_PLAIN / 4; n++) {
    const wb_side side = n % 2 ? WB_LEFT : WB_RIGHT;
    double body[WB_POSE_N], hinge[3];
    random_pose(ctx, body);
    for (int i = 0; i < 3; i++) hinge[i] = uniform(ctx, -0.5, 0.5);
    at_rest += body_case(n, body);
    const double *h = n % 3 ? hinge : NULL;
    wb_body_frame f;
    assert_int_equal(wb_body_frame_init(body, side, h, &f), WB_OK);
    wb_joint_memo memo;
    wb_joint_memo_init(&memo);
    for (int m = 0; m < 4; m++) {
      double pose[WB_POSE_N];
      memcpy(pose, body, sizeof pose);
      for (int i = 0; i < WB_POSE_SP; i++) pose[i] = uniform(ctx, -2.0, 2.0);
      if (m == 3) pose[WB_POSE_ELE] = 0.0;
      wb_wing_state s, r, fs, fr;
      assert_int_equal(wb_wing_state_compute(pose, side, h, &s), WB_OK);
      assert_int_equal(wb_wing_state_rates(pose, side, h, &r), WB_OK);
      wb_joint_memo *mm = m % 2 ? &memo : NULL;
      assert_int_equal(wb_wing_state_framed(pose, &f, 0, mm, &fs), WB_OK);
      assert_int_equal(wb_wing_state_framed(pose, &f, 1, mm, &fr), WB_OK);
      mismatches += memcmp(&s, &fs, sizeof s) != 0;
      mismatches += memcmp(r.omega_bw, fr.omega_bw, 9 * sizeof(double)) != 0 ||
                    memcmp(r.v_b, fr.v_b, sizeof r.v_b) != 0;
    }
    double bad[WB_POSE_N];
    memcpy(bad, body, sizeof bad);
    bad[WB_POSE_FEA + 1] = NAN;
    wb_wing_state s;
    assert_int_equal(wb_wing_state_framed(bad, &f, 0, NULL, &s), WB_ERR_NONFINITE);
    memcpy(bad, body, sizeof bad);
    bad[WB_POSE_PITCH + 2] = INFINITY;
    assert_int_equal(wb_body_frame_init(bad, side, h, &f), WB_ERR_NONFINITE);
  }
  print_message("framed vs computed state over %d frames (%d at rest): %d mismatches\n",
                N_PLAIN / 4, at_rest, mismatches);
  assert_true(at_rest >= 100);
  assert_int_equal(mismatches, 0);
  wb_context_destroy(ctx);
}

static void test_alpha_conventions(void **state) {
  (void)state;
  const double U = 2.385;
  const double alphas[] = {-1.4, -0.7, -0.2, 0.0, 0.31, 0.9, 1.5};
  for (size_t i = 0; i < sizeof alphas / sizeof *alphas; i++) {
    double a = alphas[i];
    /* steady translation leading edge first at incidence α */
    double v[3] = {-U * cos(a), 0.0, -U * sin(a)};
    assert_close(wb_alpha_x(v), a, 1e-15, 1e-14);
    double vy[3] = {0.0, -U * cos(a), -U * sin(a)};
    assert_close(wb_alpha_y(vy), a, 1e-15, 1e-14);
    /* flipping v_z flips α; flipping v_x (trailing edge first) keeps it */
    double fz[3] = {v[0], v[1], -v[2]}, fx[3] = {-v[0], v[1], v[2]};
    assert_close(wb_alpha_x(fz), -a, 1e-15, 1e-14);
    assert_close(wb_alpha_x(fx), a, 1e-15, 1e-14);
    double fy[3] = {vy[0], -vy[1], vy[2]};
    assert_close(wb_alpha_y(fy), a, 1e-15, 1e-14);
  }
  const double edge_on[3] = {0.0, 1.0, -3.0};
  assert_close(wb_alpha_x(edge_on), WB_PI / 2, 0, 1e-15);
}

/* Hover (θ_SP = 0, level body) at mid-downstroke: θ_pos passes 0 going from
 * +A (back) to −A, feathering −A_fea (App. C). The wing must move leading
 * edge first (−x_w), along −z_w, and forward (−x_g). */
static void test_hover_downstroke(void **state) {
  (void)state;
  const double A_fea = 0.7, rate = -2 * WB_PI * 25.0 * 1.1;
  double pose[WB_POSE_N] = {0};
  pose[WB_POSE_POS + 1] = rate;
  pose[WB_POSE_FEA] = -A_fea;
  wb_wing_state s;
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, NULL, &s), WB_OK);
  const double p[3] = {0.0, 0.04, 0.0};
  double v[3], g[3];
  wb_wing_state_point(&s, p, v, NULL);
  assert_true(v[0] < 0.0);
  assert_true(v[2] < 0.0);
  assert_close(v[1], 0.0, 1e-15, 0);
  assert_close(wb_alpha_x(v), WB_PI / 2 - A_fea, 1e-15, 1e-14);
  wb_matvec3(s.R, v, g);
  assert_true(g[0] < 0.0);
  assert_close(g[2], 0.0, 1e-14, 0);

  /* start of the downstroke: θ_pos = +A puts the tip toward the tail */
  pose[WB_POSE_POS] = 1.0;
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, NULL, &s), WB_OK);
  wb_matvec3(s.R, p, g);
  assert_true(g[0] > 0.0 && g[1] > 0.0);
  assert_close(g[2], 0.0, 1e-15, 0);

  /* x_sp is down in hover and leans toward the tail as θ_SP grows, so the
   * stroke-plane normal force −x_sp tilts forward */
  double sp_pose[WB_POSE_N] = {0};
  sp_pose[WB_POSE_SP] = 0.4;
  assert_int_equal(wb_wing_state_compute(sp_pose, WB_RIGHT, NULL, &s), WB_OK);
  assert_close(s.R[0], sin(0.4), 1e-15, 0);
  assert_close(s.R[3], 0.0, 1e-15, 0);
  assert_close(s.R[6], -cos(0.4), 1e-15, 0);
}

/* Body attitude signs (frames.h): with θ_SP = π/2 and zero wing angles the
 * wing frame is the body frame. */
static void test_body_attitude_signs(void **state) {
  (void)state;
  const double nose[3] = {-1, 0, 0}, right[3] = {0, 1, 0};
  double pose[WB_POSE_N] = {0}, g[3];
  wb_wing_state s;
  pose[WB_POSE_SP] = WB_PI / 2;
  pose[WB_POSE_PITCH] = 0.3;
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, NULL, &s), WB_OK);
  wb_matvec3(s.R, nose, g);
  assert_true(g[2] > 0.0); /* nose up */
  pose[WB_POSE_PITCH] = 0.0;
  pose[WB_POSE_ROLL] = 0.3;
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, NULL, &s), WB_OK);
  wb_matvec3(s.R, right, g);
  assert_true(g[2] > 0.0); /* right wing up */
  pose[WB_POSE_ROLL] = 0.0;
  pose[WB_POSE_YAW] = 0.3;
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, NULL, &s), WB_OK);
  wb_matvec3(s.R, nose, g);
  assert_true(g[1] < 0.0); /* nose to the left */
}

static void assert_states_equal(const wb_wing_state *a, const wb_wing_state *b,
                                double tol) {
  double x[STATE_N], y[STATE_N];
  flatten(a, x);
  flatten(b, y);
  for (int i = 0; i < STATE_N; i++) assert_close(x[i], y[i], tol, 0);
}

static void mirror_pose_copy(const double pose[WB_POSE_N], double m[WB_POSE_N]) {
  for (int i = 0; i < WB_POSE_N; i++) m[i] = pose[i];
  for (int k = 0; k < 3; k++) {
    m[WB_POSE_ROLL + k] = -pose[WB_POSE_ROLL + k];
    m[WB_POSE_YAW + k] = -pose[WB_POSE_YAW + k];
  }
  m[WB_POSE_VEL + 1] = -pose[WB_POSE_VEL + 1];
  m[WB_POSE_ACC + 1] = -pose[WB_POSE_ACC + 1];
}

static void global_point(const wb_wing_state *s, const double pose[WB_POSE_N],
                         const double hinge[3], const double p[3], double x[3]) {
  double Rgb[9], a[3], b[3];
  body_rotation(pose, Rgb);
  wb_matvec3(Rgb, hinge, a);
  wb_matvec3(s->R, p, b);
  for (int i = 0; i < 3; i++) x[i] = a[i] + b[i];
}

static void test_mirror_symmetry(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(99);
  for (int n = 0; n < 50; n++) {
    double pose[WB_POSE_N], hinge[3], p[3];
    random_pose(ctx, pose);
    for (int i = 0; i < 3; i++) {
      hinge[i] = uniform(ctx, -0.5, 0.5);
      p[i] = uniform(ctx, -0.5, 0.5);
    }
    /* mirror-symmetric motion: no lateral velocity, roll or yaw */
    double sym[WB_POSE_N];
    for (int i = 0; i < WB_POSE_N; i++) sym[i] = pose[i];
    for (int k = 0; k < 3; k++) sym[WB_POSE_ROLL + k] = sym[WB_POSE_YAW + k] = 0.0;
    sym[WB_POSE_VEL + 1] = sym[WB_POSE_ACC + 1] = 0.0;
    wb_wing_state r, l;
    assert_int_equal(wb_wing_state_compute(sym, WB_RIGHT, hinge, &r), WB_OK);
    assert_int_equal(wb_wing_state_compute(sym, WB_LEFT, hinge, &l), WB_OK);
    assert_states_equal(&l, &r, 0.0);
    double xr[3], xl[3];
    global_point(&r, sym, hinge, p, xr);
    global_point(&l, sym, hinge, p, xl);
    wb_mirror_vector(xl);
    wb_mirror_vector(xr);
    double xr_orig[3];
    global_point(&r, sym, hinge, p, xr_orig);
    assert_true(max_abs_diff3(xl, xr) < 1e-15);
    for (int i = 0; i < 3; i++)
      assert_close(xl[i], i == 1 ? -xr_orig[i] : xr_orig[i], 1e-15, 0);

    /* general motion: the left wing of the mirrored pose is the right wing
     * of the original */
    double mir[WB_POSE_N];
    mirror_pose_copy(pose, mir);
    assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, hinge, &r), WB_OK);
    assert_int_equal(wb_wing_state_compute(mir, WB_LEFT, hinge, &l), WB_OK);
    assert_states_equal(&l, &r, 0.0);
  }
  wb_context_destroy(ctx);
}

/* Independent check of the left wing in the real world: its points sit at
 * R_g,b S (hinge + R_b,w p) (S mirrors y; same wing angles as the right
 * wing), and their global velocity and acceleration, differenced in time,
 * must equal the mirrored-back R v_w and R a_w of the left wing's state. */
static void test_left_wing_real_world(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(5);
  const double h = 1e-5, ey[3] = {0, 1, 0};
  double worst_x = 0.0, worst_v = 0.0, worst_a = 0.0, worst_w = 0.0;
  for (int n = 0; n < N_PATHS; n++) {
    path p;
    path_random(ctx, &p);
    double t = uniform(ctx, -3.0, 3.0);
    double pt[3];
    pt[0] = uniform(ctx, -0.3, 0.3);
    pt[1] = uniform(ctx, 0.0, 1.0);
    pt[2] = 0.0;
    /* at t − h, t, t + h: real-world point position (relative to the CM),
     * its velocity and acceleration and the span direction from the state */
    double x[3][3], vg[3][3], ag[3][3], u[3][3], pose[3][WB_POSE_N];
    wb_wing_state s[3];
    for (int k = 0; k < 3; k++) {
      double tk = t + (k - 1) * h, wing_only[WB_POSE_N] = {0}, Rbw[9], Rgb[9];
      double q[3], b[3], v[3], a[3], mp[WB_POSE_N];
      path_pose(&p, tk, pose[k]);
      s[k] = path_state(&p, tk, WB_LEFT);
      /* R_b,w from the wing angles alone (body attitude zero) */
      for (int i = WB_POSE_POS; i < WB_POSE_ROLL; i++) wing_only[i] = pose[k][i];
      wing_rotation(wing_only, Rbw);
      wb_matvec3(Rbw, pt, q);
      for (int i = 0; i < 3; i++) b[i] = p.hinge[i] + q[i];
      wb_mirror_vector(b);
      body_rotation(pose[k], Rgb);
      wb_matvec3(Rgb, b, x[k]);
      /* the same point from the left state (mirrored world), mirrored back */
      mirror_pose_copy(pose[k], mp);
      global_point(&s[k], mp, p.hinge, pt, q);
      wb_mirror_vector(q);
      worst_x = fmax(worst_x, max_abs_diff3(q, x[k]));
      wb_wing_state_point(&s[k], pt, v, a);
      wb_matvec3(s[k].R, v, vg[k]);
      wb_matvec3(s[k].R, a, ag[k]);
      wb_matvec3(s[k].R, ey, u[k]);
      wb_mirror_vector(vg[k]);
      wb_mirror_vector(ag[k]);
      wb_mirror_vector(u[k]);
    }
    double v_fd[3], a_fd[3], du[3], w[3], wxu[3];
    for (int i = 0; i < 3; i++) {
      v_fd[i] = pose[1][WB_POSE_VEL + i] + (x[2][i] - x[0][i]) / (2 * h);
      a_fd[i] = (vg[2][i] - vg[0][i]) / (2 * h);
      du[i] = (u[2][i] - u[0][i]) / (2 * h);
    }
    worst_v = fmax(worst_v, rel_err3(v_fd, vg[1]));
    worst_a = fmax(worst_a, rel_err3(a_fd, ag[1]));
    /* ω is a pseudovector: mirrored back with x, z flipped, it turns the
     * real left wing's span direction as du/dt = ω × u */
    wb_matvec3(s[1].R, s[1].omega, w);
    wb_mirror_pseudovector(w);
    wb_cross3(w, u[1], wxu);
    worst_w = fmax(worst_w, rel_err3(du, wxu));
  }
  print_message("left wing in the real world over %d paths: position %.3g, "
                "rel. errors velocity %.3g, acceleration %.3g, span rate %.3g\n",
                N_PATHS, worst_x, worst_v, worst_a, worst_w);
  assert_true(worst_x < 1e-14);
  assert_true(worst_v < 1e-7);
  assert_true(worst_a < 1e-7);
  assert_true(worst_w < 1e-7);
  wb_context_destroy(ctx);
}

static void test_reynolds(void **state) {
  (void)state;
  const double v[3] = {3.0, 4.0, 12.0}, c = 0.0185, nu = 1.5e-5;
  double re[3];
  wb_reynolds(v, c, nu, re);
  assert_close(re[0], 13.0 * c / nu, 0, 1e-15);
  assert_close(re[1], sqrt(153.0) * c / nu, 0, 1e-15);
  assert_close(re[2], sqrt(160.0) * c / nu, 0, 1e-15);
}

static void test_mirror_helpers(void **state) {
  (void)state;
  double q[3] = {1.5, -2.0, 3.0}, w[3] = {1.5, -2.0, 3.0};
  wb_mirror_vector(q);
  wb_mirror_pseudovector(w);
  assert_close(q[0], 1.5, 0, 0);
  assert_close(q[1], 2.0, 0, 0);
  assert_close(q[2], 3.0, 0, 0);
  assert_close(w[0], -1.5, 0, 0);
  assert_close(w[1], -2.0, 0, 0);
  assert_close(w[2], -3.0, 0, 0);
}

static void test_bad_input(void **state) {
  (void)state;
  double pose[WB_POSE_N] = {0}, dpose[WB_POSE_N] = {0};
  const double zero[3] = {0, 0, 0};
  wb_wing_state s, ds, s0;
  assert_int_equal(wb_wing_state_compute(NULL, WB_RIGHT, NULL, &s), WB_ERR_NULL);
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, NULL, NULL), WB_ERR_NULL);
  assert_int_equal(wb_wing_state_tangent(pose, NULL, WB_RIGHT, NULL, &s, &ds),
                   WB_ERR_NULL);
  assert_int_equal(wb_wing_state_tangent(pose, dpose, WB_RIGHT, NULL, &s, NULL),
                   WB_ERR_NULL);
  pose[WB_POSE_FEA + 1] = NAN;
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, NULL, &s), WB_ERR_NONFINITE);
  pose[WB_POSE_FEA + 1] = 0.0;
  dpose[WB_POSE_ACC] = INFINITY;
  assert_int_equal(wb_wing_state_tangent(pose, dpose, WB_LEFT, NULL, &s, &ds),
                   WB_ERR_NONFINITE);
  const double bad_hinge[3] = {0, NAN, 0};
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, bad_hinge, &s),
                   WB_ERR_NONFINITE);
  /* NULL hinge = pivot at the centre of mass */
  pose[WB_POSE_ROLL + 1] = 1.3;
  pose[WB_POSE_VEL] = -0.7;
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, NULL, &s), WB_OK);
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, zero, &s0), WB_OK);
  assert_states_equal(&s, &s0, 0.0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_rotations_orthonormal),
      cmocka_unit_test(test_state_against_time_differences),
      cmocka_unit_test(test_tangent_against_differences),
      cmocka_unit_test(test_plain_state_matches_dual),
      cmocka_unit_test(test_framed_state_matches_compute),
      cmocka_unit_test(test_alpha_conventions),
      cmocka_unit_test(test_hover_downstroke),
      cmocka_unit_test(test_body_attitude_signs),
      cmocka_unit_test(test_mirror_symmetry),
      cmocka_unit_test(test_left_wing_real_world),
      cmocka_unit_test(test_reynolds),
      cmocka_unit_test(test_mirror_helpers),
      cmocka_unit_test(test_bad_input),
  };
  return cmocka_run_group_tests_name("frames", tests, NULL, NULL);
}
