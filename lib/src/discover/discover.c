/* Discovery data and ridge recursive elimination (paper App. C "Feature
 * elimination") on group Gram matrices: Θ is evaluated block by block and
 * never stored (wingbeat/discover.h "Scale"). */
#include <float.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cblas.h>
#include <lapacke.h>

#include "base/blas_threads.h"
#include "base/large_alloc.h"
#include "discover/kept_factor.h"
#include "discover/stretch_sum.h"
#include "io/data_source.h"
#include "qsm/extra_terms.h"
#include "wingbeat/discover.h"
#include "wingbeat/record.h"

enum { NE = WB_ELEMENT_COUNT };

/* ---- data ------------------------------------------------------------------ */

struct wb_discover_data {
  int beta_count, nc;
  int *conv_beta;      /* β index of each conventional column */
  char (*conv_name)[32];
  double point[3];
  int has_point;
  long rows, cap;
  long rows_without_lag; /* rows added without their elements at t_eq */
  double *elem, *elem_eq, *conv, *y;
  int *block;
};

wb_discover_data *wb_discover_data_create(const wb_model *m, const double p[3],
                                          wb_context *ctx) {
  if (!m) {
    wb_fail(ctx, WB_ERR_NULL, "discover data: model is NULL");
    return NULL;
  }
  wb_discover_data *d = calloc(1, sizeof *d);
  if (!d) goto nomem;
  d->beta_count = wb_model_beta_count(m);
  d->conv_beta = malloc(sizeof *d->conv_beta * (size_t)d->beta_count);
  d->conv_name = malloc(sizeof *d->conv_name * (size_t)d->beta_count);
  if (!d->conv_beta || !d->conv_name) goto nomem;
  for (int j = 0; j < d->beta_count; j++) {
    int term = wb_model_beta_term(m, j);
    const char *name = wb_model_beta_name(m, j);
    /* b0 is the intercept, handled by centring; disabled terms are zero */
    if (strcmp(name, "b0") == 0 || (term >= 0 && !wb_model_term_enabled(m, term))) continue;
    d->conv_beta[d->nc] = j;
    snprintf(d->conv_name[d->nc], sizeof d->conv_name[0], "%s", name);
    d->nc++;
  }
  if (p) {
    memcpy(d->point, p, sizeof d->point);
    d->has_point = 1;
  }
  return d;
nomem:
  wb_discover_data_destroy(d);
  wb_fail(ctx, WB_ERR_NOMEM, "out of memory for discovery data");
  return NULL;
}

void wb_discover_data_destroy(wb_discover_data *d) {
  if (!d) return;
  free(d->conv_beta);
  free(d->conv_name);
  free(d->elem);
  free(d->elem_eq);
  free(d->conv);
  free(d->y);
  free(d->block);
  free(d);
}

long wb_discover_data_rows(const wb_discover_data *d) { return d ? d->rows : 0; }
int wb_discover_data_conv_count(const wb_discover_data *d) { return d ? d->nc : 0; }
const char *wb_discover_data_conv_name(const wb_discover_data *d, int j) {
  return d && j >= 0 && j < d->nc ? d->conv_name[j] : NULL;
}
const double *wb_discover_data_point(const wb_discover_data *d) { return d ? d->point : NULL; }
const double *wb_discover_data_elements(const wb_discover_data *d, long row) {
  return d && row >= 0 && row < d->rows ? d->elem + (size_t)row * NE : NULL;
}
const double *wb_discover_data_elements_lagged(const wb_discover_data *d, long row) {
  return d && row >= 0 && row < d->rows && d->rows_without_lag == 0
             ? d->elem_eq + (size_t)row * NE
             : NULL;
}
const double *wb_discover_data_conv(const wb_discover_data *d, long row) {
  return d && row >= 0 && row < d->rows ? d->conv + (size_t)row * (size_t)d->nc : NULL;
}
double wb_discover_data_y(const wb_discover_data *d, long row) {
  return d && row >= 0 && row < d->rows ? d->y[row] : NAN;
}
int wb_discover_data_block(const wb_discover_data *d, long row) {
  return d && row >= 0 && row < d->rows ? d->block[row] : -1;
}

static wb_status reserve(wb_discover_data *d, long more, wb_context *ctx) {
  if (d->rows + more <= d->cap) return WB_OK;
  long cap = d->cap ? d->cap : 1024;
  while (cap < d->rows + more) cap *= 2;
  double *e = realloc(d->elem, sizeof *e * (size_t)cap * NE);
  if (e) d->elem = e;
  double *eq = realloc(d->elem_eq, sizeof *eq * (size_t)cap * NE);
  if (eq) d->elem_eq = eq;
  double *c = realloc(d->conv, sizeof *c * (size_t)cap * (size_t)(d->nc ? d->nc : 1));
  if (c) d->conv = c;
  double *y = realloc(d->y, sizeof *y * (size_t)cap);
  if (y) d->y = y;
  int *b = realloc(d->block, sizeof *b * (size_t)cap);
  if (b) d->block = b;
  if (!e || !eq || !c || !y || !b) return wb_fail(ctx, WB_ERR_NOMEM, "out of memory for discovery rows");
  d->cap = cap;
  return WB_OK;
}

static int all_finite(const double *v, long n) {
  for (long i = 0; i < n; i++)
    if (!isfinite(v[i])) return 0;
  return 1;
}

wb_status wb_discover_data_add(wb_discover_data *d, int rows, const double *elements,
                               const double *phi, const double *y, int block,
                               wb_context *ctx) {
  return wb_discover_data_add_lagged(d, rows, elements, NULL, phi, y, block, ctx);
}

wb_status wb_discover_data_add_lagged(wb_discover_data *d, int rows, const double *elements,
                                      const double *elements_eq, const double *phi,
                                      const double *y, int block, wb_context *ctx) {
  if (!d || !elements || !y || (!phi && d->nc > 0))
    return wb_fail(ctx, WB_ERR_NULL, "discover data: NULL argument");
  if (rows < 0 || block < 0) return wb_fail(ctx, WB_ERR_DOMAIN, "discover data: negative rows or block");
  if (!all_finite(elements, (long)rows * NE) ||
      (elements_eq && !all_finite(elements_eq, (long)rows * NE)))
    return wb_fail(ctx, WB_ERR_NONFINITE, "discover data: non-finite element");
  for (int i = 0; i < rows; i++)
    if (!isfinite(y[i])) return wb_fail(ctx, WB_ERR_NONFINITE, "discover data: non-finite target");
  wb_status st = reserve(d, rows, ctx);
  if (st != WB_OK) return st;
  memcpy(d->elem + (size_t)d->rows * NE, elements, sizeof *elements * (size_t)rows * NE);
  if (elements_eq)
    memcpy(d->elem_eq + (size_t)d->rows * NE, elements_eq, sizeof *elements * (size_t)rows * NE);
  else
    d->rows_without_lag += rows;
  for (int i = 0; i < rows; i++) {
    double *c = d->conv + (size_t)(d->rows + i) * (size_t)d->nc;
    for (int j = 0; j < d->nc; j++) {
      c[j] = phi[(size_t)i * (size_t)d->beta_count + (size_t)d->conv_beta[j]];
      if (!isfinite(c[j])) return wb_fail(ctx, WB_ERR_NONFINITE, "discover data: non-finite feature");
    }
    d->y[d->rows + i] = y[i];
    d->block[d->rows + i] = block;
  }
  d->rows += rows;
  return WB_OK;
}

/* The candidate elements at point p of the first n states of the
 * wing-state table T (e), and of their states at t_eq = t − T/8 (e_eq,
 * the lagged candidates' factors: the table's Wagner states). */
static void elements_of_table(const wb_wing_state_table *T, int n, const double p[3],
                              double *e, double *e_eq) {
  for (int i = 0; i < n; i++) {
    wb_elements_eval(wb_wing_state_table_state(T, i), p, e + (size_t)i * NE, NULL);
    wb_elements_eval_lagged(wb_wing_state_table_state_eq(T, i), p, e_eq + (size_t)i * NE, NULL);
  }
}

wb_status wb_discover_data_add_qsm(wb_discover_data *d, wb_qsm *q, const wb_kinematics *k,
                                   const double hinge[3], wb_side side, double t0,
                                   int steps, const double *y, int block, wb_context *ctx) {
  if (!d || !q || !k) return wb_fail(ctx, WB_ERR_NULL, "discover data: NULL argument");
  if (wb_model_beta_count(wb_qsm_model_const(q)) != d->beta_count)
    return wb_fail(ctx, WB_ERR_SIZE, "discover data: the evaluator's model is not the data's");
  if (!d->has_point) {
    memcpy(d->point, wb_qsm_points(q)->tc, sizeof d->point);
    d->has_point = 1;
  }
  wb_status st = wb_qsm_eval(q, k, hinge, t0, steps, NULL, ctx);
  if (st != WB_OK) return st;
  const double *phi = NULL;
  int n = 0;
  st = wb_qsm_features(q, side, &phi, NULL, &n);
  if (st != WB_OK) return wb_fail(ctx, st, "discover data: no QSM features");
  /* The elements at t0 + i/(steps f), as this function has always taken
   * them: the evaluator's t0 + i·T/steps differ in the last bit, and the
   * elimination of a small synthetic set is sensitive enough for that to
   * reorder its ranking. */
  double *e = malloc(sizeof *e * (size_t)n * NE * 2), *t = malloc(sizeof *t * (size_t)n);
  wb_wing_state_table *T = e && t ? wb_wing_state_table_create(n, ctx) : NULL;
  if (!T) st = wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  const double f = wb_kinematics_frequency(k);
  for (int i = 0; i < n && st == WB_OK; i++) t[i] = t0 + i / (steps * f);
  if (st == WB_OK) st = wb_wing_state_table_build(T, k, side, hinge, t0, n, t, ctx);
  double *e_eq = e ? e + (size_t)n * NE : NULL;
  if (st == WB_OK) elements_of_table(T, n, d->point, e, e_eq);
  if (st == WB_OK)
    st = wb_discover_data_add_lagged(d, n, e, e_eq, phi, y ? y : wb_qsm_output(q, side)->Fz,
                                     block, ctx);
  wb_wing_state_table_destroy(T);
  free(t);
  free(e);
  return st;
}

/* The record path. Per wingbeat k of r (wb_record_wingbeat_rows), the
 * QSM's record evaluation (wb_qsm_eval_record: poses from the record,
 * Wagner states at t − T/8 by wb_record_pose_lagged) gives the
 * conventional features; the elements come from the same evaluation's
 * wing-state table (its states of the rows' poses with the hinge the
 * evaluation uses, the record's hinge_m → wb_elements_eval at d's point,
 * which evaluates v_w, a_w and α there with wb_wing_state_point). Rows left
 * out, as qsm.h asks of fits: wingbeats beginning before transient_s,
 * and, unless the record is wingbeat_periodic, rows in its first T/8,
 * whose Wagner history is frozen. A wingbeat longer than the evaluator's
 * max_steps is evaluated in pieces (the result does not depend on it:
 * every row's pose and lagged state come from the record). */
wb_status wb_discover_data_add_record(wb_discover_data *d, wb_qsm *q,
                                      const struct wb_record *r, wb_side side,
                                      int first_block, wb_context *ctx) {
  if (!d || !q || !r) return wb_fail(ctx, WB_ERR_NULL, "discover data: NULL argument");
  if (first_block < 0) return wb_fail(ctx, WB_ERR_DOMAIN, "discover data: negative block");
  const char *fzcol = side == WB_LEFT ? WB_COL_LEFT_FZ : WB_COL_RIGHT_FZ;
  const double *fz = wb_record_column_by_name(r, fzcol);
  if (!fz)
    return wb_fail(ctx, WB_ERR_MISSING_KEY, "%s: no %s column", wb_record_label(r), fzcol);
  if (wb_model_beta_count(wb_qsm_model_const(q)) != d->beta_count)
    return wb_fail(ctx, WB_ERR_SIZE, "discover data: the evaluator's model is not the data's");
  const double f = wb_record_frequency(r);
  if (!(f > 0.0))
    return wb_fail(ctx, WB_ERR_MISSING_KEY, "%s: no positive %s", wb_record_label(r),
                   WB_META_FREQUENCY);
  double transient = -HUGE_VAL, periodic = 0.0;
  wb_status st = wb_record_meta_double(r, WB_META_TRANSIENT, 0, &transient, ctx);
  if (st == WB_OK) st = wb_record_meta_double(r, WB_META_PERIODIC, 0, &periodic, ctx);
  if (st != WB_OK) return st;
  if (!d->has_point) {
    memcpy(d->point, wb_qsm_points(q)->tc, sizeof d->point);
    d->has_point = 1;
  }
  const double *t = wb_record_column_by_name(r, WB_COL_T);
  const double t_wagner = periodic != 0.0 ? -HUGE_VAL : t[0] + 0.125 / f;
  double hinge[3];
  wb_record_hinge(r, hinge);
  const int chunk = wb_qsm_max_steps(q);
  double *e = malloc(sizeof *e * (size_t)chunk * NE * 2);
  if (!e) return wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  double *e_eq = e + (size_t)chunk * NE;
  const int nwb = wb_record_wingbeat_count(r);
  for (int k = 0; k < nwb && st == WB_OK; k++) {
    size_t begin, end;
    st = wb_record_wingbeat_rows(r, k, &begin, &end, ctx);
    if (st != WB_OK) break;
    if (t[begin] < transient) continue;
    while (begin < end && t[begin] < t_wagner) begin++;
    for (size_t r0 = begin; r0 < end && st == WB_OK;) {
      const int n = (int)(end - r0 < (size_t)chunk ? end - r0 : (size_t)chunk);
      st = wb_qsm_eval_record(q, r, r0, n, hinge, NULL, ctx);
      const double *phi = NULL;
      int steps = 0;
      if (st == WB_OK) {
        st = wb_qsm_features(q, side, &phi, NULL, &steps);
        if (st != WB_OK) st = wb_fail(ctx, st, "discover data: no QSM features");
      }
      if (st == WB_OK) elements_of_table(wb_qsm_state_table(q, side), n, d->point, e, e_eq);
      if (st == WB_OK)
        st = wb_discover_data_add_lagged(d, n, e, e_eq, phi, fz + r0, first_block + k, ctx);
      r0 += (size_t)n;
    }
  }
  free(e);
  return st;
}

/* ---- options and schedule -------------------------------------------------------- */

void wb_discover_options_default(wb_discover_options *o) {
  o->keep = 100;
  o->n_ave = 10;
  o->groups = 8;
  o->split_rows = 0;
  o->n_lambda = 10;
  o->lambda_min = 1e-15;
  o->lambda_max = 1e1;
  o->magnitude = 1;
  o->eig_all_limit = 800;
  o->pcg_max_iterations = 40;
  o->lambda_every = 1;
  o->lambda_track = 1;
  o->track_pcg_iterations = 40;
  o->threads = 0;
  o->compact_columns = INT_MAX;
  o->own_pcg_iterations = 20;
  o->block_rows = 1024;
  o->data_seed = 1;
  o->progress = NULL;
  o->blas_threads = 0; /* OpenBLAS's setting is the caller's (discover.h) */
}

/* OpenBLAS thread count for one call (discover.h, blas_threads): returns
 * the count to restore, 0 for nothing to restore. */
enum { BLAS_SMALL_COLUMNS = 1200 }; /* one thread up to here (blas_threads.h) */
static int blas_enter(const wb_discover_options *o, int columns) {
  return wb_blas_threads_enter(o->blas_threads > 0 ? o->blas_threads
                               : o->blas_threads < 0 && columns <= BLAS_SMALL_COLUMNS ? 1
                                                                                       : 0);
}
static void blas_leave(int prev) { wb_blas_threads_leave(prev); }

