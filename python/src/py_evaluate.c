/* wingbeat.evaluate and its batch form over wb_qsm_eval and
 * wb_qsm_eval_derivatives (qsm.h).
 *
 * The per-step outputs of one evaluation are copied once, into one block of
 * doubles owned by a NumPy array; the Python side hands out views of it
 * (t, Fz, force_global, ...), so no output is copied twice and the block
 * lives as long as any view. The evaluator's own buffers cannot be shared:
 * they are rewritten by the next evaluation of the cached evaluator.
 * Block layout for S steps and T model terms, wings right then left:
 *   t[S] | Fz[2][S] | F_global[2][S][3] | M_hinge[2][S][3] | power[2][S]
 *   | inertial_power[2][S] | term[2][S][T] (when terms are asked for) */
#include "wingbeat_py.h"

#include <limits.h>

#include <string.h>

static PyObject *figure_key[WB_QSM_FIGURE_COUNT];

static int figure_keys_ready(void) {
  for (int f = 0; f < WB_QSM_FIGURE_COUNT; f++)
    if (!figure_key[f] &&
        !(figure_key[f] = PyUnicode_InternFromString(wb_qsm_figure_name((wb_qsm_figure)f))))
      return -1;
  return 0;
}

static PyObject *summary_dict(const wb_qsm_summary *s) {
  if (figure_keys_ready() < 0) return NULL;
  PyObject *d = PyDict_New();
  for (int f = 0; d && f < WB_QSM_FIGURE_COUNT; f++) {
    PyObject *v = PyFloat_FromDouble(wb_qsm_summary_figure(s, (wb_qsm_figure)f));
    if (!v || PyDict_SetItem(d, figure_key[f], v) < 0) Py_CLEAR(d);
    Py_XDECREF(v);
  }
  return d;
}

static void copy_wing(double *dst, const double *src, size_t n) {
  memcpy(dst, src, n * sizeof(double));
}

/* Copies both wings' outputs into the block (layout above). */
static void fill_block(double *b, const wb_qsm *q, int steps, int nterms) {
  const size_t S = (size_t)steps;
  const wb_qsm_wing_output *o[2] = {wb_qsm_output(q, WB_RIGHT), wb_qsm_output(q, WB_LEFT)};
  copy_wing(b, o[0]->t, S);
  b += S;
  for (int w = 0; w < 2; w++, b += S) copy_wing(b, o[w]->Fz, S);
  for (int w = 0; w < 2; w++, b += 3 * S) copy_wing(b, o[w]->F_global, 3 * S);
  for (int w = 0; w < 2; w++, b += 3 * S) copy_wing(b, o[w]->M_hinge, 3 * S);
  for (int w = 0; w < 2; w++, b += S) copy_wing(b, o[w]->power, S);
  for (int w = 0; w < 2; w++, b += S) copy_wing(b, o[w]->inertial_power, S);
  for (int w = 0; nterms > 0 && w < 2; w++, b += S * (size_t)nterms)
    copy_wing(b, o[w]->term, S * (size_t)nterms);
}

typedef struct {
  wb_py_insect *insect;
  wb_kinematics *k; /* a copy, so that the caller may change theirs meanwhile */
  const char *model, *coefficients;
  int steps, mode;
} eval_request;

/* Parses (insect, kinematics, model, coefficients, steps, mode) into r;
 * the rest of args into `rest` (format tail). */
static int parse_request(eval_request *r, PyObject *args, const char *rest_format, void *a,
                         void *b) {
  PyObject *ins, *kin;
  char format[32];
  snprintf(format, sizeof format, "O!O!ssii%s", rest_format);
  if (!PyArg_ParseTuple(args, format, &wb_py_insect_type, &ins, &wb_py_kinematics_type, &kin,
                        &r->model, &r->coefficients, &r->steps, &r->mode, a, b))
    return -1;
  r->insect = (wb_py_insect *)ins;
  if (!r->insect->ins || !((wb_py_kinematics *)kin)->k) {
    wb_py_raise_msg(WB_ERR_NULL, "evaluate: insect or kinematics not initialized");
    return -1;
  }
  if (r->steps < 1 || r->steps > WB_QSM_MAX_STEPS) {
    wb_py_raise_msg(WB_ERR_DOMAIN, "steps = %d: must be between 1 and %d", r->steps,
                    WB_QSM_MAX_STEPS);
    return -1;
  }
  if (r->mode != WB_QSM_REPRESENTATIVE && r->mode != WB_QSM_BLADE_ELEMENT) {
    wb_py_raise_msg(WB_ERR_DOMAIN, "mode = %d: not a wb_qsm_mode", r->mode);
    return -1;
  }
  r->k = wb_kinematics_copy(((wb_py_kinematics *)kin)->k);
  if (!r->k) {
    PyErr_NoMemory();
    return -1;
  }
  return 0;
}

