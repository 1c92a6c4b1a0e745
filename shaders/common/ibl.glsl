// Image-based lighting, split sum (Karis 2013, "Real Shading in Unreal Engine 4"): the
// ambient light of a surface from the environment (render::environment), applied once per
// pixel by the lighting subpass's base draw and by forward shading. Needs frame.glsl,
// config.glsl and brdf.glsl.
//   - diffuse: irradiance from nine spherical-harmonic coefficients (Ramamoorthi & Hanrahan
//     2001), already convolved with the clamped cosine and divided by pi (frame.env_sh);
//   - specular: a cube prefiltered with GGX for one roughness per mip (binding 8) times the
//     split-sum scale and bias of F0 and F90 from the BRDF table (binding 7);
//   - multiple scattering (Fdez-Aguera 2019): the energy single scattering loses is added
//     back, so a white furnace returns what it receives, whatever the roughness.
// Without an environment (`--environment none`, CFG_IBL false) both are the flat ambient
// radiance (frame.ambient), with the same BRDF table: no cube and no SH in the shader.
#ifndef IBL_GLSL
#define IBL_GLSL

// Split-sum BRDF table: (scale, bias) of F0 and F90, by (n.v, perceptual roughness).
layout(set = 0, binding = 7) uniform sampler2D brdf_lut;
// The environment prefiltered for roughness mip / (mips - 1) (a 1x1 stand-in without one).
layout(set = 0, binding = 8) uniform samplerCube env_specular;

// World-space direction of view-space direction `d` (the view matrix is a rotation and a
// translation: its inverse rotation is the transpose).
vec3 view_to_world(vec3 d) {
    return transpose(mat3(frame.view)) * d;
}

// Irradiance / pi arriving at a surface with world-space unit normal `n`.
vec3 env_irradiance(vec3 n) {
    vec4 c[9] = frame.env_sh;
    return max(c[0].rgb
        + c[1].rgb * n.y + c[2].rgb * n.z + c[3].rgb * n.x
        + c[4].rgb * (n.x * n.y) + c[5].rgb * (n.y * n.z) + c[6].rgb * (3.0 * n.z * n.z - 1.0)
        + c[7].rgb * (n.x * n.z) + c[8].rgb * (n.x * n.x - n.y * n.y), vec3(0.0));
}

// Radiance of the environment along world-space unit `r`, prefiltered for `roughness`.
vec3 env_radiance(vec3 r, float roughness) {
    return textureLod(env_specular, r, roughness * frame.env_params.x).rgb;
}

// The ambient light leaving `s` towards the camera, times the material's occlusion (SSAO is
// applied by the caller).
vec3 ambient_light(Surface s) {
    vec3 v = normalize(-s.position);
    float ndv = clamp(dot(s.normal, v), 1e-4, 1.0);
    vec2 ab = textureLod(brdf_lut, vec2(ndv, s.roughness), 0.0).rg;
    vec3 f0 = surface_f0(s);
    vec3 fss_ess = f0 * ab.x + surface_f90(s) * ab.y;
    float ems = 1.0 - (ab.x + ab.y);
    vec3 f_avg = f0 + (1.0 - f0) / 21.0;
    vec3 fms_ems = ems * fss_ess * f_avg / (1.0 - ems * f_avg);
    vec3 kd = surface_diffuse(s) * (1.0 - fss_ess - fms_ems);
    vec3 irradiance = frame.ambient.rgb;
    vec3 radiance = frame.ambient.rgb;
    if (CFG_IBL) {
        vec3 n = view_to_world(s.normal);
        irradiance = env_irradiance(n) * frame.env_params.y;
        radiance = env_radiance(view_to_world(reflect(-v, s.normal)), s.roughness) * frame.env_params.y;
    }
    return ((fss_ess + fms_ems) * radiance + kd * irradiance) * s.occlusion;
}
#endif
