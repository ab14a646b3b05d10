/* sim_lubrication.c: scheme 2 inside sim_step (the glue between the
 * simulation state and integrate_lubrication). */
#include <string.h>

#include "fixedpoint.h"
#include "lubrication.h"
#include "parallel.h"
#include "sim.h"

#define LUB_CG_MAX_ITER 2000

static void refresh_ghosts(void *ctx, disc_arrays *d) { halo_update((halo_state *)ctx, d); }

void sim_lubrication_step(simulation *s, const step_controls *ctl, const overdamped_params *op,
                          contact_result *cres, sample_accum *sample, integrate_result *ires)
{
    walls *wl = &s->wl;
    const double H = walls_height(wl);
    /* rho from St = rho gdot_0 d^2 / eta_f (d = eta_f = 1) */
    lub_params lp = {
        .dt = op->dt,
        .gdot = op->gdot,
        .y_mid = op->y_mid,
        .zeta = op->zeta,
        .zeta_r_coeff = op->zeta_r_coeff,
        .compaction_y0 = op->compaction_y0,
        .compaction_v0 = op->compaction_v0,
        .compaction_rate = op->compaction_rate,
        .rho = s->cfg.stokes / s->sched.gdot0,
        .hmin = s->cfg.lub_hmin,
        .hmax = s->cfg.lub_hmax,
        .length_x = s->length_x,
        .first_wall_gid = s->cp.first_wall_gid,
        .first_top_gid = s->cp.first_top_gid,
        .wall_vx = {-0.5 * ctl->gdot * H, 0.5 * ctl->gdot * H}, /* as sim_step sets them */
        .walls_free = ctl->walls_follow_pressure,
        .y_min = op->y_min,
        .y_max = op->y_max,
        .max_step = op->max_step,
        .tol = s->cfg.lub_tol * s->sched.gdot0, /* a velocity, in gdot_0 d (d = 1) */
        .max_iter = LUB_CG_MAX_ITER,
        .refresh = refresh_ghosts,
        .refresh_ctx = &s->halo,
    };
    if (ctl->walls_follow_pressure) {
        /* zeta_w V = F_y(contacts, all ranks) + F_y(lubrication) +/- P_ext L_x */
        int64_t f[2] = {cres->wall_force[1], cres->wall_force[3]};
        par_sum_i64(f, 2);
        const double load = s->p_ext * s->length_x; /* P_ext L_x */
        lp.wall_rhs[0] = fixed_to_double(f[0]) + load;
        lp.wall_rhs[1] = fixed_to_double(f[1]) - load;
        for (int w = 0; w < 2; w++) {
            lp.wall_zeta[w] = wl->zeta_w[w];
            lp.wall_vy[w] = wl->vy[w]; /* initial guess */
        }
    } else {
        lp.wall_vy[0] = ctl->wall_vy[0];
        lp.wall_vy[1] = ctl->wall_vy[1];
    }
    /* the solver works the lubrication lists' pairs from their half list */
    if (!s->nl_lub.entry_pair) neighbor_build_pairs(&s->nl_lub, s->d.n_owned + s->d.n_ghost);
    integrate_lubrication(&s->d, &s->nl_lub, &lp, &s->lub, sample, &s->lub_last);
    /* the walls then move with (contact + lubrication force +/- P L)/zeta_w,
     * which is the solved V up to the solver tolerance */
    for (int k = 0; k < 4; k++) cres->wall_force[k] += s->lub_last.wall_force[k];
    *ires = s->lub_last.ires;
}
