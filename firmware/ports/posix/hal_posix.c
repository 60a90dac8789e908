/*
 * hal.h for a Linux process. Each byte stream is a TCP server on 127.0.0.1.
 *
 * MAVLink: up to APP_MAV_CLIENTS peers at once (a navigation feed and ground
 * stations), plus an optional UDP peer (--udp-out HOST:PORT, as ArduPilot's
 * SITL sends to 14550). Every peer has its own receive buffer and framer: a
 * read hands the application whole MAVLink frames of one peer at a time, so
 * that the application's single parser never sees two peers' bytes
 * interleaved, and a peer that dies in the middle of a frame takes its
 * partial frame with it (a new connection starts with an empty buffer).
 * What the application writes goes to every peer (MAVLink from a vehicle is
 * broadcast; addressed messages carry their target), each TCP peer through
 * its own ring buffer: a peer whose buffer is full loses whole frames, never
 * part of one, and never holds up the others. When all slots are taken, a
 * new connection replaces the peer that has been silent longest, if it has
 * been silent for MAV_TALKING_US at least, and never the navigation source
 * (the peer that sent an ODOMETRY, which the port sees in the frames it hands
 * out): a station that is talking keeps its slot and the newcomer is
 * refused (closed at once, a line on stderr). The listen backlog takes
 * MAV_BACKLOG simultaneous connects without a retry.
 *
 * A peer's id (hal.h's auvmpc_hal_mav_peer) is its slot and a generation
 * count, so that bytes queued for a station that left never reach the one
 * that took its slot.
 *
 * SLCAN: one peer at a time (a new connection replaces the old one).
 * Output is flushed without blocking.
 */
#define _POSIX_C_SOURCE 200809L

#include "posix_port.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "hal.h"

#define TX_RING 65536u
#define MAV_CLIENTS 6
#define MAV_RX_BUF 8192u
#define MAV_TALKING_US 2000000u /* a peer heard from within this is talking: never replaced */
#define MAV_BACKLOG 64
#define MAV_MSG_ODOMETRY 331u

typedef struct {
    int listen_fd;
    int client_fd;
    uint16_t port;
    uint8_t tx[TX_RING];
    size_t tx_head; /* next byte to send */
    size_t tx_len;  /* bytes queued */
} posix_stream_t;

static posix_stream_t streams[AUVMPC_HAL_STREAM_COUNT]; /* the CAN one; MAVLink's listen_fd and port */

/* One MAVLink peer: TCP client, or the UDP socket (no ring: datagrams go out at once). */
typedef struct {
    int fd;
    bool closing;      /* gone, its frame in hand-off is finished first */
    bool pinned;       /* the navigation source: never replaced by a newcomer */
    uint8_t gen;       /* generation of the connection in this slot (peer ids) */
    uint64_t last_rx;  /* HAL clock of its last bytes */
    uint8_t tx[TX_RING];
    size_t tx_head, tx_len;
    uint8_t rx[MAV_RX_BUF];
    size_t rx_len;
} mav_peer_t;

static mav_peer_t mav_peers[MAV_CLIENTS + 1]; /* the last one is UDP */
static struct sockaddr_in udp_dest;
static bool udp_on = false;
static int handoff = -1;       /* peer whose frame is being handed out in pieces */
static size_t handoff_left = 0; /* bytes of it still to hand out */
static int rr_next = 0;        /* round robin over peers */
static int last_peer = 0;      /* slot of the bytes the last read returned */
static unsigned long mav_refused = 0; /* connections refused: every slot busy */
static auvmpc_posix_peer_fn peer_hook;
static void *peer_hook_ctx;

void auvmpc_posix_set_peer_hook(auvmpc_posix_peer_fn fn, void *ctx)
{
    peer_hook = fn;
    peer_hook_ctx = ctx;
}
static struct timespec t_start;

static int open_listener(uint16_t port, uint16_t *bound)
{
    struct sockaddr_in a;
    socklen_t alen = sizeof a;
    int one = 1;
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) {
        return -1;
    }
    (void)setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (bind(fd, (struct sockaddr *)&a, sizeof a) != 0 || listen(fd, MAV_BACKLOG) != 0 ||
        getsockname(fd, (struct sockaddr *)&a, &alen) != 0) {
        close(fd);
        return -1;
    }
    (void)fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
    *bound = ntohs(a.sin_port);
    return fd;
}

