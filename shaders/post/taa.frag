#version 460
// TAA resolve (after the tonemap, so the history lives in the bounded display range where a
// bright sample cannot outweigh its neighbours; Karis 2014, Salvi 2016, Pedersen 2016):
// 1. the neighbourhood of the current (jittered) frame (the pixel and its 4 edge neighbours):
//    YCoCg mean and variance, and the nearest depth (reverse-Z: the largest);
// 2. reproject: the previous UV is this one minus the motion of the nearest-depth neighbour
//    (so edges of moving objects take the object's motion);
// 3. fetch the history there with a 5-tap Catmull-Rom filter (sharper than bilinear; one
//    texel where the pixel did not move);
// 4. clip it towards the neighbourhood mean into the variance box (ghosting bound);
// 5. drop it where it is disoccluded: its stored depth is outside this neighbourhood's depth
//    range, or it lies off the screen;
// 6. blend as a running weighted mean: the history counts by the samples it holds (up to
//    MAX_WEIGHT), this frame by its own (one natively; upsampling, the Gaussian weights of
//    the neighbourhood's samples around this output pixel), luminance-weighted.
// The history (colour, weight) and its depth are written beside the output and copied to
// the images this pass samples after the frame (`render::passes::taa`).
#include "frame.glsl"
// False when nothing moved since the last frame (`render::passes::taa`): no motion is read
// and the history is fetched at this pixel (the constant id after config.glsl's).
layout(constant_id = 9) const bool TAA_MOVING = true;
layout(set = 1, binding = 0) uniform sampler2D ldr;
layout(set = 1, binding = 1) uniform sampler2D depth_tex;
layout(set = 1, binding = 2) uniform sampler2D motion_tex;
layout(set = 1, binding = 3) uniform sampler2D history;

layout(push_constant) uniform Taa {
    vec2 texel; // 1 / output size
    uint valid; // 0: no history (first frame, cut, resize, settings change)
    uint view;  // 1: show the motion instead (debug view `motion`)
} taa;
layout(location = 0) out vec4 out_color;
// rgb: colour; a: the history's weight and depth (pack_history).
layout(location = 1) out vec4 history_out;

// History weight (in whole current samples) at most: a still image converges over 16.
const float MAX_WEIGHT = 16.0;
// The alpha of the history is floor(weight * WEIGHT_STEPS) + 0.99 * depth code (below 1):
// the weight to 1/64 of a sample, the depth as log2 over 24 octaves in the fraction (0.2%
// relative, as good near as far). Mirrors `render::plan::HISTORY_*`.
const float WEIGHT_STEPS = 64.0;
const float HISTORY_DEPTH_SCALE = 0.99;
const float DEPTH_OCTAVES = 24.0;
// Half-width of the variance box in standard deviations.
const float GAMMA = 1.25;
const float UPSAMPLE_GAMMA = 2.5;
// Relative depth tolerance of the disocclusion test (camera motion changes depth a little).
const float DEPTH_TOLERANCE = 0.1;
// Strength of the luminance weights.
const float LUMA_WEIGHT = 0.25;
// Upsampling: a sample counts towards an output pixel by its distance d from the pixel's
// centre, in output pixels: (1 - d^2 / r^2)^2 within r^2 = 0.72, the compact kernel with a
// Gaussian's sigma of 0.3 px (its variance per axis is r^2 / 8) and no exp (the Gaussian
// itself gave the same PSNR and cost 0.9 ms more at 1280x720; sigma 0.4: 1.6 dB less at
// scale 0.5; a box of the pixel: 0.5 dB more at 0.5, 1 dB less at 0.25).
const float UPSAMPLE_R2_INV = 1.0 / 0.72;

float encode_depth(float depth) {
    return clamp(1.0 + log2(max(depth, 1e-30)) / DEPTH_OCTAVES, 0.0, 1.0);
}

float decode_depth(float code) {
    return code <= 0.0 ? 0.0 : exp2((code - 1.0) * DEPTH_OCTAVES);
}

float pack_history(float weight, float depth) {
    return floor(weight * WEIGHT_STEPS + 0.5) + HISTORY_DEPTH_SCALE * encode_depth(depth);
}

vec3 to_ycocg(vec3 c) {
    return vec3(0.25 * c.r + 0.5 * c.g + 0.25 * c.b, 0.5 * c.r - 0.5 * c.b, -0.25 * c.r + 0.5 * c.g - 0.25 * c.b);
}

