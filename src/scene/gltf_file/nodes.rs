//! The node tree of a glTF scene: checked for cycles, walked without recursion (a deep
//! chain cannot overflow the stack, a shared subtree cannot multiply the work without
//! bound), each node's matrix or TRS composed in f64 into its world matrix, and the meshes,
//! cameras and `KHR_lights_punctual` lights it carries placed with it.

use super::Reader;
use crate::scene::error::SceneError;
use crate::scene::excerpt::excerpt;
use crate::scene::model::{Instance, Model, ModelCamera, ModelLight, Projection};
use crate::scene::validate::Limits;
use crate::scene::LightKind;
use glam::{DMat4, DQuat, DVec3, DVec4, Vec3};
use gltf::khr_lights_punctual::Kind;
use std::collections::HashSet;

/// Places every mesh, camera and light of the file's scene (its `scene`, else its first,
/// else every root node, with a warning) into `model`. The tree must have passed
/// [`check_cycles`], which gives `post_order`.
pub(super) fn walk(
    r: &Reader<'_>,
    post_order: &[usize],
    by_mesh: &[Vec<usize>],
    limits: &Limits,
    model: &mut Model,
    warnings: &mut Vec<String>,
) -> Result<(), SceneError> {
    model.cameras = r
        .document
        .cameras()
        .map(|c| ModelCamera {
            label: match c.name() {
                Some(n) => format!("cameras[{}] '{}'", c.index(), excerpt(n)),
                None => format!("cameras[{}]", c.index()),
            },
            projection: match c.projection() {
                gltf::camera::Projection::Perspective(p) => Projection::Perspective {
                    yfov: p.yfov(),
                    aspect: p.aspect_ratio(),
                },
                gltf::camera::Projection::Orthographic(_) => Projection::Orthographic,
            },
            placed: None,
        })
        .collect();
    let roots: Vec<usize> = match r
        .document
        .default_scene()
        .or_else(|| r.document.scenes().next())
    {
        Some(scene) => scene.nodes().map(|n| n.index()).collect(),
        None => {
            let mut child = vec![false; r.document.nodes().len()];
            for n in r.document.nodes() {
                for c in n.children() {
                    child[c.index()] = true;
                }
            }
            if r.document.nodes().len() > 0 {
                warnings.push(format!(
                    "{}: the file has no scene; rendering every root node",
                    r.label
                ));
            }
            (0..child.len()).filter(|&i| !child[i]).collect()
        }
    };
    let nodes: Vec<gltf::Node<'_>> = r.document.nodes().collect();
    // How many times each node is placed (once per path from a root), counted in post-order
    // before anything is walked: a file of shared subtrees can ask for 2^40 placements.
    let mut below = vec![0u64; nodes.len()];
    for &n in post_order {
        below[n] = nodes[n]
            .children()
            .fold(1u64, |sum, c| sum.saturating_add(below[c.index()]));
    }
    let placements = roots
        .iter()
        .fold(0u64, |sum, &n| sum.saturating_add(below[n]));
    let max_placements = limits.max_triangles.max(nodes.len() as u64);
    if placements > max_placements {
        return Err(SceneError::Limit {
            at: crate::scene::Location::file(r.label),
            what: "the number of node placements (a subtree shared by several parents is placed once per parent)".into(),
            value: placements,
            limit: max_placements,
            flag: "--max-triangles",
        });
    }
    let mut warned_lights = HashSet::new();
    let mut warned_skin = false;
    let mut stack: Vec<(usize, DMat4)> =
        roots.iter().rev().map(|&n| (n, DMat4::IDENTITY)).collect();
    while let Some((i, parent)) = stack.pop() {
        let node = &nodes[i];
        let key = format!("nodes[{i}]");
        let world = parent * local(r, node, &key)?;
        if !world.is_finite() {
            return Err(r.error(
                &key,
                "its world transform (the product of its ancestors' and its own) overflows".into(),
                "transforms whose product stays finite".into(),
            ));
        }
        if let Some(mesh) = node.mesh() {
            if node.skin().is_some() && !warned_skin {
                warned_skin = true;
                warnings.push(format!(
                    "{}: {key}: skins are not applied; skinned meshes are rendered as their vertices are stored",
                    r.label
                ));
            }
            for &part in &by_mesh[mesh.index()] {
                model.instances.push(Instance {
                    part,
                    key: key.clone(),
                    world,
                });
            }
        }
        if let Some(camera) = node.camera() {
            let c = &mut model.cameras[camera.index()];
            if c.placed.is_none() {
                c.placed = Some((world, key.clone()));
                model.camera_order.push(camera.index());
            }
        }
        if let Some(light) = node.light() {
            place_light(r, &light, world, (&mut warned_lights, warnings), model)?;
        }
        for child in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((child.index(), world));
        }
    }
    Ok(())
}

