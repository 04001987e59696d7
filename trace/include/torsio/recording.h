/* Streaming readers of recorded currents (library torsio_trace), for `torsio detect` and others:
 * any libsndfile format (WAV, FLAC, ...) with the optional torsio sidecar JSON next to it, CSV
 * (RFC 4180, libcsv) with a header line and an optional time column, and raw little-endian
 * float32 interleaved frames (stdin "-", or *.f32 / *.raw). Every reader delivers blocks of
 * interleaved frames in physical units and never holds more than one block of the file in memory
 * (CSV: the first 1000 rows, to infer the rate), so recordings of many hours stream through.
 * docs/formats.md gives every rule.
 *
 * Channels: names come from the CSV header (the time column is not a channel) or, for audio
 * files, from the sidecar ("out.flac" -> "out.flac.json", schema {"format":"torsio-trace",
 * "sample_rate":Hz, "channels":[{"name":..,"unit":..,"scale":S},..], "labels":[..]}) or the
 * description torsio embeds in its audio files; a sidecar's "extra_files" (a torsio trace of
 * more than 8 FLAC channels: "out.aux1.flac", ...) are read along with the main file, their
 * channels after its own; a physical value is libsndfile's normalised
 * sample times the channel's scale, or times the scale option without a sidecar; a CSV cell or a
 * raw float32 sample is multiplied by the scale option. */
#ifndef TORSIO_RECORDING_H
#define TORSIO_RECORDING_H

#include <stddef.h>
#include <stdint.h>

#define TORSIO_REC_MAX_CHANNELS 1024 /* more is taken for a damaged or foreign file */
#define TORSIO_REC_MAX_RATE     1e9  /* [Hz] a CSV time column implying more is not in seconds */

typedef struct torsio_recording torsio_recording;

typedef struct torsio_rec_opts {
    double rate;      /* [Hz] sample rate given by the user; 0: from the file */
    double scale;     /* [A per unit] for CSV, raw and audio files without a sidecar; 0: 1 */
    int raw_channels; /* interleaved channels of raw float32 input; 0: 1 */
    int no_sidecar;   /* 1: ignore a sidecar next to an audio file */
} torsio_rec_opts;

/* A labelled interval of the sidecar (ground truth of a simulated trace). */
typedef struct torsio_rec_label {
    char kind[32]; /* "slip", "torsion", ... as the sidecar names it */
    double t0, t1; /* [s] */
} torsio_rec_label;

/* Open path ("-": raw float32 from stdin). On failure returns NULL and writes a message that
 * names the file and the problem into msg (len bytes). A rate in opts overrides the file's. */
torsio_recording *torsio_rec_open(const char *path, const torsio_rec_opts *opts, char *msg,
                                  size_t len);

/* Frees; NULL is a no-op. */
void torsio_rec_close(torsio_recording *r);

int torsio_rec_nchan(const torsio_recording *r);
const char *torsio_rec_chan_name(const torsio_recording *r, int k); /* "" if unnamed */
double torsio_rec_rate(const torsio_recording *r);                  /* [Hz], 0 if unknown */
int64_t torsio_rec_frames(const torsio_recording *r);               /* -1 if not known ahead */
const char *torsio_rec_format(const torsio_recording *r);           /* "WAV", "CSV", ... */
double torsio_rec_t0(const torsio_recording *r); /* [s] time of frame 0 (CSV time column), else 0 */
/* [Hz] The rate the file itself states: an audio file's header (its sidecar agrees, or the
 * open failed); 0 for a CSV (its time column must agree with --rate, or the open fails) and raw
 * float32. Differs from torsio_rec_rate when torsio_rec_opts.rate overrode the header. */
double torsio_rec_stated_rate(const torsio_recording *r);
int torsio_rec_has_sidecar(const torsio_recording *r);
/* Frames read as NaN because a CSV's time column skipped them (dropped rows: the time stamp a
 * whole number of sample steps after the row before), so far; *gaps (may be NULL) the runs. */
uint64_t torsio_rec_dropped(const torsio_recording *r, uint64_t *gaps);
/* Whether frame (0 = the first) was such a dropped row; known for the last 64 runs only. */
int torsio_rec_is_dropped(const torsio_recording *r, int64_t frame);
/* The sidecar's "drive" object (the drive that made the trace) as JSON text, or NULL. */
const char *torsio_rec_drive_json(const torsio_recording *r);
size_t torsio_rec_nlabels(const torsio_recording *r);
const torsio_rec_label *torsio_rec_labels(const torsio_recording *r);

/* The first data cell of channel k when it is a CSV column of text (a status flag, a date: its
 * cells read as NaN), NULL for a column of numbers. torsio_rec_find refuses such a channel. */
const char *torsio_rec_chan_text(const torsio_recording *r, int k);
/* A channel by 0-based index (decimal digits) or by name. Returns the index, or -1 with a
 * message naming what is wrong (and the channels there are; a text column). */
int torsio_rec_find(const torsio_recording *r, const char *spec, char *msg, size_t len);

/* Read up to max frames into buf (max * nchan floats, interleaved, physical units). Returns the
 * number of frames (0 at the end of the data) or -1 with a message (a ragged or non-numeric CSV
 * row, a non-uniform time column, a truncated file). Samples may be NaN or infinite; the caller
 * checks the channels it uses. */
long torsio_rec_read(torsio_recording *r, float *buf, size_t max, char *msg, size_t len);

#endif
