/* Discovery cost: Gram accumulation (rows × candidates scaling) and the
 * elimination to the survivors, with peak memory (getrusage). Synthetic
 * rows: random wing states, random conventional features, y = 5 planted
 * candidates + noise.
 *
 * Usage:
 *   bench_discover [REPEATS]        benchmarks/run mode: 8000 rows × 600
 *                                   candidates → 100 (WB_BENCH_QUICK: 2000 ×
 *                                   200 → 50); one run (the figures are
 *                                   seconds long; REPEATS is ignored); before
 *                                   it the Gram pass's scaling in rows and
 *                                   candidates (gram_scaling)
 *   bench_discover --size ROWS CANDIDATES KEEP
 *                                   one size; CANDIDATES 0 = the whole library
 *                                   (full size: --size 120000 0 100)
 *   bench_discover --export FILE ROWS CANDIDATES KEEP
 *                                   writes the problem for a peer
 *                                   (benchmarks/peers/discover_sklearn.py):
 *                                   FILE (binary, layout below) and
 *                                   FILE.survivors (our seed-1 result), and
 *                                   prints our time for it
 *                                   (discover_loop_ROWSxCANDIDATES_to_KEEP,
 *                                   Gram pass included; _cpu_: process CPU
 *                                   time, all threads)
 *   bench_discover --families CANDIDATES KEEP SEEDS RECORD...
 *                                   synthetic verification (paper Table 4)
 *                                   on flight records with reference forces
 *                                   (e.g. `wingbeat dataset generate` +
 *                                   `dataset reference`, whose default truth
 *                                   holds the advance-ratio, spanwise and
 *                                   rotational-Wagner mechanisms): from the
 *                                   conventional QSM, an evenly spread
 *                                   CANDIDATES subset plus Table 4's nine
 *                                   functions, KEEP survivors, seeds 1..SEEDS,
 *                                   signed and magnitude importance. Per
 *                                   Table 4 function its rank (survivor) or
 *                                   the remaining count at which it was
 *                                   dropped (seed 1), and how many seeds kept
 *                                   it; the stability of seed 1's survivors;
 *                                   the overlap of the signed and magnitude
 *                                   survivors; time per seed. Per seed, the
 *                                   rank or drop point of each ("# ... per
 *                                   seed:" lines), its time and the --size
 *                                   run's history figures (counts, phase
 *                                   timers; "[seed=S,RULE]" appended to the
 *                                   names). BENCH_LAGGED=1 adds every
 *                                   lagged candidate (wingbeat discover
 *                                   --lagged) and follows the rotational
 *                                   Wagner effect's lagged half;
 *                                   BENCH_IMPORTANCE=magnitude (or signed)
 *                                   runs that rule only; CANDIDATES at or
 *                                   above the library's size: all of it
 *   bench_discover --stability CANDIDATES KEEP SEEDS GROUPS SPLIT_ROWS N_AVE RECORD...
 *                                   seed stability of one variant (README
 *                                   "Seed stability"), the --families
 *                                   problem with magnitude importance,
 *                                   GROUPS row groups of whole wingbeats
 *                                   (SPLIT_ROWS 0) or of single rows (1),
 *                                   N_AVE halves per step: survivors kept
 *                                   by every seed of 1..SEEDS, the first
 *                                   step's agreement, whether one seed's
 *                                   survivors that seed 1 lacks are
 *                                   stand-ins for seed 1's (correlation,
 *                                   R²), classes of |r| ≥ 0.99, λ chosen
 *                                   (BENCH_EIG_ALL_LIMIT, BENCH_LAMBDA_MIN:
 *                                   those options of wb_discover)
 *   bench_discover --screen RANKED.csv R[,R...] RECORD...
 *                                   an earlier discovery's export screened
 *                                   again for twins (wingbeat discover
 *                                   --export-max-correlation R) without its
 *                                   elimination: the survivors of RANKED
 *                                   (its ranked.csv) over the records' rows;
 *                                   per R the survivors left out and the 24
 *                                   exported ids
 * BENCH_PROGRESS=1 prints the progress lines of wb_discover; with --size,
 * BENCH_PCG=K sets the option pcg_max_iterations (0: every later half by
 * Cholesky, the path before conjugate gradients), and the figures include
 * the conjugate-gradient counts summed over the steps. BENCH_LAMBDA_EVERY=K
 * sets lambda_every, BENCH_LAMBDA_TRACK=0|1 lambda_track (the figures
 * count the steps whose λ tracking kept and those where it fell back to
 * the reduction), BENCH_TRACK_PCG=K track_pcg_iterations (0: both
 * neighbours of a tracked λ by Cholesky; the figures count the neighbour
 * comparisons decided by conjugate gradients, those left to Cholesky and
 * their iterations); BENCH_THREADS=K sets threads (1: the halves on one
 * thread), BENCH_OWN_PCG=K own_pcg_iterations (also with --families; 0:
 * a later half whose conjugate gradients did not converge goes straight
 * to Cholesky), BENCH_COMPACT=K compact_columns (0: the gathers read the
 * pass's group Grams throughout); the figures include the steps' phase
 * timers (wb_discover_step.seconds) summed over the steps above
 * eig_all_limit columns (phase_NAME_above) and at or below
 * (phase_NAME_below); BENCH_SURVIVORS=FILE writes the survivors (rank,
 * candidate, importance) and each step's λ.
 *
 * Export layout (little-endian): "WBDISC02", then int64 rows, cols (Θ's
 * columns: conventional then candidates), nc (conventional columns),
 * groups, n_ave, n_lambda, eig_all_limit, keep, magnitude (the importance
 * rule: 1 |β|, 0 signed); float64 lambda_min,
 * lambda_max; uint64 data_seed, run_seed; int32 block[rows]; float64
 * X[rows × cols] row-major (raw, unscaled values); float64 y[rows]. The peer
 * reproduces the block → group assignment and the random halves from the
 * seeds (splitmix64, wingbeat/discover.h "Scale"). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "bench_util.h"
#include "wingbeat/discover.h"
#include "wingbeat/wingbeat.h"

static wb_discover_data *make_data(const wb_model *m, const wb_candidates *c, long rows,
                                   wb_context *ctx) {
  const double p[3] = {0.004, 0.03, 0.0};
  wb_discover_data *d = wb_discover_data_create(m, p, ctx);
  const int nb = wb_model_beta_count(m), per = 100;
  double *E = malloc(sizeof *E * per * WB_ELEMENT_COUNT), *phi = malloc(sizeof *phi * per * (size_t)nb);
  double y[100];
  for (long r0 = 0; r0 < rows; r0 += per) {
    for (int i = 0; i < per; i++) {
      wb_wing_state s = {0};
      for (int k = 0; k < 3; k++) {
        s.omega[k] = 40 * (2 * wb_rand_uniform(ctx) - 1);
        s.psi[k] = 4000 * (2 * wb_rand_uniform(ctx) - 1);
        s.v_b[k] = 2 * (2 * wb_rand_uniform(ctx) - 1);
        s.a_b[k] = 20 * (2 * wb_rand_uniform(ctx) - 1);
      }
      double *e = E + (size_t)i * WB_ELEMENT_COUNT;
      wb_elements_eval(&s, p, e, NULL);
      for (int j = 0; j < nb; j++) phi[(size_t)i * nb + j] = wb_rand_normal(ctx);
      y[i] = 0.1 * wb_rand_normal(ctx);
      for (int k = 0; k < 5; k++)
        y[i] += 1e-3 * wb_candidates_value(c, (k * 7919) % wb_candidates_count(c), e, NULL, NULL);
    }
    if (wb_discover_data_add(d, per, E, phi, y, (int)(r0 / per), ctx) != WB_OK) return NULL;
  }
  free(E);
  free(phi);
  return d;
}

static int fail(wb_context *ctx) {
  fprintf(stderr, "bench_discover: %s\n", wb_context_message(ctx));
  return 1;
}

static int put_i64(FILE *f, int64_t v) { return fwrite(&v, sizeof v, 1, f) == 1; }

/* The problem as the peer reads it (layout at the top). */
static int export_problem(const char *path, const wb_candidates *c, const wb_discover_data *d,
                          const wb_discover_options *o, uint64_t run_seed) {
  FILE *f = fopen(path, "wb");
  if (!f) return 0;
  const long rows = wb_discover_data_rows(d);
  const int nc = wb_discover_data_conv_count(d), ncand = wb_candidates_count(c),
            cols = nc + ncand;
  int ok = fwrite("WBDISC02", 1, 8, f) == 8;
  const int64_t head[] = {rows, cols, nc, o->groups, o->n_ave, o->n_lambda, o->eig_all_limit,
                          o->keep,       o->magnitude};
  for (size_t i = 0; i < sizeof head / sizeof head[0]; i++) ok &= put_i64(f, head[i]);
  ok &= fwrite(&o->lambda_min, sizeof(double), 1, f) == 1;
  ok &= fwrite(&o->lambda_max, sizeof(double), 1, f) == 1;
  ok &= fwrite(&o->data_seed, sizeof(uint64_t), 1, f) == 1;
  ok &= fwrite(&run_seed, sizeof(uint64_t), 1, f) == 1;
  for (long i = 0; i < rows && ok; i++) {
    int32_t b = wb_discover_data_block(d, i);
    ok &= fwrite(&b, sizeof b, 1, f) == 1;
  }
  double *row = malloc(sizeof *row * (size_t)cols);
  for (long i = 0; row && i < rows && ok; i++) {
    const double *e = wb_discover_data_elements(d, i), *cv = wb_discover_data_conv(d, i);
    for (int j = 0; j < nc; j++) row[j] = cv[j];
    for (int j = 0; j < ncand; j++) row[nc + j] = wb_candidates_value(c, j, e, NULL, NULL);
    ok &= fwrite(row, sizeof *row, (size_t)cols, f) == (size_t)cols;
  }
  free(row);
  for (long i = 0; i < rows && ok; i++) {
    double y = wb_discover_data_y(d, i);
    ok &= fwrite(&y, sizeof y, 1, f) == 1;
  }
  ok &= fclose(f) == 0;
  return ok && row;
}

