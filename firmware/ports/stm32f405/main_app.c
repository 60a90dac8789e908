/*
 * main() of the auvmpc firmware on the stm32f405 board and the board's hooks
 * of the shared main loop (firmware/ports/common/fw_main.c): bring the board
 * up, say on the console what it found (clock tree or emulation), then run
 * the loop: the application and the DroneCAN thruster link, whose frames go
 * through the SLCAN implementation of hal.h's CAN seam on USART2, each poll
 * inside the SysTick poll watchdog's window, WFI between polls.
 *
 * The hooks every microcontroller board answers alike (the log and the
 * "shutdown" line on the console, USART3; the watchdog window; WFI; the
 * orderly stop) are firmware/ports/common/mcu_hooks.c's; this file keeps
 * main() and its clock report, the part's unique id, the emulation answer
 * and the bxCAN variant's driver service.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "app.h"
#include "board.h"
#include "fw_main.h"

void auvmpc_port_unique_id(uint8_t uid[16])
{
    auvmpc_board_unique_id(uid);
}

bool auvmpc_port_emulated(void)
{
    return auvmpc_board_emulated();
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
                                         ? "auvmpc: parameter storage in RAM at 0x2001F000 (emulation: the flash is ROM)\r\n"
                                         : "auvmpc: parameter storage in flash sectors 10 and 11\r\n");
    auvmpc_fw_run();
    return 0;
}
