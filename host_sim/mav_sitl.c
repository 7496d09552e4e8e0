/* host_sim/mav_sitl.c - MAVLink over UDP in SITL (mav_sitl.h). POSIX sockets. */
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <netdb.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>
#include "host_sim/mav_sitl.h"

_Static_assert(sizeof(struct sockaddr_in6) <= sizeof(((mav_sitl_t *)0)->remote), "remote too small");

static double wall_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void pace(double speed, double wall0, double t_s)
{
    if (!(speed > 0.0)) return;
    double ahead = wall0 + t_s / speed - wall_now();
    if (ahead < 0.002) return; /* sleep in slices of at least 2 ms */
    struct timespec ts = {(time_t)ahead, (long)((ahead - floor(ahead)) * 1e9)};
    nanosleep(&ts, NULL);
}

void sitl_pace_io(void *ctx, sitl_t *s)
{
    sitl_pace_t *p = ctx;
    if (s->step == 0) p->wall0 = wall_now();
    pace(p->speed, p->wall0, s->t_s);
}

static mav_env_t env_of(mav_sitl_t *m, sitl_t *s)
{
    mav_env_t e = {&s->loop.fc, &m->af, &s->out, (float)s->plant.i_bat_a};
    return e;
}

int mav_sitl_open(mav_sitl_t *m, sitl_t *s, const char *spec, int commands, double speed,
                  const char *params_path, char *err, size_t errlen)
{
    memset(m, 0, sizeof *m);
    m->fd = -1;
    /* udp:HOST:PORT, udp:HOST (port 14550), udp (127.0.0.1:14550) */
    const char *hp = strncmp(spec, "udp:", 4) == 0 ? spec + 4 : (strcmp(spec, "udp") == 0 ? "" : spec);
    char host[256], port_s[16];
    const char *colon = strrchr(hp, ':');
    size_t hl = colon ? (size_t)(colon - hp) : strlen(hp);
    if (hl >= sizeof host) {
        snprintf(err, errlen, "--mavlink: expected udp:HOST:PORT, got '%s'", spec);
        return -1;
    }
    memcpy(host, hp, hl);
    host[hl] = '\0';
    if (!host[0]) snprintf(host, sizeof host, "127.0.0.1");
    snprintf(port_s, sizeof port_s, "%s", colon ? colon + 1 : "14550");
    char *end;
    long port = strtol(port_s, &end, 10);
    if (!port_s[0] || *end || port < 1 || port > 65535) {
        snprintf(err, errlen, "--mavlink: bad port in '%s' (udp:HOST:PORT)", spec);
        return -1;
    }
    struct addrinfo hints, *ai = NULL;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_DGRAM;
    if (getaddrinfo(host, port_s, &hints, &ai) != 0 || !ai) {
        snprintf(err, errlen, "--mavlink: cannot resolve '%s'", host);
        return -1;
    }
    m->fd = socket(ai->ai_family, SOCK_DGRAM, 0);
    if (m->fd < 0 || fcntl(m->fd, F_SETFL, O_NONBLOCK) != 0) {
        snprintf(err, errlen, "--mavlink: socket: %s", strerror(errno));
        freeaddrinfo(ai);
        return -1;
    }
    memcpy(m->remote, ai->ai_addr, ai->ai_addrlen);
    m->remote_len = (unsigned)ai->ai_addrlen;
    freeaddrinfo(ai);
    m->af = s->af;
    mav_vehicle_init(&m->mv, NULL);
    m->commands = commands;
    m->mv.watch_only = !commands;
    m->speed = speed;
    m->quiet_s = 5.0;
    m->params_path = params_path;
    loop_attach_mav(&s->loop, &m->mv, &m->af, &s->out);
    m->sim = s;
    if (params_path && access(params_path, F_OK) == 0 && mav_params_load(m, s, params_path)) {
        snprintf(err, errlen, "--params: cannot read %s", params_path);
        return -1;
    }
    return 0;
}

void mav_sitl_close(mav_sitl_t *m)
{
    if (m->fd >= 0) close(m->fd);
    m->fd = -1;
    if (m->sim && m->sim->loop.mav == &m->mv) loop_attach_mav(&m->sim->loop, NULL, NULL, NULL);
    m->sim = NULL;
}

