/* host_sim/commands.h - the anyrotor subcommands; each lives in its own cmd_*.c.
 * Each takes the arguments after its name and returns the process exit code. */
#ifndef HOST_SIM_COMMANDS_H
#define HOST_SIM_COMMANDS_H

int cmd_open_loop(int argc, char **argv);
int cmd_mix(int argc, char **argv);
int cmd_fly(int argc, char **argv);
int cmd_bench(int argc, char **argv);
int cmd_benchfit(int argc, char **argv);
int cmd_pil(int argc, char **argv);
int cmd_hitl(int argc, char **argv);
int cmd_loop_rate(int argc, char **argv);
int cmd_upload(int argc, char **argv);
int cmd_status(int argc, char **argv);
int cmd_rc_decode(int argc, char **argv);

#endif
