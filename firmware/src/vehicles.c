/*
 * The vehicle presets (vehicles.h, docs/vehicles.md): the one table that the
 * controllers' model, the thrust allocation and the host's plant read.
 */
#include "auvmpc/vehicles.h"

#define N AUVMPC_NDOF
#define H45 AUVMPC_R(0.70710678118654752)
#define R0 AUVMPC_R(0.0)
#define R1 AUVMPC_R(1.0)

static const auvmpc_vehicle_preset_t vehicle_presets[AUVMPC_VEHICLE_PRESETS] = {
    /* "paper": Table 1 of the paper; W GM_L = 185 kg * 9.81 m/s^2 * 0.02 m
     * (not in the paper; docs/model.md). Layout (docs/thrusters.md): four
     * horizontal thrusters in the plane of the centre of gravity at
     * x = +-0.70 m, y = +-0.30 m, pointing forward at +-45 degrees (the front
     * and the aft pair toe in opposite ways), four vertical ones at
     * x = +-0.55 m, y = +-0.30 m pushing down. Curve: 120 N forward, 100 N
     * reverse, deadband 300 counts. Roll: not simulated (the paper's 5 DOF;
     * the roll row below is unused, six_dof = 0). */
    {"paper",
     {AUVMPC_R(185.0), AUVMPC_R(40.0), AUVMPC_R(40.0), AUVMPC_R(-30.0), AUVMPC_R(-80.0), AUVMPC_R(-80.0),
      AUVMPC_R(-40.0), AUVMPC_R(-40.0),
      {AUVMPC_R(70.0), AUVMPC_R(100.0), AUVMPC_R(100.0), AUVMPC_R(50.0), AUVMPC_R(50.0)},
      {AUVMPC_R(100.0), AUVMPC_R(200.0), AUVMPC_R(200.0), AUVMPC_R(100.0), AUVMPC_R(100.0)},
      AUVMPC_R(36.297), R0},
     {
         {{AUVMPC_R(0.70), AUVMPC_R(0.30), R0}, {H45, -H45, R0}},    /* 1 H front starboard */
         {{AUVMPC_R(0.70), AUVMPC_R(-0.30), R0}, {H45, H45, R0}},    /* 2 H front port */
         {{AUVMPC_R(-0.70), AUVMPC_R(0.30), R0}, {H45, H45, R0}},    /* 3 H aft starboard */
         {{AUVMPC_R(-0.70), AUVMPC_R(-0.30), R0}, {H45, -H45, R0}},  /* 4 H aft port */
         {{AUVMPC_R(0.55), AUVMPC_R(0.30), R0}, {R0, R0, R1}},       /* 5 V front starboard */
         {{AUVMPC_R(0.55), AUVMPC_R(-0.30), R0}, {R0, R0, R1}},      /* 6 V front port */
         {{AUVMPC_R(-0.55), AUVMPC_R(0.30), R0}, {R0, R0, R1}},      /* 7 V aft starboard */
         {{AUVMPC_R(-0.55), AUVMPC_R(-0.30), R0}, {R0, R0, R1}},     /* 8 V aft port */
     },
     {AUVMPC_R(120.0), AUVMPC_R(100.0), 300, AUVMPC_CMD_MAX},
     {AUVMPC_R(40.0), AUVMPC_R(-40.0), AUVMPC_R(50.0), AUVMPC_R(100.0), AUVMPC_R(36.297)},
     0},
    /* "bluerov2-heavy": the BlueROV2 in its Heavy configuration, with the
     * parameters of the open benchmark simulator of M. von Benzon,
     * F. F. Sorensen, E. Uth, J. Jouffroy, J. Liniger, S. Pedersen, "An
     * Open-Source Benchmark Simulator: Control of a BlueROV2 Underwater
     * Robot", J. Mar. Sci. Eng. 10(12), 1898, 2022 (its model table: mass
     * 13.5 kg, inertia diag(0.26, 0.23, 0.37) kg m^2, added mass 6.36, 7.12,
     * 18.68 kg and 0.189, 0.135, 0.222 kg m^2, linear damping 13.7, 0, 33.0,
     * 0, 0.8, 0, quadratic damping 141, 217, 190, 1.19, 0.47, 1.5; centre of
     * gravity at the origin, centre of buoyancy 0.01 m above it, displaced
     * volume 0.0134 m^3 at 1000 kg/m^3). Restoring: W GM = B * 0.01 m =
     * 1000 * 9.81 * 0.0134 * 0.01 = 1.3145 N m in pitch and roll; the small
     * net buoyancy is taken as trimmed out (docs/vehicles.md). Thrusters:
     * the positions of C.-J. Wu, "6-DoF Modelling and Control of a Remotely
     * Operated Vehicle", Flinders University, 2018 (table 4.2), the
     * directions of the benchmark (horizontal ones at 45 degrees, vertical
     * ones pushing up); Blue Robotics T200 at 16 V: 5.25 kgf forward,
     * 4.1 kgf reverse (51.5 N, 40.2 N), an ESC deadband of 25 us of 400 us
     * (512 counts of 8191). */
    {"bluerov2-heavy",
     {AUVMPC_R(13.5), AUVMPC_R(0.23), AUVMPC_R(0.37), AUVMPC_R(-6.36), AUVMPC_R(-7.12), AUVMPC_R(-18.68),
      AUVMPC_R(-0.135), AUVMPC_R(-0.222),
      {AUVMPC_R(13.7), AUVMPC_R(0.0), AUVMPC_R(33.0), AUVMPC_R(0.8), AUVMPC_R(0.0)},
      {AUVMPC_R(141.0), AUVMPC_R(217.0), AUVMPC_R(190.0), AUVMPC_R(0.47), AUVMPC_R(1.5)},
      AUVMPC_R(1.3145), R0},
     {
         {{AUVMPC_R(0.156), AUVMPC_R(0.111), AUVMPC_R(0.085)}, {H45, -H45, R0}},   /* 1 front starboard */
         {{AUVMPC_R(0.156), AUVMPC_R(-0.111), AUVMPC_R(0.085)}, {H45, H45, R0}},   /* 2 front port */
         {{AUVMPC_R(-0.156), AUVMPC_R(0.111), AUVMPC_R(0.085)}, {-H45, -H45, R0}}, /* 3 aft starboard */
         {{AUVMPC_R(-0.156), AUVMPC_R(-0.111), AUVMPC_R(0.085)}, {-H45, H45, R0}}, /* 4 aft port */
         {{AUVMPC_R(0.120), AUVMPC_R(0.218), R0}, {R0, R0, -R1}},                  /* 5 V front starboard */
         {{AUVMPC_R(0.120), AUVMPC_R(-0.218), R0}, {R0, R0, -R1}},                 /* 6 V front port */
         {{AUVMPC_R(-0.120), AUVMPC_R(0.218), R0}, {R0, R0, -R1}},                 /* 7 V aft starboard */
         {{AUVMPC_R(-0.120), AUVMPC_R(-0.218), R0}, {R0, R0, -R1}},                /* 8 V aft port */
     },
     {AUVMPC_R(51.5), AUVMPC_R(40.2), 512, AUVMPC_CMD_MAX},
     /* roll, the same identification (von Benzon et al. 2022, its model table):
      * Ix, K_pdot, K_p, K_pp, W GM_T = B * 0.01 m; simulated (six_dof = 1) */
     {AUVMPC_R(0.26), AUVMPC_R(-0.189), AUVMPC_R(0.0), AUVMPC_R(1.19), AUVMPC_R(1.3145)},
     1},
};

