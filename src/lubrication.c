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
    lub_resistances(h > hmin ? h : hmin, 0.5 * (1.0 / ai + 1.0 / aj), A, B, C);
    return 1;
}

void lub_workspace_free(lub_workspace *w)
{
    free(w->A); free(w->B); free(w->C); free(w->ci); free(w->hr); free(w->nx); free(w->ny); free(w->h);
    free(w->x); free(w->r); free(w->z); free(w->p); free(w->q); free(w->b); free(w->m);
    free(w->pair_start); free(w->pair_walls); free(w->pair_j); free(w->pair_wall); free(w->diag); free(w->offdiag);
    free(w->terms); free(w->inv_rad); free(w->scratch_j); free(w->entry_lub); free(w->pair_nums);
    memset(w, 0, sizeof *w);
}