void mav_sitl_io(void *ctx, sitl_t *s)
{
    mav_sitl_t *m = ctx;
    if (s->step == 0) m->wall0 = wall_now();
    uint32_t now_us = (uint32_t)(uint64_t)(s->t_s * 1e6 + 0.5); /* the loop body's clock */
    mav_vehicle_t *mv = &m->mv;
    /* what the loop body's vehicle answered and streamed in the last period */
    uint8_t out[MAV_OUT_CAP];
    size_t n_out = loop_tx_mav(&s->loop, out, sizeof out);
    if (n_out && sendto(m->fd, out, n_out, 0, (struct sockaddr *)m->remote, m->remote_len) >= 0)
        m->tx_datagrams++;
    for (;;) {
        uint8_t buf[2048];
        struct sockaddr_storage from;
        socklen_t fl = sizeof from;
        ssize_t n = recvfrom(m->fd, buf, sizeof buf, 0, (struct sockaddr *)&from, &fl);
        if (n < 0) break;
        m->rx_datagrams++;
        memcpy(m->remote, &from, fl); /* answer whoever talks to us */
        m->remote_len = (unsigned)fl;
        loop_rx_mav(&s->loop, buf, (size_t)n, now_us);
    }
    /* what the vehicle asks of the runner (a board's main would reset or
     * write its parameter store) */
    const unsigned req = loop_take_requests(&s->loop);
    if (req & LOOP_REQ_REBOOT) {
        fc_init_mixer(&s->loop.fc, &m->af, (float)s->cfg.dt_s, mixer_backend(&s->loop.fc.mix));
        mav_vehicle_text(mv, 6, "rebooted (flight stack re-initialised)");
    }
    if (req & LOOP_REQ_SAVE) {
        if (m->params_path && mav_params_save(m, s, m->params_path))
            mav_vehicle_text(mv, 3, "parameter file not written");
    }
    /* the ground station's command and a DO_MOTOR_TEST go through the loop
     * body (mv->watch_only: a scenario flies, the vehicle only watches) */
    if (m->commands && mv->gcs_seen && (double)(now_us - mv->gcs_last_us) * 1e-6 > m->quiet_s) s->stop = 1;
    pace(m->speed, m->wall0, s->t_s);
}

int mav_params_save(mav_sitl_t *m, sitl_t *s, const char *path)
{
    mav_env_t env = env_of(m, s);
    char tmp[1024];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (!f) return -1;
    int n = mav_param_count(&env);
    for (int i = 0; i < n; i++) {
        char name[MAV_PARAM_ID_LEN + 1];
        float v;
        uint8_t type;
        if (mav_param_get(&env, &m->mv.set, i, name, &v, &type) == 0) fprintf(f, "%s %.9g\n", name, (double)v);
    }
    if (fclose(f) != 0) return -1;
    return rename(tmp, path) == 0 ? 0 : -1;
}

int mav_params_text_apply(mav_env_t *env, mav_settings_t *set, const char *text, size_t len)
{
    int applied = 0, reinit_any = 0;
    /* two passes: airframe values (which re-derive the gains) first, then the rest */
    for (int pass = 0; pass < 2; pass++) {
        size_t pos = 0;
        while (pos < len) {
            size_t end = pos;
            while (end < len && text[end] != '\n') end++;
            char line[128];
            size_t n = end - pos < sizeof line - 1 ? end - pos : sizeof line - 1;
            memcpy(line, text + pos, n);
            line[n] = '\0';
            pos = end + 1;
            char name[64];
            float v;
            if (sscanf(line, "%63s %f", name, &v) != 2) continue;
            int is_af = strncmp(name, "AF_", 3) == 0;
            if (is_af != (pass == 0)) continue;
            int idx = mav_param_find(env, name), reinit = 0;
            if (idx >= 0 && mav_param_set(env, set, idx, v, &reinit) == MAV_PSET_OK) {
                applied++;
                reinit_any |= reinit;
            }
        }
        if (pass == 0 && reinit_any) mav_reinit_fc(env);
    }
    return applied;
}

int mav_params_load(mav_sitl_t *m, sitl_t *s, const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    static char text[65536];
    size_t n = fread(text, 1, sizeof text, f);
    fclose(f);
    mav_env_t env = env_of(m, s);
    mav_params_text_apply(&env, &m->mv.set, text, n);
    m->mv.tx.sysid = (uint8_t)m->mv.set.sys_id;
    return 0;
}
