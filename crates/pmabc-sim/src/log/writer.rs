//! The CSV log with its formatting on a writer thread ([`ThreadedCsvLog`]).
//!
//! Formatting the rows is most of a logged run's observation cost (≈ 310 instructions per
//! number through [`crate::decimal::push_display`], 79 numbers per row; docs/performance.md):
//! this observer only appends each logged row's raw numbers to a batch on the simulation
//! thread, and a writer thread formats and writes them. The writer sees the calls of
//! [`CsvLog`] in the same order (the header, one `write_all` per row, a flush at the end, a
//! second one in `into_inner`), so the file is byte-identical and an I/O error surfaces the
//! same way: the first error is kept, nothing is written after it, the run goes on, and
//! [`ThreadedCsvLog::into_inner`] returns the error.
//!
//! Memory is bounded: at most `queue` full batches ([`QUEUE`] by default) wait in the channel
//! (the simulation blocks when the writer falls that far behind), and the writer hands spent
//! buffers back for reuse. Crash safety is the synchronous log's: [`Observer::finish`] and
//! `Drop` (also while the simulation thread unwinds from a panic) send the partial batch,
//! close the channel and join the thread, so every row observed before is written and
//! flushed. If the thread cannot be started the log formats on the caller's thread instead,
//! exactly as [`CsvLog`] does.

use super::{push_csv_line, push_row, write_header, CsvLog, COLUMNS};
use crate::runner::{Observer, RunResult, StepView};
use std::io::{self, Write};
use std::sync::mpsc::{channel, sync_channel, Receiver, Sender, SyncSender};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;

/// Rows per batch: 256 rows × 79 numbers × 8 B ≈ 162 kB, so the channel's cost vanishes (40
/// messages for the 10,001 rows of S1) while a batch stays small against the caches.
pub const BATCH_ROWS: usize = 256;
/// Full batches that may wait in the channel: with the batch being filled, the one being
/// written and the spent ones, at most `QUEUE + 3` buffers (≈ 1.1 MB) ever exist.
pub const QUEUE: usize = 4;

/// What the writer thread hands back when it ends: the writer and its first error.
type Done<W> = (W, Option<io::Error>);

/// CSV writer observer whose rows are formatted and written on a separate thread (see the
/// module docs); same arguments and same output as [`CsvLog`].
pub struct ThreadedCsvLog<W: Write + Send + 'static> {
    every: u64,
    q: f64,
    state: State<W>,
}

enum State<W: Write + Send + 'static> {
    /// The writer thread runs.
    Thread(Pipe<W>),
    /// The thread could not be started: the synchronous log does the work.
    Sync(CsvLog<W>),
    /// The thread has ended: its writer (none if it panicked) and first error.
    Finished(Option<W>, Option<io::Error>),
    /// Moved out by `into_inner`.
    Taken,
}

struct Pipe<W> {
    /// Length of a full batch, in numbers.
    batch_len: usize,
    /// Raw numbers of the rows not yet sent, [`COLUMNS`]`.len()` per row.
    batch: Vec<f64>,
    /// `None` once the writer has stopped on an error (nothing more is sent).
    tx: Option<SyncSender<Vec<f64>>>,
    /// Spent buffers coming back from the writer.
    spare: Receiver<Vec<f64>>,
    thread: JoinHandle<Done<W>>,
}

impl<W> Pipe<W> {
    /// Send the batch (if it has rows) and start an empty one, reusing a spent buffer.
    fn send(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        let next = self
            .spare
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(self.batch_len));
        let full = std::mem::replace(&mut self.batch, next);
        if let Some(tx) = &self.tx {
            if tx.send(full).is_err() {
                // The writer ended on an I/O error; it writes nothing more (CsvLog neither).
                self.tx = None;
            }
        }
    }

    /// Send what is left, close the channel and wait for the writer.
    fn finish(mut self) -> (Option<W>, Option<io::Error>) {
        self.send();
        drop(self.tx.take());
        match self.thread.join() {
            Ok((w, e)) => (Some(w), e),
            Err(_) => (
                None,
                Some(io::Error::other("the CSV writer thread panicked")),
            ),
        }
    }
}

