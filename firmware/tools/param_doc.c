/*
 * Host tool: print docs/parameters.md from the firmware's own parameter
 * table (firmware/app/params.c) and defaults (auvmpc_settings_default of the
 * core library, in the firmware's precision and sizes). Fails (exit 1) when a
 * name is longer than 16 characters, a name repeats, or a default lies
 * outside its own range: the table is checked every time the doc is built.
 *
 *   build/fw/param_doc > docs/parameters.md      (make fw-params-doc)
 *   build/fw/param_doc --bindings                 the table as data for tests: a line
 *       "sizeof <sizeof(auvmpc_settings_t)>", then per parameter
 *       "<index> <name> <bind> <offset>" (bind: auvmpc_param_bind_t; offset
 *       in auvmpc_settings_t of the firmware build, 0 for application ones)
 *   build/fw/param_doc --apm-xml                  ArduPilot's parameter metadata (apm.pdef.xml,
 *       what QGroundControl and MAVProxy read) under the vehicle "ArduSub"
 *   build/fw/param_doc --apm-json                 the same as ArduPilot's apm.pdef.json (Cockpit)
 */
#include <stdio.h>
#include <string.h>

#include "params.h"

#ifndef AUVMPC_PARAMS_DESC
#error "param_doc.c reads the table's units and descriptions: build it (and params.c) with -DAUVMPC_PARAMS_DESC (mk/fw.mk)"
#endif

static const char *type_name(uint8_t t)
{
    switch (t) {
    case AUVMPC_PARAM_TYPE_UINT8:
        return "UINT8";
    case AUVMPC_PARAM_TYPE_INT32:
        return "INT32";
    default:
        return "REAL32";
    }
}

static void print_value(float v, uint8_t type)
{
    if (type != AUVMPC_PARAM_TYPE_REAL32) {
        printf("%ld", (long)v);
    } else {
        printf("%.7g", (double)v);
    }
}

/* s with XML's (and JSON's) special characters escaped. */
static void put_escaped(const char *s, int json)
{
    const char *c;
    for (c = s; c != NULL && *c != '\0'; ++c) {
        if (json && (*c == '"' || *c == '\\')) {
            printf("\\%c", *c);
        } else if (!json && *c == '&') {
            printf("&amp;");
        } else if (!json && *c == '<') {
            printf("&lt;");
        } else if (!json && *c == '>') {
            printf("&gt;");
        } else if (!json && *c == '"') {
            printf("&quot;");
        } else {
            putchar(*c);
        }
    }
}

/* ArduPilot's metadata formats: the fields its generator writes that the
 * stations read (Description, Range, Units, Values for flags, ReadOnly no). */
static void print_apm_param(const auvmpc_param_def_t *d, int json, int last);

/* ArduPilot's layout: the vehicle's own parameters (the application's, ArduSub:NAME) under
 * vehicles, those of its libraries (the controller's, bound to auvmpc_settings_t) under libraries. */
static int print_apm(int json)
{
    const uint16_t n = auvmpc_params_count();
    uint16_t i, k = 0;
    if (json) {
        printf("{\n  \"ArduSub\": {\n");
        for (i = 0; i < n; ++i) {
            print_apm_param(auvmpc_params_def(i), 1, ++k == n);
        }
        printf("  }\n}\n");
        return 0;
    }
    printf("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<paramfile>\n<vehicles>\n<parameters name=\"ArduSub\">\n");
    for (i = 0; i < n; ++i) {
        if (auvmpc_params_def(i)->bind == AUVMPC_PARAM_BIND_APP) {
            print_apm_param(auvmpc_params_def(i), 0, 0);
        }
    }
    printf("</parameters>\n</vehicles>\n<libraries>\n<parameters name=\"MPC_\">\n");
    for (i = 0; i < n; ++i) {
        if (auvmpc_params_def(i)->bind != AUVMPC_PARAM_BIND_APP) {
            print_apm_param(auvmpc_params_def(i), 0, 0);
        }
    }
    printf("</parameters>\n</libraries>\n</paramfile>\n");
    return 0;
}

