/**
 * @file port_internal.h
 * @brief Declarations shared by the files of the mps2-an386 port (vector
 *        table, board services, UART driver). Not for the application.
 */
#ifndef AUVMPC_PORT_INTERNAL_H
#define AUVMPC_PORT_INTERNAL_H

#include <stdint.h>

/** Word the reset handler paints the free stack with. */
#define AUVMPC_PORT_STACK_PAINT 0xDEADBEEFu

/** Size of the private stack of the fatal path, 32-bit words (even). */
#define AUVMPC_PORT_FAULT_STACK_WORDS 256u

/** Interrupt priorities (upper bits of the 8-bit field): the watchdog
 *  pre-empts everything, the UARTs and SysTick share one level. */
#define AUVMPC_PORT_PRIO_WATCHDOG 0x00u
#define AUVMPC_PORT_PRIO_UART 0x40u
#define AUVMPC_PORT_PRIO_SYSTICK 0x40u

/** Exception handlers the vector table names. */
void auvmpc_isr_systick(void);
void auvmpc_isr_uart0_rx(void);
void auvmpc_isr_uart0_tx(void);
void auvmpc_isr_uart1_rx(void);
void auvmpc_isr_uart1_tx(void);
void auvmpc_isr_uart2_rx(void);
void auvmpc_isr_uart2_tx(void);

/**
 * C part of the fatal path, entered from the naked stub on the private fault
 * stack. Names the exception from IPSR and reports it; never returns.
 * @param frame       the stacked r0 r1 r2 r3 r12 lr pc xpsr (may be invalid
 *                    after a stacking fault: checked before it is read).
 * @param exc_return  the handler's EXC_RETURN.
 */
__attribute__((noreturn)) void auvmpc_port_fatal(const uint32_t *frame, uint32_t exc_return);

/** Set up the three UARTs and their interrupts (board.c calls it). */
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

#endif /* AUVMPC_PORT_INTERNAL_H */
