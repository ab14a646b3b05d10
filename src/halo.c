/* halo.c: migration and ghost exchange over the strips (see halo.h). */
#include "halo.h"

#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "geometry.h"

void halo_init(halo_state *h, double length_x, double halo_width)
{
    memset(h, 0, sizeof *h);
    int P = par_size(), r = par_rank();
    h->length_x = length_x;
    h->halo_width = halo_width;
    h->x_lo = length_x * r / P;
    h->x_hi = r == P - 1 ? length_x : length_x * (r + 1) / P;
    history_init(&h->scratch);
}

void halo_free(halo_state *h)
{
    free(h->send_left);
    free(h->send_right);
    par_buffer_free(&h->out_left); par_buffer_free(&h->out_right);
    par_buffer_free(&h->in_left); par_buffer_free(&h->in_right);
    history_free(&h->scratch);
    memset(h, 0, sizeof *h);
}

/* Byte-buffer packing of doubles and int64s. */
static void put_f64(par_buffer *b, double v)
{
    par_buffer_reserve(b, b->size + sizeof v);
    memcpy(b->data + b->size, &v, sizeof v);
    b->size += sizeof v;
}
static void put_i64(par_buffer *b, int64_t v)
{
    par_buffer_reserve(b, b->size + sizeof v);
    memcpy(b->data + b->size, &v, sizeof v);
    b->size += sizeof v;
}
static double get_f64(const char **p)
{
    double v;
    memcpy(&v, *p, sizeof v);
    *p += sizeof v;
    return v;
}
static int64_t get_i64(const char **p)
{
    int64_t v;
    memcpy(&v, *p, sizeof v);
    *p += sizeof v;
    return v;
}

static void pack_migrant(par_buffer *b, const disc_arrays *d, int i, const contact_history *hist)
{
    discs_pack(b, d, i, DISC_MIGRATES);
    int64_t nh = hist->start[i + 1] - hist->start[i];
    put_i64(b, nh);
    for (int k = hist->start[i]; k < hist->start[i + 1]; k++) {
        put_i64(b, hist->gid[k]);
        put_f64(b, hist->xi[k]);
    }
}

/* Appends the migrants of buffer b as owned discs (entries n.. of d and out). */
static void unpack_migrants(const par_buffer *b, disc_arrays *d, contact_history *out, int *n,
                            int *m)
{
    const char *p = b->data, *end = b->data + b->size;
    while (p < end) {
        discs_reserve(d, *n + 1);
        int i = (*n)++;
        discs_clear_entry(d, i);
        discs_unpack(&p, d, i, DISC_MIGRATES);
        int64_t nh = get_i64(&p);
        history_reserve(out, i + 1, *m + (int)nh);
        out->start[i] = *m;
        for (int64_t k = 0; k < nh; k++) {
            out->gid[*m] = get_i64(&p);
            out->xi[*m] = get_f64(&p);
            (*m)++;
        }
        out->start[i + 1] = *m;
    }
}

int halo_migrate(halo_state *h, disc_arrays *d, contact_history *hist)
{
    const int P = par_size(), me = par_rank();
    const double L = h->length_x;
    int escaped = 0;

    /* 1. migrate (with the contact history).  Positions are never wrapped in
     * place: the ownership and binning use the wrapped value, so the bits of
     * x do not depend on when rebuilds happen (restarts stay bitwise exact). */
    h->out_left.size = h->out_right.size = 0;
    contact_history *keep = &h->scratch;
    history_reserve(keep, d->n_owned, hist->start[d->n_owned]);
    int n = 0, m = 0;
    for (int i = 0; i < d->n_owned; i++) {
        int owner = strip_owner(periodic_wrap(d->x[i], L), L, P);
        if (owner != me) {
            if (owner == par_left()) pack_migrant(&h->out_left, d, i, hist);
            else if (owner == par_right()) pack_migrant(&h->out_right, d, i, hist);
            else {
                escaped++;
                owner = me; /* keep it; the caller stops the run */
            }
            if (owner != me) {
                h->n_migrated++;
                h->n_migrated_springs += hist->start[i + 1] - hist->start[i];
                continue;
            }
        }
        /* keep: compact in place (n <= i) */
        int h0 = hist->start[i], h1 = hist->start[i + 1];
        if (n != i) discs_copy(d, n, i);
        keep->start[n] = m;
        for (int k = h0; k < h1; k++) {
            keep->gid[m] = hist->gid[k];
            keep->xi[m] = hist->xi[k];
            m++;
        }
        n++;
    }
    keep->start[n] = m;
    par_exchange(&h->out_left, &h->out_right, &h->in_left, &h->in_right);
    unpack_migrants(&h->in_left, d, keep, &n, &m);
    unpack_migrants(&h->in_right, d, keep, &n, &m);
    d->n_owned = n;
    keep->n_discs = n;
    /* the kept history becomes the current one */
    contact_history tmp = *hist;
    *hist = *keep;
    *keep = tmp;
    return escaped;
}

