/* host_sim/airframe_file.c - airframe_load (see airframe_file.h). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/airframe_file.h"

int airframe_load(const char *path, airframe_t *af, char *errbuf, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(errbuf, errlen, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    char *buf = malloc(AIRFRAME_FILE_MAX + 1);
    if (!buf) {
        fclose(f);
        snprintf(errbuf, errlen, "%s: out of memory", path);
        return -1;
    }
    size_t n = fread(buf, 1, AIRFRAME_FILE_MAX + 1, f);
    int read_err = ferror(f);
    fclose(f);
    int rc = -1;
    af_error_t e;
    if (read_err) {
        snprintf(errbuf, errlen, "%s: read error", path);
    } else if (n > AIRFRAME_FILE_MAX) {
        snprintf(errbuf, errlen, "%s: larger than %d bytes, not an airframe file", path,
                 AIRFRAME_FILE_MAX);
    } else if (airframe_parse(buf, n, af, &e) != 0) {
        if (e.line > 0) snprintf(errbuf, errlen, "%s:%d: %s", path, e.line, e.msg);
        else snprintf(errbuf, errlen, "%s: %s", path, e.msg);
    } else {
        rc = 0;
    }
    free(buf);
    return rc;
}

char *airframe_file_text(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    char *buf = malloc(AIRFRAME_FILE_MAX + 1);
    size_t n = buf ? fread(buf, 1, AIRFRAME_FILE_MAX + 1, f) : 0;
    int read_err = ferror(f);
    fclose(f);
    if (!buf || read_err || n > AIRFRAME_FILE_MAX) {
        free(buf);
        return NULL;
    }
    *len = n;
    return buf;
}
