/**
 * @file fmt.h
 * @brief A tiny text formatter for the port (no printf in the firmware):
 *        appends strings, unsigned/signed decimals, hex words and fixed-point
 *        reals to a caller-owned buffer, truncating safely.
 *
 * Every function is O(digits), touches only the buffer and keeps it
 * NUL-terminated. When the buffer is full further text is dropped and
 * `truncated` is set.
 */
#ifndef AUVMPC_FMT_H
#define AUVMPC_FMT_H

#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

/** A text buffer being filled. Initialise with auvmpc_fmt_init(). */
typedef struct {
    char *buf;       /**< storage, cap bytes */
    size_t cap;      /**< capacity including the terminating NUL, >= 1 */
    size_t len;      /**< characters written, < cap */
    bool truncated;  /**< some text did not fit */
} auvmpc_fmt_t;

/** Start an empty text in buf[0..cap). cap must be >= 1 and buf not NULL;
 *  otherwise every append is a no-op. */
void auvmpc_fmt_init(auvmpc_fmt_t *f, char *buf, size_t cap);

/** Append a NUL-terminated string (NULL appends "(null)"). */
void auvmpc_fmt_str(auvmpc_fmt_t *f, const char *s);

/** Append one character. */
void auvmpc_fmt_char(auvmpc_fmt_t *f, char c);

/** Append an unsigned decimal. */
void auvmpc_fmt_u64(auvmpc_fmt_t *f, uint64_t v);

/** Append a signed decimal. */
void auvmpc_fmt_i32(auvmpc_fmt_t *f, int32_t v);

/** Append "0x" and exactly 8 hex digits. */
void auvmpc_fmt_hex32(auvmpc_fmt_t *f, uint32_t v);

/** Append a float as a fixed-point decimal with `decimals` digits (0..6),
 *  rounded; "nan", "inf", "-inf" for non-finite values and "big" beyond
 *  +-2e9 / 10^decimals. */
void auvmpc_fmt_fixed(auvmpc_fmt_t *f, float v, unsigned decimals);

#endif /* AUVMPC_FMT_H */
