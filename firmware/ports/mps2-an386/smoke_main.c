/*
 * Smoke application of the mps2-an386 port: proves the toolchain, linker
 * script, FPU, UARTs, clock and fault path before the firmware application
 * exists. A line-based text protocol on each of UART0, UART1 and UART2; the
 * answer goes back on the UART the command came from:
 *
 *   ping              -> "pong uart<N>"
 *   echo <text>       -> "<text>"
 *   info              -> board facts: stack size/use, clock, DWT probe
 *   calib <n>         -> runs a loop of exactly 2n instructions and reports
 *                        the clock cycles it took (40 per 40 insns expected
 *                        under -icount shift=0)
 *   fpu               -> a float computation done on the FPU (sqrtf -> vsqrt)
 *   mpc               -> one call of auvmpc_controller_step() on the paper's
 *                        scenario, with its cost in cycles and instructions
 *   mpcprof           -> the same step's parts timed apart (after one "mpc"):
 *                        outer QP build, outer solve, inner build, inner solve
 *   store <text>, load -> raw storage round trip (board.h)
 *   psave <text>, pload -> parameter image through hal.h (two-page, CRC)
 *   ptorn             -> damage the newest image page as an interrupted save
 *                        would; pload must then return the previous image
 *   stats             -> UART counters
 *   fault <kind>      -> provoke a fault: hard, usage, div0, bus, stack,
 *                        watchdog (the report comes on UART2 and UART0)
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>
#include <math.h>

#include "board.h"
#include "fmt.h"
#include "hal.h"
#include "mps2_an386_regs.h"

#ifdef AUVMPC_SMOKE_HAVE_MPC
#include "auvmpc/mpc.h"
#endif

#define AUVMPC_SMOKE_LINE 160u

typedef struct {
    char buf[AUVMPC_SMOKE_LINE];
    size_t len;
    bool overflow;
} auvmpc_smoke_line_t;

static auvmpc_smoke_line_t auvmpc_smoke_lines[AUVMPC_BOARD_UART_COUNT];
static char auvmpc_smoke_out[512];

static bool auvmpc_smoke_starts(const char *s, const char *prefix)
{
    while (*prefix != '\0') {
        if (*s++ != *prefix++) {
            return false;
        }
    }
    return true;
}

static void auvmpc_smoke_reply(auvmpc_board_uart_t uart, auvmpc_fmt_t *f)
{
    auvmpc_fmt_str(f, "\r\n");
    (void)auvmpc_board_uart_write_all(uart, (const uint8_t *)f->buf, f->len);
}

/* Exactly 2 instructions per iteration (subs, bne) plus 2 around the loop. */
static void auvmpc_smoke_spin(uint32_t iterations)
{
    if (iterations == 0u) {
        return;
    }
    __asm__ volatile(
        "1:\n\t"
        "subs %0, %0, #1\n\t"
        "bne 1b"
        : "+r"(iterations)
        :
        : "cc");
}

/* The port's own names for the error codes it returns, so that the smoke app
 * links without the core library. */
static const char *auvmpc_smoke_err_name(auvmpc_err_t err)
{
    switch (err) {
    case AUVMPC_OK: return "ok";
    case AUVMPC_ERR_NULL: return "null";
    case AUVMPC_ERR_DIMENSION: return "dimension";
    default: return "other";
    }
}

static uint32_t auvmpc_smoke_parse_u32(const char *s)
{
    uint32_t v = 0u;
    unsigned n = 0u;
    while (*s >= '0' && *s <= '9' && n < 9u) {
        v = v * 10u + (uint32_t)(*s - '0');
        ++s;
        ++n;
    }
    return v;
}

#ifdef AUVMPC_SMOKE_HAVE_MPC
static auvmpc_controller_t auvmpc_smoke_ctl;
static auvmpc_real_t auvmpc_smoke_ref[AUVMPC_NP_MAX * AUVMPC_NDOF];
static bool auvmpc_smoke_ctl_ready;
static auvmpc_err_t auvmpc_smoke_init_err;
static uint32_t auvmpc_smoke_k;

/* The paper's spiral: x = 10 sin(0.03 t), y = 10 cos(0.03 t), z = -0.05 t,
 * pitch and yaw along the tangent. */
