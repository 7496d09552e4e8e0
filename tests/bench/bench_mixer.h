/* tests/bench/bench_mixer.h - `make bench` rows for the mixer: wall-clock cost
 * of one full mixer_step (bounds, allocation, motor inversion, ESC values,
 * observer) for quad_x, hexa_x and octo_x, with wrenches inside the bounds and
 * with saturating ones, and of the fixed-point motor inversion per rotor. */
#ifndef TESTS_BENCH_BENCH_MIXER_H
#define TESTS_BENCH_BENCH_MIXER_H
void bench_mixer_report(void);
#endif
