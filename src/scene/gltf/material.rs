//! glTF materials onto the renderer's [`Material`], and the textures they use.
//!
//! The material is glTF's metallic-roughness model as it is (`shaders/common/brdf.glsl`):
//! * base colour, metallic and roughness factors × their textures (base colour sRGB;
//!   metallic B and roughness G linear); occlusion R × strength (ambient light only);
//!   emissive factor × KHR_materials_emissive_strength × texture (sRGB);
//! * the normal texture is the normal map, its `scale` baked into the texels;
//! * alphaMode MASK: an alpha map baked from the base colour alpha × factor, 255 where it
//!   reaches `alphaCutoff` and 0 below (the geometry pass cuts at 0.5, which the bilinear
//!   filter puts on the cutoff's contour); a material below the cutoff without a texture
//!   is cut out entirely. BLEND: drawn in the translucency subpass, sorted, with the base
//!   colour factor's alpha × the texture's as opacity;
//! * KHR_materials_unlit: the base colour (× texture) as it is, unaffected by lights;
//! * one sampler (wrapping, magnification filter) per material, the base colour
//!   texture's; minification is always trilinear, over mips generated at upload;
//! * one texture-coordinate set and one KHR_texture_transform per material (the base
//!   colour's, else the first other texture's; a texture with other ones gets a warning),
//!   baked into the vertices by the caller.

use super::{source, Fail};
use crate::scene::{Material, SamplerDesc, TextureData, Wrap};
use glam::{Affine2, Vec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};

/// Largest width or height of an image the loader decodes (the common Vulkan
/// `maxImageDimension2D`, lavapipe's included); checked from the header, before decoding.
pub const MAX_IMAGE_DIMENSION: u32 = 16384;
/// Largest decoded size of one image (RGBA8), checked from the header before decoding.
pub const MAX_IMAGE_BYTES: u64 = 1 << 30;

/// How a texture is used, which decides its colour space and any baked conversion.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Use {
    /// Colour data, sampled through an sRGB format.
    Color,
    /// Linear data (metallic-roughness, occlusion).
    Linear,
    /// A tangent-space normal map with the material's scale applied.
    Normal { scale: f32 },
    /// A cut-out mask: alpha × factor ≥ cutoff.
    Mask { factor: f32, cutoff: f32 },
}

/// A texture a material wants: an image and its use.
struct Request {
    image: usize,
    usage: Use,
    /// JSON path of the texture reference, for messages.
    path: String,
}

/// Which texture-coordinate set a material's primitives read, and its transform.
#[derive(Clone, Copy, Debug)]
pub(super) struct UvChoice {
    pub set: u32,
    pub transform: Affine2,
}

struct Entry {
    name: String,
    material: Material,
    uv: UvChoice,
    double_sided: bool,
}

pub(super) struct Materials {
    doc: ::gltf::Document,
    dir: PathBuf,
    strict: bool,
    entries: Vec<Entry>,
    /// glTF material index (None: the default material) → entry, or None when cut out.
    by_index: HashMap<Option<usize>, Option<usize>>,
    requests: Vec<Request>,
    warnings: Vec<String>,
}

impl Materials {
    pub(super) fn new(doc: &::gltf::Document, dir: &Path, strict: bool) -> Materials {
        Materials {
            doc: doc.clone(),
            dir: dir.to_path_buf(),
            strict,
            entries: Vec::new(),
            by_index: HashMap::new(),
            requests: Vec::new(),
            warnings: Vec::new(),
        }
    }

    pub(super) fn uv(&self, m: usize) -> UvChoice {
        self.entries[m].uv
    }
    pub(super) fn double_sided(&self, m: usize) -> bool {
        self.entries[m].double_sided
    }
    pub(super) fn has_normal_map(&self, m: usize) -> bool {
        self.entries[m].material.normal_map.is_some()
    }

    fn request(&mut self, texture: ::gltf::Texture, usage: Use, path: String) -> usize {
        let image = texture.source().index();
        if let Some(i) = self.requests.iter().position(|r| r.image == image && r.usage == usage) {
            return i;
        }
        self.requests.push(Request { image, usage, path });
        self.requests.len() - 1
    }

