//! The shading rates of the LIGHTING subpass (once per pixel, once per sample, or both with
//! MSAA edge detection) and [`Kit`], which builds a pipeline for each rate.

use super::super::{desc, lit_shader, BuildCtx};
use crate::render::scene_gpu::volume_vertex;
use crate::render::MsaaShading;
use crate::vk::{
    self as gpu, BlendMode, DepthMode, Encoder, GraphicsPipelineDesc, Pipeline, ShaderModule, StencilMode,
};
use ash::vk;

/// Depth LESS against the reverse-Z far clear value 0: passes on geometry pixels only.
pub(super) const GEOMETRY_PIXELS: DepthMode = DepthMode { test: true, write: false, compare: vk::CompareOp::LESS };

/// The stencil bit the MSAA edge mark sets on complex pixels. The light-volume marks share
/// the stencil: with the edge mark a batch has 7 lights, without it 8.
pub(super) const EDGE_BIT: u32 = 0x80;

/// One rate: once per pixel, or (MSAA complex pixels, or `--msaa-shading all`) once per
/// sample.
pub(super) struct Rate {
    /// The shader variant (`#msaa`: per pixel of a multisampled G-buffer, `#msaa-sample`:
    /// per sample).
    pub variant: &'static str,
    pub per_sample: bool,
    /// The stencil value of the edge bit this rate's draws pass on (with `Rates::edge_mask`).
    pub edge_ref: u32,
}

/// The rates every shading draw runs at, in order. With edge detection the replacing draws
/// of the per-pixel rate (blend replace: the base, the debug views) run over complex pixels
/// too, without a stencil test: the per-sample rate overwrites them right after.
pub(super) struct Rates {
    list: Vec<Rate>,
    /// The stencil bits every shading draw tests: [`EDGE_BIT`] with edge detection, else 0.
    pub edge_mask: u32,
}

/// One pipeline per rate, in the order of [`Rates`].
pub(super) type PerRate = Vec<Pipeline>;

impl Rates {
    /// The rates of a subpass rasterizing `samples` samples with `shading` (`--msaa-shading
    /// list` lights single-sampled resolves: one rate, as without MSAA).
    pub fn new(samples: u32, shading: MsaaShading) -> Rates {
        let rate = |variant, per_sample, edge_ref| Rate { variant, per_sample, edge_ref };
        let edges = samples > 1 && shading == MsaaShading::Edges;
        let list = match (samples > 1, edges) {
            (false, _) => vec![rate("", false, 0)],
            (true, false) => vec![rate("#msaa-sample", true, 0)],
            (true, true) => vec![rate("#msaa", false, 0), rate("#msaa-sample", true, EDGE_BIT)],
        };
        Rates { list, edge_mask: if edges { EDGE_BIT } else { 0 } }
    }

    pub fn iter(&self) -> std::slice::Iter<'_, Rate> {
        self.list.iter()
    }

    /// One rate: every draw binds its pipeline once.
    pub fn single(&self) -> bool {
        self.list.len() == 1
    }

    /// MSAA with edge detection: complex pixels are marked and shaded per sample.
    pub fn edges(&self) -> bool {
        self.edge_mask != 0
    }

    /// Point and spot lights marked per stencil batch: one stencil bit each.
    pub fn batch(&self) -> u32 {
        if self.edges() {
            7
        } else {
            8
        }
    }

    /// The stencil test of the shading draws. With edge detection every one tests the edge
    /// bit; with one rate none does (on lavapipe a stencil test costs a multisampled
    /// full-screen draw more than its shading).
    fn test(&self) -> StencilMode {
        if self.edges() {
            StencilMode::Test
        } else {
            StencilMode::Off
        }
    }

    /// Binds each rate's pipeline of `pipelines` with its stencil test and records `draw`.
    /// `replaces`: a draw with blend replace, whose per-pixel rate tests no stencil.
    pub fn each(&self, enc: &Encoder, pipelines: &PerRate, replaces: bool, draw: impl Fn()) {
        for (rate, pipeline) in self.list.iter().zip(pipelines) {
            enc.bind_pipeline(pipeline);
            if self.edges() && !(replaces && rate.edge_ref == 0) {
                enc.stencil(self.edge_mask, 0, rate.edge_ref);
            }
            draw();
        }
    }
}

/// The vertex shaders the lighting draws share.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Vertex {
    /// One full-screen triangle.
    Fullscreen,
    /// One full-screen triangle per instance: a light each.
    LightFullscreen,
    /// The light volume meshes (`scene_gpu::volume_vertex`).
    Volume,
    /// Two triangles per instance: a light's bounding rectangle on the screen.
    LightQuad,
}

/// What the lighting pipelines are built from: the subpass, the pipeline layout, the rates,
/// the vertex shaders and the shared fragment shaders.
pub(super) struct Kit<'c, 'a> {
    pub ctx: &'c BuildCtx<'a>,
    pub layout: vk::PipelineLayout,
    pub rates: &'c Rates,
    fullscreen: ShaderModule,
    light_fullscreen: ShaderModule,
    volume: ShaderModule,
    light_quad: ShaderModule,
    /// One flat count per light: the stencil-coverage heat map and the wireframes.
    pub flat_fs: ShaderModule,
    /// Per rate: the light function (`lighting/light.frag`).
    shade_fs: Vec<ShaderModule>,
}

