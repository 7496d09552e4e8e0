/* tests/bench/bench_fc.h - `make bench` rows for the flight stack:
 * closed-loop SITL speed (simulated seconds per wall second, quad_x flying
 * the hover scenario at 1 kHz control, with the seed plant and with all plant
 * extras), and the cost of one fc_step (quad_x, octo_x) measured by replaying
 * the inputs of a recorded SITL flight through a fresh fc_t (fc_step is
 * deterministic, so the replay takes exactly the closed loop's path). */
#ifndef TESTS_BENCH_BENCH_FC_H
#define TESTS_BENCH_BENCH_FC_H
void bench_fc_report(void);
#endif
