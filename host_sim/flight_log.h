/* host_sim/flight_log.h - an in-memory table of named columns, one row per
 * logged instant, written as CSV (DESIGN.md section 5) and read by the plots. */
#ifndef HOST_SIM_FLIGHT_LOG_H
#define HOST_SIM_FLIGHT_LOG_H

#include <stddef.h>
#include "host_sim/plant.h"

#define FLIGHT_LOG_MAX_COLS 160
#define FLIGHT_LOG_NAME_LEN 24

typedef struct {
    int n_cols;
    char names[FLIGHT_LOG_MAX_COLS][FLIGHT_LOG_NAME_LEN];
    double *data;         /* row-major, n_rows x n_cols */
    size_t n_rows, cap_rows;
} flight_log_t;

void flight_log_init(flight_log_t *log);
void flight_log_free(flight_log_t *log);
int flight_log_add_col(flight_log_t *log, const char *name);      /* index, or -1 when full */
int flight_log_col(const flight_log_t *log, const char *name);    /* index, or -1 */
double *flight_log_new_row(flight_log_t *log);                    /* zeroed row, NULL on OOM */
int flight_log_write_csv(const flight_log_t *log, const char *path); /* 0, or -1 (errno set) */

/* The DESIGN.md columns t,px..qz,wx..wz,phi1..N,u1..N; returns the index of "t". */
int flight_log_add_state_cols(flight_log_t *log, int n_rotors);
/* Fill those columns of row from the plant (applied duties as u). */
void flight_log_put_state(const flight_log_t *log, double *row, const plant_t *p);

#endif
