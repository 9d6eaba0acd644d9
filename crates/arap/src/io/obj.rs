//! Wavefront OBJ meshes, read with `tobj`.
//!
//! What is read: `v x y [z ...]` (z must be the same for every vertex, within
//! `1e-6` of the mesh size: a 3D mesh is refused), `vt u v`, and faces of any
//! size with 1-based or negative indices, fan-triangulated in file order.
//! Everything else (normals, groups, materials) is ignored, but `mtllib`
//! names are reported so that a caller can find the texture.
//!
//! Vertex and texture-coordinate order is the file's: vertex `i` of the
//! [`Mesh`] is the file's `i`-th `v` line, vertices used by no face included,
//! so that handle indices mean what they mean in any other tool.

use std::io::Cursor;

use glam::DVec2;

use crate::{Error, MAX_TRIANGLES, MAX_VERTICES, Mesh};

const FORMAT: &str = "OBJ";

/// Relative tolerance on z for a mesh to count as flat.
const FLAT_TOLERANCE: f64 = 1e-6;

/// A mesh read from an OBJ file, with what is needed to write it back.
#[derive(Debug, Clone)]
pub struct ObjMesh {
    /// The validated mesh: one vertex per `v` line, one triangle per face
    /// (or several for a polygon, fanned from its first corner), in file order.
    pub mesh: Mesh,
    /// The `vt` coordinates in file order (u right, v up).
    pub texcoords: Vec<DVec2>,
    /// For each triangle of `mesh`, its corners' indices into `texcoords`, when
    /// every face has them.
    pub texcoord_triangles: Option<Vec<[u32; 3]>>,
    /// File names given by `mtllib` lines.
    pub material_libs: Vec<String>,
    /// The faces as read (corner vertex and texcoord indices), for writing back.
    faces: Vec<Vec<(u32, Option<u32>)>>,
}

impl ObjMesh {
    /// Wraps a mesh (for example one made from an image) so that it can be
    /// written as OBJ, with per-vertex texture coordinates if given.
    ///
    /// # Errors
    /// [`Error::CountMismatch`] when `texcoords` is given but not one per vertex.
    pub fn from_mesh(mesh: Mesh, texcoords: Option<Vec<DVec2>>) -> Result<Self, Error> {
        if let Some(uv) = texcoords.as_ref().filter(|uv| uv.len() != mesh.vertex_count()) {
            return Err(Error::CountMismatch {
                what: "texture coordinates",
                got: uv.len(),
                per: "vertices",
                expected: mesh.vertex_count(),
            });
        }
        let with_uv = texcoords.is_some();
        let faces =
            mesh.triangles().iter().map(|tri| tri.iter().map(|&v| (v, with_uv.then_some(v))).collect()).collect();
        let texcoord_triangles = with_uv.then(|| mesh.triangles().to_vec());
        Ok(Self {
            mesh,
            texcoords: texcoords.unwrap_or_default(),
            texcoord_triangles,
            material_libs: Vec::new(),
            faces,
        })
    }
}

