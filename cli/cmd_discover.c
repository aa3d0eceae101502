/* wingbeat discover: ridge recursive elimination over the App. C candidate
 * library (wingbeat/discover.h), starting from the conventional QSM: the
 * ranked survivors with their stability over seeds (CSV), a JSON run
 * record, the training/validation error against the number of candidates
 * (the paper's Fig. 5; gnuplot), the random-model baseline (Fig. 7c), and
 * optionally the model file with the chosen candidates as extra terms. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "cli_common.h"
#include "cli_mpi.h"
#include "wingbeat/discover.h"
#include "wingbeat/record.h"


#define MAX_FILES 256
#define EXPORT_TERMS 24 /* the paper's random models hold 24 candidates */
/* --export-max-correlation: survivors correlated with a better-ranked kept
 * one at |r| >= this are left out of the export (1: none). 0.95 measured
 * best of 0.9, 0.95, 0.98, 0.99 and 1 on the prediction of test kinematics
 * (README "The paper's evaluation on the synthetic truth") */
#define EXPORT_MAX_CORRELATION 0.95

static const char DISCOVER_SUMMARY[] =
    "Finds the kinematic functions the conventional QSM misses: ridge recursive\n"
    "elimination over the candidate library of the paper's App. C, with the\n"
    "conventional terms in the regression, repeated over several seeds.";
static const char DISCOVER_DETAILS[] =
    "--data takes flight records with reference forces right_Fz_N: one or\n"
    "more files after --data, repeated --data options, or comma-separated.\n"
    "The wing and air come from --insect, else the first record's insect\n"
    "metadata and rho_kg_m3 / nu_m2_s (all records must name the same insect);\n"
    "rows in the first T/8 of a non-periodic record (frozen Wagner history)\n"
    "and wingbeats before transient_s are left out.\n"
    "--synthetic N instead draws N wingbeats of the insect's kinematics with\n"
    "randomly perturbed waveform parameters, targets the conventional QSM's\n"
    "own F_z plus the terms of --plant (development and CI).\n"
    "--groups G splits the rows into G groups of whole wingbeats (a record's\n"
    "wingbeat, or a synthetic one), a random half of which trains each\n"
    "regression while the rest selects lambda; --split-rows draws each row's\n"
    "group instead (README \"Seed stability\").\n"
    "--max-candidates N keeps an evenly spread subset of the library (reduced\n"
    "runs). The discovery point is p_tc of the QSM's representative points.\n"
    "--lagged adds the 222 lagged candidates (a component of omega_w or v_w\n"
    "at t - T/8, alone or times one present element; wingbeat/candidates.h);\n"
    "with --max-candidates N, N present candidates are spread and every lagged\n"
    "one is kept. --plant-lagged adds omega_w,y(t-T/8)*sign(a_w,x)sqrt(|a_w,x|)\n"
    "(the rotational Wagner effect's lagged half) to the synthetic targets.\n"
    "The text output and run.json (\"equation\") give the discovered model,\n"
    "F_z = intercept + conventional features + the exported candidates, with\n"
    "ridge coefficients converted from the standardized columns to SI.\n"
    "\n"
    "--out DIR writes ranked.csv (rank,id,name,importance,stability; names\n"
    "quoted: they hold commas), run.json,\n"
    "error-vs-count.dat/.gp and, with gnuplot on PATH, error-vs-count.png.\n"
    "--export FILE writes the model file (--model's sections, or [model] for a\n"
    "shipped model) with an [extra_terms] section of the top 24 survivors\n"
    "(twins screened out, below):\n"
    "one term e<id> with one coefficient e<id> each, F_z += beta g(state) at\n"
    "the discovery point, which `wingbeat fit --model FILE` fits and\n"
    "`wingbeat eval --model FILE` evaluates (README \"Extra terms\").\n"
    "--export-max-correlation R (0 < R <= 1, default 0.95; 1: no screening) leaves\n"
    "out of the export, the equation and the chosen baseline model every\n"
    "survivor whose correlation over all rows with a better-ranked exported\n"
    "one is R or more in magnitude (near-collinear twins, e.g. |omega_w,y|\n"
    "against |omega_w|), and takes the next; the text output and run.json\n"
    "(\"export\") name each one left out, the one it twins and their\n"
    "correlation. The same rule merges twins into classes for the seed\n"
    "stability (\"survivor_classes_kept_by_every_seed\").\n"
    "run.json (\"seed_exports\") lists every seed's exported survivors, so that\n"
    "the seeds' models can be compared by what they predict as well as by their\n"
    "membership; --export-seeds also writes seed K's model file beside FILE,\n"
    "named FILE with \".seedK\" before its extension (K = 2..N).\n"
    "\n"
    "Exit status: 0 success, 1 failure, 2 bad usage.";

typedef struct options {
  const char *model, *data, *insect, *keep, *seeds, *out, *exportf, *synthetic, *maxc,
      *steps, *baseline, *plant, *groups, *max_corr;
  int signed_importance, quiet, lagged, plant_lagged, split_rows, export_seeds;
} options;

/* The planted lagged mechanism of --plant-lagged: the rotational Wagner
 * effect's lagged half (Sec. III, App. D), ω_w,y(t_eq) sign(a_w,x) √|a_w,x|. */
static const char PLANTED_LAGGED[] = "omega_w,y(t-T/8)*sign(a_w,x)sqrt(|a_w,x|)";

/* The synthetic wingbeats; under mpirun every rank draws them all (the
 * serial run's draws) and keeps wingbeat b when b mod ranks is its rank. */
