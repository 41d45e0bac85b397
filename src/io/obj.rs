//! Wavefront OBJ, read in the file's own indexing.
//!
//! A deformer must hand back the skin it was given: the same vertices, in the same order and
//! number, with the same faces and texture coordinates, only moved. So positions are kept exactly
//! as the `v` lines list them (index i is the i-th `v` line, across all objects and groups of the
//! file), polygons are kept as written for writing back, and a fan triangulation of them
//! (`[c0, ci, ci+1]`) is what the engine uses. Seams, where one position appears under several
//! `v` lines, are welded later by `skin::Skin`.
//!
//! The parser is our own rather than `tobj`'s: `tobj` renumbers positions per object in order
//! of first use (dropping unused ones), which loses the file's order, and its errors carry no
//! line. Every error here names the file and the line. The tests compare the triangles against
//! `tobj` on the same files.
//!
//! Read: `v x y z [w]` (extra numbers such as vertex colours are ignored), `vt u [v [w]]`,
//! `vn x y z`, `f` with corners `v`, `v/vt`, `v//vn` or `v/vt/vn`, 1-based or negative
//! (relative) indices, forward references, `\` line continuation and `#` comments. Kept as text
//! for writing back: `mtllib`, `usemtl`, `o`, `g`, `s`. Ignored: points, lines, free-form
//! geometry and anything else.

use std::borrow::Cow;
use std::io::Write;
use std::path::Path;

use glam::Vec3;

use crate::error::{Error, Result};

/// Marks a face corner without a texture coordinate (or normal) index.
pub const NO_INDEX: u32 = u32::MAX;

/// A statement kept verbatim to be written back before face `before_face` (`o`, `g`, `usemtl`,
/// `s`, `mtllib`), so that objects, groups and materials survive a deformation.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjStatement {
    /// How many faces came before it in the file: it is written after that many faces (the
    /// statements after the last face, after all of them).
    pub before_face: u32,
    /// The line as read, its comment and surrounding white space cut off.
    pub text: String,
}

/// An OBJ mesh in the file's own indexing.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ObjMesh {
    /// One per `v` line, in file order.
    pub positions: Vec<Vec3>,
    /// One per `vt` line (`u, v`; a third coordinate is dropped).
    pub texcoords: Vec<[f32; 2]>,
    /// Number of `vn` lines (normals are recomputed on output, so only their count is kept, to
    /// check the faces' references).
    pub normal_count: usize,
    /// Polygons as written: face f's corners are `face_offsets[f]..face_offsets[f + 1]` in
    /// `face_positions` and `face_texcoords` (0-based; `NO_INDEX` for a corner without `vt`).
    pub face_offsets: Vec<u32>,
    /// Per face corner, its `v` index (0-based, checked to name a `v` line).
    pub face_positions: Vec<u32>,
    /// Per face corner, its `vt` index (0-based), or `NO_INDEX` for a corner without one.
    pub face_texcoords: Vec<u32>,
    /// Fan triangulation of the faces, indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle, its corners' texture coordinate indices; empty when no face has any.
    pub texcoord_indices: Vec<[u32; 3]>,
    /// Per triangle, the face it was cut from.
    pub triangle_faces: Vec<u32>,
    /// Object, group, material and smoothing statements, in file order.
    pub statements: Vec<ObjStatement>,
}