/* App. C: 0.02 N above 1000, max(1, 0.01 N) otherwise; floor. */
int wb_discover_elim_count(int n) {
  int k = n > 1000 ? (int)(0.02 * n) : (int)(0.01 * n);
  return k < 1 ? 1 : k;
}

/* ---- Gram accumulation ------------------------------------------------------------ */

enum { HALF_VECTORS = 15 }; /* vectors of length n per half (half_bind) */

/* Doubles per column of a half's vectors: HALF_VECTORS and the λ grid's
 * two columns per λ and flag per λ (select_tridiag). */
static size_t half_doubles(const wb_discover_options *o) {
  return HALF_VECTORS + 2 * (size_t)o->n_lambda + 1;
}

enum { MAX_LANES = 16 };    /* threads of halves_concurrent */
enum { MAX_GROUPS = 256 };  /* options.groups (check_options) */

typedef struct gram_build gram_build; /* the Gram pass under way (discover_next) */

struct wb_discover {
  const wb_candidates *cand;
  const wb_discover_data *data;
  wb_discover_options opt;
  int n, nc, G;
  int lagged;                /* the library has lagged candidates */
  double *mean, *scale;      /* pre-scaling of the columns */
  double ymean, yhalfrange;
  long rows;                 /* rows of all parts */
  gram_build *build;         /* non-NULL until the Gram pass is complete */
  /* the pass's sums, in one array so that the parts combine them at once:
   * the group Grams' upper triangles, packed column by column (G × n (n +
   * 1) / 2: element (i, j), i ≤ j, of group g at g n (n + 1) / 2 + j (j +
   * 1) / 2 + i), then colsum and xty (G × n each), sy and syy (G each) */
  double *gram;
  double *colsum, *xty;
  double *sy, *syy;
  long *grows;               /* G */
  /* workspaces, sized for n columns */
  double *A, *R, *V, *work, *vec;
  /* the first half's reduction for the later halves (keep_reduction):
   * 5 n (τ, the factor of T₁ + λI, β₁, n floats of work), its λ,
   * ‖T₁ + λI‖∞, its column count (0: none); its Householder vectors are
   * in A's strict lower triangle */
  double *pre, pre_lambda, pre_norm;
  int pre_m;
  int pre_chol;              /* the kept preconditioner is a Cholesky factor
                                (keep_factor), not a reduction */
  int *runs;                 /* column runs of a gather, 2 n + 1 */
  double *gsum;              /* a gather's two whole store columns, 2 n
                                (gather_dense) */
  lapack_int lwork;
  double *lambdas;
  int blas_orig;             /* OpenBLAS threads before wb_discover_run */
  wb_discover_step *timing;  /* the step under way (its phase timers), or NULL */
  int threads;               /* threads of the halves (options.threads) */
  /* the group Grams the gathers read (compact_store): G packed upper
   * triangles of sn columns, the pass's (gram, n) or a copy restricted to
   * the columns of spos (per column its position there, −1: not there;
   * NULL: the pass's numbering) */
  double *sgram;
  int sn, *spos;
  int ws_cols;               /* A, R and V hold ws_cols² doubles (n but during a
                                run with a copied store, fit_workspaces) */
  int *scols;                /* cols in the store's numbering, n */
  /* the halves on threads (halves_concurrent): the workspaces of threads
   * 1.. for lane_m columns, and the halves' β */
  double *lane_buf;
  int lane_m;
};

static void build_free(gram_build *b);
static void release_store(wb_discover *w);

