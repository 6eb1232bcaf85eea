//! Per person: the head model's fit and the per-frame posterior.

use crate::math::wrap_pi;
use crate::meeting::{MeetingMethod, MeetingParams, Seen};
use crate::tracker::HmmParams;
use crate::tracker::hmm::{HmmFilter, sticky};

/// The smallest head-pan scatter a fit may take, degrees.
const MIN_SD_DEG: f64 = 1.0;
/// The largest.
const MAX_SD_DEG: f64 = 45.0;
/// The head's share of a gaze shift is fitted within [`MIN_GAIN`, 1].
const MIN_GAIN: f64 = 0.3;
/// With tilt, the head's share of a shift in pitch within [`MIN_TILT_GAIN`, 1]: a head pitches
/// towards a target below the eyes (a robot or a screen at the table) with some share of the
/// shift, so a matching that gives a low target's looks to a head held level is a wrong one.
/// Real heads take 0.63–0.86 (the VR café, `tests/reference/vr_head_share.py`); attn-sim
/// draws 0.1–0.6. 0.2 was chosen on selection draws 1–60 (against 0, 0.1 and 0.3).
const MIN_TILT_GAIN: f64 = 0.2;
/// `none` is uniform over the person's range of pans widened by this on each side, and at
/// least [`MIN_NONE_RANGE_DEG`] wide.
const NONE_MARGIN_DEG: f64 = 10.0;
const MIN_NONE_RANGE_DEG: f64 = 40.0;
/// With tilt, the smallest tilt scatter of `none`, degrees.
const MIN_NONE_TILT_SD_DEG: f64 = 3.0;
/// EM iterations (at most) and the starting gains of [`MeetingMethod::Model`].
const EM_ITERATIONS: usize = 60;
const START_GAINS: [f64; 4] = [0.4, 0.6, 0.8, 1.0];
/// The level share of `none`: its start, and its bounds `[MIN, 1 − MIN]`.
const START_NONE_LEVEL: f64 = 0.3;
const MIN_NONE_LEVEL: f64 = 0.01;
/// The looks down lie at least this far below the head's mean tilt on the targets: the eyes
/// drop 20° or more to a table, and the head takes a fifth of that or more.
const NONE_DROP_DEG: f64 = 5.0;
/// The pan scatter of the looks down: its start (a table's width in front) and bounds.
const START_NONE_PAN_SD_DEG: f64 = 20.0;
const MIN_NONE_PAN_SD_DEG: f64 = 5.0;
const MAX_NONE_PAN_SD_DEG: f64 = 60.0;
/// The two-part `none` is kept when its looks down lie at least this far from every target
/// ([`down_separation`]), chosen on the selection draws (1.0 against 0, 0.5, 1.5 and 2.0); without
/// the rule, in a meeting of two whose tilt tells little, the person across is split in two.
const MIN_DOWN_SEPARATION: f64 = 1.0;
/// [`plausible`]: how far beyond the targets' span a torso may face, and how far a head may
/// point from the eyes' direction there (a tracker's bias), degrees. Set by reasoning, not by
/// selection: the selection draws never end in an implausible fit, so any value scores alike
/// there (docs/evaluation.md, "Plausible head models").
const TORSO_MARGIN_DEG: f64 = 30.0;
const HEAD_BIAS_DEG: f64 = 10.0;
/// [`MeetingMethod::Gmm`]: a target present in fewer of the person's frames than this share
/// gets no component.
const MIN_PRESENCE: f64 = 0.05;

/// One component of the paper's GMM, matched to a target.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GmmComponent {
    /// Its mean pan, degrees about the person's mean pan.
    pub pan_deg: f64,
    /// Its pan standard deviation, degrees.
    pub pan_sd_deg: f64,
    /// Its mean tilt, degrees (with tilt).
    pub tilt_deg: f64,
    /// Its tilt standard deviation, degrees (with tilt).
    pub tilt_sd_deg: f64,
    /// Its weight.
    pub weight: f64,
}

/// A person's fitted head model (in summary.json).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PersonFit {
    /// The method.
    pub method: MeetingMethod,
    /// Frames with a pose.
    pub frames: usize,
    /// The person's mean head pan, degrees, about the world's up (angles below are about it).
    pub mean_pan_deg: f64,
    /// The head's share of a gaze shift in pan, `g` of `pan = c + g · a` ([`MeetingMethod::Model`]
    /// and [`MeetingMethod::Cone`]).
    pub gain: f64,
    /// `c`, degrees: the head's pan when looking at a target straight ahead of the mean.
    pub offset_deg: f64,
    /// The head's pan scatter about the predicted pan, degrees.
    pub sd_deg: f64,
    /// The tilt model's share (at least 0.2, a head pitches some way towards a target below
    /// the eyes), offset and scatter (with tilt).
    pub tilt_gain: f64,
    /// See `tilt_gain`.
    pub tilt_offset_deg: f64,
    /// See `tilt_gain`.
    pub tilt_sd_deg: f64,
    /// With tilt: the mean and scatter of the head's tilt when looking at nobody, degrees.
    #[serde(default)]
    pub none_tilt_deg: f64,
    /// See `none_tilt_deg`.
    #[serde(default)]
    pub none_tilt_sd_deg: f64,
    /// With tilt: the share of the looks at nobody that are level (away from the group, at
    /// something no target stands for), whose tilt is a target's at the eyes' height
    /// (`tilt_offset_deg`, `tilt_sd_deg`); the rest are the looks down above (0 in models
    /// written before it).
    #[serde(default)]
    pub none_level_share: f64,
    /// With a level share: the mean and scatter of the head's pan when looking down, degrees
    /// (about `mean_pan_deg`; without one, the looks down are uniform in pan).
    #[serde(default)]
    pub none_pan_deg: f64,
    /// See `none_pan_deg`.
    #[serde(default)]
    pub none_pan_sd_deg: f64,
    /// Prior of each target (as [`MeetingResult::names`](crate::meeting::MeetingResult::names);
    /// 0 for the person themself), then of `none`.
    pub priors: Vec<f64>,
    /// [`MeetingMethod::Gmm`]: the component matched to each name (`None`: no component).
    pub components: Vec<Option<GmmComponent>>,
    /// The mean log-likelihood per frame of the fit, nats.
    pub log_likelihood: f64,
}

