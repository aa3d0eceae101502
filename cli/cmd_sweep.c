/* wingbeat sweep: one evaluation or optimization per point of a sweep file
 * (wingbeat/sweep.h; format in README "Sweep file"), serially, on --jobs
 * threads, or across processes under mpirun; one CSV row per point in
 * point order and a JSON summary. Stopped, it resumes from OUT.csv.partial
 * when run again with the same command. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "cli_common.h"
#include "cli_mpi.h"
#include "wingbeat/sweep.h"

static const char SWEEP_SUMMARY[] =
    "Runs a sweep file (README \"Sweep file\"): the task (eval or optimize) at every\n"
    "point of the swept parameters, one CSV row per point in point order, and a\n"
    "JSON summary.";
static const char SWEEP_DETAILS[] =
    "--out defaults to NAME.csv and --summary to NAME.json in the current\n"
    "directory, NAME the sweep file's name without .ini. Rows are written to\n"
    "OUT.csv.partial as they complete; OUT.csv appears when every point has a\n"
    "row. Stopped at any moment, the same command resumes: the points already\n"
    "in OUT.csv.partial are kept and only the missing ones run. A point that\n"
    "fails (a bad parameter value, a solver failure) is a row with status\n"
    "`error` or `failed` and the reason in its message column.\n"
    "\n"
    "--jobs N runs N points at a time on threads (Ipopt solves take turns).\n"
    "Under `mpirun -np N wingbeat sweep ...` rank 0 hands out the points one\n"
    "at a time to the ranks that ask and runs points itself between the\n"
    "answers.\n"
    "Progress is shown on a terminal.\n"
    "Exit status: 0 every point has a row (failed points included), 1 failure,\n"
    "2 bad usage.";

typedef struct options {
  const char *out, *summary, *jobs;
} options;

/* ---- progress ------------------------------------------------------------------------------- */

typedef struct progress {
  int tty;
  double t0, last;
  long resumed;
} progress;

static void on_progress(long written, long points, void *user) {
  progress *p = user;
  const double t = wb_cli_now();
  if (!p->tty || (t - p->last < 0.2 && written < points)) return;
  p->last = t;
  const long run = written - p->resumed;
  const double rate = run > 0 ? (t - p->t0) / (double)run : 0.0;
  fprintf(stderr, "\r  sweep: %ld/%ld points (%.1f %%), %.0f s, about %.0f s left   ", written,
          points, 100.0 * (double)written / (double)points, t - p->t0,
          rate * (double)(points - written));
  if (written == points) fprintf(stderr, "\n");
}

/* ---- summary ------------------------------------------------------------------------------- */

static wb_status write_summary(const char *path, const wb_sweep *s, const char *csv,
                               const wb_sweep_totals *t, int jobs, int ranks, double wall,
                               wb_context *ctx) {
  cJSON *root = cJSON_CreateObject();
  int maximize;
  const char *objective = wb_sweep_objective(s, &maximize);
  cJSON_AddStringToObject(root, "sweep", wb_sweep_path(s));
  cJSON_AddStringToObject(root, "task", wb_sweep_task(s));
  cJSON_AddStringToObject(root, "csv", csv);
  cJSON *params = cJSON_AddArrayToObject(root, "parameters");
  for (int j = 0; j < wb_sweep_parameter_count(s); j++)
    cJSON_AddItemToArray(params, cJSON_CreateString(wb_sweep_parameter_name(s, j)));
  cJSON_AddNumberToObject(root, "points", (double)t->points);
  cJSON_AddNumberToObject(root, "resumed", (double)t->resumed);
  cJSON_AddNumberToObject(root, "succeeded", (double)t->succeeded);
  cJSON_AddNumberToObject(root, "failed", (double)t->failed);
  cJSON *best = cJSON_AddObjectToObject(root, "best");
  cJSON_AddStringToObject(best, "objective_quantity", objective);
  cJSON_AddStringToObject(best, "sense", maximize ? "maximize" : "minimize");
  if (t->best_point >= 0) {
    cJSON_AddNumberToObject(best, "point", (double)t->best_point);
    cJSON_AddNumberToObject(best, "objective", t->best_objective);
    const int np = wb_sweep_parameter_count(s);
    double *v = malloc((size_t)np * sizeof *v);
    if (v && wb_sweep_point_values(s, t->best_point, v, ctx) == WB_OK) {
      cJSON *values = cJSON_AddObjectToObject(best, "values");
      for (int j = 0; j < np; j++) cJSON_AddNumberToObject(values, wb_sweep_parameter_name(s, j), v[j]);
    }
    free(v);
  }
  cJSON_AddNumberToObject(root, "evaluations", (double)t->evaluations);
  cJSON_AddNumberToObject(root, "jobs", jobs);
  cJSON_AddNumberToObject(root, "ranks", ranks);
  cJSON_AddNumberToObject(root, "wall_time_s", wall);
  cJSON_AddNumberToObject(root, "point_time_s", t->point_time);
  return wb_cli_write_json(path, root, ctx);
}

/* NAME.EXT in the current directory for the sweep file .../NAME.ini. */
static void default_name(const char *spec, const char *ext, char *out, size_t n) {
  const char *base = strrchr(spec, '/');
  base = base ? base + 1 : spec;
  size_t len = strlen(base);
  if (len > 4 && strcmp(base + len - 4, ".ini") == 0) len -= 4;
  snprintf(out, n, "%.*s%s", (int)len, base, ext);
}

