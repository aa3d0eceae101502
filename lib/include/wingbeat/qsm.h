/* wingbeat/qsm.h -- the quasi-steady model: terms, coefficients, evaluation.
 *
 * A model is a list of named terms (paper App. B, Eq. conventional_QSM, and
 * App. D, Eq. new_QSM). Each term is
 *     morphology constant × kinematic function × C(α; β) × Reynolds factor,
 * and F_z (the force normal to the wing, along z_w) is
 *     F_z = β0 + Σ_groups f_Re,g(γ_g) Σ_{terms in g} Σ_j β_j φ_j(t),
 * i.e. linear in β for fixed γ: each term contributes one feature φ_j per
 * linear coefficient. Reynolds factors (App. B): exp(γ1 Re^γ2) for lift, drag,
 * rotational terms; 1 + γ1 Re^γ2 for added mass; Re, Re_x or Re_y per group,
 * evaluated at the group's representative point. With γ = 0 every factor is 1.
 *
 * Coefficient functions (App. B), applied with odd symmetry so that a flat
 * plate's force flips with the wing-normal velocity (DESIGN):
 *     C_L(α; β1, β2) = sgn(α) [β1 |α|(|α| − π/2) + β2 α²(|α| − π/2)]
 *     C_D(α; β)      = β sin²α   (the term multiplies it by sin α: odd)
 *
 * Dynamic pressure: the paper's App. B writes F_tc ≈ ½ρ v_xz²(p̂) C_L(α(p̂))
 * cos α(p̂) S_w. The velocity part is a quadratic form in v_b and ω_w whose
 * area integral is exact with the integrals S_* of App. D:
 *     ∬ v_xz² dA = v_b,xz² S_w + 2[(v_bz ω_x − v_bx ω_z) S_y − v_bz ω_y S_x]
 *                + ω_xz² S_yy + ω_y² S_xx − 2 ω_x ω_y S_xy
 * (the bd, cp and fl parts of App. D). wingbeat uses this exact integral in
 * both models and the representative point only for the angle of attack and
 * the other one-point quantities; so the data-driven model with its spanwise
 * terms off and equal bd = cp = fl coefficients is the conventional model.
 * The same holds for rotational circulation (∫ c² v_x dy = v_bx S_c − ω_z S_cy)
 * and translational added mass (∫ c² a_z dy = a_bz S_c + (ψ_x + ω_y ω_z) S_cy).
 *
 * Term names follow the paper. Conventional: b0, tc, tc_Wg, td, td_Wg, rc,
 * rd, am. Data-driven: b0, tc_ch_bd, tc_ch_cp, tc_ch_fl, tc_ch_Wg, td_ch_bd,
 * td_ch_cp, td_ch_fl, td_ch_Wg, rc_ch_bd, rc_ch_fl, rc_ch_Wg, rd_ch, am,
 * tc_sp_bd, tc_sp_cp, tc_sp_fl, tc_sp_Wg, td_sp_bd, td_sp_cp, td_sp_fl,
 * td_sp_Wg, rc_sp_bd, rc_sp_fl, rc_sp_Wg, rd_sp.
 * Linear coefficient names: "b0"; a C_L term T has "T1", "T2"; every other
 * term T has "T", except am: "am_trans", "am_rot". Reynolds groups (γ names
 * "G1", "G2"): conventional tc, td, rc, rd, am; data-driven tc_ch, td_ch,
 * rc_ch, rd_ch, am, tc_sp, td_sp, rc_sp, rd_sp (Eq. new_QSM).
 *
 * Decisions where the paper is open (DESIGN): C_L's argument α in App. D is
 * α_x for chordwise and α_y for spanwise terms, at the mechanism's
 * representative point; the spanwise Wagner terms use cos α_y and sin α_y
 * (the paper prints cos α_x in f_tc,sp,Wg, which breaks the chordwise/spanwise
 * symmetry of every other spanwise term).
 *
 * Wagner terms (App. D "Formulation of the Wagner effect") use the state at
 * t_eq = t − T/8, T = 1/f. For parametric kinematics the state at t_eq is
 * evaluated exactly (on a uniform grid whose step count is a multiple of 8
 * that is an index shift into the same table, used only when every body
 * signal is constant; otherwise the pose at t − T/8 is evaluated).
 * The Wagner terms take v, α, a at the Wagner point p̂_wg (p̂_wg,sp), their
 * length scales are c_m (chordwise) and R = wing length (spanwise), as in
 * App. D.
 *
 * Reynolds factors: Re^γ2 is taken as 0 when Re ≤ 0 (the limit for γ2 > 0;
 * all velocity features vanish there), and so is its γ2 derivative
 * Re^γ2 ln Re. rc, rd and am have no point of their own and take Re at the
 * translational-lift point p̂_tc (p̂_tc,sp for the spanwise groups).
 *
 * Moments and centres of pressure. The hinge moment (wing frame, about the
 * pivot) is M = (∬ y dF, −∬ x dF, 0) with each mechanism's own pressure
 * distribution: tc and td (and their bd/cp/fl parts) carry the pointwise
 * dynamic pressure ½ρ v²(p) times the one-point coefficient, whose first
 * moments are exact (third-order area moments ∬x³, ∬x²y, ∬xy², ∬y³ computed
 * once at creation); rc, rc_Wg and am are chordwise strips whose force is
 * spread uniformly over the chord (centre of pressure at mid-chord x_m(y)),
 * the spanwise rc terms spanwise strips at mid-span y_m(x); rd and rd_sp
 * carry their integrands x|x|, y|y|; the tc/td Wagner terms and b0 act at the
 * area centroid (uniform pressure). The power is the rate of work done on
 * the air, P = −(F·v_b + M·ω_w) with F = (0, 0, F_z) in the wing frame.
 *
 * Blade-element mode (WB_QSM_BLADE_ELEMENT) integrates every mechanism's
 * area density with local v(p), α(p), a(p) over 40 span × 8 chord Gauss
 * points (wb_wing_quadrature): tc ½ρ v_xz(p)² C_L(α_x(p)) cos α_x(p) (split
 * pointwise into bd/cp/fl for the data-driven model), td likewise with
 * β sin³α_x(p), Wagner with local v, α at t and t_eq and sqrt(c_m|a_x(p)|),
 * rc −ρβ v_x(p) ω_y c(y), rd ½ρβ ω_y|ω_y| x|x|, am π/4 ρ c(y)(−β a_z(0,y)
 * + β_rot ψ_y x_m(y)), and the spanwise analogues (v_y(p), α_y(p),
 * sqrt(R|a_y(p)|), s(x)). Moments and power come from the same densities.
 * Its Reynolds factors are the representative mode's (one per group, at the
 * group's point), so F_z keeps the form above and the features and Jacobian
 * below hold in both modes. Quadrature accuracy: tc, td, rc, am to ~1e-7;
 * rd's x|x| has a kink inside the chord (~1e-3); s(x) is scaled so that the
 * points integrate S_s exactly. b0 is the same in both modes.
 *
 * Extra terms. A model file's [extra_terms] section (discover.h, written by
 * `wingbeat discover --export`) appends one term per discovered candidate
 * function g_k (a product of element functions of the wing state at the
 * section's point p, wing frame): term and linear coefficient are both
 * named "e<id>" after the candidate's stable id (wb_model_term_function
 * gives its function name), and the term adds
 *     F_z += β_k g_k(ω_w, ψ_w, v_b, a_b; p)
 * with no Reynolds factor (group −1, like b0): App. D's "coefficient ×
 * kinematic function". The force acts along z_w at p, so its hinge moment
 * is (p_y, −p_x, 0) β_k g_k and it enters the power and the force vector
 * like every other term; ∂F_z/∂β_k = g_k (the feature), and the
 * kinematic-parameter derivatives follow from g_k's analytic state
 * gradient (wb_candidates_value) through the chain rule. In the
 * blade-element mode an extra term is the same one-point term at p (it is
 * a fitted correction, not an area density). Extra terms can be switched
 * off in [terms] like the others and set in [beta] of a coefficient file.
 *
 * Lift and drag laws. The paper's translational terms give a force normal
 * to the wing only, F_z = ½ρv²S (C_L cos α + C_D sin α): a steadily
 * translating plate then has L/D = cot α whatever the coefficients. The
 * model option `force = lift_drag` ([model] of a model file; default
 * `normal`, the paper's) gives the chordwise translational terms (tc, td
 * and their bd, cp, fl parts; not the Wagner or spanwise terms) their force
 * in the lift and drag directions: the normal part as before plus an
 * in-plane part along x_w,
 *     F_x = −s ½ρ ∬v²dA (C_D cos α − C_L sin α),  s = sign(v_x) (+1 at 0),
 * i.e. lift along e_L = (s sin α, 0, cos α) and drag along the air's
 * direction e_D = (−s cos α, 0, sin α), α and s at the term's point
 * (representative mode) or at every element (blade-element mode). It acts
 * in the wing plane with the normal part's pressure distribution, so its
 * hinge moment is M_z = −∬ y dF_x; F_global, M_hinge (z now nonzero), the
 * power −(F·v_b + M·ω) and every derivative use the full vector, while Fz
 * and the per-term parts stay the normal force. The coefficient laws:
 * without a [law] section in the coefficient file, App. B's C_L polynomial
 * and C_D = β sin²α; with one, C_L = β_tc1 C_L,law(α) and C_D = β_td
 * C_D,law(α) (β_tc2 has no feature), odd and even in α as above (α = ±0
 * counts as positive: a law with C_L(0) ≠ 0 jumps where v_z changes sign,
 * and with C_L(90°) ≠ 0 its in-plane part jumps where v_x does). Forms:
 *     [law] form = harmonic: cl_offset, cl_amplitude, cl_frequency,
 *           cl_phase_deg, cd_offset, cd_amplitude, cd_frequency, cd_phase_deg
 *           C_L = cl_offset + cl_amplitude sin(cl_frequency α − cl_phase),
 *           C_D = cd_offset − cd_amplitude cos(cd_frequency α − cd_phase)
 *     [law] form = berman_wang: ct, cd_0, cd_90
 *           C_L = ct sin 2α, C_D = cd_0 cos²α + cd_90 sin²α
 * The Wagner terms keep App. B's forms under any law.
 *
 * Centre of pressure. By default tc and td carry the pointwise dynamic
 * pressure (above, "Moments and centres of pressure"). The model option
 * `centre_of_pressure = dickinson` ([model]; default `area`) puts each
 * chordwise strip's force of the chordwise tc and td terms (normal part) at
 * x_LE(y) + x̂_cp(α) c(y), with Dickinson et al. 1999's fit
 *     x̂_cp(α) = 0.82 |α| / π + 0.05   (fraction of the chord from the
 *                                      leading edge: 0.05 at 0, 0.46 at 90°),
 * α at the term's point (representative mode: M_y = −½ρ C ∬ (x_LE +
 * x̂_cp c) q dA of the term's dynamic pressure q, with the exact area
 * integrals ∬ x_LE x^p y^q dA, ∬ c x^p y^q dA computed at creation) or at
 * every element (blade-element mode). F_z, M_x and the in-plane part's M_z
 * are unchanged; M_y, the power and their derivatives use it (∂x̂_cp/∂α
 * one-sided, +0.82/π, at α = 0).
 *
 * Added mass. App. B's am term (Eq. convQSM_simple_am) is the normal force
 * −π/4 ρ ∫c² (β_trans a_z(0, y) − β_rot ψ_y x_m) dy. Over a periodic
 * wingbeat its mean is not zero, while a rigid plate's added-mass force in
 * potential flow, the time derivative of a periodic impulse, has zero mean.
 * The model option `added_mass = potential_flow` ([model]; default `app_b`,
 * the paper's) takes each chordwise strip's impulse I = π/4 ρ c² u z_w with
 * u = β_trans (v_bz + ω_x y) − β_rot ω_y x_m (the normal velocity at
 * mid-chord, its pivot-line and pitching parts weighted by App. B's two
 * coefficients; App. B's constant π/4 ρ c² is the same), and the force
 * −dI/dt in the inertial frame, in wing components −(İ + ω × I):
 *     dF_z = −π/4 ρ c² (β_trans (a_bz + ω_y v_bx − ω_x v_by + ψ_x y)
 *                        − β_rot ψ_y x_m) dy        (App. B: ω_y ω_z y
 *                                                     in place of ω_y v_bx − ω_x v_by),
 *     dF_x = −π/4 ρ c² u ω_y dy,   dF_y = π/4 ρ c² u ω_x dy   (the in-plane part),
 * at (x_m, y), with each strip's Munk moment −V × I (Kirchhoff's equations
 * about the mid-chord, V the strip's velocity there): dM_x = −π/4 ρ c² u
 * V_y, dM_y = π/4 ρ c² u V_x. The mean global force is then zero over any
 * periodic wingbeat, and with β_trans = β_rot the mean power (the rate of
 * the fluid's kinetic energy ½ π/4 ρ ∫c² u²) too, provided the Reynolds
 * factor f_Re,am is constant (γ_am1 = 0; it multiplies the whole force).
 * With ω = 0 the two forms agree but for the Munk moment. The rotational
 * added inertia π/128 ρ c⁴ ω_y of a strip is left out, as in App. B. Both
 * modes (the chord moments S_c … S_xmxmc exact in the representative mode,
 * as blade-element sums in the blade-element mode); F_global (with the
 * spanwise part R e_y F_y), M_hinge (z: x_m dF_y − y dF_x), the power, the
 * kinematic derivatives and the coefficient Jacobians use the full vector;
 * Fz and the am term's part stay the normal force.
 *
 * Spanwise rotational drag keeps the paper's sign, f_rd,sp = +½ρ β ω_x|ω_x|
 * S_y|y|; a resisting (physical) drag has β_rd_sp < 0, because a rotation
 * ω_x moves the wing along +z at y > 0 while ω_y moves it along −z at x > 0.
 */
