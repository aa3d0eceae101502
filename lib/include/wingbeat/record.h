/* wingbeat/record.h -- flight records (time-series CSV files), datasets of
 * records, the record→pose bridge and the paper's force error metric.
 *
 * A flight record is one time series: time, the three wing angles of each
 * wing (paper Sec. II A), the body velocity and attitude, and, when known,
 * reference forces. It is stored column-major: one contiguous array of
 * `rows` doubles per named column.
 *
 * ---- File format (CSV) -----------------------------------------------------
 *
 *   # wingbeat record                     comment lines: "#" without "="
 *   # frequency_hz=25                     metadata: "# key=value"
 *   # rho_kg_m3=1.225
 *   t_s,right_pos_rad,right_ele_rad,...   one header line of column names
 *   0,1.0471975511965976,0,...            rows of numbers, comma-separated
 *
 * Metadata lines come before the header; a key is letters, digits, '_' and
 * '.', the value runs to the end of the line (spaces trimmed). Standard keys
 * (WB_META_*): frequency_hz (required: wingbeat frequency f, Hz, > 0),
 * insect and wing (insect or wing file, relative to the record's directory
 * unless absolute or "embedded:"), rho_kg_m3, nu_m2_s (air density and
 * kinematic viscosity), hinge_m (right-wing pivot relative to the centre of
 * mass, body frame, "x,y,z"), frames (must be "wingbeat" when given: the
 * frames and signs of README / wingbeat/frames.h), source (free text),
 * synthetic (0: measured or CFD; 1: made up by a model, not CFD), units (SI
 * unless stated, e.g. "nondimensional" for CFD in solver units),
 * wingbeat_periodic (1: each wingbeat is an independent periodic flap; the
 * angles then jump between wingbeats and rate columns are required),
 * transient_s (rows before this time are a start-up transient: datasets
 * leave out the wingbeats that begin before it). Unknown keys are kept.
 *
 * Columns come in any order; names carry their units (WB_COL_* below).
 * Required: t_s, right_{pos,ele,fea}_rad, v_fwd_m_s, v_lat_m_s, v_vert_m_s,
 * sp_rad. Optional with default 0: roll_rad, pitch_rad, yaw_rad. Optional:
 * the left wing's angles (all three or none; without them the left wing
 * mirrors the right, as in wingbeat/kinematics.h), every rate and
 * acceleration column, `wingbeat` (integer wingbeat index, non-decreasing),
 * reference forces and moments. Unknown columns are kept and written back.
 *
 * The reader checks: a header with unique, non-empty names; the required
 * columns; every field a finite number (NaN, Inf, empty or malformed fields
 * are errors); every row as long as the header; strictly increasing t_s.
 * Errors name "FILE:LINE:COLUMN: problem", COLUMN being the column's name.
 * Blank lines and "#" lines after the header are skipped; a UTF-8
 * byte-order mark at the start of the text is skipped.
 *
 * Wingbeats: rows belong to wingbeat k = the `wingbeat` column when present,
 * else floor((t − t_0) f) with t_0 the first row's time; a last row that
 * falls exactly on a wingbeat boundary closes the previous wingbeat.
 *
 * Directions and signs are those of wingbeat/frames.h and kinematics.h: the
 * forward speed v_fwd is along −x_g, v_lat along +y_g, v_vert along +z_g;
 * sp_rad is θ_SP; roll, pitch, yaw are the body attitude. Per-wing force
 * columns: <side>_Fz_N is the force along the wing normal z_w (for the left
 * wing, of its mirrored wing frame, as in wingbeat/qsm.h), <side>_F{x,y,z}_g_N
 * the force vector and <side>_M{x,y,z}_g_Nm the moment, global frame.
 */
#ifndef WINGBEAT_RECORD_H
#define WINGBEAT_RECORD_H

#include "wingbeat/export.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "wingbeat/io.h"
#include "wingbeat/kinematics.h"
#include "wingbeat/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- standard column names ------------------------------------------------ */

