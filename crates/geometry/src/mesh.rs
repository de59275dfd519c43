//! Triangle meshes: reading STL (binary and ASCII) and OBJ, writing binary STL and OBJ.
//!
//! Every reader returns the same indexed [`Mesh`]: vertices that are bit-identical in the file
//! are merged, so shared edges are shared indices and topology (holes, non-manifold edges)
//! can be checked. Coordinates are kept in the file's unit; the manifest says which unit that
//! is and the caller scales.
//!
//! Binary STL is parsed here rather than through `stl_io::read_stl`, because that reader
//! costs about 1 s per million triangles on this machine and the flow-area sweep of a
//! million-triangle pair has a budget of 1 s in all. ASCII STL is parsed here too, so that a
//! syntax error names its line. Writing binary STL uses `stl_io`; OBJ reading uses `tobj`.

use crate::error::{GeometryError, Result};
use crate::fast_hash::{CornerKey, CornerMap};
use crate::output::write_atomic;
use std::path::Path;

/// An indexed triangle mesh, coordinates in the unit of the file it came from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub vertices: Vec<[f64; 3]>,
    /// Triangles as indices into `vertices`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The three corners of triangle `t`.
    pub fn corners(&self, t: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.vertices[a as usize],
            self.vertices[b as usize],
            self.vertices[c as usize],
        ]
    }

    /// Axis-aligned bounding box `(min, max)`; `None` for an empty mesh.
    pub fn bounding_box(&self) -> Option<([f64; 3], [f64; 3])> {
        let mut it = self.vertices.iter();
        let first = *it.next()?;
        let (mut lo, mut hi) = (first, first);
        for v in it {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        Some((lo, hi))
    }

    /// Enclosed volume by the divergence theorem (positive for outward-facing triangles).
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|&[a, b, c]| {
                let (p, q, r) = (
                    self.vertices[a as usize],
                    self.vertices[b as usize],
                    self.vertices[c as usize],
                );
                (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0])
                    + p[2] * (q[0] * r[1] - q[1] * r[0]))
                    / 6.0
            })
            .sum()
    }

    /// Signed volume measured from the bounding-box centre rather than the file's origin:
    /// the same for a closed mesh, and for an open one (a scan with holes, a tube without
    /// end faces) the missing surface then costs a fraction of the volume instead of an
    /// amount that depends on where the part lies, so its sign still tells the orientation.
    pub fn signed_volume_about_centre(&self) -> f64 {
        let Some((lo, hi)) = self.bounding_box() else {
            return 0.0;
        };
        let c = [
            (lo[0] + hi[0]) / 2.0,
            (lo[1] + hi[1]) / 2.0,
            (lo[2] + hi[2]) / 2.0,
        ];
        self.triangles
            .iter()
            .map(|&[a, b, t]| {
                let at = |i: u32| {
                    let v = self.vertices[i as usize];
                    [v[0] - c[0], v[1] - c[1], v[2] - c[2]]
                };
                let (p, q, r) = (at(a), at(b), at(t));
                (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0])
                    + p[2] * (q[0] * r[1] - q[1] * r[0]))
                    / 6.0
            })
            .sum()
    }

    /// Whether the triangles face inward (wound clockwise seen from outside, normals into the
    /// material): the enclosed volume is negative. Such a mesh reads as a hollow around
    /// the part, so its radii and openings mean the opposite of what they seem.
    pub fn is_inside_out(&self) -> bool {
        self.signed_volume_about_centre() < 0.0
    }

    /// Apply `f` to every vertex (a rigid motion, a change of unit).
    pub fn transform(&mut self, f: impl Fn([f64; 3]) -> [f64; 3]) {
        for v in &mut self.vertices {
            *v = f(*v);
        }
    }

    /// Append another mesh (its indices shifted).
    pub fn append(&mut self, other: &Mesh) {
        let offset = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles.extend(
            other
                .triangles
                .iter()
                .map(|t| [t[0] + offset, t[1] + offset, t[2] + offset]),
        );
    }
}

/// What to do about an inside-out mesh ([`Mesh::is_inside_out`]), for error messages.
pub const INSIDE_OUT_ADVICE: &str = "its triangles are wound the wrong way round (normals point \
     into the material, negative enclosed volume): flip the normals / reverse the winding of \
     every triangle (e.g. MeshLab: Filters > Normals > Invert Faces Orientation) or fix the \
     export, then run again";

