//! The worst case of a scene's ray tree: how many rays one camera ray can become through
//! reflection and refraction, from the materials the meshes use, the maximum depth and the
//! weight cutoff, so that a scene asking for astronomically many rays is named before it is
//! rendered.

use super::Effects;
use crate::scene::Scene;

/// Above this many rays per camera ray (reflection and refraction rays, not counting shadow
/// rays), `whitted info` and `whitted render` warn: a scene of 640×480 pixels at 4 spp would
/// then trace more than 10^10 rays.
pub const WARN_RAYS_PER_CAMERA_RAY: f64 = 1e4;

/// The worst case of a scene's ray tree.
#[derive(Clone, Debug, PartialEq)]
pub struct RayTree {
    /// The most rays one camera ray can become, itself included, if every hit met the
    /// material that spawns the most (an upper bound; `f64` because it can pass 2^64).
    pub rays_per_camera_ray: f64,
    /// The materials (by name) that reflect and transmit at once, so that each hit on them
    /// spawns two rays: the tree branches there.
    pub branching: Vec<String>,
    /// The materials that reflect or transmit at all.
    pub spawning: Vec<String>,
}

impl RayTree {
    /// Whether the tree is large enough to warn about ([`WARN_RAYS_PER_CAMERA_RAY`]).
    pub fn is_huge(&self) -> bool {
        self.rays_per_camera_ray > WARN_RAYS_PER_CAMERA_RAY
    }

    /// The warning for a huge tree: the figure, what makes it, and what would shrink it.
    pub fn warning(&self, scene: &Scene) -> String {
        let r = &scene.render;
        let names = if self.branching.is_empty() {
            &self.spawning
        } else {
            &self.branching
        };
        format!(
            "each camera ray can become up to {:.3e} rays (more than {:.0e}): material(s) {} \
             {} up to depth {} with min_weight {}; lower max_depth, k_r or k_t, or raise \
             min_weight (the render stays interruptible with Ctrl-C)",
            self.rays_per_camera_ray,
            WARN_RAYS_PER_CAMERA_RAY,
            names.join(", "),
            if self.branching.is_empty() {
                "reflect or transmit"
            } else {
                "both reflect and transmit"
            },
            r.max_depth,
            r.min_weight
        )
    }
}

impl Effects {
    /// The worst case of `scene`'s ray tree under this plan: at every hit the largest `k_r`
    /// and the largest `k_t` of the materials in use, both spawned when some material
    /// reflects and transmits at once, each only while the path's weight stays at or above
    /// `min_weight` (always for the ungated plan) and the depth below `max_depth`.
    pub fn ray_tree(&self, scene: &Scene) -> RayTree {
        let used: Vec<usize> = {
            let mut u: Vec<usize> = scene.meshes.iter().map(|m| m.material as usize).collect();
            u.sort_unstable();
            u.dedup();
            u
        };
        let (mut kr, mut kt) = (0.0f64, 0.0f64);
        let (mut branching, mut spawning) = (Vec::new(), Vec::new());
        for &i in &used {
            let Some(m) = scene.materials.get(i) else {
                continue;
            };
            let r = if self.reflection { m.kr as f64 } else { 0.0 };
            let t = if self.refraction { m.kt as f64 } else { 0.0 };
            kr = kr.max(r);
            kt = kt.max(t);
            if r > 0.0 && t > 0.0 {
                branching.push(m.name.clone());
            }
            if r > 0.0 || t > 0.0 {
                spawning.push(m.name.clone());
            }
        }
        let min_weight = if self.gated {
            scene.render.min_weight as f64
        } else {
            0.0
        };
        let depth = scene.render.max_depth as usize;
        let both = !branching.is_empty();
        // rays[i][j]: the subtree of a ray reached through i reflections and j refractions,
        // of weight kr^i kt^j at depth i + j; filled from the deepest level up.
        let mut rays = vec![vec![0.0f64; depth + 2]; depth + 2];
        for d in (0..=depth).rev() {
            for i in 0..=d {
                let j = d - i;
                let w = kr.powi(i as i32) * kt.powi(j as i32);
                let spawns = |k: f64| d < depth && k > 0.0 && w * k >= min_weight;
                let r = if spawns(kr) { rays[i + 1][j] } else { 0.0 };
                let t = if spawns(kt) { rays[i][j + 1] } else { 0.0 };
                rays[i][j] = 1.0 + if both { r + t } else { r.max(t) };
            }
        }
        RayTree {
            rays_per_camera_ray: rays[0][0],
            branching,
            spawning,
        }
    }
}
