/* tests/test_scenarios_fixed.c - quad_x and octo_x flown in SITL with the
 * fixed-point mixer (fc_init_mixer(.., &mixer_backend_fixed), what `anyrotor
 * fly --mixer fixed` and the netduino2 image run) through every scenario that
 * applies, with noisy sensors and all plant extras, judged by the bounds of
 * tests/test_scenarios.c. That file is included, not copied, so both mixers
 * answer to one table of bounds; its own tests are not run here. Also: the
 * same seed gives the same bits with the fixed mixer too. */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#define main test_scenarios_float_main
#include "tests/test_scenarios.c"
#undef main
#pragma GCC diagnostic pop

#include "host_sim/sitl_cli.h"

static int fly_fixed(const airframe_t *af, const scenario_t *sc, uint64_t seed, scen_result_t *res)
{
    sitl_cfg_t cfg;
    sitl_cfg_default(&cfg);
    cfg.seed = seed;
    if (sitl_init(sim, af, &cfg)) return -1;
    if (sitl_use_mixer("test", sim, &mixer_backend_fixed)) return -1;
    return scenario_run(sc, sim, 0.0, NULL, 0.0, res, NULL, NULL);
}

TEST(quad_and_octo_fly_every_scenario_with_the_fixed_mixer)
{
    const char *const names[] = {"quad_x", "octo_x"};
    int flown = 0;
    for (int a = 0; a < 2; a++) {
        char path[128], err[256];
        snprintf(path, sizeof path, "firmware/airframes/%s.af", names[a]);
        airframe_t af;
        if (airframe_load(path, &af, err, sizeof err)) { CHECK(0, "%s", err); continue; }
        for (int i = 0; i < scenario_count(); i++) {
            const scenario_t *sc = scenario_at(i);
            scen_result_t res;
            if (fly_fixed(&af, sc, 1, &res)) { CHECK(0, "%s %s: no run with the fixed mixer", af.name, sc->name); continue; }
            CHECK(mixer_backend(&sim->loop.fc.mix) == &mixer_backend_fixed, "%s: the fixed mixer flew", af.name);
            if (!res.applicable) { printf("    (%s %s: not applicable: %s)\n", af.name, sc->name, res.why); continue; }
            judge(af.name, sc, &res);
            flown++;
        }
    }
    CHECK(flown >= 14, "flew %d scenario runs", flown);
}

TEST(fixed_mixer_same_seed_same_flight)
{
    airframe_t af;
    char err[256];
    if (airframe_load("firmware/airframes/octo_x.af", &af, err, sizeof err)) { CHECK(0, "%s", err); return; }
    const scenario_t *sc = scenario_find("motor-failure");
    static scen_result_t a, b;
    model_state_d xa, xb;
    fly_fixed(&af, sc, 42, &a);
    xa = sim->plant.x;
    fly_fixed(&af, sc, 42, &b);
    xb = sim->plant.x;
    CHECK(memcmp(&a, &b, sizeof a) == 0, "results identical");
    CHECK(memcmp(&xa, &xb, sizeof xa) == 0, "final plant state identical to the bit");
}

int main(void)
{
    sim = malloc(sizeof *sim);
    if (!sim) return 1;
    RUN(quad_and_octo_fly_every_scenario_with_the_fixed_mixer);
    RUN(fixed_mixer_same_seed_same_flight);
    free(sim);
    TEST_MAIN_END();
}