/* An evenly spread subset of ncand candidates of `all` (all of them for
 * ncand <= 0 or beyond the library). */
static wb_candidates *spread_subset(wb_candidates *all, int ncand, wb_context *ctx) {
  return ncand <= 0 || ncand >= wb_candidates_count(all) ? all
                                                          : wb_candidates_spread(all, ncand, ctx);
}

/* The synthetic problem of one size (make_data on an evenly spread subset
 * of the library), with what it is built from. */
typedef struct problem {
  wb_context *ctx;
  wb_model *m;
  wb_candidates *all, *c; /* c: the subset (or all) */
  wb_discover_data *d;
} problem;

static void problem_open(problem *p) {
  p->ctx = wb_context_create(1);
  p->m = wb_model_create(WB_MODEL_CONVENTIONAL, p->ctx);
  p->all = wb_candidates_create(WB_CAND_DEFAULT, p->ctx);
  p->c = NULL;
  p->d = NULL;
}

/* Frees the previous size's subset and rows. */
static void problem_drop_size(problem *p) {
  wb_discover_data_destroy(p->d);
  if (p->c != p->all) wb_candidates_destroy(p->c);
  p->c = NULL;
  p->d = NULL;
}

/* rows × ncand (0: the whole library); 0 on failure (message in p->ctx). */
static int problem_size(problem *p, long rows, int ncand) {
  problem_drop_size(p);
  p->c = spread_subset(p->all, ncand, p->ctx);
  p->d = p->c ? make_data(p->m, p->c, rows, p->ctx) : NULL;
  return p->d != NULL;
}

static void problem_close(problem *p) {
  problem_drop_size(p);
  wb_candidates_destroy(p->all);
  wb_model_destroy(p->m);
  wb_context_destroy(p->ctx);
}

/* Scaling of the Gram pass (wb_discover_create: candidate evaluation and
 * the block Gram accumulation): series gram_rows_s[rows=R] at a fixed
 * candidate count and gram_candidates_s[candidates=C] at a fixed row count
 * (benchmarks/run fits the exponents: linear in rows, quadratic in
 * candidates once dsyrk dominates); medians of GRAM_REPEATS. */
enum { GRAM_REPEATS = 5 };
static int gram_scaling(int quick) {
  problem p;
  problem_open(&p);
  const long base_rows = quick ? 1000 : 8000;
  const int base_cand = quick ? 200 : 800;
  for (int series = 0; series < 2; series++)
    for (int k = 0; k < 4; k++) { /* benchmarks/run fits 4 points or more */
      const long rows = series == 0 ? base_rows << k : base_rows;
      const int ncand = series == 1 ? (base_cand / 8) << k : base_cand;
      if (!problem_size(&p, rows, ncand)) return fail(p.ctx);
      wb_discover_options o;
      wb_discover_options_default(&o);
      o.blas_threads = -1; /* as wingbeat discover */
      double t[GRAM_REPEATS], med, spread;
      for (int r = 0; r < GRAM_REPEATS; r++) {
        double t0 = bench_now();
        wb_discover *w = wb_discover_create(p.c, p.d, &o, p.ctx);
        t[r] = bench_now() - t0;
        if (!w) return fail(p.ctx);
        wb_discover_destroy(w);
      }
      bench_stats(t, GRAM_REPEATS, &med, &spread);
      char fig[128];
      if (series == 0)
        snprintf(fig, sizeof fig, "gram_rows_s[rows=%ld]", rows);
      else
        snprintf(fig, sizeof fig, "gram_candidates_s[candidates=%d]", wb_candidates_count(p.c));
      bench_report(fig, med, "s", GRAM_REPEATS, spread);
    }
  problem_close(&p);
  return 0;
}

