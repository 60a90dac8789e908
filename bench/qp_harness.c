/*
 * qp_harness: time auvmpc_qp_solve in C on a QP corpus file.
 *
 *   qp_harness CORPUS RESULTS [REPEATS]
 *
 * CORPUS (little-endian, written by bench/qp_corpus.py):
 *   char magic[4] = "AQPC"; uint32 version = 1; uint32 count;
 *   count x { int32 n, m; float64 H[n*n], f[n], lb[n], ub[n], A[m*n], b[m] }
 * RESULTS:
 *   char magic[4] = "AQPR"; uint32 version = 1; uint32 count; uint32 real_bytes;
 *   count x { int32 status, iterations, n; float64 seconds (min over repeats); float64 x[n] }
 *
 * Host benchmark code: it uses stdio and the heap, the solver it calls does not.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "auvmpc/qp.h"

static int read_exact(FILE *fp, void *dst, size_t bytes)
{
    return fread(dst, 1, bytes, fp) == bytes ? 0 : -1;
}

static int read_reals(FILE *fp, auvmpc_real_t *dst, size_t count)
{
    size_t i;
    for (i = 0; i < count; ++i) {
        double v;
        if (read_exact(fp, &v, sizeof v) != 0) {
            return -1;
        }
        dst[i] = (auvmpc_real_t)v;
    }
    return 0;
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    static auvmpc_qp_problem_t prob;
    static auvmpc_qp_workspace_t work;
    static auvmpc_qp_info_t info;
    auvmpc_real_t x[AUVMPC_QP_NV_MAX];
    char magic[4];
    uint32_t version, count, k, real_bytes = (uint32_t)sizeof(auvmpc_real_t);
    int repeats = 20;
    FILE *in, *out;

    if (argc < 3) {
        fprintf(stderr, "usage: %s CORPUS RESULTS [REPEATS]\n", argv[0]);
        return 2;
    }
    if (argc > 3) {
        repeats = atoi(argv[3]);
        if (repeats < 1) {
            fprintf(stderr, "qp_harness: REPEATS must be >= 1, got %s\n", argv[3]);
            return 2;
        }
    }
    in = fopen(argv[1], "rb");
    if (in == NULL) {
        perror(argv[1]);
        return 1;
    }
    if (read_exact(in, magic, 4) != 0 || memcmp(magic, "AQPC", 4) != 0 ||
        read_exact(in, &version, 4) != 0 || version != 1 || read_exact(in, &count, 4) != 0) {
        fprintf(stderr, "qp_harness: %s is not a version-1 QP corpus\n", argv[1]);
        return 1;
    }
    out = fopen(argv[2], "wb");
    if (out == NULL) {
        perror(argv[2]);
        return 1;
    }
    version = 1;
    fwrite("AQPR", 1, 4, out);
    fwrite(&version, 4, 1, out);
    fwrite(&count, 4, 1, out);
    fwrite(&real_bytes, 4, 1, out);
    for (k = 0; k < count; ++k) {
        int32_t dims[2], rec[3];
        double best = 1e300;
        int rep, i;
        size_t n, m;
        if (read_exact(in, dims, sizeof dims) != 0 || dims[0] < 1 || dims[0] > AUVMPC_QP_NV_MAX ||
            dims[1] < 0 || dims[1] > AUVMPC_QP_NC_MAX) {
            fprintf(stderr, "qp_harness: problem %u: bad or oversized dimensions\n", (unsigned)k);
            return 1;
        }
        n = (size_t)dims[0];
        m = (size_t)dims[1];
        prob.n = dims[0];
        prob.m = dims[1];
        if (read_reals(in, prob.H, n * n) || read_reals(in, prob.f, n) || read_reals(in, prob.lb, n) ||
            read_reals(in, prob.ub, n) || read_reals(in, prob.A, m * n) || read_reals(in, prob.b, m)) {
            fprintf(stderr, "qp_harness: problem %u: truncated corpus\n", (unsigned)k);
            return 1;
        }
        for (rep = 0; rep < repeats; ++rep) {
            double t0 = now_seconds();
            auvmpc_err_t err = auvmpc_qp_solve(&prob, NULL, NULL, 0, &work, x, &info);
            double dt = now_seconds() - t0;
            if (err != AUVMPC_OK) {
                fprintf(stderr, "qp_harness: problem %u: %s\n", (unsigned)k, auvmpc_err_str(err));
                return 1;
            }
            if (dt < best) {
                best = dt;
            }
        }
        rec[0] = (int32_t)info.status;
        rec[1] = (int32_t)info.iterations;
        rec[2] = dims[0];
        fwrite(rec, sizeof rec, 1, out);
        fwrite(&best, sizeof best, 1, out);
        for (i = 0; i < dims[0]; ++i) {
            double v = (double)x[i];
            fwrite(&v, sizeof v, 1, out);
        }
    }
    fclose(in);
    if (fclose(out) != 0) {
        perror(argv[2]);
        return 1;
    }
    return 0;
}