#ifndef WINGBEAT_QSM_H
#define WINGBEAT_QSM_H

#include "wingbeat/export.h"

#include <stdio.h>

#include "wingbeat/frames.h"
#include "wingbeat/kinematics.h"
#include "wingbeat/morphology.h"
#include "wingbeat/record.h"
#include "wingbeat/status.h"
#include "wingbeat/wing_state_table.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum wb_model_kind {
  WB_MODEL_CONVENTIONAL = 0, /* App. B */
  WB_MODEL_DATA_DRIVEN = 1   /* App. D */
} wb_model_kind;

/* ---- model: terms and coefficients ------------------------------------ */

typedef struct wb_model wb_model;

/* All terms on, all coefficients zero. */
WB_EXPORT wb_model *wb_model_create(wb_model_kind kind, wb_context *ctx);
/* A deep copy (its own provenance strings); NULL when out of memory. */
WB_EXPORT wb_model *wb_model_copy(const wb_model *m);
WB_EXPORT void wb_model_destroy(wb_model *m);
WB_EXPORT wb_model_kind wb_model_kind_of(const wb_model *m);
WB_EXPORT const char *wb_model_kind_name(wb_model_kind kind); /* "conventional", "data_driven" */

WB_EXPORT int wb_model_term_count(const wb_model *m);
WB_EXPORT const char *wb_model_term_name(const wb_model *m, int term);
WB_EXPORT int wb_model_term_index(const wb_model *m, const char *name); /* -1 if none */
WB_EXPORT int wb_model_term_enabled(const wb_model *m, int term);
WB_EXPORT wb_status wb_model_set_term_enabled(wb_model *m, int term, int enabled,
                                              wb_context *ctx) WB_MUST_CHECK;

