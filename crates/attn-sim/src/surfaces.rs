//! Sampling the surfaces of simple solids into points, with sensor-like noise.

use nalgebra::{Rotation3, Vector3};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

/// Points on the surface of an oriented box (all six faces), about `spacing` apart.
pub fn box_surface(
    center: Vector3<f64>,
    size: Vector3<f64>,
    yaw: f64,
    spacing: f64,
    rng: &mut Pcg64,
    out: &mut Vec<[f32; 3]>,
) {
    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
    let h = size / 2.0;
    // each face: (normal axis, sign); sample a grid with jitter
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let (nu, nv) = (((size[u] / spacing).ceil() as usize).max(1), ((size[v] / spacing).ceil() as usize).max(1));
        for sign in [-1.0, 1.0] {
            for i in 0..nu {
                for j in 0..nv {
                    let mut p = Vector3::zeros();
                    p[axis] = sign * h[axis];
                    p[u] = -h[u] + (i as f64 + rng.random::<f64>()) * size[u] / nu as f64;
                    p[v] = -h[v] + (j as f64 + rng.random::<f64>()) * size[v] / nv as f64;
                    let w = center + rot * p;
                    out.push([w.x as f32, w.y as f32, w.z as f32]);
                }
            }
        }
    }
}

/// Points on a vertical cylinder's side and top (a bottle), `spacing` apart.
pub fn cylinder_surface(
    base: Vector3<f64>,
    radius: f64,
    height: f64,
    spacing: f64,
    rng: &mut Pcg64,
    out: &mut Vec<[f32; 3]>,
) {
    let around = ((std::f64::consts::TAU * radius / spacing).ceil() as usize).max(6);
    let up = ((height / spacing).ceil() as usize).max(1);
    for i in 0..around {
        for j in 0..up {
            let a = (i as f64 + rng.random::<f64>()) / around as f64 * std::f64::consts::TAU;
            let z = (j as f64 + rng.random::<f64>()) / up as f64 * height;
            out.push([(base.x + radius * a.cos()) as f32, (base.y + radius * a.sin()) as f32, (base.z + z) as f32]);
        }
    }
    let disc = ((std::f64::consts::PI * radius * radius) / (spacing * spacing)).ceil() as usize;
    for _ in 0..disc.max(3) {
        let (r, a) = (radius * rng.random::<f64>().sqrt(), rng.random::<f64>() * std::f64::consts::TAU);
        out.push([(base.x + r * a.cos()) as f32, (base.y + r * a.sin()) as f32, (base.z + height) as f32]);
    }
}

/// Points on a sphere's surface, about `spacing` apart (uniform over the area).
pub fn sphere_surface(center: Vector3<f64>, radius: f64, spacing: f64, rng: &mut Pcg64, out: &mut Vec<[f32; 3]>) {
    let n = ((4.0 * std::f64::consts::PI * radius * radius) / (spacing * spacing)).ceil() as usize;
    for _ in 0..n.max(6) {
        // uniform on the sphere: z uniform in [−1, 1], the azimuth uniform
        let z: f64 = rng.random_range(-1.0..=1.0);
        let a = rng.random::<f64>() * std::f64::consts::TAU;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let p = center + Vector3::new(r * a.cos(), r * a.sin(), z) * radius;
        out.push([p.x as f32, p.y as f32, p.z as f32]);
    }
}

/// Adds isotropic Gaussian noise (σ metres) to every point, as a depth sensor would.
pub fn add_noise(points: &mut [[f32; 3]], sigma: f64, rng: &mut Pcg64) {
    let Ok(n) = Normal::new(0.0, sigma) else { return };
    if sigma <= 0.0 {
        return;
    }
    for p in points {
        for c in p.iter_mut() {
            *c += n.sample(rng) as f32;
        }
    }
}
