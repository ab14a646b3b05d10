/* error.h: fatal errors that name where they happened.
 *
 * SC_FATAL is for faults one rank sees alone (it aborts every rank);
 * checks that stay on in optimised builds use SC_CHECK, never assert. */
#ifndef SHEARCELL_ERROR_H
#define SHEARCELL_ERROR_H

#include <stddef.h>

/* Exit codes, documented in README.md. */
enum {
    EXIT_OK = 0,
    EXIT_RUNTIME = 1,    /* I/O failure, internal error */
    EXIT_USAGE = 2,      /* bad configuration or command line */
    EXIT_NUMERICAL = 3,  /* NaN, runaway overlap, disc escaping: dump written */
    EXIT_CHECKPOINTED = 75 /* stopped on a signal after checkpointing: restart me */
};

_Noreturn void sc_fatal_at(const char *file, int line, const char *func,
                           int code, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));

#define SC_FATAL(code, ...) sc_fatal_at(__FILE__, __LINE__, __func__, (code), __VA_ARGS__)
#define SC_CHECK(cond, ...)                                                   \
    do {                                                                      \
        if (!(cond)) sc_fatal_at(__FILE__, __LINE__, __func__, EXIT_RUNTIME, __VA_ARGS__); \
    } while (0)

/* Large blocks (>= 256 kB) always from their own mappings, which free()
 * returns to the system.  glibc otherwise raises its mmap threshold after
 * the first such free, and later lists and histories come from the heap,
 * where freed ones stay resident (measured: peak resident set at N = 10^6 on
 * 2 ranks 306 -> 282 B/disc; docs/performance.md).  Call first in main. */
void sc_alloc_init(void);

/* malloc/realloc that abort with a message instead of returning NULL. */
void *sc_malloc(size_t bytes);
void *sc_calloc(size_t count, size_t size);
void *sc_realloc(void *p, size_t bytes);

#endif
