/* host_sim/cmd_loop_rate.c - `anyrotor loop-rate --port DEV[:BAUD] --rate-hz R`:
 * store a board's control-loop rate (1, 2, 4 or 8 kHz) with its stored
 * airframe. The board (firmware/target_main.c, COMMAND LINK_CMD_SET_LOOP_RATE)
 * refuses it while armed or with no airframe stored (anyrotor upload first),
 * writes its parameter store otherwise and restarts its loop at the new rate. */
#include <stdio.h>
#include <string.h>

#include "firmware/link_frame.h"
#include "firmware/settings.h"
#include "hal/include/hal.h"
#include "host_sim/board_link.h"
#include "host_sim/cli.h"
#include "host_sim/commands.h"
#include "host_sim/serial_port.h"

static void help(void)
{
    printf("usage: anyrotor loop-rate --port DEV[:BAUD] --rate-hz R\n"
           "  --port DEV[:BAUD]  the board's link serial port (default baud %d)\n"
           "  --rate-hz R        1000, 2000, 4000 or 8000: stored with the board's airframe, in use at once\n"
           "exit: 0 stored, 1 refused by the board (armed, no airframe stored, the store failed), 2 usage,\n"
           "      5 no device / no anyrotor answer / protocol mismatch / reset\n",
           SERIAL_DEFAULT_BAUD);
}

static const char *why_refused(int rc)
{
    switch (rc) {
    case HAL_ERR_BUSY: return "the board is armed (or running a bench): disarm it first";
    case HAL_ERR_NODATA: return "no airframe stored: anyrotor upload first (the rate is kept with it)";
    case HAL_ERR_ARG: return "the board refuses this rate";
    default: return "the parameter store failed";
    }
}

int cmd_loop_rate(int argc, char **argv)
{
    cli_opt_t opt[] = {{"--port", 1, NULL}, {"--rate-hz", 1, NULL}, {"--help", 0, NULL}};
    size_t n_opt = sizeof opt / sizeof opt[0];
    if (cli_parse("loop-rate", argc, argv, opt, n_opt)) return BOARD_EXIT_USAGE;
    if (cli_get(opt, n_opt, "--help")) {
        help();
        return 0;
    }
    const char *port = cli_get(opt, n_opt, "--port"), *s = cli_get(opt, n_opt, "--rate-hz");
    double v;
    if (!port || !s || cli_number(s, &v) || v != (double)(unsigned)v || !settings_rate_ok((uint32_t)v)) {
        fprintf(stderr, "anyrotor loop-rate: --port DEV[:BAUD] and --rate-hz 1000|2000|4000|8000 are required\n");
        return BOARD_EXIT_USAGE;
    }
    board_link_t b;
    if (board_link_open(&b, port)) {
        fprintf(stderr, "anyrotor loop-rate: %s\n", b.why);
        board_link_close(&b);
        return BOARD_EXIT_LINK;
    }
    b.timeout_ms = BOARD_LINK_SAVE_TIMEOUT_MS;  /* a sector erase */
    uint8_t pl[LINK_MAX_PAYLOAD];
    link_command_t c = {LINK_CMD_SET_LOOP_RATE, (uint32_t)v}, r;
    pil_frame_t f;
    int rc = board_link_request(&b, LINK_MSG_COMMAND, pl, link_pack_command(&c, pl, sizeof pl), LINK_MSG_COMMAND, &f);
    if (rc || link_unpack_command(&r, f.payload, f.len) || r.id != (LINK_CMD_SET_LOOP_RATE | 0x80u)) {
        fprintf(stderr, "anyrotor loop-rate: %s\n", rc ? b.why : "a wrong answer from the board");
        board_link_close(&b);
        return BOARD_EXIT_LINK;
    }
    board_link_close(&b);
    int brc = (int)(int32_t)r.arg;
    if (brc != 0) {
        fprintf(stderr, "anyrotor loop-rate: refused: %s (%d)\n", why_refused(brc), brc);
        return BOARD_EXIT_REFUSED;
    }
    printf("loop rate      %u Hz stored; the board's loop runs at it now\n", (unsigned)v);
    return BOARD_EXIT_OK;
}
