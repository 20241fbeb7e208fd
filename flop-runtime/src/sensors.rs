//! Emulated sensors and the closed loop that sees only them.
//!
//! A [`Sensor`] reads a [`Measurement`]'s h(x) of the true state, as a real one would:
//! at its own rate, late by its latency, with a constant bias, white Gaussian noise of
//! the measurement's covariance R (from a seeded generator, so a run is reproducible bit
//! for bit) and quantised to its resolution. The same `Measurement` is the estimator's
//! model of the sensor, so the two cannot disagree about what is read.
//!
//! [`Estimated`] is a controller that sees the plant only through its sensors: before
//! each step it predicts its [`Ekf`] over the time since the last one under the input it
//! gave, lets a closure poll the sensors with the true state (which only the sensors
//! see) and fuse their readings, then asks the inner controller for an input at the
//! estimate.
//!
//! Latency is emulated, not compensated: a reading taken at t − L is fused at t as if
//! it were of the current state (a filter that retrodicts is a later step).

use nalgebra::{SMatrix, SVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::controller::Controller;
use crate::estimator::{Ekf, EstimatorError, Measurement, Rates};
use crate::plant::Plant;

/// How many readings a sensor may hold back for its latency: a latency of up to this
/// many sample periods.
pub const MAX_PENDING: usize = 64;

/// The most sample periods a sensor counts, 2⁵³: its sample times k · period are
/// exact in f64 for integers k up to it. A poll past it reads nothing.
const MAX_SAMPLES: f64 = 9_007_199_254_740_992.0;

/// A reading as the sensor delivers it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading<const K: usize> {
    /// The value read.
    pub value: SVector<f64, K>,
    /// When the true state was read (the delivery is this plus the latency).
    pub taken_at: f64,
}

/// Why a sensor cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SensorError {
    /// The rate must be finite and > 0.
    #[error("a sensor's rate must be finite and > 0 Hz, got {0}")]
    BadRate(f64),
    /// The latency must be finite, ≥ 0 and at most [`MAX_PENDING`] sample periods.
    #[error("a sensor's latency must be finite, ≥ 0 and at most {MAX_PENDING} sample periods ({max} s at this rate), got {latency}")]
    BadLatency {
        /// The latency given.
        latency: f64,
        /// The largest this rate allows.
        max: f64,
    },
    /// A bias or resolution entry is not finite (or a resolution is negative).
    #[error("a sensor's {what} must be finite{extra}, entry {index} is {value}")]
    BadSetting {
        /// "bias" or "resolution".
        what: &'static str,
        /// What else it must be.
        extra: &'static str,
        /// Which entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The measurement's noise R is not positive definite.
    #[error("the sensor's noise R must be symmetric positive definite")]
    BadNoise,
}

/// An emulated sensor; see the module doc.
#[derive(Clone, Debug)]
pub struct Sensor<S, const N: usize, const K: usize> {
    model: S,
    period: f64,
    latency: f64,
    bias: SVector<f64, K>,
    resolution: SVector<f64, K>,
    /// The Cholesky factor of R, which colours the noise.
    noise_factor: SMatrix<f64, K, K>,
    /// The sample count taken so far (the next sample is at `taken · period`).
    taken: u64,
    /// Readings taken and not yet delivered, oldest first, in a ring.
    pending: [Option<Reading<K>>; MAX_PENDING],
    head: usize,
    len: usize,
    rng: ChaCha8Rng,
}

