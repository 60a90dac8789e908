/*
 * auvmpc-fw for Linux: the firmware application as a process.
 *
 *   auvmpc-fw [--mavlink-port N] [--can-port N] [--storage FILE] [--udp-out HOST:PORT]
 *
 * MAVLink 2 on TCP 127.0.0.1:N (default 5760; several peers at once, and
 * with --udp-out also as UDP datagrams to HOST:PORT), SLCAN on 127.0.0.1:N (default
 * 5761), parameters and the signing key in FILE (default auvmpc-fw.storage).
 * Port 0 picks a free port; the ports in use are printed on the first line
 * of stdout. SIGINT or SIGTERM stops it cleanly (exit status 0), after three
 * lines of the CAN link's counters (what the SLCAN parser and the DroneCAN
 * receiver dropped).
 *
 * The firmware itself is the shared main loop (firmware/ports/common/fw_main.c):
 * the application with the thruster link (firmware/app/can_link.h: allocation
 * tau -> 8 thrusters, one DroneCAN RawCommand per ODOMETRY) as its actuator
 * sink and ESC telemetry source; the link's CAN frames go over SLCAN on the
 * CAN TCP port (firmware/app/can_slcan.c). This file holds the hooks.
 */
#define _POSIX_C_SOURCE 200809L
#define _XOPEN_SOURCE 700 /* realpath */

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app.h"
#include "can_link.h"
#include "can_slcan.h"
#include "fw_main.h"
#include "hal.h"
#include "posix_port.h"

static volatile sig_atomic_t stop_requested = 0;

/* The storage file, whose absolute path the DroneCAN unique id hashes. */
static const char *storage_path = "auvmpc-fw.storage";

/* A new TCP client on a stream: its parser starts afresh (the old peer may
 * have left half a frame or half a line). */
static void on_new_peer(int stream, void *ctx)
{
    (void)ctx;
    if (stream == AUVMPC_HAL_STREAM_MAVLINK) {
        auvmpc_app_link_restart();
    } else if (stream == AUVMPC_HAL_STREAM_CAN) {
        auvmpc_can_slcan_peer_changed();
    }
}

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

/* What the CAN link dropped and counted, for whoever started the process (hil_sim, tests). */
static void print_can_stats(const auvmpc_can_link_t *l)
{
    const auvmpc_slcan_stats_t *sl = &auvmpc_can_slcan_parser()->stats;
    const auvmpc_dc_rx_stats_t *rx = &l->rx.stats;
    printf("auvmpc-fw: can raw_commands %lu overflow %lu esc_status_rx %lu esc_status_bad %lu node_status_rx %lu\n",
           (unsigned long)l->stats.raw_commands, (unsigned long)l->stats.raw_command_overflow,
           (unsigned long)l->stats.esc_status_rx, (unsigned long)l->stats.esc_status_bad,
           (unsigned long)l->stats.node_status_rx);
    printf("auvmpc-fw: slcan lines %lu frames %lu rejected_std %lu rejected %lu closed %lu malformed %lu overflow %lu\n",
           (unsigned long)sl->lines, (unsigned long)sl->frames, (unsigned long)sl->rejected_std,
           (unsigned long)sl->rejected, (unsigned long)sl->closed, (unsigned long)sl->malformed,
           (unsigned long)sl->overflow);
    printf("auvmpc-fw: dronecan frames %lu transfers %lu ignored %lu bad_crc %lu bad_toggle %lu bad_order %lu "
           "malformed %lu overflow %lu no_session %lu timeout %lu\n",
           (unsigned long)rx->frames, (unsigned long)rx->transfers, (unsigned long)rx->ignored,
           (unsigned long)rx->bad_crc, (unsigned long)rx->bad_toggle, (unsigned long)rx->bad_order,
           (unsigned long)rx->malformed, (unsigned long)rx->overflow, (unsigned long)rx->no_session,
           (unsigned long)rx->timeout);
}

/* ---- the hooks of the shared main loop (fw_main.h) ---- */

void auvmpc_port_log(const char *text)
{
    fprintf(stderr, "%s\n", text);
}

/* A process has no hardware id: the unique id is a hash of the storage
 * file's absolute path (stable per state folder). */
void auvmpc_port_unique_id(uint8_t uid[16])
{
    char abs_path[4096];
    const char *key = realpath(storage_path, abs_path) != NULL ? abs_path : storage_path;
    uint64_t h1 = 1469598103934665603ull, h2 = 0x9E3779B97F4A7C15ull;
    size_t k;
    for (k = 0; key[k] != '\0'; ++k) {
        h1 = (h1 ^ (uint8_t)key[k]) * 1099511628211ull;
        h2 = (h2 ^ (uint8_t)key[k]) * 0x100000001B3ull + 0x2545F4914F6CDD1Dull;
    }
    for (k = 0; k < 8; ++k) {
        uid[k] = (uint8_t)(h1 >> (8 * k));
        uid[8 + k] = (uint8_t)(h2 >> (8 * k));
    }
}

