//! The closed loop linearised at the target: what a tuning (Q, R, S, Δτ, G, the
//! penalties) does to the loop, as poles a control engineer reads (`docs/tuning.md`).
//!
//! [`local_loop`] differentiates x ↦ f(x, u(x)) at the controller's target, with u the
//! controller's own law (whatever it is: eq 84, eq 97, eq 108-110, a custom G, the input
//! limits), by central differences of its steps. That measures what the law does, not
//! what a formula says it should do; the tests hold it to the closed forms where they
//! exist (the scalar law, the LQR-matched G, the decoupled double integrator).
//! Disturbance states ([`Plant::DISTURBANCE_STATES`]) are left out: their modes are
//! the estimator's, and 0 in the model.

use core::fmt;

use nalgebra::{DMatrix, SVector};

use crate::controller::FlopController;
use crate::error::FlopError;
use crate::plant::Plant;

/// One eigenvalue λ = re + i·im of a linearised loop, 1/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pole {
    /// The real part: the mode decays as e^{re t} (grows for re > 0).
    pub re: f64,
    /// The imaginary part: its oscillation, rad/s.
    pub im: f64,
}

impl Pole {
    /// |λ|, rad/s: the mode's natural frequency (its bandwidth, roughly).
    pub fn frequency(&self) -> f64 {
        self.re.hypot(self.im)
    }

    /// ζ = −re/|λ|: 1 for a real decaying mode, 0 undamped, < 0 growing.
    pub fn damping(&self) -> f64 {
        let w = self.frequency();
        if w == 0.0 {
            0.0
        } else {
            -self.re / w
        }
    }

    /// −1/re, s: the time the mode takes to fall by e (infinite for re ≥ 0).
    pub fn time_constant(&self) -> f64 {
        if self.re < 0.0 {
            -1.0 / self.re
        } else {
            f64::INFINITY
        }
    }
}

/// The closed loop linearised at the target.
#[derive(Clone, Debug)]
pub struct LocalLoop {
    /// The states it covers (the plant's, without its disturbance states), by index.
    pub states: Vec<usize>,
    /// Their names.
    pub names: Vec<&'static str>,
    /// ∂f(x, u(x))/∂x at the target over those states.
    pub matrix: DMatrix<f64>,
    /// Its eigenvalues, slowest (largest real part) first.
    pub poles: Vec<Pole>,
    /// The eigenvalues of the plant alone, ∂f/∂x at (x_T, u_T), slowest first.
    pub open_loop: Vec<Pole>,
}

/// What a sampled controller may not ask of a pole: |λ| T above this, the loop run at
/// period T departs from the continuous one (a real pole −p under a zero-order hold is
/// e^{−pT}; forward in time, the law's input is held while the state moves by ~pT of
/// its error).
pub const SAMPLED_LIMIT: f64 = 0.5;

impl LocalLoop {
    /// Whether every pole has a negative real part.
    pub fn is_stable(&self) -> bool {
        self.poles.iter().all(|p| p.re < 0.0)
    }

    /// What a control engineer should know before running it: each unstable or
    /// undamped pole, and, for a loop run every `period` s, each pole too fast for it
    /// (|λ| T > [`SAMPLED_LIMIT`]). Empty when there is nothing to say.
    pub fn warnings(&self, period: Option<f64>) -> Vec<String> {
        let mut out = Vec::new();
        for p in &self.poles {
            if p.re >= 0.0 {
                out.push(format!(
                    "unstable: a pole at {} (re ≥ 0): the loop leaves the target; see docs/tuning.md",
                    show(p)
                ));
            } else if p.damping() < 0.1 {
                out.push(format!(
                    "barely damped: a pole at {} (ζ = {:.3}) rings for {:.1} s",
                    show(p),
                    p.damping(),
                    p.time_constant()
                ));
            }
            if let Some(t) = period {
                if p.frequency() * t > SAMPLED_LIMIT {
                    out.push(format!(
                        "too fast for the loop's period {t} s: a pole at {} (|λ| T = {:.2} > {SAMPLED_LIMIT}); the sampled loop will chatter or diverge: lower the gain (a larger R, a smaller Δτ) or run faster",
                        show(p),
                        p.frequency() * t
                    ));
                }
            }
        }
        out
    }
}