/* Phase timers of the step under way (wb_discover_step.seconds). */
static double tick(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
static void tock(const wb_discover *w, wb_discover_phase phase, double t0) {
  if (w->timing) w->timing->seconds[phase] += tick() - t0;
}

/* Doubles of a packed upper triangle of n × n. */
static size_t tri_size(size_t n) { return n * (n + 1) / 2; }

void wb_discover_destroy(wb_discover *w) {
  if (!w) return;
  build_free(w->build);
  release_store(w);
  free(w->lane_buf);
  free(w->mean);
  free(w->gram);
  free(w->grows);
  free(w->A);
  free(w->R);
  free(w->V);
  free(w->work);
  free(w->vec);
  free(w->pre);
  free(w->runs);
  free(w->gsum);
  free(w->scols);
  free(w->lambdas);
  free(w);
}

int wb_discover_columns(const wb_discover *w) { return w ? w->n : 0; }
long wb_discover_rows(const wb_discover *w) { return w && !w->build ? w->rows : 0; }

const double *wb_discover_group_gram(const wb_discover *w, int g, const double **colsum,
                                     const double **xty, long *rows) {
  if (!w || g < 0 || g >= w->G) return NULL;
  if (colsum) *colsum = w->colsum + (size_t)g * (size_t)w->n;
  if (xty) *xty = w->xty + (size_t)g * (size_t)w->n;
  if (rows) *rows = w->grows[g];
  return w->gram + (size_t)g * tri_size((size_t)w->n);
}

void wb_discover_prescale(const wb_discover *w, const double **mean, const double **scale) {
  if (mean) *mean = w ? w->mean : NULL;
  if (scale) *scale = w ? w->scale : NULL;
}

/* Θ for rows idx[0..B-1] into X (B × n, column-major), raw values;
 * E is a B × 50 element-major scratch, B × 100 with the lagged candidates
 * (the elements at t_eq after the present ones: a lagged factor's index
 * NE + e is its row of E, candidates.h). */
static void fill_block(const wb_discover *w, const long *idx, int B, double *E, double *X) {
  const wb_discover_data *d = w->data;
  for (int r = 0; r < B; r++) {
    const double *e = d->elem + (size_t)idx[r] * NE;
    for (int k = 0; k < NE; k++) E[(size_t)k * B + r] = e[k];
    if (w->lagged) {
      const double *eq = d->elem_eq + (size_t)idx[r] * NE;
      for (int k = 0; k < NE; k++) E[(size_t)(NE + k) * B + r] = eq[k];
    }
    const double *c = d->conv + (size_t)idx[r] * (size_t)d->nc;
    for (int j = 0; j < d->nc; j++) X[(size_t)j * B + r] = c[j];
  }
  const int nc = w->nc, ncand = w->n - nc;
  for (int j = 0; j < ncand; j++) {
    int f[3];
    int order = wb_candidates_factors(w->cand, j, f);
    double *x = X + (size_t)(nc + j) * B;
    const double *a = E + (size_t)f[0] * B;
    if (order == 1) {
      memcpy(x, a, sizeof *x * (size_t)B);
    } else {
      const double *b = E + (size_t)f[1] * B;
      if (order == 2) {
        for (int r = 0; r < B; r++) x[r] = a[r] * b[r];
      } else {
        const double *c = E + (size_t)f[2] * B;
        for (int r = 0; r < B; r++) x[r] = a[r] * b[r] * c[r];
      }
    }
  }
}

static uint64_t splitmix(uint64_t *s) {
  uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

static int library_is_lagged(const wb_candidates *c) {
  for (int j = wb_candidates_count(c) - 1; j >= 0; j--) /* lagged ones come last */
    if (wb_candidates_lagged(c, j)) return 1;
  return 0;
}

/* The Gram pass in phases (discover.h "The Gram pass in parts"): each
 * phase does this part's share of the work and hands out the quantities
 * that the parts combine; a phase reads only combined quantities, so that
 * every part reaches the same decisions. With one part (wb_discover_create)
 * nothing is combined and the arithmetic is the serial pass's. */
enum {
  PHASE_RANGE = 1, /* label and y range (max) */
  PHASE_LABELS,    /* label presence, rows, Σy (sum) */
  PHASE_GROUPS,    /* group row counts, shift row (sum) */
  PHASE_MOMENTS,   /* shifted column moments (sum) */
  PHASE_GRAMS,     /* group Grams (packed), column sums, Θᵀy, y moments (sum) */
  PHASE_DONE,      /* workspaces: the object is ready */
  PHASE_FAILED
};
enum { LABEL_SPAN_MAX = 1 << 24 }; /* block labels a pass may span (doubles of PHASE_LABELS) */

struct gram_build {
  int phase;
  long *idx;            /* local rows ordered by group */
  long *grp_of_row;     /* local row → group */
  long *lrows;          /* local rows per group */
  double *E, *X, *yb;   /* a block's elements, Θ and y */
  double *scratch;      /* one group's Gram, n × n, upper triangle zero between groups */
  double *buf;          /* the phases' own quantities */
  size_t nbuf;
  double *out;          /* what the phase hands out (buf or an accumulator) */
  size_t nout;
  double lmin;          /* first label of the combined range */
  long span;            /* labels in it */
  double ymin, ymax;
};

static void build_free(gram_build *b) {
  if (!b) return;
  free(b->idx);
  free(b->grp_of_row);
  free(b->lrows);
  free(b->E);
  free(b->X);
  free(b->yb);
  free(b->scratch);
  free(b->buf);
  free(b);
}

/* What the phase hands out. */
static void hand_out(gram_build *b, double *v, size_t n) {
  b->out = v;
  b->nout = n;
}

/* b->buf with room for n values, handed out. */
static wb_status build_buffer(gram_build *b, size_t n, wb_context *ctx) {
  if (n > b->nbuf) {
    double *v = realloc(b->buf, sizeof *v * n);
    if (!v) return wb_fail(ctx, WB_ERR_NOMEM, "discover: out of memory");
    b->buf = v;
    b->nbuf = n;
  }
  hand_out(b, b->buf, n);
  return WB_OK;
}

static wb_status check_options(const wb_discover_options *o, wb_context *ctx) {
  if (o->groups < 2 || o->groups % 2 || o->groups > MAX_GROUPS || o->n_ave < 1 ||
      o->n_lambda < 1 || o->keep < 1 || o->block_rows < 1 || o->pcg_max_iterations < 0 ||
      o->track_pcg_iterations < 0 || o->own_pcg_iterations < 0 || o->threads < 0 ||
      o->compact_columns < 0 ||
      o->lambda_every < 1 || o->lambda_track < 0 || o->lambda_track > 1 ||
      !(o->lambda_min > 0) || !(o->lambda_max >= o->lambda_min))
    return wb_fail(ctx, WB_ERR_DOMAIN, "discover: invalid options (groups even in [2, 256], n_ave, "
                                       "n_lambda, keep, block_rows, lambda_every ≥ 1, "
                                       "pcg_max_iterations, track_pcg_iterations, "
                                       "own_pcg_iterations, threads, "
                                       "compact_columns ≥ 0, "
                                       "lambda_track 0 or 1, 0 < lambda_min ≤ lambda_max)");
  return WB_OK;
}

/* The object with its accumulators (zero) and the pass's buffers. */
static wb_discover *discover_alloc(const wb_candidates *c, const wb_discover_data *d,
                                   const wb_discover_options *opt, int lagged) {
  wb_discover *w = calloc(1, sizeof *w);
  gram_build *b = w ? calloc(1, sizeof *b) : NULL;
  if (!b) {
    free(w);
    return NULL;
  }
  w->build = b;
  w->cand = c;
  w->data = d;
  w->lagged = lagged;
  w->opt = *opt;
  w->threads = opt->threads > 0 ? opt->threads : 1; /* wb_discover_run resolves 0 */
  w->nc = d->nc;
  w->n = d->nc + wb_candidates_count(c);
  w->G = opt->groups;
  const size_t n = (size_t)w->n, G = (size_t)w->G, N = (size_t)d->rows, B = (size_t)opt->block_rows;
  w->mean = malloc(sizeof(double) * 2 * n);
  w->gram = wb_large_calloc(G * (tri_size(n) + 2 * n + 2), sizeof(double));
  w->grows = calloc(G, sizeof(long));
  w->lambdas = malloc(sizeof(double) * (size_t)opt->n_lambda);
  b->idx = malloc(sizeof *b->idx * (N ? N : 1));
  b->grp_of_row = malloc(sizeof *b->grp_of_row * (N ? N : 1));
  b->lrows = calloc(G, sizeof *b->lrows);
  b->E = malloc(sizeof *b->E * B * NE * (lagged ? 2 : 1));
  b->X = wb_large_calloc(B * n, sizeof *b->X);
  b->yb = malloc(sizeof *b->yb * B);
  b->scratch = wb_large_calloc(n * n, sizeof *b->scratch);
  if (!w->mean || !w->gram || !w->grows || !w->lambdas || !b->idx || !b->grp_of_row ||
      !b->lrows || !b->E || !b->X || !b->yb || !b->scratch) {
    wb_discover_destroy(w);
    return NULL;
  }
  w->scale = w->mean + n;
  w->colsum = w->gram + G * tri_size(n);
  w->xty = w->colsum + G * n;
  w->sy = w->xty + G * n;
  w->syy = w->sy + G;
  for (int l = 0; l < opt->n_lambda; l++)
    w->lambdas[l] = opt->n_lambda == 1 ? opt->lambda_min
                    : exp(log(opt->lambda_min) + (log(opt->lambda_max) - log(opt->lambda_min)) *
                                                     l / (opt->n_lambda - 1));
  b->phase = PHASE_RANGE;
  return w;
}

static wb_discover *discover_begin(const wb_candidates *c, const wb_discover_data *d,
                                   const wb_discover_options *o, wb_context *ctx) {
  if (!c || !d) {
    wb_fail(ctx, WB_ERR_NULL, "discover: NULL candidates or data");
    return NULL;
  }
  wb_discover_options opt;
  if (o) opt = *o;
  else wb_discover_options_default(&opt);
  if (check_options(&opt, ctx) != WB_OK) return NULL;
  const int lagged = library_is_lagged(c);
  if (lagged && d->rows_without_lag > 0) {
    wb_fail(ctx, WB_ERR_UNSUPPORTED,
            "discover: lagged candidates need every row's elements at t - T/8 "
            "(%ld rows were added without them: wb_discover_data_add_lagged)",
            d->rows_without_lag);
    return NULL;
  }
  wb_discover *w = discover_alloc(c, d, &opt, lagged);
  if (!w) wb_fail(ctx, WB_ERR_NOMEM, "discover: out of memory (groups × columns² / 2 doubles)");
  return w;
}

/* PHASE_RANGE: the range of this part's labels and targets, negated where
 * the combined value is a minimum (−∞ for none). */
static wb_status hand_range(wb_discover *w, wb_context *ctx) {
  gram_build *b = w->build;
  const wb_discover_data *d = w->data;
  wb_status st = build_buffer(b, 4, ctx);
  if (st != WB_OK) return st;
  double v[4] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (long i = 0; i < d->rows; i++) {
    v[0] = fmax(v[0], d->block[i]);
    v[1] = fmax(v[1], -d->block[i]);
    v[2] = fmax(v[2], d->y[i]);
    v[3] = fmax(v[3], -d->y[i]);
  }
  memcpy(b->buf, v, sizeof v);
  return WB_OK;
}

/* PHASE_LABELS: presence of each label in the combined range, then this
 * part's rows, Σy and whether it has rows. */
static wb_status hand_labels(wb_discover *w, wb_context *ctx) {
  gram_build *b = w->build;
  const wb_discover_data *d = w->data;
  if (b->buf[0] == -HUGE_VAL) return wb_fail(ctx, WB_ERR_DOMAIN, "discover: fewer than 2 rows of data");
  b->lmin = -b->buf[1];
  b->ymax = b->buf[2];
  b->ymin = -b->buf[3];
  if (b->buf[0] - b->lmin >= LABEL_SPAN_MAX)
    return wb_fail(ctx, WB_ERR_DOMAIN, "discover: block labels span more than %d values",
                   LABEL_SPAN_MAX);
  b->span = (long)(b->buf[0] - b->lmin) + 1;
  wb_status st = build_buffer(b, (size_t)b->span + 3, ctx);
  if (st != WB_OK) return st;
  double *v = b->buf, ysum = 0.0;
  memset(v, 0, sizeof *v * ((size_t)b->span + 3));
  for (long i = 0; i < d->rows; i++) {
    v[(long)(d->block[i] - b->lmin)] = 1.0;
    ysum += d->y[i];
  }
  v[b->span] = (double)d->rows;
  v[b->span + 1] = ysum;
  v[b->span + 2] = d->rows > 0;
  return WB_OK;
}

/* Rows ordered by group, and the local row counts per group. */
static void order_by_group(gram_build *b, long rows, size_t G) {
  size_t k = 0;
  for (size_t g = 0; g < G; g++)
    for (long i = 0; i < rows; i++)
      if ((size_t)b->grp_of_row[i] == g) {
        b->idx[k++] = i;
        b->lrows[g]++;
      }
}

/* Row → group (split_rows): a draw from data_seed, the row's block label
 * and its position among the rows of its block (the same in any part,
 * since a block's rows are all in one part). seen[k]: rows of label
 * lmin + k so far. */
static wb_status assign_rows(wb_discover *w, wb_context *ctx) {
  gram_build *b = w->build;
  const wb_discover_data *d = w->data;
  long *seen = calloc((size_t)b->span, sizeof *seen);
  if (!seen) return wb_fail(ctx, WB_ERR_NOMEM, "discover: out of memory");
  for (long i = 0; i < d->rows; i++) {
    const long k = (long)(d->block[i] - b->lmin);
    uint64_t s = ((uint64_t)d->block[i] << 32) ^ (uint64_t)seen[k]++;
    s = splitmix(&s) ^ w->opt.data_seed;
    b->grp_of_row[i] = (long)(splitmix(&s) % (uint64_t)w->G);
  }
  free(seen);
  order_by_group(b, d->rows, (size_t)w->G);
  return WB_OK;
}

/* Block → group: the distinct labels (in the combined range, ascending)
 * shuffled with data_seed, label position p in group perm[p] % G; with
 * fewer labels than groups, rows are dealt instead (groups must not be
 * empty), which needs each row's index in all the rows: one part only.
 * pos[k]: the position of label lmin + k (or −1). */
static wb_status assign_groups(wb_discover *w, const double *present, long parts,
                               wb_context *ctx) {
  if (w->opt.split_rows) return assign_rows(w, ctx);
  gram_build *b = w->build;
  const wb_discover_data *d = w->data;
  const size_t G = (size_t)w->G;
  long *pos = malloc(sizeof *pos * (size_t)b->span);
  if (!pos) return wb_fail(ctx, WB_ERR_NOMEM, "discover: out of memory");
  size_t nl = 0;
  for (long k = 0; k < b->span; k++) pos[k] = present[k] > 0.0 ? (long)nl++ : -1;
  if (nl < G && parts > 1) {
    free(pos);
    return wb_fail(ctx, WB_ERR_DOMAIN,
                   "discover: %zu blocks for %zu groups: rows in parts need at least one "
                   "block per group",
                   nl, G);
  }
  int *perm = malloc(sizeof *perm * (nl ? nl : 1));
  if (!perm) {
    free(pos);
    return wb_fail(ctx, WB_ERR_NOMEM, "discover: out of memory");
  }
  for (size_t i = 0; i < nl; i++) perm[i] = (int)i;
  uint64_t s = w->opt.data_seed;
  for (size_t i = nl; i > 1; i--) {
    size_t j = (size_t)(splitmix(&s) % i);
    int t = perm[i - 1];
    perm[i - 1] = perm[j];
    perm[j] = t;
  }
  for (long i = 0; i < d->rows; i++)
    b->grp_of_row[i] = nl >= G ? perm[pos[(long)(d->block[i] - b->lmin)]] % (long)G : i % (long)G;
  free(perm);
  free(pos);
  order_by_group(b, d->rows, G);
  return WB_OK;
}

/* PHASE_GROUPS: the combined rows and y statistics; this part's groups;
 * hands out its rows per group and its first row (the shift of the
 * moments: the first row of all, or the mean of the parts' first rows). */
static wb_status hand_groups(wb_discover *w, wb_context *ctx) {
  gram_build *b = w->build;
  const double N = b->buf[b->span], ysum = b->buf[b->span + 1], parts = b->buf[b->span + 2];
  if (N < 2.0) return wb_fail(ctx, WB_ERR_DOMAIN, "discover: fewer than 2 rows of data");
  w->ymean = ysum / N;
  w->yhalfrange = 0.5 * (b->ymax - b->ymin) > 0.0 ? 0.5 * (b->ymax - b->ymin) : 1.0;
  w->rows = (long)N;
  wb_status st = assign_groups(w, b->buf, (long)parts, ctx);
  const size_t n = (size_t)w->n, G = (size_t)w->G;
  if (st == WB_OK) st = build_buffer(b, G + n + 1, ctx);
  if (st != WB_OK) return st;
  double *v = b->buf;
  memset(v, 0, sizeof *v * (G + n + 1));
  for (size_t g = 0; g < G; g++) v[g] = (double)b->lrows[g];
  if (w->data->rows > 0) {
    fill_block(w, b->idx, 1, b->E, b->X);
    memcpy(v + G, b->X, sizeof *v * n);
    v[G + n] = 1.0;
  }
  return WB_OK;
}

/* The row sums of a block's columns (X, nb rows × n, column-major) go
 * SUM_CHAINS columns at a time: each column's additions stay in row order
 * (the same sums to the bit as one column at a time), and the chains of
 * additions run side by side instead of waiting on one another. */
enum { SUM_CHAINS = 4 };
/* (The helpers below are called with the constant SUM_CHAINS for a full
 * set of columns, so that the compiler keeps the chains in registers.) */

/* For the kk ≤ SUM_CHAINS columns from x: a1[k] = Σ_r (x_rk − sh[k]),
 * a2[k] = Σ_r (x_rk − sh[k])². */
static inline void moment_chains(const double *x, int nb, int kk, const double *sh, double *a1,
                                 double *a2) {
  for (int k = 0; k < kk; k++) a1[k] = a2[k] = 0.0;
  for (int r = 0; r < nb; r++)
    for (int k = 0; k < kk; k++) {
      double v = x[(size_t)k * (size_t)nb + (size_t)r] - sh[k];
      a1[k] += v;
      a2[k] += v * v;
    }
}

/* s1[j] += Σ_r (x_rj − shift_j), s2[j] += Σ_r (x_rj − shift_j)². */
static void block_moments(const double *X, int nb, size_t n, const double *shift, double *s1,
                          double *s2) {
  double a1[SUM_CHAINS], a2[SUM_CHAINS];
  for (size_t j = 0; j < n; j += SUM_CHAINS) {
    const int kk = n - j < SUM_CHAINS ? (int)(n - j) : SUM_CHAINS;
    if (kk == SUM_CHAINS) moment_chains(X + j * (size_t)nb, nb, SUM_CHAINS, shift + j, a1, a2);
    else moment_chains(X + j * (size_t)nb, nb, kk, shift + j, a1, a2);
    for (int k = 0; k < kk; k++) {
      s1[j + (size_t)k] += a1[k];
      s2[j + (size_t)k] += a2[k];
    }
  }
}

/* For the kk ≤ SUM_CHAINS columns from x: x_rk ← (x_rk − m[k]) is[k] and
 * a[k] = Σ_r of the new values. */
static inline void prescale_chains(double *x, int nb, int kk, const double *m, const double *is,
                                   double *a) {
  for (int k = 0; k < kk; k++) a[k] = 0.0;
  for (int r = 0; r < nb; r++)
    for (int k = 0; k < kk; k++) {
      double *v = x + (size_t)k * (size_t)nb + (size_t)r;
      *v = (*v - m[k]) * is[k];
      a[k] += *v;
    }
}

/* x_rj ← (x_rj − mean_j) / scale_j (a product with the reciprocal), and
 * cs[j] += Σ_r x_rj of the pre-scaled values. */
static void prescale_block(double *X, int nb, size_t n, const double *mean, const double *scale,
                           double *cs) {
  double is[SUM_CHAINS], a[SUM_CHAINS];
  for (size_t j = 0; j < n; j += SUM_CHAINS) {
    const int kk = n - j < SUM_CHAINS ? (int)(n - j) : SUM_CHAINS;
    for (int k = 0; k < kk; k++) is[k] = 1.0 / scale[j + (size_t)k];
    if (kk == SUM_CHAINS) prescale_chains(X + j * (size_t)nb, nb, SUM_CHAINS, mean + j, is, a);
    else prescale_chains(X + j * (size_t)nb, nb, kk, mean + j, is, a);
    for (int k = 0; k < kk; k++) cs[j + (size_t)k] += a[k];
  }
}

/* PHASE_MOMENTS: Σ(x − shift) and Σ(x − shift)² of this part's columns. */
static wb_status hand_moments(wb_discover *w, wb_context *ctx) {
  gram_build *b = w->build;
  const size_t n = (size_t)w->n, G = (size_t)w->G, B = (size_t)w->opt.block_rows;
  const size_t N = (size_t)w->data->rows;
  for (size_t g = 0; g < G; g++) {
    w->grows[g] = (long)b->buf[g];
    if (w->grows[g] == 0)
      return wb_fail(ctx, WB_ERR_DOMAIN, "discover: group %zu has no rows (%zu groups)", g, G);
  }
  double *shift = malloc(sizeof *shift * n);
  wb_status st = shift ? build_buffer(b, 2 * n, ctx) : wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  if (st != WB_OK) {
    free(shift);
    return st;
  }
  const double parts = b->buf[G + n];
  for (size_t j = 0; j < n; j++) shift[j] = b->buf[G + j] / parts;
  double *s1 = b->buf, *s2 = b->buf + n;
  memset(s1, 0, sizeof *s1 * 2 * n);
  for (size_t r0 = 0; r0 < N; r0 += B) {
    int nb = (int)(N - r0 < B ? N - r0 : B);
    fill_block(w, b->idx + r0, nb, b->E, b->X);
    block_moments(b->X, nb, n, shift, s1, s2);
  }
  memcpy(w->mean, shift, sizeof *shift * n); /* the shift, until the moments are combined */
  free(shift);
  return WB_OK;
}

/* The upper triangle of the n × n Gram S into P, packed column by column
 * (the part dsyrk forms and the gathers read: the sum across the parts
 * moves n (n + 1) / 2 doubles per group instead of n², and the object
 * holds no more), S's triangle zeroed again for the next group. */
static void pack_gram(double *S, size_t n, double *P) {
  for (size_t j = 0; j < n; j++, P += j) {
    memcpy(P, S + j * n, sizeof *P * (j + 1));
    memset(S + j * n, 0, sizeof *S * (j + 1));
  }
}

/* This part's rows of group g, pre-scaled, into its Gram (summed in the
 * scratch, then packed), column sums, Θᵀy and y moments. */
static void accumulate_group(wb_discover *w, size_t g, size_t r0) {
  gram_build *b = w->build;
  const size_t n = (size_t)w->n, B = (size_t)w->opt.block_rows;
  double *Gg = b->scratch, *cs = w->colsum + g * n, *xy = w->xty + g * n;
  const size_t end = r0 + (size_t)b->lrows[g];
  for (int nb; r0 < end; r0 += (size_t)nb) {
    nb = (int)(end - r0 < B ? end - r0 : B);
    fill_block(w, b->idx + r0, nb, b->E, b->X);
    prescale_block(b->X, nb, n, w->mean, w->scale, cs);
    for (int r = 0; r < nb; r++) {
      b->yb[r] = w->data->y[b->idx[r0 + (size_t)r]] - w->ymean;
      w->sy[g] += b->yb[r];
      w->syy[g] += b->yb[r] * b->yb[r];
    }
    cblas_dsyrk(CblasColMajor, CblasUpper, CblasTrans, (int)n, nb, 1.0, b->X, nb, 1.0, Gg,
                (int)n);
    cblas_dgemv(CblasColMajor, CblasTrans, nb, (int)n, 1.0, b->X, nb, b->yb, 1, 1.0, xy, 1);
  }
  pack_gram(Gg, n, w->gram + g * tri_size(n));
}

/* PHASE_GRAMS: the global means and standard deviations from the combined
 * moments, then this part's group Grams of the pre-scaled columns. */
static void accumulate_grams(wb_discover *w) {
  gram_build *b = w->build;
  const size_t n = (size_t)w->n, G = (size_t)w->G;
  const double N = (double)w->rows;
  for (size_t j = 0; j < n; j++) {
    double m1 = b->buf[j] / N, var = b->buf[n + j] / N - m1 * m1;
    w->mean[j] += m1;
    w->scale[j] = var > 0.0 ? sqrt(var) : 1.0;
  }
  size_t r0 = 0;
  for (size_t g = 0; g < G; g++) {
    accumulate_group(w, g, r0);
    r0 += (size_t)b->lrows[g];
    if (w->opt.progress) {
      fprintf(w->opt.progress, "\rdiscover: Gram group %zu/%zu", g + 1, G);
      fflush(w->opt.progress);
    }
  }
  if (w->opt.progress) fprintf(w->opt.progress, "\n");
}

/* workspaces: A (training Gram), R (correlation, then its tridiagonal
 * reduction), V (validation Gram) -- on huge pages where granted, as the
 * group Grams: the run's first step would otherwise fault in their 4 KB
 * pages (1.6 s of gathers at full size, against 0.7 s in the next step) --,
 * vectors (half_bind), the kept reduction (keep_reduction), the dsytrd and
 * dormtr work (queried once, for all column counts up to n) */
static wb_status alloc_workspaces(wb_discover *w, wb_context *ctx) {
  const size_t n = (size_t)w->n;
  w->A = wb_large_malloc(n * n, sizeof(double));
  w->R = wb_large_malloc(n * n, sizeof(double));
  w->V = wb_large_malloc(n * n, sizeof(double));
  w->vec = malloc(sizeof(double) * half_doubles(&w->opt) * n);
  w->pre = malloc(sizeof(double) * 5 * n);
  w->runs = malloc(sizeof(int) * (2 * n + 1));
  w->gsum = malloc(sizeof(double) * 2 * n);
  w->scols = malloc(sizeof(int) * n);
  w->sgram = w->gram;
  w->sn = w->n;
  w->ws_cols = w->n;
  if (!w->A || !w->R || !w->V || !w->vec || !w->pre || !w->runs || !w->gsum ||
      !w->scols)
    return wb_fail(ctx, WB_ERR_NOMEM, "discover: out of memory (groups × columns² / 2 doubles)");
  double q1 = 0.0, q2 = 0.0;
  const lapack_int ln = (lapack_int)n;
  lapack_int info = LAPACKE_dsytrd_work(LAPACK_COL_MAJOR, 'U', ln, w->R, ln, w->vec, w->vec + n,
                                        w->vec + 2 * n, &q1, -1);
  /* dormtr on the λ grid's n_lambda columns at once (select_tridiag) */
  if (info == 0)
    info = LAPACKE_dormtr_work(LAPACK_COL_MAJOR, 'L', 'U', 'N', ln, w->opt.n_lambda, w->R, ln,
                               w->vec + 2 * n, w->vec + 3 * n, ln, &q2, -1);
  if (info != 0)
    return wb_fail(ctx, WB_ERR_NUMERIC, "discover: LAPACK workspace query failed (%d)", (int)info);
  w->lwork = (lapack_int)fmax(fmax(q1, q2), 1.0);
  w->work = malloc(sizeof(double) * (size_t)w->lwork);
  return w->work ? WB_OK : wb_fail(ctx, WB_ERR_NOMEM, "discover: out of memory");
}

/* One phase: its work on the combined values of the last, and the next
 * quantities to combine (*values NULL once the object is ready). */
static wb_status discover_next(wb_discover *w, double **values, size_t *count,
                               wb_discover_combine *how, wb_context *ctx) {
  gram_build *b = w->build;
  const size_t n = (size_t)w->n, G = (size_t)w->G;
  wb_status st = WB_OK;
  const int phase = b->phase;
  switch (phase) {
  case PHASE_RANGE: st = hand_range(w, ctx); break;
  case PHASE_LABELS: st = hand_labels(w, ctx); break;
  case PHASE_GROUPS: st = hand_groups(w, ctx); break;
  case PHASE_MOMENTS: st = hand_moments(w, ctx); break;
  case PHASE_GRAMS:
    accumulate_grams(w);
    hand_out(b, w->gram, G * (tri_size(n) + 2 * n + 2));
    break;
  case PHASE_DONE:
    /* before the workspaces, which are written at once (huge pages): the
     * peak holds neither the n × n scratch nor the block of Θ */
    free(b->scratch);
    free(b->X);
    b->scratch = b->X = NULL;
    st = alloc_workspaces(w, ctx);
    hand_out(b, NULL, 0);
    break;
  default: st = wb_fail(ctx, WB_ERR_DOMAIN, "discover: the Gram pass has failed");
  }
  *values = st == WB_OK ? b->out : NULL;
  *count = st == WB_OK ? b->nout : 0;
  *how = phase == PHASE_RANGE ? WB_DISCOVER_MAX : WB_DISCOVER_SUM;
  if (st != WB_OK) {
    b->phase = PHASE_FAILED;
  } else if (phase == PHASE_DONE) {
    build_free(b);
    w->build = NULL;
  } else {
    b->phase++;
  }
  return st;
}

static wb_discover *discover_create(const wb_candidates *c, const wb_discover_data *d,
                                    const wb_discover_options *o, wb_context *ctx) {
  wb_discover *w = discover_begin(c, d, o, ctx);
  double *v;
  size_t count;
  wb_discover_combine how;
  wb_status st = w ? WB_OK : WB_ERR_NOMEM;
  do {
    if (st == WB_OK) st = discover_next(w, &v, &count, &how, ctx);
  } while (st == WB_OK && v);
  if (st != WB_OK) {
    wb_discover_destroy(w);
    return NULL;
  }
  return w;
}

/* ---- ridge on a column subset ------------------------------------------------------- */

/* Runs of consecutive columns in cols (ascending): run r starts at
 * position run[2r] and ends before run[2r + 2] (run[2 nr] = na); its
 * first column is run[2r + 1]. Returns nr. Eliminations remove a few
 * columns at a time, so a handful of runs cover the survivors and the
 * Gram gathers below copy contiguous stretches. */
static int column_runs(int na, const int *cols, int *run) {
  int nr = 0;
  for (int i = 0; i < na; i++)
    if (i == 0 || cols[i] != cols[i - 1] + 1) {
      run[2 * nr] = i;
      run[2 * nr + 1] = cols[i];
      nr++;
    }
  run[2 * nr] = na;
  return nr;
}

/* Column j's upper part (positions 0..j) of the sum of the k group Grams
 * at base (packed, store numbering; column c = scols[j]) restricted to the
 * columns of the runs, into dst. */
static void gather_column(const double *const *base, int k, size_t c, const int *run, int j,
                          double *dst) {
  for (int r = 0; run[2 * r] <= j; r++) {
    const int i0 = run[2 * r], i1 = run[2 * r + 2] <= j + 1 ? run[2 * r + 2] : j + 1;
    stretch_sum(dst + i0, base, k, tri_size(c) + (size_t)run[2 * r + 1], (size_t)(i1 - i0));
    if (i1 == j + 1) break;
  }
}

/* Training standardization and validation statistics of one half, and
 * the vectors of the λ selection (select_tridiag). */
typedef struct half {
  int na;
  long mt, mv;
  double *mu, *sig, *b, *Sv, *Tv, *beta, *wv, *tmp, *c;
  double *tau, *td, *te, *dl, *el, *z;
  double *grid;        /* the λ grid's z and β columns and flags (select_tridiag) */
  double muy, vary, syv, syyv;
  int total;           /* V holds the training plus validation Gram (step_total) */
  int from_gram;       /* R not formed: a later half's conjugate gradients apply
                          R + λI from A (half_setup, pcg_apply) */
} half;

static void half_bind(const wb_discover *w, half *h, int na) {
  double *v = w->vec;
  const size_t m = (size_t)na;
  h->na = na;
  double **slot[HALF_VECTORS] = {&h->mu, &h->sig, &h->b,   &h->Sv, &h->Tv,
                                 &h->beta, &h->wv, &h->tmp, &h->c,  &h->tau,
                                 &h->td, &h->te, &h->dl,  &h->el, &h->z};
  for (int k = 0; k < HALF_VECTORS; k++) *slot[k] = v + (size_t)k * m;
  h->grid = v + (size_t)HALF_VECTORS * m;
}

/* Column j of R (upper part) from column j of the training Gram A and the
 * training μ, σ: the correlation matrix of the standardized columns (a
 * constant column, σ = 0, gets a unit diagonal and zeros). */
static void correlation_column(const half *h, const double *A, double *R, size_t j) {
  const size_t m = (size_t)h->na;
  const double im = 1.0 / (double)h->mt, sj = h->sig[j];
  for (size_t i = 0; i <= j; i++) {
    const double si = h->sig[i];
    double v;
    if (sj == 0.0 || si == 0.0) v = i == j ? 1.0 : 0.0;
    else v = (A[j * m + i] * im - h->mu[i] * h->mu[j]) / (si * sj);
    R[j * m + i] = v;
  }
}

/* R (upper triangle) from the training Gram A (a factorization overwrote it). */
static void correlation_from_gram(wb_discover *w, half *h) {
  const double t0 = tick();
  h->from_gram = 0;
  for (size_t j = 0; j < (size_t)h->na; j++) correlation_column(h, w->A, w->R, j);
  tock(w, WB_DISCOVER_CORRELATION, t0);
}

/* Column c (store numbering) of group g's Gram in the store the gathers
 * read: the pass's group Grams over all n columns, or during a run their
 * copy restricted to the surviving columns (compact_store). */
static const double *store_column(const wb_discover *w, int g, int c) {
  return w->sgram + (size_t)g * tri_size((size_t)w->sn) + tri_size((size_t)c);
}

/* The store's numbering of cols (ascending) into w->scols, their runs
 * into w->runs (column_runs); returns the number of runs. */
static int store_cols(const wb_discover *w, int na, const int *cols) {
  for (int i = 0; i < na; i++) w->scols[i] = w->spos ? w->spos[cols[i]] : cols[i];
  return column_runs(na, w->scols, w->runs);
}

/* A, R and V resized to m² doubles: shrunk for the rest of a run, where
 * at most m columns remain (the copied store takes the memory freed:
 * G m² / 2 doubles against 3 (n² − m²) at m ≤ n / 2), or grown back to n²
 * after it. Returns 0 when a buffer could not grow (ws_cols then stays
 * below n; check_ready refuses the object). */
static int fit_workspaces(wb_discover *w, int m) {
  double **buf[3] = {&w->A, &w->R, &w->V};
  int ok = 1;
  for (int k = 0; k < 3; k++) {
    double *p = realloc(*buf[k], sizeof(double) * (size_t)m * (size_t)m);
    if (p) *buf[k] = p;
    else if (m > w->ws_cols) ok = 0; /* a shrink that failed keeps the larger buffer */
  }
  if (ok) w->ws_cols = m;
  return ok;
}

/* The store restricted to cols (ascending, all in the store), when at most
 * compact_columns remain and at most half the store's: the gathers then
 * read contiguous stretches instead of single elements spread over the
 * pass's columns (memory traffic; values copied, so every sum is the
 * same to the bit). Kept as it is when out of memory. */
static void compact_store(wb_discover *w, int na, const int *cols) {
  if (na > w->opt.compact_columns || 2 * (size_t)na > (size_t)w->sn) return;
  const size_t m = (size_t)na, t = tri_size(m);
  fit_workspaces(w, na);
  store_cols(w, na, cols); /* in the old numbering */
  int *pos = w->spos ? w->spos : malloc(sizeof *pos * (size_t)w->n);
  double *to = pos ? wb_large_malloc((size_t)w->G * t, sizeof *to) : NULL;
  if (!to) {
    if (pos != w->spos) free(pos);
    return;
  }
  for (int g = 0; g < w->G; g++)
    for (size_t j = 0; j < m; j++) {
      const double *src = store_column(w, g, w->scols[j]);
      double *dst = to + (size_t)g * t + tri_size(j);
      for (size_t i = 0; i <= j; i++) dst[i] = src[w->scols[i]];
    }
  if (w->sgram != w->gram) free(w->sgram);
  w->sgram = to;
  w->sn = na;
  w->spos = pos;
  for (int c = 0; c < w->n; c++) w->spos[c] = -1;
  for (int j = 0; j < na; j++) w->spos[cols[j]] = j;
}

/* Back to the pass's group Grams (the end of a run). */
static void release_store(wb_discover *w) {
  if (w->sgram != w->gram) free(w->sgram);
  w->sgram = w->gram;
  w->sn = w->n;
  free(w->spos);
  w->spos = NULL;
}

/* The vector sums of a half restricted to cols (ascending) over the group
 * statistics: training groups (train[g] != 0) into S, T, sy, syy, the
 * others into Sv, Tv, syv, syyv, row counts into rows[0] (training) and
 * rows[1]; and the training Gram's diagonal into A (na × na), summed as
 * gather_columns sums the rest (copied from the first group, then added
 * in ascending group order), which the standardization needs first.
 * store_cols has run. */
static void gather_sums(const wb_discover *w, const unsigned char *train, int na, const int *cols,
                        double *A, double *S, double *T, double *sy, double *syy, double *Sv,
                        double *Tv, double *syv, double *syyv, long rows[2]) {
  const size_t n = (size_t)w->n, m = (size_t)na;
  for (size_t j = 0; j < m; j++) {
    const size_t c = (size_t)cols[j];
    int first[2] = {1, 1};
    for (int g = 0; g < w->G; g++) {
      const int t = train[g] != 0;
      if (t) {
        const double a = store_column(w, g, w->scols[j])[w->scols[j]];
        if (first[1]) A[j * m + j] = a;
        else A[j * m + j] += a;
      }
      double *s = t ? S : Sv, *x = t ? T : Tv;
      s[j] = (first[t] ? 0.0 : s[j]) + w->colsum[(size_t)g * n + c];
      x[j] = (first[t] ? 0.0 : x[j]) + w->xty[(size_t)g * n + c];
      first[t] = 0;
    }
  }
  *sy = *syy = *syv = *syyv = 0.0;
  rows[0] = rows[1] = 0;
  for (int g = 0; g < w->G; g++) {
    const int t = train[g] != 0;
    *(t ? sy : syv) += w->sy[g];
    *(t ? syy : syyv) += w->syy[g];
    rows[!t] += w->grows[g];
  }
}

/* Runs shorter than this on average (columns per run) make a gather read
 * whole store columns (gather_dense): a run costs a loop of its own, while
 * a store column is one contiguous stretch. */
enum { DENSE_RUN_LENGTH = 16 };

/* Column j of A (the k[0] training groups at base[0]) and V (the k[1]
 * others at base[1], unless V is NULL) from a store with many holes: the groups'
 * store columns over their whole length (0 .. scols[j]) summed into
 * w->gsum, then the surviving positions picked out; the same sums as
 * gather_column's, to the bit. */
static void gather_dense(const wb_discover *w, const double *const *base[2], const int k[2],
                         size_t m, size_t j, double *V) {
  const size_t c = (size_t)w->scols[j], n = (size_t)w->n;
  const int *restrict sc = w->scols;
  stretch_sum(w->gsum, base[0], k[0], tri_size(c), c + 1);
  for (size_t i = 0; i <= j; i++) w->A[j * m + i] = w->gsum[sc[i]];
  if (!V) return;
  stretch_sum(w->gsum + n, base[1], k[1], tri_size(c), c + 1);
  for (size_t i = 0; i <= j; i++) V[j * m + i] = w->gsum[n + (size_t)sc[i]];
}

/* A half's Grams in one pass over the store: training groups into A, the
 * others into V (unless V is NULL; upper, na × na; columns outermost, so
 * each output column stays in cache while the groups are added, in
 * ascending group order), and R's column from A's (correlation_column)
 * while it is in cache, unless h->from_gram. store_cols has run and found
 * nruns runs. */
static void gather_columns(const wb_discover *w, const half *h, const unsigned char *train,
                           int nruns, double *V) {
  const size_t m = (size_t)h->na;
  const int dense = (size_t)nruns * DENSE_RUN_LENGTH > m;
  /* the groups' packed Grams, training and the others, in ascending order */
  const double *tb[MAX_GROUPS], *vb[MAX_GROUPS], *const *base[2] = {tb, vb};
  int k[2] = {0, 0};
  for (int g = 0; g < w->G; g++) {
    const double *b = store_column(w, g, 0);
    if (train[g]) tb[k[0]++] = b;
    else vb[k[1]++] = b;
  }
  for (size_t j = 0; j < m; j++) {
    if (dense) {
      gather_dense(w, base, k, m, j, V);
    } else {
      const size_t c = (size_t)w->scols[j];
      gather_column(tb, k[0], c, w->runs, (int)j, w->A + j * m);
      if (V) gather_column(vb, k[1], c, w->runs, (int)j, V + j * m);
    }
    if (!h->from_gram) correlation_column(h, w->A, w->R, j);
  }
}

/* Builds A (training raw Gram), R (correlation, unless from_gram: a
 * later half that will apply R + λI from A, which saves writing m²/2
 * doubles), b, μ, σ, and the validation sums (V Gram, unless total: V
 * then holds the step's total Gram, step_total). train[g] != 0 marks
 * training groups. */
static void half_setup(wb_discover *w, half *h, int na, const int *cols,
                       const unsigned char *train, int total, int from_gram) {
  half_bind(w, h, na);
  h->total = total;
  h->from_gram = from_gram;
  const size_t m = (size_t)na;
  double sy, syy;
  long rows[2];
  const double t0 = tick();
  const int nruns = store_cols(w, na, cols);
  gather_sums(w, train, na, cols, w->A, h->mu, h->b, &sy, &syy, h->Sv, h->Tv, &h->syv, &h->syyv,
              rows);
  h->mt = rows[0];
  h->mv = rows[1];
  const double im = 1.0 / (double)h->mt;
  h->muy = sy * im;
  h->vary = syy * im - h->muy * h->muy;
  for (size_t j = 0; j < m; j++) h->mu[j] *= im;
  for (size_t j = 0; j < m; j++) {
    double var = w->A[j * m + j] * im - h->mu[j] * h->mu[j];
    h->sig[j] = var > 1e-24 ? sqrt(var) : 0.0; /* 0 marks a constant column */
  }
  gather_columns(w, h, train, nruns, total ? NULL : w->V);
  tock(w, WB_DISCOVER_GATHER, t0);
  for (size_t j = 0; j < m; j++) {
    const double sj = h->sig[j];
    h->b[j] = sj == 0.0 ? 0.0 : (h->b[j] * im - h->mu[j] * h->muy) / sj;
  }
}

/* Mean squared error on rows of Gram M − Msub (Msub NULL: M; sums S, T,
 * sy, syy, count rows) of the model with standardized coefficients beta
 * (training μ, σ). */
static double half_sse(const half *h, const double *M, const double *Msub, const double *S,
                       const double *T, double sy, double syy, long rows, const double *beta,
                       double *wv, double *tmp) {
  const int m = h->na;
  double c0 = h->muy;
  for (int j = 0; j < m; j++) {
    wv[j] = h->sig[j] > 0.0 ? beta[j] / h->sig[j] : 0.0;
    c0 -= wv[j] * h->mu[j];
  }
  cblas_dsymv(CblasColMajor, CblasUpper, m, 1.0, M, m, wv, 1, 0.0, tmp, 1);
  if (Msub) cblas_dsymv(CblasColMajor, CblasUpper, m, -1.0, Msub, m, wv, 1, 1.0, tmp, 1);
  double wGw = cblas_ddot(m, wv, 1, tmp, 1), wT = cblas_ddot(m, wv, 1, T, 1),
         wS = cblas_ddot(m, wv, 1, S, 1);
  double sse = syy - 2.0 * wT - 2.0 * c0 * sy + wGw + 2.0 * c0 * wS + (double)rows * c0 * c0;
  return sse > 0.0 ? sse / (double)rows : 0.0;
}

static double nrmse(const wb_discover *w, double mse) { return sqrt(mse) / w->yhalfrange; }

/* λ selection (discover.h "Scale"): one tridiagonal reduction
 * R = Q T Qᵀ (dsytrd) serves the whole grid, β(λ) = Q (T + λI)⁻¹ Qᵀ b:
 * per λ a tridiagonal Cholesky solve (dpttrf/dpttrs, O(m)), then Q
 * applied to the whole grid's solutions at once (one dormtr on n_lambda
 * columns: its block reflectors are formed once, not per λ; 1.1 ms
 * against 8.4 ms for ten single columns at 800 columns on this machine),
 * and per λ the validation error from the validation Gram (O(m²)). R is
 * positive semidefinite up to rounding: a λ at which T + λI is not
 * positive definite is skipped. The training error follows from T:
 * mean (y_c − Zβ)² = var y − 2 uᵀz + zᵀTz with u = Qᵀb, z = (T + λI)⁻¹u.
 * Fills h->beta; R is overwritten. */
static wb_status select_tridiag(wb_discover *w, half *h, double *lambda, double *etrain,
                                double *eval, wb_context *ctx) {
  const int m = h->na, nl = w->opt.n_lambda;
  double t0 = tick();
  lapack_int info = LAPACKE_dsytrd_work(LAPACK_COL_MAJOR, 'U', m, w->R, m, h->td, h->te,
                                        h->tau, w->work, w->lwork);
  if (info != 0) return wb_fail(ctx, WB_ERR_NUMERIC, "discover: dsytrd failed (%d)", (int)info);
  memcpy(h->c, h->b, sizeof *h->c * (size_t)m);
  info = LAPACKE_dormtr_work(LAPACK_COL_MAJOR, 'L', 'U', 'T', m, 1, w->R, m, h->tau, h->c, m,
                             w->work, w->lwork);
  if (info != 0) return wb_fail(ctx, WB_ERR_NUMERIC, "discover: dormtr failed (%d)", (int)info);
  tock(w, WB_DISCOVER_REDUCTION, t0);
  t0 = tick();
  /* column l of Z: z(λ_l), of B: β(λ_l); ok[l] = 0 where T + λ_l I is not
   * positive definite (its columns zero) */
  double *Z = h->grid, *B = Z + (size_t)nl * m, *ok = B + (size_t)nl * m;
  for (int l = 0; l < nl; l++) {
    double *z = Z + (size_t)l * m;
    for (int k = 0; k < m; k++) h->dl[k] = h->td[k] + w->lambdas[l];
    memcpy(h->el, h->te, sizeof *h->el * (size_t)(m > 1 ? m - 1 : 0));
    memcpy(z, h->c, sizeof *z * (size_t)m);
    ok[l] = LAPACKE_dpttrf_work(m, h->dl, h->el) == 0 &&
            LAPACKE_dpttrs_work(LAPACK_COL_MAJOR, m, 1, h->dl, h->el, z, m) == 0;
    if (!ok[l]) memset(z, 0, sizeof *z * (size_t)m);
  }
  memcpy(B, Z, sizeof *B * (size_t)nl * (size_t)m);
  info = LAPACKE_dormtr_work(LAPACK_COL_MAJOR, 'L', 'U', 'N', m, nl, w->R, m, h->tau, B, m,
                             w->work, w->lwork);
  if (info != 0) return wb_fail(ctx, WB_ERR_NUMERIC, "discover: dormtr failed (%d)", (int)info);
  double best = HUGE_VAL;
  int lbest = -1;
  for (int l = 0; l < nl; l++) {
    if (!ok[l]) continue;
    const double *beta = B + (size_t)l * m;
    /* half_sse's scratch is h->dl (free after the solves) */
    double ev = half_sse(h, w->V, NULL, h->Sv, h->Tv, h->syv, h->syyv, h->mv, beta, h->wv, h->dl);
    if (ev < best) {
      best = ev;
      lbest = l;
    }
  }
  tock(w, WB_DISCOVER_GRID, t0);
  if (lbest < 0)
    return wb_fail(ctx, WB_ERR_NUMERIC, "discover: ridge matrix not positive definite at any λ");
  const double *z = Z + (size_t)lbest * m;
  memcpy(h->beta, B + (size_t)lbest * m, sizeof *h->beta * (size_t)m);
  double uz = 0.0, zTz = 0.0;
  for (int k = 0; k < m; k++) {
    uz += h->c[k] * z[k];
    zTz += h->td[k] * z[k] * z[k];
  }
  for (int k = 0; k + 1 < m; k++) zTz += 2.0 * h->te[k] * z[k] * z[k + 1];
  *lambda = w->lambdas[lbest];
  if (etrain) *etrain = nrmse(w, fmax(h->vary - 2.0 * uz + zTz, 0.0));
  if (eval) *eval = nrmse(w, best);
  return WB_OK;
}

/* Validation and training errors of h->beta. */
static void half_errors(wb_discover *w, half *h, double *etrain, double *eval) {
  const int m = h->na;
  if (eval)
    *eval = nrmse(w, half_sse(h, w->V, h->total ? w->A : NULL, h->Sv, h->Tv, h->syv, h->syyv,
                              h->mv, h->beta, h->wv, h->c));
  if (etrain) {
    /* training error from the raw training Gram A */
    double sy = h->muy * (double)h->mt, syy = (h->vary + h->muy * h->muy) * (double)h->mt;
    for (int j = 0; j < m; j++) h->Sv[j] = h->mu[j] * (double)h->mt; /* validation sums no longer needed */
    /* Θᵀy of training rows: b_j σ_j m + μ_j μy m */
    for (int j = 0; j < m; j++)
      h->Tv[j] = (h->b[j] * h->sig[j] + h->mu[j] * h->muy) * (double)h->mt;
    *etrain = nrmse(w, half_sse(h, w->A, NULL, h->Sv, h->Tv, sy, syy, h->mt, h->beta, h->wv, h->c));
  }
}

/* h->beta = (R + λI)⁻¹ b by Cholesky, R ← its factor U (R + λI = UᵀU).
 * Returns 0, or 1 when R + λI is not positive definite (R is then partly
 * overwritten: to be rebuilt from A by correlation_from_gram). */
static int chol_at(wb_discover *w, half *h, double lambda) {
  const int m = h->na;
  for (int j = 0; j < m; j++) w->R[(size_t)j * m + j] += lambda;
  if (LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'U', m, w->R, m) != 0) return 1;
  memcpy(h->beta, h->b, sizeof *h->beta * (size_t)m);
  /* dpotrs fails on bad arguments only, which dpotrf has accepted */
  LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'U', m, 1, w->R, m, h->beta, m);
  return 0;
}

