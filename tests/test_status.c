/* Status codes, context messages, output files and INI helper errors. */
#include "test_util.h"

#include <sys/stat.h>
#include <unistd.h>

#include "base/large_alloc.h"
#include "io/ini_file.h"
#include "wingbeat/io.h"
#include "wingbeat/status.h"

static void test_strerror_covers_list(void **state) {
  (void)state;
#define CHECK_MSG(name, value, msg) assert_string_equal(wb_strerror(name), msg);
  WB_STATUS_LIST(CHECK_MSG)
#undef CHECK_MSG
  assert_string_equal(wb_strerror(12345), "unknown status");
}

static void test_context_records_detail(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(1);
  assert_non_null(ctx);
  assert_int_equal(wb_context_status(ctx), WB_OK);
  assert_int_equal(wb_fail(ctx, WB_ERR_DOMAIN, "phi = %g outside (0, 1)", 1.5),
                   WB_ERR_DOMAIN);
  assert_int_equal(wb_context_status(ctx), WB_ERR_DOMAIN);
  assert_string_equal(wb_context_message(ctx), "phi = 1.5 outside (0, 1)");
  wb_context_clear(ctx);
  assert_string_equal(wb_context_message(ctx), "");
  assert_int_equal(wb_fail(NULL, WB_ERR_IO, "dropped"), WB_ERR_IO);
  assert_string_equal(wb_context_message(NULL), "");
  wb_context_destroy(ctx);
  wb_context_destroy(NULL);
}

static void test_random_reproducible_and_uniform(void **state) {
  (void)state;
  wb_context *a = wb_context_create(42), *b = wb_context_create(42);
  double sum = 0.0, sum2 = 0.0;
  const int n = 100000;
  for (int i = 0; i < n; i++) {
    double u = wb_rand_uniform(a);
    assert_true(u >= 0.0 && u < 1.0);
    assert_true(u == wb_rand_uniform(b));
    double z = wb_rand_normal(a);
    (void)wb_rand_normal(b);
    sum += z;
    sum2 += z * z;
  }
  assert_close(sum / n, 0.0, 0.02, 0.0);
  assert_close(sum2 / n, 1.0, 0.0, 0.02);
  wb_context_destroy(a);
  wb_context_destroy(b);
}

static void test_output_is_atomic(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  char path[] = "/tmp/wbout_XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  FILE *f = fdopen(fd, "w");
  fputs("old\n", f);
  fclose(f);
  wb_output *out = wb_output_open(path, ctx);
  assert_non_null(out);
  fputs("new\n", wb_output_stream(out));
  wb_output_abort(out); /* target untouched */
  char buf[16] = {0};
  f = fopen(path, "r");
  assert_non_null(fgets(buf, sizeof buf, f));
  fclose(f);
  assert_string_equal(buf, "old\n");
  out = wb_output_open(path, ctx);
  fputs("new\n", wb_output_stream(out));
  assert_int_equal(wb_output_commit(out, ctx), WB_OK);
  struct stat info;
  assert_int_equal(stat(path, &info), 0);
  assert_int_equal(info.st_mode & 0777, 0644);
  f = fopen(path, "r");
  assert_non_null(fgets(buf, sizeof buf, f));
  fclose(f);
  assert_string_equal(buf, "new\n");
  remove(path);
  assert_null(wb_output_open("/nonexistent-dir/x.csv", ctx));
  assert_int_equal(wb_context_status(ctx), WB_ERR_IO);
  assert_non_null(strstr(wb_context_message(ctx), "/nonexistent-dir/x.csv"));
  wb_context_destroy(ctx);
}

static void write_text_file(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fputs(text, f);
  fclose(f);
}

static void assert_file_text(const char *path, const char *text) {
  char buf[64] = {0};
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  assert_string_equal(buf, text);
}

