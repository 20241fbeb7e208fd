//! State estimation from the generated plant: an extended Kalman filter whose
//! prediction uses the plant's own f(x, u) and its compile-time Jacobian ∂f/∂x, the
//! same derivatives the controller uses, so that there is no second model to keep in
//! step with the first.
//!
//! [`Ekf::predict`] carries the estimate x̂ and its covariance P over a step of `dt`
//! under a held input u: x̂ by the classical Runge-Kutta method on ẋ = f(x, u) (in
//! `substeps` steps), P by the transition Φ = exp(F dt) of F = ∂f/∂x at (x̂, u)
//! ([`crate::linalg::expm`]), P ← Φ P Φᵀ + Q_d,
//! with the process noise of spectral density Q_c integrated over the step to third
//! order, Q_d = Q_c dt + (F Q_c + Q_c Fᵀ) dt²/2 + (F² Q_c + 2 F Q_c Fᵀ + Q_c Fᵀ²) dt³/6
//! (the expansion of ∫₀^dt e^{Fs} Q_c e^{Fᵀs} ds; `docs/theory.md` §18).
//!
//! [`Ekf::update`] fuses one reading of any [`Measurement`]: z ≈ h(x̂) with Jacobian H,
//! the innovation y = z − h(x̂) (angle components wrapped into [−π, π)), S = H P Hᵀ + R,
//! the gain K = P Hᵀ S⁻¹ (S by Cholesky), x̂ ← x̂ + K y and the Joseph form
//! P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ, which keeps P symmetric positive semi-definite
//! in floating point. It returns the normalised innovation squared yᵀ S⁻¹ y, the
//! filter's consistency check (χ² with K degrees of freedom when the models are right),
//! and refuses a reading beyond an optional gate.
//!
//! Measurements that read the state's rates (an accelerometer reads u̇ − v ω) get f and
//! F at (x̂, u) from the plant too ([`Rates`]): [`StateMeasurement`] reads states,
//! [`LinearMeasurement`] z = C x + D ẋ.
//!
//! Nothing allocates; a step that fails (a non-finite input, reading or model value,
//! an innovation covariance that is not positive definite) leaves the filter as it was.

use nalgebra::{SMatrix, SVector};

use crate::angles::wrap_angle;
use crate::error::FlopError;
#[allow(unused_imports)]
use crate::math::Real as _;
use crate::plant::Plant;

/// The most Runge-Kutta steps an [`Ekf`] takes per prediction ([`Ekf::with_substeps`]):
/// a prediction's cost is bounded, and a step that needs more is a filter period too
/// long for the plant.
pub const MAX_SUBSTEPS: usize = 10_000;

/// Why the filter refused a step, a reading or its set-up.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EstimatorError {
    /// A time step that is not a finite number > 0.
    #[error("the prediction step must be finite and > 0, got {0:e}")]
    BadStep(f64),
    /// The number of Runge-Kutta steps per prediction must be at least 1.
    #[error("the prediction needs at least one Runge-Kutta step per call")]
    NoSubsteps,
    /// The gate of [`Ekf::with_gate`] is NaN or negative, so that it would reject every
    /// reading.
    #[error(
        "the filter's gate must be a number ≥ 0 (a χ² quantile of the reading's size), got {0}"
    )]
    BadGate(f64),
    /// More Runge-Kutta steps per prediction than [`MAX_SUBSTEPS`].
    #[error("the prediction takes at most {MAX_SUBSTEPS} Runge-Kutta steps per call, got {0}; lengthen the filter's period instead")]
    TooManySubsteps(usize),
    /// The input holds NaN or an infinity at this entry.
    #[error("the input's entry {0} is not finite")]
    NonFiniteInput(usize),
    /// The reading holds NaN or an infinity at this entry.
    #[error("the reading's entry {0} is not finite")]
    NonFiniteReading(usize),
    /// The prediction made a non-finite estimate or covariance (the plant's f or ∂f/∂x
    /// is not finite at the estimate, or the step is too long for the dynamics).
    #[error("the prediction from the estimate is not finite ({what}): the plant's f or ∂f/∂x at the estimate, or a step too long for its dynamics")]
    NonFinitePrediction {
        /// What was not finite: "f", "the Jacobian", "the estimate" or "the covariance".
        what: &'static str,
    },
    /// H P Hᵀ + R is not positive definite: the reading's noise R is too small for the
    /// covariance's conditioning, or the covariance has lost definiteness.
    #[error("the innovation covariance H P Hᵀ + R is not positive definite: give the reading a larger noise R")]
    InnovationNotPositiveDefinite,
    /// The reading is further from the prediction than the gate allows.
    #[error("the reading is rejected: its normalised innovation squared {nis:.3} exceeds the gate {gate}")]
    Gated {
        /// yᵀ S⁻¹ y.
        nis: f64,
        /// The gate.
        gate: f64,
    },
    /// The reading is so far from the prediction that its normalised innovation squared
    /// yᵀ S⁻¹ y overflows an f64 (a reading in the wrong units, or a sensor fault):
    /// the filter cannot weigh it, and an update would carry the overflow into the
    /// estimate.
    #[error("the reading is too far from the estimate to weigh (its normalised innovation squared overflows; the largest residual is {residual:e} at entry {index}): check the reading's units")]
    InnovationOverflow {
        /// The entry of the largest residual.
        index: usize,
        /// That residual.
        residual: f64,
    },
    /// A covariance or noise matrix is not finite, symmetric and positive semi-definite
    /// (a reading's noise: positive definite).
    #[error("invalid {matrix}: {reason}")]
    BadCovariance {
        /// Which matrix.
        matrix: &'static str,
        /// What is wrong with it.
        reason: FlopError,
    },
    /// A state index out of range.
    #[error("a measurement reads state {index}, and the plant has {states}")]
    BadIndex {
        /// The index given.
        index: usize,
        /// The number of states.
        states: usize,
    },
}

