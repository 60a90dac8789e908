/*
 * STM32F405 USART driver: interrupt driven, one ring per direction per USART
 * (USART1 MAVLink, USART2 SLCAN, USART3 console; board.h).
 *
 * Receive: RXNE interrupt moves the data register into the ring; when the
 * ring is full the byte is dropped and counted (on the part the sender does
 * not wait; under QEMU the next byte comes only after DR is read, so the
 * handler turns RXNEIE off and masks the USART's NVIC line instead, and
 * read() undoes both: no loss).
 * An overrun (ORE, the part only) is counted. Transmit: write queues into
 * the ring and enables TXEIE; the handler feeds DR while TXE is set and turns
 * TXEIE off when the ring is empty. QEMU's model sends each byte at once and
 * keeps TXE set, so one interrupt empties the ring.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "board.h"
#include "port_internal.h"
#include "stm32f405_regs.h"

/* The rings' sizes are checked in board_common.h. */

/* BRR = f_pclk / baud with 16x oversampling (mantissa.fraction in 12.4). */
#define AUVMPC_BRR(pclk, baud) (((pclk) + (baud) / 2u) / (baud))

typedef struct {
    uint32_t base;
    uint8_t irq; /* its NVIC line */
    volatile uint16_t rx_head, rx_tail, tx_head, tx_tail; /* free-running indices */
    volatile bool rx_throttled;
    auvmpc_board_uart_stats_t stats;
    uint8_t rx[AUVMPC_BOARD_RX_RING];
    uint8_t tx[AUVMPC_BOARD_TX_RING];
} auvmpc_usart_t;

/* In SRAM (.bss), not CCM: a DMA-driven version of this driver would read and
 * write these rings, and DMA cannot reach the CCM. */
static auvmpc_usart_t auvmpc_usarts[AUVMPC_BOARD_UART_COUNT];

static const uint32_t auvmpc_usart_bases[AUVMPC_BOARD_UART_COUNT] = {
    AUVMPC_USART1_BASE, AUVMPC_USART2_BASE, AUVMPC_USART3_BASE
};
static const uint8_t auvmpc_usart_irqs[AUVMPC_BOARD_UART_COUNT] = {
    AUVMPC_IRQ_USART1, AUVMPC_IRQ_USART2, AUVMPC_IRQ_USART3
};

static bool auvmpc_usart_valid(auvmpc_board_uart_t uart)
{
    return (unsigned)uart < (unsigned)AUVMPC_BOARD_UART_COUNT;
}

/* Pins (AF7 on all three): USART1 PA9/PA10, USART2 PA2/PA3, USART3 PB10/PB11;
 * RX with pull-up. QEMU models no GPIO: the writes go nowhere. */
static void auvmpc_usart_pins(void)
{
    AUVMPC_RCC_AHB1ENR |= AUVMPC_RCC_AHB1ENR_GPIOA | AUVMPC_RCC_AHB1ENR_GPIOB;
    AUVMPC_RCC_APB2ENR |= AUVMPC_RCC_APB2ENR_USART1;
    AUVMPC_RCC_APB1ENR |= AUVMPC_RCC_APB1ENR_USART2 | AUVMPC_RCC_APB1ENR_USART3;
    AUVMPC_GPIO_MODER(AUVMPC_GPIOA_BASE) = (AUVMPC_GPIO_MODER(AUVMPC_GPIOA_BASE) & ~((3u << 4) | (3u << 6) | (3u << 18) | (3u << 20))) |
                                           (2u << 4) | (2u << 6) | (2u << 18) | (2u << 20);
    AUVMPC_GPIO_AFRL(AUVMPC_GPIOA_BASE) = (AUVMPC_GPIO_AFRL(AUVMPC_GPIOA_BASE) & ~((0xFu << 8) | (0xFu << 12))) |
                                          (7u << 8) | (7u << 12);
    AUVMPC_GPIO_AFRH(AUVMPC_GPIOA_BASE) = (AUVMPC_GPIO_AFRH(AUVMPC_GPIOA_BASE) & ~((0xFu << 4) | (0xFu << 8))) |
                                          (7u << 4) | (7u << 8);
    AUVMPC_GPIO_PUPDR(AUVMPC_GPIOA_BASE) = (AUVMPC_GPIO_PUPDR(AUVMPC_GPIOA_BASE) & ~((3u << 6) | (3u << 20))) |
                                           (1u << 6) | (1u << 20);
    AUVMPC_GPIO_MODER(AUVMPC_GPIOB_BASE) = (AUVMPC_GPIO_MODER(AUVMPC_GPIOB_BASE) & ~((3u << 20) | (3u << 22))) |
                                           (2u << 20) | (2u << 22);
    AUVMPC_GPIO_AFRH(AUVMPC_GPIOB_BASE) = (AUVMPC_GPIO_AFRH(AUVMPC_GPIOB_BASE) & ~((0xFu << 8) | (0xFu << 12))) |
                                          (7u << 8) | (7u << 12);
    AUVMPC_GPIO_PUPDR(AUVMPC_GPIOB_BASE) = (AUVMPC_GPIO_PUPDR(AUVMPC_GPIOB_BASE) & ~(3u << 22)) | (1u << 22);
}

