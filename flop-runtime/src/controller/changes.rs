//! Changes while running: a new target, a moving reference, new parameters, a new
//! cost, G, input limits. Each is validated into a new set-up that is swapped in only
//! when every check passed (a rejected change leaves the controller exactly as it
//! was), recomputes only what the change reaches, and allocates nothing.

use nalgebra::{SMatrix, SVector};

use super::setup::{scalar_shift, InputReference, Operating, Tuning};
use super::FlopController;
use crate::error::FlopError;
use crate::linalg;
use crate::plant::{CostSpec, Plant, PlantParams};

impl<P: Plant<N, M>, const N: usize, const M: usize> FlopController<P, N, M> {
    /// A new target x_T. u_T becomes the input that holds it (`TargetNotEquilibrium`
    /// when no input does); a controller built [`with_input_reference`] keeps its
    /// given u_T, and its target need not be an equilibrium. A moving reference
    /// ([`FlopController::set_reference`]) becomes this fixed target. B, 𝒜 and the
    /// S-weighted law's matrices are re-made at the new target; the weights are not
    /// touched.
    ///
    /// [`with_input_reference`]: FlopController::with_input_reference
    pub fn set_target(&mut self, target: SVector<f64, N>) -> Result<(), FlopError> {
        let reference = match self.reference {
            InputReference::Given(u) => InputReference::Given(u),
            InputReference::Equilibrium | InputReference::Moving(_) => InputReference::Equilibrium,
        };
        self.retarget(target, reference)
    }

    /// A new target with the input that goes with it, for a user who knows u_T (a
    /// target held by an input the plant's model does not show, or a reference whose
    /// feed-forward is computed elsewhere): the target need not be an equilibrium.
    pub fn set_target_and_input(
        &mut self,
        target: SVector<f64, N>,
        input: SVector<f64, M>,
    ) -> Result<(), FlopError> {
        self.retarget(target, InputReference::Given(input))
    }

    /// A moving reference: the target x_T and its rate ẋ_T now. u_T becomes the
    /// feed-forward u = B⁺(ẋ_T − φ(x_T) − C), the input that makes the plant move with
    /// the reference (`docs/theory.md` §16), and the S-weighted law weighs the rate
    /// error ẋ − ẋ_T. Returns |B u + φ(x_T) + C − ẋ_T|, the part of the rate no input
    /// gives: 0 for a reference the plant can follow, such as one whose velocity states
    /// are the derivatives of its position states.
    pub fn set_reference(
        &mut self,
        target: SVector<f64, N>,
        rate: SVector<f64, N>,
    ) -> Result<f64, FlopError> {
        self.retarget(target, InputReference::Moving(rate))?;
        Ok(self.point.reference_residual)
    }

    /// The operating point at `target` with `reference`, swapped in when valid.
    pub(super) fn retarget(
        &mut self,
        target: SVector<f64, N>,
        reference: InputReference<N, M>,
    ) -> Result<(), FlopError> {
        let mut cost = self.cost;
        cost.target = target;
        self.point = Operating::new(
            &self.plant,
            &cost,
            &self.tuning,
            self.linearisation,
            &reference,
        )?;
        self.cost = cost;
        self.reference = reference;
        Ok(())
    }

    /// A new cost: Q, S, R, Δτ and the target together, checked as
    /// [`FlopController::new`] checks them. G becomes −I/Δτ of the new cost (a G set by
    /// [`FlopController::set_g`], such as the LQR-matched one, depends on the old
    /// weights: set it again). The law follows the new cost (eq 97 when S ≠ 0).
    ///
    /// What the change leaves alone is not re-made: the weights equal to the current
    /// ones are not checked again (R⁻¹ kept with R), and with the target unchanged
    /// u_T, B and 𝒜 are kept (`docs/performance.md`: a change of Q costs about a step).
    pub fn set_cost(&mut self, cost: CostSpec<N, M>) -> Result<(), FlopError> {
        let tuning = self.tuning.reweighted::<P>(&self.cost, &cost)?;
        let point = if cost.target == self.cost.target {
            self.point
                .reweighted::<P>(&self.cost, &cost, &tuning, self.linearisation)?
        } else {
            Operating::new(
                &self.plant,
                &cost,
                &tuning,
                self.linearisation,
                &self.reference,
            )?
        };
        (self.cost, self.tuning, self.point, self.custom_g) = (cost, tuning, point, None);
        Ok(())
    }

    /// Replaces G = −I/Δτ by another matrix (for example the LQR-matched G). It must
    /// be finite.
    pub fn set_g(&mut self, g: SMatrix<f64, N, N>) -> Result<(), FlopError> {
        if !linalg::all_finite(&g) {
            return Err(FlopError::NonFiniteSetting { what: "G" });
        }
        self.tuning.g = g;
        self.tuning.g_shift = scalar_shift(&g);
        self.custom_g = Some(g);
        Ok(())
    }

