// The `+motion` (TAA) geometry shaders' specialization (`render::passes::geometry`), the
// constant id after config.glsl's: bit 0 computes and writes the motion (off for a frame
// where nothing moved: the motion target keeps its clear, and its write mask is 0); bit 1
// biases material textures' mips by frame.jitter.z, log2 of the render scale (on below
// scale 1, where TAA upsamples the finer detail; a bias operand costs lavapipe about a
// seventh of the subpass, so scale 1 goes without).
#ifndef GEOMETRY_VARIANT_GLSL
#define GEOMETRY_VARIANT_GLSL
layout(constant_id = 9) const uint GEOMETRY_VARIANT = 1u;
const bool WRITE_MOTION = (GEOMETRY_VARIANT & 1u) != 0u;
const bool MATERIAL_LOD_BIAS = (GEOMETRY_VARIANT & 2u) != 0u;
#endif