/* bench_report with `suffix` appended to the figure's name. */
static void bench_report_suffixed(const char *name, double value, const char *unit, int n,
                                  double spread, const char *suffix) {
  char fig[192];
  snprintf(fig, sizeof fig, "%s%s", name, suffix);
  bench_report(fig, value, unit, n, spread);
}

/* The figures of one run's history (name + suffix): step count, λ tracking
 * and conjugate-gradient counts, and the steps' phase timers
 * (wb_discover_step.seconds) summed over the steps above eig_all_limit
 * columns and those at or below. */
static void report_history(const wb_discover_result *r, const wb_discover_data *d,
                           int eig_all_limit, const char *suffix) {
  char fig[128];
  bench_report_suffixed("elimination_steps", r->steps, "steps", 1, 0.0, suffix);
  long pcg[3] = {0, 0, 0}, own[3] = {0, 0, 0}, track[2] = {0, 0}, tcg[3] = {0, 0, 0};
  for (int i = 0; i < r->steps; i++) {
    pcg[0] += r->history[i].pcg_solves;
    pcg[1] += r->history[i].pcg_fallbacks;
    pcg[2] += r->history[i].pcg_iterations;
    own[0] += r->history[i].own_solves;
    own[1] += r->history[i].own_fallbacks;
    own[2] += r->history[i].own_iterations;
    track[0] += r->history[i].lambda_tracked > 0;
    track[1] += r->history[i].lambda_tracked < 0;
    tcg[0] += r->history[i].track_decisions;
    tcg[1] += r->history[i].track_fallbacks;
    tcg[2] += r->history[i].track_iterations;
  }
  bench_report_suffixed("lambda_tracked", (double)track[0], "steps", 1, 0.0, suffix);
  bench_report_suffixed("lambda_reduced_after_tracking", (double)track[1], "steps", 1, 0.0, suffix);
  bench_report_suffixed("track_pcg_decisions", (double)tcg[0], "neighbours", 1, 0.0, suffix);
  bench_report_suffixed("track_pcg_fallbacks", (double)tcg[1], "neighbours", 1, 0.0, suffix);
  bench_report_suffixed("track_pcg_iterations", (double)tcg[2], "iterations", 1, 0.0, suffix);
  bench_report_suffixed("pcg_solves", (double)pcg[0], "halves", 1, 0.0, suffix);
  bench_report_suffixed("pcg_fallbacks", (double)pcg[1], "halves", 1, 0.0, suffix);
  bench_report_suffixed("pcg_iterations", (double)pcg[2], "iterations", 1, 0.0, suffix);
  bench_report_suffixed("own_solves", (double)own[0], "halves", 1, 0.0, suffix);
  bench_report_suffixed("own_fallbacks", (double)own[1], "halves", 1, 0.0, suffix);
  bench_report_suffixed("own_iterations", (double)own[2], "iterations", 1, 0.0, suffix);
  /* the steps' phase timers, steps above eig_all_limit columns and at or below */
  static const char *phase[WB_DISCOVER_PHASES] = {
      "gather", "correlation", "track_chol", "track_neighbours", "pcg",
      "chol", "own", "reduction", "grid", "total"};
  double sec[2][WB_DISCOVER_PHASES] = {{0}};
  int nsteps[2] = {0, 0};
  for (int i = 0; i < r->steps; i++) {
    const int below = r->history[i].remaining + wb_discover_data_conv_count(d) <= eig_all_limit;
    nsteps[below]++;
    for (int k = 0; k < WB_DISCOVER_PHASES; k++) sec[below][k] += r->history[i].seconds[k];
  }
  for (int b = 0; b < 2; b++) {
    snprintf(fig, sizeof fig, "steps_%s", b ? "below" : "above");
    bench_report_suffixed(fig, nsteps[b], "steps", 1, 0.0, suffix);
    for (int k = 0; k < WB_DISCOVER_PHASES; k++) {
      snprintf(fig, sizeof fig, "phase_%s_%s", phase[k], b ? "below" : "above");
      bench_report_suffixed(fig, sec[b][k], "s", 1, 0.0, suffix);
    }
  }
}

/* One size: Gram pass and elimination (seed 1), figures; with `export`,
 * the problem and our survivors are written and the loop time reported. */
static int run_size(long rows, int ncand, int keep, const char *export) {
  problem p;
  problem_open(&p);
  if (!problem_size(&p, rows, ncand)) return fail(p.ctx);
  wb_context *ctx = p.ctx;
  const wb_candidates *c = p.c;
  const wb_discover_data *d = p.d;
  ncand = wb_candidates_count(c);
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.blas_threads = -1; /* as wingbeat discover */
  o.keep = keep;
  o.progress = getenv("BENCH_PROGRESS") ? stderr : NULL;
  if (getenv("BENCH_PCG")) o.pcg_max_iterations = atoi(getenv("BENCH_PCG"));
  if (getenv("BENCH_LAMBDA_EVERY")) o.lambda_every = atoi(getenv("BENCH_LAMBDA_EVERY"));
  if (getenv("BENCH_LAMBDA_TRACK")) o.lambda_track = atoi(getenv("BENCH_LAMBDA_TRACK"));
  if (getenv("BENCH_TRACK_PCG")) o.track_pcg_iterations = atoi(getenv("BENCH_TRACK_PCG"));
  if (getenv("BENCH_THREADS")) o.threads = atoi(getenv("BENCH_THREADS"));
  if (getenv("BENCH_COMPACT")) o.compact_columns = atoi(getenv("BENCH_COMPACT"));
  if (getenv("BENCH_OWN_PCG")) o.own_pcg_iterations = atoi(getenv("BENCH_OWN_PCG"));
  if (export && !export_problem(export, c, d, &o, 1)) {
    fprintf(stderr, "bench_discover: cannot write %s\n", export);
    return 1;
  }
  double t0 = bench_now(), c0 = bench_cpu_now();
  wb_discover *w = wb_discover_create(c, d, &o, ctx);
  double t1 = bench_now(), c1 = bench_cpu_now();
  if (!w) return fail(ctx);
  char fig[128];
  snprintf(fig, sizeof fig, "gram_%ldx%d", rows, ncand);
  bench_report(fig, t1 - t0, "s", 1, 0.0);
  bench_report("gram_rate", (double)rows * (ncand + 10.0) * (ncand + 10.0) / 2 / (t1 - t0) / 1e9,
               "Gflop/s", 1, 0.0);
  wb_discover_result r;
  double t2 = bench_now(), c2 = bench_cpu_now();
  if (wb_discover_run(w, 1, &r, ctx) != WB_OK) return fail(ctx);
  double t3 = bench_now(), c3 = bench_cpu_now();
  snprintf(fig, sizeof fig, "eliminate_%ldx%d_to_%d", rows, ncand, keep);
  bench_report(fig, t3 - t2, "s", 1, 0.0);
  report_history(&r, d, o.eig_all_limit, "");
  const char *survivors = getenv("BENCH_SURVIVORS");
  FILE *sf = survivors ? fopen(survivors, "w") : NULL;
  if (sf) {
    for (int i = 0; i < r.count; i++)
      fprintf(sf, "%d,%d,%.17g\n", i + 1, r.survivor[i], r.importance[i]);
    for (int i = 0; i < r.steps; i++)
      fprintf(sf, "step %d,%d,%.17g\n", i, r.history[i].remaining, r.history[i].lambda);
    fclose(sf);
  }
  if (export) {
    snprintf(fig, sizeof fig, "discover_loop_%ldx%d_to_%d", rows, ncand, keep);
    bench_report(fig, (t1 - t0) + (t3 - t2), "s", 1, 0.0);
    snprintf(fig, sizeof fig, "discover_loop_cpu_%ldx%d_to_%d", rows, ncand, keep);
    bench_report(fig, (c1 - c0) + (c3 - c2), "s", 1, 0.0);
    char spath[1024];
    snprintf(spath, sizeof spath, "%s.survivors", export);
    FILE *f = fopen(spath, "w");
    if (!f) return 1;
    /* column = index into Θ (conventional first), as in the export */
    fprintf(f, "rank,column,importance\n");
    for (int i = 0; i < r.count; i++)
      fprintf(f, "%d,%d,%.17g\n", i + 1, wb_discover_data_conv_count(d) + r.survivor[i],
              r.importance[i]);
    fclose(f);
  }
  bench_report("peak_rss", bench_peak_rss_mb(), "MB", 1, 0.0);
  wb_discover_result_free(&r);
  wb_discover_destroy(w);
  problem_close(&p);
  return 0;
}

