//! Errors of the scene loaders. Every variant names the file it is about, so a message
//! printed on its own tells the user where to look.

use std::path::PathBuf;

/// Why an OBJ model, a texture or a scene file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The OBJ (or an MTL it names) is malformed, or holds no triangles.
    #[error("{}{}: {message}", path.display(), line_suffix(*line))]
    Obj { path: PathBuf, line: Option<usize>, message: String },

    /// A texture a material refers to is missing or cannot be decoded (strict mode only;
    /// otherwise this is a warning and the map is left out).
    #[error("{}: texture of material \"{material}\" (named in {}): {message}", path.display(), referenced_by.display())]
    Texture { path: PathBuf, material: String, referenced_by: PathBuf, message: String },

    /// A glTF file is malformed, refers to something that cannot be read, or holds no
    /// triangles. `json_path` names the object (`meshes[0].primitives[1].attributes.POSITION`),
    /// empty when the problem is the file as a whole.
    #[error("{}: {}{message}", path.display(), json_prefix(json_path))]
    Gltf { path: PathBuf, json_path: String, message: String },

    /// A TOML scene file is malformed or refers to something that cannot be loaded.
    /// `line` and `column` are 1-based; the column counts characters.
    #[error("{}:{line}:{column}: {message}", path.display())]
    SceneFile { path: PathBuf, line: usize, column: usize, message: String },

    /// A file could not be read at all. The I/O error is part of the message, not a
    /// separate source, so an error chain (`{:#}`) does not print it twice.
    #[error("{}: {error}", path.display())]
    Io { path: PathBuf, error: std::io::Error },
}

fn json_prefix(json_path: &str) -> String {
    if json_path.is_empty() {
        String::new()
    } else {
        format!("{json_path}: ")
    }
}

fn line_suffix(line: Option<usize>) -> String {
    line.map(|l| format!(":{l}")).unwrap_or_default()
}

impl SceneError {
    /// The file the error is about.
    pub fn path(&self) -> &std::path::Path {
        match self {
            SceneError::Obj { path, .. }
            | SceneError::Texture { path, .. }
            | SceneError::Gltf { path, .. }
            | SceneError::SceneFile { path, .. }
            | SceneError::Io { path, .. } => path,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_file_and_position() {
        let e = SceneError::SceneFile {
            path: "scene.toml".into(),
            line: 12,
            column: 5,
            message: "unknown light type \"laser\"".into(),
        };
        assert_eq!(e.to_string(), "scene.toml:12:5: unknown light type \"laser\"");
        let e = SceneError::Obj { path: "a/b.obj".into(), line: Some(3), message: "face parse error".into() };
        assert_eq!(e.to_string(), "a/b.obj:3: face parse error");
        let e = SceneError::Obj { path: "a/b.obj".into(), line: None, message: "no triangles".into() };
        assert_eq!(e.to_string(), "a/b.obj: no triangles");
        assert_eq!(e.path(), std::path::Path::new("a/b.obj"));
        let e = SceneError::Texture {
            path: "t.png".into(),
            material: "wood".into(),
            referenced_by: "m.mtl".into(),
            message: "not found".into(),
        };
        assert_eq!(e.to_string(), "t.png: texture of material \"wood\" (named in m.mtl): not found");
    }
}