static void auvmpc_smoke_reference(float t, auvmpc_real_t row[AUVMPC_NDOF])
{
    const float w = 0.03f;
    float dx = 10.0f * w * cosf(w * t);
    float dy = -10.0f * w * sinf(w * t);
    float dz = -0.05f;
    row[0] = 10.0f * sinf(w * t);
    row[1] = 10.0f * cosf(w * t);
    row[2] = dz * t;
    row[3] = atan2f(-dz, sqrtf(dx * dx + dy * dy));
    row[4] = atan2f(dy, dx);
}

static void auvmpc_smoke_input(auvmpc_input_t *in)
{
    int i;
    const float ts = auvmpc_smoke_ctl.settings.ts;
    const int np = auvmpc_smoke_ctl.settings.outer.np;
    for (i = 0; i < np; ++i) {
        auvmpc_smoke_reference(ts * (float)(auvmpc_smoke_k + (uint32_t)i + 1u),
                               &auvmpc_smoke_ref[i * AUVMPC_NDOF]);
    }
    for (i = 0; i < AUVMPC_NDOF; ++i) {
        in->eta[i] = 0.0f;
        in->nu[i] = 0.0f;
    }
    in->eta[1] = 5.0f;
    in->current_known = false;
    in->current_ned[0] = 0.0f;
    in->current_ned[1] = 0.0f;
    in->current_ned[2] = 0.0f;
    in->eta_ref = auvmpc_smoke_ref;
}

static auvmpc_real_t auvmpc_smoke_sol[AUVMPC_QP_NV_MAX];
static auvmpc_qp_info_t auvmpc_smoke_info;
static auvmpc_real_t auvmpc_smoke_nu_cmd[AUVMPC_NDOF];

/* One part of the step: build (cycles in *build), then a cold solve. */
static void auvmpc_smoke_prof_part(auvmpc_fmt_t *f, const char *name, uint64_t build_cycles)
{
    uint64_t c0 = auvmpc_board_cycles();
    auvmpc_err_t err = auvmpc_qp_solve(&auvmpc_smoke_ctl.qp_prob, &auvmpc_smoke_ctl.settings.qp, NULL, 0,
                                       &auvmpc_smoke_ctl.qp_work, auvmpc_smoke_sol, &auvmpc_smoke_info);
    uint64_t c1 = auvmpc_board_cycles();
    auvmpc_fmt_char(f, ' ');
    auvmpc_fmt_str(f, name);
    auvmpc_fmt_str(f, "_n=");
    auvmpc_fmt_i32(f, (int32_t)auvmpc_smoke_ctl.qp_prob.n);
    auvmpc_fmt_char(f, ' ');
    auvmpc_fmt_str(f, name);
    auvmpc_fmt_str(f, "_m=");
    auvmpc_fmt_i32(f, (int32_t)auvmpc_smoke_ctl.qp_prob.m);
    auvmpc_fmt_char(f, ' ');
    auvmpc_fmt_str(f, name);
    auvmpc_fmt_str(f, "_build_insns=");
    auvmpc_fmt_u64(f, build_cycles * AUVMPC_BOARD_ICOUNT0_INSNS_PER_CYCLE);
    auvmpc_fmt_char(f, ' ');
    auvmpc_fmt_str(f, name);
    auvmpc_fmt_str(f, "_solve_insns=");
    auvmpc_fmt_u64(f, (c1 - c0) * AUVMPC_BOARD_ICOUNT0_INSNS_PER_CYCLE);
    auvmpc_fmt_char(f, ' ');
    auvmpc_fmt_str(f, name);
    auvmpc_fmt_str(f, "_it=");
    auvmpc_fmt_i32(f, (err == AUVMPC_OK) ? (int32_t)auvmpc_smoke_info.iterations : -1);
}

/* The parts of a step timed apart, cold-started, on the controller's state
 * after the last "mpc" (only its scratch and QP storage are written). */
