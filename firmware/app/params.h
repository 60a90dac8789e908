/**
 * @file params.h
 * @brief The firmware's parameter table: every setting an operator may change
 *        over the MAVLink parameter protocol, with its name (at most 16
 *        characters), type, range, unit and meaning, and how it maps onto the
 *        controller's auvmpc_settings_t.
 *
 * This table is the single definition: the application serves it, the
 * storage image is keyed by its signature, and docs/parameters.md is
 * generated from it (firmware/tools/param_doc.c).
 *
 * Values are held as float (the MAVLink parameter value type). Integer
 * parameters use the C-cast encoding (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST):
 * the float carries the integer's value.
 */
#ifndef AUVMPC_APP_PARAMS_H
#define AUVMPC_APP_PARAMS_H

#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "auvmpc/mpc.h"

/** Longest parameter name (MAVLink param_id, not NUL-terminated at 16). */
#define AUVMPC_PARAM_NAME_LEN 16
/** Room for the table; a static assert in params.c checks the table fits. */
#define AUVMPC_PARAM_COUNT_MAX 160

/** Parameter types, with the values of MAVLink's MAV_PARAM_TYPE. */
typedef enum {
    AUVMPC_PARAM_TYPE_UINT8 = 1,  /**< MAV_PARAM_TYPE_UINT8 (flags 0/1) */
    AUVMPC_PARAM_TYPE_INT32 = 6,  /**< MAV_PARAM_TYPE_INT32 */
    AUVMPC_PARAM_TYPE_REAL32 = 9  /**< MAV_PARAM_TYPE_REAL32 */
} auvmpc_param_type_t;

/** Where a parameter's value goes. */
typedef enum {
    AUVMPC_PARAM_BIND_APP = 0,   /**< read by the application (default in the table) */
    AUVMPC_PARAM_BIND_REAL = 1,  /**< an auvmpc_real_t field of auvmpc_settings_t */
    AUVMPC_PARAM_BIND_INT = 2,   /**< an int field of auvmpc_settings_t */
    AUVMPC_PARAM_BIND_BOOL = 3,  /**< a bool field of auvmpc_settings_t */
    AUVMPC_PARAM_BIND_PRED = 4,  /**< an auvmpc_pred_mode_t field of auvmpc_settings_t */
    AUVMPC_PARAM_BIND_DISC = 5   /**< an auvmpc_disc_t field of auvmpc_settings_t */
} auvmpc_param_bind_t;

/** One parameter's definition. */
typedef struct {
    const char *name;     /**< MAVLink param_id, 1..16 characters */
    uint8_t type;         /**< auvmpc_param_type_t */
    uint8_t bind;         /**< auvmpc_param_bind_t */
    uint16_t offset;      /**< offset of the field in auvmpc_settings_t (bound parameters) */
    float min;            /**< smallest accepted value */
    float max;            /**< largest accepted value */
    float def;            /**< default of application parameters; bound ones take auvmpc_settings_default() */
#ifdef AUVMPC_PARAMS_DESC
    /* Only in the documentation tools' build (firmware/tools/param_doc.c),
     * where every user of this struct is compiled with AUVMPC_PARAMS_DESC:
     * nothing in the firmware reads them (8 B a parameter of its flash). */
    const char *unit;     /**< SI unit, "" when none */
    const char *desc;     /**< one line for operators */
#endif
} auvmpc_param_def_t;

/** Outcome of a parameter check (auvmpc_params_check). */
typedef enum {
    AUVMPC_PARAM_OK = 0,
    AUVMPC_PARAM_UNKNOWN = 1,       /**< no such name or index */
    AUVMPC_PARAM_WRONG_TYPE = 2,    /**< PARAM_SET's param_type differs from the table's */
    AUVMPC_PARAM_NONFINITE = 3,     /**< NaN or Inf */
    AUVMPC_PARAM_NOT_INTEGER = 4,   /**< integer parameter with a fractional value */
    AUVMPC_PARAM_OUT_OF_RANGE = 5,  /**< outside [min, max] */
    AUVMPC_PARAM_INCONSISTENT = 6   /**< in range, but auvmpc_settings_check refuses the combination */
} auvmpc_param_result_t;

/** The values of every parameter, in table order. */
typedef struct {
    float value[AUVMPC_PARAM_COUNT_MAX];
} auvmpc_params_t;

/** Number of parameters in the table. O(1). */
uint16_t auvmpc_params_count(void);

/**
 * Definition of parameter index.
 * @return NULL when index >= auvmpc_params_count(). O(1).
 */
const auvmpc_param_def_t *auvmpc_params_def(uint16_t index);

/**
 * Find a parameter by name.
 * @param name  up to 16 characters, NUL-terminated when shorter (MAVLink's
 *              param_id convention); not NULL.
 * @return the index, or -1 when no parameter has this name.
 * Cost: O(count * 16) character compares.
 */
int auvmpc_params_find(const char *name);

/**
 * Fill every value with its default: table defaults for application
 * parameters, auvmpc_settings_default() for bound ones. O(count).
 */
void auvmpc_params_defaults(auvmpc_params_t *p);

/**
 * Check a candidate value of one parameter against the table: type (when
 * type is non-zero), finiteness, integrality, range. Does not check the
 * combination with other parameters (auvmpc_params_to_settings does).
 * @return AUVMPC_PARAM_OK or the reason for refusal. O(1).
 */
auvmpc_param_result_t auvmpc_params_check(uint16_t index, float value, uint8_t type);

/**
 * Settings of the controller for these values: auvmpc_settings_default()
 * with every bound parameter applied, then auvmpc_settings_check().
 * @param p    values, not NULL.
 * @param out  out, not NULL; written even when the check fails.
 * @return the error of auvmpc_settings_check (AUVMPC_OK when usable). O(count).
 */
auvmpc_err_t auvmpc_params_to_settings(const auvmpc_params_t *p, auvmpc_settings_t *out);

/**
 * Signature of the table (FNV-1a over names, types and the precision): the
 * storage image is discarded when it differs, so that a firmware with a
 * different table never reads values into the wrong parameters. O(count * 16).
 */
uint32_t auvmpc_params_signature(void);

/** Name of a check result, e.g. "out of range". Static string. O(1). */
const char *auvmpc_param_result_str(auvmpc_param_result_t r);

#endif /* AUVMPC_APP_PARAMS_H */
