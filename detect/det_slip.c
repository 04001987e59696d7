/* Slip decision of the detector (fed every 10 ms mean of the decimated channels by det_front.c).
 *
 * Physics (docs/model.md §4): the current loop holds i1q at its reference, so a slip shows in
 * i1q only through the controller's use of the lagged measured speed: while the rotor
 * accelerates, the back-EMF feed-forward lags the true back-EMF and the flux-angle observer
 * lags the true flux, and i1q sags below the trend its reference follows. The sag grows with the
 * rotor's acceleration and with the speed lag (about 5 A within 50-100 ms of an adhesion loss at
 * 10 ms lag, ten times less at 1 ms); so does the rest of what the drive's mechanics put into
 * i1q (the ~13 Hz drive mode rung by the wheel-load variation, the wander of the creep), which is
 * the background the sag must stand out of. Two cues, either is slip evidence:
 *
 *  - the level cue (the first generation's; round 5 added the inflection): a dip of the 10 ms
 *    means against the linear extrapolation of the older 0.44 s, 4.5-20 A, 8 x the fit
 *    residual, that rises over two or more means and levels off or passes its inflection, the
 *    growth per mean halved (not a commanded step, not the end of a ramp, not the start of a
 *    ramp down); with i1d given, a rise of i1d;
 *  - the trend-dip cue (robust to the controller): the means smoothed over 50 ms (SLIP_SMOOTH;
 *    nulls at 20, 40, 60 Hz: the torsion band and most of the ~13 Hz drive mode's ripple) against
 *    the linear fit of the same older 0.44 s extrapolated 0.2 s, in units of that fit's own
 *    residual (which scales with the speed lag as the sag does, so one threshold serves every
 *    controller variant): the dip must reach SLIP_Z times the prediction's standard error (and
 *    SLIP_DMIN) for SLIP_NB means in a row; taken only within SLIP_CTX_S of slip evidence (the
 *    protection's ramp down, hold and ramp up). This is what catches the re-slips during the
 *    ramp up: the sag grows there as the wheels run away again, it never levels off. Outside a
 *    slip episode it stays off (but for a levelled dip from a flat baseline, round 9,
 *    SLIP_LEV_AGE below): the end of a commanded ramp up, or a slow commanded ramp down,
 *    gives the same dip against the extrapolated trend, and nothing in i1q alone tells that
 *    corner from the start of a sag soon enough (tried: a limit on the dip's step per mean from
 *    the protection's ramp rate, and i1q back at the pre-slip level; both lost more re-slips on
 *    the tune runs than they saved false flags). Inside the episode the ramp up's end at the
 *    demand can still raise a second slip. The dip must be one a sag can be (round 8): at most
 *    the level cue's q_hi 20 A over SLIP_NB means. The protection's ramp down drops i1q by
 *    hundreds of A within 50 ms; the fast protection (0.5 m/s) cycles every ~0.8 s on micro-slips
 *    short of the adhesion peak, and each ramp down raised a slip 40 ms into it (own drop set
 *    drops8: 117 of 128 false slips). Such a dip is no evidence, but it holds the slip context
 *    (the protection is cycling) as evidence would.
 *
 * The third kind of evidence, the wheelset mode turning self-excited, is set by the torsion
 * decision (det_decide.c). */
#include "det_internal.h"

/* Trend-dip cue (see above). SLIP_Z: the dip over the prediction's standard error from the fit
 * residual. One 0.44 s window of smoothed means has few degrees of freedom and the drive's
 * low-frequency wander is correlated over the 0.2 s extrapolated, so the ratio's tail is far from
 * Gaussian and z is set from its measured null distribution (round 5, dslip2): on 2.3 h of the
 * tune split's quiet runs (d7 quiet_tune, dslip's quiet_ctrl_tune and quiet2_tune, default drive
 * and three controller variants), leaving out 1 s before to 3 s after each protection detection
 * (micro-slips), with the cue taken everywhere and no SLIP_DMIN, excursions of three means in a
 * row over z came at 124/h for z 6, 35/h for 8, 9.7/h for 10, 3.5/h for 12, 0.9/h for 14 and 16,
 * none at 20 (an exponential tail, e-fold 1.7 in z); extrapolated to 0.1/h that is z 17.6:
 * SLIP_Z 18, a false re-slip flag per ten hours of slip context from the noise alone (round 4 had
 * 20, from the count of flags on quiet runs). The cue is taken only within slip context, where
 * the protection's corners, not the noise, make most of its false flags. Higher: fewer false
 * flags (at the protection's own corners, at adhesion drops that do not reach the peak), later
 * flags on re-slips. SLIP_NB: means in a row (30 ms): fewer lets one ripple of the drive mode
 * through. SLIP_DMIN [A]: the smallest dip taken, half the 1 A step of a 12-bit +-2048 A
 * converter (a noise-free quantised trace has a residual near zero); it is what limits the cue
 * with a 1 ms speed lag (sags below 1 A). */
#define SLIP_Z  18.0
#define SLIP_NB 3
/* Level cue, past the inflection (round 5): SLIP_INC_FRAC, the growth per mean against the rise's
 * largest that counts as slowing (0.5: halved); SLIP_INC_Z, the margin in standard deviations of
 * one increment (3: the noise of two means seldom makes it; lower raises more ramp ends, higher
 * waits for the level-off as before). One increment's standard deviation (round 7) is the larger
 * of sqrt 2 x the fit residual (independent means) and the spread of the baseline's own
 * increments about their mean: a line near the 10 ms means' Nyquist rate (the f1 line of a
 * phase-sensor offset at f1 40-50 Hz, near 12 m/s) makes successive means alternate by twice its
 * amplitude in them, so the increments of a commanded ramp alternate by 2-4 A and their smaller
 * ones, at the ramp's end, passed for a slowing rise (lead nom spec, own worn/stiff tune set: 19
 * of 44 false slips). */
#define SLIP_INC_FRAC 0.5
#define SLIP_INC_Z    3.0
#define SLIP_DMIN     0.5
/* Level cue, the return test (round 6): an adhesion drop is a step of the wheel's torque, and it
 * rings the drive's ~13 Hz mode (rotor and gear against the hollow shaft): the sag in i1q peaks
 * about a quarter period after it starts and comes back towards the trend within the next
 * quarter (d7 eval_tune: 10-18 A peaks 30-40 ms after the Level drop, back under half of it
 * 30-40 ms later, with or without the slip that follows). A commanded step or the end of a
 * commanded ramp moves i1q to a new level and stays there: nothing comes back. So a drop the level
 * cue took in range (from the trend: under 10 % of it within the 80 ms before) is also slip
 * evidence when, within SLIP_RET_MEANS of its peak, it is down by SLIP_RET_FRAC of the peak and by
 * SLIP_RET_Z standard deviations of one increment (sqrt 2 x the largest of the fit residual, the
 * drop's rms over 30-100 ms before it began, and the noise of one mean now: a step up in noise;
 * the drop itself must stand out of 8 x that noise of a mean, as the level cue's does of the
 * residual; round 6: a x8 noise step from 2 A rms raised false slips) - whatever the rise
 * looked like: a fast rise spanning one mean, which the shape test leaves to a commanded step,
 * and a peak under the shape test's level-off. SLIP_RET_MEANS 4 (40 ms, a quarter period of the
 * 13 Hz mode plus a mean): longer takes slower returns and lets a commanded step followed by a
 * step back through; SLIP_RET_FRAC 0.3 and SLIP_RET_Z 3 (the noise of two means seldom makes
 * it): lower takes the return earlier and lets the drive mode's ripple on a commanded step pass. */
#define SLIP_RET_MEANS 4
#define SLIP_RET_FRAC  0.3
#define SLIP_RET_Z     3.0
/* Within slip context both cues also try the newest SLIP_SHORT means of the baseline alone (round
 * 6): the protection's ramp up starts 0.2 s after its ramp down ends, and a re-slip early in the
 * ramp up has that corner inside the 0.44 s fit, whose line then misses both sides of it (its
 * residual, and the threshold with it, grows and the extrapolation is off). The fit with the
 * smaller standard error of its prediction at now is taken (residual with two parameters fitted x
 * sqrt(1 + 1/n + (x - mean x)^2 / Sxx)); on a straight baseline that is mostly the long one.
 * SLIP_SHORT 20 (0.2 s): shorter extrapolates farther than it fits; longer keeps the corner
 * inside for longer. Outside slip context only the long fit is used. */
#define SLIP_SHORT 20
/* Level cue, the baseline's extrapolation error (round 8): the drop stands out of 8 x the fit
 * residual, a white-noise model of the means; a drive whose i1q wanders by a few A over a second
 * or longer (creep near the adhesion limit, worn drives: slip7's nomworn, fslip8's quiet sets)
 * extrapolates far worse over the cue's 0.2 s than that residual says, and the curvature passed
 * for a sag. So the noise the drop must stand out of 8 x is also measured the way the cue uses
 * the baseline: the older part of the baseline (SLIP_HIST - 2 SLIP_RECENT means) fitted, its
 * newest SLIP_EXT_N means predicted 11-20 means ahead (the cue's horizon), the rms error over
 * what white means would give, sqrt(1 + 1/n + (x - mean x)^2 / Sxx) each; the larger of the
 * two is taken. On white means both estimate the same noise; before a slip the baseline is a
 * quiet trend. SLIP_EXT_N 10: fewer makes the estimate noisier, more takes shorter horizons. */
#define SLIP_EXT_N 10
/* The trend-dip cue outside slip context, levelled (round 9): the level cue wants a drop of
 * q_lo = 4.5 A, model.md's sag of the default drive with a 10 ms speed lag, but the sag scales with
 * the drive and its controller (a 250 Hz loop and 11 ms lag: 3-3.5 A on a total adhesion loss;
 * the default drive at 3.7 m/s: 3-5 A), and such a slip went unflagged until the protection had
 * acted on it (own 10 kHz tune set: 3 of the 16 slips the protection acted on). The trend-dip statistic (the smoothed means against the extrapolated fit, in units of
 * the prediction's standard error; SLIP_Z from the quiet-running null distribution taken
 * everywhere, 0.1/h) sees such sags at z 20-40. Outside slip context it was not taken because the
 * corner of a commanded ramp makes the same dip; so it is taken there only when nothing commanded
 * can have made it: the baseline is flat (its slope over the SLIP_RECENT + SLIP_SMOOTH means the
 * dip spans accounts for less than the dip: the end of a ramp of that slope cannot make it), the
 * dip has levelled off (its growth per mean fell to SLIP_INC_FRAC of the largest of the last
 * eight by SLIP_INC_Z standard deviations of one increment, sqrt 2 x the smoothed fit's residual:
 * the start of a commanded ramp down grows at a constant rate), the raw drop's rise from 10 % to
 * 90 % of the smoothed dip spans three or more means (a slip's sag takes 20-100 ms, docs/model.md
 * §4; a commanded step through the current loop and the decimator's filter spreads over two at
 * most) and began within the last SLIP_LEV_AGE means (the smoothing's five and the level-off's
 * few: an older rise is a step the smoothing has spread), the raw drop has not come back (its
 * newest two means each at least 1 - SLIP_RET_FRAC of the smoothed dip: an adhesion drop without
 * slip rings the drive's mode, and its 3 A bump, back within 40 ms, smoothed over 50 ms would
 * pass for a levelled dip; own 10 kHz tune set: 5 such flags of wheels creeping 0.4 m/s at Level
 * 0.25), its threshold counts the noise of one mean from the noise model as well
 * (a step up in broadband noise lifts the smoothed means before the fit residual follows), and at
 * most q_hi. SLIP_LEV_AGE 9: longer lets a commanded step's spread rise pass; shorter misses sags
 * that level off later. */
