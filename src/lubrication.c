/* lubrication.c: scheme 2's workspace (the pair law itself is lub_resistances in
 * lubrication.h; docs/lubrication.md). */
#include "lubrication.h"

#include <stdlib.h>
#include <string.h>

void lub_workspace_free(lub_workspace *w)
{
    free(w->dx); free(w->dy); free(w->rr2); free(w->touch); free(w->inv_ai); free(w->inv_aj);
    free(w->A); free(w->B); free(w->C); free(w->ci); free(w->hr); free(w->nx); free(w->ny); free(w->h);
    free(w->x); free(w->r); free(w->z); free(w->p); free(w->q); free(w->b); free(w->m);
    free(w->pair_start); free(w->pair_j); free(w->wall_row); free(w->wall_j); free(w->wall_id); free(w->wall_block); free(w->diag); free(w->err); free(w->offdiag);
    free(w->terms); free(w->inv_rad); free(w->scratch_j); free(w->entry_lub); free(w->pair_nums);
    memset(w, 0, sizeof *w);
}
