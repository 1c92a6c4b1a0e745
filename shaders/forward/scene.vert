#version 460
// The forward passes' vertex shader (the forward reference, translucent surfaces).
#include "vertex.glsl"

void main() {
    scene_vertex();
}
