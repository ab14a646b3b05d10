/* error.c: fatal error reporting (see error.h). */
#include "error.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "parallel.h"

_Noreturn void sc_fatal_at(const char *file, int line, const char *func, int code,
                           const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "shearcell: error (rank %d, %s:%d %s): ", par_rank(), file, line, func);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    fflush(stderr);
    if (par_size() > 1) par_abort(code);
    par_finalize();
    exit(code);
}

void sc_alloc_init(void)
{
#ifdef __GLIBC__
    mallopt(M_MMAP_THRESHOLD, 256 * 1024); /* a fixed threshold: no dynamic raise */
#endif
}

void *sc_malloc(size_t bytes)
{
    void *p = malloc(bytes ? bytes : 1);
    if (!p) SC_FATAL(EXIT_RUNTIME, "out of memory allocating %zu bytes", bytes);
    return p;
}

void *sc_calloc(size_t count, size_t size)
{
    void *p = calloc(count ? count : 1, size ? size : 1);
    if (!p) SC_FATAL(EXIT_RUNTIME, "out of memory allocating %zu x %zu bytes", count, size);
    return p;
}

void *sc_realloc(void *p, size_t bytes)
{
    void *q = realloc(p, bytes ? bytes : 1);
    if (!q) SC_FATAL(EXIT_RUNTIME, "out of memory reallocating %zu bytes", bytes);
    return q;
}