/* Paper Table 4 (rank in the paper, function) */
static const struct {
  int paper_rank;
  const char *name;
} TABLE4[] = {{3, "sin(alpha_y)*v_b,z*v_b,z"},
              {10, "omega_w,x*v_w,y"},
              {11, "sin(alpha_y)*omega_w,y*v_w,z"},
              {35, "sin(alpha_x)*omega_w,z*v_b,x"},
              {42, "omega_w,y*sign(a_w,x)sqrt(|a_w,x|)"},
              {43, "omega_w,x*v_b,y"},
              {64, "sin(alpha_x)*omega_w,x*v_w,z"},
              {74, "sin^3(alpha_y)*omega_w,y*v_b,z"},
              {78, "sin(alpha_x)*v_b,z*v_w,z"}};
enum { TABLE4_N = sizeof TABLE4 / sizeof TABLE4[0] };

/* Rank of candidate j in r (1-based), or minus the remaining count at which
 * it was dropped. */
static long rank_of(const wb_discover_result *r, int j) {
  for (int i = 0; i < r->count; i++)
    if (r->survivor[i] == j) return i + 1;
  return -r->eliminated_at[j];
}

/* The rotational Wagner effect's lagged half (Sec. III, App. D), in the
 * truth of `dataset reference`: followed with BENCH_LAGGED=1. */
#define LAGGED_MECHANISM "omega_w,y(t-T/8)*sign(a_w,x)sqrt(|a_w,x|)"

/* BENCH_LAGGED=1: the library with its lagged candidates (all kept). */
static int families_lagged(void) {
  const char *v = getenv("BENCH_LAGGED");
  return v && strcmp(v, "0") != 0;
}

/* "# HOW per seed: NAME: r1 r2 ...", each seed's rank of candidate j, or
 * "d" and the remaining count at which it was dropped. */
static void print_per_seed(const char *how, const char *name, int j,
                           const wb_discover_result *res, int seeds) {
  printf("# %-8s per seed: %s:", how, name);
  for (int s = 0; s < seeds; s++) {
    long rk = rank_of(&res[s], j);
    printf(rk > 0 ? " %ld" : " d%ld", rk > 0 ? rk : -rk);
  }
  printf("\n");
}

/* The records' discovery rows (right wing) and the candidates: an evenly
 * spread subset of ncand (as wingbeat discover --max-candidates) plus
 * Table 4's functions. */
typedef struct families {
  wb_context *ctx;
  wb_model *m;
  wb_insect *ins;
  wb_qsm *q;
  wb_candidates *all, *c;
  wb_discover_data *d;
  int n; /* candidates of c */
} families;

static void families_close(families *f) {
  wb_discover_data_destroy(f->d);
  wb_candidates_destroy(f->c);
  wb_candidates_destroy(f->all);
  wb_qsm_destroy(f->q);
  wb_insect_destroy(f->ins);
  wb_model_destroy(f->m);
  wb_context_destroy(f->ctx);
}

/* The insect, model and library of the records (the first names the
 * insect); 0 on success, otherwise the exit status (message printed). */
static int families_setup(families *f, char **recs) {
  memset(f, 0, sizeof *f);
  wb_context *ctx = f->ctx = wb_context_create(1);
  wb_record *r0 = NULL;
  if (wb_record_read(recs[0], &r0, ctx) != WB_OK) return fail(ctx);
  const char *insect = wb_record_meta(r0, WB_META_INSECT);
  if (wb_insect_read(insect ? insect : "embedded:hawkmoth/insect.ini", &f->ins, ctx) != WB_OK ||
      wb_model_read("embedded:models/conventional.ini", &f->m, ctx) != WB_OK ||
      wb_model_read_coefficients(f->m, "embedded:coefficients/conventional-literature.ini",
                                 ctx) != WB_OK)
    return fail(ctx);
  wb_record_destroy(r0);
  f->q = wb_qsm_create(f->m, f->ins->wing, f->ins->density, f->ins->viscosity, 4096, ctx);
  f->all = wb_candidates_create(WB_CAND_DEFAULT | (families_lagged() ? WB_CAND_LAGGED : 0u), ctx);
  if (!f->q || !f->all) return fail(ctx);
  return 0;
}

/* The candidates in[j] of the library and the records' rows (right wing). */
static int families_rows(families *f, const unsigned char *in, int nrec, char **recs) {
  wb_context *ctx = f->ctx;
  const int total = wb_candidates_count(f->all);
  int *idx = malloc(sizeof *idx * (size_t)total);
  if (!idx) return 1;
  int n = 0;
  for (int j = 0; j < total; j++)
    if (in[j]) idx[n++] = j;
  f->n = n;
  f->c = wb_candidates_subset(f->all, n, idx, ctx);
  free(idx);
  f->d = wb_discover_data_create(f->m, NULL, ctx);
  if (!f->c || !f->d) return fail(ctx);
  for (int i = 0, block = 0; i < nrec; i++) {
    wb_record *r = NULL;
    if (wb_record_read(recs[i], &r, ctx) != WB_OK ||
        wb_discover_data_add_record(f->d, f->q, r, WB_RIGHT, block, ctx) != WB_OK)
      return fail(ctx);
    block += wb_record_wingbeat_count(r);
    wb_record_destroy(r);
  }
  return 0;
}

