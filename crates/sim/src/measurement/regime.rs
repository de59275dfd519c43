//! Regimes of a manoeuvre, to say where a model fails: direction of turning, and phase (held
//! still, ramping the speed up or down, at steady speed, or just after a reversal), from the
//! smoothed measured wheel motion.
//!
//! Thresholds (of the run's plateau speed, the 95th percentile of |ω|): still below 5 %;
//! ramp below 90 %; steady from 90 %. Reversal: the first [`REVERSAL_ANGLE`] of travel after the
//! wheel starts moving opposite to its previous motion, a motion of at least
//! [`MIN_MOTION_ANGLE`] (the twitch of a rig's start-up, 0.2° one way before a stroke the
//! other, is no reversal: that stroke starts from rest).

/// Travel after a reversal counted as the reversal phase (rad): 10°.
pub const REVERSAL_ANGLE: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// Least travel of a motion for the next one the other way to be a reversal (rad): 1°.
pub const MIN_MOTION_ANGLE: f64 = std::f64::consts::PI / 180.0;

/// Direction of turning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Direction {
    /// Angle decreasing (steering right).
    Clockwise,
    /// Angle increasing.
    Anticlockwise,
    /// Not turning.
    Still,
}

/// Phase of the manoeuvre.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Phase {
    /// Held still.
    Hold,
    /// Speeding up or slowing down.
    Ramp,
    /// At the plateau speed.
    Steady,
    /// Just after a change of direction.
    Reversal,
}

impl Direction {
    /// Label for reports.
    pub fn label(&self) -> &'static str {
        match self {
            Direction::Clockwise => "CW",
            Direction::Anticlockwise => "CCW",
            Direction::Still => "still",
        }
    }
}

impl Phase {
    /// Label for reports.
    pub fn label(&self) -> &'static str {
        match self {
            Phase::Hold => "hold",
            Phase::Ramp => "ramp",
            Phase::Steady => "steady",
            Phase::Reversal => "reversal",
        }
    }
}

/// Plateau speed (rad/s): the median |ω| of the samples moving at ≥ half the 95th percentile.
pub fn plateau_speed(command: &[(f64, f64)]) -> f64 {
    let mut w: Vec<f64> = command.iter().map(|c| c.1.abs()).collect();
    w.sort_by(f64::total_cmp);
    let high = w
        .get(((w.len() as f64 * 0.95) as usize).min(w.len().saturating_sub(1)))
        .copied()
        .unwrap_or(0.0);
    // the median of the moving samples: a measured motion overshoots its plateau after each
    // start (a rig motor's position loop), which the 95th percentile alone would report
    let moving: Vec<f64> = w.into_iter().filter(|v| *v >= 0.5 * high).collect();
    moving.get(moving.len() / 2).copied().unwrap_or(0.0)
}

/// Direction and phase of each sample of a smoothed command (angle rad, speed rad/s).
pub fn classify(command: &[(f64, f64)]) -> Vec<(Direction, Phase)> {
    let plateau = plateau_speed(command);
    let mut previous: Option<Direction> = None; // direction of the last motion episode
    let mut current: Option<(Direction, f64)> = None; // direction and start angle
    let mut last_angle = command.first().map_or(0.0, |c| c.0);
    // an episode that ends having moved at least MIN_MOTION_ANGLE becomes the previous motion
    let ended = |previous: &mut Option<Direction>, (d, start): (Direction, f64), end: f64| {
        if (end - start).abs() >= MIN_MOTION_ANGLE {
            *previous = Some(d);
        }
    };
    let mut out = Vec::with_capacity(command.len());
    for &(angle, speed) in command {
        if plateau <= 0.0 || speed.abs() < 0.05 * plateau {
            if let Some(episode) = current.take() {
                ended(&mut previous, episode, last_angle);
            }
            last_angle = angle;
            out.push((Direction::Still, Phase::Hold));
            continue;
        }
        let d = if speed < 0.0 {
            Direction::Clockwise
        } else {
            Direction::Anticlockwise
        };
        match current {
            Some((c, _)) if c == d => {}
            Some(episode) => {
                ended(&mut previous, episode, last_angle);
                current = Some((d, angle));
            }
            None => current = Some((d, angle)),
        }
        last_angle = angle;
        let start = current.unwrap().1;
        let reversed = previous.is_some_and(|p| p != d);
        let phase = if reversed && (angle - start).abs() < REVERSAL_ANGLE {
            Phase::Reversal
        } else if speed.abs() < 0.9 * plateau {
            Phase::Ramp
        } else {
            Phase::Steady
        };
        out.push((d, phase));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stroke_there_and_back() {
        // still, CW at 1 rad/s for 1 rad, still, CCW back
        let mut c = vec![(0.0, 0.0); 10];
        c.extend((0..100).map(|k| (-(k as f64) * 0.01, -1.0)));
        c.extend(vec![(-1.0, 0.0); 10]);
        c.extend((0..100).map(|k| (-1.0 + k as f64 * 0.01, 1.0)));
        let r = classify(&c);
        assert_eq!(r[0], (Direction::Still, Phase::Hold));
        assert_eq!(r[50], (Direction::Clockwise, Phase::Steady));
        assert_eq!(r[125], (Direction::Anticlockwise, Phase::Reversal));
        assert_eq!(r[200], (Direction::Anticlockwise, Phase::Steady));
    }

    #[test]
    fn a_start_up_twitch_is_no_reversal() {
        // still, 0.2° anticlockwise, still, then a stroke clockwise: it starts from rest
        let twitch = 0.2f64.to_radians();
        let mut c = vec![(0.0, 0.0); 10];
        c.extend((0..10).map(|k| (twitch * k as f64 / 10.0, 1.0)));
        c.extend(vec![(twitch, 0.0); 10]);
        c.extend((0..100).map(|k| (twitch - k as f64 * 0.01, -1.0)));
        let r = classify(&c);
        assert_eq!(r[15], (Direction::Anticlockwise, Phase::Steady));
        assert_eq!(r[31], (Direction::Clockwise, Phase::Steady));
        // the same with 2° one way first: that is a reversal
        let back = 2f64.to_radians();
        let mut c = vec![(0.0, 0.0); 10];
        c.extend((0..10).map(|k| (back * k as f64 / 10.0, 1.0)));
        c.extend(vec![(back, 0.0); 10]);
        c.extend((0..100).map(|k| (back - k as f64 * 0.01, -1.0)));
        assert_eq!(classify(&c)[31], (Direction::Clockwise, Phase::Reversal));
    }
}
