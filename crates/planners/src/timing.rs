//! Switching times: one `step_duration` `T` (the thesis's `t_i = i T`) or explicit
//! switching times `t_1 <= ... <= t_f` (with `t_0 = 0`).

use crate::error::PlanError;

/// When the steps of a plan switch.
#[derive(Debug, Clone, PartialEq)]
pub enum Timing {
    /// Every step lasts `T` (finite, > 0): `t_i = i T`.
    StepDuration(f64),
    /// The switching times `t_1, ..., t_f` (finite, `0 <= t_1 <= ... <= t_f`), one per
    /// step (per phase for the rolling disk); `t_0 = 0` is implied.
    SwitchTimes(Vec<f64>),
}

impl Timing {
    /// The duration of each of `steps` time slots.
    ///
    /// ```
    /// use chaplygin_planners::Timing;
    /// assert_eq!(Timing::StepDuration(2.0).durations("demo", 3).unwrap(), vec![2.0; 3]);
    /// assert_eq!(
    ///     Timing::SwitchTimes(vec![1.0, 1.0, 4.0]).durations("demo", 3).unwrap(),
    ///     vec![1.0, 0.0, 3.0]
    /// );
    /// assert!(Timing::SwitchTimes(vec![2.0, 1.0, 4.0]).durations("demo", 3).is_err());
    /// ```
    pub fn durations(&self, planner: &'static str, steps: usize) -> Result<Vec<f64>, PlanError> {
        match self {
            Self::StepDuration(t) => {
                if !(t.is_finite() && *t > 0.0) {
                    return Err(PlanError::InvalidTiming {
                        reason: "step_duration must be finite and > 0",
                        index: 0,
                        value: *t,
                    });
                }
                Ok(vec![*t; steps])
            }
            Self::SwitchTimes(times) => {
                if times.len() != steps {
                    return Err(PlanError::WrongStepCount {
                        planner,
                        expected: steps,
                        got: times.len(),
                    });
                }
                let mut previous = 0.0;
                let mut out = Vec::with_capacity(steps);
                for (index, &t) in times.iter().enumerate() {
                    if !t.is_finite() {
                        return Err(PlanError::InvalidTiming {
                            reason: "switching times must be finite",
                            index,
                            value: t,
                        });
                    }
                    if t < previous {
                        return Err(PlanError::InvalidTiming {
                            reason: "switching times must be >= 0 and non-decreasing",
                            index,
                            value: t,
                        });
                    }
                    out.push(t - previous);
                    previous = t;
                }
                Ok(out)
            }
        }
    }
}
