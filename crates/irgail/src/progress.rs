//! Progress bars (hidden when asked to be quiet or when stderr is not a terminal).
//!
//! While an experiment runs, its overall bar and each stage's bar share one
//! [`indicatif::MultiProgress`] (see [`set_multi`]), so the stage bars appear under the overall
//! one instead of overwriting it.
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::Mutex;

static MULTI: Mutex<Option<MultiProgress>> = Mutex::new(None);

/// Routes every bar made from now on through `multi` (`None`: back to plain stderr).
pub fn set_multi(multi: Option<MultiProgress>) {
    *MULTI.lock().expect("progress lock") = multi;
}

/// A bar over `len` environment steps with ETA, rate and a message (e.g. the recent return).
pub fn bar(len: u64, quiet: bool) -> ProgressBar {
    styled(
        len,
        quiet,
        "{elapsed_precise} [{wide_bar}] {human_pos}/{human_len} steps  ETA {eta}  {msg}",
    )
}

/// A bar with its own template.
pub fn styled(len: u64, quiet: bool, template: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(len),
        if quiet {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(template)
            .expect("valid template")
            .progress_chars("=> "),
    );
    match (&*MULTI.lock().expect("progress lock"), quiet) {
        (Some(m), false) => m.add(bar),
        _ => bar,
    }
}
