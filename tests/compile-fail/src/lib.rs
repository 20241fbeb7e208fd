//! Nothing but a home for `tests/compile_fail.rs`: the cases of bad DSL input, each with
//! its expected diagnostic, in a crate whose only dependency is `flop-runtime` without
//! `std`, so that trybuild's own build of the dependencies is small.
#![no_std]