#define WB_COL_T "t_s"
#define WB_COL_WINGBEAT "wingbeat"

#define WB_COL_RIGHT_POS "right_pos_rad"
#define WB_COL_RIGHT_POS_RATE "right_pos_rate_rad_s"
#define WB_COL_RIGHT_POS_ACC "right_pos_acc_rad_s2"
#define WB_COL_RIGHT_ELE "right_ele_rad"
#define WB_COL_RIGHT_ELE_RATE "right_ele_rate_rad_s"
#define WB_COL_RIGHT_ELE_ACC "right_ele_acc_rad_s2"
#define WB_COL_RIGHT_FEA "right_fea_rad"
#define WB_COL_RIGHT_FEA_RATE "right_fea_rate_rad_s"
#define WB_COL_RIGHT_FEA_ACC "right_fea_acc_rad_s2"
#define WB_COL_LEFT_POS "left_pos_rad"
#define WB_COL_LEFT_POS_RATE "left_pos_rate_rad_s"
#define WB_COL_LEFT_POS_ACC "left_pos_acc_rad_s2"
#define WB_COL_LEFT_ELE "left_ele_rad"
#define WB_COL_LEFT_ELE_RATE "left_ele_rate_rad_s"
#define WB_COL_LEFT_ELE_ACC "left_ele_acc_rad_s2"
#define WB_COL_LEFT_FEA "left_fea_rad"
#define WB_COL_LEFT_FEA_RATE "left_fea_rate_rad_s"
#define WB_COL_LEFT_FEA_ACC "left_fea_acc_rad_s2"

#define WB_COL_V_FWD "v_fwd_m_s"
#define WB_COL_A_FWD "a_fwd_m_s2"
#define WB_COL_V_LAT "v_lat_m_s"
#define WB_COL_A_LAT "a_lat_m_s2"
#define WB_COL_V_VERT "v_vert_m_s"
#define WB_COL_A_VERT "a_vert_m_s2"
#define WB_COL_SP "sp_rad"
#define WB_COL_SP_RATE "sp_rate_rad_s"
#define WB_COL_SP_ACC "sp_acc_rad_s2"
#define WB_COL_ROLL "roll_rad"
#define WB_COL_ROLL_RATE "roll_rate_rad_s"
#define WB_COL_ROLL_ACC "roll_acc_rad_s2"
#define WB_COL_PITCH "pitch_rad"
#define WB_COL_PITCH_RATE "pitch_rate_rad_s"
#define WB_COL_PITCH_ACC "pitch_acc_rad_s2"
#define WB_COL_YAW "yaw_rad"
#define WB_COL_YAW_RATE "yaw_rate_rad_s"
#define WB_COL_YAW_ACC "yaw_acc_rad_s2"

/* reference forces (wing normal, and global-frame vectors) and moments */
#define WB_COL_RIGHT_FZ "right_Fz_N"
#define WB_COL_LEFT_FZ "left_Fz_N"
#define WB_COL_RIGHT_FX_G "right_Fx_g_N"
#define WB_COL_RIGHT_FY_G "right_Fy_g_N"
#define WB_COL_RIGHT_FZ_G "right_Fz_g_N"
#define WB_COL_LEFT_FX_G "left_Fx_g_N"
#define WB_COL_LEFT_FY_G "left_Fy_g_N"
#define WB_COL_LEFT_FZ_G "left_Fz_g_N"
#define WB_COL_RIGHT_MX_G "right_Mx_g_Nm"
#define WB_COL_RIGHT_MY_G "right_My_g_Nm"
#define WB_COL_RIGHT_MZ_G "right_Mz_g_Nm"
#define WB_COL_LEFT_MX_G "left_Mx_g_Nm"
#define WB_COL_LEFT_MY_G "left_My_g_Nm"
#define WB_COL_LEFT_MZ_G "left_Mz_g_Nm"

