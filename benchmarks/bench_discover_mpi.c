/* Discovery across MPI ranks: `wingbeat discover` on flight records with
 * reference forces, serially and under `mpirun -np 2` (record i on rank
 * i mod 2, the Gram parts summed across the ranks, the seeds spread;
 * README "Running on a cluster"). Wall times of rank 0 from the run's
 * run.json (wall_time_s):
 *   discover_mpi.rows_serial_time, .rows_mpi2_time     s, reading the
 *                           records and forming their rows (QSM evaluations);
 *   discover_mpi.gram_serial_time, .gram_mpi2_time     s, the Gram pass
 *                           (with the sums across the ranks);
 *   discover_mpi.elimination_serial_time, .elimination_mpi2_time   s, the
 *                           seeds' eliminations;
 *   discover_mpi.command_serial_time, .command_mpi2_time   s, the whole
 *                           command (mpirun's start of the processes too);
 *   discover_mpi.gram_efficiency_mpi2   gram serial / (2 × gram mpi2);
 *   discover_mpi.speedup_mpi2_command   command serial / command mpi2;
 *   machine.load_average    the 1-minute load average before the runs
 *                           (above 0.5 the other core was not free);
 *   mpi.allreduce_time[ranks=2,MB=S], mpi.allreduce_bandwidth[...]   the
 *                           in-place sum of S MB on 2 ranks (mpi_allreduce.c:
 *                           1, 16, 126 and 252 MB, the last a 5,615-candidate
 *                           Gram; quick: 1 and 16), for the cluster projection.
 * Data: RECORDS (12) of the App. C fruit-fly training records (`wingbeat
 * dataset generate`, about 5,000 rows each; 60,000 rows) with `dataset
 * reference` forces, 400 candidates down to 380 over 2 seeds (quick: 2
 * records, 120 candidates to 100). Medians of 3 rounds (quick: 1), each
 * running serial then mpi2. Needs a build with MPI (WB_WITH_MPI).
 * Usage: bench_discover_mpi [repeats, ignored] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_util.h"

#if defined(WB_BENCH_CLI) && defined(WB_BENCH_MPIEXEC)
#include <unistd.h>

enum { PHASES = 3, ROUNDS_MAX = 5 };
static const char *const PHASE[PHASES] = {"rows", "gram_pass", "elimination"};
static const char *const FIGURE[PHASES] = {"rows", "gram", "elimination"};

static void run(const char *cmd) {
  if (system(cmd) != 0) {
    fprintf(stderr, "bench_discover_mpi: failed: %s\n", cmd);
    exit(1);
  }
}

/* The phases' wall times of run.json (cJSON's printed form, one key a line). */
static void phase_times(const char *path, double *t) {
  FILE *f = fopen(path, "r");
  char line[256];
  for (int k = 0; k < PHASES; k++) t[k] = NAN;
  while (f && fgets(line, sizeof line, f))
    for (int k = 0; k < PHASES; k++) {
      char key[64];
      snprintf(key, sizeof key, "\"%s\":", PHASE[k]);
      const char *at = strstr(line, key);
      if (at) t[k] = strtod(at + strlen(key), NULL);
    }
  if (f) fclose(f);
}

/* One discovery, serial (ranks 1) or on 2 ranks: the command's wall time. */
static double discover(const char *dir, const char *args, int ranks, double *t) {
  char cmd[4096], json[1200];
  snprintf(cmd, sizeof cmd, "cd %s && %s%s %s discover %s --out out%d >/dev/null", dir,
           ranks > 1 ? WB_BENCH_MPIEXEC : "", ranks > 1 ? " --oversubscribe -np 2" : "",
           WB_BENCH_CLI, args, ranks);
  const double t0 = bench_now();
  run(cmd);
  const double wall = bench_now() - t0;
  snprintf(json, sizeof json, "%s/out%d/run.json", dir, ranks);
  phase_times(json, t);
  return wall;
}

static void report_median(const char *figure, double *v, int n, const char *unit) {
  double median, spread;
  bench_stats(v, n, &median, &spread);
  bench_report(figure, median, unit, n, spread);
}

int main(void) {
  const int quick = getenv("WB_BENCH_QUICK") != NULL;
  const int records = quick ? 2 : 12, rounds = quick ? 1 : 3;
  if (geteuid() == 0) { /* mpirun refuses root unless told */
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  }
  char dir[] = "/tmp/bench_discover_mpi.XXXXXX", cmd[4096], args[512];
  if (!mkdtemp(dir)) return 1;
  snprintf(cmd, sizeof cmd,
           "cd %s && %s dataset generate --insect fruitfly --out gen >/dev/null && "
           "%s dataset reference --data $(ls gen/fruitfly_v*.csv | head -%d) --noise 0.02 "
           "--out ref >/dev/null",
           dir, WB_BENCH_CLI, WB_BENCH_CLI, records);
  run(cmd);
  snprintf(args, sizeof args, "--data ref/*.csv --max-candidates %d --keep %d --seeds 2 "
           "--baseline 0 --quiet", quick ? 120 : 400, quick ? 100 : 380);
  bench_report("machine.load_average", bench_load_average(), "1", 1, 0.0);
  double t1[ROUNDS_MAX][PHASES], t2[ROUNDS_MAX][PHASES], c1[ROUNDS_MAX], c2[ROUNDS_MAX];
  double eff[ROUNDS_MAX], speedup[ROUNDS_MAX], v[ROUNDS_MAX];
  for (int r = 0; r < rounds; r++) {
    c1[r] = discover(dir, args, 1, t1[r]);
    c2[r] = discover(dir, args, 2, t2[r]);
    eff[r] = t1[r][1] / (2.0 * t2[r][1]);
    speedup[r] = c1[r] / c2[r];
  }
  char name[128];
  for (int k = 0; k < PHASES; k++)
    for (int ranks = 1; ranks <= 2; ranks++) {
      for (int r = 0; r < rounds; r++) v[r] = ranks == 1 ? t1[r][k] : t2[r][k];
      snprintf(name, sizeof name, "discover_mpi.%s_%s_time[records=%d]", FIGURE[k],
               ranks == 1 ? "serial" : "mpi2", records);
      report_median(name, v, rounds, "s");
    }
  snprintf(name, sizeof name, "discover_mpi.command_serial_time[records=%d]", records);
  report_median(name, c1, rounds, "s");
  snprintf(name, sizeof name, "discover_mpi.command_mpi2_time[records=%d]", records);
  report_median(name, c2, rounds, "s");
  report_median("discover_mpi.gram_efficiency_mpi2", eff, rounds, "1");
  report_median("discover_mpi.speedup_mpi2_command", speedup, rounds, "x");
  fflush(stdout);
  snprintf(cmd, sizeof cmd, "%s --oversubscribe -np 2 %s %s", WB_BENCH_MPIEXEC,
           WB_BENCH_ALLREDUCE, quick ? "1 16" : "1 16 126 252");
  run(cmd);
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  run(cmd);
  return 0;
}

#else
int main(void) {
  printf("skipped: discover_mpi: built without MPI (WB_WITH_MPI, libopenmpi-dev)\n");
  return 0;
}
#endif
