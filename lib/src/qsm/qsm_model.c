/* QSM models: the term tables of paper App. B (Eq. conventional_QSM) and
 * App. D (Eq. new_QSM), coefficients, and the model / coefficient files. */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/wb_math.h"
#include "io/data_source.h"
#include "io/ini_file.h"
#include "qsm/extra_terms.h"
#include "qsm/qsm_impl.h"
#include "wingbeat/candidates.h"
#include "wingbeat/io.h"

/* ---- term tables ------------------------------------------------------------ */

/* Reynolds groups of Eq. conventional_QSM: lift, drag and rotational terms
 * scale with exp(γ1 Re_x^γ2), added mass with 1 + γ1 Re^γ2. Re is taken at
 * the group's representative point; rc, rd and am have none of their own
 * and use the translational-lift point. */
static const qsm_group_desc conventional_groups[] = {
    {"tc", QSM_FACTOR_EXP, QSM_RE_X, QSM_PT_TC},
    {"td", QSM_FACTOR_EXP, QSM_RE_X, QSM_PT_TD},
    {"rc", QSM_FACTOR_EXP, QSM_RE_X, QSM_PT_TC},
    {"rd", QSM_FACTOR_EXP, QSM_RE_X, QSM_PT_TC},
    {"am", QSM_FACTOR_LINEAR, QSM_RE_TOTAL, QSM_PT_TC},
};

/* App. B: f_tc, f_tc,Wg, f_td, f_td,Wg, f_rc, f_rd, f_am. */
static const qsm_term_desc conventional_terms[] = {
    {"b0", -1, QSM_COEF_CONST, QSM_MECH_B0, 0, QSM_PART_ALL, 0},
    {"tc", 0, QSM_COEF_CL, QSM_MECH_TC, 0, QSM_PART_ALL, 0},
    {"tc_Wg", 0, QSM_COEF_CL, QSM_MECH_TC_WG, 0, QSM_PART_ALL, 0},
    {"td", 1, QSM_COEF_CD, QSM_MECH_TD, 0, QSM_PART_ALL, 0},
    {"td_Wg", 1, QSM_COEF_CD, QSM_MECH_TD_WG, 0, QSM_PART_ALL, 0},
    {"rc", 2, QSM_COEF_LINEAR, QSM_MECH_RC, 0, QSM_PART_ALL, 0},
    {"rd", 3, QSM_COEF_LINEAR, QSM_MECH_RD, 0, QSM_PART_ALL, 0},
    {"am", 4, QSM_COEF_AM, QSM_MECH_AM, 0, QSM_PART_ALL, 0},
};

/* Eq. new_QSM's nine Reynolds groups. */
static const qsm_group_desc data_driven_groups[] = {
    {"tc_ch", QSM_FACTOR_EXP, QSM_RE_X, QSM_PT_TC},
    {"td_ch", QSM_FACTOR_EXP, QSM_RE_X, QSM_PT_TD},
    {"rc_ch", QSM_FACTOR_EXP, QSM_RE_X, QSM_PT_TC},
    {"rd_ch", QSM_FACTOR_EXP, QSM_RE_X, QSM_PT_TC},
    {"am", QSM_FACTOR_LINEAR, QSM_RE_TOTAL, QSM_PT_TC},
    {"tc_sp", QSM_FACTOR_EXP, QSM_RE_Y, QSM_PT_TC_SP},
    {"td_sp", QSM_FACTOR_EXP, QSM_RE_Y, QSM_PT_TD_SP},
    {"rc_sp", QSM_FACTOR_EXP, QSM_RE_Y, QSM_PT_TC_SP},
    {"rd_sp", QSM_FACTOR_EXP, QSM_RE_Y, QSM_PT_TC_SP},
};

/* App. D, Eq. new_QSM, term by term. */
static const qsm_term_desc data_driven_terms[] = {
    {"b0", -1, QSM_COEF_CONST, QSM_MECH_B0, 0, QSM_PART_ALL, 0},
    {"tc_ch_bd", 0, QSM_COEF_CL, QSM_MECH_TC, 0, QSM_PART_BD, 0},
    {"tc_ch_cp", 0, QSM_COEF_CL, QSM_MECH_TC, 0, QSM_PART_CP, 0},
    {"tc_ch_fl", 0, QSM_COEF_CL, QSM_MECH_TC, 0, QSM_PART_FL, 0},
    {"tc_ch_Wg", 0, QSM_COEF_CL, QSM_MECH_TC_WG, 0, QSM_PART_ALL, 0},
    {"td_ch_bd", 1, QSM_COEF_CD, QSM_MECH_TD, 0, QSM_PART_BD, 0},
    {"td_ch_cp", 1, QSM_COEF_CD, QSM_MECH_TD, 0, QSM_PART_CP, 0},
    {"td_ch_fl", 1, QSM_COEF_CD, QSM_MECH_TD, 0, QSM_PART_FL, 0},
    {"td_ch_Wg", 1, QSM_COEF_CD, QSM_MECH_TD_WG, 0, QSM_PART_ALL, 0},
    {"rc_ch_bd", 2, QSM_COEF_LINEAR, QSM_MECH_RC, 0, QSM_PART_BD, 0},
    {"rc_ch_fl", 2, QSM_COEF_LINEAR, QSM_MECH_RC, 0, QSM_PART_FL, 0},
    {"rc_ch_Wg", 2, QSM_COEF_LINEAR, QSM_MECH_RC_WG, 0, QSM_PART_ALL, 0},
    {"rd_ch", 3, QSM_COEF_LINEAR, QSM_MECH_RD, 0, QSM_PART_ALL, 0},
    {"am", 4, QSM_COEF_AM, QSM_MECH_AM, 0, QSM_PART_ALL, 0},
    {"tc_sp_bd", 5, QSM_COEF_CL, QSM_MECH_TC, 1, QSM_PART_BD, 0},
    {"tc_sp_cp", 5, QSM_COEF_CL, QSM_MECH_TC, 1, QSM_PART_CP, 0},
    {"tc_sp_fl", 5, QSM_COEF_CL, QSM_MECH_TC, 1, QSM_PART_FL, 0},
    {"tc_sp_Wg", 5, QSM_COEF_CL, QSM_MECH_TC_WG, 1, QSM_PART_ALL, 0},
    {"td_sp_bd", 6, QSM_COEF_CD, QSM_MECH_TD, 1, QSM_PART_BD, 0},
    {"td_sp_cp", 6, QSM_COEF_CD, QSM_MECH_TD, 1, QSM_PART_CP, 0},
    {"td_sp_fl", 6, QSM_COEF_CD, QSM_MECH_TD, 1, QSM_PART_FL, 0},
    {"td_sp_Wg", 6, QSM_COEF_CD, QSM_MECH_TD_WG, 1, QSM_PART_ALL, 0},
    {"rc_sp_bd", 7, QSM_COEF_LINEAR, QSM_MECH_RC, 1, QSM_PART_BD, 0},
    {"rc_sp_fl", 7, QSM_COEF_LINEAR, QSM_MECH_RC, 1, QSM_PART_FL, 0},
    {"rc_sp_Wg", 7, QSM_COEF_LINEAR, QSM_MECH_RC_WG, 1, QSM_PART_ALL, 0},
    {"rd_sp", 8, QSM_COEF_LINEAR, QSM_MECH_RD, 1, QSM_PART_ALL, 0},
};

