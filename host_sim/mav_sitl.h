/* host_sim/mav_sitl.h - the MAVLink vehicle (firmware/mavlink/mav_vehicle.h)
 * on a UDP socket in SITL, for `anyrotor fly --mavlink udp:HOST:PORT`.
 *
 * One socket, bound to an ephemeral local port, sends to HOST:PORT (default
 * 127.0.0.1:14550, where QGroundControl listens) and answers whoever sent the
 * last datagram (a ground station replies to the sender's port). It runs as
 * the runner's I/O seam (sitl_t.io_fn) at the start of every control period:
 * the previous period's telemetry to the vehicle, its frames out, received
 * datagrams in, and - when the ground station commands the vehicle (scenario
 * gcs) - the command selector's output into the flight stack's command.
 * Pacing: the simulation waits for the wall clock at `speed` times real time
 * (0: as fast as it goes). Ending (scenario gcs): once a ground station has
 * been heard, the run ends after it stays silent for quiet_s of simulated
 * time. The parameter file (--params F): loaded at start, written whenever
 * the vehicle asks to store (every accepted PARAM_SET by default,
 * MAV_CMD_PREFLIGHT_STORAGE), one "NAME VALUE" line per parameter. */
#ifndef HOST_SIM_MAV_SITL_H
#define HOST_SIM_MAV_SITL_H

#include "firmware/cmd_source.h"
#include "firmware/mavlink/mav_vehicle.h"
#include "host_sim/sitl.h"

typedef struct {
    int fd;
    unsigned char remote[32];   /* struct sockaddr_storage of the peer (opaque here) */
    unsigned remote_len;
    mav_vehicle_t mv;
    airframe_t af;              /* the firmware's view of the airframe (parameters change it) */
    sitl_t *sim;                /* the run whose loop body the vehicle is attached to */
    int commands;               /* the ground station commands the vehicle (scenario gcs) */
    double speed;               /* wall-clock pacing factor, 0 = none */
    double wall0;
    double quiet_s;             /* gcs: end after the ground station is silent this long */
    const char *params_path;
    long tx_datagrams, rx_datagrams;
} mav_sitl_t;

/* Parse "udp:HOST:PORT" (udp:HOST: port 14550; udp: 127.0.0.1:14550), open the socket and set up
 * the vehicle for s (after sitl_init), attached to s->loop (m must outlive the run; mav_sitl_close
 * detaches it). Returns 0, or -1 with a message in err. */
int mav_sitl_open(mav_sitl_t *m, sitl_t *s, const char *spec, int commands, double speed,
                  const char *params_path, char *err, size_t errlen);
/* the sitl_t.io_fn */
void mav_sitl_io(void *ctx, sitl_t *s);
void mav_sitl_close(mav_sitl_t *m);

/* Pacing only (--realtime without --mavlink): an io_fn with a double* speed... */
typedef struct {
    double speed, wall0;
} sitl_pace_t;
void sitl_pace_io(void *ctx, sitl_t *s);

/* Apply a parameter file's text ("NAME VALUE" lines; others ignored): airframe
 * values first (then fc_init), then the rest, each through mav_param_set's
 * checks. Returns the number applied. */
int mav_params_text_apply(mav_env_t *env, mav_settings_t *set, const char *text, size_t len);
/* Load / save a parameter file against the vehicle (0, or -1 when it cannot be read/written). */
int mav_params_load(mav_sitl_t *m, sitl_t *s, const char *path);
int mav_params_save(mav_sitl_t *m, sitl_t *s, const char *path);

#endif
