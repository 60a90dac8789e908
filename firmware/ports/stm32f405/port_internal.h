/**
 * @file port_internal.h
 * @brief Declarations shared by the files of the stm32f405 port (vector
 *        table, board services, USART driver). Not for the application.
 */
#ifndef AUVMPC_STM32_PORT_INTERNAL_H
#define AUVMPC_STM32_PORT_INTERNAL_H

#include <stdint.h>

/** Word the reset handler paints the free stack with. */
#define AUVMPC_PORT_STACK_PAINT 0xDEADBEEFu

/** Size of the private stack of the fatal path, 32-bit words (even). */
#define AUVMPC_PORT_FAULT_STACK_WORDS 256u

/** Interrupt priorities (upper four bits of the 8-bit field are implemented):
 *  SysTick, which carries the poll watchdog, pre-empts the USARTs. */
#define AUVMPC_PORT_PRIO_SYSTICK 0x00u
#define AUVMPC_PORT_PRIO_UART 0x40u

/** Exception handlers the vector table names. */
void auvmpc_isr_systick(void);
void auvmpc_isr_usart1(void);
void auvmpc_isr_usart2(void);
void auvmpc_isr_usart3(void);

/**
 * C part of the fatal path, entered from the naked stubs on the private
 * fault stack. Names the exception from IPSR (or "Watchdog" when the SysTick
 * handler found the poll watchdog expired) and reports it; never returns.
 */
__attribute__((noreturn)) void auvmpc_port_fatal(const uint32_t *frame, uint32_t exc_return);

/** C part of the SysTick handler: counts the millisecond and checks the poll
 *  watchdog; frame is the interrupted code's stacked frame. */
void auvmpc_port_systick(const uint32_t *frame, uint32_t exc_return);

/** Set up the three USARTs, their pins and interrupts (board.c calls it). */
void auvmpc_port_uart_init(void);

/** Whether any USART has received bytes waiting. */
int auvmpc_port_uart_rx_pending(void);

/** Polled output of the fatal path on one USART (bounded waits). */
void auvmpc_port_uart_put_polled(unsigned uart, const char *s, uint32_t len);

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

#endif /* AUVMPC_STM32_PORT_INTERNAL_H */
