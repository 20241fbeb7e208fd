//! The mission of thesis §4.4 (Figs 53-57): from rest, reach a target past two ships.
//!
//! The thesis gives no coordinates, sizes or speeds; ours are in [`Mission::thesis`] and
//! `docs/models/catamaran.md`. The controller is FLOP with the plant's penalties: the
//! azimuth to the target, a cruise speed, and eq 125's azimuth bump for each ship. A
//! supervisor sets each ship's bump every control period from where the ship is: its
//! width σ is the angle the hull spans seen from the craft (so the bump grows as the
//! craft closes in), and it is on only within the sensing range. [`super::flight`] flies
//! a mission with either pilot.

use flop_runtime::{FlopController, FlopError, SVector, SimConfig, SimError, Trajectory};

use super::plant::Catamaran;
use crate::catamaran::S;
use crate::checks::{above, finite, magnitude_at_most, non_negative, positive, within, BadSetting};
use crate::geometry::{footprint_distance, Footprint, Pose};

/// States (8 declared and 4 actuator states) and inputs.
pub const N: usize = 12;
/// Inputs: the two currents, the two nozzle commands, the two reverser commands.
pub const M: usize = 6;

/// The motors' current limit (A): the Motenergy ME1709's peak, 300 A rms.
pub const CURRENT_LIMIT: f64 = 300.0;
/// The nozzles' deflection limit (rad): ±30°, as twin-jet fast ferries steer.
pub const NOZZLE_LIMIT: f64 = 30.0 * std::f64::consts::PI / 180.0;
/// The reversers' astern limit: half the ahead thrust (assumed; a propeller's astern
/// bollard thrust is 0.4-0.56 of its ahead thrust in the Otter and WAM-V models).
pub const REVERSE_LIMIT: f64 = -0.5;
/// The integration step (s): the impellers' time constant is about 45 ms.
pub const STEP: f64 = 0.005;
/// The control period (s): 20 Hz.
pub const CONTROL_PERIOD: f64 = 0.05;

/// A ship: a rectangle of `length` × `beam` centred at (`x`, `y`), its length along
/// `heading` (rad from north), moving at `speed` along its heading.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields))]
pub struct Ship {
    /// Its centre at t = 0, north (m).
    pub x: f64,
    /// Its centre at t = 0, east (m).
    pub y: f64,
    /// Its heading, from north towards east (rad).
    pub heading: f64,
    /// Its length (m).
    pub length: f64,
    /// Its beam (m).
    pub beam: f64,
    /// Its speed along its heading (m/s).
    pub speed: f64,
}

impl Ship {
    /// Where it is at time `t` (s).
    pub fn pose(&self, t: f64) -> Pose {
        let (s, c) = self.heading.sin_cos();
        Pose {
            x: self.x + c * self.speed * t,
            y: self.y + s * self.speed * t,
            heading: self.heading,
        }
    }

    /// Its hull's outline.
    pub fn footprint(&self) -> Footprint {
        Footprint {
            length: self.length,
            width: self.beam,
        }
    }

    /// The distance (m) between its hull and the craft's outline ([`CRAFT`]) at `craft`,
    /// at time `t`: 0 when they touch.
    pub fn clearance(&self, t: f64, craft: &Pose) -> f64 {
        footprint_distance(craft, &CRAFT, &self.pose(t), &self.footprint())
    }

    /// The half-angle (rad) the hull spans seen from (`px`, `py`) at time `t`: the
    /// largest angle between the line of sight to its centre and to a corner.
    pub fn half_angle(&self, t: f64, px: f64, py: f64) -> f64 {
        let pose = self.pose(t);
        let to_centre = (pose.y - py).atan2(pose.x - px);
        pose.corners(&self.footprint())
            .iter()
            .map(|&(kx, ky)| {
                flop_runtime::angles::wrap_angle((ky - py).atan2(kx - px) - to_centre).abs()
            })
            .fold(0.0, f64::max)
    }
}

/// The craft's outline: 4 m × 2.7 m (thesis §4.1), its centre taken at the centre of
/// gravity.
pub const CRAFT: Footprint = Footprint {
    length: 4.0,
    width: 2.7,
};

/// The craft's pose in state `x`.
pub fn craft_pose(x: &SVector<f64, N>) -> Pose {
    Pose {
        x: x[S.x_pos],
        y: x[S.y_pos],
        heading: x[S.psi],
    }
}

