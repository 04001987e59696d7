/* Events of the detector: a flag raised (RAISED report, start set, end -1) and cleared (CLEARED,
 * same id), the tracker values at the largest amplitude seen while raised (a torsion
 * oscillation's amplitude and frequency: fill_event). Where a value is
 * unknown it is NaN (detect.h), never a placeholder; overflow of the caller's array is counted. */
#include "det_internal.h"

static void emit(torsio_detector *det, outbuf *o, const torsio_event *e)
{
    if (o->n < o->cap)
        o->ev[o->n++] = *e;
    else
        det->overflow++;
}

/* 1 when the fall numbered fall (det_fall_snap) is known to be the loop open now: the cue
 * recognised it (RUN_OPEN), or it is still under way, fallen (RUN_FALLEN), and both its deepest
 * and |i1q|'s climb back from it within the protection's hold exceed a closed loop's sag
 * (loop_sag_A, det_plan.c closed_loop_sag) (round 21). A closed loop holds i1q within that sag
 * of its reference in a slip; the protection's reference falls and holds, so a climb back by
 * more than the sag while it holds is the open loop's (at the voltage limit the machine's
 * voltage balance, not the reference, sets i1q: ctl21 tune runaways climbed 43-97 A), and a
 * fall to within the sag of zero is the reference cut to no torque, which needs no voltage.
 * The cue itself waits SLIP_RUN_RET x the protection's return time (1-3 s) and takes a climb of
 * SLIP_RUN_REB = 20 A before it calls the fall slip evidence, so that a slow protection cycle is
 * never a slip; a torsion flag that cleared before then (ctl21 tune: 6 of 23 raised torsion
 * labels, runaways with i1q 250-670 A under its reference) reported the open loop's amplitude
 * through the closed loop's gain, 3-12 x the axle torque (000098: 239 kN m for an 11 kN m
 * label). The closed loop's protection cycles climb back 24-68 A within the hold too (ctl13-16
 * tune, the lagged speed's feed-forward error), which is why the report's bound is the sag, not
 * the cue's 20 A (with 20 A, on 16 of the 22 tune sets: 49 closed-loop labels' estimates
 * through the open loop's gain, 30 of them worse). */
static int fall_open(const torsio_detector *det, uint32_t fall)
{
    if (fall == 0u)
        return 0;
    if (fall == det->ev_open_seq)
        return 1;
    return fall == det->ev_fall_seq && det->run_st == RUN_FALLEN &&
           det->run_reb > det->loop_sag_A && det->run_bot > det->loop_sag_A;
}

/* 1 when a snapshot's gain ipa (det_ipa_snap) and fall (det_fall_snap) show the loop open when
 * it was taken: the cue held RUN_OPEN then, or the fall under way then is known since as the
 * loop open (fall_open) */
static int snap_open(const torsio_detector *det, double ipa, uint32_t fall)
{
    return isnan(ipa) || fall_open(det, fall);
}

/* The raising blocks are the event's first evidence (est20). The event's frequency is taken in
 * the window of candidate weight that holds the most of the oscillation's evidence (det_decide.c
 * event_freq_in), but that window is summed over the raised blocks only: the hold's, which must
 * ask whether the oscillation that raised the flag goes on, cannot hold the raise's own blocks
 * without moving its decisions. A flag raised as the oscillation ends (late, or on a short one)
 * then holds only what follows it: noise peaks, a weaker tone elsewhere in the band, and the
 * report was that (ctl20 tune 000046 8.82 s: raised on 60.1-61.9 Hz candidates, the mode 60.9,
 * and after the raise only a 69.6 Hz peak, reported with the hold's estimates 9.2 Hz off). So
 * for the report the raising blocks' weight (those without a transient of their own:
 * det_decide.c) counts in their own window: where it and the raised
 * blocks' weight there outweigh the raised blocks' best window, the event is the raise's tone
 * and its frequency the raising candidates' amplitude-weighted mean (f_s at the raise), unless
 * the estimate already lies in that window (one block resolution either side: the phase advance
 * and the averaged spectrum then read the same tone, more finely). No constant: the window is
 * the hold's, the weights are the candidates' squared amplitudes either way. */