/* The kind of aerodynamic mechanism a term is, for reports that sum the
 * terms by mechanism: the constant b0; translational (tc, td and their bd,
 * cp, fl parts, chordwise and spanwise); Wagner (the _Wg terms of tc, td
 * and rc); rotational (rc, rd and their parts); added mass (am); extra (a
 * model file's extra terms and terms of one's own). WB_TERM_CLASS_COUNT
 * for a bad index. */
typedef enum wb_term_class {
  WB_TERM_CONSTANT = 0,
  WB_TERM_TRANSLATIONAL,
  WB_TERM_WAGNER,
  WB_TERM_ROTATIONAL,
  WB_TERM_ADDED_MASS,
  WB_TERM_EXTRA,
  WB_TERM_CLASS_COUNT
} wb_term_class;
WB_EXPORT wb_term_class wb_model_term_class(const wb_model *m, int term);
/* "constant", "translational", "wagner", "rotational", "added_mass",
 * "extra"; NULL for a bad class. */
WB_EXPORT const char *wb_term_class_name(wb_term_class c);

/* Extra terms (qsm.h top, "Extra terms"): their count (they are the last
 * terms), the candidate function of a term ("omega_w,x*v_w,y"; NULL for
 * the kind's own terms) and the point where they are evaluated. */
WB_EXPORT int wb_model_extra_count(const wb_model *m);
WB_EXPORT const char *wb_model_term_function(const wb_model *m, int term);
WB_EXPORT const double *wb_model_extra_point(const wb_model *m);

/* Linear coefficients β (all terms, enabled or not), nonlinear γ. */
WB_EXPORT int wb_model_beta_count(const wb_model *m);
WB_EXPORT int wb_model_gamma_count(const wb_model *m);
WB_EXPORT const char *wb_model_beta_name(const wb_model *m, int j);
WB_EXPORT const char *wb_model_gamma_name(const wb_model *m, int j);
WB_EXPORT int wb_model_beta_index(const wb_model *m, const char *name);
WB_EXPORT int wb_model_gamma_index(const wb_model *m, const char *name);
/* Term owning β_j. */
WB_EXPORT int wb_model_beta_term(const wb_model *m, int j);
WB_EXPORT const double *wb_model_beta(const wb_model *m);
WB_EXPORT const double *wb_model_gamma(const wb_model *m);
WB_EXPORT wb_status wb_model_set_beta(wb_model *m, const double *beta,
                                      wb_context *ctx) WB_MUST_CHECK;
WB_EXPORT wb_status wb_model_set_gamma(wb_model *m, const double *gamma,
                                       wb_context *ctx) WB_MUST_CHECK;

/* Lift and drag laws (qsm.h top, "Lift and drag laws"): whether the
 * translational terms give their force in the lift and drag directions
 * (model file [model] force = lift_drag; 0: normal to the wing, the
 * paper's), and the law of their C_L and C_D ("paper", "harmonic",
 * "berman_wang": a coefficient file's [law] form). */
WB_EXPORT int wb_model_lift_drag(const wb_model *m);
/* The chordwise centre of pressure of the translational terms (model file
 * [model] centre_of_pressure; qsm.h top, "Centre of pressure"): "area"
 * (their pressure distribution, the paper's) or "dickinson". */
WB_EXPORT const char *wb_model_centre_of_pressure(const wb_model *m);
WB_EXPORT const char *wb_model_law_name(const wb_model *m);
/* The added-mass force (model file [model] added_mass; qsm.h top, "Added
 * mass"): "app_b" (the paper's normal force) or "potential_flow". */
WB_EXPORT const char *wb_model_added_mass(const wb_model *m);

/* "conventional" / "data_driven" → kind; WB_ERR_NOT_FOUND otherwise. */
WB_EXPORT wb_status wb_model_kind_from_name(const char *name, wb_model_kind *kind);
/* The model's name (model file [model] name; default the kind name). */
WB_EXPORT const char *wb_model_name(const wb_model *m);

/* Structure for fitting. Every term belongs to one Reynolds group (b0 to
 * none: -1); group g owns γ_{2g} ("G1") and γ_{2g+1} ("G2"). A term's linear
 * coefficients are β[first .. first + count − 1]. */
WB_EXPORT int wb_model_term_group(const wb_model *m, int term);
WB_EXPORT int wb_model_term_beta(const wb_model *m, int term, int *count); /* first, -1 if none */
WB_EXPORT int wb_model_beta_group(const wb_model *m, int j); /* -1 for b0 or bad j */
WB_EXPORT int wb_model_group_count(const wb_model *m);
WB_EXPORT const char *wb_model_group_name(const wb_model *m, int g);
typedef enum wb_reynolds_factor {
  WB_REYNOLDS_EXP = 0,   /* exp(γ1 Re^γ2): lift, drag, rotational groups */
  WB_REYNOLDS_LINEAR = 1 /* 1 + γ1 Re^γ2: added mass */
} wb_reynolds_factor;
WB_EXPORT wb_reynolds_factor wb_model_group_factor(const wb_model *m, int g);
/* f_Re,g(Re) at the model's γ; dfactor (NULL allowed) receives ∂f/∂γ_g1 and
 * ∂f/∂γ_g2 (Re ≤ 0 convention above). 1 for a bad g. */
