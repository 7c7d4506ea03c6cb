//! Committing a group's trace files: each synced on its own thread, all put in place or none.

use crate::error::{Error, ErrorKind, Result};
use crate::sim;

/// Whether a group's synced trace files go into place, decided once for all of them: yes when
/// every run of the group finished its steps, no when a run failed or the group was dropped
/// (the temporaries are then removed), so a failed run puts none of its group's files in place.
/// Once it is open each file goes into place as soon as it is synced: a trace that then fails
/// to write (a full disk) is reported, and the others of the group are already in place.
#[derive(Default)]
pub(super) struct Gate {
    pub(super) open: std::sync::Mutex<Option<bool>>,
    pub(super) decided: std::sync::Condvar,
}

impl Gate {
    /// Decides; the first decision stands.
    pub(super) fn decide(&self, open: bool) {
        let mut g = self.open.lock().unwrap_or_else(|p| p.into_inner());
        if g.is_none() {
            *g = Some(open);
        }
        drop(g);
        self.decided.notify_all();
    }

    /// Waits for the decision.
    pub(super) fn wait(&self) -> bool {
        let mut g = self.open.lock().unwrap_or_else(|p| p.into_inner());
        loop {
            match *g {
                Some(open) => return open,
                None => g = self.decided.wait(g).unwrap_or_else(|p| p.into_inner()),
            }
        }
    }
}

/// A trace file being finished on its own thread: written and synced at once, renamed into
/// place when its group's [`Gate`] opens. Dropped unjoined, it closes the gate if it is still
/// undecided (the group did not finish) and joins the thread, so no file is written after the
/// drop returns.
pub(super) struct Commit {
    pub(super) name: String,
    pub(super) thread: Option<std::thread::JoinHandle<Result<()>>>,
    pub(super) gate: std::sync::Arc<Gate>,
}

impl Commit {
    /// Starts finishing `w`, the trace of run `name`.
    pub(super) fn start(
        name: &str,
        mut w: Box<dyn sim::FileObserver>,
        gate: &std::sync::Arc<Gate>,
    ) -> Result<Commit> {
        let g = gate.clone();
        let thread = std::thread::Builder::new()
            .name(format!("commit {name}"))
            .spawn(move || {
                let synced = w.finish_synced()?;
                drop(w);
                match synced {
                    Some(f) if g.wait() => f.persist(),
                    // Dropped: the temporary is removed.
                    _ => Ok(()),
                }
            })
            .map_err(|e| {
                // The writer went with the closure: its temporary is removed.
                Error::new(
                    ErrorKind::Io,
                    format!("could not start a thread to write the trace of `{name}`: {e}"),
                )
            })?;
        Ok(Commit {
            name: name.to_string(),
            thread: Some(thread),
            gate: gate.clone(),
        })
    }

    /// Waits for the thread: its outcome.
    pub(super) fn join(mut self) -> Result<()> {
        match self.thread.take() {
            Some(h) => h.join().unwrap_or_else(|_| {
                Err(Error::internal(format!(
                    "writing the trace of `{}` panicked",
                    self.name
                )))
            }),
            None => Ok(()),
        }
    }
}

impl Drop for Commit {
    fn drop(&mut self) {
        if let Some(h) = self.thread.take() {
            self.gate.decide(false);
            let _ = h.join();
        }
    }
}

/// Trace files still being committed (each on its own thread) while the caller goes on:
/// `compare` draws its figures meanwhile, since five day-long traces wait up to half a second
/// on the disk. [`PendingTraces::wait`] joins them and reports the first failure; dropped
/// unwaited, it still joins them, so no file is written after the caller returns.
#[must_use = "wait() reports whether the traces were written"]
pub(super) struct PendingTraces {
    pub(super) commits: Vec<Commit>,
    pub(super) gate: std::sync::Arc<Gate>,
}

impl PendingTraces {
    /// Lets the synced files go into place as soon as each is ready (the group finished).
    pub(super) fn release(&self) {
        self.gate.decide(true);
    }

    /// Waits for every commit; the first error in the scenario's order.
    pub(crate) fn wait(mut self) -> Result<()> {
        self.release();
        let mut first = Ok(());
        for c in self.commits.drain(..) {
            let r = c.join();
            if first.is_ok() {
                first = r;
            }
        }
        first
    }
}

/// The value of a call that returned `pending` commits, once they are all written.
pub(super) fn waited<T>((value, pending): (T, PendingTraces)) -> Result<T> {
    pending.wait()?;
    Ok(value)
}