static double raise_window(const torsio_detector *det, double fr)
{
    const int M = det->M, K = det_fq_half(det);
    double u = det->bin_df > 0.0 ? (det->ev_fr - det->band_lo) / det->bin_df + 1.0 : NAN;
    if (!(det->ev_fr > 0.0 && u >= 0.0 && u <= M - 1.0))
        return fr;
    if (is_fin(fr) && fabs(fr - det->ev_fr) <= K * det->bin_df)
        return fr;
    double best = 0.0;
    for (int c = 0; c < M; c++)
        best = fmax(best, det_fq_window(det, c));
    return det->ev_wr + det_fq_window(det, (int)floor(u + 0.5)) > best ? det->ev_fr : fr;
}

static void fill_event(const torsio_detector *det, torsio_event *e, int kind, const flagstate *f)
{
    memset(e, 0, sizeof *e);
    e->id = f->id;
    e->kind = kind;
    e->start = f->start;
    e->end = -1;
    e->onset = f->onset <= f->start ? f->onset : f->start;
    e->detail = f->detail;
    e->confidence = is_fin(f->conf) ? clampd(f->conf, 0.0, 1.0) : 0.0;
    if (kind == TORSIO_EV_SLIP) {
        e->freq_hz = e->amp_A = e->axle_kNm = e->zeta = e->growth_per_s = NAN;
        return;
    }
    /* an oscillation's figures (det_decide.c, rounds 13-14): the frequency from the phase
     * advance over its hops where the products turn together (freq_pp), else of the averaged
     * spectrum of its blocks without a transient's spectrum (freq_rep; else of every raised
     * block, the hold's); the amplitude the peak of the min_duration average at the event's
     * own frequency (the hold's measure) over the windows clear of a transient's samples where
     * the hold sees the oscillation (amp_clean; else over every window, amp_rep), never above
     * the candidate's own peak (amp_peak: the candidate is never an explained line, the event's
     * frequency may sit on one). An unexplained line's event keeps the line's figures. */
    const int osc = !(f->detail & TORSIO_EVD_UNEXPLAINED);
    double fr = osc && is_fin(f->freq_pp)  ? f->freq_pp
                : osc && f->freq_rep > 0.0 ? f->freq_rep
                                           : f->freq;
    if (osc && f == &det->fl[TORSIO_EV_TORSION - 1] && f->start != det->pos)
        fr = raise_window(det, fr);
    e->freq_hz = is_fin(fr) && fr > 0.0 ? fr : NAN;
    /* ... but every window's when it was taken with the loop known open and the clean windows'
     * with it closed (est17): a runaway's re-slips make its open stretch one transient block
     * after another (ctl17 000052: no block clear of one from the fall to the return), so its
     * clean windows come only after the return, on what is left of the oscillation the runaway
     * excited (or noise, a line), and the closed loop's gain, 3-10 x below the open loop's, makes
     * that a large torque (000052: 0.82 A at 0.017 A per kN m, 51 kN m for a 14 kN m label);
     * every window's peak inside the open stretch goes through the open loop's gain (below) */
    const int rep_open = osc && is_fin(f->amp_rep) && snap_open(det, f->ipa_rep, f->fall_rep) &&
                         is_fin(f->amp_clean) && !snap_open(det, f->ipa_clean, f->fall_clean);
    double rep = !osc ? NAN : is_fin(f->amp_clean) && !rep_open ? f->amp_clean : f->amp_rep;
    double pk = is_fin(f->amp_peak) ? f->amp_peak : NAN;
    e->amp_A = is_fin(rep) && is_fin(pk) ? fmin(rep, pk) : pk;
    /* the axle torque through the gain of the moment that amplitude was taken when the stator
     * frequency was given then (phases13: a slip that ran away before the flag cleared had
     * halved the gain at f1 by then, ctl13 --phases), else through the gain now */
    /* which snapshot the reported amplitude is (0: none, a line's event; 1 the candidate's peak;
     * 2 the clean windows'; 3 every window's), for its gain and its fall alike */
    const int snap = !osc                                ? 0
                     : !(is_fin(rep) && rep < pk)        ? 1
                     : is_fin(f->amp_clean) && !rep_open ? 2
                                                         : 3;
    const double ipas[4] = {-1.0, f->ipa_peak, f->ipa_clean, f->ipa_rep};
    const uint32_t falls[4] = {0u, f->fall_peak, f->fall_clean, f->fall_rep};
    double ipa = ipas[snap];
    /* a fall of |i1q| under way when that amplitude was taken and known since as the loop open
     * (fall_open): the loop was open from the fall on, the cue only sees it once the
     * protection's return has not come (det_slip.c, ~1 s later), the rebound sooner */
    const uint32_t fall = falls[snap];
    if (fall_open(det, fall))
        ipa = NAN;
    const double f_ev = is_fin(e->freq_hz) ? e->freq_hz : det->f_mode;
    if (!(ipa >= 0.0) && !isnan(ipa)) /* no snapshot with a stator frequency */
        ipa = det_iq_per_axle(det, f_ev);
    /* the loop open when that amplitude was taken (det_ipa_snap): through the open loop's gain
     * (det_open_gain), not the closed loop's */
    const int open = osc && isnan(ipa);
    if (open) {
        ipa = det_interp1(det->wear_f0, det->wear_iqo, N_WEAR, f_ev);
        e->detail |= TORSIO_EVD_LOOP_OPEN;
    }
    e->axle_kNm = ipa > 0 && is_fin(e->amp_A) ? e->amp_A / ipa / 1e3 : NAN;
    e->zeta = is_fin(f->zeta) ? f->zeta : NAN;
    e->growth_per_s = is_fin(f->growth) ? f->growth : NAN;
}