/* The default vehicle is the first preset's (the paper's); here, beside the
 * table, so that model.c needs nothing of this file (one-way: vehicles uses
 * model, never the reverse). */
void auvmpc_vehicle_default(auvmpc_vehicle_t *v)
{
    if (v == NULL) {
        return;
    }
    *v = auvmpc_vehicle_preset(0)->model;
}

const auvmpc_vehicle_preset_t *auvmpc_vehicle_preset(int index)
{
    if (index < 0 || index >= AUVMPC_VEHICLE_PRESETS) {
        return NULL;
    }
    return &vehicle_presets[index];
}

int auvmpc_vehicle_preset_find(const char *name)
{
    int i;
    if (name == NULL) {
        return -1;
    }
    for (i = 0; i < AUVMPC_VEHICLE_PRESETS; ++i) {
        const char *p = vehicle_presets[i].name;
        int k;
        for (k = 0; k < AUVMPC_VEHICLE_NAME_LEN; ++k) {
            if (p[k] != name[k]) {
                break;
            }
            if (p[k] == '\0') {
                return i;
            }
        }
    }
    return -1;
}

/* The written-out kernels' pattern (inner_model.c): A couples surge with
 * pitch and yaw rate, sway with yaw rate, heave with pitch rate (C's
 * couplings) on a diagonal (D); B = Ts M^-1 is diagonal. */
const uint8_t auvmpc_inner_mask_a[N * N] = {
    1, 0, 0, 1, 1,
    0, 1, 0, 0, 1,
    0, 0, 1, 1, 0,
    1, 0, 1, 1, 0,
    1, 1, 0, 0, 1,
};
const uint8_t auvmpc_inner_mask_b[N * N] = {
    1, 0, 0, 0, 0,
    0, 1, 0, 0, 0,
    0, 0, 1, 0, 0,
    0, 0, 0, 1, 0,
    0, 0, 0, 0, 1,
};

bool auvmpc_vehicle_fits_kernels(const auvmpc_vehicle_t *v)
#ifdef AUVMPC_INNER_FAST_ONLY
{
    return v != NULL && v->zg == 0; /* the other entries cannot leave the mask */
}
#else
{
    static const auvmpc_real_t probe[N] = {AUVMPC_R(0.7), AUVMPC_R(-0.3), AUVMPC_R(0.2), AUVMPC_R(0.1),
                                           AUVMPC_R(-0.15)};
    auvmpc_real_t m[N * N];
    auvmpc_real_t c[N * N];
    auvmpc_real_t d[N * N];
    int i;
    if (v == NULL) {
        return false;
    }
    auvmpc_model_m(v, m);
    auvmpc_model_c(v, probe, c);
    auvmpc_model_d(v, probe, d);
    /* M's off-diagonal entries make B (and M^-1 K) dense in their rows and
     * columns; a diagonal M keeps C + D's pattern in A. */
    for (i = 0; i < N * N; ++i) {
        if (m[i] != 0 && !auvmpc_inner_mask_b[i]) {
            return false;
        }
        if ((c[i] != 0 || d[i] != 0) && !auvmpc_inner_mask_a[i]) {
            return false;
        }
    }
    return true;
}
#endif
