//! A tube built on a (θ, z) grid, with through-openings and grooves: a valve-like part whose
//! areas are known in closed form, for the scan tests and benchmarks.
//!
//! Each grid cell (an angular interval times an axial interval) is either open (a through
//! opening) or solid between two of the tube's radius levels, e.g. levels `[8, 16, 17] mm`
//! with a default cell `(0, 2)` is a spool of bore 8 mm and outer radius 17 mm, and cells set
//! to `(0, 1)` are a groove 1 mm deep. All walls between cells are radial or axial planes, so
//! an opening made of cells has, on the cylinder of radius r, the area `r·Δθ·Δz` per cell
//! exactly, whatever the faceting. The mesh is closed and manifold when no two open (or two
//! equally deep) regions touch only at a corner.

use crate::mesh::Mesh;
use std::collections::HashMap;

/// The tube's description; see the module documentation.
#[derive(Debug, Clone)]
pub struct GridTube {
    /// Radius levels, increasing (file unit, e.g. mm).
    pub levels: Vec<f64>,
    /// Number of angular cells over the full turn.
    pub n_theta: usize,
    /// Axial cell boundaries, increasing.
    pub z_edges: Vec<f64>,
    /// Cell `(i, j)` at index `j * n_theta + i`: `Some((inner, outer))` level indices, or
    /// `None` for an open cell.
    pub cells: Vec<Option<(u8, u8)>>,
}

impl GridTube {
    /// A tube of `n_theta` equal angular cells and `nz` equal axial cells over
    /// `[z_min, z_max]`, every cell solid from level `solid.0` to level `solid.1`.
    pub fn new(
        levels: Vec<f64>,
        n_theta: usize,
        z_min: f64,
        z_max: f64,
        nz: usize,
        solid: (u8, u8),
    ) -> Self {
        let z_edges = (0..=nz)
            .map(|j| z_min + (z_max - z_min) * j as f64 / nz as f64)
            .collect();
        GridTube {
            levels,
            n_theta,
            z_edges,
            cells: vec![Some(solid); n_theta * nz],
        }
    }

    /// Angular cell width, radians.
    pub fn dtheta(&self) -> f64 {
        std::f64::consts::TAU / self.n_theta as f64
    }

    /// Set every cell whose centre lies in `theta_deg` (degrees, may wrap past 360) and `z`.
    /// Returns the number of cells set.
    pub fn set(&mut self, theta_deg: (f64, f64), z: (f64, f64), value: Option<(u8, u8)>) -> usize {
        let nz = self.z_edges.len() - 1;
        let mut count = 0;
        for j in 0..nz {
            let zc = 0.5 * (self.z_edges[j] + self.z_edges[j + 1]);
            if zc < z.0 || zc > z.1 {
                continue;
            }
            for i in 0..self.n_theta {
                let tc = (i as f64 + 0.5) * 360.0 / self.n_theta as f64;
                let inside = (0..3).any(|k| {
                    let t = tc + 360.0 * (k as f64 - 1.0);
                    t >= theta_deg.0 && t <= theta_deg.1
                });
                if inside {
                    self.cells[j * self.n_theta + i] = value;
                    count += 1;
                }
            }
        }
        count
    }

    fn cell(&self, i: isize, j: isize) -> Option<(u8, u8)> {
        let nz = (self.z_edges.len() - 1) as isize;
        if j < 0 || j >= nz {
            return None;
        }
        let n = self.n_theta as isize;
        let i = i.rem_euclid(n);
        self.cells[(j * n + i) as usize]
    }

    /// The closed triangle mesh, triangles counter-clockwise seen from outside the material.
    pub fn mesh(&self) -> Mesh {
        let n = self.n_theta;
        let nz = self.z_edges.len() - 1;
        let mut ids: HashMap<(usize, usize, usize), u32> = HashMap::new();
        let mut mesh = Mesh::default();
        let dt = self.dtheta();
        let mut vid = |i: usize, j: usize, k: usize, mesh: &mut Mesh| -> u32 {
            let i = i % n;
            *ids.entry((i, j, k)).or_insert_with(|| {
                let (s, c) = (i as f64 * dt).sin_cos();
                let r = self.levels[k];
                mesh.vertices.push([r * c, r * s, self.z_edges[j]]);
                (mesh.vertices.len() - 1) as u32
            })
        };
        let mut quads: Vec<[(usize, usize, usize); 4]> = Vec::new();
        let covers = |c: Option<(u8, u8)>, k: usize| match c {
            Some((a, b)) => (a as usize) <= k && k < b as usize,
            None => false,
        };
        let nl = self.levels.len();
        for j in 0..nz {
            for i in 0..n {
                let here = self.cell(i as isize, j as isize);
                if let Some((a, b)) = here {
                    let (a, b) = (a as usize, b as usize);
                    quads.push([(i, j, b), (i + 1, j, b), (i + 1, j + 1, b), (i, j + 1, b)]);
                    quads.push([(i, j, a), (i, j + 1, a), (i + 1, j + 1, a), (i + 1, j, a)]);
                }
                // Wall on the line θ_i between cell i-1 (left) and cell i (right).
                let left = self.cell(i as isize - 1, j as isize);
                for k in 0..nl - 1 {
                    let (l, r) = (covers(left, k), covers(here, k));
                    if l && !r {
                        quads.push([(i, j, k), (i, j + 1, k), (i, j + 1, k + 1), (i, j, k + 1)]);
                    } else if r && !l {
                        quads.push([(i, j, k), (i, j, k + 1), (i, j + 1, k + 1), (i, j + 1, k)]);
                    }
                }
            }
        }
        // Walls on the lines z_j between cell j-1 (below) and cell j (above), end caps included.
        for j in 0..=nz {
            for i in 0..n {
                let below = self.cell(i as isize, j as isize - 1);
                let above = self.cell(i as isize, j as isize);
                for k in 0..nl - 1 {
                    let (lo, hi) = (covers(below, k), covers(above, k));
                    if lo && !hi {
                        quads.push([(i, j, k), (i, j, k + 1), (i + 1, j, k + 1), (i + 1, j, k)]);
                    } else if hi && !lo {
                        quads.push([(i, j, k), (i + 1, j, k), (i + 1, j, k + 1), (i, j, k + 1)]);
                    }
                }
            }
        }
        for q in quads {
            let v: Vec<u32> = q.iter().map(|&(i, j, k)| vid(i, j, k, &mut mesh)).collect();
            mesh.triangles.push([v[0], v[1], v[2]]);
            mesh.triangles.push([v[0], v[2], v[3]]);
        }
        mesh
    }
}

