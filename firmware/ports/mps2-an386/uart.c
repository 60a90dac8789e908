/*
 * CMSDK APB UART driver: interrupt driven, one ring per direction per UART.
 *
 * The CMSDK UART holds one byte each way. Receive: the RX interrupt moves
 * bytes from the data register into the ring. When the ring is full the
 * handler leaves the byte in the UART and turns the RX interrupt off; read()
 * drains the UART again once it has made room. On a real board that is an
 * overrun (counted from STATE.RXOVERRUN); under QEMU it is back-pressure:
 * QEMU delivers the next byte only after the data register is read, so no
 * byte is ever lost there.
 *
 * Transmit: write() queues into the ring and starts the pump; the TX
 * interrupt (TXFULL going from set to clear) continues it. Under QEMU the
 * UART hands a byte to the chardev at once, so the pump usually empties the
 * ring in one go; when the host is slow, TXFULL stays set and the interrupt
 * resumes the pump when QEMU has written the byte out.
 *
 * Ordering in the handlers: clear the interrupt status first, then service
 * the data register, so a byte that arrives in between raises the interrupt
 * again instead of being stranded.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "board.h"
#include "mps2_an386_regs.h"
#include "port_internal.h"

/* The rings' sizes are checked in board_common.h. */

/** 115200 baud at 25 MHz (QEMU checks only that the divisor is >= 16). */
#define AUVMPC_UART_BAUDDIV_115200 217u

typedef struct {
    uint32_t base;
    /* Free-running indices; the ring position is index & (size - 1). */
    volatile uint16_t rx_head; /* written by the RX handler (or drain under mask) */
    volatile uint16_t rx_tail; /* written by read() */
    volatile uint16_t tx_head; /* written by write() */
    volatile uint16_t tx_tail; /* written by the pump, under mask or in the handler */
    volatile bool rx_throttled;
    auvmpc_board_uart_stats_t stats;
    uint8_t rx[AUVMPC_BOARD_RX_RING];
    uint8_t tx[AUVMPC_BOARD_TX_RING];
} auvmpc_uart_state_t;

static auvmpc_uart_state_t auvmpc_uarts[AUVMPC_BOARD_UART_COUNT];

static const uint32_t auvmpc_uart_bases[AUVMPC_BOARD_UART_COUNT] = {
    AUVMPC_UART0_BASE, AUVMPC_UART1_BASE, AUVMPC_UART2_BASE
};

static uint16_t auvmpc_ring_used(uint16_t head, uint16_t tail)
{
    return (uint16_t)(head - tail);
}

/* Move bytes from the data register into the receive ring. Called with the
 * UART's RX interrupt unable to pre-empt (in its handler or under mask).
 *
 * Listening again after a full ring: RX_INTEN goes on first, then the data
 * register is looked at once more. The UART raises its RX interrupt for a
 * byte that arrives while RX_INTEN is on (QEMU 7.2's model sets INTSTATUS.RX
 * only then), so a byte that came in between, while the ring was being
 * drained with RX_INTEN off, would otherwise sit there for good: no
 * interrupt, read() no longer draining, and QEMU holding every later byte
 * back. Bounded: at most one ring of bytes, plus the re-enable pass. */
static void auvmpc_uart_rx_drain(auvmpc_uart_state_t *u)
{
    uint32_t n;
    uint32_t state;
    uint32_t ctrl;

    for (n = 0u; n < AUVMPC_BOARD_RX_RING + 2u; ++n) {
        state = AUVMPC_UART_STATE(u->base);
        if ((state & AUVMPC_UART_STATE_RXOVR) != 0u) {
            AUVMPC_UART_STATE(u->base) = AUVMPC_UART_STATE_RXOVR; /* W1C */
            u->stats.rx_dropped++;
        }
        if ((state & AUVMPC_UART_STATE_RXFULL) == 0u) {
            if (!u->rx_throttled) {
                break;
            }
            u->rx_throttled = false;
            AUVMPC_UART_CTRL(u->base) |= AUVMPC_UART_CTRL_RX_INTEN;
            continue; /* the look once more */
        }
        if (auvmpc_ring_used(u->rx_head, u->rx_tail) >= AUVMPC_BOARD_RX_RING) {
            /* Full: leave the byte in the UART, stop the interrupt until
             * read() makes room. */
            ctrl = AUVMPC_UART_CTRL(u->base);
            AUVMPC_UART_CTRL(u->base) = ctrl & ~AUVMPC_UART_CTRL_RX_INTEN;
            u->rx_throttled = true;
            return;
        }
        u->rx[u->rx_head & (AUVMPC_BOARD_RX_RING - 1u)] = (uint8_t)AUVMPC_UART_DATA(u->base);
        u->rx_head = (uint16_t)(u->rx_head + 1u);
        u->stats.rx_bytes++;
    }
}

