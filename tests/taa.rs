//! TAA (`--aa taa`): the motion vectors are exact for a camera translation, a camera rotation
//! and an object moved between two frames (expected values by hand); a still camera
//! converges towards an 8x8-supersampled reference (PSNR against no-AA and FXAA); a moving
//! object leaves no trail; half the render size with TAA stays close to native; history
//! resets, resizes, scale changes and view changes are validation-clean.

mod common;
use common::{f16_to_f32, Gpu};
use glam::{Mat4, Quat, Vec3};
use vkdefer::render::{psnr, Antialias, DebugView, RenderedFrame, Renderer, Settings, Tonemap};
use vkdefer::scene::{Camera, Material, MeshData, Scene};

/// A square plane of side `size` facing +Z (the camera), at `centre`.
fn facing(size: f32, centre: Vec3) -> (MeshData, Mat4) {
    let rot = Quat::from_rotation_arc(Vec3::Y, Vec3::Z);
    (MeshData::plane(size, 1.0), Mat4::from_rotation_translation(rot, centre))
}

fn white() -> Material {
    Material { albedo: Vec3::ONE, specular: 0.0, ..Default::default() }
}

/// Camera at (0, 0, 5) looking down -Z with a 90° vertical field of view: on a square image
/// a point at view depth D and x maps to NDC x / D (the projection's focal length is 1).
fn camera() -> Camera {
    Camera { position: Vec3::new(0.0, 0.0, 5.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 90.0, near: 0.1 }
}

/// A wall at z = 0 (view depth 5) and a 1-unit square at z = 1 (view depth 4) centred on
/// (-1.5, 1.5): object 1.
fn motion_scene() -> Scene {
    let mut s = Scene { camera: camera(), ambient: Vec3::ONE, ..Default::default() };
    let (wall, at) = facing(40.0, Vec3::ZERO);
    let wall = s.add_mesh(wall);
    s.add_object(wall, white(), at);
    let (square, at) = facing(1.0, Vec3::new(-1.5, 1.5, 1.0));
    let square = s.add_mesh(square);
    s.add_object(square, white(), at);
    s
}

const SIZE: u32 = 64;

/// The motion (UV units, current minus previous) at pixel (x, y) of a captured frame.
fn motion_at(f: &RenderedFrame, x: u32, y: u32) -> [f32; 2] {
    let c = f.capture("motion").expect("the motion target is captured");
    let t = c.texel(x, y);
    [f16_to_f32(u16::from_le_bytes([t[0], t[1]])), f16_to_f32(u16::from_le_bytes([t[2], t[3]]))]
}

/// The NDC x of pixel column `x` (its centre) on a SIZE-wide image.
fn ndc(x: u32) -> f32 {
    (x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0
}

fn taa() -> Settings {
    Settings { aa: Antialias::Taa, tonemap: Tonemap::None, capture: true, ..Default::default() }
}

fn assert_motion(f: &RenderedFrame, x: u32, y: u32, want: [f32; 2], what: &str) {
    assert_motion_within(f, x, y, want, 5e-4, what)
}

/// `tol`: half floats (5e-4 at these sizes), plus what the jitter (up to half a pixel) moves
/// a motion that varies over the image.
fn assert_motion_within(f: &RenderedFrame, x: u32, y: u32, want: [f32; 2], tol: f32, what: &str) {
    let got = motion_at(f, x, y);
    let ok = (got[0] - want[0]).abs() < tol && (got[1] - want[1]).abs() < tol;
    assert!(ok, "{what}: motion at ({x},{y}) is {got:?}, by hand {want:?}");
}

#[test]
fn motion_vectors_are_exact_for_camera_and_object_motion() {
    let gpu = Gpu::new();
    let s = motion_scene();
    let mut r = Renderer::new(&gpu.device, &taa(), &s).expect("renderer");
    let still = r.render(SIZE, SIZE).expect("frame");
    // The wall pixel at the centre and one inside the square (centre (-1.5, 1.5) at depth 4:
    // NDC (-0.375, -0.375), pixel (20, 20)).
    let (wall, square) = ((40, 40), (20, 20));
    assert_motion(&still, wall.0, wall.1, [0.0, 0.0], "first frame");

    // Camera translation by +0.2 in x: a point at depth D moves by -0.2 / D in NDC, half
    // that in UV: the wall (D = 5) -0.02, the square (D = 4) -0.025.
    r.scene_mut().camera.position.x += 0.2;
    r.scene_mut().camera.target.x += 0.2;
    let moved = r.render(SIZE, SIZE).expect("frame");
    assert_motion(&moved, wall.0, wall.1, [-0.02, 0.0], "camera translation, wall");
    assert_motion(&moved, square.0, square.1, [-0.025, 0.0], "camera translation, square");
    // Standing still again: no motion.
    let again = r.render(SIZE, SIZE).expect("frame");
    assert_motion(&again, wall.0, wall.1, [0.0, 0.0], "still after the translation");

    // Rotation by 5° about Y towards +x, from (0.2, 0, 5): the ray of NDC x_c hits the
    // wall where the last camera saw NDC (x_c + tan θ) / (1 − x_c tan θ); the motion is half
    // of x_c minus that. It varies across the image, so the jitter (half a pixel, 1/SIZE in
    // NDC) moves it by up to the change over one pixel.
    let theta = 5f32.to_radians();
    let c = &mut r.scene_mut().camera;
    c.target = c.position + Vec3::new(theta.sin(), 0.0, -theta.cos()) * 5.0;
    let turned = r.render(SIZE, SIZE).expect("frame");
    let t = theta.tan();
    let by_hand = |xc: f32| 0.5 * (xc - (xc + t) / (1.0 - xc * t));
    for x in [32, 40, 48] {
        let xc = ndc(x);
        let slope = (by_hand(xc + 1.0 / SIZE as f32) - by_hand(xc)).abs();
        assert_motion_within(&turned, x, 32, [by_hand(xc), 0.0], 5e-4 + slope, "camera rotation");
    }
    // At the centre column that is about -0.5 tan 5° = -0.0437 UV.
    assert!((motion_at(&turned, 32, 32)[0] + 0.0437).abs() < 0.002);

    // Back to the first camera (a cut: no motion), then the square moves by +0.3 in x: its
    // pixels move by 0.3 / 4 NDC = 0.0375 UV; the wall stays.
    r.scene_mut().camera = camera();
    r.reset_history();
    let cut = r.render(SIZE, SIZE).expect("frame");
    assert_motion(&cut, wall.0, wall.1, [0.0, 0.0], "after a cut");
    assert!(r.set_object_transform(1, facing(1.0, Vec3::new(-1.2, 1.5, 1.0)).1));
    let object = r.render(SIZE, SIZE).expect("frame");
    assert_motion(&object, 22, 20, [0.0375, 0.0], "moved square");
    assert_motion(&object, wall.0, wall.1, [0.0, 0.0], "wall beside the moved square");
    // The next frame, with the square at rest, has no motion left.
    let rest = r.render(SIZE, SIZE).expect("frame");
    assert_motion(&rest, 22, 20, [0.0, 0.0], "square at rest");
    drop(r);
    gpu.finish();
}

/// White shapes on black, rotated so every edge is a staircase without anti-aliasing.
fn edge_scene() -> Scene {
    let mut s = Scene {
        camera: Camera { fov_y_deg: 40.0, ..camera() },
        ambient: Vec3::ONE,
        background: Vec3::ZERO,
        ..Default::default()
    };
    for (i, (deg, centre)) in
        [(30f32, Vec3::new(-0.6, 0.2, 0.0)), (-12.0, Vec3::new(0.7, -0.3, 0.5))].into_iter().enumerate()
    {
        let rot = Quat::from_rotation_z(deg.to_radians()) * Quat::from_rotation_arc(Vec3::Y, Vec3::Z);
        let mesh = s.add_mesh(MeshData::plane(1.0 + 0.3 * i as f32, 1.0));
        s.add_object(mesh, white(), Mat4::from_rotation_translation(rot, centre));
    }
    s
}

/// `big` (`factor` times the size of the result) averaged over factor x factor blocks in
/// linear light, then encoded as sRGB again.
fn downsample(big: &image::RgbaImage, factor: u32) -> image::RgbaImage {
    let (w, h) = (big.width() / factor, big.height() / factor);
    image::RgbaImage::from_fn(w, h, |x, y| {
        let mut sum = [0.0f32; 3];
        for dy in 0..factor {
            for dx in 0..factor {
                let p = big.get_pixel(x * factor + dx, y * factor + dy);
                for c in 0..3 {
                    sum[c] += vkdefer::render::srgb_to_linear(p[c] as f32 / 255.0);
                }
            }
        }
        let n = (factor * factor) as f32;
        let enc = |v: f32| (vkdefer::render::linear_to_srgb(v / n) * 255.0).round() as u8;
        image::Rgba([enc(sum[0]), enc(sum[1]), enc(sum[2]), 255])
    })
}

#[test]
fn a_still_camera_converges_towards_the_supersampled_frame() {
    let gpu = Gpu::new();
    let s = edge_scene();
    let (w, h) = (96, 64);
    let base = Settings { tonemap: Tonemap::None, ..Default::default() };
    let reference = downsample(&gpu.render(&base, &s, w * 8, h * 8).image, 8);
    let plain = gpu.render(&base, &s, w, h).image;
    let fxaa = gpu.render(&Settings { aa: Antialias::Fxaa, ..base.clone() }, &s, w, h).image;
    let mut r = Renderer::new(&gpu.device, &Settings { aa: Antialias::Taa, ..base }, &s).expect("renderer");
    let mut frames = Vec::new();
    for _ in 0..16 {
        frames.push(r.render(w, h).expect("frame").image);
    }
    drop(r);
    let (p_plain, p_fxaa) = (psnr(&plain, &reference), psnr(&fxaa, &reference));
    let (p_first, p_taa) = (psnr(&frames[0], &reference), psnr(&frames[15], &reference));
    println!("PSNR against the 8x8-supersampled frame ({w}x{h}): no AA {p_plain:.2} dB, FXAA {p_fxaa:.2} dB, TAA frame 1 {p_first:.2} dB, TAA frame 16 {p_taa:.2} dB");
    let _ = frames[15].save(common::out_dir().join("taa_still_16.png"));
    assert!(p_taa > p_plain + 3.0, "TAA {p_taa:.2} dB is not 3 dB above no AA {p_plain:.2} dB");
    assert!(p_taa > p_fxaa + 2.0, "TAA {p_taa:.2} dB is not 2 dB above FXAA {p_fxaa:.2} dB");
    // The first frame has no history: a jittered frame without AA, no better than no AA.
    assert!(p_first < p_plain + 1.0, "frame 1 {p_first:.2} dB vs no AA {p_plain:.2} dB");
    // The staircase: without AA every pixel is black or white; on the edge pixels (those the
    // reference covers partly) the converged frame's coverage error is a third of no AA's.
    assert!(plain.pixels().all(|p| p[0] < 30 || p[0] > 225), "without AA the edges are hard");
    let edge: Vec<(u32, u32)> =
        reference.enumerate_pixels().filter(|(_, _, p)| p[0] > 30 && p[0] < 225).map(|(x, y, _)| (x, y)).collect();
    let coverage = |v: u8| vkdefer::render::srgb_to_linear(v as f32 / 255.0);
    let error = |img: &image::RgbaImage| {
        let e: f32 = edge
            .iter()
            .map(|&(x, y)| (coverage(img.get_pixel(x, y)[0]) - coverage(reference.get_pixel(x, y)[0])).abs())
            .sum();
        e / edge.len() as f32
    };
    let (e_plain, e_taa) = (error(&plain), error(&frames[15]));
    println!(
        "mean coverage error on {} edge pixels: no AA {e_plain:.3}, FXAA {:.3}, TAA {e_taa:.3}",
        edge.len(),
        error(&fxaa)
    );
    assert!(edge.len() > 100 && e_taa < e_plain / 3.0, "edge coverage error: TAA {e_taa:.3}, no AA {e_plain:.3}");
    gpu.finish();
}

/// A panning camera keeps the anti-aliasing: after 16 still frames the camera moves 1.5 px a
/// frame (0.085 units at depth 5) for 8 frames; the history follows the motion vectors, so
/// the last frame stays close to the supersampled frame at the final position (measured
/// 30.24 dB; with the history read at the same pixel as if nothing moved: 23.02 dB, below no
/// AA at 23.86).
#[test]
fn a_panning_camera_keeps_the_anti_aliasing() {
    let gpu = Gpu::new();
    let s = edge_scene();
    let (w, h) = (96, 64);
    let base = Settings { tonemap: Tonemap::None, ..Default::default() };
    let mut r = Renderer::new(&gpu.device, &Settings { aa: Antialias::Taa, ..base.clone() }, &s).expect("renderer");
    for _ in 0..16 {
        r.render(w, h).expect("frame");
    }
    let mut last = None;
    for _ in 0..8 {
        let c = &mut r.scene_mut().camera;
        c.position.x += 0.085;
        c.target.x += 0.085;
        last = Some(r.render(w, h).expect("frame").image);
    }
    let moved = Scene { camera: r.scene().camera, ..s.clone() };
    drop(r);
    let reference = downsample(&gpu.render(&base, &moved, w * 8, h * 8).image, 8);
    let plain = gpu.render(&base, &moved, w, h).image;
    let (p_taa, p_plain) = (psnr(last.as_ref().unwrap(), &reference), psnr(&plain, &reference));
    println!("panning: TAA {p_taa:.2} dB, no AA {p_plain:.2} dB against the 8x8-supersampled frame");
    assert!(p_taa > p_plain + 4.0, "panning: TAA {p_taa:.2} dB is not 4 dB above no AA {p_plain:.2} dB");
    gpu.finish();
}

#[test]
fn a_moving_object_leaves_no_trail() {
    let gpu = Gpu::new();
    let mut s = Scene { camera: camera(), ambient: Vec3::ONE, background: Vec3::ZERO, ..Default::default() };
    let (square, at) = facing(1.0, Vec3::new(-2.0, 0.0, 0.0));
    let square = s.add_mesh(square);
    s.add_object(square, white(), at);
    // Natively and upsampling from half the size.
    for scale in [1.0, 0.5] {
        let settings =
            Settings { aa: Antialias::Taa, tonemap: Tonemap::None, render_scale: scale, ..Default::default() };
        let mut r = Renderer::new(&gpu.device, &settings, &s).expect("renderer");
        // Eight still frames build a history of the square at x = -2 (NDC -0.4 ± 0.1: columns
        // 16..=22 of 64), then it moves by 0.1 per frame (0.02 NDC, 0.64 px) for 24 frames, to
        // x = 0.4 (NDC 0.08 ± 0.1: columns 31..=37 at the end).
        for _ in 0..8 {
            r.render(SIZE, SIZE).expect("frame");
        }
        let mut last = None;
        for i in 1..=24 {
            let x = -2.0 + 0.1 * i as f32;
            r.set_object_transform(0, facing(1.0, Vec3::new(x, 0.0, 0.0)).1);
            last = Some(r.render(SIZE, SIZE).expect("frame").image);
        }
        drop(r);
        let img = last.unwrap();
        let _ = img.save(common::out_dir().join(format!("taa_trail_{scale}.png")));
        // Where it stood, and where it passed 10 or more frames ago (column 24 spans NDC -0.25
        // to -0.22; the square last covered it at x = -0.6, frame 14 of 24): columns 0..=24 are
        // background again, every row.
        let worst = (0..SIZE).flat_map(|y| (0..=24).map(move |x| (x, y))).map(|(x, y)| img.get_pixel(x, y)[0]).max();
        assert!(worst.unwrap() <= 8, "scale {scale}: a trail: {worst:?} of 255 behind the square");
        // And the square itself is there, white.
        assert!(img.get_pixel(34, 32)[0] > 240, "scale {scale}: the square at its end: {:?}", img.get_pixel(34, 32));
    }
    gpu.finish();
}

/// With TAA off the plan has no motion target, no history and no TAA pass, and the geometry
/// subpass writes the G-buffer only; with it, the motion target follows the G-buffer's
/// targets and the last pass writes the output and the history.
#[test]
fn the_motion_target_and_history_exist_only_with_taa() {
    use vkdefer::render::plan::{Slot, SubpassKind};
    let gpu = Gpu::new();
    let s = motion_scene();
    for aa in [Antialias::None, Antialias::Fxaa, Antialias::Taa] {
        let r = Renderer::new(&gpu.device, &Settings { aa, ..Default::default() }, &s).expect("renderer");
        let plan = r.plan();
        let on = aa == Antialias::Taa;
        assert_eq!(plan.find(Slot::Motion).is_some(), on, "{aa:?}");
        assert_eq!(plan.find(Slot::History).is_some(), on, "{aa:?}");
        let geometry = &plan.subpasses[plan.subpass_of(SubpassKind::Geometry).unwrap()];
        let targets = plan.attachments.iter().filter(|a| matches!(a.slot, Slot::GBuffer(_))).count();
        assert_eq!(geometry.colors.len(), targets + usize::from(on), "{aa:?}");
        if on {
            let motion = plan.find(Slot::Motion).unwrap();
            assert_eq!(geometry.colors.last().unwrap().0, motion);
            let last = plan.subpasses.last().unwrap();
            assert_eq!(last.name, "taa");
            assert_eq!(last.colors.iter().map(|c| c.0).collect::<Vec<_>>(), [0, plan.find(Slot::History).unwrap()]);
        }
    }
    gpu.finish();
}

#[test]
fn resets_resizes_and_view_changes_are_validation_clean() {
    let gpu = Gpu::new();
    let s = motion_scene();
    let mut r = Renderer::new(&gpu.device, &taa(), &s).expect("renderer");
    for _ in 0..3 {
        r.render(48, 40).expect("frame");
    }
    r.reset_history();
    r.render(48, 40).expect("frame after a reset");
    for _ in 0..2 {
        r.render(72, 50).expect("frame after a resize");
    }
    // The motion view of a still camera: no motion anywhere, mid grey (0.5 in linear light is
    // 188 in sRGB).
    r.set_debug_view(DebugView::Motion);
    let view = r.render(72, 50).expect("motion view").image;
    assert!(
        view.pixels().all(|p| (187..=189).contains(&p[0]) && (187..=189).contains(&p[1])),
        "{:?}",
        view.get_pixel(0, 0)
    );
    r.set_debug_view(DebugView::Final);
    r.render(72, 50).expect("frame");
    r.render(48, 40).expect("frame after a shrink");
    drop(r);
    // TAA with MSAA is a clear error, not a panic.
    let e = Renderer::new(&gpu.device, &Settings { msaa: 4, ..taa() }, &s).err().expect("an error");
    assert!(e.to_string().contains("--aa taa does not combine with --msaa 4"), "{e}");
    gpu.finish();
}

/// Render scale 0.5 with TAA, converged, against native TAA and the supersampled reference;
/// and without TAA, the bilinear upscale against native. Changing the scale makes no image.
#[test]
fn half_the_render_size_with_taa_stays_close_to_native() {
    let gpu = Gpu::new();
    let s = edge_scene();
    let (w, h) = (96, 64);
    let base = Settings { tonemap: Tonemap::None, ..Default::default() };
    let reference = downsample(&gpu.render(&base, &s, w * 8, h * 8).image, 8);
    let converged = |settings: &Settings, frames: usize| {
        let mut r = Renderer::new(&gpu.device, settings, &s).expect("renderer");
        let mut last = None;
        for _ in 0..frames {
            last = Some(r.render(w, h).expect("frame").image);
        }
        last.unwrap()
    };
    let taa = Settings { aa: Antialias::Taa, ..base.clone() };
    let native = converged(&taa, 32);
    // One jitter cycle at each scale: 64 frames at 0.5, 256 at 0.25 (16 / scale²).
    let half = converged(&Settings { render_scale: 0.5, ..taa.clone() }, 64);
    let quarter = converged(&Settings { render_scale: 0.25, ..taa.clone() }, 256);
    let upscaled = converged(&Settings { render_scale: 0.5, ..base.clone() }, 1);
    let plain = converged(&base, 1);
    let (p_half, p_quarter, p_up) = (psnr(&half, &native), psnr(&quarter, &native), psnr(&upscaled, &native));
    println!(
        "scale 0.5 ({}x{} of {w}x{h}): TAA after 64 frames {p_half:.2} dB against native TAA ({:.2} dB against 8x8 \
         supersampled; native TAA {:.2} dB, no AA {:.2} dB); bilinear upscale {p_up:.2} dB; scale 0.25 after 256 \
         frames {p_quarter:.2} dB",
        w / 2,
        h / 2,
        psnr(&half, &reference),
        psnr(&native, &reference),
        psnr(&plain, &reference)
    );
    let _ = half.save(common::out_dir().join("taa_half.png"));
    // Measured: 31.42 dB against native at 0.5, 26.10 at 0.25, the upscale 21.96 dB
    // (docs/taa.md).
    assert!(p_half > p_up + 8.0, "TAA at half size {p_half:.2} dB is not 8 dB above the upscale {p_up:.2} dB");
    assert!(p_half > 30.5, "TAA at half size: {p_half:.2} dB against native");
    assert!(p_quarter > 25.5 && p_quarter < p_half, "TAA at a quarter: {p_quarter:.2} dB against native");

    // A scale change allocates nothing: no image is created between the frames.
    let mut r = Renderer::new(&gpu.device, &taa, &s).expect("renderer");
    r.render(w, h).expect("frame");
    gpu.device.record_creations(true);
    for scale in [0.5, 0.25, 0.75, 1.0] {
        r.set_render_scale(scale).expect("a scale in range");
        r.render(w, h).expect("frame");
    }
    let made = gpu.device.creations();
    gpu.device.record_creations(false);
    assert!(made.is_empty(), "a scale change created {made:?}");
    assert!(r.set_render_scale(2.0).is_err());
    drop(r);
    // Without TAA or a starting scale below 1 there is no upscale pass to change it with.
    let mut plain_r = Renderer::new(&gpu.device, &base, &s).expect("renderer");
    assert!(plain_r.set_render_scale(0.5).is_err());
    drop(plain_r);
    gpu.finish();
}

/// Every effect of the built-in scene (SSAO, bloom, shadows, bulbs) at render scale 0.5:
/// with the bilinear upscale and with TAA the frame stays close to the native one, TAA the
/// closer. Their
/// filtered reads stop inside the part of each image the scene filled; beyond it the images
/// hold texels of no frame (uninitialised, possibly NaN: this once showed as a magenta floor
/// from NaN green in the bloom chain, and SSAO read its half-size term at the wrong texels).
#[test]
fn every_effect_at_half_the_render_size_stays_close_to_native() {
    let gpu = Gpu::new();
    let scene = vkdefer::scene::builtin::default_scene();
    let mut base = Settings::default();
    vkdefer::scene::builtin::default_settings().apply(&mut base);
    assert!(base.ssao.enabled && base.bloom.enabled && base.shadows.enabled && base.bulbs, "the effects are on");
    let (w, h) = (256, 144);
    let native = gpu.render(&base, &scene, w, h).image;
    let up = gpu.render(&Settings { render_scale: 0.5, ..base.clone() }, &scene, w, h).image;
    let taa = Settings { aa: Antialias::Taa, render_scale: 0.5, ..base.clone() };
    let mut r = Renderer::new(&gpu.device, &taa, &scene).expect("renderer");
    let mut last = None;
    for _ in 0..r.jitter_phases() {
        last = Some(r.render(w, h).expect("frame").image);
    }
    drop(r);
    let taa_img = last.unwrap();
    let (p_up, p_taa) = (psnr(&up, &native), psnr(&taa_img, &native));
    println!("built-in scene at scale 0.5 ({w}x{h}): upscale {p_up:.2} dB, TAA {p_taa:.2} dB against native no AA");
    let _ = up.save(common::out_dir().join("scale_half_upscale.png"));
    let _ = taa_img.save(common::out_dir().join("scale_half_taa.png"));
    assert!(p_up > 24.0 && p_taa > 24.0, "upscale {p_up:.2} dB, TAA {p_taa:.2} dB against native");
    // TAA recovers detail the upscale cannot, its textures read one mip finer (the mip bias
    // of log2 0.5): measured 28.58 against 26.05 dB (27.28 without the bias).
    assert!(p_taa > p_up + 2.0, "TAA {p_taa:.2} dB is not 2 dB above the upscale {p_up:.2} dB");
    gpu.finish();
}

/// The sky moves with the camera's rotation: under an environment of stripes (16 across the
/// horizon's 360°), after 16 still frames the camera turns 1.5° a frame for 8 frames; the sky
/// pixels take the motion of their direction at infinity, so the last frame stays close to a
/// frame without AA at the final camera (measured 35.71 dB; with the sky treated as still, its
/// motion target being 0: 21.82).
#[test]
fn a_turning_camera_keeps_the_sky_in_place() {
    let gpu = Gpu::new();
    let (ew, eh) = (256u32, 64u32);
    let texels = (0..ew * eh)
        .map(|i| if (i % ew) / (ew / 32) % 2 == 0 { Vec3::splat(0.8) } else { Vec3::new(0.1, 0.2, 0.4) })
        .collect();
    let mut scene = Scene {
        camera: Camera { position: Vec3::ZERO, target: Vec3::NEG_Z, fov_y_deg: 60.0, ..Default::default() },
        environment: Some(std::sync::Arc::new(vkdefer::render::environment::Equirect {
            width: ew,
            height: eh,
            texels,
        })),
        ..Default::default()
    };
    // Something to draw, behind the camera.
    let cube = scene.add_mesh(MeshData::cube());
    scene.add_object(cube, white(), Mat4::from_translation(Vec3::new(0.0, 0.0, 50.0)));
    let (w, h) = (96, 64);
    let base = Settings { tonemap: Tonemap::None, ..Default::default() };
    let mut r = Renderer::new(&gpu.device, &Settings { aa: Antialias::Taa, ..base.clone() }, &scene).expect("renderer");
    for _ in 0..16 {
        r.render(w, h).expect("frame");
    }
    let mut last = None;
    for i in 1..=8 {
        let a = (1.5 * i as f32).to_radians();
        r.scene_mut().camera.target = Vec3::new(-a.sin(), 0.0, -a.cos());
        last = Some(r.render(w, h).expect("frame").image);
    }
    let turned = Scene { camera: r.scene().camera, ..scene.clone() };
    drop(r);
    let plain = gpu.render(&base, &turned, w, h).image;
    let p = psnr(last.as_ref().unwrap(), &plain);
    println!("turning camera, sky: TAA {p:.2} dB against no AA at the final camera");
    let _ = last.unwrap().save(common::out_dir().join("taa_sky_turn.png"));
    assert!(p > 30.0, "the sky smears: {p:.2} dB against no AA");
    gpu.finish();
}
