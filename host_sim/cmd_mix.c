/* host_sim/cmd_mix.c - `anyrotor mix`: one allocation through the firmware's mixer
 * (mixer/mixer.h), printed: weights, thrust bounds, per-rotor thrust, speed,
 * duty and ESC value, the wanted and the achieved wrench. The rotors are taken
 * as already at their target speeds, so the duties are the steady ones (the
 * lag compensation only acts on a speed change). */
#include <stdio.h>
#include <string.h>
#include "host_sim/airframe_file.h"
#include "host_sim/cli.h"
#include "host_sim/commands.h"
#include "mixer/mixer.h"

static const char *const AXIS[ALLOC_AXES] = {"fx", "fy", "fz", "tx", "ty", "tz"};

static void help(void)
{
    printf("usage: anyrotor mix --airframe F --wrench fx,fy,fz,tx,ty,tz [--vcc V] [--json]\n"
           "                    [--priority weighted|strict]\n"
           "  --airframe F   airframe file (README: airframe file format)\n"
           "  --wrench LIST  wanted body wrench: force N (x forward, y left, z up), torque N m\n"
           "  --vcc V        measured rail voltage (default: the airframe's nominal vcc)\n"
           "  --json         one JSON object instead of the table\n"
           "  --priority P   weighted (default): the exact optimum of min sum_k w_k (B f - v)_k^2\n"
           "                 within the thrust bounds, with the weights printed; strict: what the\n"
           "                 firmware flies, roll/pitch, then yaw, then forces as strict levels\n"
           "Duties are steady-state ones (rotors already at speed, no lag term).\n");
}

static void json_array(const char *key, const float *v, int n, int last)
{
    printf("  \"%s\": [", key);
    for (int i = 0; i < n; i++) printf("%s%.9g", i ? ", " : "", (double)v[i]);
    printf("]%s\n", last ? "" : ",");
}

static void print_json(const airframe_t *af, const mixer_t *mx, const mixer_output_t *out, float vcc,
                       const alloc_rank_t *rk)
{
    int n = af->n_rotors;
    float esc[AR_MAX_ROTORS];
    for (int i = 0; i < n; i++) esc[i] = mx->esc_is_dshot ? (float)out->dshot_value[i] : out->pulse_us[i];
    printf("{\n  \"airframe\": \"%s\",\n  \"n_rotors\": %d,\n  \"vcc_v\": %.9g,\n", af->name, n, (double)vcc);
    printf("  \"esc_protocol\": \"%s\",\n  \"esc_unit\": \"%s\",\n",
           airframe_esc_protocol_name(af->esc_protocol), mx->esc_is_dshot ? "dshot_value" : "pulse_us");
    printf("  \"rank\": %d,\n  \"alloc_status\": %d,\n", rk->rank, out->alloc_status);
    json_array("weights", mixer_allocator(mx)->w, ALLOC_AXES, 0);
    json_array("thrust_min", out->thrust_min_n, n, 0);
    json_array("thrust_max", out->thrust_max_n, n, 0);
    json_array("thrust", out->thrust_n, n, 0);
    json_array("speed_rad_s", out->speed_rad_s, n, 0);
    json_array("duty", out->duty, n, 0);
    json_array("esc", esc, n, 0);
    json_array("wrench_wanted", out->wrench_wanted, ALLOC_AXES, 0);
    json_array("wrench_achieved", out->wrench_achieved, ALLOC_AXES, 0);
    json_array("wrench_unmet", out->wrench_unmet, ALLOC_AXES, 1);
    printf("}\n");
}

static void print_row(const char *what, const float *v)
{
    printf("  %-16s", what);
    for (int k = 0; k < ALLOC_AXES; k++) printf(" %12.6g", (double)v[k]);
    printf("\n");
}

