/* scene.c: random non-overlapping start for N polydisperse discs. */
#include "scene.h"

#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "geometry.h"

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
    free(s->x); free(s->y); free(s->diam);
    free(s->wall_diam[0]); free(s->wall_diam[1]);
    memset(s, 0, sizeof *s);
}

int scene_generate(const sc_config *c, scene *s)
{
    memset(s, 0, sizeof *s);
    const double L = c->length_x, p = c->polydispersity;
    const int64_t n = c->n_discs;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, (unsigned long)c->seed);
    s->n = n;
    s->diam = sc_malloc((size_t)n * sizeof(double));
    s->x = sc_malloc((size_t)n * sizeof(double));
    s->y = sc_malloc((size_t)n * sizeof(double));
    double area = 0;
    for (int64_t i = 0; i < n; i++) {
        s->diam[i] = draw_diameter(rng, p);
        area += 0.25 * M_PI * s->diam[i] * s->diam[i];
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

    /* random sequential addition on a cell grid of width >= largest diameter */
    const double cell = 1.0 + p;
    const int ncx = (int)floor(L / cell) > 0 ? (int)floor(L / cell) : 1;
    const int ncy = (int)ceil((h_loose + 2 * cell) / cell);
    const double csx = L / ncx;
    int64_t total = n + s->n_wall[0] + s->n_wall[1];
    double *px = sc_malloc((size_t)total * sizeof(double)), *py = sc_malloc((size_t)total * sizeof(double));
    double *pr = sc_malloc((size_t)total * sizeof(double));
    int64_t *next = sc_malloc((size_t)total * sizeof(int64_t));
    int64_t *head = sc_malloc((size_t)ncx * ncy * sizeof(int64_t));
    for (int k = 0; k < ncx * ncy; k++) head[k] = -1;
    int64_t placed = 0;
#define CELL_OF(xx, yy) (((int)floor(((yy) + cell) / cell)) * ncx + ((int)floor((xx) / csx) % ncx))
    for (int w = 0; w < 2; w++) {
        double x = 0, yw = w ? s->y_top : s->y_bottom;
        for (int k = 0; k < s->n_wall[w]; k++) {
            double r = 0.5 * s->wall_diam[w][k];
            px[placed] = periodic_wrap(x + r, L);
            py[placed] = yw;
            pr[placed] = r;
            x += s->wall_diam[w][k];
            int cidx = CELL_OF(px[placed], py[placed]);
            next[placed] = head[cidx];
            head[cidx] = placed++;
        }
    }
    int failed = 0;
    for (int64_t i = 0; i < n && !failed; i++) {
        double r = 0.5 * s->diam[i];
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
                    for (int64_t q = head[yy * ncx + xx]; q >= 0; q = next[q]) {
                        double dx = periodic_dx(px[q] - x, L), dy = py[q] - y;
                        double rs = pr[q] + r;
                        if (dx * dx + dy * dy < rs * rs) {
                            ok = 0;
                            break;
                        }
                    }
                }
            }
            if (!ok) continue;
            s->x[i] = x;
            s->y[i] = y;
            px[placed] = x;
            py[placed] = y;
            pr[placed] = r;
            next[placed] = head[cy * ncx + cx];
            head[cy * ncx + cx] = placed++;
            break;
        }
        if (attempt == 1000000) failed = 1;
    }
#undef CELL_OF
    free(px); free(py); free(pr); free(next); free(head);
    gsl_rng_free(rng);
    return failed;
}
