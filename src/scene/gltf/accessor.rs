//! Accessors checked before they are read: the `gltf` crate's readers trust the byte ranges,
//! element types and counts, so a malformed file would make them read garbage or panic.
//! Each check names the JSON path of what is wrong.

use super::Fail;
use ::gltf::accessor::{DataType, Dimensions};

/// What an attribute may hold (glTF 2.0 §3.7.2.1).
pub(super) struct Expect {
    pub dims: &'static [Dimensions],
    /// Component types allowed, and whether integer ones must be normalized.
    pub types: &'static [DataType],
    pub normalized_ints: bool,
}

pub(super) const POSITION: Expect =
    Expect { dims: &[Dimensions::Vec3], types: &[DataType::F32], normalized_ints: false };
pub(super) const NORMAL: Expect = POSITION;
pub(super) const TANGENT: Expect =
    Expect { dims: &[Dimensions::Vec4], types: &[DataType::F32], normalized_ints: false };
pub(super) const TEXCOORD: Expect =
    Expect { dims: &[Dimensions::Vec2], types: &[DataType::F32, DataType::U8, DataType::U16], normalized_ints: true };
pub(super) const COLOR: Expect = Expect {
    dims: &[Dimensions::Vec3, Dimensions::Vec4],
    types: &[DataType::F32, DataType::U8, DataType::U16],
    normalized_ints: true,
};
pub(super) const INDICES: Expect = Expect {
    dims: &[Dimensions::Scalar],
    types: &[DataType::U8, DataType::U16, DataType::U32],
    normalized_ints: false,
};

/// Checks that `[offset, offset + stride·(count−1) + element)` lies inside the view, the view
/// inside its buffer, and the stride is at least one element.
fn check_range(
    path: &str,
    view: ::gltf::buffer::View,
    offset: usize,
    count: usize,
    element: usize,
    buffers: &[Vec<u8>],
) -> Result<(), Fail> {
    let view_path = format!("bufferViews[{}]", view.index());
    let buffer = view.buffer().index();
    let have = buffers.get(buffer).map_or(0, Vec::len);
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|end| end > have) {
        return Err(Fail::at(
            &view_path,
            format!(
                "bytes {}..{} lie outside buffers[{buffer}] ({have} bytes)",
                view.offset(),
                view.offset().saturating_add(view.length())
            ),
        ));
    }
    let stride = view.stride().unwrap_or(element);
    if stride < element {
        return Err(Fail::at(
            &view_path,
            format!("byteStride {stride} is smaller than the {element}-byte elements of {path}"),
        ));
    }
    let end = count
        .checked_sub(1)
        .and_then(|n| n.checked_mul(stride))
        .and_then(|n| n.checked_add(element))
        .and_then(|n| n.checked_add(offset));
    match end {
        Some(end) if end <= view.length() => Ok(()),
        _ => Err(Fail::at(
            path,
            format!(
                "{count} elements of {element} bytes from byte {offset} (stride {stride}) do not fit {view_path} ({} bytes)",
                view.length()
            ),
        )),
    }
}

/// Checks an accessor's type against `expect` and every byte range it and its sparse part read.
pub(super) fn check(path: &str, a: &::gltf::Accessor, expect: &Expect, buffers: &[Vec<u8>]) -> Result<(), Fail> {
    if !expect.dims.contains(&a.dimensions()) || !expect.types.contains(&a.data_type()) {
        return Err(Fail::at(
            path,
            format!(
                "accessors[{}] is {:?} of {:?}, which this attribute cannot hold",
                a.index(),
                a.dimensions(),
                a.data_type()
            ),
        ));
    }
    if expect.normalized_ints && a.data_type() != DataType::F32 && !a.normalized() {
        return Err(Fail::at(path, format!("accessors[{}] holds integers that are not normalized", a.index())));
    }
    if a.count() == 0 {
        return Err(Fail::at(path, format!("accessors[{}] has count 0", a.index())));
    }
    let element = a.size();
    if let Some(view) = a.view() {
        check_range(&format!("accessors[{}]", a.index()), view, a.offset(), a.count(), element, buffers)?;
    }
    if let Some(sparse) = a.sparse() {
        let sp = format!("accessors[{}].sparse", a.index());
        if sparse.count() == 0 || sparse.count() > a.count() {
            return Err(Fail::at(&sp, format!("count {} is not in 1..={}", sparse.count(), a.count())));
        }
        let idx = sparse.indices();
        check_range(
            &format!("{sp}.indices"),
            idx.view(),
            idx.offset(),
            sparse.count(),
            idx.index_type().size(),
            buffers,
        )?;
        let values = sparse.values();
        check_range(&format!("{sp}.values"), values.view(), values.offset(), sparse.count(), element, buffers)?;
    } else if a.view().is_none() {
        return Err(Fail::at(path, format!("accessors[{}] has neither a bufferView nor sparse values", a.index())));
    }
    Ok(())
}
