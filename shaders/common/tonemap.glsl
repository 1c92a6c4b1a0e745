// Tonemapping operators. Mirrors `render::post::Tonemap` (and its CPU twin used by tests).
#ifndef TONEMAP_GLSL
#define TONEMAP_GLSL
#define TONEMAP_NONE 0u
#define TONEMAP_REINHARD 1u
#define TONEMAP_ACES 2u
// Not tonemaps: debug display of the accumulation.
#define DISPLAY_RAW 10u   // values as they are, no exposure, clamped
#define DISPLAY_HEAT 11u  // red channel = lights per pixel / 32, shown as a colour ramp
#define DISPLAY_BLOOM 12u // the bloom term alone (composite.frag)
vec3 tonemap(vec3 c, uint op) {
    c = max(c, vec3(0.0));
    if (op == DISPLAY_HEAT) {
        // black (no light) -> blue (1) -> red -> yellow -> white (32 lights)
        float h = clamp(c.r, 0.0, 1.0);
        vec3 ramp = clamp(vec3(h * 3.0, h * 3.0 - 1.0, h * 3.0 - 2.0), 0.0, 1.0);
        return h > 0.0 ? max(ramp, vec3(0.0, 0.0, 0.05 * (1.0 - h * 3.0))) : vec3(0.0);
    }
    if (op == TONEMAP_REINHARD) {
        return c / (1.0 + c);
    } else if (op == TONEMAP_ACES) {
        // Narkowicz 2015 fit of the ACES filmic curve.
        return clamp((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), 0.0, 1.0);
    }
    return clamp(c, 0.0, 1.0);
}
#endif