/* ---- command -------------------------------------------------------------------------------- */

/* Runs the points and writes the outputs; rank 0 only reports. */
static wb_status sweep(const wb_sweep *s, const char *csv, const char *summary, int jobs,
                       wb_context *ctx) {
  const int rank = wb_cli_mpi_rank(), ranks = wb_cli_mpi_size();
  wb_sweep_writer *w = NULL;
  wb_status st = rank == 0 ? wb_output_check(summary, ctx) : WB_OK;
  if (st == WB_OK && rank == 0) st = wb_sweep_writer_open(s, csv, &w, ctx);
  if (!wb_cli_mpi_all(st == WB_OK)) return st != WB_OK ? st : WB_ERR_IO;
  wb_sweep_totals t;
  wb_sweep_writer_totals(w, &t);
  progress pr = {rank == 0 && isatty(fileno(stderr)), wb_cli_now(), 0.0, t.resumed};
  if (pr.tty && t.resumed)
    fprintf(stderr, "wingbeat sweep: resuming %s.partial: %ld of %ld points done\n", csv, t.resumed,
            t.points);
#ifdef WB_HAVE_MPI
  if (ranks > 1)
    st = wb_cli_mpi_sweep(s, w, on_progress, &pr, ctx);
  else
#endif
    st = wb_sweep_run(s, w, jobs, on_progress, &pr, ctx);
  if (rank == 0 && st == WB_OK) st = wb_sweep_writer_finish(w, ctx);
  wb_sweep_writer_totals(w, &t);
  const double wall = wb_cli_now() - pr.t0;
  wb_sweep_writer_destroy(w);
  if (rank != 0 || st != WB_OK) return st;
  st = write_summary(summary, s, csv, &t, jobs, ranks, wall, ctx);
  if (st != WB_OK) return st;
  printf("sweep %s: %ld points (%ld resumed), %ld ok, %ld failed; %.3f s on %d %s\n",
         wb_sweep_path(s), t.points, t.resumed, t.succeeded, t.failed, wall,
         ranks > 1 ? ranks : jobs, ranks > 1 ? "ranks" : jobs > 1 ? "threads" : "thread");
  if (t.best_point >= 0) {
    int maximize;
    const char *objective = wb_sweep_objective(s, &maximize);
    printf("best          point %ld: %s %s = %.10g\n", t.best_point,
           maximize ? "maximum" : "minimum", objective, t.best_objective);
  }
  printf("wrote %s\nwrote %s\n", csv, summary);
  return WB_OK;
}

int wb_cmd_sweep(int argc, char **argv) {
  options opt = {0};
  const wb_cli_option table[] = {
      {"out", "OUT.csv", "one row per point (default: NAME.csv)", &opt.out, NULL},
      {"summary", "S.json", "JSON summary (default: NAME.json)", &opt.summary, NULL},
      {"jobs", "N", "points run at a time on threads (default 1)", &opt.jobs, NULL},
      {NULL, NULL, NULL, NULL, NULL}};
  const wb_cli_command cmd = {"sweep", SWEEP_SUMMARY, SWEEP_DETAILS, table};
  const char *spec = NULL;
  if (wb_cli_take_positional(&cmd, &argc, argv, "sweep file", &spec)) return WB_EXIT_USAGE;
  int rc = wb_cli_parse(&cmd, argc, argv);
  if (rc != WB_CLI_CONTINUE) return rc;
  if (!spec) return wb_cli_usage_error(&cmd, "no sweep file given (usage: wingbeat sweep SPEC.ini)");
  int jobs = 1;
  if (opt.jobs && wb_cli_int(&cmd, "jobs", opt.jobs, 1, 4096, &jobs)) return WB_EXIT_USAGE;
  if ((opt.out && !*opt.out) || (opt.summary && !*opt.summary))
    return wb_cli_usage_error(&cmd, "empty output file name");
  char csv[1024], summary[1024];
  if (opt.out)
    snprintf(csv, sizeof csv, "%s", opt.out);
  else
    default_name(spec, ".csv", csv, sizeof csv);
  if (opt.summary)
    snprintf(summary, sizeof summary, "%s", opt.summary);
  else
    default_name(spec, ".json", summary, sizeof summary);
  if (strcmp(csv, summary) == 0) return wb_cli_usage_error(&cmd, "--out and --summary name the same file");

  const int ranks = wb_cli_mpi_begin();
  if (ranks > 1 && jobs > 1) {
    wb_cli_mpi_end();
    return wb_cli_usage_error(&cmd, "--jobs with mpirun: start one rank per core instead");
  }
  wb_context *ctx = wb_cli_context(&cmd, 0);
  wb_sweep *s = NULL;
  wb_status st = ctx ? wb_sweep_read(spec, &s, ctx) : WB_ERR_NOMEM;
  if (wb_cli_mpi_all(st == WB_OK)) st = sweep(s, csv, summary, jobs, ctx);
  wb_sweep_destroy(s);
  if (wb_cli_mpi_rank() != 0) { /* rank 0 reports for all */
    wb_context_destroy(ctx);
    wb_cli_mpi_end();
    return st == WB_OK ? WB_EXIT_OK : WB_EXIT_FAILURE;
  }
  rc = ctx ? wb_cli_finish(&cmd, st, ctx) : WB_EXIT_FAILURE;
  wb_cli_mpi_end();
  return rc;
}
