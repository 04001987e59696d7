/* Input sanity of a recorded traction current, for `torsio detect` and any command that reads a
 * user's recording: warnings on stderr (the command still exits 0) when the data look wrong for
 * the motor current i1q of a locomotive drive, which runs at hundreds of amperes:
 *   - the largest |sample| is below 1 A: normalised data, a missing --scale;
 *   - samples sit flat at the extreme value (runs of 4 or more identical samples at the maximum
 *     or minimum while the signal otherwise changes every sample): clipped by the ADC or the file;
 *   - samples beyond +-100 kA or subnormal: not a current, or a raw stream read at the wrong byte
 *     offset or in the wrong format (a misaligned stream turns most samples into such values);
 *   - raw float32 on stdin that starts with an audio header (RIFF, RF64, fLaC, OggS, FORM): a
 *     WAV/FLAC file piped into '-' is read as garbage; give its name instead;
 *   - a channel whose name says it is not a current (a simulator channel with another unit, such
 *     as the adhesion coefficient mu_l of an aux file, or names like speed, torque, voltage).
 * The checks stream (constant memory) and never change the data. */
#ifndef TORSIO_CLI_SANITY_H
#define TORSIO_CLI_SANITY_H

#include <stddef.h>
#include <stdint.h>

#define TORSIO_SANITY_MIN_PEAK_A 1.0 /* below: normalised / unscaled */
#define TORSIO_SANITY_MAX_A      1e5 /* above: not a traction current [A] */
#define TORSIO_SANITY_CLIP_RUN   4   /* identical samples at the extreme that count as flat */
#define TORSIO_SANITY_ZERO_DIFF                                                                    \
    0.10 /* clipping is only judged when fewer than this share of
                                           steps is zero (a quantised, slowly varying signal
                                           repeats values without being clipped) */

typedef struct torsio_sanity {
    int64_t n;                /* finite samples seen */
    int64_t n_nonfinite;      /* NaN or infinite */
    int64_t n_huge;           /* |x| > TORSIO_SANITY_MAX_A */
    int64_t n_subnormal;      /* 0 < |x| < FLT_MIN */
    int64_t n_zero_diff;      /* steps with x[i] == x[i-1] away from the extremes */
    double max_abs;           /* largest finite |x| */
    float hi, lo;             /* extreme finite values */
    int64_t runs_hi, runs_lo; /* flat runs (>= CLIP_RUN) at the current hi / lo */
    int64_t clip_hi, clip_lo; /* samples in those runs */
    float run_val;            /* value of the current run of identical samples */
    int64_t run_len;
    int have_prev;
} torsio_sanity;

void torsio_sanity_init(torsio_sanity *s);
/* Feed n samples x[0], x[stride], ... (stride >= 1, in floats). */
void torsio_sanity_feed(torsio_sanity *s, const float *x, size_t n, size_t stride);
/* Print the warnings the samples call for ("torsio <cmd>: warning: <what>: ..."), what naming
 * the input (file and channel). Returns how many were printed. */
int torsio_sanity_report(const char *cmd, const char *what, torsio_sanity *s);

/* 1 if the first bytes (n of them) are an audio file's header; name gets "WAV" etc. */
int torsio_sanity_audio_magic(const void *bytes, size_t n, const char **name);
/* Warn (returns 1) if channel name says it is not a current; 0 otherwise. */
int torsio_sanity_channel(const char *cmd, const char *file, const char *channel);

struct torsio_recording;
/* torsio_rec_read (torsio/recording.h) with the checks above on channel ch (< 0: none): on the
 * first call the channel name and, for raw input from stdin, the first bytes; at the end of the
 * data (return 0) the report. One recording at a time per process (the state is static). */
long torsio_sanity_read(const char *cmd, struct torsio_recording *r, int ch, float *buf, size_t max,
                        char *msg, size_t len);

#endif
