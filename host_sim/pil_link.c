/* host_sim/pil_link.c - QEMU start/stop and the framed link to the target
 * image, shared by `anyrotor pil` (cmd_pil.c) and `anyrotor bench --board`
 * (bench_pil.c). See pil_link.h. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "host_sim/pil_link.h"

double pil_wall_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void pil_link_init(pil_link_t *p)
{
    memset(p, 0, sizeof *p);
    p->wfd = p->rfd = -1;
    link_decoder_init(&p->dec);
}

int pil_link_start(pil_link_t *p, const char *machine, const char *elf, int semihost, int icount,
                     const char *log_path, int timeout_s)
{
    strcpy(p->dir, "/tmp/anyrotor-pil-XXXXXX");
    if (!mkdtemp(p->dir)) return -1;
    int srv = -1;
    char chardev[200];
    if (semihost) {
        snprintf(p->fifo_in, sizeof p->fifo_in, "%s/link.h2t", p->dir);   /* names from the netduino board files */
        snprintf(p->fifo_out, sizeof p->fifo_out, "%s/link.t2h", p->dir);
        if (mkfifo(p->fifo_in, 0600) || mkfifo(p->fifo_out, 0600)) return -1;
        p->wfd = open(p->fifo_in, O_RDWR);   /* read-write: neither side's open waits for the other */
        p->rfd = open(p->fifo_out, O_RDWR);
        if (p->wfd < 0 || p->rfd < 0) return -1;
    } else {
        snprintf(p->sock, sizeof p->sock, "%s/link.sock", p->dir);
        srv = socket(AF_UNIX, SOCK_STREAM, 0);
        struct sockaddr_un a;
        memset(&a, 0, sizeof a);
        a.sun_family = AF_UNIX;
        memcpy(a.sun_path, p->sock, strlen(p->sock) + 1);
        if (srv < 0 || bind(srv, (struct sockaddr *)&a, sizeof a) || listen(srv, 1)) return -1;
        snprintf(chardev, sizeof chardev, "socket,id=link,path=%s", p->sock);
    }
    char elf_abs[4096], log_abs[4096], tmo[16], ic[32];
    if (!realpath(elf, elf_abs)) {
        fprintf(stderr, "anyrotor: %s: %s (build it with make firmware BOARD=%s)\n", elf, strerror(errno), machine);
        return -1;
    }
    snprintf(tmo, sizeof tmo, "%d", timeout_s);
    snprintf(ic, sizeof ic, "shift=%d", icount);
    const char *argv[32];
    int k = 0;
    argv[k++] = "timeout";
    argv[k++] = "-s";
    argv[k++] = "KILL";
    argv[k++] = tmo;
    argv[k++] = "qemu-system-arm";
    argv[k++] = "-M";
    argv[k++] = machine;
    argv[k++] = "-nographic";
    argv[k++] = "-monitor";
    argv[k++] = "none";
    if (semihost) {
        argv[k++] = "-semihosting-config";
        argv[k++] = "enable=on,target=native";
        argv[k++] = "-serial";
        argv[k++] = "null";
    } else {
        argv[k++] = "-chardev";
        argv[k++] = chardev;
        argv[k++] = "-serial";
        argv[k++] = "chardev:link";
    }
    if (p->serial_mav[0]) {  /* USART2: the MAVLink UART (USART3, the RC UART, stays unconnected) */
        argv[k++] = "-serial";
        argv[k++] = p->serial_mav;
    }
    argv[k++] = "-kernel";
    argv[k++] = elf_abs;
    if (icount >= 0) {
        argv[k++] = "-icount";
        argv[k++] = ic;
    }
    argv[k] = NULL;
    int lf = open(log_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (lf < 0 || !realpath(log_path, log_abs)) log_abs[0] = 0;
    pid_t pid = fork();
    if (pid < 0) return -1;
    if (pid == 0) {
        setpgid(0, 0);
        if (lf >= 0) {
            dup2(lf, 1);
            dup2(lf, 2);
        }
        int nul = open("/dev/null", O_RDONLY);
        if (nul >= 0) dup2(nul, 0);
        if (srv >= 0) close(srv);
        if (semihost) {
            close(p->wfd);
            close(p->rfd);
            if (chdir(p->dir)) _exit(126);  /* the target opens link.h2t / link.t2h relative to here */
        }
        execvp(argv[0], (char *const *)argv);
        _exit(127);
    }
    if (lf >= 0) close(lf);
    setpgid(pid, pid);
    p->qemu_pgid = pid;
    if (semihost) return 0;
    struct pollfd pf = {srv, POLLIN, 0};
    if (poll(&pf, 1, PIL_LINK_BOOT_TIMEOUT_MS) != 1) {
        close(srv);
        fprintf(stderr, "anyrotor: QEMU did not connect its USART (see %s)\n", log_abs);
        return -1;
    }
    p->wfd = p->rfd = accept(srv, NULL, NULL);
    close(srv);
    return p->wfd < 0 ? -1 : 0;
}

