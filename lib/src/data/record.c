/* Flight records: the column-major object, its metadata, the CSV reader and
 * writer, the checks shared by both, and wingbeat segmentation
 * (wingbeat/record.h). */
#include "wingbeat/record.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/wb_math.h"
#include "data/record_impl.h"
#include "io/data_source.h"
#include "wingbeat/io.h"

/* The pose channels of a record (record_impl.h): their columns, read and
 * checked here, turned into poses by record_pose.c. */
const wb_record_channel wb_record_channels[WB_RECORD_CHANNELS] = {
    {{WB_COL_RIGHT_POS, WB_COL_RIGHT_POS_RATE, WB_COL_RIGHT_POS_ACC}, 2, WB_RIGHT, WB_POSE_POS, 1.0, 0},
    {{WB_COL_RIGHT_ELE, WB_COL_RIGHT_ELE_RATE, WB_COL_RIGHT_ELE_ACC}, 2, WB_RIGHT, WB_POSE_ELE, 1.0, 0},
    {{WB_COL_RIGHT_FEA, WB_COL_RIGHT_FEA_RATE, WB_COL_RIGHT_FEA_ACC}, 2, WB_RIGHT, WB_POSE_FEA, 1.0, 0},
    {{WB_COL_LEFT_POS, WB_COL_LEFT_POS_RATE, WB_COL_LEFT_POS_ACC}, 2, WB_LEFT, WB_POSE_POS, 1.0, 0},
    {{WB_COL_LEFT_ELE, WB_COL_LEFT_ELE_RATE, WB_COL_LEFT_ELE_ACC}, 2, WB_LEFT, WB_POSE_ELE, 1.0, 0},
    {{WB_COL_LEFT_FEA, WB_COL_LEFT_FEA_RATE, WB_COL_LEFT_FEA_ACC}, 2, WB_LEFT, WB_POSE_FEA, 1.0, 0},
    {{WB_COL_SP, WB_COL_SP_RATE, WB_COL_SP_ACC}, 2, -1, WB_POSE_SP, 1.0, 0},
    {{WB_COL_ROLL, WB_COL_ROLL_RATE, WB_COL_ROLL_ACC}, 2, -1, WB_POSE_ROLL, 1.0, 1},
    {{WB_COL_PITCH, WB_COL_PITCH_RATE, WB_COL_PITCH_ACC}, 2, -1, WB_POSE_PITCH, 1.0, 1},
    {{WB_COL_YAW, WB_COL_YAW_RATE, WB_COL_YAW_ACC}, 2, -1, WB_POSE_YAW, 1.0, 1},
    /* v_g = (−v_fwd, v_lat, v_vert): kinematics.h */
    {{WB_COL_V_FWD, WB_COL_A_FWD, NULL}, 1, -1, WB_POSE_VEL + 0, -1.0, 0},
    {{WB_COL_V_LAT, WB_COL_A_LAT, NULL}, 1, -1, WB_POSE_VEL + 1, 1.0, 0},
    {{WB_COL_V_VERT, WB_COL_A_VERT, NULL}, 1, -1, WB_POSE_VEL + 2, 1.0, 0},
};

/* ---- standard names ---------------------------------------------------------- */

static const char *const ANGLE_COLUMNS[2][3][3] = {
    {{WB_COL_RIGHT_POS, WB_COL_RIGHT_POS_RATE, WB_COL_RIGHT_POS_ACC},
     {WB_COL_RIGHT_ELE, WB_COL_RIGHT_ELE_RATE, WB_COL_RIGHT_ELE_ACC},
     {WB_COL_RIGHT_FEA, WB_COL_RIGHT_FEA_RATE, WB_COL_RIGHT_FEA_ACC}},
    {{WB_COL_LEFT_POS, WB_COL_LEFT_POS_RATE, WB_COL_LEFT_POS_ACC},
     {WB_COL_LEFT_ELE, WB_COL_LEFT_ELE_RATE, WB_COL_LEFT_ELE_ACC},
     {WB_COL_LEFT_FEA, WB_COL_LEFT_FEA_RATE, WB_COL_LEFT_FEA_ACC}}};

const char *wb_record_angle_column(wb_side side, wb_wing_angle angle, int order) {
  if ((side != WB_RIGHT && side != WB_LEFT) || angle < WB_ANGLE_POSITIONAL ||
      angle > WB_ANGLE_FEATHERING || order < 0 || order > 2)
    return NULL;
  return ANGLE_COLUMNS[side][angle][order];
}

static const char *const REQUIRED_COLUMNS[] = {
    WB_COL_T,     WB_COL_RIGHT_POS, WB_COL_RIGHT_ELE, WB_COL_RIGHT_FEA,
    WB_COL_V_FWD, WB_COL_V_LAT,     WB_COL_V_VERT,    WB_COL_SP,        NULL};

/* ---- object -------------------------------------------------------------------- */