/// f(x̂, u) and F = ∂f/∂x at the estimate and the last input, for the measurements that
/// read rates ([`Measurement::READS_RATES`]); zeros for the others, which never look.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rates<const N: usize> {
    /// ẋ = f(x̂, u).
    pub f: SVector<f64, N>,
    /// ∂f/∂x at (x̂, u): Φ(x̂) + ∂(h(x̂) u)/∂x, the plant's generated Jacobian.
    pub jacobian: SMatrix<f64, N, N>,
}

/// A sensor's model: what it reads at a state, z = h(x) + noise, with the Jacobian of
/// h and the noise's covariance R.
pub trait Measurement<const N: usize, const K: usize> {
    /// Whether [`Measurement::expected`] reads `rates` (f and ∂f/∂x at the estimate,
    /// which the filter then evaluates).
    const READS_RATES: bool = false;
    /// h(x) and ∂h/∂x at the estimate `x`; `rates` holds f and ∂f/∂x there when
    /// [`Measurement::READS_RATES`].
    fn expected(
        &self,
        x: &SVector<f64, N>,
        rates: &Rates<N>,
    ) -> (SVector<f64, K>, SMatrix<f64, K, N>);
    /// R, the reading's noise covariance (symmetric positive definite).
    fn noise(&self) -> &SMatrix<f64, K, K>;
    /// Which components are angles, whose innovation is wrapped into [−π, π).
    fn angles(&self) -> [bool; K] {
        [false; K]
    }
}

/// A sensor that reads K of the states, each with its own noise: GPS position, wheel
/// encoders, a gyroscope reading a yaw-rate state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateMeasurement<const N: usize, const K: usize> {
    indices: [usize; K],
    noise: SMatrix<f64, K, K>,
    angles: [bool; K],
}

impl<const N: usize, const K: usize> StateMeasurement<N, K> {
    /// Reads the states `indices`, with independent noise of standard deviations
    /// `std_devs` (finite, > 0); a state that is an angle of `P` is compared modulo a
    /// turn. The sizes follow from the plant and the arrays: name the plant alone,
    /// `StateMeasurement::new::<Arm, _>([0, 1], [1e-3, 1e-3])`.
    pub fn new<P: Plant<N, M>, const M: usize>(
        indices: [usize; K],
        std_devs: [f64; K],
    ) -> Result<Self, EstimatorError> {
        let mut noise = SMatrix::<f64, K, K>::zeros();
        let mut angles = [false; K];
        for k in 0..K {
            if indices[k] >= N {
                return Err(EstimatorError::BadIndex {
                    index: indices[k],
                    states: N,
                });
            }
            let s = std_devs[k];
            crate::validate::check_scalar(
                s,
                "a standard deviation",
                "it must be > 0, with a square that is a finite f64",
                |s| s > 0.0 && (s * s).is_finite(),
            )
            .map_err(|reason| EstimatorError::BadCovariance {
                matrix: "a reading's noise",
                reason,
            })?;
            noise[(k, k)] = s * s;
            angles[k] = P::ANGLE_STATES[indices[k]];
        }
        Ok(StateMeasurement {
            indices,
            noise,
            angles,
        })
    }

