//! Serial and parallel frames agree (per point exactly; the mass within 1e-5 relative).

use std::sync::Arc;

use attn_core::{Accumulation, AttentionMap, Envelope, FovParams, Kernel, MapParams, OcclusionParams, PointCloud};
use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::util::{at, random_pose, uniform_box};

#[test]
fn serial_and_parallel_agree_in_every_mode() {
    let cloud = Arc::new(PointCloud::new(&uniform_box(50_000, 7)).unwrap());
    let modes = [
        Accumulation::Cumulative,
        Accumulation::Immediate,
        Accumulation::Decay { half_life: 0.3 },
        Accumulation::Window { width: 0.25 },
    ];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    for (k, mode) in modes.into_iter().enumerate() {
        let env = [Envelope::default(), Envelope::cone_deg(70.0), Envelope::cylinder(0.5), Envelope::default()][k];
        let fov = FovParams::new(env).kernel(Kernel::Gaussian { tau: 4.0 }).check().unwrap();
        let mut params = MapParams::new(mode);
        if k == 3 {
            params = params.occlusion(OcclusionParams::default());
        }
        let mut serial = AttentionMap::new(cloud.clone(), fov, params.parallel(false)).unwrap();
        let mut parallel = AttentionMap::new(cloud.clone(), fov, params.parallel(true)).unwrap();
        let mut rng = Pcg64::seed_from_u64(k as u64);
        for frame in 0..20 {
            let pose = at(frame as f64 * 0.05, random_pose(&mut rng));
            let a = serial.update(&pose).unwrap();
            let b = pool.install(|| parallel.update(&pose)).unwrap();
            assert_eq!(a.points_in_view, b.points_in_view);
            assert!((a.attention_mass - b.attention_mass).abs() <= 1e-5 * a.attention_mass.max(1e-12));
        }
        let (s, p) = (serial.values(), parallel.values());
        for (x, y) in s.iter().zip(&p) {
            assert!((x - y).abs() <= 1e-5 * x.abs().max(1e-12), "{mode:?}: {x} vs {y}");
        }
    }
}
