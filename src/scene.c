/* scene.c: random non-overlapping start for N polydisperse discs. */
#include "scene.h"

#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "geometry.h"
#include "parallel.h"

static double draw_diameter(gsl_rng *rng, double p)
{
    return 1.0 - p + 2.0 * p * gsl_rng_uniform(rng);
}

int scene_wall_diameters(void *rng_, double length_x, double p, double **out)
{
    gsl_rng *rng = rng_;
    int n = 0, cap = (int)(length_x / (1.0 - p)) + 4;
    double *d = sc_malloc((size_t)cap * sizeof *d), sum = 0;
    /* draw until the row is at least L_x long, then scale to L_x exactly */
    while (sum < length_x) {
        if (n == cap) d = sc_realloc(d, (size_t)(cap *= 2) * sizeof *d);
        d[n] = draw_diameter(rng, p);
        sum += d[n++];
    }
    /* drop the last disc if that brings the row closer to L_x */
    if (n > 2 && fabs(sum - d[n - 1] - length_x) < fabs(sum - length_x)) sum -= d[--n];
    for (int k = 0; k < n; k++) d[k] *= length_x / sum;
    *out = d;
    return n;
}

void scene_free(scene *s)
{
    free(s->x); free(s->y); free(s->rad);
    free(s->wall_diam[0]); free(s->wall_diam[1]);
    memset(s, 0, sizeof *s);
}

/* Rank 0: random sequential addition of the n discs (radii in rad[0..n),
 * grown here to hold the wall discs too) between the walls; fills s->x,
 * s->y and s->rad by id.  Returns 1 if a disc found no place. */
static int place_discs(scene *s, gsl_rng *rng, double *rad, double h_loose, double L, double p)
{
    const int64_t n = s->n;
    /* on a cell grid of width >= largest diameter; the wall discs are
     * entries n.. of the same arrays */
    const double cell = 1.0 + p;
    const int ncx = (int)floor(L / cell) > 0 ? (int)floor(L / cell) : 1;
    const int ncy = (int)ceil((h_loose + 2 * cell) / cell);
    const double csx = L / ncx;
    int64_t total = n + s->n_wall[0] + s->n_wall[1];
    double *px = sc_malloc((size_t)total * sizeof(double)), *py = sc_malloc((size_t)total * sizeof(double));
    double *pr = sc_realloc(rad, (size_t)total * sizeof(double));
    s->x = px; s->y = py; s->rad = pr;
    int64_t *next = sc_malloc((size_t)total * sizeof(int64_t));
    int64_t *head = sc_malloc((size_t)ncx * ncy * sizeof(int64_t));
    for (int k = 0; k < ncx * ncy; k++) head[k] = -1;
    int64_t q = n;
#define CELL_OF(xx, yy) (((int)floor(((yy) + cell) / cell)) * ncx + ((int)floor((xx) / csx) % ncx))
    for (int w = 0; w < 2; w++) {
        double x = 0, yw = w ? s->y_top : s->y_bottom;
        for (int k = 0; k < s->n_wall[w]; k++, q++) {
            double r = 0.5 * s->wall_diam[w][k];
            px[q] = periodic_wrap(x + r, L);
            py[q] = yw;
            pr[q] = r;
            x += s->wall_diam[w][k];
            int cidx = CELL_OF(px[q], py[q]);
            next[q] = head[cidx];
            head[cidx] = q;
        }
    }
#undef CELL_OF
    int failed = 0;
    for (int64_t i = 0; i < n && !failed; i++) {
        double r = pr[i];
        long attempt;
        for (attempt = 0; attempt < 1000000; attempt++) {
            double x = L * gsl_rng_uniform(rng);
            double y = s->y_bottom + r + (h_loose - 2 * r) * gsl_rng_uniform(rng);
            int cx = (int)floor(x / csx) % ncx, cy = (int)floor((y + cell) / cell), ok = 1;
            for (int oy = -1; oy <= 1 && ok; oy++) {
                int yy = cy + oy;
                if (yy < 0 || yy >= ncy) continue;
                for (int ox = -1; ox <= 1 && ok; ox++) {
                    int xx = ((cx + ox) % ncx + ncx) % ncx;
                    for (int64_t o = head[yy * ncx + xx]; o >= 0; o = next[o]) {
                        double dx = periodic_dx(px[o] - x, L), dy = py[o] - y;
                        double rs = pr[o] + r;
                        if (dx * dx + dy * dy < rs * rs) {
                            ok = 0;
                            break;
                        }
                    }
                }
            }
            if (!ok) continue;
            px[i] = x;
            py[i] = y;
            next[i] = head[cy * ncx + cx];
            head[cy * ncx + cx] = i;
            break;
        }
        if (attempt == 1000000) failed = 1;
    }
    free(next); free(head);
    return failed;
}

int scene_generate(const sc_config *c, scene *s)
{
    memset(s, 0, sizeof *s);
    const double L = c->length_x, p = c->polydispersity;
    const int64_t n = c->n_discs;
    const int root = par_rank() == 0;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, (unsigned long)c->seed);
    s->n = n;
    /* every rank draws the diameters (the walls come next in the stream);
     * only rank 0 keeps them, as radii */
    double *rad = root ? sc_malloc((size_t)n * sizeof *rad) : NULL;
    double area = 0;
    for (int64_t i = 0; i < n; i++) {
        double d = draw_diameter(rng, p);
        area += 0.25 * M_PI * d * d;
        if (root) rad[i] = 0.5 * d;
    }
    double wall_area = 0;
    for (int w = 0; w < 2; w++) {
        s->n_wall[w] = scene_wall_diameters(rng, L, p, &s->wall_diam[w]);
        for (int k = 0; k < s->n_wall[w]; k++)
            wall_area += 0.125 * M_PI * s->wall_diam[w][k] * s->wall_diam[w][k];
    }
    /* phi = disc area / (L H - the wall discs' inner halves) */
    double h_loose = (area / SCENE_PHI_LOOSE + wall_area) / L;
    s->height_target = (area / config_phi_start(c) + wall_area) / L;
    s->y_bottom = 0.0;
    s->y_top = h_loose;
    const int failed = par_agree_status(root ? place_discs(s, rng, rad, h_loose, L, p) : 0);
    gsl_rng_free(rng);
    return failed;
}

int64_t scene_next_chunk(scene *s, int64_t *first, const double **x, const double **y, const double **rad)
{
    const int64_t m = s->n - s->next < SCENE_CHUNK ? s->n - s->next : SCENE_CHUNK;
    if (m <= 0) return 0;
    double *c[3];
    if (par_rank() == 0) {
        c[0] = s->x + s->next; c[1] = s->y + s->next; c[2] = s->rad + s->next;
    } else {
        if (!s->x) {
            s->x = sc_malloc(SCENE_CHUNK * sizeof(double));
            s->y = sc_malloc(SCENE_CHUNK * sizeof(double));
            s->rad = sc_malloc(SCENE_CHUNK * sizeof(double));
        }
        c[0] = s->x; c[1] = s->y; c[2] = s->rad;
    }
    for (int k = 0; k < 3; k++) par_bcast_bytes(c[k], (size_t)m * sizeof(double));
    *first = s->next;
    s->next += m;
    *x = c[0]; *y = c[1]; *rad = c[2];
    return m;
}
