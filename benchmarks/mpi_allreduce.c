/* Open MPI's in-place sum (MPI_Allreduce, MPI_SUM, doubles) on this
 * machine: the collective that combines the discovery's group Grams and
 * the sweep's and fit's sums across ranks (README "Running on a cluster",
 * its projection). A helper run by bench_discover_mpi under mpirun, not a
 * benchmark of its own.
 *
 * Usage: mpirun -np P mpi_allreduce MEGABYTES...
 * For each size, after one untimed call, the median and spread of REPEATS
 * timed calls (each between two barriers, the slowest rank's time); rank 0
 * prints
 *   mpi.allreduce_time[ranks=P,MB=S]        s
 *   mpi.allreduce_bandwidth[ranks=P,MB=S]   GB/s, S / time (the vector's
 *                                           bytes over the call's time)
 * and, above 16 MB, the same in 16 MB pieces (",pieces=16MB"), one call
 * each, as wb_cli_mpi_combine sends large arrays.
 * as the other benchmark programs do (bench_util.h). */
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>

#include "bench_util.h"

enum { REPEATS = 5 };
#define PIECE ((size_t)1 << 21) /* doubles, 16.8 MB: wb_cli_mpi_combine's piece */

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  int rc = 0;
  for (int a = 1; a < argc && rc == 0; a++) {
    const double mb = strtod(argv[a], NULL);
    const size_t n = mb > 0.0 && mb < 1e4 ? (size_t)(mb * 1e6 / sizeof(double)) : 0;
    double *v = n ? malloc(n * sizeof *v) : NULL;
    int ok = v != NULL, all_ok = 0;
    MPI_Allreduce(&ok, &all_ok, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (!all_ok) {
      if (rank == 0) fprintf(stderr, "mpi_allreduce: %g MB: need 0 < MB < 10000 and the memory for it\n", mb);
      free(v);
      rc = 1;
      break;
    }
    for (size_t i = 0; i < n; i++) v[i] = (double)(i % 1000) * 1e-3 + rank;
    /* whole, then (above PIECE) in pieces as wb_cli_mpi_combine sends it */
    for (int pieces = 0; pieces < 2 && (pieces == 0 || n > PIECE); pieces++) {
      const size_t step = pieces ? PIECE : n;
      double t[REPEATS];
      for (int r = -1; r < REPEATS; r++) {
        MPI_Barrier(MPI_COMM_WORLD);
        const double t0 = bench_now();
        for (size_t i = 0; i < n; i += step)
          MPI_Allreduce(MPI_IN_PLACE, v + i, (int)(n - i < step ? n - i : step), MPI_DOUBLE,
                        MPI_SUM, MPI_COMM_WORLD);
        double dt = bench_now() - t0, slowest = dt;
        MPI_Allreduce(&dt, &slowest, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
        if (r >= 0) t[r] = slowest;
      }
      if (rank == 0) {
        double median, spread;
        char name[128];
        const char *how = pieces ? ",pieces=16MB" : "";
        bench_stats(t, REPEATS, &median, &spread);
        snprintf(name, sizeof name, "mpi.allreduce_time[ranks=%d,MB=%g%s]", ranks, mb, how);
        bench_report(name, median, "s", REPEATS, spread);
        snprintf(name, sizeof name, "mpi.allreduce_bandwidth[ranks=%d,MB=%g%s]", ranks, mb, how);
        bench_report(name, mb * 1e-3 / median, "GB/s", REPEATS, spread);
      }
    }
    free(v);
  }
  MPI_Finalize();
  return rc;
}