bool auvmpc_posix_start(uint16_t mavlink_port, uint16_t can_port, const char *path)
{
    const uint16_t ports[AUVMPC_HAL_STREAM_COUNT] = {mavlink_port, can_port};
    int s;
    clock_gettime(CLOCK_MONOTONIC, &t_start);
    if (!auvmpc_posix_storage_init(path)) {
        return false;
    }
    for (s = 0; s <= MAV_CLIENTS; ++s) {
        mav_peers[s].fd = -1;
    }
    for (s = 0; s < AUVMPC_HAL_STREAM_COUNT; ++s) {
        streams[s].client_fd = -1;
        streams[s].listen_fd = open_listener(ports[s], &streams[s].port);
        if (streams[s].listen_fd < 0) {
            fprintf(stderr, "auvmpc-fw: cannot listen on 127.0.0.1:%u: %s\n", (unsigned)ports[s], strerror(errno));
            return false;
        }
    }
    return true;
}

bool auvmpc_posix_udp_out(const char *host, uint16_t port)
{
    struct sockaddr_in a;
    mav_peer_t *u = &mav_peers[MAV_CLIENTS];
    int fd;
    memset(&udp_dest, 0, sizeof udp_dest);
    udp_dest.sin_family = AF_INET;
    udp_dest.sin_port = htons(port);
    if (port == 0 || inet_pton(AF_INET, host, &udp_dest.sin_addr) != 1) {
        fprintf(stderr, "auvmpc-fw: --udp-out %s:%u: expected an IPv4 address and a port 1..65535\n", host,
                (unsigned)port);
        return false;
    }
    fd = socket(AF_INET, SOCK_DGRAM, 0);
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = 0;
    a.sin_addr.s_addr = htonl(INADDR_ANY);
    if (fd < 0 || bind(fd, (struct sockaddr *)&a, sizeof a) != 0) {
        fprintf(stderr, "auvmpc-fw: --udp-out: cannot open a UDP socket: %s\n", strerror(errno));
        if (fd >= 0) {
            close(fd);
        }
        return false;
    }
    (void)fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
    u->fd = fd;
    u->rx_len = 0;
    udp_on = true;
    return true;
}

uint16_t auvmpc_posix_bound_port(int stream)
{
    return (stream >= 0 && stream < AUVMPC_HAL_STREAM_COUNT) ? streams[stream].port : 0u;
}

static void drop_client(posix_stream_t *st)
{
    if (st->client_fd >= 0) {
        close(st->client_fd);
    }
    st->client_fd = -1;
    st->tx_head = 0;
    st->tx_len = 0;
}

static void flush_stream(posix_stream_t *st)
{
    while (st->client_fd >= 0 && st->tx_len > 0) {
        size_t chunk = st->tx_len;
        ssize_t n;
        if (st->tx_head + chunk > TX_RING) {
            chunk = TX_RING - st->tx_head;
        }
        n = send(st->client_fd, st->tx + st->tx_head, chunk, MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n > 0) {
            st->tx_head = (st->tx_head + (size_t)n) % TX_RING;
            st->tx_len -= (size_t)n;
        } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
            return;
        } else {
            drop_client(st);
        }
    }
}

static void accept_clients(posix_stream_t *st)
{
    int fd = accept(st->listen_fd, NULL, NULL);
    int one = 1;
    if (fd < 0) {
        return;
    }
    drop_client(st);
    (void)fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
    (void)setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    st->client_fd = fd;
    /* Before any byte of the new peer is read: its parser starts afresh. */
    if (peer_hook != NULL) {
        peer_hook((int)(st - streams), peer_hook_ctx);
    }
}

/* ------------------------------------------------------------ MAVLink peers */

static uint64_t hal_now_us(void);

static void mav_drop(int i)
{
    mav_peer_t *p = &mav_peers[i];
    if (p->fd >= 0 && i < MAV_CLIENTS) {
        close(p->fd);
    }
    if (i < MAV_CLIENTS) {
        p->fd = -1;
        p->pinned = false;
    }
    p->tx_head = 0;
    p->tx_len = 0;
    if (handoff == i) {
        p->closing = true; /* its frame in hand-off is finished first */
    } else {
        p->rx_len = 0;
        p->closing = false;
    }
}

