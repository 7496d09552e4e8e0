/* host_sim/cmd_rc_decode.c - `anyrotor rc-decode`: a receiver monitor. It
 * runs a recorded receiver byte stream (a file, or stdin for "-") through the
 * firmware's own decoder (firmware/rc/crsf.h or sbus.h) and prints one CSV
 * row per valid channel frame,
 *   frame,ch1,...,ch16,failsafe,frame_lost,lq
 * (channels in microseconds; lq empty where the protocol has none, or before
 * the first CRSF link statistics), then one summary line starting with '#'.
 * A recording has no arrival times, so frames are found by their layout
 * alone (CRSF: sync, length, CRC; SBUS: start and end byte).
 * Exit codes: 0 done, 1 the file cannot be read, 2 bad arguments. */
#include <stdio.h>
#include <string.h>
#include "firmware/rc/crsf.h"
#include "firmware/rc/sbus.h"
#include "host_sim/cli.h"
#include "host_sim/commands.h"

static void help(void)
{
    printf("usage: anyrotor rc-decode --protocol crsf|sbus [FILE|-]\n"
           "  --protocol P    crsf (ExpressLRS, Crossfire: 420000 baud 8N1) or sbus (100000 baud 8E2,\n"
           "                  bytes as after the inverter)\n"
           "  FILE            the recorded bytes (default or '-': standard input)\n"
           "prints frame,ch1,...,ch16,failsafe,frame_lost,lq for each valid channel frame (us), then\n"
           "'# valid frames N (channels C), CRC failures F, malformed M, resyncs R'\n");
}

static void row(unsigned long k, const rc_frame_t *f, int have_lq)
{
    printf("%lu", k);
    for (int i = 0; i < RC_MAX_CHANNELS; i++) printf(",%u", f->us[i]);
    printf(",%u,%u,", f->failsafe, f->frame_lost);
    if (have_lq && f->lq != RC_LQ_NONE) printf("%d", f->lq);
    printf("\n");
}

int cmd_rc_decode(int argc, char **argv)
{
    const char *path = NULL;
    char *opts[16];
    int n_args = 0;
    for (int i = 0; i < argc; i++) {
        /* the one positional argument: anything not an option or an option's value */
        if (argv[i][0] != '-' || strcmp(argv[i], "-") == 0) {
            if (i > 0 && strcmp(argv[i - 1], "--protocol") == 0) { if (n_args < 16) opts[n_args++] = argv[i]; continue; }
            if (path) { fprintf(stderr, "anyrotor rc-decode: one input file only\n"); return 2; }
            path = argv[i];
            continue;
        }
        if (n_args < 16) opts[n_args++] = argv[i];
    }
    cli_opt_t opt[] = {{"--protocol", 1, NULL}, {"--help", 0, NULL}};
    const size_t n_opt = sizeof opt / sizeof opt[0];
    if (cli_parse("rc-decode", n_args, opts, opt, n_opt)) return 2;
    if (cli_get(opt, n_opt, "--help")) { help(); return 0; }
    const char *proto = cli_get(opt, n_opt, "--protocol");
    if (!proto || (strcmp(proto, "crsf") && strcmp(proto, "sbus"))) {
        fprintf(stderr, "anyrotor rc-decode: --protocol crsf or sbus is required\n");
        return 2;
    }
    int sbus = strcmp(proto, "sbus") == 0;
    FILE *in = stdin;
    if (path && strcmp(path, "-")) {
        in = fopen(path, "rb");
        if (!in) { fprintf(stderr, "anyrotor rc-decode: cannot open %s\n", path); return 1; }
    }
    static crsf_decoder_t cd;
    static sbus_decoder_t sd;
    crsf_init(&cd);
    sbus_init(&sd);
    printf("frame");
    for (int i = 1; i <= RC_MAX_CHANNELS; i++) printf(",ch%d", i);
    printf(",failsafe,frame_lost,lq\n");
    unsigned long k = 0;
    int c;
    while ((c = getc(in)) != EOF) {
        if (sbus) {
            if (sbus_feed(&sd, (uint8_t)c, 0)) row(++k, &sd.last, 0);
        } else if (crsf_feed(&cd, (uint8_t)c, 0) == CRSF_GOT_CHANNELS) {
            row(++k, &cd.last, cd.have_lq);
        }
    }
    int err = ferror(in);
    if (in != stdin) fclose(in);
    if (err) { fprintf(stderr, "anyrotor rc-decode: read error\n"); return 1; }
    const rc_counters_t *n = sbus ? &sd.cnt : &cd.cnt;
    printf("# valid frames %u (channels %u), CRC failures %u, malformed %u, resyncs %u\n", n->frames,
           n->channel_frames, n->crc_errors, n->malformed, n->resyncs);
    return 0;
}
