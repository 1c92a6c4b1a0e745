#version 460
// A light bulb emits the light's radiance (colour x intensity): bright enough to bloom.
#include "frame.glsl"
#include "lights.glsl"
layout(location = 0) flat in uint v_light;
layout(location = 0) out vec4 out_accum;

void main() {
    out_accum = vec4(light_at(v_light).radiance_type.rgb, 1.0);
}
