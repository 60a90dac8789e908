/*
 * POSIX port of the auvmpc firmware: hal.h on TCP sockets bound to
 * 127.0.0.1, CLOCK_MONOTONIC and a storage file. Internal to the port.
 */
#ifndef AUVMPC_POSIX_PORT_H
#define AUVMPC_POSIX_PORT_H

#include <stdbool.h>
#include <stdint.h>

/* Bind the listening sockets (port 0: any free port) and set the storage
 * file. Returns false with a message on stderr. */
bool auvmpc_posix_start(uint16_t mavlink_port, uint16_t can_port, const char *storage_path);

/* Also send every MAVLink frame as a UDP datagram to host:port (IPv4) and
 * take frames from datagrams that arrive on that socket (ArduPilot SITL's
 * udpout). Returns false with a message on stderr. */
bool auvmpc_posix_udp_out(const char *host, uint16_t port);

/* Set the storage path (storage_posix.c): FILE and FILE.copy2; removes a
 * stale FILE.tmp of a former version. false (a message on stderr) when the
 * path is too long. The storage's problems are reported later, by load and
 * save (hal.h's auvmpc_hal_storage_info). */
bool auvmpc_posix_storage_init(const char *storage_path);

/* The port actually bound for a stream (after start). */
uint16_t auvmpc_posix_bound_port(int stream);

/* Called when a stream gets a new peer (a TCP client replaced the old one),
 * before any of its bytes is read; stream is an auvmpc_hal_stream_t. Only the
 * CAN (SLCAN) stream calls it: the MAVLink stream's peers each have their own
 * buffer and framer, and the application only gets whole frames of one peer,
 * so a new MAVLink peer never meets a half-parsed frame. */
typedef void (*auvmpc_posix_peer_fn)(int stream, void *ctx);
void auvmpc_posix_set_peer_hook(auvmpc_posix_peer_fn fn, void *ctx);

/* Accept, receive and send what is pending, waiting at most timeout_ms for
 * something to happen. */
void auvmpc_posix_service(int timeout_ms);

/* Flush pending output (bounded by timeout_ms) and close every socket. */
void auvmpc_posix_stop(int timeout_ms);

#endif /* AUVMPC_POSIX_PORT_H */
