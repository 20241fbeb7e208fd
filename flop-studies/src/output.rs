//! What the command-line programs print and write.
//!
//! - Printing: [`say!`](crate::say) prints a line to stdout and treats a closed stdout
//!   (`flop run … | head -1`) as the quiet end of the printed output, not of the run:
//!   the files are still written and the program ends with success. Any other failure
//!   to print does not hold up the files either: it is reported at the end
//!   ([`stdout_error`]).
//! - Files: every file is written to a temporary file in its directory and renamed into
//!   place, so a file is either complete or absent, never half-written. A command's
//!   files are one [`OutputSet`]: they are all rendered and staged first, then renamed
//!   in together; when any of them fails, none of the new files is left behind.
//! - Before a run, [`prepare_dir`] creates the output directory and probes that a file
//!   can be written there, so an unwritable `--out` is found before the work, not after.
//! - Numbers: [`fixed`] and [`shortest`] print floats compactly whatever their size.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use flop_runtime::{Plant, Trajectory};

use crate::files::stage;
pub use crate::files::write_atomic;

/// Set once stdout has been found closed or failing: the rest of the printed output is
/// dropped.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// The first failure to print other than a closed stdout, for [`stdout_error`].
static STDOUT_ERROR: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Prints a formatted line to stdout (as `println!` does) through [`print_line`]: a
/// closed stdout ends the printing quietly, and no failure to print holds up the work
/// or the files.
#[macro_export]
macro_rules! say {
    () => {
        $crate::output::print_line(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::output::print_line(format_args!($($arg)*))
    };
}

/// Prints `args` and a newline to stdout. Printing never stops the program: a closed
/// stdout (`BrokenPipe`: Rust ignores SIGPIPE, so printing to a closed pipe is an
/// error) is the quiet end of the printed output; any other failure ends it too and is
/// kept for [`stdout_error`], which the program reports once its files are written.
pub fn print_line(args: std::fmt::Arguments<'_>) {
    let mut line = args.to_string();
    line.push('\n');
    print_text(&line);
}

/// Prints `text` as it is (no newline added) to stdout, as [`print_line`] does.
pub fn print_text(text: &str) {
    print_to(&mut std::io::stdout().lock(), text.as_bytes());
}

/// The first failure to print to stdout other than a closed stdout (a full disk, say),
/// if any: the program should end with it as an error.
pub fn stdout_error() -> Option<String> {
    STDOUT_ERROR.lock().ok().and_then(|e| e.clone())
}

fn print_to(out: &mut impl Write, bytes: &[u8]) {
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return;
    }
    if let Err(e) = out.write_all(bytes).and_then(|()| out.flush()) {
        STDOUT_CLOSED.store(true, Ordering::Relaxed);
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            if let Ok(mut first) = STDOUT_ERROR.lock() {
                first.get_or_insert(format!("cannot print to stdout: {e}"));
            }
        }
    }
}

/// `x` with `decimals` decimals, as `{x:.decimals$}` prints it, unless |x| ≥ 10⁹: then
/// in the shortest exponent form (`1e308`, not 309 digits).
pub fn fixed(x: f64, decimals: usize) -> String {
    if x.is_finite() && x.abs() >= 1e9 {
        format!("{x:e}")
    } else {
        format!("{x:.decimals$}")
    }
}