/* Hand queued bytes to the UART while it has room. Same context rule as
 * auvmpc_uart_rx_drain. The indices in locals: nothing else moves tx_tail
 * meanwhile, and bytes write() queues after the read of tx_head are pumped
 * by its own call. */
static void auvmpc_uart_tx_pump(auvmpc_uart_state_t *u)
{
    const uint32_t base = u->base;
    const uint16_t head = u->tx_head;
    uint16_t tail = u->tx_tail;
    uint32_t n;
    for (n = 0u; n < AUVMPC_BOARD_TX_RING && tail != head; ++n) {
        if ((AUVMPC_UART_STATE(base) & AUVMPC_UART_STATE_TXFULL) != 0u) {
            break;
        }
        AUVMPC_UART_DATA(base) = u->tx[tail & (AUVMPC_BOARD_TX_RING - 1u)];
        tail = (uint16_t)(tail + 1u);
    }
    u->tx_tail = tail;
    u->stats.tx_bytes += n;
}

static void auvmpc_uart_rx_isr(auvmpc_uart_state_t *u)
{
    AUVMPC_UART_INTSTATUS(u->base) = AUVMPC_UART_INT_RX;
    auvmpc_uart_rx_drain(u);
}

static void auvmpc_uart_tx_isr(auvmpc_uart_state_t *u)
{
    AUVMPC_UART_INTSTATUS(u->base) = AUVMPC_UART_INT_TX;
    auvmpc_uart_tx_pump(u);
}

void auvmpc_isr_uart0_rx(void) { auvmpc_uart_rx_isr(&auvmpc_uarts[0]); }
void auvmpc_isr_uart0_tx(void) { auvmpc_uart_tx_isr(&auvmpc_uarts[0]); }
void auvmpc_isr_uart1_rx(void) { auvmpc_uart_rx_isr(&auvmpc_uarts[1]); }
void auvmpc_isr_uart1_tx(void) { auvmpc_uart_tx_isr(&auvmpc_uarts[1]); }
void auvmpc_isr_uart2_rx(void) { auvmpc_uart_rx_isr(&auvmpc_uarts[2]); }
void auvmpc_isr_uart2_tx(void) { auvmpc_uart_tx_isr(&auvmpc_uarts[2]); }

void auvmpc_port_uart_init(void)
{
    static const uint8_t irqs[AUVMPC_BOARD_UART_COUNT][2] = {
        { AUVMPC_IRQ_UART0_RX, AUVMPC_IRQ_UART0_TX },
        { AUVMPC_IRQ_UART1_RX, AUVMPC_IRQ_UART1_TX },
        { AUVMPC_IRQ_UART2_RX, AUVMPC_IRQ_UART2_TX },
    };
    unsigned i;
    unsigned k;

    for (i = 0u; i < AUVMPC_BOARD_UART_COUNT; ++i) {
        auvmpc_uart_state_t *u = &auvmpc_uarts[i];
        u->base = auvmpc_uart_bases[i];
        AUVMPC_UART_CTRL(u->base) = 0u;
        AUVMPC_UART_BAUDDIV(u->base) = AUVMPC_UART_BAUDDIV_115200;
        AUVMPC_UART_STATE(u->base) = AUVMPC_UART_STATE_RXOVR | AUVMPC_UART_STATE_TXOVR;
        AUVMPC_UART_INTSTATUS(u->base) = 0xFu;
        AUVMPC_UART_CTRL(u->base) = AUVMPC_UART_CTRL_TX_EN | AUVMPC_UART_CTRL_RX_EN |
                                    AUVMPC_UART_CTRL_TX_INTEN | AUVMPC_UART_CTRL_RX_INTEN;
        for (k = 0u; k < 2u; ++k) {
            AUVMPC_NVIC_IPR(irqs[i][k]) = (uint8_t)AUVMPC_PORT_PRIO_UART;
            AUVMPC_NVIC_ICPR0 = 1u << irqs[i][k];
            AUVMPC_NVIC_ISER0 = 1u << irqs[i][k];
        }
    }
}

