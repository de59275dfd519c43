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
/// names: meshes cached by an older generator (midpoint refinement) are not reused.
#[allow(dead_code)]
pub const SCAN_GENERATOR: &str = "remesh1";

/// The `max_edge` at which the scan-like density step gives about `target` triangles (a few
/// % more) on `mesh`: the isotropic remesh's count goes as 1/max_edge², so one remesh at a
/// coarse edge `e0` (a few ten thousand triangles) calibrates it.
#[allow(dead_code)]
pub fn max_edge_for(mesh: &hydrosteer_geometry::Mesh, target: usize) -> f64 {
    let e0 = 1.0;
    let n0 = hydrosteer_geometry::scan::scanlike::dense(mesh, e0)
        .triangles
        .len() as f64;
    0.98 * e0 * (n0 / target as f64).sqrt()
}
