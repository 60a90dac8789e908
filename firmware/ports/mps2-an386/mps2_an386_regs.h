/**
 * @file mps2_an386_regs.h
 * @brief Register map of the parts of the MPS2 AN386 board (Cortex-M4F) that
 *        the port uses, as QEMU's mps2-an386 machine models them
 *        (hw/arm/mps2.c: SYSCLK 25 MHz, CMSDK APB UARTs 0..4, APB timers).
 *
 * Internal to firmware/ports/mps2-an386/: the application sees board.h only.
 */
#ifndef AUVMPC_MPS2_AN386_REGS_H
#define AUVMPC_MPS2_AN386_REGS_H

#include <stdint.h>

#include "cortexm_regs.h"

/** Main system clock of the FPGA image: CPU, SysTick (processor clock) and APB. */
#define AUVMPC_SYSCLK_HZ 25000000u

/* The core's registers are cortexm_regs.h's; the port names the NVIC's first
 * word (its 32 interrupts) directly. */
#define AUVMPC_NVIC_ISER0 AUVMPC_NVIC_ISER(0u)
#define AUVMPC_NVIC_ICER0 AUVMPC_NVIC_ICER(0u)
#define AUVMPC_NVIC_ICPR0 AUVMPC_NVIC_ICPR(0u)

/* ---- CMSDK APB UART (ARM DDI0479C, 4.3) ---- */
#define AUVMPC_UART0_BASE 0x40004000u
#define AUVMPC_UART1_BASE 0x40005000u
#define AUVMPC_UART2_BASE 0x40006000u
#define AUVMPC_UART_DATA(b)      AUVMPC_REG32((b) + 0x00u)
#define AUVMPC_UART_STATE(b)     AUVMPC_REG32((b) + 0x04u)
#define AUVMPC_UART_CTRL(b)      AUVMPC_REG32((b) + 0x08u)
#define AUVMPC_UART_INTSTATUS(b) AUVMPC_REG32((b) + 0x0Cu)
#define AUVMPC_UART_BAUDDIV(b)   AUVMPC_REG32((b) + 0x10u)
#define AUVMPC_UART_STATE_TXFULL  (1u << 0)
#define AUVMPC_UART_STATE_RXFULL  (1u << 1)
#define AUVMPC_UART_STATE_TXOVR   (1u << 2)
#define AUVMPC_UART_STATE_RXOVR   (1u << 3)
#define AUVMPC_UART_CTRL_TX_EN    (1u << 0)
#define AUVMPC_UART_CTRL_RX_EN    (1u << 1)
#define AUVMPC_UART_CTRL_TX_INTEN (1u << 2)
#define AUVMPC_UART_CTRL_RX_INTEN (1u << 3)
#define AUVMPC_UART_INT_TX        (1u << 0)
#define AUVMPC_UART_INT_RX        (1u << 1)
/** External interrupt numbers (hw/arm/mps2.c, AN385/AN386): RX = 2k, TX = 2k+1. */
#define AUVMPC_IRQ_UART0_RX 0u
#define AUVMPC_IRQ_UART0_TX 1u
#define AUVMPC_IRQ_UART1_RX 2u
#define AUVMPC_IRQ_UART1_TX 3u
#define AUVMPC_IRQ_UART2_RX 4u
#define AUVMPC_IRQ_UART2_TX 5u

/* ---- CMSDK APB timer (ARM DDI0479C, 4.4) ---- */
#define AUVMPC_TIMER1_BASE 0x40001000u
#define AUVMPC_TIMER_CTRL(b)      AUVMPC_REG32((b) + 0x00u)
#define AUVMPC_TIMER_VALUE(b)     AUVMPC_REG32((b) + 0x04u)
#define AUVMPC_TIMER_RELOAD(b)    AUVMPC_REG32((b) + 0x08u)
#define AUVMPC_TIMER_INTCLEAR(b)  AUVMPC_REG32((b) + 0x0Cu)
#define AUVMPC_TIMER_CTRL_EN      (1u << 0)
#define AUVMPC_TIMER_CTRL_IRQEN   (1u << 3)
#define AUVMPC_IRQ_TIMER1 9u

/** Number of external interrupts of the AN385/AN386 image. */
#define AUVMPC_IRQ_COUNT 32u

#endif /* AUVMPC_MPS2_AN386_REGS_H */
