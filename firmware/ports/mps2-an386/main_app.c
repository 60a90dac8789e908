/*
 * main() of the auvmpc firmware on the mps2-an386 board: bring the board up,
 * start the application, then poll it for ever, sleeping (WFI) whenever no
 * byte is waiting. SysTick wakes the loop every millisecond, so the
 * application's wall-clock work runs on time with no traffic.
 */
#include "app.h"
#include "board.h"

int main(void)
{
    auvmpc_board_init();
    (void)auvmpc_board_console_write("auvmpc: mps2-an386 firmware up\r\n");
    auvmpc_app_init();
    for (;;) {
        auvmpc_app_poll();
        auvmpc_board_idle();
    }
}
