/* Sweep file reader (wb_sweep_read): the format is README "Sweep file".
 *
 *     [sweep]
 *     problem = hawkmoth-hover-min-power ; a shipped problem or a problem
 *                            ; file relative to this file; or, instead,
 *     insect = hawkmoth      ; an insect (shipped name or file) with
 *     kinematics = k.ini     ; optional kinematics, model, coefficients and
 *     model, coefficients, steps ; steps, as in a problem file (task eval)
 *     task = optimize        ; eval | optimize (default: optimize with a
 *                            ; problem, eval with an insect)
 *     design = grid          ; grid | list | lhs | sobol
 *     points = 100           ; lhs and sobol: the number of points
 *     seed = 1               ; lhs (default 1) and sobol (a digital shift;
 *                            ; none without), and the multistart's seed
 *     starts, backend, max_evaluations ; override the problem's
 *
 *     [parameter.NAME]       ; one per swept parameter, in column order
 *     values = 1 2 3         ; grid and list: the values, or
 *     from = 1               ; an evenly spaced range of `count` values
 *     to = 3                 ; (spacing = linear, the default, or log)
 *     count = 3
 *     lower = 1              ; lhs and sobol: the interval
 *     upper = 3
 *
 * NAME: insect.{body_mass,density,viscosity,gravity},
 * kinematics.PARAM (a kinematics parameter: the start's value, and the
 * variable's start when PARAM is a variable), problem.{steps,
 * max_evaluations}, variable.VAR.{lower,upper,start}, constraint.C.value;
 * a name ending in _deg takes an angle in degrees. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "wingbeat/ini.h"
#include "wingbeat/io.h"

#include "optimize_impl.h"
#include "sweep_impl.h"

static const double PI = 3.14159265358979323846;

/* ---- helpers ------------------------------------------------------------------------------- */

static int has_prefix(const char *s, const char *prefix) {
  return strncmp(s, prefix, strlen(prefix)) == 0;
}

/* "FILE:LINE: [section] key: message" at the key, or at the section when
 * the key is absent or NULL. */
static wb_status fail_key(wb_ini *ini, const char *section, const char *key, wb_status status,
                          const char *message, wb_context *ctx) {
  const wb_ini_entry *e = key ? wb_ini_find(ini, section, key) : NULL;
  if (e) return wb_ini_fail_entry(ini, e, status, message, ctx);
  return wb_fail(ctx, status, "%s:%d: [%s]: %s", wb_ini_name(ini),
                 wb_ini_section_line(ini, section), section, message);
}

/* The whole text of a file (at most WB_INI_FILE_MAX_BYTES), or of the
 * shipped "embedded:NAME", malloc'd. As every other input (wingbeat/io.h):
 * only a regular file is read (a directory, FIFO or device is refused
 * without blocking or reading), and a NUL byte is an error naming its line
 * (the INI reader would stop there and drop the rest of the file). */
