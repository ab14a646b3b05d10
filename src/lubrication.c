/* lubrication.c: the 2D (cylinder) lubrication pair law (docs/lubrication.md). */
#include "lubrication.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int lub_pair_coeffs(double r, double ai, double aj, double hmin, double hmax, double *A,
                    double *B, double *C)
{
    double h = r - (ai + aj);
    /* MODEL.md: lubrication for 0 < h < h_max only; in contact the spring acts */
    if (!(h > 0) || !(h < hmax)) { /* contact, or beyond the cut-off (NaN too) */
        *A = *B = *C = 0.0;
        return 0;
    }
    double he = h > hmin ? h : hmin;
    double R = ai * aj / (ai + aj); /* commutative: the same bits from both sides */
    double q = R / he, sq = sqrt(q);
    *A = 3.0 * M_SQRT2 * M_PI * q * sq; /* 3 sqrt(2) pi eta_f (R/h_e)^(3/2) */
    *B = M_SQRT2 * M_PI * sq;           /* slip: sqrt(2) pi eta_f (R/h_e)^(1/2) */
    *C = 4.0 * M_SQRT2 * M_PI * R * R * sq; /* rolling: 4 sqrt(2) pi eta_f R^2 (R/h_e)^(1/2) */
    return 1;
}

void lub_workspace_free(lub_workspace *w)
{
    free(w->A); free(w->B); free(w->C); free(w->ci); free(w->hr); free(w->nx); free(w->ny); free(w->h);
    free(w->x); free(w->r); free(w->z); free(w->p); free(w->q); free(w->b); free(w->m);
    free(w->pair_start); free(w->pair_walls); free(w->pair_j); free(w->pair_wall); free(w->diag); free(w->offdiag);
    free(w->terms);
    memset(w, 0, sizeof *w);
}
