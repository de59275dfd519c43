//! Scan-like versions of clean meshes: dense isotropic triangles, surface noise, small
//! punched holes and a rigid motion, all deterministic from a seed.
//!
//! A laser scan differs from a CAD export in four ways that matter to the flow-area
//! pipeline, and [`scan_like`] reproduces each on any [`Mesh`]:
//!
//! 1. **Density** ([`dense`]). A closed mesh with an edge longer than `max_edge` is remeshed
//!    by [`remesh`]: target edge `h = 0.75·max_edge`, no edge longer
//!    than `max_edge`, feature lines (dihedral > 30°) kept with all their vertices and
//!    sampled at `max_edge/2`, every vertex on the original surface, triangles well shaped
//!    (on the reference valve at 0.4 mm: 82–89 % with all angles ≥ 30° and about 92 % of
//!    the edges within [0.5 h, 1.5 h], against 0.1 % and 66 % for midpoint refinement; the
//!    walls of small holes keep facet-aligned strips, see docs/scan.md §5). A mesh that
//!    already meets `max_edge` is kept as it is; one that is not a closed, oriented
//!    2-manifold is refined by conforming midpoint splitting ([`refine`]) instead.
//! 2. **Noise.** Each vertex moves along its area-weighted normal by `noise_sigma · g`, with
//!    `g` a standard normal deviate: `noise_sigma` is the standard deviation of the normal
//!    displacement (a scanner's "10–30 µm" read as 1σ).
//! 3. **Holes.** Triangles whose centroid lies within `radius` of a given point are removed
//!    (a missed patch of the scan); vertices left unused are dropped.
//! 4. **Rigid motion.** [`RigidMotion::random`] gives a uniformly random rotation and a
//!    translation of given length; apply the same one to the spool and the sleeve.

use super::prng::SplitMix64;
use super::remesh::{RemeshOptions, remesh};
use super::vec3::{add, cross, dot, norm, normalize, scale, sub, triangle_cross};
use crate::fast_hash::{FastMap, edge_key};
use crate::mesh::Mesh;

/// A hole to punch: every triangle whose centroid is within `radius` of `center` is removed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PunchedHole {
    /// Centre, in the mesh's coordinates before any rigid motion.
    pub center: [f64; 3],
    /// Radius, in the mesh's unit.
    pub radius: f64,
}

/// What [`scan_like`] does to a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanLikeOptions {
    /// Longest edge of the dense mesh, in the mesh's unit (e.g. 0.1 mm; the remesh's target
    /// edge is `0.75·max_edge`, see [`dense`]); must be > 0.
    pub max_edge: f64,
    /// Standard deviation of the vertex displacement along the normal, mesh unit (0 = none).
    pub noise_sigma: f64,
    /// Holes punched after the noise.
    pub holes: Vec<PunchedHole>,
    /// Seed of the noise.
    pub seed: u64,
}

/// A rigid motion `p ↦ R·p + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidMotion {
    /// Rotation matrix, rows.
    pub rotation: [[f64; 3]; 3],
    /// Translation, mesh unit.
    pub translation: [f64; 3],
}

impl RigidMotion {
    /// The identity.
    pub fn identity() -> Self {
        RigidMotion {
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            translation: [0.0; 3],
        }
    }

    /// A uniformly random rotation (normalised Gaussian quaternion) and a translation of
    /// length `translation` in a uniformly random direction, from `seed`.
    pub fn random(seed: u64, translation: f64) -> Self {
        let mut g = SplitMix64::new(seed);
        let q = {
            let q = [g.normal(), g.normal(), g.normal(), g.normal()];
            let n = (q.iter().map(|x| x * x).sum::<f64>()).sqrt();
            [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
        };
        let [w, x, y, z] = q;
        let rotation = [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ];
        RigidMotion {
            rotation,
            translation: scale(g.unit_vector(), translation),
        }
    }

    /// The image of a direction (rotation only).
    pub fn apply_dir(&self, d: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        [dot(r[0], d), dot(r[1], d), dot(r[2], d)]
    }

    /// The image of a point.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        add(self.apply_dir(p), self.translation)
    }

    /// Move every vertex of `mesh`.
    pub fn apply_to(&self, mesh: &mut Mesh) {
        mesh.transform(|p| self.apply(p));
    }
}