#define COUNT_OF(a) ((int)(sizeof(a) / sizeof((a)[0])))

/* ---- model object -------------------------------------------------------------- */

/* dst = a b, truncated to n − 1 characters (0 then); by hand, not
 * snprintf, whose truncation GCC cannot rule out once inlined. */
static int set_name(char *dst, size_t n, const char *a, const char *b) {
  size_t k = 0;
  for (const char *p = a; *p && k + 1 < n; p++) dst[k++] = *p;
  for (const char *p = b; *p && k + 1 < n; p++) dst[k++] = *p;
  if (n > 0) dst[k] = '\0';
  return strlen(a) + strlen(b) < n;
}

static void forget_sigma(wb_model *m) {
  for (int j = 0; j < QSM_MAX_BETA; j++) m->beta_sigma[j] = NAN;
  for (int j = 0; j < QSM_MAX_GAMMA; j++) m->gamma_sigma[j] = NAN;
}

/* Term t (in m->terms) switched on, with its β slots from beta_count on. */
static void term_slots(wb_model *m, int t) {
  const qsm_coef coef = m->terms[t].coef;
  char name[QSM_NAME_LEN]; /* a copy: beta_name and terms are both in m */
  memcpy(name, m->terms[t].name, sizeof name);
  const int nb = m->beta_count;
  m->enabled[t] = 1;
  m->term_beta[t] = nb;
  switch (coef) {
  case QSM_COEF_CL:
    set_name(m->beta_name[nb], QSM_NAME_LEN, name, "1");
    set_name(m->beta_name[nb + 1], QSM_NAME_LEN, name, "2");
    m->term_nbeta[t] = 2;
    break;
  case QSM_COEF_AM:
    set_name(m->beta_name[nb], QSM_NAME_LEN, name, "_trans");
    set_name(m->beta_name[nb + 1], QSM_NAME_LEN, name, "_rot");
    m->term_nbeta[t] = 2;
    break;
  default:
    set_name(m->beta_name[nb], QSM_NAME_LEN, name, "");
    m->term_nbeta[t] = 1;
    break;
  }
  for (int j = 0; j < m->term_nbeta[t]; j++) m->beta_term[nb + j] = t;
  m->beta_count = nb + m->term_nbeta[t];
}

wb_model *wb_model_create(wb_model_kind kind, wb_context *ctx) {
  if (kind != WB_MODEL_CONVENTIONAL && kind != WB_MODEL_DATA_DRIVEN) {
    wb_fail(ctx, WB_ERR_DOMAIN, "wb_model_create: unknown model kind %d", (int)kind);
    return NULL;
  }
  wb_model *m = calloc(1, sizeof *m);
  if (!m) {
    wb_fail(ctx, WB_ERR_NOMEM, "wb_model_create: out of memory");
    return NULL;
  }
  m->kind = kind;
  if (kind == WB_MODEL_CONVENTIONAL) {
    memcpy(m->terms, conventional_terms, sizeof conventional_terms);
    m->term_count = COUNT_OF(conventional_terms);
    m->groups = conventional_groups;
    m->group_count = COUNT_OF(conventional_groups);
  } else {
    memcpy(m->terms, data_driven_terms, sizeof data_driven_terms);
    m->term_count = COUNT_OF(data_driven_terms);
    m->groups = data_driven_groups;
    m->group_count = COUNT_OF(data_driven_groups);
  }
  snprintf(m->name, sizeof m->name, "%s", wb_model_kind_name(kind));
  for (int t = 0; t < m->term_count; t++) term_slots(m, t);
  m->extra_first = m->term_count;
  m->gamma_count = 2 * m->group_count;
  forget_sigma(m);
  for (int g = 0; g < m->group_count; g++) {
    set_name(m->gamma_name[2 * g], QSM_NAME_LEN, m->groups[g].name, "1");
    set_name(m->gamma_name[2 * g + 1], QSM_NAME_LEN, m->groups[g].name, "2");
  }
  return m;
}

