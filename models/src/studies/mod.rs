//! The registry: every study of the thesis in one list, which `flop` (and its `list`
//! and `expand`), the tests and the benches read. Each study is one implementation of
//! [`flop_studies::Study`] in a file of its own here; adding a model is its file and
//! one line of [`ALL`].

pub mod car;
pub mod cartpole;
pub mod catamaran;
pub mod microrobot;
pub mod rocket;
pub mod scalar;
pub mod timing;

use flop_studies::AnyStudy;

/// Every study, in the thesis's order. A slice, so that a new study is one line here.
pub static ALL: &[&dyn AnyStudy] = &[
    &scalar::ScalarStudy,
    &cartpole::CartPoleStudy,
    &car::CarStudy,
    &catamaran::CatamaranStudy,
    &rocket::RocketStudy,
    &microrobot::MicroRobotStudy,
];

/// Every study, in the thesis's order ([`ALL`]).
pub fn all() -> &'static [&'static dyn AnyStudy] {
    ALL
}
