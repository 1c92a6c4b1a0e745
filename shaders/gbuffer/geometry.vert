#version 460
// The G-buffer pass's vertex shader, per preset: presets that rebuild the position from
// depth (GBUFFER_POSITION_FROM_DEPTH) get no position output.
#include "gbuffer.glsl"
#ifdef GBUFFER_POSITION_FROM_DEPTH
#define VERTEX_NO_POSITION
#endif
#include "vertex.glsl"

void main() {
    scene_vertex();
}
