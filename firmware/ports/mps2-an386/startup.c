/*
 * Vector table of the mps2-an386 port. Reset, the fatal path (a private
 * fault stack, the report) and the system vectors are the shared Cortex-M
 * core's (firmware/ports/common/cortexm.c); this board adds its peripherals'
 * entries: the CMSDK UARTs' RX and TX interrupts, and every other interrupt
 * (timer 1 is the watchdog, AUVMPC_PORT_WATCHDOG_IRQ) into the fatal path,
 * which names it.
 */
#include <stdint.h>
#include <stddef.h>

#include "board.h"
#include "cortexm.h"
#include "mps2_an386_regs.h"
#include "port_internal.h"

extern uint32_t auvmpc_ld_stack_top; /* mps2_an386.ld */

/** The vector table with the board's AUVMPC_IRQ_COUNT (32) interrupts. */
typedef AUVMPC_CM_VECTOR_TABLE(AUVMPC_IRQ_COUNT) auvmpc_vector_table_t;

#define AUVMPC_F auvmpc_isr_fatal

__attribute__((section(".auvmpc_vectors"), used))
const auvmpc_vector_table_t auvmpc_vector_table = {
    &auvmpc_ld_stack_top,
    AUVMPC_CM_SYSTEM_VECTORS,
    {
        auvmpc_isr_uart0_rx, auvmpc_isr_uart0_tx, /* 0, 1 */
        auvmpc_isr_uart1_rx, auvmpc_isr_uart1_tx, /* 2, 3 */
        auvmpc_isr_uart2_rx, auvmpc_isr_uart2_tx, /* 4, 5 */
        AUVMPC_F, AUVMPC_F,                       /* 6, 7 */
        AUVMPC_F,                                 /* 8 timer 0 */
        AUVMPC_F,                                 /* 9 timer 1: the watchdog */
        AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, /* 10..15 */
        AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, /* 16..23 */
        AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F  /* 24..31 */
    }
};

void auvmpc_port_reset_early(void)
{
    /* nothing beyond .data and .bss on this board */
}