/// Reads an OBJ file's bytes.
///
/// # Errors
/// [`Error::Parse`] (with the line when known) for text that is not a valid
/// OBJ, binary data, a non-flat mesh or bad indices; [`Error::TooLarge`] above
/// [`MAX_VERTICES`] or [`MAX_TRIANGLES`] (checked before the bulk of the
/// allocation); any [`Mesh::new`] error for the geometry.
pub fn read_obj(bytes: &[u8]) -> Result<ObjMesh, Error> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| parse_error(None, format!("not a text file (invalid UTF-8 at byte {})", e.valid_up_to())))?;
    if let Some(at) = text.find('\0') {
        return Err(parse_error(None, format!("not a text file (binary data at byte {at})")));
    }

    // Count first, so that a huge file is refused before anything big is built.
    let (mut v_count, mut f_count) = (0usize, 0usize);
    for line in text.lines() {
        match line.split_whitespace().next() {
            Some("v") => v_count += 1,
            Some("f") => f_count += 1,
            _ => {}
        }
    }
    if v_count > MAX_VERTICES {
        return Err(Error::TooLarge { what: "vertices", count: v_count, limit: MAX_VERTICES });
    }
    if f_count > MAX_TRIANGLES {
        return Err(Error::TooLarge { what: "faces", count: f_count, limit: MAX_TRIANGLES });
    }

    // Our own pass reads `v` and `vt` (with line numbers for errors), and
    // rewrites them for tobj so that what tobj reports carries the file's
    // indices: tobj renumbers vertices in order of first use, so each `v`
    // becomes `v 0 0 0 INDEX 0 0` (INDEX comes back as the vertex colour) and
    // each `vt` becomes `vt INDEX 0`.
    let mut positions = Vec::with_capacity(v_count);
    let mut zs = Vec::with_capacity(v_count);
    let mut texcoords = Vec::new();
    let mut material_libs = Vec::new();
    let mut rewritten = String::with_capacity(text.len() + 16 * v_count);
    for (number, line) in text.lines().enumerate() {
        let number = number + 1;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let values = parse_numbers(words, number, "vertex")?;
                if values.len() < 2 || values.len() > 7 {
                    return Err(parse_error(
                        Some(number),
                        format!(
                            "a vertex needs 2 or 3 coordinates (optionally w or r g b), found {} numbers",
                            values.len()
                        ),
                    ));
                }
                positions.push(DVec2::new(values[0], values[1]));
                zs.push(values.get(2).copied().unwrap_or(0.0));
                rewritten.push_str(&format!("v 0 0 0 {} 0 0\n", positions.len() - 1));
            }
            Some("vt") => {
                let values = parse_numbers(words, number, "texture coordinate")?;
                if values.is_empty() || values.len() > 3 {
                    return Err(parse_error(Some(number), "a texture coordinate needs 1 to 3 numbers".into()));
                }
                texcoords.push(DVec2::new(values[0], values.get(1).copied().unwrap_or(0.0)));
                rewritten.push_str(&format!("vt {} 0\n", texcoords.len() - 1));
            }
            Some("mtllib") => {
                material_libs.extend(words.map(str::to_owned));
                rewritten.push('\n');
            }
            Some("f") => {
                rewritten.push_str(line);
                rewritten.push('\n');
            }
            // Lines, points, normals, groups, materials: kept only where
            // tobj needs them to stay consistent, which is none of them.
            _ => rewritten.push('\n'),
        }
    }
    check_flat(&positions, &zs)?;

    let options = tobj::LoadOptions { triangulate: false, single_index: false, ..Default::default() };
    let loaded =
        tobj::load_obj_buf(&mut Cursor::new(rewritten.as_bytes()), &options, |_| Err(tobj::LoadError::OpenFileFailed));
    let models = match loaded {
        Ok((models, _materials)) => models,
        Err(e) => return Err(describe_tobj_error(text, e, positions.len(), texcoords.len())),
    };

    let mut faces: Vec<Vec<(u32, Option<u32>)>> = Vec::with_capacity(f_count);
    for model in &models {
        let m = &model.mesh;
        let global = |local: u32| -> u32 {
            // The colour's red channel is the file's vertex index.
            m.vertex_color.get(3 * local as usize).map_or(0, |&c| c as u32)
        };
        let texcoord = |corner: usize| -> Option<u32> {
            let local = *m.texcoord_indices.get(corner)?;
            m.texcoords.get(2 * local as usize).map(|&u| u as u32)
        };
        let arities: Vec<usize> = if m.face_arities.is_empty() {
            vec![3; m.indices.len() / 3]
        } else {
            m.face_arities.iter().map(|&a| a as usize).collect()
        };
        let mut corner = 0;
        for arity in arities {
            let face = (corner..corner + arity).map(|c| (global(m.indices[c]), texcoord(c))).collect();
            faces.push(face);
            corner += arity;
        }
    }

    let mut triangles = Vec::with_capacity(faces.len());
    let mut texcoord_triangles = Some(Vec::with_capacity(faces.len()));
    for face in &faces {
        if face.len() < 3 {
            return Err(parse_error(None, format!("a face has {} corners (at least 3 needed)", face.len())));
        }
        for k in 1..face.len() - 1 {
            let corners = [face[0], face[k], face[k + 1]];
            triangles.push(corners.map(|(v, _)| v));
            texcoord_triangles = texcoord_triangles.and_then(|mut list: Vec<[u32; 3]>| {
                let [a, b, c] = corners.map(|(_, t)| t);
                list.push([a?, b?, c?]);
                Some(list)
            });
        }
    }
    if triangles.len() > MAX_TRIANGLES {
        return Err(Error::TooLarge { what: "triangles", count: triangles.len(), limit: MAX_TRIANGLES });
    }
    let as_read = texcoord_triangles.is_some().then(|| triangles.clone());
    let mesh = Mesh::new(positions, triangles)?;
    // `Mesh::new` flips clockwise triangles; their texture corners must follow.
    if let (Some(list), Some(as_read)) = (&mut texcoord_triangles, as_read) {
        for ((uv, tri), read) in list.iter_mut().zip(mesh.triangles()).zip(&as_read) {
            if tri != read {
                uv.swap(1, 2);
            }
        }
    }
    Ok(ObjMesh { mesh, texcoords, texcoord_triangles, material_libs, faces })
}