static char *dup_string(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

wb_record *wb_record_create(size_t rows, wb_context *ctx) {
  wb_record *r = calloc(1, sizeof *r);
  if (!r) {
    wb_fail(ctx, WB_ERR_NOMEM, "record: out of memory");
    return NULL;
  }
  r->rows = rows;
  atomic_init(&r->jets, NULL);
  atomic_init(&r->memos, NULL);
  return r;
}

const wb_record_memo *wb_record_memos(const wb_record *r) {
  return atomic_load_explicit(&((wb_record *)r)->memos, memory_order_acquire);
}

int wb_record_memo_push(const wb_record *r, const wb_record_memo *head, wb_record_memo *m) {
  wb_record_memo *expected = (wb_record_memo *)head;
  m->next = expected;
  return atomic_compare_exchange_strong_explicit(&((wb_record *)r)->memos, &expected, m,
                                                 memory_order_acq_rel, memory_order_acquire);
}

void wb_record_memos_drop(wb_record *r) {
  wb_record_memo *m = atomic_exchange_explicit(&r->memos, NULL, memory_order_acq_rel);
  while (m) {
    wb_record_memo *next = m->next;
    m->destroy(m);
    m = next;
  }
}

/* What the record derives from its columns, the spline jets and the
 * memos above them: dropped by every call that may change columns. */
static void drop_derived(wb_record *r) {
  wb_record_jets_drop(r);
  wb_record_memos_drop(r);
}

void wb_record_destroy(wb_record *r) {
  if (!r) return;
  drop_derived(r);
  for (int j = 0; j < r->ncol; j++) {
    free(r->names[j]);
    free(r->cols[j]);
  }
  for (int i = 0; i < r->nmeta; i++) {
    free(r->keys[i]);
    free(r->values[i]);
  }
  free(r->names);
  free(r->cols);
  free(r->keys);
  free(r->values);
  free(r->meta_line);
  free(r->row_line);
  free(r->label);
  free(r);
}

wb_record *wb_record_copy(const wb_record *r, wb_context *ctx) {
  if (!r) {
    wb_fail(ctx, WB_ERR_NULL, "wb_record_copy: NULL record");
    return NULL;
  }
  wb_record *c = wb_record_create(r->rows, ctx);
  if (!c) return NULL;
  wb_status st = WB_OK;
  for (int j = 0; j < r->ncol && st == WB_OK; j++)
    st = wb_record_add_column(c, r->names[j], r->cols[j], NULL, ctx);
  for (int i = 0; i < r->nmeta && st == WB_OK; i++)
    st = wb_record_set_meta(c, r->keys[i], r->values[i], ctx);
  if (st == WB_OK && r->label && !(c->label = dup_string(r->label)))
    st = wb_fail(ctx, WB_ERR_NOMEM, "record: out of memory");
  if (st != WB_OK) {
    wb_record_destroy(c);
    return NULL;
  }
  return c;
}

size_t wb_record_rows(const wb_record *r) { return r ? r->rows : 0; }
int wb_record_column_count(const wb_record *r) { return r ? r->ncol : 0; }

const char *wb_record_column_name(const wb_record *r, int j) {
  return r && j >= 0 && j < r->ncol ? r->names[j] : NULL;
}

int wb_record_find_column(const wb_record *r, const char *name) {
  if (!r || !name) return -1;
  for (int j = 0; j < r->ncol; j++)
    if (strcmp(r->names[j], name) == 0) return j;
  return -1;
}

const double *wb_record_column(const wb_record *r, int j) {
  return r && j >= 0 && j < r->ncol ? r->cols[j] : NULL;
}

double *wb_record_column_data(wb_record *r, int j) {
  if (!r || j < 0 || j >= r->ncol) return NULL;
  drop_derived(r); /* the caller may write: poses rebuild their splines */
  return r->cols[j];
}

const double *wb_record_column_by_name(const wb_record *r, const char *name) {
  return wb_record_column(r, wb_record_find_column(r, name));
}

/* Why a column name would not read back as the writer puts it, written to
 * why (0: it would): the header is split at commas and trimmed of blanks, a
 * control character (a carriage return above all) is not kept by every
 * reader, and a header whose first name starts with '#' reads as a comment. */
static int column_name_problem(const char *name, int first, char *why, size_t size) {
  size_t n = strlen(name);
  const char *problem = NULL;
  if (n == 0)
    problem = "empty column name";
  else if (name[0] == ' ' || name[0] == '\t' || name[n - 1] == ' ' || name[n - 1] == '\t')
    problem = "blank at an end of the column name";
  else if (first && name[0] == '#')
    problem = "first column name starts with '#' (the header would read as a comment)";
  else if (strchr(name, ','))
    problem = "comma in column name";
  for (const char *c = name; !problem && *c; c++)
    if ((*c != '\t' && (unsigned char)*c < 0x20) || *c == 0x7f) {
      snprintf(why, size, "control character 0x%02x in column name", (unsigned char)*c);
      return 1;
    }
  if (problem) snprintf(why, size, "%s", problem);
  return problem != NULL;
}

wb_status wb_record_add_column(wb_record *r, const char *name, const double *values,
                               int *index, wb_context *ctx) {
  if (!r || !name) return wb_fail(ctx, WB_ERR_NULL, "wb_record_add_column: NULL argument");
  drop_derived(r); /* a new column may change where derivatives come from */
  char why[96];
  if (column_name_problem(name, r->ncol == 0, why, sizeof why))
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: %s", wb_record_label(r), why);
  if (wb_record_find_column(r, name) >= 0)
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s:%s: duplicate column", wb_record_label(r), name);
  if (r->ncol == r->cap_col) {
    int cap = r->cap_col ? 2 * r->cap_col : 16;
    char **names = realloc(r->names, (size_t)cap * sizeof *names);
    if (names) r->names = names;
    double **cols = names ? realloc(r->cols, (size_t)cap * sizeof *cols) : NULL;
    if (!cols) return wb_fail(ctx, WB_ERR_NOMEM, "record: out of memory");
    r->cols = cols;
    r->cap_col = cap;
  }
  char *copy = dup_string(name);
  double *data = calloc(r->rows ? r->rows : 1, sizeof *data);
  if (!copy || !data) {
    free(copy);
    free(data);
    return wb_fail(ctx, WB_ERR_NOMEM, "record: out of memory for column %s", name);
  }
  if (values) memcpy(data, values, r->rows * sizeof *data);
  r->names[r->ncol] = copy;
  r->cols[r->ncol] = data;
  if (index) *index = r->ncol;
  r->ncol++;
  return WB_OK;
}

/* ---- metadata -------------------------------------------------------------------- */

static int meta_index(const wb_record *r, const char *key) {
  for (int i = 0; r && key && i < r->nmeta; i++)
    if (strcmp(r->keys[i], key) == 0) return i;
  return -1;
}

static int valid_key(const char *k, size_t n) {
  if (n == 0) return 0;
  for (size_t i = 0; i < n; i++) {
    char c = k[i];
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
          c == '_' || c == '.'))
      return 0;
  }
  return 1;
}