void auvmpc_port_uart_init(void)
{
    static const uint32_t brr[AUVMPC_BOARD_UART_COUNT] = {
        AUVMPC_BRR(AUVMPC_BOARD_APB2_HZ, AUVMPC_BOARD_BAUD), AUVMPC_BRR(AUVMPC_BOARD_APB1_HZ, AUVMPC_BOARD_BAUD),
        AUVMPC_BRR(AUVMPC_BOARD_APB1_HZ, 115200u)
    };
    unsigned i;
    auvmpc_usart_pins();
    for (i = 0u; i < (unsigned)AUVMPC_BOARD_UART_COUNT; ++i) {
        auvmpc_usart_t *u = &auvmpc_usarts[i];
        const uint8_t irq = auvmpc_usart_irqs[i];
        u->base = auvmpc_usart_bases[i];
        u->irq = irq;
        AUVMPC_USART_CR1(u->base) = 0u;
        AUVMPC_USART_CR2(u->base) = 0u; /* 1 stop bit */
        AUVMPC_USART_CR3(u->base) = 0u;
        AUVMPC_USART_BRR(u->base) = brr[i];
        AUVMPC_USART_CR1(u->base) = AUVMPC_USART_CR1_UE | AUVMPC_USART_CR1_TE | AUVMPC_USART_CR1_RE |
                                    AUVMPC_USART_CR1_RXNEIE;
        AUVMPC_NVIC_IPR(irq) = (uint8_t)AUVMPC_PORT_PRIO_UART;
        AUVMPC_NVIC_ICPR(irq / 32u) = 1u << (irq % 32u);
        AUVMPC_NVIC_ISER(irq / 32u) = 1u << (irq % 32u);
    }
}

/* Receive what the data register holds (one byte on this USART). Runs once
 * per received byte (the USART has no FIFO; under QEMU the next byte comes
 * only after DR is read), so its instructions count in every control step a
 * byte arrives in: the indices are kept in registers and each register of
 * the USART is read once. */
