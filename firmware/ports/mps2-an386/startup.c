/*
 * Vector table and reset handler of the mps2-an386 port.
 *
 * Reset: enable the FPU (CPACR) before any C code may touch it, copy .data
 * from its load address in code memory, clear .bss, paint the main stack for
 * auvmpc_board_stack_used(), call main(). main() returning is reported as a
 * fault.
 *
 * Every exception the port does not service (the faults, NMI, unexpected
 * interrupts, and the watchdog timer) enters one naked stub that switches to
 * a private fault stack (the main stack may be the very thing that broke) and
 * calls auvmpc_port_fatal() with the stacked frame; that names the exception
 * from IPSR and reports it through auvmpc_board_fault_report(), which halts.
 */
#include <stdint.h>
#include <stddef.h>

#include "board.h"
#include "mps2_an386_regs.h"
#include "port_internal.h"

/* Symbols of the linker script (mps2_an386.ld). Only their addresses matter. */
extern uint32_t auvmpc_ld_stack_bottom;
extern uint32_t auvmpc_ld_stack_top;
extern uint32_t auvmpc_ld_data_load;
extern uint32_t auvmpc_ld_data_start;
extern uint32_t auvmpc_ld_data_end;
extern uint32_t auvmpc_ld_bss_start;
extern uint32_t auvmpc_ld_bss_end;

int main(void);

void auvmpc_isr_reset(void);
void auvmpc_isr_fatal(void);

/** Private stack of the fatal path, 8-byte aligned as AAPCS requires. */
uint64_t auvmpc_port_fault_stack[AUVMPC_PORT_FAULT_STACK_WORDS / 2u];

typedef void (*auvmpc_vector_t)(void);

/** Layout of the ARMv7-M vector table: initial SP, then 15 system and
 *  AUVMPC_IRQ_COUNT external exception vectors. */
typedef struct {
    uint32_t *initial_sp;
    auvmpc_vector_t system[15];
    auvmpc_vector_t irq[AUVMPC_IRQ_COUNT];
} auvmpc_vector_table_t;

#define AUVMPC_F auvmpc_isr_fatal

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

/* Copy and clear with volatile stores so that the compiler does not turn the
 * loops into library calls before the C environment exists. */
__attribute__((used, noreturn))
void auvmpc_isr_reset(void)
{
    volatile uint32_t *dst;
    const volatile uint32_t *src;
    uint32_t sp;

    AUVMPC_SCB_CPACR |= AUVMPC_CPACR_CP10_CP11;
    __asm__ volatile("dsb\n\tisb" ::: "memory");

    src = &auvmpc_ld_data_load;
    for (dst = &auvmpc_ld_data_start; dst < &auvmpc_ld_data_end; ++dst, ++src) {
        *dst = *src;
    }
    for (dst = &auvmpc_ld_bss_start; dst < &auvmpc_ld_bss_end; ++dst) {
        *dst = 0u;
    }

    /* Paint the unused part of the stack, up to (not including) the current
     * SP: nothing below SP is live while interrupts are still off. */
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (dst = &auvmpc_ld_stack_bottom; (uint32_t)(uintptr_t)dst < sp; ++dst) {
        *dst = AUVMPC_PORT_STACK_PAINT;
    }

    (void)main();
    auvmpc_board_fault_report("MainReturned", NULL, 0u);
}

/* Naked: no prologue may touch the (possibly broken) stack. r0 = the frame
 * the hardware stacked (MSP or PSP per EXC_RETURN bit 2), r1 = EXC_RETURN,
 * then SP = top of the private fault stack. */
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