static void auvmpc_smoke_mpcprof(auvmpc_fmt_t *f)
{
    auvmpc_input_t in;
    uint64_t c0;
    uint64_t c1;
    auvmpc_err_t err;

    if (!auvmpc_smoke_ctl_ready) {
        auvmpc_fmt_str(f, "mpcprof err=run mpc first");
        return;
    }
    auvmpc_smoke_input(&in);
    auvmpc_fmt_str(f, "mpcprof");
    c0 = auvmpc_board_cycles();
    err = auvmpc_outer_build_qp(&auvmpc_smoke_ctl, &in, &auvmpc_smoke_ctl.qp_prob);
    c1 = auvmpc_board_cycles();
    if (err != AUVMPC_OK) {
        auvmpc_fmt_str(f, " err=");
        auvmpc_fmt_str(f, auvmpc_err_str(err));
        return;
    }
    auvmpc_smoke_prof_part(f, "outer", c1 - c0);
    c0 = auvmpc_board_cycles();
    err = auvmpc_inner_build_qp(&auvmpc_smoke_ctl, &in, auvmpc_smoke_nu_cmd, NULL, &auvmpc_smoke_ctl.qp_prob);
    c1 = auvmpc_board_cycles();
    if (err != AUVMPC_OK) {
        auvmpc_fmt_str(f, " err=");
        auvmpc_fmt_str(f, auvmpc_err_str(err));
        return;
    }
    auvmpc_smoke_prof_part(f, "inner", c1 - c0);
}

static void auvmpc_smoke_mpc(auvmpc_fmt_t *f)
{
    auvmpc_settings_t settings;
    auvmpc_vehicle_t vehicle;
    auvmpc_input_t in;
    auvmpc_output_t out;
    auvmpc_err_t err;
    uint64_t c0;
    uint64_t c1;
    uint64_t c2;
    uint64_t init_cycles = 0u;
    int i;

    c0 = auvmpc_board_cycles();
    if (!auvmpc_smoke_ctl_ready) {
        auvmpc_settings_default(&settings);
        auvmpc_vehicle_default(&vehicle);
        auvmpc_smoke_init_err = auvmpc_controller_init(&auvmpc_smoke_ctl, &vehicle, &settings);
        auvmpc_smoke_ctl_ready = (auvmpc_smoke_init_err == AUVMPC_OK);
    }
    c1 = auvmpc_board_cycles();
    init_cycles = c1 - c0;
    if (!auvmpc_smoke_ctl_ready) {
        auvmpc_fmt_str(f, "mpc err=");
        auvmpc_fmt_str(f, auvmpc_err_str(auvmpc_smoke_init_err));
        auvmpc_fmt_str(f, " stage=init");
        return;
    }

    auvmpc_smoke_input(&in);
    c1 = auvmpc_board_cycles();
    err = auvmpc_controller_step(&auvmpc_smoke_ctl, &in, &out);
    c2 = auvmpc_board_cycles();
    if (err == AUVMPC_OK) {
        for (i = 0; i < AUVMPC_NDOF; ++i) {
            auvmpc_smoke_nu_cmd[i] = out.nu_cmd[i];
        }
    }

    auvmpc_fmt_str(f, "mpc err=");
    auvmpc_fmt_str(f, auvmpc_err_str(err));
    if (err == AUVMPC_OK) {
        auvmpc_fmt_str(f, " outer=");
        auvmpc_fmt_str(f, auvmpc_qp_status_str(out.outer.status));
        auvmpc_fmt_str(f, " outer_it=");
        auvmpc_fmt_i32(f, (int32_t)out.outer.iterations);
        auvmpc_fmt_str(f, " inner=");
        auvmpc_fmt_str(f, auvmpc_qp_status_str(out.inner.status));
        auvmpc_fmt_str(f, " inner_it=");
        auvmpc_fmt_i32(f, (int32_t)out.inner.iterations);
        auvmpc_fmt_str(f, " tau=");
        for (i = 0; i < AUVMPC_NDOF; ++i) {
            if (i > 0) {
                auvmpc_fmt_char(f, ',');
            }
            auvmpc_fmt_fixed(f, out.tau[i], 3u);
        }
    }
    auvmpc_smoke_k++;
    auvmpc_fmt_str(f, " k=");
    auvmpc_fmt_u64(f, (uint64_t)auvmpc_smoke_k);
    auvmpc_fmt_str(f, " init_cycles=");
    auvmpc_fmt_u64(f, init_cycles);
    auvmpc_fmt_str(f, " step_cycles=");
    auvmpc_fmt_u64(f, c2 - c1);
    auvmpc_fmt_str(f, " step_insns=");
    auvmpc_fmt_u64(f, (c2 - c1) * AUVMPC_BOARD_ICOUNT0_INSNS_PER_CYCLE);
    auvmpc_fmt_str(f, " ctl_bytes=");
    auvmpc_fmt_u64(f, (uint64_t)sizeof auvmpc_smoke_ctl);
    auvmpc_fmt_str(f, " stack_used=");
    auvmpc_fmt_u64(f, (uint64_t)auvmpc_board_stack_used());
}
#endif

