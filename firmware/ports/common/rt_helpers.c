/*
 * Compiler run-time helpers of the Cortex-M4F boards, smaller than libgcc's
 * and with its results (rt_helpers.h). Built into every board's image
 * (mk/board.mk, BOARD_COMMON_SRC) and into the host test
 * (tests/c/test_rt_helpers.c), which checks auvmpc_rt_f2u64 against the C
 * cast and libgcc's out-of-range results.
 */
#include "rt_helpers.h"

#include <math.h>
#include <string.h>

uint64_t auvmpc_rt_f2u64(float x)
{
    uint32_t bits;
    uint32_t expo;
    uint64_t mant;
    memcpy(&bits, &x, sizeof bits);
    expo = (bits >> 23) & 0xffu;
    if ((bits >> 31) != 0u) {
        return 0u; /* negative (and -0, -NaN): libgcc's d2uiz gives 0 */
    }
    if (expo == 0xffu) {
        return (bits & 0x7fffffu) != 0u ? 0u : UINT64_MAX; /* NaN 0, +Inf saturates */
    }
    if (expo < 127u) {
        return 0u; /* [0, 1), subnormals included */
    }
    if (expo >= 127u + 64u) {
        return UINT64_MAX; /* >= 2^64 saturates */
    }
    /* x = mant * 2^(expo - 150), mant < 2^24: exact shifts. */
    mant = (uint64_t)((bits & 0x7fffffu) | 0x800000u);
    return expo >= 150u ? mant << (expo - 150u) : mant >> (150u - expo);
}

float auvmpc_rt_u64_to_f(uint64_t v)
{
    uint32_t shift = 0u;
    uint32_t w;
    uint32_t scale_bits;
    float scale;
    if (v <= 0xffffffffu) {
        return (float)(uint32_t)v; /* one rounding, the FPU's */
    }
    while ((v >> shift) > 0xffffffffu) { /* at most 32 steps */
        ++shift;
    }
    /* The top 32 bits, with a sticky bit for the rest: rounding w to 24
     * bits rounds v to 24 bits (the sticky bit lies below the rounding bit). */
    w = (uint32_t)(v >> shift) | (uint32_t)((v & ((1ull << shift) - 1u)) != 0u);
    scale_bits = (127u + shift) << 23;
    memcpy(&scale, &scale_bits, sizeof scale);
    return (float)w * scale; /* times 2^shift: exact */
}

float auvmpc_rt_i64_to_f(int64_t v)
{
    return v < 0 ? -auvmpc_rt_u64_to_f(0u - (uint64_t)v) : auvmpc_rt_u64_to_f((uint64_t)v);
}

/* Number of significant bits of v > 0: 64 - (leading zeros). */
static int rt_bitlen(uint64_t v)
{
    uint32_t hi = (uint32_t)(v >> 32);
    uint32_t w = hi != 0u ? hi : (uint32_t)v;
    int n = hi != 0u ? 32 : 0;
#if defined(__GNUC__)
    return n + 32 - __builtin_clz(w);
#else
    while (w != 0u) { /* at most 32 steps */
        ++n;
        w >>= 1;
    }
    return n;
#endif
}

uint64_t auvmpc_rt_udivmod64(uint64_t n, uint64_t d, uint64_t *rem)
{
    uint64_t q = 0u;
    uint64_t r = 0u;
    int i;
    if (d == 0u) {
        r = n; /* not reached through __aeabi_uldivmod, which tests for 0 */
    } else if ((n >> 32) == 0u && (d >> 32) == 0u) {
        q = (uint32_t)n / (uint32_t)d;
        r = (uint32_t)n - (uint32_t)q * (uint32_t)d;
    } else if (d <= 0xffffu) {
        /* Four 16-bit digits, one hardware division each: the remainder
         * stays below d, so (rem << 16 | digit) fits 32 bits. */
        uint32_t dd = (uint32_t)d;
        uint32_t rr = 0u;
        for (i = 3; i >= 0; --i) {
            uint32_t cur = (rr << 16) | (uint32_t)((n >> (16 * i)) & 0xffffu);
            uint32_t qi = cur / dd;
            rr = cur - qi * dd;
            q = (q << 16) | qi;
        }
        r = rr;
    } else if (d > n) {
        r = n;
    } else {
        /* Shift-subtract over the quotient's bits only: d shifted up to n's
         * top bit, then one compare per bit (at most 48: d >= 2^16). */
        int s = rt_bitlen(n) - rt_bitlen(d);
        uint64_t dd = d << s;
        r = n;
        for (i = s; i >= 0; --i) {
            if (r >= dd) {
                r -= dd;
                q |= 1ull << i;
            }
            dd >>= 1;
        }
    }
    if (rem != NULL) {
        *rem = r;
    }
    return q;
}

#if defined(__ARM_EABI__) && defined(__GNUC__)
/* The run-time ABI's helper: base procedure call standard (the float in r0)
 * even in a hard-float image. */
__attribute__((pcs("aapcs"))) unsigned long long __aeabi_f2ulz(float x);
__attribute__((pcs("aapcs"))) unsigned long long __aeabi_f2ulz(float x)
{
    return auvmpc_rt_f2u64(x);
}
/* libgcc's __aeabi_uldivmod (assembly: the zero test, then the quotient
 * in r0:r1 and the remainder in r2:r3) calls this one; its own C version
 * is 0.7 KB. Ordinary procedure call standard, as libgcc2.c's. */
unsigned long long __udivmoddi4(unsigned long long n, unsigned long long d, unsigned long long *rem);
__attribute__((used)) unsigned long long __udivmoddi4(unsigned long long n, unsigned long long d, unsigned long long *rem)
{
    uint64_t r = 0u;
    uint64_t q = auvmpc_rt_udivmod64((uint64_t)n, (uint64_t)d, &r);
    if (rem != NULL) {
        *rem = (unsigned long long)r;
    }
    return (unsigned long long)q;
}
__attribute__((pcs("aapcs"))) float __aeabi_ul2f(unsigned long long v);
__attribute__((pcs("aapcs"))) float __aeabi_ul2f(unsigned long long v)
{
    return auvmpc_rt_u64_to_f((uint64_t)v);
}
/* newlib's sqrtf is __ieee754_sqrtf (one vsqrt on this FPU), then errno
 * for x < 0 with 0.0f / 0.0f as the result: the same default NaN that vsqrt
 * gives. Without the wrapper, errno and newlib's reentrancy structure (0.1 KB
 * of flash and of RAM) leave the image; GCC's inline vsqrt calls this only
 * when the result is NaN. */
#if defined(__ARM_FP)
float sqrtf(float x)
{
    float r;
    __asm__("vsqrt.f32 %0, %1" : "=t"(r) : "t"(x));
    return r;
}
#endif
__attribute__((pcs("aapcs"))) float __aeabi_l2f(long long v);
__attribute__((pcs("aapcs"))) float __aeabi_l2f(long long v)
{
    return auvmpc_rt_i64_to_f((int64_t)v);
}
#endif
