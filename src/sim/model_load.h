/* model_load.h: the parts of machine-description loading split over files */
#ifndef BHL_SIM_MODEL_LOAD_H
#define BHL_SIM_MODEL_LOAD_H

#include "bhl/model.h"
#include "common/json.h"

/* the "mechanism" object: bodies, joints, cylinders' place in the linkage, payload
 * (model_mech.c); errors go to the reader */
void bhl_model_load_mechanism(bhl_jobj *o, bhl_model *m);
/* the "render" block: materials, context meshes' looks (model_render.c) */
void bhl_model_load_render(bhl_jobj *o, bhl_model *m);
/* the "operator" block: lever mapping (model_operator.c) */
void bhl_model_load_operator(bhl_jobj *o, bhl_model *m);
/* the "drivetrain" block: converter, powershuttle, axles, brakes (model_drive.c); after the
 * hydraulics (it checks the converter against the engine) */
void bhl_model_load_drivetrain(bhl_jobj *o, bhl_model *m);

#endif
