/* mpi_equil_stats.c: run.equilibrate's statistics on numbers from stdin,
 * for tests/mpi/test_equilibrate_stats.sh to compare with shearcell-post's
 * steady.py (no MPI is used: the name follows the tests/mpi helpers).
 *
 *   drift N NB TOL  v_0..v_{N-1}  t_0..t_{N-1}  e_0..e_NB  -> mean block_err drift drift_err t_ratio t_crit ok
 *   pressure MEAN ERR                                    -> limit ok
 *   tolerances                                           -> the drift tolerances of H, phi, P
 *   blocks MODE SPP SAMPLE_STRAIN GAMMA0 STRAIN          -> W NB e_0..e_NB   (MODE 0 steady, 1 oscillatory)
 * one answer line per request, numbers with 17 digits. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "equilibrate.h"
#include "error.h"

static void print_double(double v) { printf(" %.17g", v); }

int main(void)
{
    char what[16];
    while (scanf("%15s", what) == 1) {
        if (!strcmp(what, "drift")) {
            long long n;
            int nb;
            double tol;
            if (scanf("%lld %d %lf", &n, &nb, &tol) != 3 || n < 1 || nb < 1) return 2;
            double *v = sc_malloc(2 * (size_t)n * sizeof *v), *t = v + n;
            int64_t *e = sc_malloc(((size_t)nb + 1) * sizeof *e);
            for (long long i = 0; i < 2 * n; i++)
                if (scanf("%lf", &v[i]) != 1) return 2;
            for (int b = 0; b <= nb; b++) {
                long long x;
                if (scanf("%lld", &x) != 1) return 2;
                e[b] = x;
            }
            equil_drift d;
            equil_drift_test(v, t, n, e, nb, EQUIL_ALPHA, tol, &d);
            printf("drift");
            const double out[6] = {d.mean, d.block_err, d.drift, d.drift_err, d.t_ratio, d.t_crit};
            for (int k = 0; k < 6; k++) print_double(out[k]);
            printf(" %d\n", d.ok);
            free(v);
            free(e);
        } else if (!strcmp(what, "tolerances")) {
            printf("tolerances");
            const double tol[EQUIL_N_Q] = {EQUIL_DRIFT_TOL_H, EQUIL_DRIFT_TOL_PHI, EQUIL_DRIFT_TOL_P};
            for (int q = 0; q < EQUIL_N_Q; q++) print_double(tol[q]);
            printf("\n");
        } else if (!strcmp(what, "pressure")) {
            double mean, err, limit;
            if (scanf("%lf %lf", &mean, &err) != 2) return 2;
            int ok = equil_pressure_ok(mean, err, 1.0, &limit);
            printf("pressure");
            print_double(limit);
            printf(" %d\n", ok);
        } else if (!strcmp(what, "blocks")) {
            int mode;
            long long spp;
            double ss, gamma0, strain;
            if (scanf("%d %lld %lf %lf %lf", &mode, &spp, &ss, &gamma0, &strain) != 5) return 2;
            sc_config c;
            config_set_defaults(&c);
            c.mode = mode ? SHEAR_OSCILLATORY : SHEAR_STEADY;
            c.samples_per_period = spp;
            c.sample_strain = ss;
            c.gamma0 = gamma0;
            c.strain = strain;
            c.equilibrate = 1;
            shear_schedule sc;
            shear_schedule_init(&sc, &c);
            equilibrator *e = equil_create(&c, &sc);
            printf("blocks %lld %d", (long long)e->window, e->nb);
            for (int b = 0; b <= e->nb; b++) printf(" %lld", (long long)e->edges[b]);
            printf("\n");
            equil_free(e);
        } else {
            fprintf(stderr, "mpi_equil_stats: unknown request '%s'\n", what);
            return 2;
        }
        fflush(stdout);
    }
    return 0;
}
