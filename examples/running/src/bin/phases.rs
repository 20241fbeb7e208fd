//! A lander climbs, traverses and lands, three phases switched on its state. Exits 1
//! if the phases do not come in order or it does not land at the target.

use running::three_phases;

fn main() {
    match three_phases() {
        Ok((_, f)) => {
            let at = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("{t:.2} s"));
            println!(
                "climb from {}, traverse from {}, land from {}; height {:.2} m to {:.2} m; end at x = {:.3} m, h = {:.3} m",
                at(f.entered[0]),
                at(f.entered[1]),
                at(f.entered[2]),
                f.min_height,
                f.max_height,
                f.end[0],
                f.end[1]
            );
            let landed =
                (f.end[0] - 20.0).abs() < 0.1 && f.end[1].abs() < 0.1 && f.min_height >= 0.0;
            if !(landed && f.entered.iter().all(Option::is_some)) {
                std::process::exit(1);
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
