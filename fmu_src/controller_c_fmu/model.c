/*
 * model.c: the native BaseController (controller/README.md): the model
 * callbacks of fmu_src/fmi/model.h on the C controller core satctl.h. It
 * calls no FMI function.
 *
 * The values live in ModelData by value reference; the parameters become a
 * satctl_settings (settings_from_values, generated) and, when they have
 * changed, the constant model (satctl_init, its message forwarded) and a
 * fresh sensor. The plan (satctl_plan: both arms' joint angles at every
 * control period) is in the workspace, made for the settings it keeps a copy
 * of: an FMU state with other parameters gets a new plan at its next use.
 *
 * As the pythonfmu FMUs (fmu_src/controller_fmu/runtime.py):
 *   - the measurement (sensor.*) starts afresh from its seed when
 *     initialisation begins and ends;
 *   - during initialisation the outputs are those of the first step, from the
 *     inputs as they are, without advancing the sensor;
 *   - doStep(t, h) computes the outputs for [t, t + h] from the inputs at t
 *     (one control period of the sensor) and holds them until the next step;
 *   - with arm.tracking = 1, a step whose joints cannot be solved for the
 *     measured base pose lets those arms follow the plan, with one warning
 *     per run in the log.
 * Non-finite inputs never reach the controller: the generic layer refuses
 * them, naming the variable.
 */
#include <string.h>

#include "model.h"
#include "model_values.h"   /* modelGet/SetFloat64, modelGet/SetInt32 */

#define D (&comp->s.data)
#define W (&comp->work)

/* room for satctl's messages */
#define MSG_LEN 1024

/* ------------------------------------------------------------------ */
/* values                                                              */
/* ------------------------------------------------------------------ */

void modelSetStartValues(ModelInstance *comp) {
    model_values_start(comp);
    D->tracking_warned = false;
}

/* ------------------------------------------------------------------ */
/* model and plan                                                      */
/* ------------------------------------------------------------------ */

/* The constant model of the current parameter values (built again only after one has changed);
 * the sensor starts afresh with it. */
static Status prepare_model(ModelInstance *comp) {
    if (D->model_ready) return OK;
    char msg[MSG_LEN];
    settings_from_values(&D->settings, D->real, D->int32);
    if (satctl_init(&D->model, &ROBOT, &D->settings, msg, sizeof msg) != 0) {
        logError(comp, "initialisation failed: %s", msg);
        return Error;
    }
    satctl_sensor_reset(&D->model, &D->sensor);
    D->tracking_warned = false;
    D->model_ready = true;
    return OK;
}

void modelReleaseWorkspace(ModelInstance *comp) {
    if (W->plan) comp->release(W->plan);
    W->plan = NULL;
    W->plan_rows = 0;
}

/* The plan of the model's settings: kept while the settings are those it was made from. */
static Status ensure_plan(ModelInstance *comp) {
    if (W->plan && memcmp(&W->plan_settings, &D->settings, sizeof(D->settings)) == 0) return OK;
    const size_t rows = satctl_plan_samples(&D->model);
    if (W->plan && W->plan_rows != rows) modelReleaseWorkspace(comp);
    if (!W->plan) {
        W->plan = (double *)comp->allocate(rows * SAT_NQ, sizeof(double));
        if (!W->plan) {
            logError(comp, "initialisation failed: out of memory for the plan (%zu samples of %d joint angles).",
                     rows, SAT_NQ);
            return Error;
        }
        W->plan_rows = rows;
    }
    char msg[MSG_LEN];
    if (satctl_plan(&D->model, &W->data, W->plan, rows, NULL, msg, sizeof msg) != 0) {
        modelReleaseWorkspace(comp);
        logError(comp, "initialisation failed: %s", msg);
        return Error;
    }
    memcpy(&W->plan_settings, &D->settings, sizeof(D->settings));
    return OK;
}

/* ------------------------------------------------------------------ */
/* steps                                                               */
/* ------------------------------------------------------------------ */

/* The outputs of one control step at t from the inputs as they are; commit = 0 leaves the sensor
 * where it was. */
static Status control_step(ModelInstance *comp, double t, int commit) {
    if (prepare_model(comp) > Warning || ensure_plan(comp) > Warning) return Error;
    satctl_outputs out;
    const int failed_arms =
        satctl_step(&D->model, &W->data, W->plan, &D->sensor, t, &D->real[VR_INPUTS], &D->real[VR_WHEEL_OK], commit,
                    &out);
    values_from_outputs(D->real, &out);
    if (failed_arms && commit && !D->tracking_warned) {
        /* the step still has outputs: those arms follow the plan; said once per run */
        logWarning(comp, "at t = %.9g s the joints of %d arm(s) could not be solved for the measured base pose "
                       "(arm.tracking = 1): they follow the plan made for the desired pose until they can be "
                       "solved again.", t, failed_arms);
        D->tracking_warned = true;
    }
    return OK;
}

void modelEnterInitialization(ModelInstance *comp, double startTime) {
    (void)startTime;
    D->model_ready = false; /* made again from the values as they are then, with a fresh sensor */
}

Status modelExitInitialization(ModelInstance *comp) {
    if (prepare_model(comp) > Warning) return Error;
    satctl_sensor_reset(&D->model, &D->sensor);
    return control_step(comp, comp->s.time, 0);
}

Status modelCalculateValues(ModelInstance *comp) {
    /* after initialisation the outputs are the held ones of the last step */
    if (comp->s.state != InitializationMode) return OK;
    return control_step(comp, comp->s.time, 0);
}

Status modelDoStep(ModelInstance *comp, double t, double h) {
    (void)h; /* the outputs hold over the whole step */
    return control_step(comp, t, 1);
}

/* ------------------------------------------------------------------ */
/* FMU state                                                           */
/* ------------------------------------------------------------------ */

Status modelCheckState(const ModelInstance *comp, ModelData *data) {
    if (!data->model_ready) return OK; /* made from the values when it is needed */
    /* the model is made again from the state's values rather than trusted, the sensor checked against it */
    char msg[MSG_LEN];
    settings_from_values(&data->settings, data->real, data->int32);
    if (satctl_init(&data->model, &ROBOT, &data->settings, msg, sizeof msg) != 0) {
        logError(comp, "deserialize FMU state: its parameters are not valid: %s", msg);
        return Error;
    }
    if (satctl_sensor_active(&data->model) && satctl_sensor_check(&data->model, &data->sensor, msg, sizeof msg) != 0) {
        logError(comp, "deserialize FMU state: %s", msg);
        return Error;
    }
    return OK;
}