#define SLIP_LEV_AGE 9
/* The levelled trend dip's hold (round 10): an adhesion drop without slip rings the drive's
 * ~10 Hz mode (rotor and gear against the hollow shaft) for a few periods, and the ring's second
 * bump, 100 ms after the first, levels off like a small sag (3-3.5 A over 3-4 means on the seed
 * scenario's Level 0.5 drops; bench/detect_latency's quiet runs: 3 false slips of 4 in 30 runs);
 * two means after its peak the raw drop is already on its way back (3.5, 2.5, 2.2, 1.4, 0.6 A).
 * A slip's sag holds while the rotor accelerates. So a levelled dip is slip evidence only after
 * the raw drop has been at 1 - SLIP_RET_FRAC of the dip for SLIP_LEV_HOLD further means (with
 * the two the level-off test reads, 50 ms = SLIP_SMOOTH: half the ring's period); round 10
 * wanted them in a row and dropped the pending dip at the first mean below (the ring coming
 * back); round 11 then waits for the ring's next bump (SLIP_LEV_WAIT, below).
 * SLIP_LEV_HOLD 3: 2 let one of the three rings through; longer flags small sags later (30 ms
 * per mean; the sags this cue exists for wait for the protection otherwise, which acts 60-200 ms
 * after the label). */
#define SLIP_LEV_HOLD 3
/* The hold after the ring's trough (round 11). On a controller whose sag is small (the current
 * loop decoupled from the measured currents, a 1 ms speed lag: 1-2 A 0.15 s after a total
 * adhesion loss) the slip's sag rides under the same ring: the levelled dip comes at the ring's
 * second bump, 150-165 ms after the drop, the ring's trough then takes the raw drop under 0.7 of
 * the dip within one to three means, and round 10's hold in a row dropped it (own eval_ctrl-shaped
 * TUNE set slip11/ctrl1: 36 -> 29 of 57 episodes flagged, 17 -> 15 of 23 before the protection
 * acts). A ring without slip is a damped oscillation about the old trend: each bump is lower than
 * the one before (the seed scenario's Level 0.5 drops: 4, 3.5, then under 2 A). A sag under it
 * lifts every bump by what the sag has grown. So once the drop has fallen under the dip's level,
 * the pending dip is slip evidence when the raw drop reaches the largest drop of the dip's own
 * bump again within SLIP_LEV_WAIT means of the levelled dip: the next bump as high as the last.
 * SLIP_LEV_WAIT 12 means (120 ms): one period of the drive's ~10 Hz mode (80-100 ms measured) plus
 * the two means the level-off reads; 8 and 20 gave the same flags on the TUNE sets measured.
 * Longer waits into the following bumps, which a decaying ring does not reach either; shorter
 * misses the next bump of a slower ring. */
#define SLIP_LEV_WAIT 12
/* The trend dip outside slip context on a ramp up (round 12): a drive whose commanded torque
 * exceeds the adhesion (a heavy drive at 0.7-1 of M_max, and every drive in the protection's ramp
 * up) slips while its demand still ramps, and i1q's sag then bends the ramp by a few A
 * (ctl12's heavy tune drive: 2-5 A against a 690 A/s ramp within 0.1 s of the slip) without
 * levelling off. The ramp's own end makes the same dip against the extrapolated trend, but a
 * commanded ramp stops within one or two means (the current loop and the 10 ms mean), so the
 * dip is taken on a ramp only while i1q still rises at over half the baseline's rate at each of
 * the last SLIP_RAMP_SPAN means (the smoothing's five and SLIP_NB: every mean the smoothed dip
 * grew over), the ramp steep enough that half its step is SLIP_INC_Z standard deviations of one
 * increment (a stop then cannot pass for a rise), over the same SLIP_Z threshold as the
 * levelled dip, raw drop not come back. */
#define SLIP_RAMP_SPAN (SLIP_SMOOTH + SLIP_NB)
/* The level cue on pair sums (round 13): a line near the 10 ms means' Nyquist rate, 50 Hz (the
 * inverter's 6 f1 at 46-54 Hz, 2.1-2.5 m/s on the default drive; a 50 Hz supply line), alternates
 * successive means by twice what each mean passes of it (5 A at 54 Hz: +-3 A), and the fit
 * residual, which the drop must stand out of 8 x and be under 1.5 A, takes the line for noise:
 * a slip's 5-10 A sag waited for the protection (std tune: 000102, 2.5 m/s, rq 2.4 A). The mean of
 * two successive means (a 20 ms boxcar, null at 50 Hz, 0.13 of a line 4 Hz off it) cancels the
 * line. On white means the pair means' residual is 1/sqrt 2 of the means' own; so when sqrt 2 x
 * the pair means' residual is under SLIP_PAIR_FRAC of the means' residual (the line carries over
 * 3/4 of the residual's power), the level cue takes the pair means' drop, residual,
 * extrapolation error and increments instead (sqrt 2 x the pair residual: the noise of one mean
 * as white means would give it); only outside slip context (within it the short fit and the
 * trend-dip cue take the baseline) and only when the means' 8 x rq is over the cue's smallest
 * drop q_lo (else the means, half a mean earlier and sharper, serve). A commanded step spreads
 * over one more pair mean than mean, so its rise must then span three means (SLIP_PAIR_RISE),
 * not two; a step just over q_lo still passes more often than on the means (tests/detector/
 * slip.c: 4 of 8 at 5 A under a 5 A line at 46-53 Hz, 1 of 8 at 8 A, none at 12 A; on the means
 * without the line 1 of 8 at 5 A). SLIP_PAIR_FRAC 0.5: higher
 * switches on smaller lines, whose residual the means' own already bounds; lower leaves lines
 * 4 Hz off 50 Hz to the means. */
#define SLIP_PAIR_FRAC 0.5
#define SLIP_PAIR_RISE 3
/* The loop-open runaway (round 14), from the first 10 ms mean on. When a slip runs away with the
 * current loop at the voltage limit (the observer's frame error lifts the flux; docs/detector.md,
 * Voltage limit) i1q is no longer held at its reference: it falls 250-700 A within 0.1-0.2 s and
 * then creeps back at 100-200 A/s over seconds (ctl13 tune 000017, 000052, 000083), while the
 * sag the cues above read is gone in that fall (a dip over q_hi is taken for the current loop
 * following a falling reference). Nothing commanded makes that shape: a fall of |i1q| by more
 * than a closed loop's sag in a slip (loop_sag_A) is the reference falling - the driver's demand
 * at the drive's demand ramp, a step, or the protection's ramp down - or the loop opening; the
 * demand ramps slower (SLIP_RUN_RATE), a step falls within two means (SLIP_RUN_SPAN, as the level
 * cue's rise), and the protection brings |i1q| back: it holds as_hold and ramps the torque up at
 * as_ramp_up, regaining half the fall within as_hold + half the fall at that rate, rising at its
 * ramp rate while it does (SLIP_RUN_UP); cut short by the next ramp down when it cycles on
 * micro-slips, it rises at that rate all the same. |i1q| still under half the fall SLIP_RUN_RET
 * times that return time after its deepest, with no such rise, is slip evidence. The drive gives
 * every rate (N m/s, motor side; torsio_drive_torque_const's N m per A, the rated flux: at speed
 * the weakened flux makes a ramp steeper in A, which only raises the rise test's margin).
 * SLIP_RUN_PEAK 20 means (0.2 s): the level a fall starts from, the rise's fit. SLIP_RUN_SPAN 3
 * means from 10 to 90 % of the fall (a step through the current loop and the decimator: 2 at
 * most). SLIP_RUN_RATE 2: the fall's steepest three means over the demand ramp's (the
 * protection's 50 kN m/s is 2.5 x the default drive's 20 kN m/s demand ramp, the runaways 3-7 x;
 * lower takes a fast commanded ramp down that stays). SLIP_RUN_UP 0.75 of the protection's ramp
 * up: its ramp at the rated flux is 1 x or more; the runaways' recovery 0.2-0.6 x (lower ends
 * some runaways as returns). SLIP_RUN_RET 1.5: on the TUNE sets (ctl13, ctl14 eval and quiet,
 * std; 752 falls that came back) every fall came back within 1.13 x the protection's return time
 * (all but one within 0.9 x); higher flags later (runaways last 5-11 s), lower risks a slow
 * cycle. A reference that holds (the protection's hold; a command that falls at the protection's
 * rate and stays, bench/stress cmd_ramps_steps) keeps |i1q| at the bottom of its fall; the open
 * loop lets it climb back at once (the machine's voltage balance, not the reference, sets i1q):
 * every runaway flagged on the TUNE sets rose 25-133 A within as_hold of its deepest. So the
 * evidence also wants that rise over SLIP_RUN_REB = 20 A, the level cue's q_hi (the largest sag
 * the lagging speed makes of a slip: more than a held reference's ripple and noise move the
 * means; lower takes a commanded hold's ripple, higher loses the slower runaways). */
#define SLIP_RUN_PEAK 20
#define SLIP_RUN_SPAN 3
#define SLIP_RUN_RATE 2.0
#define SLIP_RUN_UP   0.75
#define SLIP_RUN_RET  1.5
#define SLIP_RUN_REB  20.0
/* A record that begins inside a slip episode (slip18): the cues read a sag against the 0.44 s
 * baseline before it, so a slip that began before the baseline filled (SLIP_HIST means into the
 * record) was never judged, and the episode's re-slips, which the trend dip takes only within
 * slip context, went unflagged with the context never opened (ctl18_eval: 000049 and 000055
 * missed all their 16 slips, the first of each at 0.4 s). A fall of |i1q| the runaway watch
 * settles as fast (steeper than SLIP_RUN_RATE x the demand ramp, not a step) is the
 * protection's ramp down, its answer to a slip that began at most its reaction before: the
 * detection (0.5-1 m/s of slip velocity, reached within 0.1-0.3 s) and the delay (0.02-0.2 s).
 * So a fall within SLIP_FALL_EARLY means of the first full baseline answers a slip the cues could
 * not read, and it opens the slip context for SLIP_CTX_S, as evidence would. The protection's
 * later ramp downs do not extend that context (only evidence does): a fast protection cycling on
 * micro-slips short of the adhesion peak would otherwise hold it open for the whole record and
 * let the trend dip take its ramp ends (ctl18_quiet: 2 false slips at 16 and 23 s). Later in the
 * record a fall opens nothing: the cues had their baseline, and a fall they did not flag answers
 * a micro-slip as often as a slip (the protection's own detections on ctl18_eval: 122 of 140
 * slips and 288 false ones). SLIP_FALL_EARLY = SLIP_HIST (0.64 s), longer than that reaction:
 * 3.64 s took falls answering slips the cues could read (ctl18_eval false slips 15 -> 23 against
 * 17, and a lone protection cycle at 3 s raised a slip at its ramp up's end); shorter loses the
 * series whose protection reacts slowly. */
