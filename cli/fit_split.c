/* wingbeat fit's splits of the data into training and validation: by
 * wingbeat index (--train-wingbeats, --validate-wingbeats), by record
 * (--validate-records, and each record in turn for --leave-one-out), and
 * the problems' subsets they select. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "cli_common.h"
#include "cli_mpi.h"
#include "fit_cli.h"
#include "wingbeat/fit.h"
#include "wingbeat/record.h"

#define MAX_LIST 64

/* A wingbeat list: comma-separated indices N or ranges N-M (N <= M). */
typedef struct wb_list {
  int n;
  long lo[MAX_LIST], hi[MAX_LIST];
} wb_list;

static wb_status parse_list(const char *opt, const char *text, wb_list *l, wb_context *ctx) {
  const char *p = text;
  l->n = 0;
  for (;;) {
    char *end;
    if (*p < '0' || *p > '9') break;
    long lo = strtol(p, &end, 10), hi = lo;
    if (*end == '-') {
      p = end + 1;
      if (*p < '0' || *p > '9') break;
      hi = strtol(p, &end, 10);
    }
    if (lo > hi || hi > 100000000L || l->n == MAX_LIST) break;
    l->lo[l->n] = lo;
    l->hi[l->n++] = hi;
    if (*end == '\0') return WB_OK;
    if (*end != ',') break;
    p = end + 1;
  }
  return wb_fail(ctx, WB_ERR_USAGE,
                 "--%s: '%s' is not a list of indices like 1 or 1,2 or 0-3 (at most %d items)",
                 opt, text, MAX_LIST);
}

static int in_list(const wb_list *l, long k) {
  for (int i = 0; i < l->n; i++)
    if (k >= l->lo[i] && k <= l->hi[i]) return 1;
  return 0;
}

/* The index within its record of the wingbeat that begins at row b
 * (record.h: the wingbeat column, else floor((t - t0) f)). */
long fit_wingbeat_index(const wb_record *R, size_t b) {
  const double *col = wb_record_column_by_name(R, WB_COL_WINGBEAT);
  const double *t = wb_record_column_by_name(R, WB_COL_T);
  return (long)(col ? col[b] : floor((t[b] - t[0]) * wb_record_frequency(R) + 1e-9));
}

/* Flags every dataset wingbeat by its index within its record (record.h:
 * the wingbeat column, else floor((t - t0) f) at its first row). */
wb_status fit_list_split(const options *opt, fit_run *r, int nwb, wb_context *ctx) {
  wb_list tl, vl;
  wb_status st = parse_list("train-wingbeats", opt->train_wb, &tl, ctx);
  if (st == WB_OK) st = parse_list("validate-wingbeats", opt->valid_wb, &vl, ctx);
  if (st != WB_OK) return st;
  for (int i = 0; i < tl.n; i++)
    for (int j = 0; j < vl.n; j++)
      if (tl.lo[i] <= vl.hi[j] && vl.lo[j] <= tl.hi[i])
        return wb_fail(ctx, WB_ERR_USAGE,
                       "wingbeat %ld is in both --train-wingbeats and --validate-wingbeats",
                       tl.lo[i] > vl.lo[j] ? tl.lo[i] : vl.lo[j]);
  int ntrain = 0, nvalid = 0;
  for (int k = 0; k < nwb; k++) {
    int rec;
    size_t b, e;
    st = wb_dataset_wingbeat(r->data, k, &rec, &b, &e, ctx);
    if (st != WB_OK) return st;
    long key = fit_wingbeat_index(wb_dataset_record(r->data, rec), b);
    r->flag[k] = in_list(&tl, key) ? 0 : in_list(&vl, key) ? 1 : 2;
    ntrain += r->flag[k] == 0;
    nvalid += r->flag[k] == 1;
  }
  long n[3] = {ntrain, nvalid, nwb}; /* over the ranks (each holds some records) */
  wb_cli_mpi_sum(n, 3);
  if (n[0] == 0)
    return wb_fail(ctx, WB_ERR_DOMAIN, "--train-wingbeats %s matches none of the %ld wingbeats",
                   opt->train_wb, n[2]);
  if (n[1] == 0)
    return wb_fail(ctx, WB_ERR_DOMAIN, "--validate-wingbeats %s matches none of the %ld wingbeats",
                   opt->valid_wb, n[2]);
  printf("wingbeats: %ld training (%s), %ld validation (%s), %ld left out\n", n[0],
         opt->train_wb, n[1], opt->valid_wb, n[2] - n[0] - n[1]);
  return WB_OK;
}

/* Flags every dataset wingbeat by its record: the records of
 * --validate-records (indices in --data order; under mpirun this rank's
 * record i is record rank + i ranks of them) validation, the rest
 * training. */
wb_status fit_record_split(const options *opt, fit_run *r, int nwb, wb_context *ctx) {
  wb_list vl;
  wb_status st = parse_list("validate-records", opt->valid_rec, &vl, ctx);
  if (st != WB_OK) return st;
  for (int i = 0; i < vl.n; i++)
    if (vl.hi[i] >= opt->ndata)
      return wb_fail(ctx, WB_ERR_USAGE, "--validate-records: record %ld of %d (from 0)",
                     vl.hi[i], opt->ndata);
  long n[2] = {0, nwb}; /* validation and all wingbeats, over the ranks */
  for (int k = 0; k < nwb; k++) {
    int rec;
    size_t b, e;
    st = wb_dataset_wingbeat(r->data, k, &rec, &b, &e, ctx);
    if (st != WB_OK) return st;
    r->flag[k] = in_list(&vl, opt->rank + (long)rec * opt->ranks) ? 1 : 0;
    n[0] += r->flag[k];
  }
  wb_cli_mpi_sum(n, 2);
  if (n[0] == n[1])
    return wb_fail(ctx, WB_ERR_USAGE, "--validate-records %s holds out every record",
                   opt->valid_rec);
  printf("records: %d validation (%s), %d training\n", vl.n, opt->valid_rec,
         opt->ndata - vl.n);
  return WB_OK;
}

/* The training (flag 0) and, with `validation`, validation (flag 1)
 * subsets of the F_z problem and of the global one when fitted. */
wb_status fit_make_subsets(fit_run *r, int validation, wb_context *ctx) {
  const int nwb = wb_fit_problem_wingbeat_count(r->all);
  wb_fit_problem **sets[2][2] = {{&r->train, &r->valid}, {&r->gtrain, &r->gvalid}};
  const wb_fit_problem *from[2] = {r->all, r->gall};
  for (int k = 0; k < 2; k++)
    for (int v = 0; v < 2; v++) {
      wb_fit_problem_destroy(*sets[k][v]);
      *sets[k][v] = NULL;
      if (!from[k] || (v == 1 && !validation)) continue;
      *sets[k][v] = wb_fit_problem_subset(from[k], r->flag, nwb, (unsigned char)v, ctx);
      if (!*sets[k][v]) return wb_context_status(ctx);
    }
  return WB_OK;
}

/* Training on every record but q, validation on q (r->flag, r->train,
 * r->valid); q < 0: every record trains, no validation. */
wb_status fit_hold_out_record(fit_run *r, int q, wb_context *ctx) {
  const int nwb = wb_fit_problem_wingbeat_count(r->all);
  for (int k = 0; k < nwb; k++) {
    int rec;
    size_t b, e;
    wb_status st = wb_dataset_wingbeat(r->data, k, &rec, &b, &e, ctx);
    if (st != WB_OK) return st;
    r->flag[k] = rec == q;
  }
  return fit_make_subsets(r, q >= 0, ctx);
}
