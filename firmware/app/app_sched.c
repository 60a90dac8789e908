/*
 * Scheduler of the firmware application: the poll loop (auvmpc_app_poll),
 * receiving and dispatching MAVLink frames, the control step at Ts on the
 * ODOMETRY clock, the thruster output (zero repeats), the navigation
 * failsafe and the controller's fallback report.
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"
#include "auvmpc/vehicles.h"

void app_output(void)
{
    if (!app.modes.armed && app.sched.tau_enabled) {
        app_zero_tau(); /* disarmed (the modes' event): nothing but zero goes out */
    }
    if (app.sched.sink != NULL) {
        app.sched.sink(app.sched.sink_ctx, app.sched.tau, app.sched.tau_enabled, app.nav.clock_us);
        app.sched.sink_called = true;
        app.sched.sink_real_us = auvmpc_hal_time_us();
        app_thruster_health_poll();
    }
}

/* Disarmed, in failsafe or without a controller the thrusters get zero; once
 * a command has gone out, zero is sent again whenever none has gone out for
 * one command period (MPC_TS) on the HAL clock, so that an ESC that missed
 * one still hears zero. Never while armed and navigating: in lockstep every
 * command then answers an ODOMETRY. */
static void app_zero_repeat_poll(uint64_t now)
{
    const uint64_t period = (uint64_t)((float)app.sched.settings.ts * 1e6f + 0.5f);
    if (app.sched.sink == NULL || !app.sched.sink_called ||
        (app.modes.armed && !app.sched.failsafe && app.sched.ctl_ok) ||
        now - app.sched.sink_real_us < period) {
        return;
    }
    memset(app.sched.tau, 0, sizeof app.sched.tau);
    app.sched.tau_enabled = false;
    app.sched.sink_repeats++;
    app_output();
}

void app_zero_tau(void)
{
    memset(app.sched.tau, 0, sizeof app.sched.tau);
    app.sched.tau_enabled = false;
}

/* The controllers' vehicle: the preset of the VEHICLE parameter (read when
 * the controller is first made: after a restart), else the default. */
static const auvmpc_vehicle_t *app_vehicle(void)
{
    const auvmpc_vehicle_preset_t *vp = auvmpc_vehicle_preset((int)app_p(auvmpc_params_find("VEHICLE")));
    return vp != NULL ? &vp->model : &app.sched.vehicle;
}

bool app_apply_settings(void)
{
    auvmpc_settings_t s;
    if (auvmpc_params_to_settings(&app.par.params, &s) != AUVMPC_OK) {
        return false;
    }
    if (app.sched.ctl_ok) {
        if (auvmpc_controller_set_settings(&app.sched.controller, &s) != AUVMPC_OK) {
            return false;
        }
    } else if (auvmpc_controller_init(&app.sched.controller, app_vehicle(), &s) != AUVMPC_OK) {
        return false;
    } else {
        app.sched.ctl_ok = true;
    }
    app.sched.settings = s;
    return true;
}

void app_zero_now(void)
{
    app_zero_tau();
    app.sched.sink_repeats++;
    app_output();
}

void auvmpc_app_set_actuator_sink(auvmpc_app_actuator_fn fn, void *ctx)
{
    app.sched.sink = fn;
    app.sched.sink_ctx = ctx;
}

void auvmpc_app_set_health_source(auvmpc_app_health_fn fn, void *ctx)
{
    app.sched.health_fn = fn;
    app.sched.health_ctx = ctx;
}

void auvmpc_app_set_roll_sink(auvmpc_app_roll_fn fn, void *ctx)
{
    app.sched.roll_fn = fn;
    app.sched.roll_ctx = ctx;
}

void auvmpc_app_set_thruster_word_sink(auvmpc_app_thruster_word_fn fn, void *ctx)
{
    app.sched.word_fn = fn;
    app.sched.word_ctx = ctx;
}

/* The controller's degradation (docs/mpc.md, "Outputs are safe"): a
 * STATUSTEXT when a loop enters its fallback and when it leaves it; the
 * flag feeds HEARTBEAT (critical) and AUVMPC_MPC_STATUS. */