impl<'c, 'a> Kit<'c, 'a> {
    pub fn new(ctx: &'c BuildCtx<'a>, layout: vk::PipelineLayout, rates: &'c Rates) -> gpu::Result<Self> {
        let device = ctx.device;
        let mut kit = Kit {
            ctx,
            layout,
            rates,
            fullscreen: ShaderModule::new(device, "lighting/fullscreen.vert")?,
            light_fullscreen: ShaderModule::new(device, "lighting/light_fullscreen.vert")?,
            volume: ShaderModule::new(device, "lighting/volume.vert")?,
            light_quad: ShaderModule::new(device, "lighting/light_quad.vert")?,
            flat_fs: ShaderModule::new(device, "lighting/volume_flat.frag")?,
            shade_fs: Vec::new(),
        };
        for rate in rates.iter() {
            let fs = kit.module(rate, "lighting/light.frag", true)?;
            kit.shade_fs.push(fs);
        }
        Ok(kit)
    }

    /// The fragment shader `path` of the G-buffer preset in `rate`'s variant; `lit`: one
    /// that shades with the light function (its cookie variant when the scene has cookies).
    pub fn module(&self, rate: &Rate, path: &str, lit: bool) -> gpu::Result<ShaderModule> {
        let key = self.ctx.settings.gbuffer.shader(path);
        let key = if lit { lit_shader(self.ctx, &key) } else { key };
        ShaderModule::new(self.ctx.device, &(key + rate.variant))
    }

    pub fn vertex(&self, vertex: Vertex) -> &ShaderModule {
        match vertex {
            Vertex::Fullscreen => &self.fullscreen,
            Vertex::LightFullscreen => &self.light_fullscreen,
            Vertex::Volume => &self.volume,
            Vertex::LightQuad => &self.light_quad,
        }
    }

    /// A pipeline description in this subpass with the lighting layout.
    pub fn desc<'n>(&'n self, name: &'n str, vertex: Vertex, fs: Option<&ShaderModule>) -> GraphicsPipelineDesc<'n> {
        let mut d = desc(self.ctx, name, self.layout, self.vertex(vertex).raw, fs.map(|f| f.raw));
        if vertex == Vertex::Volume {
            d.vertex = Some(volume_vertex());
        }
        d
    }

    /// `what` at every rate: a full-screen draw over the geometry pixels with the fragment
    /// shader `path` (`lit`: see [`Kit::module`]) and `blend`.
    pub fn full(&self, what: &str, path: &str, lit: bool, blend: BlendMode) -> gpu::Result<PerRate> {
        self.rates
            .iter()
            .map(|rate| {
                let name = label(what, rate);
                let fs = self.module(rate, path, lit)?;
                let mut d = self.desc(&name, Vertex::Fullscreen, Some(&fs));
                d.depth = GEOMETRY_PIXELS;
                // A draw that replaces (the base, the debug views) runs at the per-pixel rate
                // everywhere, complex pixels too: the per-sample rate overwrites those next.
                // It saves a stencil test per sample, which lavapipe pays dearly for.
                let overwritten = blend == BlendMode::Replace && rate.edge_ref == 0;
                d.stencil = if overwritten { StencilMode::Off } else { self.rates.test() };
                d.blend = blend;
                d.sample_shading = rate.per_sample;
                Pipeline::graphics(self.ctx.device, &d)
            })
            .collect()
    }

    /// A light-volume method's pipelines drawing `shade` at every rate: additive, the rate's
    /// stencil test, `vertex`; `method` names it and `adjust` sets what the method changes.
    pub fn lights(
        &self,
        method: &str,
        vertex: Vertex,
        shade: Shade,
        adjust: impl Fn(&mut GraphicsPipelineDesc),
    ) -> gpu::Result<PerRate> {
        let words = self.ctx.config.with_light_kind(shade as u32);
        self.rates
            .iter()
            .zip(&self.shade_fs)
            .map(|(rate, light_fs)| {
                let name = label(&format!("light {} ({method})", shade.name()), rate);
                let fs = if shade == Shade::Heat { &self.flat_fs } else { light_fs };
                let mut d = self.desc(&name, vertex, Some(fs));
                d.specialization = &words;
                d.blend = BlendMode::Additive;
                d.stencil = self.rates.test();
                d.sample_shading = rate.per_sample;
                adjust(&mut d);
                Pipeline::graphics(self.ctx.device, &d)
            })
            .collect()
    }
}

/// What a light pipeline draws: the light function (`lighting/light.frag`) for one kind of
/// light, its `LIGHT_KIND` constant (`config::LIGHT_KIND_ID`), so that a draw of point
/// lights carries no spot code and the reverse; or the heat map's flat count per light.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Shade {
    Heat = 0,
    Point = 1,
    Spot = 2,
    Directional = 3,
}

impl Shade {
    fn name(self) -> &'static str {
        match self {
            Shade::Heat => "heat",
            Shade::Point => "point",
            Shade::Spot => "spot",
            Shade::Directional => "directional",
        }
    }
}

/// A pipeline's name: `what`, and " per sample" at the per-sample rate.
fn label(what: &str, rate: &Rate) -> String {
    format!("{what}{}", if rate.per_sample { " per sample" } else { "" })
}
