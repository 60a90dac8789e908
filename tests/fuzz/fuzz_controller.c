/*
 * libFuzzer harness: the double closed-loop controller step
 * (firmware/src/controller.c and what it calls) on mutated settings and data, under
 * ASan and UBSan, in the firmware's precision and sizes.
 *
 * Input: byte 0: how many parameters to change; then (index u8, value f32)
 * pairs applied through the firmware's parameter table when its checks take
 * them (so settings stay in the range an operator can reach); then steps of
 * 64 bytes: eta, nu, the current (small signed bytes scaled into the
 * navigation limits the application enforces), the reference offset and a
 * current-known flag. Invariants: every step returns AUVMPC_OK; tau is
 * finite and within [u_min, u_max]; when the inner QP was not held, tau
 * moved by at most du_max; nu_cmd is finite and within the outer bounds.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "auvmpc/auvmpc.h"
#include "params.h"

#define FAIL(msg)                                                      \
    do {                                                               \
        fprintf(stderr, "invariant broken: %s (line %d)\n", msg, __LINE__); \
        abort();                                                       \
    } while (0)

static auvmpc_controller_t ctl;
static auvmpc_real_t eta_ref[AUVMPC_NP_MAX * AUVMPC_NDOF];

static auvmpc_real_t sb(const uint8_t *p, auvmpc_real_t scale)
{
    return (auvmpc_real_t)(int8_t)*p * scale;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    auvmpc_params_t params;
    auvmpc_settings_t s;
    auvmpc_vehicle_t veh;
    size_t pos = 1;
    unsigned changes, c;
    auvmpc_real_t tau_prev[AUVMPC_NDOF];
    int step = 0, i, k;
    if (size < 1) {
        return 0;
    }
    auvmpc_params_defaults(&params);
    changes = data[0] % 8u;
    for (c = 0; c < changes && pos + 5u <= size; ++c, pos += 5u) {
        const uint16_t idx = (uint16_t)(data[pos] % auvmpc_params_count());
        float v;
        memcpy(&v, data + pos + 1, 4);
        if (auvmpc_params_check(idx, v, 0) == AUVMPC_PARAM_OK) {
            const float old = params.value[idx];
            params.value[idx] = v;
            if (auvmpc_params_to_settings(&params, &s) != AUVMPC_OK) {
                params.value[idx] = old;
            }
        }
    }
    if (auvmpc_params_to_settings(&params, &s) != AUVMPC_OK) {
        FAIL("parameters the checks took fail the settings check");
    }
    auvmpc_vehicle_default(&veh);
    if (auvmpc_controller_init(&ctl, &veh, &s) != AUVMPC_OK) {
        FAIL("controller init refused checked settings");
    }
    memset(tau_prev, 0, sizeof tau_prev);
    while (pos + 64u <= size && step < 40) {
        auvmpc_input_t in;
        auvmpc_output_t out;
        auvmpc_err_t err;
        const uint8_t *d = data + pos;
        for (i = 0; i < AUVMPC_NDOF; ++i) {
            in.eta[i] = sb(d + i, i < 3 ? AUVMPC_R(0.5) : AUVMPC_R(0.02));
            in.nu[i] = sb(d + 5 + i, i < 3 ? AUVMPC_R(0.05) : AUVMPC_R(0.02));
        }
        in.current_known = (d[10] & 1u) != 0u;
        for (i = 0; i < 3; ++i) {
            in.current_ned[i] = sb(d + 11 + i, AUVMPC_R(0.01));
        }
        for (k = 0; k < s.outer.np; ++k) {
            for (i = 0; i < AUVMPC_NDOF; ++i) {
                eta_ref[k * AUVMPC_NDOF + i] =
                    in.eta[i] + sb(d + 14 + i, i < 3 ? AUVMPC_R(0.1) : AUVMPC_R(0.01)) * (auvmpc_real_t)(k + 1) +
                    sb(d + 19 + ((k + i) % 45), AUVMPC_R(0.001));
            }
        }
        in.eta_ref = eta_ref;
        err = auvmpc_controller_step(&ctl, &in, &out);
        if (err != AUVMPC_OK) {
            FAIL("controller step failed on data within the navigation limits");
        }
        for (i = 0; i < AUVMPC_NDOF; ++i) {
            const auvmpc_real_t lo = s.inner.u_min[i], hi = s.inner.u_max[i];
            const auvmpc_real_t tol = AUVMPC_R(1e-3) * (AUVMPC_R(1.0) + hi - lo);
            if (!isfinite((double)out.tau[i]) || out.tau[i] < lo - tol || out.tau[i] > hi + tol) {
                FAIL("tau not finite or outside [u_min, u_max]");
            }
            if (!out.inner.held && step > 0 &&
                fabs((double)(out.tau[i] - tau_prev[i])) > (double)(s.inner.du_max[i] + tol)) {
                FAIL("tau moved by more than du_max");
            }
            if (!isfinite((double)out.nu_cmd[i]) ||
                out.nu_cmd[i] < s.outer.u_min[i] - AUVMPC_R(1e-3) * (AUVMPC_R(1.0) + s.outer.u_max[i] - s.outer.u_min[i]) ||
                out.nu_cmd[i] > s.outer.u_max[i] + AUVMPC_R(1e-3) * (AUVMPC_R(1.0) + s.outer.u_max[i] - s.outer.u_min[i])) {
                FAIL("nu_cmd not finite or outside the outer bounds");
            }
            tau_prev[i] = out.tau[i];
        }
        pos += 64u;
        step++;
    }
    return 0;
}