static void print_apm_param(const auvmpc_param_def_t *d, int json, int last)
{
    const int flag = d->type == AUVMPC_PARAM_TYPE_UINT8;
    if (json) {
        printf("    \"%s\": {\"DisplayName\": \"", d->name);
        put_escaped(d->name, 1);
        printf("\", \"Description\": \"");
        put_escaped(d->desc, 1);
        printf("\", \"User\": \"Standard\", \"Range\": {\"low\": \"%.7g\", \"high\": \"%.7g\"}", (double)d->min,
               (double)d->max);
        if (d->unit[0] != '\0') {
            printf(", \"Units\": \"");
            put_escaped(d->unit, 1);
            printf("\"");
        }
        if (flag) {
            printf(", \"Values\": {\"0\": \"Disabled\", \"1\": \"Enabled\"}");
        }
        printf("}%s\n", last ? "" : ",");
        return;
    }
    printf("<param humanName=\"%s\" name=\"%s%s\" documentation=\"", d->name,
           d->bind == AUVMPC_PARAM_BIND_APP ? "ArduSub:" : "", d->name);
    put_escaped(d->desc, 0);
    printf("\" user=\"Standard\">\n<field name=\"Range\">%.7g %.7g</field>\n", (double)d->min, (double)d->max);
    if (d->unit[0] != '\0') {
        printf("<field name=\"Units\">");
        put_escaped(d->unit, 0);
        printf("</field>\n");
    }
    if (flag) {
        printf("<values>\n<value code=\"0\">Disabled</value>\n<value code=\"1\">Enabled</value>\n</values>\n");
    }
    printf("</param>\n");
}

/* The table as data (--bindings). */
static int print_bindings(void)
{
    const uint16_t n = auvmpc_params_count();
    uint16_t i;
    printf("sizeof %u\n", (unsigned)sizeof(auvmpc_settings_t));
    for (i = 0; i < n; ++i) {
        const auvmpc_param_def_t *d = auvmpc_params_def(i);
        printf("%u %s %u %u\n", (unsigned)i, d->name, (unsigned)d->bind, (unsigned)d->offset);
    }
    return 0;
}

int main(int argc, char **argv)
{
    auvmpc_params_t p;
    uint16_t i, j;
    int bad = 0;
    const uint16_t n = auvmpc_params_count();
    if (argc == 2 && strcmp(argv[1], "--bindings") == 0) {
        return print_bindings();
    }
    if (argc == 2 && (strcmp(argv[1], "--apm-xml") == 0 || strcmp(argv[1], "--apm-json") == 0)) {
        return print_apm(strcmp(argv[1], "--apm-json") == 0);
    }
    if (argc > 1) {
        fprintf(stderr, "usage: param_doc [--bindings | --apm-xml | --apm-json]\n");
        return 2;
    }
    auvmpc_params_defaults(&p);
    printf("# Firmware parameters\n\n");
    printf("Generated by `make fw-params-doc` from the firmware's parameter table\n"
           "(`firmware/app/params.c`) and the core library's defaults; do not edit by hand\n"
           "(`make test` fails when this file and the table disagree).\n\n");
    printf("%u parameters, served over the MAVLink parameter protocol (`PARAM_REQUEST_LIST`,\n"
           "`PARAM_REQUEST_READ`, `PARAM_SET`; integers in the C-cast encoding). A set outside the\n"
           "range, of the wrong `param_type`, not integral for an integer, or refused by the\n"
           "controller's settings check as a combination (e.g. Nc > Np) is refused: the old value is\n"
           "re-sent and a `STATUSTEXT` says why. Accepted values are stored and survive a restart.\n"
           "Defaults are those of the firmware build (float, Np <= %d, Nc <= %d).\n\n",
           (unsigned)n, AUVMPC_NP_MAX, AUVMPC_NC_MAX);
    printf("| # | name | type | default | min | max | unit | meaning |\n");
    printf("|---|---|---|---|---|---|---|---|\n");
    for (i = 0; i < n; ++i) {
        const auvmpc_param_def_t *d = auvmpc_params_def(i);
        if (strlen(d->name) > AUVMPC_PARAM_NAME_LEN || strlen(d->name) == 0) {
            fprintf(stderr, "param_doc: name '%s' is not 1..16 characters\n", d->name);
            bad = 1;
        }
        for (j = 0; j < i; ++j) {
            if (strcmp(auvmpc_params_def(j)->name, d->name) == 0) {
                fprintf(stderr, "param_doc: name '%s' repeats\n", d->name);
                bad = 1;
            }
        }
        if (auvmpc_params_check(i, p.value[i], d->type) != AUVMPC_PARAM_OK) {
            fprintf(stderr, "param_doc: default of %s is outside its own range\n", d->name);
            bad = 1;
        }
        printf("| %u | `%s` | %s | ", (unsigned)i, d->name, type_name(d->type));
        print_value(p.value[i], d->type);
        printf(" | ");
        print_value(d->min, d->type);
        printf(" | ");
        print_value(d->max, d->type);
        printf(" | %s | %s |\n", d->unit, d->desc);
    }
    return bad;
}