#define SLIP_FALL_EARLY SLIP_HIST
/* Such a fall opens the context only if it takes at least SLIP_FALL_DEEP of |i1q|'s peak before
 * it (slip19). The protection ramps down until the wheel's slip velocity is back under its
 * release. A micro-slip short of the adhesion peak sits on the stable branch of the creep law:
 * its slip velocity follows the torque, so a partial reduction releases it (ctl13_quiet 000007,
 * a trip every 1.25 s and no slip in 150 s: falls of 38 % of |i1q|, whose ramp ends the opened
 * context read as 3 false slips). A slip past the peak runs on during the protection's
 * detection and delay, and its adhesion collapses towards the law's reduced value (mu_RED /
 * mu_MAX 0.29-0.66 in the drive's laws): the torque must fall under that before the wheel
 * recovers, so its fall is deep (ctl18_eval 000049 100 %, 000055 55 %). SLIP_FALL_DEEP = 0.5,
 * half the peak: lower lets the micro-slips' falls in (TUNE: the early falls without a slip
 * that raised false slips took 38-41 %); higher loses series whose adhesion comes back between
 * re-slips (ctl18_eval 000063: falls of 20 %, 6 slips the context would have found). */
#define SLIP_FALL_DEEP 0.5
/* A deep fall that sheds most of the motor's torque is slip evidence at any time (slipb21). The
 * fast protection (a_trigger, or a w_trigger the wheel reaches within tens of ms) acts on the
 * first slip of a re-slip series before any cue has read its sag (ctl21_eval 000075: a 36 A sag
 * in 20 ms from a flat trend, over q_hi, then 850 -> 88 A), so the slip context never opened and
 * the series' re-slips went unflagged. The protection ramps the torque reference down at
 * as_ramp_down until the wheel is back under its release, so the fall's duration at that rate is
 * the torque it shed, whatever the flux (a weakened flux at speed makes the same N m more A):
 * 10-90 % of the fall, interpolated between the means, over 0.8, times as_ramp_down. A trip
 * past the adhesion peak needs the peak's slip velocity s_peak v under the trigger, i.e. low
 * speed, where the drive gives its full torque and the wheel must shed it down to under the
 * collapsed adhesion (mu_RED) before it recovers; at speed the torque is power-limited (P_max /
 * omega) and the protection trips on the stable branch of the creep law, shedding what that
 * leaves (slip21: depth alone does not separate them, 133 of 134 extra false slips on ctl15 at
 * 10 m/s or more). SLIP_FALL_TQ = 0.6 of M_max: the fast falls of ctl15/ctl20/ctl21 eval and
 * ctl13_quiet at depth >= SLIP_FALL_DEEP (slipb21 an/f_*.txt, falls within [onset - 0.2, end +
 * 0.5] of a label against none): >= 0.5 M_max 112 against 30, >= 0.6 87 against 14, >= 0.7 69
 * against 6. A measured trade, not a physical bound: lower takes more trips at speed, higher
 * loses series at light demand. Known: a command falling faster than twice the demand ramp by
 * over 0.6 M_max (not a drive's own ramp) reads as such a fall. */
#define SLIP_FALL_TQ 0.6
/* The level cue's statistic over its own null distribution (slip20). The drop must stand out of
 * 8 x the noise of one mean, read from the 0.44 s fit's residual rq and the baseline's
 * extrapolation error: both are measured within the 0.64 s window. A drive whose i1q wanders
 * slowly about its reference (ctl20_quiet 000000: the default drive at 37 m/s in field
 * weakening, the current loop decoupled from the measured currents, a 15 ms speed lag; a random
 * swing of 4-10 A with its power at 1-5 Hz, 1.4 A rms in the 10 ms means, i1q* flat, no
 * protection trip, no label) has quiet stretches within that window: the window's noise then
 * reads 0.5-0.8 A, and the next swing of 7-11 A is a sag eight times over it (17 false slips in
 * 150 s, and the trend dip's re-raises within the context they opened). The drop the level cue
 * reads at each mean is itself the baseline's extrapolation error at the cue's horizon, so
 * |dq| / rq over the running before is the null distribution of the cue's own statistic. For
 * white means its SLIP_WANDER_P quantile is z_p sep sqrt(n / (n - 2)) (sep = sqrt(1 + 1/n +
 * (x - mean x)^2 / Sxx) at now, 1.12; the residual's two fitted parameters), 1.89; a line or a
 * ringing mode, bounded, gives less (a sinusoid 1.47); a wander more (000000, from its 10 ms
 * means offline: 2.6-4.6 x). So the level cue's threshold (8 x the window's noise, at least q_lo)
 * is scaled by that quantile of |dq| / max(rq, q_lo / 8) over its white value, where it exceeds
 * it (never lowered; the floor q_lo / 8: where the window's noise is under it the cue's
 * threshold is q_lo, and a quantised, nearly noise-free trace's ratio means nothing). The
 * quantile is tracked by stochastic approximation, a ratio over the present estimate raising it
 * by P / (1 - P) / N of itself, one under it lowering it by 1 / N (the estimate settles where P
 * of the ratios lie under it), from the white value at the first mean; only outside slip context
 * (a slip's sag and the protection's cycles are not quiet running) and over drops the cue could
 * read (|dq| <= q_hi: the protection's falls and a commanded ramp's end past it are not its
 * null). A drop enters N_DROP = 16 means (0.16 s) late, when it leaves the drop history, over
 * the window's residual then (which moves slowly): a slip's sag opens the slip context within
 * that, before its own means can lift the estimate (entered at once they did, 4.5 % a mean, and
 * the threshold chased the sag: ctl16_eval 000030 lost its 4 slips). Not on pair means, whose
 * line the plain means' ratio carries. SLIP_WANDER_P 0.9: a quantile in the tail the false slips
 * come from that still settles within a second (a higher one needs more means per step and
 * moves by larger steps); SLIP_WANDER_N 200 means: a step down of 0.5 %, up 4.5 % (3 x in 25
 * means over it, back from 3 x in 220 under it; longer is steadier and slower, shorter lets one
 * quiet stretch of the wander lower it again). Known: the
 * first 0.5 s of a record, and a wander that starts at full size, are judged on a white
 * estimate. */
#define SLIP_WANDER_N  200
#define SLIP_WANDER_P  0.9
#define SLIP_WANDER_ZP 1.6449 /* the standard normal's two-sided 0.9 quantile */
/* A gap of at most SLIP_GAP_BRIDGE 10 ms means (its held samples and the decimator's memory of
 * them) is bridged in the slip baseline by a straight line (gap_hold below); within 0.1 s the
 * drive's i1q moves by the ~13 Hz mode's ripple and the commanded ramps, which a line through a
 * few missing means follows as well as the fit's residual says. Longer: a bridge across what may
 * have been a step; shorter: more gaps hold the decision for the window's 0.68 s. */
#define SLIP_GAP_BRIDGE 10
/* the drop and trend-dip histories' lengths (newest first) */
#define N_OF(a) ((int)(sizeof(a) / sizeof((a)[0])))
#define N_DROP  N_OF(((torsio_detector *)0)->drop_prev)
#define N_DU    N_OF(((torsio_detector *)0)->du_prev)

_Static_assert((SLIP_HIST & (SLIP_HIST - 1)) == 0, "the slip ring is indexed by a mask");

/* The sums of a linear fit over n means of the ring from index j for i1q and the smoothed i1q
 * side by side in two double lanes, each mean less z0 (the lanes' sums run in the same order as
 * one channel at a time); with sdq, also the sum of squares of i1q's increments. Returns the
 * last i1q mean less z0 (the sum of those increments). */
static inline double lane_sums(const torsio_detector *det, int j, int n, v2df z0, v2df *s, v2df *st,
                               v2df *ss, double *sdq)
{
    v2df s_ = {0, 0}, st_ = {0, 0}, ss_ = {0, 0};
    double ylast = 0.0;
    for (int k = 0; k < n; k++) {
        v2df y = {(double)det->mq[j], (double)det->mu[j]};
        y -= z0;
        const double kd = k;
        const v2df kv = {kd, kd};
        if (sdq && k > 0)
            *sdq += (y[0] - ylast) * (y[0] - ylast);
        ylast = y[0];
        s_ += y;
        st_ += kv * y;
        ss_ += y * y;
        if (++j == SLIP_HIST)
            j = 0;
    }
    *s = s_, *st = st_, *ss = ss_;
    return ylast;
}

/* The same sums in any order where they are exact (round 10): when the window's floats and z0
 * share one binade (the same sign and exponent: all are multiples of its ulp u and differ by less
 * than 2^23 u), every y = x - z0 is such a multiple under 2^23 u, k y (k < 64) under 2^29 u, y^2
 * and each squared increment multiples of u^2 under 2^46 u^2, and every partial sum of n <= 64
 * of them under 2^53 times its unit: each operation of lane_sums is exact, so its sums are the
 * exact sums, which any order of the additions gives bit for bit. Here four at a time in AVX
 * lanes (no serial chain of n additions); 0 returned, nothing written, when the window fails the
 * test (lane_sums then runs). */
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define SLIP_X86 1
typedef double v4df_s __attribute__((vector_size(32)));
typedef float v4sf_s __attribute__((vector_size(16)));
typedef unsigned v4su_s __attribute__((vector_size(16)));

/* The window's float from the ring at k (0 .. n - 1) from j, as bits. */
static inline unsigned ring_bits(const float *ring, int j, int k)
{
    unsigned b;
    memcpy(&b, ring + ((j + k) & (SLIP_HIST - 1)), sizeof b);
    return b;
}

_Static_assert((SLIP_HIST & (SLIP_HIST - 1)) == 0 && SLIP_HIST % 4 == 0,
               "the exact sums index the ring by a mask and read it in quads");

