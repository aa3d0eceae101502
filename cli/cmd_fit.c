/* wingbeat fit: the QSM coefficients fitted to the reference forces of
 * flight records (wingbeat/fit.h): regularized Levenberg–Marquardt or
 * variable projection, λ fixed or chosen on a validation split, a prior,
 * frozen coefficients, several records balanced, leave one record out,
 * F_z or the global force vector as the target, and the coefficient file
 * with provenance and standard errors. The splits are fit_split.c's, the
 * reports, plots and --score fit_output.c's (fit_cli.h). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "cli_common.h"
#include "cli_mpi.h"
#include "fit_cli.h"
#include "wingbeat/fit.h"
#include "wingbeat/record.h"

#define DEFAULT_MAX_ITER 500
/* Rows per block when the memory limit picks the block path (README: the
 * block size of the measurements). */
#define AUTO_BLOCK_ROWS 4096

static const char FIT_SUMMARY[] =
    "Fits the coefficients (beta, gamma) of a quasi-steady model to the\n"
    "reference forces (right_Fz_N, left_Fz_N) of flight records: minimizes\n"
    "(1/N) sum w (F - y)^2 + lambda (|beta|^2 + |gamma|^2) (paper App. B).";
static const char FIT_DETAILS[] =
    "--data takes one or more record files (CSV, wingbeat/record.h), also as\n"
    "repeated --data options. Each record's wing comes from --insect, else its\n"
    "metadata 'insect' or 'wing' (relative to the record); air from rho_kg_m3 /\n"
    "nu_m2_s, else the insect's. --model and --init take shipped names\n"
    "(conventional, data_driven; conventional-literature, ...) or files;\n"
    "the default start is the model's literature set.\n"
    "\n"
    "--validate F holds out round(F W) of the W wingbeats (whole wingbeats,\n"
    "seeded by --seed) for validation. --train-wingbeats LIST and\n"
    "--validate-wingbeats LIST instead name them by index within each record\n"
    "(the 'wingbeat' column, else floor((t - t0) f), record.h), LIST like 1,\n"
    "1,2 or 0-3 (both options together; they replace --validate); wingbeats\n"
    "in neither list are left out. --lambda auto picks lambda from 10\n"
    "values 1e-12..1e1 times the mean square of the training targets by the\n"
    "validation error (needs a validation split). --method varpro (default: variable\n"
    "projection, beta solved exactly for each gamma) or lm (plain\n"
    "Levenberg-Marquardt on beta and gamma). The cost can have several\n"
    "local minima in gamma: --starts K fits from K starting exponents\n"
    "gamma2 (0.5, 1, 2, 0.25) for the groups that start at gamma = 0 and\n"
    "keeps the lowest cost.\n"
    "\n"
    "Records fit jointly; --balance-records weights them alike (relative\n"
    "errors: records in their own units). --validate-records LIST holds out\n"
    "whole records (indices in --data order); --leave-one-out fits once per\n"
    "held-out record, reports each, then fits all (--lambda auto: by the\n"
    "held-out error). --prior NAME|FILE (literature: the model's set) centres\n"
    "the ridge, lambda |x - x_prior|^2. --freeze gamma|beta|NAMES holds\n"
    "coefficients at the start. --target global fits each wing's global force\n"
    "vector (x, y, z against <side>_F{x,y,z}_g_N; with models/lift_drag.ini\n"
    "the in-plane force too) instead of F_z. README \"wingbeat fit\".\n"
    "\n"
    "--mode blade-element evaluates the model over the whole wing instead of\n"
    "at the representative points.\n"
    "\n"
    "Under mpirun (with --block-rows N) rank r reads records r, r + P, ...\n"
    "of the P ranks, the block sums added across them; rank 0 reports and\n"
    "writes (pooled errors: F_z's only). Splits there: the wingbeat lists,\n"
    "--validate-records; --validate F, --leave-one-out, --lambda auto,\n"
    "--score and --plot are serial only.\n"
    "\n"
    "Prints per record the paper's normalized RMSE (RMSE over half the\n"
    "reference amplitude) on training and validation wingbeats of F_z normal\n"
    "to the wing and of the global vertical force of both wings summed\n"
    "(against right_Fz_g_N + left_Fz_g_N), every coefficient with its\n"
    "Gauss-Newton standard error, and a sanity report (C_L peak, C_D(90 deg),\n"
    "rotational coefficient, raw and at the data's Reynolds number) beside\n"
    "the literature; --json writes that report as JSON. --out receives the\n"
    "coefficients with provenance (data files with FNV-1a 64-bit hashes,\n"
    "lambda, cost, iterations, date) and standard errors ([beta_sigma],\n"
    "[gamma_sigma]); it is only written when the fit converged. --plot\n"
    "writes FILE.gp and FILE.dat (reference and fitted F_z of every sample)\n"
    "and renders FILE.png when gnuplot is on PATH, and FILE-phase.png: the\n"
    "error by wingbeat phase (Fig. 9 b), which fit and --score also print\n"
    "(--phase-bins N, default 20; JSON phase_error); with a global reference\n"
    "force (<side>_F{x,z}_g_N), FILE-global.png: the global vertical and\n"
    "horizontal force, QSM against the reference over the wingbeats with the\n"
    "terms' parts by mechanism, a panel row per record (up to 4 records of\n"
    "20,000 rows), else a parity plot.\n"
    "\n"
    "--score NAME|FILE fits nothing: it reports the same normalized RMSE for\n"
    "those fixed coefficients (in --mode; with --validate or the wingbeat\n"
    "lists on that split, else every wingbeat in the train columns), per\n"
    "record and pooled, then per wingbeat: F_z, and each component of the\n"
    "global force (x, y, vertical) whose reference columns the record has;\n"
    "--json writes it (records[].wingbeats[]), --plot plots F_z. --init,\n"
    "--out, --lambda, --method, --starts and --max-iter do not apply.\n"
    "\n"
    "Exit status: 0 success, 1 failure (including a fit that did not\n"
    "converge), 2 bad usage.";

static void fit_run_free(fit_run *r) {
  for (int i = 0; r->qsm && i < r->nrec; i++) wb_qsm_destroy(r->qsm[i]);
  free(r->qsm);
  free(r->axis);
  free(r->flag);
  wb_fit_problem_destroy(r->all);
  wb_fit_problem_destroy(r->train);
  wb_fit_problem_destroy(r->valid);
  wb_fit_problem_destroy(r->gall);
  wb_fit_problem_destroy(r->gtrain);
  wb_fit_problem_destroy(r->gvalid);
  wb_dataset_destroy(r->data);
  wb_model_destroy(r->model);
}