static void auvmpc_usart_rx(auvmpc_usart_t *u, uint32_t base, uint32_t sr)
{
    uint16_t head;
    if ((sr & (AUVMPC_USART_SR_RXNE | AUVMPC_USART_SR_ORE)) != AUVMPC_USART_SR_RXNE) {
        /* Not the common case of a byte and no overrun: one test for it. */
        if ((sr & (AUVMPC_USART_SR_RXNE | AUVMPC_USART_SR_ORE)) == 0u) {
            return;
        }
        if ((sr & AUVMPC_USART_SR_ORE) != 0u) {
            u->stats.rx_dropped++; /* SR then DR read clears ORE */
        }
    }
    head = u->rx_head;
    if ((uint16_t)(head - u->rx_tail) >= AUVMPC_BOARD_RX_RING) {
        /* Full: leave the byte in DR and stop listening until read() makes
         * room. RXNEIE off is enough on the part; QEMU 7.2's model lowers its
         * interrupt line only when DR is read, so the level-sensitive line
         * would stay high and re-enter this handler forever (the thread that
         * drains the ring never runs again). The USART's NVIC line is
         * therefore masked too; read() unmasks both. */
        AUVMPC_USART_CR1(base) &= ~AUVMPC_USART_CR1_RXNEIE;
        AUVMPC_NVIC_ICER(u->irq / 32u) = 1u << (u->irq % 32u);
        u->rx_throttled = true;
        return;
    }
    u->rx[head & (AUVMPC_BOARD_RX_RING - 1u)] = (uint8_t)AUVMPC_USART_DR(base);
    u->rx_head = (uint16_t)(head + 1u);
    u->stats.rx_bytes++;
}

/* Feed DR from the ring while TXE is set; TXEIE on while bytes remain.
 * Called with the USART's interrupt unable to pre-empt (its handler, or
 * interrupts masked), so the tail is kept in a register and stored once.
 * Bounded by the ring's size. */
static void auvmpc_usart_tx(auvmpc_usart_t *u)
{
    const uint32_t base = u->base;
    const uint16_t head = u->tx_head;
    const uint16_t start = u->tx_tail;
    uint16_t tail = start;
    unsigned n;
    for (n = 0u; n < AUVMPC_BOARD_TX_RING && tail != head; ++n) {
        if ((AUVMPC_USART_SR(base) & AUVMPC_USART_SR_TXE) == 0u) {
            break;
        }
        AUVMPC_USART_DR(base) = u->tx[tail & (AUVMPC_BOARD_TX_RING - 1u)];
        tail = (uint16_t)(tail + 1u);
    }
    u->tx_tail = tail;
    u->stats.tx_bytes += (uint16_t)(tail - start);
    if (tail == head) {
        AUVMPC_USART_CR1(base) &= ~AUVMPC_USART_CR1_TXEIE;
    } else {
        AUVMPC_USART_CR1(base) |= AUVMPC_USART_CR1_TXEIE;
    }
}

/* CR1 is read once: only this handler (the three USARTs share one priority,
 * so none pre-empts another) and thread code with interrupts masked change
 * it, and the receive path touches RXNEIE only. */
static void auvmpc_usart_isr(auvmpc_usart_t *u)
{
    const uint32_t base = u->base;
    const uint32_t sr = AUVMPC_USART_SR(base);
    const uint32_t cr1 = AUVMPC_USART_CR1(base);
    if ((cr1 & AUVMPC_USART_CR1_RXNEIE) != 0u) {
        auvmpc_usart_rx(u, base, sr);
    }
    if ((cr1 & AUVMPC_USART_CR1_TXEIE) != 0u) {
        auvmpc_usart_tx(u);
    }
}

void auvmpc_isr_usart1(void) { auvmpc_usart_isr(&auvmpc_usarts[0]); }
void auvmpc_isr_usart2(void) { auvmpc_usart_isr(&auvmpc_usarts[1]); }
void auvmpc_isr_usart3(void) { auvmpc_usart_isr(&auvmpc_usarts[2]); }

bool auvmpc_board_uart_write_all(auvmpc_board_uart_t uart, const uint8_t *data, size_t len)
{
    auvmpc_usart_t *u;
    size_t i;
    uint32_t mask;
    if (!auvmpc_usart_valid(uart) || (data == NULL && len > 0u)) {
        return false;
    }
    u = &auvmpc_usarts[uart];
    if (len > AUVMPC_BOARD_TX_RING - (uint16_t)(u->tx_head - u->tx_tail)) {
        u->stats.tx_dropped += (uint32_t)len;
        return false;
    }
    for (i = 0u; i < len; ++i) {
        u->tx[(uint16_t)(u->tx_head + i) & (AUVMPC_BOARD_TX_RING - 1u)] = data[i];
    }
    mask = auvmpc_port_irq_save();
    u->tx_head = (uint16_t)(u->tx_head + len);
    auvmpc_usart_tx(u);
    auvmpc_port_irq_restore(mask);
    return true;
}