/* Files in dir named like temporaries (".tmp."). */
static int temporaries_in(const char *dir) {
  char cmd[600];
  snprintf(cmd, sizeof cmd, "ls -a '%s' | grep -c '\\.tmp\\.'", dir);
  FILE *p = popen(cmd, "r");
  int n = -1;
  assert_non_null(p);
  assert_int_equal(fscanf(p, "%d", &n), 1);
  pclose(p);
  return n;
}

static void stage_two(wb_context *ctx, const char *a, const char *b, const char *text) {
  wb_output_stage(ctx);
  wb_output *out = wb_output_open(a, ctx);
  assert_non_null(out);
  fputs(text, wb_output_stream(out));
  assert_int_equal(wb_output_commit(out, ctx), WB_OK);
  out = wb_output_open(b, ctx);
  assert_non_null(out);
  fputs(text, wb_output_stream(out));
  assert_int_equal(wb_output_commit(out, ctx), WB_OK);
}

/* A staged output replaces nothing until wb_output_commit_all; discarding
 * (or destroying the context) leaves the old files and no temporaries. */
static void test_output_stage_all_or_nothing(void **state) {
  (void)state;
  char dir[] = "/tmp/wbstage_XXXXXX", a[64], b[64];
  assert_non_null(mkdtemp(dir));
  snprintf(a, sizeof a, "%s/a.csv", dir);
  snprintf(b, sizeof b, "%s/b.json", dir);
  write_text_file(a, "old a\n");
  wb_context *ctx = wb_context_create(0);
  stage_two(ctx, a, b, "new\n");
  assert_file_text(a, "old a\n"); /* staged, not renamed */
  assert_int_equal(access(b, F_OK), -1);
  wb_output_discard_all(ctx);
  assert_file_text(a, "old a\n");
  assert_int_equal(access(b, F_OK), -1);
  assert_int_equal(temporaries_in(dir), 0);
  stage_two(ctx, a, b, "new\n");
  wb_context_destroy(ctx); /* also discards */
  assert_file_text(a, "old a\n");
  assert_int_equal(temporaries_in(dir), 0);
  ctx = wb_context_create(0);
  stage_two(ctx, a, b, "new\n");
  assert_int_equal(wb_output_commit_all(ctx), WB_OK);
  assert_file_text(a, "new\n");
  assert_file_text(b, "new\n");
  assert_int_equal(temporaries_in(dir), 0);
  /* the stage has ended: the next output is renamed at once */
  wb_output *out = wb_output_open(a, ctx);
  fputs("direct\n", wb_output_stream(out));
  assert_int_equal(wb_output_commit(out, ctx), WB_OK);
  assert_file_text(a, "direct\n");
  /* an output that cannot be opened while staging: the caller discards */
  wb_output_stage(ctx);
  out = wb_output_open(a, ctx);
  fputs("lost\n", wb_output_stream(out));
  assert_int_equal(wb_output_commit(out, ctx), WB_OK);
  char missing[96];
  snprintf(missing, sizeof missing, "%s/no-such-dir/s.json", dir);
  assert_null(wb_output_open(missing, ctx));
  assert_non_null(strstr(wb_context_message(ctx), "no-such-dir"));
  assert_int_not_equal(wb_output_check(missing, ctx), WB_OK);
  wb_output_discard_all(ctx);
  assert_file_text(a, "direct\n");
  wb_context_destroy(ctx);
  remove(a);
  remove(b);
  assert_int_equal(rmdir(dir), 0);
}

/* Outputs replace regular files only: a FIFO, a device and a directory are
 * refused (and left as they are); a symbolic link is written through. */
