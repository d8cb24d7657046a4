//! The pose between two frames from `/tf` and `/tf_static`, through any chain of frames.

use crate::interpolate;
use crate::messages::TransformStamped;
use skillseg_core::nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use std::collections::HashMap;

/// The transforms of one child frame in its parent, over time.
#[derive(Clone, Debug, Default)]
pub struct Edge {
    /// The parent frame.
    pub parent: String,
    /// Stamps of the dynamic transforms, strictly increasing (ns).
    pub stamps: Vec<i64>,
    translations: Vec<Vector3<f64>>,
    rotations: Vec<UnitQuaternion<f64>>,
    /// The latest static transform, used when there are no dynamic ones.
    fixed: Option<Isometry3<f64>>,
}

impl Edge {
    /// The child in the parent at `stamp`: interpolated, held outside its stamps.
    fn at(&self, stamp: i64) -> Isometry3<f64> {
        if self.stamps.is_empty() {
            return self.fixed.unwrap_or_else(Isometry3::identity);
        }
        Isometry3::from_parts(
            Translation3::from(interpolate::linear(&self.stamps, &self.translations, stamp)),
            interpolate::slerp(&self.stamps, &self.rotations, stamp),
        )
    }
}

/// Every frame's transform in its parent, as recorded.
#[derive(Clone, Debug, Default)]
pub struct TfTree {
    edges: HashMap<String, Edge>,
}

/// A unit rotation from ROS's `x, y, z, w`, if it has unit length up to `tolerance`.
pub fn rotation(xyzw: [f64; 4], tolerance: f64) -> Result<UnitQuaternion<f64>, String> {
    let quaternion = Quaternion::new(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
    let norm = quaternion.norm();
    if (norm - 1.0).abs() > tolerance {
        return Err(format!(
            "the orientation quaternion has length {norm}, not 1 (an unset or wrong pose?)"
        ));
    }
    Ok(UnitQuaternion::new_normalize(quaternion))
}

/// One link of a chain: an edge, used forwards (child in parent) or inverted.
struct Link<'a> {
    edge: &'a Edge,
    inverted: bool,
}

/// The links from one frame to another, evaluated at any stamp.
pub struct Chain<'a> {
    links: Vec<Link<'a>>,
    /// The dynamic edges along the way, named `parent -> child`, for the report.
    pub dynamic: Vec<(String, &'a [i64])>,
}

impl Chain<'_> {
    /// The child frame in the parent frame at `stamp`.
    pub fn at(&self, stamp: i64) -> Isometry3<f64> {
        self.links.iter().fold(Isometry3::identity(), |pose, link| {
            let step = link.edge.at(stamp);
            pose * if link.inverted { step.inverse() } else { step }
        })
    }
}

impl TfTree {
    /// Adds a transform of `/tf` (dynamic) or `/tf_static`.
    pub fn add(
        &mut self,
        transform: &TransformStamped,
        is_static: bool,
        tolerance: f64,
    ) -> Result<(), String> {
        let rotation = rotation(transform.rotation_xyzw, tolerance)?;
        let translation = Vector3::from(transform.translation);
        let edge = self
            .edges
            .entry(transform.child_frame_id.clone())
            .or_default();
        edge.parent.clone_from(&transform.header.frame_id);
        if is_static {
            edge.fixed = Some(Isometry3::from_parts(
                Translation3::from(translation),
                rotation,
            ));
        } else {
            edge.stamps.push(transform.header.stamp_ns);
            edge.translations.push(translation);
            edge.rotations.push(rotation);
        }
        Ok(())
    }

    /// Sorts every edge's transforms by stamp and drops repeated stamps (a broadcaster sending
    /// the same transform twice), keeping the first.
    pub fn finish(&mut self) {
        for edge in self.edges.values_mut() {
            let mut order: Vec<usize> = (0..edge.stamps.len()).collect();
            order.sort_by_key(|&i| edge.stamps[i]);
            order.dedup_by_key(|i| edge.stamps[*i]);
            edge.translations = order.iter().map(|&i| edge.translations[i]).collect();
            edge.rotations = order.iter().map(|&i| edge.rotations[i]).collect();
            edge.stamps = order.iter().map(|&i| edge.stamps[i]).collect();
        }
    }

