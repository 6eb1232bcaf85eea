//! The weighted GMM against scikit-learn, its invariants, and bad input.

use attn_core::Error;
use attn_core::gmm::{Components, GaussianMixture, GmmInit, GmmParams, Seed, WeightModel, fit_gmm};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;
use serde::Deserialize;

#[derive(Deserialize)]
struct Reference {
    sklearn: String,
    start: Start,
    unit: Case,
    repeated: Case,
}

#[derive(Deserialize)]
struct Start {
    weights: Vec<f64>,
    means: Vec<[f64; 3]>,
    covariances: Vec<[[f64; 3]; 3]>,
}

#[derive(Deserialize)]
struct Case {
    points: Vec<[f64; 3]>,
    weights: Vec<f64>,
    fit: Fit,
}

#[derive(Deserialize)]
struct Fit {
    weights: Vec<f64>,
    means: Vec<[f64; 3]>,
    covariances: Vec<[[f64; 3]; 3]>,
    mean_log_likelihood: f64,
}

fn reference() -> Reference {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/reference/gmm_sklearn.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn close(a: f64, b: f64, rel: f64, abs: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
}

/// The permutation of our components that matches the reference's means best.
fn matching(model: &GaussianMixture, means: &[[f64; 3]]) -> Vec<usize> {
    let k = means.len();
    let perms: Vec<Vec<usize>> = match k {
        3 => vec![vec![0, 1, 2], vec![0, 2, 1], vec![1, 0, 2], vec![1, 2, 0], vec![2, 0, 1], vec![2, 1, 0]],
        _ => unreachable!(),
    };
    let cost = |p: &Vec<usize>| -> f64 {
        (0..k).map(|j| (0..3).map(|a| (model.components[p[j]].mean[a] - means[j][a]).powi(2)).sum::<f64>()).sum()
    };
    perms.into_iter().min_by(|a, b| cost(a).total_cmp(&cost(b))).unwrap()
}

fn check_against(case: &Case, start: &Start, label: &str) {
    let points: Vec<[f32; 3]> = case.points.iter().map(|p| p.map(|v| v as f32)).collect();
    let weights: Vec<f32> = case.weights.iter().map(|&w| w as f32).collect();
    let params = GmmParams::new(Components::Fixed(3))
        .init(GmmInit::Given {
            weights: start.weights.clone(),
            means: start.means.clone(),
            covariances: start.covariances.clone(),
        })
        .tolerance(1e-12)
        .max_iterations(2000);
    let model = fit_gmm(&points, &weights, &params).unwrap();
    let perm = matching(&model, &case.fit.means);
    let rel = 1e-4;
    for (j, &ours) in perm.iter().enumerate() {
        let c = &model.components[ours];
        assert!(
            close(c.weight, case.fit.weights[j], rel, 0.0),
            "{label}: weight {j}: {} vs {}",
            c.weight,
            case.fit.weights[j]
        );
        for a in 0..3 {
            // absolute floor: the coordinates are O(1) m, the points were rounded to f32
            assert!(close(c.mean[a], case.fit.means[j][a], rel, 1e-6), "{label}: mean {j}[{a}]");
            for b in 0..3 {
                let (x, y) = (c.covariance[a][b], case.fit.covariances[j][a][b]);
                // off-diagonal terms near 0 are compared against the component's scale
                let scale = case.fit.covariances[j][a][a].max(case.fit.covariances[j][b][b]);
                assert!((x - y).abs() <= rel * scale, "{label}: cov {j}[{a}][{b}]: {x} vs {y}");
            }
        }
    }
    let ours = model.report.log_likelihood / model.report.n_points as f64;
    // sklearn's score is the mean over the (repeated) samples; ours over the rescaled weights
    assert!(
        close(ours, case.fit.mean_log_likelihood, rel, 0.0),
        "{label}: mean LL {ours} vs {}",
        case.fit.mean_log_likelihood
    );
    assert!(model.report.converged);
}

#[test]
fn unit_weights_match_scikit_learn() {
    let r = reference();
    assert!(r.sklearn.starts_with("1."), "reference made with sklearn {}", r.sklearn);
    check_against(&r.unit, &r.start, "unit");
}

#[test]
fn integer_weights_match_scikit_learn_on_repeated_points() {
    let r = reference();
    check_against(&r.repeated, &r.start, "repeated");
}

/// Three well separated blobs with 300 points each.
fn three_blobs(seed: u64) -> (Vec<[f32; 3]>, Vec<f32>) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.05).unwrap();
    let centers = [[0.0, 0.0, 1.0], [1.5, 0.0, 1.0], [0.0, 1.5, 0.5]];
    let mut pts = Vec::new();
    let mut w = Vec::new();
    for c in centers {
        for _ in 0..300 {
            pts.push([0, 1, 2].map(|a| c[a] + noise.sample(&mut rng) as f32));
            w.push(rng.random_range(0.1..2.0));
        }
    }
    (pts, w)
}