/* Sets key=value, remembering the file line (0 for in-memory records). */
static wb_status set_meta_line(wb_record *r, const char *key, const char *value, int line,
                               wb_context *ctx) {
  wb_record_memos_drop(r); /* the memos may read the frequency, wingbeats, hinge */
  if (!valid_key(key, strlen(key)))
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: invalid metadata key '%s'", wb_record_label(r), key);
  if (strpbrk(value, "\r\n"))
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: metadata %s: value contains a newline",
                   wb_record_label(r), key);
  size_t n = strlen(value);
  if (n && (value[0] == ' ' || value[0] == '\t' || value[n - 1] == ' ' || value[n - 1] == '\t'))
    return wb_fail(ctx, WB_ERR_DOMAIN,
                   "%s: metadata %s: blank at an end of the value (a file would not keep it)",
                   wb_record_label(r), key);

  char *v = dup_string(value);
  if (!v) return wb_fail(ctx, WB_ERR_NOMEM, "record: out of memory");
  int i = meta_index(r, key);
  if (i >= 0) {
    free(r->values[i]);
    r->values[i] = v;
    r->meta_line[i] = line;
    return WB_OK;
  }
  if (r->nmeta == r->cap_meta) {
    int cap = r->cap_meta ? 2 * r->cap_meta : 16;
    char **keys = realloc(r->keys, (size_t)cap * sizeof *keys);
    if (keys) r->keys = keys;
    char **values = keys ? realloc(r->values, (size_t)cap * sizeof *values) : NULL;
    if (values) r->values = values;
    int *lines = values ? realloc(r->meta_line, (size_t)cap * sizeof *lines) : NULL;
    if (!lines) {
      free(v);
      return wb_fail(ctx, WB_ERR_NOMEM, "record: out of memory");
    }
    r->meta_line = lines;
    r->cap_meta = cap;
  }
  char *k = dup_string(key);
  if (!k) {
    free(v);
    return wb_fail(ctx, WB_ERR_NOMEM, "record: out of memory");
  }
  r->keys[r->nmeta] = k;
  r->values[r->nmeta] = v;
  r->meta_line[r->nmeta] = line;
  r->nmeta++;
  return WB_OK;
}

wb_status wb_record_set_meta(wb_record *r, const char *key, const char *value,
                             wb_context *ctx) {
  if (!r || !key || !value) return wb_fail(ctx, WB_ERR_NULL, "wb_record_set_meta: NULL argument");
  return set_meta_line(r, key, value, 0, ctx);
}

const char *wb_record_meta(const wb_record *r, const char *key) {
  int i = meta_index(r, key);
  return i >= 0 ? r->values[i] : NULL;
}

int wb_record_meta_count(const wb_record *r) { return r ? r->nmeta : 0; }

const char *wb_record_meta_key(const wb_record *r, int i) {
  return r && i >= 0 && i < r->nmeta ? r->keys[i] : NULL;
}

const char *wb_record_meta_value(const wb_record *r, int i) {
  return r && i >= 0 && i < r->nmeta ? r->values[i] : NULL;
}

