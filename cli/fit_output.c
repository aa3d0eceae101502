/* wingbeat fit's outputs (cmd_fit.c runs the fit): the coefficient file's
 * provenance, the errors per record and pooled (F_z, global components,
 * QSM-insects' K), the error by wingbeat phase, the JSON report, the plots
 * (gnuplot: reference against fitted F_z or a parity plot, the phase
 * plot), and --score, which reports the same for fixed coefficients. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cjson/cJSON.h>

#include "cli_common.h"
#include "fit_cli.h"
#include "wingbeat/fit.h"
#include "wingbeat/record.h"

/* --plot: above this many samples, a parity plot instead of the time series */
#define PARITY_SAMPLES 20000

const char *fit_coef_name(const wb_model *m, int k) {
  int nb = wb_model_beta_count(m);
  return k < nb ? wb_model_beta_name(m, k) : wb_model_gamma_name(m, k - nb);
}

/* Provenance: every data file (its base name) with its FNV-1a hash, in one
 * value "a.csv (fnv1a64:…), b.csv (fnv1a64:…)"; stdout lists the paths.
 * nrmse NaN (not known) is left out. */
wb_status fit_provenance(wb_model *m, int ndata, const char *const *data, double lambda,
                            const wb_fit *w, double nrmse, const char *method, int info,
                            wb_context *ctx) {
  uint64_t *hash = malloc(sizeof *hash * (size_t)(ndata > 0 ? ndata : 1));
  if (!hash) return wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  size_t size = 1;
  for (int i = 0; i < ndata; i++) {
    wb_status st = wb_fit_hash_file(data[i], &hash[i], ctx);
    if (st != WB_OK) {
      free(hash);
      return st;
    }
    printf("data %s fnv1a64:%016llx\n", data[i], (unsigned long long)hash[i]);
    size += strlen(", ") + strlen(data[i]) + strlen(" (fnv1a64:)") + 16;
  }
  char *data_list = malloc(size);
  if (!data_list) {
    free(hash);
    return wb_fail(ctx, WB_ERR_NOMEM, "fit: out of memory");
  }
  size_t len = 0;
  data_list[0] = '\0';
  for (int i = 0; i < ndata; i++) {
    const char *base = strrchr(data[i], '/');
    int n = snprintf(data_list + len, size - len, "%s%s (fnv1a64:%016llx)", i ? ", " : "",
                     base ? base + 1 : data[i], (unsigned long long)hash[i]);
    if (n > 0) len += (size_t)n;
  }
  free(hash);
  time_t now = time(NULL);
  struct tm tmv;
  char date[64], v[256];
  gmtime_r(&now, &tmv);
  strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", &tmv);
  wb_status st = wb_model_set_provenance(m, "source", "wingbeat fit " WB_VERSION_STRING, ctx);
  if (st == WB_OK) st = wb_model_set_provenance(m, "data", data_list, ctx);
  free(data_list);
  if (st == WB_OK) st = wb_model_set_provenance(m, "date", date, ctx);
  snprintf(v, sizeof v, "%.6g", lambda);
  if (st == WB_OK) st = wb_model_set_provenance(m, "lambda", v, ctx);
  snprintf(v, sizeof v, "%.10g", wb_fit_cost(w));
  if (st == WB_OK) st = wb_model_set_provenance(m, "cost", v, ctx);
  snprintf(v, sizeof v, "%.6g N", sqrt(wb_fit_mse(w)));
  if (st == WB_OK) st = wb_model_set_provenance(m, "rmse", v, ctx);
  snprintf(v, sizeof v, "%.6g (training, pooled)", nrmse);
  if (st == WB_OK && !isnan(nrmse)) st = wb_model_set_provenance(m, "nrmse", v, ctx);
  snprintf(v, sizeof v, "%s, %d iterations, converged by %s", method, wb_fit_iterations(w),
           wb_fit_info_name(info));
  if (st == WB_OK) st = wb_model_set_provenance(m, "fitted", v, ctx);
  if (st == WB_OK)
    st = wb_model_set_provenance(m, "method",
                                 "regularized least squares, (1/N) sum w (F - y)^2 + lambda "
                                 "(|beta|^2 + |gamma|^2), paper App. B",
                                 ctx);
  return st;
}