wb_status wb_model_add_term(wb_model *m, const char *name, const qsm_term_ops *ops, int group,
                            qsm_coef coef, int spanwise, qsm_part part, wb_context *ctx) {
  if (!m || !name || !ops) return wb_fail(ctx, WB_ERR_NULL, "wb_model_add_term: NULL argument");
  if (m->extra_count)
    return wb_fail(ctx, WB_ERR_UNSUPPORTED, "wb_model_add_term: %s: the model has extra terms",
                   name);
  if ((int)coef < QSM_COEF_CONST || coef > QSM_COEF_AM || group < -1 ||
      group >= m->group_count || (spanwise != 0 && spanwise != 1) ||
      (int)part < QSM_PART_ALL || part > QSM_PART_FL || strlen(name) + 7 > QSM_NAME_LEN)
    return wb_fail(ctx, WB_ERR_DOMAIN, "wb_model_add_term: %s: bad descriptor", name);
  if (m->term_count >= QSM_MAX_TERMS || m->beta_count + 2 > QSM_MAX_BETA)
    return wb_fail(ctx, WB_ERR_SIZE, "wb_model_add_term: %s: the model is full", name);
  const int t = m->term_count;
  qsm_term_desc *d = &m->terms[t];
  *d = (qsm_term_desc){"", group, coef, QSM_MECH_CUSTOM, spanwise, part, 0};
  snprintf(d->name, sizeof d->name, "%s", name);
  m->term_ops[t] = ops;
  term_slots(m, t);
  for (int j = m->term_beta[t]; j < m->beta_count; j++) {
    m->beta[j] = 0.0;
    m->beta_sigma[j] = NAN;
  }
  m->term_count++;
  m->extra_first = m->term_count;
  return WB_OK;
}