    /// Clamps every input the controller returns to [`lower`, `upper`] (±inf for no
    /// limit), as the actuators will. Each interval must hold a finite input: lower ≤
    /// upper, lower < +inf and upper > −inf, no NaN. The clamped input is also the last
    /// input: the input-penalty law's warm start and the point
    /// [`InputLinearisation::EveryStep`](super::InputLinearisation::EveryStep)
    /// re-linearises at, which should be the input the plant really gets.
    pub fn set_input_limits(
        &mut self,
        lower: SVector<f64, M>,
        upper: SVector<f64, M>,
    ) -> Result<(), FlopError> {
        let holds_a_number =
            |lo: f64, hi: f64| lo <= hi && lo < f64::INFINITY && hi > f64::NEG_INFINITY;
        if let Some(index) = (0..M).find(|&i| !holds_a_number(lower[i], upper[i])) {
            return Err(FlopError::InvalidInputLimits {
                index,
                lower: lower[index],
                upper: upper[index],
            });
        }
        self.input_limits = Some((lower, upper));
        Ok(())
    }

    /// Scales the inputs marked in `inputs` down, together, to the norm `radius` when
    /// their norm exceeds it, keeping their direction: the bound of an actuator whose
    /// limit is a magnitude, such as a force of any direction up to a strength (the MRI
    /// coils' gradient force). Applied before the box of
    /// [`set_input_limits`](Self::set_input_limits), if both are set. The radius must be
    /// finite (else `NonFiniteSetting`) and ≥ 0 (else `SettingOutOfRange`).
    pub fn set_input_norm_limit(
        &mut self,
        inputs: [bool; M],
        radius: f64,
    ) -> Result<(), FlopError> {
        crate::validate::check_scalar(
            radius,
            "the input norm limit's radius",
            "it must be ≥ 0",
            |r| r >= 0.0,
        )?;
        self.input_norm_limit = Some((inputs, radius));
        Ok(())
    }

    /// Removes the input limits, the box and the norm bound.
    pub fn clear_input_limits(&mut self) {
        self.input_limits = None;
        self.input_norm_limit = None;
    }
}

impl<P, const N: usize, const M: usize> FlopController<P, N, M>
where
    P: Plant<N, M> + PlantParams,
{
    /// The plant's parameters.
    pub fn params(&self) -> &P::Params {
        self.plant.params()
    }

    /// New parameters for the controller's plant (an obstacle that moved, a mass that
    /// burnt off). Each must be finite (`NonFiniteParameter` names the first that is
    /// not). When a parameter the dynamics read changes, u_T, B, 𝒜 and the law's
    /// matrices are re-made at the target (and the change is refused, leaving the
    /// controller as it was, if the target is then no equilibrium); a change of
    /// parameters only the penalties read ([`PlantParams::PARAM_IN_DYNAMICS`]) costs
    /// the copy and nothing else.
    pub fn set_params(&mut self, params: P::Params) -> Result<(), FlopError> {
        let count = P::PARAM_NAMES.len();
        check_params::<P>(&params)?;
        let old = *self.plant.params();
        let dynamics_changed = (0..count).any(|i| {
            P::PARAM_IN_DYNAMICS.get(i).copied().unwrap_or(true)
                && P::param(&old, i).map(f64::to_bits) != P::param(&params, i).map(f64::to_bits)
        });
        *self.plant.params_mut() = params;
        if !dynamics_changed {
            return Ok(());
        }
        match Operating::new(
            &self.plant,
            &self.cost,
            &self.tuning,
            self.linearisation,
            &self.reference,
        ) {
            Ok(point) => {
                self.point = point;
                Ok(())
            }
            Err(e) => {
                *self.plant.params_mut() = old;
                Err(e)
            }
        }
    }

    /// Changes the parameters in place, as [`FlopController::set_params`] does:
    /// `flop.update_params(|p| p.x_obstacle = 12.0)?`.
    pub fn update_params(&mut self, change: impl FnOnce(&mut P::Params)) -> Result<(), FlopError> {
        let mut params = *self.plant.params();
        change(&mut params);
        self.set_params(params)
    }
}

impl<P, const N: usize, const M: usize> FlopController<P, N, M>
where
    P: Plant<N, M> + PlantParams,
{
    /// Enters a phase ([`crate::phases`]): a new cost, an input reference (`None`: the
    /// input that holds the target) and optionally new parameters, all checked before
    /// any is applied. G becomes −I/Δτ of the cost.
    pub(crate) fn enter(
        &mut self,
        cost: &CostSpec<N, M>,
        input: Option<SVector<f64, M>>,
        params: Option<&P::Params>,
    ) -> Result<(), FlopError> {
        let old = *self.plant.params();
        if let Some(params) = params {
            check_params::<P>(params)?;
            *self.plant.params_mut() = *params;
        }
        let reference = input.map_or(InputReference::Equilibrium, InputReference::Given);
        let prepared = Tuning::new::<P>(cost, None).and_then(|tuning| {
            Operating::new(&self.plant, cost, &tuning, self.linearisation, &reference)
                .map(|point| (tuning, point))
        });
        match prepared {
            Ok((tuning, point)) => {
                (self.cost, self.tuning, self.point) = (*cost, tuning, point);
                (self.reference, self.custom_g) = (reference, None);
                Ok(())
            }
            Err(e) => {
                *self.plant.params_mut() = old;
                Err(e)
            }
        }
    }
}

/// `NonFiniteParameter` for the first parameter of `params` that is not finite.
fn check_params<P: PlantParams>(params: &P::Params) -> Result<(), FlopError> {
    for (i, name) in P::PARAM_NAMES.iter().enumerate() {
        if let Some(value) = P::param(params, i).filter(|v| !v.is_finite()) {
            return Err(FlopError::NonFiniteParameter { name, value });
        }
    }
    Ok(())
}