/* standard metadata keys */
#define WB_META_FREQUENCY "frequency_hz"
#define WB_META_INSECT "insect"
#define WB_META_WING "wing"
#define WB_META_RHO "rho_kg_m3"
#define WB_META_NU "nu_m2_s"
#define WB_META_HINGE "hinge_m"
#define WB_META_FRAMES "frames"
#define WB_META_SOURCE "source"
#define WB_META_SYNTHETIC "synthetic"
#define WB_META_UNITS "units"
#define WB_META_PERIODIC "wingbeat_periodic"
#define WB_META_TRANSIENT "transient_s"
#define WB_FRAMES_NAME "wingbeat"

/* Name of a wing-angle column: order 0 the angle, 1 its rate, 2 its
 * acceleration ("left_fea_rate_rad_s"). NULL for invalid arguments. */
WB_EXPORT const char *wb_record_angle_column(wb_side side, wb_wing_angle angle, int order);

/* ---- the record object ---------------------------------------------------- */

typedef struct wb_record wb_record;

/* An empty record of `rows` rows (≥ 0) and no columns or metadata. */
WB_EXPORT wb_record *wb_record_create(size_t rows, wb_context *ctx);
WB_EXPORT wb_record *wb_record_copy(const wb_record *r, wb_context *ctx);
WB_EXPORT void wb_record_destroy(wb_record *r);

WB_EXPORT size_t wb_record_rows(const wb_record *r);
WB_EXPORT int wb_record_column_count(const wb_record *r);
/* Name of column j (owned by the record), NULL if out of range. */
WB_EXPORT const char *wb_record_column_name(const wb_record *r, int j);
/* Index of the named column, or -1. */
WB_EXPORT int wb_record_find_column(const wb_record *r, const char *name);
/* Column data (rows values), NULL if j is out of range. The mutable view
 * lets writers fill a column in place; wb_record_check validates. It drops
 * the spline values a pose call keeps (wb_record_pose), which the next
 * pose call rebuilds from the data then. */
WB_EXPORT const double *wb_record_column(const wb_record *r, int j);
WB_EXPORT double *wb_record_column_data(wb_record *r, int j);
/* The named column's data, or NULL when absent. */
WB_EXPORT const double *wb_record_column_by_name(const wb_record *r, const char *name);
/* Appends a column copied from `values` (rows doubles; NULL: zeros) and
 * returns its index through *index (may be NULL). A name already present
 * is WB_ERR_DOMAIN ("duplicate column"), and so is a name the CSV header
 * would not give back: empty, with a comma or a control character (tab
 * aside), a blank at an end, or '#' first in the first column. */
WB_EXPORT wb_status wb_record_add_column(wb_record *r, const char *name, const double *values,
                                         int *index, wb_context *ctx) WB_MUST_CHECK;

/* Metadata (copied). Setting an existing key replaces its value; key as in
 * the file format, value of any length without newlines and without a
 * blank (space, tab) at either end, which a file would not keep
 * (WB_ERR_DOMAIN). */
WB_EXPORT wb_status wb_record_set_meta(wb_record *r, const char *key, const char *value,
                                       wb_context *ctx) WB_MUST_CHECK;
/* Value of a key, NULL when absent (owned by the record). */
WB_EXPORT const char *wb_record_meta(const wb_record *r, const char *key);
WB_EXPORT int wb_record_meta_count(const wb_record *r);
/* Key and value of entry i in insertion order (NULL if out of range). */
WB_EXPORT const char *wb_record_meta_key(const wb_record *r, int i);
WB_EXPORT const char *wb_record_meta_value(const wb_record *r, int i);
/* A numeric metadata value; absent → *out untouched and WB_OK unless
 * required (WB_ERR_MISSING_KEY); malformed → WB_ERR_PARSE. */
WB_EXPORT wb_status wb_record_meta_double(const wb_record *r, const char *key, int required,
                                          double *out, wb_context *ctx) WB_MUST_CHECK;

/* Label used in messages (the file path after a read); "record" otherwise. */
WB_EXPORT const char *wb_record_label(const wb_record *r);

