//! How long work tells the user how far it is.

/// Where long work reports its stage and notes; the CLI draws progress bars, a library caller
/// may ignore the counts.
pub trait Progress: Sync {
    /// A message for the user: which model is used, where it is cached, a warning.
    fn note(&self, message: &str);
    /// `done` of `total` steps of `stage` are finished.
    fn update(&self, stage: &str, done: usize, total: usize);
}

/// Notes go to standard error, counts nowhere.
pub struct Quiet;

impl Progress for Quiet {
    fn note(&self, message: &str) {
        eprintln!("{message}");
    }

    fn update(&self, _stage: &str, _done: usize, _total: usize) {}
}
