//! Progress bars, and SIGINT (Ctrl-C) and SIGTERM for the long-running
//! commands.
//!
//! Both signals raise one process-wide stop flag, which the commands poll
//! between events (every few thousand calendar entries) or between runs:
//! a command then flushes its whole rows, writes its summary marked
//! interrupted (and the checkpoint, when asked) and exits with `128 +` the
//! signal's number, 130 for SIGINT and 143 for SIGTERM, as a shell
//! reports a process killed by them. A second signal of either kind
//! while the first is being handled exits at once with that code.
//!
//! The handlers are `signal-hook`'s: they only store into atomics
//! (async-signal-safe), tell SIGINT from SIGTERM, and can be installed
//! more than once in one process (the tests run many commands in one).

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

/// The stop flag and the exit code of the signal that raised it.
struct Signals {
    stop: Arc<AtomicBool>,
    code: Arc<AtomicUsize>,
}

static SIGNALS: OnceLock<Signals> = OnceLock::new();

/// Installs the handlers (once) and returns the flag and the code.
fn signals() -> &'static Signals {
    SIGNALS.get_or_init(|| {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let stop = Arc::new(AtomicBool::new(false));
        let code = Arc::new(AtomicUsize::new(0));
        for (signal, exit) in [(SIGINT, 130), (SIGTERM, 143)] {
            // Order matters: the shutdown is checked before the flag is
            // raised, so the first signal only raises it.
            let installed =
                signal_hook::flag::register_conditional_shutdown(signal, exit as i32, stop.clone())
                    .and_then(|_| signal_hook::flag::register_usize(signal, code.clone(), exit))
                    .and_then(|_| signal_hook::flag::register(signal, stop.clone()));
            if let Err(e) = installed {
                eprintln!("warning: cannot handle signal {signal}: {e}");
            }
        }
        Signals { stop, code }
    })
}

/// The flag that SIGINT and SIGTERM raise (installing their handlers on
/// first use).
pub fn interrupt_flag() -> Arc<AtomicBool> {
    signals().stop.clone()
}

/// Whether SIGINT or SIGTERM has been received.
pub fn interrupted() -> bool {
    SIGNALS
        .get()
        .is_some_and(|s| s.stop.load(Ordering::Relaxed))
}

/// The exit code of an interrupted command: 130 after SIGINT, 143 after
/// SIGTERM (130 when no signal was seen).
pub fn interrupted_exit_code() -> u8 {
    match SIGNALS.get().map(|s| s.code.load(Ordering::Relaxed)) {
        Some(code) if code > 0 => code as u8,
        _ => 130,
    }
}

/// A progress bar of `len` steps drawn with `template` (indicatif's
/// syntax), or none when stderr is not a terminal (files, pipes, batch
/// jobs).
pub fn progress_bar(len: u64, template: &str) -> Option<indicatif::ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new(len);
        bar.set_style(
            indicatif::ProgressStyle::with_template(template)
                .expect("static template")
                .progress_chars("=> "),
        );
        bar
    })
}
