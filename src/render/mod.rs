//! The renderer: the scene on the GPU, and frame recording for the deferred plan
//! (G-buffer → stencil-marked lights → tonemap) and the forward reference. The settings
//! it takes live in [`crate::settings`] and are re-exported here.

pub mod caps;
pub mod clusters;
pub mod config;
pub mod cookies;
pub mod decode;
pub mod environment;
pub mod exposure;
pub mod frame;
pub mod gbuffer;
pub mod lights;
pub mod materials;
mod passes;
pub mod plan;
mod queries;
pub mod readback;
mod renderer;
pub mod scene_gpu;
pub mod shadows;
pub mod stats;
pub mod targets;
pub mod textures;

pub use crate::color::{linear_to_srgb, srgb_to_linear};
pub use crate::settings::{
    Antialias, BloomSettings, ClusterGrid, DebugView, FormatOverride, LightVolumes, MsaaShading, Preset, RendererKind,
    Settings, ShadowSettings, ShadowSize, SsaoSettings, Tonemap,
};
pub use crate::vk::{Error, OutOfMemory};
pub use config::ShaderConfig;
pub use lights::FrameScene;
pub use passes::taa::JITTER_PHASES;
pub use plan::{Plan, PlanSettings};
pub use readback::{psnr, Capture, RenderedFrame};
pub use renderer::{Output, Renderer};
pub use stats::{BuildTimings, FrameStats};
