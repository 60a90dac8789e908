/*
 * The Cortex-M4F core shared by the microcontroller boards (cortexm.h):
 *
 * Reset: enable the FPU (CPACR) before any C code may touch it, the board's
 * early memories (auvmpc_port_reset_early), copy .data from its load address,
 * clear .bss, paint the main stack for auvmpc_board_stack_used(), call
 * main(). main() returning is reported as a fault.
 *
 * Every exception a board does not service (the faults, NMI, unexpected
 * interrupts, a board's watchdog interrupt) enters one naked stub that
 * switches to a private fault stack (the main stack may be the very thing
 * that broke) and calls auvmpc_port_fatal() with the stacked frame; that
 * names the exception from IPSR and reports it through
 * auvmpc_board_fault_report(), which writes one line on the console and the
 * MAVLink stream by polling and halts.
 *
 * Clock: SysTick with a 1 ms period, extended to 64 bits by the board's
 * SysTick handler counting auvmpc_cm_ticks.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "board.h"
#include "cortexm.h"
#include "cortexm_regs.h"
#include "fmt.h"
#include "port_internal.h"

/* Symbols of the board's linker script. Only their addresses matter. */
extern uint32_t auvmpc_ld_stack_bottom;
extern uint32_t auvmpc_ld_stack_top;
extern uint32_t auvmpc_ld_stack_guard;
extern uint32_t auvmpc_ld_data_load;
extern uint32_t auvmpc_ld_data_start;
extern uint32_t auvmpc_ld_data_end;
extern uint32_t auvmpc_ld_bss_start;
extern uint32_t auvmpc_ld_bss_end;

int main(void);

/** SysTick period: 1 ms, so that the boards' idle (WFI) wakes at least every
 *  millisecond and the application's wall-clock work runs on time. */
#define AUVMPC_CM_SYSTICK_PERIOD (AUVMPC_BOARD_CYCLE_HZ / 1000u)

/** Private stack of the fatal path, 8-byte aligned as AAPCS requires. */
uint64_t auvmpc_port_fault_stack[AUVMPC_PORT_FAULT_STACK_WORDS / 2u];

volatile uint32_t auvmpc_cm_ticks;
static volatile bool auvmpc_cm_clock_running;

/* Copy and clear with volatile stores so that the compiler does not turn the
 * loops into library calls before the C environment exists. */
__attribute__((used, noreturn))
void auvmpc_isr_reset(void)
{
    volatile uint32_t *dst;
    const volatile uint32_t *src;
    uint32_t sp;

    AUVMPC_SCB_CPACR |= AUVMPC_CPACR_CP10_CP11;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    auvmpc_port_reset_early();

    src = &auvmpc_ld_data_load;
    for (dst = &auvmpc_ld_data_start; dst < &auvmpc_ld_data_end; ++dst, ++src) {
        *dst = *src;
    }
    for (dst = &auvmpc_ld_bss_start; dst < &auvmpc_ld_bss_end; ++dst) {
        *dst = 0u;
    }

    /* Paint the unused part of the stack, up to (not including) the current
     * SP: nothing below SP is live while interrupts are still off. */
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (dst = &auvmpc_ld_stack_bottom; (uint32_t)(uintptr_t)dst < sp; ++dst) {
        *dst = AUVMPC_PORT_STACK_PAINT;
    }

    (void)main();
    auvmpc_board_fault_report("MainReturned", NULL, 0u);
}

/* Naked: no prologue may touch the (possibly broken) stack. r0 = the frame
 * the hardware stacked, r1 = EXC_RETURN, then SP = top of the private fault
 * stack. */
__attribute__((naked, used))
void auvmpc_isr_fatal(void)
{
    __asm__ volatile(
        AUVMPC_CM_ASM_FRAME_ARGS
        "ldr r2, =auvmpc_port_fault_stack + %c0\n\t"
        "mov sp, r2\n\t"
        "b auvmpc_port_fatal\n\t"
        ".ltorg"
        :
        : "i"(AUVMPC_PORT_FAULT_STACK_WORDS * 4u));
}

void auvmpc_cm_fault_setup(void)
{
    AUVMPC_SCB_SHCSR |= AUVMPC_SHCSR_MEMFAULTENA | AUVMPC_SHCSR_BUSFAULTENA | AUVMPC_SHCSR_USGFAULTENA;
    AUVMPC_SCB_CCR |= AUVMPC_CCR_DIV_0_TRP | AUVMPC_CCR_STKALIGN;
}

