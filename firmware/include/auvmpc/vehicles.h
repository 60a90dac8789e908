/**
 * @file vehicles.h
 * @brief Vehicle presets: the one source of a vehicle's data for the
 *        controller's model (auvmpc_vehicle_t), the thruster layout and
 *        thrust curve (alloc.h) and the plant's roll terms (the host
 *        simulator reads the same table through its binding).
 *
 * Preset 0 is "paper" (Table 1 of the paper and its eight-thruster layout);
 * docs/vehicles.md lists the others with their sources. A preset is
 * constant data: no state, no heap. Lookup by name is a bounded loop over
 * the table (AUVMPC_VEHICLE_PRESETS entries of AUVMPC_VEHICLE_NAME_LEN
 * characters at most).
 */
#ifndef AUVMPC_VEHICLES_H
#define AUVMPC_VEHICLES_H

#include "auvmpc/alloc.h"
#include "auvmpc/model.h"

/** Longest preset name, with its terminating NUL. */
#define AUVMPC_VEHICLE_NAME_LEN 24
/** Number of presets in the table. */
#define AUVMPC_VEHICLE_PRESETS 2

/** The roll degree of freedom of a preset: used by the 6-DOF plant only
 *  (the controllers' model has no roll). */
typedef struct {
    auvmpc_real_t ix;      /**< moment of inertia about x, kg m^2 (> 0) */
    auvmpc_real_t k_pdot;  /**< added inertia in roll (<= 0), kg m^2 */
    auvmpc_real_t k_p;     /**< linear roll damping (>= 0), N m s */
    auvmpc_real_t k_pp;    /**< quadratic roll damping (>= 0), N m s^2 */
    auvmpc_real_t w_gmt;   /**< W * GM_T, N m: roll restoring moment W GM_T sin(phi) (>= 0) */
} auvmpc_vehicle_roll_t;

/** One preset: name, model, thrusters, curve, roll. */
typedef struct {
    char name[AUVMPC_VEHICLE_NAME_LEN];         /**< NUL-terminated, e.g. "paper" */
    auvmpc_vehicle_t model;                     /**< the controllers' (and the plant's) 5-DOF model */
    auvmpc_thruster_t thr[AUVMPC_ALLOC_NTHR];   /**< layout, body frame from the centre of gravity */
    auvmpc_thruster_curve_t curve;              /**< thrust curve shared by the thrusters */
    auvmpc_vehicle_roll_t roll;                 /**< roll terms of the 6-DOF plant */
    int32_t six_dof;                            /**< 1: the plant simulates roll for this preset */
} auvmpc_vehicle_preset_t;

/**
 * The preset at index (0 = "paper"), or NULL when index is outside
 * [0, AUVMPC_VEHICLE_PRESETS). O(1).
 */
const auvmpc_vehicle_preset_t *auvmpc_vehicle_preset(int index);

/**
 * The index of the preset called name (compared over at most
 * AUVMPC_VEHICLE_NAME_LEN characters), or -1 when none is (or name is NULL).
 * O(AUVMPC_VEHICLE_PRESETS * AUVMPC_VEHICLE_NAME_LEN).
 */
int auvmpc_vehicle_preset_find(const char *name);

/**
 * Mask of the inner model the written-out kernels assume (inner_model.c):
 * entry (i, j) of A = I - h M^-1 (C(v) + D(v)) and of B = Ts M^-1 may be
 * nonzero only where the mask is 1 (5 x 5, row-major). A vehicle whose
 * model has a nonzero elsewhere takes the generic dense inner-model path.
 */
extern const uint8_t auvmpc_inner_mask_a[AUVMPC_NDOF * AUVMPC_NDOF];
/** B's mask (see auvmpc_inner_mask_a): the diagonal. */
extern const uint8_t auvmpc_inner_mask_b[AUVMPC_NDOF * AUVMPC_NDOF];

/**
 * Whether the vehicle's inner model fits the kernels' masks: M, C(v) and
 * D(v) evaluated (auvmpc_model_m, _c, _d) at a probe velocity with every
 * component nonzero, their pattern compared with auvmpc_inner_mask_a/_b.
 * Cost: about 150 flops, once per controller init.
 * @return true: the fast kernels apply; false (or v NULL): the generic path.
 */
bool auvmpc_vehicle_fits_kernels(const auvmpc_vehicle_t *v);

#endif /* AUVMPC_VEHICLES_H */
