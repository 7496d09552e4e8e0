/* tests/bench/bench.c - `make bench`: speed and size figures in one table.
 * Wall-clock figures on this machine; they measure, they never fail. */
#include <stdio.h>
#include <time.h>
#include "host_sim/airframe_file.h"
#include "host_sim/plant.h"
#include "tests/bench/bench_alloc.h"
#include "tests/bench/bench_fc.h"
#include "tests/bench/bench_mixer.h"
#include "tests/bench/bench_util.h"

double bench_now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void bench_row(const char *what, double value, const char *unit, const char *goal)
{
    printf("| %-44s | %14.4g | %-12s | %-22s |\n", what, value, unit, goal);
}

static void bench_plant(const char *file, const char *label)
{
    airframe_t af;
    char err[256];
    if (airframe_load(file, &af, err, sizeof err)) {
        printf("bench: %s\n", err);
        return;
    }
    plant_t p;
    plant_init(&p, &af, NULL);
    double duty[AR_MAX_ROTORS];
    for (int i = 0; i < af.n_rotors; i++) duty[i] = 0.47;
    plant_set_duty(&p, duty);
    /* best of five 0.2 s windows after a warm-up: the machine is shared and
     * clocks ramp, so the best window is the plant's own speed */
    for (int k = 0; k < 200000; k++) plant_step(&p, 1e-3);
    double best = 0;
    for (int w = 0; w < 5; w++) {
        long steps = 0;
        double t0 = bench_now_s(), t1;
        do {
            for (int k = 0; k < 50000; k++) plant_step(&p, 1e-3);
            steps += 50000;
            t1 = bench_now_s();
        } while (t1 - t0 < 0.2);
        if ((double)steps / (t1 - t0) > best) best = (double)steps / (t1 - t0);
    }
    char what[64];
    snprintf(what, sizeof what, "plant RK4 steps/s (1 ms), %s", label);
    bench_row(what, best, "steps/s", label[0] == 'q' ? ">= 5e6 (quad)" : "");
}

int main(void)
{
    printf("| %-44s | %14s | %-12s | %-22s |\n", "what", "value", "unit", "goal");
    printf("|----------------------------------------------|----------------|--------------|------------------------|\n");
    bench_plant("firmware/airframes/quad_x.af", "quad_x");
    bench_plant("firmware/airframes/octo_x.af", "octo_x");
    bench_alloc_report();
    bench_mixer_report();
    bench_fc_report();
    return 0;
}
