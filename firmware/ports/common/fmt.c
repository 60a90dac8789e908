/* Tiny text formatter: see fmt.h. */
#include "fmt.h"

void auvmpc_fmt_init(auvmpc_fmt_t *f, char *buf, size_t cap)
{
    f->buf = buf;
    f->cap = (buf != NULL) ? cap : 0u;
    f->len = 0u;
    f->truncated = false;
    if (f->cap > 0u) {
        f->buf[0] = '\0';
    }
}

void auvmpc_fmt_char(auvmpc_fmt_t *f, char c)
{
    if (f->cap == 0u || f->len + 1u >= f->cap) {
        f->truncated = true;
        return;
    }
    f->buf[f->len++] = c;
    f->buf[f->len] = '\0';
}

void auvmpc_fmt_str(auvmpc_fmt_t *f, const char *s)
{
    if (s == NULL) {
        s = "(null)";
    }
    while (*s != '\0' && !f->truncated) {
        auvmpc_fmt_char(f, *s++);
    }
}

void auvmpc_fmt_u64(auvmpc_fmt_t *f, uint64_t v)
{
    char digits[20];
    unsigned n = 0u;
    do {
        digits[n++] = (char)('0' + (char)(v % 10u));
        v /= 10u;
    } while (v != 0u && n < sizeof digits);
    while (n > 0u) {
        auvmpc_fmt_char(f, digits[--n]);
    }
}

void auvmpc_fmt_i32(auvmpc_fmt_t *f, int32_t v)
{
    if (v < 0) {
        auvmpc_fmt_char(f, '-');
        /* -(v + 1) + 1 avoids overflow at INT32_MIN */
        auvmpc_fmt_u64(f, (uint64_t)(uint32_t)(-(v + 1)) + 1u);
    } else {
        auvmpc_fmt_u64(f, (uint64_t)(uint32_t)v);
    }
}

void auvmpc_fmt_hex32(auvmpc_fmt_t *f, uint32_t v)
{
    static const char hex[] = "0123456789abcdef";
    int shift;
    auvmpc_fmt_str(f, "0x");
    for (shift = 28; shift >= 0; shift -= 4) {
        auvmpc_fmt_char(f, hex[(v >> (unsigned)shift) & 0xFu]);
    }
}

void auvmpc_fmt_fixed(auvmpc_fmt_t *f, float v, unsigned decimals)
{
    uint32_t scale = 1u;
    unsigned i;
    float scaled;
    uint32_t whole;
    uint32_t frac;
    uint32_t mag;

    if (v != v) {
        auvmpc_fmt_str(f, "nan");
        return;
    }
    if (decimals > 6u) {
        decimals = 6u;
    }
    for (i = 0u; i < decimals; ++i) {
        scale *= 10u;
    }
    if (v < 0.0f) {
        auvmpc_fmt_char(f, '-');
        v = -v;
    }
    if (v > 3.0e38f) {
        auvmpc_fmt_str(f, "inf");
        return;
    }
    scaled = v * (float)scale + 0.5f;
    if (scaled >= 2.0e9f) {
        auvmpc_fmt_str(f, "big");
        return;
    }
    mag = (uint32_t)scaled;
    whole = mag / scale;
    frac = mag % scale;
    auvmpc_fmt_u64(f, whole);
    if (decimals > 0u) {
        uint32_t div = scale / 10u;
        auvmpc_fmt_char(f, '.');
        for (i = 0u; i < decimals; ++i) {
            auvmpc_fmt_char(f, (char)('0' + (char)((frac / div) % 10u)));
            div = (div > 1u) ? div / 10u : 1u;
        }
    }
}