/* The wing and air a record is evaluated with (`wingbeat fit`, `discover`,
 * `dataset reference`).
 *
 * wb_record_meta_path: the file named by metadata `key` (WB_META_INSECT,
 * WB_META_WING, or any key naming a file), resolved relative to the record's
 * file (wb_path_resolve, io.h, with the label as the base: relative to the
 * record's directory unless absolute or "embedded:") into out (n bytes);
 * out is "" and the result WB_OK when the record has no such key.
 * WB_ERR_DOMAIN when out is too small, WB_ERR_NULL for a NULL argument.
 *
 * wb_record_read_insect: reads the insect file of the record's insect
 * metadata into *insect, else the wing file of its wing metadata into *wing;
 * the other one is set to NULL, and the caller destroys what is set. Fails
 * with WB_ERR_MISSING_KEY ("LABEL: no insect or wing metadata") when the
 * record names neither, else with the reader's failure (both NULL then).
 *
 * wb_record_air: the air density ρ (kg/m³) and kinematic viscosity ν (m²/s)
 * of the record: its rho_kg_m3 / nu_m2_s metadata, else the insect's
 * (insect may be NULL), else standard air (WB_AIR_DENSITY,
 * WB_AIR_VISCOSITY, io.h). Malformed metadata is WB_ERR_PARSE, a value that
 * is not > 0 WB_ERR_DOMAIN; *rho and *nu are set only on success. */
WB_EXPORT wb_status wb_record_meta_path(const wb_record *r, const char *key, char *out,
                                        size_t n, wb_context *ctx) WB_MUST_CHECK;
WB_EXPORT wb_status wb_record_read_insect(const wb_record *r, wb_insect **insect,
                                          wb_wing **wing, wb_context *ctx) WB_MUST_CHECK;
WB_EXPORT wb_status wb_record_air(const wb_record *r, const wb_insect *insect, double *rho,
                                  double *nu, wb_context *ctx) WB_MUST_CHECK;

/* The wingbeat frequency f (metadata frequency_hz), NaN when absent. */
WB_EXPORT double wb_record_frequency(const wb_record *r);
/* Right-wing pivot (metadata hinge_m), zeros when absent. */
WB_EXPORT void wb_record_hinge(const wb_record *r, double hinge[3]);

/* Checks a record built in memory as the reader checks a file (required
 * columns and metadata, finite values, strictly increasing time, complete
 * left-wing columns, rate columns when wingbeat_periodic=1). Messages name
 * "LABEL:row R:COLUMN: problem" (rows counted from 0). */
WB_EXPORT wb_status wb_record_check(const wb_record *r, wb_context *ctx) WB_MUST_CHECK;

/* ---- reading and writing ---------------------------------------------------- */

/* Reads a record file (format above). On failure *out is NULL and the
 * detail names "FILE:LINE:COLUMN". A column whose name ends in `_rad` with
 * a value beyond ±2π (degrees, most likely) is accepted with a warning in
 * ctx (wb_warn, status.h) naming its first such FILE:LINE:COLUMN. */
WB_EXPORT wb_status wb_record_read(const char *path, wb_record **out, wb_context *ctx) WB_MUST_CHECK;
/* Same for text in memory; `name` labels the messages. */
WB_EXPORT wb_status wb_record_read_string(const char *text, const char *name, wb_record **out,
                                          wb_context *ctx) WB_MUST_CHECK;
/* Writes the record atomically (wb_output_open / commit; "-" is standard
 * output) with `digits` significant digits; digits ≤ 0 means 17, which
 * reads back exactly (−0 is written as 0). The record must pass
 * wb_record_check. */
WB_EXPORT wb_status wb_record_write(const wb_record *r, const char *path, int digits,
                                    wb_context *ctx) WB_MUST_CHECK;
/* The same text to a stream (the file wb_record_write writes, byte for
 * byte). */
WB_EXPORT wb_status wb_record_print(const wb_record *r, FILE *f, int digits,
                                    wb_context *ctx) WB_MUST_CHECK;

/* ---- wingbeats ---------------------------------------------------------------- */