static void test_output_never_onto_non_files(void **state) {
  (void)state;
  char dir[] = "/tmp/wbkind_XXXXXX", fifo[64], target[64], link[64], dangling[64];
  assert_non_null(mkdtemp(dir));
  snprintf(fifo, sizeof fifo, "%s/fifo", dir);
  snprintf(target, sizeof target, "%s/target.csv", dir);
  snprintf(link, sizeof link, "%s/link.csv", dir);
  snprintf(dangling, sizeof dangling, "%s/dangling.csv", dir);
  assert_int_equal(mkfifo(fifo, 0644), 0);
  wb_context *ctx = wb_context_create(0);
  const char *refused[] = {fifo, "/dev/null", dir};
  const char *kind[] = {"FIFO", "character device", "directory"};
  for (int i = 0; i < 3; i++) {
    assert_int_equal(wb_output_check(refused[i], ctx), WB_ERR_IO);
    assert_null(wb_output_open(refused[i], ctx));
    assert_int_equal(wb_context_status(ctx), WB_ERR_IO);
    assert_non_null(strstr(wb_context_message(ctx), refused[i]));
    assert_non_null(strstr(wb_context_message(ctx), kind[i]));
  }
  struct stat sb;
  assert_int_equal(lstat(fifo, &sb), 0);
  assert_true(S_ISFIFO(sb.st_mode));
  assert_int_equal(stat("/dev/null", &sb), 0);
  assert_true(S_ISCHR(sb.st_mode));
  /* through a symbolic link: the link stays, its target gets the text */
  write_text_file(target, "old\n");
  assert_int_equal(symlink("target.csv", link), 0);
  assert_int_equal(wb_output_check(link, ctx), WB_OK);
  wb_output *out = wb_output_open(link, ctx);
  assert_non_null(out);
  fputs("new\n", wb_output_stream(out));
  assert_int_equal(wb_output_commit(out, ctx), WB_OK);
  assert_int_equal(lstat(link, &sb), 0);
  assert_true(S_ISLNK(sb.st_mode));
  assert_file_text(target, "new\n");
  /* a link to nothing, or to a FIFO, is refused */
  assert_int_equal(symlink("nothing-here", dangling), 0);
  assert_null(wb_output_open(dangling, ctx));
  assert_non_null(strstr(wb_context_message(ctx), "symbolic link"));
  remove(dangling);
  assert_int_equal(symlink("fifo", dangling), 0);
  assert_null(wb_output_open(dangling, ctx));
  assert_non_null(strstr(wb_context_message(ctx), "FIFO"));
  /* a target replaced by a FIFO between open and commit is not renamed over */
  out = wb_output_open(target, ctx);
  assert_non_null(out);
  remove(target);
  assert_int_equal(mkfifo(target, 0644), 0);
  assert_int_equal(wb_output_commit(out, ctx), WB_ERR_IO);
  assert_int_equal(lstat(target, &sb), 0);
  assert_true(S_ISFIFO(sb.st_mode));
  assert_int_equal(temporaries_in(dir), 0);
  wb_context_destroy(ctx);
  remove(target);
  remove(link);
  remove(dangling);
  remove(fifo);
  assert_int_equal(rmdir(dir), 0);
}

/* Warnings are kept in order, once each, up to WB_WARNINGS_KEPT, and change
 * no status. */
static void test_context_warnings(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  assert_int_equal(wb_context_warning_count(ctx), 0);
  wb_warn(ctx, "amplitude %g rad", 60.0);
  wb_warn(ctx, "amplitude %g rad", 60.0);
  wb_warn(ctx, "second");
  assert_int_equal(wb_context_warning_count(ctx), 2);
  assert_string_equal(wb_context_warning(ctx, 0), "amplitude 60 rad");
  assert_string_equal(wb_context_warning(ctx, 1), "second");
  assert_string_equal(wb_context_warning(ctx, 2), "");
  assert_int_equal(wb_context_status(ctx), WB_OK);
  for (int i = 0; i < 40; i++) wb_warn(ctx, "w%d", i);
  assert_int_equal(wb_context_warning_count(ctx), WB_WARNINGS_KEPT);
  assert_non_null(strstr(wb_context_warning(ctx, WB_WARNINGS_KEPT - 1), "dropped"));
  wb_context_clear_warnings(ctx);
  assert_int_equal(wb_context_warning_count(ctx), 0);
  wb_warn(NULL, "dropped");
  assert_int_equal(wb_context_warning_count(NULL), 0);
  wb_context_destroy(ctx);
}

