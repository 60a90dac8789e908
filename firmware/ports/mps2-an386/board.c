/*
 * Board services of the mps2-an386 port: bring-up, idle, parameter storage,
 * the watchdog, and the board's parts of the shared Cortex-M core
 * (firmware/ports/common/cortexm.c: the SysTick clock, stack measurement,
 * the fatal report): its SysTick handler, its interrupt sources, its guard
 * zone, its polled UART output. See board.h for the contracts and
 * docs/firmware-m4.md for the measurements behind the choices.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "board.h"
#include "mps2_an386_regs.h"
#include "port_internal.h"

extern uint32_t auvmpc_ld_stack_bottom;
extern uint32_t auvmpc_ld_stack_guard;

/** The parameter area: an address from the linker script, not a section, so
 *  that QEMU leaves it as it was (zero at power-up, or preloaded) and a warm
 *  reset keeps it. */
extern uint8_t auvmpc_ld_storage_start[];
extern uint8_t auvmpc_ld_storage_size[];
#define auvmpc_storage auvmpc_ld_storage_start

/** Reload value of the armed watchdog (0: disarmed). */
static uint32_t auvmpc_watchdog_reload;

void auvmpc_isr_systick(void)
{
    auvmpc_cm_ticks++;
}

/* Stack overflow protection with the MPU (PRIVDEFENA keeps the default map
 * everywhere else):
 *   region 0: no access to the 256-byte guard at the bottom of the stack
 *             region (0x20000000), so that an overflow faults (MemManage)
 *             instead of running into what lies below;
 *   region 1: no access to the 1 MiB below it (0x1FF00000..0x1FFFFFFF): QEMU
 *             maps that range as an unimplemented device, whose accesses do
 *             not fault, so a frame larger than the guard (a big local array)
 *             would otherwise step over it and run on silently. */
#define AUVMPC_MPU_LOW_BASE 0x1FF00000u
static void auvmpc_board_stack_guard(void)
{
    uint32_t guard = (uint32_t)(uintptr_t)&auvmpc_ld_stack_guard;
    auvmpc_cm_stack_guard();
    if (guard == AUVMPC_MPU_LOW_BASE + 0x00100000u) {
        AUVMPC_MPU_RNR = 1u;
        AUVMPC_MPU_RBAR = AUVMPC_MPU_LOW_BASE;
        /* XN | AP=000 | SIZE=19 (2^20 = 1 MiB) | ENABLE */
        AUVMPC_MPU_RASR = (1u << 28) | (19u << 1) | 1u;
    }
    auvmpc_cm_mpu_enable();
}

/* Whether a fault looks like a stack overflow: the faulting data address or
 * the stacked SP lies below the stack region, in the MPU's no-access zone. */
bool auvmpc_port_looks_like_overflow(uint32_t cfsr, uint32_t sp)
{
    uint32_t bottom = (uint32_t)(uintptr_t)&auvmpc_ld_stack_bottom;
    bool mmar_valid = (cfsr & (1u << 7)) != 0u;
    uint32_t mmfar = AUVMPC_SCB_MMFAR;
    if (mmar_valid && mmfar >= AUVMPC_MPU_LOW_BASE && mmfar < bottom) {
        return true;
    }
    return sp >= AUVMPC_MPU_LOW_BASE && sp < bottom;
}

void auvmpc_board_init(void)
{
    if ((uintptr_t)auvmpc_ld_storage_size != AUVMPC_BOARD_STORAGE_SIZE) {
        auvmpc_board_fault_report("StorageLayout", NULL, 0u); /* linker script and board.h disagree */
    }
    auvmpc_cm_fault_setup();
    auvmpc_board_stack_guard();
    auvmpc_cm_systick_start(); /* processor clock, 1 ms period, wrap interrupt */

    /* Watchdog timer: configured, not running. */
    AUVMPC_TIMER_CTRL(AUVMPC_TIMER1_BASE) = 0u;
    AUVMPC_TIMER_INTCLEAR(AUVMPC_TIMER1_BASE) = 1u;
    AUVMPC_NVIC_IPR(AUVMPC_IRQ_TIMER1) = (uint8_t)AUVMPC_PORT_PRIO_WATCHDOG;
    AUVMPC_NVIC_ICPR0 = 1u << AUVMPC_IRQ_TIMER1;
    AUVMPC_NVIC_ISER0 = 1u << AUVMPC_IRQ_TIMER1;

    auvmpc_port_uart_init();
    __asm__ volatile("cpsie i" ::: "memory");
}

void auvmpc_board_idle(void)
{
    uint32_t mask = auvmpc_port_irq_save();
    if (auvmpc_port_uart_rx_pending() == 0) {
        /* WFI wakes on a pending interrupt even with PRIMASK set, so a byte
         * that arrived after the check is not slept through. */
        __asm__ volatile("dsb\n\twfi" ::: "memory");
    }
    auvmpc_port_irq_restore(mask);
}

