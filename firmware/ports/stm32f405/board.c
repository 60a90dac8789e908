/*
 * Board services of the stm32f405 port: clock tree (with QEMU detected),
 * the poll watchdog on SysTick, IWDG, idle, unique id, and the board's parts
 * of the shared Cortex-M core (firmware/ports/common/cortexm.c: the SysTick
 * clock, stack measurement, the fatal report): its interrupt sources and its
 * guard zone. See board.h for the contracts and docs/firmware-stm32.md for
 * the choices.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "board.h"
#include "port_internal.h"
#include "stm32f405_regs.h"

extern uint32_t auvmpc_ld_stack_bottom;
extern uint32_t auvmpc_ld_stack_guard;

/** Bounded waits of the clock set-up, polls of the ready flag (HSE start-up
 *  is 2 ms at most on the part, far below this at 16 MHz). */
#define AUVMPC_CLOCK_WAIT_POLLS 500000u

static bool auvmpc_emulated;
static bool auvmpc_hse_failed;

/** Poll watchdog: deadline in SysTick periods (0: disarmed). */
static volatile uint32_t auvmpc_wd_deadline;

static void auvmpc_iwdg_kick(void)
{
    AUVMPC_IWDG_KR = AUVMPC_IWDG_KEY_RELOAD;
}

void auvmpc_port_systick(const uint32_t *frame, uint32_t exc_return)
{
    uint32_t now = ++auvmpc_cm_ticks;
    uint32_t deadline = auvmpc_wd_deadline;
    if (deadline != 0u && (int32_t)(now - deadline) >= 0) {
        auvmpc_board_fault_report("Watchdog", frame, exc_return);
    }
}

/* The clock tree of board.h. A real STM32F405 comes out of reset on the
 * 16 MHz HSI with HSION and HSIRDY set in RCC_CR; QEMU's netduinoplus2 maps
 * the RCC as an unimplemented device that reads 0. RCC_CR == 0 therefore
 * means emulation: QEMU already runs the core at 168 MHz and the HSE/PLL
 * ready flags would never rise, so the waits are skipped. */
static void auvmpc_board_clock_init(void)
{
    uint32_t n;
    if ((AUVMPC_RCC_CR & AUVMPC_RCC_CR_HSIRDY) == 0u) {
        auvmpc_emulated = true;
        return;
    }
    AUVMPC_RCC_APB1ENR |= AUVMPC_RCC_APB1ENR_PWR;
    AUVMPC_PWR_CR |= AUVMPC_PWR_CR_VOS; /* regulator scale 1: needed above 144 MHz */
    AUVMPC_RCC_CR |= AUVMPC_RCC_CR_HSEON;
    for (n = 0u; n < AUVMPC_CLOCK_WAIT_POLLS && (AUVMPC_RCC_CR & AUVMPC_RCC_CR_HSERDY) == 0u; ++n) {
    }
    if ((AUVMPC_RCC_CR & AUVMPC_RCC_CR_HSERDY) == 0u) {
        auvmpc_hse_failed = true; /* stay on the HSI: the console reports it */
        return;
    }
    /* VCO in = 8 MHz / M 8 = 1 MHz; VCO = x N 336 = 336 MHz; SYSCLK = / P 2 =
     * 168 MHz; USB/SDIO = / Q 7 = 48 MHz. */
    AUVMPC_RCC_PLLCFGR = 8u | (336u << 6) | (0u << 16) | AUVMPC_RCC_PLLCFGR_SRC_HSE | (7u << 24);
    AUVMPC_RCC_CR |= AUVMPC_RCC_CR_PLLON;
    /* Five wait states at 168 MHz and 2.7..3.6 V (RM0090 table 10), caches and
     * prefetch on, before the switch. */
    AUVMPC_FLASH_ACR = AUVMPC_FLASH_ACR_LATENCY_5WS | AUVMPC_FLASH_ACR_PRFTEN | AUVMPC_FLASH_ACR_ICEN |
                       AUVMPC_FLASH_ACR_DCEN;
    for (n = 0u; n < AUVMPC_CLOCK_WAIT_POLLS && (AUVMPC_FLASH_ACR & AUVMPC_FLASH_ACR_LATENCY_MASK) != 5u; ++n) {
    }
    /* AHB / 1, APB1 / 4 = 42 MHz, APB2 / 2 = 84 MHz. */
    AUVMPC_RCC_CFGR = AUVMPC_RCC_CFGR_PPRE1_DIV4 | AUVMPC_RCC_CFGR_PPRE2_DIV2;
    for (n = 0u; n < AUVMPC_CLOCK_WAIT_POLLS && (AUVMPC_RCC_CR & AUVMPC_RCC_CR_PLLRDY) == 0u; ++n) {
    }
    if ((AUVMPC_RCC_CR & AUVMPC_RCC_CR_PLLRDY) == 0u) {
        auvmpc_hse_failed = true;
        return;
    }
    AUVMPC_RCC_CFGR |= AUVMPC_RCC_CFGR_SW_PLL;
    for (n = 0u; n < AUVMPC_CLOCK_WAIT_POLLS && (AUVMPC_RCC_CFGR & AUVMPC_RCC_CFGR_SWS_MASK) != AUVMPC_RCC_CFGR_SWS_PLL;
         ++n) {
    }
}

