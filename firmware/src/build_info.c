/* The build's constants (build_info.h), from the headers that define them. */
#include "auvmpc/build_info.h"

#include "auvmpc/mpc.h"
#include "auvmpc/qp.h"

void auvmpc_build_info(auvmpc_build_info_t *info)
{
    if (info == NULL) {
        return;
    }
    info->version_major = AUVMPC_VERSION_MAJOR;
    info->version_minor = AUVMPC_VERSION_MINOR;
    info->version_patch = AUVMPC_VERSION_PATCH;
    info->real_bytes = (int32_t)sizeof(auvmpc_real_t);
    info->ndof = AUVMPC_NDOF;
    info->np_max = AUVMPC_NP_MAX;
    info->nc_max = AUVMPC_NC_MAX;
    info->soft_steps_max = AUVMPC_SOFT_STEPS_MAX;
    info->qp_nv_max = AUVMPC_QP_NV_MAX;
    info->qp_nc_max = AUVMPC_QP_NC_MAX;
    info->current_window_max = AUVMPC_MPC_CURRENT_WINDOW_MAX;
    info->qp_inf = AUVMPC_QP_INF;
    info->eps = AUVMPC_EPS;
}

const char *auvmpc_version(void)
{
    return AUVMPC_VERSION_STRING;
}
