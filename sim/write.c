/* A simulation result written as a trace (torsio/trace.h): the selected channels with their names
 * and units, and the simulator's sidecar metadata (sim_version, the scenario, the drive, labels as
 * intervals, the anti-slip protection's detections and settings, truth figures, solver counts).
 * The file layout itself belongs to the trace library. */
#include "sim_internal.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>

static cJSON *num_or_null(double x)
{
    return isfinite(x) ? cJSON_CreateNumber(x) : cJSON_CreateNull();
}

static char *meta_text(const torsio_sim_result *r)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddNumberToObject(root, "sim_version", TORSIO_SIM_VERSION);
    char *s = torsio_scenario_to_json(&r->scenario);
    cJSON_AddItemToObject(root, "scenario", s ? cJSON_Parse(s) : cJSON_CreateNull());
    free(s);
    s = torsio_drive_to_json(&r->drive);
    cJSON_AddItemToObject(root, "drive", s ? cJSON_Parse(s) : cJSON_CreateNull());
    free(s);
    cJSON *labels = cJSON_AddArrayToObject(root, "labels");
    for (int k = 0; k < r->n_labels; k++) {
        const torsio_sim_label *l = &r->labels[k];
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "kind", l->kind == TORSIO_LABEL_SLIP ? "slip" : "torsion");
        cJSON_AddNumberToObject(o, "start", l->start);
        cJSON_AddNumberToObject(o, "end", l->end);
        cJSON_AddNumberToObject(o, "start_sample", (double)l->start_sample);
        cJSON_AddNumberToObject(o, "end_sample", (double)l->end_sample);
        cJSON_AddItemToArray(labels, o);
    }
    cJSON *as = cJSON_AddObjectToObject(root, "antislip");
    cJSON_AddItemToObject(as, "detect_time", num_or_null(r->antislip_detect_time));
    cJSON_AddItemToObject(as, "detect_times", cJSON_CreateDoubleArray(r->detect_time, r->n_detect));
    cJSON_AddItemToObject(as, "min_torque", num_or_null(r->antislip_min_torque));
    /* The protection's effective settings (the scenario's, else the drive's). */
    const torsio_scenario *sc = &r->scenario;
    const torsio_drive *dr = &r->drive;
    cJSON_AddBoolToObject(as, "enabled", sc->antislip);
    cJSON_AddNumberToObject(as, "w_trigger",
                            sc->as_w_trigger >= 0 ? sc->as_w_trigger : dr->as_w_trigger);
    if (sc->as_use_accel)
        cJSON_AddNumberToObject(as, "a_trigger",
                                sc->as_a_trigger >= 0 ? sc->as_a_trigger : dr->as_a_trigger);
    else
        cJSON_AddNullToObject(as, "a_trigger");
    cJSON_AddNumberToObject(as, "delay", sc->as_delay >= 0 ? sc->as_delay : dr->as_delay);
    cJSON_AddNumberToObject(as, "ramp_down",
                            sc->as_ramp_down >= 0 ? sc->as_ramp_down : dr->as_ramp_down);
    cJSON_AddNumberToObject(as, "w_release",
                            sc->as_w_release >= 0 ? sc->as_w_release : dr->as_w_release);
    cJSON_AddNumberToObject(as, "hold", sc->as_hold >= 0 ? sc->as_hold : dr->as_hold);
    cJSON_AddNumberToObject(as, "ramp_up", sc->as_ramp_up >= 0 ? sc->as_ramp_up : dr->as_ramp_up);
    const torsio_sim_truth *t = &r->truth;
    cJSON *tr = cJSON_AddObjectToObject(root, "truth");
    cJSON_AddItemToObject(tr, "peak_slip_velocity", num_or_null(t->peak_slip_velocity));
    cJSON_AddItemToObject(tr, "mode_freq_pred", num_or_null(t->mode_freq_pred));
    cJSON_AddItemToObject(tr, "mode_freq", num_or_null(t->mode_freq));
    cJSON_AddItemToObject(tr, "peak_axle_amp", num_or_null(t->peak_axle_amp));
    cJSON_AddItemToObject(tr, "peak_axle_amp_t", num_or_null(t->peak_axle_amp_t));
    cJSON_AddItemToObject(tr, "static_axle_torque", num_or_null(t->static_axle_torque));
    cJSON_AddItemToObject(tr, "iq_per_axle", num_or_null(t->iq_per_axle));
    cJSON_AddItemToObject(tr, "id_per_axle", num_or_null(t->id_per_axle));
    cJSON_AddItemToObject(tr, "iq_per_axle_pred", num_or_null(t->iq_per_axle_pred));
    cJSON_AddItemToObject(tr, "t_drop", num_or_null(t->t_drop));
    cJSON_AddItemToObject(tr, "diq_drop", num_or_null(t->diq_drop));
    cJSON_AddItemToObject(tr, "did_drop", num_or_null(t->did_drop));
    /* What the sensor model added (benchmark oracles: noise floor and the lines to expect). */
    const torsio_sim_sensors *ss = &r->sensors;
    cJSON *sn = cJSON_AddObjectToObject(root, "sensors");
    cJSON_AddNumberToObject(sn, "noise_rms", ss->noise_rms);
    cJSON_AddNumberToObject(sn, "noise_asd", ss->noise_asd);
    cJSON_AddNumberToObject(sn, "quant_rms", ss->quant_rms);
    cJSON *ls = cJSON_AddArrayToObject(sn, "lines");
    static const char *const kinds[] = {"inverter", "offset", "gain", "stationary"};
    for (int k = 0; k < ss->n_lines; k++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "kind", kinds[ss->line[k].kind]);
        cJSON_AddNumberToObject(o, "harmonic", ss->line[k].harmonic);
        cJSON_AddNumberToObject(o, "amp", ss->line[k].amp);
        if (ss->line[k].kind == TORSIO_IFLINE_GAIN)
            cJSON_AddNumberToObject(o, "amp_per_A", ss->line[k].rel);
        if (ss->line[k].kind == TORSIO_IFLINE_STATIONARY)
            cJSON_AddNumberToObject(o, "hz", ss->line[k].hz);
        cJSON_AddItemToArray(ls, o);
    }
    cJSON *st = cJSON_AddObjectToObject(root, "solver");
    cJSON_AddNumberToObject(st, "steps", (double)r->stats.steps);
    cJSON_AddNumberToObject(st, "rhs_evals", (double)r->stats.rhs_evals);
    cJSON_AddNumberToObject(st, "jac_evals", (double)r->stats.jac_evals);
    cJSON_AddNumberToObject(st, "reinits", (double)r->stats.reinits);
    cJSON_AddNumberToObject(st, "roots", (double)r->stats.roots);
    char *out = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return out;
}