fn show(p: &Pole) -> String {
    if p.im == 0.0 {
        format!("{:.4}", p.re)
    } else {
        let sign = if p.im < 0.0 { '-' } else { '+' };
        format!("{:.4} {sign} {:.4}i", p.re, p.im.abs())
    }
}

impl fmt::Display for LocalLoop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "closed loop at the target ({} states: {}):",
            self.states.len(),
            self.names.join(", ")
        )?;
        writeln!(
            f,
            "{:>24} {:>12} {:>8} {:>10}",
            "pole (1/s)", "|λ| (rad/s)", "ζ", "τ (s)"
        )?;
        for p in &self.poles {
            writeln!(
                f,
                "{:>24} {:>12.4} {:>8.3} {:>10.4}",
                show(p),
                p.frequency(),
                p.damping(),
                p.time_constant()
            )?;
        }
        let open: Vec<String> = self.open_loop.iter().map(show).collect();
        writeln!(f, "the plant alone at the target: {}", open.join(", "))
    }
}

/// The closed loop of `controller` linearised at its target; see the module doc. The
/// controller is not changed (its clone is stepped). Errors when its law fails at or
/// near the target, or the linearisation is not finite.
pub fn local_loop<P: Plant<N, M> + Clone, const N: usize, const M: usize>(
    controller: &FlopController<P, N, M>,
) -> Result<LocalLoop, FlopError> {
    let mut c = controller.clone();
    let target = c.cost().target;
    let plant = c.plant().clone();
    let mut closed = |x: &SVector<f64, N>| -> Result<SVector<f64, N>, FlopError> {
        c.reset();
        let u = c.control(x)?;
        Ok(plant.dynamics(x, &u))
    };
    let states: Vec<usize> = (0..N).filter(|&i| !P::DISTURBANCE_STATES[i]).collect();
    let k = states.len();
    let mut matrix = DMatrix::<f64>::zeros(k, k);
    // The plant alone, at the input that holds the target.
    let u_target = *controller.target_input();
    let mut open = DMatrix::<f64>::zeros(k, k);
    for (col, &j) in states.iter().enumerate() {
        // A step of 1e-6 of the entry's size: the central difference's error, h²|f'''|,
        // stays below the rounding, ε|f|/h, for smooth plants.
        let h = 1e-6 * target[j].abs().max(1.0);
        let (mut up, mut down) = (target, target);
        up[j] += h;
        down[j] -= h;
        let (fu, fd) = (closed(&up)?, closed(&down)?);
        let (ou, od) = (
            plant.dynamics(&up, &u_target),
            plant.dynamics(&down, &u_target),
        );
        for (row, &i) in states.iter().enumerate() {
            matrix[(row, col)] = (fu[i] - fd[i]) / (2.0 * h);
            open[(row, col)] = (ou[i] - od[i]) / (2.0 * h);
        }
    }
    if !(matrix.iter().all(|v| v.is_finite()) && open.iter().all(|v| v.is_finite())) {
        return Err(FlopError::NonFiniteTarget);
    }
    let poles = eigenvalues(&matrix)?;
    let open_loop = eigenvalues(&open)?;
    let names = states.iter().map(|&i| P::STATE_NAMES[i]).collect();
    Ok(LocalLoop {
        states,
        names,
        matrix,
        poles,
        open_loop,
    })
}

/// The eigenvalues of `a` by faer, slowest (largest real part) first, each complex
/// pair with its positive imaginary part first.
fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Pole>, FlopError> {
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let m = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
    let values = m.eigenvalues().map_err(|_| FlopError::NotConverged {
        what: "the eigenvalues of the linearised closed loop",
        iterations: 0,
    })?;
    let mut poles: Vec<Pole> = values.iter().map(|v| Pole { re: v.re, im: v.im }).collect();
    poles.sort_by(|p, q| q.re.total_cmp(&p.re).then(q.im.total_cmp(&p.im)));
    Ok(poles)
}