const char *wb_record_label(const wb_record *r) {
  return r && r->label ? r->label : "record";
}

/* "LABEL:LINE: key" or "LABEL: key" for messages about metadata. */
static void meta_where(const wb_record *r, int i, const char *key, char *buf, size_t n) {
  int line = i >= 0 ? r->meta_line[i] : 0;
  if (line > 0)
    snprintf(buf, n, "%s:%d: %s", wb_record_label(r), line, key);
  else
    snprintf(buf, n, "%s: %s", wb_record_label(r), key);
}

/* Parses a whole string as one finite number (surrounding blanks allowed). */
static int parse_number(const char *s, const char *end, double *out) {
  while (s < end && (*s == ' ' || *s == '\t')) s++;
  while (end > s && (end[-1] == ' ' || end[-1] == '\t')) end--;
  if (s == end) return 0;
  char *stop;
  errno = 0;
  double v = strtod(s, &stop);
  if (stop != end) return 0;
  *out = v;
  return 1;
}

wb_status wb_record_meta_double(const wb_record *r, const char *key, int required,
                                double *out, wb_context *ctx) {
  if (!r || !key || !out) return wb_fail(ctx, WB_ERR_NULL, "wb_record_meta_double: NULL argument");
  int i = meta_index(r, key);
  if (i < 0)
    return required ? wb_fail(ctx, WB_ERR_MISSING_KEY, "%s: missing metadata '# %s=...'",
                              wb_record_label(r), key)
                    : WB_OK;
  const char *v = r->values[i];
  double x;
  if (!parse_number(v, v + strlen(v), &x) || !isfinite(x)) {
    char where[512]; /* formatted on failure only: frequency_hz is read often */
    meta_where(r, i, key, where, sizeof where);
    return wb_fail(ctx, WB_ERR_PARSE, "%s: not a finite number '%s'", where, v);
  }
  *out = x;
  return WB_OK;
}

double wb_record_frequency(const wb_record *r) {
  double f = NAN;
  if (wb_record_meta_double(r, WB_META_FREQUENCY, 0, &f, NULL) != WB_OK) return NAN;
  return f;
}

/* "x,y,z" into v[3]; 1 on success. */
static int parse_triple(const char *s, double v[3]) {
  const char *p = s;
  for (int i = 0; i < 3; i++) {
    const char *comma = strchr(p, ',');
    const char *end = comma && i < 2 ? comma : p + strlen(p);
    if ((i < 2 && !comma) || !parse_number(p, end, &v[i]) || !isfinite(v[i])) return 0;
    p = end + (i < 2);
  }
  return 1;
}

void wb_record_hinge(const wb_record *r, double hinge[3]) {
  const char *s = wb_record_meta(r, WB_META_HINGE);
  if (!s || !parse_triple(s, hinge)) hinge[0] = hinge[1] = hinge[2] = 0.0;
}

/* ---- checks shared by the reader and wb_record_check --------------------------- */

/* "FILE:LINE:COLUMN" for row `row` (the header line for row < 0) when the
 * record came from a file, "LABEL:row R:COLUMN" otherwise. */
static void cell_where(const wb_record *r, long row, const char *column, char *buf, size_t n) {
  if (r->row_line || (row < 0 && r->header_line > 0)) {
    int line = row < 0 ? r->header_line : r->row_line[row];
    snprintf(buf, n, "%s:%d:%s", wb_record_label(r), line, column);
  } else if (row < 0) {
    snprintf(buf, n, "%s:%s", wb_record_label(r), column);
  } else {
    snprintf(buf, n, "%s:row %ld:%s", wb_record_label(r), row, column);
  }
}