static wb_status synthetic_rows(wb_discover_data *d, wb_qsm *q, const wb_cli_setup *s,
                                int beats, int steps, const wb_candidates *c, int plant,
                                int plant_lagged, wb_context *ctx) {
  const int rank = wb_cli_mpi_rank(), ranks = wb_cli_mpi_size();
  wb_kinematics *k = wb_kinematics_copy(s->kinematics);
  int np = wb_kinematics_param_count(k);
  double *p0 = malloc(sizeof *p0 * (size_t)np), *p = malloc(sizeof *p * (size_t)np);
  double *y = malloc(sizeof *y * (size_t)steps), *t = malloc(sizeof *t * (size_t)steps);
  wb_wing_state_table *T = wb_wing_state_table_create(steps, ctx);
  wb_status st = k && p0 && p && y && t && T ? WB_OK : WB_ERR_NOMEM;
  if (st == WB_OK) wb_kinematics_get_params(k, p0);
  for (int b = 0; b < beats && st == WB_OK; b++) {
    for (int i = 0; i < np; i++) {
      double lo, hi;
      wb_kinematics_param_bounds(k, i, &lo, &hi);
      p[i] = p0[i];
      if (i > 0) {
        /* scale, then shift, one draw per statement: the operands of + are
         * evaluated in an unspecified order (gcc and clang differ) */
        const double u_scale = 2.0 * wb_rand_uniform(ctx) - 1.0;
        const double u_shift = 2.0 * wb_rand_uniform(ctx) - 1.0;
        p[i] = p0[i] * (1.0 + 0.3 * u_scale) + 0.05 * u_shift;
      }
      if (p[i] < lo) p[i] = lo;
      if (p[i] > hi) p[i] = hi;
    }
    st = wb_kinematics_set_params(k, p, ctx);
    if (st != WB_OK) {
      wb_context_clear(ctx);
      st = wb_kinematics_set_params(k, p0, ctx);
    }
    if (st == WB_OK) st = wb_qsm_eval(q, k, s->insect->hinge, 0.0, steps, NULL, ctx);
    if (st != WB_OK) break;
    const double *fz = wb_qsm_output(q, WB_RIGHT)->Fz;
    double scale = 0.0;
    for (int i = 0; i < steps; i++) scale = fmax(scale, fabs(fz[i]));
    for (int i = 0; i < steps; i++) y[i] = fz[i] + 0.01 * scale * wb_rand_normal(ctx);
    /* planted mechanisms: Table 4's first functions, sized like 10 % of |F_z| */
    static const char *const planted[] = {"sin(alpha_y)*v_b,z*v_b,z", "omega_w,x*v_w,y",
                                          "sin(alpha_y)*omega_w,y*v_w,z"};
    if (plant > 0 || plant_lagged) {
      /* at t_i = i/(N f), the times of the discovery data's elements
       * (wb_discover_data_add_qsm) */
      double e[WB_ELEMENT_COUNT], e_eq[WB_ELEMENT_COUNT];
      const int jl = plant_lagged ? wb_candidates_find(c, PLANTED_LAGGED) : -1;
      const double *pt = wb_qsm_points(q)->tc;
      for (int i = 0; i < steps; i++) t[i] = i / (steps * wb_kinematics_frequency(k));
      st = wb_wing_state_table_build(T, k, WB_RIGHT, s->insect->hinge, 0.0, steps, t, ctx);
      for (int i = 0; i < steps && st == WB_OK; i++) {
        wb_elements_eval(wb_wing_state_table_state(T, i), pt, e, NULL);
        for (int m = 0; m < plant && m < 3; m++) {
          int j = wb_candidates_find(c, planted[m]);
          if (j >= 0) y[i] += 1e-4 * scale * wb_candidates_value(c, j, e, NULL, NULL) * 1e3;
        }
        if (jl >= 0) { /* the same size, its lagged factor at the table's t_eq */
          wb_elements_eval_lagged(wb_wing_state_table_state_eq(T, i), pt, e_eq, NULL);
          y[i] += 0.1 * scale * wb_candidates_value_lagged(c, jl, e, NULL, e_eq, NULL, NULL, NULL);
        }
      }
    }
    if (st == WB_OK && b % ranks == rank)
      st = wb_discover_data_add_qsm(d, q, k, s->insect->hinge, WB_RIGHT, 0.0, steps, y, b, ctx);
  }
  free(p0);
  free(p);
  free(y);
  free(t);
  wb_wing_state_table_destroy(T);
  wb_kinematics_destroy(k);
  return st == WB_ERR_NOMEM ? wb_fail(ctx, st, "out of memory") : st;
}

/* Candidates without a lagged factor (they come first, candidates.h). */
static int present_count(const wb_candidates *c) {
  int n = wb_candidates_count(c);
  while (n > 0 && wb_candidates_lagged(c, n - 1)) n--;
  return n;
}

/* --max-candidates N with --lagged: N present candidates spread evenly
 * (as wb_candidates_spread) and every lagged one, so that a reduced run
 * still holds the lagged mechanisms. */
static wb_candidates *spread_present_keep_lagged(const wb_candidates *all, int n,
                                                 wb_context *ctx) {
  const int np = present_count(all), total = wb_candidates_count(all);
  const int m = n + (total - np);
  int *idx = malloc(sizeof *idx * (size_t)m);
  if (!idx) {
    wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
    return NULL;
  }
  for (int i = 0; i < n; i++) idx[i] = (int)((long)i * np / n);
  for (int j = np; j < total; j++) idx[n + j - np] = j;
  wb_candidates *s = wb_candidates_subset(all, m, idx, ctx);
  free(idx);
  return s;
}

/* ---- the export: seed 1's top survivors, twins screened out ---------------- */

/* Seed 1's survivors walked in rank order through wb_discover_screen at
 * max_r: by[i] the rank index of the kept survivor that screens survivor i
 * out (−1: kept), r[i] their correlation; cand[0..n−1] the first
 * EXPORT_TERMS kept (candidate indices), the last at rank index last. */
typedef struct export_set {
  int n, last;
  int cand[EXPORT_TERMS];
  int *by;
  double *r;
} export_set;

static wb_status export_select(const wb_discover *w, int nc, const wb_discover_result *res,
                               double max_r, export_set *e, wb_context *ctx) {
  const int m = res->count;
  int *cols = calloc((size_t)m + 1, sizeof *cols); /* calloc: m may be 0 */
  e->by = malloc(sizeof *e->by * (size_t)(m + 1));
  e->r = malloc(sizeof *e->r * (size_t)(m + 1));
  wb_status st = cols && e->by && e->r ? WB_OK : wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  for (int i = 0; st == WB_OK && i < m; i++) cols[i] = nc + res->survivor[i];
  if (st == WB_OK) st = wb_discover_screen(w, m, cols, max_r, e->by, e->r, NULL, ctx);
  e->n = 0;
  e->last = -1;
  for (int i = 0; st == WB_OK && i < m && e->n < EXPORT_TERMS; i++)
    if (e->by[i] < 0) {
      e->cand[e->n++] = res->survivor[i];
      e->last = i;
    }
  free(cols);
  return st;
}

static void export_free(export_set *e) {
  free(e->by);
  free(e->r);
}

/* The exported candidates' ids into o as "ids". */
static void export_ids_json(cJSON *o, const export_set *ex, const wb_candidates *C) {
  cJSON *ids = cJSON_AddArrayToObject(o, "ids");
  for (int i = 0; i < ex->n; i++)
    cJSON_AddItemToArray(ids, cJSON_CreateNumber((double)wb_candidates_id(C, ex->cand[i])));
}

/* Every seed's survivors on rank 0 (res[s].survivor and count), sent by
 * the rank that ran the seed (seed s + 1 on rank s mod ranks); collective.
 * The importances and histories stay on their ranks. */
static wb_status gather_survivors(int seeds, wb_discover_result *res, wb_context *ctx) {
  const int rank = wb_cli_mpi_rank(), ranks = wb_cli_mpi_size();
  wb_status st = WB_OK;
  for (int s = 0; s < seeds; s++) {
    const int from = s % ranks;
    if (from == 0 || (rank != 0 && rank != from)) continue;
    if (rank == from) {
      wb_cli_mpi_send(res[s].survivor, sizeof *res[s].survivor * (size_t)res[s].count, 0);
      continue;
    }
    size_t n = 0;
    int *v = wb_cli_mpi_receive(from, &n); /* every message is received, even after a failure */
    if (!v) {
      st = wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
      continue;
    }
    free(res[s].survivor);
    res[s].survivor = v;
    res[s].count = (int)(n / sizeof *v);
  }
  return wb_cli_mpi_agree(st, ctx);
}

/* FILE with ".seedK" before its extension (the last '.' of its last path
 * component, not a leading one), or at its end. */
