//! What the renderer reports: where building it spent its time, and a frame's GPU times
//! and counters (`--stats`, `--timings`, bench and the profiler).

/// Where [`Renderer::new`] spent its time, in milliseconds.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct BuildTimings {
    /// Texture upload and mipmap generation (decoding happens while loading the scene).
    pub textures_ms: f64,
    /// Shader modules and graphics pipelines.
    pub pipelines_ms: f64,
    /// Vertex and index buffers.
    pub buffers_ms: f64,
    /// Image-based lighting's precompute (BRDF table, SH9, prefiltered cube) and upload.
    pub environment_ms: f64,
}

/// GPU time and counters of one frame (`--stats`).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct FrameStats {
    /// (pass or subpass name, GPU milliseconds)
    pub gpu_ms: Vec<(String, f64)>,
    pub gpu_total_ms: f64,
    /// Fragment-shader invocations per pass: geometry, ambient+directional, point/spot lights, extra directional lights (forward: the one pass).
    pub fragment_invocations: Vec<(String, u64)>,
    /// Samples that passed the depth test while marking light volumes (stencil method; occlusion queries).
    pub mark_samples_passed: u64,
    /// Fragments that passed every test in the point/spot shading draws (occlusion queries):
    /// the pixels actually shaded, summed over lights.
    pub shaded_fragments: u64,
    /// Shaded fragments per point/spot light, in the GPU order (points, then spots); stencil method only.
    pub shaded_per_light: Vec<u64>,
    /// Fragments that passed the depth test in the geometry subpass (or the forward pass).
    pub geometry_samples: u64,
    /// Pixels covered by geometry (the ambient pass's depth test against the far clear).
    pub geometry_pixels: u64,
    /// Fragments that passed the depth test in the deferred FORWARD subpass (light bulbs and
    /// translucent surfaces).
    pub forward_samples: u64,
    /// Directional lights beyond the first (each shades every geometry pixel).
    pub extra_directional: u32,
    /// Light indices read from the cluster lists by the clustered lighting pass (counters on).
    pub light_list_entries: u64,
    /// Light indices the translucent surfaces read from their cluster lists (forward+),
    /// counted by their shader with counters on.
    pub forward_list_entries: u64,
    /// Samples per pixel (MSAA; 1 without). The occlusion counts above are in samples.
    pub msaa_samples: u32,
    /// MSAA pixels whose samples differ (the edge mark; lit per sample), counters on.
    pub complex_pixels: u64,
    /// `--msaa-shading list`: geometry samples of the complex pixels the compose subpass
    /// shaded again, one each (occlusion query), counters on.
    pub complex_samples_shaded: u64,
    /// CPU milliseconds spent binning the lights into the cluster lists (0 without lists).
    pub cluster_bin_ms: f64,
    pub lights: usize,
    /// The scene's size (the output's times the render scale).
    pub scene_size: [u32; 2],
    /// Shadow atlas tiles rendered this frame, and kept from an earlier frame (the light and
    /// its casters did not move).
    pub shadow_tiles_rendered: u32,
    pub shadow_tiles_cached: u32,
    /// Caster draws the shadow pass recorded (over every rendered tile).
    pub shadow_draws: u32,
    /// Atlas texels of the tiles rendered this frame (each cleared, then written by casters).
    pub shadow_texels_rendered: u64,
    /// Caster samples that passed the depth test in the shadow pass (occlusion query,
    /// counters on; 0 when every tile was kept).
    pub shadow_samples: u64,
}