WB_EXPORT double wb_model_reynolds_factor(const wb_model *m, int g, double re,
                                          double dfactor[2]);

/* Standard errors of the coefficients (β_count / γ_count values, NaN
 * where not known), as a fit reports them and coefficient files carry them
 * ([beta_sigma], [gamma_sigma] below). They belong to the values they
 * were given with: wb_model_set_beta and wb_model_set_gamma forget them
 * (all NaN). wb_model_set_sigma takes NULL for "none known"; each value
 * must be NaN or finite and ≥ 0 (WB_ERR_DOMAIN). */
WB_EXPORT const double *wb_model_beta_sigma(const wb_model *m);
WB_EXPORT const double *wb_model_gamma_sigma(const wb_model *m);
WB_EXPORT wb_status wb_model_set_sigma(wb_model *m, const double *beta_sigma,
                                       const double *gamma_sigma,
                                       wb_context *ctx) WB_MUST_CHECK;

/* Provenance of the coefficients (the [coefficients] keys other than
 * `model`): source, data, fitted, date, lambda, cost, rmse, nrmse, method,
 * insect, wing, note. Strings are owned by the model (valid until the
 * entry is set again or removed, the model is read into or destroyed). */
WB_EXPORT int wb_model_provenance_count(const wb_model *m);
WB_EXPORT const char *wb_model_provenance_key(const wb_model *m, int i);
WB_EXPORT const char *wb_model_provenance(const wb_model *m, const char *key); /* NULL if absent */
/* Sets (value != NULL, copied) or removes (NULL) a provenance entry;
 * unknown keys are WB_ERR_UNKNOWN_KEY. A value may be of any length that
 * one line of a coefficient file holds: "key = value" within the INI
 * reader's line limit of 1 MiB (1,048,576 characters with the newline),
 * and all provenance lines together within the coefficient file's size
 * limit (WB_INI_FILE_MAX_BYTES, io.h) less 64 KiB for the coefficients;
 * beyond either it is WB_ERR_SIZE, naming the key. A value that a coefficient
 * file would not give back (more than one line, white space at an end, or
 * a ';' after white space, which starts a comment) is WB_ERR_DOMAIN. On
 * any error the model is unchanged. */
WB_EXPORT wb_status wb_model_set_provenance(wb_model *m, const char *key,
                                            const char *value,
                                            wb_context *ctx) WB_MUST_CHECK;

/* Model file (INI):
 *     [model]  kind = conventional | data_driven   (required)
 *              name = free text                   (optional)
 *              force = normal | lift_drag         (optional, "Lift and drag laws")
 *              centre_of_pressure = area | dickinson  (optional, "Centre of pressure")
 *              added_mass = app_b | potential_flow    (optional, "Added mass")
 *     [terms]  TERM = on | off | 1 | 0            (terms not listed stay on)
 *     [extra_terms]  point = x,y,z                (required in the section)
 *              state = omega_w,psi_w,v_b,a_b      (optional)
 *              e<id> = CANDIDATE NAME             (up to 32, discover.h)
 * Coefficient file (INI):
 *     [coefficients]  model = conventional | data_driven  (required; must be
 *                     the model's kind), provenance keys (optional, above)
 *     [beta]   NAME = value      linear coefficients by name
 *     [gamma]  NAME = value      nonlinear coefficients by name
 *     [beta_sigma], [gamma_sigma]  NAME = standard error (≥ 0; optional)
 *     [law]    form = paper | harmonic | berman_wang, and that form's keys
 *              (above, "Lift and drag laws"; optional: the paper's forms)
 * Coefficients not listed are set to zero, standard errors not listed are
 * not known (NaN). Unknown sections, keys, terms or
 * coefficient names, malformed values and a wrong model kind are errors
 * naming "FILE:LINE: [section] key: ...", and so are, in [extra_terms], a
 * missing or malformed point, a candidate name not in the library, a key
 * other than exactly "e" and the name's id (so each term comes once), and
 * more than 32 terms; a [model] name over 63 characters is an error too. Both readers accept
 * "embedded:NAME" (io.h), e.g. "embedded:models/conventional.ini",
 * "embedded:coefficients/conventional-literature.ini". The coefficient
 * reader leaves m unchanged on failure. */
WB_EXPORT wb_status wb_model_read(const char *path, wb_model **model,
                                  wb_context *ctx) WB_MUST_CHECK;
WB_EXPORT wb_status wb_model_read_coefficients(wb_model *m, const char *path,
                                               wb_context *ctx) WB_MUST_CHECK;
/* Writes a coefficient file (every β and γ, %.17g, with the provenance,
 * then the known standard errors, %.6g) atomically; "-" is standard
 * output. */
WB_EXPORT wb_status wb_model_write_coefficients(const wb_model *m, const char *path,
                                                wb_context *ctx) WB_MUST_CHECK;

/* ---- evaluation ------------------------------------------------------- */

typedef enum wb_qsm_mode {
  WB_QSM_REPRESENTATIVE = 0, /* one-point quantities at p̂ (App. B) */
  WB_QSM_BLADE_ELEMENT = 1   /* every mechanism integrated over the wing */
} wb_qsm_mode;

/* Representative points of the mechanisms that need one (wing frame, m):
 * chordwise translation (α_x for tc and td, v and α at t_eq, a_x for the
 * Wagner terms) and spanwise translation (α_y, a_y). Found once per wing
 * from random body and angular velocities with a fixed seed (App. B):
 * 800 random states (ω_w, ψ_w uniform in [−1, 1] per component, v_b, a_b
 * uniform in [−½, ½]·R, R the wing length, so advance ratios span 0 to about
 * 1; an independent second state for t_eq), blade-element forces (20 × 6
 * Gauss points) with the literature C_L, and the point on the wing
 * maximizing the Pearson correlation of the one-point force (as evaluated,
 * with the exact ∬v² dA) and the integrated force: an 8 × 4 grid search,
 * then compass refinement inside the outline. The correlations are kept.
 * About 20-35 ms per wing (Release build). */
typedef struct wb_representative_points {
  double tc[3], td[3], wg[3];          /* chordwise lift, drag, Wagner */
  double tc_sp[3], td_sp[3], wg_sp[3]; /* spanwise */
  double correlation[6];               /* one-point vs integrated force */
} wb_representative_points;

typedef struct wb_qsm wb_qsm;

/* The largest step count per wingbeat that `wingbeat eval --steps` and a
 * problem file's `steps` accept. The workspaces grow linearly with the
 * count (an optimization problem of 10^6 steps took 4.5 GB), so a bound
 * keeps a typo from asking for gigabytes; wb_qsm_create itself takes any
 * count that memory allows. */