/* Cholesky solve at λ (moved up the grid while R + λI is not positive
 * definite). R is overwritten. */
static wb_status solve_chol(wb_discover *w, half *h, double *lambda, double *etrain,
                            double *eval, wb_context *ctx) {
  const double t0 = tick();
  int l = 0;
  while (l < w->opt.n_lambda && w->lambdas[l] < *lambda * (1.0 - 1e-12)) l++;
  for (; l < w->opt.n_lambda; l++) {
    /* a failed factorization is rebuilt from A (rare: λ below the
     * rounding level of R's eigenvalues) */
    if (chol_at(w, h, w->lambdas[l]) == 0) {
      *lambda = w->lambdas[l];
      half_errors(w, h, etrain, eval);
      tock(w, WB_DISCOVER_CHOL, t0);
      return WB_OK;
    }
    correlation_from_gram(w, h);
  }
  return wb_fail(ctx, WB_ERR_NUMERIC, "discover: ridge matrix not positive definite at any λ");
}

/* The first half's reduction R₁ = Q₁ T₁ Q₁ᵀ (select_tridiag) kept for the
 * later halves' preconditioner (solve_pcg): τ, the factor of T₁ + λI at
 * its λ and β₁ into w->pre; the Householder vectors (dsytrd 'U': vector i
 * has i entries, in column i + 1 of R above the diagonal), as floats,
 * into A's strict lower triangle, which neither the gathers nor the
 * solves touch: vector i into column m − 1 − i, whose part below the
 * diagonal has room for i doubles. Only where later halves will use it. */