static void mav_flush(int i)
{
    mav_peer_t *p = &mav_peers[i];
    while (i < MAV_CLIENTS && p->fd >= 0 && p->tx_len > 0) {
        size_t chunk = p->tx_len;
        ssize_t n;
        if (p->tx_head + chunk > TX_RING) {
            chunk = TX_RING - p->tx_head;
        }
        n = send(p->fd, p->tx + p->tx_head, chunk, MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n > 0) {
            p->tx_head = (p->tx_head + (size_t)n) % TX_RING;
            p->tx_len -= (size_t)n;
        } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
            return;
        } else {
            mav_drop(i);
        }
    }
}

static void mav_accept(void)
{
    int guard;
    for (guard = 0; guard < MAV_CLIENTS; ++guard) {
        int fd = accept(streams[AUVMPC_HAL_STREAM_MAVLINK].listen_fd, NULL, NULL);
        int one = 1;
        int i, slot = -1;
        uint64_t oldest = UINT64_MAX;
        if (fd < 0) {
            return;
        }
        for (i = 0; i < MAV_CLIENTS && slot < 0; ++i) {
            if (mav_peers[i].fd < 0 && !mav_peers[i].closing) {
                slot = i;
            }
        }
        if (slot < 0) {
            /* All taken: the one silent longest, if it is silent, never the navigation source. */
            const uint64_t now = hal_now_us();
            for (i = 0; i < MAV_CLIENTS; ++i) {
                const mav_peer_t *c = &mav_peers[i];
                if (handoff != i && !c->pinned && now - c->last_rx >= MAV_TALKING_US && c->last_rx <= oldest) {
                    oldest = c->last_rx;
                    slot = i;
                }
            }
        }
        if (slot < 0) {
            close(fd);
            ++mav_refused;
            fprintf(stderr, "auvmpc-fw: MAVLink connection refused: all %d slots taken by talking stations (%lu refused)\n",
                    MAV_CLIENTS, mav_refused);
            continue;
        }
        if (mav_peers[slot].fd >= 0) {
            mav_drop(slot); /* all taken: the longest silent one goes */
        }
        (void)fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
        (void)setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        mav_peers[slot].fd = fd;
        mav_peers[slot].rx_len = 0; /* a new peer starts with an empty parser */
        mav_peers[slot].closing = false;
        mav_peers[slot].tx_head = 0;
        mav_peers[slot].tx_len = 0;
        mav_peers[slot].last_rx = hal_now_us();
        mav_peers[slot].pinned = false;
        mav_peers[slot].gen = (uint8_t)((mav_peers[slot].gen + 1u) & 0x1Fu);
    }
}

/* Receive what a peer has (without waiting) into its buffer. */
static void mav_fill(int i)
{
    mav_peer_t *p = &mav_peers[i];
    size_t room = MAV_RX_BUF - p->rx_len;
    ssize_t n;
    if (p->fd < 0 || p->closing || room == 0) {
        return;
    }
    if (i == MAV_CLIENTS) {
        /* UDP: one datagram per call; the peer's bytes only if they fit whole */
        uint8_t d[2048];
        n = recv(p->fd, d, sizeof d, MSG_DONTWAIT);
        if (n > 0 && (size_t)n <= room) {
            memcpy(p->rx + p->rx_len, d, (size_t)n);
            p->rx_len += (size_t)n;
            p->last_rx = hal_now_us();
        }
        return;
    }
    n = recv(p->fd, p->rx + p->rx_len, room, MSG_DONTWAIT);
    if (n > 0) {
        p->rx_len += (size_t)n;
        p->last_rx = hal_now_us();
    } else if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
        mav_drop(i); /* peer closed: its partial frame goes with it */
    }
}

/* Length of the MAVLink frame at b (n bytes there): 0 incomplete header,
 * -1 not the start of a frame (what the generated parser also skips). */
static long mav_frame_len(const uint8_t *b, size_t n)
{
    if (b[0] == 0xFDu) {
        if (n < 3u) {
            return 0;
        }
        if ((b[2] & ~0x01u) != 0u) {
            return -1; /* unknown incompatibility flags: the parser resyncs */
        }
        return 12L + (long)b[1] + ((b[2] & 0x01u) ? 13L : 0L);
    }
    if (b[0] == 0xFEu) {
        return n < 2u ? 0 : 8L + (long)b[1];
    }
    return -1;
}