    /// The entry of a glTF material (converted on first use); None when it cuts everything out.
    pub(super) fn add(&mut self, m: ::gltf::Material) -> Result<Option<usize>, Fail> {
        if let Some(&e) = self.by_index.get(&m.index()) {
            return Ok(e);
        }
        let entry = self.convert(&m)?;
        let e = entry.map(|entry| {
            self.entries.push(entry);
            self.entries.len() - 1
        });
        self.by_index.insert(m.index(), e);
        Ok(e)
    }

    fn convert(&mut self, m: &::gltf::Material) -> Result<Option<Entry>, Fail> {
        use ::gltf::material::AlphaMode;
        let path = m.index().map_or_else(|| "the default material".to_string(), |i| format!("materials[{i}]"));
        let name = m.name().map_or_else(|| path.clone(), str::to_string);
        // "materials[3] (\"Glass\")", or just the path when the material has no name.
        let who = if m.name().is_some() { format!("{path} (\"{name}\")") } else { path.clone() };
        let pbr = m.pbr_metallic_roughness();
        let base = pbr.base_color_factor();
        for (i, c) in base.iter().enumerate() {
            if !c.is_finite() {
                return Err(Fail::at(
                    format!("{path}.pbrMetallicRoughness.baseColorFactor[{i}]"),
                    "is not a finite number",
                ));
            }
        }
        let color = Vec3::new(base[0], base[1], base[2]);
        let finite = |v: f32, what: &str| -> Result<f32, Fail> {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(Fail::at(format!("{path}.{what}"), "is not a finite number"))
            }
        };
        let emissive_factor = m.emissive_factor();
        for (i, c) in emissive_factor.iter().enumerate() {
            finite(*c, &format!("emissiveFactor[{i}]"))?;
        }
        let strength = finite(m.emissive_strength().unwrap_or(1.0), "extensions.KHR_materials_emissive_strength")?;
        let mut material = Material {
            albedo: color,
            metallic: finite(pbr.metallic_factor(), "pbrMetallicRoughness.metallicFactor")?.clamp(0.0, 1.0),
            roughness: finite(pbr.roughness_factor(), "pbrMetallicRoughness.roughnessFactor")?.clamp(0.0, 1.0),
            emissive: Vec3::from(emissive_factor).max(Vec3::ZERO) * strength.max(0.0),
            occlusion_strength: m.occlusion_texture().map_or(1.0, |o| o.strength().clamp(0.0, 1.0)),
            ..Material::default()
        };
        if m.unlit() {
            material.unlit = true;
        }

        // The texture-coordinate set and transform of the material: the base colour's, else
        // the normal map's.
        let base_info = pbr.base_color_texture();
        let mut uv = UvChoice { set: 0, transform: Affine2::IDENTITY };
        let mut chosen = false;
        let mut choose = |set: u32,
                          t: Option<::gltf::texture::TextureTransform>,
                          what: &str,
                          warnings: &mut Vec<String>| {
            let set = t.as_ref().and_then(|t| t.tex_coord()).unwrap_or(set);
            let transform = t.map_or(Affine2::IDENTITY, |t| super::uv_transform(t.offset(), t.rotation(), t.scale()));
            if !chosen {
                uv = UvChoice { set, transform };
                chosen = true;
            } else if uv.set != set || uv.transform != transform {
                warnings.push(format!(
                    "{who}: the {what} uses other texture coordinates than the base colour: it is sampled with the base colour's"
                ));
            }
        };
        if let Some(info) = &base_info {
            choose(info.tex_coord(), info.texture_transform(), "base colour texture", &mut self.warnings);
        }
        if let Some(n) = m.normal_texture() {
            choose(n.tex_coord(), None, "normal texture", &mut self.warnings);
        }
        if let Some(t) = pbr.metallic_roughness_texture() {
            choose(t.tex_coord(), t.texture_transform(), "metallic-roughness texture", &mut self.warnings);
        }
        if let Some(t) = m.occlusion_texture() {
            choose(t.tex_coord(), None, "occlusion texture", &mut self.warnings);
        }
        if let Some(t) = m.emissive_texture() {
            choose(t.tex_coord(), t.texture_transform(), "emissive texture", &mut self.warnings);
        }