static wb_status check_meta(const wb_record *r, wb_context *ctx) {
  char where[512];
  double f = NAN;
  wb_status st = wb_record_meta_double(r, WB_META_FREQUENCY, 1, &f, ctx);
  if (st != WB_OK) {
    if (st == WB_ERR_MISSING_KEY && r->header_line > 0)
      return wb_fail(ctx, st, "%s:%d: missing metadata '# %s=...' before the header",
                     wb_record_label(r), r->header_line, WB_META_FREQUENCY);
    return st;
  }
  if (!(f > 0.0)) {
    meta_where(r, meta_index(r, WB_META_FREQUENCY), WB_META_FREQUENCY, where, sizeof where);
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: frequency %g Hz is not positive", where, f);
  }
  static const char *const positive[] = {WB_META_RHO, WB_META_NU, NULL};
  for (int k = 0; positive[k]; k++) {
    double x = 1.0;
    if ((st = wb_record_meta_double(r, positive[k], 0, &x, ctx)) != WB_OK) return st;
    if (!(x > 0.0)) {
      meta_where(r, meta_index(r, positive[k]), positive[k], where, sizeof where);
      return wb_fail(ctx, WB_ERR_DOMAIN, "%s: %g is not positive", where, x);
    }
  }
  static const char *const flags[] = {WB_META_SYNTHETIC, WB_META_PERIODIC, NULL};
  for (int k = 0; flags[k]; k++) {
    const char *v = wb_record_meta(r, flags[k]);
    if (v && strcmp(v, "0") != 0 && strcmp(v, "1") != 0) {
      meta_where(r, meta_index(r, flags[k]), flags[k], where, sizeof where);
      return wb_fail(ctx, WB_ERR_DOMAIN, "%s: '%s' is not 0 or 1", where, v);
    }
  }
  const char *frames = wb_record_meta(r, WB_META_FRAMES);
  if (frames && strcmp(frames, WB_FRAMES_NAME) != 0) {
    meta_where(r, meta_index(r, WB_META_FRAMES), WB_META_FRAMES, where, sizeof where);
    return wb_fail(ctx, WB_ERR_UNSUPPORTED,
                   "%s: '%s' is not '%s' (the frames of wingbeat/frames.h)", where, frames,
                   WB_FRAMES_NAME);
  }
  const char *hinge = wb_record_meta(r, WB_META_HINGE);
  double h[3];
  if (hinge && !parse_triple(hinge, h)) {
    meta_where(r, meta_index(r, WB_META_HINGE), WB_META_HINGE, where, sizeof where);
    return wb_fail(ctx, WB_ERR_PARSE, "%s: '%s' is not three numbers x,y,z", where, hinge);
  }
  double transient = 0.0;
  return wb_record_meta_double(r, WB_META_TRANSIENT, 0, &transient, ctx);
}

int wb_record_periodic(const wb_record *r) {
  const char *v = wb_record_meta(r, WB_META_PERIODIC);
  return v && strcmp(v, "1") == 0;
}

static wb_status check_columns(const wb_record *r, wb_context *ctx) {
  char where[512];
  for (int k = 0; REQUIRED_COLUMNS[k]; k++)
    if (wb_record_find_column(r, REQUIRED_COLUMNS[k]) < 0) {
      cell_where(r, -1, REQUIRED_COLUMNS[k], where, sizeof where);
      return wb_fail(ctx, WB_ERR_MISSING_KEY, "%s: missing required column", where);
    }
  int left = 0;
  for (int a = 0; a < 3; a++) left += wb_record_find_column(r, ANGLE_COLUMNS[WB_LEFT][a][0]) >= 0;
  if (left != 0 && left != 3)
    for (int a = 0; a < 3; a++)
      if (wb_record_find_column(r, ANGLE_COLUMNS[WB_LEFT][a][0]) < 0) {
        cell_where(r, -1, ANGLE_COLUMNS[WB_LEFT][a][0], where, sizeof where);
        return wb_fail(ctx, WB_ERR_MISSING_KEY,
                       "%s: missing column (the left wing needs all three angles or none)",
                       where);
      }
  if (!wb_record_periodic(r)) return WB_OK;
  /* Independent periodic wingbeats jump at their boundaries: a spline
   * through them would be wrong, so their derivatives must be given. */
  for (int c = 0; c < WB_RECORD_CHANNELS; c++) {
    const wb_record_channel *ch = &wb_record_channels[c];
    if (wb_record_find_column(r, ch->name[0]) < 0) continue;
    for (int k = 1; k <= ch->orders; k++)
      if (wb_record_find_column(r, ch->name[k]) < 0) {
        cell_where(r, -1, ch->name[k], where, sizeof where);
        return wb_fail(ctx, WB_ERR_MISSING_KEY, "%s: missing column (required with %s=1)",
                       where, WB_META_PERIODIC);
      }
  }
  return WB_OK;
}

/* First non-finite value in row order, then strictly increasing time, then
 * a non-decreasing integer wingbeat column. */
static wb_status check_values(const wb_record *r, wb_context *ctx) {
  char where[512];
  size_t bad_row = r->rows;
  int bad_col = -1;
  for (int j = 0; j < r->ncol; j++) {
    const double *x = r->cols[j];
    for (size_t i = 0; i < bad_row; i++)
      if (!isfinite(x[i])) {
        bad_row = i;
        bad_col = j;
        break;
      }
  }
  if (bad_col >= 0) {
    cell_where(r, (long)bad_row, r->names[bad_col], where, sizeof where);
    return wb_fail(ctx, WB_ERR_NONFINITE, "%s: NaN or infinite value (%g)", where,
                   r->cols[bad_col][bad_row]);
  }
  const double *t = wb_record_column_by_name(r, WB_COL_T);
  for (size_t i = 1; i < r->rows; i++)
    if (!(t[i] > t[i - 1])) {
      cell_where(r, (long)i, WB_COL_T, where, sizeof where);
      return wb_fail(ctx, WB_ERR_DOMAIN,
                     "%s: time %.17g is not greater than the previous row's %.17g", where,
                     t[i], t[i - 1]);
    }
  const double *w = wb_record_column_by_name(r, WB_COL_WINGBEAT);
  for (size_t i = 0; w && i < r->rows; i++)
    if (w[i] != floor(w[i]) || (i > 0 && w[i] < w[i - 1])) {
      cell_where(r, (long)i, WB_COL_WINGBEAT, where, sizeof where);
      return wb_fail(ctx, WB_ERR_DOMAIN, "%s: %g is not an integer at least the previous row's",
                     where, w[i]);
    }
  return WB_OK;
}