void auvmpc_port_watch_begin(uint32_t timeout_us)
{
    (void)timeout_us; /* a process has no poll watchdog: a hang is seen by its parent */
}

void auvmpc_port_watch_end(void)
{
}

void auvmpc_port_poll(void)
{
    /* the sockets are serviced in auvmpc_port_idle() */
}

bool auvmpc_port_stop_requested(void)
{
    return stop_requested != 0;
}

void auvmpc_port_idle(void)
{
    auvmpc_posix_service(1);
}

void auvmpc_port_stopped(void)
{
    auvmpc_posix_stop(200);
    print_can_stats(auvmpc_fw_can_link());
    printf("auvmpc-fw: stopped\n");
}

static void usage(FILE *to)
{
    fputs("usage: auvmpc-fw [--mavlink-port N] [--can-port N] [--storage FILE] [--udp-out HOST:PORT]\n"
          "  --mavlink-port N  MAVLink 2 TCP port on 127.0.0.1 (default 5760; 0: any free port)\n"
          "  --can-port N      SLCAN TCP port on 127.0.0.1 (default 5761; 0: any free port)\n"
          "  --storage FILE    parameters, signing key, origin and mission (default auvmpc-fw.storage)\n"
          "  --udp-out H:P     also send MAVLink to UDP H:P (IPv4, e.g. 127.0.0.1:14550) and take its replies\n",
          to);
}

static int parse_port(const char *s, uint16_t *out)
{
    char *end = NULL;
    long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || v < 0 || v > 65535) {
        return -1;
    }
    *out = (uint16_t)v;
    return 0;
}

int main(int argc, char **argv)
{
    uint16_t mav_port = 5760;
    uint16_t can_port = 5761;
    const char *storage = storage_path;
    char udp_host[64] = "";
    uint16_t udp_port = 0;
    struct sigaction sa;
    int i;
    for (i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "--mavlink-port") == 0 && i + 1 < argc) {
            if (parse_port(argv[++i], &mav_port) != 0) {
                fprintf(stderr, "auvmpc-fw: bad --mavlink-port '%s' (expected 0..65535)\n", argv[i]);
                return 2;
            }
        } else if (strcmp(argv[i], "--can-port") == 0 && i + 1 < argc) {
            if (parse_port(argv[++i], &can_port) != 0) {
                fprintf(stderr, "auvmpc-fw: bad --can-port '%s' (expected 0..65535)\n", argv[i]);
                return 2;
            }
        } else if (strcmp(argv[i], "--storage") == 0 && i + 1 < argc) {
            storage = argv[++i];
        } else if (strcmp(argv[i], "--udp-out") == 0 && i + 1 < argc) {
            const char *arg = argv[++i];
            const char *colon = strrchr(arg, ':');
            const size_t hl = colon != NULL ? (size_t)(colon - arg) : 0u;
            if (colon == NULL || hl == 0u || hl >= sizeof udp_host || parse_port(colon + 1, &udp_port) != 0 ||
                udp_port == 0u) {
                fprintf(stderr, "auvmpc-fw: bad --udp-out '%s' (expected HOST:PORT, e.g. 127.0.0.1:14550)\n", arg);
                return 2;
            }
            memcpy(udp_host, arg, hl);
            udp_host[hl] = '\0';
        } else {
            fprintf(stderr, "auvmpc-fw: unknown or incomplete option '%s'\n", argv[i]);
            usage(stderr);
            return 2;
        }
    }
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    if (!auvmpc_posix_start(mav_port, can_port, storage)) {
        return 1;
    }
    if (udp_port != 0u && !auvmpc_posix_udp_out(udp_host, udp_port)) {
        return 2;
    }
    printf("auvmpc-fw: mavlink tcp:127.0.0.1:%u can tcp:127.0.0.1:%u storage %s\n",
           (unsigned)auvmpc_posix_bound_port(AUVMPC_HAL_STREAM_MAVLINK),
           (unsigned)auvmpc_posix_bound_port(AUVMPC_HAL_STREAM_CAN), storage);
    if (udp_port != 0u) {
        printf("auvmpc-fw: mavlink udp-out %s:%u\n", udp_host, (unsigned)udp_port);
    }
    fflush(stdout);

    storage_path = storage;
    auvmpc_posix_set_peer_hook(on_new_peer, NULL);
    auvmpc_fw_run();
    return 0;
}
