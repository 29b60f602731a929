//! A reference `(q_ref(t), u_ref(t))`: a schedule of constant controls integrated once on
//! the model, sampled, and looked up in O(1) with cubic Hermite interpolation.
//!
//! The samples come from the integrator's dense output on a uniform grid plus every
//! switching time, so no interval between samples straddles a switch; each interval keeps
//! its control and the velocities `qdot = f + G u` at both ends. Between samples
//! `q_ref(t)` is the cubic Hermite interpolant of the two states and velocities (error
//! `h^4 max|q''''| / 384`, 2.6e-12 for `h = 5e-3` on unit-scale motions); `u_ref(t)` is
//! right-continuous at a switch. A time is found by a bucket index of width the mean
//! sample spacing, so a lookup visits at most a few samples whatever the length.

use crate::error::ControlError;
use crate::model::TrackedSystem;
use chaplygin_integrator::{IntegratorConfig, Segment, simulate};
use nalgebra::SVector;

/// One interval between consecutive samples: its control and the end velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Interval<const N: usize, const M: usize> {
    controls: SVector<f64, M>,
    velocity_start: SVector<f64, N>,
    velocity_end: SVector<f64, N>,
}

/// A sampled reference trajectory of `system` (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Reference<Sys, const N: usize, const M: usize> {
    system: Sys,
    segments: Vec<Segment<M>>,
    times: Vec<f64>,
    states: Vec<SVector<f64, N>>,
    intervals: Vec<Interval<N, M>>,
    bucket_width: f64,
    buckets: Vec<usize>,
}

/// Where a time falls: the interval index and the fraction `s in [0, 1]` through it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Located {
    index: usize,
    fraction: f64,
}

impl Located {
    /// The interval `[times[index], times[index + 1]]`.
    pub fn index(&self) -> usize {
        self.index
    }

    /// `(t - times[index]) / (times[index + 1] - times[index])`.
    pub fn fraction(&self) -> f64 {
        self.fraction
    }
}

impl<Sys, const N: usize, const M: usize> Reference<Sys, N, M> {
    /// The reference of `system` from `q0` under `segments`, integrated with `config`
    /// and sampled every `sample_dt` (and at every switching time).
    ///
    /// Errors: [`ControlError::InvalidSetting`] for an empty schedule (zero total duration)
    /// or a bad `sample_dt`; the integrator's errors (bad segments, a bad start, limits).
    pub fn from_segments<const D: usize>(
        system: &Sys,
        q0: &SVector<f64, N>,
        segments: &[Segment<M>],
        config: &IntegratorConfig,
        sample_dt: f64,
    ) -> Result<Self, ControlError>
    where
        Sys: TrackedSystem<N, M, D>,
    {
        if !(sample_dt.is_finite() && sample_dt > 0.0) {
            return Err(ControlError::InvalidSetting {
                setting: "sample_dt",
                value: sample_dt,
                requirement: "must be finite and > 0",
            });
        }
        let trajectory = simulate(system, q0, segments, config, Some(sample_dt))?;
        let total: f64 = segments.iter().map(|s| s.duration).sum();
        if total <= 0.0 || trajectory.samples.len() < 2 {
            return Err(ControlError::InvalidSetting {
                setting: "reference duration",
                value: total,
                requirement: "the segments must last > 0 in total",
            });
        }
        let times: Vec<f64> = trajectory.samples.iter().map(|s| s.t).collect();
        let states: Vec<SVector<f64, N>> = trajectory.samples.iter().map(|s| s.state).collect();
        let mut ends = Vec::with_capacity(segments.len());
        let mut t = 0.0;
        for s in segments {
            t += s.duration;
            ends.push(t);
        }
        let intervals = times
            .windows(2)
            .zip(states.windows(2))
            .map(|(tw, qw)| {
                let mid =
                    0.5 * (tw.first().copied().unwrap_or(0.0) + tw.last().copied().unwrap_or(0.0));
                let segment = ends
                    .iter()
                    .position(|&e| mid < e)
                    .unwrap_or(segments.len().saturating_sub(1));
                let controls = segments
                    .get(segment)
                    .map_or(SVector::zeros(), |s| s.controls);
                let (qa, qb) = (
                    qw.first().copied().unwrap_or(*q0),
                    qw.last().copied().unwrap_or(*q0),
                );
                Interval {
                    controls,
                    velocity_start: system.velocity(&qa, &controls),
                    velocity_end: system.velocity(&qb, &controls),
                }
            })
            .collect::<Vec<_>>();
        let end = times.last().copied().unwrap_or(total);
        let bucket_width = end / intervals.len() as f64;
        let mut buckets = Vec::with_capacity(intervals.len() + 1);
        let mut index = 0;
        for b in 0..=intervals.len() {
            let tb = b as f64 * bucket_width;
            while index + 1 < intervals.len() && times.get(index + 1).is_some_and(|&t| t <= tb) {
                index += 1;
            }
            buckets.push(index);
        }
        Ok(Self {
            system: system.clone(),
            segments: segments.to_vec(),
            times,
            states,
            intervals,
            bucket_width,
            buckets,
        })
    }

