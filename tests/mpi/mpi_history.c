/* mpi_history: contact history survives migration across strip edges and
 * the periodic seam, and the disc count is conserved.
 *
 * Shears a small frictional packing, checks the global disc count every
 * 50 steps, then gathers every live tangential spring (gid_i, gid_j, xi)
 * on rank 0, sorted, into OUT (binary).  Run on 1, 2 and 3 ranks, the files
 * must be identical: a spring lost or reset in a migration changes them.
 * Prints "migrated_springs N seam_crossings M" (summed over ranks). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "parallel.h"
#include "sim.h"

typedef struct {
    int64_t gi, gj;
    double xi;
} spring;

static int by_pair(const void *a, const void *b)
{
    const spring *p = a, *q = b;
    if (p->gi != q->gi) return p->gi < q->gi ? -1 : 1;
    if (p->gj != q->gj) return p->gj < q->gj ? -1 : 1;
    return 0;
}

int main(int argc, char **argv)
{
    par_init(&argc, &argv);
    if (argc != 2) {
        fprintf(stderr, "usage: mpi_history OUT\n");
        return 2;
    }
    sc_config c;
    config_set_defaults(&c);
    c.n_discs = 300;
    c.length_x = 16;
    c.mode = SHEAR_STEADY;
    c.J = 0.1;
    c.mu_p = 0.4;
    simulation s;
    if (sim_create(&s, &c)) return 1;
    const int steps = 12000;
    for (int n = 0; n < steps; n++) {
        step_controls ctl = {.gdot = c.J, .walls_follow_pressure = 1, .friction = 1};
        if (sim_step(&s, &ctl)) return 1;
        if (n % 50 == 0) {
            int64_t count = s.d.n_owned;
            par_sum_i64(&count, 1);
            if (count != c.n_discs) {
                fprintf(stderr, "step %d: %lld discs owned in all, expected %lld\n", n,
                        (long long)count, (long long)c.n_discs);
                par_abort(1);
            }
        }
    }
    contact_history h;
    history_init(&h);
    neighbor_extract_history(&s.nl, &s.d, &h);
    int n_local = h.start[s.d.n_owned];
    spring *mine = malloc((size_t)(n_local ? n_local : 1) * sizeof *mine);
    int m = 0;
    for (int i = 0; i < s.d.n_owned; i++)
        for (int k = h.start[i]; k < h.start[i + 1]; k++) mine[m++] = (spring){s.d.gid[i], h.gid[k], h.xi[k]};
    int64_t seam = 0;
    for (int i = 0; i < s.d.n_owned; i++) seam += s.d.x[i] < 0 || s.d.x[i] >= c.length_x;
    int64_t counters[2] = {s.halo.n_migrated_springs, seam};
    par_sum_i64(counters, 2);
    char *all = NULL;
    size_t *sizes = NULL;
    par_gather_bytes(mine, (size_t)m * sizeof *mine, &all, &sizes);
    if (par_rank() == 0) {
        size_t total = 0;
        for (int r = 0; r < par_size(); r++) total += sizes[r];
        size_t n = total / sizeof(spring);
        qsort(all, n, sizeof(spring), by_pair);
        FILE *f = fopen(argv[1], "wb");
        if (!f || fwrite(all, sizeof(spring), n, f) != n || fclose(f)) {
            fprintf(stderr, "cannot write %s\n", argv[1]);
            par_abort(1);
        }
        printf("springs %zu migrated_springs %lld seam_crossings %lld\n", n,
               (long long)counters[0], (long long)counters[1]);
        free(all);
        free(sizes);
    }
    free(mine);
    history_free(&h);
    sim_free(&s);
    par_finalize();
    return 0;
}
