//! Local illumination and the geometry of spawned rays: the lecture's Phong model (`phong`),
//! the specular power it takes in vector lanes (`power`), and reflection, refraction and the
//! robust ray-origin offset (`rays`).

mod phong;
mod power;
mod rays;

pub use phong::single::{local_brdf_term, specular_lobe};
pub use phong::{double, single, Terms};
pub(crate) use phong::{local_brdf_term_lanes, MaterialLanes};
pub use rays::{offset_distance, offset_ray_origin, reflect, refract};
pub(crate) use rays::{
    offset_distance_lanes, offset_ray_origin_lanes, reflect_lanes, refract_lanes,
};