        // One sampler per material: the base colour texture's, else the normal texture's.
        let sampled = base_info.as_ref().map(|i| i.texture()).or_else(|| m.normal_texture().map(|n| n.texture()));
        if let Some(t) = sampled {
            material.sampler = sampler(&t.sampler());
        }
        if let Some(info) = &base_info {
            let p = format!("{path}.pbrMetallicRoughness.baseColorTexture");
            material.albedo_map = Some(self.request(info.texture(), Use::Color, p));
        }
        if let Some(n) = m.normal_texture() {
            let scale = if n.scale().is_finite() { n.scale() } else { 1.0 };
            material.normal_map =
                Some(self.request(n.texture(), Use::Normal { scale }, format!("{path}.normalTexture")));
        }
        if let Some(t) = pbr.metallic_roughness_texture() {
            let p = format!("{path}.pbrMetallicRoughness.metallicRoughnessTexture");
            material.metal_rough_map = Some(self.request(t.texture(), Use::Linear, p));
        }
        if let Some(t) = m.occlusion_texture() {
            material.occlusion_map = Some(self.request(t.texture(), Use::Linear, format!("{path}.occlusionTexture")));
        }
        if let Some(t) = m.emissive_texture() {
            material.emissive_map = Some(self.request(t.texture(), Use::Color, format!("{path}.emissiveTexture")));
        }
        match m.alpha_mode() {
            AlphaMode::Opaque => {}
            AlphaMode::Mask => {
                let cutoff = m.alpha_cutoff().unwrap_or(0.5);
                match &base_info {
                    Some(info) => {
                        let p = format!("{path}.pbrMetallicRoughness.baseColorTexture");
                        let usage = Use::Mask { factor: base[3], cutoff };
                        material.alpha_map = Some(self.request(info.texture(), usage, p));
                    }
                    None if base[3] < cutoff => return Ok(None),
                    None => {}
                }
            }
            AlphaMode::Blend => {
                material.opacity = base[3].clamp(0.0, 1.0);
                material.blend = true;
            }
        }
        Ok(Some(Entry { name, material, uv, double_sided: m.double_sided() }))
    }

    /// Decodes every requested image once (in parallel), bakes each use, and returns the
    /// textures, the materials with texture indices, and the warnings.
    #[allow(clippy::type_complexity)]
    pub(super) fn finish(
        self,
        buffers: &[Vec<u8>],
    ) -> Result<(Vec<TextureData>, Vec<(String, Material)>, Vec<String>), Fail> {
        let mut warnings = self.warnings;
        let mut images: Vec<usize> = self.requests.iter().map(|r| r.image).collect();
        images.sort_unstable();
        images.dedup();
        let decoded: Vec<(usize, Result<(String, image::RgbaImage), String>)> = images
            .par_iter()
            .map(|&i| {
                let image = self.doc.images().nth(i).expect("validated image index");
                (i, read_image(&image, &self.dir, buffers))
            })
            .collect();
        let decoded: HashMap<usize, Result<(String, image::RgbaImage), String>> = decoded.into_iter().collect();
        // Request index → texture index.
        let mut textures = Vec::new();
        let mut slot = Vec::with_capacity(self.requests.len());
        for r in &self.requests {
            match &decoded[&r.image] {
                Ok((name, img)) => {
                    let t = bake(name, img, r.usage);
                    if matches!(r.usage, Use::Mask { .. }) && t.rgba.chunks_exact(4).all(|p| p[3] == 255) {
                        slot.push(None); // nothing is cut out: no mask to sample
                        continue;
                    }
                    textures.push(t);
                    slot.push(Some(textures.len() - 1));
                }
                Err(message) => {
                    let at = format!("images[{}]", r.image);
                    if self.strict {
                        return Err(Fail::at(at, format!("{message} (used by {})", r.path)));
                    }
                    warnings.push(format!("{at}: {message}: {} is left out", r.path));
                    slot.push(None);
                }
            }
        }
        let map = |m: Option<usize>| m.and_then(|i| slot[i]);
        let materials = self
            .entries
            .into_iter()
            .map(|e| {
                let mut m = e.material;
                for slot in m.maps_mut() {
                    *slot = map(*slot);
                }
                (e.name, m)
            })
            .collect();
        warnings.dedup();
        Ok((textures, materials, warnings))
    }
}

