/* tests/pil/loop_bits/stream.h - see stream.c. */
#ifndef TESTS_PIL_LOOP_BITS_STREAM_H
#define TESTS_PIL_LOOP_BITS_STREAM_H

#include <stdint.h>
#include "firmware/loop.h"

/* periods of the synthetic flight at rate_hz through lp; the hash of its
 * outputs (0 if loop_init refused the airframe); the last failsafe state. */
uint32_t loop_bits_run(loop_t *lp, const airframe_t *af, float rate_hz, int periods, int *state_out);

#define LOOP_BITS_SECONDS 2.5f

#endif
