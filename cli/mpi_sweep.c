/* A sweep across MPI processes (wb_cli_mpi_sweep, cli_mpi.h): dynamic load
 * balancing by a master. Rank 0's main thread answers the other ranks --
 * each asks for a point, runs it and sends its row back with the next
 * request -- and a second thread on rank 0 runs points too, so that every
 * rank computes. A rank keeps IN_FLIGHT requests open (one point running,
 * the next ones' numbers already on their way), so it does not wait for
 * rank 0's answer between points. Rows reach the writer in any order; it
 * puts them in point order. The main thread polls (MPI_Iprobe, then a
 * sleep) rather than blocking in MPI_Recv, which in Open MPI spins and
 * would take a core from the points. Its sleep follows the points' mean
 * time (poll_pause), since every wake-up takes the core from rank 0's
 * worker; a rank's queued points cover the longer wait. */
#include <math.h>
#include <mpi.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli_mpi.h"

enum { TAG_READY = 1, TAG_RESULT = 2, TAG_WORK = 3, TAG_STOP = 4, TAG_FATAL = 5 };
enum { HEAD = 5 };      /* doubles before a result's row: the outcome */
enum { IN_FLIGHT = 3 }; /* open requests per rank: each is answered by a point or a stop */
static const char NO_MEMORY[] = "out of memory";

typedef struct master {
  const wb_sweep *sweep;
  wb_sweep_writer *writer;
  wb_sweep_progress progress;
  void *user;
  pthread_mutex_t lock;
  long next;            /* points below it have been handed out */
  double time_sum;      /* the rows' point times (outcome.time), s */
  long rows;            /* rows taken */
  wb_status status;     /* first failure that left no row */
  wb_context *failure;
} master;

/* The next point the writer does not have, or −1 (under the lock). */
static long hand_out(master *m) {
  const long points = wb_sweep_point_count(m->sweep);
  for (; m->status == WB_OK && m->next < points; m->next++)
    if (!wb_sweep_writer_has(m->writer, m->next)) return m->next++;
  return -1;
}

/* Adds a row under the lock; a failure stops the handing out. */
static void take_row(master *m, const wb_sweep_outcome *o, const char *row, wb_context *ctx) {
  pthread_mutex_lock(&m->lock);
  wb_status st = m->status == WB_OK ? wb_sweep_writer_add(m->writer, o, row, ctx) : WB_OK;
  m->time_sum += o->time;
  m->rows++;
  if (st != WB_OK && m->status == WB_OK) {
    m->status = st;
    wb_context_forward(m->failure, ctx);
  }
  if (st == WB_OK && m->progress) {
    wb_sweep_totals t;
    wb_sweep_writer_totals(m->writer, &t);
    m->progress(t.written, t.points, m->user);
  }
  pthread_mutex_unlock(&m->lock);
}

static void record_failure(master *m, wb_status st, const char *message) {
  pthread_mutex_lock(&m->lock);
  if (m->status == WB_OK) {
    m->status = st;
    wb_fail(m->failure, st, "%s", message);
  }
  pthread_mutex_unlock(&m->lock);
}

/* Rank 0's second thread: points like any worker's. */
static void *local_worker(void *arg) {
  master *m = arg;
  wb_context *ctx = wb_context_create(0);
  wb_sweep_worker *worker = wb_sweep_worker_create();
  if (!ctx || !worker) {
    record_failure(m, WB_ERR_NOMEM, "out of memory");
    wb_context_destroy(ctx);
    wb_sweep_worker_destroy(worker);
    return NULL;
  }
  for (;;) {
    pthread_mutex_lock(&m->lock);
    const long i = hand_out(m);
    pthread_mutex_unlock(&m->lock);
    if (i < 0) break;
    char *row = NULL;
    wb_sweep_outcome o;
    wb_status st = wb_sweep_run_point(m->sweep, worker, i, &row, &o, ctx);
    if (st == WB_OK)
      take_row(m, &o, row, ctx);
    else
      record_failure(m, st, wb_context_message(ctx));
    free(row);
  }
  wb_sweep_worker_destroy(worker);
  wb_context_destroy(ctx);
  return NULL;
}

/* The main thread's sleep between polls, s: a quarter of the mean point
 * time so far, within 0.1 ms ... 20 ms. A rank whose request waits that
 * long still has IN_FLIGHT − 1 points queued, 8 times the pause. */