/// A glTF sampler as the renderer's (minification is always trilinear: mips are generated).
fn sampler(s: &::gltf::texture::Sampler) -> SamplerDesc {
    use ::gltf::texture::{MagFilter, WrappingMode};
    let wrap = |w: WrappingMode| match w {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
    };
    SamplerDesc {
        wrap_u: wrap(s.wrap_s()),
        wrap_v: wrap(s.wrap_t()),
        nearest: s.mag_filter() == Some(MagFilter::Nearest),
    }
}

/// The bytes of an image (a file beside the model, a `data:` URI or a buffer view), decoded
/// after its header's size was checked against the limits.
fn read_image(image: &::gltf::Image, dir: &Path, buffers: &[Vec<u8>]) -> Result<(String, image::RgbaImage), String> {
    let (name, bytes): (String, std::borrow::Cow<[u8]>) = match image.source() {
        ::gltf::image::Source::Uri { uri, .. } => {
            let name = if uri.starts_with("data:") {
                format!("images[{}] (data: URI)", image.index())
            } else {
                dir.join(uri).display().to_string()
            };
            (name, source::read_uri(dir, uri)?.into())
        }
        ::gltf::image::Source::View { view, .. } => {
            let data = buffers.get(view.buffer().index()).map_or(&[][..], Vec::as_slice);
            let bytes = view
                .offset()
                .checked_add(view.length())
                .and_then(|end| data.get(view.offset()..end))
                .ok_or_else(|| format!("bufferViews[{}] lies outside its buffer", view.index()))?;
            (format!("images[{}] (bufferViews[{}])", image.index(), view.index()), bytes.into())
        }
    };
    let reader = || image::ImageReader::new(Cursor::new(&bytes[..])).with_guessed_format().map_err(|e| e.to_string());
    let (w, h) = reader()?.into_dimensions().map_err(|e| format!("cannot read the image header: {e}"))?;
    if w == 0 || h == 0 {
        return Err("the image has no pixels".into());
    }
    if w > MAX_IMAGE_DIMENSION || h > MAX_IMAGE_DIMENSION {
        return Err(format!("{w}x{h} exceeds the largest image the device takes ({MAX_IMAGE_DIMENSION})"));
    }
    if u64::from(w) * u64::from(h) * 4 > MAX_IMAGE_BYTES {
        return Err(format!("{w}x{h} would take more than {} MiB decoded", MAX_IMAGE_BYTES >> 20));
    }
    let img = reader()?.decode().map_err(|e| format!("cannot decode: {e}"))?;
    Ok((name, img.to_rgba8()))
}

/// The texture of one use of a decoded image.
fn bake(name: &str, img: &image::RgbaImage, usage: Use) -> TextureData {
    let (width, height) = img.dimensions();
    let mut rgba = img.as_raw().clone();
    let srgb = match usage {
        Use::Color => true,
        Use::Linear => false,
        Use::Normal { scale } => {
            if scale != 1.0 {
                for p in rgba.chunks_exact_mut(4) {
                    let d = |c: u8| (c as f32 - 128.0) / 127.0;
                    let n = Vec3::new(d(p[0]) * scale, d(p[1]) * scale, d(p[2])).normalize_or(Vec3::Z);
                    let e = |c: f32| (128.0 + 127.0 * c).round().clamp(0.0, 255.0) as u8;
                    (p[0], p[1], p[2]) = (e(n.x), e(n.y), e(n.z));
                }
            }
            false
        }
        Use::Mask { factor, cutoff } => {
            for p in rgba.chunks_exact_mut(4) {
                let a = p[3] as f32 / 255.0 * factor;
                p[3] = if a >= cutoff { 255 } else { 0 };
            }
            true
        }
    };
    let kind = match usage {
        Use::Color => "",
        Use::Linear => " (linear)",
        Use::Normal { .. } => " (normal)",
        Use::Mask { .. } => " (mask)",
    };
    TextureData { name: format!("{name}{kind}"), width, height, rgba, srgb }
}
