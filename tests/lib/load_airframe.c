/* tests/lib/load_airframe.c - see load_airframe.h. */
#include <stdio.h>
#include <stdlib.h>
#include "host_sim/airframe_file.h"
#include "tests/lib/load_airframe.h"

airframe_t test_load_airframe(const char *path)
{
    airframe_t af;
    char err[256];
    if (airframe_load(path, &af, err, sizeof err)) {
        printf("%s\n", err);
        exit(1);
    }
    return af;
}

airframe_t test_load_shipped(const char *name)
{
    char path[160];
    snprintf(path, sizeof path, "firmware/airframes/%s.af", name);
    return test_load_airframe(path);
}