/* The message id of a whole frame at b. */
static uint32_t mav_frame_msgid(const uint8_t *b)
{
    if (b[0] == 0xFDu) {
        return (uint32_t)b[7] | ((uint32_t)b[8] << 8) | ((uint32_t)b[9] << 16);
    }
    return b[5];
}

static void mav_consume(mav_peer_t *p, size_t k)
{
    memmove(p->rx, p->rx + k, p->rx_len - k);
    p->rx_len -= k;
}

/* Whole frames of one peer (or the next piece of a frame longer than cap). */
static size_t mav_read(uint8_t *buf, size_t cap)
{
    size_t out = 0;
    int step;
    if (handoff >= 0) {
        mav_peer_t *p = &mav_peers[handoff];
        const size_t k = handoff_left < cap ? handoff_left : cap;
        memcpy(buf, p->rx, k);
        mav_consume(p, k);
        last_peer = handoff;
        handoff_left -= k;
        if (handoff_left == 0) {
            if (p->closing) {
                p->rx_len = 0;
                p->closing = false;
            }
            handoff = -1;
        }
        return k;
    }
    mav_accept();
    for (step = 0; step <= MAV_CLIENTS; ++step) {
        const int i = (rr_next + step) % (MAV_CLIENTS + 1);
        mav_peer_t *p = &mav_peers[i];
        mav_fill(i);
        while (p->rx_len > 0) {
            const long len = mav_frame_len(p->rx, p->rx_len);
            size_t j = 0;
            if (len < 0) {
                /* not a frame start: skip to the next start byte */
                for (j = 1; j < p->rx_len && p->rx[j] != 0xFDu && p->rx[j] != 0xFEu; ++j) {
                }
                mav_consume(p, j);
                continue;
            }
            if (len == 0 || (size_t)len > p->rx_len) {
                break; /* incomplete: wait for the rest */
            }
            if (mav_frame_msgid(p->rx) == MAV_MSG_ODOMETRY) {
                p->pinned = true; /* the navigation source */
            }
            if (out + (size_t)len <= cap) {
                memcpy(buf + out, p->rx, (size_t)len);
                out += (size_t)len;
                mav_consume(p, (size_t)len);
                continue;
            }
            if (out == 0) {
                memcpy(buf, p->rx, cap);
                mav_consume(p, cap);
                handoff = i;
                handoff_left = (size_t)len - cap;
                out = cap;
            }
            break;
        }
        if (p->rx_len == MAV_RX_BUF) {
            p->rx_len = 0; /* cannot happen with frames <= 280 bytes; never wedge */
        }
        if (out > 0) {
            last_peer = i;
            rr_next = (i + 1) % (MAV_CLIENTS + 1);
            return out;
        }
    }
    return 0;
}

/* A whole frame is waiting in some peer's buffer (then service() must not sleep). */
static bool mav_frame_waiting(void)
{
    int i;
    if (handoff >= 0) {
        return true;
    }
    for (i = 0; i <= MAV_CLIENTS; ++i) {
        const mav_peer_t *p = &mav_peers[i];
        size_t j = 0;
        while (j < p->rx_len && p->rx[j] != 0xFDu && p->rx[j] != 0xFEu) {
            ++j;
        }
        if (j < p->rx_len) {
            const long len = mav_frame_len(p->rx + j, p->rx_len - j);
            if (len < 0 || (len > 0 && (size_t)len <= p->rx_len - j)) {
                return true; /* a frame, or a byte to skip */
            }
        }
    }
    return false;
}

static bool mav_write(const uint8_t *buf, size_t len)
{
    int i;
    bool any = false, taken = false;
    for (i = 0; i < MAV_CLIENTS; ++i) {
        mav_peer_t *p = &mav_peers[i];
        size_t k;
        if (p->fd < 0) {
            continue;
        }
        any = true;
        if (TX_RING - p->tx_len < len) {
            mav_flush(i);
            if (p->fd < 0 || TX_RING - p->tx_len < len) {
                continue; /* this peer loses the whole frame */
            }
        }
        for (k = 0; k < len; ++k) {
            p->tx[(p->tx_head + p->tx_len + k) % TX_RING] = buf[k];
        }
        p->tx_len += len;
        taken = true;
        mav_flush(i);
    }
    if (udp_on) {
        (void)sendto(mav_peers[MAV_CLIENTS].fd, buf, len, MSG_DONTWAIT, (struct sockaddr *)&udp_dest,
                     sizeof udp_dest);
        any = true;
        taken = true;
    }
    return any && taken; /* no peer: not sent (hal.h) */
}