#[test]
fn bic_picks_three_components_on_three_blobs() {
    let (pts, w) = three_blobs(1);
    let model = fit_gmm(&pts, &w, &GmmParams::new(Components::Bic { min: 1, max: 6 })).unwrap();
    assert_eq!(model.k(), 3, "{:?}", model.report.bic_by_k);
    assert_eq!(model.report.bic_by_k.len(), 6);
}

#[test]
fn a_fit_on_a_weighted_subsample_matches_the_fit_on_every_point() {
    // 3 × 40,000 attended points; the subsample keeps 6,000 of them (GmmParams::max_points)
    let mut rng = Pcg64::seed_from_u64(7);
    let noise = Normal::new(0.0, 0.05).unwrap();
    let centers = [[0.0, 0.0, 1.0], [0.4, 0.0, 1.0], [0.0, 1.5, 0.5]];
    let (mut pts, mut w) = (Vec::new(), Vec::new());
    for (j, c) in centers.iter().enumerate() {
        for _ in 0..40_000 {
            pts.push([0, 1, 2].map(|a| c[a] + noise.sample(&mut rng) as f32));
            w.push(rng.random_range(0.1..2.0) * (j + 1) as f32);
        }
    }
    let all = fit_gmm(&pts, &w, &GmmParams::new(Components::Bic { min: 1, max: 5 })).unwrap();
    let mut params = GmmParams::new(Components::Bic { min: 1, max: 5 });
    params.max_points = Some(6_000);
    let some = fit_gmm(&pts, &w, &params).unwrap();
    assert_eq!(all.k(), 3);
    assert_eq!(some.k(), 3, "{:?}", some.report.bic_by_k);
    let means: Vec<[f64; 3]> = all.components.iter().map(|c| c.mean).collect();
    for (j, &i) in matching(&some, &means).iter().enumerate() {
        let (c, full) = (&some.components[i], &all.components[j]);
        let moved = (0..3).map(|a| (c.mean[a] - full.mean[a]).powi(2)).sum::<f64>().sqrt();
        assert!(moved < 0.003, "component {j} moved {moved} m");
        assert!((c.weight - full.weight).abs() < 0.01, "{} vs {}", c.weight, full.weight);
    }
}