/// Read a mesh, choosing the reader by extension (`.stl`, `.obj`, any case).
pub fn read_mesh(path: &Path) -> Result<Mesh> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("stl") => read_stl(path),
        Some("obj") => read_obj(path),
        _ => {
            if !path.exists() {
                return Err(GeometryError::io(
                    path,
                    "reading",
                    std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
                ));
            }
            Err(GeometryError::NotAMesh {
                path: path.into(),
                reason: "the file name does not end in .stl or .obj".into(),
            })
        }
    }
}

/// Read an STL file, binary or ASCII.
pub fn read_stl(path: &Path) -> Result<Mesh> {
    let bytes = std::fs::read(path).map_err(|e| GeometryError::io(path, "reading", e))?;
    parse_stl(path, &bytes)
}

/// Parse STL bytes (binary or ASCII); `path` is only used in error messages.
pub fn parse_stl(path: &Path, bytes: &[u8]) -> Result<Mesh> {
    if looks_ascii_stl(bytes) {
        parse_ascii_stl(path, bytes)
    } else {
        parse_binary_stl(path, bytes)
    }
}

/// ASCII STL starts with `solid` and has `facet` or `endsolid` early on; binary files often
/// start with `solid` too (some exporters write it in the 80-byte header), so the size check
/// decides when the file is exactly the size a binary file of its count would have.
fn looks_ascii_stl(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(512)];
    let starts_solid = {
        let trimmed: Vec<u8> = head
            .iter()
            .copied()
            .skip_while(|b| b.is_ascii_whitespace())
            .take(5)
            .collect();
        trimmed.eq_ignore_ascii_case(b"solid")
    };
    if !starts_solid {
        return false;
    }
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        if 84 + 50 * n == bytes.len() as u64 {
            return false;
        }
    }
    let text = String::from_utf8_lossy(head).to_ascii_lowercase();
    text.contains("facet") || text.contains("endsolid")
}

fn parse_binary_stl(path: &Path, bytes: &[u8]) -> Result<Mesh> {
    if bytes.len() < 84 {
        return Err(GeometryError::NotAMesh {
            path: path.into(),
            reason: format!(
                "{} bytes is shorter than the 84-byte header of a binary STL, and the file is \
                 not ASCII STL either",
                bytes.len()
            ),
        });
    }
    let announced = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    let expected = 84 + 50 * announced;
    if (bytes.len() as u64) < expected {
        return Err(GeometryError::TruncatedStl {
            path: path.into(),
            announced,
            expected_bytes: expected,
            actual_bytes: bytes.len() as u64,
        });
    }
    // Whole triangle records beyond the announced count would be dropped without a word (a
    // count written wrong, or two files joined); a few bytes of trailing padding are not.
    let extra = (bytes.len() as u64 - expected) / 50;
    if extra > 0 {
        return Err(GeometryError::NotAMesh {
            path: path.into(),
            reason: format!(
                "the binary STL header announces {announced} triangles ({expected} bytes), but \
                 the file has {} bytes, room for {extra} more: the triangle count is wrong or \
                 files were joined; export the part again",
                bytes.len()
            ),
        });
    }
    if announced == 0 {
        return Err(GeometryError::EmptyMesh { path: path.into() });
    }
    // Corners are decoded where the merge needs them rather than into a soup first (190 MB
    // on 5 M triangles), and checked for finiteness there (the same CPU time as a separate
    // parallel pass, and one decoding less).
    let records = &bytes[84..expected as usize];
    let corner = |i: usize| -> [f32; 3] {
        let o = 50 * (i / 3) + 12 + 12 * (i % 3);
        std::array::from_fn(|j| {
            let p = o + 4 * j;
            f32::from_le_bytes([records[p], records[p + 1], records[p + 2], records[p + 3]])
        })
    };
    index_corners(3 * announced as usize, corner).map_err(|i| non_finite(path, i, corner(i)))
}

