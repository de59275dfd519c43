//! Analytic stand-in tables in exactly the shared formats, for tests and for development
//! before the geometry tools deliver `areas/*.csv`. They are plausible, not measured:
//! piecewise-linear valve openings with the timing of physics.md §1 (edges placed as in
//! `meshes/reference_valve.toml`: LG-L closes 1.5°, L-T opens 1.0°, P-LG opens 2.5°, LS-T
//! closes 3.5°, LS-R opens 3.0°) and sinusoidal gerotor
//! chambers. Nothing shipped as a result is computed from them unless a test says so.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

use crate::error::SimError;
use crate::output::write_text_atomic;

fn ramp(x: f64, x0: f64, x1: f64) -> f64 {
    ((x - x0) / (x1 - x0)).clamp(0.0, 1.0)
}

/// Right-steer (x = −angle ≥ 0) opening curves in mm², P-LG full open 20 mm².
struct Curves;
impl Curves {
    /// Orbit-to-cylinder passage on the side being emptied: closes by 1.5°.
    fn closing(x: f64) -> f64 {
        6.0 * (1.0 - ramp(x, 0.0, 1.5))
    }
    /// Cylinder-to-tank on the side being emptied: opens at 1.0° (0.5° overlap).
    fn to_tank(x: f64) -> f64 {
        20.0 * ramp(x, 1.0, 6.0)
    }
    /// Orbit-to-cylinder passage on the side being filled: widens.
    fn widening(x: f64) -> f64 {
        6.0 + 14.0 * ramp(x, 0.0, 4.0)
    }
    /// Supply to the orbit inlet: opens at 2.5°, 20 mm² at 12.5°.
    fn supply(x: f64) -> f64 {
        20.0 * ramp(x, 2.5, 12.5)
    }
    /// LS drain: closes from 2.0° to 3.5° (1° overlap with the supply opening).
    fn ls_drain(x: f64) -> f64 {
        1.0 * (1.0 - ramp(x, 2.0, 3.5))
    }
    /// LS sensing of the loaded cylinder line: opens from 3.0°.
    fn ls_sense(x: f64) -> f64 {
        0.8 * ramp(x, 3.0, 5.0)
    }
}

/// Area (mm²) of every synthetic connection at relative angle `deg` (negative = steering right).
pub fn valve_areas(deg: f64) -> Vec<(&'static str, f64)> {
    let r = (-deg).max(0.0); // steering right
    let l = deg.max(0.0); // steering left
    let side = |fr: fn(f64) -> f64, fl: fn(f64) -> f64| if deg <= 0.0 { fr(r) } else { fl(l) };
    vec![
        ("P-LG", Curves::supply(r)),
        ("P-RG", Curves::supply(l)),
        ("LG-L", side(Curves::closing, Curves::widening)),
        ("RG-R", side(Curves::widening, Curves::closing)),
        ("L-T", if deg <= 0.0 { Curves::to_tank(r) } else { 0.0 }),
        ("R-T", if deg > 0.0 { Curves::to_tank(l) } else { 0.0 }),
        ("LS-T", Curves::ls_drain(r.max(l))),
        ("LS-R", Curves::ls_sense(r)),
        ("LS-L", Curves::ls_sense(l)),
    ]
}

/// Perimeter (mm) of a slot of height `h` (mm) with area `a` (mm²).
fn slot_perimeter(a: f64, h: f64) -> f64 {
    if a > 0.0 { 2.0 * (a / h + h) } else { 0.0 }
}

/// Write a synthetic `rotary_valve.csv` (−15..15°, step 0.05°) and its meta.
pub fn write_valve(path: &Path) -> Result<(), SimError> {
    let names: Vec<&str> = valve_areas(0.0).iter().map(|(n, _)| *n).collect();
    let mut s = String::from("angle_deg");
    for n in &names {
        write!(s, ",{n}_area_mm2,{n}_perimeter_mm,{n}_dh_mm").unwrap();
    }
    s.push('\n');
    for k in 0..=600 {
        let deg = -15.0 + 0.05 * k as f64;
        write!(s, "{deg:.2}").unwrap();
        for (_, a) in valve_areas(deg) {
            let per = slot_perimeter(a, 0.6);
            let dh = if per > 0.0 { 4.0 * a / per } else { 0.0 };
            write!(s, ",{a:.6},{per:.6},{dh:.6}").unwrap();
        }
        s.push('\n');
    }
    write_text_atomic(path, &s)?;
    write_text_atomic(
        &path.with_extension("meta.json"),
        "{\"inputs\": [], \"tool\": \"hydrosteer-sim synthetic (analytic stand-in)\", \"step_deg\": 0.05, \"range_deg\": [-15, 15]}\n",
    )
}

