/* A sweep across MPI processes (wb_cli_mpi_sweep, cli_mpi.h): dynamic load
 * balancing by rank 0, which runs points itself and, between them, answers
 * the other ranks -- each runs the points it gets and sends its row back,
 * which asks for the next one. A rank has IN_FLIGHT requests open (one
 * point running, the next ones' numbers already on their way), so it has
 * queued work while rank 0 finishes a point before answering; the first
 * IN_FLIGHT are implicit and answered before rank 0's first point. Rows
 * reach the writer in any order; it puts them in point order. Rank 0 has
 * no thread of its own for the answers: on a 2-core machine it would take
 * rank 0's core from its points at every wake-up. */
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli_mpi.h"

enum { TAG_RESULT = 1, TAG_WORK, TAG_STOP, TAG_FATAL };
enum { HEAD = 5 };      /* doubles before a result's row: the outcome */
/* Open requests per rank, each answered by a point or a stop. With 3, rank
 * 1 of 2 waited for a point before 109-138 of its 460-484 points while
 * rank 0 finished one (1.6-2.3 s of 6.4-8.2 s; 1,000-point hawkmoth sweep,
 * load 10-11); with 6 before 5-12 (0.08-0.45 s). */
enum { IN_FLIGHT = 6 };
static const char NO_MEMORY[] = "out of memory";

typedef struct master {
  const wb_sweep *sweep;
  wb_sweep_writer *writer;
  wb_sweep_progress progress;
  void *user;
  long next;            /* points below it have been handed out */
  int ranks;
  int open;             /* requests not answered by a stop */
  int *queued;          /* per rank, points handed out without a row back */
  long queued_sum;      /* over the ranks */
  char *buf;            /* the last message received */
  int cap;
  wb_status status;     /* first failure that left no row */
  wb_context *failure;
} master;

/* The next point the writer does not have, or −1. */
static long hand_out(master *m) {
  const long points = wb_sweep_point_count(m->sweep);
  for (; m->status == WB_OK && m->next < points; m->next++)
    if (!wb_sweep_writer_has(m->writer, m->next)) return m->next++;
  return -1;
}

static void record_failure(master *m, wb_status st, const char *message) {
  if (m->status != WB_OK) return;
  m->status = st;
  wb_fail(m->failure, st, "%s", message);
}

/* Adds a row; a failure stops the handing out. */
static void take_row(master *m, const wb_sweep_outcome *o, const char *row, wb_context *ctx) {
  wb_status st = m->status == WB_OK ? wb_sweep_writer_add(m->writer, o, row, ctx) : WB_OK;
  if (st != WB_OK && m->status == WB_OK) {
    m->status = st;
    wb_context_forward(m->failure, ctx);
  }
  if (st == WB_OK && m->progress) {
    wb_sweep_totals t;
    wb_sweep_writer_totals(m->writer, &t);
    m->progress(t.written, t.points, m->user);
  }
}

/* Answers a request of rank `to`: its next point, or a stop -- also when
 * so few points are left that its queue alone would outlast an even share
 * of them and of the others' queues: the last points then go to the ranks
 * that are free, rather than waiting in one rank's queue. */
static void answer(master *m, int to) {
  const long left = wb_sweep_point_count(m->sweep) - m->next;
  const long i = (long)m->queued[to] * m->ranks < left + m->queued_sum ? hand_out(m) : -1;
  MPI_Send(&i, 1, MPI_LONG, to, i >= 0 ? TAG_WORK : TAG_STOP, MPI_COMM_WORLD);
  if (i < 0) {
    m->open--;
  } else {
    m->queued[to]++;
    m->queued_sum++;
  }
}

static void wait_a_little(double seconds) {
  const struct timespec pause = {0, (long)(seconds * 1e9)};
  nanosleep(&pause, NULL);
}

/* A result message: the outcome as HEAD doubles, then the row. */
static void unpack(const char *buf, wb_sweep_outcome *o, const char **row) {
  double head[HEAD];
  memcpy(head, buf, sizeof head);
  *o = (wb_sweep_outcome){(long)head[0], (int)head[1], head[2], (long)head[3], head[4]};
  *row = buf + sizeof head;
}

/* Receives and answers every message waiting; returns how many. */
static int answer_waiting(master *m, wb_context *ctx) {
  int answered = 0;
  for (;;) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (!flag) return answered;
    int len = 0;
    MPI_Get_count(&status, MPI_BYTE, &len);
    if (len + 1 > m->cap) {
      char *b = realloc(m->buf, (size_t)len + 1);
      if (!b) {
        record_failure(m, WB_ERR_NOMEM, "out of memory for a row");
        MPI_Abort(MPI_COMM_WORLD, 1);
      }
      m->buf = b;
      m->cap = len + 1;
    }
    MPI_Recv(m->buf, len, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
             MPI_STATUS_IGNORE);
    m->buf[len] = '\0';
    m->queued[status.MPI_SOURCE]--;
    m->queued_sum--;
    if (status.MPI_TAG == TAG_RESULT && len > (int)(HEAD * sizeof(double))) {
      wb_sweep_outcome o;
      const char *row;
      unpack(m->buf, &o, &row);
      take_row(m, &o, row, ctx);
    } else if (status.MPI_TAG == TAG_FATAL) {
      record_failure(m, WB_ERR_IO, m->buf);
    }
    answer(m, status.MPI_SOURCE);
    answered++;
  }
}

/* Rank 0: the implicit first requests, then a point of its own after each
 * round of answers (a message is answered at the latest one point after
 * it came); once none is left, the answers alone until every rank has its
 * stops, polling every 0.1 ms rather than blocking in MPI_Recv, which in
 * Open MPI spins on a core the other ranks may need. */
