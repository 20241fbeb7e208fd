//! The baseline a magnetic-steering engineer would fly the micro-robot with: a PD law on
//! the position with the holding force fed forward, the force's norm bounded as FLOP's
//! is ([`FORCE_LIMIT`]).
//!
//! MRI-driven and electromagnetic capsule steering is commonly closed with PID loops on
//! the position computed from imaging (Martel et al.'s MRI steering, Tamaz 2008, and
//! the PID controllers of most OctoMag-type systems), so this is the baseline the
//! thesis's FLOP competes with in practice. The integral term is left out: the holding
//! force is fed forward exactly (the model knows the net buoyancy), and the oil's
//! creeping flow makes the plant overdamped. The law commands a world-frame force and
//! leaves the attitude to the magnet's torque-free pull, as such controllers do; the
//! attitude errors it ends with are part of the comparison.
//!
//! F = F_hold ẑ + K_p (p_T − p) + K_d (v_T − v), |F| ≤ 36 µN,
//!
//! with p_T, v_T the reference's position and velocity (waypoints: the current
//! waypoint at rest; a Bézier path: its point and rate), and F_hold the net buoyancy
//! (`holding_force`, z down).

use flop_runtime::{Controller, FlopError, Reference, SVector};

use super::{holding_force, MicroRobot, FORCE_LIMIT, M, N};
use crate::microrobot::S;
use crate::rigid_bodies::rigid_body;

/// The PD law's gains.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields, default))]
pub struct PdGains {
    /// Force per position error (µN/mm).
    pub position: f64,
    /// Force per velocity error (µN per mm/s).
    pub velocity: f64,
}

impl Default for PdGains {
    /// 32 µN/mm and no velocity gain: of the position gains 8, 32, 64, 128 and 256
    /// µN/mm, 32 gives the least RMS error along the 3-D path behind the cameras (0.15
    /// mm; 64 is 0.11 mm with perfect state but amplifies the cameras' noise, and 256
    /// rings at 10 Hz), and every velocity gain tried (2 and 8 µN per mm/s) only slowed
    /// the plant, which the oil's creeping flow already makes overdamped
    /// (`docs/models/microrobot.md`). The force saturates beyond about 1 mm of error.
    fn default() -> Self {
        PdGains {
            position: 32.0,
            velocity: 0.0,
        }
    }
}

impl PdGains {
    /// Whether the gains are finite and ≥ 0, the position's > 0.
    pub fn is_sound(&self) -> bool {
        self.position.is_finite()
            && self.position > 0.0
            && self.velocity.is_finite()
            && self.velocity >= 0.0
    }
}

/// The PD law following `reference`.
#[derive(Clone, Debug)]
pub struct PdPilot<R> {
    /// The gains.
    pub gains: PdGains,
    /// The reference.
    pub reference: R,
    /// The holding force fed forward (µN, z down).
    pub hold: f64,
}

impl<R: Reference<N>> PdPilot<R> {
    /// The PD law for `plant` (whose net buoyancy it feeds forward).
    pub fn new(plant: &MicroRobot, gains: PdGains, reference: R) -> Self {
        Self {
            gains,
            reference,
            hold: holding_force(&plant.params),
        }
    }
}

impl<R: Reference<N>> Controller<N, M> for PdPilot<R> {
    type Error = FlopError;

    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(FlopError::NonFiniteState { index, value });
        }
        let (target, rate) = self.reference.sample(t, x);
        let (vx, vy, vz) =
            rigid_body::to_world(x[S.q0], x[S.q1], x[S.q2], x[S.q3], x[S.u], x[S.v], x[S.w]);
        let velocity = [vx, vy, vz];
        let mut force = SVector::<f64, M>::zeros();
        for i in 0..3 {
            force[i] = self.gains.position * (target[i] - x[i])
                + self.gains.velocity * (rate[i] - velocity[i]);
        }
        force[2] += self.hold;
        let norm = force.norm();
        if norm > FORCE_LIMIT {
            force *= FORCE_LIMIT / norm;
        }
        Ok(force)
    }

    fn phase(&self) -> usize {
        self.reference.index()
    }
}