auvmpc_err_t auvmpc_board_storage_read(size_t offset, void *buf, size_t len)
{
    size_t i;
    uint8_t *out = (uint8_t *)buf;
    if (buf == NULL && len > 0u) {
        return AUVMPC_ERR_NULL;
    }
    if (offset > AUVMPC_BOARD_STORAGE_SIZE || len > AUVMPC_BOARD_STORAGE_SIZE - offset) {
        return AUVMPC_ERR_DIMENSION;
    }
    for (i = 0u; i < len; ++i) {
        out[i] = auvmpc_storage[offset + i];
    }
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_board_storage_write(size_t offset, const void *buf, size_t len)
{
    size_t i;
    const uint8_t *in = (const uint8_t *)buf;
    if (buf == NULL && len > 0u) {
        return AUVMPC_ERR_NULL;
    }
    if (offset > AUVMPC_BOARD_STORAGE_SIZE || len > AUVMPC_BOARD_STORAGE_SIZE - offset) {
        return AUVMPC_ERR_DIMENSION;
    }
    for (i = 0u; i < len; ++i) {
        auvmpc_storage[offset + i] = in[i];
    }
    return AUVMPC_OK;
}

void auvmpc_board_watchdog_start(uint32_t timeout_us)
{
    const uint32_t per_us = AUVMPC_BOARD_CYCLE_HZ / 1000000u;
    if (timeout_us < 1u) {
        timeout_us = 1u;
    }
    if (timeout_us > UINT32_MAX / per_us) {
        timeout_us = UINT32_MAX / per_us;
    }
    auvmpc_watchdog_reload = timeout_us * per_us;
    AUVMPC_TIMER_CTRL(AUVMPC_TIMER1_BASE) = 0u;
    AUVMPC_TIMER_INTCLEAR(AUVMPC_TIMER1_BASE) = 1u;
    AUVMPC_TIMER_RELOAD(AUVMPC_TIMER1_BASE) = auvmpc_watchdog_reload;
    AUVMPC_TIMER_VALUE(AUVMPC_TIMER1_BASE) = auvmpc_watchdog_reload;
    AUVMPC_TIMER_CTRL(AUVMPC_TIMER1_BASE) = AUVMPC_TIMER_CTRL_EN | AUVMPC_TIMER_CTRL_IRQEN;
}

void auvmpc_board_watchdog_kick(void)
{
    if (auvmpc_watchdog_reload != 0u) {
        AUVMPC_TIMER_VALUE(AUVMPC_TIMER1_BASE) = auvmpc_watchdog_reload;
    }
}

void auvmpc_board_watchdog_stop(void)
{
    AUVMPC_TIMER_CTRL(AUVMPC_TIMER1_BASE) = 0u;
    AUVMPC_TIMER_INTCLEAR(AUVMPC_TIMER1_BASE) = 1u;
    auvmpc_watchdog_reload = 0u;
}

/* ---- the board's parts of the fatal path (cortexm.c) ---- */

/* Polled output: enable the transmitter (the fault may come before
 * auvmpc_board_init) and wait a bounded time for each byte. */
void auvmpc_port_uart_put_polled(unsigned uart, const char *s, uint32_t len)
{
    static const uint32_t bases[AUVMPC_BOARD_UART_COUNT] = {
        AUVMPC_UART0_BASE, AUVMPC_UART1_BASE, AUVMPC_UART2_BASE
    };
    uint32_t base;
    uint32_t i;
    uint32_t spin;
    if (uart >= (unsigned)AUVMPC_BOARD_UART_COUNT) {
        return;
    }
    base = bases[uart];
    AUVMPC_UART_BAUDDIV(base) = 217u;
    AUVMPC_UART_CTRL(base) = AUVMPC_UART_CTRL_TX_EN;
    for (i = 0u; i < len; ++i) {
        for (spin = 0u; spin < 100000u; ++spin) {
            if ((AUVMPC_UART_STATE(base) & AUVMPC_UART_STATE_TXFULL) == 0u) {
                break;
            }
        }
        AUVMPC_UART_DATA(base) = (uint8_t)s[i];
    }
}

/* The board's interrupt sources off (after auvmpc_cm_quiet), so that WFI sleeps for good. */
void auvmpc_port_quiet(void)
{
    AUVMPC_TIMER_CTRL(AUVMPC_TIMER1_BASE) = 0u;
    AUVMPC_NVIC_ICER0 = 0xFFFFFFFFu;
    AUVMPC_NVIC_ICPR0 = 0xFFFFFFFFu;
}

void auvmpc_board_halt(void)
{
    auvmpc_cm_quiet();
    auvmpc_port_quiet();
    for (;;) {
        __asm__ volatile("dsb\n\twfi" ::: "memory");
    }
}
