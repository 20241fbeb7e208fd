//! The MRI-driven millirobot of thesis chapter 6: a capsule in silicone oil steered in
//! five degrees of freedom by three world-frame magnetic gradient forces on a magnet
//! near its nose (eq 138-147), controlled by FLOP re-linearised every step (eq 149-150).
//!
//! The plant is [`crate::rigid_bodies::MicroRobot`], in the invocation it shares with
//! the rocket. Units: millimetres, grams and seconds, so that forces are in µN, torques
//! in µN mm and the states of a robot a few millimetres long moving a few millimetres a
//! second are all of order one (`docs/theory.md` §25).
//!
//! The two robots, SFNU (it floats, nose up) and SSND (it sinks, nose down), are
//! [`Design`]s: their values and where they come from are in `docs/models/microrobot.md`.

pub mod baseline;
pub mod camera;
pub mod controllability;
pub mod flight;
pub mod mission;
pub mod paths;
pub mod pilot;

pub use crate::rigid_bodies::{MicroRobot, MicroRobotParams, MicroRobotStates};

/// The robot's states by name, for `x[S.pz]` rather than `x[2]`.
pub(crate) const S: MicroRobotStates = MicroRobot::STATE;

/// States: position (3), quaternion (4), body velocities (3), body rates (3).
pub const N: usize = 13;
/// Inputs: the gradient force along the world's x, y and z (µN).
pub const M: usize = 3;
/// The coils' largest continuous pull on the magnet (µN), thesis §6.5.2: a bound on the
/// force's norm, any direction.
pub const FORCE_LIMIT: f64 = 36.0;
/// The gradients' update period (s): 10 Hz (thesis §6.5.2).
pub const CONTROL_PERIOD: f64 = 0.1;

/// One of the thesis's two robot designs (§6.5.1, Tables 7-8).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(rename_all = "lowercase"))]
pub enum Design {
    /// Slightly floating, nose up: 145.09 mg in 153.25 mm³.
    Sfnu,
    /// Slightly sinking, nose down: 71.57 mg in 72.41 mm³.
    Ssnd,
}

/// What the thesis gives of a design, in millimetres and grams, distances from the
/// nose (the magnet's end).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignData {
    /// The mean mass of the 20 built robots (g), §6.5.1.
    pub mass: f64,
    /// The volume (mm³), Table 8.
    pub volume: f64,
    /// The centre of mass's distance from the nose (mm), measured (§6.5.1).
    pub centre_of_mass: f64,
    /// The centre of volume's (mm), Table 8.
    pub centre_of_volume: f64,
    /// The magnet cap's length (mm), Table 8.
    pub cap_length: f64,
    /// The magnet cavity's length (mm), Table 8.
    pub cavity_length: f64,
    /// The pitch the robot rests at in still oil (rad), §6.6.3: +40° SFNU, −10° SSND.
    pub resting_pitch: f64,
}

impl Design {
    /// Both designs.
    pub const ALL: [Design; 2] = [Design::Sfnu, Design::Ssnd];

    /// The design's name as the thesis writes it.
    pub fn name(self) -> &'static str {
        match self {
            Design::Sfnu => "SFNU",
            Design::Ssnd => "SSND",
        }
    }

    /// The thesis's data of the design.
    pub fn data(self) -> DesignData {
        match self {
            Design::Sfnu => DesignData {
                mass: 0.14509,
                volume: 153.25,
                centre_of_mass: 4.58,
                centre_of_volume: 4.55,
                cap_length: 0.8,
                cavity_length: 1.2,
                resting_pitch: 40f64.to_radians(),
            },
            Design::Ssnd => DesignData {
                mass: 0.07157,
                volume: 72.41,
                centre_of_mass: 4.79,
                centre_of_volume: 4.85,
                cap_length: 0.6,
                cavity_length: 1.3,
                resting_pitch: (-10f64).to_radians(),
            },
        }
    }

    /// The plant's parameters of the design: [`DesignData::params`] of its data.
    pub fn params(self) -> MicroRobotParams {
        self.data().params()
    }

    /// The plant of the design.
    pub fn plant(self) -> MicroRobot {
        MicroRobot {
            params: self.params(),
        }
    }
}

