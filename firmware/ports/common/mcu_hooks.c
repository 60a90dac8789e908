/*
 * The hooks of the shared main loop (fw_main.h) that every microcontroller
 * board answers the same way, over its board.h: the log and the stop
 * request on the console UART, the poll watchdog around each section, WFI
 * as idle, and the orderly stop (drain the UARTs, say "auvmpc-fw: stopped",
 * halt). A board's main_app.c keeps main(), its unique id and its driver
 * service (auvmpc_port_poll).
 *
 * Shutdown request: the line "shutdown" on the console stops the
 * application in order (auvmpc_app_shutdown: zero thrust, STATUSTEXT,
 * disarm); tools/qemu_run.py sends it on SIGTERM/SIGINT, as the POSIX port
 * acts on those signals.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "board.h"
#include "fw_main.h"

/** How long the shutdown waits for each UART to drain. */
#define AUVMPC_PORT_DRAIN_US 100000u

void auvmpc_port_log(const char *text)
{
    (void)auvmpc_board_console_write(text);
    (void)auvmpc_board_console_write("\r\n");
}

void auvmpc_port_watch_begin(uint32_t timeout_us)
{
    auvmpc_board_watchdog_start(timeout_us);
}

void auvmpc_port_watch_end(void)
{
    auvmpc_board_watchdog_stop();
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
