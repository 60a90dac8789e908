/*
 * main() of the auvmpc firmware on the mps2-an386 board: bring the board up,
 * start the application, then poll it for ever, sleeping (WFI) whenever no
 * byte is waiting. SysTick wakes the loop every millisecond, so the
 * application's wall-clock work runs on time with no traffic.
 *
 * The boot runs under the watchdog with AUVMPC_PORT_INIT_TIMEOUT_US; each
 * poll runs under it too: a poll that does not return within
 * AUVMPC_PORT_POLL_TIMEOUT_US (a stuck solver, a runaway loop) is reported as
 * "AUVMPC-FAULT type=Watchdog" with the PC it was stuck at, and the board
 * halts, so a PIL run stops with a report instead of hanging silently. The
 * watchdog is off while the loop sleeps: waiting for the host is not a hang.
 *
 * The DroneCAN thruster link (firmware/app/can_link.h) is the app's actuator
 * sink, as in the POSIX port: the allocation tau -> 8 thrusters and one
 * uavcan.equipment.esc.RawCommand per accepted ODOMETRY go out as SLCAN on
 * UART1 (hal.h's AUVMPC_HAL_STREAM_CAN is UART1 in hal_mps2.c), and
 * esc.Status / NodeStatus come in there (and feed the app's ESC telemetry,
 * AUVMPC_ESC_STATUS). The link is polled in the same
 * watchdog window as the application.
 *
 * Shutdown request: the line "shutdown" on the console (UART2) stops the
 * application in order (auvmpc_app_shutdown: zero thrust, STATUSTEXT,
 * disarm), lets the UARTs drain, prints "auvmpc-fw: stopped" and halts.
 * tools/qemu_run.py sends it on SIGTERM/SIGINT, as the POSIX port acts on
 * those signals.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "app.h"
#include "board.h"
#include "can_link.h"

/** Longest a single auvmpc_app_poll() may take: about 100 times a control
 *  step at the paper's sizes (under -icount shift=0, 1 us = 1000 instructions). */
#ifndef AUVMPC_PORT_POLL_TIMEOUT_US
#define AUVMPC_PORT_POLL_TIMEOUT_US 200000u
#endif

/** Longest the boot may take (application and CAN link init: storage load,
 *  parameter checks, the controller's first build), under its own watchdog
 *  window: it is not a poll, and a build with a short poll watchdog (the
 *  stuck-solver test's) must still boot. */
#ifndef AUVMPC_PORT_INIT_TIMEOUT_US
#define AUVMPC_PORT_INIT_TIMEOUT_US 200000u
#endif

/** How long the shutdown waits for each UART to drain. */
#define AUVMPC_PORT_DRAIN_US 100000u

/* The DroneCAN thruster link on UART1: one RawCommand per ODOMETRY. */
static auvmpc_can_link_t auvmpc_port_can_link;

/* Whether the console has received the line "shutdown". */
static bool auvmpc_port_shutdown_requested(void)
{
    static const char word[] = "shutdown";
    static size_t matched;
    static bool line_start = true;
    uint8_t buf[16];
    size_t n = auvmpc_board_uart_read(AUVMPC_BOARD_UART_CONSOLE, buf, sizeof buf);
    size_t i;
    for (i = 0u; i < n; ++i) {
        char c = (char)buf[i];
        if (c == '\r' || c == '\n') {
            if (matched == sizeof word - 1u) {
                return true;
            }
            matched = 0u;
            line_start = true;
        } else if (line_start && matched < sizeof word - 1u && c == word[matched]) {
            ++matched;
        } else {
            matched = 0u;
            line_start = false;
        }
    }
    return false;
}

static void auvmpc_port_shutdown(void)
{
    unsigned u;
    auvmpc_board_watchdog_start(AUVMPC_PORT_POLL_TIMEOUT_US);
    auvmpc_app_shutdown();
    auvmpc_board_watchdog_stop();
    for (u = 0u; u < (unsigned)AUVMPC_BOARD_UART_COUNT; ++u) {
        (void)auvmpc_board_uart_flush((auvmpc_board_uart_t)u, AUVMPC_PORT_DRAIN_US);
    }
    (void)auvmpc_board_console_write("auvmpc-fw: stopped\r\n");
    (void)auvmpc_board_uart_flush(AUVMPC_BOARD_UART_CONSOLE, AUVMPC_PORT_DRAIN_US);
    auvmpc_board_halt();
}

int main(void)
{
    auvmpc_board_init();
    (void)auvmpc_board_console_write("auvmpc: mps2-an386 firmware up\r\n");
    auvmpc_board_watchdog_start(AUVMPC_PORT_INIT_TIMEOUT_US);
    auvmpc_app_init();
    if (auvmpc_can_link_init(&auvmpc_port_can_link) == AUVMPC_OK) {
        static const uint8_t no_uid[16] = {0}; /* the board has no unique id register: zeros, "not available" */
        (void)auvmpc_can_link_set_identity(&auvmpc_port_can_link, (uint8_t)auvmpc_app_param("CAN_NODE_ID"),
                                           AUVMPC_APP_VERSION_MAJOR, AUVMPC_APP_VERSION_MINOR, no_uid);
        (void)auvmpc_can_link_set_vehicle(&auvmpc_port_can_link, (int)auvmpc_app_param("VEHICLE"));
        /* the UART's esc.Status reach the detector seconds late under QEMU: no automatic detection */
        auvmpc_can_link_set_detection(&auvmpc_port_can_link, false);
        auvmpc_app_set_actuator_sink(auvmpc_can_link_actuator, &auvmpc_port_can_link);
        auvmpc_app_set_esc_source(auvmpc_can_link_esc_telemetry, &auvmpc_port_can_link);
        auvmpc_app_set_health_source(auvmpc_can_link_health, &auvmpc_port_can_link);
    } else {
        (void)auvmpc_board_console_write("auvmpc: CAN link init failed, thrusters not commanded\r\n");
    }
    auvmpc_board_watchdog_stop();
    for (;;) {
        auvmpc_board_watchdog_start(AUVMPC_PORT_POLL_TIMEOUT_US);
        auvmpc_app_poll();
        auvmpc_can_link_poll(&auvmpc_port_can_link);
        auvmpc_board_watchdog_stop();
        if (auvmpc_port_shutdown_requested()) {
            auvmpc_port_shutdown();
        }
        auvmpc_board_idle();
    }
}
