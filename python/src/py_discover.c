/* wingbeat.discover over discover.h: candidate terms ranked by recursive
 * elimination on flight records as `wingbeat discover` ranks them (seeds
 * 1..N, stability = the fraction of seeds keeping a survivor), and the
 * ridge model of the conventional terms plus the top survivors, whose
 * coefficients print as the discovered equation. */
#include "wingbeat_py.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "wingbeat/candidates.h"
#include "wingbeat/discover.h"
#include "wingbeat/record.h"

enum { MODEL_TERMS = 24 }; /* survivors in the printed model (the paper's 24) */

typedef struct {
  wb_insect *insect;
  wb_model *model;
  wb_qsm *q;
  wb_candidates *all, *spread;
  wb_discover_data *data;
  wb_discover *w;
  wb_discover_result *res;
  int seeds;
  int *kept, *cols;
  double *beta;      /* the ridge's coefficients of the standardized columns */
  double *coef;      /* the same in physical units (N per unit of the function) */
  double intercept;  /* N: absorbs the columns' means */
  double lambda, train_error, validation_error;
  int ncols;
} discover_run;

static void discover_run_free(discover_run *r) {
  for (int s = 0; r->res && s < r->seeds; s++) wb_discover_result_free(&r->res[s]);
  free(r->res);
  free(r->kept);
  free(r->cols);
  free(r->beta);
  free(r->coef);
  wb_discover_destroy(r->w);
  wb_discover_data_destroy(r->data);
  wb_candidates_destroy(r->spread);
  wb_candidates_destroy(r->all);
  wb_qsm_destroy(r->q);
  wb_model_destroy(r->model);
  wb_insect_destroy(r->insect);
}

static int ascending(const void *a, const void *b) {
  return (*(const int *)a > *(const int *)b) - (*(const int *)a < *(const int *)b);
}

static const wb_candidates *candidates(const discover_run *r) {
  return r->spread ? r->spread : r->all;
}

static wb_status run(discover_run *r, const wb_record *const *recs, int n, const char *insect,
                     const char *model, const char *coefficients, int keep, int max_candidates,
                     double max_r, wb_context *ctx) {
  char path[1024];
  wb_status st = WB_OK;
  if (!insect) {
    st = wb_record_meta_path(recs[0], WB_META_INSECT, path, sizeof path, ctx);
    insect = path;
  }
  if (st == WB_OK) st = wb_insect_read(insect, &r->insect, ctx);
  double rho = NAN, nu = NAN;
  if (st == WB_OK) st = wb_record_meta_double(recs[0], WB_META_RHO, 0, &rho, ctx);
  if (st == WB_OK) st = wb_record_meta_double(recs[0], WB_META_NU, 0, &nu, ctx);
  if (st == WB_OK && isnan(rho)) rho = r->insect->density;
  if (st == WB_OK && isnan(nu)) nu = r->insect->viscosity;
  if (st == WB_OK) st = wb_model_read(model, &r->model, ctx);
  if (st == WB_OK) st = wb_model_read_coefficients(r->model, coefficients, ctx);
  int max_steps = 4096;
  for (int i = 0; i < n; i++)
    if (wb_record_rows(recs[i]) > (size_t)max_steps) max_steps = (int)wb_record_rows(recs[i]);
  if (st == WB_OK && !(r->q = wb_qsm_create(r->model, r->insect->wing, rho, nu, max_steps, ctx)))
    st = wb_context_status(ctx) ? wb_context_status(ctx) : WB_ERR_NOMEM;
  if (st == WB_OK && !(r->all = wb_candidates_create(WB_CAND_DEFAULT, ctx))) st = WB_ERR_NOMEM;
  if (st == WB_OK && max_candidates > 0 && max_candidates < wb_candidates_count(r->all) &&
      !(r->spread = wb_candidates_spread(r->all, max_candidates, ctx)))
    st = wb_context_status(ctx);
  if (st == WB_OK &&
      !(r->data = wb_discover_data_create(r->model, wb_qsm_points(r->q)->tc, ctx)))
    st = WB_ERR_NOMEM;
  for (int i = 0, block = 0; st == WB_OK && i < n; i++) {
    st = wb_discover_data_add_record(r->data, r->q, recs[i], WB_RIGHT, block, ctx);
    block += wb_record_wingbeat_count(recs[i]);
  }
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.keep = keep;
  /* OpenBLAS at the measured best thread count for the call, as `wingbeat
   * discover` runs (discover.h: process-wide while the call runs) */
  o.blas_threads = -1;
  if (st == WB_OK && !(r->w = wb_discover_create(candidates(r), r->data, &o, ctx)))
    st = wb_context_status(ctx) ? wb_context_status(ctx) : WB_ERR_NOMEM;
  const int ncand = st == WB_OK ? wb_candidates_count(candidates(r)) : 0;
  if (st == WB_OK) {
    r->res = calloc((size_t)r->seeds, sizeof *r->res);
    r->kept = calloc((size_t)ncand, sizeof *r->kept);
    if (!r->res || !r->kept) st = WB_ERR_NOMEM;
  }
  for (int s = 0; st == WB_OK && s < r->seeds; s++) {
    st = wb_discover_run(r->w, (uint64_t)s + 1, &r->res[s], ctx);
    for (int i = 0; st == WB_OK && i < r->res[s].count; i++) r->kept[r->res[s].survivor[i]]++;
  }
  if (st != WB_OK) return st;
  /* the model: conventional columns and seed 1's top survivors without
   * twins (|r| >= max_r with a better-ranked one kept: wb_discover_screen,
   * as `wingbeat discover --export-max-correlation`), trained on the first
   * half of the row groups, λ chosen on the other half */
  const int nc = wb_discover_data_conv_count(r->data), m = r->res[0].count;
  r->cols = malloc(sizeof *r->cols * (size_t)(nc + m));
  r->beta = malloc(sizeof *r->beta * (size_t)(nc + m));
  r->coef = malloc(sizeof *r->coef * (size_t)(nc + m));
  int *by = malloc(sizeof *by * (size_t)(m + 1));
  if (!r->cols || !r->beta || !r->coef || !by) {
    free(by);
    return WB_ERR_NOMEM;
  }
  for (int i = 0; i < m; i++) r->cols[nc + i] = nc + r->res[0].survivor[i];
  st = wb_discover_screen(r->w, m, r->cols + nc, max_r, by, NULL, NULL, ctx);
  int top = 0;
  for (int i = 0; st == WB_OK && i < m && top < MODEL_TERMS; i++)
    if (by[i] < 0) r->cols[nc + top++] = nc + r->res[0].survivor[i];
  free(by);
  if (st != WB_OK) return st;
  r->ncols = nc + top;
  for (int j = 0; j < nc; j++) r->cols[j] = j;
  qsort(r->cols + nc, (size_t)top, sizeof *r->cols, ascending); /* as the ridge wants */
  unsigned char train[256];
  for (int g = 0; g < o.groups && g < 256; g++) train[g] = g < o.groups / 2;
  wb_status st2 = wb_discover_ridge(r->w, r->ncols, r->cols, train, r->beta, &r->lambda,
                                    &r->train_error, &r->validation_error, ctx);
  if (st2 != WB_OK) return st2;
  /* the equation in physical units, as `wingbeat discover` prints it */
  return wb_discover_ridge_physical(r->w, r->ncols, r->cols, train, r->coef, &r->intercept,
                                    NULL, ctx);
}

