/* QSM evaluation cost, one core: time per time step (both wings; the
 * _per_wing_step figures are the same per step of one wing) and
 * wingbeats per second for the conventional and data-driven models at 100
 * and 1,000 steps per wingbeat, for the value alone, the value with the
 * derivatives with respect to 10 kinematic parameters
 * (wb_qsm_eval_derivatives) and central differences for the same 10
 * parameters (21 evaluations), with the ratios to the value; the
 * blade-element mode at 100 steps for reference; peak memory.
 * Shipped hawkmoth at its hover kinematics, literature coefficients,
 * representative points unless the figure says blade_element.
 * 100 steps is not a multiple of 8, so there the Wagner states at t − T/8
 * are evaluated separately (qsm.h); at 1,000 they are a table shift.
 * The hover is mirror-symmetric, so the evaluator computes the right wing
 * and mirrors it (qsm.h); the two_wings_ figures time the same flight
 * given as asymmetric kinematics with equal wings, where both wings are
 * computed (derivatives with respect to the same 10 parameters, which
 * then move the right wing only).
 * Usage: bench_qsm [repeats] */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bench_util.h"
#include "wingbeat/wingbeat.h"

/* The 10 parameters: frequency and the hover's wing waveforms. */
static const char *const PARAMS[10] = {
    "frequency",
    "right.positional.offset",
    "right.positional.amplitude",
    "right.positional.shape",
    "right.elevation.offset",
    "right.elevation.amplitude",
    "right.feathering.offset",
    "right.feathering.amplitude",
    "right.feathering.shape",
    "right.feathering.phase",
};

typedef enum { RUN_VALUE, RUN_DERIV, RUN_FD } run_kind;

typedef struct setup {
  wb_qsm *q;
  wb_kinematics *k, *kc, *ka; /* ka: k as asymmetric kinematics, equal wings */
  int idx_a[10];              /* the parameters of ka: right wing's, frequency */
  const double *hinge;
  int idx[10];
  const int *sel; /* the 10 parameters of k: idx, or idx_a while k is ka */
  double *p;
  double sink;
} setup;

static int run_once(setup *S, run_kind kind, int steps, wb_context *ctx) {
  wb_qsm_summary s;
  double ds[WB_QSM_FIGURE_COUNT * 10];
  switch (kind) {
  case RUN_VALUE:
    if (wb_qsm_eval(S->q, S->k, S->hinge, 0.0, steps, &s, ctx) != WB_OK) return 0;
    S->sink += s.lift;
    return 1;
  case RUN_DERIV:
    if (wb_qsm_eval_derivatives(S->q, S->k, S->hinge, 0.0, steps, S->sel, 10, &s, ds, ctx) !=
        WB_OK)
      return 0;
    S->sink += s.lift + ds[3];
    return 1;
  case RUN_FD:
    if (wb_qsm_eval(S->q, S->k, S->hinge, 0.0, steps, &s, ctx) != WB_OK) return 0;
    S->sink += s.lift;
    for (int j = 0; j < 10; j++) {
      double x = S->p[S->idx[j]], h = 1e-5 * (fabs(x) > 1 ? fabs(x) : 1.0), f[2];
      for (int e = 0; e < 2; e++) {
        S->p[S->idx[j]] = x + (e ? h : -h);
        if (wb_kinematics_set_params(S->kc, S->p, ctx) != WB_OK) return 0;
        if (wb_qsm_eval(S->q, S->kc, S->hinge, 0.0, steps, &s, ctx) != WB_OK) return 0;
        f[e] = s.lift;
      }
      S->p[S->idx[j]] = x;
      S->sink += (f[1] - f[0]) / (2 * h);
    }
    return 1;
  }
  return 0;
}

/* Median seconds per wingbeat over `repeats` runs of enough wingbeats to
 * take about 40 ms each. */
