/**
 * @file can_frame.h
 * @brief One classic CAN 2.0 frame and the state of a CAN controller: the
 *        types of the HAL's CAN frame seam (hal.h), shared by the thruster
 *        link (can_link.c), the SLCAN implementation of the seam and the
 *        board drivers (bxCAN on the STM32F405).
 *
 * Data only: no function, no I/O. Every field is plain C99 so that a
 * register-level test model and the cffi binding can use it as it is.
 */
#ifndef AUVMPC_CAN_FRAME_H
#define AUVMPC_CAN_FRAME_H

#include <stdbool.h>
#include <stdint.h>

/** Largest data length of a classic CAN frame, bytes. */
#define AUVMPC_CAN_FRAME_DATA_MAX 8u

/** One classic CAN 2.0A/B data frame (remote frames are not used). */
typedef struct {
    uint32_t id;                              /**< identifier: 11 bits (standard) or 29 bits (extended) */
    bool extended;                            /**< true: 29-bit identifier (DroneCAN uses only these) */
    uint8_t len;                              /**< data bytes, 0..8 */
    uint8_t data[AUVMPC_CAN_FRAME_DATA_MAX];  /**< payload; bytes past len are unspecified */
} auvmpc_can_frame_t;

/** Error state of a CAN controller (ISO 11898-1 fault confinement), or that
 *  there is no bus to speak to. */
typedef enum {
    AUVMPC_CAN_STATE_ACTIVE = 0,   /**< error active: both error counters below 96 */
    AUVMPC_CAN_STATE_WARNING = 1,  /**< a counter at or above 96 (warning limit) */
    AUVMPC_CAN_STATE_PASSIVE = 2,  /**< a counter above 127: error passive */
    AUVMPC_CAN_STATE_BUS_OFF = 3,  /**< transmit counter above 255: off the bus until recovery */
    AUVMPC_CAN_STATE_DOWN = 4      /**< no controller or no peer (SLCAN channel closed, init failed) */
} auvmpc_can_state_t;

#endif /* AUVMPC_CAN_FRAME_H */