/* 0 on success; otherwise the exit status (message printed). */
static int families_open(families *f, int ncand, int nrec, char **recs) {
  int rc = families_setup(f, recs);
  if (rc) return rc;
  wb_context *ctx = f->ctx;
  const int lagged = families_lagged();
  const int total = wb_candidates_count(f->all);
  unsigned char *in = calloc((size_t)total, 1);
  if (!in) return 1;
  if (ncand > 0) { /* spread over the present library (its ids are the same) */
    wb_candidates *present = lagged ? wb_candidates_create(WB_CAND_DEFAULT, ctx) : NULL;
    const wb_candidates *from = lagged ? present : f->all;
    const int np = from ? wb_candidates_count(from) : 0;
    wb_candidates *spread = from ? wb_candidates_spread(from, ncand < np ? ncand : np, ctx) : NULL;
    if (!spread) return fail(ctx);
    for (int i = 0; i < wb_candidates_count(spread); i++)
      in[wb_candidates_find_id(f->all, wb_candidates_id(spread, i))] = 1;
    wb_candidates_destroy(spread);
    wb_candidates_destroy(present);
  }
  for (int j = 0; j < total; j++) /* every lagged candidate, as wingbeat discover --lagged */
    if (wb_candidates_lagged(f->all, j)) in[j] = 1;
  for (int t = 0; t < TABLE4_N; t++) {
    int j = wb_candidates_find(f->all, TABLE4[t].name);
    if (j < 0) {
      fprintf(stderr, "bench_discover: %s is not in the library\n", TABLE4[t].name);
      return 1;
    }
    in[j] = 1;
  }
  rc = families_rows(f, in, nrec, recs);
  free(in);
  return rc;
}

static int run_families(int ncand, int keep, int seeds, int nrec, char **recs) {
  families f;
  int rc = families_open(&f, ncand, nrec, recs);
  if (rc) return rc;
  wb_context *ctx = f.ctx;
  const wb_candidates *c = f.c;
  const wb_discover_data *d = f.d;
  const int n = f.n;
  const int lagged = families_lagged();
  printf("# %ld rows, %d candidates (%d spread + Table 4%s), keep %d, %d seeds\n",
         wb_discover_data_rows(d), n, ncand, lagged ? " + every lagged one" : "", keep, seeds);
  /* BENCH_IMPORTANCE=signed or magnitude: that rule only (default both) */
  const char *only = getenv("BENCH_IMPORTANCE");
  const int mag_from = only && strcmp(only, "magnitude") == 0,
            mag_to = only && strcmp(only, "signed") == 0 ? 0 : 1;
  wb_discover_result *res[2] = {NULL, NULL};
  for (int mag = mag_from; mag <= mag_to; mag++) {
    wb_discover_options o;
    wb_discover_options_default(&o);
    o.blas_threads = -1; /* as wingbeat discover */
    o.keep = keep;
    o.magnitude = mag;
    o.progress = getenv("BENCH_PROGRESS") ? stderr : NULL;
    if (getenv("BENCH_OWN_PCG")) o.own_pcg_iterations = atoi(getenv("BENCH_OWN_PCG"));
    const double tg = bench_now();
    wb_discover *w = wb_discover_create(c, d, &o, ctx);
    if (!w) return fail(ctx);
    bench_report("families_gram_pass_time", bench_now() - tg, "s", 1, 0.0);
    res[mag] = calloc((size_t)seeds, sizeof *res[mag]);
    int *kept = calloc((size_t)n, sizeof *kept);
    double t0 = bench_now();
    const char *how = mag ? "magnitude" : "signed";
    char fig[160];
    for (int s = 0; s < seeds; s++) {
      const double ts = bench_now();
      if (wb_discover_run(w, (uint64_t)s + 1, &res[mag][s], ctx) != WB_OK) return fail(ctx);
      for (int i = 0; i < res[mag][s].count; i++) kept[res[mag][s].survivor[i]]++;
      snprintf(fig, sizeof fig, "[seed=%d,%s]", s + 1, how);
      bench_report_suffixed("families_seed_time", bench_now() - ts, "s", 1, 0.0, fig);
      report_history(&res[mag][s], d, o.eig_all_limit, fig);
    }
    snprintf(fig, sizeof fig, "families_seed_time_%s", how);
    bench_report(fig, (bench_now() - t0) / seeds, "s", seeds, 0.0);
    const wb_discover_result *r1 = &res[mag][0];
    for (int t = 0; t < TABLE4_N; t++) {
      int j = wb_candidates_find(c, TABLE4[t].name);
      long rk = rank_of(r1, j);
      snprintf(fig, sizeof fig, "table4_%02d_%s_%s", TABLE4[t].paper_rank,
               rk > 0 ? "rank" : "dropped_at", how);
      bench_report(fig, (double)(rk > 0 ? rk : -rk), rk > 0 ? "rank" : "remaining", 1, 0.0);
      snprintf(fig, sizeof fig, "table4_%02d_kept_%s", TABLE4[t].paper_rank, how);
      bench_report(fig, kept[j], "seeds", seeds, 0.0);
      printf("# %-8s paper #%-3d %-40s seed 1: %s %ld, kept by %d/%d seeds\n", how,
             TABLE4[t].paper_rank, TABLE4[t].name, rk > 0 ? "rank" : "dropped at", rk > 0 ? rk : -rk,
             kept[j], seeds);
      print_per_seed(how, TABLE4[t].name, j, res[mag], seeds);
    }
    const int jl = lagged ? wb_candidates_find(c, LAGGED_MECHANISM) : -1;
    if (jl >= 0) {
      long rk = rank_of(r1, jl);
      snprintf(fig, sizeof fig, "lagged_mechanism_%s_%s", rk > 0 ? "rank" : "dropped_at", how);
      bench_report(fig, (double)(rk > 0 ? rk : -rk), rk > 0 ? "rank" : "remaining", 1, 0.0);
      snprintf(fig, sizeof fig, "lagged_mechanism_kept_%s", how);
      bench_report(fig, kept[jl], "seeds", seeds, 0.0);
      print_per_seed(how, LAGGED_MECHANISM, jl, res[mag], seeds);
    }
    int all_kept = 0, hist[11] = {0};
    double mean = 0.0;
    for (int i = 0; i < r1->count; i++) {
      int k = kept[r1->survivor[i]];
      all_kept += k == seeds;
      mean += (double)k / seeds / r1->count;
      hist[k * 10 / seeds]++;
    }
    snprintf(fig, sizeof fig, "stability_mean_%s", how);
    bench_report(fig, mean, "fraction", seeds, 0.0);
    snprintf(fig, sizeof fig, "survivors_kept_by_every_seed_%s", how);
    bench_report(fig, all_kept, "survivors", seeds, 0.0);
    printf("# %s: seed-1 survivors by stability decile (0.0 .. 1.0):", how);
    for (int k = 0; k <= 10; k++) printf(" %d", hist[k]);
    printf("\n# %s: seed-1 top 30:", how);
    for (int i = 0; i < r1->count && i < 30; i++)
      printf("%s %s (%d/%d)", i ? ";" : "", wb_candidates_name(c, r1->survivor[i]),
             kept[r1->survivor[i]], seeds);
    printf("\n");
    free(kept);
    wb_discover_destroy(w);
  }
  if (res[0] && res[1]) {
    int common = 0;
    for (int i = 0; i < res[0][0].count; i++)
      for (int k = 0; k < res[1][0].count; k++)
        common += res[0][0].survivor[i] == res[1][0].survivor[k];
    bench_report("survivor_overlap_signed_magnitude", (double)common / res[0][0].count,
                 "fraction", 1, 0.0);
  }
  for (int mag = 0; mag < 2; mag++) {
    for (int s = 0; res[mag] && s < seeds; s++) wb_discover_result_free(&res[mag][s]);
    free(res[mag]);
  }
  families_close(&f);
  bench_report("peak_rss", bench_peak_rss_mb(), "MB", 1, 0.0);
  return 0;
}