__attribute__((target("avx2"))) static int lane_sums_avx2(const torsio_detector *det, int j, int n,
                                                          float zq, float zu, v2df *s, v2df *st,
                                                          v2df *ss, double *sdq, double *ylast)
{
    if (n % 4 != 0 || n > SLIP_HIST || n < 4)
        return 0;
    unsigned bz, bu;
    memcpy(&bz, &zq, sizeof bz);
    memcpy(&bu, &zu, sizeof bu);
    /* one binade: the same sign and exponent (the top 9 bits) in every float, not Inf or NaN;
     * first the window's last mean against z0 (most windows that fail, fail there: a channel
     * near zero), then the whole window four at a time */
    if (((bz >> 23) & 0xffu) == 0xffu || ((bu >> 23) & 0xffu) == 0xffu ||
        ((ring_bits(det->mq, j, n - 1) ^ bz) >> 23) != 0 ||
        ((ring_bits(det->mu, j, n - 1) ^ bu) >> 23) != 0)
        return 0;
    v4sf_s fq[SLIP_HIST / 4], fu[SLIP_HIST / 4];
    {
        v4su_s x = {0}; /* the bits differing from z0's in any lane */
        const v4su_s zbq = {bz, bz, bz, bz}, zbu = {bu, bu, bu, bu};
        for (int q = 0; q < n / 4; q++) {
            const int i = (j + 4 * q) & (SLIP_HIST - 1);
            if (i + 4 <= SLIP_HIST) {
                memcpy(&fq[q], det->mq + i, sizeof fq[q]);
                memcpy(&fu[q], det->mu + i, sizeof fu[q]);
            } else {
                for (int l = 0; l < 4; l++) {
                    fq[q][l] = det->mq[(i + l) & (SLIP_HIST - 1)];
                    fu[q][l] = det->mu[(i + l) & (SLIP_HIST - 1)];
                }
            }
            v4su_s bq, bb;
            memcpy(&bq, &fq[q], sizeof bq);
            memcpy(&bb, &fu[q], sizeof bb);
            x |= (bq ^ zbq) | (bb ^ zbu);
        }
        if (((x[0] | x[1] | x[2] | x[3]) >> 23) != 0)
            return 0;
    }
    const v4df_s z0q = {zq, zq, zq, zq}, z0u = {zu, zu, zu, zu}, four = {4, 4, 4, 4};
    v4df_s kv = {0, 1, 2, 3}, sq = {0}, tq = {0}, qq = {0}, su = {0}, tu = {0}, qu = {0}, dq = {0};
    v4sf_s prev = {zq, zq, zq, zq}; /* the quad before (its last lane: the mean before) */
    for (int q = 0; q < n / 4; q++) {
        const v4df_s xq = __builtin_convertvector(fq[q], v4df_s);
        const v4df_s yq = xq - z0q, yu = __builtin_convertvector(fu[q], v4df_s) - z0u;
        sq += yq, tq += kv * yq, qq += yq * yq;
        su += yu, tu += kv * yu, qu += yu * yu;
        kv += four;
        /* the increments from the mean before (none before the first) */
        const v4sf_s sh = __builtin_shufflevector(prev, fq[q], 3, 4, 5, 6);
        v4df_s d = xq - __builtin_convertvector(sh, v4df_s);
        if (q == 0)
            d[0] = 0.0;
        dq += d * d;
        prev = fq[q];
    }
    const v2df s_ = {(sq[0] + sq[1]) + (sq[2] + sq[3]), (su[0] + su[1]) + (su[2] + su[3])};
    const v2df t_ = {(tq[0] + tq[1]) + (tq[2] + tq[3]), (tu[0] + tu[1]) + (tu[2] + tu[3])};
    const v2df q_ = {(qq[0] + qq[1]) + (qq[2] + qq[3]), (qu[0] + qu[1]) + (qu[2] + qu[3])};
    *s = s_, *st = t_, *ss = q_;
    if (sdq)
        *sdq += (dq[0] + dq[1]) + (dq[2] + dq[3]);
    *ylast = (double)prev[3] - (double)zq;
    return 1;
}
#else
#define SLIP_X86 0
#endif

/* The exact sums where the window allows them and the CPU has AVX2 (1 returned), else nothing
 * (0): z0 is the means at det->m_i. */
static inline int lane_sums_exact(const torsio_detector *det, int j, int n, v2df *s, v2df *st,
                                  v2df *ss, double *sdq, double *ylast)
{
#if SLIP_X86
    return __builtin_cpu_supports("avx2") &&
           lane_sums_avx2(det, j, n, det->mq[det->m_i], det->mu[det->m_i], s, st, ss, sdq, ylast);
#else
    (void)det, (void)j, (void)n, (void)s, (void)st, (void)ss, (void)sdq, (void)ylast;
    return 0;
#endif
}

/* The fit's sums over n means from ring index j, the exact ones where they are allowed, else the
 * serial ones about z0 = the means at det->m_i (the same bits either way); the last y. */
static inline double fit_sums(const torsio_detector *det, int j, int n, v2df *s, v2df *st, v2df *ss,
                              double *sdq)
{
    double ylast;
    if (lane_sums_exact(det, j, n, s, st, ss, sdq, &ylast))
        return ylast;
    const v2df z0 = {det->mq[det->m_i], det->mu[det->m_i]};
    return lane_sums(det, j, n, z0, s, st, ss, sdq);
}

/* lane_sums in one variant (tests/detector/simd.c): -1 the fastest, 0 the serial sums, 1 the
 * exact sums (-1 returned where the window or the CPU does not allow them) */
int det_lane_sums_variant(const torsio_detector *det, int j, int n, v2df *s, v2df *st, v2df *ss,
                          double *sdq, double *ylast, int variant)
{
    if (variant < 0) {
        *ylast = fit_sums(det, j, n, s, st, ss, sdq);
        return 0;
    }
    if (variant > 0)
        return lane_sums_exact(det, j, n, s, st, ss, sdq, ylast) ? 0 : -1;
    const v2df z0 = {det->mq[det->m_i], det->mu[det->m_i]};
    *ylast = lane_sums(det, j, n, z0, s, st, ss, sdq);
    return 0;
}

/* The long fit's sums slid along the ring (round 17). The exact sums above are the exact sums
 * whichever way they are reached, so within one binade they are also reached from integer sums
 * of the means m in units of the binade's ulp u (24-bit m; every sum of the 44 under 2^55 in
 * int64) slid with the window: each mean adds the one entering and drops the one leaving, O(1)
 * a mean instead of the window's 44 (det_decide_mean's largest cost in round 16). Of m, with m0
 * the window's first (z0):
 *   sum y = s (S1 - n m0) u,   sum k y = s (St - m0 n (n - 1) / 2) u,
 *   sum y^2 = (S2 - 2 m0 S1 + n m0^2) u^2,   sum (y_k - y_k-1)^2 = Sd u^2,
 * s the binade's sign; each integer on the right is under 2^53 (round 10's bound), so its double
 * and the product by the power of two u are exact: the bits of the exact sums (a zero sum +0, as
 * the float sums give it). The run restarts at a mean of another binade (or an Inf/NaN); the
 * window is taken when the run covers it, else the serial sums run (the exact sums' test fails
 * where the run does). A mean enters the window SLIP_RECENT means after it was written, when the
 * gap bridge (gap_hold: the newest SLIP_GAP_BRIDGE + 1 means) can no longer rewrite it, and
 * leaves it before its slot is written again. (Runs across a power of two, in units of the
 * smaller ulp, were tried: a stale smallest exponent kept the runs on the slower general path
 * and the bench's instructions rose by 1.4 %; see /work/notes/cost17.md.) */
#define XS_N (SLIP_HIST - SLIP_RECENT) /* the long fit's window [means] */
_Static_assert(SLIP_GAP_BRIDGE + 1 < SLIP_RECENT, "a bridged mean is rewritten before it enters");
_Static_assert(N_OF(((torsio_detector *)0)->xs) == 3, "the slid sums of i1q, smoothed i1q, i1d");

static inline unsigned xs_bits(const float *ring, int j)
{
    unsigned b;
    memcpy(&b, ring + (j & (SLIP_HIST - 1)), sizeof b);
    return b;
}

/* A float as an integer in units of its binade's ulp (the implicit bit with a nonzero exponent). */
static inline int64_t xs_int(unsigned b)
{
    return (int64_t)((b & 0x7fffffu) | ((b & 0x7f800000u) ? 0x800000u : 0u));
}

/* Before mean i is written into slot i: the mean written SLIP_RECENT means ago enters the
 * window, the one in slot i (SLIP_HIST means old) leaves it. */
static inline void xs_enter(det_xsum *x, const float *ring, int i, int64_t m_n)
{
    if (m_n < SLIP_RECENT) { /* the entering slot is not written yet */
        x->run = 0;
        return;
    }
    const unsigned b = xs_bits(ring, i + XS_N);
    const int64_t m = xs_int(b);
    if (x->run == 0 || b >> 23 != x->top) {
        x->top = b >> 23;
        x->run = (b & 0x7f800000u) == 0x7f800000u ? 0 : 1; /* no run through an Inf or NaN */
        x->s1 = m, x->st = 0, x->s2 = m * m, x->sd = 0;
        return;
    }
    const int64_t dm = m - xs_int(xs_bits(ring, i + XS_N - 1)); /* from the run's newest */
    if (x->run < XS_N) {
        x->st += x->run * m;
        x->s1 += m, x->s2 += m * m, x->sd += dm * dm;
        x->run++;
        return;
    }
    const int64_t ml = xs_int(xs_bits(ring, i)), dl = xs_int(xs_bits(ring, i + 1)) - ml;
    x->st += (XS_N - 1) * m - (x->s1 - ml);
    x->s1 += m - ml;
    x->s2 += m * m - ml * ml;
    x->sd += dm * dm - dl * dl;
}

/* The long fit's sums over the window from ring index j (its first mean z0) from the slid
 * integers, 1 returned; 0 and nothing written when the run does not cover the window. */
static inline int xs_sums(const det_xsum *x, const float *ring, int j, double *s, double *st,
                          double *ss, double *sd)
{
    if (x->run < XS_N)
        return 0;
    const int64_t m0 = xs_int(xs_bits(ring, j)), n = XS_N;
    const int64_t a = x->s1 - n * m0, b = x->st - m0 * (n * (n - 1) / 2);
    const unsigned e = x->top & 0xffu;
    const uint64_t ub = (uint64_t)((e ? e : 1u) + 1023u - 150u) << 52; /* u = 2^(e - 150) */
    double u;
    memcpy(&u, &ub, sizeof u);
    const int neg = (x->top >> 8) != 0;
    *s = (double)(neg ? -a : a) * u;
    *st = (double)(neg ? -b : b) * u;
    *ss = (double)(x->s2 - 2 * m0 * x->s1 + n * m0 * m0) * (u * u);
    if (sd)
        *sd = (double)x->sd * (u * u);
    return 1;
}

/* pair_fit's sums over the window's XS_N - 1 pair means 0.5 (x_k + x_k+1) less z0 (ring index
 * j the window's first) from the slid integers: with P_k = m_k + m_k+1 and m0, m43 the window's
 * first and last,
 *   sum P = 2 S1 - m0 - m43,   sum k P = 2 St - S1 + m0 - (n - 1) m43,
 *   sum P^2 = 2 (2 S2 - m0^2 - m43^2) - Sd   (the lag products from the increments' squares),
 * and y_k = s (P_k - 2 m0) u / 2. Within one binade each pair mean and its y is exact in double
 * (a multiple of u / 2 under 2^25 of them), and so are the sums of y and k y; the sum of y^2 is
 * exact when its total is under 2^53 (u / 2)^2, checked (it can reach 2^53.4). 1 returned and
 * the sums written, else 0 and nothing. */