/// `x` in the shortest form that reads back as `x`: as `{x}` prints it for
/// 10⁻⁵ ≤ |x| < 10⁹ (and 0), in exponent form outside (`1e308`, `1e-310`).
pub fn shortest(x: f64) -> String {
    if x.is_finite() && x != 0.0 && !(1e-5..1e9).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Creates `dir` (and its parents) and checks that a file can be written in it, by
/// writing and removing a small probe file: an unwritable `--out` is an error before
/// any work is done.
pub fn prepare_dir(dir: &Path) -> Result<(), String> {
    let advice = "choose a writable directory with --out DIR";
    std::fs::create_dir_all(dir).map_err(|e| {
        format!(
            "cannot create the output directory {}: {e}; {advice}",
            dir.display()
        )
    })?;
    let probe = dir.join(format!(".flop-probe-{}", std::process::id()));
    let written = std::fs::File::create(&probe).and_then(|mut f| f.write_all(b"probe"));
    let _ = std::fs::remove_file(&probe);
    written.map_err(|e| {
        format!(
            "cannot write in the output directory {}: {e}; {advice}",
            dir.display()
        )
    })
}

/// The files of one command, written together: [`add`](Self::add) stages each in a
/// temporary file of its directory, [`commit`](Self::commit) renames them all into
/// place. When staging or renaming fails, or the set is dropped uncommitted, the
/// temporary files are removed, and so are the files of the set already renamed in: a
/// failed command leaves none of its new files (files of the same names from an earlier
/// run are kept when the failure comes before the renames).
#[derive(Debug, Default)]
pub struct OutputSet {
    /// (temporary file, final path) of each staged file, in order.
    staged: Vec<(PathBuf, PathBuf)>,
}

impl OutputSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stages `bytes` as the file `path`.
    pub fn add(&mut self, path: PathBuf, bytes: &[u8]) -> Result<(), String> {
        let tmp = stage(&path, bytes)?;
        self.staged.push((tmp, path));
        Ok(())
    }

    /// Stages `traj` of plant `P` as CSV, with the plant's state and input names as the
    /// header, as the file `path`.
    pub fn add_trajectory<P: Plant<N, M>, const N: usize, const M: usize>(
        &mut self,
        path: PathBuf,
        traj: &Trajectory<N, M>,
    ) -> Result<(), String> {
        let bytes =
            trajectory_csv::<P, N, M>(traj).map_err(|e| format!("{}: {e}", path.display()))?;
        self.add(path, &bytes)
    }

    /// Renames every staged file into place, in order, and says so on stdout (`wrote
    /// PATH`). A directory in the way of any of them is found before the first rename.
    pub fn commit(mut self) -> Result<(), String> {
        if let Some((_, path)) = self.staged.iter().find(|(_, p)| p.is_dir()) {
            return Err(format!(
                "{}: a directory is in the way of this file: remove it or choose another --out",
                path.display()
            ));
        }
        let staged = std::mem::take(&mut self.staged);
        let mut done: Vec<PathBuf> = Vec::new();
        for (k, (tmp, path)) in staged.iter().enumerate() {
            if let Err(e) = std::fs::rename(tmp, path) {
                for p in &done {
                    let _ = std::fs::remove_file(p);
                }
                for (t, _) in &staged[k..] {
                    let _ = std::fs::remove_file(t);
                }
                return Err(format!(
                    "{}: {e} (none of this command's files were kept)",
                    path.display()
                ));
            }
            done.push(path.clone());
        }
        for path in &done {
            crate::say!("wrote {}", path.display());
        }
        Ok(())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        for (tmp, _) in &self.staged {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// Where a command writes its files: a directory (created and probed before the work,
/// [`prepare_dir`]) and the set of files it stages there, renamed into place together
/// when the command has succeeded ([`Output::commit`]): a refused or failed command
/// leaves none of its new files.
#[derive(Debug)]
pub struct Output {
    dir: PathBuf,
    set: OutputSet,
}

impl Output {
    /// The output of a command into `dir`, created and probed for writing.
    pub fn new(dir: PathBuf) -> Result<Output, crate::StudyError> {
        prepare_dir(&dir).map_err(crate::StudyError::Output)?;
        Ok(Output {
            dir,
            set: OutputSet::new(),
        })
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Stages `bytes` as the file `name` of the directory.
    pub fn add(&mut self, name: &str, bytes: &[u8]) -> Result<(), crate::StudyError> {
        self.set
            .add(self.dir.join(name), bytes)
            .map_err(crate::StudyError::Output)
    }

    /// Stages `traj` of plant `P` as the CSV file `name`, with the plant's state and
    /// input names as the header (and the phase and named penalty terms, when the
    /// trajectory has them), and says the controller's step times (median, 99th
    /// percentile, longest) when the run timed them, and how smooth each input's
    /// command was ([`flop_runtime::InputSmoothness`]).
    pub fn trajectory<P: Plant<N, M>, const N: usize, const M: usize>(
        &mut self,
        name: &str,
        traj: &Trajectory<N, M>,
    ) -> Result<(), crate::StudyError> {
        // The controller's step time, as acados and CasADi report their solver's: it
        // differs from run to run, so it is said, not written to the file.
        if let Some(times) = traj.step_time_summary() {
            crate::say!("{name}: controller step {times}");
        }
        // What an actuator would have had to follow, per input: every study says it,
        // so that a smooth summary figure cannot hide a chattering command.
        if traj.t.len() > 1 {
            for (input, s) in P::INPUT_NAMES.iter().zip(traj.input_smoothness()) {
                crate::say!("{name}: {input}: {s}");
            }
        }
        self.set
            .add_trajectory::<P, N, M>(self.dir.join(name), traj)
            .map_err(crate::StudyError::Output)
    }

    /// Stages a line chart of `series` as the SVG file `name`.
    pub fn chart(
        &mut self,
        name: &str,
        (title, x_label, y_label): (&str, &str, &str),
        series: &[crate::plot::Series],
    ) -> Result<(), crate::StudyError> {
        let svg = crate::plot::line_chart_svg(title, x_label, y_label, series)
            .map_err(|e| crate::StudyError::Output(format!("{name}: {e}")))?;
        self.add(name, svg.as_bytes())
    }

    /// Stages a chart of paths in a plane (one scale on both axes) as the SVG file
    /// `name`.
    pub fn path_chart(
        &mut self,
        name: &str,
        title: &str,
        series: &[crate::plot::Series],
    ) -> Result<(), crate::StudyError> {
        let svg = crate::plot::path_chart_svg(title, series)
            .map_err(|e| crate::StudyError::Output(format!("{name}: {e}")))?;
        self.add(name, svg.as_bytes())
    }

    /// Renames every staged file into place and says so (`wrote PATH`).
    pub fn commit(self) -> Result<(), crate::StudyError> {
        self.set.commit().map_err(crate::StudyError::Output)
    }
}

/// `traj` of plant `P` as CSV, with the plant's state and input names as the header.
fn trajectory_csv<P: Plant<N, M>, const N: usize, const M: usize>(
    traj: &Trajectory<N, M>,
) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    traj.write_csv(&mut bytes, &P::STATE_NAMES, &P::INPUT_NAMES)?;
    Ok(bytes)
}

/// Writes `traj` of plant `P` as CSV to `dir/name` (atomically, [`write_atomic`]), with
/// the plant's state and input names as the header, and says so on stdout.
pub fn write_trajectory<P: Plant<N, M>, const N: usize, const M: usize>(
    dir: &Path,
    name: &str,
    traj: &Trajectory<N, M>,
) -> Result<(), String> {
    let path = dir.join(name);
    let bytes = trajectory_csv::<P, N, M>(traj).map_err(|e| format!("{}: {e}", path.display()))?;
    write_atomic(&path, &bytes)?;
    crate::say!("wrote {}", path.display());
    Ok(())
}

/// The progress bar of a campaign of `runs` runs (on stderr, drawn only on a terminal):
/// the bar, the runs done, the time elapsed and the estimated time left.
pub fn progress_bar(runs: u64) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(runs);
    bar.set_style(progress_style());
    bar
}

/// The style of [`progress_bar`]: `[####----] 120/1000 runs, 00:00:04 elapsed, ETA
/// 00:00:29`.
pub fn progress_style() -> indicatif::ProgressStyle {
    indicatif::ProgressStyle::with_template(PROGRESS_TEMPLATE)
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("#>-")
}

const PROGRESS_TEMPLATE: &str =
    "[{wide_bar}] {pos}/{len} runs, {elapsed_precise} elapsed, ETA {eta_precise}";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_numbers_print_compactly_and_figures_as_before() {
        assert_eq!(fixed(1e308, 6), "1e308");
        assert_eq!(fixed(-7.476e46, 5), "-7.476e46");
        assert_eq!(fixed(0.789_494, 5), "0.78949");
        assert_eq!(fixed(-1_234.759_08, 1), "-1234.8");
        assert_eq!(shortest(1e308), "1e308");
        assert_eq!(shortest(1e-310), "1e-310");
        assert_eq!(shortest(0.296_225_059_824_521_85), "0.29622505982452185");
        assert_eq!(shortest(5.0), "5");
        assert_eq!(shortest(f64::INFINITY), "inf");
    }

    /// A terminal that keeps what is drawn on it.
    #[derive(Debug, Clone, Default)]
    struct Screen(std::sync::Arc<std::sync::Mutex<String>>);

    impl indicatif::TermLike for Screen {
        fn width(&self) -> u16 {
            100
        }
        fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn write_line(&self, s: &str) -> std::io::Result<()> {
            self.write_str(s)
        }
        fn write_str(&self, s: &str) -> std::io::Result<()> {
            self.0.lock().unwrap().push_str(s);
            Ok(())
        }
        fn clear_line(&self) -> std::io::Result<()> {
            Ok(())
        }
        fn flush(&self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn the_campaign_progress_shows_an_eta() {
        let screen = Screen::default();
        let bar = progress_bar(1000);
        bar.set_draw_target(indicatif::ProgressDrawTarget::term_like(Box::new(
            screen.clone(),
        )));
        bar.inc(10);
        bar.tick();
        let drawn = screen.0.lock().unwrap().clone();
        assert!(
            drawn.contains("10/1000 runs") && drawn.contains("ETA "),
            "{drawn}"
        );
    }

    #[test]
    fn a_closed_stdout_is_a_quiet_end() {
        struct Closed;
        impl Write for Closed {
            fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
                Err(std::io::ErrorKind::BrokenPipe.into())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        print_to(&mut Closed, b"x\n");
        assert_eq!(stdout_error(), None, "a closed stdout is no error");
    }

    #[test]
    fn a_failed_set_leaves_none_of_its_files() {
        let dir = std::env::temp_dir().join(format!("flop-output-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("b.svg/in-the-way")).unwrap();
        let mut set = OutputSet::new();
        set.add(dir.join("a.csv"), b"1,2\n").unwrap();
        set.add(dir.join("b.svg"), b"<svg/>").unwrap();
        assert!(set.commit().unwrap_err().contains("b.svg"));
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, ["b.svg"], "only the directory in the way is left");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