/* The evaluator of one record: wing and air from --insect or metadata. */
static wb_status record_qsm(const options *opt, const wb_record *rec, int max_steps,
                            const wb_model *model, wb_qsm **q, double *axis, wb_context *ctx) {
  char path[1024];
  wb_insect *insect = NULL;
  wb_wing *wing = NULL;
  double rho, nu;
  wb_status st = WB_OK;
  if (opt->insect) {
    st = wb_cli_insect_path(opt->insect, path, sizeof path, ctx);
    if (st == WB_OK) st = wb_insect_read(path, &insect, ctx);
  } else if (wb_record_meta(rec, WB_META_INSECT) || wb_record_meta(rec, WB_META_WING)) {
    st = wb_record_read_insect(rec, &insect, &wing, ctx);
  } else
    st = wb_fail(ctx, WB_ERR_MISSING_KEY,
                 "%s: no insect or wing metadata; give --insect NAME|FILE",
                 wb_record_label(rec));
  if (st != WB_OK) return st;
  st = wb_record_air(rec, insect, &rho, &nu, ctx);
  if (st == WB_OK) {
    const wb_wing *w = insect ? insect->wing : wing;
    *axis = wb_fit_axis_fraction(w);
    *q = wb_qsm_create(model, w, rho, nu, max_steps, ctx);
    if (!*q) st = wb_context_status(ctx) != WB_OK ? wb_context_status(ctx) : WB_ERR_NOMEM;
    else st = wb_qsm_set_mode(*q, opt->mode, ctx);
  }
  wb_insect_destroy(insect);
  wb_wing_destroy(wing);
  return st;
}

static wb_status load(const options *opt, int ndata, const char *const *data, fit_run *r,
                      wb_context *ctx) {
  wb_status st = wb_cli_shipped_path("models", opt->model ? opt->model : "conventional",
                                     "model", r->model_path, sizeof r->model_path, ctx);
  if (st == WB_OK) st = wb_model_read(r->model_path, &r->model, ctx);
  if (st != WB_OK) return st;
  const char *init = opt->score ? opt->score
                     : opt->init ? opt->init
                                 : wb_cli_literature_set(r->model);
  st = wb_cli_shipped_path("coefficients", init, "coefficients", r->init_path,
                           sizeof r->init_path, ctx);
  if (st == WB_OK) st = wb_model_read_coefficients(r->model, r->init_path, ctx);
  if (st != WB_OK) return st;
  r->data = wb_dataset_create(ctx);
  if (!r->data) return WB_ERR_NOMEM;
  st = wb_dataset_add_files(r->data, ndata, data, ctx);
  if (st != WB_OK) return st;
  r->nrec = wb_dataset_record_count(r->data);
  const int nwb = wb_dataset_wingbeat_count(r->data);
  if (nwb < 1) return wb_fail(ctx, WB_ERR_DOMAIN, "no wingbeats in the data");
  int max_steps = 8;
  for (int k = 0; k < nwb; k++) {
    int rec;
    size_t b, e;
    st = wb_dataset_wingbeat(r->data, k, &rec, &b, &e, ctx);
    if (st != WB_OK) return st;
    if ((int)(e - b) > max_steps) max_steps = (int)(e - b);
  }
  r->qsm = calloc((size_t)r->nrec, sizeof *r->qsm);
  r->axis = calloc((size_t)r->nrec, sizeof *r->axis);
  r->flag = calloc((size_t)nwb, 1);
  if (!r->qsm || !r->axis || !r->flag) return wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  for (int i = 0; i < r->nrec && st == WB_OK; i++)
    st = record_qsm(opt, wb_dataset_record(r->data, i), max_steps, r->model, &r->qsm[i],
                    &r->axis[i], ctx);
  if (st != WB_OK) return st;
  r->all = wb_fit_problem_create(r->model, ctx);
  if (!r->all) return WB_ERR_NOMEM;
  st = wb_fit_problem_add_dataset(r->all, r->qsm, r->data, ctx);
  if (st == WB_OK && opt->balance) st = wb_fit_problem_balance_records(r->all, ctx);
  if (st == WB_OK && opt->target && strcmp(opt->target, "global") == 0) {
    r->gall = wb_fit_problem_create(r->model, ctx);
    if (!r->gall) return WB_ERR_NOMEM;
    st = wb_fit_problem_add_dataset_target(r->gall, r->qsm, r->data, WB_FIT_TARGET_GLOBAL, ctx);
    if (st == WB_OK && opt->balance) st = wb_fit_problem_balance_records(r->gall, ctx);
  }
  return st;
}

typedef struct progress {
  int every;
} progress;

static int progress_cb(const wb_fit *w, void *user) {
  const progress *p = user;
  int it = wb_fit_iterations(w);
  if (it % p->every == 0)
    fprintf(stderr, "  iteration %4d  cost %.10e  damping %.3g  gradient cosine %.3g\n", it,
            wb_fit_cost(w), wb_fit_damping(w), wb_fit_gradient_cosine(w));
  return 0;
}

/* The coefficients (nb + ng) of a coefficient set for the run's model:
 * --prior (literature: the model kind's literature set). */
static wb_status read_coefficient_vector(const fit_run *r, const char *name, double *x,
                                         wb_context *ctx) {
  char path[512];
  const char *set = strcmp(name, "literature") != 0 ? name : wb_cli_literature_set(r->model);
  wb_status st = wb_cli_shipped_path("coefficients", set, "coefficients", path, sizeof path, ctx);
  wb_model *m = st == WB_OK ? wb_model_copy(r->model) : NULL;
  if (st == WB_OK && !m) st = wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  if (st == WB_OK) st = wb_model_read_coefficients(m, path, ctx);
  if (st == WB_OK) {
    const int nb = wb_model_beta_count(m);
    memcpy(x, wb_model_beta(m), sizeof(double) * (size_t)nb);
    memcpy(x + nb, wb_model_gamma(m), sizeof(double) * (size_t)wb_model_gamma_count(m));
    printf("prior: %s (the ridge pulls toward it)\n", path);
  }
  wb_model_destroy(m);
  return st;
}