/// A node's local matrix from its `matrix` or its translation, rotation and scale, each
/// value checked (JSON numbers beyond f32's range arrive as infinities).
fn local(r: &Reader<'_>, node: &gltf::Node<'_>, key: &str) -> Result<DMat4, SceneError> {
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => {
            let m = DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)));
            if !m.is_finite() {
                return Err(r.error(
                    &format!("{key}.matrix"),
                    format!(
                        "the matrix {:?} has a value that is not finite in f32",
                        matrix
                    ),
                    "16 finite numbers within ±3.4e38".into(),
                ));
            }
            if m.row(3) != DVec4::W {
                return Err(r.error(
                    &format!("{key}.matrix"),
                    format!("the matrix's last row is {:?}", m.row(3).to_array()),
                    "an affine transform, whose last row is [0, 0, 0, 1]".into(),
                ));
            }
            Ok(m)
        }
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let finite = |v: &[f32], part: &str| {
                if v.iter().all(|x| x.is_finite()) {
                    Ok(())
                } else {
                    Err(r.error(
                        &format!("{key}.{part}"),
                        format!("{v:?} has a value that is not finite in f32"),
                        "finite numbers within ±3.4e38".into(),
                    ))
                }
            };
            finite(&translation, "translation")?;
            finite(&rotation, "rotation")?;
            finite(&scale, "scale")?;
            let q = DQuat::from_array(rotation.map(f64::from));
            if q.length() == 0.0 {
                return Err(r.error(
                    &format!("{key}.rotation"),
                    "the rotation is the zero quaternion".into(),
                    "a unit quaternion [x, y, z, w]".into(),
                ));
            }
            Ok(DMat4::from_scale_rotation_translation(
                DVec3::from_array(scale.map(f64::from)),
                q.normalize(),
                DVec3::from_array(translation.map(f64::from)),
            ))
        }
    }
}

