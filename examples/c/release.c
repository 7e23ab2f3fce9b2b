/*
 * Releasing a payload from a free-flying robot (paper section 3.2, posture A of Figs. 12-13),
 * through the C ABI of spacearm (include/spacearm.h). The Rust original is
 * `cargo run --release --example release_7dof`.
 *
 *   release [URDF] [--json]      (URDF defaults to examples/models/sat7.urdf)
 *
 * Loads sat7 with a floating base, posture A, hand frame "hand", a 100 kg uniform cube of edge
 * 0.5 m held at one face, described in the hand frame (CoM 0.25 m along the hand's z axis),
 * which sa_q_star and sa_free_flying_ime take as it is (docs/theory.md §4.3). Computes J*, H*, Q*
 * and the joint torques tau = Q* W dV for the push dV = [0.1, 0, 0, 0, 0, 0] m/s^2 (world),
 * their sum of magnitudes, and the IME's length along world +x. Exits non-zero on any error.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "spacearm.h"

#define N 7

static int check(int rc, const char *what) {
    if (rc != SA_OK) {
        fprintf(stderr, "%s failed (%d): %s\n", what, rc, sa_last_error_message());
    }
    return rc;
}

/* out = X w X^T with X = diag(r, r): a 6 x 6 spatial inertia w about a point, in the axes of a
 * frame whose rotation is r (3 x 3), re-expressed in world axes; all column-major. */
static void rotate_spatial_inertia(const double r[9], const double w[36], double out[36]) {
    double x[36] = {0}, xw[36] = {0};
    for (int b = 0; b < 2; b++)
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) x[(3 * b + i) + 6 * (3 * b + j)] = r[i + 3 * j];
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++)
            for (int l = 0; l < 6; l++) xw[i + 6 * j] += x[i + 6 * l] * w[l + 6 * j];
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++) {
            out[i + 6 * j] = 0.0;
            for (int l = 0; l < 6; l++) out[i + 6 * j] += xw[i + 6 * l] * x[j + 6 * l];
        }
}

static void print_vector(const char *name, const double *x, size_t n, int json) {
    printf(json ? "\"%s\": [" : "%s = [", name);
    for (size_t i = 0; i < n; i++) {
        printf(json ? "%s%.17g" : "%s%.3f", i ? ", " : "", x[i]);
    }
    printf(json ? "]" : "]\n");
}

int main(int argc, char **argv) {
    const char *path = "examples/models/sat7.urdf";
    int json = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--json") == 0) {
            json = 1;
        } else {
            path = argv[i];
        }
    }

    sa_model *model = NULL;
    sa_data *data = NULL;
    int status = EXIT_FAILURE;
    if (check(sa_model_from_urdf_file(path, 1, &model), "sa_model_from_urdf_file")) goto done;
    if (check(sa_data_new(model, &data), "sa_data_new")) goto done;

    size_t nq = 0, hand = 0;
    if (check(sa_model_nq(model, &nq), "sa_model_nq")) goto done;
    if (nq != N) {
        fprintf(stderr, "%s has %zu joints, this example expects %d\n", path, nq, N);
        goto done;
    }
    if (check(sa_model_frame_id(model, "hand", &hand), "sa_model_frame_id")) goto done;

    const double q[N] = {0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0}; /* posture A */
    double hand_position[3], hand_rotation[9];
    if (check(sa_frame_placement(model, data, q, N, hand, hand_position, hand_rotation), "sa_frame_placement")) goto done;

    /* The payload in the frame that holds it, the hand frame. */
    const double mass = 100.0, edge = 0.5, moment = mass * edge * edge / 6.0;
    const sa_payload payload = {mass, {0.0, 0.0, 0.5 * edge}, {moment, 0, 0, 0, moment, 0, 0, 0, moment}};
    /* Its W in hand axes, and in world axes at this posture: X W_hand X^T, X = diag(R, R)
     * (docs/theory.md §4.3), for F_h = W dV below. */
    double w_hand[36], w[36], com_world[3] = {0};
    if (check(sa_payload_spatial_inertia(&payload, w_hand), "sa_payload_spatial_inertia")) goto done;
    rotate_spatial_inertia(hand_rotation, w_hand, w);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) com_world[i] += hand_rotation[i + 3 * j] * payload.com[j];

    double j_star[6 * N], h_star[N * N], k[36], q_star[N * 6];
    if (check(sa_free_flying(model, data, q, N, hand, j_star, 6 * N, h_star, N * N, k), "sa_free_flying")) goto done;
    if (check(sa_q_star(model, data, q, N, hand, &payload, q_star, 6 * N), "sa_q_star")) goto done;

    /* F_h = W dV (Eq. 29), tau = Q* F_h (Eq. 35); all column-major. */
    const double accel[6] = {0.1, 0, 0, 0, 0, 0};
    double f_h[6] = {0}, tau[N] = {0}, sum_abs_tau = 0.0;
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++) f_h[i] += w[i + 6 * j] * accel[j];
    for (int i = 0; i < N; i++) {
        for (int j = 0; j < 6; j++) tau[i] += q_star[i + N * j] * f_h[j];
        sum_abs_tau += fabs(tau[i]);
    }

    /* The IME with the model's torque limits, and its length along world +x (a pure force). */
    const double plus_x[6] = {1, 0, 0, 0, 0, 0};
    double semi_axes[6], axes[36], along_x = 0.0;
    if (check(sa_free_flying_ime(model, data, q, N, hand, &payload, NULL, 0, SA_IME_PAPER, semi_axes, axes, plus_x, &along_x),
              "sa_free_flying_ime"))
        goto done;

    if (json) {
        printf("{");
        print_vector("hand", hand_position, 3, 1);
        printf(", ");
        print_vector("tau", tau, N, 1);
        printf(", \"sum_abs_tau\": %.17g, \"along_x\": %.17g, ", sum_abs_tau, along_x);
        print_vector("semi_axes", semi_axes, 6, 1);
        printf(", ");
        print_vector("h_star_diag", (double[N]){h_star[0], h_star[8], h_star[16], h_star[24], h_star[32], h_star[40], h_star[48]}, N, 1);
        printf("}\n");
    } else {
        printf("spacearm C ABI: %s, floating base, frame 'hand', posture A\n", path);
        print_vector("hand at [m]", hand_position, 3, 0);
        printf("J* column 2 (joint 2) = [%.3f, %.3f, %.3f, %.3f, %.3f, %.3f]\n", j_star[6], j_star[7], j_star[8], j_star[9], j_star[10], j_star[11]);
        printf("H*(1,1) = %.3f kg m^2, K(0,0) = %.3f kg\n", h_star[0], k[0]);
        printf("payload %.0f kg, CoM from the hand = [%.3f, %.3f, %.3f] m (hand axes) = [%.3f, %.3f, %.3f] m (world axes)\n", payload.mass,
               payload.com[0], payload.com[1], payload.com[2], com_world[0], com_world[1], com_world[2]);
        print_vector("tau = Q* W dV [N m]", tau, N, 0);
        printf("sum |tau| = %.3f N m\n", sum_abs_tau);
        print_vector("IME semi-axes [N | N m]", semi_axes, 6, 0);
        printf("IME along +x = %.3f N\n", along_x);
    }
    status = EXIT_SUCCESS;

done:
    sa_data_free(data);
    sa_model_free(model);
    return status;
}
