/**
 * @file cortexm.h
 * @brief The Cortex-M4F core every microcontroller board of firmware/ports
 *        shares (cortexm.c): reset, the fatal path and its report, the
 *        SysTick clock extended to 64 bits, the MPU stack guard, stack
 *        measurement; and the hooks a board gives it. Internal to the ports.
 *
 * A board's files: its vector table (startup.c, with AUVMPC_CM_SYSTEM_VECTORS
 * and its peripherals' entries), its bring-up, drivers and watchdog
 * (board.c, the UART driver), its storage (hal_<board>.c). cortexm.c is
 * compiled with the board's include directory first, so it reads the
 * board's board.h (AUVMPC_BOARD_CYCLE_HZ, the stream enum) and
 * port_internal.h (AUVMPC_PORT_PRIO_SYSTICK, AUVMPC_PORT_WATCHDOG_IRQ).
 *
 * The linker script of a board defines auvmpc_ld_stack_bottom/_top/_guard,
 * auvmpc_ld_data_load/_start/_end and auvmpc_ld_bss_start/_end.
 */
#ifndef AUVMPC_CORTEXM_H
#define AUVMPC_CORTEXM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/** Word the reset handler paints the free stack with. */
#define AUVMPC_PORT_STACK_PAINT 0xDEADBEEFu

/** Size of the private stack of the fatal path, 32-bit words (even). */
#define AUVMPC_PORT_FAULT_STACK_WORDS 256u

/** Exception handlers of cortexm.c the vector tables name. */
void auvmpc_isr_reset(void);
void auvmpc_isr_fatal(void);
/** The board's SysTick handler (board.c or startup.c). */
void auvmpc_isr_systick(void);

typedef void (*auvmpc_vector_t)(void);

/** The ARMv7-M vector table's layout with a board's n external interrupts:
 *  initial SP, the 15 system vectors, the interrupts. */
#define AUVMPC_CM_VECTOR_TABLE(n)       \
    struct {                            \
        uint32_t *initial_sp;           \
        auvmpc_vector_t system[15];     \
        auvmpc_vector_t irq[n];         \
    }

/** The first instructions of a naked exception stub: r0 = the frame the
 *  hardware stacked (MSP or PSP per EXC_RETURN bit 2), r1 = EXC_RETURN. */
#define AUVMPC_CM_ASM_FRAME_ARGS \
    "tst lr, #4\n\t"            \
    "ite eq\n\t"                \
    "mrseq r0, msp\n\t"         \
    "mrsne r0, psp\n\t"         \
    "mov r1, lr\n\t"

/** The 15 system vectors after the initial SP (ARMv7-M B1.5.3): reset, every
 *  fault, NMI and unused exception into the fatal path, SysTick the board's. */
#define AUVMPC_CM_SYSTEM_VECTORS                                                                        \
    {                                                                                                   \
        auvmpc_isr_reset,                                      /*  1 Reset */                         \
        auvmpc_isr_fatal,                                      /*  2 NMI */                           \
        auvmpc_isr_fatal,                                      /*  3 HardFault */                     \
        auvmpc_isr_fatal,                                      /*  4 MemManage */                     \
        auvmpc_isr_fatal,                                      /*  5 BusFault */                      \
        auvmpc_isr_fatal,                                      /*  6 UsageFault */                    \
        auvmpc_isr_fatal, auvmpc_isr_fatal, auvmpc_isr_fatal, auvmpc_isr_fatal, /* 7..10 reserved */ \
        auvmpc_isr_fatal,                                      /* 11 SVCall */                        \
        auvmpc_isr_fatal,                                      /* 12 DebugMonitor */                  \
        auvmpc_isr_fatal,                                      /* 13 reserved */                      \
        auvmpc_isr_fatal,                                      /* 14 PendSV */                        \
        auvmpc_isr_systick                                     /* 15 SysTick */                       \
    }

/** Milliseconds (SysTick periods) since auvmpc_cm_systick_start(): the
 *  board's SysTick handler adds one per interrupt. */
extern volatile uint32_t auvmpc_cm_ticks;

/**
 * C part of the fatal path, entered from auvmpc_isr_fatal on the private
 * fault stack: names the exception from IPSR ("Watchdog" for the board's
 * AUVMPC_PORT_WATCHDOG_IRQ when it has one) and reports it; never returns.
 * @param frame       the stacked r0 r1 r2 r3 r12 lr pc xpsr (may be invalid
 *                    after a stacking fault: checked before it is read).
 * @param exc_return  the handler's EXC_RETURN.
 */
__attribute__((noreturn)) void auvmpc_port_fatal(const uint32_t *frame, uint32_t exc_return);

/** Separate MemManage, BusFault and UsageFault handlers (CFSR then says which
 *  one it was), trap integer division by zero, 8-byte stacking. O(1). */
void auvmpc_cm_fault_setup(void);

/** MPU region 0: no access to the 256-byte guard at auvmpc_ld_stack_guard,
 *  so that a stack overflow faults (MemManage). The MPU is not enabled yet. */
void auvmpc_cm_stack_guard(void);

/** Enable the MPU with the default map elsewhere (PRIVDEFENA). O(1). */
void auvmpc_cm_mpu_enable(void);

/** SysTick on the processor clock, 1 ms period (AUVMPC_BOARD_CYCLE_HZ / 1000),
 *  wrap interrupt at AUVMPC_PORT_PRIO_SYSTICK; the clock runs from here. */
void auvmpc_cm_systick_start(void);

/** Every interrupt source off but the board's: PRIMASK set, SysTick off. */
void auvmpc_cm_quiet(void);

/* ---- what each board provides to the core ---- */

/** Right after the FPU is on in reset, before .data and .bss: the board's
 *  own memories (a clock to turn on, a section to clear). No C globals yet. */
void auvmpc_port_reset_early(void);

/** After auvmpc_cm_quiet() on the fatal path and in halt: the board's
 *  interrupt sources off (NVIC, its timers). */
void auvmpc_port_quiet(void);

/** Whether a fault looks like a stack overflow (the board's guard zone). */
bool auvmpc_port_looks_like_overflow(uint32_t cfsr, uint32_t sp);

/** Polled output of the fatal path on one stream of board.h (bounded waits;
 *  the rings and interrupts are not trusted any more). */
void auvmpc_port_uart_put_polled(unsigned uart, const char *s, uint32_t len);

/** Set up the board's UARTs and their interrupts (board.c calls it). */
void auvmpc_port_uart_init(void);

/** Whether any UART has received bytes waiting (in its ring or its data register). */
int auvmpc_port_uart_rx_pending(void);

/** Save PRIMASK and mask interrupts; returns the saved value. */
static inline uint32_t auvmpc_port_irq_save(void)
{
    uint32_t primask;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
    return primask;
}

/** Restore a PRIMASK saved by auvmpc_port_irq_save(). */
static inline void auvmpc_port_irq_restore(uint32_t primask)
{
    __asm__ volatile("msr primask, %0" ::"r"(primask) : "memory");
}

#endif /* AUVMPC_CORTEXM_H */
