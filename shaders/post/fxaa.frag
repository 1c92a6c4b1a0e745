#version 460
// FXAA on the tonemapped LDR image (the scene pass stores it; this pass samples neighbours):
// find the local edge direction from the luma of the 4 diagonal neighbours, blend along it,
// and keep the wider blend only while it stays within the neighbourhood's luma range.
layout(set = 1, binding = 0) uniform sampler2D ldr;
layout(push_constant) uniform Post {
    vec2 texel; // 1 / size
} post;
layout(location = 0) out vec4 out_color;

const float EDGE_THRESHOLD = 1.0 / 8.0;
const float EDGE_THRESHOLD_MIN = 1.0 / 24.0;
const float REDUCE_MUL = 1.0 / 8.0;
const float REDUCE_MIN = 1.0 / 128.0;
const float SPAN_MAX = 8.0;

// Perceptual luma of a linear colour (sqrt approximates the display encoding).
float luma(vec3 c) {
    return dot(sqrt(max(c, vec3(0.0))), vec3(0.299, 0.587, 0.114));
}

vec3 at(vec2 uv) {
    return texture(ldr, uv).rgb;
}

void main() {
    vec2 uv = gl_FragCoord.xy * post.texel;
    vec3 m = at(uv);
    float lm = luma(m);
    float nw = luma(at(uv + vec2(-1.0, -1.0) * post.texel));
    float ne = luma(at(uv + vec2(1.0, -1.0) * post.texel));
    float sw = luma(at(uv + vec2(-1.0, 1.0) * post.texel));
    float se = luma(at(uv + vec2(1.0, 1.0) * post.texel));
    float lo = min(lm, min(min(nw, ne), min(sw, se)));
    float hi = max(lm, max(max(nw, ne), max(sw, se)));
    if (hi - lo < max(EDGE_THRESHOLD_MIN, hi * EDGE_THRESHOLD)) {
        out_color = vec4(m, 1.0); // no edge: unchanged
        return;
    }
    vec2 dir = vec2(-((nw + ne) - (sw + se)), (nw + sw) - (ne + se));
    float reduce = max((nw + ne + sw + se) * 0.25 * REDUCE_MUL, REDUCE_MIN);
    float scale = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
    dir = clamp(dir * scale, vec2(-SPAN_MAX), vec2(SPAN_MAX)) * post.texel;
    vec3 a = 0.5 * (at(uv + dir * (1.0 / 3.0 - 0.5)) + at(uv + dir * (2.0 / 3.0 - 0.5)));
    vec3 b = a * 0.5 + 0.25 * (at(uv - dir * 0.5) + at(uv + dir * 0.5));
    float lb = luma(b);
    out_color = vec4((lb < lo || lb > hi) ? a : b, 1.0);
}