void pil_link_stop(pil_link_t *p)
{
    /* closing the FIFOs ends a semihosting read the target may be blocked in */
    if (p->rfd >= 0 && p->rfd != p->wfd) close(p->rfd);
    if (p->wfd >= 0) close(p->wfd);
    p->wfd = p->rfd = -1;
    if (p->qemu_pgid > 0) {
        kill(-p->qemu_pgid, SIGTERM);
        for (int i = 0; i < 40 && p->qemu_pgid > 0; i++) {
            if (waitpid(p->qemu_pgid, NULL, WNOHANG) == p->qemu_pgid) p->qemu_pgid = 0;
            else usleep(50000);
        }
        if (p->qemu_pgid > 0) {
            kill(-p->qemu_pgid, SIGKILL);
            waitpid(p->qemu_pgid, NULL, 0);
            p->qemu_pgid = 0;
        }
    }
    if (p->sock[0]) unlink(p->sock);
    if (p->fifo_in[0]) unlink(p->fifo_in);
    if (p->fifo_out[0]) unlink(p->fifo_out);
    if (p->dir[0]) rmdir(p->dir);
}

/* ---- frames ---- */

int pil_link_send(pil_link_t *p, uint8_t type, const uint8_t *payload, int len)
{
    if (len < 0) return -1;
    uint8_t wire[LINK_MAX_WIRE];
    size_t n = link_frame_encode(wire, sizeof wire, type, p->tx_seq++, payload, (size_t)len);
    return pil_link_send_raw(p, wire, n);
}

/* Next frame of type want (0: any; LOG frames are shown, others dropped) within timeout_ms. */
int pil_link_wait(pil_link_t *p, uint8_t want, int timeout_ms, pil_frame_t *out)
{
    double deadline = pil_wall_s() + timeout_ms / 1000.0;
    for (;;) {
        while (p->rpos < p->rhave) {
            link_frame_t f;
            if (!link_decoder_feed(&p->dec, p->rbuf[p->rpos++], &f)) continue;
            if (f.type == LINK_MSG_LOG) {
                p->n_log++;
                fprintf(stderr, "target: %.*s\n", f.len, (const char *)f.payload);
            }
            if (f.type == LINK_MSG_FAULT && want != LINK_MSG_FAULT) {
                link_fault_t ft;
                if (link_unpack_fault(&ft, f.payload, f.len) == LINK_OK)
                    snprintf(p->why, sizeof p->why, "the target took a HardFault at pc 0x%08x", ft.pc);
                return -1;
            }
            if (want != 0 && f.type != want) continue;
            out->type = f.type;
            out->len = f.len;
            out->seq = f.seq;
            memcpy(out->payload, f.payload, f.len);
            return 0;
        }
        int left = (int)ceil((deadline - pil_wall_s()) * 1000.0);  /* a 1 ms wait still polls once */
        if (left <= 0) return -1;
        struct pollfd pf = {p->rfd, POLLIN, 0};
        int r = poll(&pf, 1, left);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return -1;
        ssize_t n = read(p->rfd, p->rbuf, sizeof p->rbuf);
        if (n <= 0) return -1;
        p->rhave = (size_t)n;
        p->rpos = 0;
    }
}


int pil_link_send_raw(pil_link_t *p, const uint8_t *bytes, size_t n)
{
    while (n) {
        ssize_t w = write(p->wfd, bytes, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return -1;
        bytes += w;
        n -= (size_t)w;
    }
    return 0;
}

int pil_link_hello(pil_link_t *p, link_hello_t *hello)
{
    pil_frame_t f;
    if (pil_link_wait(p, LINK_MSG_HELLO, PIL_LINK_BOOT_TIMEOUT_MS, &f) || link_unpack_hello(hello, f.payload, f.len)) {
        snprintf(p->why, sizeof p->why, "no HELLO from the target within %d s", PIL_LINK_BOOT_TIMEOUT_MS / 1000);
        return -1;
    }
    if (hello->protocol_version != LINK_PROTOCOL_VERSION) {
        snprintf(p->why, sizeof p->why, "the image speaks link protocol %u, this host %u: rebuild it",
                 hello->protocol_version, LINK_PROTOCOL_VERSION);
        return -1;
    }
    return 0;
}
