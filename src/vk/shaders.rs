//! SPIR-V compiled by build.rs from `shaders/`, embedded in the binary.
//!
//! Keys are paths below `shaders/`; shaders compiled per G-buffer preset carry a
//! `#preset` suffix, e.g. `gbuffer/geometry.frag#compact`.

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));

/// The SPIR-V bytes of one shader.
pub fn get(key: &str) -> super::Result<&'static [u8]> {
    SHADERS.iter().find(|(k, _)| *k == key).map(|(_, b)| *b).ok_or_else(|| {
        super::Error::Shader(key.into(), "not compiled by build.rs (no such file under shaders/)".into())
    })
}

/// Every embedded shader key.
pub fn keys() -> impl Iterator<Item = &'static str> {
    SHADERS.iter().map(|(k, _)| *k)
}