/* Recurse with a live frame on every level until the MPU guard stops it. */
static uint32_t auvmpc_smoke_recurse(volatile uint32_t *depth)
{
    volatile uint32_t pad[16];
    pad[0] = *depth;
    *depth = *depth + 1u;
    if (*depth < 1000000u) {
        pad[1] = auvmpc_smoke_recurse(depth);
    }
    return pad[0] + pad[1];
}

/* Kept out of line: the footprint's stack bound cuts the call graph here,
 * since these paths end in a fault on purpose (recursion, a computed branch). */
__attribute__((noinline)) static void auvmpc_smoke_fault(const char *kind, auvmpc_fmt_t *f)
{
    if (auvmpc_smoke_starts(kind, "hard")) {
        /* A branch to an ARM-state address with UsageFault disabled escalates
         * to HardFault (HFSR.FORCED, CFSR.INVSTATE). */
        volatile uintptr_t target = (uintptr_t)&auvmpc_smoke_spin & ~(uintptr_t)1u;
        AUVMPC_SCB_SHCSR &= ~AUVMPC_SHCSR_USGFAULTENA;
        __asm__ volatile("dsb\n\tisb\n\tblx %0" ::"r"(target) : "memory");
    } else if (auvmpc_smoke_starts(kind, "usage")) {
        __asm__ volatile("udf #0");
    } else if (auvmpc_smoke_starts(kind, "div0")) {
        volatile uint32_t zero = 0u;
        volatile uint32_t q = 7u / zero;
        (void)q;
    } else if (auvmpc_smoke_starts(kind, "bus")) {
        volatile uint32_t v = AUVMPC_REG32(0x60000000u);
        (void)v;
    } else if (auvmpc_smoke_starts(kind, "stack")) {
        volatile uint32_t depth = 0u;
        (void)auvmpc_smoke_recurse(&depth);
    } else if (auvmpc_smoke_starts(kind, "watchdog")) {
        auvmpc_board_watchdog_start(2000u);
        for (;;) {
            __asm__ volatile("nop");
        }
    }
    auvmpc_fmt_str(f, "fault unknown kind (hard usage div0 bus stack watchdog) or survived");
}

