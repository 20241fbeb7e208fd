//! Named penalty terms (issue 15, item 2) from the DSL to the recorded trajectory: their
//! values, their sum, a term guarded by a parameter weight (exactly 0 while off, even
//! where its expression is 0/0), its gradient against finite differences and num-dual,
//! and the terms recorded per sample and written to the CSV.

use crate::common;

use common::oracle::{check_model, uniform, Transcribed};
use flop_runtime::{plant, simulate, Controller, FlopController, Plant, SVector, SimConfig};
use num_dual::DualNum;
use rand::rngs::StdRng;

plant! {
    /// A cart on a line with a wall term and an obstacle that a sensor switches on.
    pub Sensed {
        params {
            /// The obstacle term's weight: 0 until a sensor sees the obstacle.
            w_obs: 0.0,
            x_obs: 1.0,
            wall: 3.0,
        }
        state { x, v }
        input { f }
        dynamics {
            der(x) = v;
            der(v) = f;
        }
        cost {
            target { x: 2.0 }
            Q = diag(1.0, 1.0);
            R = diag(1.0);
            dtau = 0.5;
            penalty = 0.01 * v * v;
            // 1/(x − x_obs) is 0/0 at the obstacle itself: harmless while the term is off.
            penalty obstacle = w_obs * (-(x - x_obs).powi(2)).exp() * (x - x_obs).sin() / (x - x_obs);
            penalty wall = 0.5 * (x - wall).powi(2).exp() * 1e-3;
        }
    }
}

/// g(x)'s unnamed part and its two terms, transcribed over dual numbers: the oracle.
fn terms<D: DualNum<Primitive = f64> + Copy>(p: &SensedParams, x: D, v: D) -> [D; 3] {
    let d = x - D::from(p.x_obs);
    let obstacle = if p.w_obs == 0.0 {
        D::from(0.0)
    } else {
        (-(d * d)).exp() * d.sin() / d * D::from(p.w_obs)
    };
    let wall = (x - D::from(p.wall)).powi(2).exp() * D::from(0.5e-3);
    [v * v * D::from(0.01), obstacle, wall]
}

impl Transcribed<2, 1> for Sensed {
    fn f<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, 2>,
        u: &SVector<D, 1>,
    ) -> SVector<D, 2> {
        SVector::from([x[1], u[0]])
    }
    fn g<D: DualNum<Primitive = f64> + Copy>(&self, x: &SVector<D, 2>) -> D {
        let [a, b, c] = terms(&self.params, x[0], x[1]);
        a + b + c
    }
    fn gu<D: DualNum<Primitive = f64> + Copy>(&self, _u: &SVector<D, 1>) -> D {
        D::from(0.0)
    }
    fn sample(&self, rng: &mut StdRng) -> (SVector<f64, 2>, SVector<f64, 1>) {
        let x = SVector::from([uniform(rng, -1.0, 4.0), uniform(rng, -2.0, 2.0)]);
        (x, SVector::from([uniform(rng, -3.0, 3.0)]))
    }
}

#[test]
fn the_terms_are_named_valued_and_summed_into_g() {
    let mut plant = Sensed::default();
    assert_eq!(Sensed::PENALTY_TERM_NAMES, ["obstacle", "wall"]);
    assert_eq!(<Sensed as Plant<2, 1>>::PENALTY_TERMS, ["obstacle", "wall"]);
    for w in [0.0, 2.5] {
        plant.params.w_obs = w;
        for (x, v) in [(0.3, -0.2), (1.7, 0.4), (2.9, 1.0), (1.2, 0.0)] {
            let s = SVector::from([x, v]);
            let [unnamed, obstacle, wall] = terms(&plant.params, x, v);
            let values = plant.penalty_terms(&s);
            assert!((values[0] - obstacle).abs() <= 1e-15 * obstacle.abs().max(1.0));
            assert!((values[1] - wall).abs() <= 1e-15 * wall.abs().max(1.0));
            let g = plant.penalty(&s);
            assert!((g - (unnamed + obstacle + wall)).abs() < 1e-14, "{g}");
            let mut slots = [f64::NAN; 4];
            plant.penalty_term_values(&s, &mut slots);
            assert_eq!(&slots[..2], &values[..]);
            assert!(slots[2].is_nan(), "only as many entries as there are terms");
        }
    }
}