static int later_halves_iterate(const wb_discover *w, int m) {
  return m > w->opt.eig_all_limit && w->opt.n_ave > 1 && w->opt.pcg_max_iterations > 0;
}

static void keep_reduction(wb_discover *w, const half *h, double lambda) {
  const int m = h->na;
  w->pre_m = 0;
  w->pre_chol = 0;
  if (!later_halves_iterate(w, m)) return;
  double *tau = w->pre, *d = tau + m, *e = d + m, *beta = e + m;
  double norm = 0.0;
  for (int k = 0; k < m; k++) {
    d[k] = h->td[k] + lambda;
    norm = fmax(norm, fabs(d[k]) + (k ? fabs(h->te[k - 1]) : 0.0) +
                          (k + 1 < m ? fabs(h->te[k]) : 0.0));
  }
  memcpy(e, h->te, sizeof *e * (size_t)(m > 1 ? m - 1 : 0));
  memcpy(tau, h->tau, sizeof *tau * (size_t)(m > 1 ? m - 1 : 0));
  memcpy(beta, h->beta, sizeof *beta * (size_t)m);
  for (int i = 1; i < m - 1; i++) {
    const double *v = w->R + (size_t)(i + 1) * m;
    float *to = kept_column(w->A, m, i);
    for (int k = 0; k < i; k++) to[k] = (float)v[k];
  }
  /* T₁ + λI was factored at this λ in select_tridiag (a λ it skipped is never chosen) */
  w->pre_m = LAPACKE_dpttrf_work(m, d, e) == 0 ? m : 0;
  w->pre_lambda = lambda;
  w->pre_norm = norm;
}

/* The first half's Cholesky factor R₁ + λI = UᵀU (solve_chol, a step that
 * does not select λ: lambda_every) kept for the later halves in place of
 * the reduction: the same preconditioner (R₁ + λI)⁻¹, applied by two
 * triangular solves instead of Q₁ (T₁ + λI)⁻¹ Q₁ᵀ. U's diagonal into
 * w->pre (the slot of T₁'s diagonal), its strict upper columns, as floats,
 * where keep_reduction puts the Householder vectors (column j, j entries,
 * in vector j's place), β₁ as there. ‖R + λI‖ of the backward error stays
 * the last reduction's (discover.h: the halves' matrices differ little
 * from step to step). */
static void keep_factor(wb_discover *w, const half *h, double lambda) {
  const int m = h->na;
  w->pre_m = 0;
  if (!later_halves_iterate(w, m)) return;
  double *d = w->pre + m;
  memcpy(w->pre + 3 * (size_t)m, h->beta, sizeof *h->beta * (size_t)m);
  for (int j = 0; j < m; j++) {
    const double *u = w->R + (size_t)j * m;
    float *to = kept_column(w->A, m, j);
    for (int k = 0; k < j; k++) to[k] = (float)u[k];
    d[j] = u[j];
  }
  w->pre_m = m;
  w->pre_chol = 1;
  w->pre_lambda = lambda;
}

/* 1 when the Cholesky factorization of R + λI cannot fail, R an m × m
 * correlation matrix (semidefinite up to rounding): λ > 2 m (m + 1) u
 * (1 + λ), u the unit round-off (Higham Thm. 10.7; discover.h). */
static int chol_safe(int m, double lambda) {
  return lambda > 2.0 * m * (m + 1.0) * (DBL_EPSILON / 2) * (1.0 + lambda);
}

/* Relative margin by which the tracked λ's validation error must stay
 * below its grid neighbours' (track_lambda), so that rounding -- the
 * Cholesky path's errors against the reduction's -- cannot reverse the
 * comparison (measured, discover.h: 1.5e-13 relative). */
static const double TRACK_MARGIN = 1e-6;

/* x ← Q₁ᵀx (trans) or Q₁x, Q₁ = H(m−2)···H(0), H(i) = I − τᵢ v vᵀ with
 * v = (the kept vector i, 1, 0, …) (LAPACK dsytrd 'U'). */
static void reflect(const wb_discover *w, int m, int trans, float *x) {
  const double *tau = w->pre;
  for (int k = 0; k < m - 1; k++) {
    const int i = trans ? m - 2 - k : k;
    const float *v = kept_column(w->A, m, i);
    const float t = (float)(tau[i] * (x[i] + cblas_sdot(i, v, 1, x, 1)));
    x[i] -= t;
    cblas_saxpy(i, -t, v, 1, x, 1);
  }
}

/* z = (R₁ + λI)⁻¹ r = Q₁ (T₁ + λI)⁻¹ Q₁ᵀ r, Q₁ in single precision (half
 * the memory traffic of an iteration's two applications; the
 * preconditioner need not be exact: measured, the same iteration counts
 * as in double) */
static void precondition(const wb_discover *w, int m, const double *r, double *z) {
  const double *d = w->pre + m, *e = d + m;
  float *x = (float *)(w->pre + 4 * (size_t)m);
  for (int j = 0; j < m; j++) x[j] = (float)r[j];
  if (w->pre_chol) {
    /* in blocks on one OpenBLAS thread, where the run may set it (blas_threads
     * −1) or it is set: the column-by-column solve reads m²/2 floats in m
     * short stretches, the blocks' sgemv stream them (at 5,615 columns on
     * this 2-core machine, an iteration with R's dsymv on two threads took
     * 8.9 ms against 15.8 ms); on two threads OpenBLAS's start-up per sgemv
     * costs more than the blocks save (17.6 ms against 10.3 ms a solve),
     * so a caller's two threads keep the column-by-column solve */
    const int prev = w->blas_orig > 0 ? wb_blas_threads_enter(1) : 0;
    kept_factor_solve(w->A, m, w->pre + m, openblas_get_num_threads() == 1, x);
    wb_blas_threads_leave(prev);
    for (int j = 0; j < m; j++) z[j] = x[j];
    return;
  }
  reflect(w, m, 1, x);
  for (int j = 0; j < m; j++) z[j] = x[j];
  LAPACKE_dpttrs_work(LAPACK_COL_MAJOR, m, 1, d, e, z, m); /* d > 0 checked by dpttrf */
  for (int j = 0; j < m; j++) x[j] = (float)z[j];
  reflect(w, m, 0, x);
  for (int j = 0; j < m; j++) z[j] = x[j];
}

/* q = (R + λI) p (R: the upper triangle of w->R) */
static void ridge_apply(const wb_discover *w, int m, double lambda, const double *p, double *q) {
  memcpy(q, p, sizeof *q * (size_t)m);
  cblas_dsymv(CblasColMajor, CblasUpper, m, 1.0, w->R, m, p, 1, lambda, q, 1);
}

/* The half's own factor R + λI ≈ UᵀU in single precision (own_factor),
 * in w->R's first m²/2 doubles as an m × m float matrix. */
static const float *own_U(const wb_discover *w) { return (const float *)w->R; }

/* z = (UᵀU)⁻¹ r with the half's own single-precision factor. */
static void own_precondition(const wb_discover *w, int m, const double *r, double *z) {
  float *x = (float *)(w->pre + 4 * (size_t)m);
  for (int j = 0; j < m; j++) x[j] = (float)r[j];
  cblas_strsv(CblasColMajor, CblasUpper, CblasTrans, CblasNonUnit, m, own_U(w), m, x, 1);
  cblas_strsv(CblasColMajor, CblasUpper, CblasNoTrans, CblasNonUnit, m, own_U(w), m, x, 1);
  for (int j = 0; j < m; j++) z[j] = x[j];
}

