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

#define TORSIO_TRACE_VERSION_MAJOR 1              /* of this API */
#define TORSIO_TRACE_FORMAT        "torsio-trace" /* the sidecar's "format" */
#define TORSIO_TRACE_MAX_CHANNELS  256            /* per trace, all files together */
#define TORSIO_TRACE_FLAC_MAX_CH   8              /* libsndfile's FLAC limit per stream */
#define TORSIO_TRACE_MAX_RATE      1000000        /* [Hz] highest sample rate written */
#define TORSIO_TRACE_MAX_SCALE     1e30 /* largest channel scale; beyond, a float overflows */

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

/* The sidecar of the audio file at path is "<path>.json" ("run.flac" -> "run.flac.json"), so a
 * WAV and a FLAC of the same stem have one each. Writes it into out; 0, or -1 if it does not fit
 * in len bytes. */
int torsio_trace_sidecar_path(const char *path, char *out, size_t len);

/* The sidecar a reader uses for path: "<path>.json" if it exists, else the name torsio 0.1.0
 * wrote ("run.flac" -> "run.json") if that exists. Returns 0 (found), 1 (none: out holds the
 * current name) or -1 (does not fit). */
int torsio_trace_find_sidecar(const char *path, char *out, size_t len);

/* ---- streaming writer ---------------------------------------------------------------------

   Write a trace of any length block by block without holding it in memory:

       torsio_trace_chan ch[2] = {{"i1q", "A", 2048.0}, {"w_l", "rad/s", 256.0}};
       int err;
       torsio_trace_writer *w = torsio_trace_writer_open("run.flac", 5000, 2, ch, &err, msg, n);
       while (more)
           if (torsio_trace_writer_write(w, frames, nframes, msg, n) != 0) { abort; }
       rc = torsio_trace_writer_commit(w, "{\"labels\":[...]}", msg, n);   // frees w

   Files: path (".flac": 24-bit; ".wav": 32-bit float, extensible header), for FLAC with more
   than 8 channels "<stem>.aux1.flac", "<stem>.aux2.flac", ... (8 channels each, in order), and
   the sidecar torsio_trace_sidecar_path(path). Each audio file also carries its channels' names,
   units and scales (a JSON text in the WAV INFO comment or the FLAC Vorbis COMMENT) and
   "torsio VERSION (COMMIT)" as its software string.

   Scales. A FLAC sample is a 24-bit fraction of full scale, so each channel's scale (physical
   value of full scale) must be fixed before the first sample. A one-pass writer cannot look at
   the data first, so the caller declares it from the channel's physical range (a rated current,
   a speed limit, a torque limit) with headroom; resolution is scale / 2^23 (for 2048 A: 0.24 mA).
   A value beyond +-scale is stored as +-full scale and a NaN as 0; both are counted per channel
   (torsio_trace_writer_clipped, and "clipped" in the sidecar), never silent. The one-shot
   torsio_trace_write, which has all data, picks each scale from the peak instead. WAV float
   stores physical values as they are (the sidecar's scale is 1).

   Failure safety: all files are written under "<file>.tmp<PID>" and put in place only by
   commit, after every one of them is complete, sidecar last; if putting one in place fails, the
   files already renamed are restored from hard links of the previous version, so the earlier
   trace stays whole, and the message has the errno text. After a successful commit, files the
   previous sidecar listed that the new trace does not have (aux files of a trace with more
   channels) are removed. Temporaries are removed on SIGTERM, SIGINT, SIGHUP and SIGXFSZ (the
   signal is then re-raised with its previous disposition; signals the program ignores or
   handles itself are left alone), and temporaries of the same outputs left by a process that no
   longer runs are removed by the next open. One writer is used by one thread at a time; writers
   of different traces may run in parallel threads. */
typedef struct torsio_trace_writer torsio_trace_writer;

/* FLAC compression level (0..8) of the main audio file of the traces this process opens from now
 * on (default 5, libFLAC's; aux files are always written at 0). Level 0 costs ~4 % more bytes in
 * the main file of a simulator trace for less encoding time (a bulk writer's choice, e.g.
 * datasets). The samples are the same at every level. Returns the previous level, or -1 (level
 * out of range: nothing changed). Safe to call from any thread. */
int torsio_trace_set_flac_level(int level);

