/*
 * cmocka tests of the Cortex-M4F boards' run-time helper replacements
 * (firmware/ports/common/rt_helpers.c), on the host: the float -> uint64_t
 * truncation against the C cast over a sweep of every float exponent and
 * mantissa pattern in [0, 2^64), and against libgcc's results outside it
 * (negatives and NaN 0, >= 2^64 and +Inf saturate); the 64-bit integer ->
 * float roundings against the host compiler's conversions (correctly
 * rounded, ties to even) on edge cases, ties and a pseudo-random sweep; the
 * 64-bit unsigned division and remainder against the host's on the
 * firmware's divisors, edge cases and a pseudo-random sweep.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "rt_helpers.h"

static float from_bits(uint32_t b)
{
    float f;
    memcpy(&f, &b, sizeof f);
    return f;
}

static void test_f2u64_in_range(void **state)
{
    uint32_t b;
    unsigned long checked = 0;
    (void)state;
    /* 0x5f800000 is 2^64: every pattern below it is a float in [0, 2^64). */
    for (b = 0u; b < 0x5f800000u; b += 4099u) {
        float x = from_bits(b);
        assert_true(auvmpc_rt_f2u64(x) == (uint64_t)x);
        ++checked;
    }
    for (b = 0x3f800000u - 4u; b < 0x3f800000u + 4u; ++b) { /* around 1 */
        assert_true(auvmpc_rt_f2u64(from_bits(b)) == (uint64_t)from_bits(b));
    }
    assert_true(auvmpc_rt_f2u64(from_bits(0x5f7fffffu)) == 0xffffff0000000000ull);
    assert_true(auvmpc_rt_f2u64(0.999f) == 0u);
    assert_true(auvmpc_rt_f2u64(16777217.0f) == 16777216u);
    assert_true(auvmpc_rt_f2u64(123456.75f) == 123456u);
    assert_true(checked > 300000ul);
}

static void test_f2u64_out_of_range(void **state)
{
    (void)state;
    assert_true(auvmpc_rt_f2u64(-0.0f) == 0u);
    assert_true(auvmpc_rt_f2u64(-0.5f) == 0u);
    assert_true(auvmpc_rt_f2u64(-1.0f) == 0u);
    assert_true(auvmpc_rt_f2u64(-3.0e38f) == 0u);
    assert_true(auvmpc_rt_f2u64(from_bits(0xff800000u)) == 0u);  /* -Inf */
    assert_true(auvmpc_rt_f2u64(from_bits(0x7fc00000u)) == 0u);  /* NaN */
    assert_true(auvmpc_rt_f2u64(from_bits(0xffc00001u)) == 0u);  /* -NaN */
    assert_true(auvmpc_rt_f2u64(from_bits(0x5f800000u)) == UINT64_MAX); /* 2^64 */
    assert_true(auvmpc_rt_f2u64(3.0e38f) == UINT64_MAX);
    assert_true(auvmpc_rt_f2u64(from_bits(0x7f800000u)) == UINT64_MAX); /* +Inf */
}

static void check_u64(uint64_t v)
{
    float got = auvmpc_rt_u64_to_f(v);
    float want = (float)v;
    assert_memory_equal(&got, &want, sizeof got);
    if (v <= (uint64_t)INT64_MAX) {
        float sgot = auvmpc_rt_i64_to_f((int64_t)v);
        float swant = (float)(int64_t)v;
        float ngot = auvmpc_rt_i64_to_f(-(int64_t)v);
        float nwant = (float)(-(int64_t)v);
        assert_memory_equal(&sgot, &swant, sizeof sgot);
        assert_memory_equal(&ngot, &nwant, sizeof ngot);
    }
}

static void test_64_to_float(void **state)
{
    uint64_t x = 0x9e3779b97f4a7c15ull;
    unsigned k;
    int s;
    float fmin;
    (void)state;
    check_u64(0u);
    check_u64(1u);
    check_u64(0xffffffffull);
    check_u64(0x100000000ull);
    check_u64(UINT64_MAX);
    check_u64((uint64_t)INT64_MAX);
    for (s = 33; s < 64; ++s) {
        uint64_t top = 1ull << s;
        uint64_t ulp = top >> 23;   /* the float spacing at 2^s */
        check_u64(top - 1u);
        check_u64(top + ulp / 2u);      /* tie: to even (down) */
        check_u64(top + ulp + ulp / 2u); /* tie: to even (up) */
        check_u64(top + ulp / 2u + 1u); /* above the tie */
        check_u64(top + ulp / 2u - 1u); /* below the tie */
    }
    for (k = 0u; k < 200000u; ++k) { /* xorshift64 */
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        check_u64(x);
        check_u64(x >> (k % 64u));
    }
    fmin = auvmpc_rt_i64_to_f(INT64_MIN);
    assert_true(fmin == -9223372036854775808.0f);
}

static void check_div(uint64_t n, uint64_t d)
{
    uint64_t r = 0xdeadu;
    uint64_t q = auvmpc_rt_udivmod64(n, d, &r);
    assert_true(q == n / d);
    assert_true(r == n % d);
    assert_true(auvmpc_rt_udivmod64(n, d, NULL) == n / d);
}

static void test_udivmod64(void **state)
{
    static const uint64_t divisors[] = {1u, 2u, 10u, 25u, 168u, 1000u, 0xffffu, 0x10000u, 1000000u,
                                        0xffffffffull, 0x100000000ull, 0x123456789abull,
                                        0x8000000000000000ull, UINT64_MAX};
    uint64_t x = 0x243f6a8885a308d3ull;
    uint64_t r = 0u;
    unsigned k;
    size_t j;
    (void)state;
    for (j = 0; j < sizeof divisors / sizeof divisors[0]; ++j) {
        check_div(0u, divisors[j]);
        check_div(divisors[j], divisors[j]);
        check_div(divisors[j] - 1u, divisors[j]);
        check_div(UINT64_MAX, divisors[j]);
        check_div(0xffffffffull, divisors[j]);
        check_div(5400000000ull * 1000u, divisors[j]); /* 1.5 h in ns */
    }
    for (k = 0u; k < 200000u; ++k) { /* xorshift64: every magnitude of both */
        uint64_t n;
        uint64_t d;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        n = x >> (k % 64u);
        d = (x * 0x9e3779b97f4a7c15ull) >> ((k / 64u) % 64u);
        check_div(n, d == 0u ? 1u : d);
        check_div(n, divisors[k % (sizeof divisors / sizeof divisors[0])]);
    }
    assert_true(auvmpc_rt_udivmod64(7u, 0u, &r) == 0u && r == 7u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_f2u64_in_range),
        cmocka_unit_test(test_f2u64_out_of_range),
        cmocka_unit_test(test_64_to_float),
        cmocka_unit_test(test_udivmod64),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