fn parse_ascii_stl(path: &Path, bytes: &[u8]) -> Result<Mesh> {
    let text = std::str::from_utf8(bytes).map_err(|e| GeometryError::NotAMesh {
        path: path.into(),
        reason: format!("ASCII STL with bytes that are not text ({e})"),
    })?;
    let syntax = |line: usize, message: String| GeometryError::Syntax {
        path: path.into(),
        line,
        message,
    };
    let mut soup: Vec<[f32; 3]> = Vec::new();
    let mut in_loop = 0usize; // vertices seen in the current loop
    let mut open_facet = false;
    let mut open_loop = false;
    let mut last_line = 0;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        last_line = line;
        let mut words = raw.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        match keyword.to_ascii_lowercase().as_str() {
            "solid" | "endsolid" => {}
            "facet" => {
                if open_facet {
                    return Err(syntax(
                        line,
                        "'facet' before the previous 'endfacet'".into(),
                    ));
                }
                open_facet = true;
            }
            "outer" => {
                if !open_facet {
                    return Err(syntax(line, "'outer loop' outside a facet".into()));
                }
                open_loop = true;
                in_loop = 0;
            }
            "vertex" => {
                if !open_loop {
                    return Err(syntax(line, "'vertex' outside 'outer loop'".into()));
                }
                let mut v = [0f32; 3];
                for c in v.iter_mut() {
                    let word = words
                        .next()
                        .ok_or_else(|| syntax(line, "a vertex needs three coordinates".into()))?;
                    let value: f32 = word
                        .parse()
                        .map_err(|_| syntax(line, format!("'{word}' is not a number")))?;
                    if !value.is_finite() {
                        return Err(syntax(
                            line,
                            format!("non-finite coordinate '{word}': repair or re-export the part"),
                        ));
                    }
                    *c = value;
                }
                if words.next().is_some() {
                    return Err(syntax(
                        line,
                        "a vertex has exactly three coordinates".into(),
                    ));
                }
                in_loop += 1;
                if in_loop > 3 {
                    return Err(syntax(
                        line,
                        "more than three vertices in a facet: only triangles are STL".into(),
                    ));
                }
                soup.push(v);
            }
            "endloop" => {
                if in_loop != 3 {
                    return Err(syntax(
                        line,
                        format!("a facet has {in_loop} vertices, STL needs exactly 3"),
                    ));
                }
                open_loop = false;
            }
            "endfacet" => {
                if open_loop || !open_facet {
                    return Err(syntax(line, "'endfacet' without a closed loop".into()));
                }
                open_facet = false;
            }
            other => {
                return Err(syntax(
                    line,
                    format!(
                        "unexpected '{}': ASCII STL has only solid, facet, outer loop, vertex, \
                         endloop, endfacet, endsolid",
                        other.chars().take(40).collect::<String>()
                    ),
                ));
            }
        }
    }
    if open_facet || open_loop {
        return Err(syntax(last_line, "the file ends inside a facet".into()));
    }
    if soup.is_empty() {
        return Err(GeometryError::EmptyMesh { path: path.into() });
    }
    index_soup(path, &soup)
}

/// Merge bit-identical corners (−0.0 = 0.0) of a triangle soup (three entries a triangle)
/// into shared vertices, numbered in order of first appearance. One pass with a fast
/// integer hash map: 0.9 CPU-s on a 5 M-triangle file, mostly the map's cache and TLB
/// misses (its 2.7 M vertices take 68 MB). Three alternatives were measured on that file
/// and dropped: a hash-sharded parallel merge (64 shards, a map each) took twice the CPU
/// time; a partitioned one (the corners scattered by hash into 1024 cache-sized partitions,
/// merged in parallel, numbered by a bitmap of first appearances) took the same CPU time
/// and 256 MB more memory a file; an open-addressing table probed 32 corners at a time (so
/// that the misses overlap) was 8 % faster only when twice as large (128 MB), and no faster
/// at the same size. Both files of a valve are read in parallel, so on two cores the serial
/// pass loses no wall time.
fn index_soup(path: &Path, soup: &[[f32; 3]]) -> Result<Mesh> {
    index_corners(soup.len(), |i| soup[i]).map_err(|i| non_finite(path, i, soup[i]))
}

/// The error for corner `i` (of value `v`), the first that is not finite.
fn non_finite(path: &Path, i: usize, v: [f32; 3]) -> GeometryError {
    let value = v.iter().find(|c| !c.is_finite()).unwrap_or(&v[0]);
    GeometryError::NonFinite {
        path: path.into(),
        triangle: i / 3,
        value: value.to_string(),
    }
}

