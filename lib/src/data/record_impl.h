/* Private: the flight record's layout and the table of pose channels shared
 * by record.c (checks) and record_pose.c (the record→pose bridge). */
#ifndef WB_RECORD_IMPL_H
#define WB_RECORD_IMPL_H

#include <stdatomic.h>
#include <stddef.h>

#include "wingbeat/record.h"

/* The poses of a record's rows, with their spline-derived jets
 * (record_pose.c). */
typedef struct wb_record_jets wb_record_jets;

/* A memo a layer above keeps with a record (the QSM's wing states of its
 * rows, qsm/wst_record.c), in a list: pushed once complete, never changed
 * after, freed by its destroy when the record drops its memos. */
typedef struct wb_record_memo wb_record_memo;
struct wb_record_memo {
  wb_record_memo *next;
  void (*destroy)(wb_record_memo *m);
};

struct wb_record {
  size_t rows;
  int ncol, cap_col;
  char **names;  /* ncol column names */
  double **cols; /* ncol arrays of rows values: column-major */
  int nmeta, cap_meta;
  char **keys, **values;
  int *meta_line;  /* file line of each metadata entry, 0 if set in memory */
  int header_line; /* 0 for records built in memory */
  int *row_line;   /* file line of each row, NULL for records built in memory */
  char *label;     /* file path for messages, NULL: "record" */
  /* A memo, not data: the pose of every row (derivatives from splines
   * where the record has no rate columns), built by the first pose call
   * (record_pose.c) and installed with a compare-and-swap, so that threads
   * posing one const record agree on one copy; dropped
   * (wb_record_jets_drop) by every call that may change columns. NULL
   * until then. */
  _Atomic(wb_record_jets *) jets;
  /* The memos of the layers above (wb_record_memo), newest first; dropped
   * (wb_record_memos_drop) with the jets and by wb_record_set_meta, since
   * they may read the metadata (frequency, wingbeats, hinge). */
  _Atomic(wb_record_memo *) memos;
};

/* Frees the record's memo of poses (the next pose call rebuilds it).
 * Called by wb_record_destroy, wb_record_add_column and
 * wb_record_column_data; not thread-safe (as those are not). */
void wb_record_jets_drop(wb_record *r);

/* The newest memo of the layers above (NULL: none); walk on with next. */
const wb_record_memo *wb_record_memos(const wb_record *r);

/* Pushes m in front of `head` if that is still the newest memo (1), else
 * leaves the list and m alone (0: another thread pushed first; look again).
 * The record is const to its readers: a memo changes no result. */
int wb_record_memo_push(const wb_record *r, const wb_record_memo *head, wb_record_memo *m);

/* Frees every memo of the list. Called where wb_record_jets_drop is and by
 * wb_record_set_meta; not thread-safe (as those are not). */
void wb_record_memos_drop(wb_record *r);

/* The pose of every row of `side` (WB_POSE_N per row), as wb_record_pose
 * gives them, from the record's memo (built here if need be); NULL when
 * the memo has none (a row's pose failed, out of memory). The record must
 * have rows and its time column. */
const double *wb_record_poses(const wb_record *r, wb_side side);

/* The time column and the value, rate and acceleration columns of every
 * pose channel (wb_record_channels; NULL: absent), looked up once by a call
 * that reads many rows. */
enum { WB_RECORD_CHANNELS = 13 };
typedef struct wb_record_cols {
  const double *t;
  const double *col[WB_RECORD_CHANNELS][3];
} wb_record_cols;

/* The poses one evaluation of rows of a record reads, when the record has
 * no memo of poses (wb_record_poses): the caller's poses of rows [row0,
 * row0 + n) (known[side], NULL: none), else the spline blocks that hold the
 * rows, built on demand into a few slots kept across the evaluation's calls
 * (the rows before row0 that t − T/8 reaches, a periodic wingbeat's
 * wrap), so that a record evaluated once keeps nothing. Set up by
 * wb_record_poses_rows; for one record; 35 KiB, for the caller's stack. */
enum { WB_RECORD_CACHE_SLOTS = 4 };
typedef struct wb_record_pose_cache {
  const double *known[2];
  size_t row0, n;
  int have_cols;
  wb_record_cols cols;
  size_t block[WB_RECORD_CACHE_SLOTS]; /* first row of the block held; SIZE_MAX: none */
  int side[WB_RECORD_CACHE_SLOTS];     /* its poses' side (WB_RIGHT: either, no left columns) */
  int next;                            /* the slot refilled next */
  double pose[WB_RECORD_CACHE_SLOTS][WB_POSE_N * WB_RECORD_SPLINE_BLOCK];
} wb_record_pose_cache;

/* wb_record_pose of rows row0 .. row0 + n − 1 of each side with
 * out[side] != NULL into out[side][WB_POSE_N * i], the same numbers to the
 * bit: copied from the record's memo of poses when it has one, else built
 * block by block without one. c is set up for the evaluation of those rows
 * (wb_record_poses_lagged), with out as its known rows when this succeeds
 * (1); 0 when a row failed or the rows are out of range (each row's own
 * call then reports why). */
int wb_record_poses_rows(const wb_record *r, size_t row0, size_t n, double *const out[2],
                         wb_record_pose_cache *c);

/* wb_record_pose_lagged of the rows row0 .. row0 + n − 1 into
 * poses[WB_POSE_N * i], the same numbers to the bit, with the record's
 * columns, metadata and (periodic) wingbeat looked up once rather than per
 * row. c NULL: the rows are posed from the record's memo of poses (built
 * here if need be), as wb_record_pose_lagged does; otherwise from c when
 * the record has no memo (it builds none). Stops at the first failing row
 * (its error, as that row's call gives it). */
wb_status wb_record_poses_lagged(const wb_record *r, wb_side side, size_t row0, size_t n,
                                 double lag, wb_record_pose_cache *c, double *poses,
                                 wb_context *ctx);

/* A kinematic channel of the pose: its value column and the columns of its
 * time derivatives (name[1], and name[2] when orders == 2). */
typedef struct wb_record_channel {
  const char *name[3];
  int orders; /* 2 for angles (rate, acceleration), 1 for velocities */
  int side;   /* WB_RIGHT / WB_LEFT for wing angles, -1 for body channels */
  int slot;   /* pose index of the value (wingbeat/kinematics.h) */
  double sign; /* pose value = sign × column (v_g,x = −v_fwd) */
  int optional_zero; /* 1: absent means constantly 0 (roll, pitch, yaw) */
} wb_record_channel;

/* right pos, ele, fea; left pos, ele, fea; sp, roll, pitch, yaw; v_fwd,
 * v_lat, v_vert. */
extern const wb_record_channel wb_record_channels[WB_RECORD_CHANNELS];

/* 1 when metadata wingbeat_periodic=1. */
int wb_record_periodic(const wb_record *r);

/* Rows [*begin, *end) of the wingbeat that holds `row` (row < rows), found
 * by walking from the row: O(wingbeat length). */
void wb_record_wingbeat_of_row(const wb_record *r, size_t row, size_t *begin, size_t *end);

#endif
