//! The frame's shader configuration: what every pipeline is specialised by.
//!
//! One value, derived once from the plan, the settings and the shadow atlas layout when the
//! renderer is built, and handed to every pipeline as specialization constants
//! (`shaders/common/config.glsl` declares them with the same ids). A feature that is off is
//! a constant the driver folds: its code is not in the compiled shader at all, so the frame
//! costs what a build without the feature would. (On a SIMD rasterizer such as lavapipe a
//! uniform "off" flag is not free: lanes may run both sides of a branch under masks.)
//! A settings change that changes this value rebuilds the renderer's pipelines.

use super::plan::{Plan, Slot};
use super::shadows::AtlasLayout;
use super::Settings;

/// The `constant_id` of the per-pipeline light kind of `lighting/light.frag`, the first after
/// the frame's constants.
pub const LIGHT_KIND_ID: usize = 9;

/// What the shaders are specialised by (see the module note).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ShaderConfig {
    /// [`ShaderConfig::constants`], kept for the pipeline descriptions that borrow them.
    words: [u32; LIGHT_KIND_ID],
    /// Cascades of the sun's shadow map (0: no sun shadow).
    pub sun_cascades: u32,
    /// Some spot light may get a shadow map in a frame.
    pub spot_shadows: bool,
    /// Some point light may get a shadow map in a frame.
    pub point_shadows: bool,
    /// The lighting reads the blurred SSAO term.
    pub ssao: bool,
    /// Samples per pixel of the multisampled attachments (1: none).
    pub msaa_samples: u32,
    /// Frames may count fragments and light-list reads (`Settings::counters`).
    pub counters: bool,
    /// The shadow atlas's compare sampler filters LINEAR (each tap a 2x2 bilinear
    /// comparison); NEAREST where the device cannot filter its depth format (lavapipe).
    pub shadow_linear: bool,
    /// An environment map lights the scene (`CFG_IBL`).
    pub ibl: bool,
    /// The scene may fill only the top-left part of its images (the plan has a pass at the
    /// output size: TAA or the upscale, so a render scale below 1 is possible): filtered
    /// reads clamp to that part (`CFG_SCALED`); without, the clamps are compiled out.
    pub scaled: bool,
}

impl ShaderConfig {
    pub fn new(
        settings: &Settings,
        plan: &Plan,
        atlas: Option<&AtlasLayout>,
        shadow_linear: bool,
        ibl: bool,
    ) -> ShaderConfig {
        ShaderConfig {
            words: [0; LIGHT_KIND_ID],
            sun_cascades: atlas.map_or(0, |a| a.cascades),
            spot_shadows: atlas.is_some_and(|a| a.spots > 0),
            point_shadows: atlas.is_some_and(|a| a.points > 0),
            ssao: plan.find(Slot::Ao).is_some(),
            msaa_samples: settings.msaa.max(1),
            counters: settings.counters,
            shadow_linear: atlas.is_some() && shadow_linear,
            ibl,
            scaled: plan.passes.iter().any(|p| p.output_size),
        }
        .sealed()
    }

    /// With `words` filled from the fields.
    fn sealed(mut self) -> ShaderConfig {
        self.words = self.constants();
        self
    }

    /// The constants as pipelines take them.
    pub fn words(&self) -> &[u32] {
        &self.words
    }

    /// The frame's constants followed by `LIGHT_KIND` (`constant_id` [`LIGHT_KIND_ID`] of
    /// `lighting/light.frag`, 1 point, 2 spot, 3 directional): a light-shading pipeline that
    /// draws one kind of light only.
    pub fn with_light_kind(&self, kind: u32) -> [u32; LIGHT_KIND_ID + 1] {
        self.with_pass_word(kind)
    }

    /// The frame's constants followed by one of the pass's own at `constant_id`
    /// [`LIGHT_KIND_ID`] (the light kind of `lighting/light.frag`, `TAA_MOVING` of
    /// `post/taa.frag`).
    pub fn with_pass_word(&self, word: u32) -> [u32; LIGHT_KIND_ID + 1] {
        let mut words = [0; LIGHT_KIND_ID + 1];
        words[..LIGHT_KIND_ID].copy_from_slice(&self.words);
        words[LIGHT_KIND_ID] = word;
        words
    }

    /// The specialization constants, `constant_id` = index (`config.glsl`).
    pub fn constants(&self) -> [u32; LIGHT_KIND_ID] {
        [
            self.sun_cascades,
            self.spot_shadows as u32,
            self.point_shadows as u32,
            self.ssao as u32,
            self.msaa_samples,
            self.counters as u32,
            self.shadow_linear as u32,
            self.ibl as u32,
            self.scaled as u32,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::ShadowSettings;

    #[test]
    fn constants_follow_the_ids_of_config_glsl() {
        let text = include_str!("../../shaders/common/config.glsl");
        let c = ShaderConfig {
            words: [0; LIGHT_KIND_ID],
            sun_cascades: 3,
            spot_shadows: true,
            point_shadows: false,
            ssao: true,
            msaa_samples: 4,
            counters: false,
            shadow_linear: true,
            ibl: true,
            scaled: true,
        }
        .sealed();
        let words = c.constants();
        assert_eq!(c.words(), &words);
        for (id, name) in [
            "CFG_SUN_CASCADES",
            "CFG_SPOT_SHADOWS",
            "CFG_POINT_SHADOWS",
            "CFG_SSAO",
            "CFG_MSAA_SAMPLES",
            "CFG_COUNTERS",
            "CFG_SHADOW_LINEAR",
            "CFG_IBL",
            "CFG_SCALED",
        ]
        .iter()
        .enumerate()
        {
            let decl = format!("layout(constant_id = {id}) const");
            let line = text.lines().find(|l| l.contains(name)).unwrap_or_else(|| panic!("{name} not declared"));
            assert!(line.starts_with(&decl), "{name}: {line}");
        }
        assert_eq!(words, [3, 1, 0, 1, 4, 0, 1, 1, 1]);
        assert_eq!(text.matches("constant_id").count(), words.len(), "every constant has a word");
    }

    #[test]
    fn shadows_off_compiles_every_shadow_out() {
        let lights = crate::scene::builtin::default_scene().lights;
        let on = ShadowSettings { enabled: true, ..ShadowSettings::default() };
        let atlas = AtlasLayout::for_scene(&on, &lights);
        assert!(atlas.is_some_and(|a| a.cascades == 4 && a.spots > 0 && a.points > 0), "{atlas:?}");
        let off = AtlasLayout::for_scene(&ShadowSettings::default(), &lights);
        assert_eq!(off, None);
    }

    #[test]
    fn the_light_kind_follows_the_frame_s_constants() {
        let text = include_str!("../../shaders/lighting/light.frag");
        let decl = format!("layout(constant_id = {LIGHT_KIND_ID}) const int LIGHT_KIND");
        assert!(text.lines().any(|l| l.starts_with(&decl)), "light.frag declares {decl}");
        let c = ShaderConfig { sun_cascades: 2, msaa_samples: 4, ..ShaderConfig::default() }.sealed();
        assert_eq!(c.with_light_kind(2), [2, 0, 0, 0, 4, 0, 0, 0, 0, 2]);
    }
}