/// Which obstacle term the supervisor sets for the ships.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "studies",
    serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)
)]
pub enum ShipTerm {
    /// Eq 125: a bump in the angle between the heading and the ship's azimuth, σ the
    /// half-angle the hull spans; of height [`Mission::ship_weight`].
    Azimuth,
    /// A Gaussian bump on the position, in the ship's frame: widths half the hull's
    /// length and beam plus `margin` (m); of height `weight`.
    Position {
        /// The bump's height.
        weight: f64,
        /// What it adds to the hull's half-length and half-beam (m).
        margin: f64,
    },
}

/// A mission: the start, the target, the ships and the controller's settings.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields))]
pub struct Mission {
    /// The target, north and east (m).
    pub target: (f64, f64),
    /// Where the craft starts, at rest, north and east (m).
    pub start: (f64, f64),
    /// The craft's heading at the start (rad from north).
    pub start_heading: f64,
    /// The ships.
    pub ships: Vec<Ship>,
    /// The ships' obstacle term.
    pub term: ShipTerm,
    /// The radius (m) within which the target counts as reached.
    pub arrival_radius: f64,
    /// The height of each ship's azimuth bump (eq 125's K).
    pub ship_weight: f64,
    /// The bump's width as a multiple of the hull's half-angle.
    pub width_factor: f64,
    /// The distance (m) from a ship's hull within which its bump is on.
    pub sensing_range: f64,
    /// The run's length (s).
    pub horizon: f64,
    /// The current: the velocity the water moves with, north and east (m/s).
    pub current: (f64, f64),
    /// The wind: the velocity the air moves with, north and east (m/s).
    pub wind: (f64, f64),
}

impl Mission {
    /// The mission of §4.4 as we set it: the target 1.5 km north; two 100 m × 16 m
    /// ships lying across the route, the first at 500 m with its centre 40 m east of the
    /// line (its west end 10 m west of it), the second at 850 m with its centre 40 m
    /// west, so that the craft must swerve west round the first, pass between them and
    /// swerve east round the second. The bumps' height, width and range are a scan's
    /// (`docs/models/catamaran.md`).
    pub fn thesis() -> Mission {
        let ship = |x: f64, y: f64| Ship {
            x,
            y,
            heading: std::f64::consts::FRAC_PI_2,
            length: 100.0,
            beam: 16.0,
            speed: 0.0,
        };
        Mission {
            target: (1500.0, 0.0),
            start: (0.0, 0.0),
            start_heading: 0.0,
            ships: vec![ship(500.0, 40.0), ship(850.0, -40.0)],
            term: ShipTerm::Azimuth,
            arrival_radius: 10.0,
            ship_weight: 1.0e4,
            width_factor: 1.0,
            sensing_range: 150.0,
            horizon: 300.0,
            current: (0.0, 0.0),
            wind: (0.0, 0.0),
        }
    }
}

impl Mission {
    /// [`Mission::thesis`] with the two ships under way across the route at 2 m/s (4
    /// kn), the first westwards, the second eastwards, each timed to lie 30 m off the line
    /// on its side (the first east, the second west) when a craft at 9 m/s would reach
    /// it; their positions reach the controller every control period.
    pub fn moving() -> Mission {
        let mut mission = Mission::thesis();
        let west = -std::f64::consts::FRAC_PI_2;
        (
            mission.ships[0].y,
            mission.ships[0].heading,
            mission.ships[0].speed,
        ) = (144.0, west, 2.0);
        (mission.ships[1].y, mission.ships[1].speed) = (-230.0, 2.0);
        mission
    }

    /// [`Mission::thesis`] in a current of 0.5 m/s setting east and a wind of 10 m/s
    /// (Beaufort 5) blowing towards the west, across the route; the controller's model
    /// knows neither.
    pub fn weather() -> Mission {
        Mission {
            current: (0.0, 0.5),
            wind: (0.0, -10.0),
            ..Mission::thesis()
        }
    }

