/* torsio trace files: writing and reading a trace, i.e. multichannel audio through libsndfile
 * (FLAC 24-bit with a per-channel scale, or WAV 32-bit float) plus a sidecar JSON that names the
 * channels, their units and scales, and carries whatever metadata the writer adds (the scenario,
 * the drive, labels, truth). The layout is documented in docs/formats.md. This library depends on
 * libsndfile and cJSON only (no SUNDIALS, no detector), so the simulator, the detect command, the
 * dataset generator and the Python reader can all share it.
 *
 * Errors: functions return 0 or a torsio_trace_err code and write a message naming the file and
 * the problem into msg (msg_len bytes; msg may be NULL). */
#ifndef TORSIO_TRACE_H
#define TORSIO_TRACE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define TORSIO_TRACE_FORMAT       "torsio-trace" /* the sidecar's "format" */
#define TORSIO_TRACE_MAX_CHANNELS 256            /* per trace, all files together */
#define TORSIO_TRACE_FLAC_MAX_CH  8              /* libsndfile's FLAC limit per stream */

typedef enum torsio_trace_err {
    TORSIO_TRACE_OK = 0,
    TORSIO_TRACE_ERR_IO = 1,    /* a file cannot be read, written or renamed (errno text) */
    TORSIO_TRACE_ERR_JSON = 2,  /* the sidecar or the metadata is not valid JSON */
    TORSIO_TRACE_ERR_ARG = 3,   /* NULL or inconsistent argument */
    TORSIO_TRACE_ERR_NOMEM = 4, /* allocation failed */
    TORSIO_TRACE_ERR_FORMAT =
        5, /* unsupported extension, or files that disagree with the sidecar */
} torsio_trace_err;

/* Kinds of labelled intervals (ground truth). */
typedef enum torsio_label_kind {
    TORSIO_LABEL_SLIP = 0,
    TORSIO_LABEL_TORSION = 1
} torsio_label_kind;

typedef struct torsio_trace_label {
    int kind;             /* enum torsio_label_kind */
    double start, end;    /* [s] */
    int64_t start_sample; /* first sample inside */
    int64_t end_sample;   /* one past the last sample inside */
} torsio_trace_label;

/* One channel to write. */
typedef struct torsio_trace_chan {
    const char *name; /* at most 31 bytes */
    const char *unit; /* at most 15 bytes, "" if none */
    double scale;     /* physical value of a stored full-scale sample; 0: chosen from the data */
} torsio_trace_chan;

/* Sidecar path for a trace path (extension replaced by .json). Returns 0, -1 if it does not fit
 * in len bytes. */
int torsio_trace_sidecar_path(const char *path, char *out, size_t len);

/* Write nch channels of frames samples each (data[c], physical units) at rate fs [Hz] to path,
 * ".flac" (24-bit, per-channel scale) or ".wav" (32-bit float), and the sidecar. FLAC holds at
 * most 8 channels per file: further channels go to "<stem>.aux1.flac", "<stem>.aux2.flac", ...
 * listed in the sidecar under "extra_files" (the main file's channels are "channels"). meta_json
 * (may be NULL) is a JSON object whose members are appended to the sidecar after the ones written
 * here ("format", "version", "sample_rate", "frames", "channels", "extra_files"). Everything is
 * written to temporary names and renamed at the end; on failure nothing is left. */
int torsio_trace_write(const char *path, double fs, int64_t frames, int nch,
                       const torsio_trace_chan *ch, const float *const *data, const char *meta_json,
                       char *msg, size_t msg_len);

/* A trace read back: every channel of the main file and extra files, in physical units. */
typedef struct torsio_trace {
    double fs;
    int64_t frames;
    int n_channels;
    char (*names)[32]; /* n_channels names */
    char (*units)[16]; /* n_channels units */
    float **data;      /* n_channels arrays of frames */
    int n_labels;
    torsio_trace_label *labels;
    double antislip_detect_time; /* NaN if none or absent */
    double level_after;          /* Level of the left wheel at the end of the schedule (NaN if
                                    unknown), for legends */
    double peak_slip_velocity;   /* from "truth", NaN if absent */
    double mode_freq;
    double peak_axle_amp;
} torsio_trace;

/* Read a trace (audio through libsndfile plus its sidecar). Returns 0 and a new trace, or a code
 * and msg. Free with torsio_trace_free (NULL is a no-op). */
int torsio_trace_read(const char *path, torsio_trace **out, char *msg, size_t msg_len);
void torsio_trace_free(torsio_trace *t);
/* The data of a channel by name, or NULL. */
const float *torsio_trace_channel(const torsio_trace *t, const char *name);

/* A message for a code; never NULL. */
const char *torsio_trace_strerror(int code);

#ifdef __cplusplus
}
#endif
#endif
