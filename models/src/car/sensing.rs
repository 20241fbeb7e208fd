//! The car's state sensors and its estimator (thesis §3.6: "GPS, Inertial Measurement
//! Unit and wheel encoder"): an RTK GNSS receiver, the ESC cluster's yaw-rate gyroscope
//! and accelerometers, the ABS wheel-speed sensors and the steering-angle sensor, each at
//! the rate, noise, resolution and latency of `docs/models/car.md`, fused by the extended
//! Kalman filter of the bike's own generated model ([`flop_runtime::estimator::Ekf`]).
//!
//! The accelerometers read the body's acceleration at the centre of gravity,
//! (u̇ − v r, v̇ + u r): the plant's own f and its generated Jacobian give the reading
//! and its derivative ([`Accelerometer`]).
//!
//! The GNSS position arrives 0.1 s late. The filter compares it with p − L ṗ (first-order
//! compensation of the latency L, a [`LinearMeasurement`] through the plant's f), and
//! widens its noise by the second-order remainder.

use flop_runtime::estimator::{
    Ekf, EstimatorError, LinearMeasurement, Measurement, Rates, StateMeasurement,
};
use flop_runtime::sensors::{Sensor, SensorError};
use flop_runtime::{SMatrix, SVector};

use super::bike::Bike;
use super::bike::{M, N};
use crate::car::bike::S;

/// GNSS (u-blox ZED-F9P with an RTK fix): 10 Hz.
pub const GNSS_RATE: f64 = 10.0;
/// GNSS position noise per axis, in m: the data sheet's RTK 0.01 m + 1 ppm CEP is about
/// 0.01 m (1σ); twice that, for multipath and baseline (assumed).
pub const GNSS_SIGMA: f64 = 0.02;
/// GNSS latency, in s (PX4's default GNSS delay, 110 ms, rounded; assumed).
pub const GNSS_LATENCY: f64 = 0.1;
/// Yaw-rate gyroscope: the ESC cluster's yaw rate on CAN at 50 Hz.
pub const GYRO_RATE: f64 = 50.0;
/// Its noise, in rad/s: 0.014 °/s/√Hz (a Bosch BMI088-class MEMS gyroscope) over a 25 Hz
/// bandwidth, 0.07 °/s.
pub const GYRO_SIGMA: f64 = 0.07 * std::f64::consts::PI / 180.0;
/// Its residual bias, in rad/s, after the zero-rate calibration at standstill (assumed,
/// 0.1 °/s; ±1 °/s uncalibrated).
pub const GYRO_BIAS: f64 = 0.1 * std::f64::consts::PI / 180.0;
/// Its resolution: the CAN signal's 0.01 °/s.
pub const GYRO_RESOLUTION: f64 = 0.01 * std::f64::consts::PI / 180.0;
/// Accelerometers: the ESC cluster's longitudinal and lateral accelerations, on CAN with
/// its yaw rate at 50 Hz.
pub const ACCEL_RATE: f64 = 50.0;
/// Their noise, in m/s²: 150 µg/√Hz (a Bosch BMI055-class MEMS accelerometer, the class
/// whose gyroscope's 0.014 °/s/√Hz [`GYRO_SIGMA`] takes) over a 25 Hz bandwidth.
pub const ACCEL_SIGMA: f64 = 150e-6 * 9.81 * 5.0;
/// Their residual bias, in m/s², after the zero-g calibration at standstill (assumed,
/// 5 mg; up to ±60 mg uncalibrated, the same class's zero-g offset).
pub const ACCEL_BIAS: f64 = 5e-3 * 9.81;
/// The noise the filter takes the accelerometers to have, in m/s² (1σ): the body's roll
/// and pitch, which the planar bike does not model, put gravity into the readings, about
/// 0.05 g at 0.8 g of cornering for a roll gradient of 4°/g (assumed); the bias and the
/// noise are below that.
pub const ACCEL_FILTER_SIGMA: f64 = 0.5;
/// Wheel speeds: the ABS controller's, on CAN at 100 Hz.
pub const WHEEL_RATE: f64 = 100.0;
/// Their noise, in rad/s (assumed: tooth-pitch error of a 48-tooth ring, averaged over the
/// 10 ms window).
pub const WHEEL_SIGMA: f64 = 0.1;
/// Their resolution, in rad/s: the CAN signal's 0.0075 km/h at the wheel's 0.28 m radius.
pub const WHEEL_RESOLUTION: f64 = 0.0075 / 3.6 / 0.28;
/// Steering angle: the steering-angle sensor on CAN at 100 Hz.
pub const STEER_RATE: f64 = 100.0;
/// The steering ratio, steering wheel to road wheels (assumed).
pub const STEERING_RATIO: f64 = 15.0;
/// Its noise, in rad of road-wheel angle: a precision of ±2.5° at the steering wheel
/// taken as 2σ, over the ratio.
pub const STEER_SIGMA: f64 = 1.25 * std::f64::consts::PI / 180.0 / STEERING_RATIO;
/// Its resolution: the CAN signal's 0.1° at the steering wheel, over the ratio.
pub const STEER_RESOLUTION: f64 = 0.1 * std::f64::consts::PI / 180.0 / STEERING_RATIO;

