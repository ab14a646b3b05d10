/* scene.h: the built-in scene generator.
 *
 * Draws N flowing and the wall discs' diameters (GSL mt19937 seeded by
 * system.seed), places the flowing discs without overlap by random
 * sequential addition in a loose channel (phi = SCENE_PHI_LOOSE), and
 * leaves the compression to the imposed packing fraction to the engine
 * (sim_prepare).  Every rank generates the same scene and keeps its strip. */
#ifndef SHEARCELL_SCENE_H
#define SHEARCELL_SCENE_H

#include <stdint.h>

#include "config.h"

#define SCENE_PHI_LOOSE 0.45

typedef struct {
    int64_t n;
    double *x, *y, *diam;
    int n_wall[2];
    double *wall_diam[2];
    double y_bottom, y_top;
    double height_target; /* H at config_phi_start */
} scene;

/* Returns 0, or 1 if random addition failed to place a disc. */
int scene_generate(const sc_config *c, scene *s);
void scene_free(scene *s);
/* Draws the diameters of one wall: the discs tile length_x exactly. */
int scene_wall_diameters(void *rng, double length_x, double polydispersity, double **out);

#endif