vec3 from_ycocg(vec3 c) {
    return vec3(c.x + c.y - c.z, c.x + c.z, c.x - c.y - c.z);
}

// Catmull-Rom through bilinear taps: the 4x4 footprint's middle 2x2 as one tap, the centre
// cross's outer rows and columns as one tap each; the four corners (the smallest weights)
// are left out and the rest renormalised.
vec3 catmull_rom(vec2 uv, vec2 size) {
    vec2 pos = uv * size;
    vec2 c = floor(pos - 0.5) + 0.5;
    vec2 f = pos - c;
    vec2 w0 = f * (-0.5 + f * (1.0 - 0.5 * f));
    vec2 w1 = 1.0 + f * f * (-2.5 + 1.5 * f);
    vec2 w2 = f * (0.5 + f * (2.0 - 1.5 * f));
    vec2 w3 = f * f * (-0.5 + 0.5 * f);
    vec2 w12 = w1 + w2;
    vec2 t0 = (c - 1.0) * taa.texel;
    vec2 t3 = (c + 2.0) * taa.texel;
    vec2 t12 = (c + w2 / w12) * taa.texel;
    vec3 sum = texture(history, vec2(t12.x, t0.y)).rgb * (w12.x * w0.y)
             + texture(history, vec2(t0.x, t12.y)).rgb * (w0.x * w12.y)
             + texture(history, t12).rgb * (w12.x * w12.y)
             + texture(history, vec2(t3.x, t12.y)).rgb * (w3.x * w12.y)
             + texture(history, vec2(t12.x, t3.y)).rgb * (w12.x * w3.y);
    float weight = w12.x * w0.y + w0.x * w12.y + w12.x * w12.y + w3.x * w12.y + w12.x * w3.y;
    return max(sum / weight, vec3(0.0));
}

// `h` moved towards the box centre until it lies inside the box.
vec3 clip_to_box(vec3 h, vec3 lo, vec3 hi) {
    vec3 centre = 0.5 * (lo + hi);
    vec3 extent = 0.5 * (hi - lo) + 1e-5;
    vec3 v = h - centre;
    vec3 a = abs(v / extent);
    float m = max(a.x, max(a.y, a.z));
    return m > 1.0 ? centre + v / m : h;
}

// The motion of the sky at `uv` (every neighbour at the far plane, where the motion target
// holds 0): the direction through the pixel moves with the camera's rotation alone, so it is
// projected at infinity (w = 0) by this frame's and the last frame's unjittered
// view-projections. A direction behind the last camera was off its screen: no history.
vec2 sky_motion(vec2 uv) {
    vec4 p = frame.inv_proj * vec4(uv * 2.0 - 1.0, 1.0, 1.0);
    // The view is rigid: its inverse rotation is its transpose.
    vec3 dir = transpose(mat3(frame.view)) * (p.xyz / p.w);
    vec4 now = frame.view_proj * vec4(dir, 0.0);
    vec4 before = frame.prev_view_proj * vec4(dir, 0.0);
    if (before.w <= 1e-6 || now.w <= 1e-6) {
        return vec2(2.0);
    }
    return (now.xy / now.w - before.xy / before.w) * 0.5;
}

// The neighbourhood: the pixel and its four edge neighbours (the plus pattern; the corners
// add little to the box and cost four more taps of each image on a CPU device).
const ivec2 PLUS[5] = ivec2[5](ivec2(0, 0), ivec2(-1, 0), ivec2(1, 0), ivec2(0, -1), ivec2(0, 1));