/// The writer thread: the header, then every row of every batch in order, then a flush; it
/// stops at the first error (dropping the receiver, which tells the sender).
fn write_batches<W: Write>(mut out: W, rx: Receiver<Vec<f64>>, back: Sender<Vec<f64>>) -> Done<W> {
    if let Err(e) = write_header(&mut out) {
        return (out, Some(e));
    }
    let mut line = Vec::with_capacity(32 * COLUMNS.len());
    for mut batch in rx.iter() {
        for row in batch.chunks_exact(COLUMNS.len()) {
            line.clear();
            push_csv_line(&mut line, row);
            if let Err(e) = out.write_all(&line) {
                return (out, Some(e));
            }
        }
        batch.clear();
        // The simulation may have finished already; then the buffer is simply freed.
        let _ = back.send(batch);
    }
    let e = out.flush().err();
    (out, e)
}

impl<W: Write + Send + 'static> ThreadedCsvLog<W> {
    /// A log writing every `every` steps; `q` is the controller's recoil constant Q \[m\], used
    /// to report the true χ = d/Q beside χ̂.
    pub fn new(out: W, every: u64, q: f64) -> Self {
        Self::with_batch(out, every, q, BATCH_ROWS, QUEUE)
    }

    /// [`ThreadedCsvLog::new`] with `rows` rows per batch and at most `queue` full batches
    /// waiting in the channel (each at least 1).
    pub fn with_batch(out: W, every: u64, q: f64, rows: usize, queue: usize) -> Self {
        let batch_len = rows.max(1) * COLUMNS.len();
        let (tx, rx) = sync_channel::<Vec<f64>>(queue.max(1));
        let (back, spare) = channel::<Vec<f64>>();
        // The writer goes through a slot so that it can be taken back if the thread cannot
        // be started (a failed spawn drops its closure).
        let slot = Arc::new(Mutex::new(Some(out)));
        let theirs = Arc::clone(&slot);
        let spawned = std::thread::Builder::new()
            .name("pmabc-csv".into())
            .spawn(move || {
                let out = theirs
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .take()
                    .expect("the writer is in the slot until the thread takes it");
                drop(theirs);
                write_batches(out, rx, back)
            });
        let state = match spawned {
            Ok(thread) => State::Thread(Pipe {
                batch_len,
                batch: Vec::with_capacity(batch_len),
                tx: Some(tx),
                spare,
                thread,
            }),
            Err(_) => {
                let out = slot
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .take()
                    .expect("a thread that never started did not take the writer");
                State::Sync(CsvLog::new(out, every, q))
            }
        };
        Self {
            every: every.max(1),
            q,
            state,
        }
    }

    /// End the writer thread (if it still runs) and keep its result.
    fn end(&mut self) {
        if let State::Thread(_) = self.state {
            let State::Thread(pipe) = std::mem::replace(&mut self.state, State::Taken) else {
                unreachable!("matched above")
            };
            let (w, e) = pipe.finish();
            self.state = State::Finished(w, e);
        }
    }

    /// Wait for every row to be written, flush and return the writer, or the first I/O error.
    pub fn into_inner(mut self) -> io::Result<W> {
        self.end();
        match std::mem::replace(&mut self.state, State::Taken) {
            State::Sync(log) => log.into_inner(),
            State::Finished(_, Some(e)) => Err(e),
            State::Finished(Some(mut w), None) => {
                w.flush()?;
                Ok(w)
            }
            State::Finished(None, None) | State::Thread(_) | State::Taken => {
                unreachable!("ended above; a writer is missing only with an error")
            }
        }
    }
}

impl<W: Write + Send + 'static> Observer for ThreadedCsvLog<W> {
    fn observe(&mut self, v: &StepView<'_>) {
        match &mut self.state {
            // The failing step of a stopped run is always logged.
            State::Thread(pipe) if v.k.is_multiple_of(self.every) || v.last => {
                if pipe.tx.is_none() {
                    return;
                }
                push_row(&mut pipe.batch, v, self.q);
                if pipe.batch.len() >= pipe.batch_len {
                    pipe.send();
                }
            }
            State::Sync(log) => log.observe(v),
            _ => {}
        }
    }

    fn finish(&mut self, r: &RunResult) {
        match &mut self.state {
            State::Sync(log) => log.finish(r),
            _ => self.end(),
        }
    }
}

impl<W: Write + Send + 'static> Drop for ThreadedCsvLog<W> {
    fn drop(&mut self) {
        // Every row observed so far reaches the writer, which flushes it (a panicking run
        // keeps its log, as with CsvLog, whose BufWriter flushes on drop).
        self.end();
    }
}