static void test_ini_errors_name_line_and_key(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_ini *ini = NULL;
  assert_int_equal(wb_ini_read_string("[a]\nx = 1\nnot a key line\n", "t.ini", &ini, ctx),
                   WB_ERR_PARSE);
  assert_non_null(strstr(wb_context_message(ctx), "t.ini:3:"));
  assert_int_equal(wb_ini_read_string("[a]\nx = 1\nx = 2\n", "t.ini", &ini, ctx),
                   WB_ERR_PARSE);
  assert_non_null(strstr(wb_context_message(ctx), "t.ini:3: [a] x: given twice (first at line 2)"));
  /* the first of several, named after the reader went on through many more
   * keys (the entries it named were reallocated under it) */
  char many[8192] = "[s]\nk = 1\nk = 2\n";
  for (int i = 0; i < 400; i++)
    snprintf(many + strlen(many), sizeof many - strlen(many), "k%d = %d\n", i, i);
  strcat(many, "k = 3\n");
  assert_int_equal(wb_ini_read_string(many, "m.ini", &ini, ctx), WB_ERR_PARSE);
  assert_string_equal(wb_context_message(ctx), "m.ini:3: [s] k: given twice (first at line 2)");
  assert_int_equal(wb_ini_read("/nonexistent.ini", &ini, ctx), WB_ERR_IO);

  /* long values continue on indented lines */
  assert_int_equal(wb_ini_read_string("[a]\nlist = 1 2\n  3 4\n\t5\ny = 1\n", "c.ini",
                                      &ini, ctx),
                   WB_OK);
  const wb_ini_entry *cont = wb_ini_find(ini, "a", "list");
  assert_non_null(cont);
  assert_string_equal(cont->value, "1 2 3 4 5");
  /* the public accessors (wingbeat/ini.h) */
  assert_string_equal(wb_ini_name(ini), "c.ini");
  assert_int_equal(wb_ini_section_count(ini), 1);
  assert_string_equal(wb_ini_section_name(ini, 0), "a");
  assert_null(wb_ini_section_name(ini, 1));
  assert_null(wb_ini_section_name(ini, -1));
  wb_ini_free(ini);
  assert_int_equal(wb_ini_read_string("; comment\n[a]\nx = 2.5\ny = abc\nz_deg = 90\n"
                                      "w = inf\nlist = 1, 2 3\nk = 7\n",
                                      "u.ini", &ini, ctx),
                   WB_OK);
  double v = 0;
  assert_int_equal(wb_ini_double(ini, "a", "x", 1, &v, ctx), WB_OK);
  assert_close(v, 2.5, 0, 0);
  assert_int_equal(wb_ini_double(ini, "a", "y", 1, &v, ctx), WB_ERR_PARSE);
  assert_string_equal(wb_context_message(ctx), "u.ini:4: [a] y: not a number");
  assert_int_equal(wb_ini_angle(ini, "a", "z", 1, &v, ctx), WB_OK);
  assert_close(v, M_PI / 2, 0, 1e-15);
  assert_int_equal(wb_ini_double(ini, "a", "w", 1, &v, ctx), WB_ERR_NONFINITE);
  assert_int_equal(wb_ini_double(ini, "a", "missing", 1, &v, ctx), WB_ERR_MISSING_KEY);
  assert_non_null(strstr(wb_context_message(ctx), "missing key 'missing'"));
  v = 9;
  assert_int_equal(wb_ini_double(ini, "a", "missing", 0, &v, ctx), WB_OK);
  assert_close(v, 9, 0, 0);
  double *list = NULL;
  int n = 0;
  assert_int_equal(wb_ini_double_list(ini, "a", "list", 1, 0, &list, &n, ctx), WB_OK);
  assert_int_equal(n, 3);
  assert_close(list[2], 3, 0, 0);
  free(list);
  assert_int_equal(wb_ini_check_all_used(ini, ctx), WB_ERR_UNKNOWN_KEY);
  assert_string_equal(wb_context_message(ctx), "u.ini:8: [a]: unknown key 'k'");
  int k = 0;
  assert_int_equal(wb_ini_int(ini, "a", "k", 1, &k, ctx), WB_OK);
  assert_int_equal(k, 7);
  assert_int_equal(wb_ini_check_all_used(ini, ctx), WB_OK);
  const char *allowed[] = {"b", NULL};
  assert_int_equal(wb_ini_check_sections(ini, allowed, ctx), WB_ERR_UNKNOWN_KEY);
  assert_non_null(strstr(wb_context_message(ctx), "unknown section [a]"));
  wb_ini_free(ini);
  wb_context_destroy(ctx);
}