/* Correlation of Θ's columns over all rows (n × n, wb_discover_correlation). */
static double *column_correlation(const wb_discover *w) {
  const int n = wb_discover_columns(w);
  double *C = malloc(sizeof *C * (size_t)n * (size_t)n);
  int *cols = malloc(sizeof *cols * (size_t)n);
  if (cols)
    for (int j = 0; j < n; j++) cols[j] = j;
  if (!C || !cols || wb_discover_correlation(w, n, cols, C, NULL) != WB_OK) {
    free(C);
    C = NULL;
  }
  free(cols);
  return C;
}

/* R² of column j on the columns S[0..m-1] (correlation C, n columns):
 * c_jSᵀ (C_SS + 1e-10 I)⁻¹ c_jS by a Cholesky factorization in A (m × m)
 * and x (m). */
static double r_squared(const double *C, int n, const int *S, int m, int j, double *A,
                        double *x) {
  for (int a = 0; a < m; a++) {
    for (int b = 0; b <= a; b++) A[(size_t)a * m + b] = C[(size_t)S[a] * n + S[b]];
    A[(size_t)a * m + a] += 1e-10;
    x[a] = C[(size_t)S[a] * n + j];
  }
  for (int a = 0; a < m; a++) { /* A = L Lᵀ, L in the lower triangle */
    for (int b = 0; b < a; b++) {
      double v = A[(size_t)a * m + b];
      for (int k = 0; k < b; k++) v -= A[(size_t)a * m + k] * A[(size_t)b * m + k];
      A[(size_t)a * m + b] = v / A[(size_t)b * m + b];
    }
    double v = A[(size_t)a * m + a];
    for (int k = 0; k < a; k++) v -= A[(size_t)a * m + k] * A[(size_t)a * m + k];
    if (!(v > 0.0)) return NAN;
    A[(size_t)a * m + a] = sqrt(v);
  }
  double r2 = 0.0; /* ‖L⁻¹ c‖² */
  for (int a = 0; a < m; a++) {
    double v = x[a];
    for (int k = 0; k < a; k++) v -= A[(size_t)a * m + k] * x[k];
    x[a] = v / A[(size_t)a * m + a];
    r2 += x[a] * x[a];
  }
  return r2;
}

typedef struct rank_item {
  double imp, sd;
} rank_item;

static int cmp_item(const void *a, const void *b) {
  const double x = ((const rank_item *)a)->imp, y = ((const rank_item *)b)->imp;
  return (x > y) - (x < y);
}

static int uf_find(int *uf, int a) {
  while (uf[a] != a) a = uf[a] = uf[uf[a]];
  return a;
}

/* Seed stability of one variant of the elimination (README "Seed
 * stability"): survivors kept by every seed; the first step's agreement
 * (one step from the common start: how many of its N_elim drops every
 * seed makes); whether the survivors one seed has and seed 1 lacks are
 * stand-ins for seed 1's (largest |correlation| with one of seed 1's
 * missing survivors, R² on seed 1's survivors and the conventional
 * columns); survivor classes of columns correlated at |r| ≥ 0.99; the λ
 * grid positions seed 1's first halves chose. */