static double poll_pause(master *m) {
  pthread_mutex_lock(&m->lock);
  const double mean = m->rows > 0 ? m->time_sum / (double)m->rows : 0.0;
  pthread_mutex_unlock(&m->lock);
  return fmin(fmax(0.25 * mean, 1e-4), 2e-2);
}

static void wait_a_little(double seconds) {
  const struct timespec pause = {0, (long)(seconds * 1e9)};
  nanosleep(&pause, NULL);
}

/* A result message: the outcome as HEAD doubles, then the row. */
static void unpack(const char *buf, int len, wb_sweep_outcome *o, const char **row) {
  double head[HEAD];
  memcpy(head, buf, sizeof head);
  *o = (wb_sweep_outcome){(long)head[0], (int)head[1], head[2], (long)head[3], head[4]};
  *row = buf + sizeof head;
  (void)len;
}

static wb_status run_master(master *m, int ranks, wb_context *ctx) {
  pthread_t thread;
  const int threaded = pthread_create(&thread, NULL, local_worker, m) == 0;
  int active = IN_FLIGHT * (ranks - 1); /* open requests */
  char *buf = NULL;
  int cap = 0;
  while (active > 0) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (!flag) {
      wait_a_little(poll_pause(m));
      continue;
    }
    int len = 0;
    MPI_Get_count(&status, MPI_BYTE, &len);
    if (len + 1 > cap) {
      char *b = realloc(buf, (size_t)len + 1);
      if (!b) {
        record_failure(m, WB_ERR_NOMEM, "out of memory for a row");
        MPI_Abort(MPI_COMM_WORLD, 1);
      }
      buf = b;
      cap = len + 1;
    }
    MPI_Recv(buf, len, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
             MPI_STATUS_IGNORE);
    buf[len] = '\0';
    if (status.MPI_TAG == TAG_RESULT && len > (int)(HEAD * sizeof(double))) {
      wb_sweep_outcome o;
      const char *row;
      unpack(buf, len, &o, &row);
      take_row(m, &o, row, ctx);
    } else if (status.MPI_TAG == TAG_FATAL) {
      record_failure(m, WB_ERR_IO, buf);
    }
    pthread_mutex_lock(&m->lock);
    long i = hand_out(m);
    pthread_mutex_unlock(&m->lock);
    if (i >= 0) {
      MPI_Send(&i, 1, MPI_LONG, status.MPI_SOURCE, TAG_WORK, MPI_COMM_WORLD);
    } else {
      MPI_Send(&i, 1, MPI_LONG, status.MPI_SOURCE, TAG_STOP, MPI_COMM_WORLD);
      active--;
    }
  }
  free(buf);
  if (threaded)
    pthread_join(thread, NULL);
  else
    local_worker(m);
  if (m->status != WB_OK) wb_context_forward(ctx, m->failure);
  return m->status;
}

/* A rank's messages to rank 0 still being sent. In Open MPI (ob1, shared
 * memory) an MPI_Send of more than 256 bytes returns only once rank 0 has
 * taken the message, which it does between its polls: a row sent so
 * would cost the sender up to a poll's pause. The wait before a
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

/* Any rank but 0: ask, run, send back, until every open request has been
 * answered by a stop. A point that leaves no row (no memory) is reported
 * to rank 0, which stops the sweep. */
static wb_status run_worker(const wb_sweep *s, wb_sweep_worker *worker, wb_context *ctx) {
  outbox out = {.next = 0};
  for (int k = 0; k < IN_FLIGHT; k++) out.request[k] = MPI_REQUEST_NULL;
  for (int k = 0; k < IN_FLIGHT; k++) MPI_Send(NULL, 0, MPI_BYTE, 0, TAG_READY, MPI_COMM_WORLD);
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
    st = worker ? run_worker(s, worker, ctx) : wb_fail(ctx, WB_ERR_NOMEM, "out of memory");
    wb_sweep_worker_destroy(worker);
  } else {
    master m = {s, w, progress, user, PTHREAD_MUTEX_INITIALIZER, 0, 0.0, 0, WB_OK, wb_context_create(0)};
    st = m.failure ? run_master(&m, ranks, ctx) : WB_ERR_NOMEM;
    wb_context_destroy(m.failure);
    pthread_mutex_destroy(&m.lock);
  }
  /* every rank returns rank 0's verdict */
  return wb_cli_mpi_all(st == WB_OK) ? WB_OK : (st != WB_OK ? st : WB_ERR_IO);
}