    /// The frames from `frame` up to its root, `frame` first.
    fn ancestors(&self, frame: &str) -> Vec<String> {
        let mut path = vec![frame.to_owned()];
        while let Some(edge) = self.edges.get(path[path.len() - 1].as_str()) {
            // A cycle in a broken tf tree must not loop forever.
            if path.contains(&edge.parent) {
                break;
            }
            path.push(edge.parent.clone());
        }
        path
    }

    /// The chain giving `child` in `parent`; the error lists the frames known.
    pub fn chain(&self, parent: &str, child: &str) -> Result<Chain<'_>, String> {
        let up_from_child = self.ancestors(child);
        let up_from_parent = self.ancestors(parent);
        let Some((child_steps, parent_steps)) =
            up_from_child.iter().enumerate().find_map(|(i, frame)| {
                up_from_parent
                    .iter()
                    .position(|f| f == frame)
                    .map(|j| (i, j))
            })
        else {
            let mut frames: Vec<&str> = self
                .edges
                .iter()
                .flat_map(|(child, edge)| [child.as_str(), edge.parent.as_str()])
                .collect();
            frames.sort_unstable();
            frames.dedup();
            return Err(format!(
                "no chain of transforms from frame `{parent}` to frame `{child}` (frames in the \
                 bag: {})",
                if frames.is_empty() {
                    "none".to_owned()
                } else {
                    frames.join(", ")
                }
            ));
        };
        let mut links = Vec::new();
        let mut dynamic = Vec::new();
        // parent -> common: inverted edges from the parent upwards.
        for frame in &up_from_parent[..parent_steps] {
            links.push((frame, true));
        }
        // common -> child: forward edges, from the top down.
        for frame in up_from_child[..child_steps].iter().rev() {
            links.push((frame, false));
        }
        let links = links
            .into_iter()
            .map(|(frame, inverted)| {
                let edge = &self.edges[frame.as_str()];
                if !edge.stamps.is_empty() {
                    dynamic.push((format!("{} -> {frame}", edge.parent), &edge.stamps[..]));
                }
                Link { edge, inverted }
            })
            .collect();
        Ok(Chain { links, dynamic })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::Header;

    fn transform(parent: &str, child: &str, stamp_ns: i64, x: f64, yaw: f64) -> TransformStamped {
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        TransformStamped {
            header: Header {
                stamp_ns,
                frame_id: parent.into(),
            },
            child_frame_id: child.into(),
            translation: [x, 0.0, 0.0],
            rotation_xyzw: [q.i, q.j, q.k, q.w],
        }
    }

    #[test]
    fn chains_compose_static_and_dynamic_links() {
        let mut tree = TfTree::default();
        // world -> base (static), base -> flange (moving), flange -> sensor (static), and a
        // camera hanging off world.
        tree.add(&transform("world", "base", 0, 1.0, 0.0), true, 0.01)
            .unwrap();
        tree.add(&transform("base", "flange", 0, 0.5, 0.0), false, 0.01)
            .unwrap();
        tree.add(
            &transform("base", "flange", 100, 0.5, std::f64::consts::FRAC_PI_2),
            false,
            0.01,
        )
        .unwrap();
        tree.add(&transform("flange", "sensor", 0, 0.1, 0.0), true, 0.01)
            .unwrap();
        tree.add(&transform("world", "camera", 0, -2.0, 0.0), true, 0.01)
            .unwrap();
        tree.finish();
        let chain = tree.chain("base", "sensor").unwrap();
        assert_eq!(chain.dynamic.len(), 1);
        // At 100 ns the flange is turned by 90°, so the sensor's 0.1 m points along y.
        let pose = chain.at(100);
        assert!((pose.translation.vector - Vector3::new(0.5, 0.1, 0.0)).norm() < 1e-12);
        // Halfway, slerp gives 45°.
        assert!((chain.at(50).rotation.angle() - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        // Across the tree: the sensor seen from the camera.
        let pose = tree.chain("camera", "sensor").unwrap().at(0);
        assert!((pose.translation.vector - Vector3::new(3.0 + 0.6, 0.0, 0.0)).norm() < 1e-12);
        let err = tree.chain("base", "gripper").err().unwrap();
        assert!(err.contains("flange"), "{err}");
    }
}
