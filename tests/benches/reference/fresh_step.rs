//! One control step from u_T, for the benches that run one controller over unrelated
//! states. Shared by `interleaved` and `models` through `#[path]`.

use flop_runtime::{FlopController, Plant, SVector};

/// One step of `controller` at `x` started from u_T (`reset` first); its first input,
/// 0 on an error. Over unrelated states, a step linearised at (or warm-started from)
/// the previous state's input would make a pass a recurrence in u: on the 13-state body
/// it drifted, after about 200 rounds, to inputs where the steps cost 3 × as much.
pub fn step_from_target<P: Plant<N, M>, const N: usize, const M: usize>(
    controller: &mut FlopController<P, N, M>,
    x: &SVector<f64, N>,
) -> f64 {
    controller.reset();
    controller.control(x).map_or(0.0, |u| u[0])
}