static void app_fallback_report(bool fallback)
{
    if (fallback && !app.sched.fallback) {
        app_statustext(MAV_SEVERITY_CRITICAL, "controller: QP failed, fallback: ramp to zero");
    } else if (!fallback && app.sched.fallback) {
        app_statustext(MAV_SEVERITY_NOTICE, "controller: QP solved again, fallback ended");
    }
    app.sched.fallback = fallback;
}

static void app_control_step(void)
{
    auvmpc_input_t in;
    auvmpc_output_t out;
    auvmpc_err_t err;
    uint64_t t0;
    uint32_t c0, c1;
    auvmpc_real_t ex, ey, ez;
    auvmpc_real_t cur_est[3];
    app.sched.last_step_us = app.nav.clock_us;
    app.cnt.control_steps++;
    app.sched.cost_outer = 0u;
    app.sched.cost_inner = 0u;
    app.sched.cost_est = 0u;
    c0 = app_ticks();
    app_build_reference(app.sched.ref_now, app.sched.eta_ref);
    app.sched.cost_ref = app_ticks() - c0;
    ex = app.nav.eta[0] - app.sched.ref_now[0];
    ey = app.nav.eta[1] - app.sched.ref_now[1];
    ez = app.nav.eta[2] - app.sched.ref_now[2];
    app.sched.tracking_error = (float)APP_SQRT(ex * ex + ey * ey + ez * ez);
    if (!app.modes.armed || app.sched.failsafe || !app.sched.ctl_ok) {
        app.sched.fallback = false; /* no controller step: no controller state to report */
        app_zero_tau();
        return;
    }
    /* Freshness on the control clock (lockstep: the ODOMETRY time), never the HAL clock. */
    app.sched.current_used = app_p(app.sched.idx_use_cur) != 0.0f && app.nav.cur_seen &&
                             app.nav.clock_us >= app.nav.cur_clock_us &&
                       app.nav.clock_us - app.nav.cur_clock_us <= (uint64_t)(app_p(app.sched.idx_fs_tmo) * 1e6f);
    in.current_known = app.sched.current_used;
    memcpy(in.current_ned, app.nav.cur_ned, sizeof in.current_ned);
    /* The estimate at the control instant (EST_ENABLE), its current when none is told. */
    if (app_nav_state(in.eta, in.nu, cur_est, &app.sched.cost_est) && !in.current_known) {
        in.current_known = true;
        memcpy(in.current_ned, cur_est, sizeof in.current_ned);
    }
    in.eta_ref = app.sched.eta_ref;
    /* The two halves of auvmpc_controller_step, timed apart (same result bit
     * for bit; on an error of either the state is as before the step). */
    t0 = auvmpc_hal_time_us();
    c0 = app_ticks();
    err = auvmpc_controller_step_outer(&app.sched.controller, &in, &out);
    c1 = app_ticks();
    app.sched.cost_outer = c1 - c0;
    if (err == AUVMPC_OK) {
        err = auvmpc_controller_step_inner(&app.sched.controller, &in, &out);
        app.sched.cost_inner = app_ticks() - c1;
    }
    app.sched.step_us = (uint32_t)(auvmpc_hal_time_us() - t0);
    app.sched.stack_used = app_stack_used();
    if (err != AUVMPC_OK) {
        if (!app.sched.step_error) {
            app_statustext3(MAV_SEVERITY_ERROR, "controller step: ", auvmpc_err_str(err), ", thrust zero");
        }
        app.sched.step_error = true;
        app_zero_tau();
        return;
    }
    app.sched.step_error = false;
    app.sched.out = out;
    app_fallback_report(out.outer.fallback || out.inner.fallback);
    app.sched.current_estimated = !app.sched.current_used && app.sched.settings.current_estimate_gain > AUVMPC_R(0.0);
    (void)auvmpc_controller_current(&app.sched.controller, app.sched.current_step);
    memcpy(app.sched.tau, out.tau, sizeof app.sched.tau);
    app.sched.tau_enabled = true;
    app_guided_progress();
    app_mission_progress();
}

