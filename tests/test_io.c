/* Kinematics and insect file readers: every error kind with its status and
 * FILE:LINE, round trips of good files into waveform and signal
 * parameters, the shipped (embedded) insects and their hover kinematics. */
#include "test_util.h"

#include <sys/stat.h>
#include <unistd.h>

#include "wingbeat/wingbeat.h"

#define DEG (M_PI / 180.0)

/* A valid symmetric file; the error cases below edit one line of it. */
static const char BASE[] =
    "[kinematics]\n"              /* 1 */
    "frequency = 25\n"            /* 2 */
    "[positional]\n"              /* 3 */
    "family = paper_positional\n" /* 4 */
    "amplitude_deg = 60\n"        /* 5 */
    "shape = 0.9\n"               /* 6 */
    "[elevation]\n"               /* 7 */
    "family = constant\n"         /* 8 */
    "[feathering]\n"              /* 9 */
    "family = paper_feathering\n" /* 10 */
    "amplitude_deg = 50\n"        /* 11 */
    "shape = 0.9\n";              /* 12 */

/* BASE with line `line` (1-based) replaced by `text` (several lines allowed;
 * "" deletes it), then `append` added. Returns a malloc'd string. */
static char *edit(int line, const char *text, const char *append) {
  size_t n = sizeof BASE + strlen(text) + strlen(append) + 2;
  char *out = malloc(n);
  out[0] = '\0';
  const char *p = BASE;
  for (int i = 1; *p; i++) {
    const char *end = strchr(p, '\n') + 1;
    if (i == line) {
      strcat(out, text);
      if (*text) strcat(out, "\n");
    } else {
      strncat(out, p, (size_t)(end - p));
    }
    p = end;
  }
  strcat(out, append);
  return out;
}

/* Reads `text` from a temporary file; expects `status` and a message that
 * starts with "PATH:LINE:". */
static void expect_kinematics_error(char *text, wb_status status, int line) {
  char *path = wb_write_temp(text, ".ini");
  assert_non_null(path);
  wb_context *ctx = wb_context_create(0);
  wb_kinematics *k = (wb_kinematics *)&k; /* must be reset to NULL */
  wb_status st = wb_kinematics_read(path, &k, ctx);
  char where[300];
  snprintf(where, sizeof where, "%s:%d:", path, line);
  const char *msg = wb_context_message(ctx);
  if (st != status || strncmp(msg, where, strlen(where)) != 0)
    fail_msg("status %d (%s), want %d; message '%s', want prefix '%s'\nfile:\n%s", st,
             wb_strerror(st), status, msg, where, text);
  assert_null(k);
  /* A NULL context loses only the detail. */
  assert_int_equal(wb_kinematics_read(path, &k, NULL), status);
  wb_context_destroy(ctx);
  remove(path);
  free(path);
  free(text);
}