/* --freeze LIST: gamma, beta, or coefficient names, comma-separated; sets
 * fixed[k] (nb + ng) for each. */
static wb_status freeze_flags(const wb_model *m, const char *list, unsigned char *fixed,
                              wb_context *ctx) {
  const int nb = wb_model_beta_count(m), ng = wb_model_gamma_count(m);
  char name[64];
  if (!*list) return wb_fail(ctx, WB_ERR_USAGE, "--freeze: give gamma, beta or names");
  for (const char *p = list; *p;) {
    size_t n = strcspn(p, ",");
    if (n == 0 || n >= sizeof name)
      return wb_fail(ctx, WB_ERR_USAGE, "--freeze: '%s' is not a list of gamma, beta or names",
                     list);
    memcpy(name, p, n);
    name[n] = '\0';
    p += n + (p[n] == ',');
    int j;
    if (strcmp(name, "gamma") == 0) {
      for (int k = 0; k < ng; k++) fixed[nb + k] = 1;
    } else if (strcmp(name, "beta") == 0) {
      for (int k = 0; k < nb; k++) fixed[k] = 1;
    } else if ((j = wb_model_beta_index(m, name)) >= 0) {
      fixed[j] = 1;
    } else if ((j = wb_model_gamma_index(m, name)) >= 0) {
      fixed[nb + j] = 1;
    } else {
      return wb_fail(ctx, WB_ERR_USAGE,
                     "--freeze: '%s' is no coefficient of the %s model (nor gamma or beta)", name,
                     wb_model_kind_name(wb_model_kind_of(m)));
    }
  }
  return WB_OK;
}

/* ---- run ------------------------------------------------------------------------------ */

/* wb_fit_params.reduce under mpirun: the block sums over the ranks. */
static int mpi_reduce(double *v, size_t n, int max, void *user) {
  (void)user;
  wb_cli_mpi_combine(v, n, max);
  return 0;
}

/* Under mpirun (ranks > 1) the records are spread, record i to rank
 * i mod ranks, and the block path's sums reduced over the ranks: the fit,
 * the splits by wingbeat index or by record and --json, without the
 * options that need every record on one process (the random split draws
 * over every record's wingbeats, --lambda auto and --leave-one-out fit
 * on validation errors pooled over the records, --score and --plot print
 * and draw every record's samples). */
static wb_status mpi_setup(const options *opt, int ndata, wb_fit_params *par, int lambda_auto,
                           wb_context *ctx) {
  if (opt->ranks == 1) return WB_OK;
  if (par->block_rows < 1)
    return wb_fail(ctx, WB_ERR_USAGE, "under mpirun give --block-rows N (the ranks sum the "
                                      "blocks of their records)");
  const char *serial_only[] = {opt->validate ? "--validate" : NULL,
                               opt->leave_one_out ? "--leave-one-out" : NULL,
                               lambda_auto ? "--lambda auto" : NULL,
                               opt->score ? "--score" : NULL, opt->plot ? "--plot" : NULL};
  for (int k = 0; k < 5; k++)
    if (serial_only[k])
      return wb_fail(ctx, WB_ERR_USAGE,
                     "under mpirun the fit takes no %s (serial only, as --validate FRACTION, "
                     "--leave-one-out, --lambda auto, --score and --plot; splits under mpirun: "
                     "--train-wingbeats with --validate-wingbeats, or --validate-records)",
                     serial_only[k]);
  if (ndata < opt->ranks)
    return wb_fail(ctx, WB_ERR_USAGE, "%d records on %d ranks: give each rank a record",
                   ndata, opt->ranks);
  par->reduce = mpi_reduce;
  par->rank = opt->rank;
  par->ranks = opt->ranks;
  return WB_OK;
}

/* Under mpirun: the pooled normalized RMSE of F_z on every rank's training
 * [0] and validation [1] samples, wb_fit_problem_error_sums summed and
 * maximized over the ranks; NaN for a split without samples. Collective. */
static void pooled_fz(const fit_run *r, const double *x, double fz[2]) {
  double s[2][4], add[4], ext[4];
  for (int k = 0; k < 2; k++) {
    const wb_fit_problem *p = k ? r->valid : r->train;
    s[k][0] = s[k][1] = 0.0;
    s[k][2] = s[k][3] = -HUGE_VAL;
    if (p && wb_fit_problem_error_sums(p, x, -1, s[k], NULL) != WB_OK) s[k][0] = NAN;
    add[2 * k] = s[k][0];
    add[2 * k + 1] = s[k][1];
    ext[2 * k] = s[k][2];
    ext[2 * k + 1] = s[k][3];
  }
  wb_cli_mpi_combine(add, 4, 0);
  wb_cli_mpi_combine(ext, 4, 1);
  for (int k = 0; k < 2; k++) {
    const double half = (ext[2 * k] + ext[2 * k + 1]) / 2.0;
    fz[k] = add[2 * k + 1] > 0.0 && half > 0.0 ? sqrt(add[2 * k] / add[2 * k + 1]) / half : NAN;
  }
}

/* One fit of r->train from x0: --starts K starts of the Reynolds exponents
 * (the lowest cost kept) or one run with progress lines. NULL on failure
 * (detail in ctx). */
static wb_fit *fit_once(const options *opt, const fit_run *r, const wb_fit_params *par,
                        const double *x0, int max_iter, int verbose, int *info, wb_context *ctx) {
  wb_fit *w = NULL;
  if (opt->starts > 1) {
    double costs[WB_FIT_MAX_STARTS];
    int best = 0;
    w = wb_fit_run_multistart(fit_train(r), par, x0, opt->starts, max_iter, 0, 0, 0, info, &best,
                              costs, ctx);
    for (int k = 0; verbose && k < opt->starts; k++) {
      printf("  start %d (gamma2 %g): ", k, WB_FIT_GAMMA2_STARTS[k]);
      if (isnan(costs[k])) printf("failed\n");
      else printf("cost %.10g%s\n", costs[k], w && k == best ? "  (kept)" : "");
    }
  } else if ((w = wb_fit_alloc(fit_train(r), par, ctx))) {
    progress prog = {10};
    if (wb_fit_run(w, x0, max_iter, 0, 0, 0, verbose ? progress_cb : NULL, &prog, info, ctx) !=
        WB_OK) {
      wb_fit_free(w);
      w = NULL;
    }
  }
  if (!w && wb_context_status(ctx) == WB_OK) wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  return w;
}