    /// The model system the reference was integrated on.
    pub fn system(&self) -> &Sys {
        &self.system
    }

    /// The schedule of the reference.
    pub fn segments(&self) -> &[Segment<M>] {
        &self.segments
    }

    /// The last time of the reference (it starts at 0).
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The sample times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The sampled states.
    pub fn states(&self) -> &[SVector<f64, N>] {
        &self.states
    }

    /// The interval containing `t` (right-continuous at a switch, a time within
    /// `1e-12 max(1, t)` below a sample counting as that sample; the last interval at the
    /// end). Errors: [`ControlError::OutsideReference`] outside `[0, duration]` or for
    /// a NaN time.
    pub fn locate(&self, t: f64) -> Result<Located, ControlError> {
        let end = self.duration();
        if !(0.0..=end).contains(&t) {
            return Err(ControlError::OutsideReference { t, start: 0.0, end });
        }
        // `t / width` is finite and in [0, len]: the cast truncates towards the bucket.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let bucket = (t / self.bucket_width) as usize;
        let mut index = self
            .buckets
            .get(bucket.min(self.buckets.len().saturating_sub(1)))
            .copied()
            .unwrap_or(0);
        let last = self.intervals.len().saturating_sub(1);
        // A time within rounding of a sample is that sample (the integrator's rule for
        // switching times, 1e-12 relative): a control instant `k h` that falls on a
        // switch computed as a sum of durations gets the control after it.
        let tolerance = 1e-12 * t.abs().max(1.0);
        while index < last
            && self
                .times
                .get(index + 1)
                .is_some_and(|&tn| tn <= t + tolerance)
        {
            index += 1;
        }
        let (ta, tb) = (
            self.times.get(index).copied().unwrap_or(0.0),
            self.times.get(index + 1).copied().unwrap_or(end),
        );
        Ok(Located {
            index,
            fraction: ((t - ta) / (tb - ta)).clamp(0.0, 1.0),
        })
    }

    /// `q_ref(t)` and `u_ref(t)` at a time found by [`locate`](Self::locate) on this
    /// reference.
    pub fn at_located(&self, at: Located) -> (SVector<f64, N>, SVector<f64, M>) {
        let (Some(interval), Some(qa), Some(qb), Some(ta), Some(tb)) = (
            self.intervals.get(at.index),
            self.states.get(at.index),
            self.states.get(at.index + 1),
            self.times.get(at.index),
            self.times.get(at.index + 1),
        ) else {
            return (SVector::zeros(), SVector::zeros());
        };
        let (s, h) = (at.fraction, tb - ta);
        let (s2, s3) = (s * s, s * s * s);
        let q = qa * (2.0 * s3 - 3.0 * s2 + 1.0)
            + interval.velocity_start * (h * (s3 - 2.0 * s2 + s))
            + qb * (3.0 * s2 - 2.0 * s3)
            + interval.velocity_end * (h * (s3 - s2));
        (q, interval.controls)
    }

    /// For each segment, the range of sample intervals inside it (empty for a segment of
    /// zero duration).
    pub(crate) fn segment_intervals(&self) -> Vec<std::ops::Range<usize>> {
        let mut out = Vec::with_capacity(self.segments.len());
        let (mut first, mut start) = (0, 0.0);
        for s in &self.segments {
            let end = start + s.duration;
            let mut last = first;
            while last < self.intervals.len()
                && self
                    .times
                    .get(last + 1)
                    .is_some_and(|&t| t <= end + 1e-12 * end.abs().max(1.0))
            {
                last += 1;
            }
            out.push(first..last);
            first = last;
            start = end;
        }
        out
    }

    /// [`locate`](Self::locate) with the interval kept inside `range` (a segment's
    /// intervals): the one-sided limits at the segment's ends.
    pub(crate) fn locate_in(&self, t: f64, range: &std::ops::Range<usize>) -> Located {
        let index = self
            .locate(t.clamp(0.0, self.duration()))
            .map_or(range.start, |at| at.index)
            .clamp(range.start, range.end.saturating_sub(1).max(range.start));
        let (ta, tb) = (
            self.times.get(index).copied().unwrap_or(0.0),
            self.times.get(index + 1).copied().unwrap_or(0.0),
        );
        Located {
            index,
            fraction: ((t - ta) / (tb - ta)).clamp(0.0, 1.0),
        }
    }

    /// `q_ref(t)` and `u_ref(t)`.
    pub fn at(&self, t: f64) -> Result<(SVector<f64, N>, SVector<f64, M>), ControlError> {
        Ok(self.at_located(self.locate(t)?))
    }
}
