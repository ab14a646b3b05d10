/* scene.h: the built-in scene generator.
 *
 * Draws N flowing and the wall discs' diameters (GSL mt19937 seeded by
 * system.seed), places the flowing discs without overlap by random
 * sequential addition in a loose channel (phi = SCENE_PHI_LOOSE), and
 * leaves the compression to the imposed packing fraction to the engine
 * (sim_prepare).  Random sequential addition is serial (each disc's place
 * depends on all earlier ones), so rank 0 places them all; every rank draws
 * the diameters itself (the walls and the channel height follow from them)
 * and receives the positions in chunks of SCENE_CHUNK ids, keeping its
 * strip's: the other ranks never hold O(N). */
#ifndef SHEARCELL_SCENE_H
#define SHEARCELL_SCENE_H

#include <stdint.h>

#include "config.h"

#define SCENE_PHI_LOOSE 0.45
#ifndef SCENE_CHUNK /* a test build may make the chunks tiny */
#define SCENE_CHUNK 16384
#endif

typedef struct {
    int64_t n;
    int n_wall[2];
    double *wall_diam[2];
    double y_bottom, y_top;
    double height_target; /* H at config_phi_start */
    /* rank 0: the centres and radii of all n discs by id; others: one chunk */
    double *x, *y, *rad;
    int64_t next; /* first id of the next chunk */
} scene;

/* Collective.  Returns 0, or 1 (on every rank) if random addition failed
 * to place a disc. */
int scene_generate(const sc_config *c, scene *s);
/* Collective: the discs with ids [*first, *first + count) (count <=
 * SCENE_CHUNK, 0 after the last), valid until the next call. */
int64_t scene_next_chunk(scene *s, int64_t *first, const double **x, const double **y, const double **rad);
void scene_free(scene *s);
/* Draws the diameters of one wall: the discs tile length_x exactly. */
int scene_wall_diameters(void *rng, double length_x, double polydispersity, double **out);

#endif
