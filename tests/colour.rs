//! Colour conversion and the CPU mip chain against fixed points computed by hand from the
//! IEC 61966-2-1 sRGB definition, not against the module's own inverse (any inverse pair,
//! the identity or a 2.2 gamma, round-trips bytes exactly). Pure CPU: no Vulkan.

mod common;
use common::oracle;
use vkdefer::render::{linear_to_srgb, srgb_to_linear};
use vkdefer::scene::texture::mip_chain;
use vkdefer::scene::TextureData;

#[test]
fn srgb_conversion_has_the_standards_fixed_points() {
    // (sRGB, linear) pairs from the piecewise definition: the linear segment below 0.04045,
    // ((v + 0.055) / 1.055)^2.4 above; 0.5 -> 0.2140 is the usual check value.
    let pairs = [
        (0.0, 0.0),
        (0.02, 0.02 / 12.92),
        (0.04045, 0.0031308),
        (128.0 / 255.0, 0.2158605),
        (0.5, 0.2140411),
        (0.4613561, 0.18),
        (188.0 / 255.0, 0.5028865),
        (0.735357, 0.5),
        (1.0, 1.0),
    ];
    for (s, l) in pairs {
        assert!((srgb_to_linear(s) - l).abs() < 2e-6, "srgb_to_linear({s}) = {}, want {l}", srgb_to_linear(s));
        assert!((linear_to_srgb(l) - s).abs() < 2e-6, "linear_to_srgb({l}) = {}, want {s}", linear_to_srgb(l));
    }
    // Every byte against the definition written out independently.
    for i in 0..=255u8 {
        let v = i as f32 / 255.0;
        assert!((srgb_to_linear(v) - oracle::srgb_decode(v)).abs() < 1e-6, "byte {i}");
        let l = oracle::srgb_decode(v);
        assert!((linear_to_srgb(l) - oracle::srgb_encode(l)).abs() < 1e-6, "byte {i} encoded");
    }
    // Outside [0, 1] the encoding clamps.
    assert_eq!(linear_to_srgb(-0.5), 0.0);
    assert!((linear_to_srgb(3.0) - 1.0).abs() < 1e-6);
}

fn texture(w: u32, h: u32, texels: &[[u8; 4]], srgb: bool) -> TextureData {
    TextureData { name: "t".into(), width: w, height: h, rgba: texels.concat(), srgb }
}

#[test]
fn cpu_mip_levels_average_in_linear_light() {
    let (a, b) = ([230, 40, 20, 0], [20, 90, 200, 255]);
    // 2x2 of two colours, each twice: the 1x1 level is their mean.
    // sRGB: decoded, averaged, encoded: (0.7913, 0.0212, 0.0070) and (0.0070, 0.1022, 0.5776)
    // average to (0.3991, 0.0617, 0.2923), i.e. bytes (169, 70, 147); alpha 0 and 255 average
    // linearly to 127.5 -> 128.
    let srgb = mip_chain(&texture(2, 2, &[a, b, b, a], true));
    assert_eq!(srgb.len(), 2);
    assert_eq!(srgb[1].rgba, [169, 70, 147, 128]);
    // Linear textures average the bytes: (125, 65, 110, 127.5 -> 128).
    let linear = mip_chain(&texture(2, 2, &[a, b, b, a], false));
    assert_eq!(linear[1].rgba, [125, 65, 110, 128]);
    // Black and white: linear mean 0.5 is sRGB 0.7354 (byte 188), not the byte mean 128.
    let bw = mip_chain(&texture(2, 1, &[[0, 0, 0, 255], [255, 255, 255, 255]], true));
    assert_eq!(bw[1].rgba, [188, 188, 188, 255]);
    // 64 and 192: linear 0.0513 and 0.5225, mean 0.2892 -> byte 146.
    let mid = mip_chain(&texture(2, 1, &[[64, 64, 64, 255], [192, 192, 192, 255]], true));
    assert_eq!(mid[1].rgba, [146, 146, 146, 255]);
}