static inline int xs_pairs(const det_xsum *x, const float *ring, int j, double *s0, double *s1,
                           double *s2)
{
    if (x->run < XS_N)
        return 0;
    const int64_t n = XS_N, np = XS_N - 1;
    const int64_t m0 = xs_int(xs_bits(ring, j)), ml = xs_int(xs_bits(ring, j + XS_N - 1));
    const int64_t p1 = 2 * x->s1 - m0 - ml, pk = 2 * x->st - x->s1 + m0 - (n - 1) * ml;
    const int64_t p2 = 2 * (2 * x->s2 - m0 * m0 - ml * ml) - x->sd;
    const int64_t y1 = p1 - 2 * np * m0, yk = pk - m0 * (np * (np - 1));
    const int64_t y2 = p2 - 4 * m0 * p1 + 4 * np * m0 * m0;
    if (y2 >= (int64_t)1 << 53)
        return 0;
    const unsigned e = x->top & 0xffu;
    const uint64_t ub = (uint64_t)((e ? e : 1u) + 1023u - 151u) << 52; /* u / 2 */
    double h;
    memcpy(&h, &ub, sizeof h);
    const int neg = (x->top >> 8) != 0;
    *s0 = (double)(neg ? -y1 : y1) * h;
    *s1 = (double)(neg ? -yk : yk) * h;
    *s2 = (double)y2 * (h * h);
    return 1;
}

/* The long fit's sums (fit_sums' outputs over XS_N means from det->m_i, the last y in *ylast):
 * the slid exact sums when both channels' runs allow them (1 returned), else the serial ones
 * (0). */
static inline int long_sums(const torsio_detector *det, v2df *s, v2df *st, v2df *ss, double *sdq,
                            double *ylast)
{
    double a[4], b[3];
    const int j = det->m_i;
    if (xs_sums(&det->xs[0], det->mq, j, &a[0], &a[1], &a[2], &a[3]) &&
        xs_sums(&det->xs[1], det->mu, j, &b[0], &b[1], &b[2], NULL)) {
        *s = (v2df){a[0], b[0]}, *st = (v2df){a[1], b[1]}, *ss = (v2df){a[2], b[2]};
        *sdq += a[3];
        *ylast = (double)det->mq[(j + XS_N - 1) & (SLIP_HIST - 1)] - (double)det->mq[j];
        return 1;
    }
    const v2df z0 = {det->mq[j], det->mu[j]};
    *ylast = lane_sums(det, j, XS_N, z0, s, st, ss, sdq);
    return 0;
}

static inline void pair_sums(const torsio_detector *det, int np, double z0, double *s0, double *s1,
                             double *s2);

/* The ring's write as det_decide_mean does it (tests/detector/simd.c). */
int det_slide_sums_variant(torsio_detector *det, float mq, float mu, v2df *s, v2df *st, v2df *ss,
                           double *sdq, double *ylast, double *pair)
{
    const int i = det->m_i;
    xs_enter(&det->xs[0], det->mq, i, det->m_n);
    xs_enter(&det->xs[1], det->mu, i, det->m_n);
    det->mq[i] = mq;
    det->mu[i] = mu;
    det->m_i = (i + 1) % SLIP_HIST;
    det->m_n++;
    if (det->m_n < SLIP_HIST)
        return -1;
    const int lx = long_sums(det, s, st, ss, sdq, ylast);
    pair[0] = pair[1] = pair[2] = 0.0;
    const int px = xs_pairs(&det->xs[0], det->mq, det->m_i, &pair[0], &pair[1], &pair[2]);
    if (!px)
        pair_sums(det, XS_N - 1, det->mq[det->m_i], &pair[0], &pair[1], &pair[2]);
    return lx | px << 1;
}

/* The raw drop's rise to level d in a drop history h of N_DROP means (index 0 newest): the means
 * at which the drop last stood under 10 % and under 90 % of d (N_DROP - 1 when it never did). */
static void rise_span(const double *h, double d, int *j10, int *j90)
{
    *j10 = *j90 = N_DROP - 1;
    for (int j = N_DROP - 1; j >= 0; j--) {
        if (h[j] < 0.1 * d)
            *j10 = j;
        if (h[j] < 0.9 * d)
            *j90 = j;
    }
}

/* A history of n values, newest first: v in front, the oldest out. */
static inline void push_front(double *h, int n, double v)
{
    /* through a copy: the compiler moves the fixed-size block in registers instead of calling
     * memmove for the overlapping loop (the same values) */
    double t[N_DROP > N_DU ? N_DROP : N_DU]; /* n is one of the two */
    memcpy(t, h, sizeof(double) * (size_t)(n - 1));
    memcpy(h + 1, t, sizeof(double) * (size_t)(n - 1));
    h[0] = v;
}

/* The least-squares line a + b k through n points at k = 0 .. n - 1 from their sums s0 = sum y,
 * s1 = sum k y and s2 = sum y^2: the rms residual returned (the slip path's four fits). */
static inline double line_fit(int n, double s0, double s1, double s2, double *a, double *b)
{
    const double st = 0.5 * n * (n - 1), stt = (n - 1.0) * n * (2.0 * n - 1.0) / 6.0;
    *b = (n * s1 - st * s0) / (n * stt - st * st);
    *a = (s0 - *b * st) / n;
    return sqrt(fmax(0.0, (s2 - *a * s0 - *b * s1) / n));
}

/* The window's mean k (0 the oldest), or with pair the mean of it and the one after it. */
static inline double mean_at(const torsio_detector *det, int k, int pair)
{
    const double a = det->mq[(det->m_i + k) & (SLIP_HIST - 1)];
    return pair && k < SLIP_HIST - 1 ? 0.5 * (a + det->mq[(det->m_i + k + 1) & (SLIP_HIST - 1)])
                                     : a;
}

/* pair_fit's sums of its np = XS_N - 1 pair means less z0 (the window's first mean): from the
 * slid integers where i1q's run covers the window (xs_pairs), else one after the other. */
static inline void pair_sums(const torsio_detector *det, int np, double z0, double *s0, double *s1,
                             double *s2)
{
    if (np == XS_N - 1 && xs_pairs(&det->xs[0], det->mq, det->m_i, s0, s1, s2))
        return;
    for (int k = 0; k < np; k++) {
        const double y = mean_at(det, k, 1) - z0;
        *s0 += y;
        *s1 += k * y;
        *s2 += y * y;
    }
}

/* The pair means' fit over the baseline (SLIP_PAIR_FRAC, above): 1 returned, with |i1q|'s drop of
 * the newest pair mean below the fit extrapolated to it in *dq and sqrt 2 x the fit's residual in
 * *rq, when that residual is under SLIP_PAIR_FRAC of the means' own rq (a line near the means'
 * Nyquist rate), else 0 and nothing written. z0: the means' offset (the oldest mean). */
static int pair_fit(const torsio_detector *det, int nb, double z0, double *dq, double *rq)
{
    const int np = nb - 1; /* the pairs of the baseline's means */
    double s0 = 0.0, s1 = 0.0, s2 = 0.0;
    pair_sums(det, np, z0, &s0, &s1, &s2);
    double a, b;
    const double r = sqrt(2.0) * line_fit(np, s0, s1, s2, &a, &b);
    if (!(r < SLIP_PAIR_FRAC * *rq))
        return 0;
    const double pred = z0 + a + b * (SLIP_HIST - 2), now = mean_at(det, SLIP_HIST - 2, 1);
    *dq = pred < 0.0 ? now - pred : pred - now;
    *rq = r;
    return 1;
}

/* The smoothed mean at ring index i from the SLIP_SMOOTH means up to it. */
static void smooth_at(torsio_detector *det, int i)
{
    double su = 0.0;
    for (int k = 0; k < SLIP_SMOOTH; k++)
        su += det->mq[(i + SLIP_HIST - k) & (SLIP_HIST - 1)];
    det->mu[i] = (float)(su / SLIP_SMOOTH);
}

/* A gap (round 10): the means a gap reached (its held samples and the decimator's memory of
 * them) are no baseline. A gap of at most SLIP_GAP_BRIDGE means is bridged, once the first clean
 * mean after it is in, by the straight line from the last clean mean before it to that one (i1q
 * and i1d; the smoothed means over it recomputed), and the decision goes on from there; a longer
 * one holds the decision until it has left the window, as every gap did before (round 9: a 4 ms
 * gap 0.45 s before a slip's sag hid the slip; issue 7: a gap holds decisions over the gap).
 * Returns 1 while the decision holds. */
static int gap_hold(torsio_detector *det, int i)
{
    const int64_t span = (int64_t)det->mper * det->D;
    if (det->last_bad >= 0 && det->pos - det->last_bad < span + det->trust_in) {
        det->gap_m++;
        return 1;
    }
    if (det->gap_m > 0) {
        const int n = det->gap_m;
        det->gap_m = 0;
        if (n <= SLIP_GAP_BRIDGE && det->m_n > n + 1) {
            const int j0 = (i + SLIP_HIST - n - 1) % SLIP_HIST; /* the last clean mean before */
            const double q0 = det->mq[j0], q1 = det->mq[i], d0 = det->mdd[j0], d1 = det->mdd[i];
            for (int k = 1; k <= n; k++) {
                const double u = (double)k / (n + 1);
                det->mq[(j0 + k) % SLIP_HIST] = (float)(q0 + u * (q1 - q0));
                det->mdd[(j0 + k) % SLIP_HIST] = (float)(d0 + u * (d1 - d0));
            }
            for (int k = 1; k <= n + 1; k++) /* the current mean too */
                smooth_at(det, (j0 + k) % SLIP_HIST);
        } else {
            det->slip_hold_to =
                det->pos + (int64_t)(SLIP_HIST + SLIP_SMOOTH - 1) * span + det->trust_in;
        }
    }
    return det->pos < det->slip_hold_to;
}

/* The loop-open runaway (SLIP_RUN_*, above): 1 at the 10 ms mean when |i1q| has stayed down
 * after a fast fall longer than the protection's cycle takes to bring it back. Runs from the
 * first mean on (the slip baseline's window need not be full). */
