/*
 * The firmware main loop shared by every board (see fw_main.h): the
 * composition that each port used to copy.
 */
#include "fw_main.h"

#include "app.h"

/* The DroneCAN thruster link: one RawCommand per ODOMETRY, over whichever
 * implementation of hal.h's CAN frame seam the board links. */
static auvmpc_can_link_t auvmpc_fw_link;

const auvmpc_can_link_t *auvmpc_fw_can_link(void)
{
    return &auvmpc_fw_link;
}

static void auvmpc_fw_start(void)
{
    auvmpc_port_watch_begin(AUVMPC_PORT_INIT_TIMEOUT_US);
    auvmpc_app_init();
    if (auvmpc_can_link_init(&auvmpc_fw_link) == AUVMPC_OK) {
        uint8_t uid[16];
        auvmpc_port_unique_id(uid);
        if (auvmpc_can_link_set_identity(&auvmpc_fw_link, (uint8_t)auvmpc_app_param("CAN_NODE_ID"),
                                         AUVMPC_APP_VERSION_MAJOR, AUVMPC_APP_VERSION_MINOR, uid) != AUVMPC_OK) {
            auvmpc_port_log("auvmpc-fw: CAN_NODE_ID out of range, the default DroneCAN node id kept");
        }
        if (auvmpc_can_link_set_vehicle(&auvmpc_fw_link, (int)auvmpc_app_param("VEHICLE")) != AUVMPC_OK) {
            auvmpc_port_log("auvmpc-fw: VEHICLE has no preset, the default layout kept");
        }
        if (auvmpc_roll_alloc_set_gains(&auvmpc_fw_link.roll, (auvmpc_real_t)auvmpc_app_param("ROLL_KP"),
                                        (auvmpc_real_t)auvmpc_app_param("ROLL_KD"),
                                        (auvmpc_real_t)auvmpc_app_param("ROLL_KMAX")) != AUVMPC_OK) {
            auvmpc_port_log("auvmpc-fw: ROLL_KP/KD/KMAX refused, the default roll gains kept");
        }
#ifdef AUVMPC_PORT_ESC_REPORTS_LATE
        /* the board's status path delivers esc.Status seconds late (QEMU's one-byte UART): no
         * automatic failed-thruster detection (docs/thrusters.md) */
        auvmpc_can_link_set_detection(&auvmpc_fw_link, false);
#elif defined(AUVMPC_PORT_MAY_BE_EMULATED)
        if (auvmpc_port_emulated()) {
            /* the same late reports under the emulator; the real part detects */
            auvmpc_can_link_set_detection(&auvmpc_fw_link, false);
        }
#endif
        auvmpc_app_set_actuator_sink(auvmpc_can_link_actuator, &auvmpc_fw_link);
        auvmpc_app_set_esc_source(auvmpc_can_link_esc_telemetry, &auvmpc_fw_link);
        auvmpc_app_set_health_source(auvmpc_can_link_health, &auvmpc_fw_link);
        auvmpc_app_set_thruster_word_sink(auvmpc_can_link_thruster_word, &auvmpc_fw_link);
        auvmpc_app_set_roll_sink(auvmpc_can_link_roll, &auvmpc_fw_link);
    } else {
        auvmpc_port_log("auvmpc-fw: CAN link init failed, thrusters not commanded");
    }
    auvmpc_port_watch_end();
}

void auvmpc_fw_run(void)
{
    auvmpc_fw_start();
    while (!auvmpc_port_stop_requested()) {
        auvmpc_port_watch_begin(AUVMPC_PORT_POLL_TIMEOUT_US);
        auvmpc_port_poll();
        auvmpc_app_poll();
        auvmpc_can_link_poll(&auvmpc_fw_link);
        auvmpc_port_watch_end();
        auvmpc_port_idle();
    }
    auvmpc_port_watch_begin(AUVMPC_PORT_POLL_TIMEOUT_US);
    auvmpc_app_shutdown();
    auvmpc_port_watch_end();
    auvmpc_port_stopped();
}
