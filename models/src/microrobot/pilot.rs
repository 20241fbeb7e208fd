//! FLOP steering the micro-robot along a reference (thesis §6.4): the law re-linearised
//! every step about the current state and the last force (eq 149-150), the force's norm
//! bounded by [`FORCE_LIMIT`], the position weighted by Q and the attitude by the
//! direction penalty, whose target direction the pilot sets from the reference every
//! control period.

use flop_runtime::{
    Controller, CostSpec, FlopController, FlopError, InputLinearisation, Plant, Reference, SMatrix,
    SVector,
};

use super::{axis, pitch_yaw, quaternion, MicroRobot, FORCE_LIMIT, M, N};
use crate::microrobot::S;

/// FLOP's weights for the micro-robot.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields, default))]
pub struct Tuning {
    /// Q on each position error (per mm²).
    pub position: f64,
    /// Q on each body velocity (per (mm/s)²).
    pub velocity: f64,
    /// The direction penalty's weight, on |d − d_T|² (d the body's axis in the world).
    pub direction: f64,
    /// R on each force (per µN²).
    pub force: f64,
    /// Δτ (s).
    pub dtau: f64,
}

impl Default for Tuning {
    fn default() -> Self {
        Self {
            position: 1.0,
            velocity: 0.0,
            direction: 4.0,
            force: 0.02,
            dtau: 1.0,
        }
    }
}

impl Tuning {
    /// The cost of these weights (the target is the reference's, set every period).
    pub fn cost(&self) -> CostSpec<N, M> {
        let mut cost = MicroRobot::default_cost();
        let mut q = SVector::<f64, N>::zeros();
        for i in 0..3 {
            q[i] = self.position;
            q[7 + i] = self.velocity;
        }
        cost.q = SMatrix::from_diagonal(&q);
        cost.r = SMatrix::from_diagonal(&SVector::repeat(self.force));
        cost.dtau = self.dtau;
        cost
    }

    /// Checks every weight finite and ≥ 0, R and Δτ finite and > 0, each fault named by
    /// its key.
    pub fn check_settings(&self) -> Result<(), crate::checks::BadSetting> {
        use crate::checks::{non_negative, positive};
        non_negative("position", self.position)?;
        non_negative("velocity", self.velocity)?;
        non_negative("direction", self.direction)?;
        positive("force", self.force)?;
        positive("dtau", self.dtau)
    }

    /// `NonFiniteSetting` for a non-finite weight, `SettingOutOfRange` (naming it)
    /// unless every weight is ≥ 0 and R and Δτ are > 0.
    pub fn check(&self) -> Result<(), FlopError> {
        // (value, what, whether 0 itself is allowed)
        let settings = [
            (self.position, "the micro-robot's position weight", true),
            (self.velocity, "the micro-robot's velocity weight", true),
            (self.direction, "the micro-robot's direction weight", true),
            (self.force, "the micro-robot's force weight R", false),
            (self.dtau, "the micro-robot's dtau", false),
        ];
        for (value, what, zero_allowed) in settings {
            if !value.is_finite() {
                return Err(FlopError::NonFiniteSetting { what });
            }
            let (ok, allowed) = if zero_allowed {
                (value >= 0.0, "it must be ≥ 0")
            } else {
                (value > 0.0, "it must be > 0")
            };
            if !ok {
                return Err(FlopError::SettingOutOfRange {
                    what,
                    value,
                    allowed,
                });
            }
        }
        Ok(())
    }
}

/// FLOP following `reference`: every control period the reference is sampled, its
/// attitude (or, with `along_path`, the direction of its velocity) becomes the
/// direction penalty's target, and the controller is re-targeted with the
/// feed-forward of the reference's rate. Along a path, where the reference does not
/// move (before the path starts, after it ends) the direction held is the last one it
/// moved in, or [`Pilot::held`] as set before the start.
#[derive(Clone, Debug)]
pub struct Pilot<R> {
    /// The controller.
    pub flop: FlopController<MicroRobot, N, M>,
    /// The reference.
    pub reference: R,
    /// Point the nose along the reference's velocity where it moves (a path), rather
    /// than at the reference's own attitude (waypoints).
    pub along_path: bool,
    /// Along a path, the direction the nose is held in where the reference stands
    /// still: the path's last direction of motion (set it to the start's before a path
    /// that begins at rest).
    pub held: Option<[f64; 3]>,
}

impl<R: Reference<N>> Pilot<R> {
    /// FLOP for `plant` (the controller's model) with `tuning`, following `reference`.
    pub fn new(
        plant: MicroRobot,
        tuning: &Tuning,
        reference: R,
        along_path: bool,
    ) -> Result<Self, FlopError> {
        tuning.check()?;
        let mut plant = plant;
        plant.params.w_dir = tuning.direction;
        let mut flop = FlopController::with_input_reference(
            plant,
            tuning.cost(),
            InputLinearisation::EveryStep,
            SVector::zeros(),
        )?;
        flop.set_input_norm_limit([true; M], FORCE_LIMIT)?;
        Ok(Self {
            flop,
            reference,
            along_path,
            held: None,
        })
    }
}

impl<R: Reference<N>> Controller<N, M> for Pilot<R> {
    type Error = FlopError;

    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        let (mut target, mut rate) = self.reference.sample(t, x);
        let heading = rate.fixed_rows::<3>(0).into_owned();
        if self.along_path && heading.norm() > 1e-9 {
            self.held = Some([heading[0], heading[1], heading[2]]);
        }
        if let (true, Some(direction)) = (self.along_path, self.held) {
            let (pitch, yaw) = pitch_yaw(direction);
            let q = quaternion(0.0, pitch, yaw);
            target.fixed_rows_mut::<4>(S.q0).copy_from_slice(&q);
        }
        // The attitude's target rate is not the plant's to follow through Q (its weight
        // is 0): the direction penalty carries the attitude.
        rate.fixed_rows_mut::<4>(S.q0).fill(0.0);
        let d = axis([target[S.q0], target[S.q1], target[S.q2], target[S.q3]]);
        self.flop
            .update_params(|p| (p.dxt, p.dyt, p.dzt) = (d[0], d[1], d[2]))?;
        self.flop.set_reference(target, rate)?;
        self.flop.control(x)
    }

    fn phase(&self) -> usize {
        self.reference.index()
    }

    fn penalty_terms(&self) -> &'static [&'static str] {
        self.flop.penalty_terms()
    }

    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        self.flop.penalty_term_values(x, values)
    }
}
