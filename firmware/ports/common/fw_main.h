/**
 * @file fw_main.h
 * @brief The one firmware main loop every board runs (fw_main.c), and the
 *        hooks a board provides to it.
 *
 * The composition is the same on every board: the MAVLink application
 * (app.h), the DroneCAN thruster link (can_link.h) as its actuator sink and
 * ESC telemetry source with the board's DroneCAN identity, then for ever:
 * the board's driver service, application poll and link poll inside the
 * board's watchdog window, the
 * board's stop check, the board's idle. What differs (argument parsing and
 * sockets on POSIX, clocks and UARTs on a microcontroller) is in the hooks.
 *
 * A board's main() brings its hardware or process up, then calls
 * auvmpc_fw_run(); it returns only after a stop the board asked for
 * (auvmpc_port_stop_requested() true), after the application's orderly
 * shutdown, with the port's exit status hook called.
 */
#ifndef AUVMPC_FW_MAIN_H
#define AUVMPC_FW_MAIN_H

#include <stdbool.h>
#include <stdint.h>

#include "can_link.h"

/**
 * Run the firmware: init, the main loop, shutdown on request.
 * Memory: the static link object (about 2.7 kB) and the application's
 * own statics. Cost per iteration: one application and one link poll.
 */
void auvmpc_fw_run(void);

/** The thruster link of the image (for the port's reports). Never NULL. */
const auvmpc_can_link_t *auvmpc_fw_can_link(void);

/* ---- per-board hooks (each port defines all of them) ---- */

/** A line of text for whoever watches the board (stderr, console UART),
 *  no line terminator in text. */
void auvmpc_port_log(const char *text);

/** The 16-byte DroneCAN unique id of this node (zeros: not available). */
void auvmpc_port_unique_id(uint8_t uid[16]);

#ifdef AUVMPC_PORT_MAY_BE_EMULATED
/** True when the board finds itself under an emulator whose ESC reports
 *  arrive late (QEMU's UART-borne SLCAN): the shared loop then turns the
 *  automatic failed-thruster detection off at start, as on a board built
 *  with AUVMPC_PORT_ESC_REPORTS_LATE. Defined only by boards that set
 *  AUVMPC_PORT_MAY_BE_EMULATED (the real part answers false). O(1). */
bool auvmpc_port_emulated(void);
#endif

/** Open the watchdog window of a section that must end within timeout_us
 *  (init, one poll, the shutdown); a board without one does nothing. */
void auvmpc_port_watch_begin(uint32_t timeout_us);

/** Close the window opened by auvmpc_port_watch_begin(). */
void auvmpc_port_watch_end(void);

/** The board's own drivers' service, once per iteration before the
 *  application's poll, inside the same watchdog window (a CAN controller's
 *  mailboxes and FIFOs); a board without one does nothing. */
void auvmpc_port_poll(void);

/** Whether the loop should stop (a signal, a console request). Called once
 *  per iteration; must not block. */
bool auvmpc_port_stop_requested(void);

/** Wait for something to do (poll() on sockets, WFI), bounded: the
 *  application's wall-clock work must still run about every millisecond. */
void auvmpc_port_idle(void);

/** After the application's shutdown: drain the streams, report, halt or
 *  return (POSIX: close the sockets and return to main's exit). */
void auvmpc_port_stopped(void);

/** Longest a single poll may take before the board's watchdog reports it
 *  (a board's port.mk may override it on the command line). */
#ifndef AUVMPC_PORT_POLL_TIMEOUT_US
#define AUVMPC_PORT_POLL_TIMEOUT_US 200000u
#endif
/** Longest the boot (application and link init) may take. */
#ifndef AUVMPC_PORT_INIT_TIMEOUT_US
#define AUVMPC_PORT_INIT_TIMEOUT_US 200000u
#endif

#endif /* AUVMPC_FW_MAIN_H */
