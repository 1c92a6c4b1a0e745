// TAA's motion vectors: the opaque draws' model matrices of the last frame, set 0 binding 9
// (4 texels per draw, in draw order; the geometry subpass numbers its draws by their first
// instance). Mirrors `render::frame::FrameBinding::PrevModels`.
#ifndef MOTION_GLSL
#define MOTION_GLSL
layout(set = 0, binding = 9) uniform usamplerBuffer prev_models;

mat4 prev_model(int draw_index) {
    int t = draw_index * 4;
    return mat4(uintBitsToFloat(texelFetch(prev_models, t)), uintBitsToFloat(texelFetch(prev_models, t + 1)),
                uintBitsToFloat(texelFetch(prev_models, t + 2)), uintBitsToFloat(texelFetch(prev_models, t + 3)));
}
#endif