size_t auvmpc_board_uart_tx_free(auvmpc_board_uart_t uart)
{
    const auvmpc_usart_t *u;
    if (!auvmpc_usart_valid(uart)) {
        return 0u;
    }
    u = &auvmpc_usarts[uart];
    return AUVMPC_BOARD_TX_RING - (uint16_t)(u->tx_head - u->tx_tail);
}

size_t auvmpc_board_uart_read(auvmpc_board_uart_t uart, uint8_t *buf, size_t cap)
{
    auvmpc_usart_t *u;
    size_t n = 0u;
    if (!auvmpc_usart_valid(uart) || buf == NULL) {
        return 0u;
    }
    u = &auvmpc_usarts[uart];
    while (n < cap && u->rx_tail != u->rx_head) {
        buf[n++] = u->rx[u->rx_tail & (AUVMPC_BOARD_RX_RING - 1u)];
        u->rx_tail++;
    }
    if (u->rx_throttled) {
        uint32_t mask = auvmpc_port_irq_save();
        u->rx_throttled = false;
        AUVMPC_USART_CR1(u->base) |= AUVMPC_USART_CR1_RXNEIE; /* the waiting byte raises it again */
        AUVMPC_NVIC_ISER(u->irq / 32u) = 1u << (u->irq % 32u);
        auvmpc_port_irq_restore(mask);
    }
    return n;
}

bool auvmpc_board_uart_flush(auvmpc_board_uart_t uart, uint32_t timeout_us)
{
    const uint64_t end = auvmpc_board_time_us() + timeout_us;
    const auvmpc_usart_t *u;
    if (!auvmpc_usart_valid(uart)) {
        return false;
    }
    u = &auvmpc_usarts[uart];
    while (u->tx_tail != u->tx_head) {
        if (auvmpc_board_time_us() >= end) {
            return false;
        }
        __asm__ volatile("dsb\n\twfi" ::: "memory");
    }
    return true;
}

auvmpc_board_uart_stats_t auvmpc_board_uart_stats(auvmpc_board_uart_t uart)
{
    auvmpc_board_uart_stats_t zero = { 0u, 0u, 0u, 0u };
    return auvmpc_usart_valid(uart) ? auvmpc_usarts[uart].stats : zero;
}

bool auvmpc_board_console_write(const char *text)
{
    size_t n = 0u;
    while (text != NULL && n < AUVMPC_BOARD_TX_RING && text[n] != '\0') {
        ++n;
    }
    return auvmpc_board_uart_write_all(AUVMPC_BOARD_UART_CONSOLE, (const uint8_t *)text, n);
}

int auvmpc_port_uart_rx_pending(void)
{
    unsigned i;
    for (i = 0u; i < (unsigned)AUVMPC_BOARD_UART_COUNT; ++i) {
        const auvmpc_usart_t *u = &auvmpc_usarts[i];
        if (u->rx_tail != u->rx_head || u->rx_throttled) {
            return 1;
        }
    }
    return 0;
}

void auvmpc_port_uart_put_polled(unsigned uart, const char *s, uint32_t len)
{
    uint32_t base, i, spin;
    if (uart >= (unsigned)AUVMPC_BOARD_UART_COUNT) {
        return;
    }
    base = auvmpc_usart_bases[uart];
    AUVMPC_USART_CR1(base) |= AUVMPC_USART_CR1_UE | AUVMPC_USART_CR1_TE;
    for (i = 0u; i < len; ++i) {
        for (spin = 0u; spin < 100000u && (AUVMPC_USART_SR(base) & AUVMPC_USART_SR_TXE) == 0u; ++spin) {
        }
        AUVMPC_USART_DR(base) = (uint8_t)s[i];
    }
}