/// A frame's data in the person's own angles: the head's pan (about the mean pan) and tilt,
/// and each target's (`None`: absent or the person).
#[derive(Clone, Copy)]
struct Frame {
    pan: f64,
    tilt: f64,
    /// The frame's row of [`Data::seen`].
    row: usize,
}

/// The part of the fit the posterior needs, as radians.
#[derive(Debug, Clone, Copy)]
struct Linear {
    gain: f64,
    offset: f64,
    sd: f64,
    tilt_gain: f64,
    tilt_offset: f64,
    tilt_sd: f64,
    none_tilt: f64,
    none_tilt_sd: f64,
    /// The share of `none` that is level (see [`PersonFit::none_level_share`]).
    none_level: f64,
    /// With a level share: the pan of the looks down (they are in front of the person).
    none_pan: f64,
    none_pan_sd: f64,
}

const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_7;

fn ln_normal(x: f64, mean: f64, sd: f64) -> f64 {
    let z = (x - mean) / sd;
    -0.5 * z * z - sd.ln() - LN_SQRT_2PI
}

/// The circular mean of the pans, radians.
fn circular_mean(pans: impl Iterator<Item = f64>) -> f64 {
    let (s, c) = pans.fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
    s.atan2(c)
}

/// Everything the fit and the posterior share.
struct Data {
    frames: Vec<(usize, Frame)>,
    /// `seen[row * names + j]`: target j's azimuth about the mean pan and its elevation.
    seen: Vec<Option<(f64, f64)>>,
    mean_pan: f64,
    names: usize,
    /// ln of the `none` density in pan (uniform over the person's range of pans); with tilt, a
    /// fitted Gaussian in tilt multiplies it (people look down at the table, at notes), or it
    /// is the level part of a two-part `none` ([`ln_none_density`]).
    ln_none: f64,
    tilt: bool,
    /// The direction of the group's centre about the reference, on average (`None` when no
    /// rest direction is given, or none is known at any frame with a pose).
    rest: Option<f64>,
}

impl Data {
    /// The frames with a pose, every `step`-th of them. Pans and azimuths are measured about
    /// the person's mean pan, turned at each frame with `rest` (the direction of the group's
    /// centre, when given): a person who walks round the group turns with it, so that
    /// `pan = c + g · a` holds about where they face at rest; for a seated person `rest` is
    /// constant and the reference is the mean pan.
    fn new(
        head: &[Option<(f64, f64)>],
        seen: &[Seen],
        rest: Option<&[Option<f64>]>,
        names: usize,
        tilt: bool,
        step: usize,
    ) -> Self {
        let mean_pan = circular_mean(head.iter().flatten().map(|h| h.0));
        let rest_at = |f: usize| rest.and_then(|r| r.get(f).copied().flatten());
        let mean_rest =
            circular_mean(head.iter().enumerate().filter(|(_, h)| h.is_some()).filter_map(|(f, _)| rest_at(f)));
        let reference = |f: usize| rest_at(f).map_or(mean_pan, |r| mean_pan + wrap_pi(r - mean_rest));
        let mut rows = Vec::new();
        let frames: Vec<(usize, Frame)> = head
            .iter()
            .enumerate()
            .filter_map(|(f, h)| h.map(|h| (f, h)))
            .step_by(step.max(1))
            .enumerate()
            .map(|(row, (f, (pan, tilt)))| {
                let r = reference(f);
                rows.extend((0..names).map(|j| seen[f].get(j).copied().flatten().map(|(a, e)| (wrap_pi(a - r), e))));
                (f, Frame { pan: wrap_pi(pan - r), tilt, row })
            })
            .collect();
        let range = |v: &mut dyn Iterator<Item = f64>| {
            let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
            ((hi - lo) + 2.0 * NONE_MARGIN_DEG.to_radians()).max(MIN_NONE_RANGE_DEG.to_radians())
        };
        let ln_none = -range(&mut frames.iter().map(|f| f.1.pan)).ln();
        let rested = head.iter().enumerate().any(|(f, h)| h.is_some() && rest_at(f).is_some());
        let rest = rested.then(|| wrap_pi(mean_rest - mean_pan));
        Data { frames, seen: rows, mean_pan, names, ln_none, tilt, rest }
    }

    /// A target's azimuth about the mean pan, and its elevation, as this person sees it.
    fn target(&self, frame: &Frame, j: usize) -> Option<(f64, f64)> {
        self.seen[frame.row * self.names + j]
    }
}

/// The linear model's constants for one pass over the frames: the logs taken once.
struct Prepared {
    ln_priors: Vec<f64>,
    ln_pan: f64,
    ln_tilt: f64,
    ln_none_tilt: f64,
    ln_down: f64,
    ln_level: f64,
}

impl Prepared {
    fn new(m: &Linear, priors: &[f64]) -> Self {
        Prepared {
            ln_priors: priors.iter().map(|p| p.ln()).collect(),
            ln_pan: -m.sd.ln() - LN_SQRT_2PI,
            ln_tilt: -m.tilt_sd.ln() - LN_SQRT_2PI,
            ln_none_tilt: -m.none_tilt_sd.ln() - LN_SQRT_2PI,
            ln_down: (1.0 - m.none_level).max(1e-300).ln(),
            ln_level: m.none_level.max(1e-300).ln(),
        }
    }
}

/// The head model is fitted on at most this many frames, evenly spaced (an hour at 20 Hz is
/// 72,000); the posterior is computed on every frame.
const MAX_FIT_FRAMES: usize = 12_000;

