//! A sink that writes on its own thread, so that formatting and I/O overlap with the run.

use std::io;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use super::TraceSink;

/// What the caller sends the writer thread.
enum Msg {
    /// Rows, one `Vec` per column (recycled through the return channel).
    Rows(Vec<Vec<f64>>),
    /// Flush, then answer on the return channel.
    Flush,
}

/// Wraps a sink so that its work happens on a thread of its own: [`TraceSink::write_rows`] copies
/// the columns into one of two recycled buffers and hands it over (the runner's chunk is then free
/// again at once), and the thread formats and writes while the run goes on. On a 2-core machine
/// this takes the trace's formatting (for CSV, most of a whole process's time) off the run's
/// critical path.
///
/// An error of the inner sink (a full disk) comes back at the next call, so a run stops one
/// chunk after the disk filled at most. [`TraceSink::flush`] waits until everything handed over
/// has been written and flushed; [`TraceSink::finish`] and [`ThreadedSink::into_inner`] end the
/// thread.
pub struct ThreadedSink<S: TraceSink + Send + 'static> {
    tx: Option<SyncSender<Msg>>,
    /// Buffers coming back for reuse, and flush answers.
    back: Receiver<Back>,
    spare: Vec<Vec<Vec<f64>>>,
    thread: Option<JoinHandle<(S, io::Result<()>)>>,
    failed: Option<io::Error>,
}

enum Back {
    Buffer(Vec<Vec<f64>>),
    Flushed(io::Result<()>),
}

impl<S: TraceSink + Send + 'static> std::fmt::Debug for ThreadedSink<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ThreadedSink")
            .field("running", &self.thread.is_some())
            .finish_non_exhaustive()
    }
}

impl<S: TraceSink + Send + 'static> ThreadedSink<S> {
    /// Starts the writer thread around `inner`.
    ///
    /// # Errors
    /// If the operating system cannot start a thread.
    pub fn new(mut inner: S) -> io::Result<Self> {
        let (tx, rx) = sync_channel::<Msg>(2);
        let (back_tx, back) = sync_channel::<Back>(4);
        let thread = std::thread::Builder::new()
            .name("trace-writer".to_owned())
            .spawn(move || {
                let mut result = Ok(());
                for msg in rx {
                    match msg {
                        Msg::Rows(cols) => {
                            if result.is_ok() {
                                let views: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
                                result = inner.write_rows(&views);
                            }
                            let _ = back_tx.send(Back::Buffer(cols));
                        }
                        Msg::Flush => {
                            let r = match &result {
                                Ok(()) => inner.flush(),
                                Err(e) => Err(io::Error::new(e.kind(), e.to_string())),
                            };
                            let _ = back_tx.send(Back::Flushed(r));
                        }
                    }
                }
                (inner, result)
            })?;
        Ok(Self {
            tx: Some(tx),
            back,
            spare: Vec::new(),
            thread: Some(thread),
            failed: None,
        })
    }

    fn take_error(&mut self) -> io::Result<()> {
        match self.failed.take() {
            Some(e) => {
                let copy = io::Error::new(e.kind(), e.to_string());
                self.failed = Some(e);
                Err(copy)
            }
            None => Ok(()),
        }
    }

    /// Collects buffers that came back (and notes an error the thread reported).
    fn collect(&mut self, wait_for_flush: bool) -> io::Result<()> {
        loop {
            let msg = if wait_for_flush {
                self.back.recv().ok()
            } else {
                self.back.try_recv().ok()
            };
            match msg {
                Some(Back::Buffer(b)) => self.spare.push(b),
                Some(Back::Flushed(r)) => {
                    if let Err(e) = r {
                        self.failed = Some(e);
                    }
                    if wait_for_flush {
                        return self.take_error();
                    }
                }
                None if wait_for_flush => {
                    return Err(io::Error::other("the trace writer thread ended"));
                }
                None => return self.take_error(),
            }
        }
    }

    /// Ends the thread and returns the inner sink (after its last write; not finished).
    ///
    /// # Errors
    /// The first error of the inner sink, or a panic of the thread.
    pub fn into_inner(mut self) -> io::Result<S> {
        let (inner, result) = self.stop()?;
        result.map(|()| inner)
    }

    fn stop(&mut self) -> io::Result<(S, io::Result<()>)> {
        drop(self.tx.take());
        let handle = self
            .thread
            .take()
            .ok_or_else(|| io::Error::other("the trace writer thread has already ended"))?;
        handle
            .join()
            .map_err(|_| io::Error::other("the trace writer thread panicked"))
    }
}

impl<S: TraceSink + Send + 'static> TraceSink for ThreadedSink<S> {
    fn write_rows(&mut self, columns: &[&[f64]]) -> io::Result<()> {
        self.collect(false)?;
        let Some(tx) = &self.tx else {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "write after finish",
            ));
        };
        let mut buf = self.spare.pop().unwrap_or_default();
        buf.resize_with(columns.len(), Vec::new);
        for (b, c) in buf.iter_mut().zip(columns) {
            b.clear();
            b.extend_from_slice(c);
        }
        tx.send(Msg::Rows(buf))
            .map_err(|_| io::Error::other("the trace writer thread ended"))?;
        Ok(())
    }

    fn flush(&mut self) -> io::Result<()> {
        let Some(tx) = &self.tx else {
            return Ok(());
        };
        tx.send(Msg::Flush)
            .map_err(|_| io::Error::other("the trace writer thread ended"))?;
        self.collect(true)
    }

    fn finish(&mut self) -> io::Result<()> {
        if self.thread.is_none() {
            return Ok(());
        }
        let (mut inner, result) = self.stop()?;
        result?;
        inner.finish()
    }
}

impl<S: TraceSink + Send + 'static> Drop for ThreadedSink<S> {
    fn drop(&mut self) {
        let _ = self.stop();
    }
}
