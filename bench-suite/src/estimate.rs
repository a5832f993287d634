//! [`Estimate`]: a statistic with its 95% bootstrap interval, as the
//! comparison's tables, JSON and figures give it.

use serde::Serialize;

/// A point estimate with its 95% interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Estimate {
    /// The statistic on the data.
    pub estimate: f64,
    /// 2.5th percentile of its bootstrap distribution.
    pub lo: f64,
    /// 97.5th percentile of its bootstrap distribution.
    pub hi: f64,
}

impl Estimate {
    /// The estimate with its interval `(lo, hi)`.
    pub fn new(estimate: f64, (lo, hi): (f64, f64)) -> Estimate {
        Estimate { estimate, lo, hi }
    }

    /// `0.823 [0.751, 0.880]`.
    pub fn cell(&self) -> String {
        format!("{:.3} [{:.3}, {:.3}]", self.estimate, self.lo, self.hi)
    }
}