/* A string of n characters: `pattern` repeated (malloc'd). */
static char *repeated(const char *pattern, size_t n) {
  char *s = malloc(n + 1);
  assert_non_null(s);
  for (size_t i = 0; i < n; i++) s[i] = pattern[i % strlen(pattern)];
  s[n] = '\0';
  return s;
}

/* The value of [a] x in `text` (read as a string and as a file) */
static void assert_value_reads_back(const char *text, const char *expected) {
  wb_context *ctx = wb_context_create(0);
  char *path = wb_write_temp(text, ".ini");
  for (int from_file = 0; from_file < 2; from_file++) {
    wb_ini *ini = NULL;
    wb_status st = from_file ? wb_ini_read(path, &ini, ctx)
                             : wb_ini_read_string(text, "long.ini", &ini, ctx);
    if (st != WB_OK) fail_msg("%s", wb_context_message(ctx));
    const char *v = NULL;
    assert_int_equal(wb_ini_string(ini, "a", "x", 1, &v, ctx), WB_OK);
    assert_string_equal(v, expected);
    assert_int_equal(wb_ini_check_all_used(ini, ctx), WB_ERR_UNKNOWN_KEY); /* y after it */
    assert_non_null(strstr(wb_context_message(ctx), "unknown key 'y'"));
    wb_ini_free(ini);
  }
  remove(path);
  free(path);
  wb_context_destroy(ctx);
}

static char *format(const char *fmt, const char *a, const char *b) {
  size_t n = strlen(fmt) + strlen(a) + strlen(b) + 1;
  char *s = malloc(n);
  assert_non_null(s);
  snprintf(s, n, fmt, a, b);
  return s;
}

/* Lines longer than libinih's 200-byte buffer read back exactly (values,
 * comments, section headers with a comment, continuation lines), in pieces
 * of every length around the buffer's. */
static void test_ini_long_lines_read_back(void **state) {
  (void)state;
  static const char *const patterns[] = {"a", "ab c", "p/q.csv (fnv1a64:0123), ", "x;y#z "};
  for (size_t p = 0; p < sizeof patterns / sizeof *patterns; p++)
    for (size_t n = 150; n < 1300; n += 37) {
      char *v = repeated(patterns[p], n);
      size_t len = strlen(v);
      while (len > 0 && v[len - 1] == ' ') v[--len] = '\0'; /* values are stripped */
      char *comment = repeated("; comment ", n);
      char *text = format("%s\n[a] ; c\nx = %s ; a comment\ny = 1\n", comment, v);
      assert_value_reads_back(text, v);
      free(text);
      /* the long part on a continuation line, and a key line cut before '=' */
      text = format("[a]%s\nx = first\n  %s\ny = 1\n", "", v);
      char *joined = format("first %s%s", v, "");
      assert_value_reads_back(text, joined);
      free(joined);
      free(text);
      free(comment);
      free(v);
    }
}