impl<S: Measurement<N, K>, const N: usize, const K: usize> Sensor<S, N, K> {
    /// A sensor reading `model` at `rate` Hz from t = 0, without latency, bias or
    /// quantisation; its noise is the model's R, drawn from the generator seeded with
    /// `seed`.
    pub fn new(model: S, rate: f64, seed: u64) -> Result<Self, SensorError> {
        if !(rate > 0.0 && rate.is_finite() && (1.0 / rate).is_finite()) {
            return Err(SensorError::BadRate(rate));
        }
        let noise_factor = crate::linalg::cholesky_factor(model.noise())
            .filter(crate::linalg::all_finite)
            .ok_or(SensorError::BadNoise)?;
        Ok(Sensor {
            model,
            period: 1.0 / rate,
            latency: 0.0,
            bias: SVector::zeros(),
            resolution: SVector::zeros(),
            noise_factor,
            taken: 0,
            pending: [None; MAX_PENDING],
            head: 0,
            len: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }

    /// Delivers each reading `latency` seconds after it was taken.
    pub fn with_latency(mut self, latency: f64) -> Result<Self, SensorError> {
        let max = self.period * (MAX_PENDING - 1) as f64;
        // Finite, even where the bound is not (a rate so slow that 63 periods overflow).
        if !(latency >= 0.0 && latency <= max && latency.is_finite()) {
            return Err(SensorError::BadLatency { latency, max });
        }
        self.latency = latency;
        Ok(self)
    }

    /// Adds a constant `bias` to every reading (a gyroscope's offset).
    pub fn with_bias(mut self, bias: SVector<f64, K>) -> Result<Self, SensorError> {
        if let Some(index) = bias.iter().position(|b| !b.is_finite()) {
            return Err(SensorError::BadSetting {
                what: "bias",
                extra: "",
                index,
                value: bias[index],
            });
        }
        self.bias = bias;
        Ok(self)
    }

    /// Rounds each reading to a multiple of `resolution` (an encoder's count; 0 for a
    /// component read without quantisation).
    pub fn with_resolution(mut self, resolution: SVector<f64, K>) -> Result<Self, SensorError> {
        if let Some(index) = resolution
            .iter()
            .position(|r| !(*r >= 0.0 && r.is_finite()))
        {
            return Err(SensorError::BadSetting {
                what: "resolution",
                extra: " and ≥ 0",
                index,
                value: resolution[index],
            });
        }
        self.resolution = resolution;
        Ok(self)
    }

    /// The sensor's model: what it reads, and its noise R.
    pub fn model(&self) -> &S {
        &self.model
    }

    /// Reads the true state `x` (with its rates, for a model that reads them) at every
    /// sample instant up to `t`, and returns the newest reading due by `t`, if any
    /// (older ones due by `t` are superseded: a loop polls at least as fast as the
    /// sensor reads).
    ///
    /// A poll that finds more samples due than the sensor can hold ([`MAX_PENDING`]: a
    /// loop far slower than the sensor, or a first poll late in time) takes only the
    /// newest [`MAX_PENDING`] of them, the only ones it could still deliver; a `t` that
    /// is not finite, or past 2⁵³ sample periods, reads nothing. So a poll costs at most
    /// [`MAX_PENDING`] readings, whatever `t` is.
    pub fn poll(&mut self, t: f64, x: &SVector<f64, N>, rates: &Rates<N>) -> Option<Reading<K>> {
        // Times are compared with a tolerance of a millionth of the period, so that a
        // sample due at 0.3 s is taken at t = 300 × 1 ms although 3 × 0.1 exceeds 0.3
        // in floating point.
        let due = t + self.period * 1e-6;
        // The index of the last sample due, where the sample counter can still count.
        let last = (due / self.period).floor();
        if !(last < MAX_SAMPLES) {
            return None;
        }
        if last >= 0.0 {
            let skip_to = (last as u64 + 1).saturating_sub(MAX_PENDING as u64);
            self.taken = self.taken.max(skip_to);
        }
        // Take every sample due by t (the state is the one at t: the loop's resolution).
        while (self.taken as f64) * self.period <= due {
            let taken_at = self.taken as f64 * self.period;
            self.taken += 1;
            let value = self.read(x, rates);
            if self.len == MAX_PENDING {
                // The oldest is dropped; with_latency keeps this from happening.
                self.head = (self.head + 1) % MAX_PENDING;
                self.len -= 1;
            }
            self.pending[(self.head + self.len) % MAX_PENDING] = Some(Reading { value, taken_at });
            self.len += 1;
        }
        let mut newest = None;
        while self.len > 0 {
            let Some(reading) = self.pending[self.head] else {
                break;
            };
            if reading.taken_at + self.latency > due {
                break;
            }
            newest = Some(reading);
            self.pending[self.head] = None;
            self.head = (self.head + 1) % MAX_PENDING;
            self.len -= 1;
        }
        newest
    }

    /// h(x) with bias, coloured noise and quantisation.
    fn read(&mut self, x: &SVector<f64, N>, rates: &Rates<N>) -> SVector<f64, K> {
        let (expected, _) = self.model.expected(x, rates);
        let white = SVector::<f64, K>::from_fn(|_, _| StandardNormal.sample(&mut self.rng));
        let mut value = expected + self.bias + self.noise_factor * white;
        for k in 0..K {
            let q = self.resolution[k];
            if q > 0.0 {
                value[k] = (value[k] / q).round() * q;
            }
        }
        value
    }
}

/// Why an [`Estimated`] controller gave no input.
#[derive(Debug, thiserror::Error)]
pub enum EstimatedError<E> {
    /// The estimator refused a prediction or a reading.
    #[error("the estimator failed: {0}")]
    Estimator(#[from] EstimatorError),
    /// The inner controller failed at the estimate.
    #[error("the controller failed at the estimate: {0}")]
    Controller(E),
    /// The input limits of [`Estimated::with_input_limits`] hold no input: a NaN, a
    /// lower limit above the upper, or a limit that only an infinite input meets.
    #[error(
        "the estimator's input limits of input {index} hold no finite input: [{lower}, {upper}]"
    )]
    InvalidInputLimits {
        /// Which input.
        index: usize,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
    /// The inner controller keeps an input within limits that the estimator's
    /// ([`Estimated::with_input_limits`]) do not contain: the filter would predict with
    /// an input the plant does not get.
    #[error("the controller's limits of input {index}, [{controller_lower}, {controller_upper}], are not within the estimator's, [{lower}, {upper}]: set the limits once, on the controller (the estimator reads them), or make the controller's the tighter")]
    InputLimitsDisagree {
        /// Which input.
        index: usize,
        /// The controller's lower limit.
        controller_lower: f64,
        /// The controller's upper limit.
        controller_upper: f64,
        /// The estimator's lower limit.
        lower: f64,
        /// The estimator's upper limit.
        upper: f64,
    },
}

/// A controller that sees the plant only through its sensors; see the module doc.
/// `sense(t, x_true, rates_true, ekf)` polls the sensors and fuses what they deliver.
pub struct Estimated<C, P, F, const N: usize, const M: usize> {
    inner: C,
    ekf: Ekf<P, N, M>,
    sense: F,
    /// The last step's time and the input the plant is under since (clamped).
    last: Option<(f64, SVector<f64, M>)>,
    limits: (SVector<f64, M>, SVector<f64, M>),
    rates_needed: bool,
}

impl<C, P, F, const N: usize, const M: usize> Estimated<C, P, F, N, M>
where
    C: Controller<N, M>,
    P: Plant<N, M>,
    F: FnMut(f64, &SVector<f64, N>, &Rates<N>, &mut Ekf<P, N, M>) -> Result<(), EstimatorError>,
{
    /// `inner` driven from the estimate of `ekf`, which `sense` feeds.
    pub fn new(inner: C, ekf: Ekf<P, N, M>, sense: F) -> Self {
        Estimated {
            inner,
            ekf,
            sense,
            last: None,
            limits: (
                SVector::repeat(f64::NEG_INFINITY),
                SVector::repeat(f64::INFINITY),
            ),
            rates_needed: false,
        }
    }

    /// The input limits the actuators saturate the input at, when they are not the
    /// inner controller's ([`Controller::input_limits`], which the estimator reads by
    /// itself when these are ±∞, the default): the estimator predicts under the
    /// saturated input, which is what the plant receives. ±∞ is no limit; limits that
    /// hold no finite input (a NaN, lower above upper, a lower limit of +∞) make every
    /// step an [`EstimatedError::InvalidInputLimits`], and a controller whose limits are
    /// not within these an [`EstimatedError::InputLimitsDisagree`].
    pub fn with_input_limits(mut self, lower: SVector<f64, M>, upper: SVector<f64, M>) -> Self {
        self.limits = (lower, upper);
        self
    }

    /// Hands `sense` the true f and ∂f/∂x, for sensors that read rates (an
    /// accelerometer); without this they are zeros, and nothing is spent on them.
    pub fn reading_rates(mut self) -> Self {
        self.rates_needed = true;
        self
    }

    /// The estimator, with its estimate and covariance.
    pub fn estimator(&self) -> &Ekf<P, N, M> {
        &self.ekf
    }

    /// The inner controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The inner controller, to change it while it runs.
    pub fn inner_mut(&mut self) -> &mut C {
        &mut self.inner
    }

    /// The limits the filter's prediction saturates the input at: its own, or the inner
    /// controller's when its own are all ±∞; checked.
    fn limits(&self) -> Result<crate::controller::InputBox<M>, EstimatedError<C::Error>> {
        let (lower, upper) = self.limits;
        for index in 0..M {
            let (lo, hi) = (lower[index], upper[index]);
            if !(lo <= hi && lo < f64::INFINITY && hi > f64::NEG_INFINITY) {
                return Err(EstimatedError::InvalidInputLimits {
                    index,
                    lower: lo,
                    upper: hi,
                });
            }
        }
        let unset = lower.iter().all(|&v| v == f64::NEG_INFINITY)
            && upper.iter().all(|&v| v == f64::INFINITY);
        match self.inner.input_limits() {
            None => Ok((lower, upper)),
            Some(limits) if unset => Ok(limits),
            Some((lo, hi)) => match (0..M).find(|&i| !(lo[i] >= lower[i] && hi[i] <= upper[i])) {
                Some(index) => Err(EstimatedError::InputLimitsDisagree {
                    index,
                    controller_lower: lo[index],
                    controller_upper: hi[index],
                    lower: lower[index],
                    upper: upper[index],
                }),
                None => Ok((lower, upper)),
            },
        }
    }
}

impl<C, P, F, const N: usize, const M: usize> Controller<N, M> for Estimated<C, P, F, N, M>
where
    C: Controller<N, M>,
    P: Plant<N, M>,
    F: FnMut(f64, &SVector<f64, N>, &Rates<N>, &mut Ekf<P, N, M>) -> Result<(), EstimatorError>,
{
    type Error = EstimatedError<C::Error>;

    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, Self::Error> {
        // Checked before the filter moves, so that a refused step changes nothing.
        let (lower, upper) = self.limits()?;
        if let Some((t_last, u_last)) = self.last {
            if t > t_last {
                self.ekf.predict(&u_last, t - t_last)?;
            }
        }
        // The true rates, for sensors that read them (an accelerometer), at the input
        // the plant is under.
        let u_now = self.last.map_or(SVector::zeros(), |(_, u)| u);
        let plant = self.ekf.plant();
        let rates = if self.rates_needed {
            Rates {
                f: plant.dynamics(x, &u_now),
                jacobian: plant.fused_relinearised(x, &u_now).phi_jacobian,
            }
        } else {
            Rates {
                f: SVector::zeros(),
                jacobian: SMatrix::zeros(),
            }
        };
        (self.sense)(t, x, &rates, &mut self.ekf)?;
        let estimate = *self.ekf.estimate();
        let u = self
            .inner
            .control(t, &estimate)
            .map_err(EstimatedError::Controller)?;
        let applied = u.zip_zip_map(&lower, &upper, |v, lo, hi| v.max(lo).min(hi));
        self.last = Some((t, applied));
        Ok(u)
    }

    fn input_limits(&self) -> Option<crate::controller::InputBox<M>> {
        self.inner.input_limits()
    }

    fn last_clip(&self) -> Option<SVector<f64, M>> {
        self.inner.last_clip()
    }

    fn current_cost(&self) -> Option<(crate::plant::CostSpec<N, M>, SVector<f64, M>)> {
        self.inner.current_cost()
    }

    fn estimate(&self) -> Option<crate::controller::Estimate<N>> {
        let p = self.ekf.covariance();
        Some(crate::controller::Estimate {
            mean: *self.ekf.estimate(),
            std_dev: SVector::from_fn(|i, _| p[(i, i)].max(0.0).sqrt()),
        })
    }

    fn phase(&self) -> usize {
        self.inner.phase()
    }

    fn penalty_terms(&self) -> &'static [&'static str] {
        self.inner.penalty_terms()
    }

    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        self.inner.penalty_term_values(x, values)
    }
}
