/*
 * Vector table and reset handler of the stm32f405 port.
 *
 * Reset: enable the FPU (CPACR) before any C code may touch it, turn on the
 * CCM's clock (on by default; kept explicit), copy .data from flash, clear
 * .bss and the CCM's zero-initialised section, paint the main stack for
 * auvmpc_board_stack_used(), call main(). main() returning is a fault.
 *
 * Every exception the port does not service (the faults, NMI, unexpected
 * interrupts) enters one naked stub that switches to a private fault stack
 * and calls auvmpc_port_fatal() with the stacked frame. SysTick has its own
 * stub that passes the interrupted frame to the poll watchdog's check.
 */
#include <stdint.h>
#include <stddef.h>

#include "board.h"
#include "port_internal.h"
#include "stm32f405_regs.h"

/* Symbols of the linker script (stm32f405.ld). Only their addresses matter. */
extern uint32_t auvmpc_ld_stack_bottom;
extern uint32_t auvmpc_ld_stack_top;
extern uint32_t auvmpc_ld_data_load;
extern uint32_t auvmpc_ld_data_start;
extern uint32_t auvmpc_ld_data_end;
extern uint32_t auvmpc_ld_bss_start;
extern uint32_t auvmpc_ld_bss_end;
extern uint32_t auvmpc_ld_ccm_bss_start;
extern uint32_t auvmpc_ld_ccm_bss_end;

int main(void);

void auvmpc_isr_reset(void);
void auvmpc_isr_fatal(void);

/** Private stack of the fatal path, 8-byte aligned as AAPCS requires. */
uint64_t auvmpc_port_fault_stack[AUVMPC_PORT_FAULT_STACK_WORDS / 2u];

typedef void (*auvmpc_vector_t)(void);

/** ARMv7-M vector table: initial SP, 15 system vectors, the STM32F405's 82
 *  interrupts (RM0090 table 61). */
typedef struct {
    uint32_t *initial_sp;
    auvmpc_vector_t system[15];
    auvmpc_vector_t irq[AUVMPC_IRQ_COUNT];
} auvmpc_vector_table_t;

#define AUVMPC_F auvmpc_isr_fatal
#define AUVMPC_F8 AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F

__attribute__((section(".auvmpc_vectors"), used))
const auvmpc_vector_table_t auvmpc_vector_table = {
    &auvmpc_ld_stack_top,
    {
        auvmpc_isr_reset, /*  1 Reset */
        AUVMPC_F,         /*  2 NMI */
        AUVMPC_F,         /*  3 HardFault */
        AUVMPC_F,         /*  4 MemManage */
        AUVMPC_F,         /*  5 BusFault */
        AUVMPC_F,         /*  6 UsageFault */
        AUVMPC_F, AUVMPC_F, AUVMPC_F, AUVMPC_F, /* 7..10 reserved */
        AUVMPC_F,         /* 11 SVCall */
        AUVMPC_F,         /* 12 DebugMonitor */
        AUVMPC_F,         /* 13 reserved */
        AUVMPC_F,         /* 14 PendSV */
        auvmpc_isr_systick /* 15 SysTick */
    },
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

/* Copy and clear with volatile stores so that the compiler does not turn the
 * loops into library calls before the C environment exists. */
__attribute__((used, noreturn))
void auvmpc_isr_reset(void)
{
    volatile uint32_t *dst;
    const volatile uint32_t *src;
    uint32_t sp;

    AUVMPC_SCB_CPACR |= AUVMPC_CPACR_CP10_CP11;
    AUVMPC_RCC_AHB1ENR |= AUVMPC_RCC_AHB1ENR_CCMDATARAM;
    __asm__ volatile("dsb\n\tisb" ::: "memory");

    src = &auvmpc_ld_data_load;
    for (dst = &auvmpc_ld_data_start; dst < &auvmpc_ld_data_end; ++dst, ++src) {
        *dst = *src;
    }
    for (dst = &auvmpc_ld_bss_start; dst < &auvmpc_ld_bss_end; ++dst) {
        *dst = 0u;
    }
    for (dst = &auvmpc_ld_ccm_bss_start; dst < &auvmpc_ld_ccm_bss_end; ++dst) {
        *dst = 0u;
    }
    /* Paint the unused stack, up to (not including) the current SP. */
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (dst = &auvmpc_ld_stack_bottom; (uint32_t)(uintptr_t)dst < sp; ++dst) {
        *dst = AUVMPC_PORT_STACK_PAINT;
    }

    (void)main();
    auvmpc_board_fault_report("MainReturned", NULL, 0u);
}

/* Naked: no prologue may touch the (possibly broken) stack. r0 = the stacked
 * frame (MSP or PSP per EXC_RETURN bit 2), r1 = EXC_RETURN, then SP = top of
 * the private fault stack. */
__attribute__((naked, used))
void auvmpc_isr_fatal(void)
{
    __asm__ volatile(
        "tst lr, #4\n\t"
        "ite eq\n\t"
        "mrseq r0, msp\n\t"
        "mrsne r0, psp\n\t"
        "mov r1, lr\n\t"
        "ldr r2, =auvmpc_port_fault_stack + %c0\n\t"
        "mov sp, r2\n\t"
        "b auvmpc_port_fatal\n\t"
        ".ltorg"
        :
        : "i"(AUVMPC_PORT_FAULT_STACK_WORDS * 4u));
}

/* SysTick: the C handler gets the interrupted frame (for the watchdog's
 * report) and returns normally. */
__attribute__((naked, used))
void auvmpc_isr_systick(void)
{
    __asm__ volatile(
        "tst lr, #4\n\t"
        "ite eq\n\t"
        "mrseq r0, msp\n\t"
        "mrsne r0, psp\n\t"
        "mov r1, lr\n\t"
        "push {r1, lr}\n\t"
        "bl auvmpc_port_systick\n\t"
        "pop {r1, pc}\n\t");
}