/* _evaluate(insect, kinematics, model, coefficients, steps, mode, terms,
 *           params) -> (block, summary, d_summary, term_names, term_index)
 * params: None, or a sequence of parameter names for d_summary
 * (WB_QSM_FIGURE_COUNT × len(params) array). */
PyObject *wb_py_evaluate(PyObject *mod, PyObject *args, PyObject *kw) {
  (void)mod;
  (void)kw;
  eval_request r;
  int terms = 0;
  PyObject *names = Py_None;
  if (parse_request(&r, args, "pO", &terms, &names) < 0) return NULL;
  int nparams = 0, *params = NULL;
  PyObject *dsum = NULL, *result = NULL;
  if (names != Py_None) {
    if (!(params = wb_py_param_indices(r.k, names, &nparams))) goto done;
    npy_intp dims[2] = {WB_QSM_FIGURE_COUNT, nparams};
    if (!(dsum = PyArray_SimpleNew(2, dims, NPY_DOUBLE))) goto done;
  }
  double *dsum_data = dsum ? PyArray_DATA((PyArrayObject *)dsum) : NULL;
  wb_py_insect *ins = r.insect;
  wb_py_evaluator *e = NULL;
  wb_qsm_summary summary;
  wb_status st = WB_OK;
  Py_BEGIN_ALLOW_THREADS PyThread_acquire_lock(ins->lock, WAIT_LOCK);
  wb_context_clear(ins->ctx);
  e = wb_py_insect_evaluator(ins, r.model, r.coefficients, (wb_qsm_mode)r.mode, r.steps, &st);
  if (e && params)
    st = wb_qsm_eval_derivatives(e->q, r.k, ins->ins->hinge, 0.0, r.steps, params, nparams,
                                 &summary, dsum_data, ins->ctx);
  else if (e)
    st = wb_qsm_eval(e->q, r.k, ins->ins->hinge, 0.0, r.steps, &summary, ins->ctx);
  Py_END_ALLOW_THREADS
  if (st != WB_OK) {
    wb_py_raise(st, ins->ctx);
    PyThread_release_lock(ins->lock);
    goto done;
  }
  const int nterms = terms ? wb_model_term_count(wb_qsm_model_const(e->q)) : 0;
  const npy_intp size = (npy_intp)r.steps * (1 + 2 * (1 + 3 + 3 + 1 + 1 + nterms));
  PyObject *block = PyArray_SimpleNew(1, &size, NPY_DOUBLE);
  PyObject *sum = block ? summary_dict(&summary) : NULL;
  PyObject *tnames = sum && terms ? wb_py_evaluator_terms(e) : Py_None;
  if (block && sum && tnames) {
    fill_block(PyArray_DATA((PyArrayObject *)block), e->q, r.steps, nterms);
    PyObject *tindex = PyTuple_New(terms ? PyTuple_GET_SIZE(tnames) : 0);
    for (Py_ssize_t j = 0; tindex && j < PyTuple_GET_SIZE(tindex); j++)
      PyTuple_SET_ITEM(tindex, j, PyLong_FromLong(e->term_index[j]));
    if (tindex)
      result = Py_BuildValue("(NNOOOii)", block, sum, dsum ? dsum : Py_None, tnames, tindex,
                             nterms, r.steps);
    Py_XDECREF(tindex);
    block = sum = NULL;
  }
  Py_XDECREF(block);
  Py_XDECREF(sum);
  PyThread_release_lock(ins->lock);
done:
  Py_XDECREF(dsum);
  PyMem_Free(params);
  wb_kinematics_destroy(r.k);
  return result;
}