/// Why the car's sensors or estimator could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SensingError {
    /// A sensor's settings.
    #[error(transparent)]
    Sensor(#[from] SensorError),
    /// The estimator's settings.
    #[error(transparent)]
    Estimator(#[from] EstimatorError),
}

/// Two accelerometers at the centre of gravity, along and across the car: they read
/// (u̇ − v r, v̇ + u r), with u̇ and v̇ the plant's f at the state and the input held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accelerometer {
    noise: SMatrix<f64, 2, 2>,
}

impl Accelerometer {
    /// Accelerometers whose readings have the standard deviation `sigma` (m/s², finite
    /// and > 0).
    pub fn new(sigma: f64) -> Result<Self, EstimatorError> {
        let noise = SMatrix::identity() * (sigma * sigma);
        LinearMeasurement::<N, 2>::new(SMatrix::zeros(), SMatrix::zeros(), noise)?;
        Ok(Accelerometer { noise })
    }
}

impl Measurement<N, 2> for Accelerometer {
    const READS_RATES: bool = true;

    /// h = (f₃ − v r, f₄ + u r) and its Jacobian: the rows of ∂f/∂x for u̇ and v̇, plus
    /// the products' derivatives.
    fn expected(
        &self,
        x: &SVector<f64, N>,
        rates: &Rates<N>,
    ) -> (SVector<f64, 2>, SMatrix<f64, 2, N>) {
        let (u, v, r) = (x[S.u], x[S.v], x[S.w]);
        let reading = SVector::from([rates.f[S.u] - v * r, rates.f[S.v] + u * r]);
        let mut jacobian = SMatrix::<f64, 2, N>::zeros();
        jacobian.set_row(0, &rates.jacobian.row(3));
        jacobian.set_row(1, &rates.jacobian.row(4));
        jacobian[(0, 4)] -= r;
        jacobian[(0, 5)] -= v;
        jacobian[(1, 3)] += r;
        jacobian[(1, 5)] += u;
        (reading, jacobian)
    }

    fn noise(&self) -> &SMatrix<f64, 2, 2> {
        &self.noise
    }
}

/// The car's state sensors, with the filter's model of the late GNSS reading and of the
/// accelerometers.
#[derive(Clone, Debug)]
pub struct CarSensors {
    gnss: Sensor<StateMeasurement<N, 2>, N, 2>,
    gnss_late: LinearMeasurement<N, 2>,
    gyro: Sensor<StateMeasurement<N, 1>, N, 1>,
    accel: Sensor<Accelerometer, N, 2>,
    accel_model: Accelerometer,
    wheels: Sensor<StateMeasurement<N, 2>, N, 2>,
    steering: Sensor<StateMeasurement<N, 1>, N, 1>,
}