static void test_kinematics_error_kinds(void **state) {
  (void)state;
  expect_kinematics_error(edit(0, "", "[wings]\nspan = 1\n"), WB_ERR_UNKNOWN_KEY,
                          13); /* the header's line */
  expect_kinematics_error(edit(0, "", "phase_dg = 3\n"), WB_ERR_UNKNOWN_KEY, 13);
  /* a missing key at its section header's line */
  expect_kinematics_error(edit(8, "offset = 0", ""), WB_ERR_MISSING_KEY, 7);
  expect_kinematics_error(edit(4, "family = paper_positonal", ""), WB_ERR_PARSE, 4);
  expect_kinematics_error(edit(5, "amplitude_deg = sixty", ""), WB_ERR_PARSE, 5);
  expect_kinematics_error(edit(5, "amplitude_deg = nan", ""), WB_ERR_NONFINITE, 5);
  expect_kinematics_error(edit(6, "shape = 1.5", ""), WB_ERR_DOMAIN, 6);
  expect_kinematics_error(edit(2, "frequency = 0", ""), WB_ERR_DOMAIN, 2);
  expect_kinematics_error(edit(2, "frequency = -25", ""), WB_ERR_DOMAIN, 2);
  expect_kinematics_error(edit(5, "amplitude_deg = 60\namplitude = 1", ""), WB_ERR_PARSE,
                          5);
  expect_kinematics_error(edit(8, "family = spline\ny_deg = 1, 2", ""), WB_ERR_DOMAIN, 9);
  /* further kinds */
  expect_kinematics_error(edit(2, "frequency = 25\nsymmetric = 2", ""), WB_ERR_DOMAIN, 3);
  expect_kinematics_error(edit(2, "frequency = 25\nsymmetric = 0", ""), WB_ERR_UNKNOWN_KEY,
                          4); /* [positional]'s header */
  expect_kinematics_error(edit(8, "family = paper_elevation\nmode = 3", ""), WB_ERR_DOMAIN,
                          9);
  expect_kinematics_error(edit(8, "family = fourier\norder = 2\na_deg = 1 2 3", ""),
                          WB_ERR_SIZE, 10);
  expect_kinematics_error(edit(8, "family = fourier", ""), WB_ERR_MISSING_KEY, 7);
  expect_kinematics_error(
      edit(8, "family = spline\ny_deg = 0 1 0 -1\nknots = 0 0.5 0.25 0.75", ""),
      WB_ERR_DOMAIN, 10);
  expect_kinematics_error(edit(8, "family = spline\ny_deg = 0 1 0 -1\nsamples = 5", ""),
                          WB_ERR_SIZE, 10);
  expect_kinematics_error(edit(0, "", "[body.forward]\nkind = wobble\n"), WB_ERR_PARSE, 14);
  expect_kinematics_error(edit(0, "", "[body.forward]\nmean = 1\n"), WB_ERR_MISSING_KEY, 13);
  expect_kinematics_error(edit(0, "", "[body.forward]\nkind = constant\namplitude = 1\n"),
                          WB_ERR_UNKNOWN_KEY, 15);
  expect_kinematics_error(edit(0, "", "[body.pitch]\nkind = table\nt = 0 1 2\ny_deg = 0 1\n"),
                          WB_ERR_SIZE, 16);
  expect_kinematics_error(edit(0, "", "[body.pitch]\nkind = table\nt = 0 2 1\ny_deg = 0 1 2\n"),
                          WB_ERR_DOMAIN, 15);
  expect_kinematics_error(edit(0, "", "[body.fwd]\nkind = constant\n"), WB_ERR_UNKNOWN_KEY,
                          13);
  expect_kinematics_error(edit(0, "", "[body.roll]\nkind = sinusoid\nmean = 1\nmean_deg = 1\n"),
                          WB_ERR_PARSE, 16);
  expect_kinematics_error(edit(3, "positional", ""), WB_ERR_PARSE, 3);
  /* finite but absurd: the pose (rates, accelerations) would overflow */
  expect_kinematics_error(edit(2, "frequency = 1e300", ""), WB_ERR_DOMAIN, 2);
  expect_kinematics_error(edit(2, "frequency = 1e30", ""), WB_ERR_DOMAIN, 2);
  expect_kinematics_error(edit(5, "amplitude = 1e300", ""), WB_ERR_DOMAIN, 5);
  expect_kinematics_error(edit(12, "shape = 0.9\nphase = 0.1\noffset = -3e299", ""),
                          WB_ERR_DOMAIN, 14);
  expect_kinematics_error(
      edit(0, "", "[body.forward]\nkind = sinusoid\namplitude = 1\nfrequency = 1e300\n"),
      WB_ERR_DOMAIN, 16);
  expect_kinematics_error(edit(0, "", "[body.pitch]\nkind = constant\nmean = 1e60\n"),
                          WB_ERR_DOMAIN, 15);
}

static void test_kinematics_missing_inputs(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_kinematics *k = NULL;
  assert_int_equal(wb_kinematics_read("/nonexistent/hover.ini", &k, ctx), WB_ERR_IO);
  assert_non_null(strstr(wb_context_message(ctx), "/nonexistent/hover.ini"));
  assert_null(k);
  assert_int_equal(wb_kinematics_read("embedded:nope/hover.ini", &k, ctx), WB_ERR_NOT_FOUND);
  assert_non_null(strstr(wb_context_message(ctx), "embedded:nope/hover.ini"));
  assert_int_equal(wb_kinematics_read(NULL, &k, ctx), WB_ERR_NULL);
  /* a missing angle section: no line to name, but the section */
  char *text = strdup(BASE);
  *strstr(text, "[feathering]") = '\0';
  char *path = wb_write_temp(text, ".ini");
  assert_int_equal(wb_kinematics_read(path, &k, ctx), WB_ERR_MISSING_KEY);
  assert_non_null(strstr(wb_context_message(ctx), "missing section [feathering]"));
  remove(path);
  free(path);
  free(text);
  wb_context_destroy(ctx);
}

/* Reads `path` as a kinematics file; expects `status` and `want` in the
 * message. */
static void expect_read_fails(const char *path, wb_status status, const char *want) {
  wb_context *ctx = wb_context_create(0);
  wb_kinematics *k = NULL;
  wb_status st = wb_kinematics_read(path, &k, ctx);
  if (st != status || !strstr(wb_context_message(ctx), want))
    fail_msg("%s: status %d, want %d; message '%s', want '%s'", path, st, status,
             wb_context_message(ctx), want);
  assert_null(k);
  wb_context_destroy(ctx);
}