static double time_beat(setup *S, run_kind kind, int steps, int repeats, double *spread,
                        wb_context *ctx) {
  double t0 = bench_now();
  int n = 0;
  while (bench_now() - t0 < 0.01) {
    if (!run_once(S, kind, steps, ctx)) return -1;
    n++;
  }
  int beats = (int)(0.04 / ((bench_now() - t0) / n)) + 1;
  double *t = malloc(sizeof(double) * (size_t)repeats), med;
  for (int r = 0; r < repeats; r++) {
    double a = bench_now();
    for (int b = 0; b < beats; b++)
      if (!run_once(S, kind, steps, ctx)) return -1;
    t[r] = (bench_now() - a) / beats;
  }
  bench_stats(t, repeats, &med, spread);
  free(t);
  return med;
}

int main(int argc, char **argv) {
  int repeats = argc > 1 ? atoi(argv[1]) : 9;
  if (repeats < 1) repeats = 1;
  wb_context *ctx = wb_context_create(1);
  wb_insect *ins = NULL;
  wb_kinematics *k = NULL;
  if (wb_insect_read("embedded:hawkmoth/insect.ini", &ins, ctx) != WB_OK ||
      wb_kinematics_read(ins->kinematics, &k, ctx) != WB_OK) {
    fprintf(stderr, "bench_qsm: %s\n", wb_context_message(ctx));
    return 1;
  }
  static const char *const model_file[2] = {"embedded:models/conventional.ini",
                                            "embedded:models/data_driven.ini"};
  static const char *const coef_file[2] = {"embedded:coefficients/conventional-literature.ini",
                                           "embedded:coefficients/data-driven-literature.ini"};
  static const char *const short_name[2] = {"conventional", "data_driven"};
  setup S = {0};
  S.k = k;
  S.sel = S.idx;
  S.kc = wb_kinematics_copy(k);
  S.hinge = ins->hinge;
  S.p = malloc(sizeof(double) * (size_t)wb_kinematics_param_count(k));
  wb_kinematics_get_params(k, S.p);
  S.ka = wb_kinematics_copy(k);
  if (!S.ka || wb_kinematics_set_symmetric(S.ka, 0, ctx) != WB_OK) {
    fprintf(stderr, "bench_qsm: %s\n", wb_context_message(ctx));
    return 1;
  }
  for (int j = 0; j < 10; j++) {
    S.idx[j] = wb_kinematics_param_index(k, PARAMS[j]);
    S.idx_a[j] = wb_kinematics_param_index(S.ka, PARAMS[j]);
    if (S.idx[j] < 0 || S.idx_a[j] < 0) {
      fprintf(stderr, "bench_qsm: no parameter %s\n", PARAMS[j]);
      return 1;
    }
  }
  static const int step_counts[2] = {100, 1000};
  for (int mk = 0; mk < 2; mk++) {
    wb_model *m = NULL;
    if (wb_model_read(model_file[mk], &m, ctx) != WB_OK ||
        wb_model_read_coefficients(m, coef_file[mk], ctx) != WB_OK) {
      fprintf(stderr, "bench_qsm: %s\n", wb_context_message(ctx));
      return 1;
    }
    S.q = wb_qsm_create(m, ins->wing, ins->density, ins->viscosity, 1000, ctx);
    if (!S.q || wb_qsm_reserve_params(S.q, 10, ctx) != WB_OK) {
      fprintf(stderr, "bench_qsm: %s\n", wb_context_message(ctx));
      return 1;
    }
    for (int mode = 0; mode < 2; mode++) {
      if (wb_qsm_set_mode(S.q, (wb_qsm_mode)mode, ctx) != WB_OK) return 1;
      for (int si = 0; si < 2; si++) {
        const int steps = step_counts[si];
        if (mode == WB_QSM_BLADE_ELEMENT && steps > 100) continue;
        char fig[128];
        const char *mname = mode == WB_QSM_BLADE_ELEMENT ? "_blade_element" : "";
        double sv, sd, sf;
        double tv = time_beat(&S, RUN_VALUE, steps, repeats, &sv, ctx);
        double td = time_beat(&S, RUN_DERIV, steps, repeats, &sd, ctx);
        double tf = mode == WB_QSM_BLADE_ELEMENT ? -1 : time_beat(&S, RUN_FD, steps, repeats, &sf, ctx);
        if (tv < 0 || td < 0) {
          fprintf(stderr, "bench_qsm: %s\n", wb_context_message(ctx));
          return 1;
        }
        snprintf(fig, sizeof fig, "qsm.%s%s.steps%d.value_us_per_step", short_name[mk], mname, steps);
        bench_report(fig, 1e6 * tv / steps, "us", repeats, sv);
        snprintf(fig, sizeof fig, "qsm.%s%s.steps%d.value_us_per_wing_step", short_name[mk], mname, steps);
        bench_report(fig, 0.5e6 * tv / steps, "us", repeats, sv);
        snprintf(fig, sizeof fig, "qsm.%s%s.steps%d.value_wingbeats_per_s", short_name[mk], mname, steps);
        bench_report(fig, 1.0 / tv, "1/s", repeats, sv);
        snprintf(fig, sizeof fig, "qsm.%s%s.steps%d.deriv10_us_per_step", short_name[mk], mname, steps);
        bench_report(fig, 1e6 * td / steps, "us", repeats, sd);
        snprintf(fig, sizeof fig, "qsm.%s%s.steps%d.deriv10_us_per_wing_step", short_name[mk], mname, steps);
        bench_report(fig, 0.5e6 * td / steps, "us", repeats, sd);
        snprintf(fig, sizeof fig, "qsm.%s%s.steps%d.deriv10_wingbeats_per_s", short_name[mk], mname, steps);
        bench_report(fig, 1.0 / td, "1/s", repeats, sd);
        snprintf(fig, sizeof fig, "qsm.%s%s.steps%d.deriv10_over_value", short_name[mk], mname, steps);
        bench_report(fig, td / tv, "ratio", repeats, sd + sv);
        if (mode == WB_QSM_REPRESENTATIVE) {
          /* the same flight as asymmetric kinematics with equal wings: both
           * wings evaluated, where the symmetric hover evaluates the right
           * wing and mirrors it (qsm.h) */
          wb_kinematics *k_sym = S.k;
          S.k = S.ka;
          S.sel = S.idx_a;
          double sa;
          double ta = time_beat(&S, RUN_VALUE, steps, repeats, &sa, ctx);
          double sad;
          double tad = time_beat(&S, RUN_DERIV, steps, repeats, &sad, ctx);
          S.k = k_sym;
          S.sel = S.idx;
          if (ta < 0 || tad < 0) {
            fprintf(stderr, "bench_qsm: %s\n", wb_context_message(ctx));
            return 1;
          }
          snprintf(fig, sizeof fig, "qsm.%s.steps%d.two_wings_value_us_per_wing_step", short_name[mk], steps);
          bench_report(fig, 0.5e6 * ta / steps, "us", repeats, sa);
          snprintf(fig, sizeof fig, "qsm.%s.steps%d.two_wings_deriv10_over_value", short_name[mk], steps);
          bench_report(fig, tad / ta, "ratio", repeats, sad + sa);
        }
        if (tf > 0) {
          snprintf(fig, sizeof fig, "qsm.%s%s.steps%d.central_diff10_us_per_step", short_name[mk], mname, steps);
          bench_report(fig, 1e6 * tf / steps, "us", repeats, sf);
          snprintf(fig, sizeof fig, "qsm.%s%s.steps%d.central_diff10_over_value", short_name[mk], mname, steps);
          bench_report(fig, tf / tv, "ratio", repeats, sf + sv);
        }
      }
    }
    wb_qsm_destroy(S.q);
    wb_model_destroy(m);
  }
  bench_report("qsm.peak_rss_mb", bench_peak_rss_mb(), "MB", 1, 0.0);
  if (S.sink == 12345.678) printf("#\n");
  free(S.p);
  wb_kinematics_destroy(S.kc);
  wb_kinematics_destroy(S.ka);
  wb_kinematics_destroy(k);
  wb_insect_destroy(ins);
  wb_context_destroy(ctx);
  return 0;
}