static void print_table(const airframe_t *af, const mixer_t *mx, const mixer_output_t *out, float vcc,
                        const alloc_rank_t *rk)
{
    int n = af->n_rotors;
    printf("mix %s: %d rotors, Vcc %.3f V (nominal %.3f V), ESC %s, duty range [%.3f, %.3f]\n",
           af->name, n, (double)vcc, af->vcc_v, airframe_esc_protocol_name(af->esc_protocol),
           af->duty_min, af->duty_max);
    printf("  controllable wrench directions: rank %d of 6", rk->rank);
    if (rk->uncontrollable_axes) {
        printf("; not controllable:");
        for (int k = 0; k < ALLOC_AXES; k++)
            if (rk->uncontrollable_axes & (1u << k)) printf(" %s", AXIS[k]);
    }
    printf("\n  %-16s", "");
    for (int k = 0; k < ALLOC_AXES; k++) printf(" %12s", AXIS[k]);
    printf("\n");
    print_row("weights", mixer_allocator(mx)->w);
    print_row("wrench wanted", out->wrench_wanted);
    print_row("wrench achieved", out->wrench_achieved);
    print_row("unmet", out->wrench_unmet);
    printf("  rotor  thrust_min_N  thrust_max_N      thrust_N  speed_rad_s      duty  %s\n",
           mx->esc_is_dshot ? "dshot_value" : "pulse_us");
    for (int i = 0; i < n; i++) {
        printf("  %5d  %12.6f  %12.6f  %12.6f  %11.3f  %8.5f", i + 1, (double)out->thrust_min_n[i],
               (double)out->thrust_max_n[i], (double)out->thrust_n[i], (double)out->speed_rad_s[i],
               (double)out->duty[i]);
        if (mx->esc_is_dshot) printf("  %11u", (unsigned)out->dshot_value[i]);
        else printf("  %8.3f", (double)out->pulse_us[i]);
        uint32_t b = 1u << i;
        printf("%s%s\n", (out->at_min_mask & b) ? "  at min" : (out->at_max_mask & b) ? "  at max" : "",
               (out->duty_sat_mask & b) ? "  duty clipped" : "");
    }
    if (out->alloc_status != ALLOC_OK)
        printf("  allocator status %d (%s)\n", out->alloc_status,
               out->alloc_status == ALLOC_CAPPED ? "iteration cap: usable, maybe not optimal" : "error");
}

int cmd_mix(int argc, char **argv)
{
    cli_opt_t opt[] = {{"--airframe", 1, NULL}, {"--wrench", 1, NULL}, {"--vcc", 1, NULL},
                       {"--json", 0, NULL},     {"--priority", 1, NULL}, {"--help", 0, NULL}};
    const size_t n_opt = sizeof opt / sizeof opt[0];
    if (cli_parse("mix", argc, argv, opt, n_opt)) return 2;
    if (cli_get(opt, n_opt, "--help")) { help(); return 0; }
    const char *af_path = cli_get(opt, n_opt, "--airframe");
    const char *wrench_s = cli_get(opt, n_opt, "--wrench");
    if (!af_path || !wrench_s) {
        fprintf(stderr, "anyrotor mix: --airframe and --wrench are required\n");
        return 2;
    }
    airframe_t af;
    char err[256];
    if (airframe_load(af_path, &af, err, sizeof err)) {
        fprintf(stderr, "anyrotor mix: %s\n", err);
        return 1;
    }
    double w[AR_MAX_ROTORS];
    int nw = cli_number_list(wrench_s, w, AR_MAX_ROTORS);
    if (nw != ALLOC_AXES) {
        fprintf(stderr, "anyrotor mix: --wrench needs 6 comma-separated finite numbers "
                        "fx,fy,fz (N),tx,ty,tz (N m), got '%s'\n", wrench_s);
        return 2;
    }
    double vcc = af.vcc_v;
    const char *s = cli_get(opt, n_opt, "--vcc");
    if (s && (cli_number(s, &vcc) || !(vcc > 0 && vcc <= 10 * af.vcc_v))) {
        fprintf(stderr, "anyrotor mix: --vcc must be a voltage in (0, %g] V\n", 10 * af.vcc_v);
        return 2;
    }
    mixer_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.lag_time_s = -1.0f; /* steady duties: see the file comment */
    const char *prio = cli_get(opt, n_opt, "--priority");
    if (!prio || strcmp(prio, "weighted") == 0) {
        cfg.weighted_only = 1;
    } else if (strcmp(prio, "strict") != 0) {
        fprintf(stderr, "anyrotor mix: --priority must be weighted or strict\n");
        return 2;
    }
    mixer_t mx;
    int rc = mixer_init(&mx, &af, &cfg);
    if (rc != MIXER_OK) {
        fprintf(stderr, "anyrotor mix: %s: %s\n", af_path,
                rc == MIXER_ERR_ESC ? "the ESC settings (pulse range, esc_frame_hz) are not usable"
                : rc == MIXER_ERR_ALLOC ? "the allocator refused the rotor geometry or alloc_weights"
                                        : "the model refused the airframe");
        return 1;
    }
    mixer_input_t in;
    memset(&in, 0, sizeof in);
    for (int k = 0; k < ALLOC_AXES; k++) in.wrench[k] = (float)w[k];
    in.vcc_v = (float)vcc;
    in.dt_s = MIXER_DT_DEFAULT_S;
    in.armed = 1;
    mixer_output_t out;
    int st = mixer_step(&mx, &in, &out);
    alloc_rank_t rk;
    mixer_rank(&mx, &rk);
    if (cli_get(opt, n_opt, "--json")) print_json(&af, &mx, &out, (float)vcc, &rk);
    else print_table(&af, &mx, &out, (float)vcc, &rk);
    if (st < 0) {
        fprintf(stderr, "anyrotor mix: allocation failed (status %d)\n", st);
        return 1;
    }
    return 0;
}