wb_status wb_record_check(const wb_record *r, wb_context *ctx) {
  if (!r) return wb_fail(ctx, WB_ERR_NULL, "wb_record_check: NULL record");
  wb_status st = check_columns(r, ctx);
  if (st == WB_OK) st = check_meta(r, ctx);
  if (st == WB_OK) st = check_values(r, ctx);
  return st;
}

/* ---- reader ----------------------------------------------------------------------- */

/* One line of the text: [begin, end) without the newline (and '\r'). */
typedef struct line_view {
  const char *begin, *end;
} line_view;

static const char *next_line(const char *p, line_view *l) {
  l->begin = p;
  const char *nl = strchr(p, '\n');
  const char *end = nl ? nl : p + strlen(p);
  l->end = end > p && end[-1] == '\r' ? end - 1 : end;
  return nl ? nl + 1 : end;
}

static int blank(const line_view *l) {
  for (const char *p = l->begin; p < l->end; p++)
    if (*p != ' ' && *p != '\t') return 0;
  return 1;
}

static const char *skip_blanks(const char *p, const char *end) {
  while (p < end && (*p == ' ' || *p == '\t')) p++;
  return p;
}

/* "# key=value": stores it (1), or returns 0 for a plain comment. */
static wb_status read_meta_line(wb_record *r, const line_view *l, int line, int *is_meta,
                                wb_context *ctx) {
  const char *p = skip_blanks(l->begin + 1, l->end), *k = p;
  while (p < l->end && valid_key(p, 1)) p++;
  size_t klen = (size_t)(p - k);
  p = skip_blanks(p, l->end);
  *is_meta = klen > 0 && p < l->end && *p == '=';
  if (!*is_meta) return WB_OK;
  const char *v = skip_blanks(p + 1, l->end), *vend = l->end;
  while (vend > v && (vend[-1] == ' ' || vend[-1] == '\t')) vend--;
  /* as long as the writer made them (wb_record_set_meta has no limit) */
  char *key = malloc(klen + 1), *value = malloc((size_t)(vend - v) + 1);
  wb_status st = WB_OK;
  if (!key || !value) {
    st = wb_fail(ctx, WB_ERR_NOMEM, "record: out of memory");
    goto done;
  }
  memcpy(key, k, klen);
  key[klen] = '\0';
  memcpy(value, v, (size_t)(vend - v));
  value[vend - v] = '\0';
  int i = meta_index(r, key);
  if (i >= 0)
    st = wb_fail(ctx, WB_ERR_PARSE, "%s:%d: %s: metadata key repeated (first on line %d)",
                 wb_record_label(r), line, key, r->meta_line[i]);
  else
    st = set_meta_line(r, key, value, line, ctx);
done:
  free(key);
  free(value);
  return st;
}

static wb_status read_header(wb_record *r, const line_view *l, int line, wb_context *ctx) {
  const char *p = l->begin;
  for (int field = 1;; field++) {
    const char *comma = memchr(p, ',', (size_t)(l->end - p));
    const char *end = comma ? comma : l->end;
    const char *b = skip_blanks(p, end), *e = end;
    while (e > b && (e[-1] == ' ' || e[-1] == '\t')) e--;
    char *name = malloc((size_t)(e - b) + 1); /* as long as the writer made it */
    if (!name) return wb_fail(ctx, WB_ERR_NOMEM, "record: out of memory");
    memcpy(name, b, (size_t)(e - b));
    name[e - b] = '\0';
    char why[96];
    int problem = column_name_problem(name, field == 1, why, sizeof why);
    int prev = problem ? -1 : wb_record_find_column(r, name);
    wb_status st =
        problem ? wb_fail(ctx, WB_ERR_PARSE, "%s:%d:(column %d): %s", wb_record_label(r), line,
                          field, why)
        : prev >= 0 ? wb_fail(ctx, WB_ERR_PARSE, "%s:%d:%s: duplicate column (columns %d and %d)",
                              wb_record_label(r), line, name, prev + 1, field)
                    : wb_record_add_column(r, name, NULL, NULL, ctx);
    free(name);
    if (st != WB_OK) return st;
    if (!comma) return WB_OK;
    p = comma + 1;
  }
}

