//! One renderer across frames: light buffers and query pools that grow between frames, and
//! size changes, are replaced by retiring the old objects (no device wait); the frames
//! after them are the same as fresh renderers' frames, and validation stays silent.

mod common;
use common::Gpu;
use vkdefer::render::{FrameStats, LightVolumes, Renderer, Settings};
use vkdefer::scene::builtin;

const W: u32 = 80;
const H: u32 = 48;

/// Renders with `method`, grows the light list by 300 lights, renders again; the grown frame
/// must equal a fresh renderer's. Returns the (grown, fresh) statistics.
fn grow_lights(gpu: &Gpu, method: LightVolumes) -> (FrameStats, FrameStats) {
    let mut scene = builtin::default_scene();
    let settings = Settings { counters: true, stats: true, light_volumes: method, ..Default::default() };
    let mut r = Renderer::new(&gpu.device, &settings, &scene).expect("renderer");
    let before = r.render(W, H).expect("first frame");
    // Far more lights than the first frame's light, cluster and query buffers hold.
    let extra = builtin::random_lights(300, 7);
    r.scene_mut().lights.extend(extra.iter().cloned());
    let grown = r.render(W, H).expect("frame after growing");
    gpu.assert_clean();
    scene.lights.extend(extra);
    let fresh = gpu.render(&settings, &scene, W, H);
    assert_eq!(grown.image.as_raw(), fresh.image.as_raw(), "{method:?}: grown buffers must give the fresh frame");
    assert_ne!(grown.image.as_raw(), before.image.as_raw(), "{method:?}: 300 more lights must change the frame");
    let (g, f) = (grown.stats.expect("stats"), fresh.stats.expect("stats"));
    assert_eq!(g.lights, scene.lights.len());
    (g, f)
}

#[test]
fn growing_the_light_list_between_frames_matches_a_fresh_renderer() {
    let gpu = Gpu::new();
    // The stencil method counts fragments per light: its per-light query pool grows too.
    let (g, f) = grow_lights(&gpu, LightVolumes::Stencil);
    assert_eq!(g.shaded_per_light, f.shaded_per_light, "per-light counts of the grown query pool");
    assert!(g.shaded_per_light.len() >= 300, "one count per point/spot light: {}", g.shaded_per_light.len());
    // The clustered method's cluster lists grow with the lights.
    let (g, f) = grow_lights(&gpu, LightVolumes::Clustered);
    assert_eq!(g.light_list_entries, f.light_list_entries, "cluster list entries read");
    assert!(g.light_list_entries > 0);
    gpu.finish();
}

#[test]
fn resizing_between_frames_matches_fresh_renderers() {
    let gpu = Gpu::new();
    let scene = builtin::default_scene();
    let settings =
        Settings { ssao: vkdefer::render::SsaoSettings { enabled: true, ..Default::default() }, ..Default::default() };
    let mut r = Renderer::new(&gpu.device, &settings, &scene).expect("renderer");
    let small = r.render(W, H).expect("small");
    let large = r.render(2 * W, H + 16).expect("large");
    let again = r.render(W, H).expect("small again");
    gpu.assert_clean();
    assert_eq!(large.image.dimensions(), (2 * W, H + 16));
    assert_eq!(small.image.as_raw(), again.image.as_raw(), "the same size renders the same frame after a resize");
    let fresh = gpu.render(&settings, &scene, 2 * W, H + 16);
    assert_eq!(large.image.as_raw(), fresh.image.as_raw(), "a resized renderer matches a fresh one");
    drop(r);
    gpu.finish();
}