/* What the reader cannot hold is an error naming the line, never cut. */
static void test_ini_limits_named(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(0);
  wb_ini *ini = NULL;
  char *name50 = repeated("n", 50), *name49 = repeated("m", 49);
  char *text = format("[a]\nx = 1\n[%s]\nx = 2\n[%s]\n", name49, name50);
  assert_int_equal(wb_ini_read_string(text, "s.ini", &ini, ctx), WB_ERR_PARSE);
  assert_string_equal(wb_context_message(ctx),
                      "s.ini:5: section name longer than 49 characters");
  free(text);
  text = format("[a]\nx = 1\n[%s]\n%s = 2\n  3\n", name49, name50);
  assert_int_equal(wb_ini_read_string(text, "k.ini", &ini, ctx), WB_OK);
  assert_true(wb_ini_has_section(ini, name49));
  const char *v = NULL;
  assert_int_equal(wb_ini_string(ini, name49, name50, 1, &v, ctx), WB_OK);
  assert_string_equal(v, "2 3"); /* a key longer than inih's name buffer keeps its continuation */
  wb_ini_free(ini);
  free(text);
  free(name49);
  free(name50);

  char *long_comment = repeated("; comment ", 500);
  text = format("[a] %s\nx = 1\n%s\n", long_comment, long_comment);
  assert_int_equal(wb_ini_read_string(text, "c.ini", &ini, ctx), WB_OK);
  assert_int_equal(wb_ini_string(ini, "a", "x", 1, &v, ctx), WB_OK);
  assert_string_equal(v, "1");
  wb_ini_free(ini);
  free(text);
  free(long_comment);

  /* the line of a syntax error after long lines is the file's */
  char *v300 = repeated("v", 300);
  text = format("[a]\nx = %s\n  %s\nnot a key line\n", v300, v300);
  assert_int_equal(wb_ini_read_string(text, "e.ini", &ini, ctx), WB_ERR_PARSE);
  assert_string_equal(wb_context_message(ctx),
                      "e.ini:4: syntax error (expected [section] or key = value)");
  free(text);
  free(v300);

  char *huge = repeated("1 ", WB_INI_LINE_MAX);
  text = format("[a]\nx = 1\ny = %s%s\n", huge, "");
  assert_int_equal(wb_ini_read_string(text, "h.ini", &ini, ctx), WB_ERR_PARSE);
  assert_string_equal(wb_context_message(ctx), "h.ini:3: line longer than 1048576 characters");
  free(text);
  free(huge);

  /* a run of blanks wider than a piece cannot be cut without losing it */
  char *blanks = repeated(" ", 400);
  text = format("[a]\nx = 1%s2\n", blanks, "");
  assert_int_equal(wb_ini_read_string(text, "b.ini", &ini, ctx), WB_ERR_PARSE);
  assert_non_null(strstr(wb_context_message(ctx), "b.ini:2: line too long to split"));
  free(text);
  free(blanks);

  static const char nul[] = "[a]\nx = 1\ny = 2\0z = 3\n";
  char *path = wb_write_temp("", ".ini");
  FILE *f = fopen(path, "wb");
  assert_non_null(f);
  fwrite(nul, 1, sizeof nul - 1, f);
  fclose(f);
  assert_int_equal(wb_ini_read(path, &ini, ctx), WB_ERR_PARSE);
  assert_non_null(strstr(wb_context_message(ctx), ":3: NUL byte"));
  remove(path);
  free(path);
  wb_context_destroy(ctx);
}

