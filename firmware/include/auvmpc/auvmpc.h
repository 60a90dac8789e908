/**
 * @file auvmpc.h
 * @brief Umbrella header of the auvmpc core library.
 */
#ifndef AUVMPC_AUVMPC_H
#define AUVMPC_AUVMPC_H

#include "auvmpc/config.h"
#include "auvmpc/model.h"
#include "auvmpc/qp.h"
#include "auvmpc/mpc.h"
#include "auvmpc/alloc.h"
#include "auvmpc/estimator.h"

#endif /* AUVMPC_AUVMPC_H */
