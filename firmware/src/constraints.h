/*
 * Private to the core (firmware/src): the loops' constraints
 * (constraints.c; docs/mpc.md, "Constraints").
 *
 * Increment bounds are the QP's simple bounds (condense.h: -1 <= z <= 1).
 * Amplitude bounds on the loop's input over the Nc steps are hard general
 * rows; bounds on the predicted output are soft: rows at the soft steps with
 * the loop's one slack.
 *
 * The warm-start encoding (auvmpc_controller_t.warm_outer / warm_inner): the
 * last optimal solve's active set as QP constraint indices (qp.h), except
 * that an amplitude row is kept as base + its slot, base = 2n + (soft
 * rows), slot = (5 i + d) 2 + side for step i, DOF d, side 0 the upper
 * bound: the rows the increment bounds imply are left out, so the others'
 * indices move from step to step, their slots do not.
 */
#ifndef AUVMPC_CONSTRAINTS_H
#define AUVMPC_CONSTRAINTS_H

#include "auvmpc/mpc.h"

#include "condense.h"

/* ------------------------------------------------- rows (condensing) */

/**
 * Add the hard amplitude rows u_min <= u_prev + sum_{j<=i} scale .* z_j <= u_max
 * for i = 0..Nc-1 (two rows per DOF and step; a side whose bound has
 * magnitude >= AUVMPC_QP_INF is left out). Each right-hand side is relaxed to
 * what the increment bounds can reach from u_prev, so the rows never make the
 * QP infeasible when u_prev is already outside [u_min, u_max]; a row the
 * increment bounds imply (right-hand side >= i + 1: the bound is further
 * than i + 1 increments) is left out, since it can never be active. Rows are
 * divided by scale (unit coefficients). O(Nc^2) per DOF.
 */
void auvmpc_condense_add_amplitude_rows(auvmpc_condense_t *cd, const auvmpc_real_t u_prev[AUVMPC_NDOF],
                                        const auvmpc_real_t u_min[AUVMPC_NDOF],
                                        const auvmpc_real_t u_max[AUVMPC_NDOF],
                                        const auvmpc_real_t scale[AUVMPC_NDOF]);

/**
 * Which amplitude rows auvmpc_condense_add_amplitude_rows writes, in its
 * order: slots[k] = (i 5 + d) 2 + side (side 0 the upper bound) of its k-th
 * row; returns their number. The same test as the rows themselves, so that
 * a caller can keep a warm start's row indices stable across steps whose
 * left-out rows differ. O(Nc).
 */
int auvmpc_condense_amplitude_slots(int nc, const auvmpc_real_t u_prev[AUVMPC_NDOF],
                                    const auvmpc_real_t u_min[AUVMPC_NDOF], const auvmpc_real_t u_max[AUVMPC_NDOF],
                                    const auvmpc_real_t scale[AUVMPC_NDOF],
                                    int16_t slots[2 * AUVMPC_NDOF * AUVMPC_NC_MAX]);

/**
 * Add the soft rows y_min - s w <= phi + Gamma z <= y_max + s w of one
 * prediction step, divided by w (w = (y_max - y_min) / 2 when both bounds are
 * finite, else 1) so that the one slack of the loop is dimensionless. Sides
 * with an absent bound (magnitude >= AUVMPC_QP_INF) are left out. Only when
 * has_slack. O(10 * 5 Nc).
 */
void auvmpc_condense_add_soft_rows(auvmpc_condense_t *cd, const auvmpc_real_t *gamma,
                                   const auvmpc_real_t phi[AUVMPC_NDOF], const auvmpc_real_t y_min[AUVMPC_NDOF],
                                   const auvmpc_real_t y_max[AUVMPC_NDOF]);

/* The tail of the horizon (condense.h): the soft rows of its outputs. */

/**
 * auvmpc_condense_add_soft_rows for an output of the tail: the rows of
 * Gamma_i = M [Gamma_Nc; E] are formed one DOF at a time (gamma_nc: 5 x 5 Nc,
 * leading dimension 5 Nc). Only when has_slack. O(5 * 5 * 5 Nc + 10 * 5 Nc).
 */
