//! Which parts of the image can see any geometry at all.
//!
//! Every triangle is projected onto the image; the blocks of 4×4 pixels its screen-space
//! bounding box touches (widened by a margin for rounding) are marked. A camera ray through
//! an unmarked block cannot hit anything, so it is not traced: with a black background its
//! pixel is known to be black. This is exact (conservative), and on frames where the
//! objects cover a small part of the image it removes most of the camera rays. Large meshes
//! are projected and marked in parallel tasks whose masks are joined: the same mask, since
//! marking is an OR.

use crate::scene::{CameraFrame, Scene};
use rayon::prelude::*;

/// Edge of a coverage block in pixels: the renderer's packet block.
pub const BLOCK: u32 = 4;

/// Pixels of margin around each triangle's projected box: covers the rounding of the
/// projection and of ray generation (well under a pixel) with room to spare.
const MARGIN: f32 = 2.0;

/// Triangles a task of [`Coverage::build`] marks: a mesh with fewer is marked serially.
const TRIANGLES_PER_TASK: usize = 8192;

/// The image's blocks, for marking projected triangles.
#[derive(Clone, Copy)]
struct Grid {
    cols: u32,
    rows: u32,
    w: f32,
    h: f32,
}

impl Grid {
    /// Marks in `mask` the blocks the screen-space bounding box of the projected triangle
    /// `[a, b, c]` touches, widened by [`MARGIN`].
    #[inline]
    fn mark(&self, mask: &mut [bool], [a, b, c]: [(f32, f32); 3]) {
        let x0 = a.0.min(b.0).min(c.0) - MARGIN;
        let x1 = a.0.max(b.0).max(c.0) + MARGIN;
        let y0 = a.1.min(b.1).min(c.1) - MARGIN;
        let y1 = a.1.max(b.1).max(c.1) + MARGIN;
        if x1 < 0.0 || y1 < 0.0 || x0 >= self.w || y0 >= self.h {
            return;
        }
        let bx0 = (x0.max(0.0) as u32 / BLOCK).min(self.cols - 1);
        let bx1 = (x1.min(self.w - 1.0) as u32 / BLOCK).min(self.cols - 1);
        let by0 = (y0.max(0.0) as u32 / BLOCK).min(self.rows - 1);
        let by1 = (y1.min(self.h - 1.0) as u32 / BLOCK).min(self.rows - 1);
        for by in by0..=by1 {
            let row = &mut mask[(by * self.cols) as usize..((by + 1) * self.cols) as usize];
            row[bx0 as usize..=bx1 as usize].fill(true);
        }
    }
}

/// Per 4×4 block of the image: can a camera ray through it hit a triangle?
#[derive(Clone, Debug)]
pub struct Coverage {
    cols: u32,
    rows: u32,
    mask: Vec<bool>,
}

impl Coverage {
    /// Projects every triangle of `scene` through `frame`. `None` when some vertex lies at
    /// or behind the eye's plane (its projection is unbounded): then every block counts as
    /// covered.
    pub fn build(scene: &Scene, frame: &CameraFrame) -> Option<Self> {
        let (w, h) = (scene.camera.width, scene.camera.height);
        let grid = Grid {
            cols: w.div_ceil(BLOCK),
            rows: h.div_ceil(BLOCK),
            w: w as f32,
            h: h as f32,
        };
        let blocks = (grid.cols * grid.rows) as usize;
        let mut mask = vec![false; blocks];
        let mut projected = Vec::new();
        for m in &scene.meshes {
            // Below a task's worth, a mesh is not worth the tasks (scenes of many small
            // meshes, such as the kitchen's hundreds): one buffer serves them all.
            if m.triangles.len() < TRIANGLES_PER_TASK {
                projected.clear();
                for p in &m.positions {
                    projected.push(frame.project(*p)?);
                }
                for t in &m.triangles {
                    grid.mark(&mut mask, t.map(|i| projected[i as usize]));
                }
                continue;
            }
            // The render's first step, before any tile: serial, it was the one serial step of
            // a render besides the film, 1.5% of a one-thread frame of a 70k-triangle mesh.
            let projected: Option<Vec<_>> =
                m.positions.par_iter().map(|p| frame.project(*p)).collect();
            let projected = projected?;
            let part = m
                .triangles
                .par_chunks(TRIANGLES_PER_TASK)
                .fold(
                    || None,
                    |part: Option<Vec<bool>>, tris| {
                        let mut part = part.unwrap_or_else(|| vec![false; blocks]);
                        for t in tris {
                            grid.mark(&mut part, t.map(|i| projected[i as usize]));
                        }
                        Some(part)
                    },
                )
                .reduce(
                    || None,
                    |a, b| match (a, b) {
                        (Some(mut a), Some(b)) => {
                            a.iter_mut().zip(&b).for_each(|(a, b)| *a |= b);
                            Some(a)
                        }
                        (a, None) => a,
                        (None, b) => b,
                    },
                );
            if let Some(part) = part {
                mask.iter_mut().zip(&part).for_each(|(a, b)| *a |= b);
            }
        }
        Some(Self {
            cols: grid.cols,
            rows: grid.rows,
            mask,
        })
    }