/* The i1q per axle torque at f [A/(N m)] now, for an amplitude taken now, when the stator
 * frequency is given (NaN while the reference shows the loop open); -1 without one: the event
 * then takes the gain when it is reported, which without f1 does not change with time. NaN too
 * while the loop-open runaway cue holds (det_slip.c RUN_OPEN, round 14: |i1q| fallen and not
 * brought back by the protection, i.e. the drive at its voltage limit): with the loop open i1q
 * carries 3-10 x the closed loop's current per axle torque (the back-EMF's modulation through
 * the machine's transient impedance, no longer cancelled by the loop; amp13, est14), so the
 * event takes the open loop's gain instead (fill_event, det_open_gain). */
double det_ipa_snap(const torsio_detector *det, double f)
{
    if (det->run_st == RUN_OPEN)
        return NAN;
    return det->f1_hz >= 0.0 ? det_iq_per_axle(det, f > 0.0 ? f : det->f_mode) : -1.0;
}

/* i1q per axle torque [A/(N m)] with the current loop open (round 16): at the inverter's voltage
 * limit the voltage no longer follows the controller, so the rotor speed's oscillation at the
 * mode drives i1q through the back-EMF k_e w_R, k_e = p_p (Lh / L2) psi2, over the machine's
 * transient impedance Rs + s sigma L1 alone: loop_response (modes.c) with the controller gone
 * (w_c = 0, no feed-forward) and the d axis's cross-coupling left out, at the wheelset mode's
 * eigenvalue s and rated flux (in a runaway the references stay at rated flux: the weakening
 * does not engage, diag-ctl15), per axle torque through the mode's rotor_per_axle. The default
 * drive: 0.12 A per kN m against the closed loop's 0.038; diag-ctl15 measured 0.13-0.20 once
 * open for every loop bandwidth (the closed loop's gain falls as 1 / f_bw_i, this one does not).
 * No constant: the drive's parameters and its mode. 0 without a wheelset mode. */
double det_open_gain(const torsio_drive *d, const torsio_modes *m)
{
    if (!d || !m || m->wheelset < 0 || !(m->rotor_per_axle > 0.0))
        return 0.0;
    const torsio_mode *ws = &m->mode[m->wheelset];
    double L2 = d->Lh + d->L2s, Rs = d->R1 + (d->Lh / L2) * (d->Lh / L2) * d->R2;
    double ke = d->p_p * d->Lh / L2 * d->psi2_ref;
    double complex s = ws->sigma + I * 2.0 * M_PI * ws->freq;
    double z = cabs(torsio_drive_sigma_L1(d) * s + Rs);
    return z > 0.0 ? m->rotor_per_axle * ke / z : 0.0;
}

/* The number of the fall of |i1q| under way now (RUN_FALL, RUN_FALLEN), 0 without one: a gain
 * taken during it is void if the cue later recognises that fall as the loop open (fill_event). */
uint32_t det_fall_snap(const torsio_detector *det)
{
    return det->run_st == RUN_FALL || det->run_st == RUN_FALLEN ? det->ev_fall_seq : 0u;
}