static char *dup_string(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

/* Frees m's provenance values (the only memory a model owns besides
 * itself) and empties the list. */
static void free_provenance(wb_model *m) {
  for (int i = 0; i < m->provenance_count; i++) {
    free(m->prov_value[i]);
    m->prov_value[i] = NULL;
  }
  m->provenance_count = 0;
}

/* A deep copy: the plain data at once, then the provenance strings of its
 * own; NULL (nothing kept) when memory runs out. */
wb_model *wb_model_copy(const wb_model *m) {
  if (!m) return NULL;
  wb_model *c = malloc(sizeof *c);
  if (!c) return NULL;
  *c = *m;
  for (int i = 0; i < m->provenance_count; i++)
    if (!(c->prov_value[i] = dup_string(m->prov_value[i]))) {
      c->provenance_count = i; /* the copies made so far */
      wb_model_destroy(c);
      return NULL;
    }
  return c;
}

void wb_model_destroy(wb_model *m) {
  if (!m) return;
  free_provenance(m);
  free(m);
}

wb_model_kind wb_model_kind_of(const wb_model *m) { return m->kind; }

const char *wb_model_kind_name(wb_model_kind kind) {
  switch (kind) {
  case WB_MODEL_CONVENTIONAL: return "conventional";
  case WB_MODEL_DATA_DRIVEN: return "data_driven";
  }
  return NULL;
}

wb_status wb_model_kind_from_name(const char *name, wb_model_kind *kind) {
  if (!name || !kind) return WB_ERR_NULL;
  if (strcmp(name, "conventional") == 0) {
    *kind = WB_MODEL_CONVENTIONAL;
    return WB_OK;
  }
  if (strcmp(name, "data_driven") == 0) {
    *kind = WB_MODEL_DATA_DRIVEN;
    return WB_OK;
  }
  return WB_ERR_NOT_FOUND;
}

const char *wb_model_name(const wb_model *m) { return m->name; }

int wb_model_lift_drag(const wb_model *m) { return m ? m->inplane : 0; }

const char *wb_model_centre_of_pressure(const wb_model *m) {
  return m ? (m->cop ? "dickinson" : "area") : NULL;
}

const char *wb_model_added_mass(const wb_model *m) {
  return m ? (m->am_pf ? "potential_flow" : "app_b") : NULL;
}

void wb_model_set_potential_am(wb_model *m, int on) {
  m->am_pf = on != 0;
  for (int t = 0; t < m->term_count; t++)
    if (m->terms[t].mech == QSM_MECH_AM) m->terms[t].potential = m->am_pf;
}

const char *wb_model_law_name(const wb_model *m) {
  return m ? qsm_law_form_name(m->law.form) : NULL;
}

int wb_model_term_count(const wb_model *m) { return m->term_count; }

const char *wb_model_term_name(const wb_model *m, int term) {
  if (term < 0 || term >= m->term_count) return NULL;
  return m->terms[term].name;
}

int wb_model_term_index(const wb_model *m, const char *name) {
  if (!name) return -1;
  for (int t = 0; t < m->term_count; t++)
    if (strcmp(m->terms[t].name, name) == 0) return t;
  return -1;
}

int wb_model_extra_count(const wb_model *m) { return m->extra_count; }

const char *wb_model_term_function(const wb_model *m, int term) {
  const int k = term - m->extra_first;
  return k >= 0 && k < m->extra_count ? m->extra[k].function : NULL;
}

const double *wb_model_extra_point(const wb_model *m) { return m->extra_point; }

wb_term_class wb_model_term_class(const wb_model *m, int term) {
  if (!m || term < 0 || term >= m->term_count) return WB_TERM_CLASS_COUNT;
  switch (m->terms[term].mech) {
  case QSM_MECH_B0: return WB_TERM_CONSTANT;
  case QSM_MECH_TC:
  case QSM_MECH_TD: return WB_TERM_TRANSLATIONAL;
  case QSM_MECH_TC_WG:
  case QSM_MECH_TD_WG:
  case QSM_MECH_RC_WG: return WB_TERM_WAGNER;
  case QSM_MECH_RC:
  case QSM_MECH_RD: return WB_TERM_ROTATIONAL;
  case QSM_MECH_AM: return WB_TERM_ADDED_MASS;
  case QSM_MECH_EXTRA:
  case QSM_MECH_CUSTOM: break;
  }
  return WB_TERM_EXTRA;
}

const char *wb_term_class_name(wb_term_class c) {
  static const char *const names[WB_TERM_CLASS_COUNT] = {
      "constant", "translational", "wagner", "rotational", "added_mass", "extra"};
  return (int)c >= 0 && c < WB_TERM_CLASS_COUNT ? names[c] : NULL;
}

int wb_model_term_enabled(const wb_model *m, int term) {
  if (term < 0 || term >= m->term_count) return 0;
  return m->enabled[term];
}

wb_status wb_model_set_term_enabled(wb_model *m, int term, int enabled,
                                    wb_context *ctx) {
  if (!m) return wb_fail(ctx, WB_ERR_NULL, "wb_model_set_term_enabled: NULL model");
  if (term < 0 || term >= m->term_count)
    return wb_fail(ctx, WB_ERR_DOMAIN, "term index %d outside 0..%d", term,
                   m->term_count - 1);
  m->enabled[term] = enabled ? 1 : 0;
  return WB_OK;
}

int wb_model_term_group(const wb_model *m, int term) {
  if (term < 0 || term >= m->term_count) return -1;
  return m->terms[term].group;
}

int wb_model_term_beta(const wb_model *m, int term, int *count) {
  if (term < 0 || term >= m->term_count) {
    if (count) *count = 0;
    return -1;
  }
  if (count) *count = m->term_nbeta[term];
  return m->term_beta[term];
}

int wb_model_beta_count(const wb_model *m) { return m->beta_count; }
int wb_model_gamma_count(const wb_model *m) { return m->gamma_count; }

const char *wb_model_beta_name(const wb_model *m, int j) {
  if (j < 0 || j >= m->beta_count) return NULL;
  return m->beta_name[j];
}

const char *wb_model_gamma_name(const wb_model *m, int j) {
  if (j < 0 || j >= m->gamma_count) return NULL;
  return m->gamma_name[j];
}

int wb_model_beta_index(const wb_model *m, const char *name) {
  if (!name) return -1;
  for (int j = 0; j < m->beta_count; j++)
    if (strcmp(m->beta_name[j], name) == 0) return j;
  return -1;
}

int wb_model_gamma_index(const wb_model *m, const char *name) {
  if (!name) return -1;
  for (int j = 0; j < m->gamma_count; j++)
    if (strcmp(m->gamma_name[j], name) == 0) return j;
  return -1;
}

int wb_model_beta_term(const wb_model *m, int j) {
  if (j < 0 || j >= m->beta_count) return -1;
  return m->beta_term[j];
}

int wb_model_beta_group(const wb_model *m, int j) {
  if (j < 0 || j >= m->beta_count) return -1;
  return m->terms[m->beta_term[j]].group;
}

const double *wb_model_beta(const wb_model *m) { return m->beta; }
const double *wb_model_gamma(const wb_model *m) { return m->gamma; }

wb_status wb_model_set_beta(wb_model *m, const double *beta, wb_context *ctx) {
  if (!m || !beta) return wb_fail(ctx, WB_ERR_NULL, "wb_model_set_beta: NULL argument");
  for (int j = 0; j < m->beta_count; j++)
    if (!isfinite(beta[j]))
      return wb_fail(ctx, WB_ERR_NONFINITE, "beta '%s' is not finite", m->beta_name[j]);
  memcpy(m->beta, beta, sizeof *beta * (size_t)m->beta_count);
  forget_sigma(m);
  return WB_OK;
}

wb_status wb_model_set_gamma(wb_model *m, const double *gamma, wb_context *ctx) {
  if (!m || !gamma)
    return wb_fail(ctx, WB_ERR_NULL, "wb_model_set_gamma: NULL argument");
  for (int j = 0; j < m->gamma_count; j++)
    if (!isfinite(gamma[j]))
      return wb_fail(ctx, WB_ERR_NONFINITE, "gamma '%s' is not finite", m->gamma_name[j]);
  memcpy(m->gamma, gamma, sizeof *gamma * (size_t)m->gamma_count);
  forget_sigma(m);
  return WB_OK;
}

const double *wb_model_beta_sigma(const wb_model *m) { return m->beta_sigma; }
const double *wb_model_gamma_sigma(const wb_model *m) { return m->gamma_sigma; }

/* A standard error is NaN (not known) or finite and >= 0. */
static int sigma_ok(double s) { return isnan(s) || (isfinite(s) && s >= 0.0); }

wb_status wb_model_set_sigma(wb_model *m, const double *beta_sigma, const double *gamma_sigma,
                             wb_context *ctx) {
  if (!m) return wb_fail(ctx, WB_ERR_NULL, "wb_model_set_sigma: NULL model");
  for (int j = 0; beta_sigma && j < m->beta_count; j++)
    if (!sigma_ok(beta_sigma[j]))
      return wb_fail(ctx, WB_ERR_DOMAIN, "standard error of beta '%s' is %g, not >= 0 or NaN",
                     m->beta_name[j], beta_sigma[j]);
  for (int j = 0; gamma_sigma && j < m->gamma_count; j++)
    if (!sigma_ok(gamma_sigma[j]))
      return wb_fail(ctx, WB_ERR_DOMAIN, "standard error of gamma '%s' is %g, not >= 0 or NaN",
                     m->gamma_name[j], gamma_sigma[j]);
  forget_sigma(m);
  if (beta_sigma) memcpy(m->beta_sigma, beta_sigma, sizeof(double) * (size_t)m->beta_count);
  if (gamma_sigma) memcpy(m->gamma_sigma, gamma_sigma, sizeof(double) * (size_t)m->gamma_count);
  return WB_OK;
}

int wb_model_group_count(const wb_model *m) { return m->group_count; }

const char *wb_model_group_name(const wb_model *m, int g) {
  if (g < 0 || g >= m->group_count) return NULL;
  return m->groups[g].name;
}

wb_reynolds_factor wb_model_group_factor(const wb_model *m, int g) {
  if (g < 0 || g >= m->group_count) return WB_REYNOLDS_EXP;
  return m->groups[g].factor == QSM_FACTOR_EXP ? WB_REYNOLDS_EXP : WB_REYNOLDS_LINEAR;
}

double wb_model_reynolds_factor(const wb_model *m, int g, double re,
                                double dfactor[2]) {
  if (g < 0 || g >= m->group_count) {
    if (dfactor) dfactor[0] = dfactor[1] = 0.0;
    return 1.0;
  }
  return qsm_factor_eval(m->groups[g].factor, m->gamma[2 * g], m->gamma[2 * g + 1],
                         re, dfactor);
}

/* ---- provenance ------------------------------------------------------------------ */

/* Keys allowed in [coefficients] besides `model` (README "Coefficient file"). */
static const char *const provenance_keys[] = {
    "source", "data", "fitted", "date", "lambda", "cost", "rmse", "nrmse",
    "method", "insect", "wing", "note", "prior", "frozen", "weights", "target", NULL};

int wb_model_provenance_count(const wb_model *m) { return m->provenance_count; }

const char *wb_model_provenance_key(const wb_model *m, int i) {
  if (i < 0 || i >= m->provenance_count) return NULL;
  return m->prov_key[i];
}

const char *wb_model_provenance(const wb_model *m, const char *key) {
  if (!key) return NULL;
  for (int i = 0; i < m->provenance_count; i++)
    if (strcmp(m->prov_key[i], key) == 0) return m->prov_value[i];
  return NULL;
}

/* The longest value of `key` that a coefficient file gives back: its line
 * "key = value" with the newline within the INI reader's line limit. */
static size_t provenance_value_max(const char *key) {
  return (size_t)WB_INI_LINE_MAX - strlen(key) - strlen(" = \n");
}

/* The provenance lines together leave 64 KiB of a coefficient file
 * (WB_INI_FILE_MAX_BYTES) to the rest: a header and at most QSM_MAX_BETA +
 * QSM_MAX_GAMMA values and as many standard errors, each line under 80
 * characters (under 16 kB in all). */
#define PROVENANCE_BYTES_MAX (WB_INI_FILE_MAX_BYTES - ((size_t)64 << 10))

static size_t provenance_line_bytes(const char *key, size_t value_len) {
  return strlen(key) + strlen(" = \n") + value_len;
}

/* Whether an INI reader gives the value back unchanged: it strips white
 * space at both ends and cuts a comment, ';' after white space. */
static int reads_back_as_ini_value(const char *v) {
  size_t n = strlen(v);
  if (n && (isspace((unsigned char)v[0]) || isspace((unsigned char)v[n - 1]))) return 0;
  for (size_t i = 1; i < n; i++)
    if (v[i] == ';' && isspace((unsigned char)v[i - 1])) return 0;
  return 1;
}

wb_status wb_model_set_provenance(wb_model *m, const char *key,
                                  const char *value, wb_context *ctx) {
  if (!m || !key) return wb_fail(ctx, WB_ERR_NULL, "wb_model_set_provenance: NULL argument");
  int known = 0;
  for (int i = 0; provenance_keys[i]; i++)
    if (strcmp(provenance_keys[i], key) == 0) known = 1;
  if (!known) return wb_fail(ctx, WB_ERR_UNKNOWN_KEY, "unknown provenance key '%s'", key);
  int i = 0;
  while (i < m->provenance_count && strcmp(m->prov_key[i], key) != 0) i++;
  if (!value) { /* remove */
    if (i < m->provenance_count) {
      free(m->prov_value[i]);
      for (int k = i + 1; k < m->provenance_count; k++) {
        memcpy(m->prov_key[k - 1], m->prov_key[k], QSM_PROV_KEY_LEN);
        m->prov_value[k - 1] = m->prov_value[k];
      }
      m->provenance_count--;
      m->prov_value[m->provenance_count] = NULL;
    }
    return WB_OK;
  }
  const size_t n = strlen(value), max = provenance_value_max(key);
  if (n > max)
    return wb_fail(ctx, WB_ERR_SIZE,
                   "provenance '%s': a value of %zu characters, longer than the %zu a "
                   "coefficient file line holds",
                   key, n, max);
  size_t bytes = provenance_line_bytes(key, n);
  for (int k = 0; k < m->provenance_count; k++)
    if (k != i) bytes += provenance_line_bytes(m->prov_key[k], strlen(m->prov_value[k]));
  if (bytes > PROVENANCE_BYTES_MAX)
    return wb_fail(ctx, WB_ERR_SIZE,
                   "provenance '%s': with this value of %zu characters the provenance "
                   "lines take %zu bytes, more than the %zu a coefficient file has for them",
                   key, n, bytes, PROVENANCE_BYTES_MAX);
  if (memchr(value, '\n', n) || memchr(value, '\r', n))
    return wb_fail(ctx, WB_ERR_DOMAIN, "provenance '%s': a value of more than one line", key);
  if (!reads_back_as_ini_value(value))
    return wb_fail(ctx, WB_ERR_DOMAIN,
                   "provenance '%s': a value with white space at an end or a ';' after "
                   "white space (a comment) would not read back",
                   key);
  if (i == QSM_MAX_PROVENANCE) return wb_fail(ctx, WB_ERR_SIZE, "too many provenance entries");
  /* the new value first (value may be the old one): out of memory leaves
   * the model unchanged */
  char *copy = dup_string(value);
  if (!copy) return wb_fail(ctx, WB_ERR_NOMEM, "provenance '%s': out of memory", key);
  if (i == m->provenance_count) {
    m->provenance_count++;
    snprintf(m->prov_key[i], QSM_PROV_KEY_LEN, "%s", key);
    m->prov_value[i] = NULL;
  }
  free(m->prov_value[i]);
  m->prov_value[i] = copy;
  return WB_OK;
}

/* ---- files ---------------------------------------------------------------------- */

static wb_status parse_switch(const wb_ini *ini, const wb_ini_entry *e, int *on,
                              wb_context *ctx) {
  const char *v = e->value;
  if (strcmp(v, "on") == 0 || strcmp(v, "1") == 0) {
    *on = 1;
    return WB_OK;
  }
  if (strcmp(v, "off") == 0 || strcmp(v, "0") == 0) {
    *on = 0;
    return WB_OK;
  }
  return wb_ini_fail_entry(ini, e, WB_ERR_PARSE, "expected on, off, 1 or 0", ctx);
}

/* The [extra_terms] section (qsm.h "Extra terms"): one term e<id> with one
 * β e<id> per candidate, after the kind's own terms. Names are looked up in
 * the library without equivalence rules and with the lagged candidates,
 * which holds every rule set's candidates. */
static wb_status read_extra_terms(wb_ini *ini, wb_model *m, wb_context *ctx) {
  if (!wb_ini_has_section(ini, "extra_terms")) return WB_OK;
  wb_candidates *c = wb_candidates_create(WB_CAND_LAGGED, ctx);
  if (!c) return wb_context_status(ctx) != WB_OK ? wb_context_status(ctx) : WB_ERR_NOMEM;
  int cand[QSM_MAX_EXTRA], n = 0;
  wb_status st = wb_extra_terms_parse(ini, c, QSM_MAX_EXTRA, cand, &n, m->extra_point, ctx);
  for (int k = 0; st == WB_OK && k < n; k++) {
    qsm_extra *x = &m->extra[k];
    const int t = m->term_count, j = m->beta_count;
    x->id = wb_candidates_id(c, cand[k]);
    x->order = wb_candidates_factors(c, cand[k], x->f);
    snprintf(x->function, sizeof x->function, "%s", wb_candidates_name(c, cand[k]));
    qsm_term_desc *d = &m->terms[t];
    *d = (qsm_term_desc){"", -1, QSM_COEF_LINEAR, QSM_MECH_EXTRA, 0, QSM_PART_ALL, 0};
    snprintf(d->name, sizeof d->name, "e%ld", x->id);
    memcpy(m->beta_name[j], d->name, sizeof d->name);
    m->enabled[t] = 1;
    m->term_beta[t] = j;
    m->term_nbeta[t] = 1;
    m->beta_term[j] = t;
    m->term_count++;
    m->beta_count++;
    m->extra_count++;
  }
  wb_candidates_destroy(c);
  return st;
}

static wb_status read_kind(wb_ini *ini, const char *section, const char *key,
                           wb_model_kind *kind, const wb_ini_entry **entry,
                           wb_context *ctx) {
  const char *s = NULL;
  wb_status st = wb_ini_string(ini, section, key, 1, &s, ctx);
  if (st != WB_OK) return st;
  const wb_ini_entry *e = wb_ini_find(ini, section, key);
  if (entry) *entry = e;
  if (wb_model_kind_from_name(s, kind) != WB_OK)
    return wb_ini_fail_entry(ini, e, WB_ERR_PARSE,
                             "expected conventional or data_driven", ctx);
  return WB_OK;
}

/* An optional [model] key with two values: *on = 0 for `off` (the
 * default, the paper's), 1 for `on`. */
static wb_status read_choice(wb_ini *ini, const char *key, const char *off, const char *on,
                             int *flag, wb_context *ctx) {
  const char *v = NULL;
  wb_status st = wb_ini_string(ini, "model", key, 0, &v, ctx);
  if (st != WB_OK || !v) return st;
  if (strcmp(v, off) == 0 || strcmp(v, on) == 0) {
    *flag = strcmp(v, on) == 0;
    return WB_OK;
  }
  char msg[96];
  snprintf(msg, sizeof msg, "expected %s or %s", off, on);
  return wb_ini_fail_entry(ini, wb_ini_find(ini, "model", key), WB_ERR_PARSE, msg, ctx);
}

/* The [law] section of a coefficient file (qsm.h "Lift and drag laws"):
 * form (required in the section) and every key of that form (finite
 * numbers, wb_ini_double); keys of another form are left unused, so the
 * file's check names them. No section: the paper's forms. */
static wb_status read_law(wb_ini *ini, qsm_law *law, wb_context *ctx) {
  *law = (qsm_law){QSM_LAW_PAPER, {0}};
  if (!wb_ini_has_section(ini, "law")) return WB_OK;
  const char *v = NULL;
  wb_status st = wb_ini_require(ini, "law", "form", 0, ctx);
  if (st == WB_OK) st = wb_ini_string(ini, "law", "form", 1, &v, ctx);
  if (st != WB_OK) return st;
  int form = -1;
  for (int f = 0; f < QSM_LAW_FORM_COUNT; f++)
    if (strcmp(v, qsm_law_form_name((qsm_law_form)f)) == 0) form = f;
  if (form < 0)
    return wb_ini_fail_entry(ini, wb_ini_find(ini, "law", "form"), WB_ERR_PARSE,
                             "expected paper, harmonic or berman_wang", ctx);
  law->form = (qsm_law_form)form;
  const char *const *keys = qsm_law_keys(law->form);
  for (int k = 0; keys[k]; k++) {
    if ((st = wb_ini_require(ini, "law", keys[k], 0, ctx)) != WB_OK ||
        (st = wb_ini_double(ini, "law", keys[k], 1, &law->p[k], ctx)) != WB_OK)
      return st;
  }
  return WB_OK;
}

wb_status wb_model_read(const char *path, wb_model **model, wb_context *ctx) {
  if (!path || !model) return wb_fail(ctx, WB_ERR_NULL, "wb_model_read: NULL argument");
  *model = NULL;
  wb_ini *ini = NULL;
  wb_status st = wb_ini_open(path, &ini, ctx);
  if (st != WB_OK) return st;
  static const char *const sections[] = {"model", "terms", "extra_terms", NULL};
  wb_model *m = NULL;
  wb_model_kind kind;
  if ((st = wb_ini_check_sections(ini, sections, ctx)) != WB_OK) goto done;
  if ((st = read_kind(ini, "model", "kind", &kind, NULL, ctx)) != WB_OK) goto done;
  if (!(m = wb_model_create(kind, ctx))) {
    st = WB_ERR_NOMEM;
    goto done;
  }
  const char *name = NULL;
  if ((st = wb_ini_string(ini, "model", "name", 0, &name, ctx)) != WB_OK) goto done;
  if (name && strlen(name) >= sizeof m->name) {
    char msg[64];
    snprintf(msg, sizeof msg, "longer than %d characters", (int)sizeof m->name - 1);
    st = wb_ini_fail_entry(ini, wb_ini_find(ini, "model", "name"), WB_ERR_DOMAIN, msg, ctx);
    goto done;
  }
  if (name) snprintf(m->name, sizeof m->name, "%s", name);
  /* qsm.h "Lift and drag laws", "Centre of pressure" */
  if ((st = read_choice(ini, "force", "normal", "lift_drag", &m->inplane, ctx)) != WB_OK ||
      (st = read_choice(ini, "centre_of_pressure", "area", "dickinson", &m->cop, ctx)) != WB_OK ||
      (st = read_choice(ini, "added_mass", "app_b", "potential_flow", &m->am_pf, ctx)) != WB_OK)
    goto done;
  wb_model_set_potential_am(m, m->am_pf);
  if ((st = read_extra_terms(ini, m, ctx)) != WB_OK) goto done;
  for (int i = 0; i < ini->count; i++) {
    wb_ini_entry *e = &ini->entries[i];
    if (strcmp(e->section, "terms") != 0) continue;
    e->used = 1;
    int t = wb_model_term_index(m, e->key);
    if (t < 0) {
      char msg[96];
      snprintf(msg, sizeof msg, "unknown term of the %s model",
               wb_model_kind_name(kind));
      st = wb_ini_fail_entry(ini, e, WB_ERR_UNKNOWN_KEY, msg, ctx);
      goto done;
    }
    int on = 1;
    if ((st = parse_switch(ini, e, &on, ctx)) != WB_OK) goto done;
    m->enabled[t] = on;
  }
  st = wb_ini_check_all_used(ini, ctx);
done:
  wb_ini_free(ini);
  if (st != WB_OK) {
    wb_model_destroy(m);
    return st;
  }
  *model = m;
  return WB_OK;
}

/* Reads name = value pairs of one section into values[] by name; a
 * standard-error section (sigma) takes values >= 0 only. */
static wb_status read_values(wb_ini *ini, const char *section, const wb_model *m,
                             int is_beta, int sigma, double *values, wb_context *ctx) {
  for (int i = 0; i < ini->count; i++) {
    wb_ini_entry *e = &ini->entries[i];
    if (strcmp(e->section, section) != 0) continue;
    int j = is_beta ? wb_model_beta_index(m, e->key) : wb_model_gamma_index(m, e->key);
    if (j < 0) {
      char msg[96];
      snprintf(msg, sizeof msg, "unknown %s coefficient of the %s model",
               is_beta ? "linear" : "nonlinear", wb_model_kind_name(m->kind));
      e->used = 1;
      return wb_ini_fail_entry(ini, e, WB_ERR_UNKNOWN_KEY, msg, ctx);
    }
    wb_status st = wb_ini_double(ini, section, e->key, 1, &values[j], ctx);
    if (st != WB_OK) return st;
    if (sigma && !(values[j] >= 0.0))
      return wb_ini_fail_entry(ini, e, WB_ERR_DOMAIN, "a standard error must be >= 0", ctx);
  }
  return WB_OK;
}

wb_status wb_model_read_coefficients(wb_model *m, const char *path,
                                     wb_context *ctx) {
  if (!m || !path)
    return wb_fail(ctx, WB_ERR_NULL, "wb_model_read_coefficients: NULL argument");
  wb_ini *ini = NULL;
  wb_status st = wb_ini_open(path, &ini, ctx);
  if (st != WB_OK) return st;
  static const char *const sections[] = {"coefficients", "beta",        "gamma", "beta_sigma",
                                          "gamma_sigma",  "law", NULL};
  /* read into a copy, which replaces m only when the whole file is read:
   * its plain data now, its provenance its own from the file (m's strings
   * stay m's until then) */
  wb_model tmp = *m;
  memset(tmp.prov_value, 0, sizeof tmp.prov_value);
  tmp.provenance_count = 0;
  const wb_ini_entry *kind_entry = NULL;
  wb_model_kind kind;
  if ((st = wb_ini_check_sections(ini, sections, ctx)) != WB_OK) goto done;
  if ((st = read_kind(ini, "coefficients", "model", &kind, &kind_entry, ctx)) != WB_OK)
    goto done;
  if (kind != m->kind) {
    char msg[128];
    snprintf(msg, sizeof msg, "coefficients of the %s model cannot be used by the %s model",
             wb_model_kind_name(kind), wb_model_kind_name(m->kind));
    st = wb_ini_fail_entry(ini, kind_entry, WB_ERR_DOMAIN, msg, ctx);
    goto done;
  }
  /* Coefficients not in the file are zero. */
  memset(tmp.beta, 0, sizeof tmp.beta);
  memset(tmp.gamma, 0, sizeof tmp.gamma);
  forget_sigma(&tmp);
  for (int i = 0; provenance_keys[i]; i++) {
    const char *v = NULL;
    if ((st = wb_ini_string(ini, "coefficients", provenance_keys[i], 0, &v, ctx)) != WB_OK)
      goto done;
    if (v && (st = wb_model_set_provenance(&tmp, provenance_keys[i], v, NULL)) != WB_OK) {
      /* a value continued on indented lines can be longer than one line */
      char msg[96];
      if (st == WB_ERR_SIZE)
        snprintf(msg, sizeof msg,
                 "value longer than one line (%zu characters) or all provenance (%zu bytes)",
                 provenance_value_max(provenance_keys[i]), PROVENANCE_BYTES_MAX);
      else
        snprintf(msg, sizeof msg, "%s", st == WB_ERR_NOMEM ? "out of memory"
                                                           : "value that would not read back");
      st = wb_ini_fail_entry(ini, wb_ini_find(ini, "coefficients", provenance_keys[i]), st,
                             msg, ctx);
      goto done;
    }
  }
  if ((st = read_law(ini, &tmp.law, ctx)) != WB_OK) goto done;
  if ((st = read_values(ini, "beta", &tmp, 1, 0, tmp.beta, ctx)) != WB_OK) goto done;
  if ((st = read_values(ini, "gamma", &tmp, 0, 0, tmp.gamma, ctx)) != WB_OK) goto done;
  if ((st = read_values(ini, "beta_sigma", &tmp, 1, 1, tmp.beta_sigma, ctx)) != WB_OK) goto done;
  if ((st = read_values(ini, "gamma_sigma", &tmp, 0, 1, tmp.gamma_sigma, ctx)) != WB_OK)
    goto done;
  if ((st = wb_ini_check_all_used(ini, ctx)) != WB_OK) goto done;
  free_provenance(m);
  *m = tmp; /* m takes over tmp's provenance strings */
done:
  if (st != WB_OK) free_provenance(&tmp);
  wb_ini_free(ini);
  return st;
}

/* A standard-error section with the known values (none: no section). */
static void write_sigma(FILE *f, const char *section, int n, const char (*name)[QSM_NAME_LEN],
                        const double *sigma) {
  int known = 0;
  for (int j = 0; j < n; j++) known += !isnan(sigma[j]);
  if (!known) return;
  fprintf(f, "\n[%s]\n", section);
  for (int j = 0; j < n; j++)
    if (!isnan(sigma[j])) fprintf(f, "%s = %.6g\n", name[j], sigma[j]);
}

wb_status wb_model_write_coefficients(const wb_model *m, const char *path,
                                      wb_context *ctx) {
  if (!m || !path)
    return wb_fail(ctx, WB_ERR_NULL, "wb_model_write_coefficients: NULL argument");
  wb_output *out = wb_output_open(path, ctx);
  if (!out) return wb_context_status(ctx) != WB_OK ? wb_context_status(ctx) : WB_ERR_IO;
  FILE *f = wb_output_stream(out);
  fprintf(f, "# wingbeat QSM coefficients (%s model)\n[coefficients]\nmodel = %s\n",
          wb_model_kind_name(m->kind), wb_model_kind_name(m->kind));
  for (int i = 0; i < m->provenance_count; i++)
    fprintf(f, "%s = %s\n", m->prov_key[i], m->prov_value[i]);
  if (m->law.form != QSM_LAW_PAPER) {
    const char *const *keys = qsm_law_keys(m->law.form);
    fprintf(f, "\n[law]\nform = %s\n", qsm_law_form_name(m->law.form));
    for (int k = 0; keys[k]; k++) fprintf(f, "%s = %.17g\n", keys[k], m->law.p[k]);
  }
  fprintf(f, "\n[beta]\n");
  for (int j = 0; j < m->beta_count; j++)
    fprintf(f, "%s = %.17g\n", m->beta_name[j], m->beta[j]);
  fprintf(f, "\n[gamma]\n");
  for (int j = 0; j < m->gamma_count; j++)
    fprintf(f, "%s = %.17g\n", m->gamma_name[j], m->gamma[j]);
  write_sigma(f, "beta_sigma", m->beta_count, m->beta_name, m->beta_sigma);
  write_sigma(f, "gamma_sigma", m->gamma_count, m->gamma_name, m->gamma_sigma);
  return wb_output_commit(out, ctx);
}