wb_status fit_render(const char *image, wb_output *dat, wb_output *script, wb_status st,
                        int *rendered, wb_context *ctx) {
  char gp[1024];
  int rendered_here = 0;
  *rendered = 0;
  if (st == WB_OK && wb_cli_on_path("gnuplot", gp, sizeof gp)) {
    wb_output *img = wb_output_open(image, ctx);
    if (!img) st = wb_context_status(ctx);
    const char *names[] = {"outfile", "data"};
    const char *values[] = {wb_output_temp_path(img), wb_output_temp_path(dat)};
    if (st == WB_OK)
      st = wb_cli_gnuplot_run(gp, wb_output_temp_path(script), 2, names, values, ctx);
    if (st == WB_OK) {
      st = wb_output_commit(img, ctx);
      rendered_here = st == WB_OK;
    } else {
      wb_output_abort(img);
    }
  }
  wb_output *outs[] = {dat, script};
  st = wb_cli_commit_outputs(st, outs, 2, ctx);
  *rendered = st == WB_OK && rendered_here;
  return st;
}

/* Writes (stages) the data and script and renders the image when gnuplot is
 * on PATH (*rendered). */
static wb_status fit_plot(const char *image, const fit_run *r, const double *x, int *rendered,
                      wb_context *ctx) {
  char base[512], script[520], data[520];
  const char *dot = strrchr(image, '.');
  if (!dot || strcmp(dot, ".png") != 0)
    return wb_fail(ctx, WB_ERR_USAGE, "--plot: '%s' does not end in .png", image);
  snprintf(base, sizeof base, "%.*s", (int)(dot - image), image);
  snprintf(script, sizeof script, "%s.gp", base);
  snprintf(data, sizeof data, "%s.dat", base);
  const int n = wb_fit_problem_sample_count(r->all);
  double *F = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
  if (!F) return wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  wb_status st = wb_fit_problem_predict(r->all, x, F, ctx);
  const double *y = wb_fit_problem_targets(r->all);
  const int *wbl = wb_fit_problem_wingbeats(r->all), *rec = wb_fit_problem_records(r->all);
  /* gnuplot reads the data and script before they are committed */
  wb_output *dat = st == WB_OK ? wb_output_open(data, ctx) : NULL;
  wb_output *out = dat ? wb_output_open(script, ctx) : NULL;
  if (st == WB_OK && !out) st = wb_context_status(ctx);
  if (st == WB_OK) {
    FILE *f = wb_output_stream(dat);
    fprintf(f, "# wingbeat fit: sample record wingbeat validation reference_Fz_N fitted_Fz_N\n");
    for (int i = 0; i < n; i++)
      fprintf(f, "%d %d %d %d %.10g %.10g\n", i, rec[i], wbl[i], r->flag[wbl[i]] == 1, y[i], F[i]);
    f = wb_output_stream(out);
    fprintf(f, "# wingbeat fit: reference against fitted F_z, every sample (both wings,\n"
               "# all records in order). Render with `gnuplot %s`.\n", script);
    fprintf(f, "if (!exists(\"outfile\")) outfile = ");
    wb_cli_gnuplot_string(f, image);
    fprintf(f, "\nif (!exists(\"data\")) data = ");
    wb_cli_gnuplot_string(f, data);
    fprintf(f, "\nset terminal pngcairo size 1200,600 noenhanced font 'sans,10'\nset output outfile\n");
    if (n > PARITY_SAMPLES) { /* a time series of so many samples is a smear */
      fprintf(f, "set title 'wingbeat fit: fitted against reference F_z, %d samples "
                 "(validation in blue)'\n", n);
      fprintf(f, "set xlabel 'reference F_z (N)'\nset ylabel 'fitted F_z (N)'\nset grid\n"
                 "set size ratio -1\nset key top left\n");
      fprintf(f, "plot data using 5:($4 > 0 ? 1/0 : $6) with dots lc rgb 'red' title 'training', "
                 "\\\n     '' using 5:($4 > 0 ? $6 : 1/0) with dots lc rgb 'blue' "
                 "title 'validation', \\\n     x with lines lw 1 lc rgb 'black' title 'fitted = "
                 "reference'\n");
    } else {
      fprintf(f, "set title 'wingbeat fit: reference vs fitted F_z (validation samples marked)'\n");
      fprintf(f, "set xlabel 'sample'\nset ylabel 'F_z (N)'\nset grid\nset key outside right top\n");
      fprintf(f, "plot data using 1:5 with lines lw 2 lc rgb 'black' title 'reference', \\\n"
                 "     '' using 1:6 with lines lw 1.5 lc rgb 'red' title 'fitted', \\\n"
                 "     '' using 1:($4 > 0 ? $5 : 1/0) with points pt 7 ps 0.3 lc rgb 'blue' "
                 "title 'validation'\n");
    }
    if (fflush(wb_output_stream(dat)) != 0 || fflush(f) != 0)
      st = wb_fail(ctx, WB_ERR_IO, "%s: write error", data);
  }
  free(F);
  return fit_render(image, dat, out, st, rendered, ctx);
}