/* --leave-one-out: with --lambda auto first λ by the held-out MSE summed
 * over the folds, then one fit per held-out record at that λ, its held-out
 * errors beside those of the start coefficients x0 (printed, and as JSON
 * into *report); finally r is set to train on every record. */
static wb_status leave_one_out(const options *opt, fit_run *r, wb_fit_params *par,
                               const double *x0, int max_iter, int lambda_auto, cJSON **report,
                               wb_context *ctx) {
  const int R = r->nrec;
  if (R < 2) return wb_fail(ctx, WB_ERR_USAGE, "--leave-one-out needs two records or more");
  wb_status st = WB_OK;
  if (lambda_auto) {
    double sum[WB_FIT_LAMBDA_GRID] = {0}, lambdas[WB_FIT_LAMBDA_GRID], errors[WB_FIT_LAMBDA_GRID];
    for (int q = 0; q < R && st == WB_OK; q++) {
      st = fit_hold_out_record(r, q, ctx);
      if (st == WB_OK)
        st = wb_fit_select_lambda(fit_train(r), fit_valid(r), par, x0, NULL, 0, max_iter, NULL,
                                  lambdas, errors, NULL, ctx);
      /* a grid point that failed in one fold counts as failed */
      for (int k = 0; st == WB_OK && k < WB_FIT_LAMBDA_GRID; k++) sum[k] += errors[k];
    }
    if (st != WB_OK) return st;
    int best = -1;
    for (int k = 0; k < WB_FIT_LAMBDA_GRID; k++)
      if (!isnan(sum[k]) && (best < 0 || sum[k] < sum[best])) best = k;
    if (best < 0) return wb_fail(ctx, WB_ERR_NOT_CONVERGED, "no lambda of the grid converged in every fold");
    printf("lambda grid (held-out MSE summed over the %d folds):", R);
    for (int k = 0; k < WB_FIT_LAMBDA_GRID; k++) printf(" %.3g:%.4g", lambdas[k], sum[k]);
    par->lambda = lambdas[best];
    printf("\nlambda = %.6g (smallest held-out error)\n", par->lambda);
  }
  cJSON *arr = cJSON_CreateArray();
  printf("leave one record out (normalized RMSE of the held-out record; start = the start "
         "coefficients):\n  %-40s %9s %9s %9s %9s\n",
         "held-out record", "Fz fit", "Fz start", "vert fit", "vert start");
  for (int q = 0; q < R && st == WB_OK; q++) {
    st = fit_hold_out_record(r, q, ctx);
    int info = 0;
    wb_fit *w = st == WB_OK ? fit_once(opt, r, par, x0, max_iter, 0, &info, ctx) : NULL;
    if (!w) {
      if (st == WB_OK) st = wb_context_status(ctx);
      break;
    }
    fit_errors fe, se;
    fit_errors_of(r, wb_fit_x(w), q, &fe);
    fit_errors_of(r, x0, q, &se);
    const char *label = wb_record_label(wb_dataset_record(r->data, q));
    printf("  %-40s", label);
    fit_print_percent(fe.fz[1]);
    fit_print_percent(se.fz[1]);
    fit_print_percent(fe.vertical[1]);
    fit_print_percent(se.vertical[1]);
    printf("   (%d iterations)\n", wb_fit_iterations(w));
    cJSON *o = cJSON_CreateObject();
    if (o) {
      cJSON_AddStringToObject(o, "held_out", label);
      fit_add_number(o, "fz", fe.fz[1]);
      fit_add_number(o, "vertical", fe.vertical[1]);
      fit_add_number(o, "global_x", fe.gx[1]);
      fit_add_number(o, "fz_start", se.fz[1]);
      fit_add_number(o, "vertical_start", se.vertical[1]);
      fit_add_number(o, "global_x_start", se.gx[1]);
      cJSON_AddNumberToObject(o, "iterations", wb_fit_iterations(w));
      cJSON_AddItemToArray(arr, o);
    }
    wb_fit_free(w);
  }
  if (st == WB_OK) st = fit_hold_out_record(r, -1, ctx);
  if (st == WB_OK) *report = arr;
  else cJSON_Delete(arr);
  return st;
}