static void app_failsafe_recover(uint64_t nav_gap)
{
    /* The failsafe trips on the HAL clock. When the navigation clock lost
     * nothing (it moved on by at most FS_NAV_TMO: a stalled simulator, not
     * a navigation loss) the controller and the held tau go on as if no
     * failsafe had been, so that a live lockstep run gets the same
     * commands; otherwise the controller state is reset. */
    app.sched.failsafe = false;
    if (app.sched.ctl_ok && nav_gap > (uint64_t)(app_p(app.sched.idx_fs_tmo) * 1e6f)) {
        (void)auvmpc_controller_reset(&app.sched.controller, NULL, NULL);
    } else if (app.sched.fs_tau_enabled && app.modes.armed) { /* armed throughout: arming is refused in failsafe */
        memcpy(app.sched.tau, app.sched.fs_tau, sizeof app.sched.tau);
        app.sched.tau_enabled = true;
    }
    app_statustext(MAV_SEVERITY_NOTICE, "navigation recovered");
}

void app_sched_on_navigation(uint32_t c_in)
{
    bool stepped = false;
    uint32_t c_decode = 0u;
    const uint64_t ts_us = (uint64_t)((float)app.sched.settings.ts * 1e6f + 0.5f);
    /* Due when Ts has elapsed since the last step's grid time; the grid is
     * kept when on time and re-anchored after a gap. Differences only:
     * no sum can wrap near 2^64. */
    if (!app.sched.have_step || app.nav.clock_us - app.sched.sched_us >= ts_us) {
        app.sched.sched_us = (app.sched.have_step && app.nav.clock_us - app.sched.sched_us < 2u * ts_us)
                                 ? app.sched.sched_us + ts_us
                                 : app.nav.clock_us;
        app.sched.have_step = true;
        c_decode = app_ticks() - c_in;
        app_control_step();
        /* what the thrusters are given from now on, and the current the step was told */
        app_nav_applied(app.sched.tau, app.sched.current_used, app.nav.cur_ned);
        app.sched.cost_est_period = app_nav_est_cost();
        stepped = true;
    }
    if (stepped) {
        const uint32_t c_out = app_ticks();
        if (app.sched.roll_fn != NULL) { /* the roll row's demand, latched with the step's tau */
            app.sched.roll_fn(app.sched.roll_ctx, app.nav.roll, app.nav.rollspeed);
        }
        app_output();
        app.sched.cost_alloc = app_ticks() - c_out;
        app.sched.cost_io = c_decode + app.sched.cost_io_acc;
        app.sched.cost_io_acc = 0u;
        /* Every step's report, so that a PIL run sees the cost of each one;
         * its own cost counts in the next step's I/O. */
        if (app_tel_hz(TEL_MPC) > 0.0f &&
            auvmpc_hal_write_space(AUVMPC_HAL_STREAM_MAVLINK) >= MAVLINK_MAX_PACKET_LEN) {
            const uint32_t c_tel = app_ticks();
            app_send_mpc_status();
            app.sched.cost_io_acc += app_ticks() - c_tel;
        }
    } else {
        app_output();
    }
}

/* Trip the navigation failsafe: zero thrust (what was held kept for a recovery that loses nothing). */
static void app_failsafe_trip(void)
{
    app.sched.failsafe = true;
    /* what was held, for a recovery that loses nothing */
    memcpy(app.sched.fs_tau, app.sched.tau, sizeof app.sched.fs_tau);
    app.sched.fs_tau_enabled = app.sched.tau_enabled;
    app_zero_now();
    app_statustext(MAV_SEVERITY_CRITICAL, "failsafe: no navigation, thrust zero");
    app_send_heartbeat();
}

/* The navigation failsafe on the HAL (wall) clock: no ODOMETRY for
 * FS_NAV_TMO. Off when FS_NAV_CLK = 1 (lockstep: the host drives the
 * control clock, so a stalled host is not a navigation loss; silence is then
 * judged on the control clock, app_sched_on_odometry). */