static wb_status read_text(const char *path, char **text, wb_context *ctx) {
  if (has_prefix(path, WB_EMBEDDED_PREFIX)) {
    const char *shipped = wb_embedded_file(path + strlen(WB_EMBEDDED_PREFIX));
    if (!shipped) return wb_fail(ctx, WB_ERR_NOT_FOUND, "%s: no shipped file of that name", path);
    return (*text = strdup(shipped)) ? WB_OK : wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  }
  int fd = open(path, O_RDONLY | O_NONBLOCK);
  if (fd < 0) return wb_fail(ctx, WB_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
  struct stat sb;
  if (fstat(fd, &sb) != 0) {
    const int err = errno;
    close(fd);
    return wb_fail(ctx, WB_ERR_IO, "%s: cannot open: %s", path, strerror(err));
  }
  if (!S_ISREG(sb.st_mode)) {
    close(fd);
    const char *what = S_ISDIR(sb.st_mode)    ? "a directory"
                       : S_ISFIFO(sb.st_mode) ? "a FIFO"
                       : S_ISCHR(sb.st_mode) || S_ISBLK(sb.st_mode) ? "a device"
                                                                     : "a special file";
    return wb_fail(ctx, WB_ERR_IO, "%s: not a regular file (%s)", path, what);
  }
  if ((unsigned long long)sb.st_size > WB_INI_FILE_MAX_BYTES) {
    close(fd);
    return wb_fail(ctx, WB_ERR_SIZE, "%s: %lld bytes, over the limit of %zu MiB for this kind of file",
                   path, (long long)sb.st_size, WB_INI_FILE_MAX_BYTES >> 20);
  }
  FILE *f = fdopen(fd, "rb");
  if (!f) {
    close(fd);
    return wb_fail(ctx, WB_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
  }
  char *buf = malloc(WB_INI_FILE_MAX_BYTES + 1);
  size_t n = buf ? fread(buf, 1, WB_INI_FILE_MAX_BYTES + 1, f) : 0;
  const int bad = ferror(f);
  fclose(f);
  if (!buf) return wb_fail(ctx, WB_ERR_NOMEM, "%s: out of memory", path);
  wb_status st = WB_OK;
  if (bad) st = wb_fail(ctx, WB_ERR_IO, "%s: read error", path);
  else if (n > WB_INI_FILE_MAX_BYTES)
    st = wb_fail(ctx, WB_ERR_SIZE, "%s: grew over the limit of %zu MiB while read", path,
                 WB_INI_FILE_MAX_BYTES >> 20);
  else if (memchr(buf, '\0', n)) {
    int line = 1;
    for (const char *p = buf; *p; p++) line += *p == '\n';
    st = wb_fail(ctx, WB_ERR_PARSE, "%s:%d: NUL byte (not a text file)", path, line);
  }
  if (st != WB_OK) {
    free(buf);
    return st;
  }
  buf[n] = '\0';
  *text = buf;
  return WB_OK;
}

/* FNV-1a of the sweep file's text: a resumed CSV must be of the same file. */
static uint64_t fnv1a(const char *s) {
  uint64_t h = 1469598103934665603ULL;
  for (; *s; s++) h = (h ^ (unsigned char)*s) * 1099511628211ULL;
  return h;
}

/* ---- the base ------------------------------------------------------------------------------- */

/* A shipped problem's name, or a problem file relative to the sweep. */
static wb_status base_problem(wb_ini *ini, wb_sweep *s, const char *v, wb_context *ctx) {
  char name[WB_SPEC_PATH_MAX - 16];
  if (!strpbrk(v, "/:") && !strstr(v, ".ini")) {
    if (snprintf(name, sizeof name, "problems/%s.ini", v) >= (int)sizeof name)
      return fail_key(ini, "sweep", "problem", WB_ERR_DOMAIN, "name too long", ctx);
    const char *text = wb_problem_embedded_file(name);
    if (!text) return fail_key(ini, "sweep", "problem", WB_ERR_NOT_FOUND, "no shipped problem of that name", ctx);
    snprintf(s->base_name, sizeof s->base_name, "%s%s", WB_EMBEDDED_PREFIX, name);
    return (s->base_text = strdup(text)) ? WB_OK : wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  }
  if (wb_path_resolve(wb_ini_name(ini), v, s->base_name, sizeof s->base_name, ctx) != WB_OK)
    return wb_ini_fail_from(ini, wb_ini_find(ini, "sweep", "problem"), "sweep", WB_ERR_DOMAIN, ctx);
  const size_t prefix = strlen(WB_EMBEDDED_PREFIX);
  if (has_prefix(s->base_name, WB_EMBEDDED_PREFIX)) {
    const char *text = wb_problem_embedded_file(s->base_name + prefix);
    if (!text) return fail_key(ini, "sweep", "problem", WB_ERR_NOT_FOUND, "no shipped problem of that name", ctx);
    return (s->base_text = strdup(text)) ? WB_OK : wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  }
  if (read_text(s->base_name, &s->base_text, ctx) != WB_OK)
    return wb_ini_fail_from(ini, wb_ini_find(ini, "sweep", "problem"), "sweep", WB_ERR_IO, ctx);
  return WB_OK;
}

/* An insect with kinematics: a problem of one fixed variable whose
 * objective is the power, written as text that resolves its paths
 * relative to the sweep file. */
static wb_status base_insect(wb_ini *ini, wb_sweep *s, wb_context *ctx) {
  static const char *const keys[] = {"insect", "kinematics", "model", "coefficients", "steps"};
  char text[4096];
  int used = snprintf(text, sizeof text, "[problem]\nname = sweep\n");
  for (int k = 0; k < 5; k++) {
    const char *v = NULL;
    if (wb_ini_string(ini, "sweep", keys[k], 0, &v, ctx) != WB_OK) return wb_context_status(ctx);
    if (v && strchr(v, '\n'))
      return fail_key(ini, "sweep", keys[k], WB_ERR_PARSE, "a single line expected", ctx);
    if (v) used += snprintf(text + used, sizeof text - (size_t)used, "%s = %s\n", keys[k], v);
    if (used >= (int)sizeof text) return fail_key(ini, "sweep", keys[k], WB_ERR_DOMAIN, "too long", ctx);
  }
  snprintf(text + used, sizeof text - (size_t)used,
           "[variable.frequency]\nfixed = 1\n[objective]\nquantity = power\nsense = minimize\n");
  snprintf(s->base_name, sizeof s->base_name, "%s", s->path);
  return (s->base_text = strdup(text)) ? WB_OK : wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
}

/* ---- [sweep] ------------------------------------------------------------------------------- */

static wb_status read_choice(wb_ini *ini, const char *key, const char *const *choices, int *out,
                             wb_context *ctx) {
  const char *v = NULL;
  wb_status st = wb_ini_string(ini, "sweep", key, 0, &v, ctx);
  if (st != WB_OK || !v) return st;
  for (int i = 0; choices[i]; i++)
    if (strcmp(v, choices[i]) == 0) {
      *out = i;
      return WB_OK;
    }
  char msg[160] = "must be one of:";
  for (int i = 0; choices[i]; i++)
    snprintf(msg + strlen(msg), sizeof msg - strlen(msg), " %s", choices[i]);
  return fail_key(ini, "sweep", key, WB_ERR_PARSE, msg, ctx);
}

static wb_status read_sweep_section(wb_ini *ini, wb_sweep *s, wb_context *ctx) {
  if (!wb_ini_has_section(ini, "sweep"))
    return wb_fail(ctx, WB_ERR_MISSING_KEY, "%s: missing section [sweep]", s->path);
  const int has_problem = wb_ini_find(ini, "sweep", "problem") != NULL;
  const int has_insect = wb_ini_find(ini, "sweep", "insect") != NULL;
  if (has_problem == has_insect)
    return fail_key(ini, "sweep", NULL, WB_ERR_MISSING_KEY,
                    "give either `problem` or `insect` (with optional kinematics)", ctx);
  wb_status st;
  if (has_problem) {
    const char *v;
    st = wb_ini_string(ini, "sweep", "problem", 1, &v, ctx);
    if (st == WB_OK) st = base_problem(ini, s, v, ctx);
    static const char *const insect_keys[] = {"kinematics", "model", "coefficients", "steps"};
    for (int k = 0; k < 4 && st == WB_OK; k++)
      if (wb_ini_find(ini, "sweep", insect_keys[k]))
        st = fail_key(ini, "sweep", insect_keys[k], WB_ERR_UNKNOWN_KEY,
                      "belongs with `insect`; a problem names its own", ctx);
  } else {
    st = base_insect(ini, s, ctx);
  }
  if (st != WB_OK) return st;
  static const char *const tasks[] = {"eval", "optimize", NULL};
  static const char *const designs[] = {"grid", "list", "lhs", "sobol", NULL};
  int task = has_problem, design = DESIGN_GRID;
  st = read_choice(ini, "task", tasks, &task, ctx);
  if (st == WB_OK && task && has_insect)
    st = fail_key(ini, "sweep", "task", WB_ERR_DOMAIN,
                  "an insect with kinematics has nothing to optimize: task = eval, or a problem", ctx);
  if (st == WB_OK) st = read_choice(ini, "design", designs, &design, ctx);
  s->optimize = task;
  s->design = (sweep_design)design;
  int points = 0, starts = 0, max_eval = 0;
  const int sampled = s->design == DESIGN_LHS || s->design == DESIGN_SOBOL;
  if (st == WB_OK && sampled) st = wb_ini_require(ini, "sweep", "points", 0, ctx);
  if (st == WB_OK && sampled) st = wb_ini_int(ini, "sweep", "points", 1, &points, ctx);
  if (st == WB_OK && sampled && (points < 1 || points > 100000000))
    st = fail_key(ini, "sweep", "points", WB_ERR_DOMAIN, "must be 1 ... 1e8", ctx);
  if (st == WB_OK && !sampled && wb_ini_find(ini, "sweep", "points"))
    st = fail_key(ini, "sweep", "points", WB_ERR_UNKNOWN_KEY,
                  "only for design = lhs or sobol (a grid or list has its values' points)", ctx);
  s->points = points;
  if (st == WB_OK && wb_ini_find(ini, "sweep", "seed")) {
    double seed = 0;
    st = wb_ini_double(ini, "sweep", "seed", 1, &seed, ctx);
    if (st == WB_OK && !(seed >= 0 && seed <= 9007199254740992.0 && seed == floor(seed)))
      st = fail_key(ini, "sweep", "seed", WB_ERR_DOMAIN, "must be an integer >= 0", ctx);
    s->has_seed = 1;
    if (st == WB_OK) s->seed = (uint64_t)seed; /* out of range: the cast is undefined */
  }
  if (st == WB_OK) st = wb_ini_int(ini, "sweep", "starts", 0, &starts, ctx);
  if (st == WB_OK && wb_ini_find(ini, "sweep", "starts") && (starts < 1 || !task))
    st = fail_key(ini, "sweep", "starts", WB_ERR_DOMAIN, task ? "must be >= 1" : "only for task = optimize", ctx);
  s->starts = starts;
  if (st == WB_OK) st = wb_ini_int(ini, "sweep", "max_evaluations", 0, &max_eval, ctx);
  if (st == WB_OK && wb_ini_find(ini, "sweep", "max_evaluations") && max_eval < 1)
    st = fail_key(ini, "sweep", "max_evaluations", WB_ERR_DOMAIN, "must be >= 1", ctx);
  s->max_evaluations = max_eval;
  const char *backend = NULL;
  if (st == WB_OK) st = wb_ini_string(ini, "sweep", "backend", 0, &backend, ctx);
  if (st == WB_OK && backend) {
    if (wb_backend_from_name(backend, &s->backend, NULL) != WB_OK)
      st = fail_key(ini, "sweep", "backend", WB_ERR_PARSE, "not a back end (slsqp, ipopt, ...)", ctx);
    s->has_backend = 1;
  }
  return st;
}

/* ---- [parameter.NAME] ----------------------------------------------------------------------- */

/* What `name` (without _deg) sets in the base spec. Returns 0 and a message
 * when it names nothing. */
static int resolve_target(const wb_problem_spec *b, const char *name, int degrees,
                          sweep_param *p, const char **why) {
  static const char *const insect[] = {"body_mass", "density", "viscosity", "gravity"};
  static const char *const problem[] = {"steps", "max_evaluations"};
  static const char *const variable[] = {"lower", "upper", "start"};
  *why = "unknown parameter (insect.*, kinematics.*, problem.*, variable.*.*, constraint.*.value)";
  if (has_prefix(name, "insect.") || has_prefix(name, "problem.")) {
    const int is_insect = has_prefix(name, "insect.");
    const char *field = strchr(name, '.') + 1;
    p->target = is_insect ? TARGET_INSECT : TARGET_PROBLEM;
    p->field = -1;
    for (int f = 0; f < (is_insect ? 4 : 2); f++)
      if (strcmp(field, is_insect ? insect[f] : problem[f]) == 0) p->field = f;
    *why = is_insect ? "not an insect key (body_mass, density, viscosity, gravity)"
                     : "not a swept problem key (steps, max_evaluations)";
    if (p->field < 0) return 0;
    *why = "not an angle";
    return !degrees;
  }
  if (has_prefix(name, "kinematics.")) {
    const char *param = name + strlen("kinematics.");
    char full[SWEEP_NAME_MAX + 8];
    p->target = TARGET_KINEMATICS;
    p->index = wb_kinematics_param_index(b->start, param);
    snprintf(full, sizeof full, "right.%s", param);
    if (p->index < 0 && wb_kinematics_symmetric(b->start))
      p->index = wb_kinematics_param_index(b->start, full);
    *why = "not a parameter of the start kinematics (kinematics.h names)";
    if (p->index < 0) return 0;
    char buf[SWEEP_NAME_MAX];
    *why = "not an angle";
    return !degrees ||
           wb_spec_param_is_angle(b->start, wb_kinematics_param_name(b->start, p->index, buf, sizeof buf));
  }
  const int is_var = has_prefix(name, "variable."), is_con = has_prefix(name, "constraint.");
  if (!is_var && !is_con) return 0;
  const char *rest = name + strlen(is_var ? "variable." : "constraint."), *dot = strrchr(rest, '.');
  if (!dot) return 0;
  const size_t len = (size_t)(dot - rest);
  p->target = is_var ? TARGET_VARIABLE : TARGET_CONSTRAINT;
  p->index = -1;
  for (int i = 0; i < (is_var ? b->variable_count : b->constraint_count); i++) {
    const char *n = is_var ? b->variables[i].name : b->constraints[i].name;
    if (strlen(n) == len && strncmp(n, rest, len) == 0) p->index = i;
  }
  *why = is_var ? "no such [variable.NAME] in the problem" : "no such [constraint.NAME] in the problem";
  if (p->index < 0) return 0;
  if (is_con) {
    *why = "a constraint's swept key is `value` (SI)";
    return strcmp(dot + 1, "value") == 0 && !degrees;
  }
  p->field = -1;
  for (int f = 0; f < 3; f++)
    if (strcmp(dot + 1, variable[f]) == 0) p->field = f;
  *why = "a variable's swept keys are lower, upper and start";
  if (p->field < 0) return 0;
  *why = "not an angle";
  return !degrees || b->variables[p->index].angle;
}

/* `count` values from..to, evenly spaced (log: in the logarithm). */
static wb_status read_range(wb_ini *ini, const char *sec, sweep_param *p, wb_context *ctx) {
  double from = 0, to = 0;
  int count = 0;
  const char *spacing = "linear";
  static const char *const keys[] = {"from", "to", "count"};
  for (int k = 0; k < 3; k++)
    if (wb_ini_require(ini, sec, keys[k], 0, ctx) != WB_OK) return wb_context_status(ctx);
  wb_status st = wb_ini_double(ini, sec, "from", 1, &from, ctx);
  if (st == WB_OK) st = wb_ini_double(ini, sec, "to", 1, &to, ctx);
  if (st == WB_OK) st = wb_ini_int(ini, sec, "count", 1, &count, ctx);
  if (st == WB_OK) st = wb_ini_string(ini, sec, "spacing", 0, &spacing, ctx);
  if (st != WB_OK) return st;
  const int log_spacing = strcmp(spacing, "log") == 0;
  if (!log_spacing && strcmp(spacing, "linear") != 0)
    return fail_key(ini, sec, "spacing", WB_ERR_PARSE, "must be linear or log", ctx);
  if (count > 100000000)
    return fail_key(ini, sec, "count", WB_ERR_DOMAIN, "must be 2 ... 1e8", ctx);
  if (count < 1 || (count == 1 && from != to))
    return fail_key(ini, sec, "count", WB_ERR_DOMAIN, "must be >= 2 (1 only with from = to)", ctx);
  if (log_spacing && !(from > 0 && to > 0))
    return fail_key(ini, sec, "from", WB_ERR_DOMAIN, "log spacing needs from and to > 0", ctx);
  if (!(p->values = malloc((size_t)count * sizeof *p->values)))
    return wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  p->value_count = count;
  for (int i = 0; i < count; i++) {
    const double u = count > 1 ? (double)i / (count - 1) : 0.0;
    p->values[i] = log_spacing ? exp(log(from) + u * (log(to) - log(from))) : from + u * (to - from);
  }
  p->values[count - 1] = to; /* exactly the end given */
  return WB_OK;
}

static wb_status read_values(wb_ini *ini, const char *sec, sweep_param *p, wb_context *ctx) {
  if (!wb_ini_find(ini, sec, "values")) return read_range(ini, sec, p, ctx);
  static const char *const range[] = {"from", "to", "count", "spacing"};
  for (int k = 0; k < 4; k++)
    if (wb_ini_find(ini, sec, range[k]))
      return fail_key(ini, sec, range[k], WB_ERR_PARSE, "give either `values` or from/to/count", ctx);
  wb_status st = wb_ini_double_list(ini, sec, "values", 1, 0, &p->values, &p->value_count, ctx);
  if (st == WB_OK && p->value_count < 1)
    st = fail_key(ini, sec, "values", WB_ERR_DOMAIN, "no values", ctx);
  return st;
}

static wb_status read_interval(wb_ini *ini, const char *sec, sweep_param *p, wb_context *ctx) {
  wb_status st = wb_ini_require(ini, sec, "lower", 0, ctx);
  if (st == WB_OK) st = wb_ini_require(ini, sec, "upper", 0, ctx);
  if (st == WB_OK) st = wb_ini_double(ini, sec, "lower", 1, &p->lower, ctx);
  if (st == WB_OK) st = wb_ini_double(ini, sec, "upper", 1, &p->upper, ctx);
  if (st == WB_OK && !(p->lower < p->upper))
    st = fail_key(ini, sec, "upper", WB_ERR_DOMAIN, "must be > lower", ctx);
  return st;
}

static wb_status read_parameter(wb_ini *ini, const char *sec, wb_sweep *s,
                                const wb_problem_spec *base, sweep_param *p, wb_context *ctx) {
  const char *name = sec + strlen("parameter.");
  if (strlen(name) >= SWEEP_NAME_MAX || strpbrk(name, ", \""))
    return fail_key(ini, sec, NULL, WB_ERR_DOMAIN, "name too long or with ',', ' ' or '\"'", ctx);
  snprintf(p->name, sizeof p->name, "%s", name);
  const size_t len = strlen(name);
  const int degrees = len > 4 && strcmp(name + len - 4, "_deg") == 0;
  char bare[SWEEP_NAME_MAX];
  snprintf(bare, sizeof bare, "%.*s", (int)(degrees ? len - 4 : len), name);
  p->to_si = degrees ? PI / 180.0 : 1.0;
  const char *why;
  if (!resolve_target(base, bare, degrees, p, &why)) return fail_key(ini, sec, NULL, WB_ERR_NOT_FOUND, why, ctx);
  if (s->design == DESIGN_GRID || s->design == DESIGN_LIST) return read_values(ini, sec, p, ctx);
  return read_interval(ini, sec, p, ctx);
}

static wb_status read_parameters(wb_ini *ini, wb_sweep *s, const wb_problem_spec *base,
                                 wb_context *ctx) {
  int n = 0;
  for (int i = 0; i < wb_ini_section_count(ini); i++)
    n += has_prefix(wb_ini_section_name(ini, i), "parameter.");
  if (n == 0) return wb_fail(ctx, WB_ERR_MISSING_KEY, "%s: no [parameter.NAME] section", s->path);
  if (s->design == DESIGN_SOBOL && n > SWEEP_SOBOL_MAX_DIM)
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: design = sobol takes at most %d parameters", s->path,
                   SWEEP_SOBOL_MAX_DIM);
  if (!(s->params = calloc((size_t)n, sizeof *s->params)))
    return wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  wb_status st = WB_OK;
  for (int i = 0; i < wb_ini_section_count(ini) && st == WB_OK; i++) {
    const char *sec = wb_ini_section_name(ini, i);
    if (!has_prefix(sec, "parameter.")) continue;
    st = read_parameter(ini, sec, s, base, &s->params[s->param_count], ctx);
    if (st == WB_OK && s->design == DESIGN_LIST &&
        s->params[s->param_count].value_count != s->params[0].value_count)
      st = fail_key(ini, sec, "values", WB_ERR_SIZE,
                    "design = list needs as many values in every parameter", ctx);
    s->param_count++;
  }
  return st;
}

/* ---- columns ------------------------------------------------------------------------------- */

static const char *const FIGURES =
    "lift_N,thrust_N,side_N,moment_x_N_m,moment_y_N_m,moment_z_N_m,power_W,power_positive_W,"
    "inertial_power_W";
enum { FIGURE_COLUMNS = 9 };

static wb_status take_columns(wb_sweep *s, const wb_problem_spec *b, wb_context *ctx) {
  snprintf(s->objective, sizeof s->objective, "%s", wb_quantity_name(b->objective.quantity));
  s->maximize = b->objective.sense == WB_MAXIMIZE;
  s->constraint_count = b->constraint_count;
  s->variable_count = b->variable_count;
  s->constraint_names = calloc((size_t)b->constraint_count + 1, sizeof *s->constraint_names);
  s->variable_names = calloc((size_t)b->variable_count + 1, sizeof *s->variable_names);
  if (!s->constraint_names || !s->variable_names) return wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  for (int j = 0; j < b->constraint_count; j++)
    snprintf(s->constraint_names[j], WB_SPEC_NAME_MAX, "%s", b->constraints[j].name);
  for (int i = 0; i < b->variable_count; i++)
    snprintf(s->variable_names[i], WB_SPEC_NAME_MAX, "%s", b->variables[i].name);
  return WB_OK;
}

static wb_status make_header(wb_sweep *s, const char *text, wb_context *ctx) {
  size_t cap = 1024 + (size_t)s->param_count * SWEEP_NAME_MAX +
               (size_t)(s->constraint_count + s->variable_count) * (WB_SPEC_NAME_MAX + 4);
  if (!(s->header = malloc(cap))) return wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  const char *slash = strrchr(s->path, '/');
  size_t n = (size_t)snprintf(s->header, cap,
                              "# wingbeat sweep\n# sweep=%s\n# sweep_fnv1a=%016llx\n# task=%s\n"
                              "# points=%ld\npoint",
                              slash ? slash + 1 : s->path, (unsigned long long)fnv1a(text),
                              wb_sweep_task(s), s->points);
  for (int j = 0; j < s->param_count; j++)
    n += (size_t)snprintf(s->header + n, cap - n, ",%s", s->params[j].name);
  n += (size_t)snprintf(s->header + n, cap - n, ",status,solver_status,objective_%s", s->objective);
  for (int j = 0; j < s->constraint_count; j++)
    n += (size_t)snprintf(s->header + n, cap - n, ",c_%s", s->constraint_names[j]);
  n += (size_t)snprintf(s->header + n, cap - n, ",%s", FIGURES);
  for (int i = 0; i < s->variable_count; i++)
    n += (size_t)snprintf(s->header + n, cap - n, ",x_%s", s->variable_names[i]);
  snprintf(s->header + n, cap - n, ",evaluations,model_evaluations,message,time_s\n");
  s->col_status = 1 + s->param_count;
  s->col_objective = s->col_status + 2;
  s->column_count = s->col_objective + 1 + s->constraint_count + FIGURE_COLUMNS +
                    s->variable_count + 4;
  s->col_evaluations = s->column_count - 4;
  return WB_OK;
}

/* ---- reader -------------------------------------------------------------------------------- */

static wb_status read_sweep(wb_ini *ini, wb_sweep *s, const char *text, wb_context *ctx) {
  static const char *const sections[] = {"sweep", "parameter.*", NULL};
  wb_status st = wb_ini_check_sections(ini, sections, ctx);
  if (st == WB_OK) st = read_sweep_section(ini, s, ctx);
  wb_problem_spec *base = NULL;
  if (st == WB_OK) {
    st = wb_problem_spec_read_text(s->base_text, s->base_name, &s->base, ctx);
    base = s->base;
    if (st != WB_OK) { /* at the key that names the base */
      const wb_ini_entry *e = wb_ini_find(ini, "sweep", "problem");
      st = wb_ini_fail_from(ini, e ? e : wb_ini_find(ini, "sweep", "insect"), "sweep", st, ctx);
    }
  }
  if (st == WB_OK) st = read_parameters(ini, s, base, ctx);
  if (st == WB_OK) st = wb_ini_check_all_used(ini, ctx);
  if (st == WB_OK) st = take_columns(s, base, ctx);
  if (st == WB_OK) st = wb_sweep_make_points(s, ctx);
  if (st == WB_OK) st = make_header(s, text, ctx);
  return st;
}

wb_status wb_sweep_read(const char *path, wb_sweep **sweep, wb_context *ctx) {
  if (!path || !sweep) return wb_fail(ctx, WB_ERR_NULL, "wb_sweep_read: NULL argument");
  *sweep = NULL;
  wb_sweep *s = calloc(1, sizeof *s);
  if (!s) return wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  snprintf(s->path, sizeof s->path, "%s", path);
  char *text = NULL;
  wb_ini *ini = NULL;
  wb_status st = strlen(path) < sizeof s->path ? read_text(path, &text, ctx)
                                               : wb_fail(ctx, WB_ERR_DOMAIN, "path too long: %s", path);
  if (st == WB_OK) st = wb_ini_read_string(text, path, &ini, ctx);
  if (st == WB_OK) st = read_sweep(ini, s, text, ctx);
  wb_ini_free(ini);
  free(text);
  if (st == WB_OK)
    *sweep = s;
  else
    wb_sweep_destroy(s);
  return st;
}

void wb_sweep_destroy(wb_sweep *s) {
  if (!s) return;
  for (int j = 0; j < s->param_count; j++) free(s->params[j].values);
  free(s->params);
  free(s->table);
  free(s->base_text);
  wb_problem_spec_destroy(s->base);
  free(s->constraint_names);
  free(s->variable_names);
  free(s->header);
  free(s);
}

/* ---- accessors ----------------------------------------------------------------------------- */

long wb_sweep_point_count(const wb_sweep *s) { return s ? s->points : 0; }
int wb_sweep_parameter_count(const wb_sweep *s) { return s ? s->param_count : 0; }
const char *wb_sweep_parameter_name(const wb_sweep *s, int j) {
  return s && j >= 0 && j < s->param_count ? s->params[j].name : NULL;
}
const char *wb_sweep_task(const wb_sweep *s) { return s && s->optimize ? "optimize" : "eval"; }
const char *wb_sweep_path(const wb_sweep *s) { return s ? s->path : NULL; }
const char *wb_sweep_objective(const wb_sweep *s, int *maximize) {
  if (maximize) *maximize = s ? s->maximize : 0;
  return s ? s->objective : NULL;
}
const char *wb_sweep_csv_header(const wb_sweep *s) { return s ? s->header : NULL; }

wb_status wb_sweep_point_values(const wb_sweep *s, long i, double *values, wb_context *ctx) {
  if (!s || !values) return wb_fail(ctx, WB_ERR_NULL, "wb_sweep_point_values: NULL argument");
  if (i < 0 || i >= s->points)
    return wb_fail(ctx, WB_ERR_DOMAIN, "point %ld outside 0 ... %ld", i, s->points - 1);
  memcpy(values, s->table + i * s->param_count, (size_t)s->param_count * sizeof *values);
  return WB_OK;
}