/// Writes `obj` with its vertices moved to `positions` (one per vertex):
/// `v x y 0` lines in vertex order, the `vt` lines, and the faces as read.
///
/// # Panics
/// If `positions` has fewer entries than the mesh has vertices.
pub fn write_obj(obj: &ObjMesh, positions: &[DVec2]) -> String {
    use std::fmt::Write;
    let mut out = String::with_capacity(40 * (positions.len() + obj.faces.len()));
    out.push_str("# written by arap\n");
    for p in &positions[..obj.mesh.vertex_count()] {
        // `{}` prints the shortest text that reads back as the same f64.
        let _ = writeln!(out, "v {} {} 0", p.x, p.y);
    }
    for t in &obj.texcoords {
        let _ = writeln!(out, "vt {} {}", t.x, t.y);
    }
    for face in &obj.faces {
        out.push('f');
        for &(v, t) in face {
            match t {
                Some(t) => {
                    let _ = write!(out, " {}/{}", v + 1, t + 1);
                }
                None => {
                    let _ = write!(out, " {}", v + 1);
                }
            }
        }
        out.push('\n');
    }
    out
}

/// The texture file named by the first `map_Kd` of a material library.
pub fn texture_name_from_mtl(mtl_text: &str) -> Option<String> {
    mtl_text.lines().find_map(|line| {
        let mut words = line.split_whitespace();
        (words.next() == Some("map_Kd")).then(|| words.last().map(str::to_owned)).flatten()
    })
}

fn parse_error(line: Option<usize>, message: String) -> Error {
    Error::Parse { format: FORMAT, line, message }
}

fn parse_numbers<'a>(words: impl Iterator<Item = &'a str>, line: usize, what: &str) -> Result<Vec<f64>, Error> {
    words
        .map(|w| match w.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(_) => Err(parse_error(Some(line), format!("{what} coordinate `{w}` is not a finite number"))),
            Err(_) => Err(parse_error(Some(line), format!("{what} coordinate `{w}` is not a number"))),
        })
        .collect()
}

fn check_flat(positions: &[DVec2], zs: &[f64]) -> Result<(), Error> {
    let (min, max) = crate::mesh::bounds_of(positions.iter().copied());
    let size = (max - min).length();
    let (z_min, z_max) = zs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &z| (a.min(z), b.max(z)));
    if z_max - z_min > FLAT_TOLERANCE * size.max(f64::MIN_POSITIVE) && z_max - z_min > 0.0 {
        let vertex = zs.iter().position(|&z| z == z_max).unwrap_or(0);
        return Err(parse_error(
            None,
            format!(
                "the mesh is not flat: z ranges from {z_min} to {z_max} (vertex {vertex}); only 2D meshes (one z for all vertices) can be deformed"
            ),
        ));
    }
    Ok(())
}

/// Turns a tobj error into a message, finding the offending face line for
/// index errors (tobj does not report lines).
fn describe_tobj_error(text: &str, error: tobj::LoadError, vertex_count: usize, texcoord_count: usize) -> Error {
    if let Some((line, message)) = find_bad_face(text, vertex_count, texcoord_count) {
        return parse_error(Some(line), message);
    }
    let message = match error {
        tobj::LoadError::FaceParseError | tobj::LoadError::InvalidPolygon => "a face is malformed".to_owned(),
        tobj::LoadError::FaceVertexOutOfBounds => "a face refers to a vertex that does not exist".to_owned(),
        tobj::LoadError::FaceTexCoordOutOfBounds => {
            "a face refers to a texture coordinate that does not exist".to_owned()
        }
        other => other.to_string(),
    };
    parse_error(None, message)
}

