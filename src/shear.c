/* shear.c: gdot(t), gamma(t) and the sampling schedule. */
#include "shear.h"

#include <math.h>

void shear_schedule_init(shear_schedule *s, const sc_config *c)
{
    double dt_max = c->dt_over_t0 * config_t0(c);
    s->mode = c->mode;
    s->gdot0 = c->J; /* eta_f = P_ext = 1 */
    if (c->mode == SHEAR_OSCILLATORY) {
        s->gamma0 = c->gamma0;
        s->omega = s->gdot0 / s->gamma0;
        s->period = 2.0 * M_PI / s->omega;
        double t_sample = s->period / (double)c->samples_per_period;
        s->steps_per_sample = (int64_t)ceil(t_sample / dt_max);
        s->dt = t_sample / (double)s->steps_per_sample;
        double strain_per_period = 4.0 * s->gamma0;
        int64_t periods = (int64_t)ceil(c->strain / strain_per_period - 1e-9);
        if (periods < 1) periods = 1;
        s->n_pre_samples = shear_samples_to(s, c, c->pre_strain);
        s->n_samples = s->n_pre_samples + periods * c->samples_per_period;
    } else {
        s->gamma0 = 0;
        s->omega = 0;
        s->period = 0;
        double t_sample = c->sample_strain / s->gdot0;
        s->steps_per_sample = (int64_t)ceil(t_sample / dt_max);
        s->dt = t_sample / (double)s->steps_per_sample;
        s->n_pre_samples = shear_samples_to(s, c, c->pre_strain);
        int64_t meas = (int64_t)ceil(c->strain / c->sample_strain - 1e-9);
        if (meas < 2) meas = 2;
        s->n_samples = s->n_pre_samples + meas;
    }
}

int64_t shear_samples_to(const shear_schedule *s, const sc_config *c, double strain)
{
    if (s->mode != SHEAR_OSCILLATORY) return (int64_t)ceil(strain / c->sample_strain - 1e-9);
    const double t_sample = s->period / (double)c->samples_per_period;
    /* the search starts a whole period below the answer (4 gamma0 per period), so
     * that a large strain (run.pre_strain_max) costs no more than a small one */
    const double periods = floor(strain / (4.0 * s->gamma0)) - 1.0;
    int64_t k = periods > 0 ? (int64_t)periods * c->samples_per_period : 0;
    while (shear_abs_strain(s, (double)k * t_sample) < strain - 1e-12) k++;
    return k;
}

double shear_rate(const shear_schedule *s, double t)
{
    return s->mode == SHEAR_OSCILLATORY ? s->gdot0 * cos(s->omega * t) : s->gdot0;
}

double shear_strain(const shear_schedule *s, double t)
{
    return s->mode == SHEAR_OSCILLATORY ? s->gamma0 * sin(s->omega * t) : s->gdot0 * t;
}

double shear_abs_strain(const shear_schedule *s, double t)
{
    if (s->mode != SHEAR_OSCILLATORY) return s->gdot0 * t;
    /* |gamma0 sin| rises by gamma0 every quarter period */
    double quarter = s->period / 4.0;
    double q = floor(t / quarter);
    double rest = t - q * quarter;
    int iq = (int)fmod(q, 4.0);
    /* within quarter iq: even quarters rise from 0 to gamma0 in |sin|, odd fall */
    double partial = (iq % 2 == 0) ? s->gamma0 * sin(s->omega * rest)
                                   : s->gamma0 * (1.0 - cos(s->omega * rest));
    return q * s->gamma0 + partial;
}