static int run_stability(int ncand, int keep, int seeds, int groups, int split_rows, int n_ave,
                         int nrec, char **recs) {
  families f;
  int rc = families_open(&f, ncand, nrec, recs);
  if (rc) return rc;
  wb_context *ctx = f.ctx;
  const int n = f.n, nc = wb_discover_data_conv_count(f.d), N = nc + n;
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.blas_threads = -1; /* as wingbeat discover */
  o.keep = keep;
  o.groups = groups;
  o.split_rows = split_rows;
  o.n_ave = n_ave;
  o.progress = getenv("BENCH_PROGRESS") ? stderr : NULL;
  const char *eal = getenv("BENCH_EIG_ALL_LIMIT"), *lmin = getenv("BENCH_LAMBDA_MIN");
  if (eal) o.eig_all_limit = atoi(eal);
  if (lmin) o.lambda_min = atof(lmin);
  printf("# %ld rows, %d candidates (%d spread + Table 4), keep %d, %d seeds, %d groups of %s, "
         "n_ave %d, eig_all_limit %d, lambda %.2g .. %.2g\n",
         wb_discover_data_rows(f.d), n, ncand, keep, seeds, groups,
         split_rows ? "rows" : "whole wingbeats", n_ave, o.eig_all_limit, o.lambda_min,
         o.lambda_max);
  bench_report("group_grams", groups * (double)N * (N + 1) / 2 * 8 / 1e6, "MB", 1, 0.0); /* packed */
  /* the first step alone: keep = n − N_elim(n) */
  const int ne = wb_discover_elim_count(n);
  o.keep = n - ne > keep ? n - ne : keep;
  wb_discover *w = wb_discover_create(f.c, f.d, &o, ctx);
  if (!w) return fail(ctx);
  int *dropped = calloc((size_t)n, sizeof *dropped), *kept = calloc((size_t)n, sizeof *kept);
  wb_discover_result *res = calloc((size_t)seeds, sizeof *res);
  if (!dropped || !kept || !res) return 1;
  double *m1 = calloc((size_t)n, sizeof *m1), *m2 = calloc((size_t)n, sizeof *m2);
  if (!m1 || !m2) return 1;
  for (int s = 0; s < seeds; s++) {
    wb_discover_result r;
    if (wb_discover_run(w, (uint64_t)s + 1, &r, ctx) != WB_OK) return fail(ctx);
    for (int j = 0; j < n; j++) dropped[j] += r.eliminated_at[j] != 0;
    for (int i = 0; i < r.count; i++) {
      m1[r.survivor[i]] += r.importance[i];
      m2[r.survivor[i]] += r.importance[i] * r.importance[i];
    }
    wb_discover_result_free(&r);
  }
  wb_discover_destroy(w);
  int by_all = 0, by_some = 0;
  for (int j = 0; j < n; j++) {
    by_all += dropped[j] == seeds;
    by_some += dropped[j] > 0;
  }
  bench_report("first_step_dropped_by_every_seed", by_all, "candidates", seeds, 0.0);
  bench_report("first_step_dropped_by_some_seed", by_some, "candidates", seeds, 0.0);
  /* candidates no seed dropped: the importance's spread between the seeds
   * (coefficient of variation, median), and near the boundary (the
   * 3 N_elim + 10 lowest by mean) the spread over the gap between
   * neighbours */
  rank_item *low = malloc(sizeof *low * (size_t)n);
  double *cv = malloc(sizeof *cv * (size_t)n);
  if (!low || !cv) return 1;
  int nk = 0;
  for (int j = 0; j < n; j++) {
    if (dropped[j]) continue;
    const double mean = m1[j] / seeds, sd = sqrt(fmax(m2[j] / seeds - mean * mean, 0.0));
    low[nk] = (rank_item){mean, sd};
    cv[nk++] = mean > 0.0 ? sd / mean : 0.0;
  }
  qsort(cv, (size_t)nk, sizeof *cv, bench_cmp);
  qsort(low, (size_t)nk, sizeof *low, cmp_item);
  const int nl = nk < 3 * ne + 10 ? nk : 3 * ne + 10;
  double sd_sum = 0.0;
  for (int i = 1; i < nl; i++) sd_sum += low[i].sd;
  const double tie = nl > 1 && low[nl - 1].imp > low[0].imp
                         ? sd_sum / (nl - 1) / ((low[nl - 1].imp - low[0].imp) / (nl - 1))
                         : 0.0;
  bench_report("first_step_importance_cv_median", nk ? cv[nk / 2] : 0.0, "fraction", seeds, 0.0);
  bench_report("first_step_boundary_spread_over_gap", tie, "ratio", seeds, 0.0);
  printf("# first step (%d candidates, N_elim %d): %d dropped by every seed, %d by some; "
         "importance between seeds: median coefficient of variation %.3f, near the boundary "
         "the spread %.1f times the gap between neighbours\n",
         n, ne, by_all, by_some, nk ? cv[nk / 2] : 0.0, tie);
  free(low);
  free(cv);
  free(m1);
  free(m2);
  o.keep = keep;
  w = wb_discover_create(f.c, f.d, &o, ctx);
  if (!w) return fail(ctx);
  double t0 = bench_now();
  for (int s = 0; s < seeds; s++) {
    if (wb_discover_run(w, (uint64_t)s + 1, &res[s], ctx) != WB_OK) return fail(ctx);
    for (int i = 0; i < res[s].count; i++) kept[res[s].survivor[i]]++;
  }
  bench_report("stability_seed_time", (bench_now() - t0) / seeds, "s", seeds, 0.0);
  const wb_discover_result *r1 = &res[0];
  int every = 0, some = 0;
  double mean = 0.0;
  for (int j = 0; j < n; j++) {
    every += kept[j] == seeds;
    some += kept[j] > 0;
  }
  for (int i = 0; i < r1->count; i++) mean += (double)kept[r1->survivor[i]] / seeds / r1->count;
  bench_report("survivors_kept_by_every_seed", every, "survivors", seeds, 0.0);
  bench_report("survivors_kept_by_some_seed", some, "candidates", seeds, 0.0);
  bench_report("stability_mean", mean, "fraction", seeds, 0.0);
  printf("# kept by every seed %d of %d, by some seed %d; Table 4 kept by", every, keep, some);
  for (int t = 0; t < TABLE4_N; t++) printf(" %d", kept[wb_candidates_find(f.c, TABLE4[t].name)]);
  printf(" seeds (paper order)\n");
  double *C = column_correlation(w);
  int *S = malloc(sizeof *S * (size_t)(nc + keep)), *uf = malloc(sizeof *uf * (size_t)n);
  double *A = malloc(sizeof *A * (size_t)(nc + keep) * (size_t)(nc + keep)),
         *x = malloc(sizeof *x * (size_t)(nc + keep));
  unsigned char *in1 = calloc((size_t)n, 1), *ins = calloc((size_t)n, 1);
  if (!C || !S || !uf || !A || !x || !in1 || !ins) return 1;
  const int m = nc + r1->count;
  for (int j = 0; j < nc; j++) S[j] = j;
  for (int i = 0; i < r1->count; i++) {
    S[nc + i] = nc + r1->survivor[i];
    in1[r1->survivor[i]] = 1;
  }
  int swaps = 0, partner99 = 0, span99 = 0;
  double r2sum = 0.0;
  for (int s = 1; s < seeds; s++) {
    memset(ins, 0, (size_t)n);
    for (int i = 0; i < res[s].count; i++) ins[res[s].survivor[i]] = 1;
    for (int j = 0; j < n; j++) {
      if (!ins[j] || in1[j]) continue;
      double mx = 0.0;
      for (int k = 0; k < n; k++)
        if (in1[k] && !ins[k]) mx = fmax(mx, fabs(C[(size_t)(nc + j) * N + nc + k]));
      const double r2 = r_squared(C, N, S, m, nc + j, A, x);
      swaps++;
      partner99 += mx >= 0.99;
      r2sum += r2;
      span99 += r2 >= 0.99;
    }
  }
  bench_report("swaps_vs_seed1", swaps, "candidates", seeds, 0.0);
  bench_report("swaps_partner_corr_0.99", partner99, "candidates", seeds, 0.0);
  bench_report("swaps_r2_on_seed1_mean", swaps ? r2sum / swaps : 0.0, "R2", seeds, 0.0);
  bench_report("swaps_r2_on_seed1_0.99", span99, "candidates", seeds, 0.0);
  printf("# survivors of seeds 2..%d that seed 1 lacks: %d; a partner among seed 1's missing "
         "survivors with |r| >= 0.99: %d; R^2 on seed 1's survivors + conventional: mean %.3f, "
         ">= 0.99: %d\n",
         seeds, swaps, partner99, swaps ? r2sum / swaps : 0.0, span99);
  /* classes of candidates linked by |r| ≥ 0.99 */
  for (int j = 0; j < n; j++) uf[j] = j;
  for (int j = 0; j < n; j++)
    for (int k = 0; k < j; k++)
      if (fabs(C[(size_t)(nc + j) * N + nc + k]) >= 0.99) uf[uf_find(uf, j)] = uf_find(uf, k);
  int *ck = calloc((size_t)n, sizeof *ck), classes = 0, classes_every = 0;
  if (!ck) return 1;
  for (int s = 0; s < seeds; s++) {
    memset(ins, 0, (size_t)n);
    for (int i = 0; i < res[s].count; i++) ins[uf_find(uf, res[s].survivor[i])] = 1;
    for (int j = 0; j < n; j++) ck[j] += ins[j];
  }
  memset(ins, 0, (size_t)n);
  for (int i = 0; i < r1->count; i++) {
    const int root = uf_find(uf, r1->survivor[i]);
    if (ins[root]) continue;
    ins[root] = 1;
    classes++;
    classes_every += ck[root] == seeds;
  }
  bench_report("survivor_classes_0.99", classes, "classes", seeds, 0.0);
  bench_report("survivor_classes_0.99_kept_by_every_seed", classes_every, "classes", seeds, 0.0);
  printf("# seed 1's survivors in %d classes of |r| >= 0.99, %d kept by every seed\n", classes,
         classes_every);
  /* λ grid positions of seed 1's first halves */
  int at[64] = {0};
  for (int k = 0; k < r1->steps; k++) {
    const double t = log(r1->history[k].lambda / o.lambda_min) / log(o.lambda_max / o.lambda_min);
    const int l = o.n_lambda > 1 ? (int)lround(t * (o.n_lambda - 1)) : 0;
    if (l >= 0 && l < 64) at[l]++;
  }
  printf("# seed 1, lambda of each step's first half, steps per grid value (%.0e .. %.0e):",
         o.lambda_min, o.lambda_max);
  for (int l = 0; l < o.n_lambda && l < 64; l++) printf(" %d", at[l]);
  int most = 0;
  for (int k = 0; k < r1->steps; k++)
    if (fabs(r1->history[k].lambda / o.lambda_min - 1.0) < 1e-9 && r1->history[k].remaining > most)
      most = r1->history[k].remaining;
  printf("; at %.0e with at most %d candidates left\n", o.lambda_min, most);
  free(ck);
  free(C);
  free(S);
  free(uf);
  free(A);
  free(x);
  free(in1);
  free(ins);
  for (int s = 0; s < seeds; s++) wb_discover_result_free(&res[s]);
  free(res);
  free(kept);
  free(dropped);
  wb_discover_destroy(w);
  families_close(&f);
  return 0;
}