static int sim_code(int trace_rc)
{
    switch (trace_rc) {
    case TORSIO_TRACE_OK: return 0;
    case TORSIO_TRACE_ERR_IO: return TORSIO_SIM_ERR_IO;
    case TORSIO_TRACE_ERR_JSON: return TORSIO_SIM_ERR_JSON;
    case TORSIO_TRACE_ERR_NOMEM: return TORSIO_SIM_ERR_NOMEM;
    case TORSIO_TRACE_ERR_FORMAT: return TORSIO_SIM_ERR_FORMAT;
    default: return TORSIO_SIM_ERR_ARG;
    }
}

int torsio_sim_write(const torsio_sim_result *r, const char *path, char *msg, size_t len)
{
    if (!r || !path) {
        sim_msg(msg, len, "NULL argument");
        return TORSIO_SIM_ERR_ARG;
    }
    torsio_trace_chan ch[TORSIO_CH_COUNT];
    const float *data[TORSIO_CH_COUNT];
    int nsel = 0;
    for (int k = 0; k < TORSIO_CH_COUNT; k++)
        if (r->data[k] && (!r->scenario.channel_mask_set || r->scenario.channel[k])) {
            ch[nsel].name = torsio_sim_channel_name(k);
            ch[nsel].unit = torsio_sim_channel_unit(k);
            ch[nsel].scale = 0.0;
            data[nsel++] = r->data[k];
        }
    if (nsel == 0) {
        sim_msg(msg, len, "no channels selected");
        return TORSIO_SIM_ERR_ARG;
    }
    char *meta = meta_text(r);
    if (!meta) {
        sim_msg(msg, len, "out of memory");
        return TORSIO_SIM_ERR_NOMEM;
    }
    int rc = torsio_trace_write(path, r->fs, r->frames, nsel, ch, data, meta, msg, len);
    free(meta);
    return sim_code(rc);
}