#define WB_QSM_MAX_STEPS 100000

/* An evaluator for one model (copied), one wing (copied) and air
 * (density ρ kg/m³, kinematic viscosity ν m²/s). Finds the representative
 * points. max_steps bounds the steps per evaluation (workspace sized once). */
WB_EXPORT wb_qsm *wb_qsm_create(const wb_model *model, const wb_wing *wing,
                                double density, double viscosity, int max_steps,
                                wb_context *ctx);
WB_EXPORT void wb_qsm_destroy(wb_qsm *q);
WB_EXPORT const wb_representative_points *wb_qsm_points(const wb_qsm *q);
WB_EXPORT wb_model *wb_qsm_model(wb_qsm *q); /* the evaluator's own copy, modifiable */
WB_EXPORT const wb_model *wb_qsm_model_const(const wb_qsm *q);
WB_EXPORT const wb_wing *wb_qsm_wing(const wb_qsm *q); /* the evaluator's copy */
WB_EXPORT int wb_qsm_max_steps(const wb_qsm *q);
WB_EXPORT wb_status wb_qsm_set_mode(wb_qsm *q, wb_qsm_mode mode,
                                    wb_context *ctx) WB_MUST_CHECK;
WB_EXPORT wb_qsm_mode wb_qsm_mode_of(const wb_qsm *q);

/* Per-step output of one wing over one evaluation. Arrays of `steps`
 * values (owned by the evaluator, valid until the next evaluation). */
typedef struct wb_qsm_wing_output {
  const double *t;         /* s */
  const double *Fz;        /* N, along z_w */
  const double *F_global;  /* N, 3 per step, global frame */
  const double *M_hinge;   /* N m, 3 per step, wing frame, about the pivot */
  const double *power;     /* W, rate of work done on the air */
  const double *term;      /* N, term_count per step: each term's part of Fz */
  const double *inertial_power; /* W, ω_w · I ψ_w (0 for a massless wing) */
} wb_qsm_wing_output;
/* Left-wing outputs: F_global is mirrored back to the real world; Fz,
 * M_hinge, power and term are in the left wing's own (mirrored) wing frame,
 * so they equal the right wing's under mirror-symmetric motion. */

/* Per-wingbeat figures, both wings summed. */
typedef struct wb_qsm_summary {
  double lift;        /* mean vertical force, +z_g (N) */
  double thrust;      /* mean force along −x_g, the flight direction (N) */
  double side;        /* mean force along +y_g (N) */
  double moment[3];   /* mean aerodynamic moment about the centre of mass,
                         global frame (N m) */
  double power;       /* mean aerodynamic power (W) */
  double power_positive; /* mean of the positive part per wing (W) */
  double inertial_power; /* mean positive inertial power, wings with mass:
                            per wing max(0, ω_w · I ψ_w), I the inertia about
                            the pivot (wb_wing_mass_of), i.e. the rate of
                            change of the rotational kinetic energy about the
                            pivot, the pivot's own acceleration neglected
                            (exact for a fixed body): T = ½ ω_wᵀ I ω_w with I
                            constant in the wing frame, where ψ_w = ω̇_w, so
                            dT/dt = ω_w · I ψ_w, the gyroscopic ω × I ω of
                            Euler's equations doing no work; 0 for massless
                            wings */
} wb_qsm_summary;

/* Evaluates one wingbeat of k at `steps` uniform times t_i = t0 + i/(steps f)
 * for both wings (steps a multiple of 8 for exact Wagner lookups; other
 * counts evaluate the t_eq states separately). hinge: right pivot relative
 * to the centre of mass (body frame), NULL = at the centre of mass.
 * Mirror-symmetric flight -- symmetric wing kinematics, lateral speed,
 * roll and yaw absent or constant 0 -- computes the right wing only and
 * gives the left wing its mirror image (the left wing's state in the
 * mirrored world is the right wing's): half the cost, the same outputs to
 * rounding (tests/test_qsm.c test_mirror_copy). wb_qsm_eval_derivatives
 * does the same when no direction is a parameter of those three body
 * channels. */
WB_EXPORT wb_status wb_qsm_eval(wb_qsm *q, const wb_kinematics *k, const double hinge[3],
                                double t0, int steps, wb_qsm_summary *summary,
                                wb_context *ctx) WB_MUST_CHECK;
WB_EXPORT const wb_qsm_wing_output *wb_qsm_output(const wb_qsm *q, wb_side side);
/* The wing-state table of the last evaluation for one wing (poses, wing
 * states, pivot positions: wingbeat/wing_state_table.h), owned by q and
 * valid until its next evaluation; NULL for a NULL q or a bad side. */
WB_EXPORT const wb_wing_state_table *wb_qsm_state_table(const wb_qsm *q, wb_side side);

/* Evaluates the rows row0 .. row0 + steps − 1 of a flight record
 * (wingbeat/record.h) for both wings: poses from the record (wb_record_pose:
 * rate columns or spline derivatives), the Wagner states at t_eq = t − T/8
 * (T from the record's frequency_hz) by wb_record_pose_lagged, which holds the
 * record's first state before its start (so the Wagner terms of the first
 * T/8 of a record see a frozen history; leave that stretch out of fits) and,
 * in a wingbeat_periodic record, wraps within the row's own wingbeat.
 * hinge NULL: the record's hinge_m metadata (0 when absent). Outputs as for
 * wb_qsm_eval (wb_qsm_output, wb_qsm_features, wb_qsm_jacobian); the summary
 * averages over the rows. Kinematic-parameter derivatives do not apply.
 * The first evaluation of rows keeps nothing with the record (a record
 * evaluated once writes no memory of its own; bench_kinematics
 * kinematics.qsm_record_whole_us_per_step). The second keeps each row's
 * wing states (at t and at t_eq, and the pivot) and the record's poses
 * (wb_record_pose), per block of 32 rows and hinge (for up to 2 hinges;
 * 672 B per row and hinge; dropped where the record's poses are, and by
 * wb_record_set_meta), so that evaluating those rows a third time and
 * after costs what parametric kinematics cost without their kinematics
 * (kinematics.qsm_record_memo_us_per_step), with the same numbers to the
 * last bit; several threads may evaluate one record at once (one copy is
 * kept). */
WB_EXPORT wb_status wb_qsm_eval_record(wb_qsm *q, const wb_record *r, size_t row0,
                                       int steps, const double hinge[3],
                                       wb_qsm_summary *summary, wb_context *ctx) WB_MUST_CHECK;
/* Steps of the last evaluation (0 before the first). */
WB_EXPORT int wb_qsm_steps(const wb_qsm *q);

/* ---- derivatives with respect to the coefficients ----------------------- */

