//! What the scan acceptance tests share: where the reference valve gets its scan defects.

use hydrosteer_geometry::scan::{PunchedHole, RigidMotion};

/// Small holes on the sleeve's outside and at the spool's bore end, away from every opening
/// of the reference valve (a scan's tolerable defects).
pub fn holes_away_from_openings() -> Vec<PunchedHole> {
    vec![
        PunchedHole {
            center: [0.0, 22.5, 3.0],
            radius: 0.5,
        },
        PunchedHole {
            center: [-22.5, 0.0, 55.0],
            radius: 0.4,
        },
    ]
}

/// The random rigid motion of the scan (seed 31, translation up to 40 mm), not told to the
/// pipeline.
pub fn scan_motion() -> RigidMotion {
    RigidMotion::random(31, 40.0)
}