static wb_status seed_path(const char *file, int seed, char *buf, size_t size, wb_context *ctx) {
  const char *base = strrchr(file, '/');
  base = base ? base + 1 : file;
  const char *dot = strrchr(base, '.');
  if (!dot || dot == base) dot = file + strlen(file);
  const int n = snprintf(buf, size, "%.*s.seed%d%s", (int)(dot - file), file, seed, dot);
  return n >= 0 && (size_t)n < size ? WB_OK
                                    : wb_fail(ctx, WB_ERR_IO, "--export %s: path too long", file);
}

/* The model file of an export: the starting model's sections (its file, or
 * [model] for a shipped one) and an [extra_terms] section of the n
 * candidates cand at the discovery point. */
static wb_status write_export(const char *path, const char *model_path, const wb_model *model,
                              const wb_candidates *C, int n, const int *cand, const double point[3],
                              wb_context *ctx) {
  char line[512];
  wb_output *out = wb_output_open(path, ctx);
  if (!out) return wb_context_status(ctx);
  FILE *f = wb_output_stream(out), *src = NULL;
  if (strncmp(model_path, "embedded:", 9) != 0) src = fopen(model_path, "r");
  if (src) {
    while (fgets(line, sizeof line, src)) fputs(line, f);
    fclose(src);
  } else {
    fprintf(f, "[model]\nkind = %s\nname = %s+discovered\n",
            wb_model_kind_name(wb_model_kind_of(model)), wb_model_name(model));
    if (wb_model_lift_drag(model)) fprintf(f, "force = lift_drag\n");
    fprintf(f, "centre_of_pressure = %s\n", wb_model_centre_of_pressure(model));
    if (strcmp(wb_model_added_mass(model), "app_b") != 0)
      fprintf(f, "added_mass = %s\n", wb_model_added_mass(model));
  }
  wb_status st = wb_extra_terms_write(f, C, n, cand, point, ctx);
  if (st == WB_OK) return wb_output_commit(out, ctx);
  wb_output_abort(out);
  return st;
}

/* Every seed's export (rank 0, after gather_survivors; first: seed 1's):
 * the ids into run.json ("seed_exports"), and with files set each seed's
 * model file from seed 2 on (seed 1's is --export FILE itself). */
static wb_status seed_exports(const wb_discover *w, int nc, int seeds, const wb_discover_result *res,
                              const export_set *first, double max_r, const wb_candidates *C,
                              cJSON *json, const char *file, const char *model_path,
                              const wb_model *model, const double point[3], wb_context *ctx) {
  cJSON *arr = cJSON_AddArrayToObject(json, "seed_exports");
  wb_status st = WB_OK;
  for (int s = 0; st == WB_OK && s < seeds; s++) {
    export_set own = {0, -1, {0}, NULL, NULL};
    const export_set *ex = s == 0 ? first : &own;
    if (s > 0) st = export_select(w, nc, &res[s], max_r, &own, ctx);
    if (st == WB_OK) {
      cJSON *e = cJSON_CreateObject();
      cJSON_AddNumberToObject(e, "seed", s + 1);
      export_ids_json(e, ex, C);
      cJSON_AddItemToArray(arr, e);
    }
    char path[1024];
    if (st == WB_OK && file && s > 0) st = seed_path(file, s + 1, path, sizeof path, ctx);
    if (st == WB_OK && file && s > 0)
      st = write_export(path, model_path, model, C, ex->n, ex->cand, point, ctx);
    export_free(&own);
  }
  return st;
}

/* Seed stability by survivor class: the candidates kept by some seed --
 * seed 1's survivors in rank order, then the others by how many seeds kept
 * them (most first) -- merged by the export's rule (wb_discover_screen at
 * max_r: a screened candidate joins the kept one it twins). *classes: the
 * classes of seed 1's survivors, *every: those of them of which every seed
 * kept a member. Collective under mpirun: every rank has w and the summed
 * counts `kept`, seed 1's survivors come from rank 0 (res[0] there), each
 * rank marks its own seeds' classes. */
static wb_status stability_classes(const wb_discover *w, int nc, int ncand, const long *kept,
                                   int seeds, const wb_discover_result *res, double max_r,
                                   int *classes, int *every, wb_context *ctx) {
  const int rank = wb_cli_mpi_rank(), ranks = wb_cli_mpi_size();
  int k1 = rank == 0 ? res[0].count : 0, nu = 0;
  wb_cli_mpi_broadcast(&k1, sizeof k1, 0);
  int *order = malloc(sizeof *order * (size_t)(ncand + 1));
  int *pos = malloc(sizeof *pos * (size_t)(ncand + 1));
  int *cols = malloc(sizeof *cols * (size_t)(ncand + 1));
  int *by = malloc(sizeof *by * (size_t)(ncand + 1));
  long *count = calloc((size_t)ncand + 1, sizeof *count);
  int *seen = malloc(sizeof *seen * (size_t)(ncand + 1));
  wb_status st = order && pos && cols && by && count && seen
                     ? WB_OK
                     : wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  st = wb_cli_mpi_agree(st, ctx); /* before the broadcast: every rank or none */
  if (st == WB_OK) {
    if (rank == 0) memcpy(order, res[0].survivor, sizeof *order * (size_t)k1);
    wb_cli_mpi_broadcast(order, sizeof *order * (size_t)k1, 0);
    for (int j = 0; j < ncand; j++) pos[j] = -1;
    for (nu = 0; nu < k1; nu++) pos[order[nu]] = nu;
    for (long k = seeds - 1; k > 0; k--) /* the rest, most seeds first */
      for (int j = 0; j < ncand; j++)
        if (kept[j] == k && pos[j] < 0) {
          pos[j] = nu;
          order[nu++] = j;
        }
    for (int a = 0; a < nu; a++) cols[a] = nc + order[a];
    st = wb_discover_screen(w, nu, cols, max_r, by, NULL, NULL, ctx);
  }
  for (int a = 0; a < nu; a++) seen[a] = -1;
  for (int s = rank; st == WB_OK && s < seeds; s += ranks)
    for (int i = 0; i < res[s].count; i++) {
      const int a = pos[res[s].survivor[i]], c = by[a] < 0 ? a : by[a];
      if (seen[c] != s) count[c]++;
      seen[c] = s;
    }
  st = wb_cli_mpi_agree(st, ctx);
  if (st == WB_OK) wb_cli_mpi_sum(count, nu);
  *classes = *every = 0;
  for (int a = 0; a < nu; a++) seen[a] = 0;
  for (int a = 0; st == WB_OK && a < k1; a++) {
    const int c = by[a] < 0 ? a : by[a];
    if (seen[c]) continue;
    seen[c] = 1;
    ++*classes;
    *every += count[c] == seeds;
  }
  free(order);
  free(pos);
  free(cols);
  free(by);
  free(count);
  free(seen);
  return st;
}

/* ---- the discovered model as an equation ---------------------------------- */

/* F_z = c0 + Σ_k c_k θ_k over the conventional features and the exported
 * candidates (seed 1's top survivors, twins screened out), the ridge of the
 * elimination on the training groups (the first half) with its λ choice,
 * in physical units (wb_discover_ridge_physical). Terms in order: conventional, then
 * candidates by rank. */
