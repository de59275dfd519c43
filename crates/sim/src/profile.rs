//! Commanded steering-wheel angle of the test rig: one (or more) revolutions clockwise at
//! constant speed, a pause, and back, with short constant-acceleration blends so the command is
//! C¹ (the PID would otherwise meet a velocity step).

/// One constant-acceleration segment.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    t0: f64,
    duration: f64,
    angle0: f64,
    speed0: f64,
    accel: f64,
}

/// Wheel command as a list of segments.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    segments: Vec<Segment>,
    /// Wheel speed at the constant part (rad/s).
    pub speed: f64,
    /// Travel each way (rad).
    pub travel: f64,
}

/// Which part of the rig manoeuvre a time falls in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Still, at start, between the strokes or at the end.
    Hold,
    /// Turning clockwise (angle decreasing, steering right) at constant speed.
    Clockwise,
    /// Turning anticlockwise at constant speed.
    Anticlockwise,
    /// Accelerating or braking.
    Blend,
}

impl Profile {
    /// Rig manoeuvre: `hold` s still, `travel` rad clockwise at `speed` rad/s (blends of
    /// `blend` s), `hold` s still, back, `hold` s still.
    pub fn rig(speed: f64, travel: f64, hold: f64, blend: f64) -> Self {
        let accel = speed / blend;
        let cruise = travel / speed - blend;
        let mut segments = Vec::new();
        let mut t = 0.0;
        let mut angle = 0.0;
        let mut push = |t: &mut f64, angle: &mut f64, duration: f64, speed0: f64, accel: f64| {
            segments.push(Segment {
                t0: *t,
                duration,
                angle0: *angle,
                speed0,
                accel,
            });
            *t += duration;
            *angle += speed0 * duration + 0.5 * accel * duration * duration;
        };
        for dir in [-1.0, 1.0] {
            push(&mut t, &mut angle, hold, 0.0, 0.0);
            push(&mut t, &mut angle, blend, 0.0, dir * accel);
            push(&mut t, &mut angle, cruise, dir * speed, 0.0);
            push(&mut t, &mut angle, blend, dir * speed, -dir * accel);
        }
        push(&mut t, &mut angle, hold, 0.0, 0.0);
        Self {
            segments,
            speed,
            travel,
        }
    }

    /// The wheel held still at 0 for `duration` s (closed-centre checks).
    pub fn still(duration: f64) -> Self {
        Self {
            segments: vec![Segment {
                t0: 0.0,
                duration,
                angle0: 0.0,
                speed0: 0.0,
                accel: 0.0,
            }],
            speed: 0.0,
            travel: 0.0,
        }
    }

    /// A command through knots `(t, angle rad, speed rad/s)` (times increasing from the first
    /// knot's time): each interval is two constant-acceleration halves that meet the angle and
    /// speed at both ends, so the command is C¹ and passes through every knot. Used to drive
    /// the rig by a measured steering-wheel angle (issue 8). [`Profile::phase`] and
    /// [`Profile::averaging_window`] describe the rig manoeuvre only and mean nothing here.
    pub fn through_knots(knots: &[(f64, f64, f64)]) -> Self {
        let mut segments = Vec::with_capacity(2 * knots.len());
        for w in knots.windows(2) {
            let ((t0, a0, w0), (t1, a1, w1)) = (w[0], w[1]);
            let h = t1 - t0;
            // halves of h/2 with accelerations g1, g2: speed w0 + (g1 + g2) h/2 = w1 and angle
            // a0 + w0 h + (3 g1 + g2) h²/8 = a1
            let sum = 2.0 * (w1 - w0) / h;
            let g1 = (8.0 * (a1 - a0 - w0 * h) / (h * h) - sum) / 2.0;
            let g2 = sum - g1;
            segments.push(Segment {
                t0,
                duration: 0.5 * h,
                angle0: a0,
                speed0: w0,
                accel: g1,
            });
            let wm = w0 + g1 * 0.5 * h;
            segments.push(Segment {
                t0: t0 + 0.5 * h,
                duration: 0.5 * h,
                angle0: a0 + w0 * 0.5 * h + g1 * h * h / 8.0,
                speed0: wm,
                accel: g2,
            });
        }
        if segments.is_empty() {
            let (t0, a0, _) = knots.first().copied().unwrap_or((0.0, 0.0, 0.0));
            segments.push(Segment {
                t0,
                duration: 0.0,
                angle0: a0,
                speed0: 0.0,
                accel: 0.0,
            });
        }
        let a_first = knots.first().map_or(0.0, |k| k.1);
        Self {
            segments,
            speed: knots.iter().map(|k| k.2.abs()).fold(0.0, f64::max),
            travel: knots
                .iter()
                .map(|k| (k.1 - a_first).abs())
                .fold(0.0, f64::max),
        }
    }