/* After the commit: what the plots wrote. */
void fit_plot_report(const char *image, int rendered, int global) {
  char base[512];
  snprintf(base, sizeof base, "%.*s", (int)(strrchr(image, '.') - image), image);
  if (!rendered) {
    fprintf(stderr, "wingbeat fit: note: gnuplot is not on PATH, so %s was not rendered; wrote "
                    "%s.gp and %s.dat (render later with 'gnuplot %s.gp')%s\n",
            image, base, base, base, global ? ", and the same for -phase and -global" :
                                              " and the same for -phase");
    return;
  }
  printf("wrote %s (gnuplot script %s.gp, data %s.dat) and %s-phase.png, the error by "
         "wingbeat phase\n",
         image, base, base, base);
  if (global)
    printf("wrote %s-global.png: the global vertical and horizontal force, QSM against the "
           "reference, %s\n",
           base, global == 1 ? "per record with the terms' parts by mechanism" : "parity plot");
}

/* NaN (not available) as JSON null. */
void fit_add_number(cJSON *o, const char *key, double v) {
  if (isnan(v)) cJSON_AddNullToObject(o, key);
  else cJSON_AddNumberToObject(o, key, v);
}

wb_status fit_phase_errors_of(const fit_run *r, const double *x, int bins, phase_report *pr,
                                 wb_context *ctx) {
  for (int s = 0; s < 2; s++) {
    pr->valid[s] = 0;
    if (s == 1 && !r->valid) continue;
    wb_status st = wb_fit_phase_errors(r->qsm, r->data, x, r->flag, (unsigned char)s, -1, bins,
                                       &pr->e[s], ctx);
    if (st != WB_OK) return st;
    pr->valid[s] = 1;
  }
  return WB_OK;
}

void fit_print_phase_errors(const phase_report *pr) {
  printf("error by wingbeat phase (mean and standard deviation of (model - reference) F_z\n"
         "over half the reference amplitude, pooled; phase from each wingbeat's start):\n");
  printf("  %-12s", "phase");
  for (int s = 0; s < 2; s++)
    for (int side = 0; side < 2 && pr->valid[s]; side++)
      printf(" %9s %-9s", side ? "left" : "right", s ? "valid" : "train");
  putchar('\n');
  const int bins = pr->e[0].bins;
  for (int b = 0; b < bins; b++) {
    printf("  %5.3f-%5.3f ", (double)b / bins, (double)(b + 1) / bins);
    for (int s = 0; s < 2; s++)
      for (int side = 0; side < 2 && pr->valid[s]; side++) {
        const int j = side * bins + b;
        if (isnan(pr->e[s].mean[j])) printf(" %19s", "-");
        else printf(" %+8.2f%% %7.2f%%", 100 * pr->e[s].mean[j], 100 * pr->e[s].std[j]);
      }
    putchar('\n');
  }
}