typedef struct equation {
  int n;
  int *col;     /* Θ column of each term */
  double *coef; /* its coefficient, physical units */
  double c0, lambda;
} equation;

static int cmp_int_asc(const void *a, const void *b) {
  const int x = *(const int *)a, y = *(const int *)b;
  return (x > y) - (x < y);
}

static wb_status equation_fit(const wb_discover *w, int nc, const int *exported, int nexport,
                              int groups, equation *eq, wb_context *ctx) {
  eq->n = nc + nexport;
  eq->col = malloc(sizeof *eq->col * (size_t)eq->n);
  eq->coef = malloc(sizeof *eq->coef * (size_t)eq->n);
  int *sorted = malloc(sizeof *sorted * (size_t)eq->n);
  double *cs = malloc(sizeof *cs * (size_t)eq->n);
  wb_status st = eq->col && eq->coef && sorted && cs ? WB_OK
                                                     : wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  for (int k = 0; st == WB_OK && k < eq->n; k++)
    sorted[k] = eq->col[k] = k < nc ? k : nc + exported[k - nc];
  unsigned char train[256];
  for (int g = 0; g < groups; g++) train[g] = g < groups / 2;
  if (st == WB_OK) {
    qsort(sorted, (size_t)eq->n, sizeof *sorted, cmp_int_asc);
    st = wb_discover_ridge_physical(w, eq->n, sorted, train, cs, &eq->c0, &eq->lambda, ctx);
  }
  for (int k = 0; st == WB_OK && k < eq->n; k++) { /* back to the terms' order */
    const int *at = bsearch(&eq->col[k], sorted, (size_t)eq->n, sizeof *sorted, cmp_int_asc);
    eq->coef[k] = cs[at - sorted];
  }
  free(sorted);
  free(cs);
  return st;
}

static void equation_free(equation *eq) {
  free(eq->col);
  free(eq->coef);
}

/* Name of equation term k: the conventional feature's β name in brackets
 * (its coefficient multiplies that feature), or the candidate's. */
static const char *equation_term_name(const equation *eq, int k, const wb_discover_data *d,
                                      const wb_candidates *C, char *buf, size_t size) {
  const int nc = wb_discover_data_conv_count(d), c = eq->col[k];
  if (c >= nc) return wb_candidates_name(C, c - nc);
  snprintf(buf, size, "phi[%s]", wb_discover_data_conv_name(d, c));
  return buf;
}

static void equation_print(FILE *f, const equation *eq, const wb_discover_data *d,
                           const wb_candidates *C) {
  fprintf(f,
          "discovered model (coefficients in physical units, SI: the ridge works on\n"
          "standardized columns and is converted back; lambda = %.3g on the training half):\n"
          "  F_z = %.6g N\n",
          eq->lambda, eq->c0);
  for (int k = 0; k < eq->n; k++) {
    char buf[64];
    fprintf(f, "      %c %.6g * %s\n", eq->coef[k] < 0 ? '-' : '+', fabs(eq->coef[k]),
            equation_term_name(eq, k, d, C, buf, sizeof buf));
  }
}

static void equation_json(cJSON *json, const equation *eq, const wb_discover_data *d,
                          const wb_candidates *C) {
  cJSON *o = cJSON_AddObjectToObject(json, "equation");
  cJSON_AddStringToObject(o, "form", "F_z = intercept + sum_k coefficient_k * term_k");
  cJSON_AddStringToObject(o, "units",
                          "physical (SI; conventional terms: the coefficient of the model's "
                          "feature phi, as its beta): converted back from the standardized "
                          "columns of the elimination's ridge");
  cJSON_AddStringToObject(o, "fit", "ridge on the first half of the row groups, lambda chosen "
                                    "on the other half; candidates: seed 1's exported survivors");
  cJSON_AddNumberToObject(o, "lambda", eq->lambda);
  cJSON_AddNumberToObject(o, "intercept_N", eq->c0);
  cJSON *terms = cJSON_AddArrayToObject(o, "terms");
  const int nc = wb_discover_data_conv_count(d);
  for (int k = 0; k < eq->n; k++) {
    cJSON *t = cJSON_CreateObject();
    const int c = eq->col[k];
    char buf[64];
    cJSON_AddStringToObject(t, "kind", c < nc ? "conventional" : "candidate");
    if (c >= nc) cJSON_AddNumberToObject(t, "id", (double)wb_candidates_id(C, c - nc));
    cJSON_AddStringToObject(t, "name", equation_term_name(eq, k, d, C, buf, sizeof buf));
    cJSON_AddNumberToObject(t, "coefficient", eq->coef[k]);
    cJSON_AddItemToArray(terms, t);
  }
}

/* The survivors the screen left out of the export (those ranked above its
 * last term: they would otherwise be in it), each with the kept one it
 * twins and their correlation. */
static void export_print(FILE *f, const export_set *ex, const wb_discover_result *r, double max_r,
                         const wb_candidates *C) {
  int above = 0, below = 0;
  for (int i = 0; i < r->count; i++)
    if (ex->by[i] >= 0) {
      above += i < ex->last;
      below += i > ex->last;
    }
  if (above + below == 0) return;
  fprintf(f, "export: %d survivors left out (|r| >= %g with a better-ranked exported one):\n",
          above, max_r);
  for (int i = 0; i < ex->last; i++)
    if (ex->by[i] >= 0)
      fprintf(f, "  %3d  %-48s  r = %+.4f with %d  %s\n", i + 1, wb_candidates_name(C, r->survivor[i]),
              ex->r[i], ex->by[i] + 1, wb_candidates_name(C, r->survivor[ex->by[i]]));
  if (below) fprintf(f, "  (%d more below the last exported, rank %d: run.json)\n", below, ex->last + 1);
}

static void export_json(cJSON *json, const export_set *ex, const wb_discover_result *r,
                        double max_r, const wb_candidates *C) {
  cJSON *o = cJSON_AddObjectToObject(json, "export");
  cJSON_AddNumberToObject(o, "max_correlation", max_r);
  export_ids_json(o, ex, C);
  cJSON *out = cJSON_AddArrayToObject(o, "screened_out"); /* all of seed 1's survivors */
  for (int i = 0; i < r->count; i++) {
    if (ex->by[i] < 0) continue;
    const int j = r->survivor[i], k = r->survivor[ex->by[i]];
    cJSON *e = cJSON_CreateObject();
    cJSON_AddNumberToObject(e, "rank", i + 1);
    cJSON_AddNumberToObject(e, "id", (double)wb_candidates_id(C, j));
    cJSON_AddStringToObject(e, "name", wb_candidates_name(C, j));
    cJSON_AddNumberToObject(e, "by_rank", ex->by[i] + 1);
    cJSON_AddNumberToObject(e, "by_id", (double)wb_candidates_id(C, k));
    cJSON_AddStringToObject(e, "by_name", wb_candidates_name(C, k));
    cJSON_AddNumberToObject(e, "correlation", ex->r[i]);
    cJSON_AddItemToArray(out, e);
  }
}

static int discover_main(const wb_cli_command *cmdp, options *op, int nfiles,
                         char *const *files);

