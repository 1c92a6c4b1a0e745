//! What the device must be able to do for a plan: checked once, before anything is built,
//! with messages that name the limit (or the setting the caller must change).

use super::plan::{Plan, RendererKind};
use super::Settings;
use crate::vk::{self as gpu, Device};
use ash::vk;

/// Refuses `--aa taa` where it cannot run: with MSAA, with the forward renderer (no geometry
/// subpass for the motion vectors), or where the history's format cannot be rendered to,
/// filtered and copied.
pub fn check_taa(device: &Device, settings: &Settings) -> gpu::Result<()> {
    if settings.aa == super::Antialias::Fxaa && settings.render_scale < 1.0 {
        return Err(gpu::Error::Misuse(format!(
            "--aa fxaa does not combine with --render-scale {} (the upscale replaces the FXAA pass); use --aa taa",
            settings.render_scale
        )));
    }
    if settings.aa != super::Antialias::Taa {
        return Ok(());
    }
    if settings.msaa > 1 {
        return Err(gpu::Error::Misuse(format!(
            "--aa taa does not combine with --msaa {} (TAA resolves the edges MSAA would; use --msaa 1, or --aa fxaa with MSAA)",
            settings.msaa
        )));
    }
    if settings.renderer != RendererKind::Deferred {
        return Err(gpu::Error::Misuse(
            "--aa taa needs the deferred renderer (its motion vectors come from the geometry subpass)".into(),
        ));
    }
    use vk::FormatFeatureFlags as F;
    let need = F::COLOR_ATTACHMENT | F::SAMPLED_IMAGE_FILTER_LINEAR | F::TRANSFER_SRC | F::TRANSFER_DST;
    let format = super::plan::HISTORY_FORMAT;
    if !device.format_features(format).contains(need) {
        return Err(gpu::Error::Unsupported(format!(
            "--aa taa keeps its history in {} (a colour attachment, filtered and copied), which {} cannot; use --aa fxaa",
            super::gbuffer::format_name(format),
            device.info.name
        )));
    }
    Ok(())
}

/// Refuses settings and plans the device cannot run, naming the limit.
pub fn check_device(device: &Device, settings: &Settings, plan: &Plan) -> gpu::Result<()> {
    let unsupported = |m: String| Err(gpu::Error::Unsupported(m));
    if let Some(why) = settings.debug_view.requirement(settings) {
        return Err(gpu::Error::Misuse(why.into()));
    }
    // Every attachment a post pass samples must be sampleable in its format.
    for (i, a) in plan.attachments.iter().enumerate() {
        let sampled = plan.subpasses.iter().any(|s| s.samples.contains(&(i as u32)));
        if sampled && !device.format_features(a.format).contains(vk::FormatFeatureFlags::SAMPLED_IMAGE) {
            return unsupported(format!(
                "{} ({}) is sampled by a post pass, but {} cannot sample that format; turn SSAO, bloom or FXAA off",
                a.name,
                super::gbuffer::format_name(a.format),
                device.info.name
            ));
        }
    }
    if settings.msaa > 1 {
        if !crate::settings::MSAA_COUNTS.contains(&settings.msaa) {
            return Err(gpu::Error::Misuse(format!("--msaa {}: one of 1, 2, 4, 8", settings.msaa)));
        }
        let want = vk::SampleCountFlags::from_raw(settings.msaa);
        for a in plan.attachments.iter().filter(|a| a.samples > 1) {
            let counts = device.sample_counts(a.format, a.usage);
            if !counts.contains(want) {
                return unsupported(format!(
                    "--msaa {}: {} ({}) supports {} samples per pixel on {}",
                    settings.msaa,
                    a.name,
                    super::gbuffer::format_name(a.format),
                    gpu::sample_count_list(counts),
                    device.info.name
                ));
            }
        }
        if settings.renderer == RendererKind::Deferred && !device.caps.sample_rate_shading {
            return unsupported(format!(
                "--msaa {} lights complex pixels per sample; {} lacks sampleRateShading",
                settings.msaa, device.info.name
            ));
        }
    }
    if settings.auto_exposure && !device.caps.fragment_stores {
        return unsupported(format!(
            "auto exposure meters in the fragment shader; {} lacks fragmentStoresAndAtomics",
            device.info.name
        ));
    }
    if settings.renderer == RendererKind::Deferred {
        let targets = plan.settings.gbuffer_targets.len() as u32;
        let caps = &device.caps;
        if targets + 1 > caps.max_color_attachments.min(caps.max_input_attachments) {
            return unsupported(format!(
                "G-buffer preset {} needs {} colour and {} input attachments; {} allows {} and {}",
                settings.gbuffer.name(),
                targets,
                targets + 1,
                device.info.name,
                caps.max_color_attachments,
                caps.max_input_attachments
            ));
        }
        for sp in plan.subpasses.iter().filter(|sp| sp.inputs.len() as u32 > caps.max_input_attachments) {
            return unsupported(format!(
                "the {} subpass reads {} input attachments with --msaa-shading list (the resolved G-buffer and \
                 depth, then the multisampled normals and depth); {} allows {}: choose --msaa-shading all or \
                 edges, or a preset with fewer targets",
                sp.name,
                sp.inputs.len(),
                device.info.name,
                caps.max_input_attachments
            ));
        }
        for t in &plan.settings.gbuffer_targets {
            if !device.format_features(t.format).contains(vk::FormatFeatureFlags::COLOR_ATTACHMENT) {
                return unsupported(format!(
                    "G-buffer target {} format {} is not a colour attachment format on {}",
                    t.name,
                    super::gbuffer::format_name(t.format),
                    device.info.name
                ));
            }
        }
    }
    Ok(())
}
