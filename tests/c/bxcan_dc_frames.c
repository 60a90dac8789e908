/*
 * DroneCAN through the bxCAN driver, on the register-level model: a program
 * for tests/python/test_bxcan_dronecan.py, which decodes what it prints with
 * the `dronecan` package.
 *
 * Two controllers on one modelled bus: node 10, the thruster controller
 * (driver with the DroneCAN filters of auvmpc_bxcan_dronecan_filters), and
 * node 20, an ESC (driver accepting everything). Node 10 sends a RawCommand
 * (the commands from argv[1], comma separated) and a NodeStatus (uptime
 * argv[2]); node 20 sends an esc.Status, a RawCommand and GetNodeInfo
 * requests to node 10 and to node 11. Node 10 takes what its filters let
 * through out of its driver, reassembles it with dronecan.c, and answers the
 * GetNodeInfo request addressed to it.
 *
 * Output, one line each:
 *   bus SENDER ID HEX      every frame on the bus, in bus order (SENDER: node index 0 or 1)
 *   rx FIFO ID HEX         every frame node 10's driver delivered
 *   transfer DTID SERVICE SOURCE TID   every transfer node 10 reassembled
 *   stats NAME VALUE       driver counters of node 10
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bxcan.h"
#include "bxcan_dc.h"
#include "bxcan_model.h"

#define OUR_NODE 10u
#define ESC_NODE 20u

static bxcan_bus_t bus;
static bxcan_model_t model[2];
static auvmpc_bxcan_t drv[2];

static int init_node(int k, const auvmpc_bxcan_filter_t *filters, uint8_t n)
{
    auvmpc_bxcan_config_t c;
    auvmpc_bxcan_err_t err;
    memset(&model[k], 0, sizeof model[k]);
    bxcan_model_reset(&model[k]);
    bxcan_bus_attach(&bus, &model[k]);
    memset(&c, 0, sizeof c);
    c.regs = &model[k].regs;
    c.clock_hz = 42000000u;
    c.bitrate = 1000000u;
    c.wait_max = 1000u;
    c.filters = filters;
    c.n_filters = n;
    c.hook = bxcan_model_hook;
    c.hook_ctx = &model[k];
    err = auvmpc_bxcan_init(&drv[k], &c);
    if (err != AUVMPC_BXCAN_OK) {
        fprintf(stderr, "bxcan_dc_frames: init of node %d: %s\n", k, auvmpc_bxcan_err_str(err));
        return -1;
    }
    return 0;
}

static int send_all(int k, const bxdc_frame_t *f, int n)
{
    int i;
    if (n < 0) {
        fprintf(stderr, "bxcan_dc_frames: a transfer could not be built\n");
        return -1;
    }
    for (i = 0; i < n; ++i) {
        auvmpc_can_frame_t cf;
        memset(&cf, 0, sizeof cf);
        cf.id = f[i].id;
        cf.extended = true;
        cf.len = f[i].len;
        memcpy(cf.data, f[i].data, 8u);
        if (!auvmpc_bxcan_send(&drv[k], &cf)) {
            fprintf(stderr, "bxcan_dc_frames: node %d refused a frame\n", k);
            return -1;
        }
    }
    return 0;
}

static void print_frame(const char *what, int tag, uint32_t id, const uint8_t *data, uint8_t len)
{
    uint8_t i;
    printf("%s %d %08x ", what, tag, (unsigned)id);
    for (i = 0; i < len; ++i) {
        printf("%02x", data[i]);
    }
    printf("\n");
}

/* Run the bus until idle; node 10 takes its frames and answers requests. */
static int run(uint32_t uptime)
{
    int step;
    for (step = 0; step < 400; ++step) {
        auvmpc_can_frame_t f;
        uint8_t fifo = 0;
        bool busy = bxcan_bus_step(&bus);
        auvmpc_bxcan_poll(&drv[0]);
        auvmpc_bxcan_poll(&drv[1]);
        while (auvmpc_bxcan_receive(&drv[0], &f, &fifo)) {
            bxdc_frame_t b;
            uint16_t dtid = 0;
            int service = 0;
            uint8_t source = 0, tid = 0;
            print_frame("rx", fifo, f.id, f.data, f.len);
            b.id = f.id;
            b.len = f.len;
            memcpy(b.data, f.data, 8u);
            if (bxdc_rx_frame(&b, (uint64_t)step * 100u, &dtid, &service, &source, &tid) == 1) {
                printf("transfer %u %d %u %u\n", (unsigned)dtid, service, (unsigned)source, (unsigned)tid);
                if (service == 1 && dtid == 1u) {
                    bxdc_frame_t out[BXDC_FRAMES_MAX];
                    if (send_all(0, out,
                                 bxdc_get_node_info_response(OUR_NODE, source, tid, uptime, "org.auvmpc.thruster", out)) != 0) {
                        return -1;
                    }
                }
            }
        }
        if (!busy && drv[0].txq[0].used == false && auvmpc_bxcan_tx_free(&drv[0]) == AUVMPC_BXCAN_TXQ_LEN &&
            auvmpc_bxcan_tx_free(&drv[1]) == AUVMPC_BXCAN_TXQ_LEN) {
            return 0;
        }
    }
    fprintf(stderr, "bxcan_dc_frames: the bus did not go idle\n");
    return -1;
}

