/* discs.c: growth, copying and packing of the structure-of-arrays disc
 * storage, all generated from the field list DISC_FIELDS (discs.h). */
#include "discs.h"

#include <stdlib.h>
#include <string.h>

#include "error.h"

void discs_init(disc_arrays *d) { memset(d, 0, sizeof *d); }

void discs_reserve(disc_arrays *d, int n)
{
    if (n <= d->capacity) return;
    int cap = n + n / 8 + 64; /* ghosts and migrants come and go: a little headroom */
#define GROW(name, type, what, flags) d->name = sc_realloc(d->name, (size_t)cap * sizeof *d->name);
    DISC_FIELDS(GROW)
#undef GROW
    d->capacity = cap;
}

void discs_copy(disc_arrays *d, int dst, int src)
{
#define COPY(name, type, what, flags) d->name[dst] = d->name[src];
    DISC_FIELDS(COPY)
#undef COPY
}

void discs_copy_fields(disc_arrays *d, int dst, int src, int flag)
{
#define COPY_FLAGGED(name, type, what, flags) \
    if ((flags) & flag) d->name[dst] = d->name[src];
    DISC_FIELDS(COPY_FLAGGED)
#undef COPY_FLAGGED
}

void discs_clear_entry(disc_arrays *d, int k)
{
#define CLEAR(name, type, what, flags) d->name[k] = 0;
    DISC_FIELDS(CLEAR)
#undef CLEAR
    d->wall_index[k] = -1;
}

void discs_pack(par_buffer *b, const disc_arrays *d, int i, int flag)
{
    par_buffer_reserve(b, b->size + discs_packed_bytes(flag));
#define PACK(name, type, what, flags)                                         \
    if ((flags) & flag) {                                                     \
        memcpy(b->data + b->size, &d->name[i], sizeof(type));                 \
        b->size += sizeof(type);                                              \
    }
    DISC_FIELDS(PACK)
#undef PACK
}

void discs_unpack(const char **p, disc_arrays *d, int i, int flag)
{
#define UNPACK(name, type, what, flags)                                       \
    if ((flags) & flag) {                                                     \
        memcpy(&d->name[i], *p, sizeof(type));                                \
        *p += sizeof(type);                                                   \
    }
    DISC_FIELDS(UNPACK)
#undef UNPACK
}

size_t discs_packed_bytes(int flag)
{
    size_t n = 0;
#define BYTES(name, type, what, flags) n += ((flags) & flag) ? sizeof(type) : 0;
    DISC_FIELDS(BYTES)
#undef BYTES
    return n;
}

void discs_free(disc_arrays *d)
{
#define FREE(name, type, what, flags) free(d->name);
    DISC_FIELDS(FREE)
#undef FREE
    memset(d, 0, sizeof *d);
}