impl DesignData {
    /// The plant's parameters of these data (`docs/models/microrobot.md` derives each):
    /// - the length twice the centre of volume's distance from the nose (an outline
    ///   symmetric fore and aft; Table 8 lost the length), the diameter that of the
    ///   cylinder of that length and volume;
    /// - the magnet's centre behind the cap, half-way along its cavity;
    /// - the centre of volume's offset across the axis, which the thesis puts down to
    ///   manufacturing, chosen so that the robot rests at `resting_pitch`
    ///   ([`resting_offset`]): with both centres on the axis it would rest upright or
    ///   upside down.
    pub fn params(&self) -> MicroRobotParams {
        let length = 2.0 * self.centre_of_volume;
        let diameter = (4.0 * self.volume / (std::f64::consts::PI * length)).sqrt();
        let x_cov = self.centre_of_mass - self.centre_of_volume;
        MicroRobotParams {
            mass: self.mass,
            volume: self.volume,
            length,
            diameter,
            x_cov,
            z_cov: resting_offset(x_cov, self.resting_pitch),
            b_m: self.centre_of_mass - (self.cap_length + 0.5 * self.cavity_length),
            ..MicroRobotParams::default()
        }
    }
}

/// The offset across the axis (body z) of a centre of volume `x_cov` ahead of the
/// centre of mass that makes a robot rest, free in still oil, at `pitch` (rad):
/// z_cov = −x_cov / tan θ, from the balance of [`still_pitch`] with no force.
pub fn resting_offset(x_cov: f64, pitch: f64) -> f64 {
    -x_cov / pitch.tan()
}

/// The pitch (rad) at which a robot is still, neither rising nor turning, under a
/// world-vertical force `down` (µN, z down) on its magnet, roll 0 and yaw anywhere:
/// the stable zero of the moment about the centre of mass,
/// T(θ) = B (x_cov cos θ + z_cov sin θ) − b_m F cos θ = R cos(θ − φ),
/// with B the buoyancy and φ = atan2(B z_cov, B x_cov − b_m F); T falls through zero
/// at θ = φ + π/2. With `down` 0 it is the resting pitch; with the force that holds
/// the height, ([ρV − m] g), it is the only pitch at which the robot can hold its
/// height (`docs/theory.md` §25).
pub fn still_pitch(params: &MicroRobotParams, down: f64) -> f64 {
    let buoyancy = params.rho * params.volume * params.gravity;
    let along = buoyancy * params.x_cov - params.b_m * down;
    let across = buoyancy * params.z_cov;
    let pitch = across.atan2(along) + std::f64::consts::FRAC_PI_2;
    // Into (−π, π].
    if pitch > std::f64::consts::PI {
        pitch - std::f64::consts::TAU
    } else {
        pitch
    }
}

/// The world-vertical force (µN, z down) that holds a robot's height: its net
/// buoyancy, (ρV − m) g; positive (down) for a robot that floats.
pub fn holding_force(params: &MicroRobotParams) -> f64 {
    (params.rho * params.volume - params.mass) * params.gravity
}

/// The body's axis (nose direction) in the world frame: the first column of the
/// rotation of the quaternion `q` (q0 the scalar part).
pub fn axis(q: [f64; 4]) -> [f64; 3] {
    let (r11, _, _, r21, _, _, r31, _, _) =
        crate::rigid_bodies::rigid_body::rotation(q[0], q[1], q[2], q[3]);
    [r11, r21, r31]
}

/// Pitch (up positive, z down) and yaw of a direction in the world frame (rad): what
/// the cameras' direction vector gives (§6.3); roll is not observable.
pub fn pitch_yaw(direction: [f64; 3]) -> (f64, f64) {
    let [x, y, z] = direction;
    ((-z).atan2(x.hypot(y)), y.atan2(x))
}

/// The direction in the world frame of a pitch and a yaw (rad).
pub fn direction(pitch: f64, yaw: f64) -> [f64; 3] {
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [cp * cy, cp * sy, -sp]
}

/// The unit quaternion of yaw ψ, then pitch θ, then roll φ (z-y-x, the aerospace
/// order), q0 the scalar part.
pub fn quaternion(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (0.5 * roll).sin_cos();
    let (sp, cp) = (0.5 * pitch).sin_cos();
    let (sy, cy) = (0.5 * yaw).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

/// Roll, pitch and yaw (z-y-x) of a unit quaternion (rad).
pub fn euler_angles(q: [f64; 4]) -> (f64, f64, f64) {
    let [q0, q1, q2, q3] = q;
    let roll = (2.0 * (q0 * q1 + q2 * q3)).atan2(1.0 - 2.0 * (q1 * q1 + q2 * q2));
    let pitch = (2.0 * (q0 * q2 - q3 * q1)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (q0 * q3 + q1 * q2)).atan2(1.0 - 2.0 * (q2 * q2 + q3 * q3));
    (roll, pitch, yaw)
}