impl CarSensors {
    /// The sensors of `docs/models/car.md`, their noise seeded from `seed`.
    pub fn new(seed: u64) -> Result<Self, SensingError> {
        let gnss = StateMeasurement::new::<Bike, M>([0, 1], [GNSS_SIGMA; 2])?;
        let gnss = Sensor::new(gnss, GNSS_RATE, seed)?.with_latency(GNSS_LATENCY)?;
        // z = p − L ṗ: X and Y less the latency times their rates.
        let mut c = SMatrix::<f64, 2, N>::zeros();
        c[(0, 0)] = 1.0;
        c[(1, 1)] = 1.0;
        let d = -GNSS_LATENCY * c;
        // The remainder ½ L² p̈ at up to 0.8 g: 0.04 m, added in quadrature.
        let remainder = 0.5 * GNSS_LATENCY.powi(2) * 0.8 * 9.81;
        let variance = GNSS_SIGMA.powi(2) + remainder.powi(2);
        let gnss_late = LinearMeasurement::new(c, d, SMatrix::identity() * variance)?;
        let gyro = StateMeasurement::new::<Bike, M>([5], [GYRO_SIGMA])?;
        let gyro = Sensor::new(gyro, GYRO_RATE, seed.wrapping_add(1))?
            .with_bias(SVector::from([GYRO_BIAS]))?
            .with_resolution(SVector::from([GYRO_RESOLUTION]))?;
        let accel = Sensor::new(
            Accelerometer::new(ACCEL_SIGMA)?,
            ACCEL_RATE,
            seed.wrapping_add(4),
        )?
        .with_bias(SVector::from([ACCEL_BIAS; 2]))?;
        let accel_model = Accelerometer::new(ACCEL_FILTER_SIGMA)?;
        let wheels = StateMeasurement::new::<Bike, M>([6, 7], [WHEEL_SIGMA; 2])?;
        let wheels = Sensor::new(wheels, WHEEL_RATE, seed.wrapping_add(2))?
            .with_resolution(SVector::from([WHEEL_RESOLUTION; 2]))?;
        let steering = StateMeasurement::new::<Bike, M>([8], [STEER_SIGMA])?;
        let steering = Sensor::new(steering, STEER_RATE, seed.wrapping_add(3))?
            .with_resolution(SVector::from([STEER_RESOLUTION]))?;
        Ok(CarSensors {
            gnss,
            gnss_late,
            gyro,
            accel,
            accel_model,
            wheels,
            steering,
        })
    }

    /// The filter's model of the late GNSS reading: z = p − L ṗ, with the second-order
    /// remainder ½ L² p̈ (at 0.8 g) added to its noise.
    pub fn gnss_model(&self) -> &LinearMeasurement<N, 2> {
        &self.gnss_late
    }

    /// Polls every sensor at time `t` on the true state `x` and fuses what they deliver
    /// into `ekf`. (The GNSS reading goes through its latency model, the accelerometers
    /// through the filter's wider noise; the others as they are.)
    pub fn sense(
        &mut self,
        t: f64,
        x: &SVector<f64, N>,
        rates: &Rates<N>,
        ekf: &mut Ekf<Bike, N, M>,
    ) -> Result<(), EstimatorError> {
        if let Some(r) = self.gnss.poll(t, x, rates) {
            ekf.update(&self.gnss_late, &r.value)?;
        }
        if let Some(r) = self.gyro.poll(t, x, rates) {
            ekf.update(self.gyro.model(), &r.value)?;
        }
        if let Some(r) = self.accel.poll(t, x, rates) {
            ekf.update(&self.accel_model, &r.value)?;
        }
        if let Some(r) = self.wheels.poll(t, x, rates) {
            ekf.update(self.wheels.model(), &r.value)?;
        }
        if let Some(r) = self.steering.poll(t, x, rates) {
            ekf.update(self.steering.model(), &r.value)?;
        }
        Ok(())
    }
}

/// The filter for `plant` from the estimate `start`: its initial covariance (2 m of
/// position, 0.1 rad of heading, 1 m/s of speed) and its process noise, which stands for
/// the tyre and road model's errors.
pub fn estimator(plant: Bike, start: SVector<f64, N>) -> Result<Ekf<Bike, N, M>, EstimatorError> {
    let p0 = SMatrix::<f64, N, N>::from_diagonal(&SVector::from([
        4.0, 4.0, 0.01, 1.0, 0.25, 0.01, 1.0, 1.0, 1e-3,
    ]));
    let qc = SMatrix::<f64, N, N>::from_diagonal(&SVector::from([
        1e-4, 1e-4, 1e-6, 1e-2, 1e-2, 1e-2, 1.0, 1.0, 1e-4,
    ]));
    Ekf::new(plant, start, p0, qc)?.with_substeps(4)
}
