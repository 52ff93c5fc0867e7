/* The scene compiled into what the engine reads: its static model and the definition of a
 * generated bed. The engine never sees the scene (as MuJoCo's engine never sees the XML): a
 * key reaches the physics only through here. */
#ifndef CRATER_SIM_MODEL_H
#define CRATER_SIM_MODEL_H

#include "engine/engine.h"
#include "scene/scene.h"

/* The static model of a scene (crater_model_free frees it). */
void crater_model_from_scene(crater_model *model, const crater_scene *scene);

/* The generated bed of a scene (particles.count, .radius, .psd, .radius_min, seed). */
void crater_lattice_from_scene(crater_lattice *lattice, const crater_scene *scene);

/* A packing read from a file, as the engine takes grains. */
crater_grains crater_grains_of_packing(const crater_packing *packing);

#endif
