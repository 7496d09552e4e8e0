/* host_sim/anyrotor_main.c - the `anyrotor` command: dispatch to a subcommand. */
#include <stdio.h>
#include <string.h>
#include "host_sim/commands.h"

typedef struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *help;
} command_t;

static const command_t COMMANDS[] = {
    {"open-loop", cmd_open_loop, "the plant alone under constant duties (seed Section 4)"},
    {"mix", cmd_mix, "one allocation: wrench -> thrusts, speeds, duties, ESC values"},
    {"fly", cmd_fly, "the firmware flying the plant in lockstep (SITL) through a scenario"},
    {"bench", cmd_bench, "firmware bench mode in SITL: drive a motor through a profile, log it"},
    {"benchfit", cmd_benchfit, "fit C_L, kappa, K_t, R, J from a motor bench log"},
    {"pil", cmd_pil, "the firmware image in QEMU (Cortex-M4/M3) flying the plant: processor-in-the-loop"},
    {"hitl", cmd_hitl, "the board's own flight loop (QEMU or a real board) on the plant's readings: hardware-in-the-loop"},
    {"upload", cmd_upload, "write an airframe into a board's parameter store over a serial port"},
    {"loop-rate", cmd_loop_rate, "store a board's control-loop rate (1/2/4/8 kHz) with its airframe, over a serial port"},
    {"status", cmd_status, "a board over a serial port: firmware, stored airframe, health, loop, battery"},
    {"rc-decode", cmd_rc_decode, "receiver monitor: decode a recorded CRSF or SBUS byte stream to CSV"},
};

static void usage(FILE *f)
{
    fprintf(f, "usage: anyrotor COMMAND [options]   (anyrotor COMMAND --help for its options)\n\n");
    for (size_t i = 0; i < sizeof COMMANDS / sizeof COMMANDS[0]; i++)
        fprintf(f, "  %-10s %s\n", COMMANDS[i].name, COMMANDS[i].help);
}

int main(int argc, char **argv)
{
    if (argc < 2 || strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    for (size_t i = 0; i < sizeof COMMANDS / sizeof COMMANDS[0]; i++)
        if (strcmp(argv[1], COMMANDS[i].name) == 0) return COMMANDS[i].run(argc - 2, argv + 2);
    fprintf(stderr, "anyrotor: unknown command '%s'\n\n", argv[1]);
    usage(stderr);
    return 2;
}
