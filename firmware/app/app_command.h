/**
 * @file app_command.h
 * @brief Commands: COMMAND_LONG/INT, SET_MODE, TIMESYNC, MAVFTP.
 *
 * No state of its own (counters: app.cnt).
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_COMMAND_H
#define AUVMPC_APP_COMMAND_H

/** COMMAND_LONG: one command (app_command), acknowledged. */
void app_on_command_long(const mavlink_message_t *m);

/** COMMAND_INT: one command with integer positions (app_command), acknowledged. */
void app_on_command_int(const mavlink_message_t *m);

/** SET_MODE: acknowledged with COMMAND_ACK of command 11, as ArduPilot does. */
void app_on_set_mode(const mavlink_message_t *m);

/** TIMESYNC request: answered with the HAL time in ns. */
void app_on_timesync(const mavlink_message_t *m);

/** MAVFTP is not offered: every request gets a NAK, so that ground stations
 * fall back to the parameter and mission protocols. */
void app_on_ftp(const mavlink_message_t *m);

#endif /* AUVMPC_APP_COMMAND_H */
