/*
 * Vector table of the stm32f405 port, its early reset step and its SysTick
 * stub. Reset, the fatal path (a private fault stack, the report) and the
 * system vectors are the shared Cortex-M core's
 * (firmware/ports/common/cortexm.c); this board adds its peripherals'
 * entries (the three USARTs; every other interrupt into the fatal path), the
 * CCM's clock and its zero-initialised section before .data and .bss, and a
 * SysTick stub that passes the interrupted frame to the poll watchdog's check.
 */
#include <stdint.h>
#include <stddef.h>

#include "board.h"
#include "cortexm.h"
#include "port_internal.h"
#include "stm32f405_regs.h"

/* Symbols of the linker script (stm32f405.ld). Only their addresses matter. */
extern uint32_t auvmpc_ld_stack_top;
extern uint32_t auvmpc_ld_ccm_bss_start;
extern uint32_t auvmpc_ld_ccm_bss_end;

/** The vector table with the STM32F405's 82 interrupts (RM0090 table 61). */
typedef AUVMPC_CM_VECTOR_TABLE(AUVMPC_IRQ_COUNT) auvmpc_vector_table_t;

#define AUVMPC_F auvmpc_isr_fatal
#define AUVMPC_F8 AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F

__attribute__((section(".auvmpc_vectors"), used))
const auvmpc_vector_table_t auvmpc_vector_table = {
    &auvmpc_ld_stack_top,
    AUVMPC_CM_SYSTEM_VECTORS,
    {
        AUVMPC_F8, AUVMPC_F8, AUVMPC_F8, AUVMPC_F8,      /* 0..31 */
        AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, /* 32..36 */
        auvmpc_isr_usart1,                               /* 37 USART1 */
        auvmpc_isr_usart2,                               /* 38 USART2 */
        auvmpc_isr_usart3,                               /* 39 USART3 */
        AUVMPC_F8, AUVMPC_F8, AUVMPC_F8, AUVMPC_F8, AUVMPC_F8, /* 40..79 */
        AUVMPC_F, AUVMPC_F                               /* 80, 81 */
    }
};

/* Turn on the CCM's clock (on by default; kept explicit) and clear its
 * zero-initialised section, with volatile stores (no library call before the
 * C environment exists). */
void auvmpc_port_reset_early(void)
{
    volatile uint32_t *dst;
    AUVMPC_RCC_AHB1ENR |= AUVMPC_RCC_AHB1ENR_CCMDATARAM;
    for (dst = &auvmpc_ld_ccm_bss_start; dst < &auvmpc_ld_ccm_bss_end; ++dst) {
        *dst = 0u;
    }
}

/* SysTick: the C handler gets the interrupted frame (for the watchdog's
 * report) and returns normally. */
__attribute__((naked, used))
void auvmpc_isr_systick(void)
{
    __asm__ volatile(
        AUVMPC_CM_ASM_FRAME_ARGS
        "push {r1, lr}\n\t"
        "bl auvmpc_port_systick\n\t"
        "pop {r1, pc}\n\t");
}
