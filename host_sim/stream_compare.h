/* host_sim/stream_compare.h - one period of a target (PIL, HITL) against the
 * host's own run of the same code: equal bit for bit or not. */
#ifndef HOST_SIM_STREAM_COMPARE_H
#define HOST_SIM_STREAM_COMPARE_H

#include "firmware/fc.h"

/* The ESC command of the period: duties, DShot values and pulse widths of every rotor. */
int stream_esc_equal(const fc_output_t *a, const fc_output_t *b);
/* The telemetry of the period, as the link carries it (both FC_TLM parts). */
int stream_tlm_equal(const fc_telemetry_t *a, const fc_telemetry_t *b);

#endif
