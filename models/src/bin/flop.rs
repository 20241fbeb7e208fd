//! `flop`: the thesis's studies from the command line. It knows no model by name: the
//! registry (`models::studies::ALL`) lists them, and `flop_studies` parses and
//! dispatches (`flop list`, `flop run MODEL`, …; `docs/cli.md`).

fn main() -> std::process::ExitCode {
    flop_studies::main("flop", models::studies::all())
}