/// [`index_soup`] of the `n` corners `corner(0..n)`, or the index of the first corner
/// that is not finite.
fn index_corners(n: usize, corner: impl Fn(usize) -> [f32; 3]) -> std::result::Result<Mesh, usize> {
    // A closed mesh has about half as many vertices as triangles, one per six corners: room
    // for a little more. A soup with fewer shared corners grows the map as it goes; sizing
    // for the worst case (every corner new) cost 270 MB and more cache misses on 5 M
    // triangles.
    let mut map: CornerMap<u32> = CornerMap::with_capacity_and_hasher(n / 5, Default::default());
    let mut vertices = Vec::with_capacity(n / 5);
    let mut triangles = Vec::with_capacity(n / 3);
    let mut tri = [0u32; 3];
    for i in 0..n {
        let v = corner(i);
        if !(v[0].is_finite() && v[1].is_finite() && v[2].is_finite()) {
            return Err(i);
        }
        // -0.0 and 0.0 are the same point.
        let key = CornerKey([
            (v[0] + 0.0).to_bits(),
            (v[1] + 0.0).to_bits(),
            (v[2] + 0.0).to_bits(),
        ]);
        let idx = *map.entry(key).or_insert_with(|| {
            vertices.push([v[0] as f64, v[1] as f64, v[2] as f64]);
            (vertices.len() - 1) as u32
        });
        tri[i % 3] = idx;
        if i % 3 == 2 {
            triangles.push(tri);
        }
    }
    Ok(Mesh {
        vertices,
        triangles,
    })
}

/// One OBJ face line after its `f`: at least three corners, each `v`, `v/vt`, `v//vn` or
/// `v/vt/vn` with a vertex index that exists (1..=`total_vertices`, or negative counting back
/// from the `vertices_so_far` read before the line).
fn check_obj_face<'a>(
    corners: impl Iterator<Item = &'a str>,
    total_vertices: usize,
    vertices_so_far: usize,
) -> std::result::Result<(), String> {
    let mut count = 0;
    for corner in corners {
        count += 1;
        let index = corner.split('/').next().unwrap_or("");
        let i: i64 = index.parse().map_err(|_| {
            format!("face corner {count} '{corner}' does not start with a vertex index")
        })?;
        let exists = if i > 0 {
            i as u64 <= total_vertices as u64
        } else {
            i < 0 && i.unsigned_abs() <= vertices_so_far as u64
        };
        if !exists {
            return Err(format!(
                "face corner {count} refers to vertex {i}, but the file has {total_vertices} \
                 vertices (indices 1..={total_vertices}, or -1 back to -{vertices_so_far} \
                 here): the file is damaged or was cut short; export the part again"
            ));
        }
    }
    if count < 3 {
        return Err(format!(
            "a face needs at least 3 corners, this one has {count}: the file is damaged or was \
             cut short (a truncated last line?); export the part again"
        ));
    }
    Ok(())
}

/// Read an OBJ file (all objects and groups merged into one mesh, polygons triangulated).
pub fn read_obj(path: &Path) -> Result<Mesh> {
    let text = std::fs::read(path).map_err(|e| GeometryError::io(path, "reading", e))?;
    parse_obj(path, &text)
}