/* Once per block: number the runaway cue's falls (a new one whenever the cue leaves RUN_IDLE)
 * and note the last one that reached RUN_OPEN. A fall that starts and ends between two blocks
 * gets no number, but no snapshot was taken during it either. */
void det_fall_track(torsio_detector *det)
{
    if (det->run_st != RUN_IDLE && det->ev_run_prev == RUN_IDLE)
        det->ev_fall_seq++;
    if (det->run_st == RUN_OPEN)
        det->ev_open_seq = det->ev_fall_seq;
    det->ev_run_prev = det->run_st;
}

void det_snapshot(torsio_detector *det, flagstate *f, int kind, double amp)
{
    f->amp_peak = amp;
    f->freq = f->sum_a > 0 ? f->sum_af / f->sum_a : det->f_s;
    f->ipa_peak = det_ipa_snap(det, f->freq);
    f->fall_peak = det_fall_snap(det);
    double c = kind == TORSIO_EV_SLIP ? det->track.slip_stat : det->track.torsion_stat;
    double conf = c > 0 && is_fin(c) ? 1.0 - exp(-2.0 * c) : 0.0;
    if (conf > f->conf)
        f->conf = conf;
}

/* bit (kind - 1) of the tracker's flags: set while a flag of that kind is up (torsion: the
 * oscillation's flag or an unexplained line's) */
static void flag_bits(torsio_detector *det, int kind)
{
    int up = det->fl[kind - 1].up;
    if (kind == TORSIO_EV_TORSION)
        for (int u = 0; u < N_UNEX; u++)
            up |= det->un[u].up;
    if (up)
        det->track.flags |= 1u << (kind - 1);
    else
        det->track.flags &= ~(1u << (kind - 1));
}

/* freq: the flag's frequency [Hz] (NaN: the tracker's), detail: its TORSIO_EVD_* bits so far */
void det_raise_fs(torsio_detector *det, outbuf *o, flagstate *f, int kind, int64_t onset,
                  double amp, double freq, unsigned detail)
{
    if (f->up)
        return;
    f->conf = 0.0;
    f->sum_a = f->sum_af = 0.0;
    f->zeta = f->growth = NAN;
    f->amp_rep = f->amp_clean = f->freq_rep = f->freq_pp = NAN;
    f->ipa_rep = f->ipa_clean = -1.0;
    f->fall_rep = f->fall_clean = 0u;
    f->detail = detail;
    det_snapshot(det, f, kind, amp);
    if (is_fin(freq))
        f->freq = freq;
    f->up = 1;
    f->id = det->next_id++;
    f->start = det->pos;
    f->onset = onset;
    f->off = 0;
    flag_bits(det, kind);
    torsio_event e;
    fill_event(det, &e, kind, f);
    e.phase = TORSIO_EV_RAISED;
    emit(det, o, &e);
}

void det_raise(torsio_detector *det, outbuf *o, int kind, int64_t onset, double amp)
{
    det_raise_fs(det, o, &det->fl[kind - 1], kind, onset, amp, NAN, 0u);
}

#define STAT_CV                                                                                    \
    0.1 /* amplitude cv (noise removed) below which a long torsion flag is a stationary tone */
#define STAT_S 2.0 /* ... when raised for longer than this [s] */

void det_clear_fs(torsio_detector *det, outbuf *o, flagstate *f, int kind)
{
    if (!f->up)
        return;
    if (kind == TORSIO_EV_TORSION && f->nblk > 0 && (double)f->nblk * det->H / det->fd > STAT_S) {
        /* the amplitude's variance less what the noise adds (about pn / 2 per block) */
        double m = f->sum_a / f->nblk, v = f->sum_aa / f->nblk - m * m - 0.5 * f->sum_pn / f->nblk;
        if (m > 0 && sqrt(fmax(v, 0.0)) / m < STAT_CV)
            f->detail |= TORSIO_EVD_STATIONARY;
    }
    torsio_event e;
    fill_event(det, &e, kind, f);
    e.phase = TORSIO_EV_CLEARED;
    e.end = det->pos;
    emit(det, o, &e);
    f->up = 0;
    f->cond = 0;
    f->off = 0;
    flag_bits(det, kind);
}

void det_clear(torsio_detector *det, outbuf *o, int kind)
{
    det_clear_fs(det, o, &det->fl[kind - 1], kind);
}