/// A scan-like copy of `mesh`; see the module documentation for what each option does.
/// With `noise_sigma` 0 and no holes the surface is kept: every vertex on it, the triangles
/// within `max_edge / 200` of it (chords across facet creases).
pub fn scan_like(mesh: &Mesh, options: &ScanLikeOptions) -> Mesh {
    let mut m = dense(mesh, options.max_edge);
    if options.noise_sigma > 0.0 {
        let normals = vertex_normals(&m);
        let mut g = SplitMix64::new(options.seed);
        for (v, n) in m.vertices.iter_mut().zip(&normals) {
            let d = options.noise_sigma * g.normal();
            *v = add(*v, scale(*n, d));
        }
    }
    if !options.holes.is_empty() {
        m = punch_holes(&m, &options.holes);
    }
    m
}

/// The density step: the isotropic remesh of [`remesh`] with target
/// edge `0.75·max_edge`, or the mesh itself when no edge is longer than `max_edge` (a mesh
/// that meets the bound is not coarsened), or midpoint refinement ([`refine`]) when the mesh
/// is not a closed, oriented 2-manifold.
pub fn dense(mesh: &Mesh, max_edge: f64) -> Mesh {
    assert!(max_edge > 0.0, "max_edge must be positive");
    let max2 = max_edge * max_edge;
    let longest = mesh
        .triangles
        .iter()
        .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)])
        .map(|(p, q)| {
            let d = sub(mesh.vertices[p as usize], mesh.vertices[q as usize]);
            dot(d, d)
        })
        .fold(0.0, f64::max);
    if longest <= max2 {
        return mesh.clone();
    }
    // The remesh's cost per triangle grows with its size (its coarse-to-fine levels and the
    // walks of its projections), so a density finer than REMESH_LIMIT triangles is the
    // remesh at 2^k·max_edge subdivided k times: every subdivided triangle is similar to its
    // parent (same angles), its edges are halved, and the new vertices lie on the parent's
    // edges, within edge²/(8·R) of a curved surface of radius R (under 1 µm for 0.4 mm
    // parent edges on the valve's 17.5 mm interface).
    let levels = subdivisions_for(mesh, max_edge);
    match remesh(
        mesh,
        &RemeshOptions::new(max_edge * f64::from(1u32 << levels)),
    ) {
        Ok(mut m) => {
            for _ in 0..levels {
                m = subdivide(&m);
            }
            m
        }
        Err(_) => refine(mesh, max_edge),
    }
}

/// How many times [`dense`] subdivides its remesh for `max_edge` on `mesh`: the smallest k
/// (at most 4) for which the remesh at `2^k·max_edge` is expected to stay within
/// [`REMESH_LIMIT`] triangles, the expectation being the surface area over an equilateral
/// triangle of the target edge `0.75·2^k·max_edge`.
pub fn subdivisions_for(mesh: &Mesh, max_edge: f64) -> u32 {
    let area: f64 = mesh
        .triangles
        .iter()
        .map(|&[a, b, c]| {
            let [a, b, c] = [a, b, c].map(|i| mesh.vertices[i as usize]);
            0.5 * norm(triangle_cross(a, b, c))
        })
        .sum();
    let expected = |e: f64| area / (3f64.sqrt() / 4.0 * (0.75 * e).powi(2));
    let mut levels = 0;
    while expected(max_edge * f64::from(1u32 << levels)) > REMESH_LIMIT as f64 && levels < 4 {
        levels += 1;
    }
    levels
}

/// Largest number of triangles [`dense`] asks one remesh for (by its area; a few CPU-s); a finer
/// density is that remesh subdivided ([`subdivide`]).
pub const REMESH_LIMIT: usize = 2_000_000;

