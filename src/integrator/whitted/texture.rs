//! The texture step of shading: after the gather, for the lanes whose material has colour
//! maps (and only when the plan says some material has them), each lane's texture
//! coordinates interpolated from its barycentrics and its diffuse, specular and emitted
//! colours looked up. Lanes of untextured materials are not touched, so their shading is
//! what it was without this step, bit for bit.

use super::wave::SurfaceLanes;
use super::TileIntegrator;
use crate::ray::{Hit, LANES};
use crate::scene::texture::{texcoord, TexturedColours};
use crate::scene::{Material, MaterialTextures};
use crate::shading::MaterialLanes;

/// The textured colours of the lanes that have them.
pub(super) struct TexturedLanes {
    /// Which lanes are textured.
    pub(super) on: [bool; LANES],
    pub(super) colours: [TexturedColours; LANES],
}

impl TexturedLanes {
    /// Puts the textured colours into the lanes of `m` that have them.
    #[inline(always)]
    pub(super) fn apply(&self, m: &mut MaterialLanes) {
        for i in 0..LANES {
            if self.on[i] {
                m.diffuse_color.set(i, self.colours[i].diffuse);
                m.specular_color.set(i, self.colours[i].specular);
            }
        }
    }

    /// Lane `i`'s material with its textured colours, if the lane is textured. The copy
    /// allocates nothing (the name is left empty, the maps out: neither is read by shading).
    #[inline(always)]
    pub(super) fn material(&self, i: usize, m: &Material) -> Option<Material> {
        self.on[i].then(|| {
            let c = self.colours[i];
            Material {
                name: String::new(),
                diffuse_color: c.diffuse,
                specular_color: c.specular,
                emission: c.emission,
                textures: MaterialTextures::default(),
                ..*m
            }
        })
    }
}

impl TileIntegrator<'_> {
    /// The texture lookups of `lanes`, or `None` when no lane's material has colour maps.
    #[inline(never)]
    pub(super) fn texture_lanes(&self, lanes: &SurfaceLanes) -> Option<TexturedLanes> {
        let materials = &self.scene.materials;
        let textured = |i: usize| materials[lanes.material[i] as usize].textures.colours();
        if !(0..lanes.n).any(textured) {
            return None;
        }
        let mut out = TexturedLanes {
            on: [false; LANES],
            colours: [TexturedColours {
                diffuse: glam::Vec3::ZERO,
                specular: glam::Vec3::ZERO,
                emission: glam::Vec3::ZERO,
            }; LANES],
        };
        for i in 0..lanes.n {
            if !textured(i) {
                continue;
            }
            let m = &materials[lanes.material[i] as usize];
            let mesh = &self.scene.meshes[lanes.mesh[i] as usize];
            let uv = texcoord(
                mesh.uvs.as_deref(),
                lanes.tri[i],
                lanes.b[1].0[i],
                lanes.b[2].0[i],
            );
            out.on[i] = true;
            out.colours[i] = m.textures.at(m, uv);
        }
        Some(out)
    }

    /// The diffuse reflectance `k_d·O_d` at a camera hit, with the diffuse map if the
    /// material has one (the albedo AOV).
    pub(super) fn albedo(&self, hit: &Hit) -> glam::Vec3 {
        let mesh = &self.scene.meshes[hit.geom_id as usize];
        let m = &self.scene.materials[mesh.material as usize];
        let colour = match &m.textures.diffuse {
            None => m.diffuse_color,
            Some(_) => {
                let tri = mesh.triangles[hit.prim_id as usize];
                let uv = texcoord(mesh.uvs.as_deref(), tri, hit.u, hit.v);
                m.textures.at(m, uv).diffuse
            }
        };
        m.kd * colour
    }
}
