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
#include "fw_main.h"

/** How long the shutdown waits for each UART to drain. */
#define AUVMPC_PORT_DRAIN_US 100000u

void auvmpc_port_log(const char *text)
{
    (void)auvmpc_board_console_write(text);
    (void)auvmpc_board_console_write("\r\n");
}

void auvmpc_port_unique_id(uint8_t uid[16])
{
    unsigned i;
    for (i = 0u; i < 16u; ++i) {
        uid[i] = 0u; /* the board has no unique id register: zeros, "not available" */
    }
}

void auvmpc_port_watch_begin(uint32_t timeout_us)
{
    auvmpc_board_watchdog_start(timeout_us);
}

void auvmpc_port_watch_end(void)
{
    auvmpc_board_watchdog_stop();
}

void auvmpc_port_poll(void)
{
    /* the UARTs are interrupt driven: nothing to service */
}

/* Whether the console has received the line "shutdown". */
bool auvmpc_port_stop_requested(void)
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

void auvmpc_port_idle(void)
{
    auvmpc_board_idle();
}

void auvmpc_port_stopped(void)
{
    unsigned u;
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
    auvmpc_fw_run();
    return 0;
}