static size_t mav_write_space(void)
{
    size_t best = 0;
    int i;
    bool any = false;
    for (i = 0; i < MAV_CLIENTS; ++i) {
        if (mav_peers[i].fd >= 0) {
            const size_t room = TX_RING - mav_peers[i].tx_len;
            any = true;
            best = room > best ? room : best;
        }
    }
    return any ? best : TX_RING;
}

/* Queue a frame for one peer's ring (TCP) or send it (UDP); false: not queued. */
static bool mav_write_one(int i, const uint8_t *buf, size_t len)
{
    mav_peer_t *p = &mav_peers[i];
    size_t k;
    if (i == MAV_CLIENTS) {
        return udp_on && sendto(p->fd, buf, len, MSG_DONTWAIT, (struct sockaddr *)&udp_dest, sizeof udp_dest) ==
                             (ssize_t)len;
    }
    if (p->fd < 0) {
        return false;
    }
    if (TX_RING - p->tx_len < len) {
        mav_flush(i);
        if (p->fd < 0 || TX_RING - p->tx_len < len) {
            return false; /* this peer loses the whole frame */
        }
    }
    for (k = 0; k < len; ++k) {
        p->tx[(p->tx_head + p->tx_len + k) % TX_RING] = buf[k];
    }
    p->tx_len += len;
    mav_flush(i);
    return true;
}

/* The slot of a peer id, or -1 when that connection is gone. */
static int mav_slot_of(uint8_t peer)
{
    const int i = (int)(peer & 0x07u);
    if (i == MAV_CLIENTS) {
        return udp_on ? i : -1;
    }
    if (i > MAV_CLIENTS || mav_peers[i].fd < 0 || mav_peers[i].gen != (uint8_t)(peer >> 3)) {
        return -1;
    }
    return i;
}

uint8_t auvmpc_hal_mav_peer(void)
{
    return (uint8_t)((unsigned)last_peer | ((unsigned)mav_peers[last_peer].gen << 3));
}

bool auvmpc_hal_mav_write_to(uint8_t peer, const uint8_t *buf, size_t len)
{
    const int i = mav_slot_of(peer);
    return i >= 0 && (buf != NULL || len == 0u) && mav_write_one(i, buf, len);
}

size_t auvmpc_hal_mav_write_space_to(uint8_t peer)
{
    const int i = mav_slot_of(peer);
    if (i < 0) {
        return 0u;
    }
    return i == MAV_CLIENTS ? TX_RING : TX_RING - mav_peers[i].tx_len;
}

void auvmpc_posix_service(int timeout_ms)
{
    struct pollfd p[2 * AUVMPC_HAL_STREAM_COUNT + MAV_CLIENTS + 1];
    int n = 0;
    int s;
    for (s = 0; s <= MAV_CLIENTS; ++s) {
        if (mav_peers[s].fd >= 0) {
            p[n].fd = mav_peers[s].fd;
            p[n].events = (short)(POLLIN | (mav_peers[s].tx_len > 0 ? POLLOUT : 0));
            p[n].revents = 0;
            ++n;
        }
    }
    for (s = 0; s < AUVMPC_HAL_STREAM_COUNT; ++s) {
        p[n].fd = streams[s].listen_fd;
        p[n].events = POLLIN;
        p[n].revents = 0;
        ++n;
        if (streams[s].client_fd >= 0) {
            p[n].fd = streams[s].client_fd;
            p[n].events = (short)(POLLIN | (streams[s].tx_len > 0 ? POLLOUT : 0));
            p[n].revents = 0;
            ++n;
        }
    }
    (void)poll(p, (nfds_t)n, mav_frame_waiting() ? 0 : timeout_ms);
    mav_accept();
    for (s = 0; s < MAV_CLIENTS; ++s) {
        mav_flush(s);
    }
    accept_clients(&streams[AUVMPC_HAL_STREAM_CAN]);
    flush_stream(&streams[AUVMPC_HAL_STREAM_CAN]);
}

