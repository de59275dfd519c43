//! What the geometry benches share.

/// CPU seconds used by the process so far (user + system), from /proc/self/stat: on a
/// shared machine this is steadier than wall time. NaN where /proc is not available.
pub fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            let after = s.rsplit_once(')')?.1.to_string();
            let f: Vec<&str> = after.split_whitespace().collect();
            let ticks = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
            Some(ticks / 100.0)
        })
        .unwrap_or(f64::NAN)
}

/// Version of the scan-like generator (`scan::scanlike::dense`), part of the cache folder
/// names: meshes cached by an older generator (midpoint refinement, or a single remesh
/// straight to 5 M triangles) are not reused.
#[allow(dead_code)]
pub const SCAN_GENERATOR: &str = "remesh2";

/// The `max_edge` at which the scan-like density step (`scanlike::dense`) gives about
/// `target` triangles on `mesh`. The remesh's count is not quite ∝ 1/max_edge² (the rims
/// keep their original vertices), so two coarse remeshes (0.8 and 0.4 mm) calibrate a power
/// law n_r(e) = A·e^(−p); `dense` remeshes at 2^k·max_edge and subdivides k times (×4^k
/// triangles, k from `scanlike::subdivisions_for`), and the edge is found by bisection on
/// that prediction.
#[allow(dead_code)]
pub fn max_edge_for(mesh: &hydrosteer_geometry::Mesh, target: usize) -> f64 {
    use hydrosteer_geometry::scan::scanlike::{dense, subdivisions_for};
    let (e0, e1) = (0.8, 0.4);
    let (n0, n1) = (
        dense(mesh, e0).triangles.len() as f64,
        dense(mesh, e1).triangles.len() as f64,
    );
    let p = (n1 / n0).ln() / (e0 / e1).ln();
    let predicted = |e: f64| {
        let k = subdivisions_for(mesh, e);
        let er = e * f64::from(1u32 << k);
        n1 * (e1 / er).powf(p) * 4f64.powi(k as i32)
    };
    let (mut lo, mut hi) = (0.01, e0);
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if predicted(mid) > target as f64 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// `mesh` with its triangles in the order of a Z-order (Morton) curve through their
/// centroids and its vertices renumbered by first use: the spatially coherent order of a
/// scanner's export, which writes its mesh patch by patch. The remesh leaves its triangles
/// in the order its splits and collapses made them, scattered over the part, and reading a
/// file in that order costs about twice the CPU (every vertex lookup of the merge misses the
/// cache); the benches report both orders.
#[allow(dead_code)]
pub fn scan_order(mesh: &hydrosteer_geometry::Mesh) -> hydrosteer_geometry::Mesh {
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for v in &mesh.vertices {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    // 21 bits per axis, interleaved into a 63-bit key.
    let spread = |mut x: u64| {
        x &= 0x1f_ffff;
        x = (x | (x << 32)) & 0x1f_0000_0000_ffff;
        x = (x | (x << 16)) & 0x1f_0000_ff00_00ff;
        x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
        x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
        x = (x | (x << 2)) & 0x1249_2492_4924_9249;
        x
    };
    let code = |t: &[u32; 3]| {
        let mut q = [0u64; 3];
        for k in 0..3 {
            let c = t.iter().map(|&i| mesh.vertices[i as usize][k]).sum::<f64>() / 3.0;
            let span = (hi[k] - lo[k]).max(f64::MIN_POSITIVE);
            q[k] = (((c - lo[k]) / span) * 2_097_151.0).round() as u64;
        }
        spread(q[0]) | (spread(q[1]) << 1) | (spread(q[2]) << 2)
    };
    let mut order: Vec<(u64, u32)> = mesh
        .triangles
        .iter()
        .enumerate()
        .map(|(i, t)| (code(t), i as u32))
        .collect();
    order.sort_unstable();
    let mut new_id = vec![u32::MAX; mesh.vertices.len()];
    let mut vertices = Vec::with_capacity(mesh.vertices.len());
    let mut triangles = Vec::with_capacity(mesh.triangles.len());
    for &(_, i) in &order {
        let t = mesh.triangles[i as usize].map(|v| {
            if new_id[v as usize] == u32::MAX {
                new_id[v as usize] = vertices.len() as u32;
                vertices.push(mesh.vertices[v as usize]);
            }
            new_id[v as usize]
        });
        triangles.push(t);
    }
    hydrosteer_geometry::Mesh {
        vertices,
        triangles,
    }
}
