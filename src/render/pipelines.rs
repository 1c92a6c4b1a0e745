//! Every graphics pipeline of the renderer, described as data and built in one place.

use super::plan::{Plan, RendererKind};
use super::Settings;
use crate::scene::Vertex;
use crate::vk::{
    self as gpu, BlendMode, DepthMode, Device, GraphicsPipelineDesc, Pipeline, PipelineLayout, ShaderModule,
    StencilMode, VertexLayout,
};
use ash::vk;
use std::sync::Arc;

/// The three ways of shading point and spot lights, sharing one fragment shader.
pub(super) struct LightPipelines {
    /// Shade where the stencil mark is non-zero (then zero it); front faces culled, no depth test.
    pub stencil: Pipeline,
    /// Back faces behind the surface (reverse-Z LESS_OR_EQUAL); front faces culled; no stencil.
    pub backface: Pipeline,
    /// A full-screen triangle per light (also used for extra directional lights).
    pub fullscreen: Pipeline,
}

pub(super) struct DeferredPipelines {
    pub geometry: Pipeline,
    /// Ambient + sun over geometry pixels (full screen, depth LESS against the far clear).
    pub ambient: Pipeline,
    /// Two-sided stencil marking of a light volume: no colour, depth test without writes.
    pub mark: Pipeline,
    pub shade: LightPipelines,
    /// The same draws writing one count per light: the stencil-coverage heat map.
    pub heat: LightPipelines,
    /// Decoded G-buffer targets (debug views).
    pub debug_view: Pipeline,
    /// Light volumes as lines (needs fillModeNonSolid).
    pub wireframe: Option<Pipeline>,
}

pub(super) struct Pipelines {
    pub deferred: Option<DeferredPipelines>,
    pub forward: Option<Pipeline>,
    /// Translucent surfaces: forward-lit, straight alpha, depth test without writes; back
    /// faces (front culled), then front faces (back culled), so a closed surface composites its
    /// far side under its near side whatever the triangle order.
    pub translucent: Option<[Pipeline; 2]>,
    /// Light bulbs: emissive spheres at the lights, depth test without writes (forward subpass).
    pub bulbs: Option<Pipeline>,
    /// The resolve subpass's tonemap (`None` when a post stage tonemaps, with bloom).
    pub resolve: Option<Pipeline>,
}

fn scene_vertex() -> VertexLayout {
    VertexLayout {
        stride: std::mem::size_of::<Vertex>() as u32,
        attributes: vec![
            (vk::Format::R32G32B32_SFLOAT, 0),
            (vk::Format::R32G32B32_SFLOAT, 12),
            (vk::Format::R32G32_SFLOAT, 24),
            (vk::Format::R32G32B32A32_SFLOAT, 32),
        ],
    }
}

fn volume_vertex() -> VertexLayout {
    VertexLayout { stride: 12, attributes: vec![(vk::Format::R32G32B32_SFLOAT, 0)] }
}

/// Depth LESS against the reverse-Z far clear value 0: passes on geometry pixels only.
const GEOMETRY_PIXELS: DepthMode = DepthMode { test: true, write: false, compare: vk::CompareOp::LESS };

struct Modules {
    fullscreen: ShaderModule,
    light_fullscreen: ShaderModule,
    volume: ShaderModule,
}

