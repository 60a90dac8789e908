/**
 * @file app_param_enc.h
 * @brief Parameter values on the wire: the encoding of the MAVLink face in force.
 *
 * ArduSub face (MAV_PROFILE 0): ArduPilot's encoding, the value C-cast to
 * the float of PARAM_VALUE / PARAM_SET (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST).
 * Generic face (MAV_PROFILE 1): the MAVLink specification's byte-wise
 * encoding (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE): the integer's
 * bytes, little-endian from the first, in the float's four bytes, the rest zero.
 * No state of its own. Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_PARAM_ENC_H
#define AUVMPC_APP_PARAM_ENC_H

/** The wire float of a parameter value of a MAV_PARAM_TYPE. O(1). */
float app_param_encode(float value, uint8_t type);

/** The value a wire float of a MAV_PARAM_TYPE carries (C-cast: itself;
 * byte-wise: the integer in its bytes, NaN for a type it cannot be). O(1). */
float app_param_decode(float wire, uint8_t type);

#endif /* AUVMPC_APP_PARAM_ENC_H */
