/*
 * Parameter values on the wire (app_param_enc.h): C-cast in the ArduSub
 * face, byte-wise in the generic one.
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

float app_param_encode(float value, uint8_t type)
{
    uint8_t b[4] = {0u, 0u, 0u, 0u};
    float wire;
    if (app_ardusub() || type == MAV_PARAM_TYPE_REAL32) {
        return value;
    }
    if (type == MAV_PARAM_TYPE_UINT8 || type == MAV_PARAM_TYPE_INT8) {
        const int32_t v = (int32_t)value;
        b[0] = (uint8_t)(v & 0xFF);
    } else if (type == MAV_PARAM_TYPE_UINT16 || type == MAV_PARAM_TYPE_INT16) {
        const int32_t v = (int32_t)value;
        b[0] = (uint8_t)(v & 0xFF);
        b[1] = (uint8_t)((v >> 8) & 0xFF);
    } else {
        const int32_t v = (int32_t)value; /* INT32 and UINT32 (the table's values fit an int32) */
        memcpy(b, &v, sizeof v);
    }
    memcpy(&wire, b, sizeof wire);
    return wire;
}

float app_param_decode(float wire, uint8_t type)
{
    uint8_t b[4];
    if (app_ardusub() || type == MAV_PARAM_TYPE_REAL32) {
        return wire;
    }
    memcpy(b, &wire, sizeof b);
    switch (type) {
    case MAV_PARAM_TYPE_UINT8: return (float)b[0];
    case MAV_PARAM_TYPE_INT8: return (float)(int8_t)b[0];
    case MAV_PARAM_TYPE_UINT16: return (float)(uint16_t)(b[0] | (b[1] << 8));
    case MAV_PARAM_TYPE_INT16: return (float)(int16_t)(uint16_t)(b[0] | (b[1] << 8));
    case MAV_PARAM_TYPE_INT32: {
        int32_t v;
        memcpy(&v, b, sizeof v);
        return (float)v;
    }
    case MAV_PARAM_TYPE_UINT32: {
        uint32_t v;
        memcpy(&v, b, sizeof v);
        return (float)v;
    }
    default: return (float)NAN;
    }
}
