//! A TF buffer: the tree of frames, static and dynamic edges, and interpolated lookups.

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

/// One transform of an edge: `T_parent_child` at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample {
    t_ns: u64,
    translation: Vector3<f64>,
    rotation: UnitQuaternion<f64>,
}

#[derive(Debug, Clone)]
struct Edge {
    parent: String,
    is_static: bool,
    samples: Vec<Sample>,
}

/// The TF tree of a log: for each child frame, its parent and the transforms `T_parent_child`
/// over time.
///
/// Lookups interpolate dynamic edges (linear in translation, slerp in rotation) and hold the
/// nearest sample for up to `tolerance_ns` beyond the first or last one (tf2 itself refuses to
/// extrapolate; a little slack absorbs publishers with different rates).
#[derive(Debug, Clone, Default)]
pub struct TfBuffer {
    edges: BTreeMap<String, Edge>,
    sorted: bool,
}

/// A transform that could not be added.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TfInsertError {
    /// The child already has another parent (a TF tree has one parent per frame).
    SecondParent {
        /// The child.
        child: String,
        /// Its parent so far.
        parent: String,
    },
    /// A non-finite or zero rotation or translation.
    Invalid,
}

impl TfBuffer {
    /// An empty buffer.
    pub fn new() -> Self {
        TfBuffer::default()
    }

