/* MPI start, rank and collective checks (cli_mpi.h); without Open MPI
 * (WB_HAVE_MPI undefined) one process of rank 0. */
#include "cli_mpi.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef WB_HAVE_MPI
#include <mpi.h>

static int started;

/* mpirun (Open MPI, or a PMI launcher such as Slurm's srun) says so in the
 * environment; a plain `wingbeat sweep` never starts MPI. */
static int launched_by_mpirun(void) {
  return getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMIX_RANK") || getenv("PMI_SIZE");
}

int wb_cli_mpi_begin(void) {
  if (!started && launched_by_mpirun()) {
    int provided;
    /* rank 0 runs points on a thread that never calls MPI */
    MPI_Init_thread(NULL, NULL, MPI_THREAD_FUNNELED, &provided);
    started = 1;
  }
  return wb_cli_mpi_size();
}

int wb_cli_mpi_rank(void) {
  int rank = 0;
  if (started) MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  return rank;
}

int wb_cli_mpi_size(void) {
  int size = 1;
  if (started) MPI_Comm_size(MPI_COMM_WORLD, &size);
  return size;
}

int wb_cli_mpi_all(int ok) {
  int all = ok;
  if (started) MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_LAND, MPI_COMM_WORLD);
  return all;
}

void wb_cli_mpi_sum(long *v, int n) {
  if (started) MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
}

wb_status wb_cli_mpi_agree(wb_status st, wb_context *ctx) {
  if (!started) return st;
  const int rank = wb_cli_mpi_rank();
  int first = st == WB_OK ? wb_cli_mpi_size() : rank;
  MPI_Allreduce(MPI_IN_PLACE, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (first == wb_cli_mpi_size()) return WB_OK;
  struct {
    int status;
    char message[1000];
  } failure = {(int)st, ""};
  if (rank == first) snprintf(failure.message, sizeof failure.message, "%s", wb_context_message(ctx));
  MPI_Bcast(&failure, (int)sizeof failure, MPI_BYTE, first, MPI_COMM_WORLD);
  if (st != WB_OK) return st;
  return wb_fail(ctx, (wb_status)failure.status, "rank %d: %s", first, failure.message);
}

/* Large arrays go in pieces of 2^21 doubles (16.8 MB): counts of an MPI
 * call are ints, and Open MPI's in-place sum between processes on one node
 * ran at 0.5 GB/s for 126 and 252 MB in one call but 6 GB/s in these pieces
 * (benchmarks/mpi_allreduce.c, 2 ranks, idle). */
enum { MPI_PIECE = 1 << 21 };

void wb_cli_mpi_combine(double *v, size_t n, int max) {
  if (!started) return;
  for (size_t i = 0; i < n; i += MPI_PIECE) {
    const int m = (int)(n - i < MPI_PIECE ? n - i : MPI_PIECE);
    MPI_Allreduce(MPI_IN_PLACE, v + i, m, MPI_DOUBLE, max ? MPI_MAX : MPI_SUM, MPI_COMM_WORLD);
  }
}

void wb_cli_mpi_broadcast(void *buf, size_t n, int root) {
  if (!started) return;
  for (size_t i = 0; i < n; i += MPI_PIECE) {
    const int m = (int)(n - i < MPI_PIECE ? n - i : MPI_PIECE);
    MPI_Bcast((char *)buf + i, m, MPI_BYTE, root, MPI_COMM_WORLD);
  }
}

void wb_cli_mpi_send(const void *buf, size_t n, int to) {
  unsigned long long len = n;
  MPI_Send(&len, 1, MPI_UNSIGNED_LONG_LONG, to, 0, MPI_COMM_WORLD);
  for (size_t i = 0; i < n; i += MPI_PIECE) {
    const int m = (int)(n - i < MPI_PIECE ? n - i : MPI_PIECE);
    MPI_Send((const char *)buf + i, m, MPI_BYTE, to, 0, MPI_COMM_WORLD);
  }
}

void *wb_cli_mpi_receive(int from, size_t *n) {
  unsigned long long len = 0;
  MPI_Recv(&len, 1, MPI_UNSIGNED_LONG_LONG, from, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  char *buf = malloc(len + 1), drop[4096];
  for (size_t i = 0; i < len; i += buf ? MPI_PIECE : sizeof drop) {
    const size_t piece = buf ? MPI_PIECE : sizeof drop;
    const int m = (int)(len - i < piece ? len - i : piece);
    MPI_Recv(buf ? buf + i : drop, m, MPI_BYTE, from, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  }
  if (buf) buf[len] = 0;
  *n = buf ? (size_t)len : 0;
  return buf;
}

void wb_cli_mpi_end(void) {
  if (started) MPI_Finalize();
  started = 0;
}

#else

int wb_cli_mpi_begin(void) { return 1; }
int wb_cli_mpi_rank(void) { return 0; }
int wb_cli_mpi_size(void) { return 1; }
int wb_cli_mpi_all(int ok) { return ok; }
void wb_cli_mpi_sum(long *v, int n) {
  (void)v;
  (void)n;
}
wb_status wb_cli_mpi_agree(wb_status st, wb_context *ctx) {
  (void)ctx;
  return st;
}
void wb_cli_mpi_combine(double *v, size_t n, int max) {
  (void)v;
  (void)n;
  (void)max;
}
void wb_cli_mpi_broadcast(void *buf, size_t n, int root) {
  (void)buf;
  (void)n;
  (void)root;
}
void wb_cli_mpi_send(const void *buf, size_t n, int to) {
  (void)buf;
  (void)n;
  (void)to;
}
void *wb_cli_mpi_receive(int from, size_t *n) {
  (void)from;
  *n = 0;
  return NULL;
}
void wb_cli_mpi_end(void) {}

#endif