    /// The states it reads.
    pub fn indices(&self) -> &[usize; K] {
        &self.indices
    }
}

impl<const N: usize, const K: usize> Measurement<N, K> for StateMeasurement<N, K> {
    fn expected(&self, x: &SVector<f64, N>, _: &Rates<N>) -> (SVector<f64, K>, SMatrix<f64, K, N>) {
        let z = SVector::<f64, K>::from_fn(|k, _| x[self.indices[k]]);
        let h = SMatrix::<f64, K, N>::from_fn(|k, j| f64::from(j == self.indices[k]));
        (z, h)
    }
    fn noise(&self) -> &SMatrix<f64, K, K> {
        &self.noise
    }
    fn angles(&self) -> [bool; K] {
        self.angles
    }
}

/// A sensor reading a linear combination of states and rates, z = C x + D ẋ, with
/// ẋ = f(x, u) from the plant: H = C + D ∂f/∂x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearMeasurement<const N: usize, const K: usize> {
    /// C.
    pub c: SMatrix<f64, K, N>,
    /// D.
    pub d: SMatrix<f64, K, N>,
    noise: SMatrix<f64, K, K>,
}

impl<const N: usize, const K: usize> LinearMeasurement<N, K> {
    /// z = C x + D ẋ with noise covariance `noise` (symmetric positive definite).
    pub fn new(
        c: SMatrix<f64, K, N>,
        d: SMatrix<f64, K, N>,
        noise: SMatrix<f64, K, K>,
    ) -> Result<Self, EstimatorError> {
        if !(crate::linalg::all_finite(&c) && crate::linalg::all_finite(&d)) {
            return Err(EstimatorError::BadCovariance {
                matrix: "C or D of a linear reading",
                reason: FlopError::NonFiniteSetting { what: "C or D" },
            });
        }
        check_reading_noise(&noise)?;
        Ok(LinearMeasurement { c, d, noise })
    }
}

impl<const N: usize, const K: usize> Measurement<N, K> for LinearMeasurement<N, K> {
    const READS_RATES: bool = true;
    fn expected(
        &self,
        x: &SVector<f64, N>,
        rates: &Rates<N>,
    ) -> (SVector<f64, K>, SMatrix<f64, K, N>) {
        (
            self.c * x + self.d * rates.f,
            self.c + self.d * rates.jacobian,
        )
    }
    fn noise(&self) -> &SMatrix<f64, K, K> {
        &self.noise
    }
}

/// What one reading did: its innovation and the normalised innovation squared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Innovation<const K: usize> {
    /// y = z − h(x̂), angle components wrapped.
    pub residual: SVector<f64, K>,
    /// yᵀ S⁻¹ y: χ²-distributed with K degrees of freedom for a consistent filter.
    pub nis: f64,
}

/// The extended Kalman filter of a generated plant `P`; see the module doc.
#[derive(Clone, Debug)]
pub struct Ekf<P, const N: usize, const M: usize> {
    plant: P,
    estimate: SVector<f64, N>,
    covariance: SMatrix<f64, N, N>,
    process_noise: SMatrix<f64, N, N>,
    input: SVector<f64, M>,
    substeps: usize,
    gate: Option<f64>,
}

/// Checks that a covariance is finite, symmetric and positive semi-definite.
fn check_covariance<const K: usize>(
    m: &SMatrix<f64, K, K>,
    matrix: &'static str,
) -> Result<(), EstimatorError> {
    let bad = |reason| EstimatorError::BadCovariance { matrix, reason };
    if !crate::linalg::all_finite(m) {
        return Err(bad(FlopError::NonFiniteSetting { what: matrix }));
    }
    crate::validate::check_semidefinite(m, matrix).map_err(bad)
}

/// A reading's noise: finite, symmetric and positive definite.
fn check_reading_noise<const K: usize>(r: &SMatrix<f64, K, K>) -> Result<(), EstimatorError> {
    check_covariance(r, "a reading's noise R")?;
    if crate::linalg::spd_inverse(r).is_none() {
        return Err(EstimatorError::BadCovariance {
            matrix: "a reading's noise R",
            reason: FlopError::NotPositiveDefinite,
        });
    }
    Ok(())
}

