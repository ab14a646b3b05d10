/* fuzz_config.c: libFuzzer target for the configuration parser and validator.
 *
 * Input layout: the bytes up to the first 0x01 are the INI text; every
 * further 0x01-separated piece is one --set override ("section.key=value").
 * The rank count for config_validate is 1 + (length % 8).
 *
 * Checks, besides "no crash, hang or sanitizer report":
 *  - every error line names the offending key ("section.key", as written or
 *    from the key table), a line number ("SOURCE:N:"), or says "--set";
 *  - an accepted configuration round-trips: config_to_ini, parsed again,
 *    gives no error and the same INI text.
 * Build and run: make fuzz [FUZZ_SECONDS=60]. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"

/* config.c and error.c need only these from parallel.c (no MPI here). */
int par_rank(void) { return 0; }
int par_size(void) { return 1; }
void par_finalize(void) {}
_Noreturn void par_abort(int code) { abort(); (void)code; }

#define SOURCE "fuzz.ini"
static char **g_keys;
static int g_n_keys;

/* "section.key" for every key, from the help text ("  section.key   default ..."). */
static void load_keys(void)
{
    char *help = config_help();
    for (char *line = strtok(help, "\n"); line; line = strtok(NULL, "\n")) {
        while (*line == ' ') line++;
        size_t n = strcspn(line, " ");
        g_keys = realloc(g_keys, (size_t)(g_n_keys + 1) * sizeof *g_keys);
        g_keys[g_n_keys] = strndup(line, n);
        g_n_keys++;
    }
    free(help);
}

static int names_the_problem(const char *line)
{
    if (strstr(line, "--set")) return 1;
    const char *p = strstr(line, SOURCE ":");
    if (p && p[sizeof SOURCE] >= '0' && p[sizeof SOURCE] <= '9') return 1; /* SOURCE:N: */
    for (int k = 0; k < g_n_keys; k++)
        if (strstr(line, g_keys[k])) return 1;
    return 0;
}

static void check_errors(const config_errors *e, const char *what)
{
    for (int i = 0; i < e->count; i++)
        if (!names_the_problem(e->lines[i])) {
            fprintf(stderr, "%s error names neither a key nor a line nor --set: %s\n", what, e->lines[i]);
            abort();
        }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!g_keys) load_keys();
    char *buf = malloc(size + 1);
    memcpy(buf, data, size);
    buf[size] = 0;
    char *overrides[64];
    int n_over = 0;
    char *sep = memchr(buf, 1, size);
    if (sep) {
        *sep = 0;
        for (char *p = sep + 1; n_over < 64;) {
            overrides[n_over++] = p;
            char *q = strchr(p, 1);
            if (!q) break;
            *q = 0;
            p = q + 1;
        }
    }
    sc_config c;
    config_set_defaults(&c);
    config_errors errs = {0};
    /* strlen stops at an embedded NUL, as reading a file with one would not:
     * the parser sees a C string either way */
    config_parse(&c, buf, SOURCE, overrides, n_over, &errs);
    check_errors(&errs, "parse");
    if (errs.count == 0) {
        config_validate(&c, 1 + (int)(size % 8), &errs);
        check_errors(&errs, "validate");
        /* round trip of an accepted configuration */
        char *ini = config_to_ini(&c);
        sc_config c2;
        config_set_defaults(&c2);
        config_errors e2 = {0};
        config_parse(&c2, ini, SOURCE, NULL, 0, &e2);
        if (e2.count) {
            fprintf(stderr, "round trip refused: %s\n", e2.lines[0]);
            abort();
        }
        char *ini2 = config_to_ini(&c2);
        if (strcmp(ini, ini2)) {
            fprintf(stderr, "round trip changed the configuration:\n%s\n---\n%s\n", ini, ini2);
            abort();
        }
        free(ini);
        free(ini2);
        config_errors_free(&e2);
    }
    config_errors_free(&errs);
    free(buf);
    return 0;
}
