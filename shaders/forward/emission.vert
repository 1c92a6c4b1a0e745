#version 460
// The emission draw's vertex shader (passes/translucent.rs): the scene vertex's position,
// computed as the G-buffer pass computes it, and its texture coordinates only.
#define VERTEX_UV_ONLY
#include "vertex.glsl"

void main() {
    scene_vertex();
}