    /// Checks the settings: a finite target, start, start heading and ships (of a length
    /// of 0-500 m and a beam of 0-100 m, both > 0, at 20 m/s at most), at most two ships, a current of at most 5 m/s and a wind of at
    /// most 30 m/s, a positive arrival radius, bump settings that
    /// are finite and not negative, and a horizon of 0-3600 s.
    pub fn check(&self) -> Result<(), MissionError> {
        if self.ships.len() > 2 {
            return Err(MissionError::TooManyShips(self.ships.len()));
        }
        finite("target[0]", self.target.0)?;
        finite("target[1]", self.target.1)?;
        finite("start[0]", self.start.0)?;
        finite("start[1]", self.start.1)?;
        finite("start_heading", self.start_heading)?;
        // A current beyond the craft's top speed could never be stemmed; a wind beyond a
        // storm's is outside what the windage coefficients describe.
        magnitude_at_most("current", self.current, 5.0, " m/s")?;
        magnitude_at_most("wind", self.wind, 30.0, " m/s")?;
        for (k, ship) in self.ships.iter().enumerate() {
            let key = |field: &str| format!("ships[{k}].{field}");
            finite(&key("x"), ship.x)?;
            finite(&key("y"), ship.y)?;
            finite(&key("heading"), ship.heading)?;
            above(&key("length"), ship.length, 0.0, 500.0, " m")?;
            above(&key("beam"), ship.beam, 0.0, 100.0, " m")?;
            within(&key("speed"), ship.speed, -20.0, 20.0, " m/s")?;
        }
        above("arrival_radius", self.arrival_radius, 0.0, f64::MAX, " m")?;
        match self.term {
            ShipTerm::Azimuth => non_negative("ship_weight", self.ship_weight)?,
            ShipTerm::Position { weight, margin } => {
                non_negative("term.weight", weight)?;
                non_negative("term.margin", margin)?;
            }
        }
        non_negative("sensing_range", self.sensing_range)?;
        positive("width_factor", self.width_factor)?;
        above("horizon", self.horizon, 0.0, 3600.0, " s")?;
        Ok(())
    }
}

/// The old name of [`MissionOutcome`].
#[deprecated(since = "0.1.0", note = "renamed `MissionOutcome`")]
pub type Outcome = MissionOutcome;

/// What a mission's run measured.
#[derive(Clone, Debug)]
pub struct MissionOutcome {
    /// When the craft came within the arrival radius of the target (s), if it did.
    pub arrival: Option<f64>,
    /// The smallest distance between the craft's outline and each ship's hull until the
    /// arrival (m; 0: contact).
    pub clearance: Vec<f64>,
    /// The run.
    pub trajectory: Trajectory<N, M>,
}

/// Why a mission could not run.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// A controller refused a setting or a step.
    #[error("the mission failed: {0}")]
    Controller(#[from] FlopError),
    /// The simulation stopped: the simulator's error, whatever its controller's type.
    #[error("the mission failed: {0}")]
    Sim(Box<dyn std::error::Error + Send + Sync>),
    /// More ships than the plant has terms for.
    #[error("the plant has terms for 2 ships, the mission has {0}")]
    TooManyShips(usize),
    /// A setting out of range, named by its key.
    #[error(transparent)]
    Setting(#[from] BadSetting),
}

impl<E: std::error::Error + Send + Sync + 'static> From<SimError<E>> for MissionError {
    fn from(e: SimError<E>) -> Self {
        MissionError::Sim(Box::new(e))
    }
}

/// The simulation's settings: the step, the control period and the actuators' limits.
pub fn config(horizon: f64) -> SimConfig<M> {
    let mut sim = SimConfig::new(horizon, STEP);
    sim.control_period = CONTROL_PERIOD;
    sim.u_min = SVector::from([
        0.0,
        0.0,
        -NOZZLE_LIMIT,
        -NOZZLE_LIMIT,
        REVERSE_LIMIT,
        REVERSE_LIMIT,
    ]);
    sim.u_max = SVector::from([
        CURRENT_LIMIT,
        CURRENT_LIMIT,
        NOZZLE_LIMIT,
        NOZZLE_LIMIT,
        1.0,
        1.0,
    ]);
    sim
}

/// The controller's plant: the mission's target, in calm water and air (the controller
/// does not know the current or the wind).
pub fn plant(mission: &Mission) -> Catamaran {
    let mut plant = Catamaran::default();
    plant.params.x_t = mission.target.0;
    plant.params.y_t = mission.target.1;
    plant
}

/// The plant the craft is: the controller's, in the mission's current and wind.
pub fn environment(mission: &Mission) -> Catamaran {
    let mut plant = plant(mission);
    (plant.params.current_n, plant.params.current_e) = mission.current;
    (plant.params.wind_n, plant.params.wind_e) = mission.wind;
    plant
}

/// The parameters of one ship's terms: (x, y, azimuth height, σ, heading, hull height,
/// along, across).
type ShipParams = (f64, f64, f64, f64, f64, f64, f64, f64);

/// The longest a ship's position is predicted ahead (s).
const LONGEST_PREDICTION: f64 = 120.0;