/* Number of wingbeats (rule above); 0 for an empty record. */
WB_EXPORT int wb_record_wingbeat_count(const wb_record *r);
/* Rows [*begin, *end) of wingbeat k (0 ≤ k < count). */
WB_EXPORT wb_status wb_record_wingbeat_rows(const wb_record *r, int k, size_t *begin, size_t *end,
                                            wb_context *ctx) WB_MUST_CHECK;

/* ---- record → pose ------------------------------------------------------------ */

/* Pose jet (wingbeat/kinematics.h layout) of one wing at row `row`: the
 * wing angles of that side (the right wing's for a record without left
 * columns), θ_SP, roll, pitch, yaw with their first and second time
 * derivatives, and the body velocity v_g = (−v_fwd, v_lat, v_vert) with its
 * acceleration. A derivative comes from its column when present (for an
 * acceleration without its column but with the rate column: the derivative
 * of the rate's spline); otherwise from the analytic derivatives of the
 * not-a-knot cubic spline through the samples (wingbeat/signal.h tables).
 * The spline is built over blocks of WB_RECORD_SPLINE_BLOCK rows with
 * WB_RECORD_SPLINE_MARGIN rows of context on each side, so that it costs
 * O(1) per row; it agrees with the spline through the whole record to
 * about 1e-12 relative (the influence of far samples decays like 0.27^k).
 * The first pose call builds those splines for every row of the record
 * (O(rows) in all) and keeps with it the pose of every row of both sides
 * (bit for bit what a single block gives; 2 × WB_POSE_N doubles per row,
 * one WB_POSE_N when the record has no left-wing angle column, so that both
 * sides' poses are the same), so that
 * later calls at any row are a copy (bench_kinematics
 * kinematics.record_pose_us, first call kinematics.record_pose_first_us;
 * the QSM on a record against parametric kinematics: kinematics.qsm_*);
 * the record stays const to its readers and several threads may pose it at
 * once (one copy is kept). wb_record_add_column and wb_record_column_data
 * drop the kept values: after writing through a pointer that
 * wb_record_column_data returned before a pose call, call it again (or
 * wb_record_derive_rates) before the next pose. wb_record_derive_rates
 * writes the same values as columns.
 * Mirroring of the left wing is done by wingbeat/frames.h. */
#define WB_RECORD_SPLINE_BLOCK 40
#define WB_RECORD_SPLINE_MARGIN 20
WB_EXPORT wb_status wb_record_pose(const wb_record *r, wb_side side, size_t row,
                                   double pose[WB_POSE_N], wb_context *ctx) WB_MUST_CHECK;

/* Adds every missing rate and acceleration column of the channels present
 * (wing angles, sp, roll, pitch, yaw, velocities), filled from the splines
 * described above, and sets metadata rates=spline. A record with
 * wingbeat_periodic=1 already has all of them. */
WB_EXPORT wb_status wb_record_derive_rates(wb_record *r, wb_context *ctx) WB_MUST_CHECK;

/* Pose jet at any time t: on [t_i, t_{i+1}] each angle is the cubic Hermite
 * interpolant of its value and rate at the two rows, each rate the Hermite
 * interpolant of rate and acceleration, each acceleration linear; the same
 * for velocity and acceleration. With spline derivatives this is exactly
 * the spline. Before the record's first time the first row's state is held
 * (values and derivatives), after the last time the last row's. */
WB_EXPORT wb_status wb_record_pose_at(const wb_record *r, wb_side side, double t,
                                      double pose[WB_POSE_N], wb_context *ctx) WB_MUST_CHECK;

/* The state `lag` seconds before row `row` (Wagner's t_eq = t − T/8, paper
 * App. D). Like wb_record_pose_at(t_row − lag), except in a record with
 * wingbeat_periodic=1: there the wing angles are those of the row's own
 * periodic wingbeat at the wrapped time (its rows and its first row one
 * period later close the cycle), while the body channels, continuous across
 * wingbeats, are interpolated at t_row − lag. */
WB_EXPORT wb_status wb_record_pose_lagged(const wb_record *r, wb_side side, size_t row, double lag,
                                          double pose[WB_POSE_N], wb_context *ctx) WB_MUST_CHECK;