/// A `KHR_lights_punctual` light placed by a node: a point light at the node's origin, a
/// spot light there pointing along the node's −z, or a directional light shining along it;
/// intensities read radiometrically (candela as W/sr, lux as W/m²), `range` kept for point
/// and spot lights (the specification defines none for directional ones: a warning).
fn place_light(
    r: &Reader<'_>,
    light: &gltf::khr_lights_punctual::Light<'_>,
    world: DMat4,
    (warned, warnings): (&mut HashSet<usize>, &mut Vec<String>),
    model: &mut Model,
) -> Result<(), SceneError> {
    let i = light.index();
    let at = format!("extensions.KHR_lights_punctual.lights[{i}]");
    let name = light
        .name()
        .map(|n| excerpt(n).into_owned())
        .unwrap_or_else(|| format!("light{i}"));
    let first = warned.insert(i);
    let color = Vec3::from_array(light.color());
    if !(color.is_finite() && color.min_element() >= 0.0) {
        return Err(r.error(
            &format!("{at}.color"),
            format!("light '{name}' has colour {:?}", light.color()),
            "finite numbers >= 0".into(),
        ));
    }
    let intensity = light.intensity();
    let directional = matches!(light.kind(), Kind::Directional);
    if !(intensity.is_finite() && intensity >= 0.0) {
        return Err(r.error(
            &format!("{at}.intensity"),
            format!("light '{name}' has intensity {intensity}"),
            if directional {
                "a finite number >= 0 (lux)".into()
            } else {
                "a finite number >= 0 (candela)".into()
            },
        ));
    }
    let mut range = light.range();
    if let Some(range_value) = range {
        if directional {
            range = None;
            if first {
                warnings.push(format!(
                    "{}: {at} '{name}': its range {range_value} is ignored: the specification defines range for point and spot lights only",
                    r.label
                ));
            }
        } else if !(range_value.is_finite() && range_value > 0.0) {
            return Err(r.error(
                &format!("{at}.range"),
                format!("light '{name}' has range {range_value}"),
                "a finite distance > 0 (or no range, for none)".into(),
            ));
        }
    }
    let radiant = color * intensity;
    if !radiant.is_finite() {
        return Err(r.error(
            &format!("{at}.intensity"),
            format!("light '{name}': colour × intensity overflows f32"),
            "a smaller intensity".into(),
        ));
    }
    // Spot and directional lights shine along the node's −z; its scale does not shape them.
    let direction = || {
        let d = world.transform_vector3(DVec3::NEG_Z).normalize_or_zero();
        if d == DVec3::ZERO || !d.as_vec3().is_finite() {
            Err(r.error(
                &at,
                format!("the node that places light '{name}' collapses its −z axis, so the light has no direction"),
                "a node transform that keeps the −z axis (a non-zero scale)".into(),
            ))
        } else {
            Ok(d.as_vec3())
        }
    };
    let kind = match light.kind() {
        Kind::Point => LightKind::Point,
        Kind::Directional => LightKind::Directional {
            direction: direction()?,
        },
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => {
            let half_pi = std::f32::consts::FRAC_PI_2;
            if !(outer_cone_angle.is_finite()
                && outer_cone_angle > 0.0
                && outer_cone_angle <= half_pi)
            {
                return Err(r.error(
                    &format!("{at}.spot.outerConeAngle"),
                    format!("light '{name}' has outerConeAngle {outer_cone_angle}"),
                    "an angle in radians in (0, π/2]".into(),
                ));
            }
            if !(inner_cone_angle.is_finite()
                && inner_cone_angle >= 0.0
                && inner_cone_angle < outer_cone_angle)
            {
                return Err(r.error(
                    &format!("{at}.spot.innerConeAngle"),
                    format!("light '{name}' has innerConeAngle {inner_cone_angle}"),
                    format!("an angle in radians >= 0 and below outerConeAngle {outer_cone_angle}"),
                ));
            }
            LightKind::Spot {
                direction: direction()?,
                inner_degrees: inner_cone_angle.to_degrees(),
                outer_degrees: outer_cone_angle.to_degrees(),
            }
        }
    };
    model.lights.push(ModelLight {
        name,
        kind,
        position: world.transform_point3(DVec3::ZERO),
        intensity: radiant,
        range,
    });
    Ok(())
}

/// Refuses a node that is its own descendant, naming the child reference that closes the
/// cycle and the cycle itself; returns every node in post-order (children before parents).
pub(super) fn check_cycles(r: &Reader<'_>) -> Result<Vec<usize>, SceneError> {
    let children: Vec<Vec<usize>> = r
        .document
        .nodes()
        .map(|n| n.children().map(|c| c.index()).collect())
        .collect();
    // 0: not seen, 1: on the current path, 2: done.
    let mut state = vec![0u8; children.len()];
    let mut order = Vec::with_capacity(children.len());
    for start in 0..children.len() {
        if state[start] != 0 {
            continue;
        }
        let mut path: Vec<(usize, usize)> = vec![(start, 0)];
        state[start] = 1;
        while let Some(&mut (n, ref mut next)) = path.last_mut() {
            if let Some(&c) = children[n].get(*next) {
                let j = *next;
                *next += 1;
                match state[c] {
                    0 => {
                        state[c] = 1;
                        path.push((c, 0));
                    }
                    1 => {
                        let from = path.iter().position(|&(p, _)| p == c).unwrap_or(0);
                        let cycle: Vec<String> = path[from..]
                            .iter()
                            .map(|&(p, _)| p.to_string())
                            .chain(std::iter::once(c.to_string()))
                            .collect();
                        return Err(r.error(
                            &format!("nodes[{n}].children[{j}]"),
                            format!(
                                "node {c} is its own descendant (nodes {})",
                                cycle.join(" → ")
                            ),
                            "a node tree without cycles".into(),
                        ));
                    }
                    _ => {}
                }
            } else {
                state[n] = 2;
                order.push(n);
                path.pop();
            }
        }
    }
    Ok(order)
}
