/*
 * model.c: the tree controller (fmu_src/core/treectl.h): the model callbacks of
 * fmu_src/fmi/model.h. It calls no FMI function.
 *
 * The values live in ModelData by value reference; the parameters become a tc_settings
 * (settings_from_values, generated) and, when they have changed, the constant model (tc_init on
 * the compiled-in robot, actuators and trajectory; its message forwarded). doStep(t, h) computes
 * the outputs from the inputs at t and holds them over [t, t + h] when t is a control sample,
 * start + k sample.period (every step when sample.period is 0), else holds those of the last
 * sample; during initialisation the outputs are those of the sample at the start time.
 */
#include <math.h>
#include <string.h>

#include "model.h"
#include "model_values.h"   /* modelGet/SetFloat64, modelGet/SetInt32 */

#define D (&comp->s.data)
#define W (&comp->work)
#define MSG_LEN 1024

void modelSetStartValues(ModelInstance *comp) { model_values_start(comp); }

/* The model of the current parameter values into data (built again only after one has changed). */
static int make_model(ModelData *data, char *msg, size_t len) {
    tc_settings settings;
    settings_from_values(&settings, data->real, data->int32);
    return tc_init(&data->model, &ROBOT_PARAMS, &ACTUATORS, &TRAJECTORY, &settings, msg, len);
}

static Status prepare_model(ModelInstance *comp) {
    if (D->model_ready) return OK;
    char msg[MSG_LEN];
    if (make_model(D, msg, sizeof msg) != 0) {
        logError(comp, "initialisation failed: %s", msg);
        return Error;
    }
    D->model_ready = true;
    return OK;
}

static Status control_step(ModelInstance *comp, double t, bool commit) {
    if (prepare_model(comp) > Warning) return Error;
    const double period = D->real[VR_PERIOD];
    if (commit && period > 0.0) {
        if (t < D->next_sample - 1e-9 * period) return OK; /* between samples: the outputs hold */
        /* the next sample after t, counted from the start (no drift from repeated additions) */
        D->next_sample = D->start_time + period * (floor((t - D->start_time) / period + 1e-9) + 1.0);
    }
    double q[ST_MAX_JOINTS], qd[ST_MAX_JOINTS];
    double ok[TC_MAX_WHEEL];
    measured_from_values(D->real, q, qd);
    wheel_ok_from_values(D->real, ok);
    tc_outputs out;
    tc_step(&D->model, &W->data, t, &D->real[VR_BASE], q, qd, ok, &out);
    values_from_outputs(D->real, &out);
    return OK;
}

void modelEnterInitialization(ModelInstance *comp, double startTime) {
    D->model_ready = false;
    D->start_time = D->next_sample = startTime;
}

Status modelExitInitialization(ModelInstance *comp) {
    if (!(D->real[VR_PERIOD] >= 0.0 && isfinite(D->real[VR_PERIOD]))) {
        logError(comp, "initialisation failed: sample.period = %.17g: must be finite and >= 0 (0: every step)",
                 D->real[VR_PERIOD]);
        return Error;
    }
    return control_step(comp, comp->s.time, false);
}

Status modelCalculateValues(ModelInstance *comp) {
    if (comp->s.state != InitializationMode) return OK; /* afterwards: the held outputs of the last step */
    return control_step(comp, comp->s.time, false);
}

Status modelDoStep(ModelInstance *comp, double t, double h) {
    (void)h;
    return control_step(comp, t, true);
}

Status modelCheckState(const ModelInstance *comp, ModelData *data) {
    if (!data->model_ready) return OK;
    char msg[MSG_LEN];   /* the model is made again from the state's values rather than trusted */
    if (make_model(data, msg, sizeof msg) != 0) {
        logError(comp, "deserialize FMU state: its parameters are not valid: %s", msg);
        return Error;
    }
    return OK;
}