#[test]
fn a_term_whose_weight_is_zero_is_exactly_zero_even_where_it_is_undefined() {
    let mut plant = Sensed::default();
    let at_obstacle = SVector::from([1.0, 0.0]);
    assert_eq!(plant.penalty_terms(&at_obstacle)[0], 0.0);
    let gamma = plant.penalty_gradient(&at_obstacle);
    assert!(gamma.iter().all(|g| g.is_finite()), "{gamma:?}");
    assert!(plant
        .fused(&at_obstacle)
        .penalty_gradient
        .iter()
        .all(|g| g.is_finite()));
    // Switched on, the same point is 0/0 in the written expression: NaN, which the
    // controller reports instead of acting on it.
    plant.params.w_obs = 1.0;
    assert!(plant.penalty_terms(&at_obstacle)[0].is_nan());
    let mut flop = FlopController::new(plant, Sensed::default_cost()).unwrap();
    assert!(flop.control(&at_obstacle).is_err());
    // Off again, the controller runs there.
    flop.update_params(|p| p.w_obs = 0.0).unwrap();
    assert!(flop.control(&at_obstacle).is_ok());
}

#[test]
fn the_gradient_of_a_guarded_term_is_the_derivative_of_its_value() {
    // Every generated derivative against num-dual and central differences, the term
    // off, on, and weighted negatively (a well rather than a hill).
    let mut plant = Sensed::default();
    for (seed, w) in [(0.0, 1), (0.7, 2), (-3.0, 3)].map(|(w, s)| (s, w)) {
        plant.params.w_obs = w;
        let worst = check_model(&plant, 300, seed, 1e-12, 1e-6);
        assert!(worst.dual <= 1e-12 && worst.fd <= 1e-6, "w {w}: {worst:?}");
    }
    // The fused body's γ is the penalty gradient's, bit for bit.
    plant.params.w_obs = 0.7;
    for x in [-0.4, 0.6, 1.3, 2.8] {
        let s = SVector::from([x, 0.3]);
        assert_eq!(plant.fused(&s).penalty_gradient, plant.penalty_gradient(&s));
    }
}

#[test]
fn the_terms_are_recorded_per_sample_and_written_to_the_csv() {
    let mut plant = Sensed::default();
    plant.params.w_obs = 2.0;
    plant.params.x_obs = 1.1;
    let cost = Sensed::default_cost();
    let mut flop = FlopController::new(plant, cost).unwrap();
    assert_eq!(flop.penalty_terms(), ["obstacle", "wall"]);
    let config = SimConfig::new(3.0, 1e-3);
    let traj = simulate(
        &plant,
        &mut flop,
        SVector::from([0.0, 0.0]),
        &cost,
        &SVector::zeros(),
        &config,
    )
    .unwrap();
    assert_eq!(traj.penalty_term_names, ["obstacle", "wall"]);
    let obstacle = traj.penalty_term("obstacle").expect("recorded");
    let wall = traj.penalty_term("wall").expect("recorded");
    assert!(traj.penalty_term("lane").is_none());
    assert_eq!(obstacle.len(), traj.t.len());
    for (k, x) in traj.x.iter().enumerate() {
        let values = plant.penalty_terms(x);
        assert_eq!(obstacle[k], values[0]);
        assert_eq!(wall[k], values[1]);
    }
    // The rover passes the obstacle's bump on its way to x = 2: the term rises and falls.
    let peak = obstacle.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert!(peak > 1.0 && obstacle[0] < peak && *obstacle.last().unwrap() < peak);
    let mut csv = Vec::new();
    traj.write_csv(&mut csv, &Sensed::STATE_NAMES, &Sensed::INPUT_NAMES)
        .unwrap();
    let csv = String::from_utf8(csv).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.ends_with(",J,phase,g_obstacle,g_wall"), "{header}");
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row.len(), header.split(',').count());
}