/* wb_path_resolve (io.h) and wb_context_forward (status.h). */
static void test_path_resolve_and_forward(void **state) {
  (void)state;
  wb_context *ctx = wb_context_create(1);
  char out[64];
  assert_int_equal(wb_path_resolve("runs/a.csv", "moth.ini", out, sizeof out, ctx), WB_OK);
  assert_string_equal(out, "runs/moth.ini");
  assert_int_equal(wb_path_resolve("a.csv", "moth.ini", out, sizeof out, ctx), WB_OK);
  assert_string_equal(out, "moth.ini");
  assert_int_equal(wb_path_resolve("runs/a.csv", "/abs/m.ini", out, sizeof out, ctx), WB_OK);
  assert_string_equal(out, "/abs/m.ini");
  assert_int_equal(wb_path_resolve("runs/a.csv", "embedded:x/m.ini", out, sizeof out, ctx),
                   WB_OK);
  assert_string_equal(out, "embedded:x/m.ini");
  assert_int_equal(
      wb_path_resolve("embedded:hawkmoth/insect.ini", "wing.ini", out, sizeof out, ctx), WB_OK);
  assert_string_equal(out, "embedded:hawkmoth/wing.ini");
  assert_int_equal(wb_path_resolve("embedded:insect.ini", "wing.ini", out, sizeof out, ctx),
                   WB_OK);
  assert_string_equal(out, "embedded:wing.ini");
  assert_int_equal(wb_path_resolve("runs/a.csv", "moth.ini", out, 8, ctx), WB_ERR_DOMAIN);
  assert_int_equal(wb_path_resolve(NULL, "m.ini", out, sizeof out, ctx), WB_ERR_NULL);

  wb_context *from = wb_context_create(2);
  assert_int_equal(wb_context_forward(ctx, from), WB_OK);
  wb_warn(from, "odd %d", 1);
  wb_fail(from, WB_ERR_PARSE, "f.ini:3: bad");
  wb_context_clear(ctx);
  assert_int_equal(wb_context_forward(ctx, from), WB_ERR_PARSE);
  assert_string_equal(wb_context_message(ctx), "f.ini:3: bad");
  assert_int_equal(wb_context_warning_count(ctx), 1);
  assert_string_equal(wb_context_warning(ctx, 0), "odd 1");
  assert_int_equal(wb_context_forward(NULL, from), WB_ERR_PARSE);
  assert_int_equal(wb_context_forward(ctx, NULL), WB_OK);
  wb_context_destroy(from);
  wb_context_destroy(ctx);
}

/* base/large_alloc.h: zeroed at every size (small, just under and over
 * the 2 MB of a huge page), large ones 2 MB-aligned, writable to the last
 * byte; NULL when count × size overflows. */
static void test_large_calloc(void **state) {
  (void)state;
  const size_t sizes[] = {1, 1000, (1u << 21) - 8, 1u << 21, 3u * (1u << 20) + 24};
  for (size_t k = 0; k < sizeof sizes / sizeof *sizes; k++) {
    const size_t n = sizes[k] / sizeof(double) + 1;
    double *v = wb_large_calloc(n, sizeof *v);
    assert_non_null(v);
    if (n * sizeof *v >= (1u << 21)) assert_int_equal((uintptr_t)v % (1u << 21), 0);
    for (size_t i = 0; i < n; i++) assert_true(v[i] == 0.0);
    v[n - 1] = 2.385;
    free(v);
  }
  assert_null(wb_large_calloc(SIZE_MAX / 8 + 1, 8));
  void *z = wb_large_calloc(0, 8);
  assert_non_null(z);
  free(z);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_strerror_covers_list),
      cmocka_unit_test(test_path_resolve_and_forward),
      cmocka_unit_test(test_context_records_detail),
      cmocka_unit_test(test_random_reproducible_and_uniform),
      cmocka_unit_test(test_output_is_atomic),
      cmocka_unit_test(test_output_stage_all_or_nothing),
      cmocka_unit_test(test_output_never_onto_non_files),
      cmocka_unit_test(test_context_warnings),
      cmocka_unit_test(test_ini_errors_name_line_and_key),
      cmocka_unit_test(test_ini_long_lines_read_back),
      cmocka_unit_test(test_ini_limits_named),
      cmocka_unit_test(test_large_calloc),
  };
  return cmocka_run_group_tests_name("status", tests, NULL, NULL);
}
