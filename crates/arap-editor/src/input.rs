//! Files handed to the editor and what their names say: the one type every
//! file-reading module shares, so it depends on no other module.

use std::sync::Arc;

/// A file handed to the editor (dropped, picked or given on the command line).
#[derive(Clone, Debug)]
pub struct InputFile {
    /// The file name (a full path natively when known; only the name on the web).
    pub name: String,
    /// Its contents.
    pub bytes: Arc<[u8]>,
}

impl InputFile {
    /// A file from its name and contents.
    pub fn new(name: impl Into<String>, bytes: impl Into<Arc<[u8]>>) -> Self {
        Self { name: name.into(), bytes: bytes.into() }
    }

    /// The name without any directory, lower-cased, for matching.
    pub(crate) fn base_name(&self) -> String {
        base_name(&self.name).to_lowercase()
    }

    /// The lower-cased extension (`"obj"`, `"png"`...), or `""`.
    pub(crate) fn extension(&self) -> String {
        let base = self.base_name();
        match base.rsplit_once('.') {
            Some((_, ext)) => ext.to_string(),
            None => String::new(),
        }
    }

    /// Whether the file looks like an image the editor can decode.
    pub(crate) fn is_image(&self) -> bool {
        matches!(self.extension().as_str(), "png" | "jpg" | "jpeg" | "gif")
    }
}

/// The part of a path after its last `/` or `\`.
pub(crate) fn base_name(path: &str) -> &str {
    path.rsplit(['/', '\\']).next().unwrap_or(path)
}

/// A file name without its directory and its last extension (`"mesh"` when
/// nothing is left), to name what is saved from it.
pub(crate) fn file_stem(name: &str) -> String {
    let base = base_name(name);
    let stem = base.rsplit_once('.').map_or(base, |(stem, _)| stem);
    if stem.is_empty() { "mesh".into() } else { stem.to_string() }
}

/// The material libraries an OBJ names (`mtllib` lines), read without
/// parsing the rest (natively, to read them from next to the OBJ).
#[cfg(not(target_arch = "wasm32"))]
pub(crate) fn material_libs(obj: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(obj)
        .lines()
        .filter_map(|line| line.trim_start().strip_prefix("mtllib"))
        .filter(|rest| rest.starts_with(char::is_whitespace))
        .flat_map(|rest| rest.split_whitespace().map(str::to_string).collect::<Vec<_>>())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(not(target_arch = "wasm32"))]
    #[test]
    fn mtllib_lines() {
        let obj = b"# x\nmtllib a.mtl b.mtl\nv 0 0\nmtllibx no\n  mtllib c.mtl\n";
        assert_eq!(material_libs(obj), ["a.mtl", "b.mtl", "c.mtl"]);
    }

    #[test]
    fn names() {
        let file = InputFile::new("C:\\art\\Walk.PNG", Vec::new());
        assert_eq!((file.base_name().as_str(), file.extension().as_str()), ("walk.png", "png"));
        assert!(file.is_image());
        assert!(!InputFile::new("a/b/figure.obj", Vec::new()).is_image());
        assert_eq!(base_name("a/b/figure.obj"), "figure.obj");
        assert_eq!(file_stem("dir/figure.obj"), "figure");
        assert_eq!(file_stem(".obj"), "mesh");
        assert_eq!(file_stem("noext"), "noext");
    }
}
