/* diagnostics_config.h: the [diagnostics] section of the configuration
 * (keys in config.c, meaning in docs/diagnostics.md).  Every diagnostic is
 * off by default; diagnostics.all = true turns every one on. */
#ifndef SHEARCELL_DIAGNOSTICS_CONFIG_H
#define SHEARCELL_DIAGNOSTICS_CONFIG_H

#include <stdint.h>

typedef struct {
    int all;                  /* every diagnostic below */
    int structure;            /* S(k) (FFTW, gridded density), S(|k|), g(r) */
    int hexatic;              /* psi_6 and the hexatic fraction in timeseries.h5 */
    int reversibility;        /* stroboscopic MSD, return fraction, D2_min per period */
    int harmonics;            /* live first/third harmonics of sigma and P per period */
    double sk_grid;           /* S(k) grid spacing (d) */
    int64_t structure_phases; /* oscillatory: phases per period in the phase-averaged S(k) */
    int64_t structure_every;  /* steady: samples between evaluations of the averaged S(k) */
    double gr_rmax, gr_dr;    /* g(r) range and bin width (d) */
    double hexatic_cutoff;    /* psi_6 neighbours: Gabriel neighbours closer than this (d) */
    double hexatic_threshold; /* |psi_6,local| above which a disc counts as hexatic */
    double return_tolerance;  /* stroboscopic displacement below which a disc "returned" (d) */
    double d2min_cutoff;      /* D2_min neighbours: centres closer than this at the reference (d) */
} sc_diag_config;

#endif