static PyObject *result(const discover_run *r) {
  const wb_candidates *C = candidates(r);
  const wb_discover_result *first = &r->res[0];
  PyObject *ranked = PyList_New(first->count);
  for (int i = 0; ranked && i < first->count; i++) {
    int j = first->survivor[i];
    PyList_SET_ITEM(ranked, i,
                    Py_BuildValue("{sislsssdsd}", "rank", i + 1, "id", wb_candidates_id(C, j),
                                  "name", wb_candidates_name(C, j), "importance",
                                  first->importance[i], "stability",
                                  (double)r->kept[j] / r->seeds));
  }
  const int nc = wb_discover_data_conv_count(r->data);
  PyObject *terms = PyList_New(r->ncols);
  for (int k = 0; terms && k < r->ncols; k++) {
    int c = r->cols[k];
    const char *name = c < nc ? wb_discover_data_conv_name(r->data, c)
                              : wb_candidates_name(C, c - nc);
    PyList_SET_ITEM(terms, k, Py_BuildValue("(sdOd)", name, r->coef[k],
                                            c < nc ? Py_True : Py_False, r->beta[k]));
  }
  const double *p = wb_discover_data_point(r->data);
  return Py_BuildValue("{sNsNsdsdsdsdslsisis(ddd)}", "ranked", ranked, "model", terms,
                       "intercept", r->intercept, "lambda", r->lambda, "training_nrmse", r->train_error, "validation_nrmse",
                       r->validation_error, "rows", wb_discover_data_rows(r->data), "candidates",
                       wb_candidates_count(C), "seeds", r->seeds, "point", p[0], p[1], p[2]);
}

/* _discover(records, model, coefficients, insect or None, keep, seeds,
 *           max_candidates, max_correlation) -> dict */
PyObject *wb_py_discover(PyObject *mod, PyObject *args, PyObject *kw) {
  (void)mod;
  (void)kw;
  PyObject *records;
  const char *model, *coefficients, *insect;
  int keep, seeds, max_candidates;
  double max_r;
  if (!PyArg_ParseTuple(args, "Ossziiid", &records, &model, &coefficients, &insect, &keep,
                        &seeds, &max_candidates, &max_r))
    return NULL;
  if (!(max_r > 0.0 && max_r <= 1.0))
    return wb_py_raise_msg(WB_ERR_DOMAIN, "max_correlation %g is not in (0, 1]", max_r);
  if (keep < 1 || seeds < 1 || seeds > 1000)
    return wb_py_raise_msg(WB_ERR_DOMAIN, "keep >= 1 and 1 <= seeds <= 1000 (got %d, %d)", keep,
                           seeds);
  PyObject *seq = PySequence_Fast(records, "discover: a list of wingbeat.Record");
  if (!seq) return NULL;
  const int n = (int)PySequence_Fast_GET_SIZE(seq);
  if (n < 1) {
    Py_DECREF(seq);
    return wb_py_raise_msg(WB_ERR_DOMAIN, "discover: no records");
  }
  const wb_record **recs = PyMem_Calloc((size_t)n, sizeof *recs);
  for (int i = 0; recs && i < n; i++)
    if (!(recs[i] = wb_py_record_of(PySequence_Fast_GET_ITEM(seq, i)))) {
      PyMem_Free(recs);
      Py_DECREF(seq);
      return NULL;
    }
  discover_run r;
  memset(&r, 0, sizeof r);
  r.seeds = seeds;
  wb_context *ctx = wb_context_create(0);
  wb_status st = recs && ctx ? WB_OK : WB_ERR_NOMEM;
  if (st == WB_OK) {
    Py_BEGIN_ALLOW_THREADS st =
        run(&r, recs, n, insect, model, coefficients, keep, max_candidates, max_r, ctx);
    Py_END_ALLOW_THREADS
  }
  PyObject *out = st == WB_OK ? result(&r) : wb_py_raise(st, ctx);
  discover_run_free(&r);
  wb_context_destroy(ctx);
  PyMem_Free(recs);
  Py_DECREF(seq);
  return out;
}