    /// Whether any pixel of `[x0, x1) × [y0, y1)` lies in a block that can see geometry.
    #[inline]
    pub fn covered(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> bool {
        if x1 <= x0 || y1 <= y0 {
            return false;
        }
        let (bx0, bx1) = (x0 / BLOCK, ((x1 - 1) / BLOCK).min(self.cols - 1));
        let (by0, by1) = (y0 / BLOCK, ((y1 - 1) / BLOCK).min(self.rows - 1));
        (by0..=by1).any(|by| (bx0..=bx1).any(|bx| self.mask[(by * self.cols + bx) as usize]))
    }

    /// The fraction of blocks that can see geometry.
    pub fn fraction(&self) -> f64 {
        self.mask.iter().filter(|&&m| m).count() as f64 / self.mask.len().max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::{self, Backend};
    use crate::mesh::procedural::{scattered_spheres, SplitMix64};
    use crate::scene::{Camera, Material, Mesh, RenderSettings};
    use glam::Vec3;

    /// Twelve scattered icospheres of subdivision `level` (`240 · 4^level` triangles) in front
    /// of a camera.
    fn spheres_scene(level: u32) -> Scene {
        let m = scattered_spheres(12, level, 3).transformed(0.5, Vec3::new(0.3, -0.2, 0.0));
        Scene {
            camera: Camera {
                position: Vec3::new(0.0, 0.0, 4.0),
                look_at: Vec3::ZERO,
                up: Vec3::Y,
                fov_y_degrees: 40.0,
                width: 97,
                height: 61,
            },
            ambient: Vec3::ZERO,
            lights: vec![],
            materials: vec![Material::default()],
            meshes: vec![Mesh {
                uvs: None,
                name: "m".into(),
                positions: m.positions,
                normals: None,
                triangles: m.triangles,
                material: 0,
            }],
            render: RenderSettings::default(),
        }
    }

    /// A mesh marked in parallel tasks gives the mask of marking its triangles one by one.
    #[test]
    fn parallel_marking_equals_serial_marking() {
        // 15 360 triangles: a task's worth and a part.
        let scene = spheres_scene(3);
        assert!(scene.meshes[0].triangles.len() > TRIANGLES_PER_TASK);
        let frame = scene.camera.frame().unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let cov = pool.install(|| Coverage::build(&scene, &frame)).unwrap();
        let grid = Grid {
            cols: cov.cols,
            rows: cov.rows,
            w: scene.camera.width as f32,
            h: scene.camera.height as f32,
        };
        let mut serial = vec![false; cov.mask.len()];
        let m = &scene.meshes[0];
        for t in &m.triangles {
            grid.mark(
                &mut serial,
                t.map(|i| frame.project(m.positions[i as usize]).unwrap()),
            );
        }
        assert_eq!(cov.mask, serial);
    }

    /// Every camera ray that hits a triangle passes through a covered block.
    #[test]
    fn coverage_is_conservative() {
        let scene = spheres_scene(1);
        let frame = scene.camera.frame().unwrap();
        let cov = Coverage::build(&scene, &frame).unwrap();
        assert!(
            cov.fraction() > 0.05 && cov.fraction() < 0.9,
            "{}",
            cov.fraction()
        );
        let brute = accel::build(Backend::BRUTE, &scene.geometries()).unwrap();
        let mut rng = SplitMix64(4);
        let mut hits = 0;
        for y in 0..61 {
            for x in 0..97 {
                for _ in 0..4 {
                    let r = frame.ray(x as f32 + rng.next_f32(), y as f32 + rng.next_f32());
                    if brute.intersect(&r).is_some() {
                        hits += 1;
                        assert!(
                            cov.covered(x, y, x + 1, y + 1),
                            "pixel ({x},{y}) sees geometry but is not covered"
                        );
                    }
                }
            }
        }
        assert!(hits > 500);
    }

    #[test]
    fn geometry_behind_the_eye_disables_coverage() {
        let scene = Scene {
            camera: Camera {
                position: Vec3::ZERO,
                look_at: Vec3::Z,
                up: Vec3::Y,
                fov_y_degrees: 40.0,
                width: 8,
                height: 8,
            },
            ambient: Vec3::ZERO,
            lights: vec![],
            materials: vec![Material::default()],
            meshes: vec![Mesh {
                uvs: None,
                name: "m".into(),
                positions: vec![
                    Vec3::new(-1.0, 0.0, -1.0),
                    Vec3::new(1.0, 0.0, 3.0),
                    Vec3::new(0.0, 1.0, 3.0),
                ],
                normals: None,
                triangles: vec![[0, 1, 2]],
                material: 0,
            }],
            render: RenderSettings::default(),
        };
        assert!(Coverage::build(&scene, &scene.camera.frame().unwrap()).is_none());
    }
}
