/*
 * The parameter table (see params.h). Controller parameters are bound to
 * fields of auvmpc_settings_t by offset, so that their defaults are the core
 * library's own (auvmpc_settings_default) and cannot drift from it.
 */
#include "params.h"
#include "roll_alloc.h"
#include "auvmpc/vehicles.h"

#include <string.h>

#define OFF(field) ((uint16_t)offsetof(auvmpc_settings_t, field))

/* The operators' units and one-line descriptions: in the host tools that
 * write the documentation (AUVMPC_PARAMS_DESC, firmware/tools/param_doc.c),
 * left out of the firmware's table, where nothing reads them (PARAM_VALUE
 * carries the name and the value only): the strings were 6.2 KB of the
 * Cortex-M4F's flash, their two pointers 8 B a parameter. */
#ifdef AUVMPC_PARAMS_DESC
#define P_DOC(unit, desc) , unit, desc
#else
#define P_DOC(unit, desc)
#endif

#define P_REAL(nm, field, lo, hi, unit, desc) \
    {nm, AUVMPC_PARAM_TYPE_REAL32, AUVMPC_PARAM_BIND_REAL, OFF(field), lo, hi, 0.0f P_DOC(unit, desc)}
#define P_INT(nm, field, lo, hi, desc) \
    {nm, AUVMPC_PARAM_TYPE_INT32, AUVMPC_PARAM_BIND_INT, OFF(field), lo, hi, 0.0f P_DOC("", desc)}
#define P_BOOL(nm, field, desc) \
    {nm, AUVMPC_PARAM_TYPE_UINT8, AUVMPC_PARAM_BIND_BOOL, OFF(field), 0.0f, 1.0f, 0.0f P_DOC("", desc)}
#define P_PRED(nm, field, desc) \
    {nm, AUVMPC_PARAM_TYPE_INT32, AUVMPC_PARAM_BIND_PRED, OFF(field), 0.0f, 1.0f, 0.0f P_DOC("", desc)}
#define P_DISC(nm, field, desc) \
    {nm, AUVMPC_PARAM_TYPE_INT32, AUVMPC_PARAM_BIND_DISC, OFF(field), 0.0f, 1.0f, 0.0f P_DOC("", desc)}
