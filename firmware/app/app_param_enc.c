/*
 * Parameter values on the wire (app_param_enc.h): C-cast in the ArduSub
 * face, byte-wise in the generic one: the integer's bytes little-endian from
 * the float's first byte (the integer as two's complement), the rest zero.
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

/* Bytes of the integer a MAV_PARAM_TYPE carries (the 32-bit ones and any other: 4). */
static unsigned app_param_bytes(uint8_t type)
{
    if (type == MAV_PARAM_TYPE_UINT8 || type == MAV_PARAM_TYPE_INT8) {
        return 1u;
    }
    return (type == MAV_PARAM_TYPE_UINT16 || type == MAV_PARAM_TYPE_INT16) ? 2u : 4u;
}

float app_param_encode(float value, uint8_t type)
{
    uint8_t b[4] = {0u, 0u, 0u, 0u};
    float wire;
    unsigned i;
    uint32_t u;
    if (app_ardusub() || type == MAV_PARAM_TYPE_REAL32) {
        return value;
    }
    u = (uint32_t)(int32_t)value; /* the table's values fit an int32; two's complement */
    for (i = 0u; i < app_param_bytes(type); ++i) {
        b[i] = (uint8_t)((u >> (8u * i)) & 0xFFu);
    }
    memcpy(&wire, b, sizeof wire);
    return wire;
}

float app_param_decode(float wire, uint8_t type)
{
    uint8_t b[4];
    uint32_t u = 0u;
    unsigned i;
    if (app_ardusub() || type == MAV_PARAM_TYPE_REAL32) {
        return wire;
    }
    memcpy(b, &wire, sizeof b);
    for (i = 0u; i < app_param_bytes(type); ++i) {
        u |= (uint32_t)b[i] << (8u * i);
    }
    switch (type) {
    case MAV_PARAM_TYPE_UINT8:
    case MAV_PARAM_TYPE_UINT16:
    case MAV_PARAM_TYPE_UINT32: return (float)u;
    case MAV_PARAM_TYPE_INT8: return (float)(int8_t)(uint8_t)u;
    case MAV_PARAM_TYPE_INT16: return (float)(int16_t)(uint16_t)u;
    case MAV_PARAM_TYPE_INT32: return (float)((int64_t)u - ((u & 0x80000000u) != 0u ? 4294967296LL : 0LL));
    default: return (float)NAN;
    }
}
