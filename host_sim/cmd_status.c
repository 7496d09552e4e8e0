/* host_sim/cmd_status.c - `anyrotor status --port DEV[:BAUD]`: what a board is and how it runs. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "firmware/failsafe.h"
#include "host_sim/board_link.h"
#include "host_sim/cli.h"
#include "host_sim/commands.h"
#include "host_sim/serial_port.h"

static void help(void)
{
    printf("usage: anyrotor status --port DEV[:BAUD]\n"
           "  --port DEV[:BAUD]  the board's link serial port (default baud %d), e.g. /dev/ttyACM0:921600\n"
           "exit: 0 answered, 2 usage, 5 no device / no anyrotor answer / protocol mismatch / reset\n",
           SERIAL_DEFAULT_BAUD);
}

int cmd_status(int argc, char **argv)
{
    cli_opt_t opt[] = {{"--port", 1, NULL}, {"--help", 0, NULL}};
    size_t n_opt = sizeof opt / sizeof opt[0];
    if (cli_parse("status", argc, argv, opt, n_opt)) return BOARD_EXIT_USAGE;
    if (cli_get(opt, n_opt, "--help")) {
        help();
        return 0;
    }
    const char *port = cli_get(opt, n_opt, "--port");
    if (!port) {
        fprintf(stderr, "anyrotor status: --port DEV[:BAUD] is required\n");
        return BOARD_EXIT_USAGE;
    }
    board_link_t b;
    link_status_t st;
    if (board_link_open(&b, port) || board_link_status(&b, &st)) {
        fprintf(stderr, "anyrotor status: %s\n", b.why);
        board_link_close(&b);
        return BOARD_EXIT_LINK;
    }
    board_link_close(&b);
    printf("board          %s (%s, %.0f MHz)\n", st.board, st.mcu, st.cpu_hz / 1e6);
    printf("firmware       %s, link protocol %u, up %.1f s\n", st.fw_version, st.protocol_version,
           st.uptime_ms / 1000.0);
    if (st.health & LINK_HEALTH_STORE) printf("airframe       %s (%u bytes stored)\n", st.af_name, st.af_bytes);
    else printf("airframe       none stored\n");
    printf("sensors        imu %s, battery %s, esc %s\n", st.health & LINK_HEALTH_IMU ? "ok" : "absent",
           st.health & LINK_HEALTH_BATTERY ? "ok" : "no data", st.health & LINK_HEALTH_ESC ? "on" : "silent");
    if (st.loop_hz > 0.0f)
        printf("loop           %.0f Hz, period cost %u cycles (worst %u), %u overruns\n", st.loop_hz,
               st.period_cycles, st.period_cycles_max, st.overruns);
    else printf("loop           not running\n");
    if (isnan(st.battery_v)) printf("battery        no data\n");
    else if (isnan(st.current_a)) printf("battery        %.2f V\n", st.battery_v);
    else printf("battery        %.2f V, %.2f A\n", st.battery_v, st.current_a);
    printf("arming         %s\n", st.fs_state < FS_STATE_COUNT ? fs_state_name((fs_state_t)st.fs_state) : "?");
    if (st.last_reason) printf("last event     %s\n", fs_reason_name((fs_reason_t)st.last_reason));
    if (st.last_fault_pc) printf("last fault     HardFault at pc 0x%08x before this boot\n", st.last_fault_pc);
    else printf("last fault     none\n");
    return BOARD_EXIT_OK;
}
