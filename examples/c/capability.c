/*
 * Capability sets through the C ABI of spacearm (include/spacearm.h): sa_capability and
 * sa_capability_batch on sat7, free-flying and fixed to the ground.
 *
 *   capability [URDF]      (URDF defaults to examples/models/sat7.urdf)
 *
 * Prints, at posture A: the free-flying IME of a 100 kg cube (hand frame) on the force axes
 * [vx vy vz] and its length along world +x, the DME and the MFE on the same axes, and the
 * fixed-base IME under gravity (center and emptiness). Then checks, exiting non-zero on any
 * difference or error:
 * - sa_free_flying_ime equals sa_capability's six-axis IME bit for bit;
 * - a batch of postures (one of them the singular straight arm) equals a loop of single calls
 *   bit for bit with SA_ON_ERROR_NAN, and SA_ON_ERROR_STOP stops at the singular posture;
 * - a request with no task axes is refused with SA_ERR_ARGUMENT.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "spacearm.h"

#define N 7
#define K 12        /* postures in the batch */
#define SINGULAR 5  /* the straight arm's row in the batch */
#define LINEAR (SA_AXIS_VX | SA_AXIS_VY | SA_AXIS_VZ)

static int check(int rc, const char *what) {
    if (rc != SA_OK) {
        fprintf(stderr, "%s failed (%d): %s\n", what, rc, sa_last_error_message());
    }
    return rc;
}

static int same(const double *a, const double *b, size_t n) { return memcmp(a, b, n * sizeof(double)) == 0; }

static void print3(const char *name, const double x[3], const char *unit) {
    printf("%-34s [%10.3f, %10.3f, %10.3f] %s\n", name, x[0], x[1], x[2], unit);
}

/* The capability set of `req` at `q` on three task axes, printed. */
static int show(const sa_model *model, sa_data *data, const sa_request *req, const double *q, const char *name, const char *unit) {
    const double plus_x[3] = {1, 0, 0};
    double semi[3], center[3], index = 0, length = 0;
    int empty = 0;
    const sa_ellipsoid_out out = {3, semi, NULL, center, &index, NULL, &empty, plus_x, &length};
    if (check(sa_capability(model, data, req, q, N, &out), name)) return 1;
    printf("%s%s\n", name, empty ? " (EMPTY: the bias torques alone exceed the limits)" : "");
    print3("  semi-axes", semi, unit);
    print3("  center", center, unit);
    printf("  %-32s %.3f %s\n", "length along world +x", length, unit);
    return 0;
}

