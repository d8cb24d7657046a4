//! Progress bars for long work: the libraries report `(done, total)` through callbacks and the
//! CLI draws them.

use indicatif::{ProgressBar, ProgressStyle};
use std::sync::Mutex;

/// A bar with a message, counts, elapsed time and an estimate of the rest.
pub fn bar(message: &str, total: usize) -> ProgressBar {
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg:>12} [{bar:30}] {pos}/{len} {elapsed_precise} (eta {eta})",
        )
        .expect("the template is valid")
        .progress_chars("=> "),
    );
    bar.set_message(message.to_owned());
    bar
}

/// One progress bar per stage of long work, replaced when the stage changes; the callbacks of
/// the libraries report `(stage, done, total)` to [`StageBars::update`].
#[derive(Default)]
pub struct StageBars {
    current: Mutex<Option<(String, ProgressBar)>>,
}

impl StageBars {
    /// Shows that `done` of `total` of `stage` are finished.
    pub fn update(&self, stage: &str, done: usize, total: usize) {
        let mut current = self.current.lock().unwrap_or_else(|p| p.into_inner());
        if current.as_ref().is_none_or(|(shown, _)| shown != stage) {
            if let Some((_, old)) = current.take() {
                old.finish_and_clear();
            }
            *current = Some((stage.to_owned(), bar(stage, total)));
        }
        if let Some((_, bar)) = current.as_ref() {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        }
    }

    /// Clears the last bar.
    pub fn finish(self) {
        if let Some((_, bar)) = self.current.into_inner().unwrap_or_else(|p| p.into_inner()) {
            bar.finish_and_clear();
        }
    }
}

impl skillseg_frontend::Progress for StageBars {
    fn note(&self, message: &str) {
        let current = self.current.lock().unwrap_or_else(|p| p.into_inner());
        match current.as_ref() {
            Some((_, bar)) => bar.suspend(|| eprintln!("{message}")),
            None => eprintln!("{message}"),
        }
    }

    fn update(&self, stage: &str, done: usize, total: usize) {
        StageBars::update(self, stage, done, total);
    }
}

/// Runs long work with a progress bar per stage, cleared at the end.
pub fn with_bars<T>(work: impl FnOnce(&StageBars) -> T) -> T {
    let bars = StageBars::default();
    let result = work(&bars);
    bars.finish();
    result
}