void halo_build_ghosts(halo_state *h, disc_arrays *d)
{
    const int P = par_size(), me = par_rank();
    const double L = h->length_x;
    /* ghosts: discs within the halo width of an edge, shift applied */
    if (d->n_owned > h->cap_send) {
        h->cap_send = d->n_owned + d->n_owned / 2 + 16;
        h->send_left = sc_realloc(h->send_left, (size_t)h->cap_send * sizeof(int));
        h->send_right = sc_realloc(h->send_right, (size_t)h->cap_send * sizeof(int));
    }
    h->n_send_left = h->n_send_right = 0;
    h->out_left.size = h->out_right.size = 0;
    /* image the receiver sees: crossing the seam adds or removes L */
    const int8_t shift_left = me == 0 ? 1 : 0, shift_right = me == P - 1 ? -1 : 0;
    for (int i = 0; i < d->n_owned; i++) {
        double xw = periodic_wrap(d->x[i], L);
        if (xw - h->x_lo < h->halo_width) h->send_left[h->n_send_left++] = i;
        if (h->x_hi - xw <= h->halo_width) h->send_right[h->n_send_right++] = i;
    }
    for (int side = 0; side < 2; side++) {
        par_buffer *b = side ? &h->out_right : &h->out_left;
        const int *list = side ? h->send_right : h->send_left;
        int count = side ? h->n_send_right : h->n_send_left;
        int8_t s = side ? shift_right : shift_left;
        for (int q = 0; q < count; q++) {
            discs_pack(b, d, list[q], DISC_GHOSTED);
            put_i64(b, s);
        }
    }
    par_exchange(&h->out_left, &h->out_right, &h->in_left, &h->in_right);
    const size_t rec = discs_packed_bytes(DISC_GHOSTED) + sizeof(int64_t); /* fields, shift */
    h->n_recv_left = (int)(h->in_left.size / rec);
    h->n_recv_right = (int)(h->in_right.size / rec);
    d->n_ghost = h->n_recv_left + h->n_recv_right;
    d->n_wall = 0;
    discs_reserve(d, d->n_owned + d->n_ghost);
    int g = d->n_owned;
    for (int side = 0; side < 2; side++) {
        const par_buffer *b = side ? &h->in_right : &h->in_left;
        const char *p = b->data, *end = b->data + b->size;
        while (p < end) {
            discs_clear_entry(d, g);
            discs_unpack(&p, d, g, DISC_GHOSTED);
            d->shift[g] = (int8_t)get_i64(&p);
            g++;
        }
    }
}

/* halo_update sends the refreshed fields as doubles */
#define REFRESHED_IS_DOUBLE(name, type, what, flags) \
    _Static_assert(!((flags) & DISC_REFRESHED) || _Generic((type)0, double: 1, default: 0), \
                   #name " is DISC_REFRESHED but not a double");
DISC_FIELDS(REFRESHED_IS_DOUBLE)
#undef REFRESHED_IS_DOUBLE

void halo_update(halo_state *h, disc_arrays *d)
{
    const size_t rec = DISC_N_REFRESHED * sizeof(double);
    par_buffer_reserve(&h->out_left, (size_t)h->n_send_left * rec);
    par_buffer_reserve(&h->out_right, (size_t)h->n_send_right * rec);
    par_buffer_reserve(&h->in_left, (size_t)h->n_recv_left * rec);
    par_buffer_reserve(&h->in_right, (size_t)h->n_recv_right * rec);
    for (int side = 0; side < 2; side++) {
        par_buffer *b = side ? &h->out_right : &h->out_left;
        const int *list = side ? h->send_right : h->send_left;
        int count = side ? h->n_send_right : h->n_send_left;
        double *out = (double *)(void *)b->data;
        for (int q = 0; q < count; q++) {
            const int i = list[q];
            double *o = out + DISC_N_REFRESHED * q;
#define REFRESH_OUT(name, type, what, flags) if ((flags) & DISC_REFRESHED) *o++ = d->name[i];
            DISC_FIELDS(REFRESH_OUT)
#undef REFRESH_OUT
        }
        b->size = (size_t)count * rec;
    }
    h->in_left.size = (size_t)h->n_recv_left * rec;
    h->in_right.size = (size_t)h->n_recv_right * rec;
    par_exchange_known(&h->out_left, &h->out_right, &h->in_left, &h->in_right);
    int g = d->n_owned;
    for (int side = 0; side < 2; side++) {
        const par_buffer *b = side ? &h->in_right : &h->in_left;
        int count = side ? h->n_recv_right : h->n_recv_left;
        const double *in = (const double *)(const void *)b->data;
        for (int q = 0; q < count; q++, g++) {
            const double *v = in + DISC_N_REFRESHED * q;
#define REFRESH_IN(name, type, what, flags) if ((flags) & DISC_REFRESHED) d->name[g] = *v++;
            DISC_FIELDS(REFRESH_IN)
#undef REFRESH_IN
        }
    }
}
