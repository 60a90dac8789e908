/*
 * main() of the auvmpc firmware on the stm32f405 board and the board's hooks
 * of the shared main loop (firmware/ports/common/fw_main.c): bring the board
 * up, say on the console what it found (clock tree or emulation), then run
 * the loop: the application and the DroneCAN thruster link, whose frames go
 * through the SLCAN implementation of hal.h's CAN seam on USART2, each poll
 * inside the SysTick poll watchdog's window, WFI between polls.
 *
 * Shutdown request: the line "shutdown" on the console (USART3) stops the
 * application in order (zero thrust, STATUSTEXT, disarm), drains the
 * USARTs, prints "auvmpc-fw: stopped" and halts; the QEMU runner sends it on
 * SIGTERM/SIGINT, as on the mps2-an386 board.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "app.h"
#include "board.h"
#include "fw_main.h"

/** How long the shutdown waits for each USART to drain. */
#define AUVMPC_PORT_DRAIN_US 100000u

void auvmpc_port_log(const char *text)
{
    (void)auvmpc_board_console_write(text);
    (void)auvmpc_board_console_write("\r\n");
}

void auvmpc_port_unique_id(uint8_t uid[16])
{
    auvmpc_board_unique_id(uid);
}

bool auvmpc_port_emulated(void)
{
    return auvmpc_board_emulated();
}

void auvmpc_port_watch_begin(uint32_t timeout_us)
{
    auvmpc_board_watchdog_start(timeout_us);
}

void auvmpc_port_watch_end(void)
{
    auvmpc_board_watchdog_stop();
}

/* The stm32f405-can variant: bxCAN on CAN1 carries the thruster link
 * (can_bxcan.c implements hal.h's CAN frame seam); it is started on the
 * first iteration, when the node id (CAN_NODE_ID) is known, and polled on
 * every one. The plain stm32f405 image has the SLCAN seam on USART2 and
 * nothing to poll. */
void auvmpc_port_poll(void)
{
#ifdef AUVMPC_BOARD_BXCAN
    static bool started;
    if (!started) {
        started = true;
        if (!auvmpc_board_can_start((uint8_t)auvmpc_app_param("CAN_NODE_ID"))) {
            auvmpc_port_log("auvmpc: bxCAN did not start (no clock, no transceiver or a bus stuck dominant): "
                            "thrusters not commanded");
        }
    }
    auvmpc_board_can_poll();
#endif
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
    (void)auvmpc_board_console_write("auvmpc: stm32f405 firmware up\r\n");
    if (auvmpc_board_emulated()) {
        (void)auvmpc_board_console_write("auvmpc: no RCC (emulation): clock tree skipped, core at 168 MHz\r\n");
    } else if (auvmpc_board_hse_failed()) {
        (void)auvmpc_board_console_write("auvmpc: HSE or PLL did not start: running on the 16 MHz HSI\r\n");
    } else {
        (void)auvmpc_board_console_write("auvmpc: 168 MHz from HSE 8 MHz (PLL), APB1 42 MHz, APB2 84 MHz\r\n");
    }
    (void)auvmpc_board_console_write(auvmpc_board_emulated()
                                         ? "auvmpc: parameter storage is RAM only (emulation: the flash is ROM)\r\n"
                                         : "auvmpc: parameter storage in flash sectors 10 and 11\r\n");
    auvmpc_fw_run();
    return 0;
}
