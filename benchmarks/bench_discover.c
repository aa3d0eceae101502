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
 *                                   survivors; time per seed
 * BENCH_PROGRESS=1 prints the progress lines of wb_discover; with --size,
 * BENCH_PCG=K sets the option pcg_max_iterations (0: every later half by
 * Cholesky, the path before conjugate gradients), and the figures include
 * the conjugate-gradient counts summed over the steps.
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
  bench_report("elimination_steps", r.steps, "steps", 1, 0.0);
  long pcg[3] = {0, 0, 0};
  for (int i = 0; i < r.steps; i++) {
    pcg[0] += r.history[i].pcg_solves;
    pcg[1] += r.history[i].pcg_fallbacks;
    pcg[2] += r.history[i].pcg_iterations;
  }
  bench_report("pcg_solves", (double)pcg[0], "halves", 1, 0.0);
  bench_report("pcg_fallbacks", (double)pcg[1], "halves", 1, 0.0);
  bench_report("pcg_iterations", (double)pcg[2], "iterations", 1, 0.0);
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

static int run_families(int ncand, int keep, int seeds, int nrec, char **recs) {
  wb_context *ctx = wb_context_create(1);
  wb_model *m = NULL;
  wb_insect *ins = NULL;
  wb_record *r0 = NULL;
  if (wb_record_read(recs[0], &r0, ctx) != WB_OK) return fail(ctx);
  const char *insect = wb_record_meta(r0, WB_META_INSECT);
  if (wb_insect_read(insect ? insect : "embedded:hawkmoth/insect.ini", &ins, ctx) != WB_OK ||
      wb_model_read("embedded:models/conventional.ini", &m, ctx) != WB_OK ||
      wb_model_read_coefficients(m, "embedded:coefficients/conventional-literature.ini", ctx) !=
          WB_OK)
    return fail(ctx);
  wb_record_destroy(r0);
  wb_qsm *q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, 4096, ctx);
  wb_candidates *all = wb_candidates_create(WB_CAND_DEFAULT, ctx);
  if (!q || !all) return fail(ctx);
  /* subset: evenly spread (as wingbeat discover --max-candidates) + Table 4 */
  const int total = wb_candidates_count(all);
  unsigned char *in = calloc((size_t)total, 1);
  int *idx = malloc(sizeof *idx * (size_t)(total));
  if (ncand > 0) {
    wb_candidates *spread = wb_candidates_spread(all, ncand < total ? ncand : total, ctx);
    if (!spread) return fail(ctx);
    for (int i = 0; i < wb_candidates_count(spread); i++)
      in[wb_candidates_find_id(all, wb_candidates_id(spread, i))] = 1;
    wb_candidates_destroy(spread);
  }
  for (int t = 0; t < TABLE4_N; t++) {
    int j = wb_candidates_find(all, TABLE4[t].name);
    if (j < 0) {
      fprintf(stderr, "bench_discover: %s is not in the library\n", TABLE4[t].name);
      return 1;
    }
    in[j] = 1;
  }
  int n = 0;
  for (int j = 0; j < total; j++)
    if (in[j]) idx[n++] = j;
  wb_candidates *c = wb_candidates_subset(all, n, idx, ctx);
  wb_discover_data *d = wb_discover_data_create(m, NULL, ctx);
  if (!c || !d) return fail(ctx);
  for (int i = 0, block = 0; i < nrec; i++) {
    wb_record *r = NULL;
    if (wb_record_read(recs[i], &r, ctx) != WB_OK ||
        wb_discover_data_add_record(d, q, r, WB_RIGHT, block, ctx) != WB_OK)
      return fail(ctx);
    block += wb_record_wingbeat_count(r);
    wb_record_destroy(r);
  }
  printf("# %ld rows, %d candidates (%d spread + Table 4), keep %d, %d seeds\n",
         wb_discover_data_rows(d), n, ncand, keep, seeds);
  wb_discover_result *res[2];
  for (int mag = 0; mag < 2; mag++) {
    wb_discover_options o;
    wb_discover_options_default(&o);
    o.blas_threads = -1; /* as wingbeat discover */
    o.keep = keep;
    o.magnitude = mag;
    o.progress = getenv("BENCH_PROGRESS") ? stderr : NULL;
    wb_discover *w = wb_discover_create(c, d, &o, ctx);
    if (!w) return fail(ctx);
    res[mag] = calloc((size_t)seeds, sizeof *res[mag]);
    int *kept = calloc((size_t)n, sizeof *kept);
    double t0 = bench_now();
    for (int s = 0; s < seeds; s++) {
      if (wb_discover_run(w, (uint64_t)s + 1, &res[mag][s], ctx) != WB_OK) return fail(ctx);
      for (int i = 0; i < res[mag][s].count; i++) kept[res[mag][s].survivor[i]]++;
    }
    const char *how = mag ? "magnitude" : "signed";
    char fig[160];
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
  int common = 0;
  for (int i = 0; i < res[0][0].count; i++)
    for (int k = 0; k < res[1][0].count; k++) common += res[0][0].survivor[i] == res[1][0].survivor[k];
  bench_report("survivor_overlap_signed_magnitude", (double)common / res[0][0].count, "fraction",
               1, 0.0);
  for (int mag = 0; mag < 2; mag++) {
    for (int s = 0; s < seeds; s++) wb_discover_result_free(&res[mag][s]);
    free(res[mag]);
  }
  free(in);
  free(idx);
  wb_discover_data_destroy(d);
  wb_candidates_destroy(c);
  wb_candidates_destroy(all);
  wb_qsm_destroy(q);
  wb_insect_destroy(ins);
  wb_model_destroy(m);
  wb_context_destroy(ctx);
  return 0;
}

int main(int argc, char **argv) {
  if (argc >= 6 && strcmp(argv[1], "--families") == 0)
    return run_families(atoi(argv[2]), atoi(argv[3]), atoi(argv[4]), argc - 5, argv + 5);
  if (argc == 5 && strcmp(argv[1], "--size") == 0)
    return run_size(atol(argv[2]), atoi(argv[3]), atoi(argv[4]), NULL);
  if (argc == 6 && strcmp(argv[1], "--export") == 0)
    return run_size(atol(argv[3]), atoi(argv[4]), atoi(argv[5]), argv[2]);
  if (argc > 2 || (argc == 2 && argv[1][0] == '-')) {
    fprintf(stderr, "usage: bench_discover [REPEATS] | --size ROWS CANDIDATES KEEP |\n"
                    "       --export FILE ROWS CANDIDATES KEEP |\n"
                    "       --families CANDIDATES KEEP SEEDS RECORD...\n");
    return 2;
  }
  const int quick = getenv("WB_BENCH_QUICK") != NULL;
  if (gram_scaling(quick)) return 1;
  return quick ? run_size(2000, 200, 50, NULL) : run_size(8000, 600, 100, NULL);
}