/// Uniform midpoint subdivision: every triangle becomes four similar ones (its three corner
/// triangles and the middle one), orientation kept; shared edges get one midpoint, so a
/// closed manifold stays closed and manifold.
pub fn subdivide(mesh: &Mesh) -> Mesh {
    let mut vertices = mesh.vertices.clone();
    vertices.reserve(mesh.triangles.len() * 3 / 2 + 2);
    let mut mids: FastMap<u64, u32> = FastMap::default();
    mids.reserve(mesh.triangles.len() * 3 / 2 + 2);
    let mut triangles = Vec::with_capacity(mesh.triangles.len() * 4);
    for &[a, b, c] in &mesh.triangles {
        let mut mid = |p: u32, q: u32| {
            *mids.entry(edge_key(p, q)).or_insert_with(|| {
                let m = scale(add(vertices[p as usize], vertices[q as usize]), 0.5);
                vertices.push(m);
                (vertices.len() - 1) as u32
            })
        };
        let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
        triangles.extend_from_slice(&[[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    Mesh {
        vertices,
        triangles,
    }
}

/// Split edges longer than `max_edge` until none is left (conforming; see the module doc).
pub fn refine(mesh: &Mesh, max_edge: f64) -> Mesh {
    assert!(max_edge > 0.0, "max_edge must be positive");
    let max2 = max_edge * max_edge;
    let mut m = mesh.clone();
    loop {
        let mut mids: FastMap<u64, u32> = FastMap::default();
        let mut any = false;
        let mut out = Vec::with_capacity(m.triangles.len() * 2);
        for &[a, b, c] in &m.triangles {
            let mut mid = [u32::MAX; 3]; // mid[k]: midpoint of edge (v[k], v[k+1])
            let v = [a, b, c];
            for k in 0..3 {
                let (p, q) = (v[k], v[(k + 1) % 3]);
                let (pp, qq) = (m.vertices[p as usize], m.vertices[q as usize]);
                let d = sub(pp, qq);
                if dot(d, d) > max2 {
                    any = true;
                    let verts = &mut m.vertices;
                    mid[k] = *mids.entry(edge_key(p, q)).or_insert_with(|| {
                        verts.push(scale(add(pp, qq), 0.5));
                        (verts.len() - 1) as u32
                    });
                }
            }
            split_triangle(&m.vertices, v, mid, &mut out);
        }
        m.triangles = out;
        if !any {
            return m;
        }
    }
}

/// Split triangle `v` by the midpoints `mid` (u32::MAX where the edge is not split).
fn split_triangle(verts: &[[f64; 3]], v: [u32; 3], mid: [u32; 3], out: &mut Vec<[u32; 3]>) {
    let n = mid.iter().filter(|&&m| m != u32::MAX).count();
    match n {
        0 => out.push(v),
        3 => {
            let [a, b, c] = v;
            let [ab, bc, ca] = mid;
            out.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        1 => {
            let k = (0..3).find(|&k| mid[k] != u32::MAX).unwrap_or(0);
            let (a, b, c) = (v[k], v[(k + 1) % 3], v[(k + 2) % 3]);
            out.extend([[a, mid[k], c], [mid[k], b, c]]);
        }
        _ => {
            // Two split edges: rotate so that the unsplit one is (c, a).
            let k = (0..3).find(|&k| mid[k] == u32::MAX).unwrap_or(0);
            let (c, a, b) = (v[k], v[(k + 1) % 3], v[(k + 2) % 3]);
            let (m_ab, m_bc) = (mid[(k + 1) % 3], mid[(k + 2) % 3]);
            out.push([m_ab, b, m_bc]);
            // Quad a, m_ab, m_bc, c: cut along the shorter diagonal.
            let p = |i: u32| verts[i as usize];
            let d1 = norm(sub(p(a), p(m_bc)));
            let d2 = norm(sub(p(m_ab), p(c)));
            if d1 <= d2 {
                out.extend([[a, m_ab, m_bc], [a, m_bc, c]]);
            } else {
                out.extend([[a, m_ab, c], [m_ab, m_bc, c]]);
            }
        }
    }
}

/// Area-weighted vertex normals (unit; zero for an unused vertex).
pub fn vertex_normals(mesh: &Mesh) -> Vec<[f64; 3]> {
    let mut n = vec![[0.0; 3]; mesh.vertices.len()];
    for &[a, b, c] in &mesh.triangles {
        let t = triangle_cross(
            mesh.vertices[a as usize],
            mesh.vertices[b as usize],
            mesh.vertices[c as usize],
        );
        for i in [a, b, c] {
            n[i as usize] = add(n[i as usize], t);
        }
    }
    n.into_iter().map(normalize).collect()
}

/// Remove the triangles whose centroid lies in one of the holes, then the unused vertices.
pub fn punch_holes(mesh: &Mesh, holes: &[PunchedHole]) -> Mesh {
    let keep: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .copied()
        .filter(|&[a, b, c]| {
            let g = scale(
                add(
                    add(mesh.vertices[a as usize], mesh.vertices[b as usize]),
                    mesh.vertices[c as usize],
                ),
                1.0 / 3.0,
            );
            holes.iter().all(|h| norm(sub(g, h.center)) > h.radius)
        })
        .collect();
    compact(&mesh.vertices, keep)
}

/// A mesh of `triangles` with only the vertices they use, renumbered in order of first use.
pub(crate) fn compact(vertices: &[[f64; 3]], triangles: Vec<[u32; 3]>) -> Mesh {
    let mut map = vec![u32::MAX; vertices.len()];
    let mut out = Mesh {
        vertices: Vec::new(),
        triangles: Vec::with_capacity(triangles.len()),
    };
    for t in triangles {
        let mut nt = [0u32; 3];
        for k in 0..3 {
            let i = t[k] as usize;
            if map[i] == u32::MAX {
                map[i] = out.vertices.len() as u32;
                out.vertices.push(vertices[i]);
            }
            nt[k] = map[i];
        }
        out.triangles.push(nt);
    }
    out
}

/// `true` when `r` is a proper rotation (orthonormal, determinant +1) to within `tol`.
pub fn is_rotation(r: &[[f64; 3]; 3], tol: f64) -> bool {
    let det = dot(r[0], cross(r[1], r[2]));
    let ortho = (0..3).all(|i| {
        (0..3).all(|j| {
            let expect = if i == j { 1.0 } else { 0.0 };
            (dot(r[i], r[j]) - expect).abs() < tol
        })
    });
    ortho && (det - 1.0).abs() < tol
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::grid_tube::GridTube;

    #[test]
    fn refinement_keeps_volume_and_bounds_edges() {
        let t = GridTube::new(vec![8.0, 17.0], 36, 0.0, 20.0, 2, (0, 1));
        let m = t.mesh();
        let r = refine(&m, 0.8);
        assert!((r.signed_volume() - m.signed_volume()).abs() < 1e-9 * m.signed_volume());
        assert!(r.triangles.len() > 20 * m.triangles.len());
        for &[a, b, c] in &r.triangles {
            for (p, q) in [(a, b), (b, c), (c, a)] {
                let l = norm(sub(r.vertices[p as usize], r.vertices[q as usize]));
                assert!(l <= 0.8 + 1e-12, "edge {l}");
            }
        }
    }

    /// Angles of a triangle, sorted, degrees.
    fn angles(m: &Mesh, t: [u32; 3]) -> [f64; 3] {
        let p = t.map(|i| m.vertices[i as usize]);
        let mut a = [0.0; 3];
        for k in 0..3 {
            let (u, v) = (sub(p[(k + 1) % 3], p[k]), sub(p[(k + 2) % 3], p[k]));
            a[k] = (dot(u, v) / (norm(u) * norm(v)))
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
        }
        a.sort_by(f64::total_cmp);
        a
    }

    #[test]
    fn subdivision_keeps_closedness_volume_and_angles() {
        // A faceted tube: every face planar, so the volume is kept exactly.
        let m = GridTube::new(vec![8.0, 17.0], 24, 0.0, 20.0, 3, (0, 1)).mesh();
        let s = subdivide(&m);
        assert_eq!(s.triangles.len(), 4 * m.triangles.len());
        // Euler: V − E + F is kept (E = 3F/2 on a closed mesh), so V grows by E.
        assert_eq!(
            s.vertices.len(),
            m.vertices.len() + 3 * m.triangles.len() / 2
        );
        let mut edges: FastMap<u64, usize> = FastMap::default();
        for &[a, b, c] in &s.triangles {
            for (p, q) in [(a, b), (b, c), (c, a)] {
                *edges.entry(edge_key(p, q)).or_default() += 1;
            }
        }
        assert!(edges.values().all(|&n| n == 2), "an edge not shared by two");
        assert!((s.signed_volume() - m.signed_volume()).abs() < 1e-9 * m.signed_volume());
        // Each child is similar to its parent: children k·4..k·4+4 come from parent k.
        for (k, &t) in m.triangles.iter().enumerate() {
            let a0 = angles(&m, t);
            for c in &s.triangles[4 * k..4 * k + 4] {
                let a1 = angles(&s, *c);
                for (x, y) in a0.iter().zip(&a1) {
                    assert!((x - y).abs() < 1e-9, "{a0:?} vs {a1:?}");
                }
            }
        }
    }

    #[test]
    fn random_motion_is_a_rotation_and_deterministic() {
        let a = RigidMotion::random(3, 25.0);
        assert!(is_rotation(&a.rotation, 1e-12));
        assert!((norm(a.translation) - 25.0).abs() < 1e-12);
        assert_eq!(a, RigidMotion::random(3, 25.0));
        assert_ne!(a, RigidMotion::random(4, 25.0));
    }
}
