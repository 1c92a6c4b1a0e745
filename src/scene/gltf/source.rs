//! Where a glTF file's bytes come from: the GLB binary chunk, `data:` URIs, and files beside
//! the model. Remote URIs and paths that leave the model's folder are refused; every buffer
//! is checked against its declared `byteLength` before anything reads it.

use super::Fail;
use base64::Engine;
use std::path::{Path, PathBuf};

/// The bytes of a `data:` URI, or `None` when `uri` is not one. Only base64 payloads are
/// accepted (the form glTF exporters write).
pub(super) fn data_uri(uri: &str) -> Option<Result<Vec<u8>, String>> {
    let rest = uri.strip_prefix("data:")?;
    let Some((header, payload)) = rest.split_once(',') else {
        return Some(Err("data: URI without a ',' before its payload".into()));
    };
    if !header.ends_with(";base64") {
        return Some(Err(format!("data: URI \"data:{header},...\" is not base64-encoded")));
    }
    Some(
        base64::engine::general_purpose::STANDARD
            .decode(payload.trim())
            .map_err(|e| format!("data: URI: bad base64: {e}")),
    )
}

/// `%XX` escapes of a relative URI decoded (glTF URIs are RFC 3986 references).
fn percent_decode(uri: &str) -> Result<String, String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3).and_then(|h| std::str::from_utf8(h).ok());
            let byte = hex.and_then(|h| u8::from_str_radix(h, 16).ok());
            out.push(byte.ok_or_else(|| format!("URI \"{uri}\" has a malformed %-escape"))?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("URI \"{uri}\" is not UTF-8 once decoded"))
}

/// The file a relative URI names inside `dir`. Errors for remote URIs (`scheme:` or `//`),
/// absolute paths, and paths that climb out of `dir` (`..`).
pub(super) fn local_path(dir: &Path, uri: &str) -> Result<PathBuf, String> {
    let scheme = uri.split_once(':').map(|(s, _)| s).filter(|s| {
        s.len() > 1
            && s.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            && s.chars().all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
    });
    if let Some(scheme) = scheme {
        return Err(format!(
            "URI \"{uri}\" is remote ({scheme}:): only files beside the model and data: URIs are read"
        ));
    }
    if uri.starts_with("//") {
        return Err(format!("URI \"{uri}\" is remote: only files beside the model and data: URIs are read"));
    }
    let decoded = percent_decode(uri.split(['?', '#']).next().unwrap_or(""))?;
    let rel = Path::new(&decoded);
    if rel.is_absolute() || decoded.starts_with('/') || decoded.starts_with('\\') {
        return Err(format!("URI \"{uri}\" is an absolute path: glTF files may only name files beside them"));
    }
    let mut depth = 0i32;
    for part in decoded.split(['/', '\\']) {
        match part {
            "" | "." => {}
            ".." => depth -= 1,
            _ => depth += 1,
        }
        if depth < 0 {
            return Err(format!("URI \"{uri}\" leaves the model's folder"));
        }
    }
    Ok(dir.join(rel))
}

/// The data of every buffer, each at least its declared `byteLength`.
pub(super) fn buffers(doc: &::gltf::Document, blob: Option<Vec<u8>>, dir: &Path) -> Result<Vec<Vec<u8>>, Fail> {
    let mut blob = blob;
    let mut out = Vec::new();
    for b in doc.buffers() {
        let path = format!("buffers[{}]", b.index());
        let data = match b.source() {
            ::gltf::buffer::Source::Bin => blob
                .take()
                .ok_or_else(|| Fail::at(&path, "refers to the GLB binary chunk, which the file does not have"))?,
            ::gltf::buffer::Source::Uri(uri) => read_uri(dir, uri).map_err(|m| Fail::at(format!("{path}.uri"), m))?,
        };
        if data.len() < b.length() {
            return Err(Fail::at(
                &path,
                format!(
                    "holds {} bytes, but its byteLength is {}: the buffer is short or truncated",
                    data.len(),
                    b.length()
                ),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// The bytes a URI names: a `data:` payload or a file beside the model.
pub(super) fn read_uri(dir: &Path, uri: &str) -> Result<Vec<u8>, String> {
    if let Some(data) = data_uri(uri) {
        return data;
    }
    let file = local_path(dir, uri)?;
    std::fs::read(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uris_resolve_inside_the_folder_only() {
        let dir = Path::new("models/box");
        assert_eq!(local_path(dir, "Box0.bin").unwrap(), dir.join("Box0.bin"));
        assert_eq!(local_path(dir, "tex/a%20b.png").unwrap(), dir.join("tex/a b.png"));
        assert_eq!(local_path(dir, "tex/../Box0.bin").unwrap(), dir.join("tex/../Box0.bin"));
        for bad in [
            "../secret.bin",
            "tex/../../x.bin",
            "/etc/passwd",
            "https://example.org/a.bin",
            "//host/a.bin",
            "file:///a",
        ] {
            assert!(local_path(dir, bad).is_err(), "{bad}");
        }
        assert!(local_path(dir, "a%zz.bin").unwrap_err().contains("%-escape"));
    }

    #[test]
    fn data_uris_decode_base64_only() {
        assert_eq!(data_uri("data:application/octet-stream;base64,AAEC").unwrap().unwrap(), vec![0, 1, 2]);
        assert!(data_uri("data:text/plain,hello").unwrap().unwrap_err().contains("not base64"));
        assert!(data_uri("data:application/octet-stream;base64,@@@").unwrap().is_err());
        assert!(data_uri("Box0.bin").is_none());
    }
}
