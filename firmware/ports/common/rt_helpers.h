/**
 * @file rt_helpers.h
 * @brief Small replacements of compiler run-time helpers for the Cortex-M4F
 *        boards (docs/firmware-m4.md, "Flash"): same results, less flash.
 *
 * libgcc's float -> uint64_t conversion (__aeabi_f2ulz, what a C cast of a
 * float to uint64_t compiles to) goes through double precision, which links
 * the software double add, multiply and conversions (1.7 KB) into an image
 * that otherwise has no double arithmetic. rt_helpers.c defines it in
 * integer arithmetic on the float's bits, with libgcc's results for every
 * input, so the linker takes it instead of libgcc's. Likewise the 64-bit
 * integer -> float conversions (__aeabi_ul2f, __aeabi_l2f), which in libgcc
 * share the software float adder (0.6 KB) although the FPU converts 32 bits,
 * and the 64-bit division (__udivmoddi4, 0.7 KB in libgcc). On an FPU
 * image it also defines sqrtf as the one vsqrt.f32 it is: newlib's wrapper
 * only adds errno for x < 0 (the result the same default NaN), and errno
 * links newlib's reentrancy structure (0.1 KB of flash and RAM).
 */
#ifndef AUVMPC_RT_HELPERS_H
#define AUVMPC_RT_HELPERS_H

#include <stdint.h>

/**
 * x truncated to an unsigned 64-bit integer, as libgcc's __aeabi_f2ulz
 * computes it: the C cast for 0 <= x < 2^64; 0 for negatives and NaN;
 * UINT64_MAX for x >= 2^64 and +Inf. O(1), no stack beyond the call.
 */
uint64_t auvmpc_rt_f2u64(float x);

/**
 * v rounded to the nearest float (ties to even), as libgcc's __aeabi_ul2f.
 * O(1): at most 32 shifts, one FPU conversion and one exact multiply.
 */
float auvmpc_rt_u64_to_f(uint64_t v);

/** v rounded to the nearest float (ties to even), as libgcc's __aeabi_l2f. O(1). */
float auvmpc_rt_i64_to_f(int64_t v);

/**
 * n / d, and n % d in *rem (when rem is not NULL), for libgcc's 64-bit
 * unsigned division (__udivmoddi4, under __aeabi_uldivmod). d == 0 gives
 * 0 and rem n (__aeabi_uldivmod never passes 0). Cost: one hardware
 * division when both fit 32 bits; four when d < 2^16 (the firmware's
 * divisors: 10, 1000, the clock's MHz); else one compare-subtract per
 * quotient bit (at most 48; 14 for an uptime of hours in us / 10^6).
 */
uint64_t auvmpc_rt_udivmod64(uint64_t n, uint64_t d, uint64_t *rem);

#endif /* AUVMPC_RT_HELPERS_H */
