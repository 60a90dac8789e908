/*
 * main() of the auvmpc firmware on the mps2-an386 board and the board's hooks
 * of the shared main loop (firmware/ports/common/fw_main.c): bring the board
 * up, then run the loop, which starts the application and polls it for
 * ever, sleeping (WFI) whenever no byte is waiting. SysTick wakes the loop every millisecond, so the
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
 * uavcan.equipment.esc.RawCommand per accepted ODOMETRY go out as CAN frames
 * through the SLCAN implementation of the seam (firmware/app/can_slcan.c) on
 * UART1 (hal.h's AUVMPC_HAL_STREAM_CAN is UART1 in hal_mps2.c), and
 * esc.Status / NodeStatus come in there (and feed the app's ESC telemetry,
 * AUVMPC_ESC_STATUS). The link is polled in the same
 * watchdog window as the application.
 *
 * The hooks every microcontroller board answers alike (the log and the
 * "shutdown" line on the console, UART2; the watchdog window; WFI; the
 * orderly stop) are firmware/ports/common/mcu_hooks.c's; this file keeps
 * main(), the board's unique id and its driver service.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "app.h"
#include "board.h"
#include "fw_main.h"

void auvmpc_port_unique_id(uint8_t uid[16])
{
    unsigned i;
    for (i = 0u; i < 16u; ++i) {
        uid[i] = 0u; /* the board has no unique id register: zeros, "not available" */
    }
}

void auvmpc_port_poll(void)
{
    /* the UARTs are interrupt driven: nothing to service */
}

int main(void)
{
    auvmpc_board_init();
    (void)auvmpc_board_console_write("auvmpc: mps2-an386 firmware up\r\n");
    auvmpc_fw_run();
    return 0;
}