static wb_status run_master(master *m, wb_context *ctx) {
  for (int k = 0; k < IN_FLIGHT; k++)
    for (int r = 1; r < m->ranks; r++) answer(m, r);
  wb_context *local = wb_context_create(0);
  wb_sweep_worker *worker = wb_sweep_worker_create(); /* NULL: an evaluator per point */
  if (!local) record_failure(m, WB_ERR_NOMEM, NO_MEMORY);
  for (;;) {
    answer_waiting(m, ctx);
    const long i = hand_out(m);
    if (i < 0) break;
    char *row = NULL;
    wb_sweep_outcome o;
    wb_status st = wb_sweep_run_point(m->sweep, worker, i, &row, &o, local);
    if (st == WB_OK)
      take_row(m, &o, row, local);
    else
      record_failure(m, st, wb_context_message(local));
    free(row);
  }
  wb_sweep_worker_destroy(worker);
  wb_context_destroy(local);
  while (m->open > 0)
    if (answer_waiting(m, ctx) == 0) wait_a_little(1e-4);
  free(m->buf);
  if (m->status != WB_OK) wb_context_forward(ctx, m->failure);
  return m->status;
}

/* A rank's messages to rank 0 still being sent. In Open MPI (ob1, shared
 * memory) an MPI_Send of more than 256 bytes returns only once rank 0 has
 * taken the message, which it does between its points: a row sent so
 * would cost the sender the rest of rank 0's point. The wait before a
 * slot is used again does not block: IN_FLIGHT messages later, rank 0 has
 * answered the slot's message, so it has taken it. */
typedef struct outbox {
  char *buf[IN_FLIGHT];
  MPI_Request request[IN_FLIGHT];
  int next;
} outbox;

/* Sends n bytes at data to rank 0; owned (malloc'd, or NULL) is freed
 * once they are sent. */
static void post(outbox *out, const void *data, size_t n, int tag, char *owned) {
  const int k = out->next;
  MPI_Wait(&out->request[k], MPI_STATUS_IGNORE);
  free(out->buf[k]);
  out->buf[k] = owned;
  MPI_Isend(data, (int)n, MPI_BYTE, 0, tag, MPI_COMM_WORLD, &out->request[k]);
  out->next = (k + 1) % IN_FLIGHT;
}

/* Any rank but 0: runs the points it gets and sends each row back (the
 * next request), until every open request has been answered by a stop. A
 * point that leaves no row (no memory) is reported to rank 0, which stops
 * the sweep. worker NULL: an evaluator per point. */
static wb_status run_worker(const wb_sweep *s, wb_sweep_worker *worker, wb_context *ctx) {
  outbox out = {.next = 0};
  for (int k = 0; k < IN_FLIGHT; k++) out.request[k] = MPI_REQUEST_NULL;
  for (int stops = 0; stops < IN_FLIGHT;) {
    long i;
    MPI_Status status;
    MPI_Recv(&i, 1, MPI_LONG, 0, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
    if (status.MPI_TAG == TAG_STOP) {
      stops++;
      continue;
    }
    char *row = NULL;
    wb_sweep_outcome o;
    wb_status st = wb_sweep_run_point(s, worker, i, &row, &o, ctx);
    const size_t n = st == WB_OK ? strlen(row) + 1 : 0, len = HEAD * sizeof(double) + n;
    char *buf = st == WB_OK ? malloc(len) : NULL;
    if (buf) {
      const double head[HEAD] = {(double)o.point, o.ok, o.objective, (double)o.evaluations, o.time};
      memcpy(buf, head, sizeof head);
      memcpy(buf + sizeof head, row, n);
      post(&out, buf, len, TAG_RESULT, buf);
    } else {
      const char *msg = st == WB_OK ? NO_MEMORY : wb_context_message(ctx);
      const size_t mlen = strlen(msg);
      char *copy = malloc(mlen + 1);
      if (copy) memcpy(copy, msg, mlen + 1);
      post(&out, copy ? copy : NO_MEMORY, copy ? mlen : sizeof NO_MEMORY - 1, TAG_FATAL, copy);
    }
    free(row);
  }
  MPI_Waitall(IN_FLIGHT, out.request, MPI_STATUSES_IGNORE);
  for (int k = 0; k < IN_FLIGHT; k++) free(out.buf[k]);
  return WB_OK;
}

wb_status wb_cli_mpi_sweep(const wb_sweep *s, wb_sweep_writer *w, wb_sweep_progress progress,
                           void *user, wb_context *ctx) {
  const int rank = wb_cli_mpi_rank(), ranks = wb_cli_mpi_size();
  wb_status st;
  if (rank != 0) {
    wb_sweep_worker *worker = wb_sweep_worker_create();
    st = run_worker(s, worker, ctx);
    wb_sweep_worker_destroy(worker);
  } else {
    master m = {.sweep = s, .writer = w, .progress = progress, .user = user, .ranks = ranks,
                .open = IN_FLIGHT * (ranks - 1), .queued = calloc((size_t)ranks, sizeof(int)),
                .status = WB_OK, .failure = wb_context_create(0)};
    if (!m.queued || !m.failure) { /* the other ranks wait for answers */
      fprintf(stderr, "wingbeat sweep: out of memory\n");
      MPI_Abort(MPI_COMM_WORLD, 1);
    }
    st = run_master(&m, ctx);
    free(m.queued);
    wb_context_destroy(m.failure);
  }
  /* every rank returns rank 0's verdict */
  return wb_cli_mpi_all(st == WB_OK) ? WB_OK : (st != WB_OK ? st : WB_ERR_IO);
}