int wb_cmd_discover(int argc, char **argv) {
  /* --data FILE [FILE ...], repeated --data, commas inside a value: collect
   * the files here (the option parser rejects positionals) */
  static char *files[MAX_FILES];
  int nfiles = 0, too_many = 0;
  char **rest = malloc(sizeof(char *) * (size_t)(argc + 1));
  if (!rest) return WB_EXIT_FAILURE;
  int nrest = 0;
  for (int i = 0; i < argc; i++) {
    if (i > 0 && (strcmp(argv[i], "--data") == 0 || strncmp(argv[i], "--data=", 7) == 0)) {
      int first = argv[i][6] == '=' ? i : i + 1;
      char *first_value = argv[i][6] == '=' ? argv[i] + 7 : NULL;
      for (int j = first; j < argc && (j == i || argv[j][0] != '-'); j++) {
        char *v = j == i ? first_value : argv[j];
        for (char *tok = strtok(v, ","); tok; tok = strtok(NULL, ","))
          if (nfiles < MAX_FILES) files[nfiles++] = tok;
          else too_many = 1;
        i = j;
      }
      continue;
    }
    rest[nrest++] = argv[i];
  }
  rest[nrest] = NULL;
  argc = nrest;
  argv = rest;
  options o = {0};
  const wb_cli_option opts[] = {
      {"model", "MODEL", "starting model (default conventional)", &o.model, NULL},
      {"data", "FILE...", "flight records with right_Fz_N (one or more, or comma-separated)", NULL, NULL},
      {"synthetic", "N", "N synthetic wingbeats instead of --data", &o.synthetic, NULL},
      {"plant", "K", "with --synthetic: add K of Table 4's functions (0-3, default 3)", &o.plant, NULL},
      {"insect", "INSECT", "insect for --synthetic and the wing (default hawkmoth)", &o.insect, NULL},
      {"steps", "N", "steps per synthetic wingbeat (default 100)", &o.steps, NULL},
      {"keep", "N", "survivors (default 100)", &o.keep, NULL},
      {"seeds", "N", "elimination runs with seeds 1..N (default 10)", &o.seeds, NULL},
      {"groups", "G", "row groups for the Grams (even, default 8)", &o.groups, NULL},
      {"split-rows", NULL, "row groups of single rows drawn at random instead of whole wingbeats",
       NULL, &o.split_rows},
      {"max-candidates", "N", "evenly spread subset of the library (default all)", &o.maxc, NULL},
      {"baseline", "K", "random models of conventional + 24 candidates (default 20)", &o.baseline, NULL},
      {"out", "DIR", "output directory (default discover-out)", &o.out, NULL},
      {"export", "FILE", "model file with the top survivors as extra terms", &o.exportf, NULL},
      {"export-seeds", NULL, "with --export FILE: also every other seed's model (FILE.seedK)",
       NULL, &o.export_seeds},
      {"export-max-correlation", "R",
       "leave out survivors with |r| >= R to a better exported one (0 < R <= 1, default 0.95)",
       &o.max_corr, NULL},
      {"signed", NULL, "importance from the signed beta (the paper's formula) instead of |beta|",
       NULL, &o.signed_importance},
      {"lagged", NULL, "add the lagged candidates (state at t - T/8, README \"Lagged candidates\")",
       NULL, &o.lagged},
      {"plant-lagged", NULL, "with --synthetic --lagged: also plant " "omega_w,y(t-T/8)*sign(a_w,x)sqrt(|a_w,x|)",
       NULL, &o.plant_lagged},
      {"quiet", NULL, "no progress lines", NULL, &o.quiet},
      {NULL, NULL, NULL, NULL, NULL}};
  const wb_cli_command cmd = {"discover", DISCOVER_SUMMARY, DISCOVER_DETAILS, opts};
  int rc = wb_cli_parse(&cmd, argc, argv);
  if (rc == WB_CLI_CONTINUE && too_many)
    rc = wb_cli_usage_error(&cmd, "--data: more than %d files", MAX_FILES);
  if (rc != WB_CLI_CONTINUE) {
    free(rest);
    return rc;
  }
  o.data = nfiles ? files[0] : NULL;
  rc = discover_main(&cmd, &o, nfiles, files);
  free(rest);
  return rc;
}

/* ---- records and the Gram pass, spread over the ranks ---------------------- */

/* Records of this rank: record i when i mod ranks is its rank (rank 0
 * holds the first, whose insect (unless --insect) and air every rank
 * takes). recs[i] NULL for the others'. */
static wb_status read_records(int nfiles, char *const *files, const char *insect_opt,
                              wb_record **recs, char *insect, size_t ninsect, double air[2],
                              wb_context *ctx) {
  const int rank = wb_cli_mpi_rank(), ranks = wb_cli_mpi_size();
  wb_status st = WB_OK;
  for (int i = rank; i < nfiles && st == WB_OK; i += ranks)
    st = wb_record_read(files[i], &recs[i], ctx);
  if (st == WB_OK && rank == 0) {
    if (!insect_opt) st = wb_record_meta_path(recs[0], WB_META_INSECT, insect, ninsect, ctx);
    if (st == WB_OK) st = wb_record_meta_double(recs[0], WB_META_RHO, 0, &air[0], ctx);
    if (st == WB_OK) st = wb_record_meta_double(recs[0], WB_META_NU, 0, &air[1], ctx);
  }
  st = wb_cli_mpi_agree(st, ctx);
  if (st != WB_OK) return st;
  wb_cli_mpi_broadcast(insect, ninsect, 0);
  wb_cli_mpi_broadcast(air, 2 * sizeof *air, 0);
  for (int i = rank; i < nfiles && st == WB_OK && !insect_opt; i += ranks) {
    char ri[1024];
    st = wb_record_meta_path(recs[i], WB_META_INSECT, ri, sizeof ri, ctx);
    if (st == WB_OK && strcmp(ri, insect) != 0)
      st = wb_fail(ctx, WB_ERR_DOMAIN,
                   "%s: insect '%s' differs from the first record's '%s'; give --insect",
                   files[i], ri, insect);
  }
  return wb_cli_mpi_agree(st, ctx);
}

/* This rank's records' rows, each record's blocks numbered after all
 * earlier records' wingbeats (the serial numbering); the records are freed
 * as their rows are copied. Collective, from the status so far. */
static wb_status add_records(wb_status st, wb_discover_data *d, wb_qsm *q, int nfiles,
                             wb_record **recs, wb_context *ctx) {
  long *first = st == WB_OK ? calloc((size_t)nfiles + 1, sizeof *first) : NULL;
  if (st == WB_OK && !first) st = wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  st = wb_cli_mpi_agree(st, ctx);
  if (st != WB_OK) {
    free(first);
    return st;
  }
  for (int i = 0; i < nfiles; i++) first[i + 1] = recs[i] ? wb_record_wingbeat_count(recs[i]) : 0;
  wb_cli_mpi_sum(first, nfiles + 1);
  for (int i = 0; i < nfiles; i++) first[i + 1] += first[i];
  for (int i = 0; st == WB_OK && i < nfiles; i++) {
    if (recs[i]) st = wb_discover_data_add_record(d, q, recs[i], WB_RIGHT, (int)first[i], ctx);
    wb_record_destroy(recs[i]);
    recs[i] = NULL;
  }
  free(first);
  return st;
}

