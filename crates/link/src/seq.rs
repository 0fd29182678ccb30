//! Sequence tracking of received sensor frames: what is used, what was lost, late or duplicated.

use crate::LinkStats;

/// How many frames behind the newest one a duplicate can still be told from a late frame.
pub const SEQ_WINDOW: u64 = 64;

/// Follows the sequence numbers of received frames (from 0, +1 per frame) and counts, in
/// [`LinkStats`]:
///
/// - a frame newer than the newest seen is used; the numbers skipped are counted as lost;
/// - a frame equal to one already seen is duplicated: counted, not used;
/// - a frame older than the newest seen, not seen before, is late (reordered): counted, not used,
///   and no longer counted as lost (it did arrive). More than [`SEQ_WINDOW`] frames behind, a late
///   frame cannot be told from a duplicate: it is counted late and stays counted as lost.
///
/// No allocation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SeqTracker {
    newest: Option<u64>,
    /// Bit `i` set: frame `newest - i` was received.
    window: u64,
}

impl SeqTracker {
    /// A tracker that has seen nothing; the first frame expected is 0.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The newest sequence number used so far.
    #[must_use]
    pub fn newest(&self) -> Option<u64> {
        self.newest
    }

    /// Notes a received frame's sequence number and counts it in `stats`; `true` when the frame is
    /// to be used (it is the newest so far).
    pub fn observe(&mut self, seq: u64, stats: &mut LinkStats) -> bool {
        let Some(newest) = self.newest else {
            stats.frames_lost += seq;
            stats.frames_received += 1;
            self.newest = Some(seq);
            self.window = 1;
            return true;
        };
        if seq > newest {
            let ahead = seq - newest;
            stats.frames_lost += ahead - 1;
            stats.frames_received += 1;
            self.window = if ahead >= SEQ_WINDOW {
                0
            } else {
                self.window << ahead
            } | 1;
            self.newest = Some(seq);
            return true;
        }
        let behind = newest - seq;
        if behind < SEQ_WINDOW {
            let bit = 1u64 << behind;
            if self.window & bit != 0 {
                stats.frames_duplicated += 1;
            } else {
                self.window |= bit;
                stats.frames_late += 1;
                stats.frames_lost = stats.frames_lost.saturating_sub(1);
            }
        } else {
            stats.frames_late += 1;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(seqs: &[u64]) -> (LinkStats, Vec<u64>) {
        let mut t = SeqTracker::new();
        let mut s = LinkStats::default();
        let used = seqs
            .iter()
            .copied()
            .filter(|&q| t.observe(q, &mut s))
            .collect();
        (s, used)
    }

    #[test]
    fn in_order_frames_are_all_used() {
        let (s, used) = run(&[0, 1, 2, 3]);
        assert_eq!(used, [0, 1, 2, 3]);
        assert_eq!(s.frames_received, 4);
        assert_eq!(
            (s.frames_lost, s.frames_late, s.frames_duplicated),
            (0, 0, 0)
        );
    }

    #[test]
    fn gaps_are_lost_duplicates_and_late_frames_are_counted_not_used() {
        let (s, used) = run(&[0, 3, 3, 1, 1, 4, 2]);
        assert_eq!(used, [0, 3, 4]);
        assert_eq!(s.frames_received, 3);
        // 1 and 2 arrived late: no longer lost.
        assert_eq!(s.frames_lost, 0);
        assert_eq!(s.frames_late, 2);
        assert_eq!(s.frames_duplicated, 2);
    }

    #[test]
    fn frames_missing_before_the_first_and_far_behind_are_counted() {
        let (s, used) = run(&[5, 200, 100, 200]);
        assert_eq!(used, [5, 200]);
        assert_eq!(s.frames_lost, 5 + 194);
        assert_eq!(s.frames_late, 1);
        assert_eq!(s.frames_duplicated, 1);
    }
}