static wb_status read_row(wb_record *r, const line_view *l, int line, size_t row,
                          wb_context *ctx) {
  const char *p = l->begin;
  int j = 0;
  for (;; j++) {
    const char *comma = memchr(p, ',', (size_t)(l->end - p));
    const char *end = comma ? comma : l->end;
    if (j >= r->ncol)
      return wb_fail(ctx, WB_ERR_PARSE, "%s:%d:(extra field %d): row has more fields than the "
                     "header's %d columns", wb_record_label(r), line, j + 1, r->ncol);
    if (!parse_number(p, end, &r->cols[j][row])) {
      const char *b = skip_blanks(p, end);
      return wb_fail(ctx, WB_ERR_PARSE, "%s:%d:%s: %s '%.*s'", wb_record_label(r), line,
                     r->names[j], b == end ? "empty field" : "not a number",
                     (int)(end - p > 40 ? 40 : end - p), p);
    }
    if (!comma) break;
    p = comma + 1;
  }
  if (j + 1 < r->ncol)
    return wb_fail(ctx, WB_ERR_PARSE, "%s:%d:%s: row has %d fields, the header %d columns",
                   wb_record_label(r), line, r->names[j + 1], j + 1, r->ncol);
  return WB_OK;
}

/* Two passes over the text: count the data lines (so every column is
 * allocated once), then parse. */
static wb_status parse_text(wb_record *r, const char *text, wb_context *ctx) {
  line_view l;
  const char *p = wb_skip_bom(text);
  int line = 0;
  wb_status st = WB_OK;
  while (*p && r->header_line == 0) {
    p = next_line(p, &l);
    line++;
    if (blank(&l)) continue;
    if (*skip_blanks(l.begin, l.end) == '#') {
      int is_meta;
      st = read_meta_line(r, &l, line, &is_meta, ctx);
      if (st != WB_OK) return st;
      continue;
    }
    r->header_line = line;
    if ((st = read_header(r, &l, line, ctx)) != WB_OK) return st;
  }
  if (r->header_line == 0)
    return wb_fail(ctx, WB_ERR_PARSE, "%s:%d: no header line", wb_record_label(r), line);
  size_t rows = 0;
  for (const char *q = p; *q;) {
    q = next_line(q, &l);
    if (!blank(&l) && *skip_blanks(l.begin, l.end) != '#') rows++;
  }
  r->rows = rows;
  for (int j = 0; j < r->ncol; j++) {
    double *c = malloc((rows ? rows : 1) * sizeof *c);
    if (!c) return wb_fail(ctx, WB_ERR_NOMEM, "%s: out of memory for %zu rows",
                           wb_record_label(r), rows);
    free(r->cols[j]);
    r->cols[j] = c;
  }
  r->row_line = malloc((rows ? rows : 1) * sizeof *r->row_line);
  if (!r->row_line) return wb_fail(ctx, WB_ERR_NOMEM, "%s: out of memory", wb_record_label(r));
  size_t row = 0;
  while (*p) {
    p = next_line(p, &l);
    line++;
    if (blank(&l) || *skip_blanks(l.begin, l.end) == '#') continue;
    r->row_line[row] = line;
    if ((st = read_row(r, &l, line, row, ctx)) != WB_OK) return st;
    row++;
  }
  return wb_record_check(r, ctx);
}

/* A `_rad` column beyond ±2π (one turn) most likely holds degrees: warned
 * at its first such row. */
static void warn_degrees(const wb_record *r, wb_context *ctx) {
  static const char suffix[] = "_rad";
  const size_t ns = sizeof suffix - 1;
  for (int j = 0; j < r->ncol; j++) {
    size_t len = strlen(r->names[j]);
    if (len < ns || strcmp(r->names[j] + len - ns, suffix) != 0) continue;
    for (size_t i = 0; i < r->rows; i++)
      if (fabs(r->cols[j][i]) > 2.0 * WB_PI) {
        char where[512];
        cell_where(r, (long)i, r->names[j], where, sizeof where);
        wb_warn(ctx, "%s: %.6g rad is beyond +-2 pi (%.4g deg): degrees in a _rad column?",
                where, r->cols[j][i], r->cols[j][i] / WB_DEG);
        break;
      }
  }
}

wb_status wb_record_read_string(const char *text, const char *name, wb_record **out,
                                wb_context *ctx) {
  if (!out) return wb_fail(ctx, WB_ERR_NULL, "wb_record_read: NULL output");
  *out = NULL;
  if (!text) return wb_fail(ctx, WB_ERR_NULL, "wb_record_read: NULL text");
  wb_record *r = wb_record_create(0, ctx);
  if (!r) return WB_ERR_NOMEM;
  if (!(r->label = dup_string(name ? name : "record"))) {
    wb_record_destroy(r);
    return wb_fail(ctx, WB_ERR_NOMEM, "record: out of memory");
  }
  wb_status st = parse_text(r, text, ctx);
  if (st != WB_OK) {
    wb_record_destroy(r);
    return st;
  }
  warn_degrees(r, ctx);
  *out = r;
  return WB_OK;
}


wb_status wb_record_read(const char *path, wb_record **out, wb_context *ctx) {
  if (!out) return wb_fail(ctx, WB_ERR_NULL, "wb_record_read: NULL output");
  *out = NULL;
  if (!path) return wb_fail(ctx, WB_ERR_NULL, "wb_record_read: NULL path");
  const char *text;
  char *owned;
  wb_status st = wb_text_read(path, &text, &owned, NULL, ctx);
  if (st != WB_OK) return st;
  st = wb_record_read_string(text, path, out, ctx);
  free(owned);
  return st;
}