int main(int argc, char **argv) {
    const char *path = argc > 1 ? argv[1] : "examples/models/sat7.urdf";
    sa_model *model = NULL, *fixed = NULL;
    sa_data *data = NULL, *fixed_data = NULL;
    int status = EXIT_FAILURE;
    if (check(sa_model_from_urdf_file(path, 1, &model), "sa_model_from_urdf_file (floating)")) goto done;
    if (check(sa_model_from_urdf_file(path, 0, &fixed), "sa_model_from_urdf_file (fixed)")) goto done;
    if (check(sa_data_new(model, &data), "sa_data_new")) goto done;
    if (check(sa_data_new(fixed, &fixed_data), "sa_data_new")) goto done;
    size_t nq = 0, hand = 0;
    if (check(sa_model_nq(model, &nq), "sa_model_nq")) goto done;
    if (nq != N) {
        fprintf(stderr, "%s has %zu joints, this example expects %d\n", path, nq, N);
        goto done;
    }
    if (check(sa_model_frame_id(model, "hand", &hand), "sa_model_frame_id")) goto done;

    const double q[N] = {0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0}; /* posture A */
    const double mass = 100.0, moment = mass * 0.5 * 0.5 / 6.0;  /* 0.5 m cube held at a face */
    const sa_payload cube = {mass, {0.0, 0.0, 0.25}, {moment, 0, 0, 0, moment, 0, 0, 0, moment}};

    /* One request, edited between calls: the data keeps its workspace for the same task. */
    sa_request req = {0};
    req.set = SA_SET_IME;
    req.frame = hand;
    req.axes = LINEAR;
    req.payload = &cube;
    req.variant = SA_IME_PAPER;
    printf("spacearm C ABI: %s, frame 'hand', posture A, the model's torque limits\n", path);
    if (show(model, data, &req, q, "free-flying IME, 100 kg cube, forces", "N")) goto done;
    req.set = SA_SET_DME;
    req.payload = NULL;
    if (show(model, data, &req, q, "free-flying DME, linear accelerations", "m/s^2")) goto done;
    req.set = SA_SET_MFE;
    if (show(model, data, &req, q, "free-flying MFE, forces", "N")) goto done;
    sa_request heavy = {0};
    heavy.set = SA_SET_IME;
    heavy.frame = hand;
    heavy.axes = LINEAR;
    heavy.payload = &cube;
    if (show(fixed, fixed_data, &heavy, q, "fixed-base IME under gravity", "N")) goto done;

    /* sa_free_flying_ime is sa_capability's six-axis IME. */
    const double dir6[6] = {1, 0.5, 0, 0, 0, 0.2};
    double s1[6], a1[36], l1 = 0, s2[6], a2[36], l2 = 0;
    if (check(sa_free_flying_ime(model, data, q, N, hand, &cube, NULL, 0, SA_IME_PAPER, s1, a1, dir6, &l1), "sa_free_flying_ime")) goto done;
    sa_request ime6 = {0};
    ime6.set = SA_SET_IME;
    ime6.frame = hand;
    ime6.axes = SA_AXES_ALL;
    ime6.payload = &cube;
    const sa_ellipsoid_out out6 = {6, s2, a2, NULL, NULL, NULL, NULL, dir6, &l2};
    if (check(sa_capability(model, data, &ime6, q, N, &out6), "sa_capability (six-axis IME)")) goto done;
    if (!same(s1, s2, 6) || !same(a1, a2, 36) || !same(&l1, &l2, 1)) {
        fprintf(stderr, "MISMATCH: sa_free_flying_ime and sa_capability differ\n");
        goto done;
    }

    /* A batch of K postures around A, the straight arm (singular) at row SINGULAR. */
    double qs[K * N];
    for (int i = 0; i < K; i++)
        for (int j = 0; j < N; j++) qs[i * N + j] = i == SINGULAR ? 0.0 : q[j] + 0.3 * sin(1.3 * i + 0.7 * j);
    double semi[K * 6], axes[K * 36], index[K], length[K];
    int empty[K], valid[K];
    size_t failed = 0;
    const sa_batch_out batch = {K, 6, semi, axes, NULL, index, NULL, empty, dir6, length, valid};
    if (check(sa_capability_batch(model, data, &ime6, qs, K * N, &batch, SA_ON_ERROR_NAN, &failed), "sa_capability_batch")) goto done;
    int mismatches = 0;
    for (int i = 0; i < K; i++) {
        double s[6], a[36], w = 0, l = 0;
        int e = 0;
        const sa_ellipsoid_out one = {6, s, a, NULL, &w, NULL, &e, dir6, &l};
        int rc = sa_capability(model, data, &ime6, qs + i * N, N, &one);
        if (rc != SA_OK) {
            /* A failing posture: invalid and NaN in the batch. */
            mismatches += valid[i] != 0 || !isnan(semi[i * 6]) || rc != SA_ERR_SINGULAR;
            continue;
        }
        mismatches += !valid[i] || !same(s, semi + i * 6, 6) || !same(a, axes + i * 36, 36) || !same(&w, index + i, 1) || e != empty[i] ||
                      !same(&l, length + i, 1);
    }
    if (mismatches || failed != SINGULAR) {
        fprintf(stderr, "MISMATCH: the batch differs from single calls at %d postures (first failed %zu)\n", mismatches, failed);
        goto done;
    }
    int rc = sa_capability_batch(model, data, &ime6, qs, K * N, &batch, SA_ON_ERROR_STOP, &failed);
    if (rc != SA_ERR_SINGULAR || failed != SINGULAR) {
        fprintf(stderr, "SA_ON_ERROR_STOP returned %d at %zu, expected SA_ERR_SINGULAR at %d\n", rc, failed, SINGULAR);
        goto done;
    }
    printf("batch of %d postures = %d single calls bit for bit; stopped at posture %zu: %s\n", K, K, failed, sa_last_error_message());

    /* Bad requests are refused with a status and a message naming the argument. */
    sa_request none = ime6;
    none.axes = 0;
    rc = sa_capability(model, data, &none, q, N, &out6);
    if (rc != SA_ERR_ARGUMENT) {
        fprintf(stderr, "axes = 0 returned %d, expected SA_ERR_ARGUMENT\n", rc);
        goto done;
    }
    printf("axes = 0 refused (%d): %s\n", rc, sa_last_error_message());
    status = EXIT_SUCCESS;

done:
    sa_data_free(fixed_data);
    sa_data_free(data);
    sa_model_free(fixed);
    sa_model_free(model);
    return status;
}