/// Write a synthetic orbit table: N = `teeth_external` chambers, gear with N−1 teeth,
/// displacement `displacement_cm3` per revolution, port area `port_mm2` fully open.
pub fn write_orbit(
    path: &Path,
    displacement_cm3: f64,
    port_mm2: f64,
    teeth_external: usize,
) -> Result<(), SimError> {
    let n = teeth_external;
    let lobes = (n - 1) as f64;
    let dv_cycle = displacement_cm3 * 1e3 / (n as f64 * lobes); // mm³ per chamber cycle
    let v0 = 0.1 * dv_cycle + 50.0;
    let mut s = String::from("angle_deg");
    for i in 1..=n {
        write!(
            s,
            ",chamber{i}_volume_mm3,chamber{i}_dvdtheta_mm3_per_rad,chamber{i}_in_area_mm2,chamber{i}_in_perimeter_mm,chamber{i}_out_area_mm2,chamber{i}_out_perimeter_mm"
        )
        .unwrap();
    }
    s.push('\n');
    for k in 0..1440 {
        let deg = 0.25 * k as f64;
        write!(s, "{deg:.2}").unwrap();
        for i in 0..n {
            let psi = lobes * deg.to_radians() - 2.0 * PI * i as f64 / n as f64;
            let v = v0 + 0.5 * dv_cycle * (1.0 - psi.cos());
            let dv = 0.5 * dv_cycle * lobes * psi.sin();
            let a_in = port_mm2 * (psi.sin() / 0.25).clamp(0.0, 1.0);
            let a_out = port_mm2 * (-psi.sin() / 0.25).clamp(0.0, 1.0);
            write!(
                s,
                ",{v:.6},{dv:.6},{a_in:.6},{:.6},{a_out:.6},{:.6}",
                slot_perimeter(a_in, 2.0),
                slot_perimeter(a_out, 2.0)
            )
            .unwrap();
        }
        s.push('\n');
    }
    write_text_atomic(path, &s)?;
    write_text_atomic(
        &path.with_extension("meta.json"),
        &format!(
            "{{\"inputs\": [], \"tool\": \"hydrosteer-sim synthetic (analytic stand-in)\", \"teeth_internal\": {}, \"teeth_external\": {n}, \"displacement_cm3_per_rev\": {displacement_cm3}, \"direction\": \"IN (LG) is the inlet for increasing angle_deg\"}}\n",
            n - 1
        ),
    )
}

/// Write all three synthetic tables into `dir` (`rotary_valve.csv`, `orbit_60.csv`,
/// `orbit_185.csv`).
pub fn write_all(dir: &Path) -> Result<(), SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::Output {
        path: dir.into(),
        message: e.to_string(),
    })?;
    write_valve(&dir.join("rotary_valve.csv"))?;
    write_orbit(&dir.join("orbit_60.csv"), 60.0, 8.0, 7)?;
    write_orbit(&dir.join("orbit_185.csv"), 185.0, 20.0, 7)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::orbit_table::OrbitTable;
    use crate::valve_table::ValveTable;

    #[test]
    fn synthetic_tables_read_back_with_their_displacement() {
        let dir = tempfile::tempdir().unwrap();
        write_all(dir.path()).unwrap();
        let v = ValveTable::read(&dir.path().join("rotary_valve.csv")).unwrap();
        assert_eq!(v.passages.len(), 9);
        assert!((v.area_at("P-LG", -7.5f64.to_radians()).unwrap() - 10e-6).abs() < 1e-12);
        assert_eq!(v.area_at("P-LG", 7f64.to_radians()).unwrap(), 0.0);
        let o = OrbitTable::read(&dir.path().join("orbit_185.csv")).unwrap();
        assert_eq!(o.chambers, 7);
        assert!(
            (o.displacement() / 185e-6 - 1.0).abs() < 1e-3,
            "{}",
            o.displacement()
        );
    }
}
