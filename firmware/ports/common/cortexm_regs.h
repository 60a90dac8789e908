/**
 * @file cortexm_regs.h
 * @brief The ARMv7-M core registers (system control block, SysTick, NVIC,
 *        MPU, FPU, DWT) every Cortex-M4F board of firmware/ports uses, as
 *        volatile lvalues; addresses from the ARMv7-M Architecture Reference
 *        Manual, B3. A board's own register header includes this one and
 *        adds its peripherals. Internal to the ports: the application sees
 *        board.h only.
 */
#ifndef AUVMPC_CORTEXM_REGS_H
#define AUVMPC_CORTEXM_REGS_H

#include <stdint.h>

/** One 32-bit memory-mapped register. */
#define AUVMPC_REG32(addr) (*(volatile uint32_t *)(uintptr_t)(addr))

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
#define AUVMPC_SYST_CSR_CLKSOURCE (1u << 2) /* processor clock */
/** SysTick is a 24-bit down counter. */
#define AUVMPC_SYST_MASK 0x00FFFFFFu

/** NVIC set-enable, clear-enable, clear-pending words of interrupts 32n..32n+31. */
#define AUVMPC_NVIC_ISER(n) AUVMPC_REG32(0xE000E100u + 4u * (uint32_t)(n))
#define AUVMPC_NVIC_ICER(n) AUVMPC_REG32(0xE000E180u + 4u * (uint32_t)(n))
#define AUVMPC_NVIC_ICPR(n) AUVMPC_REG32(0xE000E280u + 4u * (uint32_t)(n))
/** Priority byte of external interrupt n (the upper bits implemented). */
#define AUVMPC_NVIC_IPR(n) (*(volatile uint8_t *)(uintptr_t)(0xE000E400u + (uint32_t)(n)))

#define AUVMPC_MPU_CTRL   AUVMPC_REG32(0xE000ED94u)
#define AUVMPC_MPU_RNR    AUVMPC_REG32(0xE000ED98u)
#define AUVMPC_MPU_RBAR   AUVMPC_REG32(0xE000ED9Cu)
#define AUVMPC_MPU_RASR   AUVMPC_REG32(0xE000EDA0u)

#define AUVMPC_DWT_CTRL   AUVMPC_REG32(0xE0001000u)
#define AUVMPC_DWT_CYCCNT AUVMPC_REG32(0xE0001004u)

#endif /* AUVMPC_CORTEXM_REGS_H */
