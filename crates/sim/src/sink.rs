//! Where a run's rows go as it records them: the runner hands over chunks of rows, in columns.

/// A destination for trace rows, written chunk by chunk while a run goes.
pub trait TraceSink {
    /// Equal-length columns in the order of the channel names given at construction
    /// ([`crate::Channel::ALL`] for the runner).
    ///
    /// # Errors
    /// Any I/O error of the destination.
    fn write_rows(&mut self, columns: &[&[f64]]) -> std::io::Result<()>;
    /// Flushes everything written so far (for SIGINT/SIGTERM and failures).
    ///
    /// # Errors
    /// Any I/O error of the destination.
    fn flush(&mut self) -> std::io::Result<()>;
    /// Ends the output and flushes.
    ///
    /// # Errors
    /// Any I/O error of the destination.
    fn finish(&mut self) -> std::io::Result<()>;
}
