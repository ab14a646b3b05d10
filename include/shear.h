/* shear.h: the imposed flow and the run's schedule (MODEL.md "Imposed flow").
 *
 * The time step is shortened from its upper bound dt_over_t0 * t_0 so that
 * samples fall exactly on steps: 60 (configurable) per period in
 * oscillatory shear, one per sample_strain in steady shear. */
#ifndef SHEARCELL_SHEAR_H
#define SHEARCELL_SHEAR_H

#include <stdint.h>

#include "config.h"

typedef struct {
    shear_mode mode;
    double gdot0;          /* steady gdot, or gdot_0 = gamma_0 omega */
    double gamma0, omega, period;
    double dt;
    int64_t steps_per_sample;
    int64_t n_pre_samples; /* samples before measurement starts */
    int64_t n_samples;     /* samples in all (pre-shear and measured) */
} shear_schedule;

void shear_schedule_init(shear_schedule *s, const sc_config *c);
/* The fewest samples whose absolute strain reaches `strain` (the pre-shear
 * of run.pre_strain; needs s's period or c's sample_strain set). */
int64_t shear_samples_to(const shear_schedule *s, const sc_config *c, double strain);
double shear_rate(const shear_schedule *s, double t);
double shear_strain(const shear_schedule *s, double t);
/* Integral of |gdot| from 0 to t. */
double shear_abs_strain(const shear_schedule *s, double t);

#endif