    /// End time (s).
    pub fn duration(&self) -> f64 {
        let s = self.segments.last().unwrap();
        s.t0 + s.duration
    }

    /// Segment boundaries (s): the solver stops there.
    pub fn breakpoints(&self) -> Vec<f64> {
        self.segments
            .iter()
            .skip(1)
            .map(|s| s.t0)
            .chain([self.duration()])
            .collect()
    }

    fn segment(&self, t: f64) -> (usize, &Segment) {
        let n = self.segments.len();
        // the segment k holds t when t0(k) ≤ t < t0(k + 1); the first one also holds what
        // comes before, the last one what comes after
        let holds = |k: usize| {
            (k == 0 || self.segments[k].t0 <= t) && (k + 1 == n || t < self.segments[k + 1].t0)
        };
        // A measured run's profile has a segment per sample (60 000 for a 1 rpm run), and the
        // binary search over them was 14 % of its simulation: on a near-uniform grid the
        // proportional guess is the segment or a neighbour of it.
        let (first, last) = (self.segments[0].t0, self.segments[n - 1].t0);
        let guess = if last > first && t.is_finite() {
            (((t - first) / (last - first)) * (n - 1) as f64).clamp(0.0, (n - 1) as f64) as usize
        } else {
            0
        };
        let k = [guess, guess + 1, guess.saturating_sub(1)]
            .into_iter()
            .find(|&k| k < n && holds(k))
            .unwrap_or_else(|| {
                self.segments
                    .partition_point(|s| s.t0 <= t)
                    .saturating_sub(1)
            });
        (k, &self.segments[k])
    }

    /// Commanded (angle rad, speed rad/s) at time t.
    pub fn command(&self, t: f64) -> (f64, f64) {
        let (_, s) = self.segment(t);
        let dt = (t - s.t0).min(s.duration);
        (
            s.angle0 + s.speed0 * dt + 0.5 * s.accel * dt * dt,
            s.speed0 + s.accel * dt,
        )
    }

    /// Phase at time t.
    pub fn phase(&self, t: f64) -> Phase {
        let (k, s) = self.segment(t.min(self.duration()));
        match k % 4 {
            0 => Phase::Hold,
            2 if s.speed0 < 0.0 => Phase::Clockwise,
            2 => Phase::Anticlockwise,
            _ => Phase::Blend,
        }
    }

    /// Time window (s) of the middle 80 % of the constant-speed part of stroke `k` (0 = CW).
    pub fn averaging_window(&self, k: usize) -> (f64, f64) {
        let s = &self.segments[4 * k + 2];
        (s.t0 + 0.1 * s.duration, s.t0 + 0.9 * s.duration)
    }

    /// End of stroke `k` including its following hold (s).
    pub fn stroke_end(&self, k: usize) -> f64 {
        let s = &self.segments[4 * k + 4];
        s.t0 + s.duration
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn one_revolution_there_and_back() {
        let p = Profile::rig(TAU / 6.0, TAU, 0.2, 0.05); // 10 rpm
        assert!(
            (p.duration() - (12.0 + 0.1 + 0.6)).abs() < 1e-12,
            "{}",
            p.duration()
        );
        let mid = p.stroke_end(0) - 0.1;
        assert!((p.command(mid).0 + TAU).abs() < 1e-12);
        assert!(p.command(p.duration()).0.abs() < 1e-12);
        assert_eq!(p.phase(3.0), Phase::Clockwise);
        assert_eq!(p.phase(9.0), Phase::Anticlockwise);
        assert!((p.command(3.0).1 + TAU / 6.0).abs() < 1e-12);
    }
}