static void app_failsafe_poll(uint64_t now)
{
    const uint64_t tmo = (uint64_t)(app_p(app.sched.idx_fs_tmo) * 1e6f);
    if (!app.nav.nav_seen || app.sched.failsafe || app_p(app.sched.idx_fs_clk) != 0.0f ||
        now - app.nav.nav_real_us <= tmo) {
        return;
    }
    app_failsafe_trip();
}

/* What an ODOMETRY asks of the scheduler (app_nav_event_t): the schedule's
 * restart on a clock that went back, the end of a wall-clock failsafe, the
 * control step; then (app_nav_after) the report of a refused solution and
 * the failsafe when the estimator has fused nothing for FS_NAV_TMO of control
 * clock (solutions held or refused: prediction for that long, then thrust
 * zero), ended by the next fused solution. */
static void app_sched_on_odometry(const app_nav_event_t *ev)
{
    app_nav_est_event_t est;
    if (!ev->accepted) {
        return;
    }
    if (ev->first) {
        app_hold_pose_here();
    }
    if (ev->clock_back) {
        app.sched.have_step = false;
        /* A trajectory started later on the old clock starts now on the new one. */
        app_modes_clock_back(app.nav.clock_us);
        app_statustext(MAV_SEVERITY_NOTICE, "navigation clock went back: schedule restarted");
    }
    if (app.sched.failsafe && !app.sched.fs_stale) {
        app_failsafe_recover(ev->nav_gap); /* the wall-clock failsafe: an ODOMETRY ends it */
    }
    app_sched_on_navigation(ev->c_in);
    /* After the command went out: the estimator fuses the solution and
     * prepares the estimate for the next control instant on the grid. */
    est = app_nav_after(app.sched.sched_us + (uint64_t)((float)app.sched.settings.ts * 1e6f + 0.5f));
    if (est.stale && !app.sched.failsafe) {
        app_failsafe_trip(); /* predicted for FS_NAV_TMO without a solution: thrust zero */
        app.sched.fs_stale = true;
    } else if (!est.stale && app.sched.failsafe && app.sched.fs_stale) {
        app.sched.fs_stale = false;
        app_failsafe_recover(UINT64_MAX); /* solutions again: the controller starts afresh */
    }
    if (est.rejected && !app.sched.est_rej_run) {
        app_statustext(MAV_SEVERITY_WARNING, "estimator: navigation solution refused");
    }
    if (est.fused_new) {
        app.sched.est_rej_run = est.rejected;
    }
}

static void app_dispatch(const mavlink_message_t *m)
{
    switch (m->msgid) {
    case MAVLINK_MSG_ID_ODOMETRY: {
        const app_nav_event_t ev = app_on_odometry(m);
        app_sched_on_odometry(&ev);
        break;
    }
    case MAVLINK_MSG_ID_AUVMPC_WATER_CURRENT:
        app_on_water_current(m);
        break;
    case MAVLINK_MSG_ID_PARAM_REQUEST_LIST:
        app_on_param_request_list(m);
        break;
    case MAVLINK_MSG_ID_PARAM_REQUEST_READ:
        app_on_param_request_read(m);
        break;
    case MAVLINK_MSG_ID_PARAM_SET:
        if (app_on_param_set(m)) { /* a value checked and in force: the controller takes it or it is put back */
            app_param_set_done(app.par.set_res == (uint8_t)AUVMPC_PARAM_OK && app_apply_settings());
        }
        break;
    case MAVLINK_MSG_ID_MISSION_COUNT:
        app_on_mission_count(m);
        break;
    case MAVLINK_MSG_ID_MISSION_ITEM_INT:
        app_on_mission_item_int(m);
        break;
    case MAVLINK_MSG_ID_MISSION_REQUEST_LIST:
        app_on_mission_request_list(m);
        break;
    case MAVLINK_MSG_ID_MISSION_REQUEST_INT: {
        mavlink_mission_request_int_t r;
        mavlink_msg_mission_request_int_decode(m, &r);
        app_on_mission_request(m, r.seq, r.target_system, r.target_component, r.mission_type);
        break;
    }
    case MAVLINK_MSG_ID_MISSION_REQUEST: {
        mavlink_mission_request_t r;
        mavlink_msg_mission_request_decode(m, &r);
        app_on_mission_request(m, r.seq, r.target_system, r.target_component, r.mission_type);
        break;
    }
    case MAVLINK_MSG_ID_MISSION_CLEAR_ALL:
        app_on_mission_clear_all(m);
        break;
    case MAVLINK_MSG_ID_MISSION_SET_CURRENT:
        app_on_mission_set_current(m);
        break;
    case MAVLINK_MSG_ID_COMMAND_LONG:
        app_on_command_long(m);
        break;
    case MAVLINK_MSG_ID_COMMAND_INT:
        app_on_command_int(m);
        break;
    case MAVLINK_MSG_ID_SET_MODE:
        app_on_set_mode(m);
        break;
    case MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED:
    case MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT: /* guided_target.h */
        app_on_set_position_target(m);
        break;
    case MAVLINK_MSG_ID_REQUEST_DATA_STREAM:
        app_on_request_data_stream(m);
        break;
    case MAVLINK_MSG_ID_MANUAL_CONTROL:
        app_on_manual_control(m);
        break;
    case MAVLINK_MSG_ID_SET_GPS_GLOBAL_ORIGIN:
        app_on_set_origin(m);
        break;
    case MAVLINK_MSG_ID_TIMESYNC:
        app_on_timesync(m);
        break;
    case MAVLINK_MSG_ID_SETUP_SIGNING:
        app_on_setup_signing(m);
        break;
    case MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL:
        app_on_ftp(m);
        break;
    default:
        break; /* known, valid and not for us (HEARTBEAT, MISSION_ACK, ...) */
    }
}