/// Fits the person's head model by `params.method`.
pub(crate) fn fit_person(
    head: &[Option<(f64, f64)>],
    seen: &[Seen],
    rest: &[Option<f64>],
    names: usize,
    params: &MeetingParams,
) -> PersonFit {
    let posed = head.iter().filter(|h| h.is_some()).count();
    let data = Data::new(head, seen, rest_for(params, rest), names, params.tilt, posed.div_ceil(MAX_FIT_FRAMES));
    let mut fit = PersonFit {
        method: params.method,
        frames: data.frames.len(),
        mean_pan_deg: data.mean_pan.to_degrees(),
        gain: 1.0,
        offset_deg: 0.0,
        sd_deg: MAX_SD_DEG,
        tilt_gain: 1.0,
        tilt_offset_deg: 0.0,
        tilt_sd_deg: MAX_SD_DEG,
        none_tilt_deg: 0.0,
        none_tilt_sd_deg: MAX_SD_DEG,
        none_level_share: 0.0,
        none_pan_deg: 0.0,
        none_pan_sd_deg: 0.0,
        priors: vec![0.0; names + 1],
        components: vec![None; names],
        log_likelihood: f64::NAN,
    };
    if data.frames.is_empty() {
        return fit;
    }
    match params.method {
        MeetingMethod::Model | MeetingMethod::Cone => fit_linear(&data, &mut fit),
        MeetingMethod::Gmm => fit_gmm(&data, &mut fit),
    }
    fit
}

/// The rest directions the method uses: the head model's (`model`, `cone`) turns with them;
/// the paper's GMM clusters the head's pan as it is.
fn rest_for<'a>(params: &MeetingParams, rest: &'a [Option<f64>]) -> Option<&'a [Option<f64>]> {
    (params.method != MeetingMethod::Gmm).then_some(rest)
}

fn linear_of(fit: &PersonFit) -> Linear {
    Linear {
        gain: fit.gain,
        offset: fit.offset_deg.to_radians(),
        sd: fit.sd_deg.to_radians(),
        tilt_gain: fit.tilt_gain,
        tilt_offset: fit.tilt_offset_deg.to_radians(),
        tilt_sd: fit.tilt_sd_deg.to_radians(),
        none_tilt: fit.none_tilt_deg.to_radians(),
        none_tilt_sd: fit.none_tilt_sd_deg.to_radians(),
        none_level: fit.none_level_share,
        none_pan: fit.none_pan_deg.to_radians(),
        none_pan_sd: fit.none_pan_sd_deg.to_radians(),
    }
}

/// Weighted least squares of `y = offset + gain · x` over (w, x, y), the gain clamped to
/// `[lo, 1]`; returns (gain, offset, sd) with the sd clamped.
fn weighted_line(sums: &[f64; 6], lo: f64, old: (f64, f64)) -> (f64, f64, f64) {
    let [sw, sx, sxx, sy, sxy, syy] = *sums;
    if sw <= 1e-12 {
        return (old.0.clamp(lo, 1.0), old.1, MAX_SD_DEG.to_radians());
    }
    let det = sw * sxx - sx * sx;
    // without spread in x the gain is not identified (any gain gives the same predictions,
    // the offset taking up the rest): the old one, within the bounds
    let gain = (if det > 1e-12 { (sw * sxy - sx * sy) / det } else { old.0 }).clamp(lo, 1.0);
    let offset = (sy - gain * sx) / sw;
    // Σ w (y − o − g x)², expanded
    let sse = syy - 2.0 * offset * sy - 2.0 * gain * sxy
        + offset * offset * sw
        + 2.0 * offset * gain * sx
        + gain * gain * sxx;
    let sd = (sse.max(0.0) / sw).sqrt().clamp(MIN_SD_DEG.to_radians(), MAX_SD_DEG.to_radians());
    (gain, offset, sd)
}

