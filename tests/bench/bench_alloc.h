/* tests/bench/bench_alloc.h - host cost of the bounded allocator, for `make bench`. */
#ifndef TESTS_BENCH_BENCH_ALLOC_H
#define TESTS_BENCH_BENCH_ALLOC_H

/* Print table rows "alloc <airframe> <case> ..." with ns per call, mean and
 * max face solves; cases: hover (fast path), a set of saturating wrenches
 * solved cold (reset before each call) and warm (a slowly turning demand). */
void bench_alloc_report(void);

/* One named scenario, `reps` calls, for instruction counting under
 * callgrind (--toggle-collect=alloc_solve) or a target harness; returns the
 * total face solves. airframe: "quad", "hexa", "octo", "tilted_hexa",
 * "omni"; scenario: "hover", "sat_cold", "sat_warm". Returns -1 if unknown. */
long bench_alloc_run(const char *airframe, const char *scenario, int reps);

#endif