/* The events of a handled message the scheduler acts on: an arming
 * (app.modes.arms moved) starts the controller from rest, as the step after
 * it must (no warm start, no held increment from before). */
static void app_sched_after_message(void)
{
    if (app.modes.arms != app.sched.arms_seen) {
        app.sched.arms_seen = app.modes.arms;
        (void)auvmpc_controller_reset(&app.sched.controller, NULL, NULL);
    }
}

static void app_rx_poll(void)
{
    static uint8_t buf[APP_RX_CHUNK];
    unsigned chunk;
    for (chunk = 0; chunk < APP_RX_CHUNKS_PER_POLL; ++chunk) {
        const size_t n = auvmpc_hal_read(AUVMPC_HAL_STREAM_MAVLINK, buf, sizeof buf);
        size_t i;
        for (i = 0; i < n; ++i) {
            mavlink_message_t msg;
            mavlink_status_t st;
            const uint8_t r = mavlink_frame_char(APP_CHAN, buf[i], &msg, &st);
            if (r == MAVLINK_FRAMING_OK) {
                app.cnt.rx_frames++;
                app_dispatch(&msg);
                app_sched_after_message();
            } else if (r == MAVLINK_FRAMING_BAD_CRC) {
                if (mavlink_get_msg_entry(msg.msgid) == NULL) {
                    app.cnt.rx_unknown_id++;
                } else {
                    app.cnt.rx_bad_crc++;
                }
            } else if (r == MAVLINK_FRAMING_BAD_SIGNATURE) {
                app.cnt.rx_bad_signature++;
            }
        }
        if (n < sizeof buf) {
            break;
        }
    }
}

void auvmpc_app_poll(void)
{
    uint64_t now;
    app_rx_poll();
    now = auvmpc_hal_time_us();
    app_failsafe_poll(now);
    app_zero_repeat_poll(now);
    app_mission_upload_poll(now);
    app_manual_poll(now);
    app_param_stream_poll();
    app.sched.cost_io_acc += app_telemetry_poll(now); /* telemetry's cost counts in the next step's I/O */
}

void app_sched_init(void)
{
    auvmpc_vehicle_default(&app.sched.vehicle);
    app.sched.idx_use_cur = auvmpc_params_find("MPC_USE_CUR");
    app.sched.idx_fs_tmo = auvmpc_params_find("FS_NAV_TMO");
    app.sched.idx_fs_clk = auvmpc_params_find("FS_NAV_CLK");
    app_nav_init();
}
