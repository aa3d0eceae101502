/* Private to the `wingbeat fit` command (cmd_fit.c, fit_split.c,
 * fit_output.c): its options, the state of one run, and what its files
 * give each other. */
#ifndef WB_CLI_FIT_CLI_H
#define WB_CLI_FIT_CLI_H

#include <cjson/cJSON.h>

#include "wingbeat/fit.h"
#include "wingbeat/io.h"
#include "wingbeat/qsm.h"
#include "wingbeat/record.h"

typedef struct options {
  const char *model, *init, *validate, *lambda, *method, *out, *plot, *seed, *insect,
      *max_iter, *train_wb, *valid_wb, *json, *mode_name, *starts_text, *score, *valid_rec,
      *prior, *freeze, *phase_bins_text, *target, *block_rows_text,
      *coarse_text, *memory_limit_text;
  int leave_one_out, balance; /* flags */
  int phase_bins;             /* from phase_bins_text */
  wb_qsm_mode mode; /* from mode_name */
  int starts;       /* from starts_text */
  int block_rows;   /* from block_rows_text (0: the dense path) */
  double memory_limit; /* bytes, from memory_limit_text (else half the physical memory) */
  int coarse;       /* from coarse_text (−1: the library's default) */
  int rank, ranks;  /* under mpirun: this process and their number (else 0, 1) */
  int ndata;        /* records over every rank (record i on rank i mod ranks) */
} options;

typedef struct fit_run {
  wb_model *model;
  wb_dataset *data;
  int nrec;
  wb_qsm **qsm;
  double *axis; /* per record: feathering axis fraction, or −1 */
  wb_fit_problem *all, *train, *valid; /* F_z normal to the wing: the reports */
  /* --target global: the global force vector's samples, which are fitted
   * (NULL: the F_z problems are) */
  wb_fit_problem *gall, *gtrain, *gvalid;
  unsigned char *flag; /* per dataset wingbeat: 0 training, 1 validation, 2 left out */
  char model_path[512], init_path[512];
} fit_run;

/* The problems a fit solves: the global target's, else F_z's. */
static inline const wb_fit_problem *fit_train(const fit_run *r) { return r->gall ? r->gtrain : r->train; }
static inline const wb_fit_problem *fit_valid(const fit_run *r) { return r->gall ? r->gvalid : r->valid; }

/* ---- splits (fit_split.c) ----------------------------------------------------------------- */

/* Index within its record of the wingbeat that begins at row b. */
long fit_wingbeat_index(const wb_record *R, size_t b);
wb_status fit_list_split(const options *opt, fit_run *r, int nwb, wb_context *ctx);
wb_status fit_record_split(const options *opt, fit_run *r, int nwb, wb_context *ctx);
wb_status fit_make_subsets(fit_run *r, int validation, wb_context *ctx);
wb_status fit_hold_out_record(fit_run *r, int q, wb_context *ctx);

/* ---- outputs (fit_output.c) --------------------------------------------------------------- */

/* The paper's normalized RMSE of one record (or of all, pooled): F_z normal
 * to the wing and the global vertical force of both wings, each on the
 * training [0] and validation [1] wingbeats; NaN when not available (no
 * validation split, no global reference columns). */
typedef struct fit_errors {
  double fz[2], vertical[2], gx[2], gy[2]; /* vertical: the global z component */
  double k_xz[2]; /* QSM-insects' K: relative L2 of the global x and z force */
} fit_errors;

#define DEFAULT_PHASE_BINS 20

/* The training [0] and, with a split, validation [1] errors by phase;
 * valid[s] = 0 where not computed. */
typedef struct phase_report {
  wb_fit_phase_error e[2];
  int valid[2];
} phase_report;

const char *fit_coef_name(const wb_model *m, int k);
wb_status fit_provenance(wb_model *m, int ndata, const char *const *data, double lambda,
                         const wb_fit *w, double nrmse, const char *method, int info,
                         wb_context *ctx);
/* --plot: reference against fitted F_z (a parity plot above 20,000
 * samples), the error by phase beside it (IMAGE-phase.png) and, when a
 * record has a global reference force, the global force plot
 * (IMAGE-global.png, fit_global_plot.c; *global: its layout, 0 when not
 * written); *rendered: the
 * main image was rendered. */
wb_status fit_plots(const char *image, const fit_run *r, const double *x, const phase_report *pr,
                    int *rendered, int *global, wb_context *ctx);
void fit_plot_report(const char *image, int rendered, int global);
/* Renders image from the staged script and data when gnuplot is on PATH
 * (*rendered), then commits (or, after a failure st, aborts) the two. */
wb_status fit_render(const char *image, wb_output *dat, wb_output *script, wb_status st,
                     int *rendered, wb_context *ctx);

/* ---- the global force plot (fit_global_plot.c) -------------------------------------------- */

/* Whether `records` records of `rows` rows in all get one panel row each
 * (1) or a parity plot (0). */
int fit_global_layout_panels(int records, long rows);
/* IMAGE-global.png (.gp, .dat): the global vertical and horizontal force of
 * the records with a reference, QSM against it, with the terms' parts by
 * mechanism; *written 1 for panels by record, 2 for the parity plot, 0
 * when no record has a reference (nothing written). */
wb_status fit_global_plot(const char *image, const fit_run *r, const double *x, int *written,
                          int *rendered, wb_context *ctx);
void fit_add_number(cJSON *o, const char *key, double v);
wb_status fit_phase_errors_of(const fit_run *r, const double *x, int bins, phase_report *pr,
                              wb_context *ctx);
void fit_print_phase_errors(const phase_report *pr);
cJSON *fit_phase_json(const phase_report *pr);
void fit_errors_of(const fit_run *r, const double *x, int record, fit_errors *e);
void fit_print_percent(double v);
/* err: nrec records, then pooled; labels NULL: r's records (nrec = r->nrec). */
void fit_print_errors(const fit_run *r, int nrec, const char *const *labels,
                      const fit_errors *err);
/* err and labels as fit_print_errors. */
cJSON *fit_report_json(const fit_run *r, const wb_fit *w, double lambda, int info, int nrec,
                       const char *const *labels, const fit_errors *err,
                       const wb_fit_sanity *san);
wb_status fit_score(const options *opt, fit_run *r, wb_context *ctx);

#endif