cJSON *fit_phase_json(const phase_report *pr) {
  cJSON *o = cJSON_CreateObject();
  if (!o) return NULL;
  const int bins = pr->e[0].bins;
  cJSON_AddNumberToObject(o, "bins", bins);
  cJSON_AddStringToObject(o, "metric",
                          "(model - reference) F_z over half the reference amplitude of the "
                          "wing, mean and population standard deviation per phase bin");
  cJSON *ph = cJSON_AddArrayToObject(o, "phase_center");
  for (int b = 0; ph && b < bins; b++) cJSON_AddItemToArray(ph, cJSON_CreateNumber((b + 0.5) / bins));
  for (int s = 0; s < 2; s++) {
    if (!pr->valid[s]) continue;
    cJSON *split = cJSON_AddObjectToObject(o, s ? "validation" : "train");
    for (int side = 0; split && side < 2; side++) {
      const wb_fit_phase_error *e = &pr->e[s];
      cJSON *w = cJSON_AddObjectToObject(split, side ? "left" : "right");
      cJSON *m = cJSON_AddArrayToObject(w, "mean"), *sd = cJSON_AddArrayToObject(w, "std");
      cJSON *n = cJSON_AddArrayToObject(w, "count");
      for (int b = 0; m && sd && n && b < bins; b++) {
        const int j = side * bins + b;
        cJSON_AddItemToArray(m, isnan(e->mean[j]) ? cJSON_CreateNull() : cJSON_CreateNumber(e->mean[j]));
        cJSON_AddItemToArray(sd, isnan(e->std[j]) ? cJSON_CreateNull() : cJSON_CreateNumber(e->std[j]));
        cJSON_AddItemToArray(n, cJSON_CreateNumber((double)e->count[j]));
      }
      fit_add_number(w, "half_amplitude_N", e->half_amplitude[side]);
    }
  }
  return o;
}

/* The phase plot beside the --plot image: IMAGE-phase.png (.gp, .dat). */
static wb_status fit_phase_plot(const char *image, const phase_report *pr, int *rendered,
                            wb_context *ctx) {
  char png[520], script[530], data[530];
  snprintf(png, sizeof png, "%.*s-phase.png", (int)(strrchr(image, '.') - image), image);
  snprintf(script, sizeof script, "%.*s.gp", (int)(strlen(png) - 4), png);
  snprintf(data, sizeof data, "%.*s.dat", (int)(strlen(png) - 4), png);
  wb_output *dat = wb_output_open(data, ctx);
  wb_output *out = dat ? wb_output_open(script, ctx) : NULL;
  wb_status st = out ? WB_OK : wb_context_status(ctx);
  if (st == WB_OK) {
    FILE *f = wb_output_stream(dat);
    const int bins = pr->e[0].bins;
    fprintf(f, "# wingbeat fit: phase right_mean right_std left_mean left_std (training, "
               "fractions of half the reference amplitude; NaN: no data)\n");
    for (int b = 0; b < bins; b++)
      fprintf(f, "%.6g %.6g %.6g %.6g %.6g\n", (b + 0.5) / bins, pr->e[0].mean[b],
              pr->e[0].std[b], pr->e[0].mean[bins + b], pr->e[0].std[bins + b]);
    f = wb_output_stream(out);
    fprintf(f, "# wingbeat fit: the F_z error by wingbeat phase (paper Fig. 9 b).\n");
    fprintf(f, "if (!exists(\"outfile\")) outfile = ");
    wb_cli_gnuplot_string(f, png);
    fprintf(f, "\nif (!exists(\"data\")) data = ");
    wb_cli_gnuplot_string(f, data);
    fprintf(f, "\nset terminal pngcairo size 900,500 noenhanced font 'sans,10'\nset output outfile\n"
               "set title 'wingbeat fit: F_z error by wingbeat phase (training; mean, +- 1 std)'\n"
               "set xlabel 'phase t/T from the wingbeat start'\nset ylabel '(model - reference) / "
               "half amplitude'\nset grid\nset xrange [0:1]\nset datafile missing 'nan'\n"
               "plot data using 1:2:3 with yerrorlines lw 2 lc rgb 'red' title 'right wing', \\\n"
               "     '' using 1:4:5 with yerrorlines lw 2 lc rgb 'blue' title 'left wing'\n");
    if (fflush(wb_output_stream(dat)) != 0 || fflush(f) != 0)
      st = wb_fail(ctx, WB_ERR_IO, "%s: write error", data);
  }
  return fit_render(png, dat, out, st, rendered, ctx);
}