/* IWDG: LSI about 32 kHz (17..47 kHz), prescaler /64 (PR 4) = 500 Hz,
 * reload 2000: about 4 s, at least 2.7 s: longer than a flash-store save
 * that erases a 128 KB sector (at most 2 s, the CPU stalled). Once started it
 * cannot be stopped; QEMU ignores these writes. */
static void auvmpc_board_iwdg_init(void)
{
    AUVMPC_IWDG_KR = AUVMPC_IWDG_KEY_UNLOCK;
    AUVMPC_IWDG_PR = 4u;
    AUVMPC_IWDG_RLR = 2000u;
    AUVMPC_IWDG_KR = AUVMPC_IWDG_KEY_RELOAD;
    AUVMPC_IWDG_KR = AUVMPC_IWDG_KEY_START;
}

void auvmpc_board_init(void)
{
    auvmpc_cm_fault_setup();
    auvmpc_board_clock_init();
    auvmpc_cm_stack_guard(); /* the 256 bytes below the main stack, the bottom of the CCM */
    auvmpc_cm_mpu_enable();
    auvmpc_cm_systick_start();

    auvmpc_port_uart_init();
    auvmpc_board_iwdg_init();
    __asm__ volatile("cpsie i" ::: "memory");
}

bool auvmpc_board_emulated(void)
{
    return auvmpc_emulated;
}

bool auvmpc_board_hse_failed(void)
{
    return auvmpc_hse_failed;
}

void auvmpc_board_idle(void)
{
    uint32_t mask = auvmpc_port_irq_save();
    auvmpc_iwdg_kick();
    if (auvmpc_port_uart_rx_pending() == 0) {
        __asm__ volatile("dsb\n\twfi" ::: "memory"); /* a pending interrupt wakes it even masked */
    }
    auvmpc_port_irq_restore(mask);
}

void auvmpc_board_watchdog_start(uint32_t timeout_us)
{
    uint32_t periods = timeout_us / 1000u + 2u; /* the current period may be almost over: one more */
    auvmpc_iwdg_kick();
    auvmpc_wd_deadline = 0u;
    if (periods > 0x7FFFFFFFu) {
        periods = 0x7FFFFFFFu;
    }
    auvmpc_wd_deadline = auvmpc_cm_ticks + periods;
    if (auvmpc_wd_deadline == 0u) {
        auvmpc_wd_deadline = 1u;
    }
}

uint32_t auvmpc_board_watchdog_hold(void)
{
    uint32_t deadline = auvmpc_wd_deadline;
    uint32_t left = 0u;
    auvmpc_wd_deadline = 0u;
    if (deadline != 0u) {
        left = (int32_t)(deadline - auvmpc_cm_ticks) > 0 ? deadline - auvmpc_cm_ticks : 1u;
    }
    auvmpc_iwdg_kick();
    return left;
}

void auvmpc_board_watchdog_release(uint32_t held)
{
    auvmpc_iwdg_kick();
    if (held != 0u) {
        uint32_t deadline = auvmpc_cm_ticks + held;
        auvmpc_wd_deadline = deadline != 0u ? deadline : 1u;
    }
}

void auvmpc_board_watchdog_stop(void)
{
    auvmpc_wd_deadline = 0u;
    auvmpc_iwdg_kick();
}

void auvmpc_board_unique_id(uint8_t uid[16])
{
    unsigned i;
    for (i = 0u; i < 16u; ++i) {
        uid[i] = 0u;
    }
    if (auvmpc_emulated) {
        return; /* QEMU maps nothing at the id's address: reading it faults */
    }
    for (i = 0u; i < 12u; ++i) {
        uid[i] = *(const volatile uint8_t *)(uintptr_t)(AUVMPC_UID_BASE + i);
    }
}

/* ---- the board's parts of the fatal path (cortexm.c) ---- */

/* The NVIC's lines off (after auvmpc_cm_quiet). */
void auvmpc_port_quiet(void)
{
    unsigned i;
    for (i = 0u; i < 3u; ++i) {
        AUVMPC_NVIC_ICER(i) = 0xFFFFFFFFu;
        AUVMPC_NVIC_ICPR(i) = 0xFFFFFFFFu;
    }
}

/* An overflow: a MemManage fault whose address lies in the guard below the stack. */
bool auvmpc_port_looks_like_overflow(uint32_t cfsr, uint32_t sp)
{
    (void)sp;
    return (cfsr & (1u << 7)) != 0u && AUVMPC_SCB_MMFAR >= (uint32_t)(uintptr_t)&auvmpc_ld_stack_guard &&
           AUVMPC_SCB_MMFAR < (uint32_t)(uintptr_t)&auvmpc_ld_stack_bottom;
}

void auvmpc_board_halt(void)
{
    auvmpc_cm_quiet();
    auvmpc_port_quiet();
    for (;;) {
        auvmpc_iwdg_kick(); /* an orderly stop is not a hang: WFI wakes for nothing, the IWDG would reset */
        __asm__ volatile("dsb\n\twfi" ::: "memory");
    }
}