static wb_status run(const options *opt, int ndata, const char *const *data, fit_run *r,
                     wb_context *ctx) {
  wb_fit_params par;
  wb_fit_params_default(&par);
  par.method = WB_FIT_VARPRO;
  par.blas_threads = -1; /* the measured best (fit.h); the command owns the process */
  if (opt->method && wb_fit_method_from_name(opt->method, &par.method) != WB_OK)
    return wb_fail(ctx, WB_ERR_USAGE, "--method: '%s' is not lm or varpro", opt->method);
  par.block_rows = opt->block_rows;
  if (opt->coarse >= 0) par.coarse = opt->coarse;
  double fraction = 0.0, lambda = 0.0;
  int lambda_auto = opt->lambda && strcmp(opt->lambda, "auto") == 0;
  const int mpi = opt->ranks > 1;
  wb_status st = mpi_setup(opt, ndata, &par, lambda_auto, ctx);
  if (st != WB_OK) return st;
  unsigned long long seed = 1;
  int max_iter = DEFAULT_MAX_ITER;
  char *end = NULL;
  if (opt->validate) {
    fraction = strtod(opt->validate, &end);
    if (*end || !(fraction >= 0.0 && fraction < 1.0))
      return wb_fail(ctx, WB_ERR_USAGE, "--validate: '%s' is not a fraction in [0, 1)", opt->validate);
  }
  if (opt->lambda && !lambda_auto) {
    lambda = strtod(opt->lambda, &end);
    if (*end || !(lambda >= 0.0) || !isfinite(lambda))
      return wb_fail(ctx, WB_ERR_USAGE, "--lambda: '%s' is not a number >= 0 or auto", opt->lambda);
  }
  const int lists = opt->train_wb || opt->valid_wb;
  const int splits = (opt->validate != NULL) + (lists != 0) + (opt->valid_rec != NULL) +
                     (opt->leave_one_out != 0);
  if (splits > 1 && !(lists && opt->validate && splits == 2))
    return wb_fail(ctx, WB_ERR_USAGE,
                   "--validate, the wingbeat lists, --validate-records and --leave-one-out are "
                   "different splits; give one");
  if (lists && opt->validate)
    return wb_fail(ctx, WB_ERR_USAGE,
                   "--train-wingbeats / --validate-wingbeats replace --validate; give one or the "
                   "other");
  if (lists && !(opt->train_wb && opt->valid_wb))
    return wb_fail(ctx, WB_ERR_USAGE, "--train-wingbeats and --validate-wingbeats go together");
  if (lambda_auto && !(fraction > 0.0) && !lists && !opt->valid_rec && !opt->leave_one_out)
    return wb_fail(ctx, WB_ERR_USAGE,
                   "--lambda auto needs a validation split (--validate FRACTION > 0, "
                   "--validate-wingbeats, --validate-records or --leave-one-out)");
  if (opt->target && strcmp(opt->target, "fz") != 0 && strcmp(opt->target, "global") != 0)
    return wb_fail(ctx, WB_ERR_USAGE, "--target: '%s' is not fz or global", opt->target);
  if (opt->seed) {
    seed = strtoull(opt->seed, &end, 10);
    if (*end) return wb_fail(ctx, WB_ERR_USAGE, "--seed: '%s' is not an integer", opt->seed);
  }
  if (opt->max_iter) {
    long v = strtol(opt->max_iter, &end, 10);
    if (*end || v < 1 || v > 1000000)
      return wb_fail(ctx, WB_ERR_USAGE, "--max-iter: '%s' not in 1..1000000", opt->max_iter);
    max_iter = (int)v;
  }
  if (opt->score) { /* fixed coefficients: nothing to fit */
    const char *fit_only[] = {opt->init,     opt->out,      opt->lambda, opt->method,
                              opt->starts_text, opt->max_iter, opt->prior, opt->freeze,
                              opt->leave_one_out ? "" : NULL, opt->target};
    const char *names[] = {"init",     "out",   "lambda", "method",       "starts",
                           "max-iter", "prior", "freeze", "leave-one-out", "target"};
    for (int k = 0; k < 10; k++)
      if (fit_only[k])
        return wb_fail(ctx, WB_ERR_USAGE, "--%s does not go with --score (nothing is fitted)",
                       names[k]);
  }
  /* the plot's .gp and .dat lie beside its image: checked when opened */
  const char *outputs[] = {opt->out, opt->json, opt->plot};
  st = opt->rank == 0 ? wb_cli_check_outputs(outputs, 3, ctx) : WB_OK;
  st = wb_cli_mpi_agree(st, ctx);
  if (st != WB_OK) return st;
  /* this rank's records (all on one process); rank 0 reports a bad one */
  const char **mine = malloc(sizeof *mine * (size_t)ndata);
  int nmine = 0;
  for (int i = opt->rank; mine && i < ndata; i += opt->ranks) mine[nmine++] = data[i];
  st = mine ? load(opt, nmine, mine, r, ctx) : wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  free(mine);
  st = wb_cli_mpi_agree(st, ctx);
  if (st != WB_OK) return st;
  const int nwb = wb_fit_problem_wingbeat_count(r->all);
  if (lists) st = fit_list_split(opt, r, nwb, ctx);
  else if (opt->valid_rec) st = fit_record_split(opt, r, nwb, ctx);
  else if (fraction > 0.0) st = wb_dataset_split(r->data, fraction, (uint64_t)seed, r->flag, ctx);
  if (st == WB_OK) st = fit_make_subsets(r, lists || opt->valid_rec || fraction > 0.0, ctx);
  /* under mpirun every rank trains on some samples (the fit's sums are
   * collective from its start) */
  if (st == WB_OK && mpi && wb_fit_problem_sample_count(fit_train(r)) == 0)
    st = wb_fail(ctx, WB_ERR_DOMAIN, "the split leaves no training sample in this rank's "
                                     "records (under mpirun each rank needs some)");
  st = wb_cli_mpi_agree(st, ctx);
  if (st != WB_OK) return st;
  if (fraction > 0.0 && wb_fit_problem_sample_count(r->valid) == 0)
    return wb_fail(ctx, WB_ERR_DOMAIN, "--validate %g leaves no validation wingbeat of %d",
                   fraction, nwb);
  if (opt->score) return fit_score(opt, r, ctx);
  /* the dense solver past the memory limit: the block path instead, where
   * it needs less (under mpirun --block-rows is given) */
  const double need = wb_fit_memory_bytes(fit_train(r), &par);
  wb_fit_params blocks = par;
  blocks.block_rows = AUTO_BLOCK_ROWS;
  if (par.block_rows == 0 && need > opt->memory_limit &&
      wb_fit_memory_bytes(fit_train(r), &blocks) < need) {
    par.block_rows = AUTO_BLOCK_ROWS;
    printf("memory: the dense solver would take %.4g MB, over the limit of %.4g MB (%s): "
           "the block path, --block-rows %d\n",
           need / 1e6, opt->memory_limit / 1e6,
           opt->memory_limit_text ? "--memory-limit" : "half the physical memory",
           AUTO_BLOCK_ROWS);
  }
  const wb_model *pm = wb_fit_problem_model(r->all);
  const int nb = wb_model_beta_count(pm), nx = nb + wb_model_gamma_count(pm);
  double *x0 = malloc(sizeof(double) * (size_t)nx * 3), *sigma = x0 ? x0 + nx : NULL;
  double *prior = x0 ? x0 + 2 * nx : NULL;
  unsigned char *fixed = calloc((size_t)nx, 1);
  cJSON *loo = NULL;
  if (!x0 || !fixed) {
    free(x0);
    free(fixed);
    return wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  }
  memcpy(x0, wb_model_beta(r->model), sizeof(double) * (size_t)nb);
  memcpy(x0 + nb, wb_model_gamma(r->model), sizeof(double) * (size_t)(nx - nb));
  if (opt->prior) st = read_coefficient_vector(r, opt->prior, prior, ctx);
  if (st == WB_OK && opt->freeze) st = freeze_flags(pm, opt->freeze, fixed, ctx);
  if (st != WB_OK) {
    free(x0);
    free(fixed);
    return st;
  }
  par.prior = opt->prior ? prior : NULL;
  par.fixed = opt->freeze ? fixed : NULL;
  long count[4] = {r->nrec, nwb, wb_fit_problem_sample_count(r->all),
                   wb_fit_problem_sample_count(r->train)}; /* over the ranks */
  wb_cli_mpi_sum(count, 4);
  printf("fit: %s model (%s), %ld records, %ld wingbeats (%ld samples): %ld training%s, method "
         "%s%s",
         wb_model_kind_name(wb_model_kind_of(r->model)), wb_cli_mode_name(opt->mode), count[0],
         count[1], count[2], count[3],
         r->valid ? (lists || opt->valid_rec ? ", validation as listed" : ", the rest validation")
                  : "",
         wb_fit_method_name(par.method), opt->balance ? ", records balanced" : "");
  if (mpi) printf(", on %d ranks", opt->ranks);
  putchar('\n');
  if (r->gall)
    printf("target: the global force vector (%d samples: x, y, z of every step and wing)\n",
           wb_fit_problem_sample_count(r->gall));
  if (opt->leave_one_out) {
    par.lambda = lambda;
    st = leave_one_out(opt, r, &par, x0, max_iter, lambda_auto, &loo, ctx);
    lambda = par.lambda;
    if (st != WB_OK) {
      free(x0);
      free(fixed);
      return st;
    }
  } else if (lambda_auto) {
    double lambdas[WB_FIT_LAMBDA_GRID], errors[WB_FIT_LAMBDA_GRID];
    st = wb_fit_select_lambda(fit_train(r), fit_valid(r), &par, x0, NULL, 0, max_iter, &lambda, lambdas,
                              errors, NULL, ctx);
    if (st != WB_OK) {
      free(x0);
      free(fixed);
      return st;
    }
    printf("lambda grid (validation MSE, N^2):");
    for (int k = 0; k < WB_FIT_LAMBDA_GRID; k++) printf(" %.3g:%.4g", lambdas[k], errors[k]);
    printf("\nlambda = %.6g (smallest validation error)\n", lambda);
  }
  par.lambda = lambda;
  int info = 0;
  wb_fit *w = fit_once(opt, r, &par, x0, max_iter, opt->rank == 0, &info, ctx);
  if (!w) {
    free(x0);
    free(fixed);
    cJSON_Delete(loo);
    return wb_context_status(ctx);
  }
  const double *x = wb_fit_x(w);
  printf("converged after %d iterations (%s): cost %.10g, training RMSE %.6g N\n",
         wb_fit_iterations(w), wb_fit_info_name(info), wb_fit_cost(w), sqrt(wb_fit_mse(w)));
  if (wb_fit_coarse_iterations(w) > 0)
    printf("  after a coarse stage of %d iterations on every %d-th wingbeat\n",
           wb_fit_coarse_iterations(w), par.coarse);
  /* per record, then pooled; under mpirun each record's from its rank (the
   * others' zero in the sum), of the pooled ones F_z's (pooled_fz) */
  const int nrec = mpi ? ndata : r->nrec;
  fit_errors *err = calloc((size_t)nrec + 1, sizeof *err);
  if (!err) st = wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  for (int i = 0; st == WB_OK && i <= r->nrec; i++)
    fit_errors_of(r, x, i < r->nrec ? i : -1,
                  &err[i == r->nrec ? nrec : opt->rank + i * opt->ranks]);
  if (st == WB_OK && mpi) { /* fit_errors: doubles only */
    const size_t per = sizeof *err / sizeof(double);
    wb_cli_mpi_combine((double *)err, per * (size_t)nrec, 0);
    for (size_t k = 0; k < per; k++) ((double *)&err[nrec])[k] = NAN;
    pooled_fz(r, x, err[nrec].fz);
  }
  if (st == WB_OK) fit_print_errors(r, nrec, mpi ? data : NULL, err);
  phase_report *pr = st == WB_OK ? malloc(sizeof *pr) : NULL;
  if (st == WB_OK && !pr) st = wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  if (st == WB_OK && !mpi) st = fit_phase_errors_of(r, x, opt->phase_bins, pr, ctx);
  if (st == WB_OK && !mpi) fit_print_phase_errors(pr);
  /* uncertainty: standard errors of the fitted coefficients, NaN for the
   * others and when it cannot be computed */
  for (int k = 0; k < nx; k++) sigma[k] = NAN;
  wb_status us = wb_fit_uncertainty(w, sigma, NULL, ctx);
  if (us != WB_OK) {
    if (opt->rank == 0) fprintf(stderr, "wingbeat fit: warning: %s\n", wb_context_message(ctx));
    wb_context_clear(ctx);
  }
  /* a coefficient held at a bound has no symmetric standard error */
  for (int k = 0; k < nx; k++)
    if (wb_fit_status_of(w, k) != 1 || wb_fit_at_bound(w, k)) sigma[k] = NAN;
  printf("coefficients (Gauss-Newton standard error sigma^2 (J^T J)^-1 at the optimum):\n");
  for (int k = 0; k < nx; k++) {
    int s = wb_fit_status_of(w, k);
    printf("  %-6s %-12s %22.15g", k < nb ? "beta" : "gamma", fit_coef_name(pm, k), x[k]);
    if (s == 1 && wb_fit_at_bound(w, k))
      printf("  (at a bound: no symmetric standard error)\n");
    else if (s == 1) printf("  +- %.3g\n", sigma[k]);
    else printf("  (%s)\n", s == 2 ? "held" : "not fitted: off or no data");
  }
  int at_bound = 0;
  for (int k = 0; k < nx; k++) at_bound += wb_fit_status_of(w, k) == 1 && wb_fit_at_bound(w, k);
  if (at_bound)
    printf("advice: %d coefficient%s at a bound: the data do not identify %s; --freeze gamma "
           "holds the Reynolds exponents, --prior literature --lambda auto keeps what the data "
           "cannot tell near the literature\n",
           at_bound, at_bound > 1 ? "s" : "", at_bound > 1 ? "them" : "it");
  if (st == WB_OK) st = wb_model_set_beta(r->model, x, ctx);
  if (st == WB_OK) st = wb_model_set_gamma(r->model, x + nb, ctx);
  if (st == WB_OK) st = wb_model_set_sigma(r->model, sigma, sigma + nb, ctx);
  wb_fit_sanity san;
  int have_sanity = 0;
  if (st == WB_OK) { /* at the Reynolds number typical of the C_L group's data */
    const int g_cl = wb_model_beta_group(r->model, wb_model_beta_index(
                         r->model, wb_model_kind_of(r->model) == WB_MODEL_DATA_DRIVEN ? "tc_ch_fl1"
                                                                                      : "tc1"));
    double lo = 0.0, hi = 0.0;
    const double re = wb_fit_reynolds(w, g_cl, &lo, &hi);
    if (re > 0.0) printf("Reynolds number of the %s group: %.4g (range %.4g - %.4g)\n",
                         wb_model_group_name(r->model, g_cl), re, lo, hi);
    have_sanity = wb_fit_sanity_compute(r->model, re, &san, ctx) == WB_OK;
    if (have_sanity) wb_fit_sanity_print(&san, r->axis[0], stdout);
  }
  if (st == WB_OK)
    st = fit_provenance(r->model, ndata, data, lambda, w, err[nrec].fz[0],
                    wb_fit_method_name(par.method), info, ctx);
  if (st == WB_OK && opt->prior)
    st = wb_model_set_provenance(r->model, "prior", opt->prior, ctx);
  if (st == WB_OK && opt->freeze)
    st = wb_model_set_provenance(r->model, "frozen", opt->freeze, ctx);
  if (st == WB_OK && opt->balance)
    st = wb_model_set_provenance(r->model, "weights", "records balanced", ctx);
  if (st == WB_OK && r->gall)
    st = wb_model_set_provenance(r->model, "target", "global force vector", ctx);
  if (st == WB_OK && opt->rank == 0) st = wb_model_write_coefficients(r->model, opt->out, ctx);
  if (st == WB_OK && opt->json) { /* every rank (the training RMSE is collective) */
    cJSON *rep = fit_report_json(r, w, lambda, info, nrec, mpi ? data : NULL, err,
                                 have_sanity ? &san : NULL);
    if (rep) {
      if (opt->prior) cJSON_AddStringToObject(rep, "prior", opt->prior);
      if (opt->freeze) cJSON_AddStringToObject(rep, "frozen", opt->freeze);
      cJSON_AddBoolToObject(rep, "records_balanced", opt->balance);
      cJSON_AddStringToObject(rep, "target", r->gall ? "global" : "fz");
      /* under mpirun not known, as the pooled errors */
      cJSON_AddItemToObject(rep, "phase_error", mpi ? cJSON_CreateNull() : fit_phase_json(pr));
      if (loo) cJSON_AddItemToObject(rep, "leave_one_out", loo);
      loo = NULL;
    }
    if (opt->rank == 0) st = wb_cli_write_json(opt->json, rep, ctx);
    else cJSON_Delete(rep);
  }
  int rendered = 0, global = 0;
  if (st == WB_OK && opt->plot) st = fit_plots(opt->plot, r, x, pr, &rendered, &global, ctx);
  if (st == WB_OK) st = wb_output_commit_all(ctx);
  if (st == WB_OK) {
    printf("wrote %s\n", opt->out);
    if (opt->json) printf("wrote %s\n", opt->json);
    if (opt->plot) fit_plot_report(opt->plot, rendered, global);
  }
  free(err);
  free(pr);
  wb_fit_free(w);
  free(x0);
  free(fixed);
  cJSON_Delete(loo);
  return st;
}