void fit_errors_of(const fit_run *r, const double *x, int record, fit_errors *e) {
  wb_context *quiet = wb_context_create(0);
  for (int s = 0; s < 2; s++) {
    const wb_fit_problem *p = s ? r->valid : r->train;
    double g[3] = {NAN, NAN, NAN};
    e->fz[s] = e->vertical[s] = e->gx[s] = e->gy[s] = e->k_xz[s] = NAN;
    if (!p) continue;
    if (wb_fit_problem_error(p, x, record, NULL, &e->fz[s], quiet) != WB_OK) e->fz[s] = NAN;
    if (wb_fit_global_error(r->qsm, r->data, x, r->flag, (unsigned char)s, record, g, quiet) !=
        WB_OK)
      g[0] = g[1] = g[2] = NAN;
    e->gx[s] = g[0];
    e->gy[s] = g[1];
    e->vertical[s] = g[2];
    if (wb_fit_global_l2_xz(r->qsm, r->data, x, r->flag, (unsigned char)s, record, &e->k_xz[s],
                            quiet) != WB_OK)
      e->k_xz[s] = NAN;
  }
  wb_context_destroy(quiet);
}

/* Two decimals, or two significant digits below 0.01 % (fits to rounding). */
void fit_print_percent(double v) {
  if (isnan(v)) printf(" %9s", "-");
  else if (100 * v < 0.005) printf(" %8.1e%%", 100 * v);
  else printf(" %8.2f%%", 100 * v);
}

/* Record i's label: labels[i], else r's record i. */
static const char *record_label(const fit_run *r, const char *const *labels, int i) {
  return labels ? labels[i] : wb_record_label(wb_dataset_record(r->data, i));
}

void fit_print_errors(const fit_run *r, int nrec, const char *const *labels,
                      const fit_errors *err) {
  printf("normalized RMSE (RMSE / half the reference amplitude); F_z normal to the wing,\n"
         "vertical = global vertical force of both wings summed:\n");
  printf("  %-40s %9s %9s %9s %9s\n", "record", "Fz train", "Fz valid", "vert train",
         "vert valid");
  for (int i = 0; i <= nrec; i++) {
    if (i == nrec && nrec == 1) break;
    printf("  %-40s", i == nrec ? "all records (pooled)" : record_label(r, labels, i));
    fit_print_percent(err[i].fz[0]);
    fit_print_percent(err[i].fz[1]);
    fit_print_percent(err[i].vertical[0]);
    fit_print_percent(err[i].vertical[1]);
    putchar('\n');
  }
  const fit_errors *all = &err[nrec];
  if (!isnan(all->k_xz[0])) {
    printf("global force quality K = (|dF_x| + |dF_z|) / (|F_x| + |F_z|) (QSM-insects' "
           "metric, pooled): train");
    fit_print_percent(all->k_xz[0]);
    printf(", validation");
    fit_print_percent(all->k_xz[1]);
    putchar('\n');
  }
}

static cJSON *errors_json(const fit_errors *e) {
  cJSON *o = cJSON_CreateObject();
  if (!o) return NULL;
  fit_add_number(o, "fz_train", e->fz[0]);
  fit_add_number(o, "fz_validation", e->fz[1]);
  fit_add_number(o, "vertical_train", e->vertical[0]);
  fit_add_number(o, "vertical_validation", e->vertical[1]);
  fit_add_number(o, "global_x_train", e->gx[0]);
  fit_add_number(o, "global_x_validation", e->gx[1]);
  fit_add_number(o, "global_y_train", e->gy[0]);
  fit_add_number(o, "global_y_validation", e->gy[1]);
  fit_add_number(o, "k_xz_train", e->k_xz[0]);
  fit_add_number(o, "k_xz_validation", e->k_xz[1]);
  return o;
}

