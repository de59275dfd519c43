//! Cutting a closed triangle mesh with a plane z = const into closed 2D outlines.
//!
//! Each triangle that straddles the plane gives one segment between its two crossing edges;
//! segments are chained through the shared edges (the mesh's shared vertex indices), so a
//! watertight mesh gives closed loops and a hole in the mesh is reported where it cuts the
//! plane. Segments are oriented by the triangle normals so that material lies on the left:
//! outer boundaries come out counter-clockwise (seen from +z), holes clockwise.

use super::profile::P2;
use crate::error::GeometryError;
use crate::mesh::Mesh;
use std::collections::HashMap;
use std::path::Path;

/// A cut segment: (start edge, end edge, start point, end point); edges as sorted vertex
/// index pairs.
type Segment = ((u32, u32), (u32, u32), P2, P2);

/// Outlines of `mesh` in the plane z = `z`, as closed polygons (first point not repeated).
pub fn slice_at_z(mesh: &Mesh, z: f64, path: &Path) -> Result<Vec<Vec<P2>>, GeometryError> {
    let above = |v: u32| mesh.vertices[v as usize][2] >= z;
    let point_on = |a: u32, b: u32| -> P2 {
        let (pa, pb) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
        let s = (z - pa[2]) / (pb[2] - pa[2]);
        [pa[0] + s * (pb[0] - pa[0]), pa[1] + s * (pb[1] - pa[1])]
    };
    let key = |a: u32, b: u32| if a < b { (a, b) } else { (b, a) };
    // Segment i: (start edge, end edge, start point, end point).
    let mut segs: Vec<Segment> = Vec::new();
    for tri in &mesh.triangles {
        let [a, b, c] = *tri;
        let ups = [above(a), above(b), above(c)];
        if ups[0] == ups[1] && ups[1] == ups[2] {
            continue;
        }
        let mut crossing = Vec::with_capacity(2);
        for (p, q) in [(a, b), (b, c), (c, a)] {
            if above(p) != above(q) {
                crossing.push((p, q));
            }
        }
        let (e1, e2) = (crossing[0], crossing[1]);
        let (p1, p2) = (point_on(e1.0, e1.1), point_on(e2.0, e2.1));
        // Orientation: along ẑ × n.
        let (va, vb, vc) = (
            mesh.vertices[a as usize],
            mesh.vertices[b as usize],
            mesh.vertices[c as usize],
        );
        let (ab, ac) = (
            [vb[0] - va[0], vb[1] - va[1], vb[2] - va[2]],
            [vc[0] - va[0], vc[1] - va[1], vc[2] - va[2]],
        );
        let n = [
            ab[1] * ac[2] - ab[2] * ac[1],
            ab[2] * ac[0] - ab[0] * ac[2],
            ab[0] * ac[1] - ab[1] * ac[0],
        ];
        let dir = [-n[1], n[0]];
        let d = [p2[0] - p1[0], p2[1] - p1[1]];
        if d[0] * dir[0] + d[1] * dir[1] >= 0.0 {
            segs.push((key(e1.0, e1.1), key(e2.0, e2.1), p1, p2));
        } else {
            segs.push((key(e2.0, e2.1), key(e1.0, e1.1), p2, p1));
        }
    }
    let mut by_start: HashMap<(u32, u32), usize> = HashMap::with_capacity(segs.len());
    for (i, s) in segs.iter().enumerate() {
        if by_start.insert(s.0, i).is_some() {
            let p = s.2;
            return Err(GeometryError::InvalidGeometry {
                path: path.into(),
                message: format!(
                    "the mesh is not a closed manifold where the plane z = {z} cuts it (an edge \
                     near ({:.4}, {:.4}) is shared by more than two triangles or has a flipped \
                     triangle): repair the mesh",
                    p[0], p[1]
                ),
            });
        }
    }
    let mut used = vec![false; segs.len()];
    let mut loops = Vec::new();
    for start in 0..segs.len() {
        if used[start] {
            continue;
        }
        let mut pts = Vec::new();
        let mut i = start;
        loop {
            used[i] = true;
            pts.push(segs[i].2);
            match by_start.get(&segs[i].1) {
                Some(&j) if j == start => break,
                Some(&j) if !used[j] => i = j,
                _ => {
                    let p = segs[i].3;
                    return Err(GeometryError::InvalidGeometry {
                        path: path.into(),
                        message: format!(
                            "the mesh is open where the plane z = {z} cuts it: the outline \
                             breaks off at ({:.4}, {:.4}). Export a closed (watertight) solid.",
                            p[0], p[1]
                        ),
                    });
                }
            }
        }
        // Drop repeated points (a vertex lying on the plane gives two equal crossings).
        pts.dedup_by(|a, b| (a[0] - b[0]).abs() < 1e-15 && (a[1] - b[1]).abs() < 1e-15);
        let pts = drop_collinear(pts);
        if pts.len() >= 3 {
            loops.push(pts);
        }
    }
    Ok(loops)
}

/// Remove vertices that lie on the straight line through their neighbours: each side-wall
/// quad of a prism is cut twice (its vertical edge and its diagonal), and the diagonal's
/// crossing is the midpoint of the outline edge. Dropping those halves the outline.
fn drop_collinear(pts: Vec<P2>) -> Vec<P2> {
    let n = pts.len();
    if n < 4 {
        return pts;
    }
    let mut out: Vec<P2> = Vec::with_capacity(n);
    for i in 0..n {
        let a = *out.last().unwrap_or(&pts[(i + n - 1) % n]);
        let (b, c) = (pts[i], pts[(i + 1) % n]);
        let (u, v) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
        let cr = u[0] * v[1] - u[1] * v[0];
        let dot = u[0] * v[0] + u[1] * v[1];
        if cr.abs() <= 1e-9 * u[0].hypot(u[1]) * v[0].hypot(v[1]) && dot > 0.0 {
            continue;
        }
        out.push(b);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn midpoints_are_dropped_corners_kept() {
        let sq = vec![
            [0.0, 0.0],
            [0.5, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.0, 0.5],
        ];
        assert_eq!(
            drop_collinear(sq),
            vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        );
    }
}