/// Parse OBJ bytes; `path` is only used in error messages.
pub fn parse_obj(path: &Path, bytes: &[u8]) -> Result<Mesh> {
    // tobj reports a bad line without its number: find it first, with the same grammar.
    let text = std::str::from_utf8(bytes).map_err(|e| GeometryError::NotAMesh {
        path: path.into(),
        reason: format!("OBJ with bytes that are not text ({e})"),
    })?;
    let total_vertices = text
        .lines()
        .filter(|l| l.split_whitespace().next() == Some("v"))
        .count();
    let mut vertices_so_far = 0usize;
    for (i, raw) in text.lines().enumerate() {
        let mut words = raw.split_whitespace();
        let keyword = words.next();
        if keyword == Some("f") {
            // A face is checked here, with its line: tobj would report a bad index without
            // one, and a cut-short last face (two corners) as nothing at all.
            check_obj_face(words, total_vertices, vertices_so_far).map_err(|message| {
                GeometryError::Syntax {
                    path: path.into(),
                    line: i + 1,
                    message,
                }
            })?;
            continue;
        }
        if keyword == Some("v") {
            vertices_so_far += 1;
            let coords: Vec<&str> = words.collect();
            if coords.len() < 3 {
                return Err(GeometryError::Syntax {
                    path: path.into(),
                    line: i + 1,
                    message: "a vertex line needs three coordinates".into(),
                });
            }
            for w in &coords[..3] {
                match w.parse::<f64>() {
                    Ok(x) if x.is_finite() => {}
                    Ok(_) => {
                        return Err(GeometryError::Syntax {
                            path: path.into(),
                            line: i + 1,
                            message: format!(
                                "non-finite coordinate '{w}': repair or re-export the part"
                            ),
                        });
                    }
                    Err(_) => {
                        return Err(GeometryError::Syntax {
                            path: path.into(),
                            line: i + 1,
                            message: format!("'{w}' is not a number"),
                        });
                    }
                }
            }
        }
    }
    let mut reader = std::io::BufReader::new(bytes);
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| GeometryError::NotAMesh {
        path: path.into(),
        reason: format!("the OBJ reader failed: {e}"),
    })?;
    let mut soup: Vec<[f32; 3]> = Vec::new();
    for model in &models {
        let m = &model.mesh;
        for &i in &m.indices {
            let i = i as usize;
            let p = m
                .positions
                .get(3 * i..3 * i + 3)
                .ok_or_else(|| GeometryError::NotAMesh {
                    path: path.into(),
                    reason: format!("a face refers to vertex {} which does not exist", i + 1),
                })?;
            soup.push([p[0], p[1], p[2]]);
        }
    }
    if soup.is_empty() {
        return Err(GeometryError::EmptyMesh { path: path.into() });
    }
    // tobj parses coordinates as f32, the precision of STL, so the same part gives the same
    // table from either format.
    index_soup(path, &soup)
}

/// Write a binary STL file atomically.
pub fn write_stl(path: &Path, mesh: &Mesh) -> Result<()> {
    let tris: Vec<stl_io::Triangle> = mesh
        .triangles
        .iter()
        .map(|&[a, b, c]| {
            let p = |i: u32| {
                let v = mesh.vertices[i as usize];
                stl_io::Vertex::new([v[0] as f32, v[1] as f32, v[2] as f32])
            };
            let (pa, pb, pc) = (p(a), p(b), p(c));
            let n = normal(
                mesh.vertices[a as usize],
                mesh.vertices[b as usize],
                mesh.vertices[c as usize],
            );
            stl_io::Triangle {
                normal: stl_io::Normal::new([n[0] as f32, n[1] as f32, n[2] as f32]),
                vertices: [pa, pb, pc],
            }
        })
        .collect();
    write_atomic(path, |mut w| stl_io::write_stl(&mut w, tris.iter()))
}

/// Write an ASCII STL file atomically (for tests and for users whose tools want text).
pub fn write_ascii_stl(path: &Path, mesh: &Mesh) -> Result<()> {
    write_atomic(path, |w| {
        writeln!(w, "solid hydrosteer")?;
        for &[a, b, c] in &mesh.triangles {
            let (pa, pb, pc) = (
                mesh.vertices[a as usize],
                mesh.vertices[b as usize],
                mesh.vertices[c as usize],
            );
            let n = normal(pa, pb, pc);
            writeln!(w, "  facet normal {} {} {}", n[0], n[1], n[2])?;
            writeln!(w, "    outer loop")?;
            for p in [pa, pb, pc] {
                // f32 precision, printed so that it reads back bit-identical.
                writeln!(
                    w,
                    "      vertex {:?} {:?} {:?}",
                    p[0] as f32, p[1] as f32, p[2] as f32
                )?;
            }
            writeln!(w, "    endloop")?;
            writeln!(w, "  endfacet")?;
        }
        writeln!(w, "endsolid hydrosteer")
    })
}