void auvmpc_posix_stop(int timeout_ms)
{
    int s;
    int waited = 0;
    while (waited < timeout_ms) {
        bool pending = false;
        for (s = 0; s < AUVMPC_HAL_STREAM_COUNT; ++s) {
            flush_stream(&streams[s]);
            pending = pending || (streams[s].client_fd >= 0 && streams[s].tx_len > 0);
        }
        for (s = 0; s < MAV_CLIENTS; ++s) {
            mav_flush(s);
            pending = pending || (mav_peers[s].fd >= 0 && mav_peers[s].tx_len > 0);
        }
        if (!pending) {
            break;
        }
        (void)poll(NULL, 0, 5);
        waited += 5;
    }
    for (s = 0; s < MAV_CLIENTS; ++s) {
        handoff = -1;
        mav_drop(s);
    }
    if (mav_peers[MAV_CLIENTS].fd >= 0) {
        close(mav_peers[MAV_CLIENTS].fd);
        mav_peers[MAV_CLIENTS].fd = -1;
        udp_on = false;
    }
    for (s = 0; s < AUVMPC_HAL_STREAM_COUNT; ++s) {
        drop_client(&streams[s]);
        if (streams[s].listen_fd >= 0) {
            close(streams[s].listen_fd);
            streams[s].listen_fd = -1;
        }
    }
}

/* ------------------------------------------------------------------ hal.h */

size_t auvmpc_hal_read(auvmpc_hal_stream_t stream, uint8_t *buf, size_t cap)
{
    posix_stream_t *st;
    ssize_t n;
    if ((int)stream < 0 || stream >= AUVMPC_HAL_STREAM_COUNT || buf == NULL || cap == 0) {
        return 0;
    }
    if (stream == AUVMPC_HAL_STREAM_MAVLINK) {
        return mav_read(buf, cap);
    }
    st = &streams[stream];
    if (st->client_fd < 0) {
        accept_clients(st);
        if (st->client_fd < 0) {
            return 0;
        }
    }
    n = recv(st->client_fd, buf, cap, MSG_DONTWAIT);
    if (n > 0) {
        return (size_t)n;
    }
    if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
        drop_client(st); /* peer closed */
    }
    return 0;
}

bool auvmpc_hal_write(auvmpc_hal_stream_t stream, const uint8_t *buf, size_t len)
{
    posix_stream_t *st;
    size_t i;
    if ((int)stream < 0 || stream >= AUVMPC_HAL_STREAM_COUNT || (buf == NULL && len > 0)) {
        return false;
    }
    if (stream == AUVMPC_HAL_STREAM_MAVLINK) {
        return mav_write(buf, len);
    }
    st = &streams[stream];
    if (st->client_fd < 0) {
        return false; /* nobody listening: not sent (hal.h) */
    }
    if (TX_RING - st->tx_len < len) {
        flush_stream(st);
        if (TX_RING - st->tx_len < len) {
            return false;
        }
    }
    for (i = 0; i < len; ++i) {
        st->tx[(st->tx_head + st->tx_len + i) % TX_RING] = buf[i];
    }
    st->tx_len += len;
    flush_stream(st);
    return true;
}

size_t auvmpc_hal_write_space(auvmpc_hal_stream_t stream)
{
    if ((int)stream < 0 || stream >= AUVMPC_HAL_STREAM_COUNT) {
        return 0;
    }
    if (stream == AUVMPC_HAL_STREAM_MAVLINK) {
        return mav_write_space();
    }
    return TX_RING - streams[stream].tx_len;
}

static uint64_t hal_now_us(void)
{
    return auvmpc_hal_time_us();
}

uint64_t auvmpc_hal_time_us(void)
{
    struct timespec t;
    int64_t us;
    clock_gettime(CLOCK_MONOTONIC, &t);
    us = ((int64_t)t.tv_sec - (int64_t)t_start.tv_sec) * 1000000 + ((int64_t)t.tv_nsec - (int64_t)t_start.tv_nsec) / 1000;
    return us > 0 ? (uint64_t)us : 0u;
}