/* The two preconditioners of a later half's conjugate gradients: the
 * first half's (R₁ + λI)⁻¹ (precondition), or the half's own factor. */
enum pcg_kind { PCG_FIRST_HALF, PCG_OWN };
static void pcg_precondition(const wb_discover *w, enum pcg_kind kind, int m, const double *r,
                             double *z) {
  if (kind == PCG_OWN) own_precondition(w, m, r, z);
  else precondition(w, m, r, z);
}

/* One conjugate-gradient step of length alpha along p (q = (R + λI) p,
 * rho = rᵀz): x, r, z = the preconditioned r, and the next direction p;
 * returns the new rᵀz. */
static double pcg_advance(const wb_discover *w, enum pcg_kind kind, int m, double alpha,
                          double rho, double *x, double *r, double *z, double *p,
                          const double *q) {
  cblas_daxpy(m, alpha, p, 1, x, 1);
  cblas_daxpy(m, -alpha, q, 1, r, 1);
  pcg_precondition(w, kind, m, r, z);
  /* Polak-Ribière: robust to the preconditioner's rounding (flexible CG) */
  const double rho1 = cblas_ddot(m, r, 1, z, 1), beta = -alpha * cblas_ddot(m, q, 1, z, 1) / rho;
  for (int j = 0; j < m; j++) p[j] = z[j] + beta * p[j];
  return rho1;
}

/* q = (R + λI) p with R the correlation matrix of the training raw Gram A
 * (upper triangle; A's strict lower triangle may hold the kept floats),
 * μ and σ: R = D⁻¹ (A / m_t − μμᵀ) D⁻¹, D = diag σ, a constant column's
 * row and column those of the identity (correlation_from_gram). u is
 * scratch. w->R is not read (track_decide: it holds a factor). */
static void correlation_apply(const wb_discover *w, const half *h, double lambda,
                              const double *p, double *u, double *q) {
  const int m = h->na;
  for (int j = 0; j < m; j++) u[j] = h->sig[j] > 0.0 ? p[j] / h->sig[j] : 0.0;
  const double mu_u = cblas_ddot(m, h->mu, 1, u, 1);
  cblas_dsymv(CblasColMajor, CblasUpper, m, 1.0 / (double)h->mt, w->A, m, u, 1, 0.0, q, 1);
  for (int j = 0; j < m; j++)
    q[j] = (h->sig[j] > 0.0 ? (q[j] - h->mu[j] * mu_u) / h->sig[j] : p[j]) + lambda * p[j];
}

/* q = (R + λI) p for a later half's conjugate gradients: from w->R, or
 * (PCG_OWN, w->R holds the factor; or R not formed, h->from_gram) from
 * the raw training Gram; u scratch. */
static void pcg_apply(const wb_discover *w, const half *h, enum pcg_kind kind, double lambda,
                      const double *p, double *u, double *q) {
  if (kind == PCG_OWN || h->from_gram) correlation_apply(w, h, lambda, p, u, q);
  else ridge_apply(w, h->na, lambda, p, q);
}

/* Normwise backward error accepted by solve_pcg: ‖b − (R + λI)β‖ ≤ tol
 * (‖R + λI‖ ‖β‖ + ‖b‖), ‖R + λI‖ ≈ ‖T₁ + λI‖∞ (Rigal-Gaches). A Cholesky
 * solve's is bounded by about 3m u (Higham Thm. 10.4), smaller in practice;
 * 1e-12 keeps the importances within 1e-10 of it (test_discover). */
static const double PCG_BACKWARD_ERROR = 1e-12;

/* Iterations after which solve_pcg gives up when the mean rate so far
 * would need more than pcg_max_iterations: where the halves differ too
 * much (few rows per column: 12,000 × 5,615 did not converge in 40), the
 * fallback then costs this many iterations, not the limit. */
enum { PCG_PROBE = 5 };

/* Preconditioned conjugate gradients (discover.h "Scale") for
 * (R + λI)β = b at the kept reduction's λ, from β₁, into h->beta: with the
 * first half's preconditioner (PCG_FIRST_HALF, at most pcg_max_iterations;
 * R + λI applied from w->R) or the half's own single-precision factor
 * (PCG_OWN, own_factor, at most own_pcg_iterations; R + λI applied from
 * the raw training Gram, as w->R holds the factor). Returns 1 if
 * converged, 0 if not tried -- no reduction at this λ and column count,
 * or λ at which the Cholesky factorization could fail (discover.h) -- or
 * not converged. Vectors: h's λ-selection ones. */
static int solve_pcg(wb_discover *w, half *h, enum pcg_kind kind, double lambda,
                     int *solves, int *fallbacks, int *iterations) {
  const int m = h->na;
  double *x = h->beta, *r = h->c, *z = h->z, *p = h->td, *q = h->te, *u = h->el;
  const int maxit = kind == PCG_OWN ? w->opt.own_pcg_iterations : w->opt.pcg_max_iterations;
  const double bn = cblas_dnrm2(m, h->b, 1), hn = w->pre_norm;
  memcpy(x, w->pre + 3 * (size_t)m, sizeof *x * (size_t)m);
  pcg_apply(w, h, kind, lambda, x, u, r);
  for (int j = 0; j < m; j++) r[j] = h->b[j] - r[j];
  pcg_precondition(w, kind, m, r, z);
  memcpy(p, z, sizeof *p * (size_t)m);
  double rho = cblas_ddot(m, r, 1, z, 1), eta0 = 0.0;
  for (int it = 0;; it++) {
    const double eta = cblas_dnrm2(m, r, 1) / (hn * cblas_dnrm2(m, x, 1) + bn);
    if (it == 0) eta0 = eta;
    if (eta <= PCG_BACKWARD_ERROR) {
      /* accepted on the true residual, not the recurrence's */
      pcg_apply(w, h, kind, lambda, x, u, q);
      for (int j = 0; j < m; j++) q[j] = h->b[j] - q[j];
      const int ok =
          cblas_dnrm2(m, q, 1) <= PCG_BACKWARD_ERROR * (hn * cblas_dnrm2(m, x, 1) + bn);
      *solves += ok;
      *fallbacks += !ok;
      *iterations += it;
      return ok;
    }
    const int slow = it >= PCG_PROBE && !(eta < eta0 && it * log(PCG_BACKWARD_ERROR / eta0) /
                                                             log(eta / eta0) <= maxit);
    if (it == maxit || slow || !(rho > 0.0)) {
      (*fallbacks)++;
      *iterations += it;
      return 0;
    }
    pcg_apply(w, h, kind, lambda, p, u, q);
    const double pq = cblas_ddot(m, p, 1, q, 1);
    if (!(pq > 0.0)) {
      (*fallbacks)++;
      *iterations += it + 1;
      return 0;
    }
    rho = pcg_advance(w, kind, m, rho / pq, rho, x, r, z, p, q);
  }
}

/* Whether a later half's conjugate gradients can run: the kept first half
 * at this λ and column count, a λ at which the Cholesky factorization
 * cannot fail (the Cholesky path's problem, discover.h), iterations. */
static int pcg_ready(const wb_discover *w, int m, double lambda, int maxit) {
  return maxit > 0 && w->pre_m == m && w->pre_lambda == lambda && chol_safe(m, lambda);
}

/* The half's own factor R + λI ≈ UᵀU (spotrf, half the time of dpotrf on
 * this machine) into own_U, converted in place from w->R's upper triangle:
 * float e of the m × m float matrix lies in double ⌊e/2⌋, read before it
 * in this order (memcpy: no type punning). Returns 0 if the factorization
 * failed. */
static int own_factor(wb_discover *w, int m, double lambda) {
  unsigned char *R = (unsigned char *)w->R;
  for (size_t j = 0; j < (size_t)m; j++)
    for (size_t i = 0; i <= j; i++) {
      const size_t e = j * (size_t)m + i;
      double v;
      memcpy(&v, R + e * sizeof v, sizeof v);
      const float f = (float)(i == j ? v + lambda : v);
      memcpy(R + e * sizeof f, &f, sizeof f);
    }
  return LAPACKE_spotrf_work(LAPACK_COL_MAJOR, 'U', m, (float *)w->R, m) == 0;
}

/* A later half by conjugate gradients on its own single-precision factor,
 * after the first half's preconditioner did not converge: κ(R + λI) u_single
 * is small at the λ seen (2.8e-3 at full size), so a few iterations reach
 * the backward error. Returns 1 if converged; else R is rebuilt for the
 * Cholesky solve. */
static int solve_own(wb_discover *w, half *h, double lambda, wb_discover_step *step) {
  const int m = h->na;
  if (!pcg_ready(w, m, lambda, w->opt.own_pcg_iterations)) return 0;
  const double t0 = tick();
  int ok = own_factor(w, m, lambda);
  if (ok) ok = solve_pcg(w, h, PCG_OWN, lambda, &step->own_solves, &step->own_fallbacks,
                         &step->own_iterations);
  else step->own_fallbacks++;
  tock(w, WB_DISCOVER_OWN, t0);
  if (!ok) correlation_from_gram(w, h);
  return ok;
}

/* Validation errors closer than this (relative) to the tracking
 * decision's threshold are left to the Cholesky solve (track_decide):
 * the conjugate gradients' matrix R + λI differs from the Cholesky
 * path's by rounding, as do the two paths' errors (measured, discover.h:
 * 1.5e-13 relative between the Cholesky and reduction paths' errors). */
static const double TRACK_CLOSE = 1e-9;

/* Share of the distance between e(x) and the decision's threshold that
 * the estimated bound must fall below before track_decide checks it. */
static const double TRACK_SAFETY = 0.5;

/* Iterations between track_decide's estimates of e(x). */
enum { TRACK_CHECK = 4 };

/* ∇e(β) of the validation error e = half_sse's mean squared error, with
 * respect to the standardized coefficients, into g, from half_sse's last
 * call at β (h->wv = β/σ, h->c = V h->wv): e = (1/m_v) Σ_v r_i²,
 * r_i = y_i − μ_y − Σ_j w_j (x_ij − μ_j), ∂e/∂w_j = −(2/m_v) Σ_v (x_ij − μ_j) r_i. */
static void validation_gradient(const half *h, double *g) {
  const int m = h->na;
  double c0 = h->muy;
  for (int j = 0; j < m; j++) c0 -= h->wv[j] * h->mu[j];
  const double sr = h->syv - c0 * (double)h->mv - cblas_ddot(m, h->Sv, 1, h->wv, 1);
  for (int j = 0; j < m; j++) {
    const double xr = h->Tv[j] - c0 * h->Sv[j] - h->c[j] - h->mu[j] * sr;
    g[j] = h->sig[j] > 0.0 ? -2.0 * xr / ((double)h->mv * h->sig[j]) : 0.0;
  }
}

/* The validation error at h->beta as nrmse² (mean squared error / y2) and
 * its gradient, divided by y2 as well, into g (track_decide). */
static double scaled_validation(wb_discover *w, half *h, double y2, double *g) {
  double e;
  half_errors(w, h, NULL, &e);
  validation_gradient(h, g);
  for (int i = 0; i < h->na; i++) g[i] /= y2;
  return e * e;
}

/* Tracking's decision at the neighbour λ_j by conjugate gradients
 * (discover.h "Scale"): (R + λ_j I)β = b from β_k = h->z, preconditioned
 * by the kept single-precision factor of R + λ_k I (keep_factor). w->R
 * holds that factor in double (track_lambda); with P = R + λ_k I, which
 * commutes with M = R + λ_j I, the error d = M⁻¹ r of an iterate x
 * satisfies dᵀPd ≤ c² rᵀP⁻¹r, c = max(1, λ_k / λ_j) (the eigenvalues of
 * P M⁻¹ are (a + λ_k) / (a + λ_j), a ≥ 0 those of R), and the validation
 * error e (a quadratic with Hessian 2 H, H the validation rows'
 * standardized Gram) at the solution differs from e(x) by at most
 * |∇e(x)ᵀd| + dᵀHd ≤ c √(gᵀP⁻¹g · rᵀP⁻¹r) + tr H · c² rᵀP⁻¹r / λ_k,
 * both evaluated with the double factor on the true residual (R's
 * eigenvalues taken ≥ −m (m + 1) u, half chol_safe's margin, for the
 * rounding of R). The second term is ≥ 0 and enters the upper end only.
 * The iterations stop when the first term, estimated with the
 * single-precision factor every TRACK_CHECK iterations, falls below
 * TRACK_SAFETY of the distance from e(x) to the decision's threshold; the
 * decision -- e_k below e_j (1 − TRACK_MARGIN) or not -- is returned (1
 * or 0) when it holds over the whole interval, widened by TRACK_CLOSE
 * e(x), else −1: the Cholesky solve decides (so, also when the
 * iterations are slow, at most track_pcg_iterations). Vectors: β in
 * h->beta (half_errors reads it), the λ-selection ones as scratch; β_k
 * stays in h->z. */
static int track_decide(wb_discover *w, half *h, int k, int j, double ek,
                        wb_discover_step *step) {
  const int m = h->na, maxit = w->opt.track_pcg_iterations;
  const double lk = w->lambdas[k], lj = w->lambdas[j];
  if (maxit < 1 || w->pre_m != m || !w->pre_chol || w->pre_lambda != lk) return -1;
  double *x = h->beta, *r = h->tau, *z = h->td, *p = h->te, *q = h->dl, *u = h->el;
  const double y2 = w->yhalfrange * w->yhalfrange; /* errors as mse / y2 = nrmse² */
  const double eps = m * (m + 1.0) * (DBL_EPSILON / 2); /* R's eigenvalues ≥ −eps */
  const double c = lj < lk ? (lk + eps) / (lj - eps) : 1.0;
  /* the decision ek < ej (1 − TRACK_MARGIN) as ej² against t */
  const double t = ek * ek / ((1.0 - TRACK_MARGIN) * (1.0 - TRACK_MARGIN));
  memcpy(x, h->z, sizeof *x * (size_t)m);
  for (int i = 0; i < m; i++) r[i] = (lk - lj) * x[i]; /* b − M β_k, to rounding */
  precondition(w, m, r, z);
  memcpy(p, z, sizeof *p * (size_t)m);
  double rho = cblas_ddot(m, r, 1, z, 1), rho0 = rho, rho_need = 0.0;
  int it = 0;
  for (;; it++) {
    if (rho <= rho_need || (it > 0 && it % TRACK_CHECK == 0)) {
      /* e(x) and the bound's first term, estimated with the single-precision
       * factor: the residual rho must reach for the decision to be certain */
      const double ex = scaled_validation(w, h, y2, u);
      precondition(w, m, u, h->tmp);
      const double gpg = cblas_ddot(m, u, 1, h->tmp, 1);
      const double room = TRACK_SAFETY * fabs(ex - t) - TRACK_CLOSE * ex;
      rho_need = room > 0.0 ? room * room / (c * c * gpg) : 0.0;
      if (rho <= rho_need) break;
    }
    if (!(rho > 0.0)) break;
    const int slow = it >= PCG_PROBE && !(rho < rho0 && rho_need > 0.0 &&
                                          it * log(rho_need / rho0) / log(rho / rho0) <= maxit);
    if (it == maxit || slow) {
      step->track_fallbacks++;
      step->track_iterations += it;
      return -1;
    }
    correlation_apply(w, h, lj, p, u, q);
    const double pq = cblas_ddot(m, p, 1, q, 1);
    if (!(pq > 0.0)) break;
    rho = pcg_advance(w, PCG_FIRST_HALF, m, rho / pq, rho, x, r, z, p, q);
  }
  step->track_iterations += it;
  /* the bound on the true residual, with the double factor */
  const double ex = scaled_validation(w, h, y2, u);
  memcpy(z, u, sizeof *z * (size_t)m);
  LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'U', m, 1, w->R, m, z, m);
  const double gp = cblas_ddot(m, u, 1, z, 1);
  correlation_apply(w, h, lj, x, u, q);
  for (int i = 0; i < m; i++) r[i] = h->b[i] - q[i];
  memcpy(z, r, sizeof *z * (size_t)m);
  LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'U', m, 1, w->R, m, z, m);
  const double rp = cblas_ddot(m, r, 1, z, 1);
  double trh = 0.0; /* tr H, H = the validation rows' Gram of the standardized columns */
  for (int i = 0; i < m; i++)
    if (h->sig[i] > 0.0) {
      const double vii = w->V[(size_t)i * m + i]; /* the first half: V is its validation Gram */
      trh += (vii - 2.0 * h->mu[i] * h->Sv[i] + (double)h->mv * h->mu[i] * h->mu[i]) /
             ((double)h->mv * h->sig[i] * h->sig[i]);
    }
  trh /= y2;
  /* e_j ∈ [ex − first − close, ex + first + second + close]: the
   * second-order term dᵀHd is ≥ 0 and enters the upper end only */
  const double first = c * sqrt(fmax(gp, 0.0) * fmax(rp, 0.0)),
               second = trh * c * c * fmax(rp, 0.0) / (lk - eps), close = TRACK_CLOSE * ex;
  int d = -1;
  if (!(rp >= 0.0) || !(gp >= 0.0) || !isfinite(first + second)) d = -1;
  else if (ex - first - close > t) d = 1;
  else if (ex + first + second + close <= t) d = 0;
  if (d < 0) step->track_fallbacks++;
  else step->track_decisions++;
  return d;
}

