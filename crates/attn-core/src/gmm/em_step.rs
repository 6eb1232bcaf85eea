//! One EM iteration: the E-step fused with the accumulation of the M-step's sufficient
//! statistics (one pass over the points), then the M-step. Method names follow scikit-learn's
//! `GaussianMixture` (`_e_step`, `_m_step`) so that the two can be compared line by line.

use nalgebra::{Matrix3, Vector3};

use crate::gmm::chunks::map_chunks_into;
use crate::gmm::data::WeightedPoints;
use crate::gmm::gaussian::Gauss3;
use crate::gmm::params::{MAX_COMPONENTS, WeightModel};

/// Components plus the background slot.
const SLOTS: usize = MAX_COMPONENTS + 1;

/// The parameters EM iterates on, in the data's local (centred) coordinates.
#[derive(Debug, Clone)]
pub(crate) struct EmState {
    pub(crate) weights: Vec<f64>,
    pub(crate) means: Vec<Vector3<f64>>,
    pub(crate) covs: Vec<Matrix3<f64>>,
    /// Weight of the background (when there is one).
    pub(crate) background_weight: Option<f64>,
    /// ln(1/volume) of the background.
    pub(crate) background_log_density: f64,
}

impl EmState {
    pub(crate) fn k(&self) -> usize {
        self.means.len()
    }
}

/// Σ w r, Σ w r x, Σ w r x xᵀ per component, and the chunk's log-likelihood.
#[derive(Clone, Copy)]
pub(crate) struct Stats {
    w: [f64; SLOTS],
    s1: [[f64; 3]; MAX_COMPONENTS],
    s2: [[f64; 6]; MAX_COMPONENTS],
    ll: f64,
}

impl Stats {
    fn zero() -> Self {
        Stats { w: [0.0; SLOTS], s1: [[0.0; 3]; MAX_COMPONENTS], s2: [[0.0; 6]; MAX_COMPONENTS], ll: 0.0 }
    }

    fn add(&mut self, o: &Stats, k: usize) {
        for j in 0..SLOTS {
            self.w[j] += o.w[j];
        }
        for j in 0..k {
            for a in 0..3 {
                self.s1[j][a] += o.s1[j][a];
            }
            for a in 0..6 {
                self.s2[j][a] += o.s2[j][a];
            }
        }
        self.ll += o.ll;
    }
}

/// The E-step over all points with the current parameters: returns the sufficient statistics
/// and L (the weighted log-likelihood, or eq. 10's objective for `grouped`).
pub(crate) fn e_step(
    data: &WeightedPoints,
    state: &EmState,
    gauss: &[Gauss3],
    model: WeightModel,
    parallel: bool,
    scratch: &mut Vec<Stats>,
) -> Stats {
    let k = state.k();
    let log_pi: Vec<f64> = state.weights.iter().map(|w| w.ln()).collect();
    let bg = state.background_weight.map(|w| (w.ln(), state.background_log_density));
    let m = k + usize::from(bg.is_some());
    let chunk_stats = |r: std::ops::Range<usize>| {
        let (xs, ws) = (&data.x[r.clone()], &data.w[r]);
        let mut s = Stats::zero();
        let mut lp = [0.0f64; SLOTS];
        for (x, &w) in xs.iter().zip(ws) {
            // Repeated: each point counts w times; grouped: eq. 10 scales the log-density by w.
            let scale = match model {
                WeightModel::Repeated => 1.0,
                WeightModel::Grouped => w,
            };
            for j in 0..k {
                lp[j] = log_pi[j] + scale * gauss[j].log_pdf(x);
            }
            if let Some((log_w, log_d)) = bg {
                lp[k] = log_w + scale * log_d;
            }
            // one exp per component: e_j = exp(lp_j − max), lse = max + ln Σ e, r_j = e_j / Σ e
            let max = lp[..m].iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mut sum = 0.0;
            for e in &mut lp[..m] {
                // a component more than 36 nats below the best gets r < 2e-16: count it as 0
                let d = *e - max;
                *e = if d > -36.0 { d.exp() } else { 0.0 };
                sum += *e;
            }
            let lse = max + sum.ln();
            s.ll += match model {
                WeightModel::Repeated => w * lse,
                WeightModel::Grouped => lse,
            };
            let w_over_sum = w / sum;
            for j in 0..m {
                let wr = lp[j] * w_over_sum;
                if wr == 0.0 {
                    continue;
                }
                s.w[j] += wr;
                if j < k {
                    let (s1, s2) = (&mut s.s1[j], &mut s.s2[j]);
                    s1[0] += wr * x[0];
                    s1[1] += wr * x[1];
                    s1[2] += wr * x[2];
                    s2[0] += wr * x[0] * x[0];
                    s2[1] += wr * x[0] * x[1];
                    s2[2] += wr * x[0] * x[2];
                    s2[3] += wr * x[1] * x[1];
                    s2[4] += wr * x[1] * x[2];
                    s2[5] += wr * x[2] * x[2];
                }
            }
        }
        s
    };
    map_chunks_into(data.len(), parallel, chunk_stats, scratch);
    let mut total = Stats::zero();
    for s in scratch.iter() {
        total.add(s, k);
    }
    total
}

/// What the M-step had to do beyond the textbook update.
#[derive(Debug, Default)]
pub(crate) struct MStepNotes {
    /// Components left without weight (kept where they were).
    pub(crate) emptied: Vec<usize>,
}

/// The M-step: π_j = W_j / Σ W, μ_j = S1_j / W_j, Σ_j = S2_j / W_j − μ_j μ_jᵀ + ε I.
pub(crate) fn m_step(stats: &Stats, state: &mut EmState, reg_covar: f64) -> MStepNotes {
    let k = state.k();
    let m = k + usize::from(state.background_weight.is_some());
    let total: f64 = stats.w[..m].iter().sum();
    let mut notes = MStepNotes::default();
    for j in 0..k {
        // scikit-learn adds 10·ε to every component's weight so that none divides by zero.
        let wj = stats.w[j] + 10.0 * f64::EPSILON;
        state.weights[j] = wj / (total + 10.0 * f64::EPSILON * m as f64);
        if stats.w[j] <= 1e-12 * total {
            notes.emptied.push(j);
            continue;
        }
        let mu = Vector3::new(stats.s1[j][0] / wj, stats.s1[j][1] / wj, stats.s1[j][2] / wj);
        let s = &stats.s2[j];
        let second = Matrix3::new(s[0], s[1], s[2], s[1], s[3], s[4], s[2], s[4], s[5]) / wj;
        let mut cov = second - mu * mu.transpose();
        cov = (cov + cov.transpose()) * 0.5;
        for a in 0..3 {
            cov[(a, a)] += reg_covar;
        }
        state.means[j] = mu;
        state.covs[j] = cov;
    }
    if let Some(bw) = &mut state.background_weight {
        *bw = (stats.w[k] + 10.0 * f64::EPSILON) / (total + 10.0 * f64::EPSILON * m as f64);
    }
    notes
}

/// The log-likelihood of the Stats.
pub(crate) fn log_likelihood(stats: &Stats) -> f64 {
    stats.ll
}