/* Inputs that are not regular files, or too large, are refused before any
 * reading (/dev/zero and a FIFO never end; a directory reads as empty); a
 * symlink to a regular file is read; a NUL byte names its line. */
static void test_input_files_bounded(void **state) {
  (void)state;
  expect_read_fails("/dev/zero", WB_ERR_IO, "/dev/zero: not a regular file (a device)");
  expect_read_fails("/tmp", WB_ERR_IO, "/tmp: not a regular file (a directory)");
  char fifo[] = "/tmp/wbfifoXXXXXX";
  int fd = mkstemp(fifo);
  assert_true(fd >= 0);
  close(fd);
  remove(fifo);
  assert_int_equal(mkfifo(fifo, 0600), 0);
  expect_read_fails(fifo, WB_ERR_IO, "not a regular file (a FIFO)");
  remove(fifo);

  char *path = wb_write_temp(BASE, ".ini");
  assert_non_null(path);
  char link[300];
  snprintf(link, sizeof link, "%s.link.ini", path);
  assert_int_equal(symlink(path, link), 0);
  wb_context *ctx = wb_context_create(0);
  wb_kinematics *k = NULL;
  if (wb_kinematics_read(link, &k, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
  wb_kinematics_destroy(k);
  remove(link);
  /* one byte over the INI limit (a sparse file: the size alone decides) */
  FILE *f = fopen(path, "r+");
  assert_non_null(f);
  assert_int_equal(ftruncate(fileno(f), (off_t)WB_INI_FILE_MAX_BYTES + 1), 0);
  fclose(f);
  expect_read_fails(path, WB_ERR_SIZE, "bytes, over the limit of 4 MiB");
  remove(path);
  free(path);

  /* a NUL byte: inih would drop the rest of the line silently */
  static const char nul[] = "[kinematics]\nfrequency = 25\0 junk\n";
  path = wb_write_temp("", ".ini");
  f = fopen(path, "wb");
  fwrite(nul, 1, sizeof nul - 1, f);
  fclose(f);
  char where[300];
  snprintf(where, sizeof where, "%s:2: NUL byte", path);
  expect_read_fails(path, WB_ERR_PARSE, where);
  /* the same in a flight record and in a record-like text file */
  wb_record *r = NULL;
  assert_int_equal(wb_record_read(path, &r, ctx), WB_ERR_PARSE);
  assert_non_null(strstr(wb_context_message(ctx), where));
  remove(path);
  free(path);
  assert_int_equal(wb_record_read("/dev/zero", &r, ctx), WB_ERR_IO);
  assert_non_null(strstr(wb_context_message(ctx), "not a regular file"));
  assert_null(r);

  /* a wing whose outline CSV is /dev/zero: named with the wing file's line */
  path = wb_write_temp("[wing]\nplanform = polygon\nfile = /dev/zero\n", ".ini");
  wb_wing *w = NULL;
  assert_int_equal(wb_wing_read(path, &w, ctx), WB_ERR_IO);
  snprintf(where, sizeof where, "%s:3: [wing] file: /dev/zero: not a regular file", path);
  if (!strstr(wb_context_message(ctx), where))
    fail_msg("'%s', want '%s'", wb_context_message(ctx), where);
  remove(path);
  free(path);

  /* the fit's provenance hash */
  uint64_t h = 0;
  assert_int_equal(wb_fit_hash_file("/dev/zero", &h, ctx), WB_ERR_IO);
  assert_non_null(strstr(wb_context_message(ctx), "/dev/zero: not a regular file"));
  wb_context_destroy(ctx);
}

static double param(const wb_waveform *w, const char *name) {
  int j = wb_waveform_param_index(w, name);
  if (j < 0) fail_msg("no parameter '%s'", name);
  return wb_waveform_params(w)[j];
}

static void test_kinematics_round_trip_symmetric(void **state) {
  (void)state;
  static const char text[] =
      "; comment\n"
      "[kinematics]\nfrequency = 26.3\nsymmetric = 1\n"
      "[positional]\nfamily = paper_positional\noffset = 0.1\namplitude_deg = 60\n"
      "shape = 0.9\n"
      "[elevation]\nfamily = bw_elevation\nmode = 2\namplitude_deg = 10\nphase_deg = 30\n"
      "[feathering]\nfamily = paper_feathering\namplitude = 0.9\nshape = 0.95\n"
      "phase_deg = -20\n"
      "[body.forward]\nkind = sinusoid\nmean = 2\namplitude = 1\nfrequency = 2.5\n"
      "phase_deg = 60\n"
      "[body.stroke_plane]\nkind = constant\nmean_deg = 20\n"
      "[body.pitch]\nkind = table\nt = 0, 0.1, 0.2\ny_deg = 0, 10, 20\n";
  char *path = wb_write_temp(text, ".ini");
  wb_context *ctx = wb_context_create(0);
  wb_kinematics *k = NULL;
  assert_int_equal(wb_kinematics_read(path, &k, ctx), WB_OK);
  assert_close(wb_kinematics_frequency(k), 26.3, 0, 1e-15);
  assert_int_equal(wb_kinematics_symmetric(k), 1);

  const wb_waveform *pos = wb_kinematics_angle(k, WB_RIGHT, WB_ANGLE_POSITIONAL);
  assert_int_equal(wb_waveform_family_of(pos), WB_WAVEFORM_PAPER_POSITIONAL);
  assert_close(param(pos, "offset"), 0.1, 0, 1e-15);
  assert_close(param(pos, "amplitude"), 60 * DEG, 0, 1e-15);
  assert_close(param(pos, "shape"), 0.9, 0, 1e-15);

  const wb_waveform *ele = wb_kinematics_angle(k, WB_RIGHT, WB_ANGLE_ELEVATION);
  assert_int_equal(wb_waveform_family_of(ele), WB_WAVEFORM_BW_ELEVATION);
  assert_int_equal(wb_waveform_mode(ele), 2);
  assert_close(param(ele, "amplitude"), 10 * DEG, 0, 1e-15);
  assert_close(param(ele, "phase"), 30 * DEG, 0, 1e-15);
  assert_close(param(ele, "offset"), 0.0, 0, 0);

  const wb_waveform *fea = wb_kinematics_angle(k, WB_RIGHT, WB_ANGLE_FEATHERING);
  assert_int_equal(wb_waveform_family_of(fea), WB_WAVEFORM_PAPER_FEATHERING);
  assert_close(param(fea, "amplitude"), 0.9, 0, 1e-15);
  assert_close(param(fea, "shape"), 0.95, 0, 1e-15);
  assert_close(param(fea, "phase"), -20 * DEG, 0, 1e-15);
  /* the symmetric left wing uses the right's waveforms */
  assert_ptr_equal(wb_kinematics_angle(k, WB_LEFT, WB_ANGLE_FEATHERING), fea);

  const wb_signal *fwd = wb_kinematics_body(k, WB_BODY_FORWARD);
  assert_int_equal(wb_signal_kind_of(fwd), WB_SIGNAL_SINUSOID);
  const double *sp = wb_signal_params(fwd);
  assert_close(sp[wb_signal_param_index(fwd, "mean")], 2, 0, 0);
  assert_close(sp[wb_signal_param_index(fwd, "amplitude")], 1, 0, 0);
  assert_close(sp[wb_signal_param_index(fwd, "frequency")], 2.5, 0, 0);
  assert_close(sp[wb_signal_param_index(fwd, "phase")], 60 * DEG, 0, 1e-15);
  const wb_signal *spa = wb_kinematics_body(k, WB_BODY_STROKE_PLANE);
  assert_int_equal(wb_signal_kind_of(spa), WB_SIGNAL_CONSTANT);
  assert_close(wb_signal_params(spa)[0], 20 * DEG, 0, 1e-15);
  const wb_signal *pitch = wb_kinematics_body(k, WB_BODY_PITCH);
  assert_int_equal(wb_signal_kind_of(pitch), WB_SIGNAL_TABLE);
  assert_int_equal(wb_signal_param_count(pitch), 3);
  assert_close(wb_signal_times(pitch)[2], 0.2, 0, 0);
  assert_close(wb_signal_params(pitch)[1], 10 * DEG, 0, 1e-15);
  /* missing body sections are constant zero */
  const wb_signal *lat = wb_kinematics_body(k, WB_BODY_LATERAL);
  assert_int_equal(wb_signal_kind_of(lat), WB_SIGNAL_CONSTANT);
  assert_close(wb_signal_params(lat)[0], 0, 0, 0);

  wb_kinematics_destroy(k);
  wb_context_destroy(ctx);
  remove(path);
  free(path);
}

static void test_kinematics_round_trip_asymmetric(void **state) {
  (void)state;
  static const char text[] =
      "[kinematics]\nfrequency = 188\nsymmetric = 0\n"
      "[right.positional]\nfamily = fourier\norder = 2\na0_deg = 5\na_deg = 60, 0\n"
      "b_deg = 0 10\n"
      "[right.elevation]\nfamily = spline\nsamples = 4\ny_deg = 0 5 0 -5\n"
      "knots = 0 0.25 0.5 0.75\noffset_deg = 1\n"
      "[right.feathering]\nfamily = bw_pitch\namplitude_deg = 45\nshape = 2\n"
      "[left.positional]\nfamily = bw_stroke\namplitude_deg = 70\nshape = 0.5\n"
      "[left.elevation]\nfamily = constant\noffset_deg = -3\n"
      "[left.feathering]\nfamily = spline\ny = 0.1 0.2 0.3 0.4 0.5\n";
  char *path = wb_write_temp(text, ".ini");
  wb_context *ctx = wb_context_create(0);
  wb_kinematics *k = NULL;
  wb_status st = wb_kinematics_read(path, &k, ctx);
  if (st != WB_OK) fail_msg("%s", wb_context_message(ctx));
  assert_int_equal(wb_kinematics_symmetric(k), 0);

  const wb_waveform *f = wb_kinematics_angle(k, WB_RIGHT, WB_ANGLE_POSITIONAL);
  assert_int_equal(wb_waveform_family_of(f), WB_WAVEFORM_FOURIER);
  assert_int_equal(wb_waveform_param_count(f), 5);
  const double want[5] = {5 * DEG, 60 * DEG, 0, 0, 10 * DEG}; /* a0 a1 b1 a2 b2 */
  for (int j = 0; j < 5; j++) assert_close(wb_waveform_params(f)[j], want[j], 0, 1e-15);
  assert_close(param(f, "a1"), 60 * DEG, 0, 1e-15);
  assert_close(param(f, "b2"), 10 * DEG, 0, 1e-15);

  const wb_waveform *s = wb_kinematics_angle(k, WB_RIGHT, WB_ANGLE_ELEVATION);
  assert_int_equal(wb_waveform_family_of(s), WB_WAVEFORM_SPLINE);
  assert_int_equal(wb_waveform_param_count(s), 5);
  assert_close(wb_waveform_params(s)[0], 1 * DEG, 0, 1e-15);
  assert_close(wb_waveform_params(s)[2], 5 * DEG, 0, 1e-15);
  assert_close(wb_waveform_params(s)[4], -5 * DEG, 0, 1e-15);
  assert_close(wb_waveform_knots(s)[1], M_PI / 2, 0, 1e-15);
  assert_close(wb_waveform_knots(s)[3], 1.5 * M_PI, 0, 1e-15);

  const wb_waveform *lp = wb_kinematics_angle(k, WB_LEFT, WB_ANGLE_POSITIONAL);
  assert_int_equal(wb_waveform_family_of(lp), WB_WAVEFORM_BW_STROKE);
  assert_close(param(lp, "amplitude"), 70 * DEG, 0, 1e-15);
  const wb_waveform *le = wb_kinematics_angle(k, WB_LEFT, WB_ANGLE_ELEVATION);
  assert_close(param(le, "offset"), -3 * DEG, 0, 1e-15);
  const wb_waveform *lf = wb_kinematics_angle(k, WB_LEFT, WB_ANGLE_FEATHERING);
  assert_int_equal(wb_waveform_param_count(lf), 6);
  assert_close(wb_waveform_params(lf)[5], 0.5, 0, 1e-15); /* radians */
  assert_close(wb_waveform_knots(lf)[1], 2 * M_PI / 5, 0, 1e-14); /* uniform */

  wb_kinematics_destroy(k);
  wb_context_destroy(ctx);
  remove(path);
  free(path);
}

static int ends_with(const char *s, const char *suffix) {
  size_t n = strlen(s), m = strlen(suffix);
  return n >= m && strcmp(s + n - m, suffix) == 0;
}

/* Angle of attack at mid-downstroke (t = T/4, θ_pos = 0 moving forward) at
 * 70 % span on the feathering axis: 90° − A_fea for App. C kinematics with
 * φ_fea ≥ 0.9, whatever the elevation, since θ̇_ele = θ̇_fea = 0 there. */
static double mid_downstroke_alpha(const wb_insect *in, const wb_kinematics *k) {
  double pose[WB_POSE_N];
  wb_kinematics_pose(k, WB_RIGHT, 0.25 / wb_kinematics_frequency(k), pose, NULL);
  assert_close(pose[WB_POSE_POS], 0.0, 1e-12, 0);
  assert_true(pose[WB_POSE_POS + 1] < 0.0);
  wb_wing_state s;
  assert_int_equal(wb_wing_state_compute(pose, WB_RIGHT, in->hinge, &s), WB_OK);
  const wb_wing_integrals *wi = wb_wing_integrals_of(in->wing);
  const double p[3] = {0.0, wi->y_root + 0.7 * wi->length, 0.0};
  double v[3];
  wb_wing_state_point(&s, p, v, NULL);
  return wb_alpha_x(v);
}

static void test_embedded_insects_load(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  int count = 0;
  for (const char *const *name = wb_embedded_names(); *name; name++) {
    if (!ends_with(*name, "/insect.ini")) continue;
    char path[256];
    snprintf(path, sizeof path, "embedded:%s", *name);
    wb_insect *in = NULL;
    if (wb_insect_read(path, &in, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
    assert_non_null(in->wing);
    assert_true(in->body_mass > 0);
    assert_close(in->density, 1.225, 0, 0);
    assert_close(in->viscosity, 1.5e-5, 0, 0);
    assert_close(in->gravity, 9.81, 0, 0);
    /* its default kinematics: an embedded file beside it */
    char want[256];
    snprintf(want, sizeof want, "embedded:%.*s/hover.ini",
             (int)(strlen(*name) - strlen("/insect.ini")), *name);
    assert_string_equal(in->kinematics, want);
    wb_kinematics *k = NULL;
    if (wb_kinematics_read(in->kinematics, &k, ctx) != WB_OK)
      fail_msg("%s", wb_context_message(ctx));
    wb_kinematics_destroy(k);
    wb_insect_destroy(in);
    count++;
  }
  assert_true(count >= 3);
  wb_context_destroy(ctx);
}

static void test_shipped_values(void **state) {
  (void)state;
  static const struct {
    const char *name;
    double body_mass, frequency, half_amplitude_deg, alpha_deg;
  } want[] = {{"hawkmoth", 1.6e-3, 25, 60, 35},
              {"fruitfly", 1.8e-6, 188, 72.5, 40},
              {"bumblebee", 1.75e-4, 116, 58, 35}};
  wb_context *ctx = wb_context_create(0);
  for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
    char path[128];
    snprintf(path, sizeof path, "embedded:%s/insect.ini", want[i].name);
    wb_insect *in = NULL;
    if (wb_insect_read(path, &in, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
    assert_string_equal(in->name, want[i].name);
    assert_close(in->body_mass, want[i].body_mass, 0, 1e-15);
    wb_kinematics *k = NULL;
    assert_int_equal(wb_kinematics_read(in->kinematics, &k, ctx), WB_OK);
    assert_close(wb_kinematics_frequency(k), want[i].frequency, 0, 0);
    const wb_waveform *pos = wb_kinematics_angle(k, WB_RIGHT, WB_ANGLE_POSITIONAL);
    assert_close(param(pos, "amplitude"), want[i].half_amplitude_deg * DEG, 0, 1e-15);
    /* the angle of attack the hover files' comments promise */
    assert_close(mid_downstroke_alpha(in, k) / DEG, want[i].alpha_deg, 1e-9, 0);
    wb_kinematics_destroy(k);
    wb_insect_destroy(in);
  }
  wb_context_destroy(ctx);
}

/* Reads an insect file from text; returns the status, message in ctx. */
static wb_status read_insect_text(const char *text, char **path, wb_insect **in,
                                  wb_context *ctx) {
  *path = wb_write_temp(text, ".ini");
  assert_non_null(*path);
  return wb_insect_read(*path, in, ctx);
}

static void test_insect_errors(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_insect *in = NULL;
  char *path = NULL;
  char where[300];

  /* a missing wing file fails naming it, at the line that names it */
  assert_int_not_equal(read_insect_text("[insect]\nname = moth\nbody_mass = 1e-3\n"
                                        "wing = no_such_wing.ini\n",
                                        &path, &in, ctx),
                       WB_OK);
  assert_null(in);
  snprintf(where, sizeof where, "%s:4: [insect] wing:", path);
  assert_non_null(strstr(wb_context_message(ctx), where));
  assert_non_null(strstr(wb_context_message(ctx), "no_such_wing.ini"));
  remove(path);
  free(path);

  static const struct {
    const char *text;
    wb_status status;
    int line;
  } cases[] = {
      {"[insect]\nname = moth\nbody_mass = -1\nwing = embedded:hawkmoth/wing.ini\n",
       WB_ERR_DOMAIN, 3},
      {"[insect]\nname = moth\nbody_mass = 1e-3\nwing = embedded:hawkmoth/wing.ini\n"
       "wings = 2\n",
       WB_ERR_UNKNOWN_KEY, 5},
      {"[insect]\nname = moth\nwing = embedded:hawkmoth/wing.ini\n", WB_ERR_MISSING_KEY,
       1}, /* [insect]'s line */
      {"[insect]\nname = moth\nbody_mass = 1e-3\nwing = embedded:hawkmoth/wing.ini\n"
       "[air]\ndensity = 0\n",
       WB_ERR_DOMAIN, 6},
      {"[insect]\nname = moth\nbody_mass = 1e-3\nwing = embedded:hawkmoth/wing.ini\n"
       "[water]\ndensity = 1000\n", /* at the header's line */
       WB_ERR_UNKNOWN_KEY, 5},
      {"[insect]\nname = moth\nbody_mass = 1e-3\nwing = embedded:hawkmoth/wing.ini\n"
       "hinge_x = 1 mm\n",
       WB_ERR_PARSE, 5},
      {"[insect]\nname = a-name-of-more-than-sixty-three-characters-is-too-long-for-wb_insect\n"
       "body_mass = 1e-3\nwing = embedded:hawkmoth/wing.ini\n",
       WB_ERR_DOMAIN, 2},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    wb_status st = read_insect_text(cases[i].text, &path, &in, ctx);
    snprintf(where, sizeof where, "%s:%d:", path, cases[i].line);
    if (st != cases[i].status || strncmp(wb_context_message(ctx), where, strlen(where)))
      fail_msg("case %zu: status %d, message '%s'", i, st, wb_context_message(ctx));
    assert_null(in);
    remove(path);
    free(path);
  }
  assert_int_equal(wb_insect_read("/nonexistent/insect.ini", &in, ctx), WB_ERR_IO);
  assert_int_equal(wb_insect_read("embedded:nobody/insect.ini", &in, ctx), WB_ERR_NOT_FOUND);
  wb_insect_destroy(NULL);
  wb_context_destroy(ctx);
}

static void test_insect_paths_and_defaults(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_insect *in = NULL;
  char *path = NULL;
  wb_status st = read_insect_text("[insect]\nname = moth\nbody_mass = 2e-3\n"
                                  "wing = embedded:hawkmoth/wing.ini\n"
                                  "kinematics = flights/hover.ini\nhinge_y = 0.004\n",
                                  &path, &in, ctx);
  if (st != WB_OK) fail_msg("%s", wb_context_message(ctx));
  /* relative to the insect file's directory (/tmp) */
  assert_string_equal(in->kinematics, "/tmp/flights/hover.ini");
  assert_close(in->hinge[0], 0, 0, 0);
  assert_close(in->hinge[1], 0.004, 0, 0);
  assert_close(in->density, 1.225, 0, 0);
  assert_close(in->viscosity, 1.5e-5, 0, 0);
  assert_close(in->gravity, 9.81, 0, 0);
  wb_insect_destroy(in);
  remove(path);
  free(path);

  st = read_insect_text("[insect]\nname = moth\nbody_mass = 2e-3\n"
                        "wing = embedded:hawkmoth/wing.ini\n"
                        "kinematics = /abs/hover.ini\n[air]\ndensity = 1.0\n"
                        "viscosity = 2e-5\ngravity = 0\n",
                        &path, &in, ctx);
  assert_int_equal(st, WB_OK);
  assert_string_equal(in->kinematics, "/abs/hover.ini");
  assert_close(in->density, 1.0, 0, 0);
  assert_close(in->viscosity, 2e-5, 0, 0);
  assert_close(in->gravity, 0, 0, 0);
  wb_insect_destroy(in);
  remove(path);
  free(path);
  wb_context_destroy(ctx);
}

/* The kinematics writer: what wb_kinematics_read reads back is the same. */
static void test_kinematics_writer(void **state) {
  (void)state;
  static const char *const sources[] = {
      "embedded:hawkmoth/hover.ini",
      "embedded:hawkmoth/forward-2.1.ini",
      "embedded:robot/stroke.ini",
      /* knots as fractions whose phase /2π printed reads back one ulp off */
      WB_SOURCE_DIR "/tests/fuzz/crashers/fuzz_kinematics-spline-knot-roundtrip.ini",
      /* the default knots 2π i / 13, which no fraction of the cycle gives back */
      WB_SOURCE_DIR "/tests/fuzz/crashers/fuzz_kinematics-spline-default-knots.ini"};
  const size_t nsources = sizeof sources / sizeof sources[0];
  wb_context *ctx = wb_context_create(3);
  for (size_t c = 0; c < nsources * 2; c++) {
    wb_kinematics *k = NULL;
    if (wb_kinematics_read(sources[c / 2], &k, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
    if (c % 2) { /* asymmetric, with other families and a moving body */
      assert_int_equal(wb_kinematics_set_symmetric(k, 0, ctx), WB_OK);
      wb_waveform *w = wb_waveform_create(WB_WAVEFORM_FOURIER, 3, ctx);
      double fp[7] = {0.1, 0.9, -0.2, 0.05, 0.3, -0.01, 0.02};
      assert_int_equal(wb_waveform_set_params(w, fp, ctx), WB_OK);
      assert_int_equal(wb_kinematics_set_angle(k, WB_LEFT, WB_ANGLE_FEATHERING, w, ctx), WB_OK);
      wb_waveform_destroy(w);
      w = wb_waveform_create(WB_WAVEFORM_SPLINE, 6, ctx);
      double sp[7] = {0.01, 0.5, 0.2, -0.3, -0.5, -0.1, 0.25};
      double knots[6] = {0, 1, 2, 3.3, 4, 5.5};
      assert_int_equal(wb_waveform_set_params(w, sp, ctx), WB_OK);
      assert_int_equal(wb_waveform_set_knots(w, knots, ctx), WB_OK);
      assert_int_equal(wb_kinematics_set_angle(k, WB_RIGHT, WB_ANGLE_ELEVATION, w, ctx), WB_OK);
      wb_waveform_destroy(w);
      wb_signal *sig = wb_signal_create_sinusoid(0.3, 0.1, 2.5, 0.7, ctx);
      assert_non_null(sig);
      assert_int_equal(wb_kinematics_set_body(k, WB_BODY_PITCH, sig, ctx), WB_OK);
      wb_signal_destroy(sig);
      double t[4] = {0, 0.01, 0.02, 0.05}, y[4] = {1, 1.5, 1.2, 0.8};
      sig = wb_signal_create_table(4, t, y, ctx);
      assert_non_null(sig);
      assert_int_equal(wb_kinematics_set_body(k, WB_BODY_VERTICAL, sig, ctx), WB_OK);
      wb_signal_destroy(sig);
    }
    char *path = wb_write_temp("", ".ini");
    /* comment lines as long as optimize writes for long problem paths */
    char comment[600] = "round trip\nproblem ";
    while (strlen(comment) < 500) strcat(comment, "/a-long-directory-name");
    strcat(comment, ".ini\nsecond line");
    assert_int_equal(wb_kinematics_write(k, path, comment, ctx), WB_OK);
    wb_kinematics *back = NULL;
    if (wb_kinematics_read(path, &back, ctx) != WB_OK) fail_msg("%s", wb_context_message(ctx));
    int np = wb_kinematics_param_count(k);
    assert_int_equal(wb_kinematics_param_count(back), np);
    assert_int_equal(wb_kinematics_symmetric(back), wb_kinematics_symmetric(k));
    double a[128], b[128];
    assert_true(np <= 128);
    wb_kinematics_get_params(k, a);
    wb_kinematics_get_params(back, b);
    for (int i = 0; i < np; i++) assert_close(b[i], a[i], 0, 0);
    /* the knots to the bit */
    for (int side = 0; side < 2; side++)
      for (int angle = 0; angle < 3; angle++) {
        const wb_waveform *wa = wb_kinematics_angle(k, (wb_side)side, (wb_wing_angle)angle);
        const wb_waveform *wb = wb_kinematics_angle(back, (wb_side)side, (wb_wing_angle)angle);
        const double *ka = wb_waveform_knots(wa), *kb = wb_waveform_knots(wb);
        assert_int_equal(ka != NULL, kb != NULL);
        for (int i = 0; ka && i < wb_waveform_param_count(wa) - 1; i++)
          if (ka[i] != kb[i])
            fail_msg("%s: knot %d of side %d angle %d: %.17g read back as %.17g", sources[c / 2],
                     i, side, angle, ka[i], kb[i]);
      }
    /* the same motion, knots included */
    for (int side = 0; side < 2; side++)
      for (int i = 0; i < 7; i++) {
        double pa[WB_POSE_N], pb[WB_POSE_N];
        wb_kinematics_pose(k, (wb_side)side, 0.0123 * i, pa, NULL);
        wb_kinematics_pose(back, (wb_side)side, 0.0123 * i, pb, NULL);
        for (int j = 0; j < WB_POSE_N; j++) assert_close(pb[j], pa[j], 1e-13, 1e-13);
      }
    wb_kinematics_destroy(k);
    wb_kinematics_destroy(back);
    remove(path);
    free(path);
  }
  wb_context_destroy(ctx);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_kinematics_error_kinds),
      cmocka_unit_test(test_kinematics_missing_inputs),
      cmocka_unit_test(test_input_files_bounded),
      cmocka_unit_test(test_kinematics_round_trip_symmetric),
      cmocka_unit_test(test_kinematics_round_trip_asymmetric),
      cmocka_unit_test(test_kinematics_writer),
      cmocka_unit_test(test_embedded_insects_load),
      cmocka_unit_test(test_shipped_values),
      cmocka_unit_test(test_insect_errors),
      cmocka_unit_test(test_insect_paths_and_defaults),
  };
  return cmocka_run_group_tests_name("io", tests, NULL, NULL);
}