/* λ selection by tracking (discover.h "Scale"): the last selected λ = λ_k
 * solved by Cholesky and its grid neighbours λ_k±1 checked. λ_k is kept
 * when its validation error is below both neighbours' by TRACK_MARGIN,
 * λ_k−1 is above chol_safe's bound and every factorization succeeds; then
 * h->beta, the errors and the kept factor (keep_factor) are solve_chol's
 * at λ_k, and 1 is returned. Otherwise 0: the step selects by the
 * reduction (R to be rebuilt). A neighbour's comparison is decided by
 * conjugate gradients where they can tell (track_decide: the Cholesky
 * solve's decision, to rounding), else by its Cholesky solve. h->z keeps
 * β(λ_k) meanwhile. */
static int track_lambda(wb_discover *w, half *h, double lambda, double *etrain,
                        double *eval, wb_discover_step *step) {
  const int m = h->na, nl = w->opt.n_lambda;
  int k = 0;
  while (k < nl && w->lambdas[k] != lambda) k++;
  double t0 = tick();
  if (k == 0 || k == nl || !chol_safe(m, w->lambdas[k - 1]) || chol_at(w, h, lambda)) return 0;
  keep_factor(w, h, lambda);
  double ek, ej;
  half_errors(w, h, NULL, &ek); /* before the training error, which reuses Sv and Tv */
  memcpy(h->z, h->beta, sizeof *h->z * (size_t)m);
  tock(w, WB_DISCOVER_TRACK_CHOL, t0);
  t0 = tick();
  int factor_k = 1; /* w->R holds the factor at λ_k (track_decide) */
  for (int j = k - 1; j <= k + 1 && j < nl; j += 2) {
    int keep = factor_k ? track_decide(w, h, k, j, ek, step) : -1;
    if (keep < 0) {
      correlation_from_gram(w, h);
      factor_k = 0;
      const double t1 = tick();
      const int bad = chol_at(w, h, w->lambdas[j]);
      if (!bad) half_errors(w, h, NULL, &ej);
      tock(w, WB_DISCOVER_CHOL, t1);
      t0 += tick() - t1; /* the neighbour's Cholesky solve is timed as such */
      if (bad) {
        tock(w, WB_DISCOVER_TRACK_NEIGHBOURS, t0);
        return 0;
      }
      keep = ek < ej * (1.0 - TRACK_MARGIN);
    }
    if (!keep) {
      tock(w, WB_DISCOVER_TRACK_NEIGHBOURS, t0);
      return 0;
    }
  }
  tock(w, WB_DISCOVER_TRACK_NEIGHBOURS, t0);
  memcpy(h->beta, h->z, sizeof *h->beta * (size_t)m);
  half_errors(w, h, etrain, NULL);
  *eval = ek;
  return 1;
}

/* Whether a later half tries the first half's preconditioner: always
 * without the own factor; with it, while at most three times as many of
 * the step's halves fell back as converged -- a fallback costs about 5
 * iterations, a convergence saves part of an own-factor solve (full size:
 * 113 of 999 converged on the hawkmoth training records, 777 of 999 on
 * bench_discover's independent rows). */
static int first_half_worth(const wb_discover *w, const wb_discover_step *step) {
  return w->opt.own_pcg_iterations == 0 || step->pcg_fallbacks <= 3 * step->pcg_solves;
}

/* Whether a later half will start on the first half's preconditioner
 * (solve_later), at the first half's λ. */
static int later_tries_first(const wb_discover *w, int m, double lambda,
                             const wb_discover_step *step) {
  return pcg_ready(w, m, lambda, w->opt.pcg_max_iterations) && first_half_worth(w, step);
}

/* A later half of a step above eig_all_limit: at the first half's λ, by
 * conjugate gradients on the first half's preconditioner, else on its own
 * single-precision factor, else by Cholesky (R formed first where the
 * gather left it out, h->from_gram). */
static wb_status solve_later(wb_discover *w, half *h, double *lambda, double *etrain,
                             double *eval, wb_discover_step *step, wb_context *ctx) {
  const double t0 = tick();
  const int m = h->na;
  int ok = later_tries_first(w, m, *lambda, step) &&
           solve_pcg(w, h, PCG_FIRST_HALF, *lambda, &step->pcg_solves, &step->pcg_fallbacks,
                     &step->pcg_iterations);
  tock(w, WB_DISCOVER_PCG, t0);
  if (!ok && h->from_gram) correlation_from_gram(w, h);
  if (!ok) ok = solve_own(w, h, *lambda, step);
  if (!ok) return solve_chol(w, h, lambda, etrain, eval, ctx);
  half_errors(w, h, etrain, eval);
  return WB_OK;
}

/* The elimination and the ridges need the complete Gram pass. */
static wb_status check_ready(const wb_discover *w, wb_context *ctx) {
  if (!w) return wb_fail(ctx, WB_ERR_NULL, "discover: NULL object");
  if (w->build)
    return wb_fail(ctx, WB_ERR_DOMAIN, "discover: the Gram pass is not complete "
                                       "(wb_discover_next)");
  return w->ws_cols < w->n ? wb_fail(ctx, WB_ERR_NOMEM, "discover: out of memory (the "
                                                         "workspaces did not grow back)")
                           : WB_OK;
}

static wb_status check_cols(const wb_discover *w, int ncols, const int *cols,
                            const unsigned char *train, wb_context *ctx) {
  if (!w || !cols || !train) return wb_fail(ctx, WB_ERR_NULL, "discover ridge: NULL argument");
  if (check_ready(w, ctx) != WB_OK) return WB_ERR_DOMAIN;
  if (ncols < 1 || ncols > w->n) return wb_fail(ctx, WB_ERR_DOMAIN, "discover ridge: bad column count");
  for (int j = 0; j < ncols; j++)
    if (cols[j] < 0 || cols[j] >= w->n || (j && cols[j] <= cols[j - 1]))
      return wb_fail(ctx, WB_ERR_DOMAIN, "discover ridge: columns must be ascending and in range");
  int nt = 0;
  for (int g = 0; g < w->G; g++) nt += train[g] != 0;
  if (nt == 0 || nt == w->G)
    return wb_fail(ctx, WB_ERR_DOMAIN, "discover ridge: need training and validation groups");
  return WB_OK;
}

/* The ridge of a column subset on the training groups, λ selected on the
 * others: h holds the half's standardization and β. */
static wb_status ridge_select(const wb_discover *wc, int ncols, const int *cols,
                              const unsigned char *train, half *h, double *lam, double *et,
                              double *ev, wb_context *ctx) {
  wb_status st = check_cols(wc, ncols, cols, train, ctx);
  if (st != WB_OK) return st;
  wb_discover *w = (wb_discover *)wc; /* workspaces only */
  half_setup(w, h, ncols, cols, train, 0, 0);
  return select_tridiag(w, h, lam, et, ev, ctx);
}

static wb_status discover_ridge(const wb_discover *wc, int ncols, const int *cols,
                                const unsigned char *train, double *beta, double *lambda,
                                double *train_error, double *validation_error,
                                wb_context *ctx) {
  half h;
  double lam, et, ev;
  wb_status st = ridge_select(wc, ncols, cols, train, &h, &lam, &et, &ev, ctx);
  if (st != WB_OK) return st;
  if (beta) memcpy(beta, h.beta, sizeof *beta * (size_t)ncols);
  if (lambda) *lambda = lam;
  if (train_error) *train_error = et;
  if (validation_error) *validation_error = ev;
  return WB_OK;
}

/* Physical coefficients of a half's standardized β (discover.h
 * wb_discover_ridge_physical): z_j = (x_j − μ_j)/σ_j of the pre-scaled
 * x_j = (θ_j − m_j)/s_j, y − ȳ = μ_y + Σ β_j z_j. */
static void physical_coefficients(const wb_discover *w, const half *h, const int *cols,
                                  const double *beta, double *coef, double *intercept) {
  double c0 = w->ymean + h->muy;
  for (int j = 0; j < h->na; j++) {
    const int c = cols[j];
    const double bz = h->sig[j] > 0.0 ? beta[j] / h->sig[j] : 0.0;
    coef[j] = bz / w->scale[c];
    c0 -= bz * (h->mu[j] + w->mean[c] / w->scale[c]);
  }
  *intercept = c0;
}

static wb_status discover_ridge_physical(const wb_discover *wc, int ncols, const int *cols,
                                         const unsigned char *train, double *coef,
                                         double *intercept, double *lambda, wb_context *ctx) {
  if (!coef || !intercept) return wb_fail(ctx, WB_ERR_NULL, "discover ridge: NULL output");
  half h;
  double lam, et, ev;
  wb_status st = ridge_select(wc, ncols, cols, train, &h, &lam, &et, &ev, ctx);
  if (st != WB_OK) return st;
  physical_coefficients(wc, &h, cols, h.beta, coef, intercept);
  if (lambda) *lambda = lam;
  return WB_OK;
}

static wb_status discover_ridge_fixed(const wb_discover *wc, int ncols, const int *cols,
                                      const unsigned char *train, double lambda, double *beta,
                                      wb_context *ctx) {
  wb_status st = check_cols(wc, ncols, cols, train, ctx);
  if (st != WB_OK) return st;
  if (!(lambda > 0.0)) return wb_fail(ctx, WB_ERR_DOMAIN, "discover ridge: λ must be > 0");
  wb_discover *w = (wb_discover *)wc;
  half h;
  half_setup(w, &h, ncols, cols, train, 0, 0);
  const int m = ncols;
  for (int j = 0; j < m; j++) w->R[(size_t)j * m + j] += lambda;
  lapack_int info = LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'U', m, w->R, m);
  if (info != 0) return wb_fail(ctx, WB_ERR_NUMERIC, "discover ridge: not positive definite");
  memcpy(beta, h.b, sizeof *beta * (size_t)m);
  info = LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'U', m, 1, w->R, m, beta, m);
  return info == 0 ? WB_OK : wb_fail(ctx, WB_ERR_NUMERIC, "discover ridge: dpotrs failed");
}

/* ---- recursive elimination --------------------------------------------------------- */

void wb_discover_result_free(wb_discover_result *r) {
  if (!r) return;
  free(r->survivor);
  free(r->importance);
  free(r->history);
  free(r->eliminated_at);
  memset(r, 0, sizeof *r);
}

typedef struct rank_item {
  double imp;
  int col;
} rank_item;

static int cmp_rank_asc(const void *a, const void *b) {
  const rank_item *x = a, *y = b;
  if (x->imp < y->imp) return -1;
  if (x->imp > y->imp) return 1;
  return (x->col > y->col) - (x->col < y->col); /* ties: lower column first */
}

/* 1 when the step's later halves take their validation Gram as the
 * step's total (step_total) minus their training Gram: above
 * eig_all_limit, where only the error needs it, and half the groups are
 * then not gathered. */
static int validation_by_total(const wb_discover *w, int na) {
  return na > w->opt.eig_all_limit && w->opt.n_ave > 1;
}

/* V ← A + V: the Gram of all rows over the step's columns, from its first
 * half (the later halves' validation Gram is this minus their A). */
static void step_total(wb_discover *w, int na) {
  const size_t m = (size_t)na;
  for (size_t j = 0; j < m; j++) {
    double *restrict v = w->V + j * m;
    const double *restrict a = w->A + j * m;
    for (size_t i = 0; i <= j; i++) v[i] += a[i];
  }
}

/* Random half of the groups (Fisher-Yates with the run's generator). */
static void draw_half(uint64_t *s, int G, unsigned char *train) {
  int perm[MAX_GROUPS];
  for (int g = 0; g < G; g++) perm[g] = g;
  for (int i = G; i > 1; i--) {
    int j = (int)(splitmix(s) % (uint64_t)i), t = perm[i - 1];
    perm[i - 1] = perm[j];
    perm[j] = t;
  }
  for (int g = 0; g < G; g++) train[perm[g]] = g < G / 2;
}

/* One half's share of the importance index I_j (discover.h, the paper's
 * I_j = Σ_l |β_l,j| / ‖β_l‖₁): I_j += |β_j| / ‖β‖₁, or β_j / ‖β‖₁ with
 * signed importance. */
static void add_importance(const wb_discover *w, const double *beta, int na, double *imp) {
  double norm1 = 0.0;
  for (int j = 0; j < na; j++) norm1 += fabs(beta[j]);
  if (norm1 > 0.0)
    for (int j = 0; j < na; j++) imp[j] += (w->opt.magnitude ? fabs(beta[j]) : beta[j]) / norm1;
}

/* The halves of a step at or below eig_all_limit columns are independent
 * (each selects its own λ, select_tridiag): with OpenBLAS on one thread
 * they run on w->threads threads, each half entirely on one, with its own
 * workspaces, and are combined in their order afterwards, so the step is
 * the same to the bit (measured: the gathers are bounded by memory
 * traffic, the reductions by one core). */
typedef struct halves_job {
  const wb_discover *w;
  int na, lanes;
  const int *cols;
  const unsigned char *train; /* n_ave × G */
  double *beta, *lambda, *etrain, *eval; /* n_ave × na, n_ave each */
} halves_job;

typedef struct lane {
  const halves_job *job;
  wb_discover w;           /* w with this lane's workspaces and timers */
  wb_discover_step step;
  int first;
  wb_status st;
} lane;

static void *lane_run(void *arg) {
  lane *L = arg;
  const halves_job *j = L->job;
  const size_t m = (size_t)j->na;
  for (int l = L->first; l < L->w.opt.n_ave; l += j->lanes) {
    half h;
    half_setup(&L->w, &h, j->na, j->cols, j->train + (size_t)l * (size_t)L->w.G, 0, 0);
    j->etrain[l] = j->eval[l] = 0.0;
    L->st = select_tridiag(&L->w, &h, &j->lambda[l], &j->etrain[l], &j->eval[l], NULL);
    if (L->st != WB_OK) return NULL;
    memcpy(j->beta + (size_t)l * m, h.beta, sizeof *h.beta * m);
  }
  return NULL;
}

/* Doubles of one lane's workspaces for m columns (A, R, V, the half's
 * vectors, LAPACK's work, the gather's 2 n, runs and scols as doubles). */
static size_t lane_size(const wb_discover *w, size_t m) {
  return 3 * m * m + half_doubles(&w->opt) * m + (size_t)w->lwork + 2 * (size_t)w->n +
         (3 * m + 2) / 2 + 1;
}