/* --memory-limit BYTES (suffix K, M or G: 2^10, 2^20, 2^30), else half the
 * physical memory (sysconf; unlimited when unknown). 1 on a usage error
 * (reported). */
static int parse_memory_limit(const wb_cli_command *cmd, const char *text, double *limit) {
  if (!text) {
    const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGESIZE);
    *limit = pages > 0 && size > 0 ? 0.5 * (double)pages * (double)size : HUGE_VAL;
    return 0;
  }
  char *end = NULL;
  double v = strtod(text, &end);
  const char *units = "KMG", *u = end && *end ? strchr(units, *end) : NULL;
  if (u) {
    v *= pow(1024.0, (double)(u - units + 1));
    end++;
  }
  if (end == text || *end || !(v > 0.0) || !isfinite(v)) {
    wb_cli_usage_error(cmd, "--memory-limit: '%s' is not a positive number of bytes "
                            "(optionally with K, M or G)", text);
    return 1;
  }
  *limit = v;
  return 0;
}

int wb_cmd_fit(int argc, char **argv) {
  /* --data FILE [FILE ...]: collect the files (and repeated --data), and
   * give the rest to the option parser; a bare --plot means fit-Fz.png */
  static char plot_default[] = "--plot=fit-Fz.png";
  /* one block: the argv left to the parser (argc + 1), then the data files
   * (at most argc) */
  char **rest = malloc(sizeof(char *) * (size_t)(2 * argc + 1));
  if (!rest) return WB_EXIT_FAILURE;
  const char **data = (const char **)(rest + argc + 1);
  int ndata = 0;
  int nrest = 0;
  for (int i = 0; i < argc; i++) {
    if (i > 0 && (strcmp(argv[i], "--data") == 0 || strncmp(argv[i], "--data=", 7) == 0)) {
      if (argv[i][6] == '=') data[ndata++] = argv[i] + 7;
      while (i + 1 < argc && argv[i + 1][0] != '-') data[ndata++] = argv[++i];
      continue;
    }
    if (i > 0 && strcmp(argv[i], "--plot") == 0 && (i + 1 == argc || argv[i + 1][0] == '-')) {
      rest[nrest++] = plot_default;
      continue;
    }
    rest[nrest++] = argv[i];
  }
  rest[nrest] = NULL;
  options opt = {0};
  const wb_cli_option table[] = {
      {"model", "NAME|FILE", "model: conventional (default), data_driven or a file", &opt.model, NULL},
      {"init", "NAME|FILE", "start coefficients (default: the model's literature set)", &opt.init, NULL},
      {"data", "FILE...", "flight records with reference forces (one or more; required)", NULL, NULL},
      {"insect", "NAME|FILE", "insect for every record (default: record metadata)", &opt.insect, NULL},
      {"validate", "FRACTION", "hold out this fraction of whole wingbeats (default 0)", &opt.validate, NULL},
      {"train-wingbeats", "LIST", "train on these wingbeats of each record (e.g. 0-3; with --validate-wingbeats)", &opt.train_wb, NULL},
      {"validate-wingbeats", "LIST", "validate on these wingbeats of each record (e.g. 4,5)", &opt.valid_wb, NULL},
      {"validate-records", "LIST", "validate on these records (indices in --data order, e.g. 1)", &opt.valid_rec, NULL},
      {"leave-one-out", NULL, "fit once per record held out, report each, then fit all", NULL, &opt.leave_one_out},
      {"balance-records", NULL, "weight records alike (relative errors; records in other units)", NULL, &opt.balance},
      {"prior", "NAME|FILE", "ridge toward these coefficients (literature: the model's set)", &opt.prior, NULL},
      {"freeze", "LIST", "hold at the start: gamma, beta or names (tc1,td1,...)", &opt.freeze, NULL},
      {"phase-bins", "N", "bins of the error by wingbeat phase (1-360, default 20)", &opt.phase_bins_text, NULL},
      {"target", "fz|global", "fit F_z normal to the wing (default) or the global force vector", &opt.target, NULL},
      {"lambda", "X|auto", "ridge weight (default 0); auto: chosen on the validation split", &opt.lambda, NULL},
      {"method", "lm|varpro", "plain LM or variable projection (default varpro)", &opt.method, NULL},
      {"mode", "MODE", "QSM evaluation: representative (points p^, default) or blade-element", &opt.mode_name, NULL},
      {"max-iter", "N", "iterations before failing (default 500)", &opt.max_iter, NULL},
      {"starts", "K", "fit from K starts of the Reynolds exponents, keep the lowest cost (1-4, default 1)", &opt.starts_text, NULL},
      {"block-rows", "N", "form the solver's sums over blocks of N rows (bounded memory; 0, default: dense)", &opt.block_rows_text, NULL},
      {"memory-limit", "BYTES", "above it the dense solver gives way to --block-rows 4096 (K, M, G: 2^10, 2^20, 2^30; default: half the physical memory)", &opt.memory_limit_text, NULL},
      {"coarse", "K|off", "varpro: first fit every K-th wingbeat, then polish on all (default 8; off: one fit on all)", &opt.coarse_text, NULL},
      {"seed", "S", "seed of the validation split (default 1)", &opt.seed, NULL},
      {"out", "C.ini", "coefficient file to write (required unless --score)", &opt.out, NULL},
      {"score", "NAME|FILE", "no fit: the report's errors of these coefficients, per record and wingbeat", &opt.score, NULL},
      {"json", "FILE.json", "the report (errors, coefficients with standard errors, sanity) as JSON", &opt.json, NULL},
      {"plot", "[FILE.png]", "F_z, phase and global force plots through gnuplot (default fit-Fz.png)", &opt.plot, NULL},
      {NULL, NULL, NULL, NULL, NULL}};
  const wb_cli_command cmd = {"fit", FIT_SUMMARY, FIT_DETAILS, table};
  int rc = wb_cli_parse(&cmd, nrest, rest);
  if (rc != WB_CLI_CONTINUE) {
    free(rest);
    return rc;
  }
  if (ndata == 0) {
    free(rest);
    return wb_cli_usage_error(&cmd, "--data FILE is required");
  }
  int mode = 0;
  if (opt.mode_name && wb_cli_choice(&cmd, "mode", opt.mode_name, wb_cli_mode_choices, &mode)) {
    free(rest);
    return WB_EXIT_USAGE;
  }
  opt.mode = mode ? WB_QSM_BLADE_ELEMENT : WB_QSM_REPRESENTATIVE;
  opt.phase_bins = DEFAULT_PHASE_BINS;
  if (opt.phase_bins_text && wb_cli_int(&cmd, "phase-bins", opt.phase_bins_text, 1,
                                        WB_FIT_PHASE_BINS_MAX, &opt.phase_bins)) {
    free(rest);
    return WB_EXIT_USAGE;
  }
  if (opt.block_rows_text &&
      wb_cli_int(&cmd, "block-rows", opt.block_rows_text, 0, 100000000, &opt.block_rows)) {
    free(rest);
    return WB_EXIT_USAGE;
  }
  if (parse_memory_limit(&cmd, opt.memory_limit_text, &opt.memory_limit)) {
    free(rest);
    return WB_EXIT_USAGE;
  }
  opt.coarse = -1;
  if (opt.coarse_text && strcmp(opt.coarse_text, "off") == 0) opt.coarse = 0;
  else if (opt.coarse_text &&
           wb_cli_int(&cmd, "coarse", opt.coarse_text, 2, 1000000, &opt.coarse)) {
    free(rest);
    return WB_EXIT_USAGE;
  }
  opt.starts = 1;
  if (opt.starts_text &&
      wb_cli_int(&cmd, "starts", opt.starts_text, 1, WB_FIT_MAX_STARTS, &opt.starts)) {
    free(rest);
    return WB_EXIT_USAGE;
  }
  if (opt.score && !*opt.score) {
    free(rest);
    return wb_cli_usage_error(&cmd, "--score: give a coefficient file or shipped name");
  }
  if (!opt.score && (!opt.out || !*opt.out)) {
    free(rest);
    return wb_cli_usage_error(&cmd, "--out C.ini is required");
  }
  /* under mpirun: the records spread over the ranks, rank 0 reports and
   * writes for all */
  opt.ranks = wb_cli_mpi_begin();
  opt.rank = wb_cli_mpi_rank();
  opt.ndata = ndata;
  if (opt.rank > 0 && !freopen("/dev/null", "w", stdout)) {
    wb_cli_mpi_end();
    free(rest);
    return WB_EXIT_FAILURE;
  }
  wb_context *ctx = wb_cli_context(&cmd, 0);
  if (!ctx) {
    wb_cli_mpi_end();
    free(rest);
    return WB_EXIT_FAILURE;
  }
  fit_run r;
  memset(&r, 0, sizeof r);
  wb_status st = run(&opt, ndata, data, &r, ctx);
  if (opt.rank > 0) { /* rank 0 has the failure (wb_cli_mpi_agree) */
    wb_output_discard_all(ctx);
    wb_context_destroy(ctx);
    rc = st == WB_OK ? WB_EXIT_OK : st == WB_ERR_USAGE ? WB_EXIT_USAGE : WB_EXIT_FAILURE;
  } else if (st == WB_ERR_USAGE) {
    wb_output_discard_all(ctx);
    wb_cli_warnings(&cmd, ctx);
    rc = wb_cli_usage_error(&cmd, "%s", wb_context_message(ctx));
    wb_context_destroy(ctx);
  } else {
    rc = wb_cli_finish(&cmd, st, ctx);
  }
  fit_run_free(&r);
  free(rest);
  wb_cli_mpi_end();
  return rc;
}
