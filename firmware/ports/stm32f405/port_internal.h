/**
 * @file port_internal.h
 * @brief Declarations shared by the files of the stm32f405 port (vector
 *        table, board services, USART driver) beyond the shared Cortex-M
 *        core's (cortexm.h). Not for the application.
 */
#ifndef AUVMPC_STM32_PORT_INTERNAL_H
#define AUVMPC_STM32_PORT_INTERNAL_H

#include <stdint.h>

#include "cortexm.h"

/** Interrupt priorities (upper four bits of the 8-bit field are implemented):
 *  SysTick, which carries the poll watchdog, pre-empts the USARTs. */
#define AUVMPC_PORT_PRIO_SYSTICK 0x00u
#define AUVMPC_PORT_PRIO_UART 0x40u

/** Exception handlers the vector table names. */
void auvmpc_isr_usart1(void);
void auvmpc_isr_usart2(void);
void auvmpc_isr_usart3(void);

/** C part of the SysTick handler: counts the millisecond and checks the poll
 *  watchdog; frame is the interrupted code's stacked frame. */
void auvmpc_port_systick(const uint32_t *frame, uint32_t exc_return);

#endif /* AUVMPC_STM32_PORT_INTERNAL_H */
