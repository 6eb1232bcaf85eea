//! The sticky HMM forward filter.

use crate::tracker::params::HmmParams;

/// The sticky chain's step over `dt_ns` among `states` states: stay with `exp(−Δt/dwell)`,
/// otherwise jump uniformly; returns (the probability of staying, of jumping to any one state).
pub(crate) fn sticky(params: &HmmParams, dt_ns: u64, states: usize) -> (f64, f64) {
    let stay = (-(dt_ns as f64 * 1e-9) / params.dwell).exp();
    (stay, (1.0 - stay) / states as f64)
}

/// Forward probabilities α over the states, updated per frame without allocating.
#[derive(Debug, Clone)]
pub(crate) struct HmmFilter {
    params: HmmParams,
    alpha: Vec<f64>,
    last_ns: Option<u64>,
}

impl HmmFilter {
    pub(crate) fn new(params: HmmParams, states: usize) -> Self {
        HmmFilter { params, alpha: vec![1.0 / states as f64; states], last_ns: None }
    }

    /// Moves α forward to time `t` ([`sticky`]).
    pub(crate) fn predict(&mut self, t: u64) {
        if let Some(last) = self.last_ns {
            let (stay, jump) = sticky(&self.params, t.saturating_sub(last), self.alpha.len());
            self.alpha.iter_mut().for_each(|a| *a = stay * *a + jump);
        }
        self.last_ns = Some(t);
    }

    /// Each state's log-evidence relative to the best, floored at `−max_evidence` (all 0 when
    /// no state has finite evidence): what a frame weighs α by, in log.
    fn relative<'a>(&self, log_evidence: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
        let best = log_evidence.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let floor = -self.params.max_evidence;
        log_evidence.iter().map(move |&e| if best.is_finite() { (e - best).max(floor) } else { 0.0 })
    }

    /// Folds in a frame's log-evidence per state and returns α (normalised).
    pub(crate) fn update(&mut self, log_evidence: &[f64]) -> &[f64] {
        let weights = self.relative(log_evidence);
        let mut total = 0.0;
        for (a, rel) in self.alpha.iter_mut().zip(weights) {
            *a *= rel.exp();
            total += *a;
        }
        if total > 0.0 && total.is_finite() {
            self.alpha.iter_mut().for_each(|a| *a /= total);
        }
        &self.alpha
    }

    /// Sets the states that cannot hold now (`allowed[i]` false: a target that is absent) to 0
    /// and renormalises; with no state allowed, leaves α as it is.
    pub(crate) fn restrict(&mut self, allowed: &[bool]) -> &[f64] {
        let total: f64 = self.alpha.iter().zip(allowed).filter(|(_, ok)| **ok).map(|(a, _)| a).sum();
        if total > 0.0 {
            for (a, &ok) in self.alpha.iter_mut().zip(allowed) {
                *a = if ok { *a / total } else { 0.0 };
            }
        }
        &self.alpha
    }

    /// Appends to `out` the likelihood per state that [`update`](Self::update) and then
    /// [`restrict`](Self::restrict) weigh α by (up to a constant): for forward–backward.
    pub(crate) fn likelihood_into(&self, log_evidence: &[f64], allowed: &[bool], out: &mut Vec<f64>) {
        let any = allowed.iter().any(|&ok| ok);
        // with no state allowed, restrict leaves α as it is
        out.extend(self.relative(log_evidence).zip(allowed).map(|(rel, &ok)| if ok || !any { rel.exp() } else { 0.0 }));
    }

    pub(crate) fn alpha(&self) -> &[f64] {
        &self.alpha
    }

    pub(crate) fn reset(&mut self) {
        let n = self.alpha.len() as f64;
        self.alpha.iter_mut().for_each(|a| *a = 1.0 / n);
        self.last_ns = None;
    }
}