/* Linear features of the last evaluation for one wing:
 *   phi[i * beta_count + j] = φ_j(t_i)   (φ_b0 = 1),
 *   reynolds[i * group_count + g] = Re_g(t_i)  (Re, Re_x or Re_y of group g
 *   at its representative point),
 * so that F_z(t_i) = Σ_j β_j f_Re,g(j)(Re_g(j)) φ_j with f ≡ 1 for b0.
 * Features of disabled terms are 0. The features do not depend on β or γ,
 * so one evaluation serves every coefficient value. Pointers are owned by
 * the evaluator and valid until the next evaluation; any may be NULL.
 * WB_ERR_UNSUPPORTED before the first evaluation. */
WB_EXPORT wb_status wb_qsm_features(const wb_qsm *q, wb_side side, const double **phi,
                                    const double **reynolds, int *steps);
/* Jacobian of F_z of one wing over the last evaluation's steps with respect
 * to (β, γ) at the model's current coefficients: row-major,
 * J[i * (beta_count + gamma_count) + j], columns β_0 .. β_{nb−1} then
 * γ_0 .. γ_{ng−1}. ∂/∂γ2 uses Re^γ2 ln Re, 0 at Re = 0. J holds
 * steps × (beta_count + gamma_count) values. */
WB_EXPORT wb_status wb_qsm_jacobian(const wb_qsm *q, wb_side side, double *J,
                                    wb_context *ctx) WB_MUST_CHECK;

/* Jacobian of another per-step output of one wing with respect to (β, γ),
 * same layout as wb_qsm_jacobian. The outputs are linear in β for fixed γ
 * (M_x = Σ_j β_j f_Re φ^mx_j, likewise M_y; P = −(F_z v_bz + M_x ω_x +
 * M_y ω_y); F_global = F_z R_g,w e_z, mirrored for the left wing; with
 * force = lift_drag F_x and M_z enter too: F_global = R_g,w (F_x, 0, F_z),
 * P = −(F·v_b + M·ω)). */
typedef enum wb_qsm_quantity {
  WB_QSM_Q_FZ = 0,
  WB_QSM_Q_F_GLOBAL_X,
  WB_QSM_Q_F_GLOBAL_Y,
  WB_QSM_Q_F_GLOBAL_Z,
  WB_QSM_Q_M_HINGE_X,
  WB_QSM_Q_M_HINGE_Y,
  WB_QSM_Q_M_HINGE_Z, /* 0 unless force = lift_drag */
  WB_QSM_Q_POWER,
  WB_QSM_QUANTITY_COUNT
} wb_qsm_quantity;
WB_EXPORT wb_status wb_qsm_jacobian_of(const wb_qsm *q, wb_side side, wb_qsm_quantity what,
                                       double *J, wb_context *ctx) WB_MUST_CHECK;

/* Each term's part of the global force of one wing over the last
 * evaluation, parts[(i * term_count + t) * 3 + c] for step i, term t and
 * component c (x, y, z; global frame, the left wing's mirrored back as its
 * F_global): the term's F_z part turned into the global frame and, with
 * force = lift_drag, its in-plane part, i.e. β_j times the β-columns of the
 * global force's Jacobian (wb_qsm_jacobian_of) summed over the term's
 * slots. The parts of all terms sum to F_global (the force is linear in β
 * at fixed γ); a disabled term's are 0. parts holds steps × term_count × 3
 * values. */
WB_EXPORT wb_status wb_qsm_term_global(const wb_qsm *q, wb_side side, double *parts,
                                       wb_context *ctx) WB_MUST_CHECK;

/* Per-wingbeat figures by index: rows of the summary Jacobians. */
typedef enum wb_qsm_figure {
  WB_QSM_FIG_LIFT = 0,
  WB_QSM_FIG_THRUST,
  WB_QSM_FIG_SIDE,
  WB_QSM_FIG_MOMENT_X,
  WB_QSM_FIG_MOMENT_Y,
  WB_QSM_FIG_MOMENT_Z,
  WB_QSM_FIG_POWER,
  WB_QSM_FIG_POWER_POSITIVE,
  WB_QSM_FIG_INERTIAL_POWER,
  WB_QSM_FIGURE_COUNT
} wb_qsm_figure;
/* "lift", "thrust", "side", "moment_x", ..., "inertial_power"; NULL if bad. */
WB_EXPORT const char *wb_qsm_figure_name(wb_qsm_figure f);
/* The figure's value in s (NaN for a bad f). */
WB_EXPORT double wb_qsm_summary_figure(const wb_qsm_summary *s, wb_qsm_figure f);

/* Warns (wb_warn, status.h) when the mean lift of s exceeds
 * WB_QSM_LIFT_WEIGHT_MAX times `weight` (N; nothing is checked for weight
 * <= 0): no animal or robot lifts a hundred times its weight, so the input
 * is almost certainly in the wrong unit (an amplitude in degrees given as
 * radians gives thousands). `label` names the evaluation in the message. */
#define WB_QSM_LIFT_WEIGHT_MAX 100.0
WB_EXPORT void wb_qsm_check_lift(const wb_qsm_summary *s, double weight, const char *label,
                                 wb_context *ctx);

/* Mechanism shares: each mechanism's part of the last evaluation's mean
 * lift (vertical force, +z_g, both wings) and mean aerodynamic power (the
 * summary's power), from the terms' parts of the outputs. A term's part is
 * its wing-frame force F_t turned to the global frame, (R_g,w F_t)_z, and
 * −(F_t · v_b + M_t · ω_w); the mechanisms' sums are the summary's lift and
 * power (to rounding). Mechanisms: translational (tc, td and their parts;
 * their normal force), rotational (rc, rd), added_mass (am; its normal
 * force), added_mass_inplane (the in-plane part of added_mass =
 * potential_flow), wagner (tc_Wg, td_Wg, rc_Wg), inplane (the in-plane
 * part of force = lift_drag), extra (extra and custom terms), constant
 * (b0). Fails before any evaluation (WB_ERR_UNSUPPORTED). */
typedef enum wb_qsm_mechanism {
  WB_QSM_MECHANISM_TRANSLATIONAL,
  WB_QSM_MECHANISM_ROTATIONAL,
  WB_QSM_MECHANISM_ADDED_MASS,
  WB_QSM_MECHANISM_ADDED_MASS_INPLANE,
  WB_QSM_MECHANISM_WAGNER,
  WB_QSM_MECHANISM_INPLANE,
  WB_QSM_MECHANISM_EXTRA,
  WB_QSM_MECHANISM_CONSTANT,
  WB_QSM_MECHANISM_COUNT
} wb_qsm_mechanism;
typedef struct wb_qsm_shares {
  double lift[WB_QSM_MECHANISM_COUNT];  /* N, mean vertical force by mechanism */
  double power[WB_QSM_MECHANISM_COUNT]; /* W, mean aerodynamic power by mechanism */
  double lift_total, power_total;       /* their sums */
} wb_qsm_shares;
/* "translational", ..., "constant" (above); NULL if bad. */
WB_EXPORT const char *wb_qsm_mechanism_name(wb_qsm_mechanism m);
WB_EXPORT wb_status wb_qsm_mechanism_shares(const wb_qsm *q, wb_qsm_shares *out,
                                            wb_context *ctx) WB_MUST_CHECK;