void auvmpc_cm_stack_guard(void)
{
    uint32_t guard = (uint32_t)(uintptr_t)&auvmpc_ld_stack_guard;
    AUVMPC_MPU_RNR = 0u;
    AUVMPC_MPU_RBAR = guard & ~0xFFu;
    /* XN | AP=000 (no access) | SIZE=7 (2^(7+1) = 256 bytes) | ENABLE */
    AUVMPC_MPU_RASR = (1u << 28) | (7u << 1) | 1u;
}

void auvmpc_cm_mpu_enable(void)
{
    AUVMPC_MPU_CTRL = (1u << 2) | 1u; /* PRIVDEFENA | ENABLE */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
}

void auvmpc_cm_systick_start(void)
{
    AUVMPC_SCB_SHPR3 = (AUVMPC_SCB_SHPR3 & 0x00FFFFFFu) | ((uint32_t)AUVMPC_PORT_PRIO_SYSTICK << 24);
    AUVMPC_SYST_CSR = 0u;
    AUVMPC_SYST_RVR = AUVMPC_CM_SYSTICK_PERIOD - 1u;
    AUVMPC_SYST_CVR = 0u;
    auvmpc_cm_ticks = 0u;
    AUVMPC_SYST_CSR = AUVMPC_SYST_CSR_ENABLE | AUVMPC_SYST_CSR_TICKINT | AUVMPC_SYST_CSR_CLKSOURCE;
    auvmpc_cm_clock_running = true;
}

uint64_t auvmpc_board_cycles(void)
{
    uint32_t mask;
    uint32_t wraps;
    uint32_t cvr;

    if (!auvmpc_cm_clock_running) {
        return 0u;
    }
    mask = auvmpc_port_irq_save();
    wraps = auvmpc_cm_ticks;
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
    return (uint64_t)wraps * AUVMPC_CM_SYSTICK_PERIOD +
           (uint64_t)(AUVMPC_CM_SYSTICK_PERIOD - 1u - (cvr & AUVMPC_SYST_MASK));
}

uint64_t auvmpc_board_time_us(void)
{
    return auvmpc_board_cycles() / (AUVMPC_BOARD_CYCLE_HZ / 1000000u);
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

void auvmpc_cm_quiet(void)
{
    __asm__ volatile("cpsid i" ::: "memory");
    AUVMPC_SYST_CSR = 0u;
}

/* ---- fatal path ---- */

static void auvmpc_fatal_field(auvmpc_fmt_t *f, const char *name, uint32_t value)
{
    auvmpc_fmt_char(f, ' ');
    auvmpc_fmt_str(f, name);
    auvmpc_fmt_char(f, '=');
    auvmpc_fmt_hex32(f, value);
}

/* Whether 8 words at frame can be read without faulting again: inside the
 * main stack (above its MPU guard). */
static bool auvmpc_frame_readable(const uint32_t *frame)
{
    uintptr_t a = (uintptr_t)frame;
    uintptr_t lo = (uintptr_t)&auvmpc_ld_stack_bottom;
    uintptr_t hi = (uintptr_t)&auvmpc_ld_stack_top;
    return (a & 3u) == 0u && a >= lo && a + 32u <= hi;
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
    auvmpc_cm_quiet();
    auvmpc_port_quiet();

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
    if (auvmpc_port_looks_like_overflow(cfsr, (uint32_t)(uintptr_t)frame)) {
        auvmpc_fmt_str(&f, " cause=stack_overflow");
    }
    auvmpc_fmt_str(&f, "\r\n");

    auvmpc_port_uart_put_polled((unsigned)AUVMPC_BOARD_UART_CONSOLE, line, (uint32_t)f.len);
    auvmpc_port_uart_put_polled((unsigned)AUVMPC_BOARD_UART_CONSOLE, halt, sizeof halt - 1u);
    auvmpc_port_uart_put_polled((unsigned)AUVMPC_BOARD_UART_MAVLINK, line, (uint32_t)f.len);
    auvmpc_port_uart_put_polled((unsigned)AUVMPC_BOARD_UART_MAVLINK, halt, sizeof halt - 1u);
    for (;;) {
        __asm__ volatile("dsb\n\twfi" ::: "memory"); /* a part's hardware watchdog resets it from here */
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
    }
#ifdef AUVMPC_PORT_WATCHDOG_IRQ
    if (ipsr == 16u + AUVMPC_PORT_WATCHDOG_IRQ) {
        auvmpc_board_fault_report("Watchdog", frame, exc_return);
    }
#endif
    auvmpc_board_fault_report("UnexpectedIRQ", frame, exc_return);
}