void auvmpc_condense_tail_add_soft_rows(auvmpc_condense_t *cd, const auvmpc_real_t *gamma_nc,
                                        const auvmpc_real_t m[2 * AUVMPC_NDOF * AUVMPC_NDOF],
                                        const auvmpc_real_t phi[AUVMPC_NDOF],
                                        const auvmpc_real_t y_min[AUVMPC_NDOF],
                                        const auvmpc_real_t y_max[AUVMPC_NDOF]);

/**
 * One row of a tail output's Gamma_i = Phi_i Gamma_Nc + Psi_i E, scaled:
 * out[k] = scale (Psi_i[d][k mod 5] + sum_j Phi_i[d][j] Gamma_Nc[j][k]) for
 * k < nz, and out_neg[k] = -out[k] when out_neg is not NULL; md = row d of
 * M_i (10 entries), gamma_nc 5 x nz (leading dimension nz, a multiple of 5).
 * The kernel of auvmpc_condense_tail_add_soft_rows, kept out of line so that
 * its pointers stay in registers on the M4F. 6 nz flops.
 */
void auvmpc_condense_tail_soft_row(auvmpc_real_t *out, auvmpc_real_t *out_neg, const auvmpc_real_t *gamma_nc, int nz,
                                   const auvmpc_real_t *md, auvmpc_real_t scale);

/* ------------------------------------------------- the loops' settings */

/**
 * Range of the loop's input at the first step: [u_min, u_max] intersected
 * with u_prev +- du_max; when they do not meet, the nearest end of the
 * increment range. O(5).
 */
void auvmpc_mpc_first_step_range(const auvmpc_loop_settings_t *ls, const auvmpc_real_t u_prev[AUVMPC_NDOF],
                                 auvmpc_real_t lo[AUVMPC_NDOF], auvmpc_real_t hi[AUVMPC_NDOF]);

/** Does the loop carry soft rows (some step and some finite output bound)? */
bool auvmpc_mpc_has_slack(const auvmpc_loop_settings_t *ls);

/** Number of soft rows the condensing writes (before the amplitude rows). */
int auvmpc_mpc_soft_rows(const auvmpc_loop_settings_t *ls);

/** Soft steps (1-based) spread over 1..np: the first, the last, the others
 *  evenly in between; the entries past n_soft are 0. */
void auvmpc_mpc_soft_steps(int np, int n_soft, int steps[AUVMPC_SOFT_STEPS_MAX]);

/* --------------------------------------------------------- warm start */

/**
 * The stored warm set of a loop (warm[0..n_in): QP indices, an amplitude row
 * as base + its slot) as indices of this step's QP (base + the row's
 * position among the rows written), into warm_now; a row left out this step
 * is dropped. slots / *n_amp: the amplitude slots of this step, computed on
 * first need (*n_amp < 0: not yet). Returns the count. O(n_in Nc).
 */
int auvmpc_mpc_warm_in(const auvmpc_loop_settings_t *ls, const auvmpc_real_t u_prev[AUVMPC_NDOF], int base,
                       const int16_t *warm, int n_in, int16_t warm_now[AUVMPC_QP_ACTIVE_MAX],
                       int16_t slots[2 * AUVMPC_NDOF * AUVMPC_NC_MAX], int *n_amp);

/**
 * The active set of an optimal solve (active[0..n_active), this step's QP
 * indices) stored as the loop's warm set: an amplitude row as base + its
 * slot (slots / *n_amp as for auvmpc_mpc_warm_in). O(n_active + Nc).
 */
void auvmpc_mpc_warm_out(const auvmpc_loop_settings_t *ls, const auvmpc_real_t u_prev[AUVMPC_NDOF], int base,
                         const int16_t *active, int n_active, int16_t *warm,
                         int16_t slots[2 * AUVMPC_NDOF * AUVMPC_NC_MAX], int *n_amp);

#endif /* AUVMPC_CONSTRAINTS_H */