#[test]
fn a_prepared_mixture_gives_the_models_responsibilities() {
    // against the textbook density: log N = −½ dᵀ Σ⁻¹ d − ½ ln((2π)³ |Σ|), and p(j | x) the
    // normalised π_j N_j (nalgebra's inverse and determinant, not the Cholesky form attn uses)
    let (pts, w) = three_blobs(4);
    let model = fit_gmm(&pts, &w, &GmmParams::new(Components::Fixed(3))).unwrap();
    let prepared = model.prepared().unwrap();
    let textbook = |x: [f64; 3]| -> ([f64; 3], [f64; 3]) {
        let mut log_n = [0.0; 3];
        for (l, c) in log_n.iter_mut().zip(&model.components) {
            let cov = nalgebra::Matrix3::from_fn(|r, k| c.covariance[r][k]);
            let d = nalgebra::Vector3::from_fn(|r, _| x[r] - c.mean[r]);
            let m = (d.transpose() * cov.try_inverse().unwrap() * d)[(0, 0)];
            *l = -0.5 * m - 0.5 * ((2.0 * std::f64::consts::PI).powi(3) * cov.determinant()).ln();
        }
        let joint: Vec<f64> = log_n.iter().zip(&model.components).map(|(l, c)| (l + c.weight.ln()).exp()).collect();
        let total: f64 = joint.iter().sum();
        (log_n, [joint[0] / total, joint[1] / total, joint[2] / total])
    };
    let (mut a, mut b, mut la, mut lb) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
    for p in pts.iter().step_by(37) {
        let x = p.map(f64::from);
        model.predict_proba_into(x, &mut a).unwrap();
        prepared.predict_proba_into(x, &mut b).unwrap();
        model.log_densities_into(x, &mut la).unwrap();
        prepared.log_densities_into(x, &mut lb).unwrap();
        assert_eq!((a, la), (b, lb));
        assert!((a.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let (log_n, proba) = textbook(x);
        for j in 0..3 {
            assert!(close(lb[j], log_n[j], 1e-9, 1e-9), "log N_{j}: {} vs {}", lb[j], log_n[j]);
            assert!(close(b[j], proba[j], 1e-9, 1e-12), "p({j} | x): {} vs {}", b[j], proba[j]);
        }
    }
}

#[test]
fn map_change_measures_moved_and_unexplained_attention() {
    use attn_core::gmm::map_change;
    let (mut pts, mut w) = three_blobs(5);
    // a point far from every blob, unattended when the model is fitted
    pts.push([5.0, 5.0, 5.0]);
    w.push(0.0);
    let model = fit_gmm(&pts, &w, &GmmParams::new(Components::Fixed(3))).unwrap();
    let same = map_change(&model, &pts, &w, &w).unwrap();
    assert_eq!((same.moved, same.unexplained), (0.0, 0.0));
    assert!(!same.calls_for_refit());
    // three times the same attention: the normalised map has not moved
    let tripled: Vec<f32> = w.iter().map(|v| v * 3.0).collect();
    let scaled = map_change(&model, &pts, &w, &tripled).unwrap();
    assert!(scaled.moved < 1e-6 && scaled.unexplained.abs() < 1e-6, "{scaled:?}");
    assert!(!scaled.calls_for_refit());
    // a tenth more attention, all on the far point: TV = 0.1 / 1.1 of the mass, and all of the new
    // attention is unexplained (the blobs' own points lie almost all within the 99 % ellipsoids)
    let total: f32 = w.iter().sum();
    let mut far = w.clone();
    *far.last_mut().unwrap() = 0.1 * total;
    let novel = map_change(&model, &pts, &w, &far).unwrap();
    assert!((novel.moved - 0.1 / 1.1).abs() < 1e-5, "{novel:?}");
    assert!(novel.unexplained > 0.9, "{novel:?}");
    assert!(novel.calls_for_refit());
    // no fitted attention (a model from elsewhere): everything has moved
    assert!(map_change(&model, &pts, &vec![0.0; pts.len()], &w).unwrap().calls_for_refit());
    assert!(map_change(&model, &pts, &w[1..], &w).is_err());
}

#[test]
fn log_likelihood_never_decreases() {
    let (pts, w) = three_blobs(2);
    for k in [2, 3, 5] {
        let params = GmmParams::new(Components::Fixed(k)).tolerance(1e-10).max_iterations(200);
        let model = fit_gmm(&pts, &w, &params).unwrap();
        for pair in model.report.log_likelihood_history.windows(2) {
            assert!(pair[1] >= pair[0] - 1e-9 * pair[0].abs(), "k = {k}: {} then {}", pair[0], pair[1]);
        }
    }
}

#[test]
fn scaling_every_weight_leaves_the_fit_unchanged() {
    let (pts, w) = three_blobs(3);
    let scaled: Vec<f32> = w.iter().map(|v| v * 37.5).collect();
    let params = GmmParams::new(Components::Fixed(3));
    let (a, b) = (fit_gmm(&pts, &w, &params).unwrap(), fit_gmm(&pts, &scaled, &params).unwrap());
    assert_eq!(a.report.iterations, b.report.iterations);
    for (ca, cb) in a.components.iter().zip(&b.components) {
        assert!(close(ca.weight, cb.weight, 1e-6, 0.0));
        for ax in 0..3 {
            assert!(close(ca.mean[ax], cb.mean[ax], 1e-6, 1e-9));
        }
    }
    assert!(close(a.report.log_likelihood, b.report.log_likelihood, 1e-6, 0.0));
}

#[test]
fn responsibilities_sum_to_one() {
    let (pts, w) = three_blobs(4);
    let model = fit_gmm(&pts, &w, &GmmParams::new(Components::Fixed(3)).background([-1.0; 3], [3.0; 3])).unwrap();
    let mut rng = Pcg64::seed_from_u64(9);
    let mut r = vec![0.0; 4];
    for _ in 0..500 {
        let x = [rng.random_range(-2.0..3.0), rng.random_range(-2.0..3.0), rng.random_range(-1.0..2.0)];
        model.predict_proba_into(x, &mut r).unwrap();
        let sum: f64 = r.iter().sum();
        assert!((sum - 1.0).abs() < 1e-12 && r.iter().all(|v| (0.0..=1.0).contains(v)), "{r:?}");
    }
}

#[test]
fn serial_and_parallel_fits_are_identical_and_seeded() {
    let (pts, w) = three_blobs(5);
    let p = GmmParams::new(Components::Fixed(4)).seed(11);
    let a = fit_gmm(&pts, &w, &p.clone().parallel(false)).unwrap();
    let b = fit_gmm(&pts, &w, &p.parallel(true)).unwrap();
    assert_eq!(a, b);
}

#[test]
fn grouped_model_fits_and_reports_its_objective() {
    let (pts, w) = three_blobs(6);
    let model = fit_gmm(&pts, &w, &GmmParams::new(Components::Fixed(3)).weight_model(WeightModel::Grouped)).unwrap();
    assert_eq!(model.report.weight_model, WeightModel::Grouped);
    assert!(model.report.log_likelihood.is_finite());
    // the three blobs are found either way
    let mut xs: Vec<f64> = model.components.iter().map(|c| c.mean[0] + c.mean[1]).collect();
    xs.sort_by(f64::total_cmp);
    assert!((xs[0] - 0.0).abs() < 0.1 && (xs[1] - 1.5).abs() < 0.1 && (xs[2] - 1.5).abs() < 0.1, "{xs:?}");
}

#[test]
fn model_json_round_trips() {
    let (pts, w) = three_blobs(7);
    let model = fit_gmm(&pts, &w, &GmmParams::new(Components::Fixed(3))).unwrap();
    let json = serde_json::to_string(&model).unwrap();
    let back: GaussianMixture = serde_json::from_str(&json).unwrap();
    assert_eq!(model, back);
    back.validate().unwrap();
}

#[test]
fn bad_input_gives_typed_errors_or_a_regularised_fit() {
    let fixed = |k| GmmParams::new(Components::Fixed(k));
    // fewer weighted points than components
    let e = fit_gmm(&[[0.0; 3], [1.0; 3]], &[1.0, 1.0], &fixed(3)).unwrap_err();
    assert_eq!(e, Error::TooFewPoints { points: 2, components: 3 });
    // all-zero weights
    assert_eq!(fit_gmm(&[[0.0; 3]; 10], &[0.0; 10], &fixed(1)).unwrap_err(), Error::ZeroWeights);
    // K = 0 and a length mismatch
    assert!(matches!(fit_gmm(&[[0.0; 3]; 10], &[1.0; 10], &fixed(0)), Err(Error::InvalidParameter { .. })));
    assert!(matches!(fit_gmm(&[[0.0; 3]; 10], &[1.0; 9], &fixed(1)), Err(Error::LengthMismatch { .. })));
    // duplicate points: every point the same; regularisation keeps the model finite
    let m = fit_gmm(&[[1.0, 2.0, 3.0]; 50], &[1.0; 50], &fixed(2)).unwrap();
    assert!(m.components.iter().all(|c| c.mean.iter().chain(c.covariance.iter().flatten()).all(|v| v.is_finite())));
    m.validate().unwrap();
    // a planar cluster (all z = 0): finite, positive definite
    let planar: Vec<[f32; 3]> = (0..400).map(|i| [(i % 20) as f32 * 0.01, (i / 20) as f32 * 0.01, 0.0]).collect();
    let m = fit_gmm(&planar, &vec![1.0; 400], &fixed(2)).unwrap();
    m.validate().unwrap();
    assert!(m.components.iter().all(|c| c.covariance[2][2] > 0.0 && c.covariance[2][2] < 1e-5));
}

/// A large, heavily attended object, a small lightly attended one 20 cm beside it, and a third
/// far away: with K = 3, k-means++ splits the large one and merges the small one into it;
/// started at the three objects' centres, each component stays on its object.
#[test]
fn seeds_keep_a_small_object_beside_a_large_one_its_own_component() {
    let mut rng = Pcg64::seed_from_u64(7);
    let (large, small, far) = ([0.0, 0.0, 1.0], [0.2, 0.0, 1.0], [2.0, 0.0, 1.0]);
    let mut pts = Vec::new();
    let mut w = Vec::new();
    let mut blob = |c: [f64; 3], sd: f64, n: usize, weight: f32| {
        let noise = Normal::new(0.0, sd).unwrap();
        for _ in 0..n {
            pts.push([0, 1, 2].map(|a| (c[a] + noise.sample(&mut rng)) as f32));
            w.push(weight);
        }
    };
    blob(large, 0.06, 600, 1.0);
    blob(small, 0.01, 20, 1.0);
    blob(far, 0.06, 600, 1.0);
    let nearest = |m: &GaussianMixture, c: [f64; 3]| {
        m.components
            .iter()
            .map(|k| (0..3).map(|a| (k.mean[a] - c[a]).powi(2)).sum::<f64>().sqrt())
            .fold(f64::INFINITY, f64::min)
    };
    let seeds: Vec<Seed> = [(large, 0.06), (small, 0.01), (far, 0.06)]
        .map(|(mean, sd)| Seed {
            mean,
            covariance: [0, 1, 2].map(|a| [0, 1, 2].map(|b| if a == b { sd * sd } else { 0.0 })),
        })
        .to_vec();
    for seed in 0..4 {
        let plain = fit_gmm(&pts, &w, &GmmParams::new(Components::Fixed(3)).seed(seed)).unwrap();
        let seeded = fit_gmm(&pts, &w, &GmmParams::new(Components::Fixed(3)).seed(seed).seeds(seeds.clone())).unwrap();
        assert!(nearest(&plain, small) > 0.1, "seed {seed}: k-means++ found the small object");
        assert!(nearest(&seeded, small) < 0.01, "seed {seed}: {}", nearest(&seeded, small));
    }
    // by BIC, no fewer components than seeds are tried
    let by_bic = fit_gmm(&pts, &w, &GmmParams::new(Components::Bic { min: 1, max: 5 }).seeds(seeds.clone())).unwrap();
    let tried: Vec<usize> = by_bic.report.bic_by_k.iter().map(|e| e.k).collect();
    assert_eq!(tried, [3, 4, 5]);
    assert!(nearest(&by_bic, small) < 0.01);
    // a seed that is not finite is refused before fitting
    let mut bad = seeds;
    bad[1].mean[0] = f64::NAN;
    assert!(matches!(
        fit_gmm(&pts, &w, &GmmParams::new(Components::Fixed(3)).seeds(bad)),
        Err(Error::InvalidParameter { name: "seeds", .. })
    ));
}

/// `add_seeds` keeps every component of the model and gives each seed one of its own: a model
/// of two of three blobs, given a seed at the third, ends with a component there.
#[test]
fn add_seeds_gives_an_unmodelled_blob_a_component() {
    let (pts, w) = three_blobs(2);
    let two: Vec<usize> = (0..600).collect();
    let (p2, w2): (Vec<[f32; 3]>, Vec<f32>) = two.iter().map(|&i| (pts[i], w[i])).unzip();
    let model = fit_gmm(&p2, &w2, &GmmParams::new(Components::Fixed(2))).unwrap();
    let third = [0.0, 1.5, 0.5];
    let seed = Seed { mean: [0.2, 1.3, 0.6], covariance: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]] };
    let grown = attn_core::gmm::add_seeds(&pts, &w, &model, &GmmParams::new(Components::Fixed(2)).seeds(vec![seed]))
        .unwrap()
        .unwrap();
    assert_eq!(grown.k(), 3);
    let dist = |m: [f64; 3], c: [f64; 3]| (0..3).map(|a| (m[a] - c[a]).powi(2)).sum::<f64>().sqrt();
    // the blobs' noise is 5 cm over 300 points: their means lie within 1 cm of the centres
    for c in [[0.0, 0.0, 1.0], [1.5, 0.0, 1.0], third] {
        assert!(grown.components.iter().any(|k| dist(k.mean, c) < 0.01), "{c:?}: {:?}", grown.components);
    }
    // nothing to fit: no attention
    assert!(
        attn_core::gmm::add_seeds(&pts, &vec![0.0; pts.len()], &model, &GmmParams::new(Components::Fixed(2)))
            .unwrap()
            .is_none()
    );
}