/* Open a writer for nch channels (1..TORSIO_TRACE_MAX_CHANNELS, names unique, 1..31 bytes; units
 * up to 15 bytes; for FLAC scale in (0, TORSIO_TRACE_MAX_SCALE], ignored for WAV) at fs Hz (a
 * whole number in 1..TORSIO_TRACE_MAX_RATE). The descriptions are copied. Returns the writer, or
 * NULL with *err (may be NULL) and msg. Nothing is replaced before commit. */
torsio_trace_writer *torsio_trace_writer_open(const char *path, double fs, int nch,
                                              const torsio_trace_chan *ch, int *err, char *msg,
                                              size_t msg_len);

/* Append n frames: frames holds n * nch floats, interleaved (frame 0's channels, then frame
 * 1's, ...), physical units. Any n >= 0. After a failure every later write and the commit fail;
 * call abort or commit (which then only cleans up). */
int torsio_trace_writer_write(torsio_trace_writer *w, const float *frames, int64_t n, char *msg,
                              size_t msg_len);

/* The same with the frames as one array per channel: ch[j][k] is channel j at frame k (ch[j] for
 * every channel of the writer). The files are the same as from torsio_trace_writer_write. */
int torsio_trace_writer_write_planar(torsio_trace_writer *w, const float *const *ch, int64_t n,
                                     char *msg, size_t msg_len);

/* Samples of channel (0-based) stored clipped or as 0 for NaN so far (FLAC), 0 for WAV, -1 for a
 * bad argument. */
int64_t torsio_trace_writer_clipped(const torsio_trace_writer *w, int channel);

/* Finish: close the audio files, write the sidecar (meta_json, may be NULL, is a JSON object whose
 * members follow the ones written here: "format", "version", "commit", "sample_rate", "frames",
 * "channels", "extra_files"; members of those names are ignored), and put everything in place.
 * Frees w whatever the outcome. Returns 0, or a code with msg (the previous trace, if any, is
 * then intact and no temporary is left). At least one frame must have been written. */
int torsio_trace_writer_commit(torsio_trace_writer *w, const char *meta_json, char *msg,
                               size_t msg_len);

/* Give up: remove the temporaries and free w; nothing existing is touched. NULL is a no-op. */
void torsio_trace_writer_abort(torsio_trace_writer *w);

/* Write a whole trace at once: nch channels of frames samples each (data[c], physical units);
 * a channel scale of 0 is chosen from the data (the power of two above its peak, so the peak is
 * stored without clipping). Otherwise as the streaming writer. */
int torsio_trace_write(const char *path, double fs, int64_t frames, int nch,
                       const torsio_trace_chan *ch, const float *const *data, const char *meta_json,
                       char *msg, size_t msg_len);

/* The scale torsio_trace_write picks for n samples x: the power of two above the largest finite
 * |x| (1 if there is none). */
double torsio_trace_auto_scale(const float *x, int64_t n);
/* The same from the peak: the power of two above peak (1 if peak is not > 0), for a writer that
 * has tracked the largest finite |x| itself. */
double torsio_trace_scale_of_peak(double peak);

/* Remove temporaries ("<file>.tmp<PID>", "<file>.old<PID>") of the trace at path (its audio
 * files, aux files and sidecar) whose process no longer runs. Returns how many were removed. The
 * writer calls it on open. */
int torsio_trace_clean_stale(const char *path);

/* ---- outputs against inputs ---------------------------------------------------------------- */

/* Check, before any work, that writing a trace at path can succeed and destroys no input: the
 * extension is .flac or .wav, path is not a directory, its folder exists and is writable, and
 * none of the files the write would create, replace or remove (path, its sidecar, aux files, the
 * files its previous sidecar lists) is one of the n_inputs existing files in inputs (compared by
 * device and inode, so other spellings and links are caught). NULL entries in inputs are skipped.
 * Returns 0, or a code with a message naming the output and the input. */
int torsio_trace_check_output(const char *path, const char *const *inputs, int n_inputs, char *msg,
                              size_t msg_len);

/* 1 if a and b both exist and are the same file (device and inode), else 0. For commands whose
 * outputs are not traces (CSV, figures) to refuse an output that is one of their inputs. */
int torsio_path_same_file(const char *a, const char *b);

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