impl ObjMesh {
    /// A mesh of plain triangles without texture coordinates (a generated skin, as if read
    /// from a file that has only `v` and `f` lines).
    pub fn from_triangles(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> ObjMesh {
        let n = triangles.len();
        ObjMesh {
            positions,
            face_offsets: (0..=n as u32).map(|f| 3 * f).collect(),
            face_positions: triangles.iter().flatten().copied().collect(),
            face_texcoords: vec![NO_INDEX; 3 * n],
            triangle_faces: (0..n as u32).collect(),
            triangles,
            ..ObjMesh::default()
        }
    }

    /// Faces (polygons, before triangulation) in the mesh; `face_offsets` holds one more entry.
    pub fn face_count(&self) -> usize {
        self.face_offsets.len().saturating_sub(1)
    }

    /// Corner range of face `f` in `face_positions` / `face_texcoords`.
    pub fn face(&self, f: usize) -> std::ops::Range<usize> {
        self.face_offsets[f] as usize..self.face_offsets[f + 1] as usize
    }

    /// Whether any face corner has a texture coordinate.
    pub fn has_texcoords(&self) -> bool {
        !self.texcoord_indices.is_empty()
    }
}

/// A face corner as read, before the indices are checked against the totals.
struct RawFace {
    line: usize,
    first_corner: usize,
}

/// Loads an OBJ file. Errors: `Error::Read` when the file cannot be read, `Error::Input` naming
/// `file:line` for malformed lines, bad or missing references and non-finite numbers, and the
/// file alone when it has no faces.
pub fn load_obj(path: &Path) -> Result<ObjMesh> {
    let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
    parse_obj(&bytes, &path.display().to_string())
}

/// Parses OBJ text; `name` is what errors call the file.
pub fn parse_obj(bytes: &[u8], name: &str) -> Result<ObjMesh> {
    let (mut mesh, faces, corners) = read_lines(bytes, name)?;
    check_totals(&mesh, &faces, &corners, name)?;
    resolve_faces(&mut mesh, &faces, &corners, name)?;
    Ok(mesh)
}

/// Face corner indices as read (0-based, possibly past the end until all `v` lines are known;
/// `MISSING` where a corner has no such index).
#[derive(Default)]
struct RawCorners {
    v: Vec<i64>,
    vt: Vec<i64>,
    vn: Vec<i64>,
}

/// Reads every line: the `v`, `vt` and `vn` data and the kept statements into a mesh, the
/// faces and their corners as read.
fn read_lines(bytes: &[u8], name: &str) -> Result<(ObjMesh, Vec<RawFace>, RawCorners)> {
    let mut mesh = ObjMesh::default();
    let mut faces: Vec<RawFace> = Vec::new();
    let mut corners = RawCorners::default();

    for (line_no, text) in logical_lines(bytes) {
        let content = match text.find('#') {
            Some(i) => &text[..i],
            None => &text[..],
        };
        let mut tokens = content.split_ascii_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        match keyword {
            "v" => {
                let p = numbers(tokens, name, line_no, "v", 3, usize::MAX)?;
                mesh.positions.push(Vec3::new(p[0], p[1], p[2]));
            }
            "vt" => {
                let t = numbers(tokens, name, line_no, "vt", 1, 3)?;
                mesh.texcoords
                    .push([t[0], t.get(1).copied().unwrap_or(0.0)]);
            }
            "vn" => {
                numbers(tokens, name, line_no, "vn", 3, 3)?;
                mesh.normal_count += 1;
            }
            "f" => {
                let counts = [
                    mesh.positions.len(),
                    mesh.texcoords.len(),
                    mesh.normal_count,
                ];
                faces.push(read_face(tokens, counts, name, line_no, &mut corners)?);
            }
            "mtllib" | "usemtl" | "o" | "g" | "s" => {
                mesh.statements.push(ObjStatement {
                    before_face: faces.len() as u32,
                    text: content.trim().to_string(),
                });
            }
            _ => {}
        }
    }
    Ok((mesh, faces, corners))
}

/// Reads the corners of the `f` line `line_no` onto `corners`, resolving relative indices
/// against `counts` (the `v`, `vt` and `vn` lines read so far).
fn read_face<'a>(
    tokens: impl Iterator<Item = &'a str>,
    counts: [usize; 3],
    name: &str,
    line_no: usize,
    corners: &mut RawCorners,
) -> Result<RawFace> {
    let at = |line: usize| format!("{name}:{line}");
    let first_corner = corners.v.len();
    for (c, corner) in tokens.enumerate() {
        let [v, vt, vn] = parse_corner(corner, counts).map_err(|m| {
            Error::input(
                at(line_no),
                format!("face corner {} \"{corner}\": {m}", c + 1),
            )
        })?;
        corners.v.push(v);
        corners.vt.push(vt);
        corners.vn.push(vn);
    }
    let n = corners.v.len() - first_corner;
    if n < 3 {
        return Err(Error::input(
            at(line_no),
            format!("a face needs at least 3 corners, this one has {n}"),
        ));
    }
    Ok(RawFace {
        line: line_no,
        first_corner,
    })
}

/// Refuses a file without faces, or too big for 32-bit indices.
fn check_totals(mesh: &ObjMesh, faces: &[RawFace], corners: &RawCorners, name: &str) -> Result<()> {
    if faces.is_empty() {
        return Err(Error::input(
            name,
            "no faces (f lines): a skin or a mesh bone needs triangles",
        ));
    }
    if mesh.positions.len() >= NO_INDEX as usize || corners.v.len() >= u32::MAX as usize {
        return Err(Error::input(
            name,
            "too many vertices or face corners for 32-bit indices",
        ));
    }
    Ok(())
}

