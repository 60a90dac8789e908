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

/** One 32-bit memory-mapped register. */
#define AUVMPC_REG32(addr) (*(volatile uint32_t *)(uintptr_t)(addr))

/** Main system clock of the FPGA image: CPU, SysTick (processor clock) and APB. */
#define AUVMPC_SYSCLK_HZ 25000000u

/* ---- System Control Block, SysTick, NVIC, MPU, FPU (ARMv7-M ARM, B3) ---- */
#define AUVMPC_SCB_ICSR   AUVMPC_REG32(0xE000ED04u)
#define AUVMPC_SCB_VTOR   AUVMPC_REG32(0xE000ED08u)
#define AUVMPC_SCB_AIRCR  AUVMPC_REG32(0xE000ED0Cu)
#define AUVMPC_SCB_SCR    AUVMPC_REG32(0xE000ED10u)
#define AUVMPC_SCB_CCR    AUVMPC_REG32(0xE000ED14u)
#define AUVMPC_SCB_SHPR3  AUVMPC_REG32(0xE000ED20u)
#define AUVMPC_SCB_SHCSR  AUVMPC_REG32(0xE000ED24u)
#define AUVMPC_SCB_CFSR   AUVMPC_REG32(0xE000ED28u)
#define AUVMPC_SCB_HFSR   AUVMPC_REG32(0xE000ED2Cu)
#define AUVMPC_SCB_MMFAR  AUVMPC_REG32(0xE000ED34u)
#define AUVMPC_SCB_BFAR   AUVMPC_REG32(0xE000ED38u)
#define AUVMPC_SCB_CPACR  AUVMPC_REG32(0xE000ED88u)
#define AUVMPC_SCB_DEMCR  AUVMPC_REG32(0xE000EDFCu)
#define AUVMPC_FPU_FPCCR  AUVMPC_REG32(0xE000EF34u)

#define AUVMPC_ICSR_PENDSTSET     (1u << 26)
#define AUVMPC_SHCSR_MEMFAULTENA  (1u << 16)
#define AUVMPC_SHCSR_BUSFAULTENA  (1u << 17)
#define AUVMPC_SHCSR_USGFAULTENA  (1u << 18)
#define AUVMPC_CCR_DIV_0_TRP      (1u << 4)
#define AUVMPC_CCR_STKALIGN       (1u << 9)
#define AUVMPC_CPACR_CP10_CP11    (0xFu << 20)
#define AUVMPC_DEMCR_TRCENA       (1u << 24)

#define AUVMPC_SYST_CSR   AUVMPC_REG32(0xE000E010u)
#define AUVMPC_SYST_RVR   AUVMPC_REG32(0xE000E014u)
#define AUVMPC_SYST_CVR   AUVMPC_REG32(0xE000E018u)
#define AUVMPC_SYST_CSR_ENABLE    (1u << 0)
#define AUVMPC_SYST_CSR_TICKINT   (1u << 1)
#define AUVMPC_SYST_CSR_CLKSOURCE (1u << 2)
/** SysTick is a 24-bit down counter. */
#define AUVMPC_SYST_MASK 0x00FFFFFFu

#define AUVMPC_NVIC_ISER0 AUVMPC_REG32(0xE000E100u)
#define AUVMPC_NVIC_ICER0 AUVMPC_REG32(0xE000E180u)
#define AUVMPC_NVIC_ICPR0 AUVMPC_REG32(0xE000E280u)
/** Interrupt priority byte of external interrupt n (8 bits, 3 implemented on QEMU's M4). */
#define AUVMPC_NVIC_IPR(n) (*(volatile uint8_t *)(uintptr_t)(0xE000E400u + (uint32_t)(n)))

#define AUVMPC_MPU_CTRL   AUVMPC_REG32(0xE000ED94u)
#define AUVMPC_MPU_RNR    AUVMPC_REG32(0xE000ED98u)
#define AUVMPC_MPU_RBAR   AUVMPC_REG32(0xE000ED9Cu)
#define AUVMPC_MPU_RASR   AUVMPC_REG32(0xE000EDA0u)

#define AUVMPC_DWT_CTRL   AUVMPC_REG32(0xE0001000u)
#define AUVMPC_DWT_CYCCNT AUVMPC_REG32(0xE0001004u)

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
