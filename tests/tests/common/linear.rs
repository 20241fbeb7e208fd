//! A linear plant written by hand against the `Plant` trait, for tests that need any
//! size or a plant without penalties.

use flop_runtime::{CostSpec, FusedEval, Plant, SMatrix, SVector};

/// ẋ = A x + B u, written by hand against the `Plant` trait (any N, M).
#[derive(Clone, Copy, Debug)]
pub struct LinearPlant<const N: usize, const M: usize> {
    /// A.
    pub a: SMatrix<f64, N, N>,
    /// B.
    pub b: SMatrix<f64, N, M>,
}

impl<const N: usize, const M: usize> Plant<N, M> for LinearPlant<N, M> {
    const NAME: &'static str = "LinearPlant";
    const STATE_NAMES: [&'static str; N] = ["x"; N];
    const INPUT_NAMES: [&'static str; M] = ["u"; M];
    const HAS_INPUT_PENALTY: bool = false;
    fn default_cost() -> CostSpec<N, M> {
        CostSpec {
            target: SVector::zeros(),
            q: SMatrix::identity(),
            s: SMatrix::zeros(),
            r: SMatrix::identity(),
            dtau: 0.1,
        }
    }
    fn dynamics(&self, x: &SVector<f64, N>, u: &SVector<f64, M>) -> SVector<f64, N> {
        self.a * x + self.b * u
    }
    fn drift(&self, x: &SVector<f64, N>) -> SVector<f64, N> {
        self.a * x
    }
    fn input_matrix(&self, _x: &SVector<f64, N>) -> SMatrix<f64, N, M> {
        self.b
    }
    fn offset(&self) -> SVector<f64, N> {
        SVector::zeros()
    }
    fn drift_jacobian(&self, _x: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.a
    }
    fn input_jacobian(&self, _x: &SVector<f64, N>, _u: &SVector<f64, M>) -> SMatrix<f64, N, N> {
        SMatrix::zeros()
    }
    fn penalty(&self, _x: &SVector<f64, N>) -> f64 {
        0.0
    }
    fn penalty_gradient(&self, _x: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::zeros()
    }
    fn input_penalty(&self, _u: &SVector<f64, M>) -> f64 {
        0.0
    }
    fn input_penalty_gradient(&self, _u: &SVector<f64, M>) -> SVector<f64, M> {
        SVector::zeros()
    }
    fn input_penalty_hessian(&self, _u: &SVector<f64, M>) -> SMatrix<f64, M, M> {
        SMatrix::zeros()
    }
    fn fused(&self, x: &SVector<f64, N>) -> FusedEval<N, M> {
        FusedEval {
            drift: self.a * x,
            phi_jacobian: self.a,
            input_matrix: self.b,
            penalty_gradient: SVector::zeros(),
        }
    }
}