/* The report as JSON: fit figures, errors per record and pooled, every
 * coefficient with its standard error and status, the sanity figures. */
cJSON *fit_report_json(const fit_run *r, const wb_fit *w, double lambda, int info, int nrec,
                       const char *const *labels, const fit_errors *err,
                       const wb_fit_sanity *san) {
  const wb_model *m = r->model;
  const int nb = wb_model_beta_count(m), nx = nb + wb_model_gamma_count(m);
  cJSON *root = cJSON_CreateObject();
  if (!root) return NULL;
  cJSON_AddStringToObject(root, "program", "wingbeat fit " WB_VERSION_STRING);
  cJSON_AddStringToObject(root, "model_kind", wb_model_kind_name(wb_model_kind_of(m)));
  cJSON_AddStringToObject(root, "model_file", r->model_path);
  cJSON_AddStringToObject(root, "init", r->init_path);
  cJSON_AddStringToObject(root, "mode", wb_cli_mode_name(wb_qsm_mode_of(r->qsm[0])));
  cJSON_AddNumberToObject(root, "lambda", lambda);
  cJSON_AddNumberToObject(root, "iterations", wb_fit_iterations(w));
  cJSON_AddStringToObject(root, "converged_by", wb_fit_info_name(info));
  cJSON_AddNumberToObject(root, "cost", wb_fit_cost(w));
  cJSON_AddNumberToObject(root, "training_rmse_N", sqrt(wb_fit_mse(w)));
  cJSON_AddStringToObject(root, "error_metric",
                          "RMSE / half the reference amplitude; fz: normal to the wing, "
                          "vertical: global vertical force of both wings summed");
  cJSON *recs = cJSON_AddArrayToObject(root, "records");
  for (int i = 0; recs && i < nrec; i++) {
    cJSON *e = errors_json(&err[i]);
    if (!e) break;
    cJSON_AddStringToObject(e, "record", record_label(r, labels, i));
    cJSON_AddItemToArray(recs, e);
  }
  cJSON_AddItemToObject(root, "pooled", errors_json(&err[nrec]));
  const double *x = wb_fit_x(w);
  cJSON *coefs = cJSON_AddArrayToObject(root, "coefficients");
  for (int k = 0; coefs && k < nx; k++) {
    cJSON *c = cJSON_CreateObject();
    if (!c) break;
    const int s = wb_fit_status_of(w, k);
    const double sd = k < nb ? wb_model_beta_sigma(m)[k] : wb_model_gamma_sigma(m)[k - nb];
    cJSON_AddStringToObject(c, "kind", k < nb ? "beta" : "gamma");
    cJSON_AddStringToObject(c, "name", fit_coef_name(m, k));
    cJSON_AddNumberToObject(c, "value", x[k]);
    fit_add_number(c, "sigma", sd);
    cJSON_AddStringToObject(c, "status", s == 1 ? "fitted" : s == 2 ? "held" : "not fitted");
    cJSON_AddBoolToObject(c, "at_bound", s == 1 && wb_fit_at_bound(w, k));
    cJSON_AddItemToArray(coefs, c);
  }
  if (san) {
    cJSON *o = cJSON_AddObjectToObject(root, "sanity");
    if (o) {
      cJSON_AddNumberToObject(o, "cl_peak", san->cl_peak);
      cJSON_AddNumberToObject(o, "cl_peak_deg", san->cl_peak_deg);
      cJSON_AddNumberToObject(o, "cd90", san->cd90);
      cJSON_AddNumberToObject(o, "c_rot", san->c_rot);
      cJSON_AddNumberToObject(o, "reynolds", san->re);
      fit_add_number(o, "cl_peak_at_re", san->re > 0.0 ? san->cl_peak_re : NAN);
      fit_add_number(o, "cd90_at_re", san->re > 0.0 ? san->cd90_re : NAN);
      fit_add_number(o, "c_rot_at_re", san->re > 0.0 ? san->c_rot_re : NAN);
      fit_add_number(o, "axis_fraction", r->axis[0] >= 0.0 ? r->axis[0] : NAN);
    }
  }
  return root;
}

/* Per wingbeat of the dataset: F_z and the global components, NaN where
 * not available. */
