#version 460
// Alpha-tested shadow casters: their cut-outs cast no shadow (same test as the G-buffer pass).
#include "material.glsl"

layout(location = 3) in vec2 v_uv;

void main() {
    if (texture(alpha_map, v_uv).a < 0.5) {
        discard;
    }
}