/// Write an OBJ file atomically, coordinates at f32 precision like STL.
pub fn write_obj(path: &Path, mesh: &Mesh) -> Result<()> {
    write_atomic(path, |w| {
        writeln!(w, "# written by hydrosteer")?;
        for v in &mesh.vertices {
            writeln!(w, "v {:?} {:?} {:?}", v[0] as f32, v[1] as f32, v[2] as f32)?;
        }
        for t in &mesh.triangles {
            writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        Ok(())
    })
}

fn normal(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len > 0.0 {
        [n[0] / len, n[1] / len, n[2] / len]
    } else {
        [0.0, 0.0, 0.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube, outward triangles: 8 vertices, 12 triangles, volume 1.
    pub(crate) fn cube() -> Mesh {
        let vertices = (0..8)
            .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64])
            .collect();
        let triangles = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        Mesh {
            vertices,
            triangles,
        }
    }

    /// The plain merge: a standard map, vertices numbered by first appearance.
    fn merged_naively(soup: &[[f32; 3]]) -> Mesh {
        let mut map = std::collections::HashMap::new();
        let mut m = Mesh::default();
        for t in soup.chunks(3) {
            let mut tri = [0u32; 3];
            for (k, v) in t.iter().enumerate() {
                let key = v.map(|c| (c + 0.0).to_bits());
                tri[k] = *map.entry(key).or_insert_with(|| {
                    m.vertices.push(v.map(|c| c as f64));
                    (m.vertices.len() - 1) as u32
                });
            }
            m.triangles.push(tri);
        }
        m
    }

    #[test]
    fn vertex_merge_numbers_by_first_appearance_and_keeps_the_first_zero_sign() {
        // Corners drawn from a pool (most repeat), with −0.0 and 0.0 both present, and more
        // distinct corners than the map is sized for (it grows).
        let mut s = 12345u64;
        let mut next = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 33) as usize
        };
        let pool: Vec<[f32; 3]> = (0..40_000)
            .map(|i| match i % 9 {
                0 => [-0.0, (i % 13) as f32, 0.5],
                1 => [0.0, (i % 13) as f32, 0.5],
                _ => [
                    (next() % 500) as f32 * 0.25,
                    (next() % 500) as f32 * 0.25,
                    (next() % 500) as f32 * 0.25,
                ],
            })
            .collect();
        let soup: Vec<[f32; 3]> = (0..3 * 33_337).map(|_| pool[next() % pool.len()]).collect();
        let got = index_soup(Path::new("soup"), &soup).unwrap();
        let want = merged_naively(&soup);
        // More distinct corners than the 20 000 the map was sized for (n / 5).
        assert!(got.vertices.len() > 25_000, "{}", got.vertices.len());
        assert_eq!(got.triangles, want.triangles);
        // Bit patterns: a first corner's −0.0 stays −0.0.
        let bits = |m: &Mesh| -> Vec<[u64; 3]> {
            m.vertices.iter().map(|p| p.map(f64::to_bits)).collect()
        };
        assert_eq!(bits(&got), bits(&want));
    }

    #[test]
    fn hand_written_ascii_fixture_reads_as_the_cube() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/cube_ascii.stl");
        let m = read_mesh(&path).unwrap();
        assert_eq!((m.vertices.len(), m.triangles.len()), (8, 12));
        assert!((m.signed_volume() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn cube_volume_is_one() {
        assert!((cube().signed_volume() - 1.0).abs() < 1e-12);
        assert!((cube().signed_volume_about_centre() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_flipped_cube_is_inside_out_even_far_from_the_origin_and_open() {
        let mut m = cube();
        assert!(!m.is_inside_out());
        m.transform(|p| [p[0] + 100.0, p[1] - 50.0, p[2] + 30.0]);
        // One face missing: an open mesh whose volume about the origin would be way off.
        m.triangles.truncate(10);
        assert!(!m.is_inside_out());
        for t in &mut m.triangles {
            t.swap(1, 2);
        }
        assert!(m.is_inside_out());
    }

    #[test]
    fn binary_ascii_and_obj_round_trip_to_the_same_mesh() {
        let dir = tempfile::tempdir().unwrap();
        let m = cube();
        let (b, a, o) = (
            dir.path().join("c.stl"),
            dir.path().join("c_ascii.stl"),
            dir.path().join("c.obj"),
        );
        write_stl(&b, &m).unwrap();
        write_ascii_stl(&a, &m).unwrap();
        write_obj(&o, &m).unwrap();
        let mb = read_mesh(&b).unwrap();
        let ma = read_mesh(&a).unwrap();
        let mo = read_mesh(&o).unwrap();
        assert_eq!(mb.vertices.len(), 8);
        assert_eq!(mb.triangles.len(), 12);
        assert_eq!(mb, ma);
        assert_eq!(mb, mo);
        assert!((mb.signed_volume() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn truncated_binary_stl_is_reported_with_sizes() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.stl");
        write_stl(&p, &cube()).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let err = parse_stl(&p, &bytes[..bytes.len() - 30]).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(err, GeometryError::TruncatedStl { announced: 12, .. }),
            "{msg}"
        );
        assert!(msg.contains("684 bytes"), "{msg}");
    }

    #[test]
    fn ascii_garbage_names_its_line() {
        let text =
            "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 zero\n";
        let err = parse_stl(Path::new("bad.stl"), text.as_bytes()).unwrap_err();
        match err {
            GeometryError::Syntax { line, message, .. } => {
                assert_eq!(line, 5);
                assert!(message.contains("'zero' is not a number"));
            }
            other => panic!("wrong error {other}"),
        }
    }

    #[test]
    fn obj_faces_with_a_bad_index_or_too_few_corners_name_their_line() {
        let good = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf -4 -2 -1\n";
        assert_eq!(
            parse_obj(Path::new("ok.obj"), good.as_bytes())
                .unwrap()
                .triangle_count(),
            3
        );
        let cases = [
            (format!("{good}f 2 3 9\n"), 8, "refers to vertex 9"),
            (format!("{good}f 2 3 0\n"), 8, "refers to vertex 0"),
            (
                format!("{good}f 2 x 4\n"),
                8,
                "'x' does not start with a vertex index",
            ),
            (
                format!("{good}f 2 3\n"),
                8,
                "at least 3 corners, this one has 2",
            ),
            (
                good.replace("f 1 3 2", "f -5 3 2"),
                5,
                "refers to vertex -5",
            ),
        ];
        for (text, line_no, needle) in cases {
            match parse_obj(Path::new("bad.obj"), text.as_bytes()).unwrap_err() {
                GeometryError::Syntax { line, message, .. } => {
                    assert_eq!(line, line_no, "{message}");
                    assert!(message.contains(needle), "{message}");
                }
                other => panic!("wrong error {other}"),
            }
        }
    }

    #[test]
    fn nan_coordinates_are_rejected_in_every_format() {
        let nan_ascii = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex NaN 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n";
        assert!(matches!(
            parse_stl(Path::new("a.stl"), nan_ascii.as_bytes()),
            Err(GeometryError::Syntax { line: 5, .. })
        ));
        let obj = "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n";
        assert!(matches!(
            parse_obj(Path::new("a.obj"), obj.as_bytes()),
            Err(GeometryError::Syntax { line: 2, .. })
        ));
        let mut bin = vec![0u8; 84 + 50];
        bin[80] = 1;
        bin[84 + 12..84 + 16].copy_from_slice(&f32::INFINITY.to_le_bytes());
        assert!(matches!(
            parse_stl(Path::new("b.stl"), &bin),
            Err(GeometryError::NonFinite { triangle: 0, .. })
        ));
    }

    #[test]
    fn empty_and_non_mesh_files_are_rejected() {
        let mut bin = vec![0u8; 84];
        bin[0] = b'x';
        assert!(matches!(
            parse_stl(Path::new("e.stl"), &bin),
            Err(GeometryError::EmptyMesh { .. })
        ));
        assert!(matches!(
            parse_stl(Path::new("e.stl"), b"hello"),
            Err(GeometryError::NotAMesh { .. })
        ));
        assert!(matches!(
            parse_stl(Path::new("e.stl"), b"solid x\nendsolid x\n"),
            Err(GeometryError::EmptyMesh { .. })
        ));
        assert!(matches!(
            read_mesh(Path::new("/nonexistent/part.stl")),
            Err(GeometryError::Io { .. })
        ));
        assert!(matches!(
            read_mesh(Path::new("Cargo.toml")),
            Err(GeometryError::NotAMesh { .. })
        ));
    }
}