/// [`MeetingMethod::Model`]: EM over the priors, the line `pan = c + g · a` and the scatter,
/// from several starting lines on pan alone (the best likelihood among the [`plausible`] fits
/// wins: pan identifies the share); then, with tilt, EM from that fit with the tilt's line and
/// `none`'s tilt added, once with `none` uniform in pan and once in two parts (looks down in
/// front, level looks away), the second kept when its looks down stand apart from every target
/// ([`down_separation`]).
fn fit_linear(data: &Data, fit: &mut PersonFit) {
    let n = data.names;
    // the mean azimuth of the targets in front, for the starting offsets
    let (mut sum, mut count) = (0.0, 0usize);
    for (_, f) in &data.frames {
        for j in 0..n {
            if let Some((a, _)) = data.target(f, j)
                && a.abs() < std::f64::consts::FRAC_PI_2
            {
                sum += a;
                count += 1;
            }
        }
    }
    let mean_a = if count > 0 { sum / count as f64 } else { 0.0 };
    let mean_tilt = data.frames.iter().map(|f| f.1.tilt).sum::<f64>() / data.frames.len().max(1) as f64;
    let pan_only = Data { frames: data.frames.clone(), seen: data.seen.clone(), tilt: false, ..*data };
    let mut best: Option<(f64, Linear, Vec<f64>)> = None;
    // the starts: each gain with the line through the targets' mean azimuth at the mean pan,
    // and again through the group's centre (where the head and the eyes point alike when the
    // torso faces the group, `c + g·r = r`); the first set alone misses the mode where a
    // person looks mostly to one side of the group (at a robot, say) and the map's alignment
    // with the targets shifts by one
    let mut starts: Vec<(f64, f64)> = START_GAINS.iter().map(|&g0| (g0, -g0 * mean_a)).collect();
    if let Some(r) = data.rest {
        starts.extend(START_GAINS.iter().map(|&g0| (g0, (1.0 - g0) * r)));
    }
    let span = azimuth_span(data);
    for (g0, offset0) in starts {
        let m = Linear {
            gain: g0,
            offset: offset0,
            sd: 8f64.to_radians(),
            tilt_gain: 0.5,
            tilt_offset: 0.0,
            tilt_sd: 15f64.to_radians(),
            none_tilt: mean_tilt - 10f64.to_radians(),
            none_tilt_sd: 10f64.to_radians(),
            none_level: 0.0,
            none_pan: 0.0,
            none_pan_sd: 0.0,
        };
        let mut priors = vec![0.9 / n as f64; n + 1];
        priors[n] = 0.1;
        let found = em_linear(&pan_only, m, priors);
        // a plausible fit beats an implausible one, whatever their likelihoods
        let better = |b: &(f64, Linear, Vec<f64>)| match (plausible(&found.1, span), plausible(&b.1, span)) {
            (true, false) => true,
            (false, true) => false,
            _ => found.0 > b.0,
        };
        if best.as_ref().is_none_or(better) {
            best = Some(found);
        }
    }
    let Some(mut best) = best else { return };
    if data.tilt {
        // the tilt started from two clusters of the head's tilts (2-means): the upper one the
        // targets' line, the lower one `none` (looks down at the table or notes, which pan
        // alone gives to the target in that direction)
        let tilts: Vec<f64> = data.frames.iter().map(|f| f.1.tilt).collect();
        let (upper, lower) = two_means(&tilts);
        let mut m = best.1;
        m.tilt_gain = 0.0; // the M-step bounds it below by MIN_TILT_GAIN
        m.tilt_offset = upper.0;
        m.tilt_sd = upper.1.max(MIN_SD_DEG.to_radians());
        m.none_tilt = lower.0;
        m.none_tilt_sd = lower.1.max(MIN_NONE_TILT_SD_DEG.to_radians());
        let mut priors = best.2.clone();
        let none = lower.2.clamp(0.05, 0.5);
        priors[n] = none;
        let rest: f64 = priors[..n].iter().sum();
        for p in &mut priors[..n] {
            *p *= (1.0 - none) / rest.max(1e-12);
        }
        // `none` in two parts: looks down in front of the person (Gaussian in pan and tilt)
        // and level looks away (uniform in pan), kept when the looks down stand apart from
        // every target; else `none` is uniform in pan with one Gaussian in tilt
        best = em_linear(data, m, priors);
        // the two parts start from the one-part fit (its tilt line knows where the targets
        // below the eyes, a robot at the table, are)
        let (mut m, priors) = (best.1, best.2.clone());
        m.none_level = START_NONE_LEVEL;
        // the looks down start in front: where the head points at the group's centre
        m.none_pan = m.offset + m.gain * data.rest.unwrap_or(0.0);
        m.none_pan_sd = START_NONE_PAN_SD_DEG.to_radians();
        let split = em_linear(data, m, priors);
        if down_separation(data, &split.1) >= MIN_DOWN_SEPARATION {
            best = split;
        }
    }
    let (ll, m, priors) = best;
    fit.gain = m.gain;
    fit.offset_deg = m.offset.to_degrees();
    fit.sd_deg = m.sd.to_degrees();
    fit.tilt_gain = m.tilt_gain;
    fit.tilt_offset_deg = m.tilt_offset.to_degrees();
    fit.tilt_sd_deg = m.tilt_sd.to_degrees();
    fit.none_tilt_deg = m.none_tilt.to_degrees();
    fit.none_tilt_sd_deg = m.none_tilt_sd.to_degrees();
    fit.none_level_share = m.none_level;
    fit.none_pan_deg = m.none_pan.to_degrees();
    fit.none_pan_sd_deg = m.none_pan_sd.to_degrees();
    let total: f64 = priors.iter().sum();
    fit.priors = priors.iter().map(|p| p / total).collect();
    fit.log_likelihood = ll / data.frames.len() as f64;
}