/// Checks every corner's references against the totals and fills in the mesh's faces, their
/// fan triangulation and its texture coordinate indices.
fn resolve_faces(
    mesh: &mut ObjMesh,
    faces: &[RawFace],
    corners: &RawCorners,
    name: &str,
) -> Result<()> {
    let at = |line: usize| format!("{name}:{line}");
    // Check every reference now that the totals are known (faces may refer forward).
    let check =
        |face: &RawFace, c: usize, i: i64, count: usize, what: &str, lines: &str| -> Result<u32> {
            if i >= 0 && (i as u64) < count as u64 {
                Ok(i as u32)
            } else {
                // Relative indices were resolved (and checked) while reading, so `i` is 0-based here.
                Err(Error::input(
                    at(face.line),
                    format!(
                        "face corner {} refers to {what} {}, but the file has {count} {lines}",
                        c - face.first_corner + 1,
                        i + 1
                    ),
                ))
            }
        };
    let (corner_v, corner_vt, corner_vn) = (&corners.v, &corners.vt, &corners.vn);
    let any_texcoords = corner_vt.iter().any(|&t| t != MISSING);
    mesh.face_offsets.reserve(faces.len() + 1);
    mesh.face_offsets.push(0);
    for (f, face) in faces.iter().enumerate() {
        let end = faces.get(f + 1).map_or(corner_v.len(), |n| n.first_corner);
        for c in face.first_corner..end {
            mesh.face_positions.push(check(
                face,
                c,
                corner_v[c],
                mesh.positions.len(),
                "vertex",
                "vertices (v lines)",
            )?);
            mesh.face_texcoords.push(match corner_vt[c] {
                MISSING => NO_INDEX,
                t => check(
                    face,
                    c,
                    t,
                    mesh.texcoords.len(),
                    "texture coordinate",
                    "texture coordinates (vt lines)",
                )?,
            });
            if corner_vn[c] != MISSING {
                check(
                    face,
                    c,
                    corner_vn[c],
                    mesh.normal_count,
                    "normal",
                    "normals (vn lines)",
                )?;
            }
        }
        mesh.face_offsets.push(mesh.face_positions.len() as u32);
        // Fan triangulation around the first corner.
        let (v, t) = (
            &mesh.face_positions[face.first_corner..end],
            &mesh.face_texcoords[face.first_corner..end],
        );
        for k in 1..v.len() - 1 {
            mesh.triangles.push([v[0], v[k], v[k + 1]]);
            if any_texcoords {
                mesh.texcoord_indices.push([t[0], t[k], t[k + 1]]);
            }
            mesh.triangle_faces.push(f as u32);
        }
    }
    Ok(())
}

/// Index value meaning "this corner has no such index".
const MISSING: i64 = i64::MIN;

/// Parses one face corner (`v`, `v/vt`, `v//vn`, `v/vt/vn`) into 0-based indices, resolving
/// negative (relative) indices against the counts read so far. Positive indices are checked
/// later, since they may refer forward.
fn parse_corner(corner: &str, counts: [usize; 3]) -> std::result::Result<[i64; 3], String> {
    let mut out = [MISSING; 3];
    let mut parts = corner.split('/');
    for (k, what) in ["vertex", "texture coordinate", "normal"]
        .iter()
        .enumerate()
    {
        let Some(part) = parts.next() else { break };
        if part.is_empty() {
            if k == 0 {
                return Err("the vertex index is missing".into());
            }
            continue;
        }
        let i: i64 = part
            .parse()
            .map_err(|_| format!("{what} index \"{part}\" is not an integer"))?;
        out[k] = match i {
            0 => {
                return Err(format!(
                    "{what} index 0: OBJ indices start at 1 (or count back from -1)"
                ))
            }
            i if i > 0 => i - 1,
            i => {
                let resolved = counts[k] as i64 + i;
                if resolved < 0 {
                    return Err(format!(
                        "relative {what} index {i} reaches before the first one ({} read so far)",
                        counts[k]
                    ));
                }
                resolved
            }
        };
    }
    if parts.next().is_some() {
        return Err("too many '/'-separated indices (at most v/vt/vn)".into());
    }
    Ok(out)
}

/// Parses the numbers of a `v`/`vt`/`vn` line: at least `min`, at most `max`, all finite.
/// The location is formatted only on error: this runs once per vertex of big meshes.
fn numbers<'a>(
    tokens: impl Iterator<Item = &'a str>,
    file: &str,
    line: usize,
    keyword: &str,
    min: usize,
    max: usize,
) -> Result<Vec<f32>> {
    let at = || format!("{file}:{line}");
    let mut out = Vec::with_capacity(min);
    for (k, tok) in tokens.enumerate() {
        let x: f32 = tok.parse().map_err(|_| {
            Error::input(
                at(),
                format!("{keyword}: \"{tok}\" (number {}) is not a number", k + 1),
            )
        })?;
        if !x.is_finite() {
            return Err(Error::input(
                at(),
                format!(
                    "{keyword}: number {} is {tok}; coordinates must be finite",
                    k + 1
                ),
            ));
        }
        out.push(x);
    }
    if out.len() < min || out.len() > max {
        let want = match (min, max) {
            (a, b) if a == b => format!("{a}"),
            (a, usize::MAX) => format!("at least {a}"),
            (a, b) => format!("{a} to {b}"),
        };
        return Err(Error::input(
            at(),
            format!("{keyword} needs {want} numbers, found {}", out.len()),
        ));
    }
    Ok(out)
}