/// A valve-like pair for tests and benchmarks, in mm, axis = z, 40 mm long:
///
/// * spool: bore 8, outer radius 17, six axial grooves 0.8 deep (4° wide, z 10–30) at
///   θ = 0°, 60°, …, a circumferential groove at z 34–36, and six tank drillings through to
///   the bore (2° × 2 mm at z 14–16) at θ = 30°, 90°, …;
/// * sleeve: bore radius 17.01 (10 µm radial clearance), outer radius 22, twelve holes
///   3° × 2 mm at z 19–21 (centred at θ = 15.5°, 45.5°, …) and six slots 8° × 1 mm at
///   z 5–6 (θ = 0°, 60°, …).
///
/// Feature edges fall on whole degrees and half millimetres, so every grid with an integer
/// number of cells per degree and an even number per millimetre (or one) resolves them.
///
/// `cells_per_degree` and `cells_per_mm` set the grid (1 and 2 give 1° × 0.5 mm cells).
pub fn valve_like_pair(cells_per_degree: usize, cells_per_mm: usize) -> (GridTube, GridTube) {
    let nt = 360 * cells_per_degree;
    let nz = 40 * cells_per_mm;
    let mut spool = GridTube::new(vec![8.0, 16.2, 17.0], nt, 0.0, 40.0, nz, (0, 2));
    let mut sleeve = GridTube::new(vec![17.01, 22.0], nt, 0.0, 40.0, nz, (0, 1));
    for k in 0..6 {
        let t = 60.0 * k as f64;
        spool.set((t - 2.0, t + 2.0), (10.0, 30.0), Some((0, 1)));
        spool.set((t + 29.0, t + 31.0), (14.0, 16.0), None);
        sleeve.set((t - 4.0, t + 4.0), (5.0, 6.0), None);
    }
    spool.set((-1.0, 361.0), (34.0, 36.0), Some((0, 1)));
    for k in 0..12 {
        let t = 15.5 + 30.0 * k as f64;
        sleeve.set((t - 1.5, t + 1.5), (19.0, 21.0), None);
    }
    (spool, sleeve)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_tube_has_the_volume_of_its_polygonal_annulus() {
        let t = GridTube::new(vec![8.0, 17.0], 90, 0.0, 40.0, 4, (0, 1));
        let m = t.mesh();
        // Area of a regular n-gon of circumradius r: n r² sin(2π/n) / 2.
        let poly = |r: f64| 90.0 * r * r * (std::f64::consts::TAU / 90.0).sin() / 2.0;
        let expected = (poly(17.0) - poly(8.0)) * 40.0;
        assert!((m.signed_volume() - expected).abs() < 1e-9 * expected);
    }

    #[test]
    fn groove_and_hole_remove_their_cell_volume() {
        let mut t = GridTube::new(vec![8.0, 16.0, 17.0], 36, 0.0, 30.0, 6, (0, 2));
        let full = t.mesh().signed_volume();
        let grooved = t.set((0.0, 40.0), (10.0, 20.0), Some((0, 1)));
        assert_eq!(grooved, 4 * 2);
        let hole = t.set((180.0, 190.0), (10.0, 15.0), None);
        assert_eq!(hole, 1);
        let m = t.mesh();
        let seg = |r: f64| r * r * (std::f64::consts::TAU / 36.0).sin() / 2.0;
        let removed = 8.0 * (seg(17.0) - seg(16.0)) * 5.0 + (seg(17.0) - seg(8.0)) * 5.0;
        assert!((full - m.signed_volume() - removed).abs() < 1e-9 * full);
    }
}