/* ---- writer ------------------------------------------------------------------------ */

wb_status wb_record_print(const wb_record *r, FILE *f, int digits, wb_context *ctx) {
  if (!r || !f) return wb_fail(ctx, WB_ERR_NULL, "wb_record_print: NULL argument");
  wb_status st = wb_record_check(r, ctx);
  if (st != WB_OK) return st;
  if (digits <= 0 || digits > 17) digits = 17;
  fprintf(f, "# wingbeat record\n");
  for (int i = 0; i < r->nmeta; i++) fprintf(f, "# %s=%s\n", r->keys[i], r->values[i]);
  for (int j = 0; j < r->ncol; j++) fprintf(f, "%s%s", j ? "," : "", r->names[j]);
  fputc('\n', f);
  char buf[40];
  for (size_t i = 0; i < r->rows; i++) {
    for (int j = 0; j < r->ncol; j++) {
      /* + 0.0 turns −0 into 0 */
      int n = snprintf(buf, sizeof buf, "%.*g", digits, r->cols[j][i] + 0.0);
      if (j) fputc(',', f);
      fwrite(buf, 1, (size_t)n, f);
    }
    fputc('\n', f);
  }
  return ferror(f) ? wb_fail(ctx, WB_ERR_IO, "wb_record_print: write error") : WB_OK;
}

wb_status wb_record_write(const wb_record *r, const char *path, int digits, wb_context *ctx) {
  if (!r || !path) return wb_fail(ctx, WB_ERR_NULL, "wb_record_write: NULL argument");
  wb_status st = wb_record_check(r, ctx);
  if (st != WB_OK) return st;
  wb_output *out = wb_output_open(path, ctx);
  if (!out) return wb_context_status(ctx) != WB_OK ? wb_context_status(ctx) : WB_ERR_IO;
  st = wb_record_print(r, wb_output_stream(out), digits, ctx);
  if (st != WB_OK) {
    wb_output_abort(out);
    return st;
  }
  return wb_output_commit(out, ctx);
}

/* ---- wingbeats ------------------------------------------------------------------------ */

/* Wingbeat key of each row: the wingbeat column, or floor((t − t_0) f)
 * with a last row on a boundary joining the previous wingbeat. */
static double wingbeat_key(const wb_record *r, const double *t, const double *w, double f,
                           size_t i) {
  if (w) return w[i];
  double x = (t[i] - t[0]) * f;
  double k = floor(x + 1e-9);
  if (i + 1 == r->rows && i > 0 && fabs(x - k) <= 1e-9) {
    double prev = floor((t[i - 1] - t[0]) * f + 1e-9);
    if (prev < k) k = prev;
  }
  return k;
}

/* Counts the wingbeats (runs of equal keys); with 0 <= k < count also
 * returns the rows [*begin, *end) of wingbeat k (the scan stops there). */
static int wingbeat_scan(const wb_record *r, int k, size_t *begin, size_t *end) {
  if (!r || r->rows == 0) return 0;
  const double *t = wb_record_column_by_name(r, WB_COL_T);
  const double *w = wb_record_column_by_name(r, WB_COL_WINGBEAT);
  double f = wb_record_frequency(r);
  if (!t || (!w && !(f > 0.0))) return 0;
  int count = 0;
  size_t start = 0;
  double key = wingbeat_key(r, t, w, f, 0);
  for (size_t i = 1; i <= r->rows; i++) {
    double next = i < r->rows ? wingbeat_key(r, t, w, f, i) : NAN;
    if (i < r->rows && next == key) continue;
    if (count == k) {
      *begin = start;
      *end = i;
      return count + 1;
    }
    count++;
    start = i;
    key = next;
  }
  return count;
}

int wb_record_wingbeat_count(const wb_record *r) { return wingbeat_scan(r, -1, NULL, NULL); }

wb_status wb_record_wingbeat_rows(const wb_record *r, int k, size_t *begin, size_t *end,
                                  wb_context *ctx) {
  if (!r || !begin || !end) return wb_fail(ctx, WB_ERR_NULL, "wb_record_wingbeat_rows: NULL argument");
  if (k < 0 || wingbeat_scan(r, k, begin, end) != k + 1)
    return wb_fail(ctx, WB_ERR_DOMAIN, "%s: no wingbeat %d (it has %d)", wb_record_label(r), k,
                   wb_record_wingbeat_count(r));
  return WB_OK;
}

void wb_record_wingbeat_of_row(const wb_record *r, size_t row, size_t *begin, size_t *end) {
  const double *t = wb_record_column_by_name(r, WB_COL_T);
  const double *w = wb_record_column_by_name(r, WB_COL_WINGBEAT);
  double f = wb_record_frequency(r);
  double key = wingbeat_key(r, t, w, f, row);
  size_t b = row, e = row + 1;
  while (b > 0 && wingbeat_key(r, t, w, f, b - 1) == key) b--;
  while (e < r->rows && wingbeat_key(r, t, w, f, e) == key) e++;
  *begin = b;
  *end = e;
}