/// Splits the file into logical lines, joining `\`-continued ones, each with the (1-based)
/// number of its first physical line. Invalid UTF-8 is replaced, not refused: it can only sit
/// in names and comments without breaking a number.
fn logical_lines(bytes: &[u8]) -> impl Iterator<Item = (usize, Cow<'_, str>)> {
    let mut physical = bytes.split(|&b| b == b'\n').enumerate().map(|(i, l)| {
        let l = l.strip_suffix(b"\r").unwrap_or(l);
        (i + 1, String::from_utf8_lossy(l))
    });
    std::iter::from_fn(move || {
        let (no, first) = physical.next()?;
        if !first.ends_with('\\') {
            return Some((no, first));
        }
        let mut joined = first.into_owned();
        while joined.ends_with('\\') {
            joined.pop();
            joined.push(' ');
            match physical.next() {
                Some((_, next)) => joined.push_str(&next),
                None => break,
            }
        }
        Some((no, Cow::Owned(joined)))
    })
}

/// `name` as an OBJ `o`/`g` name: whitespace and control characters become `_` (a name is one
/// token on its line).
pub fn object_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_whitespace() || c.is_control() {
                '_'
            } else {
                c
            }
        })
        .collect()
}

/// Writes a mesh in the input's own structure with new positions and normals: `positions` and
/// `normals` (one per input vertex, in input order; `normals` may be empty) replace the `v`
/// lines and give one `vn` per vertex, the texture coordinates and kept statements are written
/// back as read, and every face is written as read, `f v/vt/vn` (normal index = vertex index).
/// The file is written whole or not at all.
pub fn write_obj(path: &Path, positions: &[Vec3], normals: &[Vec3], mesh: &ObjMesh) -> Result<()> {
    if positions.len() != mesh.positions.len()
        || !(normals.is_empty() || normals.len() == positions.len())
    {
        return Err(size_mismatch(path, mesh, positions.len(), normals.len()));
    }
    crate::io::write_atomically(path, |w| write_obj_to(w, positions, normals, mesh))
}

/// The error of a writer of `mesh` to `path` given `positions` positions and `normals` normals
/// that do not fit its vertices (each writer says which counts fit).
pub(crate) fn size_mismatch(
    path: &Path,
    mesh: &ObjMesh,
    positions: usize,
    normals: usize,
) -> Error {
    Error::Runtime(format!(
        "{}: writing an OBJ of {} vertices with {positions} positions and {normals} normals",
        path.display(),
        mesh.positions.len(),
    ))
}

/// The body of `write_obj`, to any writer. Numbers are written with Rust's shortest round-trip
/// formatting, so reading the file back gives exactly the same f32 values.
pub fn write_obj_to(
    w: &mut impl Write,
    positions: &[Vec3],
    normals: &[Vec3],
    mesh: &ObjMesh,
) -> std::io::Result<()> {
    writeln!(w, "# written by sinew {}", env!("CARGO_PKG_VERSION"))?;
    for s in mesh
        .statements
        .iter()
        .filter(|s| s.text.starts_with("mtllib"))
    {
        writeln!(w, "{}", s.text)?;
    }
    for p in positions {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for t in &mesh.texcoords {
        writeln!(w, "vt {} {}", t[0], t[1])?;
    }
    for n in normals {
        writeln!(w, "vn {} {} {}", n.x, n.y, n.z)?;
    }
    let mut statements = mesh
        .statements
        .iter()
        .filter(|s| !s.text.starts_with("mtllib"))
        .peekable();
    for f in 0..mesh.face_count() {
        while let Some(s) = statements.next_if(|s| s.before_face as usize <= f) {
            writeln!(w, "{}", s.text)?;
        }
        w.write_all(b"f")?;
        for c in mesh.face(f) {
            let v = mesh.face_positions[c] + 1;
            let t = mesh.face_texcoords[c];
            match (t != NO_INDEX, !normals.is_empty()) {
                (true, true) => write!(w, " {v}/{}/{v}", t + 1)?,
                (true, false) => write!(w, " {v}/{}", t + 1)?,
                (false, true) => write!(w, " {v}//{v}")?,
                (false, false) => write!(w, " {v}")?,
            }
        }
        w.write_all(b"\n")?;
    }
    for s in statements {
        writeln!(w, "{}", s.text)?;
    }
    Ok(())
}