typedef struct wingbeat_errors {
  double fz, g[3];
} wingbeat_errors;

static const char *split_name(unsigned char flag) {
  return flag == 0 ? "train" : flag == 1 ? "validation" : "left out";
}

static cJSON *score_json(const fit_run *r, const fit_errors *err, const wingbeat_errors *we) {
  cJSON *root = cJSON_CreateObject();
  if (!root) return NULL;
  cJSON_AddStringToObject(root, "program", "wingbeat fit --score " WB_VERSION_STRING);
  cJSON_AddStringToObject(root, "model_kind", wb_model_kind_name(wb_model_kind_of(r->model)));
  cJSON_AddStringToObject(root, "model_file", r->model_path);
  cJSON_AddStringToObject(root, "coefficients", r->init_path);
  cJSON_AddStringToObject(root, "mode", wb_cli_mode_name(wb_qsm_mode_of(r->qsm[0])));
  cJSON_AddStringToObject(root, "error_metric",
                          "RMSE / half the reference amplitude; fz: normal to the wing, "
                          "vertical: global vertical force of both wings summed, global_x, "
                          "global_y: the other global components of both wings summed; "
                          "train: the wingbeats scored unless a split is given");
  cJSON *recs = cJSON_AddArrayToObject(root, "records");
  const int nwb = wb_dataset_wingbeat_count(r->data);
  for (int i = 0; recs && i < r->nrec; i++) {
    cJSON *e = errors_json(&err[i]);
    if (!e) break;
    cJSON_AddStringToObject(e, "record", wb_record_label(wb_dataset_record(r->data, i)));
    cJSON *wbs = cJSON_AddArrayToObject(e, "wingbeats");
    for (int k = 0; wbs && k < nwb; k++) {
      int rec;
      size_t b, end;
      if (wb_dataset_wingbeat(r->data, k, &rec, &b, &end, NULL) != WB_OK || rec != i) continue;
      cJSON *o = cJSON_CreateObject();
      if (!o) break;
      cJSON_AddNumberToObject(o, "wingbeat", (double)fit_wingbeat_index(wb_dataset_record(r->data, i), b));
      cJSON_AddNumberToObject(o, "dataset_wingbeat", k);
      cJSON_AddStringToObject(o, "split", split_name(r->flag[k]));
      fit_add_number(o, "fz", we[k].fz);
      fit_add_number(o, "global_x", we[k].g[0]);
      fit_add_number(o, "global_y", we[k].g[1]);
      fit_add_number(o, "vertical", we[k].g[2]);
      cJSON_AddItemToArray(wbs, o);
    }
    cJSON_AddItemToArray(recs, e);
  }
  cJSON_AddItemToObject(root, "pooled", errors_json(&err[r->nrec]));
  return root;
}

/* --score: the fit's report metrics (errors_of, the same as after a fit)
 * for the coefficients loaded as the start, without fitting; then per
 * wingbeat. */