/// The first face line with a malformed or out-of-range index.
fn find_bad_face(text: &str, vertex_count: usize, texcoord_count: usize) -> Option<(usize, String)> {
    let (mut v_seen, mut vt_seen) = (0usize, 0usize);
    for (number, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => v_seen += 1,
            Some("vt") => vt_seen += 1,
            Some("f") => {
                for corner in words {
                    let mut parts = corner.split('/');
                    let checks = [
                        (parts.next(), v_seen, vertex_count, "vertex"),
                        (parts.next(), vt_seen, texcoord_count, "texture coordinate"),
                    ];
                    for (part, seen, total, what) in checks {
                        let Some(part) = part.filter(|p| !p.is_empty()) else { continue };
                        let bad = match part.parse::<i64>() {
                            Err(_) => Some(format!("face corner `{corner}` is not an index")),
                            Ok(0) => Some(format!("face corner `{corner}`: OBJ indices start at 1, not 0")),
                            Ok(i) if i > 0 && i as u64 > total as u64 => {
                                Some(format!("face refers to {what} {i}, but the file has only {total}"))
                            }
                            Ok(i) if i < 0 && i.unsigned_abs() > seen as u64 => {
                                Some(format!("face refers to {what} {i}, before the first one ({seen} defined so far)"))
                            }
                            Ok(_) => None,
                        };
                        if let Some(message) = bad {
                            return Some((number + 1, message));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_file_vertex_order_and_round_trips() {
        let text = "# test\nv 0 0 0\nv 5 5 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
                    f 1/1 3/2 4/3 5/4\n";
        let obj = read_obj(text.as_bytes()).unwrap();
        assert_eq!(obj.mesh.vertex_count(), 5);
        assert_eq!(obj.mesh.positions()[1], DVec2::new(5.0, 5.0));
        assert_eq!(obj.mesh.triangles(), &[[0, 2, 3], [0, 3, 4]]);
        assert_eq!(obj.texcoord_triangles.as_deref(), Some(&[[0, 1, 2], [0, 2, 3]][..]));
        let written = write_obj(&obj, obj.mesh.positions());
        let again = read_obj(written.as_bytes()).unwrap();
        assert_eq!(again.mesh.positions(), obj.mesh.positions());
        assert_eq!(again.mesh.triangles(), obj.mesh.triangles());
        assert!(written.contains("f 1/1 3/2 4/3 5/4"));
    }

    #[test]
    fn vertex_order_survives_faces_that_use_vertices_out_of_order() {
        let text = "v 0 0\nv 1 0\nv 1 1\nv 0 1\nf 3 4 1\nf 1 2 3\n";
        let obj = read_obj(text.as_bytes()).unwrap();
        assert_eq!(obj.mesh.positions()[2], DVec2::new(1.0, 1.0));
        assert_eq!(obj.mesh.triangles(), &[[2, 3, 0], [0, 1, 2]]);
    }

    #[test]
    fn negative_indices_and_clockwise_faces_with_texcoords() {
        let text = "v 0 0\nv 0 1\nv 1 0\nvt 0 0\nvt 0 1\nvt 1 0\nf -3/-3 -2/-2 -1/-1\n";
        let obj = read_obj(text.as_bytes()).unwrap();
        // Clockwise in the file, flipped on load; texcoords flipped alike.
        assert_eq!(obj.mesh.triangles(), &[[0, 2, 1]]);
        assert_eq!(obj.texcoord_triangles.as_deref(), Some(&[[0, 2, 1]][..]));
    }

    #[test]
    fn bad_files_give_messages_with_lines() {
        let err = |t: &str| read_obj(t.as_bytes()).unwrap_err().to_string();
        assert!(err("").contains("no triangles"), "{}", err(""));
        assert!(err("\u{89}PNG\0\0").contains("not a text file"));
        assert!(err("v 0 0 0\nv nan 0 0\n").contains("line 2"));
        assert!(err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n").contains("start at 1"));
        assert!(err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").contains("only 3"));
        assert!(err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n").contains("line 4"));
        assert!(err("v 0 0 0\nv 1 0 0\nv 0 1 1\nf 1 2 3\n").contains("not flat"));
        assert!(err("v 0 0 0\nv 1 0\nv 0 1 0 1 2 3 4 5\nf 1 2 3\n").contains("line 3"));
        assert!(err("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").contains("zero area"));
    }

    #[test]
    fn finds_the_texture_in_a_material_library() {
        let mtl = "newmtl skin\nKd 1 1 1\nmap_Kd -s 1 1 1 textures/skin.png\n";
        assert_eq!(texture_name_from_mtl(mtl).as_deref(), Some("textures/skin.png"));
        assert_eq!(texture_name_from_mtl("newmtl a\n"), None);
    }
}
