/*
 * Board services of the stm32f405 port: clock tree (with QEMU detected),
 * SysTick clock and poll watchdog, IWDG, idle, stack measurement, unique id
 * and the fatal report. See board.h for the contracts and
 * docs/firmware-stm32.md for the choices.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "board.h"
#include "fmt.h"
#include "port_internal.h"
#include "stm32f405_regs.h"

extern uint32_t auvmpc_ld_stack_bottom;
extern uint32_t auvmpc_ld_stack_top;
extern uint32_t auvmpc_ld_stack_guard;

/** SysTick period: 1 ms of the 168 MHz core clock (fits the 24-bit reload). */
#define AUVMPC_SYSTICK_PERIOD (AUVMPC_BOARD_CYCLE_HZ / 1000u)

/** Bounded waits of the clock set-up, polls of the ready flag (HSE start-up
 *  is 2 ms at most on the part, far below this at 16 MHz). */
#define AUVMPC_CLOCK_WAIT_POLLS 500000u

static volatile uint32_t auvmpc_systick_wraps;
static volatile bool auvmpc_clock_running;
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
    uint32_t now = ++auvmpc_systick_wraps;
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

/* MPU region 0: no access to the 256-byte guard below the main stack (the
 * bottom of the CCM), so that an overflow faults instead of running on. */
static void auvmpc_board_stack_guard(void)
{
    uint32_t guard = (uint32_t)(uintptr_t)&auvmpc_ld_stack_guard;
    AUVMPC_MPU_RNR = 0u;
    AUVMPC_MPU_RBAR = guard & ~0xFFu;
    AUVMPC_MPU_RASR = (1u << 28) | (7u << 1) | 1u; /* XN | no access | 256 B | enable */
    AUVMPC_MPU_CTRL = (1u << 2) | 1u;              /* PRIVDEFENA | ENABLE */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
}

void auvmpc_board_init(void)
{
    AUVMPC_SCB_SHCSR |= AUVMPC_SHCSR_MEMFAULTENA | AUVMPC_SHCSR_BUSFAULTENA | AUVMPC_SHCSR_USGFAULTENA;
    AUVMPC_SCB_CCR |= AUVMPC_CCR_DIV_0_TRP | AUVMPC_CCR_STKALIGN;
    auvmpc_board_clock_init();
    auvmpc_board_stack_guard();

    AUVMPC_SCB_SHPR3 = (AUVMPC_SCB_SHPR3 & 0x00FFFFFFu) | ((uint32_t)AUVMPC_PORT_PRIO_SYSTICK << 24);
    AUVMPC_SYST_CSR = 0u;
    AUVMPC_SYST_RVR = AUVMPC_SYSTICK_PERIOD - 1u;
    AUVMPC_SYST_CVR = 0u;
    auvmpc_systick_wraps = 0u;
    AUVMPC_SYST_CSR = AUVMPC_SYST_CSR_ENABLE | AUVMPC_SYST_CSR_TICKINT | AUVMPC_SYST_CSR_CLKSOURCE;
    auvmpc_clock_running = true;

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
        /* Wrapped, handler not run yet: only a reloaded counter (not 0, the
         * last count of the old period) is in the new period. */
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
    auvmpc_iwdg_kick();
    if (auvmpc_port_uart_rx_pending() == 0) {
        __asm__ volatile("dsb\n\twfi" ::: "memory"); /* a pending interrupt wakes it even masked */
    }
    auvmpc_port_irq_restore(mask);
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
    uint32_t periods = timeout_us / 1000u + 2u; /* the current period may be almost over: one more */
    auvmpc_iwdg_kick();
    auvmpc_wd_deadline = 0u;
    if (periods > 0x7FFFFFFFu) {
        periods = 0x7FFFFFFFu;
    }
    auvmpc_wd_deadline = auvmpc_systick_wraps + periods;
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
        left = (int32_t)(deadline - auvmpc_systick_wraps) > 0 ? deadline - auvmpc_systick_wraps : 1u;
    }
    auvmpc_iwdg_kick();
    return left;
}