wb_status fit_score(const options *opt, fit_run *r, wb_context *ctx) {
  const int nb = wb_model_beta_count(r->model), nx = nb + wb_model_gamma_count(r->model);
  const int nwb = wb_dataset_wingbeat_count(r->data);
  double *x = malloc(sizeof(double) * (size_t)(nx + 1));
  fit_errors *err = calloc((size_t)r->nrec + 1, sizeof *err);
  wingbeat_errors *we = malloc(sizeof *we * (size_t)nwb);
  double *fz = malloc(sizeof(double) * (size_t)(wb_fit_problem_wingbeat_count(r->all) + 1));
  unsigned char *one = malloc((size_t)nwb);
  wb_status st = WB_OK;
  if (!x || !err || !we || !fz || !one) st = wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  if (st == WB_OK) {
    memcpy(x, wb_model_beta(r->model), sizeof(double) * (size_t)nb);
    memcpy(x + nb, wb_model_gamma(r->model), sizeof(double) * (size_t)(nx - nb));
    printf("score: %s model (%s), coefficients %s, %d records, %d wingbeats (%d samples)%s\n",
           wb_model_kind_name(wb_model_kind_of(r->model)), wb_cli_mode_name(opt->mode),
           r->init_path, r->nrec, nwb, wb_fit_problem_sample_count(r->all),
           r->valid ? "" : "; 'train' columns: every wingbeat");
    for (int i = 0; i <= r->nrec; i++) fit_errors_of(r, x, i < r->nrec ? i : -1, &err[i]);
    fit_print_errors(r, r->nrec, NULL, err);
    printf("  %-40s %9s %9s %9s %9s\n", "global force x and y components", "x train",
           "y train", "x valid", "y valid");
    for (int i = 0; i <= r->nrec; i++) {
      if (i == r->nrec && r->nrec == 1) break;
      printf("  %-40s", i < r->nrec ? wb_record_label(wb_dataset_record(r->data, i))
                                    : "all records (pooled)");
      fit_print_percent(err[i].gx[0]);
      fit_print_percent(err[i].gy[0]);
      fit_print_percent(err[i].gx[1]);
      fit_print_percent(err[i].gy[1]);
      putchar('\n');
    }
    st = wb_fit_problem_wingbeat_errors(r->all, x, fz, ctx);
  }
  if (st == WB_OK) {
    wb_context *quiet = wb_context_create(0);
    memset(one, 1, (size_t)nwb);
    printf("per wingbeat:\n  %-40s %8s %-10s %9s %9s %9s %9s\n", "record", "wingbeat", "split",
           "Fz", "global x", "global y", "vertical");
    for (int k = 0; k < nwb && st == WB_OK; k++) {
      int rec;
      size_t b, end;
      st = wb_dataset_wingbeat(r->data, k, &rec, &b, &end, ctx);
      if (st != WB_OK) break;
      we[k].fz = k < wb_fit_problem_wingbeat_count(r->all) ? fz[k] : NAN;
      one[k] = 0;
      if (wb_fit_global_error(r->qsm, r->data, x, one, 0, rec, we[k].g, quiet) != WB_OK)
        we[k].g[0] = we[k].g[1] = we[k].g[2] = NAN;
      one[k] = 1;
      const wb_record *R = wb_dataset_record(r->data, rec);
      printf("  %-40s %8ld %-10s", wb_record_label(R), fit_wingbeat_index(R, b),
             split_name(r->flag[k]));
      fit_print_percent(we[k].fz);
      for (int c = 0; c < 3; c++) fit_print_percent(we[k].g[c]);
      putchar('\n');
    }
    wb_context_destroy(quiet);
  }
  phase_report *pr = st == WB_OK ? malloc(sizeof *pr) : NULL;
  if (st == WB_OK && !pr) st = wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  if (st == WB_OK) st = fit_phase_errors_of(r, x, opt->phase_bins, pr, ctx);
  if (st == WB_OK) fit_print_phase_errors(pr);
  if (st == WB_OK && opt->json) {
    cJSON *rep = score_json(r, err, we);
    if (rep) cJSON_AddItemToObject(rep, "phase_error", fit_phase_json(pr));
    st = wb_cli_write_json(opt->json, rep, ctx);
  }
  int rendered = 0, global = 0;
  if (st == WB_OK && opt->plot) st = fit_plots(opt->plot, r, x, pr, &rendered, &global, ctx);
  if (st == WB_OK) st = wb_output_commit_all(ctx);
  if (st == WB_OK) {
    if (opt->json) printf("wrote %s\n", opt->json);
    if (opt->plot) fit_plot_report(opt->plot, rendered, global);
  }
  free(pr);
  free(x);
  free(err);
  free(we);
  free(fz);
  free(one);
  return st;
}

wb_status fit_plots(const char *image, const fit_run *r, const double *x, const phase_report *pr,
                    int *rendered, int *global, wb_context *ctx) {
  int rendered_phase = 0, rendered_global = 0;
  *global = 0;
  wb_status st = fit_plot(image, r, x, rendered, ctx);
  if (st == WB_OK) st = fit_phase_plot(image, pr, &rendered_phase, ctx);
  if (st == WB_OK) st = fit_global_plot(image, r, x, global, &rendered_global, ctx);
  return st;
}