static int runaway_cue(torsio_detector *det)
{
    const double a = fabs((double)det->mq[(det->m_i + SLIP_HIST - 1) % SLIP_HIST]);
    const double bound = fmax(det->run_bm[0], det->run_bm[1]); /* >= the older 20 means' */
    if (det->run_bn == SLIP_RUN_PEAK) {
        det->run_bm[1] = det->run_bm[0];
        det->run_bm[0] = 0.0;
        det->run_bn = 0;
    }
    det->run_bm[0] = fmax(det->run_bm[0], a);
    det->run_bn++;
    if (det->run_st == RUN_IDLE && !(bound - a >= det->loop_sag_A))
        return 0; /* no fall from the older means can reach loop_sag_A */
    const torsio_drive *dr = &det->drive;
    const double kt = torsio_drive_torque_const(dr);                           /* N m per A */
    const double tm = (double)det->mper * det->D / det->fs;                    /* one mean [s] */
    const double up = dr->as_ramp_up > 0.0 ? dr->as_ramp_up : dr->demand_ramp; /* [N m/s] */
    if (!(kt > 0.0 && dr->demand_ramp > 0.0 && up > 0.0 && tm > 0.0) || det->m_n < 2) {
        det->run_st = RUN_IDLE;
        return 0;
    }
    const int n = det->m_n < SLIP_HIST ? (int)det->m_n : SLIP_HIST; /* means in the ring */
    /* |i1q|'s mean k means before the newest */
#define RUN_A(k) fabs((double)det->mq[(det->m_i + 2 * SLIP_HIST - 1 - (k)) % SLIP_HIST])
    if (det->run_st == RUN_IDLE) {
        /* a fall from the highest of the last SLIP_RUN_PEAK means by more than a closed loop's
         * sag in a slip (det_plan.c loop_sag_A) */
        const int K = SLIP_RUN_PEAK < n - 1 ? SLIP_RUN_PEAK : n - 1;
        const int j0 = (det->m_i + SLIP_HIST - 1 - K) % SLIP_HIST, j1 = j0 + K;
        float hi = det->mq[j0], lo = hi; /* the means 1 .. K back, in at most two runs */
        for (int j = j0; j < (j1 < SLIP_HIST ? j1 : SLIP_HIST); j++)
            hi = fmaxf(hi, det->mq[j]), lo = fminf(lo, det->mq[j]);
        for (int j = 0; j < j1 - SLIP_HIST; j++)
            hi = fmaxf(hi, det->mq[j]), lo = fminf(lo, det->mq[j]);
        const double pk = fmax((double)hi, -(double)lo); /* the largest |i1q| */
        if (!(pk - a >= det->loop_sag_A))
            return 0;
        det->run_st = RUN_FALL;
        det->run_pk = pk;
        det->run_bot = a;
        det->run_age = 0;
        det->run_steep = 0.0;
        det->run_reb = 0.0;
    }
    if (det->run_st == RUN_FALL) {
        if (n > 3)
            det->run_steep = fmax(det->run_steep, RUN_A(3) - a);
        if (a < det->run_bot) {
            det->run_bot = a;
            det->run_age = 0;
        } else if (++det->run_age >= 3) {
            /* settled (no new low for three means): the fall's 10-90 % span and its steepest
             * three means against the demand ramp's */
            const double d = det->run_pk - det->run_bot;
            int k90 = -1, k10 = -1;
            for (int k = det->run_age; k < n && k10 < 0; k++) {
                if (k90 < 0 && RUN_A(k) >= det->run_pk - 0.9 * d)
                    k90 = k;
                if (RUN_A(k) >= det->run_pk - 0.1 * d)
                    k10 = k;
            }
            const double dem = 3.0 * tm * dr->demand_ramp / kt;
            const int fast = k10 > 0 && k90 > 0 && k10 - k90 >= SLIP_RUN_SPAN &&
                             det->run_steep >= SLIP_RUN_RATE * dem;
            det->run_st = fast ? RUN_FALLEN : RUN_IDLE;
            det->run_age = 0;
            /* early in the record (SLIP_FALL_EARLY, above) and deep (SLIP_FALL_DEEP): the
             * protection's fall is the context of a slip episode the cues could not read */
            if (fast && det->ndec >= det->warm_dec && det->m_n < SLIP_HIST + SLIP_FALL_EARLY &&
                d >= SLIP_FALL_DEEP * det->run_pk)
                det->slip_fall_until = det->pos + (int64_t)(SLIP_CTX_S * det->fs);
            /* deep, and shedding SLIP_FALL_TQ of M_max at the protection's rate: evidence at
             * any time (slipb21, above) */
            if (fast && det->ndec >= det->warm_dec && d >= SLIP_FALL_DEEP * det->run_pk &&
                dr->as_ramp_down > 0.0 && dr->M_max > 0.0) {
                /* the 10 % and 90 % crossings between the means (a ramp stays a ramp in them);
                 * fast: k90 >= 1 and k10 > k90 */
                const double l10 = det->run_pk - 0.1 * d, l90 = det->run_pk - 0.9 * d;
                const double a10 = RUN_A(k10), b10 = RUN_A(k10 - 1), a90 = RUN_A(k90),
                             b90 = RUN_A(k90 - 1);
                const double x10 = k10 - (a10 > b10 ? (a10 - l10) / (a10 - b10) : 0.0);
                const double x90 = k90 - (a90 > b90 ? (a90 - l90) / (a90 - b90) : 0.0);
                if ((x10 - x90) * tm / 0.8 * dr->as_ramp_down >= SLIP_FALL_TQ * dr->M_max)
                    return 1;
            }
        }
        return 0;
    }
    /* fallen: back by half the fall, or (after the protection's hold) rising over the last
     * SLIP_RUN_PEAK means at SLIP_RUN_UP of the protection's ramp up, ends it: the protection's
     * cycle or the command back */
    const double d = det->run_pk - det->run_bot;
    double s0 = 0.0, s1 = 0.0, ra, rb;
    const int nr = SLIP_RUN_PEAK < n ? SLIP_RUN_PEAK : n;
    for (int k = 0; k < nr; k++) {
        s0 += RUN_A(nr - 1 - k) - a;
        s1 += k * (RUN_A(nr - 1 - k) - a);
    }
    (void)line_fit(nr, s0, s1, 0.0, &ra, &rb);
    if (a >= det->run_pk - 0.5 * d ||
        (det->run_age * tm >= dr->as_hold && rb >= SLIP_RUN_UP * tm * up / kt)) {
        det->run_st = RUN_IDLE;
        return 0;
    }
    if (det->run_age * tm <= dr->as_hold) /* the rise within the hold after the deepest */
        det->run_reb = fmax(det->run_reb, a - det->run_bot);
    if (a < det->run_bot) { /* still falling (the protection's ramp down after a sag, or the
                               runaway deepening): the return is timed from the deepest */
        det->run_bot = a;
        det->run_age = 0;
    }
    /* not back within SLIP_RUN_RET x the protection's time to regain half the fall (its hold,
     * then half the fall at its ramp up), and risen within the hold by more than the closed loop
     * moves at a held reference (SLIP_RUN_REB): evidence once, the state then waits for the
     * return; without that rise the reference held (a command): no evidence */
    if (det->run_st == RUN_FALLEN &&
        ++det->run_age * tm >= SLIP_RUN_RET * (dr->as_hold + 0.5 * d * kt / up)) {
        det->run_st = det->run_reb >= SLIP_RUN_REB ? RUN_OPEN : RUN_IDLE;
        return det->run_st == RUN_OPEN;
    }
    return 0;
#undef RUN_A
}

/* Slip evidence and the flag (every path of det_decide_mean ends here). */
static void slip_flag(torsio_detector *det, outbuf *o, int cue, int evidence)
{
    det->slip_cue_cnt = cue ? det->slip_cue_cnt + 1 : 0;
    if (det->slip_cue_cnt == 1)
        det->slip_onset = det->pos - (int64_t)(0.05 * det->fs);
    flagstate *fs = &det->fl[TORSIO_EV_SLIP - 1];
    if ((evidence || det->slip_cue_cnt >= 3) && det->ndec >= det->warm_dec)
        det->slip_last_evidence = det->pos;
    if (!fs->up) {
        if (det->slip_last_evidence >= 0 &&
            (double)(det->pos - det->slip_last_evidence) < det->fs * 0.02)
            det_raise(det, o, TORSIO_EV_SLIP, det->slip_onset > 0 ? det->slip_onset : det->pos,
                      0.0);
    } else if (det->pos - det->slip_last_evidence > (int64_t)(0.5 * det->fs)) {
        det_clear(det, o, TORSIO_EV_SLIP);
    }
}