/* The share above which a mechanism's part of the mean lift is suspect
 * (added mass, rotational terms: wb_qsm_check_shares). */
#define WB_QSM_SHARE_WARN 0.25
/* Warns (wb_warn) when the added mass (both parts) or the rotational terms
 * supply more than WB_QSM_SHARE_WARN of the mean lift (of positive mean
 * lift only); label names the evaluation. Returns the number of warnings. */
WB_EXPORT int wb_qsm_check_shares(const wb_qsm_shares *s, const char *label, wb_context *ctx);

/* Jacobian of the last evaluation's summary with respect to (β, γ):
 * J[f * (beta_count + gamma_count) + j], f a wb_qsm_figure. The positive
 * parts take the derivative of the steps with P > 0 (one-sided 0 at P = 0);
 * the inertial power does not depend on the coefficients (row of zeros). */
WB_EXPORT wb_status wb_qsm_summary_jacobian(const wb_qsm *q, double *J,
                                            wb_context *ctx) WB_MUST_CHECK;

/* ---- derivatives with respect to the kinematic parameters ---------------- */

/* Analytic derivatives of every output with respect to parameters of the
 * kinematics' flat vector (kinematics.h): forward mode along the selected
 * parameters, pose derivatives (wb_kinematics_pose) → wing-state tangents
 * (the rotation chain of frames.h) → local gradients of the QSM step with
 * respect to the 18 state scalars it reads (ω, ψ, v_b, a_b at t, ω and v_b
 * at t_eq), in the evaluator's mode. No finite differences.
 *
 * The sample times t_i = t0 + i/(steps f) and t_eq = t − 1/(8f) move with
 * the frequency f: ∂/∂f is the total derivative (∂pose/∂f at fixed t plus
 * the pose's time derivative times dt/df = −(t − t0)/f), so that it is the
 * derivative of exactly what wb_qsm_eval returns.
 *
 * Non-differentiable points take one-sided values: |v_x| (|v_y|) in α has
 * derivative +1 at v_x = 0 (frames.h); the speed, α, Re and Re^γ2 have
 * derivative 0 where the velocity (or Re) is exactly 0; sign(a) sqrt(L|a|)
 * of the Wagner terms has derivative 0 at a = 0 (it is unbounded as a → 0);
 * |ω| in rd has the continuous derivative 2|ω|; the odd C_L extension is
 * continuously differentiable at α = 0 (C_L' = β1(2|α| − π/2) +
 * β2(3α² − π|α|)); the positive parts max(P, 0) in the summary count the
 * steps with P > 0 (derivative 0 at P = 0). The waveforms' own kinks
 * (waveform.h: θ_fea's shape φ = 0.9) are theirs.
 *
 * params: nparams indices into the flat vector (any order, repeats
 * allowed), or NULL for all wb_kinematics_param_count(k) parameters in
 * order (nparams is then ignored). summary as for wb_qsm_eval (NULL
 * allowed); dsummary (NULL allowed) receives WB_QSM_FIGURE_COUNT × np
 * values, dsummary[f * np + j] = ∂figure_f/∂p_params[j]. The values (outputs,
 * features, summary) are exactly those of wb_qsm_eval. Workspace grows to
 * np directions once (wb_qsm_reserve_params to do it up front); the
 * per-step loop never allocates. Errors as wb_qsm_eval, WB_ERR_DOMAIN for
 * a parameter index out of range, WB_ERR_NOMEM. */
WB_EXPORT wb_status wb_qsm_eval_derivatives(wb_qsm *q, const wb_kinematics *k,
                                            const double hinge[3], double t0, int steps,
                                            const int *params, int nparams,
                                            wb_qsm_summary *summary, double *dsummary,
                                            wb_context *ctx) WB_MUST_CHECK;
/* Sizes the derivative workspace for up to max_params directions and
 * max_steps steps (about (38 + term_count) × 8 bytes per step, direction
 * and wing). Optional. */
WB_EXPORT wb_status wb_qsm_reserve_params(wb_qsm *q, int max_params,
                                          wb_context *ctx) WB_MUST_CHECK;

/* ---- batch evaluation -------------------------------------------------------- */

/* Evaluates K wingbeats of the kinematics k that differ in their parameter
 * vectors only (a sweep, a population, a multistart): row r takes
 * params[r * np .. r * np + np), np = wb_kinematics_param_count(k), and
 * summaries[r] receives what wb_qsm_eval(q, k with those parameters,
 * hinge, t0, steps, ...) gives. k itself is left as it is (the call works
 * on a copy). Insect, model and mode are the evaluator's, shared by all
 * rows; the per-step outputs afterwards are the last row's.
 *
 * Where wb_qsm_batch_lanes says so, blocks of rows build their wing-state
 * tables across SIMD lanes (one row per lane). For the shipped term lists
 * in representative mode without extra terms, the rows other than the last
 * take their summaries from a value pass across the lanes too; otherwise
 * each row's value pass runs on its own table. Rows outside the lanes run
 * the single-wingbeat path with its array stages on: the angles of attack
 * of a wing's steps are taken together through a SIMD arctangent. Both
 * use AVX-512F (8 lanes) or AVX2 + FMA (4 lanes), chosen at run time from
 * what the processor supports, and rational approximations of sin, cos
 * and atan with ~2e-16 relative error, so summaries agree with
 * wb_qsm_eval to ~1e-15 relative (tests/test_batch.c checks 1e-14). The
 * portable path (other processors and compilers, or asked for) calls libm
 * and gives wb_qsm_eval's bits. The environment variable WB_SIMD=off (or portable,
 * avx2, avx512), read at the first batch call, or wb_qsm_set_batch_simd
 * chooses the level. Errors: those of wb_kinematics_set_params and
 * wb_qsm_eval for the first failing row, their message after "row R: "
 * (R from 0; the rows before it are done), WB_ERR_NULL, WB_ERR_SIZE for
 * K < 0, WB_ERR_NOMEM. */
WB_EXPORT wb_status wb_qsm_eval_batch(wb_qsm *q, const wb_kinematics *k, const double *params,
                                      int K, const double hinge[3], double t0, int steps,
                                      wb_qsm_summary *summaries,
                                      wb_context *ctx) WB_MUST_CHECK;

/* wb_qsm_eval_batch with wb_qsm_eval_derivatives per row (always row by
 * row, never on the lanes): sel[0..nsel)
 * are the directions, as params and nparams there (sel NULL: all np
 * parameters); dsummaries (NULL allowed) receives K blocks of
 * WB_QSM_FIGURE_COUNT × nd values (nd = nsel, or np for sel NULL), block r
 * as row r's dsummary. */
