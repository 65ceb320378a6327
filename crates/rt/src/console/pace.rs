//! How often one event stream sends, adapted to what its reader keeps up with.
//!
//! Every viewer's stream (its own connection thread) starts at [`FASTEST`] (about the frames'
//! own period). A write that takes longer than half the interval (the socket's buffer is full:
//! the browser, or the network, reads more slowly than frames come) doubles the interval, up to
//! [`SLOWEST`]; after [`CALM`] writes in a row that each took less than a tenth of it, the interval
//! halves again. While the interval is longer than the frames' period, frames gather between two
//! sends, and the stream **decimates**: it sends only the newest (the counters, histogram and
//! peaks in a frame are cumulative, so only trace points are lost) and counts the others as
//! skipped. A stream whose reader stops altogether is closed by the socket's write timeout
//! ([`WRITE_TIMEOUT`]), so that it cannot keep a thread blocked for ever. None of this touches the
//! loop, nor the other viewers.

use std::time::Duration;

/// The shortest interval between two sends of a stream.
pub const FASTEST: Duration = Duration::from_millis(40);

/// The longest.
pub const SLOWEST: Duration = Duration::from_millis(1000);

/// Fast writes in a row before the interval halves.
pub const CALM: u32 = 10;

/// A write to a reader that has stopped reading gives up after this long (the stream closes).
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(2);

/// One stream's pace (see the module's documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pace {
    interval: Duration,
    calm: u32,
}

impl Default for Pace {
    fn default() -> Self {
        Pace {
            interval: FASTEST,
            calm: 0,
        }
    }
}

impl Pace {
    /// The time to wait before the next send.
    pub fn interval(&self) -> Duration {
        self.interval
    }

    /// Whether the stream sends only the newest of the frames gathered since its last send.
    pub fn decimating(&self) -> bool {
        self.interval > FASTEST
    }

    /// A send that took `took` (its writes and flush).
    pub fn sent(&mut self, took: Duration) {
        if took > self.interval / 2 {
            self.interval = (self.interval * 2).min(SLOWEST);
            self.calm = 0;
        } else if took < self.interval / 10 {
            self.calm += 1;
            if self.calm >= CALM {
                self.interval = (self.interval / 2).max(FASTEST);
                self.calm = 0;
            }
        } else {
            self.calm = 0;
        }
    }
}

/// Which of `pending` frames (oldest first) a stream sends now: all of them, or, when it
/// decimates, only the newest. The number skipped is the rest.
pub fn to_send<T>(pace: &Pace, pending: &[T]) -> std::ops::Range<usize> {
    if pace.decimating() && !pending.is_empty() {
        pending.len() - 1..pending.len()
    } else {
        0..pending.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slow_reader_slows_its_stream_and_a_quick_one_speeds_it_up_again() {
        let mut p = Pace::default();
        assert_eq!(p.interval(), FASTEST);
        assert!(!p.decimating());
        assert_eq!(to_send(&p, &[1, 2, 3]), 0..3);
        // Writes that block for 600 ms: 40 → 80 → 160 → 320 → 640 ms, then no slower than 1 s.
        for want in [80, 160, 320, 640, 1000, 1000] {
            p.sent(Duration::from_millis(600));
            assert_eq!(p.interval(), Duration::from_millis(want).min(SLOWEST));
        }
        assert!(p.decimating());
        assert_eq!(to_send(&p, &[1, 2, 3]), 2..3);
        assert_eq!(to_send::<u8>(&p, &[]), 0..0);
        // Quick writes: the interval halves after every CALM of them, down to FASTEST.
        for _ in 0..CALM - 1 {
            p.sent(Duration::from_micros(100));
        }
        assert_eq!(p.interval(), SLOWEST);
        p.sent(Duration::from_micros(100));
        assert_eq!(p.interval(), SLOWEST / 2);
        for _ in 0..10 * CALM {
            p.sent(Duration::from_micros(100));
        }
        assert_eq!(p.interval(), FASTEST);
        assert!(!p.decimating());
        // A middling write resets the count of calm ones.
        let mut q = Pace::default();
        q.sent(Duration::from_millis(30));
        q.sent(Duration::from_millis(30));
        for _ in 0..CALM - 1 {
            q.sent(Duration::from_micros(10));
        }
        q.sent(Duration::from_millis(10));
        q.sent(Duration::from_micros(10));
        assert_eq!(q.interval(), Duration::from_millis(80));
    }
}