static void auvmpc_smoke_command(auvmpc_board_uart_t uart, const char *cmd)
{
    auvmpc_fmt_t f;
    auvmpc_fmt_init(&f, auvmpc_smoke_out, sizeof auvmpc_smoke_out);

    if (auvmpc_smoke_starts(cmd, "ping")) {
        auvmpc_fmt_str(&f, "pong uart");
        auvmpc_fmt_u64(&f, (uint64_t)uart);
    } else if (auvmpc_smoke_starts(cmd, "echo ")) {
        auvmpc_fmt_str(&f, cmd + 5);
    } else if (auvmpc_smoke_starts(cmd, "info")) {
        uint32_t d0;
        uint32_t d1;
        AUVMPC_SCB_DEMCR |= AUVMPC_DEMCR_TRCENA;
        AUVMPC_DWT_CTRL |= 1u;
        d0 = AUVMPC_DWT_CYCCNT;
        auvmpc_smoke_spin(100u);
        d1 = AUVMPC_DWT_CYCCNT;
        auvmpc_fmt_str(&f, "info board=mps2-an386 mpc=");
#ifdef AUVMPC_SMOKE_HAVE_MPC
        auvmpc_fmt_str(&f, "1");
#else
        auvmpc_fmt_str(&f, "0");
#endif
        auvmpc_fmt_str(&f, " cycle_hz=");
        auvmpc_fmt_u64(&f, AUVMPC_BOARD_CYCLE_HZ);
        auvmpc_fmt_str(&f, " stack_size=");
        auvmpc_fmt_u64(&f, (uint64_t)auvmpc_board_stack_size());
        auvmpc_fmt_str(&f, " stack_used=");
        auvmpc_fmt_u64(&f, (uint64_t)auvmpc_board_stack_used());
        auvmpc_fmt_str(&f, " time_us=");
        auvmpc_fmt_u64(&f, auvmpc_board_time_us());
        auvmpc_fmt_str(&f, " dwt_cyccnt_delta=");
        auvmpc_fmt_u64(&f, (uint64_t)(uint32_t)(d1 - d0));
    } else if (auvmpc_smoke_starts(cmd, "calib")) {
        uint32_t n = auvmpc_smoke_parse_u32(cmd + 6);
        uint64_t c0;
        uint64_t c1;
        if (n == 0u) {
            n = 1000000u;
        }
        c0 = auvmpc_board_cycles();
        auvmpc_smoke_spin(n);
        c1 = auvmpc_board_cycles();
        auvmpc_fmt_str(&f, "calib iters=");
        auvmpc_fmt_u64(&f, n);
        auvmpc_fmt_str(&f, " insns=");
        auvmpc_fmt_u64(&f, 2u * (uint64_t)n);
        auvmpc_fmt_str(&f, " cycles=");
        auvmpc_fmt_u64(&f, c1 - c0);
    } else if (auvmpc_smoke_starts(cmd, "fpu")) {
        uint32_t cpacr = AUVMPC_SCB_CPACR;
        volatile float x = 2.0f;
        float r = sqrtf(x) * 1000.0f;
        auvmpc_fmt_str(&f, "fpu sqrt2x1000=");
        auvmpc_fmt_fixed(&f, r, 3u);
        auvmpc_fmt_str(&f, " cpacr=");
        auvmpc_fmt_hex32(&f, cpacr);
    } else if (auvmpc_smoke_starts(cmd, "mpcprof")) {
#ifdef AUVMPC_SMOKE_HAVE_MPC
        auvmpc_smoke_mpcprof(&f);
#else
        auvmpc_fmt_str(&f, "mpcprof unavailable (core library not built in)");
#endif
    } else if (auvmpc_smoke_starts(cmd, "mpc")) {
#ifdef AUVMPC_SMOKE_HAVE_MPC
        auvmpc_smoke_mpc(&f);
#else
        auvmpc_fmt_str(&f, "mpc unavailable (core library not built in)");
#endif
    } else if (auvmpc_smoke_starts(cmd, "store ")) {
        const char *text = cmd + 6;
        size_t len = 0u;
        auvmpc_err_t err;
        while (text[len] != '\0') {
            ++len;
        }
        err = auvmpc_board_storage_write(0u, text, len + 1u);
        auvmpc_fmt_str(&f, "store ");
        auvmpc_fmt_str(&f, auvmpc_smoke_err_name(err));
    } else if (auvmpc_smoke_starts(cmd, "load")) {
        static char stored[AUVMPC_SMOKE_LINE];
        auvmpc_err_t err = auvmpc_board_storage_read(0u, stored, sizeof stored);
        stored[sizeof stored - 1u] = '\0';
        auvmpc_fmt_str(&f, "load ");
        auvmpc_fmt_str(&f, auvmpc_smoke_err_name(err));
        auvmpc_fmt_char(&f, ' ');
        auvmpc_fmt_str(&f, stored);
    } else if (auvmpc_smoke_starts(cmd, "psave ")) {
        const char *text = cmd + 6;
        size_t len = 0u;
        while (text[len] != '\0') {
            ++len;
        }
        auvmpc_fmt_str(&f, auvmpc_hal_storage_save((const uint8_t *)text, len) ? "psave ok" : "psave failed");
    } else if (auvmpc_smoke_starts(cmd, "pload")) {
        static uint8_t image[AUVMPC_HAL_STORAGE_MAX + 1u];
        size_t len = 0u;
        if (auvmpc_hal_storage_load(image, AUVMPC_HAL_STORAGE_MAX, &len)) {
            image[len] = 0u;
            auvmpc_fmt_str(&f, "pload ok ");
            auvmpc_fmt_str(&f, (const char *)image);
        } else {
            auvmpc_fmt_str(&f, "pload none");
        }
    } else if (auvmpc_smoke_starts(cmd, "ptorn")) {
        /* Knows hal_mps2.c's layout: 4 KiB pages, 16-byte header with the
         * sequence number at offset 4, data from offset 16. */
        uint32_t seq0 = 0u;
        uint32_t seq1 = 0u;
        uint8_t byte = 0u;
        size_t at;
        (void)auvmpc_board_storage_read(4u, &seq0, sizeof seq0);
        (void)auvmpc_board_storage_read(4096u + 4u, &seq1, sizeof seq1);
        at = ((int32_t)(seq1 - seq0) > 0) ? 4096u + 16u : 16u;
        (void)auvmpc_board_storage_read(at, &byte, 1u);
        byte ^= 0x55u;
        (void)auvmpc_board_storage_write(at, &byte, 1u);
        auvmpc_fmt_str(&f, "ptorn page=");
        auvmpc_fmt_u64(&f, (uint64_t)(at / 4096u));
    } else if (auvmpc_smoke_starts(cmd, "stats")) {
        unsigned i;
        auvmpc_fmt_str(&f, "stats");
        for (i = 0u; i < (unsigned)AUVMPC_BOARD_UART_COUNT; ++i) {
            auvmpc_board_uart_stats_t s = auvmpc_board_uart_stats((auvmpc_board_uart_t)i);
            auvmpc_fmt_str(&f, " uart");
            auvmpc_fmt_u64(&f, i);
            auvmpc_fmt_str(&f, "=");
            auvmpc_fmt_u64(&f, s.rx_bytes);
            auvmpc_fmt_char(&f, '/');
            auvmpc_fmt_u64(&f, s.rx_dropped);
            auvmpc_fmt_char(&f, '/');
            auvmpc_fmt_u64(&f, s.tx_bytes);
            auvmpc_fmt_char(&f, '/');
            auvmpc_fmt_u64(&f, s.tx_dropped);
        }
    } else if (auvmpc_smoke_starts(cmd, "fault ")) {
        auvmpc_smoke_fault(cmd + 6, &f);
    } else {
        auvmpc_fmt_str(&f, "error unknown command");
    }
    auvmpc_smoke_reply(uart, &f);
}