/* Whether the step's halves run on threads (halves_concurrent). */
static int halves_on_threads(const wb_discover *w, int na) {
  return w->threads > 1 && w->opt.n_ave > 1 && na <= w->opt.eig_all_limit &&
         openblas_get_num_threads() == 1;
}

/* The step's halves on threads; WB_OK, or a failure (nothing of the step
 * kept: the caller runs it on one thread, which reports it). */
static wb_status halves_concurrent(wb_discover *w, uint64_t *rng, int na, const int *cols,
                                   double *kept, double *imp, wb_discover_step *step) {
  const int T = w->threads < MAX_LANES ? w->threads : MAX_LANES, nave = w->opt.n_ave, G = w->G;
  const size_t m = (size_t)na;
  if (na > w->lane_m) {
    /* sized once for the largest step that runs here */
    const size_t mw = (size_t)(w->n < w->opt.eig_all_limit ? w->n : w->opt.eig_all_limit);
    free(w->lane_buf);
    w->lane_m = 0;
    w->lane_buf = malloc(sizeof(double) * ((size_t)(T - 1) * lane_size(w, mw) +
                                           (size_t)nave * (mw + 3)) +
                         (size_t)nave * (size_t)G);
    if (!w->lane_buf) return WB_ERR_NOMEM;
    w->lane_m = (int)mw;
  }
  const size_t mw = (size_t)w->lane_m, per = lane_size(w, mw);
  double *res = w->lane_buf + (size_t)(T - 1) * per;
  halves_job job = {w, na, T, cols, (unsigned char *)(res + (size_t)nave * (mw + 3)),
                    res, res + (size_t)nave * mw, res + (size_t)nave * (mw + 1),
                    res + (size_t)nave * (mw + 2)};
  uint64_t r = *rng;
  for (int l = 0; l < nave; l++) draw_half(&r, G, (unsigned char *)job.train + (size_t)l * G);
  lane L[MAX_LANES];
  pthread_t tid[MAX_LANES];
  int started[MAX_LANES] = {0};
  for (int t = 0; t < T; t++) {
    L[t] = (lane){.job = &job, .w = *w, .first = t, .st = WB_OK};
    L[t].w.timing = &L[t].step;
    if (t > 0) {
      double *b = w->lane_buf + (size_t)(t - 1) * per;
      L[t].w.A = b;
      L[t].w.R = b + mw * mw;
      L[t].w.V = b + 2 * mw * mw;
      L[t].w.vec = b + 3 * mw * mw;
      L[t].w.work = L[t].w.vec + half_doubles(&w->opt) * mw;
      L[t].w.gsum = L[t].w.work + w->lwork;
      L[t].w.runs = (int *)(L[t].w.gsum + 2 * (size_t)w->n);
      L[t].w.scols = L[t].w.runs + 2 * mw + 1;
      started[t] = pthread_create(&tid[t], NULL, lane_run, &L[t]) == 0;
    }
  }
  lane_run(&L[0]);
  wb_status st = L[0].st;
  for (int t = 1; t < T; t++) {
    if (started[t]) pthread_join(tid[t], NULL);
    else lane_run(&L[t]); /* no thread: its halves here */
    if (L[t].st != WB_OK) st = L[t].st;
  }
  for (int t = 0; t < T; t++)
    for (int k = 0; k < WB_DISCOVER_PHASES; k++) step->seconds[k] += L[t].step.seconds[k];
  if (st != WB_OK) return st;
  /* importance_round's combination, in the halves' order */
  *rng = r;
  step->threads = T;
  memset(imp, 0, sizeof *imp * m);
  step->train_error = step->validation_error = 0.0;
  for (int l = 0; l < nave; l++) {
    if (l == 0) {
      half h0 = {.na = na};
      keep_reduction(w, &h0, job.lambda[0]); /* none at this column count */
      *kept = step->lambda = job.lambda[0];
    }
    add_importance(w, job.beta + (size_t)l * m, na, imp);
    step->train_error += job.etrain[l] / nave;
    step->validation_error += job.eval[l] / nave;
  }
  return WB_OK;
}

/* n_ave halves on cols: importance per column (imp, na values) and the
 * mean errors and first λ. *kept: the λ of the last selection; with
 * select 0 (above eig_all_limit only) the first half is solved at it by
 * Cholesky instead of selecting λ (lambda_every). */
static wb_status importance_round(wb_discover *w, uint64_t *rng, int na, const int *cols,
                                  int select, double *kept, double *imp,
                                  wb_discover_step *step, wb_context *ctx) {
  unsigned char train[MAX_GROUPS];
  if (halves_on_threads(w, na) && halves_concurrent(w, rng, na, cols, kept, imp, step) == WB_OK)
    return WB_OK;
  double lam0 = *kept;
  memset(imp, 0, sizeof *imp * (size_t)na);
  step->train_error = step->validation_error = 0.0;
  for (int l = 0; l < w->opt.n_ave; l++) {
    draw_half(rng, w->G, train);
    const int above = na > w->opt.eig_all_limit, chol = l == 0 && !select && above,
              track = l == 0 && select && above && w->opt.lambda_track;
    half h;
    half_setup(w, &h, na, cols, train, l > 0 && validation_by_total(w, na),
               l > 0 && above && later_tries_first(w, na, lam0, step));
    double lam = lam0, et = 0.0, ev = 0.0;
    wb_status st = WB_OK;
    const int tracked = track && track_lambda(w, &h, lam, &et, &ev, step);
    if (track) step->lambda_tracked = tracked ? 1 : -1;
    if (chol) {
      st = solve_chol(w, &h, &lam, &et, &ev, ctx);
    } else if (!tracked && (l == 0 || !above)) {
      if (track) correlation_from_gram(w, &h); /* R, which the factorizations overwrote */
      st = select_tridiag(w, &h, &lam, &et, &ev, ctx);
    } else if (!tracked) {
      st = solve_later(w, &h, &lam, &et, &ev, step, ctx);
    }
    if (st != WB_OK) return st;
    if (l == 0) {
      if (chol) {
        keep_factor(w, &h, lam);
      } else {
        if (!tracked) keep_reduction(w, &h, lam); /* tracking has kept its factor */
        *kept = lam;
      }
      lam0 = lam;
      step->lambda = lam;
      const double t0 = tick();
      if (validation_by_total(w, na)) step_total(w, na);
      tock(w, WB_DISCOVER_TOTAL, t0);
    }
    add_importance(w, h.beta, na, imp);
    step->train_error += et / w->opt.n_ave;
    step->validation_error += ev / w->opt.n_ave;
  }
  return WB_OK;
}

static wb_status discover_run(wb_discover *w, uint64_t seed, wb_discover_result *out,
                              wb_context *ctx) {
  if (!w || !out) return wb_fail(ctx, WB_ERR_NULL, "discover run: NULL argument");
  memset(out, 0, sizeof *out);
  const int nc = w->nc, ncand = w->n - nc;
  int keep = w->opt.keep < ncand ? w->opt.keep : ncand;
  int *cols = malloc(sizeof *cols * (size_t)w->n);
  double *imp = malloc(sizeof *imp * (size_t)w->n);
  rank_item *items = malloc(sizeof *items * (size_t)w->n);
  int cap = 16;
  for (int n = ncand; n > keep; n -= wb_discover_elim_count(n)) cap++;
  out->history = malloc(sizeof *out->history * (size_t)cap);
  out->eliminated_at = calloc((size_t)ncand, sizeof *out->eliminated_at);
  out->survivor = malloc(sizeof *out->survivor * (size_t)keep);
  out->importance = malloc(sizeof *out->importance * (size_t)keep);
  if (!cols || !imp || !items || !out->history || !out->eliminated_at || !out->survivor ||
      !out->importance) {
    free(cols);
    free(imp);
    free(items);
    wb_discover_result_free(out);
    return wb_fail(ctx, WB_ERR_NOMEM, "discover run: out of memory");
  }
  uint64_t rng = seed ^ 0x6a09e667f3bcc908ULL;
  for (int j = 0; j < w->n; j++) cols[j] = j;
  int na = w->n, remaining = ncand;
  double kept = w->lambdas[0];
  wb_status st = WB_OK;
  for (int since = 0;; since = (since + 1) % w->opt.lambda_every) {
    wb_discover_step step = {.remaining = remaining};
    if (w->blas_orig > 0) {
      int want = na <= BLAS_SMALL_COLUMNS ? 1 : w->blas_orig;
      if (openblas_get_num_threads() != want) openblas_set_num_threads(want);
    }
    compact_store(w, na, cols);
    step.store_columns = w->sn;
    step.threads = 1;
    w->timing = &step;
    st = importance_round(w, &rng, na, cols, since == 0, &kept, imp, &step, ctx);
    w->timing = NULL;
    if (st != WB_OK) break;
    out->history[out->steps++] = step;
    if (w->opt.progress) {
      fprintf(w->opt.progress,
              "\rdiscover: seed %llu, %5d candidates, train %.4f, validation %.4f, "
              "lambda %.1e   ",
              (unsigned long long)seed, remaining, step.train_error, step.validation_error,
              step.lambda);
      fflush(w->opt.progress);
    }
    int k = 0;
    for (int j = nc; j < na; j++) items[k++] = (rank_item){imp[j], cols[j]};
    if (remaining <= keep) {
      /* final ranking: importance descending */
      qsort(items, (size_t)k, sizeof *items, cmp_rank_asc);
      for (int r = 0; r < k; r++) {
        out->survivor[r] = items[k - 1 - r].col - nc;
        out->importance[r] = items[k - 1 - r].imp;
      }
      out->count = k;
      break;
    }
    int ne = wb_discover_elim_count(remaining);
    if (ne > remaining - keep) ne = remaining - keep;
    qsort(items, (size_t)k, sizeof *items, cmp_rank_asc);
    for (int r = 0; r < ne; r++) {
      out->eliminated_at[items[r].col - nc] = remaining;
      items[r].col = -1;
    }
    /* surviving columns, ascending */
    int m = nc;
    for (int j = nc; j < na; j++) {
      if (out->eliminated_at[cols[j] - nc] != remaining) cols[m++] = cols[j];
    }
    na = m;
    remaining -= ne;
  }
  if (w->opt.progress) fprintf(w->opt.progress, "\n");
  release_store(w);
  if (w->ws_cols < w->n && !fit_workspaces(w, w->n) && st == WB_OK)
    st = wb_fail(ctx, WB_ERR_NOMEM, "discover run: out of memory (workspaces)");
  free(cols);
  free(imp);
  free(items);
  if (st != WB_OK) wb_discover_result_free(out);
  return st;
}

/* Public entry points: the OpenBLAS thread setting around each call. */
wb_discover *wb_discover_create(const wb_candidates *c, const wb_discover_data *d,
                                const wb_discover_options *o, wb_context *ctx) {
  wb_discover_options def;
  if (!o) {
    wb_discover_options_default(&def);
    o = &def;
  }
  int prev = c && d ? blas_enter(o, d->nc + wb_candidates_count(c)) : 0;
  wb_discover *w = discover_create(c, d, o, ctx);
  blas_leave(prev);
  return w;
}

wb_discover *wb_discover_begin(const wb_candidates *c, const wb_discover_data *d,
                               const wb_discover_options *o, wb_context *ctx) {
  return discover_begin(c, d, o, ctx);
}

wb_status wb_discover_next(wb_discover *w, double **values, size_t *count,
                           wb_discover_combine *how, wb_context *ctx) {
  if (!w || !values || !count || !how)
    return wb_fail(ctx, WB_ERR_NULL, "discover next: NULL argument");
  if (!w->build) {
    *values = NULL;
    *count = 0;
    return wb_fail(ctx, WB_ERR_DOMAIN, "discover next: the Gram pass is complete");
  }
  int prev = blas_enter(&w->opt, w->n);
  wb_status st = discover_next(w, values, count, how, ctx);
  blas_leave(prev);
  return st;
}

wb_status wb_discover_run(wb_discover *w, uint64_t seed, wb_discover_result *out,
                          wb_context *ctx) {
  if (w && w->build) return check_ready(w, ctx);
  /* automatic: the count follows the shrinking column set (discover_run) */
  if (w) w->blas_orig = w->opt.blas_threads < 0 ? openblas_get_num_threads() : 0;
  if (w) w->threads = w->opt.threads > 0    ? w->opt.threads
                      : w->blas_orig > 0    ? w->blas_orig
                      : w->opt.blas_threads ? w->opt.blas_threads
                                            : openblas_get_num_threads();
  int prev = w && w->opt.blas_threads > 0 ? blas_enter(&w->opt, w->n) : 0;
  wb_status st = discover_run(w, seed, out, ctx);
  blas_leave(prev);
  if (w && w->blas_orig > 0 && openblas_get_num_threads() != w->blas_orig)
    openblas_set_num_threads(w->blas_orig);
  return st;
}

wb_status wb_discover_ridge(const wb_discover *w, int ncols, const int *cols,
                            const unsigned char *train, double *beta, double *lambda,
                            double *train_error, double *validation_error, wb_context *ctx) {
  int prev = w ? blas_enter(&w->opt, ncols) : 0;
  wb_status st =
      discover_ridge(w, ncols, cols, train, beta, lambda, train_error, validation_error, ctx);
  blas_leave(prev);
  return st;
}

wb_status wb_discover_ridge_physical(const wb_discover *w, int ncols, const int *cols,
                                     const unsigned char *train, double *coef, double *intercept,
                                     double *lambda, wb_context *ctx) {
  int prev = w ? blas_enter(&w->opt, ncols) : 0;
  wb_status st = discover_ridge_physical(w, ncols, cols, train, coef, intercept, lambda, ctx);
  blas_leave(prev);
  return st;
}

wb_status wb_discover_ridge_fixed(const wb_discover *w, int ncols, const int *cols,
                                  const unsigned char *train, double lambda, double *beta,
                                  wb_context *ctx) {
  int prev = w ? blas_enter(&w->opt, ncols) : 0;
  wb_status st = discover_ridge_fixed(w, ncols, cols, train, lambda, beta, ctx);
  blas_leave(prev);
  return st;
}

/* ---- extra-term export --------------------------------------------------------------- */

wb_status wb_extra_terms_write(FILE *out, const wb_candidates *c, int n, const int *cand,
                               const double point[3], wb_context *ctx) {
  if (!out || !c || (!cand && n > 0) || !point)
    return wb_fail(ctx, WB_ERR_NULL, "extra terms: NULL argument");
  fprintf(out,
          "\n; candidate functions chosen by `wingbeat discover` (wingbeat/discover.h):\n"
          "; value and state derivative of each are wb_candidates_value at `point`\n"
          "[extra_terms]\n"
          "point = %.17g,%.17g,%.17g\n"
          "state = omega_w,psi_w,v_b,a_b\n",
          point[0], point[1], point[2]);
  for (int i = 0; i < n; i++) {
    const char *name = wb_candidates_name(c, cand[i]);
    if (!name) return wb_fail(ctx, WB_ERR_DOMAIN, "extra terms: bad candidate index %d", cand[i]);
    fprintf(out, "e%ld = %s\n", wb_candidates_id(c, cand[i]), name);
  }
  return ferror(out) ? wb_fail(ctx, WB_ERR_IO, "extra terms: write failed") : WB_OK;
}

wb_status wb_extra_terms_read(const char *path, const wb_candidates *c, int max, int *cand,
                              int *n, double point[3], wb_context *ctx) {
  if (!path || !c || !cand || !n || !point)
    return wb_fail(ctx, WB_ERR_NULL, "extra terms: NULL argument");
  wb_ini *ini = NULL;
  wb_status st = wb_ini_open(path, &ini, ctx);
  if (st != WB_OK) return st;
  if (!wb_ini_has_section(ini, "extra_terms"))
    st = wb_fail(ctx, WB_ERR_MISSING_KEY, "%s: no [extra_terms] section", path);
  else
    st = wb_extra_terms_parse(ini, c, max, cand, n, point, ctx);
  wb_ini_free(ini);
  return st;
}