void auvmpc_board_watchdog_release(uint32_t held)
{
    auvmpc_iwdg_kick();
    if (held != 0u) {
        uint32_t deadline = auvmpc_systick_wraps + held;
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

/* ---- fatal path ---- */

static void auvmpc_fatal_field(auvmpc_fmt_t *f, const char *name, uint32_t value)
{
    auvmpc_fmt_char(f, ' ');
    auvmpc_fmt_str(f, name);
    auvmpc_fmt_char(f, '=');
    auvmpc_fmt_hex32(f, value);
}

static bool auvmpc_frame_readable(const uint32_t *frame)
{
    uintptr_t a = (uintptr_t)frame;
    uintptr_t lo = (uintptr_t)&auvmpc_ld_stack_bottom;
    uintptr_t hi = (uintptr_t)&auvmpc_ld_stack_top;
    return (a & 3u) == 0u && a >= lo && a + 32u <= hi;
}

static void auvmpc_board_quiet(void)
{
    unsigned i;
    __asm__ volatile("cpsid i" ::: "memory");
    AUVMPC_SYST_CSR = 0u;
    for (i = 0u; i < 3u; ++i) {
        AUVMPC_NVIC_ICER(i) = 0xFFFFFFFFu;
        AUVMPC_NVIC_ICPR(i) = 0xFFFFFFFFu;
    }
}

void auvmpc_board_halt(void)
{
    auvmpc_board_quiet();
    for (;;) {
        auvmpc_iwdg_kick(); /* an orderly stop is not a hang: WFI wakes for nothing, the IWDG would reset */
        __asm__ volatile("dsb\n\twfi" ::: "memory");
    }
}

void auvmpc_board_fault_report(const char *what, const uint32_t *frame, uint32_t exc_return)
{
    static char line[400];
    static const char halt[] = "AUVMPC-HALT\r\n";
    static const char *const regs[8] = { "r0", "r1", "r2", "r3", "r12", "lr", "pc", "xpsr" };
    auvmpc_fmt_t f;
    uint32_t cfsr, ipsr;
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
    if (frame != NULL && (cfsr & ((1u << 4) | (1u << 12))) == 0u && auvmpc_frame_readable(frame)) {
        for (i = 0u; i < 8u; ++i) {
            auvmpc_fatal_field(&f, regs[i], frame[i]);
        }
    } else if (frame != NULL) {
        auvmpc_fmt_str(&f, " frame=unreadable");
    }
    auvmpc_fmt_str(&f, " stack_used=");
    auvmpc_fmt_u64(&f, (uint64_t)auvmpc_board_stack_used());
    if ((cfsr & (1u << 7)) != 0u && AUVMPC_SCB_MMFAR >= (uint32_t)(uintptr_t)&auvmpc_ld_stack_guard &&
        AUVMPC_SCB_MMFAR < (uint32_t)(uintptr_t)&auvmpc_ld_stack_bottom) {
        auvmpc_fmt_str(&f, " cause=stack_overflow");
    }
    auvmpc_fmt_str(&f, "\r\n");
    auvmpc_port_uart_put_polled((unsigned)AUVMPC_BOARD_UART_CONSOLE, line, (uint32_t)f.len);
    auvmpc_port_uart_put_polled((unsigned)AUVMPC_BOARD_UART_CONSOLE, halt, sizeof halt - 1u);
    auvmpc_port_uart_put_polled((unsigned)AUVMPC_BOARD_UART_MAVLINK, line, (uint32_t)f.len);
    auvmpc_port_uart_put_polled((unsigned)AUVMPC_BOARD_UART_MAVLINK, halt, sizeof halt - 1u);
    for (;;) {
        __asm__ volatile("dsb\n\twfi" ::: "memory"); /* the IWDG resets a real part from here */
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
    auvmpc_board_fault_report(ipsr < 16u ? names[ipsr] : "UnexpectedIRQ", frame, exc_return);
}