/* The Gram pass (wingbeat/discover.h "The Gram pass in parts"): every rank
 * forms its rows' part, the parts are combined across the ranks phase by
 * phase, and every rank ends with the whole object. Collective, from the
 * status of each rank so far (a rank that failed stops all). */
static wb_status gram_pass(wb_status st, const wb_candidates *C, const wb_discover_data *d,
                           const wb_discover_options *o, wb_discover **out, wb_context *ctx) {
  wb_discover *w = NULL;
  if (st == WB_OK) {
    w = wb_discover_begin(C, d, o, ctx);
    if (!w) st = wb_context_status(ctx) ? wb_context_status(ctx) : WB_ERR_NOMEM;
  }
  for (double *v = NULL;;) {
    size_t n = 0;
    wb_discover_combine how = WB_DISCOVER_SUM;
    if (st == WB_OK) st = wb_discover_next(w, &v, &n, &how, ctx);
    st = wb_cli_mpi_agree(st, ctx);
    if (st != WB_OK || !v) break;
    wb_cli_mpi_combine(v, n, how == WB_DISCOVER_MAX);
  }
  if (st != WB_OK) {
    wb_discover_destroy(w);
    w = NULL;
  }
  *out = w;
  return st;
}

static int discover_main(const wb_cli_command *cmdp, options *op, int nfiles,
                         char *const *files) {
  const wb_cli_command cmd = *cmdp;
  options o = *op;
  int rc;
  int keep = 100, seeds = 10, beats = 0, maxc = 0, steps = 100, baseline = 20, plant = 3,
      groups = 8;
  if (o.keep && (rc = wb_cli_int(&cmd, "keep", o.keep, 1, 100000, &keep))) return rc;
  if (o.seeds && (rc = wb_cli_int(&cmd, "seeds", o.seeds, 1, 1000, &seeds))) return rc;
  if (o.synthetic && (rc = wb_cli_int(&cmd, "synthetic", o.synthetic, 2, 1000000, &beats))) return rc;
  if (o.maxc && (rc = wb_cli_int(&cmd, "max-candidates", o.maxc, 1, 100000, &maxc))) return rc;
  if (o.steps && (rc = wb_cli_int(&cmd, "steps", o.steps, 8, 100000, &steps))) return rc;
  if (o.baseline && (rc = wb_cli_int(&cmd, "baseline", o.baseline, 0, 100000, &baseline))) return rc;
  if (o.plant && (rc = wb_cli_int(&cmd, "plant", o.plant, 0, 3, &plant))) return rc;
  if (o.groups && (rc = wb_cli_int(&cmd, "groups", o.groups, 2, 256, &groups))) return rc;
  if (groups % 2) return wb_cli_usage_error(&cmd, "--groups must be even");
  double max_r = EXPORT_MAX_CORRELATION;
  if (o.max_corr && wb_cli_doubles(&cmd, "export-max-correlation", o.max_corr, 1, &max_r))
    return WB_EXIT_USAGE;
  if (!(max_r > 0.0 && max_r <= 1.0))
    return wb_cli_usage_error(&cmd, "--export-max-correlation: %s is not in (0, 1]", o.max_corr);
  if (!o.data == !o.synthetic) return wb_cli_usage_error(&cmd, "give --data FILES or --synthetic N");
  if (o.export_seeds && !o.exportf) return wb_cli_usage_error(&cmd, "--export-seeds needs --export FILE");
  if (o.plant_lagged && (!o.synthetic || !o.lagged))
    return wb_cli_usage_error(&cmd, "--plant-lagged needs --synthetic and --lagged");
  const char *dir = o.out ? o.out : "discover-out";

  /* under mpirun: the records (or synthetic wingbeats) spread over the
   * ranks, the Gram pass combined, the seeds spread; rank 0 writes */
  const int ranks = wb_cli_mpi_begin(), rank = wb_cli_mpi_rank();
  double clock[4] = {wb_cli_now()}; /* start, rows, Gram pass, elimination done */
  wb_context *ctx = wb_cli_context(&cmd, 1);
  if (!ctx) {
    wb_cli_mpi_end();
    return WB_EXIT_FAILURE;
  }
  wb_cli_setup setup = {0};
  wb_model *model = NULL;
  wb_qsm *q = NULL;
  wb_candidates *all = NULL, *cand = NULL;
  wb_discover_data *data = NULL;
  wb_discover *w = NULL;
  wb_discover_result *res = NULL;
  long *kept = NULL;
  char path[1024], model_path[512], coef_path[512];
  wb_record **recs = NULL;
  char insect[1024] = "";
  double air[2] = {NAN, NAN}; /* ρ, ν */
  /* a file in DIR, or DIR's parent that will hold it; and --export */
  snprintf(path, sizeof path, "%s/run.json", dir);
  const char *outputs[] = {wb_cli_is_directory(dir) ? path : dir, o.exportf};
  wb_status st = rank == 0 ? wb_cli_check_outputs(outputs, 2, ctx) : WB_OK;
  int made_dir = 0; /* removed again if the run fails */
  if (st == WB_OK && nfiles > 0) {
    recs = calloc((size_t)nfiles, sizeof *recs);
    if (!recs) st = wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  }
  st = wb_cli_mpi_agree(st, ctx);
  /* the records first: they may name the insect */
  if (st == WB_OK && nfiles > 0)
    st = read_records(nfiles, files, o.insect, recs, insect, sizeof insect, air, ctx);
  if (st == WB_OK) st = wb_cli_setup_load(o.insect ? o.insect : *insect ? insect : NULL, NULL,
                                          NULL, &setup, ctx);
  const double rho = st == WB_OK && isnan(air[0]) ? setup.insect->density : air[0];
  const double nu = st == WB_OK && isnan(air[1]) ? setup.insect->viscosity : air[1];
  if (st == WB_OK)
    st = wb_cli_shipped_path("models", o.model ? o.model : "conventional", "model", model_path,
                             sizeof model_path, ctx);
  if (st == WB_OK) st = wb_model_read(model_path, &model, ctx);
  /* one [extra_terms] section per model file: the export appends one */
  if (st == WB_OK && o.exportf && wb_model_extra_count(model) > 0)
    st = wb_fail(ctx, WB_ERR_UNSUPPORTED,
                 "--export: %s already has [extra_terms] (one section per model file); "
                 "discover on the model without them",
                 model_path);
  if (st == WB_OK)
    st = wb_cli_shipped_path("coefficients", wb_cli_literature_set(model), "coefficients",
                             coef_path, sizeof coef_path, ctx);
  if (st == WB_OK) st = wb_model_read_coefficients(model, coef_path, ctx);
  if (st == WB_OK) {
    q = wb_qsm_create(model, setup.insect->wing, rho, nu, steps > 4096 ? steps : 4096, ctx);
    if (!q) st = wb_context_status(ctx) ? wb_context_status(ctx) : WB_ERR_NOMEM;
  }
  if (st == WB_OK) {
    all = wb_candidates_create(WB_CAND_DEFAULT | (o.lagged ? WB_CAND_LAGGED : 0u), ctx);
    if (!all) st = WB_ERR_NOMEM;
  }
  if (st == WB_OK && maxc > 0 && maxc < present_count(all)) {
    cand = o.lagged ? spread_present_keep_lagged(all, maxc, ctx) : wb_candidates_spread(all, maxc, ctx);
    if (!cand) st = wb_context_status(ctx);
  }
  const wb_candidates *C = cand ? cand : all;
  if (st == WB_OK) {
    data = wb_discover_data_create(model, wb_qsm_points(q)->tc, ctx);
    if (!data) st = WB_ERR_NOMEM;
  }
  if (st == WB_OK && o.synthetic) st = synthetic_rows(data, q, &setup, beats, steps, all, plant,
                                                  o.plant_lagged, ctx);
  if (nfiles > 0) st = add_records(st, data, q, nfiles, recs, ctx);
  wb_discover_options dop;
  wb_discover_options_default(&dop);
  dop.blas_threads = -1; /* the measured best (discover.h); the command owns the process */
  dop.keep = keep;
  dop.magnitude = !o.signed_importance;
  dop.groups = groups;
  dop.split_rows = o.split_rows;
  dop.progress = o.quiet || rank != 0 ? NULL : stderr;
  st = wb_cli_mpi_agree(st, ctx); /* the rows of every rank: the Gram pass timed alone */
  clock[1] = wb_cli_now();
  st = gram_pass(st, C, data, &dop, &w, ctx);
  clock[2] = wb_cli_now();
  const int ncand = C ? wb_candidates_count(C) : 0, nc = wb_discover_data_conv_count(data);
  if (st == WB_OK) {
    res = calloc((size_t)seeds, sizeof *res);
    kept = calloc((size_t)ncand, sizeof *kept);
    if (!res || !kept) st = wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
  }
  /* seed s + 1 on rank s mod ranks (seed 1, whose survivors are reported,
   * on rank 0); the survivors' counts summed over the ranks */
  for (int s = rank; s < seeds && st == WB_OK; s += ranks) {
    st = wb_discover_run(w, (uint64_t)s + 1, &res[s], ctx);
    for (int i = 0; st == WB_OK && i < res[s].count; i++) kept[res[s].survivor[i]]++;
  }
  st = wb_cli_mpi_agree(st, ctx);
  if (st == WB_OK) wb_cli_mpi_sum(kept, ncand);
  if (st == WB_OK) st = gather_survivors(seeds, res, ctx);
  clock[3] = wb_cli_now();
  int classes = 0, classes_every = 0;
  if (st == WB_OK)
    st = stability_classes(w, nc, ncand, kept, seeds, res, max_r, &classes, &classes_every, ctx);
  equation eq = {0, NULL, NULL, 0.0, 0.0};
  export_set ex = {0, -1, {0}, NULL, NULL};
  cJSON *json = NULL;
  if (rank != 0) goto finish; /* rank 0 reports for all */
  if (st == WB_OK) st = export_select(w, nc, &res[0], max_r, &ex, ctx);
  int all_kept = 0;
  for (int i = 0; st == WB_OK && i < res[0].count; i++) all_kept += kept[res[0].survivor[i]] == seeds;
  const int nexport = ex.n;
  /* random-model baseline (Fig. 7c): conventional + 24 random candidates,
   * scored on two data sets: the training and the held-out halves */
  json = cJSON_CreateObject();
  if (st == WB_OK && baseline > 0) {
    int m = nc + (EXPORT_TERMS < ncand ? EXPORT_TERMS : ncand);
    int *cols = malloc(sizeof *cols * (size_t)m);
    unsigned char train[256];
    for (int g = 0; g < groups; g++) train[g] = g < groups / 2;
    cJSON *arr = cJSON_AddArrayToObject(json, "random_models");
    for (int k = 0; cols && k <= baseline && st == WB_OK; k++) {
      for (int j = 0; j < nc; j++) cols[j] = j;
      int t = nc;
      if (k == baseline) { /* the chosen model: the exported survivors of seed 1 */
        for (int i = 0; i < nexport; i++) cols[t++] = nc + ex.cand[i];
      } else {
        while (t < m) {
          int c = nc + (int)(wb_rand_u64(ctx) % (uint64_t)ncand), dup = 0;
          for (int i = nc; i < t; i++) dup |= cols[i] == c;
          if (!dup) cols[t++] = c;
        }
      }
      /* ascending */
      for (int i = nc; i < t; i++)
        for (int j2 = i + 1; j2 < t; j2++)
          if (cols[j2] < cols[i]) {
            int x = cols[i];
            cols[i] = cols[j2];
            cols[j2] = x;
          }
      double lam, et, ev;
      st = wb_discover_ridge(w, t, cols, train, NULL, &lam, &et, &ev, ctx);
      if (st != WB_OK) break;
      cJSON *e = cJSON_CreateObject();
      cJSON_AddStringToObject(e, "model", k == baseline ? "chosen" : "random");
      cJSON_AddNumberToObject(e, "train_nrmse", et);
      cJSON_AddNumberToObject(e, "validation_nrmse", ev);
      cJSON_AddNumberToObject(e, "lambda", lam);
      cJSON_AddItemToArray(arr, e);
    }
    free(cols);
  }
  if (st == WB_OK) st = equation_fit(w, nc, ex.cand, nexport, groups, &eq, ctx);
  if (st == WB_OK) {
    made_dir = mkdir(dir, 0777) == 0;
    if (!made_dir && errno != EEXIST)
      st = wb_fail(ctx, WB_ERR_IO, "cannot create %s: %s", dir, strerror(errno));
  }
  if (st == WB_OK) { /* ranked CSV of seed 1's survivors */
    snprintf(path, sizeof path, "%s/ranked.csv", dir);
    wb_output *out = wb_output_open(path, ctx);
    if (!out) st = wb_context_status(ctx);
    else {
      FILE *f = wb_output_stream(out);
      fprintf(f, "rank,id,name,importance,stability\n");
      for (int i = 0; i < res[0].count; i++) {
        int j = res[0].survivor[i];
        /* names hold commas ("v_w,z"): quoted (RFC 4180; they hold no quotes) */
        fprintf(f, "%d,%ld,\"%s\",%.9g,%.3f\n", i + 1, wb_candidates_id(C, j), wb_candidates_name(C, j),
                res[0].importance[i], (double)kept[j] / seeds);
      }
      st = wb_output_commit(out, ctx);
    }
  }
  int plotted = 0;
  if (st == WB_OK) { /* Fig. 5 data and script, rendered from their temporary files */
    char dat_path[1024], gp_path[1024], png_path[1024], gnuplot[1024];
    snprintf(dat_path, sizeof dat_path, "%s/error-vs-count.dat", dir);
    snprintf(gp_path, sizeof gp_path, "%s/error-vs-count.gp", dir);
    snprintf(png_path, sizeof png_path, "%s/error-vs-count.png", dir);
    wb_output *dat = wb_output_open(dat_path, ctx);
    wb_output *gp = dat ? wb_output_open(gp_path, ctx) : NULL;
    if (!gp) st = wb_context_status(ctx);
    if (st == WB_OK) {
      FILE *f = wb_output_stream(dat);
      fprintf(f, "# remaining train_nrmse validation_nrmse lambda (seed 1)\n");
      for (int i = 0; i < res[0].steps; i++)
        fprintf(f, "%d %.9g %.9g %.3g\n", res[0].history[i].remaining, res[0].history[i].train_error,
                res[0].history[i].validation_error, res[0].history[i].lambda);
      f = wb_output_stream(gp);
      fprintf(f, "if (!exists(\"outfile\")) outfile = ");
      wb_cli_gnuplot_string(f, png_path);
      fprintf(f, "\nif (!exists(\"data\")) data = ");
      wb_cli_gnuplot_string(f, dat_path);
      fprintf(f,
              "\nset terminal pngcairo size 900,600\nset output outfile\n"
              "set logscale x\nset xlabel 'number of candidate functions'\n"
              "set ylabel 'error (normalized RMSE)'\nset key top right\n"
              "plot data using 1:2 with lines lw 2 title 'training', \\\n"
              "     '' using 1:3 with lines lw 2 lc rgb 'black' title 'validation'\n");
      if (fflush(wb_output_stream(dat)) != 0 || fflush(f) != 0)
        st = wb_fail(ctx, WB_ERR_IO, "%s: write error", dat_path);
    }
    /* a failed rendering is reported in run.json (plot_rendered), not an error */
    wb_output *png = st == WB_OK && wb_cli_on_path("gnuplot", gnuplot, sizeof gnuplot)
                         ? wb_output_open(png_path, ctx)
                         : NULL;
    if (png) {
      const char *names[] = {"outfile", "data"};
      const char *values[] = {wb_output_temp_path(png), wb_output_temp_path(dat)};
      plotted = wb_cli_gnuplot_run(gnuplot, wb_output_temp_path(gp), 2, names, values, ctx) ==
                WB_OK;
      if (plotted) {
        st = wb_output_commit(png, ctx);
      } else {
        wb_output_abort(png);
        wb_context_clear(ctx);
      }
    }
    wb_output *outs[] = {dat, gp};
    st = wb_cli_commit_outputs(st, outs, 2, ctx);
  }
  if (st == WB_OK) { /* JSON run record */
    cJSON_AddStringToObject(json, "model", wb_model_name(model));
    cJSON_AddNumberToObject(json, "rows", (double)wb_discover_rows(w));
    cJSON_AddNumberToObject(json, "candidates", ncand);
    cJSON_AddNumberToObject(json, "conventional_columns", nc);
    cJSON_AddNumberToObject(json, "keep", keep);
    cJSON_AddNumberToObject(json, "seeds", seeds);
    cJSON_AddNumberToObject(json, "groups", groups);
    cJSON_AddStringToObject(json, "groups_of", o.split_rows ? "rows" : "blocks");
    cJSON_AddNumberToObject(json, "ranks", ranks);
    cJSON *wt = cJSON_AddObjectToObject(json, "wall_time_s"); /* rank 0's */
    cJSON_AddNumberToObject(wt, "rows", clock[1] - clock[0]);
    cJSON_AddNumberToObject(wt, "gram_pass", clock[2] - clock[1]);
    cJSON_AddNumberToObject(wt, "elimination", clock[3] - clock[2]);
    cJSON_AddStringToObject(json, "importance", o.signed_importance ? "signed" : "magnitude");
    const double *pt = wb_discover_data_point(data);
    cJSON *pp = cJSON_AddArrayToObject(json, "point_m");
    for (int i = 0; i < 3; i++) cJSON_AddItemToArray(pp, cJSON_CreateNumber(pt[i]));
    cJSON_AddNumberToObject(json, "survivors_kept_by_every_seed", all_kept);
    cJSON_AddNumberToObject(json, "survivor_classes", classes);
    cJSON_AddNumberToObject(json, "survivor_classes_kept_by_every_seed", classes_every);
    cJSON_AddBoolToObject(json, "plot_rendered", plotted);
    cJSON_AddBoolToObject(json, "lagged_candidates", o.lagged);
    equation_json(json, &eq, data, C);
    export_json(json, &ex, &res[0], max_r, C);
    st = seed_exports(w, nc, seeds, res, &ex, max_r, C, json, o.export_seeds ? o.exportf : NULL,
                      model_path, model, wb_discover_data_point(data), ctx);
    cJSON *surv = cJSON_AddArrayToObject(json, "survivors");
    for (int i = 0; i < res[0].count; i++) {
      cJSON *e = cJSON_CreateObject();
      int j = res[0].survivor[i];
      cJSON_AddNumberToObject(e, "rank", i + 1);
      cJSON_AddNumberToObject(e, "id", (double)wb_candidates_id(C, j));
      cJSON_AddStringToObject(e, "name", wb_candidates_name(C, j));
      cJSON_AddNumberToObject(e, "importance", res[0].importance[i]);
      cJSON_AddNumberToObject(e, "stability", (double)kept[j] / seeds);
      cJSON_AddItemToArray(surv, e);
    }
    snprintf(path, sizeof path, "%s/run.json", dir);
    if (st == WB_OK) {
      st = wb_cli_write_json(path, json, ctx);
      json = NULL; /* deleted by wb_cli_write_json */
    }
  }
  if (st == WB_OK && o.exportf)
    st = write_export(o.exportf, model_path, model, C, nexport, ex.cand,
                      wb_discover_data_point(data), ctx);
  if (st == WB_OK) st = wb_output_commit_all(ctx);
  if (st == WB_OK) {
    printf("discover: %ld rows, %d candidates + %d conventional columns, %d survivors, %d seeds",
           wb_discover_rows(w), ncand, nc, res[0].count, seeds);
    if (ranks > 1) printf(", on %d ranks", ranks);
    printf("\n");
    for (int i = 0; i < res[0].count && i < 10; i++)
      printf("  %3d  %-48s  I = %8.4f  kept %ld/%d\n", i + 1,
             wb_candidates_name(C, res[0].survivor[i]), res[0].importance[i],
             kept[res[0].survivor[i]], seeds);
    printf("stability: %d of %d survivors kept by every seed; %d of %d classes "
           "(|r| >= %g merged)\n",
           all_kept, res[0].count, classes_every, classes, max_r);
    export_print(stdout, &ex, &res[0], max_r, C);
    equation_print(stdout, &eq, data, C);
    printf("outputs in %s/%s\n", dir, plotted ? "" : " (gnuplot not run: no image)");
  }
finish:
  cJSON_Delete(json);
  equation_free(&eq);
  export_free(&ex);
  for (int i = 0; recs && i < nfiles; i++) wb_record_destroy(recs[i]);
  free(recs);
  for (int s = 0; res && s < seeds; s++) wb_discover_result_free(&res[s]);
  free(res);
  free(kept);
  wb_discover_destroy(w);
  wb_discover_data_destroy(data);
  wb_candidates_destroy(cand);
  wb_candidates_destroy(all);
  wb_qsm_destroy(q);
  wb_model_destroy(model);
  wb_cli_setup_free(&setup);
  if (rank == 0) {
    rc = wb_cli_finish(&cmd, st, ctx);
  } else { /* rank 0 has the failure (wb_cli_mpi_agree) */
    wb_context_destroy(ctx);
    rc = st == WB_OK ? WB_EXIT_OK : WB_EXIT_FAILURE;
  }
  if (rc != WB_EXIT_OK && made_dir) rmdir(dir);
  wb_cli_mpi_end();
  return rc;
}
