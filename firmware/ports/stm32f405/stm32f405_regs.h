/**
 * @file stm32f405_regs.h
 * @brief The registers of the STM32F405 (RM0090) and of the Cortex-M4 core
 *        (ARMv7-M) that the stm32f405 port touches, as volatile lvalues.
 *        Only what the port uses; every address is from RM0090's memory map
 *        (section 2.3) or the ARMv7-M architecture manual.
 */
#ifndef AUVMPC_STM32F405_REGS_H
#define AUVMPC_STM32F405_REGS_H

#include <stdint.h>

#include "cortexm_regs.h" /* the Cortex-M4 core's registers */

#define AUVMPC_REG(addr) AUVMPC_REG32(addr)

/* ---- RCC (RM0090 section 7.3) ---- */
#define AUVMPC_RCC_BASE 0x40023800u
#define AUVMPC_RCC_CR      AUVMPC_REG(AUVMPC_RCC_BASE + 0x00u)
#define AUVMPC_RCC_PLLCFGR AUVMPC_REG(AUVMPC_RCC_BASE + 0x04u)
#define AUVMPC_RCC_CFGR    AUVMPC_REG(AUVMPC_RCC_BASE + 0x08u)
#define AUVMPC_RCC_AHB1ENR AUVMPC_REG(AUVMPC_RCC_BASE + 0x30u)
#define AUVMPC_RCC_APB1ENR AUVMPC_REG(AUVMPC_RCC_BASE + 0x40u)
#define AUVMPC_RCC_APB2ENR AUVMPC_REG(AUVMPC_RCC_BASE + 0x44u)
#define AUVMPC_RCC_CSR     AUVMPC_REG(AUVMPC_RCC_BASE + 0x74u)
#define AUVMPC_RCC_CR_HSION (1u << 0)
#define AUVMPC_RCC_CR_HSIRDY (1u << 1)
#define AUVMPC_RCC_CR_HSEON (1u << 16)
#define AUVMPC_RCC_CR_HSERDY (1u << 17)
#define AUVMPC_RCC_CR_PLLON (1u << 24)
#define AUVMPC_RCC_CR_PLLRDY (1u << 25)
#define AUVMPC_RCC_PLLCFGR_SRC_HSE (1u << 22)
#define AUVMPC_RCC_CFGR_SW_PLL 0x2u
#define AUVMPC_RCC_CFGR_SWS_MASK (0x3u << 2)
#define AUVMPC_RCC_CFGR_SWS_PLL (0x2u << 2)
#define AUVMPC_RCC_CFGR_PPRE1_DIV4 (0x5u << 10)
#define AUVMPC_RCC_CFGR_PPRE2_DIV2 (0x4u << 13)
#define AUVMPC_RCC_AHB1ENR_GPIOA (1u << 0)
#define AUVMPC_RCC_AHB1ENR_GPIOB (1u << 1)
#define AUVMPC_RCC_AHB1ENR_CCMDATARAM (1u << 20)
#define AUVMPC_RCC_APB1ENR_USART2 (1u << 17)
#define AUVMPC_RCC_APB1ENR_USART3 (1u << 18)
#define AUVMPC_RCC_APB1ENR_CAN1 (1u << 25)
#define AUVMPC_RCC_APB1ENR_PWR (1u << 28)
#define AUVMPC_RCC_APB2ENR_USART1 (1u << 4)
#define AUVMPC_RCC_CSR_IWDGRSTF (1u << 29)
#define AUVMPC_RCC_CSR_RMVF (1u << 24)

/* ---- Flash interface (RM0090 section 3.9) ---- */
#define AUVMPC_FLASH_ACR AUVMPC_REG(0x40023C00u)
#define AUVMPC_FLASH_ACR_LATENCY_5WS 5u
#define AUVMPC_FLASH_ACR_PRFTEN (1u << 8)
#define AUVMPC_FLASH_ACR_ICEN (1u << 9)
#define AUVMPC_FLASH_ACR_DCEN (1u << 10)
#define AUVMPC_FLASH_ACR_LATENCY_MASK 0x7u

/* ---- PWR (RM0090 section 5.4): regulator scale 1 for 168 MHz ---- */
#define AUVMPC_PWR_CR AUVMPC_REG(0x40007000u)
#define AUVMPC_PWR_CR_VOS (1u << 14)

/* ---- GPIO (RM0090 section 8.4) ---- */
#define AUVMPC_GPIOA_BASE 0x40020000u
#define AUVMPC_GPIOB_BASE 0x40020400u
#define AUVMPC_GPIO_MODER(b) AUVMPC_REG((b) + 0x00u)
#define AUVMPC_GPIO_PUPDR(b) AUVMPC_REG((b) + 0x0Cu)
#define AUVMPC_GPIO_AFRL(b)  AUVMPC_REG((b) + 0x20u)
#define AUVMPC_GPIO_AFRH(b)  AUVMPC_REG((b) + 0x24u)

/* ---- USART (RM0090 section 30.6) ---- */
#define AUVMPC_USART1_BASE 0x40011000u /* APB2; QEMU netduinoplus2: first -serial, IRQ 37 */
#define AUVMPC_USART2_BASE 0x40004400u /* APB1; second -serial, IRQ 38 */
#define AUVMPC_USART3_BASE 0x40004800u /* APB1; third -serial, IRQ 39 */
#define AUVMPC_IRQ_USART1 37u
#define AUVMPC_IRQ_USART2 38u
#define AUVMPC_IRQ_USART3 39u
#define AUVMPC_IRQ_COUNT 82u
#define AUVMPC_USART_SR(b)  AUVMPC_REG((b) + 0x00u)
#define AUVMPC_USART_DR(b)  AUVMPC_REG((b) + 0x04u)
#define AUVMPC_USART_BRR(b) AUVMPC_REG((b) + 0x08u)
#define AUVMPC_USART_CR1(b) AUVMPC_REG((b) + 0x0Cu)
#define AUVMPC_USART_CR2(b) AUVMPC_REG((b) + 0x10u)
#define AUVMPC_USART_CR3(b) AUVMPC_REG((b) + 0x14u)
#define AUVMPC_USART_SR_ORE (1u << 3)
#define AUVMPC_USART_SR_RXNE (1u << 5)
#define AUVMPC_USART_SR_TXE (1u << 7)
#define AUVMPC_USART_CR1_RE (1u << 2)
#define AUVMPC_USART_CR1_TE (1u << 3)
#define AUVMPC_USART_CR1_RXNEIE (1u << 5)
#define AUVMPC_USART_CR1_TXEIE (1u << 7)
#define AUVMPC_USART_CR1_UE (1u << 13)

/* ---- bxCAN (RM0090 section 32.9): the driver's register block ---- */
#define AUVMPC_CAN1_BASE 0x40006400u

/* ---- IWDG (RM0090 section 19.4) ---- */
#define AUVMPC_IWDG_KR  AUVMPC_REG(0x40003000u)
#define AUVMPC_IWDG_PR  AUVMPC_REG(0x40003004u)
#define AUVMPC_IWDG_RLR AUVMPC_REG(0x40003008u)
#define AUVMPC_IWDG_SR  AUVMPC_REG(0x4000300Cu)
#define AUVMPC_IWDG_KEY_UNLOCK 0x5555u
#define AUVMPC_IWDG_KEY_RELOAD 0xAAAAu
#define AUVMPC_IWDG_KEY_START 0xCCCCu

/* ---- Unique device id (RM0090 section 39.1), 96 bits ---- */
#define AUVMPC_UID_BASE 0x1FFF7A10u

#endif /* AUVMPC_STM32F405_REGS_H */
