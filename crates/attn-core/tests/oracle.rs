//! The BVH path (cull, skip fully-inside leaves, rayon) against a plain loop over every point.

use std::sync::Arc;

use attn_core::fov::ViewFrame;
use attn_core::{Envelope, FovParams, Kernel, PointCloud};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::util::{at, immediate_map, random_pose, uniform_box};

fn envelope_strategy() -> impl Strategy<Value = Envelope> {
    prop_oneof![
        (10.0f64..170.0, 10.0f64..170.0).prop_map(|(h, v)| Envelope::pyramid_deg(h, v)),
        (5.0f64..170.0).prop_map(Envelope::cone_deg),
        (0.05f64..1.5).prop_map(Envelope::cylinder),
    ]
}

fn kernel_strategy() -> impl Strategy<Value = Kernel> {
    prop_oneof![(1.0f64..12.0).prop_map(|tau| Kernel::Gaussian { tau }), Just(Kernel::Uniform), Just(Kernel::Taper)]
}

/// Veronese eq. 1 and the DESIGN's envelopes written out again, independently of the library, in f64.
/// Returns the attention and its rounding sensitivity: how much the f32 evaluation may differ
/// relatively, given an absolute error `delta` of the f32 head-frame coordinates (a narrow
/// Gaussian amplifies it by |x|/σ²).
fn independent_attention(
    env: &Envelope,
    kernel: &Kernel,
    near: f64,
    far: f64,
    q: [f64; 3],
    delta: f64,
) -> Option<(f64, f64)> {
    let [x, y, z] = q;
    if z < near || z > far {
        return Some((0.0, 0.0));
    }
    let (inside, wx, wy) = match *env {
        Envelope::Pyramid { aperture_h, aperture_v } => {
            let (wx, wy) = (z * (aperture_h / 2.0).tan(), z * (aperture_v / 2.0).tan());
            (x.abs() <= wx && y.abs() <= wy, wx, wy)
        }
        Envelope::Cone { aperture } => {
            let w = z * (aperture / 2.0).tan();
            (x.hypot(y) <= w, w, w)
        }
        Envelope::Cylinder { radius } => (x.hypot(y) <= radius, radius, radius),
    };
    // Points within 1e-4 (relative) of the boundary may fall either side in f32: skip them.
    let margin = |a: f64, w: f64| (a - w).abs() < 1e-4 * w.max(1e-3);
    let on_edge = match env {
        Envelope::Pyramid { .. } => margin(x.abs(), wx) || margin(y.abs(), wy),
        _ => margin(x.hypot(y), wx),
    } || (z - near).abs() < 1e-5
        || (z - far).abs() < 1e-5;
    if on_edge {
        return None;
    }
    if !inside {
        return Some((0.0, 0.0));
    }
    Some(match *kernel {
        Kernel::Uniform => (1.0, 0.0),
        Kernel::Gaussian { tau } => {
            let (sx, sy) = match *env {
                Envelope::Pyramid { aperture_h, aperture_v } => {
                    (z * (aperture_h / (2.0 * tau)).tan(), z * (aperture_v / (2.0 * tau)).tan())
                }
                Envelope::Cone { aperture } => (z * (aperture / (2.0 * tau)).tan(), z * (aperture / (2.0 * tau)).tan()),
                Envelope::Cylinder { radius } => (radius / tau, radius / tau),
            };
            let v = (-0.5 * (x * x / (sx * sx) + y * y / (sy * sy))).exp() / (2.0 * std::f64::consts::PI * sx * sy);
            (v, 2.0 * (x.abs() / (sx * sx) + y.abs() / (sy * sy)) * delta)
        }
        Kernel::Taper => {
            let v = (1.0 - ((x / wx).powi(2) + (y / wy).powi(2)).sqrt()).max(0.0);
            // dρ = δ/w: near the edge 1 − ρ is small and its relative error large
            (v, if v > 0.0 { 2.0 * delta / (wx.min(wy) * v) } else { 0.0 })
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 48,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed),
        ..ProptestConfig::default()
    })]

    #[test]
    fn bvh_path_equals_brute_force(seed in 0u64..10_000, env in envelope_strategy(), kernel in kernel_strategy(),
                                    far in 1.0f64..6.0) {
        let pts = uniform_box(6_000, seed);
        let cloud = Arc::new(PointCloud::new(&pts).unwrap());
        let params = FovParams::new(env).kernel(kernel).far(far);
        let fov = params.check().unwrap();
        let mut rng = Pcg64::seed_from_u64(seed ^ 0x5eed);
        let mut map = immediate_map(&cloud, params, true);
        for frame in 0..4 {
            let pose = random_pose(&mut rng);
            let stats = map.update(&at(frame as f64, pose)).unwrap();
            let got = map.values();
            // Oracle 1: the library's own per-point test on every point (isolates the culling).
            let view = ViewFrame::new(&fov, &pose);
            let mut in_view = 0u32;
            for (i, p) in pts.iter().enumerate() {
                let q = view.to_head(attn_core::math::GVec3::from_array(*p));
                let expected = fov.attention(q);
                in_view += u32::from(fov.contains(q));
                prop_assert_eq!(got[i], expected, "point {} {:?}", i, p);
            }
            prop_assert_eq!(stats.points_in_view, in_view);
            // Oracle 2: the formulas written out independently, in f64 with nalgebra.
            let pose64: nalgebra::Isometry3<f64> = nalgebra::convert(pose);
            for (i, p) in pts.iter().enumerate() {
                let q = pose64.inverse_transform_point(&nalgebra::Point3::new(p[0] as f64, p[1] as f64, p[2] as f64));
                // f32 transform error: a few ulps of the coordinates' magnitude
                let delta = 4e-7 * (1.0 + pose64.translation.vector.norm() + q.coords.norm());
                if let Some((expected, sensitivity)) = independent_attention(&env, &kernel, 0.05, far, [q.x, q.y, q.z], delta) {
                    let diff = (f64::from(got[i]) - expected).abs();
                    prop_assert!(diff <= (1e-4 + sensitivity) * expected + 1e-6, "point {} got {} expected {}", i, got[i], expected);
                }
            }
        }
    }
}
