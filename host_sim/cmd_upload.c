/* host_sim/cmd_upload.c - `anyrotor upload --port DEV[:BAUD] --airframe F`:
 * write an airframe into the board's parameter store.
 *
 * The host only carries the text: the board parses it with the one parser
 * (model/airframe.c) and stores it only if it parses; a refusal comes back
 * with the parser's line and message, printed here. Chunks are acknowledged
 * one by one (the board's receive buffer is small), then a commit with the
 * length and CRC. Whatever goes wrong before the board's answer to the
 * commit, the board keeps the airframe it had. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "host_sim/board_link.h"
#include "host_sim/cli.h"
#include "host_sim/commands.h"
#include "host_sim/serial_port.h"

static void help(void)
{
    printf("usage: anyrotor upload --port DEV[:BAUD] --airframe F\n"
           "  --port DEV[:BAUD]  the board's link serial port (default baud %d)\n"
           "  --airframe F       airframe file (at most %u bytes); the board parses and stores it\n"
           "  --cut-after N      test hook: stop after N chunks, as if the cable were pulled\n"
           "exit: 0 stored, 1 file unreadable or refused by the board (line and reason printed),\n"
           "      2 usage, 5 no device / no anyrotor answer / protocol mismatch / reset mid-exchange\n",
           SERIAL_DEFAULT_BAUD, LINK_STORE_TEXT_MAX);
}

static const char *store_err(int32_t rc)
{
    switch (rc) {
    case LINK_STORE_ERR_TEXT: return "text incomplete or corrupted";
    case LINK_STORE_ERR_ARMED: return "the board is armed or running a bench";
    case LINK_STORE_ERR_PARSE: return "the airframe does not parse";
    case LINK_STORE_ERR_SAVE: return "the parameter store failed";
    default: return "refused";
    }
}

int cmd_upload(int argc, char **argv)
{
    cli_opt_t opt[] = {{"--port", 1, NULL}, {"--airframe", 1, NULL}, {"--cut-after", 1, NULL}, {"--help", 0, NULL}};
    size_t n_opt = sizeof opt / sizeof opt[0];
    if (cli_parse("upload", argc, argv, opt, n_opt)) return BOARD_EXIT_USAGE;
    if (cli_get(opt, n_opt, "--help")) {
        help();
        return 0;
    }
    const char *port = cli_get(opt, n_opt, "--port"), *path = cli_get(opt, n_opt, "--airframe");
    if (!port || !path) {
        fprintf(stderr, "anyrotor upload: --port DEV[:BAUD] and --airframe F are required\n");
        return BOARD_EXIT_USAGE;
    }
    long cut_after = -1;
    const char *s = cli_get(opt, n_opt, "--cut-after");
    double v;
    if (s) {
        if (cli_number(s, &v) || v < 0 || v > 1000 || v != (long)v) {
            fprintf(stderr, "anyrotor upload: --cut-after wants a chunk count 0..1000\n");
            return BOARD_EXIT_USAGE;
        }
        cut_after = (long)v;
    }
    static char text[LINK_STORE_TEXT_MAX + 1];
    FILE *f = fopen(path, "rb");
    if (!f) {
        perror(path);
        return BOARD_EXIT_REFUSED;
    }
    size_t len = fread(text, 1, sizeof text, f);
    fclose(f);
    if (len > LINK_STORE_TEXT_MAX) {
        fprintf(stderr, "anyrotor upload: %s: longer than the %u bytes the board stores\n", path, LINK_STORE_TEXT_MAX);
        return BOARD_EXIT_REFUSED;
    }

    board_link_t b;
    link_status_t st;
    if (board_link_open(&b, port) || board_link_status(&b, &st)) {
        fprintf(stderr, "anyrotor upload: %s\n", b.why);
        board_link_close(&b);
        return BOARD_EXIT_LINK;
    }
    printf("board          %s, firmware %s, stored airframe: %s\n", st.board, st.fw_version,
           st.health & LINK_HEALTH_STORE ? st.af_name : "none");
    uint8_t pl[LINK_MAX_PAYLOAD];
    pil_frame_t fr;
    link_store_reply_t r;
    long chunks = 0;
    for (size_t off = 0; off < len || (len == 0 && off == 0); off += LINK_AF_CHUNK, chunks++) {
        if (cut_after >= 0 && chunks >= cut_after) {
            fprintf(stderr, "anyrotor upload: cut off after %ld chunks (%zu of %zu bytes; --cut-after): "
                    "the board keeps its airframe\n", chunks, off, len);
            board_link_close(&b);
            return BOARD_EXIT_LINK;
        }
        link_af_chunk_t c;
        c.offset = (uint16_t)off;
        c.n = (uint8_t)(len - off < LINK_AF_CHUNK ? len - off : LINK_AF_CHUNK);
        memcpy(c.bytes, text + off, c.n);
        if (board_link_request(&b, LINK_MSG_STORE_CHUNK, pl, link_pack_af_chunk(&c, pl, sizeof pl),
                               LINK_MSG_STORE_REPLY, &fr) ||
            link_unpack_store_reply(&r, fr.payload, fr.len) || r.what != LINK_STORE_CHUNK_ACK) {
            fprintf(stderr, "anyrotor upload: at byte %zu: %s\n", off, b.why[0] ? b.why : "bad chunk answer");
            board_link_close(&b);
            return BOARD_EXIT_LINK;
        }
        if (r.rc != LINK_STORE_OK || r.size != off + c.n) {
            fprintf(stderr, "anyrotor upload: the board refused the chunk at byte %zu: %s\n", off, r.msg);
            board_link_close(&b);
            return BOARD_EXIT_LINK;
        }
        if (len == 0) break;
    }
    link_store_commit_t cm = {(uint32_t)len, link_crc16(0xFFFF, (const uint8_t *)text, len)};
    b.timeout_ms = BOARD_LINK_SAVE_TIMEOUT_MS;  /* parse + flash erase and program */
    if (board_link_request(&b, LINK_MSG_STORE_COMMIT, pl, link_pack_store_commit(&cm, pl, sizeof pl),
                           LINK_MSG_STORE_REPLY, &fr) ||
        link_unpack_store_reply(&r, fr.payload, fr.len) || r.what != LINK_STORE_COMMIT_DONE) {
        fprintf(stderr, "anyrotor upload: commit: %s\n", b.why[0] ? b.why : "bad answer");
        board_link_close(&b);
        return BOARD_EXIT_LINK;
    }
    board_link_close(&b);
    if (r.rc == LINK_STORE_ERR_PARSE) {
        fprintf(stderr, "anyrotor upload: %s:%u: %s\n", path, r.line, r.msg);
        fprintf(stderr, "anyrotor upload: refused by the board; it keeps %s\n", r.name[0] ? r.name : "no airframe");
        return BOARD_EXIT_REFUSED;
    }
    if (r.rc != LINK_STORE_OK) {
        fprintf(stderr, "anyrotor upload: refused by the board: %s (%s); it keeps %s\n", store_err(r.rc), r.msg,
                r.name[0] ? r.name : "no airframe");
        return BOARD_EXIT_REFUSED;
    }
    printf("stored         %s (%u bytes, %ld chunks)\n", r.name, r.size, chunks);
    return BOARD_EXIT_OK;
}
