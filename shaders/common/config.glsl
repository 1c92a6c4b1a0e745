// The frame's configuration (render::config::ShaderConfig), as specialization constants:
// every pipeline is built with the values of the frame it draws, so the driver compiles
// out what is off (a uniform flag would still cost on a SIMD rasterizer whose lanes run
// both sides of a branch under masks). The ids and defaults mirror `ShaderConfig::constants`.
#ifndef CONFIG_GLSL
#define CONFIG_GLSL
// Cascades of the sun's shadow map (0: the sun casts no shadow, or shadows are off).
layout(constant_id = 0) const int CFG_SUN_CASCADES = 0;
// Some spot light / point light may have a shadow map this frame (its tile index is per light).
layout(constant_id = 1) const bool CFG_SPOT_SHADOWS = false;
layout(constant_id = 2) const bool CFG_POINT_SHADOWS = false;
// SSAO on: the lighting reads the blurred AO term (off: 1).
layout(constant_id = 3) const bool CFG_SSAO = false;
// Samples per pixel of the multisampled attachments (1: no MSAA).
layout(constant_id = 4) const int CFG_MSAA_SAMPLES = 1;
// The frame may count (pipeline statistics, list reads): `Settings::counters`.
layout(constant_id = 5) const bool CFG_COUNTERS = false;
// The shadow atlas's compare sampler filters LINEAR (each tap a 2x2 bilinear comparison);
// NEAREST where the device cannot filter D32_SFLOAT (lavapipe): `ShadowAtlas::linear`.
layout(constant_id = 6) const bool CFG_SHADOW_LINEAR = false;
// An environment map lights the scene (ibl.glsl); false: the flat ambient radiance.
layout(constant_id = 7) const bool CFG_IBL = false;
// The scene may fill only the top-left part of its images (a render scale below 1 is
// possible: the plan has TAA or the upscale): filtered reads clamp to it (frame.glsl's
// scene_region); false compiles the clamps out.
layout(constant_id = 8) const bool CFG_SCALED = false;
#endif
