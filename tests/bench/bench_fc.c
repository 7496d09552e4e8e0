/* tests/bench/bench_fc.c - flight stack rows of `make bench` (bench_fc.h).
 * They measure and print; they never fail. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/airframe_file.h"
#include "host_sim/scenarios.h"
#include "tests/bench/bench_fc.h"
#include "tests/bench/bench_util.h"

static int load(const char *name, airframe_t *af)
{
    char path[128], err[256];
    snprintf(path, sizeof path, "firmware/airframes/%s.af", name);
    if (airframe_load(path, af, err, sizeof err)) {
        printf("bench: %s\n", err);
        return -1;
    }
    return 0;
}

static void bench_sitl(const char *name, const char *extras, const char *label)
{
    airframe_t af;
    if (load(name, &af)) return;
    sitl_t *s = malloc(sizeof *s);
    if (!s) return;
    sitl_cfg_t cfg;
    sitl_cfg_default(&cfg);
    plant_extras_parse(extras, &cfg.extras);
    double sim_s = 0.0, t0 = bench_now_s(), t1;
    scen_result_t res;
    do {
        sitl_init(s, &af, &cfg);
        scenario_run(scenario_find("hover"), s, 20.0, NULL, 0.0, &res, NULL, NULL);
        sim_s += 20.0;
        t1 = bench_now_s();
    } while (t1 - t0 < 0.5);
    char what[64];
    snprintf(what, sizeof what, "closed-loop SITL, %s, %s", name, label);
    bench_row(what, sim_s / (t1 - t0), "x real time", ">= 1000 (quad)");
    free(s);
}

#define REPLAY_STEPS 20000

static void bench_fc_step(const char *name)
{
    airframe_t af;
    if (load(name, &af)) return;
    sitl_t *s = malloc(sizeof *s);
    fc_input_t *rec = malloc(REPLAY_STEPS * sizeof *rec);
    fc_t *fc = malloc(sizeof *fc);
    if (!s || !rec || !fc) { free(s); free(rec); free(fc); return; }
    sitl_cfg_t cfg;
    sitl_cfg_default(&cfg);
    sitl_init(s, &af, &cfg);
    /* record a flight: disarmed 1 s, armed, climb to 1 m, then a waypoint */
    for (long k = 0; k < REPLAY_STEPS; k++) {
        double t = s->t_s;
        fc_cmd_t *c = &s->in.cmd;
        c->link_alive = 1;
        c->mode = FC_MODE_POSITION;
        c->waypoint = 1;
        c->arm = t >= 1.0;
        c->p_w_m[0] = t >= 8.0 ? 1.0f : 0.0f;
        c->p_w_m[2] = t >= 1.5 ? 1.0f : 0.0f;
        rec[k] = s->in;
        sitl_step(s);
        rec[k].cmd = s->in.cmd;
    }
    fc_output_t out;
    float sink = 0.0f;
    long calls = 0;
    double flying_s = 0.0;
    while (flying_s < 0.4) {
        fc_init(fc, &af, 0.001f);
        for (long k = 0; k < 3000; k++) fc_step(fc, &rec[k], &out); /* on the floor, take-off */
        double a = bench_now_s();
        for (long k = 3000; k < REPLAY_STEPS; k++) fc_step(fc, &rec[k], &out);
        flying_s += bench_now_s() - a;
        calls += REPLAY_STEPS - 3000;
        sink += out.duty[0];
    }
    char what[64];
    snprintf(what, sizeof what, "fc_step (flying, %d rotors), %s", af.n_rotors, name);
    bench_row(what, 1e9 * flying_s / (double)calls, "ns/step", sink > 0.0f ? "<= 8000 M4 instr (octo)" : "-");
    free(s);
    free(rec);
    free(fc);
}

void bench_fc_report(void)
{
    bench_sitl("quad_x", "none", "seed plant");
    bench_sitl("quad_x", "all", "all plant extras");
    bench_fc_step("quad_x");
    bench_fc_step("octo_x");
    printf("(fc_t: %zu bytes for up to %d rotors; goal <= 16 KB RAM)\n", sizeof(fc_t), AR_MAX_ROTORS);
}
