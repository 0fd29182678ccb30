//! A lock-free single-value buffer of `N` numbers: one writer publishes, any number of readers
//! take the newest complete value (a sequence lock over atomics: no lock, no allocation, no
//! `unsafe`). The movements thread publishes the setpoints through one, the control thread the
//! newest readings (for the supervisor and the movements) through another.

use std::sync::atomic::{AtomicU64, Ordering, fence};

/// The newest value of `N` `f64`s, written by one thread, read by others.
#[derive(Debug)]
pub struct SeqCell<const N: usize> {
    seq: AtomicU64,
    values: [AtomicU64; N],
}

impl<const N: usize> SeqCell<N> {
    /// A cell holding `initial`.
    #[must_use]
    pub fn new(initial: [f64; N]) -> Self {
        Self {
            seq: AtomicU64::new(0),
            values: initial.map(|v| AtomicU64::new(v.to_bits())),
        }
    }

    /// Publishes a new value. Only one thread may write a given cell.
    pub fn publish(&self, values: &[f64; N]) {
        let s = self.seq.load(Ordering::Relaxed);
        self.seq.store(s.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        for (cell, v) in self.values.iter().zip(values) {
            cell.store(v.to_bits(), Ordering::Relaxed);
        }
        self.seq.store(s.wrapping_add(2), Ordering::Release);
    }

    /// The newest complete value (retries while a write is under way; a writer never blocks).
    #[must_use]
    pub fn read(&self) -> [f64; N] {
        loop {
            let before = self.seq.load(Ordering::Acquire);
            if before % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            let out: [f64; N] =
                std::array::from_fn(|i| f64::from_bits(self.values[i].load(Ordering::Relaxed)));
            fence(Ordering::Acquire);
            if self.seq.load(Ordering::Relaxed) == before {
                return out;
            }
        }
    }

    /// How many values were published.
    #[must_use]
    pub fn version(&self) -> u64 {
        self.seq.load(Ordering::Acquire) / 2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reader_never_sees_a_torn_value() {
        let cell = SeqCell::<4>::new([0.0; 4]);
        std::thread::scope(|s| {
            s.spawn(|| {
                for i in 1..=20_000u32 {
                    let v = f64::from(i);
                    cell.publish(&[v, v, v, v]);
                }
            });
            for _ in 0..20_000 {
                let r = cell.read();
                assert!(r.iter().all(|&x| x == r[0]), "{r:?}");
            }
        });
        assert_eq!(cell.read(), [20_000.0; 4]);
        assert_eq!(cell.version(), 20_000);
    }
}