/// `names`: the stencil, backface and full-screen pipeline names.
fn light_pipelines<'a>(
    device: &Arc<Device>,
    names: [&'static str; 3],
    desc: impl Fn(&'static str, vk::ShaderModule, bool) -> GraphicsPipelineDesc<'a>,
    m: &Modules,
) -> gpu::Result<LightPipelines> {
    let mut stencil = desc(names[0], m.volume.raw, true);
    stencil.cull = vk::CullModeFlags::FRONT;
    stencil.stencil = StencilMode::ShadeMarked;
    let mut backface = desc(names[1], m.volume.raw, true);
    backface.cull = vk::CullModeFlags::FRONT;
    backface.depth = DepthMode { test: true, write: false, compare: vk::CompareOp::LESS_OR_EQUAL };
    let mut fullscreen = desc(names[2], m.light_fullscreen.raw, false);
    fullscreen.depth = GEOMETRY_PIXELS;
    Ok(LightPipelines {
        stencil: Pipeline::graphics(device, &stencil)?,
        backface: Pipeline::graphics(device, &backface)?,
        fullscreen: Pipeline::graphics(device, &fullscreen)?,
    })
}

pub(super) fn build_pipelines(
    device: &Arc<Device>,
    plan: &Plan,
    settings: &Settings,
    passes: &[vk::RenderPass],
    scene_layout: &PipelineLayout,
    lighting_layout: &PipelineLayout,
    resolve_layout: &PipelineLayout,
) -> gpu::Result<Pipelines> {
    // (render pass, subpass within it) of a named subpass.
    let at = |name: &str| plan.locate(name).map(|(p, sub)| (passes[p], sub));
    let fullscreen = ShaderModule::new(device, "lighting/fullscreen.vert")?;
    // Without a resolve subpass (bloom) the tonemap is a post stage (render::post).
    let resolve = match at("resolve") {
        Some((pass, sub)) => {
            let resolve_fs = ShaderModule::new(device, "post/tonemap.frag")?;
            let d = GraphicsPipelineDesc::new(
                "resolve (tonemap)",
                resolve_layout.raw,
                pass,
                sub,
                fullscreen.raw,
                Some(resolve_fs.raw),
            );
            Some(Pipeline::graphics(device, &d)?)
        }
        None => None,
    };
    let scene_vs = ShaderModule::new(device, "forward/scene.vert")?;
    let bulbs = match at("forward") {
        Some((pass, sub)) => {
            let vs = ShaderModule::new(device, "forward/bulb.vert")?;
            let fs = ShaderModule::new(device, "forward/bulb.frag")?;
            let mut d = GraphicsPipelineDesc::new("light bulbs", scene_layout.raw, pass, sub, vs.raw, Some(fs.raw));
            d.vertex = Some(volume_vertex());
            d.cull = vk::CullModeFlags::BACK;
            d.depth = DepthMode::REVERSE_Z_READ;
            Some(Pipeline::graphics(device, &d)?)
        }
        None => None,
    };
    let translucent = match at("forward") {
        Some((pass, sub)) => {
            let fs = ShaderModule::new(device, "forward/translucent.frag")?;
            let faces = |name: &'static str, cull: vk::CullModeFlags| {
                let mut d = GraphicsPipelineDesc::new(name, scene_layout.raw, pass, sub, scene_vs.raw, Some(fs.raw));
                d.vertex = Some(scene_vertex());
                d.depth = DepthMode::REVERSE_Z_READ;
                d.blend = BlendMode::Alpha;
                d.cull = cull;
                Pipeline::graphics(device, &d)
            };
            Some([
                faces("translucent back faces", vk::CullModeFlags::FRONT)?,
                faces("translucent front faces", vk::CullModeFlags::BACK)?,
            ])
        }
        None => None,
    };
    if settings.renderer == RendererKind::Forward {
        let fs = ShaderModule::new(device, "forward/forward.frag")?;
        let (pass, sub) = at("forward").expect("the forward plan has a forward subpass");
        let mut d = GraphicsPipelineDesc::new("forward", scene_layout.raw, pass, sub, scene_vs.raw, Some(fs.raw));
        d.vertex = Some(scene_vertex());
        d.cull = vk::CullModeFlags::BACK;
        d.depth = DepthMode::REVERSE_Z_WRITE;
        return Ok(Pipelines {
            deferred: None,
            forward: Some(Pipeline::graphics(device, &d)?),
            translucent,
            bulbs,
            resolve,
        });
    }

    let preset = settings.gbuffer;
    let (pass, geometry_sub) = at("geometry").expect("the deferred plan has a geometry subpass");
    let geometry_vs = ShaderModule::new(device, &preset.shader("gbuffer/geometry.vert"))?;
    let geometry_fs = ShaderModule::new(device, &preset.shader("gbuffer/geometry.frag"))?;
    let mut d = GraphicsPipelineDesc::new(
        "geometry",
        scene_layout.raw,
        pass,
        geometry_sub,
        geometry_vs.raw,
        Some(geometry_fs.raw),
    );
    d.vertex = Some(scene_vertex());
    d.cull = vk::CullModeFlags::BACK;
    d.depth = DepthMode::REVERSE_Z_WRITE;
    d.color_attachments = preset.targets().len() as u32;
    let geometry = Pipeline::graphics(device, &d)?;
    let (pass, lighting) = at("lighting").expect("the deferred plan has a lighting subpass");

    let m = Modules {
        fullscreen,
        light_fullscreen: ShaderModule::new(device, "lighting/light_fullscreen.vert")?,
        volume: ShaderModule::new(device, "lighting/volume.vert")?,
    };
    let lit = |name: &'static str, vs: vk::ShaderModule, fs: vk::ShaderModule| {
        GraphicsPipelineDesc::new(name, lighting_layout.raw, pass, lighting, vs, Some(fs))
    };

    let ambient_fs = ShaderModule::new(device, &preset.shader("lighting/ambient_directional.frag"))?;
    let mut d = lit("ambient+directional", m.fullscreen.raw, ambient_fs.raw);
    d.depth = GEOMETRY_PIXELS;
    let ambient = Pipeline::graphics(device, &d)?;

    let debug_fs = ShaderModule::new(device, &preset.shader("lighting/debug_view.frag"))?;
    let mut d = lit("debug view", m.fullscreen.raw, debug_fs.raw);
    d.depth = GEOMETRY_PIXELS;
    let debug_view = Pipeline::graphics(device, &d)?;

    // Mark: no colour, no culling, depth test without writes; back faces that fail the depth
    // test increment, front faces decrement (wrapping).
    let mut d = GraphicsPipelineDesc::new("light volume mark", lighting_layout.raw, pass, lighting, m.volume.raw, None);
    d.vertex = Some(volume_vertex());
    d.depth = DepthMode::REVERSE_Z_READ;
    d.stencil = StencilMode::MarkVolume;
    d.blend = BlendMode::NoColor;
    let mark = Pipeline::graphics(device, &d)?;

    let light_fs = ShaderModule::new(device, &preset.shader("lighting/light.frag"))?;
    let flat_fs = ShaderModule::new(device, "lighting/volume_flat.frag")?;
    let shaded = |fs: vk::ShaderModule| {
        move |name: &'static str, vs: vk::ShaderModule, volume: bool| {
            let mut d = GraphicsPipelineDesc::new(name, lighting_layout.raw, pass, lighting, vs, Some(fs));
            d.blend = BlendMode::Additive;
            if volume {
                d.vertex = Some(volume_vertex());
            }
            d
        }
    };
    let shade = light_pipelines(
        device,
        ["light shade (stencil)", "light shade (backface)", "light shade (full screen)"],
        shaded(light_fs.raw),
        &m,
    )?;
    let heat = light_pipelines(
        device,
        ["light heat (stencil)", "light heat (backface)", "light heat (full screen)"],
        shaded(flat_fs.raw),
        &m,
    )?;

    let wireframe = if device.caps.fill_mode_non_solid {
        let mut d = GraphicsPipelineDesc::new(
            "light volume wireframe",
            lighting_layout.raw,
            pass,
            lighting,
            m.volume.raw,
            Some(flat_fs.raw),
        );
        d.vertex = Some(volume_vertex());
        d.polygon_mode = vk::PolygonMode::LINE;
        d.depth = DepthMode::REVERSE_Z_READ; // lines hidden behind surfaces
        d.blend = BlendMode::Additive;
        Some(Pipeline::graphics(device, &d)?)
    } else {
        None
    };
    Ok(Pipelines {
        deferred: Some(DeferredPipelines { geometry, ambient, mark, shade, heat, debug_view, wireframe }),
        forward: None,
        translucent,
        bulbs,
        resolve,
    })
}