/// How far the looks down lie from the nearest target, in the two Gaussians' own scatter
/// (Ashman's D, summed over pan and tilt in quadrature: `√(2Δ² / (s₁² + s₂²))` per axis; two
/// Gaussians with D ≥ 2 are separate modes): looks down that lie on a target (the person
/// across the table, when the tilt tells little) are a split of that target's cluster, not a
/// part of `none`.
fn down_separation(data: &Data, m: &Linear) -> f64 {
    mean_directions(data)
        .iter()
        .flatten()
        .map(|&(a, e)| {
            let pan = wrap_pi(m.offset + m.gain * a - m.none_pan);
            let tilt = m.tilt_offset + m.tilt_gain * e - m.none_tilt;
            let d_pan = 2.0 * pan * pan / (m.sd * m.sd + m.none_pan_sd * m.none_pan_sd);
            let d_tilt = 2.0 * tilt * tilt / (m.tilt_sd * m.tilt_sd + m.none_tilt_sd * m.none_tilt_sd);
            (d_pan + d_tilt).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Each target's mean azimuth and elevation as the person sees it (about the reference), over
/// the frames it is present in (`None`: never).
fn mean_directions(data: &Data) -> Vec<Option<(f64, f64)>> {
    let mut sums = vec![(0.0f64, 0.0f64, 0usize); data.names];
    for (_, f) in &data.frames {
        for (j, s) in sums.iter_mut().enumerate() {
            if let Some((a, e)) = data.target(f, j) {
                s.0 += a;
                s.1 += e;
                s.2 += 1;
            }
        }
    }
    sums.iter().map(|&(a, e, count)| (count > 0).then(|| (a / count as f64, e / count as f64))).collect()
}

/// The span of the targets' mean azimuths as the person sees them (about the reference), or
/// `None` with no target.
fn azimuth_span(data: &Data) -> Option<(f64, f64)> {
    mean_directions(data)
        .iter()
        .flatten()
        .map(|&(a, _)| a)
        .fold(None, |span, a| Some(span.map_or((a, a), |(lo, hi): (f64, f64)| (lo.min(a), hi.max(a)))))
}

/// Whether a head model is one a person can have: somewhere within the span of the targets'
/// azimuths, widened by [`TORSO_MARGIN_DEG`] (where the torso may face), the head points where
/// the eyes do, within [`HEAD_BIAS_DEG`]: `|c − (1 − g)·a*| ≤ bias` for some `a*` in the span.
/// A head turns part of the way from where the torso faces to where the eyes look, so its map
/// `c + g·a` meets the line `a` at the torso's direction; a map that meets it nowhere near the
/// targets (gain 1 with an offset of 40°, say: a head turned 40° away from everything it looks
/// at) is a mode of the mixture, not a person.
fn plausible(m: &Linear, span: Option<(f64, f64)>) -> bool {
    let Some((lo, hi)) = span else { return true };
    let (margin, bias) = (TORSO_MARGIN_DEG.to_radians(), HEAD_BIAS_DEG.to_radians());
    let (lo, hi) = ((1.0 - m.gain) * (lo - margin), (1.0 - m.gain) * (hi + margin));
    let gap = if m.offset < lo { lo - m.offset } else { (m.offset - hi).max(0.0) };
    gap <= bias
}

/// 2-means of values: the upper and the lower cluster's (mean, standard deviation, share).
fn two_means(x: &[f64]) -> ((f64, f64, f64), (f64, f64, f64)) {
    let (lo, hi) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let (mut c_lo, mut c_hi) = (lo, hi);
    for _ in 0..50 {
        let split = 0.5 * (c_lo + c_hi);
        let (mut s_lo, mut n_lo, mut s_hi, mut n_hi) = (0.0, 0usize, 0.0, 0usize);
        for &v in x {
            if v < split {
                s_lo += v;
                n_lo += 1;
            } else {
                s_hi += v;
                n_hi += 1;
            }
        }
        let (a, b) =
            (if n_lo > 0 { s_lo / n_lo as f64 } else { c_lo }, if n_hi > 0 { s_hi / n_hi as f64 } else { c_hi });
        let moved = (a - c_lo).abs() + (b - c_hi).abs();
        (c_lo, c_hi) = (a, b);
        if moved < 1e-12 {
            break;
        }
    }
    let split = 0.5 * (c_lo + c_hi);
    let stats = |keep: &dyn Fn(f64) -> bool| {
        let v: Vec<f64> = x.iter().copied().filter(|&v| keep(v)).collect();
        let n = v.len().max(1) as f64;
        let mean = v.iter().sum::<f64>() / n;
        let sd = (v.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / n).sqrt();
        (mean, sd, v.len() as f64 / x.len().max(1) as f64)
    };
    (stats(&|v| v >= split), stats(&|v| v < split))
}

/// EM of the linear model from `m` and `priors`; returns the log-likelihood, the model and the
/// priors.
fn em_linear(data: &Data, mut m: Linear, mut priors: Vec<f64>) -> (f64, Linear, Vec<f64>) {
    let n = data.names;
    let mut w = vec![0.0; n + 1];
    let mut ll = f64::NEG_INFINITY;
    for _ in 0..EM_ITERATIONS {
        let (mut pan, mut tilt) = ([0.0f64; 6], [0.0f64; 6]);
        let mut none_tilt = [0.0f64; 3];
        let mut level = 0.0;
        let mut none_pan = [0.0f64; 3];
        let mut mass = vec![0.0; n + 1];
        let mut total = 0.0;
        let prepared = Prepared::new(&m, &priors);
        for (_, f) in &data.frames {
            total += responsibilities(data, &m, &prepared, f, &mut w);
            for j in 0..=n {
                mass[j] += w[j];
            }
            // `none`'s share of the frame split between its two parts by their tilt densities
            let down = if data.tilt { w[n] * (1.0 - level_part(data, &m, &prepared, f)) } else { w[n] };
            level += w[n] - down;
            accumulate(&mut none_tilt, down, f.tilt);
            accumulate(&mut none_pan, down, f.pan);
            for (j, &wj) in w.iter().enumerate().take(n) {
                if wj <= 0.0 {
                    continue;
                }
                let Some((a, e)) = data.target(f, j) else { continue };
                for (s, x, y) in [(&mut pan, a, f.pan), (&mut tilt, e, f.tilt)] {
                    s[0] += wj;
                    s[1] += wj * x;
                    s[2] += wj * x * x;
                    s[3] += wj * y;
                    s[4] += wj * x * y;
                    s[5] += wj * y * y;
                }
            }
        }
        (m.gain, m.offset, m.sd) = weighted_line(&pan, MIN_GAIN, (m.gain, m.offset));
        if data.tilt {
            (m.tilt_gain, m.tilt_offset, m.tilt_sd) = weighted_line(&tilt, MIN_TILT_GAIN, (m.tilt_gain, m.tilt_offset));
            if let Some((mean, sd)) = moments(&none_tilt) {
                m.none_tilt = mean;
                m.none_tilt_sd = sd.clamp(MIN_NONE_TILT_SD_DEG.to_radians(), MAX_SD_DEG.to_radians());
            }
            if m.none_level > 0.0 {
                if tilt[0] > 1e-9 {
                    // looks at nobody in this part are down (at the table, notes): below the
                    // head's tilt on the targets
                    m.none_tilt = m.none_tilt.min(tilt[3] / tilt[0] - NONE_DROP_DEG.to_radians());
                }
                m.none_level = (level / mass[n].max(1e-12)).clamp(MIN_NONE_LEVEL, 1.0 - MIN_NONE_LEVEL);
                if let Some((mean, sd)) = moments(&none_pan) {
                    m.none_pan = mean;
                    m.none_pan_sd = sd.clamp(MIN_NONE_PAN_SD_DEG.to_radians(), MAX_NONE_PAN_SD_DEG.to_radians());
                }
            }
        }
        let frames = data.frames.len() as f64;
        for (p, q) in priors.iter_mut().zip(&mass) {
            *p = (q / frames).max(1e-6);
        }
        let done = (total - ll).abs() < 1e-7 * frames;
        ll = total;
        if done {
            break;
        }
    }
    (ll, m, priors)
}

/// Adds `x` with weight `w` to the sums `[Σw, Σwx, Σwx²]`.
fn accumulate(sums: &mut [f64; 3], w: f64, x: f64) {
    sums[0] += w;
    sums[1] += w * x;
    sums[2] += w * x * x;
}

/// The weighted mean and standard deviation of [`accumulate`]'s sums (`None` without weight).
fn moments(sums: &[f64; 3]) -> Option<(f64, f64)> {
    let [sw, sx, sxx] = *sums;
    (sw > 1e-9).then(|| {
        let mean = sx / sw;
        (mean, (sxx / sw - mean * mean).max(0.0).sqrt())
    })
}

/// The responsibilities of the targets present and `none` for one frame under the linear
/// model (into `w`, 0 for absent targets); returns the frame's log-likelihood.
fn responsibilities(data: &Data, m: &Linear, p: &Prepared, f: &Frame, w: &mut [f64]) -> f64 {
    let n = data.names;
    let mut best = f64::NEG_INFINITY;
    for j in 0..n {
        w[j] = match data.target(f, j) {
            Some((a, e)) => {
                let z = (f.pan - m.offset - m.gain * a) / m.sd;
                let mut l = p.ln_priors[j] + p.ln_pan - 0.5 * z * z;
                if data.tilt {
                    let z = (f.tilt - m.tilt_offset - m.tilt_gain * e) / m.tilt_sd;
                    l += p.ln_tilt - 0.5 * z * z;
                }
                l
            }
            None => f64::NEG_INFINITY,
        };
        best = best.max(w[j]);
    }
    w[n] = p.ln_priors[n] + if data.tilt { ln_none_density(data, m, p, f) } else { data.ln_none };
    best = best.max(w[n]);
    let mut sum = 0.0;
    for v in w.iter_mut() {
        *v = (*v - best).exp();
        sum += *v;
    }
    w.iter_mut().for_each(|v| *v /= sum);
    best + sum.ln()
}

/// The ln density of `none` at a frame, with tilt: looks down (a fitted Gaussian in tilt, and
/// with a level share in pan too: in front) and, with the share `none_level`, level looks away
/// (uniform in pan, tilted as a target at the eyes' height).
fn ln_none_density(data: &Data, m: &Linear, p: &Prepared, f: &Frame) -> f64 {
    let (down, level) = none_parts(data, m, p, f);
    let top = down.max(level);
    top + ((down - top).exp() + (level - top).exp()).ln()
}

/// The ln densities of `none`'s two parts, down and level, each with its share.
fn none_parts(data: &Data, m: &Linear, p: &Prepared, f: &Frame) -> (f64, f64) {
    let z = (f.tilt - m.none_tilt) / m.none_tilt_sd;
    let mut down = p.ln_none_tilt - 0.5 * z * z;
    if m.none_level <= 0.0 {
        return (down + data.ln_none, f64::NEG_INFINITY);
    }
    let zp = wrap_pi(f.pan - m.none_pan) / m.none_pan_sd;
    down += p.ln_down - m.none_pan_sd.ln() - LN_SQRT_2PI - 0.5 * zp * zp;
    let z = (f.tilt - m.tilt_offset) / m.tilt_sd;
    let level = p.ln_level + data.ln_none + p.ln_tilt - 0.5 * z * z;
    (down, level)
}

/// The share of a look at nobody at this frame that is level (see [`ln_none_density`]).
fn level_part(data: &Data, m: &Linear, p: &Prepared, f: &Frame) -> f64 {
    let (down, level) = none_parts(data, m, p, f);
    if level == f64::NEG_INFINITY {
        return 0.0;
    }
    1.0 / (1.0 + (down - level).exp())
}

/// [`MeetingMethod::Gmm`]: the paper's free mixture over pan (and tilt), k-means initialised,
/// its components matched to the targets in the order of their pans.
fn fit_gmm(data: &Data, fit: &mut PersonFit) {
    let n = data.names;
    let frames = data.frames.len();
    // the targets this person sees often enough, by their mean azimuth
    let mut present = vec![(0usize, 0.0f64); n];
    for (_, f) in &data.frames {
        for (j, p) in present.iter_mut().enumerate() {
            if let Some((a, _)) = data.target(f, j) {
                p.0 += 1;
                p.1 += a;
            }
        }
    }
    let mut targets: Vec<(usize, f64)> = present
        .iter()
        .enumerate()
        .filter(|(_, p)| p.0 as f64 >= MIN_PRESENCE * frames as f64 && p.0 > 0)
        .map(|(j, p)| (j, p.1 / p.0 as f64))
        .collect();
    targets.sort_by(|a, b| a.1.total_cmp(&b.1));
    let k = targets.len().min(frames / 2);
    if k == 0 {
        return;
    }
    let targets = &targets[..k];
    let x: Vec<[f64; 2]> = data.frames.iter().map(|(_, f)| [f.pan, f.tilt]).collect();
    let dims = if data.tilt { 2 } else { 1 };
    let mut comps = kmeans_init(&x, k);
    let floor = (0.5f64.to_radians()).powi(2);
    let mut resp = vec![0.0; frames * k];
    let mut ll = f64::NEG_INFINITY;
    for _ in 0..200 {
        // E
        let mut total = 0.0;
        for (i, xi) in x.iter().enumerate() {
            let r = &mut resp[i * k..(i + 1) * k];
            let mut best = f64::NEG_INFINITY;
            for (c, comp) in comps.iter().enumerate() {
                r[c] = comp.weight.ln()
                    + (0..dims).map(|d| ln_normal(xi[d], comp.mean[d], comp.var[d].sqrt())).sum::<f64>();
                best = best.max(r[c]);
            }
            let s: f64 = r.iter().map(|v| (v - best).exp()).sum();
            r.iter_mut().for_each(|v| *v = (*v - best).exp() / s);
            total += best + s.ln();
        }
        // M
        for (c, comp) in comps.iter_mut().enumerate() {
            let nk: f64 = (0..frames).map(|i| resp[i * k + c]).sum::<f64>().max(1e-10);
            for d in 0..2 {
                let mean = (0..frames).map(|i| resp[i * k + c] * x[i][d]).sum::<f64>() / nk;
                let var = (0..frames).map(|i| resp[i * k + c] * (x[i][d] - mean).powi(2)).sum::<f64>() / nk;
                comp.mean[d] = mean;
                comp.var[d] = var.max(floor);
            }
            comp.weight = nk / frames as f64;
        }
        let done = (total - ll).abs() < 1e-7 * frames as f64;
        ll = total;
        if done {
            break;
        }
    }
    comps.sort_by(|a, b| a.mean[0].total_cmp(&b.mean[0]));
    for (comp, &(j, _)) in comps.iter().zip(targets) {
        fit.components[j] = Some(GmmComponent {
            pan_deg: comp.mean[0].to_degrees(),
            pan_sd_deg: comp.var[0].sqrt().to_degrees(),
            tilt_deg: comp.mean[1].to_degrees(),
            tilt_sd_deg: comp.var[1].sqrt().to_degrees(),
            weight: comp.weight,
        });
        fit.priors[j] = comp.weight;
    }
    fit.log_likelihood = ll / frames as f64;
}

#[derive(Debug, Clone, Copy)]
struct Comp {
    mean: [f64; 2],
    var: [f64; 2],
    weight: f64,
}

/// k-means (Lloyd) on pan from the quantiles, then each cluster's mean, variance and share.
fn kmeans_init(x: &[[f64; 2]], k: usize) -> Vec<Comp> {
    let mut pans: Vec<f64> = x.iter().map(|p| p[0]).collect();
    pans.sort_by(f64::total_cmp);
    let mut centres: Vec<f64> = (0..k).map(|c| pans[((2 * c + 1) * pans.len()) / (2 * k)]).collect();
    let mut label = vec![0usize; x.len()];
    for _ in 0..50 {
        for (l, p) in label.iter_mut().zip(x) {
            *l = (0..k).min_by(|&a, &b| (p[0] - centres[a]).abs().total_cmp(&(p[0] - centres[b]).abs())).unwrap_or(0);
        }
        let mut changed = false;
        for (c, centre) in centres.iter_mut().enumerate() {
            let members: Vec<f64> = x.iter().zip(&label).filter(|(_, l)| **l == c).map(|(p, _)| p[0]).collect();
            if !members.is_empty() {
                let m = members.iter().sum::<f64>() / members.len() as f64;
                changed |= (m - *centre).abs() > 1e-12;
                *centre = m;
            }
        }
        if !changed {
            break;
        }
    }
    let floor = (0.5f64.to_radians()).powi(2);
    (0..k)
        .map(|c| {
            let members: Vec<&[f64; 2]> = x.iter().zip(&label).filter(|(_, l)| **l == c).map(|(p, _)| p).collect();
            let m = members.len().max(1) as f64;
            let mean = [0, 1].map(|d| members.iter().map(|p| p[d]).sum::<f64>() / m);
            let var = [0, 1].map(|d| (members.iter().map(|p| (p[d] - mean[d]).powi(2)).sum::<f64>() / m).max(floor));
            let mean = if members.is_empty() { [centres[c], 0.0] } else { mean };
            Comp { mean, var, weight: (members.len().max(1)) as f64 / x.len() as f64 }
        })
        .collect()
}

/// Fills `out` (frames × (names + 1), zeroed) with each frame's posterior over the names and
/// `none`, smoothed by the HMM when asked.
#[allow(clippy::too_many_arguments)]
pub(crate) fn posteriors(
    fit: &PersonFit,
    head: &[Option<(f64, f64)>],
    seen: &[Seen],
    rest: &[Option<f64>],
    params: &MeetingParams,
    times: &[u64],
    out: &mut [f64],
) {
    let n = fit.priors.len() - 1;
    let columns = n + 1;
    let data = Data::new(head, seen, rest_for(params, rest), n, params.tilt, 1);
    let m = linear_of(fit);
    let prepared = Prepared::new(&m, &fit.priors);
    let mut hmm = params.hmm.map(|h| HmmFilter::new(h, columns));
    let mut allowed = vec![false; columns];
    let mut evidence = vec![0.0; columns];
    // forward–backward: each filtered frame's likelihood per state (as the filter weighed it)
    let smoothing = params.smooth && hmm.is_some();
    let mut weighed = Weighed::default();
    for (f, frame) in &data.frames {
        let row = &mut out[f * columns..(f + 1) * columns];
        match params.method {
            MeetingMethod::Model => {
                responsibilities(&data, &m, &prepared, frame, row);
            }
            MeetingMethod::Cone => {
                // the target whose predicted head pan is nearest, within the cone
                let mut best = (n, params.cone_deg.to_radians());
                for j in 0..n {
                    if let Some((a, _)) = data.target(frame, j) {
                        let gap = (frame.pan - (m.offset + m.gain * a)).abs();
                        if gap <= best.1 {
                            best = (j, gap);
                        }
                    }
                }
                row[best.0] = 1.0;
            }
            MeetingMethod::Gmm => {
                let mut best = f64::NEG_INFINITY;
                for j in 0..n {
                    row[j] = match (&fit.components[j], data.target(frame, j)) {
                        (Some(c), Some(_)) => {
                            let mut l =
                                c.weight.ln() + ln_normal(frame.pan, c.pan_deg.to_radians(), c.pan_sd_deg.to_radians());
                            if params.tilt {
                                l += ln_normal(frame.tilt, c.tilt_deg.to_radians(), c.tilt_sd_deg.to_radians());
                            }
                            l
                        }
                        _ => f64::NEG_INFINITY,
                    };
                    best = best.max(row[j]);
                }
                row[n] = f64::NEG_INFINITY;
                if best.is_finite() {
                    let s: f64 = row.iter().map(|v| (v - best).exp()).sum();
                    row.iter_mut().for_each(|v| *v = (*v - best).exp() / s);
                } else {
                    // no component for any target present: nobody
                    row.iter_mut().for_each(|v| *v = 0.0);
                    row[n] = 1.0;
                }
            }
        }
        if let Some(h) = &mut hmm {
            for j in 0..columns {
                allowed[j] = if j == n {
                    params.method != MeetingMethod::Gmm || row[n] > 0.0
                } else {
                    data.target(frame, j).is_some()
                };
                evidence[j] = if row[j] > 0.0 { row[j].ln() } else { f64::NEG_INFINITY };
            }
            h.predict(times[*f]);
            h.update(&evidence);
            row.copy_from_slice(h.restrict(&allowed));
            if smoothing {
                weighed.frames.push(*f);
                h.likelihood_into(&evidence, &allowed, &mut weighed.likelihood);
            }
        }
    }
    if let (true, Some(h)) = (smoothing, params.hmm) {
        smooth_backward(h, &weighed, times, columns, out);
    }
}

/// The frames the filter weighed, in time order: each one's index, and its likelihood per state
/// (`columns` values a frame, as the filter weighed α by).
#[derive(Debug, Default)]
struct Weighed {
    frames: Vec<usize>,
    likelihood: Vec<f64>,
}

/// The backward pass of forward–backward over the frames `weighed`, whose forward
/// probabilities are in `out`: each row of `out` becomes `α_t ⊙ β_t`, normalised, under the
/// filter's sticky chain ([`sticky`]).
fn smooth_backward(h: HmmParams, weighed: &Weighed, times: &[u64], columns: usize, out: &mut [f64]) {
    let mut beta = vec![1.0; columns];
    let mut next = vec![0.0; columns];
    for k in (0..weighed.frames.len().saturating_sub(1)).rev() {
        let (f, g) = (weighed.frames[k], weighed.frames[k + 1]);
        let lik = &weighed.likelihood[(k + 1) * columns..(k + 2) * columns];
        let (stay, jump) = sticky(&h, times[g].saturating_sub(times[f]), columns);
        // β_t(i) = stay · l_{t+1}(i) β_{t+1}(i) + jump · Σ_j l_{t+1}(j) β_{t+1}(j), normalised
        for ((n, &l), &b) in next.iter_mut().zip(lik).zip(&beta) {
            *n = l * b;
        }
        let sum: f64 = next.iter().sum();
        for (b, &n) in beta.iter_mut().zip(&next) {
            *b = stay * n + jump * sum;
        }
        let total: f64 = beta.iter().sum();
        if total > 0.0 && total.is_finite() {
            beta.iter_mut().for_each(|b| *b /= total);
        }
        let row = &mut out[f * columns..(f + 1) * columns];
        let mut norm = 0.0;
        for (r, &b) in row.iter_mut().zip(&beta) {
            *r *= b;
            norm += *r;
        }
        if norm > 0.0 {
            row.iter_mut().for_each(|r| *r /= norm);
        }
    }
}

#[cfg(test)]
mod smoothing_tests {
    use super::*;

    /// Forward filter then [`smooth_backward`] against P(state at t | every frame) by summing
    /// over every path of a short chain.
    #[test]
    fn forward_backward_gives_the_marginals_of_every_path() {
        let h = HmmParams { dwell: 0.3, max_evidence: 50.0 };
        let (states, frames) = (3usize, 4usize);
        let times: Vec<u64> = [0u64, 100, 250, 300].iter().map(|ms| ms * 1_000_000).collect();
        let lik = [[0.7, 0.2, 0.1], [0.1, 0.6, 0.3], [0.2, 0.2, 0.6], [0.5, 0.4, 0.1]];
        let mut filter = HmmFilter::new(h, states);
        let mut out = vec![0.0; frames * states];
        let mut weighed = Weighed::default();
        let allowed = [true; 3];
        for (f, l) in lik.iter().enumerate() {
            let e: Vec<f64> = l.iter().map(|v: &f64| v.ln()).collect();
            filter.predict(times[f]);
            filter.update(&e);
            out[f * states..(f + 1) * states].copy_from_slice(filter.restrict(&allowed));
            weighed.frames.push(f);
            filter.likelihood_into(&e, &allowed, &mut weighed.likelihood);
        }
        smooth_backward(h, &weighed, &times, states, &mut out);
        // every path s_0 … s_3: uniform start, stay with exp(−Δt/dwell), else a uniform jump
        let step = |f: usize, a: usize, b: usize| {
            let stay = (-((times[f] - times[f - 1]) as f64 * 1e-9) / h.dwell).exp();
            (1.0 - stay) / states as f64 + if a == b { stay } else { 0.0 }
        };
        let mut marginal = vec![0.0; frames * states];
        for code in 0..states.pow(frames as u32) {
            let path: Vec<usize> = (0..frames).map(|f| code / states.pow(f as u32) % states).collect();
            let mut p = lik[0][path[0]] / states as f64;
            for f in 1..frames {
                p *= step(f, path[f - 1], path[f]) * lik[f][path[f]];
            }
            for (f, &s) in path.iter().enumerate() {
                marginal[f * states + s] += p;
            }
        }
        for f in 0..frames {
            let row = &mut marginal[f * states..(f + 1) * states];
            let z: f64 = row.iter().sum();
            row.iter_mut().for_each(|v| *v /= z);
        }
        for (a, b) in out.iter().zip(&marginal) {
            assert!((a - b).abs() < 1e-12, "{out:?}\n{marginal:?}");
        }
    }
}

#[cfg(test)]
mod plausibility_tests {
    use super::*;

    fn line(gain: f64, offset_deg: f64) -> Linear {
        Linear {
            gain,
            offset: offset_deg.to_radians(),
            sd: 0.1,
            tilt_gain: 0.0,
            tilt_offset: 0.0,
            tilt_sd: 0.1,
            none_tilt: 0.0,
            none_tilt_sd: 0.1,
            none_level: 0.0,
            none_pan: 0.0,
            none_pan_sd: 0.0,
        }
    }

    /// By hand, with targets at −30°…30° about the mean pan (widened by 30°: −60°…60°) and a bias
    /// of 10°: the head meets the eyes' line where `c = (1 − g)·a*`.
    #[test]
    fn a_head_model_is_plausible_when_it_meets_the_eyes_near_the_targets() {
        let span = Some(((-30f64).to_radians(), 30f64.to_radians()));
        // g 0.5: c may be within (1 − 0.5)·[−60°, 60°] = [−30°, 30°], give or take 10°
        assert!(plausible(&line(0.5, -1.0), span));
        assert!(plausible(&line(0.5, 39.0), span));
        assert!(!plausible(&line(0.5, 41.0), span));
        assert!(!plausible(&line(0.5, -41.0), span));
        // g 1: the head points where the eyes do everywhere, so c is the bias alone
        assert!(plausible(&line(1.0, 9.0), span));
        assert!(!plausible(&line(1.0, 40.0), span), "a head turned 40° off everything it looks at");
        // a torso facing the robot at the edge of a one-sided span (targets at 0°…90°): g 0.6
        // with the head meeting the eyes at 80° (c = 0.4 · 80° = 32°)
        let one_sided = Some((0f64.to_radians(), 90f64.to_radians()));
        assert!(plausible(&line(0.6, 32.0), one_sided));
        // no target: nothing to judge by
        assert!(plausible(&line(1.0, 90.0), None));
    }
}