static void auvmpc_smoke_feed(auvmpc_board_uart_t uart, uint8_t byte)
{
    auvmpc_smoke_line_t *l = &auvmpc_smoke_lines[uart];
    if (byte == (uint8_t)'\r') {
        return;
    }
    if (byte == (uint8_t)'\n') {
        l->buf[l->len] = '\0';
        if (l->overflow) {
            static const char msg[] = "error line too long\r\n";
            (void)auvmpc_board_uart_write_all(uart, (const uint8_t *)msg, sizeof msg - 1u);
        } else if (l->len > 0u) {
            auvmpc_smoke_command(uart, l->buf);
        }
        l->len = 0u;
        l->overflow = false;
        return;
    }
    if (l->len + 1u < AUVMPC_SMOKE_LINE) {
        l->buf[l->len++] = (char)byte;
    } else {
        l->overflow = true;
    }
}

int main(void)
{
    uint8_t chunk[64];
    unsigned u;
    size_t n;
    size_t i;

    auvmpc_board_init();
    (void)auvmpc_board_console_write("auvmpc smoke: mps2-an386 up\r\n");
    for (;;) {
        bool any = false;
        for (u = 0u; u < (unsigned)AUVMPC_BOARD_UART_COUNT; ++u) {
            n = auvmpc_board_uart_read((auvmpc_board_uart_t)u, chunk, sizeof chunk);
            for (i = 0u; i < n; ++i) {
                auvmpc_smoke_feed((auvmpc_board_uart_t)u, chunk[i]);
            }
            any = any || (n > 0u);
        }
        if (!any) {
            auvmpc_board_idle();
        }
    }
}