/// The index of the first non-finite entry, if any.
fn first_non_finite<const K: usize>(v: &SVector<f64, K>) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

impl<P: Plant<N, M>, const N: usize, const M: usize> Ekf<P, N, M> {
    /// A filter for `plant` starting at the estimate `estimate` with covariance
    /// `covariance`, under process noise of spectral density `process_noise` (Q_c, per
    /// second: the covariance a step of dt adds is about Q_c dt). Both matrices must be
    /// finite, symmetric and positive semi-definite.
    pub fn new(
        plant: P,
        estimate: SVector<f64, N>,
        covariance: SMatrix<f64, N, N>,
        process_noise: SMatrix<f64, N, N>,
    ) -> Result<Self, EstimatorError> {
        if let Some(i) = first_non_finite(&estimate) {
            return Err(EstimatorError::BadCovariance {
                matrix: "the initial estimate",
                reason: FlopError::NonFiniteState {
                    index: i,
                    value: estimate[i],
                },
            });
        }
        check_covariance(&covariance, "the initial covariance P")?;
        check_covariance(&process_noise, "the process noise Q_c")?;
        Ok(Ekf {
            plant,
            estimate,
            covariance,
            process_noise,
            input: SVector::zeros(),
            substeps: 1,
            gate: None,
        })
    }

    /// Integrates the mean with `substeps` Runge-Kutta steps per prediction (1 by
    /// default; more for a step long against the plant's fastest dynamics).
    pub fn with_substeps(mut self, substeps: usize) -> Result<Self, EstimatorError> {
        if substeps == 0 {
            return Err(EstimatorError::NoSubsteps);
        }
        if substeps > MAX_SUBSTEPS {
            return Err(EstimatorError::TooManySubsteps(substeps));
        }
        self.substeps = substeps;
        Ok(self)
    }

    /// Rejects readings whose normalised innovation squared exceeds `gate` (a χ²
    /// quantile: 9.21 is 99 % for two components); `None` accepts every reading. A gate
    /// that is NaN or negative makes every update an [`EstimatorError::BadGate`].
    pub fn with_gate(mut self, gate: Option<f64>) -> Self {
        self.gate = gate;
        self
    }

    /// The estimate x̂.
    pub fn estimate(&self) -> &SVector<f64, N> {
        &self.estimate
    }

    /// Its covariance P.
    pub fn covariance(&self) -> &SMatrix<f64, N, N> {
        &self.covariance
    }

    /// The plant the filter predicts with.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The plant, to change its parameters (a mass that burns off): the next prediction
    /// uses them.
    pub fn plant_mut(&mut self) -> &mut P {
        &mut self.plant
    }

    /// The input of the last prediction, at which rate-reading measurements are
    /// evaluated.
    pub fn input(&self) -> &SVector<f64, M> {
        &self.input
    }

    /// Starts again from `estimate` with `covariance` (checked as in [`Ekf::new`]).
    pub fn reset(
        &mut self,
        estimate: SVector<f64, N>,
        covariance: SMatrix<f64, N, N>,
    ) -> Result<(), EstimatorError> {
        if let Some(i) = first_non_finite(&estimate) {
            return Err(EstimatorError::BadCovariance {
                matrix: "the estimate",
                reason: FlopError::NonFiniteState {
                    index: i,
                    value: estimate[i],
                },
            });
        }
        check_covariance(&covariance, "the covariance P")?;
        self.estimate = estimate;
        self.covariance = covariance;
        Ok(())
    }