/* _evaluate_batch(insect, kinematics, model, coefficients, steps, mode,
 *                 names, X) -> summaries (rows × WB_QSM_FIGURE_COUNT)
 * Row i evaluates the kinematics with the named parameters set to X[i]:
 * one evaluator, one wb_qsm_eval_batch call (its SIMD lanes) and one GIL
 * release for all rows. */
PyObject *wb_py_evaluate_batch(PyObject *mod, PyObject *args, PyObject *kw) {
  (void)mod;
  (void)kw;
  eval_request r;
  PyObject *names, *x_obj;
  if (parse_request(&r, args, "OO", &names, &x_obj) < 0) return NULL;
  int nnames = 0, *params = NULL;
  PyArrayObject *X = NULL;
  PyObject *out = NULL;
  double *p = NULL;
  wb_qsm_summary *s = NULL;
  if (!(params = wb_py_param_indices(r.k, names, &nnames))) goto done;
  X = (PyArrayObject *)PyArray_FROMANY(x_obj, NPY_DOUBLE, 2, 2, NPY_ARRAY_IN_ARRAY);
  if (!X) goto done;
  if (PyArray_DIM(X, 1) != nnames) {
    wb_py_raise_msg(WB_ERR_SIZE, "evaluate_batch: %d parameter names but %zd columns", nnames,
                    (Py_ssize_t)PyArray_DIM(X, 1));
    goto done;
  }
  const npy_intp rows = PyArray_DIM(X, 0);
  npy_intp dims[2] = {rows, WB_QSM_FIGURE_COUNT};
  if (!(out = PyArray_SimpleNew(2, dims, NPY_DOUBLE))) goto done;
  const int np = wb_kinematics_param_count(r.k);
  const size_t nrows = rows > 0 ? (size_t)rows : 1;
  if (rows > INT_MAX || !(p = PyMem_Malloc(sizeof(double) * (size_t)np * nrows)) ||
      !(s = PyMem_Malloc(sizeof *s * nrows))) {
    PyErr_NoMemory();
    goto done;
  }
  /* row i: the kinematics' parameters, the named ones from X[i] */
  wb_kinematics_get_params(r.k, p);
  const double *x = PyArray_DATA(X);
  for (npy_intp i = 0; i < rows; i++) {
    double *pi = p + (size_t)i * (size_t)np;
    if (i > 0) memcpy(pi, p, sizeof(double) * (size_t)np);
    for (int j = 0; j < nnames; j++) pi[params[j]] = x[i * nnames + j];
  }
  double *res = PyArray_DATA((PyArrayObject *)out);
  wb_py_insect *ins = r.insect;
  wb_status st = WB_OK;
  wb_py_evaluator *e = NULL;
  Py_BEGIN_ALLOW_THREADS PyThread_acquire_lock(ins->lock, WAIT_LOCK);
  wb_context_clear(ins->ctx);
  e = wb_py_insect_evaluator(ins, r.model, r.coefficients, (wb_qsm_mode)r.mode, r.steps, &st);
  if (e && st == WB_OK)
    st = wb_qsm_eval_batch(e->q, r.k, p, (int)rows, ins->ins->hinge, 0.0, r.steps, s, ins->ctx);
  for (npy_intp i = 0; st == WB_OK && i < rows; i++)
    for (int f = 0; f < WB_QSM_FIGURE_COUNT; f++)
      res[i * WB_QSM_FIGURE_COUNT + f] = wb_qsm_summary_figure(&s[i], (wb_qsm_figure)f);
  Py_END_ALLOW_THREADS
  if (st != WB_OK) {
    if (e)
      wb_py_raise_msg(st, "evaluate_batch: %s", *wb_context_message(ins->ctx)
                                                    ? wb_context_message(ins->ctx)
                                                    : wb_strerror(st));
    else
      wb_py_raise(st, ins->ctx);
    Py_CLEAR(out);
  }
  PyThread_release_lock(ins->lock);
done:
  PyMem_Free(s);
  PyMem_Free(p);
  Py_XDECREF(X);
  PyMem_Free(params);
  wb_kinematics_destroy(r.k);
  return out;
}