/// In how long (s) the craft at `x` would reach `ship`'s centre heading straight for it
/// at its present speed through the water (at least 1 m/s): the smaller root τ ≥ 0 of
/// |d + v_s τ| = U τ, d the ship's offset and v_s its velocity; 0 for a ship standing
/// still, [`LONGEST_PREDICTION`] when it outruns the craft or is farther.
fn meeting_time(ship: &Ship, t: f64, x: &SVector<f64, N>) -> f64 {
    if ship.speed == 0.0 {
        return 0.0;
    }
    let now = ship.pose(t);
    let (dn, de) = (now.x - x[S.x_pos], now.y - x[S.y_pos]);
    let (vn, ve) = (
        ship.speed * ship.heading.cos(),
        ship.speed * ship.heading.sin(),
    );
    let craft = x[S.u].hypot(x[S.v]).max(1.0);
    // (|v_s|² − U²) τ² + 2 (d·v_s) τ + |d|² = 0; a < 0 when the craft is the faster.
    let a = vn * vn + ve * ve - craft * craft;
    let b = 2.0 * (dn * vn + de * ve);
    let c = dn * dn + de * de;
    let disc = b * b - 4.0 * a * c;
    if !(a < 0.0 && disc >= 0.0) {
        return LONGEST_PREDICTION;
    }
    ((-b - disc.sqrt()) / (2.0 * a)).clamp(0.0, LONGEST_PREDICTION)
}

/// Sets each ship's obstacle term for the craft at `x` at time `t`.
pub(super) fn supervise(
    mission: &Mission,
    t: f64,
    x: &SVector<f64, N>,
    c: &mut FlopController<Catamaran, N, M>,
) -> Result<(), FlopError> {
    let terms = |k: usize| -> ShipParams {
        let Some(ship) = mission.ships.get(k) else {
            return (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0);
        };
        let near = ship.clearance(t, &craft_pose(x)) <= mission.sensing_range;
        // The azimuth term sees the ship where the craft would meet it, heading for it
        // at its speed; the position term, which looks at the craft `look` seconds
        // ahead, sees it where it will be then.
        let when = match mission.term {
            ShipTerm::Azimuth => t + meeting_time(ship, t, x),
            ShipTerm::Position { .. } => t + c.plant().params.look,
        };
        let at = ship.pose(when);
        let (sx, sy) = (at.x, at.y);
        let sigma =
            (mission.width_factor * ship.half_angle(when, x[S.x_pos], x[S.y_pos])).max(1e-3);
        let (along, across) = (ship.length / 2.0, ship.beam / 2.0);
        match mission.term {
            ShipTerm::Azimuth => {
                let weight = if near { mission.ship_weight } else { 0.0 };
                (sx, sy, weight, sigma, ship.heading, 0.0, along, across)
            }
            ShipTerm::Position { weight, margin } => {
                let weight = if near { weight } else { 0.0 };
                let (along, across) = (along + margin, across + margin);
                (sx, sy, 0.0, sigma, ship.heading, weight, along, across)
            }
        }
    };
    let (a, b) = (terms(0), terms(1));
    c.update_params(|p| {
        (
            p.ship1_x,
            p.ship1_y,
            p.ship1_k,
            p.ship1_sigma,
            p.ship1_psi,
            p.ship1_hull_k,
            p.ship1_along,
            p.ship1_across,
        ) = a;
        (
            p.ship2_x,
            p.ship2_y,
            p.ship2_k,
            p.ship2_sigma,
            p.ship2_psi,
            p.ship2_hull_k,
            p.ship2_along,
            p.ship2_across,
        ) = b;
    })
}

impl MissionOutcome {
    /// Whether the craft reached the target within the run and kept at least `margin`
    /// (m) from every hull on the way.
    pub fn succeeded(&self, margin: f64) -> bool {
        self.arrival.is_some() && self.clearance.iter().all(|c| *c >= margin)
    }
}

pub(super) fn measure(mission: &Mission, trajectory: Trajectory<N, M>) -> MissionOutcome {
    let mut arrival = None;
    let mut clearance = vec![f64::INFINITY; mission.ships.len()];
    for (t, x) in trajectory.t.iter().zip(&trajectory.x) {
        let to_go = (x[S.x_pos] - mission.target.0).hypot(x[S.y_pos] - mission.target.1);
        if arrival.is_none() && to_go <= mission.arrival_radius {
            arrival = Some(*t);
        }
        if arrival.is_none() {
            for (k, ship) in mission.ships.iter().enumerate() {
                clearance[k] = clearance[k].min(ship.clearance(*t, &craft_pose(x)));
            }
        }
    }
    MissionOutcome {
        arrival,
        clearance,
        trajectory,
    }
}
