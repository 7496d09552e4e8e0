/* host_sim/scenario_file.h - `anyrotor fly --scenario FILE.csv`: a user's own
 * trajectory as timed setpoints or waypoints, without a ground station.
 *
 * The file: CSV, '#' comment lines, a header line naming the columns, one row
 * per command, times increasing. Columns (world frame, z up: x north, y west,
 * m, s, rad):
 *   t            required: the row holds from t (seconds since power-on) to the next row
 *   x, y, z      required: position
 *   yaw          optional: heading, rad (default 0)
 *   vx, vy, vz   optional: velocity feed-forward; with them the row is a
 *                setpoint (position, velocity linearly interpolated to the next
 *                row), without them a waypoint the onboard reference approaches
 *   land         optional: 1 = land where the vehicle is from this row on (then disarm)
 * As in every scenario, the vehicle arms at 1 s on the floor at the origin;
 * before the first row's time it stays at the origin. The run lasts to the last row + 5 s
 * (or --duration). Items: final distance to the last row's position. */
#ifndef HOST_SIM_SCENARIO_FILE_H
#define HOST_SIM_SCENARIO_FILE_H

#include <stddef.h>
#include "host_sim/scenarios.h"

#define SCEN_FILE_MAX_ROWS 10000

typedef struct {
    double t, p[3], yaw, v[3];
    int land;
} scen_row_t;

typedef struct {
    scenario_t sc;              /* first: the scenario that flies it (its tick finds the rows
                                 * from the scenario_t pointer it is given) */
    int n;
    int has_v;                  /* velocity columns present: setpoints */
    scen_row_t row[SCEN_FILE_MAX_ROWS];
    char name[64];
} scen_file_t;

/* Parse text (len bytes). Returns 0, or -1 with err ("line N: ...") set. */
int scen_file_parse(const char *text, size_t len, scen_file_t *out, char *err, size_t errlen);
/* Read and parse a file, set out->sc up. Returns 0 or -1 (err set). */
int scen_file_load(const char *path, scen_file_t *out, char *err, size_t errlen);
/* Does this --scenario argument name a file (ends in .csv)? */
int scen_file_is_path(const char *arg);

#endif
