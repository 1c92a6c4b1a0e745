#version 460
// One bloom upsample: this level's downsample plus the tent-filtered level below (which
// already holds every deeper level). The top level then carries one copy of the bright
// energy per level.
#include "frame.glsl"
#include "bloom.glsl"
layout(set = 1, binding = 0) uniform sampler2D here;
layout(set = 1, binding = 1) uniform sampler2D below;
layout(push_constant) uniform Up {
    vec2 below_texel; // 1 / size of the level below
    vec2 texel;       // 1 / size of this level
    vec2 below_region; // the texels of the level below this frame's scene filled
} up;
layout(location = 0) out vec4 out_color;

void main() {
    vec2 uv = gl_FragCoord.xy * up.texel;
    vec3 c = texelFetch(here, ivec2(gl_FragCoord.xy), 0).rgb + bloom_up(below, uv, up.below_texel, (up.below_region - LAST_TEXEL_INSET) * up.below_texel);
    out_color = vec4(c, 1.0);
}