    /// Carries the estimate and its covariance over `dt` seconds under the held input
    /// `input`; see the module doc. On error the filter is unchanged.
    pub fn predict(&mut self, input: &SVector<f64, M>, dt: f64) -> Result<(), EstimatorError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(EstimatorError::BadStep(dt));
        }
        if let Some(i) = first_non_finite(input) {
            return Err(EstimatorError::NonFiniteInput(i));
        }
        let x = self.estimate;
        let jacobian = self.plant.fused_relinearised(&x, input).phi_jacobian;
        if !crate::linalg::all_finite(&jacobian) {
            return Err(EstimatorError::NonFinitePrediction {
                what: "the Jacobian",
            });
        }
        let transition =
            crate::linalg::expm(&(jacobian * dt)).ok_or(EstimatorError::NonFinitePrediction {
                what: "the transition exp(F dt)",
            })?;
        let h = dt / self.substeps as f64;
        let mut next = x;
        for _ in 0..self.substeps {
            next = rk4(&self.plant, h, &next, input);
        }
        let qc = &self.process_noise;
        let fq = jacobian * qc;
        let ffq = jacobian * fq;
        let q_d = qc * dt
            + (fq + fq.transpose()) * (dt * dt / 2.0)
            + (ffq + ffq.transpose() + fq * jacobian.transpose() * 2.0) * (dt * dt * dt / 6.0);
        let p = transition * self.covariance * transition.transpose() + q_d;
        let p = (p + p.transpose()) * 0.5;
        if first_non_finite(&next).is_some() {
            return Err(EstimatorError::NonFinitePrediction {
                what: "the estimate",
            });
        }
        if !crate::linalg::all_finite(&p) {
            return Err(EstimatorError::NonFinitePrediction {
                what: "the covariance",
            });
        }
        self.estimate = next;
        self.covariance = p;
        self.input = *input;
        Ok(())
    }

    /// Fuses one reading `z` of `sensor`; see the module doc. Returns the innovation
    /// and its normalised square; on error (or a gated reading) the filter is
    /// unchanged.
    pub fn update<S: Measurement<N, K>, const K: usize>(
        &mut self,
        sensor: &S,
        z: &SVector<f64, K>,
    ) -> Result<Innovation<K>, EstimatorError> {
        if let Some(i) = first_non_finite(z) {
            return Err(EstimatorError::NonFiniteReading(i));
        }
        let x = self.estimate;
        let rates = if S::READS_RATES {
            Rates {
                f: self.plant.dynamics(&x, &self.input),
                jacobian: self.plant.fused_relinearised(&x, &self.input).phi_jacobian,
            }
        } else {
            Rates {
                f: SVector::zeros(),
                jacobian: SMatrix::zeros(),
            }
        };
        let (expected, h) = sensor.expected(&x, &rates);
        let angles = sensor.angles();
        let mut residual = z - expected;
        for k in 0..K {
            if angles[k] {
                residual[k] = wrap_angle(residual[k]);
            }
        }
        if first_non_finite(&residual).is_some() || !crate::linalg::all_finite(&h) {
            return Err(EstimatorError::NonFinitePrediction {
                what: "the reading's model at the estimate",
            });
        }
        let r = sensor.noise();
        let ph = self.covariance * h.transpose();
        let s = h * ph + r;
        let s = (s + s.transpose()) * 0.5;
        let s_inv =
            crate::linalg::spd_inverse(&s).ok_or(EstimatorError::InnovationNotPositiveDefinite)?;
        let nis = (residual.transpose() * s_inv * residual)[(0, 0)];
        if !nis.is_finite() {
            let index = residual.iamax();
            return Err(EstimatorError::InnovationOverflow {
                index,
                residual: residual[index],
            });
        }
        if let Some(gate) = self.gate {
            if !(gate >= 0.0) {
                return Err(EstimatorError::BadGate(gate));
            }
            if !(nis <= gate) {
                return Err(EstimatorError::Gated { nis, gate });
            }
        }
        let gain = ph * s_inv;
        let estimate = x + gain * residual;
        let i_kh = SMatrix::<f64, N, N>::identity() - gain * h;
        let p = i_kh * self.covariance * i_kh.transpose() + gain * r * gain.transpose();
        let p = (p + p.transpose()) * 0.5;
        if first_non_finite(&estimate).is_some() || !crate::linalg::all_finite(&p) {
            return Err(EstimatorError::NonFinitePrediction {
                what: "the updated estimate",
            });
        }
        self.estimate = estimate;
        self.covariance = p;
        Ok(Innovation { residual, nis })
    }
}

/// One classical Runge-Kutta step of ẋ = f(x, u) under a held u. (The simulator's
/// `sim::step` integrates the running cost beside the state and needs `std`; the filter
/// runs without it.)
fn rk4<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    h: f64,
    x: &SVector<f64, N>,
    u: &SVector<f64, M>,
) -> SVector<f64, N> {
    let k1 = plant.dynamics(x, u);
    let k2 = plant.dynamics(&(x + k1 * (h / 2.0)), u);
    let k3 = plant.dynamics(&(x + k2 * (h / 2.0)), u);
    let k4 = plant.dynamics(&(x + k3 * h), u);
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}
