/*
 * model_values.h: the value callbacks of model.h for a model whose Float64 and Int32 values live in
 * ModelData's real[] and int32[] by value reference, START_FLOAT64 and START_INT32 their start
 * values, and whose constant model is built from its parameters on demand: setting a parameter
 * marks it stale (ModelData.model_ready = false) for the model file to build it again at its next
 * use. The controller FMUs' model.c include it once, after model.h; their modelSetStartValues
 * calls model_values_start.
 */
#ifndef MODEL_VALUES_H
#define MODEL_VALUES_H

#include <string.h>

/* Every value at its start value, the constant model to be built. */
static void model_values_start(ModelInstance *comp) {
    memcpy(comp->s.data.real, START_FLOAT64, sizeof(comp->s.data.real));
    memcpy(comp->s.data.int32, START_INT32, sizeof(comp->s.data.int32));
    comp->s.data.model_ready = false;
}

double modelGetFloat64(const ModelInstance *comp, ValueReference vr) { return comp->s.data.real[vr]; }

int32_t modelGetInt32(const ModelInstance *comp, ValueReference vr) { return comp->s.data.int32[vr]; }

Status modelSetFloat64(ModelInstance *comp, ValueReference vr, double value) {
    if (MODEL_VARIABLES[vr].causality == CausalityParameter) comp->s.data.model_ready = false;
    comp->s.data.real[vr] = value;
    return OK;
}

Status modelSetInt32(ModelInstance *comp, ValueReference vr, int32_t value) {
    if (MODEL_VARIABLES[vr].causality == CausalityParameter) comp->s.data.model_ready = false;
    comp->s.data.int32[vr] = value;
    return OK;
}

#endif
