//! Reading glTF accessors out of their buffers, with every bound checked: the accessor must
//! lie inside its buffer view, the view inside its buffer, the element type must be what
//! the attribute allows, and float values must be finite. A violation is an error naming
//! the attribute's JSON path and the accessor, never a panic or a read past the data.

use super::Reader;
use crate::scene::error::SceneError;
use glam::Vec3;
use gltf::accessor::{DataType, Dimensions};

/// One accessor's elements as raw bytes, checked to lie within the data.
struct Elements<'b> {
    /// `None` for an accessor without a buffer view (all zeros; the gltf crate's validation
    /// refuses those today, so this is for when it allows them).
    bytes: Option<&'b [u8]>,
    stride: usize,
    count: usize,
}

impl Elements<'_> {
    /// The bytes of element `i`, `size` long (`None` for an all-zero accessor).
    #[inline]
    fn get(&self, i: usize, size: usize) -> Option<&[u8]> {
        self.bytes
            .map(|b| &b[i * self.stride..i * self.stride + size])
    }
}

impl Reader<'_> {
    /// The accessor's elements, after checking its type against `(data types, dimensions)`,
    /// that it is not sparse, and that it lies within its buffer view and buffer. `at` is
    /// the JSON path of the attribute that uses it.
    fn elements(
        &self,
        accessor: &gltf::Accessor<'_>,
        at: &str,
        types: &[DataType],
        dims: Dimensions,
        what: &str,
    ) -> Result<Elements<'_>, SceneError> {
        let label = format!("accessors[{}]", accessor.index());
        if !types.contains(&accessor.data_type()) || accessor.dimensions() != dims {
            return Err(self.error(
                at,
                format!(
                    "{label} holds {:?} {:?} elements",
                    accessor.dimensions(),
                    accessor.data_type()
                ),
                what.to_string(),
            ));
        }
        if accessor.normalized() && accessor.data_type() != DataType::F32 {
            return Err(self.error(
                at,
                format!("{label} is normalized"),
                format!("{what}, not normalized (KHR_mesh_quantization is not supported)"),
            ));
        }
        if accessor.sparse().is_some() {
            return Err(self.error(
                at,
                format!("{label} is sparse"),
                "a dense accessor (sparse accessors are not supported yet)".into(),
            ));
        }
        let count = accessor.count();
        if count as u64 > self.max_elements {
            return Err(SceneError::Limit {
                at: crate::scene::Location::file(self.label),
                what: format!("the element count of {label} (used by `{at}`)"),
                value: count as u64,
                limit: self.max_elements,
                flag: "--max-triangles",
            });
        }
        let size = accessor.data_type().size() * accessor.dimensions().multiplicity();
        let Some(view) = accessor.view() else {
            return Ok(Elements {
                bytes: None,
                stride: size,
                count,
            });
        };
        let stride = view.stride().unwrap_or(size);
        if stride < size {
            return Err(self.error(
                &format!("bufferViews[{}].byteStride", view.index()),
                format!("the stride {stride} is shorter than the {size}-byte elements of {label}"),
                "a byteStride at least as large as the element".into(),
            ));
        }
        let data = self.view(&view)?;
        // The last element ends at offset + stride·(count − 1) + size; in u128, so that no
        // count in the file can overflow the arithmetic.
        let end = if count == 0 {
            0
        } else {
            accessor.offset() as u128 + stride as u128 * (count as u128 - 1) + size as u128
        };
        if end > data.len() as u128 {
            return Err(self.error(
                at,
                format!(
                    "{label} ({count} elements of {size} bytes, stride {stride}, from byte {}) ends at byte {end}, past the {} bytes of bufferViews[{}]",
                    accessor.offset(),
                    data.len(),
                    view.index()
                ),
                "an accessor that lies within its buffer view".into(),
            ));
        }
        Ok(Elements {
            bytes: Some(&data[accessor.offset().min(data.len())..]),
            stride,
            count,
        })
    }

    /// A FLOAT VEC3 attribute (POSITION, NORMAL), every value finite.
    pub(super) fn vec3s(
        &self,
        accessor: &gltf::Accessor<'_>,
        at: &str,
    ) -> Result<Vec<Vec3>, SceneError> {
        let e = self.elements(
            accessor,
            at,
            &[DataType::F32],
            Dimensions::Vec3,
            "FLOAT VEC3 elements",
        )?;
        let mut out = Vec::with_capacity(e.count);
        for i in 0..e.count {
            let v = match e.get(i, 12) {
                None => Vec3::ZERO,
                Some(b) => {
                    let f = |k: usize| f32::from_le_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]);
                    Vec3::new(f(0), f(4), f(8))
                }
            };
            if !v.is_finite() {
                return Err(self.error(
                    at,
                    format!(
                        "element {i} of accessors[{}] is [{}, {}, {}]",
                        accessor.index(),
                        v.x,
                        v.y,
                        v.z
                    ),
                    "finite numbers (not NaN or infinite)".into(),
                ));
            }
            out.push(v);
        }
        Ok(out)
    }

    /// A FLOAT VEC2 attribute (TEXCOORD_0), every value finite.
    pub(super) fn vec2s(
        &self,
        accessor: &gltf::Accessor<'_>,
        at: &str,
    ) -> Result<Vec<glam::Vec2>, SceneError> {
        let e = self.elements(
            accessor,
            at,
            &[DataType::F32],
            Dimensions::Vec2,
            "FLOAT VEC2 elements",
        )?;
        let mut out = Vec::with_capacity(e.count);
        for i in 0..e.count {
            let v = match e.get(i, 8) {
                None => glam::Vec2::ZERO,
                Some(b) => {
                    let f = |k: usize| f32::from_le_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]);
                    glam::Vec2::new(f(0), f(4))
                }
            };
            if !v.is_finite() {
                return Err(self.error(
                    at,
                    format!(
                        "element {i} of accessors[{}] is [{}, {}]",
                        accessor.index(),
                        v.x,
                        v.y
                    ),
                    "finite numbers (not NaN or infinite)".into(),
                ));
            }
            out.push(v);
        }
        Ok(out)
    }

    /// A SCALAR index accessor of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT, each index
    /// below `vertices`.
    pub(super) fn indices(
        &self,
        accessor: &gltf::Accessor<'_>,
        at: &str,
        vertices: usize,
    ) -> Result<Vec<u32>, SceneError> {
        let e = self.elements(
            accessor,
            at,
            &[DataType::U8, DataType::U16, DataType::U32],
            Dimensions::Scalar,
            "SCALAR elements of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
        )?;
        let size = accessor.data_type().size();
        let mut out = Vec::with_capacity(e.count);
        for i in 0..e.count {
            let v = match e.get(i, size) {
                None => 0,
                Some(b) => match size {
                    1 => u32::from(b[0]),
                    2 => u32::from(u16::from_le_bytes([b[0], b[1]])),
                    _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                },
            };
            if v as usize >= vertices {
                return Err(self.error(
                    at,
                    format!(
                        "index {i} of accessors[{}] is {v}, but the primitive has {vertices} vertices",
                        accessor.index()
                    ),
                    format!("indices below {vertices}"),
                ));
            }
            out.push(v);
        }
        Ok(out)
    }
}
