/* Names of the library's error codes (config.h). */
#include "auvmpc/config.h"

const char *auvmpc_err_str(auvmpc_err_t err)
{
    switch (err) {
    case AUVMPC_OK:
        return "AUVMPC_OK";
    case AUVMPC_ERR_NULL:
        return "AUVMPC_ERR_NULL";
    case AUVMPC_ERR_DIMENSION:
        return "AUVMPC_ERR_DIMENSION";
    case AUVMPC_ERR_NONFINITE:
        return "AUVMPC_ERR_NONFINITE";
    case AUVMPC_ERR_SETTING:
        return "AUVMPC_ERR_SETTING";
    case AUVMPC_ERR_STATE:
        return "AUVMPC_ERR_STATE";
    default:
        return "AUVMPC_ERR_UNKNOWN";
    }
}
