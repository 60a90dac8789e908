/*
 * hal.h for a Linux process. Each byte stream is a TCP server on 127.0.0.1
 * that serves one peer at a time (a new connection replaces the old one, so
 * a ground station that reconnects is never locked out). Output is queued in
 * a ring buffer per stream and flushed without blocking.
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
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "hal.h"

#define TX_RING 65536u
#define PATH_MAX_LEN 4096

typedef struct {
    int listen_fd;
    int client_fd;
    uint16_t port;
    uint8_t tx[TX_RING];
    size_t tx_head; /* next byte to send */
    size_t tx_len;  /* bytes queued */
} posix_stream_t;

static posix_stream_t streams[AUVMPC_HAL_STREAM_COUNT];
static auvmpc_posix_peer_fn peer_hook;
static void *peer_hook_ctx;

void auvmpc_posix_set_peer_hook(auvmpc_posix_peer_fn fn, void *ctx)
{
    peer_hook = fn;
    peer_hook_ctx = ctx;
}
static char storage_path[PATH_MAX_LEN];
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
    if (bind(fd, (struct sockaddr *)&a, sizeof a) != 0 || listen(fd, 4) != 0 ||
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
    if (strlen(path) >= sizeof storage_path) {
        fprintf(stderr, "auvmpc-fw: storage path too long\n");
        return false;
    }
    strcpy(storage_path, path);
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

void auvmpc_posix_service(int timeout_ms)
{
    struct pollfd p[2 * AUVMPC_HAL_STREAM_COUNT];
    int n = 0;
    int s;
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
    (void)poll(p, (nfds_t)n, timeout_ms);
    for (s = 0; s < AUVMPC_HAL_STREAM_COUNT; ++s) {
        accept_clients(&streams[s]);
        flush_stream(&streams[s]);
    }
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
        if (!pending) {
            break;
        }
        (void)poll(NULL, 0, 5);
        waited += 5;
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
    return TX_RING - streams[stream].tx_len;
}

uint64_t auvmpc_hal_time_us(void)
{
    struct timespec t;
    int64_t us;
    clock_gettime(CLOCK_MONOTONIC, &t);
    us = ((int64_t)t.tv_sec - (int64_t)t_start.tv_sec) * 1000000 + ((int64_t)t.tv_nsec - (int64_t)t_start.tv_nsec) / 1000;
    return us > 0 ? (uint64_t)us : 0u;
}

bool auvmpc_hal_storage_load(uint8_t *buf, size_t cap, size_t *len)
{
    FILE *f = fopen(storage_path, "rb");
    size_t n;
    if (f == NULL) {
        return false;
    }
    n = fread(buf, 1, cap, f);
    if (fgetc(f) != EOF) {
        fclose(f);
        return false; /* larger than the image can be */
    }
    fclose(f);
    *len = n;
    return true;
}

bool auvmpc_hal_storage_save(const uint8_t *buf, size_t len)
{
    char tmp[PATH_MAX_LEN + 8];
    FILE *f;
    bool ok;
    if (len > AUVMPC_HAL_STORAGE_MAX) {
        return false;
    }
    snprintf(tmp, sizeof tmp, "%s.tmp", storage_path);
    f = fopen(tmp, "wb");
    if (f == NULL) {
        return false;
    }
    ok = fwrite(buf, 1, len, f) == len;
    ok = (fflush(f) == 0) && ok;
    ok = (fsync(fileno(f)) == 0) && ok;
    ok = (fclose(f) == 0) && ok;
    /* rename() replaces the file atomically: the old image or the new one. */
    return ok && rename(tmp, storage_path) == 0;
}