int auvmpc_port_uart_rx_pending(void)
{
    unsigned i;
    for (i = 0u; i < AUVMPC_BOARD_UART_COUNT; ++i) {
        const auvmpc_uart_state_t *u = &auvmpc_uarts[i];
        if (u->rx_head != u->rx_tail ||
            (AUVMPC_UART_STATE(u->base) & AUVMPC_UART_STATE_RXFULL) != 0u) {
            return 1;
        }
    }
    return 0;
}

static auvmpc_uart_state_t *auvmpc_uart_get(auvmpc_board_uart_t uart)
{
    unsigned i = (unsigned)uart;
    if (i >= (unsigned)AUVMPC_BOARD_UART_COUNT || auvmpc_uarts[i].base == 0u) {
        return NULL;
    }
    return &auvmpc_uarts[i];
}

size_t auvmpc_board_uart_tx_free(auvmpc_board_uart_t uart)
{
    const auvmpc_uart_state_t *u = auvmpc_uart_get(uart);
    if (u == NULL) {
        return 0u;
    }
    return AUVMPC_BOARD_TX_RING - auvmpc_ring_used(u->tx_head, u->tx_tail);
}

size_t auvmpc_board_uart_write(auvmpc_board_uart_t uart, const uint8_t *data, size_t len)
{
    auvmpc_uart_state_t *u = auvmpc_uart_get(uart);
    size_t room;
    size_t i;
    uint16_t head;
    uint32_t mask;

    if (u == NULL || data == NULL || len == 0u) {
        return 0u;
    }
    room = auvmpc_board_uart_tx_free(uart);
    if (len > room) {
        len = room;
    }
    head = u->tx_head;
    for (i = 0u; i < len; ++i) {
        u->tx[(uint16_t)(head + i) & (AUVMPC_BOARD_TX_RING - 1u)] = data[i];
    }
    mask = auvmpc_port_irq_save();
    u->tx_head = (uint16_t)(head + len);
    auvmpc_uart_tx_pump(u);
    auvmpc_port_irq_restore(mask);
    return len;
}

bool auvmpc_board_uart_write_all(auvmpc_board_uart_t uart, const uint8_t *data, size_t len)
{
    auvmpc_uart_state_t *u = auvmpc_uart_get(uart);
    if (u == NULL || (data == NULL && len > 0u)) {
        return false;
    }
    if (len > auvmpc_board_uart_tx_free(uart)) {
        u->stats.tx_dropped += (uint32_t)len;
        return false;
    }
    return auvmpc_board_uart_write(uart, data, len) == len;
}

size_t auvmpc_board_uart_read(auvmpc_board_uart_t uart, uint8_t *buf, size_t cap)
{
    auvmpc_uart_state_t *u = auvmpc_uart_get(uart);
    size_t n = 0u;
    uint16_t tail;
    uint16_t head;
    uint32_t mask;

    if (u == NULL || buf == NULL || cap == 0u) {
        return 0u;
    }
    tail = u->rx_tail;
    head = u->rx_head;
    while (n < cap && tail != head) {
        buf[n++] = u->rx[tail & (AUVMPC_BOARD_RX_RING - 1u)];
        tail = (uint16_t)(tail + 1u);
    }
    u->rx_tail = tail;
    if (u->rx_throttled) {
        mask = auvmpc_port_irq_save();
        auvmpc_uart_rx_drain(u);
        auvmpc_port_irq_restore(mask);
    }
    return n;
}

auvmpc_board_uart_stats_t auvmpc_board_uart_stats(auvmpc_board_uart_t uart)
{
    const auvmpc_uart_state_t *u = auvmpc_uart_get(uart);
    auvmpc_board_uart_stats_t zero = { 0u, 0u, 0u, 0u };
    return (u == NULL) ? zero : u->stats;
}

size_t auvmpc_board_console_write(const char *text)
{
    size_t len = 0u;
    if (text == NULL) {
        return 0u;
    }
    while (text[len] != '\0' && len < AUVMPC_BOARD_TX_RING) {
        ++len;
    }
    return auvmpc_board_uart_write(AUVMPC_BOARD_UART_CONSOLE, (const uint8_t *)text, len);
}

bool auvmpc_board_uart_flush(auvmpc_board_uart_t uart, uint32_t timeout_us)
{
    const uint64_t start = auvmpc_board_time_us();
    const auvmpc_uart_state_t *u = auvmpc_uart_get(uart);
    if (u == NULL) {
        return false;
    }
    while (u->tx_tail != u->tx_head) {
        if (auvmpc_board_time_us() - start > (uint64_t)timeout_us) {
            return false;
        }
        /* The TX interrupt or the 1 ms SysTick wakes this. */
        __asm__ volatile("wfi" ::: "memory");
    }
    return true;
}
