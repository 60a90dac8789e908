/*
 * Board services of the mps2-an386 port: bring-up, the SysTick clock,
 * idle, parameter storage, stack measurement, the watchdog and the fatal
 * report. See board.h for the contracts and docs/firmware-m4.md for the
 * measurements behind the choices.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "board.h"
#include "fmt.h"
#include "mps2_an386_regs.h"
#include "port_internal.h"

extern uint32_t auvmpc_ld_stack_bottom;
extern uint32_t auvmpc_ld_stack_top;
extern uint32_t auvmpc_ld_stack_guard;

/** The parameter area: an address from the linker script, not a section, so
 *  that QEMU leaves it as it was (zero at power-up, or preloaded) and a warm
 *  reset keeps it. */
extern uint8_t auvmpc_ld_storage_start[];
extern uint8_t auvmpc_ld_storage_size[];
#define auvmpc_storage auvmpc_ld_storage_start

/** SysTick period: 1 ms, so that auvmpc_board_idle() wakes at least every
 *  millisecond and the application's wall-clock work (telemetry, timeouts)
 *  runs on time even when no byte arrives. */
#define AUVMPC_SYSTICK_PERIOD (AUVMPC_BOARD_CYCLE_HZ / 1000u)

/** SysTick wraps (milliseconds) since init. */
static volatile uint32_t auvmpc_systick_wraps;
static volatile bool auvmpc_clock_running;

/** Reload value of the armed watchdog (0: disarmed). */
static uint32_t auvmpc_watchdog_reload;

void auvmpc_isr_systick(void)
{
    auvmpc_systick_wraps++;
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
    AUVMPC_MPU_RNR = 0u;
    AUVMPC_MPU_RBAR = guard & ~0xFFu;
    /* XN | AP=000 (no access) | SIZE=7 (2^(7+1) = 256 bytes) | ENABLE */
    AUVMPC_MPU_RASR = (1u << 28) | (7u << 1) | 1u;
    if (guard == AUVMPC_MPU_LOW_BASE + 0x00100000u) {
        AUVMPC_MPU_RNR = 1u;
        AUVMPC_MPU_RBAR = AUVMPC_MPU_LOW_BASE;
        /* XN | AP=000 | SIZE=19 (2^20 = 1 MiB) | ENABLE */
        AUVMPC_MPU_RASR = (1u << 28) | (19u << 1) | 1u;
    }
    AUVMPC_MPU_CTRL = (1u << 2) | 1u; /* PRIVDEFENA | ENABLE */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
}

/* Whether a fault looks like a stack overflow: the faulting data address or
 * the stacked SP lies below the stack region, in the MPU's no-access zone. */
static bool auvmpc_looks_like_overflow(uint32_t cfsr, uint32_t sp)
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
    /* Separate MemManage, BusFault and UsageFault handlers (they all report
     * through the same fatal path, but CFSR then says which one it was) and
     * trap integer division by zero. */
    AUVMPC_SCB_SHCSR |= AUVMPC_SHCSR_MEMFAULTENA | AUVMPC_SHCSR_BUSFAULTENA | AUVMPC_SHCSR_USGFAULTENA;
    AUVMPC_SCB_CCR |= AUVMPC_CCR_DIV_0_TRP | AUVMPC_CCR_STKALIGN;
    auvmpc_board_stack_guard();

    /* SysTick: processor clock, 1 ms period, wrap interrupt. */
    AUVMPC_SCB_SHPR3 = (AUVMPC_SCB_SHPR3 & 0x00FFFFFFu) | ((uint32_t)AUVMPC_PORT_PRIO_SYSTICK << 24);
    AUVMPC_SYST_CSR = 0u;
    AUVMPC_SYST_RVR = AUVMPC_SYSTICK_PERIOD - 1u;
    AUVMPC_SYST_CVR = 0u;
    auvmpc_systick_wraps = 0u;
    AUVMPC_SYST_CSR = AUVMPC_SYST_CSR_ENABLE | AUVMPC_SYST_CSR_TICKINT | AUVMPC_SYST_CSR_CLKSOURCE;
    auvmpc_clock_running = true;

    /* Watchdog timer: configured, not running. */
    AUVMPC_TIMER_CTRL(AUVMPC_TIMER1_BASE) = 0u;
    AUVMPC_TIMER_INTCLEAR(AUVMPC_TIMER1_BASE) = 1u;
    AUVMPC_NVIC_IPR(AUVMPC_IRQ_TIMER1) = (uint8_t)AUVMPC_PORT_PRIO_WATCHDOG;
    AUVMPC_NVIC_ICPR0 = 1u << AUVMPC_IRQ_TIMER1;
    AUVMPC_NVIC_ISER0 = 1u << AUVMPC_IRQ_TIMER1;

    auvmpc_port_uart_init();
    __asm__ volatile("cpsie i" ::: "memory");
}

