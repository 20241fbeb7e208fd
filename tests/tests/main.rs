//! Every workspace test but the allocation counter's, in one binary: one link instead of
//! forty (`cargo test -p tests`; one file with `cargo test -p tests --test integration
//! car::`). `no_allocation.rs` stays a binary of its own: its counting allocator is the
//! whole binary's.

mod common;

mod actuators;
mod car;
mod car_derivatives;
mod catamaran;
mod catamaran_mission;
mod controller;
mod cornering_fair;
mod derivatives;
mod engine_fuzz;
mod engine_properties;
mod error_variants;
mod estimator;
mod kinks;
mod laps;
mod laws;
mod local_loop;
mod lqr;
mod microrobot;
mod names;
mod nmpc;
mod obstacles;
mod offset_free;
mod penalty_terms;
mod phases;
mod records;
mod reference_controllers;
mod references;
mod rigid_body;
mod robustness;
mod rocket;
mod rocket_mission;
mod running;
mod saturation;
mod sensors;
mod simulator;
mod smoothness;
mod snapshots;
mod structured_solve;
mod swingup;
mod task_space;
mod tracking;
mod traffic;
mod tuning;
