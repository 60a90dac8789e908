/**
 * @file port_internal.h
 * @brief Declarations shared by the files of the mps2-an386 port (vector
 *        table, board services, UART driver) beyond the shared Cortex-M
 *        core's (cortexm.h). Not for the application.
 */
#ifndef AUVMPC_PORT_INTERNAL_H
#define AUVMPC_PORT_INTERNAL_H

#include <stdint.h>

#include "cortexm.h"
#include "mps2_an386_regs.h"

/** Interrupt priorities (upper bits of the 8-bit field): the watchdog
 *  pre-empts everything, the UARTs and SysTick share one level. */
#define AUVMPC_PORT_PRIO_WATCHDOG 0x00u
#define AUVMPC_PORT_PRIO_UART 0x40u
#define AUVMPC_PORT_PRIO_SYSTICK 0x40u

/** The watchdog's interrupt (CMSDK timer 1): the fatal path reports it as
 *  "Watchdog" (cortexm.c). */
#define AUVMPC_PORT_WATCHDOG_IRQ AUVMPC_IRQ_TIMER1

/** Exception handlers the vector table names. */
void auvmpc_isr_uart0_rx(void);
void auvmpc_isr_uart0_tx(void);
void auvmpc_isr_uart1_rx(void);
void auvmpc_isr_uart1_tx(void);
void auvmpc_isr_uart2_rx(void);
void auvmpc_isr_uart2_tx(void);

#endif /* AUVMPC_PORT_INTERNAL_H */