/* ---- datasets ---------------------------------------------------------------- */

/* Several records, each with a weight, and their wingbeats. */
typedef struct wb_dataset wb_dataset;

WB_EXPORT wb_dataset *wb_dataset_create(wb_context *ctx);
/* Destroys the dataset and the records it owns; NULL allowed. */
WB_EXPORT void wb_dataset_destroy(wb_dataset *d);
/* Adds a record (ownership taken, also on failure) with weight ≥ 0. */
WB_EXPORT wb_status wb_dataset_add(wb_dataset *d, wb_record *r, double weight,
                                   wb_context *ctx) WB_MUST_CHECK;
/* Reads each file and adds it with weight 1. */
WB_EXPORT wb_status wb_dataset_add_files(wb_dataset *d, int n, const char *const *paths,
                                         wb_context *ctx) WB_MUST_CHECK;
WB_EXPORT int wb_dataset_record_count(const wb_dataset *d);
WB_EXPORT const wb_record *wb_dataset_record(const wb_dataset *d, int i);
WB_EXPORT double wb_dataset_weight(const wb_dataset *d, int i);

/* The dataset's wingbeats: every wingbeat of every record, in record order,
 * except those that begin before a record's transient_s. */
WB_EXPORT int wb_dataset_wingbeat_count(const wb_dataset *d);
/* Record index and rows [begin, end) of dataset wingbeat k. */
WB_EXPORT wb_status wb_dataset_wingbeat(const wb_dataset *d, int k, int *record, size_t *begin,
                                        size_t *end, wb_context *ctx) WB_MUST_CHECK;
/* Splits the wingbeats into training and validation: is_validation[k]
 * (wb_dataset_wingbeat_count entries) is set to 1 for round(fraction · N)
 * wingbeats drawn without replacement (Fisher-Yates with its own generator
 * seeded by `seed`), 0 for the rest. Deterministic for a seed; fraction in
 * [0, 1]. */
WB_EXPORT wb_status wb_dataset_split(const wb_dataset *d, double validation_fraction,
                                     uint64_t seed, unsigned char *is_validation,
                                     wb_context *ctx) WB_MUST_CHECK;

/* ---- provenance ---------------------------------------------------------------- */

/* FNV-1a 64-bit hash of a file's bytes (a fingerprint of a record file for
 * provenance, not a cryptographic hash). Only regular files of at most
 * WB_TEXT_FILE_MAX_BYTES (wingbeat/io.h) are hashed: WB_ERR_IO or
 * WB_ERR_SIZE otherwise; WB_ERR_NULL for a NULL argument. */
WB_EXPORT wb_status wb_record_hash_file(const char *path, uint64_t *hash,
                                        wb_context *ctx) WB_MUST_CHECK;

/* ---- the paper's error metric -------------------------------------------------- */

/* Normalized RMSE of a model force against a reference (paper Sec. I and
 * App. D: "RMSE of F_z normalized by half the amplitude"):
 *   e = sqrt(Σ w_i (F_i − F_ref,i)² / Σ w_i) / ((max F_ref − min F_ref) / 2),
 * the max and min over samples of positive weight. `weight` NULL means all
 * 1. A constant reference (zero amplitude) is WB_ERR_NUMERIC. */
WB_EXPORT wb_status wb_metric_nrmse(size_t n, const double *model, const double *reference,
                                    const double *weight, double *error,
                                    wb_context *ctx) WB_MUST_CHECK;
/* The same pooled over several series (a flight case made of several
 * records or wingbeats): one RMSE over all samples, normalized by half the
 * amplitude of all reference samples together. */
WB_EXPORT wb_status wb_metric_nrmse_pooled(int nseries, const size_t *n,
                                           const double *const *model,
                                           const double *const *reference, double *error,
                                           wb_context *ctx) WB_MUST_CHECK;

#ifdef __cplusplus
}
#endif
#endif /* WINGBEAT_RECORD_H */
