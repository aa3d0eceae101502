/* MPI for the subcommands that spread work over processes (`sweep`,
 * `optimize --starts`, `discover`, `dataset reference`): used when the
 * wingbeat command was built with Open MPI (WB_HAVE_MPI, CMake option
 * WB_WITH_MPI) and started by mpirun; otherwise there is one process of
 * rank 0 and nothing here needs MPI. */
#ifndef WB_CLI_MPI_H
#define WB_CLI_MPI_H

#include <stddef.h>

#include "wingbeat/status.h"

/* Starts MPI when launched by mpirun (its environment says so); returns
 * the number of processes (1 without MPI). */
int wb_cli_mpi_begin(void);
int wb_cli_mpi_rank(void);
int wb_cli_mpi_size(void);
/* Collective: whether `ok` holds on every process (ok itself without
 * MPI), so that a failure on one stops all rather than leaving the others
 * waiting. */
int wb_cli_mpi_all(int ok);
/* Collective: v[0 .. n−1] replaced by their sums over the processes. */
void wb_cli_mpi_sum(long *v, int n);
/* Collective: st itself when it is a failure; otherwise WB_OK when every
 * process succeeded, else the failure of the lowest failing rank, set in
 * ctx with that rank's message after "rank R: " (rank 0 reports for all). */
wb_status wb_cli_mpi_agree(wb_status st, wb_context *ctx);
/* Collective: v[0 .. n−1] replaced by their elementwise sums (max: their
 * maxima) over the processes. */
void wb_cli_mpi_combine(double *v, size_t n, int max);
/* Collective: root's n bytes at buf copied to every process. */
void wb_cli_mpi_broadcast(void *buf, size_t n, int root);
/* Point to point: n bytes to rank `to`; the bytes from rank `from`
 * (malloc'd, *n their count; NULL when out of memory, the message then
 * still received and dropped). Without MPI there is no other rank. */
void wb_cli_mpi_send(const void *buf, size_t n, int to);
void *wb_cli_mpi_receive(int from, size_t *n);
void wb_cli_mpi_end(void);

#if defined(WB_HAVE_MPI) && defined(WB_HAVE_OPTIMIZE)
#include "wingbeat/optimize.h"
#include "wingbeat/sweep.h"

/* The sweep across the processes (mpi_sweep.c): rank 0 hands out the
 * points w does not have yet, one at a time, to whichever process asks
 * (and runs points itself, answering between them), and writes the rows
 * that come back through w; the other ranks (w NULL) run the points they
 * get.
 * Returns WB_OK on every rank when every point has a row. */
wb_status wb_cli_mpi_sweep(const wb_sweep *s, wb_sweep_writer *w, wb_sweep_progress progress,
                           void *user, wb_context *ctx);

/* The starts of a multistart spread over the processes (mpi_multistart.c):
 * the starts drawn from rng on every rank as wb_optimize_multistart draws
 * them, start k run by rank (starts − 1 − k) mod size, the results gathered on every rank,
 * so that x, best, summary and objectives are those of the serial
 * wb_optimize_multistart with the same generator (wall_time: this rank's). */
wb_status wb_cli_mpi_multistart(wb_problem *p, const wb_optimize_options *o, int starts, double *x,
                                wb_optimize_result *best, wb_multistart_summary *summary,
                                double *objectives, wb_context *rng);
#endif

#endif