void det_decide_mean(torsio_detector *det, outbuf *o, double mq, double md)
{
    int i = det->m_i;
    xs_enter(&det->xs[0], det->mq, i, det->m_n);
    xs_enter(&det->xs[1], det->mu, i, det->m_n);
    if (det->nch > 1) /* i1d's sums are read only with i1d (below); nch is fixed at create */
        xs_enter(&det->xs[2], det->mdd, i, det->m_n);
    det->mq[i] = (float)mq;
    det->mdd[i] = (float)md;
    smooth_at(det, i);
    const int hold = gap_hold(det, i);
    det->m_i = (i + 1) & (SLIP_HIST - 1);
    det->m_n++;
    det->track.slip_stat = 0.0;
    if (hold) {
        /* the means a gap reached: nothing in range, no dip (the histories keep their time) */
        det->bend_cnt = 0;
        det->ramp_cnt = 0;
        det->slip_q_cnt = 0;
        det->lev_d = 0.0;
        det->run_st = RUN_IDLE;
        if (det->m_n >= SLIP_HIST && det->ndec >= DEC_K) {
            push_front(det->drop_prev, N_DROP, 0.0);
            push_front(det->du_prev, N_DU, 0.0);
        }
        return;
    }
    const int cue_w = det->ndec >= DEC_K && runaway_cue(det);
    if (det->m_n < SLIP_HIST || det->ndec < DEC_K) {
        if (cue_w || det->fl[TORSIO_EV_SLIP - 1].up)
            slip_flag(det, o, cue_w, cue_w);
        return;
    }
    /* linear fit over the older part of the window, extrapolated to now */
    int nb = SLIP_HIST - SLIP_RECENT;
    double dq = 0.0, dd = 0.0, rq = 0.0, du = 0.0, ru = 0.0, lq = 0.0, bu = 0.0, sq = 1.0;
    double pq = 0.0, bq = 0.0; /* i1q's prediction for now and its slope per mean */
    const int bend_ok = det->m_n >= SLIP_HIST + SLIP_SMOOTH - 1;
    /* the fits of i1q, i1d and the smoothed i1q: each channel's sums in their own order, one sum
     * per channel per mean */
    const float *mc[3] = {det->mq, det->mdd, det->mu};
    double y0[3], sy[3] = {0, 0, 0}, sty[3] = {0, 0, 0}, syy[3] = {0, 0, 0};
    for (int c = 0; c < 3; c++)
        y0[c] = mc[c][det->m_i];
    const int ns = SLIP_SHORT, k0s = nb - ns; /* the short fit: means k0s .. nb - 1 */
    double sy2[3] = {0, 0, 0}, sty2[3] = {0, 0, 0}, syy2[3] = {0, 0, 0};
    double sdq = 0.0, ylast; /* the baseline's increments of i1q: sum of squares, sum */
    /* the slip cues' context: after evidence, the protection's ramp down seen within it, or a
     * protection's fall early in the record (SLIP_FALL_EARLY), which only evidence extends */
    const int ctx_ev = det_slip_context(det) || det->pos < det->slip_cmd_until;
    const int slip_ctx = ctx_ev || det->pos < det->slip_fall_until;
    {
        /* i1q and the smoothed i1q side by side in two double lanes (each lane's sums in the
         * same order as one channel at a time, so the same bits; or the exact sums where the
         * window allows them, the same bits again); the short fit's sums only within slip
         * context (where they are read), i1d's only when it is in use */
        v2df s1, st1, ss1;
        (void)long_sums(det, &s1, &st1, &ss1, &sdq, &ylast);
        sy[0] = s1[0], sty[0] = st1[0], syy[0] = ss1[0];
        sy[2] = s1[1], sty[2] = st1[1], syy[2] = ss1[1];
        if (slip_ctx) {
            v2df s2, st2, ss2;
            (void)fit_sums(det, (det->m_i + k0s) & (SLIP_HIST - 1), ns, &s2, &st2, &ss2, NULL);
            sy2[0] = s2[0], sty2[0] = st2[0], syy2[0] = ss2[0];
            sy2[2] = s2[1], sty2[2] = st2[1], syy2[2] = ss2[1];
        }
        if (det->nch > 1 &&
            !xs_sums(&det->xs[2], det->mdd, det->m_i, &sy[1], &sty[1], &syy[1], NULL)) {
            int j = det->m_i;
            for (int k = 0; k < nb; k++) {
                double y_1 = det->mdd[j] - y0[1];
                sy[1] += y_1;
                sty[1] += k * y_1;
                syy[1] += y_1 * y_1;
                if (++j == SLIP_HIST)
                    j = 0;
            }
        }
    }
    for (int c = 0; c < det->nch + bend_ok; c++) {
        const int ch = c < det->nch ? c : 2; /* 0: i1q, 1: i1d, 2: smoothed i1q */
        const float *m = mc[ch];
        double a, b, res = line_fit(nb, sy[ch], sty[ch], syy[ch], &a, &b);
        double pred = y0[ch] + a + b * (SLIP_HIST - 1), slope = b;
        double now = m[(det->m_i + SLIP_HIST - 1) & (SLIP_HIST - 1)];
        if (ch != 1 && slip_ctx) {
            /* the short fit (SLIP_SHORT, above), taken when its prediction is the surer */
            const double xl = 0.5 * (nb - 1), sxl = nb * (nb * (double)nb - 1.0) / 12.0,
                         pl = SLIP_HIST - 1 - xl;
            const double xs = 0.5 * (ns - 1), sxs = ns * (ns * (double)ns - 1.0) / 12.0,
                         ps = SLIP_HIST - 1 - k0s - xs;
            const double sel = sqrt(1.0 + 1.0 / nb + pl * pl / sxl),
                         ses = sqrt(1.0 + 1.0 / ns + ps * ps / sxs);
            double a2, b2, res2 = line_fit(ns, sy2[ch], sty2[ch], syy2[ch], &a2, &b2);
            double ul = res * sqrt(nb / (nb - 2.0)) * sel, us = res2 * sqrt(ns / (ns - 2.0)) * ses;
            if (us < ul) {
                pred = y0[ch] + a2 + b2 * (SLIP_HIST - 1 - k0s);
                slope = b2;
                res = us / sel * sqrt((nb - 2.0) / nb); /* as the long fit's residual: same scale */
            }
        }
        if (ch == 0) {
            /* |i1q|'s drop: in braking (i1q < 0) the lagging speed makes the same sag towards
             * zero, i1q rising (docs/model.md §4 with the rotor decelerating) */
            dq = pred < 0.0 ? now - pred : pred - now;
            pq = pred;
            bq = slope;
            rq = res;
            lq = fabs(pred);
            sq = pred < 0.0 ? -1.0 : 1.0;
        } else if (ch == 1) {
            dd = now - pred;
        } else {
            bu = b; /* the smoothed baseline's slope per mean (the levelled trend dip, below) */
            du = pred < 0.0 ? now - pred : pred - now; /* |i1q|'s drop, as dq */
            ru = res * sqrt(nb / (nb - 2.0));          /* unbiased: two parameters fitted */
        }
    }
    /* [A]: docs/model.md §4 gives ~5 A and ~26 A for a slip; the adhesion drop without slip
     * (Level 1 -> 0.5 in the seed scenario) moves i1q by ~4 A and i1d by ~14 A */
    const double q_lo = 4.5, q_hi = 20.0, d_lo = 20.0;
    /* the level cue's statistic over quiet running (SLIP_WANDER_*, above): the running
     * SLIP_WANDER_P quantile of |dq| / max(rq, q_lo / 8) over its value for white means,
     * z_p sep sqrt(n / (n - 2)) (z_p the standard normal's two-sided quantile); a drop enters it
     * N_DROP means late, when it leaves the drop history */
    const double z_white = /* of constants only (XS_N = nb): folded at compile time */
        SLIP_WANDER_ZP *
        sqrt(1.0 + 1.0 / XS_N +
             (SLIP_HIST - 1 - 0.5 * (XS_N - 1)) * (SLIP_HIST - 1 - 0.5 * (XS_N - 1)) /
                 (XS_N * (XS_N * (double)XS_N - 1.0) / 12.0)) *
        sqrt(XS_N / (XS_N - 2.0));
    const double z_wan = det->wander_z > z_white ? det->wander_z / z_white : 1.0;
    const double dq_old = det->drop_prev[N_DROP - 1]; /* N_DROP means ago, leaving the history */
    if (!slip_ctx && fabs(dq_old) <= q_hi) {
        if (det->wander_z <= 0.0)
            det->wander_z = z_white;
        det->wander_z *= fabs(dq_old) > det->wander_z * fmax(rq, q_lo / 8.0)
                             ? 1.0 + SLIP_WANDER_P / (1.0 - SLIP_WANDER_P) / SLIP_WANDER_N
                             : 1.0 - 1.0 / SLIP_WANDER_N;
    }
    /* outside slip context, a line near the means' Nyquist rate that lifts the level cue's
     * 8 x residual over its smallest drop: the drop (which every cue reads from here on) and
     * its noise from the pair means (SLIP_PAIR_FRAC, above) */
    const int pair = !slip_ctx && 8.0 * rq > q_lo && pair_fit(det, nb, y0[0], &dq, &rq);
    /* the noise of one increment of the means (SLIP_INC_Z, above), from the baseline's own
     * increments about their mean: sqrt 2 x the residual for independent means, more when a line
     * near the means' Nyquist rate makes them alternate (round 7); on pair means, in which that
     * line cancels, sqrt 2 x their residual */
    const double minc = ylast / (nb - 1.0);
    const double s_inc =
        pair ? sqrt(2.0) * rq
             : fmax(sqrt(2.0) * rq, sqrt(fmax(0.0, sdq / (nb - 1.0) - minc * minc)));
    /* shift the drop history (newest first) */
    push_front(det->drop_prev, N_DROP, dq);
    /* the drop must stand out of a quiet trend (8 x its rms residual: after an adhesion change
     * without slip the drive rings for a second with a few A), and with i1d given the flux-angle
     * error must show it too; |i1q| must be over q_hi (a drop of |i1q| is at most |i1q|: near zero
     * there is no tractive effort to lose, and i1q's sign, which sets the drop's, can flip within
     * the window) */
    /* the baseline's own extrapolation error at the cue's horizon (SLIP_EXT_N, above): the older
     * part of the baseline fitted, the newest SLIP_EXT_N of its means predicted SLIP_RECENT and
     * fewer means past that fit, as the cue predicts now (only for a drop the residual lets
     * through) */
    double e_x = 0.0;
    if (dq >= fmax(q_lo, 8.0 * rq) && dq <= q_hi) {
        const int nh = nb - SLIP_RECENT;
        double s0 = 0.0, s1 = 0.0;
        for (int k = 0; k < nh; k++) {
            const double y = mean_at(det, k, pair) - y0[0];
            s0 += y;
            s1 += k * y;
        }
        double ah, bh;
        (void)line_fit(nh, s0, s1, 0.0, &ah, &bh);
        double e2 = 0.0;
        for (int k = nb - SLIP_EXT_N; k < nb; k++) {
            const double e = mean_at(det, k, pair) - y0[0] - (ah + bh * k);
            e2 += e * e;
        }
        /* white means of standard deviation s give that rms error s sqrt(1 + 1/nh + (k - xh)^2 /
         * Sxx) averaged over the predicted means: the noise the extrapolation shows */
        const double xh = 0.5 * (nh - 1), sxh = nh * (nh * (double)nh - 1.0) / 12.0;
        double g2 = 0.0;
        for (int k = nb - SLIP_EXT_N; k < nb; k++)
            g2 += 1.0 + 1.0 / nh + (k - xh) * (k - xh) / sxh;
        e_x = sqrt(e2 / g2);
    }
    /* the threshold scaled by the wander's quantile where it exceeds white means' (not on pair
     * means: the plain means' ratio carries the line they cancel) */
    int level_q = dq >= fmax(q_lo, 8.0 * fmax(rq, e_x)) * (pair ? 1.0 : z_wan) && dq <= q_hi &&
                  rq < 1.5 && lq >= q_hi && (det->nch < 2 || dd >= 0.4 * d_lo);
    if (dq < 0.3 * q_lo)
        det->drop_ep = 0;
    int cue_q = 0;
    if (level_q) {
        det->slip_q_cnt++;
        /* From 20 to 60 ms into the drop: its rise from 10 % to 90 % must span at least two
         * 10 ms means (a commanded step through a ~150 Hz current loop settles within one; the
         * slip dip of the lagging speed feed-forward takes 20-100 ms, docs/model.md §4), and it
         * must level off or pass its inflection (the end of a commanded ramp leaves a drop against
         * the extrapolated trend that keeps growing at the ramp's rate). */
        if (det->slip_q_cnt >= 2 && det->slip_q_cnt <= 6 && det->drop_ep == 0) {
            /* The rise is read on the raw means against the baseline the drop is measured from
             * now (slip22), not from the drop history, whose older entries each stand against
             * the baseline of their own time: a commanded step made while an earlier step still
             * lay in the fit (its residual over the cue's bound) entered the cue 15-20 means
             * late, when that step left the window, and the history's drift as the fit settled
             * read as a slip's gradual rise (ctl22_quiet 000003: a 16 A step of a power-limited
             * command at 49.03 s raised a slip at 49.25 s, and the slip context it opened let
             * the protection's cycling raise five more). Against the present line the same step
             * rises within one or two means, 20 means back. On pair means the history stays. */
            double rr[N_DROP];
            for (int j = 0; j < N_DROP; j++) {
                const double y = det->mq[(det->m_i + SLIP_HIST - 1 - j) & (SLIP_HIST - 1)];
                rr[j] = pair ? det->drop_prev[j] : sq * (pq - bq * j - y);
            }
            int j10, j90;
            rise_span(rr, dq, &j10, &j90);
            /* levelling: the last 10 ms added little, both absolutely and against the mean rate
             * of the rise (a ramp's end keeps its rate, so it never passes) */
            double inc = dq - rr[1];
            double rate = j10 > 0 ? (dq - rr[j10]) / j10 : dq;
            int level_off = inc < fmin(0.2 * dq, 2.0) && inc < 0.3 * rate;
            /* or past its inflection: the growth halved against the largest increment of the
             * rise, by more than SLIP_INC_Z standard deviations of one increment of the means
             * (sqrt 2 x the fit residual). Neither a ramp's end nor a ramp down's start slows:
             * their increments stay at the ramp's rate. The slip's sag does, one or two means
             * before it levels off (the adhesion force's drop and the speed lag shape it). */
            double imax = 0.0;
            for (int j = 0; j < j10 && j < N_DROP - 1; j++)
                imax = fmax(imax, rr[j] - rr[j + 1]);
            level_off =
                level_off || (inc <= SLIP_INC_FRAC * imax && imax - inc >= SLIP_INC_Z * s_inc);
            if (j10 - j90 >= (pair ? SLIP_PAIR_RISE : 2) && level_off)
                det->drop_ep = 1;
            else if (det->slip_q_cnt == 6)
                det->drop_ep = 2;
        }
        cue_q = det->drop_ep == 1;
    } else {
        det->slip_q_cnt = 0;
    }
    /* the return test (SLIP_RET_*, above): the peak of a drop the level cue took in range from the
     * trend, then the means until it comes back, SLIP_RET_MEANS at most */
    int cue_r = 0;
    /* the noise of one mean from the noise model (white: the input's two-sided PSD over the
     * mean's length), the larger of the wideband floor and the last block's probes, which see a
     * step in broadband noise within a block */
    const double s_in = fmax(det->S_in, det->pn_per_S > 0.0 ? det->pn_blk / det->pn_per_S : 0.0);
    double s_mean = sqrt(s_in * det->fs / ((double)det->mper * det->D));
    if (level_q && det->slip_q_cnt == 1) {
        int from = 0;
        for (int j = 1; j <= 8; j++)
            from |= det->drop_prev[j] < 0.1 * dq;
        /* the noise the drop stands out of: the drop history's rms 30-100 ms before (the rise
         * itself spans the newest one or two means). The fit residual rq is a 0.44 s average and
         * lags a step up in broadband noise, which makes single means jump by several A: a
         * return is slip evidence only against the noise of the means just before. */
        double s2 = 0.0;
        for (int j = 3; j <= 10; j++)
            s2 += det->drop_prev[j] * det->drop_prev[j];
        det->ret_s = sqrt(s2 / 8.0);
        det->ret_v = det->m_var;
        s_mean = fmax(s_mean, sqrt(det->ret_v / det->mper));
        /* as the level cue stands out of 8 x the fit residual, the return test's drop stands
         * out of 8 x the noise of one mean as well */
        det->ret_pk = from && dq >= 8.0 * s_mean ? dq : 0.0;
        det->ret_age = 0;
    } else if (level_q && det->ret_pk > 0.0 && dq >= det->ret_pk) {
        det->ret_pk = dq;
        det->ret_age = 0;
        det->ret_v = fmax(det->ret_v, det->m_var);
    } else if (det->ret_pk > 0.0) {
        det->ret_age++;
        /* and the noise the means show now: the largest variance of yq within a mean since the
         * drop began, over the mean's length (white within the decimated band; a sag moves i1q
         * by well under its noise within 10 ms, a step up in broadband noise at once) */
        det->ret_v = fmax(det->ret_v, det->m_var);
        s_mean = fmax(s_mean, sqrt(det->ret_v / det->mper));
        if (dq > q_hi || rq >= 1.5 || det->ret_age > SLIP_RET_MEANS) {
            det->ret_pk = 0.0;
        } else if (dq <= (1.0 - SLIP_RET_FRAC) * det->ret_pk &&
                   det->ret_pk - dq >= SLIP_RET_Z * sqrt(2.0) *
                                           fmax(s_mean, slip_ctx ? rq : fmax(rq, det->ret_s))) {
            cue_r = 1;
            det->ret_pk = 0.0;
        }
    }
    int cue_d = det->nch > 1 && dd >= d_lo && dd <= 120.0;
    /* trend dip: the prediction's standard error at SLIP_RECENT means past the fit window, from
     * the residual (1 + 1/n + (x - mean x)^2 / Sxx) */
    double thr_b = SLIP_DMIN, sep = 1.0;
    if (bend_ok) {
        const double xm = 0.5 * (nb - 1), sxx = nb * (nb * (double)nb - 1.0) / 12.0,
                     xp = SLIP_HIST - 1 - xm;
        sep = sqrt(1.0 + 1.0 / nb + xp * xp / sxx);
        thr_b = fmax(SLIP_Z * ru * sep, SLIP_DMIN);
    }
    /* the dip must also be one the lagging speed can make: at most q_hi, as the level cue's drop.
     * A larger one is the current loop following a falling reference, the protection's ramp
     * down (the fast protection cycles on micro-slips of 0.5 m/s short of the adhesion peak; its
     * ramp down drops i1q by hundreds of A in 50 ms): no slip evidence, but the protection is
     * still cycling, and its ramp down, hold and ramp up are slip context as after evidence */
    const int cmd_b = bend_ok && ctx_ev && du > q_hi && du >= thr_b;
    if (cmd_b && det->ndec >= det->warm_dec)
        det->slip_cmd_until = det->pos + (int64_t)(SLIP_CTX_S * det->fs);
    det->bend_cnt = bend_ok && du >= thr_b && du <= q_hi ? det->bend_cnt + 1 : 0;
    /* only within SLIP_CTX_S of slip evidence (the protection's ramp down, hold and ramp up,
     * when the wheels re-slip): outside it a commanded ramp's end or a slow commanded ramp down
     * gives the same dip against the extrapolated trend, and the trend-dip cue cannot tell a
     * corner of the command from the start of a sag yet */
    int cue_b = slip_ctx && det->bend_cnt >= SLIP_NB;
    /* the levelled dip's threshold, which the dip on a running ramp shares: SLIP_Z x the larger of
     * the fit's and the noise model's standard error of the smoothed prediction, at least thr_b */
    const double thr_lev = fmax(thr_b, SLIP_Z * s_mean / sqrt((double)SLIP_SMOOTH) * sep);
    /* outside slip context, a levelled dip from a flat baseline (SLIP_LEV_AGE, above) */
    int cue_l = 0;
    if (!slip_ctx && bend_ok && det->bend_cnt >= SLIP_NB && du <= q_hi && lq >= q_hi &&
        fabs(bu) * (SLIP_RECENT + SLIP_SMOOTH) < du) {
        const double inc = du - det->du_prev[0];
        double imax = inc;
        for (int k = 0; k < N_DU - 1; k++)
            imax = fmax(imax, det->du_prev[k] - det->du_prev[k + 1]);
        /* the raw drop's rise to the level the smoothed dip has */
        int j10, j90;
        rise_span(det->drop_prev, du, &j10, &j90);
        cue_l = inc <= SLIP_INC_FRAC * imax && imax - inc >= SLIP_INC_Z * sqrt(2.0) * ru &&
                j10 - j90 >= 3 && j10 <= SLIP_LEV_AGE &&
                fmin(dq, det->drop_prev[1]) >= (1.0 - SLIP_RET_FRAC) * du && du >= thr_lev;
    }
    /* outside slip context, a sag on a ramp up of |i1q| that is still running (SLIP_RAMP_*, above) */
    int cue_s = 0;
    if (!slip_ctx && bend_ok && lq >= q_hi && du <= q_hi && du >= thr_lev) {
        /* over the levelled dip's threshold (SLIP_Z x the larger of the fit's and the noise
         * model's standard error of the smoothed prediction), on a ramp: |i1q|'s baseline growth
         * per mean g, steep enough that half of it is SLIP_INC_Z standard deviations of one
         * increment, and each of the newest SLIP_RAMP_SPAN means rose by more than half of it
         * (the ramp runs: its end stops within one or two) */
        const double g = sq * bu;
        int running = g >= 2.0 * SLIP_INC_Z * s_inc;
        for (int k = 0; running && k < SLIP_RAMP_SPAN; k++) {
            const int j = (det->m_i + SLIP_HIST - 1 - k) % SLIP_HIST;
            running = sq * (det->mq[j] - det->mq[(j + SLIP_HIST - 1) % SLIP_HIST]) >= 0.5 * g;
        }
        det->ramp_cnt = running ? det->ramp_cnt + 1 : 0;
        cue_s = det->ramp_cnt >= SLIP_NB && dq >= (1.0 - SLIP_RET_FRAC) * du;
    } else {
        det->ramp_cnt = 0;
    }
    /* the hold (SLIP_LEV_HOLD, SLIP_LEV_WAIT, above): a levelled dip waits until the raw drop has
     * stayed at its level for SLIP_LEV_HOLD more means, or, once it has fallen under it (the
     * ring's trough), until the next bump is as high as the dip's within SLIP_LEV_WAIT */
    const int fresh = cue_l; /* a levelled dip at this mean */
    int start = fresh && det->lev_d <= 0.0;
    cue_l = 0;
    if (det->lev_d > 0.0) {
        const int live = !slip_ctx && lq >= q_hi && dq <= q_hi;
        const int at = dq >= (1.0 - SLIP_RET_FRAC) * det->lev_d, trough = det->lev_tr;
        if (!trough && at) {
            det->lev_pk = fmax(det->lev_pk, dq);
            cue_l = ++det->lev_n >= SLIP_LEV_HOLD;
        } else {
            det->lev_tr = 1;
            cue_l = dq >= det->lev_pk;
        }
        cue_l = cue_l && live;
        /* past the trough, a new levelled dip takes the pending one's place (as without it) */
        start = trough && fresh && !cue_l;
        if (!live || cue_l || start || ++det->lev_age >= SLIP_LEV_WAIT)
            det->lev_d = 0.0;
    }
    if (start) {
        det->lev_d = du;
        det->lev_n = 0;
        det->lev_age = 0;
        det->lev_tr = 0;
        det->lev_pk = 0.0; /* the bump's largest raw drop since its rise began */
        for (int k = 0; k <= SLIP_LEV_AGE && k < N_DROP; k++)
            det->lev_pk = fmax(det->lev_pk, det->drop_prev[k]);
    }
    push_front(det->du_prev, N_DU, bend_ok ? du : 0.0);
    /* the stator frequency's cue (det_fslip.c, phase7): only with f1 given */
    const int cue_f = det_fslip_now(det);
    det->track.slip_stat = fmax(fmax(fmax(dq / q_lo, det->nch > 1 ? dd / d_lo : 0.0),
                                     bend_ok && slip_ctx ? du / thr_b : 0.0),
                                det->fsl_ratio);
    int cue = cue_q || cue_r || cue_d || cue_b || cue_l || cue_f || cue_s || cue_w;
    slip_flag(det, o, cue, cue_q || cue_r || cue_b || cue_l || cue_f || cue_s || cue_w);
}