    /// Adds `T_parent_child` at `t_ns` (`xyzw` quaternion, normalised here).
    ///
    /// # Errors
    /// [`TfInsertError`] for a second parent or invalid numbers; the transform is not added.
    pub fn insert(
        &mut self,
        parent: &str,
        child: &str,
        t_ns: u64,
        translation: [f64; 3],
        xyzw: [f64; 4],
        is_static: bool,
    ) -> Result<(), TfInsertError> {
        let norm = xyzw.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm > 1e-9 && norm.is_finite()) || translation.iter().any(|v| !v.is_finite()) {
            return Err(TfInsertError::Invalid);
        }
        let rotation = UnitQuaternion::from_quaternion(Quaternion::new(xyzw[3], xyzw[0], xyzw[1], xyzw[2]));
        let sample = Sample { t_ns, translation: Vector3::from(translation), rotation };
        let edge = self.edges.entry(child.to_owned()).or_insert_with(|| Edge {
            parent: parent.to_owned(),
            is_static,
            samples: Vec::new(),
        });
        if edge.parent != parent {
            return Err(TfInsertError::SecondParent { child: child.to_owned(), parent: edge.parent.clone() });
        }
        if is_static {
            // a static edge keeps its latest value
            edge.is_static = true;
            edge.samples.clear();
        }
        edge.samples.push(sample);
        self.sorted = false;
        Ok(())
    }

    fn sort(&mut self) {
        if !self.sorted {
            for e in self.edges.values_mut() {
                e.samples.sort_by_key(|s| s.t_ns);
            }
            self.sorted = true;
        }
    }

    /// Every frame named in the tree, sorted.
    pub fn frames(&self) -> Vec<String> {
        let mut all: Vec<String> =
            self.edges.keys().cloned().chain(self.edges.values().map(|e| e.parent.clone())).collect();
        all.sort();
        all.dedup();
        all
    }

    /// The parent of a frame, if it has one.
    pub fn parent_of(&self, frame: &str) -> Option<String> {
        self.edges.get(frame).map(|e| e.parent.clone())
    }

    /// Whether the frame appears in the tree.
    pub fn has_frame(&self, frame: &str) -> bool {
        self.edges.contains_key(frame) || self.edges.values().any(|e| e.parent == frame)
    }

    /// The frames from `frame` up to its root, `frame` first.
    fn ancestors(&self, frame: &str) -> Vec<String> {
        let mut out = vec![frame.to_owned()];
        let mut current = frame;
        while let Some(e) = self.edges.get(current) {
            if out.contains(&e.parent) {
                break; // a cycle: stop
            }
            out.push(e.parent.clone());
            current = &e.parent;
        }
        out
    }

    /// The frames from the common ancestor down to `head` and to `world`, or why there is none.
    fn chain(&self, world: &str, head: &str) -> Result<(Vec<String>, Vec<String>), String> {
        for (f, what) in [(world, "world"), (head, "head")] {
            if !self.has_frame(f) {
                return Err(format!("the {what} frame `{f}` is not in the TF tree"));
            }
        }
        let up_head = self.ancestors(head);
        let up_world = self.ancestors(world);
        let Some(common) = up_head.iter().find(|f| up_world.contains(f)).cloned() else {
            return Err(format!(
                "`{head}` (root `{}`) and `{world}` (root `{}`) are in different trees",
                up_head.last().map_or("", String::as_str),
                up_world.last().map_or("", String::as_str)
            ));
        };
        let cut = |v: Vec<String>| {
            let i = v.iter().position(|f| *f == common).unwrap_or(v.len());
            v[..i].to_vec()
        };
        Ok((cut(up_head), cut(up_world)))
    }

    /// Checks that `world` → `head` can be resolved.
    ///
    /// # Errors
    /// A sentence saying why not.
    pub fn check_chain(&self, world: &str, head: &str) -> Result<(), String> {
        self.chain(world, head).map(|_| ())
    }

    /// `T_child_parent`-free lookup of an edge `T_parent_child` at `t`.
    fn edge_at(&self, child: &str, t: u64, tolerance_ns: u64) -> Option<Isometry3<f64>> {
        let e = self.edges.get(child)?;
        let s = &e.samples;
        let iso = |s: &Sample| Isometry3::from_parts(Translation3::from(s.translation), s.rotation);
        if e.is_static || s.len() == 1 {
            let only = s.last()?;
            return (e.is_static || only.t_ns.abs_diff(t) <= tolerance_ns).then(|| iso(only));
        }
        let i = s.partition_point(|x| x.t_ns <= t);
        if i == 0 {
            return (s[0].t_ns - t <= tolerance_ns).then(|| iso(&s[0]));
        }
        if i == s.len() {
            let last = &s[s.len() - 1];
            return (t - last.t_ns <= tolerance_ns).then(|| iso(last));
        }
        let (a, b) = (&s[i - 1], &s[i]);
        if a.t_ns == b.t_ns {
            return Some(iso(b));
        }
        let f = (t - a.t_ns) as f64 / (b.t_ns - a.t_ns) as f64;
        let translation = a.translation.lerp(&b.translation, f);
        let rotation =
            a.rotation.try_slerp(&b.rotation, f, 1e-9).unwrap_or(if f < 0.5 { a.rotation } else { b.rotation });
        Some(Isometry3::from_parts(Translation3::from(translation), rotation))
    }

    /// `T_world_head` at `t`, or `None` when an edge has no transform near enough to `t`.
    pub fn lookup(&mut self, world: &str, head: &str, t: u64, tolerance_ns: u64) -> Option<Isometry3<f64>> {
        self.sort();
        let (down_head, down_world) = self.chain(world, head).ok()?;
        // T_common_x = Π over the edges from the common ancestor down to x
        let compose = |path: &[String]| -> Option<Isometry3<f64>> {
            let mut t_common_x = Isometry3::identity();
            for child in path.iter().rev() {
                t_common_x *= self.edge_at(child, t, tolerance_ns)?;
            }
            Some(t_common_x)
        };
        Some(compose(&down_world)?.inverse() * compose(&down_head)?)
    }

    /// The times at which the head frame moves: the samples of the first dynamic edge on the way
    /// from `head` up to the common ancestor, or of the first one on the world side; a single
    /// time 0 when the whole chain is static.
    pub fn sample_times(&mut self, world: &str, head: &str) -> Vec<u64> {
        self.sort();
        let Ok((down_head, down_world)) = self.chain(world, head) else { return Vec::new() };
        for child in down_head.iter().chain(&down_world) {
            if let Some(e) = self.edges.get(child)
                && !e.is_static
            {
                return e.samples.iter().map(|s| s.t_ns).collect();
            }
        }
        vec![0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_compose_and_interpolate() {
        let mut tf = TfBuffer::new();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        // map → odom: +1 m in x (static); odom → base: moves from 0 to 2 m in y over 1 s, turning 90°
        tf.insert("map", "odom", 0, [1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], true).unwrap();
        tf.insert("odom", "base", 0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], false).unwrap();
        tf.insert("odom", "base", 1_000_000_000, [0.0, 2.0, 0.0], [0.0, 0.0, h, h], false).unwrap();
        // base → camera: 0.5 m forward
        tf.insert("base", "camera", 0, [0.5, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], true).unwrap();
        let p = tf.lookup("map", "camera", 500_000_000, 0).unwrap();
        // at 0.5 s: base at (1, 1, 0) turned 45°, camera 0.5 m ahead of it
        let a = std::f64::consts::FRAC_PI_4;
        assert!((p.translation.vector - Vector3::new(1.0 + 0.5 * a.cos(), 1.0 + 0.5 * a.sin(), 0.0)).norm() < 1e-9);
        // the inverse direction: camera → map
        let q = tf.lookup("camera", "map", 500_000_000, 0).unwrap();
        assert!((q * p).translation.vector.norm() < 1e-9);
        // outside the samples, beyond the tolerance: no transform
        assert!(tf.lookup("map", "camera", 2_000_000_000, 0).is_none());
        assert!(tf.lookup("map", "camera", 2_000_000_000, 1_000_000_000).is_some());
        assert_eq!(tf.sample_times("map", "camera"), vec![0, 1_000_000_000]);
    }

    #[test]
    fn unknown_frames_and_second_parents_are_reported() {
        let mut tf = TfBuffer::new();
        tf.insert("a", "b", 0, [0.0; 3], [0.0, 0.0, 0.0, 1.0], true).unwrap();
        tf.insert("x", "y", 0, [0.0; 3], [0.0, 0.0, 0.0, 1.0], true).unwrap();
        assert!(tf.check_chain("a", "nope").unwrap_err().contains("not in the TF tree"));
        assert!(tf.check_chain("a", "y").unwrap_err().contains("different trees"));
        assert!(matches!(
            tf.insert("c", "b", 0, [0.0; 3], [0.0, 0.0, 0.0, 1.0], true),
            Err(TfInsertError::SecondParent { .. })
        ));
        assert_eq!(
            tf.insert("a", "z", 0, [f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], true),
            Err(TfInsertError::Invalid)
        );
    }
}
