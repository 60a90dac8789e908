/*
 * main() of the auvmpc firmware on the mps2-an386 board: bring the board up,
 * start the application, then poll it for ever, sleeping (WFI) whenever no
 * byte is waiting. SysTick wakes the loop every millisecond, so the
 * application's wall-clock work runs on time with no traffic.
 *
 * Each poll runs under the watchdog: a poll that does not return within
 * AUVMPC_PORT_POLL_TIMEOUT_US (a stuck solver, a runaway loop) is reported as
 * "AUVMPC-FAULT type=Watchdog" with the PC it was stuck at, and the board
 * halts, so a PIL run stops with a report instead of hanging silently. The
 * watchdog is off while the loop sleeps: waiting for the host is not a hang.
 */
#include "app.h"
#include "board.h"

/** Longest a single auvmpc_app_poll() may take: about 100 times a control
 *  step at the paper's sizes (under -icount shift=0, 1 us = 1000 instructions). */
#ifndef AUVMPC_PORT_POLL_TIMEOUT_US
#define AUVMPC_PORT_POLL_TIMEOUT_US 200000u
#endif

int main(void)
{
    auvmpc_board_init();
    (void)auvmpc_board_console_write("auvmpc: mps2-an386 firmware up\r\n");
    auvmpc_board_watchdog_start(AUVMPC_PORT_POLL_TIMEOUT_US);
    auvmpc_app_init();
    auvmpc_board_watchdog_stop();
    for (;;) {
        auvmpc_board_watchdog_start(AUVMPC_PORT_POLL_TIMEOUT_US);
        auvmpc_app_poll();
        auvmpc_board_watchdog_stop();
        auvmpc_board_idle();
    }
}
