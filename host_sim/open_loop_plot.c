#include <errno.h>
#include "host_sim/open_loop_plot.h"
int open_loop_plot(const flight_log_t *log, int n_rotors, const char *title, const char *path)
{
    (void)log; (void)n_rotors; (void)title; (void)path;
    errno = ENOSYS; /* TEMPORARY until host_sim/svg_plot lands */
    return -1;
}
