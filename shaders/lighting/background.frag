#version 460
// `--msaa-shading list`, the COMPOSE subpass: the background over every sample of a complex
// pixel before its geometry samples are shaded (its sky samples keep it).
layout(push_constant) uniform Compose {
    uint view;
    uint flags;
    uint pad0, pad1;
    vec4 background;
} pc;
layout(location = 0) out vec4 out_accum;

void main() {
    out_accum = vec4(pc.background.rgb, 1.0);
}
