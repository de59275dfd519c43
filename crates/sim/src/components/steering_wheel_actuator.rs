//! Steering-wheel actuator: a PID that chases the commanded wheel angle and reports the torque
//! it applies as the driver torque.
//!
//! ```text
//! e = θ_cmd − θ,   dI/dt = e,   T_driver = K_p e + K_i I + K_d (ω_cmd − ω)
//! ```
//! Ports: the steering-wheel flange (θ, ω; receives T_driver); input θ_cmd(t), ω_cmd(t).
//! Parameters: `K_p` (N·m/rad, default 120 ≈ J(2π·10 Hz)² for J = 0.03 kg·m², > 0), `K_i`
//! (N·m/(rad·s), default 1500, ≥ 0), `K_d` (N·m·s/rad, default 2.6 ≈ 2·0.7·(2π·10 Hz)·J, ≥ 0).

use crate::real::Real;

/// PID steering-wheel actuator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteeringWheelActuator {
    /// Proportional gain (N·m/rad).
    pub kp: f64,
    /// Integral gain (N·m/(rad·s)).
    pub ki: f64,
    /// Derivative gain (N·m·s/rad).
    pub kd: f64,
}

impl SteeringWheelActuator {
    /// Driver torque (N·m).
    #[inline]
    pub fn torque<T: Real>(&self, cmd: (f64, f64), angle: T, speed: T, integral: T) -> T {
        (-angle + cmd.0) * self.kp + integral * self.ki + (-speed + cmd.1) * self.kd
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pid_by_hand() {
        let a = SteeringWheelActuator {
            kp: 120.0,
            ki: 1500.0,
            kd: 2.6,
        };
        // e = 0.01 rad, I = 1e-3 rad·s, ω error 0.5 rad/s: 1.2 + 1.5 + 1.3 = 4.0 N·m
        let t: f64 = a.torque((1.01, 1.0), 1.0, 0.5, 1e-3);
        assert!((t - 4.0).abs() < 1e-12, "{t}");
    }
}