void main() {
    // With a render scale below 1 the scene filled the top-left `render` texels of the
    // images; this pixel lies in scene texel p.
    vec2 size = 1.0 / taa.texel;
    vec2 render = frame.viewport.xy;
    bool upsampling = render.x < size.x;
    vec2 uv = gl_FragCoord.xy * taa.texel;
    ivec2 last = ivec2(render) - 1;
    ivec2 p = clamp(ivec2(uv * render), ivec2(0), last);
    ivec2 out_last = ivec2(size) - 1;
    // Where this frame's samples lie: a scene texel's centre minus the jitter (the projection
    // moved the image by it), in scene texels.
    vec2 jitter_px = frame.jitter.xy * render * 0.5;
    vec3 m1 = vec3(0.0);
    vec3 m2 = vec3(0.0);
    vec3 current = vec3(0.0);
    vec3 gathered = vec3(0.0);
    float gathered_w = 0.0;
    float depth = 0.0;
    float nearest = -1.0;
    ivec2 nearest_at = p;
    float lo_depth = 1e30;
    float hi_depth = 0.0;
    for (int i = 0; i < 5; i++) {
        ivec2 q = clamp(p + PLUS[i], ivec2(0), last);
        vec3 rgb = texelFetch(ldr, q, 0).rgb;
        vec3 c = to_ycocg(rgb);
        m1 += c;
        m2 += c * c;
        float d = texelFetch(depth_tex, q, 0).r;
        if (i == 0) {
            current = rgb;
            depth = d;
        }
        if (d > nearest) {
            nearest = d;
            nearest_at = q;
        }
        lo_depth = min(lo_depth, d);
        hi_depth = max(hi_depth, d);
        // Upsampling: each sample weighted by its distance from this pixel's centre.
        vec2 off = ((vec2(q) + 0.5 - jitter_px) / render - uv) * size;
        float t = max(1.0 - dot(off, off) * UPSAMPLE_R2_INV, 0.0);
        // (never 0: a pixel no sample reaches still has this frame's estimate)
        float w = t * t + 1e-6;
        gathered += c * w;
        gathered_w += w;
    }
    vec2 motion = TAA_MOVING ? texelFetch(motion_tex, nearest_at, 0).xy : vec2(0.0);
    if (TAA_MOVING && nearest <= 0.0) {
        motion = sky_motion(uv);
    }
    if (taa.view == 1u) {
        out_color = vec4(clamp(0.5 + motion * 10.0, 0.0, 1.0), 0.5, 1.0);
        history_out = vec4(current, pack_history(1.0, depth));
        return;
    }
    // This frame's estimate of the pixel and how many samples' worth it is: natively the
    // pixel's own sample (it always lies inside the pixel), one sample; upsampling, the
    // weighted mean of the neighbourhood's samples, worth their summed weight.
    vec3 cur = upsampling ? gathered / max(gathered_w, 1e-30) : to_ycocg(current);
    float cur_w = upsampling ? gathered_w : 1.0;
    vec2 prev_uv = uv - motion;
    float weight = cur_w;
    vec3 result = cur;
    bool on_screen = all(greaterThanEqual(prev_uv, vec2(0.0))) && all(lessThanEqual(prev_uv, vec2(1.0)));
    if (taa.valid != 0u && on_screen) {
        ivec2 prev_p = clamp(ivec2(prev_uv * size), ivec2(0), out_last);
        vec4 h = texelFetch(history, prev_p, 0);
        float h_steps = floor(h.a);
        float h_weight = h_steps / WEIGHT_STEPS;
        float h_depth = decode_depth((h.a - h_steps) / HISTORY_DEPTH_SCALE);
        bool disoccluded = h_depth < lo_depth * (1.0 - DEPTH_TOLERANCE) - 1e-7
                        || h_depth > hi_depth * (1.0 + DEPTH_TOLERANCE) + 1e-7;
        if (!disoccluded) {
            // A still pixel's history lies on a texel centre, where Catmull-Rom is the texel.
            bool still = !TAA_MOVING || all(lessThan(abs(motion * size), vec2(1e-3)));
            vec3 hist = to_ycocg(still ? h.rgb : catmull_rom(prev_uv, size));
            vec3 mean = m1 / 5.0;
            vec3 sigma = sqrt(max(m2 / 5.0 - mean * mean, vec3(0.0)));
            // Upsampling: the box of a few scene texels is coarser than the pixel; widen it.
            float gamma = upsampling ? UPSAMPLE_GAMMA : GAMMA;
            hist = clip_to_box(hist, mean - gamma * sigma, mean + gamma * sigma);
            // A running weighted mean: the history counts by the samples it holds (at most
            // MAX_WEIGHT), the current estimate by its own; with luminance weights (Karis),
            // mild: the tonemap before this pass already bounds what a bright sample can add,
            // and a strong weight darkens anti-aliased edges.
            float wc = cur_w / (1.0 + LUMA_WEIGHT * cur.x);
            float wh = h_weight / (1.0 + LUMA_WEIGHT * hist.x);
            result = (cur * wc + hist * wh) / max(wc + wh, 1e-30);
            weight = min(h_weight + cur_w, MAX_WEIGHT);
        }
    }
    vec3 rgb = max(from_ycocg(result), vec3(0.0));
    history_out = vec4(rgb, pack_history(weight, depth));
    out_color = vec4(rgb, 1.0);
}