#define P_APP(nm, type, lo, hi, def, unit, desc) \
    {nm, AUVMPC_PARAM_TYPE_##type, AUVMPC_PARAM_BIND_APP, 0u, lo, hi, def P_DOC(unit, desc)}

/* Five per-DOF entries of one loop's vector field. */
#define OUT5(pfx, field, lo, hi, u_lin, u_ang, desc)                                              \
    P_REAL("MPC_O_" pfx "_X", outer.field[0], lo, hi, u_lin, desc ", x (north)"),               \
    P_REAL("MPC_O_" pfx "_Y", outer.field[1], lo, hi, u_lin, desc ", y (east)"),                \
    P_REAL("MPC_O_" pfx "_Z", outer.field[2], lo, hi, u_lin, desc ", z (down)"),                \
    P_REAL("MPC_O_" pfx "_TH", outer.field[3], lo, hi, u_ang, desc ", pitch theta"),            \
    P_REAL("MPC_O_" pfx "_PS", outer.field[4], lo, hi, u_ang, desc ", yaw psi")
#define INN5(pfx, field, lo, hi, u_lin, u_ang, desc)                                              \
    P_REAL("MPC_I_" pfx "_U", inner.field[0], lo, hi, u_lin, desc ", surge u"),                 \
    P_REAL("MPC_I_" pfx "_V", inner.field[1], lo, hi, u_lin, desc ", sway v"),                  \
    P_REAL("MPC_I_" pfx "_W", inner.field[2], lo, hi, u_lin, desc ", heave w"),                 \
    P_REAL("MPC_I_" pfx "_Q", inner.field[3], lo, hi, u_ang, desc ", pitch rate q"),            \
    P_REAL("MPC_I_" pfx "_R", inner.field[4], lo, hi, u_ang, desc ", yaw rate r")

#define NOBOUND 1e30f /* AUVMPC_QP_INF: a bound of this magnitude is absent */

static const auvmpc_param_def_t auvmpc_param_table[] = {
    /* Both loops */
    P_REAL("MPC_TS", ts, 0.02f, 5.0f, "s", "Sample period Ts of both loops (control step on the ODOMETRY clock)"),
    P_BOOL("MPC_RESTORING", use_restoring, "Inner prediction includes the restoring moment g(eta)"),
    P_BOOL("MPC_WARM", warm_start, "Start each QP from the previous active set"),
    P_INT("MPC_QP_MAXIT", qp.max_iter, 0.0f, 1000.0f, "QP iteration cap (0: automatic, 4(n+m) capped at 1000)"),
    P_REAL("MPC_CUR_RHO", current_persistence, 0.0f, 1.0f, "",
           "Told current: persistence per sample of its deviation from the running mean over the inner horizon (1: held)"),
    P_INT("MPC_CUR_WIN", current_mean_window, 1.0f, (float)AUVMPC_MPC_CURRENT_WINDOW_MAX,
          "Told current: samples in its running mean (1: the latest)"),
    P_REAL("MPC_CEST_K", current_estimate_gain, 0.0f, 1.0f, "",
           "Untold current: estimate gain per step (0: off, the current is taken as zero)"),
    P_REAL("MPC_CEST_MAX", current_estimate_max, 0.001f, 10.0f, "m/s", "Untold current: bound on each NED component of the estimate"),
    /* Outer (kinematic) loop: output eta, input nu */
    P_INT("MPC_O_NP", outer.np, 1.0f, (float)AUVMPC_NP_MAX, "Outer prediction horizon Np"),
    P_INT("MPC_O_NC", outer.nc, 1.0f, (float)AUVMPC_NC_MAX, "Outer control horizon Nc (<= Np)"),
    {"MPC_O_PRED", AUVMPC_PARAM_TYPE_INT32, AUVMPC_PARAM_BIND_PRED, OFF(outer.mode), 0.0f, 2.0f, 0.0f
     P_DOC("", "Outer prediction: 0 paper (J frozen), 1 LTV (J along the reference), 2 RTI (along the shifted plan)")},
    OUT5("Q", q, 0.0f, 1e9f, "1/m^2", "1/rad^2", "Outer output weight (> 0)"),
    OUT5("QT", q_terminal, 0.0f, 1e9f, "1/m^2", "1/rad^2", "Outer terminal weight (>= 0)"),
    OUT5("R", r, 0.0f, 1e9f, "s^2/m^2", "s^2/rad^2", "Outer increment weight (> 0)"),
    OUT5("UMIN", u_min, -10.0f, 0.0f, "m/s", "rad/s", "Outer velocity command lower bound"),
    OUT5("UMAX", u_max, 0.0f, 10.0f, "m/s", "rad/s", "Outer velocity command upper bound"),
    OUT5("DU", du_max, 1e-6f, 10.0f, "m/s", "rad/s", "Outer velocity increment bound per step"),
    OUT5("YMIN", y_min, -NOBOUND, NOBOUND, "m", "rad", "Outer soft pose lower bound (-1e30: none)"),
    OUT5("YMAX", y_max, -NOBOUND, NOBOUND, "m", "rad", "Outer soft pose upper bound (1e30: none)"),
    P_INT("MPC_O_NSOFT", outer.n_soft_steps, 0.0f, (float)AUVMPC_SOFT_STEPS_MAX,
          "Outer prediction steps carrying the soft bounds (0: none)"),
    P_REAL("MPC_O_SL1", outer.soft_l1, 0.0f, 1e9f, "", "Outer slack linear (exact) penalty"),
    P_REAL("MPC_O_SL2", outer.soft_l2, 0.0f, 1e9f, "", "Outer slack quadratic penalty (> 0)"),
    /* Inner (dynamic) loop: output nu_r, input tau */
    P_INT("MPC_I_NP", inner.np, 1.0f, (float)AUVMPC_NP_MAX, "Inner prediction horizon Np"),
    P_INT("MPC_I_NC", inner.nc, 1.0f, (float)AUVMPC_NC_MAX, "Inner control horizon Nc (<= Np)"),
    P_PRED("MPC_I_PRED", inner.mode, "Inner prediction: 0 paper (C, D frozen), 1 LTV (along the command)"),
    P_DISC("MPC_I_DISC", inner_disc, "Inner discretisation: 0 explicit Euler (the paper), 1 trapezoidal (Tustin)"),
    INN5("Q", q, 0.0f, 1e9f, "s^2/m^2", "s^2/rad^2", "Inner output weight (> 0)"),
    INN5("QT", q_terminal, 0.0f, 1e9f, "s^2/m^2", "s^2/rad^2", "Inner terminal weight (>= 0)"),
    INN5("R", r, 0.0f, 1e9f, "1/N^2", "1/(N m)^2", "Inner increment weight (> 0)"),
    INN5("UMIN", u_min, -1e4f, 0.0f, "N", "N m", "Inner force/moment lower bound"),
    INN5("UMAX", u_max, 0.0f, 1e4f, "N", "N m", "Inner force/moment upper bound"),
    INN5("DU", du_max, 1e-6f, 1e4f, "N", "N m", "Inner force/moment increment bound per step"),
    INN5("YMIN", y_min, -NOBOUND, NOBOUND, "m/s", "rad/s", "Inner soft relative-velocity lower bound"),
    INN5("YMAX", y_max, -NOBOUND, NOBOUND, "m/s", "rad/s", "Inner soft relative-velocity upper bound"),
    P_INT("MPC_I_NSOFT", inner.n_soft_steps, 0.0f, (float)AUVMPC_SOFT_STEPS_MAX,
          "Inner prediction steps carrying the soft bounds (0: none)"),
    P_REAL("MPC_I_SL1", inner.soft_l1, 0.0f, 1e9f, "", "Inner slack linear (exact) penalty"),
    P_REAL("MPC_I_SL2", inner.soft_l2, 0.0f, 1e9f, "", "Inner slack quadratic penalty (> 0)"),
    /* Application */
    P_APP("MPC_USE_CUR", UINT8, 0.0f, 1.0f, 1.0f, "", "Give the controller the water current from AUVMPC_WATER_CURRENT while fresh"),
    P_APP("TRAJ_SOURCE", INT32, 0.0f, 2.0f, 2.0f, "",
          "Trajectory flown on MISSION_START: 0 paper spiral, 1 uploaded mission, 2 the mission if one is stored, else the spiral"),
    P_APP("SPI_RADIUS", REAL32, 0.0f, 1000.0f, 10.0f, "m", "Spiral radius: x = cx + R sin(w t), y = cy + R cos(w t)"),
    P_APP("SPI_OMEGA", REAL32, -1.0f, 1.0f, 0.03f, "rad/s", "Spiral angular rate w"),
    P_APP("SPI_VZ", REAL32, -5.0f, 5.0f, -0.05f, "m/s", "Spiral vertical rate: z = z0 + vz t (NED, negative rises)"),
    P_APP("SPI_CX", REAL32, -10000.0f, 10000.0f, 0.0f, "m", "Spiral centre, north"),
    P_APP("SPI_CY", REAL32, -10000.0f, 10000.0f, 0.0f, "m", "Spiral centre, east"),
    P_APP("SPI_Z0", REAL32, -10000.0f, 10000.0f, 0.0f, "m", "Spiral depth at t = 0 (down)"),
    P_APP("MIS_SPEED", REAL32, 0.01f, 5.0f, 0.5f, "m/s", "Mission path: cruise speed"),
    P_APP("MIS_ACC_RAD", REAL32, 0.01f, 100.0f, 1.0f, "m", "Waypoint acceptance radius (an item's param2 > 0 overrides it)"),
    P_APP("MIS_ACCEL", REAL32, 0.001f, 10.0f, 0.1f, "m/s^2", "Mission path: acceleration limit (along the path and in corners)"),
    P_APP("MIS_JERK", REAL32, 0.001f, 100.0f, 0.1f, "m/s^3", "Mission path: jerk limit of the speed profile"),
    P_APP("MIS_YAWRATE", REAL32, 0.001f, 1.0f, 0.04f, "rad/s", "Mission path: yaw-rate limit of the reference"),
    P_APP("MIS_PITCHRATE", REAL32, 0.001f, 1.0f, 0.04f, "rad/s", "Mission path: pitch-rate limit of the reference"),
    P_APP("MIS_BLEND", REAL32, 0.0f, 100.0f, 5.0f, "m", "Mission path: corner arcs start this far before a waypoint"),
    P_APP("MIS_LEASH", REAL32, 0.0f, 1000.0f, 5.0f, "m", "Mission path: the reference waits while the vehicle is farther (0: off)"),
    P_APP("FS_NAV_TMO", REAL32, 0.1f, 60.0f, 2.0f, "s", "No ODOMETRY for this long (wall clock): failsafe, zero thrust"),
    P_APP("TEL_ATT_HZ", REAL32, 0.0f, 50.0f, 10.0f, "Hz", "ATTITUDE rate (0: off)"),
    P_APP("TEL_POS_HZ", REAL32, 0.0f, 50.0f, 10.0f, "Hz", "LOCAL_POSITION_NED rate (0: off)"),
    P_APP("TEL_TGT_HZ", REAL32, 0.0f, 50.0f, 5.0f, "Hz", "POSITION_TARGET_LOCAL_NED rate (0: off)"),
    P_APP("TEL_ACT_HZ", REAL32, 0.0f, 50.0f, 10.0f, "Hz", "ACTUATOR_OUTPUT_STATUS rate (0: off)"),
    P_APP("TEL_MPC_HZ", REAL32, 0.0f, 50.0f, 10.0f, "Hz", "AUVMPC_MPC_STATUS rate (0: off)"),
    P_APP("TEL_SYS_HZ", REAL32, 0.0f, 50.0f, 1.0f, "Hz", "SYS_STATUS rate (0: off)"),
    P_APP("TEL_LINK_HZ", REAL32, 0.0f, 50.0f, 1.0f, "Hz", "AUVMPC_LINK_STATS rate (0: off)"),
    P_APP("SYSID_THISMAV", INT32, 1.0f, 255.0f, 1.0f, "", "MAVLink system id of the vehicle"),
    P_APP("MIS_LOC_SCALE", INT32, 0.0f, 7.0f, 4.0f, "",
          "Local-frame MISSION_ITEM_INT x, y are m * 10^this (4: the MAVLink spec; 7: what MAVProxy sends)"),
    P_APP("MIS_MAX_DIST", REAL32, 1.0f, 100000.0f, 1000.0f, "m",
          "Mission items and guided targets farther than this from home (local origin) are refused"),
    P_APP("GUID_SPEED", REAL32, 0.01f, 5.0f, 0.5f, "m/s", "Speed of the path to a GUIDED target"),
    P_APP("MAN_SPEED", REAL32, 0.01f, 5.0f, 0.5f, "m/s", "MANUAL: surge/sway/heave speed at full stick (1000)"),
    P_APP("MAN_YAWRATE", REAL32, 0.01f, 2.0f, 0.3f, "rad/s", "MANUAL: yaw rate at full stick (r = 1000)"),
    P_APP("MAN_TMO", REAL32, 0.1f, 10.0f, 1.0f, "s", "MANUAL: no MANUAL_CONTROL for this long (wall clock): POSHOLD"),
    P_APP("CAN_NODE_ID", INT32, 1.0f, 127.0f, 10.0f, "", "DroneCAN node id of the firmware (after a restart)"),
    /* Degradation (appended: the indices above keep their numbers) */
    P_INT("MPC_HOLD_MAX", hold_max, 0.0f, (float)AUVMPC_MPC_HOLD_MAX,
          "Samples a failed QP's input is held; then it ramps to zero (fallback, failsafe)"),
    P_BOOL("MPC_O_FF", outer_feedforward,
           "Outer reference-velocity feedforward: a held move follows the reference's velocity (LTV/RTI)"),
    /* State estimator (docs/estimator.md; appended): defaults from a DVL-aided INS's figures */
    P_APP("EST_ENABLE", UINT8, 0.0f, 1.0f, 1.0f, "",
          "State estimator: the controller gets the filtered, latency-compensated state (0: the raw ODOMETRY)"),
    P_APP("EST_NAV_LAT", REAL32, 0.0f, 1.0f, 0.1f, "s",
          "Age of a navigation solution when its ODOMETRY arrives: fused at time_usec less this"),
    P_APP("EST_SIG_XY", REAL32, 0.0001f, 100.0f, 0.05f, "m", "Estimator: navigation north/east standard deviation"),
    P_APP("EST_SIG_Z", REAL32, 0.0001f, 100.0f, 0.02f, "m", "Estimator: navigation depth standard deviation"),
    P_APP("EST_SIG_TH", REAL32, 0.00001f, 1.0f, 0.0035f, "rad", "Estimator: navigation pitch standard deviation"),
    P_APP("EST_SIG_PS", REAL32, 0.00001f, 1.0f, 0.0087f, "rad", "Estimator: navigation yaw standard deviation"),
    P_APP("EST_SIG_UVW", REAL32, 0.00001f, 10.0f, 0.01f, "m/s", "Estimator: navigation body velocity standard deviation"),
    P_APP("EST_SIG_QR", REAL32, 0.00001f, 10.0f, 0.002f, "rad/s", "Estimator: navigation body rate standard deviation"),
    P_APP("EST_Q_CUR", REAL32, 0.0f, 1.0f, 0.003f, "m/s/sqrt(s)", "Estimator: random-walk density of the untold current"),
    P_APP("EST_GATE", REAL32, 1.0f, 1000.0f, 6.0f, "",
          "Estimator: a solution with a component this many standard deviations off the prediction is refused"),
    P_APP("FS_NAV_CLK", UINT8, 0.0f, 1.0f, 0.0f, "",
          "Navigation failsafe clock: 0 wall clock (real navigation), 1 control clock (lockstep HIL/PIL)"),
    P_APP("EST_HELD", UINT8, 0.0f, 1.0f, 0.0f, "",
          "Estimator: 1 an ODOMETRY equal to the last is the solution held by the source (lockstep), not fused again"),
    /* Ground-station face (appended) */
    P_APP("MAV_PROFILE", INT32, 0.0f, 1.0f, 0.0f, "",
          "MAVLink face: 0 ArduSub (ArduPilot heartbeat, C-cast parameters), 1 generic (byte-wise parameters)"),
    /* Vehicle presets (appended) */
    P_APP("VEHICLE", INT32, 0.0f, (float)(AUVMPC_VEHICLE_PRESETS - 1), 0.0f, "",
          "Vehicle preset (after a restart): 0 paper, 1 bluerov2-heavy (model, thrusters; docs/vehicles.md)"),
    P_APP("MIS_PARTS", UINT8, 0.0f, 1.0f, 1.0f, "",
          "AUTO: 1 fly a mission in parts (a sharp turn direct, yaw at its waypoint), 0 one path through all items"),
    /* The allocation's roll row (appended; roll_alloc.h): a preset that can roll */
    P_APP("ROLL_KP", REAL32, 0.0f, 200.0f, (float)AUVMPC_ROLL_KP_DEFAULT, "N m/rad",
          "Roll row: stiffness of the roll stabiliser, K = -KP roll - KD roll rate (after a restart)"),
    P_APP("ROLL_KD", REAL32, 0.0f, 100.0f, (float)AUVMPC_ROLL_KD_DEFAULT, "N m s/rad",
          "Roll row: damping of the roll stabiliser (after a restart)"),
    P_APP("ROLL_KMAX", REAL32, 0.0f, 200.0f, (float)AUVMPC_ROLL_KMAX_DEFAULT, "N m",
          "Roll row: largest roll moment the stabiliser asks for (after a restart)"),
};

#define AUVMPC_PARAM_N (sizeof auvmpc_param_table / sizeof auvmpc_param_table[0])

/* The table must fit the value array and the storage image. */
typedef char auvmpc_param_table_fits[(AUVMPC_PARAM_N <= AUVMPC_PARAM_COUNT_MAX) ? 1 : -1];

uint16_t auvmpc_params_count(void)
{
    return (uint16_t)AUVMPC_PARAM_N;
}

const auvmpc_param_def_t *auvmpc_params_def(uint16_t index)
{
    return index < AUVMPC_PARAM_N ? &auvmpc_param_table[index] : NULL;
}

int auvmpc_params_find(const char *name)
{
    size_t i;
    if (name == NULL) {
        return -1;
    }
    for (i = 0; i < AUVMPC_PARAM_N; ++i) {
        if (strncmp(auvmpc_param_table[i].name, name, AUVMPC_PARAM_NAME_LEN) == 0) {
            return (int)i;
        }
    }
    return -1;
}

static float auvmpc_params_read_bound(const auvmpc_param_def_t *d, const auvmpc_settings_t *s)
{
    const unsigned char *base = (const unsigned char *)s + d->offset;
    switch (d->bind) {
    case AUVMPC_PARAM_BIND_REAL: {
        auvmpc_real_t v;
        memcpy(&v, base, sizeof v);
        return (float)v;
    }
    case AUVMPC_PARAM_BIND_INT: {
        int v;
        memcpy(&v, base, sizeof v);
        return (float)v;
    }
    case AUVMPC_PARAM_BIND_BOOL: {
        bool v;
        memcpy(&v, base, sizeof v);
        return v ? 1.0f : 0.0f;
    }
    case AUVMPC_PARAM_BIND_PRED: {
        auvmpc_pred_mode_t v;
        memcpy(&v, base, sizeof v);
        return (float)(int)v;
    }
    case AUVMPC_PARAM_BIND_DISC: {
        auvmpc_disc_t v;
        memcpy(&v, base, sizeof v);
        return (float)(int)v;
    }
    default:
        return d->def;
    }
}

static void auvmpc_params_write_bound(const auvmpc_param_def_t *d, float value, auvmpc_settings_t *s)
{
    unsigned char *base = (unsigned char *)s + d->offset;
    switch (d->bind) {
    case AUVMPC_PARAM_BIND_REAL: {
        auvmpc_real_t v = (auvmpc_real_t)value;
        memcpy(base, &v, sizeof v);
        break;
    }
    case AUVMPC_PARAM_BIND_INT: {
        int v = (int)value;
        memcpy(base, &v, sizeof v);
        break;
    }
    case AUVMPC_PARAM_BIND_BOOL: {
        bool v = value != 0.0f;
        memcpy(base, &v, sizeof v);
        break;
    }
    case AUVMPC_PARAM_BIND_PRED: {
        auvmpc_pred_mode_t v = (int)value == 2 ? AUVMPC_PRED_RTI : (int)value == 1 ? AUVMPC_PRED_LTV : AUVMPC_PRED_PAPER;
        memcpy(base, &v, sizeof v);
        break;
    }
    case AUVMPC_PARAM_BIND_DISC: {
        auvmpc_disc_t v = (int)value == 1 ? AUVMPC_DISC_TUSTIN : AUVMPC_DISC_EULER;
        memcpy(base, &v, sizeof v);
        break;
    }
    default:
        break;
    }
}

void auvmpc_params_defaults(auvmpc_params_t *p)
{
    auvmpc_settings_t s;
    size_t i;
    if (p == NULL) {
        return;
    }
    auvmpc_settings_default(&s);
    memset(p, 0, sizeof *p);
    for (i = 0; i < AUVMPC_PARAM_N; ++i) {
        p->value[i] = auvmpc_params_read_bound(&auvmpc_param_table[i], &s);
    }
}

auvmpc_param_result_t auvmpc_params_check(uint16_t index, float value, uint8_t type)
{
    const auvmpc_param_def_t *d = auvmpc_params_def(index);
    if (d == NULL) {
        return AUVMPC_PARAM_UNKNOWN;
    }
    if (type != 0u && type != d->type) {
        return AUVMPC_PARAM_WRONG_TYPE;
    }
    if (value != value || value > 3.0e38f || value < -3.0e38f) {
        return AUVMPC_PARAM_NONFINITE;
    }
    /* Range before the integer test: (int32_t) of a float outside int32's
     * range is undefined behaviour (PARAM_SET MPC_O_NP = 2.147e10). */
    if (d->type != AUVMPC_PARAM_TYPE_REAL32 && !(value >= -2147483648.0f && value < 2147483648.0f)) {
        return AUVMPC_PARAM_OUT_OF_RANGE;
    }
    if (d->type != AUVMPC_PARAM_TYPE_REAL32 && (float)(int32_t)value != value) {
        return AUVMPC_PARAM_NOT_INTEGER;
    }
    if (value < d->min || value > d->max) {
        return AUVMPC_PARAM_OUT_OF_RANGE;
    }
    return AUVMPC_PARAM_OK;
}

auvmpc_err_t auvmpc_params_to_settings(const auvmpc_params_t *p, auvmpc_settings_t *out)
{
    size_t i;
    if (p == NULL || out == NULL) {
        return AUVMPC_ERR_NULL;
    }
    auvmpc_settings_default(out);
    for (i = 0; i < AUVMPC_PARAM_N; ++i) {
        auvmpc_params_write_bound(&auvmpc_param_table[i], p->value[i], out);
    }
    return auvmpc_settings_check(out);
}

uint32_t auvmpc_params_signature(void)
{
    uint32_t h = 2166136261u;
    size_t i;
    const char *c;
    for (i = 0; i < AUVMPC_PARAM_N; ++i) {
        for (c = auvmpc_param_table[i].name; *c != '\0'; ++c) {
            h = (h ^ (uint32_t)(unsigned char)*c) * 16777619u;
        }
        h = (h ^ auvmpc_param_table[i].type) * 16777619u;
    }
    h = (h ^ (uint32_t)sizeof(auvmpc_real_t)) * 16777619u;
    return h;
}

const char *auvmpc_param_result_str(auvmpc_param_result_t r)
{
    switch (r) {
    case AUVMPC_PARAM_OK:
        return "ok";
    case AUVMPC_PARAM_UNKNOWN:
        return "unknown parameter";
    case AUVMPC_PARAM_WRONG_TYPE:
        return "wrong type";
    case AUVMPC_PARAM_NONFINITE:
        return "not finite";
    case AUVMPC_PARAM_NOT_INTEGER:
        return "not an integer";
    case AUVMPC_PARAM_OUT_OF_RANGE:
        return "out of range";
    case AUVMPC_PARAM_INCONSISTENT:
        return "refused by the controller's settings check";
    default:
        return "unknown result";
    }
}