WB_EXPORT wb_status wb_qsm_eval_batch_derivatives(wb_qsm *q, const wb_kinematics *k,
                                                  const double *params, int K,
                                                  const double hinge[3], double t0, int steps,
                                                  const int *sel, int nsel,
                                                  wb_qsm_summary *summaries, double *dsummaries,
                                                  wb_context *ctx) WB_MUST_CHECK;

/* 1 when wb_qsm_eval_batch evaluates rows of k on q across SIMD lanes: a
 * block of 8 (AVX-512F) or 4 (AVX2 + FMA) rows builds its wing-state
 * tables together, one row per lane, and their value passes run across the
 * lanes or on each row's own table (wb_qsm_eval_batch). It needs a SIMD level above portable and every body channel
 * of k constant; a block whose rows a lane cannot take (a body that
 * turns: roll, pitch or yaw not 0; rows that differ in mirror symmetry; a
 * parameter vector wb_kinematics_set_params refuses; a non-finite pose)
 * and everything else (0 here, wb_qsm_eval_batch_derivatives) runs row by
 * row. The numbers agree with wb_qsm_eval to ~1e-15 relative
 * (tests/test_batch.c checks 1e-14). */
WB_EXPORT int wb_qsm_batch_lanes(const wb_qsm *q, const wb_kinematics *k);

/* The SIMD level the batch calls run at: "avx512", "avx2" or "portable". */
WB_EXPORT const char *wb_qsm_batch_simd(void);

/* Sets it from now on: "portable" (or "off"), "avx2", "avx512" or "auto"
 * (NULL: the best), never above what the processor supports; returns the
 * level set (as wb_qsm_batch_simd). For tests and comparisons; the level
 * is process-wide. */
WB_EXPORT const char *wb_qsm_set_batch_simd(const char *level);

/* Per-step derivatives of one wing from the last wb_qsm_eval_derivatives
 * (NULL after a plain wb_qsm_eval or before any), np = nparams directions,
 * owned by the evaluator:
 *   dFz[i * np + j], dpower[i * np + j], dinertial_power[i * np + j],
 *   dF_global[(3 i + c) * np + j], dM_hinge[(3 i + c) * np + j],
 *   dterm[(i * term_count + t) * np + j].
 * dF_global, dpower and the summary derivatives use F_z's summed gradient;
 * the per-term rows dterm are formed at the first call for that wing after
 * the evaluation (each step's term gradients again, from the stored wing
 * states and tangents, with the evaluation's coefficients, term switches
 * and mode even if the model was changed since; for the data-driven model
 * about the cost of the derivative evaluation again), which is why the
 * call takes a modifiable q. */
typedef struct wb_qsm_wing_derivatives {
  int nparams;
  const double *dFz, *dF_global, *dM_hinge, *dpower, *dterm, *dinertial_power;
} wb_qsm_wing_derivatives;
WB_EXPORT const wb_qsm_wing_derivatives *wb_qsm_output_derivatives(wb_qsm *q, wb_side side);

/* ---- derivative checker ---------------------------------------------------- */

/* Compares every analytic derivative -- coefficients (wb_qsm_jacobian_of,
 * wb_qsm_summary_jacobian) and kinematic parameters (wb_qsm_eval_derivatives)
 * -- with central differences of wb_qsm_eval at one evaluation (both wings,
 * all steps). Differences use the step h = rel_step · max(1, |x|) (rel_step
 * ≤ 0: 1e-5), one-sided second-order where x ± h leaves the parameter's
 * bounds. The relative error of analytic a against numeric n is
 *   |a − n| / max(|a|, |n|, 1e-4 · scale),
 * scale the largest |a| or |n| of that output and column over all steps,
 * wings and components (each term separately; for the summary, over the
 * figure's group: forces, moments, powers), so that columns with tiny or
 * zero derivatives do not divide rounding by itself. One entry per output
 * and derivative kind, with where its worst error occurs. Parameter
 * selection as for wb_qsm_eval_derivatives. The evaluator's coefficients are
 * restored; its outputs afterwards are those of the analytic evaluation.
 * Skipped, and counted in `skipped`: where a kinematic column's difference
 * stencil (x ± h, x ± 2h) moves an enabled Wagner term's acceleration a
 * (a_x, a_y at p̂_wg, p̂_wg,sp, or at any blade-element point) by more than
 * |a|/1000, that step's per-step derivatives of that column, and then also
 * the column's per-wingbeat figures: sign(a) sqrt(L|a|) has an unbounded
 * slope at a = 0, so the differences there measure their own truncation
 * error (up to ~4e-2 relative on random kinematics at 64 steps), not the
 * analytic derivative (which test_step_gradient checks at random states).
 * Also skipped, and counted in `skipped` and `skipped_kink`: where the
 * stencil changes the sign of the in-plane velocity component u = v_x
 * (v_y) at the point of an enabled tc Wagner term (p̂_wg, p̂_wg,sp, or any
 * blade-element point), at t or at t_eq, that step's per-step derivatives
 * of that column and then the column's per-wingbeat figures. The term
 * reads u through |u| (α = atan2(−v_z, |u|), cos α = |u| / v_xz), and where
 * u = 0 with v_z ≠ 0 -- at a stroke reversal of a hovering wing that only
 * feathers, and so at zero body speed for the body-speed columns -- it has
 * a kink: the derivative there is one-sided by nature (the analytic one
 * takes ∂|u|/∂u = +1, the side of increasing u, above), the one-sided
 * slopes differ, and a figure summing steps on either side matches no
 * difference quotient. The coefficient columns move neither a nor u and
 * are always compared. */
enum { WB_QSM_CHECK_MAX = 40 };
typedef struct wb_qsm_check_entry {
  char output[48];  /* "Fz / kinematics", "lift / coefficients", ... */
  double worst;     /* worst relative error */
  char where[128];  /* "left step 17, right.feathering.phase" */
  double analytic, numeric; /* at the worst */
  long count;       /* derivatives compared */
  long skipped;     /* not compared: next to a Wagner a = 0 or at a kink (above) */
  long skipped_kink; /* of those, at a kink of a tc Wagner term (u = 0) */
} wb_qsm_check_entry;
typedef struct wb_qsm_check_report {
  int count;
  wb_qsm_check_entry entry[WB_QSM_CHECK_MAX];
  double worst;     /* over all entries (compared derivatives) */
  double rel_step;
  long skipped;     /* over all entries */
  long skipped_kink; /* over all entries */
} wb_qsm_check_report;
WB_EXPORT wb_status wb_qsm_check_derivatives(wb_qsm *q, const wb_kinematics *k,
                                             const double hinge[3], double t0, int steps,
                                             const int *params, int nparams, double rel_step,
                                             wb_qsm_check_report *report,
                                             wb_context *ctx) WB_MUST_CHECK;
/* One line per entry: output, worst relative error, analytic, numeric,
 * where; then the overall worst. */
WB_EXPORT void wb_qsm_check_print(const wb_qsm_check_report *report, FILE *out);

#ifdef __cplusplus
}
#endif
#endif /* WINGBEAT_QSM_H */
