/* tests/bench/bench_util.h - shared by the benchmark sections of `make bench`. */
#ifndef TESTS_BENCH_UTIL_H
#define TESTS_BENCH_UTIL_H
double bench_now_s(void);   /* monotonic wall clock, s */
/* one row of the bench table: what, value, unit, the goal it is measured against */
void bench_row(const char *what, double value, const char *unit, const char *goal);
#endif
