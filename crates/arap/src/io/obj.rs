//! Wavefront OBJ meshes, read by our own one-pass reader.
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
    faces: Faces,
}

/// Faces of any size, their corners in one list: face `k` is
/// `corners[ends[k - 1]..ends[k]]` (one allocation, not one per face).
#[derive(Debug, Clone, Default)]
struct Faces {
    corners: Vec<(u32, Option<u32>)>,
    ends: Vec<usize>,
}

impl Faces {
    fn iter(&self) -> impl Iterator<Item = &[(u32, Option<u32>)]> {
        let starts = std::iter::once(0).chain(self.ends.iter().copied());
        starts.zip(&self.ends).map(|(start, &end)| &self.corners[start..end])
    }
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
        let corners = mesh.triangles().iter().flatten().map(|&v| (v, with_uv.then_some(v))).collect();
        let faces = Faces { corners, ends: (1..=mesh.triangle_count()).map(|k| 3 * k).collect() };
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
    let (mut v_count, mut vt_count, mut f_count) = (0usize, 0usize, 0usize);
    for line in text.lines() {
        match line.split_whitespace().next() {
            Some("v") => v_count += 1,
            Some("vt") => vt_count += 1,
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

    // One pass reads everything, in file order. Positive face indices are
    // checked against the file's counts (a face may name a later vertex),
    // negative ones against what was defined before the face.
    let mut positions = Vec::with_capacity(v_count);
    let mut zs = Vec::with_capacity(v_count);
    let mut texcoords = Vec::with_capacity(vt_count);
    let mut material_libs = Vec::new();
    let mut faces = Faces { corners: Vec::with_capacity(3 * f_count), ends: Vec::with_capacity(f_count) };
    for (number, line) in text.lines().enumerate() {
        let number = number + 1;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let (values, count) = parse_numbers::<7>(words, number, "vertex")?;
                if !(2..=7).contains(&count) {
                    return Err(parse_error(
                        Some(number),
                        format!("a vertex needs 2 or 3 coordinates (optionally w or r g b), found {count} numbers"),
                    ));
                }
                positions.push(DVec2::new(values[0], values[1]));
                zs.push(values[2]);
            }
            Some("vt") => {
                let (values, count) = parse_numbers::<3>(words, number, "texture coordinate")?;
                if !(1..=3).contains(&count) {
                    return Err(parse_error(Some(number), "a texture coordinate needs 1 to 3 numbers".into()));
                }
                texcoords.push(DVec2::new(values[0], values[1]));
            }
            Some("mtllib") => material_libs.extend(words.map(str::to_owned)),
            Some("f") => {
                let start = faces.corners.len();
                let vertices = Defined { seen: positions.len(), total: v_count };
                let texture_coordinates = Defined { seen: texcoords.len(), total: vt_count };
                for corner in words {
                    let corner = read_corner(corner, vertices, texture_coordinates)
                        .map_err(|message| parse_error(Some(number), message))?;
                    faces.corners.push(corner);
                }
                let corners = faces.corners.len() - start;
                if corners < 3 {
                    return Err(parse_error(Some(number), format!("a face has {corners} corners (at least 3 needed)")));
                }
                faces.ends.push(faces.corners.len());
            }
            // Lines, points, normals, groups, materials: not used.
            _ => {}
        }
    }
    check_flat(&positions, &zs)?;

