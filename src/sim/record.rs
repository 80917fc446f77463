//! A bounded record of a run's samples, for the measures that need a history (step-response
//! times, the sustained-roll overshoot, comparison overlays): it keeps every sample until it
//! holds [`SampleRecord::DEFAULT_CAPACITY`], then drops every other one and keeps every
//! second sample from then on, and so on. Memory is bounded whatever the run's duration;
//! short manoeuvres are kept at the full step rate. Everything else is computed streaming
//! at the full rate (`sim::report`).

use super::Sample;

/// Samples at a stride that doubles whenever the record is full.
#[derive(Debug, Clone)]
pub struct SampleRecord {
    samples: Vec<Sample>,
    capacity: usize,
    stride: usize,
    seen: usize,
}

impl Default for SampleRecord {
    fn default() -> Self {
        Self::with_capacity(Self::DEFAULT_CAPACITY)
    }
}

impl SampleRecord {
    /// Samples kept at most: 16,384, 16.4 s at the full rate of a 1 ms step (about 20 MB
    /// for a full car).
    pub const DEFAULT_CAPACITY: usize = 16_384;

    /// An empty record that keeps at most `capacity` samples (at least 2).
    pub fn with_capacity(capacity: usize) -> Self {
        let capacity = capacity.max(2);
        Self {
            samples: Vec::with_capacity(capacity.min(4096)),
            capacity,
            stride: 1,
            seen: 0,
        }
    }

    /// Offer the next sample of the run.
    pub fn push(&mut self, s: &Sample) {
        if self.seen.is_multiple_of(self.stride) {
            if self.samples.len() == self.capacity {
                let mut i = 0;
                self.samples.retain(|_| {
                    i += 1;
                    i % 2 == 1
                });
                self.stride *= 2;
            }
            if self.seen.is_multiple_of(self.stride) {
                self.samples.push(s.clone());
            }
        }
        self.seen += 1;
    }

    /// The kept samples, in time order.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Every how many steps a sample is kept now.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Samples offered in all.
    pub fn seen(&self) -> usize {
        self.seen
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_record_stays_bounded_and_evenly_spaced() {
        let mut r = SampleRecord::with_capacity(8);
        for i in 0..1000 {
            r.push(&Sample {
                time_s: i as f64,
                ..Sample::default()
            });
        }
        assert!(r.samples().len() <= 8);
        assert_eq!(r.seen(), 1000);
        let t: Vec<f64> = r.samples().iter().map(|s| s.time_s).collect();
        let step = r.stride() as f64;
        for w in t.windows(2) {
            assert!((w[1] - w[0] - step).abs() < 1e-12, "{t:?}");
        }
        assert!(t[0].abs() < 1e-12);
        // The last kept sample is within one stride of the end.
        assert!(999.0 - t[t.len() - 1] < step);
    }

    #[test]
    fn a_short_run_is_kept_whole() {
        let mut r = SampleRecord::with_capacity(100);
        for i in 0..100 {
            r.push(&Sample {
                time_s: i as f64,
                ..Sample::default()
            });
        }
        assert_eq!(r.samples().len(), 100);
        assert_eq!(r.stride(), 1);
    }
}