int main(int argc, char **argv)
{
    int16_t cmd[20];
    size_t n = 0;
    uint32_t uptime;
    char *p;
    int i;
    auvmpc_bxcan_filter_t filters[AUVMPC_BXCAN_DRONECAN_FILTERS];
    bxdc_frame_t out[BXDC_FRAMES_MAX];
    const auvmpc_bxcan_stats_t *st;
    if (argc != 3) {
        fprintf(stderr, "usage: bxcan_dc_frames CMD,CMD,... UPTIME\n");
        return 2;
    }
    for (p = argv[1]; *p != '\0' && n < 20u;) {
        char *end;
        long v = strtol(p, &end, 10);
        if (end == p || v < -8192 || v > 8191) {
            fprintf(stderr, "bxcan_dc_frames: argv[1]: '%s' is not a list of int14 commands\n", argv[1]);
            return 2;
        }
        cmd[n++] = (int16_t)v;
        p = *end == ',' ? end + 1 : end;
    }
    uptime = (uint32_t)strtoul(argv[2], NULL, 10);
    bxcan_bus_init(&bus);
    bus.external_ack = false; /* the two nodes acknowledge each other */
    auvmpc_bxcan_dronecan_filters(OUR_NODE, filters);
    if (init_node(0, filters, AUVMPC_BXCAN_DRONECAN_FILTERS) != 0 || init_node(1, NULL, 0u) != 0) {
        return 1;
    }
    bxdc_rx_init(OUR_NODE);
    if (send_all(0, out, bxdc_raw_command(OUR_NODE, cmd, n, out)) != 0 ||
        send_all(0, out, bxdc_node_status(OUR_NODE, uptime, out)) != 0 ||
        send_all(1, out, bxdc_esc_status(ESC_NODE, 3u, -1234, 15.5f, out)) != 0 ||
        send_all(1, out, bxdc_raw_command(ESC_NODE, cmd, n, out)) != 0 ||
        send_all(1, out, bxdc_get_node_info_request(ESC_NODE, OUR_NODE, 5u, out)) != 0 ||
        send_all(1, out, bxdc_get_node_info_request(ESC_NODE, OUR_NODE + 1u, 6u, out)) != 0 ||
        send_all(1, out, bxdc_node_status(ESC_NODE, 77u, out)) != 0) {
        return 1;
    }
    if (run(uptime) != 0) {
        return 1;
    }
    for (i = 0; i < bus.n_log; ++i) {
        print_frame("bus", bus.log[i].sender, bus.log[i].frame.id, bus.log[i].frame.data, bus.log[i].frame.len);
    }
    st = auvmpc_bxcan_stats(&drv[0]);
    printf("stats tx_sent %u\nstats rx_frames %u\nstats tec %u\n", (unsigned)st->tx_sent, (unsigned)st->rx_frames,
           (unsigned)st->tec);
    return 0;
}