    let mut triangles = Vec::with_capacity(f_count);
    let mut texcoord_triangles = Some(Vec::with_capacity(f_count));
    for face in faces.iter() {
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
    let mut out = String::with_capacity(40 * (positions.len() + obj.faces.ends.len()));
    out.push_str("# written by arap\n");
    for p in &positions[..obj.mesh.vertex_count()] {
        // `{}` prints the shortest text that reads back as the same f64.
        let _ = writeln!(out, "v {} {} 0", p.x, p.y);
    }
    for t in &obj.texcoords {
        let _ = writeln!(out, "vt {} {}", t.x, t.y);
    }
    for face in obj.faces.iter() {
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

/// The numbers of a line after its keyword: up to `N` kept (the rest as
/// 0), and how many there were.
fn parse_numbers<'a, const N: usize>(
    words: impl Iterator<Item = &'a str>,
    line: usize,
    what: &str,
) -> Result<([f64; N], usize), Error> {
    let mut values = [0.0; N];
    let mut count = 0;
    for w in words {
        let x = match w.parse::<f64>() {
            Ok(x) if x.is_finite() => x,
            Ok(_) => return Err(parse_error(Some(line), format!("{what} coordinate `{w}` is not a finite number"))),
            Err(_) => return Err(parse_error(Some(line), format!("{what} coordinate `{w}` is not a number"))),
        };
        if let Some(slot) = values.get_mut(count) {
            *slot = x;
        }
        count += 1;
    }
    Ok((values, count))
}

/// How many items of a kind (vertices, texture coordinates) a face line can
/// name: `seen` before the line (for relative indices), `total` in the file.
#[derive(Debug, Clone, Copy)]
struct Defined {
    seen: usize,
    total: usize,
}

/// A face corner `v`, `v/vt`, `v/vt/vn` or `v//vn`: its vertex and texture
/// coordinate (normals are not used), as 0-based indices among `vertices`
/// and `texture_coordinates`.
fn read_corner(corner: &str, vertices: Defined, texture_coordinates: Defined) -> Result<(u32, Option<u32>), String> {
    let mut parts = corner.split('/');
    let vertex = resolve_index(corner, parts.next().unwrap_or_default(), vertices, "vertex")?;
    let texcoord = match parts.next() {
        None | Some("") => None,
        Some(part) => Some(resolve_index(corner, part, texture_coordinates, "texture coordinate")?),
    };
    let normal = parts.next();
    if normal.is_some_and(|n| !n.is_empty() && n.parse::<i64>().is_err()) {
        return Err(format!("face corner `{corner}` is not an index"));
    }
    if parts.next().is_some() {
        return Err(format!("face corner `{corner}` has more than three indices"));
    }
    Ok((vertex, texcoord))
}

/// The 0-based index that `part` of `corner` names among the `defined`
/// items of the file (`what`, for the messages).
fn resolve_index(corner: &str, part: &str, defined: Defined, what: &str) -> Result<u32, String> {
    let Defined { seen, total } = defined;
    match part.parse::<i64>() {
        Err(_) => Err(format!("face corner `{corner}` is not an index")),
        Ok(0) => Err(format!("face corner `{corner}`: OBJ indices start at 1, not 0")),
        Ok(i) if i > 0 && i.unsigned_abs() > total as u64 => {
            Err(format!("face refers to {what} {i}, but the file has only {total}"))
        }
        Ok(i) if i < 0 && i.unsigned_abs() > seen as u64 => {
            Err(format!("face refers to {what} {i}, before the first one ({seen} defined so far)"))
        }
        // In range of a count of at most MAX_VERTICES (or the text's lines).
        Ok(i) if i > 0 => Ok(u32::try_from(i - 1).unwrap_or(u32::MAX)),
        Ok(i) => Ok(u32::try_from(seen as u64 - i.unsigned_abs()).unwrap_or(u32::MAX)),
    }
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
    fn corners_with_normals_and_faces_before_their_vertices() {
        // A face may name vertices defined after it; normals are skipped.
        let text = "f 1//1 2//1 3//1\nv 0 0\nv 1 0\nv 0 1\nv 1 1\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvn 0 0 1\n\
                    f 2/2/1 4/4/1 3/3/1\n";
        let obj = read_obj(text.as_bytes()).unwrap();
        assert_eq!(obj.mesh.triangles(), &[[0, 1, 2], [1, 3, 2]]);
        // The first face has no texture coordinates: none for the mesh.
        assert_eq!(obj.texcoord_triangles, None);
        assert_eq!(obj.texcoords.len(), 4);
        let written = write_obj(&obj, obj.mesh.positions());
        assert!(written.contains("f 1 2 3\nf 2/2 4/4 3/3\n"), "{written}");
    }

    #[test]
    fn every_kind_of_bad_corner_names_its_line() {
        let err = |t: &str| read_obj(t.as_bytes()).unwrap_err().to_string();
        let three = "v 0 0\nv 1 0\nv 0 1\nvt 0 0\n";
        for (face, wanted) in [
            ("f 1/1/1/1 2 3", "more than three indices"),
            ("f 1/x 2 3", "`1/x` is not an index"),
            ("f /1 2 3", "`/1` is not an index"),
            ("f 1//n 2 3", "`1//n` is not an index"),
            ("f 1/2 2/1 3/1", "texture coordinate 2, but the file has only 1"),
            ("f 1/-2 2 3", "texture coordinate -2, before the first one (1 defined so far)"),
            ("f", "a face has 0 corners"),
            ("f 1 2", "a face has 2 corners"),
        ] {
            let message = err(&format!("{three}{face}\n"));
            assert!(message.contains("line 5") && message.contains(wanted), "{face}: {message}");
        }
        // A negative index counts from the vertices defined before its line.
        assert!(err("v 0 0\nf -1 -2 -3\nv 1 0\nv 0 1\n").contains("vertex -2, before the first one (1 defined"));
    }

    #[test]
    fn a_written_mesh_reads_back_as_it_was() {
        let mesh = crate::shapes::disk(1.0, 6).unwrap();
        let uv: Vec<DVec2> = mesh.positions().iter().map(|p| 0.5 * (*p + DVec2::ONE)).collect();
        let obj = ObjMesh::from_mesh(mesh.clone(), Some(uv.clone())).unwrap();
        let again = read_obj(write_obj(&obj, mesh.positions()).as_bytes()).unwrap();
        assert_eq!(again.mesh.positions(), mesh.positions());
        assert_eq!(again.mesh.triangles(), mesh.triangles());
        assert_eq!(again.texcoords, uv);
        assert_eq!(again.texcoord_triangles.as_deref(), Some(mesh.triangles()));
    }

    #[test]
    fn finds_the_texture_in_a_material_library() {
        let mtl = "newmtl skin\nKd 1 1 1\nmap_Kd -s 1 1 1 textures/skin.png\n";
        assert_eq!(texture_name_from_mtl(mtl).as_deref(), Some("textures/skin.png"));
        assert_eq!(texture_name_from_mtl("newmtl a\n"), None);
    }
}