uint64_t auvmpc_board_cycles(void)
{
    uint32_t mask;
    uint32_t wraps;
    uint32_t cvr;

    if (!auvmpc_clock_running) {
        return 0u;
    }
    mask = auvmpc_port_irq_save();
    wraps = auvmpc_systick_wraps;
    cvr = AUVMPC_SYST_CVR;
    if ((AUVMPC_SCB_ICSR & AUVMPC_ICSR_PENDSTSET) != 0u) {
        /* Wrapped, handler not run yet: read again. The flag is set when the
         * counter reaches 0, and 0 is the last count of the old period (the
         * reload comes on the next tick): only a reloaded counter is in the
         * new period. Counting 0 as the new one made the clock jump a period
         * ahead and then back (a cost difference of 2^32 - 18 820 ticks in a
         * PIL run). */
        cvr = AUVMPC_SYST_CVR;
        if ((cvr & AUVMPC_SYST_MASK) != 0u) {
            wraps++;
        }
    }
    auvmpc_port_irq_restore(mask);
    return (uint64_t)wraps * AUVMPC_SYSTICK_PERIOD + (uint64_t)(AUVMPC_SYSTICK_PERIOD - 1u - (cvr & AUVMPC_SYST_MASK));
}

uint64_t auvmpc_board_time_us(void)
{
    return auvmpc_board_cycles() / (AUVMPC_BOARD_CYCLE_HZ / 1000000u);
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

size_t auvmpc_board_stack_size(void)
{
    return (size_t)((uintptr_t)&auvmpc_ld_stack_top - (uintptr_t)&auvmpc_ld_stack_bottom);
}

size_t auvmpc_board_stack_used(void)
{
    const volatile uint32_t *p = &auvmpc_ld_stack_bottom;
    const uint32_t *top = &auvmpc_ld_stack_top;
    while (p < top && *p == AUVMPC_PORT_STACK_PAINT) {
        ++p;
    }
    return (size_t)((uintptr_t)top - (uintptr_t)p);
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

/* ---- fatal path ---- */

/* Polled output for the fatal path: enable the transmitter (the fault may
 * come before auvmpc_board_init) and wait a bounded time for each byte. */
static void auvmpc_fatal_put(uint32_t base, const char *s, size_t len)
{
    size_t i;
    uint32_t spin;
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

static void auvmpc_fatal_field(auvmpc_fmt_t *f, const char *name, uint32_t value)
{
    auvmpc_fmt_char(f, ' ');
    auvmpc_fmt_str(f, name);
    auvmpc_fmt_char(f, '=');
    auvmpc_fmt_hex32(f, value);
}

/* Whether 8 words at frame can be read without faulting again: inside the
 * main stack (above its MPU guard) or the fault stack. */
static bool auvmpc_frame_readable(const uint32_t *frame)
{
    uintptr_t a = (uintptr_t)frame;
    uintptr_t lo = (uintptr_t)&auvmpc_ld_stack_bottom;
    uintptr_t hi = (uintptr_t)&auvmpc_ld_stack_top;
    if ((a & 3u) != 0u) {
        return false;
    }
    return a >= lo && a + 32u <= hi;
}

/* Every interrupt source off, so that WFI sleeps for good. */
static void auvmpc_board_quiet(void)
{
    __asm__ volatile("cpsid i" ::: "memory");
    AUVMPC_SYST_CSR = 0u;
    AUVMPC_TIMER_CTRL(AUVMPC_TIMER1_BASE) = 0u;
    AUVMPC_NVIC_ICER0 = 0xFFFFFFFFu;
    AUVMPC_NVIC_ICPR0 = 0xFFFFFFFFu;
}

void auvmpc_board_halt(void)
{
    auvmpc_board_quiet();
    for (;;) {
        __asm__ volatile("dsb\n\twfi" ::: "memory");
    }
}

void auvmpc_board_fault_report(const char *what, const uint32_t *frame, uint32_t exc_return)
{
    static char line[400];
    static const char halt[] = "AUVMPC-HALT\r\n";
    static const char *const regs[8] = { "r0", "r1", "r2", "r3", "r12", "lr", "pc", "xpsr" };
    auvmpc_fmt_t f;
    uint32_t cfsr;
    uint32_t ipsr;
    unsigned i;

    __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
    auvmpc_board_quiet();

    cfsr = AUVMPC_SCB_CFSR;
    auvmpc_fmt_init(&f, line, sizeof line);
    auvmpc_fmt_str(&f, "\r\nAUVMPC-FAULT type=");
    auvmpc_fmt_str(&f, what);
    auvmpc_fatal_field(&f, "ipsr", ipsr);
    auvmpc_fatal_field(&f, "cfsr", cfsr);
    auvmpc_fatal_field(&f, "hfsr", AUVMPC_SCB_HFSR);
    auvmpc_fatal_field(&f, "mmfar", AUVMPC_SCB_MMFAR);
    auvmpc_fatal_field(&f, "bfar", AUVMPC_SCB_BFAR);
    auvmpc_fatal_field(&f, "exc_return", exc_return);
    auvmpc_fatal_field(&f, "sp", (uint32_t)(uintptr_t)frame);
    /* MSTKERR / STKERR: the hardware could not stack the frame. */
    if (frame != NULL && (cfsr & ((1u << 4) | (1u << 12))) == 0u && auvmpc_frame_readable(frame)) {
        for (i = 0u; i < 8u; ++i) {
            auvmpc_fatal_field(&f, regs[i], frame[i]);
        }
    } else if (frame != NULL) {
        auvmpc_fmt_str(&f, " frame=unreadable");
    }
    auvmpc_fmt_str(&f, " stack_used=");
    auvmpc_fmt_u64(&f, (uint64_t)auvmpc_board_stack_used());
    if (auvmpc_looks_like_overflow(cfsr, (uint32_t)(uintptr_t)frame)) {
        auvmpc_fmt_str(&f, " cause=stack_overflow");
    }
    auvmpc_fmt_str(&f, "\r\n");

    auvmpc_fatal_put(AUVMPC_UART2_BASE, line, f.len);
    auvmpc_fatal_put(AUVMPC_UART2_BASE, halt, sizeof halt - 1u);
    auvmpc_fatal_put(AUVMPC_UART0_BASE, line, f.len);
    auvmpc_fatal_put(AUVMPC_UART0_BASE, halt, sizeof halt - 1u);
    for (;;) {
        __asm__ volatile("dsb\n\twfi" ::: "memory");
    }
}

void auvmpc_port_fatal(const uint32_t *frame, uint32_t exc_return)
{
    static const char *const names[16] = {
        "Thread", "Reset", "NMI", "HardFault", "MemManage", "BusFault", "UsageFault", "Reserved7",
        "Reserved8", "Reserved9", "Reserved10", "SVCall", "DebugMonitor", "Reserved13", "PendSV", "SysTick"
    };
    uint32_t ipsr;
    __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
    ipsr &= 0x1FFu;
    if (ipsr < 16u) {
        auvmpc_board_fault_report(names[ipsr], frame, exc_return);
    } else if (ipsr == 16u + AUVMPC_IRQ_TIMER1) {
        auvmpc_board_fault_report("Watchdog", frame, exc_return);
    } else {
        auvmpc_board_fault_report("UnexpectedIRQ", frame, exc_return);
    }
}