/* The export of an earlier discovery screened again (wingbeat discover
 * --export-max-correlation) without its elimination: the survivors of
 * RANKED (a ranked.csv) in rank order, their correlation over the records'
 * rows (the Gram pass of these columns only), for each R of a
 * comma-separated list the survivors screened out (rank, id, twin's rank
 * and id, r) and the 24 exported ids. */
static int run_screen(const char *ranked, const char *rlist, int nrec, char **recs) {
  families f;
  int rc = families_setup(&f, recs);
  if (rc) return rc;
  FILE *in = fopen(ranked, "r");
  if (!in) {
    fprintf(stderr, "bench_discover: cannot open %s\n", ranked);
    return 1;
  }
  const int total = wb_candidates_count(f.all);
  int *order = malloc(sizeof *order * (size_t)total), m = 0;
  unsigned char *use = calloc((size_t)total, 1);
  if (!order || !use) return 1;
  char line[1024];
  long id;
  while (fgets(line, sizeof line, in))
    if (sscanf(line, "%*d,%ld,", &id) == 1) {
      const int j = wb_candidates_find_id(f.all, id);
      if (j < 0 || use[j]) {
        fprintf(stderr, "bench_discover: %s: id %ld unknown or repeated\n", ranked, id);
        return 1;
      }
      use[j] = 1;
      order[m++] = j;
    }
  fclose(in);
  if ((rc = families_rows(&f, use, nrec, recs))) return rc;
  wb_discover_options o;
  wb_discover_options_default(&o);
  o.keep = m;
  wb_discover *w = wb_discover_create(f.c, f.d, &o, f.ctx);
  if (!w) return fail(f.ctx);
  const int nc = wb_discover_data_conv_count(f.d);
  const double *pt = wb_discover_data_point(f.d);
  printf("# %ld rows, %d survivors of %s, point %.17g,%.17g,%.17g\n", wb_discover_rows(w), m,
         ranked, pt[0], pt[1], pt[2]);
  int *cols = malloc(sizeof *cols * (size_t)m), *by = malloc(sizeof *by * (size_t)m);
  double *rb = malloc(sizeof *rb * (size_t)m);
  if (!cols || !by || !rb) return 1;
  for (int i = 0; i < m; i++) cols[i] = nc + wb_candidates_find_id(f.c, wb_candidates_id(f.all, order[i]));
  for (const char *p = rlist; *p;) {
    char *end;
    const double R = strtod(p, &end);
    int kept;
    if (end == p || wb_discover_screen(w, m, cols, R, by, rb, &kept, f.ctx) != WB_OK)
      return fail(f.ctx);
    printf("# R %g: %d of %d kept\n", R, kept, m);
    for (int i = 0; i < m; i++)
      if (by[i] >= 0)
        printf("screened %g %d %ld %d %ld %.6f\n", R, i + 1, wb_candidates_id(f.all, order[i]),
               by[i] + 1, wb_candidates_id(f.all, order[by[i]]), rb[i]);
    printf("export %g", R);
    for (int i = 0, k = 0; i < m && k < 24; i++)
      if (by[i] < 0) {
        printf(" %ld", wb_candidates_id(f.all, order[i]));
        k++;
      }
    printf("\n");
    p = *end == ',' ? end + 1 : end;
  }
  free(cols);
  free(by);
  free(rb);
  free(order);
  free(use);
  wb_discover_destroy(w);
  families_close(&f);
  return 0;
}

int main(int argc, char **argv) {
  if (argc >= 6 && strcmp(argv[1], "--families") == 0)
    return run_families(atoi(argv[2]), atoi(argv[3]), atoi(argv[4]), argc - 5, argv + 5);
  if (argc >= 9 && strcmp(argv[1], "--stability") == 0)
    return run_stability(atoi(argv[2]), atoi(argv[3]), atoi(argv[4]), atoi(argv[5]),
                         atoi(argv[6]), atoi(argv[7]), argc - 8, argv + 8);
  if (argc >= 5 && strcmp(argv[1], "--screen") == 0)
    return run_screen(argv[2], argv[3], argc - 4, argv + 4);
  if (argc == 5 && strcmp(argv[1], "--size") == 0)
    return run_size(atol(argv[2]), atoi(argv[3]), atoi(argv[4]), NULL);
  if (argc == 6 && strcmp(argv[1], "--export") == 0)
    return run_size(atol(argv[3]), atoi(argv[4]), atoi(argv[5]), argv[2]);
  if (argc > 2 || (argc == 2 && argv[1][0] == '-')) {
    fprintf(stderr, "usage: bench_discover [REPEATS] | --size ROWS CANDIDATES KEEP |\n"
                    "       --export FILE ROWS CANDIDATES KEEP |\n"
                    "       --families CANDIDATES KEEP SEEDS RECORD... |\n"
                    "       --stability CANDIDATES KEEP SEEDS GROUPS SPLIT_ROWS N_AVE RECORD... |\n"
                    "       --screen RANKED.csv R[,R...] RECORD...\n");
    return 2;
  }
  const int quick = getenv("WB_BENCH_QUICK") != NULL;
  if (gram_scaling(quick)) return 1;
  return quick ? run_size(2000, 200, 50, NULL) : run_size(8000, 600, 100, NULL);
}
