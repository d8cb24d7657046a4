//! Progress bars for long work: the libraries report `(done, total)` through callbacks and the
//! CLI draws them.

use indicatif::{ProgressBar, ProgressStyle};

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
